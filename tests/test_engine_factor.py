"""The default (factor) kernel and its updated factorisation.

* :class:`ActiveSetFactor` agrees with a fresh dense solve of ``M(A, A)``
  after long random sequences of zones entering and leaving (Cholesky base
  with block appends and capacitance updates, bordered contact form, LU base
  for non-symmetric P-matrices);
* the driver's trace (toggled sets, energy per iteration) with the updating
  kernel is identical to the trace with a kernel that refactorises at every
  iteration, and to the paper's full re-solve (section 2);
* singular active blocks are still reported;
* load sweeps (:class:`binlin.engine.sequence.Sweep`) give verified solutions
  equal to cold solves.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import binlin
from binlin import testing as T
from binlin.engine import driver
from binlin.engine.factor import FactorKernel, solve_active_set
from binlin.engine.fresh import FreshFactor
from binlin.engine.kernel import ACTIVE, LOWER, SingularBlock
from binlin.engine.linalg import cancels
from binlin.engine.policies import SafeguardedBlockPolicy
from binlin.engine.sequence import Sweep
from binlin.engine.updating import ActiveSetFactor
from binlin.operators import BorderedOperator, DenseOperator


# -- problem families ---------------------------------------------------------
def spd_matrix(rng: np.random.Generator, n: int) -> np.ndarray:
    G = rng.standard_normal((n, n))
    return G @ G.T / n + 0.5 * np.eye(n)


def flamant_w(n: int) -> np.ndarray:
    """Influence matrix of a line contact (the paper's eq. 49, unit modulus),
    with an arbitrary datum added (the paper's constant k)."""
    x = np.linspace(-1.0, 1.0, n)
    a = (x[1] - x[0]) / 2

    def g(t):
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(t == 0, 0.0, t * np.log((t / a) ** 2))

    d = x[:, None] - x[None, :]
    W = -(g(d + a) - g(d - a)) / (2 * np.pi * a)
    return W - W.min() + 0.1


def contact_problem(n: int, fraction: float) -> binlin.LCP:
    """Hertz-like line contact in the bordered form of eq. 9: a parabolic gap
    and the load that gives contact over about ``fraction`` of the zones."""
    x = np.linspace(-1.0, 1.0, n)
    F = np.pi * fraction**2 / 4
    op = BorderedOperator(DenseOperator(flamant_w(n), symmetric=True), np.ones((n, 1)))
    return binlin.LCP(op, np.concatenate([x**2 / 2, [-F]]), free=[n])


def pd_nonsymmetric(rng: np.random.Generator, n: int) -> np.ndarray:
    """Positive definite (hence P), not symmetric."""
    S = rng.standard_normal((n, n))
    return spd_matrix(rng, n) + 0.5 * (S - S.T)


def known_solution_q(rng: np.random.Generator, M: np.ndarray, fraction: float) -> np.ndarray:
    n = M.shape[0]
    act = rng.random(n) < fraction
    z = np.where(act, rng.uniform(0.5, 1.5, n), 0.0)
    w = np.where(act, 0.0, rng.uniform(0.1, 1.0, n))
    return w - M @ z


def dense(problem: binlin.LCP) -> np.ndarray:
    return problem.operator.to_dense()


# -- the updated factorisation against fresh solves ---------------------------
def _random_walk(rng, n, free, steps, max_change):
    active = rng.random(n) < 0.5
    active[free] = True
    for _ in range(steps):
        k = int(rng.integers(1, max_change + 1))
        flip = rng.choice(np.flatnonzero(~free), size=k, replace=False)
        active = active.copy()
        active[flip] ^= True
        yield active


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("family", ["spd", "bordered", "nonsymmetric"])
@pytest.mark.parametrize("max_change", [1, 3, 40])
@pytest.mark.parametrize("rhs", ["random", "fixed", "matrix"])
def test_updated_factor_matches_fresh_solve(family, seed, max_change, rhs):
    """``fixed``: the right-hand side is the restriction of one vector, as
    ``-q`` is in the engine, so the cached forward substitution is reused;
    ``matrix``: three right-hand sides at once (the removal chain's)."""
    rng = np.random.default_rng(seed)
    n = 60
    if family == "spd":
        M, free = spd_matrix(rng, n), np.zeros(n, bool)
    elif family == "bordered":
        p = contact_problem(n - 1, 0.5)
        M, free = dense(p), p.free.copy()
    else:
        M, free = pd_nonsymmetric(rng, n), np.zeros(n, bool)
    op = DenseOperator(M)
    f = ActiveSetFactor(op, op.symmetric, free)
    f.priority = rng.permutation(n).astype(float)
    r_all = rng.standard_normal(n)
    kinds = set()
    spare = False  # solved with the leading block of a larger buffer
    for active in _random_walk(rng, n, free, steps=80, max_change=max_change):
        f.update(active)
        kinds.add((f._kind, f.fresh))
        if f._kind == "cholesky":  # the Gram matrix of G, kept by updates
            np.testing.assert_allclose(f._GtG, f._G.T @ f._G, rtol=1e-10, atol=1e-12)
        spare |= f._kind == "cholesky" and f._U.shape[0] > f._base.size
        A = np.flatnonzero(active)
        shape = (A.size, 3) if rhs == "matrix" else A.size
        r = r_all[A] if rhs == "fixed" else rng.standard_normal(shape)
        x = f.solve(r)
        assert x.shape == r.shape
        ref = np.linalg.solve(M[np.ix_(A, A)], r)
        assert np.abs(x - ref).max() <= 1e-8 * max(1.0, np.abs(ref).max())
        # a block of the inverse without its other columns (the removal chain's)
        # (twice: the second set reuses the first's columns, in another order)
        inv = np.linalg.inv(M[np.ix_(A, A)])
        for size in (4, 9):
            R = rng.choice(A.size, size=min(A.size, size), replace=False)
            G = inv[np.ix_(R, R)]
            assert np.abs(f.inverse_block(R) - G).max() <= 1e-8 * max(1.0, np.abs(G).max())
    assert f.updates > 0  # the updates were exercised, not only refactorisations
    if family != "nonsymmetric":
        assert ("cholesky", False) in kinds
        assert spare
    else:
        assert {k for k, _ in kinds} == {"lu"}


def test_block_append_is_used_and_exact():
    rng = np.random.default_rng(7)
    n = 200
    M = spd_matrix(rng, n)
    f = ActiveSetFactor(DenseOperator(M), True, np.zeros(n, bool))
    active = np.zeros(n, bool)
    active[:80] = True
    f.update(active)
    active = active.copy()
    active[80:120] = True  # many entering zones: a block Cholesky append
    active[5] = False  # one leaving zone near the start: a capacitance column
    f.update(active)
    # the reset is one append onto an empty base; the update a second one
    assert f.appends == 2 and f.refactorizations == 1 and f.change_size == 1
    A = np.flatnonzero(active)
    r = rng.standard_normal(A.size)
    assert np.allclose(f.solve(r), np.linalg.solve(M[np.ix_(A, A)], r), rtol=1e-10, atol=1e-12)
    # zones that were appended last leave: the factor is cut, no capacitance
    active = active.copy()
    active[115:120] = False
    f.update(active)
    assert f.refactorizations == 1 and f.change_size == 1 and f._base.size == 120 - 5
    A = np.flatnonzero(active)
    r = rng.standard_normal(A.size)
    assert np.allclose(f.solve(r), np.linalg.solve(M[np.ix_(A, A)], r), rtol=1e-10, atol=1e-12)
    # most of the base leaves at once (zone 5, in the part kept, is active
    # again): after the cut the buffer's memory is given back
    active = np.zeros(n, bool)
    active[:10] = True
    f.update(active)
    assert f._base.size == 10 and f._U.shape[0] <= 2 * 10 + 64
    r = rng.standard_normal(10)
    assert np.allclose(f.solve(r), np.linalg.solve(M[:10, :10], r), rtol=1e-10, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 25), bordered=st.booleans())
def test_property_any_walk_matches(seed, n, bordered):
    rng = np.random.default_rng(seed)
    if bordered:
        p = contact_problem(n, 0.5)
        M, free = dense(p), p.free.copy()
    else:
        M, free = spd_matrix(rng, n), np.zeros(n, bool)
    f = ActiveSetFactor(DenseOperator(M, symmetric=True), True, free)
    N = M.shape[0]
    for active in _random_walk(rng, N, free, steps=15, max_change=max(1, n // 3)):
        if bordered and not active[~free].any():
            # only the equality row: M(A, A) = [0] is singular, and is reported
            with pytest.raises(SingularBlock):
                f.update(active)
            continue
        f.update(active)
        A = np.flatnonzero(active)
        r = rng.standard_normal(A.size)
        if A.size:
            ref = np.linalg.solve(M[np.ix_(A, A)], r)
            assert np.allclose(f.solve(r), ref, rtol=1e-8, atol=1e-10 * max(1.0, np.abs(ref).max()))


# -- singular blocks ----------------------------------------------------------
def test_singular_block_detected_by_update():
    M = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 2.0]])
    f = ActiveSetFactor(DenseOperator(M), True, np.zeros(3, bool))
    f.update(np.array([True, False, True]))
    with pytest.raises(SingularBlock):
        f.update(np.array([True, True, True]))


@pytest.mark.parametrize("method", ["auto", "factor"])
def test_singular_active_set_reported(method):
    # a singular start gives way to other starts and single pivots: solved
    M = np.array([[1.0, 1.0], [1.0, 1.0]])
    sol = binlin.solve_lcp(M, [-1.0, -1.0], method=method, init=[0, 1])
    assert sol.success and binlin.check_lcp(M, [-1.0, -1.0], sol.z).ok
    # every non-empty block singular and no solution: reported, never success
    Z = np.zeros((2, 2))
    sol = binlin.solve_lcp(Z, [-1.0, -1.0], method=method)
    assert not sol.success
    # the pivoting meets only singular blocks; y = (1, 1) then proves that
    # there is no solution (M' y = 0, q' y < 0), whichever method ran
    assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility.ok


@pytest.mark.parametrize("family", ["spd", "bordered", "bordered-SI", "nonsymmetric", "indefinite"])
def test_fresh_factor_matches_dense_solve(family):
    # the small block's factor (FreshFactor): solves and blocks of the inverse
    # against a dense solve of M(A, A), on a random walk of active sets; the
    # bordered form in SI units (W ~ 1e-11 m/Pa beside the border's ones) is
    # the case an LU of the whole bordered block gets wrong
    rng = np.random.default_rng(5)
    n = 40
    if family.startswith("bordered"):
        p = contact_problem(n - 1, 0.5)
        M, free = dense(p), p.free.copy()
        if family == "bordered-SI":
            M[: n - 1, : n - 1] *= 1e-11
    elif family == "spd":
        M, free = spd_matrix(rng, n), np.zeros(n, bool)
    elif family == "indefinite":  # symmetric, not positive definite: LU
        M, free = spd_matrix(rng, n) - 0.8 * np.eye(n), np.zeros(n, bool)
    else:
        M, free = pd_nonsymmetric(rng, n), np.zeros(n, bool)
    op = DenseOperator(M)
    f = FreshFactor(op, op.symmetric, free)
    walks = 0
    for active in _random_walk(rng, n, free, steps=30, max_change=4):
        A = np.flatnonzero(active)
        B = M[np.ix_(A, A)]
        if np.linalg.cond(B) > 1e12:
            continue
        f.update(active)
        walks += 1
        for r in (rng.standard_normal(A.size), rng.standard_normal((A.size, 3))):
            ref = np.linalg.solve(B, r)
            np.testing.assert_allclose(f.solve(r), ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())
        R = rng.choice(A.size, size=min(A.size, 5), replace=False)
        G = np.linalg.inv(B)[np.ix_(R, R)]
        np.testing.assert_allclose(f.inverse_block(R), G, rtol=1e-8, atol=1e-10 * np.abs(G).max())
    assert walks > 10 and f.refactorizations == walks


@pytest.mark.parametrize("factor_cls", [ActiveSetFactor, FreshFactor])
def test_singular_bordered_block(factor_cls):
    # two identical zones in contact with the equality row: W(A, A) singular
    W = np.ones((2, 2))
    op = BorderedOperator(DenseOperator(W), np.ones((2, 1)))
    f = factor_cls(op, True, np.array([False, False, True]))
    with pytest.raises(SingularBlock):
        f.update(np.array([True, True, True]))


@pytest.mark.parametrize("unit", [1e-9, 1.0, 1e9])
def test_cancels_is_relative_to_the_terms(unit):
    # a diagonal entry far below its terms has cancelled; the same entry
    # beside terms of its own size has not, in any units
    big, small = np.array([1.0, 1.0]) * unit, np.array([1.0, 1e-14]) * unit
    assert cancels(small, big)
    assert not cancels(small, small)
    assert not cancels(-big, big)  # the sign does not matter (a bordered S < 0)
    assert not cancels(np.empty(0), np.empty(0))


@pytest.mark.parametrize("factor_cls", [ActiveSetFactor, FreshFactor])
@pytest.mark.parametrize("unit", [1.0, 1e6])
def test_dependent_equality_row_is_singular(factor_cls, unit):
    # an equality row that is a combination of the active zones' rows: its
    # Schur complement cancels to a rounding error, which is well
    # conditioned as a 1 x 1 matrix and was once accepted (the row in other
    # units, ``unit``, must not matter)
    rng = np.random.default_rng(4)
    k = 12
    A = spd_matrix(rng, k)
    c = rng.standard_normal(k)
    a = A @ c  # the equality row's coupling: the row is c' times the zones' rows
    M = np.zeros((k + 1, k + 1))
    M[:k, :k], M[:k, k], M[k, :k], M[k, k] = A, a, a, c @ a
    M[k] *= unit
    M[:, k] *= unit
    free = np.zeros(k + 1, bool)
    free[k] = True
    f = factor_cls(DenseOperator(M, symmetric=True), True, free)
    with pytest.raises(SingularBlock):
        f.update(np.ones(k + 1, bool))


# -- traces identical to refactorising ------------------------------------------
class RefactorKernel(FactorKernel):
    """Reference: the same kernel, refactorised from scratch at every step."""

    name = "refactor"

    def _flip(self, idx, old):
        self.factor.reset(self.state == ACTIVE)


def _trace(problem, kernel_cls, init=None):
    state = binlin.engine.initial.default_state(problem) if init is None else init
    out = driver._pivot_solve(problem, kernel_cls, state, 1e-9, 10_000, SafeguardedBlockPolicy(3))
    status, z, _, _, trace, _ = out
    return status, z, trace


def _families():
    rng = np.random.default_rng(11)
    for fraction in (0.1, 0.5, 0.9):
        yield f"contact-{fraction}", contact_problem(150, fraction)
    for fraction in (0.2, 0.6):
        M = spd_matrix(rng, 120)
        yield f"spd-{fraction}", binlin.LCP(M, known_solution_q(rng, M, fraction))
        N = pd_nonsymmetric(rng, 100)
        yield f"nonsym-{fraction}", binlin.LCP(N, known_solution_q(rng, N, fraction))


@pytest.mark.parametrize("name,problem", list(_families()), ids=[n for n, _ in _families()])
def test_trace_identical_to_refactoring(name, problem):
    s1, z1, t1 = _trace(problem, FactorKernel)
    s2, z2, t2 = _trace(problem, RefactorKernel)
    assert s1 is s2 is binlin.Status.SOLVED
    assert len(t1) == len(t2) and len(t1) >= 2
    for a, b in zip(t1, t2, strict=True):
        assert np.array_equal(a.toggled, b.toggled)
        assert a.n_active == b.n_active
        if a.energy is not None:
            assert a.energy == pytest.approx(b.energy, rel=1e-10, abs=1e-14)
    assert np.allclose(z1, z2, rtol=1e-9, atol=1e-12)


class UpdatedOnly(FactorKernel):
    FRESH_MAX = 0


class FreshOnly(FactorKernel):
    FRESH_MAX = 10**9


class FreshBelow40(FactorKernel):
    FRESH_MAX = 40


@pytest.mark.parametrize("name,problem", list(_families()), ids=[n for n, _ in _families()])
def test_fresh_and_updated_factors_take_the_same_steps(name, problem):
    # the kernel factorises small blocks afresh and updates large ones: the
    # steps and iterates are the same whichever it uses, and when the active
    # block crosses FRESH_MAX it moves between the two
    runs = {}
    for cls in (UpdatedOnly, FreshOnly, FreshBelow40):
        state = binlin.engine.initial.default_state(problem)
        kernel = cls(problem)
        used = set()
        follow = kernel._follow

        def spy(follow=follow, kernel=kernel, used=used):
            follow()
            used.add(type(kernel.factor).__name__)

        kernel._follow = spy
        runs[cls] = (
            driver._pivot_solve(
                problem, cls, state, 1e-9, 10_000, SafeguardedBlockPolicy(3), kernel=kernel
            ),
            used,
        )
    (ref, _), (fresh, used_f), (mixed, used_m) = runs.values()
    assert runs[UpdatedOnly][1] == {"ActiveSetFactor"} and used_f == {"FreshFactor"}
    sizes = [r.n_active for r in mixed[4]]
    if min(sizes) <= 40 < max(sizes):
        assert used_m == {"ActiveSetFactor", "FreshFactor"}
    for out in (fresh, mixed):
        assert out[0] is ref[0] is binlin.Status.SOLVED
        assert [r.toggled.tolist() for r in out[4]] == [r.toggled.tolist() for r in ref[4]]
        np.testing.assert_allclose(out[1], ref[1], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("policy", ["safeguarded", "damped"])
@pytest.mark.parametrize("name,problem", list(_families()), ids=[n for n, _ in _families()])
def test_kernels_agree(name, problem, policy):
    # under one policy every kernel takes the same steps (the kernel only
    # computes iterates; the policy alone chooses the zones), except that the
    # damped policy's removal chains need a kernel that can solve with the
    # active block (the factor kernel): there the paper's kernels are the
    # reference for the answer only
    methods = ("auto", "factor", "resolve", "storage")
    sols = {m: binlin.solve(problem, method=m, policy=policy) for m in methods}
    ref = sols["resolve"] if policy == "safeguarded" else sols["factor"]
    if policy == "damped":
        for m in ("resolve", "storage"):
            assert sols[m].success
            scale = max(1.0, np.abs(ref.z).max())
            np.testing.assert_allclose(sols[m].z, ref.z, rtol=1e-8, atol=1e-10 * scale)
        sols = {m: sols[m] for m in ("auto", "factor")}
    assert all(s.success for s in sols.values())
    for m, s in sols.items():
        assert [len(r.toggled) for r in s.trace] == [len(r.toggled) for r in ref.trace], m
        assert np.allclose(s.z, ref.z, rtol=1e-8, atol=1e-10 * max(1.0, np.abs(ref.z).max())), m
    # the solution is checked independently of binlin's own certificate
    M, q = dense(problem), problem.q
    z, w = sols["auto"].z, dense(problem) @ sols["auto"].z + q
    c = ~problem.free
    scale = np.abs(q).max() + np.abs(M).sum(axis=1).max() * np.abs(z).max()
    assert z[c].min() >= -1e-9 * np.abs(z).max()
    assert w[c].min() >= -1e-9 * scale
    assert np.abs(z[c] * w[c]).max() <= 1e-9 * scale * np.abs(z).max()
    assert np.abs(w[problem.free]).max(initial=0.0) <= 1e-9 * scale


def test_final_resolve_reuses_kernel_factor():
    problem = contact_problem(120, 0.6)
    kernel = FactorKernel(problem)
    kernel.FRESH_MAX = 0  # the block-updated factor, even for this small block
    state = binlin.engine.initial.default_state(problem)
    kernel.start(state)
    act = np.flatnonzero((kernel.state == ACTIVE) & ~problem.free)
    deep = act[
        np.argsort(problem.q[act])[:2]
    ]  # first in the base: kept there with a capacitance column
    kernel.flip(deep, np.array([LOWER, LOWER], dtype=np.int8))
    z1, w1 = solve_active_set(problem, kernel.state, refine_steps=2, kernel=kernel)
    z2, w2 = solve_active_set(problem, kernel.state, refine_steps=2)
    assert not kernel.factor.fresh  # the reused factor is an updated one
    assert np.allclose(z1, z2, rtol=1e-13, atol=1e-15)
    assert np.allclose(w1, w2, rtol=1e-12, atol=1e-14)
    # residual=True: the same z and w = M z + q as computed (the active rows
    # hold the residual of the solve instead of zero)
    z3, w3 = solve_active_set(problem, kernel.state, refine_steps=2, kernel=kernel, residual=True)
    assert np.array_equal(z3, z1)
    assert np.array_equal(w3, problem.operator.matvec(z3) + problem.q)
    act = kernel.state == ACTIVE
    assert np.array_equal(w3[~act], w1[~act]) and np.all(w1[act] == 0.0)
    assert np.abs(w3[act]).max() < 1e-12 * np.abs(problem.q).max()


# -- sweeps -----------------------------------------------------------------
@pytest.mark.parametrize("updated", [False, True])
@pytest.mark.parametrize("family", ["contact", "spd"])
def test_sweep_matches_cold_solves(family, updated):
    rng = np.random.default_rng(3)
    if family == "contact":
        p0 = contact_problem(200, 0.1)
        qs = [np.concatenate([p0.q[:-1], [-np.pi * a**2 / 4]]) for a in np.linspace(0.1, 0.9, 12)]
        qs += qs[::-1][1:]  # load then unload: zones enter, then leave
    else:
        M = spd_matrix(rng, 150)
        q0 = known_solution_q(rng, M, 0.4)
        p0 = binlin.LCP(M, q0)
        d = rng.standard_normal(150)
        qs = [q0 + 0.03 * s * d for s in range(10)]  # a smooth sweep along d
    sweep = Sweep(p0)
    if updated:  # every block updated, none factorised afresh
        sweep.kernel.FRESH_MAX = 0
    for q in qs:
        warm = sweep.solve(q)
        cold = binlin.solve(p0.with_q(q))
        assert warm.success and cold.success
        assert np.array_equal(warm.active, cold.active)
        assert np.allclose(warm.z, cold.z, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(cold.z).max()))
    if updated:  # the factorisation was carried between steps
        counts = sweep.kernel.factor_counts
        assert counts["fresh"] == 0 and counts["refactorizations"] < len(qs)


def test_sweep_rejects_another_operator():
    p = contact_problem(20, 0.5)
    sweep = Sweep(p)
    other = contact_problem(20, 0.5)
    with pytest.raises(binlin.ProblemError):
        sweep.solve(problem=other)
    with pytest.raises(binlin.ParameterError):
        sweep.solve()


# -- the dense operator's product on a support of a few runs -----------------
@pytest.mark.parametrize("symmetric", [True, False])
@pytest.mark.parametrize("support", ["runs", "scattered", "tiny", "full"])
def test_dense_matvec_on_support(symmetric, support):
    rng = np.random.default_rng(5)
    n = 300
    M = spd_matrix(rng, n) if symmetric else rng.standard_normal((n, n))
    x = np.zeros(n)
    if support == "runs":
        x[20:90] = rng.standard_normal(70)
        x[200:203] = 1.0
    elif support == "scattered":
        idx = rng.choice(n, 100, replace=False)
        x[idx] = rng.standard_normal(100)
    elif support == "tiny":
        x[[3, 150]] = [1.0, -2.0]
    else:
        x = rng.standard_normal(n)
    op = DenseOperator(M)
    assert op.symmetric is symmetric
    assert np.allclose(op.matvec(x), M @ x, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("fraction", [0.1, 0.4, 0.8])
@pytest.mark.parametrize("seed", range(3))
def test_removal_chain_predicts_the_next_iterate(fraction, seed):
    # from a superset of the contact band, the chain's prediction of z after
    # the release is the iterate the kernel then computes, so the zones it
    # adds are exactly those that this iterate puts below zero
    from binlin.engine.initial import bound_state
    from binlin.scale import zone_scale

    n = 300
    pl = T.bordered_contact_planted(n, np.random.default_rng(seed), fraction=fraction)
    p = pl.problem
    lo, hi = np.flatnonzero(pl.active[:n])[[0, -1]]
    state = bound_state(p)
    state[max(0, lo - 25) : min(n, hi + 26)] = ACTIVE  # the band and 25 zones each side
    kernel = FactorKernel(p)
    kernel.CHAIN_SOLVES = np.inf  # no budget: the chain runs to its end
    kernel.start(state)
    z, _ = kernel.evaluate()
    tz = 1e-9 * zone_scale(p, z)
    leave = np.flatnonzero((kernel.state == ACTIVE) & ~p.free & (z < -tz))
    assert leave.size
    leave = leave[: FactorKernel.CHAIN_FROM]  # chains start from short releases
    R, new = kernel.removal_chain(leave, np.full(leave.size, -1, np.int8), z, tz)
    assert set(leave) <= set(R) and np.all(new == -1)
    kernel.flip(R, new)
    z2, _ = kernel.evaluate()
    act = (kernel.state == ACTIVE) & ~p.free
    if R.size < leave.size + FactorKernel.CHAIN_MAX:
        assert z2[act].min() >= -tz  # nothing left to release
    # the chain only removes: every zone of R was active, the rest stays
    assert np.all(state[R] == ACTIVE)


def test_removal_chain_stops_at_its_budget():
    # a chain whose columns of G would cost more than its budget of solves
    # is not followed: the release is returned as it came
    from binlin.engine.initial import bound_state

    pl = T.bordered_contact_planted(300, np.random.default_rng(0), fraction=0.4)
    p = pl.problem
    lo, hi = np.flatnonzero(pl.active[:300])[[0, -1]]
    state = bound_state(p)
    state[max(0, lo - 25) : min(300, hi + 26)] = ACTIVE
    chains = []
    for budget in (np.inf, 0):
        kernel = FactorKernel(p)
        kernel.CHAIN_SOLVES = budget
        kernel.CHAIN_FLOOR = 0
        kernel.start(state)
        z, _ = kernel.evaluate()
        leave = np.flatnonzero((kernel.state == ACTIVE) & ~p.free & (z < 0))[:4]
        new = np.full(leave.size, -1, np.int8)
        chains.append(kernel.removal_chain(leave, new, z, 0.0))
    assert chains[0][0].size > leave.size
    R, target = chains[1]
    np.testing.assert_array_equal(R, leave)
    np.testing.assert_array_equal(target, new)


def test_removal_chains_shorten_the_tail_of_single_releases():
    from binlin.engine.policies import DampedBlockPolicy

    class NoChain(DampedBlockPolicy):
        chain_removals = False

    pl = T.bordered_contact_planted(1000, np.random.default_rng(0), fraction=0.3)
    with_chain = binlin.solve(pl.problem)
    without = binlin.solve(pl.problem, policy=NoChain())
    assert with_chain.success and without.success
    np.testing.assert_array_equal(with_chain.active, without.active)
    assert with_chain.iterations < without.iterations
