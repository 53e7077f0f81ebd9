r"""Sparse ``M``: the default solver with ``M`` stored sparse against the same
problem stored dense.

Families (both symmetric positive definite, so every solve is a P-matrix
LCP with one solution):

* ``tridiagonal``: ``M = 2.5 I - (sub- and superdiagonal of ones)``,
  ``q ~ N(0, 1)`` (seeded);
* ``obstacle``: the classical obstacle problem, a membrane fixed on the
  boundary of the unit square and lifted by an obstacle
  (:func:`validation.problems.obstacle`: the 5-point Laplacian of an
  ``m x m`` grid).

For each size: the sparse solve (``binlin.solve`` on a scipy sparse ``M``:
:class:`~binlin.engine.sparse.SparseFactor` for active blocks above
``FactorKernel.FRESH_MAX`` rows) and, up to ``--dense-max`` rows, the same
problem with ``M`` as a dense array (the dense Cholesky kernel). Each
configuration is warmed up once and timed ``--repeats`` times in alternation
(CPU time of the process, BLAS single-threaded); the minimum is reported,
with the iterations, the active zones, whether the certificate holds, and
the largest difference between the two answers relative to ``max |z|``.
Quote the ratio dense / sparse, not the times.

Run::

    python -m validation.bench_sparse
    python -m validation.bench_sparse --sizes 2500 10000 --repeats 2

Output: ``validation/out/bench_sparse/bench_sparse.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import binlin  # noqa: E402

from .arguments import count, description, positive_int, writable_folder  # noqa: E402
from .problems import obstacle, tridiagonal  # noqa: E402

FAMILIES = {"tridiagonal": tridiagonal, "obstacle": obstacle}


def _timed(M, q, repeats: int):
    problem = binlin.LCP(M, q)
    binlin.solve(problem)  # warm-up
    best, sol = np.inf, None
    for _ in range(repeats):
        t0 = time.process_time()
        sol = binlin.solve(problem)
        best = min(best, time.process_time() - t0)
    return best, sol


def run(sizes: list[int], families: list[str], repeats: int, dense_max: int) -> list[dict]:
    rows = []
    for fam in families:
        for n in sizes:
            M, q = FAMILIES[fam](n)
            ts, ss = _timed(M, q, repeats)
            row = {
                "family": fam,
                "n": int(M.shape[0]),
                "nnz": int(M.nnz),
                "sparse_seconds": ts,
                "iterations": ss.iterations,
                "active": int(np.count_nonzero(ss.active)),
                "sparse_success": bool(ss.success),
            }
            if M.shape[0] <= dense_max:
                td, sd = _timed(M.toarray(), q, repeats)
                scale = max(float(np.abs(sd.z).max()), 1e-300)
                row.update(
                    dense_seconds=td,
                    dense_success=bool(sd.success),
                    dense_over_sparse=td / ts,
                    difference=float(np.abs(ss.z - sd.z).max()) / scale,
                )
            rows.append(row)
            print(json.dumps(row), flush=True)
    return rows


def markdown(rows: list[dict], meta: dict) -> str:
    out = [
        "# Sparse M: sparse against dense storage",
        "",
        f"`python -m validation.bench_sparse`; {meta['machine']}; minimum CPU time of "
        f"{meta['repeats']} alternated runs; BLAS single-threaded.",
        "",
        "| family | n | nnz | its | active | sparse s | dense s | dense / sparse | "
        "difference | certified |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        dense = "dense_seconds" in r
        out.append(
            f"| {r['family']} | {r['n']} | {r['nnz']} | {r['iterations']} | {r['active']} | "
            f"{r['sparse_seconds']:.3g} | {r['dense_seconds']:.3g} | "
            f"{r['dense_over_sparse']:.3g} | {r['difference']:.1e} | "
            f"{r['sparse_success'] and r['dense_success']} |"
            if dense
            else f"| {r['family']} | {r['n']} | {r['nnz']} | {r['iterations']} | {r['active']} | "
            f"{r['sparse_seconds']:.3g} | (not run) | | | {r['sparse_success']} |"
        )
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m validation.bench_sparse", description=description(__doc__)
    )
    ap.add_argument(
        "--sizes",
        type=positive_int,
        nargs="+",
        default=[2500, 10000, 40000],
        help="rows n of each problem; obstacle takes the largest square grid of at most n "
        "points (default: %(default)s)",
    )
    ap.add_argument(
        "--families",
        nargs="+",
        default=list(FAMILIES),
        choices=list(FAMILIES),
        help="problem families (default: all)",
    )
    ap.add_argument(
        "--repeats",
        type=positive_int,
        default=3,
        help="timed solves per storage, sparse and dense alternated (minimum kept; "
        "default: %(default)s)",
    )
    ap.add_argument("--dense-max", type=count, default=10000, help="largest n also stored dense")
    ap.add_argument(
        "--out",
        type=writable_folder,
        default=str(Path(__file__).resolve().parent / "out" / "bench_sparse"),
        help="output folder, created at the start (default: %(default)s)",
    )
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)  # every argument is accepted now
    rows = run(args.sizes, args.families, args.repeats, args.dense_max)
    meta = {"machine": platform.platform(), "repeats": args.repeats}
    (args.out / "bench_sparse.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    (args.out / "bench_sparse.md").write_text(markdown(rows, meta))
    print(f"wrote {args.out / 'bench_sparse.json'} and {args.out / 'bench_sparse.md'}")
    ok = all(r["sparse_success"] and r.get("dense_success", True) for r in rows)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
