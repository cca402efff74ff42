"""A collision scene for the UR10 and its gripper on the robot, built on python-fcl.

Geometry (all in the robot base frame):

- the arm, as primitives along the DH chain with the radii of ``ArmConfig.link_radii``: a base column
  up the first joint axis, a shoulder cylinder on the second joint axis, capsules for the upper arm
  (frame 1 to 2) and the forearm (frame 2 to 3, "link 3"), cylinders for the three wrists (frame 3 to
  4, 4 to 5, 5 to 6);
- the gripper on the flange: a palm box from the flange to the hand base and two finger boxes at a
  given opening (``GripperConfig`` hand geometry, ``FeasibilityConfig.palm_thickness``);
- the robot base box (``RobotConfig.base_size``), the basket's four walls on the deck, an optional bin
  box, the floor as an ``fcl.Halfspace`` and the registered cloud as an ``fcl.OcTree``.

What is checked against what: every moving part (shoulder to fingers) against the robot base, the
basket, the bin and the floor; the arm links and a shortened palm against the cloud; non-adjacent
arm and gripper parts against each other. Not checked: adjacent links (they touch at their joints),
the arm's base column against the robot base it stands on, and the **fingers against the cloud**:
the fingers close around cloud points by design (grasp detection already kept the finger slots
empty), and the palm box used for the cloud stops ``palm_cloud_clearance`` short of the hand base,
because the object's own points lie right at the hand base.

FCL objects are created once and moved with ``setTransform``; one configuration costs about a tenth
of a millisecond.
"""

from __future__ import annotations

from collections.abc import Sequence

import fcl
import numpy as np

from autotrans.config import ArmConfig, Config, FeasibilityConfig, GripperConfig, RobotConfig
from autotrans.skills.manipulation.kinematics import base_to_arm, link_frames

# octomap's key space: 16 levels, keys offset by 2^15 so that 0 lies at the centre.
_OCTREE_DEPTH = 16
_OCTREE_KEY_OFFSET = 1 << (_OCTREE_DEPTH - 1)
_OCCUPIED_LEAF = 0b10
_INNER_NODE = 0b11

# Indices into the moving parts, in chain order.
_ARM_PARTS = ("shoulder", "upper_arm", "elbow", "forearm", "wrist_1", "wrist_2", "wrist_3")
_GRIPPER_PARTS = ("palm", "finger_left", "finger_right")
_MOVING = _ARM_PARTS + _GRIPPER_PARTS
_CHAIN = ("base_column",) + _MOVING
# Pairs that touch at a joint or cannot meet, and are never checked against each other (the forearm tube
# ends in the wrist-1 housing, which wrist 2 turns against).
_ADJACENT = {
    frozenset(pair)
    for pair in (
        ("base_column", "shoulder"),
        ("base_column", "upper_arm"),
        ("shoulder", "upper_arm"),
        ("upper_arm", "elbow"),
        ("elbow", "forearm"),
        ("upper_arm", "forearm"),
        ("forearm", "wrist_1"),
        ("elbow", "wrist_1"),
        ("forearm", "wrist_2"),
        ("wrist_1", "wrist_2"),
        ("wrist_2", "wrist_3"),
        ("wrist_3", "palm"),
        ("palm", "finger_left"),
        ("palm", "finger_right"),
        ("finger_left", "finger_right"),
    )
}


def octree_stream(points: np.ndarray, resolution: float) -> bytes:
    """Serialise the voxels holding ``points`` in octomap's binary format (``readBinaryData``, no header).

    The stream is a depth-first walk over the inner nodes: each node writes two bytes, two bits per
    child (children 0-3, then 4-7; ``10`` occupied leaf, ``11`` inner node, ``00`` none). Written with
    numpy here because the project has no octomap binding: every voxel's key is interleaved into a
    Morton code, whose prefixes are the tree's nodes and whose sort order is the depth-first order.

    Args:
        points: (N, 3) positions (m), N >= 1.
        resolution: voxel edge (m).

    Returns:
        The stream, for ``fcl.OcTree(resolution, ...)``.

    Raises:
        ValueError: if there are no points or some lie beyond the octree's key range.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    points = points[np.isfinite(points).all(axis=1)]
    if len(points) == 0:
        raise ValueError("an octree needs at least one finite point")
    keys = np.floor(points / resolution).astype(np.int64) + _OCTREE_KEY_OFFSET
    if keys.min() < 0 or keys.max() >= (1 << _OCTREE_DEPTH):
        raise ValueError(f"points lie beyond the octree's reach of {_OCTREE_KEY_OFFSET * resolution:.1f} m")
    morton = np.zeros(len(keys), dtype=np.int64)
    for level in range(_OCTREE_DEPTH):
        bit = _OCTREE_DEPTH - 1 - level
        digit = ((keys[:, 0] >> bit) & 1) | (((keys[:, 1] >> bit) & 1) << 1) | (((keys[:, 2] >> bit) & 1) << 2)
        morton |= digit << (3 * bit)
    morton = np.unique(morton)

    order_keys, depths, first_bytes, second_bytes = [], [], [], []
    for depth in range(_OCTREE_DEPTH):
        children = np.unique(morton >> (3 * (_OCTREE_DEPTH - 1 - depth)))
        parents, group = np.unique(children >> 3, return_inverse=True)
        digit = children & 7
        code = _OCCUPIED_LEAF if depth == _OCTREE_DEPTH - 1 else _INNER_NODE
        bits = code << (2 * (digit & 3))
        low = np.bincount(group, weights=np.where(digit < 4, bits, 0), minlength=len(parents))
        high = np.bincount(group, weights=np.where(digit >= 4, bits, 0), minlength=len(parents))
        order_keys.append(parents << (3 * (_OCTREE_DEPTH - depth)))
        depths.append(np.full(len(parents), depth))
        first_bytes.append(low)
        second_bytes.append(high)
    order = np.lexsort((np.concatenate(depths), np.concatenate(order_keys)))
    stream = np.empty((len(order), 2), dtype=np.uint8)
    stream[:, 0] = np.concatenate(first_bytes)[order]
    stream[:, 1] = np.concatenate(second_bytes)[order]
    return stream.tobytes()


def octree_from_points(points: np.ndarray, resolution: float) -> fcl.OcTree:
    """An ``fcl.OcTree`` whose occupied voxels are those holding ``points``.

    Args:
        points: (N, 3) positions (m), N >= 1.
        resolution: voxel edge (m).

    Returns:
        The octree geometry.
    """
    stream = np.frombuffer(octree_stream(points, resolution), dtype=np.int8)
    # python-fcl converts the data to a C++ vector<char> and refuses bytes above 127, hence signed ints.
    return fcl.OcTree(resolution, stream.tolist())


def _segment_transform(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Local pose of a primitive whose z axis runs from ``start`` to ``end``, centred between them."""
    axis = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    transform = np.eye(4)
    transform[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    transform[:3, 3] = (np.asarray(start) + np.asarray(end)) / 2.0
    return transform


def _box_object(size: Sequence[float], center: Sequence[float]) -> fcl.CollisionObject:
    return fcl.CollisionObject(fcl.Box(*map(float, size)), fcl.Transform(np.asarray(center, dtype=float)))


class CollisionScene:
    """The arm, gripper, robot, basket, optional bin, floor and registered cloud, for collision queries.

    Args:
        arm: the arm (DH parameters, link radii, mount).
        gripper: the hand geometry (finger width, depth, height, palm offset, outer diameter).
        robot: the base box and the basket.
        feasibility: palm thickness, basket wall thickness, octree resolution, palm clearance, floor height.
        cloud: the registered cloud (N, 3) in the robot base frame, or None.
        bin_box: optional ``(centre, size)`` of a bin box in the robot base frame.
    """

    def __init__(
        self,
        arm: ArmConfig,
        gripper: GripperConfig,
        robot: RobotConfig,
        feasibility: FeasibilityConfig,
        cloud: np.ndarray | None = None,
        bin_box: tuple[Sequence[float], Sequence[float]] | None = None,
    ) -> None:
        self.arm = arm
        self.gripper = gripper
        self.robot = robot
        self.feasibility = feasibility
        self._mount = base_to_arm(arm)
        radii = arm.link_radii

        # Arm parts: (DH frame the part moves with, local pose, geometry).
        d1, a2, a3, d4, d5, d6 = arm.d1, arm.a2, arm.a3, arm.d4, arm.d5, arm.d6
        zero = np.zeros(3)
        column_top = max(d1 - radii[1], 1e-3)
        # The real upper arm and forearm tubes sit beside the DH plane, along the parallel joint-2/3/4 axes
        # (the z axes of DH frames 1 to 3): by shoulder_offset, and by shoulder_offset - elbow_offset.
        upper = arm.shoulder_offset
        fore = arm.shoulder_offset - arm.elbow_offset
        specs: list[tuple[int, np.ndarray, fcl.CollisionGeometry]] = [
            (1, _segment_transform((0.0, 0.0, -radii[1]), (0.0, 0.0, upper)), fcl.Cylinder(radii[1], upper + radii[1])),
            (2, _segment_transform((-a2, 0.0, upper), (0.0, 0.0, upper)), fcl.Capsule(radii[2], abs(a2))),
            (2, _segment_transform((0.0, 0.0, fore), (0.0, 0.0, upper)), fcl.Cylinder(radii[3], upper - fore)),
            (3, _segment_transform((-a3, 0.0, fore), (0.0, 0.0, fore)), fcl.Capsule(radii[3], abs(a3))),
            (3, _segment_transform(zero, (0.0, 0.0, d4)), fcl.Cylinder(radii[4], d4)),
            (4, _segment_transform(zero, (0.0, 0.0, d5)), fcl.Cylinder(radii[5], d5)),
            (5, _segment_transform(zero, (0.0, 0.0, d6)), fcl.Cylinder(radii[6], d6)),
        ]
        palm_length = gripper.palm_offset
        cloud_palm_length = max(palm_length - feasibility.palm_cloud_clearance, 1e-3)
        palm_size = (feasibility.palm_thickness, gripper.outer_diameter, palm_length)
        finger_size = (gripper.hand_height, gripper.finger_width, gripper.hand_depth)
        self._frame_index = np.array([s[0] for s in specs] + [6, 6, 6, 6])
        self._local = np.stack(
            [s[1] for s in specs]
            + [
                _translation(0.0, 0.0, palm_length / 2.0),
                _translation(0.0, 0.0, palm_length + gripper.hand_depth / 2.0),
                _translation(0.0, 0.0, palm_length + gripper.hand_depth / 2.0),
                _translation(0.0, 0.0, cloud_palm_length / 2.0),
            ]
        )
        geometries = [s[2] for s in specs] + [
            fcl.Box(*palm_size),
            fcl.Box(*finger_size),
            fcl.Box(*finger_size),
            fcl.Box(palm_size[0], palm_size[1], cloud_palm_length),
        ]
        self._objects = [fcl.CollisionObject(g, fcl.Transform()) for g in geometries]
        self._gripper_first = len(specs)  # palm, then the two fingers, then the palm used against the cloud
        self._finger_rows = (self._gripper_first + 1, self._gripper_first + 2)
        self._names = _MOVING + ("palm_for_cloud",)
        column_in_arm = _segment_transform(zero, (0.0, 0.0, column_top))
        column = fcl.CollisionObject(fcl.Cylinder(radii[0], column_top), _fcl_transform(self._mount @ column_in_arm))

        # The environment.
        height = robot.base_size[2]
        self._static: list[tuple[str, fcl.CollisionObject]] = [
            ("robot_base", _box_object(robot.base_size, (0.0, 0.0, height / 2.0)))
        ]
        inner_l, inner_w, inner_h = robot.basket_size
        t = feasibility.basket_wall_thickness
        bx, by = robot.basket_xy
        z = height + inner_h / 2.0
        self._static += [
            ("basket_wall", _box_object((inner_l + 2 * t, t, inner_h), (bx, by + sign * (inner_w + t) / 2.0, z)))
            for sign in (-1.0, 1.0)
        ] + [
            ("basket_wall", _box_object((t, inner_w, inner_h), (bx + sign * (inner_l + t) / 2.0, by, z)))
            for sign in (-1.0, 1.0)
        ]
        self._static.append(
            (
                "floor",
                fcl.CollisionObject(
                    fcl.Halfspace(np.array([0.0, 0.0, 1.0]), float(feasibility.floor_height)), fcl.Transform()
                ),
            )
        )
        self._bin: fcl.CollisionObject | None = None
        self._cloud: fcl.CollisionObject | None = None
        self._request = fcl.CollisionRequest()

        # Self-collision pairs among non-adjacent parts.
        parts = {name: obj for name, obj in zip(_MOVING, self._objects[: len(_MOVING)], strict=True)}
        parts["base_column"] = column
        self._self_pairs = [
            (a, b, parts[a], parts[b])
            for i, a in enumerate(_CHAIN)
            for b in _CHAIN[i + 1 :]
            if frozenset((a, b)) not in _ADJACENT
        ]
        self.set_cloud(cloud)
        self.set_bin(bin_box)

    @classmethod
    def from_config(
        cls,
        config: Config,
        cloud: np.ndarray | None = None,
        bin_box: tuple[Sequence[float], Sequence[float]] | None = None,
    ) -> CollisionScene:
        """A scene from the whole configuration (sections arm, gripper, robot, feasibility)."""
        return cls(config.arm, config.gripper, config.robot, config.feasibility, cloud, bin_box)

    def set_cloud(self, cloud: np.ndarray | None) -> None:
        """Replace the registered cloud ((N, 3) in the robot base frame); None or empty removes it.

        Points beyond ``cloud_crop_radius`` of the mount and non-finite points are left out. Building
        the octree of 50 000 points takes some 40 ms, so call this once per registered cloud.
        """
        points = np.zeros((0, 3)) if cloud is None else np.asarray(cloud, dtype=float).reshape(-1, 3)
        near = np.linalg.norm(points - self._mount[:3, 3], axis=1) <= self.feasibility.cloud_crop_radius
        points = points[near]  # NaN distances compare False, so non-finite points go too
        if len(points) == 0:
            self._cloud = None
        else:
            tree = octree_from_points(points, self.feasibility.octree_resolution)
            self._cloud = fcl.CollisionObject(tree, fcl.Transform())
        self._rebuild_pairs()

    def set_bin(self, bin_box: tuple[Sequence[float], Sequence[float]] | None) -> None:
        """Add, move or (with None) remove the bin box, given as ``(centre, size)`` in the robot base frame."""
        self._bin = None if bin_box is None else _box_object(bin_box[1], bin_box[0])
        self._rebuild_pairs()

    def _rebuild_pairs(self) -> None:
        static = list(self._static) + ([("bin", self._bin)] if self._bin is not None else [])
        moving = list(zip(_MOVING, self._objects[: len(_MOVING)], strict=True))
        gripper = [(n, o) for n, o in moving if n in _GRIPPER_PARTS]
        arm = [(n, o) for n, o in moving if n in _ARM_PARTS]
        cloud = [("cloud", self._cloud)] if self._cloud is not None else []
        cloud_palm = ("palm_for_cloud", self._objects[len(_MOVING)])
        # Cheap, likely hits first: the gripper against the cloud and the floor.
        self._gripper_pairs = [(cloud_palm[0], c[0], cloud_palm[1], c[1]) for c in cloud] + [
            (g[0], s[0], g[1], s[1]) for s in reversed(static) for g in gripper
        ]
        self._arm_pairs = (
            [(a[0], c[0], a[1], c[1]) for c in cloud for a in reversed(arm)]
            + [(a[0], s[0], a[1], s[1]) for s in reversed(static) for a in reversed(arm)]
            + self._self_pairs
        )

    def _place(self, q: np.ndarray, opening: float) -> None:
        frames = self._mount @ link_frames(np.asarray(q, dtype=float), self.arm)
        self._place_parts(frames[self._frame_index] @ self._local, opening)

    def _place_gripper(self, flange: np.ndarray, opening: float) -> None:
        first = self._gripper_first
        self._place_parts(np.asarray(flange, dtype=float) @ self._local[first:], opening, first=first)

    def _place_parts(self, poses: np.ndarray, opening: float, first: int = 0) -> None:
        offset = min(max(opening, 0.0), self.gripper.max_width) / 2.0 + self.gripper.finger_width / 2.0
        for row, sign in zip(self._finger_rows, (1.0, -1.0), strict=True):
            poses[row - first, :3, 3] += sign * offset * poses[row - first, :3, 1]
        for obj, pose in zip(self._objects[first:], poses, strict=True):
            obj.setTransform(fcl.Transform(pose[:3, :3], pose[:3, 3]))

    def _first_hit(self, pairs: list[tuple[str, str, fcl.CollisionObject, fcl.CollisionObject]]) -> bool:
        request = self._request
        return any(fcl.collide(a, b, request) for _, _, a, b in pairs)

    def in_collision(self, q: np.ndarray, opening: float) -> bool:
        """Whether the arm at ``q`` with the gripper opened to ``opening`` (m) touches anything checked.

        Args:
            q: joint positions (6,), rad.
            opening: distance between the finger pads (m), clamped to [0, max_width].

        Returns:
            True on any collision (see the module docstring for what is checked against what).
        """
        self._place(q, opening)
        return self._first_hit(self._gripper_pairs) or self._first_hit(self._arm_pairs)

    def arm_in_collision(self, q: np.ndarray, opening: float) -> bool:
        """Like ``in_collision`` but without the gripper-against-environment pairs (already known free)."""
        self._place(q, opening)
        return self._first_hit(self._arm_pairs)

    def gripper_in_collision(self, flange_pose: np.ndarray, opening: float) -> bool:
        """Whether the gripper alone, with the flange at ``flange_pose`` (robot base frame), hits the environment.

        It does not depend on the arm's configuration, so feasibility checks it once per pose.
        """
        self._place_gripper(flange_pose, opening)
        return self._first_hit(self._gripper_pairs)

    def part_poses(self, q: np.ndarray, opening: float) -> dict[str, np.ndarray]:
        """The 4x4 pose (robot base frame) of every moving part's primitive at ``q``, by name, e.g. for drawing."""
        frames = self._mount @ link_frames(np.asarray(q, dtype=float), self.arm)
        poses = frames[self._frame_index] @ self._local
        self._place_parts(poses, opening)
        return dict(zip(self._names, poses, strict=True))

    def colliding_pairs(self, q: np.ndarray, opening: float) -> list[tuple[str, str]]:
        """Every colliding pair of parts at ``q`` by name, e.g. ``("forearm", "bin")``, for diagnostics."""
        self._place(q, opening)
        request = self._request
        return [
            (name_a, name_b)
            for name_a, name_b, a, b in self._gripper_pairs + self._arm_pairs
            if fcl.collide(a, b, request)
        ]


def _translation(x: float, y: float, z: float) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, 3] = (x, y, z)
    return transform


def _fcl_transform(pose: np.ndarray) -> fcl.Transform:
    return fcl.Transform(pose[:3, :3], pose[:3, 3])
