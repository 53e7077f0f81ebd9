r"""Every branch choice of a small problem, tried in turn.

For a matrix that is neither P nor copositive-plus, principal pivoting may
wander and Lemke's method may end on a ray although a solution exists (the
LCP is NP-hard in general): on random Gaussian problems of 2 to 10 zones
with a solution, ``auto`` missed 15 of 122 that way. A problem of a few
zones has few branch choices, though: each zone is at a bound or active,
so the choices number at most ``3^k`` for ``k`` zones (``2^k`` for one
finite bound each). :func:`consistent_choices` solves the active block of
each choice (eq. 5 restricted to its rows, as every kernel does), fewest
active zones first, and returns the first whose iterate is consistent:
``z`` within its bounds on the active zones and ``w`` of the right sign on
the others, to the driver's tolerance. The driver tries it only for
``method="auto"`` after Lemke's method has failed on a problem of at most
``MAX_CHOICES`` choices whose ``M`` is not positive semidefinite
(for a PSD ``M``, a ray of Lemke's method proves there is no solution), and
certifies the answer against the original data like any other.

A choice whose active block is singular (to the kernels' test,
:func:`~binlin.engine.linalg.factorize`) has no unique iterate but may
have many (a degenerate solution, every complementary basis of which is
singular: ``M = [[-1, 1], [0, 0]]``, ``q = (-1, 0)`` has ``z = (0, t)``
for every ``t >= 1``). Its iterates are the points of a polyhedron, the
active rows' equations ``M_AA z_A = -q_A - M_AI z_I`` with ``z_A`` within
its bounds and ``w`` of the right sign on the other rows, so one is
looked for by linear programming (scipy's HiGHS, :func:`_degenerate`).
Of 400 random problems of 2 to 5 zones with entries in ``{-1, 0, 1}``,
6 had solutions only on such choices; all are found now.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..problem import LCP
from .kernel import ACTIVE, LOWER, UPPER, SingularBlock
from .linalg import factorize

__all__ = [
    "MAX_CHOICES",
    "DECIDED_RCOND",
    "Tally",
    "choices",
    "consistent_choices",
    "positive_semidefinite",
]

#: problems with at most this many branch choices are enumerated
MAX_CHOICES = 4096
#: a choice whose iterate is inconsistent counts as decided (towards a
#: proof that there is no solution) only if its block's reciprocal
#: condition is at least this: the iterate's error, about ``eps / rcond``,
#: is then far below any tolerance binlin accepts
DECIDED_RCOND = 1e-4


@dataclass
class Tally:
    """What a run of :func:`consistent_choices` did: choices ``tried``, of
    them ``consistent`` (yielded) and ``undecided`` (a singular block whose
    LP ended without an answer, or an inconsistent iterate of a block of
    reciprocal condition below ``DECIDED_RCOND``). A run through every
    choice with none consistent and none undecided shows, to the
    tolerance, that the problem has no solution."""

    tried: int = 0
    consistent: int = 0
    undecided: int = 0


def _options(problem: LCP) -> list[tuple[int, ...]]:
    """The branches each row can take: its bounds that are finite, and
    active (equality rows: active only)."""
    out: list[tuple[int, ...]] = []
    for i in range(problem.n):
        if problem.free[i]:
            out.append((ACTIVE,))
            continue
        bounds = []
        if np.isfinite(problem.lower[i]):
            bounds.append(LOWER)
        if np.isfinite(problem.upper[i]):
            bounds.append(UPPER)
        out.append((*bounds, ACTIVE))
    return out


def choices(problem: LCP) -> int:
    """The number of branch choices of ``problem``."""
    count = 1
    for opts in _options(problem):
        count *= len(opts)
        if count > MAX_CHOICES:
            break
    return count


def positive_semidefinite(problem: LCP) -> bool:
    """Whether ``x' M x >= 0`` for every ``x`` (the symmetric part's least
    eigenvalue, to rounding of its largest): then ``M`` is copositive-plus
    and a ray of Lemke's method proves that there is no solution."""
    M = problem.operator.to_dense()
    top = float(np.abs(M).max(initial=0.0))
    if top > 0.0:  # in units of its largest entry: M + M' of entries near 1e308 overflowed
        M = M / top
    try:
        ev = np.linalg.eigvalsh((M + M.T) / 2.0)
    except np.linalg.LinAlgError:  # not decided: taken as not semidefinite (a ray proves nothing)
        return False
    return bool(ev[0] >= -problem.n * np.finfo(float).eps * max(abs(ev[0]), abs(ev[-1])))


def _degenerate(
    M: np.ndarray, q: np.ndarray, state: np.ndarray, z: np.ndarray, lo, up
) -> tuple[np.ndarray | None, bool]:
    """``z_A`` of a choice whose active block is singular: a point of
    ``M_AA z_A = -q_A - M_AI z_I``, ``lo_A <= z_A <= up_A``, ``w >= 0`` on
    the rows at their lower bound and ``w <= 0`` on those at their upper
    one (``z_I`` the bounds, in ``z``), found by HiGHS. Returns ``(z_A or
    None, decided)``: ``decided`` is False when HiGHS ended without saying
    whether there is one."""
    from scipy.optimize import linprog

    A, low, high = state == ACTIVE, state == LOWER, state == UPPER
    base = q + M[:, ~A] @ z[~A]  # w = M(:, A) z_A + base
    rows = np.concatenate([-M[np.ix_(low, A)], M[np.ix_(high, A)]])
    limit = np.concatenate([base[low], -base[high]])
    res = linprog(
        np.zeros(int(A.sum())),
        A_ub=rows if rows.size else None,
        b_ub=limit if rows.size else None,
        A_eq=M[np.ix_(A, A)],
        b_eq=-base[A],
        bounds=np.column_stack([lo[A], up[A]]),
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10},
    )
    if res.status == 0:
        return np.asarray(res.x, dtype=np.float64), True
    return None, res.status == 2  # 2: infeasible


def consistent_choices(
    problem: LCP, tol: float, tally: Tally | None = None
) -> Iterator[tuple[np.ndarray, np.ndarray, int]]:
    """Every consistent branch choice, fewest active zones first (for a
    choice whose active block is singular, one of its iterates, if it has
    any: :func:`_degenerate`).

    Parameters
    ----------
    problem : LCP
        A problem of at most ``MAX_CHOICES`` choices (:func:`choices`): its
        ``M`` is made dense.
    tol : float
        Relative tolerance: ``z`` on the scale ``max(1, max|z|)``, ``w_i`` on
        its row's terms ``(|M||z|)_i + |q_i|``.
    tally : Tally, optional
        Updated with what the run does.

    Yields
    ------
    z : ndarray
        The choice's iterate (bounds on the rows not active).
    state : ndarray of int8
        The choice (``ACTIVE``, ``LOWER``, ``UPPER`` per row).
    tried : int
        Choices tried so far, this one included.
    """
    M = problem.operator.to_dense()
    q, lo, up = problem.q, problem.lower, problem.upper
    absM = np.abs(M)
    every = sorted(itertools.product(*_options(problem)), key=lambda s: s.count(ACTIVE))
    tally = Tally() if tally is None else tally
    for tried, choice in enumerate(every, start=1):
        tally.tried = tried
        state = np.array(choice, dtype=np.int8)
        A = state == ACTIVE
        z = np.where(state == LOWER, lo, np.where(state == UPPER, up, 0.0))
        sure = True  # whether an inconsistent iterate decides the choice
        if A.any():
            rhs = -(q[A] + M[np.ix_(A, ~A)] @ z[~A])
            try:
                block = factorize(M[np.ix_(A, A)])
                z[A] = block.solve(rhs)
                sure = block.rcond >= DECIDED_RCOND
            except SingularBlock:
                zA, decided = _degenerate(M, q, state, z, lo, up)
                if zA is None:
                    tally.undecided += not decided
                    continue
                z[A] = zA
        w = M @ z + q
        tz = tol * max(1.0, float(np.abs(z).max(initial=0.0)))
        s = tol * (absM @ np.abs(z) + np.abs(q))
        low, high = state == LOWER, state == UPPER
        if (
            np.all((z[A] >= lo[A] - tz) & (z[A] <= up[A] + tz))
            and np.all(w[low] >= -s[low])
            and np.all(w[high] <= s[high])
        ):
            tally.consistent += 1
            yield z, state, tried
        elif not sure:
            tally.undecided += 1
