r"""Seeded generators of LCP families, for tests, benchmarks and validation.

Every generator takes the size and a ``numpy.random.Generator`` (never a
global seed) and returns a :class:`binlin.LCP` whose ``name`` records the
family and its parameters. The random families *plant* their solution
(:func:`planted`): a complementary pair ``(z*, w*)`` is chosen first and
``q = w* - M z*`` is set from it, so that a test can compare against a known
answer and not only against another solver. For a P-matrix the planted pair
is the unique solution.

Families
--------
========================  ==========================================================
``random_spd``            symmetric positive definite, controlled condition number
``random_p_pd_nonsym``    non-symmetric with ``M + M'`` positive definite (a P-matrix)
``random_p_triangular``   triangular with positive diagonal (a P-matrix)
``random_p_hidden_minkowski``  ``M = Y X^{-1}``, hidden Minkowski (hidden K) P-matrix
``bordered_contact``      the paper's contact MLCP ``[[W, 1], [1', 0]]``, ``q = (v, -F)``
``murty``, ``fathi``      the exponential examples for least-index principal pivoting
``degenerate``            zones with ``z_i = w_i = 0`` at the solution
========================  ==========================================================

The matrix builders (``spd_matrix``, ``pd_nonsym_matrix``,
``triangular_p_matrix``, ``hidden_minkowski_matrix``, ``contact_kernel``) are
public, so that a test can plant several solutions on the same ``M``.

References
----------
K. G. Murty (1978), Computational complexity of complementary pivot methods,
Mathematical Programming Study 7, 61-73; and Linear Complementarity, Linear
and Nonlinear Programming, Heldermann (1988), section 6.
Y. Fathi (1979), Computational complexity of LCPs associated with positive
definite symmetric matrices, Mathematical Programming 17, 335-344.
J.-S. Pang (1979), Hidden Z-matrices with positive principal minors, Linear
Algebra and its Applications 23, 201-215; O. L. Mangasarian (1976), Linear
complementarity problems solvable by a single linear program, Mathematical
Programming 10, 263-270.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from .arrays import checked_count, checked_real, generator
from .errors import ParameterError
from .flags import check_flag
from .operators import BorderedOperator, DenseOperator, as_operator
from .problem import LCP

__all__ = [
    "Planted",
    "planted",
    "spd_matrix",
    "pd_nonsym_matrix",
    "triangular_p_matrix",
    "hidden_minkowski_matrix",
    "contact_kernel",
    "random_spd",
    "random_p_pd_nonsym",
    "random_p_triangular",
    "random_p_hidden_minkowski",
    "bordered_contact",
    "bordered_contact_planted",
    "murty",
    "fathi",
    "exponential_solution",
    "degenerate",
    "block_cycling",
    "FAMILIES",
]


class Planted(NamedTuple):
    """An LCP with the solution it was built from.

    Attributes
    ----------
    problem : LCP
    z, w : ndarray
        The planted pair (the exact solution of the unrounded ``q``).
    active : ndarray of bool
        The rows where ``z`` is basic: the active zones and the equality
        rows.
    """

    problem: LCP
    z: np.ndarray
    w: np.ndarray
    active: np.ndarray


def planted(
    M,
    rng: np.random.Generator,
    *,
    fraction: float = 0.5,
    active=None,
    n_degenerate: int = 0,
    free=None,
    name: str = "planted",
) -> Planted:
    r"""Plant a known solution on ``M``.

    Choose a complementary pair: on the active rows ``z*_i > 0``, ``w*_i = 0``;
    on the others ``z*_i = 0``, ``w*_i > 0``; on ``n_degenerate`` of the
    others ``z*_i = w*_i = 0`` (degenerate zones); on equality rows ``z*_i``
    of either sign and ``w*_i = 0``. Then ``q = w* - M z*``, so
    ``(z*, w*)`` solves ``LCP(M, q)``; for a P-matrix it is the only solution.

    That holds for ``q`` computed exactly. The stored ``q`` is rounded to
    double precision, so ``(z*, w*)`` is the exact solution only of the
    unrounded problem; the stored problem's solution differs from ``z*`` by
    about ``cond(M(A, A)) eps`` relative (``A`` the active and equality
    rows). Compare with a tolerance that allows for it (up to ``3e-11`` was
    measured for :func:`spd_matrix` with ``n = 16``, ``cond = 1e10``).

    Parameters
    ----------
    M : array_like or AbstractOperator, shape (n, n)
    rng : numpy.random.Generator
    fraction : float in [0, 1]
        Expected share of complementarity rows that are active (ignored when
        ``active`` is given).
    active : bool mask, optional
        The active complementarity rows (z basic): booleans, one per row.
    n_degenerate : int
        Inactive zones given ``w*_i = 0`` as well (at most the number of
        inactive zones).
    free : index list or bool mask, optional
        Equality rows.
    name : str
        The problem's name.

    Returns
    -------
    Planted

    Raises
    ------
    ParameterError
        For an ``rng`` that is not a Generator, a ``fraction`` or
        ``n_degenerate`` out of range, or an ``active`` that is not a
        boolean mask of length ``n``.
    """
    generator(rng)
    checked_real("fraction", fraction, 0.0, 1.0)
    n_degenerate = checked_count(n_degenerate, 0, "n_degenerate")
    op = as_operator(M)
    probe = LCP(op, np.zeros(op.n), free=free)
    n = probe.n
    c = ~probe.free
    if active is None:
        act = c & (rng.random(n) < fraction)
    else:
        try:
            act = np.array(active)
        except ValueError:  # ragged nested lists
            act = None
        # 0/1 numbers are refused too: as row indices [1, 0] would be rows {0, 1}
        if act is None or act.dtype != bool or act.shape != (n,):
            got = "ragged lists" if act is None else f"{act.dtype} of shape {act.shape}"
            raise ParameterError(
                f"active: a boolean mask of length {n} is needed (astype(bool) for 0/1 "
                f"numbers), got {got}"
            )
        act &= c
    inact = np.flatnonzero(c & ~act)
    if not 0 <= n_degenerate <= inact.size:
        raise ParameterError(f"n_degenerate: must lie in [0, {inact.size}] (the inactive zones)")
    z = np.zeros(n)
    w = np.zeros(n)
    z[act] = rng.uniform(0.5, 2.0, int(act.sum()))
    z[probe.free] = rng.uniform(-2.0, 2.0, int(probe.free.sum()))
    w[inact] = rng.uniform(0.5, 2.0, inact.size)
    w[rng.choice(inact, size=n_degenerate, replace=False)] = 0.0
    q = w - probe.operator.matvec(z)
    problem = LCP(probe.operator, q, free=probe.free, name=name)
    return Planted(problem, z, w, act | probe.free)


# -- matrix builders ---------------------------------------------------------


def spd_matrix(n: int, rng: np.random.Generator, cond: float = 1e3) -> np.ndarray:
    """Symmetric positive definite ``Q diag(lambda) Q'`` with a random
    orthogonal ``Q`` and eigenvalues spread log-uniformly over ``[1, cond]``
    (so the condition number is ``cond``, finite and at least 1).

    Parameters
    ----------
    n : int
        Size, at least 1.
    rng : numpy.random.Generator
        The source of every draw (never a global seed).
    cond : float
        The 2-norm condition number, finite and at least 1.

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 1, an ``rng`` that is
        not a Generator, or a ``cond`` out of range.
    """
    n, rng = checked_count(n), generator(rng)
    checked_real("cond", cond, 1.0)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    lam = np.logspace(0.0, np.log10(cond), n) if n > 1 else np.ones(1)
    M = (Q * lam) @ Q.T
    return 0.5 * (M + M.T)


def pd_nonsym_matrix(n: int, rng: np.random.Generator, skew: float = 2.0) -> np.ndarray:
    """``B B'/n + I + S`` with ``S`` skew-symmetric of size ``skew``: the
    symmetric part is positive definite, so every principal minor is positive
    (a P-matrix), but ``M`` is far from symmetric.

    Parameters
    ----------
    n : int
        Size, at least 1.
    rng : numpy.random.Generator
        The source of every draw (never a global seed).
    skew : float
        Size of the skew-symmetric part beside the unit-order symmetric
        one (finite; 0 gives a symmetric ``M``).

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 1, an ``rng`` that is
        not a Generator, or a non-finite ``skew``.
    """
    n, rng = checked_count(n), generator(rng)
    checked_real("skew", skew)
    B = rng.standard_normal((n, n))
    K = rng.standard_normal((n, n))
    return B @ B.T / n + np.eye(n) + skew * (K - K.T) / np.sqrt(n)


def triangular_p_matrix(
    n: int, rng: np.random.Generator, lower: bool = True, spread: float = 4.0
) -> np.ndarray:
    """Triangular with diagonal in ``[1, 2]`` and off-diagonal entries of
    either sign up to ``spread / sqrt(n)`` in size: its principal minors are
    products of diagonal entries, hence positive (a P-matrix), yet it is
    neither symmetric nor diagonally dominant, which is where block pivoting
    without a safeguard can cycle. The ``1 / sqrt(n)`` scaling keeps the
    condition number moderate (random triangular matrices with entries of
    fixed size are exponentially ill-conditioned, Viswanath and Trefethen
    1998, which would test the rounding, not the pivoting).

    Parameters
    ----------
    n : int
        Size, at least 1.
    rng : numpy.random.Generator
        The source of every draw (never a global seed).
    lower : bool
        Lower (default) or upper triangular.
    spread : float
        Largest off-diagonal entry times ``sqrt(n)``; finite and
        non-negative.

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 1, an ``rng`` that is
        not a Generator, a ``lower`` that is not a bool, or a ``spread`` out
        of range.
    """
    n, rng = checked_count(n), generator(rng)
    check_flag(lower, "lower")
    checked_real("spread", spread, 0.0)
    T = rng.uniform(-spread, spread, (n, n)) / np.sqrt(n)
    T = np.tril(T, -1) if lower else np.triu(T, 1)
    return T + np.diag(rng.uniform(1.0, 2.0, n))


def _dominant_z_matrix(n: int, rng: np.random.Generator, density: float) -> np.ndarray:
    off = -rng.uniform(0.0, 1.0, (n, n)) * (rng.random((n, n)) < density)
    np.fill_diagonal(off, 0.0)
    dom = np.maximum(-off.sum(axis=0), -off.sum(axis=1))
    return off + np.diag(dom + rng.uniform(0.1, 1.0, n))


def hidden_minkowski_matrix(n: int, rng: np.random.Generator, density: float = 0.5) -> np.ndarray:
    r"""``M = Y X^{-1}`` with ``X``, ``Y`` Z-matrices strictly diagonally
    dominant by rows and by columns.

    ``MX = Y`` with Z-matrices ``X, Y`` and ``1'X > 0`` make ``M`` hidden Z
    (Mangasarian 1976, Pang 1979). It is also a P-matrix: a principal minor
    is ``det M_aa = det R_a / det X`` where ``R_a`` takes row ``i`` from
    ``Y`` for ``i`` in ``a`` and from ``X`` otherwise; every ``R_a`` is a
    Z-matrix with ``R_a 1 > 0``, hence a non-singular M-matrix with positive
    determinant. So ``M`` is hidden Minkowski (hidden K), though ``M`` itself
    is neither a Z-matrix nor symmetric.

    Parameters
    ----------
    n : int
        Size, at least 1.
    rng : numpy.random.Generator
        The source of every draw (never a global seed).
    density : float
        The share of non-zero off-diagonal entries of ``X`` and ``Y``, in
        ``[0, 1]``.

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 1, an ``rng`` that is
        not a Generator, or a ``density`` out of range.
    """
    n, rng = checked_count(n), generator(rng)
    checked_real("density", density, 0.0, 1.0)
    X = _dominant_z_matrix(n, rng, density)
    Y = _dominant_z_matrix(n, rng, density)
    return np.linalg.solve(X.T, Y.T).T


def contact_kernel(n: int, length: float = 0.1, stiffness: float = 1.0) -> np.ndarray:
    r"""Influence matrix ``W_ij = exp(-|x_i - x_j| / length) / stiffness`` on
    ``n`` evenly spaced points of ``[0, 1]``.

    Symmetric positive definite (the exponential covariance), largest on the
    diagonal and decaying monotonically away from it, as the paper's section
    5 assumes of ``W``; its condition number grows like ``2 length n``.

    Parameters
    ----------
    n : int
        Size, at least 1.
    length : float
        The decay length, positive and finite (on the unit interval).
    stiffness : float
        Divides every entry; positive and finite.

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 1, or a ``length``
        or ``stiffness`` out of range.
    """
    n = checked_count(n)
    checked_real("length", length, 0.0, open_low=True)
    checked_real("stiffness", stiffness, 0.0, open_low=True)
    x = np.linspace(0.0, 1.0, n)
    return np.exp(-np.abs(x[:, None] - x[None, :]) / length) / stiffness


# -- the families --------------------------------------------------------------


def random_spd(n: int, rng: np.random.Generator, cond: float = 1e3) -> LCP:
    """LCP with a random SPD matrix (:func:`spd_matrix`) and a planted
    solution with about half the zones active.

    Parameters
    ----------
    n : int
        Size, at least 1.
    rng : numpy.random.Generator
        The source of every draw (never a global seed).
    cond : float
        The condition number of ``M``, finite and at least 1.

    Returns
    -------
    LCP
        Its solution is unique; compare with the tolerance of
        :func:`planted`.

    Raises
    ------
    ParameterError
        As for :func:`spd_matrix`.
    """
    return planted(spd_matrix(n, rng, cond), rng, name=f"random_spd(n={n}, cond={cond:g})").problem


def random_p_pd_nonsym(n: int, rng: np.random.Generator) -> LCP:
    """LCP with a positive definite non-symmetric P-matrix
    (:func:`pd_nonsym_matrix`), planted solution.

    Parameters
    ----------
    n : int
        Size, at least 1.
    rng : numpy.random.Generator
        The source of every draw (never a global seed).

    Returns
    -------
    LCP
        Its solution is unique.

    Raises
    ------
    ParameterError
        As for :func:`pd_nonsym_matrix`.
    """
    return planted(pd_nonsym_matrix(n, rng), rng, name=f"random_p_pd_nonsym(n={n})").problem


def random_p_triangular(n: int, rng: np.random.Generator, lower: bool = True) -> LCP:
    """LCP with a triangular P-matrix (:func:`triangular_p_matrix`), planted
    solution.

    Parameters
    ----------
    n : int
        Size, at least 1.
    rng : numpy.random.Generator
        The source of every draw (never a global seed).
    lower : bool
        Lower (default) or upper triangular.

    Returns
    -------
    LCP
        Its solution is unique.

    Raises
    ------
    ParameterError
        As for :func:`triangular_p_matrix`.
    """
    M = triangular_p_matrix(n, rng, lower)
    return planted(M, rng, name=f"random_p_triangular(n={n}, lower={lower})").problem


def random_p_hidden_minkowski(n: int, rng: np.random.Generator) -> LCP:
    """LCP with a hidden Minkowski P-matrix (:func:`hidden_minkowski_matrix`),
    planted solution.

    Parameters
    ----------
    n : int
        Size, at least 1.
    rng : numpy.random.Generator
        The source of every draw (never a global seed).

    Returns
    -------
    LCP
        Its solution is unique.

    Raises
    ------
    ParameterError
        As for :func:`hidden_minkowski_matrix`.
    """
    return planted(
        hidden_minkowski_matrix(n, rng), rng, name=f"random_p_hidden_minkowski(n={n})"
    ).problem


def bordered_contact_planted(
    n: int,
    rng: np.random.Generator,
    fraction: float = 0.5,
    length: float = 0.1,
    dense: bool = False,
) -> Planted:
    r"""The paper's contact MLCP with a known solution.

    ``n`` zones on ``[0, 1]`` with the influence matrix ``W`` of
    :func:`contact_kernel`; the problem (eq. 9 / 14) is ``z = (f, -D)``,
    ``M = [[W, 1], [1', 0]]``, ``q = (v, -F)`` with the last row free.

    The solution is planted: a contact band of ``round(fraction n)`` zones
    around a random centre carries a Hertz-like force
    ``f ~ sqrt(a^2 - (x - c)^2)`` (randomly perturbed, always positive); the
    other zones get a gap growing quadratically away from the band; the
    approach ``D`` is fixed so that the undeformed separation ``v`` has its
    minimum at zero (first contact at zero load, as in Figure 1). Then
    ``v = d + D - W f`` and ``F = sum f``. The result is a convex-looking
    body pressed onto a flat, with a contact fraction set exactly.

    Parameters
    ----------
    n : int
        Number of zones, at least 2 (the LCP has ``n + 1`` rows).
    rng : numpy.random.Generator
        The source of every draw (never a global seed).
    fraction : float in (0, 1]
        Share of zones in contact at the solution (1 = full contact).
    length : float
        Decay length of the influence function.
    dense : bool
        Store ``M`` as one dense array instead of a
        :class:`~binlin.BorderedOperator`.

    Returns
    -------
    Planted
        The problem, the planted ``z = (f, -D)`` and ``w = (gaps, 0)``, and
        the active rows (the band and the free row).

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 2, an ``rng`` that is
        not a Generator, a ``fraction`` or ``length`` out of range, or a
        ``dense`` that is not a bool.
    """
    n, rng = checked_count(n, 2), generator(rng)
    checked_real("fraction", fraction, 0.0, 1.0, open_low=True)
    dense = bool(check_flag(dense, "dense"))
    W = contact_kernel(n, length)
    x = np.linspace(0.0, 1.0, n)
    k = max(1, int(round(fraction * n)))
    start = int(rng.integers(0, n - k + 1))
    band = np.arange(start, start + k)
    act = np.zeros(n, dtype=bool)
    act[band] = True
    centre = 0.5 * (x[band[0]] + x[band[-1]])
    half = 0.5 * (x[band[-1]] - x[band[0]]) + 1.0 / n
    f = np.zeros(n)
    f[act] = np.sqrt(np.maximum(half**2 - (x[act] - centre) ** 2, 0.0)) + 0.2 * half
    f[act] *= rng.uniform(0.8, 1.2, k) / f[act].sum()
    d = np.zeros(n)
    dist = np.maximum(np.abs(x - centre) - half, 0.0)
    d[~act] = (dist[~act] + 1.0 / n) ** 2 * rng.uniform(0.5, 1.5, int((~act).sum()))
    u = W @ f
    D = float(np.max(u - d))  # so that v = d + D - u has its minimum at 0
    v = d + D - u
    F = float(f.sum())
    ones = np.ones((n, 1))
    M = (
        np.block([[W, ones], [ones.T, np.zeros((1, 1))]])
        if dense
        else BorderedOperator(DenseOperator(W, symmetric=True), ones)
    )
    q = np.concatenate([v, [-F]])
    name = f"bordered_contact(n={n}, fraction={fraction:g}, length={length:g})"
    problem = LCP(M, q, free=[n], name=name)
    z = np.concatenate([f, [-D]])
    w = np.concatenate([d, [0.0]])
    return Planted(problem, z, w, np.concatenate([act, [True]]))


def bordered_contact(
    n: int,
    rng: np.random.Generator,
    fraction: float = 0.5,
    length: float = 0.1,
    dense: bool = False,
) -> LCP:
    """The paper's contact MLCP (see :func:`bordered_contact_planted`).

    Parameters
    ----------
    n : int
        Number of zones, at least 2 (the LCP has ``n + 1`` rows).
    rng : numpy.random.Generator
        The source of every draw (never a global seed).
    fraction : float in (0, 1]
        Share of zones in contact at the solution.
    length : float
        Decay length of the influence function.
    dense : bool
        Store ``M`` as one dense array instead of a
        :class:`~binlin.BorderedOperator`.

    Returns
    -------
    LCP

    Raises
    ------
    ParameterError
        As for :func:`bordered_contact_planted`.
    """
    return bordered_contact_planted(n, rng, fraction, length, dense).problem


def _unit_triangular(n: int, lower: bool) -> np.ndarray:
    T = 2.0 * np.ones((n, n))
    T = np.tril(T, -1) if lower else np.triu(T, 1)
    return T + np.eye(n)


def murty(n: int, orientation: str = "lower") -> LCP:
    r"""Murty's exponential example: ``M`` triangular with ``1`` on the
    diagonal and ``2`` on one side of it, ``q = -1``.

    ``orientation="lower"``: ``M_ij = 2`` for ``i > j``, solution
    ``z = e_1``, ``w = (0, 1, ..., 1)``; ``"upper"``: ``M_ij = 2`` for
    ``i < j``, solution ``z = e_n``. Murty (1978) built these matrices to
    show that complementary pivot methods can need ``2^n`` pivots. With
    ``q = -1``, Murty's least-index principal pivoting started from
    ``z = 0`` takes exactly ``2^n - 1`` pivots on the upper orientation and
    one on the lower (checked in ``tests/test_engine_methods.py``). A
    P-matrix (triangular, unit diagonal), so the solution is unique.

    Parameters
    ----------
    n : int
        Size, at least 1.
    orientation : {"lower", "upper"}
        The side of the diagonal that holds the ``2``.

    Returns
    -------
    LCP
        Its solution is :func:`exponential_solution`.

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 1, or another
        ``orientation``.
    """
    n = checked_count(n)
    M = _unit_triangular(n, _lower(orientation))
    return LCP(M, -np.ones(n), name=f"murty(n={n}, {orientation})")


def fathi(n: int, orientation: str = "lower") -> LCP:
    r"""Fathi's exponential example: ``M = L L'`` with ``L`` unit lower
    triangular with ``2`` below the diagonal, ``q = -1``;
    ``orientation="upper"`` gives ``M = L' L``.

    Symmetric positive definite; the solution is ``z = e_1`` (``L L'``) or
    ``z = e_n`` (``L' L``). Fathi (1979) used it to show that even for
    symmetric positive definite matrices complementary pivoting can need
    ``2^n`` pivots; the least-index count of :func:`murty` (``2^n - 1`` on
    the upper orientation from ``z = 0``) holds for it as well.

    Parameters
    ----------
    n : int
        Size, at least 1.
    orientation : {"lower", "upper"}
        ``L L'`` or ``L' L``.

    Returns
    -------
    LCP
        Its solution is :func:`exponential_solution`.

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 1, or another
        ``orientation``.
    """
    n = checked_count(n)
    L = _unit_triangular(n, lower=True)
    M = L @ L.T if _lower(orientation) else L.T @ L
    return LCP(M, -np.ones(n), name=f"fathi(n={n}, {orientation})")


def _lower(orientation: str) -> bool:
    if not isinstance(orientation, str) or orientation not in ("lower", "upper"):
        raise ParameterError(f"orientation: 'lower' or 'upper', got {orientation!r}")
    return orientation == "lower"


def exponential_solution(n: int, orientation: str = "lower") -> np.ndarray:
    """The known solution ``z`` of :func:`murty` and :func:`fathi`: ``e_1``
    for ``"lower"``, ``e_n`` for ``"upper"``.

    Parameters
    ----------
    n : int
        Size, at least 1.
    orientation : {"lower", "upper"}
        As given to :func:`murty` or :func:`fathi`.

    Returns
    -------
    ndarray, shape (n,)

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 1, or another
        ``orientation``.
    """
    z = np.zeros(checked_count(n))
    z[0 if _lower(orientation) else -1] = 1.0
    return z


def degenerate(n: int, rng: np.random.Generator, n_degenerate: int | None = None) -> LCP:
    """An SPD LCP whose planted solution has ``n_degenerate`` zones (default
    ``n // 4``, at least one) with ``z_i = w_i = 0``: either branch is
    correct there, so a solver that toggles on the sign of a zero would loop.

    Parameters
    ----------
    n : int
        Size, at least 2; ``n // 2`` zones are active at the solution.
    rng : numpy.random.Generator
        The source of every draw (never a global seed).
    n_degenerate : int, optional
        Degenerate zones, at most the ``n - n // 2`` inactive ones; default
        ``max(1, n // 4)``.

    Returns
    -------
    LCP
        ``M`` of condition number 100 (:func:`spd_matrix`).

    Raises
    ------
    ParameterError
        For an ``n`` that is not an integer of at least 2, an ``rng`` that is
        not a Generator, or an ``n_degenerate`` out of range.
    """
    n, rng = checked_count(n, 2), generator(rng)
    M = spd_matrix(n, rng, 1e2)
    act = np.zeros(n, dtype=bool)
    act[rng.permutation(n)[: n // 2]] = True
    k = max(1, n // 4) if n_degenerate is None else n_degenerate
    return planted(M, rng, active=act, n_degenerate=k, name=f"degenerate(n={n}, k={k})").problem


def block_cycling() -> LCP:
    r"""A 4 x 4 P-matrix LCP on which the paper's block rule cycles.

    ``M`` is non-symmetric with positive definite symmetric part (smallest
    eigenvalue of ``M + M'`` about 1.99), so a P-matrix with a unique
    solution, yet reversing every mis-specified zone from the default start
    visits the same three branch choices forever (found by a seeded search
    over :func:`pd_nonsym_matrix` and rounded to one decimal). The test case
    for the safeguard of :class:`~binlin.engine.policies.SafeguardedBlockPolicy`.
    """
    M = [
        [1.7, -2.2, -11.4, 5.5],
        [2.1, 1.9, 7.0, 2.8],
        [10.1, -7.7, 1.9, 1.8],
        [-4.7, -4.0, -1.7, 1.8],
    ]
    return LCP(M, [-1.1, 0.4, 0.8, -1.0], name="block_cycling")


#: random families by name: ``FAMILIES[name](n, rng) -> LCP``
FAMILIES: dict[str, Callable[[int, np.random.Generator], LCP]] = {
    "spd": random_spd,
    "p_pd_nonsym": random_p_pd_nonsym,
    "p_triangular": random_p_triangular,
    "p_hidden_minkowski": random_p_hidden_minkowski,
    "bordered_contact": bordered_contact,
    "degenerate": degenerate,
}
