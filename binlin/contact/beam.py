r"""A rolling-mill roll stack: beam bending plus local flattening.

The paper's motivation (sections 1 and 8): in a four-high mill the work roll
(WR) is pressed by the strip against the backup roll (BUR); bending jacks at
the work-roll chocks pull its ends away from the backup roll. Where the two
rolls touch along the barrel is the binary nonlinearity; the jack force
changes it.

Model (vertical ``y`` up; the BUR above the WR; zones of width ``dx`` along
the barrel, zone force ``f_i`` in N pressing the rolls apart):

* **backup roll**: simply supported at its bearings (span ``L_b``), loaded
  upward by ``f``: its deflection is ``G_b f`` with the Euler-Bernoulli
  influence of :func:`~binlin.contact.influence.simply_supported_beam`;
* **work roll**: a free body in equilibrium under the strip load ``s``
  (upward, over the strip width), the contact forces ``f`` (downward) and
  the jack forces ``J`` at its chocks (downward, span ``L_w``). Relative to
  the line through its chocks it deflects as a simply supported beam whose
  reactions are the jack forces: ``G_w (s - f)`` upward. Its rigid motion is
  part of the approach;
* **local flattening** of the two barrels at the line of contact, the
  two-cylinder approach ``delta(q) = (q / (pi E*)) (ln(16 R_1 R_2 / b^2) - 1)``
  with ``b^2 = 4 q R / (pi E*)``, ``1/R = 1/R_1 + 1/R_2``: the approach of
  the axes of two cylinders compressed along a generator (Johnson 1985,
  chapter 5, after Foppl), linearised at the mean line load ``q_0``
  (:func:`flattening_compliance`): ``delta ~ k_f q`` with
  ``k_f = (1 / (pi E*)) (ln(16 R_1 R_2 / b_0^2) - 2)``. Each zone
  flattens under its own line load ``f_i / dx`` (a Winkler foundation).

The gap between the barrels (eq. 2) is then

.. math::

    d = v + W f - D,\qquad W = \frac{k_f}{\Delta x} I + G_b + G_w,\qquad
    v = c(x) - G_w s,

with ``c`` the combined roll crowns and equilibrium of the work roll fixing
the total contact force ``sum f = S - 2J`` (``S`` the rolling force): the
paper's MLCP with load control. ``W`` is symmetric positive definite but its
beam part is *not* largest on the diagonal, so the stability proof of the
paper's section 5 does not cover it; :meth:`RollStack.solve` reports whether
the stored energy ``F x D`` fell at every iteration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ProblemError
from .checks import count, finite, positive
from .influence import beam_matrix
from .scene import ContactResult, influence_contact

__all__ = ["RollStack", "flattening_compliance", "second_moment"]


def second_moment(diameter: float) -> float:
    """``I = pi D^4 / 64`` of a solid round barrel (m^4)."""
    return float(np.pi * positive(diameter, "diameter", "in m") ** 4 / 64)


def flattening_compliance(R1: float, R2: float, E_star: float, q0: float) -> float:
    r"""Linearised mutual flattening of two cylinders per unit line load,

    .. math::

        k_f = \frac{d\delta}{dq}\Big|_{q_0}
            = \frac{1}{\pi E^*}\left(\ln\frac{16 R_1 R_2}{b_0^2} - 2\right),
        \qquad b_0^2 = \frac{4 q_0 R}{\pi E^*},\ \frac1R = \frac1{R_1} + \frac1{R_2},

    in m per (N/m), from the approach of two cylinders of one material
    (Johnson, *Contact Mechanics*, 1985, sec. 5.6: each body's
    ``q (1 - nu^2) / (pi E) (2 ln(4 R_i / b) - 1)``, with ``b`` the
    half-width), ``delta(q) = (q / (pi E*)) (ln(16 R1 R2 / b^2) - 1)`` for
    the combined modulus ``1/E* = 2 (1 - nu^2) / E``.
    """
    R1, R2 = positive(R1, "R1", "in m"), positive(R2, "R2", "in m")
    E_star, q0 = positive(E_star, "E_star", "in Pa"), positive(q0, "q0", "in N/m")
    R = R1 * R2 / (R1 + R2)
    b2 = 4 * q0 * R / (np.pi * E_star)
    k = (np.log(16 * R1 * R2 / b2) - 2) / (np.pi * E_star)
    if k <= 0:
        raise ProblemError(
            "q0: the line load is too large for the flattening formula (b comparable to R)"
        )
    return float(k)


@dataclass(frozen=True)
class RollStack:
    """A work roll on a backup roll with bending jacks (SI units).

    Parameters
    ----------
    barrel_length : float
        Barrel length of both rolls (m).
    zones : int
        Zones along the barrel.
    wr_diameter, bur_diameter : float
        Barrel diameters (m).
    wr_span, bur_span : float
        Distance between the work-roll chocks (jacks) and between the
        backup-roll bearings (m), each at least the barrel length.
    E, nu : float
        Young's modulus and Poisson's ratio of both rolls.
    strip_width : float
        Width of the strip, centred (m).
    rolling_force : float
        Total strip force on the work roll, ``S`` (N).
    crown : float
        Combined crown of the rolls: the barrels are apart by
        ``crown * (2x / L)^2`` at rest (m; negative for a concave pair).
    """

    barrel_length: float = 1.6
    zones: int = 80
    wr_diameter: float = 0.45
    bur_diameter: float = 1.2
    wr_span: float = 2.2
    bur_span: float = 2.4
    E: float = 210e9
    nu: float = 0.3
    strip_width: float = 1.0
    rolling_force: float = 10e6
    crown: float = 0.0

    def __post_init__(self) -> None:
        # the checked values are stored (the dataclass is frozen): "1e7" is
        # read as a number, as everywhere in binlin, and then held as one
        checked: dict[str, float | int] = {
            name: positive(getattr(self, name), name)
            for name in (
                "barrel_length",
                "wr_diameter",
                "bur_diameter",
                "E",
                "strip_width",
                "rolling_force",
            )
        }
        for name in ("wr_span", "bur_span", "crown"):
            checked[name] = finite(getattr(self, name), name, "in m")
        nu = finite(self.nu, "nu", "Poisson's ratio, in (-1, 0.5]")
        if not -1.0 < nu <= 0.5:
            raise ProblemError(f"nu: Poisson's ratio must lie in (-1, 0.5], got {self.nu!r}")
        checked["nu"] = nu
        checked["zones"] = count(self.zones, "zones", minimum=2)
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        if self.wr_span < self.barrel_length or self.bur_span < self.barrel_length:
            raise ProblemError("wr_span, bur_span: the supports must lie outside the barrel")
        if self.strip_width > self.barrel_length:
            raise ProblemError("strip_width: the strip must fit on the barrel")

    @property
    def dx(self) -> float:
        """Zone width (m)."""
        return self.barrel_length / self.zones

    @property
    def x(self) -> np.ndarray:
        """Zone centres along the barrel, from its middle (m)."""
        return (np.arange(self.zones) + 0.5) * self.dx - self.barrel_length / 2

    @property
    def E_star(self) -> float:
        """Combined modulus of the two barrels, ``E / (2 (1 - nu^2))``."""
        return self.E / (2 * (1 - self.nu**2))

    def strip_load(self) -> np.ndarray:
        """Zone forces of the strip on the work roll (N): ``S`` spread
        uniformly over the strip width, split by overlap with each zone."""
        lo = np.clip(self.x - self.dx / 2, -self.strip_width / 2, self.strip_width / 2)
        hi = np.clip(self.x + self.dx / 2, -self.strip_width / 2, self.strip_width / 2)
        return self.rolling_force * (hi - lo) / self.strip_width

    def parts(self) -> dict[str, np.ndarray]:
        """The pieces of ``W`` (m/N): ``flattening`` (diagonal), ``bur`` and
        ``wr`` (beam bending)."""
        EI_w, EI_b = (
            self.E * second_moment(self.wr_diameter),
            self.E * second_moment(self.bur_diameter),
        )
        q0 = self.rolling_force / self.barrel_length
        try:
            k_f = flattening_compliance(
                self.wr_diameter / 2, self.bur_diameter / 2, self.E_star, q0
            )
        except ProblemError as exc:  # q0 is this stack's rolling_force / barrel_length
            raise ProblemError(
                f"rolling_force: {self.rolling_force:.4g} N over {self.barrel_length:.4g} m "
                f"is {str(exc).removeprefix('q0: ')}"
            ) from None
        return {
            "flattening": np.eye(self.zones) * (k_f / self.dx),
            "bur": beam_matrix(self.x, self.bur_span, EI_b, offset=-self.bur_span / 2),
            "wr": beam_matrix(self.x, self.wr_span, EI_w, offset=-self.wr_span / 2),
        }

    def influence(self) -> np.ndarray:
        """``W = k_f/dx I + G_b + G_w`` (m/N), symmetric positive definite."""
        p = self.parts()
        return p["flattening"] + p["bur"] + p["wr"]

    def separation(self) -> np.ndarray:
        """``v = crown (2x/L)^2 - G_w s`` (m): the barrels' separation before
        contact forces act, the strip having bent the work roll."""
        G_w = self.parts()["wr"]
        return self.crown * (2 * self.x / self.barrel_length) ** 2 - G_w @ self.strip_load()

    def solve(self, jack_force: float, **options) -> ContactResult:
        """Contact along the barrel for a jack force ``J`` per chock (N);
        the total contact force is ``S - 2J``. ``options`` go to
        :func:`~binlin.contact.influence_contact` (``method``, ``init``, ...)."""
        J = finite(jack_force, "jack_force", "in N per chock")
        F = self.rolling_force - 2 * J
        if not F > 0:
            raise ProblemError(
                f"jack_force: 2J = {2 * J:.4g} N must be less than the rolling force "
                f"{self.rolling_force:.4g} N, or the rolls separate completely"
            )
        return influence_contact(
            self.influence(), self.separation(), F, x=self.x, dx=self.dx, **options
        )
