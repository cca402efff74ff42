"""Localisation on a prior map: an AMCL-style particle filter (ROS amcl's semantics), vectorised with numpy.

What runs, and where it follows ROS amcl (navigation noetic) or departs from it:

- **Update gating** (``amcl_node.cpp``): the filter moves and weighs its particles only once odometry has
  changed by more than ``update_min_d`` along x *or* y of the odom frame, or by ``update_min_a`` in heading,
  since the last update; the first scan after :meth:`ParticleFilter.initialise` is weighed without motion.
  Every ``resample_interval``-th update resamples.
- **Motion model** ``diff`` / ``diff-corrected`` (``amcl_odom.cpp``): Thrun's odometry model (rot1, trans, rot2)
  with rotations folded into [0, pi/2] so driving backwards is not noisier; ``diff`` passes amcl's variance
  expressions as standard deviations, as amcl's default does; ``diff-corrected`` their square roots.
- **Sensor model** likelihood field (``amcl_laser.cpp``): every ``(n - 1) // (max_beams - 1)``-th beam (30 of
  the LMS511's 381 by default); beams at or beyond ``range_max``, NaN, or at or under ``range_min`` are skipped;
  the beam end's distance z to the nearest occupied map cell (scipy's exact EDT, capped at
  ``laser_likelihood_max_dist``; off the map counts as the cap) gives ``pz = z_hit exp(-z^2 / 2 sigma^2) +
  z_rand / range_max`` and a particle's weight is multiplied by ``1 + sum(pz^3)``. Occupied cells are those at
  100, free cells those at 0 (amcl's ``convertMap``). As in amcl, a beam that ends inside a filled obstacle
  counts as a hit, so the map should hold surfaces, as a lidar maps them, not filled solids.
- **Recovery** (``pf.c``): slow and fast averages of the measurement likelihood; at resampling each particle
  is a random pose in a free cell with probability ``max(0, 1 - w_fast / w_slow)``. *Departures:* pf.c restarts
  both averages whenever it drew random particles, after which a kidnapped filter that settles on any wrong
  hypothesis better than the random set never draws again (it does so in this module's tests); that restart is
  ``recovery_reset_averages``, off by default, which leaves Thrun's Augmented MCL. The average is the scan's
  likelihood under the weighted set, ``sum(w_i p_i)``; pf.c divides it by the particle count, so its averages
  jump whenever KLD sampling changes the count. Random particles lie anywhere in their free cell (pf.c: at its
  centre).
- **Resampling and KLD** (``pf.c``, ``pf_kdtree.c``): the set is drawn by low-variance (systematic) resampling,
  and its size is the smallest n with ``n >= kld_limit(k)``, k the bins of 0.5 m x 0.5 m x 10 deg the drawn set
  occupies (``kld_limit`` is Fox's bound with ``kld_z`` used as the quantile, as pf.c does), found by redrawing
  with the bound until it holds. pf.c draws one sample at a time (multinomial) until the bound holds, and its
  comment says low-variance sampling does not combine easily with that; drawing whole sets does. *Departure:*
  a set in one bin gets ``min_particles`` (Fox's bound is 0 for k = 1); pf.c returns ``max_particles`` there,
  a guard for its one-at-a-time loop.
- **Estimate** (``pf_cluster_stats``, ``amcl_node.cpp``): particles are clustered by the same bins (bins that
  touch, heading wrapping around); the estimate is the heaviest cluster's weighted mean, heading by the
  circular mean, and its covariance: x-y from the weighted moments, heading ``-2 ln R`` with R the mean
  resultant length of the cluster's headings (pf.c forgets to divide R by the cluster's weight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from autotrans.config import AmclConfig
from autotrans.interfaces import LaserScan, Pose2D, wrap_angle
from autotrans.skills.navigation.grid import FREE, OCCUPIED, OccupancyGrid


def _wrap(angles: np.ndarray) -> np.ndarray:
    """Angles wrapped into [-pi, pi)."""
    return np.asarray((angles + np.pi) % (2.0 * np.pi) - np.pi)


def kld_limit(bins: int, config: AmclConfig) -> int:
    """Particles KLD sampling asks for when the set occupies ``bins`` histogram bins (Fox 2003, as pf.c).

    Args:
        bins: occupied bins, k.
        config: kld_err, kld_z and the particle bounds.

    Returns:
        ``ceil((k - 1) / (2 kld_err) * (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) kld_z)^3)`` clamped to
        [min_particles, max_particles]; ``min_particles`` for k <= 1.
    """
    if bins <= 1:
        return config.min_particles
    a = 2.0 / (9.0 * (bins - 1))
    x = 1.0 - a + math.sqrt(a) * config.kld_z
    n = math.ceil((bins - 1) / (2.0 * config.kld_err) * x**3)
    return int(min(max(n, config.min_particles), config.max_particles))


def sample_odometry_motion(
    poses: np.ndarray, previous: Pose2D, current: Pose2D, config: AmclConfig, rng: np.random.Generator
) -> np.ndarray:
    """Move particles by the odometry change from ``previous`` to ``current``, with amcl's diff model's noise.

    Args:
        poses: (N, 3) particle poses (x, y, yaw) in the map frame.
        previous: odometry pose at the last filter update (odom frame).
        current: odometry pose now (odom frame).
        config: the four alphas, the model type and the in-place-turn threshold.
        rng: noise source.

    Returns:
        (N, 3) moved poses, headings wrapped into [-pi, pi).
    """
    dx, dy = current.x - previous.x, current.y - previous.y
    trans = math.hypot(dx, dy)
    # A bearing between two nearly equal positions is noise: a turn in place has no rot1.
    rot1 = 0.0 if trans < config.odom_min_bearing_travel else wrap_angle(math.atan2(dy, dx) - previous.yaw)
    rot2 = wrap_angle(wrap_angle(current.yaw - previous.yaw) - rot1)
    # Driving backwards is not noisier than forwards: fold the rotations into [0, pi/2].
    rot1_noise = min(abs(rot1), abs(wrap_angle(rot1 - math.pi)))
    rot2_noise = min(abs(rot2), abs(wrap_angle(rot2 - math.pi)))
    a1, a2, a3, a4 = config.odom_alpha1, config.odom_alpha2, config.odom_alpha3, config.odom_alpha4
    spreads = np.array(
        [
            a1 * rot1_noise**2 + a2 * trans**2,
            a3 * trans**2 + a4 * rot1_noise**2 + a4 * rot2_noise**2,
            a1 * rot2_noise**2 + a2 * trans**2,
        ]
    )
    if config.odom_model_type == "diff-corrected":
        spreads = np.sqrt(spreads)
    noise = rng.standard_normal((len(poses), 3)) * spreads
    rot1_hat = _wrap(rot1 - noise[:, 0])
    trans_hat = trans - noise[:, 1]
    rot2_hat = _wrap(rot2 - noise[:, 2])
    heading = poses[:, 2] + rot1_hat
    moved = np.empty_like(poses)
    moved[:, 0] = poses[:, 0] + trans_hat * np.cos(heading)
    moved[:, 1] = poses[:, 1] + trans_hat * np.sin(heading)
    moved[:, 2] = _wrap(heading + rot2_hat)
    return moved


@dataclass(frozen=True)
class Cluster:
    """One cluster of particles: bins that touch.

    Attributes:
        weight: the cluster's share of the total weight.
        count: its particles.
        mean: weighted mean pose, heading by the circular mean.
        covariance: (3, 3) x-y moments and the circular variance of the heading; no cross terms with heading.
    """

    weight: float
    count: int
    mean: Pose2D
    covariance: np.ndarray


def histogram_bins(poses: np.ndarray, config: AmclConfig) -> tuple[np.ndarray, int, int]:
    """pf_kdtree's histogram: one integer per pose naming its bin of kld_bin_xy x kld_bin_xy x kld_bin_yaw_deg.

    Returns:
        The (N,) bin codes, and (span_y, yaw_bins) to decode a code into (kx, ky, kyaw):
        ``code = (kx * span_y + ky) * yaw_bins + kyaw``, kx and ky counted from one bin before the smallest.
    """
    # The float slack keeps 360 / 10 from rounding up to 37 bins.
    yaw_bins = math.ceil(360.0 / config.kld_bin_yaw_deg - 1e-9)
    kx = np.floor(poses[:, 0] / config.kld_bin_xy).astype(np.int64)
    ky = np.floor(poses[:, 1] / config.kld_bin_xy).astype(np.int64)
    kyaw = np.floor((poses[:, 2] + math.pi) / math.radians(config.kld_bin_yaw_deg)).astype(np.int64)
    kyaw = np.clip(kyaw, 0, yaw_bins - 1)
    # Offsets of one bin leave room for the neighbours of the outermost bins.
    x0, y0 = int(kx.min()) - 1, int(ky.min()) - 1
    span_y = int(ky.max()) - y0 + 2
    return ((kx - x0) * span_y + (ky - y0)) * yaw_bins + kyaw, span_y, yaw_bins


def cluster_particles(poses: np.ndarray, weights: np.ndarray, config: AmclConfig) -> list[Cluster]:
    """Clusters of a weighted particle set, heaviest first: pf_kdtree's, occupied bins that touch (26-connected).

    Args:
        poses: (N, 3) particle poses, N >= 1.
        weights: (N,) their weights, summing to one.
        config: the histogram's bin sizes.
    """
    codes, span_y, yaw_bins = histogram_bins(poses, config)
    bins, member = np.unique(codes, return_inverse=True)
    kyaw = bins % yaw_bins
    ky = (bins // yaw_bins) % span_y
    kx = bins // (yaw_bins * span_y)
    sources, targets = [], []
    for ox in (-1, 0, 1):
        for oy in (-1, 0, 1):
            for oyaw in (-1, 0, 1):
                if ox == oy == oyaw == 0:
                    continue
                # Heading wraps around: the bins on either side of +-pi touch.
                neighbour = ((kx + ox) * span_y + (ky + oy)) * yaw_bins + (kyaw + oyaw) % yaw_bins
                at = np.minimum(np.searchsorted(bins, neighbour), len(bins) - 1)
                found = bins[at] == neighbour
                sources.append(np.flatnonzero(found))
                targets.append(at[found])
    source, target = np.concatenate(sources), np.concatenate(targets)
    adjacency = coo_matrix((np.ones(len(source)), (source, target)), shape=(len(bins), len(bins)))
    _, bin_label = connected_components(adjacency, directed=False)
    label = bin_label[member]
    labels = int(label.max()) + 1
    total = np.bincount(label, weights, labels)
    count = np.bincount(label, minlength=labels)

    def weighted_mean(values: np.ndarray) -> np.ndarray:
        return np.asarray(np.bincount(label, weights * values, labels) / np.where(total > 0.0, total, 1.0))

    x, y, yaw = poses[:, 0], poses[:, 1], poses[:, 2]
    mx, my = weighted_mean(x), weighted_mean(y)
    cos_mean, sin_mean = weighted_mean(np.cos(yaw)), weighted_mean(np.sin(yaw))
    dx, dy = x - mx[label], y - my[label]
    var_x, var_y, cov_xy = weighted_mean(dx * dx), weighted_mean(dy * dy), weighted_mean(dx * dy)
    resultant = np.hypot(cos_mean, sin_mean)
    with np.errstate(divide="ignore"):
        var_yaw = -2.0 * np.log(resultant)  # headings that cancel out: infinite
    result = []
    for index in np.argsort(-total, kind="stable"):
        cov = np.zeros((3, 3))
        cov[0, 0], cov[1, 1], cov[2, 2] = var_x[index], var_y[index], max(float(var_yaw[index]), 0.0)
        cov[0, 1] = cov[1, 0] = cov_xy[index]
        mean = Pose2D(float(mx[index]), float(my[index]), wrap_angle(math.atan2(sin_mean[index], cos_mean[index])))
        result.append(Cluster(weight=float(total[index]), count=int(count[index]), mean=mean, covariance=cov))
    return result


class LikelihoodField:
    """amcl's likelihood field of a map: per cell, exp(-z^2 / 2 sigma^2) for z the capped distance to an obstacle.

    Args:
        grid: the map; cells at 100 are obstacles.
        config: sigma_hit and the distance cap.
    """

    def __init__(self, grid: OccupancyGrid, config: AmclConfig) -> None:
        geometry = grid.geometry
        occupied = grid.data == OCCUPIED
        if occupied.any():
            distance = ndimage.distance_transform_edt(~occupied) * geometry.resolution
        else:
            distance = np.full(geometry.shape, np.inf)
        distance = np.minimum(distance, config.laser_likelihood_max_dist)
        off_map = math.exp(-(config.laser_likelihood_max_dist**2) / (2.0 * config.laser_sigma_hit**2))
        gauss = np.exp(-(distance**2) / (2.0 * config.laser_sigma_hit**2))
        # One extra entry past the last cell holds the off-map value, so lookups need no branch.
        self.values: np.ndarray = np.append(gauss.ravel(), off_map)
        self.distance: np.ndarray = distance
        self.geometry = geometry

    def lookup(self, gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
        """The field at grid-frame points (metres from the origin corner along the grid's axes)."""
        geometry = self.geometry
        cols = np.floor(gx / geometry.resolution).astype(np.int64)
        rows = np.floor(gy / geometry.resolution).astype(np.int64)
        inside = (cols >= 0) & (cols < geometry.width) & (rows >= 0) & (rows < geometry.height)
        index = np.where(inside, rows * geometry.width + cols, geometry.width * geometry.height)
        return np.asarray(self.values[index])


class ParticleFilter:
    """Monte Carlo localisation on an occupancy grid with KLD-adaptive sampling, as ROS amcl (see the module doc).

    Poses are in the map frame (the grid's world frame); odometry poses in the odom frame.

    Args:
        grid: the prior map.
        config: the filter's parameters.
        rng: the only source of randomness: the same rng state and inputs give the same particles.

    Attributes:
        resampled: whether the last :meth:`update` resampled.
        random_particles: how many random particles the last resampling drew (kidnap recovery).
        updates: filter updates since :meth:`initialise`.
    """

    def __init__(self, grid: OccupancyGrid, config: AmclConfig, rng: np.random.Generator) -> None:
        if config.min_particles > config.max_particles:
            raise ValueError(
                f"amcl.min_particles ({config.min_particles}) exceeds amcl.max_particles ({config.max_particles})"
            )
        self.grid = grid
        self.config = config
        self.rng = rng
        self.field = LikelihoodField(grid, config)
        self._free_cells = np.flatnonzero(grid.data.ravel() == FREE)
        origin = grid.geometry.origin
        self._origin = origin
        self._map_in_grid = origin.inverse()
        self._poses = np.zeros((0, 3))
        self._weights = np.zeros(0)
        self._w_slow = 0.0
        self._w_fast = 0.0
        self._odom_at_update: Pose2D | None = None
        self._estimate_at_update: Pose2D | None = None
        self._resample_count = 0
        self._clusters: list[Cluster] | None = None
        self._initialised = False
        self.resampled = False
        self.random_particles = 0
        self.updates = 0

    # -- state ------------------------------------------------------------------------------------------

    @property
    def particle_count(self) -> int:
        """Particles in the current set."""
        return len(self._poses)

    @property
    def particles(self) -> np.ndarray:
        """(N, 3) particle poses (x, y, yaw), map frame; a copy."""
        return self._poses.copy()

    @property
    def weights(self) -> np.ndarray:
        """(N,) normalised particle weights; a copy."""
        return self._weights.copy()

    @property
    def likelihood_averages(self) -> tuple[float, float]:
        """(w_slow, w_fast): the slow and fast averages of the measurement likelihood (0 right after a reset)."""
        return self._w_slow, self._w_fast

    def initialise(self, pose: Pose2D, covariance: np.ndarray) -> None:
        """Start from a Gaussian about ``pose``: ``max_particles`` particles, as amcl's initial pose does.

        Args:
            pose: the mean, map frame.
            covariance: (3, 3) covariance of (x, y, yaw), symmetric positive semi-definite.

        Raises:
            ValueError: when the covariance is not a finite symmetric PSD 3x3 matrix.
        """
        cov = np.asarray(covariance, dtype=float)
        if cov.shape != (3, 3) or not np.isfinite(cov).all() or not np.allclose(cov, cov.T):
            raise ValueError(f"the initial covariance must be a finite symmetric 3x3 matrix, not {cov.tolist()}")
        if np.linalg.eigvalsh(cov).min() < -1e-12:
            raise ValueError("the initial covariance must be positive semi-definite")
        samples = self.rng.multivariate_normal(np.zeros(3), cov, size=self.config.max_particles, method="eigh")
        poses = np.column_stack([pose.x + samples[:, 0], pose.y + samples[:, 1], _wrap(pose.yaw + samples[:, 2])])
        self._start(poses)

    def initialise_global(self) -> None:
        """Start with ``max_particles`` particles spread over the map's free cells (amcl's global_localization)."""
        self._start(self._random_poses(self.config.max_particles))

    def _start(self, poses: np.ndarray) -> None:
        self._poses = poses
        self._weights = np.full(len(poses), 1.0 / len(poses))
        self._w_slow = self._w_fast = 0.0
        self._odom_at_update = None
        self._estimate_at_update = None
        self._resample_count = 0
        self._clusters = None
        self._initialised = True
        self.resampled = False
        self.random_particles = 0
        self.updates = 0

    # -- the filter -------------------------------------------------------------------------------------

    def update(self, odom_pose: Pose2D, scan: LaserScan, lidar_in_base: Pose2D) -> bool:
        """Feed one scan with the odometry pose it was taken at; update when the robot has moved enough.

        Args:
            odom_pose: odometry pose (odom frame) when the scan was taken.
            scan: the lidar's scan, in its own frame.
            lidar_in_base: the lidar's pose in the base frame.

        Returns:
            True when the filter updated (moved and weighed its particles): the first scan after
            initialising, then whenever odometry has changed by more than update_min_d along x or y, or by
            update_min_a in heading, since the last update.

        Raises:
            RuntimeError: before the filter was initialised.
        """
        if not self._initialised:
            raise RuntimeError("initialise the particle filter (a pose, or global) before updating it")
        self.resampled = False
        previous = self._odom_at_update
        if previous is not None:
            moved = (
                abs(odom_pose.x - previous.x) > self.config.update_min_d
                or abs(odom_pose.y - previous.y) > self.config.update_min_d
                or abs(wrap_angle(odom_pose.yaw - previous.yaw)) > self.config.update_min_a
            )
            if not moved:
                return False
            self._poses = sample_odometry_motion(self._poses, previous, odom_pose, self.config, self.rng)
        self._weigh(scan, lidar_in_base)
        self._odom_at_update = odom_pose
        self.updates += 1
        self._resample_count += 1
        self._clusters = None
        if self._resample_count % self.config.resample_interval == 0:
            self._resample()
            self.resampled = True
        self._estimate_at_update = self.estimate()[0]
        return True

    def beam_endpoints(self, scan: LaserScan, lidar_in_base: Pose2D) -> np.ndarray:
        """(B, 2) base-frame end points of the beams the sensor model uses (subsampled, invalid ones dropped)."""
        count = len(scan.ranges)
        step = max(1, (count - 1) // (self.config.laser_max_beams - 1))
        chosen = np.arange(0, count, step)
        ranges = np.asarray(scan.ranges, dtype=float)[chosen]
        with np.errstate(invalid="ignore"):
            valid = np.isfinite(ranges) & (ranges < scan.range_max) & (ranges > scan.range_min)
        angles = scan.angle_min + scan.angle_increment * chosen[valid]
        ranges = ranges[valid]
        c, s = math.cos(lidar_in_base.yaw), math.sin(lidar_in_base.yaw)
        lx, ly = ranges * np.cos(angles), ranges * np.sin(angles)
        return np.column_stack([lidar_in_base.x + c * lx - s * ly, lidar_in_base.y + s * lx + c * ly])

    def measurement_likelihood(self, poses: np.ndarray, scan: LaserScan, lidar_in_base: Pose2D) -> np.ndarray:
        """The likelihood-field weight factor (amcl's) ``1 + sum(pz^3)`` of the scan at each (N, 3) map-frame pose."""
        ends = self.beam_endpoints(scan, lidar_in_base)
        if len(ends) == 0:
            return np.ones(len(poses))
        # Particles into the grid's frame once; then each beam end is one rotation and a table lookup.
        m = self._map_in_grid
        cm, sm = math.cos(m.yaw), math.sin(m.yaw)
        gx = m.x + cm * poses[:, 0] - sm * poses[:, 1]
        gy = m.y + sm * poses[:, 0] + cm * poses[:, 1]
        gyaw = poses[:, 2] + m.yaw
        c, s = np.cos(gyaw)[:, None], np.sin(gyaw)[:, None]
        hx = gx[:, None] + c * ends[:, 0] - s * ends[:, 1]
        hy = gy[:, None] + s * ends[:, 0] + c * ends[:, 1]
        pz = self.config.laser_z_hit * self.field.lookup(hx, hy) + self.config.laser_z_rand / scan.range_max
        return np.asarray(1.0 + (pz**3).sum(axis=1))

    def _weigh(self, scan: LaserScan, lidar_in_base: Pose2D) -> None:
        likelihood = self.measurement_likelihood(self._poses, scan, lidar_in_base)
        weighted = self._weights * likelihood
        total = float(weighted.sum())
        if not (total > 0.0 and math.isfinite(total)):
            self._weights = np.full(len(self._poses), 1.0 / len(self._poses))
            return
        self._weights = weighted / total
        # The scan's likelihood under the weighted set (the weights summed to one before).
        alpha_slow, alpha_fast = self.config.recovery_alpha_slow, self.config.recovery_alpha_fast
        self._w_slow = total if self._w_slow == 0.0 else self._w_slow + alpha_slow * (total - self._w_slow)
        self._w_fast = total if self._w_fast == 0.0 else self._w_fast + alpha_fast * (total - self._w_fast)

    def _resample(self) -> None:
        config = self.config
        w_diff = max(0.0, 1.0 - self._w_fast / self._w_slow) if self._w_slow > 0.0 else 0.0
        cumulative = np.cumsum(self._weights)
        cumulative /= cumulative[-1]
        count = config.min_particles
        while True:
            # Redraw with KLD's bound until the drawn set satisfies it; the count only grows, up to the maximum.
            n_random = int(self.rng.binomial(count, w_diff)) if w_diff > 0.0 else 0
            draws = count - n_random
            start = self.rng.uniform(0.0, 1.0 / draws) if draws else 0.0
            picks = np.searchsorted(cumulative, start + np.arange(draws) / max(draws, 1), side="right")
            poses = np.concatenate([self._poses[np.minimum(picks, len(cumulative) - 1)], self._random_poses(n_random)])
            needed = kld_limit(len(np.unique(histogram_bins(poses, config)[0])), config)
            if count >= needed or count >= config.max_particles:
                break
            count = needed
        self._poses = poses
        self._weights = np.full(len(poses), 1.0 / len(poses))
        self.random_particles = n_random
        if w_diff > 0.0 and self.config.recovery_reset_averages:
            # As pf.c: restart the averages so recovery does not spiral into all-random sets.
            self._w_slow = self._w_fast = 0.0
        self._clusters = None

    def _random_poses(self, count: int) -> np.ndarray:
        """``count`` poses uniform over the free cells, heading uniform."""
        if count == 0:
            return np.zeros((0, 3))
        if len(self._free_cells) == 0:
            raise ValueError("the map has no free cell to draw random particles in")
        geometry = self.grid.geometry
        cells = self._free_cells[self.rng.integers(0, len(self._free_cells), count)]
        rows, cols = np.divmod(cells, geometry.width)
        gx = (cols + self.rng.uniform(0.0, 1.0, count)) * geometry.resolution
        gy = (rows + self.rng.uniform(0.0, 1.0, count)) * geometry.resolution
        yaw = self.rng.uniform(-math.pi, math.pi, count)
        o = self._origin
        c, s = math.cos(o.yaw), math.sin(o.yaw)
        return np.column_stack([o.x + c * gx - s * gy, o.y + s * gx + c * gy, _wrap(yaw + o.yaw)])

    # -- the estimate -----------------------------------------------------------------------------------

    def clusters(self) -> list[Cluster]:
        """The particle set's clusters, heaviest first (see :func:`cluster_particles`)."""
        if self._clusters is None:
            self._clusters = cluster_particles(self._poses, self._weights, self.config)
        return self._clusters

    def estimate(self) -> tuple[Pose2D, np.ndarray]:
        """The pose estimate and its (3, 3) covariance: the heaviest cluster's (amcl's published pose).

        Raises:
            RuntimeError: before the filter was initialised.
        """
        if not self._initialised:
            raise RuntimeError("initialise the particle filter (a pose, or global) before asking for its estimate")
        best = self.clusters()[0]
        return best.mean, best.covariance.copy()

    def map_to_odom(self) -> Pose2D | None:
        """The map -> odom transform, as amcl keeps it: the last update's estimate composed with its odometry.

        None before the first update.
        """
        if self._estimate_at_update is None or self._odom_at_update is None:
            return None
        return self._estimate_at_update.compose(self._odom_at_update.inverse())

    def map_pose(self, odom_pose: Pose2D) -> Pose2D | None:
        """The robot's map-frame pose now, from its odometry pose now (the map -> odom transform applied).

        Between filter updates this is how the estimate follows the robot; None before the first update.
        """
        transform = self.map_to_odom()
        return None if transform is None else transform.compose(odom_pose)
