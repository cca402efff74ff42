"""A trial's scene: the world's static geometry, a settled pile of objects at the pick point, a bin at the drop point.

Everything is drawn from one seeded generator, so the same seed gives the same scene (PyBullet is
deterministic for the same commands). The pile settles before the trial's time zero: building a
scene steps the client directly, before the World's clock starts.

Ground-truth queries (object poses, what lies in the bin, in the basket, on the floor) serve the
metrics and tests, never the robot's skills.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from autotrans.config import ObjectFrictionConfig, SceneConfig
from autotrans.errors import InputError
from autotrans.interfaces import Pose2D
from autotrans.sim.frames import matrix_to_pose, planar_matrix, pose_to_matrix
from autotrans.sim.objects import OBJECT_SETS, SET_NAMES, ObjectSpec, load_mesh, load_object
from autotrans.sim.worlds import WorldSpec

_BIN_RGBA = (0.1, 0.35, 0.15, 1.0)


@dataclass
class Scene:
    """A built scene and its ground truth.

    Attributes:
        client: the PyBullet client it lives in.
        world: the world description.
        static_bodies: body ids of the world's static geometry by name.
        objects: body id of each pile object by name.
        specs: each pile object's spec by name.
        bin_body: the collection bin's body id.
        bin_inner: inside length, width and height of the bin (m).
        pick: the pick point (x, y) the pile lies around.
        drop: the drop point (x, y) the bin stands on.
        start: the robot's start pose in the world.
        config: the scene parameters it was built with (bin wall, floor tolerance).
    """

    client: int
    world: WorldSpec
    static_bodies: dict[str, int]
    objects: dict[str, int]
    specs: dict[str, ObjectSpec]
    bin_body: int
    bin_inner: tuple[float, float, float]
    pick: tuple[float, float]
    drop: tuple[float, float]
    start: Pose2D
    config: SceneConfig

    @property
    def start_matrix(self) -> np.ndarray:
        """The robot's start pose as a 4x4 matrix on the ground."""
        return planar_matrix(self.start.x, self.start.y, self.start.yaw)

    @property
    def bin_pose(self) -> np.ndarray:
        """4x4 world pose of the bin now (it may have been pushed): origin on its bottom at its centre, z up."""
        position, orientation = p.getBasePositionAndOrientation(self.bin_body, physicsClientId=self.client)
        return pose_to_matrix(position, orientation)

    def object_pose(self, name: str) -> np.ndarray:
        """4x4 world pose of one object (its frame: centre of mass, principal axes)."""
        position, orientation = p.getBasePositionAndOrientation(self.objects[name], physicsClientId=self.client)
        return pose_to_matrix(position, orientation)

    def object_poses(self) -> dict[str, np.ndarray]:
        """4x4 world pose of every object, by name."""
        return {name: self.object_pose(name) for name in self.objects}

    def in_region(self, pose: np.ndarray, inner_size: Sequence[float], above: float = 0.0) -> list[str]:
        """Objects whose centre of mass lies inside a box region.

        Args:
            pose: 4x4 world pose of the region's inside bottom centre (z up out of the region).
            inner_size: inside length, width and height of the region (m).
            above: how far above the region's top (its rim) a centre may be and still count (a heap, m).
        """
        inverse = np.linalg.inv(np.asarray(pose, dtype=float))
        half = np.array(inner_size[:2]) / 2.0
        inside = []
        for name, world_pose in self.object_poses().items():
            local = inverse[:3, :3] @ world_pose[:3, 3] + inverse[:3, 3]
            if np.all(np.abs(local[:2]) <= half) and 0.0 <= local[2] <= inner_size[2] + above:
                inside.append(name)
        return inside

    def bin_region(self) -> tuple[np.ndarray, tuple[float, float, float]]:
        """The bin's inside: the 4x4 world pose of its inside bottom centre (z up) and its inside size (m)."""
        floor = self.bin_pose.copy()
        floor[:3, 3] += floor[:3, 2] * self.config.bin_wall
        return floor, self.bin_inner

    def in_bin(self) -> list[str]:
        """Objects lying inside the collection bin."""
        return self.in_region(*self.bin_region())

    def lowest_point(self, name: str) -> float:
        """Height of an object's lowest collision-mesh vertex now (m).

        PyBullet's AABB is no substitute: for a rotated compound mesh it is the box of the pieces' rotated boxes,
        up to 0.14 m below the real lowest point (a rake lifted 0.12 m would still count as on the floor).
        """
        vertices = _collision_vertices(self.specs[name].collision_mesh)
        pose = self.object_pose(name)
        return float(np.min(vertices @ pose[2, :3] + pose[2, 3]))

    def on_floor(self) -> list[str]:
        """Objects resting on the ground outside the bin: their lowest point is within the floor tolerance of it."""
        in_bin = set(self.in_bin())
        return [
            name
            for name in self.objects
            if name not in in_bin and self.lowest_point(name) < self.config.floor_tolerance
        ]

    def footprint(self, name: str) -> np.ndarray:
        """The convex outline (k, 2) of one object's collision mesh seen from above now, world x and y (m)."""
        points = world_points(self.specs[name].collision_mesh, self.object_pose(name))[:, :2]
        return points[ConvexHull(points).vertices]

    def bin_footprint(self) -> np.ndarray:
        """The bin's outline (4, 2) seen from above as it stands now, world x and y (m)."""
        half = np.array(self.config.bin_size[:2]) / 2.0
        corners = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * half
        pose = self.bin_pose
        return corners @ pose[:2, :2].T + pose[:2, 3]

    def near(self, point: Sequence[float], radius: float) -> list[str]:
        """Objects on the floor whose centre lies within ``radius`` of a ground point (x, y)."""
        out = []
        for name in self.on_floor():
            position = self.object_pose(name)[:3, 3]
            if math.hypot(position[0] - point[0], position[1] - point[1]) <= radius:
                out.append(name)
        return out


@functools.cache
def _collision_vertices(path: Path) -> np.ndarray:
    """The vertices (n, 3) of an object's collision pieces in its own frame, read once per file."""
    mesh = load_mesh(path)
    return np.ascontiguousarray(mesh.vertices, dtype=float)


def world_points(collision_mesh: Path, pose: np.ndarray) -> np.ndarray:
    """An object's collision-mesh vertices (n, 3) in the world, for the object at the 4x4 ``pose``."""
    return _collision_vertices(collision_mesh) @ pose[:3, :3].T + pose[:3, 3]


def material_friction(friction: ObjectFrictionConfig, material: str) -> tuple[float, float]:
    """The spinning and rolling friction (m) the configuration gives one material of ``MATERIALS``.

    Raises:
        KeyError: for a material the configuration does not list.
    """
    table = {
        "plastic_film": (friction.spinning_plastic_film, friction.rolling_plastic_film),
        "plastic": (friction.spinning_plastic, friction.rolling_plastic),
        "aluminium": (friction.spinning_aluminium, friction.rolling_aluminium),
        "paper": (friction.spinning_paper, friction.rolling_paper),
        "steel": (friction.spinning_steel, friction.rolling_steel),
        "steel_tube": (friction.spinning_steel_tube, friction.rolling_steel_tube),
        "wood": (friction.spinning_wood, friction.rolling_wood),
        "rubber": (friction.spinning_rubber, friction.rolling_rubber),
        "fruit_skin": (friction.spinning_fruit_skin, friction.rolling_fruit_skin),
    }
    if material not in table:
        raise KeyError(f"object_friction has no material {material!r}")
    return table[material]


def apply_friction(client: int, body: int, spec: ObjectSpec, friction: ObjectFrictionConfig) -> None:
    """Give a loaded object its material's spinning and rolling friction from the configuration."""
    spinning, rolling = material_friction(friction, spec.material)
    p.changeDynamics(body, -1, spinningFriction=spinning, rollingFriction=rolling, physicsClientId=client)


def _object_rotation(spec: ObjectSpec, rng: np.random.Generator) -> np.ndarray:
    yaw = Rotation.from_euler("z", rng.uniform(-math.pi, math.pi))
    if spec.rest == "side":
        return (yaw * Rotation.from_euler("x", math.pi / 2)).as_matrix()
    if spec.rest == "any":
        return Rotation.random(random_state=rng).as_matrix()
    return yaw.as_matrix()


def _build_bin(client: int, config: SceneConfig, drop: Sequence[float]) -> tuple[int, tuple]:
    length, width, height = config.bin_size
    t = config.bin_wall
    halves = [
        (length / 2, width / 2, t / 2),  # floor
        (t / 2, width / 2, height / 2),
        (t / 2, width / 2, height / 2),
        (length / 2 - t, t / 2, height / 2),
        (length / 2 - t, t / 2, height / 2),
    ]
    centres = [
        (0, 0, t / 2),
        (-(length - t) / 2, 0, height / 2),
        ((length - t) / 2, 0, height / 2),
        (0, -(width - t) / 2, height / 2),
        (0, (width - t) / 2, height / 2),
    ]
    col = p.createCollisionShapeArray(
        [p.GEOM_BOX] * 5, halfExtents=halves, collisionFramePositions=centres, physicsClientId=client
    )
    vis = p.createVisualShapeArray(
        [p.GEOM_BOX] * 5,
        halfExtents=halves,
        visualFramePositions=centres,
        rgbaColors=[_BIN_RGBA] * 5,
        physicsClientId=client,
    )
    pose = planar_matrix(drop[0], drop[1], 0.0)
    body = p.createMultiBody(config.bin_mass, col, vis, basePosition=pose[:3, 3].tolist(), physicsClientId=client)
    return body, (length - 2 * t, width - 2 * t, height - t)


def _spawn_height(client: int, bodies: Sequence[int], lo: Sequence[float], hi: Sequence[float]) -> float:
    """Top of the highest placed body whose footprint overlaps the box [lo, hi] in x and y (0: bare ground)."""
    top = 0.0
    for body in bodies:
        (bx0, by0, _), (bx1, by1, bz1) = p.getAABB(body, physicsClientId=client)
        if bx0 <= hi[0] and bx1 >= lo[0] and by0 <= hi[1] and by1 >= lo[1]:
            top = max(top, bz1)
    return top


def build_scene(
    client: int,
    world: WorldSpec,
    object_set: str,
    seed: int | np.random.Generator,
    pick: Sequence[float] | None = None,
    drop: Sequence[float] | None = None,
    config: SceneConfig | None = None,
    ground: bool = True,
    friction: ObjectFrictionConfig | None = None,
) -> Scene:
    """Build the world's static geometry, a settled pile of ``object_set`` at the pick point and the bin.

    Args:
        client: PyBullet client id (gravity and time step already set by the caller).
        world: the world description.
        object_set: bags, garbage, tools or fruits.
        seed: a seed or a generator for the pile's layout.
        pick: pile centre (x, y); the world's default when None.
        drop: bin centre (x, y); the world's default when None.
        config: scene parameters; the defaults when None.
        ground: also create the ground (leave it to the caller's world when False).
        friction: the objects' spinning and rolling friction per material; the defaults when None.

    Raises:
        InputError: for an unknown set, or a pick or drop point without room for the pile or bin.
    """
    config = config or SceneConfig()
    friction = friction or ObjectFrictionConfig()
    if object_set not in SET_NAMES:
        raise InputError(f"object set {object_set!r} is unknown; use one of {', '.join(SET_NAMES)}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    pick_x, pick_y = (float(v) for v in (world.pick if pick is None else pick))
    drop_x, drop_y = (float(v) for v in (world.drop if drop is None else drop))
    pick_xy, drop_xy = (pick_x, pick_y), (drop_x, drop_y)
    if not world.is_free(*pick_xy, radius=config.pile_radius):
        raise InputError(
            f"pick point ({pick_xy[0]:g}, {pick_xy[1]:g}) in world {world.name!r}: no room for a pile "
            f"of radius {config.pile_radius:g} m (an obstacle or the block's edge is closer); move it"
        )
    bin_radius = math.hypot(*config.bin_size[:2]) / 2
    if not world.is_free(*drop_xy, radius=bin_radius):
        raise InputError(
            f"drop point ({drop_xy[0]:g}, {drop_xy[1]:g}) in world {world.name!r}: no room for the "
            f"{config.bin_size[0]:g} x {config.bin_size[1]:g} m bin; move it into free space"
        )
    static_bodies = world.build(client, ground=ground)
    bin_body, bin_inner = _build_bin(client, config, drop_xy)

    dt = p.getPhysicsEngineParameters(physicsClientId=client)["fixedTimeStep"]
    specs = list(OBJECT_SETS[object_set])
    order = rng.permutation(len(specs))
    objects: dict[str, int] = {}
    placed: list[int] = []
    side_by_side = object_set in config.side_by_side_sets
    for index in order:
        spec = specs[int(index)]
        rotation = _object_rotation(spec, rng)
        radius = config.pile_radius * math.sqrt(rng.uniform())
        angle = rng.uniform(-math.pi, math.pi)
        xy = np.array(pick_xy) + radius * np.array([math.cos(angle), math.sin(angle)])
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = rotation, (xy[0], xy[1], 0.0)
        body = load_object(client, spec, pose)
        apply_friction(client, body, spec, friction)
        if side_by_side:
            free_xy = _beside(client, world, body, placed, np.array(pick_xy), xy, config, rng)
            if free_xy is not None:
                pose[:2, 3] = free_xy
                position, orientation = matrix_to_pose(pose)
                p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=client)
        # The object frame is its centre of mass, not its box centre: lift it by its actual lowest point.
        lo, hi = p.getAABB(body, physicsClientId=client)
        pose[2, 3] = _spawn_height(client, placed, lo, hi) + config.drop_height - lo[2]
        position, orientation = matrix_to_pose(pose)
        p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=client)
        objects[spec.name] = body
        placed.append(body)
        for _ in range(int(round(config.spawn_interval_s / dt))):
            p.stepSimulation(physicsClientId=client)
    _settle(client, placed, config, dt)
    return Scene(
        client=client,
        world=world,
        static_bodies=static_bodies,
        objects=objects,
        specs={s.name: s for s in specs},
        bin_body=bin_body,
        bin_inner=bin_inner,
        pick=pick_xy,
        drop=drop_xy,
        start=Pose2D(*world.start),
        config=config,
    )


# Side by side: rings of candidate places, each this much (m) farther out than the last, this many per ring.
_RING_STEP = 0.05
_RING_PLACES = 16
_RINGS = 30


def _beside(
    client: int,
    world: WorldSpec,
    body: int,
    placed: Sequence[int],
    pick: np.ndarray,
    first: np.ndarray,
    config: SceneConfig,
    rng: np.random.Generator,
) -> np.ndarray | None:
    """The place (x, y) for ``body`` nearest the pick point where its footprint clears every placed one's.

    ``first`` (the place drawn for a heap) when it is clear already; else rings farther and farther out
    from the pick point, at angles drawn from ``rng``, each place in free space of the world. None when
    no place up to the last ring is clear (the body is then heaped as in any other set).
    """
    lo, hi = (np.array(v[:2]) for v in p.getAABB(body, physicsClientId=client))
    centre = np.array(p.getBasePositionAndOrientation(body, physicsClientId=client)[0][:2])
    low, high = lo - centre, hi - centre  # the footprint about the body's position
    others = [tuple(np.array(v[:2]) for v in p.getAABB(b, physicsClientId=client)) for b in placed]
    gap = config.side_by_side_gap
    reach = float(np.linalg.norm(np.maximum(-low, high)))

    def clear(xy: np.ndarray) -> bool:
        a0, a1 = xy + low - gap, xy + high + gap
        if any(bool(np.all(a0 <= b1) and np.all(a1 >= b0)) for b0, b1 in others):
            return False
        return world.is_free(float(xy[0]), float(xy[1]), radius=reach)

    if clear(first):
        return first
    for ring in range(1, _RINGS + 1):
        radius = ring * _RING_STEP
        for angle in rng.uniform(-math.pi, math.pi, _RING_PLACES):
            xy = pick + radius * np.array([math.cos(angle), math.sin(angle)])
            if clear(xy):
                return xy
    return None


def _settle(client: int, bodies: Sequence[int], config: SceneConfig, dt: float) -> None:
    """Step until every body is slower than the settle speed (checked every settle_check_s) or time runs out."""
    check_every = max(1, int(round(config.settle_check_s / dt)))
    for step in range(int(round(config.settle_time_s / dt))):
        p.stepSimulation(physicsClientId=client)
        if step % check_every == check_every - 1:
            speeds = [np.linalg.norm(p.getBaseVelocity(b, physicsClientId=client)[0]) for b in bodies]
            if max(speeds, default=0.0) < config.settle_speed:
                return
