"""Farkas certificates: a proof that a problem has no solution (binlin.farkas)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from test_engine_methods import _lp_feasible, _psd_without_solution, _random_psd_mlcp

import binlin
from binlin import farkas, testing
from binlin.errors import ParameterError, ProblemError


def test_plain_lcp_without_solution():
    # w = -z - 1 < 0 for every z >= 0
    p = binlin.LCP(-np.eye(4), -np.ones(4))
    cert = binlin.find_infeasibility(p)
    assert cert is not None and cert.ok
    assert np.all(cert.y >= 0) and cert.y @ p.q < 0
    assert binlin.check_infeasibility(p, cert.y).ok
    assert "proves there is no solution" in str(cert)
    assert cert.rows == tuple(np.flatnonzero(cert.y)) and f"rows {cert.rows[0]}" in str(cert)


def test_a_certificate_s_multipliers_stay_read_only_through_pickling():
    p = binlin.LCP(-np.eye(4), -np.ones(4))
    y = np.ones(4)
    cert = binlin.check_infeasibility(p, y)
    y[0] = -5.0  # the caller's array is the caller's
    assert cert.ok and cert.y[0] == 1.0
    for c in (cert, pickle.loads(pickle.dumps(cert))):
        assert c.ok and not c.y.flags.writeable
        with pytest.raises(ValueError):
            c.y.setflags(write=True)
    with pytest.raises(ProblemError, match="y: "):
        farkas.Infeasibility(y=None, value=-1.0, violation=0.0, tol=1e-9)


@pytest.mark.parametrize("method", binlin.METHODS)
def test_every_method_reports_the_proof(method):
    sol = binlin.solve_lcp(*_psd_without_solution(3), method=method)
    assert not sol.success and sol.status is binlin.Status.INFEASIBLE
    assert sol.infeasibility is not None and sol.infeasibility.ok
    assert "Farkas certificate proves it" in sol.message
    assert "Farkas certificate" in sol.summary()
    # the certificate is checked again, independently of the solve, given
    # as its multipliers or as the certificate itself
    assert binlin.check_infeasibility(sol.problem, sol.infeasibility.y).ok
    again = binlin.check_infeasibility(sol.problem, sol.infeasibility)
    assert again.ok and np.array_equal(again.y, sol.infeasibility.y)
    solvable = binlin.LCP(np.eye(sol.problem.n), -np.ones(sol.problem.n))
    assert not binlin.check_infeasibility(solvable, sol.infeasibility).ok


def test_a_solvable_problem_has_none_and_a_success_carries_none():
    p = testing.planted(
        binlin.DenseOperator(testing.spd_matrix(30, np.random.default_rng(1))),
        np.random.default_rng(2),
    ).problem
    assert binlin.find_infeasibility(p) is None
    sol = binlin.solve(p)
    assert sol.success and sol.infeasibility is None


@pytest.mark.parametrize("seed", range(40))
def test_psd_mlcps_a_certificate_exactly_when_there_is_no_solution(seed):
    # for a symmetric PSD M, no solution <=> the LP relaxation is infeasible
    # (an independent check: HiGHS on the primal system) <=> a certificate
    M, q, free = _random_psd_mlcp(np.random.default_rng(1000 + seed))
    p = binlin.LCP(M, q, free=free)
    cert = binlin.find_infeasibility(p)
    try:
        feasible = _lp_feasible(M, q, free)
    except AssertionError:  # HiGHS could not decide the primal system
        pytest.skip("the independent check is undecided")
    assert (cert is None) == feasible
    sol = binlin.solve(p)
    assert sol.success == feasible
    if not feasible:
        assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility.ok


def test_the_transpose_of_a_nonsymmetric_m():
    # w_1 = -1 for every z: y = e_1, with M' y = 0 (while M y = e_2 is not <= 0)
    M = np.array([[0.0, 0.0], [1.0, 0.0]])
    p = binlin.LCP(M, [-1.0, 0.0])
    assert binlin.check_infeasibility(p, [1.0, 0.0]).ok
    cert = binlin.find_infeasibility(p)
    assert cert is not None and cert.ok


def test_bounds_of_either_side():
    # lower = -inf, upper = 0: w = 1 should be <= 0 (z at its upper bound) or 0
    p = binlin.LCP(np.zeros((1, 1)), [1.0], lower=-np.inf, upper=0.0)
    cert = binlin.find_infeasibility(p)
    assert cert is not None and cert.ok and cert.y[0] < 0
    sol = binlin.solve(p)
    assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility is not None
    # a box LCP (every bound finite) always has a solution: nothing to look for
    box = binlin.LCP(-np.eye(3), -np.ones(3), lower=-1.0, upper=1.0)
    assert binlin.find_infeasibility(box) is None
    assert binlin.solve(box).success


def test_box_zones_beside_an_inconsistent_equality_row():
    # z_0 + z_1 = 5 (free row 2) with both zones in [0, 1]: no solution
    M = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 0.0]])
    q = np.array([0.0, 0.0, -5.0])
    p = binlin.LCP(M, q, free=[2], lower=[0.0, 0.0, -np.inf], upper=[1.0, 1.0, np.inf])
    cert = binlin.find_infeasibility(p)
    assert cert is not None and cert.ok
    assert cert.y[0] == 0 and cert.y[1] == 0  # no sign condition on the box zones' w
    # within reach, z_0 + z_1 = 1.5 has a solution
    q[2] = -1.5
    assert binlin.find_infeasibility(binlin.LCP(M, q, free=[2], lower=[0.0, 0.0, -np.inf],
                                                upper=[1.0, 1.0, np.inf])) is None  # fmt: skip


def test_sparse_operator():
    n = 60
    rng = np.random.default_rng(4)
    M = testing.spd_matrix(n, rng)
    M[7, :] = 0.0
    M[:, 7] = 0.0
    p = binlin.LCP(sp.csc_matrix(M), -np.ones(n))
    assert p.operator.sparse
    sol = binlin.solve(p)
    assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility.ok
    assert np.flatnonzero(sol.infeasibility.y).tolist() == [7]


def test_wrong_certificates_fail_their_check():
    p = binlin.LCP(-np.eye(3), -np.ones(3))
    assert not binlin.check_infeasibility(p, -np.ones(3)).ok  # wrong sign of y
    assert not binlin.check_infeasibility(p, np.zeros(3)).ok  # proves nothing
    q = binlin.LCP(np.eye(3), -np.ones(3))  # solvable: M' y <= 0 fails for y >= 0
    assert not binlin.check_infeasibility(q, np.ones(3)).ok
    with pytest.raises(ProblemError, match="y: expected a vector of length 3"):
        binlin.check_infeasibility(p, np.ones(4))
    with pytest.raises(ProblemError, match="y"):
        binlin.check_infeasibility(p, ["a", "b", "c"])
    with pytest.raises(ProblemError, match="y: contains NaN"):
        binlin.check_infeasibility(p, [np.nan, 1.0, 1.0])
    with pytest.raises(ProblemError, match="problem: expected a binlin.LCP"):
        binlin.check_infeasibility(-np.eye(3), np.ones(3))
    with pytest.raises(ProblemError, match="problem: expected a binlin.LCP"):
        binlin.find_infeasibility("M")
    with pytest.raises(ParameterError, match="tol: must be a number in"):
        binlin.find_infeasibility(p, tol=0.0)


class _PulledApart(binlin.BinarySystem):
    """Two zones that no force can close: ``w = z + 1 > 0`` stays open, and
    ``w = -1`` for every ``z`` has no solution."""

    n_zones = 2

    def _build_lcp(self) -> binlin.LCP:
        return binlin.LCP(np.diag([1.0, 0.0]), [1.0, -1.0])

    def _interpret(self, solution):
        return solution


def test_a_binary_system_is_accepted():
    cert = binlin.find_infeasibility(_PulledApart())
    assert cert is not None and cert.ok and cert.y[1] > 0 and cert.y[0] == 0
    assert binlin.check_infeasibility(_PulledApart(), [0.0, 1.0]).ok


def test_beyond_the_size_limits_nothing_is_sought(monkeypatch):
    monkeypatch.setattr(farkas, "MAX_ENTRIES", 8)
    monkeypatch.setattr(farkas, "MAX_SCAN", 8)
    p = binlin.LCP(-np.eye(3), -np.ones(3))
    assert binlin.find_infeasibility(p) is None
    sol = binlin.solve(p, method="factor")
    assert not sol.success and sol.infeasibility is None


def test_single_rows_beyond_the_lp_limit(monkeypatch):
    # no LP, but a row whose w is negative for every z >= 0 (an empty row
    # with q_i < 0: a zone without a support) is found by one pass over M
    monkeypatch.setattr(farkas, "MAX_ENTRIES", 8)
    rng = np.random.default_rng(3)
    M = testing.spd_matrix(40, rng)
    M[11, :] = 0.0
    M[:, 11] = 0.0
    q = rng.standard_normal(40)
    q[11] = -1.0
    cert = binlin.find_infeasibility(binlin.LCP(M, q))
    assert cert is not None and cert.ok and np.flatnonzero(cert.y).tolist() == [11]
    # an equality row that no z meets (0 = 1), either sign of y
    for rhs in (1.0, -1.0):
        Z = np.eye(3)
        Z[2] = 0.0
        cert = binlin.find_infeasibility(binlin.LCP(Z, [0.0, 0.0, rhs], free=[2]))
        assert cert is not None and cert.ok and cert.y[2] == -np.sign(rhs)


def test_a_cheap_proof_spares_lemkes_method(monkeypatch):
    # a sparse M: the single rows and the LP come before Lemke's dense tableau
    from binlin.engine import driver

    def refuse(*args, **kwargs):
        raise AssertionError("Lemke's method ran")

    monkeypatch.setattr(driver, "_lemke", refuse)
    n = 2000
    M = sp.diags([-np.ones(n - 1), 2.5 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="lil")
    M[17, :] = 0.0
    M[:, 17] = 0.0
    q = np.ones(n)
    q[17] = -1.0
    sol = binlin.solve(binlin.LCP(sp.csc_matrix(M), q))
    assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility.ok
    # a dense M beyond the LP's limit: the single rows
    D = testing.spd_matrix(600, np.random.default_rng(2))
    D[5, :] = 0.0
    D[:, 5] = 0.0
    sol = binlin.solve(binlin.LCP(D, -np.ones(600)))
    assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility.ok
    assert np.flatnonzero(sol.infeasibility.y).tolist() == [5]


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12))
def test_a_certificate_is_never_found_for_a_problem_with_a_solution(seed, n):
    # a planted solution of a random (not necessarily P) matrix, any bounds
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    z = np.where(rng.random(n) < 0.5, 0.0, rng.random(n))
    w = np.where(z > 0, 0.0, rng.random(n))
    p = binlin.LCP(M, w - M @ z)
    assert binlin.find_infeasibility(p) is None


def test_bounds_away_from_zero_enter_phi():
    # z >= -5, w = -z - 1: solved at z = -5 (w = 4). y = 1 has q'y < 0 and
    # M'y <= 0, but phi(y) = q'y + v l = -1 + 5 > 0: it proves nothing
    p = binlin.LCP([[-1.0]], [-1.0], lower=-5.0)
    assert binlin.solve(p).success
    assert not binlin.check_infeasibility(p, [1.0]).ok
    assert binlin.find_infeasibility(p) is None
    # z >= 5, w = -z + 2: negative at z = 5 and zero only at z = 2; q'y > 0,
    # yet phi(y) = 2 - 5 < 0 proves it
    p = binlin.LCP([[-1.0]], [2.0], lower=5.0)
    cert = binlin.find_infeasibility(p)
    assert cert is not None and cert.ok and cert.y[0] > 0
    # the same from above: z <= -5 (lower -inf), w = -z - 2 must be <= 0 at
    # z = -5 (it is 3) or 0 inside (z = -2 > -5)
    p = binlin.LCP([[-1.0]], [-2.0], lower=-np.inf, upper=-5.0)
    cert = binlin.find_infeasibility(p)
    assert cert is not None and cert.ok and cert.y[0] < 0


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 10))
def test_never_a_certificate_for_a_planted_solution_with_any_bounds(seed, n):
    # bounds finite or not on either side (and equality rows), a branch per
    # zone, and q chosen so that the planted z solves the problem
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    # 0: [l, inf), 1: (-inf, u], 2: [l, u], 3: an equality row, 4: (-inf, inf)
    kind = rng.integers(0, 5, n)
    lower = np.where(np.isin(kind, (0, 2)), rng.uniform(-5, 5, n), -np.inf)
    upper = np.where(kind == 1, rng.uniform(-5, 5, n), np.inf)
    upper = np.where(kind == 2, lower + rng.uniform(0.1, 5, n), upper)
    free = kind == 3
    z, w = np.zeros(n), np.zeros(n)
    for i in range(n):
        branch = rng.integers(0, 3)
        if kind[i] in (0, 2) and branch == 0:  # at the lower bound
            z[i], w[i] = lower[i], rng.random()
        elif kind[i] in (1, 2) and branch == 1:  # at the upper bound
            z[i], w[i] = upper[i], -rng.random()
        else:  # strictly inside (or free): w = 0
            up = upper[i] if np.isfinite(upper[i]) else 5.0 + max(lower[i], 0.0)
            lo = lower[i] if np.isfinite(lower[i]) else up - 10.0
            z[i] = rng.uniform(lo, up)
    lower[free], upper[free] = -np.inf, np.inf
    p = binlin.LCP(M, w - M @ z, free=free, lower=np.where(free, 0.0, lower),
                   upper=np.where(free, np.inf, upper))  # fmt: skip
    assert binlin.check_lcp(M, w - M @ z, z, free=free, lower=p.lower, upper=p.upper).ok
    assert binlin.find_infeasibility(p) is None


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 30))
def test_a_psd_problem_is_either_solved_or_proved_infeasible(seed, n):
    # symmetric PSD M = B B' of any rank with entries of B in {-1, 0, 1}
    # (degenerate blocks, ties), every kind of bound, equality rows: the
    # answer is a verified solution or a verified Farkas certificate
    rng = np.random.default_rng(seed)
    B = rng.integers(-1, 2, (n, int(rng.integers(1, n + 1)))).astype(float)
    kind = rng.integers(0, 4, n)
    free = np.zeros(n, bool)
    if rng.random() < 0.3:
        free[rng.choice(n, max(1, n // 6), replace=False)] = True
    p = binlin.LCP(
        B @ B.T,
        rng.integers(-2, 3, n).astype(float),
        free=free,
        lower=np.choose(kind, [0.0, -1.0, 0.0, -np.inf]),
        upper=np.choose(kind, [1.0, 1.0, np.inf, 0.0]),
    )
    sol = binlin.solve(p)
    if sol.success:
        assert sol.infeasibility is None and sol.residuals().ok
    else:
        assert sol.status is binlin.Status.INFEASIBLE, sol.summary()
        assert binlin.check_infeasibility(p, sol.infeasibility.y).ok


def test_the_example_runs_and_proves_both_cases(capsys):
    import runpy
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "07_no_solution.py"
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(example), run_name="__main__")
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert out.count("proves there is no solution") == 2


def test_the_equality_rows_are_scanned_at_any_size(monkeypatch):
    # a line contact pulled apart (F < 0) on a lazy Toeplitz W: no zone's row
    # is read, the equilibrium row alone proves it (y = -e_F: the forces,
    # all >= 0, would have to sum to a negative load)
    from binlin.contact import ToeplitzOperator, strip_kernel

    monkeypatch.setattr(farkas, "MAX_SCAN", 0)
    monkeypatch.setattr(farkas, "MAX_ENTRIES", 0)
    n = 2000
    x = np.linspace(-1.0, 1.0, n)
    W = ToeplitzOperator(strip_kernel(n, x[1] - x[0], 1.0))
    p = binlin.LCP(
        binlin.BorderedOperator(W, np.ones((n, 1))), np.concatenate([x**2 / 2, [1.0]]), free=[n]
    )
    sol = binlin.solve(p)
    assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility.ok
    assert np.flatnonzero(sol.infeasibility.y).tolist() == [n] and sol.infeasibility.y[n] < 0
    assert binlin.check_infeasibility(p, sol.infeasibility.y).ok


@pytest.mark.parametrize("method", ["auto", "lemke"])
def test_lemkes_rays_are_certificates_for_a_psd_m(monkeypatch, method):
    # with no scan and no LP, the secondary rays of Lemke's method, mapped
    # back through its scaling, are the certificates (M copositive-plus)
    monkeypatch.setattr(farkas, "MAX_ENTRIES", 0)
    monkeypatch.setattr(farkas, "MAX_SCAN", 0)
    for seed in range(10):
        M, q = _psd_without_solution(seed)
        sol = binlin.solve_lcp(M, q, method=method)
        assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility.ok, seed
        assert binlin.check_infeasibility(sol.problem, sol.infeasibility.y).ok
    # zones measured from a bound away from 0, and from an upper bound
    M, q = _psd_without_solution(3)
    for lower, upper in ((-1.0, np.inf), (-np.inf, 2.0)):
        sign = 1.0 if np.isinf(upper) else -1.0
        sol = binlin.solve(binlin.LCP(M, sign * 50 * q, lower=lower, upper=upper), method=method)
        assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility.ok, (lower, upper)


@pytest.mark.parametrize("M", [[[1e-320]], [[1e-310, 5e-311], [5e-311, 1e-310]]])
def test_subnormal_terms_prove_nothing_for_a_positive_definite_m(M):
    # M is P, so w = M z + q has a solution (beyond floating point here):
    # y = 1 has M'y > 0 on its own subnormal terms, and must fail
    p = binlin.LCP(M, -np.ones(len(M)))
    assert not binlin.check_infeasibility(p, np.ones(len(M))).ok
    sol = binlin.solve(p)
    assert not sol.success and sol.infeasibility is None
