"""The BLAS-threads benchmark on one small case: its three configurations
run in their own processes, all verified, and it writes its report.
(Correctness only; the timings it writes are not asserted.)"""

import json

from validation import bench_threads


def test_main_writes_the_report(tmp_path):
    argv = ["--cases", "contact:300:0.6", "--repeats", "1", "--rounds", "1", "--out", str(tmp_path)]
    assert bench_threads.main(argv) == 0
    (row,) = json.loads((tmp_path / "bench_threads.json").read_text())["rows"]
    assert all(row[f"{c}_success"] for c in bench_threads.CONFIGS)
    # the thread policy changes no decision: the same iterations everywhere
    assert len({row[f"{c}_iterations"] for c in bench_threads.CONFIGS}) == 1
    assert "library / binlin" in (tmp_path / "bench_threads.md").read_text()
