"""Influence functions against independent numerical integration, and the
lazy Toeplitz operator against its dense matrix."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from binlin import ProblemError, dottest
from binlin.contact import (
    RestrictedToeplitzOperator,
    ToeplitzOperator,
    beam_matrix,
    combined_modulus,
    flamant_kernel,
    flamant_line_force,
    johnson_datum,
    johnson_strip,
    simply_supported_beam,
    strip_kernel,
)
from binlin.contact.beam import flattening_compliance, second_moment

E_STAR = 2.0e9


def _strip_by_quadrature(x: float, a: float, R: float) -> float:
    """Integral of Flamant's line force over the strip, unit pressure."""
    f = lambda s: float(flamant_line_force(x - s, E_STAR, R))  # noqa: E731
    # split at the logarithmic singularity so that it sits at an end point
    cuts = [-a, *([x] if -a < x < a else []), a]
    return sum(
        quad(f, lo, hi, limit=200, epsabs=0, epsrel=1e-12)[0]
        for lo, hi in zip(cuts[:-1], cuts[1:], strict=True)
    )


@pytest.mark.parametrize("x_over_a", [0.0, 0.3, 0.999, 1.0, 1.5, 4.0, 37.0])
@pytest.mark.parametrize("R_over_a", [10.0, 500.0])
def test_johnson_strip_is_the_integral_of_flamant(x_over_a, R_over_a):
    a = 1.5e-3
    x, R = x_over_a * a, R_over_a * a
    expected = _strip_by_quadrature(x, a, R)
    got = float(johnson_strip(x, a, E_STAR, p=1.0, ref_radius=R))
    assert got == pytest.approx(expected, rel=1e-9, abs=1e-18)


def test_johnson_strip_eq49_literal_and_datum_shift():
    a, p = 2e-3, 3e6
    x = np.linspace(-5 * a, 5 * a, 40)  # avoids x = +-a, where eq. 49 reads 0 ln 0
    bracket = (x + a) * np.log(((x + a) / a) ** 2) - (x - a) * np.log(((x - a) / a) ** 2)
    literal = -p / (np.pi * E_STAR) * bracket
    got = johnson_strip(x, a, E_STAR, p=p)
    np.testing.assert_allclose(got, literal, rtol=1e-12, atol=1e-20)
    shifted = johnson_strip(x, a, E_STAR, p=p, k=1.25e-4)
    np.testing.assert_allclose(shifted - got, 1.25e-4, rtol=1e-12)
    assert johnson_datum(a, 100 * a, p, E_STAR) == pytest.approx(
        float(johnson_strip(0.0, a, E_STAR, p=p, ref_radius=100 * a)), rel=1e-12
    )


def test_strip_kernel_matches_the_strip_per_unit_zone_force():
    n, dx, R = 17, 1e-3, 0.5
    c = strip_kernel(n, dx, E_STAR, ref_radius=R)
    expected = [_strip_by_quadrature(k * dx, dx / 2, R) / dx for k in range(n)]
    np.testing.assert_allclose(c, expected, rtol=1e-9)
    assert np.all(np.diff(c) < 0), "the half-plane kernel decays monotonically from the diagonal"


def test_flamant_kernel_diagonal_is_the_zone_mean():
    n, dx, R = 9, 2e-3, 0.3
    c = flamant_kernel(n, dx, E_STAR, ref_radius=R)
    mean = (
        2 * quad(lambda s: float(flamant_line_force(s, E_STAR, R)), 0.0, dx / 2, epsabs=0)[0] / dx
    )
    assert c[0] == pytest.approx(mean, rel=1e-9)
    np.testing.assert_allclose(
        c[1:], 2 / (np.pi * E_STAR) * np.log(R / (np.arange(1, n) * dx)), rtol=1e-12
    )


@pytest.mark.parametrize("kernel", [strip_kernel, flamant_kernel])
def test_half_plane_W_is_symmetric_positive_definite_with_default_datum(kernel):
    W = ToeplitzOperator(kernel(120, 1e-3, E_STAR)).to_dense()
    np.testing.assert_array_equal(W, W.T)  # reciprocal theorem
    assert np.linalg.eigvalsh(W).min() > 0
    assert W.min() > 0  # default datum: every entry positive


def _beam_by_virtual_work(x, s, L, EI, kGA=None):
    """Unit-load method: delta = int M_s M_x / EI + int V_s V_x / kGA."""

    def moment(xi, at):
        return (L - at) / L * xi if xi <= at else at * (L - xi) / L

    def shear(xi, at):
        return (L - at) / L if xi < at else -at / L

    pts = sorted({x, s})
    bend = quad(lambda xi: moment(xi, s) * moment(xi, x), 0, L, points=pts, epsabs=0)[0] / EI
    if kGA is None:
        return bend
    return bend + quad(lambda xi: shear(xi, s) * shear(xi, x), 0, L, points=pts, epsabs=0)[0] / kGA


@pytest.mark.parametrize("kGA", [None, 3e8])
@pytest.mark.parametrize("x,s", [(0.2, 0.7), (0.7, 0.2), (0.5, 0.5), (0.05, 1.9), (1.0, 1.0)])
def test_beam_matches_virtual_work_and_is_reciprocal(x, s, kGA):
    L, EI = 2.0, 5e6
    expected = _beam_by_virtual_work(x, s, L, EI, kGA)
    assert float(simply_supported_beam(x, s, L, EI, kGA)) == pytest.approx(expected, rel=1e-9)
    assert float(simply_supported_beam(s, x, L, EI, kGA)) == pytest.approx(expected, rel=1e-12)


def test_beam_columns_do_not_decay_from_the_diagonal():
    pos = np.linspace(0.05, 1.95, 39)
    W = beam_matrix(pos, 2.0, 5e6)
    np.testing.assert_allclose(W, W.T, rtol=1e-14)
    col = W[:, 2]  # a load near the left support
    assert np.argmax(col) != 2, "the centre deflects more than the loaded point"
    assert np.linalg.eigvalsh(W).min() > 0


def test_combined_modulus():
    assert combined_modulus(200e9, 0.3, 200e9, 0.3) == pytest.approx(1 / (2 * 0.91 / 200e9))
    assert combined_modulus(70e9, 0.33) == pytest.approx(70e9 / (1 - 0.33**2))
    with pytest.raises(ProblemError):
        combined_modulus(-1.0, 0.3)
    with pytest.raises(ProblemError):
        combined_modulus(1e9, 0.7)
    with pytest.raises(ProblemError):
        combined_modulus(np.inf, 0.3, np.inf, 0.3)


# -- the Toeplitz operator --------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 700), seed=st.integers(0, 2**32 - 1), density=st.floats(0.001, 1.0))
def test_toeplitz_matches_dense(n, seed, density):
    rng = np.random.default_rng(seed)
    c = rng.standard_normal(n)
    op = ToeplitzOperator(c)
    dense = op.to_dense()
    idx = np.arange(n)
    np.testing.assert_array_equal(dense, c[np.abs(idx[:, None] - idx[None, :])])
    x = rng.standard_normal(n) * (rng.random(n) < density)
    scale = np.abs(c).sum() * max(np.abs(x).max(), 1.0)
    np.testing.assert_allclose(op.matvec(x), dense @ x, atol=1e-12 * scale)
    assert op.norm_inf() == pytest.approx(np.abs(dense).sum(axis=1).max(), rel=1e-12)
    rmax, rmin = op.row_extremes()
    np.testing.assert_array_equal(rmax, dense.max(axis=1))
    np.testing.assert_array_equal(rmin, dense.min(axis=1))
    np.testing.assert_array_equal(op.diagonal(), np.diag(dense))
    assert dottest(op, rng) < 1e-12


@pytest.mark.parametrize("seed", range(4))
def test_restricted_toeplitz_matches_dense_submatrix(seed):
    rng = np.random.default_rng(seed)
    n = 900
    c = rng.standard_normal(n)
    op = ToeplitzOperator(c)
    K = np.sort(rng.choice(n, size=400, replace=False))
    sub = op.restrict(K)
    assert isinstance(sub, RestrictedToeplitzOperator)
    dense = op.to_dense()[np.ix_(K, K)]
    x = rng.standard_normal(K.size)
    np.testing.assert_allclose(
        sub.matvec(x), dense @ x, atol=1e-11 * np.abs(c).sum() * np.abs(x).max()
    )
    np.testing.assert_array_equal(
        sub.block([0, 5, 9], [3, 399]), dense[np.ix_([0, 5, 9], [3, 399])]
    )
    assert sub.norm_inf() == pytest.approx(np.abs(dense).sum(axis=1).max(), rel=1e-10)
    rmax, rmin = sub.row_extremes()  # sliding extremes of the kernel, no n x n array
    np.testing.assert_array_equal(rmax, dense.max(axis=1))
    np.testing.assert_array_equal(rmin, dense.min(axis=1))
    contiguous = op.restrict(np.arange(100, 300))
    assert isinstance(contiguous, ToeplitzOperator) and contiguous.n == 200


def test_toeplitz_bad_kernel():
    with pytest.raises(ProblemError):
        ToeplitzOperator([])
    with pytest.raises(ProblemError):
        ToeplitzOperator([1.0, np.nan])


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: flamant_line_force([0.1, np.nan], 1e9, 1.0), "x: contains NaN"),
        (lambda: flamant_line_force([0.1], 1e9, 1.0, P="big"), "P: must be a number"),
        (lambda: simply_supported_beam(np.nan, 0.5, 1.0, 1.0), "x: contains NaN"),
        (lambda: simply_supported_beam(0.5, "mid", 1.0, 1.0), "s: cannot be read"),
        (lambda: beam_matrix([0.1, 0.2j], 1.0, 1.0), "positions: has complex entries"),
        (lambda: beam_matrix([0.1, 0.2], 1.0, 1.0, offset=np.inf), "offset: must be finite"),
        (lambda: johnson_datum(1.0, 0.0, 1.0, 1.0), "ref_radius: must be positive"),
        (lambda: johnson_datum(1.0, 1.0, None, 1.0), "p: must be a number"),
        (lambda: combined_modulus(1e9, "0.3"), None),  # a numeric string is a number
        (lambda: combined_modulus(1e9, [0.3, 0.2]), "nu1: must be a number"),
        (lambda: second_moment(-0.1), "diameter: must be positive"),
        (lambda: flattening_compliance(0.1, None, 1e9, 1e3), "R2: must be a positive number"),
    ],
)
def test_influence_functions_check_their_arguments(call, match):
    if match is None:
        assert np.isfinite(call())
        return
    with pytest.raises(ProblemError, match=match):
        call()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"p": np.nan}, "p: must be finite"),
        ({"p": "p"}, "p: must be a number"),
        ({"k": np.nan}, "k: must be finite"),
        ({"k": "k"}, "k: must be a number"),
        ({"k": True}, "k: must be a number, got the boolean"),
    ],
)
def test_johnson_strip_checks_its_pressure_and_datum(kwargs, match):
    with pytest.raises(ProblemError, match=match):
        johnson_strip(np.linspace(-1e-3, 1e-3, 5), 1e-4, E_STAR, **kwargs)


@pytest.mark.parametrize("kernel", [strip_kernel, flamant_kernel])
def test_a_boolean_is_not_a_number_of_zones(kernel):
    with pytest.raises(ProblemError, match="n: the number of zones must be a positive integer"):
        kernel(True, 1e-3, E_STAR)


def test_beam_positions_that_do_not_broadcast_are_named():
    from binlin.contact import simply_supported_beam

    with pytest.raises(ProblemError, match=r"x, s: shapes \(2,\) and \(3,\)"):
        simply_supported_beam([0.5, 0.2], [0.5, 0.2, 0.1], 1.0, 1.0)


@pytest.mark.parametrize("kernel", [strip_kernel, flamant_kernel])
def test_far_kernel_entries_are_accurate_to_a_few_ulps(kernel):
    # positive_definite_datum needs every entry to a few ulps of its size;
    # the printed form of eq. 49 cancels x ln x terms, k ulps at entry k
    n = 10**6
    k = np.array([1_000, 10_000, 100_000, n - 1])
    c = kernel(n, 1.0, 2.0 / np.pi, 1.0)[k]  # 2 / (pi E*) = 1, R = dx
    # -int_{-1/2}^{1/2} ln|k - t| dt = -ln k + 1/(24 k^2) + 1/(320 k^4) + ...
    strip = -np.log(k) + 1.0 / (24.0 * k**2) + 1.0 / (320.0 * k**4)
    exact = strip if kernel is strip_kernel else -np.log(k)
    np.testing.assert_allclose(c, exact, rtol=0, atol=1e-13)


def test_johnson_strip_in_extreme_units_does_not_overflow_on_the_way():
    # zones of 1e-250 m on a modulus of 1e-142 Pa: p / E* would be 1e392,
    # the displacement per unit zone force only about 1e142
    dx = 1e-250
    c = strip_kernel(5, dx, 1e-142)
    assert np.all(np.isfinite(c))
    np.testing.assert_allclose(c / c[0], strip_kernel(5, 1.0, 1.0) / strip_kernel(5, 1.0, 1.0)[0])
