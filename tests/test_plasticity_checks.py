"""Argument checks of the plasticity API: the closed forms, the two LCP
forms, TrussSystem, the load factor, the truss's flags and the options of
Truss.solve."""

import warnings

import numpy as np
import pytest

import binlin
from binlin.plasticity import (
    Truss,
    TrussSystem,
    box_form,
    multiplier_form,
    three_bar_collapse_load,
    three_bar_elastic_forces,
    three_bar_first_yield_load,
    three_bar_truss,
    wire_net,
)
from binlin.plasticity.closed_forms import (
    three_bar_collapse_deflection,
    three_bar_first_yield_deflection,
)

TH, L, A, E, SY = 0.5, 1.0, 1e-4, 2e11, 2.5e8
LOAD = {0: (0.0, -5e4)}


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: three_bar_first_yield_deflection(L, 0.0, SY), "E"),
        (lambda: three_bar_first_yield_deflection(-1.0, E, SY), "length"),
        (lambda: three_bar_first_yield_deflection(L, E, np.inf), "yield_stress"),
        (lambda: three_bar_first_yield_deflection(L, True, SY), "E"),
        (lambda: three_bar_collapse_deflection(TH, L, 0.0, SY), "E"),
        (lambda: three_bar_collapse_deflection(TH, np.nan, E, SY), "length"),
        (lambda: three_bar_collapse_deflection(TH, L, E, -SY), "yield_stress"),
        (lambda: three_bar_collapse_load(TH, -1e-4, SY), "area"),
        (lambda: three_bar_collapse_load(TH, A, 0.0), "yield_stress"),
        (lambda: three_bar_first_yield_load(TH, A, -SY), "yield_stress"),
        (lambda: three_bar_first_yield_load(TH, "1e-4", SY), "area"),
        (lambda: three_bar_elastic_forces(np.nan, TH), "P"),
        (lambda: three_bar_elastic_forces(np.inf, TH), "P"),
        (lambda: three_bar_elastic_forces(True, TH), "P"),
        (lambda: three_bar_elastic_forces("1", TH), "P"),
        (lambda: three_bar_collapse_load(TH, 1e300, 1e300), "area, yield_stress"),
        (lambda: three_bar_first_yield_deflection(1e-200, 1e200, 1e-200), "length, E"),
    ],
)
def test_closed_forms_name_a_bad_argument(call, name):
    with pytest.raises(binlin.ParameterError, match=f"^{name}"):
        call()


@pytest.mark.parametrize("theta", [0.0, np.pi / 2, np.nan])
def test_closed_forms_still_check_the_angle(theta):
    for call in (
        lambda: three_bar_collapse_load(theta, A, SY),
        lambda: three_bar_first_yield_load(theta, A, SY),
        lambda: three_bar_collapse_deflection(theta, L, E, SY),
        lambda: three_bar_elastic_forces(1.0, theta),
    ):
        with pytest.raises(binlin.ParameterError, match="theta"):
            call()


def test_closed_forms_of_good_arguments():
    c = np.cos(TH)
    assert three_bar_first_yield_load(TH, A, SY) == pytest.approx(SY * A * (1 + 2 * c**3))
    assert three_bar_collapse_load(TH, A, SY) == pytest.approx(SY * A * (1 + 2 * c))
    assert three_bar_first_yield_deflection(L, E, SY) == pytest.approx(SY * L / E)
    assert three_bar_collapse_deflection(TH, L, E, SY) == pytest.approx(SY * L / (E * c**2))
    # either sign of the load, and an array of angles
    N = three_bar_elastic_forces(-1e4, TH)
    assert N[1] == N[2] == pytest.approx(N[0] * c**2)
    assert N[0] + 2 * c * N[1] == pytest.approx(-1e4)
    Pc = three_bar_collapse_load(np.array([0.3, 0.5]), A, SY)
    assert Pc.shape == (2,) and Pc[1] == pytest.approx(three_bar_collapse_load(0.5, A, SY))


@pytest.mark.parametrize("form", [box_form, multiplier_form])
def test_the_forms_accept_a_list_of_loads(form):
    t = three_bar_truss(TH)
    P = t.load_vector(LOAD)
    a, b = form(t, list(P)), form(t, P)
    assert np.array_equal(a.problem().q, b.problem().q)


@pytest.mark.parametrize("form", [box_form, multiplier_form])
@pytest.mark.parametrize(
    "truss, P, match",
    [
        ("x", np.zeros(2), "truss: must be a binlin.plasticity.Truss"),
        (None, np.zeros(2), "truss: must be a binlin.plasticity.Truss"),
        (..., np.zeros(5), r"P: expected shape \(2,\)"),
        (..., np.zeros((2, 1)), r"P: expected shape \(2,\)"),
        (..., np.array([np.nan, 0.0]), "P: not finite at free degree of freedom 0"),
        (..., [0.0, np.inf], "P: not finite at free degree of freedom 1"),
        (..., [True, False], "P: must be loads"),
        (..., ["a", "b"], "P: cannot be read"),
    ],
)
def test_the_forms_check_their_arguments(form, truss, P, match):
    t = three_bar_truss(TH) if truss is ... else truss
    with pytest.raises(binlin.ProblemError, match=match):
        form(t, P)


def test_truss_system_checks_like_truss_system():
    t = three_bar_truss(TH)
    P = t.load_vector(LOAD)
    with pytest.raises(binlin.ParameterError, match="formulation: choose one of box, multiplier"):
        TrussSystem(t, P, 1.0, "foo")
    with pytest.raises(binlin.ParameterError, match="formulation"):
        t.system(LOAD, 1.0, ["box"])
    with pytest.raises(binlin.ParameterError, match="factor"):
        TrussSystem(t, P, -1.0, "box")
    with pytest.raises(binlin.ProblemError, match="P: expected shape"):
        TrussSystem(t, np.zeros(3), 1.0, "box")
    with pytest.raises(binlin.ProblemError, match="truss"):
        TrussSystem("x", P, 1.0, "box")
    for formulation in ("box", "multiplier"):
        assert TrussSystem(t, list(P), 1.0, formulation).solve().verified


@pytest.mark.parametrize("factor", [True, False, np.bool_(True)])
def test_a_boolean_load_factor_is_refused(factor):
    t = three_bar_truss(TH)
    with pytest.raises(binlin.ParameterError, match="factor: must be"):
        t.solve(LOAD, factor)
    with pytest.raises(binlin.ParameterError, match="factor: must be"):
        t.system(LOAD, factor)
    with pytest.raises(binlin.ParameterError, match="factor_max: must be"):
        t.load_path(LOAD, factor)


# -- flags: booleans or 0/1 ---------------------------------------------------------

NODES, MEMBERS, PIN = [(0, 0), (-1, 1), (0, 1), (1, 1)], [(0, 1), (0, 2), (0, 3)], (True, True)


def _truss(supports=None, two_sided=True):
    supports = {1: PIN, 2: PIN, 3: PIN} if supports is None else supports
    return Truss(NODES, MEMBERS, A, E, SY, supports, two_sided=two_sided)


@pytest.mark.parametrize("flags", [(2, 0), (1, -1), (1.0, 1.0), ("y", "n")])
def test_support_flags_other_than_booleans_or_0_1_are_refused(flags):
    with pytest.raises(binlin.ProblemError, match=r"^supports\[1\]: expected 2 flags"):
        _truss({1: flags, 2: PIN, 3: PIN})


@pytest.mark.parametrize("flags", [[1, 0, 2], 2, [True, False, -1]])
def test_two_sided_other_than_booleans_or_0_1_is_refused(flags):
    with pytest.raises(binlin.ProblemError, match="^two_sided: expected one flag, or 3"):
        _truss(two_sided=flags)


def test_flags_of_0_and_1_are_booleans():
    ints = _truss({1: (1, 1), 2: (1, 0), 3: (1, 1)}, two_sided=[1, 0, 1])
    bools = _truss({1: PIN, 2: (True, False), 3: PIN}, two_sided=[True, False, True])
    assert np.array_equal(ints.fixed, bools.fixed) and ints.fixed.dtype == bool
    assert ints.two_sided.tolist() == [True, False, True]
    assert _truss(two_sided=np.int64(0)).two_sided.tolist() == [False] * 3


# -- Truss.solve's options ------------------------------------------------------------


def test_init_is_the_first_solves_start():
    t = three_bar_truss(0.785)
    load = {0: (0.0, -1.0)}
    res = t.solve(load, 5e4, init=[0])  # once a TypeError: init given twice
    assert res.verified and not res.from_load_path
    np.testing.assert_allclose(res.member_forces, t.solve(load, 5e4).member_forces, rtol=1e-12)
    # an earlier result's solution is a warm start
    again = t.solve(load, 5e4, init=res.solution)
    assert again.verified and again.solution.iterations == 0
    with pytest.raises(binlin.ProblemError, match="init"):
        t.solve(load, 5e4, init=[7])


def test_an_unknown_option_is_refused_by_name():
    t = three_bar_truss(TH)
    with pytest.raises(
        binlin.ParameterError, match="^bar, foo: not an option of Truss.solve; its options are"
    ):
        t.solve(LOAD, 1.0, foo=1, bar=2)
    with pytest.raises(binlin.ParameterError, match="^max_iter"):
        t.solve(LOAD, 1.0, max_iter=-1)
    with pytest.raises(binlin.ParameterError, match="^method: unknown method 'x'"):
        t.load_path(LOAD, method="x")


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
def test_collapse_is_a_result_with_throw(formulation):
    t = three_bar_truss(np.radians(45.0))
    # once the cold attempt's Farkas certificate was raised as a SolveError
    res = t.solve({0: (0.0, -1.0)}, 7e4, max_iter=0, throw=True, formulation=formulation)
    assert res.collapsed and res.collapse_factor == pytest.approx(
        three_bar_collapse_load(np.radians(45.0), t.area[0], t.yield_stress[0]), rel=1e-10
    )


def test_throw_raises_when_no_verified_state_is_found():
    """The section 6 kernel cannot invert Maier's singular M, in the first
    attempt nor from the load path: the outcome is unverified, and only
    then does throw raise, with the last attempt's Solution."""
    t = three_bar_truss(TH)
    kw = {"formulation": "multiplier", "method": "schur"}
    res = t.solve(LOAD, 1.0, **kw)
    assert not res.verified and res.from_load_path
    with pytest.raises(binlin.SolveError, match="^Truss.solve failed: singular") as err:
        t.solve(LOAD, 1.0, throw=True, **kw)
    assert err.value.solution.status is binlin.Status.SINGULAR


def _truss_with(**props):
    args = {"area": A, "E": E, "yield_stress": SY, "supports": {1: PIN, 2: PIN, 3: PIN}}
    return Truss(NODES, MEMBERS, **(args | props))


@pytest.mark.parametrize(
    "call, shown",
    [
        (lambda: _truss_with(area=[A, A, np.float64(0.0)]), "area: member 2 has value 0.0;"),
        (lambda: _truss_with(E=np.array([E, -1.0, E])), "E: member 1 has value -1.0;"),
        (lambda: _truss_with(hardening=[0.0, 0.0, -np.float32(2.0)]), "member 2 has value -2.0;"),
        (lambda: _truss_with().solve(LOAD, np.float64(-1.0)), "got -1.0"),
        (lambda: _truss_with().solve({np.int64(7): (0.0, 1.0)}), "loads: node 7 is not"),
        (lambda: _truss_with().solve({0: [np.float64(1.0)]}), "got [1.0]"),
        (lambda: _truss_with().solve(LOAD, formulation=np.str_("dual")), "got 'dual'"),
        (lambda: _truss_with().collapse_factor(LOAD, method=np.str_("x")), "got 'x'"),
        (lambda: _truss_with().load_path(LOAD, np.float64(-2.0)), "got -2.0"),
        (lambda: _truss_with(two_sided=[np.int64(2), 1, 1]), "got [2, 1, 1]"),
        (lambda: three_bar_truss(np.float64(2.0)), "got 2.0"),
        (lambda: three_bar_truss(np.bool_(True)), "got the boolean True"),
        (lambda: three_bar_truss(TH, length=np.float64(-1.0)), "got -1.0"),
        (lambda: three_bar_elastic_forces(np.float64(np.inf), TH), "got inf"),
        (lambda: wire_net(nx=np.int64(1)), "got 1"),
        (lambda: wire_net(span=(np.float64(-4.0), 3.0)), "got (-4.0, 3.0)"),
        (lambda: wire_net(sag=np.float64(0.0)), "got 0.0"),
        (lambda: wire_net(area_spread=np.float64(1.5)), "got 1.5"),
    ],
)
def test_messages_show_numbers_as_written(call, shown):
    """numpy 2 writes np.float64(0.0) where the user wrote, and the docs
    quote, 0.0: the messages show plain numbers."""
    with pytest.raises(binlin.BinlinError) as info:
        call()
    message = str(info.value)
    assert shown in message and "np." not in message
