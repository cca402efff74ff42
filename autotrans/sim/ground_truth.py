"""The simulated world's ground truth as the :class:`~autotrans.interfaces.GroundTruth` port.

It reads the scene's objects and the robot's finger links straight from PyBullet, so it serves
classification and metrics (was an attempt a slip or a miss?), never the robot's decisions.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from autotrans.errors import InputError
from autotrans.sim.session import SimSession

#: The gripper's finger links by the names the port uses.
FINGER_LINKS = {"left": "left_finger", "right": "right_finger"}


class SimGroundTruth:
    """Ground truth of one simulated session: objects, their places, and what each finger touches.

    Args:
        session: the built session (scene, robot).
    """

    def __init__(self, session: SimSession) -> None:
        self._session = session
        self._fingers = {side: session.robot.link_index(link) for side, link in FINGER_LINKS.items()}
        self._names = {body: name for name, body in session.scene.objects.items()}

    def object_names(self) -> tuple[str, ...]:
        """The names of every object of the scene."""
        return tuple(sorted(self._session.scene.objects))

    def object_poses(self) -> dict[str, np.ndarray]:
        """Each object's world pose now, by name."""
        return self._session.scene.object_poses()

    def touching_finger(self, finger: str) -> tuple[str, ...]:
        """The objects in contact with the ``left`` or ``right`` finger after the last physics step.

        Raises:
            InputError: for another finger name.
        """
        link = self._fingers.get(finger)
        if link is None:
            raise InputError(f"finger {finger!r}: the gripper has the fingers {', '.join(sorted(self._fingers))}")
        robot = self._session.robot
        contacts = p.getContactPoints(bodyA=robot.body_id, linkIndexA=link, physicsClientId=self._session.world.client)
        return tuple(sorted({self._names[c[2]] for c in contacts if c[2] in self._names}))

    def in_basket(self) -> tuple[str, ...]:
        """The objects lying inside the robot's basket (heaped on its rim included)."""
        return tuple(sorted(self._session.in_basket()))

    def in_bin(self) -> tuple[str, ...]:
        """The objects lying inside the collection bin."""
        return tuple(sorted(self._session.scene.in_bin()))

    def on_floor(self) -> tuple[str, ...]:
        """The objects resting on the ground outside the bin."""
        return tuple(sorted(self._session.scene.on_floor()))
