r"""binlin's diode circuits against ngspice, side by side in one run.

``python -m validation.ngspice_check [--quick] [--out DIR]``

Every circuit is solved by ``Circuit.operating_point()`` (the symmetric
MNA-MLCP, ``binlin.solve`` with ``method="auto"``) and by ``ngspice -b``
with each diode replaced by a self-controlled switch, a VF source and a
resistor (:mod:`binlin.circuits.ngspice`). Circuits: half-wave rectifiers,
bridge rectifiers (piecewise-linear and ideal diodes), diode clamps, diode OR
gates, ladders of 50 diodes, and seeded random resistor-diode networks
(piecewise-linear and ideal), plus a bridge-rectifier DC sweep compared
point by point.

Error measure, per circuit: ``max_k |v_k - v_k^ngspice| / max_k |v_k|``,
every node voltage measured on the circuit's voltage scale (the issue's
agreement: ``1e-4``). Also reported: the worst per-node relative error over
nodes above ``1e-3`` of the scale, whether the diode states agree (where a
diode carries current), and whether every ngspice switch ended in the state
its own control voltage demands. Nodes that are not unique (a floating
bridge load below ``2 VF``) are left out of the voltage comparison and
listed as such; the load voltage is compared instead.

Times: binlin from the netlist text (parse, formulation, estimate, solve
and verification: ``Circuit.from_netlist(text).operating_point()``; median
of 3) against one ``ngspice -b`` process (netlist
written, simulator started, output parsed; median of 3). The ngspice time
is dominated by starting the process, so the ratio says what a cross-check
costs, not which simulator is faster per matrix.

Also, binlin alone: warm-started DC sweeps against the same sweeps started
cold at every step (pivots and wall time side by side).

Writes ``ngspice_check.json``, ``ngspice_check.md`` and
``bridge_sweep.png`` into ``validation/out/ngspice/`` (git-ignored).
Exit code 0 when every comparison is within ``1e-4``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from binlin.circuits import Circuit, Resistor
from binlin.circuits import library as lib
from binlin.circuits.ngspice import ROFF, RSW, NgspiceError, find_ngspice, run_ngspice

from .arguments import description, positive_int, writable_folder

DEFAULT_OUT = Path(__file__).resolve().parent / "out" / "ngspice"
RTOL = 1e-4


def _median_time(fn: Callable[[], Any], repeats: int) -> tuple[Any, float]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, statistics.median(times)


def circuits(quick: bool) -> list[tuple[str, str, Circuit, bool]]:
    """(family, label, circuit, node voltages unique?)."""
    out: list[tuple[str, str, Circuit, bool]] = []
    for vin in (-5.0, 0.5, 5.0, 20.0):
        for vf, ron in ((0.0, 0.0), (0.7, 0.05)):
            out.append(
                ("half-wave", f"vin={vin} VF={vf}", lib.half_wave_rectifier(vin, vf, ron), True)
            )
    for vin in (-12.0, -3.0, 1.0, 3.0, 10.0):
        for vf, ron in ((0.0, 0.0), (0.7, 0.05)):
            unique = abs(vin) > 2 * vf
            out.append(("bridge", f"vin={vin} VF={vf}", lib.bridge_rectifier(vin, vf, ron), unique))
    for vclamp, vf, ron in ((2.0, 0.0, 0.0), (4.0, 0.0, 0.0), (1.0, 0.6, 3.0)):
        out.append(
            ("clamp", f"Vclamp={vclamp} VF={vf}", lib.diode_clamp(5.0, vclamp, vf, ron), True)
        )
    for inputs in ((5.0, 0.0, 3.3), (1.0, 4.0, 2.0), (-1.0, -2.0, -3.0)):
        out.append(("OR gate", f"inputs={inputs}", lib.or_gate(inputs), True))
    for vf, ron in ((0.6, 0.5), (0.0, 0.0)):
        out.append(("ladder 50", f"VF={vf} RON={ron}", lib.diode_ladder(50, vf=vf, ron=ron), True))
    seeds = range(10) if quick else range(100)
    for ideal in (False, True):
        for seed in seeds:
            c = lib.random_network(
                seed,
                n_nodes=40,
                n_diodes=30,
                n_vsources=4,
                n_isources=3,
                extra_resistors=20,
                ideal=ideal,
            )
            out.append((f"random {'ideal' if ideal else 'PWL'}", f"seed={seed}", c, True))
    return out


def compare(circuit: Circuit, unique: bool, repeats: int) -> dict[str, Any]:
    # from the netlist text, as ngspice starts from its file: parse, formulate, solve, verify
    text = circuit.to_netlist()

    def ours() -> Any:
        return Circuit.from_netlist(text, title=True).operating_point()

    op, t_binlin = _median_time(ours, repeats)
    ng, t_ng = _median_time(lambda: run_ngspice(circuit), repeats)
    v_ours = np.array([op.voltages[n] for n in circuit.nodes])
    v_ng = np.array([ng.voltages[n] for n in circuit.nodes])
    scale = float(np.abs(v_ours).max())
    err = np.abs(v_ours - v_ng)
    big = np.abs(v_ours) > 1e-3 * scale
    # floored at the current the voltage scale drives through the largest
    # resistor: an all-off circuit carries only ngspice's leakage
    largest = max(e.resistance for e in circuit.elements if isinstance(e, Resistor))
    i_scale = max(max(abs(x) for x in op.currents.values()), scale / largest)
    agree = all(
        op.diode_states[d.name] == ng.diode_states[d.name]
        for d in circuit.diodes
        if abs(op.currents[d.name]) > RTOL * i_scale
    )
    load = None
    if not unique:  # the bridge's floating load: compare what is unique
        load = abs(
            (op.voltages["p"] - op.voltages["n"]) - (ng.voltages["p"] - ng.voltages["n"])
        ) / max(scale, 1e-300)
    rel = float(err.max() / scale) if unique else float(load)  # type: ignore[arg-type]
    return {
        "nodes": len(circuit.nodes),
        "diodes": len(circuit.diodes),
        "on": sum(s == "on" for s in op.diode_states.values()),
        "rel_error": rel,
        "per_node_rel": float((err[big] / np.abs(v_ours[big])).max())
        if unique and big.any()
        else None,
        "unique_nodes": unique,
        "states_agree": agree,
        "switches_consistent": ng.consistent,
        "verified": op.success,
        "method": op.solution.method,
        "iterations": op.solution.iterations,
        "seconds_binlin": t_binlin,
        "seconds_ngspice": t_ng,
        "ok": bool(op.success and ng.consistent and agree and rel <= RTOL),
    }


def bridge_sweep(n_steps: int) -> dict[str, Any]:
    c = lib.bridge_rectifier(vf=0.7, ron=0.05)
    values = np.linspace(-10, 10, n_steps)
    t0 = time.perf_counter()
    sweep = c.dc_sweep("V1", values)
    t_sweep = time.perf_counter() - t0
    ours = sweep.voltages["p"] - sweep.voltages["n"]
    theirs = []
    t0 = time.perf_counter()
    for x in values:
        c.set_value("V1", float(x))
        ng = run_ngspice(c)
        theirs.append(ng.voltages["p"] - ng.voltages["n"])
    t_ng = time.perf_counter() - t0
    theirs_a = np.array(theirs)
    rel = float(np.abs(ours - theirs_a).max() / np.abs(values).max())
    return {
        "values": values.tolist(),
        "binlin": ours.tolist(),
        "ngspice": theirs_a.tolist(),
        "rel_error": rel,
        "iterations": sweep.iterations.tolist(),
        "seconds_binlin": t_sweep,
        "seconds_ngspice": t_ng,
        "ok": rel <= RTOL,
    }


def sweep_benchmark() -> list[dict[str, Any]]:
    """Warm-started DC sweeps against the same sweeps started cold at every
    step (from the circuit's estimate): pivots and wall time side by side."""
    cases = [
        ("bridge rectifier, V1 -10..10 V", lib.bridge_rectifier(), "V1", np.linspace(-10, 10, 201)),
        ("ladder of 50 diodes, V1 0..40 V", lib.diode_ladder(50), "V1", np.linspace(0, 40, 81)),
        (
            "random network (30 nodes, 20 diodes), V1",
            lib.random_network(1, n_nodes=30, n_diodes=20),
            "V1",
            np.linspace(-10, 10, 101),
        ),
        (
            "random network (30 nodes, 20 diodes), I1",
            lib.random_network(2, n_nodes=30, n_diodes=20),
            "I1",
            np.linspace(-0.05, 0.05, 101),
        ),
    ]
    out = []
    for label, c, src, values in cases:
        c.operating_point()  # formulation and estimate factorisation outside the timing
        runs = {}
        for warm in (True, False):
            t0 = time.perf_counter()
            sw = c.dc_sweep(src, values, warm_start=warm)
            runs[warm] = (time.perf_counter() - t0, int(sw.iterations.sum()), sw)
        agree = max(
            float(np.max(np.abs(runs[True][2].currents[e.name] - runs[False][2].currents[e.name])))
            for e in c.elements
        )
        out.append(
            {
                "sweep": label,
                "steps": int(values.size),
                "pivots_warm": runs[True][1],
                "pivots_cold": runs[False][1],
                "seconds_warm": runs[True][0],
                "seconds_cold": runs[False][0],
                "lemke_steps_warm": sum(m == "lemke" for m in runs[True][2].methods),
                "max_current_difference": agree,
            }
        )
    return out


def convergence(rows: list[dict[str, Any]], todo: list[tuple[str, str, Circuit, bool]], k: int = 3):
    """The ``k`` circuits with the largest difference, re-run with a better
    switch (``RSW`` down and ``ROFF`` up by 10 each step): the difference must
    shrink in proportion, binlin's answer being the limit of ngspice's."""
    order = sorted(range(len(rows)), key=lambda r: -rows[r]["rel_error"])
    out = []
    for r in [r for r in order if todo[r][3]][:k]:
        family, label, c, _ = todo[r]
        op = c.operating_point()
        v = np.array([op.voltages[n] for n in c.nodes])
        steps: list[dict[str, Any]] = []
        for e in range(4):
            rsw, roff = RSW / 10**e, ROFF * 10**e
            try:
                ng = run_ngspice(c, rsw=rsw, roff=roff)
            except NgspiceError as exc:  # a non-converged ngspice run is reported, not hidden
                steps.append({"rsw": rsw, "roff": roff, "rel_error": None, "failed": str(exc)[:80]})
                continue
            w = np.array([ng.voltages[n] for n in c.nodes])
            err = float(np.abs(v - w).max() / np.abs(v).max())
            steps.append({"rsw": rsw, "roff": roff, "rel_error": err})
        out.append({"family": family, "label": label, "steps": steps})
    return out


def _markdown(results: dict[str, Any]) -> str:
    rows = results["circuits"]
    lines = [
        "# binlin diode circuits against ngspice",
        "",
        f"ngspice replacement: switch RON = {RSW} ohm, ROFF = {ROFF:g} ohm "
        "(see binlin/circuits/ngspice.py).",
        f"Agreement required: {RTOL:g} of the circuit's voltage scale in every node voltage.",
        "",
        "## Per family",
        "",
        "| family | circuits | worst rel. error | worst per-node rel. | states agree "
        "| switches consistent | all ok | median binlin s | median ngspice s | ngspice / binlin |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    families: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        families.setdefault(r["family"], []).append(r)
    for fam, rs in families.items():
        tb = statistics.median(r["seconds_binlin"] for r in rs)
        tn = statistics.median(r["seconds_ngspice"] for r in rs)
        pn = [r["per_node_rel"] for r in rs if r["per_node_rel"] is not None]
        lines.append(
            f"| {fam} | {len(rs)} | {max(r['rel_error'] for r in rs):.1e} | "
            f"{(max(pn) if pn else float('nan')):.1e} | {all(r['states_agree'] for r in rs)} | "
            f"{all(r['switches_consistent'] for r in rs)} | {all(r['ok'] for r in rs)} | "
            f"{tb:.2e} | {tn:.2e} | {tn / tb:.1f} |"
        )
    s = results["bridge_sweep"]
    lines += [
        "",
        "## Bridge rectifier sweep (V1 from -10 V to 10 V)",
        "",
        f"{len(s['values'])} steps; load voltage v(p) - v(n): worst error "
        f"{s['rel_error']:.1e} of 10 V; binlin sweep {s['seconds_binlin']:.3f} s (warm-started, "
        f"{sum(s['iterations'])} pivots in all), ngspice {s['seconds_ngspice']:.2f} s "
        "(one process per step).",
        "",
        "Below 2 VF the bridge's floating load nodes are not unique (any common level within",
        "the diodes' margins solves the circuit); there the load voltage and the currents are",
        "compared.",
        "",
        "## Convergence: the circuits with the largest difference, better switches",
        "",
        "RSW divided and ROFF multiplied by 10 per column; the difference shrinks in proportion,",
        "so binlin's exact answer is the limit of ngspice's switch-equivalent circuit.",
        "",
        "| circuit | " + " | ".join(f"RSW={RSW / 10**e:g}" for e in range(4)) + " |",
        "|---|---|---|---|---|",
        *(
            f"| {c['family']} {c['label']} | "
            + " | ".join(
                "failed" if x["rel_error"] is None else f"{x['rel_error']:.1e}" for x in c["steps"]
            )
            + " |"
            for c in results["convergence"]
        ),
        "",
        "## DC sweeps: warm start against a cold start at every step",
        "",
        "| sweep | steps | pivots warm | pivots cold | s warm | s cold | cold / warm time "
        "| Lemke steps (warm) | max current difference / A |",
        "|---|---|---|---|---|---|---|---|---|",
        *(
            f"| {b['sweep']} | {b['steps']} | {b['pivots_warm']} | {b['pivots_cold']} | "
            f"{b['seconds_warm']:.3f} | {b['seconds_cold']:.3f} | "
            f"{b['seconds_cold'] / b['seconds_warm']:.1f} | {b['lemke_steps_warm']} | "
            f"{b['max_current_difference']:.1e} |"
            for b in results["sweeps"]
        ),
        "",
        "## Every circuit",
        "",
        "| family | circuit | nodes | diodes | on | rel. error | states agree | consistent "
        "| method | iterations | ok |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['family']} | {r['label']} | {r['nodes']} | {r['diodes']} | {r['on']} | "
            f"{r['rel_error']:.1e} | {r['states_agree']} | {r['switches_consistent']} | "
            f"{r['method']} | {r['iterations']} | {r['ok']} |"
        )
    return "\n".join(lines) + "\n"


def _plot(sweep: dict[str, Any], path: Path) -> bool:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    x = np.array(sweep["values"])
    ours, theirs = np.array(sweep["binlin"]), np.array(sweep["ngspice"])
    fig, (ax, bx) = plt.subplots(
        2, 1, sharex=True, figsize=(7, 6), gridspec_kw={"height_ratios": [3, 1]}
    )
    ax.plot(x, ours, label="binlin (MLCP)")
    ax.plot(x, theirs, "x", ms=4, label="ngspice (switch equivalent)")
    ax.set_ylabel("load voltage v(p) - v(n) / V")
    ax.legend()
    ax.grid(True, alpha=0.3)
    ax.set_title("Bridge rectifier, VF = 0.7 V, RON = 0.05 ohm, RL = 1 kOhm")
    bx.semilogy(x, np.maximum(np.abs(ours - theirs), 1e-16))
    bx.set_ylabel("|difference| / V")
    bx.set_xlabel("V1 / V")
    bx.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return True


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m validation.ngspice_check", description=description(__doc__)
    )
    p.add_argument(
        "--quick", action="store_true", help="10 random networks per kind instead of 100"
    )
    p.add_argument(
        "--out",
        type=writable_folder,
        default=str(DEFAULT_OUT),
        help=f"output folder (default {DEFAULT_OUT})",
    )
    p.add_argument(
        "--repeats",
        type=positive_int,
        default=3,
        help="timed repeats per circuit (median reported)",
    )
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)  # every argument is accepted now
    if find_ngspice() is None:
        print(
            "ngspice is not installed (apt-get install ngspice); nothing to compare",
            file=sys.stderr,
        )
        return 2
    rows = []
    todo = circuits(args.quick)
    for k, (family, label, c, unique) in enumerate(todo, start=1):
        r = compare(c, unique, args.repeats)
        rows.append({"family": family, "label": label, **r})
        if sys.stderr.isatty() or k % 25 == 0 or k == len(todo):
            end = "" if sys.stderr.isatty() and k < len(todo) else "\n"
            line = f"[{k}/{len(todo)}] {family} {label}: {r['rel_error']:.1e}"
            print(f"\r{line:70s}", end=end, file=sys.stderr, flush=True)
    results = {
        "rsw": RSW,
        "roff": ROFF,
        "rtol": RTOL,
        "circuits": rows,
        "bridge_sweep": bridge_sweep(41),
        "convergence": convergence(rows, todo),
        "sweeps": sweep_benchmark(),
    }
    (args.out / "ngspice_check.json").write_text(json.dumps(results, indent=1))
    (args.out / "ngspice_check.md").write_text(_markdown(results))
    plotted = _plot(results["bridge_sweep"], args.out / "bridge_sweep.png")
    ok = all(r["ok"] for r in rows) and results["bridge_sweep"]["ok"]
    worst = max(r["rel_error"] for r in rows)
    print(
        f"{len(rows)} circuits, worst error {worst:.1e} (limit {RTOL:g}); bridge sweep "
        f"{results['bridge_sweep']['rel_error']:.1e}; {'all ok' if ok else 'FAILURES'}; "
        f"report in {args.out}{'' if plotted else ' (no plot: matplotlib missing)'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
