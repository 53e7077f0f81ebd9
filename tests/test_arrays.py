"""The shared validators of binlin.arrays: what they read as a number or a
count, and what they refuse, naming the argument."""

import warnings
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest

from binlin.arrays import checked_count, checked_real, real_array, real_number, row_indices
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


_RECORD = np.zeros(2, dtype=[("a", "f8")])


@pytest.mark.parametrize(
    "x, match",
    [
        (np.array(["2020-01-01", "2020-01-02"], dtype="M8[D]"), r"dates \(dtype datetime64\[D\]\)"),
        (np.array([3, 1], dtype="m8[s]"), r"durations \(dtype timedelta64\[s\]\)"),
        (np.array(["1_000", "2"]), r"text \(dtype <U5\)"),
        (["1.5", "2"], "text"),
        (np.array([b"2", b"1"]), "bytes"),
        (_RECORD, "records"),
        (np.zeros(2, dtype="V8"), "records"),
        (np.array([1.0, "a"], dtype=object), "the str 'a'"),
        (np.array([1.0, b"2"], dtype=object), "the bytes b'2'"),
        (np.array([1, np.timedelta64(2, "s")], dtype=object), "the timedelta64"),
        (np.array([1.0, np.datetime64("2020-01-01")], dtype=object), "the datetime64"),
        (np.array([{}, 1.0], dtype=object), "the dict {}"),
    ],
    ids=repr,
)
def test_real_array_refuses_what_numpy_would_turn_into_numbers(x, match):
    """numpy converts text as float() does ("1_000" is 1000), dates to days
    since 1970, durations to their units and a one-field record to its
    field: each a silent wrong number."""
    with pytest.raises(ProblemError, match=rf"^q: cannot be read as a vector: it holds {match}"):
        real_array(x, "q", "a vector")
    with pytest.raises(ParameterError, match="^q: "):
        real_array(x, "q", error=ParameterError)


@pytest.mark.parametrize(
    "x, expected",
    [
        ([1, 2.5], [1.0, 2.5]),
        (np.array([True, False]), [1.0, 0.0]),  # booleans=True reads them as numbers
        (np.array([Fraction(1, 4), Decimal("0.5"), 3, np.float32(2.0)], dtype=object),
         [0.25, 0.5, 3.0, 2.0]),
        (np.array([np.bool_(True), 2], dtype=object), [1.0, 2.0]),
        (np.array([1 + 0j, 2]), [1.0, 2.0]),
        (np.array([1, 2], dtype=np.uint8), [1.0, 2.0]),
        ("2e11", 2e11),  # one str: a number typed as text, as contact's loads are
    ],
    ids=repr,
)  # fmt: skip
def test_real_array_reads_numbers_of_every_kind(x, expected):
    np.testing.assert_array_equal(real_array(x, "q"), expected)


def test_real_array_reads_none_as_nan_for_the_callers_missing_value_check():
    np.testing.assert_array_equal(real_array([1.0, None], "q"), [1.0, np.nan])


@pytest.mark.parametrize("x", [[10**400, 1.0], [[1.0, -(10**400)]], 10**400], ids=repr)
def test_real_array_refuses_an_integer_beyond_the_float_range_naming_the_argument(x):
    # numpy's bare OverflowError escaped from every caller (M, q, bounds, z)
    with pytest.raises(ProblemError, match="^q: holds an integer beyond the float range"):
        real_array(x, "q", "a vector")


@pytest.mark.parametrize(
    "x, where",
    [
        (np.ma.masked_array([1.0, 2.0, 3.0], mask=[False, True, True]), r"at \[1, 2\]; "),
        (np.ma.masked_array([[1.0, 2.0], [3.0, 4.0]], mask=[[0, 1], [0, 0]]), r"at \[\(0, 1\)\]"),
        (np.ma.masked_array(np.arange(30.0), mask=np.arange(30) > 5), r"and 14 more"),
        (np.ma.masked, "its one value is masked"),
    ],
    ids=["vector", "matrix", "many", "constant"],
)
def test_real_array_refuses_masked_entries_and_reads_an_unmasked_masked_array(x, where):
    # numpy reads a masked array as the values under its mask: a missing
    # entry was solved as whatever was stored there
    with pytest.raises(ProblemError, match=rf"^q: is a masked array with .*{where}.*q.filled"):
        real_array(x, "q")
    unmasked = np.ma.masked_array([1.0, 2.0], mask=[False, False])
    np.testing.assert_array_equal(real_array(unmasked, "q"), [1.0, 2.0])


def test_real_array_refuses_a_sparse_matrix_in_its_own_words():
    import scipy.sparse as sp

    # numpy reads it as one object: "setting an array element with a sequence"
    with pytest.raises(ProblemError, match=r"^q: is a scipy sparse matrix; .*q.toarray\(\)"):
        real_array(sp.csr_matrix(np.ones((1, 3))), "q", "a vector")


@pytest.mark.parametrize(
    "x, shown",
    [
        ([1e20], r"1e\+20\.\.1e\+20"),
        (np.array([2**64 - 1], dtype=np.uint64), r"18446744073709551615\.\.18446744073709551615"),
        (np.array([0, 2**63 + 1], dtype=np.uint64), r"0\.\.9223372036854775809"),
    ],
    ids=repr,
)
def test_row_indices_report_out_of_range_indices_as_given(x, shown):
    # cast to int64 first, they were reported wrapped (-9223372036854775808,
    # -1) with numpy's "invalid value encountered in cast"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(
            ProblemError, match=rf"^free: row indices must lie in \[0, 2\); got {shown}$"
        ):
            row_indices(x, 2, "free")


def test_row_indices_refuse_masked_entries():
    with pytest.raises(ProblemError, match=r"^free: is a masked array with .* at \[0\]"):
        row_indices(np.ma.masked_array([1, 0], mask=[True, False]), 2, "free")
    np.testing.assert_array_equal(row_indices(np.ma.masked_array([1, 0]), 2, "free"), [1, 0])
