"""Section 4.2 of the paper: the storage matrix, updated in place.

The storage matrix ``S`` starts as ``M`` (no zone in contact, eq. 14) and
after each pivot holds the sign-adjusted principal pivot transform of ``M``
on the active index vector ``alpha`` (eq. 16). Reversing the mis-specified
zones ``beta`` is one partial Gauss-Jordan step, eq. 23:

1. ``S(b, b)   <- S(b, b)^-1``
2. ``S(bc, b)  <- -S(bc, b) S(b, b)``          (new ``S(b, b)``)
3. ``S(bc, bc) <- S(bc, bc) + S(bc, b) S(b, bc)`` (new ``S(bc, b)``)
4. ``S(b, bc)  <- S(b, b) S(b, bc)``            (new ``S(b, b)``)

and ``alpha <- (alpha - beta) + (beta - alpha)`` (eq. 24): the same update
adds or removes contact. The test vectors are read off ``S`` by eq. 25,

    z(alpha)   = S(alpha, alpha) R(alpha) - S(alpha, alpha_c) b(alpha_c),
    w(alpha_c) = -S(alpha_c, alpha) R(alpha) + S(alpha_c, alpha_c) b(alpha_c) - R(alpha_c),

with ``R = -q`` (the right side of eq. 14) and ``b`` the bounds of the
non-active rows (zero for the plain LCP, as in the paper). Row and column
selection uses index vectors only; there is no permutation matrix.

The update costs one ``|beta| x |beta|`` inversion and a rank-``|beta|``
update of ``S`` (one BLAS-3 call), in proportion to the zones that changed.
This kernel is kept faithful to the paper as the reference for the method;
rounding accumulates over many updates, which the driver's final re-solve
from the original data removes.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import blas

from .kernel import ACTIVE, AbstractKernel, nonbasic_values
from .linalg import factorize
from .threads import parallel

__all__ = ["StorageKernel"]


class StorageKernel(AbstractKernel):
    """The paper's recursive storage-matrix method (eqs. 16-25)."""

    name = "storage"
    needs_dense = True

    def _start(self) -> None:
        self.S = np.asfortranarray(self.problem.operator.to_dense())
        self.alpha = np.zeros(self.problem.n, dtype=bool)  # eq. 24's alpha as a mask
        self.pivots = 0
        self._pivot(np.flatnonzero(self.state == ACTIVE))

    def _flip(self, idx: np.ndarray, old: np.ndarray) -> None:
        changed = (old == ACTIVE) != (self.state[idx] == ACTIVE)
        self._pivot(idx[changed])

    def _pivot(self, beta: np.ndarray) -> None:
        """Eq. 23 on the index vector ``beta``, then eq. 24."""
        if beta.size == 0:
            return
        S = self.S
        n = S.shape[0]
        Sbb_inv = factorize(S[np.ix_(beta, beta)]).inverse()  # step 1
        if 3 * beta.size < n:
            # a few zones: step 3 as one in-place rank-|beta| update of all of
            # S (one BLAS call, no gathering of S(bc, bc)); the beta rows and
            # columns it also touches are overwritten below
            P = S[:, beta] @ Sbb_inv  # S(:, b) S(b, b)^-1
            Q = S[beta, :].copy()  # old S(b, :)
            with parallel(float(n) * n * beta.size):
                self.S = S = blas.dgemm(-1.0, P, Q, beta=1.0, c=S, overwrite_c=True)
            S[:, beta] = -P  # step 2
            S[beta, :] = Sbb_inv @ Q  # step 4
        else:
            # many zones (the first estimate): the four steps on their own
            # blocks, so that the work is |b|^3 + |bc| |b| n, not n^2 |b|
            keep = np.ones(n, dtype=bool)
            keep[beta] = False
            bc = np.flatnonzero(keep)
            P = S[np.ix_(bc, beta)] @ Sbb_inv  # -(new S(bc, b))
            Q = S[np.ix_(beta, bc)]  # old S(b, bc)
            with parallel(float(bc.size) ** 2 * beta.size):
                S[np.ix_(bc, bc)] -= P @ Q  # step 3
            S[np.ix_(bc, beta)] = -P  # step 2
            S[np.ix_(beta, bc)] = Sbb_inv @ Q  # step 4
        S[np.ix_(beta, beta)] = Sbb_inv  # step 1
        self.alpha[beta] = ~self.alpha[beta]  # eq. 24
        self.pivots += 1

    def _evaluate(self) -> tuple[np.ndarray, np.ndarray]:
        # Both lines of eq. 25 are one product with the stored S: with
        # x(alpha) = R(alpha) and x(alpha_c) = -b(alpha_c), y = S x gives
        # y(alpha) = z(alpha) and y(alpha_c) = -(w(alpha_c) + R(alpha_c)).
        # One pass over S (a BLAS matrix-vector product, no block copies)
        # instead of extracting S(alpha, alpha) and S(alpha_c, alpha).
        p = self.problem
        a = self.alpha
        R = -p.q
        b = nonbasic_values(p, self.state)
        x = np.where(a, R, -b)
        y = self.S @ x
        z = np.where(a, y, b)
        w = np.where(a, 0.0, -y - R)
        return z, w
