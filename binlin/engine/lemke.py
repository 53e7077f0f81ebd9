r"""Lemke's complementary pivoting, for matrices where principal pivoting is
not guaranteed (``M`` not a P-matrix).

Lemke's method (Lemke 1965; Cottle, Pang and Stone 2009, section 4.4) solves
``w = M z + q``, ``z, w >= 0``, ``z'w = 0`` by adding one artificial
variable ``z0`` along a covering vector ``d``,

.. math::

    w = M z + q + d\,z_0 ,

starting from an almost-complementary basic solution with ``z0`` large
enough, and pivoting into the basis the complement of the variable that just
left, until ``z0`` leaves (a solution) or the entering column has no positive
entry (a *secondary ray*). From the classical start (every ``w`` basic,
any ``d > 0``), ray termination proves that there is no solution when ``M`` is
copositive-plus (for instance positive semidefinite) or a P-matrix.

Equality rows and bounds
------------------------
* **Bounds to the origin.** Each complementarity row gets
  ``z_i = l_i + y_i`` when ``l_i`` is finite, or ``z_i = u_i - y_i`` (and the
  row ``w_i`` negated) when only ``u_i`` is finite: with ``S`` the diagonal of
  signs and ``c`` the shifts, ``M1 = S M S``, ``q1 = S (q + M c)``.
* **Finite upper bounds** (width ``b = u - l``): the standard doubling
  ``w = alpha - beta`` with
  ``[alpha; s] = [[M1, E], [-E', 0]] [y; beta] + [q1; b]``, where ``E``
  selects the box rows: ``y ⊥ alpha`` and ``beta ⊥ s = b - y`` reproduce the
  three branches (``y = 0, w >= 0``; ``0 < y < b, w = 0``; ``y = b,
  w <= 0``), and positive semidefiniteness is kept.
* **Equality rows** ``F`` (``z_F`` free, ``w_F = 0``) are handled natively:
  ``z_F`` is basic from the start and never leaves (its rows take no part in
  the ratio test), so ``w_F`` never enters and stays 0. No splitting
  ``z_F = p - m`` is needed, which would add a degenerate pair per row.

General start
-------------
A basis with every ``z_F`` basic needs ``M(F ∪ A0, F ∪ A0)`` non-singular
for the set ``A0`` of zones started with ``z`` basic (the contact form of
eq. 9 has ``M(F, F) = 0``, so ``A0`` cannot be empty there). Following the
general-start scheme of Cottle, Pang and Stone (section 4.4), with ``B``
the basis matrix and ``e`` the indicator of its sign-constrained rows, the
covering vector is ``d = B e``: then the basic values are
``B^{-1} q + e z0``, and ``z0 = max(-B^{-1} q)`` starts feasibly. Starts
tried, in order, until one ends at a solution:

1. the classical start ``A0 = {}`` (``d > 0`` for a plain LCP), when its
   basis is non-singular: this is the start with the theoretical guarantee;
2. the engine's first estimate (:func:`~binlin.engine.initial.default_state`:
   the paper's rule for the contact form);
3. a greedy completion of ``M(F, F)`` by the zones of smallest ``q`` to a
   non-singular ``M(F ∪ A0, F ∪ A0)`` (:func:`_greedy_start`), when
   neither basis above is usable;
4. ``RESTARTS`` more runs from these starts with seeded random covering
   weights (``B^{-1} d`` log-uniform in ``[1/10, 10]``): from a matrix that
   is neither copositive-plus nor P a ray proves nothing, and another
   covering vector follows another path. On random 8 x 8 Gaussian matrices
   with a planted solution (200 seeded cases) this raises Lemke's success
   rate from 0.58 to 0.81 (``auto``: from 0.71 to 0.87).

Implementation
--------------
* Revised form with an explicit basis inverse (``N x N``, Fortran order):
  the entering column is one product ``B^{-1} A_e`` and each pivot one
  rank-one BLAS update (``dger``), ``O(N^2)``. The inverse is recomputed from
  the basis columns every ``max(REFACTOR_EVERY, N)`` pivots so that rounding
  does not accumulate (an ``O(N^3)`` step, ``O(N^2)`` per pivot amortised).
  The noise level of an entering column's entries needs ``||B^{-1}||_inf``;
  it is kept between two bounds updated in ``O(N)`` per pivot and measured
  only when an entry falls between the two thresholds (since the tenth
  session: the measurement at every pivot, with a temporary of ``|B^{-1}|``,
  was most of a pivot; a tridiagonal LCP of ``N = 2000``, 1516 pivots, went
  from 21.5 to 13.5 s with the same pivots).
* The problem is equilibrated (Ruiz's row and column scaling of ``M``, then
  ``max|q| = 1``), so the pivot and tie tolerances are relative to each row's
  and column's own scale. This is Lemke's method on the original problem
  with the covering vector ``diag(r)^{-1} > 0``, so the ray-termination
  theorem still applies.
* Degeneracy: the lexicographic ratio test (rows of ``[q̄, B^{-1}]`` divided
  by the pivot column, compared lexicographically: the perturbation
  ``q + (eps, eps^2, ...)`` of Cottle, Pang and Stone, section 4.9), so no
  basis is visited twice and degenerate problems cannot cycle. When ``z0``
  ties for leaving it is chosen, which ends the run at a solution.
* Pivot tolerance: an entry of the entering column ``ā`` is a candidate only
  above ``max(1e-12 max|ā|, eps ||B^{-1}||_inf max|A_e|)``, the second term
  being the typical rounding level of ``ā = B^{-1} A_e``. (The worst-case
  bound, ``N`` times larger, rejects genuine pivots of badly conditioned
  bases: the Buck converter circuits of the Siconos collection end on a
  false ray with it.) After every pivot the basic values are checked for
  a clear loss of feasibility (below ``-1e-9`` of the largest); the inverse
  is then recomputed, and if that does not restore feasibility the run is
  abandoned for the next start.

The final branch choice is re-solved once from the original data with
refinement (as the driver does for the principal-pivoting kernels), and
the candidates are also projected onto the bounds (a degenerate basic zone
carries a rounding-level value of either sign). If no candidate passes the
certificate (a zone decided at the rounding level of a
badly conditioned tableau), principal pivoting by the factor kernel is run
from Lemke's branch choice (a *crossover*; its iterations are appended to
the trace). If that fails too, the next start is tried. ``SOLVED`` is
returned only when the certificate holds, and the driver re-checks it;
``NOT_VERIFIED`` when some run reached a complementary basis but none
passed, ``INFEASIBLE`` when every run ended on a ray.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial

import numpy as np
from scipy.linalg import blas, lapack

from ..errors import ParameterError
from ..problem import LCP
from ..solution import IterationRecord, Status, certify
from .factor import solve_active_set
from .initial import default_state
from .kernel import ACTIVE, LOWER, UPPER, SingularBlock
from .linalg import factorize

__all__ = ["lemke", "default_max_pivots", "REFACTOR_EVERY", "RESTARTS"]

#: pivots between recomputations of the basis inverse from the basis columns
#: (at least; ``max(REFACTOR_EVERY, N)`` for a problem of size ``N``, so that
#: the ``O(N^3)`` recomputation costs ``O(N^2)`` per pivot, like the pivots)
REFACTOR_EVERY = 100
#: restarts with random covering weights after the structured starts
RESTARTS = 8

_EPS = np.finfo(float).eps
#: relative tie tolerance of the lexicographic ratio test (scaled problem)
_TIE = 1e-11
#: relative loss of feasibility that triggers a recomputation of the basis
_FEAS = 1e-9


def _equilibrate(M: np.ndarray, passes: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Row and column scalings ``r, c > 0`` with every row and column of
    ``diag(r) M diag(c)`` of largest entry close to 1 (Ruiz's iteration).
    ``LCP(M, q)`` and ``LCP(diag(r) M diag(c), diag(r) q)`` have the same
    complementary bases, with ``z = diag(c) z'``, so the tolerances of the
    pivoting become relative to each row's and column's own scale."""
    A = np.abs(M)
    r, c = np.ones(M.shape[0]), np.ones(M.shape[1])
    for _ in range(passes):
        rm = np.sqrt((A * c[None, :]).max(axis=1) * r)
        cm = np.sqrt((A * r[:, None]).max(axis=0) * c)
        r = r / np.where(rm > 0, rm, 1.0)
        c = c / np.where(cm > 0, cm, 1.0)
    return r, c


def default_max_pivots(n: int) -> int:
    """Default pivot limit for a reduced problem of size ``n``: ``50 n + 100``."""
    return 50 * n + 100


# ---------------------------------------------------------------------------
# reduction of the bounds, and the way back
# ---------------------------------------------------------------------------


@dataclass
class _Reduction:
    """The problem with every bound moved to the origin and finite upper
    bounds doubled (module docstring). Reduced variables: ``x_i`` for each
    original row ``i`` (``y_i`` on complementarity rows, ``z_i`` on equality
    rows), then ``beta`` for the box rows ``box`` (original row indices)."""

    problem: LCP
    M: np.ndarray
    q: np.ndarray
    free: np.ndarray  # reduced variables that are free (the equality rows)
    sign: np.ndarray
    shift: np.ndarray
    box: np.ndarray

    def z_of(self, x: np.ndarray) -> np.ndarray:
        """The original ``z`` for reduced variables ``x``."""
        n = self.problem.n
        return self.shift + self.sign * x[:n]

    def state_of(self, z_basic: np.ndarray) -> np.ndarray:
        """The branch of every original row, from which reduced ``z``
        variables are basic."""
        p = self.problem
        n = p.n
        at_bound = np.where(self.sign > 0, LOWER, UPPER).astype(np.int8)
        state = np.where(z_basic[:n] | p.free, ACTIVE, at_bound).astype(np.int8)
        if self.box.size:
            up = self.box[z_basic[n:] & z_basic[self.box]]
            state[up] = UPPER
        return state

    def basic_of(self, state: np.ndarray) -> np.ndarray:
        """Reduced ``z`` variables basic for an original branch choice (the
        inverse of :meth:`state_of`)."""
        n = self.problem.n
        basic = np.zeros(self.q.size, dtype=bool)
        # a row at the bound it is measured from has y = 0: y non-basic
        basic[:n] = (state == ACTIVE) | self.problem.free
        # a box row at its upper bound has y = b and beta > 0: both basic
        at_upper_box = state[self.box] == UPPER
        basic[self.box[at_upper_box]] = True
        basic[n:][at_upper_box] = True
        return basic


def _reduce(problem: LCP) -> _Reduction:
    n = problem.n
    M = problem.operator.to_dense()
    lo, up = problem.lower, problem.upper
    C = ~problem.free
    sign = np.ones(n)
    shift = np.zeros(n)
    from_upper = C & ~np.isfinite(lo)
    from_lower = C & np.isfinite(lo)
    sign[from_upper] = -1.0
    shift[from_lower] = lo[from_lower]
    shift[from_upper] = up[from_upper]
    M1 = sign[:, None] * M * sign[None, :]
    q1 = sign * (problem.q + M @ shift)
    box = np.flatnonzero(C & np.isfinite(lo) & np.isfinite(up))
    free = problem.free.copy()
    if box.size:
        nb = box.size
        # the coupling of each box row to its upper-bound multiplier is put
        # on the scale of the row (the multiplier's value is never read):
        # with ones there, a row of M in units 1e-8 sat beside entries of 1
        # that the equilibration could not separate from it, and Lemke lost
        # its basis on every such problem
        alpha = np.abs(M1[box]).max(axis=1)
        alpha[~(alpha > 0)] = 1.0
        E = np.zeros((n, nb))
        E[box, np.arange(nb)] = alpha
        M1 = np.block([[M1, E], [-E.T, np.zeros((nb, nb))]])
        q1 = np.concatenate([q1, alpha * (up - lo)[box]])
        free = np.concatenate([free, np.zeros(nb, dtype=bool)])
    return _Reduction(problem, M1, q1, free, sign, shift, box)


# ---------------------------------------------------------------------------
# the pivoting itself
# ---------------------------------------------------------------------------


class _Tableau:
    """Basis inverse and basic values of Lemke's method.

    Variable labels: ``j < N`` is ``w_j``, ``N <= j < 2N`` is ``z_{j-N}``,
    ``2N`` is the artificial ``z0``. Rows whose basic variable is a free
    ``z`` are not sign-constrained.
    """

    def __init__(
        self,
        M: np.ndarray,
        q: np.ndarray,
        free: np.ndarray,
        z_basic: np.ndarray,
        weights: np.ndarray | None = None,
    ) -> None:
        self.N = N = q.size
        self.M, self.q, self.free = M, q, free
        self.z0 = 2 * N
        self.basis = np.where(z_basic, np.arange(N) + N, np.arange(N))
        self.d = np.zeros(N)
        #: the entering variable of the secondary ray a run ended on (-1: none)
        self.ray = -1
        B = self._basis_matrix()
        fac = factorize(B)  # SingularBlock: this start is unusable
        self.Binv = np.asfortranarray(fac.inverse())
        self.qbar = fac.solve(q)
        #: bounds of ||B^{-1}||_inf (equal right after a measurement)
        self._norm_hi: float = 0.0
        self._norm_lo: float = 0.0
        self._measure_norm()
        # the covering vector in basis coordinates: B^{-1} d = e (weighted)
        self.e = self.restricted() * (np.ones(N) if weights is None else weights)
        self.d = B @ self.e
        self.col_norm = np.concatenate([np.ones(N), np.abs(M).max(axis=0), [np.abs(self.d).max()]])

    def restricted(self) -> np.ndarray:
        """Rows whose basic variable is sign-constrained."""
        lab = self.basis
        is_free_z = (
            (lab >= self.N) & (lab < 2 * self.N) & self.free[np.minimum(lab - self.N, self.N - 1)]
        )
        return ~is_free_z

    def original_column(self, label: int) -> np.ndarray:
        N = self.N
        if label < N:
            e = np.zeros(N)
            e[label] = 1.0
            return e
        if label < 2 * N:
            return -self.M[:, label - N]
        return -self.d

    def _basis_matrix(self) -> np.ndarray:
        return np.column_stack([self.original_column(int(j)) for j in self.basis])

    def column(self, label: int) -> np.ndarray:
        """``B^{-1} A_label``: the entering column of the tableau."""
        N = self.N
        if label < N:
            return self.Binv[:, label].copy()
        if label < 2 * N:
            return -(self.Binv @ self.M[:, label - N])
        return -(self.Binv @ self.d)

    def pivot(self, r: int, col: np.ndarray, label: int) -> None:
        """Exchange the basic variable of row ``r`` for ``label``."""
        p = col[r]
        self.Binv[r, :] /= p
        self.qbar[r] /= p
        a = col.copy()
        a[r] = 0.0
        row = self.Binv[r, :].copy()
        self.Binv = blas.dger(-1.0, a, row, a=self.Binv, overwrite_a=True)
        self.qbar -= a * self.qbar[r]
        self.basis[r] = label
        # bounds of ||B^{-1}||_inf after the rank-one update, in O(N): row r
        # is one of its rows; every other row gained at most |a_i| ||row||_1
        s = float(np.abs(row).sum())
        self._norm_hi = max(self._norm_hi + float(np.abs(a).max(initial=0.0)) * s, s)
        self._norm_lo = s

    def refactor(self) -> None:
        """Recompute ``B^{-1}`` and ``q̄`` from the basis columns (raises
        SingularBlock if the basis has become numerically singular)."""
        fac = factorize(self._basis_matrix())
        self.Binv = np.asfortranarray(fac.inverse())
        self.qbar = fac.solve(self.q)
        self._measure_norm()

    def _measure_norm(self) -> None:
        """``||B^{-1}||_inf`` exactly (one pass, no temporary): both bounds."""
        self._norm_hi = self._norm_lo = float(lapack.dlange("I", self.Binv))

    def lexmin(
        self, rows: np.ndarray, piv: np.ndarray, prefer: int | None, clamp: bool = True
    ) -> int:
        """The row among ``rows`` whose ``[q̄_i, B^{-1}_i] / piv_i`` is
        lexicographically smallest; ``prefer`` (a row) wins a tie on the
        first component. ``clamp`` reads the rounding-level negative ``q̄_i``
        of a feasible basis as 0 (not at the first pivot, where ``q̄`` is
        genuinely negative)."""
        qb = self.qbar[rows]
        ratio = (np.maximum(qb, 0.0) if clamp else qb) / piv
        rmin = ratio.min()
        keep = ratio <= rmin + _TIE * max(1.0, abs(rmin))
        cand, cpiv = rows[keep], piv[keep]
        if prefer is not None and prefer in cand:
            return prefer
        if cand.size == 0:  # a ratio is NaN: the tableau has lost its values
            raise SingularBlock("the tableau has non-finite entries")
        k = 0
        while cand.size > 1 and k < self.N:
            v = self.Binv[cand, k] / cpiv
            keep = v <= v.min() + _TIE * max(1.0, float(np.abs(v).max()))
            cand, cpiv = cand[keep], cpiv[keep]
            k += 1
        return int(cand[np.argmax(cpiv)])

    def pivot_threshold(self, col: np.ndarray, label: int, rows: np.ndarray) -> float:
        """The size below which an entry of the entering column ``col`` is
        rounding noise, ``max(1e-12 max|col|, eps ||B^{-1}||_inf ||M_label||)``.
        The norm is known between two bounds kept in ``O(N)`` per pivot; it
        is measured (one pass over ``B^{-1}``, which was 80 % of a pivot's
        time at N = 2000) only when an entry of ``col`` on ``rows`` lies
        between the two thresholds, so the rows kept are those of the exact
        norm."""
        floor = 1e-12 * float(np.abs(col).max(initial=0.0))
        scale = _EPS * self.col_norm[label]
        hi = max(floor, scale * self._norm_hi)
        if self._norm_hi > self._norm_lo:
            lo = max(floor, scale * self._norm_lo)
            c = col[rows]
            if np.any((c > lo) & (c <= hi)):
                self._measure_norm()
                hi = max(floor, scale * self._norm_hi)
        return hi

    def feasible(self) -> bool:
        """Whether every sign-constrained basic value is non-negative to
        within ``_FEAS`` of the largest (Lemke's iterates stay feasible in
        exact arithmetic; a clear violation means the basis inverse has lost
        accuracy or a pivot was taken on rounding noise)."""
        qb = self.qbar[self.restricted()]
        return bool(qb.min(initial=0.0) >= -_FEAS * max(1.0, float(np.abs(qb).max(initial=0.0))))

    def ray_z(self) -> np.ndarray:
        """The ``z`` part of the secondary ray on which the run ended
        (``self.ray`` entering, the basic variables moving by ``-B^{-1}
        A_ray``). For a copositive-plus ``M`` it is a Farkas certificate of
        the (scaled, reduced) problem: ``dz >= 0``, ``M' dz <= 0``,
        ``q' dz < 0``."""
        N = self.N
        col = self.column(self.ray)
        dz = np.zeros(N)
        zrows = (self.basis >= N) & (self.basis < 2 * N)
        dz[self.basis[zrows] - N] = -col[zrows]
        if N <= self.ray < 2 * N:
            dz[self.ray - N] = 1.0
        return dz

    def z_basic(self) -> np.ndarray:
        mask = np.zeros(self.N, dtype=bool)
        b = self.basis[(self.basis >= self.N) & (self.basis < 2 * self.N)]
        mask[b - self.N] = True
        return mask

    def values(self) -> np.ndarray:
        """Values of the ``z`` variables (0 when non-basic)."""
        N = self.N
        x = np.zeros(N)
        zrows = (self.basis >= N) & (self.basis < 2 * N)
        x[self.basis[zrows] - N] = self.qbar[zrows]
        return x


def _complement(label: int, N: int) -> int:
    return label + N if label < N else label - N


def _run(
    tab: _Tableau, max_pivots: int, on_pivot: Callable[[int, int, float], None]
) -> tuple[str, int]:
    """Lemke's pivoting from the tableau's start; returns (outcome, pivots),
    outcome ``"solution"``, ``"ray"``, ``"max_iter"`` or ``"singular"``."""
    N = tab.N
    restricted = np.flatnonzero(tab.restricted())
    if np.all(tab.qbar[restricted] >= 0.0):
        return "solution", 0
    if max_pivots < 1:
        return "max_iter", 0
    t0 = time.perf_counter()
    # z0 enters at the value that makes every constrained basic variable
    # non-negative (its column is -e on those rows, e > 0)
    try:
        r = tab.lexmin(restricted, tab.e[restricted], None, clamp=False)
    except SingularBlock:
        return "singular", 0
    leaving = int(tab.basis[r])
    tab.pivot(r, tab.column(tab.z0), tab.z0)
    pivots = 1
    on_pivot(tab.z0, leaving, time.perf_counter() - t0)
    entering = _complement(leaving, N)
    while True:
        if pivots >= max_pivots:
            return "max_iter", pivots
        t0 = time.perf_counter()
        col = tab.column(entering)
        restricted = np.flatnonzero(tab.restricted())
        rows = restricted[col[restricted] > tab.pivot_threshold(col, entering, restricted)]
        if rows.size == 0:
            tab.ray = entering  # the variable whose column is the ray's
            return "ray", pivots
        z0_row = np.flatnonzero(tab.basis == tab.z0)
        try:
            r = tab.lexmin(rows, col[rows], int(z0_row[0]) if z0_row.size else None)
        except SingularBlock:
            return "singular", pivots
        leaving = int(tab.basis[r])
        tab.pivot(r, col, entering)
        pivots += 1
        if pivots % max(REFACTOR_EVERY, N) == 0 or not tab.feasible():
            try:
                tab.refactor()
            except SingularBlock:
                return "singular", pivots
            if not tab.feasible():  # a pivot on a rounding-level entry
                return "singular", pivots
        on_pivot(entering, leaving, time.perf_counter() - t0)
        if leaving == tab.z0:
            return "solution", pivots
        entering = _complement(leaving, N)


def _greedy_start(red: _Reduction) -> np.ndarray:
    """Zones added to the equality rows, smallest ``q`` first, until the
    starting block ``M(B, B)`` of ``B = F ∪ A0`` is non-singular (or no zone
    is left): first each zone that lowers its rank deficiency
    ``|B| - rank M(B, B)``, then, if some is left, each that raises its rank.

    A zone lowers the deficiency only if its row and its column are both
    independent of the block's (the rank grows by two). One coupled to the
    equality rows on one side only (``M(k, F) = 0``, ``M(F, k) != 0``)
    raises the rank of ``M(F, B)`` yet leaves ``M(B, B)`` singular; the
    earlier test of ``M(F, B)`` alone took it, and a solvable MLCP ended as
    ``SINGULAR``. Such zones are taken in the second pass only, where the
    row and the column that complete the block can come from two zones
    (``M(F, a)`` and ``M(b, F)`` the only couplings, ``M_ab != 0``); a zone
    whose row or column of ``M`` is empty, which makes every block holding
    it singular, is never taken. Each test is a rank of the whole block, so
    the cheaper rule of :func:`_rows_rank_start` is tried first, and these
    passes run only when its block is singular."""
    quick = _rows_rank_start(red)
    B = np.flatnonzero(quick)
    if not B.size or np.linalg.matrix_rank(red.M[np.ix_(B, B)]) == B.size:
        return quick
    F = np.flatnonzero(red.free)
    if min(np.linalg.matrix_rank(red.M[F]), np.linalg.matrix_rank(red.M[:, F])) < F.size:
        return quick  # dependent equality rows or columns: every block holding F is singular
    basic = red.free.copy()
    B = np.flatnonzero(basic)
    rank = np.linalg.matrix_rank(red.M[np.ix_(B, B)]) if B.size else 0
    nonzero = red.M != 0
    candidates = np.argsort(red.q, kind="stable")
    candidates = candidates[nonzero.any(axis=1)[candidates] & nonzero.any(axis=0)[candidates]]
    for gain in (2, 1):
        for k in candidates:
            if rank == B.size:
                return basic
            if basic[k]:
                continue
            cols = np.sort(np.append(B, k))
            r = np.linalg.matrix_rank(red.M[np.ix_(cols, cols)])
            if r >= rank + gain:
                basic[k], B, rank = True, cols, r
    return basic


def _rows_rank_start(red: _Reduction) -> np.ndarray:
    """Zones added to the equality rows, smallest ``q`` first, while they
    raise the rank of the equality rows' columns ``M(F, B)``, until it is
    full: ranks of ``|F|`` rows only, cheap, and enough unless a zone
    couples to the equality rows on one side only."""
    F = np.flatnonzero(red.free)
    basic = red.free.copy()
    rank = np.linalg.matrix_rank(red.M[np.ix_(F, F)]) if F.size else 0
    for k in np.argsort(red.q, kind="stable"):
        if rank >= F.size:
            break
        if basic[k]:
            continue
        cols = np.flatnonzero(basic | (np.arange(basic.size) == k))
        r = np.linalg.matrix_rank(red.M[np.ix_(F, cols)])
        if r > rank:
            basic[k], rank = True, r
    return basic


def _starts(problem: LCP, red: _Reduction) -> list[np.ndarray]:
    """The starting sets of basic ``z`` variables, in the order tried."""
    out: list[np.ndarray] = [
        red.free.copy(),
        red.basic_of(default_state(problem)),
        _greedy_start(red),
    ]
    unique: list[np.ndarray] = []
    for s in out:
        if not any(np.array_equal(s, u) for u in unique):
            unique.append(s)
    return unique


def _attempts(starts: list[np.ndarray], N: int) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """(start, covering weights) pairs in the order tried: each start with
    the unit covering vector, then ``RESTARTS`` more with seeded random
    weights, log-uniform in ``[1/10, 10]``, cycling through the starts. Ray
    termination from a start proves nothing unless ``M`` is copositive-plus
    or P, and another covering vector follows another path."""
    rng = np.random.default_rng(0)
    out: list[tuple[np.ndarray, np.ndarray | None]] = [(s, None) for s in starts]
    for k in range(RESTARTS):
        out.append((starts[k % len(starts)], 10.0 ** rng.uniform(-1.0, 1.0, N)))
    return out


# ---------------------------------------------------------------------------
# the entry point used by the driver
# ---------------------------------------------------------------------------


class _Recorder:
    """The trace of a run: one record per start and per pivot."""

    def __init__(self, problem: LCP, red: _Reduction, unscale: np.ndarray) -> None:
        self.problem, self.red, self.unscale = problem, red, unscale
        self.trace: list[IterationRecord] = []
        self.pivots = 0

    def add(self, tab: _Tableau, toggled: np.ndarray, seconds: float, rule: str) -> None:
        p, red = self.problem, self.red
        z = red.z_of(tab.values() * self.unscale)
        n_active = int((red.state_of(tab.z_basic()) == ACTIVE).sum())
        energy = float(p.q[p.free] @ z[p.free]) if p.free.any() else None
        broken = int(np.any(tab.basis == tab.z0))
        rec = IterationRecord(self.pivots, toggled, broken, n_active, rule, energy, None, seconds)
        self.trace.append(rec)

    def pivot(self, tab: _Tableau, entering: int, leaving: int, seconds: float) -> None:
        """Callback of :func:`_run`: the zones of the entering and leaving
        variables (box multipliers ``beta`` belong to their row)."""
        self.pivots += 1
        n, N = self.problem.n, tab.N
        labels = [j % N for j in (entering, leaving) if j != tab.z0]
        zones = [j if j < n else int(self.red.box[j - n]) for j in labels]
        self.add(tab, np.unique(np.array(zones, dtype=np.int64)), seconds, "lemke")


def _best(problem: LCP, candidates: list[np.ndarray], tol: float) -> tuple[np.ndarray, bool]:
    """The candidate ``z`` whose certificate holds (the first such), else the
    one with the smallest violation."""
    certs = [certify(problem, z, tol=tol) for z in candidates]
    for z, c in zip(candidates, certs, strict=True):
        if c.ok:
            return z, True
    worst = [c.max_relative if np.isfinite(c.max_relative) else np.inf for c in certs]
    return candidates[int(np.argmin(worst))], False


def lemke(
    problem: LCP,
    tol: float,
    max_iter: int | None = None,
    *,
    cover: np.ndarray | None = None,
    rays: list[np.ndarray] | None = None,
) -> tuple[Status, np.ndarray, np.ndarray, list[IterationRecord], int]:
    r"""Solve a (mixed, box) LCP by Lemke's complementary pivoting.

    Parameters
    ----------
    problem : LCP
        Any problem the engine accepts (equality rows and bounds are handled
        as in the module docstring).
    tol : float
        Relative tolerance of the final certificate (the pivoting uses
        tolerances at the rounding level of the scaled problem).
    max_iter : int, optional
        Pivot limit over all starts; default ``50 N + 100`` for the reduced
        size ``N`` (``n`` plus the number of box rows). Given, it also bounds
        the iterations of the crossover (at most ``max(20, n)`` without it).
    cover : array_like, optional
        A positive covering vector ``d`` for the classical start (plain
        LCPs only, where that start is ``z = 0``); when given, only that
        start is tried. Default: ``1`` for the equilibrated problem, that is
        ``d = diag(r)^{-1}`` for the row scaling ``r``, then the other
        starts and restarts of the module docstring.
    rays : list, optional
        Given, every run that ends on a secondary ray appends its ``z``
        direction mapped back to the original rows (for a problem without
        box rows): a candidate Farkas certificate ``y``, which
        :func:`binlin.check_infeasibility` decides (for a copositive-plus
        ``M`` it holds, to rounding).

    Returns
    -------
    status : Status
        ``SOLVED`` (the certificate holds), ``INFEASIBLE`` (every start ended
        on a secondary ray; from the classical start this proves there is no
        solution when ``M`` is copositive-plus or P), ``MAX_ITERATIONS``,
        ``SINGULAR`` (no start tried had a non-singular basis: the block
        ``M(F ∪ A0, F ∪ A0)`` of the equality rows and the zones started
        basic was singular for each; an empty or dependent equality row or
        column of ``M`` makes every one singular), ``NUMERICAL_ERROR`` (the basis
        became singular) or
        ``NOT_VERIFIED`` (a complementary basis was reached but its solution
        fails the certificate).
    z : ndarray
        The original variables (the last iterate when not solved).
    state : ndarray of int8
        ``ACTIVE`` where ``z`` is basic, ``LOWER`` / ``UPPER`` at a bound.
    trace : list of IterationRecord
        For each start, a record of the start (``rule="lemke-start"``,
        numbered with the pivots done before it, ``toggled`` the zones
        started with ``z`` basic), then
        one per pivot (``rule="lemke"``): ``toggled`` holds the zones of the
        entering and leaving variables, ``n_infeasible`` is 1 while the
        artificial variable is basic (one complementary pair broken) and 0
        otherwise, ``energy`` is eq. 26 at the iterate, ``objective`` is
        None (the iterates solve the augmented system, not the QP).
    iterations : int
        Pivots performed, over all starts (plus the iterations of the
        crossover, when it was needed).

    Examples
    --------
    >>> import binlin
    >>> from binlin.engine.lemke import lemke
    >>> st, z, state, trace, its = lemke(binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0]), 1e-9)
    >>> st.name, z.round(6).tolist(), state.tolist()
    ('SOLVED', [1.333333, 2.333333], [0, 0])
    """
    if rays is not None and not isinstance(rays, list):
        raise ParameterError(f"rays: give a list to collect the rays in, got {type(rays).__name__}")
    red = _reduce(problem)
    N = red.q.size
    with np.errstate(over="ignore", invalid="ignore"):
        r, c = _equilibrate(red.M)
        M_s, q_r = r[:, None] * red.M * c[None, :], r * red.q
        s_q = float(np.abs(q_r).max(initial=0.0)) or 1.0
        q_s, unscale = q_r / s_q, c * s_q
    if not (np.all(np.isfinite(M_s)) and np.all(np.isfinite(q_s)) and np.all(np.isfinite(unscale))):
        # the data span more than floating point can scale (an answer of
        # 1e600): no tableau can be formed
        state = np.full(problem.n, ACTIVE, dtype=np.int8)
        return Status.NUMERICAL_ERROR, np.zeros(problem.n), state, [], 0
    max_pivots = default_max_pivots(N) if max_iter is None else int(max_iter)
    attempts = _attempts(_starts(problem, red), red.q.size)
    if cover is not None:
        d = np.asarray(cover, dtype=np.float64).ravel()
        if problem.free.any() or d.shape != (N,) or not np.all(np.isfinite(d) & (d > 0)):
            raise ParameterError(
                f"cover: must be a positive finite vector of length {N}, "
                "for a problem without equality rows"
            )
        # the classical start (B = I): the covering vector of the equilibrated
        # rows r * w is r * d
        attempts = [(attempts[0][0], r * d)]
    rec = _Recorder(problem, red, unscale)
    outcomes: set[str] = set()
    last: tuple[np.ndarray, np.ndarray] | None = None  # z and state of the last iterate
    unverified: tuple[np.ndarray, np.ndarray, float] | None = None  # the least violating
    for basic, weights in attempts:
        try:
            tab = _Tableau(M_s, q_s, red.free, basic, weights)
        except SingularBlock:
            continue
        start_zones = np.flatnonzero(basic[: problem.n] & ~problem.free).astype(np.int64)
        rec.add(tab, start_zones, 0.0, "lemke-start")
        outcome, _ = _run(tab, max_pivots - rec.pivots, partial(rec.pivot, tab))
        outcomes.add(outcome)
        if outcome == "ray" and rays is not None and red.box.size == 0:
            # y = S R dz: the equilibration's row scaling and the sign flips
            # of rows measured from an upper bound (the shifts enter phi)
            rays.append(red.sign * (r * tab.ray_z())[: problem.n])
        z, state = red.z_of(tab.values() * unscale), red.state_of(tab.z_basic())
        last = (z, state)
        if outcome == "max_iter":
            break
        if outcome != "solution":
            continue
        z, ok = _polish(problem, z, state, tol)
        if not ok:
            z, state, ok, rec.pivots = _crossover(
                problem, z, state, tol, rec.trace, rec.pivots, max_iter
            )
        if ok:
            return Status.SOLVED, z, state, rec.trace, rec.pivots
        # a complementary basis whose solution fails the certificate: rounding
        # decided a zone; the next start follows another path
        worst = certify(problem, z, tol=tol).max_relative
        if unverified is None or worst < unverified[2]:
            unverified = (z, state, worst)
    if unverified is not None:
        status = Status.NOT_VERIFIED
        last = unverified[:2]
    elif "max_iter" in outcomes:
        status = Status.MAX_ITERATIONS
    elif "ray" in outcomes:
        status = Status.INFEASIBLE
    else:  # no usable start, or every run lost its basis to rounding
        status = Status.NUMERICAL_ERROR if outcomes else Status.SINGULAR
    if last is None:
        last = (np.zeros(problem.n), np.full(problem.n, ACTIVE, dtype=np.int8))
    return status, last[0], last[1], rec.trace, rec.pivots


def _polish(problem: LCP, z: np.ndarray, state: np.ndarray, tol: float) -> tuple[np.ndarray, bool]:
    """The final branch choice re-solved from the original data with
    refinement, then Lemke's own ``z``; each also projected onto the bounds
    (a degenerate basic zone, ``z`` basic at its bound, carries a
    rounding-level value of either sign). Returns the first candidate whose
    certificate, recomputed from the original data, holds (else the least
    violating one)."""
    cands = []
    try:
        cands.append(solve_active_set(problem, state, refine_steps=2)[0])
    except SingularBlock:
        pass
    cands.append(z)
    C = ~problem.free
    lo = np.where(C, problem.lower, -np.inf)
    up = np.where(C, problem.upper, np.inf)
    cands = [c for z_ in cands for c in (z_, np.clip(z_, lo, up))]
    return _best(problem, cands, tol)


def _crossover(
    problem: LCP,
    z: np.ndarray,
    state: np.ndarray,
    tol: float,
    trace: list[IterationRecord],
    pivots: int,
    max_iter: int | None,
) -> tuple[np.ndarray, np.ndarray, bool, int]:
    """Principal pivoting (the factor kernel) from Lemke's branch choice.

    On badly conditioned problems the complementary basis Lemke ends on can
    be one pivot off the solution: a zone whose value is at the rounding
    level of the scaled tableau gets the wrong sign in the original data.
    The branch choice is then an excellent first estimate for principal
    pivoting, which decides from the original data. Its iterations are
    appended to the trace (numbered on from the pivots) and counted.

    From so close an estimate ``max(20, n)`` iterations suffice; a
    ``max_iter`` given to :func:`lemke` bounds this stage as well, as
    :func:`binlin.solve` documents for every stage."""
    from .driver import solve

    limit = max(20, problem.n) if max_iter is None else min(max(20, problem.n), int(max_iter))
    sol = solve(problem, method="factor", init=state == ACTIVE, tol=tol, max_iter=limit)
    if not sol.success:
        return z, state, False, pivots
    for rec in sol.trace[1:]:
        pivots += 1
        trace.append(replace(rec, iteration=pivots))
    return np.array(sol.z), np.array(sol.state), True, pivots
