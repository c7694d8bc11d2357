"""Solids that are not boxes, as bodies of boxes: an upright cylinder, and the walls along a
polygon.

A :class:`~tamp_chairs.geometry.Body` is a set of boxes, and every query of the planning layers
(coal, the configuration-space map, obstacle elements) works on boxes.  A round pillar is
therefore given as boxes in a way that keeps each query's answer on the safe side:

- collision checks and the map's "may touch" raster use slabs that together *hold* the disc
  (a pose they call free is free for the true cylinder);
- the map's "surely covers" raster (its proofs that a goal cannot be reached) uses each slab's
  ``core``, a rectangle *inside* the disc (a cell it calls covered is covered by the cylinder).

This is :class:`~tamp_chairs.geometry.shapes.Part`'s ``core``; the map reads it in one place.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.geometry.pose import Pose2
from tamp_chairs.geometry.shapes import Body, Box2, Part

__all__ = [
    "CYLINDER_SLABS",
    "Polygon",
    "boxes_overlap",
    "cylinder_body",
    "segment_meets_box",
]

#: Slabs of a cylinder body.  The slab edges are equally spaced in angle round the disc
#: (``y = r sin(theta)``), so a slab's outer corners lie at most ``r * sqrt(1 + sin(pi / n))``
#: from the axis (20 % beyond the radius with 7 slabs, at four thin corners; the slabs' area is
#: 11 % more than the disc's).
CYLINDER_SLABS = 7


def cylinder_body(name: str, radius: float, height: float, slabs: int = CYLINDER_SLABS) -> Body:
    """An upright cylinder of ``radius`` and ``height`` [m] on the floor, centred on the body
    origin, as ``slabs`` boxes across y (see the module docstring): slab ``k`` spans
    ``y_k..y_{k+1}`` and, along x, the widest chord of the disc over that band (its box, which
    holds the disc's band) and the narrowest (its core, inside the disc)."""
    if not (radius > 0 and height > 0):
        raise ValueError(f"cylinder needs a positive radius and height, got {radius}, {height}")
    if slabs < 1:
        raise ValueError(f"slabs must be >= 1, got {slabs}")
    edges = radius * np.sin(np.linspace(-math.pi / 2, math.pi / 2, slabs + 1))
    parts = []
    for y0, y1 in itertools.pairwise(edges):
        near = 0.0 if y0 < 0 < y1 else min(abs(y0), abs(y1))
        far = max(abs(y0), abs(y1))
        outer = math.sqrt(max(radius**2 - near**2, 0.0))
        inner = math.sqrt(max(radius**2 - far**2, 0.0))
        centre = Pose2(0.0, float(y0 + y1) / 2, 0.0)
        band = float(y1 - y0)
        if inner > 1e-9:
            core = Box2(centre, 2 * inner, band)
        elif y0 < 0 < y1:  # one slab: the inscribed square
            core = Box2(Pose2(), math.sqrt(2) * radius, math.sqrt(2) * radius)
        else:  # an end slab: the half of its band nearer the centre
            ym = (y0 + y1) / 2
            lo, hi = (ym, y1) if abs(y1) < abs(y0) else (y0, ym)
            half = math.sqrt(radius**2 - max(abs(lo), abs(hi)) ** 2)
            core = Box2(Pose2(0.0, float(lo + hi) / 2, 0.0), 2 * half, float(hi - lo))
        parts.append(Part(Box2(centre, 2 * outer, band), 0.0, height, core))
    outline = Box2(Pose2(), 2 * radius, 2 * radius)
    return Body(name, tuple(parts), outline)


def segment_meets_box(
    a: Sequence[float] | NDArray[np.float64], b: Sequence[float] | NDArray[np.float64], box: Box2
) -> bool:
    """Whether the segment from ``a`` to ``b`` [m] meets the closed rectangle ``box``
    (separating axes: the box's two axes and the segment's normal)."""
    local = box.pose.inverse().transform(np.array([a, b], dtype=float))
    hx, hy = box.length / 2, box.width / 2
    lo, hi = local.min(axis=0), local.max(axis=0)
    if lo[0] > hx or hi[0] < -hx or lo[1] > hy or hi[1] < -hy:
        return False
    d = local[1] - local[0]
    n = np.array([-d[1], d[0]])
    corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    side = (corners - local[0]) @ n
    return bool(side.min() <= 1e-12 and side.max() >= -1e-12)


class Polygon:
    """A simple polygon of ``points`` ``(N, 2)`` [m], kept counter-clockwise.

    Raises:
        ValueError: fewer than 3 points, a zero-length edge, crossing edges, or no area.
    """

    def __init__(self, points: Sequence[Sequence[float]]) -> None:
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
            raise ValueError("an outline needs at least 3 points [x, y]")
        area = _signed_area(pts)
        if abs(area) < 1e-9:
            raise ValueError("the outline encloses no area")
        self.points: NDArray[np.float64] = pts if area > 0 else pts[::-1].copy()
        n = len(self.points)
        for i in range(n):
            if np.linalg.norm(self.points[(i + 1) % n] - self.points[i]) < 1e-6:
                raise ValueError(f"outline edge {i} has zero length (a repeated point)")
        for i in range(n):
            for j in range(i + 2, n):
                if i == 0 and j == n - 1:
                    continue  # neighbours share a point
                if _segments_cross(*self.edge(i), *self.edge(j)):
                    raise ValueError(f"outline edges {i} and {j} cross; the outline must be simple")

    def edge(self, i: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The ends of edge ``i`` (from point ``i`` to the next) [m]."""
        return self.points[i], self.points[(i + 1) % len(self.points)]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` [m]."""
        lo, hi = self.points.min(axis=0), self.points.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def contains_points(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which points ``(M, 2)`` [m] lie inside (even-odd rule; points on an edge may go
        either way)."""
        xy = np.atleast_2d(xy)
        x, y = xy[:, :1], xy[:, 1:]
        a, b = self.points, np.roll(self.points, -1, axis=0)
        crosses = (a[:, 1] > y) != (b[:, 1] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        return np.asarray((crosses & (x < xi)).sum(axis=1) % 2 == 1, bool)

    def contains_box(self, box: Box2) -> bool:
        """Whether ``box`` lies inside the polygon: its corners inside and no edge through it."""
        if not self.contains_points(box.corners()).all():
            return False
        return not any(segment_meets_box(*self.edge(i), box) for i in range(len(self.points)))

    def walls(self, thickness: float) -> list[Box2]:
        """One box of ``thickness`` [m] outside each edge, in edge order; at a convex corner
        each box runs on to where the outer faces of the two walls meet, so the corner is
        closed (at a reflex corner the two boxes overlap outside the room)."""
        n = len(self.points)
        boxes = []
        for i in range(n):
            a, b = self.edge(i)
            d = (b - a) / np.linalg.norm(b - a)
            ext = [self._miter(i, thickness), self._miter((i + 1) % n, thickness)]
            start, end = a - d * ext[0], b + d * ext[1]
            mid = (start + end) / 2 + np.array([d[1], -d[0]]) * thickness / 2  # outward: right
            yaw = math.atan2(d[1], d[0])
            length = float(np.linalg.norm(end - start))
            boxes.append(Box2(Pose2(float(mid[0]), float(mid[1]), yaw), length, thickness))
        return boxes

    def _miter(self, i: int, thickness: float) -> float:
        """How far a wall runs on past point ``i`` [m]: ``thickness * tan(turn / 2)`` at a
        convex corner (the turn at most 170 degrees), 0 at a reflex one."""
        n = len(self.points)
        p, q, r = self.points[i - 1], self.points[i], self.points[(i + 1) % n]
        u, v = q - p, r - q
        turn = math.atan2(u[0] * v[1] - u[1] * v[0], float(u @ v))
        if turn <= 0:
            return 0.0
        return thickness * math.tan(min(turn, math.radians(170.0)) / 2)


def _signed_area(pts: NDArray[np.float64]) -> float:
    x, y = pts[:, 0], pts[:, 1]
    return float(0.5 * (x @ np.roll(y, -1) - y @ np.roll(x, -1)))


def _segments_cross(
    a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64], d: NDArray[np.float64]
) -> bool:
    """Whether segments ``ab`` and ``cd`` meet (touching counts)."""

    def orient(p: NDArray[np.float64], q: NDArray[np.float64], r: NDArray[np.float64]) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True
    eps = 1e-12

    def on(p: NDArray[np.float64], q: NDArray[np.float64], r: NDArray[np.float64]) -> bool:
        lo, hi = np.minimum(p, q) - 1e-9, np.maximum(p, q) + 1e-9
        return bool((r >= lo).all() and (r <= hi).all())

    return (
        (abs(o1) < eps and on(a, b, c))
        or (abs(o2) < eps and on(a, b, d))
        or (abs(o3) < eps and on(c, d, a))
        or (abs(o4) < eps and on(c, d, b))
    )


def boxes_overlap(a: Box2, b: Box2) -> bool:
    """Whether rectangles ``a`` and ``b`` share interior points (separating axes; touching is
    not overlapping)."""
    ca, cb = a.corners(), b.corners()
    for box in (a, b):
        c, s = math.cos(box.pose.yaw), math.sin(box.pose.yaw)
        for axis in (np.array([c, s]), np.array([-s, c])):
            pa, pb = ca @ axis, cb @ axis
            if pa.max() <= pb.min() + 1e-12 or pb.max() <= pa.min() + 1e-12:
                return False
    return True
