"""In-place BLAS and LAPACK on blocks of a larger Fortran-ordered buffer
(:mod:`binlin.engine.blas`), against numpy and scipy on copies."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import lapack

from binlin.engine import blas


def _spd(rng: np.random.Generator, k: int) -> np.ndarray:
    A = rng.standard_normal((k, k))
    return A @ A.T + k * np.eye(k)


def _buffer(rng: np.random.Generator, cap: int) -> np.ndarray:
    # garbage everywhere: the routines must read only their block
    return np.asfortranarray(rng.standard_normal((cap, cap)))


@settings(max_examples=40, deadline=None)
@given(
    k=st.integers(1, 40),
    m=st.integers(1, 6),
    off=st.integers(0, 5),
    spare=st.integers(0, 7),
    seed=st.integers(0, 2**16),
)
def test_block_routines_match_dense(k, m, off, spare, seed):
    rng = np.random.default_rng(seed)
    cap = off + k + m + spare
    buf = _buffer(rng, cap)
    S = _spd(rng, k)
    blk = buf[off : off + k, off : off + k]
    blk[...] = S
    assert blas.potrf(blk) == 0
    U = np.triu(blk)
    assert np.allclose(U.T @ U, S, rtol=1e-12, atol=1e-10 * k)

    # a block beside the factor, solved where it is stored
    B = rng.standard_normal((k, m))
    X = buf[off : off + k, off + k : off + k + m]
    X[...] = B
    blas.trsm(blk, X, trans=True)
    assert np.allclose(U.T @ X, B, atol=1e-12 * np.abs(B).max() * k)
    Y = np.asfortranarray(B.copy())
    blas.trsm(blk, Y, trans=False)
    assert np.allclose(U @ Y, B, atol=1e-12 * np.abs(B).max() * k)

    x = B[:, 0].copy()
    blas.trsv(blk, x, trans=True)
    assert np.allclose(U.T @ x, B[:, 0], atol=1e-12 * k)
    blas.trsv(blk, x, trans=False)
    assert np.allclose(U.T @ (U @ x), B[:, 0], atol=1e-11 * k)

    # C <- C - X'X on the upper triangle only
    C0 = rng.standard_normal((m, m))
    C = np.asfortranarray(C0.copy())
    blas.syrk(C, X)
    expected = C0 - X.T @ X
    assert np.allclose(np.triu(C), np.triu(expected), atol=1e-12 * max(1.0, np.abs(expected).max()))
    assert np.array_equal(np.tril(C, -1), np.tril(C0, -1))

    anorm = float(np.abs(S).sum(axis=0).max())
    # the 1-norm of a symmetric matrix from its upper triangle, the rest garbage
    sym = buf[off + k : off + k + m, off + k : off + k + m]
    sym[...] = np.triu(C0) + np.triu(C0, 1).T
    sym[np.tril_indices(m, -1)] = np.nan
    full = np.triu(C0) + np.triu(C0, 1).T
    assert blas.lansy(sym) == pytest.approx(np.abs(full).sum(axis=0).max(), rel=1e-14)
    assert blas.pocon(blk, anorm) == pytest.approx(lapack.dpocon(U, anorm)[0], rel=1e-12)


def test_potrf_reports_an_indefinite_block():
    C = np.asfortranarray(-np.eye(3))
    assert blas.potrf(C) == 1


def test_empty_arguments_are_no_ops():
    U = np.zeros((0, 0), order="F")
    blas.trsm(U, np.zeros((0, 3), order="F"), trans=True)
    blas.trsv(U, np.zeros(0), trans=False)
    blas.syrk(np.zeros((0, 0), order="F"), np.zeros((4, 0), order="F"))
    assert blas.potrf(U) == 0
    assert blas.pocon(U, 1.0) == 1.0
    assert blas.lansy(U) == 0.0


@pytest.mark.parametrize(
    "bad",
    [
        np.ascontiguousarray(np.eye(3)[:, :2] + 1.0),  # C order: rows not adjacent
        np.eye(3, dtype=np.float32),
        np.asfortranarray(np.eye(6))[::2, :3],  # every other row
    ],
)
def test_a_wrong_layout_is_refused(bad):
    U = np.asfortranarray(np.eye(bad.shape[0]))
    with pytest.raises(ValueError, match="Fortran-ordered"):
        blas.trsm(U, bad, trans=True)


def test_mismatched_shapes_are_refused():
    # the routines write where the shapes say: a wrong one must not reach BLAS
    U = np.asfortranarray(np.eye(3))
    with pytest.raises(ValueError, match="3 x 3 block"):
        blas.trsm(np.asfortranarray(np.eye(2)), np.zeros((3, 2), order="F"), trans=True)
    with pytest.raises(ValueError, match="4 x 4 block"):
        blas.trsv(U, np.zeros(4), trans=False)
    with pytest.raises(ValueError, match="2 x 2 block"):
        blas.syrk(np.zeros((3, 3), order="F"), np.zeros((5, 2), order="F"))
    with pytest.raises(ValueError, match="3 x 3 block"):
        blas.potrf(np.zeros((3, 2), order="F"))
