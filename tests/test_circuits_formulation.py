"""The MNA-MLCP formulation of diode circuits: hand-solved circuits, closed
forms, and random networks against an independent brute-force reference
(every combination of diode states, each a plain linear circuit)."""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import binlin
from binlin import ParameterError, ProblemError, SolveError
from binlin.circuits import Circuit, CurrentSource, Diode, OperatingPoint, Resistor, VoltageSource
from binlin.circuits import library as lib


def _drop(v: dict[str, float], d: Diode) -> float:
    return v.get(d.anode.casefold(), 0.0) - v.get(d.cathode.casefold(), 0.0)


def enumerate_operating_points(circuit: Circuit) -> list[dict[str, float]]:
    """Every consistent choice of diode states, each solved as a linear
    circuit by textbook nodal analysis (written here, independent of
    binlin.circuits.mna): on diodes are a VF source in series with RON, off
    diodes are open. Returns the node voltages of each consistent choice."""
    elements = circuit.elements
    nodes = sorted({n.casefold() for e in elements for n in e.nodes} - {"0", "gnd"})
    idx = {n: k for k, n in enumerate(nodes)}
    diodes = [e for e in elements if isinstance(e, Diode)]
    found = []
    for states in itertools.product((False, True), repeat=len(diodes)):
        on = [d for d, s in zip(diodes, states, strict=True) if s]
        branches = [e for e in elements if isinstance(e, VoltageSource)] + on
        N, B = len(nodes), len(branches)
        A = np.zeros((N + B, N + B))
        b = np.zeros(N + B)

        def col(node: str) -> int | None:
            return idx.get(node.casefold())

        for e in elements:
            if isinstance(e, Resistor):
                g = 1.0 / e.resistance
                for x, sx in ((e.n1, 1), (e.n2, -1)):
                    for y, sy in ((e.n1, 1), (e.n2, -1)):
                        if col(x) is not None and col(y) is not None:
                            A[col(x), col(y)] += sx * sy * g
            elif isinstance(e, CurrentSource):
                if col(e.n1) is not None:
                    b[col(e.n1)] -= e.current
                if col(e.n2) is not None:
                    b[col(e.n2)] += e.current
        for k, e in enumerate(branches):
            r = N + k
            for x, s in ((e.n1, 1.0), (e.n2, -1.0)):
                if col(x) is not None:
                    A[col(x), r] += s
                    A[r, col(x)] += s
            if isinstance(e, VoltageSource):
                b[r] = e.voltage
            else:
                A[r, r] = -e.ron
                b[r] = e.vf
        if np.linalg.matrix_rank(A) < N + B:
            continue
        x = np.linalg.solve(A, b)
        v = {n: x[idx[n]] for n in nodes}
        v_scale = max(np.abs(x[:N]).max(initial=0.0), 1e-300)
        i_scale = max(np.abs(x[N:]).max(initial=0.0), 1e-300)
        i_on = x[N + len(branches) - len(on) :]
        ok = all(i >= -1e-12 * i_scale for i in i_on)
        ok &= all(
            _drop(v, d) <= d.vf + 1e-12 * v_scale
            for d, s in zip(diodes, states, strict=True)
            if not s
        )
        if ok:
            found.append(v)
    return found


def assert_matches_reference(circuit: Circuit, op: OperatingPoint) -> None:
    refs = enumerate_operating_points(circuit)
    assert refs, "the reference found no consistent diode states"
    scale = max(abs(x) for x in op.voltages.values())
    for ref in refs:  # several degenerate state choices give the same voltages
        for node, x in ref.items():
            assert op.voltages[node] == pytest.approx(x, abs=1e-9 * scale)


def test_clamp_hand_solved() -> None:
    # 5 V through a 1k-2k divider; the tap clamped by an ideal diode to 2 V:
    # unclamped the tap would sit at 10/3 V, so the diode conducts
    op = lib.diode_clamp().operating_point()
    assert op.success and op.diode_states["D1"] == "on"
    assert op.voltages["c"] == pytest.approx(2.0, abs=1e-12)
    assert op.currents["D1"] == pytest.approx(2e-3, abs=1e-15)  # 3 mA in, 1 mA to ground
    assert op.currents["R1"] == pytest.approx(3e-3) and op.currents["R2"] == pytest.approx(1e-3)
    assert op.currents["V1"] == pytest.approx(-3e-3)  # into V1's + terminal: it delivers 3 mA
    assert op.currents["V2"] == pytest.approx(2e-3)  # the diode current enters V2's + terminal
    # with the clamp above 10/3 V the diode is off and the divider is free
    off = lib.diode_clamp(vclamp=4.0).operating_point()
    assert off.diode_states["D1"] == "off" and off.currents["D1"] == 0.0
    assert off.voltages["c"] == pytest.approx(10 / 3)


def test_clamp_matrices_by_hand() -> None:
    c = lib.diode_clamp(vf=0.3, ron=5.0)
    p = c.to_lcp()
    # unknowns: v(in), v(c), v(clamp), j(V1), j(V2), i(D1)
    assert c.nodes == ("in", "c", "clamp")
    g1, g2 = 1e-3, 0.5e-3
    M = np.array(
        [
            [-g1, g1, 0, -1, 0, 0],
            [g1, -g1 - g2, 0, 0, 0, -1],
            [0, 0, 0, 0, -1, 1],
            [-1, 0, 0, 0, 0, 0],
            [0, 0, -1, 0, 0, 0],
            [0, -1, 1, 0, 0, 5.0],
        ]
    )
    np.testing.assert_allclose(p.operator.to_dense(), M, rtol=1e-15)
    np.testing.assert_allclose(p.q, [0, 0, 0, 5.0, 2.0, 0.3])
    assert p.symmetric and p.free.tolist() == [True] * 5 + [False]


def test_binary_system_interface() -> None:
    c = lib.bridge_rectifier()
    assert isinstance(c, binlin.BinarySystem)
    assert c.n_zones == 4 and c.branch_names == ("on", "off")
    assert c.variable_names == ("current", "reverse voltage")
    assert "4 zones" in c.describe_branches()
    p = c.to_lcp()
    assert int(p.complementarity.sum()) == 4 and p.symmetric
    op = c.solve()
    assert isinstance(op, OperatingPoint) and op.success
    # the engine solves the system directly too, and interpret() reads it back
    again = c.interpret(binlin.solve(c))
    assert again.voltages["p"] == pytest.approx(op.voltages["p"], abs=1e-12)


@pytest.mark.parametrize("vin", [-5.0, -0.1, 0.3, 0.7, 2.0, 12.0])
@pytest.mark.parametrize(("vf", "ron"), [(0.0, 0.0), (0.7, 0.05), (0.3, 20.0)])
def test_half_wave_closed_form(vin: float, vf: float, ron: float) -> None:
    op = lib.half_wave_rectifier(vin=vin, vf=vf, ron=ron, rload=1e3).operating_point()
    expected = max(vin - vf, 0.0) * 1e3 / (1e3 + ron)
    assert op.voltages["out"] == pytest.approx(expected, abs=1e-12 * max(abs(vin), 1))
    assert op.diode_states["D1"] == ("on" if vin > vf else "off") or vin == vf


@pytest.mark.parametrize("vin", [-20.0, -3.0, 1.5, 3.0, 10.0])
@pytest.mark.parametrize(("vf", "ron"), [(0.0, 0.0), (0.7, 0.05)])
def test_bridge_closed_form(vin: float, vf: float, ron: float) -> None:
    op = lib.bridge_rectifier(vin=vin, vf=vf, ron=ron, rload=1e3, rsource=1.0).operating_point()
    vout = op.voltages["p"] - op.voltages["n"]
    expected = max(abs(vin) - 2 * vf, 0.0) * 1e3 / (1e3 + 1.0 + 2 * ron)
    assert vout == pytest.approx(expected, abs=1e-12 * abs(vin))
    on = {k for k, s in op.diode_states.items() if s == "on" and op.currents[k] > 0}
    assert on == ({"D1", "D4"} if vin > 0 else {"D2", "D3"})
    assert_matches_reference(lib.bridge_rectifier(vin=vin, vf=vf, ron=ron), op)


@pytest.mark.parametrize("vin", [1e300, 1e308, -1e308])
def test_bridge_states_near_the_top_of_the_float_range(vin: float) -> None:
    # the bound on the current that rounding can put through a diode is
    # computed in units of a power of two: at 1e308 V, |M||z| overflowed,
    # and the conducting diodes (1e305 A each) were reported off
    c = lib.bridge_rectifier(vin=vin)
    op = c.operating_point()
    on = {k for k, s in op.diode_states.items() if s == "on"}
    assert on == ({"D1", "D4"} if vin > 0 else {"D2", "D3"})
    assert all(op.currents[k] > 0 for k in on)
    sweep = c.dc_sweep("V1", [vin])
    assert {k for k in on if sweep.diode_states[k][0] == "on"} == on


@pytest.mark.parametrize("vin", [0.0, 0.5, -1.0])
def test_bridge_dead_zone(vin: float) -> None:
    # |vin| < 2 VF: no current anywhere; the floating load nodes p, n are not
    # unique (any common level within the diodes' margins), the load voltage is 0
    c = lib.bridge_rectifier(vin=vin, vf=0.7, ron=0.05)
    op = c.operating_point()
    assert op.success
    assert all(abs(op.currents[d.name]) < 1e-12 for d in c.diodes)
    assert op.voltages["p"] - op.voltages["n"] == pytest.approx(0.0, abs=1e-12)
    for d in c.diodes:  # every diode within its margin
        assert op.voltages[d.anode] - op.voltages[d.cathode] <= d.vf + 1e-12


@pytest.mark.parametrize("vin", [5.0, -5.0])
def test_series_diodes_singular_linear_part(vin: float) -> None:
    # the middle node m has no resistor: the linear part alone is singular
    c = Circuit.from_netlist(
        f"V1 a 0 {vin}\nD1 a m DM\nD2 m b DM\nR1 b 0 1k\n.model DM D(VF=0.6 RON=2)\n"
    )
    op = c.operating_point()
    i = max(vin - 1.2, 0.0) / (1e3 + 4.0)
    assert op.currents["D1"] == pytest.approx(i, abs=1e-15) and op.currents["D2"] == pytest.approx(
        i, abs=1e-15
    )
    assert op.voltages["b"] == pytest.approx(1e3 * i, abs=1e-12)
    if vin > 0:
        assert op.voltages["m"] == pytest.approx(vin - 0.6 - 2 * i)


@pytest.mark.parametrize(
    "inputs", [(5.0, 0.0, 3.3), (0.0, 0.0, 0.0), (1.0, 4.0, 2.0), (-3.0, -1.0, -2.0)]
)
def test_or_gate(inputs: tuple[float, ...]) -> None:
    c = lib.or_gate(inputs, vf=0.6, ron=1.0, rload=10e3)
    op = c.operating_point()
    top = max(inputs)
    expected = max(top - 0.6, 0.0) * 10e3 / (10e3 + 1.0)
    assert op.voltages["out"] == pytest.approx(expected, abs=1e-12 * max(abs(top), 1))
    assert_matches_reference(c, op)


def test_current_source_into_diode() -> None:
    c = Circuit.from_netlist("I1 0 a 2m\nD1 a 0 DM\n.model DM D(VF=0.65 RON=10)\n")
    op = c.operating_point()
    assert op.voltages["a"] == pytest.approx(0.65 + 10 * 2e-3)
    assert op.currents["I1"] == pytest.approx(2e-3) and op.currents["D1"] == pytest.approx(2e-3)


def test_no_solution_raises() -> None:
    # the current source drives current against the diode, the only path
    c = Circuit.from_netlist("I1 a 0 2m\nD1 a 0 DM\n.model DM D\n")
    with pytest.raises(SolveError, match="no verified operating point") as info:
        c.operating_point()
    # and it is proved: KCL at node a cannot hold with the diode's current >= 0
    assert "the circuit has no DC solution" in str(info.value)
    assert "a Farkas certificate proves it" in str(info.value)
    assert info.value.solution.infeasibility.ok
    assert not c.operating_point(throw=False).success


@pytest.mark.parametrize(
    ("text", "phrases"),
    [
        # a source forcing an ideal diode forward: no current source anywhere
        (
            "V1 a 0 1\nR1 a 0 1k\nD1 a 0 DI\n.model DI D\n",
            ["V1 forces 1 V across D1 (from a to 0), whose VF is 0 V", "(V1, D1 at nodes a, 0)"],
        ),
        (
            "V1 a 0 2\nD1 a b DM\nD2 b 0 DM\nR1 a 0 1k\n.model DM D(VF=0.7)\n",
            ["V1 forces 2 V across D1, D2 in series, whose VF add up to 1.4 V", "at nodes a, b, 0"],
        ),
        (
            "V1 a 0 1\nR1 a 0 1k\nD1 a b DM\nV2 b 0 0.5\n.model DM D(VF=0.2)\n",
            ["V1, V2 force 0.5 V across D1 (from a to b), whose VF is 0.2 V"],
        ),
        # current sources against diodes: a cut that no path can cross
        (
            "I1 a 0 2m\nD1 a 0 DM\n.model DM D\n",
            ["I1 draws 0.002 A out of node a", "D1, conduct only out of it too", "law at a cannot"],
        ),
        (
            "I1 0 a 2m\nD1 0 a DM\nR1 b 0 1k\nI2 a b 1m\n.model DM D\n",
            ["I1, I2 drive 0.001 A into node a", "D1, conduct only into it too"],
        ),
        (
            "I1 a 0 1m\nR1 a c 1k\nD1 a b DI\nD2 c b DI\nV1 b 0 1\n.model DI D\n",
            ["I1 draws 0.001 A out of nodes a, c", "D1, D2, conduct only out of them too"],
        ),
    ],
    ids=["V-D", "V-D-D", "V-D-V", "I-D", "I-I-D", "I-R-D-D"],
)
def test_no_solution_names_the_elements_of_the_proof(text: str, phrases: list[str]) -> None:
    c = Circuit.from_netlist(text)
    with pytest.raises(SolveError, match="the circuit has no DC solution: ") as info:
        c.operating_point()
    message = str(info.value)
    for phrase in phrases:
        assert phrase in message
    # a current source is blamed only where the circuit has one in the proof
    assert ("I1" in message) == ("I1" in text)
    assert "current source" not in message


def test_a_certificate_of_another_shape_is_read_as_the_elements_involved() -> None:
    from binlin.circuits.mna import explain_infeasibility

    c = Circuit.from_netlist("I1 a 0 1m\nD1 a b DI\nD2 b 0 DI\n.model DI D\n")
    # KCL at a and b with two levels: valid, though not one cut
    y = np.array([2.0, 1.0, 0.0, 0.0])
    assert binlin.check_infeasibility(c.to_lcp(), y).ok
    assert explain_infeasibility(c.mna, y, 1e-9) == (
        "the contradiction involves I1, D1, D2 at nodes a, b, 0 (Kirchhoff's current law at "
        "a, b; D1, D2 conducting only from anode to cathode)"
    )


def test_an_end_on_rays_is_no_conclusion() -> None:
    # b and c float behind the off diode: Lemke's method ends on rays, yet
    # the circuit has a solution (auto finds it)
    c = Circuit.from_netlist("V1 a 0 5\nD1 b a DP\nR1 b c 10\n.model DP D(VF=0.7 RON=10)\n")
    assert c.operating_point().voltages["c"] == pytest.approx(5.7)
    with pytest.raises(SolveError, match="no conclusion was reached") as info:
        c.operating_point(method="lemke")
    assert info.value.solution.status is binlin.Status.RAY_TERMINATION
    assert "may still have one; try method='auto'" in str(info.value)
    assert "no DC solution" not in str(info.value)


def test_exhausted_diode_states_say_so(monkeypatch) -> None:
    import dataclasses

    import binlin.circuits.circuit as module

    c = Circuit.from_netlist("I1 a 0 2m\nD1 a 0 DM\n.model DM D\n")
    real = module._solve

    def enumerated(*args, **kwargs):  # the proof of the engine's search of every state
        sol = real(*args, **kwargs)
        return dataclasses.replace(sol, infeasibility=None, exhausted=2)

    monkeypatch.setattr(module, "_solve", enumerated)
    with pytest.raises(SolveError, match="no DC solution: each of its 2 combinations of diode"):
        c.operating_point()


def test_other_failures_do_not_claim_there_is_no_solution() -> None:
    c = lib.diode_ladder(20)
    with pytest.raises(SolveError, match="max_iterations") as info:
        c.operating_point(method="factor", max_iter=1)
    assert "no DC solution" not in str(info.value)


@pytest.mark.parametrize("throw", ["no", 0, None, "False"])
def test_throw_must_be_a_bool(throw) -> None:
    c = Circuit.from_netlist("I1 a 0 1m\nD1 a 0 DI\n.model DI D\n")
    with pytest.raises(ParameterError, match=r"throw: expected True or False, got"):
        c.operating_point(throw=throw)
    assert not c.operating_point(throw=np.False_).success
    assert not c.solve().success


def test_names_fold_ascii_case_only() -> None:
    c = Circuit.from_netlist("V1 ß 0 1\nR1 ß 0 1k\nV2 ss 0 2\nR2 SS 0 1k\nV3 ﬁ 0 3\nR3 fi 0 1k\n")
    op = c.operating_point()
    assert c.nodes == ("ß", "ss", "ﬁ", "fi")
    assert (op.voltages["ß"], op.voltages["SS"], op.voltages["ﬁ"], op.voltages["FI"]) == (
        1.0,
        2.0,
        3.0,
        0.0,
    )
    with pytest.raises(KeyError):
        op.voltages["ẞ"]  # capital sharp s: Unicode lower-cases it to ß, SPICE does not
    # element names too: Rß and Rss are two resistors, dotless ı is no element letter
    c.add_resistor("Rß", "ß", "0", 1.0)
    c.add_resistor("Rss", "ß", "0", 1.0)
    assert "rSS" in c and "rß" in c and "Rẞ" not in c
    with pytest.raises(ProblemError, match="must start with 'I'"):
        c.add_current_source("ı1", "ß", "0", 1.0)


_SOURCE_FREE = """no sources: every current is exactly 0
R1 b a {r}
R2 c 0 63608.9
R3 d b 18721.2
D1 c b DA
D2 d 0 DB
D3 a d DC
D4 d a DD
D5 b e DE
.model DA D(VF=0.0134)
.model DB D(VF=0.0685 RON=2.47)
.model DC D(VF=0.769)
.model DD D(VF=0.747 RON=526)
.model DE D(VF=0.448)
"""


@pytest.mark.parametrize("r", ["3.56613u", "2.5u", "1u", "100n"])
def test_rounding_noise_behind_a_large_conductance_is_no_current(r: str) -> None:
    # the microohm resistor's KCL terms (kiloamperes) cancel; their rounding leaves
    # picoamperes in D1 or, through the voltage errors, in D2: no diode conducts
    op = Circuit.from_netlist(_SOURCE_FREE.format(r=r)).operating_point()
    assert set(op.diode_states.values()) == {"off"}, dict(op.diode_states)
    assert max(abs(x) for x in op.currents.values()) < 1e-10


@pytest.mark.parametrize("r", ["1u", "1n", "100p"])
@pytest.mark.parametrize("vin", [1.0, 100.0])
def test_a_real_current_behind_a_large_conductance_is_on(r: str, vin: float) -> None:
    # ... while milliamperes from the same kind of node are far above that rounding
    c = Circuit.from_netlist(
        f"t\nV1 in 0 {vin}\nR1 in a {r}\nR3 a 0 1meg\nD1 a b DM\nR2 b 0 1k\n"
        "D2 a c DM\nI1 c 0 1m\nR4 c 0 1meg\n.model DM D\n"
    )
    op = c.operating_point()
    assert dict(op.diode_states) == {"D1": "on", "D2": "on"}
    # v(a) is vin less the microvolt R1 drops at most
    assert op.currents["D1"] == pytest.approx(vin / 1e3, rel=1e-6)
    assert op.currents["D2"] == pytest.approx(1e-3 + vin / 1e6, rel=1e-6)


def test_linear_circuit_without_diodes() -> None:
    c = Circuit.from_netlist("V1 a 0 9\nR1 a b 1k\nR2 b 0 2k\nI1 0 b 1m\n")
    op = c.operating_point()
    # superposition: 9 * 2/3 + 1 mA * (1k || 2k)
    assert op.voltages["b"] == pytest.approx(6.0 + 1e-3 * 2e3 / 3)
    assert c.n_zones == 0 and op.diode_states == {}


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("ideal", [False, True])
def test_random_networks_against_enumeration(seed: int, ideal: bool) -> None:
    c = lib.random_network(
        seed, n_nodes=8, n_diodes=6, n_vsources=2, n_isources=2, extra_resistors=4, ideal=ideal
    )
    op = c.operating_point()
    assert op.success and op.solution.certificate.ok
    assert_matches_reference(c, op)
    # Kirchhoff's current law at every node, from the reported currents
    net = {n.casefold(): 0.0 for n in c.nodes}
    for e in c.elements:
        for node, sign in ((e.n1, 1.0), (e.n2, -1.0)):
            if node.casefold() in net:
                net[node.casefold()] += sign * op.currents[e.name]
    scale = max(abs(x) for x in op.currents.values())
    assert max(abs(x) for x in net.values()) <= 1e-9 * scale


def test_random_network_ideal_takes_only_a_bool() -> None:
    with pytest.raises(ParameterError, match="ideal: expected True or False"):
        lib.random_network(0, ideal="no")


@pytest.mark.parametrize("seed", range(6))
def test_reduced_diode_matrix_is_psd(seed: int) -> None:
    # eliminating the free rows leaves R + A_D' Z A_D: symmetric positive semidefinite
    c = lib.random_network(seed, n_nodes=10, n_diodes=8)
    M = c.to_lcp().operator.to_dense()
    F = c.mna.n_free
    S = M[F:, F:] - M[F:, :F] @ np.linalg.solve(M[:F, :F], M[:F, F:])
    np.testing.assert_allclose(S, S.T, atol=1e-9 * np.abs(S).max())
    assert np.linalg.eigvalsh(S).min() >= -1e-9 * np.abs(S).max()


def test_ladder_of_50() -> None:
    c = lib.diode_ladder(50)
    op = c.operating_point()
    assert op.success
    on = [op.diode_states[f"D{k}"] == "on" for k in range(1, 51)]
    k_on = sum(on)
    assert 0 < k_on < 50 and all(on[:k_on]) and not any(on[k_on:])  # conducting prefix
    assert all(
        op.voltages[f"n{k}"] == 0.0 or abs(op.voltages[f"n{k}"]) < 1e-12
        for k in range(k_on + 1, 51)
    )


def test_warm_start_from_operating_point() -> None:
    c = lib.random_network(3)
    op = c.operating_point()
    again = c.operating_point(init=op)
    assert again.solution.iterations == 0
    assert again.voltages == pytest.approx(op.voltages, abs=1e-12)


def test_names_case_insensitive_and_str() -> None:
    op = Circuit.from_netlist("V1 OUT 0 1\nR1 out 0 1k\n").operating_point()
    assert op.voltages["out"] == op.voltages["OUT"] == 1.0
    assert (
        "OUT" in op.voltages
        and "v1" in op.currents
        and op.currents.get("r1") == pytest.approx(1e-3)
    )
    assert "V1" in str(op)


def test_set_value_and_errors() -> None:
    c = lib.half_wave_rectifier(vin=5.0)
    c.set_value("V1", 3.0)
    assert c.operating_point().voltages["in"] == 3.0
    with pytest.raises(ProblemError, match="diode"):
        c.set_value("D1", 1.0)
    with pytest.raises(ProblemError, match="duplicate"):
        c.add_resistor("rl", "in", "0", 5.0)


@pytest.mark.parametrize(
    "make",
    [
        lambda: lib.bridge_rectifier(vin=0.0, vf=0.7, ron=0.05),  # dead zone: every diode off
        lambda: lib.bridge_rectifier(vin=0.0, vf=0.0, ron=0.0),  # ideal, degenerate
        lambda: lib.bridge_rectifier(vin=5.0, vf=0.0, ron=0.0),
        lambda: Circuit.from_netlist("V1 a 0 -5\nD1 a m DI\nD2 m b DI\nR1 b 0 1k\n.model DI D\n"),
        lambda: Circuit.from_netlist("V1 a 0 5\nD1 a b DI\nD2 a b DI\nR1 b 0 1k\n.model DI D\n"),
        lambda: lib.or_gate((1.0, 1.0, 1.0), vf=0.0, ron=0.0),
        *(lambda s=s: lib.random_network(s, ideal=True) for s in range(4)),
    ],
)
def test_initial_estimate_block_is_nonsingular(make) -> None:
    # the estimate never leaves a node floating nor closes a zero-resistance
    # loop (parallel ideal diodes, ideal diodes and sources), so its block is
    # non-singular even where every diode is off or the choice is degenerate
    c = make()
    mask = c.initial_estimate()
    M = c.to_lcp().operator.to_dense()
    assert np.linalg.cond(M[np.ix_(mask, mask)]) < 1e12
    op = c.operating_point()
    assert op.success  # (node voltages here need not be unique: see test_bridge_dead_zone)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_diodes=st.integers(1, 6),
    ideal=st.booleans(),
    n_isources=st.integers(0, 2),
)
def test_random_networks_property(seed: int, n_diodes: int, ideal: bool, n_isources: int) -> None:
    c = lib.random_network(seed, n_nodes=7, n_diodes=n_diodes, n_isources=n_isources, ideal=ideal)
    op = c.operating_point()
    assert op.success
    assert_matches_reference(c, op)


def test_solve_options_pass_through() -> None:
    c = lib.diode_ladder(50)
    stuck = c.operating_point(max_iter=0, throw=False)
    assert not stuck.success and stuck.solution.status is binlin.Status.MAX_ITERATIONS
    assert c.operating_point(policy="block").success


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: lib.diode_ladder(2.5), "stages: must be an integer >= 1"),
        (lambda: lib.diode_ladder(0), "stages: must be an integer >= 1"),
        (lambda: lib.or_gate(()), "inputs: give at least one"),
        (lambda: lib.random_network("a"), "seed: must be an integer >= 0"),
        (lambda: lib.random_network(-1), "seed: must be an integer >= 0"),
        (lambda: lib.random_network(0, n_nodes=1), "n_nodes: must be an integer >= 2"),
        (lambda: lib.random_network(0, n_diodes=-1), "n_diodes: must be an integer >= 0"),
        (lambda: lib.random_network(0, n_nodes=3, n_vsources=4), "n_vsources: at most one"),
    ],
)
def test_library_refuses_bad_arguments(make, match) -> None:
    with pytest.raises(binlin.ParameterError, match=match):
        make()


@pytest.mark.parametrize("ideal", [False, True])
@pytest.mark.parametrize("n_vsources", [0, 2])
def test_random_network_with_every_node_pinned_or_none(ideal, n_vsources) -> None:
    # two nodes, both pinned by sources: no room for an ideal diode forest
    # (the draw of two unpinned nodes failed with a numpy ValueError)
    c = lib.random_network(1, n_nodes=2, n_diodes=6, n_vsources=n_vsources, ideal=ideal)
    assert c.operating_point().success


def test_operating_point_maps_fold_case_and_name_what_is_known() -> None:
    op = lib.half_wave_rectifier().operating_point()
    assert op.voltages["OUT"] == op.voltages["out"] and "Out" in op.voltages
    with pytest.raises(
        KeyError, match=r"^'nowhere' is not one of the names here: '0', 'in', 'out'$"
    ):
        op.voltages["nowhere"]
    assert op.currents.get("nothing", 1.5) == 1.5


_NUMBERED = "numbered nodes\nV1 1 0 4\nR1 1 2 1k\nR2 2 0 1k\nD1 2 3 DM\nR3 3 0 1k\n.model DM D\n"


def test_result_maps_take_nodes_as_the_netlist_writes_them() -> None:
    """op.voltages[0] raised "KeyError: '0 is not one of the names here (0,
    in, out)'": ground refused under the number a netlist writes, by a
    message listing it as a name."""
    op = Circuit.from_netlist(_NUMBERED).operating_point()
    assert op.voltages[0] == op.voltages["0"] == op.voltages["GND"] == 0.0
    # the ideal diode conducts: R2 and R3 in parallel under R1
    expected = pytest.approx((4.0, 4.0 / 3.0, 4.0 / 3.0), rel=1e-12)
    assert (op.voltages[1], op.voltages[np.int64(2)], op.voltages[3]) == expected
    assert 0 in op.voltages and 3 in op.voltages and 4 not in op.voltages
    assert op.voltages.get(3) == op.voltages["3"] and op.voltages.get(4, -1.0) == -1.0


@pytest.mark.parametrize("key", [4, slice(0, 2), None, 1.0, ("1", "2"), True, [1], "n9"])
def test_result_maps_name_a_key_that_is_no_name(key) -> None:
    """A slice raised a bare "TypeError: unhashable type: 'slice'"; the
    names were listed unquoted, so "0" read as the number refused."""
    from binlin.circuits import UnknownNameError

    op = Circuit.from_netlist(_NUMBERED).operating_point()
    with pytest.raises(UnknownNameError) as info:
        op.voltages[key]
    assert isinstance(info.value, ProblemError) and isinstance(info.value, KeyError)
    assert str(info.value).startswith(f"{key!r} is not ")
    assert str(info.value).endswith(": '0', '1', '2', '3'")
    assert key not in op.voltages and op.voltages.get(key, "none") == "none"


@pytest.mark.parametrize("zero", [0.0, -0.0, "0", "-0"])
def test_no_signed_zeros_in_the_results(zero) -> None:
    """A 0 V source showed as v(in) = -0.0 (z solves M z = -q)."""
    c = Circuit.from_netlist(
        "V1 in 0 0\nR1 in out 1k\nD1 out 0 DM\nI1 0 out 0\n.model DM D(VF=0.7)\n"
    )
    c.set_value("V1", zero)
    c.set_value("I1", zero)
    op = c.operating_point()
    values = [*op.voltages.values(), *op.currents.values()]
    assert values == [0.0] * len(values) and not np.signbit(values).any()


def test_interpret_refuses_a_solution_of_another_problem():
    c = Circuit.from_netlist("V1 in 0 5\nR1 in out 1k\nD1 out 0 DM\n.model DM D(VF=0.7)\n")
    # four rows like the circuit's MLCP: once read as v(in) = 1 V
    with pytest.raises(ProblemError, match="solution: is of another problem of 4 rows"):
        c.interpret(binlin.solve(binlin.LCP(np.eye(4), [-1.0] * 4)))
    with pytest.raises(ProblemError, match="solution: has 2 rows, this system's problem has 4"):
        c.interpret(binlin.solve(binlin.LCP(np.eye(2), [1.0, 1.0])))
    assert c.interpret(binlin.solve(c)).voltages["out"] == pytest.approx(0.7)


def test_initial_estimate_checks_q():
    c = lib.half_wave_rectifier()
    n = c.to_lcp().n
    with pytest.raises(ProblemError, match=rf"q: expected {n} finite values.*got shape \(1,\)"):
        c.initial_estimate([1.0])


def test_add_diode_checks_the_model_name():
    c = Circuit()
    with pytest.raises(ProblemError, match="model: a diode model's name must be a non-empty"):
        c.add_diode("D1", "b", "0", model=5)
    assert not c.elements


def _divider() -> Circuit:
    c = Circuit.from_netlist("T\nV1 in 0 5\nR1 in a 1k\nD1 a 0 DM\n.model DM D(VF=0.7 RON=0.05)\n")
    c.add_resistor("R2", "a", "0", 1e3)
    return c


@pytest.mark.parametrize("model", ["DM", "dm"])
def test_add_diode_shares_a_model_by_name(model):
    """model= with vf and ron omitted once defined VF=0 RON=0 under that name,
    which clashed with the existing model (so sharing never worked)."""
    c = _divider()
    d2 = c.add_diode("D2", "a", "0", model=model)
    assert d2.model is c["D1"].model and (d2.vf, d2.ron) == (0.7, 0.05)
    # parameters that agree with the model are accepted, others refused
    assert c.add_diode("D3", "a", "0", vf=0.7, model=model).ron == 0.05
    with pytest.raises(
        ProblemError, match=f"D4: model '{model}' is already used by D1 with VF=0.7"
    ):
        c.add_diode("D4", "a", "0", ron=1.0, model=model)
    text = c.to_netlist()
    assert text.count(".model") == 1 and Circuit.from_netlist(text)["D3"].model.ron == 0.05


def test_add_diode_refuses_an_undefined_model():
    """A model name no diode uses, without parameters, silently became an
    ideal diode; as in a netlist, an undefined model is an error."""
    c = _divider()
    with pytest.raises(
        ProblemError, match=r"D2: no diode model named 'ZZ' in the circuit.*vf=\.\., ron=\.\."
    ):
        c.add_diode("D2", "a", "0", model="ZZ")
    assert "D2" not in c
    ideal = c.add_diode("D2", "a", "0", vf=0.0, ron=0.0, model="ZZ")
    assert (ideal.vf, ideal.ron) == (0.0, 0.0)
    assert c.add_diode("D3", "a", "0", vf=0.3, model="D3M").ron == 0.0  # a new model
    assert (c.add_diode("D4", "a", "0").vf, c["D4"].ron) == (0.0, 0.0)  # its own, ideal


@pytest.mark.parametrize(
    ("name", "text", "value"),
    [("R1", "2.2k", 2200.0), ("R1", "1kOhm", 1000.0), ("V1", "5", 5.0), ("V1", "10m", 0.01)],
)
def test_set_value_reads_text_as_the_netlist_does(name, text, value):
    """set_value took "5" (float()) and refused "1k"; text now reads as a
    netlist value, in add_* and a diode's vf/ron too."""
    c = _divider()
    c.set_value(name, text)
    assert c[name].value == value and c[name].line is not None
    c.add_resistor("R3", "in", "0", text.replace("m", "k"))
    assert c.add_diode("D5", "a", "0", vf="0.6", ron="50m").ron == 0.05


@pytest.mark.parametrize(
    ("name", "value", "match"),
    [
        ("R1", "1 k", r"^R1: cannot read resistance '1 k' as a number"),
        ("R1", "inf", r"^R1: cannot read resistance 'inf'"),
        ("R1", -1.0, r"^R1: resistance must be > 0"),
        ("V1", float("nan"), r"^V1: voltage must be finite"),
        ("V1", b"5", r"^V1: voltage must be a number or text \(str\), got b'5'"),
    ],
)
def test_set_value_errors_name_the_element_not_the_netlist_line(name, value, match):
    """The value is the caller's: the message once cited the element's
    netlist line ("line 3 (R1): ...")."""
    c = _divider()
    before = c[name]
    with pytest.raises(ProblemError, match=match):
        c.set_value(name, value)
    assert c[name] is before


@pytest.mark.parametrize("value", [1e-320, 0.0 + 5e-324, 1e308])
def test_resistance_out_of_the_normal_range_is_refused_naming_the_resistor(value):
    with pytest.raises(ProblemError, match="R1: resistance .* is out of range"):
        Circuit().add_resistor("R1", "a", "0", value)


@pytest.mark.parametrize("make", ["resistor", "source", "vf"])
def test_a_boolean_is_not_a_value(make):
    c = Circuit()
    with pytest.raises(ProblemError, match="must be a number, got the boolean True"):
        if make == "resistor":
            c.add_resistor("R1", "a", "0", True)
        elif make == "source":
            c.add_voltage_source("V1", "a", "0", True)
        else:
            c.add_diode("D1", "a", "0", vf=True)


@pytest.mark.parametrize(
    ("build", "label"),
    [
        (lambda v: Resistor("R1", "a", "0", v), "R1: resistance"),
        (lambda v: VoltageSource("V1", "a", "0", v), "V1: voltage"),
        (lambda v: CurrentSource("I1", "a", "0", v), "I1: current"),
        (lambda v: binlin.circuits.DiodeModel("DM", vf=v), "DM: VF"),
        (lambda v: binlin.circuits.DiodeModel("DM", ron=v), "DM: RON"),
        (lambda v: Circuit().add_diode("D1", "a", "0", vf=v), "D1_model: VF"),
        (lambda v: _divider().set_value("R1", v), "R1: resistance"),
    ],
)
@pytest.mark.parametrize("make", [np.complex128, np.complex64, complex, np.asarray])
def test_a_complex_value_is_refused_not_cut_to_its_real_part(build, label, make):
    """float() on a numpy complex scalar dropped the imaginary part with only
    a ComplexWarning: R1 = 1e3 + 1e3j ohm became 1 kohm. A value is a real
    number; a zero imaginary part is the real number itself."""
    with pytest.raises(
        ProblemError, match=rf"^{label}: must be a number \(binlin's models are real\)"
    ):
        build(make(0.7 + 0.7j))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        build(make(0.7 + 0j))  # no imaginary part: the number 0.7, without a warning


def test_an_exactly_real_complex_value_is_its_real_part():
    assert Resistor("R1", "a", "0", np.complex128(2.2e3)).value == 2200.0
    assert VoltageSource("V1", "a", "0", np.float32(2.5)).value == 2.5
    assert Resistor("R1", "a", "0", "2.2k").value == 2200.0  # text still reads as a netlist


@pytest.mark.parametrize(
    ("call", "where"),
    [
        (lambda c: c.add_resistor("R9", "out", None, 100), r"R9: n2 \(the second node\)"),
        (lambda c: c.add_resistor("R9", 7, "out", 100), r"R9: n1 \(the first node\)"),
        (lambda c: c.add_voltage_source("V9", None, "0", 1), r"V9: n1 \(the positive node\)"),
        (lambda c: c.add_current_source("I9", "a", "", 1), r"I9: n2 \(the negative node\)"),
        (lambda c: c.add_diode("D9", "a b", "0"), r"D9: n1 \(the anode\)"),
        (lambda c: c.add_diode("D9", "a", ["0"]), r"D9: n2 \(the cathode\)"),
    ],
)
def test_a_bad_node_is_named_with_its_role(call, where):
    """The message said "a node name must be ..." without saying which of
    the two nodes."""
    with pytest.raises(ProblemError, match=rf"^{where}: a node name must be a non-empty string"):
        call(Circuit())


@pytest.mark.parametrize("line", ["abc", -3, 0, 1.0, True, np.bool_(True), [3]])
@pytest.mark.parametrize(
    "build",
    [
        lambda line: Resistor("R1", "a", "0", 1.0, line),
        lambda line: Diode("D1", "a", "0", binlin.circuits.DiodeModel("DM"), line),
        lambda line: binlin.circuits.DiodeModel("DM", line=line),
    ],
)
def test_an_element_line_is_a_positive_integer(build, line):
    """line="abc" was stored, then printed in messages as "line abc (R1): ..."."""
    with pytest.raises(ProblemError, match=r"^(R1|D1|DM): line: must be an integer >= 1"):
        build(line)


def test_an_element_line_is_kept_as_an_int():
    r = Resistor("R1", "a", "0", 1.0, np.int64(3))
    assert r.line == 3 and type(r.line) is int
    assert Resistor("R1", "a", "0", 1.0).line is None


def test_a_solved_circuit_pickles_and_copies():
    # its leaky check keeps a sparse LU (a SuperLU, which cannot be pickled)
    # as a cache: dropped from the state, rebuilt when next needed
    import copy
    import pickle

    c = Circuit("rect")
    c.add_voltage_source("V1", "in", "0", 5.0)
    c.add_diode("D1", "in", "out")
    c.add_resistor("R1", "out", "0", 1e3)
    op = c.operating_point()
    for other in (pickle.loads(pickle.dumps(c)), copy.deepcopy(c)):
        again = other.operating_point()
        assert again.success and again.voltages["out"] == op.voltages["out"]
