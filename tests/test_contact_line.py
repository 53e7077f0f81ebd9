"""line_contact: Hertz at coarse grids, lazy against dense, the exclusion
bound, load against approach control, and bad input."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from binlin import AbstractOperator, ParameterError, ProblemError, Solution, dottest
from binlin.contact import influence_contact, line_contact, scene, strip_kernel
from binlin.contact.block_toeplitz import BlockToeplitzOperator
from binlin.contact.hertz import hertz_line
from binlin.contact.scene import _ScaledOperator
from binlin.contact.surface import love_kernel
from binlin.contact.toeplitz import RestrictedToeplitzOperator, ToeplitzOperator
from binlin.operators import SparseOperator, as_operator
from binlin.solution import certify

R, E_STAR, P = 0.01, 1.0e11, 1.0e5


def _cylinder(per_a: float, span: float = 4.0):
    h = hertz_line(P, R, E_STAR)
    dx = h.a / per_a
    m = int(np.ceil(span * h.a / dx))
    x = dx * np.arange(-m, m + 1)
    return h, x, x**2 / (2 * R)


@pytest.fixture(scope="module")
def hertz_runs():
    out = {}
    for per_a in (10.3, 20.3, 40.3):
        h, x, v = _cylinder(per_a)
        out[per_a] = (h, x, line_contact(x, v, E_STAR, P))
    return out


def test_hertz_peak_pressure_converges_at_second_order(hertz_runs):
    errs = {k: abs(r.peak_pressure / h.p0 - 1) for k, (h, _, r) in hertz_runs.items()}
    # observed on this discretisation: 3.5e-4, 8.5e-5, 2.1e-5 (order 2)
    assert errs[10.3] < 6e-4
    assert errs[20.3] < 1e-3 / 5, "target: below 0.1 % at a/dx >= 20"
    order = np.log(errs[10.3] / errs[40.3]) / np.log(40.3 / 10.3)
    assert 1.6 < order < 2.4


def test_hertz_force_width_and_sag(hertz_runs):
    for per_a, (h, x, r) in hertz_runs.items():
        assert r.success and r.energy_fell
        assert r.total_force == pytest.approx(P, rel=1e-12)
        dx = x[1] - x[0]
        assert abs(r.contact_width - 2 * h.a) <= 2 * dx  # quantised to whole zones
        # profile: observed max error inside |x| < 0.9 a is 3e-3, 3e-4, 9e-5 p0;
        # at the edge zone, where p ~ sqrt(a - |x|), about 4 %, 3 %, 2 %
        inside = np.abs(x) < 0.9 * h.a
        err = np.abs(r.pressure - h.pressure(x)) / h.p0
        assert err[inside].max() < 5e-3 * (10.3 / per_a) ** 2
        assert err.max() < 0.06
        i0, i2 = np.argmin(np.abs(x)), np.argmin(np.abs(x - 2 * h.a))
        sag = r.displacement[i0] - r.displacement[i2]  # datum-free
        assert sag == pytest.approx(float(h.sag(x[i2])), rel=2e-3)


def test_lazy_reduced_scene_equals_dense_full_scene():
    h, x, v = _cylinder(12.3)
    lazy = line_contact(x, v, E_STAR, P)
    dense = line_contact(x, v, E_STAR, P, operator="dense", reduce=False)
    assert lazy.n_modelled < lazy.n_zones == dense.n_modelled
    np.testing.assert_array_equal(lazy.in_contact, dense.in_contact)
    np.testing.assert_allclose(lazy.pressure, dense.pressure, rtol=1e-9, atol=1e-9 * h.p0)
    assert lazy.approach == pytest.approx(dense.approach, rel=1e-9)
    assert isinstance(lazy.solution, Solution) and lazy.solution.z.size == x.size + 1
    # the certificate covers every zone, the excluded ones included
    assert lazy.solution.residuals().ok
    assert lazy.gap.min() >= -1e-9 * v.max()


def _wavy(seed: int, n: int):
    rng = np.random.default_rng(seed)
    x = np.linspace(-0.05, 0.05, n)
    k = rng.integers(2, 9)
    v = (
        rng.uniform(0.2, 2.0) * 1e-3 * (x / 0.05) ** 2
        + rng.uniform(0, 2e-4) * np.sin(k * np.pi * x / 0.05) ** 2
    )
    v += rng.uniform(0, 2e-5) * rng.random(n)
    return x, v - v.min()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    load=st.floats(1e3, 3e5),
    influence=st.sampled_from(["strip", "flamant"]),
)
def test_excluded_zones_never_close(seed, load, influence):
    """The bound that leaves zones out is rigorous: the full problem solved
    without reduction has no contact among the excluded zones."""
    x, v = _wavy(seed, 160)
    reduced = line_contact(x, v, 5e9, load, influence=influence)
    full = line_contact(x, v, 5e9, load, influence=influence, reduce=False)
    assert reduced.success and full.success
    np.testing.assert_array_equal(reduced.in_contact, full.in_contact)
    np.testing.assert_allclose(reduced.force, full.force, atol=1e-8 * load)


@pytest.mark.parametrize("method", ["auto", "storage", "schur", "resolve"])
def test_approach_control_reproduces_load_control(method):
    x, v = _wavy(7, 120)
    by_load = line_contact(x, v, 5e9, 5e4)
    by_approach = line_contact(
        x, v, 5e9, approach=by_load.approach, method=method, operator="dense"
    )
    assert by_approach.success and by_approach.load is None
    np.testing.assert_array_equal(by_approach.in_contact, by_load.in_contact)
    np.testing.assert_allclose(by_approach.force, by_load.force, rtol=1e-7, atol=1e-9 * 5e4)
    assert by_approach.energy_history.size == 0 and by_approach.energy_fell is None


def test_approach_below_first_contact_gives_no_force():
    x, v = _wavy(3, 50)
    r = line_contact(x, v + 1e-3, 5e9, approach=0.5e-3)
    assert r.success and not r.in_contact.any() and r.total_force == 0.0


def test_datum_changes_the_approach_not_the_forces():
    x, v = _wavy(11, 100)
    a = line_contact(x, v, 5e9, 4e4)
    b = line_contact(x, v, 5e9, 4e4, ref_radius=50.0)
    np.testing.assert_allclose(a.force, b.force, rtol=1e-8, atol=1e-10 * 4e4)
    assert abs(a.approach - b.approach) > 1e-9


@pytest.mark.parametrize("offset", [100.0, 1000.0])
def test_an_offset_of_the_gaps_moves_the_approach_not_the_forces(offset):
    # 10^7 to 10^8 times the deformation: the gaps are measured from the least
    # one, so the offset no longer sets every row's tolerance
    x = np.linspace(-1e-3, 1e-3, 101)
    v = x**2 / 0.02
    a = line_contact(x, v, 1e11, 1e5)
    b = line_contact(x, v + offset, 1e11, 1e5)
    assert b.success and (b.in_contact == a.in_contact).all()
    # what the offset's rounding of the gaps leaves: eps * offset / deformation
    np.testing.assert_allclose(b.force, a.force, rtol=0, atol=1e-5 * a.force.max())
    assert abs(b.approach - offset - a.approach) <= 1e-12 * offset
    np.testing.assert_allclose(b.energy_history[-1], 1e5 * b.approach, rtol=1e-12)


def test_warm_start_from_previous_result():
    x, v = _wavy(5, 200)
    first = line_contact(x, v, 5e9, 6e4)
    with pytest.raises(ProblemError, match="init: the previous ContactResult has 200 zones"):
        line_contact(x[:100], v[:100], 5e9, 6e4, init=first)
    again = line_contact(x, v, 5e9, 6.1e4, init=first)
    cold = line_contact(x, v, 5e9, 6.1e4)
    assert again.success and again.iterations <= cold.iterations
    np.testing.assert_allclose(again.force, cold.force, rtol=1e-8, atol=1e-10 * 6e4)


def test_influence_contact_dense_W():
    x, v = _wavy(2, 60)
    c = strip_kernel(60, x[1] - x[0], 5e9)
    W = c[np.abs(np.arange(60)[:, None] - np.arange(60)[None, :])]
    a = influence_contact(W, v, 3e4, x=x, dx=x[1] - x[0])
    b = line_contact(x, v, 5e9, 3e4)
    np.testing.assert_allclose(a.force, b.force, rtol=1e-9, atol=1e-10 * 3e4)


class _LazyExponential(AbstractOperator):
    """``W_ij = a exp(-|i - j| / L)``, held as nothing but its rule: a user
    operator without structure the scene knows, which must never be made
    dense."""

    def __init__(self, n: int, a: float = 1e-9, L: float = 3.0) -> None:
        self.shape, self.symmetric, self.a, self.L = (n, n), True, a, L

    def _block(self, rows, cols):
        return self.a * np.exp(-np.abs(rows[:, None] - cols[None, :]) / self.L)

    def _to_dense(self):
        raise AssertionError("the scene built W as an n x n array")


def _dense_forbidden(monkeypatch):
    """Make every W the scene may be given refuse to_dense()."""
    for cls in (SparseOperator, BlockToeplitzOperator, RestrictedToeplitzOperator):

        def refuse(self):
            raise AssertionError(f"the scene built the {type(self).__name__} W as an n x n array")

        monkeypatch.setattr(cls, "_to_dense", refuse)


def _tridiagonal(n: int) -> sp.csr_matrix:
    off = np.full(n - 1, 0.3)
    return sp.diags([off, np.ones(n), off], [-1, 0, 1], format="csr") * 1e-9


def _scene_W(kind: str, n_side: int):
    """A W of ``n_side**2`` zones of the given kind (of fewer, with a hole,
    for ``"restricted"``) and a bowl-shaped gap (m)."""
    n = n_side**2
    x = np.linspace(-1.0, 1.0, n_side)
    if kind in ("sparse", "lazy"):
        W = _tridiagonal(n) if kind == "sparse" else _LazyExponential(n)
        return W, 1e-6 * np.linspace(-1.0, 1.0, n) ** 2
    gap = 1e-6 * (x[:, None] ** 2 + x[None, :] ** 2).ravel()
    W = BlockToeplitzOperator(love_kernel(n_side, n_side, 2.0 / n_side, 2.0 / n_side, 1e11))
    if kind == "block-toeplitz":
        return W, gap
    # a grid with a hole: the zones of a restricted block-Toeplitz W
    keep = np.flatnonzero(np.hypot(*np.meshgrid(x, x, indexing="ij")).ravel() > 0.3)
    return W.restrict(keep), gap[keep]


def _dense(W) -> np.ndarray:
    """The n x n array of a small W, from its entries (not its to_dense)."""
    if sp.issparse(W):
        return W.toarray()
    return W._block(np.arange(W.n), np.arange(W.n))


@pytest.mark.parametrize("kind", ["sparse", "lazy", "block-toeplitz", "restricted"])
@pytest.mark.parametrize("control", [{"load": 3e-3}, {"approach": 2e-7}])
@pytest.mark.parametrize("reduce", [True, False])
def test_influence_contact_reads_a_sparse_or_lazy_W_in_pieces(monkeypatch, kind, control, reduce):
    # the same answer, and the same zones left out, as for the dense W,
    # without ever building W as an n x n array
    W, gap = _scene_W(kind, 12)
    dense = _dense(W)
    ref = influence_contact(dense, gap, reduce=reduce, **control)
    _dense_forbidden(monkeypatch)
    r = influence_contact(W, gap, reduce=reduce, **control)
    assert r.success and ref.success
    assert r.n_modelled == ref.n_modelled
    np.testing.assert_array_equal(r.in_contact, ref.in_contact)
    scale = float(np.abs(ref.force).max())
    np.testing.assert_allclose(r.force, ref.force, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(r.displacement, dense @ r.force, rtol=1e-12, atol=0)


@pytest.mark.parametrize("kind", ["sparse", "block-toeplitz"])
@pytest.mark.parametrize("reduce", [True, False])
def test_influence_contact_of_40000_zones_stays_far_below_n_squared_memory(
    monkeypatch, kind, reduce
):
    # a sparse (O(nnz)) or block-Toeplitz (O(n)) W of 40,000 zones with a few
    # in contact: the n x n array would be 12.8 GB (refused here, not built)
    W, gap = _scene_W(kind, 200)
    _dense_forbidden(monkeypatch)
    n, load = gap.size, 1e-3
    tracemalloc.start()
    try:
        r = influence_contact(W, gap, load, reduce=reduce)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 200 * n * 8  # some hundred n-vectors, n / 200 of n^2 entries
    assert r.success and 0 < r.in_contact.sum() < 100
    # the answer on every zone, against W's own product
    u = W @ r.force if kind == "sparse" else W.matvec(r.force)
    d = gap + u - r.approach
    assert r.force.min() >= 0.0 and r.total_force == pytest.approx(load, rel=1e-12)
    assert d.min() >= -1e-9 * np.abs(gap).max()
    assert np.abs(d[r.in_contact]).max() <= 1e-9 * np.abs(gap).max()
    np.testing.assert_allclose(r.displacement, u, rtol=1e-10, atol=1e-12 * np.abs(u).max())


def test_the_scaled_view_of_W_hands_out_factor_times_its_pieces():
    rng = np.random.default_rng(5)
    for kind in ("sparse", "block-toeplitz"):
        op = as_operator(_scene_W(kind, 9)[0])
        M = _dense(op)
        for keep in (None, np.sort(rng.choice(op.n, size=40, replace=False))):
            view = _ScaledOperator(op, 3.0, keep)
            K = np.arange(op.n) if keep is None else keep
            S = 3.0 * M[np.ix_(K, K)]
            x = rng.standard_normal(view.n)
            np.testing.assert_array_equal(view.block(np.arange(view.n), [0, 7]), S[:, [0, 7]])
            np.testing.assert_array_equal(view.sparse_block([1, 2], [2, 3]).toarray(), S[1:3, 2:4])
            np.testing.assert_allclose(view.matvec(x), S @ x, rtol=0, atol=1e-12 * np.abs(S).sum())
            np.testing.assert_allclose(
                view.fast_matvec(x), S @ x, rtol=0, atol=1e-12 * np.abs(S).sum()
            )
            np.testing.assert_allclose(view.abs_matvec(x), np.abs(S) @ np.abs(x), rtol=1e-12)
            np.testing.assert_array_equal(view.diagonal(), np.diag(S))
            np.testing.assert_allclose(
                view.column_abs_max([0, 5]), np.abs(S[:, [0, 5]]).max(axis=0)
            )
            assert view.norm_inf() == pytest.approx(np.abs(S).sum(axis=1).max(), rel=1e-12)
            assert dottest(view, rng) < 1e-12
            assert (
                view.restrict(np.array([1, 3])).block([0, 1], [0, 1]).tolist()
                == S[np.ix_([1, 3], [1, 3])].tolist()
            )


@pytest.mark.parametrize("control", [{"load": P}, {"approach": 2e-6}])
def test_line_contact_multiplies_by_w_once_after_the_solve(monkeypatch, control):
    # one product of W gives w on every zone (passed to the certificate) and
    # the displacement; every field is what separate products would give
    h, x, v = _cylinder(10.3)
    n, calls = x.size, []
    real, real_solve = ToeplitzOperator.matvec, scene.solve

    def counted(self, y):
        if self.n == n:
            calls.append(1)
        return real(self, y)

    def solve(*args, **kwargs):  # the products from here on are the scene's own
        sol = real_solve(*args, **kwargs)
        calls.clear()
        return sol

    monkeypatch.setattr(ToeplitzOperator, "matvec", counted)
    monkeypatch.setattr(scene, "solve", solve)
    r = line_contact(x, v, E_STAR, **control)
    monkeypatch.setattr(ToeplitzOperator, "matvec", real)
    assert r.success and r.n_modelled < n
    assert len(calls) == 1
    full, z = r.problem, r.solution.z
    w = full.operator.matvec(z) + full.q
    assert r.solution.certificate == certify(full, z, tol=r.solution.certificate.tol)
    w[r.solution.active] = 0.0
    np.testing.assert_array_equal(r.solution.w, w)
    Ws = full.operator.A if control.get("load") else full.operator
    np.testing.assert_array_equal(r.displacement, Ws.matvec(z[:n]) * r.length_scale)


X = np.linspace(0, 1e-2, 11)
V = (X - 5e-3) ** 2


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"x": np.r_[X[:-1], 1.2e-2]}, "uniformly spaced"),
        ({"x": X[::-1]}, "increasing"),
        ({"x": X[:1], "gap": V[:1]}, "at least two"),
        ({"E_star": -1.0}, "E_star"),
        ({"E_star": 0.0}, "E_star"),
        ({"load": 0.0}, "load"),
        ({"load": -5.0}, "load"),
        ({"load": np.nan}, "load"),
        ({"gap": np.r_[V[:-1], np.nan]}, "NaN"),
        ({"gap": V[:-1]}, "shape"),
        ({"gap": np.c_[V, V]}, "shape"),
        ({"approach": 1e-3}, "exactly one"),
        ({"load": None}, "exactly one"),
        ({"load": None, "approach": "deep"}, "approach: must be a number"),
        ({"load": None, "approach": np.inf}, "approach: must be finite"),
        ({"gap": V * (1 + 1j)}, "gap: has complex entries"),
        ({"influence": "boussinesq"}, "influence"),
        ({"operator": "sparse"}, "operator"),
    ],
)
def test_bad_input_raises_problem_error(kwargs, match):
    args = {"x": X, "gap": V, "E_star": 1e9, "load": 1e3}
    args.update(kwargs)
    extra = {k: args.pop(k) for k in ("approach", "influence", "operator") if k in args}
    with pytest.raises(ProblemError, match=match):
        line_contact(args["x"], args["gap"], args["E_star"], args["load"], **extra)


@pytest.mark.parametrize(
    ("W", "match"),
    [
        (np.ones(3), "W: must be a square"),
        (np.full((3, 3), np.nan), "W: contains NaN"),
        (2.0, "W: must be a square"),
    ],
)
def test_influence_contact_names_w_for_a_bad_matrix(W, match):
    with pytest.raises(ProblemError, match=match):
        influence_contact(W, np.zeros(3), 1.0)


@pytest.mark.parametrize("dx", [0.0, -1.0, np.nan, "wide"])
def test_influence_contact_refuses_a_bad_zone_width(dx):
    with pytest.raises(ProblemError, match="dx: must be"):
        influence_contact(np.eye(11) + 0.1, V, 1e3, dx=dx)


@pytest.mark.parametrize(
    "option, match",
    [
        ({"method": "zzz"}, "method: unknown method 'zzz'"),
        ({"tol": 5}, r"tol: must be a number in \(0, 1\)"),
        ({"tol": "x"}, r"tol: must be a number in \(0, 1\)"),
        ({"max_iter": -3}, "max_iter: must be a non-negative integer"),
        ({"max_iter": True}, "max_iter: must be a non-negative integer"),
        ({"policy": "zz"}, "policy: unknown policy 'zz'"),
        ({"init": "garbage"}, "init: give a boolean mask over the 11 zones"),
    ],
)
def test_solver_options_are_checked_when_no_zone_can_close(option, match):
    # the approach closes no zone: nothing is solved, the options are still checked
    with pytest.raises((ProblemError, ParameterError), match=match):
        line_contact(X, V, 1e11, approach=-1e-6, **option)
    with pytest.raises((ProblemError, ParameterError), match=match):
        influence_contact(np.eye(11) + 0.1, V, approach=-1.0, **option)


@pytest.mark.parametrize(
    "control, match",
    [
        ({"load": 1e-300}, "load: 1e-300 is out of the range this scene can represent"),
        ({"load": 1e300}, "load: 1e[+]300 is out of the range this scene can represent"),
        ({"approach": 1e300}, "approach: 1e[+]300 is out of the range this scene can represent"),
    ],
)
def test_a_load_or_approach_out_of_the_float_range_is_named(control, match):
    with pytest.raises(ParameterError, match=match):
        line_contact(X, V, 1e11, **control)


def test_a_datum_inside_a_zone_is_blamed_on_ref_radius():
    with pytest.raises(ProblemError, match="ref_radius: 1e-09 m is too small for zones"):
        line_contact(X, V, 1e11, 1e3, ref_radius=1e-9)


def test_a_modulus_whose_compliance_overflows_is_named():
    with pytest.raises(ProblemError, match="E_star: 1e-310 Pa is so small"):
        line_contact(X, V, 1e-310, 1e3)


@pytest.mark.parametrize("influence", [["strip"], 1, None])
def test_influence_must_be_a_name(influence):
    with pytest.raises(ProblemError, match="influence: unknown"):
        line_contact(X, V, 1e11, 1e3, influence=influence)


def test_a_boolean_is_not_a_modulus_or_load():
    with pytest.raises(ProblemError, match="E_star: must be a positive number, got the boolean"):
        line_contact(X, V, True, 1e3)
    with pytest.raises(ProblemError, match="load: must be a positive number, got the boolean"):
        line_contact(X, V, 1e11, True)


def test_stored_energy_moves_with_the_datum_by_c_f_squared_over_two():
    x = np.linspace(-1e-3, 1e-3, 401)
    gap = x**2 / (2 * R)
    runs = {ref: line_contact(x, gap, E_STAR, P, ref_radius=ref) for ref in (0.01, 1.0, 100.0)}
    for r in runs.values():
        # f'u / 2 = (F D - f'v) / 2: measured on the datum, like D
        assert r.stored_energy == pytest.approx(0.5 * (P * r.approach - r.force @ gap), rel=1e-9)
    for a, b in ((0.01, 1.0), (1.0, 100.0)):
        c = 2.0 / (np.pi * E_STAR) * np.log(b / a)  # added to every entry of W
        shift = runs[b].stored_energy - runs[a].stored_energy
        assert shift == pytest.approx(c * P**2 / 2, rel=1e-9)
        np.testing.assert_allclose(runs[b].force, runs[a].force, rtol=0, atol=1e-9 * P)


def test_energy_fell_is_not_applicable_to_lemke_pivots():
    from binlin.contact.paper import paper_scene

    x, v, E = paper_scene()
    lemke = line_contact(x, v, E, 150e3, method="lemke")
    assert lemke.success and lemke.energy_history.size > 2
    assert not np.all(np.diff(lemke.energy_history) < 0)  # Lemke's F x D need not fall
    assert lemke.energy_fell is None
    assert (
        "energy fell every iteration: n/a (not the paper's reversal iterations)" in lemke.summary()
    )
    # the paper's reversals, block or single: U falls at every step (section 5)
    for policy in ("block", "single"):
        r = line_contact(x, v, E, 150e3, method="factor", policy=policy)
        assert r.success and r.energy_fell is True
    approach = line_contact(x, v, E, approach=lemke.approach)
    assert approach.energy_fell is None
    assert "n/a (approach control)" in approach.summary()


def test_numbers_given_as_strings_are_read_and_kept_as_floats():
    x = np.linspace(-1e-3, 1e-3, 41)
    r = line_contact(x, x**2 / (2 * R), "1e11", "1e5")
    ref = line_contact(x, x**2 / (2 * R), 1e11, 1e5)
    assert r.load == 1e5 and isinstance(r.load, float)
    np.testing.assert_array_equal(r.force, ref.force)


def _unverified_fields_are_nan(r, prescribed_approach=None):
    """The physical fields of a result that is not verified report no state."""
    assert not r.success and not r.solution.success
    for name in ("force", "pressure", "gap", "displacement"):
        assert np.isnan(getattr(r, name)).all(), name
    for name in ("total_force", "contact_width", "stored_energy", "peak_pressure"):
        assert np.isnan(getattr(r, name)), name
    if prescribed_approach is None:
        assert np.isnan(r.approach)
    else:
        assert r.approach == prescribed_approach  # the input, not an answer
    assert not r.in_contact.any() and r.contact_regions == [] and not r.reaches_grid_edge
    assert np.isfinite(r.solution.z).all()  # the last iterate, kept for inspection
    text = r.summary()
    assert text.startswith("NOT verified (max_iterations); no contact state reported")
    assert "energy fell" not in text and "zones in contact" not in text


@pytest.mark.parametrize("control", ["load", "approach"])
@pytest.mark.parametrize("max_iter", [0, 1])
def test_an_unverified_result_reports_no_state(control, max_iter):
    _, x, v = _cylinder(10.3)
    ref = line_contact(x, v, E_STAR, P)
    given = {"load": P} if control == "load" else {"approach": ref.approach}
    # from a start far from the answer, so that max_iter stops the pivoting
    start = np.zeros(x.size, bool)
    start[x.size // 2] = True
    r = line_contact(x, v, E_STAR, **given, max_iter=max_iter, init=start)
    _unverified_fields_are_nan(r, None if control == "load" else ref.approach)
    # a warm start from it continues from its last iterate, to the answer
    again = line_contact(x, v, E_STAR, **given, init=r)
    assert again.success
    np.testing.assert_allclose(again.force, ref.force, rtol=0, atol=1e-9 * ref.force.max())


def test_an_unverified_influence_scene_reports_no_state():
    _, x, v = _cylinder(10.3)
    dx = x[1] - x[0]
    r = influence_contact(
        ToeplitzOperator(strip_kernel(x.size, dx, E_STAR)), v, P, dx=dx, max_iter=0
    )
    _unverified_fields_are_nan(r)


@pytest.mark.parametrize(
    ("load", "shift", "edge"),
    [
        (1e5, 0.0, False),  # a Hertz band well inside the grid
        (1e7, 0.0, True),  # every zone: the half-width is twice the grid's half-span
        (1e5, 0.45e-3, True),  # a cylinder whose band crosses the first zone
    ],
)
def test_a_contact_that_reaches_the_edge_of_the_grid_is_flagged(load, shift, edge):
    x = np.linspace(-0.5e-3, 0.5e-3, 201)
    v = (x + shift) ** 2 / (2 * R)
    r = line_contact(x, v, 1.15e11, load)
    assert r.success and r.half_space
    assert r.reaches_grid_edge is edge
    if shift:  # only the first zone's end
        assert r.in_contact[0] and not r.in_contact[-1]
    else:
        assert r.in_contact.all() == edge
    assert ("the grid may be too small for the load" in r.summary()) is edge
    # the same W through influence_contact may be the whole body (a roll
    # barrel): the edge is flagged, no truncation is suggested
    dx = x[1] - x[0]
    w = influence_contact(ToeplitzOperator(strip_kernel(x.size, dx, 1.15e11)), v, load, dx=dx)
    assert w.success and not w.half_space and w.reaches_grid_edge is edge
    assert "grid may be too small" not in w.summary()
