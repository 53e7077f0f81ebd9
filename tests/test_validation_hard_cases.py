"""Every hard case of validation/hard_cases.py at a small size, as a
regression test of correctness (never of time)."""

from __future__ import annotations

import numpy as np
import pytest

import binlin
from binlin import testing
from binlin.engine.kernel import ACTIVE, LOWER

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


def test_mixed_units_per_zone_is_solved_by_the_default_kernel():
    rec = hard_cases.mixed_units(n=40)
    raw = next(
        r for r in rec["rows"] if r["units"].startswith("per-zone") and r["scaling"] == "none"
    )
    assert raw["binlin"]["success"] and raw["binlin"]["err_z"] < 1e-8, raw
    assert raw["binlin"]["method"] == "factor", raw  # judged in its own units, no Lemke rescue
    assert "per-zone units (1e-4..1e4), none: binlin solved (factor, " in rec["verdict"]


def test_symmetric_scaling_maps_back_exactly():
    pl = testing.bordered_contact_planted(20, np.random.default_rng(3), fraction=0.5)
    scaled, s = hard_cases.symmetric_scaling(pl.problem)
    assert np.allclose(np.diag(scaled.operator.to_dense())[:20], 1.0)
    sol = binlin.solve(scaled)
    assert sol.success
    np.testing.assert_allclose(s * sol.z, pl.z, rtol=1e-10, atol=1e-12 * np.abs(pl.z).max())


def test_ill_conditioned_verdict_follows_the_results(monkeypatch):
    solve = hard_cases._binlin

    def uncertified_when_tight(problem, z_ref, **kw):
        rec, sol = solve(problem, z_ref, **kw)
        if kw.get("tol") == 1e-12:
            rec["success"] = False
        return rec, sol

    rec = hard_cases.ill_conditioned(n=30)
    assert rec["ok"] and rec["verdict"].count("every answer is certified") == 2
    monkeypatch.setattr(hard_cases, "_binlin", uncertified_when_tight)
    rec = hard_cases.ill_conditioned(n=30)
    k = len(rec["rows"])
    assert not rec["ok"]
    assert "(1e-9) every answer is certified" in rec["verdict"]
    assert f"at tol=1e-12 only 0 of {k} answers are certified" in rec["verdict"]


def test_degenerate_zones_are_measured_against_the_planted_solution(monkeypatch):
    # binlin's own answer, refined, is no independent check where a solution is planted
    seen, original = [], hard_cases.reference

    def reference(problem):
        seen.append(problem.name)
        return original(problem)

    monkeypatch.setattr(hard_cases, "reference", reference)
    rec = hard_cases.degenerate_contact(n=40)
    assert rec["ok"] and seen == ["flat punch"]


def test_exponential_examples_take_the_pivots_the_description_states():
    rec = hard_cases.cycling_and_exponential(sizes=(6, 8))
    assert "``2^n - 1`` pivots on the upper orientation and one on the lower" in " ".join(
        rec["description"].split()
    )
    for r in rec["rows"]:
        if r.get("policy") == "single" and "n" in r:
            n, upper = r["n"], r["case"].endswith("upper")
            assert r["binlin"]["iterations"] == (2**n - 1 if upper else 1), r


_DEGENERATE_SIZES = sorted(
    {
        a["n"]
        for fn, *sizes in hard_cases.HARD_CASES
        if fn is hard_cases.degenerate_contact
        for a in sizes
    }
)


@pytest.mark.parametrize("n", _DEGENERATE_SIZES)  # the quick and the full size
def test_flat_punch_is_in_contact_over_the_punch_only_with_its_largest_force_at_an_edge(n):
    rec = hard_cases.degenerate_contact(n=n)
    punch = next(r for r in rec["rows"] if r["case"] == "flat punch, sharp edges")
    assert rec["ok"], rec["verdict"]
    assert punch["outside_in_contact"] == 0
    assert punch["largest_force_zone"] in punch["punch_edges"]
    assert punch["binlin"]["edge_over_centre"] > 1
    assert f"(F = {punch['load']:.3g}): 0 zone(s) outside the punch in contact" in rec["verdict"]
    assert f"zone {punch['largest_force_zone']}, an edge of the punch" in rec["verdict"]


@pytest.mark.parametrize("n", [30, 60, 300])
def test_closing_load_is_where_the_step_around_the_punch_first_closes(n):
    x = np.linspace(0, 1, n)
    W = testing.contact_kernel(n, 0.05)
    punch = np.abs(x - 0.5) <= 0.2
    load = hard_cases._closing_load(W, punch, 0.01)
    for factor, closed in ((1 - 1e-6, False), (1 + 1e-3, True)):
        p = hard_cases._contact_lcp(W, np.where(punch, 0.0, 0.01), factor * load, "punch")
        sol = binlin.solve(p)
        assert sol.success
        assert bool(np.any(sol.z[:n][~punch] > 0)) is closed
        assert np.all(sol.z[:n][punch] > 0)


def test_flat_punch_loaded_past_its_step_is_not_correct_and_says_so(monkeypatch):
    # the load of the first version, F = 1: every zone in contact, the largest force at the end
    monkeypatch.setattr(hard_cases, "_closing_load", lambda W, punch, step: 2.0)
    rec = hard_cases.degenerate_contact(n=60)
    punch = rec["rows"][-1]
    assert not rec["ok"]
    assert punch["outside_in_contact"] == 36 and punch["largest_force_zone"] == 0
    assert "36 zone(s) outside the punch in contact" in rec["verdict"]
    assert "zone 0, NOT an edge of the punch (zones 18 and 41)" in rec["verdict"]


def test_degenerate_zone_reversals_are_counted_from_the_trace(monkeypatch):
    planted, solve = testing.planted, hard_cases._binlin
    built, sols = [], {}

    def keep_planted(*args, **kwargs):
        built.append(planted(*args, **kwargs))
        return built[-1]

    def keep_solution(problem, z_ref, **kw):
        rec, sol = solve(problem, z_ref, **kw)
        sols[problem.name] = sol
        return rec, sol

    monkeypatch.setattr(testing, "planted", keep_planted)
    monkeypatch.setattr(hard_cases, "_binlin", keep_solution)
    rec = hard_cases.degenerate_contact(n=60)
    deg = built[0]
    zones = set(np.flatnonzero((deg.z == 0) & (deg.w == 0)).tolist())
    sol = sols["degenerate"]
    later = [i for r in sol.trace[1:] for i in r.toggled.tolist() if i in zones]
    row = rec["rows"][0]
    assert row["degenerate"] == len(zones) == 15
    assert row["reversed"] == len(set(later)) > 0 and row["reversals"] == len(later)
    assert row["end_active"] == sum(bool(sol.active[i]) for i in zones)
    assert "do not toggle" not in rec["verdict"]
    assert (
        f"{row['reversed']} of 15 zones of zero force and zero gap reversed after the first "
        f"estimate ({row['reversals']} reversals), {row['end_active']} end active"
    ) in rec["verdict"]


def test_ill_conditioned_says_how_many_zones_took_the_other_branch(monkeypatch):
    import dataclasses

    original = hard_cases.reference

    def one_zone_off(problem):  # a reference whose branch differs from binlin's in one zone
        ref = original(problem)
        state = binlin.solve(problem).state.copy()
        k = int(np.flatnonzero(~problem.free)[0])
        state[k] = LOWER if state[k] == ACTIVE else ACTIVE
        return dataclasses.replace(ref, state=state)

    monkeypatch.setattr(hard_cases, "reference", one_zone_off)
    rec = hard_cases.ill_conditioned(n=30)
    assert all(r["other_branch"] == 1 for r in rec["rows"])
    assert "(1 zone(s) of that instance on the other branch" in rec["verdict"]

    def on_binlins_branches(problem):  # the refined answer of binlin's own branch choice
        ref = original(problem)
        return dataclasses.replace(ref, state=binlin.solve(problem).state)

    monkeypatch.setattr(hard_cases, "reference", on_binlins_branches)
    rec = hard_cases.ill_conditioned(n=30)
    assert all(r["other_branch"] == 0 for r in rec["rows"])
    assert "(every zone of that instance on the reference's branch)" in rec["verdict"]


@pytest.mark.parametrize(
    "success, err, says",
    [(True, 1e-3, "certified, but the error is above 1e-8"), (False, 1e-3, "not certified")],
)
def test_mixed_units_verdict_says_what_is_wrong(monkeypatch, success, err, says):
    solve = hard_cases._binlin

    def wrong_in_si(problem, z_ref, **kw):
        rec, sol = solve(problem, z_ref, **kw)
        if problem.name == "contact in SI units":
            rec.update(success=success, err_z=err)
        return rec, sol

    monkeypatch.setattr(hard_cases, "_binlin", wrong_in_si)
    rec = hard_cases.mixed_units(n=40)
    assert not rec["ok"]
    assert f" - NOT correct in SI (Pa, m), none: {says}" in rec["verdict"]


def test_long_pivot_sequences_start_from_one_zone_in_contact_as_described(monkeypatch):
    solve, starts = hard_cases._binlin, []

    def keep_start(problem, z_ref, **kw):
        starts.append(kw["init"])
        return solve(problem, z_ref, **kw)

    monkeypatch.setattr(hard_cases, "_binlin", keep_start)
    rec = hard_cases.long_pivot_sequences(n=40, updates=50)
    assert [int(s.sum()) for s in starts] == [1, 1]
    assert "starting from one zone in contact" in " ".join(rec["description"].split())
    for r in rec["rows"]:
        b = r["binlin_single_pivots"]
        assert b["iterations"] >= 10  # the other zones came in one at a time
        assert (
            f"{b['status']} in {b['iterations']} pivots, error {b['err_z']:.1e}" in rec["verdict"]
        )


def test_cycling_and_near_singular_verdicts_give_their_numbers():
    rec = hard_cases.cycling_and_exponential(sizes=(6,))
    block = rec["rows"][0]["binlin"]
    assert rec["rows"][0]["policy"] == "block" and not block["success"]
    assert (
        f"block_cycling: {block['status']} after {block['iterations']} iterations" in rec["verdict"]
    )
    rec = hard_cases.near_singular_psd(n=30)
    for r in rec["rows"]:
        assert (
            f"delta={r['delta']:g}: solved via factor, w error {r['binlin']['err_w']:.1e}"
            in (rec["verdict"])
        )
