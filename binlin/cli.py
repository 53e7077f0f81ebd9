"""The ``binlin`` command.

Subcommands
-----------
``binlin solve FILE [--method M] [--tol T] [--max-iter N] [--form F] [--json] [--solution]``
    Read a problem (``.npz``, Siconos ``lcp_*.dat`` or ``*_mlcp.dat``, with
    ``--form`` choosing the form of an MLCP file; a shipped example may be
    named instead of a path, see ``--list-examples``; ``-`` is the standard
    input), solve it and print the status, iterations and residuals (a JSON
    object with ``--json``). Exit code 0 for a verified solution, 1 for any
    other outcome (or output that could not be written: ``| head``), 2 for
    bad input.
``binlin solve --list-examples``
    The example problems shipped with the package.
``binlin paper [args...]``
    The paper's contact study (:func:`binlin.contact.paper.main`).
``binlin validate [args...]``
    The validation suite of the repository (``python -m validation``); it
    lives in a clone, not in the installed package, and is found from any
    folder of the clone.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .engine.driver import METHODS, solve
from .errors import BinlinError, ParameterError, ProblemError
from .io import example_path, list_examples, load

__all__ = ["main"]

EXIT_OK, EXIT_FAILED, EXIT_INPUT = 0, 1, 2


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="binlin",
        description="Verified solvers for linear complementarity problems "
        "with binary nonlinearities.",
    )
    sub = parser.add_subparsers(dest="command", metavar="{solve,paper,validate}")
    s = sub.add_parser("solve", help="solve an LCP / MLCP file and print status and residuals")
    # a FILE beside --list-examples would be ignored: argparse refuses the pair
    what = s.add_mutually_exclusive_group()
    what.add_argument(
        "file",
        nargs="?",
        type=_file_name,
        metavar="FILE",
        help="a .npz or Siconos .dat file, the name of a shipped example, or - (stdin)",
    )
    s.add_argument(
        "--method", default="auto", choices=METHODS, help="solution method (default: auto)"
    )
    s.add_argument(
        "--tol",
        type=float,
        default=None,
        help="relative tolerance of the certificate (default 1e-9)",
    )
    s.add_argument("--max-iter", type=int, default=None, help="iteration limit")
    s.add_argument(
        "--form",
        choices=("auto", "whole", "blocks"),
        default=None,
        help="which form of a Siconos MLCP file to read (default: auto)",
    )
    s.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    s.add_argument("--solution", action="store_true", help="also print z, w and the active set")
    what.add_argument(
        "--list-examples", action="store_true", help="list the shipped example problems and exit"
    )
    sub.add_parser(
        "paper", help="the paper's contact study (binlin.contact.paper); arguments are passed on"
    )
    sub.add_parser("validate", help="the repository's validation suite (python -m validation)")
    return parser


def _file_name(text: str) -> str:
    """An argparse type: a FILE name that is not empty (``Path("")`` is the
    current folder, which would be reported as a folder, not a file)."""
    if not text:
        raise argparse.ArgumentTypeError("the file name is empty")
    return text


#: what ``-`` names, as for cat and most commands
_STDIN = Path("/dev/stdin")


def _resolve(file: str) -> Path:
    """A path, a shipped example named instead of a path, or ``-``, the
    standard input."""
    if file == "-":
        if not _STDIN.exists():
            raise ProblemError(
                "FILE: '-' (the standard input) cannot be read by name on this system "
                "(no /dev/stdin); give the path of a file"
            )
        return _STDIN
    path = Path(file)
    if path.exists():
        return path
    try:
        return example_path(file)
    except ProblemError:
        raise ProblemError(
            f"FILE: {file!r} is neither an existing file nor a shipped example "
            f"(shipped: {', '.join(list_examples())})"
        ) from None


def _report(sol: Any, path: Path, with_solution: bool) -> dict[str, Any]:
    p = sol.problem
    out: dict[str, Any] = {
        "file": str(path),
        "problem": {
            "name": p.name,
            "n": p.n,
            "free": int(p.free.sum()),
            "box": p.is_box,
            "symmetric": p.symmetric,
        },
        "status": sol.status.value,
        "success": sol.success,
        "message": sol.message,
        "method": sol.method,
        "iterations": sol.iterations,
        "seconds": sol.seconds,
        "n_active": int(sol.active.sum()),
        "dependent": list(sol.dependent),
        "infeasibility": None
        if sol.infeasibility is None
        else {
            "value": sol.infeasibility.value,
            "violation": sol.infeasibility.violation,
            "rows": list(sol.infeasibility.rows),
            "y": sol.infeasibility.y.tolist(),
        },
        "exhausted": sol.exhausted,
        "residuals": sol.certificate.as_dict(),
    }
    if with_solution:
        out["z"] = sol.z.tolist()
        out["w"] = sol.w.tolist()
        out["active"] = np.flatnonzero(sol.active).tolist()
    return out


def _strict_json(obj: Any) -> Any:
    """NaN and infinities (the residuals of a non-finite iterate) as null,
    so the output is strict JSON."""
    if isinstance(obj, dict):
        return {k: _strict_json(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_strict_json(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def _print(*lines: str) -> None:
    """Print text lines to stdout, with the characters its encoding lacks
    escaped (``\\xe9``), as Python does on stderr: a file name may hold
    any of them (an ASCII locale, a Windows code page; a byte that is not
    UTF-8 is a lone surrogate after :func:`os.fsdecode`), and the report
    must not end in a UnicodeEncodeError."""
    encoding = getattr(sys.stdout, "encoding", None) or "utf-8"
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text.encode(encoding, "backslashreplace").decode(encoding))


def _solve(args: argparse.Namespace) -> int:
    if args.list_examples:
        _print(*(f"{name}\t{example_path(name)}" for name in list_examples()))
        return EXIT_OK
    if args.file is None:
        raise ParameterError("FILE: give a problem file (or --list-examples)")
    path = _resolve(args.file)
    problem = load(path, form=args.form)
    sol = solve(problem, method=args.method, tol=args.tol, max_iter=args.max_iter)
    rep = _report(sol, path, args.solution)
    if args.json:  # JSON escapes every character beyond ASCII
        print(json.dumps(_strict_json(rep), indent=2, allow_nan=False))
        return EXIT_OK if sol.success else EXIT_FAILED
    lines = [f"file: {path}", f"problem: {problem!r}", sol.summary(), f"message: {sol.message}"]
    if args.solution:
        with np.printoptions(precision=12, threshold=sys.maxsize):
            lines += [
                f"z = {sol.z}",
                f"w = {sol.w}",
                f"active = {np.flatnonzero(sol.active).tolist()}",
            ]
    _print(*lines)
    return EXIT_OK if sol.success else EXIT_FAILED


def _clone_root(top: str) -> Path | None:
    """The clone of the repository that holds the current folder: the
    nearest of it and its parents with both the package ``top`` and
    ``binlin`` in it (a folder ``top`` alone may be another project's)."""
    here = Path.cwd()
    for folder in (here, *here.parents):
        if (folder / top).is_dir() and (folder / "binlin").is_dir():
            return folder
    return None


def _delegate(
    module: str, argv: list[str], hint: str, in_clone: bool = False, prog: str | None = None
) -> int:
    """Run ``module.main(argv)``, imported only now (it may be absent).
    ``in_clone``: the module belongs to a clone of the repository, so the
    root of the clone that holds the current folder is searched too (a
    console script does not put it on ``sys.path``). ``prog``: the command
    as typed, passed on to a ``main`` that takes a ``prog`` so that its
    usage and error lines name it."""
    top = module.split(".")[0]
    root = _clone_root(top) if in_clone else None
    if root is not None and str(root) not in sys.path:
        sys.path.insert(0, str(root))
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and (module == exc.name or module.startswith(exc.name + ".")):
            print(f"binlin: {module} is not available: {hint}", file=sys.stderr)
            return EXIT_INPUT
        raise
    if prog is not None and "prog" in inspect.signature(mod.main).parameters:
        rc = mod.main(argv, prog=prog)
    else:
        rc = mod.main(argv)
    return int(rc) if rc is not None else EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``binlin`` command; returns the exit code."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    if args_list and args_list[0] == "paper":
        return _delegate(
            "binlin.contact.paper",
            args_list[1:],
            "this installation has no contact study",
            prog="binlin paper",
        )
    if args_list and args_list[0] == "validate":
        return _delegate(
            "validation.__main__",
            args_list[1:],
            "run it in a clone of the repository, at its root or below "
            "(or python -m validation at the root)",
            in_clone=True,
            prog="binlin validate",
        )
    parser = _parser()
    args = parser.parse_args(args_list)
    if args.command != "solve":
        parser.print_help()
        return EXIT_INPUT
    try:
        return _solve(args)
    except BrokenPipeError:
        # the reader of the output went away (``binlin solve ... | head``):
        # stop quietly, as the Python documentation recommends; the report
        # was not delivered, so not the exit code of a verified solution
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_FAILED
    except (ProblemError, ParameterError) as exc:
        print(f"binlin solve: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except BinlinError as exc:
        print(f"binlin solve: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
