"""The energy QP of binlin.qp: the mapping (multiplier rows, free QP variables,
eliminated saddle rows, box bounds) on problems with known solutions, for
every installed backend."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import binlin
from binlin import testing

qp = pytest.importorskip("binlin.qp")

#: accurate settings per backend; the others run at their defaults
_ACCURATE = {
    "osqp": {"eps_abs": 1e-11, "eps_rel": 1e-11, "max_iter": 100000, "polishing": True},
    "cvxpy-osqp": {"eps_abs": 1e-11, "eps_rel": 1e-11, "max_iter": 100000, "polish": True},
    "qpsolvers-osqp": {"eps_abs": 1e-11, "eps_rel": 1e-11, "max_iter": 100000, "polishing": True},
    "qpsolvers-clarabel": {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12},
    "cvxpy-clarabel": {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12},
    "qpsolvers-proxqp": {"eps_abs": 1e-12},
}
#: the backends compared with exact answers (scs and highs are not offered)
SOLVERS = qp.qp_solvers()


def _solve(problem, solver):
    return qp.solve_qp(problem, solver, **_ACCURATE.get(solver, {}))


def test_some_backend_installed():
    assert "osqp" in SOLVERS or any(s.startswith("qpsolvers-") for s in SOLVERS)


@pytest.mark.parametrize("solver", SOLVERS)
def test_plain_lcp_known_solution(solver):
    # both zones active: z = M^{-1}(-q) = (4/3, 7/3), w = 0
    r = _solve(binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0]), solver)
    assert r.solved, r.status
    np.testing.assert_allclose(r.z, [4 / 3, 7 / 3], atol=1e-7)
    np.testing.assert_allclose(r.w, [0.0, 0.0], atol=1e-7)
    # objective 1/2 z'Mz + q'z = -1/2 z'(-q) at the interior solution
    assert r.objective == pytest.approx(-0.5 * (5 * 4 / 3 + 6 * 7 / 3), rel=1e-7)


def test_to_qp_check_convex_takes_only_a_bool():
    with pytest.raises(binlin.ParameterError, match="check_convex: expected True or False"):
        qp.to_qp(binlin.LCP(np.eye(2), [-1.0, 1.0]), check_convex="no")


@pytest.mark.parametrize("solver", SOLVERS)
def test_contact_multiplier_is_minus_approach(solver):
    # W = I, v = (0, 2, 3), F = 1: all force on zone 0, f = (1, 0, 0), D = 1,
    # gaps (0, 1, 2); z = (f, -D), so the equilibrium multiplier is -D = -1
    W = np.eye(3)
    M = np.block([[W, np.ones((3, 1))], [np.ones((1, 3)), np.zeros((1, 1))]])
    p = binlin.LCP(M, [0.0, 2.0, 3.0, -1.0], free=[3])
    form = qp.to_qp(p)
    assert form.form == "direct"
    assert form.multipliers.tolist() == [3] and form.variables.tolist() == [0, 1, 2]
    r = _solve(form, solver)
    assert r.solved, r.status
    np.testing.assert_allclose(r.z, [1.0, 0.0, 0.0, -1.0], atol=1e-6)
    np.testing.assert_allclose(r.w, [0.0, 1.0, 2.0, 0.0], atol=1e-6)
    # the stored energy 1/2 f'Wf + v'f at the optimum
    assert r.objective == pytest.approx(0.5, abs=1e-6)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("q1, expected", [(1.0, [1.0, 0.0]), (-5.0, [-1 / 3, 8 / 3])])
def test_free_row_as_qp_variable(solver, q1, expected):
    # M(F, F) = 2 != 0: z_0 is an unconstrained QP variable, z_1 >= 0
    p = binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-2.0, q1], free=[0])
    form = qp.to_qp(p)
    assert form.form == "direct" and form.multipliers.size == 0 and form.k == 2
    r = _solve(form, solver)
    assert r.solved, r.status
    np.testing.assert_allclose(r.z, expected, atol=1e-6)
    assert abs(r.w[0]) < 1e-6


def _saddle_problem(q):
    # zone 0, free rows 1, 2 with M(F, F) = [[0, 1], [1, 0]]: indefinite,
    # non-singular; no free row is a multiplier row (each couples to the other)
    M = np.array([[1.0, 1.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    return binlin.LCP(M, q, free=[1, 2])


@pytest.mark.parametrize("solver", SOLVERS)
def test_saddle_free_rows_are_eliminated(solver):
    # rows 1, 2: z0 + z2 + q1 = 0 and z1 + q2 = 0, so z1 = -q2, z2 = -q1 - z0;
    # row 0: w0 = z0 + z1 + q0 = z0 - q2 + q0; with q = (-1, 0.5, 3): w0 = z0 - 4,
    # so z0 = 4 (active), z2 = -4.5, z1 = -3
    p = _saddle_problem([-1.0, 0.5, 3.0])
    form = qp.to_qp(p)
    assert form.form == "eliminated"
    assert form.eliminated.tolist() == [1, 2] and form.variables.tolist() == [0]
    r = _solve(form, solver)
    assert r.solved, r.status
    np.testing.assert_allclose(r.z, [4.0, -3.0, -4.5], atol=1e-6)
    assert r.certificate.ok


@pytest.mark.parametrize("solver", SOLVERS)
def test_box_bounds(solver):
    # M = I: z = clip(-q, 0, u)
    q = np.array([-2.0, 0.5, -0.3])
    p = binlin.LCP(np.eye(3), q, upper=[1.0, 1.0, 1.0])
    r = _solve(p, solver)
    assert r.solved, r.status
    np.testing.assert_allclose(r.z, [1.0, 0.0, 0.3], atol=1e-6)
    np.testing.assert_allclose(r.w, np.eye(3) @ r.z + q, atol=1e-12)


@pytest.mark.parametrize(
    "solver", [s for s in SOLVERS if s in ("osqp", "qpsolvers-daqp", "qpsolvers-quadprog")]
)
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 25))
def test_planted_contact_matches(solver, seed, n):
    pl = testing.bordered_contact_planted(n, np.random.default_rng(seed), fraction=0.5)
    r = _solve(pl.problem, solver)
    assert r.solved, r.status
    np.testing.assert_allclose(r.z, pl.z, atol=1e-6 * np.abs(pl.z).max())


def test_result_is_frozen_and_recomputes_w():
    p = binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0])
    r = qp.solve_qp(p, SOLVERS[0])
    with pytest.raises(AttributeError):
        r.z = None  # type: ignore[misc]
    with pytest.raises(ValueError):
        r.z[0] = 1.0
    np.testing.assert_allclose(r.w, p.operator.matvec(r.z) + p.q)
    assert r.seconds > 0


def test_non_symmetric_is_refused():
    with pytest.raises(binlin.ProblemError, match="not symmetric"):
        qp.to_qp(binlin.LCP([[1.0, 2.0], [0.0, 1.0]], [-1.0, -1.0]))


def test_non_convex_is_refused():
    with pytest.raises(binlin.ProblemError, match="not positive semidefinite"):
        qp.to_qp(binlin.LCP([[0.0, 1.0], [1.0, 0.0]], [-1.0, -1.0]))


def test_unknown_solver():
    with pytest.raises(binlin.ParameterError, match="unknown QP solver"):
        qp.solve_qp(binlin.LCP([[1.0]], [-1.0]), "gurobi-direct")


@pytest.mark.parametrize("solver", SOLVERS)
def test_settings_a_backend_refuses_raise_parameter_error(solver):
    # each backend has its own exception for these (TypeError, ValueError,
    # AttributeError, OSQPException, cvxpy's SolverError)
    with pytest.raises(binlin.ParameterError, match=r"settings: .*refused \['no_such_setting'\]"):
        qp.solve_qp(binlin.LCP([[2.0]], [-1.0]), solver, no_such_setting=3)


def test_a_failing_backend_is_a_numerical_error(monkeypatch):
    def broken(form, settings):
        raise RuntimeError("segfault avoided")

    monkeypatch.setattr(qp, "_solve_osqp", broken)
    with pytest.raises(binlin.NumericalError, match="'osqp' failed .*segfault avoided"):
        qp.solve_qp(binlin.LCP([[2.0]], [-1.0]), "osqp")


def test_missing_dependency(monkeypatch):
    monkeypatch.setitem(sys.modules, "osqp", None)  # makes `import osqp` fail
    with pytest.raises(binlin.MissingDependencyError, match="pip install"):
        qp.solve_qp(binlin.LCP([[1.0]], [-1.0]), "osqp")


@pytest.mark.parametrize(
    ("solver", "package"), [("cvxpy-osqp", "osqp"), ("cvxpy-clarabel", "clarabel")]
)
def test_a_backend_missing_behind_cvxpy_is_a_missing_dependency(monkeypatch, solver, package):
    pytest.importorskip("cvxpy")
    monkeypatch.setitem(sys.modules, package, None)
    with pytest.raises(
        binlin.MissingDependencyError, match=f"'{package}': pip install 'binlin\\[qp\\]'"
    ):
        qp.solve_qp(binlin.LCP([[1.0]], [-1.0]), solver)


@pytest.mark.parametrize(
    ("name", "package", "extra"),
    [("daqp", "daqp", "qp-peers"), ("proxqp", "proxsuite", "qp-peers"), ("osqp", "osqp", "qp")],
)
def test_a_missing_qpsolvers_backend_names_its_package_and_extra(monkeypatch, name, package, extra):
    qps = pytest.importorskip("qpsolvers")
    monkeypatch.setattr(qps, "available_solvers", [s for s in qps.available_solvers if s != name])
    with pytest.raises(binlin.MissingDependencyError) as info:
        qp.solve_qp(binlin.LCP([[1.0]], [-1.0]), f"qpsolvers-{name}")
    assert info.value.package == package and info.value.extra == extra
    assert f"pip install 'binlin[{extra}]' (or pip install {package})" in str(info.value)


def test_missing_qpsolvers_points_at_the_peers_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "qpsolvers", None)
    with pytest.raises(binlin.MissingDependencyError, match=r"binlin\[qp-peers\]"):
        qp.solve_qp(binlin.LCP([[1.0]], [-1.0]), "qpsolvers-daqp")


@pytest.mark.parametrize("solver", ["qpsolvers-bogus", "qpsolvers-", "qpsolvers-scs", "qpsolvers"])
def test_unknown_qpsolvers_names_are_parameter_errors(solver):
    with pytest.raises(binlin.ParameterError, match=f"solver: unknown QP solver '{solver}'"):
        qp.solve_qp(binlin.LCP([[1.0]], [-1.0]), solver)


@pytest.mark.parametrize("solver", [None, 3, ["osqp"]])
def test_a_solver_that_is_not_a_name_is_a_parameter_error(solver):
    with pytest.raises(binlin.ParameterError, match="solver: expected the name of a QP solver"):
        qp.solve_qp(binlin.LCP([[1.0]], [-1.0]), solver)


#: a PSD M (eigenvalue ~1e-17) on which quadprog reported z = (-16, 0, 0) as found
_SINGULAR_M = [
    [0.08925040945850751, -0.2663975691733853, -0.2968092978837688],
    [-0.2663975691733853, 0.8683053870036589, 1.0077948027544474],
    [-0.2968092978837688, 1.0077948027544474, 1.1900884129250227],
]


@pytest.mark.skipif("qpsolvers-quadprog" not in SOLVERS, reason="quadprog not installed")
@pytest.mark.parametrize(
    ("problem", "settings"),
    [
        (
            binlin.LCP(
                _SINGULAR_M,
                [0.4705541181879474, -3.2522666569266905, -1.8293298692701352],
                free=[0],
                lower=[-np.inf, -0.3030324268193135, -0.2784256121007733],
                upper=[np.inf, 1.1676144588239699, 1.2568223884369298],
            ),
            {},
        ),
        # once blamed on the setting ("refused ['verbose']")
        (binlin.LCP(np.zeros((2, 2)), [1.0, 2.0]), {"verbose": False}),
    ],
)
def test_quadprog_refuses_a_hessian_that_is_not_positive_definite(problem, settings):
    with pytest.raises(
        binlin.ProblemError,
        match="'qpsolvers-quadprog' needs a positive definite P.*another solver",
    ):
        qp.solve_qp(problem, "qpsolvers-quadprog", **settings)


def test_a_backend_failing_also_without_the_settings_is_not_blamed_on_them(monkeypatch):
    def broken(form, settings):
        raise RuntimeError("no convergence")

    monkeypatch.setattr(qp, "_solve_osqp", broken)
    with pytest.raises(binlin.NumericalError, match="'osqp' failed .*no convergence"):
        qp.solve_qp(binlin.LCP([[2.0]], [-1.0]), "osqp", eps_abs=1e-8)


@pytest.mark.skipif("osqp" not in SOLVERS, reason="osqp not installed")
def test_a_backend_failing_only_with_the_settings_blames_them(monkeypatch):
    real = qp._solve_osqp

    def picky(form, settings):
        if settings:
            raise RuntimeError("bad value")
        return real(form, settings)

    monkeypatch.setattr(qp, "_solve_osqp", picky)
    with pytest.raises(binlin.ParameterError, match=r"refused \['eps_abs'\] .*bad value"):
        qp.solve_qp(binlin.LCP([[2.0]], [-1.0]), "osqp", eps_abs=1e-8)


#: problems whose QP has no solution (binlin proves each LCP infeasible)
_NO_SOLUTION = {
    "unbounded, M = 0": binlin.LCP([[0.0]], [-1.0]),
    "unbounded, M singular": binlin.LCP([[1.0, -1.0], [-1.0, 1.0]], [-1.0, -1.0]),
    "contact pulled apart": binlin.LCP(
        np.block([[np.eye(2), np.ones((2, 1))], [np.ones((1, 2)), np.zeros((1, 1))]]),
        [0.0, 0.0, 1.0],
        free=[2],
    ),
    "contradictory equalities": binlin.LCP(
        [[1.0, 1.0, 1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [0.0, -1.0, -2.0], free=[1, 2]
    ),
}


@pytest.mark.parametrize("solver", [s for s in SOLVERS if s != "qpsolvers-quadprog"])
@pytest.mark.parametrize("name", list(_NO_SOLUTION))
def test_no_solution_gives_no_point(solver, name):
    # OSQP fills x with its placeholder NaN, which OSQP 1.x stores as the finite
    # 2143289344.0: it was passed on as z, with a finite objective and, on the
    # singular M, certificate.ok = True; cvxpy's duals on an infeasible QP are its
    # certificate, and were passed on as the multipliers
    r = qp.solve_qp(_NO_SOLUTION[name], solver)
    assert not (r.solved and r.certificate.ok)
    if not r.solved:  # DAQP claims a point on contradictory equalities
        assert np.all(np.isnan(r.z)) and np.all(np.isnan(r.w)) and np.isnan(r.objective)
        assert not r.certificate.ok and "certificate_ok=False" in repr(r)


@pytest.mark.skipif("osqp" not in SOLVERS, reason="osqp not installed")
def test_osqp_keeps_its_iterate_at_the_iteration_limit():
    r = qp.solve_qp(binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0]), "osqp", max_iter=1)
    assert r.status == "maximum iterations reached" and not r.solved
    assert np.all(np.isfinite(r.z)) and np.isfinite(r.objective)


#: every backend name solve_qp takes, installed or not (the check runs first)
_ALL_BACKENDS = ["osqp", "cvxpy-osqp", "cvxpy-clarabel"] + [
    f"qpsolvers-{name}" for name in qp._QPSOLVERS_OK
]


@pytest.mark.parametrize("solver", _ALL_BACKENDS)
@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("eps_abs", -1.0, "a finite number > 0"),
        ("eps_abs", float("nan"), "a finite number > 0"),
        ("eps_abs", 0.0, "a finite number > 0"),
        ("tol_gap_abs", -1.0, "a finite number > 0"),
        ("tol_feas", np.inf, "a finite number > 0"),
        ("primal_tol", -1e-9, "a finite number > 0"),
        ("eps_rel", -1.0, "a finite number >= 0"),
        ("tol_gap_rel", float("nan"), "a finite number >= 0"),
        ("eps_abs", True, "a finite number > 0"),
        ("eps_abs", "1e-8", "a finite number > 0"),
        ("max_iter", 0, "an integer >= 1"),
        ("max_iter", 1e5, "an integer >= 1"),
        ("iter_limit", True, "an integer >= 1"),
    ],
)
def test_bad_tolerances_and_limits_are_refused_before_the_call(
    monkeypatch, solver, name, value, message
):
    # the backends answered these each their own way: a ParameterError, a status
    # 'solver_error', 'optimal' with a failing certificate, accepted, or (ProxQP at
    # eps_abs = -1) 50 s of iterations on a 2x2
    def called(*args):
        raise AssertionError("the backend was called")

    for backend in ("_solve_osqp", "_solve_cvxpy", "_solve_qpsolvers"):
        monkeypatch.setattr(qp, backend, called)
    with pytest.raises(binlin.ParameterError, match=f"^{name}: must be {message}, got"):
        qp.solve_qp(binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0]), solver, **{name: value})


@pytest.mark.skipif("osqp" not in SOLVERS, reason="osqp not installed")
def test_a_zero_relative_tolerance_is_accepted():
    p = binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0])
    r = qp.solve_qp(p, "osqp", eps_abs=1e-11, eps_rel=0.0, max_iter=np.int64(100000))
    assert r.solved and r.certificate.ok


@pytest.mark.skipif("cvxpy-osqp" not in SOLVERS, reason="cvxpy with OSQP not installed")
def test_cvxpy_passes_a_refused_setting_on_as_a_parameter_error():
    # cvxpy wraps OSQP's refusal (alpha must be in (0, 2)) in a SolverError, which
    # was returned as the status 'solver_error'
    with pytest.raises(binlin.ParameterError, match=r"'cvxpy-osqp' refused \['alpha'\]"):
        qp.solve_qp(binlin.LCP([[2.0]], [-1.0]), "cvxpy-osqp", alpha=5.0)


def _saddle_only(q):
    # every row free, M(F, F) indefinite and non-singular: eliminated, k = 0
    return binlin.LCP([[0.0, 1.0], [1.0, 0.0]], q, free=[0, 1])


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(
    ("problem", "z"),
    [
        (binlin.LCP([[0.0]], [0.0], free=[0]), [0.0]),
        (binlin.LCP(np.zeros((2, 2)), [0.0, 0.0], free=[0, 1]), [0.0, 0.0]),
        (_saddle_only([1.0, 2.0]), [-2.0, -1.0]),
        (
            binlin.LCP(
                [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [1.0, 2.0, 0.0], free=[0, 1, 2]
            ),
            [-2.0, -1.0, 0.0],
        ),
    ],
)
def test_a_qp_with_no_variables_is_solved_by_binlin(solver, problem, z):
    # six of the eight backends failed on the empty Hessian with internal messages
    form = qp.to_qp(problem)
    assert form.k == 0
    r = qp.solve_qp(form, solver)
    assert r.status == "no QP variables: solved" and r.solved and r.certificate.ok
    np.testing.assert_allclose(r.z, z, atol=1e-14)
    np.testing.assert_allclose(r.w, 0.0, atol=1e-14)
    assert binlin.solve(problem).success


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(
    "problem",
    [
        binlin.LCP([[0.0]], [1.0], free=[0]),
        binlin.LCP(
            [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [1.0, 2.0, 3.0], free=[0, 1, 2]
        ),
    ],
)
def test_a_qp_with_no_variables_and_contradictory_equalities_is_infeasible(solver, problem):
    assert qp.to_qp(problem).k == 0
    r = qp.solve_qp(problem, solver)
    assert r.status == "no QP variables: infeasible" and not r.solved
    assert np.all(np.isnan(r.z)) and np.isnan(r.objective) and not r.certificate.ok
    assert binlin.solve(problem).status == binlin.Status.INFEASIBLE


#: each qpsolvers backend's own status on a solved problem (DAQP's exit flag and
#: quadprog's are not passed on by qpsolvers: its verdict stands in)
_OWN_STATUS = {
    "qpsolvers-clarabel": ("Solved", "PrimalInfeasible"),
    "qpsolvers-osqp": ("solved", "primal infeasible"),
    "qpsolvers-proxqp": ("PROXQP_SOLVED", "PROXQP_PRIMAL_INFEASIBLE"),
    "qpsolvers-daqp": ("found", "not found"),
    "qpsolvers-quadprog": ("found", "not found"),
}


@pytest.mark.parametrize("solver", [s for s in SOLVERS if s in _OWN_STATUS])
def test_qpsolvers_status_is_the_solvers_own(solver):
    solved, infeasible = _OWN_STATUS[solver]
    r = qp.solve_qp(binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0]), solver)
    assert r.status == solved and r.solved
    r = qp.solve_qp(_NO_SOLUTION["contact pulled apart"], solver)
    assert r.status == infeasible and not r.solved


def _contact_form():
    M = np.block([[np.eye(3), np.ones((3, 1))], [np.ones((1, 3)), np.zeros((1, 1))]])
    return qp.to_qp(binlin.LCP(M, [0.0, 2.0, 3.0, -1.0], free=[3]))  # k = 3, one multiplier


@pytest.mark.parametrize(
    ("x", "match"),
    [
        (None, r"^x: expected a vector of 3 QP variables, got shape \(\)"),
        (1.5, r"^x: expected a vector of 3 QP variables, got shape \(\)"),
        (np.ones(4), r"^x: expected a vector of 3 QP variables, got shape \(4,\)"),
        ("abc", r"^x: cannot be read as a vector of 3 QP variables"),
        ({}, r"^x: cannot be read as a vector of 3 QP variables"),
        (np.ones(3) + 1j, r"^x: has complex entries"),
    ],
)
def test_lift_and_objective_check_x(x, match):
    """lift(None, None) returned NaN, objective took a complex x (another
    value) and raised numpy's TypeError or ValueError for None, a string or
    a wrong length."""
    form = _contact_form()
    with pytest.raises(binlin.ProblemError, match=match):
        form.lift(x, None)
    with pytest.raises(binlin.ProblemError, match=match):
        form.objective(x)


@pytest.mark.parametrize(
    ("y", "match"),
    [
        (np.ones(2), r"^y: expected a vector of 1 equality multipliers, got shape \(2,\)"),
        ("abc", r"^y: cannot be read"),
        (np.ones(1) * 1j, r"^y: has complex entries"),
    ],
)
def test_lift_checks_y(y, match):
    with pytest.raises(binlin.ProblemError, match=match):
        _contact_form().lift(np.ones(3), y)


def test_lift_and_objective_of_good_points():
    form = _contact_form()
    np.testing.assert_array_equal(form.lift([1.0, 0.0, 0.0], [-1.0]), [1.0, 0.0, 0.0, -1.0])
    z = form.lift(np.full(3, np.nan), None)  # a failed solve's point: no multipliers either
    assert np.isnan(z).all()
    assert form.objective([1.0, 0.0, 0.0]) == pytest.approx(0.5)
