import itertools

import numpy as np
import pytest

from autotrans.config import ArmConfig
from autotrans.skills.manipulation import kinematics as kin

ARM = ArmConfig()


def angle_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest joint difference modulo 2 pi."""
    return np.abs(np.mod(a - b + np.pi, 2 * np.pi) - np.pi).max(axis=-1)


@pytest.mark.parametrize(
    ("q", "p"),
    [
        ([0, 0, 0, 0, 0, 0], (-1.18430, -0.25614, 0.01160)),
        ([0, 0, 1, 0, 1, 0], (-0.86578, -0.21376, -0.48207)),
        ([0, -np.pi / 2, 0, -np.pi / 2, 0, 0], (0.0, -0.25614, 1.42730)),
        ([0.3, -1.2, 1.5, -1.9, -1.57, 0.4], (-0.79877, -0.41877, 0.43980)),
        ([0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0], (-0.6880, -0.1639, 0.6471)),
    ],
)
def test_forward_matches_reference_table(q, p):
    pose = kin.forward(np.array(q, dtype=float))
    assert pose.shape == (4, 4)
    np.testing.assert_allclose(pose[:3, 3], p, atol=6e-5)
    np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-12)


def test_forward_at_zero_is_the_closed_form():
    pose = kin.forward(np.zeros(6))
    expected = (ARM.a2 + ARM.a3, -(ARM.d4 + ARM.d6), ARM.d1 - ARM.d5)
    np.testing.assert_allclose(pose[:3, 3], expected, atol=1e-12)


def test_tool_down_orientation():
    pose = kin.forward(np.array([0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0]))
    np.testing.assert_allclose(pose[:3, :3], [[0, 1, 0], [1, 0, 0], [0, 0, -1]], atol=1e-12)


def test_forward_batched_equals_single():
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (20, 6))
    batch = kin.forward(q)
    assert batch.shape == (20, 4, 4)
    for i in range(20):
        np.testing.assert_allclose(batch[i], kin.forward(q[i]), atol=1e-15)
    frames = kin.link_frames(q)
    np.testing.assert_allclose(frames[:, 6], batch, atol=1e-14)


def check_round_trip(q: np.ndarray, q6_hint: np.ndarray | float = 0.0) -> None:
    poses = kin.forward(q)
    if np.ndim(q6_hint) == 0:
        solutions, valid = kin.inverse_many(poses, q6_hint=float(q6_hint))
    else:
        solutions, valid = np.empty((len(q), 8, 6)), np.empty((len(q), 8), dtype=bool)
        for hint in np.unique(q6_hint):
            rows = q6_hint == hint
            solutions[rows], valid[rows] = kin.inverse_many(poses[rows], q6_hint=float(hint))
    assert valid.any(axis=1).all()
    gaps = np.where(valid, angle_gap(solutions, q[:, None, :]), np.inf).min(axis=1)
    assert gaps.max() < 1e-6
    reproduced = kin.forward(np.where(valid[..., None], solutions, 0.0))
    errors = np.abs(reproduced - poses[:, None]).max(axis=(-1, -2))
    assert errors[valid].max() < 1e-9
    lo, hi = np.array(ARM.joint_min) - 1e-6, np.array(ARM.joint_max) + 1e-6
    assert ((solutions[valid] >= lo) & (solutions[valid] <= hi)).all()


def test_round_trip_on_the_quarter_turn_grid():
    values = (0.0, np.pi / 2, np.pi, 3 * np.pi / 2)
    q = np.array(list(itertools.product(values, repeat=6)))
    # On the grid q5 is often 0 or pi (wrist singularity): q6 is then free and only the hint recovers it.
    check_round_trip(q, q6_hint=q[:, 5])
    # With the default hint every grid pose still gets solutions that reproduce it exactly.
    solutions, valid = kin.inverse_many(kin.forward(q))
    assert valid.any(axis=1).all()
    reproduced = kin.forward(np.where(valid[..., None], solutions, 0.0))
    assert np.abs(reproduced - kin.forward(q)[:, None]).max(axis=(-1, -2))[valid].max() < 1e-9


def test_round_trip_on_random_configurations():
    q = np.random.default_rng(7).uniform(-2 * np.pi, 2 * np.pi, (10_000, 6))
    q[:, 2] = np.random.default_rng(8).uniform(-np.pi, np.pi, 10_000)
    check_round_trip(q)


def test_generic_pose_has_eight_solutions_in_branch_order():
    q = np.array([0.3, -1.2, 1.5, -1.9, -1.57, 0.4])
    solutions = kin.inverse(kin.forward(q))
    assert solutions.shape == (8, 6)
    # branch = 4 * shoulder + 2 * wrist + elbow: wrist sign of q5 and elbow sign of q3.
    assert (np.sin(solutions[[0, 1, 4, 5], 4]) > 0).all() and (np.sin(solutions[[2, 3, 6, 7], 4]) < 0).all()
    assert (solutions[0::2, 2] > 0).all() and (solutions[1::2, 2] < 0).all()
    assert len({tuple(np.round(s, 6)) for s in solutions}) == 8


@pytest.mark.parametrize(
    ("q", "hint_is_free"),
    [
        ([0, -np.pi / 2, 0, -np.pi / 2, 0, 0], False),  # stretched straight up: only q6 = 0 keeps the elbow in reach
        ([0.4, -1.0, 1.2, -0.7, 0.0, 0.0], True),
        ([0.4, -1.0, 1.2, -0.7, np.pi, 0.3], True),
    ],
)
def test_wrist_singularity_still_gives_exact_solutions(q, hint_is_free):
    q = np.array(q, dtype=float)
    pose = kin.forward(q)
    solutions = kin.inverse(pose, q6_hint=q[5])
    assert len(solutions) >= 1
    assert angle_gap(solutions, q).min() < 1e-6
    for hint in (0.0, 1.0, -2.5):
        others = kin.inverse(pose, q6_hint=hint)
        assert len(others) >= 1
        assert np.abs(kin.forward(others) - pose).max() < 1e-9
        # Only the branches through the singular wrist have q6 free (the other shoulder root is regular).
        singular = np.abs(np.sin(others[:, 4])) < 1e-9
        assert singular.any()
        if hint_is_free:
            np.testing.assert_allclose(others[singular, 5], np.mod(hint + np.pi, 2 * np.pi) - np.pi, atol=1e-12)


def test_stretched_singular_arm_with_turned_flange():
    # q6 = 0.7 on a stretched, singular arm: a hint of 0 is out of the elbow's reach, the nearest
    # reachable q6 is used instead.
    q = np.array([0.2, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.7])
    pose = kin.forward(q)
    solutions = kin.inverse(pose)
    assert angle_gap(solutions, q).min() < 1e-6
    assert np.abs(kin.forward(solutions) - pose).max() < 1e-9


def test_unreachable_poses_have_no_solution():
    pose = np.eye(4)
    pose[:3, 3] = (2.0, 0.0, 0.5)
    assert kin.inverse(pose).shape == (0, 6)
    # Wrist centre on the base axis, inside the shoulder-offset cylinder.
    pose = np.eye(4)
    pose[:3, 3] = (0.0, 0.0, 0.4 + ARM.d6)
    assert kin.inverse(pose).shape == (0, 6)
    solutions, valid = kin.inverse_many(pose[None])
    assert not valid.any() and np.isnan(solutions).all()


def test_batched_equals_per_pose():
    rng = np.random.default_rng(3)
    poses = kin.forward(rng.uniform(-np.pi, np.pi, (50, 6)))
    far = np.eye(4)
    far[:3, 3] = (0.0, 3.0, 0.0)
    poses = np.concatenate([poses, far[None]])
    solutions, valid = kin.inverse_many(poses)
    for i, pose in enumerate(poses):
        single = kin.inverse(pose)
        np.testing.assert_allclose(single, solutions[i][valid[i]], atol=1e-12)


def test_wrap_prefers_the_reference_within_limits():
    q = np.array([[3.0, 0.0, 3.0, -3.0, 0.1, 6.0]])
    wrapped, ok = kin.wrap_to_limits(q, ARM, q_ref=np.array([4.0, 0.0, 0.0, -4.0, 0.0, 0.0]))
    assert ok.all()
    np.testing.assert_allclose(wrapped[0], [3.0, 0.0, 3.0, -3.0, 0.1, 6.0 - 2 * np.pi], atol=1e-12)
    wrapped, _ = kin.wrap_to_limits(np.array([[6.0, 0, 0, 0, 0, 0]]), ARM, q_ref=np.full(6, 6.2))
    assert wrapped[0, 0] == pytest.approx(6.0)
    narrow = ArmConfig(joint_min=(-1.0,) * 6, joint_max=(1.0,) * 6)
    _, ok = kin.wrap_to_limits(np.array([[2.0, 0, 0, 0, 0, 0]]), narrow)
    assert not ok.any()


def test_inverse_uses_reference_to_pick_turns():
    q = np.array([5.5, -1.2, 1.5, -1.9, -1.57, 0.4])
    near_ref = kin.inverse(kin.forward(q), q_ref=q)
    assert np.abs(near_ref - q).max(axis=1).min() < 1e-6


def test_mount_and_grasp_conversion():
    arm = ArmConfig(mount_xyz=(0.5, 0.1, 0.8), mount_yaw=np.pi)
    mount = kin.base_to_arm(arm)
    np.testing.assert_allclose(mount @ np.array([1.0, 0, 0, 1]), [-0.5, 0.1, 0.8, 1], atol=1e-12)
    grasp = np.eye(4)
    grasp[:3, :3] = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]]).T  # approach -z, closing y, axis x
    grasp[:3, 3] = (1.0, 0.0, 0.2)
    flange = kin.flange_from_grasp(grasp, palm_offset=0.1)
    np.testing.assert_allclose(flange[:3, 2], [0, 0, -1])
    np.testing.assert_allclose(flange[:3, 1], [0, 1, 0])
    np.testing.assert_allclose(flange[:3, 0], np.cross([0, 1, 0], [0, 0, -1]))
    np.testing.assert_allclose(flange[:3, 3], [1.0, 0.0, 0.3])
    assert np.linalg.det(flange[:3, :3]) == pytest.approx(1.0)
    pre = kin.back_off(flange, 0.1)
    np.testing.assert_allclose(pre[:3, 3], [1.0, 0.0, 0.4])
    np.testing.assert_allclose(flange[:3, 3], [1.0, 0.0, 0.3])  # input untouched
