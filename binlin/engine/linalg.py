"""Dense factorisations with a singularity check, shared by the kernels.

Every factorisation estimates its reciprocal condition number (LAPACK
``?gecon`` / ``?pocon``, O(k^2) after the O(k^3) factorisation) and raises
:class:`~binlin.engine.kernel.SingularBlock` below ``RCOND_MIN``, so a
singular active block is reported as such instead of producing garbage.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from .kernel import SingularBlock
from .threads import parallel

__all__ = ["Factor", "cancels", "factorize", "refine", "RCOND_MIN"]

#: below this reciprocal condition number a block is treated as singular
RCOND_MIN = 1e3 * np.finfo(float).eps


class Factor:
    """A factorised square matrix ``B``: Cholesky when ``B`` is symmetric
    positive definite, LU with partial pivoting otherwise.

    ``anorm``, if given, is the 1-norm the condition is judged against
    instead of ``B``'s own (at least it): for a Schur complement
    ``B = P - Q``, the norm of ``|P| + |Q|``, the size of what cancelled,
    since ``B``'s rounding errors are on that scale. The reciprocal
    condition is then ``1 / (anorm ||B^{-1}||_1)``."""

    def __init__(self, B: np.ndarray, symmetric: bool = False, anorm: float | None = None) -> None:
        B = np.asarray(B, dtype=np.float64)
        self.k = B.shape[0]
        self.kind = "empty" if self.k == 0 else "lu"
        if self.k == 0:
            self.rcond = 1.0
            return
        own = float(np.abs(B).sum(axis=0).max())
        if not np.isfinite(own):
            raise SingularBlock("block has non-finite entries")
        if own == 0.0:
            raise SingularBlock("block is zero")
        if anorm is not None and not np.isfinite(anorm):
            raise SingularBlock("the terms of the block are not finite")
        anorm = own if anorm is None else max(own, float(anorm))
        if self.k == 1:  # what LAPACK would compute, without its calls (a single equality row)
            b = float(B[0, 0])
            if symmetric and b > 0.0:
                self.kind, self.c = "cholesky", np.array([[np.sqrt(b)]], order="F")
            else:
                self.lu, self.piv = np.array([[b]], order="F"), np.zeros(1, dtype=np.intc)
            self.rcond = abs(b) / anorm  # exact: ||B^{-1}||_1 = 1 / |b|
            self._check()
            return
        if symmetric:
            with parallel(float(self.k) ** 3 / 3.0):
                c, info = lapack.dpotrf(B, lower=False, clean=True)
            if info == 0:
                rcond, _ = lapack.dpocon(c, anorm)
                self.kind, self.c, self.rcond = "cholesky", c, float(rcond)
                self._check()
                return
        with parallel(2.0 * float(self.k) ** 3 / 3.0):
            lu, piv, info = lapack.dgetrf(B)
        if info > 0:
            raise SingularBlock(
                f"block is exactly singular (zero pivot at position {info - 1})",
                position=info - 1,
            )
        rcond, _ = lapack.dgecon(lu, anorm)
        self.lu, self.piv, self.rcond = lu, piv, float(rcond)
        self._check()

    def _check(self) -> None:
        if not (self.rcond >= RCOND_MIN):
            raise SingularBlock(
                f"block is numerically singular (reciprocal condition {self.rcond:.1e})"
            )

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``B^{-1} b`` for a vector or a matrix of right-hand sides."""
        if self.k == 0:
            return np.zeros_like(b, dtype=np.float64)
        if self.kind == "cholesky":
            x, _ = lapack.dpotrs(self.c, b, lower=False)
        else:
            x, _ = lapack.dgetrs(self.lu, self.piv, b)
        return x

    def inverse(self) -> np.ndarray:
        """``B^{-1}`` (for the paper's kernels, which store inverses)."""
        with parallel(float(self.k) ** 3):
            if self.kind == "cholesky":
                inv, _ = lapack.dpotri(self.c, lower=False)
                return np.triu(inv) + np.triu(inv, 1).T
            return self.solve(np.eye(self.k))


def cancels(pivots: np.ndarray, terms: np.ndarray) -> bool:
    r"""Whether a Schur complement has cancelled to rounding on its diagonal.

    .. math::

        |p_i| < \text{RCOND\_MIN}\; t_i \quad \text{for some } i,

    with ``p`` the diagonal entries of a Schur complement (for a Cholesky
    factor, the pivots ``u_jj^2``) and ``t`` the size of what each is the
    difference of (``|M_ii|`` plus the eliminated part; ``M_jj`` bounds it
    for a Cholesky pivot). The row is then a combination of the eliminated
    ones to rounding, so the block is singular. An updated factor needs
    this besides a condition estimate: the condition of a Schur complement
    judged on its own norm cannot see it (a ``1 x 1`` rounding error is well
    conditioned). The test is unchanged by a diagonal scaling of the rows
    (``p_i`` and ``t_i`` scale alike)."""
    return bool(np.any(np.abs(pivots) < RCOND_MIN * terms))


def factorize(B: np.ndarray, symmetric: bool = False, anorm: float | None = None) -> Factor:
    """Factorise ``B``; raise SingularBlock if it is (numerically) singular
    (judged against ``anorm``, see :class:`Factor`)."""
    return Factor(B, symmetric=symmetric, anorm=anorm)


def refine(matvec, factor: Factor, rhs: np.ndarray, x: np.ndarray, steps: int = 2) -> np.ndarray:
    """Iterative refinement of ``B x = rhs`` with the residual from ``matvec``
    (the original data), so the answer's accuracy does not depend on how the
    factorisation was reached."""
    scale = max(float(np.abs(rhs).max(initial=0.0)), np.finfo(float).tiny)
    for _ in range(steps):
        r = rhs - matvec(x)
        if float(np.abs(r).max(initial=0.0)) <= 4 * np.finfo(float).eps * scale:
            break
        x = x + factor.solve(r)
    return x
