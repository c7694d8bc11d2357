"""Obstacle elements: equally spaced points on the contours of plan-view obstacles (Sec. IV-C)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.geometry.shapes import Box2

__all__ = ["ObstacleElements", "sample_contour"]


def sample_contour(box: Box2, spacing: float) -> NDArray[np.float64]:
    """Points ``(N, 2)`` [m] along the perimeter of ``box``, at most ``spacing`` [m] apart.

    Each side gets ``ceil(side / spacing)`` equal intervals, so corners are always included.
    """
    if not spacing > 0:
        raise ValueError(f"contour spacing must be positive, got {spacing}")
    corners = box.corners()
    chunks = []
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing - 1e-9)))
        s = np.arange(n)[:, None] / n
        chunks.append(a + s * (b - a))
    return np.vstack(chunks)


@dataclass(frozen=True)
class ObstacleElements:
    """The obstacle elements of a scene: ``points`` ``(N, 2)`` [m] and, for each point, the
    index of the obstacle it belongs to in ``names``."""

    points: NDArray[np.float64]
    owner: NDArray[np.int64]
    names: tuple[str, ...]

    @classmethod
    def from_outlines(
        cls,
        outlines: Sequence[tuple[str, Box2]],
        spacing: float,
        kept: dict[Box2, NDArray[np.float64]] | None = None,
    ) -> ObstacleElements:
        """Sample every ``(name, outline)`` at ``spacing`` [m] (an outline's samples are
        taken from ``kept`` where it holds them, and put there: the outlines that did not
        move need no new samples)."""
        pts, owner = [], []
        for i, (_, box) in enumerate(outlines):
            p = kept.get(box) if kept is not None else None
            if p is None:
                p = sample_contour(box, spacing)
                if kept is not None:
                    kept[box] = p
            pts.append(p)
            owner.append(np.full(len(p), i, dtype=np.int64))
        if not pts:
            return cls(np.zeros((0, 2)), np.zeros(0, dtype=np.int64), ())
        return cls(np.vstack(pts), np.concatenate(owner), tuple(n for n, _ in outlines))

    def without(self, names: Sequence[str]) -> ObstacleElements:
        """The elements of every obstacle except ``names``."""
        drop = [i for i, n in enumerate(self.names) if n in names]
        if not drop:
            return self
        keep = ~np.isin(self.owner, drop)
        return ObstacleElements(self.points[keep], self.owner[keep], self.names)

    def __len__(self) -> int:
        return len(self.points)
