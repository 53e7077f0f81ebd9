"""Three-dimensional contact: Love's influence function, the block-Toeplitz
operator, and ``surface_contact`` against Hertz and independent solves."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import dblquad
from test_engine_threads import _blas_threads, _threads_seen_by, two_threads  # noqa: F401 (a fixture)

import binlin
from binlin.contact.block_toeplitz import BlockToeplitzOperator
from binlin.contact.love import boussinesq_point, love_rectangle
from binlin.contact.surface import SurfaceContact, deformation_bound, love_kernel, surface_contact


# -- Love (1929) against numerical integration of Boussinesq ----------------
def _boussinesq_integral(x: float, y: float, a: float, b: float) -> float:
    """``(1/pi) int int dxi deta / r`` over the rectangle, split at the field
    point so the 1/r singularity sits at a corner of each piece."""
    xs = sorted({-a, a, min(max(x, -a), a)})
    ys = sorted({-b, b, min(max(y, -b), b)})
    total = 0.0
    for x0, x1 in zip(xs[:-1], xs[1:], strict=True):
        for y0, y1 in zip(ys[:-1], ys[1:], strict=True):
            v, _ = dblquad(
                lambda eta, xi: boussinesq_point(np.hypot(x - xi, y - eta)),
                x0,
                x1,
                y0,
                y1,
                epsabs=1e-13,
                epsrel=1e-11,
            )
            total += v
    return total


@pytest.mark.parametrize(
    "x, y",
    [
        (0.0, 0.0),
        (0.3, -0.2),
        (1.0, 0.6),
        (1.0, 0.0),
        (-1.0, -0.6),
        (2.5, 1.0),
        (-3.0, -0.7),
        (0.2, 4.0),
        (10.0, 7.0),
    ],
)
def test_love_matches_integrated_boussinesq(x, y):
    a, b = 1.0, 0.6
    assert love_rectangle(x, y, a, b) == pytest.approx(_boussinesq_integral(x, y, a, b), rel=1e-9)


def test_love_scales_with_pressure_and_modulus_and_has_boussinesq_far_field():
    a, b, p, E = 0.5, 0.25, 3.0e6, 2.0e11
    u = love_rectangle(0.1, 0.05, a, b, E_star=E, p=p)
    assert u == pytest.approx(p / E * love_rectangle(0.1, 0.05, a, b), rel=1e-14)
    r = 200.0
    far = love_rectangle(r, 0.0, a, b, E_star=E, p=p)
    assert far == pytest.approx(float(boussinesq_point(r, E, p * 4 * a * b)), rel=1e-5)


@pytest.mark.parametrize("rho", [60.0, 99.0, 101.0, 300.0])
def test_love_beyond_the_near_field_matches_integrated_boussinesq(rho):
    # on either side of the switch to the multipole expansion (FAR_FIELD = 100)
    a, b = 1.0, 0.6
    x, y = 0.8 * rho, 0.6 * rho
    assert love_rectangle(x, y, a, b) == pytest.approx(_boussinesq_integral(x, y, a, b), rel=1e-9)


@pytest.mark.parametrize("r", [1e6, 1e8, 1e10, 1e150])
def test_love_far_away_is_the_point_load_of_the_whole_rectangle(r):
    # the corner terms of the closed form cancel to eps (r/a)^2 of their
    # value: at 1e10 half-widths it gave a negative displacement 1e4 times
    # the true one
    for x, y in [(r, r), (r, 0.0), (-r, -0.3 * r)]:
        u = love_rectangle(x, y, 1.0, 0.5)
        assert u == pytest.approx(float(boussinesq_point(np.hypot(x, y), P=2.0)), rel=1e-10)


def test_love_is_even_and_largest_at_the_centre():
    g = np.linspace(-3, 3, 25)
    U = love_rectangle(g[:, None], g[None, :], 0.7, 0.4)
    np.testing.assert_allclose(U, U[::-1, :], rtol=1e-14)
    np.testing.assert_allclose(U, U[:, ::-1], rtol=1e-14)
    assert U.argmax() == U.size // 2 and np.all(U > 0)


@pytest.mark.parametrize("a, b, name", [(0.0, 1.0, "a"), (1.0, -1.0, "b"), (np.nan, 1.0, "a")])
def test_love_rejects_bad_half_widths(a, b, name):
    with pytest.raises(binlin.ProblemError, match=f"{name}: must be positive and finite"):
        love_rectangle(0.0, 0.0, a, b)


# -- the lazy block-Toeplitz operator ---------------------------------------
@pytest.mark.parametrize("nx, ny", [(1, 1), (1, 6), (5, 3), (8, 8), (13, 7)])
def test_block_toeplitz_dottest_symmetry_and_dense(nx, ny):
    rng = np.random.default_rng(nx * 100 + ny)
    op = BlockToeplitzOperator(love_kernel(nx, ny, 0.1, 0.2))
    assert op.symmetric and op.shape == (nx * ny, nx * ny)
    assert binlin.dottest(op, rng=rng) < 1e-12
    W = op.to_dense()
    np.testing.assert_allclose(W, W.T, rtol=0, atol=1e-15 * np.abs(W).max())
    x = rng.standard_normal(op.n)
    np.testing.assert_allclose(
        op.matvec(x), W @ x, rtol=0, atol=1e-12 * np.abs(W).max() * np.abs(x).sum()
    )
    assert op.norm_inf() == pytest.approx(np.abs(W).sum(axis=1).max(), rel=1e-12)
    np.testing.assert_allclose(
        op.abs_matvec(x), np.abs(W) @ np.abs(x), rtol=1e-12, atol=1e-14 * np.abs(W).max()
    )
    np.testing.assert_array_equal(op.diagonal(), np.diag(W))
    # the reciprocal theorem: W is positive definite
    assert np.linalg.eigvalsh(W).min() > 0


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), nx=st.integers(2, 9), ny=st.integers(2, 9))
def test_restricted_operator_is_the_principal_submatrix(seed, nx, ny):
    rng = np.random.default_rng(seed)
    full = BlockToeplitzOperator(love_kernel(nx, ny, 1.0, 1.5))
    zones = rng.choice(full.n, size=rng.integers(1, full.n + 1), replace=False)
    sub = full.restrict(zones)
    W = full.to_dense()[np.ix_(zones, zones)]
    np.testing.assert_allclose(sub.to_dense(), W, rtol=0, atol=0)
    x = rng.standard_normal(sub.n)
    np.testing.assert_allclose(
        sub.matvec(x), W @ x, rtol=0, atol=1e-12 * np.abs(W).max() * np.abs(x).sum()
    )
    assert sub.norm_inf() == pytest.approx(np.abs(W).sum(axis=1).max(), rel=1e-12)
    assert binlin.dottest(sub, rng=rng) < 1e-12


@pytest.mark.parametrize("zones", ["grid", "rectangle", "scattered"])
@pytest.mark.parametrize("seed", range(6))
def test_block_toeplitz_row_extremes_are_the_dense_rows(seed, zones):
    # the scene's exclusion bound reads them instead of the N x N matrix;
    # kernels not symmetric and of any sign, grids of odd and even sides
    rng = np.random.default_rng(seed)
    nx, ny = rng.integers(1, 10, size=2)
    op = BlockToeplitzOperator(rng.standard_normal((2 * nx - 1, 2 * ny - 1)))
    if zones == "rectangle":  # a box of the grid, in any order
        (i0, i1), (j0, j1) = np.sort(rng.integers(0, nx, 2)), np.sort(rng.integers(0, ny, 2))
        box = (np.arange(i0, i1 + 1)[:, None] * ny + np.arange(j0, j1 + 1)[None, :]).ravel()
        op = op.restrict(rng.permutation(box))
    elif zones == "scattered":
        op = op.restrict(rng.choice(op.n, size=rng.integers(1, op.n + 1), replace=False))
    W = op.to_dense()
    rmax, rmin = op.row_extremes()
    np.testing.assert_array_equal(rmax, W.max(axis=1))
    np.testing.assert_array_equal(rmin, W.min(axis=1))


def test_abs_matvec_of_a_kernel_with_negative_entries():
    rng = np.random.default_rng(11)
    K = rng.standard_normal((7, 5))
    K = K + K[::-1, ::-1]  # even: symmetric operator
    op = BlockToeplitzOperator(K).restrict(rng.choice(12, size=8, replace=False))
    W, x = op.to_dense(), rng.standard_normal(op.n)
    np.testing.assert_allclose(op.abs_matvec(x), np.abs(W) @ np.abs(x), rtol=1e-12, atol=1e-13)
    assert op.norm_inf() == pytest.approx(np.abs(W).sum(axis=1).max(), rel=1e-12)


def test_block_toeplitz_rejects_bad_kernels_and_zones():
    with pytest.raises(binlin.ProblemError, match="odd"):
        BlockToeplitzOperator(np.ones((4, 3)))
    with pytest.raises(binlin.ProblemError, match="NaN"):
        BlockToeplitzOperator(np.full((3, 3), np.nan))
    with pytest.raises(binlin.ProblemError, match="zones"):
        BlockToeplitzOperator(np.ones((3, 3)), zones=[0, 0])
    with pytest.raises(binlin.ProblemError, match="symmetric: expected True or False"):
        BlockToeplitzOperator(np.ones((3, 3)), symmetric="no")  # "no" was read as True
    op = BlockToeplitzOperator(np.ones((3, 3)))
    with pytest.raises(binlin.ProblemError, match=r"x: expected one value per zone, shape \(4,\)"):
        op.scatter(np.ones(3))


# -- surface_contact ----------------------------------------------------------
def _sphere(
    n: int, a_over_L: float = 1 / 8, R: float = 0.01, E_star: float = 1e11, L: float = 1e-3
):
    """A sphere on a flat, centred on a zone: Hertz a = L a_over_L."""
    x = np.arange(n) * L / n - L / 2
    a = a_over_L * L
    P = 4 * E_star * a**3 / (3 * R)
    gap = (x[:, None] ** 2 + x[None, :] ** 2) / (2 * R)
    return x, gap, E_star, P, a, R


def _rough(seed: int, nx: int, ny: int):
    rng = np.random.default_rng(seed)
    x = np.arange(nx) * 1e-6
    y = np.arange(ny) * 2e-6
    gap = 1e-7 * rng.random((nx, ny)) + 2e-8 * ((x[:, None] - x.mean()) ** 2 / np.ptp(x) ** 2)
    return x, y, gap


def test_hertz_sphere_coarse_grid_within_the_observed_error():
    # errors observed at a/dx = 8 (validation/hertz_sphere.py): peak 1.1e-3, approach 2.7e-4
    x, gap, E, P, a, R = _sphere(64)
    res = surface_contact(x, x, gap, E, P)
    assert res.success and res.solution.success and res.verification["ok"]
    assert isinstance(res, SurfaceContact) and res.pressure.shape == gap.shape
    p0 = 3 * P / (2 * np.pi * a**2)
    assert abs(res.pressure.max() / p0 - 1) < 2e-3
    assert abs(res.approach / (a * a / R) - 1) < 1e-3
    assert res.total_force == pytest.approx(P, rel=1e-12)
    # the contact radius from the zone count is resolved to within one zone
    assert abs(np.sqrt(res.contact_area / np.pi) - a) < x[1] - x[0]
    # no penetration anywhere, zero gap in contact, no pressure outside
    assert res.gap.min() >= 0 and np.all(res.gap[res.in_contact] == 0)
    np.testing.assert_array_equal(res.initial_gap, gap)
    assert res.force.sum() == pytest.approx(P, rel=1e-12) and res.energy_fell
    assert np.all(res.pressure[~res.in_contact] == 0) and np.all(res.pressure >= 0)
    # the bound is rigorous: every zone in contact was modelled, D - g_min <= delta_b
    assert np.all(res.modelled[res.in_contact]) and res.modelled.sum() < gap.size
    assert res.approach - gap.min() <= res.deformation_bound
    # stored energy: 1/2 f'u equals 1/2 (F D - f'g) on the contact
    alt = 0.5 * (P * res.approach - (res.pressure * gap).sum() * (x[1] - x[0]) ** 2)
    assert res.stored_energy == pytest.approx(alt, rel=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lazy_fft_answer_equals_the_dense_engine_answer(seed):
    x, y, gap = _rough(seed, 12, 10)
    fast = surface_contact(x, y, gap, 2e11, 1e-3)
    dense = surface_contact(x, y, gap, 2e11, 1e-3, method="engine", dense=True)
    assert fast.success and dense.success
    assert dense.solution.method != "surface-fft"
    np.testing.assert_array_equal(fast.in_contact, dense.in_contact)
    np.testing.assert_allclose(
        fast.pressure, dense.pressure, rtol=0, atol=1e-9 * fast.pressure.max()
    )
    assert fast.approach == pytest.approx(dense.approach, rel=1e-12, abs=1e-12 * np.ptp(gap))


@pytest.mark.parametrize("seed", [3, 4])
def test_leaving_zones_out_does_not_change_the_answer(seed):
    """Independent check of the exclusion bound: the full dense MLCP of
    eq. 9 over every zone, solved by the engine, gives the same contact."""
    x, y, gap = _rough(seed, 9, 8)
    E, F = 2e11, 5e-4
    res = surface_contact(x, y, gap, E, F)
    dA = (x[1] - x[0]) * (y[1] - y[0])
    W = BlockToeplitzOperator(love_kernel(9, 8, x[1] - x[0], y[1] - y[0], E)).to_dense()
    n = W.shape[0]
    Lg = np.ptp(gap)  # scale so that forces and distances are of similar size
    M = np.block([[W * (F / dA) / Lg, np.ones((n, 1))], [np.ones((1, n)), np.zeros((1, 1))]])
    q = np.append((gap.ravel() - gap.min()) / Lg, -1.0)
    sol = binlin.solve(binlin.LCP(M, q, free=[n]))
    assert sol.success and res.success
    np.testing.assert_array_equal(res.in_contact.ravel(), sol.active[:n])
    np.testing.assert_allclose(
        res.pressure.ravel(), sol.z[:n] * F / dA, rtol=0, atol=1e-8 * res.pressure.max()
    )


def test_prescribed_approach_is_the_inverse_of_load_control():
    x, y, gap = _rough(5, 16, 16)
    E = 2e11
    by_load = surface_contact(x, y, gap, E, 2e-3)
    by_disp = surface_contact(x, y, gap, E, approach=by_load.approach)
    assert by_load.success and by_disp.success
    assert by_disp.solution.problem.free.sum() == 0
    np.testing.assert_array_equal(by_load.in_contact, by_disp.in_contact)
    assert by_disp.total_force == pytest.approx(2e-3, rel=1e-9)
    np.testing.assert_allclose(
        by_disp.pressure, by_load.pressure, rtol=0, atol=1e-8 * by_load.pressure.max()
    )


def test_warm_start_from_a_previous_result():
    x, gap, E, P, a, R = _sphere(48)
    first = surface_contact(x, x, gap, E, P)
    again = surface_contact(x, x, gap, E, 1.05 * P, init=first)
    cold = surface_contact(x, x, gap, E, 1.05 * P)
    assert again.success and cold.success
    np.testing.assert_array_equal(again.in_contact, cold.in_contact)
    np.testing.assert_allclose(
        again.pressure, cold.pressure, rtol=0, atol=1e-9 * cold.pressure.max()
    )
    x2 = x[:-4]
    with pytest.raises(binlin.ProblemError, match=r"init: the previous SurfaceContact's grid"):
        surface_contact(x2, x2, gap[:-4, :-4], E, P, init=first)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), load=st.floats(1e-5, 1e-2))
def test_random_surfaces_are_verified_and_the_bound_holds(seed, load):
    x, y, gap = _rough(seed, 10, 12)
    res = surface_contact(x, y, gap, 1e11, load)
    assert res.success
    assert res.approach - gap.min() <= res.deformation_bound * (1 + 1e-12)
    assert np.all(res.modelled[res.in_contact])
    # the energy of the trace (eq. 26, scaled F x D) falls at every iteration
    e = res.solution.energy_history
    assert np.all(np.diff(e) <= 1e-12 * np.abs(e).max())


def test_deformation_bound_is_attained_near_hertz():
    x, gap, E, P, a, R = _sphere(64)
    dA = (x[1] - x[0]) ** 2
    db, m = deformation_bound(gap, love_kernel(64, 64, x[1] - x[0], x[1] - x[0], E) / dA, P)
    assert a * a / R < db < 1.15 * a * a / R  # theory: about 1.07 D
    assert 1 < m < gap.size


# -- bad input ------------------------------------------------------------------
@pytest.mark.parametrize(
    "change, match",
    [
        (dict(x=np.array([0.0, 1.0, 2.5, 3.0])), "uniform"),
        (dict(y=np.array([0.0, -1.0, -2.0])), "increasing"),
        (dict(x=np.array([0.0])), "at least two"),
        (dict(E_star=-1.0), "E_star"),
        (dict(E_star=0.0), "E_star"),
        (dict(load=0.0), "load"),
        (dict(load=-2.0), "load"),
        (dict(load=np.nan), "load"),
        (dict(gap=np.full((4, 3), np.nan)), "NaN"),
        (dict(gap=np.zeros((3, 4))), "shape"),
        (dict(approach=1.0), "exactly one"),
        (dict(init=np.ones((2, 2), dtype=bool)), "init"),
    ],
)
def test_bad_input_raises_problem_error(change, match):
    args = dict(x=np.arange(4.0), y=np.arange(3.0), gap=np.zeros((4, 3)), E_star=1.0, load=1.0)
    args.update(change)
    with pytest.raises(binlin.ProblemError, match=match):
        surface_contact(**args)


@pytest.mark.parametrize("change", [dict(method="cg"), dict(tol=0.0), dict(tol=2.0)])
def test_bad_parameters_raise_parameter_error(change):
    with pytest.raises(binlin.ParameterError):
        surface_contact(np.arange(4.0), np.arange(3.0), np.zeros((4, 3)), 1.0, 1.0, **change)


def test_engine_takes_over_when_the_block_reversals_stall(monkeypatch):
    """With no stall allowed, the first mis-specified iterate hands over to
    binlin.solve, warm-started from it; the answer is the same."""
    import binlin.contact.surface as surface

    x, y, gap = _rough(7, 14, 12)
    ref = surface_contact(x, y, gap, 2e11, 3e-3)
    monkeypatch.setattr(surface, "_MAX_STALL", 0)
    res = surface_contact(x, y, gap, 2e11, 3e-3, init=np.zeros(gap.shape, dtype=bool))
    assert ref.success and res.success
    assert res.solution.method != "surface-fft"
    np.testing.assert_array_equal(res.in_contact, ref.in_contact)
    np.testing.assert_allclose(res.pressure, ref.pressure, rtol=0, atol=1e-9 * ref.pressure.max())


def test_approach_must_be_a_number():
    with pytest.raises(binlin.ProblemError, match="approach"):
        surface_contact(np.arange(4.0), np.arange(3.0), np.zeros((4, 3)), 1.0, approach="deep")
    with pytest.raises(binlin.ProblemError, match="finite"):
        surface_contact(np.arange(4.0), np.arange(3.0), np.zeros((4, 3)), 1.0, approach=np.inf)


@pytest.mark.parametrize("case", ["sphere", "rough"])
def test_conjugate_gradient_and_factorised_iterates_agree(monkeypatch, case):
    """Large active sets are solved by CG, small ones by the Cholesky factor:
    forcing either path gives the same verified answer."""
    import binlin.contact.surface as surface

    if case == "sphere":
        x, gap, E, F, _, _ = _sphere(40)
        y = x
    else:
        x, y, gap = _rough(8, 24, 20)
        E, F = 2e11, 1e-2
    answers = []
    for ratio in (0.0, np.inf):
        monkeypatch.setattr(surface, "_DIRECT_RATIO", ratio)
        res = surface_contact(x, y, gap, E, F)
        assert res.success and res.solution.method == "surface-fft"
        answers.append(res)
    cg, direct = answers
    np.testing.assert_array_equal(cg.in_contact, direct.in_contact)
    np.testing.assert_allclose(
        cg.pressure, direct.pressure, rtol=0, atol=1e-9 * direct.pressure.max()
    )


@pytest.mark.parametrize("method", ["fft", "engine"])
def test_approach_that_closes_no_zone_of_the_coarse_grid(method):
    """Under approach control the coarse estimate can have no zone in contact
    (every zone of the grid coarsened by two has a gap larger than the
    approach, here 2.3e-7 m against 1.5e-7 m): its iteration must take the
    empty set (no force), not fail on it (a ValueError before)."""
    x, y = np.linspace(-1.5e-3, 1.5e-3, 36), np.linspace(-1e-3, 1e-3, 39)
    X, Y = np.meshgrid(x, y, indexing="ij")
    gap = (X**2 + Y**2) / 0.02
    res = surface_contact(x, y, gap, 1e11, approach=1.5e-7, method=method)
    assert res.success
    assert res.in_contact.sum() == int(((gap - 1.5e-7) < 0).sum()) == 2


@pytest.mark.parametrize("method", ["fft", "engine"])
@pytest.mark.parametrize("below", [1e-6, 0.0])
def test_an_approach_that_closes_no_zone_gives_no_contact(method, below):
    """As for the line contact: an approach short of the least gap (or equal
    to it) is an answer, no force anywhere, certified on the zone of least
    gap (it raised a ProblemError before)."""
    x, y = np.linspace(-1e-3, 1e-3, 16), np.linspace(-1e-3, 1e-3, 12)
    X, Y = np.meshgrid(x, y, indexing="ij")
    gap = (X**2 + Y**2) / 0.02 + 1e-6
    res = surface_contact(x, y, gap, 1e11, approach=float(gap.min()) - below, method=method)
    assert res.success and res.verification["ok"]
    assert res.total_force == 0.0 and res.pressure.max() == 0.0
    if below:  # (at the least gap exactly, that zone is touching: either branch holds)
        assert not res.in_contact.any()
        np.testing.assert_allclose(res.gap, gap - res.approach, rtol=1e-12)
    assert res.gap.min() >= 0.0


def _paraboloid_grid():
    x = np.linspace(-1e-3, 1e-3, 16)
    y = np.linspace(-1e-3, 1e-3, 12)
    X, Y = np.meshgrid(x, y, indexing="ij")
    return x, y, (X**2 + Y**2) / 0.02


@pytest.mark.parametrize("load", [1e-300, 1e300])
def test_a_load_whose_scales_leave_the_float_range_is_named(load):
    x, y, gap = _paraboloid_grid()
    # once a ZeroDivisionError: the pressure times the length scale underflowed
    with pytest.raises(binlin.ParameterError, match="load: .* is out of the range"):
        surface_contact(x, y, gap, 1e11, load)


@pytest.mark.parametrize("max_iter", ["x", -1, True, 2.5])
def test_max_iter_is_checked(max_iter):
    x, y, gap = _paraboloid_grid()
    with pytest.raises(binlin.ParameterError, match="max_iter: must be a non-negative integer"):
        surface_contact(x, y, gap, 1e11, 1.0, max_iter=max_iter)


# -- the lower-level helpers' own checks ----------------------------------------
@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: love_rectangle("a", 0.0, 1.0, 1.0), "x: cannot be read as an array of floats"),
        (lambda: love_rectangle(np.nan, 0.0, 1.0, 1.0), "x: contains NaN or infinite"),
        (lambda: love_rectangle(0.0, 0.0, "one", 1.0), "a: must be a positive number"),
        (lambda: love_rectangle(np.ones(3), np.ones(2), 1.0, 1.0), r"x, y: shapes \(3,\) and"),
        (lambda: love_rectangle(0.0, 0.0, 1.0, 1.0, E_star=-1.0), "E_star: must be positive"),
        (lambda: love_rectangle(0.0, 0.0, 1.0, 1.0, p=np.inf), "p: must be finite"),
        (lambda: boussinesq_point(1.0, E_star=-1.0), "E_star: must be positive"),
        (lambda: boussinesq_point(-1.0), "r: distances from the load must be non-negative"),
        (lambda: boussinesq_point("r"), "r: cannot be read"),
        (lambda: love_kernel(0, 3, 1.0, 1.0), "nx: the number of cells must be a positive"),
        (lambda: love_kernel(1.5, 3, 1.0, 1.0), "nx: the number of cells must be a positive"),
        (lambda: love_kernel(3, True, 1.0, 1.0), "ny: the number of cells must be a positive"),
        (lambda: love_kernel(3, 3, 0.0, 1.0), "dx: must be positive"),
        (lambda: love_kernel(3, 3, 1.0, 1.0, E_star=0.0), "E_star: must be positive"),
        (lambda: deformation_bound(np.array([]), np.ones(1), 1.0), "gap: needs at least one"),
        (lambda: deformation_bound([0.0, np.nan], np.ones(3), 1.0), "gap: contains NaN"),
        (lambda: deformation_bound([0.0, 1.0], np.ones(1), 1.0), "kernel: has 1 entries for 2"),
        (lambda: deformation_bound([0.0, 1.0], np.ones(3), 0.0), "force: must be positive"),
        (lambda: BlockToeplitzOperator([["a"]]), "kernel: cannot be read as an array of floats"),
        (lambda: BlockToeplitzOperator(np.ones((3, 3)), zones=[0.5]), "zones: must be a list of"),
        (lambda: BlockToeplitzOperator(np.ones((3, 3)), zones=[]), "zones: need distinct"),
        (
            lambda: BlockToeplitzOperator(np.ones((3, 3))).convolve_grid(np.ones((5, 5))),
            r"field: expected the grid's shape \(2, 2\), got \(5, 5\)",
        ),
    ],
)
def test_lower_level_helpers_name_the_bad_argument(call, match):
    with pytest.raises(binlin.ProblemError, match=match):
        call()


def test_lower_level_helpers_read_numbers_given_as_strings():
    # as the scenes do (a load of "1e5"): read as a number, used as one
    assert love_rectangle(0.0, 0.0, "1", 1.0) == love_rectangle(0.0, 0.0, 1.0, 1.0)
    assert boussinesq_point("2", E_star="1e11") == boussinesq_point(2.0, E_star=1e11)
    assert deformation_bound([0.0, 1.0], [1.0, 0.5, 0.2], "2") == deformation_bound(
        [0.0, 1.0], [1.0, 0.5, 0.2], 2.0
    )
    op = BlockToeplitzOperator(np.ones((3, 3)), zones=np.array([True, False, True, True]))
    np.testing.assert_array_equal(op.zones, [0, 2, 3])
    res = surface_contact(*_rough(3, 8, 8), "2e11", "3e-3")
    assert res.success and res.E_star == 2e11 and res.load == 3e-3


# -- BLAS threads: binlin's policy (binlin.engine.threads) ----------------------
def test_surface_factorises_on_one_blas_thread(two_threads, monkeypatch):  # noqa: F811 (the fixture)
    import binlin.contact.surface as surface

    seen = _threads_seen_by(monkeypatch, surface, "_POTRF", "_TRSM")
    x, y, gap = _rough(5, 24, 24)
    assert surface_contact(x, y, gap, 2e11, 3e-3).success
    assert seen and all(set(s) == {1} for s in seen)
    assert _blas_threads() == two_threads  # restored


def test_surface_gives_a_large_factorisation_the_threads_back(two_threads, monkeypatch):  # noqa: F811
    import binlin.contact.surface as surface
    from binlin.engine import threads

    monkeypatch.setattr(threads, "PARALLEL_FROM", 0.0)  # every call counts as large
    seen = _threads_seen_by(monkeypatch, surface, "_POTRF", "_TRSM")
    x, y, gap = _rough(5, 24, 24)
    assert surface_contact(x, y, gap, 2e11, 3e-3).success
    assert seen and all(s == two_threads for s in seen)


# -- the fall of the stored energy -----------------------------------------------
def test_surface_energy_fell_is_none_where_section_5_does_not_apply(monkeypatch):
    import binlin.contact.surface as surface

    x, y, gap = _rough(7, 14, 12)
    # the kernel-level reversals: U falls
    assert surface_contact(x, y, gap, 2e11, 3e-3).energy_fell is True
    # a prescribed approach has no energy row
    assert surface_contact(x, y, gap, 2e11, approach=float(gap.min()) + 1e-8).energy_fell is None
    # the engine's Lemke pivots (forced by a stall at once) are not reversals
    monkeypatch.setattr(surface, "_MAX_STALL", 0)
    from binlin.engine import driver

    real_solve = driver.solve
    monkeypatch.setattr(driver, "solve", lambda p, **kw: real_solve(p, **{**kw, "method": "lemke"}))
    res = surface_contact(x, y, gap, 2e11, 3e-3, init=np.zeros(gap.shape, dtype=bool))
    assert res.success and res.solution.method.startswith("lemke")
    assert res.energy_fell is None


@pytest.mark.parametrize("method", ["fft", "engine", "auto", "factor"])
@pytest.mark.parametrize("start", ["estimate", "one zone"])
@pytest.mark.parametrize("max_iter", [None, 0, 1, 3])
def test_a_given_max_iter_bounds_every_stage(monkeypatch, method, start, max_iter):
    # the coarse grids' estimate, the kernel-level iteration and binlin.solve
    # (from the start, or as the fallback of a stalled iteration) each get it
    import binlin.contact.surface as surface
    from binlin.engine import driver

    x, gap, E_star, P, _, _ = _sphere(64)
    calls = []
    real_iterate, real_solve = surface._iterate, driver.solve

    def iterate(level, active, score, tol, limit, *args):
        calls.append(("coarse" if level.nx < 64 else "fine", limit))
        return real_iterate(level, active, score, tol, limit, *args)

    def solve(problem, **kw):
        calls.append(("engine", kw["max_iter"]))
        return real_solve(problem, **kw)

    monkeypatch.setattr(surface, "_iterate", iterate)
    monkeypatch.setattr(driver, "solve", solve)
    init = None
    if start == "one zone":
        init = np.zeros(gap.shape, bool)
        init[32, 32] = True  # far from the answer's 120 zones: the fft stage stalls
    res = surface_contact(x, x, gap, E_star, P, method=method, init=init, max_iter=max_iter)
    expected = {
        "coarse": 50 if max_iter is None else max_iter,
        "fine": 200 if max_iter is None else max_iter,
        "engine": max_iter,
    }
    assert calls and all(limit == expected[stage] for stage, limit in calls), calls
    if method != "fft":
        assert [stage for stage, _ in calls].count("engine") == 1
    if max_iter is not None:
        assert res.solution.iterations <= max_iter
    if max_iter is None or max_iter == 3:
        assert res.success  # unbounded, or enough from the coarse estimate
    if max_iter == 0 and start == "one zone":
        assert not res.success and res.solution.status is binlin.Status.MAX_ITERATIONS


@pytest.mark.parametrize("method", ["fft", "engine"])
@pytest.mark.parametrize("control", ["load", "approach"])
def test_an_unverified_surface_result_reports_no_state(method, control):
    x, gap, E_star, P, _, _ = _sphere(32)
    ref = surface_contact(x, x, gap, E_star, P)
    given = {"load": P} if control == "load" else {"approach": ref.approach}
    start = np.zeros(gap.shape, bool)
    start[16, 16] = True
    r = surface_contact(x, x, gap, E_star, **given, method=method, init=start, max_iter=0)
    assert not r.success and not r.solution.success
    for name in ("pressure", "gap", "displacement", "force"):
        assert np.isnan(getattr(r, name)).all(), name
    for name in ("total_force", "contact_area", "stored_energy"):
        assert np.isnan(getattr(r, name)), name
    if control == "load":
        assert np.isnan(r.approach) and r.load == P
    else:
        assert r.approach == ref.approach and np.isnan(r.load)  # the force it needs: unknown
    assert r.n_contact == 0 and not r.reaches_grid_edge
    assert np.isfinite(r.solution.z).all() and not r.verification["ok"]
    text = r.summary()
    assert "NOT verified" in text and "no contact state reported" in text
    assert "contact area" not in text
    # the last iterate warm-starts a solve that reaches the answer
    again = surface_contact(x, x, gap, E_star, **given, method=method, init=r)
    assert again.success
    np.testing.assert_array_equal(again.in_contact, ref.in_contact)
    np.testing.assert_allclose(again.pressure, ref.pressure, rtol=0, atol=1e-8 * ref.pressure.max())


@pytest.mark.parametrize(
    ("load", "on_first_row", "edge"),
    [
        (20.0, False, False),  # a Hertz disc well inside the grid
        (1e4, False, True),  # every zone
        (20.0, True, True),  # a sphere centred on the first row: its disc is cut
    ],
)
def test_a_surface_contact_that_reaches_the_edge_of_the_grid_is_flagged(load, on_first_row, edge):
    x = np.linspace(-0.5e-3, 0.5e-3, 32)
    x0 = x[0] if on_first_row else 0.0
    gap = ((x[:, None] - x0) ** 2 + x[None, :] ** 2) / (2 * 0.01)
    r = surface_contact(x, x, gap, 1.15e11, load)
    assert r.success and r.reaches_grid_edge is edge
    if on_first_row:
        assert r.in_contact[0].any() and not r.in_contact[-1].any()
    else:
        assert r.in_contact.all() == edge
    assert ("the grid may be too small for the load" in r.summary()) is edge


@pytest.mark.parametrize("load", [True, False])
def test_a_factorised_iterate_is_refined_on_its_zones_and_checked_on_the_grid(monkeypatch, load):
    # the refinement reads the residual on the active zones only (FFTs of
    # their bounding box); the gap on every zone, which the iteration checks,
    # is one product over the grid of the refined iterate
    from binlin.contact import surface

    n = 48
    t = np.linspace(-1.0, 1.0, n)
    q = (t[:, None] ** 2 + t[None, :] ** 2) - 0.05
    level = surface._Level(q, 2.0 / n, 2.0 / n, 2.0 / n, 0.1 if load else None, q < 0.5)
    A = np.flatnonzero((q < 0.0).ravel())
    factor = surface._ActiveFactor(level, np.arange(q.size))
    assert factor.update(A)
    grid_products, real = [], BlockToeplitzOperator.convolve_grid

    def counted(self, field):
        if field.shape == q.shape:
            grid_products.append(1)
        return real(self, field)

    monkeypatch.setattr(BlockToeplitzOperator, "convolve_grid", counted)
    p, u, D = surface._direct_solve(level, factor, level.s)
    monkeypatch.setattr(BlockToeplitzOperator, "convolve_grid", real)
    assert len(grid_products) == 1
    np.testing.assert_array_equal(u, level.op.convolve_grid(p.reshape(q.shape)).ravel())
    off = np.ones(q.size, dtype=bool)
    off[A] = False
    assert not p[off].any()
    # refined to double precision on the zones, and the load carried
    residual = q.ravel()[A] + u[A] - D
    assert np.abs(residual).max() <= 1e-11 * max(np.abs(q.ravel()[A]).max(), 1.0)
    if load:
        assert p.sum() == pytest.approx(0.1, rel=1e-11)
    else:
        assert D == 0.0
