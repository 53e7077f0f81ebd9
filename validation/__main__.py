"""The whole validation report (Markdown, JSON and PNG plots) in one command.

``python -m validation [--quick] [--out DIR] [--parts suite,speed,hard]``;
``binlin validate`` dispatches here. See docs/validation.md.
"""

from __future__ import annotations

import os
import sys

#: the speed part compares binlin with peers that run on one thread (OSQP,
#: DAQP, quadprog, Clarabel), so numpy's BLAS gets one thread too unless the
#: caller sets these; on the shared 2-core machine its threads made a solve
#: at n = 1000 three to ten times slower (8.4 ms on one thread, 24 to 150 ms
#: on two). BLAS reads them when numpy is first imported: ``binlin
#: validate`` has imported it already, so :func:`main` then runs the suite
#: in a fresh interpreter.
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
_LATE = "numpy" in sys.modules and not all(v in os.environ for v in THREAD_VARS)
for _var in THREAD_VARS:
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import datetime  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from .arguments import (  # noqa: E402
    at_least,
    description,
    positive_float,
    positive_int,
    writable_folder,
)

PROG = "python -m validation"
DEFAULT_OUT = Path(__file__).resolve().parent / "out" / "report"
PARTS = ("suite", "speed", "hard")
#: the least size every family of the speed part builds: its contact
#: problems (testing.bordered_contact, the Hertz line contact) need two zones
SMALLEST_SIZE = 2
_size = at_least(SMALLEST_SIZE)


def _sizes(text: str) -> tuple[int, ...]:
    try:
        return tuple(_size(x) for x in text.split(","))
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(
            f"{text!r}: give sizes of at least {SMALLEST_SIZE} (the contact families have "
            f"two zones or more) separated by commas ({exc})"
        ) from None


def _parts(text: str) -> list[str]:
    parts = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in parts if s not in PARTS]
    if bad or not parts:
        raise argparse.ArgumentTypeError(
            f"{text!r}: give one or more of {', '.join(PARTS)} separated by commas"
            + (f" (unknown: {', '.join(bad)})" if bad else "")
        )
    return parts


def _parser(prog: str = PROG) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description=description(__doc__))
    p.add_argument(
        "--quick", action="store_true", help="small sizes, for a CI smoke run (about two minutes)"
    )
    p.add_argument(
        "--out",
        type=writable_folder,
        default=str(DEFAULT_OUT),
        help=f"output folder, created when the report is written (default {DEFAULT_OUT})",
    )
    p.add_argument(
        "--parts",
        type=_parts,
        default=",".join(PARTS),
        help="comma-separated subset of: suite (QP cross-checks and energy), speed, hard",
    )
    p.add_argument(
        "--budget",
        type=positive_float,
        default=30.0,
        help="speed part: skip a configuration predicted to take longer than this many seconds",
    )
    p.add_argument(
        "--repeats",
        type=positive_int,
        default=5,
        help="speed part: timed repeats (median reported)",
    )
    p.add_argument(
        "--sizes",
        type=_sizes,
        default=None,
        help=f"speed part: comma-separated sizes of at least {SMALLEST_SIZE} "
        "(default 300,1000,3000)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    return p


def main(argv: list[str] | None = None, prog: str = PROG) -> int:
    """Run the chosen parts and write the report.

    Parameters
    ----------
    argv : list of str, optional
        The command-line arguments (default ``sys.argv[1:]``).
    prog : str, optional
        The command's name in its usage and error lines: ``binlin
        validate`` gives its own.

    Returns
    -------
    int
        The exit code: 0 when every binlin answer in the report is correct,
        1 otherwise (2, through ``SystemExit``, for a bad argument).
    """
    args = _parser(prog).parse_args(argv)
    if _LATE:
        return _fresh_interpreter(sys.argv[1:] if argv is None else list(argv))
    from .report import write_report

    progress = not args.quiet
    t0 = time.perf_counter()
    results: dict = {
        "meta": {
            "date": datetime.datetime.now().isoformat(timespec="seconds"),
            "machine": f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores, "
            f"python {platform.python_version()}",
            "quick": args.quick,
            "command": f"{PROG} " + " ".join(argv if argv is not None else sys.argv[1:]),
            "blas_threads": os.environ["OPENBLAS_NUM_THREADS"],
            "load_average_start": list(os.getloadavg()),
        }
    }
    if "suite" in args.parts:
        from .problems import collection
        from .suite import run_suite

        cases, unavailable = collection(quick=args.quick)
        results["suite"] = run_suite(cases, unavailable, progress=progress)
    if "speed" in args.parts:
        from .speed_error import run_speed_error

        results["speed"] = run_speed_error(
            quick=args.quick,
            repeats=args.repeats,
            budget=args.budget,
            progress=progress,
            sizes=args.sizes,
        )
    if "hard" in args.parts:
        from .hard_cases import run_hard_cases

        results["hard"] = run_hard_cases(quick=args.quick, progress=progress)
    results["meta"]["seconds"] = time.perf_counter() - t0
    results["meta"]["load_average_end"] = list(os.getloadavg())
    paths = write_report(results, args.out)
    print(
        f"report written to {paths['md']} ({len(paths) - 2} plots) "
        f"in {results['meta']['seconds']:.0f} s"
    )
    return 0 if _all_correct(results) else 1


def _fresh_interpreter(argv: list[str]) -> int:
    """``python -m validation argv`` in a new process with the thread
    settings of :data:`THREAD_VARS` (this package found where it is)."""
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    return subprocess.call([sys.executable, "-m", "validation", *argv], env=env)


def _all_correct(results: dict) -> bool:
    """True when no binlin answer of the report is wrong
    (:func:`validation.report.assess`); an unsettled case does not count
    against it."""
    from .report import assess

    return not assess(results)["wrong"]


if __name__ == "__main__":
    sys.exit(main())
