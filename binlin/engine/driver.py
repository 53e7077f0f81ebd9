r"""The pivot engine: one loop for every kernel and policy.

.. math::

    \text{find } z, w:\quad w = M z + q,\quad
    l_i \le z_i \le u_i,\quad
    z_i = l_i \Rightarrow w_i \ge 0,\;
    l_i < z_i < u_i \Rightarrow w_i = 0,\;
    z_i = u_i \Rightarrow w_i \le 0

(the plain LCP has ``l = 0``, ``u = inf``; equality rows ``l = -inf``,
``u = inf``). The loop is the paper's section 4.2:

1. start from a branch choice (``init``, or the estimate of
   :mod:`binlin.engine.initial`);
2. the *kernel* computes the iterate for that choice (eq. 5, eq. 25 or
   eq. 48, or a factorised active block);
3. the zones whose test vector (eq. 6) is negative beyond the tolerance are
   mis-specified; if there are none, stop;
4. the *policy* picks which of them to reverse; the kernel updates; go to 2.

Then the final branch choice is re-solved once from the original data with
a step of iterative refinement (the reported solution does not carry the
rounding of however many storage-matrix updates; the default kernel, whose
factor is of that very block, refines its last iterate instead), re-checked,
and certified; a consistent choice that fails the certificate is solved once
more block by block (:func:`~binlin.engine.factor.solve_by_blocks`: each
variable from only what it depends on, so a degenerate zone that its row
fixes alone is exactly at its bound) and certified afresh. Only a certified
solution has ``success=True``. A problem
with equality rows that fails is tried once more without the equality rows
that are combinations of the others (:mod:`binlin.engine.redundant`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import ParameterError, SolveError
from ..farkas import check_infeasibility
from ..farkas import search as find_infeasibility
from ..flags import check_flag
from ..problem import LCP, as_lcp
from ..scale import (
    ZERO_IN_NAME,
    basic_variables,
    carried_rounding,
    component_scales,
    dependence_scales,
    known_scales,
    own_scales,
    row_scale_bound,
    row_scales,
    violation_size,
    zone_scale,
    zone_scales,
)
from ..solution import IterationRecord, Solution, Status, checked_tol
from .descent import descend
from .exhaustive import MAX_CHOICES, Tally, choices, consistent_choices, positive_semidefinite
from .factor import FactorKernel, solve_active_set, solve_by_blocks
from .initial import bound_state, default_state, regular_state, state_from_init
from .kernel import ACTIVE, LOWER, UPPER, AbstractKernel, SingularBlock, wrong_sign
from .policies import AbstractPolicy, make_policy
from .reducible import Elimination, components, triangular_components
from .redundant import without_dependent_rows
from .release import hidden_entries, hidden_releases
from .resolve import ResolveKernel
from .schur import SchurKernel
from .storage import StorageKernel
from .threads import serial

__all__ = ["solve", "solve_lcp", "KERNELS", "METHODS"]

KERNELS: dict[str, type[AbstractKernel]] = {
    k.name: k for k in (ResolveKernel, StorageKernel, SchurKernel, FactorKernel)
}
METHODS = ("auto", *KERNELS, "lemke")

#: repeated polish rounds allowed when the final re-solve disagrees with a kernel
_POLISH_ROUNDS = 3


def checked_method(method: Any) -> str:
    """``method``, checked to be one of :data:`METHODS`.

    Raises
    ------
    ParameterError
        Naming ``method`` and the choices.
    """
    if not isinstance(method, str) or method not in METHODS:
        raise ParameterError(
            f"method: unknown method {method!r}; choose one of {', '.join(METHODS)}"
        )
    return method


def checked_max_iter(max_iter: Any) -> int | None:
    """``max_iter``, checked: ``None`` (the default for the size) or a
    non-negative integer.

    Raises
    ------
    ParameterError
        Naming ``max_iter``.
    """
    integer = isinstance(max_iter, (int, np.integer)) and not isinstance(max_iter, bool)
    if max_iter is not None and not (integer and max_iter >= 0):
        raise ParameterError(f"max_iter: must be a non-negative integer, got {max_iter!r}")
    return max_iter


def checked_options(
    method: Any, tol: Any, max_iter: Any, policy: Any, max_stall: Any = 3
) -> tuple[float, AbstractPolicy]:
    """The options of :func:`solve`, checked as it checks them (for
    callers that pass them on, and must refuse them even when they solve
    nothing): ``(tol, policy)``, the tolerance as a float
    (:data:`~binlin.DEFAULT_TOL` for ``None``) and the policy object.

    Raises
    ------
    ParameterError
        Naming the first option that is wrong.
    """
    checked_method(method)
    tol = checked_tol(tol)
    checked_max_iter(max_iter)
    return tol, make_policy(policy, max_stall, method)


def _default_max_iter(n: int) -> int:
    return max(200, 20 * n)


#: exact scales that would read fewer entries of ``M`` than this are computed
#: directly: below it the column-maximum bound of :func:`mis_specified` saves
#: less than the work around it (measured: 3-5 % slower solves at n = 1000)
SCALE_BOUND_FROM = 1 << 20


_EPS = np.finfo(float).eps


class ScaleReads:
    """Entries of ``M`` read for exact tolerance scales during one run of
    the pivot loop (see :func:`mis_specified`)."""

    __slots__ = ("entries",)

    def __init__(self) -> None:
        self.entries = 0


def mis_specified(
    problem: LCP,
    state: np.ndarray,
    z: np.ndarray,
    w: np.ndarray,
    tol: float,
    reads: ScaleReads | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Rows whose branch is wrong beyond the tolerance, and the state each
    should move to (the negative entries of the paper's test vector, eq. 6).

    ``z_i`` is judged on ``tol sigma_i``, its zone's own scale
    (:func:`binlin.scale.zone_scales`; its exact row scale is computed only
    for the few active zones beyond a bound by less than ``tol max|z|``, the
    rest being decided on ``max|z|``, the largest ``sigma_i``), each ``w_i`` on
    ``tol * s_i`` with its own row scale ``s_i = (|M||z|)_i + |q_i|``
    (:mod:`binlin.scale`), computed only for the rows whose sign is wrong.
    Those exact scales cost ``(rows) x (support of z)`` entries of ``M``
    (one product ``|M||z|`` for all rows when the rows are more than a
    quarter of them). Where those would read at least ``SCALE_BOUND_FROM``
    entries and at least as many as the support's column maxima not yet
    known, the bound ``s_i <= |q_i| + sum_j max_k |M_kj| |z_j|``
    (:func:`binlin.scale.row_scale_bound`; the maxima are kept by the
    operator, so a growing support pays for its new columns only) decides
    the clearly wrong rows first. The bound
    ``s_i <= |q_i| + ||M||_inf max|z|`` decides every row that is wrong
    whatever its exact scale without reading ``M``
    (only the others then get exact scales), once ``||M||_inf`` is known;
    computing it costs one pass over a stored ``M``
    (:meth:`~binlin.AbstractOperator.norm_inf_cost`, much less for a lazy
    Toeplitz operator), kept by the operator. So the bound is used when
    ``||M||_inf`` is known already, or when the exact scales of this run
    (``reads``, shared by its calls) and of this call together would read
    as many entries as that pass: the pass is paid only once exact scales
    have cost as much (the rule of renting before buying, never more than
    twice the better choice in hindsight). So a dense ``M`` with a small
    active set is never read beyond the columns of the active zones, and a
    solve of a few iterations does not read all of ``M`` for its scales.
    The decisions are the same either way. Degenerate zones
    (``z_i`` at a bound and ``w_i = 0`` to within the tolerance) are not
    mis-specified, so they cannot toggle endlessly."""
    reads = ScaleReads() if reads is None else reads

    def scales(k: np.ndarray) -> np.ndarray:
        return row_scales(problem, z, k, rounding=0.0)

    act = (state == ACTIVE) & ~problem.free
    s_z = zone_scale(problem, z)
    below = act & (z < problem.lower)
    above = act & (z > problem.upper)
    # beyond a bound by more than tol s_z is beyond tol sigma_i too, unless
    # rho_i > s_z, where every zone is noise beside the equality rows' values
    # (a circuit in which no diode conducts): only the others, and then all,
    # need their zones' own scales (none, as a rule: an active zone is
    # either inside its bounds but for rounding or clearly beyond)
    dist = np.maximum(problem.lower - z, z - problem.upper)
    noise = s_z < ZERO_IN_NAME * _EPS * float(np.abs(z).max(initial=0.0))
    beyond = np.flatnonzero((below | above) & ((dist <= tol * s_z) | noise))
    if beyond.size:
        # each on its own zone's scale, as the certificate's second pass
        # judges it (never more leniently, but for the cap: the component
        # of the graph of M, where the certificate takes what it depends on)
        s = row_scales(problem, z, beyond, rounding=0.0)
        reads.entries += 2 * beyond.size * int(np.count_nonzero(z))
        cap, _ = component_scales(problem, z, beyond)
        own = own_scales(problem, z, beyond, s, scales)
        # without the rounding carried in (the certificate's r_i): stricter
        rescue = _EPS * np.abs(problem.operator.diagonal()[beyond]) * own
        tz = tol * zone_scales(problem, beyond, own, cap, rescue, tol)
        below[beyond] = z[beyond] < problem.lower[beyond] - tz
        above[beyond] = z[beyond] > problem.upper[beyond] + tz
    cand = np.flatnonzero(wrong_sign(state, w))
    leave = np.zeros(problem.n, dtype=bool)
    if cand.size:
        n, op = problem.n, problem.operator
        S = np.flatnonzero(z)

        def decide(bound: np.ndarray) -> np.ndarray:
            """Mark the candidates wrong on an upper ``bound`` of their
            scales (exactly those the exact scales would mark, and maybe
            not all of them); return the undecided ones."""
            wrong = np.abs(w[cand]) > tol * bound
            leave[cand[wrong]] = True
            return cand[~wrong]

        def exact() -> int:  # entries of M the exact scales of cand would read
            return (n if 4 * cand.size > n else cand.size) * S.size

        if S.size and exact() >= SCALE_BOUND_FROM:
            colmax = op.column_abs_max_cost(S)
            if exact() >= colmax:
                # the columns of the support, each read once per operator,
                # decide the clear cases
                reads.entries += int(colmax)
                cand = decide(row_scale_bound(problem, z, cand))
        if cand.size and (
            op.known_norm_inf() is not None or reads.entries + exact() >= op.norm_inf_cost()
        ):
            zmax = float(np.abs(z).max(initial=0.0))
            cand = decide(np.abs(problem.q[cand]) + op.norm_inf() * zmax)
        if cand.size:
            if 4 * cand.size > n:
                every = row_scales(problem, z, rounding=0.0)
                s, top = every[cand], float(every.max())
                reads.entries += n * S.size
            else:
                s = row_scales(problem, z, cand, rounding=0.0)
                top = float(s.max())
                reads.entries += cand.size * S.size
            # a row whose terms are all below rounding of the problem's
            # largest (values of 1e-60, zero in all but name) is first
            # judged on that rounding level instead of its own noise
            floor = _EPS * max(float(np.abs(problem.q).max(initial=0.0)), top)
            aw = np.abs(w[cand])
            leave[cand] = aw > tol * np.maximum(s, floor)
            # rows whose terms are below rounding of the largest: judged, as
            # the certificate judges them, on the rounding they take from
            # their own component (a decoupled row of 1e30 hides no other)
            hidden = ~leave[cand] & (aw > tol * s)
            if hidden.any():
                rows = cand[hidden]
                _, reach = dependence_scales(problem, z, rows)
                own = np.zeros(n)
                B = np.flatnonzero(basic_variables(problem, z))
                own[B] = own_scales(problem, z, B, row_scales(problem, z, B, rounding=0.0), scales)
                known = known_scales(problem, z, own)
                rescue = carried_rounding(problem, z, rows, known, reach)
                leave[rows] = aw[hidden] > tol * np.maximum(s[hidden], rescue)
    target = np.zeros(problem.n, dtype=np.int8)
    target[below] = LOWER
    target[above] = UPPER
    idx = np.flatnonzero(below | above | leave)
    return idx, target[idx]


def _record(
    problem: LCP,
    it: int,
    toggled: np.ndarray,
    n_inf: int,
    state: np.ndarray,
    z: np.ndarray,
    w: np.ndarray,
    rule: str,
    seconds: float,
) -> IterationRecord:
    energy = float(problem.q[problem.free] @ z[problem.free]) if problem.free.any() else None
    objective = float(0.5 * z @ (w + problem.q)) if problem.symmetric else None
    return IterationRecord(
        it,
        np.asarray(toggled, dtype=np.int64),
        n_inf,
        int((state == ACTIVE).sum()),
        rule,
        energy,
        objective,
        seconds,
    )


class _PivotRun:
    """State of one principal-pivoting run (kept in one place so that the
    polish step can resume it with a fresh kernel). With ``handover =
    (stall, retreats)`` the run also ends (``MAX_ITERATIONS``) once its
    count of mis-specified zones has not reached a new lowest for ``stall``
    iterations, or once ``retreats`` steps have met a singular block and
    fallen back to a single pivot (which no P-matrix makes): the signs that
    Lemke's method should take over."""

    def __init__(
        self,
        problem: LCP,
        tol: float,
        max_iter: int,
        policy: AbstractPolicy,
        handover: tuple[int, int] | None = None,
    ) -> None:
        self.problem = problem
        self.tol = tol
        self.max_iter = max_iter
        self.policy = policy
        self.handover = handover
        self.trace: list[IterationRecord] = []
        self.iterations = 0
        self.retreats = 0
        self.reads = ScaleReads()
        self._lowest, self._lowest_at = np.inf, 0
        self._descended = False

    def _hand_over(self, count: int, kernel: AbstractKernel) -> bool:
        """Record ``count`` mis-specified zones at this iteration; whether
        the run should end for Lemke's method (see the class docstring). A
        kernel that has seen a block of a symmetric ``M`` that is not
        positive definite (so ``M`` is not P) stalls for ``AUTO_STALL_MIN``
        iterations only."""
        if count < self._lowest:
            self._lowest, self._lowest_at = count, self.iterations
        if self.handover is None:
            return False
        stall, retreats = self.handover
        if kernel.indefinite_seen:
            stall = min(stall, AUTO_STALL_MIN)
        return self.iterations - self._lowest_at >= stall or self.retreats >= retreats

    def run(
        self, kernel: AbstractKernel, state: np.ndarray, rule0: str
    ) -> tuple[Status, np.ndarray, np.ndarray]:
        p = self.problem
        t0 = time.perf_counter()
        kernel.start(state)
        z, w = kernel.evaluate()
        toggled = (
            np.flatnonzero(kernel.state == ACTIVE) if rule0 == "init" else np.empty(0, np.int64)
        )
        idx, target = mis_specified(p, kernel.state, z, w, self.tol, self.reads)
        self.trace.append(
            _record(
                p,
                self.iterations,
                toggled,
                idx.size,
                kernel.state,
                z,
                w,
                rule0,
                time.perf_counter() - t0,
            )
        )
        self.policy.reset()
        while idx.size:
            if self.iterations >= self.max_iter or self._hand_over(idx.size, kernel):
                return Status.MAX_ITERATIONS, z, w
            if self._descent_due(kernel):
                self._descended = True
                out = self._descend(kernel, z, w)
                if out is not None:
                    return Status.SOLVED, out[0], out[1]
                # the budget ran out, or a singular block: the kernel is at a
                # regular choice, whose iterate the loop judges (and ends on
                # if the budget is spent)
                z, w = kernel.evaluate()
                idx, target = mis_specified(p, kernel.state, z, w, self.tol, self.reads)
                continue
            t0 = time.perf_counter()
            violation = violation_size(p, idx, z, w, p.operator.diagonal())
            chosen, rule = self.policy.choose(idx, kernel.state, violation)
            new = target[np.searchsorted(idx, chosen)]
            if (
                rule == "block"
                and self.policy.chain_removals
                and np.all(kernel.state[chosen] == ACTIVE)  # the step only releases zones
            ):
                chosen, new = kernel.removal_chain(chosen, new, z, self.tol * zone_scale(p, z))
            previous = kernel.state.copy()
            try:
                kernel.flip(chosen, new)
                z, w = kernel.evaluate()
            except SingularBlock as exc:
                if chosen.size == 1:
                    raise
                # a block step reached a singular block (M is not P there: a
                # mechanism, dependent equality rows; or M is ill-conditioned
                # and the block too large): the same step without the zones
                # the factor names as dependent, else with fewer of its
                # entering zones, else retreat and reverse one mis-specified
                # zone at a time, the first whose block is regular
                step = self._without_dependent(kernel, previous, chosen, new, exc)
                if step is None:
                    step = self._halved(kernel, previous, chosen, new, idx, violation)
                    rule = "halved"
                    self.retreats += 1
                if step is None:
                    chosen, new, z, w = self._retreat(kernel, previous, idx, target)
                    rule = "single"
                else:
                    chosen, new, z, w = step
            self.iterations += 1
            idx, target = mis_specified(p, kernel.state, z, w, self.tol, self.reads)
            self.trace.append(
                _record(
                    p,
                    self.iterations,
                    chosen,
                    idx.size,
                    kernel.state,
                    z,
                    w,
                    rule,
                    time.perf_counter() - t0,
                )
            )
        return Status.SOLVED, z, w

    #: single pivots tried after a singular block step before giving up, and
    #: zones named dependent that a block step is tried without
    RETREAT_TRIES = 8

    def _descent_due(self, kernel: AbstractKernel) -> bool:
        """Whether the run should go on by descent steps
        (:mod:`binlin.engine.descent`): a policy that allows it, a
        symmetric ``M`` whose blocks were all positive definite so far, no
        hand-over to Lemke's method (that
        is ``auto``'s, for ``n <= AUTO_HANDOVER_MAX_N``), and a count of
        mis-specified zones that has not reached a new lowest for
        ``max(AUTO_STALL_MIN, n)`` iterations; once per run."""
        p = self.problem
        return (
            not self._descended
            and self.policy.descent
            and self.handover is None
            and bool(p.symmetric)
            and not kernel.indefinite_seen
            and self.iterations - self._lowest_at >= max(AUTO_STALL_MIN, p.n)
        )

    def _descend(
        self, kernel: AbstractKernel, z: np.ndarray, w: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Descent steps from the kernel's iterate, each an iteration of the
        run (trace rule ``"descent"``), within the rest of its budget."""
        p = self.problem
        t0 = time.perf_counter()

        def judge(state: np.ndarray, z: np.ndarray, w: np.ndarray):
            return mis_specified(p, state, z, w, self.tol, self.reads)

        def record(toggled: np.ndarray, count: int, z: np.ndarray, w: np.ndarray) -> None:
            nonlocal t0
            self.iterations += 1
            now = time.perf_counter()
            self.trace.append(
                _record(p, self.iterations, toggled, count, kernel.state, z, w, "descent", now - t0)
            )
            t0 = now

        return descend(p, kernel, z, w, judge, record, self.max_iter - self.iterations)

    @staticmethod
    def _step_from(
        kernel: AbstractKernel, previous: np.ndarray, chosen: np.ndarray, new: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | SingularBlock:
        """``(z, w)`` after reversing ``chosen`` to ``new`` from ``previous``,
        or the :class:`SingularBlock` the step met (as a value: each retreat
        decides what to try next from it)."""
        kernel.start(previous)
        try:
            kernel.flip(chosen, new)
            return kernel.evaluate()
        except SingularBlock as exc:
            return exc

    def _without_dependent(
        self,
        kernel: AbstractKernel,
        previous: np.ndarray,
        chosen: np.ndarray,
        new: np.ndarray,
        exc: SingularBlock,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """The block step ``chosen`` from ``previous`` without the zones
        that its factorisations name as dependent (``exc.zone``), up to
        ``RETREAT_TRIES`` of them; None if a failure names no zone of the
        step. A zone that only ever makes the block singular (an empty row
        of ``M``) then costs one factorisation per step, where single
        pivots from the last regular set cost one iteration per zone (an
        SPD ``M`` of 1000 rows with one empty row: 2912 iterations and 75 s
        before Lemke's method, which proves it has no solution)."""
        for _ in range(self.RETREAT_TRIES):
            keep = chosen != exc.zone
            if exc.zone is None or keep.all() or not keep.any():
                return None
            chosen, new = chosen[keep], new[keep]
            out = self._step_from(kernel, previous, chosen, new)
            if isinstance(out, SingularBlock):
                exc = out
                continue
            return chosen, new, *out
        return None

    def _halved(
        self,
        kernel: AbstractKernel,
        previous: np.ndarray,
        chosen: np.ndarray,
        new: np.ndarray,
        idx: np.ndarray,
        violation: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """The block step ``chosen`` from ``previous`` with the most violated
        half of its entering zones (and every zone it releases), then a
        quarter, down to one; None if every such step meets a singular block
        too, or the step admits fewer than two zones. Growing the active set
        by fewer zones keeps its block regular where a large block of an
        ill-conditioned ``M`` is singular to rounding: a beam's compliance
        on a fine grid, where single pivots from that set, by least index,
        took hundreds of steps."""
        if not np.isin(chosen, idx).all():
            return None  # the step is not made of this iterate's mis-specified zones
        pos = np.searchsorted(idx, chosen)
        entering = np.flatnonzero(previous[chosen] != ACTIVE)
        entering = entering[np.argsort(-violation[pos[entering]], kind="stable")]
        leaving = np.flatnonzero(previous[chosen] == ACTIVE)
        k = entering.size // 2
        while k >= 1:
            keep = np.sort(np.concatenate([leaving, entering[:k]]))
            out = self._step_from(kernel, previous, chosen[keep], new[keep])
            if not isinstance(out, SingularBlock):
                return chosen[keep], new[keep], *out
            k //= 2
        return None

    def _retreat(
        self, kernel: AbstractKernel, previous: np.ndarray, idx: np.ndarray, target: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        for k in range(min(idx.size, self.RETREAT_TRIES)):
            out = self._step_from(kernel, previous, idx[k : k + 1], target[k : k + 1])
            if not isinstance(out, SingularBlock):
                return idx[k : k + 1], target[k : k + 1], *out
        raise SingularBlock("every single pivot tried from this active set meets a singular block")


def _starts(problem: LCP, state: np.ndarray):
    """The given start, then, should its block be singular: the default
    estimate (never singular for the bordered contact form), for a sparse
    ``M`` every zone active (one sparse factorisation of ``M``, where
    :func:`~binlin.engine.initial.regular_state` works on dense blocks: an
    SVD of ``M(F, F)`` and a QR of ``2k x |C|``, 11.6 s for a KKT system of
    4000 rows whose ``M(F, F)`` is zero), that estimate made regular on the
    equality rows, and every zone at its bound (regular whenever ``M(F, F)``
    is). Computed only when needed."""
    yield state
    first = default_state(problem)
    yield first
    yield default_state(problem, single=True)
    if problem.operator.sparse:
        yield np.full(problem.n, ACTIVE, dtype=np.int8)
    yield regular_state(problem, first)
    yield bound_state(problem)


def _pivot_solve(
    problem: LCP,
    kernel_cls: type[AbstractKernel],
    state: np.ndarray,
    tol: float,
    max_iter: int,
    policy: AbstractPolicy,
    kernel: AbstractKernel | None = None,
    handover: tuple[int, int] | None = None,
) -> tuple[Status, np.ndarray, np.ndarray | None, np.ndarray, list[IterationRecord], int]:
    """Principal pivoting from ``state``, then the final re-solve. Returns
    ``(status, z, w, state, trace, iterations)``; ``w = M z + q`` as the
    final re-solve computed it from the original data (None when there was
    none to use: the certificate computes it)."""
    run = _PivotRun(problem, tol, max_iter, policy, handover)
    kernel = (
        kernel_cls(problem) if kernel is None else kernel
    )  # a given kernel: a sweep's, kept warm
    try:
        tried: list[np.ndarray] = []
        at_bound = bound_state(problem)
        outcome = None
        for start in _starts(problem, state):
            for _ in range(_PivotRun.RETREAT_TRIES):
                if any(np.array_equal(start, t) for t in tried):
                    break
                tried.append(start)
                try:
                    outcome = run.run(kernel, start, "init")
                    break
                except SingularBlock as exc:
                    if run.iterations:
                        raise
                    singular, kernel = exc, kernel_cls(problem)
                    zone = exc.zone
                    if zone is None or start[zone] != ACTIVE or problem.free[zone]:
                        break
                    # the same start without the zone the factor names as dependent
                    start = start.copy()
                    start[zone] = at_bound[zone]
            if outcome is not None:
                break
        if outcome is None:
            raise singular
        status, z, w = outcome
        state = kernel.state
        for _ in range(_POLISH_ROUNDS):
            if status is not Status.SOLVED:
                break
            # re-solve the final choice from the original data, with refinement
            # (a factor kernel's factorisation of that very block is reused)
            z, w = solve_active_set(problem, state, refine_steps=1, kernel=kernel, residual=True)
            idx, _ = mis_specified(problem, state, z, w, tol, run.reads)
            if idx.size == 0:
                # a zone taken as degenerate whose release, or entering,
                # would not be
                hidden, to = hidden_releases(problem, state, z, tol, kernel)
                entering = hidden_entries(problem, state, z, w, tol, kernel)
                if hidden.size == 0 and entering.size == 0:
                    return status, z, w, state, run.trace, run.iterations
                state = state.copy()
                state[hidden] = to
                state[entering] = ACTIVE
            # else the kernel's rounding hid a mis-specified zone: resume from here
            kernel = FactorKernel(problem)
            status, z, w = run.run(kernel, state, "polish")
            state = kernel.state
    except SingularBlock as exc:
        # a last block that was solved, to a non-finite answer: beyond floating point
        status = Status.NUMERICAL_ERROR if exc.overflow else Status.SINGULAR
        return status, np.zeros(problem.n), None, kernel.state, run.trace, run.iterations
    return status, z, None, state, run.trace, run.iterations


#: Lemke's method keeps a dense tableau of about n x n: above this size (2 GB)
#: ``auto`` does not fall back to it and ``method="lemke"`` is refused
LEMKE_MAX_N = 16_000
#: with ``method="auto"`` and no ``max_iter``, principal pivoting gives way to
#: Lemke's method once its count of mis-specified zones has not reached a new
#: lowest for ``max(AUTO_STALL_MIN, n)`` iterations: on a matrix that is not
#: P (a symmetric indefinite one, n = 500) the pivoting wandered for the whole
#: ``20 n`` budget, 14 s, before Lemke's method settled it in 0.14 s, while
#: the P-matrices measured set new lows at least every 0.65 n iterations
#: (Murty's and Fathi's examples to n = 600; the random families every one
#: or two) and Lemke's method solves any P-matrix problem anyway; once the
#: kernel has found a block of a symmetric ``M`` that is not positive
#: definite (``M`` is then not P), ``AUTO_STALL_MIN`` iterations suffice
AUTO_STALL_MIN = 50
#: ... for problems of at most this many rows, where Lemke's dense tableau
#: costs a few milliseconds per pivot (beyond, a hand-over could trade
#: pivoting that would still succeed for hours of Lemke's method)
AUTO_HANDOVER_MAX_N = 2000
#: ... or once ``max(AUTO_RETREAT_MIN, n // 8)`` block steps have met a
#: singular block and retreated to a single pivot (a rank-deficient PSD
#: problem without a solution, n = 1000: 1130 such steps, 5.3 s, before
#: the pivoting gave up; feasible PSD problems of n <= 40 solved by the
#: pivoting took at most 28)
AUTO_RETREAT_MIN = 32


def _auto_handover(n: int) -> tuple[int, int]:
    """When ``auto``'s pivoting hands over to Lemke's method: ``(iterations
    without a new lowest count, retreats to a single pivot)``."""
    return max(AUTO_STALL_MIN, n), max(AUTO_RETREAT_MIN, n // 8)


def _lemke(
    problem: LCP, opts: _Options, searched: _Searched, max_iter: int | None = None
) -> Solution:
    """Lemke's method, certified. An end on rays is ``INFEASIBLE`` only with
    a proof checked from the original data: the first of its rays that
    passes as a Farkas certificate (for a copositive-plus ``M`` they do,
    but for rounding), else one found by the search of :mod:`binlin.farkas`
    (its parts not run yet, ``searched``); without one it is
    ``RAY_TERMINATION``: for an ``M`` that is not copositive-plus a ray
    proves nothing (a circuit whose nodes float behind off diodes has a
    solution that every start misses)."""
    from .lemke import lemke

    tol, t_start = opts.tol, opts.t_start

    rays: list[np.ndarray] = []
    status, z, state, trace, its = lemke(problem, tol=tol, max_iter=max_iter, rays=rays)
    sol = Solution.certified(problem, status, z, state, trace, its, "lemke", tol, t_start)
    if sol.status is Status.INFEASIBLE:
        # a proof of no solution first: the point a run returns can pass the
        # certificate only through the cancellation in its row scales (a
        # rank-deficient PSD M, n = 229: z of 1.7e10, w_i = -3.3 on data of
        # order one, within 1e-9 of rows scaled 3.7e12), where a nearby
        # problem has a solution and this one has none
        for y in rays:
            if np.all(np.isfinite(y)) and np.any(y):
                cert = check_infeasibility(problem, y, tol)
                if cert.ok:
                    return replace(sol, infeasibility=cert)
        proved = _proved_infeasible(problem, sol, opts, searched)
        if proved.infeasibility is not None:
            return proved
        if sol.certificate.ok:
            # every run ended on a ray, no proof of no solution, and the
            # point it returns passes the certificate (the equality rows'
            # solution at a start of an MLCP can): a solution, verified
            return replace(sol, status=Status.SOLVED, success=True)
        return replace(sol, status=Status.RAY_TERMINATION)
    return sol


def solve(
    problem: Any,
    method: str = "auto",
    init: Any = None,
    tol: float | None = None,
    max_iter: int | None = None,
    throw: bool = False,
    *,
    policy: str | AbstractPolicy | None = None,
    max_stall: int = 3,
    **unknown: Any,
) -> Solution:
    r"""Solve an LCP, MLCP or box LCP (or a :class:`~binlin.BinarySystem`).

    Parameters
    ----------
    problem : LCP or BinarySystem
        The problem; a system is converted with ``to_lcp()``.
    method : {"auto", "factor", "storage", "resolve", "schur", "lemke"}
        ``"resolve"``: section 2, the full system of eq. 5 re-solved for each
        estimate. ``"storage"``: section 4.2, the storage matrix updated in
        place by eqs. 23-25. ``"schur"``: section 6, the full-contact
        solution then eq. 48. ``"factor"``: a factorisation of the active
        block only (Cholesky for symmetric ``M``), touching only the columns
        of ``M`` it needs. ``"lemke"``: complementary pivoting, for matrices
        where principal pivoting is not guaranteed (not P). ``"auto"``
        (default): ``"factor"``, falling back to ``"lemke"`` when principal
        pivoting fails (for ``n <= LEMKE_MAX_N``: Lemke's tableau is dense),
        or, with no ``max_iter`` given and ``n <= 2000``, once it has gone ``max(50, n)``
        iterations without a new lowest count of mis-specified zones or met
        ``max(32, n // 8)`` singular blocks (``AUTO_STALL_MIN``,
        ``AUTO_RETREAT_MIN``: a matrix that is not P; if Lemke's method
        fails, the pivoting resumes); a problem of at most 4096 branch
        choices (at most ``max_iter``, if given) whose ``M`` is not positive
        semidefinite is then enumerated (:mod:`binlin.engine.exhaustive`).
    init : bool mask, index list or Solution, optional
        Rows assumed active at the start (``z`` basic, ``w = 0``); equality
        rows are always active. A previous Solution warm-starts from its
        branch choice. Default: the estimate of :mod:`binlin.engine.initial`
        (the paper's rule for the contact form).
    tol : float, optional
        Relative tolerance (default ``1e-9``) for deciding that a zone is
        mis-specified and for the certificate; relative to the problem's
        scale (see :class:`~binlin.Certificate`).
    max_iter : int, optional
        Iteration limit (default ``max(200, 20 n)``; ``"auto"`` without it
        also stops pivoting that makes no progress, see ``method``). Given,
        it bounds every stage of the solve on its own: principal pivoting
        to ``max_iter`` iterations, Lemke's method to ``max_iter`` pivots,
        and ``"auto"``'s enumeration, each branch choice tried counting as
        an iteration, is run only if all of the problem's choices fit in
        ``max_iter`` (one cut short would prove nothing). The retry without
        dependent equality rows runs these stages with the same limit;
        the Farkas search for a proof of no solution is not counted.
    throw : bool
        Raise :class:`~binlin.SolveError` instead of returning an
        unsuccessful Solution (a bool: anything else is refused).
    policy : {"damped", "safeguarded", "block", "single"} or AbstractPolicy, optional
        Which mis-specified zones to reverse: ``"block"`` is the paper's rule
        (all of them), ``"single"`` Murty's least-index rule,
        ``"safeguarded"`` block steps with a fall-back to single pivots after
        ``max_stall`` steps without progress, and ``"damped"`` the same with
        entering zones admitted most violated first and in bounded number
        (:mod:`binlin.engine.policies`). Default: ``"damped"`` for ``"auto"``
        and ``"factor"``, ``"safeguarded"`` for the paper's kernels
        (``"resolve"``, ``"storage"``, ``"schur"``), which stay the reference
        for the method.
    max_stall : int
        Block steps allowed without a new lowest count of mis-specified zones
        before one single pivot (default 3, as in Judice and Pires 1994): the
        safeguard that keeps block pivoting finite on a P-matrix. Used by the
        ``"safeguarded"`` and ``"damped"`` policies given by name; a
        non-negative integer.

    Returns
    -------
    Solution
        Frozen; ``success`` is True only if the certificate from the original
        ``M`` and ``q`` holds.

    Raises
    ------
    ProblemError
        ``problem`` neither an LCP nor a BinarySystem, or ``init`` that does
        not fit it.
    ParameterError
        An option out of its range, or an unknown keyword.
    SolveError
        With ``throw``, when no verified solution was found; the Solution is
        its ``solution``.

    Notes
    -----
    The solve runs with one BLAS thread, and factorisations of ``1e8``
    multiply-adds or more with the threads in force before it
    (:mod:`binlin.engine.threads`): the pivot methods' many mid-sized calls
    lose more to starting threads than they gain. A thread variable such as
    ``OPENBLAS_NUM_THREADS``, set before binlin is imported, is obeyed
    instead.

    Examples
    --------
    >>> import binlin
    >>> sol = binlin.solve(binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0]))
    >>> sol.success, sol.z.round(6).tolist()
    (True, [1.333333, 2.333333])
    """
    t_start = time.perf_counter()
    problem = as_lcp(problem)
    problem.operator.unchanged()
    if unknown:  # options passed on by solve_lcp and the domain modules arrive here
        raise ParameterError(
            f"{', '.join(sorted(unknown))}: not an option of binlin.solve; its options are "
            "method, init, tol, max_iter, throw, policy and max_stall"
        )
    tol, pol = checked_options(method, tol, max_iter, policy, max_stall)
    throw = bool(check_flag(throw, "throw"))
    n_iter = _default_max_iter(problem.n) if max_iter is None else int(max_iter)

    if method == "lemke" and problem.n > LEMKE_MAX_N:
        raise ParameterError(
            f"method: 'lemke' keeps a dense tableau of {problem.n} x {problem.n} "
            f"({8e-9 * problem.n**2:.0f} GB); use a principal pivoting method ('auto', 'factor')"
        )
    opts = _Options(method, tol, max_iter, n_iter, pol, t_start)
    searched = _Searched()
    # data at the edge of floating point (entries of 1e308) overflow in the
    # scales and iterates: that is reported by the status and the
    # certificate (non-finite values never pass it), not by numpy warnings
    with serial(), np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        sol = _solve_checked(problem, init, opts, searched)
        if not sol.success and sol.infeasibility is None and not sol.exhausted:
            sol = _proved_infeasible(problem, sol, opts, searched)
    if throw and not sol.success:
        raise SolveError(f"binlin.solve failed: {sol.status.value}: {sol.message}", solution=sol)
    return sol


@dataclass(frozen=True)
class _Options:
    """The checked options of one :func:`solve` (``n_iter`` the iteration
    budget, ``t_start`` the clock at its start), handed to each stage."""

    method: str
    tol: float
    max_iter: int | None
    n_iter: int
    pol: AbstractPolicy
    t_start: float


class _Searched:
    """The parts of the Farkas search (:func:`binlin.farkas.search`) already
    run on one problem: the single rows and the LP, each run at most once."""

    __slots__ = ("rows", "lp")

    def __init__(self) -> None:
        self.rows = self.lp = False


def _solve_checked(problem: LCP, init: Any, opts: _Options, searched: _Searched) -> Solution:
    """:func:`solve` once its arguments are checked."""
    method, tol, max_iter, n_iter, pol, t_start = (
        opts.method, opts.tol, opts.max_iter, opts.n_iter, opts.pol, opts.t_start,
    )  # fmt: skip
    parts = None
    if method == "auto" and init is None:
        # one-way coupled components first: on them principal pivoting over
        # the whole problem can be exponential (a sparse block-triangular
        # MLCP of 762 rows used its 15,240 iterations, 75 s, in vain)
        parts = triangular_components(problem)
        if parts is not None:
            first = _solve_by_components(problem, None, opts, parts)
            if first is not None and first.success:
                return first
    if method == "lemke":
        if init is not None:
            state_from_init(problem, init)  # checked as for any method; Lemke starts on its own
        sol = _lemke(problem, opts, searched, max_iter)
    else:
        kernel_cls = KERNELS["factor" if method == "auto" else method]
        state = default_state(problem) if init is None else state_from_init(problem, init)
        lemke_next = method == "auto" and problem.n <= LEMKE_MAX_N
        handover = (
            _auto_handover(problem.n)
            if lemke_next and max_iter is None and problem.n <= AUTO_HANDOVER_MAX_N
            else None
        )
        status, z, w, state, trace, its = _pivot_solve(
            problem, kernel_cls, state, tol, n_iter, pol, handover=handover
        )
        sol = _certified_pivot(
            problem, status, z, w, state, trace, its, kernel_cls.name, tol, t_start
        )
        if lemke_next and not sol.success:
            # a proof of no solution first where it is cheap (a single row;
            # the LP of a sparse M): Lemke's dense tableau costs far more (a
            # tridiagonal M of 10,000 rows with an empty one: 264 s)
            sol = _proved_infeasible(problem, sol, opts, searched, lp=problem.operator.sparse)
            if sol.infeasibility is not None:
                return sol
            fallback = _lemke(problem, opts, searched, max_iter)
            if fallback.success or fallback.status is Status.INFEASIBLE:
                sol = fallback
            elif status is Status.MAX_ITERATIONS and its < n_iter:
                # handed over, and Lemke's method failed: the pivoting goes on
                # from where it stopped, with the rest of its budget
                status, z, w, state, more, its2 = _pivot_solve(
                    problem, kernel_cls, state, tol, n_iter - its, pol
                )
                sol = _certified_pivot(
                    problem, status, z, w, state, trace + more, its + its2,
                    kernel_cls.name, tol, t_start,
                )  # fmt: skip
    if not sol.success and problem.free.any():
        sol = _solve_without_dependent_rows(problem, sol, opts)
    if method == "auto" and not sol.success and sol.infeasibility is None and parts is None:
        # (not again where the components were solved first and one failed:
        # the same solves again, a box problem of n = 600 with a component
        # of 259 rows ending MAX_ITERATIONS twice, 77 s each)
        found = _solve_by_components(problem, sol, opts)
        sol = sol if found is None else found
    # the last resort, after the dependent rows (whose answer names them),
    # and after the Farkas search, cheap at this size (a 12-zone problem
    # with a zero row: 2048 singular choices, 4.4 s, then a certificate);
    # each choice tried is an iteration, and a given max_iter must hold
    # them all: an enumeration cut short would prove nothing
    budget = MAX_CHOICES if max_iter is None else min(MAX_CHOICES, max_iter)
    if method == "auto" and not sol.success and choices(problem) <= budget:
        if sol.infeasibility is None:
            sol = _proved_infeasible(problem, sol, opts, searched)
        if sol.infeasibility is None:
            sol = _exhaustive(problem, sol, tol, t_start)
    return sol


def _solve_by_components(
    problem: LCP, sol: Solution | None, opts: _Options, parts: list[np.ndarray] | None = None
) -> Solution | None:
    """``sol`` (a failed solve, or None where none was made yet) or, for a
    reducible ``M``, the problem solved component by component
    (:mod:`binlin.engine.reducible`; ``parts`` its components in order, if
    already found), each component by :func:`solve` as a problem of its
    own, if the answer passes the certificate of the whole problem. A given
    ``max_iter`` bounds the components' iterations together."""
    parts = components(problem) if parts is None else parts
    if parts is None:
        return sol
    z = np.zeros(problem.n)
    state = np.full(problem.n, LOWER, dtype=np.int8)
    elimination = Elimination(problem)
    its = 0
    for rows in parts:
        left = None if opts.max_iter is None else opts.max_iter - its
        inner = _solve_checked(
            elimination.problem(rows),
            None,
            opts if left is None else replace(opts, max_iter=left, n_iter=left),
            _Searched(),
        )
        if not inner.success:
            return sol
        z[rows], state[rows] = inner.z, inner.state
        elimination.solved(rows, inner.z)
        its += inner.iterations
    out = Solution.certified(
        problem, Status.SOLVED, z, state, (), its, "components", opts.tol, opts.t_start
    )
    return out if out.success or sol is None else sol


def _certified_pivot(
    problem: LCP,
    status: Status,
    z: np.ndarray,
    w: np.ndarray | None,
    state: np.ndarray,
    trace: list[IterationRecord],
    iterations: int,
    method: str,
    tol: float,
    t_start: float,
) -> Solution:
    """The certified Solution of a pivoting run; where the run ended on a
    consistent branch choice that fails the certificate, that choice solved
    block by block (:func:`~binlin.engine.factor.solve_by_blocks`) instead,
    if that passes it. A degenerate zone, active at ``z_i = 0``, whose row
    fixes it alone took ``z_i = 1e-32`` from the rounding of the whole
    block's LU, which the certificate, judging the row on its own terms,
    rightly rejects; the exact answer of that very choice passes."""
    sol = Solution.certified(
        problem, status, z, state.copy(), trace, iterations, method, tol, t_start, w=w
    )
    if status is Status.SOLVED and not sol.success:
        exact = solve_by_blocks(problem, state)
        if exact is not None:
            by_blocks = Solution.certified(
                problem, status, exact, state.copy(), trace, iterations, method, tol, t_start
            )
            if by_blocks.success:
                return by_blocks
    return sol


def _proved_infeasible(
    problem: LCP, sol: Solution, opts: _Options, searched: _Searched, lp: bool = True
) -> Solution:
    """``sol``, a failed solve, with the status ``INFEASIBLE`` and a Farkas
    certificate (:mod:`binlin.farkas`) if the parts of the search not run
    yet (``searched``; the LP only with ``lp``) find one that passes its
    check from the original data; else ``sol`` as it is."""
    rows, lp = not searched.rows, lp and not searched.lp
    if not (rows or lp):
        return sol
    cert = find_infeasibility(problem, opts.tol, lp=lp, rows=rows)
    searched.rows, searched.lp = searched.rows or rows, searched.lp or lp
    if cert is None:
        return sol
    return replace(
        sol,
        status=Status.INFEASIBLE,
        infeasibility=cert,
        seconds=time.perf_counter() - opts.t_start,
    )


def _exhaustive(problem: LCP, sol: Solution, tol: float, t_start: float) -> Solution:
    """``sol``, a failed solve of a small problem, or the first branch choice
    of :func:`~binlin.engine.exhaustive.consistent_choices` that passes the
    certificate, unless ``M`` is positive semidefinite (Lemke's ray is then
    a proof that there is none). When every choice was tried and none was
    consistent (every singular one decided by its LP), ``sol`` with the
    status ``INFEASIBLE`` and ``exhausted``, the number of choices."""
    if positive_semidefinite(problem):
        return sol
    t0 = time.perf_counter()
    tally = Tally()
    for z, state, tried in consistent_choices(problem, tol, tally):
        w = problem.operator.matvec(z) + problem.q
        record = _record(
            problem, tried, np.flatnonzero(state == ACTIVE), 0, state, z, w, "exhaustive",
            time.perf_counter() - t0,
        )  # fmt: skip
        found = Solution.certified(
            problem, Status.SOLVED, z, state, [record], tried, "exhaustive", tol, t_start, w=w
        )
        if found.success:
            return found
    if tally.consistent == 0 and tally.undecided == 0 and tally.tried == choices(problem):
        return replace(
            sol,
            status=Status.INFEASIBLE,
            exhausted=tally.tried,
            seconds=time.perf_counter() - t_start,
        )
    return sol


def _solve_without_dependent_rows(problem: LCP, sol: Solution, opts: _Options) -> Solution:
    """``sol``, a failed solve of a problem with equality rows, or, where
    some of those rows are combinations of the others, the solve of the
    problem without them (:mod:`binlin.engine.redundant`, from its own
    default first estimate) if it passes the certificate of the original
    problem, every row included."""
    red = without_dependent_rows(problem)
    if red is None:
        return sol
    state = np.full(problem.n, ACTIVE, dtype=np.int8)
    trace: tuple[IterationRecord, ...] = ()
    if red.problem is None:  # nothing left to solve: z = 0, if q = 0
        z, its, method = np.zeros(problem.n), 0, sol.method
    else:
        inner = _solve_checked(red.problem, None, opts, _Searched())  # another problem: its own
        if not inner.success:
            return sol
        k = int(np.count_nonzero(~problem.free))
        state[red.rows[:k]] = inner.state[:k]
        z, trace, its, method = red.expand(inner.z), inner.trace, inner.iterations, inner.method
    out = Solution.certified(
        problem,
        Status.SOLVED,
        z,
        state,
        trace,
        its,
        method,
        opts.tol,
        opts.t_start,
        dependent=red.dropped_rows,
    )
    return out if out.success else sol


def solve_lcp(
    M: Any,
    q: Any,
    free: Any = None,
    method: str = "auto",
    init: Any = None,
    tol: float | None = None,
    max_iter: int | None = None,
    throw: bool = False,
    *,
    lower: Any = None,
    upper: Any = None,
    policy: str | AbstractPolicy | None = None,
    max_stall: int = 3,
    **unknown: Any,
) -> Solution:
    """Shortcut for ``solve(LCP(M, q, free, lower=lower, upper=upper), ...)``.

    Parameters
    ----------
    M : array_like, scipy sparse matrix or AbstractOperator, shape (n, n)
        As for :class:`~binlin.LCP`.
    q : array_like, shape (n,)
        As for :class:`~binlin.LCP`.
    free : sequence of int or bool mask, optional
        As for :class:`~binlin.LCP`.
    method : str
        As for :func:`solve`.
    init : bool mask, index list or Solution, optional
        As for :func:`solve`.
    tol : float, optional
        As for :func:`solve`.
    max_iter : int, optional
        As for :func:`solve`.
    throw : bool
        As for :func:`solve`.
    lower, upper : float or array_like, shape (n,), optional
        Keyword-only; as for :class:`~binlin.LCP`.
    policy : {"damped", "safeguarded", "block", "single"} or AbstractPolicy, optional
        Keyword-only; as for :func:`solve`.
    max_stall : int
        Keyword-only; as for :func:`solve` (default 3).
    **unknown
        Refused with a ParameterError naming them, as by :func:`solve`.

    Returns
    -------
    Solution
        As for :func:`solve`.

    Raises
    ------
    ProblemError, ParameterError, SolveError
        As for :class:`~binlin.LCP` and :func:`solve`.

    Examples
    --------
    >>> import binlin
    >>> binlin.solve_lcp([[1.0]], [-2.0]).z.tolist()
    [2.0]
    """
    return solve(
        LCP(M, q, free=free, lower=lower, upper=upper),
        method=method,
        init=init,
        tol=tol,
        max_iter=max_iter,
        throw=throw,
        policy=policy,
        max_stall=max_stall,
        **unknown,
    )
