"""Named, independent random streams fixed by one seed: what makes a trial a pure function of its seed.

Each part that draws random numbers (odometry noise, the grasp detector's seeds, wind) asks for
its own stream by name, so adding draws in one part never shifts the numbers of another.
"""

from __future__ import annotations

import zlib

import numpy as np


class RandomStreams:
    """Random generators by name, all derived from one seed."""

    def __init__(self, seed: int) -> None:
        self.seed = int(seed)
        self._streams: dict[str, np.random.Generator] = {}

    def __call__(self, name: str) -> np.random.Generator:
        """The stream called ``name``; asking again returns the same generator, which continues its stream."""
        stream = self._streams.get(name)
        if stream is None:
            entropy = [self.seed & 0xFFFFFFFF, self.seed >> 32 & 0xFFFFFFFF, zlib.crc32(name.encode("utf-8"))]
            stream = self._streams[name] = np.random.default_rng(np.random.SeedSequence(entropy))
        return stream
