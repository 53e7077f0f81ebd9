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

__all__ = [
    "Factor",
    "cancels",
    "equilibration",
    "factorize",
    "max_scaling",
    "refine",
    "RCOND_MIN",
]

#: below this reciprocal condition number a block is treated as singular
RCOND_MIN = 1e3 * np.finfo(float).eps


class Factor:
    r"""A factorised square matrix ``B``: Cholesky when ``B`` is symmetric
    positive definite, LU with partial pivoting otherwise.

    ``anorm``, if given, is the 1-norm the condition is judged against
    instead of ``B``'s own (at least it): for a Schur complement
    ``B = P - Q``, the norm of ``|P| + |Q|``, the size of what cancelled,
    since ``B``'s rounding errors are on that scale. The reciprocal
    condition is then ``1 / (anorm ||B^{-1}||_1)``.

    Without ``anorm``, a block that fails the test is factorised again
    equilibrated, ``B_s = R B C`` with ``R``, ``C`` diagonal powers of two
    (exact: :func:`equilibration`), and judged on ``B_s``: rows in mixed
    units (pascals beside micrometres, milliohms beside teraohms) are not a
    singularity. The accuracy of the solve is governed by the scaled
    condition, not the raw one: a Cholesky solve's error by that of the
    block scaled to a unit diagonal (van der Sluis; Demmel 1989), an LU
    solve with partial pivoting (refined, as every kernel refines) by
    Skeel's condition, which no row scaling changes, and column scaling is
    a change of units of ``x``. ``rcond`` is then the equilibrated block's
    and ``solve`` undoes the scaling."""

    def __init__(self, B: np.ndarray, symmetric: bool = False, anorm: float | None = None) -> None:
        B = np.asarray(B, dtype=np.float64)
        self.k = B.shape[0]
        self.kind = "empty" if self.k == 0 else "lu"
        #: the equilibration ``(R, C)`` the factor is of (None: of ``B``)
        self.scaling: tuple[np.ndarray, np.ndarray] | None = None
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
        self._factorize(B, symmetric, own if anorm is None else max(own, float(anorm)))
        if anorm is None and not self.rcond >= RCOND_MIN:
            scaling = equilibration(B, symmetric)
            if scaling is not None:
                r, c = scaling
                Bs = r[:, None] * B * c
                scaled = Factor.__new__(Factor)
                scaled.k, scaled.scaling = self.k, scaling
                try:
                    scaled._factorize(Bs, symmetric, float(np.abs(Bs).sum(axis=0).max()))
                except SingularBlock:
                    scaled.rcond = 0.0
                if scaled.rcond > self.rcond:
                    self.__dict__.update(scaled.__dict__)
        self._check()

    def _factorize(self, B: np.ndarray, symmetric: bool, anorm: float) -> None:
        """Factorise ``B`` (Cholesky first if ``symmetric``) and estimate its
        reciprocal condition against ``anorm``; raise SingularBlock only for
        an exactly singular LU."""
        if self.k == 1:  # what LAPACK would compute, without its calls (a single equality row)
            b = float(B[0, 0])
            if symmetric and b > 0.0:
                self.kind, self.c = "cholesky", np.array([[np.sqrt(b)]], order="F")
            else:
                self.kind = "lu"
                self.lu, self.piv = np.array([[b]], order="F"), np.zeros(1, dtype=np.intc)
            self.rcond = abs(b) / anorm  # exact: ||B^{-1}||_1 = 1 / |b|
            return
        if symmetric:
            with parallel(float(self.k) ** 3 / 3.0):
                c, info = lapack.dpotrf(B, lower=False, clean=True)
            if info == 0:
                rcond, _ = lapack.dpocon(c, anorm)
                self.kind, self.c, self.rcond = "cholesky", c, float(rcond)
                return
        with parallel(2.0 * float(self.k) ** 3 / 3.0):
            lu, piv, info = lapack.dgetrf(B)
        if info > 0:
            raise SingularBlock(
                f"block is exactly singular (zero pivot at position {info - 1})",
                position=info - 1,
            )
        rcond, _ = lapack.dgecon(lu, anorm)
        self.kind, self.lu, self.piv, self.rcond = "lu", lu, piv, float(rcond)

    def _check(self) -> None:
        if not (self.rcond >= RCOND_MIN):
            raise SingularBlock(
                f"block is numerically singular (reciprocal condition {self.rcond:.1e})"
            )

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``B^{-1} b`` for a vector or a matrix of right-hand sides."""
        if self.k == 0:
            return np.zeros_like(b, dtype=np.float64)
        if self.scaling is not None:
            r, c = (v if np.ndim(b) == 1 else v[:, None] for v in self.scaling)
            b = r * b
        if self.kind == "cholesky":
            x, _ = lapack.dpotrs(self.c, b, lower=False)
        else:
            x, _ = lapack.dgetrs(self.lu, self.piv, b)
        return x if self.scaling is None else c * x

    def inverse(self) -> np.ndarray:
        """``B^{-1}`` (for the paper's kernels, which store inverses)."""
        with parallel(float(self.k) ** 3):
            if self.kind == "cholesky" and self.scaling is None:
                inv, _ = lapack.dpotri(self.c, lower=False)
                return np.triu(inv) + np.triu(inv, 1).T
            return self.solve(np.eye(self.k))


def equilibration(B: np.ndarray, symmetric: bool) -> tuple[np.ndarray, np.ndarray] | None:
    r"""Diagonal scalings ``(r, c)``, powers of two, with ``diag(r) B diag(c)``
    equilibrated: for a symmetric ``B`` with a positive diagonal,
    ``r = c \approx diag(B)^{-1/2}`` (a unit diagonal to within a factor 2,
    within a factor of ``k`` of the best diagonal scaling for a positive
    definite block, van der Sluis), otherwise :func:`max_scaling`. Powers
    of two make the scaled block exact. None for a block with a zero row
    or column (singular whatever the scaling) or whose scalings do not
    change it."""
    aB = np.abs(B)
    if not (np.all(aB.max(axis=1) > 0.0) and np.all(aB.max(axis=0) > 0.0)):
        return None
    d = np.diagonal(B)
    if symmetric and np.all(d > 0.0):
        r = c = _power_of_two_root(d)
    else:
        r, c = max_scaling(aB, symmetric)
    if np.all(r == r[0]) and np.all(c == c[0]):
        return None  # a uniform scaling changes no relative condition
    return r, c


def max_scaling(aB: np.ndarray, symmetric: bool) -> tuple[np.ndarray, np.ndarray]:
    """Powers of two ``(r, c)`` scaling the rows and then the columns of
    ``|B|`` (``aB``) to largest entries in ``[0.5, 1)`` (LAPACK's
    ``dgeequb``); for a symmetric ``B``, ``r = c`` with
    ``|B_ij| r_i r_j <= 2`` for every entry. A zero row or column is left
    unscaled."""
    if symmetric:
        r = _power_of_two_root(aB.max(axis=1))
        return r, r
    r = _power_of_two_below(aB.max(axis=1))
    return r, _power_of_two_below((aB * r[:, None]).max(axis=0))


def _power_of_two_below(x: np.ndarray) -> np.ndarray:
    """``2^-e`` with ``x 2^-e`` in ``[0.5, 1)`` (1 where ``x`` is 0): a
    scaling that rounds nothing."""
    _, e = np.frexp(x)
    return np.ldexp(1.0, -e)


def _power_of_two_root(x: np.ndarray) -> np.ndarray:
    """``2^-(e // 2)`` with ``x = m 2^e``, ``m`` in ``[0.5, 1)``: a power of
    two ``p`` with ``x p^2`` in ``[0.5, 2)`` (1 where ``x`` is 0)."""
    _, e = np.frexp(x)
    return np.ldexp(1.0, -(e // 2))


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
