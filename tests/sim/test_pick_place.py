"""Picking in the default world: the pick trees and the leaves around the hand, against the simulated robot.

The pile is taken away and single objects are placed by hand, so each test shows one thing: a can picked
from the floor into the basket by the PickOne tree (and the floor then found empty by AreaEmpty), a bag
held by its knot passing the hand-state check and an empty close failing it, an apple taken from the
basket (seen by the hand-eye camera) into the bin found by the drop-point rule, and DetectGrasps failing
on an empty basket as the
hand-eye camera sees it (a known failure, marked). Success is read from the world's ground truth.
"""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
import trimesh

from autotrans import config_loading
from autotrans.behaviours.grasping import DetectGraspsError
from autotrans.behaviours.hand import CheckHandStateError
from autotrans.experiments.trial import TrialSpec, run_in_session
from autotrans.interfaces import Grasp
from autotrans.randomness import RandomStreams
from autotrans.sim.ground_truth import SimGroundTruth
from autotrans.sim.objects import OBJECT_SETS, load_object
from autotrans.sim.session import open_session
from autotrans.skills.manipulation import kinematics
from autotrans.skills.manipulation.attempts import AttemptClass, AttemptLog
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.testing import F, R, S, make_node, read_blackboard, seed_blackboard, tick

# The ideal profile: no wind to slide a light object away before the fingers arrive.
CONFIG = config_loading.load(overrides=["disturbances.profile=ideal"])
IN_FRONT = (1.3, 0.05)  # robot base frame: in front of the robot, within the fixed cameras' view
DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # approach down, closing along y


def spec_of(name: str):
    [spec] = [s for group in OBJECT_SETS.values() for s in group if s.name == name]
    return spec


def clear_pile(session) -> None:
    """Take every pile object out of the world (and out of the scene's list, which the ground truth reads)."""
    for name, body in list(session.scene.objects.items()):
        p.removeBody(body, physicsClientId=session.world.client)
        del session.scene.objects[name]


def place(session, name: str, base_xyz, rotation: np.ndarray | None = None) -> int:
    """Put object ``name`` at ``base_xyz`` (robot base frame) and let it settle."""
    pose = np.eye(4)
    if rotation is not None:
        pose[:3, :3] = rotation
    pose[:3, 3] = base_xyz
    body = load_object(session.world.client, spec_of(name), session.robot.base_matrix() @ pose)
    session.scene.objects[name] = body
    session.world.step_for(1.0)
    return body


def in_base(session, body: int) -> np.ndarray:
    return np.linalg.inv(session.robot.base_matrix()) @ session.world.body_pose(body)


def resources(session, log: AttemptLog | None = None) -> dict:
    given = {"clock": session.world.clock, "config": CONFIG, "robot": session.robot, "random": RandomStreams(0)}
    if log is not None:
        truth = SimGroundTruth(session)
        log.attach(truth, session.robot.base_matrix, CONFIG.attempts)
        given.update(ground_truth=truth, attempts=log)
    return given


def run_node(session, node, budget: float = 60.0):
    """Tick ``node`` once per control period, stepping the world between ticks, until it finishes."""
    end = session.world.clock.now() + budget
    status = tick(node)
    while status == R and session.world.clock.now() < end:
        session.world.step()
        status = tick(node)
    return status


def node(session, node_id: str, given: dict, **ports: str):
    bound = {"error_code": "{code}", "error_msg": "{msg}", **ports}
    return make_node(node_id, ports=bound, resources=given)


def tool_down(xyz, opening: float) -> np.ndarray:
    """Collision-free joints with the tool pointing down and the flange at ``xyz`` (robot base frame)."""
    flange = np.eye(4)
    flange[:3, :3] = np.diag([1.0, -1.0, -1.0])
    flange[:3, 3] = xyz
    mount = kinematics.base_to_arm(CONFIG.arm)
    scene = CollisionScene.from_config(CONFIG)
    home = np.array(CONFIG.arm.home)
    solutions = kinematics.inverse(np.linalg.inv(mount) @ flange, CONFIG.arm, q_ref=home)
    free = [q for q in solutions if not scene.in_collision(q, opening)]
    return min(free, key=lambda q: float(np.abs(q - home).sum()))


def move_arm(session, given: dict, joints: np.ndarray) -> None:
    mover = node(session, "MoveArm", given, goal=";".join(f"{v:.6f}" for v in joints))
    assert run_node(session, mover) == S, read_blackboard("msg")


def top_down_grasp(top_xyz, width: float, bite: float, closing=(0.0, 1.0, 0.0)) -> Grasp:
    """A grasp straight down onto ``top_xyz`` (base frame), the fingers ``bite`` below it, closing along ``closing``."""
    closing = np.asarray(closing, dtype=float)
    rotation = np.column_stack([[0.0, 0.0, -1.0], closing, np.cross([0.0, 0.0, -1.0], closing)])
    position = np.asarray(top_xyz, dtype=float) + [0.0, 0.0, CONFIG.gripper.hand_depth - bite]
    return Grasp(position, rotation, width=width)


@pytest.mark.slow
def test_pick_one_takes_a_can_from_the_floor_into_the_basket_then_the_floor_is_empty():
    with open_session(CONFIG, 0, object_set="garbage", robot_at="pick") as session:
        clear_pile(session)
        spec = spec_of("can_1")
        can = place(session, "can_1", (*IN_FRONT, spec.extents[2] / 2.0 + 0.002))
        pick = TrialSpec("PickOne", config=CONFIG, blackboard=(("source", "floor"), ("destination", "basket")))
        result = run_in_session(session, pick)
        assert result.run.succeeded, result.run.reason
        session.world.step_for(1.0)
        assert session.in_basket() == ["can_1"], in_base(session, can)[:3, 3]
        [attempt] = result.attempts
        assert attempt.attempt_class is AttemptClass.SUCCESS and attempt.target == "can_1"
        assert (attempt.source, attempt.destination) == ("floor", "basket")
        assert result.blackboard["attempt"] == "success"
        # Nothing left on the floor: the verdict that ends ClearArea.
        assert run_in_session(session, TrialSpec("AreaEmpty", config=CONFIG)).run.succeeded


def collision_mesh(name: str) -> trimesh.Trimesh:
    """The object's collision pieces in its own frame."""
    return trimesh.load(spec_of(name).folder / f"{name}_collision.obj", force="mesh", process=False)


def knot_frame(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bag's up axis, the knot's thin axis and the knot's centre, in the bag's frame (from its collision mesh)."""
    mesh = collision_mesh(name)
    parts = mesh.split(only_watertight=False)
    ears = min(parts, key=lambda part: part.bounding_box_oriented.primitive.extents.min())
    box = ears.bounding_box_oriented.primitive
    axes = box.transform[:3, :3]
    thin, tall, _long = (axes[:, i] for i in np.argsort(box.extents))  # the ears: 12 mm x 30 mm x 90 mm
    centre = box.transform[:3, 3]
    return (tall if tall @ centre > 0 else -tall), thin, centre


def rotation_taking(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation taking unit vector ``a`` onto unit vector ``b``."""
    v, c = np.cross(a, b), float(a @ b)
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


@pytest.mark.slow
def test_a_bag_held_by_its_knot_passes_the_hand_state_check_and_an_empty_close_fails_it():
    with open_session(CONFIG, 0, object_set="bags", robot_at="pick") as session:
        clear_pile(session)
        given = resources(session)
        # An empty close over the bare floor: fully closed, the hand-eye camera sees the ground.
        move_arm(session, given, tool_down((*IN_FRONT, 0.6), CONFIG.gripper.max_width))
        session.robot.gripper.close(CONFIG.gripper.grasp_force)
        session.world.step_for(1.0)
        check = node(session, "CheckHandState", given, held="{held}")
        assert run_node(session, check) == F and read_blackboard("code") == CheckHandStateError.NOT_HELD
        assert read_blackboard("held") is False
        move_arm(session, given, np.array(CONFIG.arm.home))

        up, thin, centre = knot_frame("bag_small")
        rotation = rotation_taking(up, np.array([0.0, 0.0, 1.0]))
        bottom = float((collision_mesh("bag_small").vertices @ rotation.T)[:, 2].min())
        bag = place(session, "bag_small", (*IN_FRONT, 0.005 - bottom), rotation)
        pose = in_base(session, bag)
        knot = pose[:3, :3] @ centre + pose[:3, 3]
        closing = pose[:3, :3] @ thin
        closing[2] = 0.0
        top = knot + [0.0, 0.0, 0.015]  # the ears' top edge
        grasp = top_down_grasp(top, 0.04, bite=0.04, closing=closing / np.linalg.norm(closing))
        seed_blackboard({"grasp": grasp})
        register = node(session, "RegisterCloud", given, cloud="{cloud}")
        assert tick(register) == S
        grasper = node(session, "ExecuteGrasp", given, grasp="{grasp}", cloud="{cloud}")
        assert run_node(session, grasper) == S, read_blackboard("msg")
        session.world.step_for(0.5)
        assert in_base(session, bag)[2, 3] - pose[2, 3] > 0.2  # lifted by the knot
        check = node(session, "CheckHandState", given, held="{held}")
        assert run_node(session, check) == S and read_blackboard("held") is True, read_blackboard("msg")


def hand_view(session, given: dict) -> None:
    """The hand-eye camera over the basket, looking down into it."""
    basket = CONFIG.robot.basket_xy
    move_arm(session, given, tool_down((basket[0], basket[1], CONFIG.robot.base_size[2] + 0.75), 0.085))


def detect_in_basket(session, given: dict):
    cloud = session.robot.cameras["hand"].capture("base")
    seed_blackboard({"basket_cloud": cloud})
    detect = node(session, "DetectGrasps", given, cloud="{basket_cloud}", support="basket", grasps="{grasps}")
    return tick(detect)


#: A 0.7 m bin: the fixed cameras see the default 0.9 m bin's front only up to 0.715 m (their view's top
#: edge), so the paper's rule puts the drop point 0.115 m over its rim and the upper arm meets the bin.
LOW_BIN = config_loading.load(overrides=["disturbances.profile=ideal", "scene.bin_size=[0.6, 0.6, 0.7]"])


@pytest.mark.slow
def test_an_apple_goes_from_the_basket_into_the_bin_and_the_empty_basket_has_no_objects():
    with open_session(LOW_BIN, 0, object_set="fruits", robot_at="drop") as session:
        basket = CONFIG.robot.basket_xy
        deck = CONFIG.robot.base_size[2]
        apple_spec = spec_of("apple_1")
        apple = place(session, "apple_1", (basket[0], basket[1], deck + apple_spec.extents[2] / 2.0 + 0.01))
        log = AttemptLog()
        given = resources(session, log)  # the ground truth knows the objects there are when it is made
        assert session.in_basket() == ["apple_1"]
        hand_view(session, given)
        assert detect_in_basket(session, given) == S, read_blackboard("msg")
        move_arm(session, given, np.array(CONFIG.arm.home))

        top = in_base(session, apple)[:3, 3] + [0.0, 0.0, apple_spec.extents[2] / 2.0]
        seed_blackboard({"grasp": top_down_grasp(top, apple_spec.extents[1], bite=apple_spec.extents[2] / 2.0)})
        grasper = node(session, "ExecuteGrasp", given, grasp="{grasp}", source="basket", attempt="{attempt}")
        assert run_node(session, grasper) == S, read_blackboard("msg")
        assert run_node(session, node(session, "CheckHandState", given)) == S, read_blackboard("msg")
        # The bin by the paper's rule, in the fixed cameras' cloud (the robot stands at the drop point).
        assert tick(node(session, "RegisterCloud", given, cloud="{cloud}")) == S
        compute = node(session, "ComputeDropPoint", given, target="bin", cloud="{cloud}", pose="{drop}")
        assert tick(compute) == S and not read_blackboard("drop").default, read_blackboard("msg")
        dropper = node(session, "DropAt", given, pose="{drop}", cloud="{cloud}", container="bin", attempt="{attempt}")
        assert run_node(session, dropper) == S, read_blackboard("msg")
        session.world.step_for(1.5)
        assert "apple_1" in session.scene.in_bin(), in_base(session, apple)[:3, 3]
        assert read_blackboard("attempt") == "success"
        [attempt] = log.records
        assert (attempt.source, attempt.destination, attempt.target) == ("basket", "bin", "apple_1")


@pytest.mark.slow
def test_detect_grasps_finds_no_objects_in_an_empty_basket():
    with open_session(CONFIG, 0, object_set="fruits", robot_at="drop") as session:
        given = resources(session)
        hand_view(session, given)
        assert detect_in_basket(session, given) == F and read_blackboard("code") == DetectGraspsError.NO_OBJECTS
