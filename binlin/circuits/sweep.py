r"""DC sweeps, warm-started from the previous step's diode states.

Sweeping a source changes only ``q`` of the MLCP (a voltage source's entry
in the source rows, a current source's injections in the node rows). Each
step's ``q`` is assembled from the element values with the step's source
value (:meth:`~binlin.circuits.mna.MNA.rhs`), so it is exactly the ``q`` of
the circuit with that value. The operator is shared by every step
(``LCP.with_q``), and each step starts from the branch choice of the
previous one (``init=previous_solution``): between close source values few
diodes change state, so most steps need no pivot at all, the pivot method's
strength. With the default method the steps also share one factor kernel
(:class:`binlin.Sweep`), so a step that does not pivot does not factorise
either.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import IO, Any, overload

import numpy as np

from ..engine.driver import checked_method
from ..engine.sequence import Sweep
from ..errors import ParameterError, ProblemError
from .circuit import Circuit, NameMap, OperatingPoint
from .elements import CurrentSource, VoltageSource, check_flag

__all__ = ["DCSweep", "SweepMap", "dc_sweep", "ProgressBar", "UNVERIFIED"]

#: sweeps at least this long show a progress bar by default when stderr is a terminal
PROGRESS_MIN_STEPS = 100
#: the options of binlin.solve that a warm Sweep takes too: with only these
#: (and method "auto"), the steps share one factor kernel
SWEEP_OPTIONS = frozenset({"max_iter", "policy", "max_stall"})
#: the arguments of binlin.solve that the sweep sets itself at every step
_STEP_ARGUMENTS = {
    "init": "each step starts from the previous step's solution (warm_start=False: from "
    "the circuit's initial estimate)",
    "problem": "each step solves the circuit's MLCP with the step's source value",
}


class ProgressBar:
    """A dependency-free progress bar on a text stream (stderr by default),
    redrawn at most ten times a second and closed with a newline."""

    def __init__(
        self, total: int, label: str = "", stream: IO[str] | None = None, width: int = 30
    ) -> None:
        self.total = max(int(total), 1)
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.width = width
        self._last = -np.inf

    def update(self, done: int, note: str = "") -> None:
        now = time.perf_counter()
        if done < self.total and now - self._last < 0.1:
            return
        self._last = now
        filled = int(self.width * done / self.total)
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {done}/{self.total} {note}")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


#: a step's entry in :attr:`DCSweep.diode_states` when it has no verified operating point
UNVERIFIED = "unverified"


class SweepMap(NameMap):
    """A :class:`~binlin.circuits.NameMap` from each node or element name to
    an array over a sweep's steps (:attr:`DCSweep.voltages`, ...). It is
    keyed by name only: the steps are taken from the sweep itself
    (``sweep[k]``, ``sweep[i:j]``) or from each array."""

    key_hint = (
        "; each name's value is an array over the steps: take steps from it "
        "(sweep.voltages[name][i:j]) or from the sweep (sweep[i:j])"
    )


@dataclass(frozen=True)
class DCSweep:
    """The result of :func:`dc_sweep`: one :class:`OperatingPoint` per value.

    A step without a verified operating point (kept by ``throw=False``) is
    not a point of the curves: :attr:`voltages` and :attr:`currents` are
    NaN there and :attr:`diode_states` is ``"unverified"``, while the step's
    own :class:`OperatingPoint` (its status, solution and unverified
    iterate) stays in :attr:`points`. :attr:`success` says which steps are
    verified, and the repr how many are not.

    Attributes
    ----------
    source : str
        The swept source's name.
    values : ndarray
        The source values, in sweep order.
    points : tuple of OperatingPoint
        Each step's operating point, verified where :attr:`success` is true;
        an unverified step's holds what ``operating_point(throw=False)``
        returns (check ``point.success`` and ``point.solution.status``).
    """

    source: str
    values: np.ndarray
    points: tuple[OperatingPoint, ...] = field(repr=False)

    def __repr__(self) -> str:
        unverified = int(np.count_nonzero(~self.success))
        # a long sweep shows its first and last values, as numpy summarises
        values = np.array2string(
            self.values, separator=", ", threshold=8, edgeitems=3, max_line_width=sys.maxsize
        )
        return (
            f"DCSweep(source={self.source!r}, values={values}, steps={len(self)}, "
            f"unverified={unverified})"
        )

    def __len__(self) -> int:
        return len(self.points)

    @overload
    def __getitem__(self, k: int | np.integer) -> OperatingPoint: ...

    @overload
    def __getitem__(self, k: slice) -> DCSweep: ...

    def __getitem__(self, k: int | np.integer | slice) -> OperatingPoint | DCSweep:
        """Step ``k``'s operating point (negative ``k`` from the end), or for
        a slice the sweep of the steps it selects (a :class:`DCSweep`).

        Raises
        ------
        IndexError
            For a step the sweep does not have (as a sequence does: it also
            ends iteration over the sweep).
        ParameterError
            For an index that is neither an integer nor a slice (a float, a
            string, a list, a bool, None), or a slice that selects no step.
        """
        if isinstance(k, slice):
            steps = range(len(self))[k]
            if not steps:
                raise ParameterError(f"index: {k!r} selects none of the sweep's {len(self)} steps")
            return DCSweep(self.source, self.values[k].copy(), self.points[k])
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise ParameterError(
                f"index: {k!r} is not a step of the sweep: give an integer step "
                f"(0..{len(self) - 1}, negative from the end) or a slice of steps"
            )
        try:
            return self.points[k]
        except IndexError:
            raise IndexError(
                f"step {k}: the sweep has {len(self)} steps (0..{len(self) - 1}, or "
                f"-{len(self)}..-1 from the end)"
            ) from None

    @property
    def success(self) -> np.ndarray:
        """Whether each step's operating point is verified (all true unless
        the sweep ran with ``throw=False``)."""
        return np.array([p.success for p in self.points], dtype=bool)

    def _stack(self, attr: str, missing: Any) -> SweepMap:
        # an unverified step's iterate is not an operating point: it must not
        # show as one on a curve, so it is stacked as ``missing``
        ok = self.success
        names = getattr(self.points[0], attr)
        return SweepMap(
            {
                name: np.array(
                    [
                        getattr(p, attr)[name] if good else missing
                        for p, good in zip(self.points, ok, strict=True)
                    ]
                )
                for name in names
            }
        )

    @property
    def voltages(self) -> SweepMap:
        """Node name -> array of voltages over the steps (NaN at a step
        without a verified operating point): ``sweep.voltages["out"][k]``
        is ``v(out)`` at step ``k``."""
        return self._stack("voltages", np.nan)

    @property
    def currents(self) -> SweepMap:
        """Element name -> array of currents over the steps (NaN at a step
        without a verified operating point)."""
        return self._stack("currents", np.nan)

    @property
    def diode_states(self) -> SweepMap:
        """Diode name -> array of ``"on"`` / ``"off"`` over the steps
        (``"unverified"`` at a step without a verified operating point)."""
        return self._stack("diode_states", UNVERIFIED)

    @property
    def iterations(self) -> np.ndarray:
        """Pivot iterations of each step (0: the previous step's diode
        states were already right)."""
        return np.array([p.solution.iterations for p in self.points])

    @property
    def methods(self) -> tuple[str, ...]:
        """The method that solved each step (``"factor"``, or ``"lemke"``
        where ``"auto"`` fell back)."""
        return tuple(p.solution.method for p in self.points)

    def plot(self, **options: Any):
        """Plot with :func:`binlin.circuits.plot_sweep` (needs matplotlib)."""
        from .plot import plot_sweep

        return plot_sweep(self, **options)


def _source_values(element: VoltageSource | CurrentSource, values: Any) -> np.ndarray:
    """``values`` as floats, each read as ``set_value`` reads the source's
    value (numbers or netlist text such as ``"2m"``; no booleans, finite)."""
    try:
        raw = np.asarray(values, dtype=object)
    except ValueError as exc:  # numpy refuses some nested shapes
        raise ParameterError(
            f"values: cannot be read as a sequence of source values ({exc})"
        ) from None
    if raw.ndim != 1:
        raise ParameterError(
            f"values: expected a 1-D sequence of source values, got shape {raw.shape} "
            "(one sweep per call: give each sweep its own values)"
        )
    if raw.size == 0:
        raise ParameterError("values: need at least one value")
    xs = np.empty(raw.size)
    for k, x in enumerate(raw):
        try:
            xs[k] = element.read_value(x)
        except ProblemError as exc:
            raise ParameterError(f"values[{k}]: {exc}") from None
    return xs


def dc_sweep(
    circuit: Circuit,
    source: str,
    values: Any,
    *,
    method: str = "auto",
    tol: float | None = None,
    warm_start: bool = True,
    progress: bool | None = None,
    throw: bool = True,
    **options: Any,
) -> DCSweep:
    """Operating points of ``circuit`` as ``source`` takes each of ``values``.

    Parameters
    ----------
    circuit : Circuit
        The circuit (not modified).
    source : str
        Name of a voltage or current source.
    values : array_like, 1-D
        The source values (volts or amperes), in sweep order: numbers or
        netlist text (``"2m"``), each read as :meth:`Circuit.set_value` reads
        the source's value.
    method : str
        Passed to :func:`binlin.solve`; with ``"auto"`` (default) the steps
        share one factor kernel (:class:`binlin.Sweep`), so a step whose
        diodes keep their states reuses the factorisation of the step before.
    tol : float, optional
        Relative tolerance of each step's certificate (default ``1e-9``).
    warm_start : bool
        Start each step from the previous step's diode states (default);
        ``False`` starts every step from the circuit's initial estimate.
    progress : bool, optional
        Show a progress bar on stderr. Default: when stderr is a terminal
        and the sweep has at least 100 steps.
    throw : bool
        Raise :class:`~binlin.SolveError` naming the step if one is not
        verified (default). With ``False`` the sweep goes on and keeps the
        step's own point (status and solution) in ``points``, but not as a
        point of the curves: its voltages and currents are NaN and its
        diode states ``"unverified"`` (see :class:`DCSweep`).
    **options
        Further options of :func:`binlin.solve` (``max_iter``, ``policy``,
        ``max_stall``); not ``init`` or ``problem``, which the sweep sets at
        each step.

    Returns
    -------
    DCSweep

    Raises
    ------
    ProblemError
        For a ``circuit`` that is not a :class:`Circuit`, or a ``source``
        that is not a voltage or current source of the circuit.
    ParameterError
        For ``values`` that are not a non-empty 1-D sequence of values
        the source takes (``values[k]: ...`` names the first that is not),
        a ``method`` that is not one of :data:`binlin.METHODS`,
        ``warm_start``, ``progress`` or ``throw`` that is not a bool
        (``progress`` may be None), an option the sweep sets itself, or one
        :func:`binlin.solve` does not take.
    SolveError
        If a step has no verified operating point and ``throw`` is true
        (see :meth:`Circuit.operating_point`).
    """
    if not isinstance(circuit, Circuit):
        raise ProblemError(
            f"circuit: expected a binlin.circuits.Circuit, got {type(circuit).__name__}"
        )
    method = checked_method(method)
    warm_start = bool(check_flag(warm_start, "warm_start"))
    progress = check_flag(
        progress, "progress", "a bar when stderr is a terminal and the sweep is long"
    )
    throw = bool(check_flag(throw, "throw"))
    clash = sorted(set(options) & set(_STEP_ARGUMENTS))
    if clash:
        raise ParameterError(f"{clash[0]}: dc_sweep sets it itself: {_STEP_ARGUMENTS[clash[0]]}")
    if source not in circuit:  # also for a source that is not a name at all
        sources = [
            e.name for e in circuit.elements if isinstance(e, (VoltageSource, CurrentSource))
        ]
        raise ProblemError(
            f"source: {source!r} is not an element of the circuit; sweep one of its V or I "
            f"sources ({', '.join(sources) or 'it has none'})"
        )
    element = circuit[source]
    if not isinstance(element, (VoltageSource, CurrentSource)):
        raise ProblemError(
            f"source: {source!r} is a {type(element).__name__}; sweep a V or I source"
        )
    xs = _source_values(element, values)
    problem = circuit.to_lcp()
    show = (
        progress
        if progress is not None
        else (sys.stderr.isatty() and xs.size >= PROGRESS_MIN_STEPS)
    )
    bar = ProgressBar(xs.size, f"dc_sweep {element.name}") if show else None
    solver = None
    if method == "auto" and set(options) <= SWEEP_OPTIONS:
        # one factor kernel for every step: a step whose diodes keep their
        # states reuses the factorisation of the step before
        sweep = Sweep(problem, tol=tol, **options)
        solver = lambda p, init: sweep.solve(problem=p, init=init)  # noqa: E731
    points: list[OperatingPoint] = []
    previous = None
    try:
        for k, x in enumerate(xs):
            step = problem.with_q(circuit.mna.rhs({element.name: float(x)}))
            what = f"dc_sweep step {k} ({element.name} = {x:g})"
            op = circuit._solve_point(
                step,
                previous if warm_start else None,
                method,
                tol,
                throw,
                what,
                {element.name: float(x)},
                options,
                solver,
            )
            points.append(op)
            previous = op.solution
            if bar is not None:
                bar.update(k + 1, f"{element.name}={x:g}")
    finally:
        if bar is not None:
            bar.close()
    return DCSweep(element.name, xs, tuple(points))
