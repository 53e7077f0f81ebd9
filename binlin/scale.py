r"""The scale on which binlin judges residuals and signs.

A row's value ``w_i = sum_j M_ij z_j + q_i`` is computed from terms whose
size is

.. math::

    s_i = \sum_j |M_{ij}| |z_j| + |q_i| ,

and rounding alone perturbs ``w_i`` by a small multiple of ``eps s_i``. So a
row is judged on its own scale ``s_i`` (a componentwise, Oettli-Prager style
measure): ``w_i`` is negative beyond the tolerance only if
``w_i < -tol s_i``. Unlike a normwise scale ``||M|| ||z||``, this does not
loosen when rows of different units share a problem (the contact problem's
gap rows in metres beside its equilibrium row in newtons, section 8 of the
paper) or when a large constant is added to the influence matrix (the datum
of eq. 49), where ``||M||`` grows but the terms of each gap row cancel to
the same small gap.

A zone variable ``z_i`` is judged on its own scale too (:func:`zone_scales`):
``s_i / |M_ii|``, the size of ``z_i`` at which its own term would match its
row's terms (through its column where ``M_ii = 0``), at most the largest
zone its row reads (one unit per domain: forces, currents), and allowed the
rounding its row takes from the variables it reads (:func:`coupling`), each
known to ``eps`` of its own scale. Rounding is carried by the coefficients
that couple variables, so a decoupled part of a problem, or one coupled
faintly, however large, neither hides nor excuses the rest. On
``max |z|`` alone, a zone of terms 1 beside a decoupled zone of ``1e10``
passed at ``z_i = -2``, and a row of terms 1 beside a decoupled row of
``1e41`` passed at ``w_i = -0.5`` (false successes found by audits in the
fifteenth session).
"""

from __future__ import annotations

import numpy as np

from .operators import GATHER_PIECE, WHOLE_PRODUCT, weak_components

__all__ = [
    "component_scales",
    "basic_variables",
    "carried_rounding",
    "dependence_scales",
    "known_scales",
    "own_scales",
    "row_scales",
    "row_scale_bound",
    "violation_size",
    "zone_scale",
    "zone_scales",
]

_TINY = np.finfo(float).tiny
_EPS = np.finfo(float).eps


def _abs_product(op, rows: np.ndarray, cols: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``|M(rows, cols)| x``, gathered in pieces of ``GATHER_PIECE`` entries:
    bounded memory for lazy operators, and temporaries that the allocator
    recycles. Zeros when ``cols`` is empty."""
    out = np.zeros(rows.size)
    if cols.size == 0:
        return out
    step = max(1, GATHER_PIECE // cols.size)
    for i in range(0, rows.size, step):
        out[i : i + step] = np.abs(op.block(rows[i : i + step], cols)) @ x
    return out


def row_scales(
    problem, z: np.ndarray, rows: np.ndarray | None = None, rounding: float = _EPS
) -> np.ndarray:
    """``s_i = (|M| |z|)_i + |q_i|`` for ``rows`` (all rows when None),
    never below ``rounding`` times the largest of ``|q|`` and these scales.

    With ``rounding = 0`` (the certificate, :func:`binlin.solution.certify`,
    and the loop's exact judgements) only the smallest normal number floors
    them: a row is judged on its own terms, and the rounding it takes from
    what it depends on is added where it fails (:func:`coupled_rounding`),
    never a normwise floor (on ``eps`` of the largest, a row of terms 1
    beside a decoupled row of ``1e30`` was judged on ``2e14`` and its
    ``w = -1`` passed as zero; on ``eps**2``, beside ``1e41``)."""
    op, q = problem.operator, problem.q
    if rows is None:
        s = op.abs_matvec(z) + np.abs(q)
    elif op.sparse or op.n**2 <= WHOLE_PRODUCT:
        # one product: O(nnz) for a sparse M, where dense blocks cost rows x
        # support; for a small M, less than gathering its block
        rows = np.asarray(rows, dtype=np.int64)
        s = op.abs_matvec(z)[rows] + np.abs(q[rows])
    else:
        rows = np.asarray(rows, dtype=np.int64)
        support = np.flatnonzero(z)
        s = np.abs(q[rows]) + _abs_product(op, rows, support, np.abs(z[support]))
    if rounding == 0.0:
        return np.maximum(s, _TINY)
    # a row whose terms are all below rounding of the problem's largest
    # terms (values of 1e-60 that are zero in all but name) is judged on that
    # rounding level instead of its own noise
    floor = rounding * max(float(np.abs(q).max(initial=0.0)), float(s.max(initial=0.0)))
    return np.maximum(s, max(floor, _TINY))


def row_scale_bound(problem, z: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """An upper bound of :func:`row_scales` on ``rows`` that reads only the
    column maxima of the support ``S`` of ``z``
    (:meth:`~binlin.AbstractOperator.column_abs_max`, kept by the operator):
    ``s_i <= |q_i| + B`` with ``B = sum_{j in S} max_k |M_kj| |z_j|``, and
    the floor of :func:`row_scales` is at most ``eps (max|q| + B)``. A test
    ``|w_i| > tol * bound_i`` therefore marks only rows that the exact
    scales would mark too."""
    op, q = problem.operator, problem.q
    S = np.flatnonzero(z)
    B = float(op.column_abs_max(S) @ np.abs(z[S])) if S.size else 0.0
    floor = max(_EPS * (float(np.abs(q).max(initial=0.0)) + B), _TINY)
    return np.maximum(np.abs(q[rows]) + B, floor)


def zone_scale(problem, z: np.ndarray) -> float:
    """``max |z_i|`` over the complementarity rows (all rows if there are
    none), never below ``eps`` times the largest ``|z_i|`` of all rows."""
    c = ~problem.free
    zc = z[c] if c.any() else z
    # zone variables that are all below rounding of the solution (a circuit in
    # which no diode conducts: currents of 1e-31 that are zero in all but name)
    # are judged on that rounding level instead of their own noise
    floor = _EPS * float(np.abs(z).max(initial=0.0))
    return max(float(np.abs(zc).max(initial=0.0)), floor, _TINY)


#: rounding units within which a variable is known to its own scale: the
#: slack of a zone whose scale comes from rounding (:func:`zone_scales`)
ZERO_IN_NAME = 1000


def zone_scales(
    problem,
    rows: np.ndarray,
    own: np.ndarray,
    cap: np.ndarray,
    rescue: np.ndarray,
    tol: float,
) -> np.ndarray:
    r"""The scales ``\sigma_i`` of the zone variables ``rows`` (zones, not
    equality rows): ``z_i`` is beyond its bound when it is so by more than
    ``tol sigma_i``. From the zone's own scale ``o_i`` (:func:`own_scales`),
    the largest zone ``c_i`` of what it depends on
    (:func:`dependence_scales`), and the rounding ``r_i`` its row takes
    from the variables it reads (:func:`carried_rounding`; for a test that
    must be at least as strict, ``c_i = |z_i|`` and ``r_i = eps |M_ii| o_i``):

    .. math::

        \sigma_i = \max\Bigl(\min(c_i, o_i),\;
            \max\bigl(\sqrt{tol}, \tfrac{K \epsilon}{tol}\bigr)\, o_i,\;
            \frac{K\, r_i}{tol\, |M_{ii}|}\Bigr),

    the last term 0 where ``M_ii = 0``; never below the smallest normal
    number (``K =`` :data:`ZERO_IN_NAME`).

    * A zone is judged on its own scale, but not on more than the largest
      zone it depends on (one unit per domain: forces, currents): a far
      zone of a contact problem, whose gap alone gives it a scale of
      ``1e6`` N, is still judged on the contact's pressures. Since
      ``o_i >= |z_i|``, it is never judged on less than its own size
      within that cap.
    * A value within ``max(tol^{3/2}, K eps)`` of its own scale is zero in
      all but name (a circuit in which no diode conducts, a QP solver's
      ``z = 1e-25``: the cap is then noise too).
    * A zone's value carries the rounding of its row, ``r_i / |M_ii|``,
      ``K`` times over: so a small zone read beside large ones is allowed
      their rounding, and no more (a coupling of ``1e-14`` to a zone of
      ``1e14`` carries ``1``, not ``1e14``)."""
    d = np.abs(problem.operator.diagonal()[rows])
    floor = max(np.sqrt(tol), ZERO_IN_NAME * _EPS / tol) * own
    carried = np.divide(ZERO_IN_NAME * rescue, tol * d, out=np.zeros(rows.size), where=d > 0)
    sigma = np.maximum(np.minimum(cap, own), np.maximum(floor, carried))
    return np.maximum(sigma, _TINY)


def _through_columns(op, cols: np.ndarray, row_scale) -> np.ndarray:
    """For each column ``j`` of ``cols``, the largest ``t_k / |M_kj|`` over
    the rows ``k`` it enters, with ``t = row_scale(rows)`` asked once for
    the rows these columns enter (0 for an empty column): a sparse ``M``'s
    columns read at once, a dense one's in pieces."""
    out = np.zeros(cols.size)
    if cols.size == 0:
        return out
    if op.sparse:
        C = abs(op.sparse_block(np.arange(op.n), cols)).tocsc()
        C.eliminate_zeros()
        t = np.zeros(op.n)
        enter = np.unique(C.indices)
        t[enter] = row_scale(enter)
        full = np.flatnonzero(np.diff(C.indptr))
        if full.size:
            out[full] = np.maximum.reduceat(t[C.indices] / C.data, C.indptr[full])
        return out
    step = max(1, GATHER_PIECE // op.n)
    for i in range(0, cols.size, step):
        col = np.abs(op.columns(cols[i : i + step]))
        enter = np.flatnonzero(col.any(axis=1))
        ratio = np.zeros((enter.size, col.shape[1]))
        np.divide(row_scale(enter)[:, None], col[enter], out=ratio, where=col[enter] > 0)
        out[i : i + step] = ratio.max(axis=0, initial=0.0)
    return out


def own_scales(
    problem, z: np.ndarray, rows: np.ndarray, s_rows: np.ndarray, row_scale=None
) -> np.ndarray:
    """The own scale of the variable of each of ``rows``: ``s_i / |M_ii|``,
    the size of ``z_i`` at which its term would match its row's terms
    (``s_rows``, from :func:`row_scales`). Where ``M_ii = 0`` (an ideal
    diode's current, a multiplier, the approach of the contact form) it has
    no term in its own row: with ``row_scale`` (a function giving the row
    scales of given rows) it is the largest ``s_k / |M_ki|`` over the rows
    ``k`` its column enters (the largest: a node that only diodes meet
    balances their currents against each other, and the row that sets
    their size is another, a resistor's), else ``|z_i|`` (less: a first
    test that must be at least as strict). Each is at least ``|z_i|``,
    since ``s_k >= |M_ki z_i|``."""
    d = np.abs(problem.operator.diagonal()[rows])
    own = np.divide(s_rows, d, out=np.abs(z[rows]), where=d > 0)
    if row_scale is not None:
        zero = np.flatnonzero(d == 0)
        own[zero] = np.maximum(own[zero], _through_columns(problem.operator, rows[zero], row_scale))
    return own


#: rounds in which the variables' scales are carried through the rows that
#: determine them (:func:`known_scales`)
KNOWN_ROUNDS = 8


def known_scales(problem, z: np.ndarray, own: np.ndarray) -> np.ndarray:
    r"""The scale to which each of the basic variables ``S`` of ``z``
    (:func:`basic_variables`) is known: its own scale ``o_j`` (``own``, an
    ``n``-vector holding :func:`own_scales` on ``S``), and at least the
    terms of the row that
    determines it, taken at the scales to which the variables it reads are
    known,

    .. math::

        k_j = \max\Bigl(o_j,\; \frac{(|M(j, S)|\, k_S)_j + |q_j|}{|M_{jj}|}\Bigr)

    (through its column where ``M_jj = 0``, as :func:`own_scales`: the
    largest such ratio over the rows its column enters), never above
    ``max |z|``; from ``k = o``, in up to :data:`KNOWN_ROUNDS` rounds of
    one product ``|M| k`` each, until no scale more than doubles. So a
    variable that is noise beside the terms of its rows, whose rows read
    other noise, and so on down to a node of volts (a converter's currents
    of ``1e-50``), is known to ``eps`` of those volts; a variable that its
    rows hold to its own size keeps that size (an ``n``-vector, zero off
    ``S``). A basic variable that is exactly zero (a node at the potential
    of ground) carries rounding too, and passes it on."""
    S = np.flatnonzero(basic_variables(problem, z))
    known = np.zeros(problem.n)
    if S.size == 0:
        return known
    op, aq = problem.operator, np.abs(problem.q)
    top = float(np.abs(z).max())
    d = np.abs(op.diagonal()[S])
    own_row = d > 0
    known[S] = np.minimum(own[S], top)
    for _ in range(KNOWN_ROUNDS):
        t = op.abs_matvec(known) + aq
        new = known[S].copy()
        new[own_row] = np.maximum(new[own_row], t[S[own_row]] / d[own_row])
        new[~own_row] = np.maximum(new[~own_row], _through_columns(op, S[~own_row], t.__getitem__))
        new = np.minimum(new, top)
        grew = bool(np.any(new > 2.0 * known[S]))
        known[S] = new
        if not grew:
            break
    return known


def carried_rounding(
    problem, z: np.ndarray, rows: np.ndarray, own: np.ndarray, zmax: np.ndarray
) -> np.ndarray:
    r"""For each of ``rows``, the rounding it takes from the basic variables
    ``S`` of ``z`` (:func:`basic_variables`) it reads when each is known to ``eps`` of
    its scale (``own``, an ``n``-vector holding :func:`known_scales` or
    :func:`own_scales` on ``S``), never of more than the largest ``|z_j|``
    of what the row depends on (``zmax``, from :func:`dependence_scales`):

    .. math::

        r_i = \epsilon \sum_{j \in S} |M_{ij}| \min(o_j, z_{\max,i}),

    weighted by the coefficients (a zone that reads a zone of ``1e14``
    through ``1e-14`` takes ``eps``, not ``1e14 eps``). What a row's
    residual, and a zone's value, may carry (:func:`zone_scales`): a row
    whose own terms are far below it (node voltages of ``1e-31``, zero in
    all but name, beside a node of volts) is judged on it; a row that does
    not depend on the large variables keeps its own terms (a subsystem of
    terms 1 beside a decoupled one of ``1e30``). Each variable enters with
    its own scale, not with the largest of the row's dependence: a
    variable that a row fixes alone (``2.4e12 z_3 + 265 = 0``) and whose
    own row reads ``z_0 = 4.8e11`` through ``7.5e-4 / 1.8e9`` is known to
    ``eps`` of ``0.2``, not of ``4.8e11`` (which excused a residual of
    ``1e-4`` of that row's terms); and a free variable whose own scale
    comes from a row that reads it through ``1e-11`` (``o_j = 2e12``
    beside a solution of ``1e-2``) carries no more than the solution's
    rounding (it excused a zone at ``-0.46`` of its own scale)."""
    S = np.flatnonzero(basic_variables(problem, z))
    out = np.zeros(rows.size)
    if S.size == 0:
        return out
    oS, op = own[S], problem.operator
    if op.sparse:  # O(nnz) at once, where dense pieces of rows x S cost far more
        A = abs(op.sparse_block(rows, S)).tocoo()
        np.add.at(out, A.row, A.data * np.minimum(oS[A.col], zmax[A.row]))
        return _EPS * out
    step = max(1, GATHER_PIECE // S.size)
    for i in range(0, rows.size, step):
        r = rows[i : i + step]
        known = np.minimum(oS[None, :], zmax[i : i + step, None])
        out[i : i + step] = (np.abs(op.block(r, S)) * known).sum(axis=1)
    return _EPS * out


def component_scales(problem, z: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each of ``rows``, over its connected component of the graph of
    ``M`` (:meth:`~binlin.AbstractOperator.components`, kept by the
    operator): the cap of :func:`zone_scales` (the largest ``|z_j|`` of its
    zones, at least ``eps`` times the largest of its rows) and the largest
    ``|z_j|`` of all its rows. The loop's cheap cap, at least that of
    :func:`dependence_scales`."""
    op, az = problem.operator, np.abs(z)
    if op.components(rows).size and op.connected():
        zmax = float(az.max())  # one component: the global maxima
        cap = max(float(az[~problem.free].max(initial=0.0)), _EPS * zmax)
        return np.full(rows.size, cap), np.full(rows.size, zmax)
    zmax, zones = op.component_max(np.stack([az, np.where(problem.free, 0.0, az)]), rows)
    return np.maximum(zones, _EPS * zmax), zmax


def basic_variables(problem, z: np.ndarray) -> np.ndarray:
    """The variables that carry rounding (a mask): equality rows, and zones
    not exactly at a bound (a zone at its bound is exact). A basic
    variable may be exactly zero (a node at the potential of ground)."""
    return problem.free | ((z != problem.lower) & (z != problem.upper))


def dependence_scales(problem, z: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`component_scales` over what each of ``rows`` depends on in
    ``z``: the basic variables (equality rows, and zones not exactly at a
    bound: a zone at its bound is exact and carries no rounding) that it
    reads (``M_ij != 0``), and, through the rows that determine them (a
    basic variable its own row), every basic variable those read in turn;
    the row's own variable included. Tighter than the component of the
    graph of ``M``: a row that reads a large part of a problem only
    through a zone at zero (``M = [[A, 0, 0], [0, B, c], [0, c', 1]]``, the
    last zone at 0) or only in one direction (a triangular ``M``) keeps
    its own scale. Read only for rows that fail the first, tightest
    judgement of the certificate: breadth-first search through the basic
    set, reading rows of ``M`` towards the basic variables not reached."""
    op, n = problem.operator, problem.n
    basic = basic_variables(problem, z)
    az = np.abs(z)
    zones = np.where(problem.free, 0.0, az)
    cap, zmax = np.empty(rows.size), np.empty(rows.size)
    # a long chain read row by row from every failing row would cost n^3:
    # past a few passes over M(:, basic), the rest are judged on the weak
    # components of the basic variables (looser: rounding let both ways)
    B = np.flatnonzero(basic)
    budget, spent, k = 8 * n * max(B.size, 1), 0, 0
    # a sparse M is read at once (O(nnz)), where row-by-row gathers cost a call each
    while k < rows.size and not op.sparse and spent <= budget:
        seen, read = _reached(op, basic, int(rows[k]))
        spent += read
        zmax[k] = float(az[seen].max())
        cap[k] = max(float(zones[seen].max()), _EPS * zmax[k])
        k += 1
    if k < rows.size:
        cap[k:], zmax[k:] = _component_scales_read(op, basic, rows[k:], az, zones)
    return cap, zmax


def _component_scales_read(
    op, basic: np.ndarray, rows: np.ndarray, az: np.ndarray, zones: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`dependence_scales` on the weak components of the basic
    variables (:func:`~binlin.operators.weak_components`): for each of
    ``rows``, the largest ``|z_j|`` (``az``) and the largest zone
    (``zones``) over the row itself and the components of the basic
    variables it reads, for all the rows at once (their blocks of
    ``M(rows, basic)`` in pieces)."""
    B = np.flatnonzero(basic)
    zmax, zone = az[rows].copy(), zones[rows].copy()
    if B.size:
        L = weak_components(op, basic)[B]
        top, top_zone = np.zeros(int(L.max()) + 1), np.zeros(int(L.max()) + 1)
        np.maximum.at(top, L, az[B])
        np.maximum.at(top_zone, L, zones[B])
        # a sparse M's rows at once, a dense one's in pieces
        step = rows.size if op.sparse else max(1, GATHER_PIECE // B.size)
        for i in range(0, rows.size, step):
            r = rows[i : i + step]
            block = op.sparse_block(r, B) if op.sparse else op.block(r, B)
            read, var = block.nonzero()  # the basic variables each row reads
            np.maximum.at(zmax[i : i + step], read, top[L[var]])
            np.maximum.at(zone[i : i + step], read, top_zone[L[var]])
    return np.maximum(zone, _EPS * zmax), zmax


def _reached(op, basic: np.ndarray, row: int) -> tuple[np.ndarray, int]:
    """The rows ``row`` reaches through the basic variables (a mask, with
    ``row``), by breadth-first search reading the frontier's rows towards
    the basic variables not reached; and the entries read."""
    seen = np.zeros(op.n, dtype=bool)
    seen[row] = True
    frontier, read = np.array([row]), 0
    while frontier.size:
        rest = np.flatnonzero(basic & ~seen)
        if rest.size == 0:
            break
        near = np.zeros(rest.size, dtype=bool)
        step = max(1, GATHER_PIECE // rest.size)
        for i in range(0, frontier.size, step):
            # the basic variables these rows read (directed: a row is not
            # affected by the variables that only read it)
            near |= (op.block(frontier[i : i + step], rest) != 0).any(axis=0)
        read += frontier.size * rest.size
        frontier = rest[near]
        seen[frontier] = True
    return seen, read


def violation_size(
    problem, idx: np.ndarray, z: np.ndarray, w: np.ndarray, diagonal: np.ndarray
) -> np.ndarray:
    """How wrong each zone ``idx`` is, comparably across zones: the distance
    of ``z_i`` beyond its bound times ``sqrt(M_ii)`` for an active zone,
    ``|w_i| / sqrt(M_ii)`` for a zone at a bound; infinite where
    ``M_ii <= 0``. Both are the square root of twice the energy that
    reversing the zone alone would release, and neither changes under a
    symmetric diagonal scaling ``D M D``. ``diagonal`` is ``diag(M)``."""
    d = diagonal[idx]
    root = np.sqrt(np.where(d > 0, d, np.nan))
    beyond = np.maximum(problem.lower[idx] - z[idx], z[idx] - problem.upper[idx])
    with np.errstate(invalid="ignore", divide="ignore"):
        v = np.where(beyond > 0, beyond * root, np.abs(w[idx]) / root)
    return np.where(np.isnan(v), np.inf, v)
