"""The chosen-grasp memory: the odometry frame and the recency window."""

from __future__ import annotations

import math

import numpy as np

from autotrans.interfaces import Pose2D
from autotrans.skills.grasping.memory import ChosenGrasps, base_to_odom


def test_a_base_frame_point_in_the_odometry_frame():
    turned = Pose2D(2.0, 1.0, math.pi / 2)
    np.testing.assert_allclose(base_to_odom((1.0, 0.0, 0.3), turned), (2.0, 2.0, 0.3), atol=1e-12)
    np.testing.assert_allclose(base_to_odom((0.0, 1.0, 0.0), turned), (1.0, 1.0, 0.0), atol=1e-12)


def test_only_the_latest_chosen_grasps_count_and_only_within_the_radius():
    memory = ChosenGrasps(keep=3)
    for x in (0.0, 1.0, 2.0, 3.0):
        memory.remember(np.array([x, 0.0, 0.0]))
    assert len(memory) == 3  # the first is forgotten
    assert memory.near(np.array([3.03, 0.0, 0.0]), 0.04, last=1)
    assert not memory.near(np.array([3.05, 0.0, 0.0]), 0.04, last=1)
    assert not memory.near(np.array([2.0, 0.0, 0.0]), 0.04, last=1)  # outside the window
    assert memory.near(np.array([2.0, 0.0, 0.0]), 0.04, last=2)
    assert not memory.near(np.array([3.0, 0.0, 0.0]), 0.04, last=0)  # off
