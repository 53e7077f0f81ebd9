"""The paper's worked example (section 7): the invariants it claims."""

from __future__ import annotations

import json

import numpy as np
import pytest

from binlin import ParameterError
from binlin.contact import line_contact
from binlin.contact.paper import PAPER_LOADS, iterates, main, paper_scene, run_example


@pytest.fixture(scope="module")
def report():
    return run_example(repeat=1)


def test_every_check_passes(report):
    assert report["ok"], report["checks"]


def test_iterations_identical_across_the_papers_methods(report):
    for case in report["cases"]:
        sets = {m: case["methods"][m]["toggle_sets"] for m in ("resolve", "storage", "schur")}
        assert sets["resolve"] == sets["storage"] == sets["schur"]
        assert case["methods"]["resolve"]["iterations"] >= 1


def test_energy_falls_and_force_equals_load(report):
    for case, F in zip(report["cases"], PAPER_LOADS, strict=True):
        assert case["load_N_per_m"] == F
        for run in case["methods"].values():
            U = np.array(run["energy_per_iteration_J_per_m"])
            assert np.all(np.diff(U) < 0)
            np.testing.assert_allclose(U / F, run["approach_per_iteration_m"], rtol=1e-12)
            assert run["success"] and run["force_balance_error"] <= 1e-9


def test_three_regimes(report):
    full, mixed, narrow = report["cases"]
    assert full["contact_fraction"] >= 0.9
    assert mixed["contact_regions"] >= 3
    assert narrow["contact_regions"] == 1 and narrow["contact_fraction"] <= 0.2


def test_iterates_end_at_the_solution(report):
    r = report["cases"][1]["_result"]
    steps = iterates(r)
    assert len(steps) == r.solution.iterations + 2  # separation, then one per solve
    x, v, _ = paper_scene()
    np.testing.assert_allclose(steps[0]["gap"], v, atol=1e-15)
    np.testing.assert_allclose(
        steps[-1]["pressure"], r.pressure, rtol=1e-8, atol=1e-8 * r.pressure.max()
    )


def test_iterates_refuse_lemke_pivots_and_other_objects():
    x, v, E = paper_scene()
    with pytest.raises(ParameterError, match="result: its trace holds .*'lemke'"):
        iterates(line_contact(x, v, E, 1.5e5, method="lemke"))
    with pytest.raises(ParameterError, match="result: expected a ContactResult"):
        iterates(None)


def test_main_writes_table_and_json(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--no-plot", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "wrote" in out and str(tmp_path) in out
    data = json.loads((tmp_path / "table.json").read_text())
    assert data["ok"] and len(data["cases"]) == 3
    assert "Table 2" in (tmp_path / "table.md").read_text()


def test_main_exits_non_zero_when_a_check_fails(tmp_path, monkeypatch, report):
    import binlin.contact.paper as paper

    broken = dict(
        report, ok=False, checks=dict(report["checks"], energy_fell_every_iteration=False)
    )
    monkeypatch.setattr(paper, "run_example", lambda repeat: broken)
    assert paper.main(["--out", str(tmp_path), "--no-plot"]) == 1
    assert "FAIL" in (tmp_path / "table.md").read_text()


def test_the_papers_table_2_is_beside_binlins(report, tmp_path, capsys):
    from binlin.contact.paper import PAPER_TABLE2, PAPER_TABLE2_TOTALS

    # the counts of the paper's Table 2 (section 7), for its three methods
    assert [len(PAPER_TABLE2[F]["resolve"]) for F in PAPER_LOADS] == [3, 7, 4]
    assert PAPER_TABLE2_TOTALS[150e3]["resolve"] == 434.59  # as printed
    for case, F in zip(report["cases"], PAPER_LOADS, strict=True):
        paper = case["paper_table2"]
        assert paper["iterations"] == len(PAPER_TABLE2[F]["storage"])
        assert paper["times_as_printed"]["schur"] == list(PAPER_TABLE2[F]["schur"])
    ours = [c["methods"]["resolve"]["iterations"] for c in report["cases"]]
    note = report["paper_comparison"]
    assert f"binlin {' / '.join(map(str, ours))}" in note and "Table 2 3 / 7 / 4" in note
    if ours != [3, 7, 4]:
        assert "they differ" in note and "neither its contour nor its modulus" in note

    assert main(["--out", str(tmp_path), "--no-plot", "--repeat", "1"]) == 0
    printed = capsys.readouterr().out
    md = (tmp_path / "table.md").read_text()
    data = json.loads((tmp_path / "table.json").read_text())
    for text in (printed, md):
        assert "Table 2: iterations" in text and "Table 2: total" in text
        assert "Table 2 3 / 7 / 4" in text
    assert "= 434.59" in printed and "| 150 | 164 | 3 | 7 | 7 |" in md
    assert [c["paper_table2"]["iterations"] for c in data["cases"]] == [3, 7, 4]
    assert data["paper_comparison"] == note
