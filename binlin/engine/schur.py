"""Section 6 of the paper: full-contact solution, then the Schur complement.

The full-contact solution ``zhat = M^{-1} R`` (all rows active, ``R = -q``)
and the stored inverse ``S = M^{-1}`` (eq. 45) are computed once. For the
non-active rows ``alpha_c``, eq. 48 gives

    w(alpha_c) = S(alpha_c, alpha_c)^-1 (b(alpha_c) - zhat(alpha_c)),
    z(alpha)   = zhat(alpha) + S(alpha, alpha_c) w(alpha_c),

(the paper writes it for ``b = 0``, where the first line is
``-S(alpha_c, alpha_c)^-1 Vhat(alpha_c)``). Each iteration factorises a
block the size of the non-contact region, so it is fastest near full
contact and slowest for a narrow band, as Table 2 shows. ``M`` itself must
be non-singular.

The blocks ``S(alpha_c, alpha_c)`` are factorised equilibrated, their rows
and columns scaled by powers of two (exact) to unit largest entry: the
inverse of a well-posed ``M`` can be badly scaled although its blocks are
not ill-conditioned (a lower-triangular P-matrix of 300 rows, diagonal in
``[1, 2]``: entries of ``M^-1`` up to ``1e8``, blocks of condition ``1e14``
unscaled and ``1e3`` scaled, which the singularity test of the unscaled
block refused). The final re-solve and the certificate, from the original
``M``, are as for every kernel.

The test vector's ``w`` is ``M z + q`` from the original data for the ``z``
of eq. 48, as in ``resolve``, not eq. 48's ``w(alpha_c)`` itself: that one
carries rounding on the scale of ``zhat`` and of ``S(alpha_c, alpha_c)^-1``,
not of the row's own terms, and a tie (an exact ``w_i = 0``: ``M = [[9, 2],
[2, 2]]``, ``q = (0, 2)`` at ``z = 0``, where eq. 48 gives ``w_0 = -6e-16``)
then read as a wrong sign on the row's scale and reversed the zone forever.
Likewise an active zone whose ``z`` of eq. 48 lies within that formula's
rounding of a bound, or of zero inside its box, is put there. The stored
inverse is known to rounding on the scale of each row's largest entry (an
entry that is exactly 0 holds ``1e-16`` of it), so row ``i`` of
``zhat + S w`` is known to about ``eps max_j |S_ij| (|q|_1 + |w|_1)``
(``ZERO_IN_NAME`` units of it): the cancellation leaves ``2e-32`` on a
degenerate zone whose exact value is 0, or ``2e-16`` on a box zone whose
exact value 0 is its bound or inside its box, and its rows, read on their
own terms, showed other zones a wrong sign of that size, reversed forever
(0 of 3000 small block-triangular box problems with ties fail where
``resolve`` succeeds, against 2 before and 26 before any snapping).
"""

from __future__ import annotations

import numpy as np

from ..scale import ZERO_IN_NAME
from .kernel import ACTIVE, AbstractKernel, nonbasic_values
from .linalg import factorize, max_scaling

__all__ = ["SchurKernel"]

_EPS = np.finfo(float).eps


class SchurKernel(AbstractKernel):
    """The paper's non-recursive method from full contact (eqs. 45-48)."""

    name = "schur"
    needs_dense = True

    def _start(self) -> None:
        p = self.problem
        full = factorize(p.operator.to_dense())
        self.Sinv = full.inverse()  # eq. 45: the stored full-contact inverse
        self.zhat = self.Sinv @ (-p.q)
        # the scales of eq. 48's rounding (module docstring)
        self.Sinv_rows = np.abs(self.Sinv).max(axis=1)
        self.q_sum = float(np.abs(p.q).sum())

    def _flip(self, idx: np.ndarray, old: np.ndarray) -> None:
        pass  # eq. 48 is evaluated afresh from the stored inverse

    def _evaluate(self) -> tuple[np.ndarray, np.ndarray]:
        p = self.problem
        ac = np.flatnonzero(self.state != ACTIVE)
        b = nonbasic_values(p, self.state)
        z = self.zhat.copy()
        w_sum = 0.0
        if ac.size:
            w48 = np.zeros(p.n)
            w48[ac] = _equilibrated_solve(
                self.Sinv[np.ix_(ac, ac)], b[ac] - self.zhat[ac], bool(p.symmetric)
            )
            z += self.Sinv @ w48  # zero on alpha: S(:, alpha_c) w(alpha_c) without a copy
            z[ac] = b[ac]
            w_sum = float(np.abs(w48).sum())
        # an active zone within the rounding of eq. 48 of a bound, or of zero
        # inside its box, is at it, to this formula's precision: an exact 0
        # left at 3e-16 showed a neighbouring row with q_i = 0 a wrong sign
        # of that size, reversed forever
        A = np.flatnonzero((self.state == ACTIVE) & ~p.free)
        noise = ZERO_IN_NAME * _EPS * self.Sinv_rows[A] * (self.q_sum + w_sum)
        zero = np.where((p.lower[A] <= 0.0) & (p.upper[A] >= 0.0), 0.0, p.lower[A])
        for target in (p.lower[A], p.upper[A], zero):
            at = np.abs(z[A] - target) <= noise
            z[A[at]] = target[at]
        w = p.operator.matvec(z) + p.q
        w[self.state == ACTIVE] = 0.0
        return z, w


def _equilibrated_solve(B: np.ndarray, rhs: np.ndarray, symmetric: bool) -> np.ndarray:
    """``B^-1 rhs`` from a factorisation of ``R B C``, the rows and columns
    of ``B`` scaled to unit largest entry (``R = C`` for a symmetric ``B``,
    so that a Cholesky factor still applies); its singularity test then
    judges the conditioning of ``B``, not its scaling."""
    r, c = max_scaling(np.abs(B), symmetric)
    return c * factorize(B * r[:, None] * c, symmetric=symmetric).solve(r * rhs)
