"""Yes/no options and declarations: a bool, Python's or numpy's, and nothing
else. A truthy string such as ``"no"`` or ``"False"`` would otherwise be
read as True, silently."""

from __future__ import annotations

import numpy as np

from .errors import ParameterError

__all__ = ["check_flag"]


def check_flag(
    value: object, what: str, none: str | None = None, error: type[Exception] = ParameterError
) -> bool | None:
    """``value`` as a bool, if it is one (Python's or numpy's).

    Parameters
    ----------
    value : object
        The option's value.
    what : str
        The option's name, for the message.
    none : str, optional
        What ``None`` means, where the option takes it; without it, ``None``
        is refused too.
    error : type, optional
        The exception raised (a binlin error: :class:`~binlin.ParameterError`
        for an option, :class:`~binlin.ProblemError` for a declaration
        about the data).

    Returns
    -------
    bool or None
        ``None`` only where ``none`` allows it.

    Raises
    ------
    ParameterError
        (or ``error``) Naming ``what``, for anything else.
    """
    if value is None and none is not None:
        return None
    if not isinstance(value, (bool, np.bool_)):
        also = f", or None ({none})" if none is not None else ""
        raise error(f"{what}: expected True or False{also}, got {type(value).__name__} {value!r}")
    return bool(value)
