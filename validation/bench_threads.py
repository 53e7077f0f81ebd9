r"""BLAS threads: binlin's solvers with the BLAS library's own threading,
with binlin's thread policy (:mod:`binlin.engine.threads`, the default), and
with ``OPENBLAS_NUM_THREADS=1``.

Three configurations of one solve, each in its own process (a BLAS library
reads its thread variables when it is loaded):

* ``library``: no thread variable, ``binlin.engine.threads.ENABLED = False``:
  every BLAS call with the library's default threads (what binlin did
  before the policy, and what a user gets who has not set a variable);
* ``binlin``: no thread variable, the policy on: one thread for the solve,
  the threads given back to calls of at least ``PARALLEL_FROM`` work;
* ``one``: ``OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = MKL_NUM_THREADS = 1``
  (the setting of the other benchmarks).

Problems: the families of :mod:`validation.bench_oracle` (``--cases
family:n:fraction[:method]``, the method ``auto`` unless given: the paper's
kernels and Lemke's method are under the policy too). Each process solves
its problem once to warm up, then ``--repeats`` times, and reports the
minimum wall-clock time (CPU time would count every thread); the
configurations alternate over ``--rounds`` rounds and the minimum over
rounds is kept, so that a busy spell of the shared machine falls on all of
them. Quote the ratios, not the times.

Run: ``python -m validation.bench_threads`` (``--quick`` for a smoke run).
Writes ``validation/out/bench_threads/{bench_threads.json, bench_threads.md}``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

from .arguments import description, fraction, positive_int, writable_folder

OUT = Path(__file__).resolve().parent / "out" / "bench_threads"
CONFIGS = ("library", "binlin", "one")
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")
DEFAULT_CASES = (
    "contact:1000:0.05",
    "contact:1000:0.6",
    "contact:2000:0.6",
    "spd:2000:0.3",
    "contact:5000:0.6",
    "line:5000:0.9",
    "contact:1000:0.6:storage",
    "spd:1000:0.3:lemke",
)
QUICK_CASES = ("contact:400:0.6",)


def child(config: str, case: str, repeats: int) -> dict:
    """One configuration on one case, in this process (see the module
    docstring): ``{"seconds", "iterations", "success"}``."""
    from threadpoolctl import threadpool_info

    import binlin  # before validation.bench_oracle, which sets the thread variables
    from binlin.engine import threads

    threads.ENABLED = config != "library"
    from .bench_oracle import FAMILIES

    family, n, fraction, method = _parts(case)
    build, _ = FAMILIES[family](n, fraction, 0)
    problem = build()
    sol = binlin.solve(problem, method=method)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol = binlin.solve(problem, method=method)
        best = min(best, time.perf_counter() - t0)
    blas = sorted({lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"})
    return {
        "seconds": best,
        "iterations": sol.iterations,
        "success": bool(sol.success),
        "blas_threads": blas,
    }


def _parts(case: str) -> tuple[str, int, float, str]:
    """``family:n:fraction[:method]`` as its parts."""
    family, n, share, *method = case.split(":")
    return family, int(n), float(share), method[0] if method else "auto"


def _case(text: str) -> str:
    """An argparse type: ``family:n:fraction[:method]`` with a family of
    :data:`validation.bench_oracle.FAMILIES`, ``n >= 1``, the fraction in
    ``(0, 1]`` and a method of ``binlin.METHODS``."""
    import binlin  # first, as in child(): validation.bench_oracle sets the thread variables

    from .bench_oracle import FAMILIES

    family, *rest = text.split(":")
    try:
        if len(rest) not in (2, 3):
            raise argparse.ArgumentTypeError("give family:n:fraction[:method]")
        if family not in FAMILIES:
            raise argparse.ArgumentTypeError(f"family: choose from {', '.join(FAMILIES)}")
        positive_int(rest[0])
        fraction(rest[1])
        if rest[2:] and rest[2] not in binlin.METHODS:
            raise argparse.ArgumentTypeError(f"method: choose from {', '.join(binlin.METHODS)}")
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None
    return text


def _run_child(config: str, case: str, repeats: int) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    if config == "one":
        env.update({v: "1" for v in THREAD_VARS})
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join([root, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    out = subprocess.run(
        [sys.executable, "-m", "validation.bench_threads", "--child", config, case, str(repeats)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def run(cases: list[str], repeats: int, rounds: int) -> list[dict]:
    rows = []
    for case in cases:
        best: dict[str, dict] = {}
        for _ in range(rounds):
            for config in CONFIGS:
                r = _run_child(config, case, repeats)
                if config not in best or r["seconds"] < best[config]["seconds"]:
                    best[config] = r
        family, n, fraction, method = _parts(case)
        row = {"family": family, "n": n, "fraction": fraction, "method": method}
        for config in CONFIGS:
            row[f"{config}_s"] = best[config]["seconds"]
            row[f"{config}_success"] = best[config]["success"]
            row[f"{config}_iterations"] = best[config]["iterations"]
        row["blas_threads"] = best["library"]["blas_threads"]
        row["library_over_binlin"] = row["library_s"] / row["binlin_s"]
        row["one_over_binlin"] = row["one_s"] / row["binlin_s"]
        rows.append(row)
        print(
            f"{case:18s} library/binlin {row['library_over_binlin']:.2f}  "
            f"one thread/binlin {row['one_over_binlin']:.2f}",
            flush=True,
        )
    return rows


def markdown(rows: list[dict], meta: dict) -> str:
    out = [
        "# BLAS threads: library default, binlin's policy, one thread",
        "",
        f"Machine: {meta['machine']}, {meta['cpus']} CPUs; BLAS threads by default: "
        f"{meta['blas_threads']}. Minimum wall-clock time over {meta['repeats']} solves "
        f"per process and {meta['rounds']} rounds of alternating processes. Ratios above 1: "
        "binlin's policy is faster.",
        "",
        "| family | n | fraction | method | iterations | library / binlin "
        "| one thread / binlin | all verified |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ok = all(r[f"{c}_success"] for c in CONFIGS)
        out.append(
            f"| {r['family']} | {r['n']} | {r['fraction']} | {r['method']} "
            f"| {r['binlin_iterations']} "
            f"| **{r['library_over_binlin']:.2f}** | {r['one_over_binlin']:.2f} | {ok} |"
        )
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m validation.bench_threads", description=description(__doc__)
    )
    ap.add_argument(
        "--cases",
        type=_case,
        nargs="+",
        default=list(DEFAULT_CASES),
        metavar="CASE",
        help="family:n:fraction[:method], a family of bench_oracle and a method of "
        f"binlin.METHODS, auto unless given (default: {' '.join(DEFAULT_CASES)})",
    )
    ap.add_argument(
        "--repeats",
        type=positive_int,
        default=5,
        help="timed solves per process after a warm-up (minimum kept; default: %(default)s)",
    )
    ap.add_argument(
        "--rounds",
        type=positive_int,
        default=2,
        help="rounds of the three configurations, alternated (minimum kept; default: %(default)s)",
    )
    ap.add_argument("--quick", action="store_true", help="one small case, one round")
    ap.add_argument(
        "--out",
        type=writable_folder,
        default=str(OUT),
        help="output folder, created at the start (default: %(default)s)",
    )
    ap.add_argument(
        "--child", nargs=3, metavar=("CONFIG", "CASE", "REPEATS"), help=argparse.SUPPRESS
    )
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)  # every argument is accepted now
    if args.child:
        config, case, repeats = args.child
        print(json.dumps(child(config, case, int(repeats))))
        return 0
    cases, rounds = (list(QUICK_CASES), 1) if args.quick else (args.cases, args.rounds)
    rows = run(cases, args.repeats, rounds)
    meta = {
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
        "blas_threads": rows[0]["blas_threads"] if rows else [],
        "repeats": args.repeats,
        "rounds": rounds,
    }
    (args.out / "bench_threads.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    (args.out / "bench_threads.md").write_text(markdown(rows, meta))
    print(f"wrote {args.out / 'bench_threads.json'} and {args.out / 'bench_threads.md'}")
    ok = all(r[f"{c}_success"] for r in rows for c in CONFIGS)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
