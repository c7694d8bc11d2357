"""Candidate base poses relative to a chair (grasping) or to a table slot (stowing), Fig. 3."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from tamp_chairs.geometry import Pose2
from tamp_chairs.posture.base import Candidate, GraspMode

__all__ = ["CandidateOffsets", "Stances", "grasp_candidates", "stow_candidates"]

_LABELS = {GraspMode.TWO_ARM: "p1", GraspMode.RIGHT: "p2", GraspMode.LEFT: "p3"}


class Stances(Protocol):
    """Where the robot's base stands relative to a chair it holds, per grasp mode (the robot
    model, :class:`~tamp_chairs.robot.AeroRobot`, reads them from its config)."""

    def base_in_chair(self, mode: str) -> Pose2:
        """The nominal stance of grasp mode ``mode`` (p1, p2, p3) in the chair frame."""
        ...

    def extra_stances(self, mode: str) -> list[Pose2]:
        """Further stances of grasp mode ``mode`` with the same hand targets (may be empty)."""
        ...


@dataclass(frozen=True)
class CandidateOffsets:
    """Base pose in the chair frame for each grasp mode, as ``(x [m], y [m], yaw [rad])``;
    :meth:`from_robot` reads them from the robot config (``grasp.base_in_chair`` and
    ``grasp.extra_stances`` of ``configs/robots/aero.yaml``).

    p1 (two arms) stands behind the backrest; p2 (right arm) stands behind and to the chair's
    left so that its right hand is on the backrest; p3 (left arm) mirrors p2.  The same offsets
    hold while the chair is carried.  ``push_distance`` [m] is how far from its slot the chair
    starts the final push into the table.  ``extra`` holds, per mode name, further stances with
    the same hand targets (variant 1, 2, ... of the mode; variant 0 is the nominal one).
    """

    two_arm: tuple[float, float, float]
    right: tuple[float, float, float]
    left: tuple[float, float, float]
    push_distance: float
    extra: tuple[tuple[str, tuple[tuple[float, float, float], ...]], ...] = ()

    @classmethod
    def from_robot(cls, robot: Stances, push_distance: float) -> CandidateOffsets:
        """The stances of ``robot`` (nominal and extra, every mode), with the final push
        starting ``push_distance`` [m] in front of the slot."""

        def xyz(p: Pose2) -> tuple[float, float, float]:
            return (p.x, p.y, p.yaw)

        extra = tuple(
            (m.value, tuple(xyz(p) for p in robot.extra_stances(m.value))) for m in GraspMode
        )
        return cls(
            two_arm=xyz(robot.base_in_chair("two_arm")),
            right=xyz(robot.base_in_chair("right")),
            left=xyz(robot.base_in_chair("left")),
            push_distance=push_distance,
            extra=extra,
        )

    def __post_init__(self) -> None:
        stances = [(n, getattr(self, n)) for n in ("two_arm", "right", "left")]
        for mode, extra in self.extra:
            GraspMode(mode)  # raises on an unknown mode
            stances += [(f"extra {mode}", v) for v in extra]
        for name, v in stances:
            if len(v) != 3 or not all(math.isfinite(float(a)) for a in v):
                raise ValueError(f"{name} must be three finite numbers (x, y, yaw), got {v}")
        if not self.push_distance > 0:
            raise ValueError(f"push_distance must be positive, got {self.push_distance}")

    def base_in_chair(self, mode: GraspMode, variant: int = 0) -> Pose2:
        """The base pose in the chair frame for ``mode`` (``variant`` 0: the nominal stance,
        k: the k-th extra one)."""
        if variant == 0:
            x, y, yaw = getattr(self, mode.value)
        else:
            x, y, yaw = self.extras(mode)[variant - 1]
        return Pose2(float(x), float(y), float(yaw))

    def chair_in_base(self, mode: GraspMode, variant: int = 0) -> Pose2:
        """The held chair's pose in the base frame for ``mode`` and ``variant``."""
        return self.base_in_chair(mode, variant).inverse()

    def extras(self, mode: GraspMode) -> tuple[tuple[float, float, float], ...]:
        """The extra stances of ``mode`` (may be empty)."""
        return dict(self.extra).get(mode.value, ())


def grasp_candidates(
    chair: Pose2, offsets: CandidateOffsets, extra: bool = False
) -> list[Candidate]:
    """p1, p2, p3 around a chair at ``chair``; with ``extra``, only the extra stances of every
    mode instead (labelled ``p2.1``, ``p2.2``, ...)."""
    if not extra:
        return [
            Candidate(_LABELS[m], m, "grasp", chair @ offsets.base_in_chair(m)) for m in GraspMode
        ]
    return [
        Candidate(f"{_LABELS[m]}.{k}", m, "grasp", chair @ offsets.base_in_chair(m, k), k)
        for m in GraspMode
        for k in range(1, len(offsets.extras(m)) + 1)
    ]


def stow_candidates(slot: Pose2, offsets: CandidateOffsets) -> list[Candidate]:
    """p1, p2, p3 for a slot whose stowed chair pose is ``slot``: the base pose with the chair
    ``push_distance`` in front of the slot, facing the table, ready for the final push."""
    pre = slot @ Pose2(-offsets.push_distance, 0.0, 0.0)
    return [Candidate(_LABELS[m], m, "stow", pre @ offsets.base_in_chair(m)) for m in GraspMode]
