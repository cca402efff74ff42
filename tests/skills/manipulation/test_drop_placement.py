"""Placing the held object: its cluster at the grasp, release poses that fit it in the container, lowering."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.skills.manipulation.drop_point import (
    Container,
    DropPoint,
    HeldObject,
    basket_container,
    basket_drop_point,
    held_object,
    opened_fingers,
    place_held_object,
    tool_down_flange,
    upright_release,
)
from autotrans.skills.perception.synthetic import Box, render

CONFIG = Config()
PLACEMENT = CONFIG.drop_placement
BASKET = basket_container(CONFIG.robot)


def top_down_grasp(x: float, y: float, top: float) -> Grasp:
    """A grasp from straight above whose closing region's middle lies 1 cm under ``top``."""
    rotation = np.column_stack([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    position = np.array([x, y, top + 0.5 * CONFIG.gripper.hand_depth - 0.01])
    return Grasp(position, rotation, 0.04)


def box_points(size: tuple[float, float, float], spacing: float = 0.01) -> np.ndarray:
    """Points filling a box of ``size`` centred on the origin."""
    axes = [np.arange(-s / 2.0, s / 2.0 + 1e-9, spacing) for s in size]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)


def held_box(size: tuple[float, float, float], hang: float = 0.0) -> HeldObject:
    """A box held at its top middle by a tool-down hand: its points in the flange frame at the grasp."""
    points = box_points(size, 0.02) + np.array([0.0, 0.0, -size[2] / 2.0 - hang])  # its top at the hand base
    flange = tool_down_flange(np.zeros(3), 0.0, CONFIG.gripper.palm_offset)
    local = (points - flange[:3, 3]) @ flange[:3, :3]
    return HeldObject(local, len(local), 0.0)


def outline_at(held: HeldObject, flange: np.ndarray) -> np.ndarray:
    """The held object's points in the base frame with the flange at ``flange``."""
    return held.points @ flange[:3, :3].T + flange[:3, 3]


def inside_footprint(points: np.ndarray, margin: float) -> bool:
    return bool(np.all(np.abs(points[:, :2] - BASKET.centre) <= BASKET.half - margin + 1e-9))


def test_the_held_object_is_the_cluster_at_the_grasp_in_the_flange_frame():
    can = Box((1.30, -0.05, 0.0), (1.40, 0.05, 0.12))
    tool = Box((1.40, 0.30, 0.0), (2.10, 0.34, 0.04))  # a handle 0.7 m long, away from the can
    views = [
        render(position, CONFIG.robot.camera_target, [can, tool], 320, 180, fov_deg=65.0)
        for position in (CONFIG.robot.left_camera_position, CONFIG.robot.right_camera_position)
    ]
    cloud = views[0]
    cloud = type(cloud)(np.vstack([v.points for v in views]), "base")
    rng = np.random.default_rng(0)
    grasp = top_down_grasp(1.35, 0.0, 0.12)
    held = held_object(cloud, grasp, CONFIG.gripper, PLACEMENT, CONFIG.segmentation, rng, 0.0)
    assert held is not None
    length, width, height = held.extent
    assert 0.08 < length < 0.16 and 0.05 < width < 0.12 and height < 0.14  # the can, not the handle
    # Back in the base frame through the grasp's flange, the points lie on the can.
    flange = np.eye(4)
    flange[:3, :3] = np.column_stack([np.cross(grasp.closing, grasp.approach), grasp.closing, grasp.approach])
    flange[:3, 3] = grasp.position - CONFIG.gripper.palm_offset * grasp.approach
    seen = outline_at(held, flange)
    assert np.all(np.abs(seen[:, :2] - [1.35, 0.0]) < 0.07)
    # Held at one end, the handle's grasp lies off its middle along its length.
    handle = held_object(
        cloud, top_down_grasp(1.45, 0.32, 0.04), CONFIG.gripper, PLACEMENT, CONFIG.segmentation, rng, 0.0
    )
    assert handle is not None and handle.length > 0.5 and abs(handle.grasp_offset) > 0.2
    # Nothing seen near a grasp in the air.
    far = top_down_grasp(1.8, -0.5, 0.5)
    assert held_object(cloud, far, CONFIG.gripper, PLACEMENT, CONFIG.segmentation, rng, 0.0) is None


def lowest_at(held: HeldObject, flange: np.ndarray) -> float:
    """The lowest point of the held object or of the fingertips with the flange at ``flange``."""
    hand_base = flange[2, 3] - CONFIG.gripper.palm_offset
    return min(float(outline_at(held, flange)[:, 2].min()), hand_base - CONFIG.gripper.hand_depth)


def test_a_small_object_goes_to_its_spot_and_is_lowered_near_the_basket_floor():
    held = held_box((0.07, 0.07, 0.12))
    spot = basket_drop_point(0, CONFIG.drop_point, CONFIG.robot)
    placed = place_held_object(spot, held, BASKET, BASKET.floor + PLACEMENT.release_height, CONFIG.gripper, PLACEMENT)
    # It fits at every heading: each at the spot, then each as near the basket's middle as it fits, farther.
    assert placed.flanges is not None and len(placed.flanges) == 2 * PLACEMENT.yaw_samples
    assert placed.ranks is not None and np.all(np.diff(placed.ranks) >= 0.0)
    np.testing.assert_allclose(placed.position[:2], spot.position[:2], atol=0.01)  # a corner spot: it fits there
    at_middle = placed.flanges[PLACEMENT.yaw_samples :, :2, 3]
    assert np.all(np.linalg.norm(at_middle - BASKET.centre, axis=1) < 0.05)
    assert placed.ranks[PLACEMENT.yaw_samples] > 0.2 > placed.ranks[PLACEMENT.yaw_samples - 1]
    # The least carrying height clears the rim with the object hanging straight.
    assert 0.0 < placed.clear <= placed.lower
    assert lowest_at(held, placed.flanges[0]) + placed.clear == pytest.approx(BASKET.rim + PLACEMENT.carry_clearance)
    for flange in placed.flanges:
        points = outline_at(held, flange)
        assert inside_footprint(points, PLACEMENT.fit_margin)
        # The fingers, opened to let go, stay clear of the walls too.
        fingers = opened_fingers(CONFIG.gripper) @ flange[:3, :3].T + flange[:3, 3]
        assert inside_footprint(fingers, PLACEMENT.fit_margin)
        assert flange[:3, 2] == pytest.approx([0.0, 0.0, -1.0])
    lowest = min(outline_at(held, placed.flanges[0])[:, 2].min(), placed.position[2] - CONFIG.gripper.hand_depth)
    assert lowest == pytest.approx(BASKET.floor + PLACEMENT.release_height, abs=1e-9)
    # Carried with its lowest point over the rim (at least as high as the plain spot), then lowered.
    assert placed.position[2] + placed.lower >= spot.position[2] - 1e-9
    assert lowest + placed.lower >= BASKET.rim + PLACEMENT.carry_clearance - 1e-9
    assert "fits at 36 of 36 headings" in placed.reason


def test_a_big_object_is_moved_in_from_the_corner_spot_as_far_as_it_must_to_fit():
    held = held_box((0.42, 0.30, 0.30))  # a bag that nearly fills the basket
    spot = basket_drop_point(0, CONFIG.drop_point, CONFIG.robot)
    placed = place_held_object(spot, held, BASKET, BASKET.floor + PLACEMENT.release_height, CONFIG.gripper, PLACEMENT)
    assert placed.flanges is not None
    for flange in placed.flanges:
        assert inside_footprint(outline_at(held, flange), PLACEMENT.fit_margin)
    assert np.linalg.norm(placed.position[:2] - BASKET.centre) < np.linalg.norm(spot.position[:2] - BASKET.centre)
    # The plain corner spot would put it over the rim.
    corner = tool_down_flange(spot.position, 0.0, CONFIG.gripper.palm_offset)
    assert not inside_footprint(outline_at(held, corner), 0.0)


def test_a_tool_longer_than_the_basket_lies_along_its_diagonal_over_the_middle_across_the_rim():
    held = held_box((1.3, 0.04, 0.04))
    spot = basket_drop_point(2, CONFIG.drop_point, CONFIG.robot)
    placed = place_held_object(spot, held, BASKET, BASKET.floor + PLACEMENT.release_height, CONFIG.gripper, PLACEMENT)
    assert placed.flanges is not None
    np.testing.assert_allclose(placed.position[:2], BASKET.centre, atol=1e-9)
    points = outline_at(held, placed.flanges[0])
    along = points[np.argmax(points[:, 0])] - points[np.argmin(points[:, 0])]
    diagonal = math.atan2(BASKET.half[1], BASKET.half[0])
    heading = math.atan2(abs(along[1]), abs(along[0]))
    assert heading == pytest.approx(diagonal, abs=math.radians(10))
    # Its lowest point, or the fingertips when they reach lower, just over the rim.
    lowest = min(points[:, 2].min(), placed.position[2] - CONFIG.gripper.hand_depth)
    assert lowest == pytest.approx(BASKET.rim + PLACEMENT.rest_gap, abs=1e-6)
    assert "fits at no heading" in placed.reason and placed.across


BIN = Container(np.array([1.33, 0.0]), np.array([0.28, 0.28]), 0.0, 0.9)


def test_a_long_tool_hangs_upright_over_the_middle_of_the_bin_its_longer_part_down():
    # A 1.0 m handle between the fingers (across the closing axis), held 0.2 m off its middle.
    held = held_box((0.04, 1.0, 0.03))
    held = HeldObject(held.points + [0.2, 0.0, 0.0], len(held.points), 0.2)
    spot = replace_position(BIN)
    placed = upright_release(spot, held, BIN, CONFIG.gripper, PLACEMENT, CONFIG.drop_release)
    assert placed.upright and not placed.across and placed.flanges is not None and placed.ranks is not None
    assert len(placed.flanges) == 2 * PLACEMENT.yaw_samples
    fingers = opened_fingers(CONFIG.gripper)
    for flange, rank in zip(placed.flanges, placed.ranks, strict=True):
        points = outline_at(held, flange)
        # Straight down, over the opening's middle, well inside its walls.
        assert np.ptp(points[:, 0]) < 0.06 and np.ptp(points[:, 1]) < 0.06
        np.testing.assert_allclose((points[:, :2].min(axis=0) + points[:, :2].max(axis=0)) / 2.0, BIN.centre, atol=1e-6)
        # The opened fingers over the rim; the object reaching down into the bin.
        spread = fingers @ flange[:3, :3].T + flange[:3, 3]
        assert spread[:, 2].min() == pytest.approx(BIN.rim + PLACEMENT.carry_clearance, abs=1e-6)
        hanging = flange[2, 3] - points[:, 2].min()
        # The 0.7 m part below the grasp first, then the 0.3 m one.
        assert hanging == pytest.approx(0.7 if rank == 0 else 0.3, abs=0.05)
        assert points[:, 2].min() < BIN.rim
    # Carried with the hand at the least carrying height or higher, its seen lowest point over the rim.
    carry = placed.position[2] + placed.lower
    assert carry >= CONFIG.drop_release.carry_height - 1e-9
    lowest = outline_at(held, placed.flanges[0])[:, 2].min() + placed.lower
    assert lowest >= BIN.rim + PLACEMENT.carry_clearance - 1e-6
    assert "upright" in placed.reason


def replace_position(container: Container) -> DropPoint:
    """The paper's bin point over ``container``'s middle, 0.30 m over its rim."""
    return DropPoint(np.array([*container.centre, container.rim + 0.3]), False, "over the bin", container=container)


def test_without_a_release_height_the_hand_keeps_the_rules_height():
    held = held_box((0.08, 0.08, 0.1))
    spot = basket_drop_point(0, CONFIG.drop_point, CONFIG.robot)
    placed = place_held_object(spot, held, BASKET, None, CONFIG.gripper, PLACEMENT)
    assert placed.position[2] == pytest.approx(spot.position[2])


def test_seen_again_after_the_lift_the_held_object_is_what_left_its_place():
    # Two tools touching in the pile: one cluster before the grasp.
    held_tool = Box((1.30, -0.02, 0.0), (2.00, 0.02, 0.04))
    other_tool = Box((1.30, 0.02, 0.0), (1.90, 0.06, 0.04))

    def seen(shapes):
        views = [
            render(position, CONFIG.robot.camera_target, shapes, 320, 180, fov_deg=65.0)
            for position in (CONFIG.robot.left_camera_position, CONFIG.robot.right_camera_position)
        ]
        return type(views[0])(np.vstack([v.points for v in views]), "base", viewpoints=views[0].viewpoints)

    before = seen([held_tool, other_tool])
    grasp = top_down_grasp(1.65, 0.0, 0.04)

    def rng() -> np.random.Generator:
        return np.random.default_rng(0)  # the same plane fit each time

    merged = held_object(before, grasp, CONFIG.gripper, PLACEMENT, CONFIG.segmentation, rng(), 0.0)
    assert merged is not None and merged.extent[1] > 0.06  # both tools
    # After the lift the held tool hangs 0.3 m higher; the other lies where it was.
    lifted = Box((1.30, -0.02, 0.30), (2.00, 0.02, 0.34))
    after = seen([lifted, other_tool])
    held = held_object(
        before, grasp, CONFIG.gripper, PLACEMENT, CONFIG.segmentation, rng(), 0.0, after, CONFIG.drop_carry
    )
    assert held is not None and held.extent[1] < 0.06 and held.length > 0.5  # the held tool alone
    # Seen from elsewhere (another robot pose, another camera), the clouds are not compared.
    elsewhere = type(after)(after.points, "base", viewpoints=after.viewpoints + 1.0)
    kept = held_object(
        before, grasp, CONFIG.gripper, PLACEMENT, CONFIG.segmentation, rng(), 0.0, elsewhere, CONFIG.drop_carry
    )
    assert kept is not None and kept.seen == merged.seen
