"""User data to real float arrays, counts and numbers (and a random
generator), with binlin's own errors.

Every model binlin solves is real. ``np.array(x, dtype=float)`` would drop
the imaginary part of complex data with only a warning and solve another
problem, and would read arrays of text (``"1_000"``), dates, durations and
records as numbers, and a masked array as the values under its mask; here
complex data with a non-zero imaginary part, data that are not numbers and
masked entries are refused, raising the caller's error type naming the
argument (one ``str`` is the number it spells, as docs/contact.md says of a
load given as ``"1e5"``).
"""

from __future__ import annotations

from numbers import Number, Real
from typing import Any

import numpy as np
import scipy.sparse as sp

from .errors import ParameterError, ProblemError

__all__ = [
    "frozen",
    "real_array",
    "real_number",
    "generator",
    "row_indices",
    "checked_count",
    "checked_real",
]


def checked_count(
    value: Any, minimum: int = 1, name: str = "n", error: type[Exception] = ParameterError
) -> int:
    """``value`` as an int, if it is an integer of at least ``minimum``.

    Parameters
    ----------
    value : object
        The count given.
    minimum : int
        The least count allowed.
    name : str
        The argument's name, for the message.
    error : type, optional
        The binlin error raised.

    Returns
    -------
    int

    Raises
    ------
    ParameterError (or ``error``)
        Naming ``name``; for a bool too (``True`` as a size is a mistake,
        not 1).
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise error(f"{name}: must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _holds_bool(x: Any) -> bool:
    """Whether ``x`` is a boolean or an array of them, or a list or tuple
    holding one at any depth: ``np.asarray([True, 2.0])`` is a float array,
    so a boolean among numbers shows only in the list itself."""
    if isinstance(x, (bool, np.bool_)):
        return True
    if isinstance(x, np.ndarray):
        return x.dtype == bool or (x.dtype == object and any(map(_holds_bool, x.flat)))
    if isinstance(x, (list, tuple)):
        return any(map(_holds_bool, x))
    return False


def real_number(
    value: Any, name: str, what: str = "a number", error: type[Exception] = ProblemError
) -> float:
    """``value``, one real number (Python's or numpy's), as a float.

    ``float()`` would read a boolean as 0 or 1 and drop the imaginary part
    of a numpy complex scalar with only a warning; both are refused, as is
    text (a caller that reads text, such as a netlist value, parses it
    first). A complex number with a zero imaginary part is its real part,
    as in :func:`real_array`. The value is not checked to be finite.

    Parameters
    ----------
    value : object
        The number given.
    name : str
        The argument's name, for the message.
    what : str
        What the argument must be, for the message.
    error : type, optional
        The binlin error raised.

    Returns
    -------
    float

    Raises
    ------
    ProblemError (or ``error``)
        Naming ``name`` and saying it must be ``what``.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]  # its numpy scalar, so that the checks below see its type
    if isinstance(value, (bool, np.bool_)):
        raise error(f"{name}: must be {what}, got the boolean {value!r}")
    if isinstance(value, (str, bytes, bytearray, np.str_, np.bytes_)):
        raise error(f"{name}: must be {what}, got {type(value).__name__} {value!r}")
    try:
        x = complex(value)  # numbers of any kind, numpy's and 0-d arrays included
    except (TypeError, ValueError):
        raise error(f"{name}: must be {what}, got {value!r}") from None
    except OverflowError:  # an int beyond the float range
        raise error(f"{name}: must be {what} within the float range, got {value!r}") from None
    if x.imag != 0:
        raise error(
            f"{name}: must be {what} (binlin's models are real), got {value!r}, "
            "which has a non-zero imaginary part"
        )
    return x.real


def checked_real(
    name: str, value: Any, low: float = -np.inf, high: float = np.inf, open_low: bool = False
) -> None:
    """Refuse a ``value`` that is not a finite real in ``[low, high]``
    (``(low, high]`` with ``open_low``).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : object
        The number given (a bool is not one).
    low, high : float
        The range's ends.
    open_low : bool
        Exclude ``low`` itself.

    Raises
    ------
    ParameterError
        Naming ``name`` and the range.
    """
    if np.isfinite(high):
        what = f"a number in {'(' if open_low else '['}{low:g}, {high:g}]"
    elif np.isfinite(low):
        what = f"a finite number {'>' if open_low else '>='} {low:g}"
    else:
        what = "a finite number"
    x = float(value) if isinstance(value, Real) and not isinstance(value, bool) else np.nan
    ok = bool(np.isfinite(x)) and (low < x if open_low else low <= x) and x <= high
    if not ok:
        raise ParameterError(f"{name}: must be {what}, got {value!r}")


def frozen(arr: np.ndarray) -> np.ndarray:
    """A read-only copy of ``arr`` that cannot be made writable again.

    Its memory is an immutable ``bytes`` object, so ``setflags(write=True)``
    fails on it and on its ``base``: a read-only array that owns its data
    can be made writable again, and so can the base of a read-only view of
    one. Results and problems hold their arrays so, and a certified answer
    stays the one certified. ``arr`` itself is left as it is."""
    arr = np.asarray(arr)
    data = np.ascontiguousarray(arr).tobytes()
    return np.frombuffer(data, dtype=arr.dtype).reshape(arr.shape)


#: what the dtype kinds numpy would silently convert to floats hold
_NOT_NUMBERS = {
    "U": "text",
    "S": "bytes",
    "M": "dates",
    "m": "durations",
    "V": "records",
}


def _not_numbers(arr: np.ndarray) -> str:
    """What ``arr`` holds that is not a number, or ``""``. numpy converts
    text to floats as ``float()`` does (``"1_000"`` is 1000), dates to days
    since 1970, durations to their count of units and a one-field record to
    its field, so these are seen only in the dtype. An object array is
    looked at element by element: ``None`` is let through, since numpy reads
    it as NaN and the callers report that as a missing value."""
    kind = arr.dtype.kind
    if kind in _NOT_NUMBERS:
        return f"{_NOT_NUMBERS[kind]} (dtype {arr.dtype})"
    if kind == "O":
        for v in arr.flat:
            # numpy registers timedelta64 as an integer; bools are read as 0/1
            if isinstance(v, np.timedelta64) or not (
                v is None or isinstance(v, (Number, np.bool_))
            ):
                return f"the {type(v).__name__} {repr(v)[:60]}"
    return ""


def _check_unmasked(x: Any, name: str, error: type[Exception]) -> None:
    """Refuse a masked array with masked entries: numpy reads it as the
    values under the mask, which are not data (a masked entry is a missing
    one). A masked array with nothing masked is its data."""
    if not isinstance(x, np.ma.MaskedArray):
        return
    mask = np.ma.getmaskarray(x)
    if not mask.any():
        return
    if mask.ndim == 0:
        at = "its one value is masked"
    else:
        where = np.argwhere(mask)
        pos = [int(w[0]) if mask.ndim == 1 else tuple(int(i) for i in w) for w in where[:10]]
        more = f" and {len(where) - 10} more" if len(where) > 10 else ""
        at = f"masked (missing) entries at {pos}{more}"
    hint = f" or leave them out ({name}.compressed())" if mask.ndim == 1 else ""
    raise error(f"{name}: is a masked array with {at}; fill them ({name}.filled(value)){hint}")


def real_array(
    x: Any,
    name: str,
    what: str = "an array of floats",
    error: type[Exception] = ProblemError,
    copy: bool = True,
    booleans: bool = True,
) -> np.ndarray:
    """``x`` as a float64 array (a copy unless ``copy=False``).

    With ``booleans=False`` a boolean anywhere in ``x`` (a bool, a boolean
    array, a list holding one) is refused: read as numbers ``True`` is 1, a
    silent value where a number was meant (a bound ``lower=True``).

    Raises
    ------
    ProblemError (or ``error``)
        If ``x`` cannot be read as numbers or holds something else than
        numbers (text, bytes, dates, durations, records, objects that are
        not numbers), holds an integer beyond the float range, is complex
        with a non-zero imaginary part, is a scipy sparse matrix (numpy
        would read it as one object), is a masked array with masked entries
        (numpy would read the values under the mask), or (with
        ``booleans=False``) holds a boolean. The message names ``name`` and
        says it must be ``what``.

    Notes
    -----
    A masked array with no masked entry is read as its data. One ``str``
    is read as the number it spells (``"2e11"``), as the scalar checks of
    :mod:`binlin.contact` read a load given as text; an array or list of
    text is data misread (a file read as text), refused.
    """
    if not booleans and _holds_bool(x):
        raise error(f"{name}: holds booleans (True would be read as 1); give {what}")
    if sp.issparse(x):  # numpy reads it as one object, not as its entries
        raise error(f"{name}: is a scipy sparse matrix; give {what} ({name}.toarray())")
    _check_unmasked(x, name, error)
    try:
        raw = np.asarray(x)
        other = "" if isinstance(x, str) else _not_numbers(raw)
        if other:
            raise error(f"{name}: cannot be read as {what}: it holds {other}, not numbers")
        if np.iscomplexobj(raw):
            if np.any(raw.imag != 0):
                raise error(f"{name}: has complex entries; binlin's models are real, give {what}")
            raw = raw.real
        return np.array(raw, dtype=np.float64, copy=copy or None)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, error):
            raise
        raise error(f"{name}: cannot be read as {what} ({exc})") from None
    except OverflowError:  # a Python int of more than about 1.8e308
        raise error(
            f"{name}: holds an integer beyond the float range (|x| > {np.finfo(float).max:.4g}); "
            f"give {what}"
        ) from None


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


def row_indices(
    x: Any, n: int, name: str, error: type[Exception] = ProblemError, what: str = "row indices"
) -> np.ndarray:
    """``x``, a boolean mask of length ``n`` or a list of row indices, as a
    flat int64 array of indices in ``[0, n)`` (a mask in increasing order,
    a list as given).

    Raises
    ------
    ProblemError (or ``error``)
        Naming ``name``: for nested (two-dimensional) or ragged lists, a
        mask of the wrong length, a list mixing booleans and numbers
        (``[True, 2]``: a mask or rows 1 and 2?), indices that are not
        integers (a float with a fraction would be truncated to another
        row), ``n`` floats of 0 and 1 (a mask or indices?), a masked array
        with masked entries, or indices out of range (reported as given,
        not as their value wrapped into int64).
    """
    _check_unmasked(x, name, error)
    try:
        arr = np.asarray(x)
    except ValueError:  # ragged nested lists
        raise error(f"{name}: give a flat list of {what} or a boolean mask") from None
    if arr.dtype != bool and _holds_bool(x):  # [True, 2] would be rows 1 and 2
        raise error(
            f"{name}: mixes booleans and numbers; give a boolean mask of length {n} or "
            f"integer {what}"
        )
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise error(f"{name}: a boolean mask must have length {n}, got shape {arr.shape}")
        return np.flatnonzero(arr)
    if arr.ndim > 1:  # a nested list: rows of a matrix, or a mask of masks?
        raise error(f"{name}: give a flat list of {what} or a boolean mask, got shape {arr.shape}")
    if arr.size == 0:
        return np.empty(0, np.int64)
    if not np.issubdtype(arr.dtype, np.integer):
        whole = (
            np.issubdtype(arr.dtype, np.floating)
            and bool(np.all(np.isfinite(arr)))
            and bool(np.all(arr == np.round(arr)))
        )
        if not whole:
            raise error(
                f"{name}: must be a list of integer {what} or a boolean mask, got {arr.dtype}"
            )
        if arr.shape == (n,) and bool(np.all((arr == 0) | (arr == 1))):
            # as indices, [1., 0.] is {0, 1}; as a mask, {0}: refuse to guess
            raise error(
                f"{name}: {n} floats of 0 and 1 could be a mask or {what}; give a "
                f"boolean mask (astype(bool)) or integer {what}"
            )
    arr = arr.ravel()
    # the range before the cast: an index beyond int64 (1e20, a uint64
    # 2**64 - 1) would be reported as its wrapped value
    lo, hi = arr.min(), arr.max()
    if lo < 0 or hi >= n:
        raise error(f"{name}: {what} must lie in [0, {n}); got {lo}..{hi}")
    return arr.astype(np.int64)
