"""The driver's guards: no method asks for more memory than the problem
warrants, and a block step into a singular block retreats instead of
failing."""

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

import binlin
import binlin.io
from binlin import testing
from binlin.engine.driver import LEMKE_MAX_N
from binlin.engine.factor import solve_active_set
from binlin.engine.initial import default_state
from binlin.engine.kernel import SingularBlock
from binlin.engine.reducible import Elimination, components, triangular_components


def test_lemke_refused_beyond_its_dense_tableau():
    n = LEMKE_MAX_N + 1
    p = binlin.LCP(sp.identity(n, format="csc"), -np.ones(n))
    with pytest.raises(binlin.ParameterError, match="dense tableau"):
        binlin.solve(p, method="lemke")


def test_auto_on_a_large_sparse_problem_needs_no_lemke():
    n = LEMKE_MAX_N + 1
    loaded = np.arange(n) % 1000 == 0
    p = binlin.LCP(sp.identity(n, format="csc"), np.where(loaded, -1.0, 1.0))
    sol = binlin.solve(p)
    assert sol.success and sol.method == "factor"
    np.testing.assert_array_equal(sol.z, np.where(loaded, 1.0, 0.0))


@pytest.mark.parametrize(
    "method, rule", [("resolve", "halved"), ("storage", "halved"), ("factor", "block")]
)
def test_block_step_into_a_singular_block_retreats_to_a_regular_step(method, rule):
    # M is positive semidefinite and singular: reversing both zones at once
    # reaches the singular block M itself; one zone at a time solves it. The
    # paper's kernels take the step with the more violated half of its
    # entering zones (a tie: the first); the factor kernel names the zone
    # its LU found dependent (the zero pivot), and the block step is taken
    # without it
    p = binlin.LCP([[1.0, 1.0], [1.0, 1.0]], [-1.0, -1.0])
    sol = binlin.solve(p, method=method, init=np.array([False, False]))
    assert sol.success, sol.summary()
    assert [r.rule for r in sol.trace] == ["init", rule]
    np.testing.assert_array_equal(sol.trace[1].toggled, [0])
    np.testing.assert_allclose(sol.z, [1.0, 0.0])


@pytest.mark.parametrize("storage", ["dense", "sparse"])
def test_a_zone_that_only_makes_blocks_singular_is_left_out_of_block_steps(storage):
    """An SPD M with one empty row and q < 0 (no solution: w_17 = -1 for
    every z). Every block step contained zone 17 and was singular, and the
    retreat added one zone a step from the empty set (879 iterations, 49 s
    at n = 1000); now the factor names the zone and the steps go on
    without it, until it alone is left and the pivoting ends on a singular
    block; the Farkas certificate ``y = e_17`` then proves that there is no
    solution."""
    import scipy.sparse as sp

    n = 300
    rng = np.random.default_rng(9)
    G = rng.standard_normal((n, n))
    M = G @ G.T / n + np.eye(n)
    M[17, :] = 0.0
    M[:, 17] = 0.0
    M = sp.csc_matrix(M) if storage == "sparse" else M
    sol = binlin.solve(binlin.LCP(M, -np.ones(n)), method="factor")
    assert sol.status is binlin.Status.INFEASIBLE and sol.infeasibility.ok
    assert sol.method == "factor" and sol.iterations <= 10
    assert np.flatnonzero(sol.infeasibility.y).tolist() == [17]
    q = -np.ones(n)
    q[17] = 1.0  # now solvable, zone 17 at its bound
    sol = binlin.solve(binlin.LCP(M, q))
    assert sol.success and sol.method == "factor" and not sol.active[17]
    assert sol.iterations <= 10


DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "siconos-mlcp"


@pytest.mark.skipif(not DATA.is_dir(), reason="shared/data is not beside the clone")
@pytest.mark.parametrize("name", ["diodeBridge20_mlcp", "diodeBridge40_mlcp"])
def test_singular_equality_block_start_is_made_regular(name):
    # M(F, F) has nullity 5 here: the node voltages are fixed only through the
    # diodes, and the default start (no diode on) is singular
    p = binlin.io.read_siconos_mlcp(DATA / f"{name}.dat")
    first = default_state(p)
    with pytest.raises(SingularBlock):
        solve_active_set(p, first)
    sol = binlin.solve(p, method="factor")
    assert sol.success and sol.method == "factor", sol.summary()


@pytest.mark.parametrize("method", binlin.METHODS)
def test_a_row_far_below_another_is_not_judged_on_its_scale(method):
    # rows of terms 1e30 and 1: the small row's w = -1 once passed as zero
    # (a floor of eps times the largest row's scale); now no false success
    M, q = np.diag([1e30, 1.0]), np.array([-1e30, -1.0])
    sol = binlin.solve_lcp(M, q, method=method)
    if sol.success:
        np.testing.assert_allclose(sol.z, [1.0, 1.0])
    assert not binlin.check_lcp(M, q, [1.0, 0.0]).ok
    assert not binlin.check_lcp(np.eye(2), [-1e25, -1.0], [1e25, 0.0]).ok


def test_an_operator_with_non_finite_entries_is_refused():
    with pytest.raises(binlin.ProblemError, match="M: contains NaN"):
        binlin.DenseOperator(np.array([[2.0, np.nan], [1.0, 2.0]]))


@pytest.mark.parametrize("method", binlin.METHODS)
def test_equality_rows_that_are_all_dependent(method):
    # M = 0, q = 0, every row an equality row: z = 0 solves it (the rows
    # left once the dependent ones are dropped are none)
    sol = binlin.solve_lcp(np.zeros((2, 2)), [0.0, 0.0], free=[0, 1], method=method)
    assert sol.success and np.all(sol.z == 0.0)
    bad = binlin.solve_lcp(np.zeros((1, 1)), [1.0], free=[0], method=method)
    assert not bad.success


def test_lemke_checks_init_as_every_method_does():
    with pytest.raises(binlin.ProblemError, match=r"init: row indices must lie in \[0, 2\)"):
        binlin.solve_lcp(np.eye(2), [-1.0, -1.0], method="lemke", init=[7])


def test_a_row_of_noise_passes_on_the_rounding_of_the_solution_s_scale():
    # node voltages of 1e-31 (zero in all but name) in a solution of 10 V:
    # the conductance between them leaves a residual of 1e-34 on terms of
    # 1e-33, which is rounding at the solution's scale, not a violation. The
    # nodes are joined to the 10 V node (through node 2): rounding is carried
    # within a component of the graph of M, and a decoupled 10 V would
    # excuse nothing (test_solution.test_a_decoupled_huge_row_excuses_no_other)
    M = np.array([[1.0, 0.0, 1e-3], [0.0, 3.6e-3, -3.6e-3], [1e-3, -3.6e-3, 4.6e-3]])
    for big, ok in ((10.0, True), (1e-31, False)):
        z = np.array([big, 1.05e-31, 1.64e-31])
        q = -(M @ z)
        q[1] += 1e-34
        cert = binlin.check_lcp(M, q, z, free=[0, 1, 2])
        assert cert.ok is ok, cert


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(
    "M, q", [([[1e308]], [-1e308]), ([[1e-300]], [-1e300]), ([[5e-324]], [-1.0])]
)
def test_data_at_the_edge_of_floating_point_raise_no_numpy_warnings(M, q):
    sol = binlin.solve_lcp(M, q)
    assert not sol.success or np.isfinite(sol.z).all()
    assert not binlin.check_lcp(np.eye(2), [-1.0, 1.0], [np.inf, 0.0]).ok
    assert not binlin.LCP([[1e308, 1.7e308], [-1.7e308, 1e308]], [1.0, 1.0]).symmetric


def test_lemke_reports_a_certified_point_as_solved_even_after_rays():
    # a PSD MLCP whose start (the equality rows solved) is already a
    # solution while every run of the method ends on a ray
    b = np.array([1.0, -1.0, 6.0, 1.0])
    p = binlin.LCP(np.outer(b, b), [-7.1, 87.1, -42.6, 82.9], free=[0])
    sol = binlin.solve(p, method="lemke")
    assert sol.success and sol.status is binlin.Status.SOLVED and sol.certificate.ok


def test_an_answer_zero_in_all_but_name_passes_on_the_datas_scale():
    # the solution is z = 0; a QP solver's 1e-25 is rounding of it, 1e-9 is not
    M, q = [[2.0, 1.0], [1.0, 2.0]], [1.0, 1.0]
    assert binlin.check_lcp(M, q, [1e-25, 1e-25]).ok
    assert not binlin.check_lcp(M, q, [1e-9, 0.0]).ok


@pytest.mark.parametrize(
    "M, q",
    [([[1e-300]], [-1e300]), ([[1e-320]], [-1.0]), ([[1e-300, 0.0], [0.0, 1.0]], [-1e10, -1.0])],
)
def test_an_answer_beyond_floating_point_is_a_numerical_error_not_a_singular_block(M, q):
    # M is positive definite (a P-matrix: a solution exists, z_0 >= 1e300)
    sol = binlin.solve_lcp(M, q)
    assert sol.status is binlin.Status.NUMERICAL_ERROR and sol.infeasibility is None
    assert "beyond floating point" in sol.message


_UNREACHED_NODE = """t
R1 n1 0 10.6062
R2 n2 n1 391.056
R3 n3 n1 61066.2
R4 n4 n3 20.6648
R5 n6 n4 432.541
R6 0 n2 28208.8
R7 n1 n2 12801.0
I1 n1 n6 0
D1 n4 n1 MD1
D2 n1 n6 MD2
D3 n2 n1 MD3
D4 n5 n3 MD4
.model MD1 D(VF=0.249 RON=0.743)
.model MD2 D(VF=0.138)
.model MD3 D(VF=0.516 RON=16)
.model MD4 D(VF=0.417 RON=0.288)
.end
"""


@pytest.mark.parametrize("method", ["factor", "lemke", "auto"])
def test_a_circuit_whose_nodes_no_source_reaches_gets_exact_zeros(method):
    # every source is 0, and node n5 is reached only through D4, conducting
    # at zero current: the node voltages are exactly 0 (v(n5) = 0.417), but
    # LU of the whole active block left 1.8e-34 on them, which the rows, each
    # judged on its own terms, rejected (not_verified with factor and lemke)
    from binlin.circuits import Circuit

    op = Circuit.from_netlist(_UNREACHED_NODE).operating_point(method=method, throw=False)
    assert op.solution.success, op.solution.summary()
    z = np.array(op.solution.z)
    assert np.count_nonzero(z) == 1 and np.max(z) == pytest.approx(0.417, abs=1e-15)


def test_solve_by_blocks_solves_each_block_from_what_it_reads_only():
    from binlin.engine.factor import solve_by_blocks

    # rows and columns shuffled: the form is found from the pattern, not
    # the order; z_3 is fixed alone by its row, the rest reads it
    M = np.array(
        [[2.0, 1.0, 0.0, 1.0], [1.0, 3.0, 0.0, 0.0], [0.0, 0.0, 4.0, 1.0], [0.0, 0.0, 0.0, 5.0]]
    )
    perm = np.array([2, 0, 3, 1])
    M = M[np.ix_(perm, perm)]
    q = -M @ np.array([1.0, 0.0, 2.0, 0.0])[perm]
    z = solve_by_blocks(binlin.LCP(M, q), np.zeros(4, dtype=np.int8))
    np.testing.assert_array_equal(z, np.array([1.0, 0.0, 2.0, 0.0])[perm])
    # nothing to gain from one block, nothing to do for a structurally singular one
    dense = binlin.LCP(np.array([[2.0, 1.0], [1.0, 2.0]]), [-1.0, -1.0])
    assert solve_by_blocks(dense, np.zeros(2, dtype=np.int8)) is None
    empty = binlin.LCP(np.array([[1.0, 0.0], [1.0, 0.0]]), [-1.0, -1.0])
    assert solve_by_blocks(empty, np.zeros(2, dtype=np.int8)) is None
    # a sparse M, through its sparse blocks
    z = solve_by_blocks(binlin.LCP(sp.csr_matrix(M), q), np.zeros(4, dtype=np.int8))
    np.testing.assert_array_equal(z, np.array([1.0, 0.0, 2.0, 0.0])[perm])


@pytest.mark.parametrize("sparse", [False, True])
@pytest.mark.parametrize("seed", range(4))
def test_a_reducible_problem_is_solved_component_by_component(seed, sparse):
    # a triangular P-matrix, rows symmetrically permuted: with no pivot
    # allowed the whole problem fails, each 1 x 1 component's first estimate
    # is its answer, and the answer is certified on the whole problem
    rng = np.random.default_rng(seed)
    base = testing.random_p_triangular(30, rng)
    perm = rng.permutation(30)
    M = base.operator.to_dense()[np.ix_(perm, perm)]
    p = binlin.LCP(sp.csr_matrix(M) if sparse else M, base.q[perm])
    sol = binlin.solve(p, max_iter=0)
    assert sol.success and sol.method == "components" and sol.iterations == 0
    exact = binlin.solve(p)
    np.testing.assert_allclose(sol.z, exact.z, rtol=0, atol=1e-12 * np.abs(exact.z).max())


def _block_triangular(n: int, rng: np.random.Generator, coupled: bool) -> np.ndarray:
    """A P-matrix: SPD diagonal blocks of one or two rows, below them (if
    ``coupled``) sparse entries larger than the blocks' own, rows and
    columns symmetrically permuted."""
    M = np.zeros((n, n))
    i = 0
    while i < n:
        k = min(n - i, int(rng.integers(1, 3)))
        R = rng.standard_normal((k, k))
        M[i : i + k, i : i + k] = R @ R.T + k * np.eye(k)
        if coupled and i:
            cols = rng.choice(i, size=min(i, 2), replace=False)
            M[np.ix_(range(i, i + k), cols)] = 3.0 * rng.standard_normal((k, cols.size))
        i += k
    perm = rng.permutation(n)
    return M[np.ix_(perm, perm)]


@pytest.mark.parametrize("seed", range(3))
def test_auto_solves_a_one_way_coupled_sparse_problem_by_its_components_first(seed):
    # the one-way coupling on which pivoting over the whole problem can take
    # exponentially many steps: auto goes to the components without trying
    rng = np.random.default_rng(seed)
    pl = testing.planted(
        sp.csr_matrix(_block_triangular(80, rng, coupled=True)),
        rng,
        free=rng.random(80) < 0.2,
    )
    sol = binlin.solve(pl.problem)
    assert sol.success and sol.method == "components"
    assert sol.iterations <= 80  # a few per component
    np.testing.assert_allclose(sol.z, pl.z, rtol=0, atol=1e-9 * np.abs(pl.z).max())


def test_side_by_side_components_and_dense_matrices_are_pivoted_whole():
    rng = np.random.default_rng(5)
    M = _block_triangular(40, rng, coupled=False)
    for A in (sp.csr_matrix(M), _block_triangular(40, rng, coupled=True)):
        p = testing.planted(A, rng).problem
        assert triangular_components(p) is None
        assert binlin.solve(p).method == "factor"


def test_the_elimination_moves_solved_components_into_q():
    rng = np.random.default_rng(2)
    M = _block_triangular(30, rng, coupled=True)
    q = rng.standard_normal(30)
    for A in (M, sp.csr_matrix(M)):
        p = binlin.LCP(A, q)
        parts = components(p)
        elimination, z, done = Elimination(p), np.zeros(30), []
        for rows in parts:
            sub = elimination.problem(rows)
            expected = q[rows] + M[np.ix_(rows, done)] @ z[done]
            np.testing.assert_allclose(sub.q, expected, rtol=1e-13, atol=1e-13)
            np.testing.assert_array_equal(sub.operator.to_dense(), M[np.ix_(rows, rows)])
            z[rows] = rng.standard_normal(rows.size)
            elimination.solved(rows, z[rows])
            done += rows.tolist()


def test_components_in_order_read_only_what_comes_before():
    M = np.array([[2.0, 0.0, 1.0], [1.0, 3.0, 0.0], [0.0, 0.0, 1.0]])
    parts = components(binlin.LCP(M, [1.0, 1.0, 1.0]))
    assert [p.tolist() for p in parts] == [[2], [0], [1]]
    assert components(binlin.LCP(np.ones((3, 3)), [1.0, 1.0, 1.0])) is None


def test_components_that_failed_first_are_not_solved_again(monkeypatch):
    # auto solves one-way coupled components first; when one failed, its
    # last resort solved the same components again, the same way (a box
    # problem of n = 600: a component of 259 rows ended MAX_ITERATIONS
    # twice, 77 s each)
    import binlin.engine.driver as driver

    rng = np.random.default_rng(0)
    p = testing.planted(sp.csr_matrix(_block_triangular(40, rng, coupled=True)), rng).problem
    assert triangular_components(p) is not None
    calls = []
    whole = driver._solve_by_components

    def counted(problem, *args, **kwargs):
        calls.append(problem.n)
        return whole(problem, *args, **kwargs)

    monkeypatch.setattr(driver, "_solve_by_components", counted)
    sol = binlin.solve(p, max_iter=0)  # too few iterations for some component
    assert not sol.success and sol.status is binlin.Status.MAX_ITERATIONS
    assert calls.count(p.n) == 1


@pytest.mark.parametrize("n, F", [(1000, 1e4), (2000, 1e4), (3000, 1e4), (2000, 1e5)])
@pytest.mark.parametrize("method", ["auto", "factor"])
def test_an_ill_conditioned_beam_gets_its_symmetric_answer(n, F, method):
    """A cylinder (R = 0.5 m) pressed onto a simply supported beam (L = 1 m,
    EI = 1e3 N m^2), symmetric about mid-span: ``W`` is positive definite,
    does not decay from its diagonal, and has a condition of 4.9e11 at
    n = 1000 and 4.0e13 at n = 3000; the exact answer is symmetric, two
    pairs of zones near the two edges of the wrap.

    The paper's rule marks most zones (the beam deflects most at mid-span
    under an evenly spread load), a block singular to rounding from
    n = 2000: the factor kernel ended ``SINGULAR`` after 0 iterations and
    ``auto`` needed Lemke's method (804 pivots at n = 2000, 1204 at 3000).
    Pivoting from the zone of least separation, with block steps halved
    where they meet a singular block, then certified an asymmetric answer
    (scaled forces 226 and 687 on zones 798 and 800 for 456 and 457 on 799
    and 800): a gap of ``-1e-9`` of its row's terms on a zone whose entering
    takes half its neighbour's load; the entering test of
    :func:`binlin.engine.release.hidden_entries` closes that. So the
    answer's symmetry is checked, not only its certificate."""
    from binlin.contact import influence_contact
    from binlin.contact.influence import simply_supported_beam

    L, EI, R = 1.0, 1e3, 0.5
    x = (np.arange(n) + 0.5) * L / n
    W = simply_supported_beam(x[:, None], x[None, :], L, EI)
    W = 0.5 * (W + W.T)
    res = influence_contact(W, (x - L / 2) ** 2 / (2 * R), load=F, x=x, dx=L / n, method=method)
    assert res.success, res.summary()
    assert res.solution.method == "factor"
    f = np.asarray(res.force)
    assert f.shape == (n,)
    np.testing.assert_allclose(f, f[::-1], rtol=0, atol=1e-6 * f.max())
    assert np.count_nonzero(f > 1e-6 * f.max()) == 4
    assert f.sum() == pytest.approx(F, rel=1e-9)
