"""The sagging wire net: successive yielding to collapse, each state
certified and cross-checked, and the load-path fallback of Truss.solve."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import binlin
from binlin.plasticity import wire_net


@pytest.fixture(scope="module")
def net():
    truss, loads, centre = wire_net(4, 3)
    return truss, loads, centre, truss.load_path(loads)


def test_successive_yielding_to_collapse(net):
    truss, loads, _, path = net
    factors = [e.factor for e in path.events]
    assert len(factors) >= 3 and factors == sorted(factors)
    assert all(e.new == 1 for e in path.events)  # wires: tensile yield only
    assert path.first_yield_factor == factors[0]
    assert abs(path.collapse_factor / truss.collapse_factor(loads, method="lp") - 1) <= 1e-9
    assert all(p.verified for p in path.points)
    # the yielded set grows by one wire per event (no simultaneous yielding here)
    assert [int(p.yielded.sum()) for p in path.points[1:-1]] == list(range(1, len(factors)))
    # every wire stays in tension (the model does not let a wire go slack)
    assert min(float(p.member_forces.min()) for p in path.points[1:]) > 0
    # beyond collapse: a status, not a failure to converge
    assert truss.solve(loads, 1.001 * path.collapse_factor).collapsed


def test_each_state_against_the_qp(net):
    from binlin.qp import solve_qp

    truss, loads, _, path = net
    r_max = truss.yield_force.max()
    for point in path.points[1:]:
        system = truss.system(loads, point.load_factor)
        qp = solve_qp(
            system.to_lcp(), "cvxpy-clarabel", tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12
        )
        Q, _, _ = system.form.recover(truss, qp.z, qp.w)
        np.testing.assert_allclose(Q, point.member_forces, atol=1e-5 * r_max)


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
@pytest.mark.parametrize("method", ["factor", "storage", "resolve"])
def test_solve_between_events(net, formulation, method):
    """Between every pair of events, every formulation and kernel gives the
    path's state; where the cold start meets a singular elastic set, the
    result says it came from the load path and is still certified."""
    truss, loads, _, path = net
    for k in range(1, len(path.points) - 1):
        a = 0.5 * (path.points[k].load_factor + path.points[k + 1].load_factor)
        res = truss.solve(loads, a, formulation=formulation, method=method)
        assert res.verified, res.message
        np.testing.assert_array_equal(res.yield_state, path.points[k].yield_state)
        if res.from_load_path:
            assert res.solution.iterations == 0


def test_the_load_deflection_curve_through_the_points_is_exact(net):
    """The plot of examples/06_wire_net.py: the centre's deflection and the
    forces, interpolated through the path's points, are the state at every
    midpoint of a segment."""
    truss, loads, centre, path = net
    f = path.factors
    forces = np.array([p.member_forces for p in path.points])
    for a in 0.5 * (f[:-1] + f[1:])[np.diff(f) > 0]:
        res = truss.solve(loads, a)
        assert res.verified, res.message
        deflection = np.interp(a, f, path.displacement(centre, 2))
        assert abs(deflection - res.displacements[centre, 2]) <= 1e-9 * abs(deflection)
        Q = [np.interp(a, f, column) for column in forces.T]
        np.testing.assert_allclose(
            Q, res.member_forces, rtol=0, atol=1e-9 * truss.yield_force.max()
        )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"nx": 1}, "nx: need an integer of at least 2"),
        ({"ny": 2.5}, "ny: need an integer of at least 2"),
        ({"nx": "4"}, "nx: need an integer"),
        ({"span": (4.0,)}, "span: give two plan dimensions"),
        ({"span": (4.0, 0.0)}, "span: both plan dimensions must be positive"),
        ({"span": (True, 3.0)}, "span: give two plan dimensions"),
        ({"sag": np.nan}, "sag: must be a positive finite number"),
        ({"hanger": "high"}, "hanger: must be a positive finite number"),
        # a flat net, or an anchor level with its node: once blamed on a member
        ({"sag": 0.0}, "sag: must be a positive finite number"),
        ({"sag": 0.0, "hanger": 0.0}, "sag: must be a positive finite number"),
        ({"hanger": 0.0}, "hanger: must be a positive finite number"),
        ({"sag": True}, "sag: must be a positive finite number"),
        ({"area_spread": 1.0}, r"area_spread: must lie in \[0, 1\)"),
        ({"rng": 7}, "rng: pass a numpy.random.Generator"),
    ],
)
def test_bad_arguments_raise_parameter_error(kwargs, match):
    with pytest.raises(binlin.ParameterError, match=match):
        wire_net(**kwargs)


def test_a_large_net_is_solved_with_a_sparse_box_form():
    """504 rows (members + free dofs): the box form is sparse, the engine
    and the load path factorise its blocks by sparse LU, and the collapse
    factor by events equals the LP's."""
    import scipy.sparse as sp

    from binlin.plasticity.formulation import SPARSE_FROM, box_form

    truss, loads, centre = wire_net(nx=10, ny=10)
    form = box_form(truss, truss.load_vector(loads))
    assert form.M.shape[0] >= SPARSE_FROM and sp.issparse(form.M)
    a_events = truss.collapse_factor(loads)
    a_lp = truss.collapse_factor(loads, method="lp")
    assert abs(a_events - a_lp) <= 1e-12 * a_lp
    res = truss.solve(loads, 0.9 * a_events)
    assert res.verified and res.yield_state.any()


@pytest.mark.parametrize("size", [(4, 3), (6, 5)])
@pytest.mark.parametrize("max_iter", [0, 1])
def test_throw_applies_after_the_load_path_fallback(size, max_iter):
    """Near collapse a cold start needs more than ``max_iter`` pivots; the
    load path's branch choice needs none. ``throw=True`` once raised from
    the cold attempt, so the fallback never ran; beyond collapse it raised
    a Farkas certificate instead of returning the collapse."""
    truss, loads, _ = wire_net(*size)
    alpha_c = truss.collapse_factor(loads, method="lp")
    res = truss.solve(loads, 0.99 * alpha_c, max_iter=max_iter, throw=True)
    assert res.verified and res.from_load_path and res.solution.iterations == 0
    assert res.yield_state.any()
    for formulation in ("box", "multiplier"):
        beyond = truss.solve(
            loads, 1.01 * alpha_c, max_iter=max_iter, throw=True, formulation=formulation
        )
        assert beyond.collapsed and beyond.collapse_factor == pytest.approx(alpha_c, rel=1e-9)


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
def test_the_nets_system_beyond_collapse_is_collapse(net, formulation):
    """binlin.solve of the net's system beyond collapse proves it infeasible;
    its interpret once read the iterate as a state (forces beyond yield)."""
    truss, loads, _, path = net
    system = truss.system(loads, 1.3 * path.collapse_factor, formulation)
    res = system.interpret(binlin.solve(system))
    assert res.collapsed and res.solution.status is binlin.Status.INFEASIBLE
    assert res.collapse_factor == pytest.approx(path.collapse_factor, rel=1e-12)
    assert np.all(np.isnan(res.member_forces)) and np.all(np.isnan(res.displacements))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"span": np.array([4 + 4j, 3 + 3j])}, r"^span: give two plan dimensions in m \(real"),
        ({"span": (np.complex128(4 + 4j), 3.0)}, r"^span: give two plan dimensions in m \(real"),
        ({"span": (4.0, np.array(3 + 3j))}, r"^span: give two plan dimensions in m \(real"),
        ({"span": ("4", "3")}, r"^span: give two plan dimensions in m \(real"),
        ({"area": np.complex128(5e-5 + 5e-5j)}, "^area: must be a positive finite number"),
        ({"sag": np.complex128(0.6 + 0.6j)}, "^sag: must be a positive finite number"),
        ({"area_spread": np.complex128(0.3 + 0.3j)}, r"^area_spread: must lie in \[0, 1\)"),
        ({"area_spread": False}, r"^area_spread: must lie in \[0, 1\)"),
    ],
    ids=repr,
)
def test_complex_and_non_numeric_dimensions_are_refused(kwargs, match):
    """``float()`` of a numpy complex scalar only warns and drops the
    imaginary part: ``span=np.array([4+4j, 3+3j])`` built a 4 m x 3 m net."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a ComplexWarning is no answer
        with pytest.raises(binlin.ParameterError, match=match):
            wire_net(**kwargs)


def test_numbers_of_any_real_kind_are_read_as_elsewhere_in_binlin():
    # as binlin.arrays.real_number reads them: a complex with a zero
    # imaginary part is its real part, a 0-d array its value
    plain = wire_net(span=(4.0, 3.0), sag=0.6, area_spread=0.3)
    other = wire_net(span=(np.array(4.0), np.complex128(3.0)), sag=np.array(0.6), area_spread=0.3)
    np.testing.assert_array_equal(plain[0].nodes, other[0].nodes)


@pytest.mark.parametrize("area", [True, None, "abc", 0.0, -5e-5, np.nan, np.inf, [5e-5], {}])
def test_the_nominal_area_is_checked(area):
    """``area=True`` built wires of about 1 m^2 (``True * (1 + spread u)``),
    None or a string gave a bare TypeError: Truss checks the scaled areas
    only, after the multiplication."""
    with pytest.raises(binlin.ParameterError, match="^area: must be a positive finite number"):
        wire_net(area=area)


def test_the_nominal_area_scales_the_wires():
    rng = np.random.default_rng(3)
    truss, _, _ = wire_net(area=np.float64(2e-5), area_spread=0.25, rng=rng)
    assert np.all(np.abs(truss.area / 2e-5 - 1.0) <= 0.25)


@pytest.mark.parametrize("name", ["E", "yield_stress", "hardening"])
def test_ragged_wire_properties_are_a_problem_error(name):
    with pytest.raises(binlin.ProblemError, match=f"^{name}: cannot be read as numbers"):
        wire_net(**{name: [[1.0, 2.0], [3.0]]})
