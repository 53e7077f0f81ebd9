"""Standard diode circuits, for examples, tests and the ngspice cross-check.

Each function returns a new :class:`~binlin.circuits.Circuit` built from a
netlist (so the netlist text is exercised too). :func:`random_network`
draws a resistor-diode network from a seeded generator whose node voltages
are unique by construction (see its docstring).
"""

from __future__ import annotations

import numpy as np

from ..arrays import checked_count
from ..errors import ParameterError
from ..flags import check_flag
from .circuit import Circuit

__all__ = [
    "half_wave_rectifier",
    "bridge_rectifier",
    "diode_clamp",
    "or_gate",
    "diode_ladder",
    "random_network",
]


def half_wave_rectifier(
    vin: float = 5.0, vf: float = 0.7, ron: float = 0.05, rload: float = 1e3
) -> Circuit:
    """``V1 in 0``, ``D1 in out``, load ``RL out 0``: ``v(out) = (vin - vf) RL / (RL + RON)``
    for ``vin > vf``, else 0."""
    return Circuit.from_netlist(
        f"""Half-wave rectifier
V1 in 0 DC {vin!r}
D1 in out DMOD
RL out 0 {rload!r}
.model DMOD D(VF={vf!r} RON={ron!r})
.end
""",
        title=True,
    )


def bridge_rectifier(
    vin: float = 10.0, vf: float = 0.7, ron: float = 0.05, rload: float = 1e3, rsource: float = 1.0
) -> Circuit:
    """A full-wave bridge with a floating load ``RL p n`` fed from a grounded
    source ``V1 s 0`` through ``RS s a`` (D1 a->p, D2 0->p, D3 n->a, D4 n->0):
    ``v(p) - v(n) = (|vin| - 2 vf) RL / (RL + RS + 2 RON)`` for ``|vin| > 2 vf``.
    The linear part alone is singular (``p`` and ``n`` float when every
    diode is off)."""
    return Circuit.from_netlist(
        f"""Bridge rectifier
V1 s 0 DC {vin!r}
RS s a {rsource!r}
D1 a p DMOD
D2 0 p DMOD
D3 n a DMOD
D4 n 0 DMOD
RL p n {rload!r}
.model DMOD D(VF={vf!r} RON={ron!r})
.end
""",
        title=True,
    )


def diode_clamp(
    vin: float = 5.0, vclamp: float = 2.0, vf: float = 0.0, ron: float = 0.0
) -> Circuit:
    """``vin`` through a 1k-2k divider; the tap ``c`` is clamped by ``D1 c clamp``
    to ``V2 = vclamp``. With the ideal diode and the defaults, ``v(c) = 2 V``
    and the diode carries ``(5 - 2)/1k - 2/2k = 2 mA``."""
    return Circuit.from_netlist(
        f"""Diode clamp
V1 in 0 {vin!r}
R1 in c 1k
R2 c 0 2k
D1 c clamp DCLAMP
V2 clamp 0 {vclamp!r}
.model DCLAMP D(VF={vf!r} RON={ron!r})
.end
""",
        title=True,
    )


def or_gate(
    inputs: tuple[float, ...] = (5.0, 0.0, 3.3),
    vf: float = 0.6,
    ron: float = 1.0,
    rload: float = 10e3,
) -> Circuit:
    """A diode OR gate: each input ``V_k in_k 0`` drives ``D_k in_k out``, with a
    pull-down ``RL out 0``; the output follows the highest input less ``vf``."""
    if len(inputs) == 0:
        raise ParameterError("inputs: give at least one input voltage")
    lines = ["Diode OR gate"]
    for k, v in enumerate(inputs, start=1):
        lines += [f"VIN{k} in{k} 0 {v!r}", f"D{k} in{k} out DOR"]
    lines += [f"RL out 0 {rload!r}", f".model DOR D(VF={vf!r} RON={ron!r})", ".end"]
    return Circuit.from_netlist("\n".join(lines) + "\n", title=True)


def diode_ladder(
    stages: int = 50,
    vin: float = 20.0,
    vf: float = 0.6,
    ron: float = 0.5,
    rseries: float = 10.0,
    rshunt: float = 1e3,
) -> Circuit:
    """A ladder of ``stages`` series diodes, each behind a series resistor and
    followed by a shunt resistor to ground::

        in -RS1- m1 -D1-> n1 -RS2- m2 -D2-> n2 ...   (RP_k from n_k to ground)

    Every stage drops at least ``vf``, so the first stages conduct and the
    rest are off with their nodes at 0 V."""
    stages = checked_count(stages, 1, "stages")
    lines = ["Diode ladder", f"V1 n0 0 {vin!r}"]
    for k in range(1, stages + 1):
        lines += [
            f"RS{k} n{k - 1} m{k} {rseries!r}",
            f"D{k} m{k} n{k} DLAD",
            f"RP{k} n{k} 0 {rshunt!r}",
        ]
    lines += [f".model DLAD D(VF={vf!r} RON={ron!r})", ".end"]
    return Circuit.from_netlist("\n".join(lines) + "\n", title=True)


def random_network(
    seed: int,
    n_nodes: int = 12,
    n_diodes: int = 8,
    n_vsources: int = 2,
    n_isources: int = 1,
    extra_resistors: int = 6,
    ideal: bool = False,
) -> Circuit:
    """A random resistor-diode network with unique node voltages.

    A random spanning tree of resistors joins every node to ground (so the
    linear part is non-singular), ``extra_resistors`` more close loops,
    voltage sources pin distinct nodes to ground (no source loop), current
    sources join random nodes, and diodes join random node pairs (ground
    included), with VF in [0, 0.8] V.

    Uniqueness: eliminating the free variables leaves the diode LCP matrix
    ``R + A_D' Z A_D`` (see :mod:`binlin.circuits.mna`). With RON in
    [0.1, 100] ohm (``ideal=False``) it is positive definite. With ideal
    diodes (``ideal=True``, RON = VF = 0) the diodes form a forest that does
    not touch the source-pinned nodes, so ``A_D`` has independent columns
    outside the range of the sources and ``A_D' Z A_D`` is again positive
    definite.
    """
    seed = checked_count(seed, 0, "seed")
    ideal = bool(check_flag(ideal, "ideal"))
    n_nodes = checked_count(n_nodes, 2, "n_nodes")
    for name, value in (
        ("n_diodes", n_diodes),
        ("n_isources", n_isources),
        ("extra_resistors", extra_resistors),
    ):
        checked_count(value, 0, name)
    if checked_count(n_vsources, 0, "n_vsources") > n_nodes:
        raise ParameterError(
            f"n_vsources: at most one source per node ({n_nodes}), got {n_vsources}"
        )
    rng = np.random.default_rng(seed)
    names = ["0", *(f"n{k}" for k in range(1, n_nodes + 1))]
    lines = [f"Random network seed={seed}"]

    def ohms() -> float:
        return float(10 ** rng.uniform(2, 4))

    order = rng.permutation(np.arange(1, n_nodes + 1))
    connected = [0]
    r = 0
    for k in order:
        other = connected[rng.integers(len(connected))]
        r += 1
        lines.append(f"R{r} {names[k]} {names[other]} {ohms():.6g}")
        connected.append(int(k))
    for _ in range(extra_resistors):
        a, b = rng.choice(n_nodes + 1, size=2, replace=False)
        r += 1
        lines.append(f"R{r} {names[a]} {names[b]} {ohms():.6g}")
    pinned = rng.choice(np.arange(1, n_nodes + 1), size=n_vsources, replace=False)
    for k, node in enumerate(pinned, start=1):
        lines.append(f"V{k} {names[node]} 0 {rng.uniform(-10, 10):.6g}")
    for k in range(1, n_isources + 1):
        a, b = rng.choice(n_nodes + 1, size=2, replace=False)
        lines.append(f"I{k} {names[a]} {names[b]} {rng.uniform(-5e-3, 5e-3):.6g}")
    if ideal:
        free = [0, *(k for k in range(1, n_nodes + 1) if k not in set(pinned.tolist()))]
        root = {k: k for k in free}

        def find(x: int) -> int:
            while root[x] != x:
                x = root[x]
            return x

        d = 0
        # (a forest on the unpinned nodes: fewer diodes where it cannot hold more)
        for _ in range(50 * n_diodes if len(free) > 1 else 0):
            if d == n_diodes:
                break
            a, b = (int(x) for x in rng.choice(free, size=2, replace=False))
            if find(a) == find(b):
                continue
            root[find(a)] = find(b)
            d += 1
            lines.append(f"D{d} {names[a]} {names[b]} DIDEAL")
        lines.append(".model DIDEAL D")
    else:
        for d in range(1, n_diodes + 1):
            a, b = rng.choice(n_nodes + 1, size=2, replace=False)
            lines.append(f"D{d} {names[a]} {names[b]} DM{d}")
            lines.append(
                f".model DM{d} D(VF={rng.uniform(0, 0.8):.6g} RON={10 ** rng.uniform(-1, 2):.6g})"
            )
    lines.append(".end")
    return Circuit.from_netlist("\n".join(lines) + "\n", title=True)
