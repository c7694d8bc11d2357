"""The first sequencer: one chair at a time, nearest first, each refined as a whole.

Per chair: approach (base to the best reachable grasp candidate), grasp, transport (robot and
chair to the stow candidate of the same grasp mode), for a one-arm stow a turn of the chair
toward the table, the push into the slot, release.  A chair is refined completely before any
of it enters the plan, so a failure leaves the plan and the room as they were; candidates are
tried in score order.  Chairs that fail are retried after the others (another order) until a
pass arranges nothing new.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import Plan, PlanBuilder
from tamp_chairs.planning import Budget, HeldChair, MotionResult
from tamp_chairs.posture import Candidate, GraspMode
from tamp_chairs.registry import register
from tamp_chairs.sequencer.base import ChairOutcome, Sequencer, SequenceResult

__all__ = ["GreedyOptions", "GreedySequencer"]


@dataclass(frozen=True)
class GreedyOptions:
    """Options of the greedy sequencer.

    Attributes:
        max_passes: passes over the chairs not yet arranged.
        dwell_s: duration of a grasp or a release [s].
    """

    max_passes: int = 3
    dwell_s: float = 1.0

    def __post_init__(self) -> None:
        if self.max_passes < 1 or not self.dwell_s >= 0:
            raise ValueError("max_passes must be >= 1 and dwell_s >= 0")


@dataclass
class _Step:
    kind: str
    mode: GraspMode
    path: list[Pose2] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)


@dataclass
class _Refinement:
    steps: list[_Step]
    grasp: Candidate
    stow: Candidate

    @property
    def fallbacks(self) -> int:
        return sum(len(s.info.get("fallbacks_at", [])) for s in self.steps)


@register("sequencer")
class GreedySequencer(Sequencer):
    """Nearest chair first, candidates in score order, failed chairs retried (``greedy``)."""

    name = "greedy"
    Options = GreedyOptions
    options: GreedyOptions

    def plan(self, domain: Domain, motion: MotionLayer, budget: Budget) -> SequenceResult:
        """Arrange every chair of ``domain`` it can; see the module docstring."""
        plan = Plan(
            domain=domain.name,
            seed=domain.seed,
            planner=motion.planner.name,
            initial_chairs={c.id: c.pose.as_list() for c in domain.chairs},
            domain_file=domain.source,
        )
        builder = PlanBuilder(plan, domain.robot.start)
        outcomes: dict[str, ChairOutcome] = {}
        todo = []
        for c in domain.chairs:
            if motion.in_slot(c.id):
                outcomes[c.id] = ChairOutcome(
                    c.id, domain.assignment[c.id], "arranged", c.pose, candidates={}
                )
            else:
                todo.append(c.id)
        reasons: dict[str, str] = {}
        for _ in range(self.options.max_passes):
            progress = False
            remaining = list(todo)
            while remaining and not budget.expired():
                cid = min(remaining, key=lambda c: motion.chair_poses[c].distance(builder.pose))
                remaining.remove(cid)
                t0 = time.perf_counter()
                ref = self._refine(cid, motion, builder.pose)
                motion.timings["sequencing"] += time.perf_counter() - t0
                if isinstance(ref, str):
                    reasons[cid] = ref
                    continue
                self._commit(cid, ref, motion, builder)
                todo.remove(cid)
                progress = True
                outcomes[cid] = ChairOutcome(
                    cid,
                    domain.assignment[cid],
                    "arranged",
                    motion.chair_poses[cid],
                    modes=[ref.grasp.mode.value],
                    fallbacks=ref.fallbacks,
                    candidates={"grasp": ref.grasp.label, "stow": ref.stow.label},
                )
            if not todo or not progress:
                break
        for cid in todo:
            why = reasons.get(cid, "planning budget exhausted before this chair was tried")
            outcomes[cid] = ChairOutcome(
                cid, domain.assignment[cid], "failed", motion.chair_poses[cid], reason=why
            )
        ordered = {c.id: outcomes[c.id] for c in domain.chairs}
        return SequenceResult(plan, ordered)

    # -- one chair -----------------------------------------------------------------------------
    def _refine(self, cid: str, motion: MotionLayer, robot: Pose2) -> _Refinement | str:
        """All steps for chair ``cid``, or the reason it cannot be arranged."""
        grasps = motion.grasp_selection(cid, robot)
        if not grasps.ranked:
            return f"no collision-free grasp candidate ({grasps.reason()})"
        reasons: list[str] = []
        for cand, _cost in grasps.ranked:
            approach = motion.plan(robot, cand.pose)
            if not approach:
                reasons.append(
                    f"approach to {cand.label}: {approach.status.value} ({approach.message})"
                )
                continue
            start_pose = motion.chair_poses[cid]
            motion.lift(cid)
            try:
                rest = self._stow(cid, cand, motion)
            except BaseException:
                motion.put(cid, start_pose)
                raise
            if isinstance(rest, str):
                motion.put(cid, start_pose)
                reasons.append(f"grasp {cand.label}: {rest}")
                continue
            steps, stow = rest
            first = _Step(
                "approach",
                cand.mode,
                list(approach.path),
                {"candidate": cand.label, **_fallback_info(approach)},
            )
            return _Refinement([first, *steps], cand, stow)
        return "; ".join(reasons)

    def _stow(
        self, cid: str, grasp: Candidate, motion: MotionLayer
    ) -> tuple[list[_Step], Candidate] | str:
        """Transport, (turn,) push for the lifted chair ``cid`` grasped at ``grasp``."""
        held = motion.held(cid, grasp.mode)
        stows = motion.stow_selection(cid, grasp.pose)
        same = [c for c, _ in stows.ranked if c.mode is grasp.mode]
        if not same:
            why = stows.reason() or "only other grasp modes are feasible"
            return f"no stow candidate for {grasp.mode.value} ({why})"
        slot = motion.domain.slot_of(cid).pose
        pre = motion.pre_slot(cid)
        body = motion.carried_body(grasp.mode)
        reasons = []
        for stow in same:
            turns = [0.0] if not grasp.mode.one_arm else [math.pi / 2, -math.pi / 2, 0.0]
            for turn in turns:
                chair_goal = pre @ Pose2(0.0, 0.0, turn)
                transport = motion.plan(grasp.pose, held.base_for(chair_goal), held)
                if not transport:
                    reasons.append(
                        f"transport to {stow.label}: {transport.status.value} ({transport.message})"
                    )
                    continue
                steps = [
                    _Step(
                        "transport",
                        grasp.mode,
                        list(transport.path),
                        {"candidate": stow.label, **_fallback_info(transport)},
                    )
                ]
                if turn != 0.0:
                    turned = motion.straight(body, motion.turn_path(held, chair_goal, pre))
                    if not turned:
                        reasons.append(f"turn at {stow.label}: {turned.message}")
                        continue
                    steps.append(_Step("rotate", grasp.mode, list(turned.path)))
                push = motion.straight(body, motion.push_path(held, pre, slot))
                if not push:
                    reasons.append(f"push into the slot: {push.message}")
                    continue
                steps.append(_Step("stow", grasp.mode, list(push.path), {"candidate": stow.label}))
                motion.put(cid, slot)
                return steps, stow
        return "; ".join(reasons)

    def _commit(
        self, cid: str, ref: _Refinement, motion: MotionLayer, builder: PlanBuilder
    ) -> None:
        mode = ref.grasp.mode
        held: HeldChair = motion.held(cid, mode)
        for step in ref.steps:
            builder.move(step.kind, cid, mode.value, step.path, **step.info)
            if step.kind == "approach":
                builder.dwell(
                    "grasp",
                    cid,
                    mode.value,
                    self.options.dwell_s,
                    held=cid,
                    held_in_base=held.in_base,
                )
        builder.dwell("release", cid, mode.value, self.options.dwell_s, held=None)


def _fallback_info(result: MotionResult) -> dict[str, Any]:
    """Where the planner fell back to global planning, for the plan's action info."""
    at = result.stats.extra.get("fallback_at")
    return {"fallbacks_at": [at]} if at is not None else {}
