"""The FCL collision model that prunes grasps has the simulated robot's shapes, where the simulated links are."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p

from autotrans.config import Config
from autotrans.interfaces import Pose2D
from autotrans.robot_geometry import pose_matrix, robot_geometry
from autotrans.sim import urdf
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World
from autotrans.skills.manipulation.collision import CollisionScene

TOLERANCE = 1e-6  # m, and for rotation matrix entries


def urdf_collision_shapes(text: str) -> dict[str, list[tuple[str, tuple[float, ...], np.ndarray]]]:
    """Each link's collision shapes in a URDF document: (kind, size, 4x4 pose in the link frame)."""
    shapes: dict[str, list[tuple[str, tuple[float, ...], np.ndarray]]] = {}
    for link in ET.fromstring(text).iter("link"):
        rows = shapes.setdefault(link.attrib["name"], [])
        for collision in link.iter("collision"):
            origin, holder = collision.find("origin"), collision.find("geometry")
            assert origin is not None and holder is not None
            xyz = [float(v) for v in origin.attrib["xyz"].split()]
            rpy = [float(v) for v in origin.attrib["rpy"].split()]
            [geometry] = list(holder)
            if geometry.tag == "box":
                size = tuple(float(v) for v in geometry.attrib["size"].split())
            else:
                size = (float(geometry.attrib["radius"]), float(geometry.attrib["length"]))
            rows.append((geometry.tag, size, pose_matrix(xyz, rpy)))
    return shapes


def test_the_urdf_holds_the_geometry_s_collision_shapes():
    config = Config()
    written = urdf_collision_shapes(urdf.build_urdf(config))
    geometry = robot_geometry(config.robot, config.arm, config.gripper)
    for link in geometry.links:
        expected = link.collision_shapes
        assert len(written[link.name]) == len(expected), link.name
        for (kind, size, pose), shape in zip(written[link.name], expected, strict=True):
            assert kind == shape.kind
            np.testing.assert_allclose(size, shape.size, atol=TOLERANCE)
            np.testing.assert_allclose(pose, shape.matrix(), atol=TOLERANCE)
    # Only the virtual planar-joint links are the URDF's own, and they have no shapes.
    assert {name for name, rows in written.items() if rows} == {link.name for link in geometry.links if link.shapes}


def test_collision_scene_shapes_are_the_simulated_links_shapes():
    config = Config()
    scene = CollisionScene.from_config(config)
    written = urdf_collision_shapes(urdf.urdf_path().read_text(encoding="utf-8"))
    rng = np.random.default_rng(4)
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(1.5, -2.0, 0.7))
        for _ in range(5):
            q = rng.uniform(-2.5, 2.5, 6)
            opening = float(rng.uniform(0.0, config.gripper.max_width))
            for joint, value in zip(robot.arm_joints, q, strict=True):
                p.resetJointState(robot.body_id, joint, value, physicsClientId=world.client)
            for joint in robot.finger_joints:
                p.resetJointState(robot.body_id, joint, opening / 2, physicsClientId=world.client)
            to_base = np.linalg.inv(robot.base_matrix())
            seen: dict[str, int] = {}
            for link, shape, pose in scene.shape_poses(q, opening):
                index = seen.get(link, 0)
                seen[link] = index + 1
                kind, size, local = written[link][index]
                assert kind == shape.kind, link
                np.testing.assert_allclose(shape.size, size, atol=TOLERANCE)
                simulated = to_base @ robot.link_matrix(link) @ local
                np.testing.assert_allclose(pose, simulated, atol=TOLERANCE, err_msg=f"{link} shape {index}")
            # Every collision shape of the simulated robot is in the scene, once.
            assert seen == {name: len(rows) for name, rows in written.items() if rows}
