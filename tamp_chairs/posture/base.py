"""Posture candidates and the posture-scorer contract (Sec. IV-B).

:class:`GraspMode` lives in :mod:`tamp_chairs.robot.modes`; it is re-exported here.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.geometry import Pose2
from tamp_chairs.plugin import OptionsT, Plugin
from tamp_chairs.robot.modes import GraspMode

__all__ = ["Candidate", "GraspMode", "PostureScorer", "ScoringContext"]


@dataclass(frozen=True)
class Candidate:
    """A candidate base pose ``p_m``: its ``label`` (p1, p2, p3), the grasp ``mode`` it implies,
    its ``kind`` (``grasp`` relative to a chair, ``stow`` relative to a slot), the base
    ``pose`` in the world and the stance ``variant`` of the mode (0: the nominal p1..p3; k: the
    robot's k-th extra stance, see :class:`CandidateOffsets`)."""

    label: str
    mode: GraspMode
    kind: str
    pose: Pose2
    variant: int = 0


@dataclass(frozen=True)
class ScoringContext:
    """What a scorer may look at: the obstacle element positions ``(M, 2)`` [m] (without the
    chair being handled), the robot's current base position ``(2,)`` [m] and, where the room's
    map gave them, the travel distances [m] from the robot to each candidate round the
    obstacles (``travel``, in the order of the candidates)."""

    obstacles: NDArray[np.float64]
    robot_position: NDArray[np.float64]
    travel: tuple[float, ...] | None = None

    def distance(self, k: int, position: NDArray[np.float64]) -> float:
        """How far [m] the robot travels to candidate ``k`` at ``position``: round the
        obstacles when known, else the straight line."""
        if self.travel is not None:
            return self.travel[k]
        return float(np.linalg.norm(position - self.robot_position))


class PostureScorer(Plugin[OptionsT], abc.ABC):
    """A posture-scorer plugin (role ``posture_scorer``): lower cost is better."""

    @abc.abstractmethod
    def score(self, candidates: list[Candidate], context: ScoringContext) -> NDArray[np.float64]:
        """One cost per candidate, ``(len(candidates),)``; the smallest wins."""
