"""Elastic-plastic trusses: closed forms, the two formulations, QP and LP
cross-checks, collapse, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import binlin
from binlin.plasticity import Truss, three_bar_truss
from binlin.plasticity.closed_forms import (
    three_bar_collapse_deflection,
    three_bar_collapse_load,
    three_bar_elastic_forces,
    three_bar_first_yield_deflection,
    three_bar_first_yield_load,
)

A, E, SY, L = 2e-4, 2.1e11, 3.0e8, 1.7
RTOL = 1e-10
LOAD = {0: (0.0, -1.0)}  # unit downward load on the three-bar truss: tension


def rel(a, b):
    return abs(a - b) / abs(b)


# -- the symmetric three-bar truss -------------------------------------------------


@pytest.mark.parametrize("theta_deg", [20.0, 35.0, 45.0, 60.0])
@pytest.mark.parametrize("sign", [1.0, -1.0])  # tension, compression
def test_three_bar_closed_forms(theta_deg, sign):
    th = np.deg2rad(theta_deg)
    truss = three_bar_truss(th, L, A, E, SY)
    loads = {0: (0.0, -sign)}
    Py, Pc = three_bar_first_yield_load(th, A, SY), three_bar_collapse_load(th, A, SY)
    path = truss.load_path(loads)
    assert rel(path.first_yield_factor, Py) <= RTOL
    assert rel(path.collapse_factor, Pc) <= RTOL
    assert rel(truss.collapse_factor(loads), Pc) <= RTOL
    assert rel(truss.collapse_factor(loads, method="lp"), Pc) <= 1e-9
    first = path.events[0]
    assert first.member == 0 and first.new == (1 if sign > 0 else -1)
    assert all(p.verified for p in path.points)
    # deflections at first yield and at collapse
    delta = -sign * np.array([p.displacements[0, 1] for p in path.points])
    assert rel(delta[1], three_bar_first_yield_deflection(L, E, SY)) <= RTOL
    assert rel(delta[-1], three_bar_collapse_deflection(th, L, E, SY)) <= RTOL
    # the warm-started engine agrees with the path at every point without pivoting
    assert all(p.solution.iterations == 0 for p in path.points)


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
@pytest.mark.parametrize("method", ["factor", "resolve", "storage", "schur", "auto"])
def test_three_bar_states_every_method(formulation, method):
    th = np.deg2rad(35.0)
    truss = three_bar_truss(th, L, A, E, SY)
    Py, Pc = three_bar_first_yield_load(th, A, SY), three_bar_collapse_load(th, A, SY)
    c = np.cos(th)
    for P in (0.5 * Py, Py, 0.5 * (Py + Pc), 0.999 * Pc, Pc):
        res = truss.solve(LOAD, P, formulation=formulation, method=method)
        if method == "schur" and formulation == "multiplier":
            # eq. 48 starts from the inverse of the whole M = N'ZN, which is
            # singular (rank = degree of redundancy): reported, not hidden
            assert res.status == "singular" and not res.verified
            continue
        assert res.verified, res.message
        if P <= Py:
            expect = three_bar_elastic_forces(P, th)
        else:
            Ni = (P - SY * A) / (2 * c)
            expect = np.array([SY * A, Ni, Ni])
        np.testing.assert_allclose(res.member_forces, expect, rtol=RTOL)
        if P > Py * (1 + 1e-12):
            # the vertical bar's plastic elongation: its total minus its elastic part
            delta = -res.displacements[0, 1]
            assert rel(res.plastic_elongation[0], delta - SY * L / E) <= 1e-9
            assert res.yielded_members.tolist() == [0]


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
def test_beyond_collapse_is_a_status(formulation):
    th = np.deg2rad(45.0)
    truss = three_bar_truss(th, L, A, E, SY)
    Pc = three_bar_collapse_load(th, A, SY)
    res = truss.solve(LOAD, 1.05 * Pc, formulation=formulation)
    assert res.status == "collapse" and res.collapsed and not res.verified
    assert rel(res.collapse_factor, Pc) <= RTOL
    assert "collapse" in res.message and np.all(np.isnan(res.member_forces))


def test_wires_in_compression_never_collapse():
    th = np.deg2rad(30.0)
    wires = three_bar_truss(th, L, A, E, SY, two_sided=False)
    up = {0: (0.0, 1.0)}
    assert wires.collapse_factor(up) == np.inf
    assert wires.collapse_factor(up, method="lp") == np.inf
    res = wires.solve(up, 10 * three_bar_collapse_load(th, A, SY))
    assert res.verified and not res.yielded.any()
    # in tension they behave like bars
    bars = three_bar_truss(th, L, A, E, SY)
    assert rel(wires.collapse_factor(LOAD), bars.collapse_factor(LOAD)) <= RTOL


def test_hardening_removes_collapse_and_formulations_agree():
    th = np.deg2rad(40.0)
    truss = three_bar_truss(th, L, A, E, SY, hardening=0.05 * E)
    Pc = three_bar_collapse_load(th, A, SY)
    assert truss.collapse_factor(LOAD) == np.inf
    path = truss.load_path(LOAD, factor_max=3 * Pc)
    # all three yield, then no further event can occur: no collapse, ever
    assert sorted(e.member for e in path.events) == [0, 1, 2] and path.events[0].member == 0
    assert path.collapse_factor == np.inf
    assert np.isnan(truss.load_path(LOAD, factor_max=0.5 * Pc).collapse_factor)
    for P in (0.7 * Pc, 1.5 * Pc, 3 * Pc):
        box = truss.solve(LOAD, P)
        mul = truss.solve(LOAD, P, formulation="multiplier")
        assert box.verified and mul.verified
        np.testing.assert_allclose(box.member_forces, mul.member_forces, rtol=1e-9)
        np.testing.assert_allclose(box.displacements, mul.displacements, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(
            box.member_forces, potential_energy_qp(truss, LOAD, P)[0], rtol=1e-5, atol=1e-5 * SY * A
        )
    with pytest.raises(binlin.ParameterError, match="hardening"):
        truss.collapse_factor(LOAD, method="lp")


# -- statically determinate ----------------------------------------------------------


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
def test_determinate_truss(formulation):
    """Two bars meeting at a node: forces by statics alone (``Z = 0``);
    first yield is collapse."""
    nodes = [(0.0, 0.0), (-1.0, 1.0), (2.0, 1.5)]
    truss = Truss(nodes, [(0, 1), (0, 2)], A, E, SY, {1: (True, True), 2: (True, True)})
    loads = {0: (0.3, -1.0)}
    P = truss.load_vector(loads)
    Q_unit = np.linalg.solve(truss.C.T, P)
    alpha_c = float(np.min(SY * A / np.abs(Q_unit)))
    assert rel(truss.collapse_factor(loads), alpha_c) <= RTOL
    assert rel(truss.collapse_factor(loads, method="lp"), alpha_c) <= 1e-9
    path = truss.load_path(loads)
    assert rel(path.first_yield_factor, alpha_c) <= RTOL and len(path.events) == 1
    for a in (0.3 * alpha_c, alpha_c):
        res = truss.solve(loads, a, formulation=formulation)
        assert res.verified, res.message
        np.testing.assert_allclose(res.member_forces, a * Q_unit, rtol=RTOL)
    assert truss.solve(loads, 1.01 * alpha_c, formulation=formulation).collapsed


# -- random trusses: formulations, engine methods, QP and LP agree -------------------


def random_truss(rng, dim=2, nx=3, two_sided=True, hardening=0.0):
    """A perturbed grid of nodes joined to all neighbours within 1.5 spacings
    (statically indeterminate), pinned along one side, with a random load."""
    while True:
        ny = 2
        grid = np.array(
            [(i, j, k) for i in range(nx) for j in range(ny) for k in range(2 if dim == 3 else 1)],
            float,
        )
        X = grid[:, :dim] + rng.uniform(-0.15, 0.15, (len(grid), dim))
        pairs = [
            (a, b)
            for a in range(len(X))
            for b in range(a + 1, len(X))
            if np.linalg.norm(grid[a] - grid[b]) < 1.5
        ]
        m = len(pairs)
        supports = {i: (True,) * dim for i in range(len(X)) if grid[i, 0] == 0}
        ts = two_sided if two_sided is not None else rng.random(m) < 0.5
        try:
            truss = Truss(
                X,
                pairs,
                rng.uniform(1.0, 3.0, m) * 1e-4,
                E,
                rng.uniform(2.0, 4.0, m) * 1e8,
                supports,
                two_sided=ts,
                hardening=hardening,
            )
        except binlin.ProblemError:
            continue
        free_nodes = [i for i in range(len(X)) if i not in supports]
        loads = {
            int(i): rng.standard_normal(dim) for i in rng.choice(free_nodes, size=2, replace=False)
        }
        return truss, loads


def potential_energy_qp(truss, loads, factor):
    r"""The holonomic state from the potential-energy principle, written
    directly in cvxpy (independent of binlin's LCPs):
    ``min_{u,p} 1/2 (Cu-p)'F^{-1}(Cu-p) + 1/2 p'Hp + r'|p| - alpha P'u``
    (wires: ``r'p`` with ``p >= 0``). Returns ``(Q, u)``."""
    import cvxpy as cp

    C, f, r, h = truss.C, truss.flexibility, truss.yield_force, truss.hardening_stiffness
    P = factor * truss.load_vector(loads)
    s = float(np.abs(r).max())  # scale forces to O(1) for the solver
    le = float((f * r).max())  # and elongations
    u = cp.Variable(C.shape[1])
    p = cp.Variable(C.shape[0])
    el = C @ u - p
    ts = truss.two_sided
    yield_term = cp.sum(cp.multiply(r[ts] / s, cp.abs(p[ts]))) + cp.sum(
        cp.multiply(r[~ts] / s, p[~ts])
    )
    obj = (
        0.5 * cp.sum(cp.multiply(1.0 / (f * s / le), cp.square(el)))
        + 0.5 * cp.sum(cp.multiply(h * le / s, cp.square(p)))
        + yield_term
        - (P / s) @ u
    )
    cons = [p[~ts] >= 0] if (~ts).any() else []
    # variables in units of le: substitute u -> le u, p -> le p
    prob = cp.Problem(cp.Minimize(obj), cons)
    prob.solve(solver="CLARABEL", tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    uu, pp = u.value * le, p.value * le
    return (C @ uu - pp) / f, uu


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("dim", [2, 3])
def test_random_trusses_formulations_and_methods(seed, dim):
    rng = np.random.default_rng(seed + 10 * dim)
    truss, loads = random_truss(rng, dim=dim, two_sided=None)
    alpha_c = truss.collapse_factor(loads)
    assert rel(truss.collapse_factor(loads, method="lp"), alpha_c) <= 1e-8
    path = truss.load_path(loads)
    assert rel(path.collapse_factor, alpha_c) <= RTOL and all(p.verified for p in path.points)
    for frac in (0.3, 0.8, 0.97, 1.0):
        ref = truss.solve(loads, frac * alpha_c)
        assert ref.verified, ref.message
        for formulation in ("box", "multiplier"):
            for method in ("factor", "resolve", "storage", "auto"):
                res = truss.solve(loads, frac * alpha_c, formulation=formulation, method=method)
                assert res.verified, (formulation, method, res.message)
                np.testing.assert_allclose(
                    res.member_forces,
                    ref.member_forces,
                    rtol=1e-9,
                    atol=1e-9 * truss.yield_force.max(),
                )
                np.testing.assert_array_equal(
                    res.yield_state, ref.yield_state
                ) if frac < 1 else None
        if frac < 1.0:  # displacements are unique below collapse
            mul = truss.solve(loads, frac * alpha_c, formulation="multiplier")
            scale = np.abs(ref.displacements).max()
            np.testing.assert_allclose(mul.displacements, ref.displacements, atol=1e-9 * scale)
            np.testing.assert_allclose(
                mul.plastic_elongation, ref.plastic_elongation, atol=1e-9 * scale
            )


@pytest.mark.parametrize("seed", range(3))
def test_qp_cross_check_of_each_state(seed):
    """Every state of the load path against three QPs: the complementary
    energy QP of the box MLCP and the QP of Maier's LCP (both through
    ``binlin.qp``), and the potential-energy QP written directly."""
    from binlin.qp import solve_qp

    rng = np.random.default_rng(seed + 77)
    truss, loads = random_truss(rng, dim=2, two_sided=True)
    path = truss.load_path(loads)
    r_max = truss.yield_force.max()
    clarabel = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12}
    for point in path.points[1:-1]:
        a = point.load_factor
        box = truss.system(loads, a, "box")
        qp = solve_qp(box.to_lcp(), "cvxpy-clarabel", **clarabel)
        Q1, _, _ = box.form.recover(truss, qp.z, qp.w)
        np.testing.assert_allclose(Q1, point.member_forces, atol=1e-6 * r_max)
        mul = truss.system(loads, a, "multiplier")
        qp2 = solve_qp(mul.to_lcp(), "cvxpy-clarabel", **clarabel)
        p2 = mul.form.N @ qp2.z
        scale = max(
            np.abs(point.plastic_elongation).max(), (truss.flexibility * truss.yield_force).max()
        )
        np.testing.assert_allclose(p2, point.plastic_elongation, atol=1e-5 * scale)
        Q3, u3 = potential_energy_qp(truss, loads, a)
        np.testing.assert_allclose(Q3, point.member_forces, atol=1e-5 * r_max)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), dim=st.sampled_from([2, 3]), wires=st.booleans())
# a mechanism to rounding 8.7e-9 below the LP's factor: collapse there, the LP
# confirming it within Truss.COLLAPSE_RESOLUTION
@example(seed=20721, dim=3, wires=True)
def test_property_collapse_events_equal_lp(seed, dim, wires):
    rng = np.random.default_rng(seed)
    truss, loads = random_truss(rng, dim=dim, nx=2 + (dim == 2), two_sided=None if wires else True)
    a_ev = truss.collapse_factor(loads)
    a_lp = truss.collapse_factor(loads, method="lp")
    if np.isinf(a_lp):
        assert np.isinf(a_ev)
        return
    assert rel(a_ev, a_lp) <= 1e-8
    # just below collapse a state exists and is certified; exactly at it the
    # elastic part may be nearly a mechanism (rounding of order eps * cond
    # then decides a zone's branch), so the check is made a hair below
    res = truss.solve(loads, a_ev * (1 - 1e-6))
    assert res.verified, res.message
    assert truss.solve(loads, a_ev * (1 + 1e-6)).collapsed


# -- bad input ---------------------------------------------------------------------------

PIN = (True, True)


def test_mechanism_names_the_node():
    # node 1 hangs on a single horizontal bar: free to move vertically
    with pytest.raises(binlin.ProblemError, match=r"mechanism.*node 1 \(direction y\)"):
        Truss([(0, 0), (1, 0)], [(0, 1)], A, E, SY, {0: PIN})
    # a four-bar square without a diagonal: a singular stiffness
    with pytest.raises(binlin.ProblemError, match="mechanism"):
        Truss(
            [(0, 0), (1, 0), (1, 1), (0, 1)],
            [(0, 1), (1, 2), (2, 3), (3, 0)],
            A,
            E,
            SY,
            {0: PIN, 1: (False, True)},
        )


def test_bad_members_and_nodes():
    nodes = [(0, 0), (1, 0), (0, 1)]
    with pytest.raises(binlin.ProblemError, match=r"members\[1\].*node index 7"):
        Truss(nodes, [(0, 1), (1, 7)], A, E, SY, {0: PIN})
    with pytest.raises(binlin.ProblemError, match=r"members\[0\].*zero length"):
        Truss([(0, 0), (0, 0), (1, 1)], [(0, 1), (1, 2)], A, E, SY, {2: PIN})
    with pytest.raises(binlin.ProblemError, match="supports: node 5"):
        Truss(nodes, [(0, 1), (1, 2), (0, 2)], A, E, SY, {5: PIN})
    with pytest.raises(binlin.ProblemError, match=r"supports\[0\]"):
        Truss(nodes, [(0, 1), (1, 2), (0, 2)], A, E, SY, {0: (True,)})


def _triangle(props: dict) -> Truss:
    return Truss(
        [(0, 0), (1, 0), (0, 1)],
        [(0, 1), (1, 2), (0, 2)],
        props["area"],
        props["E"],
        props["yield_stress"],
        {0: PIN, 1: PIN},
    )


@pytest.mark.parametrize("name", ["area", "E", "yield_stress"])
@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan])
def test_non_positive_properties_name_the_member(name, bad):
    props = {"area": [A] * 3, "E": [E] * 3, "yield_stress": [SY] * 3}
    props[name][2] = bad
    with pytest.raises(binlin.ProblemError, match=rf"{name}: member 2"):
        _triangle(props)


@pytest.mark.parametrize("name", ["area", "E", "yield_stress"])
def test_a_boolean_is_not_a_member_property(name):
    with pytest.raises(binlin.ProblemError, match=rf"^{name}: holds booleans"):
        _triangle({"area": A, "E": E, "yield_stress": SY, name: True})


def test_negative_hardening_names_the_member():
    with pytest.raises(binlin.ProblemError, match="hardening: member 1"):
        Truss(
            [(0, 0), (1, 0), (0, 1)],
            [(0, 1), (1, 2), (0, 2)],
            A,
            E,
            SY,
            {0: PIN, 1: PIN},
            hardening=[0.0, -1.0, 0.0],
        )


def test_bad_loads_and_options():
    truss = three_bar_truss(np.deg2rad(30.0))
    with pytest.raises(binlin.ProblemError, match="loads: node 9"):
        truss.solve({9: (0.0, 1.0)})
    with pytest.raises(binlin.ProblemError, match=r"loads\[0\]"):
        truss.solve({0: (0.0, 1.0, 2.0)})
    with pytest.raises(binlin.ParameterError, match="formulation"):
        truss.solve(LOAD, formulation="dual")
    with pytest.raises(binlin.ParameterError, match="factor"):
        truss.solve(LOAD, -1.0)
    with pytest.raises(binlin.ParameterError, match="method"):
        truss.collapse_factor(LOAD, method="guess")
    with pytest.raises(binlin.ProblemError, match=r"loads\[0\]: has complex entries"):
        truss.solve({0: (0.0, 1j)})
    for bad in (-1.0, np.nan, "far"):
        with pytest.raises(binlin.ParameterError, match="factor_max: must be a non-negative"):
            truss.load_path(LOAD, bad)


@pytest.mark.parametrize("bad", ["yes", 0.5, [True, False]])
def test_two_sided_must_be_booleans(bad):
    with pytest.raises(binlin.ProblemError, match="two_sided: expected one flag, or 3"):
        Truss(
            [(0, 0), (1, 0), (0, 1)],
            [(0, 1), (1, 2), (0, 2)],
            A,
            E,
            SY,
            {0: PIN, 1: PIN},
            two_sided=bad,
        )


def test_truss_is_a_binary_system():
    truss = three_bar_truss(np.deg2rad(30.0))
    system = truss.system(LOAD, 1e4)
    assert isinstance(system, binlin.BinarySystem) and system.n_zones == 3
    assert truss.system(LOAD, 1e4, "multiplier").n_zones == 6
    res = system.solve()
    assert res.verified


def test_interpret_refuses_a_solution_of_another_problem():
    truss = three_bar_truss(np.deg2rad(30.0))
    system = truss.system(LOAD, 1e4)
    with pytest.raises(
        binlin.ProblemError, match="solution: has 3 rows, this system's problem has 5"
    ):
        system.interpret(binlin.solve_lcp(np.eye(3), np.ones(3)))
    with pytest.raises(binlin.ProblemError, match=r"solution: is of another problem .*\bq\b"):
        system.interpret(binlin.solve(truss.system(LOAD, 2e4)))
    assert system.interpret(binlin.solve(system)).verified


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
@pytest.mark.parametrize("over", [1.01, 2.0])
def test_the_system_beyond_collapse_is_collapse_as_truss_solve_says(formulation, over):
    """The system's interpret read an infeasible solution's iterate as a
    state (multiplier form at twice collapse: forces three times the yield
    force, the engine's generic message); now it is Truss.solve's collapse."""
    th = np.deg2rad(45.0)
    truss = three_bar_truss(th, L, A, E, SY)
    Pc = three_bar_collapse_load(th, A, SY)
    system = truss.system(LOAD, over * Pc, formulation)
    sol = binlin.solve(system)
    assert sol.status is binlin.Status.INFEASIBLE
    res = system.interpret(sol)
    assert res.status == "collapse" and res.collapsed and not res.verified
    assert res.solution is sol and rel(res.collapse_factor, Pc) <= RTOL
    assert res.message == truss.solve(LOAD, over * Pc, formulation=formulation).message
    for field in (res.member_forces, res.plastic_elongation, res.displacements):
        assert np.all(np.isnan(field))


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
def test_an_unsuccessful_solution_reports_no_state(formulation):
    truss = three_bar_truss(np.deg2rad(45.0))
    system = truss.system(LOAD, 5e4, formulation)
    res = system.solve(method="lemke", max_iter=1)
    assert res.solution.status is binlin.Status.MAX_ITERATIONS
    assert res.status == "max_iterations" and not res.verified and not res.collapsed
    assert res.message.startswith("no state: iteration limit reached")
    assert np.all(np.isnan(res.member_forces)) and not res.yield_state.any()
    assert np.all(np.isnan(res.displacements)) and res.residuals == {}


def test_infeasible_within_rounding_of_collapse_is_not_called_collapse(monkeypatch):
    """A proof of infeasibility at a factor the load path puts within
    rounding of collapse (the rounded data can have no solution there) is
    not collapse, and nor is one where the load path fails: no state, the
    reason in the message."""
    import dataclasses

    truss = three_bar_truss(np.deg2rad(45.0))
    Pc = truss.collapse_factor(LOAD)
    infeasible = binlin.solve(truss.system(LOAD, 2 * Pc))
    at_collapse = truss.system(LOAD, Pc)
    sol = dataclasses.replace(infeasible, problem=at_collapse.to_lcp())
    res = at_collapse.interpret(sol)
    assert res.status == "infeasible" and not res.collapsed
    assert "within rounding of collapse" in res.message and np.all(np.isnan(res.member_forces))

    def fail(*args, **kwargs):
        raise binlin.NumericalError("load path: stuck")

    monkeypatch.setattr(Truss, "_continuation", fail)
    res = at_collapse.interpret(sol)
    assert res.status == "infeasible" and "the load path, which would tell" in res.message


def test_first_yield_beyond_factor_max_is_not_reached():
    """A path stopped by factor_max before any member yields reported
    first_yield_factor = inf ("nothing yields"); it is nan, as collapse is."""
    truss = three_bar_truss(np.deg2rad(45.0))
    Py = three_bar_first_yield_load(np.deg2rad(45.0), truss.area[0], truss.yield_stress[0])
    short = truss.load_path(LOAD, factor_max=0.5 * Py)
    assert np.isnan(short.first_yield_factor) and np.isnan(short.collapse_factor)
    assert short.events == () and short.factors.tolist() == [0.0, 0.5 * Py]
    assert rel(truss.load_path(LOAD, factor_max=1.5 * Py).first_yield_factor, Py) <= RTOL
    # nothing ever yields: a load the (unloaded) truss does not feel
    assert truss.load_path({1: (0.0, -1.0)}, factor_max=10.0).first_yield_factor == np.inf


@pytest.mark.parametrize(
    "node, direction, match",
    [
        (9, 0, r"node: node 9 is not a node index \(the truss has nodes 0..3\)"),
        (-1, 0, "node: node -1 is not a node index"),
        ("a", 0, "node: node 'a' is not a node index"),
        (True, 0, "node: node True is not a node index"),
        (
            0,
            5,
            r"direction: direction 5 is not a direction index \(the truss has directions 0..1\)",
        ),
    ],
)
def test_load_path_displacement_checks_its_indices(node, direction, match):
    path = three_bar_truss(np.deg2rad(30.0)).load_path(LOAD, 1e4)
    with pytest.raises(binlin.ProblemError, match=match):
        path.displacement(node, direction)


def test_check_and_stiffness_solve_check_their_shapes():
    truss = three_bar_truss(np.deg2rad(30.0))
    ok3, ok2 = np.zeros(3), np.zeros(2)
    with pytest.raises(binlin.ProblemError, match=r"Q: expected shape \(3,\), one row per member"):
        truss.check([1.0], ok3, ok2, ok2)
    with pytest.raises(binlin.ProblemError, match=r"u: expected shape \(2,\), one row per free"):
        truss.check(ok3, ok3, ok3, ok2)
    with pytest.raises(binlin.ProblemError, match=r"b: expected shape \(2,\) or \(2, k\)"):
        truss.stiffness_solve([1.0])
    assert truss.stiffness_solve(np.ones((2, 3))).shape == (2, 3)
    # a NaN load was solved to NaN displacements without a word
    with pytest.raises(binlin.ProblemError, match=r"b: not finite at free degree of freedom 1"):
        truss.stiffness_solve(np.array([[1.0, 2.0], [np.inf, 0.0]]))
    with pytest.raises(binlin.ProblemError, match=r"p: not finite at member 2; every entry"):
        truss.check(ok3, [0.0, 0.0, np.nan], ok2, ok2)


@pytest.mark.parametrize("where", ["supports", "loads"])
def test_a_boolean_is_not_a_node_index(where):
    pinned = (True, True)
    nodes = [[0, 0], [-1, 1], [0, 1], [1, 1]]
    members = [(0, 1), (0, 2), (0, 3)]
    with pytest.raises(binlin.ProblemError, match=f"{where}: node True is not a node index"):
        if where == "supports":
            # as a numpy index True was a mask: it fixed every node
            Truss(nodes, members, 1e-4, 2e11, 2.5e8, {True: pinned, 2: pinned, 3: pinned})
        else:
            three_bar_truss(np.deg2rad(30.0)).solve({True: (0.0, -1.0)})


@pytest.mark.parametrize("theta", [-1.0, 0.0, np.pi / 2, 2.0, np.nan, True, "a"])
def test_three_bar_truss_checks_its_angle(theta):
    with pytest.raises(binlin.ParameterError, match="theta: "):
        three_bar_truss(theta)
    with pytest.raises(binlin.ParameterError, match="length: must be a positive finite number"):
        three_bar_truss(0.5, length=-1.0)


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
@pytest.mark.parametrize("ulps", [1, 4, 64])
def test_a_factor_within_rounding_above_collapse_is_the_collapse_state(formulation, ulps):
    """A factor a few ulps above the collapse factor can leave a yield row's
    slack at -1e-16 of its terms, which only an unbounded plastic flow
    satisfies (the multiplier LCP was reported infeasible on one CPU): it is
    solved as the collapse state; well above collapse is collapse."""
    nodes = [(0.0, 0.0), (-1.0, 1.0), (2.0, 1.5)]
    truss = Truss(nodes, [(0, 1), (0, 2)], A, E, SY, {1: (True, True), 2: (True, True)})
    loads = {0: (0.3, -1.0)}
    alpha_c = truss.collapse_factor(loads)
    a = alpha_c
    for _ in range(ulps):
        a = float(np.nextafter(a, np.inf))
    res = truss.solve(loads, a, formulation=formulation)
    assert res.verified, res.message
    Q_unit = np.linalg.solve(truss.C.T, truss.load_vector(loads))
    np.testing.assert_allclose(res.member_forces, alpha_c * Q_unit, rtol=RTOL)
    assert truss.solve(loads, alpha_c * (1 + 1e-6), formulation=formulation).collapsed


def first_yield_collapse_truss(rng, dim, extra):
    """A truss built node by node from ``dim`` pinned nodes, each new node
    joined to ``dim`` earlier ones (statically determinate: the member that
    yields first makes a mechanism), plus ``extra`` members joining random
    pairs, drawn until its first yield is its collapse; bars and wires
    mixed, two random loads, and its load path."""
    base = [(0.0, 0.0, 0.0), (0.0, 1.5, 0.0), (0.0, 0.7, 1.3)][:dim]
    while True:
        X = [np.array(b[:dim]) + rng.uniform(-0.2, 0.2, dim) for b in base]
        pairs = []
        for i in range(dim, dim + 4):
            X.append(np.r_[1.0 + 0.8 * (i - dim), rng.uniform(-0.3, 1.8, dim - 1)])
            pairs += [(int(j), i) for j in rng.choice(i, size=dim, replace=False)]
        others = [
            (a, b)
            for a in range(len(X))
            for b in range(dim, len(X))
            if a < b and (a, b) not in pairs
        ]
        pairs += [others[i] for i in rng.choice(len(others), size=extra, replace=False)]
        m = len(pairs)
        try:
            truss = Truss(
                np.array(X),
                pairs,
                rng.uniform(1.0, 3.0, m) * 1e-4,
                E,
                rng.uniform(2.0, 4.0, m) * 1e8,
                {i: (True,) * dim for i in range(dim)},
                two_sided=rng.random(m) < 0.7,
            )
        except binlin.ProblemError:  # a node on a line (a plane) of its supports
            continue
        n = len(X)
        loads = {n - 1: rng.standard_normal(dim) * 1e4, n - 2: rng.standard_normal(dim) * 1e4}
        path = truss.load_path(loads)
        if path.first_yield_factor == path.collapse_factor:
            return truss, loads, path


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("extra", [0, 1])  # members beyond a statically determinate truss
def test_both_formulations_give_the_state_at_a_first_yield_collapse(seed, dim, extra):
    """Where the first yield is collapse, the yielding member's row of the
    multiplier LCP has no term but its margin ``r - alpha N'Q_E``, which
    cancels to rounding noise there: at the box form's collapse factor it
    was ``-1e-11`` on terms of ``3e4`` in 5 of these 16 trusses, the rounded
    LCP a mechanism, and ``Truss.solve`` reported an unverified "solution"
    of ``1e11`` multipliers or ``max_iterations`` advising a larger
    ``max_iter``. Now each formulation gives the elastic state at the
    collapse factor, or at its own within rounding (``FACTOR_ROUNDING``)
    below it, where its rounded LCP has it."""
    truss, loads, path = first_yield_collapse_truss(np.random.default_rng(seed), dim, extra)
    alpha_c = path.collapse_factor
    Q_c = path.points[-1].member_forces  # elastic: proportional to the factor
    for factor in (alpha_c, alpha_c * (1.0 - 1e-14)):
        for formulation in ("box", "multiplier"):
            res = truss.solve(loads, factor, formulation=formulation)
            assert res.verified and res.status == "solved", (formulation, res.message)
            # the forces are unique (the displacements are not: at collapse any
            # flow of the mechanism is a state too)
            a = res.load_factor
            assert factor * (1.0 - Truss.FACTOR_ROUNDING) <= a <= max(factor, alpha_c)
            np.testing.assert_allclose(
                res.member_forces, Q_c * (a / alpha_c), rtol=0, atol=1e-10 * truss.yield_force.max()
            )


# the engine's "solution" fails the domain check; the engine ends singular
@pytest.mark.parametrize("extra", [0, 1])
def test_no_state_from_the_load_path_does_not_blame_the_iteration_limit(monkeypatch, extra):
    """Without the rounding allowance the multiplier LCP of a first-yield
    collapse has no state at the box form's collapse factor; the message
    says why, and no longer passes on the engine's advice to raise
    ``max_iter`` (the fallback starts from the exact branch choice, so the
    limit is not the cause)."""
    truss, loads, path = first_yield_collapse_truss(np.random.default_rng(0), 2, extra)
    monkeypatch.setattr(Truss, "FACTOR_ROUNDING", 0.0)
    res = truss.solve(loads, path.collapse_factor, formulation="multiplier")
    assert not res.verified and res.from_load_path
    assert res.message.startswith("no verified state: the load path's branch choice")
    assert "rounding" in res.message and "max_iter" not in res.message


# -- the flow rule's residual ---------------------------------------------------------


def _three_bars(two_sided=True):
    """The three-bar truss at 45 degrees under 50 kN: the vertical member 1
    yields in tension, the inclined members 0 and 2 stay elastic."""
    nodes = [(0, 0), (-1, 1), (0, 1), (1, 1)]
    truss = Truss(
        nodes,
        [(0, 1), (0, 2), (0, 3)],
        1e-4,
        2e11,
        2.5e8,
        {1: PIN, 2: PIN, 3: PIN},
        two_sided=two_sided,
    )
    loads = {0: (0.0, -50e3)}
    res = truss.solve(loads)
    assert res.verified and res.yield_state.tolist() == [0, 1, 0]
    u = res.displacements.ravel()[truss.free_dofs]
    return truss, res, u, truss.load_vector(loads)


@pytest.mark.parametrize("two_sided", [True, False])  # bars, wires
@pytest.mark.parametrize("sign", [-1.0, 1.0])
@pytest.mark.parametrize("eps", [2e-9, 1e-3])
def test_a_plastic_elongation_on_an_elastic_member_counts_in_proportion(two_sided, sign, eps):
    """``p`` of ``eps`` yield elongations on an elastic member, of either
    sign: the flow residual is ``eps`` relative to ``s_p``, so rounding
    (``2e-9``) passes and a real plastic elongation (``1e-3``) fails. It
    jumped to 1.71 for ``-2e-9`` once (the sign of any ``p`` above
    ``1e-9 s_p`` was taken at face value)."""
    truss, res, u, P = _three_bars(two_sided)
    p = np.array(res.plastic_elongation)
    y = truss.flexibility * truss.yield_force
    p[0] = sign * eps * y[0]
    flow = truss.check(res.member_forces, p, u, P)["flow"]
    assert flow == pytest.approx(eps * y[0] / max(np.abs(p).max(), y.max()), rel=1e-12)
    assert (flow <= binlin.plasticity.DOMAIN_TOL) == (eps < 1e-8)


def test_a_yielding_member_off_its_branch_fails_the_flow_rule():
    truss, res, u, P = _three_bars()
    Q, p = res.member_forces, res.plastic_elongation
    assert truss.check(Q, p, u, P)["flow"] <= 1e-15
    # the yielding member's elongation with the wrong sign counts in full
    s_p = max(np.abs(p).max(), (truss.flexibility * truss.yield_force).max())
    assert truss.check(Q, -p, u, P)["flow"] == pytest.approx(p[1] / s_p, rel=1e-12)
    # its force off the limit by 1 % with its plastic elongation kept
    low = np.array(Q)
    low[1] *= 0.99
    assert truss.check(low, p, u, P)["flow"] == pytest.approx(0.01 * Q[1] / truss.yield_force.max())


def test_load_path_states_with_rounding_level_plastic_elongations_are_verified():
    """Light hardening: member 1 yields in tension with ``p = -3.8e-12`` at
    its event, member 2 in compression with ``p = +7.5e-8`` (``1e-9`` of the
    largest); both states were reported unverified (flow 1.25 and 1.19)."""
    truss = Truss(
        [
            [0.13839925462536784, 0.8493968418872053],
            [0.0947962590942264, 1.0669592248425113],
            [1.6228704326026089, 0.8315743102489745],
            [0.8349004487482132, 1.4813422754195087],
        ],
        [[0, 2], [0, 3], [1, 3], [2, 3]],
        area=[
            2.740102283766094e-4,
            1.7294150422874583e-4,
            1.6220939684273594e-4,
            2.6934480633367857e-4,
        ],
        E=2e11,
        yield_stress=[287890981.3422788, 285008898.88134086, 288511319.6691692, 266395321.33643958],
        supports={0: PIN, 1: PIN},
        two_sided=[False, True, True, False],
        hardening=609934.0704968092,
    )
    loads = {
        3: (0.33865784838846696, 0.17391667562569166),
        2: (-2.6226673827521214, 0.2770707117178971),
    }
    path = truss.load_path(loads, 1e6)
    assert [p.yield_state.tolist() for p in path.points[1:3]] == [[0, 1, 0, 0], [0, 1, -1, 0]]
    for point in path.points:
        assert point.verified, point.message
        assert point.residuals["flow"] <= binlin.plasticity.DOMAIN_TOL
        cold = truss.solve(loads, point.load_factor)
        np.testing.assert_allclose(
            cold.member_forces, point.member_forces, rtol=0, atol=1e-12 * truss.yield_force.max()
        )


# -- the load path's curve, across degenerate events ----------------------------------


def random_frame(seed):
    """A random 2-D frame: a 2-4 by 2-4 perturbed grid, its bottom row
    pinned, nodes joined (most of them) to neighbours within 1.6 spacings,
    70% bars and 30% wires, hardening on about 30% of the members, and
    random loads on three free nodes. Such frames have many events, with
    members unloading; at some of them a member unloads as another yields
    and the frame is a mechanism for that one factor."""
    rng = np.random.default_rng(seed)
    nx, ny = int(rng.integers(2, 4)), int(rng.integers(2, 4))
    X = np.array([(i, j) for i in range(nx) for j in range(ny)], float)
    X += 0.2 * rng.standard_normal(X.shape)
    members = [
        (a, b)
        for a in range(len(X))
        for b in range(a + 1, len(X))
        if np.linalg.norm(X[a] - X[b]) < 1.6 and rng.random() < 0.85
    ]
    supports = {i * ny: PIN for i in range(nx)}
    m = len(members)
    two_sided = rng.random(m) < 0.7
    hardening = np.where(rng.random(m) < 0.3, rng.uniform(1e9, 1e10, m), 0.0)
    truss = Truss(
        X,
        members,
        rng.uniform(1e-4, 3e-4, m),
        2e11,
        rng.uniform(2e8, 4e8, m),
        supports,
        two_sided=two_sided,
        hardening=hardening,
    )
    free = [i for i in range(len(X)) if i not in supports]
    loads = {int(i): rng.standard_normal(2) * 1e4 for i in rng.choice(free, 3, replace=False)}
    return truss, loads


#: frames whose path has a degenerate event where the displacements jump
#: (198: the audit's, u_x of node 1 from 208.9 mm to 3.3 mm at 5.0859)
JUMPING_FRAMES = (55, 82, 166, 196, 198, 215, 246)


def _curve(path, alpha):
    """The member forces and displacements at ``alpha`` on the curve
    through the path's points, interpolated linearly in its factors."""
    f = path.factors
    forces = np.array([p.member_forces for p in path.points])
    n_nodes, dim = path.points[0].displacements.shape
    Q = np.array([np.interp(alpha, f, forces[:, i]) for i in range(forces.shape[1])])
    u = np.array(
        [[np.interp(alpha, f, path.displacement(i, j)) for j in range(dim)] for i in range(n_nodes)]
    )
    return Q, u


def _assert_same_state(truss, Q, u, res):
    np.testing.assert_allclose(Q, res.member_forces, rtol=0, atol=1e-9 * truss.yield_force.max())
    scale = max(float(np.abs(res.displacements).max()), float(np.abs(u).max()))
    np.testing.assert_allclose(u, res.displacements, rtol=0, atol=1e-7 * scale)


@pytest.mark.parametrize("seed", JUMPING_FRAMES + (20, 29))  # 20, 29: several events, no jump
def test_the_curve_through_the_path_points_is_exact(seed):
    """At the midpoint of every segment the curve through ``path.points``
    is the state a cold ``Truss.solve`` gives there. The path kept only the
    state leaving a degenerate event where the displacements jump, so on the
    segment before it the curve ran to the wrong end (95.18 mm where the
    truss has 197.97 mm, frame 198)."""
    truss, loads = random_frame(seed)
    path = truss.load_path(loads)
    f = path.factors
    assert np.all(np.diff(f) >= 0) and all(p.verified for p in path.points)
    assert all(p.solution.iterations == 0 for p in path.points)
    for a0, a1 in zip(f[:-1], f[1:], strict=True):
        if a1 > a0:
            mid = 0.5 * (a0 + a1)
            res = truss.solve(loads, mid)
            assert res.verified, res.message
            _assert_same_state(truss, *_curve(path, mid), res)
    jumps = np.flatnonzero(np.diff(f) == 0)
    assert (jumps.size > 0) == (seed in JUMPING_FRAMES)
    for k in jumps:
        # both states at the event's factor: the one arriving (the limit of
        # the segment before) and the one leaving (that of the segment after)
        arriving, leaving = path.points[k], path.points[k + 1]
        a = arriving.load_factor
        assert a in [e.factor for e in path.events]
        np.testing.assert_allclose(
            arriving.member_forces,
            leaving.member_forces,
            rtol=0,
            atol=1e-9 * truss.yield_force.max(),
        )
        jump = np.abs(leaving.displacements - arriving.displacements).max()
        assert jump > 1e-3 * np.abs(arriving.displacements).max()
        # and the curve runs into the one and out of the other (a step
        # beyond the certificate's resolution: within 1e-9 of the event the
        # state arriving passes the checks on the far side too)
        for side in (1 - 1e-6, 1 + 1e-6):
            res = truss.solve(loads, a * side)
            assert res.verified, res.message
            _assert_same_state(truss, *_curve(path, a * side), res)


def test_an_event_at_factor_max_is_reached():
    """A path stopped at ``factor_max`` equal to an event's factor reported
    the event as not reached (first yield or collapse nan, the collapse
    event missing); it is part of the path, with every point up to it."""
    truss = three_bar_truss(np.deg2rad(30.0))
    full = truss.load_path(LOAD)
    at_yield = truss.load_path(LOAD, full.first_yield_factor)
    assert at_yield.first_yield_factor == full.first_yield_factor
    assert np.isnan(at_yield.collapse_factor) and at_yield.events == full.events[:1]
    at_collapse = truss.load_path(LOAD, full.collapse_factor)
    assert at_collapse.collapse_factor == full.collapse_factor
    assert at_collapse.events == full.events
    # every event of a frame with degenerate ones, jumps included
    truss, loads = random_frame(198)
    full = truss.load_path(loads)
    for a in sorted({e.factor for e in full.events}):
        short = truss.load_path(loads, a)
        assert short.events == tuple(e for e in full.events if e.factor <= a)
        assert short.factors.tolist() == [x for x in full.factors.tolist() if x <= a]
        for p, q in zip(short.points, full.points[: len(short.points)], strict=True):
            np.testing.assert_array_equal(p.yield_state, q.yield_state)
        assert short.first_yield_factor == full.first_yield_factor
        if a == full.collapse_factor:
            assert short.collapse_factor == a
        else:
            assert np.isnan(short.collapse_factor)


# -- degenerate events: near-mechanisms, ties, collapse mechanisms ---------------------


def space_truss(seed, trial):
    """The ``trial``-th of a seeded run of random trusses, those that are
    mechanisms skipped as they are drawn: a 3 or 4 by 2 (by 2 in 3-D) grid
    perturbed by 0.1, 80% of the node pairs closer than 1.8 joined, 70%
    bars, the first two (four in 3-D) nodes pinned and random loads of
    1e4 N on the last two. Once members yield, the elastic rest can be
    nearly a mechanism."""
    rng = np.random.default_rng(seed)
    for _ in range(trial + 1):
        dim = int(rng.choice([2, 3]))
        nx = int(rng.integers(3, 5))
        grid = [(i, j) for i in range(nx) for j in range(2)]
        if dim == 3:
            grid = [(i, j, k) for i in range(nx) for j in range(2) for k in range(2)]
        X = [np.array(q, float) + rng.normal(0, 0.1, dim) for q in grid]
        n = len(X)
        pairs = [
            (a, b) for a in range(n) for b in range(a + 1, n) if np.linalg.norm(X[a] - X[b]) < 1.8
        ]
        members = [
            pairs[i] for i in rng.choice(len(pairs), size=int(len(pairs) * 0.8), replace=False)
        ]
        supports = {i: (True,) * dim for i in range(2 if dim == 2 else 4)}
        m = len(members)
        try:
            truss = Truss(
                X,
                members,
                area=rng.uniform(1e-4, 5e-4, m),
                E=2e11,
                yield_stress=rng.uniform(2e8, 4e8, m),
                supports=supports,
                two_sided=rng.random(m) < 0.7,
            )
        except binlin.ProblemError:
            continue
        loads = {n - 1: rng.normal(0, 1, dim) * 1e4, n - 2: rng.normal(0, 1, dim) * 1e4}
    return truss, loads


#: (seed, trial, whether the displacements jump) of space trusses whose
#: path meets a member yielding into a near-mechanism: one closed by another
#: member, unloading, with a tiny stiffness (the displacements jump, by 690 m
#: in the audit's (1, 46)), or the elastic rest itself (2, 76). The path
#: stopped there ("stuck at a degenerate event", 1.3e-6, 3.5e-7 and 1.1e-6
#: below the LP's collapse factor)
NEAR_MECHANISMS = ((1, 46, True), (2, 76, False), (3, 139, True))


@pytest.mark.parametrize("seed, trial, jumps", NEAR_MECHANISMS)
@pytest.mark.parametrize("formulation", ["box", "multiplier"])
def test_a_near_mechanism_is_followed_to_the_lp_collapse(seed, trial, jumps, formulation):
    """The path follows the near-mechanism, across the jump of the
    displacements where there is one, to the collapse factor of the
    limit-analysis LP; every point, and the state Truss.solve gives inside
    the last segments in either formulation, is verified and on the curve
    through the points."""
    truss, loads = space_truss(seed, trial)
    path = truss.load_path(loads)
    lp = truss.collapse_factor(loads, method="lp")
    assert rel(path.collapse_factor, lp) <= 1e-9
    assert all(p.verified for p in path.points)
    f = path.factors
    at = np.flatnonzero(np.diff(f) == 0)
    assert (at.size > 0) == jumps
    for k in at:
        arriving, leaving = path.points[k], path.points[k + 1]
        np.testing.assert_allclose(
            leaving.member_forces, arriving.member_forces, atol=1e-9 * truss.yield_force.max()
        )
        assert np.abs(leaving.displacements - arriving.displacements).max() > 1.0  # m
    # certified states of a near-mechanism (condition 1e13) agree only to
    # about cond * tol: the engine's differ from the exact ones by up to 3e-4
    # of the largest force, the curve's by 5e-7; the wrong side of a jump
    # would be off by the whole jump
    segments = [(a0, a1) for a0, a1 in zip(f[:-1], f[1:], strict=True) if a1 > a0]
    for a0, a1 in segments[-3:]:
        mid = 0.5 * (a0 + a1)
        res = truss.solve(loads, mid, formulation=formulation)
        assert res.verified, res.message
        Q, u = _curve(path, mid)
        np.testing.assert_allclose(res.member_forces, Q, atol=1e-3 * truss.yield_force.max())
        np.testing.assert_allclose(res.displacements, u, atol=1e-2 * np.abs(u).max())
    # beyond the certificate's resolution (Truss.COLLAPSE_RESOLUTION)
    assert truss.solve(loads, lp * (1 + 1e-7), formulation=formulation).collapsed


def symmetric_fan():
    """Five bars from a loaded node to supports above it, symmetric in pairs:
    under a vertical load each pair yields together."""
    angles = np.deg2rad([-50.0, -25.0, 0.0, 25.0, 50.0])
    X = [(0.0, 0.0)] + [(np.sin(a), 1.0) for a in angles]
    return Truss(
        X,
        [(0, i) for i in range(1, 6)],
        [1e-4, 1.5e-4, 1e-4, 1.5e-4, 1e-4],
        E,
        SY,
        {i: PIN for i in range(1, 6)},
    )


def test_members_yielding_together_share_a_point():
    """A pair of members reaching yield at the same factor changes branch
    together, as the LCP of their rates decides, at one point; the path
    had two points at that factor, as at a jump of the displacements."""
    truss = symmetric_fan()
    path = truss.load_path(LOAD)
    f = path.factors
    assert np.all(np.diff(f) > 0) and all(p.verified for p in path.points)
    by_factor = {}
    for e in path.events:
        by_factor.setdefault(e.factor, []).append(e.member)
    assert sorted(map(sorted, by_factor.values())) == [[0], [1, 3], [2]]  # collapse: names one
    assert rel(path.collapse_factor, truss.collapse_factor(LOAD, method="lp")) <= RTOL
    for a0, a1 in zip(f[:-1], f[1:], strict=True):
        res = truss.solve(LOAD, 0.5 * (a0 + a1))
        assert res.verified
        _assert_same_state(truss, *_curve(path, 0.5 * (a0 + a1)), res)


def test_a_collapse_the_kinematic_bound_does_not_confirm_is_an_error(monkeypatch):
    """A mechanism whose kinematic bound (and LP factor) lies beyond the
    factor at which it forms ends the path in an error that names the
    bounds and what to use instead, never in a collapse factor it cannot
    vouch for; Truss.solve above the LP's factor is collapse. (Forced here:
    exactly the three-bar truss's collapse mechanism, with a resolution
    below zero.)"""
    truss = three_bar_truss(np.deg2rad(45.0))
    monkeypatch.setattr(Truss, "COLLAPSE_RESOLUTION", -1e-6)
    with pytest.raises(binlin.NumericalError) as info:
        truss.load_path(LOAD)
    message = str(info.value)
    assert "yields and the members still elastic form a mechanism to rounding" in message
    assert "kinematic bound on the collapse factor" in message
    assert "limit-analysis LP's factor" in message and "collapse_factor(method='lp')" in message
    # above the LP's factor Truss.solve still knows it is collapse
    Pc = three_bar_collapse_load(np.deg2rad(45.0), truss.area[0], truss.yield_stress[0])
    for formulation in ("box", "multiplier"):
        res = truss.solve(LOAD, 1.01 * Pc, formulation=formulation)
        assert res.collapsed and rel(res.collapse_factor, Pc) <= RTOL


# -- results are read-only ------------------------------------------------------------

ARRAYS = ("member_forces", "plastic_elongation", "displacements", "yield_state")


def _assert_read_only(res):
    for name in ARRAYS:
        arr = getattr(res, name)
        with pytest.raises(ValueError, match="read-only"):
            arr[...] = 0
        assert not arr.flags.writeable and (arr.base is None or not arr.base.flags.writeable)


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
def test_result_arrays_are_read_only(formulation):
    truss = three_bar_truss(np.deg2rad(45.0))
    res = truss.solve(LOAD, 5e4, formulation=formulation)
    assert res.verified
    _assert_read_only(res)  # zeroing the forces once left verified=True
    _assert_read_only(truss.solve(LOAD, 1e5, formulation=formulation))  # collapse
    for point in truss.load_path(LOAD).points:
        _assert_read_only(point)
    # a copy is the caller's to change
    forces = np.array(res.member_forces)
    forces[:] = 0.0
    assert np.all(res.member_forces != 0.0)


# -- the branches each formulation names ----------------------------------------------


def _fan() -> Truss:
    """Five members from a loaded node to supports above and below it, one of
    them a wire and one hardening: under MIXED_LOAD members yield in tension
    and in compression while others, the wire in compression among them,
    stay elastic."""
    return Truss(
        [(0, 0), (-1, 1), (0, 1), (1, 1), (-1, -1), (1, -1)],
        [(0, 1), (0, 2), (0, 3), (0, 4), (0, 5)],
        [1e-4, 1.2e-4, 0.9e-4, 1.1e-4, 1e-4],
        E,
        SY,
        {k: PIN for k in range(1, 6)},
        two_sided=[True, True, True, True, False],
        hardening=[0.0, 1e9, 0.0, 0.0, 0.0],
    )


MIXED_LOAD = {0: (1.0, -0.3)}


def _member_status(truss: Truss, res) -> np.ndarray:
    """+1 / -1 / 0 per member from its force and plastic elongation alone:
    yielding in tension, in compression, elastic."""
    Q, p = res.member_forces, res.plastic_elongation
    limit = truss.yield_force + truss.hardening_stiffness * np.abs(p)
    s_p = float((truss.flexibility * truss.yield_force).max())
    status = np.zeros(truss.n_members, dtype=int)
    for i in range(truss.n_members):
        if abs(p[i]) <= 1e-9 * s_p:
            limit_i = limit[i] if truss.two_sided[i] else np.inf
            assert -limit_i < Q[i] < limit[i], f"member {i}: elastic beyond its yield force"
        else:
            status[i] = int(np.sign(p[i]))
            np.testing.assert_allclose(Q[i], status[i] * limit[i], rtol=1e-9)
    return status


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
@pytest.mark.parametrize("factor", [1.2e5, 1.6e5])
def test_each_zone_is_on_the_branch_describe_branches_names_for_it(formulation, factor):
    """The multiplier form once called its yielding rows 'elastic', and the
    box form said a yielding member had zero force, with two branches for a
    bar's three: the branch named for each zone's solution state is now what
    the member does, and its stated law holds for the zone's z and w."""
    truss = _fan()
    system = truss.system(MIXED_LOAD, factor, formulation)
    res = system.solve()
    assert res.verified
    branches = {b.state: b for b in system.branches()}
    assert len(branches) == len(system.branches())
    text = system.describe_branches()
    assert text.startswith(f"{system.n_zones} zones; ")
    for b in branches.values():
        assert f"branch '{b.name}': {b.law}" in text
    status = _member_status(truss, res)
    np.testing.assert_array_equal(res.yield_state, status)
    sol = res.solution
    z, w, lower, upper = sol.z, sol.w, system.to_lcp().lower, system.to_lcp().upper
    seen = set()
    for k in range(system.n_zones):
        name = branches[int(sol.state[k])].name
        seen.add(name)
        if formulation == "box":
            member, sign = k, status[k]
            expected = {0: "elastic", 1: "yielding in tension", -1: "yielding in compression"}
            assert name == expected[sign], f"member {k}"
            # "w = -p": the plastic elongation in the form's length unit
            assert w[k] * system.form.length_scale == pytest.approx(-res.plastic_elongation[k])
            if sign == 0:
                assert abs(w[k]) <= 1e-12 and lower[k] < z[k] < upper[k]
            else:
                assert z[k] == (upper[k] if sign > 0 else lower[k]) and sign * w[k] < 0
        else:
            N = system.form.N
            member = int(np.abs(N[:, k]).argmax())
            yielding = status[member] == N[member, k]
            assert name == ("yielding" if yielding else "elastic"), f"mode {k}"
            scale = float(np.abs(system.to_lcp().q).max())
            if yielding:
                assert abs(w[k]) <= 1e-9 * scale and z[k] > 0
            else:
                assert z[k] == 0 and w[k] > 0
    # every branch is exercised: tension and compression yield, elastic
    assert seen == {b.name for b in system.branches()}


def test_describe_branches_of_each_formulation():
    truss = _fan()
    multiplier = truss.system(MIXED_LOAD, 1e5, "multiplier").describe_branches()
    assert multiplier == (
        "9 zones; branch 'yielding': yield margin = 0, plastic multiplier >= 0; "
        "branch 'elastic': plastic multiplier = 0, yield margin >= 0"
    )
    box = truss.system(MIXED_LOAD, 1e5).describe_branches()
    assert box.startswith("5 zones; branch 'elastic': w = -p = 0")
    assert "branch 'yielding in tension': z = r, w = -p <= 0" in box
    assert "branch 'yielding in compression': z = -r (bars only), w = -p >= 0" in box


# -- coinciding nodes ---------------------------------------------------------------


@pytest.mark.parametrize(
    "origin, size", [(0.0, 1e-6), (1e7, 1e-6), (1e7, 1.0), (-3e11, 1.0), (-3e11, 1e4), (0.0, 1e4)]
)
def test_a_truss_far_from_the_origin_is_the_truss_at_it(origin, size):
    """Nodes 1e-6 apart near 1e7 were refused as coinciding (the test was
    relative to the largest coordinate): wherever it lies, a truss of distinct
    nodes is accepted and collapses at the load its shape gives."""
    nodes = np.array([(0, 0), (-1, 1), (0, 1), (1, 1)]) * size
    supports = {1: PIN, 2: PIN, 3: PIN}
    here = Truss(nodes, [(0, 1), (0, 2), (0, 3)], A, E, SY, supports)
    there = Truss(nodes + origin, [(0, 1), (0, 2), (0, 3)], A, E, SY, supports)
    res = there.solve(LOAD, 0.5 * here.collapse_factor(LOAD))
    assert res.verified
    # the coordinates' rounding changes the shape by ulp(origin) / size
    rtol = 1e-12 + 10 * np.spacing(abs(origin)) / size
    assert there.collapse_factor(LOAD) == pytest.approx(here.collapse_factor(LOAD), rel=rtol)


@pytest.mark.parametrize("origin", [0.0, 1.0, 1e7, -3e11])
@pytest.mark.parametrize("ulps", [0, 1, 8])
def test_nodes_within_rounding_of_each_other_coincide(origin, ulps):
    # node 3 lies ulps units in the last place from node 0, whose rounding
    # alone then sets the member's direction
    x = origin + ulps * np.spacing(max(abs(origin), 1.0))
    nodes = [(origin, origin), (origin - 1, origin + 1), (origin + 1, origin + 1), (x, origin)]
    with pytest.raises(binlin.ProblemError, match=r"members\[2\]: joins nodes 0 and 3.*coincide"):
        Truss(nodes, [(0, 1), (0, 2), (0, 3)], A, E, SY, {1: PIN, 2: PIN, 3: PIN})


def test_a_member_nothing_beside_the_longest_has_zero_length():
    nodes = [(0, 0), (-1, 1), (1, 1), (1e-13, 0)]
    with pytest.raises(binlin.ProblemError, match=r"members\[2\].*coincide \(zero length"):
        Truss(nodes, [(0, 1), (0, 2), (0, 3)], A, E, SY, {1: PIN, 2: PIN, 3: PIN})


def test_lengths_that_overflow_are_named():
    nodes = np.array([(0, 0), (-1, 1), (0, 1), (1, 1)]) * 1e160
    with pytest.raises(binlin.ProblemError, match=r"members\[0\].*overflows.*larger unit"):
        Truss(nodes, [(0, 1), (0, 2), (0, 3)], A, E, SY, {1: PIN, 2: PIN, 3: PIN})


# -- warm starts from a member state -------------------------------------------------


def _yielding_system(sign: float, formulation: str):
    """The three-bar truss between first yield and collapse: the vertical
    bar yields in tension (``sign`` 1) or in compression (-1)."""
    th = np.deg2rad(35.0)
    truss = three_bar_truss(th, L, A, E, SY)
    loads = {0: (0.0, -sign)}
    alpha = 0.5 * (three_bar_first_yield_load(th, A, SY) + three_bar_collapse_load(th, A, SY))
    return truss, loads, alpha, truss.system(loads, alpha, formulation)


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_warm_start_from_a_member_state(formulation, sign):
    """initial_state's docstring said binlin.solve warm-starts from it, but
    init reads an int8 array as row indices (``[1, 0, 0, 0, 0]`` meant rows
    1 and 0): the start asked for was not the one taken. warm_start is the
    ``init`` that carries it, bounds included (a boolean mask would put a
    bar yielding in tension at its compressive bound)."""
    truss, loads, alpha, system = _yielding_system(sign, formulation)
    res = system.solve()
    assert res.verified and res.yield_state.tolist() == [int(sign), 0, 0]
    state = system.initial_state(res.yield_state)
    np.testing.assert_array_equal(state, res.solution.state)
    warm = system.warm_start(res.yield_state)
    assert isinstance(warm, binlin.Solution) and warm.success and warm.iterations == 0
    np.testing.assert_array_equal(warm.state, state)
    again = binlin.solve(system, init=warm)
    assert again.success and again.iterations == 0
    np.testing.assert_allclose(again.z, res.solution.z, rtol=0, atol=1e-12)
    via_truss = truss.solve(loads, alpha, formulation=formulation, init=warm)
    assert via_truss.verified and via_truss.solution.iterations == 0
    assert not via_truss.from_load_path
    # a wrong member state is a start, not a solution: the solve corrects it
    wrong = system.warm_start([0, 0, 0])
    assert not wrong.success and wrong.state.tolist() == system.initial_state([0, 0, 0]).tolist()
    fixed = binlin.solve(system, init=wrong)
    assert fixed.success and fixed.iterations >= 1
    np.testing.assert_array_equal(fixed.state, state)


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
@pytest.mark.parametrize(
    "members, match",
    [
        (np.array([5, 5, 0]), "^members: member 0 has state 5"),
        ([0, 0.5, 0], "^members: member 1 has state 0.5"),
        ([0, 0, np.nan], "^members: member 2 has state nan"),
        (np.array([5, 5], dtype=np.int8), r"^members: expected 3 member states .*shape \(2,\)"),
        ([], r"^members: expected 3 member states .*shape \(0,\)"),
        (np.zeros((3, 1)), r"^members: expected 3 member states .*shape \(3, 1\)"),
        (None, "^members: "),
        ("abc", "^members: cannot be read"),
        ([[1, 0], [0]], "^members: cannot be read"),
        ([True, False, False], "^members: holds booleans"),
        ([1 + 1j, 0, 0], "^members: has complex entries"),
    ],
    ids=repr,
)
def test_initial_state_checks_the_member_state(formulation, members, match):
    """``initial_state([5, 5])`` returned ``[5 5 0 0]``, ``[]`` returned
    ``[0 0]``, None gave numpy's concatenate ValueError."""
    system = three_bar_truss(np.deg2rad(35.0)).system(LOAD, 1.0, formulation)
    with pytest.raises(binlin.ProblemError, match=match):
        system.initial_state(members)
    with pytest.raises(binlin.ProblemError, match=match):
        system.warm_start(members)


@pytest.mark.parametrize("formulation", ["box", "multiplier"])
def test_a_wire_does_not_yield_in_compression(formulation):
    system = three_bar_truss(np.deg2rad(35.0), two_sided=False).system(LOAD, 1.0, formulation)
    with pytest.raises(binlin.ProblemError, match="^members: member 2 is a wire"):
        system.initial_state([1, 0, -1])
    assert system.initial_state([1, 0, 0]).shape == (system.to_lcp().n,)
