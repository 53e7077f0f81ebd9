r"""Ready-made structures for examples, tests and validation.

:func:`wire_net` builds a sagging 3-D net of wires (a cable net in its
loaded reference shape): an ``nx x ny`` grid of panels over a rectangle,
anchored on its boundary, its interior nodes lowered on the paraboloid
``z = -sag s(x) s(y)`` with ``s(t) = 4 t (1 - t)`` over the normalised
span, and joined to their grid neighbours by wires. Under downward
loads every wire is in tension and the net stiffens in every direction
through the kinks at its nodes (a flat net would be a mechanism in the
small-displacement theory used here). Each interior node also hangs from
an anchor above it by a vertical wire: a quadrilateral net alone has fewer
wires than free degrees of freedom. Loaded proportionally, the wires
yield one after another until the yielded ones leave a mechanism.
"""

from __future__ import annotations

import numpy as np

from ..arrays import generator
from ..errors import ParameterError
from .truss import Truss, _positive_number, _real, _shown

__all__ = ["wire_net"]


def wire_net(
    nx: int = 4,
    ny: int = 3,
    span: tuple[float, float] = (4.0, 3.0),
    sag: float = 0.6,
    area: float = 5e-5,
    E: float = 1.6e11,
    yield_stress: float = 1.2e9,
    area_spread: float = 0.3,
    rng: np.random.Generator | None = None,
    hardening: float = 0.0,
    hanger: float = 1.0,
) -> tuple[Truss, dict[int, np.ndarray], int]:
    """A sagging wire net, its loads and its centre node.

    Parameters
    ----------
    nx, ny : int
        Panels in x and y (at least 2 each, so there is an interior node).
    span : (float, float)
        Plan dimensions (m).
    sag : float
        Depth of the paraboloid at the centre (m), positive.
    area, E, yield_stress : float
        Nominal wire properties (SI: steel wire rope by default), positive
        and finite.
    area_spread : float
        Relative spread of the wire areas (uniform in
        ``area (1 +- area_spread)``), so that the wires do not yield in
        symmetric pairs; 0 gives identical wires.
    rng : numpy.random.Generator, optional
        For the areas; default ``np.random.default_rng(0)``.
    hardening : float
        Linear hardening modulus of the wires (Pa).
    hanger : float
        Height of the hangers' anchors above the boundary (m), positive.

    Returns
    -------
    truss : Truss
        All members are wires (``two_sided=False``).
    loads : dict
        A downward unit load (1 N) at every interior node, growing linearly
        in x from 0.5 to 1.5 (so the yielding spreads from one side).
    centre : int
        The interior node nearest the middle of the net.

    Raises
    ------
    ParameterError
        Naming the argument, for a bad ``nx``, ``ny``, ``span``, ``sag``,
        ``area``, ``area_spread``, ``rng`` or ``hanger`` (a boolean, a
        string or a complex number is not a dimension).
    ProblemError
        For an ``E``, ``yield_stress`` or ``hardening`` that :class:`Truss`
        refuses.
    """
    for name, k in (("nx", nx), ("ny", ny)):
        if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or k < 2:
            raise ParameterError(f"{name}: need an integer of at least 2 panels, got {_shown(k)}")
    try:
        dims = tuple(span)
    except TypeError:  # not a sequence
        dims = ()
    reals = [x for x in map(_real, dims) if x is not None]
    if len(dims) != 2 or len(reals) != 2:
        raise ParameterError(
            f"span: give two plan dimensions in m (real numbers), got {_shown(span)}"
        )
    Lx, Ly = reals
    if not (np.isfinite(Lx) and np.isfinite(Ly) and Lx > 0 and Ly > 0):
        raise ParameterError(f"span: both plan dimensions must be positive, got {_shown(span)}")
    # a flat net is a mechanism, and an anchor at or below its node leaves
    # the hanger of zero length or in compression under the downward loads
    sag = _positive_number(sag, "sag", "metres")
    hanger = _positive_number(hanger, "hanger", "metres")
    # checked here: Truss sees only the areas it is scaled into
    area = _positive_number(area, "area", "m^2")
    spread = _real(area_spread)
    if spread is None or not 0.0 <= spread < 1.0:
        raise ParameterError(f"area_spread: must lie in [0, 1), got {_shown(area_spread)}")
    rng = np.random.default_rng(0) if rng is None else generator(rng)
    xs, ys = np.linspace(0.0, 1.0, nx + 1), np.linspace(0.0, 1.0, ny + 1)

    def idx(i: int, j: int) -> int:
        return i * (ny + 1) + j

    nodes, supports, loads = [], {}, {}
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            boundary = i in (0, nx) or j in (0, ny)
            z = 0.0 if boundary else -sag * (4 * x * (1 - x)) * (4 * y * (1 - y))
            nodes.append((x * Lx, y * Ly, z))
            if boundary:
                supports[idx(i, j)] = (True, True, True)
            else:
                loads[idx(i, j)] = np.array([0.0, 0.0, -(0.5 + x)])
    pairs = []
    for i in range(nx + 1):
        for j in range(ny + 1):
            if i < nx:
                pairs.append((idx(i, j), idx(i + 1, j)))
            if j < ny:
                pairs.append((idx(i, j), idx(i, j + 1)))
    # a wire between two anchors carries nothing: leave it out
    members = [(a, b) for a, b in pairs if not (a in supports and b in supports)]
    # a hanger from every interior node to an anchor above it: without them
    # a quadrilateral net has fewer wires than free degrees of freedom
    for node in list(loads):
        x, y, z = nodes[node]
        supports[len(nodes)] = (True, True, True)
        members.append((node, len(nodes)))
        nodes.append((x, y, hanger))
    areas = area * (1.0 + spread * rng.uniform(-1.0, 1.0, len(members)))
    truss = Truss(
        nodes, members, areas, E, yield_stress, supports, two_sided=False, hardening=hardening
    )
    centre = idx(nx // 2, ny // 2)
    return truss, loads, centre
