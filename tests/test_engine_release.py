"""Zones taken as degenerate whose release, or entering, would not be
(:mod:`binlin.engine.release`): flagged when the ``w`` of their release (the
``z`` of their entering) is beyond the tolerance and their sign beyond
rounding, and a diode ladder of resistors over 21 decades is never
certified with such a zone."""

from __future__ import annotations

import numpy as np
import pytest

import binlin
from binlin.engine.kernel import ACTIVE, LOWER, UPPER, wrong_sign
from binlin.engine.release import hidden_entries, hidden_releases


def _all_active(z0: float, seed: int = 0) -> tuple[binlin.LCP, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    B = rng.standard_normal((6, 6))
    M = B @ B.T / 6 + 0.5 * np.eye(6)
    z = rng.uniform(0.5, 1.5, 6)
    z[0] = z0
    problem = binlin.LCP(M, -M @ z)
    return problem, np.full(6, ACTIVE, dtype=np.int8), z


def test_a_zone_beyond_its_bound_whose_release_moves_w_is_flagged():
    problem, state, z = _all_active(-1e-6)
    rows, to = hidden_releases(problem, state, z, tol=1e-9)
    assert rows.tolist() == [0] and to.tolist() == [LOWER]


@pytest.mark.parametrize("z0", [0.0, 1e-3, -1e-19])
def test_zones_inside_their_bounds_or_beyond_only_by_rounding_are_not(z0):
    problem, state, z = _all_active(z0)
    rows, _ = hidden_releases(problem, state, z, tol=1e-9)
    assert rows.size == 0


def test_a_release_whose_w_is_within_the_tolerance_is_not_flagged():
    problem, state, z = _all_active(-1e-14)  # w of its release about 1e-14: degenerate
    rows, _ = hidden_releases(problem, state, z, tol=1e-9)
    assert rows.size == 0


def _ladder(seed: int, stages: int = 150) -> str:
    """Resistors log-uniform over 1e-6 .. 1e15 ohm, ideal diodes to biased
    nodes on 60 % of the stages (an audit's ill-conditioned circuit)."""
    rng = np.random.default_rng(seed)
    lines = ["ladder", "V0 n0 0 5"]
    for k in range(stages):
        lines.append(f"R{k} n{k} n{k + 1} {10 ** rng.uniform(-6, 15):.6e}")
        lines.append(f"RG{k} n{k + 1} 0 {10 ** rng.uniform(-6, 15):.6e}")
        if rng.random() < 0.6:
            vs = rng.uniform(-3, 3)
            a, c = (f"n{k + 1}", f"b{k}") if rng.random() < 0.5 else (f"b{k}", f"n{k + 1}")
            lines.append(f"D{k} {a} {c} DM")
            lines.append(f"VB{k} b{k} 0 {vs:.6f}")
    lines += [".model DM D(VF=0.6 RON=0)", ".end"]
    return "\n".join(lines)


@pytest.mark.parametrize("seed", [2, 3, 15])
def test_an_ill_conditioned_ladder_is_not_certified_on_a_wrong_diode(seed):
    # seeds 3 and 15 were certified with diode currents of -3.9e-4 and
    # -4.4e-7 A whose release moves the diode's voltage by 3.1 and 4.7 V
    # (the other branch, by an exact re-solve); seed 2 once the blocks were
    # judged equilibrated. Whatever binlin reports, no certified answer may
    # keep such a diode: checked here with a dense inverse of the block
    from binlin.circuits import Circuit

    problem = Circuit.from_netlist(_ladder(seed))._build_lcp()
    sol = binlin.solve(problem)
    if not sol.success:
        assert sol.status is binlin.Status.SINGULAR
        return
    M = problem.operator.to_dense()
    A = np.flatnonzero(sol.state == ACTIVE)
    G = np.linalg.inv(M[np.ix_(A, A)])
    zones = np.flatnonzero(sol.active & ~problem.free)
    for i in zones[sol.z[zones] < 0]:
        k = int(np.searchsorted(A, i))
        released = -sol.z[i] / G[k, k]
        terms = np.abs(M[i]) @ np.abs(sol.z) + abs(problem.q[i])
        assert not (G[k, k] > 0 and released > 1e-6 * terms), (i, sol.z[i], released)


def _near_twins(eps_w: float, delta: float = 1e-7) -> tuple[binlin.LCP, np.ndarray, np.ndarray]:
    """Two zones with nearly equal columns (``M_01 = 1 - delta``): zone 0
    active with ``z_0 = 1``, zone 1 at its bound with ``w_1 = -eps_w``. Its
    entering moves ``z_1`` by ``eps_w / S_11``, ``S_11 = 1 - (1 - delta)^2``."""
    M = np.array([[1.0, 1.0 - delta], [1.0 - delta, 1.0]])
    q = np.array([-1.0, -(1.0 - delta) - eps_w])
    z = np.array([1.0, 0.0])
    return binlin.LCP(M, q), np.array([ACTIVE, LOWER], dtype=np.int8), z


def test_a_zone_whose_entering_moves_z_is_flagged():
    problem, state, z = _near_twins(1e-10)  # within tol 1e-9 of its row (2), beyond rounding
    w = problem.operator.matvec(z) + problem.q
    assert -2e-9 < w[1] < 0
    assert hidden_entries(problem, state, z, w, tol=1e-9).tolist() == [1]


@pytest.mark.parametrize("eps_w", [0.0, -1e-10, 1e-20])
def test_zones_with_the_right_sign_or_wrong_only_by_rounding_are_not(eps_w):
    problem, state, z = _near_twins(eps_w)
    w = problem.operator.matvec(z) + problem.q
    assert hidden_entries(problem, state, z, w, tol=1e-9).size == 0


def test_an_entering_whose_z_is_within_the_tolerance_is_not_flagged():
    # S_11 = 1 (independent columns): entering moves z_1 by 1e-10 only
    M = np.eye(2)
    problem = binlin.LCP(M, np.array([-1.0, -1e-10]))
    state = np.array([ACTIVE, LOWER], dtype=np.int8)
    z = np.array([1.0, 0.0])
    w = problem.operator.matvec(z) + problem.q
    assert hidden_entries(problem, state, z, w, tol=1e-9).size == 0


@pytest.mark.parametrize("method", ["auto", "factor", "resolve", "storage", "schur"])
def test_the_solve_enters_a_zone_the_tolerance_would_hide(method):
    # from zone 0 alone, zone 1's gap is -1e-10: within the tolerance, while
    # the exact answer gives it z_1 = 5e-4 (and z_0 = 1 - 5e-4)
    problem, _, _ = _near_twins(1e-10)
    exact = np.linalg.solve(problem.operator.to_dense(), -problem.q)
    assert exact.min() > 4e-4
    sol = binlin.solve(problem, method=method, init=[0])
    assert sol.success, sol.summary()
    np.testing.assert_allclose(sol.z, exact, rtol=1e-6)


def test_wrong_sign_marks_rows_at_a_bound_pushed_out_of_it():
    state = np.array([LOWER, LOWER, LOWER, UPPER, UPPER, UPPER, ACTIVE, ACTIVE], dtype=np.int8)
    w = np.array([-1e-300, 0.0, 1.0, 1e-300, 0.0, -1.0, -1.0, 1.0])
    np.testing.assert_array_equal(
        wrong_sign(state, w), [True, False, False, True, False, False, False, False]
    )
