r"""A lazy symmetric Toeplitz operator: the influence matrix of a uniform grid.

On a uniform grid the weighting-function matrix of the paper (eq. 1) depends
only on the distance between zones, ``W[i, j] = c[|i - j|]``: one kernel
vector ``c`` of length ``n`` holds all ``n^2`` entries. The operator hands
out blocks by indexing ``c`` and computes ``W x`` by a zero-padded
(non-periodic) FFT convolution, O(n log n), so the ``n x n`` matrix is never
built unless :meth:`~binlin.AbstractOperator.to_dense` is called.

:class:`RestrictedToeplitzOperator` is the same matrix seen only on a subset
of the zones (``W[K, K]``), which is what a scene that leaves out the zones
that cannot close (:mod:`binlin.contact.scene`) hands to the engine.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.fft
from scipy.ndimage import maximum_filter, minimum_filter

from ..arrays import real_array, row_indices
from ..errors import ProblemError
from ..operators import GATHER_PIECE, AbstractOperator

__all__ = ["ToeplitzOperator", "RestrictedToeplitzOperator"]

#: below this many multiply-adds a matvec is done directly, not by FFT
_DIRECT_WORK = 1 << 16
#: rows of an FFT product smaller than this share of its largest are
#: recomputed directly (within a budget, :func:`_exact_small_rows`)
_FFT_TRUST = 1e-4


def _exact_small_rows(
    y: np.ndarray, kernel: np.ndarray, pos: np.ndarray, x: np.ndarray, nz: np.ndarray
) -> np.ndarray:
    """``y``, an FFT product ``W x`` on the grid positions ``pos``, with its
    rows below ``_FFT_TRUST`` of its largest recomputed as exact sums over
    the support ``nz`` of ``x`` (when that costs at most ``64 n log2 n +
    _DIRECT_WORK`` multiply-adds, a few dozen times the FFT's own work).

    The FFT is accurate normwise, about ``eps log n |c| |x|`` on every row,
    not row by row: far from the support, with a kernel that decays fast,
    the true value (``1e-35`` for ``c_k = exp(-k/5)`` 200 zones away) was
    computed as ``2e-15``, and the sign of ``w`` there, which the
    certificate judges on the row's own scale, was noise (a scene with gaps
    of zero or ``1e-25`` there took the whole iteration budget, where its
    dense matrix solved in 2 iterations). Rows of slowly decaying kernels
    (Johnson's strip, Boussinesq's ``1/r``) are rarely below the share."""
    top = float(np.abs(y).max(initial=0.0))
    small = np.flatnonzero(np.abs(y) < _FFT_TRUST * top)
    n = y.size
    if small.size == 0 or small.size * nz.size > 64 * n * np.log2(max(n, 2)) + _DIRECT_WORK:
        return y
    y = y.copy()
    step = max(1, GATHER_PIECE // max(nz.size, 1))  # rows per gathered block of the kernel
    for i in range(0, small.size, step):
        rows = small[i : i + step]
        y[rows] = kernel[np.abs(pos[rows][:, None] - pos[nz][None, :])] @ x[nz]
    return y


class _Convolver:
    """``y = W x`` for ``x`` on ``[0, n)`` by circulant embedding: the first
    column of a circulant of size ``m >= 2n - 1`` is
    ``(c_0, ..., c_{n-1}, 0, ..., 0, c_{n-1}, ..., c_1)``; its product with
    ``x`` padded by zeros equals ``W x`` in the first ``n`` entries (no
    wrap-around, so the grid is not periodic)."""

    def __init__(self, c: np.ndarray) -> None:
        n = c.size
        self.n = n
        self.m = scipy.fft.next_fast_len(max(2 * n - 1, 1), real=True)
        emb = np.zeros(self.m)
        emb[:n] = c
        if n > 1:
            emb[-(n - 1) :] = c[:0:-1]
        self.spectrum = scipy.fft.rfft(emb)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        X = scipy.fft.rfft(x, n=self.m)
        return scipy.fft.irfft(X * self.spectrum, n=self.m)[: self.n]


def _kernel(kernel: Any) -> np.ndarray:
    """The first column of a symmetric Toeplitz ``W``: a read-only copy,
    checked to be a non-empty finite vector."""
    c = real_array(kernel, "kernel")
    if c.ndim != 1:
        raise ProblemError(
            f"kernel: give the first column of W as a vector, got an array of shape {c.shape}"
        )
    if c.size == 0:
        raise ProblemError("kernel: must have at least one entry")
    if not np.all(np.isfinite(c)):
        raise ProblemError("kernel: contains NaN or infinite entries")
    c.setflags(write=False)
    return c


def offset_extremes(
    kernel: np.ndarray, zones: np.ndarray, at: tuple[np.ndarray, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """``(max_j W[i, j], min_j W[i, j])`` for the rows ``i`` at ``at`` of a
    matrix whose entry between zones ``x`` and ``y`` of a box of the grid
    depends only on their offset, ``W[x, y] = kernel[x - y + (m - 1)]``
    (``m`` the box's shape, ``kernel`` of shape ``2 m - 1``), its columns
    the zones of the mask ``zones`` (shape ``m``); the ``n x n`` matrix is
    never formed.

    Row ``x`` holds the kernel over the window of the mask, reflected and
    placed at ``x``. For a mask that fills its box the window is separable:
    sliding extremes of the kernel, ``O(kernel.size)`` time and memory. A
    mask with holes is read row by row at the rows' offsets to its zones
    (``rows x zones`` work, in pieces of ``GATHER_PIECE`` entries), which
    costs less than a sliding window of that shape over the kernel.

    Parameters
    ----------
    kernel : ndarray, shape (2 m - 1)
        The entries by offset.
    zones : ndarray of bool, shape m
        The columns' zones in the box.
    at : tuple of ndarray of int
        The rows' positions in the box, one array per axis.

    Returns
    -------
    tuple of ndarray
    """
    if zones.all():
        # the window of row x starts at the offset x - (m - 1); the filters
        # centre it at x + m // 2
        centre = tuple(a + s // 2 for a, s in zip(at, zones.shape, strict=True))
        return (
            maximum_filter(kernel, size=zones.shape, mode="nearest")[centre],
            minimum_filter(kernel, size=zones.shape, mode="nearest")[centre],
        )
    # flat kernel index of (x - y + m - 1): a row's part plus a zone's part
    flat = np.ascontiguousarray(kernel).ravel()
    rows = np.ravel_multi_index(at, kernel.shape)
    cols = np.ravel_multi_index(
        tuple(s - 1 - y for s, y in zip(zones.shape, np.nonzero(zones), strict=True)),
        kernel.shape,
    )
    rmax, rmin = np.empty(rows.size), np.empty(rows.size)
    step = max(1, GATHER_PIECE // cols.size)
    for i in range(0, rows.size, step):
        piece = flat[rows[i : i + step, None] + cols[None, :]]
        rmax[i : i + step], rmin[i : i + step] = piece.max(axis=1), piece.min(axis=1)
    return rmax, rmin


def _zones(keep: Any, n: int) -> np.ndarray:
    """``keep`` (a mask, or indices) as increasing zone indices in ``[0, n)``
    without repeats, at least one."""
    K = row_indices(keep, n, "keep", what="zone indices")
    if K.size == 0:
        raise ProblemError("keep: at least one zone must be kept")
    if np.any(np.diff(K) <= 0):
        raise ProblemError("keep: zone indices must be increasing, without repeats")
    return K


class ToeplitzOperator(AbstractOperator):
    r"""Symmetric Toeplitz ``W[i, j] = c[|i - j|]`` held as its kernel ``c``.

    Parameters
    ----------
    kernel : array_like, shape (n,)
        The first column ``c`` (finite).

    Notes
    -----
    Memory is O(n) (the kernel and its spectrum). ``block(rows, cols)`` costs
    ``len(rows) * len(cols)``; ``matvec`` costs O(n log n) by FFT, or
    ``n * nnz(x)`` directly when ``x`` has few non-zeros (the engine's
    iterates are zero outside the contact); ``norm_inf`` is exact in O(n).

    Examples
    --------
    >>> import numpy as np
    >>> W = ToeplitzOperator([2.0, 1.0, 0.5])
    >>> W.to_dense().tolist()
    [[2.0, 1.0, 0.5], [1.0, 2.0, 1.0], [0.5, 1.0, 2.0]]
    >>> W.matvec(np.ones(3)).tolist()
    [3.5, 4.0, 3.5]
    """

    entries_checked = True  # the kernel is checked finite when built

    def __init__(self, kernel: Any) -> None:
        self.kernel = _kernel(kernel)
        self.shape = (self.kernel.size, self.kernel.size)
        self.symmetric = True
        self._conv: _Convolver | None = None
        self._abs_conv: _Convolver | None = None

    def _convolver(self) -> _Convolver:
        if self._conv is None:
            self._conv = _Convolver(self.kernel)
        return self._conv

    def _block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return self.kernel[np.abs(rows[:, None] - cols[None, :])]

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        nz = np.flatnonzero(x)
        if nz.size == 0:
            return np.zeros(self.n)
        if nz.size * self.n <= _DIRECT_WORK:
            return self.kernel[np.abs(np.arange(self.n)[:, None] - nz[None, :])] @ x[nz]
        return _exact_small_rows(self._convolver()(x), self.kernel, np.arange(self.n), x, nz)

    def _abs_matvec(self, x: np.ndarray) -> np.ndarray:
        # |W| x (x >= 0, the engine's row scales) by FFT with the kernel |c|,
        # instead of the generic gathering of n x nnz(x) entries
        if np.all(self.kernel >= 0.0):
            return np.maximum(self._matvec(x), 0.0)
        if self._abs_conv is None:
            self._abs_conv = _Convolver(np.abs(self.kernel))
        nz = np.flatnonzero(x)
        y = _exact_small_rows(self._abs_conv(x), np.abs(self.kernel), np.arange(self.n), x, nz)
        return np.maximum(y, 0.0)

    def _diagonal(self) -> np.ndarray:
        return np.full(self.n, self.kernel[0])

    def _to_dense(self) -> np.ndarray:
        idx = np.arange(self.n)
        return self.kernel[np.abs(idx[:, None] - idx[None, :])]

    def norm_inf_cost(self) -> float:
        return float(self.n)  # cumulative sums of |c|

    def _column_abs_max(self, cols: np.ndarray) -> np.ndarray:
        # column j holds c[0 .. max(j, n-1-j)]
        return np.maximum.accumulate(np.abs(self.kernel))[np.maximum(cols, self.n - 1 - cols)]

    def _column_abs_max_cost(self, todo: int) -> float:
        return float(self.n) if todo else 0.0

    def _norm_inf(self) -> float:
        # row i sums |c_0| + sum_{k=1..i} |c_k| + sum_{k=1..n-1-i} |c_k|
        a = np.abs(self.kernel)
        cum = np.concatenate([[0.0], np.cumsum(a[1:])])
        i = np.arange(self.n)
        return float((a[0] + cum[i] + cum[self.n - 1 - i]).max())

    def row_extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(max_j W[i, j], min_j W[i, j])`` for every row ``i``, in O(n):
        row ``i`` holds ``c[0 .. max(i, n-1-i)]``."""
        reach = np.maximum(np.arange(self.n), self.n - 1 - np.arange(self.n))
        return np.maximum.accumulate(self.kernel)[reach], np.minimum.accumulate(self.kernel)[reach]

    def positive_definite(self) -> bool:
        r"""Whether ``W`` is (numerically) positive definite, by the
        Levinson-Durbin recursion: with ``r = c / c_0``, the prediction
        errors

        .. math::

            E_0 = 1, \qquad E_k = E_{k-1} (1 - \kappa_k^2), \qquad
            \kappa_k = \Big(r_k - \sum_{j<k} a_j r_{k-j}\Big) / E_{k-1},

        are the ratios ``det W_{k+1} / (c_0 det W_k)`` of its leading
        blocks, so ``W`` is positive definite exactly when ``c_0 > 0`` and
        every ``E_k > 0``; one at most ``n eps`` counts as singular. O(n^2)
        work and O(n) memory, no dense matrix: about 1 s at ``n = 30,000``
        and 20 s at ``120,000`` (memory-bound; compiled code is no faster).
        For the plane-strain kernels of :mod:`binlin.contact.influence`,
        :func:`~binlin.contact.influence.positive_definite_datum` decides
        the same in ``O(n log n)``."""
        c = self.kernel
        if not c[0] > 0.0:
            return False
        r = c / c[0]
        n = c.size
        a = np.zeros(n)  # a[1 .. k-1], the prediction coefficients
        E, floor = 1.0, n * np.finfo(float).eps
        for k in range(1, n):
            kappa = (r[k] - a[1:k] @ r[k - 1 : 0 : -1]) / E
            a[1:k] -= kappa * a[k - 1 : 0 : -1]
            a[k] = kappa
            E *= 1.0 - kappa * kappa
            if not E > floor:
                return False
        return True

    def restrict(self, keep: Any) -> ToeplitzOperator | RestrictedToeplitzOperator:
        """``W[K, K]`` for the zones ``K``.

        Parameters
        ----------
        keep : sequence of int or bool mask of length n
            The zones ``K``: increasing indices without repeats, or a mask.

        Returns
        -------
        ToeplitzOperator or RestrictedToeplitzOperator
            A Toeplitz operator again when ``K`` is contiguous, else a
            :class:`RestrictedToeplitzOperator`.

        Raises
        ------
        ProblemError
            If ``keep`` is empty, not increasing, or out of range.
        """
        K = _zones(keep, self.n)
        if K[-1] - K[0] + 1 == K.size:
            return ToeplitzOperator(self.kernel[: K.size])
        return RestrictedToeplitzOperator(self.kernel, K)


class RestrictedToeplitzOperator(AbstractOperator):
    """``W[K, K]`` of a symmetric Toeplitz ``W`` for sorted indices ``K``.

    The product scatters ``x`` onto the span ``K[0] .. K[-1]`` of the grid,
    convolves there by FFT and gathers the ``K`` entries back, so it costs
    O(span log span) and never forms the ``|K| x |K|`` matrix.

    Parameters
    ----------
    kernel : array_like, shape (n,)
        The first column ``c`` of ``W`` (finite), as for
        :class:`ToeplitzOperator`.
    keep : array_like
        The zones ``K``: increasing indices in ``[0, n)`` without repeats,
        at least one, or a boolean mask over the ``n`` zones.

    Raises
    ------
    ProblemError
        Naming ``kernel`` or ``keep`` (as :meth:`ToeplitzOperator.restrict`).
    """

    entries_checked = True  # the kernel is checked finite when built

    def __init__(self, kernel: Any, keep: Any) -> None:
        self.kernel = _kernel(kernel)
        K = _zones(keep, self.kernel.size)
        self.local = K - K[0]  # positions on the span
        self.span = int(self.local[-1]) + 1
        self.keep = K
        self.shape = (K.size, K.size)
        self.symmetric = True
        self._conv: _Convolver | None = None

    def _block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return self.kernel[np.abs(self.local[rows][:, None] - self.local[cols][None, :])]

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        nz = np.flatnonzero(x)
        if nz.size == 0:
            return np.zeros(self.n)
        if nz.size * self.n <= _DIRECT_WORK:
            return self._block(np.arange(self.n), nz) @ x[nz]
        if self._conv is None:
            self._conv = _Convolver(self.kernel[: self.span])
        full = np.zeros(self.span)
        full[self.local] = x
        return _exact_small_rows(self._conv(full)[self.local], self.kernel, self.local, x, nz)

    def _diagonal(self) -> np.ndarray:
        return np.full(self.n, self.kernel[0])

    def row_extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(max_j W[i, j], min_j W[i, j])`` over the kept zones ``j``,
        for every row ``i``, by :func:`offset_extremes` on the span
        (``O(span)`` memory; ``n^2`` time unless the zones are contiguous)."""
        c = self.kernel[: self.span]
        zones = np.zeros(self.span, dtype=bool)
        zones[self.local] = True
        return offset_extremes(np.concatenate([c[:0:-1], c]), zones, (self.local,))

    def norm_inf_cost(self) -> float:
        return 4.0 * self.span * max(1.0, np.log2(self.span))  # one FFT of the span

    def _norm_inf(self) -> float:
        # |W[K,K]| row sums are bounded by those of the span's Toeplitz; the
        # exact value needs |c| convolved with the indicator of K: one FFT
        conv = _Convolver(np.abs(self.kernel[: self.span]))
        ind = np.zeros(self.span)
        ind[self.local] = 1.0
        return float(conv(ind)[self.local].max())
