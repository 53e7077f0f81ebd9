"""The sparse-storage benchmark on small cases: it runs, both storages give
the same certified answer, and it writes its report. (Correctness only; the
timings it writes are not asserted.)"""

import json

import numpy as np
import pytest
import scipy.sparse as sp

import binlin
from validation import bench_sparse


@pytest.mark.parametrize("family", list(bench_sparse.FAMILIES))
def test_each_family_is_a_mixed_spd_problem(family):
    M, q = bench_sparse.FAMILIES[family](400)
    assert sp.issparse(M) and abs(M - M.T).max() == 0.0
    assert np.linalg.eigvalsh(M.toarray()).min() > 0.0
    sol = binlin.solve(binlin.LCP(M, q))
    assert sol.success
    assert 0 < np.count_nonzero(sol.active) < M.shape[0]  # some zones at each branch


def test_main_writes_the_report(tmp_path):
    argv = ["--sizes", "300", "--repeats", "1", "--out", str(tmp_path)]
    assert bench_sparse.main(argv) == 0
    rows = json.loads((tmp_path / "bench_sparse.json").read_text())["rows"]
    assert {r["family"] for r in rows} == set(bench_sparse.FAMILIES)
    for r in rows:
        assert r["sparse_success"] and r["dense_success"] and r["difference"] < 1e-9
    assert "dense / sparse" in (tmp_path / "bench_sparse.md").read_text()
