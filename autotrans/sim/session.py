"""One simulated trial's world, put together: the street, the pile, the bin, the robot with its sensors, the wind.

Everything is rebuilt from scratch per seed (PyBullet's restored states are not always identical),
so a session is a pure function of (config, seed, world, object set, pick and drop points).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p
from PIL import Image, ImageDraw

from autotrans.config import Config, RobotConfig
from autotrans.errors import InputError
from autotrans.files import save_image_atomic
from autotrans.interfaces import Pose2D
from autotrans.sim.disturbances import Wind, let_rest, wind_for_scene
from autotrans.sim.scene import Scene, build_scene
from autotrans.sim.sensors import robot_sensors
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.snapshot import FrameRecorder, render_rgb
from autotrans.sim.world import World
from autotrans.sim.worlds import WorldSpec, load_world

ROBOT_PLACES = ("start", "pick", "drop")


@dataclass
class SimSession:
    """A built world with its robot, ready to step."""

    world: World
    spec: WorldSpec
    scene: Scene
    robot: SimRobot
    wind: Wind

    def close(self) -> None:
        """Disconnect from PyBullet."""
        self.world.close()

    def __enter__(self) -> SimSession:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def basket_pose(self) -> np.ndarray:
        """4x4 world pose of the basket's inside bottom centre (z up)."""
        return basket_region(self.robot, self.world.config.robot)[0]

    def in_basket(self) -> list[str]:
        """The objects in the basket: centre over its floor, at most ``scene.basket_heap_height`` above its rim."""
        config = self.world.config
        # Objects heaped above the shallow basket's rim are in it too.
        return self.scene.in_region(*basket_region(self.robot, config.robot), above=config.scene.basket_heap_height)

    def ground_truth(self) -> dict[str, object]:
        """Where every object is now (in the bin, in the basket, on the floor) and the robot's collisions."""
        return {
            "objects": sorted(self.scene.objects),
            "in_bin": sorted(self.scene.in_bin()),
            "in_basket": sorted(self.in_basket()),
            "on_floor": sorted(self.scene.on_floor()),
            "robot_pose": str(self.robot.base_pose()),
            "robot_collisions": self.robot.collision_count,
        }

    def remove_bin(self) -> None:
        """Take the collection bin out of the world, as for a map survey: a prior map holds the streets, not the bin.

        The session's ground truth about the bin (``ground_truth``'s objects in the bin) is meaningless afterwards.
        """
        p.removeBody(self.scene.bin_body, physicsClientId=self.world.client)

    def chase_frame(self, recorder: FrameRecorder) -> None:
        """Add one chase-camera frame of the robot to ``recorder``."""
        aim = self.robot.base_matrix()[:3, 3] + np.array([0.0, 0.0, 0.5])
        recorder.capture(aim, math.degrees(self.robot.base_pose().yaw) + 35.0)

    def snapshot(self, path: str | Path, width: int = 1280, height: int = 720) -> Path:
        """A picture of the scene: the robot with its basket (chase camera) beside the pile and the bin.

        Two panels side by side: a chase camera behind the robot looking at the pile, and a camera
        at the drop point looking at the bin; one panel when the robot works at the drop point.
        """
        robot_xy = self.robot.base_matrix()[:2, 3]
        heading = math.degrees(self.robot.base_pose().yaw)
        pile = np.array([*self.scene.pick, 0.0])
        toward = pile[:2] - robot_xy
        # Aim between the robot and the pile when they are close; at the robot otherwise.
        aim = np.array([*(robot_xy + 0.5 * toward if np.linalg.norm(toward) < 4.0 else robot_xy), 0.5])
        bin_xyz = self.scene.bin_pose[:3, 3] + np.array([0.0, 0.0, 0.5])
        panel = (width // 2, height)
        left = render_rgb(self.world.client, aim.tolist(), *panel, 4.5, heading + 60.0, 50.0)
        right = render_rgb(self.world.client, bin_xyz.tolist(), *panel, 4.0, heading + 35.0, 35.0)
        image = Image.new("RGB", (panel[0] * 2, panel[1]))
        image.paste(Image.fromarray(left), (0, 0))
        image.paste(Image.fromarray(right), (panel[0], 0))
        draw = ImageDraw.Draw(image)
        draw.text((12, 10), "robot, basket and pile at the pick point", fill=(255, 255, 255))
        draw.text((panel[0] + 12, 10), "collection bin at the drop point", fill=(255, 255, 255))
        return save_image_atomic(image, path)


def basket_region(robot: SimRobot, config: RobotConfig) -> tuple[np.ndarray, tuple[float, float, float]]:
    """The basket's inside now: the 4x4 world pose of its inside bottom centre (z up) and its inside size (m)."""
    offset = np.eye(4)
    offset[:3, 3] = [config.basket_xy[0], config.basket_xy[1], config.base_size[2]]
    return robot.base_matrix() @ offset, config.basket_size


def approach_pose(scene: Scene, config: Config, at: str = "pick") -> Pose2D:
    """Where the robot stands to work at the pick point (or the drop point): facing it, the point in its cameras' view.

    The heading is that of the straight line from the world's start to the point. The base's footprint,
    grown by ``scene.start_clearance``, keeps clear of every object's footprint as the objects lie now
    (their collision meshes seen from above): where the nominal place would overlap one, the pose backs
    off along the approach in steps of ``scene.start_backoff_step``. (The arm at home sits above the
    deck, higher than any pile object, so the base's outline is the robot's.)

    Raises:
        InputError: when no place within ``scene.start_max_backoff`` of the nominal one is clear.
    """
    target = scene.pick if at == "pick" else scene.drop
    distance = config.robot.camera_target[0]
    yaw = math.atan2(target[1] - scene.start.y, target[0] - scene.start.x)
    half = np.array(config.robot.base_size[:2]) / 2.0 + config.scene.start_clearance
    footprints = [scene.footprint(name) for name in scene.objects]
    step = config.scene.start_backoff_step
    for index in range(int(math.floor(config.scene.start_max_backoff / step + 1e-9)) + 1):
        back = distance + index * step
        pose = Pose2D(target[0] - back * math.cos(yaw), target[1] - back * math.sin(yaw), yaw)
        if not any(footprint_overlaps_base(pose, half, outline) for outline in footprints):
            return pose
    raise InputError(
        f"no clear place for the robot at the {at} point ({target[0]:g}, {target[1]:g}): objects lie within "
        f"{config.scene.start_clearance:g} m of the base even {config.scene.start_max_backoff:g} m back along "
        "the approach; raise scene.start_max_backoff or start the robot elsewhere"
    )


def footprint_overlaps_base(pose: Pose2D, half: np.ndarray, outline: np.ndarray) -> bool:
    """Whether a convex outline (k, 2) in the world overlaps the rectangle of half-sizes ``half`` centred at ``pose``.

    The separating-axis test: two convex shapes are apart exactly when their projections onto one of
    the rectangle's two axes or one of the outline's edge normals do not overlap.
    """
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    # The outline in the base frame, where the rectangle is [-hx, hx] x [-hy, hy].
    shifted = outline - np.array([pose.x, pose.y])
    local = np.column_stack([c * shifted[:, 0] + s * shifted[:, 1], -s * shifted[:, 0] + c * shifted[:, 1]])
    if np.any(local.min(axis=0) > half) or np.any(local.max(axis=0) < -half):
        return False
    edges = np.roll(local, -1, axis=0) - local
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    for normal in normals:
        if not np.any(normal):
            continue
        reach = half[0] * abs(normal[0]) + half[1] * abs(normal[1])
        projected = local @ normal
        if projected.min() > reach or projected.max() < -reach:
            return False
    return True


def base_circumscribed_radius(config: Config) -> float:
    """The radius of the smallest circle about the base's centre that holds the whole base (m)."""
    return 0.5 * math.hypot(config.robot.base_size[0], config.robot.base_size[1])


def check_start_pose(spec: WorldSpec, pose: Pose2D, config: Config) -> None:
    """Refuse a start pose that is not finite or where the base, at any heading, would touch an obstacle.

    Raises:
        InputError: naming the pose, the world and the fix.
    """
    if not all(math.isfinite(value) for value in (pose.x, pose.y, pose.yaw)):
        raise InputError(f"robot start {pose}: give finite numbers x;y;yaw in metres and radians")
    radius = base_circumscribed_radius(config)
    if not spec.is_free(pose.x, pose.y, radius=radius):
        raise InputError(
            f"robot start {pose}: the base (radius {radius:.2f} m) does not fit there in world {spec.name!r} "
            "(an obstacle or the block's edge is too near); move the start into free street space"
        )


def check_start_clear_of_scene(scene: Scene, pose: Pose2D, config: Config) -> None:
    """Refuse an explicit start pose whose base would overlap the pile's objects or the bin as they lie.

    Raises:
        InputError: naming the pose, what it overlaps and the fix.
    """
    half = np.array(config.robot.base_size[:2]) / 2.0
    hit = [name for name in scene.objects if footprint_overlaps_base(pose, half, scene.footprint(name))]
    if footprint_overlaps_base(pose, half, scene.bin_footprint()):
        hit.append("the bin")
    if hit:
        raise InputError(
            f"robot start {pose}: the base would overlap {', '.join(hit)} (the pile at the pick point "
            f"({scene.pick[0]:g}, {scene.pick[1]:g}) or the bin at the drop point ({scene.drop[0]:g}, "
            f"{scene.drop[1]:g})); start the robot clear of them, or use the pick or drop place"
        )


def open_session(
    config: Config,
    seed: int,
    world: str = "dock",
    object_set: str = "garbage",
    pick: Sequence[float] | None = None,
    drop: Sequence[float] | None = None,
    gui: bool = False,
    robot_at: str | Pose2D = "start",
) -> SimSession:
    """Build the world ``world`` with ``object_set`` piled at the pick point, the bin at the drop point and the robot.

    Args:
        config: the configuration.
        seed: fixes the pile, the sensor noise, the wind and the odometry errors.
        world: a world name (``assets/worlds``) or a world file.
        object_set: bags, garbage, tools or fruits.
        pick: the pile's centre (x, y); the world's default when None.
        drop: the bin's centre (x, y); the world's default when None.
        gui: open PyBullet's window.
        robot_at: where the robot starts: the world's ``start``, at work in front of the ``pick`` or ``drop``
            point (:func:`approach_pose`), or at an explicit pose (x, y, yaw) in world metres.

    Raises:
        InputError: for an unknown world or object set, a broken world file, a pick or drop point
            without room (inside a wall, off the block), or a start pose where the base does not fit.
    """
    if isinstance(robot_at, str) and robot_at not in ROBOT_PLACES:
        raise InputError(f"robot_at={robot_at!r}: choose one of {', '.join(ROBOT_PLACES)}")
    spec = load_world(world)
    if isinstance(robot_at, Pose2D):
        check_start_pose(spec, robot_at, config)
    sim = World(config, seed, gui=gui)
    try:
        # One ground, the World's, with the world file's asphalt.
        sim.set_ground_friction(spec.ground_friction)
        scene = build_scene(
            sim.client,
            spec,
            object_set,
            sim.rng("scene"),
            pick,
            drop,
            config.scene,
            ground=False,
            friction=config.object_friction,
        )
        if isinstance(robot_at, Pose2D):
            check_start_clear_of_scene(scene, robot_at, config)
            start = robot_at
        else:
            start = scene.start if robot_at == "start" else approach_pose(scene, config, robot_at)
        robot = SimRobot(sim, start)
        lidar, cameras = robot_sensors(
            sim.client,
            robot.base_matrix,
            lambda: robot.link_matrix("tool0"),
            config.robot,
            config.lidar,
            config.camera,
            sim.rng,
            ignore_body=robot.body_id,
            profile=config.disturbances.active(),
            clock=sim.clock.now,
        )
        robot.attach_sensors(lidar, cameras)
        # After the pile has settled: from here on an object lying still for Bullet's 2 s sleeps until woken.
        let_rest(sim.client, list(scene.objects.values()), config.rest)
        basket = functools.partial(basket_region, robot, config.robot)
        wind = wind_for_scene(scene, config.disturbances, sim.rng("wind"), config.rest, containers=(basket,))
        sim.add_physics_callback(wind)
    except BaseException:
        sim.close()
        raise
    return SimSession(sim, spec, scene, robot, wind)
