r"""Pin-jointed trusses of elastic-plastic members (holonomic, after Maier).

A member is elastic while its force lies inside its yield range and yields
(plastic elongation at constant force, or with linear hardening) at the
limits: a *wire* yields only in tension (two branches: elastic, yielding),
a *bar* in tension and in compression (three branches: compressive yield,
elastic, tensile yield). This is the paper's first example of a binary
nonlinearity (section 1) and its "ternary nonlinearities" (section 8).

The state under given loads is the solution of a box MLCP in member forces
with the displacements as equality rows (default), or of Maier's LCP in
plastic multipliers with the displacements eliminated, ``M = H + N'ZN``,
``q = r - N'Q_E`` (:mod:`binlin.plasticity.formulation`,
``docs/plasticity.md``). Proportional loading ``alpha P`` is followed
exactly from zero through first yield to collapse by event-to-event
continuation in ``alpha`` (:meth:`Truss.load_path`); the collapse factor
is also available from the limit-analysis LP (:meth:`Truss.collapse_factor`
with ``method="lp"``).

Units are the caller's, consistently (SI: m, N, Pa).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from time import perf_counter
from typing import Any

import numpy as np

from ..arrays import real_array, real_number
from ..engine.driver import checked_method
from ..engine.driver import solve as engine_solve
from ..engine.factor import FactorKernel
from ..engine.kernel import ACTIVE, LOWER, UPPER, SingularBlock
from ..engine.linalg import RCOND_MIN, Factor, factorize, refine
from ..engine.sparse import SparseFactor
from ..errors import NumericalError, ParameterError, ProblemError, SolveError
from ..flags import check_flag
from ..problem import LCP
from ..solution import DEFAULT_TOL, Solution, Status
from ..system import BinarySystem, Branch
from .formulation import (
    FORMULATIONS,
    BoxForm,
    MultiplierForm,
    box_form,
    checked_load,
    multiplier_form,
)

__all__ = ["Truss", "TrussResult", "TrussSystem", "LoadPath", "PathEvent", "DOMAIN_TOL"]

#: relative tolerance of the domain check (equilibrium, compatibility, yield, flow rule)
DOMAIN_TOL = 1e-8
_AXES = "xyz"


def _shown(value: Any) -> str:
    """``value`` for a message: its repr, with numpy scalars (also inside
    lists and tuples) as the Python values they hold, since numpy 2 writes
    ``np.float64(0.0)`` where the user wrote ``0.0``."""
    if isinstance(value, np.generic):
        return repr(value.item())
    if isinstance(value, (list, tuple)):
        items = ", ".join(_shown(v) for v in value)
        if isinstance(value, list):
            return f"[{items}]"
        return f"({items},)" if len(value) == 1 else f"({items})"
    return repr(value)


def _real(value: Any) -> float | None:
    """``value`` as a float if it is one real number
    (:func:`~binlin.arrays.real_number`: no boolean, which would count as 0
    or 1, no string, no non-zero imaginary part), else None."""
    try:
        return real_number(value, "value")
    except ProblemError:
        return None


def _per_member(value: Any, m: int, name: str, *, allow_zero: bool = False) -> np.ndarray:
    """A per-member property from a scalar or ``m`` values, each finite and
    positive (non-negative with ``allow_zero``)."""
    arr = real_array(value, name, "numbers (one per member or one for all)", booleans=False)
    if arr.ndim == 0:
        arr = np.full(m, float(arr))
    if arr.shape != (m,):
        raise ProblemError(
            f"{name}: expected a scalar or {m} values (one per member), got shape {arr.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(arr) | ((arr < 0) if allow_zero else (arr <= 0)))
    if bad.size:
        i = int(bad[0])
        need = "non-negative" if allow_zero else "positive"
        raise ProblemError(
            f"{name}: member {i} has value {_shown(arr[i])}; "
            f"every member needs a finite {need} value"
        )
    return arr


def _positive_number(value: Any, name: str, unit: str) -> float:
    """``value`` as a positive finite float of ``unit`` (a geometric
    parameter of the ready-made structures); a boolean is refused."""
    x = _real(value)
    if x is None or not 0.0 < x < np.inf:
        raise ParameterError(
            f"{name}: must be a positive finite number of {unit}, got {_shown(value)}"
        )
    return x


def _index(value: Any, count: int, name: str, what: str) -> int:
    """``value`` as an index in ``[0, count)`` of a ``what`` ("node",
    "direction"); a boolean is refused (as a key it would index node 0 or
    1, as a numpy index it would be a mask selecting every node)."""
    integer = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not (integer and 0 <= value < count):
        raise ProblemError(
            f"{name}: {what} {_shown(value)} is not a {what} index "
            f"(the truss has {what}s 0..{count - 1})"
        )
    return int(value)


def _flags(value: Any, shapes: tuple[tuple[int, ...], ...], name: str, what: str) -> np.ndarray:
    """``value`` as a boolean array of one of ``shapes``; its entries must
    be booleans or the integers 0 and 1 (a 2 is a slip, not a flag).

    Raises
    ------
    ProblemError
        Naming ``name``, with ``what`` the expected value in words.
    """
    try:
        flags = np.array(value)
    except (TypeError, ValueError):  # ragged
        flags = np.array(None)
    binary = flags.dtype.kind == "b" or (
        flags.dtype.kind in "iu" and bool(np.all((flags == 0) | (flags == 1)))
    )
    if flags.shape not in shapes or not binary:
        raise ProblemError(f"{name}: expected {what}, each True/False or 1/0, got {_shown(value)}")
    return flags.astype(bool)


def _rows(x: Any, n: int, name: str, per: str, columns: bool = False) -> np.ndarray:
    """``x`` as a float vector of ``n`` finite entries, one per ``per`` (with
    ``columns``, a matrix of ``n`` rows is accepted too)."""
    arr = real_array(x, name, f"numbers, one per {per}", booleans=False)
    if not (arr.ndim == 1 or (columns and arr.ndim == 2)) or arr.shape[0] != n:
        shape = f"({n},) or ({n}, k)" if columns else f"({n},)"
        raise ProblemError(
            f"{name}: expected shape {shape}, one row per {per}, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(arr.reshape(n, -1)).all(axis=1))[0])
        raise ProblemError(f"{name}: not finite at {per} {bad}; every entry must be finite")
    return arr


@dataclass(frozen=True, eq=False)
class TrussResult:
    """The state of a truss under given loads.

    Frozen, and its arrays are read-only (a copy, ``np.array(...)``, can be
    changed): the state cannot be altered after it was checked.

    Attributes
    ----------
    member_forces : ndarray, shape (m,)
        Axial forces ``Q`` (N), tension positive.
    plastic_elongation : ndarray, shape (m,)
        ``p`` (m) per member: positive where it yields in tension, negative in
        compression, zero where elastic.
    displacements : ndarray, shape (n_nodes, dim)
        Nodal displacements (m); zero in supported directions.
    yield_state : ndarray of int8, shape (m,)
        ``+1`` yielding in tension, ``-1`` in compression, ``0`` elastic (the
        branch the LCP chose; at a degenerate point, exactly at first yield,
        either branch is correct).
    load_factor : float
        The factor the loads were multiplied by: the one asked for, or, at
        collapse, within ``Truss.FACTOR_ROUNDING`` of it (rounding; see
        :meth:`Truss.solve`).
    status : str
        ``"solved"``, ``"collapse"`` (the loads exceed the collapse load: no
        state satisfies equilibrium and the yield conditions) or the
        engine's status value if it failed. Unless ``"solved"``, no state is
        reported: the forces, elongations and displacements are NaN and
        ``yield_state`` is 0.
    verified : bool
        True when the LCP solution carries binlin's certificate *and* the
        domain check (equilibrium, compatibility, yield conditions, flow
        rule, each to ``DOMAIN_TOL`` relative) holds.
    residuals : dict
        The domain check's relative residuals (empty when no state is
        reported).
    solution : Solution or None
        The binlin solution of the LCP; at collapse the infeasible one whose
        certificate proves it, or None when the load path showed it.
    formulation : str
        ``"box"`` or ``"multiplier"``.
    collapse_factor : float or None
        The collapse load factor, when it was computed (always at collapse).
    message : str
        What happened, in words.
    from_load_path : bool
        True when the engine's cold start failed (principal pivoting met a
        singular elastic set) and the branch choice came from the load path
        instead, then solved and certified by the engine from that warm start.
    """

    member_forces: np.ndarray
    plastic_elongation: np.ndarray
    displacements: np.ndarray
    yield_state: np.ndarray
    load_factor: float
    status: str
    verified: bool
    residuals: dict
    solution: Solution | None
    formulation: str
    collapse_factor: float | None
    message: str
    from_load_path: bool = False

    @property
    def yielded(self) -> np.ndarray:
        """Boolean mask of the yielding members."""
        return self.yield_state != 0

    @property
    def yielded_members(self) -> np.ndarray:
        """Indices of the yielding members."""
        return np.flatnonzero(self.yield_state)

    @property
    def collapsed(self) -> bool:
        return self.status == "collapse"

    def __repr__(self) -> str:
        return (
            f"TrussResult(status={self.status!r}, verified={self.verified}, "
            f"factor={self.load_factor:g}, "
            f"yielded={self.yielded_members.tolist()})"
        )


@dataclass(frozen=True)
class PathEvent:
    """One event of proportional loading: a member changes branch.

    Attributes
    ----------
    factor : float
        The load factor ``alpha`` of the event: where the member's force
        reaches its yield force (it yields), or its plastic elongation
        returns to zero (holonomic unloading: it is elastic again).
    member : int
        The member's index.
    old, new : int
        Its branch before and after, as in ``yield_state``: ``+1`` yielding
        in tension, ``-1`` in compression, ``0`` elastic.
    kind : str
        ``"yields in tension"``, ``"yields in compression"`` or
        ``"unloads (elastic again)"``.
    """

    factor: float
    member: int
    old: int
    new: int

    @property
    def kind(self) -> str:
        if self.new == 0:
            return "unloads (elastic again)"
        return "yields in tension" if self.new == UPPER else "yields in compression"


@dataclass(frozen=True, eq=False)
class LoadPath:
    """Proportional loading ``alpha P`` from ``alpha = 0``, event to event.

    Between events every quantity is affine in ``alpha``, so the curve
    through :attr:`points` is exact: interpolated linearly in
    :attr:`factors` (``np.interp(alpha, path.factors, values)``), it is the
    state :meth:`Truss.solve` gives at every factor strictly between two
    points. At a degenerate event where the truss is momentarily a
    mechanism (a member unloads as another yields), the displacements are
    not unique and jump: two consecutive points then share that factor, the
    state arriving along the segment before it and the state leaving along
    the segment after it. Both are states of the truss there, as is every
    state between them (the forces agree): :meth:`Truss.solve` at that
    factor returns one of these.

    Attributes
    ----------
    events : tuple of PathEvent
        Branch changes in order.
    points : tuple of TrussResult
        The state at ``alpha = 0``, after every event (branch changes made
        together at a degenerate event share a point), before a degenerate
        event where the state jumps, and at the end (the collapse factor or
        ``factor_max``); their factors never decrease. Each is solved by the
        engine warm-started with the path's branch choice (0 iterations when
        the path is right) and checked (``verified``); on a segment whose
        block the engine cannot factorise (a near-mechanism, which the path
        follows by a pivot transform: ``docs/plasticity.md``) it is the
        path's own state of that choice, certified and checked alike
        (``solution.method == "load-path"``). Exactly at collapse the
        members still elastic can be nearly a mechanism; rounding of order
        ``eps * cond`` may then move a zone across its bound and the last
        point can fail its check, which it reports rather than hides.
    first_yield_factor : float
        Load factor of the first yield; ``inf`` if nothing ever yields;
        ``nan`` if the path stopped at ``factor_max`` before it (an event
        exactly at ``factor_max`` is reached).
    collapse_factor : float
        Load factor at which the yielded truss becomes a mechanism; ``inf`` if
        it never does (hardening, or loads the members carry elastically);
        ``nan`` if the path stopped at ``factor_max`` before it.
    """

    events: tuple[PathEvent, ...]
    points: tuple[TrussResult, ...]
    first_yield_factor: float
    collapse_factor: float

    @property
    def factors(self) -> np.ndarray:
        return np.array([p.load_factor for p in self.points])

    def displacement(self, node: int, direction: int) -> np.ndarray:
        """The displacement of ``node`` in ``direction`` at each point.

        Parameters
        ----------
        node : int
            A node index of the truss.
        direction : int
            ``0, 1[, 2]`` for x, y[, z].

        Returns
        -------
        ndarray, shape (len(points),)

        Raises
        ------
        ProblemError
            If ``node`` or ``direction`` is not an integer index of the truss.
        """
        n_nodes, dim = self.points[0].displacements.shape
        i = _index(node, n_nodes, "node", "node")
        j = _index(direction, dim, "direction", "direction")
        return np.array([p.displacements[i, j] for p in self.points])


class TrussSystem(BinarySystem):
    """A truss under given loads and load factor, as a binlin BinarySystem
    (one zone per member for the box form, one per yield mode for the
    multiplier form). :meth:`Truss.system` builds it from a dict of loads.

    Parameters
    ----------
    truss : Truss
        The truss; not copied.
    P : array_like, shape (d,)
        Finite loads on its ``d`` free degrees of freedom
        (:meth:`Truss.load_vector`), scaled by ``factor``.
    factor : float
        The load factor ``alpha``, finite and non-negative.
    formulation : {"box", "multiplier"}, optional
        The box MLCP in member forces (three-branch zones; the default, also
        for None, as in :meth:`Truss.system`), or Maier's LCP in plastic
        multipliers (see :mod:`binlin.plasticity.formulation`);
        :meth:`branches` and :meth:`describe_branches` name the zones'
        branches of each.

    Attributes
    ----------
    truss : Truss
    P : ndarray, shape (d,)
        The checked loads.
    factor : float
    formulation : str
    form : BoxForm or MultiplierForm
        The formulation's matrices at unit load factor.
    n_zones : int
        Members (box form) or yield modes (multiplier form).

    Raises
    ------
    ProblemError
        If ``truss`` is not a Truss, or ``P`` is not a finite vector of its
        free degrees of freedom.
    ParameterError
        For a negative or non-finite ``factor``, or an unknown
        ``formulation``.
    """

    # the multiplier form's zones (yield modes); the box form's three
    # branches per member are in branches()
    branch_names = ("yielding", "elastic")
    variable_names = ("plastic multiplier", "yield margin")

    def __init__(
        self, truss: Truss, P: np.ndarray, factor: float, formulation: str | None = None
    ) -> None:
        P = checked_load(truss, P)
        self.truss, self.P = truss, P
        self.factor = Truss._factor(factor)
        self.formulation = truss._formulation(formulation)
        self.form: BoxForm | MultiplierForm = (
            box_form(truss, P) if self.formulation == "box" else multiplier_form(truss, P)
        )
        self._lcp: LCP | None = None

    @property
    def n_zones(self) -> int:
        return (
            self.truss.n_members if self.formulation == "box" else self.truss.yield_normals.shape[1]
        )

    def branches(self) -> tuple[Branch, ...]:
        """The branches of a zone of this system's formulation, with the
        ``Solution.state`` of a zone on each.

        Box form (a zone per member, ``z = zeta = Q - H p`` and
        ``w = -p`` in :class:`BoxForm`'s scaled units): ``"elastic"``
        (state ``0``: ``p = 0``, ``zeta`` within its bounds),
        ``"yielding in tension"`` (``+1``: ``zeta = r``, ``p >= 0``) and,
        for a bar only, ``"yielding in compression"`` (``-1``:
        ``zeta = -r``, ``p <= 0``); the state is the member's
        ``yield_state`` in the result (:meth:`member_state`).

        Multiplier form (a zone per yield mode): ``"yielding"`` (state
        ``0``: yield margin ``0``, multiplier ``>= 0``) and ``"elastic"``
        (``-1``: multiplier ``0``, margin ``>= 0``), from
        :attr:`branch_names` and :attr:`variable_names`.

        Returns
        -------
        tuple of Branch
        """
        if self.formulation == "multiplier":
            return super().branches()
        return (
            Branch(
                "elastic",
                ACTIVE,
                "w = -p = 0 (no plastic elongation), -r <= z <= r (a wire: z <= r), with "
                "z = Q - H p and r the yield force in units of the largest yield force",
            ),
            Branch("yielding in tension", UPPER, "z = r, w = -p <= 0"),
            Branch("yielding in compression", LOWER, "z = -r (bars only), w = -p >= 0"),
        )

    def _build_lcp(self) -> LCP:
        # built once: interpret() compares a solution's problem with it, and
        # the LCP's own checks read all of M
        if self._lcp is None:
            self._lcp = self.form.problem(
                self.factor, name=f"truss({self.truss.n_members} members, {self.formulation})"
            )
        return self._lcp

    def _interpret(self, solution: Solution) -> TrussResult:
        return self.truss._result(self, solution)

    def member_state(self, solution: Solution) -> np.ndarray:
        """``+1`` / ``-1`` / ``0`` per member from the LCP's branch choice.

        Parameters
        ----------
        solution : Solution
            A solution of this system's LCP.

        Returns
        -------
        ndarray of int8, shape (n_members,)

        Raises
        ------
        ProblemError
            If ``solution`` is not a Solution of this system's LCP (as for
            :meth:`interpret`).
        """
        if not isinstance(solution, Solution):
            raise ProblemError(
                f"solution: expected a binlin.Solution, got {type(solution).__name__}"
            )
        self._check_belongs(solution)
        m = self.truss.n_members
        if self.formulation == "box":
            return np.where(solution.state[:m] == ACTIVE, 0, solution.state[:m]).astype(np.int8)
        N = self.form.N  # type: ignore[union-attr]
        act = (solution.state == ACTIVE).astype(float)
        return np.sign(N @ act).astype(np.int8)

    def initial_state(self, members: Any) -> np.ndarray:
        """The LCP state of a member state: the ``state`` a
        :class:`~binlin.Solution` of this system's LCP has on that branch
        choice.

        :func:`binlin.solve` does not take this array as ``init`` (it reads
        an integer array as row indices, and a boolean mask cannot say at
        which bound a row is): pass :meth:`warm_start` instead.

        Parameters
        ----------
        members : array_like of int, shape (n_members,)
            ``+1`` (yielding in tension), ``-1`` (in compression: bars only)
            or ``0`` (elastic) per member, as :meth:`member_state` and
            ``TrussResult.yield_state`` give.

        Returns
        -------
        ndarray of int8
            One state (``0`` active, ``-1`` at the lower bound, ``+1`` at
            the upper one) per row of :meth:`to_lcp`'s problem.

        Raises
        ------
        ProblemError
            If ``members`` is not ``n_members`` values of ``+1``, ``-1`` and
            ``0`` (booleans refused: ``yielded`` says yielding, not in which
            sense), or gives ``-1`` to a wire.
        """
        members = self._checked_members(members)
        if self.formulation == "box":
            return np.concatenate([members, np.zeros(self.truss.C.shape[1], dtype=np.int8)])
        N = self.form.N  # type: ignore[union-attr]
        mode_member = np.abs(N).argmax(axis=0)
        sign = N[mode_member, np.arange(N.shape[1])]
        on = (members[mode_member] != 0) & (members[mode_member] == sign)
        return np.where(on, ACTIVE, LOWER).astype(np.int8)

    def warm_start(self, members: Any) -> Solution:
        """A start from a member state, for ``init`` of :func:`binlin.solve`
        (this system or its :meth:`to_lcp`) and of :meth:`Truss.solve` (the
        same truss and formulation, any loads).

        Parameters
        ----------
        members : array_like of int, shape (n_members,)
            As for :meth:`initial_state`.

        Returns
        -------
        Solution
            The LCP evaluated at that branch choice without iterating: its
            ``state`` is :meth:`initial_state`, bounds included, and it is
            successful (and the solve from it takes 0 iterations) when that
            branch choice is this system's state.

        Raises
        ------
        ProblemError
            As for :meth:`initial_state`.
        """
        problem = self.to_lcp()
        start = _carrier(problem, self.initial_state(members))
        return engine_solve(problem, method="factor", init=start, max_iter=0)

    def _checked_members(self, members: Any) -> np.ndarray:
        """``members`` as the int8 member state :meth:`initial_state` takes."""
        m, name = self.truss.n_members, "members"
        what = f"{m} member states (+1, -1 or 0, as yield_state)"
        arr = real_array(members, name, what, booleans=False)
        if arr.shape != (m,):
            raise ProblemError(f"{name}: expected {what}, got shape {arr.shape}")
        bad = np.flatnonzero(~np.isin(arr, (-1.0, 0.0, 1.0)))
        if bad.size:
            i = int(bad[0])
            raise ProblemError(f"{name}: member {i} has state {_shown(arr[i])}; expected {what}")
        wire = np.flatnonzero((arr == LOWER) & ~self.truss.two_sided)
        if wire.size:
            raise ProblemError(
                f"{name}: member {int(wire[0])} is a wire, which does not yield in "
                "compression (-1); it is elastic (0) or yields in tension (+1)"
            )
        return arr.astype(np.int8)


class Truss:
    r"""A pin-jointed truss of elastic-plastic members in 2-D or 3-D.

    Parameters
    ----------
    nodes : array_like, shape (n_nodes, dim)
        Node coordinates, ``dim`` 2 or 3.
    members : array_like of int, shape (m, 2)
        The two node indices of each member.
    area, E, yield_stress : float or array_like, shape (m,)
        Cross-section area, Young's modulus and yield stress, each positive.
    supports : dict
        ``node index -> tuple of dim booleans``, True where that direction
        is fixed.
    two_sided : bool or array_like of bool, shape (m,)
        True: a bar, yielding in tension and compression at ``sigma_y A``
        (a three-branch zone). False: a wire, yielding in tension only (it
        is taken to stay elastic in compression; slackening is not modelled).
    hardening : float or array_like, shape (m,)
        Linear plastic hardening modulus ``h >= 0`` (stress per unit plastic
        strain): a yielding member carries ``sigma_y A + (h A / L) |p|``.
        Default 0 (perfectly plastic).

    Raises
    ------
    ProblemError
        Naming the member or node: an unknown node index, a member of zero
        length, a non-positive area, modulus or yield stress, a malformed
        support, or a truss that is a mechanism before any member yields.

    Examples
    --------
    >>> import numpy as np
    >>> from binlin.plasticity import Truss
    >>> t = Truss([[0, 0], [-1, 1], [0, 1], [1, 1]], [(0, 1), (0, 2), (0, 3)], area=1e-4,
    ...           E=2e11, yield_stress=2.5e8,
    ...           supports={1: (True, True), 2: (True, True), 3: (True, True)})
    >>> round(t.collapse_factor({0: [0.0, -1.0]}))  # sigma_y A (1 + 2 cos 45deg)
    60355
    """

    #: a member shorter than this fraction of the longest one has zero length
    ZERO_LENGTH = 1e-12
    #: a member no longer than this many units in the last place of its
    #: nodes' largest coordinate joins coinciding nodes: rounding of the
    #: coordinates decides its direction
    COINCIDENT_ULPS = 16
    #: relative distance of two load factors that the rounding of the data
    #: cannot tell apart (collapse, and a formulation's own rounding of it)
    FACTOR_ROUNDING = 1e-12

    def __init__(
        self,
        nodes: Any,
        members: Any,
        area: Any,
        E: Any,
        yield_stress: Any,
        supports: dict,
        two_sided: Any = True,
        hardening: Any = 0.0,
    ) -> None:
        X = real_array(
            nodes, "nodes", "a sequence of coordinate tuples (2-D or 3-D)", booleans=False
        )
        if X.ndim != 2 or X.shape[1] not in (2, 3) or X.shape[0] < 2:
            raise ProblemError(f"nodes: expected shape (n_nodes >= 2, 2 or 3), got {X.shape}")
        bad = np.flatnonzero(~np.all(np.isfinite(X), axis=1))
        if bad.size:
            raise ProblemError(f"nodes: node {int(bad[0])} has a non-finite coordinate")
        self.nodes = X
        self.n_nodes, self.dim = X.shape
        self.members = self._check_members(members)
        m = self.n_members = self.members.shape[0]
        self.area = _per_member(area, m, "area")
        self.E = _per_member(E, m, "E")
        self.yield_stress = _per_member(yield_stress, m, "yield_stress")
        self.hardening = _per_member(hardening, m, "hardening", allow_zero=True)
        ts = _flags(two_sided, ((), (m,)), "two_sided", f"one flag, or {m} (one per member)")
        self.two_sided = np.broadcast_to(ts, (m,)).copy()
        self.fixed = self._check_supports(supports)

        a, b = self.members[:, 0], self.members[:, 1]
        d = X[b] - X[a]
        with np.errstate(over="ignore"):  # reported just below
            self.lengths = np.linalg.norm(d, axis=1)
        huge = np.flatnonzero(~np.isfinite(self.lengths))
        if huge.size:
            i = int(huge[0])
            raise ProblemError(
                f"members[{i}]: the length from node {int(a[i])} to node {int(b[i])} overflows; "
                "give the node coordinates in a larger unit"
            )
        # the nodes of a member coincide when its length is nothing beside
        # the structure (the longest member) or beside the rounding of their
        # own coordinates, which then sets its direction; where the truss
        # lies (its distance from the origin) does not enter otherwise
        reach = np.maximum(np.abs(X[a]).max(axis=1), np.abs(X[b]).max(axis=1))
        limit = np.maximum(
            self.ZERO_LENGTH * self.lengths.max(), self.COINCIDENT_ULPS * np.spacing(reach)
        )
        short = np.flatnonzero(self.lengths <= limit)
        if short.size:
            i = int(short[0])
            raise ProblemError(
                f"members[{i}]: joins nodes {int(a[i])} and {int(b[i])}, "
                f"which coincide (zero length: {float(self.lengths[i]):.3g}, not above "
                f"{float(limit[i]):.3g}, the larger of {self.ZERO_LENGTH:g} of the longest "
                f"member and {self.COINCIDENT_ULPS} ulps of their coordinates); "
                "remove the member or move a node"
            )
        self.directions = d / self.lengths[:, None]
        self.flexibility = self.lengths / (self.E * self.area)
        self.yield_force = self.yield_stress * self.area
        self.hardening_stiffness = self.hardening * self.area / self.lengths

        self.free_dofs = np.flatnonzero(~self.fixed.ravel())
        if self.free_dofs.size == 0:
            raise ProblemError("supports: every direction of every node is fixed; nothing can move")
        full = np.zeros((m, self.n_nodes * self.dim))
        rows = np.arange(m)
        for j in range(self.dim):
            full[rows, a * self.dim + j] = -self.directions[:, j]
            full[rows, b * self.dim + j] = self.directions[:, j]
        self.C = full[:, self.free_dofs]
        self._K = self._factor_stiffness()
        modes = []
        for i in range(m):
            modes.append((i, 1.0))
            if self.two_sided[i]:
                modes.append((i, -1.0))
        N = np.zeros((m, len(modes)))
        for k, (i, s) in enumerate(modes):
            N[i, k] = s
        self.yield_normals = N

    # -- validation --------------------------------------------------------

    def _check_members(self, members: Any) -> np.ndarray:
        # read as numbers first: numpy reads [(0, True)] as node 1, and a
        # ragged list raises its own ValueError
        what = "a sequence of (node, node) index pairs"
        arr = real_array(members, "members", what, booleans=False)
        if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
            raise ProblemError(
                f"members: expected a non-empty sequence of node index pairs, got shape {arr.shape}"
            )
        if arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        if arr.dtype.kind not in "iu":
            raise ProblemError("members: node indices must be integers")
        for i, (a, b) in enumerate(arr):
            for node in (a, b):
                if not 0 <= node < self.n_nodes:
                    raise ProblemError(
                        f"members[{i}]: node index {int(node)} is out of range (the truss has "
                        f"{self.n_nodes} nodes, indices 0..{self.n_nodes - 1})"
                    )
        return arr.astype(np.int64)

    def _check_supports(self, supports: Any) -> np.ndarray:
        if not isinstance(supports, dict):
            raise ProblemError(
                "supports: must be a dict node index -> tuple of booleans (fixed per direction)"
            )
        fixed = np.zeros((self.n_nodes, self.dim), dtype=bool)
        for key, dirs in supports.items():
            node = _index(key, self.n_nodes, "supports", "node")
            fixed[node] = _flags(
                dirs, ((self.dim,),), f"supports[{node}]", f"{self.dim} flags (fixed per direction)"
            )
        return fixed

    def _dof_name(self, dof: int) -> str:
        node, j = divmod(int(self.free_dofs[dof]), self.dim)
        return f"node {node} (direction {_AXES[j]})"

    def _factor_stiffness(self):
        K = self.C.T @ (self.C / self.flexibility[:, None])
        for dof in range(K.shape[0]):
            if K[dof, dof] <= 0.0:
                raise ProblemError(
                    f"the truss is a mechanism before any member yields: {self._dof_name(dof)} is "
                    "attached to no member with a component in that direction; "
                    "add a member or a support"
                )
        try:
            return factorize(K, symmetric=True)
        except SingularBlock:
            vals, vecs = np.linalg.eigh(K / np.abs(np.diag(K)).max())
            v = vecs[:, 0]
            moving = np.flatnonzero(np.abs(v) >= 0.5 * np.abs(v).max())
            names = ", ".join(self._dof_name(k) for k in moving[:6])
            raise ProblemError(
                "the truss is a mechanism before any member yields (singular stiffness): "
                f"{names} can move without straining any member; add members or supports"
            ) from None

    def stiffness_solve(self, b: np.ndarray) -> np.ndarray:
        """``K^{-1} b`` with the elastic stiffness ``K = C' F^{-1} C``.

        Parameters
        ----------
        b : array_like, shape (d,) or (d, k)
            One row per free degree of freedom (``d = len(free_dofs)``): a
            vector, or a matrix of ``k`` columns.

        Returns
        -------
        ndarray
            Of the shape of ``b``.

        Raises
        ------
        ProblemError
            If ``b`` is not real numbers in ``d`` rows.
        """
        dof = "free degree of freedom"
        return self._K.solve(_rows(b, self.free_dofs.size, "b", dof, columns=True))

    def load_vector(self, loads: Any) -> np.ndarray:
        """The free-dof load vector ``P`` (components in supported
        directions go to the support).

        Parameters
        ----------
        loads : dict
            ``node index -> force vector`` (``dim`` finite components, N).

        Returns
        -------
        ndarray, shape (len(free_dofs),)

        Raises
        ------
        ProblemError
            For a ``loads`` that is not a dict, a node out of range, or a
            force that is not ``dim`` finite numbers.
        """
        if not isinstance(loads, dict):
            raise ProblemError("loads: must be a dict node index -> force vector")
        full = np.zeros((self.n_nodes, self.dim))
        for key, force in loads.items():
            node = _index(key, self.n_nodes, "loads", "node")
            what = f"a vector of {self.dim} numbers"
            f = real_array(force, f"loads[{node}]", what, booleans=False).ravel()
            if f.shape != (self.dim,) or not np.all(np.isfinite(f)):
                raise ProblemError(
                    f"loads[{node}]: expected {self.dim} finite components, got {_shown(force)}"
                )
            full[node] += f
        return full.ravel()[self.free_dofs]

    # -- solving -------------------------------------------------------------

    def _formulation(self, formulation: str | None) -> str:
        if formulation is None:
            return "box"
        if not isinstance(formulation, str) or formulation not in FORMULATIONS:
            raise ParameterError(
                f"formulation: choose one of {', '.join(FORMULATIONS)}, got {_shown(formulation)}"
            )
        return formulation

    def system(
        self, loads: Any, factor: float = 1.0, formulation: str | None = None
    ) -> TrussSystem:
        """The truss under ``factor * loads`` as a :class:`~binlin.BinarySystem`.

        Parameters
        ----------
        loads : dict
            ``node index -> force vector`` (N), as for :meth:`load_vector`.
        factor : float
            Load factor ``alpha >= 0`` (default 1).
        formulation : {"box", "multiplier"}, optional
            The LCP form (default ``"box"``; see :class:`TrussSystem`).

        Returns
        -------
        TrussSystem

        Raises
        ------
        ProblemError
            For bad ``loads``.
        ParameterError
            For a ``factor`` that is not a finite non-negative number, or an
            unknown ``formulation``.
        """
        return TrussSystem(
            self, self.load_vector(loads), self._factor(factor), self._formulation(formulation)
        )

    @staticmethod
    def _factor(factor: Any, name: str = "factor", allow_inf: bool = False) -> float:
        """A load factor: a non-negative number, finite unless ``allow_inf``;
        a boolean is refused (it would count as 0 or 1)."""
        x = _real(factor)
        if x is None or not x >= 0 or (not allow_inf and not np.isfinite(x)):
            what = (
                "a non-negative number (inf: to collapse)"
                if allow_inf
                else ("a finite non-negative number")
            )
            raise ParameterError(f"{name}: must be {what}, got {_shown(factor)}")
        return x

    def solve(
        self,
        loads: Any,
        factor: float = 1.0,
        *,
        formulation: str | None = None,
        method: str = "auto",
        init: Any = None,
        tol: float | None = None,
        max_iter: int | None = None,
        throw: bool = False,
        policy: Any = None,
        max_stall: int = 3,
        **unknown: Any,
    ) -> TrussResult:
        r"""The state of the truss under ``factor * loads`` (holonomic: it
        depends on the final loads only).

        The engine first solves from ``init``; if that gives neither a
        verified state nor collapse (a proof of infeasibility that the load
        path confirms), for instance because principal pivoting met a
        singular elastic set or ran out of iterations, the branch choice is
        taken from the load path (:meth:`load_path`), which also decides
        whether the loads exceed collapse, and the engine solves and
        certifies from it (``from_load_path``); where the engine cannot
        factorise that choice's block (a near-mechanism the path follows by
        a pivot transform), the path's own state of it is certified and
        checked instead.

        Parameters
        ----------
        loads : dict
            ``node index -> force vector`` (N).
        factor : float
            Load factor ``alpha >= 0``.
        formulation : {"box", "multiplier"}, optional
            ``"box"`` (default): the MLCP in member forces with three-branch
            zones for bars and the displacements as equality rows.
            ``"multiplier"``: Maier's LCP ``M = H + N'ZN`` in plastic
            multipliers, two one-sided rows per bar.
        method : str
            Passed to :func:`binlin.solve`, for the first solve and the
            load-path fallback alike (as are ``tol``, ``max_iter``,
            ``policy`` and ``max_stall``).
        init : optional
            The first solve's start, anything :func:`binlin.solve` takes
            (for instance the ``solution`` of an earlier result of the same
            formulation and truss, or :meth:`TrussSystem.warm_start` of a
            member state such as its ``yield_state``). Default: every
            member elastic for the box form, binlin's estimate for the
            multiplier form. The fallback starts from the load path's branch
            choice instead.
        tol : float, optional
            Relative tolerance of the certificate (default ``1e-9``).
        max_iter : int, optional
            Iteration limit of each solve, as for :func:`binlin.solve`.
        throw : bool
            Raise :class:`~binlin.SolveError` if the final outcome, after the
            fallback, is not a verified state. Collapse is a result, not a
            failure: it is returned with ``throw=True`` too. True or False
            only (``"False"`` would be truthy), as for :func:`binlin.solve`.
        policy : str or AbstractPolicy, optional
            As for :func:`binlin.solve`.
        max_stall : int
            As for :func:`binlin.solve`.

        Returns
        -------
        TrussResult
            With ``status == "collapse"`` (and NaN fields) if the loads exceed
            the collapse load, which no iteration limit, tolerance or
            ``throw`` changes. A factor above the collapse factor by less
            than ``FACTOR_ROUNDING`` (``1e-12``) of it gives the collapse
            state (with ``load_factor`` the collapse factor when the load
            path supplied it: ``from_load_path``). Where the load
            path's branch choice is not a state of the formulation's rounded
            LCP at the factor, but is at most ``FACTOR_ROUNDING`` of it
            below, the state is the one at the largest such factor, which
            ``load_factor`` gives and the message names: the multiplier
            LCP's yield margins ``r - alpha N'Q_E`` cancel to rounding noise
            where a member reaches yield, and at a collapse that member's
            row has no other term, so its rounded data can collapse a few
            units of rounding below the box form's collapse factor.

        Raises
        ------
        ParameterError
            For an option :func:`binlin.solve` refuses (a ``throw`` that is
            not a bool too, before anything is solved), or one that is not
            an option of this method (naming it).
        SolveError
            With ``throw=True``, if no verified state was found below
            collapse; the last attempt's Solution is attached.
        NumericalError
            If the fallback's load path cannot be followed
            (:meth:`load_path`).
        """
        if unknown:
            raise ParameterError(
                f"{', '.join(sorted(unknown))}: not an option of Truss.solve; its options are "
                "formulation, method, init, tol, max_iter, throw, policy and max_stall"
            )
        raise_failure = check_flag(throw, "throw")
        options = {
            "method": method,
            "tol": tol,
            "max_iter": max_iter,
            "policy": policy,
            "max_stall": max_stall,
        }
        system = self.system(loads, factor, formulation)
        problem = system.to_lcp()
        if init is None and system.formulation == "box":
            init = np.ones(problem.n, dtype=bool)
        sol = engine_solve(problem, init=init, **options)
        result = system.interpret(sol)
        if not (result.verified or result.collapsed):
            result = self._from_load_path(system, options)
        if raise_failure and not (result.verified or result.collapsed):
            raise SolveError(
                f"Truss.solve failed: {result.status}: {result.message}", solution=result.solution
            )
        return result

    def _from_load_path(self, system: TrussSystem, options: dict) -> TrussResult:
        """The state of ``system`` solved from the load path's branch choice,
        or the collapse result."""
        # principal pivoting can meet a singular elastic set on its way (a
        # block step that yields several members at once), and beyond collapse
        # the multiplier LCP's M = N'ZN, singular but for rounding, can admit a
        # certified "solution" that the domain check rejects: follow the load
        # path instead, which also decides whether the loads exceed collapse
        try:
            path, beyond = self._path_to(system)
        except NumericalError:
            # a path that cannot be followed up to the factor (a mechanism to
            # rounding) does not say whether it is beyond collapse; the
            # limit-analysis LP does, for perfectly plastic members
            if np.any(self.hardening > 0):
                raise
            lp = self._limit_lp(system.P)
            if not system.factor > lp * (1.0 + self.COLLAPSE_RESOLUTION):
                raise
            return self._collapse_result(system, lp)
        if beyond:
            return self._collapse_result(system, path.collapse_factor)
        if system.factor > path.collapse_factor:
            # an ulp or so above collapse: the rounding of the larger factor
            # can leave a yield row's slack at -1e-16 of its terms, which only
            # an unbounded plastic flow satisfies (the multiplier LCP then has
            # a solution of 1e13 or none in floating point); solved at the
            # collapse factor itself
            system = TrussSystem(self, system.P, path.collapse_factor, system.formulation)
        members = path.states[-1]
        result = self._solved_from(system, members, options, path)
        if result.verified:
            return result
        # the path's branch choice is exact (in the box form's arithmetic), but
        # the multiplier form's data round differently: its yield margins r - alpha N'Q_E
        # cancel to rounding noise where a member reaches yield, and at
        # collapse that member's row has no other term (it is part of the
        # mechanism), so a margin of -1e-11 on terms of 3e4 makes the rounded
        # LCP a mechanism beyond its own collapse, a few units of rounding
        # below the box form's. The state is then the one at the largest
        # factor within rounding below at which the choice is certified
        held = self._held_factor(system, members)
        if held is not None:
            asked = system.factor
            system = TrussSystem(self, system.P, held, system.formulation)
            result = self._solved_from(system, members, options, path)
            if result.verified:
                return dataclasses.replace(
                    result,
                    message=(
                        f"{result.message}, at load factor {held!r}: the largest within "
                        f"{self.FACTOR_ROUNDING:g} (rounding) below the asked {asked!r} at "
                        f"which this formulation's rounded LCP has the load path's state"
                    ),
                )
        outcome = (
            f"an LCP solution that fails the domain check {result.residuals}"
            if result.residuals
            else f"status {result.status!r}"
        )
        return dataclasses.replace(
            result,
            message=(
                "no verified state: the load path's branch choice (members yielding: "
                f"{np.flatnonzero(members).tolist()}) is not a state of the rounded "
                f"{system.formulation} LCP at load factor {system.factor:.12g} or within "
                f"{self.FACTOR_ROUNDING:g} below it; started from it, the engine gave {outcome}. "
                "The data's rounding, not an iteration limit, is the cause: try the other "
                "formulation"
            ),
        )

    def _solved_from(
        self,
        system: TrussSystem,
        members: np.ndarray,
        options: dict,
        path: _Path | None = None,
    ) -> TrussResult:
        """``system`` solved by the engine from the branch choice ``members``,
        or, if that is not verified and the last point of ``path`` (whose
        branch choice ``members`` is) lies on a pivoted segment, the state
        on that segment (:meth:`_on_segment`)."""
        problem = system.to_lcp()
        warm = _carrier(problem, system.initial_state(members))
        sol = engine_solve(problem, init=warm, **options)
        result = system.interpret(sol)
        if not result.verified and path is not None:
            on_path = self._on_segment(system, path, -1, options["tol"])
            result = on_path if on_path is not None and on_path.verified else result
        return dataclasses.replace(result, from_load_path=True)

    def _on_segment(
        self, system: TrussSystem, path: _Path, point: int, tol: float | None
    ) -> TrussResult | None:
        """The state of ``system`` on the segment of the load path's
        ``point``, certified from ``system``'s LCP like any solution, where
        the path pivots that segment's block (None elsewhere).

        The engine factorises each active block afresh, and a block the
        path pivots (:class:`_Pivoted`) is numerically singular that way:
        the elastic members are a mechanism but for a stiffness that only
        the pivot resolves. The segment's own solution, its plastic
        elongations taken as plastic multipliers for the multiplier form,
        is then the state, which the certificate and the domain check
        judge as they judge the engine's."""
        seg = path.segments[point]
        if seg is None:
            return None
        z, w = seg.z(system.factor), seg.w(system.factor)
        problem = system.to_lcp()
        state = system.initial_state(seg.state[: self.n_members])
        if system.formulation == "multiplier":
            _, p, _ = path.form.recover(self, z, w)
            z = np.maximum(system.form.N.T @ p, 0.0)  # type: ignore[union-attr]
        sol = Solution.certified(
            problem,
            Status.SOLVED,
            z,
            state,
            (),
            0,
            "load-path",
            DEFAULT_TOL if tol is None else tol,
            perf_counter(),
        )
        return system.interpret(sol)

    def _held_factor(self, system: TrussSystem, members: np.ndarray) -> float | None:
        """The largest load factor below ``system.factor`` by at most
        ``FACTOR_ROUNDING`` of it at which the branch choice ``members`` is
        certified in ``system``'s formulation (the engine's check of that
        choice, without iterating), found by bisection to the last bit; None
        if it is not certified at the lower end either."""
        form, start = system.form, system.initial_state(members)

        def holds(alpha: float) -> bool:
            problem = form.problem(alpha)
            return engine_solve(
                problem, method="factor", init=_carrier(problem, start), max_iter=0
            ).success

        # the choice holds on a segment of factors that ends (for the rounded
        # data) between lo and hi
        lo, hi = system.factor * (1.0 - self.FACTOR_ROUNDING), system.factor
        if not holds(lo):
            return None
        while lo < (mid := 0.5 * (lo + hi)) < hi:
            lo, hi = (mid, hi) if holds(mid) else (lo, mid)
        return lo

    def _path_to(self, system: TrussSystem) -> tuple[_Path, bool]:
        """The load path of ``system``'s loads up to its factor, and whether
        that factor lies beyond collapse: by more than ``FACTOR_ROUNDING`` of
        the collapse factor, a factor within rounding of it being the
        collapse state itself."""
        path = self._continuation(system.P, stop=system.factor)
        return path, system.factor > path.collapse_factor * (1.0 + self.FACTOR_ROUNDING)

    def _stateless(
        self,
        system: TrussSystem,
        status: str,
        message: str,
        solution: Solution | None,
        collapse_factor: float | None = None,
    ) -> TrussResult:
        """A result that reports no state: NaN forces, elongations and
        displacements, every member marked elastic."""
        m = self.n_members
        return TrussResult(
            member_forces=_read_only(np.full(m, np.nan)),
            plastic_elongation=_read_only(np.full(m, np.nan)),
            displacements=_read_only(np.full((self.n_nodes, self.dim), np.nan)),
            yield_state=_read_only(np.zeros(m, dtype=np.int8)),
            load_factor=system.factor,
            status=status,
            verified=False,
            residuals={},
            solution=solution,
            formulation=system.formulation,
            collapse_factor=collapse_factor,
            message=message,
        )

    def _collapse_result(
        self, system: TrussSystem, alpha_c: float, solution: Solution | None = None
    ) -> TrussResult:
        return self._stateless(
            system,
            "collapse",
            (
                f"collapse: the load factor {system.factor:.12g} exceeds the collapse factor "
                f"{alpha_c:.12g}; no state satisfies equilibrium and the yield conditions "
                "(a mechanism forms). Scale the loads down or strengthen the members."
            ),
            solution,
            alpha_c,
        )

    def _failed_result(self, system: TrussSystem, sol: Solution) -> TrussResult:
        """The result of an unsuccessful solution: its iterate is no state,
        so none is reported. A proof that the LCP has no solution is collapse
        when the load path puts the factor beyond it (which also gives the
        collapse factor); the path decides because the proof is of the
        rounded data, which a factor within rounding of collapse can fail."""
        message = sol.status.message
        if sol.status is Status.INFEASIBLE:
            try:
                path, beyond = self._path_to(system)
            except NumericalError as exc:
                message += (
                    f"; the load path, which would tell whether this is collapse, failed: {exc}"
                )
            else:
                if beyond:
                    return self._collapse_result(system, path.collapse_factor, sol)
                message += (
                    f"; the load path puts the load factor {system.factor:.12g} at or within "
                    f"rounding of collapse (collapse factor {path.collapse_factor:.12g}; nan: "
                    "not reached), where the rounded LCP can have no solution: Truss.solve "
                    "gives the state there"
                )
        return self._stateless(system, sol.status.value, f"no state: {message}", sol)

    def _result(self, system: TrussSystem, sol: Solution) -> TrussResult:
        if not sol.success:
            return self._failed_result(system, sol)
        form = system.form
        if isinstance(form, BoxForm):
            Q, p, u = form.recover(self, sol.z, sol.w)
        else:
            Q, p, u = form.recover(self, sol.z, system.factor)
        res = self.check(Q, p, u, system.P * system.factor)
        ok = bool(max(res.values()) <= DOMAIN_TOL)
        disp = np.zeros((self.n_nodes, self.dim))
        disp.reshape(-1)[self.free_dofs] = u
        msg = (
            "solved and verified (LCP certificate and the truss's equilibrium, "
            "compatibility and yield conditions)"
            if ok
            else f"domain check failed: {res}"
        )
        # Q, p, disp and the member state are new arrays, the result's own
        return TrussResult(
            member_forces=_read_only(Q),
            plastic_elongation=_read_only(p),
            displacements=_read_only(disp),
            yield_state=_read_only(system.member_state(sol)),
            load_factor=system.factor,
            status="solved",
            verified=ok,
            residuals=res,
            solution=sol,
            formulation=system.formulation,
            collapse_factor=None,
            message=msg,
        )

    def check(self, Q: np.ndarray, p: np.ndarray, u: np.ndarray, P: np.ndarray) -> dict:
        r"""Relative residuals of a state ``(Q, p, u)`` under free-dof loads
        ``P``, from the truss data alone (not from any LCP):

        * ``equilibrium``: ``|C'Q - P|`` over ``max(|P|, |C'| |Q|)``;
        * ``compatibility``: ``|C u - F Q - p|`` over the largest elongation;
        * ``yield``: the largest excess of ``|Q|`` (wires: ``Q``) over
          ``r + H|p|``, over ``max r``;
        * ``flow``: the flow rule (``p > 0`` only at ``Q = r + H|p|``,
          ``p < 0`` only at ``Q = -(r + H|p|)``, never in a wire) as a
          complementarity on each side, ``min(p_+ / s_p, (r + H|p| - Q)_+ /
          max r)`` in tension and ``min(p_- / s_p, (r + H|p| + Q)_+ / max r)``
          in compression (``p_-/s_p`` in a wire), with ``p_+``, ``p_-`` the
          positive and negative parts of ``p`` and ``s_p`` the larger of
          ``max|p|`` and the largest yield elongation ``max F r``: a
          plastic elongation of the wrong sign counts in proportion to its
          size, so one of rounding size passes.

        Parameters
        ----------
        Q : array_like, shape (n_members,)
            Member forces.
        p : array_like, shape (n_members,)
            Plastic elongations.
        u : array_like, shape (len(free_dofs),)
            Free displacements.
        P : array_like, shape (len(free_dofs),)
            Free-dof loads (:meth:`load_vector`).

        Returns
        -------
        dict
            ``{"equilibrium", "compatibility", "yield", "flow"}`` to floats.

        Raises
        ------
        ProblemError
            Naming the argument that is not a vector of that length.
        """
        m, d, dof = self.n_members, self.free_dofs.size, "free degree of freedom"
        Q, p = _rows(Q, m, "Q", "member"), _rows(p, m, "p", "member")
        u, P = _rows(u, d, "u", dof), _rows(P, d, "P", dof)
        C, f, r, H = self.C, self.flexibility, self.yield_force, self.hardening_stiffness
        s_Q = max(float(np.abs(Q).max()), float(r.max()))
        s_P = max(float(np.abs(P).max(initial=0.0)), float(np.abs(C).sum(axis=0).max()) * s_Q)
        e = C @ u
        s_e = max(
            float(np.abs(e).max()),
            float(np.abs(f * Q).max()),
            float(np.abs(p).max()),
            float((f * r).max()),
        )
        limit = r + H * np.abs(p)
        excess = np.where(self.two_sided, np.abs(Q) - limit, Q - limit)
        s_p, s_r = max(float(np.abs(p).max()), float((f * r).max())), float(r.max())
        # the flow rule as a complementarity per side, both factors relative:
        # the part of p on a side against that side's yield margin, so a p of
        # rounding size passes whatever its sign and a real one off its limit
        # fails in proportion. A wire has no compressive yield (an infinite
        # margin): any p < 0 in it counts in full
        flow = 0.0
        for side, margin in ((1.0, limit - Q), (-1.0, np.where(self.two_sided, limit + Q, np.inf))):
            part = np.maximum(side * p, 0.0) / s_p
            flow = max(flow, float(np.minimum(part, np.maximum(margin, 0.0) / s_r).max()))
        return {
            "equilibrium": float(np.abs(C.T @ Q - P).max(initial=0.0)) / s_P,
            "compatibility": float(np.abs(e - f * Q - p).max()) / s_e,
            "yield": max(float(excess.max()), 0.0) / s_r,
            "flow": flow,
        }

    # -- proportional loading -------------------------------------------------

    def load_path(
        self, loads: Any, factor_max: float = np.inf, *, method: str = "auto"
    ) -> LoadPath:
        r"""Follow ``alpha * loads`` from ``alpha = 0`` to collapse (or to
        ``factor_max``), event to event.

        For a fixed branch choice the box MLCP's solution is affine in
        ``alpha``; the next event is the smallest ``alpha`` at which an
        elastic member reaches a yield limit or a yielding member's plastic
        elongation returns to zero (holonomic unloading). That member changes
        branch and the path continues; members whose events coincide (to
        ``FACTOR_ROUNDING``) change as the LCP of their rates decides. Where
        a member's yielding leaves the elastic members a mechanism, the state
        moves along it at that factor until a yielding member unloads and
        closes it (the displacements jump: the path has two points at the
        factor, one on each side, :class:`LoadPath`); if none does, this is
        collapse, beyond which no state exists, as the mechanism's kinematic
        bound confirms (or, within ``COLLAPSE_RESOLUTION``, the limit-analysis
        LP). Each point is then solved and certified by :func:`binlin.solve`,
        warm-started with the path's branch choice (0 iterations when the
        path is right), or is the path's own certified state where the
        engine cannot factorise the block (``docs/plasticity.md``).

        Parameters
        ----------
        loads : dict
            ``node index -> force vector`` (N), as for :meth:`load_vector`.
        factor_max : float
            Where to stop if collapse comes later (default ``inf``: at
            collapse); events exactly at ``factor_max`` are part of the
            path.
        method : str
            Keyword-only: the :func:`binlin.solve` method certifying each
            point (default ``"auto"``).

        Returns
        -------
        LoadPath

        Raises
        ------
        ParameterError
            For a ``factor_max`` that is not a non-negative number, or a
            ``method`` that :func:`binlin.solve` does not have (before any
            event is computed).
        NumericalError
            If the path cannot be followed, saying why: branch changes at
            one factor that do not settle, or a mechanism that is one only to
            rounding, with the bounds on the collapse factor and the
            limit-analysis LP's factor.
        """
        factor_max = self._factor(factor_max, "factor_max", allow_inf=True)
        checked_method(method)
        P = self.load_vector(loads)
        path = self._continuation(P, stop=factor_max)
        points = []
        for i, (alpha, members) in enumerate(zip(path.factors, path.states, strict=True)):
            system = TrussSystem(self, P, alpha, "box")
            # on a pivoted segment the engine cannot factorise the block, and
            # what else it finds at a jump is the state on the other side
            point = self._on_segment(system, path, i, None)
            if point is None or not point.verified:
                problem = system.to_lcp()
                warm = _carrier(problem, system.initial_state(members))
                point = system.interpret(engine_solve(problem, method=method, init=warm))
            points.append(point)
        return LoadPath(tuple(path.events), tuple(points), path.first_yield, path.collapse_factor)

    def _continuation(self, P: np.ndarray, stop: float) -> _Path:
        form = box_form(self, P)
        m = self.n_members
        # every member elastic; the displacement rows are always active
        state = np.zeros(form.M.shape[0], dtype=np.int8)
        try:
            seg = _affine(form, state, 0.0)
        except SingularBlock:
            raise NumericalError(
                "load path: the elastic truss's block is numerically singular; "
                "the member properties may differ by too many orders of magnitude"
            ) from None
        alpha = 0.0
        path = _Path(form)
        path.add(alpha, seg)
        for _ in range(4 * m + 8):
            cand, to_upper = _event_factors(form, seg)
            # a row behind the current factor is at its limit to rounding: a tie
            nxt = max(float(cand.min()), alpha)
            if not np.isfinite(nxt) or nxt > stop:
                if np.isfinite(stop) and stop > alpha:
                    path.add(float(stop), seg)
                # no further event: what has not happened (first yield, collapse)
                # never does; otherwise it lies beyond stop, not reached
                path.collapse_factor = np.inf if not np.isfinite(nxt) else np.nan
                path.first_yield = path.events[0].factor if path.events else path.collapse_factor
                return path
            alpha = nxt
            arriving = seg
            seg, mechanism, moved = self._event(form, seg, cand, to_upper, alpha)
            changed = seg.state if mechanism is None else mechanism
            for j in np.flatnonzero(changed[:m] != arriving.state[:m]):
                path.events.append(
                    PathEvent(alpha, int(j), int(arriving.state[j]), int(changed[j]))
                )
            if moved and _jumps(arriving, seg, alpha):
                # the truss is a mechanism at alpha: its displacements are
                # not unique there, and the state arriving along the last
                # segment is not the one leaving along the next. Both are
                # points, so the curve through them is exact on each side
                # (without a move along a mechanism the state is continuous,
                # whatever the rounding of a nearly singular block)
                path.add(alpha, arriving)
            if mechanism is not None:
                # the last state, which holds at the collapse factor
                path.add(alpha, seg)
                path.first_yield, path.collapse_factor = path.events[0].factor, alpha
                return path
            if not np.array_equal(seg.state, arriving.state):
                path.add(alpha, seg)
        raise NumericalError(
            f"load path: more than {4 * m + 8} events before collapse; the truss may be "
            "degenerate (parallel identical members): perturb its data, or use "
            "collapse_factor(method='lp') for the collapse factor"
        )

    def _event(
        self,
        form: BoxForm,
        seg: _Segment,
        cand: np.ndarray,
        to_upper: np.ndarray,
        alpha: float,
    ) -> tuple[_Segment, np.ndarray | None, bool]:
        """The branch choice leaving the event at ``alpha``, reached from the
        segment ``seg`` arriving there (``cand``, ``to_upper``: its
        :func:`_event_factors`).

        The members whose event is at ``alpha`` to ``FACTOR_ROUNDING`` are
        tied: elastic ones reaching a yield limit, yielding ones whose
        plastic elongation returns to zero. Which of them change branch is
        the solution of the LCP of their rates (:func:`_rate_switch`); with
        a single member it is that member, as long as the members still
        elastic do not form a mechanism. Where they do (no solution of the
        rate LCP, or one whose elastic members are a mechanism), a tied
        member yields and the state moves along the mechanism at ``alpha``
        (:func:`_along_mechanism`) until a yielding member unloads, so the
        displacements jump; if none does, this is collapse, which the
        mechanism's kinematic bound confirms (:meth:`_confirm_collapse`).
        The new branch choice is resolved in turn until no member is tied.

        Returns
        -------
        seg : _Segment
            The segment leaving ``alpha``, or at collapse the last one whose
            state holds there.
        mechanism : ndarray or None
            At collapse, the branch choice that makes the truss a mechanism
            (``seg``'s with the member that yields last); else None.
        moved : bool
            Whether the state moved along a mechanism at ``alpha`` (so the
            displacements may jump there).

        Raises
        ------
        NumericalError
            If the branch changes at ``alpha`` do not settle, or the
            mechanism's kinematic bound does not confirm collapse.
        """
        tie = alpha * (1.0 + self.FACTOR_ROUNDING)
        moved = False
        for _ in range(2 * form.m + 2):
            tied = np.flatnonzero(cand <= tie)
            if tied.size == 0:
                return seg, None, moved
            elastic = seg.state[tied] == ACTIVE
            # the limit each tied member is at: the one an elastic member
            # reaches, the one a yielding member is about to leave
            side = np.where(
                elastic, np.where(to_upper[tied], UPPER, LOWER), seg.state[tied]
            ).astype(np.int8)
            switch = _rate_switch(form, seg, tied, side)
            if switch is not None:
                state = seg.state.copy()
                rows = tied[switch]
                state[rows] = np.where(seg.state[rows] == ACTIVE, side[switch], ACTIVE)
                try:
                    seg = _affine(form, state, alpha, seg)
                except SingularBlock:
                    pass  # the rate LCP's choice leaves a mechanism: as for no choice
                else:
                    cand, to_upper = _event_factors(form, seg)
                    continue
            if not elastic.any():
                # the rate LCP of members that only unload is positive definite
                raise NumericalError(
                    f"load path: at load factor {alpha:.12g} the members "
                    f"{tied.tolist()} return to elastic together, and no choice among them "
                    "continues the path: the rounding of the data decides; perturb it"
                )
            nxt, yielded, mechanism = _yield_one(form, seg, tied[elastic], side[elastic], alpha)
            if nxt is None:
                self._confirm_collapse(form, seg, yielded, mechanism, alpha)
                return seg, yielded, moved
            seg, moved = nxt, moved or mechanism.size > 0
            cand, to_upper = _event_factors(form, seg)
        raise NumericalError(
            f"load path: at load factor {alpha:.12g} the branch changes of members "
            f"{np.flatnonzero(cand <= tie).tolist()} (reaching yield or unloading together) "
            "cycled without settling; the truss may be degenerate (parallel identical "
            "members): perturb its data, or use collapse_factor(method='lp') for the "
            "collapse factor"
        )

    #: relative distance above a load factor within which a mechanism found
    #: there is collapse: ten times the certificate's default tolerance, below
    #: which a state just beyond collapse would pass the certificate
    COLLAPSE_RESOLUTION = 10.0 * DEFAULT_TOL

    def _confirm_collapse(
        self,
        form: BoxForm,
        seg: _Segment,
        state: np.ndarray,
        mechanism: np.ndarray,
        alpha: float,
    ) -> None:
        r"""Check that the mechanism found at ``alpha`` is a collapse mechanism.

        ``seg``'s state holds at ``alpha``, a lower bound on the collapse
        factor (the static theorem). The mechanism (``mechanism``: a
        direction of ``z`` in the box form's scaled units, in which the
        member yielding last, in ``state``, elongates plastically) gives
        the upper bound of the kinematic theorem,
        ``sum_i c_i |de_i| / P'du`` with ``de = C du`` and ``c_i`` the most
        force member ``i`` can carry (``r + H |p|``; for a wire shortened in
        the mechanism, its force in the state). The members still elastic
        do not deform in an exact mechanism, so the bound is ``alpha``; in
        floating point it exceeds it by the rounding of the mechanism, or,
        where the truss is a mechanism only to rounding (a stiffness that
        double precision does not resolve, so that the block without the
        member is singular to rounding only), by up to the gap to the true
        collapse. Where the bound exceeds ``alpha`` by more than
        ``COLLAPSE_RESOLUTION`` of it, the limit-analysis LP (perfectly
        plastic members only) must put collapse within that of ``alpha``.

        Raises
        ------
        NumericalError
            If neither confirms collapse at ``alpha``: the path cannot tell
            whether the truss collapses there, naming both bounds.
        """
        m = form.m
        P = form.q_load[m:] * form.force_scale
        du = mechanism[m:] * form.length_scale
        de = self.C @ du
        Q, p, _ = form.recover(self, seg.z(alpha), seg.w(alpha))
        limit = self.yield_force + self.hardening_stiffness * np.abs(p)
        c = np.maximum(np.where(self.two_sided | (de >= 0), limit, 0.0), np.abs(Q))
        work = float(P @ du)
        bound = float(c @ np.abs(de)) / work if work > 0 else np.inf
        reach = alpha * (1.0 + self.COLLAPSE_RESOLUTION)
        if bound <= reach:
            return
        plastic = not np.any(self.hardening > 0)
        lp = self._limit_lp(P) if plastic else np.nan
        if lp <= reach:
            return
        k = int(np.flatnonzero(state[:m] != seg.state[:m])[0])
        raise NumericalError(
            f"load path: at load factor {alpha:.12g} member {k} yields and the members still "
            "elastic form a mechanism to rounding, but its kinematic bound on the collapse "
            f"factor is {bound:.12g}"
            + (f" and the limit-analysis LP's factor {lp:.12g}" if plastic else "")
            + ": the truss is too close to a mechanism there for the path to be followed in "
            "double precision (the stiffness left is not resolved), so it gives no state "
            "above this factor, and its collapse factor lies somewhere up to the bound. Use "
            "collapse_factor(method='lp') for the collapse factor (perfectly plastic "
            "members; Truss.solve reports collapse above it), or stiffen the nearly "
            "unbraced part"
        )

    def collapse_factor(self, loads: Any, method: str = "events") -> float:
        r"""The load factor ``alpha_c`` at which ``alpha * loads`` collapses
        the truss (``inf`` if it never does).

        Parameters
        ----------
        loads : dict
            ``node index -> force vector``.
        method : {"events", "lp"}
            ``"events"`` (default): event-to-event continuation of the LCP in
            the load factor (:meth:`load_path`), exact to rounding, with
            hardening too. ``"lp"``: the static theorem of limit analysis,
            ``max alpha`` subject to ``C'Q = alpha P`` and the yield limits
            on ``Q``, by :func:`scipy.optimize.linprog` (HiGHS); perfectly
            plastic members only.

        Returns
        -------
        float

        Raises
        ------
        ProblemError
            For bad ``loads``.
        ParameterError
            For a ``method`` other than these two (checked before any event
            is computed), or ``"lp"`` with hardening.
        """
        # a str first: a numpy array's == is elementwise, with no truth value
        if not (isinstance(method, str) and method in ("events", "lp")):
            raise ParameterError(f"method: 'events' or 'lp', got {_shown(method)}")
        P = self.load_vector(loads)
        if method == "lp":
            return self._limit_lp(P)
        return float(self._continuation(P, stop=np.inf).collapse_factor)

    def _limit_lp(self, P: np.ndarray) -> float:
        from scipy.optimize import linprog

        if np.any(self.hardening > 0):
            raise ParameterError(
                "method='lp': limit analysis assumes perfectly plastic members; "
                "with hardening use method='events'"
            )
        if not np.any(P):
            return np.inf
        r = self.yield_force
        # variables of order one: y = Q / r in [-1, 1] (wires (-inf, 1]) and
        # a = alpha |P| / max r, so that C' diag(r / max r) y = a P / |P|
        # (every coefficient of order one, the load factor's included)
        sP, sr = float(np.abs(P).max()), float(r.max())
        A_eq = np.hstack([self.C.T * (r / sr)[None, :], -(P / sP)[:, None]])
        bounds = [(-1.0 if ts else None, 1.0) for ts in self.two_sided] + [(0.0, None)]
        c = np.zeros(self.n_members + 1)
        c[-1] = -1.0
        tight = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
        res = linprog(
            c,
            A_eq=A_eq,
            b_eq=np.zeros(A_eq.shape[0]),
            bounds=bounds,
            method="highs-ds",
            options=tight,
        )
        if res.status == 3:
            return np.inf
        if res.status != 0:
            raise NumericalError(f"limit-analysis LP failed: {res.message}")
        return float(res.x[-1]) * sr / sP

    def __repr__(self) -> str:
        kinds = f"{int(self.two_sided.sum())} bars, {int((~self.two_sided).sum())} wires"
        return f"Truss({self.dim}-D, {self.n_nodes} nodes, {self.n_members} members: {kinds})"


def _read_only(arr: np.ndarray) -> np.ndarray:
    """``arr``, which its caller owns and hands to a result, made read-only:
    a result's arrays cannot then be changed under its ``verified``."""
    arr.setflags(write=False)
    return arr


def _carrier(problem: LCP, state: np.ndarray) -> Solution:
    """A Solution of ``problem`` that carries the branch choice ``state``
    and nothing else (its ``z`` is zero, not the iterate of ``state``):
    :func:`binlin.solve` warm-starts from a Solution's ``state``, bounds
    included, which a boolean ``init`` mask cannot express."""
    state = np.asarray(state, dtype=np.int8)
    zero = np.zeros(problem.n)
    return Solution.certified(
        problem, Status.MAX_ITERATIONS, zero, state, (), 0, "factor", DEFAULT_TOL, perf_counter()
    )


@dataclass(frozen=True, eq=False)
class _Segment:
    """A branch choice of the box MLCP whose active block is regular, with
    that block factorised and its iterate affine in the load factor from
    ``alpha0``: ``z = z0 + (alpha - alpha0) zq``, ``w = w0 + (alpha -
    alpha0) wq`` (``q = alpha q1``; the bounds give the constant part).
    ``base`` is None for a block factorised afresh, else the segment whose
    factor ``fac`` pivots (:class:`_Pivoted`)."""

    state: np.ndarray
    active: np.ndarray
    fac: Factor | SparseFactor | _Pivoted
    alpha0: float
    z0: np.ndarray
    zq: np.ndarray
    w0: np.ndarray
    wq: np.ndarray
    base: _Segment | None

    def z(self, alpha: float) -> np.ndarray:
        return self.z0 + (alpha - self.alpha0) * self.zq

    def w(self, alpha: float) -> np.ndarray:
        return self.w0 + (alpha - self.alpha0) * self.wq


class _Pivoted(Factor):
    r"""The active block ``M[A', A']`` of a branch choice solved through a
    factorised block ``M[A, A]`` of a nearby one, ``A' = A - R + D``: its
    principal pivot transform on the rows ``R`` that left it and ``D`` that
    joined it.

    Where a member's yielding leaves the elastic members nearly a
    mechanism, held only by a member that hardly acts on it (its
    elongation in the mechanism a hundred-thousandth of the others', its
    plastic elongation just back to zero as the state moved along the
    mechanism) or by a stiffness as small, ``M[A', A']`` is numerically
    singular (its condition is about that of the stiffness squared), while
    ``M[A, A]`` and the small pivot block ``T`` (the mechanism's coupling
    to those rows) are well conditioned. ``M[A', A'] y = r`` is ``y_A = W(r~ +
    E_R mu - M[A, D] y_D)`` with ``W = M[A, A]^{-1}``, ``r~`` the ``r`` of the
    rows kept, ``y_R = 0`` and the rows ``D`` (``mu``: the multipliers of
    ``y_R = 0``), so ``T [mu; y_D] = [-(W r~)_R; r_D - M[D, A] W r~]`` with
    ``T = [E_R' X; M[D, A] X + (0, M[D, D])]``, ``X = W (E_R, -M[A, D])``.

    Raises
    ------
    SingularBlock
        If ``T`` has cancelled to rounding beside its terms: ``M[A', A']``
        is singular.
    """

    def __init__(self, form: BoxForm, base: _Segment, active: np.ndarray) -> None:
        A = base.active
        self._base, self._kept = base.fac, np.isin(A, active)
        R, D = A[~self._kept], np.setdiff1d(active, A)
        self._at = np.flatnonzero(~self._kept)
        self._into = np.searchsorted(active, A[self._kept]), np.searchsorted(active, D)
        self._MAD = form.operator.columns(D)[A]
        E = np.zeros((A.size, R.size + D.size))
        E[self._at, np.arange(R.size)] = 1.0
        E[:, R.size :] = -self._MAD
        X = base.fac.solve(E)
        # one step of refinement against M itself; its correction estimates
        # the error of X, which is that of T's entries
        dX = base.fac.solve(E - form.operator.sparse_block(A, A) @ X)
        self._X = X = X + dX
        T = np.vstack([X[self._at], self._MAD.T @ X])
        MDD = form.operator.block(D, D)
        T[R.size :, R.size :] += MDD
        error = np.vstack([dX[self._at], self._MAD.T @ dX])
        terms = max(
            float(np.abs(X).max(initial=0.0)),
            float((np.abs(self._MAD).T @ np.abs(X)).max(initial=0.0)),
            float(np.abs(MDD).max(initial=0.0)),
        )
        # singular where rounding of T's terms, or an error of its entries
        # of the size of the correction, changes T^{-1} by a hundredth
        scale = max(T.shape[0] * terms, 100.0 * float(np.abs(error).max()) / RCOND_MIN)
        self._T = factorize(T, anorm=scale)
        self.k, self.kind, self.rcond = active.size, "pivoted", self._T.rcond

    def solve(self, r: np.ndarray) -> np.ndarray:
        """``M[A', A']^{-1} r`` for a vector or a matrix of right-hand sides
        on the rows ``A'`` in increasing order."""
        kept, (into_kept, into_D) = self._kept, self._into
        rt = np.zeros((kept.size,) + r.shape[1:])
        rt[kept] = r[into_kept]
        y0 = self._base.solve(rt)
        small = self._T.solve(np.concatenate([-y0[self._at], r[into_D] - self._MAD.T @ y0]))
        yA = y0 + self._X @ small
        out = np.empty((self.k,) + r.shape[1:])
        out[into_kept] = yA[kept]
        out[into_D] = small[self._at.size :]
        return out


def _affine(
    form: BoxForm, state: np.ndarray, alpha0: float, near: _Segment | None = None
) -> _Segment:
    """The segment of the branch choice ``state`` from ``alpha0``. Its block
    is factorised afresh or, where that is numerically singular, pivoted
    from the base of ``near`` (a segment the path was on at ``alpha0``).
    Raises SingularBlock when it is singular (the elastic members, with
    the yielding ones at their limits, are a mechanism)."""
    M, q1, lo, up = form.M, form.q_load, form.lower, form.upper
    n = M.shape[0]
    active = state == ACTIVE
    A = np.flatnonzero(active)
    fac: Factor | SparseFactor | _Pivoted
    base = None
    try:
        if form.operator.sparse and A.size > FactorKernel.FRESH_MAX:  # as the engine does
            fac = SparseFactor(form.operator, True, np.zeros(n, dtype=bool))
            fac.reset(active)
        else:
            fac = factorize(form.operator.block(A, A))
    except SingularBlock:
        if near is None:
            raise
        base = near if near.base is None else near.base
        fac = _Pivoted(form, base, A)
    z0 = np.where(state == UPPER, up, np.where(state == LOWER, lo, 0.0))
    zq = np.zeros(n)
    rhs = np.column_stack([-(M @ z0)[A] - alpha0 * q1[A], -q1[A]])
    sol = fac.solve(rhs)
    # refined against M itself: the events come from z0 and zq, and on a
    # nearly singular block (a near-mechanism) their rounding put a collapse
    # 1e-12 beyond the LP's, its last state 2e-7 over a yield force; the
    # pivot transform rounds further (refine uses only the factor's solve,
    # which a SparseFactor has too)
    block = form.operator.sparse_block(A, A)
    sol = refine(lambda x: block @ x, fac, rhs, sol)  # type: ignore[arg-type]
    z0[A], zq[A] = sol[:, 0], sol[:, 1]
    return _Segment(state.copy(), A, fac, alpha0, z0, zq, M @ z0 + alpha0 * q1, M @ zq + q1, base)


def _event_factors(form: BoxForm, seg: _Segment) -> tuple[np.ndarray, np.ndarray]:
    """Per row, the load factor at which ``seg``'s branch choice stops
    holding there (``inf``: never; only member rows have one): an elastic
    member reaches a yield limit (the upper one where ``to_upper``), a
    yielding member's plastic elongation returns to zero."""
    n, m = seg.state.size, form.m
    lo, up = form.lower, form.upper
    a0, z0, zq, w0, wq = seg.alpha0, seg.z0, seg.zq, seg.w0, seg.wq
    rows = np.arange(m)
    el = rows[seg.state[:m] == ACTIVE]
    yl = rows[seg.state[:m] != ACTIVE]
    cand = np.full(n, np.inf)
    to_upper = np.zeros(n, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_up = np.where(zq[el] > 0, a0 + (up[el] - z0[el]) / zq[el], np.inf)
        t_lo = np.where((zq[el] < 0) & np.isfinite(lo[el]), a0 + (lo[el] - z0[el]) / zq[el], np.inf)
        leave = np.where(seg.state[yl] == UPPER, wq[yl] > 0, wq[yl] < 0)
        cand[yl] = np.where(leave, a0 - w0[yl] / wq[yl], np.inf)
    cand[el] = np.minimum(t_up, t_lo)
    to_upper[el] = t_up <= t_lo
    return cand, to_upper


def _rate_switch(
    form: BoxForm, seg: _Segment, tied: np.ndarray, side: np.ndarray
) -> np.ndarray | None:
    r"""Which of the ``tied`` member rows change branch at an event, from the
    LCP of their rates (True: it changes); None if that LCP has no solution.

    On ``seg``'s branch choice every tied row leaves its limit (``side``:
    ``+1`` the upper, ``-1`` the lower) as the load factor grows. A tied
    elastic row ``i`` may instead stay at the limit, with a plastic
    elongation rate ``x_i = -side_i dw_i >= 0``; a tied yielding row may
    instead become elastic, its force leaving the limit at the rate
    ``x_i = -side_i dz_i >= 0``. The other rows keep their branches, so
    the rates ``y`` of the tied rows' own quantities (``-side dz`` of an
    elastic row, ``-side dw`` of a yielding one, each ``>= 0`` where it
    keeps its branch) are affine in ``x`` through the active block's
    inverse (its principal pivot transform on the tied rows, the ``T`` of
    :class:`_Pivoted`): ``y = S T S x - S c``, ``S = diag(side)``, ``c`` the
    rates on ``seg``, with ``x' y = 0``. ``T`` has the inverse's (positive
    semidefinite) block of the elastic tied rows and the (positive) Schur
    complement of the yielding ones on its diagonal and off-diagonal
    blocks of opposite sign, so the LCP is monotone: Lemke's method
    solves it or proves it has no solution, which means that no change of
    branches among the tied rows continues the path (the elastic members
    then become a mechanism). A row changes where the solution's ``x`` is
    basic, which keeps the new active block regular.
    """
    if tied.size == 1:
        # its rate LCP is 1 x 1 with a positive entry unless the member's
        # yielding leaves a mechanism, which the new block's factorisation
        # tells
        return np.ones(1, dtype=bool)
    A = seg.active
    elastic = seg.state[tied] == ACTIVE
    at = np.searchsorted(A, tied[elastic])
    entering = form.operator.columns(tied[~elastic])  # M[:, j] of the yielding tied rows
    E = np.zeros((A.size, tied.size))
    E[at, np.flatnonzero(elastic)] = 1.0
    E[:, ~elastic] = -entering[A]
    X = seg.fac.solve(E)
    T = np.empty((tied.size, tied.size))
    T[elastic] = X[at]
    T[~elastic] = entering[A].T @ X  # M symmetric: M[j, A] = M[A, j]'
    T[np.ix_(~elastic, ~elastic)] += entering[tied[~elastic]]
    c = np.where(elastic, seg.zq[tied], seg.wq[tied])
    s = side.astype(float)
    sol = engine_solve(LCP(s[:, None] * T * s[None, :], -s * c), method="auto")
    return (sol.state == ACTIVE) if sol.success else None


def _yield_one(
    form: BoxForm, seg: _Segment, rows: np.ndarray, sides: np.ndarray, alpha: float
) -> tuple[_Segment | None, np.ndarray, np.ndarray]:
    """One of the tied elastic member ``rows`` yields at its limit ``sides``
    at ``alpha``: the first whose yielding makes the others a mechanism, if
    one does, else the first.

    With the yielded member at its limit the truss stays at the same state
    at ``alpha``. Where the members still elastic are a mechanism
    (displacements along it strain no elastic member, and the forces do
    not change), the state moves along it at ``alpha``
    (:func:`_along_mechanism`): the yielding member's plastic elongation
    grows, and so do or shrink the other yielding members'. The first of
    those that returns to zero becomes elastic again and closes the
    mechanism; the displacements jump unless it was already at zero. If
    none does, the mechanism is a collapse mechanism: it dissipates energy
    at every yielding member, so by the kinematic theorem no load factor
    above ``alpha`` is carried, while the state at ``alpha`` is.

    Returns
    -------
    seg : _Segment or None
        The new segment at ``alpha``; None at collapse.
    state : ndarray
        The branch choice with the member yielding.
    mechanism : ndarray
        At collapse, the mechanism (a direction of ``z``); else empty.
    """
    first: tuple[_Segment, np.ndarray] | None = None
    for k, side in zip(rows, sides, strict=True):
        state = seg.state.copy()
        state[k] = side
        try:
            new = _affine(form, state, alpha, seg)
        except SingularBlock:
            closed, mechanism = _along_mechanism(form, seg, int(k), int(side), alpha)
            return closed, state, mechanism
        if first is None:
            first = (new, state)
    assert first is not None  # rows is not empty
    return first[0], first[1], np.empty(0)


def _along_mechanism(
    form: BoxForm, seg: _Segment, k: int, side: int, alpha: float
) -> tuple[_Segment | None, np.ndarray]:
    """The segment at ``alpha`` after member row ``k`` yields at its limit
    ``side`` and the mechanism it leaves moves until a yielding member's
    plastic elongation returns to zero, and the mechanism (a direction of
    ``z``, along which ``k`` elongates plastically); the segment is None
    if no member closes the mechanism (see :func:`_yield_one`).

    The mechanism is ``x = M_AA^{-1} e_k`` of ``seg``'s (regular) active
    block ``A``: the block without ``k`` maps it to zero, so it moves
    only ``k``'s ``w`` (by one) and the yielding rows' ``w``. The members
    whose ``w`` moves towards zero are tried in the order in which they
    reach it (a ratio test, as in a pivot of Lemke's method); one closes
    the mechanism where the block it leaves is regular (one whose ``w``
    moves by rounding only does not)."""
    x = np.zeros(seg.state.size)
    x[seg.active] = seg.fac.solve((seg.active == k).astype(float))
    x *= -side  # k's w then grows away from its limit: w_k = -side s, s >= 0
    dw = form.operator.matvec(x)
    yielding = np.flatnonzero(seg.state != ACTIVE)
    # a yielding row's w is <= 0 at the upper limit and >= 0 at the lower:
    # it returns to zero where it moves towards the other sign
    closing = yielding[seg.state[yielding] * dw[yielding] > 0]
    w = seg.w(alpha)
    for j in closing[np.argsort(np.maximum(-w[closing] / dw[closing], 0.0), kind="stable")]:
        state = seg.state.copy()
        state[k], state[j] = side, ACTIVE
        try:
            return _affine(form, state, alpha, seg), x
        except SingularBlock:
            continue
    return None, x


def _jumps(before: _Segment, after: _Segment, alpha: float) -> bool:
    """Whether the box MLCP's solutions of the segments ``before`` and
    ``after`` differ at load factor ``alpha`` by more than ``DOMAIN_TOL`` of
    the larger, in its scaled units: the state jumps there."""
    z_before, z_after = before.z(alpha), after.z(alpha)
    scale = max(1.0, float(np.abs(z_before).max()), float(np.abs(z_after).max()))
    return float(np.abs(z_after - z_before).max()) > DOMAIN_TOL * scale


@dataclass
class _Path:
    """The load path's points (their factors, member states and, where the
    block is pivoted, segments: the engine, which factorises it afresh,
    may find it singular), events, first yield and collapse factors."""

    form: BoxForm
    factors: list[float] = dataclasses.field(default_factory=list)
    states: list[np.ndarray] = dataclasses.field(default_factory=list)
    segments: list[_Segment | None] = dataclasses.field(default_factory=list)
    events: list[PathEvent] = dataclasses.field(default_factory=list)
    first_yield: float = np.nan
    collapse_factor: float = np.nan

    def add(self, alpha: float, seg: _Segment) -> None:
        """A point at ``alpha`` on ``seg``."""
        self.factors.append(alpha)
        self.states.append(seg.state[: self.form.m].copy())
        self.segments.append(None if seg.base is None else seg)
