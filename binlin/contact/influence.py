r"""Influence functions of elastic contact: the columns of the paper's ``[W]``.

The weighting-function matrix of the paper (eq. 1, ``[W] f = u``) maps the
force carried by each zone to the normal displacement of every zone. Here
``u`` is the displacement *into* the bodies (compression), so ``W`` is a
compliance with positive diagonal, and the separation of eq. 2 is
``d = v + u - D``.

Two bodies in frictionless contact combine through the effective (contact)
modulus

.. math::

    \frac{1}{E^*} = \frac{1-\nu_1^2}{E_1} + \frac{1-\nu_2^2}{E_2}

(Johnson, *Contact Mechanics*, 1985, chapter 4, Hertz theory; for the
paper's body on a *rigid* flat, ``E2 = inf`` and ``E* = E/(1 - nu^2)``).

Plane strain (a half-plane, the paper's section 7):

* :func:`flamant_line_force`: a line force on a half-plane (Flamant 1892,
  Timoshenko and Goodier, *Theory of Elasticity*, p. 85, as the paper cites).
  Its displacement grows without bound logarithmically, so it needs a
  *reference radius* ``R`` where the displacement is taken as zero.
* :func:`johnson_strip`: uniform pressure on a strip ``|x| <= a``, the
  integral of Flamant's solution over the strip (the paper's eq. 49; Johnson
  1985, chapter 2, uniform normal pressure), with its arbitrary datum
  constant ``k``.

A constant ``c`` added to every entry of ``W`` (a change of datum) changes
only the approach: with the load fixed, ``sum f = F`` gives ``W f + c F``,
absorbed by ``D -> D + c F``. Forces and contact set do not depend on it,
which is why the paper can say that ``k`` "does not affect the example".

Beam bending (the rolling mill, the paper's sections 1 and 8):

* :func:`simply_supported_beam`: the deflection of a simply supported
  Euler-Bernoulli beam (optionally with Timoshenko shear) under a unit point
  load. Its columns are *not* largest on the diagonal (the centre deflects
  most wherever the load acts), so the stability proof of section 5
  (eq. 33) does not cover it.

Kernels on a uniform grid (``strip_kernel``, ``flamant_kernel``) return the
first column of a symmetric Toeplitz ``W`` (entry ``k`` couples zones
``|i - j| = k``), in metres of displacement per (newton per metre) of zone
force: the zone force ``f_j`` is the line load carried by zone ``j`` (N/m in
plane strain), i.e. pressure times zone width.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.fft

from ..errors import ProblemError
from .checks import choice, count, finite, finite_array, positive
from .toeplitz import ToeplitzOperator

__all__ = [
    "combined_modulus",
    "johnson_strip",
    "johnson_datum",
    "flamant_line_force",
    "strip_kernel",
    "flamant_kernel",
    "positive_definite_datum",
    "simply_supported_beam",
    "beam_matrix",
]


def combined_modulus(E1: float, nu1: float, E2: float = np.inf, nu2: float = 0.0) -> float:
    r"""The effective modulus of two elastic bodies,

    .. math::

        \frac{1}{E^*} = \frac{1-\nu_1^2}{E_1} + \frac{1-\nu_2^2}{E_2} .

    Parameters
    ----------
    E1 : float
        Young's modulus of the first body (Pa; ``inf`` for a rigid body).
    nu1 : float
        Its Poisson's ratio, in ``(-1, 0.5]``.
    E2 : float
        Young's modulus of the second body (Pa); default ``inf``, a rigid
        body, which gives ``E* = E1 / (1 - nu1^2)``, the paper's case.
    nu2 : float
        Its Poisson's ratio, in ``(-1, 0.5]`` (immaterial for a rigid body).

    Returns
    -------
    float
        ``E*`` in Pa.

    Raises
    ------
    ProblemError
        For a non-positive modulus or a Poisson's ratio outside ``(-1, 0.5]``,
        two rigid bodies, or moduli so small or so large that the
        compliance or ``E*`` is not a finite float.

    Examples
    --------
    >>> round(combined_modulus(210e9, 0.3, 210e9, 0.3) / 1e9, 3)
    115.385
    """
    E1 = positive(E1, "E1", allow_inf=True)
    E2 = positive(E2, "E2", allow_inf=True)
    ratios = []
    for nu, name in ((nu1, "nu1"), (nu2, "nu2")):
        v = finite(nu, name, "Poisson's ratio, in (-1, 0.5]")
        if not -1.0 < v <= 0.5:
            raise ProblemError(f"{name}: Poisson's ratio must lie in (-1, 0.5], got {nu!r}")
        ratios.append(v)
    terms = []
    for E, nu, name in ((E1, ratios[0], "E1"), (E2, ratios[1], "E2")):
        with np.errstate(over="ignore"):  # an overflow is reported just below
            term = (1.0 - nu**2) / E
        if not np.isfinite(term):
            raise ProblemError(
                f"{name}: {E!r} Pa is so small that the compliance (1 - nu^2) / {name} "
                "overflows; give the modulus in Pa"
            )
        terms.append(term)
    if np.isinf(E1) and np.isinf(E2):
        raise ProblemError(
            "E1, E2: both bodies are rigid (infinite modulus); at least one must deform"
        )
    compliance = terms[0] + terms[1]
    with np.errstate(over="ignore"):  # an overflow is reported just below
        E_star = 1.0 / compliance if compliance > 0.0 else np.inf
    if not np.isfinite(E_star):
        raise ProblemError(
            f"E1, E2: {E1!r} and {E2!r} Pa give a compliance {compliance:.3g} 1/Pa so small "
            "that the effective modulus overflows; give the moduli in Pa"
        )
    return float(E_star)


def _johnson_bracket(x: np.ndarray, a: float) -> np.ndarray:
    """``(x+a) ln((x+a)/a)^2 - (x-a) ln((x-a)/a)^2`` with ``0 ln 0 = 0``.

    From ``|x| = 2a`` on it is evaluated as
    ``4a ln|x/a| + 4x atanh(a/x) + 2a log1p(-(a/x)^2)``: the two terms of
    the printed form grow like ``x ln x`` and cancel to ``O(a ln x)``, which
    would leave the ``k``-th entry of a kernel with an error of ``k`` ulps
    (and :func:`positive_definite_datum` relies on entries accurate to a few
    ulps of their size)."""
    out = np.zeros_like(x, dtype=np.float64)
    far = np.abs(x) >= 2.0 * a
    u = a / x[far]
    out[far] = 4.0 * a * np.log(np.abs(x[far]) / a) + 4.0 * x[far] * np.arctanh(u)
    out[far] += 2.0 * a * np.log1p(-(u**2))
    near = ~far
    for sign in (1.0, -1.0):
        s = x + sign * a
        nz = near & (s != 0.0)
        out[nz] += sign * s[nz] * np.log((s[nz] / a) ** 2)
    return out


def johnson_datum(a: float, ref_radius: float, p: float, E_star: float) -> float:
    r"""The constant ``k`` of eq. 49 that makes the strip the integral of
    Flamant's line force with reference radius ``R``,

    .. math::

        k = \frac{4 a p}{\pi E^*}\left(1 + \ln\frac{R}{a}\right) .

    With it the displacement of :func:`johnson_strip` vanishes at
    ``|x| ~ R`` for ``R >> a``, as Flamant's does at ``R``: the strip and
    Flamant kernels (:func:`strip_kernel`, :func:`flamant_kernel`) share
    one datum.

    Parameters
    ----------
    a : float
        Half-width of the strip (m).
    ref_radius : float
        The reference radius ``R`` (m).
    p : float
        The pressure on the strip (Pa).
    E_star : float
        Effective modulus (Pa), see :func:`combined_modulus`.

    Returns
    -------
    float
        ``k`` (m).

    Raises
    ------
    ProblemError
        For ``a``, ``ref_radius`` or ``E_star`` not positive and finite, or a
        non-finite ``p``.
    """
    a, ref_radius = positive(a, "a", "in m"), positive(ref_radius, "ref_radius", "in m")
    p, E_star = finite(p, "p", "the pressure in Pa"), positive(E_star, "E_star", "in Pa")
    return 4.0 * a * p / (np.pi * E_star) * (1.0 + np.log(ref_radius / a))


def johnson_strip(
    x: Any,
    a: float,
    E_star: float,
    p: float = 1.0,
    k: float | None = None,
    ref_radius: float | None = None,
) -> np.ndarray:
    r"""Surface displacement of a half-plane under uniform pressure ``p`` on
    the strip ``|x| <= a`` (plane strain): the paper's eq. 49,

    .. math::

        u_z(x) = k - \frac{p}{\pi E^*}\left\{(x+a)\ln\left(\frac{x+a}{a}\right)^2
                 - (x-a)\ln\left(\frac{x-a}{a}\right)^2\right\},

    with ``1/E* = (1 - nu^2)/E`` for the paper's body on a rigid flat
    (Johnson 1985, chapter 2, uniform normal pressure). ``u_z`` is the
    displacement into the body (compression positive), largest at the
    centre. Eq. 49 as printed omits the minus sign, immaterial there because
    only relative displacements matter with the datum ``k`` arbitrary.

    Parameters
    ----------
    x : array_like
        Positions relative to the centre of the strip (m).
    a : float
        Half-width of the strip (m).
    E_star : float
        Effective modulus (Pa), see :func:`combined_modulus`.
    p : float
        The pressure (Pa).
    k : float, optional
        The datum constant (m). Give either ``k`` or ``ref_radius``.
    ref_radius : float, optional
        Choose ``k`` (:func:`johnson_datum`) so that the strip equals the
        integral of :func:`flamant_line_force` with this reference radius
        ``R``: the displacement is then zero at ``|x| ~ R`` for ``R >> a``.
        Default when neither is given: ``k = 0``, eq. 49 literally.

    Returns
    -------
    ndarray
        ``u_z`` at ``x`` (m).
    """
    a = positive(a, "a")
    E_star = positive(E_star, "E_star")
    p = finite(p, "p", "the pressure in Pa")
    if k is not None and ref_radius is not None:
        raise ProblemError("k, ref_radius: give the datum one way, not both")
    if ref_radius is not None:
        datum = johnson_datum(a, positive(ref_radius, "ref_radius"), p, E_star)
    else:
        datum = 0.0 if k is None else finite(k, "k", "the datum constant in m")
    x = finite_array(x, "x")
    # the bracket is a times a function of x / a: scaled so, no intermediate
    # (p / E*, or the bracket in m) leaves the float range before the result does
    return datum - (p * a) / (np.pi * E_star) * (_johnson_bracket(x, a) / a)


def flamant_line_force(x: Any, E_star: float, ref_radius: float, P: float = 1.0) -> np.ndarray:
    r"""Surface displacement of a half-plane under a normal line force ``P``
    (N/m) at the origin (Flamant 1892; Timoshenko and Goodier, p. 85),

    .. math::

        u_z(x) = \frac{2P}{\pi E^*}\,\ln\frac{R}{|x|},

    zero at the reference radius ``|x| = R`` (the plane-strain displacement
    is defined only up to this datum). Infinite at ``x = 0``.

    Parameters
    ----------
    x : array_like
        Positions relative to the force (m).
    E_star : float
        Effective modulus (Pa), see :func:`combined_modulus`.
    ref_radius : float
        The reference radius ``R`` (m).
    P : float
        The line force (N/m); default 1, an influence coefficient.

    Returns
    -------
    ndarray
        ``u_z`` at ``x`` (m), compression positive; negative beyond ``R``.

    Raises
    ------
    ProblemError
        For ``E_star`` or ``ref_radius`` not positive and finite, or
        non-finite ``P`` or ``x``.
    """
    E_star = positive(E_star, "E_star")
    R = positive(ref_radius, "ref_radius")
    P = finite(P, "P", "the line force in N/m")
    x = np.abs(finite_array(x, "x"))
    with np.errstate(divide="ignore"):
        return 2.0 * P / (np.pi * E_star) * np.log(R / x)


def _grid_check(n: int, dx: float) -> tuple[int, float]:
    return count(n, "n"), positive(dx, "dx")


def strip_kernel(n: int, dx: float, E_star: float, ref_radius: float | None = None) -> np.ndarray:
    r"""First column of the Toeplitz ``W`` for zones of width ``dx`` each
    carrying a uniform pressure (the paper's section 7 discretisation):

    .. math::

        W_{ij} = \frac{1}{\Delta x}\, u_z\big(|i-j|\Delta x;\ a = \Delta x / 2,\ p = 1\big),

    eq. 49 evaluated at the zone centres, per unit zone force (a zone force
    ``f`` in N/m is the pressure ``f / dx`` on its strip).

    Parameters
    ----------
    n : int
        Number of zones.
    dx : float
        Zone width (m).
    E_star : float
        Effective modulus (Pa).
    ref_radius : float, optional
        Reference radius of the datum (see :func:`johnson_strip`); default
        the span of the grid, ``n dx``, for which every entry is positive.
        ``W`` is positive definite exactly when ``ref_radius`` exceeds the
        grid's logarithmic capacity, just under a quarter of the span
        (:func:`positive_definite_datum`, which also proves it positive
        definite on forces that sum to zero for every datum).

    Returns
    -------
    ndarray, shape (n,)
        ``c[k] = W[i, i+k]`` in m per (N/m).
    """
    n, dx = _grid_check(n, dx)
    R = n * dx if ref_radius is None else ref_radius
    offsets = np.arange(n) * dx
    return johnson_strip(offsets, dx / 2.0, E_star, p=1.0 / dx, ref_radius=R)


def flamant_kernel(n: int, dx: float, E_star: float, ref_radius: float | None = None) -> np.ndarray:
    r"""First column of the Toeplitz ``W`` of Flamant point forces at the
    zone centres (the influence function the paper's section 8 mentions).

    Off the diagonal, :func:`flamant_line_force` at the centre distances.
    The diagonal, infinite for a point force, is replaced by the mean
    displacement over the zone's own width,

    .. math::

        W_{ii} = \frac{1}{\Delta x}\int_{-\Delta x/2}^{\Delta x/2}
                 \frac{2}{\pi E^*}\ln\frac{R}{|s|}\,ds
               = \frac{2}{\pi E^*}\left(1 + \ln\frac{2R}{\Delta x}\right).

    Parameters
    ----------
    n : int
        Number of zones.
    dx : float
        Zone width (m).
    E_star : float
        Effective modulus (Pa).
    ref_radius : float, optional
        Reference radius ``R`` of the datum (m); default the span of the
        grid, ``n dx``. ``W`` is positive definite exactly when ``R``
        exceeds just under a quarter of the span
        (:func:`positive_definite_datum`).

    Returns
    -------
    ndarray, shape (n,)
        ``c[k] = W[i, i+k]`` in m per (N/m).

    Raises
    ------
    ProblemError
        For ``n`` not a positive integer, or ``dx``, ``E_star`` or
        ``ref_radius`` not positive and finite.
    """
    n, dx = _grid_check(n, dx)
    E_star = positive(E_star, "E_star")
    R = positive(n * dx if ref_radius is None else ref_radius, "ref_radius")
    c = np.empty(n)
    c[0] = 2.0 / (np.pi * E_star) * (1.0 + np.log(2.0 * R / dx))
    c[1:] = flamant_line_force(np.arange(1, n) * dx, E_star, R)
    return c


#: lower bound of f'Wf / (kappa |f|^2), kappa = 2 / (pi E*), over the forces f
#: that sum to zero, for every grid and datum (proof in positive_definite_datum)
_SUM_FREE_BOUND = {"strip": 32.0 / (9.0 * np.pi), "flamant": 32.0 / (9.0 * np.pi) - 0.1448}
#: ulps of kappa (|ln(2R/dx)| + ln(2n) + 2) allowed per kernel entry and per
#: term of an FFT product: the rounding that counts as zero
_ROUNDING_ULPS = 32.0
#: preconditioned conjugate-gradient steps before an undecided sign counts as zero
_PD_MAX_STEPS = 200


def positive_definite_datum(
    n: int, dx: float, ref_radius: float | None = None, influence: str = "strip"
) -> bool:
    r"""Whether the plane-strain ``W`` of :func:`strip_kernel` or
    :func:`flamant_kernel` is positive definite, in ``O(n log n)``.

    Approach control needs it (a prescribed approach has one answer for
    every gap only then); it depends on ``n`` and ``ref_radius / dx``
    alone, not on the modulus (a factor of ``W``).

    Parameters
    ----------
    n, dx, ref_radius
        As for :func:`strip_kernel` (``ref_radius`` default ``n dx``).
    influence : {"strip", "flamant"}
        The kernel.

    Returns
    -------
    bool
        True if ``W`` is positive definite; False if not, or if its least
        eigenvalue is within rounding of zero (singular), as
        :meth:`ToeplitzOperator.positive_definite` counts it.

    Notes
    -----
    With ``kappa = 2 / (pi E*)``, ``W = kappa (Phi + ln(R/dx) 11')``, where
    ``Phi`` is the kernel for ``R = dx``: the strip's
    ``phi_k = -int_{-1/2}^{1/2} ln|k - t| dt``, Flamant's ``phi_k = -ln k``,
    both with ``phi_0 = 1 + ln 2``.

    1. *On forces that sum to zero,* ``f'Phi f >= l |f|^2``. For the strip,
       Frullani's ``-ln|x| = int_0^inf (cos(x s) - e^{-s}) ds / s``
       averaged over a zone gives
       ``phi_k = int_0^inf (j(s) cos(k s) - e^{-s}) ds / s`` with
       ``j(s) = sin(s/2) / (s/2)``, so for ``sum f = 0``
       ``f'Phi f = 1/2 int_{-pi}^{pi} |F(s)|^2 psi(s) ds``
       (``F(s) = sum_k f_k e^{iks}``), where on ``(0, pi]``

       .. math::

           \psi(s) = \sum_m \frac{j(s + 2\pi m)}{|s + 2\pi m|}
           = 2\sin\frac s2\Big[\sum_{m\ge0}\frac{(-1)^m}{(s+2\pi m)^2}
             + \sum_{p\ge1}\frac{(-1)^{p+1}}{(2\pi p-s)^2}\Big],

       two alternating series of decreasing terms, each at least its first
       two terms: ``psi >= 32 / (9 pi^2)`` (the bound is least at
       ``s = pi``), and by Parseval ``l = 32 / (9 pi)``. Flamant's ``Phi``
       is the strip's less ``delta_k = ln k + 1 - (k+1/2) ln(k+1/2) +
       (k-1/2) ln(k-1/2)`` off the diagonal (``0 < delta_k <= 0.046``,
       ``2 sum delta_k < 0.1448``), so ``l = 32 / (9 pi) - 0.1448``. (So
       load control is well posed for every datum.)
    2. Hence ``W`` is positive definite exactly when
       ``mu = min {f'Wf : sum f = 1} > 0``: a force with ``sum f = t != 0``
       has ``f'Wf >= t^2 mu``, one with ``sum f = 0`` has
       ``f'Wf >= kappa l |f|^2``. ``mu`` is the approach of a rigid flat
       punch spanning the grid under a unit load, on the datum; it grows by
       ``kappa ln(R'/R)`` when the datum moves from ``R`` to ``R'``, so
       ``W`` is positive definite exactly when ``R`` exceeds the grid's
       discrete logarithmic capacity (just under a quarter of the span,
       the continuous interval's).
    3. ``mu`` is bracketed by conjugate gradients on ``sum f = 1`` (FFT
       products, T. Chan's circulant preconditioner; a few steps): every
       such ``f`` has ``mu <= f'Wf``, and with ``g = Wf - mean(Wf)`` (the
       gradient on the constraint), ``mu >= f'Wf - |g|^2 / (kappa l)``
       (``e = f_min - f`` sums to zero: ``f_min'W f_min = f'Wf + 2e'g +
       e'We``). The iteration stops once the bracket excludes zero.

    The test runs on ``W / kappa``. Rounding: its entries are accurate to a
    few ulps of ``|ln(2R/dx)| + ln(2n) + 2``, so it is within ``2n`` times
    that of the exact matrix in norm; :data:`_ROUNDING_ULPS` of it per
    entry is taken off ``l`` and counts as zero. The argument covers every
    ``n`` below about ``10^12``.
    """
    n, dx = _grid_check(n, dx)
    kernels = {"strip": strip_kernel, "flamant": flamant_kernel}
    influence = choice(influence, "influence", tuple(kernels))
    R = positive(n * dx if ref_radius is None else ref_radius, "ref_radius")
    c = kernels[influence](n, dx, 2.0 / np.pi, R)  # E* = 2 / pi: kappa = 1
    if not c[0] > 0.0:
        return False
    size = abs(np.log(2.0 * R / dx)) + np.log(2.0 * n) + 2.0
    rounding = _ROUNDING_ULPS * 2.0 * n * np.finfo(float).eps * size
    return _flat_punch_compliance_positive(
        ToeplitzOperator(c), _SUM_FREE_BOUND[influence] - rounding, rounding
    )


def _flat_punch_compliance_positive(W: ToeplitzOperator, sum_free: float, zero: float) -> bool:
    """Whether ``mu = min {f'Wf : sum f = 1}`` exceeds ``zero``, given
    ``f'Wf >= sum_free |f|^2`` on forces summing to zero (step 3 of
    :func:`positive_definite_datum`)."""
    c, n = W.kernel, W.n
    # T. Chan's circulant for W; its eigenvalue on 1 is irrelevant (the
    # directions sum to zero), a non-positive one is replaced (it only
    # preconditions)
    k = np.arange(n)
    chan = ((n - k) * c + k * np.concatenate([[0.0], c[:0:-1]])) / n
    eig = scipy.fft.rfft(chan).real
    eig[0] = 1.0
    eig[eig <= 0.0] = eig.max()

    def precondition(r: np.ndarray) -> np.ndarray:
        y = scipy.fft.irfft(scipy.fft.rfft(r) / eig, n=n)
        return y - y.mean()

    f = np.full(n, 1.0 / n)
    Wf = W.matvec(f)
    fresh = True
    d, rz = np.zeros(n), 1.0  # the first direction is the preconditioned gradient
    for _ in range(_PD_MAX_STEPS):
        U = float(f @ Wf)
        g = Wf - Wf.mean()
        decided = U <= zero or U - float(g @ g) / sum_free > zero
        if decided and not fresh:
            # decide on values recomputed from f, not the recurrences
            f = f / f.sum()
            Wf, fresh = W.matvec(f), True
            continue
        if decided:
            return bool(U > zero)
        fresh = False
        r = -g
        z = precondition(r)
        rz_new = float(r @ z)
        d = z + (rz_new / rz) * d
        rz = rz_new
        Wd = W.matvec(d)
        curvature = float(d @ Wd)
        if not curvature > 0.0:
            return False  # W is not positive definite on the forces summing to zero
        alpha = rz / curvature
        f = f + alpha * d
        Wf = Wf + alpha * Wd
    return False


def simply_supported_beam(
    x: Any, s: Any, length: float, EI: float, kGA: float | None = None
) -> np.ndarray:
    r"""Deflection at ``x`` of a simply supported beam of span ``L`` under a
    unit point load at ``s`` (Euler-Bernoulli; Timoshenko and Gere,
    *Mechanics of Materials*, simply supported beam with a point load):

    .. math::

        \delta(x; s) = \frac{b\,x\,(L^2 - b^2 - x^2)}{6 L\,EI}, \quad
        b = L - s, \quad 0 \le x \le s,

    and by Maxwell's reciprocal theorem ``delta(x; s) = delta(s; x)`` for
    ``x > s``. With the shear stiffness ``kGA`` (Timoshenko beam) the shear
    deflection ``x (L - s) / (L kGA)`` (for ``x <= s``, symmetric otherwise)
    is added.

    The columns are not monotonically decaying from the diagonal: a load
    near a support deflects the middle of the span more than its own point,
    the case the paper's section 8 names as outside the stability proof.

    Parameters
    ----------
    x, s : array_like
        Positions measured from the left support (m), broadcast together,
        each in ``[0, L]``.
    length : float
        Span between the supports (m).
    EI : float
        Bending stiffness (N m^2).
    kGA : float, optional
        Shear stiffness (N); ``None`` for Euler-Bernoulli.

    Returns
    -------
    ndarray
        Deflection (m per N), in the direction of the load.
    """
    L = positive(length, "length")
    EI = positive(EI, "EI")
    x, s = finite_array(x, "x"), finite_array(s, "s")
    try:
        x, s = np.broadcast_arrays(x, s)
    except ValueError:
        raise ProblemError(
            f"x, s: shapes {x.shape} and {s.shape} do not broadcast together "
            "(give s[:, None] beside x for a matrix of influence coefficients)"
        ) from None
    if np.any((x < 0) | (x > L)) or np.any((s < 0) | (s > L)):
        raise ProblemError(f"x, s: positions must lie between the supports, in [0, {L}]")
    lo, hi = np.minimum(x, s), np.maximum(x, s)
    b = L - hi
    out = b * lo * (L**2 - b**2 - lo**2) / (6.0 * L * EI)
    if kGA is not None:
        out = out + lo * b / (L * positive(kGA, "kGA"))
    return out


def beam_matrix(
    positions: Any, length: float, EI: float, offset: float = 0.0, kGA: float | None = None
) -> np.ndarray:
    """The dense, symmetric beam-bending ``W`` for loads and deflections at
    ``positions``; see :func:`simply_supported_beam`.

    Parameters
    ----------
    positions : array_like
        Where the loads act and the deflections are taken (m, in the same
        frame as ``offset``); flattened.
    length : float
        Span between the supports (m).
    EI : float
        Bending stiffness (N m^2).
    offset : float
        Position of the left support in the frame of ``positions`` (m), so
        that zone centres of a mill's roll can be given as they are.
    kGA : float, optional
        Shear stiffness (N); ``None`` for Euler-Bernoulli.

    Returns
    -------
    ndarray, shape (k, k)
        ``W[i, j]``, the deflection at ``positions[i]`` per newton at
        ``positions[j]`` (m/N).

    Raises
    ------
    ProblemError
        For non-finite positions or ``offset``, a position outside the
        supports, or ``length``, ``EI`` or ``kGA`` not positive and finite.
    """
    p = finite_array(positions, "positions").ravel() - finite(offset, "offset", "in m")
    return simply_supported_beam(p[:, None], p[None, :], length, EI, kGA)
