"""ToeplitzOperator's input checks and its positive-definiteness test, the
O(n log n) test of the plane-strain kernels (positive_definite_datum) and
RestrictedToeplitzOperator's checks."""

import numpy as np
import pytest
import scipy.linalg

import binlin
from binlin.contact import flamant_kernel, line_contact, strip_kernel
from binlin.contact.influence import _SUM_FREE_BOUND, positive_definite_datum
from binlin.contact.toeplitz import RestrictedToeplitzOperator, ToeplitzOperator


@pytest.mark.parametrize("kernel", [np.ones((2, 2)), np.ones((3, 1)), 1.0])
def test_a_kernel_that_is_not_a_vector_is_refused(kernel):
    with pytest.raises(binlin.ProblemError, match="kernel: give the first column"):
        ToeplitzOperator(kernel)


@pytest.mark.parametrize("keep", [[3, 1, 2], [0, 1, 1, 4], [2, 2]])
def test_restrict_refuses_unsorted_or_repeated_zones(keep):
    W = ToeplitzOperator([3.0, 1.0, 0.5, 0.2, 0.1])
    with pytest.raises(binlin.ProblemError, match="keep: zone indices must be increasing"):
        W.restrict(keep)


def test_restrict_of_sorted_zones_is_the_dense_block():
    c = np.array([3.0, 1.0, 0.5, 0.2, 0.1])
    K = [0, 2, 3]
    sub = ToeplitzOperator(c).restrict(K)
    assert np.array_equal(sub.to_dense(), scipy.linalg.toeplitz(c)[np.ix_(K, K)])


def _kernels(rng, count):
    for _ in range(count):
        n = int(rng.integers(1, 40))
        kind = rng.integers(3)
        if kind == 0:  # arbitrary: mostly indefinite
            c = rng.normal(size=n)
            c[0] = abs(c[0]) + rng.uniform(0, 3)
        elif kind == 1:  # exp(-k / l): positive definite
            c = np.exp(-np.arange(n) / rng.uniform(0.3, 5.0))
        else:  # a positive definite one shifted down across its least eigenvalue
            c = np.exp(-np.arange(n) / rng.uniform(0.3, 5.0))
            lam = np.linalg.eigvalsh(scipy.linalg.toeplitz(c)).min()
            c[0] -= lam * rng.uniform(0.5, 1.5)
        yield c


def test_positive_definite_agrees_with_the_eigenvalues():
    rng = np.random.default_rng(20240611)
    checked = {True: 0, False: 0}
    for c in _kernels(rng, 400):
        lam = np.linalg.eigvalsh(scipy.linalg.toeplitz(c))
        # eigenvalues within rounding of zero decide nothing either way
        if abs(lam.min()) <= 1e-9 * np.abs(lam).max():
            continue
        expect = bool(lam.min() > 0)
        assert ToeplitzOperator(c).positive_definite() is expect, c
        checked[expect] += 1
    assert min(checked.values()) >= 50  # both answers were exercised


def test_positive_definite_edge_cases():
    assert ToeplitzOperator([2.0]).positive_definite()
    assert not ToeplitzOperator([0.0]).positive_definite()
    assert not ToeplitzOperator([-1.0, 0.0]).positive_definite()
    assert not ToeplitzOperator([1.0, 1.0, 1.0]).positive_definite()  # singular: all ones
    assert ToeplitzOperator([2.0, 1.0, 0.5]).positive_definite()


@pytest.mark.parametrize("kernel", [strip_kernel, flamant_kernel])
@pytest.mark.parametrize("n", [2, 3, 10, 101, 400])
def test_the_default_datum_gives_a_positive_definite_w(kernel, n):
    # the span n dx as datum (the default) is what makes approach control safe
    c = kernel(n, 1e-5, 1e11)
    assert ToeplitzOperator(c).positive_definite()
    assert np.linalg.eigvalsh(scipy.linalg.toeplitz(c)).min() > 0


@pytest.mark.parametrize("kernel", [strip_kernel, flamant_kernel])
def test_a_datum_beyond_the_span_keeps_w_positive_definite(kernel):
    n, dx = 200, 1e-5
    for R in (n * dx, 3 * n * dx, 1e3):
        assert ToeplitzOperator(kernel(n, dx, 1e11, R)).positive_definite()


# -- the O(n log n) test of the plane-strain kernels ----------------------------

KERNELS = {"strip": strip_kernel, "flamant": flamant_kernel}


@pytest.mark.parametrize("influence", ["strip", "flamant"])
def test_positive_definite_datum_agrees_with_the_eigenvalues(influence):
    rng = np.random.default_rng(20261227)
    checked = {True: 0, False: 0}
    for _ in range(120):
        n = int(rng.integers(1, 160))
        dx = 10.0 ** rng.uniform(-7, 1)
        R = 0.25 * np.exp(rng.uniform(-1.0, 1.5)) * n * dx  # about the capacity
        c = KERNELS[influence](n, dx, 1e11, R)
        lam = np.linalg.eigvalsh(scipy.linalg.toeplitz(c))
        if abs(lam.min()) <= 1e-9 * np.abs(lam).max():
            continue  # within rounding of singular: either answer
        expect = bool(lam.min() > 0)
        assert positive_definite_datum(n, dx, R, influence) is expect, (n, R / (n * dx))
        assert ToeplitzOperator(c).positive_definite() is expect
        checked[expect] += 1
    assert min(checked.values()) >= 20


@pytest.mark.parametrize("influence", ["strip", "flamant"])
@pytest.mark.parametrize("n", [2, 3, 10, 101, 400])
def test_the_sum_free_bound_behind_positive_definite_datum(influence, n):
    # on forces summing to zero f'Wf >= l (2 / (pi E*)) |f|^2, whatever the datum
    E = 2.0 / np.pi  # 2 / (pi E*) = 1
    Q = np.linalg.qr(np.column_stack([np.ones(n), np.eye(n)[:, : n - 1]]))[0][:, 1:]
    for R in (0.01, 0.3, 1.0, 1e3):
        W = scipy.linalg.toeplitz(KERNELS[influence](n, 1.0, E, R * n))
        assert np.linalg.eigvalsh(Q.T @ W @ Q).min() >= _SUM_FREE_BOUND[influence]


@pytest.mark.parametrize("influence", ["strip", "flamant"])
def test_positive_definite_datum_on_a_large_grid_changes_at_a_quarter_of_the_span(influence):
    # the grid's logarithmic capacity, just under a quarter of the span
    n, dx = 100_000, 1e-6
    assert not positive_definite_datum(n, dx, 0.24 * n * dx, influence)
    assert positive_definite_datum(n, dx, 0.26 * n * dx, influence)
    assert positive_definite_datum(n, dx, None, influence)  # the default datum, the span


def test_approach_control_on_a_large_grid_with_a_datum_below_the_span():
    # the pd_cost case of the audit: a Hertz band of 100 zones in 60,000
    n, dx = 60_000, 1e-6
    x = (np.arange(n) - n // 2) * dx
    gap = x**2 / 0.02
    load = (50 * dx) ** 2 * np.pi * 1e11 / 0.04
    R = 0.9 * n * dx
    a = line_contact(x, gap, 1e11, load, ref_radius=R)
    c = line_contact(x, gap, 1e11, approach=a.approach, ref_radius=R)
    assert c.success and abs(c.total_force / load - 1) < 1e-6
    with pytest.raises(binlin.ProblemError, match="ref_radius: .* not positive definite"):
        line_contact(x, gap, 1e11, approach=a.approach, ref_radius=0.2 * n * dx)


# -- RestrictedToeplitzOperator's own checks ------------------------------------


@pytest.mark.parametrize(
    "keep, match",
    [
        ([3, 1, 2], "keep: zone indices must be increasing"),
        ([0, 1, 1], "keep: zone indices must be increasing"),
        ([], "keep: at least one zone must be kept"),
        ([0, 9], r"keep: zone indices must lie in \[0, 5\)"),
        ([0.5, 2.0], "keep: must be a list of integer zone indices"),
        (np.ones(4, bool), "keep: a boolean mask must have length 5"),
    ],
)
def test_restricted_operator_checks_its_zones(keep, match):
    with pytest.raises(binlin.ProblemError, match=match):
        RestrictedToeplitzOperator([3.0, 1.0, 0.5, 0.2, 0.1], keep)


@pytest.mark.parametrize(
    "kernel, match",
    [(np.ones((2, 2)), "kernel: give the first column"), ([1.0, np.nan], "kernel: contains NaN")],
)
def test_restricted_operator_checks_its_kernel(kernel, match):
    with pytest.raises(binlin.ProblemError, match=match):
        RestrictedToeplitzOperator(kernel, [0, 1])


def test_restricted_operator_of_a_mask_is_the_dense_block():
    c = np.array([3.0, 1.0, 0.5, 0.2, 0.1])
    mask = np.array([True, False, True, True, False])
    sub = RestrictedToeplitzOperator(c, mask)
    assert np.array_equal(sub.to_dense(), scipy.linalg.toeplitz(c)[np.ix_(mask, mask)])


def test_fft_products_are_exact_row_by_row_far_from_the_support():
    # found by fuzzing: the FFT is accurate normwise (2e-15 where the true
    # value is 1e-35, 200 zones from the support of a kernel exp(-k/5)), so
    # the sign of w on far rows with gaps of zero or 1e-25 was noise and the
    # lazy operator took the whole budget where its dense matrix took 2
    n, k = 1000, 200
    T = ToeplitzOperator(np.exp(-np.arange(n) / 5.0))
    D = T.to_dense()
    x = np.zeros(n)
    x[:k] = 1.0
    exact = D @ x
    np.testing.assert_allclose(T.matvec(x), exact, rtol=1e-12, atol=0)
    np.testing.assert_allclose(T.restrict(np.arange(100, n)).matvec(x[100:]),
                               D[100:, 100:] @ x[100:], rtol=1e-12, atol=0)  # fmt: skip
    rng = np.random.default_rng(0)
    for gap in (0.0, 1e-25):
        q = np.full(n, gap)
        q[:k] = -rng.uniform(0.5, 1.0, k)
        lazy = binlin.solve(binlin.LCP(T, q), max_iter=60)
        dense = binlin.solve(binlin.LCP(D, q))
        assert lazy.success and dense.success and lazy.iterations <= 4
        np.testing.assert_allclose(lazy.z, dense.z, rtol=1e-10, atol=1e-14)
