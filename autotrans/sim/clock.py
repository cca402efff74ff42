"""The simulated clock the world owns."""

from __future__ import annotations


class SimClock:
    """Simulated seconds since the world was made; implements ``autotrans.interfaces.Clock``.

    Time is kept as a count of physics steps so it does not accumulate rounding error.
    """

    def __init__(self, physics_hz: float) -> None:
        self._physics_hz = physics_hz
        self._steps = 0

    def now(self) -> float:
        """Current simulated time in seconds."""
        return self._steps / self._physics_hz

    @property
    def steps(self) -> int:
        """Physics steps taken so far."""
        return self._steps

    def _advance(self) -> None:
        self._steps += 1
