"""Small problems whose M is neither P nor copositive-plus: after principal
pivoting and Lemke's method, "auto" tries every branch choice
(binlin.engine.exhaustive), and finds every solution an independent brute
force finds."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import binlin
from binlin.engine import driver, exhaustive
from binlin.engine.exhaustive import choices, consistent_choices, positive_semidefinite


def brute_force_solvable(M: np.ndarray, q: np.ndarray) -> bool:
    """Whether some complementary basis of ``w = M z + q`` is feasible (an
    independent search over every support, with numpy's solver)."""
    n = q.size
    for mask in itertools.product([False, True], repeat=n):
        a = np.array(mask)
        z = np.zeros(n)
        if a.any():
            try:
                z[a] = np.linalg.solve(M[np.ix_(a, a)], -q[a])
            except np.linalg.LinAlgError:
                continue
        w = M @ z + q
        if (z >= -1e-10).all() and (w >= -1e-10).all() and abs(z @ w) < 1e-8:
            return True
    return False


def test_every_small_problem_with_a_solution_is_solved():
    rng = np.random.default_rng(5)
    solvable, by_exhaustion = 0, 0
    for k in range(160):
        n = int(rng.integers(2, 9))
        A = rng.standard_normal((n, n))
        M = (A + A.T) / 2 if k % 2 else A  # symmetric indefinite, or any
        q = rng.standard_normal(n)
        sol = binlin.solve_lcp(M, q)
        assert sol.success == sol.residuals().ok
        if brute_force_solvable(M, q):
            solvable += 1
            assert sol.success, (k, sol.status)
            by_exhaustion += sol.method == "exhaustive"
    # both kinds occur, and the enumeration is what found some of them
    assert 40 <= solvable <= 120 and by_exhaustion >= 3


def test_a_psd_matrix_keeps_lemkes_proof(monkeypatch):
    # M = [[1, -1], [-1, 1]] (PSD) with q = (-1, -1): no solution, and the
    # enumeration must not even be tried (Lemke's ray is a proof)
    def refuse(*args, **kwargs):
        raise AssertionError("enumerated a PSD problem")

    monkeypatch.setattr(driver, "consistent_choices", refuse)
    sol = binlin.solve_lcp([[1.0, -1.0], [-1.0, 1.0]], [-1.0, -1.0])
    assert sol.status is binlin.Status.INFEASIBLE
    assert positive_semidefinite(binlin.LCP([[1.0, -1.0], [-1.0, 1.0]], [-1.0, -1.0]))
    assert not positive_semidefinite(binlin.LCP([[0.0, 1.0], [1.0, 0.0]], [1.0, 1.0]))


def test_box_zones_and_equality_rows_are_enumerated_with_their_branches():
    p_box = binlin.LCP(np.eye(3), np.zeros(3), lower=-1.0, upper=2.0)
    p_free = binlin.LCP(np.eye(3), np.zeros(3), free=[0])
    assert choices(p_box) == 27 and choices(p_free) == 4
    assert choices(binlin.LCP(np.eye(30), np.zeros(30))) > exhaustive.MAX_CHOICES
    # a symmetric indefinite box problem: every consistent choice is a solution
    rng = np.random.default_rng(1)
    A = rng.standard_normal((4, 4))
    p = binlin.LCP((A + A.T) / 2, rng.standard_normal(4), lower=-1.0, upper=1.0)
    found = list(consistent_choices(p, 1e-9))
    assert found
    for z, state, _ in found:
        assert binlin.check_lcp(p, p.q, z).ok
        # zones at a bound sit exactly there
        np.testing.assert_array_equal(z[state == -1], -1.0)
        np.testing.assert_array_equal(z[state == 1], 1.0)
    assert binlin.solve(p).success


def test_fewest_active_zones_first():
    # w = M z + q with z = 0 already consistent: the empty choice comes first
    M = np.array([[0.0, 1.0], [1.0, 0.0]])
    z, state, tried = next(consistent_choices(binlin.LCP(M, [1.0, 1.0]), 1e-9))
    assert not z.any() and (state != 0).all() and tried == 1


def test_problems_beyond_the_limit_are_not_enumerated(monkeypatch):
    monkeypatch.setattr(driver, "MAX_CHOICES", 1)
    rng = np.random.default_rng(5)
    for _ in range(200):  # the first problem that only the enumeration solves
        n = int(rng.integers(2, 9))
        A = rng.standard_normal((n, n))
        q = rng.standard_normal(n)
        monkeypatch.setattr(driver, "MAX_CHOICES", 1)
        limited = binlin.solve_lcp(A, q)
        monkeypatch.setattr(driver, "MAX_CHOICES", exhaustive.MAX_CHOICES)
        full = binlin.solve_lcp(A, q)
        if full.method == "exhaustive":
            assert full.success and not limited.success
            return
    pytest.fail("no problem needed the enumeration")


def test_a_solution_only_on_singular_blocks_is_found():
    # w_1 = -z_1 + z_2 - 1, w_2 = 0: solved by z = (0, t) for every t >= 1,
    # whose complementary bases {2} and {1, 2} are both singular
    M = np.array([[-1.0, 1.0], [0.0, 0.0]])
    q = np.array([-1.0, 0.0])
    sol = binlin.solve_lcp(M, q)
    assert sol.success and sol.method == "exhaustive", sol.summary()
    assert sol.z[0] == 0.0 and sol.z[1] >= 1.0 - 1e-9
    assert binlin.check_lcp(M, q, sol.z).ok


def _has_solution(M: np.ndarray, q: np.ndarray) -> bool:
    """An independent brute force: for each active set, a feasibility LP
    (HiGHS) of ``M_AA z_A + q_A = 0``, ``z_A >= 0``, ``M_IA z_A + q_I >= 0``."""
    from scipy.optimize import linprog

    n = q.size
    for mask in itertools.product([False, True], repeat=n):
        A = np.array(mask)
        rest = ~A
        if not A.any():
            if np.all(q >= 0):
                return True
            continue
        res = linprog(
            np.zeros(int(A.sum())),
            A_ub=-M[np.ix_(rest, A)] if rest.any() else None,
            b_ub=q[rest] if rest.any() else None,
            A_eq=M[np.ix_(A, A)],
            b_eq=-q[A],
            bounds=[(0, None)] * int(A.sum()),
            method="highs",
        )
        if res.status == 0:
            return True
    return False


@pytest.mark.parametrize("seed", range(3))
def test_small_degenerate_problems_against_a_brute_force(seed):
    # entries in {-1, 0, 1}: many singular blocks and degenerate solutions
    rng = np.random.default_rng(100 + seed)
    for _ in range(40):
        n = int(rng.integers(2, 6))
        M = rng.integers(-1, 2, (n, n)).astype(float)
        q = rng.integers(-1, 2, n).astype(float)
        sol = binlin.solve_lcp(M, q)
        assert sol.success == _has_solution(M, q), (M.tolist(), q.tolist(), sol.status)
        if not sol.success:  # and the status says why: one proof or the other
            assert sol.status is binlin.Status.INFEASIBLE
            assert sol.exhausted or sol.infeasibility.ok, (M.tolist(), q.tolist())


def test_no_solution_shown_by_trying_every_choice():
    # w_1 = z_1 + 1 > 0, so z_1 = 0 and w_2 = -z_2 - 1 < 0: no solution. Yet
    # z = (1, 0) gives z, w >= 0, so no Farkas certificate exists (M is not
    # copositive-plus): the four branch choices, all tried, are the proof
    M, q = np.array([[1.0, 0.0], [1.0, -1.0]]), np.array([1.0, -1.0])
    sol = binlin.solve_lcp(M, q)
    assert not sol.success and sol.status is binlin.Status.INFEASIBLE
    assert sol.infeasibility is None and sol.exhausted == 4
    assert "every one of the problem's 4 branch choices was tried" in sol.message
    assert "branch choices tried: all 4, none consistent" in sol.summary()


def test_an_undecided_lp_is_no_proof(monkeypatch):
    # the same problem, with every singular choice's LP left undecided
    M, q = np.array([[0.0, 0.0], [1.0, -1.0]]), np.array([1.0, -1.0])
    assert binlin.solve_lcp(M, q).exhausted
    monkeypatch.setattr(exhaustive, "_degenerate", lambda *args: (None, False))
    assert binlin.solve_lcp(M, q).exhausted == 0


def test_an_ill_conditioned_block_is_no_proof(monkeypatch):
    # the problem of test_no_solution_shown_by_trying_every_choice, with every
    # block's condition taken as too poor to decide: no claim of a proof
    M, q = np.array([[1.0, 0.0], [1.0, -1.0]]), np.array([1.0, -1.0])
    monkeypatch.setattr(exhaustive, "DECIDED_RCOND", 2.0)
    sol = binlin.solve_lcp(M, q)
    assert not sol.success and sol.exhausted == 0


def _needs_the_enumeration() -> binlin.LCP:
    """A 6-zone problem (64 choices) that only the enumeration solves: the
    fifth of the generator of
    :func:`test_every_small_problem_with_a_solution_is_solved`."""
    rng = np.random.default_rng(5)
    for k in range(5):
        n = int(rng.integers(2, 9))
        A = rng.standard_normal((n, n))
        M, q = (A + A.T) / 2 if k % 2 else A, rng.standard_normal(n)
    return binlin.LCP(M, q)


def test_a_given_max_iter_bounds_the_enumeration():
    # max_iter=0 once came back solved after 618 choices of the enumeration
    p = _needs_the_enumeration()
    assert choices(p) == 64 and binlin.solve(p).method == "exhaustive"
    for max_iter in (0, 1, 63):
        sol = binlin.solve(p, max_iter=max_iter)
        assert not sol.success and sol.method != "exhaustive"
        assert sol.iterations <= max_iter
    # every choice fits: enumerated, and solved
    sol = binlin.solve(p, max_iter=64)
    assert sol.success and sol.method == "exhaustive" and sol.iterations <= 64


def test_max_iter_0_does_no_work_in_any_fallback():
    from binlin.contact import line_contact

    x = np.linspace(-1e-3, 1e-3, 41)
    r = line_contact(x, x**2 / 0.02, 1e11, 1e5, max_iter=0)
    assert not r.success and r.iterations == 0 and r.solution.method != "exhaustive"
