"""Sequencers that arrange one chair at a time: the naive ``greedy`` (nearest chair first, one
pass, no re-grasp) and the shared loop of chair-by-chair sequencers."""

from __future__ import annotations

import abc
import logging
from dataclasses import dataclass

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import PlanBuilder
from tamp_chairs.planning import Budget
from tamp_chairs.registry import register
from tamp_chairs.sequencer.base import (
    Sequencer,
    SequenceResult,
)
from tamp_chairs.sequencer.failures import RefineFailure
from tamp_chairs.sequencer.park import ParkSearch
from tamp_chairs.sequencer.refine import RefineOptions
from tamp_chairs.sequencer.run import RoomRun
from tamp_chairs.sequencer.steps import Refinement

__all__ = ["ChairByChair", "GreedyOptions", "GreedySequencer"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class GreedyOptions:
    """Options of the chair-by-chair sequencers.

    Attributes:
        max_passes: passes over the chairs not yet arranged (a failed chair is retried after
            the others, in another order).
        regrasp: allow re-grasps (release, reposition, grasp in another mode).
        regrasp_clearance: the re-grasp rule's clearance threshold [m].
        dwell_s: duration of closing or opening the hands [s].
        park: when a chair fails and the failure names chairs still to arrange in its way,
            carry one of them to a temporary spot and try the chair again (each chair is
            parked at most once); only with the motion option ``extra_stances`` (the paper's
            p1..p3-only configuration never parks).
        defer_after: in every pass but the last, a chair whose refinement has been refused
            this many paths is deferred to the next pass instead of trying the rest of its
            alternatives (a chair that the chairs still to arrange hem in fails only after
            every grasp, pull and stow was tried, often a minute in a large room, and takes
            a second once they are gone); a pass that only deferred chairs is followed by
            passes that defer none.  In every pass, a parking spot is given up for the next
            one once the chair it makes way for has been refused this many paths from there
            (the right spot lets it go at once).  Within that bound every path is a first
            try (``MotionProblem.first_try``): where the planner leaves one undecided, the
            chair is deferred as well (its failure may be none), and the spot given up.  A
            count of failures, not seconds, so the same room gives the same plan on any
            machine; ``None``: never deferred, every path planned in full.
    """

    max_passes: int = 1
    regrasp: bool = False
    regrasp_clearance: float = 0.25
    dwell_s: float = 1.0
    park: bool = False
    defer_after: int | None = None

    def __post_init__(self) -> None:
        if self.max_passes < 1:
            raise ValueError(f"max_passes must be >= 1, got {self.max_passes}")
        if self.defer_after is not None and self.defer_after < 1:
            raise ValueError(f"defer_after must be >= 1 or null, got {self.defer_after}")
        if self.dwell_s < 0:
            raise ValueError(f"dwell_s must be >= 0, got {self.dwell_s}")
        RefineOptions(regrasp_clearance=self.regrasp_clearance)


class ChairByChair(Sequencer):
    """The loop: choose a chair, refine it completely, commit it or defer it; repeat passes
    while they arrange something new.  Subclasses choose the next chair."""

    options: GreedyOptions

    @abc.abstractmethod
    def choose(self, remaining: list[str], motion: MotionLayer, builder: PlanBuilder) -> str:
        """The chair to refine next, out of ``remaining``."""

    def prepare(self, todo: list[str], motion: MotionLayer) -> None:
        """Called once before the first pass (for example to build a dependency graph)."""

    def plan(self, domain: Domain, motion: MotionLayer, budget: Budget) -> SequenceResult:
        """Arrange every chair of ``domain`` it can within ``budget``."""
        o = self.options
        run = RoomRun(
            domain,
            motion,
            RefineOptions(regrasp=o.regrasp, regrasp_clearance=o.regrasp_clearance),
            o.dwell_s,
        )
        parker = ParkSearch(motion) if o.park and motion.options.extra_stances else None
        defer = o.defer_after
        with motion.within(budget):  # every planner call inside gets what remains of it
            self.prepare(run.todo, motion)
            for n in range(o.max_passes):
                progress = deferred = False
                remaining = list(run.todo)
                while remaining and not motion.out_of_time:
                    cid = self.choose(remaining, motion, run.builder)
                    remaining.remove(cid)
                    with motion.effort(defer if n < o.max_passes - 1 else None):
                        failure = run.attempt(cid, budget)
                        cut = motion.paths.cut_short
                    if failure is None:
                        progress = True
                    elif cut:  # (tried again in the next pass; not parked for)
                        deferred = True
                    elif parker is not None and _park_for(
                        run, parker, cid, failure, budget, o.defer_after
                    ):
                        progress = True
                if not run.todo or not (progress or deferred):
                    break
                if not progress:
                    defer = None  # the next passes give every chair all its alternatives
        return run.result()


def _park_for(
    run: RoomRun,
    parker: ParkSearch,
    cid: str,
    failure: RefineFailure,
    budget: Budget,
    tries: int | None,
) -> bool:
    """Park one of the chairs still to arrange that ``failure`` names in the way of ``cid``
    (nearest first, each at most once in the run) so that ``cid`` is arranged; whether it
    was.  A spot is given up for the next one once ``cid``'s refinement from there has been
    refused ``tries`` paths (``None``: all its alternatives)."""
    motion = run.motion

    def then(base: Pose2) -> Refinement | RefineFailure:
        with motion.effort(tries):
            return run.refiner.refine(cid, base, budget)

    room = motion.room
    here = room.pose(cid)
    blockers = sorted(
        (b for b in failure.blocked_by if b in run.todo and b != cid and b not in run.parked),
        key=lambda b: room.pose(b).distance(here),
    )
    for b in blockers:
        if motion.out_of_time:
            break
        out = parker.park(b, run.builder.pose, list(run.todo), budget, then)
        if isinstance(out, RefineFailure):
            log.info("park %s for %s: %s", b, cid, out.line())
            continue
        park, ref = out
        log.info("parked %s at %s, out of the way of %s", b, park.parked, cid)
        run.park(park)
        run.commit(ref)
        return True
    return False


@register("sequencer")
class GreedySequencer(ChairByChair):
    """The naive order: the chair nearest to the robot first, one pass, no re-grasp
    (``greedy``; a baseline for the ``graph`` sequencer)."""

    name = "greedy"
    Options = GreedyOptions

    def choose(self, remaining: list[str], motion: MotionLayer, builder: PlanBuilder) -> str:
        """The chair nearest to the base."""
        return min(remaining, key=lambda c: motion.room.pose(c).distance(builder.pose))
