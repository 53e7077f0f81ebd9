r"""A proof that a problem has no solution: a Farkas certificate.

Every solution ``z`` (with ``w = M z + q``) satisfies ``l <= z <= u`` on the
zones and the sign conditions of its rows: ``w_i = 0`` on an equality row
and on a zone with no finite bound, ``w_i >= 0`` on a zone whose upper
bound is infinite (``z_i`` at its lower bound, or ``w_i = 0``), ``w_i <= 0``
on one whose lower bound is infinite, no sign on a zone with both bounds
finite. Multipliers ``y`` of the rows with the same signs (``y_i >= 0``,
``<= 0``, free, and ``0`` for the zones with both bounds finite) give
``y' w >= 0``. With ``v = M' y``,

.. math::

    y' w = v' z + q' y \le \varphi(y) = q' y + \sum_i \max(v_i l_i,\, v_i u_i),

provided ``v_i <= 0`` where ``u_i`` is infinite (the term is then
``v_i l_i``), ``v_i >= 0`` where ``l_i`` is (``v_i u_i``), and ``v_i = 0``
on the equality rows and the zones with no finite bound (terms with
``v_i = 0`` count 0). So ``phi(y) < 0`` proves that the problem
has no solution: Farkas' lemma for the linear system that every solution
satisfies. For the plain LCP the conditions read ``y >= 0``, ``M' y <= 0``,
``q' y < 0``.

For a symmetric positive semidefinite ``M`` such a ``y`` exists whenever
there is no solution: the problem is then the optimality condition of the
convex QP ``min 1/2 z'Mz + q'z`` over the box, which has no minimiser only
if it is unbounded below along a direction ``d`` of the box's recession
cone with ``M d = 0`` and ``q' d < 0`` (Frank and Wolfe), and ``y = d``
satisfies every condition above. For other matrices a problem can have no
solution and no such ``y``: finding none proves nothing.

:func:`find_infeasibility` looks for ``y`` by linear programming (scipy's
HiGHS): minimise ``phi(y)`` over ``-1 <= y <= 1`` with the conditions as
constraints. The LP holds all of ``M``, so it is tried only up to
``MAX_ENTRIES`` entries. Its answer is kept only if
:func:`check_infeasibility`, recomputed from the original data, passes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import scipy.sparse as sp

from .arrays import frozen, real_array
from .errors import ProblemError
from .operators import GATHER_PIECE
from .problem import ReadOnlyArrays

__all__ = ["Infeasibility", "check_infeasibility", "find_infeasibility", "search", "MAX_ENTRIES"]

#: entries of a dense ``M`` (``n^2``) up to which :func:`find_infeasibility`
#: builds its LP: HiGHS took 0.9 s on a dense ``M`` of 500 rows and 10 s on
#: one of 1000
MAX_ENTRIES = 250_000
#: ... and stored entries of a sparse ``M`` (a tridiagonal one of 300,000:
#: 0.6 s)
MAX_STORED = 2_000_000
#: entries of a dense ``M`` up to which its rows are scanned for a
#: single-row certificate (one pass, in pieces)
MAX_SCAN = 400_000_000


@dataclass(frozen=True, eq=False)
class Infeasibility(ReadOnlyArrays):
    r"""A Farkas certificate ``y`` and its check against the original data.

    Attributes
    ----------
    y : ndarray
        Multipliers of the rows (see the module docstring for their signs).
    value : float
        ``phi(y)`` divided by the sum of the sizes of its terms,
        ``|q|'|y| + sum_i |v_i| max(|l_i|, |u_i|)`` over the finite bounds
        (``|v_i| |l_i|`` or ``|v_i| |u_i|`` for a zone with one): in
        ``[-1, 0)`` for a certificate.
    violation : float
        The largest violation of a sign condition on ``v = M' y``, each
        relative to ``(|M|' |y|)_i``, the size of the terms of ``v_i`` (what
        rounding leaves there is a few machine epsilons of it).
    tol : float
        The tolerance of the check.

    Notes
    -----
    ``ok``: ``value < -tol`` and ``violation <= tol``. A certificate within
    the tolerance proves, to that tolerance, that no solution exists: a
    ``v_i`` that is positive by rounding would allow a solution with ``z_i``
    of about ``1 / violation`` times the data's scale.
    """

    y: np.ndarray
    value: float
    violation: float
    tol: float

    read_only: ClassVar[tuple[str, ...]] = ("y",)

    def __post_init__(self) -> None:
        y = real_array(self.y, "y", "a vector of multipliers", copy=False)
        if y.ndim != 1:
            raise ProblemError(f"y: expected a vector of multipliers, got shape {y.shape}")
        object.__setattr__(self, "y", frozen(y))

    @property
    def ok(self) -> bool:
        """Whether the certificate proves that there is no solution."""
        return bool(self.value < -self.tol and self.violation <= self.tol)

    @property
    def rows(self) -> tuple[int, ...]:
        """The rows whose conditions conflict: where ``y`` is not zero (a
        single row for an empty row with ``q_i < 0``)."""
        return tuple(int(i) for i in np.flatnonzero(self.y))

    def __str__(self) -> str:
        verdict = "proves there is no solution" if self.ok else "does not hold"
        rows = ", ".join(map(str, self.rows[:10])) + (", ..." if len(self.rows) > 10 else "")
        return (
            f"Farkas certificate ({verdict}): phi(y) = {self.value:.2e} of its terms, "
            f"sign violation {self.violation:.2e} (tol {self.tol:.0e}); rows {rows}"
        )


def _row_signs(problem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Masks of the rows whose ``w`` is ``>= 0`` (upper bound infinite), ``<= 0``
    (lower bound infinite), ``= 0`` (equality rows, zones with no finite
    bound) and of any sign (both bounds finite)."""
    lo = np.where(problem.free, -np.inf, problem.lower)
    up = np.where(problem.free, np.inf, problem.upper)
    fin_lo, fin_up = np.isfinite(lo), np.isfinite(up)
    return fin_lo & ~fin_up, ~fin_lo & fin_up, ~fin_lo & ~fin_up, fin_lo & fin_up


def _one_sided_bounds(problem, ge: np.ndarray, le: np.ndarray) -> np.ndarray:
    """The finite bound of each zone with one (``l_i`` where ``w_i >= 0``,
    ``u_i`` where ``w_i <= 0``), 0 elsewhere: over the bounds, ``v_i z_i``
    is at most ``v_i`` times it."""
    b = np.zeros(problem.n)
    b[ge] = problem.lower[ge]
    b[le] = problem.upper[le]
    return b


def _matrix(problem):
    """``M`` whole: a scipy CSR matrix for a sparse operator, else dense."""
    op, every = problem.operator, np.arange(problem.n)
    return op.sparse_block(every, every).tocsr() if op.sparse else op.to_dense()


def _products(M, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``v = M' y`` and the size of its terms, ``|M|' |y|``."""
    return np.asarray(M.T @ y).ravel(), np.asarray(abs(M).T @ np.abs(y)).ravel()


def _check(problem, y: np.ndarray, v: np.ndarray, terms: np.ndarray, tol: float) -> Infeasibility:
    """The certificate ``y`` judged with ``v = M' y`` and ``terms = |M|' |y|``."""
    ge, le, eq, box = _row_signs(problem)
    wrong = np.zeros(problem.n)
    wrong[ge] = np.maximum(v[ge], 0.0)
    wrong[le] = np.maximum(-v[le], 0.0)
    wrong[eq] = np.abs(v[eq])
    sign_y = (y[ge] >= 0).all() and (y[le] <= 0).all() and (y[box] == 0).all()
    # on its own terms, subnormal ones too (wrong <= terms, so 0 where they
    # vanish): floored at the smallest normal number, M = 1e-320 read as 0
    # and the certificate passed for a positive definite M
    ratio = np.divide(wrong, terms, out=np.zeros(problem.n), where=terms > 0)
    violation = float(ratio.max(initial=0.0)) if sign_y else np.inf
    b = _one_sided_bounds(problem, ge, le)
    lo, up, vb = problem.lower[box], problem.upper[box], v[box]
    phi = float(problem.q @ y + v @ b + np.maximum(vb * lo, vb * up).sum())
    size = float(
        np.abs(problem.q) @ np.abs(y)
        + np.abs(v) @ np.abs(b)
        + (np.abs(vb) * np.maximum(-lo, up)).sum()
    )
    value = phi / size if size > 0 else 0.0
    return Infeasibility(y=y, value=value, violation=violation, tol=float(tol))


def _checked(problem, tol) -> tuple[Any, float]:
    """``problem`` as an LCP (a BinarySystem converted) and ``tol`` checked."""
    from .problem import as_lcp
    from .solution import checked_tol

    return as_lcp(problem), checked_tol(tol)


def check_infeasibility(problem, y, tol: float = 1e-9) -> Infeasibility:
    """Check a Farkas certificate ``y`` against the original data.

    Parameters
    ----------
    problem : LCP or BinarySystem
    y : array_like, shape (n,), or Infeasibility
        Multipliers of the rows, or a certificate whose ``y`` is checked
        again (``solution.infeasibility``, on this or another problem).
    tol : float
        Relative tolerance of the check, in ``(0, 1)`` (see
        :class:`Infeasibility`).

    Returns
    -------
    Infeasibility
        Its ``ok`` says whether ``y`` proves that there is no solution.

    Raises
    ------
    ProblemError
        If ``problem`` is not a problem or ``y`` not a finite vector of its
        length.
    ParameterError
        If ``tol`` is not a number in ``(0, 1)``.
    """
    problem, tol = _checked(problem, tol)
    if isinstance(y, Infeasibility):
        y = y.y
    yy = real_array(y, "y", "a vector of floats").ravel()
    if yy.shape != (problem.n,):
        raise ProblemError(f"y: expected a vector of length {problem.n}, got shape {yy.shape}")
    if not np.all(np.isfinite(yy)):
        raise ProblemError("y: contains NaN or infinite entries; every entry must be finite")
    if problem.symmetric:  # M' y = M y: the operator's own products, no dense copy
        op = problem.operator
        return _check(problem, yy, op.matvec(yy), op.abs_matvec(yy), tol)
    return _check(problem, yy, *_products(_matrix(problem), yy), tol)


def find_infeasibility(problem, tol: float = 1e-9) -> Infeasibility | None:
    r"""Look for a Farkas certificate: first a single row (:func:`_single_row`,
    one pass over ``M``), then by linear programming (:func:`_by_lp`).

    The LP minimises ``phi(y)`` over ``-1 <= y <= 1`` and the sign
    conditions of the module docstring, with ``t_i >= v_i l_i``,
    ``t_i >= v_i u_i`` standing for the terms of the zones with both bounds
    finite, by scipy's HiGHS, for a dense ``M`` of at most ``MAX_ENTRIES``
    entries or a sparse one of at most ``MAX_STORED`` stored entries.

    Parameters
    ----------
    problem : LCP or BinarySystem
    tol : float
        Tolerance of the check the answer must pass, in ``(0, 1)``.

    Returns
    -------
    Infeasibility or None
        A certificate that passes :func:`check_infeasibility` from the
        original data, or None: none found (for a symmetric positive
        semidefinite ``M`` within the LP's limits, the problem then has a
        solution, to rounding).

    Raises
    ------
    ProblemError, ParameterError
        As :func:`check_infeasibility`.
    """
    problem, tol = _checked(problem, tol)
    return search(problem, tol)


def search(problem, tol: float, lp: bool = True, rows: bool = True) -> Infeasibility | None:
    """:func:`find_infeasibility` for a checked problem and ``tol``, in
    parts. The driver runs the single rows alone before Lemke's method,
    whose dense tableau costs far more, and the rest later, each part
    once.

    Parameters
    ----------
    problem : LCP
        Already checked (no conversion, no validation here).
    tol : float
        Tolerance of the check, in ``(0, 1)``.
    lp : bool
        Solve the LP (within ``MAX_ENTRIES`` / ``MAX_STORED``).
    rows : bool
        Scan for single-row certificates.

    Returns
    -------
    Infeasibility or None
        A certificate that passed its check, or None.
    """
    ge, le, eq, _ = _row_signs(problem)
    if not (ge.any() or le.any() or eq.any()):
        return None  # every zone bounded on both sides: a solution exists
    op, n = problem.operator, problem.n
    M = _matrix(problem) if op.sparse else None  # CSR: its rows are cheap to read
    if rows:
        # the equality rows whatever the size (few, and the usual culprits:
        # an equilibrium that no admissible force meets), the zones' within
        # MAX_SCAN
        cert = _single_row(problem, tol, M, zones=M is not None or n * n <= MAX_SCAN)
        if cert is not None:
            return cert
    if not lp or (M is None and n * n > MAX_ENTRIES) or (M is not None and M.nnz > MAX_STORED):
        return None
    return _by_lp(problem, _matrix(problem) if M is None else M, tol)


def _single_row(problem, tol: float, M=None, zones: bool = True) -> Infeasibility | None:
    """The certificates ``y = +-e_i``: a row whose ``w_i`` has the wrong sign
    for every ``z`` within the bounds (an empty row with ``q_i < 0``, a row
    of entries that only make ``w_i`` more negative; the modelling slips of
    a zone without a support or a node without a path). Then ``v`` is row
    ``i`` of ``M``, so the rows are read once, in pieces of a dense ``M``
    (``M`` None) or from the CSR matrix ``M`` of a sparse one: the equality
    rows first, then, with ``zones``, the zones'."""
    ge, le, eq, _ = _row_signs(problem)
    n = problem.n
    rows = np.concatenate([np.flatnonzero(eq), np.flatnonzero(ge | le) if zones else []])
    rows = rows.astype(np.int64)
    step = rows.size if M is not None else max(1, GATHER_PIECE // max(n, 1))
    for k in range(0, rows.size, step):
        R = rows[k : k + step]
        if M is None:
            block = problem.operator.block(R, np.arange(n))
            r, c = np.nonzero(block)
            entries = block[r, c]
        else:
            coo = M[R].tocoo()
            r, c, entries = coo.row, coo.col, coo.data
        cert = _first_row(problem, R, r, c, entries, tol)
        if cert is not None:
            return cert
    return None


def _first_row(
    problem, R: np.ndarray, r: np.ndarray, c: np.ndarray, entries: np.ndarray, tol: float
) -> Infeasibility | None:
    """The first row of ``R`` (its non-zero entries ``M[R[r], c]``) that is a
    single-row certificate with ``y_i = +1`` or ``-1``, judged from those
    entries alone."""
    ge, le, eq, box = _row_signs(problem)
    b = _one_sided_bounds(problem, ge, le)
    lo, up = np.where(box, problem.lower, 0.0), np.where(box, problem.upper, 0.0)
    inb = box[c]

    def per_row(weights: np.ndarray, where: np.ndarray | None = None) -> np.ndarray:
        return np.bincount(r if where is None else r[where], weights=weights, minlength=R.size)

    for sign, allowed in ((1.0, ge | eq), (-1.0, le | eq)):
        v = sign * entries  # the non-zero entries of v for y = sign e_i
        wrong = ((v > 0) & ge[c]) | ((v < 0) & le[c]) | ((v != 0) & eq[c])
        vb, cb = v[inb], c[inb]
        phi = sign * problem.q[R] + per_row(v * b[c])
        phi += per_row(np.maximum(vb * lo[cb], vb * up[cb]), inb)
        size = np.abs(problem.q[R]) + per_row(np.abs(v * b[c]))
        size += per_row(np.abs(vb) * np.maximum(-lo[cb], up[cb]), inb)
        ok = allowed[R] & (per_row(wrong.astype(float)) == 0) & (phi < -tol * size)
        hit = np.flatnonzero(ok)
        if hit.size:
            y = np.zeros(problem.n)
            y[R[hit[0]]] = sign
            row = np.zeros(problem.n)
            row[c[r == hit[0]]] = v[r == hit[0]]
            return _check(problem, y, row, np.abs(row), tol)
    return None


def _by_lp(problem, M, tol: float) -> Infeasibility | None:
    """The LP of :func:`find_infeasibility` (``M`` whole, dense or CSR)."""
    from scipy.optimize import linprog

    n = problem.n
    ge, le, eq, box = _row_signs(problem)
    Mt = sp.csr_matrix(M.T)
    bx = np.flatnonzero(box)
    m2 = bx.size

    def rows(mask: np.ndarray, factor: np.ndarray | float) -> sp.csr_matrix:
        return sp.diags(np.broadcast_to(factor, (int(mask.sum()),))) @ Mt[mask]

    A_ub = sp.vstack(
        [
            sp.hstack([rows(ge, 1.0), sp.csr_matrix((int(ge.sum()), m2))]),
            sp.hstack([rows(le, -1.0), sp.csr_matrix((int(le.sum()), m2))]),
            sp.hstack([rows(box, problem.upper[bx]), -sp.identity(m2)]),
            sp.hstack([rows(box, problem.lower[bx]), -sp.identity(m2)]),
        ]
        if m2
        else [rows(ge, 1.0), rows(le, -1.0)],
        format="csr",
    )
    A_eq = sp.hstack([Mt[eq], sp.csr_matrix((int(eq.sum()), m2))]) if eq.any() else None
    bounds = np.empty((n + m2, 2))
    bounds[:n, 0] = np.where(le | eq, -1.0, 0.0)  # the normalisation -1 <= y <= 1
    bounds[:n, 1] = np.where(ge | eq, 1.0, 0.0)
    bounds[n:] = (-np.inf, np.inf)
    # q'y + v'b = (q + M b)'y: the one-sided zones' terms of phi
    cost = problem.q + np.asarray(M @ _one_sided_bounds(problem, ge, le)).ravel()
    if not (np.all(np.isfinite(cost)) and np.all(np.isfinite(Mt.data))):
        return None  # a lazy operator that handed out non-finite entries: no LP to pose
    res = linprog(
        np.concatenate([cost, np.ones(m2)]),
        A_ub=A_ub if A_ub.shape[0] else None,
        b_ub=np.zeros(A_ub.shape[0]) if A_ub.shape[0] else None,
        A_eq=A_eq,
        b_eq=np.zeros(A_eq.shape[0]) if A_eq is not None else None,
        bounds=bounds,
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    if res.status != 0 or not res.fun < 0:
        return None
    y = np.asarray(res.x[:n], dtype=np.float64)
    # the signs the LP held to its own tolerance, held exactly
    y[ge] = np.maximum(y[ge], 0.0)
    y[le] = np.minimum(y[le], 0.0)
    y[box] = 0.0
    cert = _check(problem, y, *_products(M, y), tol)
    return cert if cert.ok else None
