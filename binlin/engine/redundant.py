r"""Equality rows that are combinations of the others (redundant constraints).

If an equality row of an MLCP is a linear combination of the other equality
rows, ``M(f, :) = \sum_g a_g M(g, :)`` over ``g`` in ``F \ {f}``, every
principal block that holds the equality rows is singular: principal
pivoting stops at SINGULAR and Lemke's method meets the same blocks. A
constraint stated twice, a support counted by two multipliers, a rigid
mode held by one more equation than it has are such rows. When
``q_f = \sum_g a_g q_g`` as well, the row adds nothing that the others do
not say, and dropping it loses no solution; a free variable whose column
``M(:, f')`` is a combination of the other free columns is then
undetermined (adding ``t`` to ``z_f'`` and ``-t a_g`` to the ``z_g`` leaves
``w`` as it is), and fixing it at ``0`` loses none either. For a symmetric
``M`` the dependent columns are the dependent rows' own; for another ``M``
with fewer dependent columns than rows, the free variables that the kept
equality rows determine least are fixed too, which picks one solution of
many if there are any.

:func:`without_dependent_rows` finds both sets by QR factorisations with
column pivoting (rank-revealing) of the equality rows ``M(F, :)`` and of the
free columns ``M(:, F)``, each scaled to unit largest entry so that rows in
other units are judged alike, and returns the square problem on the rows
and columns that remain. The driver tries it only after a solve with
equality rows has failed, and keeps its answer only if the certificate
against the original problem passes (the dropped rows included: an
inconsistent ``q_f`` fails there), reporting the rows it dropped
(:attr:`binlin.Solution.dependent`): the solution is then one of many in
those rows' free variables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import qr

from ..operators import AbstractOperator
from ..problem import LCP

__all__ = ["Reduction", "without_dependent_rows"]

#: the QR factorisations cost about ``|F|^2 n`` multiply-adds; equality rows
#: are looked at for dependence only while that is at most this much
MAX_WORK = 2e9


class _Restricted(AbstractOperator):
    """``M(rows, cols)`` of an operator, as an operator (no copy of ``M``)."""

    entries_checked = True  # read through the operator's own checked blocks

    def __init__(self, op: AbstractOperator, rows: np.ndarray, cols: np.ndarray) -> None:
        self.op, self.rows, self.cols = op, rows, cols
        self.shape = (rows.size, cols.size)
        self.symmetric = bool(op.symmetric and np.array_equal(rows, cols))

    def _block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return self.op.block(self.rows[rows], self.cols[cols])


@dataclass(frozen=True)
class Reduction:
    """A problem without its dependent equality rows.

    Attributes
    ----------
    problem : LCP or None
        The square problem on ``rows`` and ``cols`` of the original: the
        zones first, in their order, then the equality rows kept (paired
        with the free variables kept, in order). None when nothing is kept
        (no zones, and every equality row dependent: ``M = 0``), so that
        ``z = 0`` is the only candidate.
    rows, cols : ndarray of int
        The original rows and columns of the reduced problem.
    dropped_rows, dropped_cols : ndarray of int
        The dependent equality rows, and the free variables fixed at 0.
    """

    problem: LCP | None
    rows: np.ndarray
    cols: np.ndarray
    dropped_rows: np.ndarray
    dropped_cols: np.ndarray

    def expand(self, z: np.ndarray) -> np.ndarray:
        """``z`` of the original problem from the reduced one's (the dropped
        free variables at 0)."""
        full = np.zeros(self.dropped_cols.size + self.cols.size)
        full[self.cols] = z
        return full


def _dependent(A: np.ndarray) -> np.ndarray:
    """Columns of ``A`` that are combinations of the others, by QR with
    column pivoting of ``A`` with its columns scaled to unit largest entry
    (an empty column is dependent); the rank is taken as numpy's
    ``matrix_rank`` takes it, from ``max(A.shape) * eps`` of the largest
    pivot."""
    scale = np.abs(A).max(axis=0, initial=0.0)
    empty = scale == 0.0
    B = A[:, ~empty] / scale[~empty]
    idx = np.flatnonzero(~empty)
    if idx.size == 0:
        return np.flatnonzero(empty)
    R, piv = qr(B, mode="r", pivoting=True)
    d = np.abs(np.diagonal(R))
    rank = int(np.count_nonzero(d > d.max(initial=0.0) * max(B.shape) * np.finfo(float).eps))
    return np.sort(np.concatenate([np.flatnonzero(empty), idx[piv[rank:]]]))


def without_dependent_rows(problem: LCP) -> Reduction | None:
    """The problem without the equality rows that depend on the others and
    as many free variables, those they leave undetermined (see the module
    docstring).

    Parameters
    ----------
    problem : LCP
        A problem with equality rows (``problem.free``).

    Returns
    -------
    Reduction or None
        None if no equality row is dependent, if more free variables than
        that are undetermined, or if the factorisations would cost more
        than ``MAX_WORK``.
    """
    F = np.flatnonzero(problem.free)
    n = problem.n
    if F.size == 0 or float(F.size) ** 2 * n > MAX_WORK:
        return None
    op = problem.operator
    every = np.arange(n)
    rows_F = op.block(F, every)  # the equality rows, |F| x n
    dr = F[_dependent(rows_F.T)]
    if dr.size == 0:
        return None
    dc = dr if problem.symmetric else F[_dependent(op.block(every, F))]
    if dc.size < dr.size:
        # fewer free columns undetermined than rows dropped (a non-symmetric
        # M): fix also the free variables the kept equality rows determine
        # least, the last pivots of a QR of their block on the free columns
        # (a choice, not a consequence: the certificate of the original
        # problem decides)
        kept = np.setdiff1d(F, dr)
        rest = np.setdiff1d(F, dc)
        extra = dr.size - dc.size
        if kept.size:
            K = op.block(kept, rest)
            K /= np.maximum(np.abs(K).max(axis=0), np.finfo(float).tiny)
            _, piv = qr(K, mode="r", pivoting=True)
            fixed = rest[piv[rest.size - extra :]]
        else:
            # every equality row is empty: none determines a free variable,
            # and all of them are fixed (extra == rest.size here)
            fixed = rest
        dc = np.sort(np.concatenate([dc, fixed]))
    if dc.size != dr.size:
        return None
    C = np.flatnonzero(~problem.free)
    rows = np.concatenate([C, np.setdiff1d(F, dr)])
    cols = np.concatenate([C, np.setdiff1d(F, dc)])
    k = C.size
    if rows.size == 0:
        return Reduction(None, rows, cols, dr, dc)
    reduced = LCP(
        _Restricted(op, rows, cols),
        problem.q[rows],
        free=np.arange(k, rows.size),
        lower=np.concatenate([problem.lower[C], np.full(rows.size - k, -np.inf)]),
        upper=np.concatenate([problem.upper[C], np.full(rows.size - k, np.inf)]),
        name=problem.name,
    )
    return Reduction(reduced, rows, cols, dr, dc)
