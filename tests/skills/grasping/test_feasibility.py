import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.feasibility import feasible_grasps, grasp_flange_poses, reachable_mask
from autotrans.skills.grasping.rank import RankConstants
from autotrans.skills.manipulation import kinematics as kin
from autotrans.skills.manipulation.collision import CollisionScene

CONFIG = Config()
RANK = RankConstants.from_config(CONFIG)


def floor_and_can(rng: np.random.Generator, center=(1.1, 0.0), height=0.1, radius=0.03) -> np.ndarray:
    floor = np.column_stack(
        [rng.uniform(0.8, 1.6, 20000), rng.uniform(-0.5, 0.5, 20000), rng.normal(0.0, 0.001, 20000)]
    )
    angle = rng.uniform(0, 2 * np.pi, 2000)
    z = rng.uniform(0, height, 2000)
    can = np.column_stack([center[0] + radius * np.cos(angle), center[1] + radius * np.sin(angle), z])
    return np.concatenate([floor, can])


def grasp_at(position, approach=(0.0, 0.0, -1.0), closing=(0.0, 1.0, 0.0), width=0.06) -> Grasp:
    a = np.asarray(approach, dtype=float)
    a /= np.linalg.norm(a)
    c = np.asarray(closing, dtype=float)
    c -= a * (c @ a)
    c /= np.linalg.norm(c)
    return Grasp(
        position=np.asarray(position, dtype=float), rotation=np.column_stack([a, c, np.cross(a, c)]), width=width
    )


@pytest.fixture(scope="module")
def scene() -> CollisionScene:
    return CollisionScene.from_config(CONFIG, cloud=floor_and_can(np.random.default_rng(0)))


def test_a_top_grasp_on_a_can_is_feasible(scene):
    grasp = grasp_at((1.1, 0.0, 0.11))
    [record] = feasible_grasps([grasp], scene, 0.0, RANK)
    assert record.grasp is grasp
    mount = kin.base_to_arm(CONFIG.arm)
    flange, pregrasp = grasp_flange_poses([grasp], scene)
    np.testing.assert_allclose(mount @ kin.forward(record.q_grasp), flange[0], atol=1e-9)
    np.testing.assert_allclose(mount @ kin.forward(record.q_pregrasp), pregrasp[0], atol=1e-9)
    np.testing.assert_allclose(pregrasp[0][:3, 3] - flange[0][:3, 3], [0, 0, CONFIG.feasibility.pregrasp_distance])
    opening = grasp.width + CONFIG.feasibility.width_margin
    assert not scene.in_collision(record.q_grasp, opening)
    assert not scene.in_collision(record.q_pregrasp, opening)
    # Same branch: same shoulder root, wrist sign and elbow sign; and no full turn on the way in.
    assert np.sign(np.sin(record.q_grasp[4])) == np.sign(np.sin(record.q_pregrasp[4]))
    assert np.sign(record.q_grasp[2]) == np.sign(record.q_pregrasp[2])
    assert np.abs(record.q_grasp - record.q_pregrasp).max() < 1.0
    assert (record.w, record.v) == (pytest.approx(1.0), pytest.approx(0.25))
    assert record.h == pytest.approx(0.125 * 0.11)
    assert record.rank == pytest.approx(record.w * record.h * record.v)


def test_kept_branch_is_the_feasible_one_closest_to_the_reference(scene):
    grasp = grasp_at((1.1, 0.0, 0.11))
    flange, pregrasp = grasp_flange_poses([grasp], scene)
    to_arm = np.linalg.inv(kin.base_to_arm(CONFIG.arm))
    for reference in (np.array(CONFIG.arm.home), np.array([0.5, -1.0, 1.0, -1.5, -1.5, 3.0])):
        [record] = feasible_grasps([grasp], scene, 0.0, RANK, q_reference=reference)
        pre = kin.inverse(to_arm @ pregrasp[0], CONFIG.arm, q_ref=reference)
        free = [q for q in pre if not scene.in_collision(q, 0.07)]
        best = min(np.linalg.norm(q - reference) for q in free)
        assert np.linalg.norm(record.q_pregrasp - reference) <= best + 1e-9


def test_unreachable_and_colliding_grasps_are_pruned(scene):
    far = grasp_at((3.0, 0.0, 0.11))
    into_can = grasp_at((1.1, 0.0, 0.03))  # palm inside the can
    into_floor = grasp_at((1.3, 0.2, -0.02))
    good = grasp_at((1.1, 0.0, 0.11))
    records = feasible_grasps([far, into_can, into_floor, good], scene, 0.0, RANK)
    assert [r.grasp for r in records] == [good]


def test_obstacle_over_the_approach_prunes_the_grasp():
    rng = np.random.default_rng(1)
    cloud = floor_and_can(rng)
    grasp = grasp_at((1.1, 0.0, 0.11))
    scene = CollisionScene.from_config(CONFIG, cloud=cloud)
    assert len(feasible_grasps([grasp], scene, 0.0, RANK)) == 1
    # A shelf where the pre-grasp's palm would be.
    pregrasp_palm = np.array([1.1, 0.0, 0.11 + CONFIG.feasibility.pregrasp_distance + 0.05])
    scene.set_bin((pregrasp_palm, (0.3, 0.3, 0.02)))
    assert feasible_grasps([grasp], scene, 0.0, RANK) == []


def test_results_are_sorted_by_rank(scene):
    tilted = grasp_at((1.1, 0.0, 0.11), approach=(0.4, 0.0, -1.0))
    vertical = grasp_at((1.1, 0.0, 0.11))
    narrow = grasp_at((1.1, 0.0, 0.11), width=0.007)
    records = feasible_grasps([narrow, tilted, vertical], scene, 0.0, RANK)
    assert [r.grasp for r in records] == [vertical, tilted, narrow]
    assert all(a.rank >= b.rank for a, b in zip(records, records[1:], strict=False))


def test_wider_margin_can_make_a_grasp_collide(scene):
    grasp = grasp_at((1.1, 0.0, 0.11), width=0.04)
    wall = np.array([1.1, 0.035 + CONFIG.gripper.finger_width / 2, 0.08])
    narrow_scene = CollisionScene.from_config(
        CONFIG, cloud=floor_and_can(np.random.default_rng(0)), bin_box=(wall, (0.05, 0.004, 0.02))
    )
    assert len(feasible_grasps([grasp], narrow_scene, 0.0, RANK)) == 1  # opens to 5 cm
    wide = dataclasses.replace(CONFIG, feasibility=dataclasses.replace(CONFIG.feasibility, width_margin=0.03))
    wide_scene = CollisionScene.from_config(
        wide, cloud=floor_and_can(np.random.default_rng(0)), bin_box=(wall, (0.05, 0.004, 0.02))
    )
    assert feasible_grasps([grasp], wide_scene, 0.0, RANK) == []


def test_grasps_must_be_in_the_base_frame(scene):
    grasp = dataclasses.replace(grasp_at((1.1, 0.0, 0.11)), frame="camera")
    with pytest.raises(ValueError):
        feasible_grasps([grasp], scene, 0.0, RANK)
    assert feasible_grasps([], scene, 0.0, RANK) == []


def test_a_grasp_whose_approach_sweeps_a_basket_wall_is_passed_over():
    # A grasp 10 cm inside the basket's +x wall, approached 32 degrees from straight down toward -x: both
    # its poses are free, but its pre-grasp lies over the wall and the fingers cross the wall's top.
    from autotrans.behaviours.grasping import checked_config, pregrasp_distances
    from autotrans.skills.grasping.feasibility import approach_path, first_with_free_moves
    from autotrans.skills.manipulation.motion import MotionOutcome

    checked = checked_config(CONFIG, "basket")
    basket = CollisionScene.from_config(checked)
    deck = CONFIG.robot.base_size[2]
    centre_x, centre_y = CONFIG.robot.basket_xy
    tilt = np.radians(32.0)
    near_wall = grasp_at(
        (centre_x + CONFIG.robot.basket_size[0] / 2 - 0.1, centre_y, deck + 0.12),
        approach=(-np.sin(tilt), 0.0, -np.cos(tilt)),
        closing=(1.0, 0.0, 0.0),
    )
    middle = grasp_at((centre_x, centre_y, deck + 0.12))
    grasps = [near_wall, middle]
    records = feasible_grasps(
        grasps, basket, deck, RANK, pregrasp_distances=pregrasp_distances(CONFIG, grasps, "basket")
    )
    assert len(records) == 2  # both poses of both grasps are free
    by_grasp = {id(r.grasp): r for r in records}
    blocked = approach_path(by_grasp[id(near_wall)], basket, CONFIG.motion)
    assert blocked.outcome is not MotionOutcome.PLANNED
    assert "basket" in blocked.reason
    free = approach_path(by_grasp[id(middle)], basket, CONFIG.motion)
    assert free.outcome is MotionOutcome.PLANNED
    # The path ends at the grasp's configuration, on the pre-grasp's branch.
    np.testing.assert_allclose(free.path[0], by_grasp[id(middle)].q_pregrasp)
    np.testing.assert_allclose(free.path[-1], by_grasp[id(middle)].q_grasp, atol=1e-6)

    blocked_first = [by_grasp[id(near_wall)], by_grasp[id(middle)]]
    chosen, passed_over = first_with_free_moves(blocked_first, list, basket, CONFIG.motion)
    assert chosen is by_grasp[id(middle)]
    assert [record for record, _ in passed_over] == [by_grasp[id(near_wall)]]
    none, all_passed = first_with_free_moves([by_grasp[id(near_wall)]], list, basket, CONFIG.motion)
    assert none is None and len(all_passed) == 1

    # A selection that keeps only its preferred grasp (the first) is asked again once that one is passed over.
    asked: list[int] = []

    def preferred_only(candidates):
        asked.append(len(candidates))
        return list(candidates[:1])

    chosen, passed_over = first_with_free_moves(blocked_first, preferred_only, basket, CONFIG.motion)
    assert chosen is by_grasp[id(middle)] and len(passed_over) == 1
    assert asked == [2, 1]


def test_a_grasp_at_the_basket_s_far_side_that_cannot_be_lifted_is_passed_over():
    # The grasp of bags seed 3 from the basket (issue 9): 0.98 m behind the mount, tilted 35 degrees; the
    # approach is free, but 0.3 m straight up leaves the arm's reach some 20 cm up.
    from autotrans.behaviours.grasping import checked_config, pregrasp_distances
    from autotrans.skills.grasping.feasibility import approach_path, first_with_free_moves, lift_path
    from autotrans.skills.manipulation.motion import MotionOutcome

    basket = CollisionScene.from_config(checked_config(CONFIG, "basket"))
    deck = CONFIG.robot.base_size[2]
    far = grasp_at((-0.318, 0.018, 1.202), approach=(0.568, 0.074, -0.82), width=0.075)
    middle = grasp_at((*CONFIG.robot.basket_xy, deck + 0.12))
    grasps = [far, middle]
    records = feasible_grasps(
        grasps, basket, deck, RANK, pregrasp_distances=pregrasp_distances(CONFIG, grasps, "basket")
    )
    by_grasp = {id(r.grasp): r for r in records}
    assert approach_path(by_grasp[id(far)], basket, CONFIG.motion).outcome is MotionOutcome.PLANNED
    lift = lift_path(by_grasp[id(far)], basket, CONFIG.motion)
    assert lift.outcome is MotionOutcome.NO_IK
    chosen, passed_over = first_with_free_moves([by_grasp[id(far)], by_grasp[id(middle)]], list, basket, CONFIG.motion)
    assert chosen is by_grasp[id(middle)]
    assert [reason.split(":")[0] for _, reason in passed_over] == ["lift"]


def test_the_lift_is_checked_without_the_cloud_and_the_scene_keeps_it(scene):
    # A can on the floor: the object's own points are in the cloud; lifting it leaves them behind.
    from autotrans.skills.grasping.feasibility import lift_path
    from autotrans.skills.manipulation.motion import MotionOutcome

    [record] = feasible_grasps([grasp_at((1.1, 0.0, 0.11))], scene, 0.0, RANK)
    assert lift_path(record, scene, CONFIG.motion).outcome is MotionOutcome.PLANNED
    # Points around the wrist at the grasp: in collision with them, free once the cloud is left out.
    wrist = scene.link_poses(record.q_grasp, 0.06)["wrist_2"][:3, 3]
    blocked = CollisionScene.from_config(CONFIG, cloud=wrist + np.random.default_rng(1).normal(0.0, 0.01, (200, 3)))
    assert blocked.in_collision(record.q_grasp, 0.06)
    with blocked.cloud_left_out():
        assert not blocked.in_collision(record.q_grasp, 0.06)
    assert blocked.in_collision(record.q_grasp, 0.06)


def test_the_reach_mask_keeps_hands_within_the_arms_reach_at_grasp_and_pre_grasp():
    near, far = grasp_at((1.1, 0.0, 0.1)), grasp_at((2.4, 0.0, 0.1))
    # Within reach at the grasp, but not its pre-grasp backed off 3 m up.
    edge = grasp_at((1.3, 0.0, 0.1))
    grasps = [near, far, edge]
    positions = np.array([g.position for g in grasps])
    rotations = np.array([g.rotation for g in grasps])
    arm, palm = CONFIG.arm, CONFIG.gripper.palm_offset
    short = reachable_mask(positions, rotations, arm, palm, np.array([0.1, 0.1, 0.0]))
    assert short.tolist() == [True, False, True]
    assert reachable_mask(positions, rotations, arm, palm, np.array([0.1, 0.1, 3.0])).tolist() == [True, False, False]
    assert reachable_mask(np.zeros((0, 3)), np.zeros((0, 3, 3)), arm, palm, 0.1).shape == (0,)
    # It agrees with the IK the feasibility check solves (no collision asked).
    to_arm = np.linalg.inv(kin.base_to_arm(arm))
    flanges, _ = grasp_flange_poses(grasps, CollisionScene.from_config(CONFIG))
    _, ok = kin.inverse_many(to_arm @ flanges, arm)
    assert ok.any(axis=1).tolist() == [True, False, True]
