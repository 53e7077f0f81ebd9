"""binlin: exact, verified solvers for systems with binary nonlinearities.

Every zone of a discrete model obeys one of two linear laws (in contact or
not, a diode on or off, a wire elastic or yielding); binlin finds the one
consistent choice. Mathematically: the linear complementarity problem

    w = M z + q,   z >= 0,   w >= 0,   z' w = 0,

with optional equality rows (mixed LCP) and box bounds (three-branch
zones), solved by the pivot method of Allwood's paper (full re-solve,
storage matrix, Schur complement) and faster kernels, and verified against
the original data before success is reported.
"""

from .engine.driver import METHODS, solve, solve_lcp
from .engine.sequence import Sweep
from .errors import (
    BinlinError,
    MissingDependencyError,
    NumericalError,
    ParameterError,
    ProblemError,
    SolveError,
)
from .farkas import Infeasibility, check_infeasibility, find_infeasibility
from .operators import (
    AbstractOperator,
    BorderedOperator,
    DenseOperator,
    SparseOperator,
    as_operator,
    dottest,
)
from .problem import LCP
from .solution import DEFAULT_TOL, Certificate, IterationRecord, Solution, Status, check_lcp
from .system import BinarySystem

__version__ = "0.1.0"

#: domain and tool subpackages, imported on first access (``binlin.contact``)
_SUBMODULES = ("contact", "circuits", "plasticity", "io", "qp", "testing", "engine")


def __getattr__(name: str):
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "LCP",
    "BinarySystem",
    "solve",
    "solve_lcp",
    "Sweep",
    "check_lcp",
    "Infeasibility",
    "check_infeasibility",
    "find_infeasibility",
    "METHODS",
    "Solution",
    "Status",
    "Certificate",
    "IterationRecord",
    "DEFAULT_TOL",
    "AbstractOperator",
    "DenseOperator",
    "SparseOperator",
    "BorderedOperator",
    "as_operator",
    "dottest",
    "BinlinError",
    "ProblemError",
    "ParameterError",
    "MissingDependencyError",
    "NumericalError",
    "SolveError",
]
