r"""Run a circuit through ngspice, the independent peer, for cross-checks.

ngspice has no piecewise-linear diode, and its exponential diode is not the
same model, so each diode ``D anode cathode (VF, RON)`` is replaced by an
equivalent that ngspice solves accurately::

    anode --S--> x --[V: VF]--> y --[R: RON - RSW]--> cathode

* ``S`` is a voltage-controlled switch (``SW`` model, ``RON = RSW = 1 mOhm``,
  ``ROFF = 1 GOhm``, threshold ``VT = 0``, no hysteresis) controlled by
  **its own terminal voltage** ``v(anode) - v(x)``. In the on state that
  voltage is ``RSW i``, positive exactly when the current is forward; in
  the off state almost all of ``v_d - VF`` falls across ``ROFF``, positive
  exactly when the diode is forward-biased beyond ``VF``. So the switch's
  own state test is the diode's complementarity test, with no threshold
  offset to tune, and the switch's state at convergence is checked against
  it afterwards (:attr:`NgspiceResult.consistent`).
* ``V`` (``VF`` volts, also when 0) is the forward voltage and the ammeter
  of the diode current.
* ``R`` is the on-resistance less the switch's own ``RSW`` (omitted when
  ``RON <= RSW``), so the on branch is exactly ``v_d = VF + RON i`` for
  ``RON >= RSW``. The remaining model errors are the switch's ``RSW i`` for
  diodes with ``RON < RSW`` (ideal diodes) and the leakage
  ``(v_d - VF) / ROFF`` of off diodes: microvolts for milliampere currents
  and kilo-ohm resistors.

:func:`run_ngspice` writes the netlist with ``.control / set numdgt=15 / op /
print all / quit`` (15 printed digits instead of 7), every node and element
under a name of binlin's making (:func:`ngspice_netlist`), runs ``ngspice
-b`` and reads the node voltages and branch currents from its output. It
judges the run by what ngspice reports of itself, never by the names it
echoes: its exit status (0 once the script has run), its own failure lines on
stderr (``Error...``, ``op simulation(s) aborted``) and the values it must
print.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field

from ..arrays import checked_real
from ..errors import BinlinError, MissingDependencyError
from .circuit import Circuit, NameMap
from .elements import CurrentSource, Diode, Resistor, VoltageSource, fold
from .mna import node_key

__all__ = [
    "NgspiceError",
    "NgspiceResult",
    "ngspice_netlist",
    "run_ngspice",
    "find_ngspice",
    "RSW",
    "ROFF",
]

#: on-resistance of the replacement switch (ohm)
RSW = 1e-3
#: off-resistance of the replacement switch (ohm)
ROFF = 1e9

_LINE = re.compile(r"^\s*([^\s=]+)\s*=\s*([-+0-9.eE]+)\s*$")


class NgspiceError(BinlinError):
    """ngspice failed, or its output could not be read."""


def find_ngspice() -> str | None:
    """Path of the ``ngspice`` executable, or None."""
    return shutil.which("ngspice")


@dataclass(frozen=True)
class _Replacement:
    diode: Diode
    x: str  # between switch and VF source
    y: str  # between VF source and RON resistor (the cathode when no resistor)
    switch: str
    vsource: str
    resistor: str | None


@dataclass(frozen=True)
class NgspiceResult:
    """An operating point computed by ngspice (same keys as
    :class:`~binlin.circuits.OperatingPoint`).

    Attributes
    ----------
    voltages : NameMap
        Node -> V (the circuit's nodes; ground as 0).
    currents : NameMap
        Element -> A (voltage sources: ngspice's ``i(v)``; diodes: the
        ammeter current; resistors: from the node voltages; current sources:
        their value).
    diode_states : NameMap
        Diode -> ``"on"`` / ``"off"``, the replacement switch's state.
    consistent : bool
        Every switch's state agrees with its own control voltage (on: the
        current is forward; off: the diode is not forward-biased beyond VF),
        to ``1e-9`` of the circuit's scale.
    netlist, output : str
        What was run and what ngspice printed.
    """

    voltages: NameMap
    currents: NameMap
    diode_states: NameMap
    consistent: bool
    netlist: str = field(repr=False)
    output: str = field(repr=False)


def ngspice_netlist(
    circuit: Circuit, rsw: float = RSW, roff: float = ROFF
) -> tuple[str, list[_Replacement]]:
    """The circuit as an ngspice netlist with each diode replaced by a switch
    (on-resistance ``rsw``, off-resistance ``roff``), a VF source and a
    resistor (see the module docstring), and the replacements.

    Every node and element is written under a name of binlin's making
    (``n1``, ``R2``; ground ``0``), each card after a comment line with the
    element as the circuit names it, since ngspice does not keep every name
    binlin accepts: it drops quotes (``"x`` would be node ``x``), reads braces
    as expressions and words such as ``ac`` after a source's nodes as
    keywords, and rewrites non-ASCII letters (``é`` and ``ß`` would be one
    node).

    Raises
    ------
    ParameterError
        For an ``rsw`` or ``roff`` that is not a positive finite number.
    """
    return _netlist(circuit, rsw, roff)[:2]


def _netlist(
    circuit: Circuit, rsw: float, roff: float
) -> tuple[str, list[_Replacement], dict[str, str], dict[str, str]]:
    """:func:`ngspice_netlist`, the names written for the nodes (by
    :func:`~binlin.circuits.mna.node_key`), and for each voltage source and
    diode (by :func:`~binlin.circuits.elements.fold`) the source of the
    netlist whose ``#branch`` current is its current."""
    checked_real("rsw", rsw, 0.0, open_low=True)
    checked_real("roff", roff, 0.0, open_low=True)
    nodes = {node_key(n): f"n{k + 1}" for k, n in enumerate(circuit.nodes)}
    nodes[node_key("0")] = "0"
    branches: dict[str, str] = {}
    lines = [f"{circuit.title or 'binlin circuit'} (binlin cross-check)"]
    reps: list[_Replacement] = []
    for k, e in enumerate(circuit.elements, start=1):
        a, b = nodes[node_key(e.n1)], nodes[node_key(e.n2)]
        lines.append(f"* {e.name} {e.n1} {e.n2}")
        if isinstance(e, Diode):
            r_series = e.ron - rsw
            rep = _Replacement(
                e,
                x=f"x{k}",
                y=f"y{k}" if r_series > 0 else b,
                switch=f"S{k}",
                vsource=f"VD{k}",
                resistor=f"RD{k}" if r_series > 0 else None,
            )
            lines.append(f"{rep.switch} {a} {rep.x} {a} {rep.x} BLSWITCH")
            lines.append(f"{rep.vsource} {rep.x} {rep.y} DC {e.vf!r}")
            if rep.resistor is not None:
                lines.append(f"{rep.resistor} {rep.y} {b} {r_series!r}")
            reps.append(rep)
            branches[fold(e.name)] = rep.vsource
        else:
            if isinstance(e, VoltageSource):
                branches[fold(e.name)] = f"V{k}"
            dc = "DC " if isinstance(e, (VoltageSource, CurrentSource)) else ""
            lines.append(f"{e.letter}{k} {a} {b} {dc}{e.value!r}")
    if reps:
        lines.append(f".model BLSWITCH SW(VT=0 VH=0 RON={rsw!r} ROFF={roff!r})")
    # numdgt: print 15 digits, not ngspice's default 7, which would limit the
    # comparison; quit: exit 0 once the script has run (else batch mode exits
    # 1, "no simulations run", for want of an analysis card outside .control)
    lines += [".control", "set numdgt=15", "op", "print all", "quit", ".endc", ".end"]
    return "\n".join(lines) + "\n", reps, nodes, branches


#: how ngspice reports that it failed, on stderr: "Error: ...", "Error on line
#: ...", "ERROR: fatal error ...", and "op simulation(s) aborted" (also
#: "interrupted", "not started"). Only its own lines can match: the one text of
#: the user's it reads, the title, it echoes on stdout
_FAILURE = re.compile(
    r"^\s*(?:error\b.*|\S+ simulation(?:\(s\) aborted| interrupted| not started))$",
    re.IGNORECASE | re.MULTILINE,
)


def run_ngspice(
    circuit: Circuit,
    executable: str | None = None,
    timeout: float = 60.0,
    rsw: float = RSW,
    roff: float = ROFF,
) -> NgspiceResult:
    """The operating point of ``circuit`` by ``ngspice -b``, each diode
    replaced as the module docstring describes (``rsw``, ``roff``: the
    switch's on- and off-resistance).

    Raises
    ------
    MissingDependencyError
        If ngspice is not installed (Debian/Ubuntu: ``apt-get install ngspice``).
    NgspiceError
        If ngspice fails (a non-zero exit status, or an error or aborted
        analysis on stderr) or prints no value for a node or a source.
    ParameterError
        For an ``rsw``, ``roff`` or ``timeout`` that is not a positive
        finite number.
    """
    checked_real("timeout", timeout, 0.0, open_low=True)
    exe = executable or find_ngspice()
    if exe is None:
        raise MissingDependencyError(
            "ngspice", "ngspice", "the ngspice cross-check (apt-get install ngspice)"
        )
    text, reps, nodes, branches = _netlist(circuit, rsw, roff)
    with tempfile.TemporaryDirectory(prefix="binlin-ngspice-") as tmp:
        path = os.path.join(tmp, "circuit.cir")
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
        try:
            proc = subprocess.run(
                [exe, "-b", path],
                capture_output=True,
                text=True,
                encoding="utf-8",
                errors="replace",  # ngspice echoes a non-ASCII title as it pleases
                timeout=timeout,
                cwd=tmp,
                check=False,
            )
        except subprocess.TimeoutExpired:
            raise NgspiceError(f"ngspice did not finish within {timeout} s") from None
    out = proc.stdout + proc.stderr
    failure = _FAILURE.search(proc.stderr)
    if proc.returncode != 0 or failure:
        said = f": {failure.group(0).strip()}" if failure else ""
        raise NgspiceError(
            f"ngspice failed (exit status {proc.returncode}{said}); its output:\n{out[-2000:]}"
        )
    values: dict[str, float] = {}
    for line in proc.stdout.splitlines():
        m = _LINE.match(line)
        if m:
            try:
                values[fold(m.group(1))] = float(m.group(2))
            except ValueError:
                continue

    def value(key: str, what: str) -> float:
        try:
            return values[fold(key)]
        except KeyError:
            raise NgspiceError(
                f"ngspice printed no {what} ({key}); its output:\n{out[-2000:]}"
            ) from None

    def pot(n: str) -> float:
        spice = nodes[node_key(n)]
        return 0.0 if spice == "0" else value(spice, f"voltage for node {n!r}")

    def branch(name: str) -> float:
        return value(f"{branches[fold(name)]}#branch", f"current for {name!r}")

    voltages = NameMap({"0": 0.0})
    for n in circuit.nodes:
        voltages[n] = pot(n)
    currents, states = NameMap(), NameMap()
    scale_v = max([abs(v) for v in voltages.values()] + [1e-300])
    consistent = True
    rep_of = {r.diode.name: r for r in reps}
    for e in circuit.elements:
        if isinstance(e, Resistor):
            currents[e.name] = (pot(e.n1) - pot(e.n2)) / e.resistance
        elif isinstance(e, VoltageSource):
            currents[e.name] = branch(e.name)
        elif isinstance(e, CurrentSource):
            currents[e.name] = e.current
        elif isinstance(e, Diode):
            rep = rep_of[e.name]
            i = branch(e.name)
            v_sw = pot(e.anode) - value(rep.x, f"voltage between the switch and VF of {e.name!r}")
            # the switch conducts when its resistance v_sw / i is rsw, not roff
            on = abs(v_sw) < abs(i) * (rsw * roff) ** 0.5
            states[e.name] = "on" if on else "off"
            currents[e.name] = i
            # the switch's own control: on needs v_sw = rsw i >= 0 (forward current),
            # off needs v_sw <= 0 (not forward-biased beyond VF)
            consistent &= (v_sw >= -1e-9 * scale_v) if on else (v_sw <= 1e-9 * scale_v)
    return NgspiceResult(voltages, currents, states, bool(consistent), text, out)
