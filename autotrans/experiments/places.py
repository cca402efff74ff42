"""Where a campaign trial puts the pile, the bin and the robot: random free places of the world, checked first.

The paper moved its pick and drop points and the robot's start about the test area from trial to
trial (REFERENCE.md, "The paper"; its Fig. 9 maps them). A campaign does the same: each trial draws
its places from its own random stream, and keeps a draw only when

- the world's own clearance checks pass: the pile's circle (``scene.pile_radius``), the bin's
  circumscribed circle and the base's circumscribed circle at the start each keep clear of every
  obstacle and of the block's edge (:meth:`~autotrans.sim.worlds.WorldSpec.is_free`, the checks
  ``open_session`` makes), with ``experiment.place_margin`` to spare;
- the robot fits where it works: ``robot.camera_target`` before the pick point, facing it as it comes
  from its start, and before the bin, facing it as it comes from the pick point (the places carry these
  headings as the points' yaw), and also facing each from the world's start (where the trial puts its
  work poses ``pick_goal`` and ``drop_goal`` when it is given the points without a yaw);
- the prior map (``navigation.map_file``) agrees: the start and those working places lie on known free
  cells that the base can drive between — one connected piece of the map's free space shrunk by the
  base's half-width (scipy's distance transform and labelling);
- the pick and drop points lie ``experiment.min_pick_drop_distance`` to ``max_pick_drop_distance`` apart,
  and the start keeps ``experiment.min_start_distance`` from the pile and the bin.

So a trial never starts with a place the trial itself would refuse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.interfaces import Pose2D

#: Places are rounded to this many decimals (mm, mrad): the JSON record and the trial see the same numbers.
PLACE_DECIMALS = 3


@dataclass(frozen=True)
class TrialPlaces:
    """A trial's places in world metres.

    Attributes:
        pick: the pile's centre and the heading the robot works facing it along (x, y, yaw): from its start.
        drop: the bin's centre and the heading the robot works facing it along (x, y, yaw): from the pick point.
        start: the robot's start pose (x, y, yaw).
    """

    pick: tuple[float, float, float]
    drop: tuple[float, float, float]
    start: Pose2D

    def as_dict(self) -> dict[str, list[float]]:
        """JSON-ready: ``{"pick": [x, y, yaw], "drop": [x, y, yaw], "start": [x, y, yaw]}``."""
        return {
            "pick": list(self.pick),
            "drop": list(self.drop),
            "start": [self.start.x, self.start.y, self.start.yaw],
        }


def _round(value: float) -> float:
    return round(float(value), PLACE_DECIMALS)


def _facing(point: tuple[float, float], came_from: tuple[float, float]) -> tuple[float, float, float]:
    """``point`` with the heading from ``came_from`` toward it."""
    return point[0], point[1], math.atan2(point[1] - came_from[1], point[0] - came_from[0])


class PlaceSampler:
    """Draws checked places for trials in one world (the world file and the prior map read once)."""

    def __init__(self, config: Config, world: Any = None, prior_map: Any = None) -> None:
        """Read the world and the map.

        Args:
            config: the configuration (``scene.world``, ``navigation.map_file``, ``experiment``, sizes).
            world: the :class:`~autotrans.sim.worlds.WorldSpec`; None = ``scene.world`` loaded.
            prior_map: the map's :class:`~autotrans.skills.navigation.grid.OccupancyGrid`; None = read
                ``navigation.map_file``.

        Raises:
            InputError: for an unknown world, a missing map, or distance limits that cannot hold together.
        """
        from autotrans.experiments.trial import _navigation_map
        from autotrans.sim.session import base_circumscribed_radius
        from autotrans.sim.worlds import load_world

        experiment = config.experiment
        if experiment.min_pick_drop_distance > experiment.max_pick_drop_distance:
            raise InputError(
                f"experiment.min_pick_drop_distance = {experiment.min_pick_drop_distance:g} is above "
                f"experiment.max_pick_drop_distance = {experiment.max_pick_drop_distance:g}; lower the first"
            )
        self.config = config
        self.world = world if world is not None else load_world(config.scene.world)
        grid = prior_map if prior_map is not None else _navigation_map(config)
        self.geometry = grid.geometry
        margin = experiment.place_margin
        self.base_radius = base_circumscribed_radius(config)
        self.pile_clearance = config.scene.pile_radius + margin
        self.bin_clearance = math.hypot(*config.scene.bin_size[:2]) / 2.0 + margin
        self.start_clearance = self.base_radius + margin
        # Known free cells far enough from anything occupied or unknown for the base's half-width to pass.
        free = ~(grid.occupied() | grid.unknown())
        room = ndimage.distance_transform_edt(free) * grid.geometry.resolution
        passable = room > config.robot.base_size[1] / 2.0
        self.components, _ = ndimage.label(passable)

    def _component(self, x: float, y: float) -> int:
        """The label of the map's passable piece holding (x, y); 0 when off the map or not passable."""
        rows, cols = self.geometry.world_to_cell(np.array([[x, y]]))
        if not bool(self.geometry.contains(rows, cols)[0]):
            return 0
        return int(self.components[rows[0], cols[0]])

    def _working_place(self, point: tuple[float, float, float]) -> tuple[float, float]:
        """Where the base stands to work at ``point``, facing it along its yaw (approach_pose's nominal place)."""
        ahead = self.config.robot.camera_target[0]
        return point[0] - ahead * math.cos(point[2]), point[1] - ahead * math.sin(point[2])

    def check(self, places: TrialPlaces) -> list[str]:
        """Every rule the places break, one line each (empty when they are good)."""
        experiment = self.config.experiment
        world = self.world
        problems: list[str] = []
        pick, drop, start = places.pick[:2], places.drop[:2], (places.start.x, places.start.y)
        if not world.is_free(*pick, radius=self.pile_clearance):
            problems.append(f"pick {pick}: no room for the pile (radius {self.pile_clearance:g} m)")
        if not world.is_free(*drop, radius=self.bin_clearance):
            problems.append(f"drop {drop}: no room for the bin (radius {self.bin_clearance:g} m)")
        if not world.is_free(*start, radius=self.start_clearance):
            problems.append(f"start {start}: no room for the base (radius {self.start_clearance:g} m)")
        apart = math.dist(pick, drop)
        if not experiment.min_pick_drop_distance <= apart <= experiment.max_pick_drop_distance:
            problems.append(f"pick and drop {apart:.2f} m apart, outside the experiment's limits")
        if math.dist(start, pick) < self.pile_clearance + self.base_radius + experiment.min_start_distance:
            problems.append("start too near the pile")
        if math.dist(start, drop) < self.bin_clearance + self.base_radius + experiment.min_start_distance:
            problems.append("start too near the bin")
        # Given two numbers a point's work pose faces it from the world's start (approach_pose): both
        # headings are checked, so the places hold whether the trial is given the yaw or not.
        from_world_start = (world.start[0], world.start[1])
        stands = {
            "start": start,
            "at the pile": self._working_place(places.pick),
            "at the bin": self._working_place(places.drop),
            "at the pile facing it from the world's start": self._working_place(_facing(pick, from_world_start)),
            "at the bin facing it from the world's start": self._working_place(_facing(drop, from_world_start)),
        }
        for name, place in stands.items():
            if name != "start" and not world.is_free(*place, radius=self.base_radius):
                problems.append(f"the base does not fit {name} {place}")
        pieces = {name: self._component(*place) for name, place in stands.items()}
        if 0 in pieces.values():
            problems.append("a place of the robot is not on the map's passable free space")
        elif len(set(pieces.values())) > 1:
            problems.append("the map's free space does not connect the robot's places")
        return problems

    def draw(self, rng: np.random.Generator) -> TrialPlaces:
        """Draw places until they pass :meth:`check` (``experiment.place_tries`` at most).

        Raises:
            InputError: when no draw passes (the world has too little free space for these rules).
        """
        x0, y0, x1, y1 = self.world.bounds
        tries = self.config.experiment.place_tries
        for _ in range(tries):
            values = rng.uniform([x0, y0, x0, y0, x0, y0, -math.pi], [x1, y1, x1, y1, x1, y1, math.pi])
            x_pick, y_pick, x_drop, y_drop, x_start, y_start, yaw = (_round(v) for v in values)
            pick_yaw = _round(math.atan2(y_pick - y_start, x_pick - x_start))
            drop_yaw = _round(math.atan2(y_drop - y_pick, x_drop - x_pick))
            places = TrialPlaces((x_pick, y_pick, pick_yaw), (x_drop, y_drop, drop_yaw), Pose2D(x_start, y_start, yaw))
            if not self.check(places):
                return places
        raise InputError(
            f"world {self.world.name!r}: no free places for the pile, the bin and the robot in {tries} draws; "
            "lower experiment.place_margin, experiment.min_pick_drop_distance or experiment.min_start_distance"
        )
