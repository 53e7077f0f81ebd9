r"""A lazy block-Toeplitz operator: the influence matrix of a uniform 2-D grid.

On a uniform ``nx x ny`` grid the influence of zone ``(k, l)`` on zone
``(i, j)`` depends only on the offset ``(i - k, j - l)``, so the
``N x N`` matrix (``N = nx ny``, zones numbered ``i * ny + j``, the C order of
``gap[i, j]``) is block-Toeplitz with Toeplitz blocks:

.. math::

    W_{(i,j),(k,l)} = K[i - k,\; j - l], \qquad |i - k| < n_x,\ |j - l| < n_y .

The operator holds only the ``(2 nx - 1) x (2 ny - 1)`` array ``K`` of
offsets. Blocks are gathered from it by offset indexing; products ``W x``
are the non-periodic (linear) convolution of ``x`` with ``K``, computed with
zero-padded real FFTs of size at least ``(2 nx - 1) x (2 ny - 1)`` so that no
wrap-around occurs, the kernel's transform computed once. Memory is
``O(N)``; the dense matrix is built only if :meth:`to_dense` is called.

An optional list of ``zones`` restricts the operator to a subset of the
grid (the principal submatrix ``W[zones][:, zones]``), which is how a scene
models only the zones that can come into contact.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.fft as sfft

from ..arrays import real_array, row_indices
from ..errors import ProblemError
from ..flags import check_flag
from ..operators import SYMMETRY_RTOL, AbstractOperator
from .toeplitz import offset_extremes

__all__ = ["BlockToeplitzOperator"]


class BlockToeplitzOperator(AbstractOperator):
    """``W[zones][:, zones]`` for ``W_{(i,j),(k,l)} = K[i-k, j-l]``.

    Parameters
    ----------
    kernel : ndarray, shape (2 nx - 1, 2 ny - 1)
        ``kernel[a + nx - 1, b + ny - 1]`` is the influence at offset
        ``(a, b)``.
    zones : array_like of int, optional
        Flat grid indices (``i * ny + j``) of the zones the operator acts on,
        distinct, in the order of its rows (or a boolean mask over the
        ``nx * ny`` zones); default all of them.
    symmetric : bool, optional
        Declared symmetry; by default detected from the kernel
        (``K[a, b] == K[-a, -b]``, the reciprocal theorem).

    Examples
    --------
    >>> import numpy as np, binlin
    >>> from binlin.contact.block_toeplitz import BlockToeplitzOperator
    >>> a, b = np.meshgrid(np.arange(-3, 4), np.arange(-2, 3), indexing="ij")
    >>> op = BlockToeplitzOperator(1.0 / (1.0 + np.hypot(a, b)))
    >>> op.shape, op.symmetric, binlin.dottest(op) < 1e-12
    ((12, 12), True, True)
    """

    entries_checked = True  # the kernel is checked finite when built

    def __init__(
        self, kernel: Any, zones: Any = None, symmetric: bool | None = None, _kernel_hat: Any = None
    ) -> None:
        K = np.ascontiguousarray(real_array(kernel, "kernel", copy=False))
        if K.ndim != 2 or K.shape[0] % 2 == 0 or K.shape[1] % 2 == 0:
            raise ProblemError(
                f"kernel: expected shape (2 nx - 1, 2 ny - 1) (odd sizes), got {K.shape}"
            )
        if not np.all(np.isfinite(K)):
            raise ProblemError("kernel: contains NaN or infinite entries")
        self.kernel = K
        self.nx, self.ny = (K.shape[0] + 1) // 2, (K.shape[1] + 1) // 2
        n_grid = self.nx * self.ny
        if zones is None:
            self.zones = np.arange(n_grid)
        else:
            z = row_indices(zones, n_grid, "zones", what="flat grid indices")
            if z.size == 0 or np.unique(z).size != z.size:
                raise ProblemError(f"zones: need distinct flat grid indices in [0, {n_grid})")
            self.zones = z
        self._i, self._j = np.divmod(self.zones, self.ny)
        self.shape = (self.zones.size, self.zones.size)
        symmetric = check_flag(symmetric, "symmetric", "detect", ProblemError)
        if symmetric is None:
            scale = max(float(np.abs(K).max(initial=0.0)), 1e-300)
            symmetric = bool(np.all(np.abs(K - K[::-1, ::-1]) <= SYMMETRY_RTOL * scale))
        self.symmetric = symmetric
        # FFT sizes >= 2n - 1 make the circular convolution equal the linear one
        self.fft_shape = (
            sfft.next_fast_len(2 * self.nx - 1, real=True),
            sfft.next_fast_len(2 * self.ny - 1, real=True),
        )
        self._kernel_hat = (
            sfft.rfft2(self._wrapped(K), s=self.fft_shape) if _kernel_hat is None else _kernel_hat
        )
        self._abs_hat: np.ndarray | None = None

    def _wrapped(self, K: np.ndarray) -> np.ndarray:
        """Offsets ``a`` placed at ``a mod Px`` (negative offsets at the end)."""
        px, py = self.fft_shape
        out = np.zeros((px, py))
        nx, ny = self.nx, self.ny
        ia = np.r_[0:nx, px - nx + 1 : px]
        ja = np.r_[0:ny, py - ny + 1 : py]
        src_i = np.r_[nx - 1 : 2 * nx - 1, 0 : nx - 1]
        src_j = np.r_[ny - 1 : 2 * ny - 1, 0 : ny - 1]
        out[np.ix_(ia, ja)] = K[np.ix_(src_i, src_j)]
        return out

    # -- grid-level products (used by the scene for the gap on every zone) --
    def convolve_grid(self, field: np.ndarray) -> np.ndarray:
        """``sum_{k,l} K[i-k, j-l] field[k, l]`` on the whole ``nx x ny``
        grid (the displacement of every zone, in or out of ``zones``).

        Raises
        ------
        ProblemError
            If ``field`` is not a real ``nx x ny`` array (the FFT would pad
            or crop another shape without a word).
        """
        field = real_array(field, "field", copy=False)
        if field.shape != (self.nx, self.ny):
            raise ProblemError(
                f"field: expected the grid's shape ({self.nx}, {self.ny}), got {field.shape}"
            )
        f_hat = sfft.rfft2(field, s=self.fft_shape)
        return sfft.irfft2(f_hat * self._kernel_hat, s=self.fft_shape)[: self.nx, : self.ny]

    def scatter(self, x: np.ndarray) -> np.ndarray:
        """A grid field that is ``x`` on ``zones`` and zero elsewhere.

        Raises
        ------
        ProblemError
            If ``x`` is not a real vector with one entry per zone.
        """
        x = real_array(x, "x", copy=False)
        if x.shape != self.zones.shape:
            raise ProblemError(
                f"x: expected one value per zone, shape {self.zones.shape}, got {x.shape}"
            )
        g = np.zeros(self.nx * self.ny)
        g[self.zones] = x
        return g.reshape(self.nx, self.ny)

    # -- AbstractOperator ----------------------------------------------------
    def _block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        di = self._i[rows][:, None] - self._i[cols][None, :] + (self.nx - 1)
        dj = self._j[rows][:, None] - self._j[cols][None, :] + (self.ny - 1)
        return self.kernel[di, dj]

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        return self.convolve_grid(self.scatter(x)).ravel()[self.zones]

    def _diagonal(self) -> np.ndarray:
        return np.full(self.n, self.kernel[self.nx - 1, self.ny - 1])

    def _abs_matvec(self, x: np.ndarray) -> np.ndarray:
        # |W| |x| is the convolution with |K|: one FFT product, like matvec
        if self._abs_hat is None:
            positive = bool(np.all(self.kernel >= 0))
            self._abs_hat = (
                self._kernel_hat
                if positive
                else sfft.rfft2(self._wrapped(np.abs(self.kernel)), s=self.fft_shape)
            )
        f_hat = sfft.rfft2(self.scatter(x), s=self.fft_shape)
        out = sfft.irfft2(f_hat * self._abs_hat, s=self.fft_shape)[: self.nx, : self.ny]
        return out.ravel()[self.zones]

    def row_extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(max_j W[i, j], min_j W[i, j])`` over the operator's zones
        ``j``, for every row ``i``, from the kernel of the zones' bounding
        box (:func:`~binlin.contact.toeplitz.offset_extremes`): ``O(N)``
        memory, and ``O(N)`` time for zones that fill their box (the
        default: the whole grid), ``n^2`` for zones with holes."""
        i, j = self._i - self._i.min(), self._j - self._j.min()
        h, w = int(i.max()) + 1, int(j.max()) + 1
        box = self.kernel[self.nx - h : self.nx + h - 1, self.ny - w : self.ny + w - 1]
        zones = np.zeros((h, w), dtype=bool)
        zones[i, j] = True
        return offset_extremes(box, zones, (i, j))

    def norm_inf_cost(self) -> float:
        m = 4.0 * self.kernel.size  # one FFT of the doubled grid
        return m * max(1.0, np.log2(m))

    def restrict(self, zones: Any) -> BlockToeplitzOperator:
        """The operator on a subset of the grid (flat grid indices), sharing
        the kernel and its transform."""
        return BlockToeplitzOperator(
            self.kernel, zones=zones, symmetric=self.symmetric, _kernel_hat=self._kernel_hat
        )
