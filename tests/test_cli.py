"""The ``binlin`` command (binlin.cli)."""

from __future__ import annotations

import io as io_module
import json
import os
import shutil
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import binlin
from binlin import cli, io


def _run(capsys, *argv):
    rc = cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("example", ["contact_mlcp", "example_lcp.npz", "example_lcp.dat"])
@pytest.mark.parametrize("method", ["auto", "factor", "lemke"])
def test_solve_example_json(capsys, example, method):
    rc, out, _ = _run(capsys, "solve", example, "--method", method, "--json")
    rep = json.loads(out)
    assert rc == 0
    assert rep["success"] is True and rep["status"] == "solved"
    assert rep["method"] == method if method != "auto" else rep["method"] in binlin.METHODS
    assert rep["residuals"]["ok"] is True
    assert rep["problem"]["n"] == io.load(io.example_path(example)).n
    assert isinstance(rep["iterations"], int)


def test_solve_text_and_solution(capsys):
    path = str(io.example_path("example_lcp.npz"))
    rc, out, _ = _run(capsys, "solve", path, "--solution", "--tol", "1e-10")
    assert rc == 0
    assert "status: solved (verified)" in out and "iterations" in out and "residuals" in out
    assert "z = [" in out
    rc, out, _ = _run(capsys, "solve", path, "--json", "--solution")
    rep = json.loads(out)
    sol = binlin.solve(io.load(path))
    np.testing.assert_allclose(rep["z"], sol.z, atol=1e-14)
    assert rep["active"] == np.flatnonzero(sol.active).tolist()


def test_json_names_dependent_equality_rows(tmp_path, capsys):
    f = tmp_path / "twice.npz"
    M = np.array([[2.0, 2.0, 1.0], [2.0, 2.0, 1.0], [1.0, 1.0, 3.0]])
    io.save_npz(f, binlin.LCP(M, [-2.0, -2.0, -5.0], free=[0, 1]))
    rc, out, _ = _run(capsys, "solve", str(f), "--json")
    rep = json.loads(out)
    assert rc == 0 and rep["success"] is True and rep["dependent"] == [1]
    rc, out, _ = _run(capsys, "solve", str(f))
    assert "dependent equality rows dropped: [1]" in out


def test_unsuccessful_solve_exits_1(tmp_path, capsys):
    f = tmp_path / "infeasible.npz"
    io.save_npz(f, binlin.LCP(-np.eye(3), -np.ones(3)))
    rc, out, _ = _run(capsys, "solve", str(f), "--json")
    rep = json.loads(out)
    assert rc == 1 and rep["success"] is False and rep["status"] == "infeasible"
    assert rep["infeasibility"]["value"] < 0 and len(rep["infeasibility"]["y"]) == 3
    assert rep["infeasibility"]["rows"] and set(rep["infeasibility"]["rows"]) <= {0, 1, 2}
    assert rep["exhausted"] == 0  # proved by the certificate before any enumeration
    rc, out, _ = _run(capsys, "solve", str(io.example_path("example_lcp")), "--max-iter", "0")
    assert rc == 1 and "max_iterations" in out


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["solve", "/no/such/file.npz"], "neither an existing file nor a shipped example"),
        (["solve"], "FILE"),
        (["solve", "example_lcp", "--tol", "5"], "tol"),
    ],
)
def test_bad_input_exits_2(capsys, argv, fragment):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2
    assert fragment in err and "Traceback" not in err


def test_bad_file_exits_2(tmp_path, capsys):
    f = tmp_path / "lcp_broken.dat"
    f.write_text("3\n0\n3\n3\n3 3\n1 2\n")
    rc, _, err = _run(capsys, "solve", str(f))
    assert rc == 2 and "truncated" in err and "lcp_broken.dat" in err


def test_argparse_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["solve", "example_lcp", "--method", "nonsense"])
    assert info.value.code == 2


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["solve", ""], "argument FILE: the file name is empty"),
        (["solve", "--list-examples", "extra"], "argument FILE: not allowed with argument"),
        (["solve", "example_lcp", "--list-examples"], "argument --list-examples: not allowed"),
    ],
)
def test_usage_errors_are_one_line_and_exit_2(capsys, argv, fragment):
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2 and "Traceback" not in err
    assert fragment in err.splitlines()[-1]


def test_list_examples(capsys):
    rc, out, _ = _run(capsys, "solve", "--list-examples")
    assert rc == 0
    for name in io.list_examples():
        assert name in out


def test_no_command_prints_help(capsys):
    rc, out, _ = _run(capsys)
    assert rc == 2 and "solve" in out and "paper" in out and "validate" in out


@pytest.mark.parametrize(
    "command, module", [("paper", "binlin.contact.paper"), ("validate", "validation.__main__")]
)
def test_delegation(monkeypatch, capsys, command, module):
    seen = {}
    fake = types.ModuleType(module)

    def main(argv):
        seen["argv"] = argv
        return 3

    fake.main = main
    monkeypatch.setitem(sys.modules, module, fake)
    assert cli.main([command, "--flag", "x"]) == 3
    assert seen["argv"] == ["--flag", "x"]


@pytest.mark.parametrize(
    "command, module, fragment",
    [
        ("paper", "binlin.contact.paper", "not available"),
        ("validate", "validation.__main__", "python -m validation"),
    ],
)
def test_delegation_missing(monkeypatch, capsys, command, module, fragment):
    monkeypatch.setitem(sys.modules, module, None)  # makes the import fail
    rc, _, err = _run(capsys, command)
    assert rc == 2 and fragment in err


def test_validate_missing_says_to_run_it_in_a_clone(monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)  # no clone here nor above
    monkeypatch.setitem(sys.modules, "validation.__main__", None)
    rc, _, err = _run(capsys, "validate")
    assert rc == 2
    assert err == (
        "binlin: validation.__main__ is not available: run it in a clone of the repository, "
        "at its root or below (or python -m validation at the root)\n"
    )


def test_clone_root_is_the_nearest_folder_with_the_package_and_binlin(monkeypatch, tmp_path):
    clone = tmp_path / "clone"
    for folder in ("binlin", "validation", "tests/deeper"):
        (clone / folder).mkdir(parents=True)
    (tmp_path / "other" / "validation").mkdir(parents=True)  # another project's package
    for here, root in (
        (clone, clone),
        (clone / "tests" / "deeper", clone),
        (clone / "validation", clone),
        (tmp_path / "other", None),
        (tmp_path, None),
    ):
        monkeypatch.chdir(here)
        assert cli._clone_root("validation") == root, here


@pytest.mark.skipif(
    not (Path(__file__).resolve().parents[1] / "validation" / "__main__.py").is_file(),
    reason="not run from a clone of the repository",
)
def test_validate_runs_from_a_subfolder_of_the_clone():
    # no PYTHONPATH: only the search from the current folder finds the clone's validation
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run(
        [sys.executable, "-m", "binlin.cli", "validate", "--sizes", "1"],
        capture_output=True,
        text=True,
        cwd=Path(__file__).resolve().parent,
        env=env,
        check=False,
    )
    assert out.returncode == 2
    assert out.stderr.splitlines()[-1].startswith(
        "binlin validate: error: argument --sizes: '1': give sizes of at least 2"
    )


def test_validate_usage_and_errors_name_binlin_validate(tmp_path, capsys):
    pytest.importorskip("validation.__main__")
    with pytest.raises(SystemExit) as info:
        cli.main(["validate", "--help"])
    out = capsys.readouterr().out
    assert info.value.code == 0 and out.startswith("usage: binlin validate [-h]")
    with pytest.raises(SystemExit) as info:
        cli.main(["validate", "--out", str(tmp_path), "--repeats", "0"])
    err = capsys.readouterr().err.splitlines()
    assert info.value.code == 2 and err[0].startswith("usage: binlin validate")
    assert err[-1] == "binlin validate: error: argument --repeats: 0 must be at least 1"


def test_delegation_gives_its_name_to_a_main_that_takes_one(monkeypatch):
    seen = {}
    fake = types.ModuleType("validation.__main__")

    def main(argv, prog="python -m validation"):
        seen.update(argv=argv, prog=prog)
        return 0

    fake.main = main
    monkeypatch.setitem(sys.modules, "validation.__main__", fake)
    assert cli.main(["validate", "--quick"]) == 0
    assert seen == {"argv": ["--quick"], "prog": "binlin validate"}


def test_module_entry_point_subprocess():
    out = subprocess.run(
        [sys.executable, "-m", "binlin.cli", "solve", "contact_mlcp", "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["success"] is True


@pytest.mark.skipif(shutil.which("binlin") is None, reason="the console script is not installed")
def test_console_script():
    out = subprocess.run(["binlin", "solve", "/no/such.npz"], capture_output=True, text=True)
    assert out.returncode == 2 and "Traceback" not in out.stderr


def test_form_option_for_mlcp_files(tmp_path, capsys):
    from test_io import MLCP

    f = tmp_path / "tiny_mlcp.dat"
    f.write_text(MLCP)
    for form in ("auto", "whole", "blocks"):
        rc, out, _ = _run(capsys, "solve", str(f), "--form", form, "--json")
        assert rc == 0 and json.loads(out)["problem"]["free"] == 1
    rc, _, err = _run(capsys, "solve", "example_lcp.npz", "--form", "blocks")
    assert rc == 2 and "--form" in err


def test_form_on_an_lcp_file_says_that_it_looks_like_an_lcp_file(capsys):
    rc, _, err = _run(capsys, "solve", "example_lcp.dat", "--form", "blocks")
    assert rc == 2 and err.count("\n") == 1
    assert "the file looks like a Siconos LCP file (it reads as one)" in err
    assert "binlin solve FILE, without --form" in err


def test_paper_refuses_an_unusable_out_folder_before_the_run(tmp_path, capsys, monkeypatch):
    from binlin.contact import paper

    def no_run(**kwargs):
        raise AssertionError("the study ran before --out was checked")

    monkeypatch.setattr(paper, "run_example", no_run)
    afile = tmp_path / "afile"
    afile.write_text("")
    for out, fragment in (
        (afile, "exists and is not a folder"),
        (afile / "sub", "cannot be created"),
        (Path("/proc/x"), "cannot be created"),
    ):
        rc, _, err = _run(capsys, "paper", "--out", str(out))
        assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err
        assert f"--out: {out} {fragment}" in err


@pytest.mark.parametrize("prog", ["binlin paper", "python -m binlin.contact.paper"])
def test_paper_usage_and_errors_name_the_command_typed(capsys, tmp_path, prog):
    # python -m binlin.contact.paper used to call itself "binlin paper", and
    # its description was the docstring's first line with its markup
    from binlin.contact import paper

    def run(argv):
        return cli.main(["paper", *argv]) if prog == "binlin paper" else paper.main(argv)

    with pytest.raises(SystemExit) as info:
        run(["--help"])
    out = capsys.readouterr().out
    assert info.value.code == 0 and out.startswith(f"usage: {prog} [-h]")
    assert "\nThe paper's worked example (section 7, Table 2, Figure 3): binlin paper.\n" in out
    with pytest.raises(SystemExit) as info:
        run(["--repeat", "x"])
    err = capsys.readouterr().err.splitlines()
    assert info.value.code == 2 and err[0].startswith(f"usage: {prog}")
    assert err[-1].startswith(f"{prog}: error: argument --repeat")
    afile = tmp_path / "afile"
    afile.write_text("")
    assert run(["--out", str(afile)]) == 2
    assert capsys.readouterr().err == f"{prog}: error: --out: {afile} exists and is not a folder\n"


@pytest.mark.skipif(not Path("/dev/stdin").exists(), reason="no /dev/stdin")
@pytest.mark.parametrize("kind", ["lcp", "npz", "mlcp"])
def test_solve_reads_a_problem_piped_to_dev_stdin(tmp_path, kind):
    from test_io import MLCP

    if kind == "mlcp":
        data, extra = MLCP.encode(), ["--form", "auto"]  # a pipe's name has no "mlcp" in it
    else:
        path = io.example_path(f"example_lcp.{'npz' if kind == 'npz' else 'dat'}")
        data, extra = path.read_bytes(), []
    out = subprocess.run(
        [sys.executable, "-m", "binlin.cli", "solve", "/dev/stdin", "--json", *extra],
        input=data,
        capture_output=True,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["success"] is True


# -- the example scripts without their optional packages: the optional part
# is skipped with a one-line note, and the exit code is that of the checks

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
# run an example with some modules made unimportable (None in sys.modules)
WITHOUT = (
    "import runpy, sys\n"
    "script, *blocked = sys.argv[1:]\n"
    "sys.modules.update(dict.fromkeys(blocked))\n"
    "sys.argv = [script]\n"
    "runpy.run_path(script, run_name='__main__')\n"
)
NO_PLOT = "matplotlib is not installed: no plot (pip install 'binlin[plot]')"


@pytest.mark.parametrize(
    "script, blocked, expected",
    [
        ("04_bridge_rectifier_sweep.py", ["matplotlib"], [NO_PLOT, "all verified: True"]),
        (
            "05_three_bar_truss.py",
            ["matplotlib"],
            # at collapse every bar carries sigma_y A (P_c = sigma_y A (1 + 2 cos theta))
            [
                NO_PLOT,
                "sigma_y A = 25000 N in members [0, 1, 2] (the inclined bars yield together)",
            ],
        ),
        (
            "06_wire_net.py",
            ["cvxpy"],
            ["cvxpy is not installed: no QP cross-check (pip install 'binlin[qp]')", "wrote out"],
        ),
        (
            "06_wire_net.py",
            ["cvxpy", "matplotlib"],
            ["cvxpy is not installed: no QP cross-check", NO_PLOT, "every point verified"],
        ),
    ],
)
def test_an_example_without_an_optional_package_skips_that_part(
    tmp_path, script, blocked, expected
):
    if "matplotlib" not in blocked:
        pytest.importorskip("matplotlib")
    out = subprocess.run(
        [sys.executable, "-c", WITHOUT, str(EXAMPLES / script), *blocked],
        cwd=tmp_path,  # the figures go to out/ here
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr
    for line in expected:
        assert out.stdout.count(line) == 1, out.stdout


@pytest.mark.parametrize(
    "encoding, name, shown",
    [
        ("ascii", "lcp_caf\xe9.dat", "lcp_caf\\xe9.dat"),
        ("cp1252", "lcp_\u2202.dat", "lcp_\\u2202.dat"),
        # a byte that is not UTF-8 in a file name: a lone surrogate after os.fsdecode
        ("utf-8", "lcp_bad\udcffname.dat", "lcp_bad\\udcffname.dat"),
    ],
)
def test_the_text_report_escapes_what_stdout_cannot_encode(
    tmp_path, monkeypatch, encoding, name, shown
):
    try:
        path = tmp_path / name
        shutil.copy(io.example_path("example_lcp.dat"), path)
    except (OSError, UnicodeEncodeError):
        pytest.skip("this file system does not take the name")
    out = io_module.TextIOWrapper(io_module.BytesIO(), encoding=encoding)
    monkeypatch.setattr(sys, "stdout", out)
    assert cli.main(["solve", str(path), "--solution"]) == 0
    out.flush()
    text = out.buffer.getvalue().decode(encoding)
    assert f"file: {tmp_path}" in text and shown in text and "status: solved (verified)" in text


@pytest.mark.skipif(not Path("/dev/stdin").exists(), reason="no /dev/stdin")
def test_a_dash_is_the_standard_input():
    out = subprocess.run(
        [sys.executable, "-m", "binlin.cli", "solve", "-", "--json"],
        input=io.example_path("example_lcp.dat").read_bytes(),
        capture_output=True,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["success"] is True


@pytest.mark.skipif(not Path("/dev/stdin").exists(), reason="no /dev/stdin")
def test_an_npz_piped_with_form_is_refused_as_an_npz():
    out = subprocess.run(
        [sys.executable, "-m", "binlin.cli", "solve", "/dev/stdin", "--form", "auto"],
        input=io.example_path("contact_mlcp.npz").read_bytes(),
        capture_output=True,
        text=False,
        check=False,
    )
    err = out.stderr.decode()
    assert out.returncode == 2 and err.count("\n") == 1
    assert "is a .npz file" in err and "--form) chooses the form of a Siconos MLCP file" in err
    assert "LCP file" not in err.replace("MLCP file", "")


def test_paper_refuses_output_names_taken_by_folders_before_the_run(tmp_path, capsys, monkeypatch):
    from binlin.contact import paper

    def no_run(**kwargs):
        raise AssertionError("the study ran before --out was checked")

    monkeypatch.setattr(paper, "run_example", no_run)
    for name, extra in (("table.md", []), ("figure3.png", []), ("table.json", ["--no-plot"])):
        out = tmp_path / name.replace(".", "_")
        (out / name).mkdir(parents=True)
        rc, _, err = _run(capsys, "paper", "--out", str(out), *extra)
        assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err
        assert f"--out: {out} holds folders named as the files it is to receive: {name}" in err
    # the figure is not written with --no-plot: a folder of its name is no obstacle there
    assert paper._unusable_folder(tmp_path / "figure3_png", paper._OUTPUTS[:2]) == ""
    with pytest.raises(SystemExit) as info:
        paper.main(["--out", ""])
    assert info.value.code == 2 and "--out must name a folder" in capsys.readouterr().err


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_paper_reports_an_output_file_that_cannot_be_written(tmp_path, capsys):
    """A full disk at the end of the run: one line and code 2, not a traceback."""
    (tmp_path / "table.json").symlink_to("/dev/full")
    rc, _, err = _run(capsys, "paper", "--out", str(tmp_path), "--repeat", "1", "--no-plot")
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"binlin paper: error: {tmp_path / 'table.json'} cannot be written (")
    assert f"wrote {tmp_path / 'table.md'}" in err
