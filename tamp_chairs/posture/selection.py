"""Posture selection: exclude colliding candidates, score the rest, lowest first; and the
re-grasp rule (one arm -> two arms once the clearance allows)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.posture.base import Candidate, GraspMode, PostureScorer, ScoringContext
from tamp_chairs.posture.candidates import CandidateOffsets

__all__ = [
    "Exclusion",
    "RegraspDecision",
    "Selection",
    "Travel",
    "regrasp_decision",
    "select_candidates",
]


@dataclass(frozen=True)
class Exclusion:
    """A candidate left out of a selection: it reaches ``outside_room``, its body collides
    with the ``blocking`` obstacles (their ids, sorted), or it is ``unreachable`` from the
    robot (``blocking`` then names the obstacles that close it off)."""

    candidate: Candidate
    outside_room: bool = False
    blocking: tuple[str, ...] = ()
    unreachable: bool = False


#: The travel of the robot to a candidate: its distance [m] round the obstacles, or the
#: obstacles that close the candidate off when it is proven unreachable.
Travel = Callable[[Candidate], "float | tuple[str, ...]"]


@dataclass(frozen=True)
class Selection:
    """The outcome of posture selection: ``ranked`` feasible candidates with their costs, best
    first, and the ``excluded`` candidates with why."""

    ranked: tuple[tuple[Candidate, float], ...]
    excluded: tuple[Exclusion, ...]


def select_candidates(
    candidates: Sequence[Candidate],
    world: World,
    bodies: dict[GraspMode, Body],
    scorer: PostureScorer,
    robot_position: np.ndarray,
    exclude_obstacles: Sequence[str] = (),
    travel: Travel | None = None,
) -> Selection:
    """Rank ``candidates`` with ``scorer`` after dropping those whose body collides.

    Args:
        candidates: p1..p3 (grasp or stow).
        world: obstacles; collision through coal.
        bodies: the body to test per mode (the robot alone for grasping; the robot with the
            chair attached for stowing).
        scorer: Eq. (1) or another plugin.
        robot_position: current base position r [m].
        exclude_obstacles: obstacles that are not obstacles for the score (the chair itself).
        travel: the robot's travel to each free candidate round the obstacles (the room's
            cost-to-go field): candidates proven unreachable are excluded without asking any
            planner, and the scorer gets the others' travel distances.
    """
    feasible: list[Candidate] = []
    excluded: list[Exclusion] = []
    distances: list[float] = []
    for c in candidates:
        body = bodies[c.mode]
        if not world.bounds_contain(body, c.pose):
            excluded.append(Exclusion(c, outside_room=True))
            continue
        hits = world.collision.collisions(body, c.pose)
        if hits:
            excluded.append(Exclusion(c, blocking=hits))
            continue
        if travel is not None:
            way = travel(c)
            if isinstance(way, tuple):
                excluded.append(Exclusion(c, blocking=way, unreachable=True))
                continue
            distances.append(way)
        feasible.append(c)
    if not feasible:
        return Selection((), tuple(excluded))
    elements = world.elements().without(exclude_obstacles).points
    context = ScoringContext(
        elements, np.asarray(robot_position, float), tuple(distances) if travel else None
    )
    costs = scorer.score(feasible, context)
    order = np.argsort(costs, kind="stable")
    ranked = tuple((feasible[i], float(costs[i])) for i in order)
    return Selection(ranked, tuple(excluded))


@dataclass(frozen=True)
class RegraspDecision:
    """Whether to change from a one-arm to a two-arm grasp now: ``regrasp``, the target
    ``mode``, the measured ``clearance`` [m] of the robot and chair, and the base pose for the
    two-arm grasp."""

    regrasp: bool
    mode: GraspMode
    clearance: float
    two_arm_base: Pose2 | None


def regrasp_decision(
    world: World,
    mode: GraspMode,
    chair: Pose2,
    robot: Body,
    chair_body: Body,
    offsets: CandidateOffsets,
    clearance_threshold: float,
) -> RegraspDecision:
    """The paper's re-grasp rule (Sec. IV-B): while pushing with one hand, if the clearance to
    every obstacle exceeds ``clearance_threshold`` [m], change to a two-hand grasp.

    The clearance is that of the chair and of the robot at its two-arm pose behind the chair
    (where it would stand after the re-grasp); both must exceed the threshold.
    """
    if not mode.one_arm:
        return RegraspDecision(False, mode, float("inf"), None)
    two_arm_base = chair @ offsets.base_in_chair(GraspMode.TWO_ARM)
    clear = min(
        world.collision.clearance(chair_body, chair),
        world.collision.clearance(robot, two_arm_base),
    )
    ok = clear > clearance_threshold and world.bounds_contain(robot, two_arm_base)
    return RegraspDecision(ok, GraspMode.TWO_ARM if ok else mode, clear, two_arm_base)
