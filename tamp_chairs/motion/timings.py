"""Where the planning time goes: seconds per phase, shared by the parts of the motion layer."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Timings"]


class Timings:
    """Wall time per phase [s] (``posture``, ``planning``, ``validation``, ``wholebody``,
    ``sequencing``), in the order the phases first took time."""

    def __init__(self) -> None:
        self._seconds: dict[str, float] = {}

    def add(self, phase: str, seconds: float) -> None:
        """Count ``seconds`` [s] to ``phase``."""
        self._seconds[phase] = self._seconds.get(phase, 0.0) + seconds

    @contextmanager
    def timed(self, phase: str) -> Iterator[None]:
        """Count the wall time of the block to ``phase`` (also when it raises)."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.add(phase, time.perf_counter() - t0)

    def as_dict(self) -> dict[str, float]:
        """Phase -> seconds [s]."""
        return dict(self._seconds)
