"""Argument types shared by the command lines of the validation scripts,
and their help descriptions.

Each type is an ``argparse`` ``type=``: a bad value becomes the parser's
one-line usage error (exit 2) before any run starts, not a traceback
minutes into it. The module imports no numpy: some scripts set the BLAS
thread variables after parsing, and those are read when numpy loads.
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import math
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = [
    "at_least",
    "positive_int",
    "positive_float",
    "fraction",
    "writable_folder",
    "description",
]


def _integer(text: str, least: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < least:
        raise argparse.ArgumentTypeError(f"{value} must be at least {least}")
    return value


def at_least(least: int) -> Callable[[str], int]:
    """An argparse type: ``text`` as an integer of at least ``least``."""

    def integer(text: str) -> int:
        return _integer(text, least)

    return integer


def positive_int(text: str) -> int:
    """An argparse type: ``text`` as an integer of at least 1."""
    return _integer(text, 1)


def count(text: str) -> int:
    """An argparse type: ``text`` as an integer of at least 0 (a size limit
    or a number of steps, where 0 means none)."""
    return _integer(text, 0)


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def positive_float(text: str) -> float:
    """An argparse type: ``text`` as a finite number above 0."""
    value = _number(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text} must be a finite number above 0")
    return value


def fraction(text: str) -> float:
    """An argparse type: ``text`` as a number in ``(0, 1]``."""
    value = _number(text)
    if not 0 < value <= 1:  # also refuses nan
        raise argparse.ArgumentTypeError(f"{text} must be a fraction in (0, 1]")
    return value


def _usable_folder(text: str) -> Path:
    """The folder ``text``, created with its parents and written into; an
    ``ArgumentTypeError`` saying what is wrong if it cannot be.

    A file is actually written, because the permission bits do not tell
    (root, ``/proc``).
    """
    if not text:  # Path("") is the current folder
        raise argparse.ArgumentTypeError("the folder name is empty")
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise argparse.ArgumentTypeError(f"{out} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"{out} cannot be created ({exc.strerror or exc})"
        ) from None
    try:
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"{out} cannot be written into ({exc.strerror or exc})"
        ) from None
    return out


def writable_folder(text: str) -> Path:
    """An argparse type: the output folder ``text``, checked now but left
    as it was.

    The reports are written at the end of a run: a folder that cannot be
    created or written into (a path under a regular file, ``/proc``) is
    found before it starts. The folders the check creates are removed
    again, so that a command whose later argument is refused leaves no
    empty folder behind; the command creates the folder once its arguments
    are accepted (``mkdir(parents=True, exist_ok=True)``).
    """
    out = Path(text)
    # deepest first; os.path.exists, unlike Path.exists, answers False on
    # any error, and the check below then says what the error is
    made = [f for f in (out, *out.parents) if not os.path.exists(f)] if text else []
    try:
        return _usable_folder(text)
    finally:
        for folder in made:
            # a folder the mkdir did not get to, or one another process
            # has written into since: nothing of this check's to remove
            with contextlib.suppress(OSError):
                folder.rmdir()


#: a Sphinx role, ``:func:`target```, ``:class:`~a.b.C``` or
#: ``:mod:`title <target>```
_ROLE = re.compile(r":[\w-]+(?::[\w-]+)?:`(~?)([^`]+)`")
#: inline markup: ``**strong**``, ``*emphasis*``, double-backquoted literals
#: and single-backquoted (default role) text
_INLINE = re.compile(r"\*\*(.+?)\*\*|\*(?!\s)(.+?)(?<!\s)\*|``(.+?)``|`([^`]+)`")


def _role_text(match: re.Match[str]) -> str:
    """What Sphinx shows for a role: its title, else its target (only the
    last dotted name of a ``~target``)."""
    tilde, text = match.groups()
    if text.endswith(">") and "<" in text:
        return text[: text.index("<")].rstrip()
    return text.rsplit(".", 1)[-1] if tilde else text


def description(doc: str | None) -> str:
    """The help description of a command: the first paragraph of its
    module docstring as plain text.

    Parameters
    ----------
    doc : str or None
        The docstring (``__doc__``, which is ``None`` under ``python -OO``).

    Returns
    -------
    str
        The first paragraph on one line, its reStructuredText roles and
        inline markup replaced by the text they display (``--help`` shows
        no rendering).

    Examples
    --------
    >>> description('''Hertz validation of :func:`binlin.contact.line_contact`:
    ... a ``cylinder`` on a flat.
    ...
    ... More.''')
    'Hertz validation of binlin.contact.line_contact: a cylinder on a flat.'
    """
    first = re.split(r"\n\s*\n", inspect.cleandoc(doc or ""), maxsplit=1)[0]
    plain = _INLINE.sub(lambda m: next(g for g in m.groups() if g), _ROLE.sub(_role_text, first))
    return " ".join(plain.split())
