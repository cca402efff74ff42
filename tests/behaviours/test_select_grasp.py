"""SelectGrasp on a mocked blackboard: feasibility, the paper's rank, and its failure."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.engine.loader import load
from autotrans.errors import InputError
from autotrans.interfaces import Grasp, PointCloud
from autotrans.testing import F, S, make_node, read_blackboard, seed_blackboard, tick

CONFIG = Config()


def grasp_at(
    position, approach=(0.0, 0.0, -1.0), closing=(0.0, 1.0, 0.0), width=0.06, score=0.5, contacts=(3, 3)
) -> Grasp:
    a = np.asarray(approach, dtype=float) / np.linalg.norm(approach)
    c = np.asarray(closing, dtype=float)
    c = c - a * (c @ a)
    c /= np.linalg.norm(c)
    return Grasp(
        position=np.asarray(position, dtype=float),
        rotation=np.column_stack([a, c, np.cross(a, c)]),
        width=width,
        score=score,
        parts={"viable_left": float(contacts[0]), "viable_right": float(contacts[1])},
    )


def floor_cloud() -> PointCloud:
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(0.8, 1.6, 5000), rng.uniform(-0.5, 0.5, 5000), np.zeros(5000)])
    return PointCloud(points)


def test_chooses_the_reachable_grasp_with_the_highest_rank():
    low = grasp_at((1.1, 0.0, 0.07))
    high = grasp_at((1.1, 0.1, 0.10))
    unreachable = grasp_at((3.0, 0.0, 0.10))  # far beyond the UR10's reach
    seed_blackboard({"grasps": [unreachable, low, high], "cloud": floor_cloud()})
    node = make_node(
        "SelectGrasp",
        ports={"grasps": "{grasps}", "cloud": "{cloud}", "grasp": "{grasp}"},
        resources={"config": CONFIG},
    )
    assert tick(node) == S
    chosen = read_blackboard("grasp")
    assert chosen.grasp is high
    assert chosen.rank == pytest.approx(chosen.w * chosen.h * chosen.v)
    assert "2 of 3 grasps reachable" in node.feedback_message


def test_fails_when_nothing_is_reachable():
    seed_blackboard({"grasps": [grasp_at((3.0, 0.0, 0.1))]})
    node = make_node("SelectGrasp", ports={"grasps": "{grasps}", "grasp": "{grasp}"}, resources={"config": CONFIG})
    assert tick(node) == F
    assert "none of 1 grasps is reachable" in node.feedback_message
    with pytest.raises(KeyError):
        read_blackboard("grasp")


def test_basket_support_measures_height_from_the_basket_bottom():
    grasp = grasp_at((-0.18, 0.0, CONFIG.robot.base_size[2] + 0.12))
    seed_blackboard({"grasps": [grasp]})
    node = make_node(
        "SelectGrasp", ports={"grasps": "{grasps}", "support": "basket", "grasp": "{g}"}, resources={"config": CONFIG}
    )
    assert tick(node) == S
    assert read_blackboard("g").h == pytest.approx(0.125 * 0.12)


def test_a_bad_support_literal_is_refused_at_load():
    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="T">\n<SelectGrasp grasps="{g}" support="table" '
        'grasp="{best}"/>\n</BehaviorTree></root>'
    )
    with pytest.raises(InputError) as caught:
        load("t.xml", text=text)
    assert caught.value.problems == ["t.xml:2:1: SelectGrasp: support='table' must be one of floor, basket"]


def test_missing_grasps_entry_fails_with_the_reason():
    node = make_node("SelectGrasp", ports={"grasps": "{grasps}", "grasp": "{g}"}, resources={"config": CONFIG})
    assert tick(node) == F
    assert "reads {grasps}, which nothing has written yet" in node.feedback_message


def test_fails_when_no_reachable_grasp_has_jaw_support():
    seed_blackboard({"grasps": [grasp_at((1.1, 0.0, 0.07), contacts=(0, 0))], "cloud": floor_cloud()})
    node = make_node(
        "SelectGrasp",
        ports={"grasps": "{grasps}", "cloud": "{cloud}", "grasp": "{grasp}", "error_code": "{code}"},
        resources={"config": CONFIG},
    )
    assert tick(node) == F
    assert read_blackboard("code") == 305
    assert "none of the 1 reachable grasps (of 1) has 1 viable contact(s) seen on a jaw" in node.feedback_message


def standing_can(centre=(1.1, 0.0), diameter=0.066, height=0.122) -> np.ndarray:
    """The side wall and the lid of a standing can on the floor."""
    rng = np.random.default_rng(2)
    angle, z = rng.uniform(0.0, 2.0 * np.pi, 3000), rng.uniform(0.0, height, 3000)
    wall = np.column_stack([centre[0] + diameter / 2 * np.cos(angle), centre[1] + diameter / 2 * np.sin(angle), z])
    radius = diameter / 2 * np.sqrt(rng.uniform(0.0, 1.0, 1000))
    lid_angle = rng.uniform(0.0, 2.0 * np.pi, 1000)
    lid = np.column_stack(
        [centre[0] + radius * np.cos(lid_angle), centre[1] + radius * np.sin(lid_angle), np.full(1000, height)]
    )
    return np.vstack([wall, lid])


def test_grasps_fitting_the_open_hand_with_level_pads_come_first_and_grasps_are_centred():
    can = standing_can()
    top = 0.122 + 0.01
    tilt = np.radians(8.0)
    # Both from above on the can: the better-scored one tilts its pads 8 degrees off the can's wall.
    tilted = grasp_at((1.1, 0.0, top), approach=(0.0, -np.sin(tilt), -np.cos(tilt)), score=0.9)
    level = grasp_at((1.1, 0.008, top), score=0.5)  # 8 mm off the can's axis
    ports = {"grasps": "{grasps}", "cloud": "{cloud}", "objects": "{objects}", "grasp": "{grasp}"}
    seed_blackboard({"grasps": [tilted, level], "cloud": PointCloud(can), "objects": [can]})
    centring = dataclasses.replace(CONFIG, hand_fit=dataclasses.replace(CONFIG.hand_fit, centre=True, prefer_fit=True))
    node = make_node("SelectGrasp", ports=ports, resources={"config": centring})
    assert tick(node) == S
    chosen = read_blackboard("grasp").grasp
    assert chosen.rotation == pytest.approx(level.rotation)
    assert chosen.position[1] == pytest.approx(0.0, abs=0.002)  # centred on the can
    # Without the preference the better-ranked tilted grasp wins.
    plain = dataclasses.replace(CONFIG, hand_fit=dataclasses.replace(CONFIG.hand_fit, prefer_fit=False))
    node = make_node("SelectGrasp", ports=ports, resources={"config": plain})
    assert tick(node) == S
    assert read_blackboard("grasp").grasp.rotation == pytest.approx(tilted.rotation)


def test_a_grasp_with_its_fingertips_in_the_basket_bottom_is_backed_off_and_chosen():
    # A hand fork lying flat on the basket's bottom, 2-5 cm high; the detector (run on the object alone)
    # deepened its grasp until the fingertips were 2 cm into the deck (campaign s6, tools-001).
    deck = CONFIG.robot.base_size[2]
    rng = np.random.default_rng(2)
    fork = np.column_stack(
        [rng.uniform(-0.26, -0.13, 800), rng.uniform(-0.02, 0.02, 800), deck + rng.uniform(0.02, 0.05, 800)]
    )
    x = -0.2
    deep = grasp_at((x, 0.0, deck - 0.02 + CONFIG.gripper.hand_depth), width=0.04)
    ports = {"grasps": "{grasps}", "support": "basket", "objects": "{objects}", "grasp": "{g}"}
    # The back-off alone (reach.clear_support), without the levelling of low objects that also lifts the tips.
    unlevelled = dataclasses.replace(CONFIG, flat_objects=dataclasses.replace(CONFIG.flat_objects, in_basket=False))
    off = dataclasses.replace(unlevelled, reach=dataclasses.replace(CONFIG.reach, clear_support=False))
    for config, status in ((off, F), (unlevelled, S)):
        seed_blackboard({"grasps": [deep], "objects": [fork]})
        node = make_node("SelectGrasp", ports=ports, resources={"config": config})
        assert tick(node) == status, node.feedback_message
    chosen = read_blackboard("g").grasp
    tips = chosen.position[2] - CONFIG.gripper.hand_depth
    assert tips == pytest.approx(deck + CONFIG.grip.support_clearance, abs=1e-6)
    np.testing.assert_allclose(chosen.position[:2], deep.position[:2], atol=0.02)  # centring may move it across


def test_a_grasp_next_to_the_last_chosen_one_gives_way_to_another_object_until_none_is_left():
    from autotrans.skills.grasping.memory import ChosenGrasps

    memory = ChosenGrasps()
    resources = {"config": CONFIG, "chosen_grasps": memory}
    first = grasp_at((1.1, 0.1, 0.10))  # the best: chosen first, say it fails by physics
    again = grasp_at((1.1, 0.11, 0.10))  # the same object, 1 cm away: detected once more after the failure
    other = grasp_at((1.1, -0.2, 0.07))  # another object, ranked lower
    ports = {"grasps": "{grasps}", "cloud": "{cloud}", "grasp": "{grasp}"}

    def choose(grasps: list[Grasp], config: Config = CONFIG) -> Grasp:
        # Which of ``grasps`` was chosen (the chosen one may be backed off the floor by a few millimetres).
        seed_blackboard({"grasps": grasps, "cloud": floor_cloud()})
        node = make_node("SelectGrasp", ports=ports, resources={**resources, "config": config})
        assert tick(node) == S
        position = read_blackboard("grasp").grasp.position
        return min(grasps, key=lambda g: float(np.linalg.norm(g.position[:2] - position[:2])))

    assert choose([first, other]) is first
    assert len(memory) == 1
    assert choose([again, other]) is other  # not the failed spot again while another object has a good grasp
    assert choose([again]) is again  # nothing else is left: tried again
    off = dataclasses.replace(CONFIG, selection=dataclasses.replace(CONFIG.selection, retry_elsewhere_count=0))
    assert choose([again, other], off) is again  # off: the rank alone


def test_a_strong_grasp_is_chosen_before_weak_ones_meeting_more_preferences():
    # Jaw support seen on both jaws is preferred; a grasp scoring 0.3 has it, one scoring 0.8 has one jaw seen.
    weak = grasp_at((1.1, 0.1, 0.10), score=0.3, contacts=(3, 3))
    strong = grasp_at((1.1, -0.2, 0.07), score=0.8, contacts=(3, 0))
    ports = {"grasps": "{grasps}", "cloud": "{cloud}", "grasp": "{grasp}"}
    off = dataclasses.replace(CONFIG, score_floor=dataclasses.replace(CONFIG.score_floor, floors=()))
    above = dataclasses.replace(CONFIG, score_floor=dataclasses.replace(CONFIG.score_floor, within_tiers=False))
    for config, expected in ((CONFIG, strong), (above, strong), (off, weak)):
        seed_blackboard({"grasps": [weak, strong], "cloud": floor_cloud()})
        node = make_node("SelectGrasp", ports=ports, resources={"config": config})
        assert tick(node) == S, node.feedback_message
        chosen = read_blackboard("grasp").grasp
        assert chosen.score == expected.score
        np.testing.assert_allclose(chosen.position[:2], expected.position[:2], atol=0.01)
    # Only weak grasps: the preferences choose among them as before.
    seed_blackboard({"grasps": [weak, dataclasses.replace(strong, score=0.25)], "cloud": floor_cloud()})
    node = make_node("SelectGrasp", ports=ports, resources={"config": CONFIG})
    assert tick(node) == S
    assert read_blackboard("grasp").grasp.score == weak.score


def test_a_grasp_from_the_floor_scoring_under_the_least_score_is_refused():
    hopeless = grasp_at((1.1, 0.1, 0.10), score=0.1)
    ports = {"grasps": "{grasps}", "cloud": "{cloud}", "grasp": "{grasp}", "support": "floor"}
    seed_blackboard({"grasps": [hopeless], "cloud": floor_cloud()})
    node = make_node("SelectGrasp", ports=ports, resources={"config": CONFIG})
    assert tick(node) == F
    assert node.error_code == 305  # NO_SUPPORTED
    assert "and a score of at least 0.20 (0 have)" in node.feedback_message
    off = dataclasses.replace(CONFIG, score_floor=dataclasses.replace(CONFIG.score_floor, least_floor=0.0))
    seed_blackboard({"grasps": [hopeless], "cloud": floor_cloud()})
    node = make_node("SelectGrasp", ports=ports, resources={"config": off})
    assert tick(node) == S


def lying_can_cloud(centre=(1.1, 0.0), length=0.11, width=0.075, height=0.03) -> np.ndarray:
    """A crushed can's seen top and near side, long along x, 3 cm over the floor."""
    xs = np.arange(-length / 2, length / 2 + 1e-9, 0.003) + centre[0]
    ys = np.arange(-width / 2, width / 2 + 1e-9, 0.003) + centre[1]
    x, y = np.meshgrid(xs, ys)
    top = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, height)])
    zs = np.arange(0.005, height, 0.003)
    x, z = np.meshgrid(xs, zs)
    side = np.column_stack([x.ravel(), np.full(x.size, centre[1] - width / 2), z.ravel()])
    return np.concatenate([top, side])


@pytest.mark.parametrize("prefer", [True, False])
def test_on_a_low_object_a_near_vertical_grasp_is_levelled_fingertips_low_and_chosen_first(prefer):
    can = lying_can_cloud()
    floor = floor_cloud().points
    # Tilted 20 deg about x: the stronger grasp, with jaw support seen; its high finger would close over the can.
    tilted = grasp_at((1.1, -0.02, 0.09), approach=(0.0, 0.34, -0.94), closing=(0.0, 0.94, 0.34), score=0.6)
    # Leaning 8 deg, weaker, no contact seen on either jaw (the can's 3 cm sides are rarely seen).
    leaning = grasp_at(
        (1.1, 0.005, 0.1), approach=(0.14, 0.0, -0.99), closing=(0.0, 1.0, 0.1), score=0.4, contacts=(0, 0)
    )
    config = dataclasses.replace(CONFIG, flat_objects=dataclasses.replace(CONFIG.flat_objects, prefer_low_pads=prefer))
    seed_blackboard({"grasps": [tilted, leaning], "cloud": PointCloud(np.concatenate([floor, can])), "objects": [can]})
    node = make_node(
        "SelectGrasp",
        ports={"grasps": "{grasps}", "cloud": "{cloud}", "objects": "{objects}", "grasp": "{grasp}"},
        resources={"config": config},
    )
    assert tick(node) == S, node.feedback_message
    chosen = read_blackboard("grasp").grasp
    if not prefer:
        assert chosen is tilted  # the leaning grasp has no jaw support
        return
    assert np.allclose(chosen.approach, [0.0, 0.0, -1.0]) and abs(chosen.closing[2]) < 1e-9
    tips = chosen.position + CONFIG.gripper.hand_depth * chosen.approach
    assert tips[2] == pytest.approx(CONFIG.flat_objects.tip_clearance)
    assert np.allclose(tips[:2], [1.1, 0.0], atol=0.004)  # slid to the can's middle, centred across it
