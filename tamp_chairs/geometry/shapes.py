"""Oriented rectangles in the plane and rigid bodies made of boxes.

A :class:`Body` is what the planners move or avoid: a set of boxes fixed in the body frame, each
with its height range above the floor, so that a chair seat can slide under a table top while a
robot cannot.  Its plan-view ``outline`` is the rectangle the 2D methods (obstacle elements,
observation points) work with.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.geometry.pose import Pose2

__all__ = ["Body", "Box2", "Part"]


@dataclass(frozen=True, slots=True)
class Box2:
    """An oriented rectangle: centre and heading ``pose``, ``length`` along its x and ``width``
    along its y [m]."""

    pose: Pose2
    length: float
    width: float

    def __post_init__(self) -> None:
        if not (self.length > 0 and self.width > 0):
            raise ValueError(f"Box2 sizes must be positive, got {self.length} x {self.width}")

    def corners(self) -> NDArray[np.float64]:
        """The four corners ``(4, 2)`` [m], counter-clockwise."""
        hx, hy = self.length / 2, self.width / 2
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return self.pose.transform(local)

    def contains(self, points: NDArray[np.float64], margin: float = 0.0) -> NDArray[np.bool_]:
        """Which points ``(N, 2)`` lie inside the rectangle grown by ``margin`` [m]."""
        local = self.pose.inverse().transform(np.atleast_2d(points))
        return (np.abs(local[:, 0]) <= self.length / 2 + margin) & (
            np.abs(local[:, 1]) <= self.width / 2 + margin
        )

    def placed(self, frame: Pose2) -> Box2:
        """This rectangle moved by ``frame`` (its pose composed after ``frame``)."""
        return Box2(frame @ self.pose, self.length, self.width)

    @property
    def radius(self) -> float:
        """Half the diagonal [m]: the circle around the centre that holds the rectangle."""
        return math.hypot(self.length, self.width) / 2


@dataclass(frozen=True, slots=True)
class Part:
    """One box of a body: plan-view rectangle ``box`` in the body frame and its height
    range ``z_min``..``z_max`` above the floor [m].

    ``core`` is a rectangle (body frame) that the solid the part stands for surely fills; the
    default ``None`` means the box itself.  A part that bounds a round solid from outside (one
    slab of :func:`~tamp_chairs.geometry.solids.cylinder_body`) keeps its inner rectangle
    here, so that a map that asks where the solid *surely* is never claims more than the
    solid, while collision checks (coal) use ``box``, which holds it.
    """

    box: Box2
    z_min: float
    z_max: float
    core: Box2 | None = None

    def __post_init__(self) -> None:
        if not self.z_max > self.z_min:
            raise ValueError(f"Part needs z_max > z_min, got {self.z_min}..{self.z_max}")

    @property
    def core_box(self) -> Box2:
        """The rectangle the solid surely fills (body frame): ``core``, else ``box``."""
        return self.box if self.core is None else self.core

    @property
    def height(self) -> float:
        """``z_max - z_min`` [m]."""
        return self.z_max - self.z_min

    @property
    def z_center(self) -> float:
        """Middle of the height range [m]."""
        return (self.z_max + self.z_min) / 2


@dataclass(frozen=True, slots=True)
class Body:
    """A rigid body of boxes (``parts``) with its plan-view ``outline`` (both in the body
    frame).  ``name`` is used in collision reports."""

    name: str
    parts: tuple[Part, ...]
    outline: Box2

    @classmethod
    def box(cls, name: str, length: float, width: float, height: float) -> Body:
        """A single box of ``length`` x ``width`` x ``height`` [m] standing on the floor."""
        rect = Box2(Pose2(), length, width)
        return cls(name, (Part(rect, 0.0, height),), rect)

    def placed_outline(self, pose: Pose2) -> Box2:
        """The outline at body pose ``pose``."""
        return self.outline.placed(pose)

    def merged(self, other: Body, other_in_self: Pose2, name: str | None = None) -> Body:
        """One rigid body made of this body and ``other`` placed at ``other_in_self``.

        The outline of the result is the bounding rectangle of both outlines, aligned with
        this body's frame.
        """
        parts = self.parts + tuple(
            Part(
                p.box.placed(other_in_self),
                p.z_min,
                p.z_max,
                None if p.core is None else p.core.placed(other_in_self),
            )
            for p in other.parts
        )
        pts = np.vstack([self.outline.corners(), other.outline.placed(other_in_self).corners()])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = (lo + hi) / 2
        outline = Box2(Pose2(float(centre[0]), float(centre[1]), 0.0), *(hi - lo))
        return Body(name or f"{self.name}+{other.name}", parts, outline)

    @property
    def radius(self) -> float:
        """Largest distance from the body origin to a point of its outline [m]."""
        return _outline_radius(self.outline)

    @property
    def reach(self) -> float:
        """Largest distance from the body origin to a corner of its boxes [m] (two bodies
        whose origins lie farther apart than their reaches cannot touch)."""
        return max(float(np.max(np.linalg.norm(p.box.corners(), axis=1))) for p in self.parts)


@functools.lru_cache(maxsize=256)
def _outline_radius(outline: Box2) -> float:
    """Largest distance from the origin to a corner of ``outline`` [m] (kept: the planners
    ask for a body's radius at every query)."""
    return float(np.max(np.linalg.norm(outline.corners(), axis=1)))
