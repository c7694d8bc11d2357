"""Grasp and push frames on the chair's backrest, and the base poses that go with them.

Chair frame: see :mod:`tamp_chairs.robot.chair` (origin on the floor at the centre of the
footprint, x forward, away from the backrest; the backrest a slab at the rear).

A hand target is the pose of the hand's grasp frame (x along the fingers).  The grasp points
follow the chair's dimensions; their orientations come from the robot config (chosen where the
arms reach them with margin).  A push target puts the grasp point on the slab's rear face,
moved forward by the push distance.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tamp_chairs.geometry import Pose2
from tamp_chairs.robot.chair import ChairGeometry
from tamp_chairs.robot.config import GraspSpec
from tamp_chairs.robot.modes import GraspMode

__all__ = ["chair_to_base", "grasp_frames_in_chair", "push_frames_in_chair"]


_MIRROR = np.diag([1.0, -1.0, 1.0])


def _mirrored(frame: pin.SE3) -> pin.SE3:
    """The mirror image of ``frame`` in the chair's xz plane (the other hand's grasp)."""
    return pin.SE3(_MIRROR @ frame.rotation @ _MIRROR, _MIRROR @ frame.translation)


def _one_arm_y(spec: GraspSpec, chair: ChairGeometry) -> float:
    return max(chair.width / 2 - spec.one_arm_edge_inset, 0.0)


def grasp_frames_in_chair(
    mode: str | GraspMode, spec: GraspSpec, chair: ChairGeometry, advance: float = 0.0
) -> dict[str, pin.SE3]:
    """Grasp frames (side -> pose in the chair frame) of ``mode``.

    Two-arm: both hands on the top edge in the middle of the slab at ``y = +-half_span``
    (left hand +y).  One-arm: the hand at the side edge on the robot's side (mode ``right``:
    the robot stands on the chair's left, +y; mode ``left`` is the mirror image).
    ``advance`` [m] moves the frames forward along the chair's x (a hand that pushes the chair
    while it holds it).

    Raises:
        ConfigError: an unknown mode.
    """
    grasp = GraspMode.named(mode)
    rear, front = chair.backrest_x
    x = 0.5 * (rear + front) + advance
    if grasp is GraspMode.TWO_ARM:
        y = min(spec.two_arm_half_span, chair.width / 2)
        z = chair.height - spec.two_arm_below_top
        left = pin.SE3(pin.rpy.rpyToMatrix(*spec.two_arm_rpy), np.array([x, y, z]))
        return {"left": left, "right": _mirrored(left)}
    z = chair.height - spec.one_arm_below_top
    right = pin.SE3(
        pin.rpy.rpyToMatrix(*spec.one_arm_rpy), np.array([x, _one_arm_y(spec, chair), z])
    )
    return {grasp.sides[0]: right if grasp is GraspMode.RIGHT else _mirrored(right)}


def push_frames_in_chair(
    mode: str | GraspMode, spec: GraspSpec, chair: ChairGeometry, distance: float = 0.0
) -> dict[str, pin.SE3]:
    """Push frames (side -> pose in the chair frame): the hands on the backrest's rear face,
    moved forward by ``distance`` [m].  One-arm (the stow push): the grasp point
    ``push_below_top`` under the top, at the one-arm grasp's y and orientation.  Two-arm: the
    two-arm grasp frames, moved back to the rear face.

    Raises:
        ConfigError: an unknown mode.
    """
    grasp = GraspMode.named(mode)
    rear = chair.backrest_x[0]
    if grasp is GraspMode.TWO_ARM:
        frames = grasp_frames_in_chair(grasp, spec, chair)
        return {
            s: pin.SE3(
                f.rotation, f.translation + np.array([rear + distance - f.translation[0], 0.0, 0.0])
            )
            for s, f in frames.items()
        }
    z = chair.height - spec.push_below_top
    right = pin.SE3(
        pin.rpy.rpyToMatrix(*spec.one_arm_rpy),
        np.array([rear + distance, _one_arm_y(spec, chair), z]),
    )
    return {grasp.sides[0]: right if grasp is GraspMode.RIGHT else _mirrored(right)}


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
