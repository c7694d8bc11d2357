"""The stow of a lifted chair held in one mode: transport to the front of its slot, for a
one-arm stow a turn toward the table, the base's push into the slot, the arms' last push.

Stow candidates of the mode are tried in preference order and, for a one-arm stow, the turn
directions; the first that works sets the chair down in its slot when the lift ends.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import Lift, MotionLayer, PathResult
from tamp_chairs.posture import Candidate, GraspMode
from tamp_chairs.sequencer.failures import FailureStatus, RefineFailure, Stage
from tamp_chairs.sequencer.steps import ArmPush, BasePush, Rotate, Step, Transport

if TYPE_CHECKING:
    from tamp_chairs.wholebody import WholeBodyResult

__all__ = ["StowSearch", "fallback_at", "qp_figures"]


class StowSearch:
    """Finds the stow of a lifted chair with ``motion``."""

    def __init__(self, motion: MotionLayer) -> None:
        self.motion = motion

    def stow(
        self, lift: Lift, mode: GraspMode, base: Pose2
    ) -> tuple[list[Step], Candidate] | RefineFailure:
        """Transport, (turn,) push for the lifted chair held in ``mode`` (nominal stance) with
        the base at ``base``; on success the chair is set down in its slot when the lift
        ends."""
        m, cid = self.motion, lift.chair
        held = m.bodies.held(cid, m.grasps.grasp(mode))
        # the push into the slot is straight and slow, the chair never turned: no swing to
        # allow for (no margin), and a seat between a table's legs has little room
        pushed = m.bodies.held(cid, m.grasps.grasp(mode), margin=0.0)
        stows = m.posture.stow_selection(cid, base)
        same = [c for c, _ in stows.ranked if c.mode is mode]
        if not same:
            return RefineFailure.of_selection(Stage.STOW_SELECTION, stows, mode.value)
        slot, pre = m.room.slot(cid), m.room.pre_slot(cid)
        failures: list[RefineFailure] = []
        for stow in same:
            turns = m.options.one_arm_turns if mode.one_arm else (0.0,)
            for turn in turns:
                if m.out_of_time:
                    return _exhausted(failures)
                chair_goal = pre @ Pose2(0.0, 0.0, turn)
                transport = m.paths.plan(base, held.base_for(chair_goal), held)
                if not transport:
                    failures.append(RefineFailure.of_motion(Stage.TRANSPORT, transport, stow.label))
                    continue
                at = fallback_at(transport)
                steps: list[Step] = [Transport(mode, 0, transport.path, stow.label, at)]
                if turn != 0.0:
                    turned = m.paths.turn(held, chair_goal, pre)
                    if not turned:
                        failures.append(RefineFailure.of_motion(Stage.TURN, turned, stow.label))
                        continue
                    steps.append(Rotate(mode, turned.path))
                base_end = slot @ Pose2(-m.grasps.arm_push, 0.0, 0.0)
                push = m.paths.push(pushed, pre, base_end)
                if not push:
                    failures.append(RefineFailure.of_motion(Stage.PUSH, push, stow.label))
                    continue
                steps.append(BasePush(mode, push.path, stow.label))
                if m.grasps.arm_push > 0:
                    arm = self._arm_push(mode, base_end, slot)
                    if isinstance(arm, RefineFailure):
                        failures.append(arm)
                        continue
                    steps.append(arm)
                lift.set_down(slot)
                return steps, stow
        return RefineFailure.of_all(Stage.STOW_SELECTION, failures, mode=mode.value)

    def _arm_push(
        self, mode: GraspMode, chair_from: Pose2, chair_to: Pose2
    ) -> ArmPush | RefineFailure:
        """The last ``arm_push`` of a stow: arms and waist extend (QP), the chair slides from
        ``chair_from`` to ``chair_to`` under the table top, the base stands still."""
        m = self.motion
        qp = m.grasps.stow_push(mode)
        if qp is None or not qp:
            return RefineFailure.of_qp(Stage.ARM_PUSH, qp)
        n = len(qp.waypoints)
        chair_path = [chair_from.interpolate(chair_to, k / max(n - 1, 1)) for k in range(n)]
        check = m.paths.straight(m.bodies.chair, chair_path)
        if not check:
            return RefineFailure.of_motion(Stage.ARM_PUSH, check)
        joints = tuple(tuple(float(v) for v in q) for q in qp.waypoints)
        return ArmPush(mode, joints, tuple(chair_path), qp_figures(qp))


def _exhausted(failures: list[RefineFailure]) -> RefineFailure:
    return RefineFailure.of_all(
        Stage.STOW_SELECTION, failures, status=FailureStatus.BUDGET_EXHAUSTED
    )


def fallback_at(result: PathResult) -> list[float] | None:
    """The base pose [x, y, yaw] where the planner fell back to global planning, if it did."""
    at: list[float] | None = result.stats.extra.get("fallback_at")
    return at


def qp_figures(result: WholeBodyResult) -> dict[str, Any]:
    """Whole-body QP figures for the plan's action info (``qp``)."""
    return {
        "status": result.status.value,
        "iterations": result.iterations,
        "pos_err_m": float(result.pos_err_m),
        "rot_err_rad": float(result.rot_err_rad),
    }
