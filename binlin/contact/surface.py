r"""Frictionless contact of a rough or curved surface with a rigid flat: a
three-dimensional elastic half-space on a uniform rectangular grid.

The discrete problem is the paper's (Allwood, sections 2-3). Zone ``(i, j)``
is the ``dx x dy`` cell centred at ``(x[i], y[j])`` carrying a uniform
pressure ``p_ij``; its initial separation is ``g_ij`` (the paper's ``v``,
eq. 2). The displacement of zone ``(i, j)`` is

.. math::

    u_{ij} = \sum_{k,l} K[i-k,\, j-l]\; p_{kl},

with ``K`` Love's rectangle influence (:mod:`binlin.contact.love`), so the
weighting-function matrix of eq. 1 (``W f = u`` with ``f = p dx dy``) is
block-Toeplitz (:mod:`binlin.contact.block_toeplitz`). The deformed gap is
``d = g + u - D`` (eq. 2) and each zone is either in contact (``p > 0``,
``d = 0``) or not (``p = 0``, ``d > 0``), Table 1. With the load ``F``
prescribed and the approach ``D`` unknown this is the mixed LCP of eq. 9/14,

.. math::

    \begin{bmatrix} d \\ 0 \end{bmatrix} =
    \begin{bmatrix} K & \mathbf 1 \\ \mathbf 1' & 0 \end{bmatrix}
    \begin{bmatrix} p \\ -D \end{bmatrix} +
    \begin{bmatrix} g \\ -F/(dx\,dy) \end{bmatrix},
    \qquad p \ge 0,\; d \ge 0,\; p' d = 0,

and with ``D`` prescribed it is the plain LCP ``d = K p + (g - D)``.

**Only what the solution needs is modelled.** Because ``K > 0`` and
``p >= 0``, ``u >= 0``, so a zone in contact has ``g_i = D - u_i <= D``.
Under prescribed ``D`` the zones with ``g > D`` are left out. Under a
prescribed load an upper bound on ``D`` follows from ``d >= 0``: for any
probability weights ``mu`` on the zones,

.. math::

    D - g_{\min} \le \sum_j \mu_j (g_j - g_{\min} + u_j)
               = \mu'(g - g_{\min}) + f' W \mu
               \le \mu'(g - g_{\min}) + F \max_k (W\mu)_k ,

(``W`` symmetric, ``f >= 0``, ``1'f = F``). Taking ``mu`` uniform on the
``m`` zones of least gap, ``(W mu)_k`` is at most ``S_m / (m dx dy)``, where
``S_m`` is the sum of the ``m`` largest kernel entries (a row of ``W`` holds
each offset at most once), so

.. math::

    D - g_{\min} \le \delta_b = \min_m \Big[\bar g'_m + \frac{F S_m}{m\,dx\,dy}\Big],

with ``bar g'_m`` the mean of the ``m`` least values of ``g - g_min``. The
bound is rigorous and cheap (two sorts); for a Hertzian gap it is about
``1.07 D`` (the optimum is a disc of radius ``1.19 a``). Zones with
``g - g_min > delta_b`` cannot close and are left out.

**Solution.** The active-set iteration is the paper's (section 4.2: reverse
every mis-specified zone, eq. 6 / 25), run at kernel level for speed: each
iterate factorises only the active block ``K(A, A)`` (Cholesky: ``K`` is
symmetric positive definite, the point of the paper's section 8), gathers
its entries from the kernel by offset and keeps the factor from one iterate
to the next, or, for active sets too large to factorise, solves by
projected conjugate gradients with FFT products over the contact's bounding
box; the gap on every zone is one zero-padded FFT convolution. The first
estimate comes from the same problem solved on a grid coarsened by two
(recursively), so the fine grid typically needs a few iterations. Should
the iteration stall, the engine (:func:`binlin.solve`, safeguarded
pivoting) takes over from where it got.

**Verification.** The reported :class:`~binlin.Solution` is certified by
:func:`binlin.solution.certify` against the reduced LCP (its operator is the
lazy block-Toeplitz restriction to the modelled zones, so ``w`` is
recomputed from the original kernel and gap), and the physical conditions
are then checked on *all* zones of the grid, the ones left out included:
no penetration, no tension, complementarity, and total force equal to the
load (:attr:`SurfaceContact.verification`).

**Scaling** (the paper's section 8 warns about conditioning). Internally
distances are divided by ``L = delta_b`` (or ``D - g_min``) and pressures by
``P = E* L / h`` with ``h = sqrt(dx dy)``, so the kernel's diagonal is about
``1.12``, gaps lie in ``[0, 1]`` and the approach is of order one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import blas, lapack

from ..arrays import real_array
from ..engine.driver import METHODS, checked_options
from ..engine.policies import AbstractPolicy
from ..engine.threads import parallel, serial
from ..errors import ParameterError, ProblemError
from ..flags import check_flag
from ..operators import BorderedOperator, DenseOperator
from ..problem import LCP
from ..solution import IterationRecord, Solution, Status
from .block_toeplitz import BlockToeplitzOperator
from .checks import (
    CONTROL_HINT,
    choice,
    count,
    finite,
    finite_array,
    no_unknown_options,
    positive,
    scales_in_range,
    uniform_spacing,
    zone_mask,
)
from .love import love_rectangle
from .scene import EDGE_NOTE, result_verdict, reversal_energy_fell, unsolved

__all__ = ["surface_contact", "SurfaceContact", "love_kernel", "deformation_bound"]

#: grids of at most this many zones are solved directly (no coarser estimate)
_COARSEST = 1024
#: block-pivot steps without fewer mis-specified zones before the engine takes over
_MAX_STALL = 3
#: precision of the active-block factor (refined to double against the kernel)
_FACTOR_DTYPE = np.float32
_POTRF, _POTRS, _TRSM = lapack.spotrf, lapack.spotrs, blas.strsm
#: iterative refinement of each iterate: relative residual goal and step limit
_REFINE_RTOL, _REFINE_STEPS = 1e-12, 8
#: factorise the active block while n^3 < _DIRECT_RATIO * P log2 P (P: the FFT
#: size of the active zones' bounding box), else conjugate gradients (set by
#: timing both on Hertz spheres and rough surfaces of 64^2 to 512^2 zones)
_DIRECT_RATIO = 1e4
#: conjugate-gradient step limit for one iterate
_CG_MAX_STEPS = 5000
#: default iteration limit of the kernel-level iteration, and that of each
#: coarser grid's (the first estimate needs no more than a rough answer)
_MAX_ITER, _COARSE_MAX_ITER = 200, 50
#: the methods of :func:`surface_contact`: the kernel-level iteration, or
#: binlin.solve's on the reduced LCP ("engine": its default, "auto")
_METHODS = ("fft", "engine", *METHODS)


def love_kernel(nx: int, ny: int, dx: float, dy: float, E_star: float = 1.0) -> np.ndarray:
    """The ``(2 nx - 1) x (2 ny - 1)`` array of Love influences between
    cells of a uniform grid: ``K[a + nx - 1, b + ny - 1]`` is the displacement
    (m per Pa of pressure) of a cell centre at offset ``(a dx, b dy)`` from a
    ``dx x dy`` cell under unit pressure (Johnson 1985, eq. 3.25). The
    kernel is even in both offsets, so one quadrant is evaluated.

    Raises
    ------
    ProblemError
        Naming ``nx`` or ``ny`` (not a positive integer), ``dx`` or ``dy``
        (not positive and finite) or ``E_star``.
    """
    nx, ny = count(nx, "nx", "cells"), count(ny, "ny", "cells")
    dx, dy = positive(dx, "dx", "the cell width in m"), positive(dy, "dy", "the cell width in m")
    E_star = positive(E_star, "E_star", "in Pa")
    a = np.arange(nx) * dx
    b = np.arange(ny) * dy
    Q = love_rectangle(a[:, None], b[None, :], dx / 2, dy / 2, E_star=E_star)
    Q = np.concatenate([Q[:0:-1], Q], axis=0)
    return np.ascontiguousarray(np.concatenate([Q[:, :0:-1], Q], axis=1))


def deformation_bound(gap: Any, kernel: Any, force: float) -> tuple[float, int]:
    r"""The rigorous bound ``delta_b >= D - min(gap)`` of the module
    docstring.

    Parameters
    ----------
    gap : array_like
        Initial separation of every zone (finite, at least one zone).
    kernel : array_like
        Every influence coefficient (``W``'s entries: displacement per unit
        of the loading variable; for pressures, ``K / (dx dy)`` per newton),
        at least as many as there are zones (a row of ``W`` holds each
        offset at most once).
    force : float
        The total of the loading variable (the load ``F``), positive.

    Returns
    -------
    delta_b : float
        The bound, in the units of ``gap``.
    m : int
        The number of least-gap zones whose uniform weighting attains it.

    Raises
    ------
    ProblemError
        Naming the argument that is empty, not finite, too short or not
        positive.
    """
    g = finite_array(gap, "gap", copy=False).ravel()
    K = finite_array(kernel, "kernel", copy=False).ravel()
    force = positive(force, "force", "the total load")
    if g.size == 0:
        raise ProblemError("gap: needs at least one zone")
    if K.size < g.size:
        raise ProblemError(
            f"kernel: has {K.size} entries for {g.size} zones; give every influence "
            "coefficient of the grid (a row of W holds each offset at most once)"
        )
    return _deformation_bound(g, K, force)


def _deformation_bound(gap: np.ndarray, kernel: np.ndarray, force: float) -> tuple[float, int]:
    """:func:`deformation_bound` of checked arrays (the scene checks the
    scales of a bound out of range itself)."""
    gp = np.sort((gap - gap.min()).ravel())
    m = np.arange(1, gp.size + 1)
    # the largest kernel entries: a row of W holds each offset at most once
    top = np.sort(kernel.ravel())[::-1][: gp.size]
    bound = np.cumsum(gp) / m + force * np.cumsum(top) / m
    k = int(np.argmin(bound))
    return float(bound[k]), k + 1


@dataclass(frozen=True)
class SurfaceContact:
    """The result of :func:`surface_contact` (SI units; arrays shaped like
    the input gap; names as in :class:`binlin.contact.ContactResult`).

    A result that is not verified (``success`` False) reports no contact
    state, as :class:`~binlin.contact.ContactResult` does: ``pressure``,
    ``gap``, ``displacement``, ``total_force``, ``contact_area``,
    ``stored_energy``, under load control ``approach`` and under approach
    control ``load`` are NaN, and ``in_contact`` is all False. The last
    iterate stays in ``solution`` for inspection (scaled:
    ``pressure_scale``, ``length_scale``), its residuals in
    ``verification``, and ``init=`` given the result continues from it.

    Attributes
    ----------
    x, y : ndarray
        Zone centres (m).
    initial_gap : ndarray
        The initial separation ``g`` given (the paper's ``v``, eq. 2).
    E_star : float
        Combined modulus (Pa).
    pressure : ndarray
        Contact pressure per zone (Pa), zero out of contact.
    approach : float
        Rigid-body approach ``D`` (m), measured on the datum of ``initial_gap``.
    in_contact : ndarray of bool
        The contact mask (zones whose pressure is basic; none when not
        verified).
    gap : ndarray
        Deformed separation ``d = g + u - D`` (m, eq. 2), zero in contact.
    displacement : ndarray
        Elastic surface displacement ``u`` (m).
    total_force : float
        ``sum(p) dx dy`` (N); equals ``load`` under load control.
    load : float
        The prescribed load, or the force that the prescribed approach needs.
    contact_area : float
        Number of zones in contact times ``dx dy`` (m^2).
    stored_energy : float
        Elastic strain energy ``1/2 sum(p u) dx dy`` (J).
    modelled : ndarray of bool
        The zones kept in the LCP (the others cannot close; see
        :attr:`deformation_bound`).
    deformation_bound : float
        ``delta_b`` (m): the bound on ``D - min(g)`` used to leave zones out.
    length_scale, pressure_scale : float
        The internal scales ``L`` (m) and ``P`` (Pa) of ``solution``'s
        lengths and pressures.
    solution : Solution
        The certified solution of the reduced LCP (scaled units; rows: the
        ``modelled`` zones in grid order, then ``-D`` under load control).
    verification : dict
        Physical residuals on all zones (of the last iterate when the
        result is not verified), relative: ``penetration``
        (``max(-d) / L``), ``tension`` (``max(-p) / max p``),
        ``complementarity`` (``max |p d| / (max p L)``), ``force``
        (``|sum(p) dx dy - F| / F``), and ``ok``.
    success : bool
        ``solution.success`` and ``verification["ok"]``.
    """

    x: np.ndarray
    y: np.ndarray
    initial_gap: np.ndarray
    E_star: float
    pressure: np.ndarray
    approach: float
    in_contact: np.ndarray
    gap: np.ndarray
    displacement: np.ndarray
    total_force: float
    load: float
    contact_area: float
    stored_energy: float
    modelled: np.ndarray
    deformation_bound: float
    length_scale: float
    pressure_scale: float
    solution: Solution = field(repr=False)
    verification: dict = field(repr=False)
    success: bool = False
    seconds: float = 0.0

    @property
    def n_contact(self) -> int:
        """Number of zones in contact."""
        return int(self.in_contact.sum())

    @property
    def force(self) -> np.ndarray:
        """Force carried by each zone, ``p dx dy`` (N)."""
        return self.pressure * float((self.x[1] - self.x[0]) * (self.y[1] - self.y[0]))

    @property
    def n_zones(self) -> int:
        """Zones of the grid."""
        return int(self.gap.size)

    @property
    def n_modelled(self) -> int:
        """Zones that entered the LCP (the others cannot close)."""
        return int(self.modelled.sum())

    @property
    def reaches_grid_edge(self) -> bool:
        """Whether a zone on the boundary of the grid (its first or last row
        or column) is in contact: the contact reaches the edge of the
        modelled grid, beyond which nothing is modelled, so it may extend
        further (the grid may be too small for the load); :meth:`summary`
        says so."""
        c = self.in_contact
        return bool(c[0].any() or c[-1].any() or c[:, 0].any() or c[:, -1].any())

    @property
    def energy_history(self) -> np.ndarray:
        """The paper's ``U = F x D`` (eq. 26, scaled units) at each iteration
        (empty under approach control, which has no equality row)."""
        e = self.solution.energy_history
        return e[np.isfinite(e)]

    @property
    def energy_fell(self) -> bool | None:
        """Whether ``U`` decreased strictly at every reversal iteration
        (vacuously True when the first estimate was the answer; ``None``
        under approach control, or when the engine's fallback went to
        iterates that are not the paper's, such as Lemke's pivots: see
        :func:`binlin.contact.scene.reversal_energy_fell`)."""
        return reversal_energy_fell(self.solution.trace)

    def summary(self) -> str:
        """A short multi-line report: for a verified result the contact,
        with a note when it reaches the edge of the grid; for one not
        verified, that no state is reported and why."""
        v = self.verification
        if self.success:
            state = (
                f"load {self.load:.6g} N, total force {self.total_force:.6g} N, "
                f"approach {self.approach:.6g} m, contact area {self.contact_area:.6g} m^2, "
                f"peak pressure {self.pressure.max():.6g} Pa\n"
            )
        else:
            why = "" if self.solution.success else f": {self.solution.message}"
            state = (
                "no contact state reported (its fields are NaN; the last iterate, in scaled "
                f"units, is in .solution): {self.solution.status.value}{why}\n"
            )
        edge = f"\n{EDGE_NOTE}" if self.reaches_grid_edge else ""
        return (
            f"surface contact on {self.gap.shape[0]} x {self.gap.shape[1]} zones "
            f"({self.n_modelled} modelled, {self.n_contact} in contact): "
            f"{result_verdict(self.success, self.solution)}\n"
            f"{state}"
            f"solver: {self.solution.method}, {self.solution.iterations} iterations, "
            f"{self.seconds:.4g} s; "
            f"certificate: {self.solution.certificate}\n"
            f"all zones: penetration {v['penetration']:.1e}, tension {v['tension']:.1e}, "
            f"complementarity {v['complementarity']:.1e}, force {v['force']:.1e}"
            f"{edge}"
        )


# -- input checks ------------------------------------------------------------
# -- the kernel-level active-set iteration -----------------------------------
class _Level:
    """One grid level in scaled units: kernel ``K / h`` (pressure scale
    ``E* L / h``, length scale ``L``), scaled gap ``q`` and load ``s``
    (``sum z = s``; ``None`` for a prescribed approach)."""

    def __init__(
        self,
        q: np.ndarray,
        dx: float,
        dy: float,
        h: float,
        s: float | None,
        cand: np.ndarray,
        kernel: np.ndarray | None = None,
    ) -> None:
        self.nx, self.ny = q.shape
        self.q, self.dx, self.dy, self.h, self.s, self.cand = q, dx, dy, h, s, cand
        self.kernel = love_kernel(self.nx, self.ny, dx, dy) / h if kernel is None else kernel
        self.op = BlockToeplitzOperator(self.kernel, symmetric=True)
        kw = 2 * self.ny - 1
        self._kflat = self.kernel.ravel().astype(_FACTOR_DTYPE)
        self._kw = kw

    def block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``K(rows, cols)`` in the factor's precision, gathered from the
        kernel by offset (one int32 index array: the kernel has ``4 N``
        entries)."""
        kr = (rows // self.ny * self._kw + rows % self.ny).astype(np.int32)
        kc = (cols // self.ny * self._kw + cols % self.ny).astype(np.int32)
        kc -= np.int32((self.nx - 1) * self._kw + self.ny - 1)
        return np.take(self._kflat, np.subtract.outer(kr, kc))


class _ActiveFactor:
    r"""Cholesky factor ``K(A, A) = U'U`` of the active block, kept from one
    iterate to the next.

    The active zones are held in a fixed priority order (zones deep inside
    the estimated contact first, those near its edge and the candidates
    last), so a change of the active set, which happens at the edge, leaves
    a leading block of ``U`` valid. With ``k`` zones kept in front and ``m``
    new ones behind,

    .. math::

        U_{11}' U_{12} = K_{12}, \qquad U_{22}' U_{22} = K_{22} - U_{12}' U_{12},

    costs ``O(k^2 m + k m^2 + m^3)`` instead of ``(k + m)^3 / 3``, and only
    the new columns of ``K(A, A)`` are gathered from the kernel.

    The factor is held in single precision (half the time and memory of
    the ``O(n^3)`` step); the caller refines every solve against the kernel
    in double precision, which converges because ``K(A, A)`` is well
    conditioned (``cond ~ sqrt(n)`` for the ``1/r`` kernel), so the iterate
    is accurate to double precision.
    """

    def __init__(self, level: _Level, rank: np.ndarray) -> None:
        self.level, self.rank = level, rank
        self.order = np.empty(0, dtype=np.int64)
        self.U = np.empty((0, 0), dtype=_FACTOR_DTYPE, order="F")

    def update(self, active: np.ndarray) -> bool:
        """Refactor for the active zones (grid indices); False if the block
        is not numerically positive definite."""
        new = active[np.argsort(self.rank[active], kind="stable")]
        old = self.order
        m = min(old.size, new.size)
        diff = np.flatnonzero(old[:m] != new[:m])
        k = int(diff[0]) if diff.size else m
        head, tail = new[:k], new[k:]
        U = np.empty((new.size, new.size), dtype=_FACTOR_DTYPE, order="F")
        S = self.level.block(tail, tail)
        t = float(tail.size)
        if k:
            U11 = self.U if k == old.size else np.asfortranarray(self.U[:k, :k])
            K12 = np.asfortranarray(self.level.block(head, tail))
            with parallel(float(k) * k * t):
                U12 = _TRSM(1.0, U11, K12, trans_a=1)
            U[:k, :k] = U11
            U[:k, k:] = U12
            U[k:, :k] = 0.0
            with parallel(k * t * t):
                S -= U12.T @ U12
        with parallel(t**3 / 3.0):
            c, info = _POTRF(S, lower=False, clean=True)
        if info != 0:
            return False
        U[k:, k:] = c
        self.order, self.U = new, U
        return True

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """An approximate ``K(A, A)^{-1} rhs`` for the rows in :attr:`order`."""
        scale = max(float(np.abs(rhs).max(initial=0.0)), np.finfo(float).tiny)
        x = _POTRS(self.U, np.asfortranarray(rhs / scale, dtype=_FACTOR_DTYPE), lower=False)[0]
        return x.astype(np.float64) * scale


def _factorise(level: _Level, A: np.ndarray) -> bool:
    """Whether to factorise ``K(A, A)`` (cost ``n^3 / 3`` at BLAS-3 speed)
    rather than solve by CG (some tens of FFT products over the bounding box
    of ``A``, ``P log2 P`` each for an FFT of ``P`` points)."""
    i, j = np.divmod(A, level.ny)
    n_fft = 4.0 * (i.max() - i.min() + 1) * (j.max() - j.min() + 1)
    return float(A.size) ** 3 < _DIRECT_RATIO * n_fft * np.log2(n_fft)


def _box_product(level: _Level, A: np.ndarray):
    """``v -> (K p)[A]`` for the pressures ``p`` that are ``v`` on the zones
    ``A`` and zero elsewhere: an FFT over the bounding box of ``A`` (the
    offsets within it are all the product reads), not over the grid."""
    i, j = np.divmod(A, level.ny)
    (i0, i1), (j0, j1) = (i.min(), i.max() + 1), (j.min(), j.max() + 1)
    bi, bj = i1 - i0, j1 - j0
    ci, cj = level.nx - 1, level.ny - 1
    box = BlockToeplitzOperator(level.kernel[ci - bi + 1 : ci + bi, cj - bj + 1 : cj + bj])
    in_box = (i - i0) * bj + (j - j0)

    def K(v: np.ndarray) -> np.ndarray:
        f = np.zeros(bi * bj)
        f[in_box] = v
        return box.convolve_grid(f.reshape(bi, bj)).ravel()[in_box]

    return K


def _direct_solve(level: _Level, factor: _ActiveFactor, s: float | None):
    """The iterate of the active set ``factor.order``: factor solves refined
    in double precision against the kernel (by FFT over the active zones'
    bounding box), then the displacement of every zone (by FFT over the
    grid). Returns ``(p, u, D)`` on the grid (scaled)."""
    qf, A = level.q.ravel(), factor.order
    K = _box_product(level, A)
    p = np.zeros(qf.size)
    ra, rb, D = -qf[A], (0.0 if s is None else s), 0.0
    if s is None:
        dz = factor.solve(ra)
    else:  # K^-1 1 and K^-1 (-g) in one pass over the factor
        y1, dz = factor.solve(np.column_stack([np.ones(A.size), ra])).T
    goal = _REFINE_RTOL * max(float(np.abs(qf[A]).max(initial=0.0)), 1.0)
    for step in range(_REFINE_STEPS):
        if step:
            dz = factor.solve(ra)
        if s is not None:
            # eliminate the equality row of eq. 9: z = K^-1 a + D K^-1 1, 1'z = b
            dD = (rb - dz.sum()) / y1.sum()
            dz, D = dz + dD * y1, D + dD
        p[A] += dz
        ra = -qf[A] - K(p[A]) + D
        rb = 0.0 if s is None else s - p[A].sum()
        if np.abs(ra).max(initial=0.0) <= goal and abs(rb) <= goal * max(abs(s or 0.0), 1.0):
            break
    # the gap on every zone, which the caller checks, from the whole grid
    u = level.op.convolve_grid(p.reshape(level.q.shape)).ravel()
    return p, u, D


def _cg_solve(level: _Level, A: np.ndarray, z0: np.ndarray, s: float | None):
    r"""The iterate of the active set ``A`` by (projected) conjugate
    gradients with the kernel applied by FFT, for active sets too large to
    factorise: minimise ``1/2 z'K z + q'z`` over ``z(A)`` (with ``1'z = s``
    under load control, by projecting onto ``1^perp``); at the minimum
    ``K z + q = D`` on ``A``. ``K(A, A)`` is symmetric positive definite and
    well conditioned, so CG converges in ``O(sqrt(n))`` steps; ``z0`` (the
    previous iterate) warm-starts it. The products need only the offsets
    within the bounding box of ``A``, so they are FFTs of the box (a
    concentrated contact is a small part of the grid). Returns
    ``(p, u, D, converged)``."""
    qf, shape = level.q.ravel(), level.q.shape
    qA = qf[A]
    K = _box_product(level, A)

    def P(v: np.ndarray) -> np.ndarray:
        return v if s is None else v - v.mean()

    z = z0.copy() if s is None else z0 + (s - z0.sum()) / A.size
    Kz = K(z)
    g = P(Kz + qA)
    d, gg = -g, float(g @ g)
    goal = _REFINE_RTOL * max(float(np.abs(qA).max(initial=0.0)), 1.0)
    converged = False
    for it in range(_CG_MAX_STEPS):
        if np.abs(g).max(initial=0.0) <= goal:
            converged = True
            break
        Kd = K(d)
        alpha = gg / float(d @ Kd)
        z += alpha * d
        Kz += alpha * Kd
        if it % 50 == 49:  # recompute against drift of the recurrence
            Kz = K(z)
            g = P(Kz + qA)
        else:
            g = g + alpha * P(Kd)
        gg, gg_old = float(g @ g), gg
        d = -g + (gg / gg_old) * d
    p = np.zeros(qf.size)
    p[A] = z
    u = level.op.convolve_grid(p.reshape(shape)).ravel()
    D = 0.0 if s is None else float(np.mean(u[A] + qA))
    return p, u, D, converged


def _iterate(
    level: _Level,
    active: np.ndarray,
    score: np.ndarray,
    tol: float,
    max_iter: int,
    records: list | None,
    guess: np.ndarray | None = None,
):
    """Block principal pivoting (the paper's rule) on one level.

    ``score`` orders the zones for :class:`_ActiveFactor` (highest first);
    ``guess`` (scaled pressures on the grid) warm-starts the iterative solve
    of large active sets. Returns ``(status, active_mask, p_grid, D)`` with
    ``p`` and ``D`` scaled; ``status`` is ``"solved"``, ``"stalled"`` or
    ``"singular"``."""
    q, cand, s = level.q, level.cand.ravel(), level.s
    qf = q.ravel()
    act = active.ravel() & cand
    if not act.any():
        act[np.flatnonzero(cand)[np.argmin(qf[cand])]] = True
    rank = np.empty(qf.size, dtype=np.int64)
    rank[np.lexsort((qf, -score.ravel()))] = np.arange(qf.size)
    factor = _ActiveFactor(level, rank)
    best, stall, D = np.inf, 0, 0.0
    p = np.zeros(qf.size) if guess is None else np.maximum(guess.ravel(), 0.0)
    it = 0
    while True:
        t0 = time.perf_counter()
        A = np.flatnonzero(act)
        if A.size == 0:  # every zone left (approach control: a gap everywhere)
            p, u, D = np.zeros(qf.size), np.zeros(qf.size), 0.0
        elif _factorise(level, A):
            if not factor.update(A):
                return "singular", act, p, D
            A = factor.order
            p, u, D = _direct_solve(level, factor, s)
        else:
            p, u, D, converged = _cg_solve(level, A, p[A], s)
            if not converged:
                return "stalled", act, p, D
        zA = p[A]
        d = qf + u - D
        tz = tol * max(float(np.abs(zA).max(initial=0.0)), 1e-300)
        tw = tol * max(float(np.abs(qf[cand]).max(initial=0.0)), abs(D), 1e-300)
        leave = act & (p < -tz)
        enter = cand & ~act & (d < -tw)
        n_bad = int(leave.sum() + enter.sum())
        if records is not None:
            records.append((it, A, n_bad, D, zA, time.perf_counter() - t0))
        if n_bad == 0:
            return "solved", act, p, D
        if n_bad < best:
            best, stall = n_bad, 0
        else:
            stall += 1
        if stall >= _MAX_STALL or it >= max_iter:
            return "stalled", act, p, D
        act = (act & ~leave) | enter
        it += 1


def _estimate(
    level: _Level, tol: float, max_iter: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """First estimate of the contact mask, a score ordering the zones from
    deep inside the contact to outside it, and a guess of the (scaled)
    pressure where there is one.

    The problem is solved on the grid coarsened by two (recursively) and its
    pressure interpolated bilinearly (mask: positive pressure; score and
    guess: the pressure). On the coarsest grid: the ``m`` zones of least gap that attain
    the deformation bound (load control) or the zones with ``g < D``, scored
    by ``-g``. Each coarser grid's iteration is limited to ``max_iter``."""
    nx, ny = level.nx, level.ny
    if nx * ny <= _COARSEST or min(nx, ny) < 8:
        if level.s is None:
            return level.q < 0, -level.q, None
        gp = level.q - level.q.min()
        _, m = _deformation_bound(gp, level.kernel, level.s)
        mask = np.zeros(nx * ny, dtype=bool)
        mask[np.argsort(gp.ravel(), kind="stable")[:m]] = True
        return mask.reshape(nx, ny), -level.q, None
    qc = level.q[::2, ::2]
    # the same load on cells four times larger: sum z is a quarter
    cc = level.cand[::2, ::2] | (qc == qc.min())  # never an empty candidate set
    coarse = _Level(
        qc, 2 * level.dx, 2 * level.dy, level.h, None if level.s is None else level.s / 4, cc
    )
    mask, score, guess = _estimate(coarse, tol, max_iter)
    _, _, p, _ = _iterate(coarse, mask, score, tol, max_iter, None, guess)
    pc = p.reshape(qc.shape)
    fi, fj = np.arange(nx) / 2.0, np.arange(ny) / 2.0
    i0 = np.minimum(fi.astype(int), pc.shape[0] - 1)
    j0 = np.minimum(fj.astype(int), pc.shape[1] - 1)
    i1, j1 = np.minimum(i0 + 1, pc.shape[0] - 1), np.minimum(j0 + 1, pc.shape[1] - 1)
    wi, wj = (fi - i0)[:, None], (fj - j0)[None, :]
    pf = (1 - wi) * ((1 - wj) * pc[np.ix_(i0, j0)] + wj * pc[np.ix_(i0, j1)]) + wi * (
        (1 - wj) * pc[np.ix_(i1, j0)] + wj * pc[np.ix_(i1, j1)]
    )
    return pf > 0, pf, pf


# -- the entry point -----------------------------------------------------------
def surface_contact(
    x: Any,
    y: Any,
    gap: Any,
    E_star: float,
    load: float | None = None,
    *,
    approach: float | None = None,
    dense: bool = False,
    method: str = "fft",
    init: Any = None,
    tol: float | None = None,
    max_iter: int | None = None,
    policy: str | AbstractPolicy | None = None,
    throw: bool = False,
    **unknown: Any,
) -> SurfaceContact:
    r"""Frictionless contact of an elastic half-space with a rigid flat on a
    uniform grid (see the module docstring for the model, the bound that
    leaves zones out, the solver and the verification).

    Parameters
    ----------
    x, y : array_like, shape (nx,), (ny,)
        Uniformly spaced zone centres (m), at least 2 each.
    gap : array_like, shape (nx, ny)
        Initial separation ``g[i, j]`` at ``(x[i], y[j])`` (m); the datum is
        arbitrary (a constant shifts the approach).
    E_star : float
        Combined modulus ``1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2`` (Pa);
        see :func:`binlin.contact.influence.combined_modulus`.
    load : float, optional
        Total normal force ``F`` (N): the paper's load control, an MLCP with
        one free row (eq. 9 / 14) and unknown approach.
    approach : float, keyword-only, optional
        Prescribed approach ``D`` (m) instead of ``load`` (a plain LCP),
        measured on the datum of ``gap``; one that closes no zone
        (``D <= min(gap)``) is no error: no pressure anywhere (at
        ``D = min(gap)`` the zone of least gap touches, unloaded, and may
        be reported in contact with zero pressure).
    dense : bool
        Hold the reduced LCP's matrix densely (for cross-checks; the default
        lazy block-Toeplitz operator never builds it).
    method : {"fft", "engine", "auto", "factor", "storage", "resolve", "schur", "lemke"}
        ``"fft"`` (default): the kernel-level iteration of this module (FFT
        gap, Cholesky of the active block), falling back to
        :func:`binlin.solve` (``method="auto"``) from its last active set if
        it stalls. A method of :func:`binlin.solve` (as for
        :func:`~binlin.contact.line_contact`): that method on the reduced
        LCP, from the same first estimate; ``"engine"`` is ``"auto"``.
    init : bool array shaped like ``gap`` or SurfaceContact, optional
        First estimate of the contact (warm start for load sweeps): a mask,
        or a previous result (its solution's active set and pressures, also
        when it was not verified); default the coarse-grid estimate.
    tol : float, optional
        Relative tolerance of the pivoting and of the certificate (default
        ``binlin.DEFAULT_TOL = 1e-9``).
    max_iter : int, optional
        Iteration limit. Given, it bounds every stage on its own, as in
        :func:`binlin.solve`: each coarser grid's iteration of the first
        estimate (default 50), the kernel-level iteration (default 200) and
        :func:`binlin.solve` (each of its stages; default its own).
    policy : str or AbstractPolicy, optional
        :func:`binlin.solve`'s pivoting rule, for its methods and for the
        fallback of ``"fft"`` (whose own iteration is the paper's rule,
        reversing every mis-specified zone).
    throw : bool
        Raise :class:`~binlin.SolveError` instead of returning a result that
        is not verified (a bool).
    **unknown
        Refused with a :class:`~binlin.ParameterError` naming them and
        listing the options, as by :func:`binlin.solve`.

    Returns
    -------
    SurfaceContact
        Pressure, approach, contact mask, deformed gap, force, area, energy
        (NaN when not verified), the :class:`~binlin.Solution` and the
        all-zone verification; ``reaches_grid_edge`` tells whether the
        contact reaches the boundary of the grid, which may then be too
        small for the load.

    Raises
    ------
    ProblemError
        For a non-uniform or too short grid, a gap of the wrong shape or
        with NaN, a non-positive modulus or load (a boolean or a complex
        number with a non-zero imaginary part included), both or neither of
        ``load`` and ``approach``, or an ``init`` that is neither a boolean
        mask shaped like ``gap`` nor a previous result on the same grid. (An
        approach that closes no zone gives the contact-free answer.)
    ParameterError
        For an unknown method, policy or keyword, a bad tolerance or
        iteration limit, a ``dense`` or ``throw`` that is not a bool, or a
        load, approach or modulus so far from the scale of the gaps and the
        grid that the scaled problem under- or overflows (naming the load
        or approach when its own scale is out of range, else ``E_star``).
    SolveError
        With ``throw``, when the result is not verified; the Solution is
        its ``solution``.

    Examples
    --------
    A sphere of radius 10 mm pressed with 1 N (Hertz: ``a = (3 F R / 4 E*)^(1/3)``):

    >>> import numpy as np
    >>> from binlin.contact.surface import surface_contact
    >>> x = y = np.linspace(-0.2e-3, 0.2e-3, 32)
    >>> gap = (x[:, None] ** 2 + y[None, :] ** 2) / (2 * 10e-3)
    >>> res = surface_contact(x, y, gap, 100e9, 1.0)
    >>> res.success, bool(abs(res.total_force - 1.0) < 1e-9)
    (True, True)
    """
    t_start = time.perf_counter()
    no_unknown_options(unknown, surface_contact)
    x, dx = uniform_spacing(x, "x")
    y, dy = uniform_spacing(y, "y")
    g = real_array(gap, "gap")
    if g.shape != (x.size, y.size):
        raise ProblemError(
            f"gap: expected shape (len(x), len(y)) = ({x.size}, {y.size}), got {g.shape}"
        )
    if not np.all(np.isfinite(g)):
        raise ProblemError(
            "gap: contains NaN or infinite values; every zone needs a finite separation"
        )
    E_star = positive(E_star, "E_star", "in Pa")
    if (load is None) == (approach is None):
        raise ProblemError(
            "load/approach: give exactly one, the total force (N) or the approach (m)"
        )
    D_pres = None
    if load is not None:
        load = positive(load, "load", "in N")
    else:
        D_pres = finite(approach, "approach", "the prescribed approach in m")
    method = choice(method, "method", _METHODS, ParameterError)
    engine_method = "auto" if method in ("fft", "engine") else method
    tol, _ = checked_options(engine_method, tol, max_iter, policy)
    dense = bool(check_flag(dense, "dense"))
    throw = bool(check_flag(throw, "throw"))
    # a given limit bounds every stage on its own (as binlin.solve's does)
    kernel_iter = _MAX_ITER if max_iter is None else int(max_iter)
    coarse_iter = min(_COARSE_MAX_ITER, kernel_iter)

    nx, ny = g.shape
    dA, h = dx * dy, float(np.sqrt(dx * dy))
    g_min = float(g.min())
    K1 = love_kernel(nx, ny, dx, dy)  # m per Pa for E* = 1
    if load is not None:
        with np.errstate(all="ignore"):  # a bound out of range is reported below
            delta_b, _ = _deformation_bound(g - g_min, K1 / (E_star * dA), load)
        L = delta_b
        # contact needs g - g_min <= D - g_min <= delta_b (margin for rounding)
        cand = (g - g_min) <= delta_b * (1 + 1e-9)
    else:
        assert D_pres is not None
        L = D_pres - g_min
        if L > 0:
            delta_b, cand = L, g < D_pres
        else:
            # no zone closes: no contact, which the reduced problem on the zone
            # of least gap alone certifies; lengths on the scale of the gaps
            delta_b, L, cand = 0.0, float(g.max() - D_pres) or h, g == g_min
    P = E_star * L / h
    # the verification divides by the pressure and length scales and their
    # product, and the result reports the total force and the energy (about
    # F L). Each is a power of the controlling input, E_star and the zone
    # size h (load control: L ~ F / (E* h), P ~ F / h^2; approach control:
    # L ~ D, P ~ E* D / h, the force on the nc candidate zones ~ P h^2 nc),
    # so the input named for a scale out of range is the one that contributes
    # most to it, in SI units
    with np.errstate(all="ignore"):  # a scale out of range is reported below
        L_, P_ = np.float64(L), np.float64(P)
        if load is not None:
            scales = {
                "length": (L_, (1.0, -1.0, -1.0)),
                "pressure": (P_, (1.0, 0.0, -2.0)),
                "pressure-length": (P_ * L_, (2.0, -1.0, -3.0)),
                "energy": (load * L_, (2.0, -1.0, -1.0)),
            }
        else:
            total = P_ * dA * int(cand.sum())
            scales = {
                "length": (L_, (1.0, 0.0, 0.0)),
                "pressure": (P_, (1.0, 1.0, -1.0)),
                "pressure-length": (P_ * L_, (2.0, 1.0, -1.0)),
                "total-force": (total, (1.0, 1.0, 1.0)),
                "energy": (total * L_, (2.0, 1.0, 1.0)),
            }
    control = load if load is not None else D_pres
    assert control is not None
    scales_in_range(
        (
            ("load" if load is not None else "approach", control, CONTROL_HINT),
            ("E_star", E_star, "give the modulus in Pa, on the scale of the load and the gaps"),
            ("x, y (the zone size sqrt(dx dy))", h, "give the zone centres in m"),
        ),
        **scales,
    )
    q_grid = (g - g_min) / L if load is not None else (g - D_pres) / L
    s = None if load is None else load / (P * dA)
    level = _Level(q_grid, dx, dy, h, s, cand, kernel=K1 / h)

    C = np.flatnonzero(cand.ravel())
    nc = C.size
    row_of = np.full(nx * ny, -1)
    row_of[C] = np.arange(nc)
    sub = level.op.restrict(C)
    A_op = DenseOperator(sub.to_dense(), symmetric=True) if dense else sub
    if s is None:
        problem = LCP(A_op, q_grid.ravel()[C], name=f"surface {nx}x{ny}, prescribed approach")
    else:
        problem = LCP(
            BorderedOperator(A_op, np.ones((nc, 1))),
            np.append(q_grid.ravel()[C], -s),
            free=[nc],
            name=f"surface {nx}x{ny}, load control",
        )

    # the thread policy of binlin.solve (binlin.engine.threads): one BLAS thread
    # for the many modest factor updates and solves, the threads back for a
    # large one (_ActiveFactor.update)
    with serial():
        guess = None
        if init is None:
            est, score, guess = _estimate(level, tol, coarse_iter)
        else:
            if isinstance(init, SurfaceContact):
                if init.in_contact.shape != g.shape:
                    raise ProblemError(
                        f"init: the previous SurfaceContact's grid is {init.in_contact.shape}, "
                        f"this one {g.shape}"
                    )
                # its solution's: the reported fields of one not verified are NaN
                est, p_prev = _on_grid(
                    init.solution, np.flatnonzero(init.modelled.ravel()), g.shape
                )
                score = guess = p_prev * (init.pressure_scale / P)
            else:
                est = zone_mask(init, g.shape, "init", "SurfaceContact")
                score = -q_grid
        est = est & cand

        def engine(start: np.ndarray) -> Solution:
            from ..engine.driver import solve

            mask = np.zeros(problem.n, dtype=bool)
            mask[row_of[np.flatnonzero(start.ravel())]] = True
            return solve(
                problem,
                method=engine_method,
                init=mask,
                tol=tol,
                max_iter=max_iter,
                policy=policy,
            )

        if method != "fft":
            sol = engine(est)
        else:
            records: list = []
            status, act, p, D = _iterate(level, est, score, tol, kernel_iter, records, guess)
            # a stalled or singular iteration, or an unverified answer: the engine
            # continues from the last active set
            if status == "solved":
                sol = _solution(problem, row_of, s, act, p, D, records, tol, t_start)
            if status != "solved" or not sol.success:
                sol = engine(act)
        result = _interpret(
            sol, x, y, g, E_star, load, D_pres, L, P, g_min, delta_b, level, C, t_start, tol
        )
    if throw and not result.success:
        raise unsolved(sol)
    return result


def _solution(problem, row_of, s, act, p, D, records, tol, t_start) -> Solution:
    """A :class:`~binlin.Solution` of the reduced LCP from the kernel-level
    iterate, certified against the problem's own operator and ``q``."""
    n = problem.n
    rows = row_of[np.flatnonzero(act)]
    z = np.zeros(n)
    z[rows] = p[np.flatnonzero(act)]
    state = np.full(n, -1, dtype=np.int8)
    state[rows] = 0
    if s is not None:
        z[-1], state[-1] = -D, 0
    trace = []
    prev = np.empty(0, dtype=np.int64)
    for it, A, n_bad, Dk, zA, sec in records:
        cur = row_of[A]
        toggled = cur if it == 0 else np.setxor1d(prev, cur)
        prev = cur
        qz = float(problem.q[cur] @ zA) + (0.0 if s is None else s * Dk)
        trace.append(
            IterationRecord(
                it,
                toggled.astype(np.int64),
                n_bad,
                cur.size + (s is not None),
                "init" if it == 0 else "block",
                None if s is None else float(s * Dk),
                0.5 * qz,
                sec,
            )
        )
    return Solution.certified(
        problem, Status.SOLVED, z, state, trace, len(records) - 1, "surface-fft", tol, t_start
    )


def _interpret(
    sol, x, y, g, E_star, load, approach, L, P, g_min, delta_b, level, C, t_start, tol
) -> SurfaceContact:
    """Physical fields on the whole grid from the reduced solution, and the
    verification of every zone (the ones left out included)."""
    nx, ny = g.shape
    dA = level.dx * level.dy
    nc = C.size
    in_contact, z = _on_grid(sol, C, g.shape)
    pressure = z * P
    u = level.op.convolve_grid(z) * L
    D = g_min - float(sol.z[nc]) * L if load is not None else float(approach)
    d = g + u - D
    total = float(pressure.sum() * dA)
    p_max = max(float(pressure.max()), np.finfo(float).tiny)
    verification = {
        "penetration": max(0.0, -float(d.min())) / L,
        "tension": max(0.0, -float(pressure.min())) / p_max,
        # each factor scaled first: their product may underflow where the ratio does not
        "complementarity": float(np.abs((pressure / p_max) * (d / L)).max()),
        "force": abs(total - load) / load if load is not None else 0.0,
    }
    verification["ok"] = bool(all(v <= tol for v in verification.values()))
    success = bool(sol.success and verification["ok"])
    if success:
        d[in_contact] = 0.0
    else:  # no state is reported (the iterate stays in sol)
        pressure, u, d = (np.full(g.shape, np.nan) for _ in range(3))
        D = np.nan if load is not None else D
        in_contact = np.zeros(g.shape, dtype=bool)
        total = np.nan
    modelled = np.zeros(nx * ny, dtype=bool)
    modelled[C] = True
    return SurfaceContact(
        x=x,
        y=y,
        initial_gap=g,
        E_star=E_star,
        pressure=pressure,
        approach=D,
        in_contact=in_contact,
        gap=d,
        displacement=u,
        total_force=total,
        load=total if load is None else load,
        contact_area=float(in_contact.sum() * dA) if success else np.nan,
        stored_energy=0.5 * float((pressure * u).sum() * dA),
        modelled=modelled.reshape(nx, ny),
        deformation_bound=delta_b,
        length_scale=L,
        pressure_scale=P,
        solution=sol,
        verification=verification,
        success=success,
        seconds=time.perf_counter() - t_start,
    )


def _on_grid(sol: Solution, C: np.ndarray, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """The contact mask and scaled pressure on the grid of ``shape`` from
    the reduced solution ``sol``, whose zones are the grid's ``C``."""
    nc = C.size
    mask = np.zeros(shape, dtype=bool)
    z = np.zeros(shape)
    mask.ravel()[C] = sol.active[:nc]
    z.ravel()[C] = sol.z[:nc]
    return mask, z
