import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.rank import (
    RankConstants,
    grasp_rank,
    height_term,
    rank_grasps,
    rank_terms,
    verticality_term,
    width_term,
)

RANK = RankConstants.from_config(Config())


def make_grasp(width: float, z: float, approach: tuple[float, float, float]) -> Grasp:
    a = np.asarray(approach, dtype=float)
    a /= np.linalg.norm(a)
    helper = np.array([0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    closing = np.cross(a, helper)
    closing /= np.linalg.norm(closing)
    return Grasp(
        position=np.array([1.2, 0.0, z]), rotation=np.column_stack([a, closing, np.cross(a, closing)]), width=width
    )


@pytest.mark.parametrize(
    ("width", "expected"),
    [
        (0.005, 0.0),  # at alpha
        (0.085, 0.0),  # at beta
        (0.0075, 0.5),  # half of gamma from alpha
        (0.0825, 0.5),  # half of gamma from beta
        (0.010, 1.0),  # gamma from alpha
        (0.045, 1.0),  # mid width
        (0.080, 1.0),  # gamma from beta
    ],
)
def test_width_term(width, expected):
    assert width_term(width, RANK) == pytest.approx(expected, abs=1e-12)


def test_width_term_is_the_papers_formula_elementwise():
    theta = np.linspace(0.0, 0.1, 101)
    expected = 1 - np.maximum(0, 0.005 - np.minimum(abs(theta - 0.005), abs(theta - 0.085))) / 0.005
    np.testing.assert_allclose(width_term(theta, RANK), expected)


def test_vertical_beats_horizontal():
    assert verticality_term(-1.0, RANK) == pytest.approx(0.25)
    assert verticality_term(1.0, RANK) == pytest.approx(0.25)
    assert verticality_term(0.0, RANK) == 0.0
    vertical = grasp_rank(make_grasp(0.04, 0.1, (0, 0, -1)), 0.0, RANK)
    tilted = grasp_rank(make_grasp(0.04, 0.1, (1, 0, -1)), 0.0, RANK)
    horizontal = grasp_rank(make_grasp(0.04, 0.1, (1, 0, 0)), 0.0, RANK)
    assert vertical.v == pytest.approx(0.25) and tilted.v == pytest.approx(0.25 / np.sqrt(2))
    assert horizontal.rank == 0.0 < tilted.rank < vertical.rank


def test_height_above_floor_and_basket():
    assert height_term(0.10, 0.0, RANK) == pytest.approx(0.0125)
    basket_bottom = 0.83
    assert height_term(0.93, basket_bottom, RANK) == pytest.approx(0.0125)
    assert height_term(0.88, basket_bottom, RANK) == pytest.approx(0.00625)
    assert height_term(0.80, basket_bottom, RANK) == pytest.approx(0.00375)  # |g_z - h_min|


def test_rank_is_the_product_and_sorting_is_descending():
    w, h, v, r = rank_terms(np.array([0.04, 0.0075]), np.array([0.2, 0.1]), np.array([-1.0, -0.5]), 0.0, RANK)
    np.testing.assert_allclose(r, w * h * v)
    np.testing.assert_allclose(r, [1.0 * 0.025 * 0.25, 0.5 * 0.0125 * 0.125])
    grasps = [
        make_grasp(0.04, 0.05, (0, 0, -1)),
        make_grasp(0.04, 0.2, (0, 0, -1)),
        make_grasp(0.005, 0.3, (0, 0, -1)),
        make_grasp(0.04, 0.1, (0, 0, -1)),
    ]
    ranked = rank_grasps(grasps, 0.0, RANK)
    assert [pair[0] for pair in ranked] == [grasps[1], grasps[3], grasps[0], grasps[2]]
    assert ranked[0][1].rank == pytest.approx(1.0 * 0.025 * 0.25)


def test_config_changes_the_constants():
    wide = dataclasses.replace(RANK, beta=0.1)
    assert width_term(0.085, wide) == pytest.approx(1.0)
    assert width_term(0.1, wide) == 0.0


def test_alpha_beta_gamma_are_the_detector_s_and_the_gripper_s():
    config = Config()
    assert (RANK.alpha, RANK.beta, RANK.gamma) == (
        config.grasping.min_width,
        config.gripper.max_width,
        config.grasping.aperture_margin,
    )
    # The paper's values: alpha 5 mm, beta the 2F-85's 85 mm stroke, gamma 5 mm.
    assert (RANK.alpha, RANK.beta, RANK.gamma) == (0.005, 0.085, 0.005)
