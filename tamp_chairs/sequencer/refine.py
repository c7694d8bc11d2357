"""Refinement of one chair into motions, shared by the sequencers.

For a chair: approach (base to a reachable grasp candidate), grasp (the whole-body QP reach),
transport, optionally a re-grasp where the clearance allows (release, reposition, grasp in the
other mode), transport on, for a one-arm stow a turn of the chair toward the table, the push
into the slot (the base, then the arms and waist), release.  A chair is refined completely, and
its symbolic action sequence checked, before any of it enters a plan, so a failure leaves the
plan and the room as they were.  Candidates and mode sequences are tried in preference order
(backtracking over grasp candidate x mode sequence x stow candidate x turn direction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import BUDGET_EXHAUSTED, Lift, MotionLayer
from tamp_chairs.plan import PlanBuilder
from tamp_chairs.planning import Budget, MotionResult
from tamp_chairs.posture import Candidate, GraspMode
from tamp_chairs.sequencer.symbolic import SymbolicAction, SymbolicState, mode_sequences

if TYPE_CHECKING:
    from tamp_chairs.wholebody import WholeBodyResult

__all__ = ["BUDGET_EXHAUSTED", "ChairRefiner", "RefineOptions", "Refinement", "Step"]

_QP_DT = 0.1  # [s] per whole-body QP waypoint (stretched where a joint would be too fast)


@dataclass(frozen=True)
class RefineOptions:
    """How a chair is refined.

    Attributes:
        regrasp: allow re-grasps (release, reposition, grasp in another mode).
        regrasp_clearance: the re-grasp rule's clearance threshold [m] (Sec. IV-B).
        regrasp_spacing: distance between re-grasp points tried along the transport [m].
        max_regrasp_points: how many re-grasp points to try per chair and mode switch.
        dwell_s: duration of closing or opening the hands [s].
    """

    regrasp: bool = True
    regrasp_clearance: float = 0.25
    regrasp_spacing: float = 0.30
    max_regrasp_points: int = 6
    dwell_s: float = 1.0

    def __post_init__(self) -> None:
        if self.regrasp_clearance < 0 or not self.regrasp_spacing > 0:
            raise ValueError("regrasp_clearance must be >= 0 and regrasp_spacing > 0")
        if self.max_regrasp_points < 1 or self.dwell_s < 0:
            raise ValueError("max_regrasp_points must be >= 1 and dwell_s >= 0")


@dataclass
class Step:
    """One refined action: ``kind``, the grasp ``mode`` and stance ``variant`` it is done in,
    the base ``path``, plan ``info``, and for joint-only motions the ``joints`` waypoints (with
    the ``chair_path`` the arms push the chair along)."""

    kind: str
    mode: GraspMode
    path: list[Pose2] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)
    joints: list[list[float]] | None = None
    chair_path: list[Pose2] | None = None
    from_mode: GraspMode | None = None
    variant: int = 0


@dataclass
class Refinement:
    """The steps of one chair, with the grasp and stow candidates used."""

    chair: str
    steps: list[Step]
    grasp: Candidate
    stow: Candidate

    @property
    def fallbacks(self) -> int:
        """Global-planner fallbacks in the steps."""
        return sum(len(s.info.get("fallbacks_at", [])) for s in self.steps)

    @property
    def modes(self) -> list[str]:
        """Grasp modes in the order they were used."""
        out = [self.grasp.mode.value]
        out += [s.mode.value for s in self.steps if s.kind == "regrasp"]
        return out

    @property
    def regrasps(self) -> int:
        """Number of re-grasps."""
        return sum(1 for s in self.steps if s.kind == "regrasp")

    def symbolic(self) -> list[SymbolicAction]:
        """The symbolic action sequence of the steps."""
        out: list[SymbolicAction] = []
        for s in self.steps:
            if s.kind == "approach":
                out += [
                    SymbolicAction("approach", self.chair),
                    SymbolicAction("grasp", self.chair, s.mode, variant=s.variant),
                ]
            elif s.kind == "regrasp":
                out.append(
                    SymbolicAction("regrasp", self.chair, s.mode, s.from_mode, variant=s.variant)
                )
            elif s.kind == "stow" and s.info.get("phase") == "arm_push":
                continue
            else:
                out.append(SymbolicAction(s.kind, self.chair, s.mode, variant=s.variant))
        out.append(SymbolicAction("release", self.chair))
        return out


class ChairRefiner:
    """Refines chairs with a :class:`MotionLayer` and writes them into a plan."""

    def __init__(self, motion: MotionLayer, options: RefineOptions | None = None) -> None:
        self.motion = motion
        self.options = options or RefineOptions()

    # -- refinement ----------------------------------------------------------------------------
    def refine(self, cid: str, robot: Pose2, budget: Budget) -> Refinement | str:
        """All steps for chair ``cid`` from base pose ``robot``, or why it cannot be arranged."""
        with self.motion.timings.timed("sequencing"):
            return self._refine(cid, robot, budget)

    def _refine(self, cid: str, robot: Pose2, budget: Budget) -> Refinement | str:
        m = self.motion
        grasps = m.posture.grasp_selection(cid, robot)
        if not grasps.ranked:
            return f"no collision-free grasp candidate ({grasps.reason()})"
        reasons: list[str] = []
        for cand, _cost in grasps.ranked:
            if budget.expired() or m.out_of_time:
                return BUDGET_EXHAUSTED
            reach = m.grasps.grasp(cand.mode, cand.variant).joints
            if reach is not None and not reach:
                reasons.append(
                    f"grasp {cand.label}: whole-body QP {reach.status.value} "
                    f"(hand error {reach.pos_err_m * 1e3:.1f} mm, {reach.rot_err_rad:.3f} rad)"
                )
                continue
            approach = m.paths.plan(robot, cand.pose)
            if not approach:
                reasons.append(
                    f"approach to {cand.label}: {approach.status.value} ({approach.message})"
                )
                continue
            with m.room.lifted(cid) as lift:
                rest = self._carry_any(lift, cand)
            if isinstance(rest, str):
                reasons.append(f"grasp {cand.label}: {rest}")
                continue
            steps, stow = rest
            first = Step(
                "approach",
                cand.mode,
                list(approach.path),
                {"candidate": cand.label, **_fallback_info(approach)},
                variant=cand.variant,
            )
            ref = Refinement(cid, [first, *steps], cand, stow)
            SymbolicState().run(ref.symbolic())  # raises on an inconsistent sequence
            return ref
        return "; ".join(reasons)

    def _carry_any(self, lift: Lift, grasp: Candidate) -> tuple[list[Step], Candidate] | str:
        """Try the mode sequences from ``grasp.mode`` in preference order for the lifted chair.
        A chair taken from an extra stance is re-grasped before the stow (into p1..p3 of any
        mode)."""
        seqs = mode_sequences(grasp.mode) if self.options.regrasp else [[grasp.mode]]
        if grasp.variant:
            if not self.options.regrasp:
                return "an extra stance needs a re-grasp before the stow (regrasp is off)"
            seqs = [seq if len(seq) > 1 else seq * 2 for seq in seqs]
        reasons = []
        for seq in seqs:
            if self.motion.out_of_time:
                return BUDGET_EXHAUSTED
            if len(seq) == 1:
                out = self._stow_from(lift, seq[0], grasp.pose)
            else:
                out = self._carry_with_regrasp(lift, seq[0], seq[1], grasp.pose, grasp.variant)
            if not isinstance(out, str):
                return out
            reasons.append(" -> ".join(m.value for m in seq) + ": " + out)
        return "; ".join(reasons)

    def _stow_from(
        self, lift: Lift, mode: GraspMode, base: Pose2
    ) -> tuple[list[Step], Candidate] | str:
        """Transport, (turn,) push for the lifted chair held in ``mode`` at ``base``; on
        success the chair is set down in its slot when the lift ends."""
        m, cid = self.motion, lift.chair
        grasp = m.grasps.grasp(mode)
        held = m.bodies.held(cid, grasp)
        stows = m.posture.stow_selection(cid, base)
        same = [c for c, _ in stows.ranked if c.mode is mode]
        if not same:
            why = stows.reason() or "only other grasp modes are feasible"
            return f"no stow candidate for {mode.value} ({why})"
        slot = m.room.slot(cid)
        pre = m.room.pre_slot(cid)
        reasons = []
        for stow in same:
            turns = [math.pi / 2, -math.pi / 2, 0.0] if mode.one_arm else [0.0]
            for turn in turns:
                if m.out_of_time:
                    return BUDGET_EXHAUSTED
                chair_goal = pre @ Pose2(0.0, 0.0, turn)
                transport = m.paths.plan(base, held.base_for(chair_goal), held)
                if not transport:
                    reasons.append(
                        f"transport to {stow.label}: {transport.status.value} ({transport.message})"
                    )
                    continue
                steps = [
                    Step(
                        "transport",
                        mode,
                        list(transport.path),
                        {"candidate": stow.label, **_fallback_info(transport)},
                    )
                ]
                if turn != 0.0:
                    turned = m.paths.turn(held, chair_goal, pre)
                    if not turned:
                        reasons.append(f"turn at {stow.label}: {turned.message}")
                        continue
                    steps.append(Step("rotate", mode, list(turned.path)))
                base_end = slot @ Pose2(-m.grasps.arm_push, 0.0, 0.0)
                push = m.paths.push(held, pre, base_end)
                if not push:
                    reasons.append(f"push into the slot: {push.message}")
                    continue
                steps.append(Step("stow", mode, list(push.path), {"candidate": stow.label}))
                if m.grasps.arm_push > 0:
                    arm = self._arm_push(mode, base_end, slot)
                    if isinstance(arm, str):
                        reasons.append(arm)
                        continue
                    steps.append(arm)
                lift.set_down(slot)
                return steps, stow
        return "; ".join(reasons)

    def _carry_with_regrasp(
        self, lift: Lift, first: GraspMode, second: GraspMode, base: Pose2, variant: int = 0
    ) -> tuple[list[Step], Candidate] | str:
        """Carry in ``first`` (from stance ``variant``), re-grasp to ``second`` (nominal stance)
        where the clearance allows, then stow.

        The re-grasp points are tried along the path toward the slot, every
        ``regrasp_spacing``: from the start when switching to two arms (switch as soon as the
        clearance allows, the paper's rule) or from an extra stance, from the end otherwise (as
        late as possible)."""
        m, o, cid = self.motion, self.options, lift.chair
        stows = m.posture.stow_selection(cid, base)
        if not any(c.mode is second for c, _ in stows.ranked):
            return f"no stow candidate for {second.value}"
        regrasp = m.grasps.grasp(second)
        reach = regrasp.joints
        if not regrasp.reachable:
            return f"whole-body QP cannot grasp in {second.value}"
        held = m.bodies.held(cid, m.grasps.grasp(first, variant))
        toward = m.paths.plan(base, held.base_for(m.room.pre_slot(cid)), held)
        if not toward:
            return f"transport toward the slot: {toward.status.value} ({toward.message})"
        path = list(toward.path)
        points = _spaced_indices(path, o.regrasp_spacing)
        if second is not GraspMode.TWO_ARM and not variant:
            points = points[::-1]
        tried = 0
        for k in points:
            if m.out_of_time:
                return BUDGET_EXHAUSTED
            if tried >= o.max_regrasp_points:
                break
            chair = held.pose(path[k])
            if not m.posture.regrasp_allowed(first, second, chair, o.regrasp_clearance):
                continue
            tried += 1
            new_base = chair @ regrasp.base_in_chair
            with lift.let_go(chair):
                reposition = m.paths.plan(path[k], new_base)
            if not reposition:
                continue
            rest = self._stow_from(lift, second, new_base)
            if isinstance(rest, str):
                continue
            steps, stow = rest
            head = [
                Step("transport", first, path[: k + 1], _fallback_info(toward), variant=variant),
                Step(
                    "regrasp",
                    second,
                    list(reposition.path),
                    {
                        "from": first.value,
                        "to": second.value,
                        **({"from_stance": variant} if variant else {}),
                        **_fallback_info(reposition),
                        **({} if reach is None else _qp_info(reach)),
                    },
                    from_mode=first,
                ),
            ]
            return head + steps, stow
        if tried == 0:
            return "the clearance never allows the re-grasp on the way"
        return f"no re-grasp point of {tried} led to a stow"

    def _arm_push(self, mode: GraspMode, chair_from: Pose2, chair_to: Pose2) -> Step | str:
        """The last ``arm_push`` of a stow: arms and waist extend (QP), the chair slides from
        ``chair_from`` to ``chair_to`` under the table top, the base stands still."""
        m = self.motion
        qp = m.grasps.stow_push(mode)
        if qp is None or not qp:
            status = "unavailable" if qp is None else f"{qp.status.value} ({qp.message})"
            return f"stow push with the arms: whole-body QP {status}"
        n = len(qp.waypoints)
        chair_path = [chair_from.interpolate(chair_to, k / max(n - 1, 1)) for k in range(n)]
        check = m.paths.straight(m.bodies.chair, chair_path)
        if not check:
            return f"stow push with the arms: {check.message}"
        return Step(
            "stow",
            mode,
            info={"phase": "arm_push", **_qp_info(qp)},
            joints=[list(map(float, q)) for q in qp.waypoints],
            chair_path=chair_path,
        )

    # -- into the plan -------------------------------------------------------------------------
    def commit(self, ref: Refinement, builder: PlanBuilder) -> None:
        """Append the refined chair to the plan."""
        m, cid = self.motion, ref.chair
        for step in ref.steps:
            if step.kind == "regrasp":
                self._regrasp(step, builder)
                continue
            builder.begin(step.kind, cid, step.mode.value, **step.info)
            if step.joints is not None:
                builder.move_joints(step.joints, _QP_DT, step.chair_path)
            else:
                builder.move(step.path)
            builder.end()
            if step.kind == "approach":
                reach = m.grasps.grasp(step.mode, step.variant).joints
                builder.begin(
                    "grasp", cid, step.mode.value, **({} if reach is None else _qp_info(reach))
                )
                self._close_hands(step.mode, cid, builder, step.variant)
                builder.end()
        builder.begin("release", cid, ref.steps[-1].mode.value)
        self._open_hands(builder)
        builder.end()

    def _close_hands(
        self, mode: GraspMode, cid: str, builder: PlanBuilder, variant: int = 0
    ) -> None:
        grasp = self.motion.grasps.grasp(mode, variant)
        if grasp.joints is not None:
            builder.move_joints([list(map(float, q)) for q in grasp.joints.waypoints], _QP_DT)
        builder.wait(self.options.dwell_s)
        builder.hold(cid, grasp.chair_in_base)
        builder.wait(0.0)

    def _open_hands(self, builder: PlanBuilder) -> None:
        builder.hold(None)
        builder.wait(self.options.dwell_s)
        reset = self.motion.grasps.reset_joints()
        if reset is not None and builder.joints is not None:
            q0 = builder.joints
            builder.move_joints(
                [[a + (b - a) * k / 10 for a, b in zip(q0, reset, strict=True)] for k in range(11)],
                _QP_DT,
            )

    def _regrasp(self, step: Step, builder: PlanBuilder) -> None:
        """Release, reposition the base, grasp in the new mode: one ``regrasp`` action."""
        cid = builder.held
        assert cid is not None
        builder.begin("regrasp", cid, step.mode.value, **step.info)
        self._open_hands(builder)
        builder.move(step.path)
        self._close_hands(step.mode, cid, builder)
        builder.end()


def _spaced_indices(path: list[Pose2], spacing: float) -> list[int]:
    """Indices of ``path`` about ``spacing`` [m] apart along it, the start excluded."""
    out, run = [], 0.0
    for i in range(1, len(path)):
        run += path[i - 1].distance(path[i])
        if run >= spacing:
            out.append(i)
            run = 0.0
    return out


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
