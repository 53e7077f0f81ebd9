r"""The energy-minimisation QP of a symmetric (mixed, box) LCP, and its solvers.

A conservative system (elastic contact, a resistive circuit, holonomic
plasticity) has a symmetric ``M``, and its LCP is the optimality system of a
quadratic programme: the stored energy is minimised subject to the sign
constraints of the zones. This is the mathematical-programming view of
Kalker and van Randen that the paper's section 1 contrasts with its own
pivoting; here it gives an *independent* check of binlin's answers and the
peers of the speed-against-error benchmark.

The mapping
-----------
Write the rows as ``C`` (zones, with bounds ``l <= z_C <= u``; the plain LCP
has ``l = 0``, ``u = inf``) and ``F`` (equality rows, ``w_F = 0``, ``z_F``
free). Split the equality rows by whether they couple to other equality
rows:

* ``F0 = {i in F : M(i, F) = 0}``, *multiplier rows*: ``z_i`` enters no
  equality row, so the row ``w_i = M(i, X) z_X + q_i = 0`` is a linear
  constraint on the other variables, and ``z_i`` is its Lagrange multiplier;
* ``F1 = F \ F0``, *free QP variables*: unconstrained, with their own
  quadratic term.

With ``X = C u F1`` the QP ("keep F1") is

.. math::

    \min_{x}\; \tfrac12 x' M(X, X)\, x + q(X)' x
    \quad\text{s.t.}\quad M(F0, X)\, x + q(F0) = 0,
    \quad l_C \le x_C \le u_C .

Its KKT conditions, with ``y`` the multiplier of the equality (Lagrangian
``f(x) + y'(M(F0,X) x + q(F0))``, the convention of OSQP, qpsolvers and
cvxpy) and ``lambda`` those of the bounds, are

.. math::

    M(X, X) x + M(X, F0)\, y + q(X) = \lambda, \qquad
    \lambda_C \perp \text{bounds}, \qquad \lambda_{F1} = 0,

which is the (M)LCP row by row once ``z = (x, y)`` and ``w = \lambda``:
``M(X, F0) = M(F0, X)'`` because ``M`` is symmetric, and ``M(F0, F0) = 0``
by construction. So ``z_X = x``, ``z_F0 = y``, and ``w = M z + q`` is
recomputed from the original data.

Three forms occur in practice:

* **the contact MLCP** (eq. 9/14), ``M = [[W, 1], [1', 0]]``,
  ``q = (v, -F)``, ``z = (f, -D)``: the equilibrium row has
  ``M(F, F) = 0``, so it is a multiplier row and the QP is

  .. math::  \min_f \tfrac12 f' W f + v' f \quad\text{s.t.}\quad f \ge 0,\; 1'f = F,

  the stored energy; the approach ``D`` is minus the multiplier of the
  equilibrium constraint (``z_F = -D = y``).
* **a positive semidefinite M with free rows** (``M(F, F) != 0``): the free
  variables ``F1`` are unconstrained QP variables, as above.
* **a saddle-point block on the free rows** (modified nodal analysis of a
  circuit: node voltages and source currents, ``M(F1, F1)`` symmetric
  indefinite but non-singular, so ``M(X, X)`` is not positive semidefinite):
  the free variables are eliminated instead,
  ``z_F1 = -M(F1,F1)^{-1} (M(F1, C) z_C + q_F1)``, and the QP is over
  ``z_C`` alone with the Schur complement
  ``H = M(C,C) - M(C,F1) M(F1,F1)^{-1} M(F1,C)`` (the port matrix the
  zones see) and ``c = q_C - M(C,F1) M(F1,F1)^{-1} q_F1``. Its KKT
  conditions are again the MLCP rows, with ``z_F1`` recovered from the
  formula. ``M(F0, F1) = 0`` by the definition of ``F0``, so the equality
  constraints are unchanged.

The first applicable of "keep F1" (``M(X, X)`` positive semidefinite) and
"eliminate F1" (``M(F1, F1)`` non-singular and ``H`` positive
semidefinite) is used; positive semidefiniteness is checked by a Cholesky
factorisation with a shift of ``1e-10 ||.||_inf``. When neither holds the QP
is not convex and a :class:`~binlin.ProblemError` is raised. A
non-symmetric ``M`` has no such QP and is refused with a
:class:`~binlin.ProblemError`.

Solvers
-------
``"osqp"`` (the OSQP library directly), ``"cvxpy-osqp"`` and
``"cvxpy-clarabel"`` (through cvxpy), and ``"qpsolvers-<name>"`` for each
solver qpsolvers finds installed (``daqp``, ``proxqp``, ``quadprog``,
``clarabel``, ``osqp``, ...). OSQP, cvxpy and Clarabel come with the
optional extra ``qp`` (``pip install 'binlin[qp]'``), qpsolvers and its
DAQP, quadprog and ProxQP (the package ``proxsuite``) backends with
``qp-peers``; a missing package raises
:class:`~binlin.MissingDependencyError` with the install command.
quadprog needs a positive definite Hessian; a QP whose ``P`` is singular
(a positive semidefinite ``M``) is refused for it with a
:class:`~binlin.ProblemError`.

A QP with no variables (``k = 0``: every row is free, and each is a
multiplier row or eliminated) has nothing for a backend to solve, and
several backends fail on an empty Hessian with internal messages;
:func:`solve_qp` settles it itself: its equalities read ``q(F0) = 0``.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import sys
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from .arrays import checked_count, checked_real, real_array
from .errors import (
    BinlinError,
    MissingDependencyError,
    NumericalError,
    ParameterError,
    ProblemError,
)
from .flags import check_flag
from .problem import LCP
from .solution import Certificate, certify

__all__ = ["QPForm", "QPResult", "to_qp", "solve_qp", "qp_solvers", "QP_BACKENDS"]

#: the names accepted by :func:`solve_qp` (qpsolvers ones are checked at call time)
QP_BACKENDS = ("osqp", "cvxpy-osqp", "cvxpy-clarabel", "qpsolvers-<name>")

#: dense PSD check up to this many QP variables (beyond it the solver is trusted)
_PSD_CHECK_MAX = 6000


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence the C libraries' own prints (OSQP reports polishing on the
    process's stdout, whatever its ``verbose`` setting)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


def _require(
    module: str, package: str | None = None, extra: str = "qp", feature: str = "binlin.qp"
) -> Any:
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependencyError(package or module, extra, feature) from None


@dataclass(frozen=True, eq=False)
class QPForm:
    r"""The QP of a symmetric LCP (see the module docstring for the mapping).

    Attributes
    ----------
    P : scipy.sparse.csc_matrix, shape (k, k)
        The Hessian: ``M(X, X)``, or the Schur complement ``H`` when the
        free variables are eliminated.
    c : ndarray, shape (k,)
        The linear term.
    A : scipy.sparse.csc_matrix, shape (m, k)
        ``M(F0, X)``: one equality constraint ``A x = b`` per multiplier row.
    b : ndarray, shape (m,)
        ``-q(F0)``.
    lb, ub : ndarray, shape (k,)
        Bounds on ``x`` (``-inf``/``inf`` on free QP variables).
    variables : ndarray of int, shape (k,)
        The rows ``X`` of the LCP that are QP variables.
    multipliers : ndarray of int, shape (m,)
        The rows ``F0`` whose ``z`` is the multiplier of an equality.
    eliminated : ndarray of int
        The rows ``F1`` eliminated by the Schur complement (empty unless
        ``form == "eliminated"``); ``z_F1 = K x + e``.
    K, e : ndarray
        The recovery of the eliminated variables.
    form : str
        ``"direct"`` or ``"eliminated"``.
    problem : LCP
        The original problem.
    """

    P: Any
    c: np.ndarray
    A: Any
    b: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    variables: np.ndarray
    multipliers: np.ndarray
    eliminated: np.ndarray
    K: np.ndarray
    e: np.ndarray
    form: str
    problem: LCP = field(repr=False)

    @property
    def k(self) -> int:
        """Number of QP variables."""
        return int(self.variables.size)

    def objective(self, x: Any) -> float:
        """``1/2 x'Px + c'x``.

        Parameters
        ----------
        x : array_like, shape (k,)
            A point of the QP's variables.

        Returns
        -------
        float

        Raises
        ------
        ProblemError
            For an ``x`` that is not a real vector of length ``k``.
        """
        x = _qp_vector(x, self.k, "x", "QP variables")
        return float(0.5 * x @ (self.P @ x) + self.c @ x)

    def lift(self, x: Any, y: Any) -> np.ndarray:
        """The LCP's ``z`` from the QP primal ``x`` and equality multipliers ``y``.

        Parameters
        ----------
        x : array_like, shape (k,)
            The QP's variables (NaN where a solver gave no point).
        y : array_like, shape (m,), or None
            The multipliers of ``A x = b``; None where a solver gave none
            (their rows of ``z`` are then NaN).

        Returns
        -------
        ndarray, shape (n,)

        Raises
        ------
        ProblemError
            For an ``x`` or ``y`` that is not a real vector of its length.
        """
        x = _qp_vector(x, self.k, "x", "QP variables")
        if y is not None:
            y = _qp_vector(y, self.multipliers.size, "y", "equality multipliers")
        z = np.zeros(self.problem.n)
        z[self.variables] = x
        if self.multipliers.size:
            z[self.multipliers] = np.nan if y is None else y
        if self.eliminated.size:
            z[self.eliminated] = self.K @ x + self.e
        return z


def _qp_vector(x: Any, size: int, name: str, what: str) -> np.ndarray:
    """``x`` as a float vector of ``size`` entries, one per QP variable or
    multiplier (NaN allowed: a failed solve's point)."""
    arr = real_array(x, name, f"a vector of {size} {what}", copy=False)
    if arr.shape != (size,):
        raise ProblemError(f"{name}: expected a vector of {size} {what}, got shape {arr.shape}")
    return arr


def _shifted_cholesky_ok(P: np.ndarray, sign: float) -> bool:
    """Cholesky of ``P + sign 1e-10 ||P||_inf I`` succeeds (dense)."""
    if P.shape[0] == 0:
        return True
    shift = 1e-10 * max(float(np.abs(P).sum(axis=1).max()), np.finfo(float).tiny)
    try:
        np.linalg.cholesky(P + sign * shift * np.eye(P.shape[0]))
    except np.linalg.LinAlgError:
        return False
    return True


def _is_psd(P: np.ndarray) -> bool:
    """Cholesky of ``P + 1e-10 ||P||_inf I`` succeeds (dense; trusted beyond
    ``_PSD_CHECK_MAX``)."""
    return P.shape[0] > _PSD_CHECK_MAX or _shifted_cholesky_ok(P, 1.0)


def _is_pd(P: np.ndarray) -> bool:
    """Cholesky of ``P - 1e-10 ||P||_inf I`` succeeds: ``P`` is positive
    definite with a margin. A plain Cholesky is not enough, since rounding
    leaves a singular ``P`` a last pivot of about ``sqrt(eps ||P||)``, on
    which quadprog returns a wrong answer it reports as found."""
    return _shifted_cholesky_ok(P, -1.0)


def to_qp(problem: LCP, check_convex: bool = True) -> QPForm:
    """The QP whose optimality conditions are the LCP ``problem``.

    Parameters
    ----------
    problem : LCP
        Must have a symmetric ``M``.
    check_convex : bool
        Check positive semidefiniteness of the Hessian (dense Cholesky with
        a shift ``1e-10 ||.||_inf``, skipped above 6000 variables); without
        the check the "keep F1" form is always used.

    Raises
    ------
    ProblemError
        If ``M`` is not symmetric, or the QP is not convex in either form.
    ParameterError
        For a ``check_convex`` that is not a bool.
    """
    if not isinstance(problem, LCP):
        raise ProblemError(f"problem: expected a binlin.LCP, got {type(problem).__name__}")
    if not problem.symmetric:
        raise ProblemError(
            "problem: M is not symmetric, so the LCP is not the optimality system of a QP "
            "(binlin.qp needs a conservative system); solve it with binlin.solve instead"
        )
    op = problem.operator
    free = np.flatnonzero(problem.free)
    couples = np.any(op.block(free, free) != 0.0, axis=1) if free.size else np.zeros(0, dtype=bool)
    F0, F1 = free[~couples], free[couples]
    C = np.flatnonzero(~problem.free)
    X = np.setdiff1d(np.arange(problem.n), F0)
    P = op.block(X, X)
    P = 0.5 * (P + P.T)  # exact symmetry for the solvers' upper-triangle reads
    Xv, F1_out, K, e, kind = (
        X,
        np.zeros(0, dtype=np.int64),
        np.zeros((0, X.size)),
        np.zeros(0),
        "direct",
    )
    c = problem.q[X].copy()
    if check_flag(check_convex, "check_convex") and not _is_psd(P):
        if F1.size == 0:
            raise ProblemError(
                "problem: M restricted to the zones is not positive semidefinite, so the energy QP "
                "is not convex; binlin.qp applies to conservative systems only"
            )
        M11 = op.block(F1, F1)
        M1C = op.block(F1, C)
        try:
            if np.linalg.cond(M11) > 1e12:  # numerically singular: elimination would be garbage
                raise np.linalg.LinAlgError
            K = -np.linalg.solve(M11, M1C)  # z_F1 = K z_C + e
            e = -np.linalg.solve(M11, problem.q[F1])
        except np.linalg.LinAlgError:
            raise ProblemError(
                "problem: the energy QP is not convex with the free variables kept, and their "
                "block M(F1, F1) is singular, so they cannot be eliminated either"
            ) from None
        H = op.block(C, C) + M1C.T @ K
        H = 0.5 * (H + H.T)
        if not _is_psd(H):
            raise ProblemError(
                "problem: neither M(X, X) nor the Schur complement on the zones is positive "
                "semidefinite, so the energy QP is not convex; binlin.qp applies to conservative "
                "systems only"
            )
        P, c = H, problem.q[C] + M1C.T @ e
        Xv, F1_out, kind = C, F1, "eliminated"
    A = op.block(F0, Xv) if F0.size else np.zeros((0, Xv.size))
    return QPForm(
        P=sp.csc_matrix(P),
        c=c,
        A=sp.csc_matrix(A),
        b=-problem.q[F0],
        lb=problem.lower[Xv].copy(),
        ub=problem.upper[Xv].copy(),
        variables=Xv,
        multipliers=F0,
        eliminated=F1_out,
        K=K,
        e=e,
        form=kind,
        problem=problem,
    )


@dataclass(frozen=True, eq=False)
class QPResult:
    """A QP solution mapped back to the LCP.

    Attributes
    ----------
    z, w : ndarray
        The LCP pair; ``w = M z + q`` recomputed from the original data.
        NaN where the backend returns no point: OSQP reporting
        infeasibility, non-convexity or no solve (its ``x`` is then a
        placeholder, which OSQP 1.x stores as the finite ``2143289344.0``),
        cvxpy without a solution, a qpsolvers backend that finds none
        (qpsolvers' ``x`` is then no solution), a QP with no variables
        whose equalities contradict. OSQP and cvxpy keep the last iterate
        at an iteration or time limit.
    objective : float
        ``1/2 z'Mz + q'z`` at the returned ``z`` (computed here from the
        original data, not the solver's claim); the QP objective
        ``1/2 x'Px + c'x`` when the equalities hold (up to a constant for the
        eliminated form). NaN with ``z``.
    status : str
        The backend's own status: OSQP's (``"solved"``, ``"primal
        infeasible"``, ...); cvxpy's for ``"cvxpy-*"`` (``"optimal"``,
        ``"infeasible"``, ..., ``"solver_error"`` where cvxpy reports the
        backend failing); for ``"qpsolvers-*"`` the solver's own status as
        qpsolvers passes it on (Clarabel ``"Solved"``, OSQP ``"solved"``,
        ProxQP ``"PROXQP_SOLVED"``, ...), or qpsolvers' ``"found"`` /
        ``"not found"`` where it passes none on (DAQP, whose exit flag it
        drops, and quadprog). ``"no QP variables: solved"`` or ``"no QP
        variables: infeasible"`` when binlin settles a QP with no variables
        itself (no backend is called).
    solved : bool
        The backend's claim of an optimal solution (OSQP ``"solved"``,
        cvxpy ``"optimal"``, qpsolvers' ``found``), with a finite ``z``.
        binlin does not check the claim here: :attr:`certificate` judges
        the point against the original LCP, equality rows included, and a
        backend may claim a point that fails it (DAQP claims one on
        contradictory equality rows), so ``solved and certificate.ok`` is
        a verified answer. The claim is kept apart from the check so that a
        peer's false claim stays visible.
    solver : str
        The backend name, as passed to :func:`solve_qp`.
    settings : dict
        The settings passed to the backend.
    seconds : float
        Wall time of the backend call (set-up and solve, with cvxpy's
        compilation), excluding binlin's conversion; 0 when no backend is
        called.
    solver_seconds : float or None
        The solve time the solver reports, where it reports one.
    certificate : Certificate
        binlin's certificate of ``z`` against the original LCP.
    problem : LCP
        The original LCP (``form.problem``), the one ``certificate`` judges.
    """

    z: np.ndarray
    w: np.ndarray
    objective: float
    status: str
    solved: bool
    solver: str
    settings: dict
    seconds: float
    solver_seconds: float | None
    certificate: Certificate
    problem: LCP = field(repr=False)

    def __repr__(self) -> str:
        return (
            f"QPResult(solver={self.solver!r}, status={self.status!r}, "
            f"objective={self.objective:.6g}, "
            f"seconds={self.seconds:.3g}, certificate_ok={self.certificate.ok})"
        )


def qp_solvers() -> list[str]:
    """The backends usable on this machine (``solve_qp``'s ``solver`` names)."""
    out = []
    for mod, names in (("osqp", ["osqp"]),):
        try:
            importlib.import_module(mod)
            out += names
        except ImportError:
            pass
    try:
        cp = importlib.import_module("cvxpy")
        inst = cp.installed_solvers()
        out += [f"cvxpy-{s.lower()}" for s in ("OSQP", "CLARABEL") if s in inst]
    except ImportError:
        pass
    try:
        qps = importlib.import_module("qpsolvers")
        out += [f"qpsolvers-{s}" for s in sorted(qps.available_solvers) if s in _QPSOLVERS_OK]
    except ImportError:
        pass
    return out


#: qpsolvers backends that accept a general QP with equalities and bounds, with
#: the pip package and the binlin extra that install each (scs and highs are
#: left out: a conic / LP-first code is not a QP peer here)
_QPSOLVERS_OK = {
    "clarabel": ("clarabel", "qp"),
    "daqp": ("daqp", "qp-peers"),
    "osqp": ("osqp", "qp"),
    "proxqp": ("proxsuite", "qp-peers"),
    "quadprog": ("quadprog", "qp-peers"),
    # no extra holds these: qp-peers brings qpsolvers, the package the solver
    "piqp": ("piqp", "qp-peers"),
    "qpalm": ("qpalm", "qp-peers"),
    "cvxopt": ("cvxopt", "qp-peers"),
    "gurobi": ("gurobipy", "qp-peers"),
    "mosek": ("Mosek", "qp-peers"),
}


#: the tolerance settings of the backends solve_qp offers (OSQP, Clarabel, DAQP,
#: ProxQP, PIQP, QPALM, CVXOPT; one name means the same kind of quantity in each):
#: a backend given a negative or NaN one refuses it, ignores it, or iterates to
#: its limit (ProxQP spends a minute on a 2x2 at ``eps_abs=-1``)
_TOLERANCES = frozenset(
    {
        "eps_abs",
        "eps_prim_inf",
        "eps_primal_inf",
        "eps_dual_inf",
        "eps_duality_gap_abs",
        "eps_abs_in",
        "tol_gap_abs",
        "tol_feas",
        "tol_infeas_abs",
        "tol_ktratio",
        "reduced_tol_gap_abs",
        "reduced_tol_feas",
        "reduced_tol_infeas_abs",
        "reduced_tol_ktratio",
        "primal_tol",
        "dual_tol",
        "zero_tol",
        "pivot_tol",
        "progress_tol",
        "abstol",
        "feastol",
    }
)
#: relative tolerances, which may be 0: the absolute one then decides alone
#: (ProxQP's default ``eps_rel`` is 0)
_RELATIVE_TOLERANCES = frozenset(
    {
        "eps_rel",
        "eps_duality_gap_rel",
        "eps_rel_in",
        "tol_gap_rel",
        "tol_infeas_rel",
        "reduced_tol_gap_rel",
        "reduced_tol_infeas_rel",
        "reltol",
    }
)
#: iteration limits of the same backends
_ITERATION_LIMITS = frozenset(
    {"max_iter", "max_iter_in", "inner_max_iter", "iter_limit", "maxiters"}
)


def _check_settings(settings: dict) -> None:
    """Refuse a tolerance or iteration limit no backend can honour, before the
    call, with the same error whichever backend is named.

    Raises
    ------
    ParameterError
        Naming the setting: a tolerance that is not a finite number > 0
        (>= 0 for a relative one), an iteration limit that is not an
        integer >= 1.
    """
    for name, value in settings.items():
        if name in _TOLERANCES:
            checked_real(name, value, 0.0, open_low=True)
        elif name in _RELATIVE_TOLERANCES:
            checked_real(name, value, 0.0)
        elif name in _ITERATION_LIMITS:
            checked_count(value, 1, name)


def _stack_box(form: QPForm) -> tuple[Any, np.ndarray, np.ndarray]:
    """OSQP's single constraint block ``l <= [A; I] x <= u``."""
    k = form.k
    A = sp.vstack([form.A, sp.identity(k, format="csc")], format="csc")
    lo = np.concatenate([form.b, form.lb])
    up = np.concatenate([form.b, form.ub])
    return A, lo, up


#: OSQP statuses (0.6 and 1.x) after which its x and y are an iterate; after the
#: others (infeasible, non-convex, unsolved) they hold OSQP_NAN, which OSQP 1.x
#: stores as the finite 2143289344.0 (the integer 0x7fc00000 converted, not
#: reinterpreted), so they must not be read as a point
_OSQP_POINT = frozenset(
    {
        "solved",
        "solved inaccurate",
        "maximum iterations reached",
        "run time limit reached",
        "interrupted",
    }
)


def _solve_osqp(
    form: QPForm, settings: dict
) -> tuple[np.ndarray, np.ndarray | None, str, bool, float | None]:
    osqp = _require("osqp")
    A, lo, up = _stack_box(form)
    opts = {"verbose": False, **settings}
    s = osqp.OSQP()
    s.setup(P=sp.triu(form.P, format="csc"), q=form.c, A=A, l=lo, u=up, **opts)
    r = s.solve(raise_error=False)  # a failed solve is a status, not an exception
    status = str(r.info.status)
    seconds = float(r.info.setup_time + r.info.solve_time)
    if status not in _OSQP_POINT or r.x is None:
        return np.full(form.k, np.nan), None, status, False, seconds
    y = None if r.y is None else np.asarray(r.y)[: form.A.shape[0]]
    return np.asarray(r.x, dtype=float), y, status, status == "solved", seconds


def _solve_cvxpy(form: QPForm, backend: str, settings: dict):
    cp = _require("cvxpy")
    # cvxpy reports a backend it cannot import as a solver failure: name the package instead
    _require(backend, feature=f"binlin.qp solver 'cvxpy-{backend}'")
    x = cp.Variable(form.k)
    cons = []
    eq = None
    if form.A.shape[0]:
        eq = form.A @ x == form.b
        cons.append(eq)
    lo_rows = np.flatnonzero(np.isfinite(form.lb))
    up_rows = np.flatnonzero(np.isfinite(form.ub))
    if lo_rows.size:
        cons.append(x[lo_rows] >= form.lb[lo_rows])
    if up_rows.size:
        cons.append(x[up_rows] <= form.ub[up_rows])
    obj = 0.5 * cp.quad_form(x, cp.psd_wrap(form.P)) + form.c @ x
    prob = cp.Problem(cp.Minimize(obj), cons)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            prob.solve(solver=backend.upper(), **settings)
        except cp.error.SolverError as exc:
            if exc.args and isinstance(exc.args[0], Exception):
                # cvxpy wraps an exception the backend raised at set-up (it refused
                # a setting or the data): solve_qp tells which by a retry
                raise
            # cvxpy raises over the backend's error status: a status, as for the others
            return np.full(form.k, np.nan), None, "solver_error", False, None
    status = str(prob.status)
    st = prob.solver_stats.solve_time
    seconds = None if st is None else float(st)
    if x.value is None:  # no solution: the duals are then an infeasibility certificate
        return np.full(form.k, np.nan), None, status, False, seconds
    y = (
        None
        if eq is None or eq.dual_value is None
        else np.asarray(eq.dual_value, dtype=float).ravel()
    )
    return np.asarray(x.value, dtype=float), y, status, status == "optimal", seconds


def _solve_qpsolvers(form: QPForm, name: str, settings: dict):
    feature = f"binlin.qp solver 'qpsolvers-{name}'"
    qps = _require("qpsolvers", extra="qp-peers", feature=feature)
    if name not in qps.available_solvers:
        raise MissingDependencyError(*_QPSOLVERS_OK[name], feature)
    dense = name in ("quadprog", "daqp")
    P = form.P.toarray() if dense else form.P
    A = form.A.toarray() if dense else form.A
    has_eq = form.A.shape[0] > 0
    lb = np.where(np.isfinite(form.lb), form.lb, -np.inf)
    ub = np.where(np.isfinite(form.ub), form.ub, np.inf)
    if name == "quadprog":
        if not _is_pd(P):
            raise ProblemError(
                "problem: the QP solver 'qpsolvers-quadprog' needs a positive definite P, and "
                "the Hessian of this QP is not (an eigenvalue below 1e-10 ||P||_inf); use "
                "another solver, e.g. 'qpsolvers-daqp', 'qpsolvers-clarabel' or 'osqp'"
            )
        # quadprog rejects infinite bounds: pass finite ones as inequalities
        G_rows, h = [], []
        for rows, sign, bnd in (
            (np.flatnonzero(np.isfinite(lb)), -1.0, lb),
            (np.flatnonzero(np.isfinite(ub)), 1.0, ub),
        ):
            if rows.size:
                E = np.zeros((rows.size, form.k))
                E[np.arange(rows.size), rows] = sign
                G_rows.append(E)
                h.append(sign * bnd[rows])
        G = np.vstack(G_rows) if G_rows else None
        hv = np.concatenate(h) if h else None
        qp = qps.Problem(P, form.c, G, hv, A if has_eq else None, form.b if has_eq else None)
    else:
        qp = qps.Problem(
            P, form.c, None, None, A if has_eq else None, form.b if has_eq else None, lb, ub
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = qps.solve_problem(qp, solver=name, **settings)
    found = sol.x is not None and bool(sol.found)
    if not found:  # qpsolvers' x is then no solution (its solve_qp returns None)
        return np.full(form.k, np.nan), None, _own_status(sol, found), False, None
    y = None if not has_eq or sol.y is None else np.asarray(sol.y, dtype=float)
    return np.asarray(sol.x, dtype=float), y, _own_status(sol, found), True, None


def _own_status(sol: Any, found: bool) -> str:
    """The solver's own status from a qpsolvers solution's extras (``status``:
    Clarabel, CVXOPT, Gurobi; ``info.status``: OSQP, ProxQP, PIQP, QPALM), or
    qpsolvers' verdict where it passes none on (DAQP, quadprog)."""
    extras = sol.extras if isinstance(sol.extras, dict) else {}
    own = extras.get("status", getattr(extras.get("info"), "status", None))
    if own is None:
        return "found" if found else "not found"
    return str(getattr(own, "name", own))  # an enum's bare name: PROXQP_SOLVED


def _runs(run: Any) -> bool:
    """Whether the backend call ``run`` succeeds with no settings."""
    try:
        run({})
    except Exception:  # any failure: the settings were not the cause
        return False
    return True


def solve_qp(problem: LCP | QPForm, solver: str = "osqp", **settings: Any) -> QPResult:
    r"""Solve the energy QP of a symmetric LCP and map the answer back.

    Parameters
    ----------
    problem : LCP or QPForm
        A symmetric (mixed, box) LCP, or its :func:`to_qp` form (to reuse the
        conversion across solvers and tolerances).
    solver : str
        ``"osqp"``, ``"cvxpy-osqp"``, ``"cvxpy-clarabel"`` or
        ``"qpsolvers-<name>"`` (see :func:`qp_solvers`).
    **settings
        Passed to the backend unchanged (for OSQP ``eps_abs``, ``eps_rel``,
        ``max_iter``, ``polishing``; for Clarabel ``tol_gap_abs``,
        ``tol_gap_rel``, ``tol_feas``; ...). The tolerances and iteration
        limits of the backends offered here (OSQP, Clarabel, DAQP, ProxQP,
        PIQP, QPALM, CVXOPT) are checked first, whichever backend is named:
        ``eps_abs``, ``eps_prim_inf``, ``eps_primal_inf``,
        ``eps_dual_inf``, ``eps_duality_gap_abs``, ``eps_abs_in``,
        ``tol_gap_abs``, ``tol_feas``, ``tol_infeas_abs``, ``tol_ktratio``
        (and their ``reduced_`` forms), ``primal_tol``, ``dual_tol``,
        ``zero_tol``, ``pivot_tol``, ``progress_tol``, ``abstol`` and
        ``feastol`` must be finite and > 0; the relative ones
        (``eps_rel``, ``eps_duality_gap_rel``, ``eps_rel_in``,
        ``tol_gap_rel``, ``tol_infeas_rel`` and their ``reduced_`` forms,
        ``reltol``) finite and >= 0; ``max_iter``, ``max_iter_in``,
        ``inner_max_iter``, ``iter_limit`` and ``maxiters`` integers >= 1.

    Returns
    -------
    QPResult
        Frozen: ``z``, ``w = M z + q``, the objective, the solver's status
        and timings, and binlin's certificate of ``z``. A QP with no
        variables (every row free, each a multiplier row or eliminated) is
        settled here without calling the backend, which need not be
        installed: its equalities read ``q(F0) = 0``, so it is solved when
        they hold (the multipliers ``z_F0`` are then arbitrary and set to
        0, the least-norm choice; eliminated rows are recovered), else
        infeasible with ``z`` NaN.

    Raises
    ------
    ProblemError
        For a non-symmetric ``M`` or a non-convex QP, or for
        ``"qpsolvers-quadprog"`` when the Hessian ``P`` is not positive
        definite (quadprog needs it; a singular ``P`` makes it fail or return
        a wrong answer as found).
    MissingDependencyError
        If the backend's package is not installed.
    ParameterError
        For a solver that is not a name above (``"qpsolvers-<name>"``
        takes ``clarabel``, ``daqp``, ``osqp``, ``proxqp``, ``quadprog``,
        ``piqp``, ``qpalm``, ``cvxopt``, ``gurobi`` and ``mosek``), or
        a tolerance or iteration limit out of the range above (naming it),
        or settings the backend refuses (it fails with them and succeeds
        without them).
    NumericalError
        If the backend fails, also without the settings.

    Examples
    --------
    >>> import binlin
    >>> from binlin.qp import solve_qp
    >>> p = binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0])
    >>> r = solve_qp(p, "osqp", eps_abs=1e-10, eps_rel=1e-10)
    >>> r.z.round(6).tolist(), r.status
    ([1.333333, 2.333333], 'solved')
    """
    if not isinstance(solver, str):
        raise ParameterError(
            f"solver: expected the name of a QP solver (one of {', '.join(QP_BACKENDS)}), "
            f"got {type(solver).__name__} {solver!r}"
        )
    form = problem if isinstance(problem, QPForm) else to_qp(problem)
    if solver == "osqp":
        run = lambda opts: _solve_osqp(form, opts)  # noqa: E731
    elif solver in ("cvxpy-osqp", "cvxpy-clarabel"):
        run = lambda opts: _solve_cvxpy(form, solver.split("-", 1)[1], opts)  # noqa: E731
    elif solver.startswith("qpsolvers-") and solver[len("qpsolvers-") :] in _QPSOLVERS_OK:
        run = lambda opts: _solve_qpsolvers(form, solver.split("-", 1)[1], opts)  # noqa: E731
    else:
        peers = ", ".join(_QPSOLVERS_OK)
        raise ParameterError(
            f"solver: unknown QP solver {solver!r}; choose one of {', '.join(QP_BACKENDS)} "
            f"(qpsolvers-<name> with a name among {peers})"
        )
    _check_settings(settings)
    if form.k == 0:
        return _without_variables(form, solver, settings)
    with _quiet_stdout():
        t0 = time.perf_counter()
        try:
            x, y, status, solved, solver_seconds = run(settings)
        except BinlinError:
            raise
        except Exception as exc:  # each backend has its own types for this
            what = f"{type(exc).__name__}: {exc}"
            # the exception does not say whether a setting or the problem is at fault
            # (qpsolvers' own ProblemError, OSQPException 2): blame the settings only if
            # the backend succeeds without them
            if settings and _runs(run):
                raise ParameterError(
                    f"settings: the QP solver {solver!r} refused {sorted(settings)} ({what}); "
                    "see that solver's documentation for its setting names and ranges"
                ) from exc
            raise NumericalError(f"solver: the QP solver {solver!r} failed ({what})") from exc
        seconds = time.perf_counter() - t0
    return _result(form, form.lift(x, y), status, solved, solver, settings, seconds, solver_seconds)


def _without_variables(form: QPForm, solver: str, settings: dict) -> QPResult:
    """The result of a QP with no variables: its equalities ``A x = b`` read
    ``b = 0`` (``q = 0`` on the multiplier rows); any multipliers satisfy
    them then, none otherwise. Eliminated free rows are recovered as usual."""
    feasible = not np.any(form.b)
    if feasible:
        z = form.lift(np.zeros(0), np.zeros(form.multipliers.size))
    else:
        z = np.full(form.problem.n, np.nan)
    status = f"no QP variables: {'solved' if feasible else 'infeasible'}"
    return _result(form, z, status, feasible, solver, settings, 0.0, None)


def _result(
    form: QPForm,
    z: np.ndarray,
    status: str,
    solved: bool,
    solver: str,
    settings: dict,
    seconds: float,
    solver_seconds: float | None,
) -> QPResult:
    """The :class:`QPResult` of the LCP point ``z`` (NaN where there is none)."""
    p = form.problem
    finite = bool(np.all(np.isfinite(z)))
    w = p.operator.matvec(z) + p.q if finite else np.full(p.n, np.nan)
    objective = float(0.5 * z @ (w + p.q)) if finite else float("nan")
    for arr in (z, w):
        arr.setflags(write=False)
    return QPResult(
        z=z,
        w=w,
        objective=objective,
        status=status,
        solved=solved and finite,
        solver=solver,
        settings=dict(settings),
        seconds=seconds,
        solver_seconds=solver_seconds,
        certificate=certify(p, z, w=w if finite else None),
        problem=p,
    )
