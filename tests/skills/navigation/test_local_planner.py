"""Trajectory rollout: following paths to the goal on a small kinematic unicycle, stopping short of obstacles."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from autotrans.config import BaseConfig, LocalPlannerConfig
from autotrans.interfaces import Pose2D, wrap_angle
from autotrans.skills.navigation.grid import INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, Costmap, GridGeometry
from autotrans.skills.navigation.local_planner import TrajectoryRollout, footprint_cover

PERIOD = 1.0 / 40.0
LENGTH, WIDTH = 1.52, 1.38  # the Warthog
FOOTPRINT = np.array(
    [[LENGTH / 2, WIDTH / 2], [-LENGTH / 2, WIDTH / 2], [-LENGTH / 2, -WIDTH / 2], [LENGTH / 2, -WIDTH / 2]]
)
RESOLUTION = 0.05


def empty_costmap(size: float = 10.0, centre: tuple[float, float] = (0.0, 0.0)) -> Costmap:
    cells = int(round(size / RESOLUTION))
    geometry = GridGeometry(cells, cells, RESOLUTION, Pose2D(centre[0] - size / 2, centre[1] - size / 2, 0.0))
    return Costmap(geometry, np.zeros(geometry.shape, dtype=np.uint8))


def with_wall(costmap: Costmap, x_from: float, x_to: float, inflation: float = 0.5) -> Costmap:
    """A lethal band x_from <= x <= x_to across the whole window, inflated by ``inflation`` as the local costmap."""
    centres = costmap.geometry.cell_to_world(*np.indices(costmap.geometry.shape).reshape(2, -1))
    x = centres[:, 0].reshape(costmap.geometry.shape)
    costs = costmap.costs.copy()
    costs[(x >= x_from - inflation) & (x <= x_to + inflation)] = INSCRIBED_INFLATED_OBSTACLE
    costs[(x >= x_from) & (x <= x_to)] = LETHAL_OBSTACLE
    return Costmap(costmap.geometry, costs)


def footprint_touches(pose: Pose2D, costmap: Costmap, threshold: int) -> bool:
    """Independent exact check: a blocked cell whose centre lies inside the rotated rectangle."""
    rows, cols = np.nonzero(costmap.costs >= threshold)
    centres = costmap.geometry.cell_to_world(rows, cols)
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    dx, dy = centres[:, 0] - pose.x, centres[:, 1] - pose.y
    bx, by = c * dx + s * dy, -s * dx + c * dy
    return bool(((np.abs(bx) <= LENGTH / 2) & (np.abs(by) <= WIDTH / 2)).any())


class Unicycle:
    """A differential base that follows commands within the acceleration limits, integrated exactly."""

    def __init__(self, pose: Pose2D, base: BaseConfig) -> None:
        self.pose = pose
        self.velocity = (0.0, 0.0)
        self.base = base

    def step(self, linear: float, angular: float) -> None:
        v0, w0 = self.velocity
        dv = self.base.linear_acceleration * PERIOD
        dw = self.base.angular_acceleration * PERIOD
        v = float(np.clip(linear, v0 - dv, v0 + dv))
        w = float(np.clip(angular, w0 - dw, w0 + dw))
        p = self.pose
        if abs(w) < 1e-9:
            x, y = p.x + v * PERIOD * math.cos(p.yaw), p.y + v * PERIOD * math.sin(p.yaw)
        else:
            x = p.x + v / w * (math.sin(p.yaw + w * PERIOD) - math.sin(p.yaw))
            y = p.y - v / w * (math.cos(p.yaw + w * PERIOD) - math.cos(p.yaw))
        self.pose = Pose2D(x, y, wrap_angle(p.yaw + w * PERIOD))
        self.velocity = (v, w)


def drive(planner, robot, path, costmap_for, goal: Pose2D, seconds: float, on_command=None):
    """Run the planner on the unicycle until the goal is reached or time runs out; the commands it gave."""
    commands = []
    for _ in range(int(seconds / PERIOD)):
        if planner.goal_reached(robot.pose, robot.velocity, goal):
            break
        command = planner.compute_velocity(robot.pose, robot.velocity, path, costmap_for(robot.pose), goal.yaw)
        commands.append(command)
        if on_command is not None:
            on_command(robot.pose, command)
        robot.step(command.linear, command.angular) if command.valid else robot.step(0.0, 0.0)
    return commands


def planner(**overrides) -> TrajectoryRollout:
    return TrajectoryRollout(replace(LocalPlannerConfig(), **overrides), FOOTPRINT, PERIOD)


def test_follows_a_straight_path_to_the_goal_within_tolerance():
    config = LocalPlannerConfig()
    rollout = planner()
    robot = Unicycle(Pose2D(0.0, 0.0, 0.0), BaseConfig())
    goal = Pose2D(4.0, 0.0, 0.0)
    path = np.column_stack([np.linspace(0.0, 4.0, 9), np.zeros(9)])
    top_speed = 0.0

    def watch(pose, command):
        nonlocal top_speed
        top_speed = max(top_speed, command.linear)
        assert abs(pose.y) < 0.1  # keeps to the path

    drive(
        planner=rollout,
        robot=robot,
        path=path,
        costmap_for=lambda p: empty_costmap(centre=(p.x, p.y)),
        goal=goal,
        seconds=30.0,
        on_command=watch,
    )
    assert rollout.goal_reached(robot.pose, robot.velocity, goal)
    assert robot.pose.distance_to(goal) <= config.xy_goal_tolerance
    assert abs(wrap_angle(robot.pose.yaw - goal.yaw)) <= config.yaw_goal_tolerance
    assert top_speed == pytest.approx(config.max_vel_x)  # the paper's 0.5 m/s, not the base's limit


def test_follows_a_curved_path_and_turns_to_the_goal_heading():
    config = LocalPlannerConfig()
    rollout = planner()
    robot = Unicycle(Pose2D(0.0, 0.0, 0.0), BaseConfig())
    radius = 3.0
    angles = np.linspace(0.0, math.pi / 2, 12)  # a quarter circle, points about 0.43 m apart
    path = np.column_stack([radius * np.sin(angles), radius * (1.0 - np.cos(angles))])
    goal = Pose2D(radius, radius, 0.0)  # turned away from the arriving direction (pi / 2)
    deviations = []

    def watch(pose, command):
        deviations.append(abs(math.hypot(pose.x, pose.y - radius) - radius))

    window = empty_costmap(12.0, (1.5, 1.5))  # one local window over the whole quarter circle
    drive(rollout, robot, path, lambda p: window, goal, 40.0, watch)
    assert rollout.goal_reached(robot.pose, robot.velocity, goal)
    assert robot.pose.distance_to(goal) <= config.xy_goal_tolerance
    assert abs(wrap_angle(robot.pose.yaw - goal.yaw)) <= config.yaw_goal_tolerance
    assert max(deviations) < 0.25


def test_stops_short_of_an_obstacle_across_the_path_without_ever_touching_it():
    # An object seen only by the cameras, across the path: a lethal band at x in [3, 3.2] in the local costmap.
    config = LocalPlannerConfig()
    rollout = planner()
    robot = Unicycle(Pose2D(0.0, 0.0, 0.0), BaseConfig())
    goal = Pose2D(6.0, 0.0, 0.0)
    path = np.column_stack([np.linspace(0.0, 6.0, 13), np.zeros(13)])
    poses = []

    def watch(pose, command):
        poses.append(pose)

    local = with_wall(empty_costmap(12.0, (2.0, 0.0)), 3.0, 3.2)  # the robot stays within its window's middle
    commands = drive(rollout, robot, path, lambda p: local, goal, 20.0, watch)
    poses.append(robot.pose)
    lethal = with_wall(empty_costmap(10.0, (3.0, 0.0)), 3.0, 3.2, inflation=0.0)
    assert not any(footprint_touches(p, lethal, LETHAL_OBSTACLE) for p in poses)
    assert max(p.x for p in poses) + LENGTH / 2 < 3.0
    # Nothing valid ahead: it backs up (base_local_planner's escape, a valid command); move_base's oscillation
    # timeout, not the controller, then ends the attempt.
    assert any(c.reason == "no valid trajectory: backing up" and c.valid for c in commands)
    assert robot.pose.distance_to(goal) > config.xy_goal_tolerance


def test_velocity_samples_lie_in_the_sim_time_window_and_trajectories_ramp_at_the_acceleration_limits():
    base, config = BaseConfig(), LocalPlannerConfig()
    rollout = planner()
    for velocity in [(0.0, 0.0), (0.3, 0.2), (0.5, -0.5), (0.1, 0.9)]:
        samples = rollout._sample(Pose2D(0.0, 0.0, 0.0), velocity, 4.0)
        assert len(samples.linear) > 0
        assert np.all(np.abs(samples.linear - velocity[0]) <= base.linear_acceleration * config.sim_time + 1e-12)
        assert np.all(np.abs(samples.angular - velocity[1]) <= base.angular_acceleration * config.sim_time + 1e-12)
        assert np.all(samples.linear <= config.max_vel_x + 1e-12)
        # Trajectory Rollout's window spans the whole speed range here: a turn can be stopped in one sample.
        assert samples.angular[~samples.in_place].min() < 0.0 < samples.angular[~samples.in_place].max()
        # Each trajectory starts at the current velocity and changes it by at most the limits per step.
        steps = samples.x.shape[1]
        dt = config.sim_time / steps
        x = np.column_stack([np.zeros(len(samples.x)), samples.x])
        y = np.column_stack([np.zeros(len(samples.y)), samples.y])
        yaw = np.column_stack([np.zeros(len(samples.yaw)), samples.yaw])
        speeds = np.hypot(np.diff(x, axis=1), np.diff(y, axis=1)) / dt
        rates = np.diff(yaw, axis=1) / dt
        speeds = np.column_stack([np.full(len(speeds), abs(velocity[0])), speeds])
        rates = np.column_stack([np.full(len(rates), velocity[1]), rates])
        assert np.all(np.abs(np.diff(speeds, axis=1)) <= base.linear_acceleration * dt + 1e-6)
        assert np.all(np.abs(np.diff(rates, axis=1)) <= base.angular_acceleration * dt + 1e-6)
        # ... and reaches the sampled velocity once the ramp allows.
        assert np.allclose(rates[:, -1], samples.angular, atol=1e-9)


def test_of_equally_good_trajectories_the_gentlest_turn_wins():
    rollout = planner()
    # Heading along a straight path while turning hard right: the planner stops the turn instead of keeping it.
    path = np.column_stack([np.linspace(0.0, 6.0, 13), np.zeros(13)])
    command = rollout.compute_velocity(Pose2D(0.0, 0.0, 0.0), (0.25, -0.8), path, empty_costmap())
    assert command.valid and command.linear > 0.0 and abs(command.angular) < 0.3, command


def test_a_lethal_cell_under_a_corner_rejects_the_pose_but_one_beyond_the_footprint_does_not():
    rollout = planner()
    base = empty_costmap()
    corner = np.array([[LENGTH / 2 - 0.03, WIDTH / 2 - 0.03]])  # just inside the front-left corner
    rows, cols = base.geometry.world_to_cell(corner)
    costs = base.costs.copy()
    costs[rows, cols] = LETHAL_OBSTACLE
    touched = Costmap(base.geometry, costs)
    assert touched.cost_at(np.zeros((1, 2)))[0] == 0  # the centre cell is free
    assert rollout.collides(np.array([0.0]), np.array([0.0]), np.array([0.0]), touched)[0]
    # Turned by 45 degrees the corner swings away from the cell: clear.
    assert not rollout.collides(np.array([0.0]), np.array([0.0]), np.array([math.pi / 4]), touched)[0]
    # A cell 0.25 m beyond the corner leaves the footprint clear.
    far = np.array([[LENGTH / 2 + 0.25, WIDTH / 2 + 0.25]])
    rows, cols = base.geometry.world_to_cell(far)
    costs = base.costs.copy()
    costs[rows, cols] = LETHAL_OBSTACLE
    assert not rollout.collides(np.array([0.0]), np.array([0.0]), np.array([0.0]), Costmap(base.geometry, costs))[0]


def test_the_cover_contains_the_whole_footprint():
    cover = footprint_cover(FOOTPRINT, 0.2)
    assert cover.radii[0] == pytest.approx(WIDTH / 2)  # costmap_2d's inscribed radius
    assert cover.circumscribed_radius == pytest.approx(math.hypot(LENGTH / 2, WIDTH / 2))
    grid = np.stack(np.meshgrid(np.linspace(-LENGTH / 2, LENGTH / 2, 60), np.linspace(-WIDTH / 2, WIDTH / 2, 60)), -1)
    points = grid.reshape(-1, 2)
    distance = np.linalg.norm(points[:, None, :] - cover.centres[None, :, :], axis=2)
    assert (distance <= cover.radii[None, :] + 1e-9).any(axis=1).all()
    # ... and not much more: every circle stays within 0.1 m of the rectangle.
    assert np.all(np.abs(cover.centres[:, 0]) + cover.radii <= LENGTH / 2 + 0.1)
    with pytest.raises(ValueError, match="convex"):
        footprint_cover(np.array([[1.0, 1.0], [-1.0, 1.0], [0.0, 0.2], [-1.0, -1.0], [1.0, -1.0]]), 0.2)
    with pytest.raises(ValueError, match="origin"):
        footprint_cover(FOOTPRINT + 2.0, 0.2)


def test_nothing_valid_backs_up_and_forbids_forward_motion_until_it_has_backed_off():
    config = LocalPlannerConfig()
    rollout = planner()
    path = np.column_stack([np.linspace(0.0, 6.0, 13), np.zeros(13)])
    # The wall starts 0.05 m ahead of the front bumper: every forward trajectory and every turn touches it.
    blocked = with_wall(empty_costmap(), LENGTH / 2 + 0.05, 3.0)
    command = rollout.compute_velocity(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0), path, blocked)
    assert command.valid and command.linear == config.escape_vel and command.angular == 0.0  # ROS: cost 1
    # Still escaping a little farther back, though the way ahead is now clear: no forward motion yet.
    free = empty_costmap()
    command = rollout.compute_velocity(Pose2D(-0.05, 0.0, 0.0), (config.escape_vel, 0.0), path, free)
    assert command.linear <= 0.0
    # Backed off escape_reset_dist: forward motion again.
    command = rollout.compute_velocity(Pose2D(-0.11, 0.0, 0.0), (0.0, 0.0), path, free)
    assert command.valid and command.linear > 0.0
    # Boxed in (walls ahead and behind): nothing at all, zero command.
    boxed = with_wall(with_wall(empty_costmap(), LENGTH / 2 + 0.05, 3.0), -3.0, -LENGTH / 2 - 0.05)
    command = rollout.compute_velocity(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0), path, boxed)
    assert not command.valid and (command.linear, command.angular) == (0.0, 0.0)


def test_turning_in_place_back_the_other_way_is_forbidden_until_the_robot_has_moved():
    rollout = planner()
    # A plan behind the robot makes it turn in place (every in-place turn scores the same, heading scoring off).
    costmap = empty_costmap()
    behind = np.array([[0.0, 0.0], [0.0, 0.5], [-2.0, 0.5], [-4.0, 0.5]])
    turn = rollout.compute_velocity(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0), behind, costmap)
    assert turn.valid and turn.linear == 0.0 and turn.angular != 0.0
    first = math.copysign(1.0, turn.angular)
    # Turning in place the other way next marks the first direction stuck: it is no longer sampled.
    rollout._note_rotation(-first * 0.4, Pose2D(0.0, 0.0, 0.0))
    samples = rollout._sample(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0), 4.0)
    in_place = samples.angular[samples.in_place]
    assert len(in_place) > 0 and np.all(in_place * first < 0.0)
    command = rollout.compute_velocity(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0), behind, costmap)
    assert command.angular * first < 0.0
    # Once the robot has moved oscillation_reset_dist the flags clear and both directions return.
    rollout._update_flags(Pose2D(0.06, 0.0, 0.0))
    samples = rollout._sample(Pose2D(0.06, 0.0, 0.0), (0.0, 0.0), 4.0)
    in_place = samples.angular[samples.in_place]
    assert (in_place > 0.0).any() and (in_place < 0.0).any()


def test_goal_handling_brakes_then_rotates_and_latches_when_configured():
    config = LocalPlannerConfig()
    costmap = empty_costmap()
    path = np.array([[0.0, 0.0], [1.0, 0.0]])
    goal = Pose2D(1.0, 0.0, math.pi / 2)
    rollout = planner(latch_xy_goal_tolerance=False)
    near = Pose2D(0.95, 0.0, 0.0)
    braking = rollout.compute_velocity(near, (0.3, 0.0), path, costmap, goal.yaw)
    assert braking.linear == pytest.approx(0.3 - BaseConfig().linear_acceleration * PERIOD) and braking.angular == 0
    turning = rollout.compute_velocity(near, (0.0, 0.0), path, costmap, goal.yaw)
    assert turning.valid and turning.linear == 0.0 and turning.angular > 0.0
    assert not rollout.goal_reached(near, (0.0, 0.0), goal)
    assert rollout.goal_reached(Pose2D(0.95, 0.0, math.pi / 2 - 0.04), (0.0, 0.0), goal)
    assert not rollout.goal_reached(Pose2D(0.95, 0.0, math.pi / 2 - 0.04), (0.05, 0.0), goal)  # still moving
    # Without latching, drifting out of the position tolerance resumes path following; with it, it does not.
    drifted = Pose2D(0.85, 0.0, 0.0)
    assert rollout.compute_velocity(drifted, (0.0, 0.0), path, costmap, goal.yaw).reason == "following the plan"
    latched = planner(latch_xy_goal_tolerance=True)
    latched.compute_velocity(near, (0.0, 0.0), path, costmap, goal.yaw)
    still_turning = latched.compute_velocity(drifted, (0.0, 0.0), path, costmap, goal.yaw)
    assert still_turning.linear == 0.0 and still_turning.angular > 0.0
    # Reaching the heading ends the latch with a zero command, as in ROS.
    assert not latched.goal_reached(Pose2D(0.85, 0.0, math.pi / 2), (0.0, 0.0), goal)  # 0.15 m off: not yet
    done = latched.compute_velocity(Pose2D(0.85, 0.0, math.pi / 2), (0.0, 0.0), path, costmap, goal.yaw)
    assert (done.linear, done.angular, done.valid) == (0.0, 0.0, True)
    # ... and the goal counts as reached there, outside the position tolerance, at once (ROS's reached_goal_).
    assert latched.goal_reached(Pose2D(0.85, 0.0, math.pi / 2), (0.0, 0.05), goal)
    assert LocalPlannerConfig().latch_xy_goal_tolerance
    assert latched.compute_velocity(drifted, (0.0, 0.0), path, costmap, goal.yaw).reason == "following the plan"
    assert config.xy_goal_tolerance == 0.10 and config.yaw_goal_tolerance == 0.05


def test_a_plan_outside_the_window_or_a_bad_path_is_refused():
    rollout = planner()
    costmap = empty_costmap()
    far = np.array([[20.0, 20.0], [25.0, 20.0]])
    command = rollout.compute_velocity(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0), far, costmap)
    assert not command.valid and "local costmap" in command.reason
    with pytest.raises(ValueError, match="path"):
        rollout.compute_velocity(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0), np.zeros((0, 2)), costmap)
    with pytest.raises(ValueError, match="control_period"):
        TrajectoryRollout(LocalPlannerConfig(), FOOTPRINT, 0.0)


def _distance_to_footprint(pose: Pose2D, points: np.ndarray) -> np.ndarray:
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    dx, dy = points[:, 0] - pose.x, points[:, 1] - pose.y
    bx, by = np.abs(c * dx + s * dy), np.abs(-s * dx + c * dy)
    return np.hypot(np.maximum(bx - LENGTH / 2, 0.0), np.maximum(by - WIDTH / 2, 0.0))


def test_the_footprint_check_never_misses_a_touch_and_refuses_only_near_misses_on_a_rotated_grid():
    rng = np.random.default_rng(3)
    rollout = planner()
    geometry = GridGeometry(200, 200, RESOLUTION, Pose2D(-4.5, -5.5, 0.3))
    slack = RESOLUTION * math.sqrt(0.5)
    bound = float(rollout.cover.radii[1:].max()) + 2 * slack  # how conservative the check may be
    # A 10 m window with obstacles all over it: the check looks at the poses' neighbourhood only.
    for _ in range(40):
        costs = np.zeros(geometry.shape, dtype=np.uint8)
        rows, cols = rng.integers(0, 200, 40), rng.integers(0, 200, 40)
        costs[rows, cols] = LETHAL_OBSTACLE
        costmap = Costmap(geometry, costs)
        centres = geometry.cell_to_world(rows, cols)
        poses = [Pose2D(*(centres[0] + rng.uniform(-1.2, 1.2, 2)), rng.uniform(-math.pi, math.pi)) for _ in range(25)]
        hits = rollout.collides(
            np.array([p.x for p in poses]), np.array([p.y for p in poses]), np.array([p.yaw for p in poses]), costmap
        )
        for pose, hit in zip(poses, hits, strict=True):
            if footprint_touches(pose, costmap, LETHAL_OBSTACLE):
                assert hit
            elif _distance_to_footprint(pose, centres).min() > bound and geometry.contains_point(pose.x, pose.y):
                inside = geometry.world_to_grid(
                    np.array([[pose.x + dx, pose.y + dy] for dx in (-1.1, 1.1) for dy in (-1.1, 1.1)])
                )
                if (inside >= 0).all() and (inside <= 200 * RESOLUTION).all():  # the footprint stays on the map
                    assert not hit


def test_standing_still_is_never_a_sample():
    rollout = planner()
    # From -0.0625 m/s the window reaches exactly 0 m/s; with no turn that would be a trajectory always valid.
    samples = rollout._sample(Pose2D(0.0, 0.0, 0.0), (-BaseConfig().linear_acceleration * PERIOD, 0.0), 4.0)
    assert len(samples.linear) > 0
    assert not ((samples.linear == 0.0) & (samples.angular == 0.0)).any()


def test_a_costmap_changed_in_place_is_seen():
    rollout = planner()
    costmap = empty_costmap()
    path = np.column_stack([np.linspace(0.0, 6.0, 13), np.zeros(13)])
    assert rollout.compute_velocity(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0), path, costmap).linear > 0.0
    costmap.costs[:] = with_wall(costmap, LENGTH / 2 + 0.55, 3.0).costs  # the layer writes into the same array
    assert rollout.compute_velocity(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0), path, costmap).linear <= 0.0


def test_starting_turned_away_from_the_path_it_turns_round_and_still_reaches_the_goal():
    rollout = planner()
    robot = Unicycle(Pose2D(0.0, 0.0, math.pi), BaseConfig())
    goal = Pose2D(4.0, 1.0, 0.5)
    path = np.column_stack([np.linspace(0.0, 4.0, 9), np.linspace(0.0, 1.0, 9)])
    window = empty_costmap(12.0, (2.0, 0.5))
    commands = drive(rollout, robot, path, lambda p: window, goal, 40.0)
    assert rollout.goal_reached(robot.pose, robot.velocity, goal)
    assert any(c.reason == "turning in place" for c in commands)
    assert all(c.valid for c in commands)


class LaggedUnicycle(Unicycle):
    """The simulated base's velocity response: a first-order lag of ``caster_lag``, within the acceleration limits."""

    def step(self, linear: float, angular: float) -> None:
        v0, w0 = self.velocity
        blend = 1.0 - math.exp(-PERIOD / self.base.caster_lag)
        super().step(v0 + (linear - v0) * blend, w0 + (angular - w0) * blend)


def test_turning_to_the_goal_heading_settles_despite_the_base_s_lag():
    # At the goal position, 1 rad off the goal heading, on a base whose turn rate lags its command by 0.3 s: the
    # turn must end inside the 0.05 rad tolerance, not overshoot it back and forth (seen stalling a benchmark goal).
    base = BaseConfig()
    rollout = TrajectoryRollout(LocalPlannerConfig(), FOOTPRINT, PERIOD, base)
    robot = LaggedUnicycle(Pose2D(4.0, 0.0, -1.0), base)
    goal = Pose2D(4.0, 0.0, 0.0)
    path = np.column_stack([np.linspace(0.0, 4.0, 9), np.zeros(9)])
    commands = drive(rollout, robot, path, lambda _pose: empty_costmap(10.0, (4.0, 0.0)), goal, 15.0)
    assert rollout.goal_reached(robot.pose, robot.velocity, goal), (robot.pose, robot.velocity)
    assert len(commands) * PERIOD < 8.0


@pytest.mark.parametrize("slow", [False, True])
def test_near_the_goal_the_slowest_forward_trajectory_ends_at_it_instead_of_turning_in_place(slow):
    # 0.13 m short of a goal near its cell's far edge: at min_vel_x every trajectory runs 0.17 m, a cell past the
    # goal, and scores worse than turning in place (s8 bags-002); the slow final approach drives the 0.13 m.
    goal = Pose2D(0.045, 0.0, 0.0)
    path = np.column_stack([np.linspace(goal.x - 3.0, goal.x, 13), np.zeros(13)])
    rollout = TrajectoryRollout(LocalPlannerConfig(), FOOTPRINT, PERIOD, slow_final_approach=slow)
    robot = Unicycle(Pose2D(goal.x - 0.13, 0.0, 0.0), BaseConfig())
    first = rollout.compute_velocity(robot.pose, robot.velocity, path, empty_costmap(), goal.yaw)
    commands = drive(rollout, robot, path, lambda p: empty_costmap(), goal, seconds=10.0)
    if slow:
        assert first.valid and first.reason == "following the plan"
        assert first.linear == pytest.approx(0.13 / LocalPlannerConfig().sim_time)  # ends at the goal
        assert rollout.goal_reached(robot.pose, robot.velocity, goal) and len(commands) < 40
    else:
        assert first.reason == "turning in place"  # ROS's floor at min_vel_x
        assert not rollout.goal_reached(robot.pose, robot.velocity, goal)


def beside_wall(gap: float) -> Costmap:
    """A lethal band ``gap`` beside the footprint's left side (y > 0), inflated as the local costmap."""
    costmap = empty_costmap()
    centres = costmap.geometry.cell_to_world(*np.indices(costmap.geometry.shape).reshape(2, -1))
    y = centres[:, 1].reshape(costmap.geometry.shape)
    costs = costmap.costs.copy()
    edge = WIDTH / 2 + gap
    costs[(y >= edge - 0.5) & (y <= edge + 0.65)] = INSCRIBED_INFLATED_OBSTACLE
    costs[(y >= edge) & (y <= edge + 0.15)] = LETHAL_OBSTACLE
    return Costmap(costmap.geometry, costs)


@pytest.mark.slow
def test_a_robot_stopped_a_few_centimetres_beside_an_obstacle_may_move_but_not_nearer_to_it():
    costmap = beside_wall(0.02)  # within the conservative test's margin, outside the footprint
    start = Pose2D(0.0, 0.0, 0.0)
    ahead = np.column_stack([np.linspace(0.0, 3.0, 13), np.zeros(13)])
    before = TrajectoryRollout(LocalPlannerConfig(), FOOTPRINT, PERIOD)
    assert not before.compute_velocity(start, (0.0, 0.0), ahead, costmap, 0.0).valid  # everything refused
    rollout = TrajectoryRollout(LocalPlannerConfig(), FOOTPRINT, PERIOD, keep_start_clearance=True)
    robot = Unicycle(start, BaseConfig())
    commands = drive(rollout, robot, ahead, lambda p: costmap, Pose2D(3.0, 0.0, 0.0), seconds=2.0)
    assert commands[0].valid and robot.pose.x > 0.5  # drives along the wall
    # A path into the wall: every pose nearer to it than the start is refused, so the robot never touches it.
    into = np.column_stack([np.linspace(0.0, 3.0, 13), np.linspace(0.0, 1.5, 13)])
    robot = Unicycle(start, BaseConfig())
    drive(
        rollout,
        robot,
        into,
        lambda p: costmap,
        Pose2D(3.0, 1.5, 0.0),
        seconds=2.0,
        on_command=lambda pose, command: not footprint_touches(pose, costmap, LETHAL_OBSTACLE) or pytest.fail(),
    )
    assert not footprint_touches(robot.pose, costmap, LETHAL_OBSTACLE) and robot.pose.y < 0.02
