"""The first estimate of the branch choice: the default rules, the user's
``init`` (mask, index list, previous Solution) and warm starts."""

from __future__ import annotations

import numpy as np
import pytest

import binlin
from binlin import testing as T
from binlin.engine.initial import default_state, state_from_init
from binlin.engine.kernel import ACTIVE, LOWER
from binlin.engine.policies import ENTER_MIN

METHODS = ("resolve", "storage", "schur", "factor", "auto")


def shifted_contact(pl: T.Planted, c: float, n: int) -> binlin.LCP:
    """The same contact problem with the datum of the influence function
    moved: ``W + c 1 1'`` (eq. 49's constant ``k``)."""
    M = pl.problem.operator.to_dense()
    M[:n, :n] += c
    return binlin.LCP(M, pl.problem.q, free=[n])


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("fraction", [0.1, 0.5, 0.9])
def test_paper_rule_is_invariant_to_the_datum_of_w(seed, fraction):
    n = 50
    pl = T.bordered_contact_planted(n, np.random.default_rng(seed), fraction=fraction)
    base = default_state(shifted_contact(pl, 0.0, n))
    F = -pl.problem.q[-1]
    for c in (-0.3, 0.7, 25.0, 1e4):
        np.testing.assert_array_equal(default_state(shifted_contact(pl, c, n)), base)
    for c in (-0.3, 0.7, 25.0):
        shifted = shifted_contact(pl, c, n)
        sol = binlin.solve(shifted, method="storage")
        assert sol.success
        # same forces; the approach D moves by c F (z = (f, -D))
        np.testing.assert_allclose(sol.z[:n], pl.z[:n], atol=1e-9)
        assert -sol.z[n] == pytest.approx(-pl.z[n] + c * F, rel=1e-9)


def test_answer_is_invariant_to_a_large_datum():
    n = 50
    pl = T.bordered_contact_planted(n, np.random.default_rng(0), fraction=0.5)
    sol = binlin.solve(shifted_contact(pl, 1e4, n), method="storage")
    assert sol.success
    np.testing.assert_allclose(sol.z[:n], pl.z[:n], atol=1e-6)


def test_paper_rule_matches_its_formula():
    # zones where the separation (from its minimum) is less than the
    # deformation under the evenly spread load F / N (from its minimum)
    n = 40
    pl = T.bordered_contact_planted(n, np.random.default_rng(7), fraction=0.4)
    W = pl.problem.operator.to_dense()[:n, :n]
    v, F = pl.problem.q[:n], -pl.problem.q[n]
    u = W @ np.full(n, F / n)
    expected = (v - v.min()) < (u - u.min())
    expected[np.argmin(v)] = True
    state = default_state(pl.problem)
    np.testing.assert_array_equal(state[:n] == ACTIVE, expected)
    assert state[n] == ACTIVE


def test_single_start_is_the_zone_of_least_separation():
    n = 40
    pl = T.bordered_contact_planted(n, np.random.default_rng(8), fraction=0.4)
    state = default_state(pl.problem, single=True)
    np.testing.assert_array_equal(np.flatnonzero(state == ACTIVE), [np.argmin(pl.problem.q[:n]), n])


def test_single_start_with_a_regular_equality_block_solves_it_first():
    rng = np.random.default_rng(2)
    n, k = 12, 4
    M = T.spd_matrix(n, rng, 10.0)
    pl = T.planted(M, rng, free=list(range(n - k, n)))
    F, C = np.arange(n - k, n), np.arange(n - k)
    zF = np.linalg.solve(M[np.ix_(F, F)], -pl.problem.q[F])
    w = pl.problem.q + M[:, F] @ zF
    state = default_state(pl.problem, single=True)
    wrong = C[w[C] < 0]
    assert wrong.size > 1
    v = -w[wrong] / np.sqrt(np.diag(M)[wrong])
    np.testing.assert_array_equal(np.flatnonzero(state[C] == ACTIVE), [wrong[np.argmax(v)]])
    assert np.all(state[F] == ACTIVE)


@pytest.mark.parametrize("F", [1e-12, 1e-3, 1.0, 1e6])
@pytest.mark.parametrize("offset", [0.0, 5.0, -5.0])
def test_default_start_is_never_the_singular_empty_contact(F, offset):
    n = 30
    pl = T.bordered_contact_planted(n, np.random.default_rng(3), fraction=0.3)
    q = pl.problem.q.copy()
    q[:n] += offset
    q[n] = -F
    problem = pl.problem.with_q(q)
    state = default_state(problem)
    assert (state[:n] == ACTIVE).any()
    for method in METHODS:
        sol = binlin.solve(problem, method=method)
        assert sol.success, (method, sol.summary())
        assert sol.status is not binlin.Status.SINGULAR


@pytest.mark.parametrize("method", METHODS)
def test_an_explicit_empty_contact_start_recovers(method):
    n = 20
    pl = T.bordered_contact_planted(n, np.random.default_rng(5), fraction=0.5)
    sol = binlin.solve(pl.problem, method=method, init=[])
    assert sol.success, sol.summary()
    np.testing.assert_allclose(sol.z, pl.z, atol=1e-10)


def test_plain_lcp_default_is_the_negative_q_zones():
    rng = np.random.default_rng(0)
    pl = T.planted(T.spd_matrix(15, rng), rng)
    state = default_state(pl.problem)
    np.testing.assert_array_equal(state == ACTIVE, pl.problem.q < 0)
    np.testing.assert_array_equal(state[pl.problem.q >= 0], LOWER)


def test_plain_lcp_default_takes_the_most_violated_128_when_more_are_negative():
    # a diagonal scaling D M D must not change the choice: it is made on
    # |q_i| / sqrt(M_ii); the single start keeps the most violated one
    rng = np.random.default_rng(3)
    n = 400
    M = T.spd_matrix(n, rng)
    q = rng.uniform(-2.0, 0.5, n)
    d = rng.uniform(0.1, 10.0, n)
    v = -q / np.sqrt(np.diag(M))
    for Mx, qx in ((M, q), (d[:, None] * M * d[None, :], d * q)):
        state = default_state(binlin.LCP(Mx, qx))
        assert (state == ACTIVE).sum() == ENTER_MIN
        np.testing.assert_array_equal(
            np.flatnonzero(state == ACTIVE), np.sort(np.argsort(-v)[:ENTER_MIN])
        )
        single = default_state(binlin.LCP(Mx, qx), single=True)
        np.testing.assert_array_equal(np.flatnonzero(single == ACTIVE), [np.argmax(v)])


def test_equality_rows_with_a_regular_block_use_the_equality_solve():
    # circuit-like: the free block M(F, F) is non-singular; zones are chosen
    # from the sign of w once the equality rows are solved with z_C = 0
    rng = np.random.default_rng(2)
    n, k = 12, 4
    M = T.spd_matrix(n, rng, 10.0)
    pl = T.planted(M, rng, free=list(range(n - k, n)))
    F = np.arange(n - k, n)
    C = np.arange(n - k)
    zF = np.linalg.solve(M[np.ix_(F, F)], -pl.problem.q[F])
    w = pl.problem.q + M[:, F] @ zF
    state = default_state(pl.problem)
    np.testing.assert_array_equal(state[C] == ACTIVE, w[C] < 0)
    assert np.all(state[F] == ACTIVE)
    assert binlin.solve(pl.problem).success


@pytest.mark.parametrize("method", METHODS)
def test_init_as_mask_and_as_index_list_agree(method):
    rng = np.random.default_rng(9)
    pl = T.planted(T.pd_nonsym_matrix(20, rng), rng)
    idx = [0, 3, 5, 11, 19]
    mask = np.zeros(20, dtype=bool)
    mask[idx] = True
    a = binlin.solve(pl.problem, method=method, init=idx)
    b = binlin.solve(pl.problem, method=method, init=mask)
    c = binlin.solve(pl.problem, method=method, init=np.array(idx, dtype=np.int32))
    assert a.success and b.success and c.success
    assert [r.toggled.tolist() for r in a.trace] == [r.toggled.tolist() for r in b.trace]
    assert [r.toggled.tolist() for r in a.trace] == [r.toggled.tolist() for r in c.trace]
    # iteration 0 records the assumed active rows
    assert a.trace[0].toggled.tolist() == idx
    np.testing.assert_allclose(a.z, pl.z, atol=1e-10)


def test_free_rows_are_always_active_whatever_init_says():
    n = 10
    pl = T.bordered_contact_planted(n, np.random.default_rng(1), fraction=0.5)
    state = state_from_init(pl.problem, [0, 1])
    assert state[n] == ACTIVE
    state = state_from_init(pl.problem, np.zeros(n + 1, dtype=bool))
    assert state[n] == ACTIVE


@pytest.mark.parametrize("method", METHODS)
def test_warm_start_from_the_own_solution_needs_no_iteration(method):
    pl = T.bordered_contact_planted(80, np.random.default_rng(4), fraction=0.6)
    cold = binlin.solve(pl.problem, method=method)
    warm = binlin.solve(pl.problem, method=method, init=cold)
    assert cold.success and warm.success
    assert warm.iterations == 0
    np.testing.assert_allclose(warm.z, cold.z, atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_warm_start_along_a_load_sweep(method):
    n = 80
    pl = T.bordered_contact_planted(n, np.random.default_rng(6), fraction=0.5)
    prev = binlin.solve(pl.problem, method=method)
    total_warm = total_cold = 0
    for F in np.linspace(1.05, 1.5, 6) * -pl.problem.q[n]:
        q = pl.problem.q.copy()
        q[n] = -F
        problem = pl.problem.with_q(q)
        cold = binlin.solve(problem, method=method)
        warm = binlin.solve(problem, method=method, init=prev)
        assert warm.trace[0].toggled.tolist() == np.flatnonzero(prev.active).tolist()
        assert cold.success and warm.success
        np.testing.assert_allclose(warm.z, cold.z, atol=1e-9)
        total_warm += warm.iterations
        total_cold += cold.iterations
        prev = warm
    assert total_warm <= total_cold


def test_warm_start_keeps_upper_bound_states():
    # a box zone at its upper bound stays there in the warm start
    M = np.array([[2.0, 0.5], [0.5, 2.0]])
    problem = binlin.LCP(M, [-10.0, 1.0], upper=[1.0, np.inf])
    sol = binlin.solve(problem)
    assert sol.success and sol.state[0] == 1
    np.testing.assert_array_equal(state_from_init(problem, sol), sol.state)
    assert binlin.solve(problem, init=sol).iterations == 0


@pytest.mark.parametrize(
    "init, match",
    [
        (np.zeros(3, dtype=bool), "length 5"),
        ([0, 7], r"\[0, 5\)"),
        ([-1], r"\[0, 5\)"),
        ([0.5, 1.5], "mask, a list of row indices, or a Solution"),
        ("abc", "mask, a list of row indices, or a Solution"),
        ([[1], [2]], r"init: give a flat list .* shape \(2, 1\)"),
        ([[0, 1], [2, 3]], r"init: give a flat list .* shape \(2, 2\)"),
    ],
)
def test_bad_init_raises_problem_error(init, match):
    problem = binlin.LCP(np.eye(5), -np.ones(5))
    with pytest.raises(binlin.ProblemError, match=match):
        binlin.solve(problem, init=init)


def test_init_from_a_solution_of_another_size_raises():
    small = binlin.solve_lcp(np.eye(3), -np.ones(3))
    with pytest.raises(binlin.ProblemError, match="3 rows"):
        binlin.solve(binlin.LCP(np.eye(5), -np.ones(5)), init=small)
