"""User data to real float arrays (and a random generator), with binlin's
own errors.

Every model binlin solves is real. ``np.array(x, dtype=float)`` would drop
the imaginary part of complex data with only a warning and solve another
problem; here complex data with a non-zero imaginary part is refused, and
data that cannot be read as numbers raises the caller's error type naming
the argument.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import ParameterError, ProblemError

__all__ = ["real_array", "generator"]


def real_array(
    x: Any,
    name: str,
    what: str = "an array of floats",
    error: type[Exception] = ProblemError,
    copy: bool = True,
) -> np.ndarray:
    """``x`` as a float64 array (a copy unless ``copy=False``).

    Raises
    ------
    ProblemError (or ``error``)
        If ``x`` cannot be read as numbers, or is complex with a non-zero
        imaginary part. The message names ``name`` and says it must be
        ``what``.
    """
    try:
        raw = np.asarray(x)
        if np.iscomplexobj(raw):
            if np.any(raw.imag != 0):
                raise error(f"{name}: has complex entries; binlin's models are real, give {what}")
            raw = raw.real
        return np.array(raw, dtype=np.float64, copy=copy or None)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, error):
            raise
        raise error(f"{name}: cannot be read as {what} ({exc})") from None


def generator(rng: Any) -> np.random.Generator:
    """``rng`` itself, checked to be a :class:`numpy.random.Generator`.

    Raises
    ------
    ParameterError
        Naming ``rng`` and how to make one.
    """
    if not isinstance(rng, np.random.Generator):
        raise ParameterError("rng: pass a numpy.random.Generator, e.g. np.random.default_rng(0)")
    return rng
