"""Grasping leaves: find grasps in a cloud, and pick the best one the arm reaches.

Both are computations: they finish inside the tick they start in, and say in their feedback how
long the computation took on the wall clock (the simulated clock does not move during a tick).
They fail for machine-readable reasons, reported as error codes (:mod:`autotrans.behaviours.long_running`):

DetectGrasps (``DetectGraspsError``): 0 NONE; 201 INVALID_INPUT (no cloud to read); 202 EMPTY_CLOUD (the
cloud holds no point); 203 NO_GRASP (no graspable spot in the cloud); 204 NO_OBJECTS (nothing lies on the
support once its plane is removed: an empty floor or an empty basket).

ObjectsSeen is the trees' test of DetectGrasps' last ``error_code``: it fails once a look found nothing on the
support (NO_OBJECTS), so that the retries of a pick stop there instead of looking again at an empty area.

SelectGrasp (``SelectGraspError``): 0 NONE; 301 INVALID_INPUT (no grasps or cloud to read); 302 BAD_SUPPORT
(``support`` is neither floor nor basket); 303 NO_CANDIDATES (the grasp list is empty); 304 NONE_REACHABLE
(no grasp is reachable without collision); 305 NO_SUPPORTED (no reachable grasp has jaw support seen).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from py_trees.common import Status

from autotrans.behaviours.base import Action, Condition, InputUnavailable
from autotrans.behaviours.long_running import ReportsErrors, error_ports
from autotrans.behaviours.ports import input_port, output_port
from autotrans.config import Config
from autotrans.interfaces import Grasp, PointCloud, Pose2D
from autotrans.skills.grasping.centring import centred_on_clusters
from autotrans.skills.grasping.detector import detect_grasps
from autotrans.skills.grasping.execution import clear_of_support
from autotrans.skills.grasping.feasibility import (
    FeasibleGrasp,
    feasible_grasps,
    first_with_free_moves,
    reachable_mask,
)
from autotrans.skills.grasping.low_objects import low_object_grasps
from autotrans.skills.grasping.memory import base_to_odom
from autotrans.skills.grasping.rank import RankConstants
from autotrans.skills.grasping.selection import ObjectShape, closing_tilt_deg, object_shape, select_grasps
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.perception.segmentation import Segmentation, segment_objects

SUPPORTS = ("floor", "basket")


def support_height(config: Config, support: str) -> float:
    """h_min of the paper's rank: the floor, or the bottom of the basket on the deck."""
    if support == "basket":
        return config.robot.base_size[2]
    return config.feasibility.floor_height


def support_region(config: Config, support: str) -> tuple[np.ndarray, np.ndarray] | None:
    """Where objects can lie on the support, (2,) lowest and highest x, y in the base frame; None on the floor.

    In the basket: inside its walls, ``grip.basket_inside_margin`` clear of their inner faces (the walls
    and their rim are the robot's, not objects).
    """
    if support != "basket":
        return None
    centre = np.asarray(config.robot.basket_xy, dtype=float)
    half = np.asarray(config.robot.basket_size[:2], dtype=float) / 2.0 - config.grip.basket_inside_margin
    half = np.maximum(half, 0.0)
    return centre - half, centre + half


def segment_on_support(config: Config, cloud: PointCloud, support: str, rng: np.random.Generator) -> Segmentation:
    """The cloud's objects above ``support`` (its height, and the basket's inside when it is the basket)."""
    return segment_objects(
        cloud, config.segmentation, rng, support_height(config, support), support_region(config, support)
    )


def pregrasp_distances(config: Config, grasps: Sequence[Grasp], support: str) -> np.ndarray | None:
    """Each grasp's pre-grasp distance (m); None on the floor, where ``feasibility.pregrasp_distance`` serves all.

    In the basket at least enough to put the open fingertips ``grip.rim_clearance`` over its rim.
    """
    if support != "basket":
        return None
    positions = np.array([g.position for g in grasps], dtype=float).reshape(-1, 3)
    approaches = np.array([g.approach for g in grasps], dtype=float).reshape(-1, 3)
    return pregrasp_distance_array(config, positions, approaches, support)


def pregrasp_distance_array(config: Config, positions: np.ndarray, approaches: np.ndarray, support: str) -> np.ndarray:
    """:func:`pregrasp_distances` of hand poses given as (N, 3) positions and approach axes; (N,) on any support."""
    distances = np.full(len(positions), config.feasibility.pregrasp_distance)
    if support != "basket":
        return distances
    rim = config.robot.base_size[2] + config.robot.basket_size[2] + config.grip.rim_clearance
    tips = positions[:, 2] + config.gripper.hand_depth * approaches[:, 2]
    rise = np.maximum(-approaches[:, 2], 1e-3)  # backing off against a downward approach rises
    return np.maximum(distances, (rim - tips) / rise)


def reach_filter(config: Config, support: str) -> Callable[[np.ndarray, np.ndarray], np.ndarray] | None:
    """The detector's workspace test on ``support`` (``reach.reachable_before_top_k``): IK at grasp and pre-grasp.

    See :func:`~autotrans.skills.grasping.feasibility.reachable_mask`; None when the setting is off.
    """
    if not config.reach.reachable_before_top_k:
        return None

    def reachable(positions: np.ndarray, rotations: np.ndarray) -> np.ndarray:
        distances = pregrasp_distance_array(config, positions, rotations[:, :, 0], support)
        return reachable_mask(
            positions,
            rotations,
            config.arm,
            config.gripper.palm_offset,
            distances,
            config.feasibility.wrist_singularity_q6,
        )

    return reachable


def grasp_opening(config: Config, grasp: Grasp, support: str) -> float | None:
    """How wide the hand opens for a grasp (m): fully (None) on the floor.

    In the basket: the grasp's width and ``grip.basket_opening_margin`` (fully open, a finger of a
    tilted hand meets the deck or a wall).
    """
    if support != "basket":
        return None
    return min(grasp.width + config.grip.basket_opening_margin, config.gripper.max_width)


def opening_width(config: Config, grasp: Grasp, support: str) -> float:
    """How wide the hand opens for a grasp (m): :func:`grasp_opening`, fully open as the gripper's widest."""
    opening = grasp_opening(config, grasp, support)
    return config.gripper.max_width if opening is None else opening


def checked_config(config: Config, support: str) -> Config:
    """The configuration SelectGrasp's collision checks use: in the basket, the hand open as :func:`grasp_opening`."""
    if support != "basket":
        return config
    feasibility = dataclasses.replace(config.feasibility, width_margin=config.grip.basket_opening_margin)
    return dataclasses.replace(config, feasibility=feasibility)


def approach_limit(config: Config, support: str) -> tuple[np.ndarray, float] | None:
    """The detector's approach limit on the support: none on the floor.

    In the basket: straight down, within ``grip.basket_max_approach_deg``.
    """
    if support != "basket":
        return None
    return np.array([0.0, 0.0, -1.0]), math.radians(config.grip.basket_max_approach_deg)


def from_above(config: Config, grasps: Sequence[Grasp], support: str) -> list[Grasp]:
    """The grasps that may be tried on the support: all on the floor, those from above in the basket.

    From above: approaching within ``grip.basket_max_approach_deg`` of straight down (a hand reaching in
    sideways meets the walls).
    """
    if support != "basket":
        return list(grasps)
    least_descent = math.cos(math.radians(config.grip.basket_max_approach_deg))
    return [g for g in grasps if -float(g.approach[2]) >= least_descent - 1e-9]


def clear_of_support_all(
    config: Config,
    grasps: Sequence[Grasp],
    clusters: Sequence[np.ndarray],
    support: str,
    openings: Sequence[float],
) -> list[Grasp]:
    """Each grasp with its open fingertips kept out of the support (``reach.clear_support``), in order.

    See :func:`~autotrans.skills.grasping.execution.clear_of_support`; the bite is checked on all the
    object clusters' points.
    """
    if not config.reach.clear_support:
        return list(grasps)
    points = np.concatenate([np.asarray(c, dtype=float).reshape(-1, 3) for c in clusters]) if clusters else None
    height = support_height(config, support)
    return [
        clear_of_support(g, points, height, config.gripper, config.grip, opening, config.reach.min_bite_points)
        for g, opening in zip(grasps, openings, strict=True)
    ]


def low_objects_apply(config: Config, support: str) -> bool:
    """Whether the low-object handling (``flat_objects``) applies on ``support``: the floor, the basket if enabled."""
    return support == "floor" or config.flat_objects.in_basket


def scores_at_least(grasp: Grasp, least: float) -> bool:
    """Whether a grasp's detection score reaches ``least``; True for a grasp the detector did not score.

    A grasp without the score's parts (written by hand, as in tests and scripted runs) has an unknown
    score, not a low one, as :func:`~autotrans.skills.grasping.selection.has_jaw_support` treats its support.
    """
    return not grasp.parts or grasp.score >= least - 1e-12


def support_problems(literals: Mapping[str, Any]) -> list[str]:
    """What the loader refuses in a literal ``support`` port: anything but floor or basket."""
    support = literals.get("support")
    if support is not None and support not in SUPPORTS:
        return [f"support={support!r} must be one of {', '.join(SUPPORTS)}"]
    return []


class DetectGraspsError(enum.IntEnum):
    """Why DetectGrasps failed."""

    NONE = 0
    INVALID_INPUT = 201
    EMPTY_CLOUD = 202
    NO_GRASP = 203
    NO_OBJECTS = 204


class DetectGrasps(ReportsErrors, Action):
    """Find grasps on the objects of a cloud: support plane removed, clusters kept, GPD-style candidates, the best K.

    The support (the floor, or the basket's bottom) is removed by a plane fit and the detector runs on
    the object clusters above it only (:mod:`autotrans.skills.perception.segmentation`); in the basket
    only what lies inside its walls counts (:func:`support_region`) and only grasps from above are sought
    (:func:`approach_limit`). Only candidates the arm reaches at grasp and pre-grasp compete for the best K
    (:func:`reach_filter`, ``reach.reachable_before_top_k``). The clusters go to ``objects``, for SelectGrasp.
    FAILURE is what ends the collect loops of the task trees: no object is left on the support (error code NO_OBJECTS,
    204) or nothing on it is graspable (NO_GRASP, 203).
    """

    NODE_ID = "DetectGrasps"
    PORTS = (
        input_port("cloud", PointCloud, required=True, description="the registered cloud, robot base frame"),
        input_port("support", str, default="floor", description="what the objects lie on: floor or basket"),
        output_port("grasps", list, required=True, description="the best grasps, best first"),
        output_port(
            "objects", list, description="the object clusters grasps were sought on: (N, 3) points each, biggest first"
        ),
        *error_ports(),
    )
    REQUIRES = ("config", "random")
    ERROR_CODES = DetectGraspsError

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        return support_problems(literals)

    def initialise(self) -> None:
        self.clear_outcome()
        self._found = ""

    def update(self) -> Status:
        config = self.resources.config
        cloud: PointCloud = self.get_input("cloud")
        support = self.get_input("support")
        if support not in SUPPORTS:
            return self.fail(
                DetectGraspsError.INVALID_INPUT, f"support {support!r} is not one of {', '.join(SUPPORTS)}"
            )
        if len(cloud) == 0:
            return self.fail(DetectGraspsError.EMPTY_CLOUD, "the cloud holds no point")
        started = time.perf_counter()
        segmentation = segment_on_support(config, cloud, support, self.resources.random("segmentation"))
        segmenting = time.perf_counter() - started
        objects = segmentation.objects
        if segmentation.cluster_count == 0:
            status = self.fail(
                DetectGraspsError.NO_OBJECTS,
                f"no object on the {support} in {len(cloud)} points ({segmentation.counts['support']} on the "
                f"support, {segmentation.counts['noise']} in clusters under {config.segmentation.min_cluster_points})",
            )
            self.feedback_message += f" ({segmenting:.2f} s)"
            return status
        rng = self.resources.random("grasp_detection")
        result = detect_grasps(
            objects,
            config.grasping,
            config.gripper,
            rng,
            approach_limit(config, support),
            free_space=cloud,
            normal_scales=config.normal_scales,
            reachable=reach_filter(config, support),
            normal_turns=config.flat_objects.normal_turns if low_objects_apply(config, support) else 0,
            normal_max_tilt_deg=config.flat_objects.normal_max_tilt_deg,
        )
        seconds = segmenting + result.timings.get("total", 0.0)
        where = f"{len(objects)} points of {segmentation.cluster_count} objects"
        if not result.grasps:
            status = self.fail(
                DetectGraspsError.NO_GRASP, f"no grasp in {where} ({result.candidates_total} candidates)"
            )
            self.feedback_message += f" ({seconds:.2f} s)"
            return status
        self.set_output("grasps", result.grasps)
        self.set_output("objects", [segmentation.cluster(i).points for i in range(segmentation.cluster_count)])
        beyond = result.counts.get("out_of_reach", 0)
        reach = f" ({beyond} more out of the arm's reach)" if beyond else ""
        self._found = f"{len(result.grasps)} grasps from {result.candidates_total} candidates{reach} in {where}"
        self.feedback_message = f"{self._found} ({seconds:.2f} s)"
        return self.succeed()

    def summary(self) -> str:
        return self._found if self.error_code == DetectGraspsError.NONE else ""


class ObjectsSeen(Condition):
    """SUCCESS unless the last DetectGrasps found nothing on its support (``detect_error`` NO_OBJECTS, 204).

    The pick trees test it before they try again: a retry of a pick registers and detects anew, which
    over the basket means three hand-eye views, and an area the last look found empty stays empty until
    something moves (the round's readjust and its look decide that). Any other outcome (objects found, a
    grasp that failed for another reason, no look yet) lets the retry go on.
    """

    NODE_ID = "ObjectsSeen"
    PORTS = (
        input_port(
            "detect_error",
            int,
            default="{detect_error}",
            description="DetectGrasps' error_code output (unwritten: nothing has looked yet)",
        ),
    )

    def update(self) -> Status:
        try:
            code = int(self.get_input("detect_error"))
        except InputUnavailable:
            code = int(DetectGraspsError.NONE)
        empty = code == DetectGraspsError.NO_OBJECTS
        self.feedback_message = "the last look found no object" if empty else "objects may be left"
        return Status.FAILURE if empty else Status.SUCCESS


class SelectGraspError(enum.IntEnum):
    """Why SelectGrasp failed."""

    NONE = 0
    INVALID_INPUT = 301
    BAD_SUPPORT = 302
    NO_CANDIDATES = 303
    NONE_REACHABLE = 304
    NO_SUPPORTED = 305


class SelectGrasp(ReportsErrors, Action):
    """Keep the grasps the arm reaches without collision and choose by the paper's rank R = w*h*v among the good ones.

    In the basket only grasps approaching from above are tried (``grip.basket_max_approach_deg``), each
    pre-grasp lies far enough back for the fingertips to clear the rim, and when no reachable grasp has
    jaw support seen the reachable ones are ranked without it (``grip.basket_support_fallback``). A grasp whose
    open fingertips reach into the support (the detector never saw the removed floor or basket bottom) is
    first backed off along its approach until they clear it (:func:`clear_of_support_all`). Good grasps
    (:mod:`autotrans.skills.grasping.selection`): jaw support seen on both jaws; on long
    objects near the object's centroid and closing at or below its widest section, when any grasp is
    (the objects are DetectGrasps' clusters on ``objects``, or, unbound, the clusters of ``cloud`` above
    the support); a closing axis near horizontal, when any is; a detection score near the best.
    FAILURE when no grasp is reachable without collision (the paper's "no collision-free
    trajectory", error code NONE_REACHABLE, 304; also when no reachable grasp's straight approach and lift
    are free: :func:`~autotrans.skills.grasping.feasibility.first_with_free_moves`, in the selection's order)
    or none reachable has jaw support (NO_SUPPORTED, 305; also when, from the floor, none scores at least
    ``score_floor.least_floor``); the message says how many grasps were tried. Within each tier below, the
    grasps scoring at least the highest of ``score_floor.floors`` any of them reaches are chosen among first,
    so a weak grasp meeting more preferences does not win over a strong one (``score_floor``). Before
    the feasibility checks each grasp may be centred on its object's section along the closing axis
    (``hand_fit.centre``, :mod:`autotrans.skills.grasping.centring`); the good grasps are sought first among
    those whose section fits the open hand and whose closing axis lies within ``hand_fit.parallel_tilt_deg`` of
    level, then among those that fit, then among all. With a robot, the arm's current joint positions choose
    between equally good IK solutions.
    """

    NODE_ID = "SelectGrasp"
    PORTS = (
        input_port("grasps", list, required=True, description="candidate grasps, robot base frame"),
        input_port("support", str, default="floor", description="what the objects lie on: floor or basket"),
        input_port("cloud", PointCloud, description="the registered cloud to avoid (robot base frame)"),
        input_port(
            "objects",
            list,
            description="DetectGrasps' object clusters ((N, 3) points each); unbound: the cloud is segmented again",
        ),
        output_port(
            "grasp",
            FeasibleGrasp,
            required=True,
            description="the chosen grasp with its pre-grasp and grasp arm configurations",
        ),
        *error_ports(),
    )
    REQUIRES = ("config",)
    USES = ("robot",)
    ERROR_CODES = SelectGraspError

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        support = literals.get("support")
        if support is not None and support not in SUPPORTS:
            return [f"support={support!r} must be one of {', '.join(SUPPORTS)}"]
        return []

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self._scenes: dict[str, CollisionScene] = {}

    def initialise(self) -> None:
        self.clear_outcome()
        self._chosen = ""
        self._segmented: tuple[PointCloud, list[np.ndarray]] | None = None

    def update(self) -> Status:
        config = self.resources.config
        grasps: Sequence[Grasp] = self.get_input("grasps")
        support = self.get_input("support")
        if support not in SUPPORTS:
            return self.fail(SelectGraspError.BAD_SUPPORT, f"support {support!r} is not one of {', '.join(SUPPORTS)}")
        cloud: PointCloud | None = self.get_input("cloud")
        if not grasps:
            return self.fail(SelectGraspError.NO_CANDIDATES, "the grasp list is empty")
        started = time.perf_counter()
        scene = self._scenes.get(support)
        if scene is None:
            scene = self._scenes[support] = CollisionScene.from_config(checked_config(config, support))
        scene.set_cloud(None if cloud is None else cloud.points)
        reference = None
        if self.resources.robot is not None:
            reference = np.asarray(self.resources.robot.arm.joint_state().positions, dtype=float)
        selection = config.selection
        height = support_height(config, support)
        # Fingertips out of the support, then centred on their objects (the open hand's room around a can is a
        # centimetre a side).
        from_top = from_above(config, grasps, support)
        openings = [opening_width(config, g, support) for g in from_top]
        clusters = self._clusters(cloud, support)
        lifted = clear_of_support_all(config, from_top, clusters, support, openings)
        tried, fits, on_long = centred_on_clusters(
            lifted,
            clusters,
            config.gripper,
            openings,
            config.hand_fit,
            selection.long_object_length,
        )
        # On a low object (crushed, lying) the near-vertical grasps are levelled, fingertips low; the others on it,
        # a fingertip held high over it, come last.
        flat = config.flat_objects
        if not low_objects_apply(config, support):
            flat = dataclasses.replace(flat, prefer_low_pads=False)
        low = low_object_grasps(tried, clusters, height, config.gripper, flat, openings, config.hand_fit.end_share)
        tried = low.grasps
        deferred = {id(grasp) for grasp, flag in zip(tried, low.deferred, strict=True) if flag}
        levelled = {id(grasp) for grasp, flag in zip(tried, low.suited, strict=True) if flag}
        fitting = {id(grasp) for grasp, fit in zip(tried, fits, strict=True) if fit}
        long_objects = {id(grasp) for grasp, long in zip(tried, on_long, strict=True) if long}
        reachable = feasible_grasps(
            tried,
            scene,
            height,
            RankConstants.from_config(config),
            reference,
            pair_wrap=selection.pair_wrap,
            max_joint_step=selection.max_joint_step,
            pregrasp_distances=pregrasp_distances(config, tried, support),
        )
        shapes = self._object_shapes(cloud, support) if reachable else []
        least_score = config.score_floor.least_floor if support == "floor" else config.score_floor.least_basket

        def ranked(candidates: Sequence[FeasibleGrasp]) -> list[FeasibleGrasp]:
            # Grasps scoring under the least score are refused as those without jaw support are.
            candidates = [c for c in candidates if scores_at_least(c.grasp, least_score)]
            good = select_grasps(
                candidates,
                shapes,
                selection,
                config.gripper,
                config.grasping.extremal_threshold,
                config.grip,
                config.slender,
            ).ordered
            unseen_sides = support == "basket" and config.grip.basket_support_fallback
            # A levelled grasp on a low object: its 2-4 cm sides are rarely seen by the detector.
            if config.flat_objects.support_unseen and candidates and all(id(c.grasp) in levelled for c in candidates):
                unseen_sides = True
            if not good and unseen_sides:
                # Seen from above, the hand-eye views rarely show an object's sides: rank the reachable grasps.
                unsupported = dataclasses.replace(selection, min_jaw_contacts=0)
                good = select_grasps(
                    candidates,
                    shapes,
                    unsupported,
                    config.gripper,
                    config.grasping.extremal_threshold,
                    config.grip,
                    config.slender,
                ).ordered
            return good

        fit = config.hand_fit
        exempt = long_objects | fitting

        def order(candidates: Sequence[FeasibleGrasp]) -> list[FeasibleGrasp]:
            # Grasps whose object fits the open hand first (one wider is gripped along a chord), of those first the
            # ones with pads parallel to vertical walls; each tier only when it has a good grasp. Grasps on long
            # objects are in every tier: the centroid preference orders them (a tool gripped far from it pivots).
            fit_first = [r for r in candidates if id(r.grasp) in exempt] if fit.prefer_fit else []
            parallel = [
                r
                for r in fit_first
                if id(r.grasp) in long_objects or closing_tilt_deg(r.grasp) <= fit.parallel_tilt_deg + 1e-9
            ]
            for tier in (parallel, fit_first, list(candidates)):
                good = (strong_first(tier, ranked) if within else ranked(tier)) if tier else []
                if good:
                    return good
            return []

        floors = sorted(set(config.score_floor.floors), reverse=True)
        within = config.score_floor.within_tiers

        def strong_first(
            candidates: Sequence[FeasibleGrasp], select: Callable[[Sequence[FeasibleGrasp]], list[FeasibleGrasp]]
        ) -> list[FeasibleGrasp]:
            # A weak grasp (a jaw on a bag's body) meeting every preference is not worth more than a strong one
            # meeting fewer: the grasps above the highest floor any of them reaches are selected first.
            for floor in floors:
                strong = [r for r in candidates if scores_at_least(r.grasp, floor)]
                kept = select(strong) if 0 < len(strong) < len(candidates) else []
                if kept:
                    return kept
            return select(candidates)

        def preferred(candidates: Sequence[FeasibleGrasp]) -> list[FeasibleGrasp]:
            return order(candidates) if within else strong_first(candidates, order)

        # Where the odometry puts the base: the chosen grasps are remembered there, to try another object first.
        odometry = self.resources.robot.odometry.pose() if self.resources.robot is not None else Pose2D(0, 0, 0)
        memory = self.resources.chosen_grasps

        recent = {
            id(r)
            for r in reachable
            if memory.near(
                base_to_odom(r.grasp.position, odometry),
                selection.retry_elsewhere_radius,
                selection.retry_elsewhere_count,
            )
        }

        def fresh_first(candidates: Sequence[FeasibleGrasp]) -> list[FeasibleGrasp]:
            # The selection among grasps away from the latest chosen ones; among all when it keeps none of them.
            fresh = [r for r in candidates if id(r) not in recent]
            kept = preferred(fresh) if len(fresh) < len(candidates) else []
            return kept if kept else preferred(candidates)

        def low_pads_first(candidates: Sequence[FeasibleGrasp]) -> list[FeasibleGrasp]:
            # The selection among the grasps not deferred on low objects; among all when it keeps none of them.
            suited = [r for r in candidates if id(r.grasp) not in deferred]
            kept = fresh_first(suited) if 0 < len(suited) < len(candidates) else []
            return kept if kept else fresh_first(candidates)

        chosen = low_pads_first(reachable)
        # The approach and the lift must be possible too (a palm sweeping a wall, a lift out of reach), best first.
        best, passed_over = first_with_free_moves(reachable, low_pads_first, scene, config.motion, chosen)
        elapsed = time.perf_counter() - started
        failure: tuple[SelectGraspError, str] | None = None
        if not reachable:
            above = "" if len(tried) == len(grasps) else f" ({len(tried)} approach from above)"
            failure = (
                SelectGraspError.NONE_REACHABLE,
                f"none of {len(grasps)} grasps{above} is reachable without collision",
            )
        elif not chosen:
            scored = sum(1 for r in reachable if scores_at_least(r.grasp, least_score))
            failure = (
                SelectGraspError.NO_SUPPORTED,
                f"none of the {len(reachable)} reachable grasps (of {len(grasps)}) has "
                f"{selection.min_jaw_contacts} viable contact(s) seen on a jaw"
                + (f" and a score of at least {least_score:.2f} ({scored} have)" if least_score > 0.0 else ""),
            )
        elif best is None:
            failure = (
                SelectGraspError.NONE_REACHABLE,
                f"none of the {len(passed_over)} grasps checked ({len(reachable)} reachable of {len(grasps)}) has a "
                f"free approach and lift (the best: {passed_over[0][1]})",
            )
        if failure is not None:
            status = self.fail(*failure)
            self.feedback_message += f" ({elapsed:.3f} s)"
            return status
        assert best is not None  # the last branch above fails when no grasp passed
        memory.remember(base_to_odom(best.grasp.position, odometry))
        self.set_output("grasp", best)
        centred_from = {id(original): moved for original, moved in zip(from_top, tried, strict=True)}
        self._chosen = describe_choice(best, [centred_from.get(id(g), g) for g in grasps], len(reachable))
        backed_off = sum(1 for a, b in zip(from_top, lifted, strict=True) if a is not b)
        self.feedback_message = (
            f"{len(reachable)} of {len(grasps)} grasps reachable ({backed_off} backed off the support), "
            f"{len(chosen)} good, {len(passed_over)} passed over "
            f"for their approach or lift; best R = {best.rank:.4f} "
            f"(w {best.w:.2f}, h {best.h:.3f}, v {best.v:.3f}, score {best.grasp.score:.3f}) in {elapsed:.3f} s"
        )
        return self.succeed()

    def _object_shapes(self, cloud: PointCloud | None, support: str) -> list[ObjectShape]:
        """The objects' shapes, when a shape preference is on: DetectGrasps' clusters, else the cloud's segmented."""
        config = self.resources.config
        if not (config.selection.prefer_centroid or config.selection.prefer_widest):
            return []
        clusters = self._clusters(cloud, support)
        return [object_shape(np.asarray(points, dtype=float), config.selection) for points in clusters if len(points)]

    def _clusters(self, cloud: PointCloud | None, support: str) -> Sequence[np.ndarray]:
        """The object clusters: DetectGrasps' on ``objects``, else the cloud's segmented (once per tick)."""
        clusters: Sequence[np.ndarray] | None = self.get_input("objects")
        if clusters is not None:
            return clusters
        if cloud is None or len(cloud) == 0:
            return []
        if self._segmented is None or self._segmented[0] is not cloud:
            config = self.resources.config
            segmentation = segment_on_support(config, cloud, support, self.resources.random("segmentation"))
            self._segmented = (cloud, [segmentation.cluster(i).points for i in range(segmentation.cluster_count)])
        return self._segmented[1]

    def summary(self) -> str:
        return self._chosen if self.error_code == SelectGraspError.NONE else ""


def describe_choice(best: FeasibleGrasp, grasps: Sequence[Grasp], reachable: int) -> str:
    """One line on a chosen grasp: where, how wide, its rank, and how many grasps were reachable of how many."""
    position = ", ".join(f"{v:+.3f}" for v in best.grasp.position)
    detector_rank = next((i + 1 for i, g in enumerate(grasps) if g is best.grasp), 0)
    return (
        f"grasp at ({position}) m ({best.grasp.frame} frame), width {best.grasp.width * 1000:.0f} mm, "
        f"R = {best.rank:.4f} (w {best.w:.2f}, h {best.h:.3f}, v {best.v:.3f}), detector's #{detector_rank}; "
        f"{reachable} of {len(grasps)} grasps reachable"
    )
