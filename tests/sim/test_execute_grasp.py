"""In the default world: ExecuteGrasp lifts a can from the floor in front of the robot, DropAt puts it in the basket.

The behaviours run as a tree's leaves do (ticked once per control period, the world stepped between
ticks) against the simulated robot's ports; success is read from the world's ground truth.
"""

from __future__ import annotations

import numpy as np
import pytest

from autotrans import config_loading
from autotrans.interfaces import Grasp
from autotrans.randomness import RandomStreams
from autotrans.sim.objects import OBJECT_SETS, load_object
from autotrans.sim.session import open_session
from autotrans.testing import R, S, make_node, read_blackboard, seed_blackboard, tick

CAN_XY = (1.3, 0.05)  # robot base frame: in front of the robot, within the fixed cameras' view


def run_node(session, node, budget: float) -> object:
    """Tick ``node`` once per control period, stepping the world between ticks, until it finishes."""
    end = session.world.clock.now() + budget
    status = tick(node)
    while status == R and session.world.clock.now() < end:
        session.world.step()
        status = tick(node)
    return status


def top_down_grasp(can_base: np.ndarray, height: float, diameter: float, hand_depth: float, bite: float) -> Grasp:
    """A grasp straight down on the can's top, the fingers ``bite`` metres down its side, closing across."""
    rotation = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # approach down, closing along y
    top = can_base[:3, 3] + np.array([0.0, 0.0, height / 2.0])
    return Grasp(top + np.array([0.0, 0.0, hand_depth - bite]), rotation, width=diameter)


@pytest.mark.slow
def test_a_can_on_the_floor_is_grasped_lifted_and_dropped_into_the_basket():
    # The ideal profile: no wind to slide an empty 15 g can away before the fingers arrive.
    config = config_loading.load(overrides=["disturbances.profile=ideal"])
    [spec] = [s for s in OBJECT_SETS["garbage"] if s.name == "can_1"]
    with open_session(config, 0, world="dock", object_set="garbage", robot_at="start") as session:
        world, robot = session.world, session.robot
        base = robot.base_matrix()
        placed = np.eye(4)
        placed[:3, 3] = [*CAN_XY, spec.extents[2] / 2.0 + 0.002]
        can = load_object(world.client, spec, base @ placed)
        world.step_for(1.0)
        can_base = np.linalg.inv(base) @ world.body_pose(can)
        start_z = world.body_pose(can)[2, 3]

        resources = {"clock": world.clock, "config": config, "robot": robot, "random": RandomStreams(0)}
        ports = {"error_code": "{code}", "error_msg": "{msg}", "stages": "{stages}"}
        # The fixed cameras' registered cloud: the motions avoid it, the can's own points included.
        register = make_node("RegisterCloud", ports={"cloud": "{cloud}"}, resources=resources)
        assert tick(register) == S
        grasp = top_down_grasp(can_base, spec.extents[2], spec.extents[0], config.gripper.hand_depth, bite=0.05)
        seed_blackboard({"grasp": grasp})
        grasper = make_node(
            "ExecuteGrasp", ports={"grasp": "{grasp}", "cloud": "{cloud}", **ports}, resources=resources
        )
        assert run_node(session, grasper, budget=60.0) == S, read_blackboard("msg")
        stages = read_blackboard("stages")
        assert [s["name"] for s in stages] == ["open", "pregrasp", "look", "approach", "close", "lift"]
        world.step_for(0.5)
        assert world.body_pose(can)[2, 3] - start_z > 0.2  # lifted by the fingers' friction alone
        assert 0.01 < robot.gripper.width() < config.gripper.max_width  # stopped on the can, partly open

        basket = config.robot.basket_xy
        drop = f"{basket[0]};{basket[1]};{config.robot.base_size[2] + 0.42}"
        dropper = make_node("DropAt", ports={"pose": drop, **ports}, resources=resources)
        assert run_node(session, dropper, budget=60.0) == S, read_blackboard("msg")
        world.step_for(1.0)
        position = (np.linalg.inv(robot.base_matrix()) @ world.body_pose(can))[:3, 3]
        inside = np.array(config.robot.basket_size) / 2.0
        assert abs(position[0] - basket[0]) < inside[0] and abs(position[1] - basket[1]) < inside[1]
        assert config.robot.base_size[2] < position[2] < config.robot.base_size[2] + config.robot.basket_size[2]
        assert np.allclose(robot.arm.joint_state().positions, config.arm.home, atol=config.motion.reached_tolerance)
