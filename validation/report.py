r"""The validation report: Markdown, JSON beside it, PNG plots.

:func:`write_report` takes the results of the three parts (the cross-check
suite, speed against error, the hard cases; any may be absent) and writes
into one folder

* ``report.md``: the headline numbers first, then one section per part;
* ``report.json``: every number the Markdown shows, and more;
* ``energy.png``: the stored energy ``U`` (eq. 26) per iteration, one panel
  per case that has it, markers by pivot rule, covered cases marked;
* ``objective.png``: the QP objective per iterate (symmetric cases);
* ``speed_error.png``: time against error, log axes, one panel per family,
  one marker per configuration;
* ``storage_updates.png``: storage-matrix error against the number of
  in-place updates; ``conditioning.png``: error against ``cond(W)``.

Plots need matplotlib (the ``plot`` extra); without it the Markdown and
JSON are still written and the report says the plots are missing.

:func:`assess` judges every binlin answer of the results: the report's
headline lists what it finds wrong or unsettled, and ``python -m
validation`` exits 1 when anything is wrong.
"""

from __future__ import annotations

import inspect
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .speed_error import ACCURACY, REFERENCE_ROW
from .suite import QP_ACCEPT

__all__ = ["write_report", "markdown", "plots", "assess"]

_RULE_MARKERS = {"init": "s", "block": "o", "single": "^", "polish": "D", "lemke": "x"}


def _fmt(x: Any, spec: str = ".1e") -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, float):
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf"
        return format(x, spec)
    return str(x)


def _load(meta: dict[str, Any], when: str) -> str:
    la = meta.get(f"load_average_{when}")
    return "-" if not la else ", ".join(f"{x:.1f}" for x in la)


def _table(headers: list[str], rows: list[list[Any]]) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for r in rows:
        out.append(
            "| "
            + " | ".join(_fmt(c) if not isinstance(c, str) else c.replace("|", "/") for c in r)
            + " |"
        )
    return "\n".join(out)


class _Notes:
    """Texts too long for a table cell (why a peer did not apply, an error
    message): the cell shows the start and a note number, and the whole
    text follows the table, once however many cells share it."""

    def __init__(self) -> None:
        self.texts: list[str] = []

    def cell(self, text: Any, limit: int = 50) -> str:
        """``text`` as a cell, cut at ``limit`` characters with a note."""
        text = " ".join(str(text).split())  # a note is one line
        if len(text) <= limit:
            return text
        if text not in self.texts:
            self.texts.append(text)
        return f"{text[:limit].rstrip()}... [{self.texts.index(text) + 1}]"

    def lines(self) -> list[str]:
        """The notes, as Markdown lines to put after the table."""
        return ["", *(f"* [{k}] {t}" for k, t in enumerate(self.texts, 1))] if self.texts else []


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    return str(o)


def _clean(o: Any) -> Any:
    """JSON cannot hold inf/nan: write them as strings."""
    if isinstance(o, float) and not math.isfinite(o):
        return str(o)
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    return o


# -- Markdown ------------------------------------------------------------------------


def _speed_headline(speed: dict[str, Any]) -> list[str]:
    h = speed.get("headline") or {}
    if not h.get("available"):
        why = (
            f"binlin's default did not run at n = {h['size']}"
            if "size" in h
            else "no contact problem ran"
        )
        return [f"Contact problems (speed against error): {why}, so no headline numbers.", ""]
    note = ""
    if h["size"] != h.get("target_size", h["size"]):
        note = f"; the largest size run, the issue states its targets at n = {h['target_size']}"
    out = [f"Contact problems at n = {h['size']} (speed against error{note}):", ""]
    out.append(
        f"* binlin default: {h['binlin_seconds'] * 1e3:.1f} ms, error {h['binlin_error']:.1e} "
        f"(target < 1e-12: {'met' if h['binlin_error_ok'] else 'NOT met'})"
    )
    if h.get("peer"):
        out.append(
            f"* fastest peer reaching 1e-9: {h['peer']}, {h['peer_seconds'] * 1e3:.1f} ms, "
            f"error {h['peer_error']:.1e}"
        )
        met = "met" if h["ratio_ok"] else "NOT met"
        out.append(f"* ratio: **{h['ratio']:.1f}x** (target >= 50x: {met})")
    else:
        out.append("* no QP peer reached 1e-9 relative error at this size")
    best = {e["config"]: e for e in speed["summary"] if e["family"].startswith("contact")}
    b = best.get("binlin default")
    if b:
        out.append(
            f"* binlin default success rate (contact family): "
            f"{b['success_1e-06']:.0%} at 1e-6, "
            f"{b['success_1e-09']:.0%} at 1e-9"
        )
    return out


def _headline_md(results: dict[str, Any]) -> list[str]:
    out = ["## Headline", ""]
    if results.get("speed"):
        out += _speed_headline(results["speed"])
    suite = results.get("suite")
    if suite:
        cases = [c for c in suite["cases"] if "binlin" in c]
        solved = sum(1 for c in cases if c["binlin"].get("success"))
        covered = [c for c in cases if c.get("covered") and "energy" in c]
        viol = [c["name"] for c in covered if _violated(c)]
        counter = [c["name"] for c in covered if _counterexample(c) and not _violated(c)]
        out.append(
            f"* cross-check suite: {solved}/{len(cases)} problems verified by binlin; energy "
            "theorem "
            f"covers {len(covered)}, violated in {len(viol)}"
            + (f" ({', '.join(viol)})" if viol else "")
            + (
                f"; counterexamples to the paper's claim (its own iteration, replayed) in "
                f"{len(counter)} ({', '.join(counter)})"
                if counter
                else ""
            )
            + (
                f"; {len(suite['unavailable'])} "
                f"source{'s' if len(suite['unavailable']) != 1 else ''} not available "
                "(see the cross-checks)"
                if suite["unavailable"]
                else ""
            )
        )
    hard = results.get("hard")
    if hard:
        bad = [h["title"] for h in hard if not h["ok"]]
        out.append(
            f"* hard cases: {len(hard) - len(bad)}/{len(hard)} correct"
            + (f"; NOT: {', '.join(bad)}" if bad else "")
        )
    verdict = assess(results)
    if verdict["wrong"]:
        out.append(f"* **{len(verdict['wrong'])} binlin answer(s) NOT correct** (exit code 1):")
        out += [f"  * {w}" for w in verdict["wrong"]]
    else:
        out.append("* every binlin answer in the report is correct")
    if verdict["unsettled"]:
        out.append(
            "* unsettled (binlin found no solution, and no solution is known, none was "
            "verified from a QP peer, and none is proved impossible; not counted as wrong):"
        )
        out += [f"  * {u}" for u in verdict["unsettled"]]
    return out + [""]


def assess(results: dict[str, Any]) -> dict[str, list[str]]:
    """Every binlin answer of the report, judged.

    Returns ``{"wrong": [...], "unsettled": [...]}``, one line per finding.
    Wrong:

    * a cross-check that crashed, or binlin's default solve raising;
    * a binlin success whose ``z`` is off the known (planted or closed-form)
      solution by more than :data:`~validation.speed_error.ACCURACY`, or
      whose ``w`` is off the best QP answer's by more than
      :data:`~validation.suite.QP_ACCEPT` (``z`` need not be unique, ``w``
      of a convex QP is);
    * a binlin failure on a problem with a solution: a known one, or a QP
      peer's answer that the peer claims and binlin's certificate passes;
    * a rise of the stored energy where the section 5 theorem covers the
      case (default solve or either pure policy) that the paper's own
      iteration, replayed from the original data, does not make (a rise it
      makes too is a counterexample to the paper's claim: reported, not
      counted);
    * a speed-part run of binlin that raised or timed out, did not claim
      success, or is off the reference by more than ``ACCURACY``; a speed
      problem whose reference could not be computed (it is binlin's
      verified answer, refined);
    * a hard case not correct.

    Unsettled: a binlin failure on a problem nobody has shown to have a
    solution or to have none (no known solution, no verified QP answer, no
    Farkas certificate): said in the report, not counted as wrong.
    """
    wrong: list[str] = []
    unsettled: list[str] = []
    for c in (results.get("suite") or {}).get("cases", []):
        where = f"cross-check {c['name']}"
        if "crash" in c:
            wrong.append(f"{where}: the cross-check crashed")
            continue
        b = c["binlin"]
        if "error" in b:
            wrong.append(f"{where}: binlin raised {b['error']}")
            continue
        if b["success"]:
            if b.get("err_known_z", 0.0) > ACCURACY:
                wrong.append(f"{where}: error {b['err_known_z']:.1e} against the known solution")
            best = next((q for q in c["qp"] if q["peer"] == c.get("qp_best")), None)
            if best is not None and best["err_w"] > QP_ACCEPT:
                wrong.append(f"{where}: w off {best['peer']}'s by {best['err_w']:.1e}")
        elif c.get("known") or any(q.get("verified") for q in c["qp"]):
            source = "a known one" if c.get("known") else "a QP peer's, verified"
            wrong.append(f"{where}: binlin {b['status']} on a problem with a solution ({source})")
        elif not b.get("proved_infeasible"):
            unsettled.append(f"{c['name']}: binlin {b['status']}")
        if "energy" in c and _violated(c):
            wrong.append(f"{where}: the stored energy rose where the section 5 theorem covers it")
    for r in (results.get("speed") or {}).get("runs", []):
        where = f"speed {r['family']} n={r.get('size')} {r['config']}"
        if r["config"] == REFERENCE_ROW:
            wrong.append(f"{where}: {r['error']}")
        elif r.get("kind") != "binlin" or "skipped" in r:
            continue
        elif "error" in r:
            wrong.append(f"{where}: {r['error']}")
        elif not r["claimed"]:
            wrong.append(f"{where}: no success claimed ({r['status']})")
        elif not r["err_z"] <= ACCURACY:
            wrong.append(f"{where}: error {r['err_z']:.1e} against the reference")
    wrong += [
        f"hard case {h['title']}: not correct" for h in results.get("hard", []) if not h["ok"]
    ]
    return {"wrong": wrong, "unsettled": unsettled}


def _policy_cell(rec: dict[str, Any] | None, notes: _Notes) -> str:
    if not rec:
        return "-"
    if "error" in rec:
        return notes.cell(rec["error"], 40)
    return f"{rec['steps']} steps, {rec['rises']} rises"


def _any_run(case: dict[str, Any], verdict: str) -> bool:
    """Whether the energy analysis of the default solve or of either pure
    policy says ``verdict`` (:func:`validation.suite.energy_analysis`)."""
    runs = [case["energy"], *case.get("energy_by_policy", {}).values()]
    return any(r.get(verdict) for r in runs)


def _violated(case: dict[str, Any]) -> bool:
    """A covered case whose energy rose where the paper's own iteration
    does not (binlin's doing)."""
    return _any_run(case, "theorem_violated")


def _counterexample(case: dict[str, Any]) -> bool:
    """A covered case whose energy rose where the paper's own iteration,
    replayed, rises too."""
    return _any_run(case, "counterexample")


def _suite_md(suite: dict[str, Any]) -> list[str]:
    out = [
        "## Cross-checks against the energy QP",
        "",
        "binlin's default solve against each QP peer at its accurate settings. `err z` and "
        "`err w` are "
        "binlin's relative errors against the best QP answer (smallest certificate violation); "
        "`known` against a planted or closed-form solution. `kernels` lists every kernel's "
        "iteration count under the safeguarded paper rule and whether it followed the same "
        "iterations as the section 2 method (`*`: it did not).",
        "",
    ]
    rows = []
    notes = _Notes()
    for c in suite["cases"]:
        if "crash" in c:
            rows.append([c["name"], c["family"], "-", "CRASH", "-", "-", "-", "-", "-", "-"])
            continue
        b = c["binlin"]
        best = next((q for q in c["qp"] if q.get("peer") == c.get("qp_best")), None)
        kern = ", ".join(
            f"{k}:{v['iterations']}{'' if v.get('same_iterations', True) else '*'}"
            if v.get("success")
            else f"{k}:{v.get('status', 'error')}"
            for k, v in c["kernels"].items()
        )
        rows.append(
            [
                c["name"],
                c["family"],
                c["n"],
                b.get("status") or notes.cell(b.get("error", ""), 60),
                b.get("iterations"),
                b.get("certificate"),
                b.get("err_known_z"),
                best["err_z"] if best else notes.cell(c["qp_reason"] or "no peer solved"),
                best["err_w"] if best else None,
                kern or "-",
            ]
        )
    out.append(
        _table(
            [
                "case",
                "family",
                "n",
                "status",
                "its",
                "certificate",
                "err known",
                "err z vs QP",
                "err w vs QP",
                "kernels (its, * = different path; or status)",
            ],
            rows,
        )
    )
    out += notes.lines()
    out += [
        "",
        "### QP peers",
        "",
        "Each peer's own status and its error against binlin's verified answer.",
        "",
    ]
    rows = []
    notes = _Notes()
    for c in suite["cases"]:
        for q in c.get("qp", []):
            rows.append(
                [
                    c["name"],
                    q["peer"],
                    notes.cell(q.get("status", q.get("error", ""))),
                    q.get("err_z"),
                    q.get("certificate"),
                    q.get("seconds"),
                ]
            )
    out.append(
        _table(["case", "peer", "status", "err z", "certificate", "seconds"], rows)
        if rows
        else "(none)"
    )
    out += notes.lines()
    if suite["unavailable"]:
        out += ["", "### Not available", ""]
        out += [
            f"* **{u['name']}** ({u['family']}): not available: {u['reason']}"
            for u in suite["unavailable"]
        ]
    out += [
        "",
        "## Energy at every iteration",
        "",
        "The stored energy U = sum over equality rows of q_i z_i (eq. 26: F x D for contact) "
        "of each "
        "iterate in `solution.trace`. The section 5 theorem covers the contact form with a "
        "symmetric "
        "positive definite W whose influence decays from the diagonal; where it does, U must "
        "fall at "
        "every step, whatever the pivot rule. Steps are counted per rule (block = the paper's "
        "rule, "
        "single = the safeguard's pivot, polish = the restart after the final re-solve); "
        "`all block` and `all single` re-solve with only that rule, so both kinds of step "
        "are checked. See "
        "`energy.png`.",
        "",
    ]
    rows = []
    notes = _Notes()
    for c in suite["cases"]:
        e = c.get("energy")
        if not e or not e.get("history"):
            continue
        by = "; ".join(
            f"{r}: {v['falls']} falls, {v['rises']} rises, {v['flat']} flat"
            for r, v in e["by_rule"].items()
        )
        rows.append(
            [
                c["name"],
                "yes" if c["covered"] else "no",
                notes.cell(c["coverage"], 70),
                e["verdict"],
                by or "-",
                _policy_cell(c.get("energy_by_policy", {}).get("block"), notes),
                _policy_cell(c.get("energy_by_policy", {}).get("single"), notes),
                "**VIOLATED**"
                if _violated(c)
                else "counterexample (the paper's iteration rises)"
                if _counterexample(c)
                else "holds"
                if c["covered"]
                else "n/a",
            ]
        )
    out.append(
        _table(
            [
                "case",
                "covered",
                "why",
                "U (default)",
                "per rule",
                "all block",
                "all single",
                "theorem",
            ],
            rows,
        )
        if rows
        else "(no case with an equality row)"
    )
    out += notes.lines()
    out += [
        "",
        "## QP objective of the iterates",
        "",
        "1/2 z'Mz + q'z at each iterate (symmetric M). The iterates are infeasible until the "
        "last, so "
        "this need not fall; it is reported, not asserted. `final vs QP` is the relative gap "
        "between "
        "the last iterate's objective and the best QP peer's optimum. See `objective.png`.",
        "",
    ]
    rows = []
    for c in suite["cases"]:
        o = c.get("objective")
        if not o or not o.get("history"):
            continue
        rows.append([c["name"], o["verdict"], o.get("falls"), o.get("rises"), o.get("final_vs_qp")])
    out.append(
        _table(["case", "objective", "falls", "rises", "final vs QP"], rows) if rows else "(none)"
    )
    return out + [""]


def _failed(entry: dict[str, Any]) -> str:
    """How many of a summary entry's runs ran but did not claim success."""
    k = entry["ran"] - entry.get("claimed", entry["ran"])
    return f" ({k} failed)" if k else ""


def _speed_md(speed: dict[str, Any]) -> list[str]:
    out = [
        "## Speed against error",
        "",
        "Median wall time (warm-up excluded) and relative error ||z - z_ref||/||z_ref|| "
        "against the "
        "refined reference, for every configuration, family and size, in one run. Summary as in "
        "qpbenchmark: shifted geometric means over every size (time shift 1 ms, error shift "
        "1e-17; a skipped or failed run, one that did not claim success included, counts at "
        "the time budget and error 1), each also as a factor of the best (the ratio of the two "
        "means), and success rates (error <= 1e-6, <= 1e-9). See "
        "`speed_error.png`.",
        "",
    ]
    rows = [
        [
            e["family"],
            e["config"],
            f"{e['ran']}/{e['instances']}" + _failed(e),
            e["sgm_time"],
            e["time_factor"],
            e["sgm_error"],
            e["error_factor"],
            f"{e['success_1e-06']:.0%}",
            f"{e['success_1e-09']:.0%}",
        ]
        for e in speed["summary"]
    ]
    out.append(
        _table(
            [
                "family",
                "configuration",
                "ran",
                "sgm time [s]",
                "time factor",
                "sgm error",
                "error factor",
                "success 1e-6",
                "success 1e-9",
            ],
            rows,
        )
    )
    out += ["", "### Every run", ""]
    rows = []
    notes = _Notes()
    for r in speed["runs"]:
        note = r.get("skipped") or r.get("error") or r.get("status", "")
        rows.append(
            [
                r["family"],
                r.get("size"),
                r["config"],
                r.get("seconds"),
                r.get("err_z"),
                r.get("err_w"),
                notes.cell(note, 60),
            ]
        )
    out.append(
        _table(
            ["family", "size", "configuration", "seconds", "err z", "err w", "status / note"], rows
        )
    )
    return out + notes.lines() + [""]


def _hard_md(hard: list[dict[str, Any]]) -> list[str]:
    out = ["## Hard cases", ""]
    for h in hard:
        out += [
            f"### {h['title']}",
            "",
            inspect.cleandoc(h.get("description") or ""),
            "",
            f"**Result: {'correct' if h['ok'] else 'NOT correct'}.** {h['verdict']}",
            "",
        ]
        rows = []
        notes = _Notes()
        for r in h["rows"]:
            label = ", ".join(
                f"{k}={_fmt(v, '.3g') if isinstance(v, float) else v}"
                for k, v in r.items()
                if k
                not in (
                    "binlin",
                    "peers",
                    "history",
                    "binlin_single_pivots",
                    "message",
                    "z",
                    "binlin_tol_1e-12",
                )
            )
            b = r.get("binlin") or r.get("binlin_single_pivots") or r
            peers = r.get("peers") or {}
            peer_txt = "; ".join(
                f"{k}: {v.get('status')} {_fmt(v.get('err_z'))}"
                if isinstance(v, dict)
                else f"{k}: {notes.cell(v, 60)}"
                for k, v in peers.items()
            )
            rows.append(
                [
                    label,
                    b.get("status"),
                    b.get("iterations"),
                    b.get("certificate"),
                    b.get("err_z", b.get("err_w")),
                    peer_txt or "-",
                ]
            )
        out.append(
            _table(
                [
                    "instance",
                    "binlin status",
                    "its",
                    "certificate",
                    "binlin error",
                    "peers (status, error)",
                ],
                rows,
            )
        )
        out += notes.lines()
        out.append("")
    return out


def markdown(results: dict[str, Any], plots_written: list[str] | None) -> str:
    """The report as Markdown text; ``plots_written`` as :func:`plots`
    returns it (None: matplotlib is missing)."""
    meta = results.get("meta", {})
    out = [
        "# binlin validation report",
        "",
        f"Generated {meta.get('date', '')} on {meta.get('machine', '')}; mode: "
        f"{'quick' if meta.get('quick') else 'full'}; "
        f"command: `{meta.get('command', 'python -m validation')}`; "
        f"OPENBLAS_NUM_THREADS={meta.get('blas_threads', 'default')}; load average (1, 5, 15 min) "
        f"at start {_load(meta, 'start')}, at end {_load(meta, 'end')} (the machine is shared: "
        "timings are side by side in one run, ratios are what to read).",
        "",
    ]
    out += _headline_md(results)
    if results.get("suite"):
        out += _suite_md(results["suite"])
    if results.get("speed"):
        out += _speed_md(results["speed"])
    if results.get("hard"):
        out += _hard_md(results["hard"])
    out += ["## Plots", ""]
    if plots_written is None:
        out.append("(matplotlib not installed: no plots)")
    else:
        out += [f"![{p}]({p})" for p in plots_written] or ["(no plotted data in these parts)"]
    return "\n".join(out) + "\n"


# -- plots -------------------------------------------------------------------------------


def _grid(plt: Any, k: int, width: float = 3.6, height: float = 2.8) -> tuple[Any, list[Any]]:
    cols = min(4, max(1, k))
    rows = math.ceil(k / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[k:]:
        ax.axis("off")
    return fig, flat[:k]


def _history_plot(plt: Any, cases: list[dict[str, Any]], key: str, ylabel: str, path: Path) -> bool:
    shown = [
        c for c in cases if c.get(key) and c[key].get("history") and len(c[key]["history"]) > 1
    ]
    if not shown:
        return False
    fig, axes = _grid(plt, len(shown))
    for ax, c in zip(axes, shown, strict=True):
        h = np.array([np.nan if v is None else v for v in c[key]["history"]], float)
        rules = c["energy"]["rules"] if "energy" in c else ["block"] * h.size
        ax.plot(np.arange(h.size), h, "-", color="0.6", lw=1)
        for rule, marker in _RULE_MARKERS.items():
            idx = [i for i, r in enumerate(rules) if r == rule]
            if idx:
                ax.plot(idx, h[idx], marker, ls="none", ms=4, label=rule)
        flag = " [covered]" if c.get("covered") and key == "energy" else ""
        ax.set_title(c["name"] + flag, fontsize=8)
        ax.set_xlabel("iteration", fontsize=7)
        ax.set_ylabel(ylabel, fontsize=7)
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _decade_xaxis(ax: Any, values: list[float]) -> None:
    """A log x axis from decade to decade, only the decades labelled: on a
    range under about a decade matplotlib labels the minor ticks too, and
    those labels (``2 x 10^-3``, ``3 x 10^-3``, ...) overlap."""
    from matplotlib.ticker import LogLocator, NullFormatter

    positive = [v for v in values if v > 0]
    if positive:
        lo = math.floor(math.log10(min(positive)))
        hi = max(math.ceil(math.log10(max(positive))), lo + 1)
        ax.set_xlim(10.0**lo, 10.0**hi)
    ax.xaxis.set_major_locator(LogLocator(base=10))
    ax.xaxis.set_minor_formatter(NullFormatter())


def _speed_plot(plt: Any, speed: dict[str, Any], path: Path) -> bool:
    runs = [r for r in speed["runs"] if "seconds" in r]
    fams = list(dict.fromkeys(r["family"] for r in runs))
    if not fams:
        return False
    configs = list(dict.fromkeys(r["config"] for r in runs))
    cmap = plt.get_cmap("tab20")
    markers = "os^vD<>ph*Xd"
    style = {c: (cmap(i % 20), markers[i % len(markers)]) for i, c in enumerate(configs)}
    fig, axes = _grid(plt, len(fams), 5.0, 4.0)
    for ax, fam in zip(axes, fams, strict=True):
        for c in configs:
            rr = [r for r in runs if r["family"] == fam and r["config"] == c]
            if not rr:
                continue
            col, mk = style[c]
            err = np.array([max(min(r["err_z"], 10.0), 1e-17) for r in rr])
            t = np.array([r["seconds"] for r in rr])
            size = np.array([r["size"] for r in rr], float)
            ax.scatter(
                t,
                err,
                s=12 + 30 * size / size.max(),
                color=col,
                marker=mk,
                label=c,
                edgecolors="k" if c.startswith("binlin") else "none",
                linewidths=0.6,
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        _decade_xaxis(ax, [r["seconds"] for r in runs if r["family"] == fam])
        ax.axhline(1e-9, color="0.7", lw=0.8, ls="--")
        ax.axhline(1e-12, color="0.7", lw=0.8, ls=":")
        ax.set_xlabel("median wall time [s]")
        ax.set_ylabel("relative error in z")
        ax.set_title(fam, fontsize=9)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=7)
    fig.tight_layout(rect=(0, 0, 0.82, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _hard_plots(plt: Any, hard: list[dict[str, Any]], out: Path) -> list[str]:
    written = []
    by = {h["key"]: h for h in hard}
    h = by.get("long_pivot_sequences")
    if h and h["rows"]:
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for r in h["rows"]:
            u = [p["updates"] for p in r["history"]]
            ax.loglog(
                u,
                [max(p["storage_error"], 1e-17) for p in r["history"]],
                "o-",
                ms=3,
                label=f"storage matrix, L={r['length']:g}",
            )
            ax.loglog(
                u,
                [max(p["iterate_error"], 1e-17) for p in r["history"]],
                "s--",
                ms=3,
                label=f"iterate (eq. 25), L={r['length']:g}",
            )
            ax.loglog(
                u,
                [max(p["resolved_error"], 1e-17) for p in r["history"]],
                "^:",
                ms=3,
                label=f"after final re-solve, L={r['length']:g}",
            )
        ax.set_xlabel("in-place updates (eq. 23)")
        ax.set_ylabel("relative error")
        ax.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(out / "storage_updates.png", dpi=110)
        plt.close(fig)
        written.append("storage_updates.png")
    h = by.get("ill_conditioned")
    if h and h["rows"]:
        fig, ax = plt.subplots(figsize=(5, 3.6))
        h = {**h, "rows": sorted(h["rows"], key=lambda r: r["cond_W"])}
        cond = [r["cond_W"] for r in h["rows"]]
        ax.loglog(
            cond, [max(r["binlin"]["err_z"], 1e-17) for r in h["rows"]], "ko-", label="binlin"
        )
        ax.loglog(
            cond,
            [max(r["err_tol_1e-12"], 1e-17) for r in h["rows"]],
            "ks--",
            ms=3,
            label="binlin tol=1e-12",
        )
        ax.loglog(cond, [r["error_bound"] for r in h["rows"]], "k:", label="10 cond(W) eps")
        peers = sorted({k for r in h["rows"] for k, v in r["peers"].items() if isinstance(v, dict)})
        for p in peers:
            e = [
                r["peers"].get(p, {}).get("err_z") if isinstance(r["peers"].get(p), dict) else None
                for r in h["rows"]
            ]
            ax.loglog(
                cond, [max(x, 1e-17) if x is not None else np.nan for x in e], "o--", ms=3, label=p
            )
        ax.set_xlabel("cond(W)")
        ax.set_ylabel("relative error in z")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "conditioning.png", dpi=110)
        plt.close(fig)
        written.append("conditioning.png")
    return written


def plots(results: dict[str, Any], out: Path) -> list[str] | None:
    """Write the PNG plots; returns their file names (None without matplotlib)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    written = []
    suite = results.get("suite")
    if suite:
        cases = [c for c in suite["cases"] if "binlin" in c]
        if _history_plot(plt, cases, "energy", "U = sum q_F z_F (eq. 26)", out / "energy.png"):
            written.append("energy.png")
        if _history_plot(plt, cases, "objective", "1/2 z'Mz + q'z", out / "objective.png"):
            written.append("objective.png")
    if results.get("speed") and _speed_plot(plt, results["speed"], out / "speed_error.png"):
        written.append("speed_error.png")
    if results.get("hard"):
        written += _hard_plots(plt, results["hard"], out)
    return written


def write_report(results: dict[str, Any], out_dir: str | Path) -> dict[str, Path]:
    """Write ``report.md``, ``report.json`` and the plots into ``out_dir``.

    Returns the paths written, by kind (``"md"``, ``"json"``, and one entry
    per plot).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = plots(results, out)
    md = out / "report.md"
    md.write_text(markdown(results, written))
    js = out / "report.json"
    js.write_text(json.dumps(_clean(results), indent=1, default=_json_default))
    paths = {"md": md, "json": js}
    paths.update({p: out / p for p in written or []})
    return paths
