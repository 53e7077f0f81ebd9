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
it could change what the blocks after it see. So it is a last resort that
can only turn a failure into a certified success.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..problem import LCP

__all__ = ["DENSE_MAX", "components", "component_problem", "ordered_components"]

#: a dense (or lazy) ``M`` is read for its pattern up to this many rows
DENSE_MAX = 4096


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
    op, n = problem.operator, problem.n
    if op.sparse:
        pattern = sp.csr_matrix(op.sparse_block(np.arange(n), np.arange(n)))
        pattern.eliminate_zeros()
    elif n <= DENSE_MAX:
        pattern = sp.csr_matrix(op.to_dense() != 0)
    else:
        return None
    return ordered_components(pattern)


def ordered_components(pattern: sp.csr_matrix) -> list[np.ndarray] | None:
    """The rows of each strongly connected component of the graph of a
    square pattern, in an order where each reads only itself and the
    components before it.

    Parameters
    ----------
    pattern : scipy.sparse.csr_matrix, shape (n, n)
        Row ``i`` reads ``j`` where it holds an entry ``(i, j)``.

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


def component_problem(problem: LCP, rows: np.ndarray, z: np.ndarray, done: np.ndarray) -> LCP:
    """The LCP of a component once the components before it are solved.

    Parameters
    ----------
    problem : LCP
    rows : ndarray of int
        The component's rows (from :func:`components`).
    z : ndarray, shape (n,)
        The values found so far (read on ``done`` only).
    done : ndarray of int
        The rows of the components solved before.

    Returns
    -------
    LCP
        ``M(rows, rows)``, ``q(rows) + M(rows, done) z(done)``, and the
        rows' equality flags and bounds.
    """
    op = problem.operator
    part = op.sparse_block if op.sparse else op.block
    q = problem.q[rows].copy()
    if done.size:
        q += part(rows, done) @ z[done]
    block = part(rows, rows)
    return LCP(
        block,
        q,
        free=problem.free[rows],
        lower=problem.lower[rows],
        upper=problem.upper[rows],
        name=f"{problem.name or 'problem'}: component of {rows.size} rows",
    )
