"""Grasping leaves: find grasps in a cloud, and pick the best one the arm reaches.

Both are computations: they finish inside the tick they start in, and say in their feedback how
long the computation took on the wall clock (the simulated clock does not move during a tick).
"""

from __future__ import annotations

import time
import typing
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from py_trees.common import Status

from autotrans.behaviours.base import Action
from autotrans.behaviours.ports import input_port, output_port
from autotrans.config import Config
from autotrans.interfaces import Grasp, PointCloud, Robot
from autotrans.skills.grasping.detector import detect_grasps
from autotrans.skills.grasping.feasibility import FeasibleGrasp, feasible_grasps
from autotrans.skills.grasping.rank import RankConstants
from autotrans.skills.manipulation.collision import CollisionScene

SUPPORTS = ("floor", "basket")


def support_height(config: Config, support: str) -> float:
    """h_min of the paper's rank: the floor, or the bottom of the basket on the deck."""
    if support == "basket":
        return config.robot.base_size[2]
    return config.feasibility.floor_height


class DetectGrasps(Action):
    """Find grasps in an unsegmented cloud: GPD-style candidates, a geometric score, the best K; FAILURE when none.

    FAILURE is what ends the collect loops of the task trees: nothing graspable is left.
    """

    NODE_ID = "DetectGrasps"
    PORTS = (
        input_port("cloud", PointCloud, required=True, description="the registered cloud, robot base frame"),
        output_port("grasps", list, required=True, description="the best grasps, best first"),
    )
    REQUIRES = ("config", "random")

    def update(self) -> Status:
        config = typing.cast(Config, self.resources["config"])
        cloud: PointCloud = self.get_input("cloud")
        rng = self.resources["random"]("grasp_detection")
        result = detect_grasps(cloud, config.grasping, config.gripper, rng)
        seconds = result.timings.get("total", 0.0)
        if not result.grasps:
            self.feedback_message = f"no grasp in {len(cloud)} points ({seconds:.2f} s)"
            return Status.FAILURE
        self.set_output("grasps", result.grasps)
        self.feedback_message = (
            f"{len(result.grasps)} grasps from {result.candidates_total} candidates in "
            f"{len(cloud)} points ({seconds:.2f} s)"
        )
        return Status.SUCCESS


class SelectGrasp(Action):
    """Keep the grasps the arm reaches without collision and choose the best by the paper's rank R = w*h*v.

    FAILURE when no grasp is reachable without collision (the paper's "no collision-free
    trajectory"); the feedback says how many grasps were tried.
    """

    NODE_ID = "SelectGrasp"
    PORTS = (
        input_port("grasps", list, required=True, description="candidate grasps, robot base frame"),
        input_port("support", str, default="floor", description="what the objects lie on: floor or basket"),
        input_port("cloud", PointCloud, description="the registered cloud to avoid (robot base frame)"),
        output_port(
            "grasp",
            FeasibleGrasp,
            required=True,
            description="the chosen grasp with its pre-grasp and grasp arm configurations",
        ),
    )
    REQUIRES = ("config",)

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        support = literals.get("support")
        if support is not None and support not in SUPPORTS:
            return [f"support={support!r} must be one of {', '.join(SUPPORTS)}"]
        return []

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self._robot: Robot | None = kwargs.get("robot")
        self._scene: CollisionScene | None = None

    def update(self) -> Status:
        config = typing.cast(Config, self.resources["config"])
        grasps: Sequence[Grasp] = self.get_input("grasps")
        support = self.get_input("support")
        if support not in SUPPORTS:
            self.feedback_message = f"support {support!r} is not one of {', '.join(SUPPORTS)}"
            return Status.FAILURE
        cloud: PointCloud | None = self.get_input("cloud")
        started = time.perf_counter()
        if self._scene is None:
            self._scene = CollisionScene.from_config(config)
        self._scene.set_cloud(None if cloud is None else cloud.points)
        reference = None
        if self._robot is not None:
            reference = np.asarray(self._robot.arm.joint_state().positions, dtype=float)
        chosen = feasible_grasps(
            grasps, self._scene, support_height(config, support), RankConstants.from_config(config), reference
        )
        elapsed = time.perf_counter() - started
        if not chosen:
            self.feedback_message = f"none of {len(grasps)} grasps is reachable without collision ({elapsed:.3f} s)"
            return Status.FAILURE
        best = chosen[0]
        self.set_output("grasp", best)
        self.feedback_message = (
            f"{len(chosen)} of {len(grasps)} grasps reachable; best R = {best.rank:.4f} "
            f"(w {best.w:.2f}, h {best.h:.3f}, v {best.v:.3f}) in {elapsed:.3f} s"
        )
        return Status.SUCCESS
