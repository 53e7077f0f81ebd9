r"""The one-factorisation limit (issue 7): binlin's default against the oracle.

For a problem whose final active set ``A`` is known, no direct method beats
one factorisation of the active block plus one evaluation of ``w`` on the
other zones. That *oracle* is timed here in the same run as the solver:

* SPD problems: ``M(A, A) = U'U`` (LAPACK ``dpotrf``), one solve
  (``dpotrs``), ``w = M z + q`` by the operator's product;
* the bordered contact form (eq. 9, an equality row): the same Cholesky of
  ``W(A, A)`` with the border eliminated (one solve with two right-hand
  sides ``[-v_A, 1]``, then the scalar approach ``D``), which is the cheapest
  exact factorisation of the indefinite bordered block.

The oracle extracts the block from the operator (``op.block``) as binlin
does, and uses the same product ``op.matvec``; it is given the answer's
active set for free. binlin's time is the whole ``binlin.solve(problem)``
call (``method="auto"``: first estimate, iterations, final re-solve with
refinement, certificate) on a freshly built operator, so nothing cached on
the operator helps it (the problem is built before the clock starts, as the
oracle's is: its construction checks that every entry of ``M`` is finite,
one pass over a dense ``M``, which is not part of either solve). Both times
are the minimum over ``repeats`` rounds in which the two calls alternate,
and more rounds while they took less than ``PAIR_BUDGET_S`` in all (the
machine is shared: a busy spell then falls on both sides of the ratio, and
the cases of a few milliseconds get up to ``PAIR_MAX_ROUNDS``), with
``OPENBLAS_NUM_THREADS=1`` unless set.

Families (every case's solution is verified, and compared with the planted
one where there is one):

* ``contact``: :func:`binlin.testing.bordered_contact` (exponential
  influence, planted contact band), dense ``W`` in a ``BorderedOperator``;
* ``line``: a Hertz-like line contact with Johnson's strip influence (eq. 49,
  :func:`binlin.contact.strip_kernel`) held by the lazy
  :class:`binlin.contact.ToeplitzOperator`, parabolic gap, load chosen from
  the Hertz formula for the contact fraction;
* ``spd``: :func:`binlin.testing.planted` on the exponential covariance of
  random points in the unit square (symmetric positive definite, dense,
  scattered active set);
* ``pnonsym`` (not in the targets; ``--families pnonsym``): the same
  covariance plus a skew-symmetric part, a non-symmetric P-matrix, for
  which the default kernel keeps an LU factor and the oracle is one LU of
  the final active block.

The median and worst ratios are over the target families (issue 7: contact
problems and symmetric positive definite ones) when any of them ran.

Peers: the section 2 method (``method="resolve"``, ``n <= resolve_max``) and
the QP peers of :data:`QP_PEERS` that are installed, each at its accurate
setting, once per case (``n <= qp_max``, symmetric ``M`` only: the QP needs
it), in a worker process killed after ``QP_BUDGET_S`` seconds; the row
gives each peer's time, error against binlin's verified ``z`` and status,
and the fastest peer whose error is at most ``PEER_ACCURACY`` (the
validation's 1e-9), against the oracle and against binlin. Larger sizes are
skipped because they would take minutes to hours each on this machine
(their cost grows as ``n^3`` per iteration).

The load sweep: 100 load steps of the line contact at ``n = 1000`` with one
:class:`binlin.engine.sequence.Sweep` (warm start and the factorisation kept
between steps), per step against the oracle of that step.

The first estimate: the default start (:func:`binlin.engine.initial.default_state`)
timed alone, against the oracle; on the contact form with a dense ``W`` it
is the paper's rule, which reads all of ``W``.

Where the time goes: one solve per case under :mod:`cProfile`, its time
split into factorisation, triangular solves, products with ``M``, block
extraction and the rest (Python and small arrays).

Run: ``python -m validation.bench_oracle`` (``--quick`` for a smoke run).
Writes ``validation/out/bench_oracle/{bench_oracle.json, bench_oracle.md,
ratio_vs_n.png}``.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import statistics
import time
import tracemalloc
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.linalg import lapack  # noqa: E402
from scipy.spatial.distance import cdist  # noqa: E402

import binlin  # noqa: E402
from binlin import testing  # noqa: E402
from binlin.engine.initial import default_state  # noqa: E402
from binlin.engine.kernel import ACTIVE  # noqa: E402
from binlin.engine.sequence import Sweep  # noqa: E402
from binlin.operators import BorderedOperator, DenseOperator  # noqa: E402

from .arguments import count, description, fraction, positive_int, writable_folder  # noqa: E402

OUT = Path(__file__).parent / "out" / "bench_oracle"
TARGET_MEDIAN, TARGET_WORST, TARGET_SWEEP = 2.5, 5.0, 1.5


# -- problems -------------------------------------------------------------------
def contact_case(n: int, fraction: float, seed: int) -> tuple[Any, Any]:
    """Bordered contact of :mod:`binlin.testing` and a builder of a fresh
    problem on the same data (a new operator: nothing cached)."""
    pl = testing.bordered_contact_planted(n, np.random.default_rng(seed), fraction=fraction)
    W = pl.problem.operator.A.M
    q, free = pl.problem.q, pl.problem.free

    def build() -> binlin.LCP:
        # symmetry detected when built (every entry read, before the clock):
        # a declared one is checked row block by row block by the first
        # products that read them, inside the timed solve (DenseOperator)
        return binlin.LCP(
            BorderedOperator(DenseOperator(W, symmetric=None), np.ones((n, 1))), q, free=free
        )

    return build, pl.z


def line_case(n: int, fraction: float, seed: int) -> tuple[Any, Any]:
    """Hertz-like line contact, lazy Toeplitz ``W`` (dimensionless: ``E* =
    R = 1`` on ``[-1, 1]``, contact half-width ``a = fraction``)."""
    from binlin.contact import ToeplitzOperator, strip_kernel

    x = np.linspace(-1.0, 1.0, n)
    c = strip_kernel(n, x[1] - x[0], 1.0)
    F = np.pi * fraction**2 / 4.0  # Hertz: a^2 = 4 F R / (pi E*)
    q = np.concatenate([x**2 / 2.0, [-F]])

    def build() -> binlin.LCP:
        return binlin.LCP(BorderedOperator(ToeplitzOperator(c), np.ones((n, 1))), q, free=[n])

    return build, None


def spd_case(n: int, fraction: float, seed: int) -> tuple[Any, Any]:
    """Planted solution on the exponential covariance of random points."""
    rng = np.random.default_rng(seed)
    pts = rng.random((n, 2))
    M = np.exp(-cdist(pts, pts) / 0.05)
    pl = testing.planted(DenseOperator(M, symmetric=True), rng, fraction=fraction, name="spd")
    q = pl.problem.q

    def build() -> binlin.LCP:
        return binlin.LCP(DenseOperator(M, symmetric=None), q)  # detected, as above

    return build, pl.z


#: size of the skew-symmetric part of the ``pnonsym`` family, against the
#: covariance's unit diagonal (rows of the skew part have about this norm)
NONSYM_SKEW = 0.2


def pnonsym_case(n: int, fraction: float, seed: int) -> tuple[Any, Any]:
    """Planted solution on a non-symmetric P-matrix: the covariance of
    :func:`spd_case` plus a skew-symmetric part (the symmetric part stays
    positive definite, so every principal minor is positive). The default
    kernel then keeps an LU factor; not one of issue 7's target families."""
    rng = np.random.default_rng(seed)
    pts = rng.random((n, 2))
    R = rng.standard_normal((n, n))
    M = np.exp(-cdist(pts, pts) / 0.05) + NONSYM_SKEW * (R - R.T) / np.sqrt(n)
    pl = testing.planted(DenseOperator(M, symmetric=False), rng, fraction=fraction, name="pnonsym")
    q = pl.problem.q

    def build() -> binlin.LCP:
        return binlin.LCP(DenseOperator(M, symmetric=False), q)

    return build, pl.z


FAMILIES = {"contact": contact_case, "line": line_case, "spd": spd_case, "pnonsym": pnonsym_case}
#: the families of issue 7's targets (contact problems and symmetric positive
#: definite ones); the others are reported beside them
TARGET_FAMILIES = ("contact", "line", "spd")


# -- the oracle -------------------------------------------------------------------
def _lu_solution(problem: binlin.LCP, A: np.ndarray) -> np.ndarray:
    """``z`` from one LU of the block ``M(A, A)`` (``A`` with its equality rows)."""
    op, q = problem.operator, problem.q
    lu, piv, info = lapack.dgetrf(op.block(A, A), overwrite_a=True)
    if info != 0:
        raise RuntimeError("oracle: the final active block is singular")
    z = np.zeros(problem.n)
    z[A] = lapack.dgetrs(lu, piv, -q[A])[0]
    return z


def _cholesky_solution(problem: binlin.LCP, A: np.ndarray) -> np.ndarray:
    """``z`` from one Cholesky of ``M(A, A)`` (``A`` without the equality
    rows, whose border is eliminated with the same factor)."""
    op, q = problem.operator, problem.q
    F = np.flatnonzero(problem.free)
    U, info = lapack.dpotrf(op.block(A, A).T, lower=False, clean=False, overwrite_a=True)
    if info != 0:
        raise RuntimeError("oracle: the final active block is not positive definite")
    z = np.zeros(problem.n)
    if F.size:
        rhs = np.column_stack([-q[A], op.block(A, F)])
        X, _ = lapack.dpotrs(U, rhs, lower=False)
        # equality rows: M(F, A) (X0 - X1 zF) + M(F, F) zF = -q(F)
        MFA = op.block(F, A)
        S = op.block(F, F) - MFA @ X[:, 1:]
        zF = np.linalg.solve(S, -q[F] - MFA @ X[:, 0])
        z[A] = X[:, 0] - X[:, 1:] @ zF
        z[F] = zF
    else:
        X, _ = lapack.dpotrs(U, -q[A], lower=False)
        z[A] = X
    return z


def oracle(problem: binlin.LCP, active: np.ndarray) -> tuple[float, np.ndarray]:
    """One Cholesky of the final active block (border eliminated), one
    solve, one product for ``w``; for a non-symmetric ``M``, one LU of the
    active block with its equality rows. Returns ``(seconds, z)``."""
    t0 = time.perf_counter()
    if problem.symmetric:
        A = np.flatnonzero(active & ~problem.free)
        z = _cholesky_solution(problem, A)
    else:
        A = np.flatnonzero(active | problem.free)
        z = _lu_solution(problem, A)
    w = problem.operator.matvec(z) + problem.q
    seconds = time.perf_counter() - t0
    assert np.abs(w[A]).max(initial=0.0) < 1e-6 * max(1.0, np.abs(problem.q).max())
    return seconds, z


# -- measurement helpers ------------------------------------------------------------
def _timed(fn, repeats: int, setup=None) -> tuple[float, float, Any]:
    """Minimum CPU time of this process over ``repeats`` calls (with one
    BLAS thread: the work done, whatever other processes do on the shared
    machine), the minimum wall time, and the last result. With ``setup``,
    each call is ``fn(setup())`` and only ``fn`` is timed (a fresh problem
    for every call, its construction not counted)."""
    cpu, wall, out = np.inf, np.inf, None
    for _ in range(repeats):
        args = () if setup is None else (setup(),)
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn(*args)
        cpu, wall = min(cpu, time.process_time() - c0), min(wall, time.perf_counter() - w0)
    return cpu, wall, out


#: extra rounds of a pair of timings, while both together took less than this
PAIR_BUDGET_S, PAIR_MAX_ROUNDS = 1.0, 15


def _timed_pair(
    fa, fb, repeats: int, setup_a=None
) -> tuple[tuple[float, float, Any], tuple[float, float, Any]]:
    """:func:`_timed` of ``fa`` (with ``setup_a``) and of ``fb``, their calls alternated, so a
    busy spell of the shared machine falls on both rather than on one side
    of the ratio; at least ``repeats`` rounds, and more while the rounds so
    far took less than ``PAIR_BUDGET_S`` (up to ``PAIR_MAX_ROUNDS``): the
    cases of a few milliseconds, whose minimum is the noisiest, get the most."""
    best = [[np.inf, np.inf, None], [np.inf, np.inf, None]]
    spent, rounds = 0.0, 0
    while rounds < repeats or (spent < PAIR_BUDGET_S and rounds < PAIR_MAX_ROUNDS):
        for side, (fn, setup) in enumerate(((fa, setup_a), (fb, None))):
            cpu, wall, out = _timed(fn, 1, setup)
            spent += wall
            best[side] = [min(best[side][0], cpu), min(best[side][1], wall), out]
        rounds += 1
    return tuple(best[0]), tuple(best[1])  # type: ignore[return-value]


def _min_time(fn, repeats: int, setup=None) -> tuple[float, Any]:
    cpu, _, out = _timed(fn, repeats, setup)
    return cpu, out


def _peak_mb(fn) -> float:
    tracemalloc.start()
    try:
        fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak / 2**20


CATEGORIES = (
    # binlin.engine.blas: potrf and syrk (the Schur complement of an append)
    # build the factor, trsm and trsv solve with it (the appends' X included);
    # the LAPACK calls of scipy.linalg.lapack are not profiled apart from
    # their callers: binlin.engine.linalg.Factor's (a small block's fresh
    # factor, binlin.engine.fresh, and the paper's kernels) by "file:function"
    ("factorisation", ("potrf", "syrk", "linalg.py:__init__")),
    ("triangular solves", ("trsm", "trsv", "_S_solve", "linalg.py:solve")),
    ("products M z", ("matvec", "_matvec", "_row_slabs", "_convolver", "__call__")),
    ("block extraction", ("_block", "block", "columns", "<method 'take'")),
    # a growing factor moved to a larger buffer (fresh pages and a copy)
    ("factor storage", ("_resized",)),
)
OTHER = "other (Python, small arrays, copies inside engine functions)"


def where_time_goes(build) -> tuple[dict[str, float], float]:
    """Share of one solve's time by category (from cProfile's own times),
    and the peak of traced (numpy) memory in MB during that solve."""
    problem = build()
    prof = cProfile.Profile()
    tracemalloc.start()
    prof.enable()
    binlin.solve(problem)
    prof.disable()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    shares = {name: 0.0 for name, _ in CATEGORIES}
    shares[OTHER] = 0.0
    total, scales = 0.0, 0.0
    for (path, _, func), (_, _, tottime, cumtime, _) in stats.items():
        if func in ("row_scales", "abs_matvec") and path.endswith(("scale.py", "operators.py")):
            scales += cumtime  # the driver's componentwise tolerance scales, whatever they call
        total += tottime
        where = f"{Path(path).name}:{func}"
        for name, keys in CATEGORIES:
            if any(func == k or func.startswith(k) or where == k for k in keys):
                shares[name] += tottime
                break
        else:
            shares[OTHER] += tottime
    shares["tolerance scales (binlin.scale, cumulative)"] = scales
    return ({k: v / total for k, v in shares.items()} if total else shares), peak / 2**20


#: the QP peers (label, :func:`binlin.qp.solve_qp` solver, settings), each
#: at the setting that reaches the validation's accuracy where it can
QP_PEERS: tuple[tuple[str, str, tuple[tuple[str, Any], ...]], ...] = (
    (
        "OSQP eps=1e-9",
        "osqp",
        (("eps_abs", 1e-9), ("eps_rel", 1e-9), ("max_iter", 200_000), ("polishing", False)),
    ),
    ("DAQP", "qpsolvers-daqp", ()),
    (
        "Clarabel tol=1e-10",
        "qpsolvers-clarabel",
        (("tol_gap_abs", 1e-10), ("tol_gap_rel", 1e-10), ("tol_feas", 1e-10)),
    ),
    ("ProxQP", "qpsolvers-proxqp", ()),
    ("quadprog", "qpsolvers-quadprog", ()),
)
#: a peer counts for the fastest-peer ratio if its error against binlin's
#: verified answer is at most this (the validation's threshold)
PEER_ACCURACY = 1e-9
#: a peer's run is stopped after this many seconds (a stalled solver must
#: not stop the benchmark)
QP_BUDGET_S = 120.0
#: (worker process id, peer) pairs already run once: a worker killed after
#: a stalled peer is replaced by a cold one
_WARM: set[tuple[int, str]] = set()


def qp_peers(problem: binlin.LCP, z_ref: np.ndarray, scale: float) -> list[dict[str, Any]]:
    """Every installed peer of :data:`QP_PEERS` on ``problem`` once: its
    time, error against ``z_ref`` (max norm, relative to ``scale``), own
    claim and status, or why it did not run."""
    from binlin.qp import qp_solvers, to_qp

    from .speed_error import Config
    from .worker import Worker, timed_within

    form = to_qp(problem, check_convex=False)
    have = set(qp_solvers())
    out: list[dict[str, Any]] = []
    for label, solver, settings in QP_PEERS:
        if solver not in have:
            continue
        rec: dict[str, Any] = {"peer": label}
        cfg = Config(label, "qp", solver, settings)
        try:
            if (getattr(Worker.proc, "pid", None), label) not in _WARM:
                # imports and first-call set-up in this worker, untimed
                tiny = binlin.LCP(np.array([[2.0, 1.0], [1.0, 2.0]]), np.array([-1.0, 1.0]))
                timed_within(cfg, tiny, to_qp(tiny), QP_BUDGET_S)
                _WARM.add((Worker.proc.pid, label))
            t, z, ok, status = timed_within(cfg, problem, form, QP_BUDGET_S)
        except Exception as exc:  # a peer's failure is a result, shown in the report
            rec["status"] = f"{type(exc).__name__}: {exc}"
        else:
            err = float(np.abs(z - z_ref).max() / scale) if np.all(np.isfinite(z)) else np.inf
            rec.update(seconds=t, err=err, claimed=bool(ok), status=status)
        out.append(rec)
    return out


# -- one case -------------------------------------------------------------------
def run_case(
    family: str, n: int, fraction: float, repeats: int, resolve_max: int, qp_max: int, seed: int
) -> dict:
    build, z_planted = FAMILIES[family](n, fraction, seed)
    sol = binlin.solve(build())  # the answer's active set, which the oracle is given
    if not sol.success:
        raise RuntimeError(f"{family} n={n} fraction={fraction}: binlin failed: {sol.status}")
    problem = build()
    active = sol.state == ACTIVE
    (t_bin, wall_bin, sol), (t_orc, wall_orc, z_orc) = _timed_pair(
        binlin.solve, lambda: oracle(problem, active), repeats, setup_a=build
    )
    z_orc = z_orc[1]
    scale = max(1.0, float(np.abs(sol.z).max()))
    row: dict[str, Any] = {
        "family": family,
        "n": n,
        "fraction": fraction,
        "active": int((active & ~problem.free).sum()),
        "iterations": sol.iterations,
        "binlin_s": t_bin,
        "oracle_s": t_orc,
        "ratio": t_bin / t_orc,
        "binlin_wall_s": wall_bin,
        "oracle_wall_s": wall_orc,
        "ratio_wall": wall_bin / wall_orc,
        "err_vs_oracle": float(np.abs(sol.z - z_orc).max() / scale),
        "err_vs_planted": None
        if z_planted is None
        else float(np.abs(sol.z - z_planted).max() / scale),
        "certificate_rel": float(
            max(sol.certificate.rel_complementarity, sol.certificate.rel_equality)
        ),
    }
    # the default first estimate alone (the paper's rule on the contact form
    # reads all of a dense W): a floor under the ratio that no iteration moves
    t_start, _ = _min_time(default_state, repeats, setup=build)
    row["start_s"], row["start_over_oracle"] = t_start, t_start / t_orc
    row["time_split"], row["peak_mb_binlin"] = where_time_goes(build)
    row["peak_mb_oracle"] = _peak_mb(lambda: oracle(problem, active))
    if n <= resolve_max:
        t_res, s_res = _min_time(lambda p: binlin.solve(p, method="resolve"), 1, setup=build)
        row["resolve_s"], row["resolve_over_binlin"] = t_res, t_res / t_bin
        row["resolve_over_oracle"] = t_res / t_orc
        row["resolve_same_active"] = bool(np.array_equal(s_res.active, sol.active))
    if n <= qp_max and problem.symmetric:  # a QP only for a symmetric M
        try:
            row["qp_peers"] = peers = qp_peers(build(), sol.z, scale)
        except binlin.BinlinError as exc:  # missing package: say so
            row["qp_peers_status"] = f"not run: {exc}"
        else:
            accurate = [p for p in peers if p.get("err", np.inf) <= PEER_ACCURACY]
            if accurate:
                best = min(accurate, key=lambda p: p["seconds"])
                row["fastest_qp"], row["fastest_qp_s"] = best["peer"], best["seconds"]
                row["fastest_qp_over_oracle"] = best["seconds"] / t_orc
                row["fastest_qp_over_binlin"] = best["seconds"] / t_bin
    return row


# -- the sweep ----------------------------------------------------------------------
def run_sweep(n: int, steps: int, family: str = "line") -> dict:
    build, _ = FAMILIES[family](n, 0.05, 0)
    p0 = build()
    qv = p0.q[:n]
    loads = np.pi * np.linspace(0.05, 0.9, steps) ** 2 / 4.0
    sweep = Sweep(p0)
    t_steps, t_orc, t_cold, its = [], [], [], []
    for F in loads:
        q = np.concatenate([qv, [-F]])
        t0 = time.process_time()
        s = sweep.solve(q)
        t_steps.append(time.process_time() - t0)
        if not s.success:
            raise RuntimeError(f"sweep step F={F}: {s.status}")
        its.append(s.iterations)
        p = p0.with_q(q)
        t_orc.append(_min_time(lambda p=p, s=s: oracle(p, s.state == ACTIVE), 3)[0])
        t_cold.append(_min_time(lambda p=p: binlin.solve(p), 1)[0])
    ratios = np.array(t_steps) / np.array(t_orc)
    return {
        "family": family,
        "n": n,
        "steps": steps,
        "total_s": float(sum(t_steps)),
        "oracle_total_s": float(sum(t_orc)),
        "cold_total_s": float(sum(t_cold)),
        "ratio_total": float(sum(t_steps) / sum(t_orc)),
        "ratio_median_step": float(np.median(ratios)),
        "ratio_worst_step": float(ratios.max()),
        "cold_ratio_total": float(sum(t_cold) / sum(t_orc)),
        "iterations_mean": float(np.mean(its)),
        **sweep.kernel.factor_counts,
    }


# -- reports --------------------------------------------------------------------------
def summary(rows: list[dict]) -> dict:
    """Median and worst over the target families (over every row when none
    of them ran), and per family."""
    target = [r for r in rows if r["family"] in TARGET_FAMILIES] or rows
    ratios = [r["ratio"] for r in target]
    worst = max(target, key=lambda r: r["ratio"])
    return {
        "cases": len(target),
        "families": sorted({r["family"] for r in target}),
        "median_ratio": statistics.median(ratios),
        "worst_ratio": worst["ratio"],
        "worst_case": f"{worst['family']} n={worst['n']} fraction={worst['fraction']}",
        "cases_over_worst_target": sum(r > TARGET_WORST for r in ratios),
        "by_family": {
            fam: {
                "median_ratio": statistics.median([r["ratio"] for r in rows if r["family"] == fam]),
                "worst_ratio": max(r["ratio"] for r in rows if r["family"] == fam),
            }
            for fam in sorted({r["family"] for r in rows})
        },
    }


def _qp_cell(row: dict) -> str:
    """The fastest accurate QP peer against the oracle, with its name."""
    if "fastest_qp" in row:
        return f"{row['fastest_qp_over_oracle']:.0f} ({row['fastest_qp']})"
    return "none accurate" if row.get("qp_peers") else "-"


def _fmt(x: Any, spec: str = ".3g") -> str:
    return "-" if x is None else (format(x, spec) if isinstance(x, float) else str(x))


def markdown(report: dict) -> str:
    s, rows = report["summary"], report["cases"]
    out = [
        "# binlin default vs the one-factorisation oracle (issue 7)",
        "",
        f"Machine: {report['machine']}; load average at the start {report['load']}. "
        f"Times: CPU time of the process (minimum of {report['repeats']} rounds, binlin and "
        f"oracle alternated, and more rounds up to {PAIR_MAX_ROUNDS} while a case took less "
        f"than {PAIR_BUDGET_S} s; wall-clock ratios "
        "are in the JSON, inflated by the other processes on the machine), "
        f"OPENBLAS_NUM_THREADS={report['threads']}. binlin = the whole `binlin.solve(problem)` "
        "on a freshly built operator (built before the clock starts, as the oracle's). "
        "oracle = Cholesky of the final active block (border eliminated) "
        "+ one solve + one product for w (for a non-symmetric M: LU of the active block).",
        "",
        f"Over the families {', '.join(s['families'])}: "
        f"**Median ratio binlin/oracle: {s['median_ratio']:.2f}** (target <= {TARGET_MEDIAN}); "
        f"**worst: {s['worst_ratio']:.2f}** ({s['worst_case']}; target <= {TARGET_WORST}); "
        f"cases above {TARGET_WORST}: {s['cases_over_worst_target']} of {s['cases']}.",
        "",
        "| family | median | worst |",
        "|---|---|---|",
        *[
            f"| {f} | {v['median_ratio']:.2f} | {v['worst_ratio']:.2f} |"
            for f, v in s["by_family"].items()
        ],
        "",
        "| family | n | fraction | active | its | binlin s | oracle s | ratio "
        "| first estimate/oracle | resolve/oracle | fastest QP peer/oracle | "
        "peak MB binlin / oracle | err vs oracle | err vs planted |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['family']} | {r['n']} | {r['fraction']:g} | {r['active']} | {r['iterations']} | "
            f"{r['binlin_s']:.4g} "
            f"| {r['oracle_s']:.4g} | **{r['ratio']:.2f}** | "
            f"{_fmt(r.get('start_over_oracle'), '.2f')} | "
            f"{_fmt(r.get('resolve_over_oracle'), '.0f')} "
            f"| {_qp_cell(r)} | "
            f"{r['peak_mb_binlin']:.0f} / {r['peak_mb_oracle']:.0f} | {r['err_vs_oracle']:.1e} | "
            f"{_fmt(r['err_vs_planted'], '.1e')} |"
        )
    out += ["", "## Where the time goes (share of one profiled solve)", ""]
    cats = list(rows[0]["time_split"]) if rows else []
    out += [
        "| family | n | fraction | " + " | ".join(cats) + " |",
        "|---|---|---|" + "---|" * len(cats),
    ]
    for r in rows:
        out.append(
            f"| {r['family']} | {r['n']} | {r['fraction']:g} | "
            + " | ".join(f"{100 * r['time_split'][c]:.0f} %" for c in cats)
            + " |"
        )
    if report.get("sweep"):
        w = report["sweep"]
        out += [
            "",
            f"## Load sweep: {w['steps']} steps, {w['family']} contact, n = {w['n']}",
            "",
            f"One `Sweep` (warm start + factorisation kept): "
            f"**{w['ratio_total']:.2f} oracle per step** "
            f"over the sweep (target <= {TARGET_SWEEP}); median step {w['ratio_median_step']:.2f}, "
            f"worst step {w['ratio_worst_step']:.2f}; "
            f"cold solves would cost {w['cold_ratio_total']:.2f}. "
            f"Mean iterations {w['iterations_mean']:.2f}; "
            f"fresh factorisations of small blocks {w['fresh']}, "
            f"refactorisations {w['refactorizations']}, "
            f"block appends {w['appends']}, capacitance updates {w['updates']}.",
        ]
    out += ["", "Skipped: " + report["skipped"], ""]
    return "\n".join(out)


def plot(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    markers = {"contact": "o", "line": "s", "spd": "^"}
    for fam in sorted({r["family"] for r in report["cases"]}):
        for frac in sorted({r["fraction"] for r in report["cases"]}):
            pts = sorted(
                (r["n"], r["ratio"])
                for r in report["cases"]
                if r["family"] == fam and r["fraction"] == frac
            )
            if pts:
                ax.plot(
                    *zip(*pts, strict=True),
                    marker=markers.get(fam, "x"),
                    label=f"{fam} {frac:g}",
                    alpha=0.8,
                )
    ax.axhline(TARGET_MEDIAN, color="k", ls="--", lw=1, label="median target")
    ax.axhline(TARGET_WORST, color="r", ls=":", lw=1, label="worst target")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("n (zones)")
    ax.set_ylabel("binlin time / oracle time")
    ax.legend(fontsize=7, ncol=3)
    ax.set_title("binlin default vs one factorisation of the final active block")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


#: what :func:`merge` and :func:`markdown` read of a report (``summary`` is
#: recomputed), of each of its cases and of its sweep (absent or null when
#: the run had none)
REPORT_KEYS = ("machine", "threads", "load", "repeats", "cases", "skipped")
CASE_KEYS = (
    "family",
    "n",
    "fraction",
    "active",
    "iterations",
    "binlin_s",
    "oracle_s",
    "ratio",
    "time_split",
    "peak_mb_binlin",
    "peak_mb_oracle",
    "err_vs_oracle",
    "err_vs_planted",
)
SWEEP_KEYS = (
    "family",
    "n",
    "steps",
    "ratio_total",
    "ratio_median_step",
    "ratio_worst_step",
    "cold_ratio_total",
    "iterations_mean",
    "fresh",
    "refactorizations",
    "appends",
    "updates",
)


def _report_fault(report: Any) -> str | None:
    """What keeps ``report`` (a decoded ``bench_oracle.json``) from being
    merged, or ``None``."""
    if not isinstance(report, dict):
        return "is not a JSON object"
    missing = [k for k in REPORT_KEYS if k not in report]
    if missing:
        return f"has no {', '.join(missing)}"
    sweep = report.get("sweep")  # falsy: the run had no sweep
    if sweep and not isinstance(sweep, dict):
        return "has a sweep that is not a JSON object"
    missing = [k for k in SWEEP_KEYS if k not in sweep] if sweep else []
    if missing:
        return f"has a sweep without {', '.join(missing)}"
    cases = report["cases"]
    if not isinstance(cases, list) or not cases:
        return "has no cases (a list of at least one)"
    for i, case in enumerate(cases):
        if not isinstance(case, dict):
            return f"has a case {i} that is not a JSON object"
        missing = [k for k in CASE_KEYS if k not in case]
        if missing:
            return f"has a case {i} without {', '.join(missing)}"
        # the merge's key and sort order
        family, n, share = case["family"], case["n"], case["fraction"]
        if not (isinstance(family, str) and family in FAMILIES):
            return f"has a case {i} of family {family!r}, not one of {', '.join(FAMILIES)}"
        if isinstance(n, bool) or not isinstance(n, int):
            return f"has a case {i} whose n {n!r} is not an integer"
        if isinstance(share, bool) or not isinstance(share, int | float):
            return f"has a case {i} whose fraction {share!r} is not a number"
    return None


def _earlier_run(text: str) -> dict:
    """An argparse type: the report of an earlier run in the folder ``text``,
    read and checked now, so that a folder without one, or with a damaged
    one, is a usage error before anything is written."""
    if not text:  # Path("") is the current folder
        raise argparse.ArgumentTypeError("the folder name is empty")
    folder = Path(text)
    path = folder / "bench_oracle.json"
    if not folder.is_dir():
        raise argparse.ArgumentTypeError(f"{folder} is not a folder")
    if not path.is_file():
        raise argparse.ArgumentTypeError(
            f"{folder} has no {path.name} (not an output folder of this benchmark)"
        )
    try:
        report = json.loads(path.read_text())
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{path} cannot be read ({exc.strerror or exc})") from None
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
        raise argparse.ArgumentTypeError(f"{path} is not valid JSON ({exc})") from None
    fault = _report_fault(report)
    if fault:
        raise argparse.ArgumentTypeError(f"{path} {fault}")
    return report


def merge(parts: list[dict], out: Path) -> int:
    """One report from several runs (for instance the largest size run in a
    second process), given as their reports (:func:`_earlier_run`): a case
    measured in a later run replaces the same case (family, n, fraction) of
    an earlier one; the last sweep is kept."""
    cases = {(r["family"], r["n"], r["fraction"]): r for p in parts for r in p["cases"]}
    rows = sorted(
        cases.values(), key=lambda r: (r["n"], list(FAMILIES).index(r["family"]), r["fraction"])
    )
    report = dict(parts[0])
    report.update(
        cases=rows,
        summary=summary(rows),
        sweep=next((p["sweep"] for p in reversed(parts) if p.get("sweep")), None),
        load=" / ".join(p["load"] for p in parts),
        repeats=" / ".join(str(p["repeats"]) for p in parts),
    )
    (out / "bench_oracle.json").write_text(json.dumps(report, indent=1, default=float))
    (out / "bench_oracle.md").write_text(markdown(report))
    plot(report, out / "ratio_vs_n.png")
    s = report["summary"]
    print(f"median ratio {s['median_ratio']:.2f}, worst {s['worst_ratio']:.2f} ({s['worst_case']})")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m validation.bench_oracle", description=description(__doc__)
    )
    ap.add_argument(
        "--sizes",
        type=positive_int,
        nargs="+",
        default=[1000, 2000, 5000, 10000],
        help="zones n of every family's problems (default: %(default)s)",
    )
    ap.add_argument(
        "--fractions",
        type=fraction,
        nargs="+",
        default=[0.05, 0.3, 0.6, 0.9],
        help="share of the zones in contact in the answer (default: %(default)s)",
    )
    ap.add_argument(
        "--families",
        nargs="+",
        default=list(TARGET_FAMILIES),
        choices=list(FAMILIES),
        help="default: the target families (add pnonsym for the LU path)",
    )
    ap.add_argument(
        "--repeats",
        type=positive_int,
        default=3,
        help="timed rounds of binlin and the oracle, alternated (minimum kept; "
        "more rounds while a case is cheap; default: %(default)s)",
    )
    ap.add_argument(
        "--large", type=positive_int, default=10000, help="from this n on, one timed run per case"
    )
    ap.add_argument(
        "--resolve-max",
        type=count,
        default=2000,
        help="time the section 2 method (method='resolve') up to this n (default: %(default)s)",
    )
    ap.add_argument("--qp-max", type=count, default=1000, help="QP peers up to this n")
    ap.add_argument(
        "--sweep-n",
        type=positive_int,
        default=1000,
        help="zones of the load sweep's line contact (default: %(default)s)",
    )
    ap.add_argument(
        "--sweep-steps",
        type=count,
        default=100,
        help="load steps of the sweep, 0 for none (default: %(default)s)",
    )
    ap.add_argument("--quick", action="store_true", help="small sizes, for a smoke run")
    ap.add_argument(
        "--out",
        type=writable_folder,
        default=str(OUT),
        help="output folder, created at the start (default: %(default)s)",
    )
    ap.add_argument(
        "--merge",
        type=_earlier_run,
        nargs="+",
        metavar="DIR",
        help="merge the reports (bench_oracle.json) of earlier runs in these folders into "
        "--out instead of running; a later folder's case replaces an earlier one's",
    )
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)  # every argument is accepted now
    if args.merge:
        return merge(args.merge, args.out)
    if args.quick:
        args.sizes, args.fractions, args.repeats = [300, 1000], [0.05, 0.6], 2
        args.sweep_n, args.sweep_steps = 300, 20
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    sweep = run_sweep(args.sweep_n, args.sweep_steps) if args.sweep_steps else None
    if sweep:
        print(
            f"sweep: {sweep['ratio_total']:.2f} oracle per step "
            f"(median step {sweep['ratio_median_step']:.2f})"
        )
    rows: list[dict] = []

    def write() -> dict:
        report = {
            "machine": f"{os.cpu_count()} cores (shared), numpy {np.__version__}",
            "threads": os.environ.get("OPENBLAS_NUM_THREADS"),
            "load": load,
            "repeats": f"{args.repeats} (1 from n = {args.large})",
            "summary": summary(rows),
            "cases": rows,
            "sweep": sweep,
            "skipped": (
                f"the section 2 method above n = {args.resolve_max} "
                f"and the QP peers above n = {args.qp_max} "
                "(n^3 work per iteration: minutes to hours per case on this shared machine)."
            ),
        }
        (args.out / "bench_oracle.json").write_text(json.dumps(report, indent=1, default=float))
        (args.out / "bench_oracle.md").write_text(markdown(report))
        return report

    for n in args.sizes:
        for fam in args.families:
            for frac in args.fractions:
                t0 = time.perf_counter()
                reps = args.repeats if n < args.large else 1
                row = run_case(
                    fam, n, frac, reps, args.resolve_max, args.qp_max, seed=n + int(100 * frac)
                )
                rows.append(row)
                write()  # partial results survive an interrupted run
                print(
                    f"{fam:8s} n={n:6d} frac={frac:4.2f} its={row['iterations']:2d} "
                    f"binlin={row['binlin_s']:.4g}s oracle={row['oracle_s']:.4g}s "
                    f"ratio={row['ratio']:.2f} "
                    f"({time.perf_counter() - t0:.0f}s)",
                    flush=True,
                )
    report = write()
    plot(report, args.out / "ratio_vs_n.png")
    s = report["summary"]
    print(f"median ratio {s['median_ratio']:.2f}, worst {s['worst_ratio']:.2f} ({s['worst_case']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
