"""The paper's base readjust: every case of the rule, and the readjuster's bounds."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from autotrans.config import ReadjustConfig
from autotrans.interfaces import LaserScan, Pose2D
from autotrans.skills.navigation.readjust import (
    BaseReadjuster,
    ReadjustAction,
    ReadjustOutcome,
    mean_scan_distance,
    readjust_step,
    within_reach,
)

CONFIG = ReadjustConfig()
INF = math.inf


def test_the_papers_thresholds_are_the_defaults():
    assert CONFIG.forward_sum_threshold == 1.75 and CONFIG.turn_difference_threshold == 0.3


@pytest.mark.parametrize(
    ("mu_left", "mu_right", "action"),
    [
        # One camera sees nothing: no forward adjustment; turn toward the one that sees (left inf -> clockwise).
        (INF, 1.0, ReadjustAction.TURN_CLOCKWISE),
        (1.0, INF, ReadjustAction.TURN_COUNTERCLOCKWISE),
        (INF, INF, ReadjustAction.DONE),
        # Sum below 1.75 m: no forward adjustment; balanced: done.
        (0.8, 0.9, ReadjustAction.DONE),
        # Sum at or above 1.75 m: forward, whatever the difference.
        (0.875, 0.875, ReadjustAction.FORWARD),
        (1.5, 0.5, ReadjustAction.FORWARD),
        # Close enough, |difference| below 0.3 m: no turn.
        (0.7, 0.99, ReadjustAction.DONE),
        # mu_left > mu_right: the objects are closer on the right, turn clockwise; and vice versa.
        (1.1, 0.5, ReadjustAction.TURN_CLOCKWISE),
        (0.5, 1.1, ReadjustAction.TURN_COUNTERCLOCKWISE),
        # The difference at exactly 0.3 m is not below the threshold: turn.
        (0.8, 0.5, ReadjustAction.TURN_CLOCKWISE),
    ],
)
def test_every_case_of_the_rule(mu_left, mu_right, action):
    assert readjust_step(mu_left, mu_right, CONFIG) is action


def test_bad_means_are_refused():
    with pytest.raises(ValueError, match="mu_left"):
        readjust_step(math.nan, 1.0, CONFIG)
    with pytest.raises(ValueError, match="mu_right"):
        readjust_step(1.0, -0.1, CONFIG)


def test_mean_scan_distance_ignores_beams_without_a_return():
    scan = LaserScan(np.array([1.0, INF, 3.0, 0.01, 50.0]), -0.5, 0.25, range_min=0.1, range_max=10.0)
    assert mean_scan_distance(scan) == pytest.approx(2.0)
    empty = LaserScan(np.full(5, INF), -0.5, 0.25, range_min=0.1, range_max=10.0)
    assert mean_scan_distance(empty) == INF


def test_mean_scan_distance_is_measured_from_the_camera():
    # Two returns 1.0 m ahead of the base's origin, at +-0.3 rad; a camera 0.8 m ahead on the left.
    scan = LaserScan(np.array([1.0, 1.0]), -0.3, 0.6, range_min=0.1, range_max=10.0)
    points = np.array([[math.cos(a), math.sin(a)] for a in (-0.3, 0.3)])
    camera = (0.8, 0.2)
    expected = float(np.hypot(*(points - np.array(camera)).T).mean())
    assert mean_scan_distance(scan, camera) == pytest.approx(expected)
    assert mean_scan_distance(scan, camera) < 0.5 < mean_scan_distance(scan)


class Scene:
    """Objects at a point ahead: each camera's mean distance shrinks as the base drives toward them and
    the left/right difference follows the bearing (positive bearing = objects to the left)."""

    def __init__(self, ahead: float, bearing: float) -> None:
        self.target = Pose2D(ahead * math.cos(bearing), ahead * math.sin(bearing), 0.0)

    def means(self, pose: Pose2D) -> tuple[float, float]:
        distance = pose.distance_to(self.target)
        bearing = math.atan2(self.target.y - pose.y, self.target.x - pose.x) - pose.yaw
        return distance * (1.0 + math.sin(-bearing)) / 2, distance * (1.0 + math.sin(bearing)) / 2


def run(readjuster: BaseReadjuster, scene: Scene, seconds: float = 60.0, period: float = 0.025):
    pose, now = Pose2D(0.0, 0.0, 0.0), 0.0
    readjuster.start(now, pose)
    actions = []
    while now < seconds:
        command = readjuster.update(now, *scene.means(pose), pose)
        actions.append(command.action)
        if command.finished:
            return command, pose, actions
        yaw = pose.yaw + command.angular * period
        pose = Pose2D(
            pose.x + command.linear * period * math.cos(yaw), pose.y + command.linear * period * math.sin(yaw), yaw
        )
        now += period
    raise AssertionError("the readjust never ended")


def test_drives_forward_until_the_sum_holds_then_turns_toward_the_nearer_side():
    command, pose, actions = run(BaseReadjuster(CONFIG), Scene(2.4, -0.6))  # objects ahead and to the right
    assert command.outcome is ReadjustOutcome.SATISFIED and (command.linear, command.angular) == (0.0, 0.0)
    assert actions[0] is ReadjustAction.FORWARD
    assert ReadjustAction.TURN_CLOCKWISE in actions and ReadjustAction.TURN_COUNTERCLOCKWISE not in actions
    # Forward came first and never again once turning began (the paper's "then").
    first_turn = actions.index(ReadjustAction.TURN_CLOCKWISE)
    assert ReadjustAction.FORWARD not in actions[first_turn:]
    left, right = Scene(2.4, -0.6).means(pose)
    assert left + right < CONFIG.forward_sum_threshold + 0.01
    assert abs(left - right) < CONFIG.turn_difference_threshold
    assert pose.yaw < 0.0  # turned clockwise


def test_turns_counterclockwise_when_the_objects_are_closer_on_the_left():
    command, pose, actions = run(BaseReadjuster(CONFIG), Scene(1.2, 0.7))
    assert command.outcome is ReadjustOutcome.SATISFIED
    assert ReadjustAction.FORWARD not in actions and ReadjustAction.TURN_COUNTERCLOCKWISE in actions
    assert pose.yaw > 0.0 and pose.x == 0.0


def test_already_in_place_ends_at_once():
    command, pose, actions = run(BaseReadjuster(CONFIG), Scene(1.2, 0.0))
    assert command.outcome is ReadjustOutcome.SATISFIED and actions == [ReadjustAction.DONE]
    assert pose == Pose2D(0.0, 0.0, 0.0)


def test_the_distance_bound_stops_the_forward_drive():
    config = replace(CONFIG, readjust_distance_limit=0.3)
    command, pose, _ = run(BaseReadjuster(config), Scene(5.0, 0.0))
    assert command.outcome is ReadjustOutcome.DISTANCE_LIMIT and command.linear == 0.0
    assert pose.x == pytest.approx(0.3, abs=config.readjust_speed * 0.025 + 1e-9)


def test_the_angle_bound_stops_the_turn():
    config = replace(CONFIG, readjust_angle_limit=0.2)
    command, pose, _ = run(BaseReadjuster(config), Scene(1.2, -1.2))
    assert command.outcome is ReadjustOutcome.ANGLE_LIMIT and command.angular == 0.0
    assert pose.yaw == pytest.approx(-0.2, abs=config.readjust_turn_rate * 0.025 + 1e-9)


def drive(readjuster: BaseReadjuster, means, share: float, seconds: float = 60.0, period: float = 0.5):
    """Run against fixed means with a base that moves ``share`` of what is commanded (0: held fast)."""
    pose, now = Pose2D(0.0, 0.0, 0.0), 10.0
    readjuster.start(now, pose)
    while now < 10.0 + seconds:
        command = readjuster.update(now, *means, pose)
        if command.finished:
            return command, now - 10.0
        yaw = pose.yaw + share * command.angular * period
        step = share * command.linear * period
        pose = Pose2D(pose.x + step * math.cos(yaw), pose.y + step * math.sin(yaw), yaw)
        now += period
    raise AssertionError("the readjust never ended")


def test_the_time_bound_stops_a_slow_readjust_with_the_objects_out_of_reach():
    config = replace(CONFIG, readjust_time_limit_s=6.0)
    readjuster = BaseReadjuster(config)
    # The base creeps at 40 % of the command (above the stall share): no block, so the time bound ends it.
    command, elapsed = drive(readjuster, (1.4, 1.4), share=0.4)
    assert command.outcome is ReadjustOutcome.TIME_LIMIT and readjuster.outcome is ReadjustOutcome.TIME_LIMIT
    assert elapsed == pytest.approx(6.0) and not readjuster.forward_blocked
    # Once ended, it stays ended with a zero command.
    assert readjuster.update(99.0, 1.4, 1.4, Pose2D(0.0, 0.0, 0.0)).outcome is ReadjustOutcome.TIME_LIMIT


def test_a_bound_with_the_objects_within_reach_ends_as_within_reach():
    config = replace(CONFIG, readjust_time_limit_s=6.0)
    # Sum 2.0 m (forward wanted, 1.75 m not reached) but within the 2.1 m reach: the picks may try.
    command, _ = drive(BaseReadjuster(config), (0.95, 1.05), share=0.4)
    assert command.outcome is ReadjustOutcome.WITHIN_REACH and (command.linear, command.angular) == (0.0, 0.0)


def test_a_forward_drive_held_at_the_bumper_goes_on_to_the_turn():
    readjuster = BaseReadjuster(CONFIG)
    # Balanced means, base held fast: the forward phase is blocked after stall_time_s, the turn rule holds.
    command, elapsed = drive(readjuster, (1.2, 1.1), share=0.0)
    assert command.outcome is ReadjustOutcome.SATISFIED and readjuster.forward_blocked
    assert elapsed == pytest.approx(CONFIG.stall_time_s, abs=0.5)
    # Unbalanced: after the block the base turns (here it turns freely until the angle bound).
    readjuster = BaseReadjuster(CONFIG)
    pose, now = Pose2D(0.0, 0.0, 0.0), 0.0
    readjuster.start(now, pose)
    actions = []
    while now < 20.0:
        command = readjuster.update(now, 1.6, 1.0, pose)
        actions.append(command.action)
        if command.finished:
            break
        if command.linear == 0.0:  # held forward, free to turn
            pose = Pose2D(pose.x, pose.y, pose.yaw + command.angular * 0.5)
        now += 0.5
    assert actions[0] is ReadjustAction.FORWARD and ReadjustAction.TURN_CLOCKWISE in actions
    # The angle bound ends the turn; held at the bumper, the base is as near as it gets: within reach.
    assert command.outcome is ReadjustOutcome.WITHIN_REACH and command.action is ReadjustAction.TURN_CLOCKWISE
    assert pose.yaw == pytest.approx(-CONFIG.readjust_angle_limit, abs=CONFIG.readjust_turn_rate * 0.5 + 1e-9)


def test_a_base_held_at_the_bumper_on_its_forward_creep_and_its_turn_ends_within_reach():
    # Sum 2.3 m and difference 0.35 m (a long tool from the bumper out to 1.9 m, tools-002): out of the reach
    # the means give, but the creep was held by what lies at the front, so the picks may try.
    readjuster = BaseReadjuster(CONFIG)
    command, elapsed = drive(readjuster, (1.32, 0.97), share=0.0)
    assert command.outcome is ReadjustOutcome.WITHIN_REACH and readjuster.forward_blocked
    assert command.action is ReadjustAction.TURN_CLOCKWISE
    assert elapsed == pytest.approx(2 * CONFIG.stall_time_s, abs=1.0)


def test_a_held_turn_is_blocked_unless_the_objects_are_within_reach():
    # Sum below 1.75 m (no forward), difference 0.8 m (turn), base held: blocked after stall_time_s.
    command, elapsed = drive(BaseReadjuster(CONFIG), (1.2, 0.4), share=0.0)
    assert command.outcome is ReadjustOutcome.BLOCKED and elapsed == pytest.approx(CONFIG.stall_time_s, abs=0.5)
    command, _ = drive(BaseReadjuster(CONFIG), (1.0, 0.55), share=0.0)  # difference 0.45 m: within reach
    assert command.outcome is ReadjustOutcome.WITHIN_REACH


@pytest.mark.parametrize(
    ("mu_left", "mu_right", "expected"),
    [(1.0, 1.0, True), (1.05, 1.05, True), (1.1, 1.1, False), (1.25, 0.7, True), (1.4, 0.6, False), (INF, 0.5, False)],
)
def test_within_reach_bounds_the_sum_and_the_difference(mu_left, mu_right, expected):
    assert within_reach(mu_left, mu_right, CONFIG) is expected


def test_update_before_start_is_an_error():
    with pytest.raises(RuntimeError, match="start"):
        BaseReadjuster(CONFIG).update(0.0, 1.0, 1.0, Pose2D(0.0, 0.0, 0.0))
