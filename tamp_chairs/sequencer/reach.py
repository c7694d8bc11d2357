"""The first checks of every stance a chair is taken from, shared by the grasp, the park and
the pull or side push: the whole-body QP reaches the hand targets, and the base's approach
from where the robot stands is planned."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence

from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import Grasp, MotionLayer, PathResult
from tamp_chairs.planning import Budget
from tamp_chairs.posture import Candidate
from tamp_chairs.sequencer.failures import RefineFailure, Stage

__all__ = ["nominal", "reached"]


def reached(
    motion: MotionLayer,
    ranked: Sequence[tuple[Candidate, float]],
    robot: Pose2,
    budget: Budget,
    failures: list[RefineFailure],
    grasp_of: Callable[[Candidate], Grasp],
    stage: Stage,
) -> Iterator[tuple[Candidate, Grasp, PathResult]]:
    """Each of the ``ranked`` candidates, best first, whose grasp (``grasp_of``) the QP
    reaches and whose approach from ``robot`` is planned, with both; a candidate that fails
    either adds its failure (of ``stage`` for the reach) to ``failures``.  Stops when the
    budget or the solve's time runs out (the caller tells by asking them)."""
    for cand, _cost in ranked:
        if budget.expired() or motion.out_of_time:
            return
        grasp = grasp_of(cand)
        if not grasp.reachable:
            failures.append(RefineFailure.of_qp(stage, grasp.joints, cand.label))
            continue
        approach = motion.paths.plan(robot, cand.pose)
        if not approach:
            failures.append(RefineFailure.of_motion(Stage.APPROACH, approach, cand.label))
            continue
        yield cand, grasp, approach


def nominal(motion: MotionLayer) -> Callable[[Candidate], Grasp]:
    """The grasp of a grasp candidate (its mode from its stance)."""
    return lambda cand: motion.grasps.grasp(cand.mode, cand.variant)
