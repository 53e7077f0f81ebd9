"""The circuit: a :class:`~binlin.BinarySystem` whose zones are diodes.

Every diode is a zone with two linear branches, *on* (``v_d = VF + RON i``,
current ``i >= 0``) and *off* (``i = 0``, reverse margin
``VF + RON i - v_d >= 0``); the paired variables are the current and the
reverse margin (``variable_names``). The linear part is modified nodal
analysis; :mod:`binlin.circuits.mna` assembles the symmetric MLCP and
``docs/circuits.md`` derives it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, cast

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..arrays import real_array
from ..engine.driver import solve as _solve
from ..errors import ParameterError, ProblemError, SolveError
from ..problem import LCP
from ..solution import Solution, Status
from ..system import BinarySystem
from .elements import (
    CurrentSource,
    Diode,
    DiodeModel,
    Element,
    Resistor,
    VoltageSource,
    check_flag,
    check_name,
    fold,
    is_ground,
    where,
)
from .mna import (
    MNA,
    build_mna,
    check_topology,
    explain_infeasibility,
    node_key,
    nonsingular_choice,
    value_of,
)

if TYPE_CHECKING:
    from .sweep import DCSweep

__all__ = ["Circuit", "OperatingPoint", "NameMap", "UnknownNameError", "DENSE_MAX"]

#: circuits with at most this many MLCP rows hand the engine a dense M
DENSE_MAX = 400

_EPS = float(np.finfo(np.float64).eps)


class UnknownNameError(ProblemError, KeyError):
    """A key that is none of the names a :class:`NameMap` holds.

    A :class:`~binlin.ProblemError` (binlin's own) and a :class:`KeyError`
    (what a dict raises, so ``try: m[k] except KeyError`` still works); the
    message names the key and the names there are.
    """

    # KeyError's str is the repr of its argument (a key): this one is a message
    __str__ = BaseException.__str__


class NameMap(dict):
    """A dict keyed by element or node names as written, looked up
    case-insensitively as SPICE names are (``op.voltages["OUT"]`` finds
    ``out``): in ASCII letters only (:func:`~binlin.circuits.elements.fold`),
    so ``ß`` does not find ``ss``. The ground aliases are one name
    (``op.voltages["gnd"]`` finds ``"0"``), as they are one node. An integer
    is the name a netlist writes with its digits: ``op.voltages[0]`` is
    ground, ``op.voltages[3]`` the node ``3``.

    Storing under a name already present in another spelling (``GND``
    beside ``gnd``, ``OUT`` beside ``out``) replaces that entry's value and
    keeps its first spelling, so no name is listed twice. Looking up a key
    that is none of the names (a missing name, or no name at all: a slice,
    a float, None) raises :class:`UnknownNameError`, naming the key and the
    names there are.
    """

    #: what a message about a key that is no name adds (a sweep's maps point to its steps)
    key_hint: ClassVar[str] = ""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__()
        self.update(*args, **kwargs)

    def _fold(self, key: Any) -> Any:
        if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
            key = str(key)  # a netlist's node 0 or 3, written as the number
        if isinstance(key, str) and not dict.__contains__(self, key):
            folded = node_key(key)
            for k in self:
                if isinstance(k, str) and node_key(k) == folded:
                    return k
        return key

    def _has(self, key: Any) -> bool:
        try:
            return dict.__contains__(self, key)
        except TypeError:  # unhashable (a slice, a list): no name
            return False

    def __setitem__(self, key: Any, value: Any) -> None:
        dict.__setitem__(self, self._fold(key), value)

    def setdefault(self, key: Any, default: Any = None) -> Any:
        """The value of ``key`` (looked up as ``[]`` does), first stored as
        ``default`` if no spelling of the name is present.

        Parameters
        ----------
        key : str
            An element or node name.
        default : object, optional
            The value stored when the name is absent (default None).

        Returns
        -------
        object
        """
        return dict.setdefault(self, self._fold(key), default)

    def update(self, *args: Any, **kwargs: Any) -> None:
        """Store each name and value (a mapping, pairs or keywords) as ``[]=`` does.

        Parameters
        ----------
        *args, **kwargs
            As for :meth:`dict.update`.
        """
        for key, value in dict(*args, **kwargs).items():
            self[key] = value

    def __getitem__(self, key: Any) -> Any:
        k = self._fold(key)
        if not self._has(k):
            names = ", ".join(map(repr, list(self)[:12])) + (", ..." if len(self) > 12 else "")
            what = (
                "is not one of the names here"
                if isinstance(k, str)
                else "is not a name (a str, or an int: a numbered node); the names here"
            )
            hint = "" if isinstance(k, str) else self.key_hint
            raise UnknownNameError(f"{key!r} {what}: {names or 'none'}{hint}")
        return dict.__getitem__(self, k)

    def __contains__(self, key: object) -> bool:
        return self._has(self._fold(key))

    def get(self, key: Any, default: Any = None) -> Any:
        """The value of ``key`` looked up case-insensitively, as ``[]`` does.

        Parameters
        ----------
        key : str or int
            An element or node name.
        default : object, optional
            Returned when no name matches (default None).

        Returns
        -------
        object
        """
        k = self._fold(key)
        return dict.__getitem__(self, k) if self._has(k) else default


@dataclass(frozen=True)
class OperatingPoint:
    """The DC operating point of a circuit.

    Attributes
    ----------
    voltages : NameMap
        Node name -> voltage (V), ground included once, as ``"0"`` with
        value 0 (found under ``gnd`` too).
    currents : NameMap
        Element name -> current (A), SPICE's signs: a resistor's from its
        first node to its second, a diode's from anode to cathode, a current
        source's value, and a voltage source's current *into* its ``+``
        terminal (ngspice's ``i(v1)``: negative when it delivers power).
    diode_states : NameMap
        Diode name -> ``"on"`` (conducting: the active branch, with a current
        above the solution's tolerance and above what the rounding of the
        circuit's KCL rows can put through it) or ``"off"``. A diode exactly at its
        threshold (no current, no reverse margin) satisfies both branches
        and is reported ``"off"``.
    solution : binlin.Solution
        The verified MLCP solution (``z = (v, j, i)``; see
        :mod:`binlin.circuits.mna`).
    """

    voltages: NameMap
    currents: NameMap
    diode_states: NameMap
    solution: Solution = field(repr=False)

    @property
    def success(self) -> bool:
        """True if the solution is verified against the MLCP's data."""
        return self.solution.success

    def __str__(self) -> str:
        rows = [f"{'node':>12}  {'voltage / V':>14}"]
        rows += [f"{k:>12}  {v:14.6g}" for k, v in self.voltages.items()]
        rows.append(f"{'element':>12}  {'current / A':>14}")
        for k, v in self.currents.items():
            state = f"  {self.diode_states[k]}" if k in self.diode_states else ""
            rows.append(f"{k:>12}  {v:14.6g}{state}")
        return "\n".join(rows)


class Circuit(BinarySystem):
    """A DC circuit of resistors, DC sources and piecewise-linear diodes.

    Build it in Python (:meth:`add_resistor`, :meth:`add_voltage_source`,
    :meth:`add_current_source`, :meth:`add_diode`) or from a netlist
    (:meth:`from_netlist`), then call :meth:`operating_point` or
    :meth:`dc_sweep`. As a :class:`~binlin.BinarySystem` it has one zone
    per diode with branches ``("on", "off")`` and variables
    ``("current", "reverse voltage")``; :meth:`to_lcp` gives the MLCP.

    Parameters
    ----------
    title : str
        The circuit's title (see :attr:`title`).

    Raises
    ------
    ParameterError
        If ``title`` is not a str or holds a line break.

    Examples
    --------
    >>> from binlin.circuits import Circuit
    >>> c = Circuit.from_netlist('''
    ... * 5 V through a 1k-2k divider, node c clamped by a diode to 2 V
    ... V1 in 0 5
    ... R1 in c 1k
    ... R2 c 0 2k
    ... D1 c clamp IDEAL
    ... V2 clamp 0 2
    ... .model IDEAL D
    ... ''')
    >>> op = c.operating_point()
    >>> round(op.voltages["c"], 12), round(op.currents["D1"], 12), op.diode_states["D1"]
    (2.0, 0.002, 'on')
    """

    branch_names: ClassVar[tuple[str, str]] = ("on", "off")
    variable_names: ClassVar[tuple[str, str]] = ("current", "reverse voltage")

    def __init__(self, title: str = "") -> None:
        self.title = title
        self._elements: list[Element | Diode] = []
        self._names: dict[str, Element | Diode] = {}
        self._mna: MNA | None = None
        self._lcp: LCP | None = None
        self._leaky: tuple[Any, sp.csr_matrix] | None = None

    @property
    def title(self) -> str:
        """The circuit's title: one line, without surrounding whitespace.

        Setting it strips surrounding whitespace, so that :meth:`to_netlist`
        writes it on a ``.title`` card that reads back to the same text; a
        value that is not a str (``None`` would become the title "None") or
        holds a line break raises :class:`~binlin.ParameterError`.
        """
        return self._title

    @title.setter
    def title(self, title: Any) -> None:
        if not isinstance(title, str):
            raise ParameterError(
                f"title: must be a str (one line), got {type(title).__name__} {title!r}"
            )
        if "".join(title.splitlines()) != title:
            raise ParameterError(
                f"title: must be a single line (a netlist's title is one line), got {title!r}"
            )
        self._title = title.strip()

    # ------------------------------------------------------------------ building
    @classmethod
    def from_netlist(cls, text: str, title: bool | None = None) -> Circuit:
        """Parse a SPICE-subset netlist (see :func:`binlin.circuits.netlist.parse_netlist`).

        Parameters
        ----------
        text : str
            The netlist.
        title : bool, optional
            Whether the first line is a title: True always (SPICE's rule),
            False never, None (default) decided from the first non-blank
            line, as :func:`~binlin.circuits.netlist.parse_netlist` documents.

        Returns
        -------
        Circuit

        Raises
        ------
        ParameterError, ProblemError
            As :func:`~binlin.circuits.netlist.parse_netlist` raises them,
            naming the netlist line.
        """
        from .netlist import parse_netlist

        return parse_netlist(text, title=title)

    def add(self, element: Element | Diode) -> Element | Diode:
        """Add an element (names are unique, case-insensitively).

        Parameters
        ----------
        element : Resistor, VoltageSource, CurrentSource or Diode
            The element, already checked by its constructor.

        Returns
        -------
        Element or Diode
            ``element``.

        Raises
        ------
        ProblemError
            If the name is taken, or a diode's model has the name
            (case-insensitively, as in SPICE) of another diode's model with
            other parameters: a netlist could not tell the two apart.
        """
        if not isinstance(element, (Element, Diode)):
            raise ProblemError(f"element: expected a circuit element, got {type(element).__name__}")
        if isinstance(element, Diode):
            m = element.model
            for d in self.diodes:
                if fold(d.model.name) == fold(m.name) and (d.vf, d.ron) != (m.vf, m.ron):
                    raise ProblemError(
                        f"{where(element.line, element.name)}model {m.name!r} is already used by "
                        f"{d.name} with VF={d.vf}, RON={d.ron}; give this diode another model "
                        "name, or that model's parameters (add_diode shares it when vf and ron "
                        "are omitted)"
                    )
        key = fold(element.name)
        if key in self._names:
            old = self._names[key]
            at = f" on line {old.line}" if old.line is not None else ""
            raise ProblemError(
                f"{where(element.line, element.name)}duplicate name: {old.name} is already "
                f"declared{at}; element names must be unique (case-insensitively, as in SPICE)"
            )
        self._elements.append(element)
        self._names[key] = element
        self._invalidate()
        return element

    # values are numbers or SPICE text, which the elements read themselves
    # (their fields are typed as the floats they keep: hence the casts)

    def add_resistor(self, name: str, n1: str, n2: str, resistance: float | str) -> Resistor:
        """``R n1 n2 resistance``: a resistor.

        Parameters
        ----------
        name : str
            The resistor's name, unique in the circuit (case-insensitively).
        n1, n2 : str
            Its nodes (``"0"`` or ``"gnd"`` is ground).
        resistance : float or str
            Ohms: a number or SPICE text (``"1k"``).

        Returns
        -------
        Resistor

        Raises
        ------
        ProblemError
            Naming the resistor: a taken or bad name, a bad node or value.
        """
        return self.add(Resistor(name, n1, n2, cast(float, resistance)))  # type: ignore[return-value]

    def add_voltage_source(
        self, name: str, pos: str, neg: str, voltage: float | str
    ) -> VoltageSource:
        """``V pos neg voltage``: a source holding ``v(pos) - v(neg) = voltage``.

        Parameters
        ----------
        name : str
            The source's name, unique in the circuit (case-insensitively).
        pos, neg : str
            Its positive and negative nodes (``"0"`` or ``"gnd"`` is ground).
        voltage : float or str
            Volts: a number or SPICE text (``"5V"``).

        Returns
        -------
        VoltageSource

        Raises
        ------
        ProblemError
            Naming the source: a taken or bad name, a bad node or value.
        """
        return self.add(VoltageSource(name, pos, neg, cast(float, voltage)))  # type: ignore[return-value]

    def add_current_source(
        self, name: str, pos: str, neg: str, current: float | str
    ) -> CurrentSource:
        """``I pos neg current``: ``current`` flows from ``pos`` through the
        source to ``neg``.

        Parameters
        ----------
        name : str
            The source's name, unique in the circuit (case-insensitively).
        pos, neg : str
            Its nodes (``"0"`` or ``"gnd"`` is ground).
        current : float or str
            Amperes: a number or SPICE text (``"2mA"``).

        Returns
        -------
        CurrentSource

        Raises
        ------
        ProblemError
            Naming the source: a taken or bad name, a bad node or value.
        """
        return self.add(CurrentSource(name, pos, neg, cast(float, current)))  # type: ignore[return-value]

    def add_diode(
        self,
        name: str,
        anode: str,
        cathode: str,
        vf: float | str | None = None,
        ron: float | str | None = None,
        model: str | None = None,
    ) -> Diode:
        """``D name anode cathode model``: a piecewise-linear diode.

        Parameters
        ----------
        name, anode, cathode : str
            The diode's name and nodes; the current flows from anode to
            cathode.
        vf, ron : float or str, optional
            Forward voltage (V) and on-resistance (ohm), numbers or SPICE
            values (``"50m"``); an omitted one is 0 (``vf = ron = 0``: the
            ideal diode), except when ``model`` names a model already in
            the circuit, which supplies it.
        model : str, optional
            The model's name. Default: a model of this diode's own
            (``<name>_model``). A name some diode of the circuit already uses
            (case-insensitively, as in SPICE) shares that model; ``vf`` and
            ``ron``, if given, must then be its parameters. A new name
            defines a model and needs ``vf`` or ``ron``.

        Raises
        ------
        ProblemError
            Naming the diode: a new ``model`` name without ``vf`` or ``ron``
            (an undefined model, as a netlist's diode naming no ``.model``
            card), parameters that differ from those of the existing model
            of that name, or a bad name, node or parameter.
        """
        # the diode's name first: the default model is named after it, and messages name it
        check_name(name, "name: a diode's name")
        known: DiodeModel | None = None
        if model is None:
            model = f"{name}_model"
        else:
            check_name(model, "model: a diode model's name")
            known = next((d.model for d in self.diodes if fold(d.model.name) == fold(model)), None)
            if known is None and vf is None and ron is None:
                raise ProblemError(
                    f"{name}: no diode model named {model!r} in the circuit (no diode uses one), "
                    "as a netlist's diode naming no .model card; define it with its parameters, "
                    f"add_diode({name!r}, {anode!r}, {cathode!r}, vf=.., ron=.., model={model!r}) "
                    "(vf=0, ron=0: the ideal diode), or omit model for a model of the diode's own"
                )
        if known is not None and vf is None and ron is None:
            m = known
        else:
            # parameters given for a known model: add() refuses them if they differ
            vf0, ron0 = (0.0, 0.0) if known is None else (known.vf, known.ron)
            m = DiodeModel(
                model,
                vf=vf0 if vf is None else cast(float, vf),
                ron=ron0 if ron is None else cast(float, ron),
            )
        return self.add(Diode(name, anode, cathode, m))  # type: ignore[return-value]

    def set_value(self, name: str, value: float | str) -> None:
        """Change a resistor's resistance or a source's value: a number, or a
        SPICE value read as a netlist's (``"1k"``, ``"2.2meg"``, ``"5V"``).

        Parameters
        ----------
        name : str
            The element's name (case-insensitively).
        value : float or str
            The new resistance (ohm), voltage (V) or current (A).

        Raises
        ------
        ProblemError
            Naming the element (not its netlist line: the value is the
            caller's), for an unknown name, a diode, or a value the element
            refuses.
        """
        old = self[name]
        if isinstance(old, Diode):
            raise ProblemError(f"{name}: a diode has no single value; rebuild it with add_diode")
        # the element, its nodes and line included, is still the one its line declared
        new = dataclasses.replace(old, value=old.read_value(value))
        self._elements[self._elements.index(old)] = new
        self._names[fold(name)] = new
        self._invalidate()

    def __getstate__(self) -> dict[str, Any]:
        # the factor of the leaky check (a SuperLU) cannot be pickled or
        # copied; it is a cache, rebuilt when next needed
        state = dict(self.__dict__)
        state["_leaky"] = None
        return state

    def _invalidate(self) -> None:
        # the formulation, its LCP and the estimate's factorisation follow the elements
        self._mna, self._lcp, self._leaky = None, None, None

    # ------------------------------------------------------------------ queries
    def __getitem__(self, name: str) -> Element | Diode:
        try:
            return self._names[fold(name)]
        except (KeyError, AttributeError):
            raise ProblemError(f"{name!r}: no element of that name in the circuit") from None

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and fold(name) in self._names

    @property
    def elements(self) -> tuple[Element | Diode, ...]:
        return tuple(self._elements)

    @property
    def diodes(self) -> tuple[Diode, ...]:
        return tuple(e for e in self._elements if isinstance(e, Diode))

    @property
    def nodes(self) -> tuple[str, ...]:
        """Non-ground node names in order of first appearance."""
        return self.mna.nodes

    @property
    def n_zones(self) -> int:
        return len(self.diodes)

    @property
    def mna(self) -> MNA:
        """The assembled formulation (cached; rebuilt after a change)."""
        if self._mna is None:
            if not self._elements:
                raise ProblemError("circuit: it has no elements; add some or check the netlist")
            first: dict[str, tuple[int | None, str]] = {}
            for e in self._elements:
                for node in e.nodes:
                    first.setdefault(node_key(node), (e.line, e.name))
            check_topology(self._elements, first)
            self._mna = build_mna(self._elements)
        return self._mna

    def __repr__(self) -> str:
        kinds = {"R": 0, "V": 0, "I": 0, "D": 0}
        for e in self._elements:
            kinds[e.letter] += 1
        parts = ", ".join(f"{v} {k}" for k, v in kinds.items() if v)
        return f"Circuit({self.title!r}: {parts or 'empty'})"

    # ------------------------------------------------------------------ BinarySystem
    def _build_lcp(self) -> LCP:
        if self._lcp is None:
            mna = self.mna
            # small circuits are faster dense (the engine takes dense blocks anyway)
            M = mna.M.toarray() if mna.n <= DENSE_MAX else mna.M
            self._lcp = LCP(
                M, mna.q, free=np.arange(mna.n_free), symmetric=True, name=self.title or "circuit"
            )
        return self._lcp

    def _interpret(
        self,
        solution: Solution,
        overrides: dict[str, float] | None = None,
        q: np.ndarray | None = None,
    ) -> OperatingPoint:
        # a sweep step's sources are in its own q (and overrides), not the circuit's
        mna = self.mna
        if q is None:
            q = mna.q
        # z solves M z = -q, so a zero q (a 0 V source) gives -0.0: a signed
        # zero is no voltage or current of the circuit, so none is reported
        z = solution.z + 0.0
        N, m = mna.n_nodes, len(mna.voltage_sources)
        v = dict(zip((fold(n) for n in mna.nodes), z[:N].tolist(), strict=True))
        voltages = NameMap({"0": 0.0})
        for node, x in zip(mna.nodes, z[:N].tolist(), strict=True):
            voltages[node] = x

        def pot(node: str) -> float:
            return 0.0 if is_ground(node) else v[fold(node)]

        j = dict(zip((s.name for s in mna.voltage_sources), z[N : N + m].tolist(), strict=True))
        i = dict(zip((d.name for d in mna.diodes), z[N + m :].tolist(), strict=True))
        active = dict(
            zip((d.name for d in mna.diodes), solution.active[N + m :].tolist(), strict=True)
        )
        currents, states = NameMap(), NameMap()
        for e in self._elements:
            if isinstance(e, Resistor):
                currents[e.name] = (pot(e.n1) - pot(e.n2)) / e.resistance
            elif isinstance(e, VoltageSource):
                currents[e.name] = j[e.name]
            elif isinstance(e, CurrentSource):
                currents[e.name] = value_of(e, overrides) + 0.0
            else:
                currents[e.name] = i[e.name]
        # a diode in the active branch that carries no current sits at its
        # threshold, where both branches hold; it is reported as not conducting.
        # "No current" is judged on the circuit's own current scale, floored at
        # what its voltage scale drives through its largest resistor, so that
        # rounding noise in a circuit where nothing flows is not mistaken for a
        # scale; nor is a current the rounding of the KCL rows can put through it
        i_scale = max((abs(x) for x in currents.values()), default=0.0)
        if mna.resistors:
            v_scale = max(np.abs(q).max(initial=0.0), np.abs(z[:N]).max(initial=0.0))
            i_scale = max(i_scale, v_scale / max(r.resistance for r in mna.resistors))
        floor = solution.certificate.tol * i_scale
        above = [k for k, d in enumerate(mna.diodes) if active[d.name] and i[d.name] > floor]
        hidden = self._hidden_current(solution.active, z, q, above)
        on = {mna.diodes[k].name for k in above if i[mna.diodes[k].name] > hidden[k]}
        for d in mna.diodes:
            states[d.name] = "on" if d.name in on else "off"
        return OperatingPoint(voltages, currents, states, solution)

    def _hidden_current(
        self, basic: np.ndarray, z: np.ndarray, q: np.ndarray, diodes: list[int]
    ) -> dict[int, float]:
        """The most current that the rounding of the KCL rows at ``z`` can
        put through each of ``diodes`` (positions in ``mna.diodes``), with
        the branches of ``basic`` (the solution's active rows).

        A row's ``k`` terms (``M_kj z_j`` and the injection ``q_k``) of total
        size ``s`` sum to within ``gamma_k s``, ``gamma_k = k eps / (1 - k
        eps)`` (Higham's bound), so ``z`` is exact for the circuit with a
        current ``rho_k`` (that rounding plus the row's own residual)
        injected at each node ``k``. Diode ``d`` carries the fraction
        ``T_dk`` of an injection at node ``k`` (a row of the inverse of the
        active block, which is symmetric), hence up to ``sum_k |T_dk|
        rho_k`` of them. In a network of positive resistors no branch carries
        more than the current injected, ``|T_dk| <= 1``, so ``sum_k rho_k``
        bounds them all: it is taken where the diode's current exceeds it
        already, and where the active block is singular. Large conductances
        lift these currents far above the circuit's own: at a microohm
        resistor terms of kiloamperes cancel; a stiff source beside it takes
        their rounding, a high-impedance rest of the circuit passes it on.
        """
        mna = self.mna
        N, F = mna.n_nodes, mna.n_free
        rows = mna.M[:N]
        k = np.diff(rows.indptr) + (q[:N] != 0)
        gamma = k * _EPS / (1.0 - k * _EPS)
        # in units of a power of two near the largest value (exact): near the
        # top of the float range |M||z| overflowed, and every diode's current
        # was within an infinite rounding, hence reported off (a bridge
        # rectifier at 1e308 V, its conducting diodes carrying 1e305 A)
        unit = np.ldexp(1.0, int(np.frexp(max(np.abs(z).max(initial=0.0), 1e-300))[1]) - 1)
        z, q = z / unit, q / unit
        rho = np.abs(rows @ z + q[:N]) + gamma * (abs(rows) @ np.abs(z) + np.abs(q[:N]))
        hidden = dict.fromkeys(diodes, float(rho.sum()))
        check = [d for d in diodes if z[F + d] <= hidden[d]]
        B = np.flatnonzero(basic)
        try:
            lu = spla.splu(sp.csc_matrix(mna.M[B][:, B])) if check else None
        except RuntimeError:  # singular: only the bound of every branch holds
            lu = None
        if lu is not None:
            at = dict(zip(B.tolist(), range(B.size), strict=True))
            rhs = np.zeros((B.size, len(check)))
            rhs[[at[F + d] for d in check], np.arange(len(check))] = 1.0
            # the node rows are equality rows, basic in every solution
            T = lu.solve(rhs)[[at[n] for n in range(N)]]
            hidden.update(zip(check, (np.abs(T).T @ rho).tolist(), strict=True))
        with np.errstate(over="ignore"):  # beyond the float range: infinite, as it is
            return {d: h * unit for d, h in hidden.items()}

    # ------------------------------------------------------------------ analyses
    def initial_estimate(self, q: np.ndarray | None = None) -> np.ndarray:
        r"""A first estimate of the diodes that conduct (a boolean mask over
        the MLCP's rows, for ``binlin.solve(..., init=...)``).

        The linear part is solved with every diode replaced by a weak
        conductance ``g`` (``1e-3`` of the smallest resistor conductance) in
        place of its off branch; the diodes then forward-biased beyond
        ``VF`` are guessed on, most forward-biased first, skipping any that
        would close a loop of zero-resistance branches, and the least
        reverse-biased diodes are added where a node would otherwise float
        (:func:`~binlin.circuits.mna.nonsingular_choice`), so the first
        active block is non-singular. The conductance only shapes the guess
        (it decides the potential of nodes that float when the diodes are
        off); the answer is the exact MLCP's, verified. Unlike the engine's
        default rule this works when the linear part alone is singular (a
        floating bridge load).

        Parameters
        ----------
        q : array_like, optional
            The MLCP's right-hand side, one value per row; default the
            circuit's own (``to_lcp().q``; a sweep passes each step's).

        Raises
        ------
        ProblemError
            If ``q`` is not a finite vector of the MLCP's size.
        """
        mna = self.mna
        if q is None:
            q = mna.q
        else:
            q = real_array(q, "q", f"a vector of the MLCP's {mna.n} right-hand sides")
            if q.shape != (mna.n,) or not np.all(np.isfinite(q)):
                raise ProblemError(
                    f"q: expected {mna.n} finite values (one per row of the circuit's MLCP, "
                    f"as to_lcp().q), got shape {q.shape}"
                )
        N, F = mna.n_nodes, mna.n_free
        mask = np.zeros(mna.n, dtype=bool)
        mask[:F] = True
        if not mna.diodes:
            return mask
        if self._leaky is None:
            cond = [1.0 / r.resistance for r in mna.resistors]
            g = 1e-3 * min(cond) if cond else 1.0
            A_D = mna.incidence(mna.diodes)
            leak = sp.block_diag((g * (A_D @ A_D.T), sp.csr_matrix((F - N, F - N))))
            try:
                lu = spla.splu(sp.csc_matrix(mna.M[:F, :F] - leak))
            except RuntimeError:  # exactly singular: leave the choice to the engine's default
                lu = None
            self._leaky = (lu, A_D)
        lu, A_D = self._leaky
        if lu is None:
            return mask
        x = lu.solve(-q[:F])
        margin = q[F:] - A_D.T @ x[:N]
        mask[F:] = nonsingular_choice(self._elements, mna.diodes, margin)
        return mask

    def operating_point(
        self,
        method: str = "auto",
        init: Any = None,
        tol: float | None = None,
        throw: bool = True,
        **options: Any,
    ) -> OperatingPoint:
        """The DC operating point.

        Parameters
        ----------
        method : str
            Passed to :func:`binlin.solve` (default ``"auto"``).
        init : optional
            A first branch choice: an :class:`OperatingPoint` or
            :class:`~binlin.Solution` of this circuit (warm start), or a row
            mask; default :meth:`initial_estimate`.
        tol : float, optional
            Relative tolerance of the certificate (default ``1e-9``).
        throw : bool
            Raise :class:`~binlin.SolveError` if no verified solution is
            found (default); with ``False`` the unverified point is returned
            (check ``op.success``).
        **options
            Further options of :func:`binlin.solve` (``max_iter``,
            ``policy``, ``max_stall``).

        Raises
        ------
        ParameterError
            For a ``problem`` option (the problem is the circuit's own
            MLCP), or a ``throw`` that is not a bool.
        SolveError
            If no verified operating point is found and ``throw`` is true.
            Only a proof makes the message say that the circuit has no DC
            solution: a Farkas certificate, whose multipliers are read back
            to the elements and nodes whose laws contradict each other
            (``V1 forces 1 V across D1 ...``), or a search of every
            combination of diode states. An end of Lemke's method on rays
            without one is reported as no conclusion.
        """
        throw = bool(check_flag(throw, "throw"))
        if "problem" in options:
            raise ParameterError(
                "problem: operating_point solves the circuit's own MLCP (to_lcp()); "
                "solve another problem with binlin.solve"
            )
        problem = self.to_lcp()
        return self._solve_point(
            problem, init, method, tol, throw, "operating_point", options=options
        )

    def _solve_point(
        self,
        problem: LCP,
        init: Any,
        method: str,
        tol: float | None,
        throw: bool,
        what: str,
        overrides: dict[str, float] | None = None,
        options: dict[str, Any] | None = None,
        solver: Any = None,
    ) -> OperatingPoint:
        """Solve ``problem`` (this circuit's, or one with another ``q``) from
        ``init``, by :func:`binlin.solve` or by ``solver(problem, init)``
        (a sweep's warm kernel), and interpret the solution."""
        if isinstance(init, OperatingPoint):
            init = init.solution
        if init is None:
            init = self.initial_estimate(problem.q)
        if solver is None:
            sol = _solve(problem, method=method, init=init, tol=tol, **(options or {}))
        else:
            sol = solver(problem, init)
        if throw and not sol.success:
            raise SolveError(self._failure(sol, what, overrides), solution=sol)
        return self._interpret(sol, overrides, problem.q)

    def _failure(self, sol: Solution, what: str, overrides: dict[str, float] | None) -> str:
        """The message of a failed solve: only a proof says that there is no
        DC solution, and a Farkas certificate is read back to the elements
        whose laws contradict each other."""
        head = f"{what}: no verified operating point for circuit {self.title or '(untitled)'}"
        proof = sol.infeasibility
        if sol.status is Status.INFEASIBLE and proof is not None:
            return (
                f"{head}: the circuit has no DC solution: "
                f"{explain_infeasibility(self.mna, proof.y, proof.tol, overrides)} (a Farkas "
                "certificate proves it: solution.infeasibility, one multiplier per MLCP row)"
            )
        if sol.status is Status.INFEASIBLE and sol.exhausted:
            return (
                f"{head}: the circuit has no DC solution: each of its {sol.exhausted} "
                "combinations of diode states was tried and none is consistent "
                "(solution.exhausted)"
            )
        if sol.status is Status.RAY_TERMINATION:
            return (
                f"{head}: no conclusion was reached: Lemke's method ended on rays without a "
                "proof that there is no solution (no Farkas certificate), so the circuit may "
                "still have one; try method='auto' if another method was used, another start "
                "(init= of operating_point, warm_start= of dc_sweep) or a larger max_iter"
            )
        return f"{head}: {sol.status.value}: {sol.message}"

    def solve(self, **options: Any) -> OperatingPoint:
        """:meth:`operating_point` without raising (the BinarySystem API)."""
        options.setdefault("throw", False)
        return self.operating_point(**options)

    def dc_sweep(
        self,
        source: str,
        values: Any,
        *,
        method: str = "auto",
        tol: float | None = None,
        warm_start: bool = True,
        progress: bool | None = None,
        throw: bool = True,
        **options: Any,
    ) -> DCSweep:
        """Operating points as ``source`` takes each of ``values``, each step
        warm-started from the previous one's diode states (see
        :func:`binlin.circuits.sweep.dc_sweep`).

        Parameters
        ----------
        source : str
            Name of a voltage or current source.
        values : array_like, 1-D
            The source values (volts or amperes), in sweep order: numbers or
            netlist text (``"2m"``), each read as :meth:`Circuit.set_value` reads
            the source's value.
        method : str
            Passed to :func:`binlin.solve`; with ``"auto"`` (default) the
            steps share one factor kernel (:class:`binlin.Sweep`).
        tol : float, optional
            Relative tolerance of each step's certificate (default ``1e-9``).
        warm_start : bool
            Start each step from the previous step's diode states (default);
            ``False`` starts every step from :meth:`initial_estimate`.
        progress : bool, optional
            Show a progress bar on stderr. Default: when stderr is a terminal
            and the sweep has at least 100 steps.
        throw : bool
            Raise :class:`~binlin.SolveError` naming the step if one is not
            verified (default). With ``False`` the sweep goes on and keeps
            the step's own point (status and solution) in ``points``, but
            not as a point of the curves: its voltages and currents are NaN
            and its diode states ``"unverified"`` (see
            :class:`~binlin.circuits.DCSweep`).
        **options
            Further options of :func:`binlin.solve` (``max_iter``,
            ``policy``, ``max_stall``); not ``init`` or ``problem``, which the
            sweep sets at each step.

        Returns
        -------
        DCSweep

        Raises
        ------
        ProblemError
            For a ``source`` that is not a voltage or current source of this
            circuit.
        ParameterError
            For ``values`` that are not a non-empty 1-D sequence of values
            the source takes (``values[k]: ...`` names the first that is
            not), a ``method`` that is not one of :data:`binlin.METHODS`, a
            flag that is not a bool (``progress`` may be None), ``init`` or
            ``problem``, or an option :func:`binlin.solve` does not take.
        SolveError
            If a step has no verified operating point and ``throw`` is true.
        """
        from .sweep import dc_sweep

        return dc_sweep(
            self,
            source,
            values,
            method=method,
            tol=tol,
            warm_start=warm_start,
            progress=progress,
            throw=throw,
            **options,
        )

    # ------------------------------------------------------------------ output
    def to_netlist(self) -> str:
        """The circuit as a SPICE netlist: a comment line (SPICE's title
        line), a ``.title`` card, the cards, the models and ``.end``.

        :meth:`from_netlist` reads it back to an equal circuit, title
        included, with any ``title`` rule: the ``.title`` card holds the
        title verbatim, whatever it reads like, and replaces whatever the
        first line was taken for.
        """
        lines = ["* binlin circuit", f".title {self.title}".rstrip()]
        models: dict[str, DiodeModel] = {}
        for e in self._elements:
            if isinstance(e, Diode):
                model = models.setdefault(fold(e.model.name), e.model)
                lines.append(f"{e.name} {e.n1} {e.n2} {model.name}")
            else:
                lines.append(f"{e.name} {e.n1} {e.n2} {e.value!r}")
        for m in models.values():
            lines.append(f".model {m.name} D(VF={m.vf!r} RON={m.ron!r})")
        lines.append(".end")
        return "\n".join(lines) + "\n"
