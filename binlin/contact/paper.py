r"""The paper's worked example (section 7, Table 2, Figure 3): ``binlin paper``.

A contoured elastic body is pressed onto a rigid flat under three loads in
turn. The model is discretised over 300 zones and uses Johnson's strip
influence function (eq. 49). The paper's three regimes are built into the
contour:

* **nearly full contact** at ``F = 300`` kN/m,
* **mixed** contact, several separate regions, at ``F = 150`` kN/m,
* a **narrow band** at ``F = 30`` kN/m.

The paper gives neither the contour nor the modulus, so they are designed
here (:func:`paper_scene`): a body of length ``L = 0.3 m`` (zones of 1 mm),
effective modulus ``E* = 12 MPa`` (a stiff elastomer on a rigid flat), and
the separation

.. math::

    v(x) = h\,\left|\frac{2x}{L}\right|^{1.2} + b\,\sin^2\frac{6\pi x}{L},
    \qquad h = 20\ \text{mm},\ b = 1.5\ \text{mm}:

a crown that is sharp at the centre (so a small load closes only a narrow
band) and flat towards the ends (so a large one closes nearly everything),
carrying a waviness of wavelength 50 mm whose troughs close first at
intermediate loads (separate contact regions).

For each load the problem is solved by each of the paper's methods,
``resolve`` (section 2, eq. 5), ``storage`` (section 4, eqs. 16-25),
``schur`` (section 6, eq. 48), and by ``auto``, all from the paper's first
estimate (section 4.2) with the paper's rule of reversing every
mis-specified zone (``policy="block"``). The command checks that

1. every solution is certified and carries the load (``sum f = F``);
2. the iterations (the toggle set of every iteration) are identical for
   ``resolve``, ``storage`` and ``schur`` (section 7: "the process follows
   identical iterations regardless of solution method");
3. the approach ``D``, hence the stored energy ``U = F x D`` (eq. 26), falls
   at every iteration (section 5);
4. the three regimes appear,

prints the Table 2 analogue (time of each iteration and the total), and
writes ``table.md``, ``table.json`` and ``figure3.png`` (gap and pressure at
each iteration, one column per load) to the output folder. The exit status
is non-zero if a check fails.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..engine.factor import solve_active_set
from ..engine.kernel import ACTIVE, LOWER
from ..errors import ParameterError
from .scene import ContactResult, line_contact, reversal_trace

#: the command's help description: the module docstring's first line, as text
DESCRIPTION = "The paper's worked example (section 7, Table 2, Figure 3): binlin paper."

__all__ = [
    "paper_scene",
    "run_example",
    "iterates",
    "main",
    "PAPER_LOADS",
    "PAPER_METHODS",
    "PAPER_TABLE2",
    "PAPER_TABLE2_TOTALS",
]

#: the three loads of the paper's Table 2 (N/m)
PAPER_LOADS = (300e3, 150e3, 30e3)
#: the paper's three methods and the default
PAPER_METHODS = ("resolve", "storage", "schur", "auto")
#: the paper's Table 2: for each of :data:`PAPER_LOADS`, the time of each
#: iteration by the methods of sections 2, 4 and 6, as printed (the paper
#: gives no unit, nor the contour and modulus of its example)
PAPER_TABLE2: dict[float, dict[str, tuple[float, ...]]] = {
    300e3: {
        "resolve": (61.88, 60.60, 60.58),
        "storage": (14.49, 1.38, 0.66),
        "schur": (16.49, 0.12, 0.13),
    },
    150e3: {
        "resolve": (64.18, 64.18, 63.79, 61.27, 61.78, 61.38, 61.44),
        "storage": (7.54, 8.82, 3.59, 1.48, 1.00, 0.75, 0.67),
        "schur": (19.74, 0.32, 1.43, 2.20, 2.73, 3.04, 3.30),
    },
    30e3: {
        "resolve": (62.67, 62.02, 62.03, 62.24),
        "storage": (2.51, 0.70, 0.53, 0.54),
        "schur": (26.82, 11.20, 11.45, 11.65),
    },
}
#: the totals of Table 2 as printed (two differ from the sums of their rows:
#: 434.59 for 438.02, section 2 at 150; 61.11 for 61.12, section 6 at 30)
PAPER_TABLE2_TOTALS: dict[float, dict[str, float]] = {
    300e3: {"resolve": 183.06, "storage": 16.53, "schur": 16.74},
    150e3: {"resolve": 434.59, "storage": 23.85, "schur": 32.76},
    30e3: {"resolve": 248.96, "storage": 4.28, "schur": 61.11},
}
_SECTIONS = {"resolve": "section 2", "storage": "section 4", "schur": "section 6", "auto": "auto"}
#: the methods whose iterations the paper says are identical
_SAME_ITERATIONS = ("resolve", "storage", "schur")


def paper_scene(n: int = 300) -> tuple[np.ndarray, np.ndarray, float]:
    """Zone centres (m), initial separation (m) and ``E*`` (Pa) of the
    designed example (see the module docstring)."""
    L, h, b = 0.3, 0.02, 0.0015
    x = (np.arange(n) + 0.5) * (L / n) - L / 2
    v = h * np.abs(2 * x / L) ** 1.2 + b * np.sin(6 * np.pi * x / L) ** 2
    return x, v - v.min(), 12e6


def iterates(result: ContactResult) -> list[dict[str, np.ndarray]]:
    """Pressure and gap at every iteration of a solve, recomputed from the
    branch choice of each iteration (the trace records the toggle sets).

    Iteration 0 of the returned list is the initial separation (the bodies
    at first contact, no force), as in the paper's Figure 3; entry ``k`` is
    the iterate after the ``k``-th solve.

    Parameters
    ----------
    result : ContactResult
        A load-controlled line contact solved by reversals of zones (any
        method but ``"lemke"``, and no fallback to Lemke's pivots or the
        exhaustive search, whose records are not branch choices).

    Returns
    -------
    list of dict
        ``"pressure"`` (Pa) and ``"gap"`` (m) over the zones, per iterate.

    Raises
    ------
    ParameterError
        For a ``result`` that is not a :class:`ContactResult` or whose
        trace holds iterations that are not reversals of zones.
    """
    if not isinstance(result, ContactResult):
        raise ParameterError(f"result: expected a ContactResult, got {type(result).__name__}")
    if not reversal_trace(result.solution.trace):
        rules = sorted({r.rule for r in result.solution.trace})
        raise ParameterError(
            f"result: its trace holds {rules} records, not only reversals of zones "
            "(the paper's iterations), so its iterates are not branch choices; solve "
            "with method='resolve', 'storage', 'schur' or 'factor'"
        )
    problem, n = result.problem, result.n_zones
    dx = float(result.x[1] - result.x[0])
    out = [{"pressure": np.zeros(n), "gap": problem.q[:n] * result.length_scale}]
    state = np.full(problem.n, LOWER, dtype=np.int8)
    state[problem.free] = ACTIVE
    for record in result.solution.trace:
        toggled = record.toggled[record.toggled < n]
        if record.rule == "init":
            state[toggled] = ACTIVE
        else:
            state[toggled] = np.where(state[toggled] == ACTIVE, LOWER, ACTIVE)
        z, w = solve_active_set(problem, state)
        out.append(
            {"pressure": z[:n] * result.force_scale / dx, "gap": w[:n] * result.length_scale}
        )
    return out


def _toggle_sets(result: ContactResult) -> list[list[int]]:
    return [sorted(int(i) for i in r.toggled) for r in result.solution.trace]


def _solve(x, v, E_star, F, method, repeat):
    best = None
    for _ in range(repeat):
        r = line_contact(
            x, v, E_star, F, operator="dense", reduce=False, method=method, policy="block"
        )
        if best is None:
            best, times = r, np.array([t.seconds for t in r.solution.trace])
        else:
            times = np.minimum(times, [t.seconds for t in r.solution.trace])
    return best, times


def run_example(
    n: int = 300,
    loads: tuple[float, ...] = PAPER_LOADS,
    methods: tuple[str, ...] = PAPER_METHODS,
    repeat: int = 3,
) -> dict[str, Any]:
    """Solve the example for every load and method; return the report.

    Per-iteration times are the minimum over ``repeat`` identical solves
    (the iterations themselves do not change between repeats).
    """
    x, v, E_star = paper_scene(n)
    cases: list[dict[str, Any]] = []
    for F in loads:
        runs: dict[str, Any] = {}
        results: dict[str, ContactResult] = {}
        for m in methods:
            r, times = _solve(x, v, E_star, F, m, repeat)
            results[m] = r
            energy = r.energy_history
            runs[m] = {
                "kernel": r.solution.method,
                "success": bool(r.success),
                "iterations": len(times),
                "seconds_per_iteration": times.tolist(),
                "seconds_iterations_total": float(times.sum()),
                "toggle_sets": _toggle_sets(r),
                "approach_per_iteration_m": (energy / F).tolist(),
                "energy_per_iteration_J_per_m": energy.tolist(),
                "energy_fell": r.energy_fell,
                "force_balance_error": r.force_balance_error,
                "certificate_max_relative": r.solution.certificate.max_relative,
            }
        ref = results[methods[0]]
        same = [m for m in _SAME_ITERATIONS if m in runs]
        identical = all(runs[m]["toggle_sets"] == runs[same[0]]["toggle_sets"] for m in same)
        auto_same = (
            "auto" in runs and same and runs["auto"]["toggle_sets"] == runs[same[0]]["toggle_sets"]
        )
        table2 = PAPER_TABLE2.get(F)
        cases.append(
            {
                "load_N_per_m": F,
                "paper_table2": None
                if table2 is None
                else {
                    "iterations": len(table2["resolve"]),
                    "times_as_printed": {m: list(t) for m, t in table2.items()},
                    "totals_as_printed": PAPER_TABLE2_TOTALS[F],
                },
                "zones_in_contact": int(ref.in_contact.sum()),
                "contact_fraction": float(ref.in_contact.mean()),
                "contact_regions": len(ref.contact_regions),
                "approach_m": ref.approach,
                "peak_pressure_Pa": ref.peak_pressure,
                "identical_iterations": bool(identical),
                "auto_identical": bool(auto_same),
                "methods": runs,
                "_result": ref,
            }
        )
    regimes = _regimes(cases)
    checks = {
        "all_certified_and_balanced": all(
            r["success"] and r["force_balance_error"] <= 1e-9
            for c in cases
            for r in c["methods"].values()
        ),
        "identical_iterations_resolve_storage_schur": all(c["identical_iterations"] for c in cases),
        "energy_fell_every_iteration": all(
            r["energy_fell"] is True for c in cases for r in c["methods"].values()
        ),
        "three_regimes_appear": all(regimes.values()) if len(loads) == 3 else True,
    }
    return {
        "scene": {
            "zones": n,
            "length_m": 0.3,
            "E_star_Pa": E_star,
            "contour": "v = 0.02 |2x/L|^1.2 + 0.0015 sin^2(6 pi x / L) (m)",
            "influence": "Johnson strip, eq. 49 (datum: reference radius = L)",
            "policy": "block (the paper's rule: reverse every mis-specified zone)",
            "initial_estimate": "section 4.2: v < (F/N) W 1, datum-invariant",
        },
        "cases": cases,
        "regimes": regimes,
        "checks": checks,
        "ok": all(checks.values()),
        "paper_comparison": _comparison(cases),
    }


def _comparison(cases: list[dict[str, Any]]) -> str:
    """How the iteration counts compare with the paper's Table 2, in words."""
    pairs = [
        (c["methods"][next(iter(c["methods"]))]["iterations"], c["paper_table2"]["iterations"])
        for c in cases
        if c["paper_table2"] is not None
    ]
    if not pairs:
        return "no load of the paper's Table 2 was solved"
    ours = " / ".join(str(a) for a, _ in pairs)
    theirs = " / ".join(str(b) for _, b in pairs)
    verdict = (
        "the same"
        if all(a == b for a, b in pairs)
        else "they differ: the paper gives neither its contour nor its modulus, so this "
        "scene is designed to show its three regimes, not to reproduce its iterations"
    )
    return (
        f"iterations (solves, the first estimate included) per load: binlin {ours}, "
        f"the paper's Table 2 {theirs}; {verdict}. The paper's times are as printed "
        "(no unit given), binlin's in ms on this machine"
    )


def _regimes(cases: list[dict[str, Any]]) -> dict[str, bool]:
    if len(cases) != 3:
        return {}
    full, mixed, narrow = cases
    return {
        "nearly_full": full["contact_fraction"] >= 0.9,
        "mixed_several_regions": mixed["contact_regions"] >= 3,
        "narrow_band": narrow["contact_regions"] == 1 and narrow["contact_fraction"] <= 0.2,
    }


def _table_rows(report: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    methods = list(report["cases"][0]["methods"])
    header = ["load (kN/m)", "iteration"] + [f"{m} ({_SECTIONS.get(m, m)}) ms" for m in methods]
    rows = []
    for c in report["cases"]:
        k = max(c["methods"][m]["iterations"] for m in methods)
        for i in range(k):
            cells = [f"{c['load_N_per_m'] / 1e3:g}" if i == 0 else "", str(i + 1)]
            for m in methods:
                t = c["methods"][m]["seconds_per_iteration"]
                cells.append(f"{1e3 * t[i]:.3f}" if i < len(t) else "")
            rows.append(cells)
        rows.append(
            ["", "total"]
            + [f"= {1e3 * c['methods'][m]['seconds_iterations_total']:.3f}" for m in methods]
        )
        rows.append(["", "iterations"] + [str(c["methods"][m]["iterations"]) for m in methods])
        paper = c["paper_table2"]
        if paper is not None:  # the paper's rows, for its three methods
            printed = paper["totals_as_printed"]
            rows.append(
                ["", "Table 2: iterations"]
                + [str(paper["iterations"]) if m in printed else "" for m in methods]
            )
            rows.append(
                ["", "Table 2: total"]
                + [f"= {printed[m]:.2f}" if m in printed else "" for m in methods]
            )
    return header, rows


def _markdown(report: dict[str, Any]) -> str:
    header, rows = _table_rows(report)
    lines = [
        "# The paper's worked example (section 7): Table 2 analogue",
        "",
        f"Scene: {report['scene']['zones']} zones, {report['scene']['contour']}, "
        f"E* = {report['scene']['E_star_Pa'] / 1e6:g} MPa, {report['scene']['influence']}; "
        f"policy {report['scene']['policy']}.",
        "",
        "Time of each iteration (ms; minimum over repeats), with the paper's Table 2 "
        "iteration counts and totals (as printed, no unit given):",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines += [
        "",
        "| load (kN/m) | zones in contact | regions | iterations | the paper's (Table 2) "
        "| identical iterations | D falls |",
    ]
    lines += ["|---|---|---|---|---|---|---|"]
    for c in report["cases"]:
        its = c["methods"][next(iter(c["methods"]))]["iterations"]
        paper = c["paper_table2"]
        lines.append(
            f"| {c['load_N_per_m'] / 1e3:g} | {c['zones_in_contact']} | "
            f"{c['contact_regions']} | {its} | "
            f"{'-' if paper is None else paper['iterations']} | "
            f"{'yes' if c['identical_iterations'] else 'NO'} | {_fell(c)} |"
        )
    lines += ["", report["paper_comparison"] + ".", ""]
    lines += ["Checks:", ""]
    lines += [f"- {name}: {'pass' if ok else 'FAIL'}" for name, ok in report["checks"].items()]
    return "\n".join(lines) + "\n"


def _fell(case: dict[str, Any]) -> str:
    """Whether ``D`` fell at every iteration of every method of ``case``:
    "n/a" when some method's iterates were not the paper's reversal
    iterations (:func:`~binlin.contact.scene.reversal_energy_fell`)."""
    fell = [r["energy_fell"] for r in case["methods"].values()]
    if any(f is False for f in fell):
        return "NO"
    return "yes" if all(fell) else "n/a"


def _figure(report: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = report["cases"]
    fig, axes = plt.subplots(
        2, len(cases), figsize=(4.2 * len(cases), 6.5), sharex=True, squeeze=False
    )
    for j, c in enumerate(cases):
        r: ContactResult = c["_result"]
        steps = iterates(r)
        colors = plt.cm.viridis(np.linspace(0, 0.9, len(steps)))
        xmm = r.x * 1e3
        for k, (s, col) in enumerate(zip(steps, colors, strict=True)):
            axes[0, j].plot(xmm, s["gap"] * 1e3, color=col, lw=1.2, label=f"iteration {k}")
            if k:
                axes[1, j].plot(xmm, s["pressure"] / 1e6, color=col, lw=1.2, label=f"iteration {k}")
        label = "abc"[j] if j < 3 else str(j)
        axes[0, j].set_title(f"{label}) F = {c['load_N_per_m'] / 1e3:g} kN/m")
        axes[0, j].set_ylabel("gap d (mm)")
        axes[1, j].set_ylabel("pressure (MPa)")
        axes[1, j].set_xlabel("x (mm)")
        axes[1, j].axhline(0.0, color="k", lw=0.5)
        axes[0, j].legend(fontsize=7)
    fig.suptitle("Gap and pressure at each iteration (iteration 0: separation at first contact)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _print_table(report: dict[str, Any]) -> None:
    header, rows = _table_rows(report)
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    print("  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True)))
    for r in rows:
        print("  ".join(cell.rjust(w) for cell, w in zip(r, widths, strict=True)))


def _one_blas_thread() -> tuple[contextlib.AbstractContextManager, str]:
    """Run the timings on one BLAS thread, as the paper's were: on a busy
    machine a threaded BLAS on 300 x 300 blocks spends its time contending
    for cores (measured here: 45 s against 3 s for the whole command).
    :func:`binlin.solve` does so of itself (:mod:`binlin.engine.threads`)
    but gives large factorisations the threads back; this holds the whole
    command, problem set-up included, on one thread and says so in the
    report. An explicit ``OPENBLAS_NUM_THREADS`` (or ``OMP_NUM_THREADS``)
    is respected."""
    if any(v in os.environ for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")):
        return contextlib.nullcontext(), "BLAS threads as set in the environment"
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas"), "BLAS threads: 1 (threadpoolctl)"


#: the files the command writes into its output folder
_OUTPUTS = ("table.md", "table.json", "figure3.png")


def _unusable_folder(out: Path, names: tuple[str, ...]) -> str:
    """Create the output folder ``out``; what is wrong with it if it cannot
    be created or written into, or holds a folder under one of the file
    ``names`` to write, else ``""``."""
    if out.exists() and not out.is_dir():
        return "exists and is not a folder"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"cannot be created ({exc.strerror or exc})"
    # a file actually written: permission bits do not tell (root, /proc)
    try:
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        return f"cannot be written into ({exc.strerror or exc})"
    taken = [name for name in names if (out / name).is_dir()]
    if taken:
        return f"holds folders named as the files it is to receive: {', '.join(taken)}"
    return ""


def main(argv: list[str] | None = None, prog: str = "python -m binlin.contact.paper") -> int:
    """``binlin paper [--out DIR] [--no-plot] [--repeat N]``: reproduce the
    paper's section 7.

    Parameters
    ----------
    argv : list of str, optional
        The command-line arguments (default ``sys.argv[1:]``).
    prog : str, optional
        The command's name in its usage and error lines: ``binlin paper``
        gives its own.

    Returns
    -------
    int
        The exit code: 0 only if every check passes, 1 otherwise, 2 for an
        unusable ``--out`` folder or an output file that cannot be written
        (2, through ``SystemExit``, for a bad argument).
    """
    parser = argparse.ArgumentParser(prog=prog, description=DESCRIPTION)
    parser.add_argument("--out", default="out/paper", help="output folder (default out/paper)")
    parser.add_argument("--no-plot", action="store_true", help="do not write figure3.png")
    parser.add_argument("--repeat", type=int, default=3, help="timed repeats per solve (default 3)")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    if not args.out:  # Path("") is the current folder
        parser.error("--out must name a folder (. for the current one)")
    out = Path(args.out)
    names = _OUTPUTS[:2] if args.no_plot else _OUTPUTS
    problem = _unusable_folder(out, names)
    if problem:  # found now, not after the minutes of the run
        print(f"{prog}: error: --out: {out} {problem}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    limiter, threads_note = _one_blas_thread()
    with limiter:
        report = run_example(repeat=args.repeat)

    print(
        f"binlin paper: Allwood's section 7 example, {report['scene']['zones']} zones, three loads"
    )
    print(threads_note)
    _print_table(report)
    print(report["paper_comparison"])
    for c in report["cases"]:
        print(
            f"F = {c['load_N_per_m'] / 1e3:g} kN/m: {c['zones_in_contact']} zones in contact in "
            f"{c['contact_regions']} region(s); iterations identical across resolve/storage/schur: "
            f"{'yes' if c['identical_iterations'] else 'NO'}; D falls every iteration: "
            f"{_fell(c)}"
        )
    for name, ok in report["checks"].items():
        print(f"check {name}: {'pass' if ok else 'FAIL'}")

    public = {k: v for k, v in report.items() if k != "cases"}
    public["blas_threads"] = threads_note
    public["cases"] = [{k: v for k, v in c.items() if k != "_result"} for c in report["cases"]]
    texts = {_OUTPUTS[0]: _markdown(report), _OUTPUTS[1]: json.dumps(public, indent=2)}
    written: list[Path] = []
    target = out
    try:  # the folder was usable at the start; a disk can fill up since
        for name, text in texts.items():
            target = out / name
            target.write_text(text, encoding="utf-8")
            written.append(target)
        if not args.no_plot:
            target = out / _OUTPUTS[2]
            try:
                _figure(report, target)
                written.append(target)
            except ImportError:
                print("figure skipped: matplotlib is not installed (pip install 'binlin[plot]')")
    except OSError as exc:  # a full disk's error names no file
        print(
            f"{prog}: error: {target} cannot be written ({exc.strerror or exc}); "
            f"wrote {', '.join(str(p) for p in written) or 'nothing'}",
            file=sys.stderr,
        )
        return 2
    print("wrote " + ", ".join(str(p) for p in written) + f" in {time.perf_counter() - t0:.1f} s")
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
