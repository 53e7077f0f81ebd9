"""DC sweeps: every step equals an independent operating point, warm starts
save pivots, the progress bar and the plot helper."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest

from binlin import ParameterError, ProblemError, SolveError
from binlin.circuits import Circuit, DCSweep
from binlin.circuits import library as lib
from binlin.circuits.sweep import ProgressBar


def independent_points(circuit: Circuit, source: str, values: np.ndarray):
    points = []
    for x in values:
        c = Circuit.from_netlist(circuit.to_netlist())
        c.set_value(source, float(x))
        points.append(c.operating_point())
    return points


@pytest.mark.parametrize(
    ("make", "source", "values"),
    [
        (lambda: lib.half_wave_rectifier(), "V1", np.linspace(-3, 3, 25)),
        (lambda: lib.diode_clamp(), "V1", np.linspace(-10, 10, 21)),
        (lambda: lib.diode_clamp(), "V2", np.linspace(-1, 6, 15)),
        (lambda: lib.or_gate(), "VIN2", np.linspace(-2, 8, 21)),
        (lambda: lib.diode_ladder(50), "V1", np.linspace(0, 40, 21)),
        (lambda: lib.random_network(5, n_nodes=15, n_diodes=10), "V1", np.linspace(-10, 10, 21)),
        (
            lambda: lib.random_network(6, n_nodes=15, n_diodes=10, ideal=True),
            "I1",
            np.linspace(-0.02, 0.02, 21),
        ),
    ],
)
def test_sweep_equals_independent_points(make, source: str, values: np.ndarray) -> None:
    c = make()
    sweep = c.dc_sweep(source, values)
    assert isinstance(sweep, DCSweep) and len(sweep) == values.size
    refs = independent_points(c, source, values)
    volts, amps, states = sweep.voltages, sweep.currents, sweep.diode_states
    for k, ref in enumerate(refs):
        assert sweep[k].success
        vscale = max(abs(x) for x in ref.voltages.values()) or 1.0
        iscale = max(abs(x) for x in ref.currents.values()) or 1.0
        for node, x in ref.voltages.items():
            assert volts[node][k] == pytest.approx(x, abs=1e-9 * vscale)
        for name, x in ref.currents.items():
            assert amps[name][k] == pytest.approx(x, abs=1e-9 * iscale)
        for name, s in ref.diode_states.items():
            # a diode exactly at its threshold may sit in either branch
            if abs(ref.currents[name]) > 1e-9 * iscale:
                assert states[name][k] == s
    if source.upper().startswith("I"):
        np.testing.assert_array_equal(amps[source], values)  # the swept value, reported


def test_bridge_sweep_unique_quantities() -> None:
    # in the dead zone |v| < 2 VF the floating load nodes are not unique, so
    # compare what is: the load voltage and every current
    c = lib.bridge_rectifier(vf=0.7, ron=0.05)
    values = np.linspace(-10, 10, 41)
    sweep = c.dc_sweep("V1", values)
    refs = independent_points(c, "V1", values)
    vout = sweep.voltages["p"] - sweep.voltages["n"]
    for k, ref in enumerate(refs):
        assert vout[k] == pytest.approx(ref.voltages["p"] - ref.voltages["n"], abs=1e-12)
        for name, x in ref.currents.items():
            assert sweep.currents[name][k] == pytest.approx(x, abs=1e-12)
    expected = np.maximum(np.abs(values) - 1.4, 0.0) * 1e3 / (1e3 + 1.0 + 0.1)
    np.testing.assert_allclose(vout, expected, atol=1e-12)


def test_warm_start_saves_pivots() -> None:
    c = lib.diode_ladder(50)
    values = np.linspace(0, 40, 41)
    warm = c.dc_sweep("V1", values)
    cold = c.dc_sweep("V1", values, warm_start=False)
    # between close steps at most a diode or two changes state
    assert warm.iterations.sum() < cold.iterations.sum()
    assert warm.iterations[1:].max() <= 3
    np.testing.assert_allclose(warm.voltages["n1"], cold.voltages["n1"], atol=1e-12)


def test_progress_bar(capsys: pytest.CaptureFixture[str]) -> None:
    c = lib.half_wave_rectifier()
    c.dc_sweep("V1", np.linspace(0, 1, 5), progress=True)
    err = capsys.readouterr().err
    assert "dc_sweep V1" in err and "5/5" in err and err.endswith("\n")
    c.dc_sweep("V1", np.linspace(0, 1, 5), progress=False)
    assert capsys.readouterr().err == ""
    buf = io.StringIO()
    bar = ProgressBar(3, "x", stream=buf, width=3)
    bar.update(3)
    bar.close()
    assert buf.getvalue() == "\rx [###] 3/3 \n"


def test_sweep_bad_input() -> None:
    c = lib.half_wave_rectifier()
    with pytest.raises(ProblemError, match="sweep a V or I source"):
        c.dc_sweep("RL", [1.0])
    with pytest.raises(ProblemError, match="^source: 'V9' is not an element"):
        c.dc_sweep("V9", [1.0])
    with pytest.raises(ParameterError, match="values"):
        c.dc_sweep("V1", [])
    with pytest.raises(ParameterError, match="values"):
        c.dc_sweep("V1", [1.0, np.nan])


@pytest.mark.parametrize(
    ("source", "text", "numbers"),
    [
        ("V1", ["1k", "2", "-3.5V", "10m"], [1e3, 2.0, -3.5, 1e-2]),
        ("V1", np.array(["5", "2.2meg"]), [5.0, 2.2e6]),
        ("V1", ["1", 2, np.float32(0.5), np.complex128(3.0)], [1.0, 2.0, 0.5, 3.0]),
        ("I1", ("2m", "-4u", 0), [2e-3, -4e-6, 0.0]),
    ],
)
def test_sweep_reads_values_as_set_value_does(source, text, numbers) -> None:
    """dc_sweep("V1", ["1k", "2"]) was refused with "could not convert string
    to float: np.str_('1k')" although set_value reads "1k"."""
    c = Circuit.from_netlist("V1 in 0 1\nR1 in a 1k\nI1 0 a 1m\nD1 a 0 DM\n.model DM D(VF=0.7)\n")
    sweep = c.dc_sweep(source, text)
    np.testing.assert_array_equal(sweep.values, numbers)
    for x, point in zip(text, sweep.points, strict=True):
        c.set_value(source, x)
        assert point.voltages == c.operating_point().voltages


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ([1.0, True], r"values\[1\]: V1: voltage: must be a number, got the boolean True"),
        (["1k", "one"], r"values\[1\]: V1: cannot read voltage 'one' as a number"),
        ([b"1"], r"values\[0\]: V1: voltage must be a number or text"),
        ([1 + 1j], r"values\[0\]: V1: voltage: .*non-zero imaginary part"),
        ([1.0, np.nan], r"values\[1\]: V1: voltage must be finite, got nan"),
        (["1", "1e999"], r"values\[1\]: V1: voltage must be finite, got inf"),
        ([[1.0, 2.0], [3.0]], r"values\[0\]: V1: voltage: must be a number, got \[1.0, 2.0\]"),
        ([np.ones((2, 2)), np.ones((2, 3))], r"values: cannot be read as a sequence"),
        ([], r"values: need at least one value"),
    ],
)
def test_sweep_names_the_value_it_refuses(values, match) -> None:
    """A boolean value was read as 1 (set_value refuses it)."""
    with pytest.raises(ParameterError, match=f"^{match}"):
        lib.half_wave_rectifier().dc_sweep("V1", values)


def test_sweep_maps_are_keyed_by_name() -> None:
    """sweep.voltages[:3], as if a 2-D array of steps, raised a bare
    "TypeError: unhashable type: 'slice'"."""
    from binlin.circuits import UnknownNameError

    sweep = lib.half_wave_rectifier().dc_sweep("V1", [-1.0, 0.0, 1.0, 2.0])
    np.testing.assert_array_equal(sweep.voltages["in"], sweep.values)
    np.testing.assert_array_equal(sweep.voltages[0], np.zeros(4))  # ground, as in a netlist
    for table in (sweep.voltages, sweep.currents, sweep.diode_states):
        with pytest.raises(
            UnknownNameError,
            match=r"^slice\(None, 3, None\) is not a name.*"
            r"the names here: .*take steps from it .* or from the sweep \(sweep\[i:j\]\)$",
        ):
            table[:3]
    with pytest.raises(
        UnknownNameError, match=r"^'nope' is not one of the names here: '0', 'in', 'out'$"
    ):
        sweep.voltages["nope"]


def test_sweep_has_no_signed_zeros() -> None:
    """A step at 0 V showed v(in) = -0.0: array([-0., 1., 2.])."""
    c = Circuit.from_netlist("V1 in 0 5\nR1 in out 1k\nD1 out 0 DM\n.model DM D(VF=0.7)\n")
    sweep = c.dc_sweep("V1", [0.0, 1.0, 2.0])
    for table in (sweep.voltages, sweep.currents):
        for name, x in table.items():
            assert (x[0] == 0.0) and not np.signbit(x[x == 0.0]).any(), name


def test_sweep_repr_is_short() -> None:
    """A 201-step sweep's repr printed all 201 values over 23 lines."""
    long = lib.half_wave_rectifier().dc_sweep("V1", np.linspace(-10, 10, 201))
    assert repr(long) == (
        "DCSweep(source='V1', values=[-10. ,  -9.9,  -9.8, ...,   9.8,   9.9,  10. ], "
        "steps=201, unverified=0)"
    )
    short = lib.half_wave_rectifier().dc_sweep("V1", [0.0, 1.5, 3.0])
    assert repr(short) == "DCSweep(source='V1', values=[0. , 1.5, 3. ], steps=3, unverified=0)"


@pytest.mark.parametrize("values", [[[1.0, 2.0], [3.0, 4.0]], 3.0, np.ones((3, 1))])
def test_sweep_values_must_be_one_dimensional(values) -> None:
    """A 2-D values was flattened into one sweep in silence."""
    with pytest.raises(ParameterError, match=r"values: expected a 1-D sequence .*got shape"):
        lib.half_wave_rectifier().dc_sweep("V1", values)


def test_a_step_out_of_range_says_how_many_there_are() -> None:
    sweep = lib.half_wave_rectifier().dc_sweep("V1", [1.0, 2.0, 3.0])
    assert sweep[-1] is sweep.points[2] and len(list(sweep)) == 3
    with pytest.raises(IndexError, match=r"^step 3: the sweep has 3 steps \(0\.\.2"):
        sweep[3]


def test_plot_sweep(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    sweep = lib.bridge_rectifier().dc_sweep("V1", np.linspace(-5, 5, 11))
    out = tmp_path / "bridge.png"
    fig = sweep.plot(signals=[("p", "n"), "s", "i(RL)"], title="bridge", filename=str(out))
    assert out.stat().st_size > 1000
    assert len(fig.axes) == 2  # the signals and the diode states
    import matplotlib.pyplot as plt

    plt.close(fig)
    with pytest.raises(ProblemError, match="signals"):
        sweep.plot(signals=["nowhere"])
    with pytest.raises(ParameterError, match="states: expected True or False"):
        sweep.plot(states="no")
    plt.close("all")


def test_progress_default_is_quiet_off_a_terminal(capsys: pytest.CaptureFixture[str]) -> None:
    # 120 steps would show the bar on a terminal; captured stderr is not one
    lib.half_wave_rectifier().dc_sweep("V1", np.linspace(-1, 1, 120))
    assert capsys.readouterr().err == ""


def test_steps_share_one_factorisation_while_the_diodes_keep_their_states(monkeypatch) -> None:
    from binlin.engine.fresh import FreshFactor
    from binlin.engine.updating import ActiveSetFactor

    made = []
    for cls in (FreshFactor, ActiveSetFactor):
        original = cls.reset
        monkeypatch.setattr(
            cls, "reset", lambda self, active, _o=original: (made.append(1), _o(self, active))[1]
        )
    c = lib.bridge_rectifier(vf=0.7, ron=0.05)
    values = np.linspace(-10, 10, 41)
    sweep = c.dc_sweep("V1", values)
    states = np.array([sweep.diode_states[d] for d in ("D1", "D2", "D3", "D4")])
    changes = int(np.count_nonzero((states[:, 1:] != states[:, :-1]).any(axis=0)))
    # one factorisation to begin, one per pivot, one per step that starts
    # from new states: none for the steps in between
    assert 0 < changes and len(made) <= 1 + int(sweep.iterations.sum()) + changes < values.size // 2
    # a method other than "auto" solves every step on its own, to the same answer
    made.clear()
    alone = c.dc_sweep("V1", values, method="factor")
    assert len(made) >= values.size
    np.testing.assert_allclose(alone.currents["RL"], sweep.currents["RL"], atol=1e-12)
    with pytest.raises(ParameterError, match="colour"):
        c.dc_sweep("V1", values, colour="red")


@pytest.mark.parametrize("vin", [1.4000001, 1.4, 1.5, 0.5])
def test_sweep_states_equal_the_operating_point_at_the_same_value(vin: float) -> None:
    # the circuit's own source (100 V) must not set the "no current" floor of a
    # step at about the diodes' threshold (two VF = 0.7 V drops)
    sweep = lib.bridge_rectifier(vin=100.0).dc_sweep("V1", [vin])
    op = lib.bridge_rectifier(vin=vin).operating_point()
    assert dict(sweep[0].diode_states) == dict(op.diode_states)


@pytest.mark.parametrize("option", ["init", "problem"])
def test_sweep_refuses_the_options_it_sets_itself(option: str) -> None:
    with pytest.raises(ParameterError, match=f"{option}: dc_sweep sets it itself"):
        lib.bridge_rectifier().dc_sweep("V1", [1.0], **{option: None})


def test_operating_point_refuses_another_problem() -> None:
    c = lib.bridge_rectifier()
    with pytest.raises(ParameterError, match="problem: operating_point solves the circuit's own"):
        c.operating_point(problem=c.to_lcp())


@pytest.mark.parametrize(
    "signal", [("p", "zz"), ("zz", "p"), ("p", ["n"]), "zz"], ids=["second", "first", "list", "str"]
)
def test_plot_names_an_unknown_node(signal) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweep = lib.bridge_rectifier().dc_sweep("V1", [-1.0, 1.0])
    bad = "['n']" if isinstance(signal, tuple) and signal[1] == ["n"] else "'zz'"
    try:
        with pytest.raises(ProblemError, match=f"signals: .*{re.escape(bad)}.* not a node"):
            sweep.plot(signals=[signal])
    finally:
        plt.close("all")


@pytest.mark.parametrize(
    ("text", "source", "values"),
    [
        ("I1 0 a 1\nI2 0 a 1e-12\nR1 a 0 1k\n", "I1", [0.0, 1e-3, -1.0, 3.0]),
        ("V1 a 0 1\nR1 a b 1k\nV2 b 0 1e-12\nR2 b 0 1k\nI1 0 b 1e-15\n", "V1", [0.0, 1e-9, 7.0]),
        ("I1 0 a 1e-12\nI2 0 a 1\nR1 a 0 1k\nD1 0 a DI\n.model DI D\n", "i2", [0.0, -2.0, 2.0]),
    ],
)
def test_sweep_steps_are_exactly_the_circuit_with_that_value(text, source, values) -> None:
    # a step's q is assembled from the values, not shifted from the circuit's
    # q (1 + 1e-12 - 1 lost the small injection's digits)
    sweep = Circuit.from_netlist(text).dc_sweep(source, values)
    for x, point in zip(values, sweep.points, strict=True):
        fresh = Circuit.from_netlist(text)
        fresh.set_value(source, x)
        np.testing.assert_array_equal(point.solution.problem.q, fresh.to_lcp().q)
        op = fresh.operating_point()
        for node, v in op.voltages.items():
            assert point.voltages[node] == pytest.approx(v, rel=1e-12, abs=1e-300)


def test_a_small_injection_beside_the_swept_source_is_kept() -> None:
    c = Circuit.from_netlist("I1 0 a 1\nI2 0 a 1e-12\nR1 a 0 1k\n")
    assert c.dc_sweep("I1", [0.0])[0].voltages["a"] == pytest.approx(1e-9, rel=1e-12)


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("warm_start", "no"),
        ("warm_start", None),
        ("progress", "yes"),
        ("progress", 1),
        ("throw", "no"),
    ],
)
def test_sweep_flags_must_be_bools(option: str, value) -> None:
    c = lib.half_wave_rectifier()
    with pytest.raises(ParameterError, match=f"{option}: expected True or False"):
        c.dc_sweep("V1", [1.0], **{option: value})


def test_sweep_flags_take_numpy_bools() -> None:
    c = Circuit.from_netlist("I1 a 0 0\nR1 b 0 1k\nD1 a b DM\n.model DM D\n")
    sweep = c.dc_sweep("I1", [-1e-3, 2e-3], warm_start=np.False_, progress=None, throw=np.False_)
    assert sweep[0].success and not sweep[1].success


def test_a_failed_step_names_its_proof_with_the_step_value() -> None:
    # the circuit's own I1 is 0; the proof at the step holds the swept 2 mA
    c = Circuit.from_netlist("I1 a 0 0\nR1 b 0 1k\nD1 a b DM\n.model DM D\n")
    for method in ("auto", "factor"):
        with pytest.raises(SolveError, match=r"dc_sweep step 1 \(I1 = 0.002\): ") as info:
            c.dc_sweep("I1", [-1e-3, 2e-3], method=method)
        assert "the circuit has no DC solution: I1 draws 0.002 A out of node a" in str(info.value)
    c = Circuit.from_netlist("V1 a 0 0\nR1 a 0 1k\nD1 a b DM\nV2 b 0 0.5\n.model DM D(VF=0.2)\n")
    with pytest.raises(SolveError, match="V1, V2 force 2.5 V across D1"):
        c.dc_sweep("V1", [0.0, 3.0])


def test_the_sweep_method_shows_its_options_as_the_sweep_function_does() -> None:
    # help(circuit.dc_sweep) and inspect.signature must show the options:
    # the same keyword-only names and defaults as binlin.circuits.dc_sweep
    import inspect

    from binlin.circuits import dc_sweep

    method = inspect.signature(Circuit.dc_sweep).parameters
    function = inspect.signature(dc_sweep).parameters
    assert list(method)[1:] == list(function)[1:]
    for name in ("method", "tol", "warm_start", "progress", "throw"):
        assert method[name].kind is inspect.Parameter.KEYWORD_ONLY
        assert method[name].default == function[name].default
    assert method["options"].kind is inspect.Parameter.VAR_KEYWORD


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"warm_start": False},
        {"method": "factor", "tol": 1e-10},
        {"max_iter": 50, "policy": "block"},
    ],
)
def test_the_sweep_method_passes_its_options_on(options: dict) -> None:
    from binlin.circuits import dc_sweep

    c = lib.bridge_rectifier(vf=0.7, ron=0.05)
    values = np.linspace(-5, 5, 11)
    by_method = c.dc_sweep("V1", values, **options)
    by_function = dc_sweep(c, "V1", values, **options)
    np.testing.assert_array_equal(by_method.iterations, by_function.iterations)
    assert by_method.methods == by_function.methods
    np.testing.assert_allclose(by_method.currents["RL"], by_function.currents["RL"], atol=0.0)
    tol = options.get("tol", 1e-9)
    assert all(p.solution.certificate.tol == tol for p in by_method.points)


def agg_pyplot():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def strictly_monotone(values) -> bool:
    d = np.diff(values)
    return bool(np.all(d > 0) or np.all(d < 0))


@pytest.mark.parametrize(
    "values",
    [
        [0.0, 2.0, 1.0, 3.0, 0.0],
        [-2.0, -1.0, 0.0, 1.0, 2.0, -1.0, 0.0, -3.0],
        [1.0, 1.0, 2.0, 2.0, -2.0],
        np.random.default_rng(0).permutation(np.linspace(-3.0, 3.0, 13)),
        np.linspace(3.0, -3.0, 13),
        np.geomspace(0.1, 5.0, 9),
        [2.0],
    ],
    ids=["back", "jumps", "repeats", "random", "down", "uneven", "one"],
)
def test_plot_draws_each_step_at_its_own_place(values) -> None:
    """Cells between midpoints in sweep order overlapped when the values
    turned back, and later steps painted over earlier ones."""
    plt = agg_pyplot()
    values = np.asarray(values, dtype=float)
    sweep = lib.bridge_rectifier(vf=0.7, ron=0.05).dc_sweep("V1", values)
    fig = sweep.plot(signals=[("p", "n"), "i(RL)"])
    try:
        monotone = strictly_monotone(values)
        where = values if monotone else np.arange(values.size)
        for line, y in zip(
            fig.axes[0].lines,
            [sweep.voltages["p"] - sweep.voltages["n"], sweep.currents["RL"]],
            strict=True,
        ):
            np.testing.assert_array_equal(line.get_xdata(), where)
            np.testing.assert_array_equal(line.get_ydata(), y)
        # the values themselves, step by step, only when they are not the x axis
        assert len(fig.axes) == (2 if monotone else 3)
        if not monotone:
            np.testing.assert_array_equal(fig.axes[1].lines[0].get_ydata(), values)
            assert fig.axes[-1].get_xlabel() == "step"
        mesh = fig.axes[-1].collections[0]
        edges = mesh.get_coordinates()[0, :, 0]
        lo, hi = np.minimum(edges[:-1], edges[1:]), np.maximum(edges[:-1], edges[1:])
        drawn = np.asarray(mesh.get_array()).reshape(4, values.size)
        for k, x in enumerate(where):
            # step k's place lies in step k's cell and in no other
            np.testing.assert_array_equal(np.flatnonzero((lo < x) & (x < hi)), [k])
            for row, name in enumerate(sweep.diode_states):
                assert drawn[row, k] == (sweep.diode_states[name][k] == "on")
    finally:
        plt.close("all")


REVERSE_FED = "I1 0 a 1m\nD1 0 a DI\n.model DI D(VF=0.5 RON=1)\n"  # no DC solution for I1 > 0


@pytest.mark.parametrize("method", ["auto", "lemke", "factor"])
def test_unverified_steps_are_not_points_of_the_sweep(method: str) -> None:
    """throw=False stacked the iterate of a step with no DC solution into the
    arrays like an operating point (lemke: v(a) = -0.499 V continuing the
    trend)."""
    from binlin import Status

    c = Circuit.from_netlist(REVERSE_FED)
    values = [-2e-3, -1e-3, 0.0, 1e-3, 2e-3, -1e-3]
    sweep = c.dc_sweep("I1", values, throw=False, method=method)
    ok = np.array([True, True, True, False, False, True])
    np.testing.assert_array_equal(sweep.success, ok)
    for table in (sweep.voltages, sweep.currents):
        for name, x in table.items():
            assert np.isnan(x[~ok]).all() and np.isfinite(x[ok]).all(), name
    np.testing.assert_array_equal(sweep.voltages["a"][ok], [-0.502, -0.501, -0.5, -0.501])
    np.testing.assert_array_equal(
        sweep.diode_states["D1"], ["on", "on", "off"] + 2 * ["unverified"] + ["on"]
    )
    for k in (3, 4):  # each step keeps its own record
        point = sweep[k]
        assert not point.success and point.solution.status is Status.INFEASIBLE
        assert point.solution.infeasibility is not None and np.isfinite(point.voltages["a"])
    assert repr(sweep).endswith("steps=6, unverified=2)")
    assert repr(c.dc_sweep("I1", values[:3])).endswith("steps=3, unverified=0)")


@pytest.mark.parametrize(
    "values", [[-2e-3, -1e-3, 0.0, 1e-3, 2e-3], [0.0, 1e-3, -1e-3, 2e-3, -2e-3]]
)
def test_plot_shades_the_unverified_steps(values) -> None:
    plt = agg_pyplot()
    sweep = Circuit.from_netlist(REVERSE_FED).dc_sweep("I1", values, throw=False)
    failed = ~sweep.success
    assert failed.sum() == 2
    fig = sweep.plot(signals=["a"])
    try:
        ax = fig.axes[0]
        x = ax.lines[0].get_xdata()
        assert np.isnan(ax.lines[0].get_ydata()[failed]).all()
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        assert "no verified operating point (2 steps)" in texts
        for panel in fig.axes:
            to_data = panel.transData.inverted()
            spans = [
                to_data.transform(p.get_transform().transform(p.get_path().vertices))[:, 0]
                for p in panel.patches
            ]
            shaded = np.array([any(s.min() < xk < s.max() for s in spans) for xk in x])
            np.testing.assert_array_equal(shaded, failed)
        cells = fig.axes[-1].collections[0].get_array()
        np.testing.assert_array_equal(np.ma.getmaskarray(cells).ravel(), failed)
    finally:
        plt.close("all")


@pytest.mark.parametrize("index", [1.0, "1", [0, 1], None, True, np.float64(0.0)])
def test_a_step_index_must_be_an_integer_or_a_slice(index) -> None:
    sweep = lib.half_wave_rectifier().dc_sweep("V1", [0.0, 1.0, 2.0])
    with pytest.raises(ParameterError, match=rf"^index: {re.escape(repr(index))} is not a step"):
        sweep[index]


def test_a_slice_of_a_sweep_is_a_sweep() -> None:
    sweep = Circuit.from_netlist(REVERSE_FED).dc_sweep(
        "I1", [-2e-3, -1e-3, 0.0, 1e-3, 2e-3], throw=False
    )
    for index in (slice(1, 4), slice(None, None, -2), slice(-2, None)):
        part = sweep[index]
        assert isinstance(part, DCSweep) and part.source == "I1"
        assert part.points == sweep.points[index]
        np.testing.assert_array_equal(part.values, sweep.values[index])
        np.testing.assert_array_equal(part.voltages["a"], sweep.voltages["a"][index])
        np.testing.assert_array_equal(part.success, sweep.success[index])
    assert sweep[np.int64(1)] is sweep.points[1]
    with pytest.raises(
        ParameterError, match=r"index: slice\(7, None, None\) selects none of the sweep's 5"
    ):
        sweep[7:]


@pytest.mark.parametrize("circuit", [None, {"V1": 1.0}, ["V1"], "V1 a 0 1"])
def test_dc_sweep_refuses_what_is_not_a_circuit(circuit) -> None:
    """dc_sweep(None, ...) raised "'NoneType' object is not subscriptable", a
    dict KeyError, a list IndexError."""
    from binlin.circuits import dc_sweep

    with pytest.raises(ProblemError, match=r"^circuit: expected a binlin.circuits.Circuit"):
        dc_sweep(circuit, "V1", [1.0])


@pytest.mark.parametrize(
    "method", [np.array("auto"), np.array([]), np.array(["auto", "lemke"]), None]
)
def test_dc_sweep_method_is_a_method_name(method) -> None:
    """A method held in a numpy array met `method == "auto"` first: numpy's
    "truth value of an array is ambiguous" ValueError."""
    with pytest.raises(ParameterError, match=r"^method: unknown method"):
        lib.half_wave_rectifier().dc_sweep("V1", [1.0], method=method)


def test_plot_sweep_checks_its_arguments(tmp_path) -> None:
    """A sweep of None gave AttributeError, signals=True "'bool' object is
    not iterable", filename=True "no attribute 'write'", an array title the
    truth-value ValueError; a single signal as a str was read letter by
    letter."""
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from binlin.circuits import plot_sweep

    sweep = lib.half_wave_rectifier().dc_sweep("V1", [0.0, 1.0, 2.0])
    for bad in (None, sweep.points[0], [sweep]):
        with pytest.raises(ProblemError, match=r"^sweep: expected a DCSweep"):
            plot_sweep(bad)
    for bad in (True, 1.5, object()):
        with pytest.raises(ParameterError, match=r"^signals: give a signal or a sequence"):
            plot_sweep(sweep, signals=bad)
    for bad in (np.array(["t"]), np.array([]), 3, True):
        with pytest.raises(ParameterError, match=r"^title: must be a str or None"):
            plot_sweep(sweep, title=bad)
    for bad in (True, 0, 1.5, np.array([])):
        with pytest.raises(ParameterError, match=r"^filename: give a path"):
            plot_sweep(sweep, filename=bad)
    assert plt.get_fignums() == []  # refused before a figure was made
    name = next(node for node in sweep.voltages if node != "0")
    fig = plot_sweep(sweep, signals=name, filename=tmp_path / "one.png")
    assert [line.get_label() for line in fig.axes[0].lines] == [f"v({name})"]
    assert (tmp_path / "one.png").stat().st_size > 1000
    plt.close("all")


@pytest.mark.parametrize("source", [None, 1.5, np.array(["V1"]), "V9"])
def test_dc_sweep_names_the_source_argument(source) -> None:
    """dc_sweep(source=None) said "None: no element of that name in the
    circuit", naming the value, not the argument."""
    with pytest.raises(
        ProblemError, match=r"^source: .* is not an element of the circuit; .*\(V1\)"
    ):
        lib.half_wave_rectifier().dc_sweep(source, [1.0])
