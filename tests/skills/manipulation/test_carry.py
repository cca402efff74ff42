"""The carry over the container: a hand path around the base joint's axis that keeps the tool pointing down."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.manipulation.drop_point import carry_waypoints, tool_down_flange, tool_tilt
from autotrans.skills.manipulation.kinematics import base_to_arm, forward
from autotrans.skills.manipulation.motion import plan_linear

CONFIG = Config()
CARRY = CONFIG.drop_carry
MOUNT = base_to_arm(CONFIG.arm)
AXIS = MOUNT[:2, 3]


def tilted(flange: np.ndarray, degrees: float) -> np.ndarray:
    """``flange`` turned by ``degrees`` about its own x axis (the tool axis tilts that far from down)."""
    angle = math.radians(degrees)
    turn = np.array(
        [[1.0, 0.0, 0.0], [0.0, math.cos(angle), -math.sin(angle)], [0.0, math.sin(angle), math.cos(angle)]]
    )
    out = flange.copy()
    out[:3, :3] = flange[:3, :3] @ turn
    return out


def test_tool_tilt_measures_the_tool_axis_from_straight_down():
    down = tool_down_flange(np.array([1.0, 0.0, 1.0]), 0.3, CONFIG.gripper.palm_offset)
    assert tool_tilt(down) == pytest.approx(0.0, abs=1e-9)
    assert math.degrees(tool_tilt(tilted(down, 25.0))) == pytest.approx(25.0)
    assert math.degrees(tool_tilt(tilted(down, 90.0))) == pytest.approx(90.0)


def test_the_carry_swings_round_the_axis_the_way_the_base_joint_turns_and_ends_at_the_goal():
    start = tilted(tool_down_flange(np.array([1.45, 0.05, 0.75]), 0.2, 0.0), 20.0)
    goal = tool_down_flange(np.array([-0.25, -0.1, 1.40]), 2.0, 0.0)
    for turn, side in ((-2.9, -1.0), (2.9 - 2.0 * math.pi, -1.0), (2.9, 1.0)):
        waypoints = carry_waypoints(start, goal, AXIS, turn, CARRY)
        np.testing.assert_allclose(waypoints[-1], goal)
        positions = np.array([w[:3, 3] for w in waypoints])
        # Halfway the hand is on the side the base joint turns toward (from the front, -y for a negative turn).
        assert side * positions[len(positions) // 2, 1] > 0.5
        angles = np.unwrap(np.arctan2(positions[:, 1] - AXIS[1], positions[:, 0] - AXIS[0]))
        assert np.all(np.abs(np.diff(angles)) <= math.radians(CARRY.arc_step_deg) + 1e-9)
    waypoints = carry_waypoints(start, goal, AXIS, -2.9, CARRY)
    radius = np.linalg.norm(goal[:2, 3] - AXIS)
    turned = np.unwrap(
        [
            math.atan2(w[1, 3] - AXIS[1], w[0, 3] - AXIS[0]) - math.atan2(start[1, 3] - AXIS[1], start[0, 3] - AXIS[0])
            for w in waypoints
        ]
    )
    # Once past the ramp, the hand is level at the goal's height and distance from the axis, tool straight down.
    swing = turned[-1]
    for waypoint, angle in zip(waypoints, turned, strict=True):
        if abs(angle) >= CARRY.ramp_fraction * abs(swing) - 1e-9:
            assert waypoint[2, 3] == pytest.approx(goal[2, 3])
            assert np.linalg.norm(waypoint[:2, 3] - AXIS) == pytest.approx(radius)
            assert tool_tilt(waypoint) == pytest.approx(0.0, abs=1e-6)
        # Never tilted more than at the start on the way.
        assert tool_tilt(waypoint) <= tool_tilt(start) + 1e-9


def test_the_arm_follows_the_carry_from_the_pile_to_over_the_basket_with_the_tool_down():
    arm = CONFIG.arm
    # A tool-down hand over the pile in front of the robot, on the home configuration's branches.
    home = np.array(arm.home)
    here = home.copy()
    here[0] = 0.0
    start = MOUNT @ forward(here, arm)
    goal = tool_down_flange(np.array([-0.2, 0.1, 1.30]), 1.0, CONFIG.gripper.palm_offset)
    waypoints = carry_waypoints(start, goal, AXIS, math.pi, CARRY)
    plan = plan_linear(
        CollisionScene.from_config(CONFIG),
        here,
        waypoints,
        CONFIG.gripper.max_width,
        CONFIG.motion,
        arm,
        CONFIG.feasibility.wrist_singularity_q6,
    )
    assert plan.planned, plan.reason
    tilts = [tool_tilt(MOUNT @ forward(q, arm)) for q in plan.path]
    assert max(tilts) < math.radians(1.0)
    np.testing.assert_allclose((MOUNT @ forward(plan.path[-1], arm))[:3, 3], goal[:3, 3], atol=1e-6)


def test_the_carry_keeps_a_side_grasps_level_closing_axis_level_so_a_hanging_object_swings_under_the_fingers():
    # A side grasp: the tool axis forward and level, the closing axis level across it (a bag held by its knot).
    start = tool_down_flange(np.array([1.5, 0.0, 1.5]), 0.3, 0.0)
    start[:3, :3] = start[:3, :3] @ np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # about closing
    assert abs(start[2, 1]) < 1e-9 and abs(start[2, 2]) < 1e-9
    goal = tool_down_flange(np.array([-0.25, 0.05, 1.45]), 2.2, 0.0)
    for turn in (-2.9, 2.9):
        waypoints = carry_waypoints(start, goal, AXIS, turn, CARRY)
        np.testing.assert_allclose(waypoints[-1], goal)
        tilts = [tool_tilt(w) for w in waypoints]
        assert all(later <= earlier + 1e-9 for earlier, later in zip(tilts, tilts[1:], strict=False))
        # The closing axis never points up or down on the way (it stood on end, and the bag fell out).
        assert max(abs(w[2, 1]) for w in waypoints) < 1e-6
        for w in waypoints:
            np.testing.assert_allclose(w[:3, :3].T @ w[:3, :3], np.eye(3), atol=1e-9)
