"""A planning world: named obstacle bodies with their poses, kept in sync for the coal queries
and for the 2D obstacle elements of the local planner."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.geometry.collision import CollisionWorld
from tamp_chairs.geometry.elements import ObstacleElements
from tamp_chairs.geometry.pose import Pose2
from tamp_chairs.geometry.shapes import Body, Box2

__all__ = ["World"]


class World:
    """Obstacles (name -> body at pose) inside the rectangle ``bounds`` = (x_min, y_min, x_max,
    y_max) [m].

    Args:
        bounds: the free floor area [m].
        element_spacing: distance between obstacle elements on each contour [m].
    """

    def __init__(self, bounds: tuple[float, float, float, float], element_spacing: float = 0.05):
        if not element_spacing > 0:
            raise ValueError(f"element_spacing must be positive, got {element_spacing}")
        self.bounds = bounds
        self.element_spacing = element_spacing
        self.collision = CollisionWorld()
        self._outlines: dict[str, Box2] = {}
        self._elements: ObstacleElements | None = None
        self._samples: dict[Box2, NDArray[np.float64]] = {}  # contour samples per outline
        self._journal: list[str] = []  # the obstacle each change touched, oldest first

    @property
    def revision(self) -> int:
        """How many times an obstacle was added, moved or removed (a map built at one revision
        is brought up to date from :meth:`changed_since`)."""
        return len(self._journal)

    def changed_since(self, revision: int) -> set[str]:
        """The names of the obstacles added, moved or removed after ``revision``."""
        return set(self._journal[revision:])

    def add(self, name: str, body: Body, pose: Pose2) -> None:
        """Add (or move) obstacle ``name``."""
        self.collision.add(name, body, pose)
        self._outlines[name] = body.placed_outline(pose)
        self._elements = None
        self._journal.append(name)

    def remove(self, name: str) -> None:
        """Remove obstacle ``name`` (for example a chair the robot picks up)."""
        self.collision.remove(name)
        if self._outlines.pop(name, None) is not None:
            self._journal.append(name)
        self._elements = None

    def names(self) -> tuple[str, ...]:
        """Names of the obstacles present."""
        return tuple(self._outlines)

    def outline(self, name: str) -> Box2:
        """The plan-view outline of obstacle ``name`` at its pose."""
        return self._outlines[name]

    def elements(self) -> ObstacleElements:
        """Obstacle elements of every obstacle (cached until the world changes)."""
        if self._elements is None:
            now = set(self._outlines.values())
            for gone in [box for box in self._samples if box not in now]:
                del self._samples[gone]
            self._elements = ObstacleElements.from_outlines(
                list(self._outlines.items()), self.element_spacing, self._samples
            )
        return self._elements

    def bounds_contain(self, body: Body, pose: Pose2) -> bool:
        """Whether the outline of ``body`` at ``pose`` lies within ``bounds``."""
        return self.bounds_test(body)(pose.x, pose.y, pose.yaw)

    def bounds_test(self, body: Body) -> Callable[[float, float, float], bool]:
        """:meth:`bounds_contain` of ``body`` for a pose ``(x, y, yaw)`` [m, m, rad] (the same
        answers for a yaw wrapped as :class:`Pose2` wraps it, without a pose: for a sampler's
        many checks)."""
        # the outline's centre and half-extents along x and y, without building a Box2
        o = body.outline
        px, py, pyaw, length, width = o.pose.x, o.pose.y, o.pose.yaw, o.length, o.width
        x0, y0, x1, y1 = self.bounds
        cos, sin = math.cos, math.sin

        def inside(x: float, y: float, yaw: float) -> bool:
            c, s = cos(yaw), sin(yaw)
            cx = x + c * px - s * py
            cy = y + s * px + c * py
            ca, sa = abs(cos(yaw + pyaw)), abs(sin(yaw + pyaw))
            hx = 0.5 * (length * ca + width * sa)
            hy = 0.5 * (length * sa + width * ca)
            return bool(cx - hx >= x0 and cx + hx <= x1 and cy - hy >= y0 and cy + hy <= y1)

        return inside
