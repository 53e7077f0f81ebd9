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
from ..scale import row_scales
from .factor import factor_at
from .kernel import ACTIVE, LOWER, UPPER, AbstractKernel, SingularBlock
from .linalg import factorize

__all__ = ["hidden_releases", "ROUNDING_MARGIN", "TRANSPOSED_MAX"]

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
