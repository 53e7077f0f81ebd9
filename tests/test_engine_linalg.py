"""The dense factorisation's singularity test judges a block in its own
units: a block whose rows are in mixed units (``R A C`` of a well
conditioned ``A``) is factorised equilibrated and solved accurately, a
singular one stays singular whatever its scaling, and every kernel solves an
LCP in mixed units as it solves the same LCP in consistent units."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import lapack

import binlin
from binlin.engine.kernel import SingularBlock
from binlin.engine.linalg import RCOND_MIN, equilibration, factorize, max_scaling


def _spd(k: int, rng: np.random.Generator) -> np.ndarray:
    B = rng.standard_normal((k, k))
    return B @ B.T / k + 0.5 * np.eye(k)


def _units(k: int, rng: np.random.Generator, spread: float = 6.0) -> np.ndarray:
    return 10.0 ** rng.uniform(-spread, spread, k)


def _scaled_error(x: np.ndarray, ref: np.ndarray, d: np.ndarray) -> float:
    """Error in the units of the well-scaled problem (``x = D^{-1} y``)."""
    dd = d if x.ndim == 1 else d[:, None]
    return float(np.abs(dd * (x - ref)).max() / np.abs(dd * ref).max())


def test_an_spd_block_in_mixed_units_is_factorised_in_its_own_units():
    rng = np.random.default_rng(0)
    A, d = _spd(60, rng), _units(60, rng)
    B = d[:, None] * A * d
    raw = lapack.dpocon(lapack.dpotrf(B, lower=False, clean=True)[0], np.abs(B).sum(0).max())[0]
    assert raw < RCOND_MIN  # the unscaled test would call it singular
    f = factorize(B, symmetric=True)
    assert f.kind == "cholesky" and f.scaling is not None and f.rcond >= RCOND_MIN
    b = rng.standard_normal(60)
    ref = np.linalg.solve(A, b / d) / d  # B^{-1} b through the well-conditioned A
    assert _scaled_error(f.solve(b), ref, d) < 1e-12
    R = rng.standard_normal((60, 3))
    assert _scaled_error(f.solve(R), np.linalg.solve(A, R / d[:, None]) / d[:, None], d) < 1e-12
    inv = f.inverse()
    ref_inv = np.linalg.inv(A) / d[:, None] / d
    assert np.abs(d[:, None] * (inv - ref_inv) * d).max() < 1e-12 * np.abs(np.linalg.inv(A)).max()


def test_a_general_block_in_mixed_units_is_factorised_equilibrated():
    rng = np.random.default_rng(1)
    A = rng.standard_normal((50, 50)) + 12.0 * np.eye(50)
    r, c = _units(50, rng), _units(50, rng)
    B = r[:, None] * A * c
    f = factorize(B)
    assert f.kind == "lu" and f.scaling is not None and f.rcond >= RCOND_MIN
    b = rng.standard_normal(50)
    ref = np.linalg.solve(A, b / r) / c
    assert _scaled_error(f.solve(b), ref, c) < 1e-12


@pytest.mark.parametrize("symmetric", [True, False])
def test_a_singular_block_stays_singular_whatever_its_units(symmetric):
    rng = np.random.default_rng(2)
    V = rng.standard_normal((40, 39))
    A = V @ V.T if symmetric else V @ rng.standard_normal((39, 40))
    d = _units(40, rng)
    with pytest.raises(SingularBlock, match="singular"):
        factorize(d[:, None] * A * d, symmetric=symmetric)


def test_a_well_scaled_block_is_not_scaled():
    A = _spd(30, np.random.default_rng(3))
    f = factorize(A, symmetric=True)
    assert f.scaling is None and f.kind == "cholesky"


def test_equilibration_is_exact_and_skips_what_it_cannot_help():
    rng = np.random.default_rng(4)
    A, d = _spd(20, rng), _units(20, rng)
    r, c = equilibration(d[:, None] * A * d, symmetric=True)
    assert np.array_equal(r, c)
    assert np.all(np.frexp(r)[0] == 0.5)  # powers of two: the scaled block is exact
    diag = r**2 * d**2 * np.diag(A)
    assert np.all((diag > 0.25) & (diag < 4.0))  # a unit diagonal, to within the rounding to 2^k
    assert equilibration(7.0 * np.eye(5), symmetric=True) is None  # uniform: nothing to gain
    Z = np.eye(4)
    Z[2, 2] = 0.0
    assert equilibration(Z, symmetric=False) is None  # a zero row: singular in any units


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    k=st.integers(2, 40),
    spread=st.floats(0.0, 9.0),
    symmetric=st.booleans(),
)
def test_factor_solves_a_block_in_any_units_to_its_scaled_accuracy(seed, k, spread, symmetric):
    rng = np.random.default_rng(seed)
    A = _spd(k, rng) if symmetric else rng.standard_normal((k, k)) + 3.0 * np.sqrt(k) * np.eye(k)
    d = _units(k, rng, spread)
    f = factorize(d[:, None] * A * d, symmetric=symmetric)
    b = rng.standard_normal(k)
    cond = np.linalg.cond(A)
    assert _scaled_error(f.solve(b), np.linalg.solve(A, b / d) / d, d) < 1e-13 * cond


def _mixed_lcp(n: int, seed: int) -> tuple[binlin.LCP, binlin.LCP, np.ndarray]:
    """An SPD LCP in consistent units and the same in a unit per zone
    (``z_i`` in ``1/d_i`` units, row ``i`` times ``d_i``)."""
    rng = np.random.default_rng(seed)
    A, b = _spd(n, rng), rng.standard_normal(n)
    d = _units(n, rng, 5.0)
    return binlin.LCP(A, b), binlin.LCP(d[:, None] * A * d, d * b), d


@pytest.mark.parametrize(
    "method, n",
    [
        ("auto", 60),
        ("factor", 60),
        ("resolve", 60),
        ("storage", 60),
        ("schur", 60),
        ("lemke", 60),
        ("auto", 400),  # blocks above FactorKernel.FRESH_MAX: the updated factor
        ("factor", 400),
    ],
)
def test_every_method_solves_an_lcp_in_a_unit_per_zone(method, n):
    consistent, mixed, d = _mixed_lcp(n, seed=n)
    ref = binlin.solve(consistent)
    sol = binlin.solve(mixed, method=method)
    assert sol.success, sol.message
    if method in ("auto", "factor"):
        assert sol.method == "factor"  # no hand-over to Lemke's method
    np.testing.assert_array_equal(sol.active, ref.active)
    assert _scaled_error(sol.z, ref.z / d, d) < 1e-10


@pytest.mark.parametrize("method", ["auto", "factor", "resolve", "storage"])
@pytest.mark.parametrize("symmetric", [True, False])
def test_a_planted_answer_in_mixed_units_is_found_in_every_zones_units(method, symmetric):
    # rows and columns in units 10^(+-6) apart, planted z and w: before the
    # factorisations judged blocks equilibrated, about two thirds of these
    # ended SINGULAR with every method but Lemke's. (schur solves most of
    # them too, but its z = z_hat + S w from full contact can cancel where
    # z_hat spans the units, docs/engine.md: one of these cycles)
    for seed in range(6):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(5, 80))
        if symmetric:
            A = _spd(n, rng)
            r = c = _units(n, rng)
        else:
            A = rng.standard_normal((n, n)) / np.sqrt(n) + 2.0 * np.eye(n)
            r = _units(n, rng)
            c = r * 10.0 ** rng.uniform(-1.0, 1.0, n)
        active = rng.random(n) < 0.5
        z0 = np.where(active, rng.uniform(0.5, 1.5, n) / c, 0.0)
        w0 = np.where(active, 0.0, rng.uniform(0.1, 1.0, n) * r)
        M = r[:, None] * A * c
        sol = binlin.solve_lcp(M, w0 - M @ z0, method=method)
        assert sol.success, (seed, sol.message)
        np.testing.assert_array_equal(sol.active, active)
        assert np.abs((sol.z - z0) * c).max() <= 1e-9, seed


def test_max_scaling_puts_every_row_then_column_maximum_in_a_binade():
    rng = np.random.default_rng(5)
    aB = np.abs(rng.standard_normal((30, 30))) * _units(30, rng)[:, None] * _units(30, rng)
    r, c = max_scaling(aB, symmetric=False)
    rows = (aB * r[:, None]).max(axis=1)
    cols = (aB * r[:, None] * c).max(axis=0)
    assert np.all((rows >= 0.5) & (rows < 1.0)) and np.all((cols >= 0.5) & (cols < 1.0))
    S = aB + aB.T
    r, c = max_scaling(S, symmetric=True)
    assert np.array_equal(r, c) and (S * r[:, None] * r).max() <= 2.0
