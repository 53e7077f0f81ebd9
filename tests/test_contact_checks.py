"""Input checks of the contact scenes: approach control with a datum that
leaves W indefinite, empty scenes, moduli out of the float range, and what
a number, a yes/no or named option and a zone mask may be."""

import warnings

import numpy as np
import pytest

import binlin
from binlin.contact import (
    beam_matrix,
    combined_modulus,
    flamant_kernel,
    flamant_line_force,
    influence_contact,
    johnson_datum,
    johnson_strip,
    line_contact,
    simply_supported_beam,
    strip_kernel,
    uniform_spacing,
)
from binlin.contact.beam import RollStack, flattening_compliance, second_moment
from binlin.contact.hertz import hertz_line, hertz_point
from binlin.contact.influence import positive_definite_datum
from binlin.contact.love import love_rectangle
from binlin.contact.surface import surface_contact
from binlin.contact.toeplitz import ToeplitzOperator

E, LOAD = 1e11, 1e5


def _band(n=401):
    x = np.linspace(-1e-3, 1e-3, n)
    return x, x**2 / 0.02, x[1] - x[0]


@pytest.mark.parametrize("influence", ["strip", "flamant"])
@pytest.mark.parametrize("operator", ["toeplitz", "dense"])
def test_approach_control_refuses_a_datum_that_leaves_w_indefinite(influence, operator):
    x, g, dx = _band()
    # load control is fine with this datum: only the approach depends on it
    a = line_contact(x, g, E, LOAD, ref_radius=10 * dx, influence=influence)
    assert a.success and abs(a.total_force / LOAD - 1) < 1e-9
    # once certified with 59 % of the load: W has negative eigenvalues, so the
    # prescribed approach had several answers
    with pytest.raises(binlin.ProblemError, match="ref_radius: .* not positive definite"):
        line_contact(
            x,
            g,
            E,
            approach=a.approach,
            ref_radius=10 * dx,
            influence=influence,
            operator=operator,
        )


@pytest.mark.parametrize("influence", ["strip", "flamant"])
@pytest.mark.parametrize("factor", [1.0, 4.0])
def test_approach_control_with_a_datum_at_or_beyond_the_span_gives_the_load_back(influence, factor):
    x, g, dx = _band()
    R = factor * x.size * dx
    a = line_contact(x, g, E, LOAD, ref_radius=R, influence=influence)
    c = line_contact(x, g, E, approach=a.approach, ref_radius=R, influence=influence)
    assert c.success
    assert abs(c.total_force / LOAD - 1) < 1e-6
    assert np.array_equal(a.in_contact, c.in_contact)


def test_a_small_datum_that_keeps_w_positive_definite_is_accepted():
    x, g, dx = _band(41)
    R = 0.9 * x.size * dx
    assert ToeplitzOperator(strip_kernel(x.size, dx, E, R)).positive_definite()
    a = line_contact(x, g, E, LOAD, ref_radius=R)
    c = line_contact(x, g, E, approach=a.approach, ref_radius=R)
    assert c.success and abs(c.total_force / LOAD - 1) < 1e-6


def test_influence_contact_needs_a_zone():
    with pytest.raises(binlin.ProblemError, match="W: has no zones"):
        influence_contact(np.zeros((0, 0)), [], 1.0)


@pytest.mark.parametrize(
    "args, name",
    [
        ((1e-320, 0.3), "E1: 1e-320 Pa is so small"),
        ((np.inf, 0.3, 1e-320, 0.3), "E2: 1e-320 Pa is so small"),
        ((1e308, -0.9999999999999999), "E1, E2: .* effective modulus overflows"),
        ((np.inf, 0.3), "E1, E2: both bodies are rigid"),
    ],
)
def test_combined_modulus_out_of_the_float_range_is_named(args, name):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(binlin.ProblemError, match=name):
            combined_modulus(*args)


def test_combined_modulus_of_ordinary_moduli():
    assert combined_modulus(210e9, 0.3, 210e9, 0.3) == pytest.approx(210e9 / (2 * 0.91))
    assert combined_modulus(1e-300, 0.0) == pytest.approx(1e-300)


def _paraboloid():
    x = y = np.linspace(-0.2e-3, 0.2e-3, 16)
    return x, y, (x[:, None] ** 2 + y[None, :] ** 2) / 0.02


@pytest.mark.parametrize(
    "E_star, load, approach, name",
    [
        (1e-300, 26.0, None, "E_star: 1e-300 is out of the range"),
        (1e11, 1e-300, None, "load: 1e-300 is out of the range"),
        (1e11, 1e300, None, "load: 1e[+]300 is out of the range"),
        (1e11, None, 1e300, "approach: 1e[+]300 is out of the range"),
    ],
)
def test_surface_names_the_input_whose_scale_leaves_the_float_range(E_star, load, approach, name):
    x, y, g = _paraboloid()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(binlin.ParameterError, match=name):
            surface_contact(x, y, g, E_star, load, approach=approach)


def test_surface_with_a_small_but_representable_modulus_still_solves():
    x, y, g = _paraboloid()
    assert surface_contact(x, y, g, 1e-250, 26.0).success


# -- scales of what a scene reports (energy, displacement, pressure) ----------


def _fields(r):
    """Every float a line or surface result reports."""
    arrays = [r.force, r.pressure, r.gap, r.displacement, r.energy_history]
    scalars = [r.approach, r.total_force, r.stored_energy]
    return np.concatenate([np.ravel(a) for a in arrays] + [np.asarray(scalars, float)])


@pytest.mark.parametrize(
    "E_star, control, gap_offset, name",
    [
        # F x D ~ F^2 / E* = 1e310 while F / m and W F / m are representable
        (1e-300, {"load": 1e5}, 0.0, "E_star: 1e-300 is out of the range"),
        (1e11, {"load": 1e160}, 0.0, "load: 1e[+]160 is out of the range"),
        # D is measured on the gaps' datum: F x D ~ 1e10 x 1e300
        (1e11, {"load": 1e10}, 1e300, r"gap \(its largest magnitude\): 1e[+]300 is out"),
        (1e11, {"approach": 1e200}, 0.0, "approach: 1e[+]200 is out of the range"),
    ],
)
def test_line_contact_names_the_input_whose_reported_energy_leaves_the_float_range(
    E_star, control, gap_offset, name
):
    x = np.linspace(-1e-3, 1e-3, 41)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(binlin.ParameterError, match=name):
            line_contact(x, x**2 / 0.02 + gap_offset, E_star, **control)


def test_line_contact_energy_fields_are_finite_just_inside_the_range():
    x = np.linspace(-1e-3, 1e-3, 41)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = line_contact(x, x**2 / 0.02, 1e-290, 1e5)
    assert r.success and r.energy_fell is True
    assert np.all(np.isfinite(_fields(r))) and r.stored_energy > 0


def test_influence_contact_names_w_when_its_scale_overflows_the_energy():
    with pytest.raises(
        binlin.ParameterError, match=r"W \(its largest diagonal entry\): 1.1.*e[+]300 .* energy"
    ):
        influence_contact(1e300 * (np.eye(5) + 0.1), np.zeros(5), 1e5)


@pytest.mark.parametrize("control", ["load", "approach"])
def test_line_contact_over_extreme_scales_refuses_or_reports_finite_verified_fields(control):
    # moduli, load or approach and lengths (grid and gaps alike) each over
    # hundreds of decades: a ParameterError, or a verified answer whose every
    # reported field is a finite float (the energy's fall included)
    rng = np.random.default_rng(20261225)
    outcomes = {"refused": 0, "solved": 0}
    for _ in range(60):
        E_star = 10.0 ** rng.uniform(-300, 300)
        L = 10.0 ** rng.uniform(-250, 250)
        value = 10.0 ** rng.uniform(-300, 300)
        x = np.linspace(-1.0, 1.0, 21) * L
        gap = 0.1 * (x / L) ** 2 * L
        kwargs = {"load": value} if control == "load" else {"approach": float(gap.min() + value)}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                r = line_contact(x, gap, E_star, **kwargs)
        except binlin.ParameterError:
            outcomes["refused"] += 1
            continue
        assert r.success, (E_star, L, kwargs)
        assert np.all(np.isfinite(_fields(r))), (E_star, L, kwargs)
        assert r.energy_fell is (True if control == "load" else None)
        outcomes["solved"] += 1
    assert min(outcomes.values()) >= 10


@pytest.mark.parametrize("control", ["load", "approach"])
def test_surface_over_extreme_scales_refuses_or_reports_finite_verified_fields(control):
    rng = np.random.default_rng(20261226)
    outcomes = {"refused": 0, "solved": 0}
    for _ in range(40):
        E_star = 10.0 ** rng.uniform(-300, 300)
        L = 10.0 ** rng.uniform(-150, 150)
        value = 10.0 ** rng.uniform(-300, 300)
        x = np.linspace(-1.0, 1.0, 8) * L
        gap = 0.1 * (x[:, None] ** 2 + x[None, :] ** 2) / L
        kwargs = {"load": value} if control == "load" else {"approach": float(gap.min() + value)}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                r = surface_contact(x, x, gap, E_star, **kwargs)
        except binlin.ParameterError:
            outcomes["refused"] += 1
            continue
        assert r.success, (E_star, L, kwargs)
        assert np.all(np.isfinite(_fields(r))), (E_star, L, kwargs)
        outcomes["solved"] += 1
    assert min(outcomes.values()) >= 5


def test_surface_names_the_input_whose_stored_energy_leaves_the_float_range():
    # cells of 1e100 m: pressure, length and their product are representable,
    # the stored energy F x L (about 1e319) is not
    x = y = np.linspace(-1.0, 1.0, 16) * 1e100
    gap = (x[:, None] ** 2 + y[None, :] ** 2) / 1e102
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(binlin.ParameterError, match="load: 1e[+]215 .* energy scale"):
            surface_contact(x, y, gap, 1e11, 1e215)


@pytest.mark.parametrize("value", ["no", "False", 0, 1, None])
def test_contact_flags_take_only_a_bool(value):
    # a truthy string such as "no" must not be read as True
    x, g, dx = _band(41)
    with pytest.raises(binlin.ParameterError, match="reduce: expected True or False"):
        line_contact(x, g, E, LOAD, reduce=value)
    with pytest.raises(binlin.ParameterError, match="reduce: expected True or False"):
        influence_contact(ToeplitzOperator(strip_kernel(41, dx, E)), g, LOAD, dx=dx, reduce=value)
    y = np.linspace(-1e-3, 1e-3, 9)
    gap = (x[:9, None] ** 2 + y[None, :] ** 2) / 0.02
    with pytest.raises(binlin.ParameterError, match="dense: expected True or False"):
        surface_contact(x[:9], y, gap, E, LOAD, dense=value)


# -- what a number, an option and a zone mask may be ---------------------------

_X, _G, _DX = _band(41)
_XS, _YS, _GS = _paraboloid()
_W = ToeplitzOperator(strip_kernel(41, _DX, E))

#: every entry point that reads a number through the shared validators of
#: binlin.contact.checks: (function, argument, valid value, call with it replaced)
_NUMBERS = [
    ("line_contact", "load", LOAD, lambda v: line_contact(_X, _G, E, v).force),
    ("line_contact", "E_star", E, lambda v: line_contact(_X, _G, v, LOAD).force),
    ("line_contact", "approach", 2e-6, lambda v: line_contact(_X, _G, E, approach=v).force),
    (
        "line_contact",
        "ref_radius",
        0.01,
        lambda v: line_contact(_X, _G, E, LOAD, ref_radius=v).approach,
    ),
    ("influence_contact", "load", LOAD, lambda v: influence_contact(_W, _G, v, dx=_DX).force),
    ("influence_contact", "dx", _DX, lambda v: influence_contact(_W, _G, LOAD, dx=v).pressure),
    (
        "influence_contact",
        "approach",
        2e-6,
        lambda v: influence_contact(_W, _G, approach=v, dx=_DX).force,
    ),
    ("surface_contact", "E_star", 2e11, lambda v: surface_contact(_XS, _YS, _GS, v, 1e-3).pressure),
    ("surface_contact", "load", 1e-3, lambda v: surface_contact(_XS, _YS, _GS, 2e11, v).pressure),
    (
        "surface_contact",
        "approach",
        1e-6,
        lambda v: surface_contact(_XS, _YS, _GS, 2e11, approach=v).pressure,
    ),
    ("combined_modulus", "E1", 2e11, lambda v: combined_modulus(v, 0.3)),
    ("combined_modulus", "nu1", 0.3, lambda v: combined_modulus(2e11, v)),
    ("combined_modulus", "E2", 2e11, lambda v: combined_modulus(2e11, 0.3, v, 0.3)),
    ("strip_kernel", "dx", _DX, lambda v: strip_kernel(8, v, E)),
    ("flamant_kernel", "E_star", E, lambda v: flamant_kernel(8, _DX, v)),
    ("johnson_strip", "a", 1e-4, lambda v: johnson_strip(_X, v, E)),
    ("johnson_strip", "p", 1e6, lambda v: johnson_strip(_X, 1e-4, E, v)),
    ("johnson_datum", "ref_radius", 0.01, lambda v: johnson_datum(1e-4, v, 1e6, E)),
    ("flamant_line_force", "P", 1.0, lambda v: flamant_line_force(_X + 2e-3, E, 0.01, v)),
    ("simply_supported_beam", "length", 1.0, lambda v: simply_supported_beam(0.2, 0.5, v, 1e4)),
    ("beam_matrix", "EI", 1e4, lambda v: beam_matrix([0.2, 0.5], 1.0, v)),
    ("beam_matrix", "offset", 0.1, lambda v: beam_matrix([0.3, 0.6], 1.0, 1e4, v)),
    ("hertz_line", "load", LOAD, lambda v: hertz_line(v, 0.01, E).a),
    ("hertz_point", "radius", 0.01, lambda v: hertz_point(1.0, v, E).a),
    ("love_rectangle", "E_star", E, lambda v: love_rectangle(0.0, 0.0, 1e-3, 1e-3, v)),
    ("second_moment", "diameter", 0.45, lambda v: second_moment(v)),
    ("flattening_compliance", "q0", 1e6, lambda v: flattening_compliance(0.2, 0.6, E, v)),
    (
        "RollStack",
        "rolling_force",
        10e6,
        lambda v: RollStack(zones=20, rolling_force=v).strip_load(),
    ),
    ("RollStack.solve", "jack_force", 1e5, lambda v: RollStack(zones=20).solve(v).force),
]
_NUMBER_IDS = [f"{f}-{name}" for f, name, _, _ in _NUMBERS]


@pytest.mark.parametrize(("function", "name", "valid", "call"), _NUMBERS, ids=_NUMBER_IDS)
@pytest.mark.parametrize(
    "make",
    [
        lambda v: np.complex128(v + 1j * v),  # an element of a complex array
        lambda v: np.complex64(v) + np.complex64(1j * v),
        lambda v: complex(v, v),
        lambda v: np.array(v + 1j * v),  # 0-d
        lambda v: complex(v, np.nan),
    ],
    ids=["complex128", "complex64", "complex", "0-d array", "nan imaginary"],
)
def test_a_complex_number_with_an_imaginary_part_is_refused_naming_the_argument(
    function, name, valid, call, make
):
    # float() of a numpy complex drops the imaginary part with only a warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(binlin.ProblemError, match=f"{name}: .*non-zero imaginary part"):
            call(make(valid))


@pytest.mark.parametrize(("function", "name", "valid", "call"), _NUMBERS, ids=_NUMBER_IDS)
def test_numbers_read_as_the_real_value(function, name, valid, call):
    # a zero imaginary part, a 0-d array and a string are the same number
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        expected = call(valid)
        for same in (np.complex128(valid), complex(valid, 0.0), np.array(valid), str(valid)):
            np.testing.assert_array_equal(call(same), expected)


@pytest.mark.parametrize(("function", "name", "valid", "call"), _NUMBERS, ids=_NUMBER_IDS)
@pytest.mark.parametrize("flag", [True, np.True_, np.array(True)], ids=["bool", "np.bool", "0-d"])
def test_a_boolean_is_refused_as_a_number(function, name, valid, call, flag):
    with pytest.raises(binlin.ProblemError, match=f"{name}: must be .*, got the boolean"):
        call(flag)


_SCENES = {
    "line_contact": lambda **kw: line_contact(_X, _G, E, LOAD, **kw),
    "influence_contact": lambda **kw: influence_contact(_W, _G, LOAD, dx=_DX, **kw),
    "surface_contact": lambda **kw: surface_contact(_XS, _YS, _GS, 2e11, 1e-3, **kw),
}


@pytest.mark.parametrize("scene", sorted(_SCENES))
@pytest.mark.parametrize("value", ["False", "no", None, 0.0, np.nan, np.array([]), np.zeros(2)])
def test_throw_takes_only_a_bool(scene, value):
    # a truthy string such as "False" must not be read as True; refused even
    # when the scene is solved
    for max_iter in (None, 0):
        with pytest.raises(binlin.ParameterError, match="throw: expected True or False"):
            _SCENES[scene](throw=value, max_iter=max_iter)


#: options under which each scene is left unsolved: no iteration from a
#: start that is wrong (the 16 x 16 paraboloid's first estimate is right)
_UNSOLVED = {
    "line_contact": {"max_iter": 0},
    "influence_contact": {"max_iter": 0},
    "surface_contact": {"max_iter": 0, "init": np.zeros(_GS.shape, bool)},
}


@pytest.mark.parametrize("scene", sorted(_SCENES))
def test_throw_as_a_numpy_bool(scene):
    assert not _SCENES[scene](throw=np.False_, **_UNSOLVED[scene]).success
    with pytest.raises(binlin.SolveError, match="contact scene not solved") as err:
        _SCENES[scene](throw=np.True_, **_UNSOLVED[scene])
    assert err.value.solution is not None and not err.value.solution.success
    assert _SCENES[scene](throw=np.True_).success


_WARM = {
    "line_contact": (_SCENES["line_contact"], 41, "ContactResult"),
    "influence_contact": (_SCENES["influence_contact"], 41, "ContactResult"),
    "surface_contact": (_SCENES["surface_contact"], "16 x 16", "SurfaceContact"),
}


@pytest.mark.parametrize("scene", sorted(_WARM))
@pytest.mark.parametrize(
    "init",
    [
        [[True, False], [True]],  # ragged: numpy cannot make an array of it
        [np.ones(41, bool), np.ones(3, bool)],
        "garbage",
        np.ones(5, bool),
        np.ones((16, 16, 1), bool),
        np.ones(41),
    ],
    ids=["ragged", "ragged arrays", "str", "short", "3-d", "floats"],
)
def test_init_must_be_a_boolean_zone_mask(scene, init):
    solve, zones, result = _WARM[scene]
    with pytest.raises(
        binlin.ProblemError,
        match=rf"init: give a boolean mask over the {zones} zones .* or a previous {result}; got",
    ):
        solve(init=init)


@pytest.mark.parametrize("scene", sorted(_WARM))
def test_a_mask_or_a_previous_result_warm_starts(scene):
    solve = _WARM[scene][0]
    first = solve()
    for init in (first, first.in_contact, first.in_contact.tolist()):
        again = solve(init=init)
        assert again.success and np.array_equal(again.in_contact, first.in_contact)


@pytest.mark.parametrize("scene", sorted(_SCENES))
@pytest.mark.parametrize("method", ["auto", "factor", "lemke"])
@pytest.mark.parametrize("policy", [None, "block", "safeguarded"])
def test_every_scene_takes_the_solver_options_of_binlin_solve(scene, method, policy):
    # the same options with the same meaning in 2-D and 3-D
    res = _SCENES[scene](method=method, policy=policy, tol=1e-10, max_iter=500, throw=True)
    assert res.success
    assert res.solution.method.startswith(method if method != "auto" else "")


@pytest.mark.parametrize("scene", sorted(_SCENES))
@pytest.mark.parametrize(
    ("option", "match"),
    [
        ({"method": "fast"}, "method: unknown 'fast'|method: unknown method 'fast'"),
        ({"policy": "greedy"}, "policy: unknown policy 'greedy'"),
        ({"policy": 3}, "policy: give a policy name"),
        ({"tol": -1.0}, "tol"),
        ({"max_iter": 2.5}, "max_iter: must be a non-negative integer"),
    ],
)
def test_every_scene_checks_the_solver_options_alike(scene, option, match):
    with pytest.raises(binlin.ParameterError, match=match):
        _SCENES[scene](**option)


@pytest.mark.parametrize("scene", sorted(_SCENES))
def test_an_unknown_keyword_is_refused_listing_the_options(scene):
    with pytest.raises(
        binlin.ParameterError,
        match=rf"max_stall, thorw: not an option of {scene}; its options are approach, .*"
        r"method, init, tol, max_iter, policy and throw$",
    ):
        _SCENES[scene](thorw=True, max_stall=3)


#: the string options of the contact functions: (option, error, call)
_CHOICES = [
    ("influence", binlin.ProblemError, lambda v: line_contact(_X, _G, E, LOAD, influence=v)),
    ("operator", binlin.ProblemError, lambda v: line_contact(_X, _G, E, LOAD, operator=v)),
    ("influence", binlin.ProblemError, lambda v: positive_definite_datum(41, _DX, None, v)),
    ("method", binlin.ParameterError, lambda v: surface_contact(_XS, _YS, _GS, E, 1e-3, method=v)),
]


@pytest.mark.parametrize(("option", "error", "call"), _CHOICES, ids=[o for o, _, _ in _CHOICES])
@pytest.mark.parametrize(
    "value",
    [np.array([]), np.array(["strip", "fft"]), np.array("fft"), ["fft"], None, 1, "zzz"],
    ids=["empty array", "array", "0-d array", "list", "None", "int", "unknown"],
)
def test_a_string_option_must_be_one_of_its_names(option, error, call, value):
    # a name held in a numpy array would be compared element-wise by `in`
    with pytest.raises(error, match=f"{option}: unknown .*; choose '"):
        call(value)


@pytest.mark.parametrize("name", [None, 1, b"x", ["x"], np.array("x")])
def test_uniform_spacing_needs_a_string_name(name):
    with pytest.raises(binlin.ParameterError, match="name: the argument's name must be a string"):
        uniform_spacing(_X, name)
    assert uniform_spacing(_X, "z")[1] == pytest.approx(_DX)
