"""The simulated ground truth: what touches each finger of a gripper holding a can, and where objects lie."""

from __future__ import annotations

import dataclasses

import numpy as np
import pybullet as p
import pytest
from dh_reference import FRONT_SEED, grasp_flange, run_until, solve_near

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.interfaces import GroundTruth, JointTrajectory
from autotrans.sim.frames import matrix_to_pose
from autotrans.sim.ground_truth import SimGroundTruth
from autotrans.sim.session import open_session
from autotrans.skills.manipulation.attempts import take_snapshot

DOWN = np.array([0.0, 0.0, -1.0])
ACROSS = np.array([0.0, 1.0, 0.0])


def calm() -> Config:
    config = Config()
    return dataclasses.replace(config, disturbances=dataclasses.replace(config.disturbances, profile="ideal"))


def place(session, name: str, pose_in_base: np.ndarray) -> None:
    """Put a scene object at a pose given in the robot's base frame, at rest."""
    body = session.scene.objects[name]
    position, orientation = matrix_to_pose(session.robot.base_matrix() @ pose_in_base)
    client = session.world.client
    p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=client)
    p.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=client)


def move_arm(session, q, seconds: float = 2.0) -> None:
    arm = session.robot.arm
    arm.follow(JointTrajectory([seconds], [q]))
    run_until(session.world, arm.is_done, seconds + 3.0)
    assert arm.is_done()


def pick_at(session, config: Config, hand_base: np.ndarray, force: float, lift: float = 0.3) -> None:
    """Pre-grasp above the hand base point (base frame), descend, close with ``force``, lift straight up."""
    q_above = solve_near(config, grasp_flange(config, hand_base + [0.0, 0.0, 0.15], DOWN, ACROSS), FRONT_SEED)
    q_grasp = solve_near(config, grasp_flange(config, hand_base, DOWN, ACROSS), q_above)
    q_lift = solve_near(config, grasp_flange(config, hand_base + [0.0, 0.0, lift], DOWN, ACROSS), q_grasp)
    ready = np.array(config.arm.home)
    ready[0] = 0.0  # turn the stowed arm to the front first, clear of the basket
    move_arm(session, ready)
    move_arm(session, q_above)
    move_arm(session, q_grasp, 1.5)
    session.robot.gripper.close(force)
    run_until(session.world, session.robot.gripper.is_done, 3.0)
    move_arm(session, q_lift)
    session.world.step_for(0.5)


@pytest.mark.slow
def test_a_can_held_by_the_closed_gripper_touches_both_fingers():
    config = calm()
    with open_session(config, 0, object_set="garbage") as session:
        truth = SimGroundTruth(session)
        assert isinstance(truth, GroundTruth)
        assert truth.object_names() == tuple(sorted(session.scene.objects))
        upright = np.eye(4)
        upright[:3, 3] = [1.15, 0.0, 0.062]
        place(session, "can_1", upright)
        session.world.step_for(0.3)
        assert truth.touching_finger("left") == truth.touching_finger("right") == ()
        assert "can_1" in truth.on_floor()
        pick_at(session, config, np.array([1.15, 0.0, 0.13]), force=60.0)
        assert truth.touching_finger("left") == ("can_1",)
        assert truth.touching_finger("right") == ("can_1",)
        assert "can_1" not in truth.on_floor() and "can_1" not in truth.in_basket()
        snapshot = take_snapshot(truth)
        assert snapshot.held == {"can_1"}
        assert snapshot.poses["can_1"][2, 3] > 0.062 + 0.25
        # Opened over the basket's place it lies in the basket: lay it there directly.
        basket = np.linalg.inv(session.robot.base_matrix()) @ session.basket_pose()
        basket[2, 3] += 0.07
        session.robot.gripper.open()
        run_until(session.world, session.robot.gripper.is_done, 2.0)
        place(session, "can_1", basket)
        session.world.step_for(0.5)
        assert truth.in_basket() == ("can_1",)
        assert truth.touching_finger("left") == ()
        with pytest.raises(InputError, match="finger 'middle'"):
            truth.touching_finger("middle")


def test_the_ground_truth_is_a_run_resource_only_for_trees_that_declare_it():
    from autotrans.behaviours.resources import RunResources
    from autotrans.config import Config as FullConfig
    from autotrans.engine.catalog import resolve
    from autotrans.engine.loader import load
    from autotrans.experiments.trial import _ground_truth

    with open_session(calm(), 0, object_set="fruits") as session:
        truth = SimGroundTruth(session)
        resources = RunResources.from_mapping({"ground_truth": truth})
        assert "ground_truth" in resources.provided() and resources.need_ground_truth() is truth
        with pytest.raises(RuntimeError, match="declare 'ground_truth'"):
            RunResources().need_ground_truth()
        path, tree_id = resolve("timing_demo", config=FullConfig().engine)
        assert _ground_truth(session, load(path, tree_id, config=FullConfig().engine)) is None
