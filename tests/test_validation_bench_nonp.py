"""The benchmark of problems that are not P, at a small size: every
configuration's answer is certified or honestly unsuccessful, and the report
is written. (Correctness only; the timings it writes are not asserted.)"""

import json

from validation import bench_nonp


def test_main_writes_the_report(tmp_path):
    assert bench_nonp.main(["--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "bench_nonp.json").read_text())
    assert {r["family"] for r in data["rows"]} == set(bench_nonp.FAMILIES)
    for row in data["rows"]:
        # on these seeds the hand-over changes the route, not the verdict
        assert row["auto"]["success"] == row["full budget"]["success"]
    assert data["small"]["solved"] >= 1 and data["small"]["problems"] == 20
    assert "full / auto" in (tmp_path / "bench_nonp.md").read_text()
