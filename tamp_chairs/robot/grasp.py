"""Grasp and push frames on the chair's backrest, and the base poses that go with them.

Chair frame: origin at the centre of the chair's footprint on the floor, x forward (the way the
sitter faces, away from the backrest), y left, z up.  The backrest is a slab at the rear:
x in [-depth/2, -depth/2 + backrest_thickness], y in [-width/2, width/2], z in
[seat_height, height].

A hand target is the pose of the hand's grasp frame (x along the fingers).  The grasp points
follow the chair's dimensions; their orientations come from the robot config (chosen where the
arms reach them with margin).  A push target puts the grasp point on the slab's rear face,
moved forward by the push distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tamp_chairs.errors import ConfigError
from tamp_chairs.geometry import Pose2
from tamp_chairs.robot.config import GRASP_MODES, GraspSpec

__all__ = [
    "ChairGeometry",
    "chair_to_base",
    "grasp_frames_in_chair",
    "mode_sides",
    "push_frames_in_chair",
]


@dataclass(frozen=True)
class ChairGeometry:
    """The chair dimensions the grasps depend on [m] (defaults: the paper's 0.50 x 0.50 x 0.90
    chair with the seat top at 0.47 and a 0.06 thick backrest)."""

    width: float = 0.50
    depth: float = 0.50
    height: float = 0.90
    seat_height: float = 0.47
    backrest_thickness: float = 0.06

    def __post_init__(self) -> None:
        for name in ("width", "depth", "height", "seat_height", "backrest_thickness"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"ChairGeometry.{name} must be a positive number, got {value!r}")
        if not self.seat_height < self.height:
            raise ValueError(
                f"ChairGeometry.seat_height ({self.seat_height}) must be below the height "
                f"({self.height})"
            )
        if not self.backrest_thickness < self.depth:
            raise ValueError(
                f"ChairGeometry.backrest_thickness ({self.backrest_thickness}) must be below "
                f"the depth ({self.depth})"
            )

    @property
    def backrest_x(self) -> tuple[float, float]:
        """Rear and front face of the backrest along the chair's x [m]."""
        rear = -self.depth / 2
        return rear, rear + self.backrest_thickness


def mode_sides(mode: str) -> tuple[str, ...]:
    """The hands a grasp mode uses: ``two_arm`` -> (left, right), ``right`` -> (right,)...

    Raises:
        ConfigError: an unknown mode (the message lists the modes).
    """
    if mode == "two_arm":
        return ("left", "right")
    if mode in ("left", "right"):
        return (mode,)
    raise ConfigError(f"unknown grasp mode {mode!r}; expected one of: {', '.join(GRASP_MODES)}")


_MIRROR = np.diag([1.0, -1.0, 1.0])


def _mirrored(frame: pin.SE3) -> pin.SE3:
    """The mirror image of ``frame`` in the chair's xz plane (the other hand's grasp)."""
    return pin.SE3(_MIRROR @ frame.rotation @ _MIRROR, _MIRROR @ frame.translation)


def _one_arm_y(spec: GraspSpec, chair: ChairGeometry) -> float:
    return max(chair.width / 2 - spec.one_arm_edge_inset, 0.0)


def grasp_frames_in_chair(
    mode: str, spec: GraspSpec, chair: ChairGeometry, advance: float = 0.0
) -> dict[str, pin.SE3]:
    """Grasp frames (side -> pose in the chair frame) of ``mode``.

    Two-arm: both hands on the top edge in the middle of the slab at ``y = +-half_span``
    (left hand +y).  One-arm: the hand at the side edge on the robot's side (mode ``right``:
    the robot stands on the chair's left, +y; mode ``left`` is the mirror image).
    ``advance`` [m] moves the frames forward along the chair's x (a hand that pushes the chair
    while it holds it).
    """
    sides = mode_sides(mode)
    rear, front = chair.backrest_x
    x = 0.5 * (rear + front) + advance
    if mode == "two_arm":
        y = min(spec.two_arm_half_span, chair.width / 2)
        z = chair.height - spec.two_arm_below_top
        left = pin.SE3(pin.rpy.rpyToMatrix(*spec.two_arm_rpy), np.array([x, y, z]))
        return {"left": left, "right": _mirrored(left)}
    z = chair.height - spec.one_arm_below_top
    right = pin.SE3(
        pin.rpy.rpyToMatrix(*spec.one_arm_rpy), np.array([x, _one_arm_y(spec, chair), z])
    )
    return {sides[0]: right if mode == "right" else _mirrored(right)}


def push_frames_in_chair(
    mode: str, spec: GraspSpec, chair: ChairGeometry, distance: float = 0.0
) -> dict[str, pin.SE3]:
    """Push frames (side -> pose in the chair frame) for the one-arm stow push: the grasp point
    on the backrest's rear face, ``push_below_top`` under its top, at the one-arm grasp's y and
    orientation, moved forward by ``distance`` [m]."""
    sides = mode_sides(mode)
    if mode == "two_arm":
        frames = grasp_frames_in_chair(mode, spec, chair)
        rear = chair.backrest_x[0]
        return {
            s: pin.SE3(
                f.rotation, f.translation + np.array([rear + distance - f.translation[0], 0.0, 0.0])
            )
            for s, f in frames.items()
        }
    rear = chair.backrest_x[0]
    z = chair.height - spec.push_below_top
    right = pin.SE3(
        pin.rpy.rpyToMatrix(*spec.one_arm_rpy),
        np.array([rear + distance, _one_arm_y(spec, chair), z]),
    )
    return {sides[0]: right if mode == "right" else _mirrored(right)}


def chair_to_base(base_in_chair: Pose2, frames: dict[str, pin.SE3]) -> dict[str, pin.SE3]:
    """Frames given in the chair frame, expressed in the robot's base frame.

    Args:
        base_in_chair: the base pose in the chair frame (x, y [m], yaw [rad]).
        frames: side -> pose in the chair frame.
    """
    base = pin.SE3(
        pin.rpy.rpyToMatrix(0.0, 0.0, base_in_chair.yaw),
        np.array([base_in_chair.x, base_in_chair.y, 0.0]),
    )
    inv = base.inverse()
    return {side: inv * frame for side, frame in frames.items()}
