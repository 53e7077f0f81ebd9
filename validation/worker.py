"""Timed runs of a peer solver in a process that can be killed.

A QP peer that stalls (ProxQP on the Hertz line at n = 3000 did) must not
stop a benchmark: the size prediction behind a time budget cannot see it.
:func:`timed_within` runs a configuration in one spawned worker process and
kills it at the budget; :func:`timed` runs it here. A configuration is any
object with ``kind`` (``"binlin"`` runs in this process) and
``run(problem, form) -> (z, claimed_success, status)``, such as
:class:`validation.speed_error.Config`; it must be importable by name in
the worker (the worker is spawned, not forked).
"""

from __future__ import annotations

import multiprocessing
import time
from typing import Any

import numpy as np

__all__ = ["Worker", "timed", "timed_within"]


def timed(cfg: Any, problem: Any, form: Any) -> tuple[float, np.ndarray, bool, str]:
    """``(seconds, z, claimed_success, status)`` of ``cfg.run(problem, form)``
    (wall time of the whole call)."""
    t0 = time.perf_counter()
    z, ok, status = cfg.run(problem, form)
    return time.perf_counter() - t0, z, ok, status


def _serve(conn: Any) -> None:
    """The worker's loop: run each ``(cfg, problem, form)`` it is sent."""
    while True:
        task = conn.recv()
        if task is None:
            return
        try:
            conn.send(timed(*task))
        except Exception as exc:  # sent back, re-raised (and reported) by the parent
            conn.send(RuntimeError(f"{type(exc).__name__}: {exc}"))


class Worker:
    """One spawned process that runs peers' solves, so that a stalled one
    can be killed. Spawned, not forked: a fork of a process whose solver
    libraries run threads can deadlock in the child (seen with Clarabel).
    It is started on first use and again after a kill; ``proc`` is the
    current process (``None`` before the first use and after a kill)."""

    proc: Any = None
    conn: Any = None

    @classmethod
    def run(cls, task: tuple, timeout: float) -> Any:
        """Send ``task`` to the worker and return its answer (a result, or
        the exception it raised, as a value).

        Raises
        ------
        TimeoutError
            If no answer came within ``timeout`` seconds (the worker is
            killed).
        RuntimeError
            If the worker died.
        """
        if cls.proc is None or not cls.proc.is_alive():
            ctx = multiprocessing.get_context("spawn")
            cls.conn, child = ctx.Pipe()
            cls.proc = ctx.Process(target=_serve, args=(child,), daemon=True)
            cls.proc.start()
            child.close()  # the worker's end: so that its death reads as end of file here
        cls.conn.send(task)
        if not cls.conn.poll(timeout):
            cls.proc.kill()
            cls.proc.join()
            cls.proc = None
            raise TimeoutError(f"no answer within the budget of {timeout:g} s")
        try:
            return cls.conn.recv()
        except EOFError:
            cls.proc.join()
            code, cls.proc = cls.proc.exitcode, None
            raise RuntimeError(f"the worker process died (exit code {code})") from None


def timed_within(
    cfg: Any, problem: Any, form: Any, timeout: float
) -> tuple[float, np.ndarray, bool, str]:
    """:func:`timed` in the :class:`Worker`, killed after ``timeout``
    seconds; a ``"binlin"`` configuration runs in this process (it is what
    the peers are timed against, and it never stalls: its iterations are
    bounded)."""
    if cfg.kind == "binlin":
        return timed(cfg, problem, form)
    result = Worker.run((cfg, problem, form), timeout)
    if isinstance(result, Exception):
        raise result
    return result
