"""Configuration: defaults from the paper, TOML files, --set overrides, and clear refusals."""

from __future__ import annotations

import dataclasses
import re
import tomllib
from pathlib import Path

import pytest

from autotrans import config, config_loading
from autotrans.cli import main
from autotrans.errors import InputError
from autotrans.skills.grasping.rank import RankConstants

REPO = Path(__file__).resolve().parents[1]
CONFIG_MODULES = {REPO / "autotrans" / "config.py", REPO / "autotrans" / "config_loading.py"}

# Keys no module of autotrans reads, each with why it stays.
READ_ELSEWHERE = {
    # The engine's cap on Repeat/RetryUntilSuccessful cycles per tick: the engine is about to read it.
    "engine.max_loops_per_tick",
}

# Key names that occur in more than one section, each a different quantity (or one per profile).
SHARED_NAMES = {
    # quality.top_k is how many ranks AP averages over, grasping.top_k how many grasps the detector returns.
    "top_k",
    # costmap_2d's obstacle layer has its obstacle_range in each costmap: the local window's and the planning one's.
    "obstacle_range",
    # Each disturbance profile holds a value of every disturbance; one profile is active at a time.
    *(f.name for f in dataclasses.fields(config.DisturbanceProfileConfig)),
}


def test_defaults_carry_the_papers_values():
    defaults = config.Config()
    assert defaults.engine.tick_rate_hz == 40.0
    assert defaults.gripper.max_width == 0.085
    assert defaults.arm.d1 == 0.1273
    assert defaults.robot.basket_size == (0.51, 0.605, 0.195)


def test_toml_file_and_set_overrides_apply_in_order(tmp_path):
    file = tmp_path / "c.toml"
    file.write_text("[engine]\ntick_rate_hz = 20\n[robot]\nbasket_xy = [0.1, 0.2]\n")
    loaded = config_loading.load(file, ["engine.tick_rate_hz=10"])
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
        ("rank.alpha=0.01", "unknown key 'rank.alpha'"),
        ("gripper.outer_diameter=0.11", "unknown key 'gripper.outer_diameter'"),
    ],
)
def test_bad_overrides_are_refused_with_one_clear_line(override, message):
    with pytest.raises(InputError) as caught:
        config_loading.load(overrides=[override])
    assert len(caught.value.problems) == 1 and message in caught.value.problems[0]


@pytest.mark.parametrize(
    ("override", "shown"),
    [
        ("engine.tick_rate_hz=nan", "engine.tick_rate_hz = nan"),
        ("run.time_budget_s=inf", "run.time_budget_s = inf"),
        ("scene.pile_radius=-inf", "scene.pile_radius = -inf"),
        ("robot.basket_xy=[0.1, nan]", "robot.basket_xy = nan"),
        ("disturbances.realistic.wind_mean_speed=+inf", "disturbances.realistic.wind_mean_speed = inf"),
    ],
)
def test_non_finite_numbers_are_refused(override, shown):
    with pytest.raises(InputError) as caught:
        config_loading.load(overrides=[override])
    [problem] = caught.value.problems
    assert problem == f"--set {override}: {shown} is not a finite number; give a finite value"


def test_non_finite_numbers_in_a_file_are_refused_with_the_file_name(tmp_path):
    file = tmp_path / "bad.toml"
    file.write_text("[arm]\nmount_xyz = [0.66, nan, 0.83]\n")
    with pytest.raises(InputError) as caught:
        config_loading.load(file)
    assert caught.value.problems == [f"{file}: arm.mount_xyz = nan is not a finite number; give a finite value"]


def test_the_command_line_refuses_nan_with_exit_2_and_one_line(capsys):
    assert main(["config", "--set", "engine.tick_rate_hz=nan"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == [
        "autotrans: --set engine.tick_rate_hz=nan: engine.tick_rate_hz = nan is not a finite number; "
        "give a finite value"
    ]


def test_bad_files_are_refused(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("[engine\n")
    with pytest.raises(InputError, match="not valid TOML"):
        config_loading.load(broken)
    with pytest.raises(InputError, match="cannot read the config file"):
        config_loading.load(tmp_path / "missing.toml")
    nested = tmp_path / "n.toml"
    nested.write_text("engine = 3\n")
    with pytest.raises(InputError, match="write it as a \\[engine\\] table"):
        config_loading.load(nested)


def test_to_toml_round_trips_every_key():
    text = config_loading.to_toml()
    data = tomllib.loads(text)
    rebuilt = config_loading.apply_table(config.Config(), data, origin="round trip")
    assert rebuilt == config.Config()

    def leaves(table):
        return sum(leaves(v) if isinstance(v, dict) else 1 for v in table.values())

    assert len(config_loading.describe()) == leaves(data)


def test_every_config_key_documents_where_it_comes_from():
    for key, _value, help_text in config_loading.describe():
        assert help_text, f"{key} has no help"
        # Help says what a key is and where its default comes from, not what a benchmark measured.
        assert not re.search(r"\d\s*(ms|ns)\b|AP@|cores", help_text), f"{key}'s help quotes a measurement"


def _sections(obj, path=()):
    """(dotted key path, names of the sections and section classes it lies in) for every key."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            for key, context in _sections(value, (*path, f.name)):
                yield key, (type(value).__name__, *context)
        else:
            yield (*path, f.name), path


def _sources(folder: str) -> dict[Path, str]:
    return {p: p.read_text(encoding="utf-8") for p in (REPO / folder).rglob("*.py") if p not in CONFIG_MODULES}


def _readers(key: tuple[str, ...], context: tuple[str, ...], sources: dict[Path, str]) -> list[Path]:
    # A reader accesses the key as an attribute in a module that names one of its sections (by attribute
    # or by class), e.g. ``config.camera.width`` or ``camera: CameraConfig`` ... ``camera.width``.
    attribute = re.compile(rf"\.{key[-1]}\b")
    sections = [re.compile(rf"\b{name}\b") for name in context]
    return [path for path, text in sources.items() if attribute.search(text) and any(s.search(text) for s in sections)]


def test_every_config_key_is_read_outside_config():
    package = _sources("autotrans")
    unread = []
    for key, context in _sections(config.Config()):
        dotted = ".".join(key)
        if dotted in READ_ELSEWHERE:
            continue
        if not _readers(key, context, package):
            unread.append(dotted)
    assert unread == [], f"no module of autotrans reads {unread}: delete the keys or read them"
    assert READ_ELSEWHERE <= {key for key, _, _ in config_loading.describe()}, "the allow-list names a deleted key"


def test_one_key_per_physical_quantity():
    names: dict[str, list[str]] = {}
    for key, _ in _sections(config.Config()):
        names.setdefault(key[-1], []).append(".".join(key))
    repeated = {name: keys for name, keys in names.items() if len(keys) > 1 and name not in SHARED_NAMES}
    assert repeated == {}
    helps: dict[str, list[str]] = {}
    for key, _value, help_text in config_loading.describe():
        if not key.startswith("disturbances.realistic."):  # the profiles share their keys' help
            helps.setdefault(help_text, []).append(key)
    assert [keys for keys in helps.values() if len(keys) > 1] == []
    # Quantities that used to be set twice are single keys now, or derived.
    keys = {key for key, _, _ in config_loading.describe()}
    walls = [key for key in keys if "wall" in key.split(".")[-1] and "bin" not in key]
    assert walls == ["robot.basket_wall"]
    assert [key for key in keys if key.endswith("palm_thickness") or key.endswith("palm_size")] == [
        "gripper.palm_thickness"
    ]
    assert not {"rank.alpha", "rank.beta", "rank.gamma", "gripper.outer_diameter", "gripper.hand_height"} & keys


def test_derived_values_follow_their_keys():
    loaded = config_loading.load(
        overrides=["gripper.max_width=0.09", "gripper.finger_width=0.012", "grasping.min_width=0.01"]
    )
    assert loaded.gripper.outer_diameter == pytest.approx(0.09 + 2 * 0.012)
    assert loaded.gripper.hand_height == loaded.gripper.pad_size[0]
    constants = RankConstants.from_config(loaded)
    assert (constants.alpha, constants.beta, constants.gamma) == (0.01, 0.09, loaded.grasping.aperture_margin)
    assert (constants.height_scale, constants.verticality_scale) == (0.125, 0.25)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["gripper.finger_width=0.005"], "gripper.pad_size's thickness 0.00635 is not below gripper.finger_width"),
        (["grasping.min_width=0.09"], "grasping.min_width = 0.09 is not below gripper.max_width = 0.085"),
    ],
)
def test_values_that_cannot_hold_together_are_refused(overrides, message):
    with pytest.raises(InputError) as caught:
        config_loading.load(overrides=overrides)
    assert any(message in problem for problem in caught.value.problems)
