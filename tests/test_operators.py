"""Operators: the pieces agree with each other (``dottest``), symmetry is
detected, and a lazy operator is used without ever being materialised."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import binlin
from binlin import testing as T
from binlin.operators import (
    AbstractOperator,
    BorderedOperator,
    DenseOperator,
    SparseOperator,
    as_operator,
)

EPS = np.finfo(float).eps


def operators(rng):
    A = rng.standard_normal((9, 9))
    S = sp.random(9, 9, density=0.4, random_state=np.random.RandomState(0)) + sp.eye(9)
    W = T.contact_kernel(8)
    return {
        "dense": (DenseOperator(A), A),
        "sparse": (SparseOperator(S), S.toarray()),
        "bordered": (
            BorderedOperator(DenseOperator(W), np.ones((8, 1))),
            np.block([[W, np.ones((8, 1))], [np.ones((1, 8)), np.zeros((1, 1))]]),
        ),
        "bordered_general": (
            BorderedOperator(SparseOperator(S[:7, :7]), A[:7, 7:], A[7:, :7], A[7:, 7:]),
            np.block([[S.toarray()[:7, :7], A[:7, 7:]], [A[7:, :7], A[7:, 7:]]]),
        ),
    }


@pytest.mark.parametrize("kind", ["dense", "sparse", "bordered", "bordered_general"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dottest_and_pieces_match_the_dense_matrix(kind, seed):
    rng = np.random.default_rng(seed)
    op, D = operators(rng)[kind]
    assert binlin.dottest(op, rng) <= 10 * EPS
    assert binlin.dottest(op, rng, k=op.n) <= 10 * EPS
    np.testing.assert_allclose(op.to_dense(), D, atol=1e-15)
    rows, cols = rng.choice(op.n, 4, replace=False), rng.choice(op.n, 3, replace=False)
    np.testing.assert_allclose(op.block(rows, cols), D[np.ix_(rows, cols)], atol=1e-15)
    np.testing.assert_allclose(op.columns(cols), D[:, cols], atol=1e-15)
    x = rng.standard_normal(op.n)
    np.testing.assert_allclose(op.matvec(x), D @ x, atol=1e-13)
    x[rng.random(op.n) < 0.7] = 0.0  # the sparse-support path of the dense matvec
    np.testing.assert_allclose(op.matvec(x), D @ x, atol=1e-13)
    np.testing.assert_allclose(op.fast_matvec(x), D @ x, atol=1e-13)
    with pytest.raises(binlin.ProblemError, match="x: expected a vector of length"):
        op.fast_matvec(x[:-1])
    np.testing.assert_allclose(op.diagonal(), np.diag(D), atol=1e-15)
    assert op.norm_inf() == pytest.approx(np.abs(D).sum(axis=1).max(), rel=1e-12)
    mask = np.zeros(op.n, dtype=bool)
    mask[cols] = True
    np.testing.assert_allclose(op.block(mask, mask), D[np.ix_(np.sort(cols), np.sort(cols))])


@pytest.mark.parametrize("symmetric", [True, False])
@pytest.mark.parametrize(
    "support", ["run", "three_runs", "runs", "few", "scattered", "all", "none"]
)
def test_dense_products_and_blocks_on_every_path(symmetric, support):
    # supports of one contiguous run (slices), three runs, many runs, a few scattered
    # zones (gathered rows or columns), a third of the zones (slabs of rows
    # at n = 2600), the whole vector, and none; blocks both below and above
    # the size where the gather changes method
    rng = np.random.default_rng(5)
    n = 2600
    A = rng.standard_normal((n, n))
    if symmetric:
        A = A + A.T
    x = np.zeros(n)
    idx = {
        "run": np.arange(300, 1900),
        # pieces of rows that cross the gaps between runs
        "three_runs": np.concatenate([np.arange(100, 180), np.arange(230, 700), [2599]]),
        "runs": np.concatenate([np.arange(k, k + 20) for k in range(0, n, 60)]),
        "few": np.sort(rng.choice(n, 30, replace=False)),
        "scattered": np.sort(rng.choice(n, 900, replace=False)),
        "all": np.arange(n),
        "none": np.arange(0),
    }[support]
    x[idx] = rng.standard_normal(idx.size)
    op = DenseOperator(A, symmetric=symmetric)
    np.testing.assert_allclose(op.abs_matvec(x), np.abs(A) @ np.abs(x), rtol=1e-13, atol=1e-300)
    np.testing.assert_allclose(op.matvec(x), A @ x, rtol=1e-12, atol=1e-12 * n)
    np.testing.assert_allclose(op.fast_matvec(x), A @ x, rtol=1e-12, atol=1e-12 * n)
    pairs = [
        (idx[:5], idx[::-3]),
        (idx[::7], idx),
        (idx[::-1], idx[::2]),
        (rng.permutation(n), idx),
    ]
    for rows, cols in pairs:
        np.testing.assert_array_equal(op.block(rows, cols), A[np.ix_(rows, cols)])


@pytest.mark.parametrize("kind", ["bordered", "bordered_general"])
def test_bordered_blocks_of_every_shape(kind):
    # the border alone (the engine asks for it at every update), zones by
    # border and border by zones, empty sets, and unsorted requests (the
    # general path)
    op, D = operators(np.random.default_rng(3))[kind]
    m, n = op.m, op.n
    border, zones, none = np.arange(m, n), np.array([1, 4, 6]), np.arange(0)
    both = np.concatenate([zones, border])
    cases = [
        (border, border),
        (zones, border),
        (border, zones),
        (both, both),
        (both, zones),
        (zones, both),
        (none, border),
        (border, none),
        (both[::-1], both),
        (both, both[::-1]),
    ]
    for rows, cols in cases:
        np.testing.assert_array_equal(op.block(rows, cols), D[np.ix_(rows, cols)])


def test_dottest_detects_an_inconsistent_operator():
    class Broken(DenseOperator):
        def _matvec(self, x):
            return 1.01 * (self.M @ x)

    assert binlin.dottest(Broken(np.eye(5) + 1.0)) > 1e-3


def test_dottest_takes_a_seed_and_refuses_bad_arguments():
    op = DenseOperator(np.eye(4) + 1.0)
    assert binlin.dottest(op, 3) == binlin.dottest(op, np.random.default_rng(3))
    with pytest.raises(binlin.ParameterError, match="rng: pass a numpy.random.Generator"):
        binlin.dottest(op, rng="seed")
    with pytest.raises(binlin.ParameterError, match="k: must be a positive integer"):
        binlin.dottest(op, k=0)
    with pytest.raises(binlin.ParameterError, match="op: expected a binlin operator"):
        binlin.dottest(np.eye(4))


def test_operators_refuse_complex_data():
    with pytest.raises(binlin.ProblemError, match="B: has complex entries"):
        BorderedOperator(DenseOperator(np.eye(3)), np.ones((3, 1)) * 1j)
    with pytest.raises(binlin.ProblemError, match="M: has complex entries"):
        DenseOperator(np.eye(3) * (1 + 1j))
    with pytest.raises(binlin.ProblemError, match="M: has complex entries"):
        SparseOperator(sp.eye(3, format="csc") * 1j)
    # a complex dtype holding real numbers is taken
    assert SparseOperator(sp.eye(3, dtype=complex)).M.dtype == np.float64


def test_symmetry_detection():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((6, 6))
    S = A + A.T
    assert DenseOperator(S).symmetric
    assert not DenseOperator(A).symmetric
    assert not DenseOperator(S + 1e-9 * A).symmetric  # beyond the 1e-12 relative tolerance
    assert DenseOperator(S + 1e-15 * (A - A.T)).symmetric  # rounding-level asymmetry
    assert SparseOperator(sp.csr_matrix(S)).symmetric
    assert not SparseOperator(sp.csr_matrix(A)).symmetric
    assert SparseOperator(sp.csr_matrix((6, 6))).symmetric  # the zero matrix
    W = DenseOperator(T.contact_kernel(5))
    assert BorderedOperator(W, np.ones((5, 1))).symmetric
    assert not BorderedOperator(W, np.ones((5, 1)), C=2 * np.ones((1, 5))).symmetric
    assert not BorderedOperator(DenseOperator(A[:5, :5]), np.ones((5, 1))).symmetric
    # a declaration wins over detection
    assert not DenseOperator(S, symmetric=False).symmetric
    assert binlin.LCP(S, np.zeros(6), symmetric=False).symmetric is False


def test_public_methods_validate_indices_and_vectors():
    op = DenseOperator(np.eye(4))
    with pytest.raises(binlin.ProblemError, match=r"rows: indices must lie in \[0, 4\)"):
        op.block([0, 4], [0])
    # int64 arrays (the engine's requests) take a shorter path, range-checked too
    for bad in (np.array([0, 4]), np.array([-1, 2]), np.arange(8)[::2]):
        with pytest.raises(binlin.ProblemError, match=r"cols: indices must lie in \[0, 4\)"):
            op.block(np.array([0, 1]), bad)
    assert np.array_equal(op.block(np.array([1]), np.arange(4)[::2]), [[0.0, 0.0]])
    with pytest.raises(binlin.ProblemError, match="cols: boolean mask must have length 4"):
        op.columns(np.array([True, False]))
    with pytest.raises(binlin.ProblemError, match="x: expected a vector of length 4"):
        op.matvec(np.ones(3))


def test_as_operator_passes_operators_through():
    op = DenseOperator(np.eye(3))
    assert as_operator(op) is op
    assert isinstance(as_operator(sp.eye(3)), SparseOperator)
    assert isinstance(as_operator([[1.0]]), DenseOperator)


@pytest.mark.parametrize("kind", ["dense", "sparse", "bordered", "bordered_general"])
def test_as_operator_refuses_a_symmetry_that_contradicts_the_operator(kind):
    # a contradicting symmetric= used to be dropped without a word
    op = operators(np.random.default_rng(3))[kind][0]
    own = bool(op.symmetric)
    assert as_operator(op, symmetric=None) is op
    assert as_operator(op, symmetric=own) is op
    with pytest.raises(binlin.ProblemError, match=f"symmetric: {not own} contradicts the operator"):
        as_operator(op, symmetric=not own)
    with pytest.raises(binlin.ProblemError, match=f"symmetric: {not own} contradicts"):
        binlin.LCP(op, np.ones(op.n), symmetric=not own)
    assert binlin.LCP(op, np.ones(op.n), symmetric=own).symmetric is own


class ExponentialKernel(AbstractOperator):
    """A lazy operator: W_ij = exp(-|i - j| h / length), never stored.
    Materialising it is an error, so a test fails if the engine tries."""

    def __init__(self, n: int, length: float = 0.1) -> None:
        self.shape = (n, n)
        self.symmetric = True
        self.x = np.linspace(0.0, 1.0, n)
        self.length = length

    def _block(self, rows, cols):
        return np.exp(-np.abs(self.x[rows][:, None] - self.x[cols][None, :]) / self.length)

    def _matvec(self, x):
        nz = np.flatnonzero(x)
        return self._block(np.arange(self.n), nz) @ x[nz]

    def _diagonal(self):
        return np.ones(self.n)

    def _norm_inf(self):
        return float(
            self._block(np.arange(self.n), np.arange(self.n)[:: max(1, self.n // 8)]).sum()
        )

    def _to_dense(self):
        raise AssertionError("the lazy operator was materialised")


def test_lazy_operator_is_never_materialised_by_the_factor_kernel():
    n = 60
    lazy = ExponentialKernel(n)
    assert binlin.dottest(lazy) <= 10 * EPS
    pl = T.bordered_contact_planted(n, np.random.default_rng(1), fraction=0.4)
    problem = binlin.LCP(BorderedOperator(lazy, np.ones((n, 1))), pl.problem.q, free=[n])
    sol = binlin.solve(problem, method="factor")
    assert sol.success
    np.testing.assert_allclose(sol.z, pl.z, atol=1e-10)


def test_diagonal_is_computed_once_and_handed_out_as_a_copy():
    # the generic diagonal costs n block requests: the engine asks for it
    # several times per solve, so the operator keeps it
    calls = []

    class Counted(DenseOperator):
        def _diagonal(self):
            calls.append(1)
            return super()._diagonal()

    A = np.array([[2.0, 1.0], [1.0, 3.0]])
    op = Counted(A)
    d = op.diagonal()
    d[0] = -1.0  # the caller's copy: the operator's value is unchanged
    np.testing.assert_array_equal(op.diagonal(), [2.0, 3.0])
    assert len(calls) == 1


@pytest.mark.parametrize("kind", ["dense", "toeplitz", "bordered"])
def test_column_sum_is_the_sum_of_the_columns_and_kept_for_the_last_set(kind):
    from binlin.contact import ToeplitzOperator

    rng = np.random.default_rng(3)
    n = 12
    W = T.spd_matrix(n, rng)
    op = {
        "dense": DenseOperator(W),
        "toeplitz": ToeplitzOperator(rng.standard_normal(n)),
        "bordered": BorderedOperator(DenseOperator(W), np.ones((n, 1))),
    }[kind]
    M = op.to_dense()
    calls = []
    summed = op._column_sum
    op._column_sum = lambda c: (calls.append(1), summed(c))[1]
    C = np.array([0, 3, 4, 9])
    u = op.column_sum(C)
    np.testing.assert_allclose(u, M[:, C].sum(axis=1), rtol=1e-12, atol=1e-12)
    u[:] = 0.0  # a copy: the kept value is unchanged
    np.testing.assert_allclose(op.column_sum(C[::-1]), M[:, C].sum(axis=1), rtol=1e-12)
    assert len(calls) == 1  # the same set, in any order, is not summed again
    np.testing.assert_allclose(op.column_sum([1]), M[:, 1], rtol=1e-12, atol=1e-12)
    assert len(calls) == 2
    with pytest.raises(binlin.ProblemError, match="cols"):
        op.column_sum([op.n])


@pytest.mark.parametrize("bordered", [False, True])
def test_a_stored_matrix_gives_its_row_sums_from_its_construction(bordered):
    # the finiteness check reads every entry; the paper's first estimate
    # needs W 1, which that pass gives without a product inside the solve
    rng = np.random.default_rng(5)
    n = 30
    W = T.spd_matrix(n, rng)
    inner = DenseOperator(W)
    op = BorderedOperator(inner, np.ones((n, 1))) if bordered else inner
    M = op.to_dense()
    inner.fast_matvec = inner.matvec = None  # any product would fail
    inner._column_sum = None
    np.testing.assert_allclose(op.column_sum(np.arange(n)), M[:, :n].sum(axis=1), rtol=1e-13)
    if bordered:  # the border's column as well, from the border alone
        np.testing.assert_allclose(op.column_sum(np.arange(n + 1)), M.sum(axis=1), rtol=1e-13)


def test_finite_entries_whose_row_sum_overflows_are_accepted():
    M = np.array([[1e308, 1e308], [1.0, 2.0]])
    op = DenseOperator(M)  # finite entries: not an error
    with np.errstate(over="ignore"):
        np.testing.assert_array_equal(op.column_sum([0, 1]), [np.inf, 3.0])
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(binlin.ProblemError, match="M: contains NaN or infinite"):
            DenseOperator(np.array([[1.0, bad], [0.0, 1.0]]))
    with pytest.raises(binlin.ProblemError, match="M: contains NaN or infinite"):
        DenseOperator(np.array([[np.inf, -np.inf], [0.0, 1.0]]))  # a row sum of NaN


def _lazy_operators(rng):
    from binlin.contact import ToeplitzOperator
    from binlin.contact.block_toeplitz import BlockToeplitzOperator

    c = rng.standard_normal(11)
    a, b = np.meshgrid(np.arange(-3, 4), np.arange(-2, 3), indexing="ij")
    K = rng.standard_normal(a.shape)
    return {
        "toeplitz": ToeplitzOperator(c),
        "block_toeplitz": BlockToeplitzOperator(K, zones=[0, 2, 3, 5, 7, 11]),
        "dense_symmetric": DenseOperator(T.spd_matrix(9, rng) - 0.5, symmetric=True),
    }


@pytest.mark.parametrize(
    "kind",
    ["dense", "sparse", "bordered", "bordered_general", "toeplitz", "block_toeplitz",
     "dense_symmetric"],
)  # fmt: skip
def test_column_abs_max_is_kept_and_matches_the_dense_matrix(kind):
    rng = np.random.default_rng(3)
    ops = {**{k: v[0] for k, v in operators(rng).items()}, **_lazy_operators(rng)}
    op = ops[kind]
    D = op.to_dense()
    cols = np.array([op.n - 1, 0, 2, 2])
    assert op.column_abs_max_cost(cols) > 0
    np.testing.assert_array_equal(op.column_abs_max(cols), np.abs(D[:, cols]).max(axis=0))
    # kept by the operator: asking again reads nothing, and gives the same
    assert op.column_abs_max_cost(cols) == 0.0
    every = np.arange(op.n)
    np.testing.assert_array_equal(op.column_abs_max(every), np.abs(D).max(axis=0))
    with pytest.raises(binlin.ProblemError, match="cols: indices must lie in"):
        op.column_abs_max([op.n])


@pytest.mark.parametrize("seed", range(4))
def test_row_scale_bound_bounds_the_exact_scales(seed):
    from binlin.scale import row_scale_bound, row_scales

    rng = np.random.default_rng(seed)
    n = 40
    A = rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-3, 3, (n, 1))
    q = rng.standard_normal(n) * 10.0 ** rng.uniform(-200, 2, n)  # rows that only the floor scales
    problem = binlin.LCP(A, q)
    z = np.where(rng.random(n) < 0.3, rng.standard_normal(n), 0.0)
    rows = np.arange(n)
    assert np.all(row_scale_bound(problem, z, rows) >= row_scales(problem, z))
    assert np.all(row_scale_bound(problem, np.zeros(n), rows) >= row_scales(problem, np.zeros(n)))


def test_a_sparse_matrix_with_indices_out_of_range_is_refused():
    # scipy reads the index arrays unchecked: an index out of range crashed
    # the process (segmentation fault) or read another entry
    bad = sp.csc_matrix((np.ones(2), np.array([0, 5]), np.array([0, 1, 2])), shape=(2, 2))
    for make in (lambda: binlin.LCP(bad, [-1.0, -1.0]), lambda: binlin.SparseOperator(bad)):
        with pytest.raises(binlin.ProblemError, match="index arrays are inconsistent"):
            make()
    coo = sp.coo_matrix((np.ones(1), (np.array([3]), np.array([0]))), shape=(4, 4))
    coo.row[0] = 7  # corrupted after construction
    with pytest.raises(binlin.ProblemError, match="row index out of range"):
        binlin.SparseOperator(coo)


@pytest.mark.parametrize("n", [2, 7, 300])
@pytest.mark.parametrize("kind", ["LCP", "DenseOperator", "SparseOperator"])
def test_a_matrix_declared_symmetric_that_is_not_is_refused(n, kind):
    # the symmetric flag makes products read M' for M: a non-symmetric M
    # declared symmetric was solved as its transpose and reported solved
    rng = np.random.default_rng(n)
    M = rng.standard_normal((n, n)) + n * np.eye(n)
    build = {
        "LCP": lambda: binlin.LCP(M, np.ones(n), symmetric=True),
        "DenseOperator": lambda: binlin.DenseOperator(M, symmetric=True),
        "SparseOperator": lambda: binlin.SparseOperator(sp.csr_matrix(M), symmetric=True),
    }[kind]
    with pytest.raises(binlin.ProblemError, match="symmetric: declared True"):
        build()
    S = M + M.T  # the same, symmetric: accepted
    assert binlin.DenseOperator(S, symmetric=True).symmetric


@pytest.mark.parametrize("symmetric", ["False", "no", 0, 1.0])
@pytest.mark.parametrize("kind", ["LCP", "DenseOperator", "SparseOperator", "as_operator"])
def test_a_symmetry_declaration_must_be_a_bool_or_none(kind, symmetric):
    # the string "False" was read as True: "declared True but M is not symmetric"
    M = np.array([[2.0, 1.0], [0.0, 2.0]])
    build = {
        "LCP": lambda: binlin.LCP(M, np.ones(2), symmetric=symmetric),
        "DenseOperator": lambda: DenseOperator(M, symmetric=symmetric),
        "SparseOperator": lambda: SparseOperator(sp.csr_matrix(M), symmetric=symmetric),
        "as_operator": lambda: as_operator(M, symmetric=symmetric),
    }[kind]
    with pytest.raises(binlin.ProblemError, match="symmetric: expected True or False, or None"):
        build()
    assert not DenseOperator(M, symmetric=np.False_).symmetric  # numpy's bools are bools


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda: binlin.DenseOperator(np.ones(3)), r"M: must be a square .* shape \(3,\)"),
        # a number or None: "got shape (1,)" once (numpy's contiguous copy is 1-d)
        (lambda: binlin.DenseOperator(2.0), "M: must be a square .* got a single value"),
        (lambda: binlin.LCP(np.array(2.0), [1.0]), "M: must be a square .* got a single value"),
        (lambda: binlin.LCP(None, [1.0]), "M: must be a square .* got a single value"),
        (lambda: binlin.DenseOperator(np.ones((2, 3))), r"M: must be a square"),
        (lambda: binlin.SparseOperator(sp.csr_matrix(np.ones((2, 3)))), "M: must be a square"),
        (lambda: binlin.SparseOperator("abc"), "takes a scipy sparse matrix"),
        (lambda: binlin.SparseOperator(sp.csr_matrix([[np.nan]])), "NaN or infinite"),
        (lambda: binlin.BorderedOperator(np.eye(2), np.ones(3)), r"B: must have shape \(2, k\)"),
        (
            lambda: binlin.BorderedOperator(np.eye(2), np.ones(2), np.ones(3)),
            r"C: must have shape \(1, 2\)",
        ),
        (
            lambda: binlin.BorderedOperator(np.eye(2), np.ones((2, 2)), None, np.ones(3)),
            r"D: must have shape \(2, 2\)",
        ),
        (lambda: binlin.BorderedOperator(np.eye(2), [np.nan, 1.0]), "B: contains NaN"),
    ],
)
def test_operator_constructors_check_their_data(make, fragment):
    with pytest.raises(binlin.ProblemError, match=fragment):
        make()


def test_a_bordered_operator_takes_an_array_and_vectors():
    op = binlin.BorderedOperator(np.eye(3) * 2.0, np.ones(3), np.ones(3), 0.0)
    assert op.shape == (4, 4) and op.symmetric
    assert np.array_equal(op.to_dense()[3], [1.0, 1.0, 1.0, 0.0])


@pytest.mark.parametrize(
    "A, fragment",
    [
        (None, "A: must be a square"),
        (np.ones(3), "A: must be a square"),
        ([[1.0, np.nan], [0.0, 1.0]], "A: contains NaN"),
    ],
)
def test_a_bordered_operator_names_its_block_argument(A, fragment):
    with pytest.raises(binlin.ProblemError, match=fragment):
        binlin.BorderedOperator(A, np.ones((3, 1)))


@pytest.mark.parametrize(
    "call, fragment",
    [
        (lambda op: op.block([0.7], [0]), "rows: must be a list of integer indices"),
        (lambda op: op.block([[0], [1, 0]], [0]), "rows: give a flat list"),
        (lambda op: op.block([[0], [1]], [0]), r"rows: give a flat list .* shape \(2, 1\)"),
        (lambda op: op.columns(None), "cols: must be a list of integer indices"),
        (lambda op: op.matvec(["a", "b", "c"]), "x: cannot be read as a vector"),
        (lambda op: op.matvec([1j, 1.0, 0.0]), "x: has complex entries"),
    ],
)
def test_public_methods_refuse_indices_and_vectors_of_the_wrong_kind(call, fragment):
    # a float index used to be truncated to another row
    with pytest.raises(binlin.ProblemError, match=fragment):
        call(binlin.DenseOperator(np.eye(3)))


def test_a_linear_operator_is_refused_with_what_to_pass_instead():
    from scipy.sparse.linalg import aslinearoperator

    with pytest.raises(binlin.ProblemError, match="M: a scipy LinearOperator gives only products"):
        binlin.LCP(aslinearoperator(np.eye(3)), np.ones(3))


def test_sparse_blocks_of_every_operator_equal_its_dense_blocks():
    rng = np.random.default_rng(4)
    n = 30
    A = sp.random(n, n, density=0.2, random_state=1) + 5 * sp.eye(n)
    dense = A.toarray()
    rows, cols = np.array([29, 3, 7, 3]), np.array([0, 28, 5])
    for op in (SparseOperator(A), DenseOperator(dense)):
        got = op.sparse_block(rows, cols)
        assert sp.issparse(got) and got.shape == (4, 3)
        np.testing.assert_array_equal(got.toarray(), dense[np.ix_(rows, cols)])
    bordered = BorderedOperator(SparseOperator(A), rng.standard_normal((n, 2)), D=np.eye(2))
    full = bordered.to_dense()
    for r, c in [(np.arange(n + 2), np.arange(n + 2)), (np.array([31, 3, 30]), np.array([30, 2]))]:
        np.testing.assert_array_equal(bordered.sparse_block(r, c).toarray(), full[np.ix_(r, c)])
    assert bordered.sparse and SparseOperator(A).sparse and not DenseOperator(dense).sparse


@pytest.mark.parametrize("kind", ["dense", "sparse", "nonsymmetric"])
def test_components_of_the_graph_of_m(kind):
    # blocks {0, 3}, {1, 2, 4} and {5}; the non-symmetric M joins 1 and 4
    # through one entry above the diagonal only
    M = np.eye(6)
    M[0, 3] = M[3, 0] = 0.5
    M[1, 2] = M[2, 1] = M[2, 4] = 0.3
    if kind != "nonsymmetric":
        M[4, 2] = 0.3
    op = binlin.SparseOperator(sp.csr_matrix(M)) if kind == "sparse" else binlin.DenseOperator(M)
    labels = op.components(np.arange(6))
    groups = {tuple(np.flatnonzero(labels == label)) for label in labels}
    assert groups == {(0, 3), (1, 2, 4), (5,)}
    values = np.array([1.0, 2.0, 3.0, -4.0, 0.5, 9.0])
    np.testing.assert_array_equal(op.component_max(values, [3, 4, 5]), [1.0, 3.0, 9.0])


def _component_operators():
    M = np.eye(4)
    M[0, 1] = M[1, 0] = 0.5  # components {0, 1}, {2}, {3}
    from binlin.contact import ToeplitzOperator, strip_kernel

    return [
        DenseOperator(M),
        SparseOperator(sp.csr_matrix(M)),
        BorderedOperator(M[:3, :3], np.array([0.0, 0.0, 1.0])),
        ToeplitzOperator(strip_kernel(4, 1e-4, 1e11)),
    ]


@pytest.mark.parametrize("op", _component_operators(), ids=lambda op: type(op).__name__)
@pytest.mark.parametrize(
    ("values", "match"),
    [
        (None, r"^values: expected shape \(4,\) or \(k, 4\)"),
        (1.5, r"^values: expected shape \(4,\) or \(k, 4\)"),
        (np.ones(3), r"^values: expected shape \(4,\) or \(k, 4\).*got shape \(3,\)"),
        (np.ones((2, 2, 4)), r"^values: expected shape"),
        ("abc", r"^values: cannot be read as one real value per row"),
        ({}, r"^values: cannot be read as one real value per row"),
        (np.arange(4.0) + 1j, r"^values: has complex entries"),
    ],
)
def test_component_max_checks_its_values(op, values, match):
    """values=None gave [nan nan], a wrong length was taken, a string or a
    dict raised numpy's ValueError or TypeError."""
    with pytest.raises(binlin.ProblemError, match=match):
        op.component_max(values, [0, 2])


@pytest.mark.parametrize("op", _component_operators(), ids=lambda op: type(op).__name__)
def test_component_max_of_no_rows_is_empty(op):
    """rows=[] on an operator with no component known yet raised numpy's
    "cannot reshape array of size 0"."""
    assert op.component_max(np.arange(4.0), []).shape == (0,)
    assert op.component_max(np.ones((2, 4)), []).shape == (2, 0)
    top = op.component_max(np.arange(4.0), [0, 3])
    assert top.shape == (2,) and top[1] == 3.0


@pytest.mark.parametrize("dtype", [np.float64, np.float32, np.int64])
def test_a_sparse_matrix_out_of_canonical_form_is_left_as_the_caller_gave_it(dtype):
    # unsorted row indices (and a duplicate): scipy sorts and sums in place,
    # and a CSC input shares its arrays with binlin's operator; the caller's
    # matrix once changed (its data and indices disagreeing for float32),
    # so a second solve of the same matrix gave another answer
    data = np.array([1, 2, 2, 1, 3, 1, 1], dtype=dtype)
    rows = np.array([1, 0, 2, 0, 1, 2, 2], dtype=np.int32)
    indptr = np.array([0, 2, 4, 7], dtype=np.int32)
    M = sp.csc_matrix((data, rows, indptr), shape=(3, 3))
    arrays = [M.data.copy(), M.indices.copy(), M.indptr.copy()]
    dense = M.toarray().astype(float)
    q = np.array([-1.0, -2.0, -3.0])
    first, second = binlin.solve_lcp(M, q), binlin.solve_lcp(M, q)
    for kept, now in zip(arrays, [M.data, M.indices, M.indptr], strict=True):
        np.testing.assert_array_equal(now, kept)
    assert first.success and second.success
    np.testing.assert_array_equal(first.z, second.z)
    np.testing.assert_allclose(first.z, binlin.solve_lcp(dense, q).z, rtol=1e-12, atol=1e-14)


def test_an_object_dtype_sparse_matrix_is_refused_in_binlins_words():
    M = sp.csr_matrix(np.array([[2.0, 1.0], [1.0, 2.0]]))
    M.data = M.data.astype(object)  # scipy builds none, but takes the data so
    with pytest.raises(binlin.ProblemError, match="^M: a scipy sparse matrix of dtype object"):
        binlin.solve_lcp(M, [-5.0, -6.0])


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda big: binlin.DenseOperator([[big, 1], [1, 2]]), "M"),
        (lambda big: binlin.BorderedOperator(np.eye(2), [big, 1]), "B"),
    ],
)
def test_operators_refuse_integers_beyond_the_float_range(make, name):
    with pytest.raises(binlin.ProblemError, match=f"^{name}: holds an integer beyond the float"):
        make(10**400)


@pytest.mark.parametrize("where", [(50, 2), (2, 50), (7, 3)])
def test_a_false_symmetry_declaration_the_sampled_check_passes_cannot_certify(where):
    # n = 300 is checked on 256 sampled entries, which one entry off passes;
    # the products of a symmetric M read rows for columns, so they (and the
    # certificate) computed M' z: with M[50, 2] -= 10 every method claimed a
    # solution whose real w[50] was negative
    rng = np.random.default_rng(0)
    n = 300
    B = rng.standard_normal((n, n)) / np.sqrt(n)
    M = B @ B.T + np.eye(n)
    M[where] -= 10.0
    q = np.full(n, 5.0)
    q[:10] = -1.0
    q[50] = 0.1
    op = binlin.DenseOperator(M, symmetric=True)  # passes the sampled check
    for method in binlin.METHODS:
        try:
            sol = binlin.solve_lcp(op, q, method=method)
        except binlin.ProblemError as exc:
            assert str(exc).startswith("symmetric: declared True but M is not symmetric (row ")
        else:
            assert not sol.success or binlin.check_lcp(M, q, sol.z).ok
    with pytest.raises(binlin.ProblemError, match=f"row {min(where)} differs from column"):
        op.matvec(np.eye(n)[min(where)])
    S = (M + M.T) / 2  # symmetric: every row is checked once, then the fast routes
    sym = binlin.DenseOperator(S, symmetric=True)
    x = rng.standard_normal(n)
    np.testing.assert_allclose(sym.matvec(x), S @ x, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("fmt", [sp.csr_matrix, sp.csc_array, sp.coo_matrix])
def test_a_bordered_operator_takes_sparse_borders(fmt):
    # they were refused with numpy's "setting an array element with a sequence"
    A = sp.csr_matrix(2.0 * np.eye(3))
    op = binlin.BorderedOperator(A, fmt(np.ones((3, 1))), fmt(np.ones((1, 3))), fmt((1, 1)))
    dense = binlin.BorderedOperator(A, np.ones(3))
    np.testing.assert_array_equal(op.to_dense(), dense.to_dense())
    bad = sp.coo_matrix(np.ones((3, 1)))
    bad.col[0] = 5
    with pytest.raises(binlin.ProblemError, match="^B: the sparse matrix's index arrays"):
        binlin.BorderedOperator(A, bad)


@pytest.mark.parametrize("sparse", [False, True])
def test_asymmetric_entry_finds_the_entry_off_in_a_block_read_in_pieces(sparse):
    from binlin.operators import asymmetric_entry

    rng = np.random.default_rng(4)
    n = 600  # more rows than one piece of the dense reading holds
    S = rng.standard_normal((n, n))
    S = S + S.T
    M = S.copy()
    M[577, 13] += 1e-3
    wrap = (
        (lambda A: SparseOperator(sp.csr_matrix(A), symmetric=False))
        if sparse
        else (lambda A: DenseOperator(A, symmetric=False))
    )
    rows = np.arange(n)
    assert asymmetric_entry(wrap(M), rows) in {(577, 13), (13, 577)}
    assert asymmetric_entry(wrap(M), rows[rows != 577]) is None
    assert asymmetric_entry(wrap(S), rows) is None
    assert asymmetric_entry(wrap(M), []) is None


@pytest.mark.parametrize("kind", ["dense", "csc", "bordered"])
def test_a_matrix_changed_in_place_after_the_problem_was_built_is_refused(kind):
    # the operator keeps values computed from M (its diagonal, |M|): an
    # edit in place under them once gave a certified wrong answer
    M = np.array([[11.0, 4.0], [4.0, 3.0]])
    A = sp.csc_matrix(M) if kind == "csc" else M
    op = (
        binlin.BorderedOperator(binlin.DenseOperator(M), np.ones((2, 1)))
        if kind == "bordered"
        else A
    )
    q = [-1.5, -3.5, -1.0] if kind == "bordered" else [-1.5, -3.5]
    p = binlin.LCP(op, q, free=[2] if kind == "bordered" else None)
    sol = binlin.solve(p)
    assert sol.success
    if kind == "csc":
        A.data *= 1.8e-12  # a change of units
    else:
        M[0, 0] = 1.1e10
    with pytest.raises(binlin.ProblemError, match="^M: the matrix was changed in place"):
        binlin.solve(p)
    with pytest.raises(binlin.ProblemError, match="^M: the matrix was changed in place"):
        binlin.check_lcp(p, None, sol.z)
