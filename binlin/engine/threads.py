r"""BLAS threads during a solve.

The pivot methods make many BLAS and LAPACK calls of modest size: the
default kernel's appends to a factor, triangular solves and products with
the active columns on blocks of a few hundred zones, the storage matrix's
rank-``k`` updates, Lemke's pivots. A threaded BLAS wakes and joins its
threads at every call, which costs more than such a call's work; on a
shared machine, where the threads wait for cores, much more. Measured with
OpenBLAS's default of two threads on a machine of two shared cores: a
bordered contact of 1000 zones (half in contact) took 28 ms against 11 ms
single-threaded, one of 2000 zones 118 against 58 ms, Lemke's method on an
SPD problem of 1000 rows 5.5 against 0.5 s (the well-known OpenBLAS issue
#4387: threading thresholds below what pays). Large factorisations do gain
from threads (a Cholesky factor of order 1500: 1.6 times faster on two).

So :func:`binlin.solve` runs with one BLAS thread (:func:`serial`), and
:func:`parallel` gives a single factorisation or update of at least
``PARALLEL_FROM`` multiply-adds back the threads that were in force when the
solve began. Threads are controlled through :mod:`threadpoolctl` (a
dependency of binlin, as of scikit-learn), which knows the BLAS that numpy
and scipy each load. Nothing is changed when a thread variable
(``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS``,
``BLIS_NUM_THREADS``) was set when binlin was imported: the user has chosen;
nor when :data:`ENABLED` is False or threadpoolctl is not installed.

The thread count of a BLAS library is global to the process: concurrent
solves in several Python threads share one serial region (counted), and a
large call of one of them lets the others' calls run threaded for its
duration, which is only slower.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["ENABLED", "PARALLEL_FROM", "parallel", "serial"]

#: set False to leave the BLAS threads as they are during solves
ENABLED = True
#: multiply-adds of one call from which it runs with the threads in force
#: before the solve: about 3 ms of work single-threaded, against the 10-30
#: microseconds of switching the thread count twice. Products with ``M`` are
#: not given threads: the operators gather rows in slabs and multiply each
#: (calls of a fraction of a millisecond), and with threads from ``1e7``
#: entries a contact problem of n = 5000 lost a fifth of its time
PARALLEL_FROM = 1e8

_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")
_USER_CHOSE = any(v in os.environ for v in _THREAD_VARS)

_lock = threading.Lock()
_depth = 0  # serial regions open in this process
_saved: list[int] = []  # the libraries' thread counts before the outermost region
_controller: Any = None  # threadpoolctl's controller of the BLAS libraries found
_modules = -1  # len(sys.modules) when they were looked for
_region: Any = None  # the controller of the open serial region


def _blas() -> Any:
    """threadpoolctl's controller of the loaded BLAS libraries, or None
    without threadpoolctl. Finding them costs about a millisecond, so they
    are looked for again only after an import (a module that loads another
    BLAS, as some QP solvers' do, comes with one); outside a solve, so that
    a serial region ends on the libraries it began with."""
    global _controller, _modules
    if _controller is False:
        return None
    if _depth == 0 and len(sys.modules) != _modules:
        try:
            from threadpoolctl import ThreadpoolController

            controller = ThreadpoolController().select(user_api="blas")
            counts = [lib.get_num_threads() for lib in controller.lib_controllers]
        except Exception:  # noqa: BLE001 - missing or failing: leave the threads alone
            _controller = False
            return None
        if not all(isinstance(k, int) and k >= 1 for k in counts):
            _controller = False  # a library that cannot say its count: not ours to change
            return None
        _controller, _modules = controller, len(sys.modules)
    return _controller


def _set(counts: list[int]) -> None:
    """Thread counts of the libraries of the open serial region; a library
    that refuses turns the policy off for the process (a solve is never
    stopped by it)."""
    global _controller
    try:
        for lib, k in zip(_region.lib_controllers, counts, strict=True):
            lib.set_num_threads(k)
    except Exception:  # noqa: BLE001
        _controller = False


@contextmanager
def serial() -> Iterator[None]:
    """Run the body with one BLAS thread (see the module docstring); a
    no-op where the threads are the user's choice or cannot be controlled,
    or where they are one already.

    Regions nest and may be open in several Python threads at once: the
    thread counts are restored when the last one closes, also after an
    exception.

    Examples
    --------
    >>> import numpy as np, binlin
    >>> from binlin.engine.threads import serial
    >>> with serial():
    ...     sol = binlin.solve_lcp(np.eye(2), [-1.0, 1.0])
    >>> sol.z.tolist()
    [1.0, 0.0]
    """
    global _depth, _saved, _region
    if not ENABLED or _USER_CHOSE:
        yield
        return
    with _lock:
        if _depth == 0:
            _region = _blas()
            _saved = (
                [] if _region is None else [k.get_num_threads() for k in _region.lib_controllers]
            )
            if max(_saved, default=1) > 1:
                _set([1] * len(_saved))
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0 and max(_saved, default=1) > 1:
                _set(_saved)


@contextmanager
def parallel(work: float) -> Iterator[None]:
    """Inside :func:`serial`, run the body (one large BLAS call) with the
    threads in force before the solve when its work is at least
    :data:`PARALLEL_FROM`; otherwise a no-op.

    Parameters
    ----------
    work : float
        Multiply-adds of the call (``k^3 / 3`` for a Cholesky factor of
        order ``k``, ``k^2 m`` for a triangular solve with ``m`` columns).
    """
    if work < PARALLEL_FROM or _depth == 0 or max(_saved, default=1) <= 1:
        yield
        return
    with _lock:
        _set(_saved)
    try:
        yield
    finally:
        with _lock:
            if _depth:
                _set([1] * len(_saved))
