"""Every hard case of validation/hard_cases.py at a small size, as a
regression test of correctness (never of time)."""

from __future__ import annotations

import numpy as np
import pytest

import binlin
from binlin import testing

pytest.importorskip("binlin.qp")

from validation import hard_cases  # noqa: E402


@pytest.mark.parametrize(
    "fn, kwargs",
    [(fn, small) for fn, _, small in hard_cases.HARD_CASES if fn is not hard_cases.mixed_units],
    ids=lambda v: getattr(v, "__name__", ""),
)
def test_hard_case_correct(fn, kwargs):
    rec = fn(**kwargs)
    assert rec["rows"]
    assert rec["ok"], rec["verdict"]


def test_ill_conditioned_reaches_cond_1e11():
    rec = hard_cases.ill_conditioned(n=60)
    assert max(r["cond_W"] for r in rec["rows"]) > 1e11


def test_storage_matrix_error_is_recovered_by_the_final_resolve():
    rec = hard_cases.long_pivot_sequences(n=40, updates=300)
    for r in rec["rows"]:
        last = r["history"][-1]
        assert last["updates"] == 300
        assert last["resolved_error"] <= max(last["iterate_error"], 1e-14)


def test_no_solution_status_is_infeasible():
    rec = hard_cases.no_or_many_solutions(n=20)
    for r in rec["rows"]:
        if r["expected"] == "none":
            assert r["status"] == "infeasible" and not r["success"] and r["proved"]
    assert rec["ok"]


def test_mixed_units_rescaled_is_correct():
    rec = hard_cases.mixed_units(n=40)
    for r in rec["rows"]:
        if r["scaling"] == "rescaled units" or r["units"] == "consistent units":
            assert r["binlin"]["success"] and r["binlin"]["err_z"] < 1e-8, r


def test_mixed_units_raw_si_is_correct():
    rec = hard_cases.mixed_units(n=40)
    raw = next(r for r in rec["rows"] if r["units"] == "SI (Pa, m)" and r["scaling"] == "none")
    assert raw["binlin"]["err_z"] < 1e-8, raw


def test_symmetric_scaling_maps_back_exactly():
    pl = testing.bordered_contact_planted(20, np.random.default_rng(3), fraction=0.5)
    scaled, s = hard_cases.symmetric_scaling(pl.problem)
    assert np.allclose(np.diag(scaled.operator.to_dense())[:20], 1.0)
    sol = binlin.solve(scaled)
    assert sol.success
    np.testing.assert_allclose(s * sol.z, pl.z, rtol=1e-10, atol=1e-12 * np.abs(pl.z).max())
