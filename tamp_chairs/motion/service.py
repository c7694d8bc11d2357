"""The base of the motion layer's services: what they all work on."""

from __future__ import annotations

from tamp_chairs.motion.bodies import BodyFactory
from tamp_chairs.motion.options import MotionOptions
from tamp_chairs.motion.room import RoomState
from tamp_chairs.motion.timings import Timings

__all__ = ["MotionService"]


class MotionService:
    """A service of the motion layer over the room as it is now.

    Args:
        room: the room (its obstacles now).
        bodies: the bodies that move.
        options: the motion options (each service says which it reads).
        timings: where the time goes.
    """

    def __init__(
        self, room: RoomState, bodies: BodyFactory, options: MotionOptions, timings: Timings
    ) -> None:
        self._room = room
        self._bodies = bodies
        self._options = options
        self._timings = timings
