"""Plots of DC sweeps (matplotlib, the optional ``plot`` extra)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import MissingDependencyError, ProblemError
from ..flags import check_flag
from .elements import fold

if TYPE_CHECKING:
    from .sweep import DCSweep

__all__ = ["plot_sweep"]


def _signal(sweep: DCSweep, spec: Any) -> tuple[str, np.ndarray]:
    """A node voltage ``"out"``, a difference ``("p", "n")`` or a current ``"I(R1)"``."""
    v = sweep.voltages
    if isinstance(spec, tuple) and len(spec) == 2:
        for node in spec:
            if not isinstance(node, str) or node not in v:
                raise ProblemError(f"signals: {spec!r}: {node!r} is not a node of the sweep")
        a, b = spec
        return f"v({a}) - v({b})", v[a] - v[b]
    if isinstance(spec, str) and fold(spec).startswith("i(") and spec.endswith(")"):
        name = spec[2:-1]
        if name not in sweep.currents:
            raise ProblemError(f"signals: no element {name!r} in the sweep")
        return f"i({name})", sweep.currents[name]
    if isinstance(spec, str) and spec in v:
        return f"v({spec})", v[spec]
    raise ProblemError(f"signals: {spec!r} is not a node, a (node, node) pair or 'i(element)'")


def plot_sweep(
    sweep: DCSweep,
    signals: Any = None,
    *,
    states: bool = True,
    title: str | None = None,
    filename: str | None = None,
):
    """Plot a DC sweep: chosen signals against the source value, and below
    them which diodes conduct at each step.

    Parameters
    ----------
    sweep : DCSweep
        The result of :meth:`Circuit.dc_sweep`.
    signals : sequence, optional
        Node names (``"out"``), node pairs for a difference (``("p", "n")``)
        and currents (``"i(R1)"``); default every node voltage.
    states : bool
        Add a panel with the diode states (dark: on).
    title : str, optional
        Figure title.
    filename : str, optional
        Save the figure there (PNG, 150 dpi) as well as returning it.

    Returns
    -------
    matplotlib.figure.Figure
    """
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingDependencyError("matplotlib", "plot", "binlin.circuits.plot_sweep") from None
    states = bool(check_flag(states, "states"))
    specs = list(sweep.voltages) if signals is None else list(signals)
    diodes = list(sweep.diode_states)
    panels = 2 if states and diodes else 1
    fig, axes = plt.subplots(
        panels,
        1,
        sharex=True,
        figsize=(7, 4.5 if panels == 1 else 6.5),
        gridspec_kw={"height_ratios": [3, 1] if panels == 2 else [1]},
        squeeze=False,
    )
    ax = axes[0, 0]
    for spec in specs:
        label, y = _signal(sweep, spec)
        ax.plot(sweep.values, y, label=label)
    ax.set_ylabel("V (or A)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title)
    if panels == 2:
        bx = axes[1, 0]
        on = np.array([[s == "on" for s in sweep.diode_states[d]] for d in diodes], dtype=float)
        x = sweep.values
        edges = (
            np.concatenate([[x[0]], (x[1:] + x[:-1]) / 2, [x[-1]]])
            if x.size > 1
            else np.array([x[0] - 0.5, x[0] + 0.5])
        )
        bx.pcolormesh(
            edges, np.arange(len(diodes) + 1), on, cmap="Greys", vmin=0, vmax=1, shading="flat"
        )
        bx.set_yticks(np.arange(len(diodes)) + 0.5)
        bx.set_yticklabels(diodes, fontsize="small")
        bx.set_ylabel("on")
    axes[-1, 0].set_xlabel(f"{sweep.source} value")
    fig.tight_layout()
    if filename is not None:
        fig.savefig(filename, dpi=150)
    return fig
