r"""Reading and writing problems: Siconos ``.dat`` files and ``.npz``.

Formats
-------
**Siconos LCP** (``lcp_*.dat``, the test collection of the Siconos numerics
library), whitespace separated::

    n  storageType  size0  size1  <matrix>  q(n)  [free-text comment]

``storageType 0`` (dense): ``size0 size1`` repeated, then ``size0 * size1``
values in COLUMN-MAJOR order (Siconos' ``NM_new_from_file`` fills
``matrix0[i + j * size0]`` in file order). ``storageType 1`` (sparse block
storage, ``SBM_new_from_file``)::

    nbblocks  blocknumber0  blocknumber1
    blocksize0(blocknumber0)  blocksize1(blocknumber1)   cumulative row / column ends
    filled1  filled2
    index1_data(filled1)      first block of each block row (CSR-like pointers)
    index2_data(filled2)      block column of each block
    for each block, in order:  its number, then its values COLUMN-MAJOR

**Siconos MLCP** (``*_mlcp.dat``, ``mixedLinearComplementarity_newFromFile``)::

    st1  st2  n  m
    if st1: blocksRows (0 ... n+m)  blocksIsComp (one flag per block)
            <matrix as above, without the leading n: storageType first>  q(size1)
    if st2: A(n x n) B(m x m) C(n x m) D(m x n) a(n) b(m), each row-major

with ``n`` equality rows (``u`` free) and ``m`` complementarity rows:
``A u + C v + a = 0``, ``w = D u + B v + b >= 0``, ``v ⊥ w``. In the
whole-matrix form the rows of blocks with ``blocksIsComp = 0`` are the
equality rows.

**npz** (``numpy.savez``): keys ``q``, ``free`` (a boolean mask, one
entry per row; an array of 0s and 1s is read as that mask), ``lower``,
``upper``, ``name`` and either ``M`` (dense) or ``M_data``, ``M_indices``,
``M_indptr``, ``M_shape`` (a CSC sparse matrix, each entry stored once) and
``symmetric`` (a boolean, as declared or detected). A lazy operator is
stored as its dense matrix. Every array of numbers must hold numbers (not
text, dates or records), and ``name`` text.

Every reader raises :class:`~binlin.ProblemError` naming the file and what
is wrong (missing file, truncated data, inconsistent counts, unsupported
storage). A pipe (``<(zcat f.gz)``, ``/dev/stdin`` fed by one) is read like
a file; devices are refused.
"""

from __future__ import annotations

import contextlib
import copy
import errno
import os
import re
import secrets
import stat
from collections.abc import Callable
from functools import partial
from io import BytesIO
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from .errors import ParameterError, ProblemError
from .operators import DenseOperator, SparseOperator
from .problem import LCP

__all__ = [
    "read_siconos_lcp",
    "read_siconos_mlcp",
    "write_siconos_lcp",
    "load",
    "load_npz",
    "save_npz",
    "example_path",
    "list_examples",
]

PathLike = str | os.PathLike

#: the forms of a Siconos MLCP file a reader can be asked for
_FORMS = ("auto", "whole", "blocks")

_DATA = Path(__file__).resolve().parent / "data"

#: the numbers of a Siconos file: decimal ASCII numbers, ``inf`` and ``nan``,
#: as C's ``strtod`` / ``strtol`` read them but without C's hexadecimal
#: floats (``0x1p3``); Python's ``int`` and ``float`` would also take ``1_0``
#: and non-ASCII digits. No Siconos file holds any of these.
_INTEGER = re.compile(r"[+-]?[0-9]+")
_FLOAT = re.compile(
    r"[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf(?:inity)?|nan)", re.IGNORECASE
)
#: tokens of plain decimal numbers, joined by spaces: within these characters
#: ``float`` reads exactly the tokens :data:`_FLOAT` matches (the letters of
#: inf and nan, hexadecimal's ``x``, ``_`` and Fortran's ``D`` are outside)
_DECIMAL_TOKENS = re.compile(r"[0-9eE.+\- ]*")

#: the first bytes of compressed files: the tool, and its command that
#: prints the file decompressed (to read it through a pipe)
_COMPRESSED = (
    (b"\x1f\x8b", "gzip", "zcat"),
    (b"BZh", "bzip2", "bzcat"),
    (b"\xfd7zXZ\x00", "xz", "xzcat"),
    (b"\x28\xb5\x2f\xfd", "zstd", "zstdcat"),
)


def _as_path(path: Any) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise ProblemError(f"path: give a file path (a str or os.PathLike), not {type(path)}")
    if os.fspath(path) == "":  # Path("") is the current directory
        raise ProblemError("path: is empty (give the path of a problem file)")
    return Path(path)


#: the first bytes of a zip archive (an empty one starts with the second)
_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")


def _existing_file(path: Any) -> Path:
    """``path``, checked to be a readable kind of file: a regular file or a
    pipe (``<(zcat f.gz)``, ``/dev/stdin`` fed by one), which is read to its
    end. Devices are refused: ``/dev/zero`` never ends, a terminal would wait
    for typed input."""
    path = _as_path(path)
    if path.is_dir():
        raise ProblemError(f"{path}: is a directory (give the path of a problem file)")
    if path.is_file() or path.is_fifo():
        return path
    if path.exists():
        raise ProblemError(
            f"{path}: is not a regular file or a pipe (a device or a socket); "
            "give the path of a problem file"
        )
    raise ProblemError(f"{path}: file not found (give the path of an existing file)")


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise ProblemError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def _head(path: Path, raw: bytes | None) -> bytes:
    """The first four bytes of the file (of ``raw``, a pipe's bytes already
    read: a pipe cannot be read twice)."""
    if raw is not None:
        return raw[:4]
    try:
        with path.open("rb") as fh:
            return fh.read(4)
    except OSError as exc:
        raise ProblemError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def _all_numbers(tokens: list[str]) -> bool:
    return bool(tokens) and all(_FLOAT.fullmatch(t) for t in tokens)


class _Tokens:
    """Whitespace-separated tokens of a file, read in order, with errors that
    name the file and the item being read. ``raw``: the file's bytes, when
    they were read already (a pipe's)."""

    def __init__(self, path: PathLike, raw: bytes | None = None) -> None:
        self.path = _existing_file(path)
        data = _read_bytes(self.path) if raw is None else raw
        for magic, tool, cat in _COMPRESSED:
            if data.startswith(magic):
                raise ProblemError(
                    f"{self.path}: not a Siconos text file (it is {tool}-compressed: decompress "
                    f"it, or read it through a pipe, binlin solve <({cat} FILE))"
                )
        if b"\x00" in data:  # no text file holds a NUL byte; quoting its tokens would show bytes
            kind = (
                "a .npz archive: read it with binlin.io.load or binlin.io.load_npz "
                "(binlin solve FILE, without --form)"
                if data.startswith(b"PK")
                else "it holds binary data"
            )
            raise ProblemError(f"{self.path}: not a Siconos text file ({kind})")
        # utf-8-sig: the byte-order mark an editor (Notepad) puts first is not a token
        self.toks = data.decode("utf-8-sig", errors="replace").split()
        self.pos = 0

    @property
    def remaining(self) -> int:
        """The number of tokens not read yet."""
        return len(self.toks) - self.pos

    def fail(self, what: str) -> ProblemError:
        return ProblemError(f"{self.path}: {what}")

    def _next(self, what: str) -> str:
        if self.pos >= len(self.toks):
            raise self.fail(f"truncated: the file ends while reading {what} (token {self.pos + 1})")
        tok = self.toks[self.pos]
        self.pos += 1
        return tok

    def integer(self, what: str, minimum: int = 0) -> int:
        tok = self._next(what)
        if not _INTEGER.fullmatch(tok):
            raise self.fail(f"expected an integer for {what}, found {tok!r} (token {self.pos})")
        val = int(tok)
        if val < minimum:
            raise self.fail(f"{what} must be >= {minimum}, found {val}")
        return val

    def numbers(self, k: int, what: str) -> np.ndarray:
        if k > self.remaining:  # checked before k floats are allocated
            raise self.fail(f"truncated: {what} needs {k} numbers but only {self.remaining} remain")
        chunk = self.toks[self.pos : self.pos + k]
        # a dense matrix is millions of tokens: one check of their characters
        # and one parse by numpy (as float does) take under half the time of
        # a match and a float() per token; a chunk with other characters (inf,
        # a bad token) is matched token by token, naming the first bad one
        vals = None
        if _DECIMAL_TOKENS.fullmatch(" ".join(chunk)):
            try:
                vals = np.array(chunk, dtype=np.float64)
            except ValueError:  # "1e", "+": not numbers, found below
                pass
        if vals is None:
            bad = next((t for t in chunk if not _FLOAT.fullmatch(t)), None)
            if bad is not None:
                raise self.fail(f"{what}: {bad!r} is not a number")
            vals = np.array([float(t) for t in chunk], dtype=np.float64)
        self.pos += k
        return vals


def _read_sparse_block(tk: _Tokens, size0: int, size1: int) -> sp.csc_matrix:
    """The body of Siconos' sparse block storage (``SBM_new_from_file``)."""
    nbblocks = tk.integer("nbblocks (number of stored blocks)")
    if nbblocks == 0:
        return sp.csc_matrix((size0, size1))
    nb0 = tk.integer("blocknumber0 (block rows)", 1)
    nb1 = tk.integer("blocknumber1 (block columns)", 1)
    ends0 = np.array([tk.integer("blocksize0 (cumulative row ends)", 1) for _ in range(nb0)])
    ends1 = np.array([tk.integer("blocksize1 (cumulative column ends)", 1) for _ in range(nb1)])
    if np.any(np.diff(ends0) <= 0) or np.any(np.diff(ends1) <= 0):
        raise tk.fail("sparse block storage: blocksize0/blocksize1 must be strictly increasing")
    if ends0[-1] != size0 or ends1[-1] != size1:
        raise tk.fail(
            f"sparse block storage: blocks cover {ends0[-1]} x {ends1[-1]} "
            f"but the matrix is {size0} x {size1}"
        )
    filled1 = tk.integer("filled1 (block row pointers)")
    filled2 = tk.integer("filled2 (stored blocks)")
    if filled1 != nb0 + 1 or filled2 != nbblocks:
        raise tk.fail(
            f"sparse block storage: filled1 = {filled1} (need blocknumber0 + 1 = {nb0 + 1}) and "
            f"filled2 = {filled2} (need nbblocks = {nbblocks})"
        )
    ptr = np.array([tk.integer("index1_data (block row pointers)") for _ in range(filled1)])
    bcol = np.array([tk.integer("index2_data (block columns)") for _ in range(filled2)])
    if ptr[0] != 0 or ptr[-1] != nbblocks or np.any(np.diff(ptr) < 0) or np.any(bcol >= nb1):
        raise tk.fail(
            "sparse block storage: index1_data/index2_data are inconsistent with the block counts"
        )
    for br in range(nb0):  # a block stored twice would be summed into the matrix
        row_cols = bcol[ptr[br] : ptr[br + 1]]
        if np.unique(row_cols).size != row_cols.size:
            raise tk.fail(
                f"sparse block storage: block row {br} stores a block column twice "
                f"(index2_data {row_cols.tolist()})"
            )
    starts0 = np.concatenate([[0], ends0[:-1]])
    starts1 = np.concatenate([[0], ends1[:-1]])
    rows, cols, vals = [], [], []
    for br in range(nb0):
        for k in range(ptr[br], ptr[br + 1]):
            num = tk.integer(f"the number of block {k}")
            if num != k:
                raise tk.fail(f"sparse block storage: block {k} is numbered {num} in the file")
            bc = bcol[k]
            h, w = ends0[br] - starts0[br], ends1[bc] - starts1[bc]
            block = tk.numbers(h * w, f"block {k} ({h} x {w})").reshape((h, w), order="F")
            r, c = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
            rows.append((r + starts0[br]).ravel())
            cols.append((c + starts1[bc]).ravel())
            vals.append(block.ravel())
    return sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(size0, size1)
    )


def _read_matrix(tk: _Tokens) -> np.ndarray | sp.csc_matrix:
    """A Siconos NumericsMatrix (``NM_new_from_file``): storage type, sizes,
    then the dense or sparse-block body."""
    storage = tk.integer("storageType")
    size0 = tk.integer("size0 (rows of M)", 1)
    size1 = tk.integer("size1 (columns of M)", 1)
    if storage == 0:
        r, c = tk.integer("size0 (repeated)"), tk.integer("size1 (repeated)")
        if (r, c) != (size0, size1):
            raise tk.fail(f"dense storage: sizes {size0} x {size1} are repeated as {r} x {c}")
        return tk.numbers(size0 * size1, f"M ({size0} x {size1}, column-major)").reshape(
            (size0, size1), order="F"
        )
    if storage == 1:
        # q (size1 numbers) follows M in both Siconos layouts; a file that
        # cannot hold it is refused before the size1 + 1 column pointers of
        # the sparse matrix are allocated (sizes of 1e10 exhaust memory)
        if size1 > tk.remaining:
            raise tk.fail(
                f"truncated: sparse block storage declares M as {size0} x {size1}, and q "
                f"({size1} numbers) follows it, but only {tk.remaining} numbers remain"
            )
        return _read_sparse_block(tk, size0, size1)
    raise tk.fail(
        f"storageType {storage} is not supported "
        "(binlin reads 0 = dense and 1 = sparse block storage)"
    )


def _finite(tk: _Tokens, arr: Any, what: str) -> None:
    data = arr.data if sp.issparse(arr) else arr
    if not np.all(np.isfinite(data)):
        raise tk.fail(f"{what} contains NaN or infinite values")


def read_siconos_lcp(path: PathLike) -> LCP:
    """Read a Siconos LCP file (dense or sparse block storage).

    Parameters
    ----------
    path : str or path-like
        A ``lcp_*.dat`` file; the layout is in the module docstring.

    Returns
    -------
    LCP
        ``w = M z + q``, ``z >= 0``, ``w >= 0``, ``z'w = 0``, named after the
        file's stem. Sparse block files give a sparse ``M``.

    Raises
    ------
    ProblemError
        Missing file, truncated data, inconsistent sizes, unsupported
        storage, or numbers only after ``q`` (where the layout has a
        free-text comment). When the file reads as a Siconos MLCP file
        instead (whose first numbers can read as the start of an LCP), the
        message says so and how to read it.
    """
    return _read_lcp(_Tokens(path))


#: how to read a file in the other Siconos layout, from Python and the command line
_MLCP_HINT = (
    "the file looks like a Siconos MLCP file (it reads as one): read it with "
    "read_siconos_mlcp (binlin solve FILE --form auto), or give it a name that contains 'mlcp'"
)
_LCP_HINT = (
    "the file looks like a Siconos LCP file (it reads as one): read it with "
    "read_siconos_lcp (binlin solve FILE, without --form), or give it a name without 'mlcp'"
)


def _reads_as(tk: _Tokens, read: Callable[[_Tokens], LCP]) -> bool:
    """Whether the file's tokens, from the first, read with ``read``."""
    again = copy.copy(tk)
    again.pos = 0
    try:
        read(again)
    except ProblemError:
        return False
    return True


def _read_lcp(tk: _Tokens) -> LCP:
    """:func:`_lcp`, with :data:`_MLCP_HINT` added to its error when the
    file reads as an MLCP file: an MLCP file's ``st1 st2 n m`` read as the
    LCP's ``n storageType size0 size1``, so that it fails on sizes or
    counts that say nothing of the layout."""
    try:
        return _lcp(tk)
    except ProblemError as exc:
        if not any(_reads_as(tk, partial(_mlcp, form=f)) for f in ("whole", "blocks")):
            raise
        raise ProblemError(f"{exc}; {_MLCP_HINT}") from None


def _lcp(tk: _Tokens) -> LCP:
    n = tk.integer("n (problem size)", 1)
    M = _read_matrix(tk)
    if M.shape != (n, n):
        raise tk.fail(
            f"M is {M.shape[0]} x {M.shape[1]} but n = {n}; an LCP needs a square n x n matrix"
        )
    q = tk.numbers(n, f"q ({n} numbers)")
    # the comments of the Siconos LCP files are text ("Example 4.4.7 ..."),
    # while an MLCP file read as an LCP (``1 1 1 1 0 1`` is a one-zone LCP in
    # sparse storage) leaves the rest of its numbers
    if _all_numbers(tk.toks[tk.pos :]):
        raise tk.fail(
            f"{tk.remaining} numbers follow q (n = {n}) where an LCP file has at most a "
            "free-text comment"
        )
    _finite(tk, M, "M")
    _finite(tk, q, "q")
    return LCP(M, q, name=tk.path.stem)


def read_siconos_mlcp(path: PathLike, form: str = "auto") -> LCP:
    """Read a Siconos MLCP file as an :class:`~binlin.LCP` with free rows.

    Parameters
    ----------
    path : str or path-like
        A ``*_mlcp.dat`` file; the layout is in the module docstring.
    form : {"auto", "whole", "blocks"}
        Which stored form to use: ``"whole"`` the matrix ``M`` with
        ``blocksIsComp`` (st1), ``"blocks"`` the blocks ``A, B, C, D, a, b``
        (st2). ``"auto"`` uses the whole-matrix form when present, else the
        block form. Both forms are always parsed when present, so that a
        truncated file is reported.

    Returns
    -------
    LCP
        ``z = (u, v)``, ``M = [[A, C], [D, B]]``, ``q = (a, b)`` with the
        equality rows marked free.

    Raises
    ------
    ProblemError
        Missing file, truncated data, wrong counts, a non-square whole
        matrix (use ``form="blocks"`` if the block form is square), a
        ``form`` that is not one of the three strings, a form that the file
        does not contain, or, with ``form="auto"``, two forms
        that describe different problems: an entry of ``M`` or ``q`` that
        differs by more than ``1e-5`` of its magnitude (the rounding of six
        printed digits, the fewest C's ``%g`` prints), once the whole form's
        equality rows are put first as in the block form. When the file
        reads as a Siconos LCP file instead, the message says so.
    """
    _check_form(form)
    return _read_mlcp(_Tokens(path), form)


def _check_form(form: Any) -> None:
    if not isinstance(form, str) or form not in _FORMS:
        raise ProblemError(f"form: must be 'auto', 'whole' or 'blocks', got {form!r}")


#: how far an entry of the two forms of an MLCP file may differ, relative to
#: its magnitude: the rounding of six significant digits in either
_FORMS_RTOL = 1e-5


def _read_mlcp(tk: _Tokens, form: str) -> LCP:
    """:func:`_mlcp`, with :data:`_LCP_HINT` added to its error when the
    file reads as an LCP file (one named ``*mlcp*``, or read with a form)."""
    try:
        return _mlcp(tk, form)
    except ProblemError as exc:
        if not _reads_as(tk, _lcp):
            raise
        raise ProblemError(f"{exc}; {_LCP_HINT}") from None


def _mlcp(tk: _Tokens, form: str) -> LCP:
    st1 = tk.integer("st1 (whole-matrix form flag)")
    st2 = tk.integer("st2 (block form flag)")
    if st1 not in (0, 1) or st2 not in (0, 1) or not (st1 or st2):
        raise tk.fail(f"st1, st2 must be 0/1 flags with at least one set, found {st1}, {st2}")
    n = tk.integer("n (equality rows)")
    m = tk.integer("m (complementarity rows)")
    if n + m == 0:
        raise tk.fail("n + m = 0: the problem is empty")
    whole = blocks = None
    if st1:
        bounds = [tk.integer("blocksRows")]
        while bounds[-1] < n + m:
            bounds.append(tk.integer("blocksRows"))
        if bounds[0] != 0 or bounds[-1] != n + m or np.any(np.diff(bounds) <= 0):
            raise tk.fail(f"blocksRows {bounds} must increase from 0 to n + m = {n + m}")
        is_comp = [tk.integer("blocksIsComp") for _ in range(len(bounds) - 1)]
        if any(c not in (0, 1) for c in is_comp):
            raise tk.fail(
                f"blocksIsComp {is_comp} must be flags, 0 (equality) or 1 (complementarity)"
            )
        M = _read_matrix(tk)
        q = tk.numbers(M.shape[1], f"q ({M.shape[1]} numbers: size1 of M, as Siconos reads it)")
        spans = list(zip(bounds[:-1], bounds[1:], is_comp, strict=True))
        equality = sum(hi - lo for lo, hi, comp in spans if comp == 0)
        if equality != n:
            raise tk.fail(
                f"blocksIsComp {is_comp} with blocksRows {bounds} mark {equality} equality "
                f"rows, but n = {n} (and m = {m})"
            )
        whole = (M, q, spans)
    if st2:
        A = tk.numbers(n * n, f"A ({n} x {n})").reshape(n, n)
        B = tk.numbers(m * m, f"B ({m} x {m})").reshape(m, m)
        C = tk.numbers(n * m, f"C ({n} x {m})").reshape(n, m)
        D = tk.numbers(m * n, f"D ({m} x {n})").reshape(m, n)
        a = tk.numbers(n, f"a ({n} numbers)")
        b = tk.numbers(m, f"b ({m} numbers)")
        free = np.concatenate([np.ones(n, bool), np.zeros(m, bool)])
        blocks = (np.block([[A, C], [D, B]]), np.concatenate([a, b]), free)
    if (form == "whole" and whole is None) or (form == "blocks" and blocks is None):
        raise tk.fail(
            f"form={form!r} requested but the file does not contain it (st1={st1}, st2={st2})"
        )
    if form == "blocks" or whole is None:
        M, q, free = blocks  # type: ignore[misc]
    else:
        M, q, spans = whole
        if M.shape != (n + m, n + m):
            hint = (
                " (the block form is square: read it with form='blocks', "
                "binlin solve FILE --form blocks)"
                if blocks is not None
                else ""
            )
            raise tk.fail(
                f"the whole matrix M is {M.shape[0]} x {M.shape[1]}, "
                f"but an MLCP with n = {n} and m = {m} needs {n + m} x {n + m}{hint}"
            )
        # built only now: n + m is bounded by the numbers of M read, not
        # by the file's counts alone
        free = np.zeros(n + m, dtype=bool)
        for lo, hi, comp in spans:
            free[lo:hi] = comp == 0
    _finite(tk, M, "M")
    _finite(tk, q, "q")
    if form == "auto" and whole is not None and blocks is not None:
        _forms_agree(tk, (M, q, free), blocks)
    return LCP(M, q, free=free, name=tk.path.stem)


def _forms_agree(tk: _Tokens, whole: tuple, blocks: tuple) -> None:
    """Refuse an MLCP file whose two forms describe different problems:
    ``"auto"`` reads the whole form, and the other would be ignored."""
    (Mw, qw, free), (Mb, qb, _) = whole, blocks
    # the block form has the equality rows first; the whole form has them
    # where blocksIsComp puts them, in the same order
    order = np.concatenate([np.flatnonzero(free), np.flatnonzero(~free)])
    dense = Mw.toarray() if sp.issparse(Mw) else Mw
    for what, a, b in (("M", dense[np.ix_(order, order)], Mb), ("q", qw[order], qb)):
        # NaN compares as a difference
        bad = ~(np.abs(a - b) <= _FORMS_RTOL * np.maximum(np.abs(a), np.abs(b)))
        if bad.any():
            at = np.unravel_index(int(np.argmax(bad)), bad.shape)
            where = ", ".join(str(int(order[i])) for i in at)
            raise tk.fail(
                "the whole-matrix form and the block form describe different problems: "
                f"{what}[{where}] is {float(a[at])!r} in the whole-matrix form and "
                f"{float(b[at])!r} in the block form ({int(bad.sum())} of the {bad.size} entries "
                f"of {what} differ beyond the rounding of printed digits); read the one meant "
                "with form='whole' or form='blocks' (binlin solve FILE --form whole|blocks)"
            )


def _check_problem(path: Any, problem: Any, writer: str) -> None:
    if isinstance(problem, LCP):
        return
    hint = f"; the order is {writer}(path, problem)" if isinstance(path, LCP) else ""
    raise ProblemError(f"problem: expected a binlin.LCP, got {type(problem).__name__}{hint}")


def _written(path: Any, write: Callable[[Any], Any]) -> None:
    """Write the file ``path`` with ``write(fh)``, ``fh`` open for writing
    bytes, with an I/O failure as a ProblemError that names the path.

    A regular file, or a new one, is written to a temporary file in its
    folder, renamed over it once complete: a failure part way (a full disk)
    leaves an existing file as it was, not emptied. The file keeps its
    permission bits (a new one gets the umask's); a symbolic link's target
    is replaced, not the link. Anything else (a pipe, ``/dev/stdout``), and
    a file in a folder where no new file can be made, is written in place.
    """
    p = _as_path(path)
    if os.fspath(path).endswith(("/", os.sep)):  # Path drops the separator
        raise ProblemError(
            f"{os.fspath(path)}: ends with a path separator, which names a folder; "
            "give the name of the file"
        )
    try:
        target = Path(os.path.realpath(p))
        exists = target.exists()
        if exists and not target.is_file():
            with p.open("wb") as fh:
                write(fh)
            return
        if exists and not os.access(target, os.W_OK):  # a rename would replace it all the same
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))
        tmp = target.with_name(f".binlin-{secrets.token_hex(8)}.tmp")
        try:
            fd = os.open(
                tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666
            )
        except PermissionError:
            if not exists:
                raise
            with target.open("wb") as fh:
                write(fh)
            return
        try:
            with os.fdopen(fd, "wb") as fh:
                write(fh)
            if exists:
                os.chmod(tmp, stat.S_IMODE(target.stat().st_mode))
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                tmp.unlink()
            raise
    except OSError as exc:
        raise ProblemError(f"{p}: cannot be written ({exc.strerror or exc})") from None


def _dense(problem: LCP) -> np.ndarray:
    """The problem's matrix as a dense array, which a lazy or sparse
    operator of a large problem may not fit in memory as."""
    try:
        return problem.operator.to_dense()
    except MemoryError:
        n = problem.n
        raise ProblemError(
            f"problem: its {n} x {n} matrix does not fit in memory as a dense array "
            f"({8 * n * n / 1e9:.3g} GB), as this format stores it"
        ) from None


def write_siconos_lcp(path: PathLike, problem: LCP, comment: str = "") -> None:
    """Write a plain LCP in the Siconos dense layout (column-major), the
    format :func:`read_siconos_lcp` reads.

    Parameters
    ----------
    path : str or path-like
        The file to write.
    problem : LCP
        A plain LCP.
    comment : str, optional
        Free text written after ``q`` (Siconos ignores it), in UTF-8.

    Raises
    ------
    ProblemError
        If the problem has equality rows or bounds (the Siconos LCP format
        cannot express them; use :func:`save_npz`), if ``path`` names a
        ``.npz`` file or contains ``mlcp`` (:func:`load` would read it with
        another reader), or if the file cannot be written. An existing file
        is replaced only once the new one is complete.
    ParameterError
        If ``comment`` is not a string, holds numbers only (which
        :func:`read_siconos_lcp` takes for the data of an MLCP file), a NUL
        character (binary data to the reader) or a character that UTF-8
        cannot encode (a lone surrogate, as :func:`os.fsdecode` makes of a
        byte that is not UTF-8).
    """
    _check_problem(path, problem, "write_siconos_lcp")
    if not isinstance(comment, str):
        raise ParameterError(f"comment: must be a str, got {type(comment).__name__}")
    if _all_numbers(comment.split()):
        raise ParameterError(
            f"comment: {comment!r} holds numbers only, which read_siconos_lcp would take "
            "for the data of an MLCP file; add a word to it"
        )
    if "\x00" in comment:
        raise ParameterError(
            "comment: holds a NUL character, which makes the file binary data to "
            "read_siconos_lcp; remove it"
        )
    try:
        text = comment.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ParameterError(
            f"comment: {comment[exc.start : exc.end]!r} at position {exc.start} cannot be "
            f"written in UTF-8 ({exc.reason}; a lone surrogate is what os.fsdecode makes of "
            "a byte that is not UTF-8)"
        ) from None
    p = _as_path(path)
    other = (
        "a .npz archive"
        if p.suffix.lower() == ".npz"
        else "a Siconos MLCP file"
        if "mlcp" in p.name.lower()
        else ""
    )
    if other:
        raise ProblemError(
            f"{p}: io.load and binlin solve read a file of this name as {other}, not as the "
            "LCP file written; choose a name without 'mlcp' and not ending in .npz"
        )
    if problem.free.any() or problem.is_box:
        raise ProblemError(
            "problem: the Siconos LCP format holds plain LCPs only; "
            "use save_npz for an MLCP or box LCP"
        )
    n = problem.n
    M = _dense(problem)

    def write(fh: Any) -> None:
        # a column at a time: the text of a large M is 24 bytes an entry
        fh.write(f"{n}\n0\n{n}\n{n}\n{n}\t{n}\n".encode())
        for col in (*M.T, problem.q):
            fh.write((" ".join(f"{v:.17e}" for v in col) + "\n").encode())
        if comment:
            fh.write(text + b"\n")

    _written(path, write)


def save_npz(path: PathLike, problem: LCP) -> None:
    """Save a problem to ``.npz`` (keys in the module docstring); a sparse
    ``M`` stays sparse, any other operator is stored dense.

    Parameters
    ----------
    path : str or path-like
        The file to write, exactly as given (no ``.npz`` is appended).
    problem : LCP
        The problem to save.

    Raises
    ------
    ProblemError
        If ``path`` is a directory or cannot be written. An existing file
        is replaced only once the new one is complete.
    """
    _check_problem(path, problem, "save_npz")
    op = problem.operator
    arrays: dict[str, Any] = {
        "q": problem.q,
        "free": problem.free,
        "lower": problem.lower,
        "upper": problem.upper,
        "name": np.array(problem.name),
        # declared False on a symmetric M, it is not found again from M
        "symmetric": np.array(problem.symmetric),
    }
    if isinstance(op, SparseOperator):
        S = op.M.tocsc()
        arrays.update(
            M_data=S.data, M_indices=S.indices, M_indptr=S.indptr, M_shape=np.array(S.shape)
        )
    else:
        arrays["M"] = op.M if isinstance(op, DenseOperator) else _dense(problem)
    # through an open file, since numpy appends ".npz" to a path without it
    # (and load would then not find the file under the name given)
    _written(path, lambda fh: np.savez(fh, **arrays))


def load_npz(path: PathLike) -> LCP:
    """Load a problem written by :func:`save_npz` (or any ``.npz`` with at
    least ``M`` and ``q``).

    Parameters
    ----------
    path : str or path-like
        The ``.npz`` file; its keys are in the module docstring. Arrays are
        read without pickles, so a file from elsewhere runs no code.

    Returns
    -------
    LCP
        Sparse if the file stores the sparse keys; named by ``name`` if
        stored, else after the file's stem.

    Raises
    ------
    ProblemError
        If the file is missing, is not a zip archive or numpy cannot read it
        (damaged, encrypted), lacks ``M`` or ``q``, holds both a dense ``M``
        and sparse keys, has sparse index or shape arrays that are not
        integers or do not fit together or store an entry twice (scipy
        would add them up), a ``free`` that is not a mask (row indices are
        not read: with 0/1 integers the two readings differ), a ``name``
        that is not text, a ``symmetric`` that is not a boolean, arrays of
        something else than numbers (text, dates, records), or holds an
        invalid problem.
    """
    return _load_npz(_existing_file(path), None)


def _load_npz(p: Path, raw: bytes | None) -> LCP:
    if raw is None and p.is_fifo():  # zipfile seeks, which a pipe cannot
        raw = _read_bytes(p)
    magic = _head(p, raw)
    # numpy reads any other file as a .npy array or a pickle, and its error
    # would advise allow_pickle, which binlin never sets
    if magic not in _ZIP_MAGIC:
        single = " (it holds a single .npy array)" if magic == b"\x93NUM" else ""
        raise ProblemError(f"{p}: not a .npz (zip) archive{single}")
    try:
        with np.load(p if raw is None else BytesIO(raw), allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except Exception as exc:
        # a damaged archive fails in zipfile, zlib or numpy's header parser,
        # with errors of many types (RuntimeError for an encrypted member,
        # NotImplementedError, zlib.error, tokenize.TokenError, ...)
        raise ProblemError(
            f"{p}: not a readable .npz file ({str(exc) or type(exc).__name__})"
        ) from None
    sparse_keys = [k for k in ("M_data", "M_indices", "M_indptr", "M_shape") if k in data]
    if "M" in data and sparse_keys:
        raise ProblemError(
            f"{p}: holds both a dense M and the sparse keys {sparse_keys}; keep one of the two"
        )
    if "q" not in data or ("M" not in data and "M_data" not in data):
        raise ProblemError(
            f"{p}: needs the keys 'M' (or M_data, M_indices, M_indptr, M_shape) and 'q'; "
            f"found {sorted(data)}"
        )
    if "M" in data:
        M: Any = data["M"]
    else:
        missing = [k for k in ("M_indices", "M_indptr", "M_shape") if k not in data]
        if missing:
            raise ProblemError(f"{p}: sparse M is missing the keys {missing}")
        not_int = [
            k for k in ("M_indices", "M_indptr", "M_shape") if data[k].dtype.kind not in "iu"
        ]
        if not_int:
            raise ProblemError(
                f"{p}: the sparse M needs integer arrays for {not_int} "
                f"(found dtypes {[str(data[k].dtype) for k in not_int]})"
            )
        try:
            M = sp.csc_matrix(
                (data["M_data"], data["M_indices"], data["M_indptr"]),
                shape=tuple(int(s) for s in np.ravel(data["M_shape"])),
            )
        except (TypeError, ValueError) as exc:
            raise ProblemError(f"{p}: the sparse M is inconsistent ({exc})") from None
    try:
        problem = LCP(
            M,
            data["q"],
            free=_npz_mask(data.get("free")),
            lower=data.get("lower"),
            upper=data.get("upper"),
            symmetric=_npz_flag(data.get("symmetric")),
            name=_npz_name(data.get("name"), p.stem),
        )
        if sp.issparse(M):  # its structure checked by the LCP's operator
            _stored_once(M)
        return problem
    except ProblemError as exc:
        raise ProblemError(f"{p}: {exc}") from None


def _stored_once(M: sp.csc_matrix) -> None:
    """Refuse a sparse ``M`` that stores an entry twice: scipy adds them
    up, a matrix other than the file's (as the Siconos reader refuses a
    block stored twice)."""
    cols = np.repeat(np.arange(M.shape[1]), np.diff(M.indptr))
    order = np.lexsort((M.indices, cols))
    rows, cols = M.indices[order], cols[order]
    twice = np.flatnonzero((rows[1:] == rows[:-1]) & (cols[1:] == cols[:-1]))
    if twice.size:
        i, j = int(rows[twice[0]]), int(cols[twice[0]])
        raise ProblemError(
            f"the sparse M stores the entry ({i}, {j}) more than once (M_indices holds row {i} "
            f"twice in column {j}), which would be added up; store each entry once"
        )


def _npz_mask(free: np.ndarray | None) -> np.ndarray | None:
    """The ``free`` key as the boolean mask the format stores. An array of
    0s and 1s is that mask too (``np.savez`` of an int mask, another tool's
    file); :class:`~binlin.LCP` would read integers as row indices, which for
    ``[0, 1]`` or ``[1, 0]`` is another problem."""
    if free is None or free.dtype == bool:
        return free
    if free.dtype.kind in "iuf" and free.ndim == 1 and np.all((free == 0) | (free == 1)):
        return free != 0
    raise ProblemError(
        f"the key 'free' must be a boolean mask of the equality rows, one entry per row "
        f"(0s and 1s are read as that mask; row indices are not), got {free.dtype} values of "
        f"shape {free.shape}"
    )


def _npz_flag(flag: np.ndarray | None) -> bool | None:
    """The ``symmetric`` key: one boolean, or None when not stored."""
    if flag is None:
        return None
    if flag.dtype != bool or flag.ndim != 0:
        raise ProblemError(
            f"the key 'symmetric' must be one boolean, got {flag.dtype} values of shape "
            f"{flag.shape}"
        )
    return bool(flag)


def _npz_name(name: np.ndarray | None, default: str) -> str:
    """The ``name`` key: one text string (``np.savez`` of a str), or
    ``default`` when not stored. ``str()`` of any other array would be a
    name too (``"b'abc'"`` of bytes)."""
    if name is None:
        return default
    if name.dtype.kind != "U" or name.ndim != 0:
        raise ProblemError(
            f"the key 'name' must be one text string, got {name.dtype} values of shape {name.shape}"
        )
    return str(name[()])


def load(path: PathLike, form: str | None = None) -> LCP:
    """Load a problem, choosing the reader by the file's name and kind.

    A ``.npz`` name or a zip archive (what :func:`save_npz` writes, under
    any name) uses :func:`load_npz`; any other file is a Siconos text file,
    read by :func:`read_siconos_mlcp` when its name contains ``mlcp`` or a
    ``form`` is given, and by :func:`read_siconos_lcp` otherwise. (The two
    layouts can share their first numbers, so the Siconos reader is not
    guessed from the content; when the reader chosen fails on a file that
    the other reads, its error says so.) A pipe is read to its end first.

    Parameters
    ----------
    path : str or path-like
        A ``.npz``, ``*mlcp*`` or other Siconos ``.dat`` file, or a pipe.
    form : {None, "auto", "whole", "blocks"}, optional
        Read a Siconos file as an MLCP file in this form
        (:func:`read_siconos_mlcp`) whatever its name: a pipe has no
        ``mlcp`` in its name. Refused for a ``.npz`` file.

    Returns
    -------
    LCP
        As the reader chosen returns it (an MLCP file's ``"auto"`` form
        without ``form``).

    Raises
    ------
    ProblemError
        If the file is missing, ``form`` is not one of the three strings or
        is given for a ``.npz`` file, or as the reader chosen raises.
    """
    if form is not None:
        _check_form(form)
    p = _existing_file(path)
    # a pipe can be read once only: its bytes choose the reader and are read
    raw = _read_bytes(p) if p.is_fifo() else None
    if _is_npz(p, raw):
        if form is not None:
            raise ProblemError(
                f"{p}: is a .npz file, which holds one form of its problem; form= "
                "(binlin solve --form) chooses the form of a Siconos MLCP file only"
            )
        return _load_npz(p, raw)
    tk = _Tokens(p, raw)
    if form is None and "mlcp" not in p.name.lower():
        return _read_lcp(tk)
    return _read_mlcp(tk, form or "auto")


def _is_npz(path: Path, raw: bytes | None = None) -> bool:
    """Whether :func:`load` reads ``path`` with :func:`load_npz`: a ``.npz``
    name, or a file that starts as a zip archive does. ``raw``: the bytes of
    a pipe already read; a pipe's first bytes cannot be looked at without
    consuming them, so without ``raw`` a pipe is judged by its name."""
    if path.suffix.lower() == ".npz":
        return True
    if raw is None and not path.is_file():
        return False
    return _head(path, raw) in _ZIP_MAGIC


def list_examples() -> list[str]:
    """Names of the example problems shipped in ``binlin/data``."""
    return sorted(f.name for f in _DATA.iterdir() if f.suffix in (".npz", ".dat"))


def example_path(name: str) -> Path:
    """Path of a shipped example problem (``name`` with or without its
    extension; without it, the first of :func:`list_examples` in
    alphabetical order: ``example_lcp`` is ``example_lcp.dat``).

    Parameters
    ----------
    name : str
        A name of :func:`list_examples`, with or without its extension.

    Raises
    ------
    ProblemError
        If ``name`` is not a str, or no shipped example has that name.

    Examples
    --------
    >>> from binlin import io
    >>> io.example_path("contact_mlcp").name
    'contact_mlcp.npz'
    """
    names = list_examples()
    if not isinstance(name, str):
        raise ProblemError(
            f"name: must be a str, one of {', '.join(names)}, got {type(name).__name__}"
        )
    for cand in names:
        if name in (cand, Path(cand).stem):
            return _DATA / cand
    raise ProblemError(f"name: no shipped example {name!r}; choose one of {', '.join(names)}")
