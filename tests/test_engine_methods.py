"""Every method of the engine on every family of :mod:`binlin.testing`.

The random families plant their solution, so each answer is compared with a
known ``z`` (unique, every matrix here being a P-matrix or, for the bordered
contact form, having a positive definite ``W``), not only with the
certificate. Murty's and Fathi's examples are compared with their closed-form
solution ``e_1`` / ``e_n``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import binlin
from binlin import testing as T
from binlin.engine.driver import ScaleReads, mis_specified

PIVOT_METHODS = ("resolve", "storage", "schur", "factor", "auto")
METHODS = (*PIVOT_METHODS, "lemke")

BUILDERS = {
    "spd": lambda n, rng: T.spd_matrix(n, rng, 1e3),
    "p_pd_nonsym": T.pd_nonsym_matrix,
    "p_triangular_lower": lambda n, rng: T.triangular_p_matrix(n, rng, lower=True),
    "p_triangular_upper": lambda n, rng: T.triangular_p_matrix(n, rng, lower=False),
    "p_hidden_minkowski": T.hidden_minkowski_matrix,
}


def need(method: str) -> None:
    """Lemke lives in its own module; skip only while it is missing."""
    if method == "lemke":
        pytest.importorskip("binlin.engine.lemke")


def assert_matches(sol: binlin.Solution, z_star: np.ndarray, rtol: float = 1e-8) -> None:
    assert sol.success, sol.summary()
    assert sol.status is binlin.Status.SOLVED
    assert sol.residuals().ok
    scale = max(1.0, float(np.abs(z_star).max()))
    np.testing.assert_allclose(sol.z, z_star, rtol=0, atol=rtol * scale)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("family", sorted(BUILDERS))
@pytest.mark.parametrize("n", [1, 7, 40])
@pytest.mark.parametrize("seed", [0, 1])
def test_random_p_and_spd(method, family, n, seed):
    need(method)
    rng = np.random.default_rng(seed)
    pl = T.planted(BUILDERS[family](n, rng), rng, fraction=0.5, name=family)
    sol = binlin.solve(pl.problem, method=method)
    assert_matches(sol, pl.z)
    # the branch choice is the planted one wherever it is not degenerate
    np.testing.assert_array_equal(sol.active, pl.active)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("fraction", [0.05, 0.4, 0.8, 1.0])
@pytest.mark.parametrize("dense", [False, True])
def test_bordered_contact(method, fraction, dense):
    need(method)
    rng = np.random.default_rng(11)
    pl = T.bordered_contact_planted(60, rng, fraction=fraction, dense=dense)
    sol = binlin.solve(pl.problem, method=method)
    assert_matches(sol, pl.z)
    np.testing.assert_array_equal(sol.active, pl.active)
    # the free row is the equilibrium row: forces sum to F
    F = -pl.problem.q[-1]
    assert sol.z[:-1].sum() == pytest.approx(F, rel=1e-12)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_degenerate(method, seed):
    need(method)
    rng = np.random.default_rng(seed)
    n = 30
    M = T.spd_matrix(n, rng, 1e2)
    act = np.zeros(n, dtype=bool)
    act[rng.permutation(n)[:12]] = True
    pl = T.planted(M, rng, active=act, n_degenerate=8)
    sol = binlin.solve(pl.problem, method=method)
    assert_matches(sol, pl.z)
    # degenerate zones (z = w = 0) may sit in either branch; the others may not
    nondeg = (pl.z > 0) | (pl.w > 0)
    np.testing.assert_array_equal(sol.active[nondeg], pl.active[nondeg])
    if method != "lemke":
        assert sol.iterations <= n


@pytest.mark.parametrize("family", sorted(T.FAMILIES))
def test_family_generators_are_solvable_and_named(family):
    rng = np.random.default_rng(3)
    problem = T.FAMILIES[family](12, rng)
    assert family.split("_")[0] in problem.name
    sol = binlin.solve(problem)
    assert sol.success, sol.summary()


@pytest.mark.parametrize("method", PIVOT_METHODS)
@pytest.mark.parametrize("kind", ["murty", "fathi"])
@pytest.mark.parametrize("orientation", ["lower", "upper"])
@pytest.mark.parametrize("n", [10, 16, 24, 48])
def test_exponential_examples_default_options(method, kind, orientation, n):
    """Both orientations terminate with the exact answer under the default
    (safeguarded) policy and the default iteration limit, in O(n) steps:
    the safeguard must not fall into Murty's 2^n - 1 least-index path."""
    problem = getattr(T, kind)(n, orientation)
    sol = binlin.solve(problem, method=method)
    assert_matches(sol, T.exponential_solution(n, orientation), rtol=1e-12)
    assert sol.iterations <= 2 * n


@pytest.mark.parametrize("kind", ["murty", "fathi"])
@pytest.mark.parametrize("orientation", ["lower", "upper"])
def test_exponential_examples_lemke(kind, orientation):
    """Complementary pivoting can need 2^n pivots on these (Murty 1978,
    Fathi 1979; how many depends on the covering vector and tie rules), so
    Lemke gets a limit of 2^(n+1) pivots at n = 10 and must end at the
    answer."""
    need("lemke")
    n = 10
    sol = binlin.solve(getattr(T, kind)(n, orientation), method="lemke", max_iter=2 ** (n + 1))
    assert_matches(sol, T.exponential_solution(n, orientation), rtol=1e-12)


@pytest.mark.parametrize("kind", ["murty", "fathi"])
@pytest.mark.parametrize("n", [4, 6, 8])
def test_least_index_rule_is_exponential_on_the_upper_orientation(kind, n):
    """The examples are what the literature says they are: Murty's
    least-index rule from z = 0 needs exactly 2^n - 1 pivots on the upper
    orientation and one on the lower one."""
    up = binlin.solve(getattr(T, kind)(n, "upper"), policy="single", init=[], max_iter=2**n)
    lo = binlin.solve(getattr(T, kind)(n, "lower"), policy="single", init=[], max_iter=2**n)
    assert up.success and lo.success
    assert up.iterations == 2**n - 1
    assert lo.iterations == 1


@pytest.mark.parametrize("method", METHODS)
def test_infeasible_is_never_a_success(method):
    need(method)
    n = 5
    sol = binlin.solve_lcp(-np.eye(n), -np.ones(n), method=method)
    assert not sol.success
    assert sol.status is not binlin.Status.SOLVED
    assert not sol.residuals().ok
    if method in ("auto", "lemke"):
        assert sol.status is binlin.Status.INFEASIBLE


def _psd_without_solution(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A rank-deficient PSD ``M = B B'`` with a null vector ``d > 0`` and
    ``q'd < 0``: no ``z >= 0`` has ``M z + q >= 0`` (``d'(M z + q) = q'd``)."""
    rng = np.random.default_rng(seed)
    n, rank = 41, 13
    d = rng.uniform(0.5, 1.5, n)
    G = rng.standard_normal((n, rank))
    B = G - np.outer(d, d @ G) / (d @ d)
    q = rng.standard_normal(n)
    return B @ B.T, q - d * (max(q @ d, 0.0) + 1.0) / (d @ d)


@pytest.mark.parametrize("method", METHODS)
def test_rank_deficient_psd_without_solution_is_never_a_success(method):
    # nearby problems have solutions of size 1e13-1e16, whose residuals are
    # small against their own terms: an updated factor of a singular active
    # block once reported 8 of these 30 as solved
    need(method)
    for seed in range(30):
        sol = binlin.solve_lcp(*_psd_without_solution(seed), method=method)
        assert not sol.success, seed
        if method in ("auto", "lemke"):
            assert sol.status is binlin.Status.INFEASIBLE, seed


def test_rank_deficient_psd_without_solution_with_the_updated_factor(monkeypatch):
    # the same with every active block held by block updates: an appended
    # zone whose pivot is at the rounding level of the block's diagonal
    # makes the block singular, however well conditioned the pivot is alone
    from binlin.engine.factor import FactorKernel

    monkeypatch.setattr(FactorKernel, "FRESH_MAX", 0)
    for seed in range(30):
        sol = binlin.solve_lcp(*_psd_without_solution(seed))
        assert not sol.success and sol.status is binlin.Status.INFEASIBLE, seed


def _random_psd_mlcp(rng: np.random.Generator):
    n = int(rng.integers(3, 40))
    B = rng.standard_normal((n, int(rng.integers(1, n))))
    M = B @ B.T * 10.0 ** rng.integers(-3, 3)
    q = rng.standard_normal(n) * 10.0 ** rng.integers(-3, 3)
    if rng.random() < 0.5:  # nudged towards feasible
        q = q - M @ np.abs(rng.standard_normal(n)) * rng.random()
    free = np.zeros(n, bool)
    if rng.random() < 0.4:
        free[rng.choice(n, int(rng.integers(1, max(2, n // 5))), replace=False)] = True
    return M, q, free


def _lp_feasible(M, q, free) -> bool:
    """Is there ``z`` with ``z_C >= 0``, ``(M z + q)_C >= 0``, ``(M z + q)_F = 0``
    (an independent check: scipy's HiGHS)?"""
    from scipy.optimize import linprog

    c = ~free
    res = linprog(
        np.zeros(q.size),
        A_ub=-M[c],
        b_ub=q[c],
        A_eq=M[free] if free.any() else None,
        b_eq=-q[free] if free.any() else None,
        bounds=[(0, None) if ci else (None, None) for ci in c],
        method="highs",
    )
    assert res.status in (0, 2), res.message
    return res.status == 0


def test_rank_deficient_psd_mlcps_succeed_exactly_when_feasible():
    # for a PSD M, an MLCP has a solution exactly when it is feasible: binlin
    # must solve every feasible one and claim none of the others (most of
    # these are infeasible, with nearby problems solved by huge z)
    rng = np.random.default_rng(2024)
    outcomes = []
    for _ in range(240):
        M, q, free = _random_psd_mlcp(rng)
        sol = binlin.solve_lcp(M, q, free=free)
        outcomes.append((_lp_feasible(M, q, free), sol.success))
    assert all(feasible == ok for feasible, ok in outcomes), outcomes
    assert 20 <= sum(f for f, _ in outcomes) <= 220  # both kinds are tested


@pytest.mark.parametrize("fresh_max", [None, 0])
def test_rank_deficient_blocks_of_spread_scales_are_never_accepted(fresh_max, monkeypatch):
    # M = B B' of rank 10 whose non-zero eigenvalues span 1e-4..1e4, with
    # 0, 1 or 4 equality rows: a Schur complement of such a block (of the
    # equality rows, of appended zones, or the capacitance system) that is
    # singular in exact arithmetic came out as the forward error of the
    # eliminated, ill-conditioned part, well conditioned on its own norm,
    # and 94 of 298 infeasible problems were reported solved (z of 1e11 to
    # 1e16). Every success must now rest on an active block of full
    # numerical rank (a full-rank block of condition 1e12 may still give a
    # z that passes the relative certificate: that is an answer, at tol)
    from binlin.engine.factor import FactorKernel

    if fresh_max is not None:
        monkeypatch.setattr(FactorKernel, "FRESH_MAX", fresh_max)
    solved = 0
    for seed in range(90):
        rng = np.random.default_rng(seed)
        n, rank = 30, 10
        B = rng.standard_normal((n, rank)) * 10.0 ** rng.uniform(-2, 2, rank)
        M, q = B @ B.T, rng.standard_normal(n)
        free = np.zeros(n, bool)
        free[rng.choice(n, (0, 1, 4)[seed % 3], replace=False)] = True
        sol = binlin.solve_lcp(M, q, free=free)
        if sol.success:
            solved += 1
            A = np.flatnonzero(sol.active)
            assert np.linalg.matrix_rank(M[np.ix_(A, A)]) == A.size, seed
    assert solved < 10  # nearly all of these have no solution


@pytest.mark.parametrize("spread", [2.0, 4.0, 6.0])
def test_rows_in_units_far_apart_give_the_planted_answer(spread):
    # M = D A D with A well conditioned and D spanning 10^(+-spread): the
    # answer must be the planted one in every zone's own units. When a
    # zone's z was judged against max|z| (normwise), a kernel that accepted
    # these blocks as regular once reported a z of -0.2 in its zone's units
    # as solved (spread 5); the zone scales are now per zone, and the
    # factorisations judge such blocks equilibrated, so the factor kernel
    # solves them itself (tests/test_engine_linalg.py)
    for seed in range(8):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(10, 80))
        A = rng.standard_normal((n, n))
        A = A @ A.T / n + 0.5 * np.eye(n)
        d = 10.0 ** rng.uniform(-spread, spread, n)
        active = rng.random(n) < 0.5
        z0 = np.where(active, rng.uniform(0.5, 1.5, n) / d, 0.0)
        w0 = np.where(active, 0.0, rng.uniform(0.1, 1.0, n) * d)
        M = d[:, None] * A * d[None, :]
        sol = binlin.solve_lcp(M, w0 - M @ z0)
        assert sol.success, seed
        np.testing.assert_array_equal(sol.active, active)
        assert np.abs((sol.z - z0) * d).max() <= 1e-9, seed


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("big", [1e6, 1e10, 1e14])
def test_decoupled_subsystems_of_far_apart_sizes_are_each_solved(method, big):
    # two SPD subsystems, the second's loads `big` times the first's: every
    # method once reported z = (big, 2.9, -2.1) as solved on the 3 x 3 case
    # (a zone judged on max|z| = big), and check_lcp agreed
    need(method)
    for seed in range(6):
        rng = np.random.default_rng(seed)
        blocks, z0, w0 = [], [], []
        for scale in (1.0, big):
            k = int(rng.integers(2, 12))
            A = rng.standard_normal((k, k))
            A = A @ A.T / k + 0.3 * np.eye(k)
            active = rng.random(k) < 0.5
            z0.append(np.where(active, rng.uniform(0.5, 1.5, k), 0.0) * scale)
            w0.append(np.where(active, 0.0, rng.uniform(0.1, 1.0, k)) * scale)
            blocks.append(A)
        M = np.block(
            [
                [blocks[0], np.zeros((blocks[0].shape[0], blocks[1].shape[0]))],
                [np.zeros((blocks[1].shape[0], blocks[0].shape[0])), blocks[1]],
            ]
        )
        z0, w0 = np.concatenate(z0), np.concatenate(w0)
        sol = binlin.solve_lcp(M, w0 - M @ z0, method=method)
        assert sol.success, (seed, sol.summary())
        k0 = blocks[0].shape[0]
        for part, scale in ((slice(0, k0), 1.0), (slice(k0, None), big)):
            assert np.abs(sol.z[part] - z0[part]).max() <= 1e-8 * scale, seed


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(
    "M, q",
    [
        # a decoupled zone's q of 1e41 floored every other row's scale: z = 0
        # with w_0 = -0.5 was reported solved
        ([[2.0, -1.0, 0.0], [-1.0, 2.0, 0.0], [0.0, 0.0, 1.0]], [0.5, -2.0, 1e41]),
        # ... and of 1e30 stopped the loop there (not verified)
        ([[2.0, -1.0, 0.0], [-1.0, 2.0, 0.0], [0.0, 0.0, 1.0]], [0.5, -2.0, 1e30]),
        # an active decoupled zone of 1e30 excused w_0 = -0.5 as rounding
        ([[2.0, -1.0, 0.0], [-1.0, 2.0, 0.0], [0.0, 0.0, 1.0]], [0.5, -2.0, -1e30]),
        ([[1.0, -1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.5, -1.0, -1e30]),
    ],
)
def test_a_decoupled_huge_zone_hides_no_other_row(method, M, q):
    need(method)
    M, q = np.array(M), np.array(q)
    sol = binlin.solve_lcp(M, q, method=method)
    assert sol.success, sol.summary()
    small = binlin.solve_lcp(M[:2, :2], q[:2])  # the same subsystem alone
    np.testing.assert_allclose(sol.z[:2], small.z, rtol=1e-12, atol=0)
    assert sol.w[:2].min() >= -1e-15


@pytest.mark.parametrize("method", METHODS)
def test_throw_raises_solve_error_with_the_solution(method):
    need(method)
    with pytest.raises(binlin.SolveError, match="failed") as info:
        binlin.solve_lcp(-np.eye(3), -np.ones(3), method=method, throw=True)
    assert isinstance(info.value.solution, binlin.Solution)
    assert not info.value.solution.success


def test_throw_is_silent_on_success():
    sol = binlin.solve_lcp([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0], throw=True)
    assert sol.success


@pytest.mark.parametrize("method", ["resolve", "storage", "schur", "factor"])
def test_max_iterations_status(method):
    problem = T.murty(8, "upper")
    sol = binlin.solve(problem, method=method, policy="single", init=[], max_iter=5)
    assert sol.status is binlin.Status.MAX_ITERATIONS
    assert not sol.success
    assert sol.iterations == 5
    assert "max_iter" in sol.status.message


def test_auto_falls_back_to_lemke_when_pivoting_fails():
    need("lemke")
    problem = T.murty(8, "upper")
    sol = binlin.solve(problem, method="auto", policy="single", init=[], max_iter=5)
    assert sol.method == "lemke"
    assert_matches(sol, T.exponential_solution(8, "upper"), rtol=1e-12)


def test_auto_gives_way_to_lemke_once_pivoting_stops_setting_new_lows(monkeypatch):
    # a symmetric indefinite M (not P): block pivoting wanders; with no
    # max_iter, "auto" stops it after n iterations without a new lowest count
    # of mis-specified zones, where it used to spend the whole 20 n budget
    need("lemke")
    from binlin.engine import driver

    runs = []
    pivot = driver._pivot_solve
    monkeypatch.setattr(
        driver,
        "_pivot_solve",
        lambda *a, **k: (lambda out: (runs.append((out[0], out[5], k.get("handover"))), out)[1])(
            pivot(*a, **k)
        ),
    )
    n = 100
    rng = np.random.default_rng(0)
    A = rng.standard_normal((n, n))
    sol = binlin.solve_lcp((A + A.T) / 2, rng.standard_normal(n))
    # Lemke's method ends on rays without a proof (a ray proves nothing for
    # this M), so the pivoting resumes with the rest of its budget: no
    # answer, and no claim that there is none
    assert not sol.success and sol.infeasibility is None
    assert sol.status is binlin.Status.MAX_ITERATIONS
    status, iterations, handover = runs[0]
    assert handover == (n, 32) and status is binlin.Status.MAX_ITERATIONS
    # a block that is not positive definite proved M is not P: 50 iterations
    # without a new lowest are enough
    assert driver.AUTO_STALL_MIN <= iterations < n
    # a non-symmetric M gives no such proof: n iterations
    runs.clear()
    sol = binlin.solve_lcp(A, rng.standard_normal(n))
    assert sol.method == "lemke" and runs[0][0] is binlin.Status.MAX_ITERATIONS
    assert n <= runs[0][1] < 3 * n < driver._default_max_iter(n)
    # so is the budget of a problem too large for a cheap Lemke
    runs.clear()
    monkeypatch.setattr(driver, "AUTO_HANDOVER_MAX_N", n - 1)
    binlin.solve_lcp((A + A.T) / 2, rng.standard_normal(n))
    assert runs[0][2] is None and runs[0][1] == driver._default_max_iter(n)
    monkeypatch.setattr(driver, "AUTO_HANDOVER_MAX_N", 2000)
    # a max_iter of the user's is the budget, spent whole
    runs.clear()
    binlin.solve_lcp((A + A.T) / 2, rng.standard_normal(n), max_iter=4 * n)
    assert runs[0][2] is None and runs[0][1] == 4 * n
    # and a P-matrix whose count stalls for long stretches still ends in the pivoting
    runs.clear()
    sol = binlin.solve(T.murty(200, "lower"))
    assert sol.method == "factor" and sol.success and runs[0][1] > 100


@pytest.mark.parametrize("fresh_max", [128, 0])
def test_the_factor_kernel_notes_a_block_that_is_not_positive_definite(fresh_max, monkeypatch):
    from binlin.engine.factor import FactorKernel
    from binlin.engine.kernel import ACTIVE, LOWER

    monkeypatch.setattr(FactorKernel, "FRESH_MAX", fresh_max)  # fresh, then updated factors

    def seen(problem, active):
        kernel = FactorKernel(problem)
        state = np.full(problem.n, LOWER, dtype=np.int8)
        state[active] = ACTIVE
        state[problem.free] = ACTIVE
        kernel.start(state)
        return kernel.indefinite_seen

    indefinite = binlin.LCP([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [-1.0] * 3)
    assert seen(indefinite, [0, 1])  # eigenvalues 3 and -1
    assert not seen(indefinite, [0, 2])
    contact = T.bordered_contact(30, np.random.default_rng(0))
    assert not seen(contact, np.arange(10, 20))  # the bordered block is indefinite by design
    assert not seen(T.random_p_pd_nonsym(12, np.random.default_rng(1)), np.arange(6))


def test_auto_hands_over_after_many_retreats_from_singular_blocks():
    # a rank-deficient PSD M without a solution: every block step meets a
    # singular block and retreats (halved steps, then single pivots); 120
    # single pivots before the halving, 6 halved steps now, before no
    # retreat is regular
    need("lemke")
    from binlin.engine import driver
    from binlin.engine.policies import make_policy

    rng = np.random.default_rng(2)
    n = 200
    B = rng.standard_normal((n, n // 10))
    p = binlin.LCP(B @ B.T, rng.standard_normal(n))

    def retreats(handover):
        state = driver.default_state(p)
        out = driver._pivot_solve(
            p, driver.FactorKernel, state, 1e-9, 20 * n, make_policy(None), handover=handover
        )
        return out[0], sum(r.rule in ("halved", "single") for r in out[4])

    status, count = retreats(None)  # the whole way
    assert status is binlin.Status.SINGULAR and count > 3
    # a hand-over after 3 retreats ends the pivoting there
    assert retreats((10**6, 3)) == (binlin.Status.MAX_ITERATIONS, 3)
    sol = binlin.solve(p)
    assert sol.method == "lemke" and sol.status is binlin.Status.INFEASIBLE


def test_a_handed_over_pivoting_resumes_when_lemke_fails(monkeypatch):
    from binlin.engine import driver

    monkeypatch.setattr(driver, "_auto_handover", lambda n: (1, 1))
    monkeypatch.setattr(
        driver,
        "_lemke",
        lambda p, tol, max_iter, t_start: binlin.Solution.certified(
            p, binlin.Status.MAX_ITERATIONS, np.zeros(p.n), np.zeros(p.n, np.int8), [], 0,
            "lemke", tol, t_start,
        ),
    )  # fmt: skip
    sol = binlin.solve(T.murty(40, "lower"))
    assert sol.success and sol.method == "factor"
    assert_matches(sol, T.exponential_solution(40, "lower"), rtol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_schur_solves_a_triangular_p_matrix_whose_inverse_is_badly_scaled(seed):
    # entries of U(-1, 1) below a diagonal in [1, 2]: M^-1 grows to 1e8 down
    # its rows, and its blocks, of condition 1e14 unscaled (1e3 scaled),
    # once ended schur at SINGULAR, blaming P-ness on a P-matrix
    rng = np.random.default_rng(seed)
    n = 300
    M = np.tril(rng.uniform(-1.0, 1.0, (n, n)), -1) + np.diag(rng.uniform(1.0, 2.0, n))
    q = rng.standard_normal(n)
    ref = binlin.solve_lcp(M, q, method="resolve")
    sol = binlin.solve_lcp(M, q, method="schur")
    assert ref.success and sol.success and sol.residuals().ok
    np.testing.assert_array_equal(sol.active, ref.active)
    np.testing.assert_allclose(sol.z, ref.z, rtol=1e-9, atol=1e-12 * np.abs(ref.z).max())
    # the same iterations as the paper's other kernels
    assert [tuple(r.toggled) for r in sol.trace] == [tuple(r.toggled) for r in ref.trace]


@pytest.mark.parametrize(
    "M, q",
    [
        ([[9.0, 2.0], [2.0, 2.0]], [0.0, 2.0]),  # SPD, cond 6
        ([[2.0, 0.0, 0.0], [3.0, 1.0, 0.0], [2.0, 3.0, 2.0]], [3.0, 1.0, 0.0]),
    ],
)
def test_schur_stops_at_a_tie_instead_of_reversing_it_forever(M, q):
    # the answer is z = 0 with w_i = 0 exactly on one row: eq. 48 gives
    # w_i = -6e-16 there (rounding on the scale of zhat), which was judged
    # on the row's own scale and reversed the zone for all 200 iterations
    sol = binlin.solve_lcp(M, q, method="schur")
    assert sol.success and sol.iterations == 0
    np.testing.assert_array_equal(sol.z, 0.0)


def test_schur_takes_the_other_kernels_iterations_on_small_spd_problems_with_ties():
    # B B' + I of 2-4 zones with integer entries and half of q zero: 101 of
    # 4000 such problems once ended schur at MAX_ITERATIONS
    rng = np.random.default_rng(11)
    for _ in range(400):
        n = int(rng.integers(2, 5))
        B = rng.integers(-2, 3, size=(n, n)).astype(float)
        q = rng.integers(-3, 4, size=n).astype(float)
        q[rng.random(n) < 0.5] = 0.0
        p = binlin.LCP(B @ B.T + np.eye(n), q)
        ref = binlin.solve(p, method="resolve")
        sol = binlin.solve(p, method="schur")
        assert ref.success and sol.success, sol.summary()
        assert [tuple(r.toggled) for r in sol.trace] == [tuple(r.toggled) for r in ref.trace]


@pytest.mark.parametrize("method", PIVOT_METHODS)
def test_a_consistent_degenerate_choice_is_certified_exactly(method):
    # z = (0, 3, 3), every zone active, zone 0 degenerate: row 0 (z_0 = 0)
    # fixes z_0 alone, but LU with row pivoting of the whole block left
    # z_0 = 1e-32 (1e-47 refined), which the certificate rejects (w_0 / s_0
    # = 1); solved block by block, the same choice is exact
    M = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, -1.0, 1.0]])
    sol = binlin.solve_lcp(M, [0.0, -3.0, 0.0], method=method, init=[0, 1, 2])
    assert sol.success, sol.summary()
    np.testing.assert_array_equal(sol.z, [0.0, 3.0, 3.0])


def test_warm_starts_from_every_consistent_choice_of_triangular_problems_with_ties():
    # lower-triangular integer P-matrices (diagonal 1 or 2) and q with
    # zeros: every principal block is triangular, so forward substitution
    # gives each choice's exact z, and every choice consistent exactly is a
    # warm start each method must certify (of these 850, 1-2 per method
    # ended not_verified, and 18 with schur, which also cycled)
    from scipy.linalg import solve_triangular

    rng = np.random.default_rng(5)
    for _ in range(200):
        n = int(rng.integers(2, 6))
        M = np.tril(rng.integers(-3, 4, size=(n, n)), -1) + np.diag(rng.integers(1, 3, size=n))
        M = M.astype(float)
        q = rng.integers(-4, 5, size=n).astype(float)
        q[rng.random(n) < 0.5] = 0.0
        for mask in range(1 << n):
            A = np.flatnonzero([(mask >> i) & 1 for i in range(n)])
            z = np.zeros(n)
            z[A] = solve_triangular(M[np.ix_(A, A)], -q[A], lower=True)
            w = M @ z + q
            if np.any(z < 0) or np.any(np.delete(w, A) < 0):
                continue
            for method in ("factor", "resolve", "storage", "schur"):
                sol = binlin.solve_lcp(M, q, method=method, init=A)
                assert sol.success, (method, M.tolist(), q.tolist(), A.tolist())


def test_schur_keeps_a_degenerate_active_zone_at_its_bound():
    # the answer is z = 0 (q >= 0); zone 1 started active, where eq. 48 gives
    # z_1 = 2.5e-32 by cancellation, and row 3 (M_31 = -1, q_3 = 0) read
    # w_3 = -2.5e-32 on its own terms, once its w was M z + q: zone 3 was
    # reversed for 200 iterations
    M = np.array(
        [
            [1, 0, 0, 0, 0, 0],
            [0, 2, 0, 0, 0, 0],
            [-1, 2, 1, 0, 0, 0],
            [2, -1, 1, 2, 0, 0],
            [2, 0, 1, -1, 1, 0],
            [-3, -2, 3, 0, -2, 2],
        ],
        dtype=float,
    )
    q = np.array([0.0, 0.0, 2.0, 0.0, 3.0, 1.0])
    ref = binlin.solve_lcp(M, q, method="resolve", init=[1])
    sol = binlin.solve_lcp(M, q, method="schur", init=[1])
    assert ref.success and sol.success
    np.testing.assert_array_equal(sol.z, 0.0)
    assert [tuple(r.toggled) for r in sol.trace] == [tuple(r.toggled) for r in ref.trace]


def test_singular_status_for_a_non_p_matrix():
    # M(A, A) = 0 for A = {0}: the pivot methods must say singular, not guess
    M = np.array([[0.0, 1.0], [1.0, 0.0]])
    sol = binlin.solve_lcp(M, [-1.0, 1.0], method="factor")
    assert sol.status is binlin.Status.SINGULAR
    assert not sol.success
    assert "lemke" in sol.status.message


@pytest.mark.parametrize("method", PIVOT_METHODS)
def test_solution_is_read_only_and_consistent(method):
    rng = np.random.default_rng(5)
    pl = T.planted(T.spd_matrix(10, rng), rng)
    sol = binlin.solve(pl.problem, method=method)
    for arr in (sol.z, sol.w, sol.active, sol.state):
        with pytest.raises(ValueError):
            arr[0] = 1
    w = pl.problem.operator.matvec(sol.z) + pl.problem.q
    np.testing.assert_allclose(sol.w[~sol.active], w[~sol.active], atol=1e-12)
    assert np.all(sol.w[sol.active] == 0.0)
    assert sol.method == ("factor" if method == "auto" else method)
    idx, _ = mis_specified(pl.problem, sol.state, sol.z, sol.w, 1e-9)
    assert idx.size == 0


def test_solve_lcp_shortcut_matches_solve():
    rng = np.random.default_rng(8)
    pl = T.bordered_contact_planted(20, rng, dense=True)
    M = pl.problem.operator.to_dense()
    a = binlin.solve_lcp(M, pl.problem.q, free=[20], method="storage")
    b = binlin.solve(binlin.LCP(M, pl.problem.q, free=[20]), method="storage")
    np.testing.assert_array_equal(a.z, b.z)
    assert a.iterations == b.iterations


@pytest.mark.parametrize("support", [5, 60, 120])
@pytest.mark.parametrize("negative", [0.1, 1.0])
@pytest.mark.parametrize("seed", range(2))
@pytest.mark.parametrize("bound_from", [0, None])
def test_mis_specified_is_the_exact_componentwise_rule(
    support, negative, seed, bound_from, monkeypatch
):
    # whichever way the scales are obtained (rows of the support, one product
    # |M||z| for all rows, the bound from the support's column maxima, or the
    # ||M||_inf bound first when those would read much of M), a zone at a
    # bound is mis-specified exactly when w_i < -tol s_i
    from binlin.engine import driver
    from binlin.engine.kernel import ACTIVE, LOWER
    from binlin.scale import row_scales

    if bound_from is not None:  # the column-maximum bound at this small size too
        monkeypatch.setattr(driver, "SCALE_BOUND_FROM", bound_from)
    rng = np.random.default_rng(seed)
    n, tol = 200, 1e-9
    M = T.spd_matrix(n, rng)
    problem = binlin.LCP(M, rng.standard_normal(n))
    state = np.full(n, LOWER, dtype=np.int8)
    act = rng.choice(n, support, replace=False)
    state[act] = ACTIVE
    z = np.zeros(n)
    z[act] = rng.uniform(0.1, 1.0, support)
    s = row_scales(problem, z)
    inact = np.setdiff1d(np.arange(n), act)
    # violations from a tenth of the threshold to a million times it, on a
    # share of the zones at their bound; the others have w > 0
    w = np.abs(rng.standard_normal(n)) * s
    neg = inact[rng.random(inact.size) < negative]
    w[neg] = -(10.0 ** rng.uniform(-1.0, 6.0, neg.size)) * tol * s[neg]
    w[act] = 0.0
    expected = neg[w[neg] < -tol * s[neg]]
    # a first call reads the support's columns only (their maxima, kept by the
    # operator, where exact scales of the rows would read as much; then exact
    # scales for the rows those leave undecided): less
    # than the pass over M that ||M||_inf costs, which it leaves unpaid
    reads = ScaleReads()
    idx, _ = mis_specified(problem, state, z, w, tol, reads)
    np.testing.assert_array_equal(idx, expected)
    assert problem.operator.known_norm_inf() is None
    assert 0 < reads.entries <= 2 * n * support
    # once exact scales have read as much as that pass, the bound is bought
    # (and kept by the operator); the decisions do not change
    reads.entries = n * n
    idx, _ = mis_specified(problem, state, z, w, tol, reads)
    np.testing.assert_array_equal(idx, expected)
    assert problem.operator.known_norm_inf() is not None
    idx, _ = mis_specified(problem, state, z, w, tol)
    np.testing.assert_array_equal(idx, expected)


@pytest.mark.parametrize("free", [False, True])
def test_schur_puts_a_box_zone_at_an_exact_zero_inside_its_box(free):
    # z = (0, 0, -1, 0), every row a tie: zone 1, active with box [-1, 1],
    # came out of eq. 48 at 3e-16 (the stored inverse's rounding on its
    # row), which row 3 (q_3 = 0) read as a wrong sign, reversed forever
    M = np.array([[1, 0, 3, 0], [-2, 3, 0, -2], [0, 0, 3, 0], [0, -2, 0, 3]], dtype=float)
    q = np.array([3.0, 0.0, 3.0, 0.0])
    lower, upper = np.array([0.0, -1.0, -1.0, 0.0]), np.array([1.0, 1.0, 0.0, 2.0])
    p = binlin.LCP(M, q, free=[False, free, False, False], lower=lower, upper=upper)
    sol = binlin.solve(p, method="schur")
    assert sol.success, sol.summary()
    np.testing.assert_array_equal(sol.z, [0.0, 0.0, -1.0, 0.0])


#: block-triangular P-matrices with ties and box bounds through zero, found
#: among 3000 random ones of 4-12 zones, on which schur ended at
#: MAX_ITERATIONS: a zone whose exact value is its bound -0.0, or 0 inside
#: its box, came out of eq. 48 at 2e-16, which a row reading it with q_i = 0
#: took for a wrong sign
_SCHUR_TIES = {
    "bound -0.0 (n = 10)": (
        [
            [1, 0, 3, 0, 0, 2, 0, 0, 0, 0],
            [-2, 3, 0, 0, 0, -2, -2, 0, 0, 0],
            [0, 0, 3, 0, 0, 0, 0, 0, 0, 0],
            [0, 0, 1, 2, 0, 0, 2, 0, 0, 0],
            [0, 0, 0, 0, 3, -2, 0, 0, 0, 0],
            [0, 0, 0, 0, 0, 3, 0, 0, 0, 0],
            [0, -2, 0, 0, 0, 0, 3, 0, 0, 0],
            [0, 0, 0, 0, 0, 0, 0, 1, 0, 0],
            [-3, 0, 0, 0, 1, 0, 0, -3, 2, 0],
            [0, 0, 3, 0, 0, 0, 0, 0, -2, 2],
        ],
        [3, 0, 3, -1, 0, 0, 0, 0, -2, 0],
        [-0.0, -1, -1, -1, -0.0, -0.0, -0.0, -1, -1, -1],
        [1, 1, 0, 1, np.inf, 2, 2, 1, 0, 0],
    ),
    "interior zero (n = 12)": (
        [
            [2, 0, -3, 0, 0, 0, 0, 0, 0, -1, -2, 0],
            [0, 2, 0, 0, 0, 1, 1, 0, 0, 0, 0, 0],
            [0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0],
            [0, 0, 1, 3, 0, 0, -1, 0, 3, 0, 0, 0],
            [0, 0, 3, -1, 3, 0, -1, -1, 0, 0, 0, 0],
            [0, 1, 1, 0, 0, 3, 0, 0, 0, 3, -2, 0],
            [0, 0, 0, -1, 0, 0, 2, 0, 0, 0, 0, 0],
            [-1, 0, 0, 0, -1, 0, 0, 2, 0, 0, 1, 0],
            [0, 0, 1, 0, 0, 0, 0, 0, 2, 0, 0, 0],
            [0, 0, -3, 0, 0, 0, 0, 0, 3, 3, 3, 0],
            [0, 0, -2, 0, 0, 0, 0, 0, 0, 0, 2, 0],
            [0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 3],
        ],
        [1, 0, 0, 0, -3, -2, 0, 0, 0, 1, -2, 0],
        [-0.0, -0.0, -0.0, -1, -1, -0.0, -1, -1, -1, -1, -1, -0.0],
        [np.inf, 1, np.inf, 1, 0, np.inf, 1, 0, np.inf, 1, 1, 2],
    ),
}


@pytest.mark.parametrize("name", sorted(_SCHUR_TIES))
def test_schur_solves_block_triangular_box_problems_with_ties(name):
    M, q, lower, upper = (np.array(a, dtype=float) for a in _SCHUR_TIES[name])
    p = binlin.LCP(M, q, lower=lower, upper=upper)
    ref = binlin.solve(p, method="resolve")
    sol = binlin.solve(p, method="schur")
    assert ref.success and sol.success, sol.summary()
    np.testing.assert_allclose(sol.z, ref.z, rtol=0, atol=1e-14)  # a P-matrix: one solution


@pytest.mark.parametrize("method", ["resolve", "storage", "schur"])
def test_the_paper_kernels_refuse_a_size_whose_dense_arrays_would_not_fit(method):
    # n x n float arrays of 20 GB: numpy's MemoryError, or the machine's
    # swap, before; refused up front as Lemke's tableau is
    from binlin.engine.kernel import DENSE_KERNEL_MAX_N

    n = 50_000
    assert n > DENSE_KERNEL_MAX_N
    p = binlin.LCP(sp.identity(n, format="csc"), -np.ones(n))
    with pytest.raises(binlin.ParameterError, match=rf"^method: '{method}' keeps dense"):
        binlin.solve(p, method=method)
    assert binlin.solve(p).success  # the default touches only the active columns
