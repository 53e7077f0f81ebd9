r"""A factorisation of a small active block, made afresh at every change.

:class:`~binlin.engine.updating.ActiveSetFactor` follows a changing active
set by block updates whose work scales with the zones that change. For a
small block that saving is smaller than the fixed cost of an update: its
bookkeeping (a base and its order, capacitance columns, caches of forward
solves) takes tens of numpy calls, each of about a microsecond, where one
factorisation of a block of ``k = 64`` zones takes ``k^3 / 3 = 9e4``
multiply-adds, about 10 microseconds. :class:`FreshFactor` factorises
``M(A, A)`` (equality rows included) again whenever ``A`` changes, with the
plain kernel's factorisations and singularity tests
(:func:`~binlin.engine.linalg.factorize`): for a symmetric ``M``, a
Cholesky factor of the zones' block with the equality rows eliminated
through their Schur complement (the bordered block of the contact form,
eq. 9, is indefinite, and its rows are in other units than the zones'),
or of the whole block when it has no equality row; LU with partial
pivoting where ``M`` is not symmetric or the zones' block not positive
definite. It offers the
part of :class:`~binlin.engine.updating.ActiveSetFactor`'s interface that
:class:`~binlin.engine.factor.FactorKernel` uses, and the kernel moves
between the two as the active block crosses
:data:`~binlin.engine.factor.FactorKernel.FRESH_MAX` zones.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .kernel import SingularBlock
from .linalg import Factor, cancels, factorize

__all__ = ["AbstractFreshFactor", "FreshFactor"]


class AbstractFreshFactor(ABC):
    """A factorisation of the active block ``M(A, A)`` made afresh whenever
    ``A`` changes: the interface of
    :class:`~binlin.engine.updating.ActiveSetFactor` that
    :class:`~binlin.engine.factor.FactorKernel` uses, for the dense
    :class:`FreshFactor` and the sparse
    :class:`~binlin.engine.sparse.SparseFactor`.

    Parameters
    ----------
    operator : AbstractOperator
        ``M``; only the active block is requested, once per change of ``A``.
    symmetric : bool
        Whether ``M`` is symmetric.
    free : ndarray of bool
        Equality rows (always active).

    Notes
    -----
    ``refactorizations`` counts the factorisations made.
    """

    #: always the factor of the current active block
    fresh = True

    def __init__(self, operator, symmetric: bool, free: np.ndarray) -> None:
        self.op = operator
        self.symmetric = bool(symmetric)
        self.free = np.asarray(free, dtype=bool)
        self.active = np.zeros(operator.n, dtype=bool)
        self.refactorizations = 0
        #: whether the zones' block of the last factorisation of a symmetric
        #: ``M`` was positive definite (False: ``M`` is not P); None when
        #: unknown (no zones, a singular block, a non-symmetric ``M``)
        self.zones_definite: bool | None = None
        self._A = np.empty(0, np.int64)
        self._diag: np.ndarray | None = None

    @property
    def diagonal(self) -> np.ndarray:
        """The diagonal of ``M`` (asked of the operator once)."""
        if self._diag is None:
            self._diag = self.op.diagonal()
        return self._diag

    @abstractmethod
    def reset(self, active: np.ndarray) -> None:
        """Factorise ``M(A, A)`` for the bool mask ``active``.

        Raises
        ------
        SingularBlock
            If the block is (numerically) singular.
        """

    @abstractmethod
    def _factorised(self) -> bool:
        """Whether a factor of the block of ``self.active`` is held."""

    @abstractmethod
    def solve(self, r: np.ndarray) -> np.ndarray:
        """``x = M(A, A)^{-1} r`` for ``r`` (a vector, or right-hand sides as
        columns) on the active rows in increasing order."""

    @abstractmethod
    def _solve_cost(self) -> float:
        """Multiply-adds of one solve with one right-hand side."""

    def update(self, active: np.ndarray) -> None:
        """Move to ``active``: a new factorisation if the set changed."""
        if not self._factorised() or not np.array_equal(active, self.active):
            self.reset(active)

    def inverse_block_cost(self, R: np.ndarray) -> float:
        """Multiply-adds of :meth:`inverse_block` on ``R``: one solve per
        column."""
        return R.size * self._solve_cost()

    def inverse_block(self, R: np.ndarray) -> np.ndarray:
        """``M(A, A)^{-1}`` on the rows and columns ``R`` (positions in the
        active set), from its columns ``R``."""
        e = np.zeros((self._A.size, R.size))
        e[R, np.arange(R.size)] = 1.0
        return self.solve(e)[R]


class FreshFactor(AbstractFreshFactor):
    """Solves ``M(A, A) x = r`` with a dense factorisation of that very
    block (see the module docstring; parameters as
    :class:`AbstractFreshFactor`, the block tried by Cholesky when ``M`` is
    symmetric)."""

    def __init__(self, operator, symmetric: bool, free: np.ndarray) -> None:
        super().__init__(operator, symmetric, free)
        self._factor: Factor | None = None
        #: the bordered factorisation of :meth:`_bordered`, when it is used
        self._schur: tuple[np.ndarray, np.ndarray, Factor, np.ndarray, Factor] | None = None

    def reset(self, active: np.ndarray) -> None:
        """Factorise ``M(A, A)`` (see :meth:`AbstractFreshFactor.reset`)."""
        active = np.array(active, dtype=bool)
        A = np.flatnonzero(active)
        self._factor = self._schur = None  # a failed factorisation leaves no factor behind
        self.refactorizations += 1
        inF = self.free[A]
        block = self.op.block(A, A)  # once: the bordered factorisation's pieces are views of it
        if self.symmetric and inF.any() and not inF.all():
            if self._bordered(block, np.flatnonzero(~inF), np.flatnonzero(inF)):
                self.active, self._A = active, A
                return
        try:
            self._factor = factorize(block, symmetric=self.symmetric and not inF.any())
        except SingularBlock as exc:
            raise exc.located(A) from None
        if self.symmetric and not inF.any() and A.size:
            self.zones_definite = self._factor.kind == "cholesky"
        self.active, self._A = active, A

    def _bordered(self, block: np.ndarray, c: np.ndarray, f: np.ndarray) -> bool:
        r"""Factorise a symmetric ``block = M(A, A)`` with equality rows ``F``
        (positions ``f`` in ``A``) beside zones ``C`` (positions ``c``) as a
        Cholesky factor of ``M(C, C)`` and the Schur complement of the
        equality rows,

        .. math::

            S = M_{FF} - M_{FC} M_{CC}^{-1} M_{CF},

        the analytic elimination of the contact form's equilibrium row
        (eq. 9) that :class:`~binlin.engine.updating.ActiveSetFactor` makes:
        an LU of the whole bordered block would mix the scales of ``W`` and
        of the border (Pa against micrometres: a reciprocal condition of
        1e-16 for a well-posed problem). False if ``M(C, C)`` is not
        positive definite or ``S`` is numerically singular: the caller then
        factorises the whole block, whose test decides.

        Raises
        ------
        SingularBlock
            If a diagonal entry of ``S`` is below ``RCOND_MIN`` times the
            terms it is the difference of, ``|M_FF|_ii + (|M_FC| |Y|)_ii``
            with ``Y = M_CC^{-1} M_CF``: the equality row is a combination
            of the active zones' rows to rounding (scale-invariant). The
            condition of ``S`` itself is judged against the 1-norm of
            those terms, ``|M_FF| + |M_FC| |Y|``, divided by the reciprocal
            condition of ``M_CC`` (``Y`` carries its forward error): a
            rank-deficient block on ill-conditioned zones leaves a Schur
            complement that is well conditioned on its own norm but is
            rounding error on theirs."""
        if np.array_equal(f, np.arange(c.size, block.shape[0])):  # the border last: views
            k = c.size
            MCC, MCF, MFF = block[:k, :k], block[:k, k:], block[k:, k:]
        else:
            MCC, MCF, MFF = block[np.ix_(c, c)], block[np.ix_(c, f)], block[np.ix_(f, f)]
        try:
            cc = factorize(MCC, symmetric=True)
        except SingularBlock:
            return False
        self.zones_definite = cc.kind == "cholesky"
        if cc.kind != "cholesky":
            return False
        Y = cc.solve(MCF)  # M_CC^{-1} M_CF
        S = MFF - MCF.T @ Y
        # an equality row that the zones make dependent
        aMCF, aY = np.abs(MCF), np.abs(Y)
        terms = np.abs(np.diagonal(MFF)) + np.einsum("ij,ij->j", aMCF, aY)
        if cancels(np.diagonal(S), terms):
            raise SingularBlock("an equality row is dependent on the active zones")
        # S's condition judged on the scale of what cancelled, ||T||_1 with
        # T = |M_FF| + |M_FC| |Y|, not on its own (a combination of the
        # equality rows can cancel where no diagonal entry does), and on
        # M_CC's condition, since Y carries its forward error
        T = float((np.abs(MFF).sum(axis=0) + aMCF.sum(axis=1) @ aY).max(initial=0.0))
        anorm = T / cc.rcond
        try:
            Sf = factorize(S, anorm=anorm)
        except SingularBlock:  # judged again on the whole block, as ActiveSetFactor does
            return False
        self._schur = (c, f, cc, Y, Sf)
        return True

    def _factorised(self) -> bool:
        return self._factor is not None or self._schur is not None

    def solve(self, r: np.ndarray) -> np.ndarray:
        """``x = M(A, A)^{-1} r`` for ``r`` (a vector, or right-hand sides as
        columns) on the active rows in increasing order."""
        if self._schur is None:
            assert self._factor is not None, "solve before a successful reset"
            return self._factor.solve(r)
        c, f, cc, Y, S = self._schur
        x = np.empty(np.shape(r))
        x[f] = S.solve(r[f] - Y.T @ r[c])
        x[c] = cc.solve(r[c]) - Y @ x[f]
        return x

    def _solve_cost(self) -> float:
        return 2.0 * float(self._A.size) ** 2  # a forward and a backward substitution
