"""The validation suite's machinery: the theorem-coverage check, the
cross-checks and energy analysis, the qpbenchmark-style summary, and the
report builder on a tiny collection."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import binlin
from binlin import testing

pytest.importorskip("binlin.qp")

from validation import problems, report, speed_error, suite  # noqa: E402
from validation.reference import reference  # noqa: E402
from validation.report import write_report  # noqa: E402


def _tiny_collection():
    rng = np.random.default_rng(11)
    pl = testing.bordered_contact_planted(30, rng, fraction=0.4)
    cov, why = problems.theorem_coverage(pl.problem)
    beam = problems.beam_contact(20, bending=30.0)
    bcov, bwhy = problems.theorem_coverage(beam)
    nonsym = testing.planted(testing.pd_nonsym_matrix(12, rng), rng, name="nonsym")
    return [
        problems.Case("contact", "contact", pl.problem, pl.z, cov, why),
        problems.Case("beam", "beam", beam, None, bcov, bwhy),
        problems.Case("nonsym", "P", nonsym.problem, nonsym.z, False, "not symmetric"),
    ], [problems.Unavailable("missing thing", "somewhere", "ImportError: not here")]


def test_coverage_of_decaying_kernel_and_beam():
    p = testing.bordered_contact(25, np.random.default_rng(0))
    assert problems.theorem_coverage(p)[0]
    covered, why = problems.theorem_coverage(problems.beam_contact(25, bending=30.0))
    assert not covered and "decay" in why
    assert problems.theorem_coverage(testing.random_spd(5, np.random.default_rng(0)))[0] is False


def test_influence_decays_in_two_dimensions():
    g = np.arange(4.0)
    X, Y = np.meshgrid(g, g, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel()])
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    assert problems.influence_decays(1.0 / (1.0 + d), pts)
    # the same matrix read along the index order of a 2-D grid does not decay
    assert not problems.influence_decays(1.0 / (1.0 + d))


def test_energy_analysis_detects_rises():
    # a beam-bending case on which the energy rises (section 8), taken as covered:
    # the default's rise comes at a step whose removal chain released zones of
    # positive force, not a reversal of the paper's, so it is binlin's
    beam = problems.beam_contact(30, bending=30.0)
    sol = binlin.solve(beam)
    e = suite.energy_analysis(sol, covered=True)
    assert sol.success
    assert e["rises"] > 0 and e["theorem_violated"] and not e["counterexample"]
    # the paper's rule alone rises too: replayed, that is the paper's iteration's
    sol = binlin.solve(beam, policy="block")
    e = suite.energy_analysis(sol, covered=True)
    assert e["rises"] > 0 and e["counterexample"] and not e["theorem_violated"]
    # energies that are not those of the iterates are binlin's to answer for
    trace = list(sol.trace)
    k = e["rise_at"][0]
    trace[k] = dataclasses.replace(trace[k], energy=trace[k].energy * (1 + 1e-6))
    e = suite.energy_analysis(dataclasses.replace(sol, trace=tuple(trace)), covered=True)
    assert e["rises"] > 0 and e["theorem_violated"] and not e["counterexample"]
    # and a decaying-kernel contact where the theorem holds
    sol = binlin.solve(testing.bordered_contact(60, np.random.default_rng(2), fraction=0.3))
    e = suite.energy_analysis(sol, covered=True)
    assert e["rises"] == 0 and not e["theorem_violated"]
    assert sum(v["falls"] + v["rises"] + v["flat"] for v in e["by_rule"].values()) == e["steps"]


def test_the_gaussian_kernel_is_a_counterexample_to_section_5_not_a_wrong_answer():
    # the paper's hypothesis holds (W SPD, columns decaying), yet its iteration
    # raises U; the report says so and does not call binlin's answer wrong
    case = next(c for c in problems.collection(quick=True)[0] if c.name == "gaussian kernel n=4")
    assert case.covered
    rec = suite.crosscheck(case)
    assert rec["binlin"]["success"] and rec["energy"]["rises"] == 1
    assert rec["energy"]["counterexample"] and not rec["energy"]["theorem_violated"]
    assert rec["energy_by_policy"]["block"]["counterexample"]
    assert report.assess({"suite": {"cases": [rec]}}) == {"wrong": [], "unsettled": []}
    md = "\n".join(report._headline_md({"suite": {"cases": [rec], "unavailable": []}}))
    assert "counterexamples to the paper's claim" in md and "violated in 0" in md


def test_crosscheck_records():
    cases, _ = _tiny_collection()
    rec = suite.crosscheck(cases[0])
    assert rec["binlin"]["success"] and rec["binlin"]["err_known_z"] < 1e-12
    solved = [q for q in rec["qp"] if q.get("solved")]
    assert solved, rec["qp"]
    assert min(q["err_z"] for q in solved) < 1e-8
    assert all(k["same_iterations"] for k in rec["kernels"].values() if "same_iterations" in k)
    rec = suite.crosscheck(cases[2])
    assert rec["qp"] == [] and "not symmetric" in rec["qp_reason"]
    assert rec["objective"]["history"] == []


def test_report_builder_writes_everything(tmp_path):
    cases, missing = _tiny_collection()
    results = {"meta": {"quick": True}, "suite": suite.run_suite(cases, missing, progress=False)}
    paths = write_report(results, tmp_path)
    md = paths["md"].read_text()
    for c in cases:
        assert c.name in md
    assert "not available: ImportError: not here" in md
    assert "1 source not available" in md  # and said in the headline
    data = json.loads(paths["json"].read_text())
    assert [c["name"] for c in data["suite"]["cases"]] == [c.name for c in cases]
    pytest.importorskip("matplotlib")
    for name in ("energy.png", "objective.png"):
        assert (tmp_path / name).stat().st_size > 1000
        assert f"]({name})" in md


def _run(config, size, seconds, err, kind="qp", claimed=True, family="contact x"):
    return {"family": family, "size": size, "config": config, "kind": kind,
            "seconds": seconds, "err_z": err, "claimed": claimed}  # fmt: skip


def test_sgm_and_summary():
    assert speed_error.sgm(np.array([2.0, 2.0, 2.0]), 1e-3) == pytest.approx(2.0)
    assert speed_error.sgm(np.array([1.0, 100.0]), 0.0) == pytest.approx(10.0)
    assert speed_error.sgm(np.zeros(3), 1e-17) == 0.0  # not the -1e-32 of rounding
    runs = [
        _run(c, s, t, e, k, family="f")
        for s in (10, 20)
        for c, k, t, e in (("binlin default", "binlin", 0.01, 1e-15), ("peer", "qp", 1.0, 1e-7))
    ]
    summary = {e["config"]: e for e in speed_error.summarise(runs)}
    assert summary["binlin default"]["success_1e-09"] == 1.0
    assert summary["peer"]["success_1e-06"] == 1.0 and summary["peer"]["success_1e-09"] == 0.0
    assert summary["binlin default"]["time_factor"] == pytest.approx(1.0)
    # both factors are ratios of the shifted geometric means, as documented
    for key in ("time", "error"):
        ratio = summary["peer"][f"sgm_{key}"] / summary["binlin default"][f"sgm_{key}"]
        assert summary["peer"][f"{key}_factor"] == pytest.approx(ratio)


def test_a_run_that_does_not_claim_success_counts_as_failed():
    # an accurate answer the solver itself calls a failure is charged the
    # time budget and error 1, as a skipped run is (qpbenchmark's rule)
    runs = [
        _run("peer", 10, 0.01, 1e-12, claimed=False),
        _run("peer", 20, 0.02, 1e-12),
        {"family": "contact x", "size": 10, "config": "slow", "kind": "qp", "skipped": "budget"},
        _run("slow", 20, 5.0, 1e-12),
    ]
    summary = {e["config"]: e for e in speed_error.summarise(runs, budget=30.0)}
    peer, slow = summary["peer"], summary["slow"]
    assert (peer["ran"], peer["claimed"]) == (2, 1) and (slow["ran"], slow["claimed"]) == (1, 1)
    assert peer["sgm_time"] == pytest.approx(speed_error.sgm(np.array([30.0, 0.02]), 1e-3))
    assert peer["sgm_error"] == pytest.approx(speed_error.sgm(np.array([1.0, 1e-12]), 1e-17))
    assert peer["success_1e-09"] == 0.5
    md = "\n".join(report._speed_md({"summary": list(summary.values()), "runs": runs}))
    assert "| 2/2 (1 failed) |" in md and "| 1/2 |" in md


def test_headline_picks_fastest_accurate_peer():
    runs = [
        _run("binlin default", 1000, 0.01, 1e-14, "binlin"),
        _run("fast sloppy", 1000, 0.02, 1e-4),
        _run("fast but failed", 1000, 0.03, 1e-12, claimed=False),
        _run("slow exact", 1000, 1.0, 1e-12),
        _run("binlin default", 3000, 0.1, 1e-14, "binlin"),
    ]
    h = speed_error.headline(runs)
    assert h["size"] == 1000 and h["target_size"] == 1000
    assert h["peer"] == "slow exact" and h["ratio"] == pytest.approx(100.0) and h["ratio_ok"]
    assert h["binlin_error_ok"]
    text = "\n".join(report._speed_headline({"headline": h, "summary": []}))
    assert "Contact problems at n = 1000 (speed" in text and "largest" not in text


def test_headline_without_n_1000_is_at_the_largest_size_and_says_so():
    # `--parts speed --sizes 4,8`: the headline is at n = 8, not empty
    runs = [_run("binlin default", n, 1e-4, 1e-15, "binlin") for n in (4, 8)]
    runs += [_run("DAQP", n, 1e-3, 1e-14) for n in (4, 8)]
    h = speed_error.headline(runs)
    assert h["available"] and h["size"] == 8 and h["peer"] == "DAQP"
    text = "\n".join(report._speed_headline({"headline": h, "summary": []}))
    assert (
        "n = 8 (speed against error; the largest size run, the issue states its targets at "
        "n = 1000)" in text
    )
    assert "binlin default: 0.1 ms" in text and "ratio: **10.0x**" in text
    # no binlin default at that size: the headline says why it has no numbers
    h = speed_error.headline([_run("DAQP", 8, 1e-3, 1e-14)])
    text = "\n".join(report._speed_headline({"headline": h, "summary": []}))
    assert "binlin's default did not run at n = 8, so no headline numbers" in text
    text = "\n".join(report._speed_headline({"headline": speed_error.headline([])}))
    assert "no contact problem ran, so no headline numbers" in text


def test_long_reasons_are_given_whole_in_notes():
    notes = report._Notes()
    reason = "problem: the energy QP is not convex with the free variables kept, and more"
    assert notes.cell("short") == "short"
    cell = notes.cell(reason)
    assert cell == reason[:50].rstrip() + "... [1]"
    assert notes.cell(reason) == cell  # the same text, the same note
    assert notes.cell("x" * 60).endswith("... [2]")
    assert notes.lines() == ["", f"* [1] {reason}", "* [2] " + "x" * 60]


def test_plots_section_says_why_there_are_none():
    assert "(matplotlib not installed: no plots)" in report.markdown({}, None)
    md = report.markdown({}, [])
    assert "matplotlib" not in md and "(no plotted data in these parts)" in md


def test_speed_plot_labels_only_decades(tmp_path):
    plt = pytest.importorskip("matplotlib.pyplot")
    from matplotlib.ticker import NullFormatter

    fig, ax = plt.subplots()
    ax.set_xscale("log")
    ax.scatter([2e-3, 7e-3], [1.0, 2.0])  # less than a decade: minor labels by default
    report._decade_xaxis(ax, [2e-3, 7e-3])
    fig.canvas.draw()
    assert ax.get_xlim() == pytest.approx((1e-3, 1e-2))
    assert isinstance(ax.xaxis.get_minor_formatter(), NullFormatter)
    assert not any(t.get_text() for t in ax.get_xticklabels(minor=True))
    lo, hi = ax.get_xlim()
    shown = [x for x in ax.xaxis.get_majorticklocs() if lo <= x <= hi]
    assert shown == pytest.approx([1e-3, 1e-2])  # two decades, labelled
    plt.close(fig)


def test_reference_is_verified_and_accurate():
    pl = testing.bordered_contact_planted(80, np.random.default_rng(5), fraction=0.5, length=1.0)
    ref = reference(pl.problem)
    assert ref.certificate.ok and ref.certificate.tol == 1e-12
    assert np.abs(ref.z - pl.z).max() <= 1e-12 * np.abs(pl.z).max() * 1e3


def test_speed_error_quick_run(monkeypatch):
    monkeypatch.setattr(speed_error, "QUICK_SIZES", (30,))
    out = speed_error.run_speed_error(quick=True, repeats=1, progress=False)
    timed = [r for r in out["runs"] if "seconds" in r]
    assert {r["config"] for r in timed} >= {"binlin default", "binlin storage"}
    assert all(r["err_z"] < 1e-10 for r in timed if r["kind"] == "binlin")
    assert out["headline"]["available"] and out["headline"]["binlin_error_ok"]


def test_short_configurations_get_more_rounds(monkeypatch):
    # a run of a few milliseconds is timed in more rounds than `repeats`,
    # up to FAST_ROUNDS; a slow one is not
    assert speed_error._more_rounds([0.01] * 5)
    assert not speed_error._more_rounds([0.01] * speed_error.FAST_ROUNDS)
    assert not speed_error._more_rounds([0.5] * 5)
    assert not speed_error._more_rounds([0.09] * 12)  # FAST_BUDGET spent
    monkeypatch.setattr(speed_error, "QUICK_SIZES", (30,))
    monkeypatch.setattr(speed_error, "EVICT_BYTES", 1 << 16)
    out = speed_error.run_speed_error(quick=True, repeats=2, progress=False)
    rounds = {r["config"]: len(r["times"]) for r in out["runs"] if "times" in r}
    assert rounds["binlin default"] == speed_error.FAST_ROUNDS


def test_missing_shared_data_is_reported_not_skipped(monkeypatch, tmp_path):
    # a clone without ../shared/data beside it: the Siconos sources are
    # listed as unavailable (with the folder looked for), not silently empty
    pytest.importorskip("binlin.io")
    monkeypatch.setattr(problems, "DATA_DIR", tmp_path / "nowhere")
    cases = problems._siconos_cases(quick=True)
    missing = [c for c in cases if isinstance(c, problems.Unavailable)]
    assert {c.family for c in missing} == {"Siconos LCP", "Siconos MLCP"}
    assert all("no data folder" in c.reason and "nowhere" in c.reason for c in missing)
    assert not any(isinstance(c, problems.Case) for c in cases)


def test_an_unreadable_siconos_file_is_reported_with_its_reader(monkeypatch, tmp_path):
    # the reason names the binlin.io function that refused the file
    io = pytest.importorskip("binlin.io")
    for folder, name in (("siconos-lcp", "lcp_bad"), ("siconos-mlcp", "bad_mlcp")):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / f"{name}.dat").write_text("not a number\n")
    monkeypatch.setattr(problems, "DATA_DIR", tmp_path)
    reasons = {c.name: c.reason for c in problems._siconos_cases(quick=True)}
    assert set(reasons) == {"lcp_bad", "bad_mlcp"}
    for name, reader in (("lcp_bad", "read_siconos_lcp"), ("bad_mlcp", "read_siconos_mlcp")):
        assert reasons[name].startswith(f"{reader}: ") and callable(getattr(io, reader))


def test_an_mlcp_file_whose_whole_form_is_refused_is_read_in_its_block_form(monkeypatch, tmp_path):
    # Siconos' Rectangular_mlcp holds a whole-matrix M of 3 x 2 for n = m = 1
    # beside a square block form, which is solvable
    source = problems.DATA_DIR / "siconos-mlcp" / "Rectangular_mlcp.dat"
    if not source.is_file():
        pytest.skip(f"no {source}")
    (tmp_path / "siconos-mlcp").mkdir()
    (tmp_path / "siconos-mlcp" / source.name).write_bytes(source.read_bytes())
    monkeypatch.setattr(problems, "DATA_DIR", tmp_path)
    (case,) = [c for c in problems._siconos_cases(quick=True) if c.name == source.stem]
    assert isinstance(case, problems.Case) and case.note.startswith("block form: the whole")
    assert case.problem.n == 2 and binlin.solve(case.problem).success


def test_crosscheck_records_what_settles_a_failure():
    cases, _ = _tiny_collection()
    rec = suite.crosscheck(cases[0])
    assert rec["known"] and not rec["binlin"]["proved_infeasible"]
    assert any(q.get("verified") for q in rec["qp"])
    # no solution, and a Farkas certificate proves it: settled, and not wrong
    p = binlin.LCP([[1.0, -1.0], [-1.0, 1.0]], [-1.0, -1.0])
    rec = suite.crosscheck(problems.Case("infeasible", "none", p))
    assert not rec["known"] and rec["binlin"]["proved_infeasible"]
    assert report.assess({"suite": {"cases": [rec]}}) == {"wrong": [], "unsettled": []}


def test_a_speed_reference_that_fails_is_binlins_failure(monkeypatch):
    def reference(problem):
        raise binlin.ProblemError("not verified")

    monkeypatch.setattr(speed_error, "reference", reference)
    out = speed_error.run_speed_error(sizes=(20,), repeats=1, progress=False)
    assert {r["config"] for r in out["runs"]} == {speed_error.REFERENCE_ROW}
    assert all(r["size"] == 20 for r in out["runs"])
    wrong = report.assess({"speed": out})["wrong"]
    assert len(wrong) == len(speed_error.families()) and "not verified" in wrong[0]
