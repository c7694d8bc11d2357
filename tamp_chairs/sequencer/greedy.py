"""Sequencers that arrange one chair at a time: the naive ``greedy`` (nearest chair first, one
pass, no re-grasp) and the shared loop of chair-by-chair sequencers."""

from __future__ import annotations

import abc
from dataclasses import dataclass

from tamp_chairs.domain import Domain
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import PlanBuilder
from tamp_chairs.planning import Budget
from tamp_chairs.registry import register
from tamp_chairs.sequencer.base import (
    Sequencer,
    SequenceResult,
)
from tamp_chairs.sequencer.refine import RefineOptions
from tamp_chairs.sequencer.run import RoomRun

__all__ = ["ChairByChair", "GreedyOptions", "GreedySequencer"]


@dataclass(frozen=True)
class GreedyOptions:
    """Options of the chair-by-chair sequencers.

    Attributes:
        max_passes: passes over the chairs not yet arranged (a failed chair is retried after
            the others, in another order).
        regrasp: allow re-grasps (release, reposition, grasp in another mode).
        regrasp_clearance: the re-grasp rule's clearance threshold [m].
        dwell_s: duration of closing or opening the hands [s].
    """

    max_passes: int = 1
    regrasp: bool = False
    regrasp_clearance: float = 0.25
    dwell_s: float = 1.0

    def __post_init__(self) -> None:
        if self.max_passes < 1:
            raise ValueError(f"max_passes must be >= 1, got {self.max_passes}")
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
        with motion.within(budget):  # every planner call inside gets what remains of it
            self.prepare(run.todo, motion)
            for _ in range(o.max_passes):
                progress = False
                remaining = list(run.todo)
                while remaining and not motion.out_of_time:
                    cid = self.choose(remaining, motion, run.builder)
                    remaining.remove(cid)
                    if run.attempt(cid, budget) is None:
                        progress = True
                if not run.todo or not progress:
                    break
        return run.result()


@register("sequencer")
class GreedySequencer(ChairByChair):
    """The naive order: the chair nearest to the robot first, one pass, no re-grasp
    (``greedy``; a baseline for the ``graph`` sequencer)."""

    name = "greedy"
    Options = GreedyOptions

    def choose(self, remaining: list[str], motion: MotionLayer, builder: PlanBuilder) -> str:
        """The chair nearest to the base."""
        return min(remaining, key=lambda c: motion.room.pose(c).distance(builder.pose))
