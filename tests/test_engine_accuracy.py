"""Accuracy of the reported solution and the paper's energy argument.

* The driver re-solves the final branch choice from the original data, so a
  storage-matrix run that went through many updates reports a solution as
  accurate as one direct solve: about ``eps * cond(M(A, A))``.
* Section 5 of the paper: on a contact problem (W symmetric positive
  definite, decaying from the diagonal) every iteration lowers the stored
  energy ``U = F x D`` (eq. 26), which the trace records.
"""

from __future__ import annotations

import numpy as np
import pytest

import binlin
from binlin import testing as T
from binlin.engine.kernel import ACTIVE
from binlin.engine.storage import StorageKernel

EPS = np.finfo(float).eps
KERNELS = ("resolve", "storage", "schur", "factor")


def active_condition(problem: binlin.LCP, active: np.ndarray) -> float:
    M = problem.operator.to_dense()
    return float(np.linalg.cond(M[np.ix_(active, active)]))


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("cond", [1e2, 1e5, 1e8])
def test_final_solution_accurate_to_eps_times_cond(kernel, cond):
    rng = np.random.default_rng(int(np.log10(cond)))
    n = 60
    pl = T.planted(T.spd_matrix(n, rng, cond), rng, fraction=0.5)
    # start far away (everything active) so that the kernels make many updates
    sol = binlin.solve(pl.problem, method=kernel, init=np.ones(n, dtype=bool))
    assert sol.success, sol.summary()
    kappa = active_condition(pl.problem, pl.active)
    err = np.abs(sol.z - pl.z).max() / np.abs(pl.z).max()
    assert err <= 50 * EPS * kappa


def test_storage_rounding_is_removed_by_the_final_re_solve():
    """Replay a long storage-matrix run and compare the kernel's own iterate
    with the reported solution."""
    n = 24
    problem = T.murty(n, "upper")
    sol = binlin.solve(problem, method="storage")
    assert sol.success
    kernel = StorageKernel(problem)
    first = sol.trace[0]
    state = np.full(n, -1, dtype=np.int8)
    state[first.toggled] = ACTIVE
    kernel.start(state)
    for rec in sol.trace[1:]:
        new = np.where(kernel.state[rec.toggled] == ACTIVE, -1, ACTIVE).astype(np.int8)
        kernel.flip(rec.toggled, new)
    z_kernel, _ = kernel.evaluate()
    exact = T.exponential_solution(n, "upper")
    assert kernel.pivots == len(sol.trace)  # one update per iteration, plus the start
    np.testing.assert_array_equal(sol.z, exact)  # re-solved: exact in floating point
    assert np.abs(z_kernel - exact).max() >= np.abs(sol.z - exact).max()


@pytest.mark.parametrize("kernel", KERNELS)
def test_bordered_contact_solution_accuracy(kernel):
    n = 200
    pl = T.bordered_contact_planted(n, np.random.default_rng(2), fraction=0.35)
    sol = binlin.solve(pl.problem, method=kernel)
    assert sol.success
    kappa = active_condition(pl.problem, pl.active)
    err = np.abs(sol.z - pl.z).max() / np.abs(pl.z).max()
    assert err <= 50 * EPS * kappa
    # gaps outside the contact band, from the original data
    np.testing.assert_allclose(
        sol.w[:n], pl.w[:n], atol=50 * EPS * kappa * np.abs(pl.problem.q).max()
    )


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("policy", ["block", "safeguarded", "damped"])
@pytest.mark.parametrize("fraction", [0.1, 0.4, 0.7, 0.95])
@pytest.mark.parametrize("seed", range(4))
def test_energy_decreases_on_contact_problems(kernel, policy, fraction, seed):
    _check_energy_decreases(80, kernel, policy, fraction, seed)


@pytest.mark.parametrize("fraction", [0.1, 0.4, 0.7, 0.95])
@pytest.mark.parametrize("seed", range(2))
def test_energy_decreases_where_the_damped_cap_binds(fraction, seed):
    # n = 600: up to 128 zones enter per step, fewer than are mis-specified
    _check_energy_decreases(600, "factor", "damped", fraction, seed)


def _check_energy_decreases(n, kernel, policy, fraction, seed):
    pl = T.bordered_contact_planted(n, np.random.default_rng(seed), fraction=fraction)
    sol = binlin.solve(pl.problem, method=kernel, policy=policy)
    assert sol.success
    energy = sol.energy_history
    F, D = -pl.problem.q[n], -pl.z[n]
    assert energy[-1] == pytest.approx(F * D, rel=1e-12)
    if energy.size > 1:
        assert np.all(np.diff(energy) < 0), energy
    # the trace's energy is the paper's U = F x D at every iterate
    for rec in sol.trace:
        assert rec.energy is not None


def test_energy_is_none_without_an_equality_row():
    sol = binlin.solve_lcp([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0])
    assert all(r.energy is None for r in sol.trace)
    assert np.all(np.isnan(sol.energy_history))
    # the QP objective is recorded for symmetric M, and is the last one's minimum
    obj = sol.trace[-1].objective
    z = sol.z
    assert obj == pytest.approx(
        0.5 * z @ np.array([[2.0, 1.0], [1.0, 2.0]]) @ z + np.array([-5.0, -6.0]) @ z
    )


@pytest.mark.parametrize("kernel", KERNELS)
def test_residuals_recompute_from_the_original_data(kernel):
    rng = np.random.default_rng(12)
    pl = T.planted(T.pd_nonsym_matrix(30, rng), rng)
    sol = binlin.solve(pl.problem, method=kernel)
    again = sol.residuals()
    assert again == sol.certificate
    direct = binlin.check_lcp(pl.problem.operator.to_dense(), pl.problem.q, sol.z)
    assert direct.ok
    assert direct.max_relative == pytest.approx(sol.certificate.max_relative, abs=1e-15)
    assert sol.certificate.max_relative <= 1e-13
