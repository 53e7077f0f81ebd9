"""binlin.testing refuses bad generator arguments with a ParameterError that
names the argument, instead of returning NaN matrices or raising numpy's own
errors."""

from __future__ import annotations

import numpy as np
import pytest

import binlin
from binlin import testing as T


def _rng():
    return np.random.default_rng(0)


_BAD = [
    *[
        (f"{f}(cond={c})", lambda f=f, c=c: getattr(T, f)(4, _rng(), c), "cond")
        for f in ("spd_matrix", "random_spd")
        for c in (0.5, 0.0, -1.0, np.inf, np.nan)
    ],
    *[
        (f"planted(fraction={x})", lambda x=x: T.planted(np.eye(4), _rng(), fraction=x), "fraction")
        for x in (-0.1, 1.5, np.nan)
    ],
    *[
        (f"contact_kernel(length={x})", lambda x=x: T.contact_kernel(4, length=x), "length")
        for x in (0.0, -1.0, np.inf, np.nan)
    ],
    *[
        (
            f"contact_kernel(stiffness={x})",
            lambda x=x: T.contact_kernel(4, stiffness=x),
            "stiffness",
        )
        for x in (0.0, -1.0, np.inf)
    ],
    *[
        (
            f"bordered_contact(length={x})",
            lambda x=x: T.bordered_contact(5, _rng(), length=x),
            "length",
        )
        for x in (0.0, -1.0)
    ],
    (
        "triangular_p_matrix(spread=-1)",
        lambda: T.triangular_p_matrix(4, _rng(), spread=-1.0),
        "spread",
    ),
    (
        "triangular_p_matrix(lower='no')",
        lambda: T.triangular_p_matrix(4, _rng(), lower="no"),
        "lower",
    ),
    ("random_p_triangular(lower='no')", lambda: T.random_p_triangular(4, _rng(), "no"), "lower"),
    ("random_p_triangular(lower=1)", lambda: T.random_p_triangular(4, _rng(), 1), "lower"),
    *[
        (f"{f}(dense='no')", lambda f=f: getattr(T, f)(5, _rng(), dense="no"), "dense")
        for f in ("bordered_contact", "bordered_contact_planted")
    ],
    *[
        (
            f"planted(n_degenerate={k})",
            lambda k=k: T.planted(np.eye(4), _rng(), n_degenerate=k),
            "n_degenerate",
        )
        for k in (1.5, -1, True)
    ],
    *[
        (f"degenerate(n_degenerate={k})", lambda k=k: T.degenerate(6, _rng(), k), "n_degenerate")
        for k in (1.5, -1, 100)
    ],
    *[
        (f"pd_nonsym_matrix(skew={x})", lambda x=x: T.pd_nonsym_matrix(4, _rng(), skew=x), "skew")
        for x in (np.nan, np.inf, "2")
    ],
    *[
        (
            f"hidden_minkowski_matrix(density={x})",
            lambda x=x: T.hidden_minkowski_matrix(4, _rng(), x),
            "density",
        )
        for x in (-0.1, 1.5, np.nan)
    ],
    ("spd_matrix(n=True)", lambda: T.spd_matrix(True, _rng()), "n"),
    ("random_spd(n=np.True_)", lambda: T.random_spd(np.True_, _rng()), "n"),
    # a ragged list met numpy's ValueError; 0/1 numbers were a mask, though as
    # row indices (free=) [1, 0, 1, 1] would be rows {0, 1}
    *[
        (f"planted(active={a!r})", lambda a=a: T.planted(np.eye(4), _rng(), active=a), "active")
        for a in (
            [[True, False], [True]],
            [1, 0, 1, 1],
            np.ones(4),
            "abcd",
            np.ones(3, dtype=bool),
            np.ones((4, 1), dtype=bool),
        )
    ],
    # an orientation in a numpy array met `in`: numpy's truth-value ValueError
    *[
        (f"{f}(orientation={o!r})", lambda f=f, o=o: getattr(T, f)(4, o), "orientation")
        for f in ("murty", "fathi", "exponential_solution")
        for o in (np.array([]), np.array(["lower", "upper"]), np.array("lower"), None)
    ],
]


# a RuntimeWarning (NaN from a log or a division) means the check came too late
@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(("case", "call", "name"), _BAD, ids=[c for c, _, _ in _BAD])
def test_bad_arguments_are_parameter_errors_naming_the_argument(case, call, name):
    with pytest.raises(binlin.ParameterError, match=f"^{name}: "):
        call()


@pytest.mark.parametrize(
    "call",
    [
        lambda: T.spd_matrix(4, _rng(), 1.0),
        lambda: T.spd_matrix(4, _rng(), np.float64(1e6)),
        lambda: T.planted(np.eye(4), _rng(), fraction=0.0),
        lambda: T.planted(np.eye(4), _rng(), fraction=1),
        lambda: T.triangular_p_matrix(4, _rng(), lower=np.True_, spread=0.0),
        lambda: T.hidden_minkowski_matrix(4, _rng(), 0.0),
        lambda: T.hidden_minkowski_matrix(4, _rng(), 1.0),
        lambda: T.pd_nonsym_matrix(4, _rng(), skew=-2.0),
        lambda: T.degenerate(6, _rng(), np.int64(3)),
    ],
)
def test_the_edges_of_the_ranges_are_accepted(call):
    call()


def test_spd_matrix_has_the_condition_number_asked_for():
    assert np.linalg.cond(T.spd_matrix(6, _rng(), 1e4)) == pytest.approx(1e4, rel=1e-8)


def test_degenerate_refuses_too_many_zones_as_planted_does():
    # 3 of 6 zones are inactive: a request for 4 degenerate ones is refused, not clamped
    with pytest.raises(binlin.ParameterError, match=r"n_degenerate: must lie in \[0, 3\]"):
        T.degenerate(6, _rng(), 4)
    assert T.degenerate(6, _rng(), 3).name == "degenerate(n=6, k=3)"


@pytest.mark.parametrize("as_list", [False, True])
def test_planted_takes_a_boolean_mask_of_active_rows(as_list):
    active = np.array([True, False, True, False])
    pl = T.planted(np.eye(4), _rng(), active=active.tolist() if as_list else active, free=[2])
    np.testing.assert_array_equal(pl.active, active)  # row 2 is active as an equality row
    assert pl.z[0] > 0 and pl.z[1] == pl.z[3] == 0
    assert active.tolist() == [True, False, True, False]  # the caller's mask is not changed
