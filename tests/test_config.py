"""Configuration: defaults from the paper, TOML files, --set overrides, and clear refusals."""

from __future__ import annotations

import tomllib

import pytest

from autotrans import config
from autotrans.errors import InputError


def test_defaults_carry_the_papers_values():
    defaults = config.Config()
    assert defaults.engine.tick_rate_hz == 40.0
    assert defaults.gripper.max_width == 0.085
    assert defaults.arm.d1 == 0.1273
    assert defaults.robot.basket_size == (0.51, 0.605, 0.195)


def test_toml_file_and_set_overrides_apply_in_order(tmp_path):
    file = tmp_path / "c.toml"
    file.write_text("[engine]\ntick_rate_hz = 20\n[robot]\nbasket_xy = [0.1, 0.2]\n")
    loaded = config.load(file, ["engine.tick_rate_hz=10"])
    assert loaded.engine.tick_rate_hz == 10.0 and loaded.robot.basket_xy == (0.1, 0.2)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "engine.tick_rate_hz=fast",
            "--set engine.tick_rate_hz=fast: engine.tick_rate_hz must be a number, not 'fast'",
        ),
        ("engine.tick_rate_hz=0", "engine.tick_rate_hz = 0.0 is below its minimum 1.0"),
        ("engine.nope=1", "unknown key 'engine.nope'; known here: tick_rate_hz"),
        ("nope.x=1", "unknown key 'nope'"),
        ("engine=1", "'engine' is a section"),
        ("engine.max_tree_file_bytes=1.5", "must be a whole number"),
        ("robot.basket_xy=[1]", "must have 2 values"),
        ("noequals", "expected section.key=value"),
    ],
)
def test_bad_overrides_are_refused_with_one_clear_line(override, message):
    with pytest.raises(InputError) as caught:
        config.load(overrides=[override])
    assert len(caught.value.problems) == 1 and message in caught.value.problems[0]


def test_bad_files_are_refused(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("[engine\n")
    with pytest.raises(InputError, match="not valid TOML"):
        config.load(broken)
    with pytest.raises(InputError, match="cannot read the config file"):
        config.load(tmp_path / "missing.toml")
    nested = tmp_path / "n.toml"
    nested.write_text("engine = 3\n")
    with pytest.raises(InputError, match="write it as a \\[engine\\] table"):
        config.load(nested)


def test_to_toml_round_trips_every_key():
    text = config.to_toml()
    data = tomllib.loads(text)
    rebuilt = config._merge(config.Config(), data, origin="round trip", prefix="")
    assert rebuilt == config.Config()

    def leaves(table):
        return sum(leaves(v) if isinstance(v, dict) else 1 for v in table.values())

    assert len(config.describe()) == leaves(data)


def test_every_config_key_documents_where_it_comes_from():
    for key, _value, help_text in config.describe():
        assert help_text, f"{key} has no help"


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["gripper.max_width=0.09"], "rank.beta = 0.085 but gripper.max_width = 0.09"),
        (["grasping.min_width=0.01"], "rank.alpha = 0.005 but grasping.min_width = 0.01"),
        (["gripper.finger_width=0.02"], "gripper.outer_diameter - 2 * gripper.finger_width = 0.065"),
    ],
)
def test_values_that_describe_one_quantity_must_agree(overrides, message):
    with pytest.raises(InputError) as caught:
        config.load(overrides=overrides)
    assert any(message in problem for problem in caught.value.problems)


def test_consistent_changes_are_accepted():
    changed = config.load(overrides=["gripper.max_width=0.09", "rank.beta=0.09", "gripper.outer_diameter=0.11"])
    assert changed.gripper.max_width == changed.rank.beta == 0.09
