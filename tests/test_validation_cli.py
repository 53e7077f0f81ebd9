"""The command lines of the validation scripts: bad arguments are argparse
errors (exit 2, one error line, no traceback) found before any run."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest


def _refused(capsys, module, argv, fragment):
    mod = importlib.import_module(module)
    with pytest.raises(SystemExit) as info:
        mod.main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2 and "Traceback" not in err
    assert fragment in err.splitlines()[-1]


@pytest.fixture
def no_runs(monkeypatch):
    """Every validation run replaced by a failure: a refused argument must
    stop the command before it starts one."""
    import validation.__main__ as vmain
    import validation.bench_surface
    import validation.hertz_line
    import validation.hertz_sphere
    import validation.trusses

    def ran(*args, **kwargs):
        raise AssertionError("a validation run started")

    monkeypatch.setattr(vmain, "_LATE", False)
    monkeypatch.setattr(validation.bench_surface, "run", ran)
    for mod in (validation.hertz_line, validation.hertz_sphere, validation.trusses):
        monkeypatch.setattr(mod, "validate", ran)
    for module, names in {**_RUNS, **_PARTS}.items():
        mod = importlib.import_module(module)
        for name in names:
            monkeypatch.setattr(mod, name, ran)


#: what each benchmark with an --out runs, replaced by a failure in ``no_runs``
_RUNS = {
    "validation.bench_kernels": ("_run_case",),
    "validation.bench_oracle": ("run_case", "run_sweep", "merge"),
    "validation.bench_sparse": ("run",),
    "validation.bench_threads": ("run",),
    "validation.bench_nonp": ("run", "small"),
    "validation.ngspice_check": ("circuits", "find_ngspice"),
}
#: what each part of ``python -m validation`` runs
_PARTS = {
    "validation.suite": ("run_suite",),
    "validation.speed_error": ("run_speed_error",),
    "validation.hard_cases": ("run_hard_cases",),
}


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--parts", "speed", "--sizes", "abc"], "argument --sizes: 'abc'"),
        (["--sizes", "-5"], "argument --sizes: '-5'"),
        (["--sizes", "300,,1000"], "argument --sizes: '300,,1000'"),
        # the contact families have two zones or more
        (["--parts", "speed", "--sizes", "1,2"], "'1,2': give sizes of at least 2"),
        (["--sizes", "300,1"], "(1 must be at least 2)"),
        (["--repeats", "0"], "argument --repeats: 0 must be at least 1"),
        (["--repeats", "x"], "argument --repeats: 'x' is not an integer"),
        (["--bogus"], "unrecognized arguments: --bogus"),
        (["--budget", "-1"], "argument --budget: -1 must be a finite number above 0"),
        (["--budget", "0"], "argument --budget: 0 must be a finite number above 0"),
        (["--budget", "nan"], "argument --budget: nan must be a finite number above 0"),
        (["--budget", "inf"], "argument --budget: inf must be a finite number above 0"),
        (["--budget", "x"], "argument --budget: 'x' is not a number"),
        (["--parts", ","], "argument --parts: ',': give one or more of suite, speed, hard"),
        (["--parts", ""], "argument --parts: '': give one or more of suite, speed, hard"),
        (["--parts", "suite,nope"], "(unknown: nope)"),
    ],
)
def test_validation_main_refuses_bad_arguments(capsys, no_runs, argv, fragment):
    _refused(capsys, "validation.__main__", argv, fragment)


def test_validation_main_refuses_an_out_that_is_a_file_before_the_run(tmp_path, capsys, no_runs):
    afile = tmp_path / "afile"
    afile.write_text("")
    _refused(
        capsys,
        "validation.__main__",
        ["--parts", "hard", "--out", str(afile)],
        f"argument --out: {afile} exists and is not a folder",
    )


@pytest.mark.parametrize("module", ["validation.__main__", *_RUNS])
def test_an_unusable_out_is_refused_before_the_run(tmp_path, capsys, no_runs, module):
    afile = tmp_path / "afile"
    afile.write_text("")
    for out, fragment in (
        (afile, "exists and is not a folder"),
        (afile / "sub", "cannot be created (Not a directory)"),
        (Path("/proc/nope"), "cannot be created"),
    ):
        _refused(capsys, module, ["--out", str(out)], f"argument --out: {out} {fragment}")
    _refused(capsys, module, ["--out", ""], "argument --out: the folder name is empty")


def test_validation_main_checks_its_out_folder_at_parse_time_but_leaves_it_as_it_was(tmp_path):
    import validation.__main__ as vmain

    out = tmp_path / "new" / "report"
    assert vmain._parser().parse_args(["--out", str(out)]).out == out
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "later", [["--budget", "0"], ["--repeats", "0"], ["--sizes", "1"], ["--bogus"]]
)
def test_a_refused_later_argument_leaves_no_out_folder_behind(tmp_path, capsys, no_runs, later):
    (tmp_path / "kept").mkdir()
    out = tmp_path / "kept" / "new" / "report"
    _refused(capsys, "validation.__main__", ["--out", str(out), *later], later[0])
    assert list(tmp_path.iterdir()) == [tmp_path / "kept"]
    assert list((tmp_path / "kept").iterdir()) == []


def test_writable_folder_is_checked_but_not_left_behind(tmp_path):
    from validation.arguments import writable_folder

    out = tmp_path / "new" / "report"
    assert writable_folder(str(out)) == out and not (tmp_path / "new").exists()
    out.mkdir(parents=True)
    (out / "a report").write_text("")
    assert writable_folder(str(out)) == out and (out / "a report").is_file()


@pytest.mark.parametrize(
    "module, later",
    [
        ("validation.bench_kernels", ["--sizes", "0"]),
        ("validation.bench_nonp", ["--repeats", "0"]),
        ("validation.bench_oracle", ["--repeats", "0"]),
        ("validation.bench_sparse", ["--repeats", "0"]),
        ("validation.bench_threads", ["--repeats", "0"]),
        ("validation.ngspice_check", ["--no-such-option"]),
    ],
)
def test_a_benchmark_whose_argument_is_refused_leaves_no_out_folder(
    tmp_path, capsys, module, later
):
    out = tmp_path / "new" / "report"
    with pytest.raises(SystemExit) as exc:
        importlib.import_module(module).main(["--out", str(out), *later])
    assert exc.value.code == 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "module, argv, fragment",
    [
        ("validation.bench_kernels", ["--sizes", "0"], "argument --sizes: 0 must be at least 1"),
        ("validation.bench_kernels", ["--fractions", "2"], "argument --fractions: 2 must be a"),
        ("validation.bench_kernels", ["--fractions", "0"], "argument --fractions: 0 must be a"),
        ("validation.bench_kernels", ["--methods", "auto", "foo"], "invalid choice: 'foo'"),
        ("validation.bench_kernels", ["--repeats", "0"], "argument --repeats: 0 must be"),
        ("validation.bench_kernels", ["--threads", "0"], "argument --threads: 0 must be"),
        ("validation.bench_kernels", ["--budget", "-1"], "argument --budget: -1 must be"),
        ("validation.bench_oracle", ["--sizes", "0"], "argument --sizes: 0 must be at least 1"),
        ("validation.bench_oracle", ["--fractions", "5"], "argument --fractions: 5 must be a"),
        ("validation.bench_oracle", ["--repeats", "0"], "argument --repeats: 0 must be"),
        ("validation.bench_oracle", ["--sweep-steps", "-1"], "--sweep-steps: -1 must be at"),
        ("validation.bench_oracle", ["--large", "0"], "argument --large: 0 must be at least 1"),
        ("validation.bench_oracle", ["--qp-max", "x"], "argument --qp-max: 'x' is not an integer"),
        ("validation.bench_oracle", ["--resolve-max", "-1"], "--resolve-max: -1 must be at"),
        ("validation.bench_kernels", ["--resolve-max", "-1"], "--resolve-max: -1 must be at"),
        ("validation.bench_sparse", ["--dense-max", "-1"], "--dense-max: -1 must be at least 0"),
        ("validation.bench_sparse", ["--sizes", "0"], "argument --sizes: 0 must be at least 1"),
        ("validation.bench_sparse", ["--repeats", "0"], "argument --repeats: 0 must be"),
        ("validation.bench_threads", ["--cases", "nope"], "'nope': give family:n:fraction"),
        ("validation.bench_threads", ["--cases", "nope:10:0.5"], "family: choose from contact"),
        ("validation.bench_threads", ["--cases", "spd:0:0.5"], "'spd:0:0.5': 0 must be"),
        ("validation.bench_threads", ["--cases", "spd:10:2"], "'spd:10:2': 2 must be a"),
        ("validation.bench_threads", ["--cases", "spd:10:0.5:foo"], "method: choose from auto"),
        ("validation.bench_threads", ["--repeats", "0"], "argument --repeats: 0 must be"),
        ("validation.bench_threads", ["--rounds", "0"], "argument --rounds: 0 must be"),
        ("validation.bench_nonp", ["--sizes", "0"], "argument --sizes: 0 must be at least 1"),
        ("validation.bench_nonp", ["--repeats", "0"], "argument --repeats: 0 must be"),
        ("validation.ngspice_check", ["--repeats", "0"], "argument --repeats: 0 must be"),
        ("validation.ngspice_check", ["--repeats", "-2"], "argument --repeats: -2 must be"),
    ],
)  # fmt: skip
def test_benchmarks_refuse_bad_values(capsys, no_runs, module, argv, fragment):
    _refused(capsys, module, argv, fragment)


def test_bench_threads_takes_every_family_and_method():
    from validation import bench_oracle, bench_threads

    for case in (*bench_threads.DEFAULT_CASES, *(f"{f}:10:1" for f in bench_oracle.FAMILIES)):
        assert bench_threads._case(case) == case


def test_validation_main_reads_sizes_as_a_tuple_of_ints():
    import validation.__main__ as vmain

    args = vmain._parser().parse_args(["--sizes", "300, 1000", "--repeats", "2"])
    assert args.sizes == (300, 1000) and args.repeats == 2
    assert vmain._parser().parse_args([]).sizes is None


@pytest.mark.parametrize(
    "module, argv, fragment",
    [
        ("validation.hertz_line", ["--help-me"], "unrecognized arguments: --help-me"),
        ("validation.hertz_line", ["abc"], "argument a/dx: 'abc' is not an integer"),
        ("validation.hertz_sphere", ["0"], "argument a/dx: 0 must be at least 1"),
        ("validation.hertz_sphere", ["--quick"], "unrecognized arguments: --quick"),
        ("validation.trusses", ["--fast"], "unrecognized arguments: --fast"),
        ("validation.trusses", ["10"], "unrecognized arguments: 10"),
        ("validation.bench_surface", ["--quik"], "unrecognized arguments: --quik"),
        ("validation.bench_surface", ["--quick", "--large"], "not allowed with argument"),
    ],
)
def test_validation_scripts_refuse_bad_arguments(capsys, no_runs, module, argv, fragment):
    _refused(capsys, module, argv, fragment)


@pytest.mark.parametrize(
    "module", ["validation.hertz_line", "validation.hertz_sphere", "validation.trusses",
               "validation.bench_surface", "validation.__main__", *_RUNS]
)  # fmt: skip
def test_validation_scripts_have_help(capsys, no_runs, module):
    mod = importlib.import_module(module)
    with pytest.raises(SystemExit) as info:
        mod.main(["--help"])
    assert info.value.code == 0 and "usage: python -m validation" in capsys.readouterr().out


def test_hertz_resolutions_reach_the_study(monkeypatch, capsys):
    import validation.hertz_line as hl

    seen = {}

    def validate(res):
        seen["res"] = res
        raise SystemExit(0)  # stop before the report is read

    monkeypatch.setattr(hl, "validate", validate)
    with pytest.raises(SystemExit):
        hl.main(["5", "10"])
    assert seen["res"] == (5, 10)
    with pytest.raises(SystemExit):
        hl.main([])
    assert seen["res"] == hl.RESOLUTIONS


def _merge_report():
    """A report as ``bench_oracle`` writes it, with one case."""
    from validation import bench_oracle

    case = dict.fromkeys(bench_oracle.CASE_KEYS, 1.0)
    case.update(family="spd", n=100, fraction=0.3, time_split={}, err_vs_planted=None)
    report = dict.fromkeys(bench_oracle.REPORT_KEYS, "x")
    report.update(cases=[case], sweep=None)
    return report


def _case(**changes):
    """A change of the report's case."""
    return lambda report: report["cases"][0].update(changes)


@pytest.mark.parametrize(
    "content, fragment",
    [
        (None, "{bad} is not a folder"),  # no such path
        ("", "{bad} has no bench_oracle.json (not an output folder of this benchmark)"),
        ('{"cases": [', "{json} is not valid JSON (Expecting value"),
        (b"\xff\xfe\x00", "{json} is not valid JSON ('utf-8' codec"),
        ("[]", "{json} is not a JSON object"),
        ('{"rows": []}', "{json} has no machine, threads, load, repeats, cases, skipped"),
        (lambda r: r.update(cases=[]), "{json} has no cases (a list of at least one)"),
        (lambda r: r.update(cases={"a": 1}), "{json} has no cases (a list of at least one)"),
        (lambda r: r.update(cases=[3]), "{json} has a case 0 that is not a JSON object"),
        (lambda r: r.update(sweep=[1]), "{json} has a sweep that is not a JSON object"),
        (lambda r: r.update(sweep={"n": 5}), "{json} has a sweep without family, steps, ratio_"),
        (lambda r: r["cases"][0].pop("ratio"), "{json} has a case 0 without ratio"),
        (_case(family="nope"), "{json} has a case 0 of family 'nope', not one of contact, line"),
        (_case(family=["spd"]), "{json} has a case 0 of family ['spd'], not one of"),
        (_case(n="100"), "{json} has a case 0 whose n '100' is not an integer"),
        (_case(n=True), "{json} has a case 0 whose n True is not an integer"),
        (_case(fraction="0.3"), "{json} has a case 0 whose fraction '0.3' is not a number"),
    ],
)
def test_bench_oracle_merge_refuses_a_folder_without_a_usable_report(
    tmp_path, capsys, no_runs, content, fragment
):
    import json

    good, bad = tmp_path / "good", tmp_path / "bad"
    good.mkdir()
    (good / "bench_oracle.json").write_text(json.dumps(_merge_report()))
    if content is not None:
        bad.mkdir()
        if callable(content):
            report = _merge_report()
            content(report)
            content = json.dumps(report)
        if isinstance(content, bytes):
            (bad / "bench_oracle.json").write_bytes(content)
        elif content:
            (bad / "bench_oracle.json").write_text(content)
    argv = ["--out", str(tmp_path / "out"), "--merge", str(good), str(bad)]
    fragment = fragment.format(bad=bad, json=bad / "bench_oracle.json")
    _refused(capsys, "validation.bench_oracle", argv, f"argument --merge: {fragment}")


def test_bench_oracle_merge_refuses_a_file_or_no_name_as_a_folder(tmp_path, capsys, no_runs):
    afile = tmp_path / "bench_oracle.json"
    afile.write_text("{}")
    argv = ["--out", str(tmp_path / "out"), "--merge"]
    _refused(capsys, "validation.bench_oracle", [*argv, str(afile)], f"{afile} is not a folder")
    _refused(capsys, "validation.bench_oracle", [*argv, ""], "the folder name is empty")


#: every command of the validation suite
_COMMANDS = (
    "validation.__main__",
    "validation.bench_kernels",
    "validation.bench_memory",
    "validation.bench_nonp",
    "validation.bench_oracle",
    "validation.bench_sparse",
    "validation.bench_surface",
    "validation.bench_threads",
    "validation.hertz_line",
    "validation.hertz_sphere",
    "validation.ngspice_check",
    "validation.trusses",
)


def _parser_of(monkeypatch, module):
    """The parser ``module.main`` builds, caught when it parses."""
    import argparse

    seen = []

    def caught(self, args=None, namespace=None):
        seen.append(self)
        raise SystemExit(0)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", caught)
    with pytest.raises(SystemExit):
        importlib.import_module(module).main([])
    return seen[0]


@pytest.mark.parametrize("module", _COMMANDS)
def test_help_descriptions_are_whole_plain_sentences(monkeypatch, module):
    text = _parser_of(monkeypatch, module).description
    assert text and text.endswith(".") and "\n" not in text
    assert "`" not in text and "**" not in text and ":mod:" not in text and ":func:" not in text


def test_hertz_line_description_is_not_cut():
    from validation import hertz_line
    from validation.arguments import description

    assert description(hertz_line.__doc__) == (
        "Hertz validation of binlin.contact.line_contact: a cylinder on a flat in plane strain."
    )


@pytest.mark.parametrize(
    "doc, text",
    [
        (":class:`~binlin.engine.sparse.SparseFactor` and :mod:`x <a.b>`", "SparseFactor and x"),
        ("*emphasis*, **strong**, `default`, ``literal``, E* and a * b", None),
        (
            "\n    First line\n    and its rest.\n\n    Second paragraph.\n",
            "First line and its rest.",
        ),
        (None, ""),
    ],
)
def test_description_is_the_first_paragraph_as_plain_text(doc, text):
    from validation.arguments import description

    expected = "emphasis, strong, default, literal, E* and a * b" if text is None else text
    assert description(doc) == expected


@pytest.mark.parametrize(
    "module",
    [
        "validation.bench_kernels",
        "validation.bench_oracle",
        "validation.bench_sparse",
        "validation.bench_threads",
        "validation.bench_nonp",
    ],
)
def test_every_benchmark_option_has_help(monkeypatch, module):
    import argparse

    parser = _parser_of(monkeypatch, module)
    silent = [a.dest for a in parser._actions if not a.help]
    assert not silent and all(a.help is argparse.SUPPRESS or a.help for a in parser._actions)
