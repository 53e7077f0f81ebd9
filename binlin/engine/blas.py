r"""BLAS and LAPACK in place on blocks of a larger Fortran-ordered array.

The Cholesky factor of :mod:`binlin.engine.updating` grows and shrinks as
the leading ``k x k`` block of a buffer with room for more zones. The f2py
wrappers of :mod:`scipy.linalg.blas` and :mod:`scipy.linalg.lapack` copy
every argument that is not contiguous, so a solve with that leading block
would first copy it (as much memory traffic as a solve with one right-hand
side), and an append could not factorise its new rows where they are
stored. The functions here call the same routines (the BLAS and LAPACK that
scipy ships) through scipy's Cython API, :mod:`scipy.linalg.cython_blas`
and :mod:`scipy.linalg.cython_lapack`, whose function pointers scipy
exports as capsules, with an explicit leading dimension: a view
``buf[i:j, k:l]`` of a Fortran-ordered ``buf`` is passed as it is.

Every matrix argument is a float64 view whose rows are adjacent in memory
(``strides[0] == 8``: a block of a Fortran-ordered array); the callers in
binlin allocate them so, and a wrong layout is a programming error
(``ValueError``). Only the upper triangle of a triangular or symmetric
argument is read or written.
"""

from __future__ import annotations

import ctypes

import numpy as np
from scipy.linalg import cython_blas, cython_lapack

from .threads import parallel

__all__ = ["lansy", "potrf", "pocon", "syrk", "trsm", "trsv"]

_ptr = ctypes.c_void_p


def _routine(module, name: str, nargs: int, restype=None):
    """The routine ``name`` of a scipy Cython module as a ctypes function of
    ``nargs`` pointer arguments (Fortran convention: everything by
    reference) returning ``restype``."""
    capsule = module.__pyx_capi__[name]
    get_name = ctypes.pythonapi.PyCapsule_GetName
    get_name.restype, get_name.argtypes = ctypes.c_char_p, [ctypes.py_object]
    get_pointer = ctypes.pythonapi.PyCapsule_GetPointer
    get_pointer.restype, get_pointer.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
    address = get_pointer(capsule, get_name(capsule))
    return ctypes.CFUNCTYPE(restype, *([_ptr] * nargs))(address)


_dtrsm = _routine(cython_blas, "dtrsm", 11)
_dtrsv = _routine(cython_blas, "dtrsv", 8)
_dsyrk = _routine(cython_blas, "dsyrk", 10)
_dpotrf = _routine(cython_lapack, "dpotrf", 5)
_dpocon = _routine(cython_lapack, "dpocon", 9)
_dlansy = _routine(cython_lapack, "dlansy", 6, ctypes.c_double)

_ref = ctypes.byref  # a reference that lives as long as the call's arguments
#: the constant arguments, made once (a reference may be passed to any number of calls)
_C = {c: _ref(ctypes.c_char(c.encode())) for c in "1LNTU"}
_ONE, _MINUS_ONE = _ref(ctypes.c_double(1.0)), _ref(ctypes.c_double(-1.0))
_INT_ONE = _ref(ctypes.c_int(1))


def _int(value: int):
    return _ref(ctypes.c_int(int(value)))


def _matrix(a: np.ndarray) -> tuple[int, object]:
    """Address and leading dimension of a float64 block with adjacent rows."""
    if (
        a.dtype != np.float64
        or a.ndim != 2
        or (a.shape[0] > 1 and a.strides[0] != 8)
        or (a.shape[1] > 1 and (a.strides[1] % 8 or a.strides[1] < 8 * a.shape[0]))
    ):
        raise ValueError(f"expected a float64 block of a Fortran-ordered array, got {a.strides}")
    ld = a.strides[1] // 8 if a.shape[1] > 1 else a.shape[0]
    return a.ctypes.data, _int(max(ld, a.shape[0], 1))


def _order(U: np.ndarray, k: int) -> None:
    """``U`` must be ``k x k``: the routines write where the shapes say."""
    if U.shape != (k, k):
        raise ValueError(f"expected a {k} x {k} block, got shape {U.shape}")


def trsm(U: np.ndarray, B: np.ndarray, trans: bool) -> None:
    """``B <- U^{-T} B`` (``trans``) or ``U^{-1} B``, in place, for the upper
    triangular ``U`` (``k x k``) and ``B`` (``k x m``)."""
    k, m = B.shape
    _order(U, k)
    if k == 0 or m == 0:
        return
    a, lda = _matrix(U)
    b, ldb = _matrix(B)
    if m == 1:  # OpenBLAS's dtrsm takes 2-3 times dtrsv's time on one column
        _dtrsv(_C["U"], _C["T" if trans else "N"], _C["N"], _int(k), a, lda, b, _INT_ONE)
        return
    with parallel(float(k) * k * m):
        _dtrsm(_C["L"], _C["U"], _C["T" if trans else "N"], _C["N"], _int(k), _int(m),
               _ONE, a, lda, b, ldb)  # fmt: skip


def trsv(U: np.ndarray, x: np.ndarray, trans: bool) -> None:
    """``x <- U^{-T} x`` (``trans``) or ``U^{-1} x``, in place, for the upper
    triangular ``U`` and a contiguous vector ``x``."""
    if x.dtype != np.float64 or x.ndim != 1 or (x.size > 1 and x.strides[0] != 8):
        raise ValueError("expected a contiguous float64 vector")
    _order(U, x.size)
    if x.size == 0:
        return
    a, lda = _matrix(U)
    _dtrsv(_C["U"], _C["T" if trans else "N"], _C["N"], _int(x.size), a, lda,
           x.ctypes.data, _INT_ONE)  # fmt: skip


def syrk(C: np.ndarray, X: np.ndarray) -> None:
    """``C <- C - X' X`` on the upper triangle of ``C`` (``m x m``), in place,
    for ``X`` (``k x m``)."""
    k, m = X.shape
    _order(C, m)
    if m == 0 or k == 0:
        return
    x, ldx = _matrix(X)
    c, ldc = _matrix(C)
    with parallel(float(k) * m * m):
        _dsyrk(_C["U"], _C["T"], _int(m), _int(k), _MINUS_ONE, x, ldx, _ONE, c, ldc)


def potrf(C: np.ndarray) -> int:
    """Cholesky ``C = U'U`` in place on the upper triangle of ``C``; returns
    LAPACK's ``info`` (0 on success, ``j > 0`` if the leading minor of order
    ``j`` is not positive definite)."""
    m = C.shape[0]
    _order(C, m)
    if m == 0:
        return 0
    c, ldc = _matrix(C)
    info = ctypes.c_int(0)
    with parallel(float(m) ** 3 / 3.0):
        _dpotrf(_C["U"], _int(m), c, ldc, _ref(info))
    return info.value


def lansy(C: np.ndarray) -> float:
    """1-norm of the symmetric matrix whose upper triangle ``C`` holds (the
    lower triangle is not read: it may hold anything), without the
    temporaries of ``np.abs``."""
    m = C.shape[0]
    _order(C, m)
    if m == 0:
        return 0.0
    c, ldc = _matrix(C)
    work = np.empty(m)
    return float(_dlansy(_C["1"], _C["U"], _int(m), c, ldc, work.ctypes.data))


def pocon(U: np.ndarray, anorm: float) -> float:
    """Reciprocal condition estimate (1-norm) of ``U'U`` from its Cholesky
    factor ``U`` and the 1-norm ``anorm`` of the factorised matrix."""
    m = U.shape[0]
    _order(U, m)
    if m == 0:
        return 1.0
    a, lda = _matrix(U)
    rcond, info = ctypes.c_double(0.0), ctypes.c_int(0)
    work, iwork = np.empty(3 * m), np.empty(m, dtype=np.intc)
    _dpocon(_C["U"], _int(m), a, lda, _ref(ctypes.c_double(anorm)), _ref(rcond),
            work.ctypes.data, iwork.ctypes.data, _ref(info))  # fmt: skip
    return rcond.value
