"""Lemke's complementary pivoting (binlin.engine.lemke)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import binlin
from binlin import testing as T
from binlin.engine import lemke as lemke_module
from binlin.engine.lemke import default_max_pivots, lemke
from binlin.solution import certify


def _enumerate_basic_solution(p: binlin.LCP, tol: float = 1e-9) -> bool:
    """Whether some complementary basis (free rows always active, every
    well-conditioned principal block) gives a certified solution: an
    independent check of solvability for small problems."""
    M, q = p.operator.to_dense(), p.q
    F, C = np.flatnonzero(p.free), np.flatnonzero(~p.free)
    for k in range(C.size + 1):
        for sub in itertools.combinations(C, k):
            A = np.concatenate([F, np.array(sub, dtype=int)]).astype(int)
            z = np.zeros(p.n)
            if A.size:
                B = M[np.ix_(A, A)]
                if np.linalg.cond(B) > 1e10:
                    continue
                z[A] = np.linalg.solve(B, -q[A])
            if certify(p, z, tol=tol).ok:
                return True
    return False


def test_known_2x2():
    st_, z, state, trace, its = lemke(binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0]), 1e-9)
    assert st_ is binlin.Status.SOLVED
    np.testing.assert_allclose(z, [4 / 3, 7 / 3], rtol=1e-14)
    assert state.tolist() == [0, 0]
    assert its == len([r for r in trace if r.rule == "lemke"]) > 0


def test_nonnegative_q_needs_no_pivot():
    sol = binlin.solve(binlin.LCP(np.array([[1.0, -3.0], [2.0, 1.0]]), [1.0, 0.0]), method="lemke")
    assert sol.success and sol.iterations == 0
    np.testing.assert_array_equal(sol.z, [0.0, 0.0])


@pytest.mark.parametrize("method", ["lemke", "auto"])
@pytest.mark.parametrize(
    "M, q",
    [
        (-np.eye(2), [-1.0, -1.0]),  # w = -z - 1 < 0 for every z >= 0
        (-np.eye(5), -np.ones(5)),
        ([[1.0, -1.0], [-1.0, 1.0]], [-1.0, -1.0]),  # PSD; w1 + w2 = -2 < 0
        ([[0.0, -1.0, -1.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]], [-1e-4, -1.0, 1.0]),
    ],
)
def test_infeasible_never_succeeds(M, q, method):
    sol = binlin.solve(binlin.LCP(M, q), method=method)
    assert not sol.success
    assert sol.status is binlin.Status.INFEASIBLE
    assert not sol.residuals().ok


@pytest.mark.parametrize("method", ["auto", "lemke", "factor"])
def test_a_ray_end_whose_point_passes_only_by_cancellation_is_no_solution(method):
    # a rank-deficient PSD M without a solution: Lemke's method ends on a
    # ray at z of 8e11, whose w has entries of -24 on data of order one and
    # still passes the certificate (its rows' scales |M||z| are ~1e12); the
    # ray (or the LP) proves that no solution exists, and that proof wins
    rng = np.random.default_rng([262, 8])
    A = rng.standard_normal((8, 4))
    M, q = A @ A.T, rng.standard_normal(8)
    status, z, *_ = lemke(binlin.LCP(M, q), tol=1e-9)
    assert status is binlin.Status.INFEASIBLE
    assert binlin.check_lcp(M, q, z).ok and (M @ z + q).min() < -1.0
    sol = binlin.solve_lcp(M, q, method=method)
    assert sol.status is binlin.Status.INFEASIBLE and not sol.success
    assert sol.infeasibility is not None and sol.infeasibility.ok


@pytest.mark.parametrize(
    "M, q, z_expected",
    [
        ([[0.0, 1.0], [1.0, 0.0]], [-1.0, -1.0], [1.0, 1.0]),
        ([[0.0, 1.0], [1.0, 0.0]], [-2.0, -3.0], [3.0, 2.0]),
        ([[1.0, 1.0], [1.0, 1.0]], [-1.0, -1.0], None),  # z1 + z2 = 1: a segment of solutions
        ([[0.0, 0.0], [0.0, 0.0]], [0.0, 1.0], None),
    ],
)
@pytest.mark.parametrize("method", ["lemke", "auto"])
def test_non_p_with_solutions(M, q, z_expected, method):
    sol = binlin.solve(binlin.LCP(M, q), method=method)
    assert sol.success and sol.residuals().ok
    if z_expected is not None:
        np.testing.assert_allclose(sol.z, z_expected, rtol=1e-12)


FAMILIES = [T.random_spd, T.random_p_pd_nonsym, T.random_p_triangular, T.random_p_hidden_minkowski]


@pytest.mark.parametrize("family", FAMILIES, ids=lambda f: f.__name__)
@pytest.mark.parametrize("n", [3, 17, 60])
@pytest.mark.parametrize("seed", [0, 1])
def test_agrees_with_principal_pivoting_on_p_matrices(family, n, seed):
    rng = np.random.default_rng(seed)
    p = family(n, rng)
    lem = binlin.solve(p, method="lemke")
    assert lem.success, lem.summary()
    for method in ("factor", "storage"):
        ref = binlin.solve(p, method=method)
        assert ref.success
        scale = max(1.0, float(np.abs(ref.z).max()))
        np.testing.assert_allclose(lem.z, ref.z, atol=1e-9 * scale)
        np.testing.assert_array_equal(lem.active, ref.active)


@pytest.mark.parametrize("n", [5, 40, 150])
def test_contact_mlcp_singular_free_block(n):
    """The paper's form has M(F, F) = 0: Lemke starts from the engine's
    estimate with the equality row basic and must agree with the planted
    solution."""
    pl = T.bordered_contact_planted(n, np.random.default_rng(n))
    sol = binlin.solve(pl.problem, method="lemke")
    assert sol.success, sol.summary()
    np.testing.assert_allclose(sol.z, pl.z, atol=1e-9 * np.abs(pl.z).max())
    assert sol.trace[0].rule == "lemke-start" and sol.trace[0].energy is not None
    assert all(r.energy is not None for r in sol.trace)


def test_mlcp_whose_smallest_q_zone_couples_to_the_equality_row_on_one_side():
    # M(F, F) = 0 and zone 0, of the smallest q, has M(F, 0) = 1 but
    # M(0, F) = 0: it raised the rank of M(F, :), so the greedy start took
    # it, yet M({0, F}, {0, F}) is singular and every start was refused
    M = np.array([[2.0, 0.0, 0.0], [0.0, 1.0, 1.0], [1.0, 1.0, 0.0]])
    sol = binlin.solve_lcp(M, [-1.0, 0.0, -1.0], free=[2], method="lemke")
    assert sol.success, sol.summary()
    np.testing.assert_allclose(sol.z, [0.5, 0.5, -0.5], atol=1e-12)


def test_greedy_start_completes_the_block_with_a_row_and_a_column_of_two_zones():
    # the equality row couples to zone 0 only, its column to zone 1 only:
    # neither zone alone makes M(B, B) regular, the two together do
    M = np.array(
        [[2.0, 1.0, 0.0, 0.0], [1.0, 2.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0]]
    )
    z = np.array([0.5, 1.0, 0.0, 0.7])
    q = np.array([0.0, 0.0, 1.0, 0.0]) - M @ z
    basic = lemke_module._greedy_start(lemke_module._reduce(binlin.LCP(M, q, free=[3])))
    np.testing.assert_array_equal(basic, [True, True, False, True])
    sol = binlin.solve_lcp(M, q, free=[3], method="lemke")
    assert sol.success
    np.testing.assert_allclose(sol.z, z, atol=1e-12)


def test_greedy_start_with_dependent_equality_rows_stops_at_the_cheap_rule(monkeypatch):
    # two identical equality rows: no block holding them is regular, so the
    # passes over every zone, a rank of the whole block each, are not run
    rng = np.random.default_rng(3)
    nf, nc = 6, 30
    G = rng.standard_normal((nf, nf))
    C = rng.standard_normal((nf, nc))
    M = np.block([[G @ G.T, C], [-C.T, np.eye(nc)]])
    M[1], M[:, 1] = M[0], M[:, 0]
    q = rng.standard_normal(nf + nc)
    red = lemke_module._reduce(binlin.LCP(M, q, free=range(nf)))
    ranks = []
    real_rank = np.linalg.matrix_rank
    monkeypatch.setattr(np.linalg, "matrix_rank", lambda A: ranks.append(A.shape) or real_rank(A))
    basic = lemke_module._greedy_start(red)
    np.testing.assert_array_equal(basic, lemke_module._rows_rank_start(red))
    # the cheap rule's ranks (each of nf rows) twice, and three more
    assert sum(1 for shape in ranks if shape[0] != nf) <= 3 + 1


@pytest.mark.parametrize("seed", range(6))
def test_greedy_start_completes_the_whole_starting_block(seed):
    # the bordered form M = [[A, b], [c', 0]] with b_0 = 0 and q_0 the
    # smallest: the classical start (M(F, F) = 0) and the first estimate
    # ({0}) are singular, and the greedy completion must skip zone 0
    rng = np.random.default_rng(seed)
    nc = 4
    B = rng.standard_normal((nc, nc))
    A = B @ B.T + np.eye(nc)
    A[0, 1:3] += 20.0
    b, c = rng.uniform(0.5, 2.0, nc), rng.uniform(0.5, 2.0, nc)
    b[0] = 0.0
    M = np.block([[A, b[:, None]], [c[None, :], np.zeros((1, 1))]])
    z = np.zeros(nc + 1)
    z[[1, 2]] = rng.uniform(0.5, 1.5, 2)
    z[nc] = rng.standard_normal()
    w = np.zeros(nc + 1)
    w[[0, 3]] = rng.uniform(0.5, 1.5, 2)
    q = w - M @ z
    assert np.argmin(q[:nc]) == 0
    red = lemke_module._reduce(binlin.LCP(M, q, free=[nc]))
    basic = lemke_module._greedy_start(red)
    block = M[np.ix_(basic, basic)]
    assert not basic[0] and np.linalg.matrix_rank(block) == basic.sum()
    sol = binlin.solve_lcp(M, q, free=[nc], method="lemke")
    assert sol.success, sol.summary()
    np.testing.assert_allclose(sol.z, z, atol=1e-10 * np.abs(z).max())


def test_singular_from_lemke_says_no_starting_basis_was_regular():
    # the equality row's variable appears in no row (an empty column of M):
    # every basis holding it is singular, so Lemke's method cannot start;
    # its message says so rather than speak of an active set it reached
    M = np.array([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [1.0, 1.0, 0.0]])
    q = [-1.0, -1.0, -2.0 / 3.0]
    sol = binlin.solve_lcp(M, q, free=[2], method="lemke")
    assert sol.status is binlin.Status.SINGULAR
    assert sol.message.startswith("Lemke's method found no starting basis")
    assert binlin.solve_lcp(M, q, free=[2]).success


def test_mlcp_with_nonsingular_free_block():
    rng = np.random.default_rng(5)
    M = T.pd_nonsym_matrix(12, rng)
    q = rng.standard_normal(12)
    p = binlin.LCP(M, q, free=[0, 3, 7])
    lem, ref = binlin.solve(p, method="lemke"), binlin.solve(p, method="factor")
    assert lem.success and ref.success
    np.testing.assert_allclose(lem.z, ref.z, atol=1e-10 * max(1, np.abs(ref.z).max()))
    assert lem.active[[0, 3, 7]].all()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_box_bounds_agree_with_native_engine(seed):
    rng = np.random.default_rng(seed)
    n = 15
    M = T.spd_matrix(n, rng)
    q = 3 * rng.standard_normal(n)
    lo, up = -rng.uniform(0.0, 1.0, n), rng.uniform(0.1, 1.0, n)
    lo[:3] = -np.inf  # only an upper bound: z = u - y
    up[3:6] = np.inf  # only a (shifted) lower bound
    p = binlin.LCP(M, q, lower=lo, upper=up)
    lem, ref = binlin.solve(p, method="lemke"), binlin.solve(p, method="factor")
    assert lem.success and ref.success
    np.testing.assert_allclose(lem.z, ref.z, atol=1e-10 * max(1, np.abs(ref.z).max()))
    np.testing.assert_array_equal(lem.state, ref.state)
    assert set(np.unique(lem.state)) <= {-1, 0, 1}


@pytest.mark.parametrize("n", [10, 30])
def test_degenerate_does_not_cycle(n):
    sol = binlin.solve(T.degenerate(n, np.random.default_rng(n)), method="lemke")
    assert sol.success


@pytest.mark.parametrize("n", [4, 12, 40])
def test_fully_degenerate_ties(n):
    """Every ratio ties at every step (``M = I + 1 1'`` with equal ``q``):
    the lexicographic rule must still end at the solution
    ``z = 1 / (n + 1)``."""
    M = np.eye(n) + np.ones((n, n))
    sol = binlin.solve(binlin.LCP(M, -np.ones(n)), method="lemke")
    assert sol.success
    np.testing.assert_allclose(sol.z, 1.0 / (n + 1), rtol=1e-12)


@pytest.mark.parametrize("family", [T.murty, T.fathi], ids=["murty", "fathi"])
@pytest.mark.parametrize("orientation", ["lower", "upper"])
@pytest.mark.parametrize("n", [6, 10])
def test_exponential_examples(family, orientation, n):
    p = family(n, orientation)
    sol = binlin.solve(p, method="lemke", max_iter=2**n + 50)
    assert sol.success
    np.testing.assert_allclose(sol.z, T.exponential_solution(n, orientation), atol=1e-9)
    default = binlin.solve(p, method="lemke")
    # the default pivot limit is 50 n + 100: either solved or a clear stop
    assert default.success or default.status is binlin.Status.MAX_ITERATIONS
    assert default.iterations <= default_max_pivots(n)


def test_max_iterations_status():
    p = T.random_spd(30, np.random.default_rng(2))
    assert binlin.solve(p, method="lemke").iterations > 5
    sol = binlin.solve(p, method="lemke", max_iter=5)
    assert sol.status is binlin.Status.MAX_ITERATIONS and not sol.success
    assert sol.iterations == 5


def test_trace_records():
    p = T.random_p_pd_nonsym(20, np.random.default_rng(3))
    sol = binlin.solve(p, method="lemke")
    assert sol.success
    pivots = [r for r in sol.trace if r.rule == "lemke"]
    assert len(pivots) == sol.iterations
    assert [r.iteration for r in pivots] == list(range(1, sol.iterations + 1))
    assert all(r.n_infeasible == 1 for r in pivots[:-1]) and pivots[-1].n_infeasible == 0
    assert all(((r.toggled >= 0) & (r.toggled < p.n)).all() for r in sol.trace)
    assert all(r.energy is None and r.objective is None for r in sol.trace)


def test_covering_vector():
    p = T.random_p_triangular(10, np.random.default_rng(4))
    ref = binlin.solve(p, method="factor")
    d = np.random.default_rng(4).uniform(0.5, 2.0, 10)
    st_, z, *_ = lemke(p, 1e-9, cover=d)
    assert st_ is binlin.Status.SOLVED
    np.testing.assert_allclose(z, ref.z, atol=1e-10 * max(1, np.abs(ref.z).max()))
    with pytest.raises(binlin.ParameterError, match="cover"):
        lemke(p, 1e-9, cover=-d)
    with pytest.raises(binlin.ParameterError, match="cover"):
        lemke(p, 1e-9, cover=np.ones(3))


def test_sparse_and_bordered_operators():
    pl = T.bordered_contact_planted(30, np.random.default_rng(9))
    dense = binlin.LCP(pl.problem.operator.to_dense(), pl.problem.q, free=pl.problem.free)
    import scipy.sparse as sp

    sparse = binlin.LCP(sp.csr_matrix(dense.operator.to_dense()), dense.q, free=dense.free)
    zs = [binlin.solve(p, method="lemke").z for p in (pl.problem, dense, sparse)]
    for z in zs[1:]:
        np.testing.assert_allclose(z, zs[0], atol=1e-12 * np.abs(zs[0]).max())


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 5),
    k=st.integers(1, 5),
    seed=st.integers(0, 2**32 - 1),
)
def test_psd_lemke_succeeds_iff_solvable(n, k, seed):
    """For a positive semidefinite (copositive-plus) M, ray termination from
    the classical start proves infeasibility: Lemke succeeds exactly when a
    solution exists (checked by enumerating complementary bases). Low-rank
    integer M gives both outcomes."""
    rng = np.random.default_rng(seed)
    A = rng.integers(-2, 3, size=(n, k)).astype(float)
    S = rng.integers(-2, 3, size=(n, n)).astype(float)
    M = A @ A.T + (S - S.T)  # PSD symmetric part
    q = rng.integers(-4, 5, size=n).astype(float)
    p = binlin.LCP(M, q)
    sol = binlin.solve(p, method="lemke")
    assert sol.success == sol.residuals().ok
    assert sol.success == _enumerate_basic_solution(p)
    if not sol.success:
        assert sol.status is binlin.Status.INFEASIBLE


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 6), seed=st.integers(0, 2**32 - 1))
def test_success_is_certified_for_any_matrix(n, seed):
    """Whatever the matrix, a reported success holds the certificate, and a
    failure carries a non-success status."""
    rng = np.random.default_rng(seed)
    M = rng.integers(-3, 4, size=(n, n)).astype(float)
    q = rng.integers(-3, 4, size=n).astype(float)
    p = binlin.LCP(M, q)
    for method in ("lemke", "auto"):
        sol = binlin.solve(p, method=method)
        assert sol.success == (sol.status is binlin.Status.SOLVED)
        if sol.success:
            assert certify(p, sol.z).ok


def _planted_non_p(n: int, seed: int) -> binlin.LCP:
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    z = np.where(rng.random(n) < 0.5, rng.random(n), 0.0)
    w = np.where(z == 0, rng.random(n), 0.0)
    return binlin.LCP(M, w - M @ z)


def test_restarts_on_random_non_p_matrices():
    """Gaussian matrices (neither P nor copositive) with a planted solution:
    every case has a solution. The restarts with random covering weights
    must keep Lemke's success rate up (measured 38 of 40 with them, 32
    without), and no failure may be reported as a success."""
    solved = 0
    for seed in range(40):
        p = _planted_non_p(7, seed)
        sol = binlin.solve(p, method="lemke")
        assert sol.success == sol.residuals().ok
        solved += sol.success
        if not sol.success:
            starts = [r for r in sol.trace if r.rule == "lemke-start"]
            assert len(starts) >= 1 + lemke_module.RESTARTS
    assert solved >= 35


def test_free_rows_and_box_bounds_together():
    rng = np.random.default_rng(11)
    n = 14
    M = T.pd_nonsym_matrix(n, rng)
    q = 2 * rng.standard_normal(n)
    lo = np.where(rng.random(n) < 0.5, -rng.uniform(0, 1, n), 0.0)
    up = np.where(rng.random(n) < 0.5, rng.uniform(0.1, 1, n), np.inf)
    p = binlin.LCP(M, q, free=[2, 9], lower=lo, upper=up)
    lem, ref = binlin.solve(p, method="lemke"), binlin.solve(p, method="factor")
    assert lem.success and ref.success
    np.testing.assert_allclose(lem.z, ref.z, atol=1e-10 * max(1, np.abs(ref.z).max()))
    np.testing.assert_array_equal(lem.state, ref.state)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(2, 12), seed=st.integers(0, 2**32 - 1))
def test_zone_order_does_not_matter(n, seed):
    """Permuting the zones of a P-matrix LCP permutes Lemke's solution."""
    rng = np.random.default_rng(seed)
    p = T.random_p_pd_nonsym(n, rng)
    perm = rng.permutation(n)
    M = p.operator.to_dense()
    pp = binlin.LCP(M[np.ix_(perm, perm)], p.q[perm])
    a, b = binlin.solve(p, method="lemke"), binlin.solve(pp, method="lemke")
    assert a.success and b.success
    np.testing.assert_allclose(b.z, a.z[perm], atol=1e-10 * max(1, np.abs(a.z).max()))


@pytest.mark.parametrize("cover, first", [([1.0, 1.0], 1), ([1.0, 10.0], 0)])
def test_covering_vector_sets_the_first_pivot(cover, first):
    """``z0`` enters at ``max(-q_i / d_i)``: the first leaving ``w_i`` is the
    row of the smallest ``q_i / d_i`` (the matrix is badly scaled on purpose,
    so the row equilibration must not change which row that is)."""
    p = binlin.LCP([[2.0, 0.5], [0.5, 300.0]], [-1.0, -2.0])
    st_, z, _, trace, _ = lemke(p, 1e-9, cover=np.array(cover))
    assert st_ is binlin.Status.SOLVED
    assert trace[1].toggled.tolist() == [first]


@pytest.mark.parametrize("method", ["lemke", "auto", "factor"])
@pytest.mark.parametrize("scale", [1e-300, 1e-200])
def test_an_answer_beyond_floating_point_ends_without_a_crash(method, scale):
    # z = 1e600 (or 1e400): the tableau's ratios became NaN and Lemke's
    # lexicographic test once raised a bare ValueError
    with np.errstate(all="ignore"):
        sol = binlin.solve_lcp([[scale]], [-1.0 / scale], method=method)
    assert not sol.success
    assert sol.status in (binlin.Status.NUMERICAL_ERROR, binlin.Status.SINGULAR)


def test_rays_must_be_a_list():
    with pytest.raises(binlin.ParameterError, match="rays: give a list"):
        lemke(binlin.LCP(-np.eye(2), -np.ones(2)), 1e-9, rays=())
    rays: list = []
    status, *_ = lemke(binlin.LCP(-np.eye(2), -np.ones(2)), 1e-9, rays=rays)
    assert status is binlin.Status.INFEASIBLE and rays
    assert binlin.check_infeasibility(binlin.LCP(-np.eye(2), -np.ones(2)), rays[0]).ok


def test_rays_without_a_proof_are_no_conclusion():
    # a source-free circuit stub whose nodes float behind off diodes (node
    # voltages free, two ideal-diode currents): z = 0 solves it, yet every
    # start of Lemke's method ends on a ray and no Farkas certificate exists;
    # that is no proof of infeasibility (it was reported INFEASIBLE)
    M = np.zeros((6, 6))
    M[0, 4] = M[0, 5] = M[4, 0] = M[5, 0] = 1.0
    M[1, 5] = M[5, 1] = -1.0
    M[1, 1], M[1, 2], M[2, 1] = -0.001, 0.001, 0.001
    M[2, 2], M[2, 3], M[3, 2], M[3, 3] = -0.101, 0.1, 0.1, -0.1
    p = binlin.LCP(M, [0, 0, 0, 0, 0, 0.3], free=[0, 1, 2, 3])
    sol = binlin.solve(p, method="lemke")
    assert sol.status is binlin.Status.RAY_TERMINATION and sol.infeasibility is None
    assert "no conclusion" in sol.message
    assert binlin.solve(p).success


@pytest.mark.parametrize("max_iter", [None, 8, 12, 10_000])
def test_a_given_max_iter_bounds_the_crossover_too(monkeypatch, max_iter):
    # the crossover used to run max(20, n) iterations whatever max_iter was
    # given, against binlin.solve's rule that it bounds each stage on its own
    from binlin.engine import driver

    limits = []
    real_solve = driver.solve

    def spy(problem, **kwargs):
        limits.append(kwargs["max_iter"])
        return real_solve(problem, **kwargs)

    # every complementary basis is handed to the crossover
    monkeypatch.setattr(lemke_module, "_polish", lambda problem, z, state, tol: (z, False))
    monkeypatch.setattr(driver, "solve", spy)
    rng = np.random.default_rng(11)
    n = 30
    q = np.abs(rng.standard_normal(n))
    q[[3, 17]] = -1.0  # Lemke needs 6 pivots: a complementary basis within every limit
    status, *_ = lemke(binlin.LCP(T.spd_matrix(n, rng), q), 1e-9, max_iter=max_iter)
    assert status is binlin.Status.SOLVED
    default = max(20, n)
    expected = default if max_iter is None else min(default, max_iter)
    assert limits and all(limit == expected for limit in limits)
