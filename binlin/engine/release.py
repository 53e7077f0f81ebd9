r"""Active zones that the tolerance calls degenerate but whose release would
not be.

An active zone whose ``z_i`` lies beyond its bound, by less than the
tolerance on its zone scale, is taken as degenerate by
:func:`~binlin.engine.driver.mis_specified`: ``z_i`` at its bound and
``w_i = 0`` both hold to within rounding, and either branch is right. The
zone scale of a variable without a diagonal term (an ideal diode's current,
``M_ii = 0``) comes through its column from the rows it enters, and in an
ill-conditioned system those can be far larger than what the zone itself
can carry: in a ladder of resistors from 1 micro-ohm to 1 peta-ohm, a diode
current of ``-4.8e-8`` A passed beside a node whose terms are ``5e6`` A,
while releasing that diode moved its own voltage ``w_i`` by 3.7 V, and three
node voltages with it (a false success, found once the factorisations
judged blocks in their own units).

So the zone is also judged by what its release would do. With the active
block's inverse ``G = M(A, A)^{-1}``, moving ``z_i`` to its bound ``b_i``
with its row released (``w_i`` free) gives

.. math::

    w_i = \frac{b_i - z_i}{G_{ii}},

the principal pivot on ``i``. Where ``G_ii > 0`` (the pivot a P-matrix
allows) and that ``w_i`` exceeds ``tol`` times its row's scale
``(|M||z|)_i + |q_i|``, the zone is not degenerate but on the wrong branch,
whatever its zone scale: the test is the one a released zone's ``w`` gets
(:func:`~binlin.engine.driver.mis_specified`), and it does not depend on the
units of ``z_i``. It is made only where ``z_i`` is beyond its bound by more
than ``ROUNDING_MARGIN`` times its own rounding, ``eps (|G| s_A)_i`` with
``s_A`` the active rows' scales (a sign below that is noise, and dividing
it by a small ``G_ii`` would make any zone look wrong). Zones strictly
inside their bounds cost nothing; the others one solve with the active
block's factor each, and the rounding one product ``|M||z|`` on the active
rows when a zone fails.

Found by ladders of resistors from 1 micro-ohm to 1 peta-ohm with ideal
diodes to biased nodes (``V = 5`` V): 2 of 17 seeded ladders had been
certified with diode currents as low as ``-3.9e-4`` A whose release moves
a diode's voltage by up to 4.7 V (the other branch, by an exact re-solve
in 80 digits), and a third (``-4.8e-8`` A, 3.7 V) once blocks were judged
equilibrated. Those three now end ``singular``, an honest failure; the 10
ladders certified agree with the exact re-solve of their branches (8 of
10 did before).
"""

from __future__ import annotations

import numpy as np

from ..problem import LCP
from ..scale import row_scales, zone_scale
from .factor import factor_at
from .kernel import ACTIVE, LOWER, UPPER, AbstractKernel, SingularBlock, wrong_sign
from .linalg import factorize

__all__ = ["hidden_entries", "hidden_releases", "ROUNDING_MARGIN", "TRANSPOSED_MAX"]

#: a zone's distance beyond its bound must exceed this many times its
#: first-order rounding for its release to be judged (a sign below that is
#: noise, and the pivot it would take is rounding over a small ``G_ii``)
ROUNDING_MARGIN = 16
#: for a non-symmetric ``M`` the rounding needs rows of the inverse, from a
#: dense factorisation of the transposed active block: up to this many rows
TRANSPOSED_MAX = 4000
_EPS = np.finfo(float).eps


def hidden_releases(
    problem: LCP,
    state: np.ndarray,
    z: np.ndarray,
    tol: float,
    kernel: AbstractKernel | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Active zones beyond a bound (within the tolerance) whose release
    gives a ``w_i`` beyond the tolerance of its row (see the module
    docstring), and the bound each goes to.

    Parameters
    ----------
    problem : LCP
    state : ndarray of int8
        The branch choice, ``z`` its solution.
    z : ndarray
    tol : float
        The driver's tolerance.
    kernel : AbstractKernel, optional
        A factor kernel at ``state``, whose factorisation is used; else the
        active block is factorised (only when some zone is beyond a bound).

    Returns
    -------
    rows, targets : ndarray
        The zones, in increasing order, and ``LOWER`` or ``UPPER`` for each;
        empty when there are none, or when the active block is singular
        (the driver's other tests then stand)."""
    act = (state == ACTIVE) & ~problem.free
    below = act & (z < problem.lower)
    above = act & (z > problem.upper)
    cand = np.flatnonzero(below | above)
    none = np.empty(0, np.int64), np.empty(0, np.int8)
    if cand.size == 0:
        return none
    A = np.flatnonzero(state == ACTIVE)
    pos = np.searchsorted(A, cand)
    try:
        G = factor_at(problem, state, kernel).solve(_unit_columns(A.size, pos))
    except SingularBlock:
        return none
    g = G[pos, np.arange(cand.size)]
    bound = np.where(below[cand], problem.lower[cand], problem.upper[cand])
    with np.errstate(divide="ignore", invalid="ignore"):
        released = (bound - z[cand]) / g
    s = row_scales(problem, z, cand, rounding=0.0)
    wrong = (g > 0) & np.isfinite(released) & (np.abs(released) > tol * s)
    if wrong.any():
        # and only where z_i is beyond its bound by more than its rounding,
        # eps (|G| s_A)_i to first order (the rows of G: its columns for a
        # symmetric M)
        k = np.flatnonzero(wrong)
        rows_G = G[:, k] if problem.symmetric else _inverse_rows(problem, A, pos[k])
        if rows_G is None:
            wrong[:] = False
        else:
            s_A = row_scales(problem, z, A, rounding=0.0)
            rounding = ROUNDING_MARGIN * _EPS * (np.abs(rows_G).T @ s_A)
            wrong[k] = np.abs(bound[k] - z[cand[k]]) > rounding
    rows = cand[wrong]
    return rows, np.where(below[rows], LOWER, UPPER).astype(np.int8)


def hidden_entries(
    problem: LCP,
    state: np.ndarray,
    z: np.ndarray,
    w: np.ndarray,
    tol: float,
    kernel: AbstractKernel | None = None,
) -> np.ndarray:
    r"""Zones at a bound whose ``w_i`` has the wrong sign (within the
    tolerance, beyond its rounding) and whose entering would not be
    degenerate: the counterpart of :func:`hidden_releases`.

    Making zone ``i`` active moves ``z_i`` off its bound by
    ``|w_i| / S_ii``, with the Schur complement

    .. math::

        S_{ii} = M_{ii} - M(i, A)\, M(A, A)^{-1} M(A, i),

    the pivot on ``i``. Where ``M`` is ill-conditioned, ``S_ii`` can be
    tiny: a cylinder on a finely gridded beam (``cond(W)`` near 1e13) was
    certified with a gap of ``-1e-9`` of its row's terms on a zone whose
    entering carries half the load of its neighbour. A zone is returned
    where ``S_ii`` exceeds ``ROUNDING_MARGIN`` times its rounding,
    ``eps (|M_ii| + |M(i, A)| |y|)`` with ``y = M(A, A)^{-1} M(A, i)``, and
    ``|w_i| / S_ii`` exceeds ``tol`` times the zones' scale
    (:func:`~binlin.scale.zone_scale`), as an active zone's ``z`` is judged
    by :func:`~binlin.engine.driver.mis_specified`. Zones whose ``w_i`` has
    the right sign, or the wrong one by at most ``ROUNDING_MARGIN`` times
    ``eps`` times its row's scale, cost nothing; the others one block
    ``M(A, cand)`` and one solve with the active block's factor.

    Parameters
    ----------
    problem : LCP
    state : ndarray of int8
        The branch choice, ``z`` its solution and ``w = M z + q`` (read on
        the rows at a bound only).
    z, w : ndarray
    tol : float
        The driver's tolerance.
    kernel : AbstractKernel, optional
        A factor kernel at ``state``, whose factorisation is used; else the
        active block is factorised (only when some zone is a candidate).

    Returns
    -------
    ndarray
        The zones, in increasing order (empty when there are none, or when
        the active block is singular)."""
    cand = np.flatnonzero(wrong_sign(state, w) & ~problem.free)
    none = np.empty(0, np.int64)
    if cand.size == 0:
        return none
    s = row_scales(problem, z, cand, rounding=0.0)
    cand = cand[np.abs(w[cand]) > ROUNDING_MARGIN * _EPS * s]
    A = np.flatnonzero(state == ACTIVE)
    if cand.size == 0 or A.size == 0:
        return none
    op = problem.operator
    MAc = op.block(A, cand)
    McA = MAc.T if problem.symmetric else op.block(cand, A)
    try:
        y = factor_at(problem, state, kernel).solve(MAc)
    except SingularBlock:
        return none
    d = op.diagonal()[cand]
    S = d - np.einsum("ij,ji->i", McA, y)
    rounding = ROUNDING_MARGIN * _EPS * (np.abs(d) + np.einsum("ij,ji->i", np.abs(McA), np.abs(y)))
    with np.errstate(divide="ignore", invalid="ignore"):
        moved = np.abs(w[cand]) / S
    enters = (S > rounding) & (moved > tol * zone_scale(problem, z))
    return cand[enters]


def _inverse_rows(problem: LCP, A: np.ndarray, pos: np.ndarray) -> np.ndarray | None:
    """Rows ``pos`` of ``M(A, A)^{-1}``, as columns, from a factorisation of
    the transposed block (dense; None above ``TRANSPOSED_MAX`` rows or for a
    singular block)."""
    if A.size > TRANSPOSED_MAX:
        return None
    try:
        return factorize(problem.operator.block(A, A).T).solve(_unit_columns(A.size, pos))
    except SingularBlock:
        return None


def _unit_columns(k: int, pos: np.ndarray) -> np.ndarray:
    """The columns ``pos`` of the ``k x k`` identity."""
    E = np.zeros((k, pos.size))
    E[pos, np.arange(pos.size)] = 1.0
    return E
