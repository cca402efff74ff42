"""Named trees come from a search path: --trees DIR, $AUTOTRANS_TREES, ./trees, then the installed trees."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from autotrans.cli import main
from autotrans.engine import catalog
from autotrans.package_data import trees_dir


def tree_file(folder: Path, stem: str, tree_id: str, msec: int, comment: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{stem}.xml"
    path.write_text(
        f'<root BTCPP_format="4">\n  <!-- {comment} -->\n'
        f'  <BehaviorTree ID="{tree_id}"><Sleep msec="{msec}"/></BehaviorTree>\n</root>\n'
    )
    return path


@pytest.fixture
def installed(tmp_path, monkeypatch) -> Path:
    """A wheel-like install: the package's trees are a copy outside the checkout, and the user works elsewhere."""
    copy = tmp_path / "site-packages" / "autotrans" / "trees"
    tree_file(copy, "timing_demo", "TimingDemo", 100, "the installed copy")
    monkeypatch.setattr(catalog, "trees_dir", lambda: copy)
    monkeypatch.delenv(catalog.TREES_VARIABLE, raising=False)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    return copy


def test_the_search_path_in_order_without_duplicates(tmp_path):
    first, second, third = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for folder in (first, second, third, tmp_path / "here" / "trees"):
        folder.mkdir(parents=True)
    environ = {catalog.TREES_VARIABLE: os.pathsep.join([str(second), "", str(third), str(first)])}
    path = catalog.tree_search_path([first], environ=environ, cwd=tmp_path / "here")
    assert [(f.path, f.origin) for f in path] == [
        (first, "--trees"),
        (second, "AUTOTRANS_TREES"),
        (third, "AUTOTRANS_TREES"),
        (tmp_path / "here" / "trees", "./trees"),
        (trees_dir(), "installed"),
    ]


def test_a_checkouts_trees_folder_is_the_installed_one_and_counts_once(monkeypatch):
    monkeypatch.delenv(catalog.TREES_VARIABLE, raising=False)
    path = catalog.tree_search_path(cwd=trees_dir().parent)
    assert [f.path.resolve() for f in path] == [trees_dir().resolve()]


def test_a_bad_entry_of_the_variable_is_refused_naming_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(catalog.TREES_VARIABLE, str(tmp_path / "missing"))
    assert main(["list"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and f"AUTOTRANS_TREES: {tmp_path / 'missing'} is not a folder" in err


def test_the_users_trees_folder_wins_over_the_installed_copy(installed, capsys):
    tree_file(Path("trees"), "timing_demo", "TimingDemo", 700, "my edited copy")
    assert main(["render", "timing_demo"]) == 0
    assert "msec=700" in capsys.readouterr().out
    assert main(["render", "TimingDemo"]) == 0  # by tree ID too
    assert "msec=700" in capsys.readouterr().out
    assert main(["list"]) == 0
    out, err = capsys.readouterr()
    line = next(line for line in out.splitlines() if "TimingDemo" in line and "[./trees]" in line)
    assert "my edited copy" in line
    assert any("[installed]" in line and "the installed copy" in line for line in out.splitlines())
    # both definitions are reported, saying which one wins and why
    mine = Path.cwd() / "trees" / "timing_demo.xml"
    assert f"tree ID TimingDemo is also defined in {mine}, which wins (./trees comes before installed" in err
    assert "file name timing_demo is also defined in" in err


def test_without_a_trees_folder_the_installed_copy_runs(installed, capsys, tmp_path):
    assert main(["run", "timing_demo", "-o", str(tmp_path / "r")]) == 0
    assert "TimingDemo: SUCCESS after 0.100 s simulated" in capsys.readouterr().out


def test_trees_option_and_variable_come_first_in_the_order_given(installed, capsys, tmp_path, monkeypatch):
    option, variable = tmp_path / "option", tmp_path / "variable"
    tree_file(option, "mine", "Mine", 200, "from the option")
    tree_file(variable, "mine", "Mine", 300, "from the variable")
    tree_file(variable, "theirs", "Theirs", 400, "only in the variable")
    monkeypatch.setenv(catalog.TREES_VARIABLE, str(variable))
    assert main(["--trees", str(option), "run", "Mine", "-o", str(tmp_path / "r1")]) == 0
    assert "after 0.200 s simulated" in capsys.readouterr().out
    assert main(["run", "Mine", "-o", str(tmp_path / "r2")]) == 0
    assert "after 0.300 s simulated" in capsys.readouterr().out
    assert main(["run", "Theirs", "--trees", str(option), "-o", str(tmp_path / "r3")]) == 0
    assert "after 0.400 s simulated" in capsys.readouterr().out
    assert main(["list", "--trees", str(option)]) == 0
    out, err = capsys.readouterr()
    assert "[--trees]" in out and "[AUTOTRANS_TREES]" in out
    assert "Mine is also defined in" in err and "which wins (--trees comes before AUTOTRANS_TREES" in err


def test_check_without_paths_checks_the_whole_search_path(installed, capsys, tmp_path):
    broken = tmp_path / "mine"
    broken.mkdir()
    (broken / "broken.xml").write_text('<root BTCPP_format="4"><BehaviorTree ID="B"><Nope/></BehaviorTree></root>')
    assert main(["check", "--trees", str(broken)]) == 2
    out, err = capsys.readouterr()
    assert f"{installed / 'timing_demo.xml'}: ok" in out and "unknown node 'Nope'" in err


def test_two_files_of_one_folder_with_the_same_tree_id_are_reported(installed, capsys):
    tree_file(Path("trees"), "a", "Same", 100, "first")
    tree_file(Path("trees"), "b", "Same", 200, "second")
    assert main(["list"]) == 0
    err = capsys.readouterr().err
    first = Path.cwd() / "trees" / "a.xml"
    assert f"tree ID Same is also defined in {first}; `autotrans run Same` runs the one in a.xml" in err
