"""The robot self filter: points on every link removed, points a few centimetres off kept, at any joint state."""

from __future__ import annotations

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.interfaces import PointCloud
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.perception.self_filter import SelfFilter, _inside

CONFIG = Config()
# Arm out in front, wrist down (the hand over the floor), and the stowed pose.
POSES = [np.array([0.0, -0.6, 1.2, -2.1, -1.5708, 0.3]), np.array(CONFIG.arm.home)]
OPENING = 0.06


def _local_axes(shape) -> list[np.ndarray]:
    """Directions (in the shape's frame) and the distance from the centre to the surface along each."""
    if shape.kind == "box":
        half = np.asarray(shape.size) / 2.0
        return [sign * half[axis] * np.eye(3)[axis] for axis in range(3) for sign in (1.0, -1.0)]
    radius, length = shape.size
    along = length / 2.0 + (radius if shape.kind == "capsule" else 0.0)
    return [
        radius * np.array([1.0, 0.0, 0.0]),
        -radius * np.array([1.0, 0.0, 0.0]),
        radius * np.array([0.0, 1.0, 0.0]),
        -radius * np.array([0.0, 1.0, 0.0]),
        along * np.array([0.0, 0.0, 1.0]),
        -along * np.array([0.0, 0.0, 1.0]),
    ]


def _in_any(points, shapes, padding):
    inside = np.zeros(len(points), dtype=bool)
    for _, shape, pose in shapes:
        local = (points - pose[:3, 3]) @ pose[:3, :3]
        inside |= _inside(local, shape, 1.0, padding)
    return inside


@pytest.mark.parametrize("q", POSES, ids=["reaching", "home"])
def test_points_on_each_link_are_removed_and_points_5_cm_off_are_kept(q):
    robot_filter = SelfFilter.from_config(CONFIG)
    shapes = robot_filter.shape_poses(q, OPENING)
    links = {name for name, _, _ in shapes}
    assert links >= {"base", "basket", "arm_base", "shoulder", "upper_arm", "forearm", "wrist_1", "wrist_2"}
    assert links >= {"wrist_3", "palm", "left_finger", "right_finger"}
    tested = set()
    for name, shape, pose in shapes:
        rotation, centre = pose[:3, :3], pose[:3, 3]
        surface = [centre + rotation @ offset for offset in _local_axes(shape)]
        on = np.array([centre, *surface])  # the centre and a point on each face
        assert robot_filter.robot_mask(on, q, OPENING).all(), f"{name}: its own points survive"
        directions = [rotation @ (offset / np.linalg.norm(offset)) for offset in _local_axes(shape)]
        off = np.array([s + 0.05 * d for s, d in zip(surface, directions, strict=True)])
        # Off points that fall in or near another link (the next link along the arm, say) belong to it.
        clear = ~_in_any(off, shapes, CONFIG.self_filter.self_padding + 0.005)
        assert not robot_filter.robot_mask(off[clear], q, OPENING).any(), f"{name}: points 5 cm off are removed"
        if clear.any():
            tested.add(name)
        near = np.array([s + 0.01 * d for s, d in zip(surface, directions, strict=True)])
        assert robot_filter.robot_mask(near, q, OPENING).all(), f"{name}: points 1 cm off, within the padding, survive"
    # Only the arm's base disc, between the deck and the shoulder, has no free side 5 cm off.
    assert links - tested <= {"arm_base"}


def test_shapes_are_posed_as_the_collision_scene_poses_them():
    robot_filter = SelfFilter.from_config(CONFIG)
    scene = CollisionScene.from_config(CONFIG)
    for q in [*POSES, np.random.default_rng(2).uniform(-3.0, 3.0, 6)]:
        ours = robot_filter.shape_poses(q, OPENING)
        theirs = scene.shape_poses(q, OPENING)
        assert [n for n, _, _ in ours] == [n for n, _, _ in theirs]
        for (_, _, a), (_, _, b) in zip(ours, theirs, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-12)


def test_an_object_between_the_open_fingers_and_the_floor_are_kept():
    robot_filter = SelfFilter.from_config(CONFIG)
    q = POSES[0]
    poses = dict((name, pose) for name, _, pose in robot_filter.shape_poses(q, 0.085) if name in ("palm",))
    palm = poses["palm"]
    # The hand base is at the palm box's far end; halfway down the fingers on the tool axis lies the object.
    tool_axis = palm[:3, 2]
    between = palm[:3, 3] + tool_axis * (CONFIG.gripper.palm_offset / 2 + CONFIG.gripper.hand_depth / 2)
    floor = np.array([[1.6, 0.3, 0.0], [1.0, -0.5, 0.01]])
    points = np.vstack([between, floor])
    assert not robot_filter.robot_mask(points, q, 0.085).any()


def test_apply_keeps_view_indices_and_wants_the_base_frame():
    robot_filter = SelfFilter.from_config(CONFIG)
    q = np.array(CONFIG.arm.home)
    # In the chassis; on the floor ahead; inside the basket, 7 cm over its floor (an object there is kept);
    # on the basket's front wall; on the floor beside the robot.
    points = np.array([[0.0, 0.0, 0.5], [1.5, 0.0, 0.0], [-0.18, 0.0, 0.9], [0.08, 0.0, 0.9], [1.6, 0.2, 0.05]])
    cloud = PointCloud(points, "base", np.array([[0.7, 0.5, 0.9], [0.7, -0.5, 0.9]]), view_index=[0, 0, 1, 1, 1])
    kept = robot_filter.apply(cloud, q, 0.085)
    np.testing.assert_allclose(kept.points, points[[1, 2, 4]])
    assert list(kept.view_index) == [0, 1, 1]
    with pytest.raises(ValueError, match="base"):
        robot_filter.apply(PointCloud(points, "left"), q, 0.085)
    with pytest.raises(ValueError, match="6 joints"):
        robot_filter.robot_mask(points, q[:5], 0.085)
