"""Cross-check against ngspice, the independent peer: each diode replaced by
a self-controlled switch, a VF source and a resistor (see
binlin/circuits/ngspice.py). Agreement to 1e-4 of the circuit's voltage
scale in every node voltage, and in the source and diode currents."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from binlin import ParameterError
from binlin.circuits import Circuit, Resistor
from binlin.circuits import library as lib
from binlin.circuits.ngspice import NgspiceError, ngspice_netlist, run_ngspice

pytestmark = [
    pytest.mark.ngspice,
    pytest.mark.skipif(
        shutil.which("ngspice") is None,
        reason="ngspice is not installed (Debian/Ubuntu: apt-get install ngspice; "
        ".ci/run installs it in CI)",
    ),
]

#: the issue's agreement: 1e-4 relative, measured on the circuit's voltage (current) scale
RTOL = 1e-4


def compare(circuit: Circuit, unique_nodes: bool = True) -> None:
    op = circuit.operating_point()
    ng = run_ngspice(circuit)
    assert ng.consistent, "a replacement switch's state disagrees with its own control voltage"
    vscale = max(abs(x) for x in op.voltages.values())
    if unique_nodes:
        for node in circuit.nodes:
            assert abs(op.voltages[node] - ng.voltages[node]) <= RTOL * vscale, node
    # currents on their own scale, floored at the current a volt-scale drives
    # through the largest resistor (an all-off circuit carries only leakage)
    largest = max(e.resistance for e in circuit.elements if isinstance(e, Resistor))
    iscale = max(max(abs(x) for x in op.currents.values()), vscale / largest)
    for e in circuit.elements:
        assert abs(op.currents[e.name] - ng.currents[e.name]) <= RTOL * iscale, e.name
    for d in circuit.diodes:
        if abs(op.currents[d.name]) > RTOL * iscale:  # not at a threshold
            assert op.diode_states[d.name] == ng.diode_states[d.name] == "on", d.name


@pytest.mark.parametrize("vin", [-5.0, 0.5, 5.0, 20.0])
@pytest.mark.parametrize(("vf", "ron"), [(0.0, 0.0), (0.7, 0.05)])
def test_half_wave(vin: float, vf: float, ron: float) -> None:
    compare(lib.half_wave_rectifier(vin=vin, vf=vf, ron=ron))


@pytest.mark.parametrize("vin", [-12.0, -3.0, 3.0, 10.0])
@pytest.mark.parametrize(("vf", "ron"), [(0.0, 0.0), (0.7, 0.05)])
def test_bridge(vin: float, vf: float, ron: float) -> None:
    compare(lib.bridge_rectifier(vin=vin, vf=vf, ron=ron))


def test_bridge_dead_zone_load_voltage() -> None:
    # below 2 VF the floating load's common level is not unique (binlin returns
    # a vertex of the solution set, ngspice the point its leakage picks); the
    # load voltage and all currents are unique and must agree
    c = lib.bridge_rectifier(vin=1.0, vf=0.7, ron=0.05)
    op, ng = c.operating_point(), run_ngspice(c)
    assert (
        abs((op.voltages["p"] - op.voltages["n"]) - (ng.voltages["p"] - ng.voltages["n"]))
        <= RTOL * 1.0
    )
    compare(c, unique_nodes=False)


@pytest.mark.parametrize(
    ("vclamp", "vf", "ron"), [(2.0, 0.0, 0.0), (4.0, 0.0, 0.0), (1.0, 0.6, 3.0)]
)
def test_clamp(vclamp: float, vf: float, ron: float) -> None:
    compare(lib.diode_clamp(vclamp=vclamp, vf=vf, ron=ron))


@pytest.mark.parametrize("inputs", [(5.0, 0.0, 3.3), (1.0, 4.0, 2.0), (-1.0, -2.0, -3.0)])
def test_or_gate(inputs: tuple[float, ...]) -> None:
    compare(lib.or_gate(inputs))


@pytest.mark.parametrize(("vf", "ron"), [(0.6, 0.5), (0.0, 0.0)])
def test_ladder_of_50(vf: float, ron: float) -> None:
    compare(lib.diode_ladder(50, vf=vf, ron=ron))


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize("ideal", [False, True])
def test_random_networks(seed: int, ideal: bool) -> None:
    compare(
        lib.random_network(
            seed,
            n_nodes=25,
            n_diodes=15,
            n_vsources=3,
            n_isources=2,
            extra_resistors=10,
            ideal=ideal,
        )
    )


def test_sign_conventions_and_suffixes_read_as_ngspice_reads_them() -> None:
    # the raw text goes to ngspice unchanged: its parse of the suffixes and its
    # i(v) and current-source signs are compared with ours
    text = """suffixes and signs
V1 a 0 DC 5V
R1 a b 1kOhm
R2 b 0 2.2K
R3 b c 470
R4 c 0 1MEG
R5 c d 10meg
R6 d 0 3.3k
I1 0 c 1mA
I2 d 0 250uA
V2 e 0 -1.5
R7 e b 0.5k
.end
"""
    ours = Circuit.from_netlist(text).operating_point()
    control = text.replace(".end", ".control\nset numdgt=15\nop\nprint all\n.endc\n.end")
    proc = subprocess.run(
        ["ngspice", "-b", "/dev/stdin"], input=control, capture_output=True, text=True, timeout=60
    )
    values = {}
    for line in proc.stdout.splitlines():
        parts = line.split("=")
        if len(parts) == 2:
            try:
                values[parts[0].strip().lower()] = float(parts[1])
            except ValueError:
                pass
    for node in "abcde":
        assert ours.voltages[node] == pytest.approx(values[node], rel=1e-9, abs=1e-12)
    for src in ("v1", "v2"):
        assert ours.currents[src] == pytest.approx(values[f"{src}#branch"], rel=1e-9, abs=1e-15)


def test_replacement_netlist_avoids_name_clashes() -> None:
    c = Circuit.from_netlist(
        "V1 a 0 1\nR1 a d1_x 1k\nD1 d1_x 0 DM\nRD1 a 0 5\n.model DM D(RON=2)\n"
    )
    text, reps = ngspice_netlist(c)
    assert reps[0].x != "d1_x" and reps[0].resistor != "RD1"
    compare(c)
    np.testing.assert_allclose(
        run_ngspice(c).voltages["d1_x"], c.operating_point().voltages["d1_x"], atol=1e-6
    )


def test_difference_is_the_switch_model() -> None:
    # with a ten times better switch (RSW / 10, ROFF * 10) the difference falls
    # about tenfold: binlin's exact answer is the limit of ngspice's circuit
    c = lib.random_network(
        43, n_nodes=40, n_diodes=30, n_vsources=4, n_isources=3, extra_resistors=20, ideal=True
    )
    op = c.operating_point()
    v = np.array([op.voltages[n] for n in c.nodes])
    errs = []
    for rsw, roff in ((1e-3, 1e9), (1e-4, 1e10)):
        ng = run_ngspice(c, rsw=rsw, roff=roff)
        errs.append(np.abs(v - np.array([ng.voltages[n] for n in c.nodes])).max() / np.abs(v).max())
    assert errs[0] > 1e-7  # the milliohm switch is visible at all
    assert 5 < errs[0] / errs[1] < 20


def test_numeric_node_names() -> None:
    # SPICE's usual style: ngspice prints these as v(1), v(2)
    compare(
        Circuit.from_netlist(
            "V1 1 0 5\nR1 1 2 1k\nD1 2 3 DM\nR2 3 0 1k\nD2 0 3 DM\n.model DM D(VF=0.6)\n"
        )
    )


_CLAMP = (
    "{title}\nV1 in 0 5\nR1 in {node} 1k\nR2 {node} 0 2k\n{diode} {node} 0 DI\n"
    ".model DI D(VF=0.7)\n"
)


@pytest.mark.parametrize(
    ("title", "node", "diode"),
    [
        ("Error amplifier clamp", "c", "D1"),
        ("clamp", "error", "D1"),
        ("clamp", "c", "Derror"),
        ("op simulation(s) aborted", "aborted", "Dno_convergence"),
        ("singular matrix; iteration limit; ERROR: fatal", "Error:", "DError"),
    ],
)
def test_names_saying_error_do_not_fail_the_run(title: str, node: str, diode: str) -> None:
    # ngspice echoes the title and prints every node: only its own reports count
    c = Circuit.from_netlist(_CLAMP.format(title=title, node=node, diode=diode), title=True)
    compare(c)
    assert run_ngspice(c).voltages[node] == pytest.approx(0.7, abs=1e-4)


def test_names_ngspice_would_not_keep_are_passed_under_its_own() -> None:
    # ngspice merges é and ß (non-ASCII), "x and x (quotes), µ and u (its micro sign),
    # refuses b{ (an expression) and reads ac after a source's nodes as a keyword
    nodes = ["é", "ß", '"x', "x", "µ", "u", "b{", "ac"]
    cards = ["Tëst µ {circuit} 'quoted' (title)", "Vé in 0 5", "Iµ 0 ac 1m", "Rac ac 0 3k"]
    for k, n in enumerate(nodes):
        cards += [f"Rª{k} in {n} {k + 1}k", f"Rß{k} {n} 0 {2 * k + 1}k"]
    cards += ["Dé é ac DM", "Dß ac ß DM", ".model DM D(VF=0.3 RON=2)"]
    c = Circuit.from_netlist("\n".join(cards) + "\n", title=True)
    assert set(c.nodes) == {"in", *nodes}
    compare(c)
    ng = run_ngspice(c)
    assert dict(ng.diode_states) == dict(c.operating_point().diode_states)
    # below the title only ASCII cards of binlin's names, each after its element as named
    body = ng.netlist.splitlines()[1:]
    assert all(line.isascii() for line in body if not line.startswith("*"))
    assert "* Dé é ac" in body


@pytest.mark.parametrize(
    ("option", "value"), [("rsw", 0.0), ("roff", -1.0), ("roff", float("nan")), ("timeout", 0)]
)
def test_switch_resistances_and_timeout_are_checked(option: str, value: float) -> None:
    c = lib.half_wave_rectifier()
    with pytest.raises(ParameterError, match=f"{option}: must be a finite number > 0"):
        run_ngspice(c, **{option: value})
    if option != "timeout":
        with pytest.raises(ParameterError, match=f"{option}: must be"):
            ngspice_netlist(c, **{option: value})


def test_ngspice_failures_are_reported(tmp_path) -> None:
    # an error line of ngspice's own on stderr fails the run, whatever it printed
    divider = Circuit.from_netlist("V1 a 0 5\nR1 a b 1k\nR2 b 0 1k\n")
    fake = tmp_path / "ngspice"
    fake.write_text(
        "#!/bin/sh\nprintf 'n1 = 5\\nn2 = 2.5\\nv1#branch = -2.5e-3\\n'\n"
        "echo 'Error: singular matrix' >&2\n"
    )
    fake.chmod(0o755)
    with pytest.raises(NgspiceError, match=r"exit status 0: Error: singular matrix"):
        run_ngspice(divider, executable=str(fake))
    # its exit status, and the values it must print, are judged too
    for status, printed, match in [
        (1, "n1 = 5\nn2 = 2.5\nv1#branch = -2.5e-3", "exit status 1"),
        (0, "n1 = 5\nv1#branch = -2.5e-3", r"printed no voltage for node 'b' \(n2\)"),
        (0, "n1 = 5\nn2 = 2.5", r"printed no current for 'V1' \(V1#branch\)"),
    ]:
        fake = tmp_path / "ngspice"
        fake.write_text(f"#!/bin/sh\ncat <<'EOF'\n{printed}\nEOF\nexit {status}\n")
        fake.chmod(0o755)
        with pytest.raises(NgspiceError, match=match):
            run_ngspice(divider, executable=str(fake))
    fake.write_text("#!/bin/sh\nprintf 'n1 = 5\\nn2 = 2.5\\nv1#branch = -2.5e-3\\n'\n")
    assert dict(run_ngspice(divider, executable=str(fake)).voltages) == {
        "0": 0.0,
        "a": 5.0,
        "b": 2.5,
    }
