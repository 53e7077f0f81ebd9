"""Reading and writing problems (binlin.io)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

import binlin
from binlin import io
from binlin import testing as T
from binlin.data import make_examples

EPS = np.finfo(float).eps


def _same_problem(a: binlin.LCP, b: binlin.LCP, rtol: float = 0.0) -> None:
    np.testing.assert_allclose(a.operator.to_dense(), b.operator.to_dense(), rtol=rtol, atol=0)
    np.testing.assert_allclose(a.q, b.q, rtol=rtol, atol=0)
    np.testing.assert_array_equal(a.free, b.free)
    np.testing.assert_array_equal(a.lower, b.lower)
    np.testing.assert_array_equal(a.upper, b.upper)


def test_column_major_dense(tmp_path):
    f = tmp_path / "lcp_small.dat"
    # values in file order 1 3 2 4 fill columns: M = [[1, 2], [3, 4]]
    f.write_text("2\n0\n2\n2\n2 2\n1 3\n2 4\n-1 -2\ncomment after q\n")
    p = io.read_siconos_lcp(f)
    np.testing.assert_array_equal(p.operator.to_dense(), [[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(p.q, [-1.0, -2.0])
    assert p.name == "lcp_small"


def test_sparse_block_storage(tmp_path):
    """Two block rows of sizes 1 and 2; blocks (0,0), (0,1), (1,1); each
    block column-major."""
    f = tmp_path / "lcp_sbm.dat"
    f.write_text(
        "3 1 3 3\n"
        "3 2 2\n"  # nbblocks, blocknumber0, blocknumber1
        "1 3\n1 3\n"  # cumulative row / column ends
        "3 3\n"  # filled1 = blocknumber0 + 1, filled2 = nbblocks
        "0 2 3\n0 1 1\n"  # row pointers, block columns
        "0\n5\n"  # block 0: 1 x 1
        "1\n6 7\n"  # block 1: 1 x 2
        "2\n1 2 3 4\n"  # block 2: 2 x 2, column-major -> [[1, 3], [2, 4]]
        "-1 -1 -1\n"
    )
    p = io.read_siconos_lcp(f)
    assert isinstance(p.operator, binlin.SparseOperator)
    np.testing.assert_array_equal(
        p.operator.to_dense(), [[5.0, 6.0, 7.0], [0.0, 1.0, 3.0], [0.0, 2.0, 4.0]]
    )


@pytest.mark.parametrize("seed", [0, 1])
def test_siconos_write_read_round_trip(tmp_path, seed):
    p = T.random_p_pd_nonsym(7, np.random.default_rng(seed))  # non-symmetric: catches a transpose
    f = tmp_path / "lcp_rt.dat"
    io.write_siconos_lcp(f, p, comment="round trip")
    _same_problem(io.read_siconos_lcp(f), p)
    _same_problem(io.load(f), p)


def test_write_siconos_rejects_mlcp(tmp_path):
    with pytest.raises(binlin.ProblemError, match="save_npz"):
        io.write_siconos_lcp(tmp_path / "x.dat", binlin.LCP(np.eye(2), [1.0, -1.0], free=[0]))


@pytest.mark.parametrize(
    "problem",
    [
        binlin.LCP([[2.0, 1.0], [0.5, 3.0]], [-1.0, 2.0], name="dense"),
        binlin.LCP(
            sp.random(30, 30, density=0.1, random_state=1) + sp.eye(30), np.ones(30), name="sp"
        ),
        binlin.LCP(np.eye(3) * 2, [1.0, -2.0, 0.5], free=[1], name="mlcp"),
        binlin.LCP(
            np.eye(3), [1.0, -2.0, 3.0], lower=[-1.0, 0.0, -np.inf], upper=[1.0, np.inf, 0.5]
        ),
        T.bordered_contact(8, np.random.default_rng(0)),  # a lazy operator, stored dense
    ],
    ids=["dense", "sparse", "mlcp", "box", "bordered"],
)
def test_npz_round_trip(tmp_path, problem):
    f = tmp_path / "p.npz"
    io.save_npz(f, problem)
    back = io.load(f)
    _same_problem(back, problem)
    assert back.name == problem.name
    assert isinstance(back.operator, binlin.SparseOperator) == isinstance(
        problem.operator, binlin.SparseOperator
    )
    np.testing.assert_allclose(binlin.solve(back).z, binlin.solve(problem).z, atol=1e-12)


def test_npz_minimal_keys(tmp_path):
    f = tmp_path / "min.npz"
    np.savez(f, M=np.eye(2), q=np.array([-1.0, 1.0]))
    p = io.load_npz(f)
    assert p.name == "min" and not p.free.any()


def _lines(path: Path) -> list[str]:
    return path.read_text().split("\n")


@pytest.mark.parametrize(
    "content, fragment",
    [
        ("", "truncated"),
        ("2\n0\n2\n2\n2 2\n1 0 0\n", "truncated"),  # M cut short
        ("2\n0\n2\n2\n2 2\n1 0 0 1\n-1\n", "truncated"),  # q cut short
        ("2\n0\n3\n3\n3 3\n" + "1 " * 9 + "\n-1 -1 -1\n", "square n x n"),  # wrong size
        ("2\n0\n2\n2\n3 2\n1 0 0 1\n-1 -1\n", "repeated"),
        ("2\n7\n2\n2\n", "storageType 7 is not supported"),
        ("2\n0\n2\n2\n2 2\n1 x 0 1\n-1 -1\n", "'x' is not a number"),
        ("two\n", "expected an integer"),
        ("2\n0\n2\n2\n2 2\n1 0 0 nan\n-1 -1\n", "NaN"),
    ],
)
def test_lcp_file_errors(tmp_path, content, fragment):
    f = tmp_path / "lcp_bad.dat"
    f.write_text(content)
    with pytest.raises(binlin.ProblemError, match=fragment) as info:
        io.read_siconos_lcp(f)
    assert "lcp_bad.dat" in str(info.value)


def test_missing_file(tmp_path):
    for reader in (io.read_siconos_lcp, io.read_siconos_mlcp, io.load, io.load_npz):
        with pytest.raises(binlin.ProblemError, match="file not found"):
            reader(tmp_path / "nope.dat")
        with pytest.raises(binlin.ProblemError, match="is a directory"):
            reader(tmp_path)


def test_sparse_block_inconsistent(tmp_path):
    f = tmp_path / "lcp_sbm.dat"
    f.write_text("2 1 2 2\n1 1 1\n2\n2\n3 1\n0 1\n0\n0\n1 2 3 4\n-1 -1\n")
    with pytest.raises(binlin.ProblemError, match="filled1"):
        io.read_siconos_lcp(f)
    # the same block stored twice would be summed into M
    f.write_text("2 1 2 2\n2 1 1\n2\n2\n2 2\n0 2\n0 0\n0 1 0 0 1\n1 1 0 0 1\n-1 -1\n")
    with pytest.raises(binlin.ProblemError, match="stores a block column twice"):
        io.read_siconos_lcp(f)


MLCP = """1 1 1 2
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


def test_mlcp_both_forms(tmp_path):
    f = tmp_path / "tiny_mlcp.dat"
    f.write_text(MLCP)
    whole = io.read_siconos_mlcp(f, form="whole")
    blocks = io.read_siconos_mlcp(f, form="blocks")
    _same_problem(whole, blocks)
    np.testing.assert_array_equal(
        whole.operator.to_dense(), [[1.0, 2.0, 0.0], [0.0, 1.0, 0.5], [0.0, 0.0, 1.0]]
    )
    assert whole.free.tolist() == [True, False, False]
    _same_problem(io.load(f), whole)


@pytest.mark.parametrize(
    "content, fragment",
    [
        ("2 1 1 1\n", "st1, st2"),
        (MLCP[: MLCP.index("-1\n1 -3")], "truncated"),
        (MLCP.replace("0 1 3\n", "0 1 4\n"), "blocksRows"),
        (MLCP.replace("0 1 3\n0 1\n", "0 1 3\n0 7\n"), "blocksIsComp .* must be flags"),
        ("1 0 1 1\n0 1 2\n0 1\n0 3 2 3 2\n1 1 1 1 1 1\n0 0\n", "form='blocks'|needs 2 x 2"),
    ],
)
def test_mlcp_file_errors(tmp_path, content, fragment):
    f = tmp_path / "bad_mlcp.dat"
    f.write_text(content)
    with pytest.raises(binlin.ProblemError, match=fragment) as info:
        io.read_siconos_mlcp(f)
    assert "bad_mlcp.dat" in str(info.value)


def test_a_non_square_whole_form_names_the_block_form_for_python_and_the_command(tmp_path, capsys):
    f = tmp_path / "rect_mlcp.dat"
    # a 3 x 2 whole matrix (as Rectangular_mlcp), and a square block form
    f.write_text("1 1 1 1\n0 1 2\n0 1\n0 3 2 3 2\n1 2 3 4 5 6\n-1 -1\n2\n2\n1\n1\n-1\n-1\n")
    with pytest.raises(binlin.ProblemError, match=r"is 3 x 2, .*needs 2 x 2") as info:
        io.load(f)
    assert "read it with form='blocks', binlin solve FILE --form blocks)" in str(info.value)
    assert io.load(f, form="blocks").n == 2


def test_mlcp_form_not_in_file(tmp_path):
    f = tmp_path / "w_mlcp.dat"
    f.write_text(MLCP.replace("1 1 1 2", "1 0 1 2", 1))
    with pytest.raises(binlin.ProblemError, match="does not contain"):
        io.read_siconos_mlcp(f, form="blocks")
    with pytest.raises(binlin.ProblemError, match="form"):
        io.read_siconos_mlcp(f, form="nonsense")


def test_npz_errors(tmp_path):
    f = tmp_path / "bad.npz"
    np.savez(f, q=np.ones(2))
    with pytest.raises(binlin.ProblemError, match="keys 'M'"):
        io.load(f)
    np.savez(f, M=np.eye(3), q=np.ones(2))
    with pytest.raises(binlin.ProblemError, match="bad.npz: q"):
        io.load(f)
    g = tmp_path / "junk.npz"
    g.write_bytes(b"not a zip")
    with pytest.raises(binlin.ProblemError, match=r"not a \.npz \(zip\) archive$"):
        io.load(g)


def test_examples_are_shipped_and_solvable():
    names = io.list_examples()
    assert {"contact_mlcp.npz", "example_lcp.npz", "example_lcp.dat"} <= set(names)
    assert io.example_path("contact_mlcp") == io.example_path("contact_mlcp.npz")
    with pytest.raises(binlin.ProblemError, match="no shipped example"):
        io.example_path("nothing")
    for name in names:
        sol = binlin.solve(io.load(io.example_path(name)))
        assert sol.success
    contact = binlin.solve(io.load(io.example_path("contact_mlcp")))
    assert 0 < contact.active[:-1].sum() < 40  # partial contact


def test_examples_match_their_generator(tmp_path):
    written = make_examples.write_examples(tmp_path)
    for path in written:
        # the shipped files were generated on another machine: numpy's exp
        # differs by an ulp between SIMD paths (seen: 58 of 1681 entries of
        # the contact example, relative 2.1e-16, on an AVX2-only CPU)
        _same_problem(io.load(path), io.load(io.example_path(path.name)), rtol=4 * EPS)
    _same_problem(io.load(tmp_path / "example_lcp.dat"), io.load(tmp_path / "example_lcp.npz"))


@pytest.mark.parametrize("writer", [io.save_npz, io.write_siconos_lcp])
def test_writers_check_the_problem_and_the_argument_order(writer, tmp_path):
    p = binlin.LCP(np.eye(2), [1.0, -1.0])
    with pytest.raises(
        binlin.ProblemError, match=r"expected a binlin.LCP, got PosixPath; the order is"
    ):
        writer(p, tmp_path / "x")
    with pytest.raises(binlin.ProblemError, match="expected a binlin.LCP, got list"):
        writer(tmp_path / "x", [[1.0]])


def _unreadable(kind: str, d: Path) -> Path:
    path = d / f"{kind}.npz"
    sparse = dict(M_data=np.ones(2), M_indptr=np.array([0, 1, 2]), q=np.ones(2))
    if kind == "truncated":
        path.write_bytes(b"PK\x03\x04 not a zip")
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "npy":
        np.save(d / "a.npy", np.ones(3))
        (d / "a.npy").rename(path)
    elif kind == "shape0":
        np.savez(path, M_indices=np.array([0, 1]), M_shape=np.array(5), **sparse)
    else:
        np.savez(path, M_indices=np.array([0, 5]), M_shape=np.array([2, 2]), **sparse)
    return path


@pytest.mark.parametrize(
    "kind, fragment",
    [
        ("truncated", "not a readable .npz"),
        ("empty", r"not a \.npz \(zip\) archive"),
        ("npy", r"not a \.npz \(zip\) archive \(it holds a single \.npy array\)"),
        ("shape0", "the sparse M is inconsistent"),
        ("index", "index arrays are inconsistent"),
    ],
)
def test_unreadable_npz_files_raise_problem_errors(tmp_path, kind, fragment):
    # zip errors, an .npy under an .npz name, a 0-d shape, and sparse indices
    # out of range (which crashed the process when solved)
    with pytest.raises(binlin.ProblemError, match=fragment):
        io.load(_unreadable(kind, tmp_path))


def test_paths_that_are_not_paths_and_unwritable_paths(tmp_path):
    for read in (io.load, io.load_npz, io.read_siconos_lcp, io.read_siconos_mlcp):
        with pytest.raises(binlin.ProblemError, match="path: give a file path"):
            read(None)
    p = binlin.LCP(np.eye(2), [1.0, 1.0])
    for write in (io.save_npz, io.write_siconos_lcp):
        with pytest.raises(binlin.ProblemError, match="cannot be written"):
            write(tmp_path / "missing" / "x", p)
