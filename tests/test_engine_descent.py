"""Descent steps (binlin.engine.descent): the primal active-set method that a
stalled principal pivoting of a symmetric M goes on with."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import binlin
from binlin import testing as T
from binlin.engine.descent import descend
from binlin.engine.driver import mis_specified
from binlin.engine.factor import FactorKernel
from binlin.engine.initial import bound_state, default_state
from binlin.engine.kernel import ACTIVE
from binlin.solution import certify

PIVOTING = ["factor", "storage", "resolve"]


def clustered_spd(n: int, rng: np.random.Generator, small: float) -> np.ndarray:
    """A symmetric positive definite matrix with half its eigenvalues 1 and
    half ``small``, in a random basis: block pivoting undoes itself there."""
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    Q = Q * np.sign(np.diag(R))
    ev = np.where(rng.random(n) < 0.5, 1.0, small)
    M = (Q * ev) @ Q.T
    return (M + M.T) / 2


@pytest.mark.parametrize("method", PIVOTING)
def test_a_stalled_run_on_an_spd_matrix_ends_by_descent_within_the_budget(method):
    # found by fuzzing: n = 50, condition 1e4; the safeguarded block pivoting
    # needed 44,697 iterations (damped 47,878) against a budget of 1000
    rng = np.random.default_rng(2)
    M = clustered_spd(50, rng, 1e-4)
    q = rng.standard_normal(50)
    sol = binlin.solve_lcp(M, q, method=method)
    assert sol.success, sol.summary()
    assert "descent" in {r.rule for r in sol.trace}
    assert sol.iterations <= 4 * 50
    ref = binlin.solve_lcp(M, q, method="lemke")  # the unique solution, another way
    np.testing.assert_allclose(sol.z, ref.z, atol=1e-8 * np.abs(ref.z).max())


@pytest.mark.parametrize("policy", ["block", "single"])
def test_the_bare_rules_are_taken_as_asked(policy):
    rng = np.random.default_rng(2)
    M = clustered_spd(50, rng, 1e-4)
    q = rng.standard_normal(50)
    sol = binlin.solve_lcp(M, q, method="factor", policy=policy, max_iter=300)
    assert "descent" not in {r.rule for r in sol.trace}


def _descended(problem: binlin.LCP, start: np.ndarray, steps: int = 10_000):
    """Descent steps from ``start`` alone, with the iterates recorded."""
    kernel = FactorKernel(problem)
    kernel.start(start)
    z, w = kernel.evaluate()
    seen: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def judge(state, z, w):
        return mis_specified(problem, state, z, w, 1e-9)

    def record(toggled, count, z, w):
        seen.append((kernel.state.copy(), z.copy(), w.copy()))

    return descend(problem, kernel, z, w, judge, record, steps), seen, kernel


def _objective(problem: binlin.LCP, z: np.ndarray) -> float:
    return float(0.5 * z @ problem.operator.matvec(z) + problem.q @ z)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    n=st.integers(2, 40),
    shape=st.sampled_from(["plain", "box", "mixed"]),
)
def test_descent_reaches_the_answer_and_its_faces_fall(seed, n, shape):
    rng = np.random.default_rng(seed)
    M = clustered_spd(n, rng, 10.0 ** rng.uniform(-4, 0))
    q = rng.standard_normal(n)
    kw = {}
    if shape == "box":
        kw = {"lower": -rng.random(n), "upper": rng.random(n) + 0.1}
    elif shape == "mixed":
        kw = {"free": [0]}
    problem = binlin.LCP(M, q, **kw)
    start = default_state(problem)
    out, seen, kernel = _descended(problem, start)
    assert out is not None
    z, w = out
    sol = binlin.solve(problem, method="factor")
    assert sol.success
    np.testing.assert_allclose(z, sol.z, atol=1e-7 * max(1.0, np.abs(sol.z).max()))
    assert certify(problem, z).ok
    # the iterates inside the bounds are the minima of f on the faces the
    # steps return to: each lower than the one before (to rounding)
    lo, up = problem.lower, problem.upper
    inside = [zz for _, zz, _ in seen if np.all(zz >= lo - 1e-9) and np.all(zz <= up + 1e-9)]
    f = [_objective(problem, zz) for zz in inside]
    scale = 1e-9 * max(1.0, max((abs(v) for v in f), default=1.0))
    assert all(b <= a + scale for a, b in zip(f, f[1:], strict=False))


def test_descent_from_every_zone_active_and_from_none():
    rng = np.random.default_rng(5)
    M = clustered_spd(30, rng, 1e-3)
    q = rng.standard_normal(30)
    problem = binlin.LCP(M, q)
    ref = binlin.solve(problem, method="lemke")
    for start in (np.full(30, ACTIVE, dtype=np.int8), bound_state(problem)):
        out, _, _ = _descended(problem, start)
        assert out is not None
        np.testing.assert_allclose(out[0], ref.z, atol=1e-8 * np.abs(ref.z).max())


def test_descent_stops_at_its_budget():
    rng = np.random.default_rng(2)
    M = clustered_spd(50, rng, 1e-4)
    problem = binlin.LCP(M, rng.standard_normal(50))
    out, seen, _ = _descended(problem, default_state(problem), steps=3)
    assert out is None and len(seen) == 3


def test_the_bordered_contact_form_descends_too():
    # an equality row (the approach) is an unbounded z: descent keeps it free
    rng = np.random.default_rng(4)
    problem = T.bordered_contact(40, rng, fraction=0.3)
    out, _, _ = _descended(problem, default_state(problem))
    assert out is not None
    ref = binlin.solve(problem, method="factor")
    np.testing.assert_allclose(out[0], ref.z, atol=1e-8 * np.abs(ref.z).max())


def test_a_descent_that_meets_a_singular_block_leaves_the_kernel_factorised():
    # found by fuzzing: a Sweep over a box LCP with a singular PSD M (rank 4
    # of 7) descended into a singular block, and the run's next evaluation
    # met a kernel without a factor (an AssertionError escaped Sweep.solve)
    rng = np.random.default_rng(129)
    n, r = 7, 4
    A = rng.standard_normal((n, r))
    M = A @ A.T
    lo, up = -rng.uniform(0, 1, n), rng.uniform(0.1, 1, n)
    base = binlin.LCP(M, rng.standard_normal(n), lower=lo, upper=up)
    sweep = binlin.Sweep(base)
    for _ in range(4):
        q = rng.standard_normal(n) * 10.0 ** rng.uniform(-2, 2)
        cold = binlin.solve(base.with_q(q))
        step = sweep.solve(q=q)
        assert cold.success and step.success
        assert certify(base.with_q(q), step.z).ok


@pytest.mark.parametrize("max_iter", [60, 70])
def test_a_descent_cut_short_reports_the_iterate_of_its_own_choice(max_iter):
    # the run ended MAX_ITERATIONS with the iterate from before the descent
    # steps beside the branch choice they reached
    rng = np.random.default_rng(2)
    M = clustered_spd(50, rng, 1e-4)
    q = rng.standard_normal(50)
    sol = binlin.solve_lcp(M, q, method="factor", max_iter=max_iter)
    assert sol.status is binlin.Status.MAX_ITERATIONS and sol.iterations == max_iter
    assert "descent" in {r.rule for r in sol.trace}
    active = sol.state == ACTIVE
    assert np.abs((M @ sol.z + q)[active]).max() < 1e-10
    assert np.all(sol.z[~active] == 0.0)
