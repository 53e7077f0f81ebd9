r"""Surface-contact benchmark: binlin against tamaas and ContactMechanics.

The case of issue 3: a sphere (``E* = 100 GPa``, ``R = 10 mm``) on a flat,
Hertz contact radius ``a = L / 8`` on a square of side ``L``, its axis on a
zone centre, load control with the Hertz load, on 64 x 64, 128 x 128 and
256 x 256 grids. Every code solves the same discrete problem: piecewise
constant pressure on the cells of a non-periodic half-space.

* **binlin**: :func:`binlin.contact.surface.surface_contact` (default
  options, certificate tolerance ``1e-9``);
* **tamaas**: ``PolonskyKeerRey`` with the non-periodic ``dcfft`` operator,
  tolerance ``1e-8``;
* **ContactMechanics**: ``FreeFFTElasticHalfSpace`` with
  ``NonSmoothContactSystem.minimize_proxy`` (default tolerances).

A second case, beyond the issue's: a self-affine rough surface (128 x 128,
three loads putting about 1 %, 7 % and 50 % of the area in contact), where
the contact has many islands and, at the highest load, thousands of zones:
the regime where binlin's direct factorisation gives way to its conjugate
gradients.

Each code runs once to warm up (FFT plans, imports), then ``repeats`` times,
the codes taking turns so that load changes on the shared machine hit all
alike; the median wall time is reported with the peak-pressure error against Hertz
(``p0 = 3 P / (2 pi a^2)``), the force error, the contact size, the largest
pressure difference from binlin (``/ p0``; the codes solve the same discrete
problem) and binlin's certificate (neither peer gives one). All run in one
process, single-threaded (``OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = 1``;
the machine is shared, so ratios matter more than absolute times).

Run ``python -m validation.bench_surface [--quick | --large]`` (``--large``
adds the Hertz sphere on 512 x 512, one timed run per code); writes JSON, Markdown
and PNG to ``validation/out/bench_surface/``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from binlin.contact.surface import surface_contact  # noqa: E402

from .arguments import description  # noqa: E402

__all__ = ["run", "main", "GRIDS"]

OUT = Path(__file__).resolve().parent / "out" / "bench_surface"
GRIDS = (64, 128, 256)
#: rough-surface case: grid and loads (N), about 1 %, 7 % and 50 % of the area in contact
ROUGH_GRID, ROUGH_LOADS = 128, (10.0, 100.0, 1000.0)
E_STAR, RADIUS = 100e9, 10e-3


def _case(n: int) -> dict[str, Any]:
    """Hertz sphere, contact radius a = L/8, axis on a zone centre."""
    a = 0.125e-3
    L = 8 * a
    dx = L / n
    x = (np.arange(n) - n // 2) * dx
    heights = -(x[:, None] ** 2 + x[None, :] ** 2) / (2 * RADIUS)
    P = 4 * E_STAR * a**3 / (3 * RADIUS)
    p0 = 3 * P / (2 * np.pi * a * a)
    return {
        "name": f"hertz {n}x{n}",
        "kind": "hertz",
        "n": n,
        "L": L,
        "dx": dx,
        "x": x,
        "heights": heights,
        "P": P,
        "p0": p0,
    }


def _rough_case(n: int, load: float, seed: int = 1) -> dict[str, Any]:
    """A self-affine rough surface (Hurst exponent 0.8, wavelengths L/2 to
    L/16, rms height 1 um on L = 1 mm), pressed on a flat with ``load``."""
    L = 1e-3
    dx = L / n
    k = np.hypot(*np.meshgrid(np.fft.fftfreq(n, dx), np.fft.fftfreq(n, dx), indexing="ij"))
    k[0, 0] = 1.0
    band = (k > 2 / L) & (k < n / (8 * L))
    phase = np.exp(2j * np.pi * np.random.default_rng(seed).random((n, n)))
    h = np.real(np.fft.ifft2(np.where(band, k ** (-1.8), 0.0) * phase))
    h *= 1e-6 / h.std()
    return {
        "name": f"rough {n}x{n}, F = {load:g} N",
        "kind": "rough",
        "n": n,
        "L": L,
        "dx": dx,
        "x": np.arange(n) * dx,
        "heights": h,
        "P": load,
        "p0": None,
    }


# -- the three codes: each returns the pressure field (Pa) and extra facts ----
def _binlin(c: dict) -> tuple[np.ndarray, dict]:
    gap = c["heights"].max() - c["heights"]
    res = surface_contact(c["x"], c["x"], gap, E_STAR, c["P"])
    cert = res.solution.certificate
    v = res.verification
    return res.pressure, {
        "verified": bool(res.success),
        "certificate_max_relative": cert.max_relative,
        "all_zone_check_max": max(v["penetration"], v["tension"], v["complementarity"], v["force"]),
        "iterations": res.solution.iterations,
        "modelled_zones": int(res.modelled.sum()),
        "method": res.solution.method,
    }


def _tamaas_factory() -> Callable[[dict], tuple[np.ndarray, dict]]:
    import tamaas as tm

    tm.set_log_level(tm.LogLevel.error)

    def solve(c: dict) -> tuple[np.ndarray, dict]:
        n, L = c["n"], c["L"]
        model = tm.ModelFactory.createModel(tm.model_type.basic_2d, [L, L], [n, n])
        model.E, model.nu = E_STAR, 0.0  # E* = E / (1 - nu^2)
        tm.ModelFactory.registerNonPeriodic(model, "dcfft")
        solver = tm.PolonskyKeerRey(model, c["heights"].copy(), 1e-8)
        solver.setIntegralOperator("dcfft")
        solver.solve(c["P"] / (L * L))  # mean pressure over the domain
        return np.array(model.traction), {"verified": None, "tolerance": 1e-8}

    return solve


def _contactmechanics_factory() -> Callable[[dict], tuple[np.ndarray, dict]]:
    import SurfaceTopography as ST
    from ContactMechanics import FreeFFTElasticHalfSpace
    from ContactMechanics.Systems import NonSmoothContactSystem

    def solve(c: dict) -> tuple[np.ndarray, dict]:
        n, L = c["n"], c["L"]
        topo = ST.Topography(c["heights"].copy(), physical_sizes=(L, L))
        system = NonSmoothContactSystem(FreeFFTElasticHalfSpace((n, n), E_STAR, (L, L)), topo)
        res = system.minimize_proxy(external_force=c["P"])
        p = np.asarray(res.jac)[:n, :n] / (c["dx"] ** 2)
        return p, {"verified": None, "converged": bool(res.success), "iterations": int(res.nit)}

    return solve


def _codes() -> tuple[dict[str, Callable], dict[str, str]]:
    codes: dict[str, Callable] = {"binlin": _binlin}
    unavailable: dict[str, str] = {}
    peers = (("tamaas", _tamaas_factory), ("ContactMechanics", _contactmechanics_factory))
    for name, factory in peers:
        try:
            codes[name] = factory()
        except Exception as exc:  # any import failure is reported, not fatal
            unavailable[name] = f"unavailable: {type(exc).__name__}: {exc}"
    return codes, unavailable


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version(), "numpy": np.__version__}
    for mod in ("scipy", "tamaas", "ContactMechanics", "binlin"):
        try:
            out[mod] = str(__import__(mod).__version__)
        except Exception as exc:
            out[mod] = f"unavailable: {exc}"
    return out


def run(
    grids: tuple[int, ...] = GRIDS,
    repeats: int = 5,
    rough_loads: tuple[float, ...] = ROUGH_LOADS,
    progress: bool = True,
) -> dict[str, Any]:
    """Time every code on every case; return the report as a dict."""
    codes, unavailable = _codes()
    load_before = os.getloadavg()
    cases = [_case(n) for n in grids] + [_rough_case(ROUGH_GRID, F) for F in rough_loads]
    rows = []
    for c in cases:
        times: dict[str, list[float]] = {name: [] for name in codes}
        outs: dict[str, Any] = {}
        failed: dict[str, str] = {}
        # warm-up (FFT plans, imports), then the codes in turn at every repeat
        # so that a change in the load of the shared machine hits all alike
        n_rep = repeats if c["n"] < 256 and c["kind"] == "hertz" else max(3, repeats // 2)
        n_rep = 1 if c["n"] > 256 else n_rep  # the large case: one timed run each
        for rep in range(1 + n_rep):
            for name, solve in codes.items():
                if name in failed:
                    continue
                if progress:
                    print(
                        f"bench_surface: {c['name']} {name} run {rep}", file=sys.stderr, flush=True
                    )
                try:
                    t0 = time.perf_counter()
                    outs[name] = solve(c)
                    if rep:
                        times[name].append(time.perf_counter() - t0)
                except Exception as exc:
                    failed[name] = f"{type(exc).__name__}: {exc}"
        ref = outs["binlin"][0] if "binlin" in outs and "binlin" not in failed else None
        for name in codes:
            if name in failed:
                rows.append(
                    {"case": c["name"], "kind": c["kind"], "code": name, "error": failed[name]}
                )
                continue
            p, extra = outs[name]
            scale = (
                c["p0"] if c["p0"] is not None else float(ref.max() if ref is not None else p.max())
            )
            rows.append(
                {
                    "case": c["name"],
                    "kind": c["kind"],
                    "code": name,
                    "zones": c["n"] ** 2,
                    "seconds_median": float(np.median(times[name])),
                    "seconds_all": times[name],
                    "peak_pressure_error": None
                    if c["p0"] is None
                    else float(p.max() / c["p0"] - 1),
                    "force_error": float(p.sum() * c["dx"] ** 2) / c["P"] - 1,
                    "in_contact": int((p > 0).sum()),
                    "max_diff_from_binlin": None
                    if ref is None
                    else float(np.abs(p - ref).max() / scale),
                    **extra,
                }
            )
    ratios = {}
    for c in cases:
        ok = [r for r in rows if r["case"] == c["name"] and "error" not in r]
        b = next((r for r in ok if r["code"] == "binlin"), None)
        for r in ok:
            if b and r["code"] != "binlin":
                ratios[f"{r['code']} / binlin, {c['name']}"] = (
                    r["seconds_median"] / b["seconds_median"]
                )
    return {
        "case": {
            "hertz": {"E_star_Pa": E_STAR, "R_m": RADIUS, "a": "L/8", "control": "Hertz load"},
            "rough": {"grid": ROUGH_GRID, "loads_N": list(rough_loads), "rms_m": 1e-6, "L_m": 1e-3},
        },
        "threads": {v: os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")},
        "load_average_before_after": [load_before[0], os.getloadavg()[0]],
        "cpus": os.cpu_count(),
        "versions": _versions(),
        "unavailable": unavailable,
        "rows": rows,
        "time_ratios_peer_over_binlin": ratios,
    }


def _cert(r: dict) -> str:
    if r["code"] != "binlin":
        return "none"
    if not r["verified"]:
        return "NOT verified"
    return (
        f"verified ({r['certificate_max_relative']:.1e}; all zones {r['all_zone_check_max']:.1e})"
    )


def _markdown(rep: dict) -> str:
    lines = [
        "# Surface contact: binlin vs tamaas vs ContactMechanics",
        "",
        "Load control, non-periodic half-space; median wall time of repeated runs after a "
        "warm-up, one process, single-threaded, the codes taking turns.",
        "",
        "## Hertz sphere, a = L/8",
        "",
        "Errors relative to Hertz; 'diff' is max |p - p_binlin| / p0.",
        "",
        "| case | code | s (median) | peak p error | force error | in contact | diff "
        "| certificate |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for kind in ("hertz", "rough"):
        if kind == "rough":
            lines += [
                "",
                "## Rough surface (self-affine, H = 0.8, rms 1 um on 1 mm, E* = 100 GPa)",
                "",
                "'diff' is max |p - p_binlin| / max p_binlin (no closed form).",
                "",
                "| case | code | s (median) | force error | in contact | diff | certificate |",
                "|---|---|---|---|---|---|---|",
            ]
        for r in (r for r in rep["rows"] if r["kind"] == kind):
            if "error" in r:
                lines.append(f"| {r['case']} | {r['code']} | failed: {r['error']} | | | | |")
                continue
            diff = "" if r["max_diff_from_binlin"] is None else f"{r['max_diff_from_binlin']:.1e}"
            peak = "" if kind == "rough" else f"| {r['peak_pressure_error']:.2e} "
            lines.append(
                f"| {r['case']} | {r['code']} | {r['seconds_median']:.4f} {peak}"
                f"| {r['force_error']:.1e} | {r['in_contact']} | {diff} | {_cert(r)} |"
            )
    lines += ["", "## Time ratios (peer / binlin; > 1 means binlin is faster)", ""]
    lines += [f"- {k}: {v:.2f}" for k, v in rep["time_ratios_peer_over_binlin"].items()]
    if rep["unavailable"]:
        lines += ["", "## Unavailable", ""] + [f"- {k}: {v}" for k, v in rep["unavailable"].items()]
    lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in rep["versions"].items())]
    la = rep["load_average_before_after"]  # a shared machine: ratios, not absolute times
    lines += [f"Machine: {rep['cpus']} cores, load average {la[0]:.1f} before, {la[1]:.1f} after."]
    lines += ["", "![time](time.png)", ""]
    return "\n".join(lines)


def _plot(rep: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    styles = ("o-", "s--", "^:")
    for code, style in zip(dict.fromkeys(r["code"] for r in rep["rows"]), styles, strict=False):
        rs = [
            r
            for r in rep["rows"]
            if r["code"] == code and r["kind"] == "hertz" and "error" not in r
        ]
        n = [r["zones"] for r in rs]
        ax1.loglog(n, [r["seconds_median"] for r in rs], style, mfc="none", label=code)
        ax2.loglog(n, [abs(r["peak_pressure_error"]) for r in rs], style, mfc="none", label=code)
    ax1.set_xlabel("zones")
    ax1.set_ylabel("wall time (s, median)")
    ax1.set_title("time, Hertz sphere")
    ax2.set_xlabel("zones")
    ax2.set_ylabel("|peak pressure error| vs Hertz")
    ax2.set_title("accuracy")
    for ax in (ax1, ax2):
        ax.legend()
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "time.png", dpi=130)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """``python -m validation.bench_surface [--quick | --large]`` (quick: Hertz
    64 and 128, one rough load, 3 repeats; large: Hertz 512 as well)."""
    parser = argparse.ArgumentParser(
        prog="python -m validation.bench_surface", description=description(__doc__)
    )
    size = parser.add_mutually_exclusive_group()
    size.add_argument(
        "--quick", action="store_true", help="Hertz 64 and 128, one rough load, 3 repeats"
    )
    size.add_argument("--large", action="store_true", help="Hertz 512 as well")
    args = parser.parse_args(argv)
    rep = run(
        grids=(64, 128) if args.quick else GRIDS + ((512,) if args.large else ()),
        repeats=3 if args.quick else 5,
        rough_loads=ROUGH_LOADS[:1] if args.quick else ROUGH_LOADS,
    )
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "report.json").write_text(json.dumps(rep, indent=2, default=float))
    md = _markdown(rep)
    (OUT / "report.md").write_text(md)
    _plot(rep, OUT)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
