r"""The truss LCPs: the box MLCP in member forces and Maier's LCP in plastic
multipliers.

Notation (``m`` members, ``d`` free degrees of freedom; see
``docs/plasticity.md``):

* ``C`` (``m x d``), the compatibility matrix: member elongations
  ``e = C u`` from nodal displacements ``u``; its transpose is the
  equilibrium matrix, ``C' Q = P`` for member forces ``Q`` (tension
  positive) and nodal loads ``P``;
* ``F = diag(L / (E A))``, the member flexibility; ``e = F Q + p`` with
  ``p`` the plastic elongation;
* ``r = sigma_y A``, the yield forces; ``H = diag(h A / L)``, the linear
  hardening of each member (``h`` the plastic modulus, stress per unit
  plastic strain): a yielding member carries ``|Q| = r + H |p|``.

**Box MLCP** (three-branch zones, the default). Unknowns
``z = (zeta, u)``: per member ``zeta = Q - H p``, which lies in
``[-r, r]`` (a bar) or ``(-inf, r]`` (a wire), and the free displacements.
With ``G = (I + F H)^{-1}`` (diagonal; ``G = I`` without hardening),

.. math::

    M = \begin{bmatrix} G F & -G C \\ -C' G & -C' H G C \end{bmatrix},
    \qquad q = \begin{bmatrix} 0 \\ \alpha P \end{bmatrix},

``w_zeta = -p`` (so ``zeta = r`` where ``p > 0``, ``zeta = -r`` where
``p < 0``, interior where ``p = 0``: the three branches of a bar) and
``w_u = alpha P - C' Q = 0`` (equilibrium, the free rows). ``M`` is
symmetric; without hardening it is the KKT matrix of the complementary
energy QP ``min 1/2 Q'FQ`` subject to ``C'Q = alpha P``, ``-r <= Q <= r``.
It needs no redundancy, so statically determinate trusses work unchanged.

**Multiplier LCP** (Maier's holonomic form, two one-sided rows per bar).
Yield modes ``k`` with unit normals ``N`` (``m x k``: ``+1`` for tension of
member ``i``, ``-1`` for its compression), ``p = N lambda``,
``lambda >= 0``, yield margins ``phi = r_k + H_k lambda_k - N'Q >= 0``,
``phi' lambda = 0``. The displacements are eliminated with the elastic
stiffness ``K = C' F^{-1} C``:

.. math::

    Q = Q_E - Z p, \qquad Q_E = F^{-1} C K^{-1} P, \qquad
    Z = F^{-1} - F^{-1} C K^{-1} C' F^{-1},

``Z`` the (positive semidefinite) self-stress matrix: the residual forces
caused by a unit plastic elongation; ``Z = 0`` for a statically determinate
truss. Then ``phi = M lambda + q`` with

.. math::

    M = H + N' Z N, \qquad q = r - \alpha N' Q_E,

symmetric positive semidefinite, the optimality system of
``min 1/2 lambda'M lambda + q'lambda`` over ``lambda >= 0``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ProblemError
from ..operators import AbstractOperator, as_operator
from ..problem import LCP

__all__ = [
    "BoxForm",
    "MultiplierForm",
    "box_form",
    "multiplier_form",
    "checked_load",
    "FORMULATIONS",
]

FORMULATIONS = ("box", "multiplier")


@dataclass(frozen=True, eq=False)
class BoxForm:
    """The box MLCP of a truss at unit load factor, in scaled units
    (``q_load`` is the part proportional to the load factor).

    Forces are measured in ``force_scale`` (the largest yield force) and
    elongations and displacements in ``length_scale`` (the largest yield
    elongation ``F r``): ``z = (zeta / force_scale, u / length_scale)``,
    ``w = (-p / length_scale, (alpha P - C'Q) / force_scale)``. The scaled
    ``M`` stays symmetric, and its blocks are of order one, so its
    condition number reflects the structure rather than the units (in SI
    units ``F`` is ``1e-8`` m/N beside ``C`` of order one).

    Attributes
    ----------
    M : ndarray or scipy.sparse.csc_matrix, shape (m + d, m + d)
        The scaled symmetric matrix; sparse from ``SPARSE_FROM = 128`` rows
        (below it dense blocks are gathered faster).
    q_load : ndarray, shape (m + d,)
        ``q`` at unit load factor: ``(0, P / force_scale)``.
    lower, upper : ndarray, shape (m + d,)
        The bounds of ``zeta / force_scale``: ``-r`` (a bar) or ``-inf`` (a
        wire) and ``r``, in ``force_scale``; infinite on the displacement
        rows.
    free : ndarray of bool, shape (m + d,)
        The displacement rows (equilibrium, the equality rows).
    m : int
        Members: the first ``m`` rows.
    force_scale : float
        The largest yield force (N).
    length_scale : float
        The largest yield elongation ``F r`` (m).
    operator : AbstractOperator
        ``M``, wrapped once for every solve.
    """

    M: np.ndarray | sp.csc_matrix
    q_load: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    free: np.ndarray
    m: int
    force_scale: float
    length_scale: float

    @cached_property
    def operator(self) -> AbstractOperator:
        """``M`` as an operator, built (and its symmetry checked) once: the
        engine's solves at every load factor and the load path's events
        all use it."""
        return as_operator(self.M, symmetric=True)

    def problem(self, factor: float = 1.0, name: str = "") -> LCP:
        """The scaled MLCP at load factor ``factor``.

        Parameters
        ----------
        factor : float
            Load factor ``alpha`` (default 1).
        name : str
            The problem's label.

        Returns
        -------
        LCP

        Raises
        ------
        ParameterError
            For a ``factor`` that is not a finite non-negative number.
        """
        return LCP(
            self.operator,
            _factor(factor) * self.q_load,
            free=self.free,
            lower=self.lower,
            upper=self.upper,
            symmetric=True,
            name=name,
        )

    def recover(
        self, truss, z: np.ndarray, w: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Member forces, plastic elongations, free displacements from the
        MLCP pair (``p = -w_zeta``, ``Q = zeta + H p``), in the truss's units.

        Parameters
        ----------
        truss : Truss
            The truss this form was built from.
        z, w : array_like, shape (n,)
            A solution pair of :meth:`problem`.

        Returns
        -------
        Q, p, u : ndarray
            Member forces, plastic elongations and free displacements.

        Raises
        ------
        ProblemError
            If ``truss`` is not a Truss of this form's members and free
            degrees of freedom, or ``z`` or ``w`` is not a finite vector of
            its ``n`` rows.
        """
        m, sQ, se = self.m, self.force_scale, self.length_scale
        n = self.q_load.size
        truss = _own_truss(truss, m, n - m)
        z, w = _rows(z, n, "z", "LCP row"), _rows(w, n, "w", "LCP row")
        p = -se * w[:m]
        return sQ * z[:m] + truss.hardening_stiffness * p, p, se * z[m:]


@dataclass(frozen=True, eq=False)
class MultiplierForm:
    """Maier's LCP in plastic multipliers at unit load factor, in the truss's
    units: ``phi = M lambda + r - alpha NQ`` for ``k`` yield modes.

    Attributes
    ----------
    M : ndarray, shape (k, k)
        ``H + N' Z N``, symmetric positive semidefinite.
    r : ndarray, shape (k,)
        The yield force of each mode's member (N).
    NQ : ndarray, shape (k,)
        ``N' Q_E``: each mode's share of the elastic forces at unit load.
    N : ndarray, shape (m, k)
        The yield normals: ``+1`` for tension of a member, ``-1`` for its
        compression (bars only).
    Z : ndarray, shape (m, m)
        The self-stress matrix: member forces per unit plastic elongation
        (``0`` for a statically determinate truss).
    Q_E : ndarray, shape (m,)
        The elastic member forces at unit load factor (N).
    u_E : ndarray, shape (d,)
        The elastic displacements of the free degrees of freedom at unit
        load factor (m).
    """

    M: np.ndarray
    r: np.ndarray
    NQ: np.ndarray
    N: np.ndarray
    Z: np.ndarray
    Q_E: np.ndarray
    u_E: np.ndarray

    def problem(self, factor: float = 1.0, name: str = "") -> LCP:
        """The LCP at load factor ``factor``.

        Parameters
        ----------
        factor : float
            Load factor ``alpha`` (default 1).
        name : str
            The problem's label.

        Returns
        -------
        LCP

        Raises
        ------
        ParameterError
            For a ``factor`` that is not a finite non-negative number.
        """
        return LCP(self.M, self.r - _factor(factor) * self.NQ, symmetric=True, name=name)

    def recover(
        self, truss, z: np.ndarray, factor: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Member forces, plastic elongations, free displacements from the
        plastic multipliers ``lambda`` (``p = N lambda``), in the truss's units.

        Parameters
        ----------
        truss : Truss
            The truss this form was built from.
        z : array_like, shape (k,)
            The multipliers, a solution of :meth:`problem`.
        factor : float
            The load factor of that problem, finite and non-negative.

        Returns
        -------
        Q, p, u : ndarray
            Member forces, plastic elongations and free displacements.

        Raises
        ------
        ProblemError
            If ``truss`` is not a Truss of this form's members and free
            degrees of freedom, or ``z`` is not a finite vector of its ``k``
            yield modes.
        ParameterError
            For a ``factor`` that is not a finite non-negative number.
        """
        truss = _own_truss(truss, self.N.shape[0], self.u_E.size)
        z = _rows(z, self.N.shape[1], "z", "yield mode")
        factor = _factor(factor)
        p = self.N @ z
        Q = factor * self.Q_E - self.Z @ p
        # u = K^{-1} (alpha P + C' F^{-1} p): the plastic elongation as an imposed strain
        u = factor * self.u_E + truss.stiffness_solve(truss.C.T @ (p / truss.flexibility))
        return Q, p, u


#: rows (members + free dofs) from which the box form's M is kept sparse:
#: below, scipy's sparse indexing costs more than the dense blocks it saves
#: (the load paths of the tests' trusses of 5 to 30 rows took 3 times as
#: long with a sparse M; a wire net of 160 rows a third, 504 rows a fifth)
SPARSE_FROM = 128


def checked_load(truss: Any, P: Any) -> np.ndarray:
    """``P`` as a float vector of finite loads, one per free degree of
    freedom of ``truss`` (a :class:`~binlin.plasticity.Truss`).

    Raises
    ------
    ProblemError
        If ``truss`` is not a Truss, or ``P`` cannot be read as numbers, is
        not a vector of the truss's number of free degrees of freedom or
        has NaN or infinite entries.
    """
    truss = _own_truss(truss)
    return _rows(P, truss.free_dofs.size, "P", "free degree of freedom")


# the validators are truss.py's, imported when called: truss.py imports this module


def _own_truss(truss: Any, members: int | None = None, dofs: int | None = None) -> Any:
    """``truss``, checked to be a Truss (of ``members`` members and
    ``dofs`` free degrees of freedom, where given: the truss of a form)."""
    from .truss import Truss

    if not isinstance(truss, Truss):
        raise ProblemError(f"truss: must be a binlin.plasticity.Truss, got {type(truss).__name__}")
    if members is not None and (truss.n_members, truss.free_dofs.size) != (members, dofs):
        raise ProblemError(
            f"truss: has {truss.n_members} members and {truss.free_dofs.size} free degrees of "
            f"freedom; this form is of a truss of {members} and {dofs}"
        )
    return truss


def _rows(x: Any, n: int, name: str, per: str) -> np.ndarray:
    """``x`` as a finite vector of ``n`` entries, one per ``per``."""
    from .truss import _rows

    return _rows(x, n, name, per)


def _factor(factor: Any) -> float:
    """``factor`` as a load factor, checked as :meth:`Truss.solve` checks it."""
    from .truss import Truss

    return Truss._factor(factor)


def box_form(truss: Any, P: Any) -> BoxForm:
    """The box MLCP (see the module docstring) for free-dof loads ``P``,
    scaled as :class:`BoxForm` describes.

    Parameters
    ----------
    truss : Truss
    P : array_like, shape (d,)
        Finite loads on the ``d`` free degrees of freedom
        (:meth:`Truss.load_vector <binlin.plasticity.Truss.load_vector>`).

    Returns
    -------
    BoxForm

    Raises
    ------
    ProblemError
        If ``truss`` is not a Truss or ``P`` is not a finite vector of its
        free degrees of freedom.
    """
    P = checked_load(truss, P)
    C, f, h = truss.C, truss.flexibility, truss.hardening_stiffness
    m, d = C.shape
    r = truss.yield_force
    sQ = float(r.max())
    se = float((f * r).max())
    g = 1.0 / (1.0 + f * h)
    # sparse: a member's row of C has the 2 or 3 dofs of its two nodes, so a
    # truss of thousands of members is factorised by the engine's sparse
    # LU and not as a dense block of members + dofs rows
    Cs = sp.csc_matrix(C)
    GC = sp.diags(g) @ Cs
    M = sp.bmat(
        [
            [sp.diags(g * f * (sQ / se)), -GC],
            [-GC.T, -(se / sQ) * (Cs.T @ sp.diags(h * g) @ Cs)],
        ],
        format="csc",
    )
    M = sp.csc_matrix(0.5 * (M + M.T))  # exact symmetry (the blocks are symmetric up to rounding)
    M.eliminate_zeros()
    if M.shape[0] < SPARSE_FROM:
        M = M.toarray()  # a small truss: dense blocks are gathered faster
    lower = np.concatenate([np.where(truss.two_sided, -r / sQ, -np.inf), np.full(d, -np.inf)])
    upper = np.concatenate([r / sQ, np.full(d, np.inf)])
    free = np.concatenate([np.zeros(m, dtype=bool), np.ones(d, dtype=bool)])
    q_load = np.concatenate([np.zeros(m), P / sQ])
    return BoxForm(M, q_load, lower, upper, free, m, sQ, se)


def multiplier_form(truss: Any, P: Any) -> MultiplierForm:
    """Maier's LCP (see the module docstring) for free-dof loads ``P``.

    Dense: the self-stress matrix ``Z`` couples every pair of members of a
    redundant truss.

    Parameters
    ----------
    truss : Truss
    P : array_like, shape (d,)
        Finite loads on the ``d`` free degrees of freedom
        (:meth:`Truss.load_vector <binlin.plasticity.Truss.load_vector>`).

    Returns
    -------
    MultiplierForm

    Raises
    ------
    ProblemError
        If ``truss`` is not a Truss or ``P`` is not a finite vector of its
        free degrees of freedom.
    """
    P = checked_load(truss, P)
    C, f = truss.C, truss.flexibility
    N = truss.yield_normals
    u_E = truss.stiffness_solve(P)
    Q_E = (C @ u_E) / f
    # Z = F^-1 - F^-1 C K^-1 C' F^-1, column by column through the factorised K
    Finv_C = C / f[:, None]
    Z = np.diag(1.0 / f) - Finv_C @ truss.stiffness_solve(Finv_C.T)
    Z = 0.5 * (Z + Z.T)
    mode_member = np.abs(N).argmax(axis=0)
    H = np.diag(truss.hardening_stiffness[mode_member])
    M = H + N.T @ Z @ N
    M = 0.5 * (M + M.T)
    r = truss.yield_force[mode_member]
    return MultiplierForm(M, r, N.T @ Q_E, N, Z, Q_E, u_E)
