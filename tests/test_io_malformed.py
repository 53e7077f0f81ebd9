"""binlin.io on damaged, ambiguous and odd files: every failure is a
ProblemError (or ParameterError) naming the file or the argument."""

from __future__ import annotations

import os
import struct
import zipfile
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

import binlin
from binlin import cli, io
from binlin.errors import ParameterError, ProblemError


def _plain(tmp_path: Path) -> bytes:
    path = tmp_path / "ok.npz"
    io.save_npz(path, binlin.LCP(np.eye(2), [1.0, 1.0]))
    return path.read_bytes()


def _central_directory(raw: bytes, offset: int, value: int, set_bits: bool) -> bytes:
    """``raw`` with one byte of every central-directory entry changed."""
    out = bytearray(raw)
    i = out.find(b"PK\x01\x02")
    while i >= 0:
        out[i + offset] = (out[i + offset] | value) if set_bits else value
        i = out.find(b"PK\x01\x02", i + 4)
    return bytes(out)


def _bad_deflate(tmp_path: Path) -> bytes:
    """A compressed archive whose first member starts with a reserved
    deflate block type (zlib.error when read)."""
    path = tmp_path / "c.npz"
    np.savez_compressed(path, M=np.eye(2), q=np.ones(2))
    raw = bytearray(path.read_bytes())
    name_len, extra_len = struct.unpack("<HH", raw[26:30])
    raw[30 + name_len + extra_len] = 0xFF
    return bytes(raw)


def _unterminated_header(tmp_path: Path) -> bytes:
    """An archive whose .npy header dict is cut short (tokenize.TokenError)."""
    path = tmp_path / "h.npz"
    head = b"{'descr': '<f8', 'fortran_order': False, 'shape': (2,"
    head = head.ljust(63) + b"\n"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("q.npy", b"\x93NUMPY\x01\x00" + struct.pack("<H", len(head)) + head + bytes(16))
    return path.read_bytes()


@pytest.mark.parametrize(
    "kind, detail",
    [
        ("encrypted", "encrypted"),
        ("strong", "strong encryption"),
        ("version", "zip file version"),
        ("deflate", "invalid block type"),
        ("header", "EOF in multi-line statement"),
    ],
)
def test_damaged_archives_are_problem_errors_naming_the_file(tmp_path, capsys, kind, detail):
    # RuntimeError, NotImplementedError, zlib.error and tokenize.TokenError
    # from zipfile, zlib and numpy's header parser
    if kind == "deflate":
        raw = _bad_deflate(tmp_path)
    elif kind == "header":
        raw = _unterminated_header(tmp_path)
    else:
        offset, value, set_bits = {
            "encrypted": (8, 1, True),
            "strong": (8, 64, True),
            "version": (6, 173, False),
        }[kind]
        raw = _central_directory(_plain(tmp_path), offset, value, set_bits)
    path = tmp_path / f"{kind}.npz"
    path.write_bytes(raw)
    for read in (io.load, io.load_npz):
        with pytest.raises(ProblemError, match=f"{kind}.npz: not a readable .npz file .*{detail}"):
            read(path)
    assert cli.main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a readable .npz file" in err


def test_a_text_file_named_npz_is_not_a_zip_archive_and_no_pickle_advice(tmp_path):
    path = tmp_path / "text.npz"
    path.write_text("1 0 1 1\n")
    with pytest.raises(ProblemError, match=r"text.npz: not a \.npz \(zip\) archive$") as info:
        io.load(path)
    assert "pickle" not in str(info.value)


def test_save_npz_writes_exactly_the_path_given(tmp_path):
    p = binlin.LCP(np.eye(2), [1.0, 2.0], name="p")
    for name in ("noext", "problem.dat"):
        io.save_npz(tmp_path / name, p)
        assert (tmp_path / name).is_file() and not (tmp_path / f"{name}.npz").exists()
        np.testing.assert_array_equal(io.load_npz(tmp_path / name).q, p.q)
    io.save_npz(str(tmp_path / "noext"), p)  # a str path as well
    assert not (tmp_path / "noext.npz").exists()


def test_save_npz_refuses_a_directory(tmp_path):
    p = binlin.LCP(np.eye(2), [1.0, 2.0])
    for write in (io.save_npz, io.write_siconos_lcp):
        with pytest.raises(ProblemError, match=f"{tmp_path}: cannot be written"):
            write(tmp_path, p)
    assert not tmp_path.with_name(tmp_path.name + ".npz").exists()


def test_write_siconos_lcp_refuses_a_comment_that_is_not_a_string(tmp_path):
    p = binlin.LCP(np.eye(2), [1.0, 2.0])
    with pytest.raises(ParameterError, match="comment: must be a str, got int"):
        io.write_siconos_lcp(tmp_path / "x.dat", p, comment=5)
    assert not (tmp_path / "x.dat").exists()
    io.write_siconos_lcp(tmp_path / "x.dat", p, comment="from a test")
    assert (tmp_path / "x.dat").read_text().endswith("from a test\n")


@pytest.mark.parametrize(
    "content, item",
    [
        ("1_0 0 1 1 1 1 2.0 1.0\n", "expected an integer for n"),
        ("1 0 1 1 1 1 2_0 1.0\n", "'2_0' is not a number"),
        ("\u0661 0 1 1 1 1 2.0 1.0\n", "expected an integer for n"),
        ("1 0 1 1 1 1 \u0662.0 1.0\n", "is not a number"),
        ("1 0 1 1 1 1 0x10 1.0\n", "'0x10' is not a number"),
    ],
)
def test_siconos_numbers_are_ascii_c_numbers_only(tmp_path, content, item):
    path = tmp_path / "lcp_odd.dat"
    path.write_text(content, encoding="utf-8")
    with pytest.raises(ProblemError, match=f"lcp_odd.dat: .*{item}"):
        io.read_siconos_lcp(path)


def test_siconos_c_style_numbers_are_read(tmp_path):
    path = tmp_path / "lcp_c.dat"
    path.write_text("2 0 2 2 +2 2\n2. -.5E+0\n1e0 +3.25e-1\n-1 .5\n")
    p = io.read_siconos_lcp(path)
    np.testing.assert_array_equal(p.operator.to_dense(), [[2.0, 1.0], [-0.5, 0.325]])
    np.testing.assert_array_equal(p.q, [-1.0, 0.5])
    path.write_text("1 0 1 1 1 1 nan 1\n")
    with pytest.raises(ProblemError, match="NaN or infinite"):
        io.read_siconos_lcp(path)


def test_mlcp_blocks_is_comp_must_mark_n_equality_rows(tmp_path):
    path = tmp_path / "whole_mlcp.dat"
    # n = 1, m = 1, but the one block of both rows is flagged as equality rows
    path.write_text("1 0 1 1\n0 2\n0\n0 2 2 2 2 1 0 0 1 1 1\n")
    with pytest.raises(ProblemError, match=r"whole_mlcp.dat: .*2 equality rows, but n = 1"):
        io.read_siconos_mlcp(path)
    path.write_text("1 0 1 1\n0 1 2\n1 0\n0 2 2 2 2 1 0 0 1 1 1\n")  # second row free: fine
    assert io.read_siconos_mlcp(path).free.tolist() == [False, True]


def _sparse_keys(**over):
    S = sp.csc_matrix(np.eye(2))
    keys = dict(
        M_data=S.data, M_indices=S.indices, M_indptr=S.indptr, M_shape=np.array(S.shape),
        q=np.ones(2),
    )  # fmt: skip
    keys.update(over)
    return keys


@pytest.mark.parametrize(
    "keys, fragment",
    [
        (_sparse_keys(M_shape=np.array([6.5, 2.0])), r"integer arrays for \['M_shape'\]"),
        (_sparse_keys(M_indices=np.array([0.0, 1.0])), r"integer arrays for \['M_indices'\]"),
        (_sparse_keys(M_indptr=np.array([0.0, 1.0, 2.0])), r"integer arrays for \['M_indptr'\]"),
        (_sparse_keys(M=np.eye(2)), "both a dense M and the sparse keys"),
        (dict(M=np.eye(2), M_shape=np.array([2, 2]), q=np.ones(2)), r"sparse keys \['M_shape'\]"),
    ],
)
def test_sparse_npz_keys_must_be_integers_and_unambiguous(tmp_path, keys, fragment):
    path = tmp_path / "sp.npz"
    np.savez(path, **keys)
    with pytest.raises(ProblemError, match=f"sp.npz: .*{fragment}"):
        io.load(path)


def test_sparse_npz_round_trip_still_loads(tmp_path):
    path = tmp_path / "sp.npz"
    np.savez(path, **_sparse_keys())
    p = io.load(path)
    assert sp.issparse(p.operator.M)
    np.testing.assert_array_equal(p.operator.to_dense(), np.eye(2))


def test_an_empty_path_is_named_empty_not_the_current_folder():
    # Path("") is ".", which was reported as ".: is a directory"
    path = ""
    for reader in (io.load, io.load_npz, io.read_siconos_lcp, io.read_siconos_mlcp):
        with pytest.raises(ProblemError, match="path: is empty"):
            reader(path)
    with pytest.raises(ProblemError, match="path: is empty"):
        io.save_npz(path, binlin.LCP(np.eye(1), [1.0]))


@pytest.mark.parametrize("reader", [io.read_siconos_lcp, io.read_siconos_mlcp])
def test_a_binary_file_given_to_a_text_reader_is_named_not_quoted(tmp_path, reader):
    # an .npz read as Siconos text once quoted its raw bytes in the message
    npz = tmp_path / "lcp_a.npz"
    io.save_npz(npz, binlin.LCP(np.eye(2), [1.0, 1.0]))
    with pytest.raises(ProblemError, match=r"not a Siconos text file \(a \.npz archive") as info:
        reader(npz)
    assert "\\x" not in str(info.value) and "PK" not in str(info.value)
    other = tmp_path / "lcp_b.dat"
    other.write_bytes(b"\x93NUMPY\x01\x00v\x00{'descr': '<f8'}")
    with pytest.raises(ProblemError, match=r"not a Siconos text file \(it holds binary data\)"):
        reader(other)


# -- the npz key `free` is a boolean mask: 0/1 integers are that mask, never row indices


@pytest.mark.parametrize("dtype", [np.int64, np.int8, np.uint8, np.float64])
@pytest.mark.parametrize("mask", [[0, 1], [1, 0], [1], [0, 0, 1], [1, 1, 0]])
def test_an_npz_free_of_zeros_and_ones_is_the_mask(tmp_path, dtype, mask):
    n = len(mask)
    rng = np.random.default_rng(n)
    G = rng.standard_normal((n, n))
    M, q = G @ G.T + n * np.eye(n), rng.standard_normal(n)
    path = tmp_path / "int_mask.npz"
    np.savez(path, M=M, q=q, free=np.array(mask, dtype=dtype))
    p = io.load(path)
    np.testing.assert_array_equal(p.free, np.array(mask, bool))
    sol, meant = binlin.solve(p), binlin.solve(binlin.LCP(M, q, free=np.array(mask, bool)))
    assert sol.success and meant.success
    np.testing.assert_allclose(sol.z, meant.z, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "free, fragment",
    [
        (np.array([0, 2]), r"the key 'free' must be a boolean mask .*int64 values of shape \(2,\)"),
        (np.array([[1, 0], [0, 1]]), r"the key 'free' must be a boolean mask .*shape \(2, 2\)"),
        (np.array(["a", "b"]), r"the key 'free' must be a boolean mask .*<U1"),
        (np.array(1), r"the key 'free' must be a boolean mask .*shape \(\)"),
        (np.array([0.5, 1.0]), r"the key 'free' must be a boolean mask"),
        (np.array([1]), r"free: a boolean mask must have length 2"),  # an index list, n = 2
    ],
)
def test_an_npz_free_that_is_not_a_mask_is_refused(tmp_path, free, fragment):
    path = tmp_path / "bad_mask.npz"
    np.savez(path, M=np.eye(2), q=np.ones(2), free=free)
    with pytest.raises(ProblemError, match=f"bad_mask.npz: {fragment}"):
        io.load(path)


# -- an MLCP file whose two forms differ is refused by form="auto"

TWO_FORMS = """1 1 1 2
0 1 3
0 1
0 3 3 3 3
1 0 0 2 1 0 0 0.5 1
-1 1 -3
1
1 0.5 0 1
2 0
0 0
-1
1 -3
"""


@pytest.mark.parametrize(
    "old, new, fragment",
    [
        ("1 0.5 0 1\n", "1 0.6 0 1\n", r"M\[1, 2\] is 0.5 in the whole-matrix form and 0.6"),
        ("\n1 -3\n", "\n1 5\n", r"q\[2\] is -3.0 in the whole-matrix form and 5.0"),
        ("\n-1\n1 -3\n", "\n-1.001\n1 -3\n", r"q\[0\] is -1.0 .* and -1.001"),
        ("2 0\n0 0\n", "2 0\n0 1e-300\n", r"M\[2, 0\] is 0.0 .* and 1e-300"),
        ("\n-1\n1 -3\n", "\n-1\n1 nan\n", r"q\[2\] is -3.0 .* and nan"),
    ],
)
def test_mlcp_forms_that_disagree_are_refused_by_auto(tmp_path, old, new, fragment):
    path = tmp_path / "two_mlcp.dat"
    content = TWO_FORMS[::-1].replace(old[::-1], new[::-1], 1)[::-1]  # the block form's copy
    assert content != TWO_FORMS
    path.write_text(content)
    with pytest.raises(
        ProblemError,
        match=f"two_mlcp.dat: the whole-matrix form and the block "
        f"form describe different problems: {fragment}",
    ) as info:
        io.read_siconos_mlcp(path)
    assert "form='whole' or form='blocks'" in str(info.value)
    assert io.read_siconos_mlcp(path, form="whole").n == 3  # the way out the message names
    if "nan" not in new:
        assert io.read_siconos_mlcp(path, form="blocks").n == 3


@pytest.mark.parametrize(
    "content",
    [
        # the block form printed with six digits: rounding, not another problem
        TWO_FORMS.replace("1 0.5 0 1\n", "1 0.500001 0 1\n").replace("\n1 -3\n", "\n1 -2.99999\n"),
        # the whole form with its equality row last, in sparse block storage
        "1 1 1 2\n0 2 3\n1 0\n1 3 3\n1 1 1\n3\n3\n2\n1\n0 1\n0\n0 1 0 2 0.5 1 0 0 0 1\n"
        "1 -3 -1\n1\n1 0.5 0 1\n2 0\n0 0\n-1\n1 -3\n",
    ],
)
def test_mlcp_forms_that_agree_are_read(tmp_path, content):
    path = tmp_path / "agree_mlcp.dat"
    path.write_text(content)
    auto, blocks = io.read_siconos_mlcp(path), io.read_siconos_mlcp(path, form="blocks")
    assert auto.n == blocks.n == 3 and auto.free.sum() == 1
    order = np.concatenate([np.flatnonzero(auto.free), np.flatnonzero(~auto.free)])
    np.testing.assert_allclose(
        auto.operator.to_dense()[np.ix_(order, order)], blocks.operator.to_dense(), rtol=1e-5
    )
    np.testing.assert_allclose(auto.q[order], blocks.q, rtol=1e-5)


# -- declared sizes beyond what the file holds are refused before allocating

BIG = 10**15  # numpy cannot even reserve memory for this many entries


@pytest.mark.parametrize(
    "name, content",
    [
        ("lcp_sbm.dat", f"{BIG} 1 {BIG} {BIG} 0 1\n"),  # no stored block
        # one 1 x 1 block on a BIG x BIG matrix
        (
            "lcp_tiny_block.dat",
            f"{BIG} 1 {BIG} {BIG}\n1 2 2\n1 {BIG}\n1 {BIG}\n3 1\n0 1 1\n0\n0 5\n1\n",
        ),
        ("sbm_mlcp.dat", f"1 0 0 {BIG}\n0 {BIG}\n1\n1 {BIG} {BIG} 0 1\n"),
        ("dense_mlcp.dat", f"1 0 0 {BIG}\n0 {BIG}\n1\n0 1 1 1 1 2.0\n1.0\n"),  # n + m alone
    ],
)
def test_huge_declared_sizes_are_refused_before_allocating(tmp_path, capsys, name, content):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(ProblemError, match=f"{name}: .*{BIG}"):
        io.load(path)
    assert cli.main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{name}: " in err


# -- what io.load reads: a .npz under any name, pipes; an MLCP file renamed


@pytest.mark.parametrize("name", ["problem.dat", "problem", "problem.bin", "x_mlcp.dat"])
def test_load_reads_an_npz_saved_under_any_name(tmp_path, capsys, name):
    p = binlin.LCP(np.eye(2), [-1.0, 1.0], free=[1], name="p")
    path = tmp_path / name
    io.save_npz(path, p)
    back = io.load(path)
    np.testing.assert_array_equal(back.q, p.q)
    np.testing.assert_array_equal(back.free, p.free)
    assert cli.main(["solve", str(path)]) == 0
    capsys.readouterr()
    assert cli.main(["solve", str(path), "--form", "auto"]) == 2
    err = capsys.readouterr().err
    assert "form= (binlin solve --form) chooses the form of a Siconos MLCP file only" in err
    with pytest.raises(ProblemError, match="read it with binlin.io.load or binlin.io.load_npz"):
        io.read_siconos_lcp(path)


def _through_a_pipe(tmp_path: Path, data: bytes) -> Path:
    """A named pipe that a thread fills with ``data`` once it is opened."""
    import threading

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)

    def write() -> None:
        with open(fifo, "wb") as fh:
            fh.write(data)

    threading.Thread(target=write, daemon=True).start()
    return fifo


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes here")
@pytest.mark.parametrize("kind", ["lcp", "mlcp", "npz"])
def test_a_pipe_is_read_like_a_file(tmp_path, kind):
    from test_io import MLCP

    p = binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-1.0, 1.0])
    if kind == "lcp":
        io.write_siconos_lcp(tmp_path / "f.dat", p, comment="a comment")
        data = (tmp_path / "f.dat").read_bytes()
    elif kind == "npz":
        io.save_npz(tmp_path / "f.npz", p)
        data = (tmp_path / "f.npz").read_bytes()
    else:
        data = MLCP.encode()
    fifo = _through_a_pipe(tmp_path, data)
    got = io.read_siconos_mlcp(fifo) if kind == "mlcp" else io.load(fifo)
    if kind == "mlcp":
        assert got.n == 3 and got.free.tolist() == [True, False, False]
    else:
        np.testing.assert_array_equal(got.operator.to_dense(), p.operator.to_dense())
        np.testing.assert_array_equal(got.q, p.q)


@pytest.mark.skipif(not Path("/dev/null").exists(), reason="no /dev/null")
def test_a_device_is_named_not_a_regular_file_not_missing():
    for reader in (io.load, io.load_npz, io.read_siconos_lcp, io.read_siconos_mlcp):
        with pytest.raises(ProblemError, match="/dev/null: is not a regular file or a pipe"):
            reader("/dev/null")


RENAMED_MLCP = "1 1 1 1\n0 1 2\n0 1\n0 2 2 2 2 2 1 1 2\n-1 -1\n2\n2\n1\n1\n-1\n-1\n"


def test_an_mlcp_file_without_mlcp_in_its_name_is_not_read_as_a_small_lcp(tmp_path, capsys):
    # as an LCP, "1 1 1 1 0 1" is one zone in sparse storage with q = 1,
    # and the remaining numbers would be its comment
    path = tmp_path / "renamed.dat"
    path.write_text(RENAMED_MLCP)
    with pytest.raises(
        ProblemError, match="renamed.dat: 20 numbers follow q .*looks like a Siconos MLCP"
    ):
        io.load(path)
    p = io.read_siconos_mlcp(path)
    assert p.n == 2 and p.free.tolist() == [True, False]
    assert cli.main(["solve", str(path), "--form", "auto"]) == 0
    capsys.readouterr()
    # a text comment after q, and numbers within it, are still a comment
    path.write_text("1 0 1 1 1 1 2.0 -1.0\nExample 4.4.7 CPS 2009\n")
    assert io.load(path).n == 1


def test_write_siconos_lcp_refuses_a_comment_of_numbers_only(tmp_path):
    p = binlin.LCP(np.eye(2), [1.0, 2.0])
    with pytest.raises(ParameterError, match="comment: '42 7' holds numbers only"):
        io.write_siconos_lcp(tmp_path / "x.dat", p, comment="42 7")
    io.write_siconos_lcp(tmp_path / "x.dat", p, comment="run 42")
    assert io.load(tmp_path / "x.dat").n == 2


@pytest.mark.parametrize(
    "form", [np.array([]), np.array(["auto", "whole"]), np.array("auto"), None, 1]
)
def test_an_mlcp_form_that_is_not_a_str_is_refused(tmp_path: Path, form) -> None:
    """A form in a numpy array met `in`: numpy's "truth value of an array is
    ambiguous" ValueError."""
    path = tmp_path / "x_mlcp.dat"  # the option is checked before the file is read
    with pytest.raises(ProblemError, match=r"^form: must be 'auto', 'whole' or 'blocks'"):
        io.read_siconos_mlcp(path, form=form)


@pytest.mark.parametrize(
    "name", [np.array([]), np.array(["example_lcp"]), None, 3, Path("example_lcp")]
)
def test_an_example_name_that_is_not_a_str_is_refused(name) -> None:
    with pytest.raises(ProblemError, match=r"^name: must be a str, one of contact_mlcp.npz"):
        io.example_path(name)
    assert io.example_path("example_lcp").name == "example_lcp.dat"


def test_an_mlcp_file_read_as_an_lcp_says_so_whatever_the_lcp_reader_meets(tmp_path):
    """Most MLCP files fail as an LCP on their sizes (``st1 st2 n m`` read as
    ``n storageType size0 size1``), long before any number after q."""
    from test_io import MLCP

    path = tmp_path / "renamed.dat"
    path.write_text(MLCP)
    with pytest.raises(ProblemError) as info:
        io.load(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: M is 1 x 2 but n = 1")
    assert "the file looks like a Siconos MLCP file (it reads as one)" in msg
    assert "binlin solve FILE --form auto" in msg
    assert io.load(path, form="auto").free.tolist() == [True, False, False]
    # a broken LCP that is no MLCP file either gets no hint
    path.write_text("2 0 2 2 2 2 1 0 0 1 -1\n")
    with pytest.raises(ProblemError) as info:
        io.load(path)
    assert "truncated" in str(info.value) and "MLCP" not in str(info.value)


def test_an_lcp_file_read_as_an_mlcp_says_so(tmp_path):
    lcp = io.example_path("example_lcp.dat")
    for read in (lambda: io.read_siconos_mlcp(lcp), lambda: io.load(lcp, form="blocks")):
        with pytest.raises(ProblemError, match="looks like a Siconos LCP file .*read_siconos_lcp"):
            read()
    assert io.load(lcp).n == 6


def test_load_with_a_form_reads_an_mlcp_file_of_any_name_and_refuses_an_npz(tmp_path):
    from test_io import MLCP

    path = tmp_path / "noname.dat"
    path.write_text(MLCP)
    for form in ("auto", "whole", "blocks"):
        assert io.load(path, form=form).n == 3
    with pytest.raises(ProblemError, match="^form: must be 'auto', 'whole' or 'blocks'"):
        io.load(path, form="both")
    npz = tmp_path / "p.dat"  # a zip archive under a Siconos name
    io.save_npz(npz, binlin.LCP(np.eye(2), [-1.0, 1.0]))
    with pytest.raises(ProblemError, match="p.dat: is a .npz file.*MLCP file only"):
        io.load(npz, form="auto")


@pytest.mark.parametrize(
    "magic, tool, cat",
    [
        (b"\x1f\x8b\x08\x00", "gzip", "zcat"),
        (b"BZh91AY&SY", "bzip2", "bzcat"),
        (b"\xfd7zXZ\x00\x00", "xz", "xzcat"),
        (b"\x28\xb5\x2f\xfd\x00", "zstd", "zstdcat"),
    ],
)
def test_a_compressed_file_is_named_with_the_way_to_read_it(tmp_path, magic, tool, cat):
    path = tmp_path / "lcp_x.dat.z"
    path.write_bytes(magic + b"\x01\x02 binary")
    with pytest.raises(ProblemError, match=rf"it is {tool}-compressed: .*<\({cat} FILE\)"):
        io.load(path)


def test_a_byte_order_mark_before_the_first_number_is_skipped(tmp_path):
    text = io.example_path("example_lcp.dat").read_text()
    path = tmp_path / "bom.dat"
    path.write_bytes(b"\xef\xbb\xbf" + text.encode())
    np.testing.assert_array_equal(io.load(path).q, io.load(io.example_path("example_lcp.dat")).q)


def test_the_numbers_of_a_large_chunk_read_as_float_reads_each_token(tmp_path):
    """The whole block is parsed at once; the values are float()'s, bitwise,
    for random 17-digit values and for the odd spellings a file may use."""
    rng = np.random.default_rng(12)
    n = 40
    tokens = [f"{v:.17e}" for v in rng.standard_normal(n * n) * 10.0 ** rng.integers(-300, 300)]
    odd = ["1.", ".5", "+3", "-0", "5e-324", "2.4703282292062328e-324", "1E+2", "007"]
    tokens[: len(odd)] = odd
    path = tmp_path / "lcp_big.dat"
    path.write_text(f"{n} 0 {n} {n} {n} {n}\n" + " ".join(tokens) + "\n" + "1 " * n + "\n")
    M = io.load(path).operator.to_dense()
    expected = np.array([float(t) for t in tokens]).reshape((n, n), order="F")
    assert M.tobytes() == expected.tobytes()


@pytest.mark.parametrize(
    "token, match",
    [
        ("1e", r"'1e' is not a number"),
        ("+", r"'\+' is not a number"),
        ("1.2.3", r"'1.2.3' is not a number"),
        ("1_0", r"'1_0' is not a number"),
        ("0x10", r"'0x10' is not a number"),
        ("1.0D+00", r"'1.0D\+00' is not a number"),
        ("inf", "M contains NaN or infinite values"),
        ("NaN", "M contains NaN or infinite values"),
    ],
)
def test_a_bad_token_deep_in_a_large_chunk_is_still_named(tmp_path, token, match):
    n = 30
    tokens = ["1.5"] * (n * n)
    tokens[n * n - 7] = token
    path = tmp_path / "lcp_bad.dat"
    path.write_text(f"{n} 0 {n} {n} {n} {n}\n" + " ".join(tokens) + "\n" + "1 " * n + "\n")
    with pytest.raises(ProblemError, match=match):
        io.load(path)


def _npz(path: Path, **arrays) -> Path:
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    return path


_STRUCT = np.zeros((2, 2), dtype=[("a", "f8")])


@pytest.mark.parametrize(
    "arrays, match",
    [
        ({"q": np.array(["2020-01-01", "2020-01-02"], dtype="M8[D]")}, "q: .*holds dates"),
        ({"M": np.array([[3, 0], [0, 1]], dtype="m8[s]")}, "M: .*holds durations"),
        ({"M": np.array([["1_000", "0"], ["0", "1"]])}, "M: .*holds text"),
        ({"M": np.array([[b"2", b"0"], [b"0", b"1"]])}, "M: .*holds bytes"),
        ({"M": _STRUCT}, "M: .*holds records"),
        ({"lower": np.array(["-1", "0"])}, "lower: .*holds text"),
        ({"name": np.array(b"abc")}, "the key 'name' must be one text string, got |S3"),
        ({"name": np.array(5)}, "the key 'name' must be one text string, got int64"),
        ({"symmetric": np.array([True, False])}, "the key 'symmetric' must be one boolean"),
        ({"symmetric": np.array(1)}, "the key 'symmetric' must be one boolean"),
    ],
    ids=["datetime", "timedelta", "text", "bytes", "record", "text bound", "bytes name",
         "int name", "two flags", "int flag"],
)  # fmt: skip
def test_npz_arrays_that_are_not_numbers_are_refused_naming_the_key(tmp_path, arrays, match):
    data = {"M": np.eye(2), "q": np.array([-1.0, 1.0]), **arrays}
    path = _npz(tmp_path / "odd.npz", **data)
    with pytest.raises(ProblemError, match=rf"^{path}: {match}"):
        io.load(path)


def test_npz_sparse_data_that_are_text_are_refused(tmp_path):
    path = _npz(
        tmp_path / "st.npz",
        M_data=np.array(["1e0", "2"]),
        M_indices=np.array([0, 1]),
        M_indptr=np.array([0, 1, 2]),
        M_shape=np.array([2, 2]),
        q=np.array([-1.0, 1.0]),
    )
    with pytest.raises(ProblemError, match=rf"^{path}: M: .*holds text"):
        io.load(path)


def test_npz_sparse_entry_stored_twice_is_refused(tmp_path):
    keys = dict(M_indptr=np.array([0, 2, 3]), M_shape=np.array([2, 2]), q=np.array([-1.0, 1.0]))
    path = _npz(tmp_path / "dup.npz", M_data=np.ones(3), M_indices=np.array([1, 1, 1]), **keys)
    with pytest.raises(ProblemError, match=rf"^{path}: the sparse M stores the entry \(1, 0\)"):
        io.load(path)
    # unsorted row indices, each once, are one matrix
    path = _npz(tmp_path / "ok.npz", M_data=np.array([2.0, 1.0, 3.0]),
                M_indices=np.array([1, 0, 1]), **keys)  # fmt: skip
    np.testing.assert_array_equal(io.load(path).operator.to_dense(), [[1.0, 0.0], [2.0, 3.0]])


def test_npz_keeps_a_declared_symmetric_false(tmp_path):
    A = np.array([[2.0, 1.0], [1.0, 2.0]])
    for declared in (False, True, None):
        io.save_npz(tmp_path / "s.npz", binlin.LCP(A, [-1.0, 1.0], symmetric=declared))
        assert io.load(tmp_path / "s.npz").symmetric is (declared is not False)
    # a file without the key (another tool's) is detected
    assert io.load(_npz(tmp_path / "n.npz", M=A, q=np.array([-1.0, 1.0]))).symmetric is True


def test_the_npz_free_error_names_the_file_once(tmp_path):
    path = _npz(tmp_path / "fs.npz", M=np.eye(2), q=np.array([-1.0, 1.0]), free=np.array([2, 0]))
    with pytest.raises(ProblemError) as info:
        io.load(path)
    assert str(info.value).startswith(f"{path}: the key 'free' must be a boolean mask")
    assert str(info.value).count(str(path)) == 1


@pytest.mark.parametrize(
    "comment, match",
    [
        ("from file caf\udce9", r"comment: '\\udce9' at position 13 cannot be written in UTF-8"),
        ("a\x00b", "comment: holds a NUL character"),
    ],
)
def test_a_comment_that_cannot_be_written_is_refused_and_the_file_kept(tmp_path, comment, match):
    p = binlin.LCP(np.eye(2), [-1.0, 1.0])
    path = tmp_path / "keep.dat"
    io.write_siconos_lcp(path, p, comment="the first")
    before = path.read_bytes()
    with pytest.raises(ParameterError, match=match):
        io.write_siconos_lcp(path, p, comment=comment)
    assert path.read_bytes() == before
    io.write_siconos_lcp(path, p, comment="caf\xe9 \u2202")  # any other text, in UTF-8
    assert path.read_text(encoding="utf-8").endswith("caf\xe9 \u2202\n")
    assert io.load(path).n == 2


def test_a_write_that_fails_part_way_leaves_the_old_file(tmp_path, monkeypatch):
    p = binlin.LCP(np.eye(2), [-1.0, 1.0])
    path = tmp_path / "keep.npz"
    io.save_npz(path, p)
    before = path.read_bytes()

    def full_disk(fh, **arrays):
        fh.write(b"PK\x03\x04 half an archive")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez", full_disk)
    with pytest.raises(ProblemError, match=f"{path}: cannot be written \\(No space left"):
        io.save_npz(path, binlin.LCP(2 * np.eye(2), [-1.0, 1.0]))
    assert path.read_bytes() == before
    assert sorted(f.name for f in tmp_path.iterdir()) == ["keep.npz"]  # no temporary left


@pytest.mark.skipif(os.name != "posix", reason="POSIX permission bits and links")
@pytest.mark.parametrize("write", [io.save_npz, io.write_siconos_lcp])
def test_a_rewritten_file_keeps_its_permissions_and_its_links(tmp_path, write):
    p = binlin.LCP(np.eye(2), [-1.0, 1.0])
    target = tmp_path / "target.dat"
    write(target, p)
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask  # a new file: the umask's
    os.chmod(target, 0o640)
    link = tmp_path / "link.dat"
    link.symlink_to(target)
    write(link, binlin.LCP(3 * np.eye(2), [-1.0, 1.0]))
    assert link.is_symlink() and target.stat().st_mode & 0o777 == 0o640
    assert io.load(target).operator.to_dense()[0, 0] == 3.0
    assert sorted(f.name for f in tmp_path.iterdir()) == ["link.dat", "target.dat"]


@pytest.mark.parametrize("write", [io.save_npz, io.write_siconos_lcp])
def test_a_path_ending_with_a_separator_is_refused(tmp_path, write):
    with pytest.raises(ProblemError, match="ends with a path separator"):
        write(f"{tmp_path}/new.dat/", binlin.LCP(np.eye(2), [-1.0, 1.0]))
    assert not (tmp_path / "new.dat").exists()


@pytest.mark.parametrize("name, other", [("x.npz", "a .npz archive"), ("x_mlcp.dat", "MLCP")])
def test_write_siconos_lcp_refuses_a_name_load_gives_another_reader(tmp_path, name, other):
    with pytest.raises(ProblemError, match=f"{name}: io.load and binlin solve read .*{other}"):
        io.write_siconos_lcp(tmp_path / name, binlin.LCP(np.eye(2), [-1.0, 1.0]))
    assert not (tmp_path / name).exists()


def test_a_matrix_too_large_to_write_dense_is_a_problem_error(tmp_path, monkeypatch):
    p = binlin.LCP(sp.eye(3, format="csc"), [-1.0, 1.0, 1.0])

    def no_memory(self):
        raise MemoryError

    monkeypatch.setattr(type(p.operator), "to_dense", no_memory)
    with pytest.raises(ProblemError, match="its 3 x 3 matrix does not fit in memory"):
        io.write_siconos_lcp(tmp_path / "x.dat", p)
