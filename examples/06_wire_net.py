"""A sagging net of steel wires loaded until its wires yield one after another.

A 6 x 5 panel net over a 4 m x 3 m rectangle is anchored on its boundary and
hung from anchors above each interior node; the interior nodes carry downward
loads growing from one side to the other. Wires yield in tension only (two
branches each). binlin follows proportional loading event to event: each
event is a wire starting to yield, each point is solved as an LCP and
certified, and cross-checked against the complementary-energy QP (Clarabel,
the optional ``qp`` extra). The load-displacement curves (the node that moves
most, and the centre node), with the yield events marked, go to
out/wire_net.png (matplotlib, the ``plot`` extra). Without an extra, its part
is skipped with a note.

Run: python examples/06_wire_net.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from binlin import MissingDependencyError
from binlin.plasticity import wire_net


def main() -> None:
    truss, loads, centre = wire_net(6, 5)
    total = sum(-f[2] for f in loads.values())  # N per unit load factor
    path = truss.load_path(loads)
    print(f"{truss}; total load {total:.1f} N per unit factor")
    print(
        f"first yield at factor {path.first_yield_factor:.3f}, "
        f"collapse at {path.collapse_factor:.3f} "
        f"(limit-analysis LP: {truss.collapse_factor(loads, method='lp'):.3f})"
    )
    for e in path.events:
        print(f"  factor {e.factor:11.3f}: wire {e.member:3d} {e.kind}")
    assert all(p.verified for p in path.points), "a state failed its certificate"
    tension = min(float(p.member_forces.min()) for p in path.points[1:])
    print(
        f"every point verified; smallest wire force on the path {tension:.1f} N "
        "(all wires in tension)"
    )
    worst = qp_cross_check(truss, loads, path)
    if worst is not None:
        print(
            "QP cross-check (Clarabel) of every state: largest force difference "
            f"{worst:.1e} of the yield force"
        )
    plot(path, centre, total)


def qp_cross_check(truss, loads, path) -> float | None:
    from binlin.qp import solve_qp

    worst = 0.0
    for point in path.points[1:]:
        system = truss.system(loads, point.load_factor)
        try:
            qp = solve_qp(
                system.to_lcp(),
                "cvxpy-clarabel",
                tol_gap_abs=1e-12,
                tol_gap_rel=1e-12,
                tol_feas=1e-12,
            )
        except MissingDependencyError as exc:
            print(
                f"{exc.package} is not installed: no QP cross-check "
                f"(pip install 'binlin[{exc.extra}]')"
            )
            return None
        Q, _, _ = system.form.recover(truss, qp.z, qp.w)
        worst = max(worst, float(np.abs(Q - point.member_forces).max() / truss.yield_force.max()))
    return worst


def plot(path, centre: int, total: float) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install 'binlin[plot]')")
        return
    # the node that moves most at collapse, and the centre node
    critical = int(np.argmax(-path.points[-1].displacements[:, 2]))
    load = path.factors * total / 1e3
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    ax.plot(-path.displacement(centre, 2) * 1e3, load, "--", c="C7", label=f"centre node {centre}")
    delta = -path.displacement(critical, 2) * 1e3
    ax.plot(delta, load, "-", c="C0", label=f"node {critical} (largest displacement)")
    n_yielded = [int(p.yielded.sum()) for p in path.points]
    ax.plot(delta[1:-1], load[1:-1], "o", c="C3", label="a wire starts to yield")
    for d, f, k in zip(delta[1:-1], load[1:-1], n_yielded[1:-1], strict=True):
        ax.annotate(f"{k}", (d, f), textcoords="offset points", xytext=(-10, 4), fontsize=8)
    ax.plot(delta[-1], load[-1], "ks", label="collapse (mechanism)")
    ax.set_xlabel("downward displacement (mm)")
    ax.set_ylabel("total load (kN)")
    ax.set_title("sagging wire net: successive yielding (labels: wires yielded)")
    ax.legend(loc="lower right")
    out = Path("out")
    out.mkdir(exist_ok=True)
    fig.tight_layout()
    fig.savefig(out / "wire_net.png", dpi=120)
    print(f"wrote {out / 'wire_net.png'}")


if __name__ == "__main__":
    main()
