r"""Contact scenes: a gap profile, an elastic model and a control.

A scene is the paper's problem of section 2: zones with initial separation
``v`` (eq. 2), a weighting-function matrix ``W`` (eq. 1, m of displacement
per unit zone force) and either

* a total load ``F`` with the approach ``D`` unknown: the paper's form,
  eq. 9 / 14, the mixed LCP

  .. math::

      \begin{bmatrix} d \\ 0 \end{bmatrix}
      = \begin{bmatrix} W & \theta \\ \theta' & 0 \end{bmatrix}
        \begin{bmatrix} f \\ -D \end{bmatrix}
      + \begin{bmatrix} v \\ -F \end{bmatrix},
      \qquad f \ge 0,\ d \ge 0,\ f' d = 0,

  with one free row (equilibrium); its stored energy ``U = F D`` (eq. 26)
  falls at every iteration of the paper's method (section 5);
* or a prescribed approach ``D``: the plain LCP ``d = W f + (v - D)``.

**Model only what is needed.** Zones that cannot close under the given load
are left out before solving; the bound (rigorous, for ``f >= 0``):

* *load control*: if zone ``j`` is in contact, ``D = v_j + u_j``, and every
  zone ``i`` has ``d_i >= 0``, i.e. ``D <= v_i + u_i``. With ``u = W f``,
  ``f >= 0`` and ``sum f = F``, ``u_i <= F max_k W_ik`` and
  ``u_j >= F min_k W_jk``, so taking ``i`` the zone of least separation,

  .. math::

      v_j - \min v \;\le\; F \Big(\max_k W_{i^* k} - \min_k W_{jk}\Big)
      \qquad\text{for every zone } j \text{ in contact;}

  zones that violate it cannot close and are left out.
* *approach control*: with every ``W_jk >= 0`` (true for the default datum),
  ``u_j >= 0``, so a zone in contact has ``v_j <= D``; the others are left
  out. (With negative entries in ``W`` no zone is left out.)

The solution of the reduced problem is mapped back to every zone and the
certificate is recomputed on the *full* problem (every zone, the excluded
ones included, ``d`` evaluated by FFT for a Toeplitz ``W``) before success is
reported.

**Scaling** (the paper's section 8 warns that the test vector mixes forces
and distances). The engine solves in units where a zone force of
``F_s = F / m`` (the load spread evenly over the ``m`` modelled zones) is 1
and a length of ``L_s = W_max F_s`` (the largest self-displacement under that
force) is 1, so the diagonal of the scaled ``W`` is at most 1 and ``q`` is of
order 1. ``result.solution`` and ``result.problem`` are in these units; every
other field of the result is SI.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..arrays import real_array
from ..engine.driver import checked_options, solve
from ..errors import ProblemError, SolveError
from ..flags import check_flag
from ..operators import (
    GATHER_PIECE,
    AbstractOperator,
    BorderedOperator,
    DenseOperator,
    as_operator,
)
from ..problem import LCP
from ..solution import IterationRecord, Solution, Status, certify
from .block_toeplitz import BlockToeplitzOperator
from .checks import (
    CONTROL_HINT,
    choice,
    finite,
    finite_array,
    no_unknown_options,
    positive,
    scales_in_range,
    uniform_spacing,
    zone_mask,
)
from .influence import flamant_kernel, positive_definite_datum, strip_kernel
from .toeplitz import RestrictedToeplitzOperator, ToeplitzOperator

__all__ = [
    "ContactResult",
    "influence_contact",
    "line_contact",
    "result_verdict",
    "reversal_energy_fell",
    "unsolved",
]

#: relative slack on the exclusion bound, against rounding in W and v
_BOUND_SLACK = 1e-9
#: the summaries' note on a half-space's contact that reaches the edge of the grid
EDGE_NOTE = (
    "contact reaches the edge of the grid, where the model ends: it may extend beyond it "
    "(the grid may be too small for the load); extend the grid"
)


def unsolved(solution: Solution) -> SolveError:
    """The error a contact scene's ``throw`` raises for a result that is
    not verified, carrying the engine's ``solution``.

    Parameters
    ----------
    solution : Solution

    Returns
    -------
    SolveError
    """
    return SolveError(
        f"contact scene not solved: {solution.status.value}: {solution.message}",
        solution=solution,
    )


def result_verdict(success: bool, solution: Solution) -> str:
    """A contact result's verdict in words: the engine's
    (:attr:`binlin.Solution.verdict`), but ``"NOT verified"`` where the
    contact's own checks (force balance, the zones not modelled) fail on a
    certified solution.

    Parameters
    ----------
    success : bool
        The result's success: the solution's and the contact checks'.
    solution : Solution
        The engine's solution behind it.

    Returns
    -------
    str
    """
    return "NOT verified" if solution.success and not success else solution.verdict


@dataclass(frozen=True)
class ContactResult:
    """The outcome of a contact scene, in SI units.

    A result that is not verified (``success`` False) reports no contact
    state, as a truss reports none it could not verify (and as
    ``docs/new_system.md`` asks of every system): ``force``, ``pressure``,
    ``gap``, ``displacement``, ``total_force``, ``contact_width``,
    ``stored_energy`` and, under load control, ``approach`` are NaN,
    ``in_contact`` is all False and ``contact_regions`` is empty. The
    engine's last iterate stays in ``solution`` for inspection (scaled:
    ``force_scale``, ``length_scale``), and ``init=`` given the result
    continues from it.

    Attributes
    ----------
    x : ndarray
        Zone centres (m).
    force : ndarray
        Force carried by each zone (N/m for a plane-strain line contact, N in
        a beam scene).
    pressure : ndarray
        ``force / dx`` (Pa for a line contact).
    gap : ndarray
        Deformed separation ``d = v + u - D`` (eq. 2), zero in contact.
    displacement : ndarray
        ``u = W f`` (m), relative to the datum of ``W``.
    approach : float
        ``D`` (m); in plane strain it depends on the datum of the influence
        function (``ref_radius``), the forces do not.
    in_contact : ndarray of bool
        Zones in contact (none when not verified).
    total_force : float
        ``sum(force)``; equals the load (checked: ``force_balance_error``).
    load : float or None
        The prescribed load (``None`` under approach control).
    contact_width : float
        ``dx`` times the number of zones in contact (m).
    contact_regions : list of (float, float)
        ``(x_start, x_end)`` of each separate run of contact, zone edges (m).
    half_space : bool
        The zones are a window of an elastic half-plane (:func:`line_contact`),
        so nothing beyond the grid is modelled and a contact that reaches its
        edge may be cut off by it (:attr:`reaches_grid_edge`); False for a
        ``W`` given to :func:`influence_contact`, whose zones may be the
        whole body (a roll barrel).
    stored_energy : float
        Elastic strain energy ``f' u / 2`` (J/m for a line contact), which
        equals ``(F D - f'v) / 2`` (``u = D - v`` where ``f > 0``). Like
        ``displacement`` and ``approach`` it is measured on the datum of
        ``W``: a datum that adds ``c`` to every entry (in plane strain
        ``c = (2 / (pi E*)) ln(R'/R)`` for a ``ref_radius`` moved from ``R``
        to ``R'``) adds ``c F^2 / 2``, so only differences at one load are
        datum-free. (A beam or three-dimensional ``W`` has no such datum.)
    energy_history : ndarray
        The paper's ``U = F x D`` (eq. 26) at each iteration (empty under
        approach control, where there is no equality row); a record of the
        iterations made, kept when the result is not verified, as is
        ``energy_fell``.
    energy_fell : bool or None
        Whether ``U`` decreased strictly at every reversal iteration of the
        paper's method (vacuously True when the first estimate was already
        right); None where section 5 does not apply: under approach control,
        or when the iterates are not reversal iterations (``method="lemke"``,
        or a fallback to Lemke's pivots or to the exhaustive search), see
        :func:`reversal_energy_fell`.
    n_zones, n_modelled : int
        Zones in the scene, and zones that entered the LCP after leaving
        out those that cannot close.
    success : bool
        The solution is certified on the full problem, every zone included,
        and the total force equals the load.
    status : Status
        The engine's status (``NOT_VERIFIED`` if the full check failed).
    solution : Solution
        The binlin Solution of the full (scaled) problem: ``z = (f/F_s, -D/L_s)``
        (under load control ``D`` and the gaps measured from the least gap,
        on which the answer does not depend).
    problem : LCP
        The full scaled problem the certificate was computed on.
    force_scale, length_scale : float
        ``F_s`` and ``L_s`` of the internal scaling.
    force_balance_error : float
        ``|sum f - F| / F`` (0 under approach control), of the last iterate
        when the result is not verified: one of the checks behind
        ``success``.
    """

    x: np.ndarray
    force: np.ndarray
    pressure: np.ndarray
    gap: np.ndarray
    displacement: np.ndarray
    approach: float
    in_contact: np.ndarray
    total_force: float
    load: float | None
    contact_width: float
    contact_regions: list[tuple[float, float]]
    half_space: bool
    stored_energy: float
    energy_history: np.ndarray
    energy_fell: bool | None
    n_zones: int
    n_modelled: int
    success: bool
    status: Status
    solution: Solution = field(repr=False)
    problem: LCP = field(repr=False)
    force_scale: float = 1.0
    length_scale: float = 1.0
    force_balance_error: float = 0.0

    @property
    def peak_pressure(self) -> float:
        """``max(pressure)``."""
        return float(self.pressure.max(initial=0.0))

    @property
    def iterations(self) -> int:
        """Iterations of the pivot engine."""
        return self.solution.iterations

    @property
    def reaches_grid_edge(self) -> bool:
        """Whether the first or the last zone is in contact: the contact
        reaches the edge of the modelled grid (every zone in contact
        included). For a window of a half-plane (:attr:`half_space`) the
        contact may then extend beyond the grid, which may be too small for
        the load; :meth:`summary` says so."""
        return bool(self.in_contact[0] or self.in_contact[-1])

    def summary(self) -> str:
        """A few lines: the verdict and, for a verified result, the contact,
        force balance and energy, with a note when a half-plane's contact
        reaches the edge of the grid; for one not verified, that no state is
        reported and why."""
        verdict = f"{result_verdict(self.success, self.solution)} ({self.status.value})"
        if not self.success:
            why = (
                f"the force balance failed (error {self.force_balance_error:.1e})"
                if self.solution.success
                else self.solution.message
            )
            return (
                f"{verdict}; no contact state reported (its fields are NaN; the last iterate, "
                f"in scaled units, is in .solution); modelled {self.n_modelled} of "
                f"{self.n_zones} zones, {self.iterations} iterations\n{why}"
            )
        if self.energy_fell is None:
            fell = (
                "n/a (approach control)"
                if self.load is None
                else "n/a (not the paper's reversal iterations)"
            )
        else:
            fell = "yes" if self.energy_fell else "NO"
        edge = f"\n{EDGE_NOTE}" if self.half_space and self.reaches_grid_edge else ""
        return (
            f"{verdict}; "
            f"{int(self.in_contact.sum())} of {self.n_zones} zones in contact "
            f"({len(self.contact_regions)} region(s), width {self.contact_width:.4g} m); "
            f"modelled {self.n_modelled} zones\n"
            f"approach D = {self.approach:.6g} m, total force {self.total_force:.6g} "
            f"(balance error {self.force_balance_error:.1e}), "
            f"peak pressure {self.peak_pressure:.6g}; "
            f"{self.iterations} iterations, energy fell every iteration: {fell}"
            f"{edge}"
        )


def _finite_vector(v: Any, n: int, name: str) -> np.ndarray:
    arr = real_array(v, name)
    if arr.shape != (n,):
        raise ProblemError(f"{name}: expected shape ({n},) to match x, got {arr.shape}")
    return finite_array(arr, name, copy=False)


def _row_extremes(op: AbstractOperator) -> tuple[np.ndarray, np.ndarray]:
    """``(max_j W[i, j], min_j W[i, j])`` for every row, in the memory of
    what ``W`` holds: from its structure (a Toeplitz or block-Toeplitz
    ``W``), its sparse matrix (``O(nnz)``, the implicit zeros counted), or
    else its rows in pieces of ``GATHER_PIECE`` entries."""
    if isinstance(op, (ToeplitzOperator, RestrictedToeplitzOperator, BlockToeplitzOperator)):
        return op.row_extremes()
    every = np.arange(op.n)
    if op.sparse:
        S = op.sparse_block(every, every).tocsr()
        return S.max(axis=1).toarray().ravel(), S.min(axis=1).toarray().ravel()
    rmax, rmin = np.empty(op.n), np.empty(op.n)
    step = max(1, GATHER_PIECE // op.n)
    for i in range(0, op.n, step):
        rows = op.block(every[i : i + step], every)
        rmax[i : i + step], rmin[i : i + step] = rows.max(axis=1), rows.min(axis=1)
    return rmax, rmin


class _ScaledOperator(AbstractOperator):
    """``factor W[K, K]`` of an operator ``W`` (``K`` every zone when
    None), read from ``W`` piece by piece as the engine asks: a sparse or
    lazy ``W`` is never copied or made dense, and each block, product or
    diagonal costs what ``W``'s own does (a product one of ``W`` on a
    vector that is zero off ``K``).

    Parameters
    ----------
    op : AbstractOperator
        ``W``.
    factor : float
        Positive.
    keep : ndarray of int, optional
        ``K``, increasing zone indices.
    """

    entries_checked = True  # read through the operator's own checked methods

    def __init__(self, op: AbstractOperator, factor: float, keep: np.ndarray | None = None):
        self.op, self.factor, self.keep = op, factor, keep
        m = op.n if keep is None else keep.size
        self.shape = (m, m)
        self.symmetric = op.symmetric
        self.sparse = op.sparse

    def restrict(self, keep: np.ndarray) -> _ScaledOperator:
        """The same scaling of ``W`` on the zones ``keep`` of this one."""
        return _ScaledOperator(self.op, self.factor, keep if self.keep is None else self.keep[keep])

    def _zones(self, idx: np.ndarray) -> np.ndarray:
        return idx if self.keep is None else self.keep[idx]

    def _through(self, product: Any, x: np.ndarray) -> np.ndarray:
        """``factor (W y)[K]`` for ``y`` that is ``x`` on ``K`` and zero
        elsewhere, by ``product`` (one of ``W``'s products)."""
        if self.keep is None:
            return self.factor * product(x)
        y = np.zeros(self.op.n)
        y[self.keep] = x
        return self.factor * product(y)[self.keep]

    def _block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return self.factor * self.op.block(self._zones(rows), self._zones(cols))

    def _sparse_block(self, rows: np.ndarray, cols: np.ndarray) -> Any:
        return self.factor * self.op.sparse_block(self._zones(rows), self._zones(cols))

    def _columns(self, cols: np.ndarray) -> np.ndarray:
        if self.keep is None:
            return self.factor * self.op.columns(cols)
        return super()._columns(cols)

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        return self._through(self.op.matvec, x)

    def _fast_matvec(self, x: np.ndarray) -> np.ndarray:
        return self._through(self.op.fast_matvec, x)

    def _abs_matvec(self, x: np.ndarray) -> np.ndarray:
        return self._through(self.op.abs_matvec, x)

    def _diagonal(self) -> np.ndarray:
        d = self.op.diagonal()
        return self.factor * (d if self.keep is None else d[self.keep])

    def _column_abs_max(self, cols: np.ndarray) -> np.ndarray:
        if self.keep is None:  # kept by W
            return self.factor * self.op.column_abs_max(cols)
        return super()._column_abs_max(cols)

    def _column_abs_max_cost(self, todo: int) -> float:
        if self.keep is None:
            return self.op._column_abs_max_cost(todo)
        return super()._column_abs_max_cost(todo)

    def norm_inf_cost(self) -> float:
        return self.op.norm_inf_cost()


def _scaled(op: AbstractOperator, factor: float) -> AbstractOperator:
    if isinstance(op, ToeplitzOperator):
        return ToeplitzOperator(op.kernel * factor)
    if isinstance(op, DenseOperator):  # an n x n W is held already: scaled as a whole
        return DenseOperator(op.M * factor, symmetric=op.symmetric)
    return _ScaledOperator(op, factor)


def _restrict(op: AbstractOperator, keep: np.ndarray) -> AbstractOperator:
    if keep.size == op.n:
        return op
    if isinstance(op, (ToeplitzOperator, _ScaledOperator)):
        return op.restrict(keep)
    return DenseOperator(op.block(keep, keep), symmetric=op.symmetric)


def _full_w(full: LCP, Wf: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``w = M z + q`` of the full scene ``full`` from ``Wf``, the product
    of its zones' block ``W_s`` with the zones' part of ``z``: the terms
    of :class:`~binlin.BorderedOperator`'s product, in its order (so ``w``
    is the one ``full.operator.matvec`` gives), where the scene needs
    ``W_s f`` for the displacement too and one product of ``W`` serves
    both."""
    op = full.operator
    if not isinstance(op, BorderedOperator):
        return Wf + full.q
    m = op.m
    return np.concatenate([Wf + op.B @ z[m:], op.C @ z[:m] + op.D @ z[m:]]) + full.q


def _closable(
    op: AbstractOperator, v: np.ndarray, load: float | None, approach: float | None, reduce: bool
) -> np.ndarray:
    """Indices of the zones that can close (the bound of the module
    docstring); every zone when ``reduce`` is False."""
    n = op.n
    if not reduce:
        return np.arange(n)
    rmax, rmin = _row_extremes(op)
    slack = _BOUND_SLACK * float(np.abs(v).max())
    if load is not None:
        i_star = int(np.argmin(v))
        with np.errstate(over="ignore"):  # an infinite bound keeps every zone
            bound = load * (rmax[i_star] - rmin)
        return np.flatnonzero(v - v[i_star] <= bound * (1 + _BOUND_SLACK) + slack)
    assert approach is not None
    if rmin.min() >= 0.0:  # u >= 0 for every f >= 0
        return np.flatnonzero(v <= approach + max(slack, _BOUND_SLACK * abs(approach)))
    return np.arange(n)


def _regions(x: np.ndarray, dx: float, mask: np.ndarray) -> list[tuple[float, float]]:
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(x[s] - dx / 2), float(x[e] + dx / 2)) for s, e in zip(starts, ends, strict=True)]


def _remap_trace(
    trace: tuple[IterationRecord, ...], rows: np.ndarray
) -> tuple[IterationRecord, ...]:
    """Iteration records with the reduced problem's row indices replaced by
    the full problem's."""
    out = []
    for r in trace:
        out.append(
            IterationRecord(
                r.iteration,
                rows[r.toggled],
                r.n_infeasible,
                r.n_active,
                r.rule,
                r.energy,
                r.objective,
                r.seconds,
            )
        )
    return tuple(out)


#: trace rules of the paper's reversal iterations (section 4.2): the starts
#: (the first estimate; the re-evaluation of the answer that polishes it)
#: and the steps that reverse mis-specified zones, whose stored energy
#: section 5 shows to fall
_REVERSAL_STARTS = frozenset({"init", "polish"})
_REVERSAL_STEPS = frozenset({"block", "single"})


def reversal_trace(trace: tuple[IterationRecord, ...]) -> bool:
    """Whether every record of ``trace`` is a start or a reversal of zones
    (the paper's iterations), not Lemke's pivots or an exhaustive search."""
    return all(r.rule in _REVERSAL_STARTS | _REVERSAL_STEPS for r in trace)


def reversal_energy_fell(trace: tuple[IterationRecord, ...]) -> bool | None:
    """Whether the stored energy ``U = F x D`` (eq. 26) fell strictly at
    every reversal step of ``trace`` (vacuously True when the first estimate
    was the answer).

    None where section 5 says nothing: without an energy (no equality row:
    approach control) or when the trace holds iterates that are not the
    paper's reversal iterations (Lemke's pivots, the exhaustive search of a
    small problem), whose energy need not fall.
    """
    if not trace or any(r.energy is None for r in trace):
        return None
    if not reversal_trace(trace):
        return None
    energy = np.array([r.energy for r in trace], dtype=float)
    return all(
        bool(energy[k] < energy[k - 1])
        for k in range(1, len(trace))
        if trace[k].rule in _REVERSAL_STEPS
    )


def _init_rows(init: Any, n: int, keep: np.ndarray) -> Any:
    """Translate ``init`` (zone mask of the scene, or a previous result) into
    the reduced problem's row indices."""
    if init is None:
        return None
    if isinstance(init, ContactResult):
        if init.n_zones != n:
            raise ProblemError(
                f"init: the previous ContactResult has {init.n_zones} zones, this scene {n}"
            )
        # its solution's branch choice: in_contact of a verified result, and
        # the last iterate of one that is not (which reports no contact)
        mask = init.solution.active[:n]
    else:
        mask = zone_mask(init, (n,), "init", "ContactResult")
    return np.flatnonzero(mask[keep])


def influence_contact(
    W: Any,
    gap: Any,
    load: float | None = None,
    *,
    approach: float | None = None,
    x: Any = None,
    dx: float = 1.0,
    reduce: bool = True,
    method: str = "auto",
    init: Any = None,
    tol: float | None = None,
    max_iter: int | None = None,
    policy: str | None = None,
    throw: bool = False,
    **unknown: Any,
) -> ContactResult:
    """Solve a contact scene for any weighting-function matrix ``W``.

    Parameters
    ----------
    W : array_like, scipy sparse matrix or AbstractOperator, shape (n, n)
        Displacement of zone ``i`` per unit force on zone ``j`` (symmetric
        by the reciprocal theorem). Only a dense array is held as an
        ``n x n`` matrix: a sparse ``W`` stays sparse (``O(nnz)`` memory)
        and an operator lazy, read through its own blocks, products and
        diagonal; the row extremes of the exclusion bound come from its
        structure where it has one (:class:`ToeplitzOperator`,
        :class:`~binlin.contact.block_toeplitz.BlockToeplitzOperator`,
        :class:`~binlin.contact.toeplitz.RestrictedToeplitzOperator`), its
        stored entries when sparse, else its rows in pieces of bounded size
        (``n^2`` work, bounded memory).
    gap : array_like, shape (n,)
        Initial separation ``v`` (m), eq. 2.
    load : float, optional
        Total force ``F`` (positive); the approach is then unknown.
    approach : float, optional
        Prescribed approach ``D`` instead of a load (a plain LCP). Its
        answer is unique only when ``W`` is positive definite; that is not
        checked here (it costs O(n^3) for a general ``W``), and with another
        ``W`` the one returned is certified but may not be the physical one.
        Load control needs ``W`` positive definite only on forces that sum
        to zero.
    x : array_like, optional
        Zone positions, reported back (default ``dx * arange(n)``).
    dx : float
        Zone width, for ``pressure = force / dx`` and the contact width.
    reduce : bool
        Leave out zones that cannot close (see the module docstring).
    method, init, tol, max_iter, policy, throw
        As for :func:`binlin.solve`; ``init`` is a boolean mask over the
        zones assumed in contact, or a previous :class:`ContactResult`
        (warm start from its solution's branch choice, also when it was not
        verified). With ``throw`` a result that is not verified raises
        :class:`~binlin.SolveError` instead.
    **unknown
        Refused with a :class:`~binlin.ParameterError` naming them and
        listing the options, as by :func:`binlin.solve`.

    Returns
    -------
    ContactResult

    Raises
    ------
    ProblemError
        For a ``W`` with no zones, not symmetric or with a non-positive
        diagonal, ``gap`` or ``x`` not of length ``n`` or not finite, a
        non-positive load or ``dx`` (a boolean or a complex number with a
        non-zero imaginary part included), both or neither of ``load`` and
        ``approach``, or an ``init`` that is neither a boolean mask over the
        zones nor a previous :class:`ContactResult`.
    ParameterError
        For bad solver options or an unknown keyword, a ``reduce`` or
        ``throw`` that is not a bool, or when a scale of the scene or of
        what it reports (zone force and length, displacement and approach,
        stored energy ``F x D``, pressure) leaves the floating-point range;
        it names the input contributing most to it: ``load`` or
        ``approach``, ``W``, ``gap`` or ``dx``.
    SolveError
        With ``throw``, when the result is not verified; the Solution is
        its ``solution``.
    """
    t0 = time.perf_counter()
    no_unknown_options(unknown, influence_contact)
    try:
        op = as_operator(W)
    except ProblemError as exc:  # as_operator names its argument M; here it is W
        raise ProblemError(f"W: {str(exc).removeprefix('M: ')}") from None
    n = op.n
    if n == 0:
        raise ProblemError("W: has no zones; a contact scene needs at least one zone")
    if not op.symmetric:
        raise ProblemError("W: an influence matrix must be symmetric (reciprocal theorem)")
    v = _finite_vector(gap, n, "gap")
    dx = positive(dx, "dx", "the zone width, for the pressure and the contact width")
    xs = dx * np.arange(n) if x is None else _finite_vector(x, n, "x")
    F, Dp = _control(load, approach)
    diag = op.diagonal()
    if np.any(diag <= 0):
        raise ProblemError("W: its diagonal must be positive (a zone moves away from its own load)")
    w_max = float(diag.max())
    return _scene(
        op,
        v,
        xs,
        dx,
        F,
        Dp,
        w_max,
        ("W (its largest diagonal entry)", w_max, 1.0, "give W in m per unit zone force"),
        ("dx", dx, "give the zone width in m"),
        t0,
        half_space=False,
        reduce=reduce,
        method=method,
        init=init,
        tol=tol,
        max_iter=max_iter,
        policy=policy,
        throw=throw,
    )


def _control(load: Any, approach: Any) -> tuple[float | None, float | None]:
    """The checked ``(load, approach)``, exactly one of them a float."""
    if (load is None) == (approach is None):
        raise ProblemError(
            "load, approach: give exactly one (a total load, or a prescribed approach)"
        )
    if load is not None:
        return positive(load, "load", "a contact needs a compressive total load (load > 0)"), None
    return None, finite(approach, "approach", "the prescribed approach of the bodies")


def _check_scales(
    F: float | None,
    Dp: float | None,
    m: int,
    w_max: float,
    g_max: float,
    g_all: float,
    modulus: tuple[str, float, float, str],
    width: tuple[str, float, str],
    Fs: float,
    Ls: float,
) -> None:
    """The scene's internal scales, and those of what it reports, as normal
    floats (:func:`~binlin.contact.checks.scales_in_range`).

    ``modulus`` is ``(name, value, exponent, hint)`` with ``W ~ value^exponent``
    (``E_star`` and -1 for a line contact, ``W`` itself and 1 otherwise);
    ``g_max`` is the largest ``|v|`` behind ``L_s``, ``g_all`` that of every
    zone. Under load control a zone in contact has
    ``|D| = |v_j + u_j| <= g_max + F w_max`` (``u_j`` at most ``F`` times
    the largest entry of ``W``, its diagonal's for a positive definite
    ``W``), so ``F x D`` and ``f'u / 2`` are at most ``F (g_max + F w_max)``;
    under approach control the modelled zones carry about ``m F_s`` with
    displacements of about ``L_s``. Each scale's powers are those of the
    control, the modulus, the gap and the zone width."""
    name, value, exponent, hint = modulus
    dx_name, dx, dx_hint = width
    # numpy floats: a scale out of range comes out inf or 0 (reported below),
    # not as an exception
    Fs_, Ls_, w, dx_ = (np.float64(a) for a in (Fs, Ls, w_max, dx))
    scales: dict[str, tuple[float, tuple[float, ...]]]
    with np.errstate(all="ignore"):
        if F is not None:
            F_ = np.float64(F)
            # the displacement and D: from the load, or from the gaps' datum
            by = (1.0, exponent, 0.0) if F_ * w >= g_max else (0.0, 0.0, 1.0)
            reach = g_max + F_ * w
            scales = {
                "force": (Fs_, (1.0, 0.0, 0.0, 0.0)),
                "length": (Ls_, (1.0, exponent, 0.0, 0.0)),
                "compliance": (1.0 / w, (0.0, -exponent, 0.0, 0.0)),  # F_s / L_s
                "displacement": (reach, (*by, 0.0)),
                # q = v / L_s, next to entries of order 1 (zero gaps are fine)
                "gap-to-length": (np.maximum(g_all / Ls_, 1.0), (-1.0, -exponent, 1.0, 0.0)),
                "energy": (F_ * reach, (by[0] + 1.0, by[1], by[2], 0.0)),
                "pressure": (F_ / dx_, (1.0, 0.0, 0.0, -1.0)),
            }
        else:
            assert Dp is not None
            by = (1.0, 0.0, 0.0) if abs(Dp) >= g_all else (0.0, 0.0, 1.0)  # L_s
            total = max(m, 1) * Fs_  # the force the modelled zones carry
            scales = {
                "length": (Ls_, (*by, 0.0)),
                "force": (Fs_, (by[0], -exponent, by[2], 0.0)),
                "compliance": (1.0 / w, (0.0, -exponent, 0.0, 0.0)),
                "total-force": (total, (by[0], -exponent, by[2], 0.0)),
                "energy": (total * Ls_, (2 * by[0], -exponent, 2 * by[2], 0.0)),
                "pressure": (total / dx_, (by[0], -exponent, by[2], -1.0)),
            }
    gap_hint = (
        "give gaps measured from near the first contact, in m (the approach is measured "
        "on their datum)"
    )
    control = F if F is not None else Dp
    assert control is not None
    inputs = (
        ("load" if F is not None else "approach", control, CONTROL_HINT),
        (name, value, hint),
        ("gap (its largest magnitude)", g_all, gap_hint),
        (dx_name, dx, dx_hint),
    )
    scales_in_range(inputs, **scales)


def _scene(
    op: AbstractOperator,
    v: np.ndarray,
    xs: np.ndarray,
    dx: float,
    F: float | None,
    Dp: float | None,
    w_max: float,
    modulus: tuple[str, float, float, str],
    width: tuple[str, float, str],
    t0: float,
    *,
    half_space: bool,
    reduce: bool,
    method: str,
    init: Any,
    tol: float | None,
    max_iter: int | None,
    policy: str | None,
    throw: bool,
) -> ContactResult:
    """The scene of :func:`influence_contact` for checked inputs (``w_max``:
    the largest diagonal entry of ``op``, positive); ``modulus`` and
    ``width`` name the inputs that set the scale of ``W`` and the zone width
    (see :func:`_check_scales`); ``half_space``: the zones are a window of
    a half-plane (:attr:`ContactResult.half_space`)."""
    n = op.n
    # checked even when no zone can close and nothing is solved
    tol_eff, _ = checked_options(method, tol, max_iter, policy)
    throw = bool(check_flag(throw, "throw"))
    keep = _closable(op, v, F, Dp, bool(check_flag(reduce, "reduce")))
    m = keep.size
    init_rows = _init_rows(init, n, keep)  # checked even when no zone can close

    # scales (section 8): unit force F_s per zone, unit length W_max F_s; the
    # largest gap that sets them (a modelled zone's under load control, any
    # zone's under approach control)
    g_all = float(np.abs(v).max())
    g_max = float(np.abs(v[keep]).max(initial=0.0)) if F is not None else g_all
    if F is not None:
        Fs = F / max(m, 1)
        Ls = w_max * Fs
    else:
        assert Dp is not None
        Ls = max(Dp - float(v.min()), g_all, abs(Dp), np.finfo(float).tiny)
        Fs = Ls / w_max
    _check_scales(F, Dp, m, w_max, g_max, g_all, modulus, width, Fs, Ls)
    D_given = 0.0 if Dp is None else Dp  # the approach, under approach control
    # under load control the answer does not depend on the gaps' datum, so
    # they are measured from the least: an offset far above the deformation
    # would otherwise set the tolerance of every row and let a wrong contact
    # pass (the approach is measured back on the given datum)
    v0 = float(v.min()) if F is not None else 0.0
    Ws = _scaled(op, Fs / Ls)
    vs = (v - v0) / Ls
    if F is not None:
        full = LCP(
            BorderedOperator(Ws, np.ones((n, 1))),
            np.append(vs, -F / Fs),
            free=[n],
            name="contact (load)",
        )
    else:
        full = LCP(Ws, vs - D_given / Ls, name="contact (approach)")

    if m == 0:  # approach control with no zone able to close: nothing to solve
        z = np.zeros(n)
        Wf = Ws.matvec(z)
        w = _full_w(full, Wf, z)
        cert = certify(full, z, w, tol=tol_eff)
        sol = Solution(
            z,
            w,
            np.zeros(n, bool),
            np.full(n, -1, np.int8),
            cert.ok,
            Status.SOLVED if cert.ok else Status.NOT_VERIFIED,
            0,
            (),
            "none",
            time.perf_counter() - t0,
            cert,
            full,
        )
    else:
        Wk = _restrict(Ws, keep)
        if F is not None:
            red = LCP(BorderedOperator(Wk, np.ones((m, 1))), np.append(vs[keep], -F / Fs), free=[m])
            rows = np.append(keep, n)
        else:
            red = LCP(Wk, vs[keep] - D_given / Ls)
            rows = keep
        rsol = solve(
            red,
            method=method,
            init=init_rows,
            tol=tol_eff,
            max_iter=max_iter,
            policy=policy,
        )
        z = np.zeros(full.n)
        z[rows] = rsol.z
        Wf = Ws.matvec(z[:n])  # one product for w on every zone and for u
        w = _full_w(full, Wf, z)
        cert = certify(full, z, w, tol=tol_eff)  # every zone, the excluded ones included
        active = np.zeros(full.n, bool)
        active[rows] = rsol.active
        state = np.full(full.n, -1, np.int8)
        state[rows] = rsol.state
        w[active] = 0.0
        status = rsol.status
        if status is Status.SOLVED and not cert.ok:
            status = Status.NOT_VERIFIED
        sol = Solution(
            z,
            w,
            active,
            state,
            bool(rsol.success and cert.ok),
            status,
            rsol.iterations,
            _remap_trace(rsol.trace, rows),
            rsol.method,
            time.perf_counter() - t0,
            cert,
            full,
        )

    f = sol.z[:n] * Fs
    balance = abs(float(f.sum()) - F) / F if F is not None else 0.0
    success = bool(sol.success and balance <= max(tol_eff, 1e-12) * 10)
    if success:
        D = float(-sol.z[n] * Ls + v0) if F is not None else D_given
        u = Wf * Ls
        d = sol.w[:n] * Ls
        in_contact = sol.active[:n].copy()
    else:  # no state is reported (the iterate stays in sol)
        f, u, d = (np.full(n, np.nan) for _ in range(3))
        D = np.nan if F is not None else D_given
        in_contact = np.zeros(n, bool)
    energy = (sol.energy_history * Fs * Ls + F * v0) if F is not None else np.empty(0)
    result = ContactResult(
        x=xs,
        force=f,
        pressure=f / dx,
        gap=d,
        displacement=u,
        approach=D,
        in_contact=in_contact,
        total_force=float(f.sum()),
        load=F,
        contact_width=float(in_contact.sum() * dx) if success else np.nan,
        contact_regions=_regions(xs, dx, in_contact),
        half_space=half_space,
        stored_energy=float(0.5 * f @ u),
        energy_history=energy,
        energy_fell=reversal_energy_fell(sol.trace),
        n_zones=n,
        n_modelled=m,
        success=success,
        status=sol.status,
        solution=sol,
        problem=full,
        force_scale=Fs,
        length_scale=Ls,
        force_balance_error=balance,
    )
    if throw and not success:
        raise unsolved(sol)
    return result


def line_contact(
    x: Any,
    gap: Any,
    E_star: float,
    load: float | None = None,
    *,
    approach: float | None = None,
    influence: str = "strip",
    ref_radius: float | None = None,
    operator: str = "toeplitz",
    reduce: bool = True,
    method: str = "auto",
    init: Any = None,
    tol: float | None = None,
    max_iter: int | None = None,
    policy: str | None = None,
    throw: bool = False,
    **unknown: Any,
) -> ContactResult:
    r"""Frictionless plane-strain line contact of a body on a flat.

    Parameters
    ----------
    x : array_like, shape (n,)
        Uniformly spaced zone centres (m).
    gap : array_like, shape (n,)
        Initial separation ``v`` at ``x`` (m), eq. 2 (the combined profile
        of both bodies).
    E_star : float
        Effective modulus (Pa), ``1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2``
        (:func:`~binlin.contact.combined_modulus`).
    load : float
        Total force per unit length (N/m), positive.
    approach : float, optional
        A prescribed approach ``D`` (m) instead of ``load`` (plain LCP).
    influence : {"strip", "flamant"}
        ``"strip"``: uniform pressure on each zone, the paper's eq. 49
        (:func:`~binlin.contact.strip_kernel`); ``"flamant"``: point forces
        at the zone centres (:func:`~binlin.contact.flamant_kernel`).
    ref_radius : float, optional
        Datum of the plane-strain displacement (m): zero displacement at this
        distance from a load; default the span of the grid, ``n dx`` (the
        zones' extent edge to edge, ``x[-1] - x[0] + dx``). Changes ``D``
        (and ``displacement``, ``stored_energy``), not the forces. Under
        approach control it must make ``W`` positive definite, i.e. exceed
        the grid's logarithmic capacity (just under a quarter of the span):
        tested exactly in a few FFT products
        (:func:`~binlin.contact.influence.positive_definite_datum`).
    operator : {"toeplitz", "dense"}
        Hold ``W`` as its kernel (lazy, O(n) memory) or as a dense array.
    reduce : bool
        Leave out zones that cannot close under the load (rigorous bound, see
        :mod:`binlin.contact.scene`); the answer is verified on every zone.
    method, init, tol, max_iter, policy, throw
        As for :func:`binlin.solve`, and as for
        :func:`~binlin.contact.surface_contact` (``init``: zone mask or
        previous result; ``throw``: raise :class:`~binlin.SolveError` for a
        result that is not verified).
    **unknown
        Refused with a :class:`~binlin.ParameterError` naming them and
        listing the options, as by :func:`binlin.solve`.

    Returns
    -------
    ContactResult
        ``pressure`` (Pa), ``approach`` (m), ``in_contact``, ``solution`` and
        the other fields listed there (NaN when the result is not verified);
        ``reaches_grid_edge`` tells whether the contact reaches the first or
        last zone, where the grid may be too small for the load.

    Raises
    ------
    ProblemError
        For a non-uniform or non-increasing grid, a non-positive modulus or
        load (a boolean or a complex number with a non-zero imaginary part
        included), NaN in the profile, ``gap`` not shaped like ``x``, an
        unknown ``influence`` or ``operator``, or an ``init`` that is neither
        a boolean zone mask nor a previous result; for a
        modulus so small that the influence function overflows; for a
        ``ref_radius`` under which a zone moves away from its own load, or,
        under approach control, one for which ``W`` is not positive definite
        (a prescribed approach then has more than one answer).
    ParameterError
        For bad solver options or an unknown keyword, a ``reduce`` or
        ``throw`` that is not a bool, or when a scale of the scene or of
        what it reports (zone force and length, displacement and approach,
        stored energy, pressure) leaves the floating-point range; it names
        the input contributing most to it: ``load`` or ``approach``,
        ``E_star``, ``gap`` or ``x``.
    SolveError
        With ``throw``, when the result is not verified; the Solution is
        its ``solution``.

    Examples
    --------
    >>> import numpy as np
    >>> from binlin.contact import line_contact
    >>> x = np.linspace(-1e-3, 1e-3, 201)
    >>> r = line_contact(x, x**2 / (2 * 0.01), 1e11, 1e5)
    >>> r.success, round(r.total_force)
    (True, 100000)
    """
    t0 = time.perf_counter()
    no_unknown_options(unknown, line_contact)
    xs, dx = uniform_spacing(x)
    v = _finite_vector(gap, xs.size, "gap")
    E_star = positive(E_star, "E_star", "give the effective modulus in Pa (combined_modulus)")
    if ref_radius is not None:
        ref_radius = positive(ref_radius, "ref_radius", "give a distance in m")
    kernels = {"strip": strip_kernel, "flamant": flamant_kernel}
    influence = choice(influence, "influence", tuple(kernels))
    operator = choice(operator, "operator", ("toeplitz", "dense"))
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below
        column = kernels[influence](xs.size, dx, E_star, ref_radius)
    if not np.all(np.isfinite(column)):
        raise ProblemError(
            f"E_star: {E_star!r} Pa is so small that the influence function (1 / E_star) "
            "overflows; give the effective modulus in Pa"
        )
    if not column[0] > 0:
        # the datum (zero displacement) lies within about a zone of the load,
        # so a zone would move away from its own load
        raise ProblemError(
            f"ref_radius: {ref_radius!r} m is too small for zones {dx:.3g} m wide (a zone "
            "would move away from its own load); give a distance of the order of the "
            f"grid's span, {xs.size * dx:.3g} m (the default)"
        )
    toeplitz = ToeplitzOperator(column)
    F, Dp = _control(load, approach)
    # approach control needs W positive definite: the exact test costs a few
    # FFT products (positive_definite_datum), where Levinson's would cost n^2
    if Dp is not None and not positive_definite_datum(xs.size, dx, ref_radius, influence):
        span = xs.size * dx
        R = span if ref_radius is None else ref_radius
        raise ProblemError(
            f"ref_radius: with {R!r} m W is not positive definite (the datum must lie beyond "
            "the grid's logarithmic capacity, just under a quarter of its span "
            f"{span:.3g} m), so a prescribed approach has more than one answer; give a "
            f"larger ref_radius (the default is the span, {span:.3g} m) or prescribe the "
            "load instead"
        )
    W: AbstractOperator = toeplitz
    if operator == "dense":
        W = DenseOperator(toeplitz.to_dense(), symmetric=True)
    return _scene(
        W,
        v,
        xs,
        dx,
        F,
        Dp,
        float(column[0]),
        ("E_star", E_star, -1.0, "give the modulus in Pa, on the scale of the load and the gaps"),
        ("x (its zone width)", dx, "give the zone centres in m"),
        t0,
        half_space=True,
        reduce=reduce,
        method=method,
        init=init,
        tol=tol,
        max_iter=max_iter,
        policy=policy,
        throw=throw,
    )
