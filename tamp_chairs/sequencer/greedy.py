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
from typing import TYPE_CHECKING, Any

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import Plan, PlanBuilder
from tamp_chairs.planning import Budget, HeldChair, MotionResult
from tamp_chairs.posture import Candidate, GraspMode
from tamp_chairs.registry import register
from tamp_chairs.sequencer.base import ChairOutcome, Sequencer, SequenceResult

if TYPE_CHECKING:
    from tamp_chairs.wholebody import WholeBodyResult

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
    joints: list[list[float]] | None = None  # arm push: joint waypoints, base still
    chair_path: list[Pose2] | None = None  # arm push: the chair pose per waypoint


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
        reset = motion.reset_joints()
        names = None if motion.wholebody is None else list(motion.wholebody.robot.joint_names)
        builder = PlanBuilder(plan, domain.robot.start, joint_names=names, joints=reset)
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
            reach = motion.grasp_joints(cand.mode)
            if reach is not None and not reach:
                reasons.append(
                    f"grasp {cand.label}: whole-body QP {reach.status.value} "
                    f"(hand error {reach.pos_err_m * 1e3:.1f} mm, {reach.rot_err_rad:.3f} rad)"
                )
                continue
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
                base_end = slot @ Pose2(-motion.arm_push, 0.0, 0.0)
                push = motion.straight(body, motion.push_path(held, pre, base_end))
                if not push:
                    reasons.append(f"push into the slot: {push.message}")
                    continue
                steps.append(_Step("stow", grasp.mode, list(push.path), {"candidate": stow.label}))
                if motion.arm_push > 0:
                    arm = self._arm_push(motion, grasp.mode, base_end, slot)
                    if isinstance(arm, str):
                        reasons.append(arm)
                        continue
                    steps.append(arm)
                motion.put(cid, slot)
                return steps, stow
        return "; ".join(reasons)

    def _arm_push(
        self, motion: MotionLayer, mode: GraspMode, chair_from: Pose2, chair_to: Pose2
    ) -> _Step | str:
        """The last ``arm_push`` of a stow: arms and waist extend (QP), the chair slides from
        ``chair_from`` to ``chair_to`` under the table top, the base stands still."""
        qp = motion.stow_joints(mode)
        if qp is None or not qp:
            status = "unavailable" if qp is None else f"{qp.status.value} ({qp.message})"
            return f"stow push with the arms: whole-body QP {status}"
        n = len(qp.waypoints)
        chair_path = [chair_from.interpolate(chair_to, k / max(n - 1, 1)) for k in range(n)]
        check = motion.straight(motion.chair_body, chair_path)
        if not check:
            return f"stow push with the arms: {check.message}"
        return _Step(
            "stow",
            mode,
            info={"phase": "arm_push", **_qp_info(qp)},
            joints=[list(map(float, q)) for q in qp.waypoints],
            chair_path=chair_path,
        )

    def _commit(
        self, cid: str, ref: _Refinement, motion: MotionLayer, builder: PlanBuilder
    ) -> None:
        mode = ref.grasp.mode
        held: HeldChair = motion.held(cid, mode)
        dt = 0.1  # [s] per whole-body QP waypoint
        for step in ref.steps:
            builder.begin(step.kind, cid, mode.value, **step.info)
            if step.joints is not None:
                builder.move_joints(step.joints, dt, step.chair_path)
            else:
                builder.move(step.path)
            builder.end()
            if step.kind == "approach":
                reach = motion.grasp_joints(mode)
                builder.begin(
                    "grasp", cid, mode.value, **({} if reach is None else _qp_info(reach))
                )
                if reach is not None:
                    builder.move_joints([list(map(float, q)) for q in reach.waypoints], dt)
                builder.wait(self.options.dwell_s)
                builder.hold(cid, held.in_base)
                builder.wait(0.0)
                builder.end()
        builder.begin("release", cid, mode.value)
        builder.hold(None)
        builder.wait(self.options.dwell_s)
        reset = motion.reset_joints()
        if reset is not None and builder.joints is not None:
            q0 = builder.joints
            steps = [
                [a + (b - a) * k / 10 for a, b in zip(q0, reset, strict=True)] for k in range(11)
            ]
            builder.move_joints(steps, dt)
        builder.end()


def _fallback_info(result: MotionResult) -> dict[str, Any]:
    """Where the planner fell back to global planning, for the plan's action info."""
    at = result.stats.extra.get("fallback_at")
    return {"fallbacks_at": [at]} if at is not None else {}


def _qp_info(result: WholeBodyResult) -> dict[str, Any]:
    """Whole-body QP figures for the plan's action info."""
    return {
        "qp": {
            "status": result.status.value,
            "iterations": result.iterations,
            "pos_err_m": float(result.pos_err_m),
            "rot_err_rad": float(result.rot_err_rad),
        }
    }
