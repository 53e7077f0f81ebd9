r"""Validation of :mod:`binlin.plasticity`: closed forms, independent
cross-checks, and the formulations and kernels side by side.

1. **Symmetric three-bar truss** (``theta`` from 10 to 70 degrees, load in
   tension and in compression): first yield ``P_y = sigma_y A (1 + 2
   cos^3 theta)``, collapse ``P_c = sigma_y A (1 + 2 cos theta)``, the
   deflections ``sigma_y L / E`` and ``sigma_y L / (E cos^2 theta)`` and the
   member forces between them, from the event-to-event load path, from the
   box MLCP and Maier's multiplier LCP at fixed loads, and (collapse only)
   from the limit-analysis LP. Target: ``1e-10`` relative (LP: ``1e-9``).
2. **Sagging wire net** (:func:`binlin.plasticity.wire_net`), loaded until
   its wires yield one after another and it collapses: the collapse factor
   by events and by the LP, and every state of the path against the
   complementary-energy QP of its box MLCP (Clarabel and OSQP through
   ``binlin.qp``) and Maier's LCP against the box MLCP.
3. **Speed**, one run, side by side: each formulation with each kernel at a
   state between events of the largest net, the QP solvers on the same
   state, and the load path against the LP for the collapse factor. Ratios
   are to the box MLCP with the default kernel.

Run ``python -m validation.trusses [--quick]``; writes ``report.json``,
``report.md`` and ``wire_net_curve.png`` to ``validation/out/trusses/``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from binlin.plasticity import three_bar_truss, wire_net
from binlin.plasticity.closed_forms import (
    three_bar_collapse_deflection,
    three_bar_collapse_load,
    three_bar_elastic_forces,
    three_bar_first_yield_deflection,
    three_bar_first_yield_load,
)

from .arguments import description

OUT = Path(__file__).resolve().parent / "out" / "trusses"
L, A, E, SY = 1.3, 1.5e-4, 2.05e11, 3.2e8
THETAS_DEG = (10.0, 20.0, 30.0, 40.0, 45.0, 50.0, 60.0, 70.0)
CLARABEL = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12}
OSQP = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 200000, "polishing": True}


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def three_bar_rows() -> list[dict]:
    rows = []
    for deg in THETAS_DEG:
        th = np.deg2rad(deg)
        truss = three_bar_truss(th, L, A, E, SY)
        Py, Pc = three_bar_first_yield_load(th, A, SY), three_bar_collapse_load(th, A, SY)
        c = np.cos(th)
        for sign in (1.0, -1.0):
            loads = {0: (0.0, -sign)}
            path = truss.load_path(loads)
            delta = -sign * path.displacement(0, 1)
            forces_err = 0.0
            for P in (0.6 * Py, 0.5 * (Py + Pc)):
                Ni = (P - SY * A) / (2 * c)
                expect = three_bar_elastic_forces(P, th) if P < Py else np.array([SY * A, Ni, Ni])
                for formulation in ("box", "multiplier"):
                    res = truss.solve(loads, P, formulation=formulation)
                    assert res.verified, res.message
                    err = float(
                        np.abs(sign * res.member_forces - expect).max() / np.abs(expect).max()
                    )
                    forces_err = max(forces_err, err)
            rows.append(
                {
                    "theta_deg": deg,
                    "load": "tension" if sign > 0 else "compression",
                    "first_yield_error": _rel(path.first_yield_factor, Py),
                    "collapse_error_events": _rel(path.collapse_factor, Pc),
                    "collapse_error_lp": _rel(truss.collapse_factor(loads, method="lp"), Pc),
                    "first_yield_deflection_error": _rel(
                        delta[1], three_bar_first_yield_deflection(L, E, SY)
                    ),
                    "collapse_deflection_error": _rel(
                        delta[-1], three_bar_collapse_deflection(th, L, E, SY)
                    ),
                    "member_force_error": forces_err,
                    "verified": all(p.verified for p in path.points),
                }
            )
    return rows


def wire_net_case(nx: int, ny: int) -> tuple[dict, object, object, int]:
    from binlin.qp import solve_qp

    truss, loads, centre = wire_net(nx, ny)
    t0 = time.perf_counter()
    path = truss.load_path(loads)
    t_path = time.perf_counter() - t0
    lp = truss.collapse_factor(loads, method="lp")
    r_max = float(truss.yield_force.max())
    worst = {"cvxpy-clarabel": 0.0, "osqp": 0.0, "multiplier": 0.0}
    for point in path.points[1:]:
        system = truss.system(loads, point.load_factor)
        for solver, opts in (("cvxpy-clarabel", CLARABEL), ("osqp", OSQP)):
            qp = solve_qp(system.to_lcp(), solver, **opts)
            Q, _, _ = system.form.recover(truss, qp.z, qp.w)
            worst[solver] = max(worst[solver], float(np.abs(Q - point.member_forces).max()) / r_max)
        mult = truss.solve(loads, point.load_factor, formulation="multiplier")
        assert mult.verified, mult.message
        worst["multiplier"] = max(
            worst["multiplier"],
            float(np.abs(mult.member_forces - point.member_forces).max()) / r_max,
        )
    row = {
        "net": f"{nx} x {ny} panels",
        "members": truss.n_members,
        "free_dofs": int(truss.C.shape[1]),
        "events": len(path.events),
        "first_yield_factor": path.first_yield_factor,
        "collapse_factor_events": path.collapse_factor,
        "collapse_factor_lp": lp,
        "collapse_rel_difference": _rel(path.collapse_factor, lp),
        "qp_force_difference_clarabel": worst["cvxpy-clarabel"],
        "qp_force_difference_osqp": worst["osqp"],
        "multiplier_vs_box_force_difference": worst["multiplier"],
        "min_wire_force_over_yield": min(float(p.member_forces.min()) for p in path.points[1:])
        / r_max,
        "verified": all(p.verified for p in path.points),
        "load_path_seconds": t_path,
    }
    return row, truss, (loads, path), centre


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def speed_rows(truss, loads, path, repeats: int) -> list[dict]:
    from binlin.qp import solve_qp

    # between the last two events: several wires yielding, the net still stable
    a = 0.5 * (path.points[-2].load_factor + path.points[-1].load_factor)
    rows = []
    for formulation in ("box", "multiplier"):
        for method in ("factor", "storage", "resolve", "schur", "auto"):
            res = truss.solve(loads, a, formulation=formulation, method=method)
            if not res.verified:
                rows.append(
                    {
                        "what": f"{formulation} / {method}",
                        "seconds": None,
                        "iterations": None,
                        "method_used": f"failed: {res.status}",
                        "from_load_path": res.from_load_path,
                    }
                )
                continue
            t = _median_time(
                lambda f=formulation, m=method: truss.solve(loads, a, formulation=f, method=m),
                repeats,
            )
            rows.append(
                {
                    "what": f"{formulation} / {method}",
                    "seconds": t,
                    "iterations": res.solution.iterations,
                    "method_used": res.solution.method,
                    "from_load_path": res.from_load_path,
                }
            )
    problem = truss.system(loads, a).to_lcp()
    for solver, opts in (("cvxpy-clarabel", CLARABEL), ("osqp", OSQP)):
        rows.append(
            {
                "what": f"QP {solver} (box MLCP's QP)",
                "seconds": _median_time(
                    lambda s=solver, o=opts: solve_qp(problem, s, **o), repeats
                ),
            }
        )
    rows.append(
        {
            "what": "collapse factor: load path (events)",
            "seconds": _median_time(lambda: truss.collapse_factor(loads), max(1, repeats // 2)),
        }
    )
    rows.append(
        {
            "what": "collapse factor: limit-analysis LP (HiGHS)",
            "seconds": _median_time(lambda: truss.collapse_factor(loads, method="lp"), repeats),
        }
    )
    base = rows[0]["seconds"]
    for r in rows:
        r["ratio_to_box_factor"] = None if r.get("seconds") is None else r["seconds"] / base
    return rows


def validate(quick: bool = False, out_dir: Path | None = OUT, progress: bool = True) -> dict:
    """Run all three parts; write the report to ``out_dir`` (if given) and
    return it as a dict with ``targets`` (each with ``met``)."""
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else (lambda s: None)
    say("trusses: three-bar closed forms ...")
    bars = three_bar_rows()
    nets = []
    largest = None
    for nx, ny in ((4, 3), (6, 5)) if quick else ((4, 3), (6, 5), (10, 8)):
        say(f"trusses: wire net {nx} x {ny} ...")
        row, truss, (loads, path), centre = wire_net_case(nx, ny)
        nets.append(row)
        largest = (truss, loads, path, centre)
    say("trusses: speed ...")
    truss, loads, path, centre = largest
    speed = speed_rows(truss, loads, path, repeats=3 if quick else 7)
    closed = max(
        max(r[k] for k in r if k.endswith("_error") and k != "collapse_error_lp") for r in bars
    )
    targets = {
        "three-bar closed forms to 1e-10 relative": {"worst": closed, "limit": 1e-10},
        "three-bar collapse by LP to 1e-9 relative": {
            "worst": max(r["collapse_error_lp"] for r in bars),
            "limit": 1e-9,
        },
        "wire net: collapse by events = LP to 1e-9": {
            "worst": max(r["collapse_rel_difference"] for r in nets),
            "limit": 1e-9,
        },
        "wire net: every state = Clarabel QP to 1e-5 of the yield force": {
            "worst": max(r["qp_force_difference_clarabel"] for r in nets),
            "limit": 1e-5,
        },
        "wire net: multiplier LCP = box MLCP to 1e-9": {
            "worst": max(r["multiplier_vs_box_force_difference"] for r in nets),
            "limit": 1e-9,
        },
    }
    for t in targets.values():
        t["met"] = bool(t["worst"] < t["limit"])
    targets["every point verified"] = {"met": all(r["verified"] for r in bars + nets)}
    report = {
        "three_bar": bars,
        "wire_nets": nets,
        "speed": speed,
        "targets": targets,
        "quick": quick,
    }
    if out_dir is not None:
        _write(report, path, centre, truss, loads, Path(out_dir))
    return report


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, float):
        return f"{x:.3g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.1e}"
    return str(x)


def _table(rows: list[dict]) -> list[str]:
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(_fmt(r.get(k)) for k in keys) + " |" for r in rows]
    return lines


def _write(report: dict, path, centre: int, truss, loads, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.json").write_text(json.dumps(report, indent=2, default=float))
    md = ["# Trusses: validation", "", "## Targets", ""]
    md += [
        f"- {'met' if t['met'] else 'NOT MET'}: {name}"
        + (f" (worst {t['worst']:.1e})" if "worst" in t else "")
        for name, t in report["targets"].items()
    ]
    md += ["", "## Symmetric three-bar truss (relative errors)", ""] + _table(report["three_bar"])
    md += ["", "## Wire nets", ""] + _table(report["wire_nets"])
    md += ["", f"## Speed (largest net, {truss.n_members} wires; median wall time; one run)", ""]
    md += _table(report["speed"])
    (out / "report.md").write_text("\n".join(md) + "\n")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    total = sum(-f[2] for f in loads.values())
    critical = int(np.argmax(-path.points[-1].displacements[:, 2]))
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    d = -path.displacement(critical, 2) * 1e3
    ax.plot(d, path.factors * total / 1e3, "o-", ms=4, label=f"node {critical}")
    ax.plot(
        -path.displacement(centre, 2) * 1e3,
        path.factors * total / 1e3,
        "--",
        c="C7",
        label=f"centre node {centre}",
    )
    ax.set_xlabel("downward displacement (mm)")
    ax.set_ylabel("total load (kN)")
    ax.set_title(f"wire net, {truss.n_members} wires: events to collapse")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "wire_net_curve.png", dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """``python -m validation.trusses [--quick]``: run, print the report,
    exit 0 only if every target is met."""
    parser = argparse.ArgumentParser(
        prog="python -m validation.trusses", description=description(__doc__)
    )
    parser.add_argument(
        "--quick", action="store_true", help="smaller wire nets and fewer timed repeats"
    )
    args = parser.parse_args(argv)
    report = validate(quick=args.quick)
    print((OUT / "report.md").read_text())
    print(f"wrote {OUT}/report.md, report.json, wire_net_curve.png")
    return 0 if all(t["met"] for t in report["targets"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
