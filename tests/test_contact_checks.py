"""Input checks of the contact scenes: approach control with a datum that
leaves W indefinite, empty scenes, and moduli out of the float range."""

import warnings

import numpy as np
import pytest

import binlin
from binlin.contact import combined_modulus, influence_contact, line_contact, strip_kernel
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
