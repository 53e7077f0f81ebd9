r"""The default kernel: a factorisation of the active block, updated as zones
enter and leave.

For the active rows ``A`` and the others ``I`` (sitting at bounds ``b``),

.. math::

    M(A, A)\, z(A) = -q(A) - M(A, I)\, b(I), \qquad
    w = M z + q \quad (w(A) = 0),

the paper's eq. 5 restricted to the rows where it is not trivial. A block
of at most ``FactorKernel.FRESH_MAX`` rows is factorised afresh at every
change (:class:`~binlin.engine.fresh.FreshFactor`: for so few rows the
bookkeeping of an update costs more than the factorisation). A larger block
``M(A, A)`` is held by :class:`~binlin.engine.updating.ActiveSetFactor`: one
Cholesky factor of a base block (symmetric ``M``; the paper's section 8 notes
the symmetry of ``W`` was not exploited) or an LU factor, followed through
the iterations by capacitance updates whose cost scales with the zones that
changed, as the storage matrix's does (eqs. 23-25), but on the active block
only. Only blocks of ``M`` and one product ``M z`` per iteration are asked of
the operator, so a lazy operator is never materialised.

Every iterate is checked against the original data: ``w = M z + q`` is
computed from the operator, and its active rows are the residual of the
solve. A residual above ``ITERATE_RTOL`` is refined once with the same
factor, and if that does not help, the block is refactorised, so the
decisions of the driver (which zones are mis-specified) are those of a fresh
factorisation at every iteration.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import maximum_bipartite_matching

from ..errors import ProblemError
from ..scale import row_scales
from .fresh import FreshFactor
from .kernel import ACTIVE, LOWER, UPPER, AbstractKernel, SingularBlock, nonbasic_values
from .linalg import factorize
from .reducible import ordered_components
from .sparse import SparseFactor
from .updating import ActiveSetFactor

__all__ = [
    "FactorKernel",
    "factor_at",
    "solve_active_set",
    "solve_by_blocks",
    "ITERATE_RTOL",
    "BLOCKS_MAX",
]

#: residual of the active equations, relative to their scale, above which an
#: iterate is refined (and, failing that, recomputed from a fresh factor)
ITERATE_RTOL = 1e-12


def _relative_residual(
    problem, z: np.ndarray, w: np.ndarray, A: np.ndarray, diag: np.ndarray, rtol: float
) -> float:
    r"""Residual of the active rows, each on the scale of its own terms
    ``s_i = (|M||z|)_i + |q_i|`` (:mod:`binlin.scale`): refinement then
    removes the error that a normwise test leaves in rows of small scale
    (the contact problem's equilibrium row beside its gap rows).

    ``s_i`` needs the block ``|M(A, supp z)|``; it is computed only for the
    rows that fail the test on the lower bound
    ``s_i >= |q_i| + max(|(M z)_i|, |M_ii z_i|)`` (triangle inequality), so
    the value returned is exact where it matters, ``max_i |r_i| / s_i`` when
    that exceeds ``rtol``, and otherwise an upper bound that is at most
    ``rtol``: the decision ``<= rtol`` is the exact one."""
    if A.size == 0:
        return 0.0
    q = problem.q[A]
    r = np.abs(w[A])
    lower = np.abs(q) + np.maximum(np.abs(w[A] - q), np.abs(diag[A] * z[A]))
    ratio = r / np.maximum(lower, np.finfo(float).tiny)
    unsure = ratio > rtol
    if unsure.any():
        ratio[unsure] = r[unsure] / row_scales(problem, z, A[unsure])
    return float(ratio.max())


def _solve_with(
    problem,
    factor: ActiveSetFactor | FreshFactor | SparseFactor,
    state: np.ndarray,
    refine_steps: int,
    rtol: float | None,
    start: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """``z`` and ``w = M z + q`` for ``state`` with ``factor`` (already at
    the active set of ``state``), refined with residuals from the original
    data: up to ``refine_steps`` corrections while the relative residual
    exceeds ``rtol``. ``start``, a ``(z, M z + q)`` for this state, is
    refined instead of a fresh solve. Returns ``(z, w, relative residual)``,
    ``w`` as computed (its active rows are the residual). With ``rtol=None``
    all ``refine_steps`` corrections are made and the residual is not
    measured (NaN): near machine precision every active row fails the cheap
    bound of :func:`_relative_residual`, and its exact scales cost more than
    a correction (one product and two triangular solves)."""
    op, q = problem.operator, problem.q
    A = np.flatnonzero(state == ACTIVE)
    if start is None:
        z = nonbasic_values(problem, state)
        base = q + op.matvec(z) if np.any(z) else q
        if A.size:
            z[A] = factor.solve(-base[A])
        w = op.matvec(z) + q
    else:
        z, w = start[0].copy(), start[1]
    rel = float("nan")
    for step in range(refine_steps + 1):
        if rtol is not None:
            rel = _relative_residual(problem, z, w, A, factor.diagonal, rtol)
            if rel <= rtol:
                break
        if step == refine_steps:
            break
        z[A] += factor.solve(-w[A])
        w = op.matvec(z) + q
    return z, w, rel


def _zero_active(state: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``w`` with its active rows set to zero (the branch law there)."""
    w = w.copy()
    w[state == ACTIVE] = 0.0
    return w


def solve_active_set(
    problem,
    state: np.ndarray,
    refine_steps: int = 0,
    kernel: AbstractKernel | None = None,
    *,
    residual: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """The iterate of a given branch choice, with residuals from the original
    data.

    Parameters
    ----------
    problem : LCP
    state : ndarray of int8
        Branch of every row (``ACTIVE``, ``LOWER``, ``UPPER``).
    refine_steps : int
        Iterative-refinement steps (each one product ``M z`` and one solve)
        while the residual of the active equations is above a few machine
        epsilons of their scale.
    kernel : FactorKernel, optional
        The kernel whose factorisation is at ``state`` already (the driver's
        final re-solve): it is reused, and its last iterate, computed with
        that factor from the same data, is refined instead of solved for
        again. Any other kernel, or a factor kernel at another state or
        problem, is ignored and the block is factorised afresh.
    residual : bool
        Return ``w`` as computed, its active rows holding the residual of
        the solve, instead of zero there.

    Returns
    -------
    z, w : ndarray
        ``w = M z + q`` computed from the operator for this ``z``.
    """
    state = np.asarray(state)
    factor = factor_at(problem, state, kernel)
    start = None
    if isinstance(kernel, FactorKernel) and factor is kernel.factor and kernel.problem is problem:
        start = kernel.last  # same q: its iterate
    z, w, _ = _solve_with(problem, factor, state, refine_steps, None, start)
    return z, (w if residual else _zero_active(state, w))


def factor_at(
    problem, state: np.ndarray, kernel: AbstractKernel | None = None
) -> ActiveSetFactor | FreshFactor | SparseFactor:
    """A factorisation of the active block ``M(A, A)`` of ``state``: the
    factor kernel's own when it is at ``state`` on this operator, else a
    fresh one (sparse for a sparse ``M``).

    Raises
    ------
    SingularBlock
        If the block is (numerically) singular."""
    if (
        isinstance(kernel, FactorKernel)
        and kernel.problem.operator is problem.operator
        and np.array_equal(kernel.state, state)
    ):
        return kernel.factor
    cls = SparseFactor if problem.operator.sparse else ActiveSetFactor
    factor = cls(problem.operator, problem.symmetric, problem.free)
    factor.reset(state == ACTIVE)
    return factor


#: :func:`solve_by_blocks` reads the active block whole, and loops over its
#: diagonal blocks: it is tried for active blocks of at most this many rows
BLOCKS_MAX = 4096


def solve_by_blocks(problem, state: np.ndarray) -> np.ndarray | None:
    """``z`` for a branch choice, solved block by block in the
    block-triangular form of its active block ``M(A, A)``.

    The form permutes rows and columns: a maximum matching of the block's
    pattern puts a non-zero on the diagonal, and the strongly connected
    components of the permuted pattern are its diagonal blocks, solved in
    an order where each reads only the variables of blocks solved before
    it. Each variable is then computed from the equations that determine it
    and what they depend on, and from nothing else: a row that fixes its
    variable alone (``z_0 + 0 = 0`` beside ``z_1 = 3``) gives it exactly,
    and a part whose right-hand side is exactly zero (a circuit's nodes
    that no source reaches) exact zeros, where LU with row pivoting of the
    whole block leaves ``1e-32`` there, the rounding of rows that do not
    involve them. The certificate judges each row on its own terms, and
    rejects that rounding on a variable whose value is 0 (``w_0 / s_0 =
    1``).

    Returns
    -------
    ndarray or None
        ``z``; None where the form is a single block (nothing to gain), the
        pattern is structurally singular, a diagonal block is numerically
        singular, or there are more than ``BLOCKS_MAX`` active rows.
    """
    A = np.flatnonzero(state == ACTIVE)
    if A.size == 0 or A.size > BLOCKS_MAX:
        return None
    op = problem.operator
    if op.sparse:
        B = op.sparse_block(A, A).tocsr()
        B.eliminate_zeros()
        pattern = B
    else:
        B = op.block(A, A)
        pattern = sp.csr_matrix(B != 0)
    if pattern.nnz == A.size * A.size:
        return None
    match = maximum_bipartite_matching(pattern, perm_type="column")  # a column for each row
    if np.any(match < 0):
        return None
    # row i of the permuted pattern reads the variable of column match[k] for
    # each of its entries k: the variable that row k determines
    order = ordered_components(sp.csr_matrix(pattern[:, match]))
    if order is None:
        return None
    z = nonbasic_values(problem, state)
    rhs = -(problem.q + op.matvec(z) if np.any(z) else problem.q)[A]
    zA = np.zeros(A.size)
    try:
        for rows in order:
            cols = match[rows]
            # the blocks not solved yet read as 0 in zA
            zA[cols] = factorize(_dense(B[rows][:, cols])).solve(rhs[rows] - B[rows] @ zA)
    except SingularBlock:
        return None
    z[A] = zA
    return z


def _dense(block) -> np.ndarray:
    return block.toarray() if sp.issparse(block) else np.asarray(block)


class FactorKernel(AbstractKernel):
    """A factorisation of ``M(A, A)`` kept through the iterations by block
    updates (Cholesky base for symmetric ``M``, LU otherwise); see the module
    docstring.

    The kernel may be re-bound to a problem with the same operator and a new
    ``q`` (:meth:`rebind`), keeping its factorisation: that is what a load
    sweep (:class:`binlin.engine.sequence.Sweep`) does.
    """

    name = "factor"

    #: active blocks of at most this many rows are factorised afresh at every
    #: change (:class:`~binlin.engine.fresh.FreshFactor`), larger ones are
    #: followed by block updates (:class:`~binlin.engine.updating.ActiveSetFactor`)
    FRESH_MAX = 128

    def __init__(self, problem) -> None:
        super().__init__(problem)
        self._updated = ActiveSetFactor(problem.operator, problem.symmetric, problem.free)
        self._updated.priority = problem.q  # zones with the smallest q first in the base
        self._fresh = FreshFactor(problem.operator, problem.symmetric, problem.free)
        self._sparse = (
            SparseFactor(problem.operator, problem.symmetric, problem.free)
            if problem.operator.sparse
            else None
        )
        #: the factor of the current active block: the fresh one, the sparse
        #: one (a sparse ``M``) or the updated one
        self.factor: ActiveSetFactor | FreshFactor | SparseFactor = self._updated
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def rebind(self, problem) -> None:
        """Use ``problem`` (same operator and equality rows, new ``q`` or
        bounds) from now on, keeping the factorisation."""
        if problem.operator is not self.problem.operator:
            raise ProblemError(
                "problem: a factor kernel can only be re-bound to a problem with the same "
                "operator object (use problem.with_q, or a new Sweep for a new M)"
            )
        if not np.array_equal(problem.free, self.problem.free):
            raise ProblemError(
                "problem: a factor kernel can only be re-bound to a problem with the same "
                "equality rows (free)"
            )
        self.problem = problem
        self._updated.priority = problem.q
        self._last = None

    #: a removal chain is followed only from steps releasing at most this
    #: many zones, and it adds at most ``CHAIN_MAX`` zones
    CHAIN_FROM = 128
    CHAIN_MAX = 64
    #: ... and while its block of ``G`` costs at most this many solves with
    #: the factor (a release deep inside the base, where the zones that
    #: change are scattered, would cost more than the steps it saves)
    CHAIN_SOLVES = 8
    #: ... or this many multiply-adds, if more: on a small block a step's
    #: fixed cost (tens of numpy calls, about 0.1 ms) exceeds eight solves
    CHAIN_FLOOR = 1 << 20
    #: zones nearest their bounds whose ``z'`` the chain predicts from the
    #: block of ``G`` alone, before one solve checks every zone
    CHAIN_NEAR = 16

    def removal_chain(
        self, leave: np.ndarray, new_state: np.ndarray, z: np.ndarray, tz: float
    ) -> tuple[np.ndarray, np.ndarray]:
        r"""Follow the removal of ``leave`` with the factor of the current
        active block ``A``: with ``G = M(A, A)^{-1}``, moving ``z_R`` to its
        bounds ``b_R`` gives, on the zones that stay,

        .. math::

            z'_{A \setminus R} = z_{A \setminus R} - G_{A \setminus R, R}
            G_{RR}^{-1} (z_R - b_R),

        exactly the iterate the kernel would compute next, with no product
        with ``M``. Zones that ``z'`` puts beyond a bound join ``R``, and so
        on, up to ``CHAIN_MAX`` zones: a tail of steps that each release the
        next zone at the edge of a contact band becomes one step.

        The block of ``G`` on ``R`` and the ``CHAIN_NEAR`` zones ``N``
        nearest their bounds (the next to be pushed off) comes from the
        factor without the rest of its columns
        (:meth:`~binlin.engine.updating.ActiveSetFactor.inverse_block`), and
        the chain is followed through ``N`` with it alone; then one solve
        with the single right-hand side ``P_R' G_RR^{-1} (z_R - b_R)`` gives
        ``z'`` everywhere, and any other zone it puts beyond a bound starts
        the next round. Followed only from steps that release at most
        ``CHAIN_FROM`` zones (the tail, not the large releases after an
        overshoot), and only while its columns of ``G`` and its solves have
        cost at most ``CHAIN_SOLVES`` solves with the factor in all
        (:meth:`~binlin.engine.updating.ActiveSetFactor.inverse_block_cost`):
        zones released from the end of the base, where its order puts the
        edges of a contact band, cost a fraction of one."""
        p = self.problem
        A = np.flatnonzero(self.state == ACTIVE)
        if leave.size > self.CHAIN_FROM or A.size <= leave.size + 1:
            return leave, new_state
        pos = np.full(p.n, -1, dtype=np.int64)
        pos[A] = np.arange(A.size)
        R, target = pos[leave], np.asarray(new_state, dtype=np.int8)  # R by position in A
        zA = z[A]
        lo, up = p.lower[A], p.upper[A]
        free = p.free[A]
        limit = leave.size + self.CHAIN_MAX
        spent, budget = 0.0, max(self.CHAIN_SOLVES * float(A.size) ** 2, self.CHAIN_FLOOR)

        def beyond(zn: np.ndarray, cand: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """The zones of ``cand`` that ``zn`` (their ``z'``) puts beyond
            a bound, and the bound each goes to."""
            below, above = zn < lo[cand] - tz, zn > up[cand] + tz
            hit = below | above
            return np.flatnonzero(hit), np.where(below[hit], LOWER, UPPER).astype(np.int8)

        zn = zA
        while True:
            margin = np.minimum(zn - lo, up - zn)
            margin[free] = np.inf
            margin[R] = np.inf
            near = np.argsort(margin)[: self.CHAIN_NEAR]
            C = np.concatenate([R, near[np.isfinite(margin[near])]])
            spent += self.factor.inverse_block_cost(C)
            if spent > budget:
                break
            in_R = np.arange(C.size) < R.size  # over C: released
            to = np.zeros(C.size, dtype=np.int8)
            to[: R.size] = target
            try:
                G = self.factor.inverse_block(C)
                while True:  # through the zones near their bounds with G(C, C) alone
                    r, o = np.flatnonzero(in_R), np.flatnonzero(~in_R)
                    b = np.where(to[r] == LOWER, lo[C[r]], up[C[r]])
                    x = np.linalg.solve(G[r[:, None], r], zA[C[r]] - b)
                    hit, bound = beyond(zA[C[o]] - G[o[:, None], r] @ x, C[o])
                    if hit.size == 0 or r.size + hit.size > limit:
                        break
                    in_R[o[hit]] = True
                    to[o[hit]] = bound
            except np.linalg.LinAlgError:
                break
            R, target = C[in_R], to[in_R]
            e = np.zeros((A.size, 1))
            e[R, 0] = x
            # a right-hand side as a column: the solve starts at its first
            # non-zero row and leaves the kernel's cached forward solve alone
            zn = zA - self.factor.solve(e)[:, 0]
            spent += float(A.size) ** 2  # a forward and a backward substitution
            stay = ~free
            stay[R] = False
            out = np.flatnonzero(stay)
            hit, bound = beyond(zn[out], out)
            if hit.size == 0 or R.size + hit.size > limit:
                break
            R = np.concatenate([R, out[hit]])
            target = np.concatenate([target, bound])
        order = np.argsort(A[R])
        return A[R][order], target[order]

    @property
    def factor_counts(self) -> dict[str, int]:
        """What the factors did so far.

        Returns
        -------
        dict
            ``fresh``: factorisations of small blocks
            (:class:`~binlin.engine.fresh.FreshFactor`); ``sparse``: sparse
            factorisations of larger blocks of a sparse ``M``
            (:class:`~binlin.engine.sparse.SparseFactor`); ``refactorizations``,
            ``appends`` and ``updates``: the updated factor's factorisations
            from scratch, block appends and capacitance updates.
        """
        u = self._updated
        return {
            "fresh": self._fresh.refactorizations,
            "sparse": 0 if self._sparse is None else self._sparse.refactorizations,
            "refactorizations": u.refactorizations,
            "appends": u.appends,
            "updates": u.updates,
        }

    @property
    def last(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The last iterate ``(z, M z + q)`` at the current state, ``w`` as
        computed (None if the state changed since)."""
        return self._last

    def _start(self) -> None:
        self._follow()

    def _flip(self, idx: np.ndarray, old: np.ndarray) -> None:
        self._follow()

    def _follow(self) -> None:
        """Bring the factor to the current active block: the fresh one for a
        block of at most ``FRESH_MAX`` rows, else the sparse one for a
        sparse ``M`` and the updated one for a dense ``M`` (which moves from
        wherever it was last, or refactorises)."""
        self._last = None
        active = self.state == ACTIVE
        if np.count_nonzero(active) <= self.FRESH_MAX:
            self.factor = self._fresh
        else:
            self.factor = self._updated if self._sparse is None else self._sparse
        self.factor.update(active)
        if self.factor.zones_definite is False:
            self.indefinite_seen = True

    def _evaluate(self) -> tuple[np.ndarray, np.ndarray]:
        z, w, rel = _solve_with(self.problem, self.factor, self.state, 1, ITERATE_RTOL)
        if rel > ITERATE_RTOL and not self.factor.fresh:
            self.factor.reset(self.state == ACTIVE)
            z, w, rel = _solve_with(self.problem, self.factor, self.state, 1, ITERATE_RTOL)
        self._last = (z.copy(), w)
        return z, _zero_active(self.state, w)
