r"""A factorisation of the active block ``M(A, A)`` that follows a changing
active set by block (capacitance) updates.

The paper's storage matrix (section 4.2, eqs. 23-25) does work in proportion
to the zones that change, but on an ``n x n`` array. This module does the
same with a factorisation of an active block only, which is what a direct
method cannot do without (the *oracle* of issue 7: one factorisation of the
final active block).

A *base* set ``B`` (the active zones at the last refactorisation) is
factorised once, ``M(B, B) = U' U`` (Cholesky, when ``M`` is symmetric and
the block positive definite; otherwise ``P L U``). The current active set
``A`` differs from ``B`` by zones that *entered* (``E = A \ B``) and zones
that *left* (``R = B \ A``). Rather than refactorising ``M(A, A)``, solve the
augmented system

.. math::

    \begin{bmatrix} M_{BB} & M_{BE} & \alpha P_R' \\
                    M_{EB} & M_{EE} & 0 \\
                    \alpha P_R & 0 & 0 \end{bmatrix}
    \begin{Bmatrix} z_B \\ z_E \\ \lambda \end{Bmatrix}
    = \begin{Bmatrix} r_B \\ r_E \\ 0 \end{Bmatrix},

whose last rows force ``z_R = 0`` (``P_R`` selects ``R`` inside ``B``;
``alpha`` is a scale equal to the mean diagonal of ``M_BB`` so that the
multiplier rows are on the scale of ``M``); its solution restricted to ``A``
solves ``M(A, A) z_A = r_A``, and it is non-singular exactly when ``M(A, A)``
is. Eliminating ``z_B`` with the base factor leaves the small *capacitance*
(Schur complement) system of order ``c = |E| + |R|``,

.. math::

    S x = \begin{Bmatrix} r_E \\ 0 \end{Bmatrix} - V M_{BB}^{-1} r_B, \qquad
    S = \begin{bmatrix} M_{EE} & 0 \\ 0 & 0 \end{bmatrix} - V M_{BB}^{-1} Y,

with ``Y = [M_BE, alpha P_R']`` and ``V = [M_EB; alpha P_R]``, then
``z_B = M_BB^{-1} (r_B - Y x)``. For Cholesky, ``V = Y'`` and, with
``G = U^{-T} Y``, ``S = D - G' G`` (one triangular solve per changed column,
BLAS-3 over all of them). A zone that changes contributes one column to
``G`` once; when it changes back it is dropped. When the change set grows so
that the update costs more than refactorising, the base is refactorised at
the current active set.

Equality rows of the bordered contact form (eq. 9) are never in the base when
the base is a Cholesky factor: they are permanent members of ``E``, which is
the analytic elimination of the equality row (one extra solve with the border
vector ``1``) and keeps the base symmetric positive definite.
"""

from __future__ import annotations

import numpy as np

from ..operators import GATHER_PIECE
from . import blas
from .kernel import SingularBlock
from .linalg import RCOND_MIN, Factor, cancels, factorize

__all__ = ["ActiveSetFactor"]

#: refactorise when the predicted work of an update exceeds this fraction of
#: a fresh factorisation's (a larger change set also slows every later solve)
REFACTOR_FRACTION = 0.5
#: a Cholesky base is refactorised when the capacitance system (zones that
#: left from deep inside the base) grows beyond this share of the base
CAPACITANCE_SHARE = 0.25


def _cholesky_in_place(C: np.ndarray, anorm: float, diag: np.ndarray) -> float:
    r"""Cholesky factor of the symmetric block ``C`` (a view of the factor's
    buffer; upper triangle read and overwritten) and its reciprocal
    condition judged against ``anorm`` (the 1-norm of the block, or of the
    terms it is the difference of if larger); 0 if it is not (numerically)
    positive definite: the caller compares the value with ``RCOND_MIN``.

    ``C`` is the Schur complement of the zones appended to a base, so its own
    condition says nothing of the whole block's: one zone appended to a base
    that spans the range of a singular ``M`` gives a well-conditioned
    ``1 x 1`` rounding error. So each pivot is also compared with its zone's
    diagonal entry of ``M`` (``diag``): with ``D`` the diagonal of the whole
    block, the block ``D^{-1/2} M_AA D^{-1/2}`` (unit diagonal) has least
    eigenvalue at most ``u_jj^2 / M_jj`` (interlacing: ``u_jj^2`` is at
    least the least eigenvalue of the leading block it closes), so a ratio
    below ``RCOND_MIN`` marks the block singular, whatever the units of
    the rows."""
    if not (np.isfinite(anorm) and anorm > 0.0):
        return 0.0
    if blas.potrf(C) != 0:
        return 0.0
    if cancels(np.diagonal(C) ** 2, diag):
        return 0.0
    return blas.pocon(C, anorm)


class ActiveSetFactor:
    """Solves ``M(A, A) x = r`` for a changing active set ``A``.

    Parameters
    ----------
    operator : AbstractOperator
        ``M``; only blocks of it are requested.
    symmetric : bool
        Whether ``M`` is symmetric (the base is then tried by Cholesky).
    free : ndarray of bool
        Equality rows (always active); kept out of a Cholesky base.

    Notes
    -----
    :meth:`reset` factorises at an active set; :meth:`update` moves to a new
    one (block append, capacitance update, or a refactorisation when that is
    predicted to be cheaper); :meth:`solve` solves with the current one.
    ``refactorizations``, ``appends`` and ``updates`` count what happened
    (the benchmark's profile reports them).
    """

    def __init__(self, operator, symmetric: bool, free: np.ndarray) -> None:
        self.op = operator
        self.symmetric = bool(symmetric)
        self.free = np.asarray(free, dtype=bool)
        self.n = self.op.n
        self.active = np.zeros(self.n, dtype=bool)
        self.refactorizations = self.appends = self.updates = 0
        self._valid = False  # False until a reset succeeds (and after one fails)
        #: ordering key of the zones in a Cholesky base (smallest first): the
        #: kernel sets it to ``q``, so the zones most surely active (deepest
        #: in contact) come first and those at the edges of the active set,
        #: which are the ones that change, come last
        self.priority: np.ndarray | None = None
        #: whether the zones' block of the last reset of a symmetric ``M`` was
        #: positive definite (False: ``M`` is not P); None before one
        self.zones_definite: bool | None = None
        self._diag: np.ndarray | None = None
        #: columns of ``U^{-T} P'`` for single zones, kept for
        #: :meth:`inverse_block` until the active set changes: (column of
        #: each zone or -1, first row held, the rows from there)
        self._unit: tuple[np.ndarray, int, np.ndarray] | None = None
        self._in_base = np.zeros(self.n, dtype=bool)
        self._pos = np.full(self.n, -1, dtype=np.int64)
        #: the Cholesky factor is the leading ``k x k`` block of this
        #: Fortran-ordered buffer (upper triangle; the rest is scratch), with
        #: room for more zones: appends factorise in place, solves read the
        #: block where it is (:mod:`binlin.engine.blas`)
        self._U = np.zeros((0, 0), order="F")
        self._set_base("cholesky", np.empty(0, np.int64), None)

    # -- state --------------------------------------------------------------
    @property
    def fresh(self) -> bool:
        """True if the factor is of the current active block itself (only the
        equality rows kept out of a Cholesky base are in the capacitance)."""
        return bool(np.all(self.free[self._chg]))

    @property
    def diagonal(self) -> np.ndarray:
        """The diagonal of ``M`` (asked of the operator once)."""
        if self._diag is None:
            self._diag = self.op.diagonal()
        return self._diag

    @property
    def change_size(self) -> int:
        """Order ``c`` of the capacitance system."""
        return int(self._chg.size)

    def _set_base(self, kind: str, base: np.ndarray, lu) -> None:
        """Start from the base ``base``: an LU factor ``lu`` of its block, or
        (``"cholesky"``) an empty base that the caller extends."""
        self._kind = kind
        if kind == "cholesky":
            d = self.diagonal[base]
        else:
            self._lu = lu
            self._U = np.zeros((0, 0), order="F")  # give the buffer back
            d = np.abs(np.diag(lu.lu)) if lu.kind == "lu" else np.empty(0)
            if d.size and lu.scaling is not None:
                d = d / lu.scaling[1]  # an equilibrated LU's pivots, in the columns' units
        self._alpha = float(d.mean()) if d.size else 1.0
        #: the base block's reciprocal condition, estimated: exact for an LU
        #: base and for a Cholesky base factorised at once or judged whole
        #: (:meth:`_rcond_bound`), else the least of its appended pieces'
        #: (each on the scale of what it cancelled); appends and the
        #: capacitance system are judged on it
        self._rcond = lu.rcond if kind == "lu" else 1.0
        self._base = base
        self._in_base[:] = False
        self._in_base[base] = True
        self._pos[:] = -1
        self._pos[base] = np.arange(base.size)
        self._chg = np.empty(0, np.int64)
        self._fw_valid = 0  # leading entries of the cached forward solve still valid
        self._cut: tuple[np.ndarray, np.ndarray] | None = None  # (survivors of a cut, their X)
        self._fw_rhs = self._fw = np.empty(0)
        self._G = np.zeros((base.size, 0), order="F")
        #: ``G'G`` of a Cholesky base, kept up to date as ``G`` gains rows
        #: and columns (rebuilding it costs ``c^2 k`` at every update)
        self._GtG = np.zeros((0, 0))
        self._V = np.zeros((0, base.size))
        self._S_lu: Factor | None = None

    # -- factorisations -----------------------------------------------------
    def reset(self, active: np.ndarray) -> None:
        """Refactorise at ``active`` (a bool mask): the base becomes the
        active set (without its equality rows if Cholesky succeeds).

        Raises
        ------
        SingularBlock
            If ``M(A, A)`` is (numerically) singular, as a fresh
            :func:`~binlin.engine.linalg.factorize` of the block would.
        """
        self.active = np.array(active, dtype=bool)
        self._unit = None
        self.refactorizations += 1
        self._valid = False
        if self.symmetric:
            self._set_base("cholesky", np.empty(0, np.int64), None)
            base = self._ordered(np.flatnonzero(self.active & ~self.free))
            definite = base.size == 0 or self._extend(base)
            if base.size:
                self.zones_definite = definite
            if definite:
                # scale of the multiplier rows: the mean of diag(M_BB)
                self._alpha = float(self.diagonal[base].mean()) if base.size else 1.0
                if self._sync():
                    self._valid = True
                    return
        # non-symmetric, not positive definite, or the bordered capacitance is
        # singular: one LU of the whole active block, which is exactly the
        # plain kernel's factorisation and singularity test
        base = np.flatnonzero(self.active)
        try:
            lu = factorize(self.op.block(base, base), symmetric=False)
        except SingularBlock as exc:
            raise exc.located(base) from None
        self._set_base("lu", base, lu)
        self._sync()  # the change set is empty: nothing can fail
        self._valid = True

    def _extend(self, E: np.ndarray) -> bool:
        r"""Append the zones ``E`` to a Cholesky base by block Cholesky,

        .. math::

            M_{B \cup E} = \begin{bmatrix} U' & 0 \\ X' & U_{22}' \end{bmatrix}
                           \begin{bmatrix} U & X \\ 0 & U_{22} \end{bmatrix},
            \quad X = U^{-T} M_{BE},\quad U_{22}' U_{22} = M_{EE} - X' X,

        and extend the capacitance columns ``G = U^{-T} Y`` with the new rows
        ``U_22^{-T} (Y_E - X' G)``. Everything is computed where it is
        stored, in the columns ``k0:k`` of the buffer. False if the extended
        block is not positive definite (the caller refactorises; the base
        is unchanged)."""
        B, k0 = self._base, self._base.size
        k = k0 + E.size
        U = self._reserve(k)
        X = U[:k0, k0:k]
        todo: np.ndarray | None = None
        if self._cut is not None and self._cut[1].shape[0] == k0 and k0:
            # zones cut off with the rows after a leaving zone: their columns
            # X = U^{-T} M(B, e) are the old factor's, unchanged above the cut
            loc = np.full(self.n, -1, dtype=np.int64)
            loc[self._cut[0]] = np.arange(self._cut[0].size)
            j = loc[E]
            known = j >= 0
            X[:, known] = self._cut[1][:, j[known]]
            todo = ~known
        self._cut = None
        if todo is None:
            if k0:
                self._put_block(X, B, E)
                blas.trsm(U[:k0, :k0], X, trans=True)
        elif todo.any():
            X[:, todo] = self._trs(self._sym_block(B, E[todo]), trans=1)
        C = U[k0:k, k0:k]
        self._put_block(C, E, E)
        terms = 0.0
        if k0:
            # 1-norm of |M_EE| + |X'| |X|, the scale of what the Schur
            # complement cancels (its condition is judged on it)
            aX = np.abs(X)
            terms = float((np.abs(C).sum(axis=0) + aX.sum(axis=1) @ aX).max(initial=0.0))
            blas.syrk(C, X)  # the Schur complement M_EE - X'X, upper triangle
        # the piece is judged against what it cancels; and since X carries
        # the base's forward error (on an ill-conditioned base, the Schur
        # complement of a zone that makes the block singular is that error,
        # far above rounding on any scale of its own), the piece's condition
        # times the base's must clear the threshold too, or the whole block
        # is judged by the plain test (five triangular solves with the whole
        # factor: only when the cheap bound cannot decide, as on the fine
        # grids of large contact problems)
        rcond = _cholesky_in_place(C, max(blas.lansy(C), terms), self.diagonal[E])
        if 0.0 < rcond < RCOND_MIN:
            rcond = max(rcond, self._scaled_piece_rcond(C, E, X if k0 else None))
        if not rcond >= RCOND_MIN:
            return False
        if rcond * self._rcond >= RCOND_MIN:
            self._rcond = min(self._rcond, rcond)
        else:
            zones = np.concatenate([B, E])
            whole = self._rcond_bound(U[:k, :k], zones)
            if not whole >= RCOND_MIN:
                whole = self._rcond_bound(U[:k, :k], zones, scaled=True)
            if not whole >= RCOND_MIN:
                return False
            self._rcond = whole
        chg, G = self._chg, self._G
        if chg.size:
            YE = np.zeros((E.size, chg.size))
            ent = ~self._in_base[chg]
            if ent.any():
                YE[:, ent] = self.op.block(E, chg[ent])
            GE = np.asfortranarray(YE - X.T @ G)
            blas.trsm(C, GE, trans=True)
            G = np.vstack([G, GE])
            self._GtG = self._GtG + GE.T @ GE
        self._base = np.concatenate([B, E])
        self._in_base[E] = True
        self._pos[E] = k0 + np.arange(E.size)
        self._G = np.asfortranarray(G) if chg.size else np.zeros((self._base.size, 0), order="F")
        self.appends += 1
        return True

    def _scaled_piece_rcond(self, U22: np.ndarray, E: np.ndarray, X: np.ndarray | None) -> float:
        r"""The reciprocal condition of an appended piece judged, as
        :class:`~binlin.engine.linalg.Factor` judges a block that fails
        unscaled, in the units of a unit diagonal: with
        ``D = diag(M_EE)^{-1/2}``, the Schur complement ``D S D`` has the
        factor ``U_22 D`` and is the difference of
        ``D (|M_EE| + |X|' |X|) D`` (``X = U^{-T} M_BE``). Only for a piece
        that fails unscaled (its block of ``M`` is gathered again)."""
        s = 1.0 / np.sqrt(self.diagonal[E])
        terms = s @ np.abs(self._sym_block(E, E))
        if X is not None:
            aX = np.abs(X)
            terms = terms + (aX @ s) @ aX
        anorm = float((terms * s).max(initial=0.0))
        if not (np.isfinite(anorm) and anorm > 0.0):
            return 0.0
        return blas.pocon(np.asfortranarray(U22 * s), anorm)

    def _rcond_bound(self, U: np.ndarray, zones: np.ndarray, scaled: bool = False) -> float:
        r"""A lower bound on the reciprocal condition ``1 / (||M_ZZ||_1
        ||M_ZZ^{-1}||_1)`` of the whole block ``M(Z, Z) = U'U`` of the
        base ``Z``, exact where it decides (0 below ``RCOND_MIN``): the
        plain kernel's test; with ``scaled``, of ``D M_ZZ D`` (factor
        ``U D``), ``D = diag(M_ZZ)^{-1/2}``, as
        :class:`~binlin.engine.linalg.Factor` judges a block that fails
        unscaled.

        ``||M_ZZ^{-1}||_1`` is estimated from ``U`` (O(k^2)); ``||M_ZZ||_1``
        lies between ``max_j M_jj`` and ``max_j \sqrt{M_jj} \sum_i
        \sqrt{M_ii}`` (the block is positive definite; 1 and ``k`` scaled),
        and is computed (a gather of the block) only when the test falls
        between the two."""
        d = self.diagonal[zones]
        s = 1.0 / np.sqrt(d) if scaled else None
        ainv = blas.pocon(U if s is None else np.asfortranarray(U * s), 1.0)  # 1 / ||M_ZZ^{-1}||_1
        if s is not None:
            d = np.ones(zones.size)
        if not ainv >= RCOND_MIN * float(d.max()):
            return 0.0
        r = np.sqrt(d)
        hi = float(r.max() * r.sum())
        if ainv >= RCOND_MIN * hi:
            return ainv / hi
        anorm = 0.0
        step = max(1, GATHER_PIECE // max(zones.size, 1))
        for i in range(0, zones.size, step):
            piece = np.abs(self.op.block(zones[i : i + step], zones))
            if s is not None:
                piece *= s[i : i + step, None] * s
            anorm = max(anorm, float(piece.sum(axis=1).max()))
        return ainv / anorm if ainv >= RCOND_MIN * anorm else 0.0

    def _truncate(self, p: int) -> None:
        """Keep the leading ``p`` zones of a Cholesky base: the leading block
        of ``U`` is the factor of the leading block of ``M``, so this costs
        nothing but keeping the cut columns of the survivors (the active
        zones cut off are appended again by the caller, which then gives
        back the buffer's memory if the base is much smaller than it)."""
        cut = self._base[p:]
        self._drop(self._pos[self._chg] >= p)  # zones that left are no longer in the base
        U = self._U
        survivors = self.active[cut]
        self._cut = (cut[survivors], U[:p, p + np.flatnonzero(survivors)].copy(order="F"))
        self._G = np.asfortranarray(self._G[:p])
        self._GtG = self._G.T @ self._G  # rows removed: rebuilt, not downdated
        self._fw_valid = min(self._fw_valid, p)
        self._base = self._base[:p]
        self._in_base[cut] = False
        self._pos[cut] = -1

    def _sym_block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``M(rows, cols)`` of a symmetric ``M`` as a Fortran-ordered view,
        gathered as ``M(cols, rows)'``: copied into the factor's column-major
        storage contiguously (the operators return C-ordered blocks)."""
        return self.op.block(cols, rows).T

    def _put_block(self, dest: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> None:
        """``dest[...] = M(rows, cols)`` for a symmetric ``M``, gathered as
        :meth:`_sym_block` does, a piece of about
        :data:`~binlin.operators.GATHER_PIECE` entries of ``M``'s rows at a
        time (temporaries the allocator recycles)."""
        step = max(1, GATHER_PIECE // max(self.n, 1))
        for s in range(0, cols.size, step):
            dest[:, s : s + step] = self._sym_block(rows, cols[s : s + step])

    def _ordered(self, zones: np.ndarray) -> np.ndarray:
        if self.priority is None or zones.size < 2:
            return zones
        return zones[np.argsort(self.priority[zones], kind="stable")]

    def _update_cholesky(self, active: np.ndarray) -> bool:
        """Zones that enter are appended to the factor (block Cholesky).
        Zones that leave are either cut off with everything after them
        (:meth:`_truncate`, the survivors appended again: the cost of the
        trailing part of a factorisation) or kept in the base with a
        capacitance column (one triangular solve each), whichever is
        predicted to cost less: the update's whole work for each choice
        (the entering zones' ``X``, the Schur complement of the appended
        block and its factor, the new rows that every append adds to the
        capacitance columns kept, the new columns). False if a
        refactorisation is needed."""
        k0, inb = self._base.size, self._in_base
        left = np.flatnonzero(inb & ~active)
        p_left = np.sort(self._pos[left])
        if p_left.size:
            p_col = np.sort(self._pos[self._chg[inb[self._chg]]])  # zones with a column
            has_col = np.zeros(k0, dtype=bool)
            has_col[p_col] = True
            new_before = np.concatenate(
                [[0], np.cumsum(~has_col[p_left])]
            )  # columns needed below p_j
            j = np.arange(p_left.size)
            tail = (k0 - p_left) - (p_left.size - j)  # active zones cut off at p_j, appended again
            enter = float(np.count_nonzero(active & ~inb & ~self.free))
            # the update's work for a base of b zones kept, m appended (the
            # entering zones, and after a cut its survivors, whose X is
            # known), c columns kept and `new` columns added
            b = np.append(p_left, k0).astype(float)
            m = enter + np.append(tail, 0).astype(float)
            c = np.append(np.searchsorted(p_col, p_left), p_col.size).astype(float)
            cost = (
                enter * b**2  # X of the entering zones
                + m**2 * b  # Schur complement
                + m**3 / 3.0
                + m * c * b  # the kept columns' new rows: Y_E - X'G
                + new_before * (b + m) ** 2  # a column for each zone that left above the cut
            )
            best = int(np.argmin(cost))
            if best < p_left.size:
                self._truncate(int(p_left[best]))
        # the zones that entered, and the survivors of a cut
        E = self._ordered(np.flatnonzero(active & ~self._in_base & ~self.free))
        if E.size and not self._extend(E):
            return False
        k = self._base.size
        if self._U.shape[0] > 2 * k + 64:  # mostly unused after a cut: give the memory back
            self._U = self._resized(k, k)
        ok = self._sync()
        return ok and self.change_size <= max(16, CAPACITANCE_SHARE * self._base.size)

    # -- updates ------------------------------------------------------------
    def update(self, active: np.ndarray) -> None:
        """Move to the active set ``active`` (bool mask): with a Cholesky
        base by :meth:`_update_cholesky`; with an LU base by capacitance
        updates, or a refactorisation when that is predicted to be cheaper."""
        active = np.asarray(active, dtype=bool)
        self._unit = None
        if not self._valid:
            self.reset(active)
            return
        self.active = active.copy()
        k0, k = self._base.size, int(active.sum())
        if self._kind == "cholesky":
            self.updates += 1
            if not self._update_cholesky(active):
                self.reset(active)
            return
        want = np.flatnonzero(active ^ self._in_base)
        n_add = want.size - int(np.count_nonzero((active ^ self._in_base)[self._chg]))
        c = want.size
        cost_update = k0 * k0 * n_add + 2.0 * k0 * c * c + (2.0 / 3.0) * c**3
        if n_add and cost_update > REFACTOR_FRACTION * k**3 / 3.0:
            self.reset(active)
            return
        self.updates += 1
        if not self._sync():
            self.reset(active)

    def _drop(self, mask: np.ndarray) -> None:
        if mask.any():
            keep = ~mask
            self._chg = self._chg[keep]
            self._G = np.asfortranarray(self._G[:, keep])
            if self._kind == "lu":
                self._V = self._V[keep]
            else:
                k = np.flatnonzero(keep)
                self._GtG = self._GtG[k[:, None], k]

    def _sync(self) -> bool:
        """Bring the capacitance system to the current active set: drop the
        zones that are back in their base state, add columns for the new
        ones, rebuild and factorise ``S``. False if ``S`` is numerically
        singular (the caller refactorises, which gives the plain test)."""
        want = self.active ^ self._in_base
        self._drop(~want[self._chg])
        want[self._chg] = False  # already in the capacitance system
        add = np.flatnonzero(want)
        if add.size:
            self._add_columns(add)
        return self._factor_S()

    def _add_columns(self, add: np.ndarray) -> None:
        """Columns ``Y`` (and, for LU, rows ``V``) of the zones ``add``,
        solved with the base (one BLAS-3 triangular solve for all of them)."""
        base, k0 = self._base, self._base.size
        entered = ~self._in_base[add]
        left = np.flatnonzero(~entered)
        Y = np.zeros((k0, add.size), order="F")
        if k0 and entered.any():
            Y[:, entered] = (
                self._sym_block(base, add[entered])
                if self._kind == "cholesky"
                else self.op.block(base, add[entered])
            )
        Y[self._pos[add[left]], left] = self._alpha
        if self._kind == "cholesky":
            Y = self._trs(Y, trans=1) if k0 else Y
            cross = self._G.T @ Y
            self._GtG = np.block([[self._GtG, cross], [cross.T, Y.T @ Y]])
        else:
            V = np.zeros((add.size, k0))
            if k0 and entered.any():
                V[entered] = self.op.block(add[entered], base)
            V[left, self._pos[add[left]]] = self._alpha
            self._V = np.vstack([self._V, V])
            Y = self._lu.solve(Y) if k0 else Y
        self._G = np.asfortranarray(np.hstack([self._G, Y]))
        self._chg = np.concatenate([self._chg, add])

    def _factor_S(self) -> bool:
        """Factorise the capacitance matrix ``S``; False if it is
        numerically singular.

        The diagonal entry of each zone or equality row that entered must
        not cancel against the terms it is the difference of,
        ``|M_ii| + (|V| |G|)_ii`` (``(G'G)_ii`` for a Cholesky base;
        :func:`~binlin.engine.linalg.cancels`), and ``S``'s condition is
        judged against the 1-norm of all those terms, ``|S_0| + |V| |G|``
        (``|G'| |G|``), or its own if larger."""
        chg = self._chg
        if chg.size == 0:
            self._S_lu = None
            return True
        ent = ~self._in_base[chg]
        S = np.zeros((chg.size, chg.size))
        e = np.flatnonzero(ent)
        if e.size:
            S[e[:, None], e] = self.op.block(chg[e], chg[e])
        terms = np.abs(np.diagonal(S)[e])
        # S is judged on the scale of what it cancels, the 1-norm of
        # |S_0| + |G|'|G| (|S_0| + |V||G| for LU), not on its own: a
        # combination of the changed zones can cancel where no diagonal
        # entry does (a rank-deficient block of widely spread scales)
        cols = np.abs(S).sum(axis=0)
        if self._base.size:
            aG = np.abs(self._G)
            if self._kind == "cholesky":
                S -= self._GtG
                terms += np.diagonal(self._GtG)[e]
                lead = aG.sum(axis=1)
            else:
                aV = np.abs(self._V)
                S -= self._V @ self._G
                terms += np.einsum("ij,ji->i", aV[e], aG[:, e])
                lead = aV.sum(axis=0)
            cols += lead @ aG
        if cancels(np.diagonal(S)[e], terms):
            return False
        try:
            # ... and on the base's condition: G carries its forward error
            self._S_lu = factorize(S, anorm=float(cols.max()) / self._rcond)
        except SingularBlock:
            return False
        return True

    def _trs(self, b: np.ndarray, trans: int) -> np.ndarray:
        """``U^{-T} b`` (``trans=1``) or ``U^{-1} b`` for the base factor
        (a vector, or right-hand sides as columns), into a new array."""
        k0 = self._base.size
        x = np.array(b, dtype=np.float64, order="F")
        U = self._U[:k0, :k0]
        if x.ndim == 1:
            blas.trsv(U, x, trans=bool(trans))
        else:
            blas.trsm(U, x, trans=bool(trans))
        return x

    #: room left for zones to enter when the factor's buffer grows: a share of
    #: the base (the damped policy admits at most half the active set per
    #: step), so that a growing active set reallocates a few times at most
    GROWTH = 0.5

    def _resized(self, k: int, keep: int) -> np.ndarray:
        """A new buffer with room for ``k`` zones and more (at most the zones
        that can be in a Cholesky base: the equality rows never are), holding
        the leading ``keep x keep`` block of the current one."""
        limit = int(np.count_nonzero(~self.free))
        cap = max(k, min(limit, k + int(self.GROWTH * k) + 32))
        # not zeroed: only the factor's upper triangle is read, and every
        # other entry is written before it is read (a 30 MB np.zeros took
        # 2.3 ms of memset where the allocator hands back reused memory)
        U = np.empty((cap, cap), order="F")
        U[:keep, :keep] = self._U[:keep, :keep]
        return U

    def _reserve(self, k: int) -> np.ndarray:
        """The buffer, grown if needed to hold a factor of order ``k``."""
        if k > self._U.shape[0]:
            self._U = self._resized(k, self._base.size)
        return self._U

    # -- solves -------------------------------------------------------------
    def solve(self, r: np.ndarray) -> np.ndarray:
        """``x = M(A, A)^{-1} r`` for ``r`` (a vector, or a matrix of
        right-hand sides as columns) given on the active rows in increasing
        order (as ``np.flatnonzero(active)``); returns ``x`` in the same
        order."""
        A = np.flatnonzero(self.active)
        full = np.zeros((self.n,) + np.shape(r)[1:])
        full[A] = r
        base, k0, chg = self._base, self._base.size, self._chg
        rB = full[base]  # zero on the zones that left, as the augmented system needs
        rC = full[chg]
        rC[self._in_base[chg]] = 0.0
        if self._kind == "cholesky":
            if rB.ndim == 1:
                h = self._forward(rB)
            else:  # several right-hand sides: the forward cache is for one
                h = self._forward_block(rB)
            if chg.size:
                x = self._S_solve(rC - self._G.T @ h)
                h = h - self._G @ x
            zB = self._trs(h, trans=0) if k0 else h
        else:
            zB = self._lu.solve(rB) if k0 else rB
            if chg.size:
                x = self._S_solve(rC - self._V @ zB)
                zB = zB - self._G @ x
        full[base] = zB
        if chg.size:
            ent = ~self._in_base[chg]
            full[chg[ent]] = x[ent]
        return full[A]

    def _base_zones(self, R: np.ndarray) -> np.ndarray | None:
        """The zones at positions ``R`` of the active set, if they all lie in
        a Cholesky base (so :meth:`inverse_block` needs forward substitution
        only); else None."""
        zones = np.flatnonzero(self.active)[R]
        if self._kind != "cholesky" or not np.all(self._in_base[zones]):
            return None
        return zones

    def inverse_block_cost(self, R: np.ndarray) -> float:
        """Multiply-adds that :meth:`inverse_block` would spend on ``R``
        (positions in the active set) now: forward substitution for the
        zones whose columns it does not hold yet, from the first of them in
        the base, or, where the columns are solved for, two triangular
        solves each."""
        zones = self._base_zones(R)
        k0 = self._base.size
        if zones is None:
            return 2.0 * R.size * float(k0) ** 2
        if self._unit is not None:
            zones = zones[self._unit[0][zones] < 0]
        return float(k0 - int(self._pos[zones].min(initial=k0))) ** 2 * zones.size

    def inverse_block(self, R: np.ndarray) -> np.ndarray:
        r"""``M(A, A)^{-1}`` on the rows and columns ``R`` (positions in the
        active set, in the order of :meth:`solve`), without the rest of its
        columns.

        For a Cholesky base holding the zones of ``R``, with
        ``H = U^{-T} P_R'`` and the capacitance system of :meth:`solve`,

        .. math::

            M(A, A)^{-1}_{RR} = H' H + H' G\, S^{-1} G' H ,

        the ``(R, R)`` block of the inverse of the augmented system, whose
        restriction to ``A`` is ``M(A, A)^{-1}``; no backward substitution
        is needed, and forward substitution starts at the first zone of
        ``R`` (the base's order puts the zones that change last). The
        columns of ``H`` are kept until the active set changes, so a caller
        that grows ``R`` (the removal chain) pays only for the new zones.
        Otherwise the columns of the inverse are solved for."""
        zones = self._base_zones(R)
        if zones is None:
            e = np.zeros((int(self.active.sum()), R.size))
            e[R, np.arange(R.size)] = 1.0
            return self.solve(e)[R]
        k0 = self._base.size
        if self._unit is None:
            self._unit = (np.full(self.n, -1, dtype=np.int64), k0, np.zeros((0, 0), order="F"))
        col, p0, H = self._unit
        new = np.unique(zones[col[zones] < 0])
        if new.size:
            pos = self._pos[new]
            p1 = int(pos.min())
            Hn = np.zeros((k0 - p1, new.size), order="F")
            Hn[pos - p1, np.arange(new.size)] = 1.0
            blas.trsm(self._U[p1:k0, p1:k0], Hn, trans=True)
            top = min(p0, p1)  # both blocks are zero above their first zone
            Hall = np.zeros((k0 - top, H.shape[1] + new.size), order="F")
            Hall[p0 - top :, : H.shape[1]] = H
            Hall[p1 - top :, H.shape[1] :] = Hn
            col[new] = H.shape[1] + np.arange(new.size)
            self._unit = (col, top, Hall)
            p0, H = top, Hall
        HR = H[:, col[zones]]
        out = HR.T @ HR
        if self._chg.size:
            GH = self._G[p0:].T @ HR
            out += GH.T @ self._S_solve(GH)
        return out

    def _forward(self, rB: np.ndarray) -> np.ndarray:
        """``h = U^{-T} r_B``, reusing the previous solve's leading entries
        where ``r_B`` starts as it did: forward substitution of a leading
        part depends on that part only, and between iterations ``r_B = -q_B``
        changes only where zones were appended or cut (so an iteration costs
        one full triangular solve, the backward one, instead of two)."""
        k0 = rB.size
        v = min(self._fw_valid, k0)
        if v:
            differ = np.flatnonzero(rB[:v] != self._fw_rhs[:v])
            v = int(differ[0]) if differ.size else v
        if v == k0:
            h = self._fw[:k0].copy()
        elif 2 * v < k0:  # mostly new: one solve with the whole factor
            h = self._trs(rB, trans=1) if k0 else rB.copy()
        else:
            U = self._U
            h = np.empty(k0)
            h[:v] = self._fw[:v]
            h[v:] = rB[v:] - U[:v, v:k0].T @ h[:v]
            blas.trsv(U[v:k0, v:k0], h[v:], trans=True)
        self._fw_rhs, self._fw, self._fw_valid = rB.copy(), h.copy(), k0
        return h

    def _forward_block(self, R: np.ndarray) -> np.ndarray:
        """``U^{-T} R`` for right-hand sides as columns. Forward substitution
        leaves the leading zero rows of ``R`` zero, so only the trailing block
        of ``U`` from the first non-zero row is read: the removal chain's
        unit columns are of zones near the end of the base (its order puts
        the zones that change last), and cost a fraction of a full solve."""
        k0 = R.shape[0]
        nz = np.flatnonzero(np.any(R != 0.0, axis=1))
        p0 = int(nz[0]) if nz.size else k0
        h = np.zeros(R.shape, order="F")
        if p0 < k0:
            t = np.array(R[p0:], dtype=np.float64, order="F")
            blas.trsm(self._U[p0:k0, p0:k0], t, trans=True)
            h[p0:] = t
        return h

    def _S_solve(self, t: np.ndarray) -> np.ndarray:
        return self._S_lu.solve(t)  # type: ignore[union-attr]
