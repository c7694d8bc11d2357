"""The lattice of a configuration-space map: square cells over the room and heading bins, and
the rasterisation of oriented rectangles onto it.

A state ``(k, iy, ix)`` is heading bin ``k`` (centred on ``k * dtheta``) and the cell of row
``iy`` and column ``ix`` (centred on ``x0 + (ix + 0.5) * cell``, ``y0 + (iy + 0.5) * cell``).
Rectangles are rasterised in two ways, both exact for oriented rectangles (separating axes):
the cells a rectangle *touches* (its square meets the rectangle) and the cells it *covers*
(its square lies inside the rectangle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.geometry import Box2, Pose2

__all__ = ["Lattice", "covered_cells", "rect_covers", "rect_touches", "touched_cells"]

BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class Lattice:
    """Cells of ``cell`` [m] from corner ``(x0, y0)`` [m], ``nx`` by ``ny`` of them, and
    ``headings`` heading bins over the full turn."""

    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    headings: int

    @classmethod
    def over(cls, bounds: tuple[float, float, float, float], cell: float, headings: int) -> Lattice:
        """The lattice that covers ``bounds`` = (x_min, y_min, x_max, y_max) [m]."""
        if not 0 < cell <= 0.05:
            raise ValueError(f"cell must be in (0, 0.05] m, got {cell}")
        if headings < 72:
            raise ValueError(f"headings must be >= 72 (5 deg or finer), got {headings}")
        x0, y0, x1, y1 = bounds
        nx, ny = math.ceil((x1 - x0) / cell - 1e-9), math.ceil((y1 - y0) / cell - 1e-9)
        return cls(x0, y0, cell, max(nx, 1), max(ny, 1), headings)

    @property
    def dtheta(self) -> float:
        """Width of a heading bin [rad]."""
        return 2.0 * math.pi / self.headings

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(headings, ny, nx)``: the shape of a map over this lattice."""
        return self.headings, self.ny, self.nx

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """``(iy, ix)`` of the cell that holds point ``(x, y)`` [m] (may lie outside)."""
        return math.floor((y - self.y0) / self.cell), math.floor((x - self.x0) / self.cell)

    def heading_of(self, yaw: float) -> int:
        """The heading bin of ``yaw`` [rad]."""
        return round(yaw / self.dtheta) % self.headings

    def state_of(self, pose: Pose2) -> tuple[int, int, int]:
        """``(k, iy, ix)`` of ``pose``."""
        iy, ix = self.cell_of(pose.x, pose.y)
        return self.heading_of(pose.yaw), iy, ix

    def inside(self, iy: int, ix: int) -> bool:
        """Whether cell ``(iy, ix)`` is on the lattice."""
        return 0 <= iy < self.ny and 0 <= ix < self.nx

    def pose_of(self, k: int, iy: int, ix: int) -> Pose2:
        """The pose at the centre of state ``(k, iy, ix)``."""
        c = self.cell
        return Pose2(self.x0 + (ix + 0.5) * c, self.y0 + (iy + 0.5) * c, k * self.dtheta)

    def centres(self, iy0: int, iy1: int, ix0: int, ix1: int) -> tuple[NDArray[np.float64], ...]:
        """Cell-centre coordinates ``(X, Y)`` [m] of rows ``iy0:iy1`` and columns ``ix0:ix1``
        (two arrays of that window's shape)."""
        c = self.cell
        xs = self.x0 + (np.arange(ix0, ix1) + 0.5) * c
        ys = self.y0 + (np.arange(iy0, iy1) + 0.5) * c
        return tuple(np.meshgrid(xs, ys))

    def sub(self, iy0: int, iy1: int, ix0: int, ix1: int) -> Lattice:
        """The cells of rows ``iy0:iy1`` and columns ``ix0:ix1`` (clipped to the lattice, at
        least one of each) as a lattice of their own, aligned to this one: a map of a window of
        the room."""
        iy0, ix0 = min(max(0, iy0), self.ny - 1), min(max(0, ix0), self.nx - 1)
        iy1, ix1 = max(min(self.ny, iy1), iy0 + 1), max(min(self.nx, ix1), ix0 + 1)
        c = self.cell
        x0, y0 = self.x0 + ix0 * c, self.y0 + iy0 * c
        return Lattice(x0, y0, c, ix1 - ix0, iy1 - iy0, self.headings)

    def window(self, box: Box2, grow: float) -> tuple[int, int, int, int]:
        """Rows and columns ``(iy0, iy1, ix0, ix1)`` (clipped to the lattice) of the cells that
        the axis-aligned bounds of ``box`` grown by ``grow`` [m] meet."""
        pts = box.corners()
        lo, hi = pts.min(axis=0) - grow, pts.max(axis=0) + grow
        c = self.cell
        ix0 = max(0, math.floor((lo[0] - self.x0) / c))
        iy0 = max(0, math.floor((lo[1] - self.y0) / c))
        ix1 = min(self.nx, math.floor((hi[0] - self.x0) / c) + 1)
        iy1 = min(self.ny, math.floor((hi[1] - self.y0) / c) + 1)
        return iy0, max(iy0, iy1), ix0, max(ix0, ix1)


def rect_touches(
    cx: Any, cy: Any, yaw: Any, a: float, b: float, x: Any, y: Any, half: float
) -> BoolArray:
    """Which squares of half-size ``half`` [m] centred at ``(x, y)`` meet the rectangle of
    half-sizes ``a``, ``b`` [m] centred at ``(cx, cy)`` with heading ``yaw`` [rad]
    (separating-axis test: exact; every argument broadcasts, so one call serves many headings)."""
    c, s = np.cos(yaw), np.sin(yaw)
    ac, as_ = np.abs(c), np.abs(s)
    dx, dy = x - cx, y - cy
    u, v = c * dx + s * dy, -s * dx + c * dy
    reach = half * (ac + as_)  # the square's half-extent along the rectangle's axes
    ex, ey = a * ac + b * as_, a * as_ + b * ac  # the rectangle's half-extents along x and y
    inside = (
        (np.abs(u) <= a + reach)
        & (np.abs(v) <= b + reach)
        & (np.abs(dx) <= ex + half)
        & (np.abs(dy) <= ey + half)
    )
    return np.asarray(inside, bool)


def rect_covers(
    cx: Any, cy: Any, yaw: Any, a: float, b: float, x: Any, y: Any, half: float
) -> BoolArray:
    """Which squares of half-size ``half`` [m] centred at ``(x, y)`` lie inside the rectangle
    of half-sizes ``a``, ``b`` [m] centred at ``(cx, cy)`` with heading ``yaw`` [rad]
    (broadcasting as :func:`rect_touches`)."""
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy = x - cx, y - cy
    reach = half * (np.abs(c) + np.abs(s))
    inside = (np.abs(c * dx + s * dy) <= a - reach) & (np.abs(-s * dx + c * dy) <= b - reach)
    return np.asarray(inside, bool)


def touched_cells(
    box: Box2, x: NDArray[np.float64], y: NDArray[np.float64], half: float, grow: float = 0.0
) -> BoolArray:
    """Which squares of half-size ``half`` [m] centred at ``(x, y)`` meet ``box`` grown by
    ``grow`` [m] on each side."""
    a, b = box.length / 2 + grow, box.width / 2 + grow
    return rect_touches(box.pose.x, box.pose.y, box.pose.yaw, a, b, x, y, half)


def covered_cells(
    box: Box2, x: NDArray[np.float64], y: NDArray[np.float64], half: float, shrink: float = 0.0
) -> BoolArray:
    """Which squares of half-size ``half`` [m] centred at ``(x, y)`` lie inside ``box`` shrunk
    by ``shrink`` [m] on each side."""
    a, b = box.length / 2 - shrink, box.width / 2 - shrink
    return rect_covers(box.pose.x, box.pose.y, box.pose.yaw, a, b, x, y, half)
