"""``python -m validation``'s entry point: the thread settings of the BLAS
it times binlin with."""

from __future__ import annotations

import os
from pathlib import Path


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
