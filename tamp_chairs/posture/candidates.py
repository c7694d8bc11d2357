"""Candidate base poses relative to a chair (grasping) or to a table slot (stowing), Fig. 3."""

from __future__ import annotations

import math
from dataclasses import dataclass

from tamp_chairs.geometry import Pose2
from tamp_chairs.posture.base import Candidate, GraspMode

__all__ = ["CandidateOffsets", "grasp_candidates", "stow_candidates"]

_LABELS = {GraspMode.TWO_ARM: "p1", GraspMode.RIGHT: "p2", GraspMode.LEFT: "p3"}


@dataclass(frozen=True)
class CandidateOffsets:
    """Base pose in the chair frame for each grasp mode, as ``(x [m], y [m], yaw [rad])``.

    p1 (two arms) stands behind the backrest; p2 (right arm) stands behind and to the chair's
    left so that its right hand is on the backrest; p3 (left arm) mirrors p2.  The same offsets
    hold while the chair is carried.  ``push_distance`` [m] is how far from its slot the chair
    starts the final push into the table.
    """

    two_arm: tuple[float, float, float] = (-0.70, 0.0, 0.0)
    right: tuple[float, float, float] = (-0.45, 0.50, 0.0)
    left: tuple[float, float, float] = (-0.45, -0.50, 0.0)
    push_distance: float = 0.40

    def __post_init__(self) -> None:
        for name in ("two_arm", "right", "left"):
            v = getattr(self, name)
            if len(v) != 3 or not all(math.isfinite(float(a)) for a in v):
                raise ValueError(f"{name} must be three finite numbers (x, y, yaw), got {v}")
        if not self.push_distance > 0:
            raise ValueError(f"push_distance must be positive, got {self.push_distance}")

    def base_in_chair(self, mode: GraspMode) -> Pose2:
        """The base pose in the chair frame for ``mode``."""
        x, y, yaw = getattr(self, mode.value)
        return Pose2(float(x), float(y), float(yaw))

    def chair_in_base(self, mode: GraspMode) -> Pose2:
        """The held chair's pose in the base frame for ``mode``."""
        return self.base_in_chair(mode).inverse()


def grasp_candidates(chair: Pose2, offsets: CandidateOffsets) -> list[Candidate]:
    """p1, p2, p3 around a chair at ``chair``."""
    return [Candidate(_LABELS[m], m, "grasp", chair @ offsets.base_in_chair(m)) for m in GraspMode]


def stow_candidates(slot: Pose2, offsets: CandidateOffsets) -> list[Candidate]:
    """p1, p2, p3 for a slot whose stowed chair pose is ``slot``: the base pose with the chair
    ``push_distance`` in front of the slot, facing the table, ready for the final push."""
    pre = slot @ Pose2(-offsets.push_distance, 0.0, 0.0)
    return [Candidate(_LABELS[m], m, "stow", pre @ offsets.base_in_chair(m)) for m in GraspMode]
