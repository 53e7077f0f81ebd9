r"""Hertz's closed forms, the references of the contact validation.

**Line contact** (a cylinder of radius ``R`` on a flat, plane strain, load
``P`` per unit length; Johnson 1985, section 4.2; Hertz 1882):

.. math::

    a = \sqrt{\frac{4PR}{\pi E^*}}, \qquad p_0 = \frac{2P}{\pi a} = \frac{a E^*}{2R},
    \qquad p(x) = p_0\sqrt{1 - x^2/a^2}.

The plane-strain approach is not defined without a datum (the displacement of
a half-plane grows logarithmically with distance), so the well-defined
quantity compared is the sag of the surface between the centre and a point
``x >= a`` outside the contact: from ``du/dx = -(2/(pi E*)) PV int p(s)/(x-s) ds``
with ``int_{-a}^{a} sqrt(a^2-s^2)/(x-s) ds = pi (x - sqrt(x^2-a^2))`` for
``x > a``,

.. math::

    u(0) - u(x) = \frac{x^2}{2R} - \frac{1}{2R}\left[x\sqrt{x^2-a^2}
                 - a^2 \ln\frac{x + \sqrt{x^2-a^2}}{a}\right] \quad (x \ge a),

and ``x^2/(2R)`` inside (the gap closes exactly there).

**Point contact** (a sphere on a flat, load ``P``; Johnson 1985, section 4.2):
``a = (3PR/(4E*))^(1/3)``, ``p0 = 3P/(2 pi a^2)``, approach ``delta = a^2/R``,
``p(r) = p0 sqrt(1 - r^2/a^2)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .checks import finite_array, positive

__all__ = ["HertzLine", "HertzPoint", "hertz_line", "hertz_point"]


@dataclass(frozen=True)
class HertzLine:
    """Hertz line contact: half-width ``a`` (m), peak pressure ``p0`` (Pa)."""

    load: float
    radius: float
    E_star: float
    a: float
    p0: float

    def pressure(self, x: Any) -> np.ndarray:
        """``p0 sqrt(1 - x^2/a^2)`` inside the contact, 0 outside (Pa)."""
        s = 1.0 - (finite_array(x, "x") / self.a) ** 2
        return self.p0 * np.sqrt(np.maximum(s, 0.0))

    def sag(self, x: Any) -> np.ndarray:
        """``u(0) - u(x)``, the datum-free surface sag (m) (module docstring)."""
        x = np.abs(finite_array(x, "x"))
        a, R = self.a, self.radius
        root = np.sqrt(np.maximum(x**2 - a**2, 0.0))
        outside = x**2 / (2 * R) - (x * root - a**2 * np.log((x + root) / a)) / (2 * R)
        return np.where(x <= a, x**2 / (2 * R), outside)


@dataclass(frozen=True)
class HertzPoint:
    """Hertz point contact: radius ``a`` (m), peak pressure ``p0`` (Pa),
    approach ``delta`` (m)."""

    load: float
    radius: float
    E_star: float
    a: float
    p0: float
    delta: float

    def pressure(self, r: Any) -> np.ndarray:
        """``p0 sqrt(1 - r^2/a^2)`` inside the contact, 0 outside (Pa)."""
        s = 1.0 - (finite_array(r, "r") / self.a) ** 2
        return self.p0 * np.sqrt(np.maximum(s, 0.0))


def hertz_line(load: float, radius: float, E_star: float) -> HertzLine:
    """Hertz's cylinder on a flat in plane strain (``load`` in N/m)."""
    P, R, E = positive(load, "load"), positive(radius, "radius"), positive(E_star, "E_star")
    a = np.sqrt(4 * P * R / (np.pi * E))
    return HertzLine(P, R, E, float(a), float(2 * P / (np.pi * a)))


def hertz_point(load: float, radius: float, E_star: float) -> HertzPoint:
    """Hertz's sphere on a flat (``load`` in N)."""
    P, R, E = positive(load, "load"), positive(radius, "radius"), positive(E_star, "E_star")
    a = (3 * P * R / (4 * E)) ** (1 / 3)
    return HertzPoint(P, R, E, float(a), float(3 * P / (2 * np.pi * a**2)), float(a**2 / R))
