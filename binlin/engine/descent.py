r"""Descent steps: the primal active-set method, for a symmetric ``M`` whose
principal pivoting stalls.

For a symmetric ``M`` the LCP (with its bounds and equality rows) is the
stationarity condition of

.. math::

    \min_z f(z) = \tfrac12 z' M z + q' z
    \quad\text{subject to}\quad l_i \le z_i \le u_i ,

the equality rows being the unbounded ``z_i`` (the approach ``D`` of the
contact form, the node voltages of a circuit). Principal pivoting, the
paper's method, moves between branch choices whose iterates violate the
bounds until the last one; with a symmetric positive definite ``M`` outside
the class of the paper's section 5 its block steps can undo each other for
thousands of iterations (``n = 50``, eigenvalues 1 and ``1e-4``: 44,697
iterations with the safeguarded policy, 47,878 damped, where the budget is
1000).

A descent step keeps a point ``x`` inside the bounds instead. At a branch
choice with active set ``A`` the kernel's iterate ``z`` minimises ``f`` over
the face where the other zones sit at their bounds (for positive definite
blocks ``M(A, A)``). If ``z`` is inside the bounds it becomes ``x``, and the
most violated zones at a bound whose ``w`` has the wrong sign enter
(:func:`~binlin.engine.policies.most_violated`, as the damped policy admits
them); else ``x`` moves towards ``z`` as far as the bounds allow and the
zones it meets leave for those bounds. ``f`` never increases along the way
(``f`` is convex on the face and ``x`` lies on it), and falls at each face
the loop returns to, so no branch choice of a full step repeats: the loop
ends, in a number of steps of the order of the zones that change, at a
choice without a mis-specified zone (Lawson and Hanson's NNLS, and the
primal active-set method of convex quadratic programming; Nocedal and
Wright, *Numerical Optimization*, section 16.5). The same problem ends in
a few hundred steps. The kernel is the pivoting's own: each step is a flip
and an evaluation.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..scale import violation_size
from .kernel import ACTIVE, LOWER, AbstractKernel, SingularBlock
from .policies import most_violated

__all__ = ["descend"]

#: ``(state, z, w) -> (idx, target)``: the mis-specified rows and the state
#: each should move to (:func:`binlin.engine.driver.mis_specified`)
Judge = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
#: ``(toggled, count, z, w)``: called after each step (the driver's trace)
Record = Callable[[np.ndarray, int, np.ndarray, np.ndarray], None]


def descend(
    problem,
    kernel: AbstractKernel,
    z: np.ndarray,
    w: np.ndarray,
    judge: Judge,
    record: Record,
    steps: int,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Descent steps from the kernel's branch choice and its iterate
    ``(z, w)``, at most ``steps`` of them.

    Parameters
    ----------
    problem : LCP
        With a symmetric ``M``.
    kernel : AbstractKernel
        At the branch choice of ``(z, w)``; it is moved by the steps.
    z, w : ndarray
        The kernel's iterate there (the start ``x`` is ``z`` with its active
        zones put inside their bounds).
    judge : callable
        ``(state, z, w) -> (idx, target)``, the mis-specified rows.
    record : callable
        ``(toggled, count, z, w)``, called after every step.
    steps : int
        The budget.

    Returns
    -------
    (z, w) or None
        The iterate of a branch choice without mis-specified rows, or None
        if the budget ran out or a block was singular (the kernel is then at
        the branch choice of its last iterate, factorised).
    """
    lo, up = problem.lower, problem.upper
    diag = problem.operator.diagonal()
    x = np.clip(z, lo, up)
    for _ in range(steps):
        idx, target = judge(kernel.state, z, w)
        if idx.size == 0:
            return z, w
        leaving = kernel.state[idx] == ACTIVE
        if not leaving.any():  # z is inside the bounds: the face's minimum
            x = z.copy()
            v = violation_size(problem, idx, z, w, diag)
            keep = most_violated(v, int(np.count_nonzero(kernel.state == ACTIVE)))
            chosen, new = idx[keep], target[keep]
        else:
            cand, to = idx[leaving], target[leaving]
            bound = np.where(to == LOWER, lo[cand], up[cand])
            d = z[cand] - x[cand]
            with np.errstate(divide="ignore", invalid="ignore"):
                reach = np.where(d != 0.0, (bound - x[cand]) / d, 0.0)
            reach = np.clip(np.nan_to_num(reach, nan=0.0), 0.0, 1.0)
            alpha = float(reach.min())
            x = x + alpha * (z - x)
            hit = reach <= alpha
            chosen, new = cand[hit], to[hit]
            x[chosen] = bound[hit]
        before = kernel.state.copy()
        try:
            kernel.flip(chosen, new)
            z, w = kernel.evaluate()
        except SingularBlock:
            # a failed factorisation leaves the kernel without one: back to
            # the choice of the last iterate, which was regular
            kernel.start(before)
            return None
        record(chosen, idx.size, z, w)
    return None
