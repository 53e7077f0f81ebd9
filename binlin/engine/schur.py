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
"""

from __future__ import annotations

import numpy as np

from .kernel import ACTIVE, AbstractKernel, nonbasic_values
from .linalg import factorize

__all__ = ["SchurKernel"]


class SchurKernel(AbstractKernel):
    """The paper's non-recursive method from full contact (eqs. 45-48)."""

    name = "schur"
    needs_dense = True

    def _start(self) -> None:
        p = self.problem
        full = factorize(p.operator.to_dense())
        self.Sinv = full.inverse()  # eq. 45: the stored full-contact inverse
        self.zhat = self.Sinv @ (-p.q)

    def _flip(self, idx: np.ndarray, old: np.ndarray) -> None:
        pass  # eq. 48 is evaluated afresh from the stored inverse

    def _evaluate(self) -> tuple[np.ndarray, np.ndarray]:
        p = self.problem
        ac = np.flatnonzero(self.state != ACTIVE)
        b = nonbasic_values(p, self.state)
        z = self.zhat.copy()
        w = np.zeros(p.n)
        if ac.size:
            w[ac] = _equilibrated_solve(
                self.Sinv[np.ix_(ac, ac)], b[ac] - self.zhat[ac], bool(p.symmetric)
            )
            z += self.Sinv @ w  # w is zero on alpha: S(:, alpha_c) w(alpha_c) without a copy
            z[ac] = b[ac]
        return z, w


def _power_of_two_below(x: np.ndarray) -> np.ndarray:
    """``2^-e`` with ``x 2^-e`` in ``[0.5, 1)`` (1 where ``x`` is 0): a
    scaling that rounds nothing."""
    _, e = np.frexp(x)
    return np.ldexp(1.0, -e)


def _equilibrated_solve(B: np.ndarray, rhs: np.ndarray, symmetric: bool) -> np.ndarray:
    """``B^-1 rhs`` from a factorisation of ``R B C``, the rows and columns
    of ``B`` scaled to unit largest entry (``R = C`` for a symmetric ``B``,
    so that a Cholesky factor still applies); its singularity test then
    judges the conditioning of ``B``, not its scaling."""
    if symmetric:
        _, e = np.frexp(np.abs(B).max(axis=1))
        r = c = np.ldexp(1.0, -(e // 2))  # |B_ij| r_i r_j <= 2 for every entry
    else:
        r = _power_of_two_below(np.abs(B).max(axis=1))
        c = _power_of_two_below(np.abs(B * r[:, None]).max(axis=0))
    return c * factorize(B * r[:, None] * c, symmetric=symmetric).solve(r * rhs)
