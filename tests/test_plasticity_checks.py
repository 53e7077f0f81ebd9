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
        (..., [True, False], "P: holds booleans"),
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
        (lambda: three_bar_truss(np.bool_(True)), "theta: holds booleans"),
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


@pytest.mark.parametrize("throw", ["False", "no", None, 0.0, 1, np.nan, np.array([]), object()])
@pytest.mark.parametrize("max_iter", [None, 0])
def test_throw_must_be_a_bool(throw, max_iter):
    """``throw`` was read by truthiness: ``"False"`` raised, None and NaN
    were taken silently, an empty array gave numpy's ValueError. It is
    refused before anything is solved, whether the solve would succeed
    (``max_iter=None``) or not (0)."""
    t = three_bar_truss(np.radians(45.0))
    with pytest.raises(binlin.ParameterError, match="^throw: expected True or False"):
        t.solve({0: (0.0, -1.0)}, 5e4, max_iter=max_iter, throw=throw)


@pytest.mark.parametrize("throw", [True, False, np.bool_(True), np.bool_(False)])
def test_throw_of_a_bool_is_taken(throw):
    res = three_bar_truss(TH).solve(LOAD, 1.0, throw=throw)
    assert res.verified


BAD_FACTORS = [True, np.bool_(False), -1, -1.0, None, "abc", np.nan, np.inf, np.complex128(1 + 1j)]
BAD_FACTORS += [np.array([1.0]), [1.0]]


@pytest.mark.parametrize("form", [box_form, multiplier_form])
@pytest.mark.parametrize("factor", BAD_FACTORS, ids=repr)
def test_the_forms_check_the_load_factor(form, factor):
    """BoxForm.problem and MultiplierForm.problem took ``True`` as 1 and
    ``-1`` as reversed loads, gave a bare TypeError for None, and blamed a
    NaN on ``q``: ``factor`` is checked as Truss.solve checks it."""
    t = three_bar_truss(TH)
    with pytest.raises(binlin.ParameterError, match="^factor: must be a finite non-negative"):
        form(t, t.load_vector(LOAD)).problem(factor)


@pytest.mark.parametrize("factor", BAD_FACTORS, ids=repr)
def test_multiplier_recover_checks_the_load_factor(factor):
    t = three_bar_truss(TH)
    form = multiplier_form(t, t.load_vector(LOAD))
    z = binlin.solve(form.problem(1.0)).z
    with pytest.raises(binlin.ParameterError, match="^factor: must be a finite non-negative"):
        form.recover(t, z, factor)


def test_the_forms_take_a_good_load_factor():
    t = three_bar_truss(TH)
    P = t.load_vector(LOAD)
    for factor in (0, 2, np.float32(2.0), np.int64(2)):
        assert np.array_equal(
            box_form(t, P).problem(factor).q, float(factor) * box_form(t, P).q_load
        )
        m = multiplier_form(t, P)
        assert np.array_equal(m.problem(factor).q, m.r - float(factor) * m.NQ)


def _recover_args(kind):
    """The three-bar truss, its form of ``kind`` at load factor 1e4 and that
    form's recover with its solution's arrays as defaults."""
    t = three_bar_truss(TH)
    P = t.load_vector(LOAD)
    if kind == "box":
        form = box_form(t, P)
        sol = binlin.solve(form.problem(1e4))
        return t, lambda truss=t, z=sol.z, w=sol.w: form.recover(truss, z, w)
    form = multiplier_form(t, P)
    sol = binlin.solve(form.problem(1e4))
    return t, lambda truss=t, z=sol.z: form.recover(truss, z, 1e4)


@pytest.mark.parametrize("kind", ["box", "multiplier"])
@pytest.mark.parametrize(
    "bad, match",
    [
        ({"truss": None}, "^truss: must be a binlin.plasticity.Truss, got NoneType"),
        ({"truss": "t"}, "^truss: must be a binlin.plasticity.Truss, got str"),
        ({"truss": wire_net()[0]}, "^truss: has 23 members and 18 free degrees of freedom; this"),
        ({"z": None}, "^z: "),
        ({"z": "abc"}, "^z: cannot be read"),
        ({"z": np.zeros(11)}, r"^z: expected shape \("),
        ({"z": [[0.0, 1.0], [2.0]]}, "^z: cannot be read"),
        ({"z": np.full(5, np.nan)}, "^z: "),
        ({"z": [True] * 5}, "^z: holds booleans"),
    ],
    ids=repr,
)
def test_recover_checks_its_arguments(kind, bad, match):
    """recover took anything: ``truss=None`` gave AttributeError, ``z=None``
    TypeError, a ``z`` of the wrong length was broadcast."""
    _, recover = _recover_args(kind)
    with pytest.raises(binlin.ProblemError, match=match):
        recover(**bad)


@pytest.mark.parametrize(
    "w, match",
    [
        (None, "^w: "),
        (np.zeros(3), r"^w: expected shape \(5,\), one row per LCP row"),
        (np.full(5, np.inf), "^w: not finite at LCP row 0"),
    ],
    ids=repr,
)
def test_box_recover_checks_w(w, match):
    _, recover = _recover_args("box")
    with pytest.raises(binlin.ProblemError, match=match):
        recover(w=w)


@pytest.mark.parametrize("kind", ["box", "multiplier"])
def test_recover_refuses_a_complex_z(kind):
    """A complex ``z`` once gave complex member forces."""
    _, recover = _recover_args(kind)
    z = recover.__defaults__[1]
    with pytest.raises(binlin.ProblemError, match="^z: has complex entries"):
        recover(z=z + 1j)
    # an imaginary part of zero is a real vector, as everywhere in binlin
    np.testing.assert_array_equal(recover(z=z + 0j)[0], recover()[0])


@pytest.mark.parametrize(
    "method", [np.array(["events", "lp"]), np.array([]), None, ["lp"]], ids=repr
)
def test_collapse_factor_method_must_be_a_name(method):
    """An array ``method`` gave numpy's "truth value of an array is
    ambiguous"."""
    with pytest.raises(binlin.ParameterError, match="^method: 'events' or 'lp', got"):
        three_bar_truss(TH).collapse_factor(LOAD, method=method)


@pytest.mark.parametrize("solution", [None, "sol", np.zeros(5), object()], ids=repr)
def test_member_state_needs_a_solution(solution):
    """``member_state(None)`` gave AttributeError."""
    system = three_bar_truss(TH).system(LOAD, 1.0)
    with pytest.raises(binlin.ProblemError, match="^solution: expected a binlin.Solution"):
        system.member_state(solution)


def test_member_state_needs_a_solution_of_its_system():
    t = three_bar_truss(TH)
    other = t.system(LOAD, 1.0, "multiplier").solve().solution  # 6 rows, not 5
    with pytest.raises(binlin.ProblemError, match="^solution: has 6 rows"):
        t.system(LOAD, 1.0).member_state(other)
    elsewhere = t.system(LOAD, 2.0).solve().solution  # another q
    with pytest.raises(binlin.ProblemError, match="^solution: is of another problem"):
        t.system(LOAD, 1.0).member_state(elsewhere)


def test_truss_system_formulation_defaults_to_box():
    t = three_bar_truss(TH)
    P = t.load_vector(LOAD)
    assert TrussSystem(t, P, 1.0).formulation == "box"
    assert TrussSystem(t, P, 1.0, None).formulation == "box"


RAGGED = [[1.0, 2.0], [3.0]]


@pytest.mark.parametrize("name", ["area", "E", "yield_stress", "hardening"])
def test_a_ragged_member_property_is_a_problem_error(name):
    """A ragged list reached numpy's asarray before binlin's validator:
    "setting an array element with a sequence" (ValueError)."""
    with pytest.raises(binlin.ProblemError, match=f"^{name}: cannot be read as numbers"):
        _truss_with(**{name: RAGGED})
    with pytest.raises(binlin.ProblemError, match=f"^{name}: cannot be read as numbers"):
        three_bar_truss(TH, **{name: RAGGED})


@pytest.mark.parametrize(
    "call",
    [
        lambda t, P: TrussSystem(t, P, 1.0, "box"),
        lambda t, P: box_form(t, P),
        lambda t, P: multiplier_form(t, P),
        lambda t, P: t.stiffness_solve(P),
    ],
)
@pytest.mark.parametrize("P", [RAGGED, [[True], [1.0, 2.0]]], ids=["ragged", "ragged with a bool"])
def test_ragged_loads_are_a_problem_error(call, P):
    t = three_bar_truss(TH)
    with pytest.raises(binlin.ProblemError, match="^[Pb]: "):
        call(t, P)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: _truss_with(area=[A, True, A]), "^area: holds booleans"),
        (lambda: _truss_with(E=np.array([E, True, E], dtype=object)), "^E: holds booleans"),
        (lambda: _truss_with(hardening=[0.0, False, 0.0]), "^hardening: holds booleans"),
        (
            lambda: three_bar_truss(TH).load_vector({0: (True, 0.0)}),
            r"^loads\[0\]: holds booleans",
        ),
        (
            lambda: Truss(NODES, [(0, 1), (0, True), (0, 3)], A, E, SY, {1: PIN, 2: PIN, 3: PIN}),
            "^members: holds booleans",
        ),
        (
            lambda: Truss(
                [(0, 0), (True, 1), (0, 1), (1, 1)], MEMBERS, A, E, SY, {1: PIN, 2: PIN, 3: PIN}
            ),
            "^nodes: holds booleans",
        ),
        (lambda: three_bar_collapse_load([0.5, True], A, SY), "^theta: holds booleans"),
    ],
)
def test_a_boolean_inside_a_list_is_not_a_number(call, match):
    """numpy reads ``[A, True, A]`` as ``[A, 1.0, A]``: only a whole
    boolean array was refused."""
    with pytest.raises(binlin.BinlinError, match=match):
        call()
