"""The Siconos LCP and MLCP test collections (``../shared/data``), read and
solved by every method.

The data live outside the repository (set ``BINLIN_SICONOS_DATA`` to the
folder holding ``siconos-lcp/`` and ``siconos-mlcp/``); the module is
skipped when they are absent.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import binlin
from binlin import io

DATA = Path(
    os.environ.get("BINLIN_SICONOS_DATA", Path(__file__).resolve().parents[2] / "shared" / "data")
)
LCP_DIR, MLCP_DIR = DATA / "siconos-lcp", DATA / "siconos-mlcp"
if not LCP_DIR.is_dir() or not MLCP_DIR.is_dir():
    pytest.skip(f"Siconos collections not found under {DATA}", allow_module_level=True)

LCP_FILES = sorted(LCP_DIR.glob("*.dat"))
MLCP_FILES = sorted(MLCP_DIR.glob("*_mlcp.dat"))
METHODS = ["resolve", "storage", "schur", "factor", "lemke", "auto"]

#: P-matrices, per the data README (checked there by enumerating minors)
P_CASES = {"lcp_deudeu", "lcp_exp_murty", "lcp_exp_murty2", "lcp_ortiz", "lcp_trivial"}
#: no solution: w_1 = -z_2 - z_3 - 1e-4 < 0 for every z >= 0 (checked below)
INFEASIBLE = {"lcp_Pang_isolated_sol_perturbed"}
#: MLCP files whose whole-matrix form is not square (its block form is read)
NON_SQUARE = {"Rectangular_mlcp"}

NON_SUCCESS = {
    binlin.Status.SINGULAR,
    binlin.Status.INFEASIBLE,
    binlin.Status.MAX_ITERATIONS,
    binlin.Status.NOT_VERIFIED,
    binlin.Status.NUMERICAL_ERROR,
}


def _dense_twin(path: Path) -> str:
    return path.stem.removesuffix("_block")


def test_collection_is_complete():
    assert len(LCP_FILES) == 20 and len(MLCP_FILES) == 18
    assert P_CASES | INFEASIBLE <= {f.stem for f in LCP_FILES}


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("path", LCP_FILES, ids=lambda p: p.stem)
def test_lcp_collection(path, method):
    p = io.read_siconos_lcp(path)
    sol = binlin.solve(p, method=method)
    # the reported outcome is always consistent with the certificate
    assert sol.success == sol.residuals().ok == (sol.status is binlin.Status.SOLVED)
    if not sol.success:
        assert sol.status in NON_SUCCESS
    if _dense_twin(path) in P_CASES:
        assert sol.success, f"{path.stem} is a P-matrix case: {sol.summary()}"
    if path.stem in INFEASIBLE:
        assert not sol.success
    if method == "auto":
        lem = binlin.solve(p, method="lemke")
        assert sol.success or not lem.success, "auto must succeed where lemke verifies a solution"
        assert sol.success or path.stem in INFEASIBLE


def test_infeasible_case_is_really_infeasible():
    p = io.read_siconos_lcp(LCP_DIR / "lcp_Pang_isolated_sol_perturbed.dat")
    M = p.operator.to_dense()
    # row 0: w_0 = M[0] z + q_0 with M[0] <= 0 and q_0 < 0, so w_0 < 0 for all z >= 0
    assert np.all(M[0] <= 0) and p.q[0] < 0
    assert binlin.solve(p, method="lemke").status is binlin.Status.INFEASIBLE


@pytest.mark.parametrize(
    "path", [f for f in LCP_FILES if f.stem.endswith("_block")], ids=lambda p: p.stem
)
def test_block_twins_equal_dense(path):
    sparse = io.read_siconos_lcp(path)
    dense = io.read_siconos_lcp(LCP_DIR / f"{_dense_twin(path)}.dat")
    assert isinstance(sparse.operator, binlin.SparseOperator)
    np.testing.assert_array_equal(sparse.operator.to_dense(), dense.operator.to_dense())
    np.testing.assert_array_equal(sparse.q, dense.q)
    a, b = binlin.solve(sparse), binlin.solve(dense)
    assert a.success and b.success
    np.testing.assert_allclose(a.z, b.z, rtol=1e-13, atol=1e-15)


#: MLCP files binlin does not solve to the certificate, and why. deltasigma
#: (n = 221, 65 free rows, cond(M) ~ 8e10): principal pivoting meets a
#: singular block and Lemke's answer has a zone force of -0.9 max|z|; an
#: earlier normwise certificate passed a candidate with an equality residual
#: of 968 on a row whose terms are ~1e3, which the componentwise one rejects.
#: Its equality block M(F, F) has full rank (no dependent rows to drop), and
#: Siconos's own MLCP test collection has this file commented out.
MLCP_UNSOLVED = {"deltasigma_mlcp"}


def _read_mlcp(path: Path) -> binlin.LCP:
    if path.stem in NON_SQUARE:
        with pytest.raises(binlin.ProblemError, match="form='blocks'"):
            io.read_siconos_mlcp(path)
        return io.read_siconos_mlcp(path, form="blocks")
    return io.load(path)


@pytest.mark.parametrize("path", MLCP_FILES, ids=lambda p: p.stem)
def test_mlcp_forms_agree(path):
    if path.stem in NON_SQUARE:
        pytest.skip("the whole-matrix form is not square")
    whole = io.read_siconos_mlcp(path, form="whole")
    blocks = io.read_siconos_mlcp(path, form="blocks")
    np.testing.assert_array_equal(whole.operator.to_dense(), blocks.operator.to_dense())
    np.testing.assert_array_equal(whole.q, blocks.q)
    np.testing.assert_array_equal(whole.free, blocks.free)


@pytest.mark.parametrize("method", ["auto", "lemke"])
@pytest.mark.parametrize("path", MLCP_FILES, ids=lambda p: p.stem)
def test_mlcp_collection_solved(path, method):
    p = _read_mlcp(path)
    assert p.free.any()
    sol = binlin.solve(p, method=method)
    assert sol.success == sol.residuals().ok
    if path.stem in MLCP_UNSOLVED:
        # honest non-success: a clear status, never a false success
        assert not sol.success and sol.status is not binlin.Status.SOLVED, sol.summary()
        return
    assert sol.success, f"{path.stem}: {sol.summary()}"
    assert sol.active[p.free].all()
