"""The SPICE-subset netlist parser: every card, suffixes, comments,
continuation lines, titles, and errors that name the line."""

from __future__ import annotations

import math
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from binlin import ParameterError, ProblemError
from binlin.circuits import (
    Circuit,
    CurrentSource,
    Diode,
    DiodeModel,
    NameMap,
    Resistor,
    VoltageSource,
    parse_value,
)
from binlin.circuits.netlist import SCALE_SUFFIXES


@pytest.mark.parametrize(
    ("token", "value"),
    [
        ("1000", 1000.0),
        ("1e3", 1e3),
        ("1E-3", 1e-3),
        (".5", 0.5),
        ("-2.5", -2.5),
        ("+4", 4.0),
        ("1k", 1e3),
        ("1K", 1e3),
        ("2.2meg", 2.2e6),
        ("2.2MEG", 2.2e6),
        ("3m", 3e-3),
        ("3M", 3e-3),  # SPICE: M is milli, MEG is mega
        ("4u", 4e-6),
        ("4µ", 4e-6),
        ("5n", 5e-9),
        ("6p", 6e-12),
        ("7f", 7e-15),
        ("1g", 1e9),
        ("1T", 1e12),
        ("2mil", 2 * 25.4e-6),
        ("1kOhm", 1e3),
        ("10Ohm", 10.0),
        ("5V", 5.0),
        ("2mA", 2e-3),
        ("1Mohm", 1e-3),  # the classic SPICE trap, kept as SPICE reads it
        ("1.5e-3k", 1.5),
        ("3a", 3.0),  # ngspice-39 has no atto suffix: trailing letters are ignored
    ],
)
def test_parse_value(token: str, value: float) -> None:
    assert parse_value(token) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("token", ["abc", "k1", "1..2", "", "1e", "--1", "1.2.3"])
def test_parse_value_rejects(token: str) -> None:
    # "1e" reads as 1 followed by a unit letter in SPICE; we accept that, so skip it
    if token == "1e":
        assert parse_value(token) == 1.0
        return
    with pytest.raises(ProblemError, match="cannot read"):
        parse_value(token)


@given(
    # normal floats: a subnormal's repr (5e-324) is a decimal far from its
    # value (4.94e-324), and the suffix scales the decimal exactly
    st.floats(min_value=-1e6, max_value=1e6, allow_nan=False).filter(lambda x: abs(x) >= 1e-300),
    st.sampled_from(sorted(SCALE_SUFFIXES)),
    st.sampled_from(["", "V", "A", "Ohm", "s"]),
)
def test_parse_value_property(x: float, suffix: str, unit: str) -> None:
    # the unit must not itself start a different suffix reading: "meg"+"A" is fine
    assert math.isclose(
        parse_value(f"{x!r}{suffix}{unit}"), x * SCALE_SUFFIXES[suffix], rel_tol=1e-15
    )


FULL = """Test circuit: every card
* a comment line
V1 in 0 DC 5          ; inline comment
VB b 0 2V
I1 0 b 1mA $ ngspice-style inline comment
R1 in a 1kOhm
R2 a
+ b
+ 2.2k
D1 a out DMOD
D2 out 0 dideal
RL out 0 10k
.model DMOD D(VF=0.7 RON=0.05)
.MODEL DIDEAL d
.op
.end
garbage after the end card is ignored
"""


def test_every_element() -> None:
    c = Circuit.from_netlist(FULL)
    assert c.title == "Test circuit: every card"
    assert [e.name for e in c.elements] == ["V1", "VB", "I1", "R1", "R2", "D1", "D2", "RL"]
    v1, vb, i1, r1, r2, d1, d2, rl = c.elements
    assert (
        isinstance(v1, VoltageSource)
        and v1.voltage == 5.0
        and v1.nodes == ("in", "0")
        and v1.line == 3
    )
    assert isinstance(vb, VoltageSource) and vb.voltage == 2.0
    assert isinstance(i1, CurrentSource) and i1.current == pytest.approx(1e-3) and i1.line == 5
    assert isinstance(r1, Resistor) and r1.resistance == 1e3
    assert (
        isinstance(r2, Resistor)
        and r2.nodes == ("a", "b")
        and r2.resistance == pytest.approx(2200)
        and r2.line == 7
    )
    assert (
        isinstance(d1, Diode)
        and (d1.vf, d1.ron) == (0.7, 0.05)
        and d1.anode == "a"
        and d1.cathode == "out"
    )
    assert isinstance(d2, Diode) and (d2.vf, d2.ron) == (0.0, 0.0)
    assert rl.resistance == 1e4
    assert set(c.nodes) == {"in", "b", "a", "out"}
    assert c.n_zones == 2


def test_model_syntax_variants() -> None:
    for model in (
        ".model DM D(VF=0.6 RON=2)",
        ".model DM D (VF = 0.6, RON = 2)",
        ".model dm d vf=0.6 ron=2",
        ".MODEL DM D(\n+ VF=0.6\n+ RON=2)",
    ):
        c = Circuit.from_netlist(f"V1 a 0 1\nD1 a 0 DM\n{model}\n", title=False)
        assert (c["D1"].vf, c["D1"].ron) == (0.6, 2.0)


def test_model_after_use_and_case() -> None:
    c = Circuit.from_netlist(
        "v1 A 0 dc 1\nr1 a B 1K\nd1 b 0 Dm\n.Model dM D(vf=0.1)\n.END\n", title=False
    )
    assert c.nodes == ("A", "B")  # first spelling kept; 'a' and 'A' are one node
    op = c.operating_point()
    assert op.voltages["a"] == op.voltages["A"] == pytest.approx(1.0)
    assert op.currents["R1"] == op.currents["r1"]


def test_ground_alias_and_title_rules() -> None:
    body = "V1 a gnd 3\nR1 a GND 1k\n"
    c = Circuit.from_netlist(body)
    assert c.title == "" and c.nodes == ("a",)
    op = c.operating_point()
    assert op.voltages["0"] == 0.0 and op.voltages["gnd"] == 0.0
    assert op.currents["V1"] == pytest.approx(-3e-3)
    # a plain-words first line is the title (SPICE), an element card is not
    assert Circuit.from_netlist("Divider\n" + body).title == "Divider"
    assert Circuit.from_netlist("* comment first\n" + body).title == ""
    # title=True forces SPICE's rule: the first line is the title even if it is a card
    forced = Circuit.from_netlist("V9 x 0 1\n" + body, title=True)
    assert forced.title == "V9 x 0 1" and "V9" not in forced
    with pytest.raises(ProblemError, match="line 1"):
        Circuit.from_netlist("Divider\n" + body, title=False)


def test_control_block_and_ignored_cards() -> None:
    text = (
        "t\nV1 a 0 1\nR1 a 0 1\n.options reltol=1e-6\n"
        ".control\nop\nprint all\n.endc\n.dc V1 0 1 0.1\n.end\n"
    )
    c = Circuit.from_netlist(text)
    assert len(c.elements) == 2


@pytest.mark.parametrize(
    "tail",
    [",,,", "()", "= =", "junk words (((", "+ more", "R1 a 0", "Q1 a b c", ".control", ".tran 1n"],
)
def test_text_after_end_is_ignored_unread(tail: str) -> None:
    # the docs: anything after .end is ignored, punctuation-only lines included
    c = Circuit.from_netlist(f"t\nV1 a 0 5\nR1 a 0 1k\n.end\n{tail}\n")
    assert [e.name for e in c.elements] == ["V1", "R1"]


def test_control_block_lines_are_skipped_unread() -> None:
    # a front end's commands (punctuation, continuations after .endc) are no cards
    text = "t\nV1 a 0 5\n.control\n()\n+ ,,,\n.endc\n+ (x)\nR1 a 0 1k\n"
    assert [e.name for e in Circuit.from_netlist(text).elements] == ["V1", "R1"]
    with pytest.raises(ProblemError, match=r"line 3: '\(\)' is not a card"):
        Circuit.from_netlist("t\nV1 a 0 5\n()\nR1 a 0 1k\n.end\n")
    with pytest.raises(ProblemError, match="not closed by .endc"):
        Circuit.from_netlist("t\nV1 a 0 5\n.control\nop\n.end\n")


@pytest.mark.parametrize(
    "grounds", [("gnd", "GND"), ("0", "gnd"), ("Gnd", "0", "GND"), ("GND", "gND")]
)
def test_ground_is_listed_once_however_written(grounds: tuple[str, ...]) -> None:
    cards = [f"R{k} a {g} 1k" for k, g in enumerate(grounds, start=1)]
    text = "t\nV1 a {} 5\n{}\nR9 a b 1k\nR8 b {} 1k\n".format(
        grounds[0], "\n".join(cards), grounds[-1]
    )
    op = Circuit.from_netlist(text).operating_point()
    assert list(op.voltages) == ["0", "a", "b"]
    assert all(op.voltages[g] == 0.0 for g in (*grounds, "0", "gnd", "GND"))
    sweep = Circuit.from_netlist(text).dc_sweep("V1", [1.0, 2.0])
    assert list(sweep.voltages) == ["0", "a", "b"]


def test_name_map_stores_each_name_once() -> None:
    m = NameMap({"OUT": 1.0, "out": 2.0, "gnd": 0.0, "0": 0.5})
    assert dict(m) == {"OUT": 2.0, "gnd": 0.5}
    m["Out"] = 3.0
    assert m.setdefault("oUT", 9.0) == 3.0 and m.setdefault("in", 4.0) == 4.0
    m.update({"GND": 1.5}, IN=5.0)
    assert dict(m) == {"OUT": 3.0, "gnd": 1.5, "in": 5.0}
    assert m["0"] == m["Gnd"] == 1.5 and "ß" not in NameMap({"ss": 1})


def test_python_build_equals_netlist() -> None:
    c = Circuit("clamp")
    c.add_voltage_source("V1", "in", "0", 5.0)
    c.add_resistor("R1", "in", "c", 1e3)
    c.add_resistor("R2", "c", "0", 2e3)
    c.add_diode("D1", "c", "clamp")
    c.add_voltage_source("V2", "clamp", "0", 2.0)
    d = Circuit.from_netlist(c.to_netlist())
    assert d.title == "clamp"
    a, b = c.operating_point(), d.operating_point()
    assert a.voltages == b.voltages and a.currents == b.currents
    assert (c.to_lcp().operator.to_dense() == d.to_lcp().operator.to_dense()).all()


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("V1 a 0 1\nR1 a 0 1k\nC1 a 0 1u\n", 3, "unknown element letter 'C'"),
        ("V1 a 0 1\nQ1 a b c NPN\n", 2, "unknown element letter 'Q'"),
        ("V1 a 0 1\nR1 a\n", 2, "missing second node"),
        ("V1 a 0 1\nR1\n", 2, "missing nodes"),
        ("V1 a 0 1\nR1 a 0\n", 2, "missing value"),
        ("V1 a 0\nR1 a 0 1\n", 1, "missing value"),
        ("V1 a 0 DC\nR1 a 0 1\n", 1, "missing value"),
        ("I1 a 0\nR1 a 0 1\n", 1, "missing value"),
        ("V1 a 0 1\nR1 a 0 1k 2k\n", 2, "unexpected '2k'"),
        ("V1 a 0 1\nR1 a 0 x1\n", 2, "cannot read resistance 'x1'"),
        ("V1 a 0 1\nR1 a 0 0\n", 2, "resistance must be > 0"),
        ("V1 a 0 1\nR1 a 0 -5\n", 2, "resistance must be > 0"),
        ("V1 a 0 SIN(0 1 1k)\nR1 a 0 1\n", 1, "only DC sources"),
        ("V1 a 0 1\nD1 a 0\n", 2, "missing model name"),
        ("V1 a 0 1\nD1 a 0 NOPE\n", 2, "no .model named 'NOPE'"),
        ("V1 a 0 1\nD1 a 0 DM\n.model DM D(IS=1e-14)\n", 3, "unknown diode model parameter 'IS'"),
        ("V1 a 0 1\nD1 a 0 DM\n.model DM NPN\n", 3, "model type 'NPN' is not supported"),
        ("V1 a 0 1\nD1 a 0 DM\n.model DM D(RON=-1)\n", 3, "RON must be >= 0"),
        ("V1 a 0 1\nD1 a 0 DM\n.model DM D(VF)\n", 3, "expected PARAM=value"),
        ("V1 a 0 1\nD1 a 0 DM\n.model DM D(VF=1 VF=2)\n", 3, "given twice"),
        ("V1 a 0 1\n.model DM D\n.model dm D\nD1 a 0 DM\n", 3, "duplicate model name"),
        ("V1 a 0 1\nR1 a 0 1k\nr1 a 0 2k\n", 3, "duplicate name: R1 is already declared on line 2"),
        ("V1 a 0 1\nR1 a 0 1k\n.tran 1n 1u\n", 3, "not supported"),
        ("V1 a 0 1\nR1 a 0 1k\n.frobnicate\n", 3, "unknown control card"),
        ("+ R1 a 0 1k\nV1 a 0 1\n", 1, "continuation"),
        ("V1 a 0 1\n( )\nR1 a 0 1k\n", 2, "is not a card"),
    ],
)
def test_errors_name_the_line(text: str, line: int, message: str) -> None:
    with pytest.raises(ProblemError) as info:
        Circuit.from_netlist(text, title=False)
    assert f"line {line}" in str(info.value)
    assert message in str(info.value)


def test_a_first_line_of_punctuation_is_a_title() -> None:
    c = Circuit.from_netlist("( )\nV1 a 0 1\nR1 a 0 1k\n")
    assert c.title == "( )" and len(c.elements) == 2


def test_continuation_error_reports_first_line() -> None:
    with pytest.raises(ProblemError, match="line 2 .*unexpected"):
        Circuit.from_netlist("V1 a 0 1\nR1 a 0\n+ 1k\n+ 3k\n", title=False)


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("V1 a 0 1\nV2 a 0 2\nR1 a 0 1k\n", 2, "loop of voltage sources (V1, V2)"),
        ("V1 a 0 1\nV2 b a 1\nR1 b 0 1k\nV3 b 0 2\n", 4, "loop of voltage sources (V1, V2, V3)"),
        ("V1 a a 1\nR1 a 0 1k\n", 1, "loop of voltage sources (V1)"),
        ("V1 a 0 1\nR1 a 0 1k\nI1 0 x 1m\n", 3, "node 'x' has no DC path to ground"),
        ("V1 a 0 1\nR1 a 0 1k\nR2 x y 1k\n", 3, "node 'x' has no DC path to ground"),
        ("V1 a b 1\nR1 a b 1k\n", 1, "node 'a' has no DC path to ground"),
    ],
)
def test_topology_errors_name_the_line(text: str, line: int, message: str) -> None:
    c = Circuit.from_netlist(text, title=False)  # parsing is fine: the formulation rejects it
    with pytest.raises(ProblemError) as info:
        c.operating_point()
    assert f"line {line}" in str(info.value) and message in str(info.value)


def test_bad_input_types() -> None:
    with pytest.raises(ProblemError, match="text"):
        Circuit.from_netlist(b"V1 a 0 1")  # type: ignore[arg-type]
    with pytest.raises(ProblemError, match="no elements"):
        Circuit.from_netlist("* only a comment\n").operating_point()
    c = Circuit()
    with pytest.raises(ProblemError, match="must start with 'R'"):
        c.add(Resistor("X1", "a", "0", 1.0))
    with pytest.raises(ProblemError, match="finite"):
        c.add_voltage_source("V1", "a", "0", float("nan"))
    with pytest.raises(ProblemError, match="a node name must be"):
        c.add_resistor("R1", "a b", "0", 1.0)
    with pytest.raises(ProblemError, match="no element"):
        c["R7"]
    c.add_diode("D1", "a", "0", vf=0.7, model="DM")
    with pytest.raises(ProblemError, match="already used by D1"):
        c.add_diode("D2", "a", "0", vf=0.3, model="DM")


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), ideal=st.booleans())
def test_to_netlist_round_trip(seed: int, ideal: bool) -> None:
    from binlin.circuits import library as lib

    c = lib.random_network(seed, n_nodes=9, n_diodes=5, ideal=ideal)
    d = Circuit.from_netlist(c.to_netlist())
    assert [(e.name, e.nodes) for e in d.elements] == [(e.name, e.nodes) for e in c.elements]
    a, b = c.to_lcp(), d.to_lcp()
    assert (a.operator.to_dense() == b.operator.to_dense()).all() and (a.q == b.q).all()


@pytest.mark.parametrize("token", [5, None, 2.5])
def test_parse_value_refuses_what_is_not_text(token):
    with pytest.raises(
        ProblemError, match="token: parse_value reads a SPICE number written as text"
    ):
        parse_value(token)


def test_add_refuses_a_model_name_that_differs_only_by_case() -> None:
    # a netlist's model names are case-insensitive: the two would merge
    c = Circuit()
    c.add(Diode("D1", "a", "0", DiodeModel("M", 0.3)))
    with pytest.raises(ProblemError, match="D2: model 'm' is already used by D1"):
        c.add(Diode("D2", "a", "0", DiodeModel("m", 0.1)))
    assert "D2" not in c
    c.add(Diode("D3", "a", "0", DiodeModel("m", 0.3)))  # the same model: fine
    d = Circuit.from_netlist(c.to_netlist())
    assert [(x.name, x.vf, x.ron) for x in d.diodes] == [("D1", 0.3, 0.0), ("D3", 0.3, 0.0)]


def _divider(title: str) -> Circuit:
    c = Circuit(title)
    c.add_voltage_source("V1", "a", "0", 5.0)
    c.add_resistor("R1", "a", "b", 1e3)
    c.add_diode("D1", "b", "0", vf=0.7)
    return c


@pytest.mark.parametrize(
    "title",
    ["", "plain", "V2 b 0 1", "R1 stage", "* star", ".op title", "+ more", "a ; b $ c", "( )"],
)
@pytest.mark.parametrize("rule", [None, True, False])
def test_to_netlist_round_trips_the_title(title: str, rule: bool | None) -> None:
    c = _divider(title)
    d = Circuit.from_netlist(c.to_netlist(), title=rule)
    assert d.title == title
    assert [(e.name, e.nodes) for e in d.elements] == [(e.name, e.nodes) for e in c.elements]


def test_title_is_one_line_without_surrounding_whitespace() -> None:
    assert _divider("  padded\t").title == "padded"
    for title in ["line1\nR9 a 0 1", "a\r", "a\x0bb", "a\u2028b"]:
        with pytest.raises(ParameterError, match="title: must be a single line"):
            Circuit(title)
    c = _divider("ok")
    with pytest.raises(ParameterError, match="title"):
        c.title = "two\nlines"
    assert c.title == "ok"


def test_a_title_card_is_read_verbatim() -> None:
    c = Circuit.from_netlist("V1 a 0 1\n.TITLE  stage 1 ; gain $ 2  \nR1 a 0 1k\n")
    assert c.title == "stage 1 ; gain $ 2" and len(c.elements) == 2


@pytest.mark.parametrize("title", ["no", 1, 0, "True"])
def test_from_netlist_title_must_be_a_bool_or_none(title) -> None:
    with pytest.raises(ParameterError, match="title: expected True"):
        Circuit.from_netlist("V1 a 0 1\nR1 a 0 1k\n", title=title)


@pytest.mark.parametrize("node", ["a b", "a\tb", "a;b", "$a", "b(1)", "a,b", "a=b", "=", ""])
def test_node_names_a_netlist_cannot_hold_are_refused(node: str) -> None:
    c = Circuit()
    with pytest.raises(
        ProblemError,
        match=rf"R1: n1 \(the first node\): a node name must be .*got {re.escape(repr(node))}",
    ):
        c.add_resistor("R1", node, "0", 1.0)
    with pytest.raises(ProblemError, match=r"D1: n2 \(the cathode\): a node name must be"):
        c.add_diode("D1", "0", node)


@pytest.mark.parametrize("name", ["R 1", "R1;x", "R(1)", "R1,", "R1=2", "R1\n"])
def test_element_names_a_netlist_cannot_hold_are_refused(name: str) -> None:
    with pytest.raises(
        ProblemError, match=f"an element name must be .*got {re.escape(repr(name))}"
    ):
        Circuit().add_resistor(name, "a", "0", 1.0)
    with pytest.raises(ProblemError, match="a diode's name must be"):
        Circuit().add_diode("D" + name[1:], "a", "0")
    with pytest.raises(ProblemError, match="a diode model's name must be"):
        Circuit().add_diode("D1", "a", "0", model="M" + name[1:])


def test_names_the_reader_can_hold_round_trip() -> None:
    c = Circuit()
    c.add_voltage_source("V1", "a$b", "0", 1.0)  # '$' only starts a comment after whitespace
    c.add_resistor("R_1.x", "a$b", "n+", 1e3)
    c.add_resistor("R2", "n+", "gnd", 2e3)
    d = Circuit.from_netlist(c.to_netlist())
    assert [(e.name, e.nodes) for e in d.elements] == [(e.name, e.nodes) for e in c.elements]
    assert d.operating_point().voltages["n+"] == pytest.approx(2.0 / 3.0)


@pytest.mark.parametrize("mantissa", ["1", "10", "4.7", "0.1", "3", "33", "2.2", "-6.8", ".5"])
@pytest.mark.parametrize(
    ("suffix", "exponent"),
    [
        ("t", 12),
        ("g", 9),
        ("meg", 6),
        ("k", 3),
        ("m", -3),
        ("u", -6),
        ("µ", -6),
        ("n", -9),
        ("p", -12),
        ("f", -15),
    ],
)
def test_suffixed_values_equal_their_exponent_forms_exactly(
    mantissa: str, suffix: str, exponent: int
) -> None:
    assert parse_value(f"{mantissa}{suffix}") == float(f"{mantissa}e{exponent}")
    assert parse_value(f"{mantissa}e-2{suffix}V") == float(f"{mantissa}e{exponent - 2}")


def test_mil_is_scaled_exactly_and_absurd_exponents_do_not_raise() -> None:
    assert parse_value("3mil") == 76.2e-6 and parse_value("10mil") == 254e-6
    assert parse_value("1e99999999999999999999k") == math.inf
    assert parse_value("1e-99999999999999999999k") == 0.0


@pytest.mark.parametrize(
    ("first", "names"),
    [
        ("Vcc vcc 0 DC 12", ["Vcc", "R1", "R2"]),  # SPICE needs no digit in a name
        ("vcc VCC 0 dc=12", ["vcc", "R1", "R2"]),
        ("Vin vcc 0\n+ DC 12", ["Vin", "R1", "R2"]),  # the whole card, continuation included
        ("\ufeffV1 vcc 0 12", ["V1", "R1", "R2"]),  # an editor's byte-order mark
    ],
)
def test_a_first_card_without_a_digit_is_a_card(first: str, names: list[str]) -> None:
    c = Circuit.from_netlist(f"{first}\nR1 vcc out 1k\nR2 out 0 1k\n")
    assert c.title == "" and [e.name for e in c.elements] == names
    assert c.operating_point().voltages["out"] == pytest.approx(6.0)


@pytest.mark.parametrize("first", ["Rload out 0 1k", "Ibias 0 out 1m", "Dclamp out 0 DI"])
def test_first_cards_of_every_letter_without_a_digit(first: str) -> None:
    cards = ["Rload out 0 1k", "Ibias 0 out 1m", "Dclamp out 0 DI"]
    rest = [card for card in cards if card != first]
    c = Circuit.from_netlist("\n".join([first, *rest, ".model DI D(VF=0.5)"]))
    assert c.title == "" and [e.name for e in c.elements] == [t.split()[0] for t in [first, *rest]]
    assert c.operating_point().voltages["out"] == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("first", "message"),
    [
        ("Vcc vcc 0 DC 12 AC 1", "line 1 (Vcc): only DC sources are supported"),
        ("Vin vcc 0", "line 1 (Vin): missing value"),  # both nodes are used below
        ("Dclamp out 0 NOPE", "line 1 (Dclamp): no .model named 'NOPE'"),
        ("Rload out 0 0", "line 1 (Rload): resistance must be > 0"),
    ],
)
def test_a_broken_first_card_raises_its_own_error(first: str, message: str) -> None:
    text = f"{first}\nV1 vcc 0 12\nR1 vcc out 1k\nR2 out 0 1k\n"
    with pytest.raises(ProblemError, match=re.escape(message) + ".*pass title=True"):
        Circuit.from_netlist(text)
    # title=True reads it as SPICE does, whatever it looks like
    assert Circuit.from_netlist(text, title=True).title == first


def test_a_first_card_named_with_a_number_is_a_card() -> None:
    with pytest.raises(ProblemError, match=r"^line 1 \(R9\): missing value; expected `R9 n1 n2 "):
        Circuit.from_netlist("R9 vcc 1k\nV1 vcc 0 12\nR1 vcc 0 1k\n")


@pytest.mark.parametrize(
    "first",
    [
        "Diode clamp",
        "Voltage divider",
        "Vcc rail",
        "Resistor ladder 10 stages",
        "Diode clamp test circuit",
        "I-V curve",
        "+12V rail clamp",  # no card starts with '+': SPICE's title
        "Bridge rectifier",
        "ﬁlter",
    ],
)
def test_plain_words_are_a_title(first: str) -> None:
    text = f"{first}\nV1 vcc 0 12\nR1 vcc out 1k\nR2 out 0 1k\n.model DI D\n"
    c = Circuit.from_netlist(text)
    assert c.title == first and [e.name for e in c.elements] == ["V1", "R1", "R2"]


def test_a_byte_order_mark_is_dropped_with_any_title_rule() -> None:
    body = "V1 in 0 5\nR1 in out 1k\nR2 out 0 1k\n"
    assert Circuit.from_netlist("\ufeffDivider\n" + body, title=True).title == "Divider"
    assert "V1" in Circuit.from_netlist("\ufeff" + body, title=False)


def test_plus_first_line_is_still_an_error_without_a_title() -> None:
    with pytest.raises(ProblemError, match="line 1: a '\\+' continuation line with no card"):
        Circuit.from_netlist("+12V rail clamp\nV1 a 0 12\nR1 a 0 1k\n", title=False)


def test_the_title_rule_takes_numpy_bools() -> None:
    import numpy as np

    text = "V9 x 0 1\nV1 a 0 1\nR1 a 0 1k\n"
    assert Circuit.from_netlist(text, title=np.True_).title == "V9 x 0 1"
    assert "V9" in Circuit.from_netlist(text, title=np.False_)


def test_the_reader_folds_ascii_case_only() -> None:
    # ß and ss, ﬁ and fi are distinct names to SPICE (it folds A-Z only)
    text = (
        "V1 ß 0 1\nR1 ß 0 1k\nV2 ss 0 2\nR2 ss 0 1k\nDß ß 0 Mß\nDss ss 0 MSS\n"
        ".model Mß D(VF=5)\n.model mss D(VF=6)\n"
    )
    c = Circuit.from_netlist(text)
    assert c.nodes == ("ß", "ss") and (c["Dß"].vf, c["DSS"].vf) == (5.0, 6.0)
    assert c.operating_point().voltages["SS"] == 2.0
    with pytest.raises(ProblemError, match="line 2 \\(ı1\\): unknown element letter 'ı'"):
        Circuit.from_netlist("V1 a 0 1\nı1 a 0 1\n", title=False)
    with pytest.raises(ProblemError, match="unknown control card '.opƫions'"):
        Circuit.from_netlist("V1 a 0 1\nR1 a 0 1\n.opƫions\n")
    # the Kelvin sign is not a k: no scale suffix
    with pytest.raises(ProblemError, match="cannot read value"):
        parse_value("1\u212a")


@pytest.mark.parametrize(
    ("labels", "match"),
    [
        ({"line": "abc"}, r"^line: must be an integer >= 1, got 'abc'"),
        ({"line": -3}, r"^line: must be an integer >= 1"),
        ({"line": True}, r"^line: must be an integer >= 1"),
        ({"name": 5}, r"^name: the element named in messages, must be a str or None"),
        ({"name": ["R1"]}, r"^name: the element named in messages"),
        ({"what": None}, r"^what: the quantity named in messages, must be a str"),
    ],
)
def test_parse_value_labels_are_checked(labels, match) -> None:
    """The labels only word messages, and were taken as anything: line="abc"
    printed "line abc: ...", a list as name raised a TypeError."""
    with pytest.raises(ProblemError, match=match):
        parse_value("2.2k", **labels)
    assert parse_value("2.2k", line=3, name="R1", what="resistance") == 2200.0


@pytest.mark.parametrize("title", [None, 3, b"clamp", ["clamp"]])
def test_a_title_is_a_str(title) -> None:
    """Circuit(title=None) stored the title "None"."""
    with pytest.raises(ParameterError, match=r"^title: must be a str"):
        Circuit(title)
    c = Circuit("kept")
    with pytest.raises(ParameterError, match=r"^title: must be a str"):
        c.title = title
    assert c.title == "kept"
