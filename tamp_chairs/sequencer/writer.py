"""Refined chairs into the plan: their steps as timed actions, with the hands closing and
opening around them."""

from __future__ import annotations

from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import PlanBuilder
from tamp_chairs.posture import GraspMode
from tamp_chairs.sequencer.steps import Approach, ArmPush, Refinement, Regrasp
from tamp_chairs.sequencer.stow import qp_figures

__all__ = ["PlanWriter"]

_QP_DT = 0.1  # [s] per whole-body QP waypoint (stretched where a joint would be too fast)


class PlanWriter:
    """Appends refined chairs to a plan.

    Args:
        motion: the motion layer the chairs were refined with (their grasp postures).
        dwell_s: duration of closing or opening the hands [s].
    """

    def __init__(self, motion: MotionLayer, dwell_s: float) -> None:
        self.motion = motion
        self.dwell_s = dwell_s

    def write(self, ref: Refinement, builder: PlanBuilder) -> None:
        """Append the refined chair to the plan: one action per step, a ``grasp`` after the
        approach, a ``release`` at the end."""
        cid = ref.chair
        for step in ref.steps:
            builder.begin(step.action, cid, step.mode.value, **step.info())
            if isinstance(step, Regrasp):  # release, reposition, grasp in the new mode
                self._open_hands(builder)
                builder.move(step.path)
                self._close_hands(step.mode, cid, builder)
            elif isinstance(step, ArmPush):
                builder.move_joints(step.joints, _QP_DT, step.chair_path)
            else:
                builder.move(step.path)
            builder.end()
            if isinstance(step, Approach):
                reach = self.motion.grasps.grasp(step.mode, step.variant).joints
                qp = {} if reach is None else {"qp": qp_figures(reach)}
                builder.begin("grasp", cid, step.mode.value, **qp)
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
        builder.wait(self.dwell_s)
        builder.hold(cid, grasp.chair_in_base)
        builder.wait(0.0)

    def _open_hands(self, builder: PlanBuilder) -> None:
        builder.hold(None)
        builder.wait(self.dwell_s)
        reset = self.motion.grasps.reset_joints()
        if reset is not None and builder.joints is not None:
            q0 = builder.joints
            builder.move_joints(
                [[a + (b - a) * k / 10 for a, b in zip(q0, reset, strict=True)] for k in range(11)],
                _QP_DT,
            )
