"""UR10 forward and analytic inverse kinematics on the standard DH parameters, vectorised with numpy.

Frames: the DH base frame 0 is the arm's own base (z up the first joint axis); the tool flange is DH
frame 6, whose z axis is the tool axis. ``base_to_arm`` places frame 0 in the robot base frame from
``ArmConfig.mount_xyz`` / ``mount_yaw``, so ``base_to_arm(arm) @ forward(q)`` is the flange in the
robot base frame.

Inverse kinematics returns one solution per branch, eight branches in a fixed order:
``branch = 4 * shoulder + 2 * wrist + elbow`` where ``shoulder`` picks one of the two q1 roots,
``wrist`` the sign of sin q5 (0: positive) and ``elbow`` the sign of q3 (0: positive). Callers may rely
on the branch index, e.g. to keep a pre-grasp and a grasp configuration on the same branch.

The solver is written here rather than taken from a package because the project's dependency list
has no UR kinematics package, and the one on PyPI returns no solution at the wrist singularity.
"""

from __future__ import annotations

import numpy as np

from autotrans.config import ArmConfig

#: Number of IK branches (2 shoulder x 2 wrist x 2 elbow).
N_BRANCHES = 8

# |sin q5| below this is treated as the wrist singularity (joint 4 and 6 axes aligned, q6 free).
# Treating it so moves the pose by about |sin q5|; above it, q6 from atan2 stays exact in the pose
# (its angle error ~1e-16 / |sin q5| is taken up by q4), so 1e-10 keeps every solution within 1e-9.
_SINGULAR_SIN_Q5 = 1e-10
# Tolerances for roots that fall just outside [-1, 1] by rounding (stretched arm, wrist centre on
# the shoulder-offset cylinder). Their effect on the pose is below 1e-9 m.
_ROOT_TOLERANCE = 1e-9
# Joint limits are stored rounded to 6 decimals; accept angles that far outside them.
_LIMIT_TOLERANCE = 1e-6

_TWO_PI = 2.0 * np.pi


def _dh_table(arm: ArmConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    d = np.array([arm.d1, 0.0, 0.0, arm.d4, arm.d5, arm.d6])
    a = np.array([0.0, arm.a2, arm.a3, 0.0, 0.0, 0.0])
    alpha = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])
    return d, a, alpha


def joint_transforms(q: np.ndarray, arm: ArmConfig | None = None) -> np.ndarray:
    """The six standard-DH joint transforms ``T_{i-1,i}`` for joint positions ``q``.

    Args:
        q: joint positions (rad), shape (..., 6).
        arm: the arm's DH parameters; the UR10 defaults when None.

    Returns:
        Array of shape (..., 6, 4, 4).
    """
    arm = arm or ArmConfig()
    d, a, alpha = _dh_table(arm)
    q = np.asarray(q, dtype=float)
    ct, st = np.cos(q), np.sin(q)
    ca, sa = np.cos(alpha), np.sin(alpha)
    out = np.zeros(q.shape + (4, 4))
    out[..., 0, 0] = ct
    out[..., 0, 1] = -st * ca
    out[..., 0, 2] = st * sa
    out[..., 0, 3] = a * ct
    out[..., 1, 0] = st
    out[..., 1, 1] = ct * ca
    out[..., 1, 2] = -ct * sa
    out[..., 1, 3] = a * st
    out[..., 2, 1] = sa
    out[..., 2, 2] = ca
    out[..., 2, 3] = d
    out[..., 3, 3] = 1.0
    return out


def link_frames(q: np.ndarray, arm: ArmConfig | None = None) -> np.ndarray:
    """Poses of DH frames 0 to 6 in the DH base frame.

    Args:
        q: joint positions (rad), shape (..., 6).
        arm: the arm's DH parameters; the UR10 defaults when None.

    Returns:
        Array of shape (..., 7, 4, 4); index 0 is the identity, index 6 the tool flange.
    """
    joints = joint_transforms(q, arm)
    frames = np.empty(joints.shape[:-3] + (7, 4, 4))
    frames[..., 0, :, :] = np.eye(4)
    for i in range(6):
        frames[..., i + 1, :, :] = frames[..., i, :, :] @ joints[..., i, :, :]
    return frames


def forward(q: np.ndarray, arm: ArmConfig | None = None) -> np.ndarray:
    """Pose of the tool flange (DH frame 6) in the DH base frame.

    Args:
        q: joint positions (rad), shape (6,) or (n, 6).
        arm: the arm's DH parameters; the UR10 defaults when None.

    Returns:
        A 4x4 homogeneous pose, or (n, 4, 4) for a batch.
    """
    joints = joint_transforms(q, arm)
    pose = joints[..., 0, :, :]
    for i in range(1, 6):
        pose = pose @ joints[..., i, :, :]
    return pose


def wrap_to_limits(
    q: np.ndarray, arm: ArmConfig | None = None, q_ref: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Choose, per joint, the angle equal to q modulo 2 pi that lies within the limits nearest ``q_ref``.

    With limits at least 2 pi wide (the UR10's) such an angle always exists; it is one of q, q +- 2 pi.

    Args:
        q: joint positions (rad), shape (..., 6).
        arm: the joint limits; the UR10 defaults when None.
        q_ref: reference positions broadcastable to ``q`` (zeros when None).

    Returns:
        The wrapped positions (same shape as ``q``) and a mask of shape ``q.shape[:-1]`` that is False
        where some joint has no value within its limits.
    """
    arm = arm or ArmConfig()
    q = np.asarray(q, dtype=float)
    lo = np.asarray(arm.joint_min) - _LIMIT_TOLERANCE
    hi = np.asarray(arm.joint_max) + _LIMIT_TOLERANCE
    if q_ref is None:
        wrapped = np.mod(q + np.pi, _TWO_PI) - np.pi
    else:
        ref = np.asarray(q_ref, dtype=float)
        wrapped = np.mod(q - ref + np.pi, _TWO_PI) - np.pi
        wrapped += ref
    # The representative nearest the reference; where it leaves the limits, the next nearest one
    # (2 pi the other way) is the nearest one inside them, if any.
    wrapped -= np.where(wrapped > hi, _TWO_PI, 0.0)
    wrapped += np.where(wrapped < lo, _TWO_PI, 0.0)
    ok = np.asarray(((wrapped >= lo) & (wrapped <= hi)).all(axis=-1))
    return wrapped, ok


def _singular_q6(
    p05: np.ndarray, x6: np.ndarray, y6: np.ndarray, s1: np.ndarray, c1: np.ndarray, arm: ArmConfig, q6_hint: float
) -> np.ndarray:
    """q6 at the wrist singularity: the hint, or the nearest value that the elbow can still reach.

    With sin q5 = 0, q6 only turns frame 4's origin on a circle of radius d5 about the wrist-2 centre,
    in the arm's plane; for some hints (a stretched or folded arm) that point leaves the elbow's reach.
    Returns an (n, 2) array, one value per shoulder root.
    """

    # Planar coordinates in the arm's plane, basis x1 = (c1, s1, 0), y1 = (0, 0, 1).
    def planar(v: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return c1 * v[:, None, 0] + s1 * v[:, None, 1], np.broadcast_to(z[:, None], c1.shape)

    px, py = planar(p05, p05[:, 2] - arm.d1)
    x6x, x6y = planar(x6, x6[:, 2])
    y6x, y6y = planar(y6, y6[:, 2])
    # z4 = -sin q6 x6 - cos q6 y6 points at theta0 + sigma * q6 in the plane.
    theta0 = np.arctan2(-y6y, -y6x)
    sigma = np.where(y6x * x6y - y6y * x6x >= 0.0, 1.0, -1.0)
    rho = np.hypot(px, py)
    phi = np.arctan2(py, px)
    reach_max = abs(arm.a2) + abs(arm.a3)
    reach_min = abs(abs(arm.a2) - abs(arm.a3))
    # Frame 4 sits at p05 - d5 z4: its distance from the shoulder is within reach when
    # cos(theta - phi) lies in [low, high].
    with np.errstate(divide="ignore", invalid="ignore"):
        low = (rho**2 + arm.d5**2 - reach_max**2) / (2.0 * arm.d5 * rho)
        high = (rho**2 + arm.d5**2 - reach_min**2) / (2.0 * arm.d5 * rho)
    gap_min = np.arccos(np.clip(high, -1.0, 1.0))
    gap_max = np.arccos(np.clip(low, -1.0, 1.0))
    wanted = np.mod(theta0 + sigma * q6_hint - phi + np.pi, _TWO_PI) - np.pi
    side = np.where(wanted >= 0.0, 1.0, -1.0)
    gap = np.clip(np.abs(wanted), gap_min, gap_max)
    reachable = (low <= 1.0) & (high >= -1.0) & np.isfinite(rho) & (rho > 0.0)
    return np.where(reachable, sigma * (phi + side * gap - theta0), q6_hint)


def inverse_many(
    poses: np.ndarray, arm: ArmConfig | None = None, q6_hint: float = 0.0, q_ref: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Every IK solution of many flange poses at once (no Python loop over poses).

    Args:
        poses: flange poses in the DH base frame, shape (n, 4, 4).
        arm: the arm's DH parameters and limits; the UR10 defaults when None.
        q6_hint: the value given to q6 at the wrist singularity (sin q5 = 0), where q6 is free and
            q4 takes up the rest of the rotation.
        q_ref: reference joint positions, shape (6,), (n, 6) or (n, 8, 6); each angle is wrapped
            into the joint limits as the value among q, q +- 2 pi nearest its reference (zeros when None).

    Returns:
        ``(solutions, valid)``: solutions of shape (n, 8, 6) by branch (see the module docstring) and
        a boolean mask (n, 8) that is True where the branch reaches the pose within the joint limits.
        Invalid rows hold NaN.
    """
    arm = arm or ArmConfig()
    poses = np.asarray(poses, dtype=float).reshape(-1, 4, 4)
    n = poses.shape[0]
    d1, a2, a3, d4, d5, d6 = arm.d1, arm.a2, arm.a3, arm.d4, arm.d5, arm.d6
    x6, y6, z6, p = poses[:, :3, 0], poses[:, :3, 1], poses[:, :3, 2], poses[:, :3, 3]

    # q1: the wrist-2 centre p05 lies at lateral distance d4 from the arm's plane,
    # i.e. p05 . z1 = d4 with z1 = (sin q1, -cos q1, 0).
    p05 = p - d6 * z6
    radius = np.hypot(p05[:, 0], p05[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = d4 / radius
    shoulder_ok = ratio <= 1.0 + _ROOT_TOLERANCE
    offset = np.arcsin(np.clip(ratio, -1.0, 1.0))
    psi = np.arctan2(p05[:, 1], p05[:, 0])
    q1 = np.stack([psi + offset, psi + np.pi - offset], axis=1)  # (n, 2)
    s1, c1 = np.sin(q1), np.cos(q1)

    # q5, q6: z1 seen in the flange frame is (cos q6 sin q5, -sin q6 sin q5, cos q5).
    def along_z1(v: np.ndarray) -> np.ndarray:
        return v[:, None, 0] * s1 - v[:, None, 1] * c1

    ax, ay, az = along_z1(x6), along_z1(y6), along_z1(z6)  # (n, 2)
    sin5 = np.hypot(ax, ay)
    q5_pos = np.arctan2(sin5, az)
    q5 = np.stack([q5_pos, -q5_pos], axis=2)  # (n, 2, 2)
    sign = np.array([1.0, -1.0])
    singular = sin5 < _SINGULAR_SIN_Q5
    q6 = np.arctan2(-ay[..., None] * sign, ax[..., None] * sign)
    if singular.any():
        q6 = np.where(singular[..., None], _singular_q6(p05, x6, y6, s1, c1, arm, q6_hint)[..., None], q6)
    s5, c5 = np.sin(q5), np.cos(q5)
    s6, c6 = np.sin(q6), np.cos(q6)

    # Frame 4 from the flange: x4 = c5 c6 x6 - c5 s6 y6 - s5 z6, z4 = -s6 x6 - c6 y6,
    # origin p04 = p05 - d5 z4.
    def bcast(v: np.ndarray) -> np.ndarray:
        return v[:, None, None, :]

    x4 = (c5 * c6)[..., None] * bcast(x6) - (c5 * s6)[..., None] * bcast(y6) - s5[..., None] * bcast(z6)
    z4 = -s6[..., None] * bcast(x6) - c6[..., None] * bcast(y6)
    p04 = bcast(p05) - d5 * z4  # (n, 2, 2, 3)

    # Planar 3R in the arm's plane (frame 1: x1 = (c1, s1, 0), y1 = (0, 0, 1)).
    c1b, s1b = c1[:, :, None], s1[:, :, None]
    px = c1b * p04[..., 0] + s1b * p04[..., 1]
    py = p04[..., 2] - d1
    cos3 = (px * px + py * py - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
    elbow_ok = np.abs(cos3) <= 1.0 + _ROOT_TOLERANCE
    q3_pos = np.arccos(np.clip(cos3, -1.0, 1.0))
    q3 = np.stack([q3_pos, -q3_pos], axis=3)  # (n, 2, 2, 2)
    s3, c3 = np.sin(q3), np.cos(q3)
    q2 = np.arctan2(py, px)[..., None] - np.arctan2(a3 * s3, a2 + a3 * c3)
    q234 = np.arctan2(x4[..., 2], c1b * x4[..., 0] + s1b * x4[..., 1])
    q4 = q234[..., None] - q2 - q3

    shape = (n, 2, 2, 2)
    raw = np.stack(
        [
            np.broadcast_to(q1[:, :, None, None], shape),
            q2,
            q3,
            q4,
            np.broadcast_to(q5[..., None], shape),
            np.broadcast_to(q6[..., None], shape),
        ],
        axis=-1,
    ).reshape(n, N_BRANCHES, 6)
    reach = np.broadcast_to(shoulder_ok[:, None, None, None] & elbow_ok[..., None], shape).reshape(n, N_BRANCHES)

    if q_ref is not None:
        q_ref = np.asarray(q_ref, dtype=float)
        if q_ref.ndim == 2:
            q_ref = q_ref[:, None, :]
    solutions, in_limits = wrap_to_limits(raw, arm, q_ref)
    valid = reach & in_limits & np.isfinite(solutions).all(axis=-1)
    solutions[~valid] = np.nan
    return solutions, valid


def inverse(
    pose: np.ndarray, arm: ArmConfig | None = None, q6_hint: float = 0.0, q_ref: np.ndarray | None = None
) -> np.ndarray:
    """Every distinct IK solution of one flange pose.

    Args:
        pose: the flange pose (4x4) in the DH base frame.
        arm: the arm's DH parameters and limits; the UR10 defaults when None.
        q6_hint: q6 at the wrist singularity (sin q5 = 0), where it is free.
        q_ref: reference joint positions (6,) used to choose among q, q +- 2 pi within the limits.

    Returns:
        An (k, 6) array, k <= 8, in branch order; (0, 6) when the pose is out of reach. Branches that
        coincide (at singularities) are returned once.
    """
    solutions, valid = inverse_many(np.asarray(pose, dtype=float)[None], arm, q6_hint, q_ref)
    found = solutions[0][valid[0]]
    distinct: list[np.ndarray] = []
    for q in found:
        if not any(np.max(np.abs(q - other)) < 1e-9 for other in distinct):
            distinct.append(q)
    return np.array(distinct).reshape(-1, 6)


def base_to_arm(arm: ArmConfig) -> np.ndarray:
    """Pose of the arm's DH base frame in the robot base frame (from ``mount_xyz`` and ``mount_yaw``).

    Args:
        arm: the arm section with the mount.

    Returns:
        A 4x4 homogeneous transform ``T_base_arm``.
    """
    c, s = np.cos(arm.mount_yaw), np.sin(arm.mount_yaw)
    transform = np.eye(4)
    transform[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    transform[:3, 3] = arm.mount_xyz
    return transform


def flange_from_grasp(grasp_pose: np.ndarray, palm_offset: float) -> np.ndarray:
    """Flange pose that puts the hand base at a grasp.

    The grasp's rotation columns are (approach, closing, hand axis); the flange gets z6 = approach,
    y6 = closing, x6 = y6 x z6, and its origin ``palm_offset`` behind the hand base along the approach.

    Args:
        grasp_pose: grasp pose(s), shape (4, 4) or (n, 4, 4), in any frame.
        palm_offset: distance from the flange to the hand base along the tool axis (m).

    Returns:
        The flange pose(s) in the same frame and shape.
    """
    grasp_pose = np.asarray(grasp_pose, dtype=float)
    approach = grasp_pose[..., :3, 0]
    closing = grasp_pose[..., :3, 1]
    flange = np.zeros_like(grasp_pose)
    flange[..., :3, 0] = np.cross(closing, approach)
    flange[..., :3, 1] = closing
    flange[..., :3, 2] = approach
    flange[..., :3, 3] = grasp_pose[..., :3, 3] - palm_offset * approach
    flange[..., 3, 3] = 1.0
    return flange


def back_off(flange_pose: np.ndarray, distance: float) -> np.ndarray:
    """The pre-grasp: a flange pose moved ``distance`` back along its own tool axis (-z6, against the approach).

    Args:
        flange_pose: flange pose(s), shape (4, 4) or (n, 4, 4).
        distance: how far to back off (m).

    Returns:
        The backed-off pose(s), same shape.
    """
    pose = np.array(flange_pose, dtype=float, copy=True)
    pose[..., :3, 3] -= distance * pose[..., :3, 2]
    return pose
