"""The paper's posture score, Eq. (1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.posture.base import Candidate, GraspMode, PostureScorer, ScoringContext
from tamp_chairs.ranges import Checked, nonnegative, positive
from tamp_chairs.registry import register

__all__ = ["PaperScorer", "PaperScorerOptions", "paper_score"]


def paper_score(
    candidate: NDArray[np.float64],
    obstacles: NDArray[np.float64],
    robot: NDArray[np.float64],
    weight: float,
    travel: float | None = None,
) -> float:
    """Eq. (1): ``P_m = sum_a 1 / (|p_m - o_a| - w_m / |p_m - r|)``.

    Args:
        candidate: candidate position p_m [m], ``(2,)``.
        obstacles: obstacle positions o_a [m], ``(A, 2)``.
        robot: current robot position r [m], ``(2,)``.
        weight: w_m [m^2].
        travel: the robot's travel distance to the candidate round the obstacles [m], which
            stands for ``|p_m - r|`` when given (the distance the robot really covers).

    Taken literally: the denominator can reach zero or turn negative when the robot stands near
    a candidate, which then wins with a negative score (the one-arm bias of Sec. V-C).  An exact
    zero denominator gives ``-inf`` (the candidate wins), never a division error.
    """
    if len(obstacles) == 0:
        return 0.0
    d_obs = np.linalg.norm(obstacles - candidate, axis=1)
    d_rob = max(float(np.linalg.norm(candidate - robot)) if travel is None else travel, 1e-9)
    denom = d_obs - weight / d_rob
    with np.errstate(divide="ignore"):
        terms = np.where(denom == 0.0, -np.inf, 1.0 / np.where(denom == 0.0, 1.0, denom))
    return float(np.sum(terms))


@dataclass(frozen=True)
class PaperScorerOptions(Checked):
    """Weights w_m of Eq. (1) [m^2] and the radius [m] within which obstacle elements count.

    Read literally, a larger w_m lowers the denominator and raises P_m while it is positive, so
    the two-arm candidate gets the smaller weight to be favoured, as the paper intends.
    """

    w_two_arm: float = nonnegative(0.05)
    w_one_arm: float = nonnegative(0.15)
    influence_radius: float = positive(1.5)

    def weight(self, mode: GraspMode) -> float:
        """w_m for a candidate of ``mode``."""
        return self.w_one_arm if mode.one_arm else self.w_two_arm


@register("posture_scorer")
class PaperScorer(PostureScorer[PaperScorerOptions]):
    """Eq. (1) exactly as printed, over the obstacle elements within ``influence_radius``."""

    name = "paper"

    def score(self, candidates: list[Candidate], context: ScoringContext) -> NDArray[np.float64]:
        """Eq. (1) for each candidate."""
        out = np.empty(len(candidates))
        r2 = self.options.influence_radius**2
        for k, c in enumerate(candidates):
            p = c.pose.position
            near = context.obstacles[np.sum((context.obstacles - p) ** 2, axis=1) <= r2]
            travel = None if context.travel is None else context.distance(k, p)
            out[k] = paper_score(
                p, near, context.robot_position, self.options.weight(c.mode), travel
            )
        return out
