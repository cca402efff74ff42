"""Arm motion: straight joint moves, RRT-Connect around obstacles, straight hand moves, timing within limits."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.skills.manipulation import kinematics
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.manipulation.motion import (
    MotionOutcome,
    SegmentChecker,
    plan_linear,
    plan_motion,
    time_parametrize,
)

CONFIG = Config()
ARM = CONFIG.arm
MOTION = CONFIG.motion
OPEN = CONFIG.gripper.max_width


def tool_down(scene: CollisionScene, xyz, reference=None) -> np.ndarray:
    """The collision-free IK solution nearest ``reference`` (home) with the flange at ``xyz``, tool down."""
    flange = np.eye(4)
    flange[:3, :3] = np.diag([1.0, -1.0, -1.0])
    flange[:3, 3] = xyz
    reference = np.array(ARM.home) if reference is None else reference
    mount = kinematics.base_to_arm(ARM)
    solutions = kinematics.inverse(np.linalg.inv(mount) @ flange, ARM, q_ref=reference)
    free = [q for q in solutions if not scene.in_collision(q, OPEN)]
    return min(free, key=lambda q: float(np.abs(q - reference).sum()))


def hand_position(q: np.ndarray) -> np.ndarray:
    return (kinematics.base_to_arm(ARM) @ kinematics.forward(q, ARM))[:3, 3]


@pytest.fixture
def scene() -> CollisionScene:
    return CollisionScene.from_config(CONFIG)


def left_right(scene: CollisionScene) -> tuple[np.ndarray, np.ndarray]:
    left = tool_down(scene, (1.25, 0.45, 0.45))
    return left, tool_down(scene, (1.25, -0.45, 0.45), reference=left)


def assert_motion_free(scene: CollisionScene, plan) -> None:
    """Every waypoint, every step between waypoints and every trajectory sample is collision-free."""
    checker = SegmentChecker(scene, OPEN, MOTION.check_resolution)
    assert checker.free(plan.path[0])
    assert checker.polyline_free(plan.path)
    samples = np.vstack([plan.path[:1], plan.trajectory.positions])
    assert checker.polyline_free(samples)
    assert np.allclose(plan.trajectory.positions[-1], plan.path[-1], atol=1e-6)


def test_a_free_straight_segment_is_taken_as_it_is(scene):
    left, right = left_right(scene)
    plan = plan_motion(scene, left, right, OPEN, MOTION, ARM, np.random.default_rng(0))
    assert plan.outcome is MotionOutcome.PLANNED and plan.planner == "straight"
    assert np.allclose(plan.path, [left, right])
    assert plan.planning_time > 0.0 and plan.duration > 0.0
    assert_motion_free(scene, plan)


def obstacle_between(scene: CollisionScene, left: np.ndarray, right: np.ndarray) -> None:
    middle = hand_position((left + right) / 2.0)
    scene.set_bin((middle - np.array([0.0, 0.0, 0.05]), (0.3, 0.3, 0.3)))


def test_rrt_connect_goes_around_a_box_on_the_straight_segment(scene):
    left, right = left_right(scene)
    obstacle_between(scene, left, right)
    checker = SegmentChecker(scene, OPEN, MOTION.check_resolution)
    assert checker.free(left) and checker.free(right) and not checker.segment_free(left, right)
    plan = plan_motion(scene, left, right, OPEN, MOTION, ARM, np.random.default_rng(1))
    assert plan.outcome is MotionOutcome.PLANNED and plan.planner == "rrt_connect", plan.reason
    assert len(plan.path) >= 3
    assert np.allclose(plan.path[0], left) and np.allclose(plan.path[-1], right)
    assert np.all(plan.path >= np.array(ARM.joint_min) - 1e-9) and np.all(plan.path <= np.array(ARM.joint_max) + 1e-9)
    assert_motion_free(scene, plan)


def test_the_same_seed_gives_the_same_path_and_trajectory(scene):
    left, right = left_right(scene)
    obstacle_between(scene, left, right)
    first = plan_motion(scene, left, right, OPEN, MOTION, ARM, np.random.default_rng(7))
    again = plan_motion(scene, left, right, OPEN, MOTION, ARM, np.random.default_rng(7))
    assert first.planner == again.planner == "rrt_connect"
    assert np.array_equal(first.path, again.path)
    assert np.array_equal(first.trajectory.times, again.trajectory.times)
    assert np.array_equal(first.trajectory.positions, again.trajectory.positions)


def test_a_goal_or_start_in_collision_is_an_outcome(scene):
    left, right = left_right(scene)
    scene.set_bin((hand_position(right), (0.2, 0.2, 0.2)))
    plan = plan_motion(scene, left, right, OPEN, MOTION, ARM, np.random.default_rng(0))
    assert plan.outcome is MotionOutcome.GOAL_IN_COLLISION and plan.trajectory is None
    assert "bin" in plan.reason and plan.path.shape == (1, 6)
    back = plan_motion(scene, right, left, OPEN, MOTION, ARM, np.random.default_rng(0))
    assert back.outcome is MotionOutcome.START_IN_COLLISION


def test_no_path_when_the_limits_leave_no_way_around(scene):
    left, right = left_right(scene)
    obstacle_between(scene, left, right)
    # Only the shoulder pan may move (the other joints pinned within a milliradian): the box blocks the way.
    goal = left.copy()
    goal[0] = right[0]
    low, high = left - 1e-3, left + 1e-3
    low[0], high[0] = ARM.joint_min[0], ARM.joint_max[0]
    pinned = dataclasses.replace(ARM, joint_min=tuple(low), joint_max=tuple(high))
    quick = dataclasses.replace(MOTION, planning_time_limit=0.3)
    checker = SegmentChecker(scene, OPEN, MOTION.check_resolution)
    assert checker.free(left) and checker.free(goal) and not checker.segment_free(left, goal)
    plan = plan_motion(scene, left, goal, OPEN, quick, pinned, np.random.default_rng(0))
    assert plan.outcome is MotionOutcome.NO_PATH and plan.planner == "rrt_connect" and plan.trajectory is None


def test_goals_outside_the_limits_are_refused(scene):
    goal = np.array(ARM.home)
    goal[2] = 4.0
    with pytest.raises(ValueError, match="outside the joint limits"):
        plan_motion(scene, np.array(ARM.home), goal, OPEN, MOTION, ARM, np.random.default_rng(0))


def test_timing_keeps_within_the_speed_and_acceleration_limits():
    path = np.array([ARM.home, [0.0, -1.2, 1.5, -1.9, -1.57, 0.4], [0.8, -1.0, 1.2, -1.5, -1.2, 0.0]])
    trajectory = time_parametrize(path, MOTION, ARM)
    times = np.concatenate([[0.0], trajectory.times])
    positions = np.vstack([path[:1], trajectory.positions])
    assert np.allclose(np.diff(times)[:-1], MOTION.sample_period)
    velocity = np.diff(positions, axis=0) / np.diff(times)[:, None]
    acceleration = np.diff(velocity, axis=0) / np.diff(times)[1:, None]
    speed_limit = MOTION.velocity_scale * np.array(ARM.max_velocity)
    assert np.all(np.abs(velocity) <= speed_limit * 1.01)
    assert np.all(np.abs(acceleration[:-1]) <= np.array(MOTION.max_acceleration) * 1.1)
    # Time-optimal: some joint runs at its speed limit for a while, and the path's corners are passed.
    assert np.max(np.abs(velocity) / speed_limit) > 0.95
    assert np.allclose(positions[-1], path[-1], atol=1e-6)
    assert np.min(np.linalg.norm(positions - path[1], axis=1)) < 0.05


def test_a_path_that_does_not_move_gives_one_sample():
    trajectory = time_parametrize(np.array([ARM.home, ARM.home]), MOTION, ARM)
    assert len(trajectory.times) == 1 and np.allclose(trajectory.positions[0], ARM.home)
    # A goal reached to rounding error (seen in a run: 4e-10 rad, which TOPP-RA cannot time) does not move either.
    nearly = np.asarray(ARM.home, dtype=float) + np.array([0.0, 3.5e-11, -1.9e-11, 4.1e-10, 4.8e-11, 2.4e-12])
    trajectory = time_parametrize(np.array([nearly, ARM.home]), MOTION, ARM)
    assert len(trajectory.times) == 1 and np.allclose(trajectory.positions[0], ARM.home)


def test_a_straight_hand_move_keeps_the_hand_on_the_line_and_on_its_branch(scene):
    start = tool_down(scene, (1.25, 0.2, 0.45))
    flange = kinematics.base_to_arm(ARM) @ kinematics.forward(start, ARM)
    down = flange.copy()
    down[2, 3] -= 0.10
    plan = plan_linear(scene, start, [down], OPEN, MOTION, ARM)
    assert plan.outcome is MotionOutcome.PLANNED and plan.planner == "linear", plan.reason
    hands = np.array([hand_position(q) for q in plan.path])
    assert np.allclose(hands[:, :2], flange[:2, 3], atol=1e-6)  # straight down
    assert np.all(np.diff(hands[:, 2]) < 0) and hands[-1, 2] == pytest.approx(flange[2, 3] - 0.10, abs=1e-6)
    assert np.max(np.abs(np.diff(plan.path, axis=0))) < MOTION.max_joint_jump
    timed_hands = np.array([hand_position(q) for q in plan.trajectory.positions])
    assert np.allclose(timed_hands[:, :2], flange[:2, 3], atol=2e-3)
    assert_motion_free(scene, plan)


def test_a_straight_hand_move_into_the_floor_or_out_of_reach_fails_with_its_outcome(scene):
    start = tool_down(scene, (1.25, 0.2, 0.45))
    flange = kinematics.base_to_arm(ARM) @ kinematics.forward(start, ARM)
    into_floor = flange.copy()
    into_floor[2, 3] = 0.05
    plan = plan_linear(scene, start, [into_floor], OPEN, MOTION, ARM)
    assert plan.outcome in (MotionOutcome.NO_PATH, MotionOutcome.GOAL_IN_COLLISION) and "floor" in plan.reason
    far = flange.copy()
    far[0, 3] = 3.0
    assert plan_linear(scene, start, [far], OPEN, MOTION, ARM).outcome is MotionOutcome.NO_IK


class CornerCuttingCollides(SegmentChecker):
    """A checker for which only the polyline itself is free: anything cutting the corner collides."""

    def __init__(self, corner_path: np.ndarray) -> None:
        self.path = corner_path
        self.checks = 0

    def segment_free(self, a, b) -> bool:
        self.checks += 1
        return all(on_polyline(self.path, p) for p in (a, b, (a + b) / 2.0))


def on_polyline(path: np.ndarray, point: np.ndarray) -> bool:
    for a, b in zip(path[:-1], path[1:], strict=True):
        t = np.clip(np.dot(point - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        if np.linalg.norm(a + t * (b - a) - point) < 1e-9:
            return True
    return False


def test_timing_falls_back_to_stopping_at_corners_when_the_spline_would_cut_one():
    corner = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.4])
    path = np.array([corner - [1.0, 0, 0, 0, 0, 0], corner, corner + [0, 0.8, 0, 0, 0, 0]])
    smooth = time_parametrize(path, MOTION, ARM)
    assert not all(on_polyline(path, p) for p in smooth.positions)  # the spline rounds the corner
    checker = CornerCuttingCollides(path)
    exact = time_parametrize(path, MOTION, ARM, checker)
    assert checker.checks > 0
    assert all(on_polyline(path, p) for p in exact.positions)
    assert np.min(np.linalg.norm(exact.positions - corner, axis=1)) < 1e-9  # it stops at the corner
    assert exact.times[-1] > smooth.times[-1]
