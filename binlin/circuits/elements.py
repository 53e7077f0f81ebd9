"""Circuit elements: resistors, DC sources and piecewise-linear diodes.

Each element is a frozen record of its name, its two nodes, its value and,
when it came from a netlist, the line it was declared on (so that every
error can point at that line). A value (a diode model's ``vf`` and ``ron``
too) is given as a real number (Python's or numpy's; a boolean, or a
complex number with an imaginary part, is refused) or as text read as a
netlist reads it (``"1k"``, ``"50m"``:
:func:`~binlin.circuits.netlist.parse_value`), and kept as a float. Sign
conventions are SPICE's:

* ``R n1 n2 value``: the current is ``(v(n1) - v(n2)) / R``, from ``n1`` to
  ``n2`` through the resistor;
* ``V n+ n- value``: ``v(n+) - v(n-) = value``; its current is the one
  flowing *into* ``n+`` from the circuit, through the source, out of ``n-``
  (ngspice's ``i(v1)``, negative for a source that delivers power);
* ``I n+ n- value``: ``value`` amperes flow from ``n+`` through the source
  to ``n-`` (so the source pushes current into the circuit at ``n-``);
* ``D anode cathode model``: the current flows from anode to cathode.

A diode is piecewise linear (see :class:`DiodeModel`): *on*,
``v_d = VF + RON i``, ``i >= 0``; *off*, ``i = 0``, ``v_d <= VF``. With
``VF = RON = 0`` it is the ideal diode.
"""

from __future__ import annotations

import math
import string
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..arrays import checked_count, real_number
from ..errors import ProblemError
from ..flags import check_flag

__all__ = [
    "Element",
    "Resistor",
    "VoltageSource",
    "CurrentSource",
    "Diode",
    "DiodeModel",
    "GROUND_NAMES",
    "is_ground",
    "where",
    "check_name",
    "check_line",
    "check_flag",
    "fold",
]

#: the smallest normal float: resistances lie in [_TINY, 1 / _TINY]
_TINY = float(np.finfo(np.float64).tiny)

#: node names that mean the reference node (case-insensitive)
GROUND_NAMES = ("0", "gnd")

#: SPICE folds the case of ASCII letters only: Unicode folding would merge
#: distinct names (``ß`` and ``ss``, ``ﬁ`` and ``fi``) into one node or element
_ASCII_LOWER = str.maketrans(string.ascii_uppercase, string.ascii_lowercase)


def fold(name: str) -> str:
    """``name`` with ASCII letters in lower case, the key under which names
    that SPICE reads as one (``OUT`` and ``out``) meet; other characters are
    kept, so ``ß`` and ``ss`` stay two names.

    Examples
    --------
    >>> fold("Vcc_OUT"), fold("ß") == fold("ss")
    ('vcc_out', False)
    """
    return name.translate(_ASCII_LOWER)


def is_ground(node: str) -> bool:
    """True for the reference node: ``0`` or ``gnd`` (any case)."""
    return fold(node) in GROUND_NAMES


def where(line: int | None, name: str | None = None) -> str:
    """The prefix of an error message: ``"line 7 (R3): "``, ``"R3: "`` or ``""``."""
    if line is not None and name:
        return f"line {line} ({name}): "
    if line is not None:
        return f"line {line}: "
    return f"{name}: " if name else ""


def _finite(value: float | str, what: str, line: int | None, name: str) -> float:
    """``value`` as a finite float: a real number, or text read as a netlist
    reads a value (``"1k"``; ``float`` would take ``"5"`` and refuse
    ``"1k"``)."""
    if isinstance(value, (bytes, bytearray)):  # float() would read b"5", not b"1k"
        raise ProblemError(
            f"{where(line, name)}{what} must be a number or text (str), got {value!r}"
        )
    if isinstance(value, str):
        from .netlist import parse_value  # the reader builds elements: imported when used

        x = parse_value(value, line, name, what)
    else:
        x = real_number(value, f"{where(line, name)}{what}")
    if not math.isfinite(x):
        raise ProblemError(f"{where(line, name)}{what} must be finite, got {x}")
    return x


#: what a name may not hold: the netlist reader splits a line at whitespace,
#: commas and parentheses, joins tokens around '=', and cuts it at ';' and at
#: a '$' after whitespace, so such a name could not be read back
_NAME_RULE = (
    "without whitespace or any of ; , ( ) = and not starting with $ (a netlist could not hold them)"
)


def check_name(text: object, what: str, line: int | None = None, owner: str | None = None) -> str:
    """``text`` if a netlist can hold it as a name and read it back (see
    ``_NAME_RULE``); else a :class:`~binlin.ProblemError` saying ``what``
    must be."""
    if (
        not isinstance(text, str)
        or not text
        or text.startswith("$")
        or any(c.isspace() or c in ";,()=" for c in text)
    ):
        raise ProblemError(
            f"{where(line, owner)}{what} must be a non-empty string {_NAME_RULE}, got {text!r}"
        )
    return text


def check_line(line: object, owner: str | None = None) -> int | None:
    """``line``, a netlist line number (1 or more) or None, as an int: it
    words the messages (:func:`where`); else a :class:`~binlin.ProblemError`
    naming ``owner`` (the element or model) when given."""
    if line is None:
        return None
    return checked_count(line, 1, f"{where(None, owner)}line", ProblemError)


def _nodes(element: Element | Diode) -> None:
    """Refuse a node of ``element`` that a netlist could not hold, naming
    the field and its role (``n2 (the cathode)``)."""
    for field, role, node in zip(("n1", "n2"), element.terminals, element.nodes, strict=True):
        check_name(node, f"{field} (the {role}): a node name", element.line, element.name)


@dataclass(frozen=True)
class DiodeModel:
    """A piecewise-linear diode model, ``.model NAME D(VF=0.7 RON=0.05)``.

    Built from its fields, in this order; ``vf`` and ``ron`` may be given
    as netlist text (``"50m"``) and are kept as floats.

    Attributes
    ----------
    name : str
        The model name diodes refer to.
    vf : float
        Forward (threshold) voltage in volts; default 0.
    ron : float
        On-resistance in ohms, ``>= 0``; default 0 (with ``vf = 0`` the ideal
        diode).
    line : int or None
        Netlist line of the ``.model`` card (1 or more); None when built in code.

    Raises
    ------
    ProblemError
        For a name a netlist could not hold, a ``vf`` or ``ron`` that is
        not a finite real number (a boolean or a complex number is not one)
        or reads as none, a negative ``ron``, or a ``line`` that is not a
        positive integer.
    """

    name: str
    vf: float = 0.0
    ron: float = 0.0
    line: int | None = None

    def __post_init__(self) -> None:
        check_name(self.name, "model: a diode model's name", self.line)
        object.__setattr__(self, "line", check_line(self.line, self.name))
        object.__setattr__(self, "vf", _finite(self.vf, "VF", self.line, self.name))
        ron = _finite(self.ron, "RON", self.line, self.name)
        if ron < 0:
            raise ProblemError(f"{where(self.line, self.name)}RON must be >= 0 ohm, got {ron}")
        object.__setattr__(self, "ron", ron)


@dataclass(frozen=True)
class Element:
    """A two-terminal element. Subclasses fix :attr:`letter` and the meaning
    of :attr:`value`."""

    letter: ClassVar[str]
    #: what the value is, for messages
    quantity: ClassVar[str]
    #: what ``n1`` and ``n2`` are, for messages
    terminals: ClassVar[tuple[str, str]] = ("first node", "second node")

    name: str
    n1: str
    n2: str
    value: float
    line: int | None = None

    def __post_init__(self) -> None:
        check_name(self.name, "name: an element name", self.line)
        object.__setattr__(self, "line", check_line(self.line, self.name))
        if fold(self.name[0]) != fold(self.letter):
            raise ProblemError(
                f"{where(self.line, self.name)}a {type(self).__name__}'s name must start with "
                f"{self.letter!r} (SPICE's element letter)"
            )
        _nodes(self)
        object.__setattr__(self, "value", self._read(self.value, self.line))

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.n1, self.n2)

    def _read(self, value: float | str, line: int | None) -> float:
        """``value`` as this element's kind holds one (a subclass adds its
        own checks), errors prefixed with ``line`` and the name."""
        return _finite(value, self.quantity, line, self.name)

    def read_value(self, value: float | str) -> float:
        """``value`` read and checked as this element's constructor reads
        one (a number, or netlist text such as ``"1k"``): the one reader of
        :meth:`Circuit.set_value` and :meth:`Circuit.dc_sweep`.

        Parameters
        ----------
        value : float or str
            A resistance (ohm), voltage (V) or current (A), as the element is.

        Returns
        -------
        float

        Raises
        ------
        ProblemError
            Naming the element but not its line (the value is the caller's,
            not the netlist's), for a value the element refuses.
        """
        return self._read(value, None)


@dataclass(frozen=True)
class Resistor(Element):
    """``R n1 n2 resistance`` (ohms, > 0).

    Built from its fields, in this order; ``value`` may be given as netlist
    text (``"1k"``) and is kept as a float.

    Attributes
    ----------
    name : str
        Starts with ``R`` (SPICE's element letter).
    n1, n2 : str
        The nodes; the current ``(v(n1) - v(n2)) / R`` flows from ``n1`` to
        ``n2``.
    value : float
        The resistance (ohms): it and the conductance ``1/R`` must be normal
        floats, since the formulation holds ``1/R``. A short is a 0 V
        source.
    line : int or None
        Netlist line of the card (1 or more); None when built in code.
    resistance : float
        ``value``.
    nodes : tuple of str
        ``(n1, n2)``.

    Raises
    ------
    ProblemError
        Naming the field (``n2 (the second node)``): for a name that does not
        start with ``R``, nodes a netlist could not hold, a resistance that is
        not a real number, not positive or out of range, or a ``line`` that
        is not a positive integer.
    """

    letter = "R"
    quantity = "resistance"

    def _read(self, value: float | str, line: int | None) -> float:
        r = super()._read(value, line)
        if r <= 0:
            raise ProblemError(
                f"{where(line, self.name)}resistance must be > 0 ohm, got {r} "
                "(a passive linear part keeps the operating point unique; use a 0 V source "
                "for a short)"
            )
        # the formulation holds the conductance 1/R: with R and 1/R both
        # normal floats neither overflows nor loses its precision to underflow
        if not _TINY <= r <= 1.0 / _TINY:
            raise ProblemError(
                f"{where(line, self.name)}resistance {r!r} ohm is out of range: "
                "it and its conductance 1/R must be normal floating-point numbers; give a "
                f"resistance between {_TINY:.3g} and {1.0 / _TINY:.3g} ohm (use a 0 V source "
                "for a short)"
            )
        return r

    @property
    def resistance(self) -> float:
        return self.value


@dataclass(frozen=True)
class VoltageSource(Element):
    """``V n+ n- [DC] voltage``: ``v(n+) - v(n-) = voltage``.

    Built from its fields, in this order; ``value`` may be given as netlist
    text (``"5V"``) and is kept as a float.

    Attributes
    ----------
    name : str
        Starts with ``V``; :meth:`Circuit.dc_sweep` refers to it by name.
    n1, n2 : str
        The nodes ``n+`` and ``n-``. Its current is the one flowing into
        ``n+`` from the circuit, through the source, out of ``n-`` (ngspice's
        ``i(v1)``: negative for a source that delivers power).
    value : float
        The voltage (V), finite.
    line : int or None
        Netlist line of the card (1 or more); None when built in code.
    voltage : float
        ``value``.
    nodes : tuple of str
        ``(n1, n2)``.

    Raises
    ------
    ProblemError
        Naming the field (``n2 (the negative node)``): for a name that does
        not start with ``V``, nodes a netlist could not hold, a voltage that
        is not a finite real number, or a ``line`` that is not a positive
        integer.
    """

    letter = "V"
    quantity = "voltage"
    terminals = ("positive node", "negative node")

    @property
    def voltage(self) -> float:
        return self.value


@dataclass(frozen=True)
class CurrentSource(Element):
    """``I n+ n- [DC] current``: ``current`` flows from ``n+`` through the
    source to ``n-``.

    Built from its fields, in this order; ``value`` may be given as netlist
    text (``"2mA"``) and is kept as a float.

    Attributes
    ----------
    name : str
        Starts with ``I``; :meth:`Circuit.dc_sweep` refers to it by name.
    n1, n2 : str
        The nodes ``n+`` and ``n-``: a positive current leaves the source
        into the circuit at ``n-``.
    value : float
        The current (A), finite.
    line : int or None
        Netlist line of the card (1 or more); None when built in code.
    current : float
        ``value``.
    nodes : tuple of str
        ``(n1, n2)``.

    Raises
    ------
    ProblemError
        Naming the field (``n2 (the negative node)``): for a name that does
        not start with ``I``, nodes a netlist could not hold, a current that
        is not a finite real number, or a ``line`` that is not a positive
        integer.
    """

    letter = "I"
    quantity = "current"
    terminals = ("positive node", "negative node")

    @property
    def current(self) -> float:
        return self.value


@dataclass(frozen=True)
class Diode:
    """``D anode cathode MODEL``: a piecewise-linear diode.

    Branch *on*: ``v(anode) - v(cathode) = vf + ron * i`` with ``i >= 0``;
    branch *off*: ``i = 0`` with reverse margin
    ``vf + ron * i - (v(anode) - v(cathode)) >= 0``. The pair ``(i, margin)``
    is one complementarity row of the circuit's LCP.

    Built from its fields, in this order.

    Attributes
    ----------
    name : str
        Starts with ``D``.
    n1, n2 : str
        The anode and the cathode; the current flows from anode to cathode.
    model : DiodeModel
        Its ``vf`` and ``ron``.
    line : int or None
        Netlist line of the card (1 or more); None when built in code.
    anode, cathode : str
        ``n1`` and ``n2``.
    vf, ron : float
        The model's.
    nodes : tuple of str
        ``(n1, n2)``.

    Raises
    ------
    ProblemError
        Naming the field (``n2 (the cathode)``): for a name that does not
        start with ``D``, nodes a netlist could not hold, a ``model`` that is
        not a DiodeModel, or a ``line`` that is not a positive integer.
    """

    letter: ClassVar[str] = "D"
    terminals: ClassVar[tuple[str, str]] = ("anode", "cathode")

    name: str
    n1: str
    n2: str
    model: DiodeModel
    line: int | None = None

    def __post_init__(self) -> None:
        check_name(self.name, "name: a diode's name", self.line)
        object.__setattr__(self, "line", check_line(self.line, self.name))
        if fold(self.name[0]) != "d":
            raise ProblemError(
                f"{where(self.line, str(self.name))}a diode's name must start with 'D'"
            )
        _nodes(self)
        if not isinstance(self.model, DiodeModel):
            raise ProblemError(f"{where(self.line, self.name)}model must be a DiodeModel")

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.n1, self.n2)

    @property
    def anode(self) -> str:
        return self.n1

    @property
    def cathode(self) -> str:
        return self.n2

    @property
    def vf(self) -> float:
        return self.model.vf

    @property
    def ron(self) -> float:
        return self.model.ron
