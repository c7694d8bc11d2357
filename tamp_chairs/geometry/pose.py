"""Rigid motions of the plane, SE(2)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Pose2", "path_length", "wrap_angle"]

FloatArray = NDArray[np.float64]


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] wrapped into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True, slots=True)
class Pose2:
    """A pose in the plane: position ``x``, ``y`` [m] and heading ``yaw`` [rad].

    ``a @ b`` composes (b expressed in a's frame), ``a.inverse()`` inverts, and
    ``a.transform(points)`` maps points from a's frame to the parent frame.
    The yaw is kept wrapped into [-pi, pi).
    """

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        # (hot: every planner step makes poses; one check for the common case)
        x, y, yaw = float(self.x), float(self.y), float(self.yaw)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(yaw)):
            name, value = next(
                (n, v) for n, v in (("x", x), ("y", y), ("yaw", yaw)) if not math.isfinite(v)
            )
            raise ValueError(f"Pose2.{name} must be finite, got {value}")
        set_ = object.__setattr__
        set_(self, "x", x)
        set_(self, "y", y)
        set_(self, "yaw", (yaw + math.pi) % (2.0 * math.pi) - math.pi)

    @classmethod
    def from_array(cls, values: ArrayLike) -> Pose2:
        """A pose from ``[x, y, yaw]`` ([m], [m], [rad])."""
        x, y, yaw = np.asarray(values, dtype=float).reshape(3)
        return cls(float(x), float(y), float(yaw))

    def as_array(self) -> FloatArray:
        """``[x, y, yaw]`` as a numpy array."""
        return np.array([self.x, self.y, self.yaw])

    def as_list(self) -> list[float]:
        """``[x, y, yaw]`` as plain floats (for JSON)."""
        return [self.x, self.y, self.yaw]

    @property
    def position(self) -> FloatArray:
        """``[x, y]`` [m]."""
        return np.array([self.x, self.y])

    def rotation(self) -> FloatArray:
        """The 2x2 rotation matrix of the heading."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s], [s, c]])

    def __matmul__(self, other: Pose2) -> Pose2:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            self.yaw + other.yaw,
        )

    def inverse(self) -> Pose2:
        """The pose ``p`` with ``self @ p == Pose2()``."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2(-c * self.x - s * self.y, s * self.x - c * self.y, -self.yaw)

    def relative_to(self, frame: Pose2) -> Pose2:
        """This pose expressed in ``frame``: ``frame.inverse() @ self``."""
        return frame.inverse() @ self

    def transform(self, points: ArrayLike) -> FloatArray:
        """Map points ``(N, 2)`` [m] from this frame to the parent frame."""
        pts = np.asarray(points, dtype=np.float64)
        out: FloatArray = pts @ self.rotation().T + self.position
        return out

    def distance(self, other: Pose2) -> float:
        """Euclidean distance between the positions [m]."""
        return math.hypot(self.x - other.x, self.y - other.y)

    def yaw_error(self, other: Pose2) -> float:
        """Absolute heading difference [rad], in [0, pi]."""
        return abs(wrap_angle(self.yaw - other.yaw))

    def interpolate(self, other: Pose2, s: float) -> Pose2:
        """The pose a fraction ``s`` in [0, 1] of the way to ``other`` (yaw the short way)."""
        return Pose2(
            self.x + s * (other.x - self.x),
            self.y + s * (other.y - self.y),
            self.yaw + s * wrap_angle(other.yaw - self.yaw),
        )

    def is_close(self, other: Pose2, tol_m: float = 1e-9, tol_rad: float = 1e-9) -> bool:
        """Whether positions agree within ``tol_m`` [m] and headings within ``tol_rad``."""
        return self.distance(other) <= tol_m and self.yaw_error(other) <= tol_rad


def path_length(path: Sequence[Pose2]) -> float:
    """Length [m] of the polyline of the positions of ``path``."""
    return sum(a.distance(b) for a, b in itertools.pairwise(path))
