"""Solutions, statuses and the certificate (``binlin.check_lcp``)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import binlin
from binlin.solution import certify

M2 = np.array([[2.0, 1.0], [1.0, 2.0]])
Q2 = np.array([-5.0, -6.0])
Z2 = np.array([4.0 / 3.0, 7.0 / 3.0])


def test_check_lcp_accepts_the_solution_and_rejects_perturbations():
    assert binlin.check_lcp(M2, Q2, Z2).ok
    bad = binlin.check_lcp(M2, Q2, Z2 + [1e-3, 0.0])
    assert not bad.ok
    assert bad.equality == 0.0  # no free rows
    neg = binlin.check_lcp(M2, [1.0, 1.0], [-0.5, 0.0])
    assert neg.min_z == pytest.approx(-0.5) and not neg.ok


def test_certificate_fields_on_a_known_violation():
    # z = (1, 0) for w = z + q with q = (-2, 1): w = (-1, 1)
    c = binlin.check_lcp(np.eye(2), [-2.0, 1.0], [1.0, 0.0])
    assert c.min_z == 0.0
    assert c.min_w == pytest.approx(-1.0)
    assert c.complementarity == 0.0  # z1 w1 = -1 only counts its positive part
    # the violating row carries the largest scale here, so rel = abs / scale
    # (|M_11 z_1| + |q_1| = 3 per row; max(|q|, ||M|| |z|) = 2 problem-wide)
    assert c.rel_min_w == pytest.approx(c.min_w / c.scale_w)
    assert c.max_relative == pytest.approx(-c.rel_min_w)
    assert "FAILED" in str(c)


@pytest.mark.parametrize("e", [1e-5, 3e-5])
def test_a_zone_off_both_branches_by_sqrt_tol_fails(e):
    # the answer is z = (1, 0), w = (0, 0) (zone 1 degenerate); the candidate
    # has z_1 = e and w_1 = 1.5 e, both wrong, their product below tol
    M, q = [[2.0, 1.0], [1.0, 2.0]], [-2.0, -1.0]
    c = binlin.check_lcp(M, q, [1.0 - e / 2, e])
    assert not c.ok and c.rel_complementarity > 1e3 * c.tol
    # a box zone short of its upper bound by e of it, with w < 0 there
    c = binlin.check_lcp([[1.0]], [-2.0], [2.0 - 2 * e], lower=[0.0], upper=[2.0])
    assert not c.ok
    assert binlin.check_lcp([[1.0]], [-2.0], [2.0], lower=[0.0], upper=[2.0]).ok
    assert binlin.check_lcp(M, q, [1.0, 0.0]).ok


def test_equality_rows_enter_the_certificate():
    M = np.array([[1.0, 1.0], [1.0, 0.0]])
    q = np.array([-1.0, -2.0])
    c = binlin.check_lcp(M, q, [2.0, -1.0], free=[1])
    assert c.ok and c.equality == 0.0
    c = binlin.check_lcp(M, q, [1.0, 0.0], free=[1])
    assert c.equality == pytest.approx(1.0) and not c.ok


@pytest.mark.parametrize("a, b", [(1e-8, 1e8), (1e8, 1e-8), (3.0, 1.0)])
def test_relative_measures_do_not_depend_on_units(a, b):
    base = binlin.check_lcp(M2, Q2, Z2 + [1e-4, 0.0])
    scaled = binlin.check_lcp(a * M2, b * Q2, (b / a) * (Z2 + [1e-4, 0.0]))
    for f in ("rel_complementarity", "rel_min_z", "rel_min_w", "rel_equality"):
        assert getattr(scaled, f) == pytest.approx(getattr(base, f), rel=1e-9, abs=1e-15)
    assert scaled.ok == base.ok


@pytest.mark.parametrize(
    "M, q, wrong, right",
    [
        # z_2 = 7 beside a zone of 1e10: its complementarity 7 x 12 was read
        # on the scale 1e10 of the other zone
        (np.eye(2), [-1e10, 5.0], [1e10, 7.0], [1e10, 0.0]),
        # the small subsystem's zone 2 at -2.1: w = 0 everywhere, and a
        # negative z read on max|z| = 1e10
        (
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.9], [0.0, 0.9, 1.0]],
            [-1e10, -1.0, -0.5],
            [1e10, 55.0 / 19.0, -40.0 / 19.0],
            [1e10, 1.0, 0.0],
        ),
    ],
)
def test_each_zone_is_judged_on_its_own_scale(M, q, wrong, right):
    assert not binlin.check_lcp(M, q, wrong).ok
    assert binlin.check_lcp(M, q, right).ok
    # the wrong values a factor 1e-30 smaller: zero in all but name, where
    # 1e-6 of them is not (each zone's component is of size 1)
    for factor, ok in ((1e-30, True), (1e-6, False)):
        near = np.array(right) + factor * (np.array(wrong) - right)
        assert binlin.check_lcp(M, q, near).ok == ok


@pytest.mark.parametrize(
    "M, q, z",
    [
        (np.eye(2), [-1.0, 1e41], [0.0, 0.0]),  # w_0 = -1 under a floor of eps^2 1e41
        ([[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [-2.0, -1.0, -1e30], [0, 1, 1e30]),
    ],
)
def test_a_decoupled_huge_row_excuses_no_other(M, q, z):
    # rounding is carried within a component of the graph of M, never across
    c = binlin.check_lcp(M, q, z)
    assert not c.ok and c.rel_min_w < -0.1


@pytest.mark.parametrize(
    "M, q, z",
    [
        # a triangular M: row 0 reads z_4, which no row of the 1e59 part
        # determines (z_4 = 0.83 from its own row); z_0 = 0 leaves w_0 = -0.79
        (
            [
                [1.94, 0, 0, 0, -0.958],
                [0, 0.696, 0.448, 0, 0],
                [0, 0, 1.545, 0.259, 0],
                [0, 0, 0, 0.547, -0.584],
                [0, 0, 0, 0, 1.232],
            ],
            [3.58e-31, 6.408e149, -6.911e59, -3.414e29, -1.018],
            [0.0, 0.0, 6.911e59 / 1.545, 3.414e29 / 0.547, 1.018 / 1.232],
        ),
        # symmetric, joined to a 1e60 zone only through a zone at zero: row 3
        # reads z_1 = 0.94 and z_2 = 0, and w_3 = -0.41 is no rounding of 1e60
        (
            [
                [0.485, 0, 0.022, 0],
                [0, 0.836, 0, -0.433],
                [0.022, 0, 0.341, -0.213],
                [0, -0.433, -0.213, 0.988],
            ],
            [-9.144e59, -0.7889, -8.346e19, -1.458e-30],
            [9.144e59 / 0.485, 0.7889 / 0.836, 0.0, 0.0],
        ),
    ],
)
def test_a_large_part_reached_only_through_exact_values_excuses_nothing(M, q, z):
    c = binlin.check_lcp(M, q, z)
    assert not c.ok and c.rel_min_w < -0.1
    assert binlin.solve_lcp(M, q).success


def test_zero_solution_of_a_zero_problem_is_certified():
    c = binlin.check_lcp(M2, [0.0, 0.0], [0.0, 0.0])
    assert c.ok and c.max_relative == 0.0


def test_tolerance_is_honoured():
    z = Z2 + [1e-7, 0.0]
    assert not binlin.check_lcp(M2, Q2, z).ok
    assert binlin.check_lcp(M2, Q2, z, tol=1e-5).ok
    assert binlin.check_lcp(M2, Q2, Z2).tol == binlin.DEFAULT_TOL


def test_non_finite_candidate_is_never_ok():
    p = binlin.LCP(M2, Q2)
    c = certify(p, np.array([np.nan, 1.0]))
    assert not c.ok and np.isnan(c.max_relative)


def test_check_lcp_validates_its_arguments():
    with pytest.raises(binlin.ProblemError, match="z: expected a vector of length 2"):
        binlin.check_lcp(M2, Q2, [1.0])
    with pytest.raises(binlin.ProblemError, match="q: expected a vector of length 2"):
        binlin.check_lcp(M2, [1.0], [1.0, 1.0])


def test_check_lcp_takes_an_lcp_and_bounds():
    p = binlin.LCP(M2, [-10.0, 1.0], upper=[1.0, np.inf])
    sol = binlin.solve(p)
    assert binlin.check_lcp(p, None, sol.z).ok
    assert binlin.check_lcp(M2, [-10.0, 1.0], sol.z, upper=[1.0, np.inf]).ok
    assert not binlin.check_lcp(M2, [-10.0, 1.0], sol.z).ok  # without the bound it is wrong


def test_solution_is_frozen_and_reports():
    sol = binlin.solve_lcp(M2, Q2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.success = False
    np.testing.assert_allclose(sol.z, Z2, atol=1e-14)
    assert sol.active.tolist() == [True, True]
    assert sol.state.tolist() == [0, 0]
    assert sol.message == binlin.Status.SOLVED.message
    text = sol.summary()
    assert "status: solved (verified)" in text and "iterations" in text and "residuals" in text
    assert repr(sol).startswith("Solution(status=solved, success=True")
    assert sol.seconds >= 0.0
    assert sol.residuals(tol=1e-3).tol == 1e-3


def test_trace_records_are_complete():
    sol = binlin.solve_lcp(M2, [-5.0, 8.0], init=[1])
    assert sol.trace[0].rule == "init" and sol.trace[0].iteration == 0
    assert [r.iteration for r in sol.trace] == list(range(len(sol.trace)))
    for r in sol.trace:
        d = r.as_dict()
        assert set(d) == {f.name for f in dataclasses.fields(r)}
        assert all(isinstance(i, int) for i in d["toggled"])
        assert r.seconds >= 0.0
    assert sol.trace[-1].n_infeasible == 0
    assert sol.trace[0].n_infeasible > 0


@pytest.mark.parametrize("status", list(binlin.Status))
def test_every_status_has_a_message_that_says_what_to_do(status):
    assert len(status.message) > 30
    assert str(status).startswith(status.value + ": ")


def test_certified_builds_a_frozen_verified_solution_or_demotes_the_status():
    import time

    p = binlin.LCP(M2, Q2)
    state = np.zeros(2, dtype=np.int8)
    good = binlin.Solution.certified(
        p, binlin.Status.SOLVED, Z2.copy(), state.copy(), [], 0, "hand", 1e-9, time.perf_counter()
    )
    assert good.success and good.status is binlin.Status.SOLVED
    assert np.all(good.w == 0.0) and good.active.all()
    with pytest.raises(ValueError):
        good.z[0] = 0.0
    bad = binlin.Solution.certified(
        p, binlin.Status.SOLVED, Z2 + [1e-3, 0.0], state.copy(), [], 0, "hand", 1e-9, 0.0
    )
    assert not bad.success and bad.status is binlin.Status.NOT_VERIFIED
    nan = binlin.Solution.certified(
        p, binlin.Status.SOLVED, np.array([np.nan, 0.0]), state.copy(), [], 0, "hand", 1e-9, 0.0
    )
    assert not nan.success and nan.status is binlin.Status.NUMERICAL_ERROR


def test_certified_uses_a_given_w_and_checks_its_shape():
    p = binlin.LCP(M2, Q2)
    state = np.zeros(2, dtype=np.int8)
    w = p.operator.matvec(Z2) + p.q
    args = (p, binlin.Status.SOLVED, Z2.copy(), state.copy(), [], 0, "hand", 1e-9, 0.0)
    sol = binlin.Solution.certified(*args, w=w)
    assert sol.success and np.all(sol.w == 0.0)
    assert np.array_equal(w, p.operator.matvec(Z2) + p.q)  # the caller's array is not modified
    # a w that is not M z + q fails the certificate like a wrong z does
    wrong = binlin.Solution.certified(*args, w=w + [0.0, -1.0])
    assert not wrong.success and wrong.status is binlin.Status.NOT_VERIFIED
    with pytest.raises(binlin.ProblemError, match="w: expected a vector of length 2"):
        binlin.Solution.certified(*args, w=np.zeros(3))


def test_solutions_compare_by_identity_and_their_arrays_stay_read_only():
    a, b = (binlin.solve_lcp(M2, Q2) for _ in range(2))
    assert a == a and a != b and a in [a] and b not in [a]  # no array truth value
    assert len({a, b}) == 2
    for arr in (a.z, a.w, a.active, a.state, a.trace[0].toggled):
        with pytest.raises(ValueError):
            arr.setflags(write=True)  # a certified answer stays the one certified
        with pytest.raises(ValueError):
            arr[0] = 0


def _cannot_be_made_writable(arr: np.ndarray) -> None:
    """Neither ``arr`` nor any array it is a view of can be made writable."""
    while isinstance(arr, np.ndarray):
        with pytest.raises(ValueError):
            arr.setflags(write=True)
        arr = arr.base


def test_a_solution_s_arrays_cannot_be_made_writable_through_their_base():
    # a read-only view of a read-only array that owned its data: the base
    # could be made writable, and z changed after it was certified
    sol = binlin.solve_lcp(M2, Q2)
    for arr in (sol.z, sol.w, sol.active, sol.state, sol.trace[0].toggled):
        _cannot_be_made_writable(arr)
    np.testing.assert_allclose(sol.z, Z2)


@pytest.mark.parametrize(
    "problem",
    [
        binlin.LCP(M2, Q2),
        binlin.LCP(M2, Q2, lower=-1.0, upper=1.0),
        binlin.LCP([[2.0, 1.0], [1.0, 0.0]], [-1.0, -1.0], free=[1]),
        binlin.LCP(np.eye(2), [1.0, -1.0], upper=[np.inf, 0.5]),
        binlin.LCP([[1.0, 0.0], [0.0, 1.0]], [-1.0, 0.0], free=[0, 1]),
    ],
)
def test_a_pickled_solution_keeps_its_verdict_and_its_arrays_read_only(problem):
    import pickle

    sol = binlin.solve(problem)
    back = pickle.loads(pickle.dumps(sol))
    assert (back.success, back.status) == (sol.success, sol.status)
    np.testing.assert_array_equal(back.z, sol.z)
    arrays = [back.z, back.w, back.active, back.state, back.problem.q, back.problem.free]
    arrays += [back.problem.lower, back.problem.upper, *(r.toggled for r in back.trace)]
    for arr in arrays:
        _cannot_be_made_writable(arr)
    assert back.residuals().ok == sol.success


def test_summary_says_a_proved_infeasibility_is_proved():
    # "infeasible (NOT verified)" read as doubt about a proof checked from
    # the original data. w_0 = z_1 + 1 = 0 with z_1 >= 0: a Farkas
    # certificate of one row
    sol = binlin.solve(binlin.LCP([[0.0, 1.0], [0.0, 1.0]], [1.0, 0.0], free=[0]))
    assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility is not None
    assert sol.summary().startswith("status: infeasible (proved: no solution)")
    # every branch choice tried, none consistent (the report's other proof)
    tried = dataclasses.replace(sol, infeasibility=None, exhausted=4)
    assert tried.summary().startswith("status: infeasible (proved: no solution)")
    failed = binlin.solve_lcp(M2, Q2, init=[], max_iter=0, method="factor")
    assert failed.status is binlin.Status.MAX_ITERATIONS
    assert failed.summary().startswith("status: max_iterations (NOT verified)")
    assert [x.verdict for x in (sol, tried, failed, binlin.solve_lcp(M2, Q2))] == [
        "proved: no solution",
        "proved: no solution",
        "NOT verified",
        "verified",
    ]
    # a contact result says the same, but for its own checks on a certified
    # solution (force balance, the zones not modelled)
    from binlin.contact.scene import result_verdict

    good = binlin.solve_lcp(M2, Q2)
    assert result_verdict(True, good) == "verified"
    assert result_verdict(False, good) == "NOT verified"
    assert result_verdict(False, sol) == "proved: no solution"
    assert result_verdict(False, failed) == "NOT verified"


def test_check_lcp_refuses_data_an_lcp_would_ignore_and_matrix_shaped_z():
    p = binlin.LCP(M2, Q2)
    assert binlin.check_lcp(p, p.q, Z2).ok and binlin.check_lcp(p, None, Z2).ok
    with pytest.raises(binlin.ProblemError, match="q: M is an LCP"):
        binlin.check_lcp(p, [0.0, 0.0], Z2)
    with pytest.raises(binlin.ProblemError, match="free, lower: M is an LCP"):
        binlin.check_lcp(p, None, Z2, free=[0], lower=-1.0)
    with pytest.raises(binlin.ProblemError, match=r"z: expected a vector of length 4"):
        binlin.check_lcp(np.eye(4), -np.ones(4), [[1.0, 1.0], [1.0, 1.0]])
    assert binlin.check_lcp(M2, Q2, np.asarray(Z2).reshape(2, 1)).ok  # a column vector


@pytest.mark.parametrize("symmetric", [True, False])
def test_the_second_judgement_of_a_wrong_answer_on_a_long_chain_stays_affordable(symmetric):
    # every row fails, and each would be followed along a chain of n rows
    # (n^3 entries read): past a budget the rest take the weak components
    n = 400
    M = 2.0 * np.eye(n) - np.eye(n, k=1) - (np.eye(n, k=-1) if symmetric else 0.0)
    c = binlin.check_lcp(M, -np.ones(n), np.full(n, 0.3))
    assert not c.ok and c.rel_min_w < -0.1


def test_a_faint_coupling_carries_its_own_rounding_and_no_more():
    # z_1 reads a zone of 1e14 through 1e-14: it may carry rounding of 1, so
    # z_1 = -0.5 (w = 0) is wrong; it passed on a floor of sqrt(tol) 1e14
    M, q = np.array([[1.0, 1e-14], [1e-14, 1.0]]), np.array([-1e14, -0.5])
    assert not binlin.check_lcp(M, q, [1e14, -0.5]).ok
    sol = binlin.solve_lcp(M, q)
    assert sol.success and sol.z[1] == 0.0 and sol.w[1] == pytest.approx(0.5)
    M3 = np.array([[1.0, 1e-14, 0.0], [1e-14, 1.0, 0.5], [0.0, 0.5, 1.0]])
    sol = binlin.solve_lcp(M3, [-1e14, -0.5, -1.0])
    assert sol.success and np.allclose(sol.z[1:], [0.0, 1.0])


@pytest.mark.parametrize("tol", [1e-6, 1e-3])
def test_zero_in_all_but_name_grows_with_the_tolerance(tol):
    # a zone of 1e-10 where the solution is 0 (its component's answer is all
    # zero, so no other zone gives it a scale): within tol^{3/2} of its own
    assert binlin.check_lcp(np.eye(2), [-1.0, 1.0], [1.0, 1e-10], tol=tol).ok
    assert binlin.check_lcp([[2.0, 1.0], [1.0, 2.0]], [1.0, 1.0], [1e-12, -1e-12], tol=tol).ok
    assert not binlin.check_lcp(np.eye(2), [-1.0, 1.0], [1.0, 1e-10]).ok  # tol 1e-9


def test_a_wrong_answer_on_a_large_sparse_chain_is_rejected():
    # every row fails its first judgement; the second reads the graph of a
    # sparse M once through scipy's components (row by row it took 12 s)
    import scipy.sparse as sp

    n = 2000
    M = sp.diags([-np.ones(n - 1), 2.2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csr")
    c = binlin.check_lcp(M, -np.ones(n), np.full(n, 0.3))
    assert not c.ok and c.rel_min_w < -0.1


def test_a_faint_coupling_gives_a_free_variable_no_scale_beyond_the_solution_s():
    # u (free, M_11 = 0) is read through 1e-12 by a row of terms 100: its
    # own scale through that row is 1e14; carried into zone a (which reads
    # u through 1) it excused z_a = -20 on an MLCP that has no solution
    M = np.array([[1.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1e-12, 1.0]])
    for q1 in (0.5, 20.0):
        q = np.array([-1.0, q1, 100.0])
        assert not binlin.check_lcp(M, q, [-q1, 1.0 + q1, 0.0], free=[1]).ok
        assert binlin.solve_lcp(M, q, free=[1]).status is binlin.Status.INFEASIBLE


def test_a_variable_is_known_to_its_own_scale_not_to_the_largest_it_depends_on():
    # row 0 alone fixes z_3 (2.37e12 z_3 + 264.9 = 0); z_3's own row reads
    # z_0 = 4.8e11 through 7.5e-4 against 1.8e9, so z_3 is known to eps of
    # about 0.2. Judged as if known to eps of 4.8e11, a z_3 off by 2.2e-4 of
    # itself (w_0 = -0.06 on terms of 530) passed
    M = np.array(
        [
            [0.0, 0.0, 0.0, 2.3708973054288301e12, 0.0],
            [6.0706684872384960e-14, 0.0, 0.0, 0.0, 0.0],
            [0.0, 8.3334743741274988e11, 0.0, 6.7372721627258008e13, 1.3281881052898501e02],
            [-7.5487375663845966e-04, 1.6965953892902580e08, 0.0, -1.8320650446966887e09, 0.0],
            [0.0, -1.2601153911960072e-01, 1.9963604698633794e01, 0.0, -1.1945244386469900e-11],
        ]
    )
    q = np.array([2.6492577502384881e02, -6.7767007618274147e02, -2.1229880601132772e04,
                  1.0522601834048068e-04, -2.5641089349666927e03])  # fmt: skip
    lower = np.array([0.0, 0.0, -np.inf, -2.68821337236484e-09, -np.inf])
    upper = np.array([np.inf, 2.117264127483741, np.inf, np.inf, -2.920858212147148e09])
    z = np.array([4.7585977483718329e11, 2.1172641274838462, 1.2844459145161326e02,
                  -1.1176623136135801e-10, -1.3284387950621002e10])  # fmt: skip
    args = dict(free=[2], lower=lower, upper=upper)
    assert not binlin.check_lcp(M, q, z, **args).ok
    z[3] = -q[0] / M[0, 3]
    assert binlin.check_lcp(M, q, z, **args).ok


def test_the_second_judgement_of_a_sparse_mlcp_reads_m_at_once(monkeypatch):
    # every row of a wrong answer fails; the multipliers (M_jj = 0) take
    # their scales through their columns. Read column by column and row by
    # row, a KKT system of 20,000 rows took 30 s to reject it
    import scipy.sparse as sp

    from binlin.operators import SparseOperator

    m = 2000
    K = sp.diags([-np.ones(m - 1), 2.2 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])
    M = sp.bmat([[K, sp.eye(m)], [sp.eye(m), None]], format="csr")
    p = binlin.LCP(M, np.concatenate([-np.ones(m), -0.1 * np.ones(m)]), free=np.arange(m, 2 * m))
    reads = {"columns": 0, "blocks": 0}
    columns, block = SparseOperator._columns, SparseOperator._sparse_block

    def counted_columns(self, cols):
        reads["columns"] += 1
        return columns(self, cols)

    def counted_block(self, rows, cols):
        reads["blocks"] += 1
        return block(self, rows, cols)

    monkeypatch.setattr(SparseOperator, "_columns", counted_columns)
    monkeypatch.setattr(SparseOperator, "_sparse_block", counted_block)
    cert = binlin.check_lcp(p, None, np.full(2 * m, 0.3))
    assert not cert.ok and cert.rel_min_w < -0.1
    assert reads["columns"] == 0 and reads["blocks"] <= 24, reads


def test_a_failure_on_a_bounded_box_problem_says_a_solution_exists():
    # every bound finite: a solution exists whatever M is, so "raise
    # max_iter, or use method='lemke'" after auto had run Lemke too left the
    # impression that there might be none
    rng = np.random.default_rng(3)
    M = rng.standard_normal((8, 8))
    q = rng.standard_normal(8)
    note = "this problem has a solution, not found"
    bounded = binlin.solve_lcp(M, q, lower=-1.0, upper=2.0, max_iter=0, method="factor")
    assert bounded.status is binlin.Status.MAX_ITERATIONS and note in bounded.message
    assert binlin.solve_lcp(M, q, lower=-1.0, upper=2.0).success
    plain = binlin.solve_lcp(M, q, lower=-1.0, max_iter=0, method="factor")
    assert plain.status is binlin.Status.MAX_ITERATIONS and note not in plain.message
    assert "method='lemke'" not in binlin.Status.MAX_ITERATIONS.message


class _Lazy(binlin.AbstractOperator):
    """A lazy operator taking its ``symmetric`` declaration as given."""

    def __init__(self, M, symmetric):
        self.M, self.shape, self.symmetric = M, M.shape, symmetric

    def _block(self, rows, cols):
        return self.M[np.ix_(rows, cols)]


@pytest.mark.parametrize("method", ["factor", "resolve", "storage", "schur"])
def test_not_verified_names_a_false_symmetry_declaration_not_the_conditioning(method):
    # a well-conditioned P-matrix declared symmetric, one entry off: the
    # factor read one triangle, and the message blamed ill-conditioning
    rng = np.random.default_rng(0)
    n = 40
    B = rng.standard_normal((n, n)) / np.sqrt(n)
    M = B @ B.T + np.eye(n)
    M[2, 5] += 0.8
    q = np.full(n, 5.0)
    q[:10] = -1.0
    sol = binlin.solve_lcp(_Lazy(M, True), q, method=method)
    assert sol.status is binlin.Status.NOT_VERIFIED
    assert "M is declared symmetric but M[2, 5] differs from M[5, 2]" in sol.message
    assert "ill-conditioned" not in sol.message
    assert binlin.solve_lcp(_Lazy(M, False), q, method=method).success


def test_the_singular_message_names_ill_conditioning_for_every_method():
    # an SPD beam W of condition 4e13 ended SINGULAR under 'factor' with a
    # message that blamed only non-P matrices and dependent equality rows
    msg = binlin.Status.SINGULAR.message
    assert "so ill-conditioned that the block is singular to rounding" in msg
    assert "rescale the problem's units" in msg
