from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
import trimesh
from bare_client import bare_client

from autotrans.config import CameraConfig, DisturbanceConfig, LidarConfig, SceneConfig
from autotrans.errors import InputError
from autotrans.sim.frames import planar_matrix
from autotrans.sim.scene import build_scene
from autotrans.sim.sensors import SimDepthCamera, SimLidar, look_at
from autotrans.sim.worlds import load_world

WORLD = load_world("dock")


def observe(object_set, seed):
    """Build a scene in a fresh client; return its object poses, a low lidar scan and a cloud of the pile."""
    with bare_client() as client:
        scene = build_scene(client, WORLD, object_set, seed)
        px, py = scene.pick
        lidar = SimLidar(
            client, lambda: planar_matrix(px - 1.2, py, 0.0, 0.05), LidarConfig(), np.random.default_rng(seed)
        )
        cam_pose = look_at(np.array([px - 1.0, py, 1.0]), np.array([px, py, 0.0]))
        camera = SimDepthCamera(
            "front", client, lambda: cam_pose, lambda: np.eye(4), CameraConfig(), np.random.default_rng(seed)
        )
        return scene.object_poses(), lidar.scan().ranges, camera.capture("world").points


def test_same_seed_same_scene_scan_and_cloud():
    poses_a, scan_a, cloud_a = observe("garbage", 11)
    poses_b, scan_b, cloud_b = observe("garbage", 11)
    assert poses_a.keys() == poses_b.keys()
    for name in poses_a:
        np.testing.assert_array_equal(poses_a[name], poses_b[name])
    np.testing.assert_array_equal(scan_a, scan_b)
    np.testing.assert_array_equal(cloud_a, cloud_b)
    poses_c, _, _ = observe("garbage", 12)
    assert any(not np.allclose(poses_a[n], poses_c[n]) for n in poses_a)


@pytest.mark.parametrize("object_set", ["bags", "garbage", "tools", "fruits"])
def test_pile_settles_around_the_pick_point(object_set):
    with bare_client() as client:
        scene = build_scene(client, WORLD, object_set, 3)
        poses = scene.object_poses()
        assert len(poses) == {"bags": 3, "garbage": 15, "tools": 4, "fruits": 6}[object_set]
        for name, body in scene.objects.items():
            speed = np.linalg.norm(p.getBaseVelocity(body, physicsClientId=client)[0])
            assert speed < 0.05, name
            assert np.hypot(*(poses[name][:2, 3] - scene.pick)) < 1.0, name
            assert 0.0 < poses[name][2, 3] < 0.5
        assert sorted(scene.near(scene.pick, 1.0)) == sorted(scene.on_floor())
        assert len(scene.on_floor()) >= len(poses) - 1  # at most one lies on top of another
        assert scene.in_bin() == []


def test_bags_stand_side_by_side_knot_up():
    # Dropped onto each other (side_by_side_sets empty) rigid bags tumble: some lie on their side or knot down.
    def tilts(config):
        angles = []
        for seed in (0, 1):
            with bare_client() as client:
                scene = build_scene(client, WORLD, "bags", seed, config=config)
                for body in scene.objects.values():
                    _, q = p.getBasePositionAndOrientation(body, physicsClientId=client)
                    up = np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3)[2, 2]
                    angles.append(np.degrees(np.arccos(np.clip(up, -1.0, 1.0))))
                if config.side_by_side_sets:
                    assert len(scene.on_floor()) == 3  # none on another
        return np.array(angles)

    assert tilts(SceneConfig()).max() < 20.0
    assert tilts(SceneConfig(side_by_side_sets=())).max() > 90.0


def test_bin_and_basket_queries():
    with bare_client() as client:
        scene = build_scene(client, WORLD, "fruits", 5)
        names = sorted(scene.objects)
        into_bin, into_basket = names[0], names[1]
        bx, by = scene.drop
        p.resetBasePositionAndOrientation(
            scene.objects[into_bin], [bx + 0.05, by - 0.05, 1.2], [0, 0, 0, 1], physicsClientId=client
        )
        # A stand-in basket: an open region on a static platform 0.8 m high, away from the pile.
        basket = planar_matrix(scene.pick[0] - 3.0, scene.pick[1], 0.3, 0.8)
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.3, 0.35, 0.4], physicsClientId=client)
        p.createMultiBody(0, col, basePosition=[basket[0, 3], basket[1, 3], 0.4], physicsClientId=client)
        p.resetBasePositionAndOrientation(
            scene.objects[into_basket], [basket[0, 3], basket[1, 3], 0.9], [0, 0, 0, 1], physicsClientId=client
        )
        for _ in range(360):
            p.stepSimulation(physicsClientId=client)
        assert scene.in_bin() == [into_bin]
        assert scene.in_region(basket, (0.51, 0.605, 0.195)) == [into_basket]
        assert into_bin not in scene.on_floor() and into_basket not in scene.on_floor()
        # The bin is 0.9 m high and open at the top.
        (x0, y0, z0), (x1, y1, z1) = p.getAABB(scene.bin_body, physicsClientId=client)
        assert (x1 - x0, y1 - y0, z1 - z0) == pytest.approx((0.6, 0.6, 0.9), abs=0.01)
        assert scene.bin_inner == pytest.approx((0.56, 0.56, 0.88))


def test_start_pose_and_bad_points():
    with bare_client() as client:
        with pytest.raises(InputError, match=r"pick point \(10, 27\).*no room"):
            build_scene(client, WORLD, "fruits", 0, pick=(10.0, 27.0))
        with pytest.raises(InputError, match=r"drop point \(12, 3.4\)"):
            build_scene(client, WORLD, "fruits", 0, drop=(12.0, 3.4))
        with pytest.raises(InputError, match="object set 'toys' is unknown"):
            build_scene(client, WORLD, "toys", 0)
        scene = build_scene(client, WORLD, "fruits", 0, pick=(10.0, 8.0), config=SceneConfig(pile_radius=0.1))
        assert scene.start.x == WORLD.start[0] and scene.start.yaw == WORLD.start[2]
        np.testing.assert_allclose(scene.start_matrix[:3, 3], (WORLD.start[0], WORLD.start[1], 0.0))
        assert all(np.hypot(*(m[:2, 3] - (10.0, 8.0))) < 0.6 for m in scene.object_poses().values())


def test_realistic_and_ideal_profiles_differ_only_in_noise():
    config = DisturbanceConfig()
    assert config.active() == config.realistic
    assert config.ideal.depth_noise_k == 1.0 and config.realistic.depth_noise_k == 3.0
    assert not config.ideal.lidar_bias and config.realistic.lidar_bias
    assert config.ideal.wind_mean_speed == 0.0 < config.realistic.wind_mean_speed
    assert config.ideal.odometry_drift == 0.0 < config.realistic.odometry_drift


def test_in_bin_follows_the_bin_when_it_moves():
    with bare_client() as client:
        scene = build_scene(client, WORLD, "fruits", 5)
        bx, by = scene.drop
        moved = (bx + 1.5, by + 0.5)
        p.resetBasePositionAndOrientation(
            scene.bin_body, [moved[0], moved[1], 0.0], p.getQuaternionFromEuler([0.0, 0.0, 0.4]), physicsClientId=client
        )
        name = sorted(scene.objects)[0]
        p.resetBasePositionAndOrientation(
            scene.objects[name], [moved[0] + 0.05, moved[1] - 0.05, 1.2], [0, 0, 0, 1], physicsClientId=client
        )
        for _ in range(360):
            p.stepSimulation(physicsClientId=client)
        np.testing.assert_allclose(scene.bin_pose[:2, 3], moved, atol=1e-9)
        assert scene.in_bin() == [name]
        assert name not in scene.on_floor()


def test_on_floor_uses_the_real_lowest_point_of_a_rotated_rake():
    with bare_client() as client:
        scene = build_scene(client, WORLD, "tools", 2)
        body = scene.objects["rake"]
        vertices = trimesh.load(scene.specs["rake"].collision_mesh, force="mesh", process=False).vertices
        x, y = WORLD.start[:2]  # free ground away from the pile
        tilted = p.getQuaternionFromEuler([0.3, 0.2, 0.7])
        rotation = np.array(p.getMatrixFromQuaternion(tilted)).reshape(3, 3)
        height = 0.12 - np.min(vertices @ rotation[2])  # the mesh's lowest point 0.12 m above the floor
        p.resetBasePositionAndOrientation(body, [x, y, height], tilted, physicsClientId=client)
        # PyBullet's loose box reaches below the floor tolerance, the mesh does not.
        assert p.getAABB(body, physicsClientId=client)[0][2] < scene.config.floor_tolerance
        assert "rake" not in scene.on_floor()
        for _ in range(720):
            p.stepSimulation(physicsClientId=client)
        pose = scene.object_pose("rake")
        assert abs(np.min(vertices @ pose[2, :3]) + pose[2, 3]) < 0.01  # resting
        assert "rake" in scene.on_floor()


def test_scene_queries_take_their_tolerances_from_the_scene_config():
    config = SceneConfig(floor_tolerance=0.5)
    with bare_client() as client:
        scene = build_scene(client, WORLD, "fruits", 1, config=config)
        assert scene.config is config
        name = sorted(scene.objects)[0]
        x, y = WORLD.start[:2]
        p.resetBasePositionAndOrientation(scene.objects[name], [x, y, 0.3], [0, 0, 0, 1], physicsClientId=client)
        assert name in scene.on_floor()  # 0.3 m up, within the 0.5 m tolerance
