"""The typed resources of a run, handed to every node at ``setup()``.

A node class declares the fields it needs in ``REQUIRES`` (the run is refused before it starts when
one is missing) and the fields it reads when present in ``USES``; both name fields of
:class:`RunResources`. The registry refuses a class that names anything else.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from autotrans.config import Config
from autotrans.interfaces import Clock, Robot
from autotrans.randomness import RandomStreams


def _default_streams() -> RandomStreams:
    return RandomStreams(0)


@dataclass(frozen=True)
class RunResources:
    """What a run provides to its nodes.

    Attributes:
        clock: the run's simulated clock (the world's, or a plain one for trees that need no world).
        config: the run's configuration.
        random: named random streams fixed by the run's seed.
        robot: the robot's device ports; None in a run without a world.
    """

    clock: Clock | None = None
    config: Config = field(default_factory=Config)
    random: RandomStreams = field(default_factory=_default_streams)
    robot: Robot | None = None

    @classmethod
    def names(cls) -> frozenset[str]:
        """Every resource name a node may declare."""
        return frozenset(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> RunResources:
        """Resources from a name -> value mapping (unnamed fields keep their defaults; None means default).

        Raises:
            KeyError: for a name that is no resource.
        """
        unknown = set(values) - cls.names()
        if unknown:
            raise KeyError(f"no run resource(s) {sorted(unknown)}; known: {', '.join(sorted(cls.names()))}")
        return cls(**{name: value for name, value in values.items() if value is not None})

    def provided(self) -> frozenset[str]:
        """The names of the resources this run has (not None)."""
        return frozenset(name for name in self.names() if getattr(self, name) is not None)

    def need_clock(self) -> Clock:
        """The clock, for nodes that declared it in REQUIRES (setup() checked it is there)."""
        if self.clock is None:
            raise RuntimeError("this run has no clock; declare 'clock' in the node's REQUIRES")
        return self.clock

    def need_robot(self) -> Robot:
        """The robot, for nodes that declared it in REQUIRES (setup() checked it is there)."""
        if self.robot is None:
            raise RuntimeError("this run has no robot; declare 'robot' in the node's REQUIRES")
        return self.robot
