"""Which mis-specified zones to reverse: the policy, separate from the kernel.

The paper's rule (section 4.2, step 3) reverses every mis-specified zone at
once, a *block principal pivot*. That is fast but can cycle when ``M`` is a
P-matrix that lacks the structure of the paper's section 5. The
:class:`SafeguardedBlockPolicy` follows Judice and Pires (1994) and Kim and
Park (2008) in counting the mis-specified zones and allowing ``max_stall``
block steps without a new lowest count before a single principal pivot by
Murty's least-index rule (finite for every P-matrix, Murty 1974); it also
recognises a branch choice it has met before (a cycle of block steps) and
pivots singly from there.

Why not Judice and Pires' rule as published (single pivots until the count
beats its best): Murty's least-index rule takes ``2^n - 1`` pivots on Murty's
and Fathi's examples in the upper-triangular orientation, and the count on
those examples is not monotone under block steps (it halves and jumps back),
so the published safeguard enters that exponential path (Fathi, upper,
``n = 24``: 543 iterations, ``n = 48``: more than 5000). Block steps alone
solve both orientations in ``n - 1`` iterations. Here a stalled count earns
one single pivot, then block steps resume, and the exact cycle test keeps
the whole finite (see :class:`SafeguardedBlockPolicy`).

The :class:`DampedBlockPolicy` (the default of the ``"auto"`` and
``"factor"`` methods) adds one rule to the safeguarded one: zones *entering*
the active set are admitted most violated first, and only a bounded number
per step (:func:`most_violated`). Reversing every mis-specified zone at once
overshoots where entering zones relieve each other (a load-controlled
contact whose first approach is too deep, a matrix with large positive
off-diagonal entries): the overshoot then costs a factorisation larger than
the answer's and many steps that release a zone or two each. Zones leaving
the active set are always all reversed, as in the paper's rule.

A policy sees index sets, the branch state and the size of each zone's
violation, never the kernel or the domain.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..arrays import checked_count
from ..errors import ParameterError
from .kernel import ACTIVE

__all__ = [
    "AbstractPolicy",
    "BlockPolicy",
    "SafeguardedBlockPolicy",
    "SinglePivotPolicy",
    "DampedBlockPolicy",
    "POLICIES",
    "most_violated",
    "make_policy",
]

#: entering zones are admitted only if their violation is at least this share
#: of the largest one (see :func:`most_violated`)
ENTER_SHARE = 0.5
#: ... unless they number at most this share of the active set: then all enter
ENTER_TAIL = 1.0 / 3.0
#: at most ``max(ENTER_MIN, ENTER_GROWTH * |A|)`` zones enter in one step
ENTER_MIN = 128
ENTER_GROWTH = 0.5


def most_violated(
    violation: np.ndarray,
    n_active: int,
    share: float = ENTER_SHARE,
    minimum: int = ENTER_MIN,
    growth: float = ENTER_GROWTH,
    tail: float = ENTER_TAIL,
) -> np.ndarray:
    r"""Positions of the entering zones to admit in one step.

    With ``v_i`` the size of zone ``i``'s violation on a scale comparable
    across zones (the driver passes :func:`binlin.scale.violation_size`,
    ``|w_i| / sqrt(M_ii)`` for an entering zone), admit the zones with

    .. math::

        v_i \ge \text{share} \cdot \max_j v_j ,

    largest first, at most ``max(minimum, growth * n_active)`` of them (so
    the active set grows geometrically instead of jumping to a superset of
    the answer). When the candidates number at most ``tail * n_active``, the
    share test is dropped and all of them enter: in the tail of a solve,
    zones with small violations still have to enter, and holding them back
    cost a step each time, while the overshoot this risks is at most
    ``tail * n_active`` zones. Zones whose ``v_i`` is infinite (a zero
    diagonal) are always admitted.

    Parameters
    ----------
    violation : ndarray
        ``v_i >= 0`` of the candidate zones.
    n_active : int
        Current size of the active set.

    Returns
    -------
    ndarray of int
        Sorted positions into ``violation``.
    """
    violation = np.asarray(violation, dtype=float)
    finite = np.isfinite(violation)
    pos = np.flatnonzero(~finite)
    if finite.any():
        f = np.flatnonzero(finite)
        if f.size > tail * n_active:
            f = f[violation[f] >= share * violation[f].max()]
        cap = max(int(minimum), int(growth * n_active)) - pos.size
        if f.size > cap:
            f = f[np.argsort(-violation[f], kind="stable")[: max(cap, 1)]]
        pos = np.concatenate([pos, f])
    return np.sort(pos)


class AbstractPolicy(ABC):
    """Chooses the zones to reverse from the currently mis-specified ones."""

    name: str
    #: whether a block step that only releases zones is extended by the
    #: kernel's removal chain (:meth:`~binlin.engine.kernel.AbstractKernel.removal_chain`)
    chain_removals: bool = False
    #: whether a run of a symmetric ``M`` that stalls may go on by descent
    #: steps (:mod:`binlin.engine.descent`): the safeguarded policies' last
    #: resort; the paper's bare rule and Murty's rule are taken as asked
    descent: bool = False

    def reset(self) -> None:  # noqa: B027 - a no-op by default: stateless policies keep it
        """Forget the history (called once at the start of a solve)."""

    @abstractmethod
    def choose(
        self,
        infeasible: np.ndarray,
        state: np.ndarray | None = None,
        violation: np.ndarray | None = None,
    ) -> tuple[np.ndarray, str]:
        """Return ``(zones to reverse, rule)`` for the sorted, non-empty
        index array ``infeasible`` at the branch ``state`` (per row, as in
        :mod:`binlin.engine.kernel`); ``violation`` (aligned with
        ``infeasible``, non-negative) says how wrong each zone is. ``rule``
        is ``"block"`` or ``"single"``; a subset of the zones is a block
        step too."""


class BlockPolicy(AbstractPolicy):
    """The paper's rule: reverse every mis-specified zone (no safeguard)."""

    name = "block"

    def choose(
        self,
        infeasible: np.ndarray,
        state: np.ndarray | None = None,
        violation: np.ndarray | None = None,
    ) -> tuple[np.ndarray, str]:
        return infeasible, "block"


class SinglePivotPolicy(AbstractPolicy):
    """Murty's least-index rule: reverse only the lowest-index mis-specified
    zone. Finite for every P-matrix, but may take 2^n - 1 pivots."""

    name = "single"

    def choose(
        self,
        infeasible: np.ndarray,
        state: np.ndarray | None = None,
        violation: np.ndarray | None = None,
    ) -> tuple[np.ndarray, str]:
        return infeasible[:1], "single"


class SafeguardedBlockPolicy(AbstractPolicy):
    """Block pivoting with a count safeguard and an exact cycle test.

    At each iterate, with ``count`` the number of mis-specified zones:

    1. if this branch state was met before (the block steps are cycling),
       reverse the least-index mis-specified zone (Murty's rule);
    2. else if ``count`` is a new lowest, reverse every mis-specified zone
       (the paper's rule) and restore the stall budget;
    3. else if the budget is not spent, take a block step and spend one;
    4. else take one least-index single pivot and restore the budget.

    Finite for every P-matrix: block steps and rule-4 pivots are taken only
    from branch states met for the first time, so there are fewer of them
    than states; rule-1 pivots come in runs from states met before, and each
    run is a sequence of Murty least-index pivots, which ends for a P-matrix
    (Murty 1974). States are remembered by a 64-bit hash of the state vector
    (a collision costs at most one extra single pivot).

    Parameters
    ----------
    max_stall : int
        Block steps allowed without lowering the best count before a single
        pivot (3, as in Judice and Pires 1994): an integer of at least 0.

    Raises
    ------
    ParameterError
        For a ``max_stall`` that is not an integer of at least 0, as
        ``solve(max_stall=...)`` refuses it (a bool, ``1.5`` or ``"3"``
        would otherwise be read as another count).
    """

    name = "safeguarded"
    descent = True

    def __init__(self, max_stall: int = 3) -> None:
        self.max_stall = checked_count(max_stall, 0, "max_stall")
        self.reset()

    def reset(self) -> None:
        self.best = np.inf
        self.stall = self.max_stall
        self.seen: set[int] = set()

    def choose(
        self,
        infeasible: np.ndarray,
        state: np.ndarray | None = None,
        violation: np.ndarray | None = None,
    ) -> tuple[np.ndarray, str]:
        if state is not None:
            key = hash(np.ascontiguousarray(state).tobytes())
            if key in self.seen:
                return infeasible[:1], "single"
            self.seen.add(key)
        count = infeasible.size
        if count < self.best:
            self.best = count
            self.stall = self.max_stall
            return self._block(infeasible, state, violation), "block"
        if self.stall > 0:
            self.stall -= 1
            return self._block(infeasible, state, violation), "block"
        self.stall = self.max_stall
        return infeasible[:1], "single"

    def _block(
        self, infeasible: np.ndarray, state: np.ndarray | None, violation: np.ndarray | None
    ) -> np.ndarray:
        """The zones of a block step: all of them (the paper's rule)."""
        return infeasible


class DampedBlockPolicy(SafeguardedBlockPolicy):
    """The safeguarded policy whose block steps admit entering zones most
    violated first and in bounded number (:func:`most_violated`); zones
    leaving the active set all reverse.

    The damping is for zones that relieve each other (positive coupling:
    contact, covariances). After a damped step the policy counts, among the
    zones at a bound that it did not admit, how many the step relieved
    (mis-specified before, not now) and how many it made mis-specified. If
    the second count is at least ``MIXED`` times the larger of the first and
    the number of zones the step admitted, the coupling has mixed signs, the
    admitted zones do not stand in for the others, and from then on block
    steps admit every entering zone, as the paper's rule does. (Against the
    relieved count alone, a few zones made mis-specified by a large step on
    a weakly coupled matrix, such as an exponential covariance of short
    range, read as mixed signs: the undamped step then jumped from 697 to
    4513 zones for an answer of 2957, at n = 5000.)

    Damping also stops once a damped step removes less than ``RELIEF`` of
    the held-back zones' violation (the sum of :func:`most_violated`'s
    measure over them, before and after): the admitted zones do not stand
    in for the others. That is the coupling of a local ``M`` with negative
    off-diagonal entries (a banded stiffness, an M-matrix), where an
    admitted zone only deepens its neighbour's violation: on a bordered
    contact with a tridiagonal ``W`` each step admitted the two most
    violated zones, one per edge of the band, and removed 0.6-0.8 % of the
    others' violation, 70 iterations at n = 5000 and 1234 at n = 50,000
    (now 5). On the oracle benchmark's families, where damping is for,
    each damped step removes 20 % to 97 % of it (the least on the SPD
    family at 90 %).

    Still finite for every P-matrix: the argument of
    :class:`SafeguardedBlockPolicy` never uses which zones a block step
    reverses, only that block steps are taken from branch states met for
    the first time.
    """

    name = "damped"
    #: zones made mis-specified, per zone relieved or admitted, from which
    #: damping stops
    MIXED = 0.5
    #: share of the held-back zones' violation that a damped step must
    #: remove for damping to go on
    RELIEF = 0.05
    chain_removals = True

    def reset(self) -> None:
        super().reset()
        self._held: np.ndarray | None = None
        self._held_violation = np.empty(0)
        self._admitted = 0
        self._damp = True

    def _block(
        self, infeasible: np.ndarray, state: np.ndarray | None, violation: np.ndarray | None
    ) -> np.ndarray:
        if state is None or violation is None:
            return infeasible
        entering = state[infeasible] != ACTIVE
        e = infeasible[entering]
        if self._held is not None and self._damp:
            mark = np.zeros(state.size, dtype=bool)
            mark[e] = True
            still = int(np.count_nonzero(mark[self._held]))  # held back, still entering
            relieved, worsened = self._held.size - still, e.size - still
            self._damp = worsened < self.MIXED * max(relieved, self._admitted) or worsened == 0
            now = np.zeros(state.size)
            now[infeasible] = violation
            before = float(self._held_violation.sum())
            relief = 1.0 - float(now[self._held].sum()) / before if before > 0 else 1.0
            self._damp = self._damp and relief >= self.RELIEF
        self._held = None
        if not self._damp or e.size == 0:
            return infeasible
        pos = np.flatnonzero(entering)
        keep = ~entering
        keep[pos[most_violated(violation[pos], int((state == ACTIVE).sum()))]] = True
        if keep.all():
            return infeasible
        self._held = infeasible[~keep]
        self._held_violation = violation[~keep]
        self._admitted = int(np.count_nonzero(keep & entering))
        return infeasible[keep]


POLICIES: dict[str, type[AbstractPolicy]] = {
    "damped": DampedBlockPolicy,
    "safeguarded": SafeguardedBlockPolicy,
    "block": BlockPolicy,
    "single": SinglePivotPolicy,
}

#: the paper's kernels keep the paper's rule (with the safeguard), so that
#: they remain the reference for the method; the default kernel is damped
_DEFAULT_POLICY = {"resolve": "safeguarded", "storage": "safeguarded", "schur": "safeguarded"}


def make_policy(policy, max_stall: int = 3, method: str = "auto") -> AbstractPolicy:
    """The policy object for ``solve(..., policy=policy, max_stall=...)``:
    ``None`` gives the method's default (``"damped"`` for ``"auto"`` and
    ``"factor"``, ``"safeguarded"`` for the paper's kernels)."""
    # checked even for a policy object or a policy without a stall budget,
    # as the constructors check it
    checked_count(max_stall, 0, "max_stall")
    if policy is None:
        policy = _DEFAULT_POLICY.get(method, "damped")
    if isinstance(policy, AbstractPolicy):
        return policy
    if not isinstance(policy, str):
        raise ParameterError("policy: give a policy name or an AbstractPolicy instance")
    if policy not in POLICIES:
        raise ParameterError(
            f"policy: unknown policy {policy!r}; choose one of {', '.join(POLICIES)}"
        )
    cls = POLICIES[policy]
    if issubclass(cls, SafeguardedBlockPolicy):
        return cls(max_stall)
    return cls()
