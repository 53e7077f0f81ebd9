"""What a user's lazy operator returns is checked where binlin receives it:
a wrong block, product or missing attribute is a ProblemError naming the
method, never a bare exception far away or a silently scrambled block."""

from __future__ import annotations

import numpy as np
import pytest

import binlin
from binlin.contact import ToeplitzOperator


class Lazy(binlin.AbstractOperator):
    """A minimal lazy operator; ``wrong`` makes one of its methods misbehave."""

    def __init__(self, M: np.ndarray, wrong: str = "") -> None:
        self._M, self.wrong = M, wrong
        self.shape = M.shape
        self.symmetric = bool(np.allclose(M, M.T))

    def _block(self, rows, cols):
        b = self._M[np.ix_(rows, cols)]
        if self.wrong == "transposed":
            return b.T.copy()
        if self.wrong == "short":
            return b[:, :-1]
        if self.wrong == "complex":
            return b * (1 + 1j)
        if self.wrong == "none":
            return None
        return b

    def _matvec(self, x):
        y = self._M @ x
        return np.append(y, 0.0) if self.wrong == "long product" else y


def _spd(n: int, seed: int) -> np.ndarray:
    A = np.random.default_rng(seed).standard_normal((n, n))
    return A @ A.T + n * np.eye(n)


def test_a_correct_lazy_operator_solves_with_every_method():
    M = _spd(12, 0)
    q = np.random.default_rng(1).standard_normal(12)
    ref = binlin.solve_lcp(M, q)
    for method in binlin.METHODS:
        sol = binlin.solve(binlin.LCP(Lazy(M), q), method=method)
        assert sol.success
        np.testing.assert_allclose(sol.z, ref.z, atol=1e-10)


@pytest.mark.parametrize("wrong", ["transposed", "short", "complex", "none"])
def test_a_wrong_block_is_named(wrong):
    M = _spd(6, 2)
    M[0, 1] += 1.0  # not symmetric: a transposed block differs
    op = Lazy(M, wrong)
    with pytest.raises(binlin.ProblemError, match=r"Lazy\._block: returned"):
        op.block([0, 1, 2], [3, 4])
    with pytest.raises(binlin.ProblemError, match=r"Lazy\._block: returned"):
        binlin.solve(binlin.LCP(op, -np.ones(6)))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
@pytest.mark.parametrize("where", ["all", "diagonal"])
def test_non_finite_entries_of_a_lazy_operator_are_named(bad, where):
    # found by fuzzing: NaN entries reached an eigenvalue routine, whose
    # LinAlgError escaped; the entries a lazy operator computes are checked
    # as they come back (blocks, columns, the diagonal)
    M = _spd(6, 4)
    if where == "all":
        M[:] = bad
    else:
        M[3, 3] = bad
    op = Lazy(M)
    with pytest.raises(binlin.ProblemError, match=r"Lazy\._(block|diagonal): returned NaN or inf"):
        binlin.solve(binlin.LCP(op, -np.ones(6)))
    with pytest.raises(binlin.ProblemError, match="NaN or infinite"):
        op.columns([3])
    # a stored matrix was checked when built, and its blocks are not checked again
    assert binlin.DenseOperator(_spd(6, 4)).entries_checked
    assert not op.entries_checked
    assert binlin.BorderedOperator(op, np.ones((6, 1))).entries_checked is False


def test_a_product_of_the_wrong_length_is_named():
    op = Lazy(_spd(5, 3), "long product")
    with pytest.raises(binlin.ProblemError, match=r"Lazy\._matvec: returned shape \(6,\)"):
        op.matvec(np.ones(5))


@pytest.mark.parametrize("missing", ["shape", "symmetric"])
def test_an_operator_without_shape_or_symmetric_is_refused(missing):
    op = Lazy(np.eye(3))
    del op.__dict__[missing]
    with pytest.raises(binlin.ProblemError, match=f"must set '{missing}'"):
        binlin.LCP(op, np.ones(3))


def test_toeplitz_restrict_reads_masks_and_refuses_fractions():
    T = ToeplitzOperator([2.0, 1.0, 0.5, 0.1])
    np.testing.assert_array_equal(
        T.restrict([False, True, True, False]).to_dense(), [[2.0, 1.0], [1.0, 2.0]]
    )
    for bad in ([0.5, 1.0], "ab"):
        with pytest.raises(binlin.ProblemError, match="keep: must be a list of integer"):
            T.restrict(bad)


def test_the_default_norm_of_a_lazy_operator_is_exact_without_its_dense_matrix():
    # a subclass implementing only _block: its inf-norm once came from
    # to_dense, an n x n array for an operator meant never to build one
    M = np.array([[2.0, -1.0, 0.0], [-1.0, 2.0, -5.0], [0.0, -5.0, 9.0]])

    class Lazy(binlin.AbstractOperator):
        shape, symmetric = (3, 3), True

        def _block(self, rows, cols):
            return M[np.ix_(rows, cols)]

        def _to_dense(self):
            raise AssertionError("the whole matrix was asked for")

    assert Lazy().norm_inf() == 14.0
