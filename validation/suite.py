r"""Cross-checks of binlin against the energy QP, and the energy history.

For every :class:`~validation.problems.Case`:

* binlin's default solve, its status and certificate (recomputed from the
  original data), and every kernel's answer and iteration count (the paper's
  section 7: "the process follows identical iterations regardless of solution
  method");
* the QP answer from each installed peer at its accurate settings
  (:data:`ACCURATE_PEERS`), where ``M`` is symmetric and the QP convex, with
  the relative error of binlin's ``z`` and ``w`` against it:
  ``||z_b - z_qp||_inf / ||z_qp||_inf`` and ``||w_b - w_qp||_inf / s_w``
  (``s_w`` the certificate's scale of ``w``);
* the error against an independently known solution (planted or closed
  form), where the case has one;
* what settles a failure of binlin (:func:`validation.report.assess`):
  whether a solution is known, whether a QP peer's claimed answer passes
  binlin's certificate (``verified``), whether binlin proved that there is
  no solution (a Farkas certificate that passes its check);
* the stored energy ``U = sum_{free i} q_i z_i`` (eq. 26, ``F x D`` for
  contact) of every iterate, from ``solution.trace``: whether it falls at
  every step, per pivot rule (block steps of the paper's rule, single pivots
  of the safeguard, the polish restart), and whether that is what the
  section 5 theorem promises for the case;
* for symmetric ``M`` the QP objective ``1/2 z'Mz + q'z`` of every iterate:
  the iterates are infeasible until the last one, so it need not fall; what
  it does is recorded, not asserted.
"""

from __future__ import annotations

import time
import traceback
from typing import Any

import numpy as np

import binlin
from binlin.engine.driver import KERNELS
from binlin.engine.factor import solve_active_set
from binlin.engine.kernel import ACTIVE, LOWER

from .problems import Case, Unavailable

__all__ = [
    "ACCURATE_PEERS",
    "QP_ACCEPT",
    "run_suite",
    "crosscheck",
    "energy_analysis",
    "objective_analysis",
    "rel_err",
]

#: QP peers and the settings at which each is asked for its most accurate answer
ACCURATE_PEERS: tuple[tuple[str, str, dict], ...] = (
    (
        "OSQP eps=1e-10 polished",
        "osqp",
        {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 400000, "polishing": True},
    ),
    ("cvxpy+Clarabel (default tolerances)", "cvxpy-clarabel", {}),
    (
        "Clarabel tol=1e-12 (qpsolvers)",
        "qpsolvers-clarabel",
        {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12, "tol_ktratio": 1e-10},
    ),
    ("DAQP (qpsolvers)", "qpsolvers-daqp", {}),
    ("quadprog (qpsolvers)", "qpsolvers-quadprog", {}),
    ("ProxQP (qpsolvers)", "qpsolvers-proxqp", {"eps_abs": 1e-10}),
)

#: a QP peer's answer is taken as the QP answer when binlin's certificate of
#: it is at most this (relative), and binlin's ``w`` must agree with that
#: answer's to the same accuracy: a QP answer accepted this loosely cannot
#: be asked to agree more closely
QP_ACCEPT = 1e-6

#: dense active-set peers are skipped above this size (their cost is cubic)
_DENSE_PEER_MAX = 2000
#: the paper's kernels that need dense M are compared up to this size
_KERNEL_CHECK_MAX = 1500


def rel_err(a: np.ndarray, ref: np.ndarray, scale: float | None = None) -> float:
    """``||a - ref||_inf / scale`` (default ``scale = ||ref||_inf``); ``inf``
    for a non-finite ``a``."""
    a = np.asarray(a, float)
    if not np.all(np.isfinite(a)):
        return float("inf")
    s = float(np.abs(ref).max(initial=0.0)) if scale is None else scale
    return float(np.abs(a - ref).max(initial=0.0) / max(s, np.finfo(float).tiny))


def _steps(values: list[float | None], rules: list[str]) -> dict[str, Any]:
    """Falls and rises of a per-iterate history, overall and per pivot rule."""
    v = np.array([np.nan if x is None else x for x in values], float)
    if v.size < 2 or np.all(np.isnan(v)):
        return {"steps": 0, "falls": 0, "rises": 0, "flat": 0, "by_rule": {}, "rise_at": []}
    tol = 1e-12 * float(np.nanmax(np.abs(v)))
    d = np.diff(v)
    falls, rises = d < -tol, d > tol
    by_rule: dict[str, dict[str, int]] = {}
    for k, rule in enumerate(rules[1:]):
        r = by_rule.setdefault(rule, {"falls": 0, "rises": 0, "flat": 0})
        r["falls" if falls[k] else "rises" if rises[k] else "flat"] += 1
    return {
        "steps": int(d.size),
        "falls": int(falls.sum()),
        "rises": int(rises.sum()),
        "flat": int(d.size - falls.sum() - rises.sum()),
        "by_rule": by_rule,
        "rise_at": [int(k + 1) for k in np.flatnonzero(rises)],
    }


def _replayed_rises(solution: binlin.Solution, rise_at: list[int]) -> list[int]:
    """The rises of the stored energy (iterate indices) that the paper's
    iteration itself makes: replayed from the trace's toggles, each iterate
    solved afresh from the original data (the section 2 method), the rising
    step reverses only zones mis-specified at the iterate before it, and the
    fresh energies rise as the recorded ones do.

    A covered case whose every rise passes this is a counterexample to the
    section 5 claim as the paper states it, not an error of binlin's; a rise
    that does not pass is binlin's (its iterates are not the paper's, or its
    energies are not those of its iterates).
    """
    problem, trace = solution.problem, solution.trace
    free = problem.free
    state = np.full(problem.n, LOWER, dtype=np.int8)
    state[free] = ACTIVE
    state[trace[0].toggled] = ACTIVE
    z, w = solve_active_set(problem, state)
    energies = [float(problem.q[free] @ z[free])]
    wrong_sign = []
    for record in trace[1:]:
        t = record.toggled
        leaving = state[t] == ACTIVE
        # a zone reversed at a tie (zero z or w to rounding) is not a wrong step
        tie = 1e-12 * max(float(np.abs(z).max()), float(np.abs(w).max()), np.finfo(float).tiny)
        wrong_sign.append(bool(np.all(np.where(leaving, z[t], w[t]) < tie)))
        state[t] = np.where(leaving, LOWER, ACTIVE)
        z, w = solve_active_set(problem, state)  # the next step's iterate before it
        energies.append(float(problem.q[free] @ z[free]))
    U = np.array(energies)
    recorded = np.array([r.energy for r in trace], float)
    scale = float(np.abs(U).max())
    if np.abs(U - recorded).max() > 1e-9 * scale:
        return []
    return [k for k in rise_at if wrong_sign[k - 1] and U[k] - U[k - 1] > 1e-12 * scale]


def energy_analysis(solution: binlin.Solution, covered: bool) -> dict[str, Any]:
    """The stored energy (eq. 26) per iterate and its verdict.

    ``verdict`` is ``"falls at every step"``, ``"rises at iterations ..."``,
    or ``"undefined (no equality row)"``. Where the case is covered by the
    section 5 theorem and the energy rose anyway, each rise is replayed
    (:func:`_replayed_rises`): ``counterexample`` is True when every rise is
    one the paper's own iteration makes (the paper's stated hypothesis, a
    symmetric positive definite ``W`` with influence decaying from the
    diagonal, does not imply the fall in general: a Gaussian kernel can
    raise ``U``), and ``theorem_violated`` is True when some rise is not
    (binlin's iterates or energies are not the paper's).
    """
    U = [r.energy for r in solution.trace]
    rules = [r.rule for r in solution.trace]
    if all(u is None for u in U):
        return {
            "history": [],
            "rules": rules,
            "verdict": "undefined (no equality row)",
            "theorem_violated": False,
            "counterexample": False,
        }
    st = _steps(U, rules)
    if st["steps"] == 0:
        verdict = "one iterate only (the first estimate was right)"
    elif st["rises"] == 0 and st["flat"] == 0:
        verdict = "falls at every step"
    elif st["rises"] == 0:
        verdict = f"never rises ({st['flat']} flat steps)"
    else:
        verdict = f"rises at iterations {st['rise_at'][:10]}"
    counterexample = bool(
        covered and st["rises"] and _replayed_rises(solution, st["rise_at"]) == st["rise_at"]
    )
    if counterexample:
        verdict += " (the paper's own iteration, replayed: a counterexample to section 5)"
    return {
        "history": U,
        "rules": rules,
        **st,
        "verdict": verdict,
        "theorem_violated": bool(covered and st["rises"] and not counterexample),
        "counterexample": counterexample,
    }


def objective_analysis(solution: binlin.Solution, qp_objective: float | None) -> dict[str, Any]:
    """The QP objective per iterate (symmetric ``M``), what it does, and the
    gap of the last iterate to the QP's optimum."""
    J = [r.objective for r in solution.trace]
    if all(j is None for j in J):
        return {"history": [], "verdict": "not recorded (M not symmetric)"}
    st = _steps(J, [r.rule for r in solution.trace])
    if st["steps"] == 0:
        verdict = "one iterate only"
    elif st["rises"] == 0:
        verdict = "never rises"
    elif st["falls"] == 0:
        verdict = "never falls (rises towards the optimum)"
    else:
        verdict = f"mixed: {st['falls']} falls, {st['rises']} rises"
    gap = None
    if qp_objective is not None and J[-1] is not None:
        gap = float((J[-1] - qp_objective) / max(abs(qp_objective), np.finfo(float).tiny))
    return {"history": J, **st, "verdict": verdict, "final_vs_qp": gap}


def _solve_record(
    problem: binlin.LCP, method: str, policy: str | None = None
) -> tuple[dict[str, Any], binlin.Solution | None]:
    t0 = time.perf_counter()
    try:
        sol = binlin.solve(problem, method=method, policy=policy)
    except Exception as exc:  # recorded in the report, never hidden
        return {
            "method": method,
            "error": f"{type(exc).__name__}: {exc}",
            "seconds": time.perf_counter() - t0,
        }, None
    return {
        "method": sol.method,
        "status": sol.status.value,
        "success": bool(sol.success),
        "iterations": int(sol.iterations),
        "certificate": float(sol.certificate.max_relative),
        "proved_infeasible": sol.infeasibility is not None and bool(sol.infeasibility.ok),
        "seconds": float(sol.seconds),
        "toggles": [r.toggled.tolist() for r in sol.trace],
    }, sol


def _qp_peers(
    problem: binlin.LCP, ref: binlin.Solution | None
) -> tuple[list[dict[str, Any]], str | None]:
    """Every installed accurate peer on the problem; ``(records, reason)``
    with a reason when the QP does not apply."""
    try:
        from binlin.qp import qp_solvers, solve_qp, to_qp
    except ImportError as exc:
        return [], f"binlin.qp unavailable: {exc}"
    if not problem.symmetric:
        return [], "M not symmetric: no energy QP"
    try:
        form = to_qp(problem)
    except binlin.ProblemError as exc:
        return [], str(exc)
    available = set(qp_solvers())
    out = []
    for label, solver, settings in ACCURATE_PEERS:
        if solver not in available:
            out.append({"peer": label, "error": "not installed"})
            continue
        if solver in ("qpsolvers-daqp", "qpsolvers-quadprog") and problem.n > _DENSE_PEER_MAX:
            out.append({"peer": label, "error": f"skipped (dense, n > {_DENSE_PEER_MAX})"})
            continue
        try:
            r = solve_qp(form, solver, **settings)
        except Exception as exc:  # a peer's failure is a result, shown in the report
            out.append({"peer": label, "error": f"{type(exc).__name__}: {exc}"})
            continue
        rec = {
            "peer": label,
            "status": r.status,
            "solved": bool(r.solved),
            "objective": r.objective,
            "certificate": float(r.certificate.max_relative),
            # claimed and certified: the relative certificate alone passes the
            # huge iterates of a peer that diverges on a problem with no solution
            "verified": bool(r.solved and r.certificate.ok),
            "seconds": r.seconds,
        }
        if ref is not None:
            rec["err_z"] = rel_err(ref.z, r.z)
            rec["err_w"] = rel_err(ref.w, r.w, ref.certificate.scale_w)
        out.append(rec)
    return out, None


def _energy_by_policy(problem: binlin.LCP, covered: bool) -> dict[str, Any]:
    """The energy verdict when every step is a block step (the paper's rule)
    and when every step is a single pivot (the safeguard's rule), so that
    both kinds of iteration are checked whatever the default happens to use."""
    out = {}
    for policy in ("block", "single"):
        try:
            sol = binlin.solve(problem, method="factor", policy=policy)
        except Exception as exc:  # recorded in the report, never hidden
            out[policy] = {"error": f"{type(exc).__name__}: {exc}"}
            continue
        e = energy_analysis(sol, covered)
        out[policy] = {
            "status": sol.status.value,
            "steps": e.get("steps", 0),
            "rises": e.get("rises", 0),
            "verdict": e["verdict"],
            "theorem_violated": e["theorem_violated"],
            "counterexample": e["counterexample"],
        }
    return out


def crosscheck(case: Case) -> dict[str, Any]:
    """Everything the report shows about one case (JSON-serialisable)."""
    p = case.problem
    rec: dict[str, Any] = {
        "name": case.name,
        "family": case.family,
        "n": int(p.n),
        "free": int(p.free.sum()),
        "symmetric": bool(p.symmetric),
        "box": bool(p.is_box),
        "covered": bool(case.covered),
        "coverage": case.coverage,
        "note": case.note,
        "known": case.known_z is not None,
    }
    default, sol = _solve_record(p, "auto")
    rec["binlin"] = default
    if sol is not None and case.known_z is not None:
        rec["binlin"]["err_known_z"] = rel_err(sol.z, case.known_z)
    kernels = {}
    if sol is not None and p.n <= _KERNEL_CHECK_MAX:
        # every kernel under one policy (the paper's rule with its safeguard),
        # so that their iterations can be compared with the section 2 method's
        ref = None
        for name in ("resolve", *(k for k in KERNELS if k != "resolve")):
            k, ksol = _solve_record(p, name, "safeguarded")
            if ksol is not None:
                k["diff_from_default"] = rel_err(ksol.z, sol.z)
                ref = k["toggles"] if ref is None else ref
                k["same_iterations"] = k["toggles"] == ref
            k.pop("toggles", None)
            kernels[name] = k
    rec["kernels"] = kernels
    peers, reason = _qp_peers(p, sol if sol is not None and sol.success else None)
    rec["qp"] = peers
    rec["qp_reason"] = reason
    good = [r for r in peers if r.get("solved") and r.get("certificate", 1.0) <= QP_ACCEPT]
    best = min(good, key=lambda r: r["certificate"]) if good else None
    rec["qp_best"] = best["peer"] if best else None
    if sol is not None:
        rec["energy"] = energy_analysis(sol, case.covered)
        if rec["energy"]["history"]:
            rec["energy_by_policy"] = _energy_by_policy(p, case.covered)
        rec["objective"] = objective_analysis(sol, best["objective"] if best else None)
    rec["binlin"].pop("toggles", None)
    return rec


def run_suite(
    cases: list[Case], unavailable: list[Unavailable], progress: bool = True
) -> dict[str, Any]:
    """Cross-check every case; returns the suite section of the report."""
    results = []
    for i, case in enumerate(cases):
        if progress:
            print(f"[suite {i + 1}/{len(cases)}] {case.name} (n={case.problem.n})", flush=True)
        try:
            results.append(crosscheck(case))
        except Exception:  # a crash in the harness itself is shown with its traceback
            results.append(
                {"name": case.name, "family": case.family, "crash": traceback.format_exc()}
            )
    return {
        "cases": results,
        "unavailable": [u.__dict__ for u in unavailable],
    }
