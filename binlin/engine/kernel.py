"""The kernel contract: given a branch for every zone, the forces and gaps.

The driver (``driver.py``) asks a *policy* which zones to reverse and a
*kernel* for the resulting iterate. A kernel is told the initial branch
choice once (:meth:`AbstractKernel.start`), then only the zones that change
(:meth:`AbstractKernel.flip`), so a kernel that updates its factorisation can
do work in proportion to the change, as the paper's storage matrix does.

Branch states, per row (the same encoding as ``Solution.state``):

* ``ACTIVE = 0``: ``z_i`` basic, ``w_i = 0`` (free rows are always active);
* ``LOWER = -1``: ``z_i = lower_i``, ``w_i`` basic (the plain LCP's ``z_i = 0``);
* ``UPPER = +1``: ``z_i = upper_i``, ``w_i`` basic (three-branch zones).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from ..errors import NumericalError, ParameterError
from ..problem import LCP

__all__ = [
    "AbstractKernel",
    "SingularBlock",
    "ACTIVE",
    "LOWER",
    "UPPER",
    "DENSE_KERNEL_MAX_N",
    "nonbasic_values",
    "wrong_sign",
]

ACTIVE, LOWER, UPPER = 0, -1, 1
#: the paper's kernels (``needs_dense``) keep ``n x n`` arrays: above this
#: size (2 GB each) they are refused rather than failing in numpy's
#: allocator, as Lemke's method is (``driver.LEMKE_MAX_N``)
DENSE_KERNEL_MAX_N = 16_000


class SingularBlock(NumericalError):
    """The active block of ``M`` is singular (or numerically so): the active
    set cannot be solved. Raised by kernels, handled by the driver.

    ``position``, when a factorisation can tell, is the place in the block
    of a column that the others before it make exactly dependent (LU's zero
    pivot, a zero row or column); the factor that knows the block's rows
    sets ``zone``, that row of ``M``, so that the driver can leave that
    zone out of a block step instead of retreating to single pivots.
    ``overflow`` marks a block that was factorised but whose solution is
    not finite: the answer lies beyond floating point (``M = 1e-300``,
    ``q = -1e300``), which the driver reports as such."""

    def __init__(
        self,
        message: str = "",
        *,
        position: int | None = None,
        zone: int | None = None,
        overflow: bool = False,
    ) -> None:
        super().__init__(message)
        self.position = position
        self.zone = zone
        self.overflow = overflow

    def located(self, rows: np.ndarray) -> SingularBlock:
        """``self`` with ``zone`` set from the block's ``rows`` (where the
        position is known and the zone not yet)."""
        if self.zone is None and self.position is not None and 0 <= self.position < rows.size:
            self.zone = int(rows[self.position])
        return self


def nonbasic_values(problem: LCP, state: np.ndarray) -> np.ndarray:
    """``z`` on the non-active rows: the bound each sits at (0 elsewhere)."""
    b = np.zeros(problem.n)
    lo, up = state == LOWER, state == UPPER
    b[lo] = problem.lower[lo]
    b[up] = problem.upper[up]
    return b


def wrong_sign(state: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Rows at a bound whose ``w`` has the wrong sign for it.

    Parameters
    ----------
    state : ndarray of int8
        Branch of every row (``ACTIVE``, ``LOWER``, ``UPPER``).
    w : ndarray
        ``w = M z + q`` on the same rows.

    Returns
    -------
    ndarray of bool
        ``w < 0`` at a lower bound, ``w > 0`` at an upper one; False on the
        active rows.
    """
    return ((state == LOWER) & (w < 0)) | ((state == UPPER) & (w > 0))


class AbstractKernel(ABC):
    """Computes the iterate ``(z, w)`` for the current branch choice.

    Subclasses implement :meth:`_start`, :meth:`_flip` and :meth:`_evaluate`;
    the public methods keep ``self.state`` (int8 per row) up to date. A
    kernel is built once per solve and then told only the zones that
    change, so that one which updates its factorisation does work in
    proportion to the change.

    Parameters
    ----------
    problem : LCP
        The problem; kept, not copied.

    Attributes
    ----------
    problem : LCP
        The problem.
    state : ndarray of int8, shape (n,)
        The branch of every row (``ACTIVE``, ``LOWER``, ``UPPER``); all
        ``ACTIVE`` until :meth:`start`.
    active, inactive : ndarray of int
        The rows in the active branch, and the others.
    """

    #: the method name under which the driver registers the kernel
    name: ClassVar[str]
    #: whether the kernel needs the full dense ``M`` (lazy operators are
    #: materialised for it)
    needs_dense: ClassVar[bool] = False
    #: set when an active block of a symmetric ``M`` turned out not positive
    #: definite, which proves ``M`` is not P (kernels that cannot tell leave
    #: it False)
    indefinite_seen: bool = False

    def __init__(self, problem: LCP) -> None:
        if self.needs_dense and problem.n > DENSE_KERNEL_MAX_N:
            raise ParameterError(
                f"method: {self.name!r} keeps dense {problem.n} x {problem.n} arrays "
                f"({8e-9 * problem.n**2:.1f} GB each): the paper's reference methods are for "
                "modest n; use 'auto' or 'factor', which touch only the columns of the "
                "active zones"
            )
        self.problem = problem
        self.state = np.zeros(problem.n, dtype=np.int8)

    def start(self, state: np.ndarray) -> None:
        """Set the initial branch of every row."""
        self.state = np.array(state, dtype=np.int8)
        self._start()

    def flip(self, idx: np.ndarray, new_state: np.ndarray) -> None:
        """Move rows ``idx`` to ``new_state`` (each change is between the
        active branch and a bound)."""
        old = self.state[idx].copy()
        self.state[idx] = new_state
        self._flip(np.asarray(idx, dtype=np.int64), old)

    def evaluate(self) -> tuple[np.ndarray, np.ndarray]:
        """The iterate: ``z`` (bounds on non-active rows) and ``w = M z + q``
        (zero on active rows)."""
        z, w = self._evaluate()
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(w))):
            raise SingularBlock(
                "non-finite iterate: the active block is singular or badly scaled", overflow=True
            )
        return z, w

    def removal_chain(
        self, leave: np.ndarray, new_state: np.ndarray, z: np.ndarray, tz: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The zones to reverse when ``leave`` (active zones) go to their
        bounds ``new_state``, extended by the active zones that this would
        push beyond a bound (by more than ``tz``), found without a new
        iterate. The default finds none: only kernels that can solve with
        the active block cheaply override it."""
        return leave, new_state

    @property
    def active(self) -> np.ndarray:
        return np.flatnonzero(self.state == ACTIVE)

    @property
    def inactive(self) -> np.ndarray:
        return np.flatnonzero(self.state != ACTIVE)

    @abstractmethod
    def _start(self) -> None: ...

    @abstractmethod
    def _flip(self, idx: np.ndarray, old: np.ndarray) -> None: ...

    @abstractmethod
    def _evaluate(self) -> tuple[np.ndarray, np.ndarray]: ...
