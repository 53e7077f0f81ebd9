"""What the Hertz validations share: the convergence plot (relative errors
against grid refinement ``a / dx`` on log axes), the pressure-profile plot
against Hertz's ``sqrt(1 - s^2)``, and the command line."""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .arguments import description, positive_int


def observed_orders(rows: list[dict], control: str, key: str) -> list[float | None]:
    """Observed order of convergence between successive grids,
    ``log(e_k / e_{k+1}) / log(r_{k+1} / r_k)`` with ``r = a / dx``
    (``log2(e_k / e_{k+1})`` when the grid is halved); None for the first
    grid and where an error is zero."""
    e = [abs(r[control][key]) for r in rows]
    ratio = [rows[i + 1]["a_over_dx"] / rows[i]["a_over_dx"] for i in range(len(rows) - 1)]
    return [None] + [
        float(np.log(e0 / e1) / np.log(q)) if e0 > 0 and e1 > 0 else None
        for e0, e1, q in zip(e[:-1], e[1:], ratio, strict=True)
    ]


def fmt_order(v: float | None) -> str:
    """An order for a report table (blank where undefined)."""
    return "" if v is None else f"{v:.2f}"


def convergence_plot(
    rows: list[dict],
    series: list[tuple[str, str, str, str]],
    title: str,
    path: Path,
    first_order: bool = False,
) -> None:
    """Plot ``|rows[i][control][key]|`` against ``rows[i]["a_over_dx"]``.

    ``series`` holds ``(control, key, label, style)``; reference slopes -2
    (and -1 if ``first_order``) and the 0.1 % target line are drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k = np.array([r["a_over_dx"] for r in rows], dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for control, key, label, style in series:
        e = np.abs([r[control][key] for r in rows])
        ax.loglog(k, np.where(e > 0, e, np.nan), style, label=label)
    ax.loglog(k, 1e-2 * (k[0] / k) ** 2, "k:", label="slope -2")
    if first_order:
        ax.loglog(k, 1e-1 * (k[0] / k), "k--", lw=0.7, label="slope -1")
    ax.axhline(1e-3, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("a / dx")
    ax.set_ylabel("|relative error|")
    ax.set_title(title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def profile_plot(rows: list[dict], picks: list[dict], xlabel: str, path: Path) -> None:
    """The computed ``p / p0`` of the ``picks`` (rows with a ``"_profile"``:
    ``(x / a, p / p0)``) over Hertz's ``sqrt(1 - s^2)``; the coarsest of
    ``rows`` is drawn with open circles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    s = np.linspace(-1.6, 1.6, 400)
    ax.plot(s, np.sqrt(np.clip(1 - s**2, 0, None)), "k-", label="Hertz")
    for r in picks:
        xr, pr = r["_profile"]
        coarse = r is rows[0]
        style = {"marker": "o", "mfc": "none", "ms": 5} if coarse else {"marker": ".", "ms": 4}
        ax.plot(xr, pr, ls="none", label=f"binlin, a/dx = {r['a_over_dx']}", **style)
    ax.set_xlim(-1.6, 1.6)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("p / p0")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main_of(
    validate: Callable[[tuple[int, ...]], dict[str, Any]],
    out: Path,
    resolutions: tuple[int, ...],
    argv: list[str] | None,
    prog: str,
    doc: str,
) -> int:
    """``python -m validation.hertz_* [a/dx ...]``: parse the resolutions
    (``resolutions`` if none is given), run, print the report, exit 0 only
    if every target is met. ``prog`` and the first paragraph of ``doc`` head
    the command's help."""
    parser = argparse.ArgumentParser(prog=prog, description=description(doc))
    parser.add_argument(
        "resolutions",
        nargs="*",
        type=positive_int,
        metavar="a/dx",
        help=f"resolutions a/dx to run (default {' '.join(map(str, resolutions))})",
    )
    res = tuple(parser.parse_args(argv).resolutions) or resolutions
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    report = validate(res)
    print((out / "report.md").read_text())
    print(f"wrote {out}/report.md, report.json, convergence.png, profile.png")
    return 0 if all(t["met"] for t in report["targets"].values()) else 1
