"""Three-branch zones (box LCPs) in the pivot engine.

Every kernel and policy is checked on box LCPs with a planted solution
against three independent references (see ``docs/box_zones.md``):

* the planted pair itself (unique for a P-matrix);
* the *doubled* one-sided LCP, each two-sided zone written as two
  complementarity rows, solved by the engine and, for small sizes, by
  enumerating every complementary basis (no pivoting rule involved);
* the QP with box constraints (symmetric positive definite ``M``), through
  ``binlin.qp`` with Clarabel and OSQP.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import binlin
from binlin.engine.driver import mis_specified
from binlin.engine.kernel import ACTIVE, LOWER, UPPER
from binlin.testing import (
    hidden_minkowski_matrix,
    pd_nonsym_matrix,
    spd_matrix,
    triangular_p_matrix,
)

METHODS = ("resolve", "storage", "schur", "factor", "auto")
POLICIES = ("safeguarded", "single")
MATRICES = {
    "spd": spd_matrix,
    "pd_nonsym": pd_nonsym_matrix,
    "triangular": triangular_p_matrix,
    "hidden_minkowski": hidden_minkowski_matrix,
}


# -- problem construction -------------------------------------------------------


def planted_box(
    M: np.ndarray,
    rng: np.random.Generator,
    *,
    kinds: str = "mixed",
    n_degenerate: int = 0,
    n_free: int = 0,
):
    """A box LCP on ``M`` with a planted solution.

    ``kinds``: ``"two"`` (every zone two-sided), ``"upper"`` (``l = -inf``,
    finite ``u``), or ``"mixed"`` (two-sided, one-sided lower, one-sided
    upper, at random). Each zone's branch is drawn from lower / interior /
    upper where its bounds allow; ``n_degenerate`` zones at a bound get
    ``w_i = 0`` (either neighbouring branch is then correct); the first
    ``n_free`` rows are equality rows. Returns ``(problem, z, w, state)``.
    """
    n = M.shape[0]
    lo = -rng.uniform(0.2, 2.0, n)
    up = rng.uniform(0.2, 2.0, n)
    if kinds == "upper":
        lo[:] = -np.inf
    elif kinds == "mixed":
        r = rng.random(n)
        lo[r < 0.25] = -np.inf
        up[(r >= 0.25) & (r < 0.5)] = np.inf
    elif kinds != "two":
        raise ValueError(kinds)
    free = np.zeros(n, dtype=bool)
    free[:n_free] = True
    state = np.zeros(n, dtype=np.int8)
    z = np.zeros(n)
    w = np.zeros(n)
    for i in range(n):
        if free[i]:
            z[i] = rng.uniform(-2.0, 2.0)
            continue
        options = [ACTIVE] + [LOWER] * bool(np.isfinite(lo[i])) + [UPPER] * bool(np.isfinite(up[i]))
        state[i] = rng.choice(options)
        if state[i] == ACTIVE:
            a = lo[i] if np.isfinite(lo[i]) else up[i] - 3.0
            b = up[i] if np.isfinite(up[i]) else lo[i] + 3.0
            z[i] = a + rng.uniform(0.1, 0.9) * (b - a)
        elif state[i] == LOWER:
            z[i], w[i] = lo[i], rng.uniform(0.5, 2.0)
        else:
            z[i], w[i] = up[i], -rng.uniform(0.5, 2.0)
    at_bound = np.flatnonzero(state != ACTIVE)
    degenerate = rng.choice(at_bound, size=min(n_degenerate, at_bound.size), replace=False)
    w[degenerate] = 0.0
    q = w - M @ z
    problem = binlin.LCP(
        M, q, free=free, lower=np.where(free, -np.inf, lo), upper=np.where(free, np.inf, up)
    )
    return problem, z, w, state


def doubled(problem: binlin.LCP):
    r"""The one-sided (M)LCP equivalent to a box LCP.

    Per row, substitute ``z_i = c_i + d_i y_i``: ``d_i = +1, c_i = l_i`` where
    ``l_i`` is finite (``y_i = z_i - l_i >= 0``), ``d_i = -1, c_i = u_i``
    where only ``u_i`` is finite (``y_i = u_i - z_i >= 0``), ``d_i = 1,
    c_i = 0`` on equality rows. Each two-sided zone ``i in B`` gets a second
    variable ``s_i = max(-w_i, 0) >= 0`` (the multiplier of its upper bound)
    with its own complementarity row ``t_i = u_i - z_i >= 0``. Then

        [ D(Mz+q) + E s ]   [ D M D   E ] [y]   [ D (M c + q) ]
        [ u_B - z_B     ] = [ -E'     0 ] [s] + [ (u - l)_B   ],

    ``E`` selecting the rows ``B``: ``y ⟂ D w + E s`` and ``s ⟂ t`` are two
    binary zones per two-sided row. Returns ``(doubled problem, d, c, B)``.
    """
    n = problem.n
    lo, up, free = problem.lower, problem.upper, problem.free
    d = np.where(np.isfinite(lo) | free, 1.0, -1.0)
    c = np.where(np.isfinite(lo), lo, np.where(np.isfinite(up), up, 0.0))
    c[free] = 0.0
    B = np.flatnonzero(np.isfinite(lo) & np.isfinite(up))
    M = problem.operator.to_dense()
    E = np.zeros((n, B.size))
    E[B, np.arange(B.size)] = 1.0
    M2 = np.block([[d[:, None] * M * d[None, :], E], [-E.T, np.zeros((B.size, B.size))]])
    q2 = np.concatenate([d * (M @ c + problem.q), (up - lo)[B]])
    free2 = np.concatenate([free, np.zeros(B.size, dtype=bool)])
    return binlin.LCP(M2, q2, free=free2), d, c, B


def to_doubled(z, w, d, c, B):
    """Map a box solution to the doubled problem's ``z``."""
    return np.concatenate([d * (z - c), np.maximum(-w[B], 0.0)])


def from_doubled(z2, d, c, n):
    return c + d * z2[:n]


def enumerate_lcp(problem: binlin.LCP, tol: float = 1e-9) -> list[np.ndarray]:
    """All solutions of a small one-sided (M)LCP at complementary bases
    (each subset of zones basic), by brute force: independent of any
    pivoting rule."""
    M = problem.operator.to_dense()
    q = problem.q
    n = problem.n
    zones = np.flatnonzero(~problem.free)
    found = []
    scale = max(1.0, float(np.abs(q).max()))
    for bits in itertools.product((False, True), repeat=zones.size):
        basic = problem.free.copy()
        basic[zones[np.array(bits, dtype=bool)]] = True
        A = np.flatnonzero(basic)
        z = np.zeros(n)
        if A.size:
            MA = M[np.ix_(A, A)]
            if abs(np.linalg.det(MA)) < 1e-12:
                continue
            z[A] = np.linalg.solve(MA, -q[A])
        w = M @ z + q
        c = ~problem.free
        if np.all(z[c] >= -tol * scale) and np.all(w[c] >= -tol * scale):
            if not any(np.allclose(z, f, atol=1e-8 * scale) for f in found):
                found.append(z)
    return found


def assert_close(a, b, rtol, what=""):
    scale = max(1.0, float(np.abs(b).max()))
    err = float(np.abs(np.asarray(a) - np.asarray(b)).max()) / scale
    assert err <= rtol, f"{what}: relative error {err:.2e} > {rtol:.0e}"


# -- every method, every matrix family -------------------------------------------


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("family", list(MATRICES))
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("policy", POLICIES)
def test_planted_box_every_method(method, policy, family, seed):
    rng = np.random.default_rng(1000 * seed + len(family))
    n = 4 + 3 * seed
    problem, z, w, state = planted_box(MATRICES[family](n, rng), rng, kinds="mixed")
    sol = binlin.solve(problem, method=method, policy=policy)
    assert sol.success, sol.summary()
    assert_close(sol.z, z, 1e-8, "z against the planted solution")
    assert_close(sol.w, w, 1e-8, "w against the planted solution")
    np.testing.assert_array_equal(sol.state, state)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("kinds", ["two", "upper", "mixed"])
def test_one_sided_and_free_rows(method, kinds):
    """One-sided boxes (``l = -inf``, finite ``u``) and equality rows."""
    for seed in range(3):
        rng = np.random.default_rng(seed)
        problem, z, w, state = planted_box(pd_nonsym_matrix(8, rng), rng, kinds=kinds, n_free=2)
        sol = binlin.solve(problem, method=method)
        assert sol.success, sol.summary()
        assert_close(sol.z, z, 1e-8, "z")
        np.testing.assert_array_equal(sol.state[~problem.free], state[~problem.free])
        assert np.all(sol.state[problem.free] == ACTIVE)


@pytest.mark.parametrize("method", METHODS)
def test_degenerate_zones_at_bounds(method):
    """Zones at a bound with ``w_i = 0``: either branch is correct; the
    engine must stop (not toggle them endlessly) with the planted ``z``."""
    for seed in range(4):
        rng = np.random.default_rng(50 + seed)
        problem, z, w, state = planted_box(
            spd_matrix(10, rng, 1e2), rng, kinds="two", n_degenerate=4
        )
        sol = binlin.solve(problem, method=method)
        assert sol.success, sol.summary()
        assert_close(sol.z, z, 1e-8, "z")
        nondeg = (w != 0.0) | (state == ACTIVE)
        np.testing.assert_array_equal(sol.state[nondeg], state[nondeg])


# -- reference (a): the doubled one-sided formulation ----------------------------


@pytest.mark.parametrize("family", list(MATRICES))
@pytest.mark.parametrize("seed", range(3))
def test_against_doubled_formulation(family, seed):
    rng = np.random.default_rng(seed + 7)
    problem, z, w, _ = planted_box(MATRICES[family](7, rng), rng, kinds="mixed", n_free=1)
    dbl, d, c, B = doubled(problem)
    box = binlin.solve(problem)
    assert box.success
    # the box solution, mapped, is a certified solution of the doubled LCP
    z2 = to_doubled(box.z, box.w, d, c, B)
    assert binlin.check_lcp(dbl, None, z2).ok
    # and the doubled LCP solved on its own maps back to the same z
    for method in ("factor", "resolve"):
        sol2 = binlin.solve(dbl, method=method)
        assert sol2.success, sol2.summary()
        assert_close(from_doubled(sol2.z, d, c, problem.n), box.z, 1e-8, f"doubled, {method}")


@pytest.mark.parametrize("family", ["spd", "triangular"])
@pytest.mark.parametrize("seed", range(3))
def test_doubled_enumeration_unique(family, seed):
    """Brute force over every complementary basis of the doubled LCP: for a
    P-matrix exactly one ``z`` results, and it is the engine's."""
    rng = np.random.default_rng(seed + 30)
    problem, z, _, _ = planted_box(MATRICES[family](4, rng), rng, kinds="mixed")
    dbl, d, c, _ = doubled(problem)
    sols = enumerate_lcp(dbl)
    assert len(sols) >= 1
    zs = [from_doubled(s, d, c, problem.n) for s in sols]
    for zz in zs:
        assert_close(zz, zs[0], 1e-8, "two different box solutions from the enumeration")
    for method in METHODS:
        assert_close(binlin.solve(problem, method=method).z, zs[0], 1e-8, method)


# -- reference (b): the QP with box constraints ----------------------------------


@pytest.mark.parametrize("solver,rtol", [("cvxpy-clarabel", 1e-6), ("osqp", 1e-5)])
@pytest.mark.parametrize("kinds", ["two", "mixed"])
@pytest.mark.parametrize("seed", range(3))
def test_against_box_qp(solver, rtol, kinds, seed):
    """``min 1/2 z'Mz + q'z`` over ``l <= z <= u`` has the box LCP as its
    KKT system when ``M`` is symmetric positive definite."""
    from binlin.qp import solve_qp

    rng = np.random.default_rng(seed + 100)
    problem, z, _, _ = planted_box(spd_matrix(9, rng, 1e2), rng, kinds=kinds)
    settings_ = (
        {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12}
        if solver == "cvxpy-clarabel"
        else {"eps_abs": 1e-11, "eps_rel": 1e-11, "max_iter": 100000, "polishing": True}
    )
    qp = solve_qp(problem, solver, **settings_)
    assert qp.solved, qp.status
    for method in METHODS:
        sol = binlin.solve(problem, method=method)
        assert sol.success
        assert_close(sol.z, qp.z, rtol, f"{method} against {solver}")


# -- the test vector and the transitions ------------------------------------------


def test_test_vector_rules():
    """``mis_specified`` on hand-made iterates: an interior zone beyond a
    bound moves to that bound, a zone at a bound with ``w`` of the wrong
    sign moves to the interior, and a degenerate zone stays."""
    p = binlin.LCP(np.eye(6), np.zeros(6), lower=[-1, -1, -1, -1, -1, -1], upper=[1, 1, 1, 1, 1, 1])
    state = np.array([ACTIVE, ACTIVE, LOWER, UPPER, LOWER, UPPER], dtype=np.int8)
    z = np.array([-1.5, 1.5, -1.0, 1.0, -1.0, 1.0])
    w = np.array([0.0, 0.0, -0.3, 0.3, 0.0, 0.0])
    idx, target = mis_specified(p, state, z, w, 1e-9)
    assert idx.tolist() == [0, 1, 2, 3]
    assert target.tolist() == [LOWER, UPPER, ACTIVE, ACTIVE]


@pytest.mark.parametrize("method", (*METHODS, "lemke"))
@pytest.mark.parametrize("q_scale", [1e-18, 1e-9, 1.0])
def test_solution_far_inside_its_boxes_is_certified(method, q_scale):
    """Zones strictly inside boxes ``[-1, 2]``, with ``q`` (and so ``z``) up
    to 18 orders smaller: the distance to a bound is of the size of the
    bound, not of ``z``, so the certificate must not read rounding of ``w``
    times that distance as a violation (it did, for ``q`` at 1e-18)."""
    rng = np.random.default_rng(3)
    M = spd_matrix(8, rng)
    z0 = rng.uniform(-0.5, 0.5, 8) * q_scale
    q = -M @ z0
    p = binlin.LCP(M, q, lower=np.full(8, -1.0), upper=np.r_[np.full(4, 2.0), np.full(4, np.inf)])
    sol = binlin.solve(p, method=method)
    assert sol.success, sol.status
    np.testing.assert_allclose(sol.z, z0, rtol=1e-9, atol=1e-12 * q_scale)
    # a real violation is still caught: w_0 = 1e-3 s_0 on an interior zone
    s = np.abs(M) @ np.abs(z0) + np.abs(q)
    z_bad = z0 + np.linalg.solve(M, 1e-3 * s[0] * (np.arange(8) == 0))
    cert = binlin.check_lcp(p, None, z_bad)
    assert not cert.ok and cert.rel_complementarity > 1e-5


def test_transition_through_interior():
    """A zone that must go from its lower to its upper bound passes through
    the interior (two pivots), which the trace records."""
    p = binlin.LCP([[1.0]], [-5.0], lower=[0.0], upper=[2.0])
    sol = binlin.solve(p, method="factor", init=np.array([False]))
    assert sol.success and sol.state.tolist() == [UPPER] and sol.z.tolist() == [2.0]
    assert sol.w[0] == -3.0
    assert [r.n_active for r in sol.trace] == [0, 1, 0]


@pytest.mark.parametrize("method", METHODS)
def test_warm_start_keeps_upper_states(method):
    rng = np.random.default_rng(5)
    problem, z, _, state = planted_box(spd_matrix(12, rng), rng, kinds="two")
    first = binlin.solve(problem, method=method)
    again = binlin.solve(problem, method=method, init=first)
    assert again.success and again.iterations == 0
    np.testing.assert_array_equal(again.state, state)


# -- properties ---------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 9),
    family=st.sampled_from(sorted(MATRICES)),
    kinds=st.sampled_from(["two", "upper", "mixed"]),
    n_degenerate=st.integers(0, 2),
    n_free=st.integers(0, 2),
)
def test_property_methods_agree_with_planted(seed, n, family, kinds, n_degenerate, n_free):
    rng = np.random.default_rng(seed)
    n_free = min(n_free, n - 1)
    problem, z, _, _ = planted_box(
        MATRICES[family](n, rng), rng, kinds=kinds, n_degenerate=n_degenerate, n_free=n_free
    )
    for method in METHODS:
        sol = binlin.solve(problem, method=method)
        assert sol.success, (method, sol.summary())
        assert sol.residuals().ok
        assert_close(sol.z, z, 1e-7, method)
        # the reported branch is consistent with z and w
        c = ~problem.free
        at_lo = c & (sol.state == LOWER)
        at_up = c & (sol.state == UPPER)
        assert np.all(sol.z[at_lo] == problem.lower[at_lo])
        assert np.all(sol.z[at_up] == problem.upper[at_up])


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 6),
    family=st.sampled_from(["spd", "pd_nonsym"]),
)
def test_property_doubled_round_trip(seed, n, family):
    rng = np.random.default_rng(seed)
    problem, _, _, _ = planted_box(MATRICES[family](n, rng), rng, kinds="mixed")
    dbl, d, c, B = doubled(problem)
    box = binlin.solve(problem)
    assert binlin.check_lcp(dbl, None, to_doubled(box.z, box.w, d, c, B)).ok
    sol2 = binlin.solve(dbl)
    assert sol2.success
    assert_close(from_doubled(sol2.z, d, c, n), box.z, 1e-7, "doubled")


@pytest.mark.parametrize("method", ["lemke", "auto"])
@pytest.mark.parametrize("units", ["scaled 1e-8", "scaled 1e12", "rows 1e8 apart"])
def test_box_problems_in_any_units_give_the_planted_answer(method, units):
    # Lemke's reduction couples each box row to its upper-bound multiplier;
    # with a coupling of 1 beside a row of M in units of 1e-8, Lemke lost
    # its basis on every one of these (and auto failed where the factor
    # kernel refused the block): the coupling is now on the row's scale
    for seed in range(6):
        rng = np.random.default_rng(seed)
        M = pd_nonsym_matrix(30, rng)
        p0, z0, _, _ = planted_box(M, rng, kinds="two")
        a = {"scaled 1e-8": 1e-8, "scaled 1e12": 1e12}.get(units, 1.0)
        d = 10.0 ** rng.uniform(-8, 0, 30) if units == "rows 1e8 apart" else np.ones(30)
        p = binlin.LCP(
            a * d[:, None] * M * d[None, :],
            d * p0.q,
            lower=p0.lower / (a * d),
            upper=p0.upper / (a * d),
        )
        sol = binlin.solve(p, method=method)
        assert sol.success, (seed, sol.status)
        np.testing.assert_allclose(sol.z * a * d, z0, rtol=1e-8, atol=1e-10)
