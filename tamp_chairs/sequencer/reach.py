"""The checks of every stance a chair is taken from, shared by the grasp, the park and the
pull or side push: the whole-body QP reaches the hand targets, and the base's approach from
where the robot stands is planned (first, or after the work from the stance was found)."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import TypeVar

from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import Grasp, Lift, MotionLayer, PathResult
from tamp_chairs.planning import Budget
from tamp_chairs.posture import Candidate
from tamp_chairs.sequencer.failures import RefineFailure, Stage

_W = TypeVar("_W")

__all__ = ["from_stance", "nominal", "reachable", "reached"]


def reachable(
    motion: MotionLayer,
    ranked: Sequence[tuple[Candidate, float]],
    budget: Budget,
    failures: list[RefineFailure],
    grasp_of: Callable[[Candidate], Grasp],
    stage: Stage,
) -> Iterator[tuple[Candidate, Grasp]]:
    """Each of the ``ranked`` candidates, best first, whose grasp (``grasp_of``) the QP
    reaches, with it; a candidate it does not reach adds its failure (of ``stage``) to
    ``failures``.  Stops when the budget or the solve's time runs out (the caller tells by
    asking them)."""
    for cand, _cost in ranked:
        if budget.expired() or motion.out_of_time:
            return
        grasp = grasp_of(cand)
        if not grasp.reachable:
            failures.append(RefineFailure.of_qp(stage, grasp.joints, cand.label))
            continue
        yield cand, grasp


def reached(
    motion: MotionLayer,
    ranked: Sequence[tuple[Candidate, float]],
    robot: Pose2,
    budget: Budget,
    failures: list[RefineFailure],
    grasp_of: Callable[[Candidate], Grasp],
    stage: Stage,
) -> Iterator[tuple[Candidate, Grasp, PathResult]]:
    """The :func:`reachable` candidates whose approach from ``robot`` is planned, with it; a
    candidate whose approach fails adds that failure to ``failures``."""
    for cand, grasp in reachable(motion, ranked, budget, failures, grasp_of, stage):
        approach = motion.paths.plan(robot, cand.pose)
        if not approach:
            failures.append(RefineFailure.of_motion(Stage.APPROACH, approach, cand.label))
            continue
        yield cand, grasp, approach


def from_stance(
    motion: MotionLayer,
    chair: str,
    robot: Pose2,
    cand: Candidate,
    failures: list[RefineFailure],
    work: Callable[[Lift], _W | RefineFailure],
) -> tuple[_W, PathResult] | None:
    """``work`` from ``cand``'s stance, with ``chair`` lifted, and the approach from ``robot``
    to the stance; ``None`` where either fails, which adds that failure to ``failures`` (the
    room as it was).

    Where the robot's cost-to-go field reaches the stance, the approach is planned last, once
    the work was found, with the chair where it stood (most candidates that fail, fail in the
    work, and their approaches are never planned); elsewhere first (it may well fail, and
    the work is not tried then)."""
    approach = None
    if not motion.posture.reaches(robot, cand.pose):
        approach = motion.paths.plan(robot, cand.pose)
        if not approach:
            failures.append(RefineFailure.of_motion(Stage.APPROACH, approach, cand.label))
            return None
    with motion.room.lifted(chair) as lift:
        out = work(lift)
        if isinstance(out, RefineFailure):
            failures.append(out)
            return None
        if approach is None:
            with lift.let_go(lift.start):
                approach = motion.paths.plan(robot, cand.pose)
            if not approach:
                lift.set_down(lift.start)
                failures.append(RefineFailure.of_motion(Stage.APPROACH, approach, cand.label))
                return None
    return out, approach


def nominal(motion: MotionLayer) -> Callable[[Candidate], Grasp]:
    """The grasp of a grasp candidate (its mode from its stance)."""
    return lambda cand: motion.grasps.grasp(cand.mode, cand.variant)
