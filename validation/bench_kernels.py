r"""The paper's three kernels and ``auto`` side by side (issue 2 benchmark).

For bordered contact problems (:func:`binlin.testing.bordered_contact`,
``M = [[W, 1], [1', 0]]`` with a smooth decaying influence matrix ``W``) of
``n`` zones and three contact fractions (the paper's Table 2 cases: nearly
full contact, a mixed region, a narrow band), each method solves the same
problem in the same process:

* ``resolve``: section 2, eq. 5 re-solved in full at every iteration;
* ``storage``: section 4.2, the storage matrix updated by eqs. 23-25;
* ``schur``: section 6, the full-contact inverse then eq. 48;
* ``auto``: the default (the factorised active block, Lemke fallback).

Each method is run once to warm up, then the methods are timed in rounds
(one after the other, ``repeats`` rounds, so that a change of load on a
shared machine touches all of them alike); the run with the median total
time is reported (a configuration whose warm-up takes more
than ``--budget`` seconds is reported from that single run, marked in the
table): iterations, the time of the
first iteration (the set-up: a factorisation or the storage matrix's first
pivot), the mean and median time of the later ones, the total wall time of
``binlin.solve`` (verification included), the final relative residual and
the error against the planted solution. The ratios ``resolve / method`` of
total times are the paper's Table 2 comparison (11 to 58 times for the
storage matrix at ``n = 300``); the issue's target is ``resolve / auto >= 10``
at ``n = 1000``.

BLAS runs single-threaded (``--threads``) so that the ratios compare
algorithms, not core counts. ``resolve`` is skipped above ``--resolve-max``
zones (an ``O(n^3)`` factorisation per iteration) and that is recorded.

Run::

    python -m validation.bench_kernels                # n = 300, 1000, 3000
    python -m validation.bench_kernels --sizes 300 --repeats 1

Output: ``validation/out/bench_kernels/bench_kernels.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

from . import arguments


def _parse(argv: list[str] | None) -> argparse.Namespace:
    """The checked arguments; sets the BLAS threads, which must come before
    numpy loads, and binlin (which loads it) names the methods."""
    ap = argparse.ArgumentParser(
        prog="python -m validation.bench_kernels", description=arguments.description(__doc__)
    )
    ap.add_argument(
        "--sizes",
        type=arguments.positive_int,
        nargs="+",
        default=[300, 1000, 3000],
        help="zones n of the bordered contact problems (default: %(default)s)",
    )
    ap.add_argument(
        "--fractions",
        type=arguments.fraction,
        nargs="+",
        default=[0.9, 0.5, 0.1],
        help="share of the zones in contact in the planted solution (default: %(default)s)",
    )
    ap.add_argument(
        "--methods",
        nargs="+",
        default=["resolve", "storage", "schur", "auto"],
        help="methods of binlin.METHODS",
    )
    ap.add_argument(
        "--repeats",
        type=arguments.positive_int,
        default=3,
        help="timed runs per configuration (median kept)",
    )
    ap.add_argument(
        "--resolve-max",
        type=arguments.count,
        default=3000,
        help="skip resolve above this many zones",
    )
    ap.add_argument("--threads", type=arguments.positive_int, default=1, help="BLAS threads")
    ap.add_argument(
        "--budget",
        type=arguments.positive_float,
        default=5.0,
        help="a configuration slower than this (s) is run once",
    )
    ap.add_argument(
        "--seed", type=int, default=2024, help="seed of the planted problems (default: %(default)s)"
    )
    ap.add_argument(
        "--out",
        type=arguments.writable_folder,
        default=str(Path(__file__).resolve().parent / "out" / "bench_kernels"),
        help="output folder, created at the start (default: %(default)s)",
    )
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)  # every argument is accepted now
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(args.threads)
    if "numpy" in sys.modules:
        print("note: numpy was imported before the thread count was set", file=sys.stderr)
    # binlin loads numpy: the method names can be checked only once the threads are set
    from binlin import METHODS

    unknown = [m for m in args.methods if m not in METHODS]
    if unknown:
        ap.error(
            f"argument --methods: invalid choice: {', '.join(map(repr, unknown))} "
            f"(choose from {', '.join(METHODS)})"
        )
    return args


def _timed(problem, method: str):
    import binlin

    t0 = time.perf_counter()
    sol = binlin.solve(problem, method=method)
    return time.perf_counter() - t0, sol


def _run_case(problem, methods: list[str], z_ref, repeats: int, budget: float) -> list[dict]:
    """Warm up every method once, then time them in rounds (method after
    method, ``repeats`` times) so that a change of load on a shared machine
    touches every method alike; keep each method's median run."""
    import numpy as np

    runs = {m: [_timed(problem, m)] for m in methods}  # warm-up
    slow = {m for m in methods if runs[m][0][0] > budget}  # these keep their one run
    for m in methods:
        if m not in slow:
            runs[m] = []
    for _ in range(repeats):
        for m in methods:
            if m not in slow:
                runs[m].append(_timed(problem, m))
    out = []
    for m in methods:
        total, sol = sorted(runs[m], key=lambda r: r[0])[len(runs[m]) // 2]
        per_it = [r.seconds for r in sol.trace]
        out.append(
            {
                "method": m,
                "method_used": sol.method,
                "success": bool(sol.success),
                "status": sol.status.value,
                "iterations": int(sol.iterations),
                "first_iteration_s": per_it[0],
                "later_iteration_mean_s": statistics.fmean(per_it[1:]) if len(per_it) > 1 else None,
                "later_iteration_median_s": statistics.median(per_it[1:])
                if len(per_it) > 1
                else None,
                "iteration_s": per_it,
                "total_s": total,
                "all_totals_s": [r[0] for r in runs[m]],
                "timed_runs": len(runs[m]),
                "residual": sol.certificate.max_relative,
                "error": float(np.abs(sol.z - z_ref).max() / np.abs(z_ref).max()),
                "toggles": [r.toggled.tolist() for r in sol.trace],
            }
        )
    return out


def _markdown(results: list[dict], meta: dict) -> str:
    lines = [
        "# Paper kernels and auto on bordered contact problems",
        "",
        f"{meta['machine']}; numpy {meta['numpy']}, scipy {meta['scipy']}; "
        f"BLAS threads: {meta['threads']}; "
        f"median of {meta['repeats']} timed runs after a warm-up (* : one run, slower than "
        f"{meta['budget']} s). Times in milliseconds.",
        "",
        "| n | contact | method | iterations | first it. | later it. mean | later it. median "
        "| total | resolve / method | residual | error vs planted | same toggles as storage |",
        "|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|:---:|",
    ]
    for case in results:
        by = {r["method"]: r for r in case["runs"]}
        ref = by.get("resolve")
        for r in case["runs"]:
            ratio = f"{ref['total_s'] / r['total_s']:.1f}" if ref else "-"
            later = r["later_iteration_mean_s"]
            med = r["later_iteration_median_s"]
            same = "yes" if "storage" in by and r["toggles"] == by["storage"]["toggles"] else "no"
            lines.append(
                f"| {case['n']} | {case['fraction']:.0%} | {r['method']}"
                f"{'' if r['method_used'] == r['method'] else ' (' + r['method_used'] + ')'}"
                f"{'' if r['timed_runs'] > 1 or meta['repeats'] == 1 else ' *'} | "
                f"{r['iterations']} | {1e3 * r['first_iteration_s']:.2f} | "
                f"{'-' if later is None else f'{1e3 * later:.2f}'} | "
                f"{'-' if med is None else f'{1e3 * med:.2f}'} | "
                f"{1e3 * r['total_s']:.2f} | {ratio} | "
                f"{r['residual']:.1e} | {r['error']:.1e} | {same} |"
            )
        for skipped in case["skipped"]:
            lines.append(
                f"| {case['n']} | {case['fraction']:.0%} | {skipped} "
                "| skipped (--resolve-max) |||||||||"
            )
    lines += [
        "",
        "## Ratios of total time",
        "",
        "| n | contact | resolve / storage | resolve / schur | resolve / auto |",
    ]
    lines.append("|---:|---:|---:|---:|---:|")
    for case in results:
        by = {r["method"]: r for r in case["runs"]}
        if "resolve" not in by:
            continue
        cells = [
            f"{by['resolve']['total_s'] / by[m]['total_s']:.1f}" if m in by else "-"
            for m in ("storage", "schur", "auto")
        ]
        lines.append(f"| {case['n']} | {case['fraction']:.0%} | " + " | ".join(cells) + " |")
    lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    import numpy as np
    import scipy

    from binlin.testing import bordered_contact_planted

    results = []
    for n in args.sizes:
        for fraction in args.fractions:
            pl = bordered_contact_planted(n, np.random.default_rng(args.seed), fraction=fraction)
            case = {
                "n": n,
                "fraction": fraction,
                "problem": pl.problem.name,
                "runs": [],
                "skipped": [],
            }
            methods = [m for m in args.methods if not (m == "resolve" and n > args.resolve_max)]
            case["skipped"] = [m for m in args.methods if m not in methods]
            case["runs"] = _run_case(pl.problem, methods, pl.z, args.repeats, args.budget)
            for r in case["runs"]:
                method = r["method"]
                print(
                    f"n={n:5d} contact={fraction:4.0%} {method:8s} it={r['iterations']:3d} "
                    f"total={1e3 * r['total_s']:10.2f} ms  residual={r['residual']:.1e} "
                    f"error={r['error']:.1e} {r['status']}",
                    flush=True,
                )
            results.append(case)
    meta = {
        "machine": f"{platform.machine()} ({os.cpu_count()} cores)",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "threads": args.threads,
        "repeats": args.repeats,
        "budget": args.budget,
        "seed": args.seed,
    }
    (args.out / "bench_kernels.json").write_text(
        json.dumps({"meta": meta, "results": results}, indent=1)
    )
    (args.out / "bench_kernels.md").write_text(_markdown(results, meta))
    print(f"wrote {args.out / 'bench_kernels.json'} and {args.out / 'bench_kernels.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
