"""``python -m validation``'s entry point: the thread settings of the BLAS
it times binlin with, and its exit code: 1 exactly when a binlin answer in
the report is wrong."""

from __future__ import annotations

import os
from pathlib import Path

import pytest


def test_main_runs_single_threaded_blas_in_a_fresh_interpreter_when_numpy_came_first(
    monkeypatch,
):
    # `binlin validate` imports numpy before the suite can set its threads,
    # so the suite is run again by `python -m validation` with them set
    import validation.__main__ as vmain

    for var in vmain.THREAD_VARS:
        assert os.environ.get(var)  # set (here, or by the caller) at import
    seen = {}

    def call(cmd, env):
        seen["cmd"], seen["env"] = cmd, env
        return 0

    monkeypatch.setattr(vmain, "_LATE", True)
    monkeypatch.setattr(vmain.subprocess, "call", call)
    assert vmain.main(["--quick", "--parts", "hard"]) == 0
    assert seen["cmd"][1:] == ["-m", "validation", "--quick", "--parts", "hard"]
    assert all(seen["env"][v] for v in vmain.THREAD_VARS)
    assert str(Path(vmain.__file__).resolve().parent.parent) in seen["env"]["PYTHONPATH"]


def _case(name, status="solved", known=False, qp=(), **binlin):
    """A cross-check record as validation.suite.crosscheck writes it."""
    return {
        "name": name,
        "covered": False,
        "known": known,
        "binlin": {
            "status": status,
            "success": status == "solved",
            "proved_infeasible": False,
            **binlin,
        },
        "qp": [dict(q) for q in qp],
        "qp_best": qp[0]["peer"] if qp else None,
        "energy": {"history": [1.0, 0.5], "theorem_violated": False},
    }


def _correct_results():
    """A small report in which every binlin answer is correct, with one
    unsettled case and one proved to have no solution."""
    qp = {"peer": "DAQP", "solved": True, "certificate": 1e-15, "verified": True, "err_w": 1e-15}
    return {
        "suite": {
            "cases": [
                _case("planted", known=True, err_known_z=1e-15),
                _case("qp", qp=[qp]),
                _case("deltasigma_mlcp", "singular"),
                _case("no solution", "infeasible", proved_infeasible=True),
            ],
            "unavailable": [],
        },
        "speed": {
            "runs": [
                {"family": "f", "size": 10, "config": "binlin default", "kind": "binlin",
                 "seconds": 0.01, "err_z": 1e-15, "claimed": True, "status": "solved"},
                {"family": "f", "size": 20, "config": "binlin resolve", "kind": "binlin",
                 "skipped": "predicted 90 s > budget 30 s"},
                {"family": "f", "size": 10, "config": "OSQP", "kind": "qp",
                 "seconds": 0.1, "err_z": 0.5, "claimed": False, "status": "max_iter"},
                {"family": "f", "size": 1, "config": "(problem)", "error": "ParameterError: n"},
            ],
        },
        "hard": [{"title": "a hard case", "ok": True}],
    }  # fmt: skip


def test_a_report_whose_answers_are_all_correct_passes_with_its_unsettled_case():
    import validation.__main__ as vmain
    from validation.report import _headline_md, assess

    results = _correct_results()
    assert vmain._all_correct(results)
    # deltasigma_mlcp: nobody has a solution, nobody a proof that there is none
    assert assess(results) == {"wrong": [], "unsettled": ["deltasigma_mlcp: binlin singular"]}
    headline = _headline_md(results)
    assert "* every binlin answer in the report is correct" in headline
    assert "  * deltasigma_mlcp: binlin singular" in headline


def _wrong(results):
    c = results["suite"]["cases"]
    speed = results["speed"]["runs"][0]
    return {
        "crash": lambda: c.append({"name": "x", "crash": "Traceback ..."}),
        "binlin raised": lambda: c[0]["binlin"].update(error="LinAlgError: boom"),
        "known solution": lambda: c[0]["binlin"].update(err_known_z=1e-6),
        "w off DAQP": lambda: c[1]["qp"][0].update(err_w=1e-3),
        "problem with a solution (a known one)": lambda: c[0]["binlin"].update(
            status="singular", success=False
        ),
        "problem with a solution (a QP peer's, verified)": lambda: c[1]["binlin"].update(
            status="max_iterations", success=False
        ),
        "energy rose": lambda: c[0].update(
            covered=True, energy={"history": [1.0, 2.0], "theorem_violated": True}
        ),
        "energy rose ": lambda: c[0].update(
            covered=True, energy_by_policy={"single": {"theorem_violated": True}}
        ),
        "speed f n=10 binlin default: TimeoutError": lambda: speed.update(
            error="TimeoutError: no answer"
        ),
        "no success claimed": lambda: speed.update(claimed=False, status="singular"),
        "against the reference": lambda: speed.update(err_z=2e-9),
        "(reference): ": lambda: results["speed"]["runs"].append(
            {"family": "f", "size": 30, "config": "(reference)", "error": "ProblemError: x"}
        ),
        "hard case a hard case: not correct": lambda: results["hard"][0].update(ok=False),
    }


@pytest.mark.parametrize("kind", list(_wrong(_correct_results())))
def test_each_kind_of_wrong_answer_fails_the_exit_code(kind):
    import validation.__main__ as vmain
    from validation.report import _headline_md, assess

    results = _correct_results()
    _wrong(results)[kind]()
    assert not vmain._all_correct(results)
    (finding,) = assess(results)["wrong"]
    assert kind.strip() in finding
    assert f"  * {finding}" in _headline_md(results)  # the headline says what is wrong


def test_main_creates_its_out_folder_when_it_writes_the_report(monkeypatch, tmp_path, capsys):
    import validation.__main__ as vmain
    import validation.hard_cases

    hard = [{"key": "k", "title": "a hard case", "ok": True, "rows": [], "verdict": "v"}]
    monkeypatch.setattr(vmain, "_LATE", False)
    monkeypatch.setattr(validation.hard_cases, "run_hard_cases", lambda **kw: hard)
    out = tmp_path / "new" / "report"
    assert vmain.main(["--parts", "hard", "--quiet", "--out", str(out)]) == 0
    assert (out / "report.md").is_file() and (out / "report.json").is_file()
    assert f"report written to {out / 'report.md'}" in capsys.readouterr().out
