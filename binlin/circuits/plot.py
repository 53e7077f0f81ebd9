"""Plots of DC sweeps (matplotlib, the optional ``plot`` extra)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..errors import MissingDependencyError, ParameterError, ProblemError
from ..flags import check_flag
from .elements import fold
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


def _steps_on_axis(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Where each step is drawn (its value for strictly monotone values, else
    its step number) and the edges of its cell in the state panel, halfway
    to its neighbours (half a step beyond the ends), so that each step's
    cell holds its place and no other's.

    A sweep that turns back or repeats a value has steps whose cells around
    their values would overlap (and curves that run back over themselves),
    so no axis of values shows each step once; the step number does.
    """
    d = np.diff(values)
    by_step = not (np.all(d > 0) or np.all(d < 0))
    x = np.arange(values.size, dtype=float) if by_step else values
    if x.size == 1:
        return x, np.array([x[0] - 0.5, x[0] + 0.5]), by_step
    mid = (x[1:] + x[:-1]) / 2
    edges = np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])
    return x, edges, by_step


def plot_sweep(
    sweep: DCSweep,
    signals: Any = None,
    *,
    states: bool = True,
    title: str | None = None,
    filename: Any = None,
):
    """Plot a DC sweep: chosen signals against the source value, and below
    them which diodes conduct at each step.

    Strictly increasing or decreasing values are the x axis. Values that
    turn back or repeat (``[0, 2, 1, 3, 0]``) would draw steps over each
    other, so the x axis is then the step number, and a panel below the
    signals shows the source value at each step. Steps without a verified
    operating point (``dc_sweep(throw=False)``) are gaps in the curves,
    shaded red in every panel.

    Parameters
    ----------
    sweep : DCSweep
        The result of :meth:`Circuit.dc_sweep`.
    signals : str or sequence, optional
        Node names (``"out"``), node pairs for a difference (``("p", "n")``)
        and currents (``"i(R1)"``), or one str alone (``"out"`` plots v(out));
        default every node voltage.
    states : bool
        Add a panel with the diode states (dark: on), one cell per step.
    title : str, optional
        Figure title.
    filename : str, path-like or binary file object, optional
        Save the figure there (PNG, 150 dpi) as well as returning it.

    Returns
    -------
    matplotlib.figure.Figure
        Its axes, top to bottom: the signals, the source value (only for
        values that are not strictly monotone) and the diode states (with
        ``states`` and at least one diode).

    Raises
    ------
    ProblemError
        For a ``sweep`` that is not a :class:`DCSweep`, or a signal that is
        not a node, a pair of nodes or a current of the sweep.
    ParameterError
        For ``signals`` that are neither one signal nor a sequence of them,
        a ``states`` that is not a bool, a ``title`` that is not a str or
        None, or a ``filename`` that is not a path or a file object.
    MissingDependencyError
        Without matplotlib.
    """
    if not isinstance(sweep, DCSweep):
        raise ProblemError(
            f"sweep: expected a DCSweep (the result of Circuit.dc_sweep), got "
            f"{type(sweep).__name__}"
        )
    states = bool(check_flag(states, "states"))
    if signals is None:
        specs = list(sweep.voltages)
    elif isinstance(signals, str):  # one signal, not a sequence of one-letter names
        specs = [signals]
    else:
        try:
            specs = list(signals)
        except TypeError:
            raise ParameterError(
                "signals: give a signal or a sequence of them (node names, (node, node) "
                f"pairs, 'i(element)'), got {type(signals).__name__} {signals!r}"
            ) from None
    if title is not None and not isinstance(title, str):
        raise ParameterError(f"title: must be a str or None, got {type(title).__name__}")
    if not (
        filename is None or isinstance(filename, (str, os.PathLike)) or hasattr(filename, "write")
    ):
        raise ParameterError(
            "filename: give a path (str or path-like) or a binary file object, got "
            f"{type(filename).__name__} {filename!r}"
        )
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingDependencyError("matplotlib", "plot", "binlin.circuits.plot_sweep") from None
    diodes = list(sweep.diode_states) if states else []
    x, edges, by_step = _steps_on_axis(sweep.values)
    ratios = [3] + [1] * by_step + [1] * bool(diodes)
    fig, axes = plt.subplots(
        len(ratios),
        1,
        sharex=True,
        figsize=(7, 2.5 + 2 * len(ratios)),
        gridspec_kw={"height_ratios": ratios},
        squeeze=False,
    )
    panels = list(axes[:, 0])
    ax = panels[0]
    for spec in specs:
        label, y = _signal(sweep, spec)
        ax.plot(x, y, label=label)
    ax.set_ylabel("V (or A)")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    if by_step:
        vx = panels[1]
        vx.plot(x, sweep.values, marker=".", color="0.3")
        vx.set_ylabel(f"{sweep.source} value")
        vx.grid(True, alpha=0.3)
    failed = np.flatnonzero(~sweep.success)
    if diodes:
        bx = panels[-1]
        on = np.array([[s == "on" for s in sweep.diode_states[d]] for d in diodes], dtype=float)
        # left unpainted: such a step shows only the red shade laid over every panel
        on[:, failed] = np.nan
        bx.pcolormesh(
            edges,
            np.arange(len(diodes) + 1),
            np.ma.masked_invalid(on),
            cmap="Greys",
            vmin=0,
            vmax=1,
            shading="flat",
        )
        bx.set_yticks(np.arange(len(diodes)) + 0.5)
        bx.set_yticklabels(diodes, fontsize="small")
        bx.set_ylabel("on")
    label = f"no verified operating point ({failed.size} step{'s' * (failed.size != 1)})"
    for run in np.split(failed, np.flatnonzero(np.diff(failed) != 1) + 1) if failed.size else []:
        lo, hi = sorted((edges[run[0]], edges[run[-1] + 1]))
        for p in panels:
            p.axvspan(lo, hi, color="tab:red", alpha=0.25, lw=0, label=label)
            label = "_nolegend_"
    ax.legend(loc="best", fontsize="small")
    panels[-1].set_xlabel("step" if by_step else f"{sweep.source} value")
    fig.tight_layout()
    if filename is not None:
        fig.savefig(filename, dpi=150)
    return fig
