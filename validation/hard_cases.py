r"""Numerical stability on hard cases: what binlin does, and what the peers do.

Each function builds one family of hard problems at a given size, solves it
with binlin and (where the QP applies) with accurate QP peers, and returns a
report entry (a JSON-serialisable dict) with

* ``title`` and ``description``: what the case is and why it is hard;
* ``rows``: one line per instance (binlin's status, certificate and error,
  the peers' errors), errors measured against the refined reference of
  :mod:`validation.reference` or against a planted solution;
* ``ok``: whether binlin's answers are all correct by the stated criterion
  (the regression tests assert exactly this, never a time);
* ``verdict``: one sentence for the report.

The cases follow issue 4: ill-conditioned influence matrices and badly
mixed units (the paper's section 8 warning) with and without rescaling;
long pivot sequences in the storage matrix (section 4) and what the final
re-solve recovers; degenerate zones, a flat punch with sharp edges, touching
but unloaded points; cycling-prone P-matrices, Murty's and Fathi's
exponential examples, near-singular positive semidefinite systems; problems
with no solution or many solutions.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

import binlin
from binlin import testing
from binlin.engine.factor import solve_active_set
from binlin.engine.initial import default_state
from binlin.engine.kernel import ACTIVE, LOWER
from binlin.engine.storage import StorageKernel
from binlin.operators import BorderedOperator, DenseOperator

from .reference import reference, refine_active_set
from .suite import rel_err

__all__ = [
    "HARD_CASES",
    "run_hard_cases",
    "ill_conditioned",
    "mixed_units",
    "long_pivot_sequences",
    "degenerate_contact",
    "cycling_and_exponential",
    "near_singular_psd",
    "no_or_many_solutions",
    "symmetric_scaling",
]

#: accurate QP peers used on the hard cases (label, solver, settings)
_PEERS = (
    (
        "OSQP 1e-10",
        "osqp",
        {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 50000, "polishing": True},
    ),
    (
        "Clarabel 1e-12",
        "qpsolvers-clarabel",
        {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12},
    ),
    ("DAQP", "qpsolvers-daqp", {}),
)


def _peers(problem: binlin.LCP, z_ref: np.ndarray | None) -> dict[str, Any]:
    """Each peer's status and error (or why it did not run)."""
    try:
        from binlin.qp import qp_solvers, solve_qp, to_qp

        form = to_qp(problem)
    except (ImportError, binlin.ProblemError) as exc:
        return {"qp": f"n/a: {exc}"}
    have = set(qp_solvers())
    out: dict[str, Any] = {}
    for label, solver, settings in _PEERS:
        if solver not in have:
            continue
        try:
            r = solve_qp(form, solver, **settings)
        except Exception as exc:  # a peer's failure is a result
            out[label] = f"{type(exc).__name__}: {exc}"
            continue
        err = rel_err(r.z, z_ref) if z_ref is not None else None
        out[label] = {"status": r.status, "err_z": err, "certificate": r.certificate.max_relative}
    return out


def _binlin(
    problem: binlin.LCP, z_ref: np.ndarray | None, **kw: Any
) -> tuple[dict[str, Any], binlin.Solution]:
    sol = binlin.solve(problem, **kw)
    rec = {
        "status": sol.status.value,
        "success": bool(sol.success),
        "method": sol.method,
        "iterations": int(sol.iterations),
        "certificate": float(sol.certificate.max_relative),
    }
    if z_ref is not None:
        rec["err_z"] = rel_err(sol.z, z_ref)
    return rec, sol


def symmetric_scaling(problem: binlin.LCP) -> tuple[binlin.LCP, np.ndarray]:
    r"""Rescale units: ``M' = S M S``, ``q' = S q``, ``z = S z'``.

    ``S`` is diagonal: ``1/sqrt(M_ii)`` on rows with a positive diagonal
    (forces measured in units that give each zone unit self-compliance)
    and, on equality rows with a zero diagonal, ``1 / max_j |M_ij S_jj|``
    (the multiplier's unit). The solution maps back exactly, bounds scale
    with ``1/S``; this is the rescaling of units that the paper's section 8
    recommends, done outside binlin (binlin has no built-in scaling).
    Returns ``(scaled problem, S)``.
    """
    M = problem.operator.to_dense()
    d = np.diag(M).copy()
    s = np.ones(problem.n)
    pos = d > 0
    s[pos] = 1.0 / np.sqrt(d[pos])
    for i in np.flatnonzero(~pos):
        row = np.abs(M[i] * s)
        row[i] = 0.0
        if row.max() > 0:
            s[i] = 1.0 / row.max()
    Ms = s[:, None] * M * s[None, :]
    scaled = binlin.LCP(
        Ms,
        s * problem.q,
        free=problem.free,
        lower=problem.lower / s,
        upper=problem.upper / s,
        symmetric=bool(problem.symmetric),
        name=problem.name + " (rescaled)",
    )
    return scaled, s


def _contact_lcp(W: np.ndarray, v: np.ndarray, F: float, name: str) -> binlin.LCP:
    n = W.shape[0]
    return binlin.LCP(
        BorderedOperator(DenseOperator(W, symmetric=True), np.ones((n, 1))),
        np.concatenate([v, [-F]]),
        free=[n],
        name=name,
    )


# -- the cases -------------------------------------------------------------------------


def ill_conditioned(n: int = 200, seed: int = 1) -> dict[str, Any]:
    """Influence matrices with ``cond(W)`` from about 2 to 1e12.

    The exponential kernel ``exp(-|x_i - x_j| / L)`` on ``n`` points has a
    condition number growing like ``1.5 L n^2`` (measured); large ``L`` is a nearly rigid,
    long-range influence (the same regime as the fine grids of a
    logarithmic kernel). The solution is planted, and the error is measured
    against the refined reference (the exact answer for the rounded data).
    No solver in double precision can promise better than about
    ``cond(W) eps`` in the forward error. binlin is run at its default
    tolerance (1e-9: the answer is certified to that relative accuracy, and
    its forward error can be up to ``cond(W)`` times larger, when a
    near-degenerate zone takes the other branch) and at ``tol=1e-12``; the
    case is counted correct when both are certified and the ``tol=1e-12``
    error is within ``10 cond(W) eps``.

    For comparison, the paper's own influence function (Johnson's strip,
    eq. 49, from :func:`binlin.contact.strip_kernel`, made dimensionless) on
    grids of ``n`` and ``4 n`` zones, with a datum close to the limit of
    positive definiteness: its condition number grows only like ``n``, so
    fine grids of a surface kernel stay far from 1e12.
    """
    rows = []
    problems = []
    # measured: cond(W) ~ 1.5 L n^2 once L > 1/n, so the lengths aim at 1e4 ... 1e12 whatever n
    for k, L in enumerate((0.01, *(c / (1.5 * n**2) for c in (1e4, 1e6, 1e8, 1e10, 1e12)))):
        rng = np.random.default_rng([seed, k])
        pl = testing.bordered_contact_planted(n, rng, fraction=0.5, length=L)
        problems.append(({"kernel": "exponential", "length": L}, pl.problem, pl.z))
    try:
        from scipy.linalg import toeplitz

        from binlin.contact import strip_kernel

        for m in (n, 4 * n):
            W = toeplitz(strip_kernel(m, 1.0 / m, 1.0, ref_radius=0.2501))
            W /= W[0, 0]
            x = (np.arange(m) + 0.5) / m - 0.5
            problems.append(
                (
                    {"kernel": "Johnson strip", "zones": m},
                    _contact_lcp(W, x**2, 0.5 * m, "strip"),
                    None,
                )
            )
    except ImportError:
        pass
    for label, p, z_planted in problems:
        C = np.flatnonzero(~p.free)
        cond = float(np.linalg.cond(p.operator.block(C, C)))
        ref = reference(p)
        b, sol = _binlin(p, ref.z)
        if z_planted is not None:
            b["err_planted"] = rel_err(sol.z, z_planted)
        tight, _ = _binlin(p, ref.z, tol=1e-12)
        row = {
            **label,
            "cond_W": cond,
            "other_branch": int(np.count_nonzero(sol.state != ref.state)),
            "err_tol_1e-12": tight["err_z"],
            "binlin": b,
            "binlin_tol_1e-12": tight,
            "peers": _peers(p, ref.z),
        }
        rows.append(row)
        # the forward-error bound of a backward-stable solve: a small multiple of cond * eps
        row["error_bound"] = 10.0 * cond * np.finfo(float).eps
    certified = sum(r["binlin"]["success"] for r in rows)
    certified_tight = sum(r["binlin_tol_1e-12"]["success"] for r in rows)
    beyond = sum(r["err_tol_1e-12"] > r["error_bound"] for r in rows)
    ok = certified == certified_tight == len(rows) and not beyond
    worst_row = max(rows, key=lambda r: r["binlin"]["err_z"])
    worst, other = worst_row["binlin"]["err_z"], worst_row["other_branch"]
    worst_tight = max(r["err_tol_1e-12"] for r in rows)
    return {
        "key": "ill_conditioned",
        "title": "Ill-conditioned influence matrices",
        "description": ill_conditioned.__doc__,
        "rows": rows,
        "ok": bool(ok),
        "verdict": f"up to cond(W) = {max(r['cond_W'] for r in rows):.1e}: at the default "
        f"tolerance (1e-9) {_certified(certified, len(rows))}, with a worst forward error of "
        f"{worst:.1e} ("
        + (
            f"{other} zone(s) of that instance on the other branch than the reference's, which "
            "the tolerance allows where a zone is nearly degenerate, and cond(W) amplifies"
            if other
            else "every zone of that instance on the reference's branch"
        )
        + f"); at tol=1e-12 {_certified(certified_tight, len(rows))}, the "
        f"worst error is {worst_tight:.1e}, "
        + (
            "within 10 cond(W) eps in every instance"
            if not beyond
            else f"NOT within 10 cond(W) eps in {beyond} of {len(rows)} instances"
        ),
    }


def _certified(k: int, n: int) -> str:
    return "every answer is certified" if k == n else f"only {k} of {n} answers are certified"


def mixed_units(n: int = 150, seed: int = 2) -> dict[str, Any]:
    """The same contact problem in consistent units, in SI units with
    pressures in pascals and gaps in metres of micrometre size, and with
    every zone's force in a unit of its own.

    With a force scale of 1e9 Pa and a length scale of 1e-6 m the
    influence matrix is 1e-15 times the dimensionless one while the
    equilibrium border stays 1: the test vector mixes forces and distances
    (section 8). In per-zone units, zone ``i``'s force is measured in
    ``s_i`` units and its gap row multiplied by ``s_i`` (``s`` log-uniform
    over 1e-4..1e4): ``M = [[S W S, s], [s', 0]]``, condition about 1e16
    times the consistent one's, with the same solution in other units.
    binlin is run on each raw problem and on the problem with rescaled
    units (:func:`symmetric_scaling`), the peers likewise; errors are
    relative, in the problem's own units, against the planted solution
    converted to them.
    """
    rng = np.random.default_rng(seed)
    pl = testing.bordered_contact_planted(n, rng, fraction=0.5, length=0.05)
    C = np.arange(n)
    W = pl.problem.operator.block(C, C)
    P0, L0 = 1e9, 1e-6
    v = pl.problem.q[:n]
    F = -pl.problem.q[n]
    raw = _contact_lcp(W * L0 / P0, v * L0, F * P0, "contact in SI units")
    z_true = np.concatenate([pl.z[:n] * P0, [pl.z[n] * L0]])
    unit = 10.0 ** rng.uniform(-4.0, 4.0, n)
    per_zone = binlin.LCP(
        np.block([[unit[:, None] * W * unit, unit[:, None]], [unit[None, :], np.zeros((1, 1))]]),
        np.concatenate([unit * v, [-F]]),
        free=np.arange(n + 1) == n,
        name="contact in per-zone units",
    )
    z_zone = np.concatenate([pl.z[:n] / unit, pl.z[n:]])
    rows = []
    cases = (("consistent units", pl.problem, pl.z), ("SI (Pa, m)", raw, z_true))
    for label, problem, zt in cases + (("per-zone units (1e-4..1e4)", per_zone, z_zone),):
        b, sol = _binlin(problem, zt)
        rows.append({"units": label, "scaling": "none", "binlin": b, "peers": _peers(problem, zt)})
        scaled, s = symmetric_scaling(problem)
        sol_s = binlin.solve(scaled)
        z_back = s * sol_s.z
        cert = binlin.check_lcp(problem, None, z_back)
        bs = {
            "status": sol_s.status.value,
            "success": bool(sol_s.success and cert.ok),
            "certificate": cert.max_relative,
            "err_z": rel_err(z_back, zt),
            "iterations": int(sol_s.iterations),
            "method": sol_s.method,
        }
        peers_s = _peers(scaled, zt / s)
        rows.append({"units": label, "scaling": "rescaled units", "binlin": bs, "peers": peers_s})
    wrong = [r for r in rows if not (r["binlin"]["success"] and r["binlin"]["err_z"] < 1e-8)]
    return {
        "key": "mixed_units",
        "title": "Badly mixed units (Pa against micrometres; a unit per zone)",
        "description": mixed_units.__doc__,
        "rows": rows,
        "ok": not wrong,
        "verdict": "; ".join(
            f"{r['units']}, {r['scaling']}: binlin {r['binlin']['status']} "
            f"({r['binlin']['method']}, {r['binlin']['iterations']} iterations), "
            f"error {r['binlin']['err_z']:.1e}, certificate {r['binlin']['certificate']:.1e}"
            for r in rows
        )
        + "".join(
            f" - NOT correct in {r['units']}, {r['scaling']}: "
            + (
                "certified, but the error is above 1e-8 (a certificate that passes a wrong answer)"
                if r["binlin"]["success"]
                else "not certified"
            )
            for r in wrong
        ),
    }


def _ppt_error(k: StorageKernel, problem: binlin.LCP) -> dict[str, float]:
    """Error of the updated storage matrix against one fresh pivot on the
    same active set; of its iterate (eq. 25), and of the driver's final
    re-solve of the same active set (one factorisation from the original
    data, two refinement steps), both against the refined solution."""
    fresh = StorageKernel(problem)
    fresh.start(k.state)
    S_err = float(np.abs(k.S - fresh.S).max() / np.abs(fresh.S).max())
    z, _ = k.evaluate()
    z_ref, _ = refine_active_set(problem, k.state)
    z_resolved, _ = solve_active_set(problem, k.state, refine_steps=2)
    return {
        "storage_error": S_err,
        "iterate_error": rel_err(z, z_ref),
        "resolved_error": rel_err(z_resolved, z_ref),
    }


def long_pivot_sequences(n: int = 120, updates: int = 2000, seed: int = 3) -> dict[str, Any]:
    """Rounding in the storage matrix after many in-place updates (eq. 23).

    Starting from the default first estimate of a contact problem, single
    zones are reversed at random (never the last zone in contact, whose
    removal would leave the singular empty contact), ``updates`` times, and
    at checkpoints the storage matrix is compared with one fresh partial
    Gauss-Jordan step on the same active set, and its iterate with the
    refined solution of that active set, as is the driver's final re-solve
    of that active set from the original data (what it recovers). Then
    binlin solves the problem with the storage kernel and single pivots,
    starting from one zone in contact (the one of the least gap), so that
    the others come into contact one at a time (a long sequence of one-zone
    updates), and its answer is compared with the reference.
    """
    rows = []
    ok = True
    for L in (0.05, 5.0):
        rng = np.random.default_rng([seed, int(L * 100)])
        p = testing.bordered_contact(n, rng, fraction=0.5, length=L, dense=True)
        k = StorageKernel(p)
        k.start(default_state(p))
        checkpoints = sorted({int(x) for x in np.unique(np.geomspace(1, updates, 12).round())})
        hist = []
        done = 0
        for target in checkpoints:
            while done < target:
                zones = np.flatnonzero(~p.free)
                active_zones = zones[k.state[zones] == ACTIVE]
                i = int(rng.choice(zones))
                if k.state[i] == ACTIVE and active_zones.size <= 1:
                    continue
                new = LOWER if k.state[i] == ACTIVE else ACTIVE
                k.flip(np.array([i]), np.array([new], dtype=np.int8))
                done += 1
            hist.append({"updates": done, **_ppt_error(k, p)})
        ref = reference(p)
        start = np.zeros(p.n, dtype=bool)
        start[np.argmin(p.q[:n])] = True  # one zone in contact: the rest must come in one at a time
        b, _ = _binlin(p, ref.z, method="storage", policy="single", init=start)
        rows.append(
            {
                "length": L,
                "cond_W": float(np.linalg.cond(p.operator.to_dense()[:n, :n])),
                "history": hist,
                "binlin_single_pivots": b,
            }
        )
        ok &= b["success"] and b["err_z"] < 1e-9 and hist[-1]["resolved_error"] < 1e-9
    return {
        "key": "long_pivot_sequences",
        "title": "Long pivot sequences in the storage matrix",
        "description": long_pivot_sequences.__doc__,
        "rows": rows,
        "ok": bool(ok),
        "verdict": "after {} updates: storage-matrix error {}, iterate error {}, "
        "after the final re-solve {}; single pivots from one zone in contact: {}".format(
            updates,
            ", ".join(f"{r['history'][-1]['storage_error']:.1e} (L={r['length']:g})" for r in rows),
            ", ".join(f"{r['history'][-1]['iterate_error']:.1e}" for r in rows),
            ", ".join(f"{r['history'][-1]['resolved_error']:.1e}" for r in rows),
            ", ".join(
                f"{b['status']} in {b['iterations']} pivots, error {b['err_z']:.1e}"
                for b in (r["binlin_single_pivots"] for r in rows)
            ),
        ),
    }


#: trace records of a start rather than of a reversal: their ``toggled``
#: are the zones assumed active
_STARTS = ("init", "lemke-start")


def _degenerate_counts(sol: binlin.Solution, zones: np.ndarray) -> dict[str, int]:
    """How the solve treated the degenerate ``zones`` (either branch is
    correct there): how many it reversed after its first estimate, in how
    many reversals in all, and how many end active."""
    hit = np.concatenate(
        [np.empty(0, np.int64), *(r.toggled for r in sol.trace if r.rule not in _STARTS)]
    )
    hit = hit[np.isin(hit, zones)]
    return {
        "degenerate": int(zones.size),
        "reversed": int(np.unique(hit).size),
        "reversals": int(hit.size),
        "end_active": int(np.count_nonzero(sol.active[zones])),
    }


def _degenerate_text(row: dict[str, Any]) -> str:
    return (
        f"{row['case']}: {row['reversed']} of {row['degenerate']} zones of zero force and "
        f"zero gap reversed after the first estimate ({row['reversals']} reversals), "
        f"{row['end_active']} end active, error {row['binlin']['err_z']:.1e}"
    )


def _closing_load(W: np.ndarray, punch: np.ndarray, step: float) -> float:
    """The load at which a rigid flat punch first closes the step around it.

    With only the zones of ``punch`` (zero gap) in contact, the pressure is
    the load times ``u / s`` (``u = W_PP^-1 1`` on the punch's zones ``P``,
    ``s = sum(u)``) and the approach is the load over ``s``, so each gap
    ``step`` at a zone ``O`` outside shrinks by ``(1 - W_OP u) / s`` per
    unit load.
    """
    inside, outside = np.flatnonzero(punch), np.flatnonzero(~punch)
    u = np.linalg.solve(W[np.ix_(inside, inside)], np.ones(inside.size))
    closing = (1.0 - W[np.ix_(outside, inside)] @ u) / u.sum()
    return float(step / closing.max())


def degenerate_contact(n: int = 160, seed: int = 4) -> dict[str, Any]:
    """Degenerate zones (zero force and zero gap at once), a flat punch with
    sharp edges, and touching but unloaded points.

    * a random SPD LCP with planted degenerate zones (built as
      :func:`binlin.testing.degenerate` does), against its planted solution;
    * contact with the zones next to the contact band brought to zero gap
      without load (touching, unloaded);
    * a rigid flat punch (``v = 0`` over a band, a step of ``0.01``
      outside) at half the load that first closes the step, so that only
      the punch is in contact: the force concentrates at its sharp edges.
      The case checks both: no zone outside the punch in contact, the
      largest force at an edge of the punch.

    Either branch is correct at a degenerate or touching zone; the rows
    count how many of them the solve reversed after its first estimate and
    how many end active.
    """
    rng = np.random.default_rng(seed)
    rows = []
    # as testing.degenerate builds it, keeping the planted solution: on an
    # SPD matrix it is the only one, and it does not come from binlin
    deg = testing.planted(
        testing.spd_matrix(n, rng, 1e2), rng, n_degenerate=max(1, n // 4), name="degenerate"
    )
    b, sol = _binlin(deg.problem, deg.z)
    zones = np.flatnonzero((deg.z == 0) & (deg.w == 0))
    rows.append(
        {
            "case": "SPD with degenerate zones",
            **_degenerate_counts(sol, zones),
            "binlin": b,
            "peers": _peers(deg.problem, deg.z),
        }
    )

    pl = testing.bordered_contact_planted(n, rng, fraction=0.4, length=0.05)
    band = np.flatnonzero(pl.active[:n])
    touching = np.array([band[0] - 1, band[-1] + 1])
    touching = touching[(touching >= 0) & (touching < n)]
    q = pl.problem.q.copy()
    q[touching] -= pl.w[touching]  # zero gap, zero force: touching but unloaded
    p_touch = binlin.LCP(pl.problem.operator, q, free=pl.problem.free, name="touching")
    b, sol = _binlin(p_touch, pl.z)
    b["degenerate_zones"] = touching.tolist()
    rows.append(
        {
            "case": "touching but unloaded",
            **_degenerate_counts(sol, touching),
            "binlin": b,
            "peers": _peers(p_touch, pl.z),
        }
    )
    ok = all(r["binlin"]["success"] and r["binlin"]["err_z"] < 1e-9 for r in rows)

    x = np.linspace(0, 1, n)
    W = testing.contact_kernel(n, 0.05)
    punch = np.abs(x - 0.5) <= 0.2
    edges = np.flatnonzero(punch)[[0, -1]]
    step = 0.01
    load = 0.5 * _closing_load(W, punch, step)
    p_punch = _contact_lcp(W, np.where(punch, 0.0, step), load, "flat punch")
    ref = reference(p_punch)
    b, sol = _binlin(p_punch, ref.z)
    f = sol.z[:n]
    centre = float(f[np.argmin(np.abs(x - 0.5))])
    b["edge_over_centre"] = float(f[edges].max()) / centre if centre > 0 else float("inf")
    largest = int(np.argmax(f))
    outside = int(np.count_nonzero(f[~punch] > 0))
    at_edge = largest in edges
    rows.append(
        {
            "case": "flat punch, sharp edges",
            "load": load,
            "outside_in_contact": outside,
            "largest_force_zone": largest,
            "punch_edges": edges.tolist(),
            "binlin": b,
            "peers": _peers(p_punch, ref.z),
        }
    )
    ok &= b["success"] and b["err_z"] < 1e-9 and outside == 0 and at_edge
    return {
        "key": "degenerate",
        "title": "Degenerate zones, flat punch, touching but unloaded points",
        "description": degenerate_contact.__doc__,
        "rows": rows,
        "ok": bool(ok),
        "verdict": "; ".join(_degenerate_text(r) for r in rows[:2])
        + f"; flat punch at half the load that closes its step (F = {load:.3g}): {outside} "
        f"zone(s) outside the punch in contact, the largest force at zone {largest}, "
        + ("" if at_edge else "NOT ")
        + f"an edge of the punch (zones {edges[0]} and {edges[1]}), "
        f"{b['edge_over_centre']:.1f} times the centre force, error {b['err_z']:.1e}",
    }


def cycling_and_exponential(sizes: tuple[int, ...] = (8, 12, 16)) -> dict[str, Any]:
    """Cycling-prone P-matrices and the exponential examples.

    * :func:`binlin.testing.block_cycling`: the paper's block rule alone
      cycles; the safeguard (single least-index pivots after a stall) ends;
    * Murty's triangular P-matrix and Fathi's SPD matrix, both orientations:
      from the all-lower start, least-index single pivoting needs
      ``2^n - 1`` pivots on the upper orientation and one on the lower
      (:func:`binlin.testing.murty`); iterations of binlin's default, of the
      paper's block rule and of single pivots (with a cap), errors against
      the known solution ``e_1`` / ``e_n``.
    """
    rows = []
    ok = True
    p = testing.block_cycling()
    ref = reference(p)
    for policy in ("block", "safeguarded"):
        b, _ = _binlin(p, ref.z, policy=policy, method="factor", max_iter=200)
        rows.append({"case": "block_cycling (4x4 P-matrix)", "policy": policy, "binlin": b})
    ok &= rows[-1]["binlin"]["success"]
    for build, label in ((testing.murty, "Murty"), (testing.fathi, "Fathi")):
        for orientation in ("lower", "upper"):
            for n in sizes:
                prob = build(n, orientation)
                z_true = testing.exponential_solution(n, orientation)
                for policy in ("safeguarded", "block", "single"):
                    init = np.zeros(n, dtype=bool) if policy == "single" else None
                    b, _ = _binlin(
                        prob,
                        z_true,
                        policy=policy,
                        method="factor",
                        init=init,
                        max_iter=max(200, 2**n + 10) if policy == "single" else 20 * n,
                    )
                    rows.append(
                        {
                            "case": f"{label} {orientation}",
                            "n": n,
                            "policy": policy,
                            "init": "all at bound" if init is not None else "default",
                            "binlin": b,
                        }
                    )
                    if policy == "safeguarded":
                        ok &= b["success"] and b["err_z"] == 0.0
    return {
        "key": "cycling",
        "title": "Cycling-prone P-matrices, Murty's and Fathi's exponential examples",
        "description": cycling_and_exponential.__doc__,
        "rows": rows,
        "ok": bool(ok),
        "verdict": f"the safeguarded default {'solves' if ok else 'does NOT solve'} every "
        f"instance; the block rule alone on block_cycling: {rows[0]['binlin']['status']} after "
        f"{rows[0]['binlin']['iterations']} iterations; see the iteration counts per policy",
    }


def near_singular_psd(n: int = 60, seed: int = 5) -> dict[str, Any]:
    """Positive semidefinite, (nearly) singular systems, as in diode
    networks with floating nodes.

    ``M = B B' + delta I`` with ``B`` of rank ``n - 5`` and ``delta`` from 0
    to 1e-8: the solution ``w`` is unique when a solution exists, ``z`` may
    not be. A solution is planted; binlin's ``w`` is compared with the
    planted ``w`` (unique) and its certificate reported. Ideal-diode
    circuits from :mod:`binlin.circuits` appear in the suite's collection
    when that module is installed.
    """
    rows = []
    ok = True
    for delta in (0.0, 1e-12, 1e-8):
        rng = np.random.default_rng([seed, int(delta * 1e12)])
        B = rng.normal(size=(n, n - 5))
        M = B @ B.T + delta * np.eye(n)
        pl = testing.planted(M, rng, name=f"psd delta={delta:g}")
        b, sol = _binlin(pl.problem, None)
        b["err_w"] = rel_err(sol.w, pl.w, sol.certificate.scale_w)
        rows.append({"delta": delta, "binlin": b, "peers": _peers(pl.problem, pl.z)})
        ok &= b["success"] and b["err_w"] < 1e-8
    return {
        "key": "near_singular",
        "title": "Near-singular positive semidefinite systems",
        "description": near_singular_psd.__doc__,
        "rows": rows,
        "ok": bool(ok),
        "verdict": "; ".join(
            f"delta={r['delta']:g}: {r['binlin']['status']} via {r['binlin']['method']}, "
            f"w error {r['binlin']['err_w']:.1e}"
            for r in rows
        ),
    }


def no_or_many_solutions(n: int = 40, seed: int = 6) -> dict[str, Any]:
    """Problems with no solution or with many: the status must say so.

    * no solution: ``M = [[1, -1], [-1, 1]]``, ``q = (-1, -1)`` (PSD,
      infeasible); a contact problem pulled apart (``F < 0``: no
      non-negative force sums to a tensile load); a zero matrix with a
      negative ``q``. Each must end ``INFEASIBLE`` with a Farkas
      certificate that passes its check (``Solution.infeasibility``,
      :mod:`binlin.farkas`);
    * many solutions: ``M = [[1, 1], [1, 1]]``, ``q = (-1, -1)`` (every
      ``z >= 0`` with ``z_1 + z_2 = 1``): any one is correct, and the
      certificate is the check; a contact problem with its equilibrium row
      stated twice (two approaches whose sum is the answer's: the solve
      drops one row, ``Solution.dependent``, and the pressures are the
      single row's).
    """
    rng = np.random.default_rng(seed)
    pl = testing.bordered_contact_planted(n, rng, fraction=0.5)
    q = pl.problem.q.copy()
    q[n] = abs(q[n])  # F -> -F: tension
    cases = [
        ("PSD 2x2, infeasible", binlin.LCP([[1.0, -1.0], [-1.0, 1.0]], [-1.0, -1.0]), "none"),
        ("contact under tension", binlin.LCP(pl.problem.operator, q, free=[n]), "none"),
        ("zero M, q < 0", binlin.LCP(np.zeros((3, 3)), [-1.0, 1.0, 0.5]), "none"),
        (
            "rank-one PSD, a segment of solutions",
            binlin.LCP([[1.0, 1.0], [1.0, 1.0]], [-1.0, -1.0]),
            "many",
        ),
        (
            "contact, equilibrium row twice",
            binlin.LCP(
                BorderedOperator(DenseOperator(pl.problem.operator.A.M), np.ones((n, 2))),
                np.concatenate([pl.problem.q[:n], [pl.problem.q[n]] * 2]),
                free=[n, n + 1],
            ),
            "many",
        ),
    ]
    rows = []
    ok = True
    for label, p, expect in cases:
        sol = binlin.solve(p)
        rec = {
            "case": label,
            "expected": expect,
            "status": sol.status.value,
            "success": bool(sol.success),
            "message": sol.message,
            "dependent": list(sol.dependent),
            "proved": sol.infeasibility is not None and sol.infeasibility.ok,
            "z": sol.z.tolist() if p.n <= 4 else None,
            "peers": _peers(p, None),
        }
        if expect == "none":
            ok &= (not sol.success) and sol.status is binlin.Status.INFEASIBLE and rec["proved"]
        else:
            ok &= sol.success
        rows.append(rec)
    return {
        "key": "no_or_many",
        "title": "No solution, many solutions",
        "description": no_or_many_solutions.__doc__,
        "rows": rows,
        "ok": bool(ok),
        "verdict": "; ".join(
            f"{r['case']}: {r['status']}" + (" (proved)" if r["proved"] else "") for r in rows
        ),
    }


#: every hard case with its full-size and quick-size arguments
HARD_CASES: list[tuple[Callable[..., dict[str, Any]], dict[str, Any], dict[str, Any]]] = [
    (ill_conditioned, {"n": 400}, {"n": 60}),
    (mixed_units, {"n": 300}, {"n": 60}),
    (long_pivot_sequences, {"n": 200, "updates": 3000}, {"n": 40, "updates": 200}),
    (degenerate_contact, {"n": 300}, {"n": 60}),
    (cycling_and_exponential, {"sizes": (8, 12, 16)}, {"sizes": (6, 8)}),
    (near_singular_psd, {"n": 120}, {"n": 30}),
    (no_or_many_solutions, {"n": 100}, {"n": 20}),
]


def run_hard_cases(quick: bool = False, progress: bool = True) -> list[dict[str, Any]]:
    """Every hard case; a crash is recorded as a failed entry with its traceback."""
    import traceback

    out = []
    for fn, full, small in HARD_CASES:
        if progress:
            print(f"[hard] {fn.__name__}", flush=True)
        try:
            out.append(fn(**(small if quick else full)))
        except Exception:
            out.append(
                {
                    "key": fn.__name__,
                    "title": fn.__name__,
                    "ok": False,
                    "rows": [],
                    "description": fn.__doc__,
                    "verdict": "CRASHED:\n" + traceback.format_exc(),
                }
            )
    return out
