"""One room's chair-by-chair run, shared by the sequencers that refine one chair at a time:
the plan being written, the refiner, and what became of each chair."""

from __future__ import annotations

from tamp_chairs.domain import Domain
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import Plan
from tamp_chairs.planning import Budget
from tamp_chairs.sequencer.base import ChairOutcome, ChairStatus, OrderEntry, SequenceResult
from tamp_chairs.sequencer.failures import FailureStatus, RefineFailure, Stage
from tamp_chairs.sequencer.refine import ChairRefiner, RefineOptions
from tamp_chairs.sequencer.steps import Refinement
from tamp_chairs.sequencer.writer import PlanWriter

__all__ = ["RoomRun"]

#: A chair the solve's budget ran out before.
_NOT_TRIED = RefineFailure(
    Stage.CHAIR, FailureStatus.BUDGET_EXHAUSTED, detail="before this chair was tried"
)


def _budget(failure: RefineFailure) -> RefineFailure:
    """``failure`` of a chair whose refinement the solve's budget cut short."""
    if failure.stage is Stage.CHAIR and failure.status is FailureStatus.BUDGET_EXHAUSTED:
        return failure
    return RefineFailure(Stage.CHAIR, FailureStatus.BUDGET_EXHAUSTED, children=(failure,))


def _candidates(ref: Refinement, parked: list[float] | None) -> dict[str, str]:
    """The report's candidates of a chair: grasp and stow, and the pull or side push and the
    parking spot where there was one."""
    out = {"grasp": ref.grasp.label, "stow": ref.stow.label}
    if ref.repositions:
        out["reposition"] = ", ".join(ref.repositions)
    if parked is not None:
        out["parked_at"] = ", ".join(f"{v:g}" for v in parked)
    return out


class RoomRun:
    """The plan of ``domain`` written chair by chair.

    Args:
        domain: the room.
        motion: its motion layer.
        refine: the refiner's options (re-grasps).
        dwell_s: duration of closing or opening the hands [s].
        assignment: the assignment to record in the plan, where the sequencer chose it.

    Attributes:
        todo: the chairs not yet in their slots, in the domain's order.
        plan, builder: the plan and its builder (``builder.pose``: where the robot stands).
    """

    def __init__(
        self,
        domain: Domain,
        motion: MotionLayer,
        refine: RefineOptions,
        dwell_s: float,
        assignment: dict[str, str] | None = None,
    ) -> None:
        self.domain, self.motion = domain, motion
        self.plan = Plan(
            domain=domain.name,
            seed=domain.seed,
            planner=motion.paths.planner_name,
            initial_chairs={c.id: c.pose.as_list() for c in domain.chairs},
            domain_file=domain.source,
            assignment=assignment,
        )
        self.builder = motion.builder(self.plan, domain.robot.start)
        self.refiner = ChairRefiner(motion, refine)
        self.writer = PlanWriter(motion, dwell_s)
        self.outcomes: dict[str, ChairOutcome] = {}
        self.failures: dict[str, RefineFailure] = {}
        self.order: list[OrderEntry] = []
        self.parked: dict[str, list[float]] = {}
        self.todo: list[str] = []
        for c in domain.chairs:
            if motion.room.in_slot(c.id):
                self.outcomes[c.id] = ChairOutcome(
                    c.id, domain.assignment[c.id], ChairStatus.ARRANGED, c.pose
                )
            else:
                self.todo.append(c.id)

    def attempt(
        self, chair: str, budget: Budget, predicted_s: float | None = None
    ) -> RefineFailure | None:
        """Refine ``chair`` from where the robot stands: written into the plan, or its failure
        kept for the report and returned (as the refiner gave it).  ``predicted_s`` [s]: the
        robot time a sequencer expected, for the report's order."""
        motion, builder = self.motion, self.builder
        ref = self.refiner.refine(chair, builder.pose, budget)
        if isinstance(ref, RefineFailure):
            self.failures[chair] = _budget(ref) if motion.out_of_time else ref
            return ref
        self.commit(ref, predicted_s)
        return None

    def commit(self, ref: Refinement, predicted_s: float | None = None) -> None:
        """Write the refined chair ``ref.chair`` (arranged in its slot) into the plan and
        record its outcome."""
        domain, motion, builder = self.domain, self.motion, self.builder
        chair = ref.chair
        t0 = builder.time
        self.writer.write(ref, builder)
        self.todo.remove(chair)
        slot = domain.assignment[chair]
        self.order.append(OrderEntry(chair, slot, predicted_s, builder.time - t0))
        self.outcomes[chair] = ChairOutcome(
            chair,
            slot,
            ChairStatus.ARRANGED,
            motion.room.pose(chair),
            modes=ref.modes,
            regrasps=ref.regrasps,
            fallbacks=ref.fallbacks,
            candidates=_candidates(ref, self.parked.get(chair)),
        )

    def park(self, ref: Refinement) -> None:
        """Write the parking of ``ref.chair`` (a refinement that ends at a temporary spot) into
        the plan; the chair stays to do."""
        self.writer.write(ref, self.builder)
        spot = ref.parked
        assert spot is not None
        self.parked[ref.chair] = [round(v, 3) for v in spot.as_list()]

    def result(self) -> SequenceResult:
        """The plan and every chair's outcome (those still to do failed, with their last
        failure or "not tried")."""
        for cid in self.todo:
            self.outcomes[cid] = ChairOutcome(
                cid,
                self.domain.assignment[cid],
                ChairStatus.FAILED,
                self.motion.room.pose(cid),
                failure=self.failures.get(cid, _NOT_TRIED),
            )
        chairs = {c.id: self.outcomes[c.id] for c in self.domain.chairs}
        return SequenceResult(self.plan, chairs, self.order)
