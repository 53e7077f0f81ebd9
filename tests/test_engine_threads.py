"""BLAS threads during solves (binlin.engine.threads): every method runs on
one thread, large calls get the caller's threads back, and everything is
restored afterwards; the user's choice (a thread variable) is left alone."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import binlin
from binlin import testing
from binlin.engine import blas, threads


def _blas_threads() -> list[int]:
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def _threads_seen_by(monkeypatch, module, *names) -> list[list[int]]:
    """The BLAS thread counts at every call of ``module``'s functions
    ``names`` (the list fills as they are called)."""
    seen: list[list[int]] = []
    for name in names:
        inner = getattr(module, name)

        def spy(*args, _inner=inner, **kwargs):
            seen.append(_blas_threads())
            return _inner(*args, **kwargs)

        monkeypatch.setattr(module, name, spy)
    return seen


@pytest.fixture
def two_threads(monkeypatch):
    """The policy active (whatever the environment of the test run) with two
    BLAS threads in force outside it; returns the thread counts then in
    force (a BLAS built single-threaded, as some packages load, stays at 1)."""
    if threads._blas() is None or not _blas_threads():
        pytest.skip("no BLAS library that threadpoolctl can control")
    monkeypatch.setattr(threads, "_USER_CHOSE", False)
    monkeypatch.setattr(threads, "ENABLED", True)
    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        if max(before) < 2:
            pytest.skip("no BLAS library here runs threaded")
        yield before


def test_serial_runs_on_one_thread_and_restores(two_threads):
    with threads.serial():
        assert set(_blas_threads()) == {1}
        with threads.serial():  # nested: still one thread, and not restored early
            assert set(_blas_threads()) == {1}
        assert set(_blas_threads()) == {1}
    assert _blas_threads() == two_threads


def test_parallel_gives_large_calls_the_threads_back(two_threads):
    with threads.serial():
        with threads.parallel(threads.PARALLEL_FROM / 10):
            assert set(_blas_threads()) == {1}
        with threads.parallel(threads.PARALLEL_FROM):
            assert _blas_threads() == two_threads
        assert set(_blas_threads()) == {1}
    with threads.parallel(threads.PARALLEL_FROM):  # outside a solve: untouched
        assert _blas_threads() == two_threads


def test_restored_after_an_exception(two_threads):
    with pytest.raises(RuntimeError), threads.serial():
        raise RuntimeError("inside")
    assert _blas_threads() == two_threads


@pytest.mark.parametrize("attribute", ["_USER_CHOSE", "ENABLED"])
def test_user_choice_and_switch_leave_threads_alone(two_threads, monkeypatch, attribute):
    monkeypatch.setattr(threads, attribute, attribute == "_USER_CHOSE")
    with threads.serial():
        assert _blas_threads() == two_threads


def test_solve_is_serial_inside_and_restores(two_threads, monkeypatch):
    seen = _threads_seen_by(monkeypatch, blas, "potrf")
    p = testing.bordered_contact(400, np.random.default_rng(3), fraction=0.6)
    sol = binlin.solve(p)
    assert sol.success
    assert seen and all(set(s) == {1} for s in seen)  # blocks of a few hundred zones
    assert _blas_threads() == two_threads


@pytest.mark.parametrize("method", binlin.METHODS)
def test_every_method_is_serial(two_threads, monkeypatch, method):
    """The paper's kernels and Lemke's method too: their products and
    pivots on blocks of order n lose more to thread switching than they
    gain (Lemke at n = 1000: 5.5 s with OpenBLAS's two threads, 0.5 s)."""
    from binlin.engine import driver

    seen = _threads_seen_by(monkeypatch, driver, "_pivot_solve", "_lemke")
    p = testing.random_spd(60, np.random.default_rng(4), cond=1e3)
    assert binlin.solve(p, method=method).success
    assert seen and all(set(s) == {1} for s in seen)
    assert _blas_threads() == two_threads


def test_sweep_steps_are_serial(two_threads, monkeypatch):
    from binlin.engine import sequence

    seen = _threads_seen_by(monkeypatch, sequence, "default_state", "_pivot_solve")
    p = testing.random_spd(60, np.random.default_rng(6), cond=1e3)
    sweep = sequence.Sweep(p)
    assert all(sweep.solve(q=s * p.q).success for s in (1.0, 0.5))
    assert len(seen) == 3 and all(set(s) == {1} for s in seen)  # first estimate once
    assert _blas_threads() == two_threads


def test_concurrent_solves_share_one_serial_region(two_threads):
    """Solves in several Python threads: the count is restored once, after
    the last of them, and every solve is verified."""
    problems = [testing.random_spd(200, np.random.default_rng(k), cond=1e3) for k in range(4)]
    results: list[bool] = []

    def run(p):
        results.append(binlin.solve(p).success)

    workers = [threading.Thread(target=run, args=(p,)) for p in problems]
    for t in workers:
        t.start()
    for t in workers:
        t.join()
    assert results == [True] * 4
    assert threads._depth == 0
    assert _blas_threads() == two_threads


class _Refusing:
    """A BLAS library whose thread count cannot be set."""

    def get_num_threads(self):
        return 2

    def set_num_threads(self, k):
        raise OSError("cannot set the thread count")


class _Controller:
    lib_controllers = [_Refusing()]


def test_a_library_that_refuses_turns_the_policy_off(monkeypatch):
    import sys

    monkeypatch.setattr(threads, "_USER_CHOSE", False)
    monkeypatch.setattr(threads, "ENABLED", True)
    monkeypatch.setattr(threads, "_controller", _Controller())
    monkeypatch.setattr(threads, "_modules", len(sys.modules))
    p = testing.random_spd(30, np.random.default_rng(5), cond=1e3)
    assert binlin.solve(p).success
    assert threads._controller is False and threads._depth == 0
    assert binlin.solve(p).success  # and stays off


def test_a_library_that_cannot_say_its_count_is_left_alone(monkeypatch):
    class Silent(_Refusing):
        def get_num_threads(self):
            return None

    class Ctl:
        lib_controllers = [Silent()]

        def select(self, **kwargs):
            return self

    monkeypatch.setattr(threads, "_controller", None)
    monkeypatch.setattr(threads, "_modules", -1)
    monkeypatch.setattr("threadpoolctl.ThreadpoolController", Ctl)
    assert threads._blas() is None and threads._controller is False
