"""Bad input on the command line: exit status 2, exactly one line on stderr, no traceback, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest

from autotrans.cli import main


@pytest.fixture
def places(tmp_path: Path) -> dict[str, str]:
    """A folder, a regular file (paths under it cannot be made), and /proc (no file can be created there)."""
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("x")
    (tmp_path / "cloud.pcd").write_text("VERSION 0.7\n")
    return {
        "dir": str(tmp_path / "folder"),
        "file": str(tmp_path / "file"),
        "under_file": str(tmp_path / "file" / "out"),
        "cloud": str(tmp_path / "cloud.pcd"),
        "tmp": str(tmp_path),
    }


CASES = {
    # every option that writes, given a folder, a path under a file, or an unwritable place
    "render -o folder": (["render", "timing_demo", "-o", "{dir}"], "is a folder"),
    "render -o under a file": (["render", "timing_demo", "-o", "{under_file}.dot"], "is a file, not a folder"),
    "render -o in /proc": (["render", "timing_demo", "-o", "/proc/tree.dot"], "cannot write in /proc"),
    "render -o unknown suffix": (["render", "timing_demo", "-o", "{tmp}/tree.pdf"], "unknown suffix '.pdf'"),
    "render -o suffix against --format": (
        ["render", "timing_demo", "-o", "{tmp}/t.png", "--format", "dot"],
        "not --format dot",
    ),
    "nodes --groot folder": (["nodes", "--groot", "{dir}"], "is a folder"),
    "nodes --groot under a file": (["nodes", "--groot", "{under_file}.xml"], "is a file, not a folder"),
    "nodes --groot in /proc": (["nodes", "--groot", "/proc/palette.xml"], "cannot write in /proc"),
    "grasps --json folder": (["grasps", "{cloud}", "--json", "{dir}"], "is a folder"),
    "grasps --json under a file": (["grasps", "{cloud}", "--json", "{under_file}.json"], "is a file, not a folder"),
    "grasps -o folder": (["grasps", "{cloud}", "-o", "{dir}"], "is a folder"),
    "grasps -o unknown suffix": (["grasps", "{cloud}", "-o", "{tmp}/g.xyz"], "unknown picture suffix '.xyz'"),
    "grasps -o in /proc": (["grasps", "{cloud}", "-o", "/proc/g.png"], "cannot write in /proc"),
    "sim show -o folder": (["sim", "show", "-o", "{dir}"], "is a folder"),
    "sim show -o under a file": (["sim", "show", "-o", "{under_file}.png"], "is a file, not a folder"),
    "sim show -o unknown suffix": (["sim", "show", "-o", "{tmp}/s.svg"], "unknown picture suffix '.svg'"),
    "sim show --clouds a file": (["sim", "show", "-o", "{tmp}/s.png", "--clouds", "{file}"], "is a file, not a folder"),
    "sim show --clouds under a file": (
        ["sim", "show", "-o", "{tmp}/s.png", "--clouds", "{under_file}"],
        "is a file, not a folder",
    ),
    "sim show --clouds in /proc": (
        ["sim", "show", "-o", "{tmp}/s.png", "--clouds", "/proc/c"],
        "cannot write in /proc",
    ),
    # inputs that are not what they should be
    "grasps on a folder": (["grasps", "{dir}"], "is a folder"),
    "check a folder without trees": (["check", "{dir}"], "no tree files (*.xml) in this folder"),
    "grasps on a missing file": (["grasps", "{tmp}/none.pcd"], "does not exist"),
    "--config a folder": (["config", "--config", "{dir}"], "cannot read the config file"),
    "--trees not a folder": (["list", "--trees", "{file}"], "no such folder"),
    "unknown tree": (["render", "no_such_tree"], "not a tree file, nor a named tree"),
    # numbers: non-finite, out of range, malformed
    "--viewpoint nan": (["grasps", "{cloud}", "--viewpoint", "nan,0,0"], "expected three numbers X,Y,Z (finite)"),
    "--viewpoint inf": (["grasps", "{cloud}", "--viewpoint", "0,inf,0"], "expected three numbers X,Y,Z (finite)"),
    "--viewpoint two numbers": (["grasps", "{cloud}", "--viewpoint", "0,0"], "expected three numbers X,Y,Z"),
    "--top 0": (["grasps", "{cloud}", "--top", "0"], "'0' must be 1 or more"),
    "--top a word": (["grasps", "{cloud}", "--top", "many"], "not a whole number"),
    "--seed -1": (["grasps", "{cloud}", "--seed", "-1"], "must be 0 or more"),
    "--budget nan": (["run", "timing_demo", "--budget", "nan", "-o", "{tmp}/r"], "not a finite number"),
    "--budget inf": (["run", "timing_demo", "--budget", "inf", "-o", "{tmp}/r"], "not a finite number"),
    "--budget 0": (["run", "timing_demo", "--budget", "0", "-o", "{tmp}/r"], "must be greater than 0"),
    "--speed nan": (["run", "timing_demo", "--speed", "nan", "-o", "{tmp}/r"], "not a finite number"),
    "--pick nan": (["sim", "show", "--pick", "nan,0", "-o", "{tmp}/s.png"], "expected two numbers X,Y"),
    "--drop inf": (["sim", "show", "--drop", "1,inf", "-o", "{tmp}/s.png"], "expected two numbers X,Y"),
    # the command line itself
    "mistyped command": (["lsit"], "did you mean `autotrans list`?"),
    "mistyped sim command": (["sim", "shwo"], "did you mean `autotrans sim show`?"),
    "unknown option": (["list", "--xyzzy"], "unrecognized arguments: --xyzzy"),
    "mistyped option": (["render", "timing_demo", "--fromat", "dot"], "--fromat; did you mean --format?"),
    "option without its value": (["--config"], "expected one argument"),
    "bad --set before the command": (["--set", "engine.nope=1", "config"], "unknown key 'engine.nope'"),
}


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_one_line_and_exit_2_and_writes_nothing(case, places, capsys):
    argv, expected = CASES[case]
    before = sorted(Path(places["tmp"]).rglob("*"))
    code = main([part.format(**places) for part in argv])
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    assert len(err.splitlines()) == 1, err
    assert expected in err and err.startswith("autotrans")
    assert "Traceback" not in err
    assert sorted(Path(places["tmp"]).rglob("*")) == before  # nothing written, not even a temporary file


def test_a_bad_picture_path_is_refused_before_the_json_is_written(tmp_path, capsys, shared_data):
    report = tmp_path / "g.json"
    code = main(["grasps", str(shared_data / "table_mug.pcd"), "--json", str(report), "-o", str(tmp_path / "g.webm")])
    assert code == 2 and len(capsys.readouterr().err.splitlines()) == 1
    assert not report.exists()


def test_a_file_error_no_check_caught_is_still_one_line(tmp_path, capsys, monkeypatch):
    from autotrans import cli

    def opens_a_folder(args, config):
        open(tmp_path, "w")  # noqa: SIM115 (IsADirectoryError, as a command that forgot to check would raise)

    monkeypatch.setattr(cli, "cmd_config", opens_a_folder)
    assert main(["config"]) == 2
    err = capsys.readouterr().err
    assert err == f"autotrans: {tmp_path}: Is a directory; check the path\n"


def test_a_write_that_fails_during_the_work_is_one_line_too(tmp_path, capsys, monkeypatch):
    import os

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", full_disk)
    code = main(["render", "timing_demo", "-o", str(tmp_path / "t.dot")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and "No space left on device" in err
    assert list(tmp_path.iterdir()) == []  # the temporary file is gone as well
