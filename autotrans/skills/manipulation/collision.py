"""A collision scene for the UR10 and its gripper on the robot, built on python-fcl.

The robot's shapes are ``autotrans.robot_geometry``'s, the same the simulator's URDF is written from:
every collision shape of every link, posed where the link is. In the robot base frame:

- static: the chassis envelope (link ``base``), the basket's four walls (``basket``) and the arm's base
  disc (``arm_base``); an optional bin box; the floor as an ``fcl.Halfspace``; the registered cloud
  as an ``fcl.OcTree``;
- moving with the arm's joints: ``shoulder``, ``upper_arm``, ``forearm`` (with the elbow housing),
  ``wrist_1``, ``wrist_2``, ``wrist_3`` along the DH chain, and on the flange the ``palm`` and the two
  fingers (``left_finger``, ``right_finger``) at a given opening.

What is checked against what: every moving link against the static links, the bin and the floor;
the arm links and a shortened palm against the cloud; non-adjacent moving links against each other.
A held object (``set_held``) is a box on the flange, checked against the shoulder, the upper arm, the
forearm, the chassis and the arm's base.
Not checked: links that touch at their joints (``_ADJACENT``), and the **fingers against the cloud**:
the fingers close around cloud points by design (grasp detection already kept the finger slots
empty), and the palm used against the cloud stops ``palm_cloud_clearance`` short of the hand base,
because the object's own points lie right at the hand base. Pairs are named by link (``"forearm"``,
``"basket"``), the environment as ``"bin"``, ``"floor"`` and ``"cloud"``.

FCL objects are created once and moved with ``setTransform``, so checking one configuration costs
no more than moving and testing a few dozen primitives (``benchmarks/bench_kinematics.py`` times it).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence

import fcl
import numpy as np

from autotrans.config import ArmConfig, Config, FeasibilityConfig, GripperConfig, RobotConfig
from autotrans.robot_geometry import (
    ARM_JOINTS,
    ARM_LINKS,
    BODY_LINKS,
    FINGER_JOINTS,
    HAND_LINKS,
    Shape,
    robot_geometry,
)
from autotrans.skills.manipulation.kinematics import link_frames

# octomap's key space: 16 levels, keys offset by 2^15 so that 0 lies at the centre.
_OCTREE_DEPTH = 16
_OCTREE_KEY_OFFSET = 1 << (_OCTREE_DEPTH - 1)
_OCCUPIED_LEAF = 0b10
_INNER_NODE = 0b11

_MOVING_LINKS = ARM_LINKS + HAND_LINKS
# Links that touch at a joint or cannot meet, never checked against each other (the forearm tube ends
# in the wrist-1 housing, which wrist 2 turns against).
_ADJACENT = {
    frozenset(pair)
    for pair in (
        ("arm_base", "shoulder"),
        ("arm_base", "upper_arm"),
        ("shoulder", "upper_arm"),
        ("upper_arm", "forearm"),
        ("forearm", "wrist_1"),
        ("forearm", "wrist_2"),
        ("wrist_1", "wrist_2"),
        ("wrist_2", "wrist_3"),
        ("wrist_3", "palm"),
        ("palm", "left_finger"),
        ("palm", "right_finger"),
        ("left_finger", "right_finger"),
    )
}

Pair = tuple[str, str, fcl.CollisionObject, fcl.CollisionObject]
#: What a held object is checked against: the links away from the hand it hangs from.
_HELD_AGAINST = ("shoulder", "upper_arm", "forearm", "base", "arm_base")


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


def _fcl_geometry(shape: Shape) -> fcl.CollisionGeometry:
    if shape.kind == "box":
        return fcl.Box(*map(float, shape.size))
    radius, length = (float(v) for v in shape.size)
    return fcl.Cylinder(radius, length) if shape.kind == "cylinder" else fcl.Capsule(radius, length)


def _fcl_transform(pose: np.ndarray) -> fcl.Transform:
    return fcl.Transform(pose[:3, :3], pose[:3, 3])


def _box_object(size: Sequence[float], center: Sequence[float]) -> fcl.CollisionObject:
    return fcl.CollisionObject(fcl.Box(*map(float, size)), fcl.Transform(np.asarray(center, dtype=float)))


def _translation(x: float, y: float, z: float) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, 3] = (x, y, z)
    return transform


class CollisionScene:
    """The robot's links (arm, gripper, chassis, basket), optional bin, floor and registered cloud.

    Args:
        arm: the arm (DH parameters, link radii and housings, mount).
        gripper: the palm and fingers, and the widest opening.
        robot: the chassis and the basket.
        feasibility: octree resolution, palm clearance to the cloud, floor height, cloud crop radius.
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
        self.geometry = robot_geometry(robot, arm, gripper)
        geometry = self.geometry
        self._mount = geometry.fixed_pose("arm_base")
        self._palm_origin = geometry.joint("palm_joint").origin()
        self._finger_joints = [geometry.joint(name) for name in FINGER_JOINTS]
        for name in ARM_JOINTS:
            if geometry.joint(name).axis != (0.0, 0.0, 1.0):
                raise ValueError(f"joint {name} must turn about its z axis, as a DH joint does")

        # Moving shapes: (index of the link in _MOVING_LINKS, local pose in the link, the shape).
        rows = [
            (index, shape) for index, name in enumerate(_MOVING_LINKS) for shape in geometry.link(name).collision_shapes
        ]
        self._shape_link = np.array([index for index, _ in rows])
        self._shape_local = np.stack([shape.matrix() for _, shape in rows])
        self._shapes = [shape for _, shape in rows]
        self._moving = [
            (_MOVING_LINKS[index], fcl.CollisionObject(_fcl_geometry(shape), fcl.Transform())) for index, shape in rows
        ]
        # The palm used against the cloud: the palm box less palm_cloud_clearance at the hand base's end.
        palm_index = _MOVING_LINKS.index("palm")
        [palm] = geometry.link("palm").collision_shapes
        clearance = feasibility.palm_cloud_clearance
        self._cloud_palm: fcl.CollisionObject | None = None
        self._cloud_palm_local = palm.matrix() @ _translation(0.0, 0.0, -clearance / 2.0)
        if palm.size[2] > clearance:
            short = (palm.size[0], palm.size[1], palm.size[2] - clearance)
            self._cloud_palm = fcl.CollisionObject(fcl.Box(*short), fcl.Transform())
        self._palm_index = palm_index

        # The environment: the links fixed to the base, the floor; the bin and the cloud come and go.
        self._static: list[tuple[str, fcl.CollisionObject]] = []
        for name in BODY_LINKS:
            pose = geometry.fixed_pose(name)
            for shape in geometry.link(name).collision_shapes:
                placed = fcl.CollisionObject(_fcl_geometry(shape), _fcl_transform(pose @ shape.matrix()))
                self._static.append((name, placed))
        floor = fcl.Halfspace(np.array([0.0, 0.0, 1.0]), float(feasibility.floor_height))
        self._static.append(("floor", fcl.CollisionObject(floor, fcl.Transform())))
        self._bin: fcl.CollisionObject | None = None
        self._cloud: fcl.CollisionObject | None = None
        self._held: fcl.CollisionObject | None = None
        self._held_local = np.eye(4)  # the held object's box in the flange frame
        self._flange_from_palm = np.linalg.inv(self._palm_origin)
        self._request = fcl.CollisionRequest()

        # Self-collision pairs among non-adjacent moving links.
        self._self_pairs: list[Pair] = [
            (name_a, name_b, a, b)
            for i, (name_a, a) in enumerate(self._moving)
            for name_b, b in self._moving[i + 1 :]
            if name_a != name_b and frozenset((name_a, name_b)) not in _ADJACENT
        ]
        self._gripper_pairs: list[Pair] = []
        self._arm_pairs: list[Pair] = []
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

    @contextlib.contextmanager
    def cloud_left_out(self) -> Iterator[CollisionScene]:
        """Within the block the scene checks nothing against its cloud (the lift, the object in the hand).

        The cloud's octree is kept and comes back when the block ends, so this costs no rebuild.
        """
        cloud = self._cloud
        self._cloud = None
        self._rebuild_pairs()
        try:
            yield self
        finally:
            self._cloud = cloud
            self._rebuild_pairs()

    def set_bin(self, bin_box: tuple[Sequence[float], Sequence[float]] | None) -> None:
        """Add, move or (with None) remove the bin box, given as ``(centre, size)`` in the robot base frame."""
        self._bin = None if bin_box is None else _box_object(bin_box[1], bin_box[0])
        self._rebuild_pairs()

    @property
    def holding(self) -> bool:
        """Whether a held object rides on the flange (:meth:`set_held`)."""
        return self._held is not None

    def set_held(self, points: np.ndarray | None) -> None:
        """Carry the held object's points ((N, 3) in the flange frame) as their bounding box; None lets go.

        The box (along the points' principal axes) moves with the flange and is checked against the arm
        links away from the hand (shoulder, upper arm, forearm), the chassis and the arm's base, as MoveIt's
        attached collision objects are: a long tool held off its middle otherwise swings through the arm's
        own links on a carry (the campaign's tools-003: a hoe pressed on the upper arm until the arm stalled).
        Not against the basket, the bin, the floor or the cloud, which a held object is lowered into or onto.
        """
        pts = np.zeros((0, 3)) if points is None else np.asarray(points, dtype=float).reshape(-1, 3)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if len(pts) < 2:
            self._held = None
        else:
            centre = pts.mean(axis=0)
            _, _, axes = np.linalg.svd(pts - centre, full_matrices=False)
            axes = axes if np.linalg.det(axes) > 0 else axes * np.array([[1.0], [1.0], [-1.0]])
            local = (pts - centre) @ axes.T
            low, high = local.min(axis=0), local.max(axis=0)
            size = np.maximum(high - low, 1e-3)
            self._held_local = np.eye(4)
            self._held_local[:3, :3] = axes.T
            self._held_local[:3, 3] = centre + axes.T @ ((low + high) / 2.0)
            self._held = fcl.CollisionObject(fcl.Box(*map(float, size)), fcl.Transform())
        self._rebuild_pairs()

    def _rebuild_pairs(self) -> None:
        static = list(self._static) + ([("bin", self._bin)] if self._bin is not None else [])
        gripper = [(n, o) for n, o in self._moving if n in HAND_LINKS]
        arm = [(n, o) for n, o in self._moving if n in ARM_LINKS]
        cloud = [("cloud", self._cloud)] if self._cloud is not None else []
        cloud_palm = [("palm", self._cloud_palm)] if self._cloud_palm is not None else []

        def against(
            moving: list[tuple[str, fcl.CollisionObject]], others: list[tuple[str, fcl.CollisionObject]]
        ) -> list[Pair]:
            return [
                (m[0], o[0], m[1], o[1]) for o in others for m in moving if frozenset((m[0], o[0])) not in _ADJACENT
            ]

        # Cheap, likely hits first: the gripper against the cloud and the floor.
        self._gripper_pairs = against(cloud_palm, cloud) + against(gripper, list(reversed(static)))
        held: list[Pair] = []
        if self._held is not None:
            near_arm = [(n, o) for n, o in self._moving if n in _HELD_AGAINST]
            near_arm += [(n, o) for n, o in self._static if n in _HELD_AGAINST]
            held = [("held", name, self._held, other) for name, other in near_arm]
        self._arm_pairs = (
            against(list(reversed(arm)), cloud)
            + against(list(reversed(arm)), list(reversed(static)))
            + self._self_pairs
            + held
        )

    def link_poses(self, q: np.ndarray, opening: float) -> dict[str, np.ndarray]:
        """The 4x4 pose (robot base frame) of every link of the scene at ``q`` and ``opening``, by name."""
        poses = self._moving_link_poses(np.asarray(q, dtype=float), opening)
        fixed = {name: self.geometry.fixed_pose(name) for name in BODY_LINKS}
        return fixed | dict(zip(_MOVING_LINKS, poses, strict=True))

    def shape_poses(self, q: np.ndarray, opening: float) -> list[tuple[str, Shape, np.ndarray]]:
        """Every collision shape of the robot at ``q`` and ``opening``: (link, shape, 4x4 pose in the base frame).

        Static links first, then the moving ones in chain order; each link's shapes in declaration order.
        """
        rows: list[tuple[str, Shape, np.ndarray]] = []
        for name in BODY_LINKS:
            pose = self.geometry.fixed_pose(name)
            rows += [(name, shape, pose @ shape.matrix()) for shape in self.geometry.link(name).collision_shapes]
        links = self._moving_link_poses(np.asarray(q, dtype=float), opening)
        poses = links[self._shape_link] @ self._shape_local
        rows += [
            (_MOVING_LINKS[index], shape, pose)
            for index, shape, pose in zip(self._shape_link, self._shapes, poses, strict=True)
        ]
        return rows

    def _moving_link_poses(self, q: np.ndarray, opening: float) -> np.ndarray:
        """Poses of the arm links and the hand links, (9, 4, 4) in _MOVING_LINKS order."""
        frames = self._mount @ link_frames(q, self.arm)
        # Arm link i has the frame of DH frame i-1 turned by joint i about its z axis.
        turn = np.zeros((6, 4, 4))
        cos, sin = np.cos(q), np.sin(q)
        turn[:, 0, 0], turn[:, 0, 1], turn[:, 1, 0], turn[:, 1, 1] = cos, -sin, sin, cos
        turn[:, 2, 2] = turn[:, 3, 3] = 1.0
        arm = frames[:6] @ turn
        return np.concatenate([arm, self._hand_poses(frames[6], opening)])

    def _hand_poses(self, flange: np.ndarray, opening: float) -> np.ndarray:
        """Poses of the palm and the two fingers, (3, 4, 4), with the flange at ``flange``."""
        palm = np.asarray(flange, dtype=float) @ self._palm_origin
        half = min(max(opening, 0.0), self.gripper.max_width) / 2.0
        fingers = [palm @ joint.origin() @ joint.motion(half) for joint in self._finger_joints]
        return np.stack([palm, *fingers])

    def _place(self, links: np.ndarray, first_link: int = 0) -> None:
        """Move the shapes of the links from ``first_link`` on to ``links`` (their poses, in order)."""
        rows = self._shape_link >= first_link
        poses = links[self._shape_link[rows] - first_link] @ self._shape_local[rows]
        moving = [obj for (_, obj), keep in zip(self._moving, rows, strict=True) if keep]
        for obj, pose in zip(moving, poses, strict=True):
            obj.setTransform(_fcl_transform(pose))
        palm = links[self._palm_index - first_link]
        if self._cloud_palm is not None:
            self._cloud_palm.setTransform(_fcl_transform(palm @ self._cloud_palm_local))
        if self._held is not None:
            self._held.setTransform(_fcl_transform(palm @ self._flange_from_palm @ self._held_local))

    def _place_arm(self, q: np.ndarray, opening: float) -> None:
        self._place(self._moving_link_poses(np.asarray(q, dtype=float), opening))

    def _first_hit(self, pairs: list[Pair]) -> bool:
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
        self._place_arm(q, opening)
        return self._first_hit(self._gripper_pairs) or self._first_hit(self._arm_pairs)

    def arm_in_collision(self, q: np.ndarray, opening: float) -> bool:
        """Like ``in_collision`` but without the gripper-against-environment pairs (already known free)."""
        self._place_arm(q, opening)
        return self._first_hit(self._arm_pairs)

    def gripper_in_collision(self, flange_pose: np.ndarray, opening: float) -> bool:
        """Whether the gripper alone, with the flange at ``flange_pose`` (robot base frame), hits the environment.

        It does not depend on the arm's configuration, so feasibility checks it once per pose.
        """
        self._place(self._hand_poses(flange_pose, opening), first_link=self._palm_index)
        return self._first_hit(self._gripper_pairs)

    def colliding_pairs(self, q: np.ndarray, opening: float) -> list[tuple[str, str]]:
        """Every colliding pair at ``q`` by name, e.g. ``("forearm", "bin")``, once each, for diagnostics."""
        self._place_arm(q, opening)
        request = self._request
        pairs: list[tuple[str, str]] = []
        for name_a, name_b, a, b in self._gripper_pairs + self._arm_pairs:
            if (name_a, name_b) not in pairs and fcl.collide(a, b, request):
                pairs.append((name_a, name_b))
        return pairs
