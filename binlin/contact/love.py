r"""Love's (1929) influence function: uniform pressure on a rectangle.

The surface of an elastic half-space ``z >= 0`` carries a uniform normal
pressure ``p`` on the rectangle ``|x| <= a, |y| <= b``. Superposing
Boussinesq's point-load solution (Johnson, *Contact Mechanics*, 1985,
section 3.2: ``u_z = P / (pi E* r)`` at the surface, with the combined modulus
``1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2``) gives the normal surface
displacement

.. math::

    u_z(x, y) = \frac{p}{\pi E^*}
        \int_{-a}^{a}\!\int_{-b}^{b}
        \frac{d\xi\, d\eta}{\sqrt{(x-\xi)^2 + (y-\eta)^2}} ,

which Love (1929, *Phil. Trans. R. Soc. A* 228, 377-420) evaluated in
closed form; Johnson (1985), section 3.2, eq. (3.25):

.. math::

    u_z = \frac{p}{\pi E^*}\Big[
      (x+a)\ln\frac{(y+b)+\sqrt{(y+b)^2+(x+a)^2}}{(y-b)+\sqrt{(y-b)^2+(x+a)^2}}
    + (y+b)\ln\frac{(x+a)+\sqrt{(y+b)^2+(x+a)^2}}{(x-a)+\sqrt{(y+b)^2+(x-a)^2}}
    \\ \qquad
    + (x-a)\ln\frac{(y-b)+\sqrt{(y-b)^2+(x-a)^2}}{(y+b)+\sqrt{(y+b)^2+(x-a)^2}}
    + (y-b)\ln\frac{(x-a)+\sqrt{(y-b)^2+(x-a)^2}}{(x+a)+\sqrt{(y-b)^2+(x+a)^2}}
    \Big].

It is evaluated here in the equivalent corner-sum form

.. math::

    u_z = \frac{p}{\pi E^*}\,\big[G(x+a, y+b) - G(x-a, y+b) - G(x+a, y-b) + G(x-a, y-b)\big],
    \qquad
    G(s, t) = s\,\operatorname{asinh}\frac{t}{|s|} + t\,\operatorname{asinh}\frac{s}{|t|},

(``G(0, t) = G(s, 0) = 0``), a primitive with
``d^2 G / ds dt = 1 / sqrt(s^2 + t^2)``. Unlike the logarithms of the
printed formula it has no cancellation ``(y - b) + sqrt(...)`` for points
left of or below the rectangle, so it is accurate to rounding on the
loaded area, on its edges and corners and near it. Far away the four terms
cancel: the relative error grows as ``eps (r / a)^2`` at a distance ``r``
(measured: 7e-11 at ``r = 2000 a``, 2e-6 at ``2e5 a``); on a contact grid
of 4096 cells that is about ``1e-13`` of the diagonal. A small rectangle
seen from far away is better taken as a point load.

Unlike Johnson's two-dimensional strip (the paper's eq. 49), the
three-dimensional kernel has no arbitrary datum: ``u_z -> 0`` as ``1/r``
far from the load.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ProblemError
from .checks import finite, finite_array, positive

__all__ = ["love_rectangle", "boussinesq_point"]


def _primitive(s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``G(s, t) = s asinh(t/|s|) + t asinh(s/|t|)``, continuous with
    ``G = 0`` where ``s = 0`` or ``t = 0``."""
    out = np.zeros(np.broadcast(s, t).shape)
    s, t = np.broadcast_arrays(s, t)
    nz_s, nz_t = s != 0, t != 0
    with np.errstate(divide="ignore", invalid="ignore"):
        out += np.where(
            nz_s, s * np.arcsinh(np.where(nz_s, t / np.abs(np.where(nz_s, s, 1.0)), 0.0)), 0.0
        )
        out += np.where(
            nz_t, t * np.arcsinh(np.where(nz_t, s / np.abs(np.where(nz_t, t, 1.0)), 0.0)), 0.0
        )
    return out


def love_rectangle(
    x: Any, y: Any, a: float, b: float, E_star: float = 1.0, p: float = 1.0
) -> np.ndarray:
    r"""Normal surface displacement of a half-space under uniform pressure
    on the rectangle ``|x| <= a, |y| <= b`` (Love 1929; Johnson 1985,
    eq. 3.25; see the module docstring for the formula).

    Parameters
    ----------
    x, y : array_like
        Surface points relative to the centre of the rectangle (m);
        broadcast against each other.
    a, b : float
        Half-widths of the rectangle in ``x`` and ``y`` (m), positive.
    E_star : float
        Combined (plane-strain) modulus ``E* = E / (1 - nu^2)`` (Pa).
    p : float
        The uniform pressure (Pa).

    Returns
    -------
    ndarray
        ``u_z`` (m), positive into the body (in the direction of ``p``).

    Raises
    ------
    ProblemError
        Naming the argument: ``x`` or ``y`` not finite numbers or not
        broadcasting together, ``a``, ``b`` or ``E_star`` not positive and
        finite, ``p`` not finite.

    Examples
    --------
    The centre of a square of side ``2a`` moves ``8 a asinh(1) p / (pi E*)``:

    >>> import numpy as np
    >>> from binlin.contact.love import love_rectangle
    >>> bool(np.isclose(love_rectangle(0.0, 0.0, 1.0, 1.0), 8 * np.arcsinh(1.0) / np.pi))
    True
    """
    a, b = positive(a, "a", "the half-width in m"), positive(b, "b", "the half-width in m")
    E_star = positive(E_star, "E_star", "the combined modulus in Pa")
    p = finite(p, "p", "the pressure in Pa")
    x, y = _points(x, y)
    G = _primitive
    total = G(x + a, y + b) - G(x - a, y + b) - G(x + a, y - b) + G(x - a, y - b)
    far = np.hypot(x, y) > FAR_FIELD * max(a, b)
    if np.any(far):
        xf, yf = (np.broadcast_to(v, far.shape)[far] for v in (x, y))
        total = np.array(total, dtype=float)
        total[far] = _far_field(xf, yf, a, b)
    return p / (np.pi * E_star) * total


#: distance, in the rectangle's larger half-width, beyond which
#: :func:`love_rectangle` sums the multipole expansion instead of the closed
#: form: the four corner terms cancel to ``eps (r/a)^2`` of their value
#: (relative error 1.6e-4 at 1e6 half-widths, a negative displacement at
#: 1e10), the expansion's first omitted term is ``(a/r)^6`` of it; both are
#: about 1e-12 here
FAR_FIELD = 100.0


def _far_field(x: np.ndarray, y: np.ndarray, a: float, b: float) -> np.ndarray:
    r"""``\iint dA' / |x - x'|`` over the rectangle by the multipole
    (Legendre) expansion ``1/|x - x'| = sum_l |x'|^l P_l(cos g) / r^(l+1)``,
    to ``l = 4`` (the odd moments of the centred rectangle vanish):
    ``A/r + (3 T_2 - S_2) / (2 r^3) + (35 T_4 - 30 T_{22} + 3 S_4) / (8 r^5)``
    with ``T_k = \iint (e . x')^k``, ``S_k = \iint |x'|^k``,
    ``T_{22} = \iint |x'|^2 (e . x')^2`` and ``e`` the unit vector to ``x``."""
    r = np.hypot(x, y)
    c, s = x / r, y / r
    area = 4.0 * a * b
    xx, yy = area * a**2 / 3.0, area * b**2 / 3.0  # second moments
    x4, y4, x2y2 = area * a**4 / 5.0, area * b**4 / 5.0, area * a**2 * b**2 / 9.0
    t2 = c**2 * xx + s**2 * yy
    t4 = c**4 * x4 + 6.0 * c**2 * s**2 * x2y2 + s**4 * y4
    t22 = c**2 * (x4 + x2y2) + s**2 * (x2y2 + y4)
    s4 = x4 + 2.0 * x2y2 + y4
    inv = 1.0 / r  # powers of 1/r underflow quietly where those of r would overflow
    return (
        area * inv
        + (3.0 * t2 - (xx + yy)) / 2.0 * inv**3
        + (35.0 * t4 - 30.0 * t22 + 3.0 * s4) / 8.0 * inv**5
    )


def boussinesq_point(r: Any, E_star: float = 1.0, P: float = 1.0) -> np.ndarray:
    """Boussinesq's surface displacement at distance ``r`` from a normal
    point force ``P`` on a half-space: ``u_z = P / (pi E* r)`` (Johnson
    1985, section 3.2, with ``1/E* = (1 - nu^2)/E``); singular at ``r = 0``
    (infinite there).

    Raises
    ------
    ProblemError
        For a negative or non-finite distance, a non-positive modulus or a
        non-finite force.
    """
    r = finite_array(r, "r")
    if np.any(r < 0):
        raise ProblemError("r: distances from the load must be non-negative")
    E_star = positive(E_star, "E_star", "the combined modulus in Pa")
    P = finite(P, "P", "the force in N")
    with np.errstate(divide="ignore"):
        return P / (np.pi * E_star * r)


def _points(x: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
    """Finite surface coordinates ``x`` and ``y`` broadcast together."""
    x, y = finite_array(x, "x"), finite_array(y, "y")
    try:
        return tuple(np.broadcast_arrays(x, y))  # type: ignore[return-value]
    except ValueError:
        raise ProblemError(
            f"x, y: shapes {x.shape} and {y.shape} do not broadcast together "
            "(give y[None, :] beside x[:, None] for a grid of points)"
        ) from None
