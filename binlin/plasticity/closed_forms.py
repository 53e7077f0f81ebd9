r"""Closed forms for the symmetric three-bar truss.

A vertical member of length ``L`` and two members at angle ``theta`` to it
(length ``L / cos theta``), all of area ``A``, modulus ``E`` and yield
stress ``sigma_y``, meet at a free node loaded by a vertical force ``P``
(downwards: tension). With ``c = cos theta``, equilibrium
``N_v + 2 N_i c = P`` and compatibility ``e_i = e_v c`` give, while elastic,

.. math::

    N_v = \frac{P}{1 + 2c^3}, \qquad N_i = \frac{P c^2}{1 + 2c^3}.

The vertical member yields first, at ``P_y = sigma_y A (1 + 2 c^3)`` with
deflection ``delta_y = sigma_y L / E``; the structure then carries
``N_v = sigma_y A`` and the inclined members take the increase, collapsing
when they yield too, at ``P_c = sigma_y A (1 + 2c)`` with deflection
``delta_c = sigma_y L / (E c^2)`` (the inclined members' yield elongation
``sigma_y L / (E c)`` divided by ``c``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..arrays import real_array
from ..errors import ParameterError
from .truss import Truss, _positive_number, _real, _shown

__all__ = [
    "three_bar_truss",
    "three_bar_elastic_forces",
    "three_bar_first_yield_load",
    "three_bar_collapse_load",
    "three_bar_first_yield_deflection",
    "three_bar_collapse_deflection",
]


def _angle(theta: Any) -> np.ndarray:
    """``theta`` (an angle or an array of them, for the closed forms)
    checked to lie strictly between 0 and ``pi / 2``: at 0 the three members
    are parallel (the loaded node is free sideways), at ``pi / 2`` the
    inclined ones are horizontal and infinitely long, and beyond either the
    formulas describe another truss."""
    what = "an angle in rad, strictly between 0 and pi/2"
    th = real_array(theta, "theta", what, error=ParameterError, booleans=False)
    if not np.all((th > 0.0) & (th < np.pi / 2)):
        raise ParameterError(
            "theta: the angle of the inclined members to the vertical must lie strictly "
            f"between 0 and pi/2 rad, got {_shown(theta)}"
        )
    return th


def three_bar_truss(
    theta: float,
    length: float = 1.0,
    area: float = 1e-4,
    E: float = 2.0e11,
    yield_stress: float = 2.5e8,
    two_sided: bool = True,
    hardening: float = 0.0,
) -> Truss:
    """The symmetric three-bar truss: node 0 is the loaded node at the origin,
    nodes 1, 2, 3 the supports at height ``length`` (left, centre, right);
    member 0 is vertical, members 1 and 2 inclined. Load it with
    ``{0: (0, -P)}``.

    The reference case of the plasticity module: its first yield and
    collapse have the closed forms of this module, against which the
    engine's load path is checked.

    Parameters
    ----------
    theta : float
        Angle of the inclined members to the vertical (rad), strictly
        between 0 and ``pi / 2``.
    length : float
        Length ``L`` of the vertical member (m); the inclined ones are
        ``L / cos theta``.
    area, E, yield_stress : float
        Cross-section area (m^2), Young's modulus (Pa) and yield stress
        (Pa) of every member.
    two_sided : bool
        Bars yielding in tension and compression (default), or wires
        yielding in tension only.
    hardening : float
        Linear hardening modulus ``h >= 0`` (Pa per unit plastic strain);
        default 0, perfectly plastic, the case of the closed forms.

    Returns
    -------
    Truss

    Raises
    ------
    ParameterError
        If ``theta`` is not strictly between 0 and ``pi / 2`` or ``length``
        is not a positive finite number.
    ProblemError
        For member properties :class:`Truss` refuses (``area``, ``E`` or
        ``yield_stress`` not positive and finite, a negative ``hardening``,
        a ``two_sided`` that is not a flag).
    """
    th = _angle(theta)
    if th.ndim:
        raise ParameterError(f"theta: give one angle for one truss, got shape {th.shape}")
    t = float(np.tan(th))
    length = _positive_number(length, "length", "metres")
    nodes = [(0.0, 0.0), (-length * t, length), (0.0, length), (length * t, length)]
    members = [(0, 2), (0, 1), (0, 3)]
    pinned = (True, True)
    return Truss(
        nodes,
        members,
        area,
        E,
        yield_stress,
        {1: pinned, 2: pinned, 3: pinned},
        two_sided=two_sided,
        hardening=hardening,
    )


def _load(P: Any) -> float:
    """``P`` as a finite float (either sign: tension or compression); a
    boolean is refused."""
    x = _real(P)
    if x is None or not np.isfinite(x):
        raise ParameterError(f"P: must be a finite number of newtons, got {_shown(P)}")
    return x


def _result(names: str, formula: Callable[[], Any]) -> Any:
    """``formula()`` (a closed form of checked inputs) checked to be finite
    and non-zero: extreme but valid inputs can still overflow, or underflow
    to zero."""
    with np.errstate(over="ignore", under="ignore"):  # reported just below
        value = formula()
    if not (np.all(np.isfinite(value)) and np.all(value != 0)):
        raise ParameterError(
            f"{names}: the closed form gives {np.asarray(value).tolist()!r}, not a finite "
            "non-zero number; give them in consistent units of ordinary magnitude"
        )
    return value


def three_bar_elastic_forces(P: float, theta: float) -> np.ndarray:
    r"""Member forces ``(N_v, N_i, N_i)`` of the elastic truss under ``P``:
    with ``c = cos theta``,

    .. math::

        N_v = \frac{P}{1 + 2c^3}, \qquad N_i = \frac{P c^2}{1 + 2c^3}.

    Parameters
    ----------
    P : float
        The vertical load at the free node (N), positive downwards (the
        members in tension).
    theta : float or array_like
        Angle of the inclined members to the vertical (rad), strictly
        between 0 and ``pi / 2``.

    Returns
    -------
    ndarray, shape (3,) or (3,) + theta.shape
        In the members' order of :func:`three_bar_truss` (N, tension
        positive).

    Raises
    ------
    ParameterError
        If ``P`` is not a finite number or ``theta`` not strictly between 0
        and ``pi / 2``.
    """
    P = _load(P)
    c = np.cos(_angle(theta))
    d = 1.0 + 2.0 * c**3
    return np.array([P / d, P * c**2 / d, P * c**2 / d])


def _checked_bar(theta: float, area: float, yield_stress: float) -> tuple[Any, float, float]:
    """``(cos theta, A, sigma_y)``, each argument checked."""
    c = np.cos(_angle(theta))
    A = _positive_number(area, "area", "m^2")
    sy = _positive_number(yield_stress, "yield_stress", "Pa")
    return c, A, sy


def three_bar_first_yield_load(theta: float, area: float, yield_stress: float) -> float:
    """The load at which the vertical member yields,
    ``P_y = sigma_y A (1 + 2 cos^3 theta)``.

    Parameters
    ----------
    theta : float or array_like
        Angle of the inclined members to the vertical (rad), strictly
        between 0 and ``pi / 2``.
    area : float
        Cross-section area of every member (m^2).
    yield_stress : float
        Yield stress (Pa).

    Returns
    -------
    float or ndarray
        ``P_y`` (N), one per angle.

    Raises
    ------
    ParameterError
        If ``theta`` is not strictly between 0 and ``pi / 2``, or ``area``
        or ``yield_stress`` is not a positive finite number.
    """
    c, A, sy = _checked_bar(theta, area, yield_stress)
    return _result("area, yield_stress", lambda: sy * A * (1.0 + 2.0 * c**3))


def three_bar_collapse_load(theta: float, area: float, yield_stress: float) -> float:
    """The collapse load, ``P_c = sigma_y A (1 + 2 cos theta)``: every
    member yields and the truss becomes a mechanism.

    Parameters
    ----------
    theta : float or array_like
        Angle of the inclined members to the vertical (rad), strictly
        between 0 and ``pi / 2``.
    area : float
        Cross-section area of every member (m^2).
    yield_stress : float
        Yield stress (Pa).

    Returns
    -------
    float or ndarray
        ``P_c`` (N), one per angle.

    Raises
    ------
    ParameterError
        For the arguments that :func:`three_bar_first_yield_load` refuses.
    """
    c, A, sy = _checked_bar(theta, area, yield_stress)
    return _result("area, yield_stress", lambda: sy * A * (1.0 + 2.0 * c))


def three_bar_first_yield_deflection(length: float, E: float, yield_stress: float) -> float:
    """The deflection of the loaded node at first yield,
    ``delta_y = sigma_y L / E``.

    Parameters
    ----------
    length : float
        Length ``L`` of the vertical member (m).
    E : float
        Young's modulus (Pa).
    yield_stress : float
        Yield stress (Pa).

    Returns
    -------
    float
        ``delta_y`` (m).

    Raises
    ------
    ParameterError
        If ``length``, ``E`` or ``yield_stress`` is not a positive finite
        number.
    """
    L = _positive_number(length, "length", "metres")
    E = _positive_number(E, "E", "Pa")
    sy = _positive_number(yield_stress, "yield_stress", "Pa")
    return _result("length, E, yield_stress", lambda: sy * L / E)


def three_bar_collapse_deflection(
    theta: float, length: float, E: float, yield_stress: float
) -> float:
    """The deflection of the loaded node at collapse,
    ``delta_c = sigma_y L / (E cos^2 theta)``: the inclined members' yield
    elongation ``sigma_y L / (E cos theta)`` divided by ``cos theta``.

    Parameters
    ----------
    theta : float or array_like
        Angle of the inclined members to the vertical (rad), strictly
        between 0 and ``pi / 2``.
    length : float
        Length ``L`` of the vertical member (m).
    E : float
        Young's modulus (Pa).
    yield_stress : float
        Yield stress (Pa).

    Returns
    -------
    float or ndarray
        ``delta_c`` (m), one per angle.

    Raises
    ------
    ParameterError
        If ``theta`` is not strictly between 0 and ``pi / 2``, or
        ``length``, ``E`` or ``yield_stress`` is not a positive finite
        number.
    """
    c = np.cos(_angle(theta))
    L = _positive_number(length, "length", "metres")
    E = _positive_number(E, "E", "Pa")
    sy = _positive_number(yield_stress, "yield_stress", "Pa")
    return _result("length, E, yield_stress", lambda: sy * L / (E * c**2))
