"""A posture score without the paper's one-arm bias (Sec. V-C): ``clearance``.

Eq. (1) divides by a difference that vanishes or turns negative when the robot stands near a
candidate, so a nearby one-arm candidate can win against a free two-arm one.  This score is a
sum of bounded, monotonic terms instead:

    C_m = w_c exp(-d_m / sigma) + w_arm [m is one-arm] + w_t |p_m - r|

with d_m the distance from p_m to the nearest obstacle element [m], r the robot position.  A
two-arm candidate loses only when it is much more crowded than a one-arm one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.posture.base import Candidate, PostureScorer, ScoringContext
from tamp_chairs.ranges import Checked, nonnegative, positive
from tamp_chairs.registry import register

__all__ = ["ClearanceScorer", "ClearanceScorerOptions"]


@dataclass(frozen=True)
class ClearanceScorerOptions(Checked):
    """Weights of the clearance score.

    Attributes:
        clearance_weight: w_c, cost of a candidate touching an obstacle.
        clearance_scale: sigma, how fast crowding cost decays with distance [m].
        one_arm_penalty: w_arm, added cost of a one-arm candidate.
        travel_weight: w_t, cost per metre between the robot and the candidate [1/m].
    """

    clearance_weight: float = nonnegative(2.0)
    clearance_scale: float = positive(0.25)
    one_arm_penalty: float = nonnegative(0.5)
    travel_weight: float = nonnegative(0.05)


@register("posture_scorer")
class ClearanceScorer(PostureScorer[ClearanceScorerOptions]):
    """Bounded crowding cost, a fixed one-arm penalty and travel (registered as ``clearance``)."""

    name = "clearance"

    def score(self, candidates: list[Candidate], context: ScoringContext) -> NDArray[np.float64]:
        """C_m for each candidate (see the module docstring)."""
        o = self.options
        out = np.empty(len(candidates))
        for k, c in enumerate(candidates):
            p = c.pose.position
            if len(context.obstacles):
                d = float(np.min(np.linalg.norm(context.obstacles - p, axis=1)))
            else:
                d = np.inf
            out[k] = (
                o.clearance_weight * np.exp(-d / o.clearance_scale)
                + (o.one_arm_penalty if c.mode.one_arm else 0.0)
                + o.travel_weight * context.distance(k, p)
            )
        return out
