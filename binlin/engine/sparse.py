r"""A sparse factorisation of the active block, made afresh at every change.

The dense factors (:class:`~binlin.engine.fresh.FreshFactor`,
:class:`~binlin.engine.updating.ActiveSetFactor`) hold ``M(A, A)`` as a
``k x k`` array: for a sparse ``M`` (a finite-element stiffness, a circuit's
conductances, a Siconos problem stored sparse) with thousands of active
zones that is ``k^2`` memory and ``k^3 / 3`` work for a block of a few
non-zeros per row (a tridiagonal ``M`` of 100,000 rows asked for 43 GB).
:class:`SparseFactor` factorises the block as a sparse matrix instead
(SuperLU through :func:`scipy.sparse.linalg.splu`), whose fill-in, not
``k^2``, is the cost.

The block is equilibrated first, ``B_s = D_r B D_c`` with the largest entry
of every row and column near one (from the diagonal scaling, then Ruiz's
iteration; a symmetric ``M`` gets a symmetric scaling ``D B D`` and
SuperLU's symmetric mode, which keeps the diagonal pivots of a definite
block), so a block whose rows are in different units (an equality row of
forces beside gap rows in metres) is factorised and judged as well as in
consistent units. The block is numerically singular when the reciprocal
condition of ``B_s``, ``1 / (||B_s||_1 ||B_s^{-1}||_1)`` with the
norm of the inverse estimated by Higham and Tisseur's block 1-norm
estimator (:func:`scipy.sparse.linalg.onenormest`, a few solves), is below
:data:`~binlin.engine.linalg.RCOND_MIN`: the dense kernels' threshold,
judged on the equilibrated block.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .fresh import AbstractFreshFactor
from .kernel import SingularBlock
from .linalg import RCOND_MIN

__all__ = ["SparseFactor"]


#: sweeps of the equilibration, and the spread of row and column maxima it
#: stops at (every one within a factor 2 of one)
EQUILIBRATION_SWEEPS = 30
EQUILIBRATION_SPREAD = 2.0
#: a row whose diagonal scaling leaves an entry above this (against the
#: other rows so scaled) is scaled by its entries instead: its diagonal is
#: not what holds it (a regularised equality row)
DIAGONAL_LIMIT = 1e8


class _Pattern:
    """``|B|`` of a square sparse block as flat arrays (CSR order), with
    the row of every entry and an ordering by columns: the maxima of
    scaled rows and columns are then ``O(nnz)`` vector operations, with no
    sparse matrix built per sweep."""

    def __init__(self, B: sp.spmatrix) -> None:
        A = sp.csr_matrix(abs(B))
        A.sum_duplicates()
        A.eliminate_zeros()
        self.k = k = A.shape[0]
        counts = np.diff(A.indptr)
        empty = np.flatnonzero((counts == 0) | (np.bincount(A.indices, minlength=k) == 0))
        if empty.size:
            raise SingularBlock("the block has a zero row or column", position=int(empty[0]))
        self.vals, self.cols = A.data, A.indices
        self.rows = np.repeat(np.arange(k), counts)
        self.row_start = A.indptr[:-1]
        self.by_col = np.argsort(self.cols, kind="stable")
        self.col_start = np.searchsorted(self.cols[self.by_col], np.arange(k))
        self.diag = A.diagonal()

    def row_max(self, entries: np.ndarray) -> np.ndarray:
        """Largest of ``entries`` (aligned with ``vals``) in every row."""
        return np.maximum.reduceat(entries, self.row_start)

    def col_max(self, entries: np.ndarray) -> np.ndarray:
        """Largest of ``entries`` in every column."""
        return np.maximum.reduceat(entries[self.by_col], self.col_start)


def _start_scaling(P: _Pattern) -> np.ndarray:
    r"""Symmetric scales ``d`` from the diagonal: ``d_i = |B_ii|^{-1/2}``
    (Jacobi, near the best diagonal scaling of a definite block), and for a
    row without a usable diagonal (an equality row: none, or one that
    leaves an entry above ``DIAGONAL_LIMIT`` among the rows so scaled),
    ``1 / max_j |B_ij| d_j`` over the rows scaled by their diagonal, which
    puts its largest scaled entry at one."""
    has = P.diag > 0
    d = np.ones(P.k)
    d[has] = 1.0 / np.sqrt(P.diag[has])
    both = has[P.rows] & has[P.cols]
    spread = P.row_max(np.where(both, d[P.rows] * P.vals * d[P.cols], 0.0))
    has &= spread <= DIAGONAL_LIMIT
    rest = ~has
    if rest.any():
        m = P.row_max(np.where(has[P.cols], P.vals * d[P.cols], 0.0))
        rmax = P.row_max(P.vals)
        d[rest] = np.where(m[rest] > 0, 1.0 / np.where(m[rest] > 0, m[rest], 1.0),
                           1.0 / np.sqrt(rmax[rest]))  # fmt: skip
    return d


def _equilibration(B: sp.spmatrix, symmetric: bool) -> tuple[np.ndarray, np.ndarray]:
    r"""Row and column scales ``(r, c)`` of ``diag(r) B diag(c)`` with the
    largest entry of every row and column near one (``r = c`` for a
    symmetric ``B``, which keeps it symmetric).

    From the diagonal scaling of :func:`_start_scaling` (scaling rows by
    their largest entries alone leaves a saddle-point block of compliances
    of 1e-11 bordered by ones as it is, of reciprocal condition 1e-14; from
    the diagonal it is about 1e-3), Ruiz's iteration: each sweep divides
    every row and column by the square root of its largest entry,
    ``O(nnz)``, until all lie within a factor ``EQUILIBRATION_SPREAD`` of
    one.

    Raises
    ------
    SingularBlock
        If a row or a column of ``B`` is zero.
    """
    P = _Pattern(B)
    r = _start_scaling(P)
    c = r.copy()
    for _ in range(EQUILIBRATION_SWEEPS):
        scaled = r[P.rows] * P.vals * c[P.cols]
        rmax = P.row_max(scaled)
        cmax = rmax if symmetric else P.col_max(scaled)
        worst = max(float(rmax.max()), float(cmax.max()), 1.0 / min(rmax.min(), cmax.min()))
        if worst <= EQUILIBRATION_SPREAD:
            break
        r = r / np.sqrt(rmax)
        c = r if symmetric else c / np.sqrt(cmax)
    return r, c


class SparseFactor(AbstractFreshFactor):
    """Solves ``M(A, A) x = r`` with a sparse LU of that very block (see the
    module docstring; parameters as
    :class:`~binlin.engine.fresh.AbstractFreshFactor`, with ``operator``
    one whose blocks come sparse, ``operator.sparse``, by
    :meth:`~binlin.AbstractOperator.sparse_block`). ``rcond`` is the
    reciprocal condition of the last equilibrated block."""

    def __init__(self, operator, symmetric: bool, free: np.ndarray) -> None:
        super().__init__(operator, symmetric, free)
        self._lu: spla.SuperLU | None = None
        self._scales = (np.empty(0), np.empty(0))
        self.rcond = 1.0

    def reset(self, active: np.ndarray) -> None:
        """Factorise ``M(A, A)`` (see
        :meth:`~binlin.engine.fresh.AbstractFreshFactor.reset`)."""
        active = np.array(active, dtype=bool)
        A = np.flatnonzero(active)
        self._lu = None  # a failed factorisation leaves no factor behind
        self.refactorizations += 1
        if A.size:
            B = sp.csc_matrix(self.op.sparse_block(A, A))
            try:
                r, c = _equilibration(B, self.symmetric)
            except SingularBlock as exc:
                raise exc.located(A) from None
            Bs = B.copy()  # diag(r) B diag(c), entry by entry
            Bs.data *= r[Bs.indices] * np.repeat(c, np.diff(Bs.indptr))
            # a symmetric block: an ordering of B + B' and diagonal pivots
            # unless one is ten times below its column's largest entry, so
            # that a definite block keeps the fill-in of its ordering
            opts: dict = (
                {"permc_spec": "MMD_AT_PLUS_A", "diag_pivot_thresh": 0.1,
                 "options": {"SymmetricMode": True}}
                if self.symmetric
                else {"permc_spec": "COLAMD"}
            )  # fmt: skip
            try:
                lu = spla.splu(Bs, **opts)
            except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
                raise SingularBlock(f"block is exactly singular ({exc})") from None
            self._lu, self._scales = lu, (r, c)
            self.rcond = self._rcond(Bs)
            if not (self.rcond >= RCOND_MIN):
                self._lu = None
                raise SingularBlock(
                    f"block is numerically singular (reciprocal condition {self.rcond:.1e} "
                    "after equilibration)"
                )
        else:
            self.rcond = 1.0
        self.active, self._A = active, A

    def _rcond(self, Bs: sp.csc_matrix) -> float:
        """``1 / (||B_s||_1 ||B_s^{-1}||_1)``, the norm of the inverse
        estimated from a few solves (exact for blocks of up to four rows)."""
        lu = self._lu
        assert lu is not None
        k = Bs.shape[0]
        inv = spla.LinearOperator(
            (k, k),
            matvec=lambda x: lu.solve(np.asarray(x, dtype=np.float64)),
            rmatvec=lambda x: lu.solve(np.asarray(x, dtype=np.float64), trans="T"),
            matmat=lambda X: lu.solve(np.asarray(X, dtype=np.float64)),
            rmatmat=lambda X: lu.solve(np.asarray(X, dtype=np.float64), trans="T"),
            dtype=np.float64,
        )
        with np.errstate(all="ignore"):
            inv_norm = float(spla.onenormest(inv))
        norm = float(abs(Bs).sum(axis=0).max())
        if not (np.isfinite(inv_norm) and inv_norm > 0.0):
            return 0.0
        return 1.0 / (norm * inv_norm)

    def _factorised(self) -> bool:
        return self._lu is not None or self._A.size == 0

    def solve(self, r: np.ndarray) -> np.ndarray:
        """``x = M(A, A)^{-1} r`` for ``r`` (a vector, or right-hand sides as
        columns) on the active rows in increasing order."""
        r = np.asarray(r, dtype=np.float64)
        if self._A.size == 0:
            return np.zeros_like(r)
        assert self._lu is not None, "solve before a successful reset"
        rs, cs = self._scales
        if r.ndim == 1:
            return cs * self._lu.solve(rs * r)
        return cs[:, None] * self._lu.solve(rs[:, None] * r)

    def _solve_cost(self) -> float:
        # a forward and a backward substitution over the factor's non-zeros
        return 2.0 * float(self._lu.nnz) if self._lu is not None else 0.0
