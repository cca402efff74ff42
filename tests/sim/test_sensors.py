from __future__ import annotations

import dataclasses
import pkgutil

import numpy as np
import pybullet as p
import pytest
from bare_client import add_box, add_floor, add_robot_box, bare_client, pose

from autotrans.config import CameraConfig, DisturbanceConfig, LidarConfig
from autotrans.errors import InputError
from autotrans.interfaces import DepthCamera, Lidar
from autotrans.sim.sensors import SimDepthCamera, SimLidar, look_at, prepare_renderer

REALISTIC = DisturbanceConfig().realistic
IDEAL = DisturbanceConfig().ideal


@pytest.fixture
def client():
    with bare_client() as c:
        yield c


def lidar_at_front(client, robot, profile=REALISTIC, seed=0):
    return SimLidar(
        client,
        lambda: pose((0.80, 0.0, 0.40)),
        LidarConfig(),
        np.random.default_rng(seed),
        ignore_body=robot,
        profile=profile,
    )


def test_lidar_sees_wall_at_known_distance(client):
    add_floor(client)
    robot = add_robot_box(client)
    # A wall 5 m ahead of the lidar, its face at x = 5.80.
    add_box(client, (0.1, 10.0, 1.0), (5.90, 0.0, 1.0))
    lidar = lidar_at_front(client, robot)
    assert isinstance(lidar, Lidar)
    scan = lidar.scan()
    assert len(scan.ranges) == 381
    assert scan.angle_min == pytest.approx(-np.radians(95.0))
    assert scan.angles[-1] == pytest.approx(np.radians(95.0))
    ahead = np.abs(scan.angles) < np.radians(1.0)
    # Bias at most 25 mm, noise 7 mm: the forward beams lie within 25 + 4 sigma mm of 5.0 m.
    assert np.all(np.abs(scan.ranges[ahead] - 5.0) < 0.025 + 4 * 0.007)
    # Beams at +-60 deg hit the same plane at 5 / cos(60) = 10 m.
    side = np.argmin(np.abs(scan.angles - np.radians(60.0)))
    assert scan.ranges[side] == pytest.approx(10.0, abs=0.06)
    # Beams pointing backwards at +-95 deg do not reach the wall; they pass through the robot's own box.
    assert np.isinf(scan.ranges[0]) and np.isinf(scan.ranges[-1])


def test_lidar_ignores_only_its_own_body(client):
    add_floor(client)
    robot = add_robot_box(client)
    add_box(client, (0.1, 10.0, 1.0), (5.90, 0.0, 1.0))
    blind = SimLidar(
        client,
        lambda: pose((0.80, 0.0, 0.40)),
        LidarConfig(),
        np.random.default_rng(0),
        ignore_body=None,
        profile=IDEAL,
    )
    # Without ignoring the robot, the +-95 deg beams graze back into its box: 0.04 / sin(5 deg) = 0.46 m.
    ranges = blind.true_ranges()
    assert ranges[0] == pytest.approx(0.04 / np.sin(np.radians(5.0)), abs=0.01)
    assert ranges[-1] == pytest.approx(ranges[0], abs=1e-6)
    through = lidar_at_front(client, robot, IDEAL).true_ranges()
    assert np.isinf(through[0]) and np.isinf(through[-1])
    np.testing.assert_allclose(through[100:280], ranges[100:280])


def test_lidar_bias_is_per_sensor_and_switchable(client):
    add_floor(client)
    robot = add_robot_box(client)
    add_box(client, (0.1, 10.0, 1.0), (5.90, 0.0, 1.0))
    ideal = lidar_at_front(client, robot, IDEAL)
    errors = ideal.scan().ranges[150:230] - ideal.true_ranges()[150:230]
    assert abs(errors.mean()) < 0.004 and 0.004 < errors.std() < 0.010
    biased = lidar_at_front(client, robot, REALISTIC, seed=3)
    means = [np.mean(biased.scan().ranges[150:230] - biased.true_ranges()[150:230]) for _ in range(8)]
    # One bias for every scan of a sensor: the scan means differ only by the noise's mean (7 mm / sqrt(80)).
    assert np.std(means) < 0.002
    assert np.mean(means) == pytest.approx(biased.bias, abs=0.002)
    biases = [lidar_at_front(client, robot, REALISTIC, seed=seed).bias for seed in range(6)]
    assert all(abs(b) <= 0.025 for b in biases)
    assert np.std(biases) > 0.005  # another sensor (seed), another bias


def overhead_camera(client, config=None, profile=IDEAL, seed=0, renderer=None):
    config = config or CameraConfig()
    cam_pose = look_at(np.array([0.0, 0.0, 1.5]), np.array([0.0, 0.0, 0.0]), up=np.array([1.0, 0.0, 0.0]))
    return SimDepthCamera(
        "overhead",
        client,
        lambda: cam_pose,
        lambda: np.eye(4),
        config,
        np.random.default_rng(seed),
        profile=profile,
        renderer=renderer,
    )


def test_camera_sees_box_top_at_its_height(client):
    add_floor(client)
    add_box(client, (0.15, 0.10, 0.10), (0.05, -0.02, 0.10))  # top face at z = 0.20
    cam = overhead_camera(client, profile=REALISTIC)
    assert isinstance(cam, DepthCamera)
    assert cam.hfov_deg == pytest.approx(65.0, abs=1.5)
    cloud = cam.capture("base")
    assert cloud.frame == "base"
    np.testing.assert_allclose(cloud.viewpoints[0], [0.0, 0.0, 1.5], atol=1e-9)
    pts = cloud.points
    on_top = (np.abs(pts[:, 0] - 0.05) < 0.13) & (np.abs(pts[:, 1] + 0.02) < 0.08) & (pts[:, 2] > 0.1)
    assert on_top.sum() > 500
    sigma = cam.noise_sigma(np.array([1.3]))[0]
    assert np.median(pts[on_top, 2]) == pytest.approx(0.20, abs=0.003)
    assert np.std(pts[on_top, 2]) == pytest.approx(sigma, rel=0.3)
    floor = (np.abs(pts[:, 0]) > 0.3) & (pts[:, 2] < 0.1)
    assert np.median(pts[floor, 2]) == pytest.approx(0.0, abs=0.003)


def test_camera_frame_and_noise_scale(client):
    add_floor(client)
    cam = overhead_camera(client, profile=IDEAL)
    local = cam.capture("camera")
    assert local.frame == "overhead"
    np.testing.assert_allclose(local.viewpoints, np.zeros((1, 3)))
    # The floor is 1.5 m along the optical axis at the image centre.
    centre = np.hypot(local.points[:, 0], local.points[:, 1]) < 0.05
    assert np.median(local.points[centre, 2]) == pytest.approx(1.5, abs=0.002)
    k3 = dataclasses.replace(IDEAL, depth_noise_k=3.0)
    noisy = overhead_camera(client, profile=k3)
    assert noisy.noise_sigma(np.array([2.0]))[0] == pytest.approx(3 * cam.noise_sigma(np.array([2.0]))[0])
    # Intel's floor at 1280 wide (f ~ 1005 px): about 5.8 mm RMS at 2 m, rendered at 1280 or at the default 424.
    full = overhead_camera(client, config=CameraConfig(width=1280, height=720))
    assert full.noise_sigma(np.array([2.0]))[0] == pytest.approx(0.0058, abs=0.0003)
    assert cam.noise_sigma(np.array([2.0]))[0] == pytest.approx(0.0058, abs=0.0003)
    assert full.min_range == pytest.approx(0.45)
    # A camera modelled as the real 424-wide mode is three times noisier.
    small = overhead_camera(client, config=CameraConfig(modelled_width=424), profile=IDEAL)
    assert small.noise_sigma(np.array([2.0]))[0] == pytest.approx(0.0058 * 1280 / 424, rel=0.05)


def test_camera_sees_own_body_and_drops_too_close(client):
    add_floor(client)
    add_box(client, (0.2, 0.2, 0.2), (0.0, 0.0, 0.2))  # the robot's box: top at 0.40, 1.1 m below the camera
    cam_pose = look_at(np.array([0.0, 0.0, 1.5]), np.zeros(3), up=np.array([1.0, 0.0, 0.0]))
    cam = SimDepthCamera(
        "c", client, lambda: cam_pose, lambda: np.eye(4), CameraConfig(), np.random.default_rng(0), profile=IDEAL
    )
    pts = cam.capture("world").points
    # As a real camera, it sees the robot's own body: the self filter, not the sensor, removes it.
    on_box = pts[(np.abs(pts[:, 0]) < 0.18) & (np.abs(pts[:, 1]) < 0.18)]
    assert len(on_box) > 1000 and np.median(on_box[:, 2]) == pytest.approx(0.40, abs=0.003)
    close_pose = look_at(np.array([0.0, 0.0, 0.50]), np.zeros(3), up=np.array([1.0, 0.0, 0.0]))
    near = SimDepthCamera(
        "c", client, lambda: close_pose, lambda: np.eye(4), CameraConfig(), np.random.default_rng(0), profile=IDEAL
    )
    # Min-Z is the modelled 1280-wide mode's 0.45 m, whatever the render size: the box top 0.10 m away is dropped.
    assert near.min_range == pytest.approx(0.45, abs=1e-3)
    assert len(near.capture("world").points) == 0


def _object_on_floor(client, set_name: str, name: str) -> int:
    from autotrans.sim.objects import OBJECT_SETS, load_object

    spec = next(s for s in OBJECT_SETS[set_name] if s.name == name)
    body = load_object(client, spec, pose((0.0, 0.0, 0.3)))
    low = p.getAABB(body, physicsClientId=client)[0][2]
    p.resetBasePositionAndOrientation(body, (0.0, 0.0, 0.3 - low + 0.001), (0, 0, 0, 1), physicsClientId=client)
    return body


def _valid_on(camera, monkeypatch, region) -> tuple[int, int]:
    """Valid pixels in an image region with the material's holes, and without them."""
    import autotrans.sim.sensors as sensors

    with_holes = int(np.isfinite(camera.render()[region]).sum())
    with monkeypatch.context() as patch:
        patch.setattr(sensors, "depth_dropouts", lambda client: {})
        without = int(np.isfinite(camera.render()[region]).sum())
    return with_holes, without


def test_camera_has_depth_holes_on_a_black_bag_and_none_on_fruit(client, monkeypatch):
    from autotrans.sim.objects import MATERIALS
    from autotrans.sim.sensors import depth_dropouts

    add_floor(client)
    bag = _object_on_floor(client, "bags", "bag_small")
    cam = overhead_camera(client, profile=IDEAL, seed=4)
    assert depth_dropouts(client) == {bag: MATERIALS["plastic_film"].depth_dropout}
    # The bag (0.30 x 0.26 m) fills the middle of the image, 1.2 m below; the floor around it has no holes.
    h, w = cam.config.height, cam.config.width
    middle = (slice(h // 2 - 10, h // 2 + 10), slice(w // 2 - 10, w // 2 + 10))
    corner = (slice(0, 15), slice(0, 15))
    holes, full = _valid_on(cam, monkeypatch, middle)
    assert full == 400 and holes / full == pytest.approx(1.0 - MATERIALS["plastic_film"].depth_dropout, abs=0.1)
    assert _valid_on(cam, monkeypatch, corner) == (225, 225)
    # Deterministic from the camera's generator: the same seed, the same holes; another seed, others.
    first = np.isfinite(overhead_camera(client, profile=IDEAL, seed=4).render())
    again = np.isfinite(overhead_camera(client, profile=IDEAL, seed=4).render())
    other = np.isfinite(overhead_camera(client, profile=IDEAL, seed=5).render())
    np.testing.assert_array_equal(first, again)
    assert (first != other).any()
    p.removeBody(bag, physicsClientId=client)
    _object_on_floor(client, "fruits", "apple_1")
    assert depth_dropouts(client) == {}
    assert np.isfinite(cam.render()[middle]).all()  # the apple (7.5 cm) and the floor: no holes


def test_bad_renderer_choice_is_refused():
    c = p.connect(p.DIRECT)
    try:
        with pytest.raises(InputError, match="camera.renderer"):
            prepare_renderer(c, "vulkan")
    finally:
        p.disconnect(c)


def test_egl_and_tiny_give_the_same_cloud():
    if pkgutil.get_loader("eglRenderer") is None:
        pytest.skip("PyBullet's eglRenderer module is not in this wheel")
    clouds = {}
    for name in ("tiny", "egl"):
        c = p.connect(p.DIRECT)
        try:
            try:
                got = prepare_renderer(c, name)
            except InputError as error:
                pytest.skip(f"EGL plugin does not load here: {error}")
            assert got == name
            add_floor(c)
            add_box(c, (0.15, 0.10, 0.10), (0.05, -0.02, 0.10))
            clouds[name] = overhead_camera(c, profile=dataclasses.replace(IDEAL, depth_noise_k=0.0)).capture("world")
        finally:
            p.disconnect(c)
    a, b = clouds["tiny"].points, clouds["egl"].points
    assert abs(len(a) - len(b)) < 0.01 * len(a)
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(a).query(b)
    assert np.percentile(dist, 99) < 0.01


def test_robot_sensor_set_follows_the_base(client):
    from autotrans.config import Config
    from autotrans.sim.frames import planar_matrix
    from autotrans.sim.sensors import robot_sensors

    config = Config()
    add_floor(client)
    robot = add_robot_box(client)
    add_box(client, (0.1, 0.1, 0.1), (1.35, 0.0, 0.1))  # a 20 cm cube on the fixed cameras' target
    add_box(client, (0.1, 10.0, 1.0), (5.90, 0.0, 1.0))
    state = {"base": np.eye(4)}
    flange = planar_matrix(1.2, 0.0, 0.0, 0.9)
    flange[:3, :3] = np.diag([1.0, -1.0, -1.0])  # tool axis pointing down
    lidar, cameras = robot_sensors(
        client,
        lambda: state["base"],
        lambda: state["base"] @ flange,
        config.robot,
        config.lidar,
        config.camera,
        lambda name: np.random.default_rng(len(name)),
        ignore_body=robot,
        profile=IDEAL,
    )
    assert set(cameras) == {"left", "right", "hand"}
    for name in ("left", "right"):
        cloud = cameras[name].capture("base")
        np.testing.assert_allclose(cloud.viewpoints[0], getattr(config.robot, f"{name}_camera_position"), atol=1e-9)
        top = cloud.points[(np.abs(cloud.points[:, 0] - 1.35) < 0.08) & (np.abs(cloud.points[:, 1]) < 0.08)]
        assert np.median(top[:, 2]) == pytest.approx(0.20, abs=0.005)
    hand = cameras["hand"].capture("base")
    assert np.median(hand.points[np.abs(hand.points[:, 0] - 1.2) < 0.03, 2]) == pytest.approx(0.0, abs=0.01)
    assert lidar.true_ranges()[190] == pytest.approx(5.0, abs=1e-3)
    # Turn the robot's pose by 90 degrees (the box is moved with it): the wall is out of the lidar's forward view.
    state["base"] = planar_matrix(0.0, 0.0, np.pi / 2)
    p.resetBasePositionAndOrientation(
        robot, [0, 0, 0.415], p.getQuaternionFromEuler([0, 0, np.pi / 2]), physicsClientId=client
    )
    assert lidar.true_ranges()[190] > 6.0


@pytest.mark.parametrize("frame", ["world", "base", "camera"])
def test_camera_puts_an_off_centre_box_where_it_is(client, frame):
    # Off centre in both image axes, so a cloud mirrored left-right or up-down lands elsewhere.
    centre = np.array([0.3, 0.15, 0.01])
    add_box(client, (0.05, 0.05, 0.01), centre)  # thin: the points are its top face
    cam = overhead_camera(client, profile=IDEAL)
    cloud = cam.capture(frame)
    points = cloud.points
    if frame == "camera":  # back to the world: the optical frame's pose
        pose = cam.pose_fn()
        points = points @ pose[:3, :3].T + pose[:3, 3]
    assert len(points) > 200
    np.testing.assert_allclose(points.mean(axis=0)[:2], centre[:2], atol=0.01)
    assert points.mean(axis=0)[2] == pytest.approx(0.02, abs=0.005)


def test_auto_renderer_takes_the_tinyrenderer_for_small_images_and_egl_for_large_ones():
    c = p.connect(p.DIRECT)
    try:
        assert prepare_renderer(c, "auto", pixels=320 * 180, egl_min_pixels=230_400) == "tiny"
    finally:
        p.disconnect(c)
    c = p.connect(p.DIRECT)
    try:
        large = prepare_renderer(c, "auto", pixels=1280 * 720, egl_min_pixels=230_400)
        assert large in ("egl", "tiny")  # tiny only where the EGL plugin cannot load
        import pkgutil

        if pkgutil.get_loader("eglRenderer") is not None:
            assert large == "egl"
    finally:
        p.disconnect(c)
