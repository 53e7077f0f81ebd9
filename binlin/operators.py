"""How the matrix ``M`` of an LCP is held.

The pivot engine never needs ``M`` as a whole: for an active set ``A`` it asks
for the block ``M[A, A]`` (to factorise) and the columns ``M[:, A]`` (to
evaluate ``w`` on the other zones). An operator hands out exactly those
pieces, so a problem whose ``M`` is Toeplitz, bordered or otherwise
structured never has to be stored as an ``n x n`` array.

Public methods validate their arguments and then call the private ones that a
subclass implements (``_block``, ``_matvec``), in the manner of PyLops.
"""

from __future__ import annotations

import threading
from abc import ABC, abstractmethod
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg.blas import dsymv as _dsymv

from .arrays import real_array, row_indices
from .errors import ParameterError, ProblemError
from .flags import check_flag

__all__ = [
    "AbstractOperator",
    "DenseOperator",
    "SparseOperator",
    "BorderedOperator",
    "as_operator",
    "dottest",
]

#: relative tolerance used to detect symmetry of stored matrices
SYMMETRY_RTOL = 1e-12
#: blocks of fewer entries are gathered in one fancy-indexing pass (cheaper to set up)
_GATHER_SMALL = 4096
#: an operator of at most this many entries takes whole products (cheaper
#: than finding the support of the vector, or gathering a block for some
#: rows' scales: a circuit's few rows, solved at every step of a sweep)
WHOLE_PRODUCT = 4096
#: entries of ``M`` (1 MB) that callers filling a large block or scale read
#: at a time: a block gathered whole goes through temporaries as large as
#: itself in fresh pages, which cost several times a read of the same memory,
#: while pieces of one size are recycled by the allocator
GATHER_PIECE = 1 << 17
#: held while an operator fills its component labels (:meth:`AbstractOperator.components`)
_LABELS_LOCK = threading.RLock()
#: a dense matrix of at most this many entries is read whole for a product
#: with a vector supported on 40 % of the zones (larger ones from 50 %); rows
#: are gathered in pieces of _SLAB entries
_ONE_GATHER = 1 << 21
_SLAB = 1 << 18


def _as_index(idx: Any, n: int, name: str) -> np.ndarray:
    """Return ``idx`` as a 1-D int64 array of indices in ``[0, n)``."""
    if not (type(idx) is np.ndarray and idx.dtype == np.int64 and idx.ndim == 1):
        if isinstance(idx, np.ndarray) and idx.dtype == bool and idx.shape != (n,):
            raise ProblemError(f"{name}: boolean mask must have length {n}, got shape {idx.shape}")
        return row_indices(idx, n, name, what="indices")
    # the engine's own requests: only the range is checked
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        raise ProblemError(f"{name}: indices must lie in [0, {n}), got {idx.min()}..{idx.max()}")
    return idx


def weak_components(
    op: AbstractOperator,
    among: np.ndarray,
    seeds: np.ndarray | None = None,
    labels: np.ndarray | None = None,
) -> np.ndarray:
    """Label, in ``labels`` (an ``n``-vector, ``-1`` where not known yet; a
    new one when None), the components of the graph of ``M`` restricted to
    the rows of the mask ``among`` (``i`` and ``j`` joined where
    ``M_ij != 0`` or ``M_ji != 0``) that hold ``seeds`` (default: all of
    them); rows outside stay ``-1``. Returns ``labels``.

    A sparse ``M`` is labelled at once by scipy's graph components
    (``O(nnz)``). Otherwise each component is found by breadth-first search
    from a seed without a label, reading the rows (and columns, for a
    non-symmetric ``M``) of its frontier towards the rows without a label:
    one row for a dense ``M`` without zeros, at most all of ``M`` once."""
    if labels is None:
        labels = np.full(op.n, -1, dtype=np.int64)
    todo = among & (labels < 0)
    seeds = np.flatnonzero(among) if seeds is None else seeds
    if op.sparse and todo[seeds].any():
        from scipy.sparse.csgraph import connected_components

        B = np.flatnonzero(todo)
        graph = op.sparse_block(B, B) != 0
        labels[B] = labels.max() + 1 + connected_components(graph, connection="weak")[1]
        return labels
    for seed in seeds:
        if labels[seed] >= 0:
            continue
        label = int(labels.max()) + 1
        labels[seed] = label
        frontier = np.array([seed])
        while frontier.size:
            # only towards rows without a label: a dense M is done after one
            # row, and each later row reads fewer entries
            rest = np.flatnonzero(among & (labels < 0))
            if rest.size == 0:
                break
            near = np.zeros(rest.size, dtype=bool)
            step = max(1, GATHER_PIECE // rest.size)
            for i in range(0, frontier.size, step):
                f = frontier[i : i + step]
                near |= (op.block(f, rest) != 0).any(axis=0)
                if not op.symmetric:
                    near |= (op.block(rest, f) != 0).any(axis=1)
            frontier = rest[near]
            labels[frontier] = label
    return labels


class AbstractOperator(ABC):
    """A square matrix ``M`` that hands out blocks and products on demand.

    Subclasses implement :meth:`_block` (a dense sub-matrix for given rows
    and columns) and may override :meth:`_matvec`, :meth:`_fast_matvec`,
    :meth:`_abs_matvec`, :meth:`_diagonal`, :meth:`_column_abs_max` and
    :meth:`_to_dense` where they can do better than the generic versions.
    An operator whose ``M`` is sparse sets :attr:`sparse` and overrides
    :meth:`_sparse_block` (a scipy sparse block), so that the engine
    factorises its large active blocks as sparse matrices.

    Attributes
    ----------
    shape : tuple of int
        ``(n, n)``.
    symmetric : bool
        Whether ``M == M.T`` (declared by lazy operators, detected for stored
        ones). Symmetric operators let the engine use Cholesky / LDL' and the
        QP cross-checks.
    """

    shape: tuple[int, int]
    symmetric: bool
    #: whether ``M`` is held sparse: the engine then factorises large active
    #: blocks as sparse matrices (:mod:`binlin.engine.sparse`) and computes
    #: row scales by one sparse product instead of dense blocks
    sparse: bool = False
    #: whether every entry of ``M`` was checked finite when the operator was
    #: built (a stored matrix, a Toeplitz kernel): entries a lazy operator
    #: computes are checked as its blocks, columns and diagonal come back
    entries_checked: bool = False

    @property
    def n(self) -> int:
        """Number of rows (and columns)."""
        return self.shape[0]

    # -- public, validating -------------------------------------------------
    def _returned(
        self, out: Any, shape: tuple[int, ...], method: str, entries: bool = False
    ) -> np.ndarray:
        """``out``, what ``method`` of a subclass returned, as float64 if it
        is a real array of ``shape``: a lazy operator's wrong block (the
        transpose, a column short, complex values) is named here instead of
        failing far away, or being reshaped into scrambled entries. With
        ``entries`` (a block, columns, the diagonal: entries of ``M``
        itself, not products), they must be finite too unless the operator
        checked them all when built (:attr:`entries_checked`): a NaN that
        only ever meets a zero of ``z`` would otherwise pass the
        certificate, whose products skip the zeros."""
        arr = np.asarray(out)
        if arr.dtype.kind not in "fiub" or arr.shape != shape:
            got = f"shape {arr.shape}, dtype {arr.dtype}" if arr.ndim else repr(out)
            raise ProblemError(
                f"{type(self).__name__}.{method}: returned {got}, expected a real array "
                f"of shape {shape}"
            )
        arr = arr.astype(np.float64, copy=False)
        if entries:
            self._finite_entries(arr, method)
        return arr

    def _finite_entries(self, values: np.ndarray, method: str) -> None:
        """Raise ProblemError naming ``method`` if ``values``, entries of
        ``M`` it returned, are not all finite (unless :attr:`entries_checked`)."""
        if not self.entries_checked and not np.all(np.isfinite(values)):
            raise ProblemError(
                f"{type(self).__name__}.{method}: returned NaN or infinite entries; every "
                "entry of M must be finite"
            )

    def block(self, rows: Any, cols: Any) -> np.ndarray:
        """Dense ``M[rows][:, cols]`` as a float64 array.

        Parameters
        ----------
        rows : sequence of int or bool mask of length n
            Row indices.
        cols : sequence of int or bool mask of length n
            Column indices.

        Returns
        -------
        ndarray, shape (len(rows), len(cols))

        Raises
        ------
        ProblemError
            For bad indices, or if the subclass's ``_block`` returns anything
            but a real array of shape ``(len(rows), len(cols))``, or
            non-finite entries (unless :attr:`entries_checked`).
        """
        r = _as_index(rows, self.n, "rows")
        c = _as_index(cols, self.n, "cols")
        return self._returned(self._block(r, c), (r.size, c.size), "_block", entries=True)

    def sparse_block(self, rows: Any, cols: Any) -> sp.csc_matrix:
        """``M[rows][:, cols]`` as a scipy CSC matrix (for an operator that
        is not :attr:`sparse`, its dense block converted).

        Parameters
        ----------
        rows : sequence of int or bool mask of length n
            Row indices.
        cols : sequence of int or bool mask of length n
            Column indices.

        Returns
        -------
        scipy.sparse.csc_matrix, shape (len(rows), len(cols))

        Raises
        ------
        ProblemError
            For bad indices, or if the subclass's ``_sparse_block`` returns
            anything but a real matrix of that shape, or non-finite entries
            (unless :attr:`entries_checked`).
        """
        r = _as_index(rows, self.n, "rows")
        c = _as_index(cols, self.n, "cols")
        raw = self._sparse_block(r, c)
        if not sp.issparse(raw):
            raw = self._returned(raw, (r.size, c.size), "_sparse_block", entries=True)
        elif raw.shape != (r.size, c.size) or raw.dtype.kind not in "fiub":
            raise ProblemError(
                f"{type(self).__name__}._sparse_block: returned shape {raw.shape}, dtype "
                f"{raw.dtype}, expected a real matrix of shape {(r.size, c.size)}"
            )
        else:
            self._finite_entries(raw.data, "_sparse_block")
        return sp.csc_matrix(raw, dtype=np.float64)

    def columns(self, cols: Any) -> np.ndarray:
        """Dense ``M[:, cols]``: the columns the kernel needs for ``w``.

        Parameters
        ----------
        cols : sequence of int or bool mask of length n
            Column indices.

        Returns
        -------
        ndarray, shape (n, len(cols))
        """
        c = _as_index(cols, self.n, "cols")
        return self._returned(self._columns(c), (self.n, c.size), "_columns", entries=True)

    def matvec(self, x: Any) -> np.ndarray:
        """``M @ x`` for a vector of length ``n``.

        Parameters
        ----------
        x : array_like, shape (n,)
            A real vector.

        Returns
        -------
        ndarray, shape (n,)

        Raises
        ------
        ProblemError
            If ``x`` is not a real vector of length ``n``.
        """
        return self._returned(self._matvec(self._vector(x)), (self.n,), "_matvec")

    def fast_matvec(self, x: Any) -> np.ndarray:
        """``M @ x`` by the cheapest route, for estimates that only steer the
        iteration (the paper's first estimate, ``W 1``): a symmetric dense
        ``M`` uses one triangle (half the memory traffic), whose rounding
        differs from :meth:`matvec`'s. binlin never uses it for ``w``, a
        residual or a certificate: with it there, the final refinement of
        the SPD benchmark family at n = 5000, 90 % ended 5 times less
        accurate (2.1e-11 against 4.0e-12).

        Parameters
        ----------
        x : array_like, shape (n,)
            A real vector.

        Returns
        -------
        ndarray, shape (n,)
        """
        return self._returned(self._fast_matvec(self._vector(x)), (self.n,), "_fast_matvec")

    def abs_matvec(self, x: Any) -> np.ndarray:
        """``|M| @ |x|`` (entrywise absolute values): the scale of the terms
        that make up each row of ``M x``, on which binlin measures residuals
        (componentwise, so rows in different units are each judged on their
        own scale).

        Parameters
        ----------
        x : array_like, shape (n,)
            A real vector (its absolute values are taken).

        Returns
        -------
        ndarray, shape (n,)
        """
        return self._returned(self._abs_matvec(np.abs(self._vector(x))), (self.n,), "_abs_matvec")

    def _vector(self, x: Any) -> np.ndarray:
        """``x`` as a float64 vector of length ``n`` (the products' argument)."""
        if not (type(x) is np.ndarray and x.dtype == np.float64):  # the engine's own: as they are
            x = real_array(x, "x", "a vector of floats", copy=False)
        if x.shape != (self.n,):
            raise ProblemError(f"x: expected a vector of length {self.n}, got shape {x.shape}")
        return x

    def diagonal(self) -> np.ndarray:
        """The diagonal of ``M``, as a new array. Computed once per operator
        (operators are not modified after construction): the first estimate,
        the policy's violation sizes and the factor all ask for it, and the
        generic :meth:`_diagonal` costs ``n`` block requests."""
        value = self.__dict__.get("_diagonal_value")
        if value is None:
            value = self.__dict__["_diagonal_value"] = self._returned(
                self._diagonal(), (self.n,), "_diagonal", entries=True
            )
        return value.copy()

    def unchanged(self) -> None:
        """Raise :class:`~binlin.ProblemError` if a stored matrix that the
        operator holds by reference was changed in place since it was built.

        The operator keeps values computed from ``M`` (its diagonal, norm,
        column maxima, components, ``|M|``), on which the certificate's
        scales rest: a matrix edited in place under them once gave a
        certified wrong answer. A stored operator compares its diagonal and
        a fixed spread of entries with what it saw when built (``O(n)``);
        an operator whose entries are computed (a lazy one) has nothing to
        check. :func:`binlin.solve` and the certificate call it.

        Raises
        ------
        ProblemError
            If the matrix changed.
        """
        return  # computed entries: nothing held that could change

    def to_dense(self) -> np.ndarray:
        """The full ``n x n`` array. Lazy operators build it only when asked."""
        return self._returned(self._to_dense(), (self.n, self.n), "_to_dense", entries=True)

    def norm_inf(self) -> float:
        """An estimate (exact for stored matrices) of ``max_i sum_j |M_ij|``;
        used only to put residuals on the problem's own scale. Computed once
        per operator (operators are not modified after construction): the
        engine asks for it at every iteration."""
        value = self.__dict__.get("_norm_inf_value")
        if value is None:
            value = self.__dict__["_norm_inf_value"] = float(self._norm_inf())
        return value

    def column_sum(self, cols: Any) -> np.ndarray:
        """``M 1_cols``, the sum of the columns ``cols`` (the deformation
        under a unit load on each of them: the paper's first estimate), by
        :meth:`fast_matvec`. The last one asked for is kept (operators are
        not modified after construction), so repeated solves with one
        operator and new ``q`` pay for it once; a stored matrix has the sum
        of all its columns from its construction (:class:`DenseOperator`).

        Parameters
        ----------
        cols : sequence of int or bool mask of length n
            The columns summed (a repeated index counts once).

        Returns
        -------
        ndarray, shape (n,)
            A copy: changing it does not change the kept sum.
        """
        c = _as_index(cols, self.n, "cols")
        if c.size > 1 and not np.all(c[1:] > c[:-1]):  # np.unique costs 0.3 ms at n = 2000
            c = np.unique(c)
        key = c.tobytes()
        kept = self.__dict__.get("_column_sum_kept")
        if kept is None or kept[0] != key:
            kept = self.__dict__["_column_sum_kept"] = (key, self._column_sum(c))
        return kept[1].copy()

    def _column_sum(self, cols: np.ndarray) -> np.ndarray:
        """``M 1_cols`` for sorted, distinct ``cols``; by default one
        :meth:`fast_matvec`."""
        ones = np.zeros(self.n)
        ones[cols] = 1.0
        return self.fast_matvec(ones)

    def known_norm_inf(self) -> float | None:
        """:meth:`norm_inf` if it was computed already, else None (no work)."""
        return self.__dict__.get("_norm_inf_value")

    def column_abs_max(self, cols: Any) -> np.ndarray:
        """``max_i |M_ij|`` for every column ``j`` of ``cols``.

        With ``S`` the support of ``z``, ``sum_j c_j |z_j|`` over ``S``
        bounds every row's scale ``(|M||z|)_i`` from above at the cost of
        ``|S|`` numbers, where the exact scales cost ``|S|`` entries per
        row (:func:`binlin.engine.driver.mis_specified`). Each column is
        read once per operator and kept (operators are not modified after
        construction): a growing support pays only for its new columns.

        Parameters
        ----------
        cols : sequence of int or bool mask of length n
            Column indices.

        Returns
        -------
        ndarray, shape (len(cols),)
        """
        c = _as_index(cols, self.n, "cols")
        known = self.__dict__.get("_colmax")
        if known is None:
            known = self.__dict__["_colmax"] = np.full(self.n, np.nan)
        todo = c[np.isnan(known[c])]
        if todo.size:
            todo = np.unique(todo)
            known[todo] = np.asarray(self._column_abs_max(todo), dtype=np.float64)
        return known[c]

    def components(self, rows: Any) -> np.ndarray:
        """The label of the connected component of each of ``rows`` in the
        graph of ``M`` (``i`` and ``j`` joined where ``M_ij != 0`` or
        ``M_ji != 0``); labels are kept by the operator, and rows of one
        component share a label.

        The certificate and the pivoting judge a variable on the scale of
        its own component: rounding in a solve is carried along the graph,
        never across components, so a subsystem of size 1 beside a
        decoupled one of ``1e30`` keeps its own tolerances. Found by
        :func:`weak_components` for the rows without a label yet.

        Parameters
        ----------
        rows : sequence of int or bool mask of length n
            Row indices.

        Returns
        -------
        ndarray of int64, shape (len(rows),)
        """
        r = _as_index(rows, self.n, "rows")
        # labels are filled in place as rows are asked for: one filling at a
        # time, so that solves of problems sharing this operator in several
        # threads never read a half-labelled component
        with _LABELS_LOCK:
            labels = self.__dict__.get("_components")
            if labels is None:
                labels = self.__dict__["_components"] = np.full(self.n, -1, dtype=np.int64)
            weak_components(self, np.ones(self.n, dtype=bool), r, labels)
            return labels[r]

    def connected(self) -> bool:
        """Whether the graph of ``M`` is known to be connected (one
        component): False until :meth:`components` has found it so."""
        known = self.__dict__.get("_connected")
        if known is None:
            labels = self.__dict__.get("_components")
            if labels is None or labels.min() < 0:
                return False  # not known yet: labels may still come
            known = self.__dict__["_connected"] = bool(labels.max() == 0)
        return known

    def component_max(self, values: np.ndarray, rows: Any) -> np.ndarray:
        """For each of ``rows``, the largest of ``values`` over the rows of
        its connected component (:meth:`components`).

        Parameters
        ----------
        values : array_like, shape (n,) or (k, n)
            One value per row (``k`` sets of them at once).
        rows : sequence of int or bool mask of length n
            Row indices.

        Returns
        -------
        ndarray, shape (len(rows),) or (k, len(rows))

        Raises
        ------
        ProblemError
            For ``values`` that are not real numbers of shape ``(n,)`` or
            ``(k, n)``, or bad ``rows`` (as :meth:`components` raises).
        """
        own = self.components(rows)
        labels = self.__dict__["_components"]
        values = real_array(values, "values", "one real value per row", copy=False)
        if values.ndim not in (1, 2) or values.shape[-1] != self.n:
            raise ProblemError(
                f"values: expected shape ({self.n},) or (k, {self.n}): one value per row, "
                f"got shape {values.shape}"
            )
        if own.size == 0:  # no component to look up (none may be labelled yet)
            return np.empty((*values.shape[:-1], 0))
        if self.connected():  # the usual case: one component
            top = values.max(axis=-1)
            return np.repeat(top[..., None], own.size, axis=-1)
        known = labels >= 0
        largest = np.full((*values.shape[:-1], int(labels.max()) + 1), -np.inf)
        rows_of = largest.reshape(-1, largest.shape[-1])  # views: filled in place
        for row, val in zip(rows_of, values.reshape(-1, self.n), strict=True):
            np.maximum.at(row, labels[known], val[known])
        return largest[..., own]

    def column_abs_max_cost(self, cols: Any) -> float:
        """Entries of ``M`` that :meth:`column_abs_max` would read for
        ``cols`` now (``n`` per column not yet known, unless an operator
        knows better).

        Parameters
        ----------
        cols : sequence of int or bool mask of length n
            Column indices.

        Returns
        -------
        float
        """
        known = self.__dict__.get("_colmax")
        c = _as_index(cols, self.n, "cols")
        todo = c.size if known is None else int(np.count_nonzero(np.isnan(known[c])))
        return float(self._column_abs_max_cost(todo))

    def norm_inf_cost(self) -> float:
        """The work of :meth:`norm_inf`, in entries of ``M`` read (``n^2``
        unless an operator knows better): the engine computes it only when
        exact scales would have cost as much (see
        :func:`binlin.engine.driver.mis_specified`)."""
        return float(self.n) ** 2

    # -- private, to implement ---------------------------------------------
    @abstractmethod
    def _block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Dense block for validated index arrays."""

    def _sparse_block(self, rows: np.ndarray, cols: np.ndarray) -> Any:
        """A block as a dense or sparse matrix (default: :meth:`_block`)."""
        return self._block(rows, cols)

    def _columns(self, cols: np.ndarray) -> np.ndarray:
        return self.block(np.arange(self.n), cols)

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        nz = np.flatnonzero(x)
        if nz.size == 0:
            return np.zeros(self.n)
        return self._columns(nz) @ x[nz]

    def _column_abs_max(self, cols: np.ndarray) -> np.ndarray:
        step = max(1, GATHER_PIECE // max(self.n, 1))
        return np.concatenate(
            [np.abs(self._columns(cols[i : i + step])).max(axis=0, initial=0.0)
             for i in range(0, cols.size, step)]
        )  # fmt: skip

    def _column_abs_max_cost(self, todo: int) -> float:
        return float(self.n) * todo

    def _fast_matvec(self, x: np.ndarray) -> np.ndarray:
        return self._matvec(x)

    def _abs_matvec(self, x: np.ndarray) -> np.ndarray:
        # columns of the support in slabs, so memory stays bounded for lazy operators
        nz = np.flatnonzero(x)
        out = np.zeros(self.n)
        step = max(1, (1 << 22) // max(self.n, 1))
        for i in range(0, nz.size, step):
            cols = nz[i : i + step]
            out += np.abs(self._columns(cols)) @ x[cols]
        return out

    def _diagonal(self) -> np.ndarray:
        return np.array([self.block(np.array([i]), np.array([i]))[0, 0] for i in range(self.n)])

    def _to_dense(self) -> np.ndarray:
        idx = np.arange(self.n)
        return self.block(idx, idx)

    def _norm_inf(self) -> float:
        # the row sums of |M| by one product with the columns in slabs: a
        # lazy operator's memory stays bounded (its to_dense would not)
        return float(self.abs_matvec(np.ones(self.n)).max(initial=0.0))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n}, symmetric={self.symmetric})"


def _check_square(shape: tuple[int, ...]) -> None:
    if len(shape) == 0:
        raise ProblemError("M: must be a square two-dimensional matrix, got a single value")
    if len(shape) != 2 or shape[0] != shape[1]:
        raise ProblemError(f"M: must be a square two-dimensional matrix, got shape {shape}")


def _not_symmetric(where: str = "") -> ProblemError:
    return ProblemError(
        f"symmetric: declared True but M is not symmetric{where}; pass symmetric=None to "
        "have it detected, or symmetrise M"
    )


def _is_symmetric(M: np.ndarray) -> bool:
    scale = np.abs(M).max(initial=0.0)
    with np.errstate(over="ignore"):  # entries of 1e308 of opposite signs: inf, not symmetric
        return bool(np.all(np.abs(M - M.T) <= SYMMETRY_RTOL * max(scale, 1e-300)))


def asymmetric_entry(op: AbstractOperator, rows: Any) -> tuple[int, int] | None:
    """An entry ``(i, j)`` of ``M`` in the block ``M[rows, rows]`` of ``op``
    that differs from ``(j, i)`` by more than ``SYMMETRY_RTOL`` of the
    block's largest entry (the one differing most), or None.

    The factorisations of a symmetric ``M`` read one triangle of a block
    (Cholesky), so a false declaration of an operator whose entries are not
    all read (a lazy one) makes a solve on such a block fail its
    certificate: a solve that does asks this of its final active block to
    name the cause. A dense block is read in pieces of rows.
    """
    r = _as_index(rows, op.n, "rows")
    if r.size == 0:
        return None
    if op.sparse:
        B = sp.csc_matrix(op.sparse_block(r, r))
        D = sp.coo_matrix(abs(B - B.T))
        if D.nnz == 0:
            return None
        k = int(np.argmax(D.data))
        scale, worst, at = float(abs(B).max()), float(D.data[k]), (D.row[k], D.col[k])
    else:
        scale, worst, at = 0.0, -1.0, (0, 0)
        step = max(1, GATHER_PIECE // r.size)
        for start in range(0, r.size, step):
            piece = np.arange(start, min(start + step, r.size))
            a, b = op.block(r[piece], r), op.block(r, r[piece]).T
            with np.errstate(over="ignore", invalid="ignore"):
                d = np.abs(a - b)
            k = int(np.argmax(d))
            scale = max(scale, float(np.abs(a).max()))
            if d.flat[k] > worst:
                worst, at = float(d.flat[k]), (piece[k // r.size], k % r.size)
    i, j = at
    return (int(r[i]), int(r[j])) if worst > SYMMETRY_RTOL * max(scale, 1e-300) else None


#: a matrix declared symmetric is checked whole up to this many entries,
#: beyond on ``_SYMMETRY_SAMPLES`` entries spread over it: the whole check
#: reads all of ``M``, which a solve on a narrow active set never does (at
#: n = 1000 it would cost more than such a solve), and a matrix that is not
#: symmetric by construction differs from its transpose almost everywhere
_SYMMETRY_WHOLE = 1 << 16
_SYMMETRY_SAMPLES = 256
#: ... and then, for a large matrix, in blocks of this many rows, each the
#: first time a product reads it for its columns (:class:`DenseOperator`)
_SYMMETRY_ROWS = 64


def _spread(n: int, count: int = _SYMMETRY_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """A fixed spread of ``count`` positions ``(i, j)`` of an ``n x n``
    matrix (Knuth's multiplicative hashing of 0, 1, ...): the same matrix
    size always gets the same positions."""
    k = np.arange(count if n else 0, dtype=np.uint64) * np.uint64(2654435761)
    i = (k % np.uint64(max(n, 1))).astype(np.intp)
    j = ((k >> np.uint64(16)) % np.uint64(max(n, 1))).astype(np.intp)
    return i, j


def _changed_in_place() -> ProblemError:
    return ProblemError(
        "M: the matrix was changed in place after the problem was built; binlin keeps "
        "values computed from it (its diagonal, scales, components), so build a new LCP "
        "(or operator) from the changed matrix"
    )


def _seen(diagonal: np.ndarray, spread: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """What :meth:`AbstractOperator.unchanged` compares: copies of the
    diagonal and of a spread of entries of a stored matrix, when built."""
    return np.array(diagonal), np.array(spread)


def _check_seen(seen: tuple[np.ndarray, np.ndarray], diagonal: Any, spread: Any) -> None:
    if not (np.array_equal(seen[0], diagonal) and np.array_equal(seen[1], spread)):
        raise _changed_in_place()


def _check_declared_symmetry(M: np.ndarray) -> None:
    """Raise ProblemError if ``M``, declared symmetric, is not: exactly for
    a small matrix, on a fixed spread of its entries for a large one (a
    matrix that differs from its transpose in a few entries can then pass;
    ``symmetric=None`` checks every entry)."""
    n = M.shape[0]
    if M.size <= _SYMMETRY_WHOLE:
        bad = not _is_symmetric(M)
    else:
        i, j = _spread(n)  # the same matrix always gets the same verdict
        a, b = M[i, j], M[j, i]
        scale = max(float(np.abs(a).max()), 1e-300)
        with np.errstate(over="ignore"):
            bad = bool(np.any(np.abs(a - b) > SYMMETRY_RTOL * scale))
    if bad:
        raise _not_symmetric()


class DenseOperator(AbstractOperator):
    """A stored dense matrix.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Finite real entries. A C-contiguous float64 array is held by
        reference, not copied (see :class:`~binlin.LCP`).
    symmetric : bool, optional
        None (default) detects it, to a relative ``SYMMETRY_RTOL = 1e-12``
        of the largest entry. True is checked: on every entry up to
        ``2**16`` of them, beyond that on a fixed spread of 256 entries
        (reading all of a large ``M`` would cost more than a solve that
        touches a narrow active set), and then each block of 64 rows against
        its columns the first time a product reads one of its rows for a
        column (the products of a symmetric ``M`` read rows, contiguous in
        memory). False is taken as given.

    Raises
    ------
    ProblemError
        For ``M`` not square, not real or not finite, or declared symmetric
        and found not to be: when built, or for a large ``M`` by the first
        product (during a solve) that reads a row differing from its
        column, which a false declaration would otherwise have turned into
        a product with ``M'``.
    """

    entries_checked = True  # finite, checked when built

    def __init__(self, M: np.ndarray, symmetric: bool | None = None) -> None:
        symmetric = check_flag(symmetric, "symmetric", "detect", ProblemError)
        arr = real_array(M, "M", "a matrix of floats", copy=False)
        _check_square(arr.shape)  # before ascontiguousarray, which makes a number 1-d
        self.M = np.ascontiguousarray(arr)
        # the finiteness check is a pass over every entry; summing the rows
        # in that pass costs no more (a NaN or an infinity makes its row's
        # sum non-finite) and gives M 1, the paper's first estimate, which
        # would otherwise read all of M again inside the solve
        with np.errstate(over="ignore", invalid="ignore"):
            sums = self.M.sum(axis=1)
        if np.all(np.isfinite(sums)):
            self.__dict__["_column_sum_kept"] = (np.arange(self.M.shape[0]).tobytes(), sums)
        elif not np.all(np.isfinite(self.M)):  # else finite entries whose sum overflows
            raise ProblemError("M: contains NaN or infinite entries; every entry must be finite")
        self.shape = self.M.shape  # type: ignore[assignment]
        declared = symmetric is True
        if symmetric is None:
            symmetric = _is_symmetric(self.M)
        elif symmetric:
            _check_declared_symmetry(self.M)
        self.symmetric = bool(symmetric)
        # the row blocks a declaration checked on a spread of entries leaves
        # unchecked: the products' symmetric routes read rows of M as its
        # columns, so a false declaration would make M @ x, and with it the
        # certificate, M' @ x (a false success); each block is checked the
        # first time a route reads one of its rows (_rows_as_columns)
        sampled = declared and self.M.size > _SYMMETRY_WHOLE
        self._unchecked: np.ndarray | None = (
            np.ones(-(-self.n // _SYMMETRY_ROWS), dtype=bool) if sampled else None
        )
        self._spread_at = _spread(self.n)
        self._seen = _seen(np.diagonal(self.M), self.M[self._spread_at])

    def unchanged(self) -> None:
        _check_seen(self._seen, np.diagonal(self.M), self.M[self._spread_at])

    def _rows_as_columns(self, rows: np.ndarray) -> None:
        """Raise ProblemError if a row in ``rows`` that a sampled declaration
        left unchecked differs from its column. Rows are checked in aligned
        blocks of ``_SYMMETRY_ROWS``: the block's columns are then a strided
        view whose rows are contiguous runs (gathering scattered columns
        costs a cache miss per entry, which made solves 30-60 % slower)."""
        if self._unchecked is None:
            return
        blocks = rows // _SYMMETRY_ROWS
        todo = blocks[self._unchecked[blocks]]  # no sort once the rows are checked
        for b in np.unique(todo) if todo.size else todo:
            lo, hi = b * _SYMMETRY_ROWS, min(self.n, (b + 1) * _SYMMETRY_ROWS)
            a, c = self.M[lo:hi], self.M[:, lo:hi].T
            scale = max(float(np.abs(a).max()), float(np.abs(c).max()), 1e-300)
            with np.errstate(over="ignore"):
                bad = np.flatnonzero(np.any(np.abs(a - c) > SYMMETRY_RTOL * scale, axis=1))
            if bad.size:
                raise _not_symmetric(f" (row {lo + bad[0]} differs from column {lo + bad[0]})")
            self._unchecked[b] = False
        if not self._unchecked.any():
            self._unchecked = None

    def _block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        if rows.size * cols.size < _GATHER_SMALL:
            return self.M[rows[:, None], cols]
        # whole rows of the smaller index set first (contiguous copies), then
        # the other set from those: on a large matrix, where every entry of
        # one fancy-indexing gather is a cache miss, 3 to 5 times faster (n = 5000).
        # A symmetric M can give either set as rows, M[r, c] = M[c, r]'
        if self.symmetric and cols.size < rows.size:
            return np.ascontiguousarray(np.take(np.take(self.M, cols, axis=0), rows, axis=1).T)
        if not self.symmetric and 8 * cols.size < self.n:
            return self.M[rows[:, None], cols]  # whole rows would read far more than the block
        return np.take(np.take(self.M, rows, axis=0), cols, axis=1)

    def _columns(self, cols: np.ndarray) -> np.ndarray:
        return self.M[:, cols]

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        if self.M.size <= WHOLE_PRODUCT:
            return self.M @ x
        # only the part of M that meets the support of x is read (an active
        # set of a few contiguous runs, as a contact band is, costs k n)
        nz = np.flatnonzero(x)
        if nz.size == 0:
            return np.zeros(self.n)
        if self.symmetric:
            self._rows_as_columns(nz)
        cut = np.flatnonzero(np.diff(nz) != 1)
        if cut.size < 16 and nz.size < self.n:
            starts = np.concatenate((nz[:1], nz[cut + 1]))
            ends = np.concatenate((nz[cut] + 1, nz[-1:] + 1))
            if self.symmetric:  # M x = M' x: slices of whole rows, no copies
                runs = [x[a:b] @ self.M[a:b] for a, b in zip(starts, ends, strict=True)]
            else:
                runs = [self.M[:, a:b] @ x[a:b] for a, b in zip(starts, ends, strict=True)]
            return np.sum(runs, axis=0) if len(runs) > 1 else runs[0]
        if self.symmetric and 10 * nz.size < (4 if self.n**2 <= _ONE_GATHER else 5) * self.n:
            # M x = x' M from the rows of the support (gathering rows is
            # contiguous, columns strided): |supp x| n entries read once,
            # where the full product reads n^2; the full product is cheaper
            # (M not in cache: measured between factor updates) from 40 % of
            # the rows for n^2 <= _ONE_GATHER, from 50 % for larger M
            out = np.zeros(self.n)
            for rows, slab in self._row_slabs(nz):
                out += x[rows] @ slab
            return out
        if 64 * nz.size < self.n:
            return self.M[:, nz] @ x[nz]
        return self.M @ x

    def _fast_matvec(self, x: np.ndarray) -> np.ndarray:
        if not self.symmetric or 10 * np.count_nonzero(x) < 3 * self.n:
            return self._matvec(x)
        # one triangle: half the memory traffic of the full product (with M
        # out of cache, 4.6 against 9.0 ms at n = 5000); M' is Fortran-ordered,
        # no copy, and its lower triangle is M's upper
        return _dsymv(1.0, self.M.T, x, lower=1)

    def _row_slabs(self, rows: np.ndarray):
        """Yield ``(rows, M[rows])`` in pieces of about ``_SLAB`` entries, as
        new arrays the caller may overwrite: pieces of one size, which the
        allocator recycles, where one gather of all the rows writes fresh
        pages (on this machine twice the time of the product at n = 5000,
        and ``np.take(..., out=)`` into one buffer is slower still)."""
        step = max(1, _SLAB // self.n)
        for i in range(0, rows.size, step):
            r = rows[i : i + step]
            yield r, self.M[r]

    def _abs_rows(self, rows: np.ndarray, step: int):
        """Yield ``(r, |M[r]|)`` for sorted, distinct ``rows`` in pieces of
        ``step`` rows: a run of rows is read in place into one buffer that
        stays in cache (the caller reads each piece before the next), other
        pieces are gathered and made absolute where they were gathered
        (pieces of one size, which the allocator recycles)."""
        buf = np.empty((min(step, rows.size), self.n))
        for i in range(0, rows.size, step):
            r = rows[i : i + step]
            if r[-1] - r[0] == r.size - 1:
                yield r, np.abs(self.M[r[0] : r[-1] + 1], out=buf[: r.size])
            else:
                piece = self.M[r]
                yield r, np.abs(piece, out=piece)

    def _abs_matvec(self, x: np.ndarray) -> np.ndarray:
        if self.M.size <= WHOLE_PRODUCT:
            return np.abs(self.M) @ x  # x is |x| already (abs_matvec)
        if not self.symmetric:
            if 8 * np.count_nonzero(x) < self.n:
                return super()._abs_matvec(x)  # the support's columns
            # whole rows, contiguous in C order, made absolute in one buffer
            # that stays in cache: a gather of columns strided by a row reads
            # a cache line for each entry, the whole of M once there are more
            # of them than one in eight (at n = 5000, 30 %: 51 against 12 ms)
            return np.concatenate(
                [a @ x for _, a in self._abs_rows(np.arange(self.n), max(1, _SLAB // self.n))]
            )
        # |M| |x| = |x|' |M| from the rows of the support (contiguous in C
        # order, where columns are strided)
        nz = np.flatnonzero(x)
        self._rows_as_columns(nz)
        out = np.zeros(self.n)
        for r, a in self._abs_rows(nz, max(1, _SLAB // self.n)):
            out += x[r] @ a
        return out

    def _column_abs_max(self, cols: np.ndarray) -> np.ndarray:
        if not self.symmetric:
            return super()._column_abs_max(cols)
        # columns of a symmetric M are its rows, contiguous in C order: M is
        # read once (column_abs_max passes sorted, distinct columns)
        self._rows_as_columns(cols)
        out, i = np.empty(cols.size), 0
        for r, a in self._abs_rows(cols, max(1, GATHER_PIECE // max(self.n, 1))):
            out[i : i + r.size] = a.max(axis=1)
            i += r.size
        return out

    def _diagonal(self) -> np.ndarray:
        return np.diag(self.M).copy()

    def _to_dense(self) -> np.ndarray:
        return self.M.copy()

    def _norm_inf(self) -> float:
        # in slabs of rows: one pass over M without an n x n temporary
        step = max(1, (1 << 20) // max(self.n, 1))
        sums = [
            np.abs(self.M[i : i + step]).sum(axis=1).max(initial=0.0)
            for i in range(0, self.n, step)
        ]
        return float(max(sums, default=0.0))


def _check_structure(M: Any, name: str = "M") -> None:
    """Raise ProblemError if the index arrays of the sparse ``M`` are not
    consistent with its shape or its dtype is not a number one: scipy reads
    the arrays unchecked, and an index out of range then crashes the
    process or reads another entry; it converts number dtypes only."""
    if M.dtype.kind not in "biufc":
        real_array(np.empty(0, M.dtype), name, "a matrix of floats")  # text...: named so
        raise ProblemError(
            f"{name}: a scipy sparse matrix of dtype {M.dtype}; its entries must be numbers "
            "(a float64 matrix)"
        )
    try:
        if M.format in ("csr", "csc", "bsr"):
            M.check_format(full_check=True)
        elif M.format == "coo":
            rows, cols = M.coords if hasattr(M, "coords") else (M.row, M.col)
            for axis, idx, size in (("row", rows, M.shape[0]), ("column", cols, M.shape[1])):
                if idx.size and (idx.min() < 0 or idx.max() >= size):
                    raise ValueError(f"{axis} index out of range for shape {M.shape}")
    except ValueError as exc:
        raise ProblemError(
            f"{name}: the sparse matrix's index arrays are inconsistent ({exc})"
        ) from None


class SparseOperator(AbstractOperator):
    """A scipy sparse matrix, held in CSC form (column access is what the
    engine uses most).

    Parameters
    ----------
    M : scipy sparse matrix, shape (n, n)
        Finite real stored entries, its index arrays checked first (scipy
        reads them unchecked); held as float64 CSC, which shares the arrays
        of a float64 CSC ``M`` (as a dense ``M`` is held by reference).
    symmetric : bool, optional
        None (default) detects it and True is checked, both on every stored
        entry (``O(nnz)``), to a relative ``SYMMETRY_RTOL = 1e-12`` of the
        largest; False is taken as given.

    Raises
    ------
    ProblemError
        For ``M`` not sparse, not square, of a dtype that is not a number
        one (object, text), with inconsistent index arrays or non-finite
        entries, or declared symmetric and found not to be.
    """

    sparse = True

    entries_checked = True  # finite, checked when built

    def __init__(self, M: Any, symmetric: bool | None = None) -> None:
        symmetric = check_flag(symmetric, "symmetric", "detect", ProblemError)
        if not sp.issparse(M):
            raise ProblemError(
                f"M: SparseOperator takes a scipy sparse matrix, got {type(M).__name__}"
            )
        _check_square(M.shape)
        _check_structure(M)
        M = sp.csc_matrix(M)
        if not M.has_canonical_format:
            # scipy sorts indices and sums duplicates in place, on arrays a
            # CSC input shares with the caller's matrix (the caller's data
            # and indices then disagreed, or another matrix built on them
            # changed): done on binlin's own copy
            M = M.copy()
            M.sum_duplicates()
        data = real_array(M.data, "M", "a matrix of floats", copy=False)
        if not np.all(np.isfinite(data)):
            raise ProblemError("M: contains NaN or infinite entries; every entry must be finite")
        M.data = data
        self.M = M.astype(np.float64, copy=False)
        self.shape = self.M.shape  # type: ignore[assignment]
        self._seen = _seen(self.M.diagonal(), self._spread_data())
        if symmetric is not None and not symmetric:  # declared not symmetric: nothing to check
            self.symmetric = False
            return
        diff = abs(self.M - self.M.T)  # O(nnz): detected, or a declaration checked
        scale = abs(self.M).max() if self.M.nnz else 0.0
        found = bool(diff.max() <= SYMMETRY_RTOL * max(scale, 1e-300)) if diff.nnz else True
        if symmetric and not found:
            raise _not_symmetric()
        self.symmetric = found

    def _spread_data(self) -> np.ndarray:
        """A fixed spread of the stored entries (as :func:`_spread` of M's)."""
        nnz = self.M.data.size
        if "_spread_at" not in self.__dict__:
            self._spread_at = _spread(max(nnz, 1))[0] % max(nnz, 1)
        return self.M.data[self._spread_at] if nnz else self.M.data.copy()

    def unchanged(self) -> None:
        _check_seen(self._seen, self.M.diagonal(), self._spread_data())

    def _block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return self._sparse_block(rows, cols).toarray()

    def _sparse_block(self, rows: np.ndarray, cols: np.ndarray) -> sp.csc_matrix:
        return self.M[:, cols][rows, :]

    def _columns(self, cols: np.ndarray) -> np.ndarray:
        return self.M[:, cols].toarray()

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        return self.M @ x

    def _abs_matvec(self, x: np.ndarray) -> np.ndarray:
        absM = self.__dict__.get("_absM")  # every certificate and row scale asks: kept
        if absM is None:
            absM = self.__dict__["_absM"] = abs(self.M)
        return absM @ x

    def _column_abs_max(self, cols: np.ndarray) -> np.ndarray:
        return abs(self.M[:, cols]).max(axis=0).toarray().ravel()

    def _column_abs_max_cost(self, todo: int) -> float:
        return float(self.M.nnz) * todo / max(self.n, 1)

    def _diagonal(self) -> np.ndarray:
        return self.M.diagonal()

    def _to_dense(self) -> np.ndarray:
        return self.M.toarray()

    def _norm_inf(self) -> float:
        return float(np.asarray(abs(self.M).sum(axis=1)).max(initial=0.0))

    def norm_inf_cost(self) -> float:
        return float(self.M.nnz)


def _border(x: Any, name: str, rows: int, cols: int | None) -> np.ndarray:
    """A finite block of a :class:`BorderedOperator`: ``rows x cols``
    (``cols=None``: any number of columns), given as that matrix or, where
    it is one row or one column, as a vector (or a scalar), dense or scipy
    sparse (held dense: a border is a few rows and columns)."""
    if sp.issparse(x):
        _check_structure(x, name)
        x = x.toarray()
    arr = real_array(x, name, "a matrix of floats", copy=False)
    if arr.ndim < 2 and cols is not None and arr.size == rows * cols and 1 in (rows, cols):
        arr = arr.reshape(rows, cols)
    elif arr.ndim == 1 and cols is None and arr.size == rows:
        arr = arr.reshape(rows, 1)
    if arr.ndim != 2 or arr.shape[0] != rows or (cols is not None and arr.shape[1] != cols):
        want = f"({rows}, {'k' if cols is None else cols})"
        raise ProblemError(f"{name}: must have shape {want}, got shape {np.shape(x)}")
    if not np.all(np.isfinite(arr)):
        raise ProblemError(f"{name}: contains NaN or infinite entries; every entry must be finite")
    return np.array(arr)  # owned: a few rows, and the caller's array may change


class BorderedOperator(AbstractOperator):
    r"""The bordered matrix of an LCP with equality rows,

    .. math::

        M = \begin{bmatrix} A & B \\ C & D \end{bmatrix},

    with ``A`` (``m x m``) an operator and ``B`` (``m x k``), ``C``
    (``k x m``), ``D`` (``k x k``) small dense arrays. The paper's contact
    problem (eq. 9 / 14) is ``A = W``, ``B = 1``, ``C = 1'``, ``D = 0``.

    Parameters
    ----------
    A : AbstractOperator or array_like or scipy sparse matrix, shape (m, m)
        The zones' block; a matrix is wrapped by :func:`as_operator`. Its
        ``sparse`` is the bordered operator's: a few dense border rows keep
        a sparse block sparse.
    B : array_like or scipy sparse matrix, shape (m, k)
        The columns of the equality rows' variables; a vector is one column.
        Held dense, as ``C`` and ``D`` are.
    C : array_like or scipy sparse matrix, shape (k, m), optional
        The equality rows' coefficients of the zones; default ``B'``.
    D : array_like or scipy sparse matrix, shape (k, k), optional
        Default zeros.

    Attributes
    ----------
    m, k : int
        Rows of ``A`` and of the border.
    symmetric : bool
        True when ``A`` is (as its ``symmetric`` states), and ``C`` equals
        ``B'`` and ``D`` is symmetric exactly.

    Raises
    ------
    ProblemError
        For a block of the wrong shape or with non-finite entries (named
        ``A``, ``B``, ``C`` or ``D``).
    """

    def __init__(
        self,
        A: AbstractOperator,
        B: np.ndarray,
        C: np.ndarray | None = None,
        D: np.ndarray | None = None,
    ) -> None:
        if not isinstance(A, AbstractOperator):
            try:  # an array or a sparse matrix, checked there
                A = as_operator(A)
            except ProblemError as exc:  # its message names M, the argument here is A
                msg = str(exc)
                raise ProblemError("A" + msg[1:] if msg.startswith("M:") else msg) from None
        self.A = A
        m = A.n
        self.B = _border(B, "B", m, None)
        k = self.B.shape[1]
        self.C = self.B.T.copy() if C is None else _border(C, "C", k, m)
        self.D = np.zeros((k, k)) if D is None else _border(D, "D", k, k)
        self.m, self.k = m, k
        self.shape = (m + k, m + k)
        self.symmetric = bool(
            A.symmetric and np.array_equal(self.C, self.B.T) and np.array_equal(self.D, self.D.T)
        )
        self.sparse = A.sparse  # a few dense border rows keep a sparse block sparse

    @property
    def entries_checked(self) -> bool:  # type: ignore[override]
        # the border is checked when built; A's blocks are read through its _block
        return self.A.entries_checked

    def unchanged(self) -> None:
        self.A.unchanged()  # the border is binlin's own copy

    def _sparse_block(self, rows: np.ndarray, cols: np.ndarray) -> Any:
        if not self.sparse:
            return self._block(rows, cols)
        m = self.m
        ra, ca = rows < m, cols < m
        r0, r1, c0, c1 = rows[ra], rows[~ra] - m, cols[ca], cols[~ca] - m
        out = sp.bmat(
            [
                [self.A.sparse_block(r0, c0), sp.csc_matrix(self.B[r0[:, None], c1])],
                [sp.csc_matrix(self.C[r1[:, None], c0]), sp.csc_matrix(self.D[r1[:, None], c1])],
            ],
            format="csc",
        )
        # back to the order asked for (the engine's requests, sorted with
        # the border last, are already in it)
        pr = np.concatenate([np.flatnonzero(ra), np.flatnonzero(~ra)])
        pc = np.concatenate([np.flatnonzero(ca), np.flatnonzero(~ca)])
        if np.any(pr != np.arange(pr.size)):
            out = out[np.argsort(pr)]
        if np.any(pc != np.arange(pc.size)):
            out = out[:, np.argsort(pc)]
        return out

    def _block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        m = self.m
        ra, ca = rows < m, cols < m
        i, j = int(np.count_nonzero(ra)), int(np.count_nonzero(ca))
        if i == rows.size and j == cols.size:
            return self.A._block(rows, cols)  # inside A: the engine's usual request
        if np.count_nonzero(ra[:i]) == i and np.count_nonzero(ca[:j]) == j:
            # sorted indices, the border rows/columns last (the engine's
            # requests): only the pieces that are there are gathered, since
            # the engine asks for the border alone at every update
            out = np.empty((rows.size, cols.size))
            r0, r1, c0, c1 = rows[:i], rows[i:] - m, cols[:j], cols[j:] - m
            if i and j:
                out[:i, :j] = self.A._block(r0, c0)
            if i and c1.size:
                out[:i, j:] = self.B[r0[:, None], c1]
            if r1.size and j:
                out[i:, :j] = self.C[r1[:, None], c0]
            if r1.size and c1.size:
                out[i:, j:] = self.D[r1[:, None], c1]
            return out
        rb, cb = ~ra, ~ca
        out = np.empty((rows.size, cols.size))
        if ra.any() and ca.any():
            out[np.ix_(ra, ca)] = self.A.block(rows[ra], cols[ca])
        out[np.ix_(ra, cb)] = self.B[np.ix_(rows[ra], cols[cb] - m)]
        out[np.ix_(rb, ca)] = self.C[np.ix_(rows[rb] - m, cols[ca])]
        out[np.ix_(rb, cb)] = self.D[np.ix_(rows[rb] - m, cols[cb] - m)]
        return out

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        m = self.m
        xa, xb = x[:m], x[m:]
        return np.concatenate([self.A.matvec(xa) + self.B @ xb, self.C @ xa + self.D @ xb])

    def _fast_matvec(self, x: np.ndarray) -> np.ndarray:
        m = self.m
        xa, xb = x[:m], x[m:]
        return np.concatenate([self.A.fast_matvec(xa) + self.B @ xb, self.C @ xa + self.D @ xb])

    def _abs_matvec(self, x: np.ndarray) -> np.ndarray:
        m = self.m
        xa, xb = x[:m], x[m:]
        top = self.A._abs_matvec(xa) + np.abs(self.B) @ xb
        return np.concatenate([top, np.abs(self.C) @ xa + np.abs(self.D) @ xb])

    def _diagonal(self) -> np.ndarray:
        return np.concatenate([self.A.diagonal(), np.diag(self.D)])

    def _column_sum(self, cols: np.ndarray) -> np.ndarray:
        # through A's own (kept) column sum, which a stored A has from its construction
        m = self.m
        ca, cb = cols[cols < m], cols[cols >= m] - m
        top = self.B[:, cb].sum(axis=1)
        if ca.size:
            top = top + self.A.column_sum(ca)
        return np.concatenate([top, self.C[:, ca].sum(axis=1) + self.D[:, cb].sum(axis=1)])

    def _column_abs_max(self, cols: np.ndarray) -> np.ndarray:
        m = self.m
        ca, cb = cols[cols < m], cols[cols >= m] - m
        out = np.empty(cols.size)
        if ca.size:
            below = np.abs(self.C[:, ca]).max(axis=0, initial=0.0)
            out[cols < m] = np.maximum(self.A.column_abs_max(ca), below)
        if cb.size:
            out[cols >= m] = np.maximum(
                np.abs(self.B[:, cb]).max(axis=0, initial=0.0),
                np.abs(self.D[:, cb]).max(axis=0, initial=0.0),
            )
        return out

    def _column_abs_max_cost(self, todo: int) -> float:
        return self.A._column_abs_max_cost(todo) + float(self.k) * todo

    def norm_inf_cost(self) -> float:
        return self.A.norm_inf_cost() + 2.0 * self.m * self.k

    def _norm_inf(self) -> float:
        top = self.A.norm_inf() + np.abs(self.B).sum(axis=1).max(initial=0.0)
        bottom = (np.abs(self.C).sum(axis=1) + np.abs(self.D).sum(axis=1)).max(initial=0.0)
        return float(max(top, bottom))


def as_operator(M: Any, symmetric: bool | None = None) -> AbstractOperator:
    """Wrap ``M`` (ndarray, scipy sparse matrix or operator) as an operator.

    Parameters
    ----------
    M : array_like, scipy sparse matrix or AbstractOperator, shape (n, n)
        A dense matrix becomes a :class:`DenseOperator` (held by reference
        when it is a C-contiguous float64 array), a sparse one a
        :class:`SparseOperator`; an operator is returned as it is.
    symmetric : bool, optional
        None (default) detects symmetry; True is checked on every entry of
        a stored matrix; False is taken as given. An operator keeps its own
        ``symmetric``: with one, only None or the same value is accepted.

    Returns
    -------
    AbstractOperator

    Raises
    ------
    ProblemError
        If ``M`` is not a square two-dimensional matrix of finite numbers,
        is a scipy LinearOperator (products alone cannot give the blocks the
        engine factorises), is an operator without ``shape`` and
        ``symmetric``, or is declared symmetric and is not; or if
        ``symmetric`` is not True, False or None, or contradicts the
        ``symmetric`` of an operator ``M``.
    """
    symmetric = check_flag(symmetric, "symmetric", "detect", ProblemError)
    if isinstance(M, AbstractOperator):
        op = M
        for attr in ("shape", "symmetric"):
            if not hasattr(op, attr):
                raise ProblemError(
                    f"M: {type(op).__name__} must set {attr!r} (a subclass of "
                    "AbstractOperator sets shape = (n, n) and symmetric)"
                )
        # an operator's symmetry is its own declaration (its entries are not
        # all read here): a contradicting one would silently be dropped
        if symmetric is not None and symmetric != bool(op.symmetric):
            raise ProblemError(
                f"symmetric: {symmetric} contradicts the operator, a {type(op).__name__} "
                f"declaring symmetric={bool(op.symmetric)}; pass symmetric=None (or the "
                "same value) with an operator, or build the operator with the symmetry "
                "you mean"
            )
    elif sp.issparse(M):
        op = SparseOperator(M, symmetric=symmetric)
    elif isinstance(M, spla.LinearOperator):
        raise ProblemError(
            "M: a scipy LinearOperator gives only products M @ x, and binlin factorises "
            "blocks M[A, A] of the active zones; pass the matrix (dense or scipy sparse), "
            "or subclass binlin.AbstractOperator and implement _block (a lazy operator: "
            "binlin.contact.ToeplitzOperator is one)"
        )
    else:
        arr = real_array(M, "M", "a matrix of floats", copy=False)
        # a declared symmetry is checked on every entry (all of M is read
        # here anyway), by letting the operator detect it
        op = DenseOperator(arr, symmetric=None if symmetric else symmetric)
        if symmetric and not op.symmetric:
            raise _not_symmetric()
    if op.shape[0] != op.shape[1]:
        raise ProblemError(f"M: must be square, got shape {op.shape}")
    return op


def dottest(
    op: AbstractOperator, rng: np.random.Generator | int | None = None, k: int = 3
) -> float:
    """Check an operator's pieces against each other: ``block``, ``columns``,
    ``matvec`` and ``diagonal`` must agree. Returns the largest relative
    discrepancy (a correct operator gives about machine precision).

    Use it when writing a new operator, as PyLops users use its ``dottest``.

    Parameters
    ----------
    op : AbstractOperator
    rng : numpy.random.Generator or int, optional
        Draws the rows and columns tested (an int is a seed; default 0).
    k : int
        Rows and columns tested.
    """
    if not isinstance(op, AbstractOperator):
        raise ParameterError(f"op: expected a binlin operator, got {type(op).__name__}")
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        rng = np.random.default_rng(int(rng))
    elif rng is None:
        rng = np.random.default_rng(0)
    elif not isinstance(rng, np.random.Generator):
        raise ParameterError("rng: pass a numpy.random.Generator or an integer seed")
    if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or k < 1:
        raise ParameterError(f"k: must be a positive integer, got {k!r}")
    n = op.n
    cols = rng.choice(n, size=min(k, n), replace=False)
    rows = rng.choice(n, size=min(k, n), replace=False)
    C = op.columns(cols)
    x = np.zeros(n)
    x[cols] = rng.standard_normal(cols.size)
    scale = max(float(np.abs(C).max(initial=0.0)), 1e-300)
    errs = [
        np.abs(op.block(rows, cols) - C[rows]).max(initial=0.0),
        np.abs(op.matvec(x) - C @ x[cols]).max(initial=0.0),
        np.abs(op.diagonal()[cols] - op.block(cols, cols).diagonal()).max(initial=0.0),
    ]
    return float(max(errs) / scale)
