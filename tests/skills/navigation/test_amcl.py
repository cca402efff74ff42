from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from autotrans.config import AmclConfig, Config
from autotrans.interfaces import LaserScan, Pose2D, wrap_angle
from autotrans.skills.navigation.amcl import ParticleFilter, cluster_particles, kld_limit, sample_odometry_motion
from autotrans.skills.navigation.grid import GridGeometry, OccupancyGrid

RESOLUTION = 0.05
# A 10 x 8 m room (walls 0.2 m thick) with furniture placed without symmetry: (x0, y0, x1, y1) in metres.
ROOM = (10.0, 8.0)
RECTANGLES = [
    (0.0, 0.0, 10.0, 0.2),
    (0.0, 7.8, 10.0, 8.0),
    (0.0, 0.0, 0.2, 8.0),
    (9.8, 0.0, 10.0, 8.0),
    (1.5, 5.5, 3.5, 6.5),  # a table in the north-west
    (6.0, 1.6, 6.6, 3.2),  # a shelf in the south-east
    (7.5, 5.8, 8.3, 6.6),  # a cabinet in the north-east
    (3.8, 2.0, 4.2, 2.4),  # a pillar
]
LIDAR_IN_BASE = Pose2D(0.8, 0.0, 0.0)
BEAMS = 381
FOV = math.radians(190.0)
RANGE_MAX = 80.0


def room_map(rectangles=RECTANGLES) -> OccupancyGrid:
    geometry = GridGeometry(int(ROOM[0] / RESOLUTION), int(ROOM[1] / RESOLUTION), RESOLUTION)
    xs = (np.arange(geometry.width) + 0.5) * RESOLUTION
    ys = (np.arange(geometry.height) + 0.5) * RESOLUTION
    gx, gy = np.meshgrid(xs, ys)
    data = np.zeros(geometry.shape, dtype=np.int8)
    for x0, y0, x1, y1 in rectangles:
        data[(gx >= x0) & (gx <= x1) & (gy >= y0) & (gy <= y1)] = 100
    return OccupancyGrid(geometry, data)


def cast(
    pose: Pose2D, rng: np.random.Generator | None = None, rectangles=RECTANGLES, sigma: float = 0.007
) -> LaserScan:
    """An LMS511-like scan from the lidar of a robot at ``pose``: exact ray-rectangle hits plus range noise."""
    lidar = pose.compose(LIDAR_IN_BASE)
    angles = -FOV / 2 + FOV / (BEAMS - 1) * np.arange(BEAMS)
    dx, dy = np.cos(lidar.yaw + angles), np.sin(lidar.yaw + angles)
    ranges = np.full(BEAMS, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for x0, y0, x1, y1 in rectangles:
            tx0, tx1 = (x0 - lidar.x) / dx, (x1 - lidar.x) / dx
            ty0, ty1 = (y0 - lidar.y) / dy, (y1 - lidar.y) / dy
            near = np.maximum(np.minimum(tx0, tx1), np.minimum(ty0, ty1))
            far = np.minimum(np.maximum(tx0, tx1), np.maximum(ty0, ty1))
            hit = (near <= far) & (far > 0)
            ranges = np.where(hit, np.minimum(ranges, np.maximum(near, 0.0)), ranges)
    if rng is not None:
        finite = np.isfinite(ranges)
        ranges[finite] += rng.normal(0.0, sigma, int(finite.sum()))
    return LaserScan(ranges, -FOV / 2, FOV / (BEAMS - 1), 0.05, RANGE_MAX, frame="lidar")


class Drive:
    """A robot driving a loop in the room, with odometry that drifts (scale and random walk)."""

    # Clear of the furniture: the lidar, 0.8 m ahead, stays out of it too.
    WAYPOINTS = [(2.0, 2.0), (5.0, 1.0), (8.3, 1.0), (8.6, 4.5), (5.5, 4.6), (4.8, 4.8), (1.2, 4.6), (1.4, 2.4)]

    def __init__(self, start: Pose2D, rng: np.random.Generator, drift: float = 1.0) -> None:
        self.true = start
        self.odom = Pose2D(0.0, 0.0, 0.0)
        self.rng = rng
        self.drift = drift
        self.target = 1

    def step(self, dt: float = 0.1, speed: float = 0.5) -> None:
        tx, ty = self.WAYPOINTS[self.target % len(self.WAYPOINTS)]
        if math.hypot(tx - self.true.x, ty - self.true.y) < 0.3:
            self.target += 1
            tx, ty = self.WAYPOINTS[self.target % len(self.WAYPOINTS)]
        error = wrap_angle(math.atan2(ty - self.true.y, tx - self.true.x) - self.true.yaw)
        w = max(-1.0, min(1.0, 2.0 * error))
        v = speed if abs(error) < 0.6 else 0.05
        moved = Pose2D(v * dt, 0.0, w * dt)
        self.true = self.true.compose(moved)
        noisy = Pose2D(
            moved.x * (1 + 0.01 * self.drift) + self.drift * 0.01 * math.sqrt(abs(moved.x)) * self.rng.normal(),
            0.0,
            moved.yaw * (1 + 0.02 * self.drift) + self.drift * 0.01 * math.sqrt(abs(moved.yaw)) * self.rng.normal(),
        )
        self.odom = self.odom.compose(noisy)


def errors(estimate: Pose2D, truth: Pose2D) -> tuple[float, float]:
    return estimate.distance_to(truth), abs(wrap_angle(estimate.yaw - truth.yaw))


def run(pf: ParticleFilter, drive: Drive, seconds: float, rng: np.random.Generator, dt: float = 0.1):
    """Drive and feed the filter every step; return (updates, final map pose error, particle counts seen)."""
    counts = []
    for _ in range(int(seconds / dt)):
        drive.step(dt)
        if pf.update(drive.odom, cast(drive.true, rng), LIDAR_IN_BASE):
            counts.append(pf.particle_count)
    estimate = pf.map_pose(drive.odom)
    assert estimate is not None
    return counts, errors(estimate, drive.true)


def test_the_filter_converges_from_a_metre_and_thirty_degrees_off():
    grid = room_map()
    rng = np.random.default_rng(4)
    truth = Pose2D(2.0, 2.0, 0.3)
    pf = ParticleFilter(grid, Config().amcl, np.random.default_rng(1))
    guess = Pose2D(truth.x + 0.8, truth.y - 0.6, truth.yaw + math.radians(30))
    pf.initialise(guess, np.diag([0.5**2, 0.5**2, math.radians(25) ** 2]))
    drive = Drive(truth, rng)
    start_error = errors(pf.estimate()[0], truth)
    assert start_error[0] > 0.9 and start_error[1] > math.radians(25)
    counts, (position, heading) = run(pf, drive, 40.0, rng)
    assert len(counts) >= 20
    assert position < 0.1 and heading < math.radians(3)
    _, covariance = pf.estimate()
    assert covariance[0, 0] < 0.1**2 and covariance[2, 2] < math.radians(5) ** 2
    # KLD sampling: the 5000 initial particles shrink as the cloud gathers into few bins.
    assert counts[0] > 1000 and counts[-1] < 500 and pf.particle_count < pf.config.max_particles / 10


def test_kld_limit_grows_with_the_occupied_bins_within_the_bounds():
    config = AmclConfig()
    assert kld_limit(1, config) == config.min_particles
    limits = [kld_limit(k, config) for k in range(2, 200)]
    assert limits == sorted(limits) and limits[0] == config.min_particles and limits[-1] == config.max_particles
    # Fox's bound with amcl's err 0.01, z 0.99 (used directly as the quantile): k = 3 asks for 182 particles.
    a = 2 / 18
    assert kld_limit(3, config) == math.ceil(2 / 0.02 * (1 - a + math.sqrt(a) * 0.99) ** 3) == 182


@pytest.mark.parametrize("model", ["diff", "diff-corrected"])
def test_the_motion_models_spread_grows_with_the_alphas(model):
    poses = np.zeros((4000, 3))
    before, after = Pose2D(1.0, 1.0, 0.0), Pose2D(1.5, 1.2, 0.4)
    spreads = []
    for alpha in (0.05, 0.2, 0.8):
        config = dataclasses.replace(
            AmclConfig(),
            odom_model_type=model,
            odom_alpha1=alpha,
            odom_alpha2=alpha,
            odom_alpha3=alpha,
            odom_alpha4=alpha,
        )
        moved = sample_odometry_motion(poses, before, after, config, np.random.default_rng(0))
        spreads.append((moved[:, :2].std(axis=0).sum(), moved[:, 2].std()))
        # The mean follows the odometry change, expressed at the particles' pose (here the origin).
        change = before.inverse().compose(after)
        assert np.mean(moved[:, 0]) == pytest.approx(change.x, abs=0.05 + 0.1 * alpha)
    assert spreads[0][0] < spreads[1][0] < spreads[2][0]
    assert spreads[0][1] < spreads[1][1] < spreads[2][1]


def test_the_motion_model_without_noise_moves_every_particle_by_the_odometry_change():
    config = dataclasses.replace(AmclConfig(), odom_alpha1=0.0, odom_alpha2=0.0, odom_alpha3=0.0, odom_alpha4=0.0)
    poses = np.array([[0.0, 0.0, 0.0], [3.0, -1.0, 2.0]])
    before, after = Pose2D(1.0, 2.0, 0.5), Pose2D(0.2, 2.6, -2.9)
    moved = sample_odometry_motion(poses, before, after, config, np.random.default_rng(0))
    change = before.inverse().compose(after)
    for pose, result in zip(poses, moved, strict=True):
        expected = Pose2D(*pose).compose(change)
        assert result == pytest.approx([expected.x, expected.y, expected.yaw], abs=1e-9)


def test_updates_wait_for_update_min_d_or_update_min_a():
    config = Config().amcl
    pf = ParticleFilter(room_map(), config, np.random.default_rng(0))
    truth = Pose2D(2.0, 2.0, 0.0)
    pf.initialise(truth, np.diag([0.1, 0.1, 0.05]))
    scan = cast(truth)
    odom = Pose2D(0.0, 0.0, 0.0)
    assert pf.update(odom, scan, LIDAR_IN_BASE)  # the first scan after initialising is always weighed
    assert not pf.update(Pose2D(0.19, 0.0, 0.0), scan, LIDAR_IN_BASE)
    # The gate is per axis of the odom frame, as amcl's: 0.15 m along both x and y is not enough.
    assert not pf.update(Pose2D(0.15, 0.15, 0.0), scan, LIDAR_IN_BASE)
    assert not pf.update(Pose2D(0.0, 0.0, config.update_min_a - 0.01), scan, LIDAR_IN_BASE)
    assert pf.updates == 1 and not pf.resampled
    assert pf.update(Pose2D(0.0, 0.21, 0.0), scan, LIDAR_IN_BASE)
    assert pf.updates == 2 and pf.resampled  # resample_interval 2
    # Measured from the last update's odometry, not from the start.
    assert not pf.update(Pose2D(0.0, 0.3, 0.0), scan, LIDAR_IN_BASE)
    assert pf.update(Pose2D(0.0, 0.21, config.update_min_a + 0.01), scan, LIDAR_IN_BASE)
    assert pf.updates == 3 and not pf.resampled


def test_the_likelihood_prefers_the_true_pose():
    pf = ParticleFilter(room_map(), Config().amcl, np.random.default_rng(0))
    truth = Pose2D(3.0, 4.0, 1.0)
    scan = cast(truth, np.random.default_rng(0))
    poses = np.array([[3.0, 4.0, 1.0], [3.3, 4.0, 1.0], [3.0, 4.0, 1.2], [7.0, 2.0, -2.0]])
    likelihood = pf.measurement_likelihood(poses, scan, LIDAR_IN_BASE)
    assert likelihood[0] == max(likelihood) and likelihood[0] > 25  # 30 beams, nearly all on walls
    assert likelihood[3] < likelihood[0] / 2
    # Beams at range_max or beyond, and beams without a return, carry nothing.
    blind = dataclasses.replace(scan, ranges=np.full(BEAMS, np.inf))
    assert pf.measurement_likelihood(poses, blind, LIDAR_IN_BASE) == pytest.approx(np.ones(4))


def test_random_particles_after_a_kidnapping_and_the_filter_recovers():
    grid = room_map()
    rng = np.random.default_rng(7)
    truth = Pose2D(2.0, 2.0, 0.0)
    pf = ParticleFilter(grid, Config().amcl, np.random.default_rng(3))
    pf.initialise(truth, np.diag([0.05**2, 0.05**2, 0.03**2]))
    drive = Drive(truth, rng)
    _, (position, _) = run(pf, drive, 15.0, rng)
    assert position < 0.15 and pf.random_particles == 0
    # Kidnap: the robot is carried to the other side of the room; odometry knows nothing of it.
    drive.true = Pose2D(7.2, 4.2, 2.5)
    drive.target = 4
    injected = []
    for _ in range(1200):
        drive.step()
        if pf.update(drive.odom, cast(drive.true, rng), LIDAR_IN_BASE) and pf.resampled:
            injected.append(pf.random_particles)
            estimate = pf.map_pose(drive.odom)
            if estimate is not None and max(injected) > 0 and errors(estimate, drive.true)[0] < 0.2:
                break
    assert max(injected) > 100  # the likelihood collapsed and random particles came in
    estimate = pf.map_pose(drive.odom)
    assert estimate is not None
    position, heading = errors(estimate, drive.true)
    assert position < 0.2 and heading < math.radians(5)


def test_the_same_rng_gives_the_same_filter():
    def once() -> np.ndarray:
        pf = ParticleFilter(room_map(), Config().amcl, np.random.default_rng(5))
        pf.initialise(Pose2D(2.0, 2.0, 0.0), np.diag([0.2, 0.2, 0.1]))
        rng = np.random.default_rng(2)
        run(pf, Drive(Pose2D(2.0, 2.0, 0.0), rng), 5.0, rng)
        return pf.particles

    assert np.array_equal(once(), once())


def test_clusters_split_separate_hypotheses_heaviest_first():
    # Two tight groups far apart; the second's headings straddle +-pi, which must stay one cluster.
    rng = np.random.default_rng(1)
    a = np.column_stack([rng.normal(2.0, 0.05, 300), rng.normal(2.0, 0.05, 300), rng.normal(0.1, 0.02, 300)])
    b = np.column_stack([rng.normal(7.0, 0.05, 700), rng.normal(5.0, 0.05, 700), rng.normal(math.pi, 0.05, 700)])
    b[:, 2] = (b[:, 2] + math.pi) % (2 * math.pi) - math.pi
    assert (b[:, 2] > 3.0).any() and (b[:, 2] < -3.0).any()
    poses = np.concatenate([a, b])
    clusters = cluster_particles(poses, np.full(1000, 1e-3), AmclConfig())
    assert [c.count for c in clusters] == [700, 300]
    assert clusters[0].weight == pytest.approx(0.7)
    mean, covariance = clusters[0].mean, clusters[0].covariance
    assert mean.distance_to(Pose2D(7.0, 5.0)) < 0.02 and abs(wrap_angle(mean.yaw - math.pi)) < 0.02
    assert math.sqrt(covariance[0, 0]) == pytest.approx(0.05, rel=0.2)
    assert math.sqrt(covariance[2, 2]) == pytest.approx(0.05, rel=0.2)
    # Weights decide which is heaviest.
    weights = np.concatenate([np.full(300, 0.8 / 300), np.full(700, 0.2 / 700)])
    assert [c.count for c in cluster_particles(poses, weights, AmclConfig())] == [300, 700]


def test_bad_initial_covariance_and_use_before_initialising_are_refused():
    pf = ParticleFilter(room_map(), Config().amcl, np.random.default_rng(0))
    with pytest.raises(RuntimeError, match="initialise"):
        pf.update(Pose2D(0, 0), cast(Pose2D(2, 2)), LIDAR_IN_BASE)
    with pytest.raises(ValueError, match="3x3"):
        pf.initialise(Pose2D(2, 2), np.eye(2))
    with pytest.raises(ValueError, match="semi-definite"):
        pf.initialise(Pose2D(2, 2), -np.eye(3))
    with pytest.raises(ValueError, match="min_particles"):
        ParticleFilter(
            room_map(), dataclasses.replace(AmclConfig(), min_particles=10, max_particles=5), np.random.default_rng(0)
        )


@pytest.mark.parametrize("reset", [False, True])
def test_the_likelihood_averages_restart_after_random_particles_only_with_pf_cs_reset(reset):
    config = dataclasses.replace(Config().amcl, recovery_reset_averages=reset)
    rng = np.random.default_rng(7)
    truth = Pose2D(2.0, 2.0, 0.0)
    pf = ParticleFilter(room_map(), config, np.random.default_rng(3))
    pf.initialise(truth, np.diag([0.05**2, 0.05**2, 0.03**2]))
    drive = Drive(truth, rng)
    run(pf, drive, 5.0, rng)
    drive.true = Pose2D(7.2, 4.2, 2.5)
    drive.target = 4
    for _ in range(200):
        drive.step()
        if pf.update(drive.odom, cast(drive.true, rng), LIDAR_IN_BASE) and pf.random_particles:
            break
    assert pf.random_particles > 0
    w_slow, w_fast = pf.likelihood_averages
    if reset:
        assert w_slow == w_fast == 0.0
    else:
        assert w_slow > w_fast > 0.0
