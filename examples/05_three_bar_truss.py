"""The symmetric three-bar truss: first yield and collapse against the closed forms.

A vertical bar of length L and two bars at angle theta, equal areas A, carry a
vertical load P at their common node. Elastic until the vertical bar yields at
P_y = sigma_y A (1 + 2 cos^3 theta); contained plastic flow until the inclined
bars yield too at the collapse load P_c = sigma_y A (1 + 2 cos theta). binlin
follows the load from zero to collapse event by event (each point solved as a
box MLCP with three-branch zones and certified), and checks the collapse load
by the limit-analysis LP. Beyond collapse the solve reports the status
"collapse". The load-deflection curve goes to out/three_bar_truss.png.

Run: python examples/05_three_bar_truss.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from binlin.plasticity import three_bar_truss
from binlin.plasticity.closed_forms import (
    three_bar_collapse_deflection,
    three_bar_collapse_load,
    three_bar_first_yield_deflection,
    three_bar_first_yield_load,
)

THETA = np.deg2rad(45.0)
L, A, E, SIGMA_Y = 1.0, 1e-4, 2.0e11, 2.5e8  # m, m^2, Pa, Pa
DOWN = {0: (0.0, -1.0)}  # a unit downward load at the free node (tension)


def main() -> None:
    truss = three_bar_truss(THETA, L, A, E, SIGMA_Y)
    path = truss.load_path(DOWN)
    Py, Pc = (
        three_bar_first_yield_load(THETA, A, SIGMA_Y),
        three_bar_collapse_load(THETA, A, SIGMA_Y),
    )
    print(f"{truss}, theta = {np.rad2deg(THETA):.0f} deg")
    print(
        f"first yield: {path.first_yield_factor:.10f} N   closed form {Py:.10f} N   "
        f"rel. error {abs(path.first_yield_factor / Py - 1):.1e}"
    )
    print(
        f"collapse:    {path.collapse_factor:.10f} N   closed form {Pc:.10f} N   "
        f"rel. error {abs(path.collapse_factor / Pc - 1):.1e}"
    )
    lp = truss.collapse_factor(DOWN, method="lp")
    print(f"collapse by limit-analysis LP: {lp:.10f} N (rel. difference {abs(lp / Pc - 1):.1e})")
    for e in path.events:
        print(f"  P = {e.factor:12.3f} N: member {e.member} {e.kind}")
    # by symmetry the inclined bars 1 and 2 reach the yield force together,
    # and the path records one branch change: the one that leaves a mechanism
    collapse = path.points[-1].member_forces
    at_yield = np.flatnonzero(np.isclose(np.abs(collapse), truss.yield_force, rtol=1e-12))
    print(
        f"  at collapse: forces {collapse.round(3)} N, the yield force sigma_y A = "
        f"{SIGMA_Y * A:.0f} N in members {at_yield.tolist()} (the inclined bars yield together)"
    )
    delta = -path.displacement(0, 1)
    print(
        f"deflection at first yield {delta[1] * 1e3:.6f} mm (closed form "
        f"{three_bar_first_yield_deflection(L, E, SIGMA_Y) * 1e3:.6f}), "
        f"at collapse {delta[-1] * 1e3:.6f} mm "
        f"(closed form {three_bar_collapse_deflection(THETA, L, E, SIGMA_Y) * 1e3:.6f})"
    )
    beyond = truss.solve(DOWN, 1.01 * Pc)
    print(f"at 1.01 P_c: status {beyond.status!r}: {beyond.message}")
    box = truss.solve(DOWN, 0.5 * (Py + Pc))
    mult = truss.solve(DOWN, 0.5 * (Py + Pc), formulation="multiplier")
    print(
        f"between first yield and collapse: forces {box.member_forces.round(3)} N (box MLCP), "
        f"{mult.member_forces.round(3)} N (Maier's multiplier LCP); "
        f"verified {box.verified and mult.verified}"
    )
    plot(path, Py, Pc)


def plot(path, Py: float, Pc: float) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install 'binlin[plot]')")
        return
    delta = -path.displacement(0, 1) * 1e3
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(delta, path.factors / 1e3, "o-", label="binlin, event to event")
    ax.axhline(Py / 1e3, ls=":", c="gray", label="closed form: first yield")
    ax.axhline(Pc / 1e3, ls="--", c="k", label="closed form: collapse")
    ax.set_xlabel("deflection of the loaded node (mm)")
    ax.set_ylabel("load P (kN)")
    ax.set_title("symmetric three-bar truss, theta = 45 deg")
    ax.legend(loc="lower right")
    out = Path("out")
    out.mkdir(exist_ok=True)
    fig.tight_layout()
    fig.savefig(out / "three_bar_truss.png", dpi=120)
    print(f"wrote {out / 'three_bar_truss.png'}")


if __name__ == "__main__":
    main()
