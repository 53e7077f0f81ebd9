"""The first estimate of the branch choice.

A good first estimate is what keeps the iteration count small (Figure 3 of
the paper). Rules, by the shape of the problem:

* no equality rows: of the zones where ``w`` has the wrong sign with every
  ``z`` at its bound (for the plain LCP, ``q_i < 0``), the 128 most violated
  by ``|w_i| / sqrt(M_ii)`` (all of them when there are fewer;
  :func:`~binlin.engine.policies.most_violated`); the damped steps of the
  default policy add the rest as needed. Taking every ``q_i < 0`` zone
  overshoots badly where entering zones relieve each other (a matrix with
  positive off-diagonal entries: planted on an exponential covariance with
  5 % of the zones active, ``q < 0`` on 63 % of them, and the first
  factorisation was 13 times the answer's);
* equality rows with a non-singular block ``M(F, F)`` (circuits: node
  voltages): solve the equality rows with every zone at its bound, and take
  the most violated of the zones whose ``w`` then has the wrong sign, as
  above;
* equality rows with a singular ``M(F, F)``, the bordered form of the
  contact problem (eq. 9): the paper's rule of section 4.2, zones where the
  separation is smaller than the deformation under an evenly spread load
  ``t`` (``t`` fixed by the equality rows, ``F/N`` for contact), made
  invariant to a constant added to ``W`` (the datum ``k`` of eq. 49) by
  measuring both from their smallest values:
  ``q_i - min(q) < u_i - min(u)`` with ``u = t W 1``. The zone of least
  separation is always included, so the start is never the singular empty
  contact.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import qr

from ..problem import LCP
from ..scale import violation_size
from .kernel import ACTIVE, LOWER, UPPER, SingularBlock, nonbasic_values, wrong_sign
from .linalg import factorize
from .policies import most_violated
from .sparse import SparseFactor

__all__ = ["bound_state", "default_state", "regular_state", "state_from_init"]


def bound_state(problem: LCP) -> np.ndarray:
    """Every zone at a bound (lower where finite), equality rows active."""
    state = np.where(np.isfinite(problem.lower), LOWER, UPPER).astype(np.int8)
    state[problem.free] = ACTIVE
    return state


def _most_violated_wrong_sign(
    problem: LCP, state: np.ndarray, w: np.ndarray, rows, single: bool
) -> None:
    """Make active the most violated of ``rows`` whose ``w`` has the wrong
    sign for their bound (in place; only the most violated one if
    ``single``)."""
    wrong = rows[wrong_sign(state[rows], w[rows])]
    if wrong.size:
        z = nonbasic_values(problem, state)
        v = violation_size(problem, wrong, z, w, problem.operator.diagonal())
        if single:
            state[wrong[np.argmax(v)]] = ACTIVE
        else:
            state[wrong[most_violated(v, int((state == ACTIVE).sum()), share=0.0)]] = ACTIVE


def default_state(problem: LCP, single: bool = False) -> np.ndarray:
    """The default first estimate (see the module docstring).

    With ``single``, the same rule keeps only its most violated zone (for
    the contact form, the zone of least separation): the start that the
    driver falls back to when the first estimate's block is numerically
    singular, as a large block of an ill-conditioned ``M`` can be (a beam's
    compliance on a fine grid: the paper's rule marks 2738 of 3000 zones,
    the answer has 4, and ``W`` a condition of 4e13)."""
    op, q = problem.operator, problem.q
    state = bound_state(problem)
    b = nonbasic_values(problem, state)
    F = np.flatnonzero(problem.free)
    C = np.flatnonzero(~problem.free)
    base = q + op.matvec(b) if b.any() else q
    if F.size == 0:
        _most_violated_wrong_sign(problem, state, base, C, single)
        return state
    if C.size == 0:
        return state
    try:
        if op.sparse:  # the equality rows' block as a sparse matrix, not F x F dense
            factor = SparseFactor(op, bool(problem.symmetric), problem.free)
            factor.reset(problem.free)
            zF = factor.solve(-base[F])
        else:
            zF = factorize(op.block(F, F)).solve(-base[F])
    except SingularBlock:
        return _paper_rule(problem, state, F, C, single)
    x = np.zeros(problem.n)
    x[F] = zF
    _most_violated_wrong_sign(problem, state, base + op.matvec(x), C, single)
    return state


def _paper_rule(
    problem: LCP, state: np.ndarray, F: np.ndarray, C: np.ndarray, single: bool
) -> np.ndarray:
    op, q = problem.operator, problem.q
    qC = q[C]
    state[C[np.argmin(qC)]] = ACTIVE
    if single:
        return state
    s = op.block(F, C).sum(axis=1)  # equality rows under a unit load in every zone
    ss = float(s @ s)
    if ss > 0:
        t = -float(s @ q[F]) / ss
        u = t * op.column_sum(C)[C]  # a threshold only: the cheapest product, kept
        if t > 0:
            state[C[(qC - qC.min()) < (u - u.min())]] = ACTIVE
    return state


def regular_state(problem: LCP, state: np.ndarray) -> np.ndarray:
    """``state`` with zones made active until the equality rows can be solved.

    When ``M(F, F)`` is singular with nullity ``k`` (a raw MLCP whose free
    variables are fixed only through the zones: node voltages of a circuit
    held by its diodes), an active block is regular only if the active zones
    couple to the ``k`` null directions on both sides. Those zones are picked
    by QR with column pivoting of ``[U0' M(F, C); (M(C, F) V0)']``, with
    ``U0``, ``V0`` the left and right null vectors; the pivot steps then
    correct whatever the choice got wrong.
    """
    F = np.flatnonzero(problem.free)
    C = np.flatnonzero(~problem.free & (state != ACTIVE))
    if F.size == 0 or C.size == 0:
        return state
    op = problem.operator
    MFF = op.block(F, F)
    top = float(np.abs(MFF).max(initial=0.0))
    try:  # in units of its largest entry (entries near the float maximum)
        U, sv, Vt = np.linalg.svd(MFF / top if top > 0.0 else MFF)
    except np.linalg.LinAlgError:  # not decided: the pivot steps start from the state as it is
        return state
    rank = int((sv > sv.max(initial=0.0) * F.size * np.finfo(float).eps).sum()) if sv.size else 0
    k = F.size - rank
    if k == 0:
        return state
    U0, V0 = U[:, rank:], Vt[rank:].T
    score = np.vstack([U0.T @ op.block(F, C), (op.block(C, F) @ V0).T])
    _, _, piv = qr(score, pivoting=True, mode="economic")
    out = state.copy()
    out[C[piv[:k]]] = ACTIVE
    return out


def state_from_init(problem: LCP, init) -> np.ndarray:
    """Turn the user's ``init`` into a state vector.

    ``init`` may be a boolean mask or an index list of rows assumed active
    (``z`` basic, ``w = 0``), or a previous :class:`~binlin.Solution` (warm
    start from its branch choice, bounds included).
    Equality rows are always active.
    """
    from ..errors import ProblemError
    from ..solution import Solution

    n = problem.n
    if isinstance(init, Solution):
        if init.state.shape != (n,):
            raise ProblemError(f"init: the Solution has {init.state.size} rows, the problem {n}")
        state = init.state.astype(np.int8).copy()
    else:
        from ..arrays import row_indices

        what = "give a boolean mask, a list of row indices, or a Solution"
        if isinstance(init, (str, bytes)):
            raise ProblemError(f"init: {what}")
        try:
            rows = row_indices(init, n, "init")
        except ProblemError as exc:
            if "must be a list of integer" not in str(exc):
                raise
            raise ProblemError(f"init: {what}") from None
        state = bound_state(problem)
        state[rows] = ACTIVE
    bad_lo = (state == LOWER) & ~np.isfinite(problem.lower)
    bad_up = (state == UPPER) & ~np.isfinite(problem.upper)
    state[bad_lo | bad_up] = ACTIVE
    state[problem.free] = ACTIVE
    return state
