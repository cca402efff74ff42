"""Help: every command explains itself with a description and an example; bare `autotrans` prints help."""

from __future__ import annotations

import argparse

import pytest

from autotrans import __version__
from autotrans.cli import build_parser, main


def all_commands(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    found: list[tuple[str, ...]] = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found.append((*prefix, name))
                found.extend(all_commands(sub, (*prefix, name)))
    return found


COMMANDS = all_commands(build_parser())


def test_every_command_is_found():
    assert {"list", "check", "render", "run", "nodes", "grasps", "config", "sim", "sim show"} <= {
        " ".join(c) for c in COMMANDS
    }


@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
def test_every_command_has_a_description_and_an_example(command, capsys):
    assert main([*command, "--help"]) == 0
    out = capsys.readouterr().out
    usage, _, rest = out.partition("\n\n")
    assert usage.startswith(f"usage: autotrans {' '.join(command)}")
    description = rest.split("\n\n")[0]
    assert len(description.split()) >= 4 and not description.startswith(("positional", "options"))
    examples = out.split("examples:\n", 1)[1].splitlines()
    assert examples and all(line.strip().startswith("autotrans ") for line in examples if line.strip())
    assert any(line.split()[1 : 1 + len(command)] == list(command) for line in examples)


def test_bare_autotrans_prints_the_help_and_exits_2(capsys):
    assert main([]) == 2
    out, err = capsys.readouterr()
    assert out.startswith("usage: autotrans") and "list the named trees" in out and "examples:" in out
    assert err == ""


def test_a_bare_group_prints_its_help_and_exits_2(capsys):
    assert main(["sim"]) == 2
    out = capsys.readouterr().out
    assert out.startswith("usage: autotrans sim") and "show" in out


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"autotrans {__version__}\n"


def test_config_set_and_trees_may_stand_before_the_command(capsys, tmp_path):
    assert main(["--set", "engine.tick_rate_hz=20", "config"]) == 0
    assert "tick_rate_hz = 20.0" in capsys.readouterr().out
    # before and after: both apply, the later wins
    assert main(["--set", "engine.tick_rate_hz=20", "config", "--set", "engine.tick_rate_hz=25"]) == 0
    assert "tick_rate_hz = 25.0" in capsys.readouterr().out
    toml = tmp_path / "c.toml"
    toml.write_text("[engine]\ntick_rate_hz = 30\n")
    assert main(["--config", str(toml), "config"]) == 0
    assert "tick_rate_hz = 30.0" in capsys.readouterr().out
    assert main(["--trees", str(tmp_path), "list"]) == 0
    assert f"[--trees] {tmp_path}" in capsys.readouterr().out


def test_one_spelling_of_the_output_option_everywhere():
    parser = build_parser()
    spellings = {}
    stack = [parser]
    while stack:
        current = stack.pop()
        for action in current._actions:
            if isinstance(action, argparse._SubParsersAction):
                stack.extend(action.choices.values())
            elif "-o" in action.option_strings:
                spellings[current.prog] = tuple(action.option_strings)
    assert set(spellings) == {
        "autotrans render",
        "autotrans run",
        "autotrans grasps",
        "autotrans sim show",
        "autotrans map show",
        "autotrans map plan",
        "autotrans map build",
    }
    assert set(spellings.values()) == {("-o", "--out")}
