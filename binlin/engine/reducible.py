r"""Reducible problems: an ``M`` that a symmetric permutation makes block
triangular.

Row ``i`` reads variable ``j`` where ``M_ij != 0``. The strongly connected
components of that graph split the rows into blocks ``S_1, ..., S_k``,
ordered so that each reads only itself and the blocks before it:
``w_S = M_SS z_S + (q_S + M_{S,R} z_R)`` with ``R`` the rows solved before.
Each block is then an LCP of its own, solved in that order, with its ``q``
updated by the blocks before it. This is how a block-triangular P-matrix
problem is solved when principal pivoting on the whole problem is not
finished within its budget (Murty's least-index pivots, which the
safeguard falls back to, can take ``2^n`` steps on a triangular matrix).

The decomposition is exact for the solution it finds: the blocks' answers
together are certified on the whole problem. It is not a proof of anything
when a block fails: where a block has several solutions, another choice in
it could change what the blocks after it see. So it can only turn a failure
into a certified success: ``auto`` tries it first where the graph is cheap
to read and the coupling is one-way (a sparse ``M`` with a component that
reads another, :func:`triangular_components`), and as a last resort on any
``M`` whose pattern it reads.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..problem import LCP

__all__ = [
    "DENSE_MAX",
    "SMALL_DENSE",
    "Elimination",
    "components",
    "ordered_components",
    "triangular_components",
]

#: a dense (or lazy) ``M`` is read for its pattern up to this many rows
DENSE_MAX = 4096
#: a component of a sparse ``M`` up to this many rows is solved as a dense
#: block: scipy's sparse bookkeeping costs more than such a block's work
#: (625 components of one or two rows: 1.9 s as sparse blocks, 0.8 s dense)
SMALL_DENSE = 64


def _pattern(problem: LCP) -> sp.csr_matrix | None:
    """``M``'s nonzero pattern, or None for a dense (or lazy) ``M`` above
    ``DENSE_MAX`` rows."""
    op, n = problem.operator, problem.n
    if op.sparse:
        pattern = sp.csr_matrix(op.sparse_block(np.arange(n), np.arange(n)))
        pattern.eliminate_zeros()
        return pattern
    if n <= DENSE_MAX:
        return sp.csr_matrix(op.to_dense() != 0)
    return None


def components(problem: LCP) -> list[np.ndarray] | None:
    """The rows of each strongly connected component of ``M``'s graph, in
    an order where each reads only itself and the components before it.

    Parameters
    ----------
    problem : LCP

    Returns
    -------
    list of ndarray or None
        The components' rows in order; None for a single component, or a
        dense (or lazy) ``M`` above ``DENSE_MAX`` rows, whose pattern is not
        read.
    """
    pattern = _pattern(problem)
    return None if pattern is None else ordered_components(pattern)


def triangular_components(problem: LCP) -> list[np.ndarray] | None:
    """:func:`components` of a sparse ``M`` (its pattern costs ``O(nnz)``)
    where some component reads another: the one-way coupling on which
    principal pivoting over the whole problem can take exponentially many
    steps, while the components in order take each its own few. None for
    a dense or lazy ``M`` (reading its pattern costs as much as a solve),
    a single component, or components that are merely side by side.

    Parameters
    ----------
    problem : LCP

    Returns
    -------
    list of ndarray or None
        The components' rows in order, as :func:`components`.
    """
    if not problem.operator.sparse:
        return None
    pattern = _pattern(problem)
    assert pattern is not None  # a sparse M's pattern is always read
    return ordered_components(pattern, coupled_only=True)


def ordered_components(
    pattern: sp.csr_matrix, coupled_only: bool = False
) -> list[np.ndarray] | None:
    """The rows of each strongly connected component of the graph of a
    square pattern, in an order where each reads only itself and the
    components before it.

    Parameters
    ----------
    pattern : scipy.sparse.csr_matrix, shape (n, n)
        Row ``i`` reads ``j`` where it holds an entry ``(i, j)``.
    coupled_only : bool
        Return None also when no component reads another (the pattern is
        block diagonal).

    Returns
    -------
    list of ndarray or None
        The components' rows in order; None for a single component.
    """
    count, label = connected_components(pattern, directed=True, connection="strong")
    if count == 1:
        return None
    edges = pattern.tocoo()
    reads, read = label[edges.row], label[edges.col]
    pairs = np.unique(np.stack([reads, read])[:, reads != read], axis=1)
    if coupled_only and pairs.shape[1] == 0:
        return None
    waiting = np.bincount(pairs[0], minlength=count)  # components each still waits for
    readers = sp.csr_matrix(
        (np.ones(pairs.shape[1], dtype=bool), (pairs[1], pairs[0])), shape=(count, count)
    )
    members = np.argsort(label, kind="stable")
    starts = np.searchsorted(label[members], np.arange(count + 1))
    order: list[np.ndarray] = []
    ready = list(np.flatnonzero(waiting == 0))
    while ready:
        c = ready.pop()
        order.append(members[starts[c] : starts[c + 1]])
        after = readers.indices[readers.indptr[c] : readers.indptr[c + 1]]
        waiting[after] -= 1
        ready.extend(after[waiting[after] == 0])
    return order


class Elimination:
    r"""The components of a reducible problem solved in order (forward
    substitution by blocks): each solved component's ``z`` is moved into
    the ``q`` of the rows that read it,

    .. math::

        q \leftarrow q + M_{:, S}\, z_S ,

    so that a component's own problem, :meth:`problem`, reads only its
    block of ``M``. Each column of ``M`` is read once over the whole
    elimination (a sparse ``M`` through its columns in CSC form).

    Parameters
    ----------
    problem : LCP
        The whole problem; its ``M`` is read, never changed.
    """

    def __init__(self, problem: LCP) -> None:
        self.whole = problem
        self.q = problem.q.copy()
        op = problem.operator
        self._columns = (
            sp.csc_matrix(op.sparse_block(np.arange(problem.n), np.arange(problem.n)))
            if op.sparse
            else None
        )

    def problem(self, rows: np.ndarray) -> LCP:
        """The LCP of the component ``rows`` once the components it reads
        are :meth:`solved`: ``M(rows, rows)``, the current ``q(rows)``, and
        the rows' equality flags and bounds.

        Parameters
        ----------
        rows : ndarray of int
            The component's rows (from :func:`components`).

        Returns
        -------
        LCP
        """
        p = self.whole
        if self._columns is None:
            block = p.operator.block(rows, rows)
        else:
            block = self._columns[:, rows][rows, :]
            if rows.size <= SMALL_DENSE:
                block = block.toarray()
        return LCP(
            block,
            self.q[rows],
            free=p.free[rows],
            lower=p.lower[rows],
            upper=p.upper[rows],
            name=f"{p.name or 'problem'}: component of {rows.size} rows",
        )

    def solved(self, rows: np.ndarray, z: np.ndarray) -> None:
        """Record the component ``rows`` as solved with values ``z``: the
        rows that read it see them in their ``q`` from now on.

        Parameters
        ----------
        rows : ndarray of int
        z : ndarray, shape (len(rows),)
        """
        if not np.any(z):
            return
        if self._columns is not None:
            self.q += self._columns[:, rows] @ z
        else:
            self.q += self.whole.operator.block(np.arange(self.whole.n), rows) @ z
