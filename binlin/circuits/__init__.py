"""Diode circuits: netlists to mixed LCPs, operating points and DC sweeps.

A circuit of resistors, DC sources and piecewise-linear diodes is modified
nodal analysis plus one complementarity row per diode (the paper's
introduction names the diode as a binary nonlinearity). Build it in Python
or parse a SPICE-subset netlist::

    from binlin.circuits import Circuit
    c = Circuit.from_netlist(text)
    op = c.operating_point()        # op.voltages, op.currents, op.diode_states
    sweep = c.dc_sweep("V1", values)

See ``docs/circuits.md`` for the netlist format and the formulation.
"""

from .circuit import Circuit, NameMap, OperatingPoint, UnknownNameError
from .elements import CurrentSource, Diode, DiodeModel, Resistor, VoltageSource
from .netlist import parse_netlist, parse_value
from .plot import plot_sweep
from .sweep import DCSweep, dc_sweep

__all__ = [
    "Circuit",
    "OperatingPoint",
    "NameMap",
    "UnknownNameError",
    "DCSweep",
    "dc_sweep",
    "parse_netlist",
    "parse_value",
    "Resistor",
    "VoltageSource",
    "CurrentSource",
    "Diode",
    "DiodeModel",
    "plot_sweep",
]
