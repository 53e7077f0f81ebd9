"""Solutions, their status and their certificate.

A :class:`Solution` is built once, frozen, and can check itself: its
:meth:`Solution.residuals` recomputes the certificate from the original
problem data, never from a kernel's internal state.
"""

from __future__ import annotations

import enum
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .arrays import frozen, real_array
from .errors import ParameterError, ProblemError
from .farkas import Infeasibility
from .operators import asymmetric_entry
from .problem import ReadOnlyArrays
from .scale import (
    basic_variables,
    carried_rounding,
    dependence_scales,
    known_scales,
    own_scales,
    row_scales,
    zone_scale,
    zone_scales,
)

__all__ = ["Status", "IterationRecord", "Certificate", "Solution", "check_lcp", "DEFAULT_TOL"]

_EPS = np.finfo(float).eps

#: default relative tolerance of the certificate (see :class:`Certificate`)
DEFAULT_TOL = 1e-9


class Status(enum.Enum):
    """How a solve ended. ``status.message`` says what happened and what to do."""

    SOLVED = "solved"
    MAX_ITERATIONS = "max_iterations"
    SINGULAR = "singular"
    INFEASIBLE = "infeasible"
    RAY_TERMINATION = "ray_termination"
    NOT_VERIFIED = "not_verified"
    NUMERICAL_ERROR = "numerical_error"

    @property
    def message(self) -> str:
        return _MESSAGES[self]

    def __str__(self) -> str:
        return f"{self.value}: {self.message}"


_MESSAGES = {
    Status.SOLVED: "solved; the solution satisfies the certificate against the original M and q",
    Status.MAX_ITERATIONS: (
        "iteration limit reached before a consistent choice of branches was found; "
        "raise max_iter; if M is not a P-matrix (principal pivoting can then cycle, and "
        "Lemke's method end without an answer), use method='auto', which runs principal "
        "pivoting, then Lemke's method, then for a small problem a search of every branch "
        "choice; where 'auto' itself ended so, start it from a branch choice near the answer "
        "(init, e.g. the Solution of a nearby problem)"
    ),
    Status.SINGULAR: (
        "a principal block of M was singular for an active set the pivoting reached: M is "
        "not a P-matrix, or M is so ill-conditioned that the block is singular to rounding "
        "(a reciprocal condition below 2e-13, which a positive definite M of condition 1e13 "
        "or more can reach: rescale the problem's units, or coarsen a fine grid), or an "
        "equality row is dependent on the others or empty (a solution, "
        "if there is one, is then not unique in those rows: binlin retries without the "
        "equality rows that are combinations of the others, so either that failed too or "
        "their q contradicts the rows they combine); with method='schur', M itself or a "
        "block of its inverse may instead be numerically singular because M is "
        "ill-conditioned: use method='factor' or 'auto'; otherwise use method='lemke' or "
        "'auto' (from 'auto', Lemke's method has failed too)"
    ),
    Status.INFEASIBLE: (
        "no solution: proved by a Farkas certificate checked against the original data "
        "(solution.infeasibility), or by trying every branch choice (solution.exhausted); "
        "check the data (signs of q, missing supports or sources)"
    ),
    Status.RAY_TERMINATION: (
        "no conclusion: Lemke's method ended on a secondary ray from every start, and no "
        "Farkas certificate of infeasibility was found; for an M that is not copositive-plus "
        "(positive semidefinite, for instance) a ray proves nothing, and the problem may have "
        "a solution; use method='auto' (pivoting, and for a small problem a search of every "
        "branch choice)"
    ),
    Status.NOT_VERIFIED: (
        "the final iterate fails the certificate against the original data (see "
        "solution.residuals()); the problem may be too ill-conditioned for the tolerance: "
        "rescale it or loosen tol"
    ),
    Status.NUMERICAL_ERROR: (
        "non-finite values appeared while solving, or the answer lies beyond floating point; "
        "check the scaling of M and q"
    ),
}


#: what SINGULAR means from Lemke's method, which never factorises a block
#: the pivoting reached: it ends so only when it cannot start
_LEMKE_SINGULAR = (
    "Lemke's method found no starting basis it could use: each start keeps the variables "
    "of the equality rows basic with some zones, and needs the block of M on those rows "
    "and zones non-singular; it was singular for every start tried (the equality rows "
    "alone, the first estimate's zones, a greedy completion by the zones of smallest q). "
    "An equality row or column of M that is empty or a combination of the others makes "
    "every such block singular (binlin retries without the equality rows that are "
    "combinations of the others, so either that failed too or their q contradicts the "
    "rows they combine); use method='auto', whose principal pivoting needs no such start"
)


#: the statuses of a solve that ended without an answer either way
_NO_ANSWER = frozenset({Status.MAX_ITERATIONS, Status.SINGULAR, Status.RAY_TERMINATION})


@dataclass(frozen=True, eq=False)
class IterationRecord(ReadOnlyArrays):
    """One iteration of the pivot engine.

    Attributes
    ----------
    iteration : int
        0 for the initial estimate, then 1, 2, ...
    toggled : ndarray of int
        Zones whose branch was reversed to reach this iterate (for iteration
        0, the zones assumed active at the start).
    n_infeasible : int
        Mis-specified zones at this iterate (those the paper's test vector
        V, eq. 6 / 25, shows negative).
    n_active : int
        Zones (and equality rows) in the active branch at this iterate.
    rule : str
        ``"init"``, ``"block"`` (reverse all mis-specified zones, the paper's
        rule), ``"halved"`` (a block step that met a singular block, taken
        with the most violated half, quarter, ... of its entering zones),
        ``"single"`` (the safeguard's least-index pivot, or a retreat from a
        singular block), ``"descent"`` (a step of the primal active-set
        method that a stalled run of a symmetric ``M`` goes on with,
        :mod:`binlin.engine.descent`), ``"polish"`` (resumed after the final
        re-solve found a zone the kernel's rounding hid), ``"lemke-start"``
        (a starting point of Lemke's method) or ``"lemke"`` (one of its
        pivots).
    energy : float or None
        The stored energy of the paper, eq. 26: ``U = sum_{free i} q_i z_i``
        over the equality rows (``F x D`` for load-controlled contact).
        ``None`` when the problem has no equality row.
    objective : float or None
        The QP objective ``1/2 z'Mz + q'z`` at the iterate (symmetric ``M``
        only; the iterates are infeasible until the last, so it need not
        decrease).
    seconds : float
        Wall time spent computing this iterate.
    """

    iteration: int
    toggled: np.ndarray
    n_infeasible: int
    n_active: int
    rule: str
    energy: float | None
    objective: float | None
    seconds: float

    read_only = ("toggled",)

    def __post_init__(self) -> None:
        # frozen copies: the caller's array stays its own
        object.__setattr__(self, "toggled", frozen(np.asarray(self.toggled, dtype=np.int64)))

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["toggled"] = [int(i) for i in self.toggled]
        return d


@dataclass(frozen=True)
class Certificate:
    r"""Residuals of a candidate solution, recomputed from the original data.

    With ``w = M z + q`` and, on complementarity rows ``C``, bounds
    ``l <= z <= u`` (plain LCP: ``l = 0``, ``u = inf``). A candidate with a
    non-finite entry gets NaN measures and ``ok`` False.

    Attributes
    ----------
    complementarity : float
        ``max_i max(|(z_i - l_i) w_i^+|, |(u_i - z_i) w_i^-|)`` over finite
        bounds (plain LCP: ``max z_i w_i^+``).
    min_z : float
        The least distance to a bound, ``min_i min(z_i - l_i, u_i - z_i)``
        over ``C`` (plain LCP: ``min z``); negative when a bound is crossed.
    min_w : float
        The least sign-constrained ``w`` (``w_i`` where ``u_i = inf``,
        ``-w_i`` where ``l_i = -inf``; plain LCP: ``min w``).
    equality : float
        ``max |w_i|`` over the equality rows.
    rel_complementarity, rel_min_z, rel_min_w, rel_equality : float
        The same measures, each row on its own scale (see Notes):
        ``max_i min(dist_i / s_{z,i}, w_i^pm / s_i)`` over the products
        (the nearer branch: a zone must be on one of them to ``tol``; a
        product of the two would pass a zone off both by ``sqrt(tol)``),
        ``min_i min(z_i - l_i, u_i - z_i, 0) / sigma_i``,
        ``min_i (signed w_i / s_i)`` and ``max_i |w_i| / s_i``.
    scale_z : float
        ``max |z_i|`` over ``C``.
    scale_w : float
        ``max_i s_i``.
    tol : float
        The relative tolerance ``ok`` was judged with.
    ok : bool
        True when every relative violation is at most ``tol``.
    max_relative : float
        The worst relative violation (0 for an exact solution).

    Notes
    -----
    The relative measures take each row on the scale of the terms that make
    it up (:mod:`binlin.scale`): ``s_i = (|M| |z|)_i + |q_i|``, and each zone
    on its own scale ``sigma_i`` (:func:`binlin.scale.zone_scales`:
    ``s_i / |M_ii|``, at most the largest zone of what it depends on, and at
    least the rounding its row carries in). In ``rel_complementarity``,
    ``s_{z,i} = max(sigma_i, |b_i|)`` for the distance's bound ``b_i``: the
    distance ``z_i - l_i`` is of the size of the bound when the solution is
    small beside it (a box ``[-1, 2]`` around a zone at ``1e-17``). A row
    that fails on its own terms is judged again with the rounding it takes
    from what it depends on (:func:`binlin.scale.dependence_scales`,
    :func:`binlin.scale.carried_rounding`): each variable it reads is known
    to ``eps`` of its own scale, never of more than the largest of what the
    row depends on, and rounding is carried by the coefficients that couple
    variables, through variables that are not exactly at a bound, so no
    decoupled, or faintly coupled, large part of a problem excuses a small
    one. The relative values reported are those of the first judgement for
    the rows that pass it. The measures do not depend on the units of each
    row, on a constant added to the influence matrix, or on the condition
    number of ``M``.
    """

    complementarity: float
    min_z: float
    min_w: float
    equality: float
    rel_complementarity: float
    rel_min_z: float
    rel_min_w: float
    rel_equality: float
    scale_z: float
    scale_w: float
    tol: float
    ok: bool

    @property
    def max_relative(self) -> float:
        """The worst relative violation (0 for an exact solution)."""
        return max(
            self.rel_complementarity,
            max(-self.rel_min_z, 0.0),
            max(-self.rel_min_w, 0.0),
            self.rel_equality,
        )

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def __str__(self) -> str:
        return (
            f"complementarity {self.rel_complementarity:.2e}, min z {self.rel_min_z:.2e}, "
            f"min w {self.rel_min_w:.2e}, equality {self.rel_equality:.2e} "
            f"(relative; tol {self.tol:.1e}: {'ok' if self.ok else 'FAILED'})"
        )


def checked_tol(tol: Any) -> float:
    """``tol`` (``None``: :data:`DEFAULT_TOL`) as a float in ``(0, 1)``.

    Raises
    ------
    ParameterError
        For anything else: a tolerance of 1 or more passes a ``w`` of the
        wrong sign as large as its own terms.
    """
    if tol is None:
        return DEFAULT_TOL
    number = isinstance(tol, (int, float, np.integer, np.floating))
    if isinstance(tol, (bool, np.bool_)) or not (number and np.isfinite(tol) and 0 < tol < 1):
        raise ParameterError(f"tol: must be a number in (0, 1), got {tol!r}")
    return float(tol)


def _measures(
    problem: Any,
    z: np.ndarray,
    w: np.ndarray,
    s: np.ndarray,
    own: np.ndarray,
    cap: np.ndarray,
    rescue: np.ndarray,
    tol: float,
) -> tuple[np.ndarray, float, float, float, float]:
    """The certificate's relative measures on the row scales ``s`` and the
    zone scales from their own scales ``own``, caps ``cap`` and the
    rounding ``rescue`` their rows take (:func:`binlin.scale.zone_scales`):
    each row's
    worst (its complementarity, ``z_i`` beyond a bound, the wrong sign of
    ``w_i``, the residual of an equality row), and over the rows the largest
    complementarity, the least signed distance of ``z_i`` to a bound on its
    zone's scale, the least signed ``w_i / s_i`` and the largest equality
    residual."""
    c, free = ~problem.free, problem.free
    rows = np.zeros(problem.n)
    sigma = np.ones(problem.n)
    C = np.flatnonzero(c)
    sigma[C] = zone_scales(problem, C, own[C], cap[C], rescue[C], tol)
    comp, least_z = 0.0, 0.0
    for bound, dist, part in (
        (problem.lower, z - problem.lower, np.maximum(w, 0.0)),
        (problem.upper, problem.upper - z, np.maximum(-w, 0.0)),
    ):
        m = c & np.isfinite(bound)
        # the nearer of the two branches, each on its own scale: a product of
        # the two would pass a zone off both by sqrt(tol)
        val = np.minimum(np.abs(dist[m]) / np.maximum(sigma[m], np.abs(bound[m])), part[m] / s[m])
        beyond = np.minimum(dist[m], 0.0) / sigma[m]
        rows[m] = np.maximum(rows[m], np.maximum(val, -beyond))
        comp = max(comp, float(val.max(initial=0.0)))
        least_z = min(least_z, float(beyond.min(initial=0.0)))
    ratio = w / s
    ge = c & ~np.isfinite(problem.upper)  # rows where w >= 0 is required
    le = c & ~np.isfinite(problem.lower)  # ... and w <= 0
    signed = np.concatenate([ratio[ge], -ratio[le]])
    rows[ge] = np.maximum(rows[ge], -ratio[ge])
    rows[le] = np.maximum(rows[le], ratio[le])
    rows[free] = np.abs(ratio[free])
    return (
        rows,
        comp,
        least_z,
        float(signed.min()) if signed.size else 0.0,
        float(rows[free].max(initial=0.0)),
    )


def certify(
    problem: Any, z: np.ndarray, w: np.ndarray | None = None, tol: float | None = None
) -> Certificate:
    """The certificate of ``z`` for an :class:`~binlin.LCP` (``w`` is
    recomputed from ``M`` and ``q`` unless given; pass it only when it was
    itself computed from the original data)."""
    tol = checked_tol(tol)
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        # a candidate at the edge of floating point: non-finite values fail
        # the certificate, numpy need not warn of them too
        return _certify(problem, np.asarray(z, dtype=np.float64), w, tol)


def _certify(problem: Any, z: np.ndarray, w: np.ndarray | None, tol: float) -> Certificate:
    op, q = problem.operator, problem.q
    op.unchanged()  # the scales below rest on values the operator kept from M
    if w is None:
        w = op.matvec(z) + q
    c = ~problem.free
    lo, up = problem.lower, problem.upper
    finite_lo = c & np.isfinite(lo)
    finite_up = c & np.isfinite(up)
    dist = np.concatenate([(z - lo)[finite_lo], (up - z)[finite_up]])
    min_z = float(min(dist.min(initial=np.inf), np.inf))
    sign_w = np.concatenate([w[c & ~np.isfinite(up)], -w[c & ~np.isfinite(lo)]])
    min_w = float(sign_w.min(initial=np.inf))
    wp, wm = np.maximum(w, 0.0), np.maximum(-w, 0.0)
    comp = np.concatenate(
        [np.abs((z - lo)[finite_lo] * wp[finite_lo]), np.abs((up - z)[finite_up] * wm[finite_up])]
    ).max(initial=0.0)
    equality = float(np.abs(w[problem.free]).max(initial=0.0))
    if not np.all(np.isfinite(z)) or not np.all(np.isfinite(w)):
        nan = float("nan")
        return Certificate(nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, tol, False)
    s = row_scales(problem, z, rounding=0.0)
    # first on each row's and zone's own terms (the tightest scales), then,
    # for the rows that fail there, with what they read (see Certificate)
    own = own_scales(problem, z, np.arange(problem.n), s)
    cap, rescue = np.abs(z), _EPS * np.abs(problem.operator.diagonal()) * own
    rows, comp_rel, z_rel, w_rel, eq_rel = _measures(problem, z, w, s, own, cap, rescue, tol)
    failing = np.flatnonzero(rows > tol)
    if failing.size:
        cap[failing], zmax = dependence_scales(problem, z, failing)
        support = np.union1d(np.flatnonzero(basic_variables(problem, z)), failing)
        own[support] = own_scales(problem, z, support, s[support], lambda k: s[k])
        known = known_scales(problem, z, own)
        rescue[failing] = carried_rounding(problem, z, failing, known, zmax)
        s[failing] = np.maximum(s[failing], rescue[failing])
        # a failing zone is judged on no more than what it depends on
        own[failing] = np.minimum(own[failing], zmax)
        _, comp_rel, z_rel, w_rel, eq_rel = _measures(problem, z, w, s, own, cap, rescue, tol)
    s_z = zone_scale(problem, z)
    s_w = float(s.max())
    min_z = 0.0 if min_z == np.inf else min_z
    min_w = 0.0 if min_w == np.inf else min_w
    rel = (comp_rel, z_rel, w_rel, eq_rel)
    ok = bool(rel[0] <= tol and rel[1] >= -tol and rel[2] >= -tol and rel[3] <= tol)
    return Certificate(
        float(comp), min_z, min_w, equality, rel[0], rel[1], rel[2], rel[3], s_z, s_w, tol, ok
    )


def check_lcp(
    M: Any,
    q: Any,
    z: Any,
    free: Any = None,
    *,
    lower: Any = None,
    upper: Any = None,
    tol: float | None = None,
) -> Certificate:
    """Certificate of a candidate solution ``z`` of ``w = M z + q``.

    Parameters
    ----------
    M : array_like, scipy sparse matrix, AbstractOperator or LCP, shape (n, n)
        The matrix, as for :class:`binlin.LCP`; or a whole LCP, which states
        its own ``q``, equality rows and bounds (``q`` is then None or the
        LCP's own, and ``free``, ``lower``, ``upper`` are None).
    q : array_like, shape (n,)
        The constant vector.
    z : array_like, shape (n,)
        The candidate: numbers, not booleans (refused as ``q`` refuses
        them: ``True`` would be read as 1).
    free : sequence of int or bool mask, optional
        Equality rows, as for :class:`binlin.LCP`.
    lower, upper : float or array_like, shape (n,), optional
        Keyword-only bounds of three-branch zones, as for :class:`binlin.LCP`
        (default ``0`` and ``+inf``).
    tol : float, optional
        Keyword-only relative tolerance for ``ok`` (default
        ``DEFAULT_TOL = 1e-9``).

    Returns
    -------
    Certificate
        Complementarity, the most negative ``z`` and ``w``, and the
        equality-row residual, each absolute and relative to scale.

    Raises
    ------
    ProblemError
        Malformed problem data, a ``z`` of the wrong length or holding
        booleans, or options
        given beside an LCP (they would be ignored).
    ParameterError
        A ``tol`` outside ``(0, 1)``.

    Examples
    --------
    >>> import binlin
    >>> c = binlin.check_lcp([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0], [4/3, 7/3])
    >>> c.ok
    True
    """
    from .problem import LCP

    if isinstance(M, LCP):
        problem = M
        given = {"free": free, "lower": lower, "upper": upper}
        if q is not None and not np.array_equal(np.asarray(q, dtype=object), M.q):
            given["q"] = q
        extra = [k for k, v in given.items() if v is not None]
        if extra:  # they would be ignored: the LCP states its own
            raise ProblemError(
                f"{', '.join(extra)}: M is an LCP, which states its own q, free rows "
                "and bounds; pass None (or build the LCP with these)"
            )
    else:
        problem = LCP(M, q, free=free, lower=lower, upper=upper)
    zz = real_array(z, "z", "a vector of floats", copy=False, booleans=False)
    if zz.ndim == 2 and 1 in zz.shape:
        zz = zz.ravel()  # a column or row vector
    if zz.shape != (problem.n,):
        raise ProblemError(f"z: expected a vector of length {problem.n}, got shape {np.shape(z)}")
    return certify(problem, zz, tol=tol)


@dataclass(frozen=True, eq=False)
class Solution(ReadOnlyArrays):
    """The result of a solve.

    Attributes
    ----------
    z, w : ndarray
        The solution pair, ``w = M z + q`` (``w`` recomputed from the
        original data; on active rows it is the branch law's exact 0, and
        the residual there is in ``certificate``).
    active : ndarray of bool
        True where ``z`` is basic and ``w = 0`` (free rows included): the
        zones in contact, diodes conducting, members yielding.
    state : ndarray of int8
        Per row: ``0`` active (interior), ``-1`` at the lower bound, ``+1``
        at the upper bound. For a plain LCP ``state == -1`` exactly where
        ``active`` is False.
    success : bool
        True only for a solution verified from the original ``M`` and ``q``.
    status : Status
        What happened; ``status.message`` says what to do.
    iterations : int
        Iterations of the pivot engine (pivots for Lemke, branch choices
        tried for ``"exhaustive"``).
    trace : tuple of IterationRecord
        One record per iterate, in order: iteration 0 is a starting point
        (the initial estimate; a restart adds another, as Lemke's starts
        and the driver's fall-backs do), so ``len(trace)`` can exceed
        ``iterations + 1``; Lemke's method records two per pivot.
    method : str
        The method that produced this solution (for ``"auto"``, the one that
        succeeded: ``"factor"``, ``"lemke"``, ``"exhaustive"`` for a small
        problem solved by trying every branch choice, or ``"components"`` for
        a reducible one solved component by component).
    seconds : float
        Wall time of the solve, verification included.
    certificate : Certificate
        The residuals computed when the solution was built.
    problem : LCP or None
        The problem solved (a system's ``to_lcp()``): the certificate was
        computed from it, :meth:`residuals` recomputes it from it, and
        :meth:`~binlin.BinarySystem.interpret` checks by it that the solution
        belongs to the system. None only for a Solution built by hand.
    dependent : tuple of int
        Equality rows found to be combinations of the others and dropped
        (:mod:`binlin.engine.redundant`); empty unless the problem needed
        that. The solution then satisfies them too (the certificate covers
        every row), but is one of many in the free variables they leave
        undetermined, which are at 0.
    infeasibility : Infeasibility or None
        For an ``INFEASIBLE`` status proved so: a Farkas certificate that
        passed its check against the original data (:mod:`binlin.farkas`),
        which shows that the problem has no solution; None otherwise.
    exhausted : int
        For an ``INFEASIBLE`` status shown by enumeration: the number of
        branch choices of the (small) problem, every one of which was tried
        and found inconsistent (:mod:`binlin.engine.exhaustive`); 0
        otherwise.
    """

    z: np.ndarray
    w: np.ndarray
    active: np.ndarray
    state: np.ndarray
    success: bool
    status: Status
    iterations: int
    trace: tuple[IterationRecord, ...]
    method: str
    seconds: float
    certificate: Certificate
    problem: Any = field(repr=False, compare=False, default=None)
    dependent: tuple[int, ...] = ()
    infeasibility: Infeasibility | None = None
    exhausted: int = 0

    read_only = ("z", "w", "active", "state")

    @classmethod
    def certified(
        cls,
        problem: Any,
        status: Status,
        z: np.ndarray,
        state: np.ndarray,
        trace: Any,
        iterations: int,
        method: str,
        tol: float,
        t_start: float,
        *,
        w: np.ndarray | None = None,
        dependent: Any = (),
    ) -> Solution:
        """Build the frozen Solution of an iterate, certified from the original
        data. Every solver in binlin (and a domain's own inner loop) returns
        through here.

        Parameters
        ----------
        problem : LCP
            The original problem: the certificate is computed from its data.
        status : Status
            The solver's verdict; ``SOLVED`` is demoted to ``NOT_VERIFIED``
            when the certificate fails (to ``NUMERICAL_ERROR`` for a
            non-finite ``z``).
        z : ndarray, shape (n,)
            The iterate.
        state : ndarray of int8, shape (n,)
            Its branch choice (``ACTIVE``, ``LOWER``, ``UPPER``).
        trace : sequence of IterationRecord
            The iteration records, kept as a tuple.
        iterations : int
            Iterations done.
        method : str
            The method that produced ``z``.
        tol : float
            Tolerance of the certificate.
        t_start : float
            The ``time.perf_counter()`` at which the solve began.
        w : ndarray, shape (n,), optional
            Keyword-only: ``M z + q`` for this very ``z``, computed from the
            operator and ``q`` (a final re-solve's); computed when omitted.
        dependent : sequence of int
            Keyword-only: equality rows dropped as dependent (see
            :attr:`dependent`).

        Returns
        -------
        Solution
            ``success`` is True only for a ``SOLVED`` status with a passing
            certificate.

        Raises
        ------
        ProblemError
            If ``w`` is not a vector of length ``n``.
        """
        finite = bool(np.all(np.isfinite(z)))
        if not finite:
            w = np.full(problem.n, np.nan)
        elif w is None:
            w = problem.operator.matvec(z) + problem.q
        else:
            w = np.array(w, dtype=np.float64)
            if w.shape != (problem.n,):
                raise ProblemError(
                    f"w: expected a vector of length {problem.n}, got shape {w.shape}"
                )
        cert = certify(problem, z, w=w.copy(), tol=tol)
        if status is Status.SOLVED and not cert.ok:
            status = Status.NOT_VERIFIED
        if not finite:
            status = Status.NUMERICAL_ERROR
        active = state == 0
        w[active] = 0.0  # the branch law of active rows; the certificate holds the residual
        return cls(
            z=frozen(z),
            w=frozen(w),
            active=frozen(active),
            state=frozen(state),
            success=status is Status.SOLVED and cert.ok,
            status=status,
            iterations=iterations,
            trace=tuple(trace),
            method=method,
            seconds=time.perf_counter() - t_start,
            certificate=cert,
            problem=problem,
            dependent=tuple(int(i) for i in dependent),
        )

    @property
    def message(self) -> str:
        """Human-readable account of the outcome."""
        if self.infeasibility is not None:
            return (
                "no solution: a Farkas certificate proves it (solution.infeasibility, checked "
                "against the original data: multipliers y of the rows such that y'(M z + q) "
                "would be >= 0 at any solution z, yet is < 0 for every z within the bounds); "
                "check the data (signs of q, missing supports or sources)"
            )
        if self.exhausted:
            return (
                f"no solution: every one of the problem's {self.exhausted} branch choices was "
                "tried (each active block solved, or a feasibility LP where it is singular) and "
                "none is consistent to the tolerance; check the data (signs of q, missing "
                "supports or sources)"
            )
        base = self.status.message
        if self.status is Status.SINGULAR and self.method == "lemke":
            base = _LEMKE_SINGULAR
        problem = self.problem
        if self.status is Status.NOT_VERIFIED and problem is not None and problem.symmetric:
            bad = asymmetric_entry(problem.operator, self.active)
            if bad is not None:  # the cause, rather than the conditioning
                i, j = bad
                base = (
                    "the final iterate fails the certificate against the original data (see "
                    f"solution.residuals()): M is declared symmetric but M[{i}, {j}] differs from "
                    f"M[{j}, {i}], in the block of the final active rows, which binlin factorises "
                    "as a symmetric one (from one triangle), so the iterate solves another "
                    "problem; declare the operator's symmetric=False, or make M symmetric"
                )
        if self.dependent:
            rows = ", ".join(map(str, self.dependent[:10]))
            rows += ", ..." if len(self.dependent) > 10 else ""
            base += (
                f"; equality rows {rows} are combinations of the others and were dropped: the "
                "solution satisfies them, but is one of many in the free variables they leave "
                "undetermined (set to 0)"
            )
        if self.status in _NO_ANSWER and problem is not None and problem.bounded:
            base += (  # the advice above may suggest there is none to find
                "; this problem has a solution, not found (every row has finite bounds, and "
                "such a box LCP always has one)"
            )
        return base

    def residuals(self, tol: float | None = None) -> Certificate:
        """Recompute the certificate from the original problem data.

        Parameters
        ----------
        tol : float, optional
            Tolerance of the certificate; default the one this solution was
            certified with.

        Returns
        -------
        Certificate
        """
        return certify(self.problem, self.z, tol=self.certificate.tol if tol is None else tol)

    @property
    def energy_history(self) -> np.ndarray:
        """The stored energy (eq. 26) at each iteration, NaN where undefined."""
        return np.array([np.nan if r.energy is None else r.energy for r in self.trace])

    @property
    def verdict(self) -> str:
        """What the result is worth, in words: ``"verified"`` (the
        certificate holds), ``"proved: no solution"`` (a checked Farkas
        certificate or a complete enumeration) or ``"NOT verified"``."""
        if self.success:
            return "verified"
        if self.infeasibility is not None or self.exhausted:
            return "proved: no solution"
        return "NOT verified"

    def summary(self) -> str:
        """A short multi-line report: status, iterations, residuals."""
        return (
            f"status: {self.status.value} ({self.verdict})\n"
            f"method: {self.method}, iterations: {self.iterations}, seconds: {self.seconds:.4g}\n"
            f"active rows: {int(self.active.sum())} of {self.active.size}\n"
            f"residuals: {self.certificate}"
            + (f"\ndependent equality rows dropped: {list(self.dependent)}" * bool(self.dependent))
            + (f"\n{self.infeasibility}" if self.infeasibility is not None else "")
            + (
                f"\nbranch choices tried: all {self.exhausted}, none consistent"
                if self.exhausted
                else ""
            )
        )

    def __repr__(self) -> str:
        return (
            f"Solution(status={self.status.value}, success={self.success}, method={self.method!r}, "
            f"iterations={self.iterations}, n={self.z.size}, active={int(self.active.sum())})"
        )
