"""Sequencers that arrange one chair at a time: the naive ``greedy`` (nearest chair first, one
pass, no re-grasp) and the shared loop of chair-by-chair sequencers."""

from __future__ import annotations

import abc
from dataclasses import dataclass

from tamp_chairs.domain import Domain
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import Plan, PlanBuilder
from tamp_chairs.planning import Budget
from tamp_chairs.registry import register
from tamp_chairs.sequencer.base import (
    ChairOutcome,
    ChairStatus,
    OrderEntry,
    Sequencer,
    SequenceResult,
)
from tamp_chairs.sequencer.failures import FailureStatus, RefineFailure, Stage
from tamp_chairs.sequencer.refine import ChairRefiner, RefineOptions
from tamp_chairs.sequencer.writer import PlanWriter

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
        plan = Plan(
            domain=domain.name,
            seed=domain.seed,
            planner=motion.paths.planner_name,
            initial_chairs={c.id: c.pose.as_list() for c in domain.chairs},
            domain_file=domain.source,
        )
        builder = motion.builder(plan, domain.robot.start)
        refiner = ChairRefiner(
            motion,
            RefineOptions(
                regrasp=self.options.regrasp, regrasp_clearance=self.options.regrasp_clearance
            ),
        )
        writer = PlanWriter(motion, self.options.dwell_s)
        outcomes: dict[str, ChairOutcome] = {}
        todo = []
        arranged = ChairStatus.ARRANGED
        for c in domain.chairs:
            if motion.room.in_slot(c.id):
                outcomes[c.id] = ChairOutcome(c.id, domain.assignment[c.id], arranged, c.pose)
            else:
                todo.append(c.id)
        failures: dict[str, RefineFailure] = {}
        order: list[OrderEntry] = []
        with motion.within(budget):  # every planner call inside gets what remains of it
            self.prepare(todo, motion)
            for _ in range(self.options.max_passes):
                progress = False
                remaining = list(todo)
                while remaining and not motion.out_of_time:
                    cid = self.choose(remaining, motion, builder)
                    remaining.remove(cid)
                    t0 = builder.time
                    ref = refiner.refine(cid, builder.pose, budget)
                    if isinstance(ref, RefineFailure):
                        failures[cid] = _budget(ref) if motion.out_of_time else ref
                        continue
                    writer.write(ref, builder)
                    todo.remove(cid)
                    progress = True
                    order.append(OrderEntry(cid, domain.assignment[cid], None, builder.time - t0))
                    outcomes[cid] = ChairOutcome(
                        cid,
                        domain.assignment[cid],
                        arranged,
                        motion.room.pose(cid),
                        modes=ref.modes,
                        regrasps=ref.regrasps,
                        fallbacks=ref.fallbacks,
                        candidates={"grasp": ref.grasp.label, "stow": ref.stow.label},
                    )
                if not todo or not progress:
                    break
        for cid in todo:
            outcomes[cid] = ChairOutcome(
                cid,
                domain.assignment[cid],
                ChairStatus.FAILED,
                motion.room.pose(cid),
                failure=failures.get(cid, _NOT_TRIED),
            )
        return SequenceResult(plan, {c.id: outcomes[c.id] for c in domain.chairs}, order)


#: A chair the solve's budget ran out before.
_NOT_TRIED = RefineFailure(
    Stage.CHAIR, FailureStatus.BUDGET_EXHAUSTED, detail="before this chair was tried"
)


def _budget(failure: RefineFailure) -> RefineFailure:
    """``failure`` of a chair whose refinement the solve's budget cut short."""
    if failure.stage is Stage.CHAIR and failure.status is FailureStatus.BUDGET_EXHAUSTED:
        return failure
    return RefineFailure(Stage.CHAIR, FailureStatus.BUDGET_EXHAUSTED, children=(failure,))


@register("sequencer")
class GreedySequencer(ChairByChair):
    """The naive order: the chair nearest to the robot first, one pass, no re-grasp
    (``greedy``; a baseline for the ``graph`` sequencer)."""

    name = "greedy"
    Options = GreedyOptions

    def choose(self, remaining: list[str], motion: MotionLayer, builder: PlanBuilder) -> str:
        """The chair nearest to the base."""
        return min(remaining, key=lambda c: motion.room.pose(c).distance(builder.pose))
