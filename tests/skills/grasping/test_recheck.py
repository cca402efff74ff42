"""The look before the approach: the grasp's registered points seen free by a later view mean the object left."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.interfaces import Grasp, PointCloud
from autotrans.skills.grasping.recheck import Recheck, closing_region, recheck_grasp

CONFIG = Config()
RECHECK = CONFIG.recheck
BIN = CONFIG.grasping.visibility_bin
DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # approach down, closing along y
OBJECT_AT = np.array([1.3, 0.1, 0.0])
CAMERA = np.array([0.5, 0.0, 1.0])  # a fixed camera's place, in front of and above the pile
LATER_CAMERA = np.array([0.6, 0.4, 1.1])


def box_surface(centre: np.ndarray, size: float, step: float = 0.004) -> np.ndarray:
    """Points on the five visible faces of a cube of edge ``size`` standing on the floor at ``centre``."""
    ticks = np.arange(-size / 2, size / 2 + 1e-9, step)
    a, b = np.meshgrid(ticks, ticks)
    a, b = a.ravel(), b.ravel()
    top = np.column_stack([a, b, np.full_like(a, size)])
    heights = b + size / 2
    sides = [np.column_stack([np.full_like(a, sign * size / 2), a, heights]) for sign in (-1.0, 1.0)] + [
        np.column_stack([a, np.full_like(a, sign * size / 2), heights]) for sign in (-1.0, 1.0)
    ]
    return np.vstack([top, *sides]) + centre


def floor(step: float = 0.003) -> np.ndarray:
    """The floor around the object."""
    x, y = np.meshgrid(np.arange(0.9, 1.9, step), np.arange(-0.4, 0.6, step))
    return np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])


def cloud(points: np.ndarray, viewpoint: np.ndarray) -> PointCloud:
    return PointCloud(points, "base", viewpoint[None])


def grasp_on_object(centre: np.ndarray = OBJECT_AT, size: float = 0.06) -> Grasp:
    """Top down, the hand base 1 cm over the cube's top."""
    return Grasp(centre + [0.0, 0.0, size + 0.01], DOWN.copy(), width=size)


def registered() -> PointCloud:
    return cloud(np.vstack([box_surface(OBJECT_AT, 0.06), floor()]), CAMERA)


def test_the_closing_region_holds_the_object_between_the_fingers_above_the_support():
    points = registered().points
    inside = closing_region(grasp_on_object(), points, CONFIG.gripper, 0.0, RECHECK)
    assert inside.sum() > 100
    assert np.all(points[inside, 2] >= RECHECK.support_margin)
    assert np.all(np.abs(points[inside, 1] - OBJECT_AT[1]) <= 0.5 * (0.06 + RECHECK.region_margin) + 1e-9)


def test_an_object_still_in_place_passes_and_one_gone_is_seen_moved():
    grasp = grasp_on_object()
    still = recheck_grasp(grasp, registered(), [registered()], CONFIG.gripper, 0.0, BIN, RECHECK)
    assert still.points > RECHECK.least_points and not still.moved(RECHECK)
    assert still.free_share < 0.1 and still.later_views == 1
    # Blown away: the camera now sees the floor where the cube stood.
    gone = recheck_grasp(grasp, registered(), [cloud(floor(), CAMERA)], CONFIG.gripper, 0.0, BIN, RECHECK)
    # Points nearer the floor than the margin along the ray are not known free: the share stays below 1.
    assert gone.moved(RECHECK) and gone.free_share > 0.75


def test_a_view_hidden_by_the_arm_or_holes_does_not_condemn_the_grasp():
    grasp = grasp_on_object()
    # A plate (the arm) between the camera and where the cube stood: nothing behind it is known.
    ticks = np.arange(-0.15, 0.15, 0.003)
    a, b = np.meshgrid(ticks, ticks)
    middle = 0.5 * (CAMERA + OBJECT_AT + [0.0, 0.0, 0.03])
    plate = np.column_stack([np.full(a.size, middle[0]), middle[1] + a.ravel(), middle[2] + b.ravel()])
    hidden = recheck_grasp(
        grasp, registered(), [cloud(np.vstack([plate, floor()]), CAMERA)], CONFIG.gripper, 0.0, BIN, RECHECK
    )
    assert hidden.points > RECHECK.least_points and not hidden.moved(RECHECK)
    # A view with no depth at all there (a clear bottle's holes, Min-Z) tells nothing either.
    empty = recheck_grasp(grasp, registered(), [cloud(np.zeros((0, 3)), CAMERA)], CONFIG.gripper, 0.0, BIN, RECHECK)
    assert empty == Recheck(hidden.points, 0, 0)


def test_a_later_registered_view_that_looks_through_an_earlier_one_makes_it_stale():
    # Hand-eye registration: view 0 saw the cup at OBJECT_AT, view 1 (later) after it slid 10 cm.
    moved_to = OBJECT_AT + [0.1, 0.0, 0.0]
    first = np.vstack([box_surface(OBJECT_AT, 0.06), floor()])
    second = np.vstack([box_surface(moved_to, 0.06), floor()])
    stitched = PointCloud(
        np.vstack([first, second]),
        "base",
        np.stack([CAMERA, LATER_CAMERA]),
        np.r_[np.zeros(len(first), dtype=np.int32), np.ones(len(second), dtype=np.int32)],
    )
    stale = recheck_grasp(grasp_on_object(), stitched, [], CONFIG.gripper, 0.0, BIN, RECHECK)
    assert stale.moved(RECHECK) and stale.later_views == 1
    # The grasp on where it went is fine: its points are the latest view's, nothing later saw through them.
    fresh = recheck_grasp(grasp_on_object(moved_to), stitched, [], CONFIG.gripper, 0.0, BIN, RECHECK)
    assert fresh.points > RECHECK.least_points and not fresh.moved(RECHECK)


def test_too_few_points_at_the_grasp_are_not_judged():
    grasp = grasp_on_object(OBJECT_AT + [0.0, 0.3, 0.0])  # over bare floor: no point above the support
    nothing = recheck_grasp(grasp, registered(), [cloud(floor(), CAMERA)], CONFIG.gripper, 0.0, BIN, RECHECK)
    assert nothing.points == 0 and nothing.free_share == 0.0 and not nothing.moved(RECHECK)
    strict = dataclasses.replace(RECHECK, least_points=10_000)
    gone = recheck_grasp(grasp_on_object(), registered(), [cloud(floor(), CAMERA)], CONFIG.gripper, 0.0, BIN, strict)
    assert gone.free_share > 0.75 and not gone.moved(strict)


@pytest.mark.parametrize("share", [0.0, 0.5, 1.0])
def test_the_share_threshold_is_inclusive(share):
    config = dataclasses.replace(RECHECK, max_free_share=share)
    assert Recheck(20, int(20 * share), 1).moved(config)
