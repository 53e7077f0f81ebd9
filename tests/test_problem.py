"""``binlin.LCP`` and the solver options: valid input is taken, every
malformed case raises ProblemError or ParameterError with a message that
names the argument and says what to change."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
import scipy.sparse as sp

import binlin
from binlin.errors import ParameterError, ProblemError

I3 = np.eye(3)
Q3 = -np.ones(3)


@pytest.mark.parametrize(
    "M, q, kwargs, match",
    [
        ([[1.0, np.nan], [0.0, 1.0]], [1.0, 1.0], {}, r"M: contains NaN or infinite"),
        ([[1.0, np.inf], [0.0, 1.0]], [1.0, 1.0], {}, r"M: contains NaN or infinite"),
        (sp.csc_matrix(np.array([[1.0, np.nan], [0.0, 1.0]])), [1.0, 1.0], {}, r"M: contains NaN"),
        (np.ones((2, 3)), [1.0, 1.0], {}, r"M: must be a square"),
        (sp.csc_matrix(np.ones((2, 3))), [1.0, 1.0], {}, r"M: must be a square"),
        (np.ones(3), Q3, {}, r"M: must be a square two-dimensional"),
        (np.ones((2, 2, 2)), [1.0, 1.0], {}, r"M: must be a square two-dimensional"),
        ([["a", "b"], ["c", "d"]], [1.0, 1.0], {}, r"M: cannot be read as a matrix"),
        (np.zeros((0, 0)), [], {}, r"M: the problem is empty"),
        (I3, [1.0, 2.0], {}, r"q: expected a vector of length 3"),
        (I3, np.ones((3, 2)), {}, r"q: expected a vector of length 3"),
        (I3, [1.0, np.nan, 0.0], {}, r"q: contains NaN or infinite"),
        (I3, [1.0, -np.inf, 0.0], {}, r"q: contains NaN or infinite"),
        (I3, ["x", 1, 2], {}, r"q: cannot be read"),
        # numpy would read these as numbers: "1" as 1, a date as days since 1970
        ([["1", "0"], ["0", "1"]], [1.0, 1.0], {}, r"M: cannot be read as .*: it holds text"),
        (I3, ["-1", "1", "2"], {}, r"q: cannot be read as .*: it holds text"),
        (I3, np.array(["2020-01-01"] * 3, dtype="M8[D]"), {}, r"q: .*it holds dates"),
        (I3, Q3, {"upper": np.array([1, 2, 3], dtype="m8[s]")}, r"upper: .*it holds durations"),
        (
            sp.csc_matrix((np.array(["1", "2"]), [0, 1], [0, 1, 2]), shape=(2, 2)),
            [1.0, 1.0],
            {},
            r"M: .*holds text",
        ),
        # a real solver must not drop imaginary parts with a warning
        (I3 * (1.0 + 1e-3j), Q3, {}, r"M: has complex entries"),
        (sp.csc_matrix(I3 * 1j), Q3, {}, r"M: has complex entries"),
        (I3, Q3 + 1j, {}, r"q: has complex entries"),
        (I3, Q3, {"lower": [0.0, 1j, 0.0]}, r"lower: has complex entries"),
        (I3, Q3, {"free": [3]}, r"free: row indices must lie in \[0, 3\)"),
        (I3, Q3, {"free": [-1]}, r"free: row indices must lie in \[0, 3\)"),
        (I3, Q3, {"free": [1, 1]}, r"free: contains repeated row indices"),
        (I3, Q3, {"free": [0.5]}, r"free: must be a list of integer row indices"),
        (I3, Q3, {"free": np.array([True, False])}, r"free: a boolean mask must have length 3"),
        (
            I3,
            Q3,
            {"lower": [0.0, 1.0, 0.0], "upper": [1.0, 1.0, 2.0]},
            r"need lower < upper.*\[1\]",
        ),
        (I3, Q3, {"lower": [0.0, np.nan, 0.0]}, r"bounds must not be NaN"),
        (I3, Q3, {"lower": [np.inf, 0.0, 0.0]}, r"lower must be < \+inf"),
        (I3, Q3, {"upper": [1.0, -np.inf, 1.0]}, r"upper > -inf"),
        (I3, Q3, {"lower": [0.0, 0.0]}, r"lower: expected a vector of length 3"),
        # numpy's bare OverflowError escaped
        ([[10**400, 0], [0, 1]], [1.0, 1.0], {}, r"^M: holds an integer beyond the float range"),
        (I3, [10**400, 1, 1], {}, r"^q: holds an integer beyond the float range"),
        (I3, Q3, {"lower": [-(10**400), 0, 0]}, r"^lower: holds an integer beyond the float"),
        (I3, Q3, {"upper": 10**400}, r"^upper: holds an integer beyond the float range"),
        # masked entries were read as the values under the mask
        (I3, np.ma.masked_array(Q3, [0, 1, 0]), {}, r"^q: is a masked array with .* at \[1\]"),
        (np.ma.masked_array(I3, I3 == 0), Q3, {}, r"^M: is a masked array with .* at \[\(0, 1\)"),
        (I3, Q3, {"lower": np.ma.masked_array(np.zeros(3), [1, 0, 0])}, r"^lower: is a masked"),
        # numpy's "setting an array element with a sequence"
        (I3, sp.csr_matrix(Q3), {}, r"^q: is a scipy sparse matrix; give a vector"),
        (I3, Q3, {"free": [1e20]}, r"^free: row indices must lie in \[0, 3\); got 1e\+20"),
    ],
)
def test_malformed_problem_raises_problem_error(M, q, kwargs, match):
    with pytest.raises(ProblemError, match=match):
        binlin.LCP(M, q, **kwargs)
    # ProblemError is also a ValueError and a BinlinError
    with pytest.raises(ValueError):
        binlin.LCP(M, q, **kwargs)
    if not {"lower", "upper"} & set(kwargs):  # solve_lcp's signature is (M, q, free, ...)
        with pytest.raises(binlin.BinlinError, match=match):
            binlin.solve_lcp(M, q, **kwargs)


def test_complex_data_with_zero_imaginary_part_is_taken():
    p = binlin.LCP(I3.astype(complex), Q3.astype(complex))
    assert p.q.dtype == np.float64
    assert binlin.solve(p).success


def test_non_operator_problem_argument():
    with pytest.raises(ProblemError, match="expected a binlin.LCP or BinarySystem"):
        binlin.solve("not a problem")
    # a matrix where the problem belongs: the message names the two ways in
    with pytest.raises(ProblemError, match=r"binlin.solve_lcp\(M, q\)"):
        binlin.solve(np.eye(3), [1.0, -1.0, 2.0])


def test_a_number_as_a_bound_is_the_bound_of_every_zone():
    scalar = binlin.LCP(2.0 * I3, [-5.0, 1.0, 6.0], lower=-1, upper=1.0)
    vector = binlin.LCP(2.0 * I3, [-5.0, 1.0, 6.0], lower=-np.ones(3), upper=np.ones(3))
    np.testing.assert_array_equal(scalar.lower, vector.lower)
    np.testing.assert_array_equal(scalar.upper, vector.upper)
    sol = binlin.solve(scalar)
    assert sol.success
    np.testing.assert_allclose(sol.z, [1.0, -0.5, -1.0])
    # a scalar bound still meets the checks of the vectors
    with pytest.raises(ProblemError, match="lower < upper"):
        binlin.LCP(I3, Q3, lower=2.0, upper=1.0)
    with pytest.raises(ProblemError, match="must not be NaN"):
        binlin.LCP(I3, Q3, upper=np.nan)


@pytest.mark.parametrize(
    "options, match",
    [
        ({"method": "simplex"}, r"method: unknown method 'simplex'; choose one of auto"),
        ({"method": None}, r"method: unknown method"),
        ({"tol": 0.0}, r"tol: must be a number in \(0, 1\)"),
        ({"tol": -1e-9}, r"tol: must be a number in \(0, 1\)"),
        ({"tol": 1.5}, r"tol: must be a number in \(0, 1\)"),
        ({"tol": np.nan}, r"tol: must be a number in \(0, 1\)"),
        ({"tol": "1e-9"}, r"tol: must be a number in \(0, 1\)"),
        ({"max_iter": -1}, r"max_iter: must be a non-negative integer"),
        ({"max_iter": 2.5}, r"max_iter: must be a non-negative integer"),
        (
            {"policy": "greedy"},
            r"policy: unknown policy 'greedy'; choose one of damped, safeguarded",
        ),
        ({"policy": 3}, r"policy: give a policy name or an AbstractPolicy"),
        ({"max_iter": True}, r"max_iter: must be a non-negative integer"),
        ({"max_iter": "x"}, r"max_iter: must be a non-negative integer"),
        ({"tol": True}, r"tol: must be a number in \(0, 1\)"),
        ({"max_stall": "x"}, r"max_stall: must be an integer >= 0"),
        ({"max_stall": None}, r"max_stall: must be an integer >= 0"),
        ({"max_stall": -1}, r"max_stall: must be an integer >= 0"),
    ],
)
def test_bad_solver_options_raise_parameter_error(options, match):
    problem = binlin.LCP(I3, Q3)
    with pytest.raises(ParameterError, match=match):
        binlin.solve(problem, **options)
    with pytest.raises(ParameterError, match=match):
        binlin.solve_lcp(I3, Q3, **options)
    # a sweep checks them when it is made, as solve does: a tolerance of 2
    # once let a step report w = -1 as solved
    if "method" not in options:  # a sweep has one method
        with pytest.raises(ParameterError, match=match):
            binlin.Sweep(problem, **options)


@pytest.mark.parametrize("throw", ["no", "False", 1, 0.0, None])
def test_throw_must_be_a_bool(throw):
    # a truthy string was read as True: "no" raised SolveError
    problem = binlin.LCP([[1.0, -1.0], [-1.0, 1.0]], [-1.0, -1.0])  # no solution
    with pytest.raises(ParameterError, match=r"throw: expected True or False, got"):
        binlin.solve(problem, throw=throw)
    with pytest.raises(ParameterError, match=r"throw: expected True or False, got"):
        binlin.solve_lcp([[1.0, -1.0], [-1.0, 1.0]], [-1.0, -1.0], throw=throw)
    with pytest.raises(ParameterError, match=r"throw: expected True or False, got"):
        binlin.Sweep(problem).solve(q=[-1.0, -1.0], throw=throw)


def test_throw_takes_numpy_bools():
    problem = binlin.LCP([[1.0, -1.0], [-1.0, 1.0]], [-1.0, -1.0])  # no solution
    assert not binlin.solve(problem, throw=np.False_).success
    with pytest.raises(binlin.SolveError):
        binlin.solve(problem, throw=np.True_)


@pytest.mark.parametrize("tol", [5, 1.0, -1e-9, np.nan, "x", True])
def test_the_certificate_refuses_a_tolerance_outside_0_1(tol):
    with pytest.raises(ParameterError, match=r"tol: must be a number in \(0, 1\)"):
        binlin.check_lcp([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0], [0.0, 0.0], tol=tol)
    with pytest.raises(ParameterError, match=r"tol: must be a number in \(0, 1\)"):
        binlin.solve_lcp(I3, Q3).residuals(tol=tol)


@pytest.mark.parametrize(
    "free, match",
    [
        ([[0], [1, 0]], "free: give a flat list"),
        ([[0], [1]], r"free: give a flat list .* got shape \(2, 1\)"),
        (np.array([[True, False, True]]), r"free: .*shape \(1, 3\)"),
        ([0.0, 2.0], None),
        (["a"], "free: must be a list"),
        (np.array([1.0, 0.0, 0.0]), "free: 3 floats of 0 and 1 could be a mask or row indices"),
    ],
)
def test_free_rows_as_nested_lists_floats_and_strings(free, match):
    if match is None:  # whole numbers as floats are indices
        assert binlin.LCP(I3, Q3, free=free).free.tolist() == [True, False, True]
    else:
        with pytest.raises(binlin.ProblemError, match=match):
            binlin.LCP(I3, Q3, free=free)


def test_max_iter_zero_is_allowed_and_honest():
    sol = binlin.solve_lcp(2 * I3, [-1.0, 1.0, -1.0], max_iter=0)
    assert sol.success and sol.iterations == 0  # the default start is already right
    # a wrong start and no pivot allowed: no answer ...
    M = 2 * I3 + np.diag([1.0, 1.0], 1) + np.diag([1.0, 1.0], -1)
    sol = binlin.solve_lcp(M, [-1.0, 1.0, -1.0], max_iter=0, init=[1])
    assert not sol.success and sol.status is binlin.Status.MAX_ITERATIONS
    # ... but for a reducible M, whose 1 x 1 components' own starts are right
    sol = binlin.solve_lcp(2 * I3, [-1.0, 1.0, -1.0], max_iter=0, init=[1])
    assert sol.success and sol.method == "components" and sol.iterations == 0


def test_valid_forms_of_input():
    M = [[2.0, 1.0], [1.0, 2.0]]
    p = binlin.LCP(M, [[-5.0], [-6.0]])  # a column vector is read as a vector
    assert p.n == 2 and p.q.shape == (2,)
    assert p.symmetric is True
    assert binlin.LCP(np.array([[2.0, 1.0], [0.0, 2.0]]), [1.0, 1.0]).symmetric is False
    assert binlin.LCP(sp.csr_matrix(np.array(M)), [1.0, 1.0]).symmetric is True
    assert binlin.LCP(M, [1.0, 1.0], free=np.array([1.0])).free.tolist() == [False, True]
    assert binlin.LCP(M, [1.0, 1.0], free=[]).free.tolist() == [False, False]
    assert binlin.LCP(M, [1.0, 1.0], free=np.array([True, False])).free.tolist() == [True, False]


def test_problem_is_frozen_and_its_arrays_read_only():
    p = binlin.LCP(I3, Q3, free=[2])
    with pytest.raises(AttributeError):
        p.q = np.zeros(3)
    for arr in (p.q, p.free, p.lower, p.upper):
        with pytest.raises(ValueError):
            arr[0] = 1


def _cannot_be_made_writable(arr: np.ndarray) -> None:
    """Neither ``arr`` nor any array it is a view of can be made writable."""
    while isinstance(arr, np.ndarray):
        assert not arr.flags.writeable
        with pytest.raises(ValueError):
            arr.setflags(write=True)
        arr = arr.base


def test_a_problem_s_arrays_cannot_be_made_writable_again():
    # they owned their data, read-only by a flag that setflags(write=True)
    # cleared: q changed after a certified solve, and success then
    # disagreed with residuals()
    p = binlin.LCP(I3, Q3, free=[2], upper=[1.0, np.inf, np.inf])
    sol = binlin.solve(p)
    for arr in (p.q, p.free, p.lower, p.upper, p.with_q(-Q3).q):
        _cannot_be_made_writable(arr)
    assert sol.success and sol.residuals().ok


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"free": [1]}, {"lower": -1.0, "upper": [0.5, np.inf, 2.0]}],
)
def test_a_pickled_problem_keeps_its_arrays_read_only(kwargs):
    import pickle

    p = binlin.LCP(I3, Q3, **kwargs)
    r = pickle.loads(pickle.dumps(p))
    for name in ("q", "free", "lower", "upper"):
        np.testing.assert_array_equal(getattr(r, name), getattr(p, name))
        _cannot_be_made_writable(getattr(r, name))
    assert binlin.solve(r).success


@pytest.mark.parametrize(
    "q, match",
    [
        (None, r"q: missing \(None\)"),
        (
            [1.0, None, 0.0],
            r"q: contains NaN or infinite entries \(or None in a list\) at rows \[1\]",
        ),
    ],
)
def test_a_missing_q_is_named_as_missing(q, match):
    # None read as numbers is a NaN of shape (): "got shape ()" said nothing
    with pytest.raises(ProblemError, match=match):
        binlin.LCP(I3, q)


def test_free_rows_get_infinite_bounds_and_infinite_bounds_make_free_rows():
    p = binlin.LCP(I3, Q3, free=[0], lower=[5.0, 0.0, -np.inf], upper=[6.0, 1.0, np.inf])
    assert p.lower[0] == -np.inf and p.upper[0] == np.inf
    assert p.free.tolist() == [True, False, True]
    assert p.is_box  # row 1 has a finite upper bound
    assert not binlin.LCP(I3, Q3, free=[0]).is_box


def test_with_q_shares_the_operator_and_keeps_the_structure():
    p = binlin.LCP(I3, Q3, free=[1], upper=[1.0, np.inf, 2.0], name="x")
    r = p.with_q([1.0, 2.0, 3.0])
    assert r.operator is p.operator
    assert r.free.tolist() == p.free.tolist()
    np.testing.assert_array_equal(r.upper, p.upper)
    assert r.name == "x"
    with pytest.raises(ProblemError, match="q: expected a vector of length 3"):
        p.with_q([1.0])
    with pytest.raises(ProblemError, match="q: contains NaN"):
        p.with_q([1.0, np.inf, 3.0])
    # the new q is its own read-only copy, the old problem untouched
    q = np.array([4.0, 5.0, 6.0])
    r = p.with_q(q)
    q[0] = 0.0
    assert r.q.tolist() == [4.0, 5.0, 6.0] and not r.q.flags.writeable
    np.testing.assert_array_equal(p.q, Q3)
    assert type(r) is type(p) and binlin.solve(r).success


def test_repr_names_the_kind():
    assert repr(binlin.LCP(I3, Q3)).startswith("LCP(n=3")
    assert repr(binlin.LCP(I3, Q3, free=[0])).startswith("MLCP(n=3, free=1")
    assert repr(binlin.LCP(I3, Q3, upper=[1, 1, 1])).startswith("box LCP")


def test_unknown_options_are_named_and_solve_lcp_takes_bounds():
    # options passed on by solve_lcp (and the domain modules) used to end
    # in a bare TypeError
    with pytest.raises(ParameterError, match="bogus: not an option of binlin.solve"):
        binlin.solve_lcp(I3, Q3, bogus=1)
    with pytest.raises(ParameterError, match="foo: not an option"):
        binlin.solve(binlin.LCP(I3, Q3), foo=1)
    sol = binlin.solve_lcp(2 * I3, [-1.0, 1.0, -4.0], lower=[0, 0, 0], upper=[1, 1, 1])
    assert sol.success and sol.z.tolist() == [0.5, 0.0, 1.0]


def test_a_sweep_step_refuses_a_problem_it_cannot_take():
    sweep = binlin.Sweep(binlin.LCP(I3, Q3))
    with pytest.raises(binlin.ProblemError, match="problem: expected a binlin.LCP"):
        sweep.solve(problem=[[1.0]])
    with pytest.raises(binlin.ProblemError, match="same operator object"):
        sweep.solve(problem=binlin.LCP(I3, Q3, free=[0]))
    p = sweep.problem
    other = binlin.LCP(p.operator, p.q, free=[0])
    with pytest.raises(binlin.ProblemError, match=r"same equality rows \(free\)"):
        sweep.solve(problem=other)


@pytest.mark.parametrize("name", [None, 5, b"bytes", ["a"]])
def test_a_name_that_is_not_a_string_is_refused(name):
    with pytest.raises(ProblemError, match=f"name: must be a str, got {type(name).__name__}"):
        binlin.LCP(np.eye(1), [1.0], name=name)


def test_the_callers_dense_matrix_is_held_not_copied():
    # an n x n copy would double a large problem's memory (documented)
    M = np.eye(2)
    assert binlin.LCP(M, [1.0, 1.0]).operator.M is M


@pytest.mark.parametrize("symmetric", ["yes", 1, 0.0])
def test_symmetric_must_be_a_bool_or_none(symmetric):
    with pytest.raises(binlin.ProblemError, match="symmetric: expected True or False, or None"):
        binlin.LCP(I3, Q3, symmetric=symmetric)


def test_solve_lcp_takes_policy_and_max_stall_as_solve_does():
    # they were hidden in **options: not in the signature, help() or an IDE
    shortcut = inspect.signature(binlin.solve_lcp).parameters
    full = inspect.signature(binlin.solve).parameters
    for name in ("policy", "max_stall"):
        assert shortcut[name].kind is inspect.Parameter.KEYWORD_ONLY
        assert shortcut[name].default == full[name].default
    fixed = ["M", "q", "free", "method", "init", "tol", "max_iter", "throw"]
    assert [p.name for p in shortcut.values()][: len(fixed)] == fixed
    rng = np.random.default_rng(7)
    A = rng.standard_normal((6, 6))
    M, q = A @ A.T + np.eye(6), rng.standard_normal(6)
    for policy, max_stall in [("single", 3), ("safeguarded", 0), ("block", 3)]:
        sol = binlin.solve_lcp(M, q, method="factor", policy=policy, max_stall=max_stall)
        ref = binlin.solve(binlin.LCP(M, q), method="factor", policy=policy, max_stall=max_stall)
        assert sol.success and np.array_equal(sol.z, ref.z)
        assert [r.rule for r in sol.trace] == [r.rule for r in ref.trace]


def test_a_flag_is_a_bool_and_nothing_else():
    from binlin.flags import check_flag

    assert check_flag(True, "x") is True and check_flag(np.False_, "x") is False
    assert check_flag(None, "x", "decide") is None
    for bad in ("no", "False", 1, 0.0):
        with pytest.raises(ParameterError, match=r"x: expected True or False, got"):
            check_flag(bad, "x")
    with pytest.raises(ParameterError, match=r"x: expected True or False, got NoneType"):
        check_flag(None, "x")  # None only where the option takes it
    with pytest.raises(binlin.ProblemError, match=r"or None \(detect\), got str 'no'"):
        check_flag("no", "x", "detect", binlin.ProblemError)


_BOOLEANS = [
    True,
    np.True_,
    [True, False, True],
    [0.0, True, 1.0],
    np.ones(3, dtype=bool),
    [[True], [0.0], [1.0]],
]


@pytest.mark.parametrize("value", _BOOLEANS)
@pytest.mark.parametrize("name", ["lower", "upper"])
def test_a_boolean_bound_is_refused_not_read_as_one(name, value):
    """lower=True was the bound 1 in every zone: solve_lcp(M, q, lower=True)
    solved another problem, and check_lcp judged against it."""
    match = rf"^{name}: holds booleans \(True would be read as 1\)"
    with pytest.raises(ProblemError, match=match):
        binlin.LCP(I3, Q3, **{name: value})
    with pytest.raises(ProblemError, match=match):
        binlin.solve_lcp(I3, Q3, **{name: value})
    with pytest.raises(ProblemError, match=match):
        binlin.check_lcp(I3, Q3, np.ones(3), **{name: value})


@pytest.mark.parametrize(
    "value", [[True, 1.0, 1.0], np.array([True, False, True]), (1, 1, np.True_)]
)
def test_booleans_in_q_are_refused(value):
    with pytest.raises(ProblemError, match=r"^q: holds booleans"):
        binlin.LCP(I3, value)
    with pytest.raises(ProblemError, match=r"^q: holds booleans"):
        binlin.LCP(I3, Q3).with_q(value)


def test_with_q_and_check_lcp_refuse_what_q_refuses():
    p = binlin.LCP(I3, Q3)
    with pytest.raises(ProblemError, match=r"^q: holds an integer beyond the float range"):
        p.with_q([10**400, 0, 0])
    with pytest.raises(ProblemError, match=r"^q: is a masked array"):
        p.with_q(np.ma.masked_array(Q3, [0, 0, 1]))
    # z refuses them as q does: [True, False, True] was the candidate [1, 0, 1]
    for z, match in [
        ([True, False, True], r"^z: holds booleans"),
        ([10**400, 0, 0], r"^z: holds an integer beyond the float range"),
        (np.ma.masked_array(np.ones(3), [1, 0, 0]), r"^z: is a masked array"),
        (sp.csr_matrix(np.ones(3)), r"^z: is a scipy sparse matrix"),
    ]:
        with pytest.raises(ProblemError, match=match):
            binlin.check_lcp(I3, Q3, z)
    # a masked array with nothing masked is its data
    assert binlin.solve_lcp(np.ma.masked_array(I3), np.ma.masked_array(Q3)).success


def test_numeric_bounds_and_the_problems_binlin_builds_are_unaffected():
    p = binlin.LCP(I3, [1, -2, 3], lower=np.array([-1, 0, 0]), upper=[2, np.inf, 1])
    assert p.lower.tolist() == [-1.0, 0.0, 0.0] and p.q.tolist() == [1.0, -2.0, 3.0]
    from binlin.circuits import library
    from binlin.plasticity import three_bar_truss

    truss = three_bar_truss(0.5).system({0: (0.0, -5e4)})
    for system in (library.half_wave_rectifier(), binlin.testing.murty(4), truss):
        assert binlin.solve(system).success


@pytest.mark.parametrize("rows", [[True, 2], [np.True_, 0], [1, False], (0, True)])
def test_a_list_mixing_booleans_and_indices_is_refused(rows):
    """[True, 2] was read as the rows 1 and 2."""
    match = r"mixes booleans and numbers; give a boolean mask of length 3 or integer"
    with pytest.raises(ProblemError, match=rf"^free: {match}"):
        binlin.LCP(I3, Q3, free=rows)
    with pytest.raises(ProblemError, match=rf"^init: {match}"):
        binlin.solve(binlin.LCP(I3, Q3), init=rows)
    with pytest.raises(ProblemError, match=rf"^rows: {match}"):
        binlin.DenseOperator(I3).block(rows, [0])
    # a list of booleans alone is a mask, of integers alone indices
    assert np.flatnonzero(binlin.LCP(I3, Q3, free=[True, False, True]).free).tolist() == [0, 2]
    assert np.flatnonzero(binlin.LCP(I3, Q3, free=[2, 0]).free).tolist() == [0, 2]
