"""move_base's state machine tick by tick (fake planner, controller and local costmap on a kinematic robot), and the
navigation stack around it on a fake robot."""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from autotrans.config import Config, MoveBaseConfig
from autotrans.interfaces import LaserScan, PointCloud, Pose2D, wrap_angle
from autotrans.skills.navigation.executive import (
    BackUpSettings,
    MoveBase,
    NavigationError,
    NavigationStatus,
    PlanFailure,
    PlanReason,
    Recovery,
    StallSettings,
    densify,
    footprint_clear,
)
from autotrans.skills.navigation.grid import (
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    NO_INFORMATION,
    Costmap,
    GridGeometry,
)
from autotrans.skills.navigation.navigation_stack import (
    CANCELLED,
    RUNNING,
    NavigationParts,
    NavigationStack,
    ObstacleOverlay,
    initial_covariance,
    scan_points,
)

PERIOD = 0.025  # 40 Hz
FOOTPRINT = np.array([[0.76, 0.69], [-0.76, 0.69], [-0.76, -0.69], [0.76, -0.69]])


@dataclass
class Path:
    points: np.ndarray
    length: float


@dataclass
class FakePlanner:
    """A straight line to the goal; fails with ``failure`` while ``fail_next`` > 0 (or always when None)."""

    fail_next: int | None = 0
    failure: PlanFailure = field(default_factory=lambda: PlanFailure(NavigationError.NO_PLAN, "no path"))
    calls: list[float] = field(default_factory=list)
    clock: list[float] = field(default_factory=lambda: [0.0])

    def __call__(self, start: Pose2D, goal: Pose2D) -> Path:
        self.calls.append(self.clock[0])
        if self.fail_next is None or self.fail_next > 0:
            if self.fail_next is not None:
                self.fail_next -= 1
            raise self.failure
        points = densify(np.array([[start.x, start.y], [goal.x, goal.y]]), 0.5)
        return Path(points, start.distance_to(goal))


@dataclass(frozen=True)
class Velocity:
    linear: float
    angular: float
    valid: bool
    reason: str


@dataclass
class FakeController:
    """Turns toward the path's end and drives; invalid while ``invalid(time)`` says so."""

    invalid: object = None  # a callable of the call number, or None
    calls: int = 0
    resets: int = 0
    tolerance: float = 0.1
    goal_yaws: list = field(default_factory=list)

    def compute_velocity(self, pose, velocity, path, costmap, goal_yaw=None) -> Velocity:
        self.calls += 1
        self.goal_yaws.append(goal_yaw)
        if callable(self.invalid) and self.invalid(self.calls):
            return Velocity(0.0, 0.0, False, "no valid trajectory")
        target = path[-1]
        heading = math.atan2(target[1] - pose.y, target[0] - pose.x)
        error = wrap_angle(heading - pose.yaw)
        linear = 0.5 if abs(error) < 0.3 else 0.0
        return Velocity(linear, float(np.clip(2.0 * error, -1.0, 1.0)), True, "")

    def goal_reached(self, pose, velocity, goal) -> bool:
        return pose.distance_to(goal) < self.tolerance

    def reset(self) -> None:
        self.resets += 1


class FakeLocalCostmap:
    """A 20 x 20 m window around the origin at 0.1 m; obstacles are lethal cells, cleared by clear()."""

    def __init__(self) -> None:
        self.geometry = GridGeometry(200, 200, 0.1, Pose2D(-10.0, -10.0, 0.0))
        self.costs = np.zeros(self.geometry.shape, dtype=np.uint8)
        self.clears = 0
        self.kept: list[tuple[float, float, float] | None] = []
        self.keep_after_clear = False

    def add_obstacle(self, x0: float, y0: float, x1: float, y1: float) -> None:
        rows, cols = np.indices(self.geometry.shape)
        centres = self.geometry.cell_to_world(rows.ravel(), cols.ravel())
        inside = (centres[:, 0] >= x0) & (centres[:, 0] <= x1) & (centres[:, 1] >= y0) & (centres[:, 1] <= y1)
        self.costs.ravel()[inside] = LETHAL_OBSTACLE

    def costmap(self) -> Costmap:
        return Costmap(self.geometry, self.costs)

    def clear(self, keep: tuple[float, float, float] | None = None) -> None:
        self.clears += 1
        self.kept.append(keep)
        if not self.keep_after_clear:
            self.costs[:] = 0


def make(
    planner=None, controller=None, local=None, **config
) -> tuple[MoveBase, FakePlanner, FakeController, FakeLocalCostmap]:
    planner = planner or FakePlanner()
    controller = controller or FakeController()
    local = local or FakeLocalCostmap()
    settings = dataclasses.replace(MoveBaseConfig(), **config)
    move_base = MoveBase(planner, controller, local, settings, FOOTPRINT, 1.0, 3.2, 0.4)
    return move_base, planner, controller, local


@dataclass
class Run:
    time: float
    pose: Pose2D
    commands: list[tuple[float, float]]
    turned: float


def drive(move_base: MoveBase, planner: FakePlanner, pose: Pose2D, seconds: float, start: float = 0.0) -> Run:
    """Step the executive at 40 Hz on a unicycle until the goal ends or time runs out."""
    now, commands, turned = start, [], 0.0
    velocity = (0.0, 0.0)
    while now < start + seconds:
        planner.clock[0] = now
        command = move_base.step(now, pose, velocity)
        commands.append((command.linear, command.angular))
        if command.status != NavigationStatus.ACTIVE:
            break
        yaw = pose.yaw + command.angular * PERIOD
        turned += abs(command.angular) * PERIOD
        pose = Pose2D(
            pose.x + command.linear * PERIOD * math.cos(yaw),
            pose.y + command.linear * PERIOD * math.sin(yaw),
            wrap_angle(yaw),
        )
        velocity = (command.linear, command.angular)
        now += PERIOD
    return Run(now, pose, commands, turned)


def test_a_clear_run_needs_one_plan_and_succeeds_at_the_goal():
    move_base, planner, controller, _ = make()
    goal = Pose2D(3.0, 0.0, 0.0)
    assert move_base.status == NavigationStatus.IDLE
    move_base.start(goal, 0.0, Pose2D(0.0, 0.0, 0.0))
    run = drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 30.0)
    assert move_base.status == NavigationStatus.SUCCEEDED and move_base.error == NavigationError.NONE
    assert run.pose.distance_to(goal) < 0.1
    assert move_base.plan_reasons == (PlanReason.INITIAL,) and len(planner.calls) == 1
    assert move_base.plans[0].length == pytest.approx(3.0) and move_base.plans[0].time == 0.0
    assert run.commands[-1] == (0.0, 0.0)  # a finished goal commands a stop
    assert move_base.step(run.time + PERIOD, run.pose, (0.0, 0.0)).linear == 0.0
    assert controller.resets >= 1  # the new plan went to the controller
    assert set(controller.goal_yaws) == {0.0}  # with the goal's heading, which a path of points lacks


def test_a_controller_failure_within_patience_stops_and_plans_again_with_its_reason():
    controller = FakeController(invalid=lambda call: call == 40)
    move_base, planner, _, _ = make(controller=controller)
    move_base.start(Pose2D(4.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    run = drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 30.0)
    assert move_base.status == NavigationStatus.SUCCEEDED
    assert move_base.plan_reasons == (PlanReason.INITIAL, PlanReason.CONTROLLER_FAILED)
    failed_at = 39  # the 40th control cycle, the 40th step
    assert run.commands[failed_at] == (0.0, 0.0)
    assert planner.calls[1] == pytest.approx((failed_at + 1) * PERIOD)  # the next cycle planned anew


def test_a_controller_that_keeps_failing_runs_the_recoveries_in_order_then_aborts():
    controller = FakeController(invalid=lambda call: call > 10)
    move_base, planner, _, local = make(controller=controller)
    events = []
    original = local.clear

    def clear(keep=None) -> None:
        events.append("clear")
        original(keep)

    local.clear = clear
    move_base.start(Pose2D(10.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    run = drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 200.0)
    assert move_base.status == NavigationStatus.ABORTED
    assert move_base.error == NavigationError.CONTROLLER_FAILED
    assert "find a valid control" in move_base.message and "4 recovery" in move_base.message
    assert move_base.recoveries == (
        Recovery.CONSERVATIVE_RESET,
        Recovery.ROTATE,
        Recovery.AGGRESSIVE_RESET,
        Recovery.ROTATE,
    )
    assert events == ["clear", "clear"] and local.clears == 2
    # ClearCostmapRecovery keeps a square around the robot: 3 m, then four circumscribed radii.
    assert [width for _, _, width in local.kept] == pytest.approx([3.0, 4.0 * math.hypot(0.76, 0.69)])
    # Two full turns in place (RotateRecovery ends within its tolerance of the start heading).
    assert run.turned == pytest.approx(4 * math.pi, abs=0.3)
    reasons = move_base.plan_reasons
    assert reasons[0] == PlanReason.INITIAL and reasons.count(PlanReason.AFTER_RECOVERY) == 4
    assert set(reasons[1:]) == {PlanReason.CONTROLLER_FAILED, PlanReason.AFTER_RECOVERY}
    # Each failure within the 15 s of patience replanned; recoveries only began after it ran out.
    first_recovery_plan = move_base.plans[reasons.index(PlanReason.AFTER_RECOVERY)]
    assert first_recovery_plan.time > 15.0


def test_a_failing_planner_retries_until_its_patience_then_recovers_and_aborts_with_the_planners_code():
    planner = FakePlanner(fail_next=None, failure=PlanFailure(NavigationError.GOAL_IN_OBSTACLE, "goal in a wall"))
    move_base, _, _, local = make(planner=planner)
    move_base.start(Pose2D(5.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    run = drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 200.0)
    assert move_base.status == NavigationStatus.ABORTED and move_base.error == NavigationError.GOAL_IN_OBSTACLE
    assert "find a valid plan" in move_base.message and "goal in a wall" in move_base.message
    assert move_base.plans == () and local.clears == 2
    # Attempts every retry period (0.5 s) for the first 5 s of patience.
    first = [t for t in planner.calls if t <= 5.0 + 1e-9]
    assert len(first) == 11 and np.allclose(np.diff(first), 0.5)
    assert run.commands[0] == (0.0, 0.0)


def test_a_goal_off_the_map_aborts_at_once():
    planner = FakePlanner(fail_next=None, failure=PlanFailure(NavigationError.GOAL_OFF_MAP, "goal off the map"))
    move_base, _, _, local = make(planner=planner)
    move_base.start(Pose2D(500.0, 0.0, 0.0), 0.0)
    command = move_base.step(0.0, Pose2D(0.0, 0.0, 0.0), (0.0, 0.0))
    assert command.status == NavigationStatus.ABORTED and move_base.error == NavigationError.GOAL_OFF_MAP
    assert local.clears == 0 and len(planner.calls) == 1


def test_a_plan_found_again_after_a_planning_recovery_starts_the_recoveries_from_the_first():
    planner = FakePlanner(fail_next=30)  # fails for 15 s: past patience, through the first recovery
    move_base, _, _, local = make(planner=planner)
    move_base.start(Pose2D(2.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 100.0)
    assert move_base.status == NavigationStatus.SUCCEEDED
    assert move_base.plan_reasons == (PlanReason.AFTER_RECOVERY,)
    assert local.clears >= 1


def test_an_obstacle_on_the_path_ahead_means_a_new_plan_for_the_blocked_path():
    move_base, planner, _, local = make()
    move_base.start(Pose2D(6.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    run = drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 2.0)  # 1 m driven
    assert move_base.plan_reasons == (PlanReason.INITIAL,)
    local.add_obstacle(4.0, -0.3, 4.3, 0.3)  # 3 m ahead: beyond the 2.5 m lookahead
    planner.clock[0] = run.time
    assert move_base.step(run.time, run.pose, (0.5, 0.0)).linear > 0.0
    local.add_obstacle(3.0, -0.3, 3.3, 0.3)  # 2 m ahead, across the path
    command = move_base.step(run.time + PERIOD, run.pose, (0.5, 0.0))
    assert (command.linear, command.angular) == (0.0, 0.0) and command.status == NavigationStatus.ACTIVE
    move_base.step(run.time + 2 * PERIOD, run.pose, (0.0, 0.0))
    assert move_base.plan_reasons == (PlanReason.INITIAL, PlanReason.BLOCKED_PATH)


def test_the_blocked_path_check_can_be_turned_off_and_ignores_what_lies_behind():
    move_base, planner, _, local = make(replan_on_blocked_path=False)
    local.add_obstacle(2.0, -0.3, 2.3, 0.3)
    move_base.start(Pose2D(6.0, 0.0, 0.0), 0.0)
    move_base.step(0.0, Pose2D(0.0, 0.0, 0.0), (0.0, 0.0))
    move_base.step(PERIOD, Pose2D(0.0, 0.0, 0.0), (0.0, 0.0))
    assert move_base.plan_reasons == (PlanReason.INITIAL,)
    on, _, _, local_on = make()
    local_on.add_obstacle(-2.0, -0.3, -1.7, 0.3)  # behind the robot, off the path
    on.start(Pose2D(6.0, 0.0, 0.0), 0.0)
    for i in range(3):
        on.step(i * PERIOD, Pose2D(0.0, 0.0, 0.0), (0.0, 0.0))
    assert on.plan_reasons == (PlanReason.INITIAL,)


def test_cancel_preempts_the_goal_and_commands_a_stop():
    move_base, planner, _, _ = make()
    move_base.start(Pose2D(6.0, 0.0, 0.0), 0.0)
    run = drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 2.0)
    assert move_base.status == NavigationStatus.ACTIVE and run.commands[-1][0] > 0.0
    move_base.cancel()
    command = move_base.step(run.time, run.pose, (0.5, 0.0))
    assert command.status == NavigationStatus.PREEMPTED and (command.linear, command.angular) == (0.0, 0.0)
    assert move_base.status.finished and move_base.error == NavigationError.NONE


def test_a_new_goal_counts_its_own_plans():
    controller = FakeController(invalid=lambda call: call == 5)
    move_base, planner, _, _ = make(controller=controller)
    move_base.start(Pose2D(2.0, 0.0, 0.0), 0.0)
    run = drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 30.0)
    assert len(move_base.plans) == 2
    move_base.start(Pose2D(2.0, 2.0, 0.0), run.time, run.pose)
    drive(move_base, planner, run.pose, 30.0, start=run.time)
    assert move_base.status == NavigationStatus.SUCCEEDED and move_base.plan_reasons == (PlanReason.INITIAL,)


def test_the_rotate_recovery_stops_short_when_the_footprint_would_hit_an_obstacle():
    local = FakeLocalCostmap()
    local.keep_after_clear = True
    # A post 1.0 m to the robot's left front, inside the circle the rectangle's corners sweep (r = 1.03 m).
    local.add_obstacle(0.45, 0.72, 0.75, 0.95)
    controller = FakeController(invalid=lambda call: True)
    move_base, planner, _, _ = make(controller=controller, local=local)
    assert footprint_clear(local.costmap(), Pose2D(0.0, 0.0, 0.0), FOOTPRINT, [0.0])
    move_base.start(Pose2D(5.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    run = drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 200.0)
    assert move_base.status == NavigationStatus.ABORTED
    assert run.turned < 0.2  # the corners would reach the post almost at once: no rotation
    assert not footprint_clear(local.costmap(), Pose2D(0.0, 0.0, 0.0), densify(FOOTPRINT, 0.1), [0.2])


def test_an_oscillation_timeout_starts_the_recoveries_when_the_robot_does_not_move():
    class Dithering(FakeController):
        def compute_velocity(self, pose, velocity, path, costmap, goal_yaw=None):
            return Velocity(0.0, 0.3, True, "")  # valid, but never gets anywhere

    move_base, planner, _, _ = make(controller=Dithering(), oscillation_timeout_s=3.0, clearing_rotation_allowed=False)
    move_base.start(Pose2D(5.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 60.0)
    assert move_base.recoveries == (Recovery.CONSERVATIVE_RESET, Recovery.AGGRESSIVE_RESET)
    assert move_base.status == NavigationStatus.ABORTED and move_base.error == NavigationError.OSCILLATING
    assert move_base.plan_reasons == (PlanReason.INITIAL, PlanReason.AFTER_RECOVERY, PlanReason.AFTER_RECOVERY)


def held_run(
    stall: StallSettings | None, moves: bool, seconds: float = 60.0
) -> tuple[MoveBase, list[tuple[float, PlanReason]]]:
    """A base commanded to turn toward the goal heading; held in place unless ``moves`` (then it turns)."""

    class TurningToGoal(FakeController):
        def compute_velocity(self, pose, velocity, path, costmap, goal_yaw=None):
            return Velocity(0.0, 0.08, True, "")  # valid every cycle: only the odometry shows no progress

        def goal_reached(self, pose, velocity, goal) -> bool:
            return False  # the goal's heading is never reached

    back_up = BackUpSettings(distance=0.3, speed=0.05, timeout_s=15.0, check_step=0.05)
    move_base = MoveBase(
        FakePlanner(),
        TurningToGoal(),
        FakeLocalCostmap(),
        MoveBaseConfig(),
        FOOTPRINT,
        1.0,
        3.2,
        0.4,
        back_up=back_up,
        stall=stall,
    )
    pose = Pose2D(0.0, 0.0, 0.0)
    move_base.start(Pose2D(0.05, 0.0, 1.0), 0.0, pose)
    now, velocity, plans = 0.0, (0.0, 0.0), []
    while now < seconds and move_base.status == NavigationStatus.ACTIVE:
        command = move_base.step(now, pose, velocity)
        if len(move_base.plans) > len(plans):
            plans.append((now, move_base.plans[-1].reason))
        velocity = (command.linear, command.angular) if moves else (0.0, 0.0)
        now += PERIOD
    return move_base, plans


def test_a_base_that_does_not_move_when_commanded_is_stalled_and_recovers_at_once():
    stall = StallSettings(timeout_s=3.0, command_linear=0.03, command_angular=0.05, fraction=0.1)
    move_base, plans = held_run(stall, moves=False)
    assert move_base.status == NavigationStatus.ABORTED and move_base.error == NavigationError.OSCILLATING
    assert "stalled" in move_base.message
    # Following a plan, and each rotation and back-up, ends one stall timeout after it began, not after the
    # 30 s oscillation timeout (or the rotation's own): a plan follows a reset after 3 s, a move after 6 s.
    gaps = np.diff([t for t, _ in plans])
    assert gaps == pytest.approx([3.1, 6.1, 6.1, 3.1, 6.1], abs=0.1)
    assert [reason for _, reason in plans[1:]] == [PlanReason.AFTER_RECOVERY] * 5
    # Without the watch, the same base waits out the oscillation timeout at each stage.
    move_base, plans = held_run(None, moves=False, seconds=31.0)
    assert plans[1][0] >= MoveBaseConfig().oscillation_timeout_s
    # A base that turns as commanded is not stalled (it only turns in place: the oscillation timeout ends it).
    move_base, plans = held_run(stall, moves=True, seconds=31.0)
    assert len(plans) == 1 or plans[1][0] >= MoveBaseConfig().oscillation_timeout_s


def test_recoveries_can_be_disabled_so_a_failure_past_patience_aborts_directly():
    controller = FakeController(invalid=lambda call: True)
    move_base, planner, _, local = make(
        controller=controller, recovery_behavior_enabled=False, controller_patience_s=1.0
    )
    move_base.start(Pose2D(5.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    run = drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 60.0)
    assert move_base.status == NavigationStatus.ABORTED and move_base.error == NavigationError.CONTROLLER_FAILED
    assert local.clears == 0 and run.time == pytest.approx(1.0 + 2 * PERIOD, abs=2 * PERIOD)


def test_densify_keeps_the_ends_and_bounds_the_gaps():
    points = densify(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.25]]), 0.3)
    assert np.allclose(points[0], [0, 0]) and np.allclose(points[-1], [1.0, 0.25])
    assert np.hypot(*np.diff(points, axis=0).T).max() <= 0.3 + 1e-9


# --------------------------------------------------------------------------------------------------
# The navigation stack on a fake robot: localisation, observation rates, move_base's commands, the readjust
# --------------------------------------------------------------------------------------------------


class Clock:
    def __init__(self) -> None:
        self.time = 0.0

    def now(self) -> float:
        return self.time


@dataclass
class Base:
    commands: list[tuple[float, float]] = field(default_factory=list)

    def command_velocity(self, linear: float, angular: float) -> None:
        self.commands.append((linear, angular))

    def in_collision(self) -> bool:
        return False


@dataclass
class Odometry:
    current: Pose2D = Pose2D(0.0, 0.0, 0.0)

    def pose(self) -> Pose2D:
        return self.current

    def velocity(self) -> tuple[float, float]:
        return (0.0, 0.0)


class Lidar:
    def __init__(self) -> None:
        self.scans = 0

    def scan(self) -> LaserScan:
        self.scans += 1
        ranges = np.array([2.0, np.inf, 3.0])
        return LaserScan(ranges, -0.5, 0.5, 0.1, 80.0, frame="lidar")


class Camera:
    def __init__(self, name: str, y: float) -> None:
        self.name = name
        self.y = y
        self.captures = 0

    def capture(self, frame: str = "base") -> PointCloud:
        self.captures += 1
        return PointCloud(np.array([[1.5, self.y, 0.1]]), frame="base", viewpoints=np.array([[0.7, self.y, 1.2]]))


@dataclass
class Robot:
    clock: Clock = field(default_factory=Clock)
    base: Base = field(default_factory=Base)
    odometry: Odometry = field(default_factory=Odometry)
    lidar: Lidar = field(default_factory=Lidar)
    cameras: dict = field(default_factory=lambda: {"left": Camera("left", 0.4), "right": Camera("right", -0.4)})
    arm: object = None
    gripper: object = None


@dataclass
class Localiser:
    """Updates every ``every`` calls and then says the robot is ``offset`` away from its odometry."""

    every: int = 4
    offset: Pose2D = Pose2D(0.5, 0.0, 0.0)
    calls: int = 0
    initial: tuple | None = None
    last_odom: Pose2D = Pose2D(0.0, 0.0, 0.0)

    def initialise(self, pose: Pose2D, covariance: np.ndarray) -> None:
        self.initial = (pose, covariance)

    def update(self, odom_pose: Pose2D, scan: LaserScan, lidar_in_base: Pose2D) -> bool:
        self.calls += 1
        self.last_odom = odom_pose
        return self.calls % self.every == 0

    def estimate(self) -> tuple[Pose2D, np.ndarray]:
        return self.offset.compose(self.last_odom), np.eye(3) * 0.01


class LocalCostmap(FakeLocalCostmap):
    def __init__(self) -> None:
        super().__init__()
        self.updates: list[tuple[Pose2D, list]] = []

    def update(self, robot_pose: Pose2D, observations) -> None:
        self.updates.append((robot_pose, list(observations)))


@dataclass(frozen=True)
class Observation:
    origin: tuple[float, float]
    points: np.ndarray
    clear_to: np.ndarray
    layer: str


@dataclass(frozen=True)
class ReadjustCommand:
    linear: float
    angular: float
    outcome: object = None

    @property
    def finished(self) -> bool:
        return self.outcome is not None


class Outcome(enum.Enum):
    SATISFIED = "satisfied"
    DISTANCE_LIMIT = "distance_limit"


class Readjuster:
    """Creeps forward for ``steps`` decisions, then ends with ``outcome``; records the means it saw."""

    def __init__(self, steps: int = 2, outcome: Outcome = Outcome.SATISFIED) -> None:
        self.steps, self.outcome = steps, outcome
        self.seen: list[tuple[float, float, float]] = []
        self.started: tuple | None = None

    def start(self, now: float, odom_pose: Pose2D) -> None:
        self.started = (now, odom_pose)

    def update(self, now: float, mu_left: float, mu_right: float, odom_pose: Pose2D) -> ReadjustCommand:
        self.seen.append((now, mu_left, mu_right))
        if len(self.seen) > self.steps:
            return ReadjustCommand(0.0, 0.0, self.outcome)
        return ReadjustCommand(0.1, 0.0)


def to_scan(cloud: PointCloud) -> LaserScan:
    x, y = cloud.points[0, :2]
    return LaserScan(np.array([math.hypot(x, y)]), math.atan2(y, x), 0.01, 0.0, 10.0)


def rates(lidar: float, costmap: float, cameras: float) -> Config:
    navigation = dataclasses.replace(
        Config().navigation, lidar_scan_rate_hz=lidar, local_costmap_rate_hz=costmap, camera_scan_rate_hz=cameras
    )
    return dataclasses.replace(Config(), navigation=navigation)


def make_stack(config: Config | None = None, readjuster: Readjuster | None = None):
    robot = Robot()
    local = LocalCostmap()
    planner, controller = FakePlanner(), FakeController()
    config = config or rates(lidar=40.0, costmap=5.0, cameras=5.0)
    move_base = MoveBase(planner, controller, local, config.move_base, FOOTPRINT, 1.0, 3.2, 0.4)
    localiser = Localiser()
    made: list[str] = []

    def make_readjuster(target: str) -> Readjuster:
        made.append(target)
        return readjuster or Readjuster()

    parts = NavigationParts(
        localiser=localiser,
        local_costmap=local,
        move_base=move_base,
        cloud_to_scan=to_scan,
        mean_distance=lambda scan, origin: float(np.mean(scan.ranges)),
        make_readjuster=make_readjuster,
        make_observation=Observation,
    )
    return NavigationStack(robot, parts, config), robot, localiser, local, made


def run(stack: NavigationStack, robot: Robot, seconds: float, move: bool = True) -> None:
    """Update the stack every period and let the fake odometry follow the commands."""
    for _ in range(round(seconds / PERIOD)):
        stack.update(robot.clock.time)
        if move and robot.base.commands:
            linear, angular = robot.base.commands[-1]
            pose = robot.odometry.current
            yaw = pose.yaw + angular * PERIOD
            robot.odometry.current = Pose2D(
                pose.x + linear * PERIOD * math.cos(yaw), pose.y + linear * PERIOD * math.sin(yaw), yaw
            )
        robot.clock.time += PERIOD


def test_the_pose_is_the_localisers_correction_composed_with_the_odometry():
    stack, robot, localiser, _, _ = make_stack()
    robot.odometry.current = Pose2D(1.0, 0.0, 0.0)
    stack.initialise(Pose2D(3.0, 2.0, math.pi / 2))
    pose, covariance = localiser.initial
    assert pose == Pose2D(3.0, 2.0, math.pi / 2)
    assert np.allclose(covariance, np.diag([0.25, 0.25, 0.2618**2]))
    assert stack.pose().distance_to(Pose2D(3.0, 2.0)) < 1e-9
    robot.odometry.current = Pose2D(2.0, 0.0, 0.0)  # one metre forward in odom: one metre along +y in the map
    assert stack.pose().distance_to(Pose2D(3.0, 3.0)) < 1e-9
    run(stack, robot, 4 * PERIOD, move=False)  # the fourth call updates: the estimate is 0.5 m ahead of odom
    assert localiser.calls == 4
    assert stack.pose().distance_to(Pose2D(2.5, 0.0)) < 1e-9


def test_idle_the_stack_localises_at_the_lidars_rate_but_neither_observes_nor_commands():
    stack, robot, localiser, local, _ = make_stack(rates(lidar=10.0, costmap=5.0, cameras=2.0))
    stack.initialise(Pose2D(0.0, 0.0, 0.0))
    run(stack, robot, 1.0)
    assert localiser.calls == 10 and robot.lidar.scans == 10
    assert local.updates == [] and robot.cameras["left"].captures == 0 and robot.base.commands == []


def test_with_a_goal_the_costmap_and_cameras_update_at_their_rates_and_the_base_gets_move_bases_commands():
    stack, robot, _, local, _ = make_stack()
    stack.initialise(Pose2D(0.0, 0.0, 0.0))
    stack.start(Pose2D(2.0, 0.0, 0.0))
    assert stack.status() == NavigationStatus.ACTIVE
    run(stack, robot, 1.0)
    assert len(local.updates) == 5 and robot.cameras["left"].captures == 5 and robot.cameras["right"].captures == 5
    pose, observations = local.updates[0]
    assert len(observations) == 3  # the lidar's and both cameras'
    lidar = observations[0]
    assert lidar.origin == pytest.approx((0.8, 0.0))  # robot.lidar_position in the map
    assert len(lidar.points) == 2 and len(lidar.clear_to) == 2  # the no-return beam neither marks nor clears
    left = observations[1]
    assert left.origin == pytest.approx((0.7, 0.4)) and np.allclose(left.points, [[1.5, 0.4]])
    # The cameras see below the lidar's plane: their marks live in a layer the lidar's rays do not clear.
    assert lidar.layer != left.layer == observations[2].layer
    assert len(robot.base.commands) == 40 and robot.base.commands[-1][0] > 0.0
    run(stack, robot, 10.0)
    assert stack.status() == NavigationStatus.SUCCEEDED and stack.plans() == 1
    assert stack.plan_reasons() == (PlanReason.INITIAL,) and robot.base.commands[-1] == (0.0, 0.0)
    code, message = stack.error()
    assert code == 0 and "goal reached" in message


def test_cancel_stops_the_base_and_preempts_the_goal():
    stack, robot, _, _, _ = make_stack()
    stack.initialise(Pose2D(0.0, 0.0, 0.0))
    stack.start(Pose2D(5.0, 0.0, 0.0))
    run(stack, robot, 1.0)
    stack.cancel()
    assert stack.status() == NavigationStatus.PREEMPTED and robot.base.commands[-1] == (0.0, 0.0)
    count = len(robot.base.commands)
    run(stack, robot, 0.5)
    assert len(robot.base.commands) == count  # nothing commands the base after a cancel


def test_the_readjust_decides_on_each_new_pair_of_camera_scans_and_ends_with_the_readjusters_outcome():
    readjuster = Readjuster(steps=2, outcome=Outcome.DISTANCE_LIMIT)
    stack, robot, _, _, made = make_stack(readjuster=readjuster)
    stack.initialise(Pose2D(0.0, 0.0, 0.0))
    stack.start_readjust("bin")
    assert made == ["bin"] and readjuster.started == (0.0, Pose2D(0.0, 0.0, 0.0))
    assert stack.readjust_state().running and stack.readjust_state().outcome == RUNNING
    run(stack, robot, 0.25)  # captures at 0 and 0.2 s
    assert [t for t, _, _ in readjuster.seen] == pytest.approx([0.0, 0.2])
    assert readjuster.seen[0][1:] == pytest.approx((math.hypot(1.5, 0.4), math.hypot(1.5, 0.4)))
    assert robot.base.commands[-1] == (0.1, 0.0) and len(robot.base.commands) == 10  # held between decisions
    run(stack, robot, 0.2)
    state = stack.readjust_state()
    assert state.outcome == "DISTANCE_LIMIT" and not state.running and "distance limit" in state.message
    assert robot.base.commands[-1] == (0.0, 0.0)
    assert stack.camera_distances() == pytest.approx((state.mu_left, state.mu_right))


def test_a_goal_cancels_a_readjust_and_cancel_readjust_stops_the_base():
    stack, robot, _, _, _ = make_stack(readjuster=Readjuster(steps=100))
    stack.initialise(Pose2D(0.0, 0.0, 0.0))
    stack.start_readjust("objects")
    run(stack, robot, 0.1)
    stack.cancel_readjust()
    assert stack.readjust_state().outcome == CANCELLED and robot.base.commands[-1] == (0.0, 0.0)
    stack.start_readjust("objects")
    stack.start(Pose2D(1.0, 0.0, 0.0))
    assert stack.readjust_state().outcome == CANCELLED and stack.status() == NavigationStatus.ACTIVE


def test_a_camera_the_robot_lacks_is_refused():
    config = dataclasses.replace(
        Config(), navigation=dataclasses.replace(Config().navigation, camera_scan_sources=("left", "front"))
    )
    with pytest.raises(ValueError, match="names front, which the robot lacks"):
        make_stack(config)


def test_scan_points_put_hits_in_the_world_and_clear_along_no_return_beams_only_when_asked():
    scan = LaserScan(np.array([1.0, np.inf, 0.05, 2.0]), 0.0, math.pi / 2, 0.1, 10.0)
    sensor = Pose2D(1.0, 1.0, math.pi / 2)
    hits, clear_to = scan_points(scan, sensor, clear_no_return=False)
    assert np.allclose(hits, [[1.0, 2.0], [3.0, 1.0]]) and np.allclose(clear_to, hits)  # 0.05 m < range_min
    _, clear_to = scan_points(scan, sensor, clear_no_return=True)
    assert np.allclose(clear_to, [[1.0, 2.0], [-9.0, 1.0], [3.0, 1.0]])


def test_initial_covariance_is_diagonal():
    assert np.allclose(initial_covariance(0.5, 0.1), np.diag([0.25, 0.25, 0.01]))


def _overlay(obstacle_range: float = 0.0, static_tolerance: float = 0.0) -> tuple[ObstacleOverlay, list[np.ndarray]]:
    geometry = GridGeometry(40, 40, 0.1, Pose2D(0.0, 0.0, 0.0))
    costs = np.zeros(geometry.shape, dtype=np.uint8)
    costs[:, 0] = LETHAL_OBSTACLE  # a wall along x = 0
    costs[:, 1] = INSCRIBED_INFLATED_OBSTACLE
    costs[39, 39] = NO_INFORMATION
    calls: list[np.ndarray] = []

    def reinflate(lethal: np.ndarray) -> np.ndarray:
        calls.append(lethal.copy())
        out = np.where(lethal, LETHAL_OBSTACLE, 0).astype(np.uint8)
        out[:, 1:][lethal[:, :-1]] = np.maximum(out[:, 1:][lethal[:, :-1]], INSCRIBED_INFLATED_OBSTACLE)
        return out

    return ObstacleOverlay(Costmap(geometry, costs), reinflate, obstacle_range, static_tolerance), calls


def test_the_planning_costmap_adds_the_local_obstacles_the_static_map_lacks():
    overlay, calls = _overlay()
    local_geometry = GridGeometry(20, 20, 0.1, Pose2D(0.05, 0.05, 0.0))  # half a cell off the global grid
    local = np.zeros(local_geometry.shape, dtype=np.uint8)
    local[10, 0] = LETHAL_OBSTACLE  # the wall's copy in the window: one cell off, not new
    assert overlay.costmap(Costmap(local_geometry, local)) is overlay.static and calls == []
    local[10, 12] = LETHAL_OBSTACLE  # a box at (1.3, 1.1): new
    planned = overlay.costmap(Costmap(local_geometry, local))
    assert len(calls) == 1 and calls[0][:, 0].all() and calls[0].sum() == 41
    assert planned.cost_at(np.array([[1.3, 1.1]]))[0] == LETHAL_OBSTACLE
    assert planned.costs[39, 39] == NO_INFORMATION and planned.costs[5, 0] == LETHAL_OBSTACLE


def test_the_planning_costmap_adds_far_hits_within_range_and_not_near_the_walls():
    @dataclass
    class Seen:
        origin: tuple[float, float]
        points: np.ndarray

    overlay, calls = _overlay(obstacle_range=3.0, static_tolerance=0.25)
    empty_local = Costmap(GridGeometry(4, 4, 0.1, Pose2D(3.0, 3.0, 0.0)), np.zeros((4, 4), dtype=np.uint8))
    hits = np.array([[2.5, 1.0], [3.5, 1.0], [0.25, 2.0], [0.35, 2.0]])  # in range, too far, on the wall, beside it
    planned = overlay.costmap(empty_local, [Seen((0.5, 1.0), hits)])
    assert len(calls) == 1
    assert planned.cost_at(np.array([[2.5, 1.0]]))[0] == LETHAL_OBSTACLE  # 2.0 m from the sensor
    assert planned.cost_at(np.array([[3.5, 1.0]]))[0] == 0  # 3.0 m: beyond the range
    assert planned.cost_at(np.array([[0.35, 2.0]]))[0] == LETHAL_OBSTACLE  # 0.3 m from the wall: new
    assert calls[0].sum() == 40 + 2  # the wall and the two new hits (0.25 m from it is the wall itself)
    nothing_new = overlay.costmap(empty_local, [Seen((0.5, 1.0), np.array([[0.15, 3.0], [3.9, 3.9]]))])
    assert nothing_new is overlay.static
    off, _ = _overlay(obstacle_range=0.0)  # the obstacle layer off: the hits are not read
    assert off.costmap(empty_local, [Seen((0.5, 1.0), hits)]) is off.static


def test_a_path_that_clears_the_local_band_but_not_the_footprint_counts_as_blocked():
    # An obstacle 0.55 m beside the straight path to (4, 0): its cells are free of the local costmap's 0.5 m
    # inscribed band (none here: the fake has lethal cells only), but nearer than the robot's inscribed radius
    # less the tolerance (0.59 m), so the footprint would touch it.
    for clearance, blocked in ((0.59, True), (0.5, False), (0.0, False)):
        local = FakeLocalCostmap()
        local.add_obstacle(1.95, 0.55, 2.05, 0.65)
        planner, controller = FakePlanner(), FakeController()
        settings = MoveBaseConfig()
        move_base = MoveBase(planner, controller, local, settings, FOOTPRINT, 1.0, 3.2, 0.4, path_clearance=clearance)
        move_base.start(Pose2D(4.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
        assert move_base.step(0.0, Pose2D(0.0, 0.0, 0.0), (0.0, 0.0)).status == NavigationStatus.ACTIVE
        assert local.costmap().cost_at(move_base.path.points).max() == 0  # the path's own cells are free
        move_base.step(PERIOD, Pose2D(0.0, 0.0, 0.0), (0.0, 0.0))
        assert (PlanReason.BLOCKED_PATH in move_base.plan_reasons) == blocked, (clearance, move_base.plan_reasons)


@dataclass
class StagedPath:
    points: np.ndarray
    length: float
    staging_index: int | None
    end: Pose2D | None = None


def test_a_staged_plan_is_followed_to_the_staging_pose_with_the_goals_heading_then_straight_in_as_one_plan():
    staging, goal = Pose2D(3.0, 0.0, math.pi / 2), Pose2D(3.0, 2.0, math.pi / 2)

    def planner(start: Pose2D, _goal: Pose2D) -> StagedPath:
        first = densify(np.array([[start.x, start.y], [staging.x, staging.y]]), 0.5)
        second = densify(np.array([[staging.x, staging.y], [goal.x, goal.y]]), 0.5)
        return StagedPath(np.vstack([first, second[1:]]), 5.0, len(first) - 1)

    controller = FakeController()
    move_base = MoveBase(planner, controller, FakeLocalCostmap(), MoveBaseConfig(), FOOTPRINT, 1.0, 3.2, 0.4)
    move_base.start(goal, 0.0, Pose2D(0.0, 0.0, 0.0))
    run = drive(move_base, FakePlanner(), Pose2D(0.0, 0.0, 0.0), 60.0)
    assert move_base.status == NavigationStatus.SUCCEEDED and len(move_base.plans) == 1
    assert run.pose.distance_to(goal) < 0.1
    # The first leg went to the staging pose: the robot passed it before it drove in.
    assert controller.resets >= 2 and set(controller.goal_yaws) == {math.pi / 2}


def test_a_plan_ending_short_of_the_goal_succeeds_at_its_end():
    goal, end = Pose2D(3.0, 0.0, 0.0), Pose2D(2.5, 0.0, 0.0)

    def planner(start: Pose2D, _goal: Pose2D) -> StagedPath:
        return StagedPath(densify(np.array([[start.x, start.y], [end.x, end.y]]), 0.5), 2.5, None, end)

    move_base = MoveBase(planner, FakeController(), FakeLocalCostmap(), MoveBaseConfig(), FOOTPRINT, 1.0, 3.2, 0.4)
    move_base.start(goal, 0.0, Pose2D(0.0, 0.0, 0.0))
    run = drive(move_base, FakePlanner(), Pose2D(0.0, 0.0, 0.0), 30.0)
    assert move_base.status == NavigationStatus.SUCCEEDED and run.pose.distance_to(end) < 0.1


def test_controller_failures_between_valid_commands_are_replanned_a_bounded_number_of_times():
    controller = FakeController(invalid=lambda call: call > 10 and call % 2 == 0)  # every other cycle fails
    planner = FakePlanner()
    settings = MoveBaseConfig()
    unbounded = MoveBase(planner, controller, FakeLocalCostmap(), settings, FOOTPRINT, 1.0, 3.2, 0.4)
    unbounded.start(Pose2D(10.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    drive(unbounded, planner, Pose2D(0.0, 0.0, 0.0), 5.0)
    assert unbounded.plan_reasons.count(PlanReason.CONTROLLER_FAILED) > 50  # move_base's storm

    controller = FakeController(invalid=lambda call: call > 10 and call % 2 == 0)
    planner = FakePlanner()
    bounded = MoveBase(
        planner, controller, FakeLocalCostmap(), settings, FOOTPRINT, 1.0, 3.2, 0.4, max_controller_replans=5
    )
    bounded.start(Pose2D(10.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    drive(bounded, planner, Pose2D(0.0, 0.0, 0.0), 60.0)
    # Five replans, then the four recoveries, each followed by a plan, and the abort.
    assert (
        bounded.plan_reasons
        == (PlanReason.INITIAL,) + (PlanReason.CONTROLLER_FAILED,) * 5 + (PlanReason.AFTER_RECOVERY,) * 4
    )
    assert bounded.status == NavigationStatus.ABORTED and bounded.error == NavigationError.CONTROLLER_FAILED
    assert "failed 6 times" in bounded.message


def backing_run(local: FakeLocalCostmap) -> tuple[MoveBase, Run]:
    controller = FakeController(invalid=lambda call: True)
    back_up = BackUpSettings(distance=0.3, speed=0.05, timeout_s=15.0, check_step=0.05)
    move_base = MoveBase(FakePlanner(), controller, local, MoveBaseConfig(), FOOTPRINT, 1.0, 3.2, 0.4, back_up=back_up)
    move_base.start(Pose2D(5.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
    return move_base, drive(move_base, FakePlanner(), Pose2D(0.0, 0.0, 0.0), 300.0)


def test_the_back_up_recovery_follows_the_first_rotation_and_backs_away_from_what_blocks_the_turn():
    local = FakeLocalCostmap()
    local.keep_after_clear = True
    local.add_obstacle(0.85, -0.2, 1.0, 0.2)  # an object just ahead of the front edge: no turn, no way on
    move_base, run = backing_run(local)
    assert move_base.recoveries == (
        Recovery.CONSERVATIVE_RESET,
        Recovery.ROTATE,
        Recovery.BACK_UP,
        Recovery.AGGRESSIVE_RESET,
        Recovery.ROTATE,
    )
    assert move_base.status == NavigationStatus.ABORTED  # the fake controller never finds a valid command
    assert run.pose.x == pytest.approx(-0.3, abs=0.03) and run.pose.y == pytest.approx(0.0, abs=1e-6)
    assert all(linear >= -0.05 - 1e-9 for linear, _ in run.commands)


def test_the_back_up_recovery_stops_short_of_an_obstacle_behind():
    local = FakeLocalCostmap()
    local.keep_after_clear = True
    local.add_obstacle(0.85, -0.2, 1.0, 0.2)
    local.add_obstacle(-1.0, -0.2, -0.9, 0.2)  # 0.14 m behind the rear edge
    _, run = backing_run(local)
    assert -0.15 <= run.pose.x <= -0.05


def test_an_obstacle_under_the_footprint_at_the_plans_end_means_one_new_plan_per_end_pose():
    local = FakeLocalCostmap()
    local.add_obstacle(3.65, -0.1, 3.75, 0.1)  # under the goal's front edge (0.76 m ahead), 0.7 m off the path's end
    move_base, planner, _, _ = make(local=local)
    goal = Pose2D(3.0, 0.0, 0.0)
    move_base.start(goal, 0.0, Pose2D(0.0, 0.0, 0.0))
    drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 30.0)
    assert move_base.status == NavigationStatus.SUCCEEDED
    # Seen within the lookahead (2.5 m): one new plan; the fake planner ends at the same pose, so no more.
    assert move_base.plan_reasons == (PlanReason.INITIAL, PlanReason.BLOCKED_PATH)


def test_an_obstacle_the_last_turn_at_the_plans_end_would_sweep_into_means_a_new_plan():
    # The path arrives heading +x; the goal faces +y. Turning there swings the footprint's front-left corner
    # (1.03 m out) through the obstacle ahead-left, which the footprint at either heading alone misses.
    local = FakeLocalCostmap()
    local.add_obstacle(3.5, 0.8, 3.6, 0.9)
    move_base, planner, _, _ = make(local=local)
    goal = Pose2D(3.0, 0.0, math.pi / 2)
    outline = densify(np.vstack([FOOTPRINT, FOOTPRINT[:1]]), 0.1)
    assert footprint_clear(local.costmap(), goal, outline, [0.0, math.pi / 2])
    assert not footprint_clear(local.costmap(), goal, outline, np.linspace(0.0, math.pi / 2, 20))
    move_base.start(goal, 0.0, Pose2D(0.0, 0.0, 0.0))
    drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 30.0)
    assert move_base.plan_reasons[:2] == (PlanReason.INITIAL, PlanReason.BLOCKED_PATH)


def test_spent_recoveries_call_the_last_resort_once_and_a_way_out_it_opens_gets_one_more_plan():
    # The controller fails from its 11th cycle until the last resort opens a way out (the cameras' marks around
    # an enclosed start forgotten), then drives on to the goal.
    opened: list[tuple[Pose2D, Pose2D]] = []
    controller = FakeController(invalid=lambda call: call > 10 and not opened)
    move_base, planner, _, _ = make(controller=controller)
    move_base.last_resort = lambda pose, goal: opened.append((pose, goal)) is None
    goal = Pose2D(10.0, 0.0, 0.0)
    move_base.start(goal, 0.0, Pose2D(0.0, 0.0, 0.0))
    drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 300.0)
    assert move_base.status == NavigationStatus.SUCCEEDED
    assert len(opened) == 1 and opened[0][1] == goal
    assert move_base.plan_reasons[-1] == PlanReason.AFTER_RECOVERY


def test_a_last_resort_that_opens_nothing_or_was_used_leaves_the_abort_as_before():
    for answer in (False, True):
        calls: list[Pose2D] = []
        controller = FakeController(invalid=lambda call: call > 10)
        move_base, planner, _, _ = make(controller=controller)
        move_base.last_resort = lambda pose, goal, answer=answer, calls=calls: calls.append(pose) is None and answer
        move_base.start(Pose2D(10.0, 0.0, 0.0), 0.0, Pose2D(0.0, 0.0, 0.0))
        drive(move_base, planner, Pose2D(0.0, 0.0, 0.0), 300.0)
        assert move_base.status == NavigationStatus.ABORTED
        assert move_base.error == NavigationError.CONTROLLER_FAILED
        assert len(calls) == 1  # once per goal


def test_the_stack_tells_the_planner_what_a_goal_faces_before_it_starts_the_goal():
    stack, robot, _, _, _ = make_stack()
    told: list[str | None] = []
    stack.parts.expect_target = told.append
    stack.initialise(Pose2D(0.0, 0.0, 0.0))
    stack.start(Pose2D(5.0, 0.0, 0.0), "bin")
    stack.start(Pose2D(6.0, 0.0, 0.0))
    assert told == ["bin", None]
