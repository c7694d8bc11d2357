"""Stances that move a chair a short way before it is grasped for good: ``pull`` and
``side_push`` (candidate kinds beside ``grasp`` and ``stow``).

A chair whose p1..p3 and extra stances are all blocked (its back to a wall, neighbours on both
sides) is first moved into the open:

- ``pull``: the robot stands at the chair's front, one hand on the top of the backrest over the
  seat, and backs away; the chair rolls forward after it.
- ``side_push``: the robot stands beside the chair, its hand on the side of the backrest, and
  drives toward it; the chair rolls sideways on its casters.

Each stance is a base pose in the chair frame, one hand target on the backrest (placed on the
chair's geometry) and the direction the chair moves, in the chair frame.  The whole-body QP
(arms, waist and lift) checks the reach as it does for p1..p3; the stances of
:func:`reposition_stances` were found with it for the shipped Aero (a grid of base poses, the
farthest that still reaches, see ``scripts/grasp_stances.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tamp_chairs.geometry import Pose2
from tamp_chairs.posture.base import Candidate, GraspMode
from tamp_chairs.robot.chair import ChairGeometry

__all__ = ["REPOSITION_KINDS", "RepositionStance", "reposition_candidates", "reposition_stances"]

#: The candidate kinds of this module, in the order they are tried.
REPOSITION_KINDS = ("pull", "side_push")

#: How far in front of the seat's front edge the base origin stands for a pull [m] (the
#: Aero's base reaches 0.38 m ahead of its origin; the arm, bent at the waist, reaches the
#: backrest's top from no further).
_PULL_FRONT = 0.43
#: The pull stance's sideways offset [m]: the robot's pulling shoulder in line with the chair.
_PULL_SIDE = 0.25
#: How far beside the chair's side the base origin stands for a side push [m], and how far
#: ahead of the backrest (the hand nearer the backrest reaches back to it, its arm clear of
#: what stands behind the chair).
_SIDE_OUT = 0.40
_SIDE_AHEAD = 0.20
#: The hand targets' height under the backrest's top [m] (pull: on the top edge; side push:
#: on the side of the backrest).
_PULL_BELOW_TOP = 0.02
_SIDE_BELOW_TOP = 0.10


@dataclass(frozen=True)
class RepositionStance:
    """A stance that moves the chair before the grasp proper.

    Attributes:
        kind: ``pull`` or ``side_push``.
        mode: the hand that holds the backrest (``right`` or ``left``).
        base_in_chair: the base pose in the chair frame.
        hand: the hand's grasp-frame target in the chair frame: x, y, z [m], roll, pitch,
            yaw [rad].
        direction: the unit direction (x, y) the chair moves in its own frame.
    """

    kind: str
    mode: GraspMode
    base_in_chair: Pose2
    hand: tuple[float, float, float, float, float, float]
    direction: tuple[float, float]

    @property
    def label(self) -> str:
        """The candidate's label: ``pull.r``, ``side_push.l``, ..."""
        return f"{self.kind}.{self.mode.value[0]}"

    def chair_after(self, chair: Pose2, distance: float) -> Pose2:
        """The chair's pose after it moved ``distance`` [m] from ``chair``."""
        dx, dy = self.direction
        return chair @ Pose2(dx * distance, dy * distance, 0.0)


def _mirror(s: RepositionStance) -> RepositionStance:
    """``s`` mirrored in the chair's xz plane, with the other hand."""
    x, y, z, roll, pitch, yaw = s.hand
    b = s.base_in_chair
    other = GraspMode.LEFT if s.mode is GraspMode.RIGHT else GraspMode.RIGHT
    return RepositionStance(
        s.kind,
        other,
        Pose2(b.x, -b.y, -b.yaw),
        (x, -y, z, -roll, pitch, -yaw),
        (s.direction[0], -s.direction[1]),
    )


def reposition_stances(chair: ChairGeometry) -> tuple[RepositionStance, ...]:
    """The pull and side-push stances for ``chair`` (right hand, then left hand, of each
    kind)."""
    rear, front = chair.backrest_x
    mid = 0.5 * (rear + front)
    pull = RepositionStance(
        "pull",
        GraspMode.RIGHT,
        Pose2(chair.depth / 2 + _PULL_FRONT, -_PULL_SIDE, math.pi),
        (front, 0.0, chair.height - _PULL_BELOW_TOP, 0.0, 0.0, math.pi),
        (1.0, 0.0),
    )
    side = RepositionStance(
        "side_push",
        GraspMode.RIGHT,
        Pose2(mid + _SIDE_AHEAD, chair.width / 2 + _SIDE_OUT, -math.pi / 2),
        (mid, chair.width / 2, chair.height - _SIDE_BELOW_TOP, math.pi / 2, 0.0, -math.pi / 2),
        (0.0, -1.0),
    )
    return (pull, _mirror(pull), side, _mirror(side))


def reposition_candidates(chair: Pose2, stances: tuple[RepositionStance, ...]) -> list[Candidate]:
    """One candidate per stance around a chair at ``chair``: kind ``pull`` or ``side_push``,
    ``variant`` the stance's index in ``stances``."""
    return [
        Candidate(s.label, s.mode, s.kind, chair @ s.base_in_chair, k)
        for k, s in enumerate(stances)
    ]
