"""Sparse ``M``: the factor kernel's sparse factorisation of large active blocks.

* :class:`SparseFactor` solves with the block it factorised, equilibrated or
  not, and reports singular blocks (a zero row, a dependent pair of rows,
  rows of rounding size beside rows of ordinary size that are not
  dependent are *not* singular after equilibration);
* a sparse problem is solved without one dense block of more than a few
  rows (the operator's dense gathers are counted) and with the answer of
  the same problem stored dense, for SPD, non-symmetric P-matrix, bordered
  and mixed forms;
* a tridiagonal LCP of 100,000 rows (once 43 GB of dense factor) is solved.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import binlin
from binlin.engine.factor import FactorKernel
from binlin.engine.kernel import SingularBlock
from binlin.engine.sequence import Sweep
from binlin.engine.sparse import SparseFactor
from binlin.operators import BorderedOperator, SparseOperator


def banded_spd(rng: np.random.Generator, n: int, bands: int = 2) -> sp.csc_matrix:
    """A random symmetric, strictly diagonally dominant band matrix."""
    offs = [k for k in range(1, bands + 1)]
    parts = [sp.diags(rng.uniform(-1, 1, n - k), k) for k in offs]
    U = sp.csc_matrix(sum(parts)) if parts else sp.csc_matrix((n, n))
    S = U + U.T
    d = np.asarray(abs(S).sum(axis=1)).ravel() + rng.uniform(0.5, 1.5, n)
    return sp.csc_matrix(S + sp.diags(d))


def banded_p(rng: np.random.Generator, n: int) -> sp.csc_matrix:
    """A non-symmetric P-matrix: strictly diagonally dominant by rows with a
    positive diagonal."""
    L = sp.diags(rng.uniform(-1, 0, n - 1), -1)
    U = sp.diags(rng.uniform(0, 1, n - 2), 2)
    S = L + U
    d = np.asarray(abs(S).sum(axis=1)).ravel() + rng.uniform(0.5, 1.5, n)
    return sp.csc_matrix(S + sp.diags(d))


class CountingSparse(SparseOperator):
    """A SparseOperator that records the largest dense block handed out."""

    largest = 0

    def _block(self, rows, cols):
        self.largest = max(self.largest, rows.size * cols.size)
        return super()._block(rows, cols)


def _agree(a: binlin.Solution, b: binlin.Solution, rtol: float = 1e-9) -> None:
    assert a.success and b.success, (a.status, b.status)
    scale = max(float(np.abs(b.z).max()), 1e-300)
    assert float(np.abs(a.z - b.z).max()) <= rtol * scale
    np.testing.assert_array_equal(a.active, b.active)


# -- the factor itself --------------------------------------------------------
@pytest.mark.parametrize("symmetric", [True, False])
def test_sparse_factor_solves_with_its_block(symmetric):
    rng = np.random.default_rng(3)
    M = banded_spd(rng, 300) if symmetric else banded_p(rng, 300)
    op = SparseOperator(M)
    assert op.symmetric == symmetric
    active = rng.random(300) < 0.7
    f = SparseFactor(op, symmetric, np.zeros(300, bool))
    f.reset(active)
    A = np.flatnonzero(active)
    B = M.toarray()[np.ix_(A, A)]
    r = rng.standard_normal((A.size, 3))
    np.testing.assert_allclose(B @ f.solve(r), r, atol=1e-12 * np.abs(r).max())
    np.testing.assert_allclose(B @ f.solve(r[:, 0]), r[:, 0], atol=1e-12 * np.abs(r).max())
    R = np.array([0, 5, A.size - 1])
    np.testing.assert_allclose(f.inverse_block(R), np.linalg.inv(B)[np.ix_(R, R)], atol=1e-12)
    assert f.inverse_block_cost(R) > 0
    assert 0.0 < f.rcond <= 1.0


def test_sparse_factor_reports_singular_blocks():
    n = 200
    free = np.zeros(n, bool)
    zero_row = sp.lil_matrix(sp.eye(n))
    zero_row[7, 7] = 0.0
    with pytest.raises(SingularBlock, match="zero row or column"):
        SparseFactor(SparseOperator(sp.csc_matrix(zero_row)), True, free).reset(np.ones(n, bool))
    # two equal rows (and columns): exactly or numerically singular
    rng = np.random.default_rng(1)
    M = banded_spd(rng, n).tolil()
    M[1, :] = M[0, :]
    M[:, 1] = M[:, 0]
    with pytest.raises(SingularBlock, match="singular"):
        SparseFactor(SparseOperator(sp.csc_matrix(M)), True, free).reset(np.ones(n, bool))


def test_rows_in_other_units_are_not_singular_after_equilibration():
    """A saddle-point block whose zone rows are 1e-11 (compliance in m/Pa)
    beside an equality row of ones: well posed, though its unscaled
    condition is about 1e-22."""
    rng = np.random.default_rng(5)
    n = 300
    W = banded_spd(rng, n) * 1e-11
    op = BorderedOperator(SparseOperator(W), np.ones((n, 1)))
    free = np.zeros(n + 1, bool)
    free[-1] = True
    f = SparseFactor(op, True, free)
    f.reset(np.ones(n + 1, bool))
    B = op.to_dense()
    r = rng.standard_normal(n + 1) * np.r_[np.full(n, 1e-6), 1.0]
    x = f.solve(r)
    # backward error row by row, on the scale of each row's terms
    terms = np.abs(B) @ np.abs(x) + np.abs(r)
    assert float((np.abs(B @ x - r) / terms).max()) <= 1e-12


# -- solves -------------------------------------------------------------------
def _spd_problem(n: int, seed: int) -> tuple[sp.csc_matrix, np.ndarray]:
    rng = np.random.default_rng(seed)
    return banded_spd(rng, n), rng.standard_normal(n) - 0.5


@pytest.mark.parametrize(
    "family", ["spd", "pmatrix", "bordered", "mlcp"], ids=lambda f: f"family={f}"
)
def test_sparse_problems_match_their_dense_twin_and_stay_sparse(family):
    rng = np.random.default_rng(11)
    n = 600
    if family == "spd":
        M, q, free = banded_spd(rng, n), rng.standard_normal(n) - 0.5, None
    elif family == "pmatrix":
        M, q, free = banded_p(rng, n), rng.standard_normal(n) - 0.5, None
    elif family == "bordered":  # a contact form on a banded compliance
        W = banded_spd(rng, n)
        x = np.linspace(-1, 1, n)
        M = sp.bmat([[W, np.ones((n, 1))], [np.ones((1, n)), None]], format="csc")
        q, free = np.r_[x**2, -0.3 * n], [n]
    else:  # an MLCP: equality rows coupled to the zones (a resistive network)
        K = banded_spd(rng, n)
        k = 40
        C = sp.random(n, k, density=0.05, random_state=2, format="csc") + sp.eye(n, k)
        M = sp.bmat([[K, C], [C.T, -sp.eye(k)]], format="csc")
        q, free = np.r_[rng.standard_normal(n) - 0.3, rng.standard_normal(k)], np.arange(n, n + k)
    op = CountingSparse(M)
    sparse = binlin.solve(binlin.LCP(op, q, free=free))
    dense = binlin.solve(binlin.LCP(M.toarray(), q, free=free))
    _agree(sparse, dense)
    assert int(np.count_nonzero(sparse.active)) > FactorKernel.FRESH_MAX  # the sparse factor ran
    # dense gathers only for the small fresh factor and the first estimate's rows
    assert op.largest <= (FactorKernel.FRESH_MAX + 64) ** 2


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=150, max_value=500), st.integers(min_value=0, max_value=10**6))
def test_sparse_and_dense_storage_give_the_same_answer(n, seed):
    M, q = _spd_problem(n, seed)
    _agree(binlin.solve(binlin.LCP(M, q)), binlin.solve(binlin.LCP(M.toarray(), q)))


def test_a_sweep_keeps_the_sparse_factor():
    M, q = _spd_problem(800, 4)
    problem = binlin.LCP(M, q)
    sweep = Sweep(problem)
    for t in np.linspace(0.5, 1.5, 5):
        got = sweep.solve(q=t * q - 0.2)
        _agree(got, binlin.solve(binlin.LCP(M.toarray(), t * q - 0.2)))
    assert sweep.kernel.factor_counts["sparse"] > 0


def test_a_singular_sparse_block_ends_with_a_status():
    """A zone with an empty row and q < 0 (no solution): the sparse factor
    meets the zero row, and the solve reports failure instead of raising."""
    rng = np.random.default_rng(9)
    n = 200
    M = banded_spd(rng, n).tolil()
    M[17, :] = 0.0
    M[:, 17] = 0.0
    sol = binlin.solve(binlin.LCP(sp.csc_matrix(M), -np.ones(n)))
    assert not sol.success
    assert sol.status in (binlin.Status.INFEASIBLE, binlin.Status.SINGULAR)


def test_a_tridiagonal_lcp_of_100000_rows():
    """Was a MemoryError: the dense factor of its 68,000 active zones asked
    for 43 GB."""
    n = 100_000
    rng = np.random.default_rng(0)
    M = sp.diags([-np.ones(n - 1), 2.5 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")
    sol = binlin.solve(binlin.LCP(M, rng.standard_normal(n)))
    assert sol.success
    assert int(np.count_nonzero(sol.active)) > 50_000


def test_the_singularity_tests_hold_with_every_block_sparse(monkeypatch):
    """The dense kernels' hardest correctness families (test_engine_methods)
    with ``M`` stored sparse and every active block given to the sparse
    factor: PSD MLCPs succeed exactly when feasible (HiGHS decides), rank-
    deficient blocks of spread scales are never accepted, PSD problems
    without a solution are never solved."""
    from test_engine_methods import _lp_feasible, _psd_without_solution, _random_psd_mlcp

    monkeypatch.setattr(FactorKernel, "FRESH_MAX", 0)
    rng = np.random.default_rng(2024)
    for _ in range(40):
        M, q, free = _random_psd_mlcp(rng)
        assert binlin.solve_lcp(sp.csc_matrix(M), q, free=free).success == _lp_feasible(M, q, free)
    for seed in range(15):
        rng = np.random.default_rng(seed)
        B = rng.standard_normal((30, 10)) * 10.0 ** rng.uniform(-2, 2, 10)
        M, q = B @ B.T, rng.standard_normal(30)
        free = np.zeros(30, bool)
        free[rng.choice(30, (0, 1, 4)[seed % 3], replace=False)] = True
        sol = binlin.solve_lcp(sp.csc_matrix(M), q, free=free)
        if sol.success:
            A = np.flatnonzero(sol.active)
            assert np.linalg.matrix_rank(M[np.ix_(A, A)]) == A.size, seed
    for seed in range(6):
        M, q = _psd_without_solution(seed)
        assert not binlin.solve_lcp(sp.csc_matrix(M), q).success, seed


@pytest.mark.parametrize("method", ["auto", "factor"])
def test_a_sparse_kkt_system_starts_from_every_zone_active(monkeypatch, method):
    # M(F, F) = 0 (multipliers of C z = d): the default start is singular, and
    # making it regular on the equality rows works on dense blocks (an SVD of
    # M(F, F) and a QR of 2k x |C|: 11.6 s at 4000 rows); every zone active
    # is one sparse factorisation, and here the answer
    from binlin.engine import driver

    def dense(*args):
        raise AssertionError("regular_state called for a sparse M")

    monkeypatch.setattr(driver, "regular_state", dense)
    m = 300
    K = sp.diags([-np.ones(m - 1), 2.2 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])
    M = sp.bmat([[K, sp.eye(m)], [sp.eye(m), None]], format="csr")
    q = np.concatenate([-np.ones(m), -0.1 * np.ones(m)])
    sol = binlin.solve(binlin.LCP(M, q, free=np.arange(m, 2 * m)), method=method)
    assert sol.success and sol.iterations == 0 and sol.active.all()
    assert np.allclose(sol.z[:m], 0.1)
