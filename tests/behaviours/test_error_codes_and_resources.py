"""RegisterCloud, DetectGrasps and SelectGrasp: machine-readable error codes, summaries, declared resources."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from robot_fakes import FakeRobot

from autotrans.behaviours.grasping import DetectGraspsError, SelectGraspError
from autotrans.behaviours.perception import RegisterCloudError
from autotrans.behaviours.resources import RunResources
from autotrans.config import Config
from autotrans.engine.loader import load
from autotrans.engine.registry import default_registry
from autotrans.engine.runner import PlainClock, Runner, unmet_requirements
from autotrans.errors import InputError
from autotrans.interfaces import Grasp, PointCloud
from autotrans.randomness import RandomStreams
from autotrans.skills.perception.synthetic import floor_scene
from autotrans.testing import F, S, make_node, read_blackboard, seed_blackboard, tick

CONFIG = Config()


@dataclass
class FakeCamera:
    points: np.ndarray
    viewpoint: tuple[float, float, float]

    def capture(self, frame: str = "base") -> PointCloud:
        return PointCloud(self.points, "base", np.array([self.viewpoint]))


def robot_with(left_points, right_points) -> FakeRobot:
    return FakeRobot(
        {
            "left": FakeCamera(np.asarray(left_points, float), (0.72, 0.52, 0.95)),
            "right": FakeCamera(np.asarray(right_points, float), (0.72, -0.52, 0.95)),
        }
    )


def grasp_at(position) -> Grasp:
    # Straight down, closing along y: the UR10 reaches it near the robot, not 3 m away.
    rotation = np.column_stack([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    return Grasp(position=np.asarray(position, dtype=float), rotation=rotation, width=0.06)


ERROR_PORTS = {"error_code": "{code}", "error_msg": "{msg}"}


def test_register_cloud_reports_no_points_and_unknown_cameras():
    robot = robot_with([[5.0, 0.0, 0.0]], [[0.0, 0.0, 0.9]])
    node = make_node(
        "RegisterCloud", ports={"cloud": "{cloud}", **ERROR_PORTS}, resources={"robot": robot, "config": CONFIG}
    )
    assert tick(node) == F
    assert read_blackboard("code") == RegisterCloudError.NO_POINTS == 103
    assert read_blackboard("msg").startswith("no point of the picking area")
    node = make_node(
        "RegisterCloud",
        ports={"cameras": "left;top", "cloud": "{cloud}", **ERROR_PORTS},
        resources={"robot": robot, "config": CONFIG},
    )
    assert tick(node) == F and read_blackboard("code") == RegisterCloudError.UNKNOWN_CAMERA
    assert node.trace_fields()["error_name"] == "UNKNOWN_CAMERA"


def test_register_cloud_summarises_what_it_registered():
    robot = robot_with([[1.2, 0.1, 0.0]], [[1.5, -0.2, 0.05]])
    node = make_node(
        "RegisterCloud", ports={"cloud": "{cloud}", **ERROR_PORTS}, resources={"robot": robot, "config": CONFIG}
    )
    assert tick(node) == S and read_blackboard("code") == 0
    assert node.summary() == "2 points from left, right (0 of the robot's own removed)"


def detector():
    return make_node(
        "DetectGrasps",
        ports={"cloud": "{cloud}", "grasps": "{grasps}", **ERROR_PORTS},
        resources={"config": CONFIG, "random": RandomStreams(3)},
    )


def test_detect_grasps_reports_no_cloud_empty_cloud_and_no_grasp():
    node = detector()
    assert tick(node) == F and read_blackboard("code") == DetectGraspsError.INVALID_INPUT
    seed_blackboard({"cloud": PointCloud(np.zeros((0, 3)))})
    assert tick(node) == F and read_blackboard("code") == DetectGraspsError.EMPTY_CLOUD
    seed_blackboard({"cloud": PointCloud(np.array([[1.0, 0.0, 0.0], [3.0, 1.0, 0.0], [5.0, -2.0, 0.5]]))})
    assert tick(node) == F and read_blackboard("code") == DetectGraspsError.NO_OBJECTS == 204
    # The message is machine-facing: no wall time in it (the feedback has it).
    assert read_blackboard("msg") == "no object on the floor in 3 points (2 on the support, 1 in clusters under 30)"
    # A wire 0.4 m long, 30 cm over the floor: one object, but no closing region for the fingers.
    wire = np.column_stack([1.0 + 0.01 * np.arange(40), np.zeros(40), np.full(40, 0.3)])
    seed_blackboard({"cloud": PointCloud(wire)})
    assert tick(node) == F and read_blackboard("code") == DetectGraspsError.NO_GRASP
    assert read_blackboard("msg") == "no grasp in 40 points of 1 objects (0 candidates)"
    assert node.feedback_message.startswith("no grasp in 40 points") and node.summary() == ""


def test_detect_grasps_summarises_its_grasps():
    seed_blackboard({"cloud": floor_scene(rng=np.random.default_rng(5))})
    node = detector()
    assert tick(node) == S and read_blackboard("code") == 0
    assert node.summary().startswith(f"{len(read_blackboard('grasps'))} grasps from ")


def test_select_grasp_reports_each_reason_and_summarises_the_choice():
    ports = {"grasps": "{grasps}", "grasp": "{grasp}", **ERROR_PORTS}
    node = make_node("SelectGrasp", ports=ports, resources={"config": CONFIG})
    assert tick(node) == F and read_blackboard("code") == SelectGraspError.INVALID_INPUT
    seed_blackboard({"grasps": []})
    assert tick(node) == F and read_blackboard("code") == SelectGraspError.NO_CANDIDATES
    seed_blackboard({"grasps": [grasp_at((3.0, 0.0, 0.1))]})
    assert tick(node) == F and read_blackboard("code") == SelectGraspError.NONE_REACHABLE == 304
    assert read_blackboard("msg") == "none of 1 grasps is reachable without collision"
    seed_blackboard({"grasps": [grasp_at((3.0, 0.0, 0.1)), grasp_at((1.1, 0.1, 0.10))]})
    assert tick(node) == S and read_blackboard("code") == 0 and read_blackboard("msg") == ""
    line = node.summary()
    assert line.startswith("grasp at (+1.100, +0.100, +0.100) m (base frame), width 60 mm, R = ")
    assert line.endswith("detector's #2; 1 of 2 grasps reachable")
    bad = make_node("SelectGrasp", ports={**ports, "support": "{support}"}, resources={"config": CONFIG})
    seed_blackboard({"support": "table"})
    assert tick(bad) == F and read_blackboard("code") == SelectGraspError.BAD_SUPPORT


def test_nodes_declare_what_they_need_and_what_they_use():
    registry = default_registry()
    assert registry.get("RegisterCloud").requires == ("robot", "config")
    select = registry.get("SelectGrasp")
    assert select.requires == ("config",) and select.uses == ("robot",)
    for spec in registry:
        assert set(spec.requires) | set(spec.uses) <= RunResources.names(), spec.node_id


def test_setup_refuses_a_missing_resource_naming_the_node():
    with pytest.raises(RuntimeError, match="RegisterCloud 'RegisterCloud' needs robot"):
        make_node("RegisterCloud", ports={"cloud": "{cloud}"}, resources={"config": CONFIG})


def test_a_missing_resource_is_reported_before_the_run_with_node_and_file_line():
    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="T">\n<Sequence>\n'
        '  <RegisterCloud name="look" cloud="{c}"/>\n</Sequence></BehaviorTree></root>'
    )
    loaded = load("plan.xml", text=text)
    problems = unmet_requirements(loaded.root, frozenset({"clock", "config", "random"}), "a run without a world")
    assert problems == ["plan.xml:3:3: RegisterCloud 'look' needs robot, which a run without a world lacks"]
    clock = PlainClock(CONFIG.engine.tick_rate_hz)
    with pytest.raises(InputError) as caught:
        Runner(loaded, CONFIG, clock, clock.step)
    assert caught.value.problems == problems


def test_run_resources_know_their_names_and_what_a_run_provides():
    resources = RunResources.from_mapping({"config": CONFIG})
    # the attempt log (detached), the goal log and the chosen grasps are always there
    assert resources.provided() == {"config", "random", "attempts", "goals", "chosen_grasps"}
    with pytest.raises(KeyError, match="no run resource"):
        RunResources.from_mapping({"map": object()})
    with pytest.raises(RuntimeError, match="no robot"):
        resources.need_robot()
