"""Equality rows that are combinations of the others (binlin.engine.redundant):
the problem without them is solved and certified against the original."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import binlin
from binlin import testing as T
from binlin.engine import redundant
from binlin.engine.redundant import without_dependent_rows
from binlin.operators import BorderedOperator, DenseOperator

#: a symmetric MLCP whose two equality rows are one row stated twice
M_TWICE = np.array([[2.0, 2.0, 1.0], [2.0, 2.0, 1.0], [1.0, 1.0, 3.0]])


def with_combined_rows(M: np.ndarray, q: np.ndarray, F: np.ndarray, alpha: np.ndarray):
    """``E M E'`` and ``E q`` with ``E = [I; rows alpha' on F]``: equality rows
    appended that are combinations ``alpha`` of the rows ``F`` (a symmetric
    ``M`` stays symmetric), and the new rows' indices."""
    n = M.shape[0]
    E = np.vstack([np.eye(n), np.zeros((alpha.shape[0], n))])
    E[n:, F] = alpha
    return E @ M @ E.T, E @ q, np.arange(n, n + alpha.shape[0])


@pytest.mark.parametrize("method", binlin.METHODS)
def test_a_row_stated_twice_is_dropped_and_the_answer_certified_on_every_row(method):
    sol = binlin.solve_lcp(M_TWICE, [-2.0, -2.0, -5.0], free=[0, 1], method=method)
    assert sol.success and sol.certificate.ok and sol.residuals().ok
    assert sol.dependent == (1,)
    # z0 + z1 = 0.2 and z2 = 1.6; the dropped row's own free variable at 0
    np.testing.assert_allclose(sol.z, [0.2, 0.0, 1.6], atol=1e-14)
    np.testing.assert_allclose(sol.w, 0.0, atol=1e-14)
    assert "combinations of the others" in sol.message and "one of many" in sol.message
    assert "dependent equality rows dropped: [1]" in sol.summary()


def test_inconsistent_dependent_rows_are_not_reported_solved():
    # row 1 is twice row 0 in M but not in q: no z satisfies both
    sol = binlin.solve_lcp(M_TWICE, [-2.0, -3.0, -5.0], free=[0, 1])
    assert not sol.success and sol.dependent == ()
    assert sol.certificate.rel_equality > 1e-3


def test_a_solve_that_needs_no_reduction_reports_none():
    sol = binlin.solve(T.bordered_contact(40, np.random.default_rng(0)))
    assert sol.success and sol.dependent == ()
    assert without_dependent_rows(T.bordered_contact(40, np.random.default_rng(0))) is None


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(4, 30),
    n_free=st.integers(1, 4),
    n_extra=st.integers(1, 3),
    seed=st.integers(0, 2**32 - 1),
)
def test_combined_equality_rows_leave_the_zones_answer_unchanged(n, n_free, n_extra, seed):
    rng = np.random.default_rng(seed)
    n_free = min(n_free, n - 1)
    pl = T.planted(T.spd_matrix(n, rng), rng, free=np.arange(n_free))
    F = np.arange(n_free)
    alpha = rng.standard_normal((n_extra, n_free))
    M2, q2, extra = with_combined_rows(pl.problem.operator.to_dense(), pl.problem.q, F, alpha)
    p2 = binlin.LCP(M2, q2, free=np.concatenate([F, extra]))
    sol = binlin.solve(p2)
    assert sol.success and sol.residuals().ok
    assert len(sol.dependent) == n_extra
    # the zones' z is unique (an SPD M): the original answer; the free
    # variables give the original ones' combination
    scale = max(1.0, float(np.abs(pl.z).max()))
    np.testing.assert_allclose(sol.z[n_free:n], pl.z[n_free:], atol=1e-8 * scale)
    E = np.vstack([np.eye(n_free), alpha])
    kept = np.setdiff1d(np.concatenate([F, extra]), sol.dependent)
    np.testing.assert_allclose(
        E.T[:, np.searchsorted(np.concatenate([F, extra]), kept)] @ sol.z[kept],
        pl.z[:n_free],
        atol=1e-8 * scale,
    )


def test_a_contact_with_its_equilibrium_row_twice():
    n = 60
    base = T.bordered_contact_planted(n, np.random.default_rng(2), fraction=0.3)
    W = base.problem.operator.A.M
    Fload = base.problem.q[n]
    twice = binlin.LCP(
        BorderedOperator(DenseOperator(W, symmetric=True), np.ones((n, 2))),
        np.concatenate([base.problem.q[:n], [Fload, Fload]]),
        free=[n, n + 1],
    )
    sol = binlin.solve(twice)
    assert sol.success and len(sol.dependent) == 1
    np.testing.assert_allclose(sol.z[:n], base.z[:n], atol=1e-10 * np.abs(base.z).max())
    # the approach is split between the two multipliers, their sum the answer's
    assert sol.z[n] + sol.z[n + 1] == pytest.approx(base.z[n], rel=1e-10)


def test_non_symmetric_rows_fix_the_free_variable_the_kept_rows_determine_least():
    # row 1 is twice row 0 (and so is q), but the free columns are independent
    M = np.array([[1.0, 2.0, 1.0], [2.0, 4.0, 2.0], [0.0, 1.0, 3.0]])
    sol = binlin.solve_lcp(M, [-1.0, -2.0, 1.0], free=[0, 1])
    assert sol.success and sol.dependent == (1,) and sol.residuals().ok
    red = without_dependent_rows(binlin.LCP(M, [-1.0, -2.0, 1.0], free=[0, 1]))
    assert red is not None and red.dropped_rows.tolist() == [1] and red.dropped_cols.size == 1
    assert red.problem.n == 2 and not red.problem.symmetric


def test_the_reduction_is_not_tried_beyond_its_work_limit(monkeypatch):
    monkeypatch.setattr(redundant, "MAX_WORK", 1.0)
    sol = binlin.solve_lcp(M_TWICE, [-2.0, -2.0, -5.0], free=[0, 1])
    assert not sol.success and sol.status is binlin.Status.SINGULAR and sol.dependent == ()


def test_an_empty_equality_row_with_zero_q_is_dependent():
    # 0 = 0 says nothing: dropped, its free variable at 0
    M = np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 1.0], [0.0, 1.0, 2.0]])
    sol = binlin.solve_lcp(M, [0.0, -1.0, -1.0], free=[0])
    assert sol.success and sol.dependent == (0,)
    np.testing.assert_allclose(sol.z, [0.0, 1.0 / 3.0, 1.0 / 3.0], atol=1e-14)
    # 0 = 1 has no solution
    assert not binlin.solve_lcp(M, [1.0, -1.0, -1.0], free=[0]).success


@pytest.mark.parametrize("method", binlin.METHODS)
@pytest.mark.parametrize(
    ("M", "q", "free", "z"),
    [
        # the only equality row is empty, the free column is not (M not symmetric)
        ([[1.0, 1.0], [0.0, 0.0]], [-1.0, 0.0], [1], [1.0, 0.0]),
        # two empty equality rows beside a zone
        ([[2.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [-2.0, 0.0, 0.0], [1, 2], [1, 0, 0]),
    ],
)
def test_every_equality_row_empty_fixes_every_free_variable(method, M, q, free, z):
    sol = binlin.solve_lcp(M, q, free=free, method=method)
    assert sol.success and sol.residuals().ok and sol.dependent == tuple(free)
    np.testing.assert_allclose(sol.z, z, atol=1e-14)
    red = without_dependent_rows(binlin.LCP(M, q, free=free))
    assert red is not None and red.dropped_cols.tolist() == free and red.problem.n == 1


@pytest.mark.parametrize("method", binlin.METHODS)
def test_every_equality_row_empty_and_contradicted_is_proved_infeasible(method):
    # 0 = 1 in the only equality row: no solution, shown by a Farkas certificate
    sol = binlin.solve_lcp([[1.0, 1.0], [0.0, 0.0]], [-1.0, -1.0], free=[1], method=method)
    assert not sol.success and sol.status is binlin.Status.INFEASIBLE
    assert sol.infeasibility is not None and sol.infeasibility.ok
