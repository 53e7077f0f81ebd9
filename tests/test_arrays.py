"""The shared validators of binlin.arrays: what they read as a number or a
count, and what they refuse, naming the argument."""

import warnings
from fractions import Fraction

import numpy as np
import pytest

from binlin.arrays import checked_count, checked_real, real_number
from binlin.errors import ParameterError, ProblemError


@pytest.mark.parametrize(
    "value, expected",
    [
        (2, 2.0),
        (2.5, 2.5),
        (np.float32(0.5), 0.5),
        (np.int64(-3), -3.0),
        (np.array(2.5), 2.5),  # a 0-d array is its value
        (np.complex128(3.0), 3.0),  # a zero imaginary part is dropped
        (Fraction(1, 4), 0.25),
        (float("inf"), float("inf")),  # finiteness is the caller's rule
    ],
    ids=repr,
)
def test_real_number_reads_one_real_number_of_any_kind(value, expected):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning on the way
        assert real_number(value, "x") == expected


@pytest.mark.parametrize(
    "value, match",
    [
        (True, "got the boolean"),
        (np.bool_(False), "got the boolean"),
        (np.array(True), "got the boolean"),  # a 0-d array of a boolean too
        ("3", "got str"),
        (b"3", "got bytes"),
        (np.complex128(1 + 2j), "non-zero imaginary part"),
        (np.array(1j), "non-zero imaginary part"),
        (None, "got None"),
        ([1.0], r"got \[1.0\]"),
        (10**400, "within the float range"),
    ],
    ids=repr,
)
def test_real_number_refuses_what_is_not_one_real_number(value, match):
    with pytest.raises(ProblemError, match=rf"^load: must be a force.*{match}"):
        real_number(value, "load", "a force")
    with pytest.raises(ParameterError, match="^load: "):
        real_number(value, "load", error=ParameterError)


@pytest.mark.parametrize("value", [3, np.int32(3), np.uint8(3)], ids=repr)
def test_checked_count_reads_integers(value):
    assert checked_count(value, 2) == 3 and type(checked_count(value, 2)) is int


@pytest.mark.parametrize("value", [1, True, np.bool_(True), 3.0, "3", None], ids=repr)
def test_checked_count_refuses_the_rest_naming_the_argument(value):
    with pytest.raises(ParameterError, match=r"^size: must be an integer >= 2"):
        checked_count(value, 2, name="size")


def test_checked_real_refuses_out_of_range_and_non_numbers():
    checked_real("f", 0.5, 0.0, 1.0, open_low=True)
    checked_real("f", np.float64(1.0), 0.0, 1.0)
    for bad in (0.0, 1.5, float("nan"), True, "0.5", None):
        with pytest.raises(ParameterError, match=r"^f: must be a number in \(0, 1\]"):
            checked_real("f", bad, 0.0, 1.0, open_low=True)
    with pytest.raises(ParameterError, match="^g: must be a finite number >= 0"):
        checked_real("g", float("inf"), 0.0)
