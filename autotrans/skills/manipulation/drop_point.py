"""Where to drop a held object: over the collection bin (the paper's rule) or over the basket.

Bin (the paper, equations 5-7): from the fixed cameras' cloud C, drop the points up to
``bin_floor_margin`` above the floor; cluster the rest; the biggest cluster C_bin is the bin; the
target is t = (mean x of C_bin, mean y of C_bin, max z of C_bin + ``bin_clearance``), gripper pointing
down. When C_bin has fewer than ``bin_min_points`` points (scaled from the paper's 1280x720 to the
rendered image), the bin is not seen and a default pose in front of the robot is used instead. When
the bin's highest points all lie on its near half, the cameras' view ends on its front wall and its rim
is out of view (the 0.95 m cameras see the default 0.9 m bin only to 0.715 m): the height is the
default pose's, and the target lies over the middle of the bin's seen extent (its side walls reach to the far
end) rather than at the points' mean, which the densely seen front wall drags toward the robot.

Basket: spots on a grid over the basket's floor, above its rim: consecutive drops take consecutive
spots (row by row, wrapping around), so objects do not pile on one spot.

The held object (:func:`held_object`): the cluster of the registered cloud at the grasp, in the flange
frame, as the robot saw it before the grasp (never the world's ground truth), carried as rigidly held.
With it, :func:`place_held_object` turns a spot into release poses that fit it: for each hand heading
(tool down) the object's outline over the floor is a box whose extent the heading sets; the hand
positions that keep that box inside the container's inner footprint form an interval per axis, so the fit
is closed-form. A fitting object goes as near its spot as it still fits; one that fits at no heading (a
tool longer than the basket's diagonal) is held over the container's middle at the heading that overhangs
the least and released just above the rim, across it (``DropPoint.across``). The object is carried
with its lowest point above the rim (allowing it to pivot by ``carry_tilt_deg`` about the grasp) and
lowered straight down before the gripper opens (``DropPoint.lower``). Seen again by the same cameras after
the lift, the held object is what is no longer where it was (touching tools are one cluster before).

Long objects into the bin (:func:`upright_release`): a tool longer than the bin's opening laid flat comes to rest
across the rim or tips out over it; hung straight down over the opening's middle it passes through whatever its
unseen length, and leans inside. The fixed cameras' view ends below a 0.9 m bin's rim all round when the robot
stands close, so the bin's rim may be taken at least at the default pose's height (``rim_at_least_default``).

The carry (:func:`carry_waypoints`): hand poses around the arm's base joint axis from where the hand is to
over the release pose, the hand rising, pulling in and turning tool down over the first part of the turn,
then swinging level; followed as straight hand moves, the tool never tips over (a straight joint motion
between two tool-down configurations tilted it up to 90 degrees halfway, and held objects fell out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from autotrans.config import (
    PAPER_CAMERA_PIXELS,
    DropCarryConfig,
    DropPlacementConfig,
    DropPointConfig,
    DropReleaseConfig,
    DropSpillConfig,
    GripperConfig,
    RobotConfig,
    SegmentationConfig,
)
from autotrans.interfaces import Grasp, PointCloud
from autotrans.skills.manipulation.kinematics import flange_from_grasp
from autotrans.skills.perception.segmentation import euclidean_clusters, segment_objects


@dataclass(frozen=True)
class HeldObject:
    """The held object as the robot saw it before the grasp, in the flange frame at the grasp.

    Attributes:
        points: (N, 3) the object's cluster (thinned), flange frame: carried rigidly, it stays there.
        seen: points the cluster had in the registered cloud.
        grasp_offset: how far the grasp lies from the cluster's centroid along its longest horizontal
            axis (m), signed: where along a long object it is held.
    """

    points: np.ndarray
    seen: int
    grasp_offset: float

    @property
    def length(self) -> float:
        """The cluster's extent along its longest horizontal axis (m), as seen before the grasp."""
        return float(self.extent[0])

    @property
    def extent(self) -> np.ndarray:
        """(length, width, height) of the cluster along its principal axes, longest first (m)."""
        centred = self.points - self.points.mean(axis=0)
        _, _, axes = np.linalg.svd(centred, full_matrices=False)
        spans = np.ptp(centred @ axes.T, axis=0)
        return np.asarray(spans, dtype=float)

    def __str__(self) -> str:
        length, width, height = self.extent
        return f"{length:.2f} x {width:.2f} x {height:.2f} m object held {self.grasp_offset:+.2f} m from its middle"


@dataclass(frozen=True)
class Container:
    """A container's opening as the drop sees it, robot base frame.

    Attributes:
        centre: (2,) the middle of its inner footprint (m).
        half: (2,) half its inner length and width, along x and y of the base frame (m).
        floor: the height of its inside floor (m).
        rim: the height of its rim (m).
    """

    centre: np.ndarray
    half: np.ndarray
    floor: float
    rim: float


@dataclass(frozen=True)
class DropPoint:
    """A place to open the gripper over, gripper pointing down.

    Attributes:
        position: (3,) where the hand base goes, robot base frame (m).
        default: True when the rule fell back to its default (no bin seen).
        reason: one line on how the point was found.
        frame: the frame of ``position``.
        flanges: (K, 4, 4) tool-down flange poses at the release, best first (the first puts the hand base
            at ``position``), chosen for the held object; None: any heading will do.
        ranks: (K,) how good each release pose is, lower better, in steps of 1 cm: how far the object's
            middle lies from its spot, or how far it overhangs; poses of equal rank are equally good, so the
            arm takes the nearest of them.
        lower: how far (m) the hand is lowered straight down onto the release pose from above it.
        clear: the least of ``lower`` that still carries the object, hanging untilted, over the rim (m): a carry
            may pass this low where the full height is out of the arm's reach.
        across: the held object fits at no heading and is laid across the rim.
        upright: the held object is long and hangs straight down over the opening's middle at the release.
        container: the opening the point lies over, as seen (None for a default pose).
        held: the held object the release poses were chosen for (flange frame), when they were.
    """

    position: np.ndarray
    default: bool
    reason: str
    frame: str = "base"
    flanges: np.ndarray | None = field(default=None, compare=False)
    ranks: np.ndarray | None = field(default=None, compare=False)
    lower: float = 0.0
    clear: float = 0.0
    across: bool = False
    upright: bool = False
    container: Container | None = field(default=None, compare=False)
    held: HeldObject | None = field(default=None, compare=False)

    def __str__(self) -> str:
        where = ", ".join(f"{v:+.3f}" for v in self.position)
        lowered = f", lowered {self.lower:.2f} m" if self.lower > 0.0 else ""
        return f"({where}) m{' (default)' if self.default else ''}{lowered}: {self.reason}"


def scaled_point_count(paper_count: int, pixels: int) -> int:
    """A point count of the paper's 1280x720 camera, scaled to an image of ``pixels`` pixels (at least 1)."""
    return max(1, round(paper_count * pixels / PAPER_CAMERA_PIXELS))


def bin_drop_point(
    cloud: PointCloud,
    config: DropPointConfig,
    floor_height: float = 0.0,
    pixels: int = PAPER_CAMERA_PIXELS,
    top_band: float | None = None,
    wall: float = 0.0,
    rim_at_least_default: bool = False,
) -> DropPoint:
    """The paper's drop point over the bin, from the fixed cameras' cloud.

    Args:
        cloud: the fixed cameras' cloud, robot base frame (the robot's own points removed).
        config: floor margin, clearance, fewest bin points, clustering distance, default position.
        floor_height: h_min, the floor's height in the base frame (m).
        pixels: pixels of one rendered camera image; the paper's threshold is scaled by it.
        top_band: when given, the bin's points within this of its highest (m) are its top as seen; when
            they all lie on its near half (toward the robot), the cameras' view ends on its front wall, so
            its rim is out of view and the height comes from the default pose instead (said in the reason).
        wall: the bin's walls are taken this thick inside the outline seen (m), for its inner opening.
        rim_at_least_default: the bin's rim and the target are never taken lower than the default pose's (the
            fixed cameras' view may end below the rim all round, not only on the near half).

    Returns:
        The target over the biggest cluster, or the default in front of the robot (flagged).
    """
    if cloud.frame != "base":
        raise ValueError(f"the drop point is computed in the base frame, not {cloud.frame!r}")
    points = cloud.points[np.isfinite(cloud.points).all(axis=1)]
    above = points[points[:, 2] > floor_height + config.bin_floor_margin]
    needed = scaled_point_count(config.bin_min_points, pixels)
    default = np.asarray(config.bin_default_position, dtype=float)
    if len(above) == 0:
        return DropPoint(default, True, f"no point above the floor + {config.bin_floor_margin:g} m; default pose")
    # Grouped into cells of half the linking distance, so links may reach 2.7 times it (13.7 cm for 5 cm): the
    # bin's 50 000 points are clustered in 0.2 s instead of 5 s, and a bin stands far from anything as big.
    cell = config.bin_cluster_tolerance / 2.0
    labels, sizes = euclidean_clusters(above, config.bin_cluster_tolerance, cell)
    if sizes[0] < needed:
        return DropPoint(
            default, True, f"biggest cluster has {sizes[0]} points, under {needed}: no bin seen; default pose"
        )
    bin_points = above[labels == 0]
    top = float(bin_points[:, 2].max())
    target = np.array([bin_points[:, 0].mean(), bin_points[:, 1].mean(), top + config.bin_clearance])
    reason = f"over the biggest cluster ({sizes[0]} of {len(above)} points above the floor)"
    middle = (bin_points[:, 0].min() + bin_points[:, 0].max()) / 2.0
    if top_band is not None and float(bin_points[bin_points[:, 2] >= top - top_band, 0].max()) < middle:
        # The view ends on the bin: what is seen is not its top. Its rim is taken at the default pose's height.
        default_top = config.bin_default_position[2] - config.bin_clearance
        target[2] = max(target[2], config.bin_default_position[2])
        # The seen front wall outweighs the rest in the mean (0.26 m short of the middle of the 0.6 m bin here):
        # the middle of the extent seen, which the side walls carry to the far end, is the opening's.
        target[:2] = (bin_points[:, :2].min(axis=0) + bin_points[:, :2].max(axis=0)) / 2.0
        reason += (
            f"; its top is seen on its near half only (to {top:.3f} m): the view may end on its front wall; "
            f"over the middle of its seen extent at the height of the default pose, rim taken at "
            f"{max(top, default_top):.3f} m"
        )
        top = max(top, default_top)
    elif rim_at_least_default and top < config.bin_default_position[2] - config.bin_clearance:
        top = config.bin_default_position[2] - config.bin_clearance
        target[2] = top + config.bin_clearance
        reason += (
            f"; its rim taken at the default pose's {top:.3f} m, above the {float(bin_points[:, 2].max()):.3f} m seen"
        )
    opening = Container(
        (bin_points[:, :2].min(axis=0) + bin_points[:, :2].max(axis=0)) / 2.0,
        np.maximum(np.ptp(bin_points[:, :2], axis=0) / 2.0 - wall, 0.0),
        floor_height,
        top,
    )
    return DropPoint(target, False, reason, container=opening)


def basket_drop_point(index: int, config: DropPointConfig, robot: RobotConfig) -> DropPoint:
    """The ``index``-th spot over the basket (0 first), row by row over a grid, wrapping around.

    Args:
        index: how many objects were dropped into the basket before (>= 0).
        config: the grid, the margin to the walls and the height above the rim.
        robot: where the basket stands on the deck and its size.

    Returns:
        The spot, robot base frame.

    Raises:
        ValueError: for a negative index.
    """
    if index < 0:
        raise ValueError(f"the drop index counts objects dropped before; it cannot be {index}")
    along, across = config.basket_grid
    length, width, height = robot.basket_size
    spot = index % (along * across)
    row, column = divmod(spot, across)

    def offset(slot: int, count: int, size: float) -> float:
        span = max(size - 2.0 * config.basket_margin, 0.0)
        return 0.0 if count == 1 else -span / 2.0 + span * slot / (count - 1)

    position = np.array(
        [
            robot.basket_xy[0] + offset(row, along, length),
            robot.basket_xy[1] + offset(column, across, width),
            robot.base_size[2] + height + config.basket_clearance,
        ]
    )
    return DropPoint(
        position,
        False,
        f"basket spot {spot + 1} of {along * across} (drop {index + 1})",
        container=basket_container(robot),
    )


# -- the held object and where it fits --------------------------------------------------------------------


def closing_centre(grasp: Grasp, hand_depth: float) -> np.ndarray:
    """The middle of the grasp's closing region: the hand base moved half the fingers' length along the approach."""
    return np.asarray(grasp.position, dtype=float) + 0.5 * hand_depth * np.asarray(grasp.approach, dtype=float)


def held_object(
    cloud: PointCloud,
    grasp: Grasp,
    gripper: GripperConfig,
    placement: DropPlacementConfig,
    segmentation: SegmentationConfig,
    rng: np.random.Generator,
    support_height: float,
    after: PointCloud | None = None,
    carry: DropCarryConfig | None = None,
) -> HeldObject | None:
    """The grasped object's cluster in the registered cloud, in the flange frame at the grasp.

    Given ``after``, the same cameras' view after the lift (same viewpoints), the cluster is cut down to the
    points seen no more where they were (no point of ``after`` within ``carry.moved_distance``): what the
    hand lifted, apart from the tools it touched in the pile (one cluster when seen before the grasp).

    Args:
        cloud: the registered cloud the grasp was chosen in, robot base frame.
        grasp: the executed grasp, robot base frame.
        gripper: palm offset and finger length (the flange and the closing region).
        placement: how close a cluster must come to the closing region, how many points to keep.
        segmentation: the support plane and clustering of the cloud.
        rng: draws the plane fit's hypotheses.
        support_height: the support's known height (floor or basket bottom, m).
        after: the cameras' view after the lift, robot base frame; ignored unless seen from the same viewpoints.
        carry: how far a point must be from ``after`` to count as lifted, and the least lifted share to use.

    Returns:
        The held object, or None when no cluster comes within ``placement.cluster_distance`` of the grasp.
    """
    if cloud.frame != "base" or grasp.frame != "base":
        raise ValueError(f"the held object is found in the base frame, not {cloud.frame!r} / {grasp.frame!r}")
    if len(cloud) == 0:
        return None
    found = segment_objects(cloud, segmentation, rng, support_height)
    if found.cluster_count == 0:
        return None
    centre = closing_centre(grasp, gripper.hand_depth)
    distances = np.linalg.norm(found.objects.points - centre, axis=1)
    nearest = int(np.argmin(distances))
    if distances[nearest] > placement.cluster_distance:
        return None
    points = found.objects.points[found.labels == found.labels[nearest]]
    if after is not None and carry is not None and same_view(cloud, after):
        lifted = lifted_points(points, after, carry.moved_distance)
        if lifted.sum() >= max(carry.min_moved_fraction * len(points), 1.0):
            points = points[lifted]
    seen = len(points)
    stride = max(1, math.ceil(seen / placement.max_points))
    points = points[::stride]
    # Where along the object the grasp is: its offset from the centroid along the longest horizontal axis.
    flat = points[:, :2] - points[:, :2].mean(axis=0)
    _, _, axes = np.linalg.svd(flat, full_matrices=False)
    offset = float((centre[:2] - points[:, :2].mean(axis=0)) @ axes[0])
    flange = flange_from_grasp(grasp.matrix(), gripper.palm_offset)
    local = (points - flange[:3, 3]) @ flange[:3, :3]
    return HeldObject(local, seen, offset)


def same_view(first: PointCloud, second: PointCloud) -> bool:
    """Whether two clouds were seen from the same viewpoints, in the same frame (so the same points match)."""
    a, b = np.asarray(first.viewpoints, dtype=float), np.asarray(second.viewpoints, dtype=float)
    return first.frame == second.frame and a.shape == b.shape and bool(np.allclose(a, b, atol=1e-3))


def lifted_points(points: np.ndarray, after: PointCloud, distance: float) -> np.ndarray:
    """A mask of ``points`` that ``after`` sees no more: none of its points lies within ``distance`` (m)."""
    from scipy.spatial import cKDTree  # here: the command line's listing imports this module without scipy

    seen = np.asarray(after.points, dtype=float)
    seen = seen[np.isfinite(seen).all(axis=1)]
    if len(seen) == 0:
        return np.ones(len(points), dtype=bool)
    gaps, _ = cKDTree(seen).query(points, distance_upper_bound=distance)
    return np.asarray(~np.isfinite(gaps), dtype=bool)


def opened_fingers(gripper: GripperConfig) -> np.ndarray:
    """(8, 3) the corners of the fully opened fingers' outer faces, flange frame (closing along y, approach z)."""
    side = gripper.max_width / 2.0 + gripper.finger_width
    across = gripper.pad_size[0] / 2.0
    return np.array(
        [
            [x, y, gripper.palm_offset + depth]
            for x in (-across, across)
            for y in (-side, side)
            for depth in (0.0, gripper.hand_depth)
        ]
    )


def tool_down_flange(position: np.ndarray, yaw: float, palm_offset: float) -> np.ndarray:
    """The tool-down flange pose putting the hand base at ``position``, the fingers closing along heading ``yaw``."""
    closing = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    down = np.array([0.0, 0.0, -1.0])
    flange = np.eye(4)
    flange[:3, 0] = np.cross(closing, down)
    flange[:3, 1] = closing
    flange[:3, 2] = down
    flange[:3, 3] = np.asarray(position, dtype=float) + palm_offset * np.array([0.0, 0.0, 1.0])
    return flange


def basket_container(robot: RobotConfig) -> Container:
    """The robot's basket: its inner footprint on the deck, its floor (the deck) and its rim."""
    deck = robot.base_size[2]
    return Container(
        np.asarray(robot.basket_xy, dtype=float),
        np.asarray(robot.basket_size[:2], dtype=float) / 2.0,
        deck,
        deck + robot.basket_size[2],
    )


def place_held_object(
    spot: DropPoint,
    held: HeldObject,
    container: Container,
    release_lowest: float | None,
    gripper: GripperConfig,
    placement: DropPlacementConfig,
) -> DropPoint:
    """Release poses that put the held object inside ``container``, as near ``spot`` as it fits.

    For each of ``placement.yaw_samples`` headings the object's outline over the floor is a box; the hand
    positions that keep it ``placement.fit_margin`` inside the container's walls are an interval per axis.
    Headings where it fits come first, the box's middle as near ``spot`` as the interval allows, the roomier
    fit first among equally near ones. When it fits at no heading, the headings that overhang the least come
    first, the hand over the container's middle, released ``placement.rest_gap`` above the rim.

    Args:
        spot: where the object would go (its outline's middle), without regard to its size.
        held: the held object, flange frame.
        container: the container's opening.
        release_lowest: a fitting object's lowest point is lowered to this height (m); None: the hand is
            released at ``spot``'s height (the paper's bin rule gives the hand's height).
        gripper: palm offset and finger length.
        placement: headings, margin, gaps.

    Returns:
        ``spot`` with the release poses (``flanges``), the hand base at the first (``position``) and how far
        the hand is lowered onto them (``lower``).
    """
    half = container.half - placement.fit_margin
    target = np.asarray(spot.position[:2], dtype=float)
    yaws = np.arange(placement.yaw_samples) * (2.0 * math.pi / placement.yaw_samples)
    # The object's points relative to the hand base at each heading (a turn about the vertical tool axis).
    at_origin = np.array([tool_down_flange(np.zeros(3), yaw, gripper.palm_offset) for yaw in yaws])
    relative = np.einsum("kij,nj->kni", at_origin[:, :3, :3], held.points) + at_origin[:, None, :3, 3]
    # The opened fingers must fit as well: an apple set down by a corner pinched between fingers that the
    # basket's wall kept from opening, and was carried off again.
    fingers = opened_fingers(gripper)
    spread = np.einsum("kij,nj->kni", at_origin[:, :3, :3], fingers) + at_origin[:, None, :3, 3]
    outline = np.concatenate([relative[:, :, :2], spread[:, :, :2]], axis=1)
    low, high = outline.min(axis=1), outline.max(axis=1)
    lowest = min(float(relative[0, :, 2].min()), -gripper.hand_depth)  # the fingertips may reach below it
    first = container.centre - half - low  # hand positions keeping the outline inside, per axis
    last = container.centre + half - high
    slack = np.min(last - first, axis=1)
    fits = slack >= 0.0
    middle = (low + high) / 2.0
    if fits.any():
        # Each fitting heading twice: as near the spot as it fits, and as near the container's middle (the arm
        # may carry an object upright to the middle and not to a far corner); by how far from the spot.
        near_spot = np.clip(target - middle, first, last)
        near_middle = np.clip(container.centre - middle, first, last)
        hands = np.vstack([near_spot, near_middle])
        headings = np.concatenate([np.arange(len(yaws)), np.arange(len(yaws))])
        miss = np.linalg.norm(hands + middle[headings] - target, axis=1)
        fitting = np.concatenate([fits, fits])
        fitting[len(yaws) :] &= np.linalg.norm(near_middle - near_spot, axis=1) > 0.01  # not the same pose twice
        order = [int(k) for k in np.lexsort((-slack[headings], np.round(miss, 2))) if fitting[k]]
        ranks = np.round(miss[order], 2)
        hand_z = float(spot.position[2]) if release_lowest is None else release_lowest - lowest
        how = f"fits at {int(fits.sum())} of {len(yaws)} headings"
    else:
        # The hand over the middle: a long object is gripped near its centroid (the selection prefers that),
        # so its weight rests over the container even when the outline seen is two touching objects.
        # The hand over the middle: the held part's centroid is no guide to where the weight hangs (a rake lifted
        # at one end, its far end on the floor, is seen short; gripped 0.3 m off its middle, it turned 45-70
        # degrees in the fingers during the carry), and a grasp near the middle is what the selection prefers.
        hands = np.tile(container.centre, (len(yaws), 1))
        headings = np.arange(len(yaws))
        overhang = np.max(np.maximum(high - half, -half - low), axis=1)
        order = [int(k) for k in np.argsort(overhang, kind="stable")]
        ranks = np.round(overhang[order], 2)
        hand_z = container.rim + placement.rest_gap - lowest
        if release_lowest is None:
            hand_z = max(hand_z, float(spot.position[2]))
        how = f"fits at no heading: overhangs {overhang[order[0]]:.2f} m at least, laid across the rim"
    # Carried, the object may pivot about the grasp: a point r from the tool axis then sinks by up to r sin(tilt).
    reach = np.hypot(relative[0, :, 0], relative[0, :, 1])
    tilt = math.radians(placement.carry_tilt_deg)
    sunk = min(float(np.min(relative[0, :, 2] - reach * math.sin(tilt))), lowest)
    carry_z = max(hand_z, container.rim + placement.carry_clearance - sunk, float(spot.position[2]))
    # The least carrying height: the object, hanging untilted, clears the rim by carry_clearance.
    clear_z = min(max(hand_z, container.rim + placement.carry_clearance - lowest), carry_z)
    flanges = np.array(
        [tool_down_flange(np.array([*hands[k], hand_z]), float(yaws[headings[k]]), gripper.palm_offset) for k in order]
    )
    position = np.array([*hands[order[0]], hand_z])
    return replace(
        spot,
        position=position,
        flanges=flanges,
        ranks=ranks,
        lower=carry_z - hand_z,
        clear=clear_z - hand_z,
        across=not bool(fits.any()),
        held=held,
        reason=f"{spot.reason}; {held}: {how}",
    )


def is_long_and_thin(held: HeldObject, release: DropReleaseConfig, spill: DropSpillConfig) -> bool:
    """Whether ``held`` goes into the bin hanging upright: seen long (a tool, not a bottle) and thin (not a bag).

    A full trash bag is seen as long as a tool held in the basket (0.55 m), but 0.20 m thick; hung upright it is
    carried 1.6 m high by its knot and swung, and may fall out of the bin's opening.
    """
    return held.length >= release.upright_min_length and float(held.extent[2]) <= spill.upright_max_thickness


def upright_release(
    spot: DropPoint,
    held: HeldObject,
    container: Container,
    gripper: GripperConfig,
    placement: DropPlacementConfig,
    upright: DropReleaseConfig,
) -> DropPoint:
    """Release poses that hang the long held object straight down over the middle of ``container``'s opening.

    The object's longest axis (as seen, flange frame) is turned to point straight down, its longer seen part
    below the grasp first, then the other way; at each of ``placement.yaw_samples`` headings about the
    vertical, the hand is placed so that the object's outline over the floor is centred on the opening. The
    hand is released as low as its opened fingers clear the rim by ``placement.carry_clearance`` (the object
    then reaches into the bin) and carried with the object's seen lowest point that far over the rim, and the
    hand base at least ``upright.carry_height`` high (the unseen part of a tool hangs lower).

    Args:
        spot: the drop point over the container (its height is not used).
        held: the held object, flange frame.
        container: the container's opening.
        gripper: palm offset, finger length and opening.
        placement: headings, clearance over the rim, release height over the floor.
        upright: the least carrying height.

    Returns:
        ``spot`` with the release poses (``flanges``, the preferred way down first), the hand base at the first
        (``position``), how far the hand is lowered onto them (``lower``), and ``upright`` set.
    """
    from scipy.spatial.transform import Rotation  # here: the command line's listing imports this module without scipy

    centred = held.points - held.points.mean(axis=0)
    _, _, axes = np.linalg.svd(centred, full_matrices=False)
    axis = axes[0]
    grip = np.array([0.0, 0.0, gripper.palm_offset + 0.5 * gripper.hand_depth])  # the closing region's middle
    # The longer seen part hangs below the grasp. (Sending the side whose seen points weigh more about the grasp
    # down, a tool's head, lost one more shovel of 7 in the benchmark's basket scenes: the unseen handle weighs too.)
    along = (held.points - grip) @ axis
    if along.max() < -along.min():
        axis = -axis
    fingers = opened_fingers(gripper)
    yaws = np.arange(placement.yaw_samples) * (2.0 * math.pi / placement.yaw_samples)
    flanges, ranks, lowest = [], [], []
    for way, direction in enumerate((axis, -axis)):
        hanging = Rotation.align_vectors([[0.0, 0.0, -1.0]], [direction])[0]
        for yaw in yaws:
            rotation = (Rotation.from_euler("z", yaw) * hanging).as_matrix()
            seen, spread = held.points @ rotation.T, fingers @ rotation.T
            middle = (seen[:, :2].min(axis=0) + seen[:, :2].max(axis=0)) / 2.0
            height = max(
                container.rim + placement.carry_clearance - float(spread[:, 2].min()),
                container.floor + placement.release_height - float(seen[:, 2].min()),
            )
            flange = np.eye(4)
            flange[:3, :3] = rotation
            flange[:3, 3] = [*(container.centre - middle), height]
            flanges.append(flange)
            ranks.append(float(way))
            lowest.append(height + float(seen[:, 2].min()))
    flanges_array = np.array(flanges)
    # The hand base: the palm offset along the approach from the flange.
    hands = flanges_array[:, :3, 3] + gripper.palm_offset * flanges_array[:, :3, 2]
    release = float(np.max(hands[:, 2]))
    carry = max(
        upright.carry_height,
        release + max(0.0, container.rim + placement.carry_clearance - float(np.min(lowest))),
    )
    return replace(
        spot,
        position=hands[0],
        flanges=flanges_array,
        ranks=np.asarray(ranks),
        lower=max(0.0, carry - release),
        clear=0.0,
        across=False,
        upright=True,
        held=held,
        reason=f"{spot.reason}; {held}: hung upright over the middle of the opening",
    )


# -- the carry ---------------------------------------------------------------------------------------------


def carry_swing(start: np.ndarray, goal: np.ndarray, axis_xy: np.ndarray, turn: float) -> float:
    """The hand's turn about the vertical axis through ``axis_xy`` from ``start`` to ``goal`` nearest ``turn`` (rad)."""
    centre = np.asarray(axis_xy, dtype=float)
    start_xy, goal_xy = np.asarray(start)[:2, 3] - centre, np.asarray(goal)[:2, 3] - centre
    swing = math.atan2(goal_xy[1], goal_xy[0]) - math.atan2(start_xy[1], start_xy[0])
    return swing + 2.0 * math.pi * round((turn - swing) / (2.0 * math.pi))


def carry_waypoints(
    start: np.ndarray, goal: np.ndarray, axis_xy: np.ndarray, turn: float, carry: DropCarryConfig
) -> list[np.ndarray]:
    """Flange poses carrying the hand from ``start`` to ``goal`` around the vertical axis through ``axis_xy``.

    The hand turns about the axis by the angle between the two poses nearest ``turn`` (the base joint's change
    from the start configuration to the goal's, so the arm swings the way its base joint goes). Over the
    first ``carry.ramp_fraction`` of the turn it reaches the goal's distance from the axis and height, and its
    orientation turns from the start's (carried round with the swing) to the goal's; the rest of the turn is
    level, at the goal's orientation carried round. Waypoints are at most ``carry.arc_step_deg`` apart.

    Args:
        start: (4, 4) the flange now, robot base frame.
        goal: (4, 4) the flange over the release, robot base frame.
        axis_xy: (2,) where the base joint's vertical axis meets the floor plane, robot base frame (m).
        turn: the base joint's change from the start to the goal configuration (rad).
        carry: the ramp and the waypoints' spacing.

    Returns:
        The waypoints after ``start``, the last equal to ``goal``.
    """
    from scipy.spatial.transform import Rotation  # here: the command line's listing imports this module without scipy

    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    centre = np.asarray(axis_xy, dtype=float)
    start_xy, goal_xy = start[:2, 3] - centre, goal[:2, 3] - centre
    start_angle = math.atan2(start_xy[1], start_xy[0])
    swing = carry_swing(start, goal, centre, turn)
    start_radius, goal_radius = float(np.linalg.norm(start_xy)), float(np.linalg.norm(goal_xy))
    # The orientation: the least rotation that takes the tool axis (carried round with the swing) to the goal's,
    # along the great circle, so its tilt from straight down never grows on the way; followed by a turn about the
    # goal's tool axis (straight down) to the goal's heading, which keeps the tilt and how high the closing axis
    # points. A side grasp's closing axis is level, so an object hanging from the fingers swings under them: a
    # heading turned in the tilted hand's own frame stood the closing axis on end, and a bag held by its knot fell
    # out (bench bags/floor seed 3).
    lead = Rotation.from_euler("z", swing)
    start_axis, goal_axis = lead.apply(start[:3, 2]), goal[:3, 2]
    pitch = _least_rotation(start_axis, goal_axis)
    start_heading = lead.apply(start[:3, 1])
    pitched = pitch.apply(start_heading)
    heading_turn = math.atan2(float(np.cross(pitched, goal[:3, 1]) @ goal_axis), float(pitched @ goal[:3, 1]))
    steps = max(2, math.ceil(abs(swing) / math.radians(carry.arc_step_deg)))
    fractions = sorted({*np.linspace(0.0, 1.0, steps + 1)[1:], carry.ramp_fraction})
    waypoints = []
    for fraction in fractions:
        ramp = min(1.0, fraction / carry.ramp_fraction)
        angle = start_angle + fraction * swing
        radius = start_radius + ramp * (goal_radius - start_radius)
        back = Rotation.from_euler("z", (fraction - 1.0) * swing)  # from the swing's end back to this point
        turned = Rotation.from_rotvec(ramp * heading_turn * goal_axis) * Rotation.from_rotvec(ramp * pitch.as_rotvec())
        tool = back.apply(turned.apply(start_axis))
        heading = back.apply(turned.apply(start_heading))
        closing = heading - (heading @ tool) * tool
        closing /= np.linalg.norm(closing)
        pose = np.eye(4)
        pose[:3, :3] = np.column_stack([np.cross(closing, tool), closing, tool])
        pose[:3, 3] = [
            centre[0] + radius * math.cos(angle),
            centre[1] + radius * math.sin(angle),
            start[2, 3] + ramp * (goal[2, 3] - start[2, 3]),
        ]
        waypoints.append(pose)
    waypoints[-1] = goal.copy()
    return waypoints


def _least_rotation(start: np.ndarray, end: np.ndarray) -> Any:
    """The least rotation (a scipy ``Rotation``) taking the unit vector ``start`` to ``end``."""
    from scipy.spatial.transform import Rotation

    axis = np.cross(start, end)
    sine, cosine = float(np.linalg.norm(axis)), float(np.clip(start @ end, -1.0, 1.0))
    if sine < 1e-9:
        if cosine > 0.0:
            return Rotation.identity()
        # Opposite: half a turn about any axis square to them.
        other = np.array([1.0, 0.0, 0.0]) if abs(start[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        axis = np.cross(start, other)
        return Rotation.from_rotvec(math.pi * axis / np.linalg.norm(axis))
    return Rotation.from_rotvec(math.atan2(sine, cosine) * axis / sine)


def tool_tilt(flange: np.ndarray) -> float:
    """How far the tool axis (flange z) of ``flange`` points away from straight down (rad)."""
    return float(math.acos(float(np.clip(-flange[2, 2], -1.0, 1.0))))
