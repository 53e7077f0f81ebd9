r"""Problems that are not P: ``auto``'s hand-over to Lemke's method against
the pivoting's whole budget, side by side in one run.

For a matrix that is not P, principal pivoting is not guaranteed to end.
``binlin.solve(method="auto")`` without a ``max_iter`` hands over to
Lemke's method once the pivoting stops setting new lows
(:data:`binlin.engine.driver.AUTO_STALL_MIN`, ``AUTO_RETREAT_MIN``); with
``max_iter=max(200, 20 n)`` given, the same solve spends the whole budget
first (what ``auto`` did before the hand-over, but for Lemke's pivot
budget: ``max_iter`` gives it ``20 n`` where its default is ``50 n + 100``).
Both then run Lemke's method, and a small problem neither can solve is
enumerated (:mod:`binlin.engine.exhaustive`).

Families (seeded, ``q`` standard normal):

* ``indefinite``: ``M = (A + A') / 2`` with ``A`` standard normal;
* ``gaussian``: ``M = A``, not symmetric;
* ``psd_lowrank``: ``M = B B'`` of rank ``n / 10`` (mostly without a
  solution: singular blocks at every step);
* ``small``: 100 Gaussian problems of 2 to 10 zones, half of them
  symmetric (``n`` is ignored): how many are solved, and by which method.

Each configuration is timed once per case (minimum CPU time over
``--repeats`` runs); every reported success passed the certificate. Quote
the ratios, not the times.

Run: ``python -m validation.bench_nonp`` (``--quick`` for a smoke run).
Writes ``validation/out/bench_nonp/{bench_nonp.json, bench_nonp.md}``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections import Counter
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import binlin  # noqa: E402
from binlin.engine.driver import _default_max_iter  # noqa: E402

from .arguments import description, positive_int, writable_folder  # noqa: E402

OUT = Path(__file__).resolve().parent / "out" / "bench_nonp"
FAMILIES = ("indefinite", "gaussian", "psd_lowrank")
CONFIGS = ("auto", "full budget")
SMALL_PROBLEMS = 100


def problem(family: str, n: int, seed: int) -> binlin.LCP:
    """The family's problem of size ``n`` (see the module docstring)."""
    rng = np.random.default_rng(seed)
    if family == "psd_lowrank":
        B = rng.standard_normal((n, max(1, n // 10)))
        return binlin.LCP(B @ B.T, rng.standard_normal(n))
    A = rng.standard_normal((n, n))
    return binlin.LCP((A + A.T) / 2 if family == "indefinite" else A, rng.standard_normal(n))


def _timed(p: binlin.LCP, config: str, repeats: int) -> tuple[float, binlin.Solution]:
    max_iter = None if config == "auto" else _default_max_iter(p.n)
    best, sol = np.inf, None
    for _ in range(repeats):
        t0 = time.process_time()
        sol = binlin.solve(p, max_iter=max_iter)
        best = min(best, time.process_time() - t0)
    assert sol is not None and sol.success == sol.residuals().ok
    return best, sol


def run(sizes: list[int], seeds: int, repeats: int) -> list[dict]:
    rows = []
    for family in FAMILIES:
        for n in sizes:
            for seed in range(seeds):
                p = problem(family, n, seed)
                row = {"family": family, "n": n, "seed": seed}
                for config in CONFIGS:
                    seconds, sol = _timed(p, config, repeats)
                    row[config] = {
                        "seconds": seconds,
                        "method": sol.method,
                        "status": sol.status.value,
                        "success": bool(sol.success),
                    }
                rows.append(row)
                print(
                    f"{family:12s} n={n:5d} seed={seed}: auto {row['auto']['seconds']:.3f} s "
                    f"({row['auto']['status']} via {row['auto']['method']}), full budget "
                    f"{row['full budget']['seconds']:.3f} s",
                    flush=True,
                )
    return rows


def small(count: int = SMALL_PROBLEMS, seed: int = 5) -> dict:
    """``auto`` on ``count`` small Gaussian problems: successes by method."""
    rng = np.random.default_rng(seed)
    methods: Counter[str] = Counter()
    solved = 0
    for k in range(count):
        n = int(rng.integers(2, 11))
        A = rng.standard_normal((n, n))
        sol = binlin.solve_lcp((A + A.T) / 2 if k % 2 else A, rng.standard_normal(n))
        assert sol.success == sol.residuals().ok
        solved += sol.success
        if sol.success:
            methods[sol.method] += 1
    return {"problems": count, "solved": solved, "by_method": dict(methods)}


def markdown(rows: list[dict], few: dict, meta: dict) -> str:
    lines = [
        "# Problems that are not P: auto's hand-over to Lemke's method",
        "",
        f"`{meta['command']}` on {meta['machine']}; CPU time, minimum of "
        f"{meta['repeats']} runs; OPENBLAS_NUM_THREADS=1. `full budget` is the same solve "
        "with `max_iter = max(200, 20 n)` given (no hand-over). Ratios above 1 favour "
        "the hand-over.",
        "",
        "| family | n | seed | auto s | status (method) | full budget s "
        "| status (method) | full / auto |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        a, f = r["auto"], r["full budget"]
        lines.append(
            f"| {r['family']} | {r['n']} | {r['seed']} | {a['seconds']:.3g} | "
            f"{a['status']} ({a['method']}) | {f['seconds']:.3g} | {f['status']} ({f['method']}) "
            f"| {f['seconds'] / max(a['seconds'], 1e-9):.1f} |"
        )
    by = ", ".join(f"{m} {c}" for m, c in sorted(few["by_method"].items()))
    lines += [
        "",
        f"Small problems: {few['solved']} of {few['problems']} Gaussian problems of 2 to 10 "
        f"zones solved by `auto` ({by}).",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m validation.bench_nonp", description=description(__doc__)
    )
    ap.add_argument(
        "--sizes",
        type=positive_int,
        nargs="+",
        default=[100, 300, 500],
        help="zones n of the indefinite, gaussian and psd_lowrank problems (default: %(default)s)",
    )
    ap.add_argument(
        "--seeds",
        type=positive_int,
        default=2,
        help="problems per family and size, seeded 0, 1, ... (default: %(default)s)",
    )
    ap.add_argument(
        "--repeats",
        type=positive_int,
        default=1,
        help="timed runs per configuration (minimum CPU time kept; default: %(default)s)",
    )
    ap.add_argument("--quick", action="store_true", help="n = 60, one seed")
    ap.add_argument(
        "--out",
        type=writable_folder,
        default=str(OUT),
        help="output folder, created at the start (default: %(default)s)",
    )
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)  # every argument is accepted now
    sizes, seeds = ([60], 1) if args.quick else (args.sizes, args.seeds)
    rows = run(sizes, seeds, args.repeats)
    few = small(20 if args.quick else SMALL_PROBLEMS)
    meta = {
        "command": "python -m validation.bench_nonp" + (" --quick" if args.quick else ""),
        "machine": f"{platform.platform()}, {os.cpu_count()} cores",
        "repeats": args.repeats,
    }
    (args.out / "bench_nonp.json").write_text(
        json.dumps({"meta": meta, "rows": rows, "small": few}, indent=1)
    )
    (args.out / "bench_nonp.md").write_text(markdown(rows, few, meta))
    print(f"wrote {args.out / 'bench_nonp.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
