"""A peer that stalls is killed at the budget, so the report is still written.

The configurations are subclasses defined here: the worker is a spawned
process, which imports them by name (a monkeypatch would not reach it)."""

import time

import numpy as np
import pytest

from validation import worker
from validation.speed_error import Config


class StallingPeer(Config):
    def run(self, problem, form):
        time.sleep(60)
        return np.zeros(1), True, "solved"


class QuickPeer(Config):
    def run(self, problem, form):
        return np.arange(3.0), True, "solved"


class CrashingPeer(Config):
    def run(self, problem, form):
        raise ValueError("backend exploded")


def test_a_stalling_peer_is_killed_at_the_budget_and_the_worker_restarts():
    t0 = time.perf_counter()
    with pytest.raises(TimeoutError, match="budget of 5 s"):
        worker.timed_within(StallingPeer("stall", "qp", "osqp"), None, None, 5)
    assert time.perf_counter() - t0 < 30
    t, z, ok, status = worker.timed_within(QuickPeer("quick", "qp", "osqp"), None, None, 30)
    assert ok and status == "solved" and z.tolist() == [0.0, 1.0, 2.0] and t >= 0


def test_a_peer_that_fails_reports_its_error():
    with pytest.raises(RuntimeError, match="ValueError: backend exploded"):
        worker.timed_within(CrashingPeer("crash", "qp", "osqp"), None, None, 30)
