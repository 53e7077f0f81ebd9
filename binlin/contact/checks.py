"""Input checks shared by the contact scenes and influence functions: each
raises :class:`~binlin.ProblemError` naming the argument and the fix
(:class:`~binlin.ParameterError` for a load or approach that puts the
scene's internal scales out of the floating-point range)."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..arrays import real_array, real_number
from ..errors import ParameterError, ProblemError

__all__ = [
    "CONTROL_HINT",
    "choice",
    "count",
    "finite",
    "finite_array",
    "no_unknown_options",
    "positive",
    "representable_scales",
    "scales_in_range",
    "uniform_spacing",
    "UNIFORM_RTOL",
    "zone_mask",
]

#: largest relative deviation of the spacing for a grid to count as uniform
UNIFORM_RTOL = 1e-6


def _number(value: Any, name: str, what: str, tail: str) -> float:
    """``value`` as a float: one real number, as
    :func:`~binlin.arrays.real_number` reads it (no booleans, no non-zero
    imaginary parts), or a number written as a string."""
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise ProblemError(f"{name}: must be {what}, got {value!r}{tail}") from None
    try:
        return real_number(value, name, what)
    except ProblemError as exc:
        raise ProblemError(f"{exc}{tail}") from None


def finite(value: Any, name: str, hint: str = "") -> float:
    """``value`` as a finite float."""
    tail = f"; {hint}" if hint else ""
    v = _number(value, name, "a number", tail)
    if not np.isfinite(v):
        raise ProblemError(f"{name}: must be finite, got {value!r}{tail}")
    return v


def finite_array(x: Any, name: str, copy: bool = True) -> np.ndarray:
    """``x`` as a float array (a copy unless ``copy=False``) of finite values."""
    arr = real_array(x, name, copy=copy)
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.isfinite(arr.ravel()))
        raise ProblemError(f"{name}: contains NaN or infinite values (first at index {bad[0]})")
    return arr


def count(value: Any, name: str, what: str = "zones", minimum: int = 1) -> int:
    """``value`` as an int of at least ``minimum``; a float (even a whole
    one: ``1.5`` would be truncated to another grid) or a boolean is refused."""
    need = "a positive integer" if minimum == 1 else f"an integer of at least {minimum}"
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, np.integer))
        or value < minimum
    ):
        raise ProblemError(f"{name}: the number of {what} must be {need}, got {value!r}")
    return int(value)


def positive(value: Any, name: str, hint: str = "", allow_inf: bool = False) -> float:
    """``value`` as a positive float (finite unless ``allow_inf``)."""
    tail = f"; {hint}" if hint else ""
    v = _number(value, name, "a positive number", tail)
    if np.isnan(v) or v <= 0 or (np.isinf(v) and not allow_inf):
        raise ProblemError(f"{name}: must be positive and finite, got {value!r}{tail}")
    return v


def choice(
    value: Any, name: str, options: Sequence[str], error: type[Exception] = ProblemError
) -> str:
    """``value``, if it is one of the names ``options``.

    Raises
    ------
    ProblemError (or ``error``)
        Naming ``name`` and the options, for anything else (a name held in a
        numpy array too: ``in`` would compare it element-wise).
    """
    if not isinstance(value, str) or value not in options:
        *head, last = options
        listed = f"{', '.join(map(repr, head))} or {last!r}" if head else repr(last)
        raise error(f"{name}: unknown {value!r}; choose {listed}")
    return value


def no_unknown_options(unknown: dict[str, Any], function: Callable[..., Any]) -> None:
    """Refuse the keywords ``unknown`` that ``function`` (a scene's entry
    point, which gathers them in ``**unknown``) does not take, as
    :func:`binlin.solve` refuses them.

    Raises
    ------
    ParameterError
        Naming the unknown keywords and listing ``function``'s keyword-only
        options (read from its signature, so the list cannot fall behind).
    """
    if unknown:
        params = inspect.signature(function).parameters.values()
        *head, last = [p.name for p in params if p.kind is inspect.Parameter.KEYWORD_ONLY]
        raise ParameterError(
            f"{', '.join(sorted(unknown))}: not an option of {function.__name__}; its options "
            f"are {', '.join(head)} and {last}"
        )


def zone_mask(value: Any, shape: tuple[int, ...], name: str, result: str) -> np.ndarray:
    """``value`` as a boolean mask of ``shape`` over a scene's zones (a
    first estimate of the contact, for a warm start).

    Parameters
    ----------
    value : array_like
        The mask.
    shape : tuple of int
        The scene's grid of zones.
    name : str
        The argument's name, for the message.
    result : str
        The result type that may be given instead, for the message.

    Raises
    ------
    ProblemError
        Naming ``name``, for anything but a boolean array of ``shape``
        (ragged nested lists included).
    """
    try:
        mask = np.asarray(value)
    except (TypeError, ValueError):  # nested lists of unequal lengths
        got = "nested sequences of unequal lengths"
    else:
        if mask.dtype == bool and mask.shape == shape:
            return mask
        got = f"{type(value).__name__} with dtype {mask.dtype}, shape {mask.shape}"
    zones = " x ".join(str(k) for k in shape)
    raise ProblemError(
        f"{name}: give a boolean mask over the {zones} zones (shape {shape}) or a previous "
        f"{result}; got {got}"
    )


#: what to change when a load or approach puts a scale out of range
CONTROL_HINT = "give a value on the scale of the gaps and the grid (or the data in other units)"


def representable_scales(name: str, value: Any, hint: str = CONTROL_HINT, **scales: float) -> None:
    """Check that the internal scales a scene derives from its load or
    approach ``value`` (keyword: what the scale is, e.g. ``length=L``) are
    normal floats.

    A load or approach many orders of magnitude from what the grid and
    modulus make natural gives a scale that underflows (or overflows); the
    scaled problem is then degenerate (a zero or infinite kernel, or a
    division by zero in the verification), not a solvable model. ``name``
    may be another input (the modulus) when the scales depend on it too;
    ``hint`` then says what to change.

    Raises
    ------
    ParameterError
        Naming ``name``, its value and the first scale out of range.
    """
    tiny = np.finfo(np.float64).tiny
    for what, s in scales.items():
        if not (np.isfinite(s) and abs(s) >= tiny):
            raise ParameterError(
                f"{name}: {value!r} is out of the range this scene can represent: its "
                f"{what} scale would be {s:.3g}, not a normal floating-point number, "
                f"so the scaled problem is degenerate; {hint}"
            )


def scales_in_range(
    inputs: Sequence[tuple[str, float, str]], **scales: tuple[float, Sequence[float]]
) -> None:
    """Check that a scene's internal and reported scales are normal floats,
    naming the input to blame for the first that is not.

    Parameters
    ----------
    inputs : sequence of (name, magnitude, hint)
        The inputs the scales derive from (the load or approach, the
        modulus, a length), each with a representative magnitude in SI
        units and what to tell the user to change.
    **scales : (float, sequence of float)
        ``what=(scale, powers)``: a scale that varies as the product of the
        inputs' magnitudes raised to ``powers`` (one per input).

    Raises
    ------
    ParameterError
        From :func:`representable_scales`, naming the input that pushes the
        scale furthest in the direction it lies from 1 (the most decades of
        the product, in SI units).
    """
    tiny = np.finfo(np.float64).tiny
    for what, (s, powers) in scales.items():
        if np.isfinite(s) and abs(s) >= tiny:
            continue
        direction = 1.0 if abs(s) > 1.0 else -1.0
        with np.errstate(divide="ignore"):  # a zero magnitude contributes infinitely
            decades = [
                p * np.log10(abs(v)) * direction if p else -np.inf
                for (_, v, _), p in zip(inputs, powers, strict=True)
            ]
        name, value, hint = inputs[int(np.argmax(decades))]
        representable_scales(name, value, hint, **{what: s})


def uniform_spacing(x: Any, name: str = "x") -> tuple[np.ndarray, float]:
    """Validate zone centres on a uniform, increasing grid; return ``(x, dx)``.

    The influence matrix of a uniform grid is Toeplitz (one column holds
    it), which is what the line and surface scenes build on.

    Parameters
    ----------
    x : array_like
        The zone centres (m).
    name : str
        The argument's name, for the error message.

    Returns
    -------
    x : ndarray
        The centres as a float copy.
    dx : float
        The mean spacing ``(x[-1] - x[0]) / (len(x) - 1)``; every step is
        within a relative ``UNIFORM_RTOL = 1e-6`` of it.

    Raises
    ------
    ProblemError
        If ``x`` is not a finite 1-D array of at least two increasing,
        uniformly spaced values (the influence matrix is Toeplitz only then).
    ParameterError
        If ``name`` is not a string.
    """
    if not isinstance(name, str):
        raise ParameterError(
            f"name: the argument's name must be a string, got {type(name).__name__} {name!r}"
        )
    arr = real_array(x, name)
    if arr.ndim != 1 or arr.size < 2:
        raise ProblemError(
            f"{name}: need a 1-D array of at least two zone centres, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ProblemError(f"{name}: contains NaN or infinite values")
    steps = np.diff(arr)
    dx = (arr[-1] - arr[0]) / (arr.size - 1)
    if not dx > 0 or np.any(steps <= 0):
        raise ProblemError(f"{name}: zone centres must be strictly increasing")
    dev = float(np.abs(steps - dx).max() / dx)
    if dev > UNIFORM_RTOL:
        raise ProblemError(
            f"{name}: the grid must be uniformly spaced (the influence matrix is Toeplitz); "
            f"spacing deviates by {dev:.2e} relative; resample onto "
            f"np.linspace({name}[0], {name}[-1], len({name}))"
        )
    return arr, float(dx)
