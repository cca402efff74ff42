"""The escape from an enclosed start: a pass-through zone once per goal, only when no path leaves the start."""

import pytest

from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.escape import EscapingPlanner


class Enclosed(Exception):
    pass


class Zones:
    def __init__(self) -> None:
        self.calls: list[tuple] = []
        self.open = False

    def pass_through(self, layer: str, x: float, y: float, radius: float) -> None:
        self.calls.append(("pass", layer, x, y, radius))
        self.open = True

    def end_pass_through(self) -> None:
        self.calls.append(("end",))
        self.open = False


def make(zones: Zones, enclosed_without_zone: bool = True, enclosed_with_zone: bool = False):
    def plan(start: Pose2D, goal: Pose2D) -> str:
        if (enclosed_with_zone if zones.open else enclosed_without_zone) and goal.x > 0.0:
            raise Enclosed("no path")
        if goal.x < -5.0:
            raise ValueError("goal off the map")
        return f"path to {goal.x:g}"

    def enclosed(error: Exception, radius: float) -> bool:
        return isinstance(error, Enclosed) and radius == 2.0

    return EscapingPlanner(plan, enclosed, zones, "cameras", 2.0)


def test_an_enclosed_start_opens_a_zone_around_it_once_per_goal_and_a_new_goal_ends_it():
    zones = Zones()
    planner = make(zones)
    start, goal = Pose2D(1.0, 2.0, 0.0), Pose2D(10.0, 0.0, 0.0)
    assert planner(start, goal) == "path to 10"
    assert zones.calls == [("pass", "cameras", 1.0, 2.0, 2.0)] and planner.escapes == 1
    assert planner(Pose2D(1.5, 2.0, 0.0), goal) == "path to 10"  # the same goal: the zone stays, no new one
    assert len(zones.calls) == 1
    assert planner(start, Pose2D(-1.0, 0.0, 0.0)) == "path to -1"  # a new goal ends it
    assert zones.calls[-1] == ("end",) and not zones.open


def test_a_start_enclosed_even_with_the_zone_fails_and_other_errors_pass_unchanged():
    zones = Zones()
    planner = make(zones, enclosed_with_zone=True)
    with pytest.raises(Enclosed):
        planner(Pose2D(0.0, 0.0, 0.0), Pose2D(3.0, 0.0, 0.0))
    with pytest.raises(Enclosed):  # once per goal: the second failure is the planner's
        planner(Pose2D(0.0, 0.0, 0.0), Pose2D(3.0, 0.0, 0.0))
    assert planner.escapes == 1
    fresh = Zones()
    with pytest.raises(ValueError, match="off the map"):
        make(fresh)(Pose2D(0.0, 0.0, 0.0), Pose2D(-9.0, 0.0, 0.0))
    assert fresh.calls == []


def test_a_start_that_is_not_enclosed_opens_no_zone():
    zones = Zones()
    planner = make(zones, enclosed_without_zone=False)
    assert planner(Pose2D(0.0, 0.0, 0.0), Pose2D(3.0, 0.0, 0.0)) == "path to 3"
    assert zones.calls == [] and planner.escapes == 0


def test_open_zone_opens_once_per_goal_and_only_near_where_the_goal_began():
    zones = Zones()
    planner = make(zones, enclosed_without_zone=False)
    goal = Pose2D(3.0, 0.0, 0.0)
    planner(Pose2D(0.0, 0.0, 0.0), goal)  # the goal's first plan: it began at the origin
    assert planner.open_zone(Pose2D(2.5, 0.0, 0.0), goal) is False  # on its way: what stopped it stays
    assert planner.open_zone(Pose2D(0.5, 0.5, 0.0), goal) is True
    assert planner.open_zone(Pose2D(0.5, 0.5, 0.0), goal) is False
    assert zones.calls == [("pass", "cameras", 0.5, 0.5, 2.0)] and planner.escapes == 1
