r"""Peak memory of a large line contact: the scene models only what it needs.

A cylinder (``R = 10 mm``, steel, ``E* = 115 GPa``) on a flat, on a grid of
``N`` zones over 1 m, with the load chosen so that the Hertz contact band
covers ``3 %`` of the grid (``a = 0.015 m``). A dense ``W`` would take
``8 N^2`` bytes (80 GB at ``N = 100,000``). :func:`binlin.contact.line_contact`
holds ``W`` as its Toeplitz kernel, leaves out the zones that cannot close
(a rigorous bound, see :mod:`binlin.contact.scene`), factorises only the
block of the zones in contact and verifies the answer on every zone by FFT.

Each case runs in its own subprocess, so the peaks do not mix: the child
reports its peak resident set size (``resource.getrusage``, ``ru_maxrss``)
and the peak of memory traced by ``tracemalloc`` during the solve (numpy
and scipy buffers included), and the interpreter's resident size before the
scene is built (imports), so the solve's own share is visible.

Modes: ``lazy`` (the default scene), ``lazy-full`` (Toeplitz, every zone
modelled), ``dense`` (a dense ``W``, every zone modelled; only for small
``N``).

Run ``python -m validation.bench_memory [--quick]``; writes ``report.json``,
``report.md`` and ``memory.png`` to ``validation/out/bench_memory/``.
Target (issue 3): the ``N = 100,000`` case in well under 1 GiB peak.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from .arguments import description

OUT = Path(__file__).resolve().parent / "out" / "bench_memory"
GIB = 1024**3
RADIUS, E_STAR, SPAN, BAND = 0.01, 1.15e11, 1.0, 0.03
CASES = [
    ("dense", 2_000),
    ("lazy-full", 2_000),
    ("lazy", 2_000),
    ("dense", 5_000),
    ("lazy-full", 5_000),
    ("lazy", 5_000),
    ("lazy-full", 20_000),
    ("lazy", 20_000),
    ("lazy", 50_000),
    ("lazy", 100_000),
    ("lazy", 200_000),
]
QUICK = [("dense", 2_000), ("lazy", 2_000), ("lazy", 20_000), ("lazy", 100_000)]


def _child(mode: str, n: int) -> dict[str, Any]:
    """Run one case in this process and return its measurements."""
    import resource
    import time
    import tracemalloc

    import numpy as np

    from binlin.contact import line_contact
    from binlin.contact.hertz import hertz_line

    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    a = BAND * SPAN / 2
    load = np.pi * a**2 * E_STAR / (4 * RADIUS)  # inverse of a = sqrt(4PR/(pi E*))
    dx = SPAN / n
    x = dx * (np.arange(n) - n // 2)
    gap = x**2 / (2 * RADIUS)
    options = {
        "lazy": {},
        "lazy-full": {"reduce": False},
        "dense": {"operator": "dense", "reduce": False},
    }[mode]
    tracemalloc.start()
    t = time.perf_counter()
    r = line_contact(x, gap, E_STAR, load, **options)
    seconds = time.perf_counter() - t
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    h = hertz_line(load, RADIUS, E_STAR)
    return {
        "mode": mode,
        "zones": n,
        "modelled": r.n_modelled,
        "in_contact": int(r.in_contact.sum()),
        "iterations": r.iterations,
        "verified": bool(r.success),
        "seconds": seconds,
        "peak_rss_bytes": rss_peak,
        "rss_before_bytes": rss_before,
        "traced_peak_bytes": traced_peak,
        "dense_W_bytes": 8 * n * n,
        "peak_pressure_error": float(r.peak_pressure / h.p0 - 1),
    }


def _run(mode: str, n: int) -> dict[str, Any]:
    env = dict(os.environ, OPENBLAS_NUM_THREADS=os.environ.get("OPENBLAS_NUM_THREADS", "1"))
    cmd = [sys.executable, "-m", "validation.bench_memory", "--child", mode, str(n)]
    root = Path(__file__).resolve().parent.parent
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=root, check=False)
    if proc.returncode != 0:
        return {"mode": mode, "zones": n, "error": proc.stderr.strip().splitlines()[-1:]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run(
    cases: list[tuple[str, int]] = CASES, out_dir: Path | None = OUT, progress: bool = True
) -> dict:
    """Run every case in its own subprocess; write and return the report."""
    rows = []
    for mode, n in cases:
        if progress:
            print(f"bench memory: {mode} N = {n} ...", file=sys.stderr, flush=True)
        rows.append(_run(mode, n))
    big = [r for r in rows if r.get("zones") == 100_000 and r.get("mode") == "lazy"]
    target = {
        "N = 100,000 line contact (3 % band) in well under 1 GiB peak RSS": {
            "peak_rss_GiB": big[0]["peak_rss_bytes"] / GIB
            if big and "error" not in big[0]
            else None,
            "met": bool(
                big
                and "error" not in big[0]
                and big[0]["verified"]
                and big[0]["peak_rss_bytes"] < GIB / 2
            ),
            "criterion": "verified and peak RSS below 0.5 GiB",
        }
    }
    report = {
        "case": {"R_m": RADIUS, "E_star_Pa": E_STAR, "span_m": SPAN, "contact_band": BAND},
        "rows": rows,
        "targets": target,
    }
    if out_dir is not None:
        _write(report, Path(out_dir))
    return report


def _mib(b: float) -> str:
    return f"{b / 2**20:.0f}"


def _write(report: dict, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.json").write_text(json.dumps(report, indent=2))
    lines = [
        "# Peak memory of a line contact (3 % contact band)",
        "",
        "Each case in its own subprocess. Peak RSS from `getrusage` (whole process, interpreter "
        "and imports included; `RSS before` is the resident size before the scene is built); "
        "traced peak from `tracemalloc` during the solve (numpy/scipy buffers).",
        "",
        "| mode | zones | modelled | in contact | iterations | s | peak RSS (MiB) "
        "| RSS before (MiB) | traced peak (MiB) | dense W would be (MiB) | peak p error "
        "| verified |",
        "|" + "---|" * 12,
    ]
    for r in report["rows"]:
        if "error" in r:
            lines.append(f"| {r['mode']} | {r['zones']} | failed: {r['error']} |" + " |" * 9)
            continue
        lines.append(
            f"| {r['mode']} | {r['zones']} | {r['modelled']} | {r['in_contact']} "
            f"| {r['iterations']} "
            f"| {r['seconds']:.2f} | {_mib(r['peak_rss_bytes'])} | {_mib(r['rss_before_bytes'])} "
            f"| {_mib(r['traced_peak_bytes'])} | {_mib(r['dense_W_bytes'])} "
            f"| {r['peak_pressure_error']:.1e} | {r['verified']} |"
        )
    ratios = []
    by = {(r["mode"], r["zones"]): r for r in report["rows"] if "error" not in r}
    for n in sorted({r["zones"] for r in report["rows"]}):
        if ("dense", n) in by and ("lazy", n) in by:
            d, lz = by[("dense", n)], by[("lazy", n)]
            ratios.append(
                f"- N = {n}: dense / lazy traced peak = "
                f"{d['traced_peak_bytes'] / lz['traced_peak_bytes']:.0f}x, "
                f"time {d['seconds'] / lz['seconds']:.0f}x"
            )
    if ratios:
        lines += ["", "Ratios (same run):", "", *ratios]
    lines += ["", "## Target", ""]
    for name, t in report["targets"].items():
        val = "n/a" if t["peak_rss_GiB"] is None else f"{t['peak_rss_GiB']:.3f} GiB"
        lines.append(f"- {name}: {'MET' if t['met'] else 'NOT MET'} ({val}; {t['criterion']})")
    lines += ["", "![memory](memory.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
    try:
        _plot(report, out)
    except ImportError:
        print(
            "plot skipped: matplotlib is not installed (pip install 'binlin[plot]')",
            file=sys.stderr,
        )


def _plot(report: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for mode, style in (("lazy", "o-"), ("lazy-full", "s-"), ("dense", "^-")):
        rs = [r for r in report["rows"] if r.get("mode") == mode and "error" not in r]
        if rs:
            n = np.array([r["zones"] for r in rs])
            ax.loglog(
                n, [r["peak_rss_bytes"] / 2**20 for r in rs], style, label=f"{mode}: peak RSS"
            )
    n = np.array(sorted({r["zones"] for r in report["rows"]}))
    ax.loglog(n, 8.0 * n**2 / 2**20, "k:", label="a dense W alone (8 N^2 bytes)")
    ax.axhline(1024, color="grey", ls="--", lw=0.8, label="1 GiB")
    ax.set_xlabel("zones N")
    ax.set_ylabel("MiB")
    ax.set_title("Line contact, 3 % contact band: peak memory")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "memory.png", dpi=130)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """``python -m validation.bench_memory [--quick]``."""
    p = argparse.ArgumentParser(
        prog="python -m validation.bench_memory", description=description(__doc__)
    )
    p.add_argument("--quick", action="store_true", help="four cases only")
    p.add_argument("--child", nargs=2, metavar=("MODE", "N"), help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        print(json.dumps(_child(args.child[0], int(args.child[1]))))
        return 0
    report = run(QUICK if args.quick else CASES)
    print((OUT / "report.md").read_text())
    print(f"wrote {OUT}/report.md, report.json, memory.png")
    return 0 if all(t["met"] for t in report["targets"].values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
