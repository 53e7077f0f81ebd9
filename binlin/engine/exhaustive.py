r"""Every branch choice of a small problem, tried in turn.

For a matrix that is neither P nor copositive-plus, principal pivoting may
wander and Lemke's method may end on a ray although a solution exists (the
LCP is NP-hard in general): on random Gaussian problems of 2 to 10 zones
with a solution, ``auto`` missed 15 of 122 that way. A problem of a few
zones has few branch choices, though: each zone is at a bound or active,
so the choices number at most ``3^k`` for ``k`` zones (``2^k`` for one
finite bound each). :func:`enumerate_choices` solves the active block of
each choice (eq. 5 restricted to its rows, as every kernel does), fewest
active zones first, and returns the first whose iterate is consistent:
``z`` within its bounds on the active zones and ``w`` of the right sign on
the others, to the driver's tolerance. The driver tries it only for
``method="auto"`` after Lemke's method has failed on a problem of at most
``MAX_CHOICES`` choices whose ``M`` is not positive semidefinite
(for a PSD ``M``, a ray of Lemke's method proves there is no solution), and
certifies the answer against the original data like any other.

A choice whose active block is singular (to the kernels' test,
:func:`~binlin.engine.linalg.factorize`) is skipped, so a solution whose
every complementary basis is singular (a degenerate one) is not found:
finding none is no proof that none exists, and the driver then keeps
Lemke's status.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np

from ..problem import LCP
from .kernel import ACTIVE, LOWER, UPPER, SingularBlock
from .linalg import factorize

__all__ = ["MAX_CHOICES", "choices", "consistent_choices", "positive_semidefinite"]

#: problems with at most this many branch choices are enumerated
MAX_CHOICES = 4096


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
    ev = np.linalg.eigvalsh((M + M.T) / 2.0)
    return bool(ev[0] >= -problem.n * np.finfo(float).eps * max(abs(ev[0]), abs(ev[-1])))


def consistent_choices(problem: LCP, tol: float) -> Iterator[tuple[np.ndarray, np.ndarray, int]]:
    """Every consistent branch choice, fewest active zones first (choices
    whose active block is singular are skipped).

    Parameters
    ----------
    problem : LCP
        A problem of at most ``MAX_CHOICES`` choices (:func:`choices`): its
        ``M`` is made dense.
    tol : float
        Relative tolerance: ``z`` on the scale ``max(1, max|z|)``, ``w_i`` on
        its row's terms ``(|M||z|)_i + |q_i|``.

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
    for tried, choice in enumerate(every, start=1):
        state = np.array(choice, dtype=np.int8)
        A = state == ACTIVE
        z = np.where(state == LOWER, lo, np.where(state == UPPER, up, 0.0))
        if A.any():
            rhs = -(q[A] + M[np.ix_(A, ~A)] @ z[~A])
            try:
                z[A] = factorize(M[np.ix_(A, A)]).solve(rhs)
            except SingularBlock:
                continue
        w = M @ z + q
        tz = tol * max(1.0, float(np.abs(z).max(initial=0.0)))
        s = tol * (absM @ np.abs(z) + np.abs(q))
        low, high = state == LOWER, state == UPPER
        if (
            np.all((z[A] >= lo[A] - tz) & (z[A] <= up[A] + tz))
            and np.all(w[low] >= -s[low])
            and np.all(w[high] <= s[high])
        ):
            yield z, state, tried
