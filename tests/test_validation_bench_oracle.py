"""The oracle benchmark on one small case of each family: it runs, its
oracle agrees with binlin, and its profile accounts for the whole solve.
(Correctness only; the timings it writes are not asserted.)"""

import json

import numpy as np
import pytest

from validation import bench_oracle


@pytest.mark.parametrize("family", list(bench_oracle.FAMILIES))
def test_one_case_per_family(family):
    row = bench_oracle.run_case(family, 300, 0.3, repeats=1, resolve_max=0, qp_max=0, seed=1)
    assert row["active"] > 0 and row["ratio"] > 0.0
    assert row["err_vs_oracle"] < 1e-9
    assert row["certificate_rel"] < 1e-9
    assert row["start_s"] > 0.0 and row["start_over_oracle"] > 0.0
    if row["err_vs_planted"] is not None:
        assert row["err_vs_planted"] < 1e-9
    split = row["time_split"]
    cumulative = "tolerance scales (binlin.scale, cumulative)"
    own = sum(v for k, v in split.items() if k != cumulative)
    assert own == pytest.approx(1.0)
    assert split["factorisation"] > 0.0 and split["triangular solves"] > 0.0


def test_main_writes_the_report(tmp_path):
    argv = ["--sizes", "300", "--fractions", "0.3", "--families", "spd", "--repeats", "1"]
    argv += ["--sweep-n", "200", "--sweep-steps", "5", "--qp-max", "0", "--out", str(tmp_path)]
    assert bench_oracle.main(argv) == 0
    report = json.loads((tmp_path / "bench_oracle.json").read_text())
    assert len(report["cases"]) == 1 and report["sweep"]["steps"] == 5
    assert "Median ratio" in (tmp_path / "bench_oracle.md").read_text()


def test_timed_pair_alternates_and_takes_more_rounds_when_cheap(monkeypatch):
    calls = []
    a = lambda: calls.append("a") or "A"  # noqa: E731
    b = lambda: calls.append("b") or "B"  # noqa: E731
    (ta, wa, ra), (tb, wb, rb) = bench_oracle._timed_pair(a, b, repeats=2)
    assert (ra, rb) == ("A", "B") and min(ta, wa, tb, wb) >= 0.0
    assert calls[:4] == ["a", "b", "a", "b"]
    assert len(calls) == 2 * bench_oracle.PAIR_MAX_ROUNDS  # cheap calls: every round
    calls.clear()
    monkeypatch.setattr(bench_oracle, "PAIR_BUDGET_S", 0.0)
    bench_oracle._timed_pair(a, b, repeats=3)
    assert calls == ["a", "b"] * 3  # no budget: the rounds asked for


def test_summary_is_over_the_target_families():
    rows = [
        {"family": "spd", "n": 1000, "fraction": 0.3, "ratio": 2.0},
        {"family": "contact", "n": 1000, "fraction": 0.3, "ratio": 4.0},
        {"family": "pnonsym", "n": 1000, "fraction": 0.3, "ratio": 40.0},
    ]
    s = bench_oracle.summary(rows)
    assert (s["cases"], s["median_ratio"], s["worst_ratio"]) == (2, 3.0, 4.0)
    assert s["families"] == ["contact", "spd"]
    assert s["by_family"]["pnonsym"]["worst_ratio"] == 40.0  # reported beside them
    only = bench_oracle.summary(rows[2:])  # no target family ran: over what did
    assert (only["cases"], only["worst_ratio"]) == (1, 40.0)


def test_qp_peers_and_the_fastest_accurate_one():
    # every installed peer runs once; the fastest whose error against
    # binlin's verified answer is within PEER_ACCURACY is the one reported
    pytest.importorskip("osqp")
    row = bench_oracle.run_case("spd", 60, 0.3, repeats=1, resolve_max=0, qp_max=60, seed=2)
    peers = row["qp_peers"]
    assert peers and all("peer" in p and "status" in p for p in peers)
    accurate = [p for p in peers if p.get("err", np.inf) <= bench_oracle.PEER_ACCURACY]
    if accurate:
        best = min(accurate, key=lambda p: p["seconds"])
        assert row["fastest_qp"] == best["peer"]
        assert row["fastest_qp_over_oracle"] == pytest.approx(best["seconds"] / row["oracle_s"])
    else:
        assert "fastest_qp" not in row
    nonsym = bench_oracle.run_case("pnonsym", 60, 0.3, repeats=1, resolve_max=0, qp_max=60, seed=2)
    assert "qp_peers" not in nonsym  # no QP for a non-symmetric M


def test_merge_of_two_runs(tmp_path):
    # the reports main writes pass the --merge check; a later run's case
    # replaces the same case of an earlier one, and the last sweep is kept
    common = ["--sizes", "60", "--families", "spd", "--repeats", "1", "--qp-max", "0"]
    common += ["--resolve-max", "0", "--sweep-n", "200"]
    a, b, out = tmp_path / "a", tmp_path / "b", tmp_path / "out"
    argv = [*common, "--fractions", "0.3", "0.6", "--sweep-steps", "1", "--out", str(a)]
    assert bench_oracle.main(argv) == 0
    argv = [*common, "--fractions", "0.3", "--sweep-steps", "2", "--out", str(b)]
    assert bench_oracle.main(argv) == 0
    assert bench_oracle.main(["--out", str(out), "--merge", str(a), str(b)]) == 0
    first, second, merged = (json.loads((d / "bench_oracle.json").read_text()) for d in (a, b, out))
    by_fraction = {r["fraction"]: r for r in merged["cases"]}
    assert sorted(by_fraction) == [0.3, 0.6]
    assert by_fraction[0.3] == second["cases"][0] and by_fraction[0.6] == first["cases"][1]
    assert merged["sweep"] == second["sweep"] and merged["sweep"]["steps"] == 2
    assert merged["load"] == f"{first['load']} / {second['load']}"
    assert "Median ratio" in (out / "bench_oracle.md").read_text()
