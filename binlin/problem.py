r"""The linear complementarity problem and its mixed and box-constrained forms.

An LCP asks for ``z`` and ``w`` with

.. math::

    w = M z + q, \qquad z_i \ge 0,\; w_i \ge 0,\; z_i w_i = 0 .

Each row ``i`` is a *zone* with two linear branches: either ``z_i`` is basic
and ``w_i = 0`` (the zone is *active*: in contact, a diode conducting, a wire
yielding) or ``z_i = 0`` and ``w_i`` is basic. Rows listed in ``free`` are
equality rows (``z_i`` free, ``w_i = 0``), which makes it a mixed LCP (MLCP).

Three-branch zones (box constraints) generalise both: with bounds
``lower_i <= z_i <= upper_i``,

* ``z_i = lower_i`` and ``w_i >= 0`` (at the lower bound),
* ``lower_i < z_i < upper_i`` and ``w_i = 0`` (active, interior),
* ``z_i = upper_i`` and ``w_i <= 0`` (at the upper bound).

The plain LCP is ``lower = 0, upper = +inf``; a free row is
``lower = -inf, upper = +inf``. The engine handles all three natively.

The paper's contact problem (Allwood, eq. 9/14) is the MLCP with
``z = (f, -D)``, ``M = [[W, 1], [1', 0]]``, ``q = (v, -F)`` and the last row
free.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .arrays import frozen, real_array, row_indices
from .errors import ProblemError
from .operators import AbstractOperator, as_operator

__all__ = ["LCP", "as_lcp"]


def _vector(x: Any, n: int, name: str) -> np.ndarray:
    arr = real_array(x, name, "a vector of floats", booleans=False)
    if arr.ndim == 2 and 1 in arr.shape:
        arr = arr.ravel()
    if arr.shape != (n,):
        raise ProblemError(
            f"{name}: expected a vector of length {n} (the size of M), got shape {arr.shape}"
        )
    return arr


def _checked_q(x: Any, n: int) -> np.ndarray:
    if x is None:  # read as numbers, None is a NaN of shape ()
        raise ProblemError(f"q: missing (None); give a vector of {n} floats (the size of M)")
    q = _vector(x, n, "q")
    bad = np.flatnonzero(~np.isfinite(q))
    if bad.size:
        raise ProblemError(
            f"q: contains NaN or infinite entries (or None in a list) at rows "
            f"{bad[:10].tolist()}; every entry must be finite"
        )
    return q


def _bound(x: Any, n: int, name: str) -> np.ndarray:
    """A bound vector; a scalar is the same bound for every zone."""
    arr = real_array(x, name, "a number or a vector of floats", booleans=False)
    return np.full(n, float(arr)) if arr.ndim == 0 else _vector(arr, n, name)


def _free_mask(free: Any, n: int) -> np.ndarray:
    mask = np.zeros(n, dtype=bool)
    if free is None:
        return mask
    arr = row_indices(free, n, "free")
    if np.unique(arr).size != arr.size:
        raise ProblemError("free: contains repeated row indices; list each equality row once")
    mask[arr] = True
    return mask


class ReadOnlyArrays:
    """Base of a frozen dataclass whose array attributes ``read_only`` are
    held by :func:`~binlin.arrays.frozen`: an unpickled copy holds them so
    again (pickle restores every array writable), and a certified answer
    read back from a file cannot be changed either."""

    read_only: ClassVar[tuple[str, ...]] = ()

    def __setstate__(self, state: dict[str, Any]) -> None:
        # copy.copy passes the original's own, already frozen, arrays: kept
        again = {
            k: frozen(state[k])
            for k in self.read_only
            if isinstance(state.get(k), np.ndarray) and state[k].flags.writeable
        }
        self.__dict__.update({**state, **again})


@dataclass(frozen=True, eq=False)
class LCP(ReadOnlyArrays):
    r"""A (mixed, box-constrained) linear complementarity problem.

    Parameters
    ----------
    M : array_like, scipy sparse matrix or AbstractOperator, shape (n, n)
        The matrix of ``w = M z + q``.
    q : array_like, shape (n,)
        The constant vector.
    free : sequence of int or bool mask, optional
        Equality rows: ``z_i`` free and ``w_i = 0`` (the MLCP form).
    lower, upper : float or array_like, shape (n,), optional
        Bounds for three-branch zones (a number: the same bound for every
        zone); default ``0`` and ``+inf`` (the plain LCP). Rows in ``free``
        get ``-inf`` and ``+inf`` whatever is given.
    symmetric : bool, optional
        Declare whether ``M`` is symmetric; detected when omitted. An
        operator ``M`` declares its own: only None or the same value is
        accepted with one.
    name : str, optional
        A label carried into reports.

    Attributes
    ----------
    M : object
        ``M`` as given (the solvers read :attr:`operator`).
    operator : AbstractOperator
        ``M`` checked and wrapped: products, entries and columns for the
        kernels without a dense copy.
    q : ndarray, shape (n,)
        The constant vector, a read-only float copy.
    free : ndarray of bool, shape (n,)
        The equality rows, read-only; also every row whose bounds are both
        infinite, however it was declared.
    lower, upper : ndarray, shape (n,)
        The bounds of each row, read-only (``-inf`` and ``+inf`` on equality
        rows).
    symmetric : bool
        Whether ``M`` is symmetric, as declared or detected (the factor
        kernel then uses Cholesky).
    name : str
        The label.
    n : int
        Rows: zones plus equality rows.
    complementarity : ndarray of bool
        The rows that are not equality rows.
    is_box : bool
        Whether any zone has bounds other than the plain ``[0, inf)``.
    bounded : bool
        Whether every row has finite bounds: such a problem always has a
        solution.

    Raises
    ------
    ProblemError
        For a non-square or non-finite ``M``, a ``q`` of the wrong length or
        with NaN, free indices out of range or repeated, bounds with
        ``lower >= upper``, booleans in ``q`` or the bounds (``lower=True``
        would be the bound 1), an empty problem, a ``symmetric`` that is not a
        bool or None or contradicts an operator ``M``'s own, or a ``name``
        that is not a string.

    Notes
    -----
    A dense ``M`` given as a float ndarray (or a float64 CSC matrix) is
    held by reference, not copied (an ``n x n`` copy would double the
    memory of a large problem). Do not change it after building the
    problem: its checks (finite entries, symmetry) and the values the
    operator keeps from it (its diagonal, scales, components, on which the
    certificate rests) would no longer hold. A change of the diagonal or of
    a fixed spread of entries is detected by the next solve or certificate
    (:meth:`~binlin.AbstractOperator.unchanged`), which raise
    :class:`~binlin.ProblemError`: build a new problem instead. ``q`` and
    the bounds are copied and read-only.

    Examples
    --------
    >>> import binlin
    >>> p = binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0])
    >>> p.n
    2
    """

    M: Any
    q: Any
    free: Any = None
    lower: Any = None
    upper: Any = None
    symmetric: bool | None = None
    name: str = ""
    operator: AbstractOperator = field(init=False, repr=False)

    read_only = ("q", "free", "lower", "upper")

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ProblemError(f"name: must be a str, got {type(self.name).__name__}")
        op = as_operator(self.M, symmetric=self.symmetric)
        n = op.n
        if n == 0:
            raise ProblemError("M: the problem is empty (0 x 0); give at least one zone")
        q = _checked_q(self.q, n)
        free = _free_mask(self.free, n)
        lower = np.zeros(n) if self.lower is None else _bound(self.lower, n, "lower")
        upper = np.full(n, np.inf) if self.upper is None else _bound(self.upper, n, "upper")
        if np.isnan(lower).any() or np.isnan(upper).any():
            raise ProblemError("lower/upper: bounds must not be NaN (use -inf/+inf for no bound)")
        lower[free] = -np.inf
        upper[free] = np.inf
        if np.any(lower == np.inf) or np.any(upper == -np.inf):
            raise ProblemError("lower/upper: lower must be < +inf and upper > -inf")
        bad = np.flatnonzero(lower >= upper)
        if bad.size:
            raise ProblemError(
                "lower/upper: need lower < upper in every zone; "
                f"violated at rows {bad[:10].tolist()}"
            )
        # rows with both bounds infinite are equality rows, however declared
        free = free | (np.isneginf(lower) & np.isposinf(upper))
        object.__setattr__(self, "operator", op)
        object.__setattr__(self, "q", frozen(q))
        object.__setattr__(self, "free", frozen(free))
        object.__setattr__(self, "lower", frozen(lower))
        object.__setattr__(self, "upper", frozen(upper))
        object.__setattr__(self, "symmetric", op.symmetric)

    @property
    def n(self) -> int:
        """Number of rows (zones plus equality rows)."""
        return self.operator.n

    @property
    def complementarity(self) -> np.ndarray:
        """Boolean mask of the rows that are not equality rows."""
        return ~self.free

    @property
    def is_box(self) -> bool:
        """True if any zone has bounds other than the plain ``[0, inf)``."""
        c = ~self.free
        return bool(np.any(self.lower[c] != 0.0) or np.any(np.isfinite(self.upper[c])))

    @property
    def bounded(self) -> bool:
        """True if every row has finite bounds (so no row is an equality
        row). Such a problem has a solution whatever ``M`` and ``q`` are: it
        is the variational inequality of ``M z + q`` on a box, a compact
        convex set, which always has one (Hartman and Stampacchia 1966), so
        a solve that finds none has failed, and no proof of infeasibility
        exists."""
        return bool(np.all(np.isfinite(self.lower)) and np.all(np.isfinite(self.upper)))

    def with_q(self, q: Any) -> LCP:
        """The same problem with a new right-hand side (for sweeps: the
        operator, equality rows and bounds are shared, not copied or checked
        again; only ``q`` is checked).

        Parameters
        ----------
        q : array_like, shape (n,)
            The new right-hand side, checked as :class:`LCP` checks ``q``.

        Returns
        -------
        LCP
            A new problem; this one is unchanged.

        Raises
        ------
        ProblemError
            If ``q`` is not a finite vector of length ``n``.
        """
        new = copy.copy(self)
        object.__setattr__(new, "q", frozen(_checked_q(q, self.n)))
        return new

    def __repr__(self) -> str:
        kind = "box LCP" if self.is_box else ("MLCP" if self.free.any() else "LCP")
        return (
            f"{kind}(n={self.n}, free={int(self.free.sum())}, "
            f"symmetric={self.symmetric}, name={self.name!r})"
        )


def as_lcp(problem: Any) -> LCP:
    """``problem`` as an :class:`LCP`: a :class:`~binlin.BinarySystem` by its
    ``to_lcp()``, an LCP as it is (what every solver entry point takes).

    Raises
    ------
    ProblemError
        For anything else, with what to pass for a matrix and a vector.
    """
    from .system import BinarySystem  # the systems build on this module

    if isinstance(problem, BinarySystem):
        problem = problem.to_lcp()
    if not isinstance(problem, LCP):
        raise ProblemError(
            f"problem: expected a binlin.LCP or BinarySystem, got {type(problem).__name__}"
            " (for a matrix M and a vector q: binlin.solve_lcp(M, q), or"
            " binlin.solve(binlin.LCP(M, q)))"
        )
    return problem
