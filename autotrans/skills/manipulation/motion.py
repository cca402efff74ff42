"""Collision-free arm motion against a :class:`CollisionScene`: joint moves, straight hand moves, timing.

``plan_motion`` first tries the straight segment in joint space, checked with FCL every
``MotionConfig.check_resolution`` radians (the largest joint step); when that collides it runs OMPL's
RRT-Connect (the planner MoveIt uses by default) over the six joints within ``ArmConfig``'s limits,
with the scene as OMPL's state validity checker and a motion validator that checks segments exactly
as the straight test does, then OMPL's path simplifier. ``plan_linear`` moves the hand along a
straight line in Cartesian space (the approach along the grasp axis, the lift): analytic IK at
closely spaced hand poses, each solution the one nearest the previous (so the move stays on the
start's IK branch), every step checked. "No collision-free motion" is an outcome
(:class:`MotionOutcome`), never an exception.

Timing: the path is resampled densely, a cubic spline through it is timed by TOPP-RA (``toppra``)
within the joint speed limits (scaled by ``velocity_scale``) and the acceleration limits, and the
result sampled every ``sample_period``. TOPP-RA was chosen over Ruckig because it times a given
geometric path, so the arm moves along the path that was checked; Ruckig's open-source edition only
plans from state to state (intermediate waypoints need its cloud service). Where the spline leaves
the checked polyline by more than a micro-radian (near the corners of a planned path) the samples are
checked for collision again; if one collides, each segment is timed on its own, from rest to rest,
which keeps to the polyline exactly.

Determinism: with the same scene, start, goal, configuration and ``rng`` state, ``plan_motion``
returns the same path and trajectory. OMPL's process-wide random seed is set from ``rng`` before the
planner and its samplers are made (``ompl.util.RNG.setSeed``), and the simplifier runs a fixed
number of rounds, not for a time. What is not fixed is the clock: RRT-Connect stops after
``planning_time_limit`` seconds of the planning thread's CPU time (other processes on the machine do
not shorten it; ten times that of wall time at most), so a search that ends near that limit on one
machine may end without a path on a slower one. ``planning_time`` is wall time and varies from run to run.
"""

from __future__ import annotations

import enum
import functools
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from autotrans.config import ArmConfig, MotionConfig
from autotrans.interfaces import JointTrajectory
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.manipulation.kinematics import base_to_arm, forward, inverse_many

#: Where a timed spline may leave the checked polyline (rad) before its samples are checked again.
_SPLINE_DEVIATION = 1e-6
# Waypoints nearer than this (rad, every joint) are one: TOPP-RA cannot time a segment of 1e-10 rad (a goal
# reached to rounding error), and 1e-6 rad lies far below any joint's resolution.
_SAME_POINT = 1e-6
# OMPL logs an error when its seed is set after its first random numbers; setting it before each plan
# still makes each plan repeatable in one process (the seeds of the generators made next follow from
# it), so that message is silenced around it.
_OMPL_SEED_MAX = 2**31 - 1
JOINTS = 6
#: TOPP-RA grid points along a straight joint segment.
_STRAIGHT_GRIDPOINTS = 50

#: RRT-Connect searches for ``planning_time_limit`` of CPU time, and at most this many times that of wall time.
_WALL_CAP_FACTOR = 10.0

# OMPL, TOPP-RA and scipy are imported where they are used: the command line lists the node types
# (importing this module) without paying for them.


def load_libraries() -> None:
    """Import OMPL, TOPP-RA and scipy's rotations now (about a second), so the first plan's time is the plan's."""
    import ompl.base  # noqa: F401
    import ompl.geometric  # noqa: F401
    import scipy.spatial.transform  # noqa: F401
    import toppra.algorithm  # noqa: F401


class MotionOutcome(enum.Enum):
    """How planning a motion ended."""

    PLANNED = "planned"
    START_IN_COLLISION = "start in collision"
    GOAL_IN_COLLISION = "goal in collision"
    NO_PATH = "no path"
    #: a straight hand move has no IK solution near the previous one at some pose along the line
    NO_IK = "no IK"


@dataclass(frozen=True)
class MotionPlan:
    """A planned arm motion, or why there is none.

    Attributes:
        outcome: PLANNED, or why not.
        path: (N, 6) joint waypoints from the start to the goal (only the start when not planned).
        trajectory: the timed path, densely sampled; None when not planned.
        planner: "straight", "rrt_connect" or "linear" (a straight hand move).
        planning_time: wall seconds spent, checks and timing included.
        reason: one line on what happened.
    """

    outcome: MotionOutcome
    path: np.ndarray
    trajectory: JointTrajectory | None
    planner: str
    planning_time: float
    reason: str

    @property
    def planned(self) -> bool:
        """Whether there is a trajectory to follow."""
        return self.outcome is MotionOutcome.PLANNED

    @property
    def duration(self) -> float:
        """The trajectory's duration (s); 0 without one."""
        return 0.0 if self.trajectory is None else float(self.trajectory.times[-1])


class SegmentChecker:
    """Collision checks of configurations and of straight joint segments, at one resolution.

    Args:
        scene: the collision scene.
        opening: the gripper opening (m) the checks assume.
        resolution: the largest joint step (rad) between checked configurations.
    """

    def __init__(self, scene: CollisionScene, opening: float, resolution: float) -> None:
        self.scene = scene
        self.opening = float(opening)
        self.resolution = float(resolution)
        self.checks = 0

    def free(self, q: np.ndarray) -> bool:
        """Whether configuration ``q`` is collision-free."""
        self.checks += 1
        return not self.scene.in_collision(q, self.opening)

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the straight joint segment a -> b is free, ``b`` included and ``a`` assumed free.

        The configurations are checked coarse to fine (halves, then quarters, ...), so a collision in
        the middle is found after few checks.
        """
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        steps = max(1, int(np.ceil(np.max(np.abs(b - a)) / self.resolution)))
        if not self.free(b):
            return False
        interior = np.arange(1, steps)
        # Lowest set bit first, largest first: the middle, then the quarters, and so on.
        order = interior[np.argsort(-(interior & -interior), kind="stable")]
        return all(self.free(a + (b - a) * (k / steps)) for k in order)

    def polyline_free(self, points: np.ndarray) -> bool:
        """Whether the polyline through ``points`` (its first point assumed free) is free."""
        return all(self.segment_free(points[i], points[i + 1]) for i in range(len(points) - 1))


def _limits(arm: ArmConfig) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(arm.joint_min, dtype=float), np.asarray(arm.joint_max, dtype=float)


def _within_limits(q: np.ndarray, arm: ArmConfig) -> bool:
    low, high = _limits(arm)
    return bool(np.all(q >= low - 1e-6) and np.all(q <= high + 1e-6))


def plan_motion(
    scene: CollisionScene,
    start: np.ndarray,
    goal: np.ndarray,
    opening: float,
    config: MotionConfig,
    arm: ArmConfig,
    rng: np.random.Generator,
) -> MotionPlan:
    """A collision-free joint motion from ``start`` to ``goal``: straight when free, else RRT-Connect.

    Args:
        scene: the collision scene (robot, basket, floor, optional bin and cloud).
        start: (6,) joint positions now (rad).
        goal: (6,) joint positions to reach (rad), within the joint limits.
        opening: gripper opening (m) assumed along the motion.
        config: resolution, planner time limit, simplification, timing limits.
        arm: joint limits and speed limits.
        rng: seeds OMPL's random numbers (one draw per call that reaches the planner).

    Returns:
        The plan; its outcome says why there is no trajectory when there is none.

    Raises:
        ValueError: when ``start`` or ``goal`` is not six finite values within the joint limits.
    """
    began = time.perf_counter()
    start = _joint_vector(start, "start", arm)
    goal = _joint_vector(goal, "goal", arm)
    checker = SegmentChecker(scene, opening, config.check_resolution)
    only_start = start.reshape(1, JOINTS)

    def failed(outcome: MotionOutcome, planner: str, reason: str) -> MotionPlan:
        return MotionPlan(outcome, only_start, None, planner, time.perf_counter() - began, reason)

    if not checker.free(start):
        return failed(
            MotionOutcome.START_IN_COLLISION, "straight", f"the start is in collision ({_pairs(scene, start, opening)})"
        )
    if not checker.free(goal):
        return failed(
            MotionOutcome.GOAL_IN_COLLISION, "straight", f"the goal is in collision ({_pairs(scene, goal, opening)})"
        )
    if checker.segment_free(start, goal):
        return _timed(np.stack([start, goal]), "straight", "straight joint move", began, config, arm, checker)
    planned = _rrt_connect(checker, start, goal, config, arm, rng)
    if planned is None:
        return failed(
            MotionOutcome.NO_PATH,
            "rrt_connect",
            f"RRT-Connect found no collision-free path in {config.planning_time_limit:g} s of CPU time "
            f"({checker.checks} checks)",
        )
    reason = f"RRT-Connect path of {len(planned)} waypoints"
    return _timed(planned, "rrt_connect", reason, began, config, arm, checker)


def _timed(
    path: np.ndarray,
    planner: str,
    reason: str,
    began: float,
    config: MotionConfig,
    arm: ArmConfig,
    checker: SegmentChecker,
) -> MotionPlan:
    """The PLANNED plan of a collision-free ``path``, timed; its planning time counts from ``began``."""
    trajectory = time_parametrize(path, config, arm, checker)
    elapsed = time.perf_counter() - began
    return MotionPlan(MotionOutcome.PLANNED, path, trajectory, planner, elapsed, f"{reason} ({checker.checks} checks)")


def _pairs(scene: CollisionScene, q: np.ndarray, opening: float) -> str:
    """The colliding body pairs at ``q``, as "a-b, c-d" for a message ("" when none)."""
    return ", ".join("-".join(pair) for pair in scene.colliding_pairs(q, opening))


def _joint_vector(q: np.ndarray, name: str, arm: ArmConfig) -> np.ndarray:
    vector = np.asarray(q, dtype=float).reshape(-1)
    if vector.shape != (JOINTS,) or not np.isfinite(vector).all():
        raise ValueError(f"{name} must be {JOINTS} finite joint positions, not {np.asarray(q).tolist()}")
    if not _within_limits(vector, arm):
        raise ValueError(f"{name} {np.round(vector, 3).tolist()} is outside the joint limits")
    return np.clip(vector, *_limits(arm))


@functools.cache
def _motion_validator_class() -> type:
    """OMPL's motion validator on :meth:`SegmentChecker.segment_free` (the straight test's resolution)."""
    import ompl.base as ob

    class FclMotionValidator(ob.MotionValidator):
        def __init__(self, si: Any, checker: SegmentChecker) -> None:
            super().__init__(si)
            self._checker = checker

        def checkMotion(self, s1: Any, s2: Any) -> bool:  # noqa: N802 (OMPL's name)
            return self._checker.segment_free(_state_vector(s1), _state_vector(s2))

    return FclMotionValidator


def _state_vector(state: Any) -> np.ndarray:
    return np.array([state[i] for i in range(JOINTS)])


def _seed_ompl(rng: np.random.Generator) -> None:
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(rng.integers(1, _OMPL_SEED_MAX)))
    finally:
        # OMPL's info and debug lines (a few per plan) would flood a run's output; warnings stay.
        ou.setLogLevel(ou.LOG_WARN)


def _rrt_connect(
    checker: SegmentChecker,
    start: np.ndarray,
    goal: np.ndarray,
    config: MotionConfig,
    arm: ArmConfig,
    rng: np.random.Generator,
) -> np.ndarray | None:
    """RRT-Connect's path (simplified when configured), or None when none was found in time."""
    import ompl.base as ob
    import ompl.geometric as og

    _seed_ompl(rng)
    space = ob.RealVectorStateSpace(JOINTS)
    bounds = ob.RealVectorBounds(JOINTS)
    low, high = _limits(arm)
    for i in range(JOINTS):
        bounds.setLow(i, float(low[i]))
        bounds.setHigh(i, float(high[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda state: checker.free(_state_vector(state)))
    validator = _motion_validator_class()(si, checker)
    si.setMotionValidator(validator)
    si.setup()
    start_state, goal_state = si.allocState(), si.allocState()
    for i in range(JOINTS):
        start_state[i] = float(start[i])
        goal_state[i] = float(goal[i])
    problem = ob.ProblemDefinition(si)
    problem.setStartAndGoalStates(start_state, goal_state)
    planner = og.RRTConnect(si)
    planner.setProblemDefinition(problem)
    planner.setup()
    # The search's budget is this thread's CPU time, not the wall clock's: on a machine shared with other
    # processes (a benchmark's workers, a CI runner) a wall-clock limit gave the search a fraction of its
    # checks, and a path found alone was not found there. The wall clock still caps it.
    limit = float(config.planning_time_limit)
    cpu_end = time.thread_time() + limit
    wall_end = time.perf_counter() + _WALL_CAP_FACTOR * limit
    status = planner.solve(
        ob.PlannerTerminationCondition(lambda: time.thread_time() > cpu_end or time.perf_counter() > wall_end)
    )
    if not problem.hasExactSolution() or "Exact" not in str(status):
        return None
    solution = problem.getSolutionPath()
    if config.simplify_path:
        # OMPL's vertex reduction and partial shortcuts, a bounded number of rounds each (not for a
        # time, so the result is repeatable); simplifyMax's B-spline smoothing costs ten times more checks.
        simplifier = og.PathSimplifier(si)
        simplifier.reduceVertices(solution)
        simplifier.partialShortcutPath(solution)
        simplifier.reduceVertices(solution)
    path = np.array([_state_vector(solution.getState(k)) for k in range(solution.getStateCount())])
    path[0], path[-1] = start, goal
    return path


# --------------------------------------------------------------------------------------------------
# Straight moves of the hand
# --------------------------------------------------------------------------------------------------


def line_poses(start: np.ndarray, targets: Sequence[np.ndarray], step: float) -> np.ndarray:
    """Flange poses along straight lines from ``start`` through each target, at most ``step`` apart.

    Positions move linearly, orientations by spherical interpolation. The start is left out.

    Args:
        start: the first pose (4x4).
        targets: the poses to pass through, in order (each 4x4).
        step: the largest distance between consecutive positions (m).

    Returns:
        (n, 4, 4) poses ending with the last target.
    """
    from scipy.spatial.transform import Rotation, Slerp

    poses: list[np.ndarray] = []
    here = np.asarray(start, dtype=float)
    for target in targets:
        target = np.asarray(target, dtype=float)
        distance = float(np.linalg.norm(target[:3, 3] - here[:3, 3]))
        angle = float(Rotation.from_matrix(here[:3, :3].T @ target[:3, :3]).magnitude())
        # A turn moves the hand's fingertips about 0.15 m per radian; space the steps by that too.
        count = max(1, int(np.ceil(max(distance, 0.15 * angle) / step)))
        fractions = np.arange(1, count + 1) / count
        rotations = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([here[:3, :3], target[:3, :3]])))(fractions)
        block = np.tile(np.eye(4), (count, 1, 1))
        block[:, :3, :3] = rotations.as_matrix()
        block[:, :3, 3] = here[:3, 3] + fractions[:, None] * (target[:3, 3] - here[:3, 3])
        poses.extend(block)
        here = target
    return np.array(poses).reshape(-1, 4, 4)


@dataclass(frozen=True)
class LinePath:
    """The joint path of a straight hand move, checked for collision but not timed, or why there is none.

    Attributes:
        outcome: PLANNED, or why not.
        path: (N, 6) joint positions from the start to the end of the line (only the start when not planned).
        reason: one line on what happened.
        checks: configurations checked for collision.
    """

    outcome: MotionOutcome
    path: np.ndarray
    reason: str
    checks: int


def linear_path(
    scene: CollisionScene,
    start: np.ndarray,
    flange_poses: Sequence[np.ndarray],
    opening: float,
    config: MotionConfig,
    arm: ArmConfig,
    q6_hint: float = 0.0,
) -> LinePath:
    """The checked joint path of a straight move of the hand from where ``start`` puts it through ``flange_poses``.

    What :func:`plan_linear` follows, without the timing: grasp selection checks an approach with it.
    IK is solved at hand poses at most ``cartesian_step`` apart along the lines; at each, the
    solution nearest the previous configuration is taken, and the move fails (NO_IK) where there is
    none within the limits or the nearest one turns a joint more than ``max_joint_jump``. Every
    configuration and the joint segments between them are checked for collision.

    Args:
        scene: the collision scene.
        start: (6,) joint positions now (rad).
        flange_poses: flange poses (4x4, robot base frame) the hand moves through in straight lines.
        opening: gripper opening (m) assumed along the move.
        config: the Cartesian step, the joint jump bound, the collision resolution.
        arm: DH parameters, limits and the mount.
        q6_hint: q6 at the wrist singularity, where it is free.

    Returns:
        The path; NO_IK, START_IN_COLLISION or GOAL_IN_COLLISION / NO_PATH (a collision on the way, the
        last when it is at the end) when there is no such move.
    """
    start = _joint_vector(start, "start", arm)
    mount = base_to_arm(arm)
    to_arm = np.linalg.inv(mount)
    start_flange = mount @ forward(start, arm)
    poses = line_poses(start_flange, list(flange_poses), config.cartesian_step)
    checker = SegmentChecker(scene, opening, config.check_resolution)
    only_start = start.reshape(1, JOINTS)

    def failed(outcome: MotionOutcome, reason: str) -> LinePath:
        return LinePath(outcome, only_start, reason, checker.checks)

    if not checker.free(start):
        return failed(MotionOutcome.START_IN_COLLISION, f"the start is in collision ({_pairs(scene, start, opening)})")
    solutions, valid = inverse_many(to_arm @ poses, arm, q6_hint=q6_hint)
    path = [start]
    travelled = np.linalg.norm(poses[:, :3, 3] - start_flange[:3, 3], axis=1)
    for k in range(len(poses)):
        previous = path[-1]
        candidates = solutions[k][valid[k]]
        if len(candidates) == 0:
            return failed(MotionOutcome.NO_IK, f"no IK solution {travelled[k] * 100:.1f} cm along the move")
        # Each angle as the representative (mod 2 pi) nearest the previous one.
        candidates = previous + np.mod(candidates - previous + np.pi, 2.0 * np.pi) - np.pi
        jumps = np.max(np.abs(candidates - previous), axis=1)
        best = int(np.argmin(jumps))
        if jumps[best] > config.max_joint_jump:
            return failed(
                MotionOutcome.NO_IK,
                f"the nearest IK solution {travelled[k] * 100:.1f} cm along the move turns a joint by "
                f"{jumps[best]:.2f} rad (bound {config.max_joint_jump:g})",
            )
        if not _within_limits(candidates[best], arm):
            low, high = _limits(arm)
            joint = int(np.argmax(np.maximum(low - candidates[best], candidates[best] - high))) + 1
            return failed(
                MotionOutcome.NO_IK,
                f"the nearest IK solution {travelled[k] * 100:.1f} cm along the move takes joint {joint} "
                f"past its limit ({candidates[best][joint - 1]:.3f} rad)",
            )
        path.append(candidates[best])
    points = np.array(path)
    for k in range(1, len(points)):
        if not checker.segment_free(points[k - 1], points[k]):
            at = travelled[k - 1] * 100
            last = k == len(points) - 1
            outcome = MotionOutcome.GOAL_IN_COLLISION if last else MotionOutcome.NO_PATH
            pairs = _pairs(scene, points[k], opening) or "between two poses"
            return failed(outcome, f"collision {at:.1f} cm along the move ({pairs})")
    reason = f"straight hand move of {travelled[-1] * 100:.1f} cm in {len(poses)} steps"
    return LinePath(MotionOutcome.PLANNED, points, reason, checker.checks)


def plan_linear(
    scene: CollisionScene,
    start: np.ndarray,
    flange_poses: Sequence[np.ndarray],
    opening: float,
    config: MotionConfig,
    arm: ArmConfig,
    q6_hint: float = 0.0,
) -> MotionPlan:
    """A straight move of the hand (flange) from where ``start`` puts it through ``flange_poses``, timed.

    The path is :func:`linear_path`'s. To leave the cloud out (the lift, with the object in the hand),
    pass a scene that has none.

    Args:
        scene: the collision scene.
        start: (6,) joint positions now (rad).
        flange_poses: flange poses (4x4, robot base frame) the hand moves through in straight lines.
        opening: gripper opening (m) assumed along the move.
        config: the Cartesian step, the joint jump bound, the collision resolution, timing limits.
        arm: DH parameters, limits and the mount.
        q6_hint: q6 at the wrist singularity, where it is free.

    Returns:
        The plan ("linear"); NO_IK, START_IN_COLLISION or GOAL_IN_COLLISION / NO_PATH (a collision on
        the way, the last when it is at the end) when there is no such move.
    """
    began = time.perf_counter()
    line = linear_path(scene, start, flange_poses, opening, config, arm, q6_hint)
    if line.outcome is not MotionOutcome.PLANNED:
        return MotionPlan(line.outcome, line.path, None, "linear", time.perf_counter() - began, line.reason)
    checker = SegmentChecker(scene, opening, config.check_resolution)
    checker.checks = line.checks
    return _timed(line.path, "linear", line.reason, began, config, arm, checker)


# --------------------------------------------------------------------------------------------------
# Timing
# --------------------------------------------------------------------------------------------------


def resample(path: np.ndarray, spacing: float) -> np.ndarray:
    """The polyline through ``path`` with points added so no joint moves more than ``spacing`` between two.

    Repeated consecutive points are dropped. The original points are kept.
    """
    path = np.asarray(path, dtype=float).reshape(-1, JOINTS)
    keep = np.concatenate([[True], np.max(np.abs(np.diff(path, axis=0)), axis=1) > _SAME_POINT])
    path = path[keep]
    points = [path[0]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        count = max(1, int(np.ceil(np.max(np.abs(b - a)) / spacing)))
        points.extend(a + (b - a) * (np.arange(1, count + 1)[:, None] / count))
    return np.array(points)


def _limits_for_timing(config: MotionConfig, arm: ArmConfig) -> tuple[np.ndarray, np.ndarray]:
    velocity = config.velocity_scale * np.asarray(arm.max_velocity, dtype=float)
    acceleration = np.asarray(config.max_acceleration, dtype=float)
    if velocity.shape != (JOINTS,) or acceleration.shape != (JOINTS,):
        raise ValueError("speed and acceleration limits need one value per joint")
    return velocity, acceleration


def _toppra(points: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray, straight: bool = False) -> Any:
    """TOPP-RA's time-optimal trajectory along the cubic spline through ``points``, rest to rest (None if none)."""
    import toppra
    import toppra.algorithm
    import toppra.constraint

    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    path = toppra.SplineInterpolator(arc, points)
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.stack([-velocity, velocity], axis=1)),
        toppra.constraint.JointAccelerationConstraint(
            np.stack([-acceleration, acceleration], axis=1),
            discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
        ),
    ]
    # Enough grid points that the constraints hold between them around the corners of long paths; on a
    # straight line (the spline is that line) the limits are the same all along, and few points do.
    count = _STRAIGHT_GRIDPOINTS if straight else max(100, min(1000, 4 * len(points)))
    gridpoints = np.linspace(0.0, arc[-1], count)
    algorithm = toppra.algorithm.TOPPRA(constraints, path, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel")
    return algorithm.compute_trajectory(0.0, 0.0)


def _sample(trajectory: Any, duration: float, period: float) -> tuple[np.ndarray, np.ndarray]:
    times = np.arange(period, duration, period)
    times = np.append(times[times < duration - 1e-9], duration)
    return times, np.asarray(trajectory(times), dtype=float).reshape(len(times), JOINTS)


def time_parametrize(
    path: np.ndarray, config: MotionConfig, arm: ArmConfig, checker: SegmentChecker | None = None
) -> JointTrajectory:
    """Time a joint path within the speed and acceleration limits; samples every ``sample_period``.

    Args:
        path: (N, 6) waypoints; the trajectory starts and ends at rest on the first and last.
        config: the acceleration limits, the speed scale, the resampling spacing, the sample period.
        arm: the joint speed limits.
        checker: when given, samples where the spline leaves the polyline are checked for collision,
            and a collision makes each segment be timed on its own (rest to rest, on the polyline).

    Returns:
        Samples at ``sample_period``, ``sample_period * 2``, ... and the end (times from the start);
        a path that does not move gives one sample, at ``sample_period``.
    """
    velocity, acceleration = _limits_for_timing(config, arm)
    points = resample(path, config.spline_spacing)
    if len(points) == 1:
        return JointTrajectory(np.array([config.sample_period]), points)
    trajectory = _toppra(points, velocity, acceleration, straight=len(resample(path, np.inf)) == 2)
    if trajectory is not None:
        times, positions = _sample(trajectory, float(trajectory.duration), config.sample_period)
        if checker is None or _stays_on_checked_path(positions, points, checker):
            return JointTrajectory(times, positions)
    return _rest_to_rest(np.asarray(path, dtype=float), config, velocity, acceleration)


def _stays_on_checked_path(positions: np.ndarray, points: np.ndarray, checker: SegmentChecker) -> bool:
    """Whether the sampled trajectory is collision-free where it leaves the checked polyline."""
    deviation = _distance_to_polyline(positions, points)
    off = np.flatnonzero(deviation > _SPLINE_DEVIATION)
    if len(off) == 0:
        return True
    samples = np.vstack([points[:1], positions])
    segments = sorted({int(i) for i in off} | {int(i) + 1 for i in off if i + 1 < len(positions)})
    return all(checker.segment_free(samples[i], samples[i + 1]) for i in segments)


def _distance_to_polyline(queries: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Joint-space distance of each query to the nearest segment of the polyline through ``points``."""
    a, b = points[:-1], points[1:]
    d = b - a
    length2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
    best = np.full(len(queries), np.inf)
    for start in range(0, len(a), 256):  # chunks keep the (queries x segments x 6) array small
        sa, sd, sl = a[start : start + 256], d[start : start + 256], length2[start : start + 256]
        rel = queries[:, None, :] - sa[None]
        t = np.clip(np.einsum("qsj,sj->qs", rel, sd) / sl, 0.0, 1.0)
        gap = np.linalg.norm(rel - t[..., None] * sd[None], axis=2)
        best = np.minimum(best, gap.min(axis=1))
    return best


def _rest_to_rest(
    path: np.ndarray, config: MotionConfig, velocity: np.ndarray, acceleration: np.ndarray
) -> JointTrajectory:
    """Each segment of the polyline timed by TOPP-RA on its own, stopping at every waypoint."""
    keep = np.concatenate([[True], np.max(np.abs(np.diff(path, axis=0)), axis=1) > _SAME_POINT])
    path = path[keep]
    if len(path) == 1:
        return JointTrajectory(np.array([config.sample_period]), path)
    all_times: list[np.ndarray] = []
    all_positions: list[np.ndarray] = []
    offset = 0.0
    for a, b in zip(path[:-1], path[1:], strict=True):
        segment = _toppra(np.stack([a, b]), velocity, acceleration, straight=True)
        if segment is None:
            raise RuntimeError(f"TOPP-RA could not time a straight segment from {a.tolist()} to {b.tolist()}")
        times, positions = _sample(segment, float(segment.duration), config.sample_period)
        all_times.append(offset + times)
        all_positions.append(positions)
        offset += float(segment.duration)
    return JointTrajectory(np.concatenate(all_times), np.vstack(all_positions))
