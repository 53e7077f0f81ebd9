"""Policies: the paper's block rule, Murty's least-index rule and the
safeguarded block rule, on the problems that separate them."""

from __future__ import annotations

import numpy as np
import pytest

import binlin
from binlin import testing as T
from binlin.engine.kernel import ACTIVE, LOWER
from binlin.engine.policies import (
    ENTER_MIN,
    POLICIES,
    AbstractPolicy,
    BlockPolicy,
    DampedBlockPolicy,
    SafeguardedBlockPolicy,
    SinglePivotPolicy,
    make_policy,
    most_violated,
)

KERNELS = ("resolve", "storage", "schur", "factor")


def _unique_solution_by_enumeration(M: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The LCP's solution by trying every branch choice (n <= 10): no
    pivoting rule involved, so an independent reference."""
    n = q.size
    found = []
    for mask in range(2**n):
        A = np.array([(mask >> i) & 1 for i in range(n)], dtype=bool)
        z = np.zeros(n)
        if A.any():
            z[A] = np.linalg.solve(M[np.ix_(A, A)], -q[A])
        w = M @ z + q
        if z.min() >= -1e-12 and w[~A].min(initial=0.0) >= -1e-12:
            found.append(z)
    assert found, "no complementary solution"
    return found[0]


@pytest.mark.parametrize("kernel", KERNELS)
def test_block_rule_cycles_and_the_safeguard_breaks_the_cycle(kernel):
    problem = T.block_cycling()
    M, q = problem.operator.to_dense(), problem.q
    z_ref = _unique_solution_by_enumeration(M, q)

    block = binlin.solve(problem, method=kernel, policy="block", max_iter=60)
    assert block.status is binlin.Status.MAX_ITERATIONS
    toggles = [tuple(r.toggled) for r in block.trace[1:]]
    # a cycle: the same toggle sets come round with a fixed period
    period = next(p for p in range(1, 10) if toggles[10 : 10 + p] == toggles[10 + p : 10 + 2 * p])
    assert toggles[10:40] == toggles[10 + period : 40 + period]

    safe = binlin.solve(problem, method=kernel)
    assert safe.success
    np.testing.assert_allclose(safe.z, z_ref, atol=1e-12)
    assert "single" in {r.rule for r in safe.trace}
    assert safe.iterations < 20


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("policy", sorted(POLICIES))
@pytest.mark.parametrize("family", ["spd", "p_pd_nonsym", "p_hidden_minkowski", "bordered_contact"])
def test_every_policy_reaches_the_same_solution(kernel, policy, family):
    rng = np.random.default_rng(21)
    problem = T.FAMILIES[family](25, rng)
    ref = binlin.solve(problem, method="factor")
    sol = binlin.solve(problem, method=kernel, policy=policy, max_iter=10_000)
    assert sol.success, sol.summary()
    np.testing.assert_allclose(sol.z, ref.z, atol=1e-9 * max(1.0, np.abs(ref.z).max()))
    rules = {r.rule for r in sol.trace[1:]}
    if policy == "block":
        assert rules <= {"block"}
    elif policy == "single":
        assert rules <= {"single"}
        assert all(r.toggled.size == 1 for r in sol.trace[1:])


def test_single_policy_pivots_on_least_index_exactly():
    # replay the trace: each single pivot must be the lowest mis-specified zone
    problem = T.fathi(5, "upper")
    sol = binlin.solve(problem, method="factor", policy="single", init=[], max_iter=100)
    M, q = problem.operator.to_dense(), problem.q
    active = np.zeros(5, dtype=bool)
    for rec in sol.trace[1:]:
        z = np.zeros(5)
        if active.any():
            z[active] = np.linalg.solve(M[np.ix_(active, active)], -q[active])
        w = M @ z + q
        wrong = np.flatnonzero((active & (z < 0)) | (~active & (w < 0)))
        assert rec.toggled.tolist() == [wrong[0]]
        active[wrong[0]] = ~active[wrong[0]]
    assert sol.success


def test_safeguard_state_is_reset_between_solves():
    pol = SafeguardedBlockPolicy(max_stall=2)
    problem = T.block_cycling()
    a = binlin.solve(problem, policy=pol)
    b = binlin.solve(problem, policy=pol)
    assert a.success and b.success
    assert [r.toggled.tolist() for r in a.trace] == [r.toggled.tolist() for r in b.trace]


@pytest.mark.parametrize("max_stall", [1, 3, 10])
@pytest.mark.parametrize("orientation", ["lower", "upper"])
def test_max_stall_keeps_exponential_examples_linear(max_stall, orientation):
    n = 32
    sol = binlin.solve(T.fathi(n, orientation), method="factor", max_stall=max_stall)
    assert sol.success
    np.testing.assert_array_equal(sol.z, T.exponential_solution(n, orientation))
    assert sol.iterations <= 3 * n


def test_custom_policy_instance_is_used():
    class LargestIndex(AbstractPolicy):
        name = "largest"

        def choose(self, infeasible, state=None, violation=None):
            return infeasible[-1:], "single"

    # the largest-index rule is the fast one on the upper orientation
    sol = binlin.solve(T.murty(12, "upper"), policy=LargestIndex(), init=[])
    assert sol.success
    assert sol.iterations == 1
    np.testing.assert_array_equal(sol.z, T.exponential_solution(12, "upper"))


def test_policy_classes_are_registered():
    assert POLICIES == {
        "damped": DampedBlockPolicy,
        "safeguarded": SafeguardedBlockPolicy,
        "block": BlockPolicy,
        "single": SinglePivotPolicy,
    }


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("policy", sorted(POLICIES))
def test_degenerate_zones_do_not_toggle_endlessly(kernel, policy):
    rng = np.random.default_rng(4)
    n = 24
    problem = T.degenerate(n, rng, n_degenerate=8)
    sol = binlin.solve(problem, method=kernel, policy=policy)
    assert sol.success, sol.summary()
    counts = np.zeros(n, dtype=int)
    for rec in sol.trace[1:]:
        counts[rec.toggled] += 1
    assert counts.max() <= 2
    assert sol.iterations <= n


def test_fully_degenerate_problem_needs_no_iteration():
    # q = 0: z = 0, w = 0 is the solution and every zone is degenerate
    rng = np.random.default_rng(0)
    M = T.spd_matrix(10, rng)
    for init in (None, [], np.ones(10, dtype=bool)):
        sol = binlin.solve_lcp(M, np.zeros(10), init=init)
        assert sol.success
        assert sol.iterations == 0
        np.testing.assert_array_equal(sol.z, 0.0)


# -- the damped policy ----------------------------------------------------------


def test_most_violated_keeps_the_largest_share_within_the_cap():
    v = np.array([1.0, 10.0, 4.0, 6.0, 9.0, 5.0])
    # share: v >= 0.5 * 10 -> positions 1, 3, 4, 5; sorted positions
    np.testing.assert_array_equal(most_violated(v, 0, share=0.5, minimum=8), [1, 3, 4, 5])
    # the cap keeps the largest of them
    np.testing.assert_array_equal(most_violated(v, 0, share=0.5, minimum=2), [1, 4])
    # the cap grows with the active set
    np.testing.assert_array_equal(most_violated(v, 6, share=0.0, minimum=2, growth=0.5), [1, 3, 4])
    # a zone with a zero diagonal (infinite violation) always enters
    v2 = np.array([1.0, np.inf, 0.2])
    np.testing.assert_array_equal(most_violated(v2, 0, share=0.5, minimum=4), [0, 1])
    # few candidates for the active set (the tail): all enter, small or not
    np.testing.assert_array_equal(most_violated(v, 18, share=0.5, minimum=8), np.arange(6))
    np.testing.assert_array_equal(most_violated(v, 17, share=0.5, minimum=8), [1, 3, 4, 5])
    # ... within the cap, largest first
    np.testing.assert_array_equal(most_violated(v, 30, minimum=2, growth=0.1), [1, 3, 4])


def test_damped_policy_reverses_every_leaving_zone_and_the_worst_entering():
    pol = DampedBlockPolicy()
    state = np.full(300, LOWER, dtype=np.int8)
    state[:10] = ACTIVE
    infeasible = np.arange(0, 300, 2)  # 5 active zones leaving, 145 entering
    violation = np.linspace(1.0, 2.0, infeasible.size)
    chosen, rule = pol.choose(infeasible, state, violation)
    assert rule == "block"
    assert set(infeasible[:5]) <= set(chosen)  # every leaving zone
    entering = np.setdiff1d(chosen, infeasible[:5])
    # capped at 128 (more than half the 10 active zones), the most violated
    # first: here the violation grows with the index
    np.testing.assert_array_equal(entering, infeasible[5:][-ENTER_MIN:])


def test_default_policy_depends_on_the_method():
    assert type(make_policy(None, 3, "auto")) is DampedBlockPolicy
    assert type(make_policy(None, 3, "factor")) is DampedBlockPolicy
    for m in ("resolve", "storage", "schur"):
        assert type(make_policy(None, 3, m)) is SafeguardedBlockPolicy
    assert make_policy("single").name == "single"
    with pytest.raises(binlin.ParameterError, match="policy: unknown policy"):
        make_policy("greedy")


@pytest.mark.parametrize("seed", range(3))
def test_damped_default_does_not_overshoot_where_zones_relieve_each_other(seed):
    # the exponential covariance of random points: positive entries, so q < 0
    # on most zones although few are active; all of them at once would be a
    # first factorisation many times the answer's
    from scipy.spatial.distance import cdist

    rng = np.random.default_rng(seed)
    n = 1500
    pts = rng.random((n, 2))
    pl = T.planted(np.exp(-cdist(pts, pts) / 0.05), rng, fraction=0.05)
    final = int(pl.active.sum())
    assert (pl.problem.q < 0).sum() > 4 * final
    sol = binlin.solve(pl.problem)
    assert sol.success
    np.testing.assert_allclose(sol.z, pl.z, atol=1e-10)
    assert max(r.n_active for r in sol.trace) <= max(2 * final, ENTER_MIN)


def test_damped_policy_stops_damping_where_the_coupling_has_mixed_signs():
    n = 600
    state = np.full(n, LOWER, dtype=np.int8)
    first = np.arange(300)  # 300 entering: 128 admitted, 172 held back
    violation = np.linspace(2.0, 1.0, first.size)  # the first zones the worst

    def step(pol, infeasible, scale=1.0):
        st = state.copy()
        st[admitted] = ACTIVE
        v = scale * np.linspace(2.0, 1.0, infeasible.size)
        return pol.choose(infeasible, st, v)[0]

    # positive coupling: the admitted zones relieved some of the held ones,
    # halved the violation of the others and made none mis-specified, so
    # the next step is damped again
    pol = DampedBlockPolicy()
    admitted = pol.choose(first, state, violation)[0]
    assert admitted.size == ENTER_MIN
    held = np.setdiff1d(first, admitted)
    assert step(pol, held[:150], scale=0.5).size == ENTER_MIN
    # no relief: the held zones as violated as before (a local M with
    # negative coupling), so every zone enters
    pol = DampedBlockPolicy()
    admitted = pol.choose(first, state, violation)[0]
    held = np.setdiff1d(first, admitted)
    v_held = violation[np.isin(first, held)]
    st = state.copy()
    st[admitted] = ACTIVE
    np.testing.assert_array_equal(pol.choose(held, st, v_held)[0], held)
    # weak coupling: a few zones made mis-specified against the 128 admitted
    # (fewer than half of them) are not mixed signs, so the damping stays
    pol = DampedBlockPolicy()
    admitted = pol.choose(first, state, violation)[0]
    held = np.setdiff1d(first, admitted)
    again = np.sort(np.concatenate([held[50:], np.arange(400, 450)]))  # 50 relieved, 50 new
    assert step(pol, again, scale=0.5).size == ENTER_MIN
    # mixed signs: as many made mis-specified as admitted, so every zone enters
    pol = DampedBlockPolicy()
    admitted = pol.choose(first, state, violation)[0]
    held = np.setdiff1d(first, admitted)
    again = np.sort(np.concatenate([held[50:], np.arange(400, 528)]))  # 50 relieved, 128 new
    chosen = step(pol, again)
    np.testing.assert_array_equal(chosen, again)
    # and a fresh policy damps the same step
    pol = DampedBlockPolicy()
    assert step(pol, again).size == ENTER_MIN


def test_violation_size_is_the_released_energy_and_scale_free():
    from binlin.scale import violation_size

    rng = np.random.default_rng(2)
    n = 6
    M = T.spd_matrix(n, rng)
    M[5, 5] = 0.0  # a zero diagonal: infinite, so always admitted
    p = binlin.LCP(M, rng.standard_normal(n))
    z = np.array([0.0, 0.0, -0.3, 0.7, 0.0, 0.0])  # zone 2 active below its bound
    w = np.array([-2.0, 1.5, 0.0, 0.0, -0.5, -1.0])
    idx = np.array([0, 2, 4, 5])
    v = violation_size(p, idx, z, w, np.diag(M))
    d = np.diag(M)
    np.testing.assert_allclose(v[[0, 2]], [2.0 / np.sqrt(d[0]), 0.5 / np.sqrt(d[4])])
    assert v[1] == pytest.approx(0.3 * np.sqrt(d[2]))
    assert v[3] == np.inf
    # entering zone 0 alone releases w_0^2 / (2 M_00) = v_0^2 / 2
    assert 0.5 * v[0] ** 2 == pytest.approx(w[0] ** 2 / (2 * d[0]))
    # D M D, D z, D^-1-scaled forces: the same sizes
    s = rng.uniform(0.1, 10.0, n)
    ps = binlin.LCP(s[:, None] * M * s[None, :], s * p.q)
    vs = violation_size(ps, idx, z / s, s * w, s * s * d)
    np.testing.assert_allclose(vs, v)


@pytest.mark.parametrize("storage", ["dense", "sparse"])
def test_damping_stops_where_admitted_zones_do_not_relieve_the_others(storage):
    """A bordered contact on a tridiagonal W (negative off-diagonals: an
    admitted zone only deepens its neighbour's violation). Damped steps
    admitted the two most violated zones a step, one per edge of the band
    (52 iterations at n = 2000); once a step removes almost none of the
    held-back zones' violation, every entering zone is admitted."""
    import scipy.sparse as sp

    n = 2000
    W = sp.diags([-np.ones(n - 1), 2.2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")
    x = np.linspace(-1.0, 1.0, n)
    M = sp.bmat([[W, np.ones((n, 1))], [np.ones((1, n)), None]], format="csc")
    M = M if storage == "sparse" else M.toarray()
    p = binlin.LCP(M, np.r_[x**2, -20.0], free=[n])
    sol = binlin.solve(p)
    assert sol.success
    assert sol.iterations <= 8


@pytest.mark.parametrize("cls", [SafeguardedBlockPolicy, DampedBlockPolicy])
@pytest.mark.parametrize(
    "max_stall", [-1, 1.5, True, np.True_, "3", None, np.complex128(2 + 5j), 2.0]
)
def test_a_policy_checks_max_stall_as_solve_does(cls, max_stall):
    """solve(max_stall=...) refused these values while the constructors read
    them with int(): -1 was stored as -1, 1.5 and True as 1, "3" as 3, a
    complex as its real part; None and "abc" raised int()'s own errors."""
    match = r"^max_stall: must be an integer >= 0"
    with pytest.raises(binlin.ParameterError, match=match):
        binlin.solve(T.murty(4), max_stall=max_stall)
    with pytest.raises(binlin.ParameterError, match=match):
        cls(max_stall)


@pytest.mark.parametrize("cls", [SafeguardedBlockPolicy, DampedBlockPolicy])
@pytest.mark.parametrize("max_stall", [0, 3, np.int64(2)])
def test_a_policy_takes_a_non_negative_integer_max_stall(cls, max_stall):
    pol = cls(max_stall)
    assert pol.max_stall == max_stall and type(pol.max_stall) is int
    assert binlin.solve(T.block_cycling(), policy=pol).success
