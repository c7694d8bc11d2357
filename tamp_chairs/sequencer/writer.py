"""Refined chairs into the plan: their steps as timed actions, with the hands closing and
opening around them."""

from __future__ import annotations

from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import PlanBuilder
from tamp_chairs.posture import GraspMode
from tamp_chairs.sequencer.steps import Approach, ArmPush, Refinement, Regrasp, Reposition
from tamp_chairs.sequencer.stow import qp_figures

__all__ = ["PlanWriter"]


class PlanWriter:
    """Appends refined chairs to a plan.

    Every joint motion is timed by the whole-body solver's step time
    (:attr:`GraspKinematics.step_s <tamp_chairs.motion.GraspKinematics>`) per waypoint, stretched
    where a joint would exceed its velocity limit (:meth:`PlanBuilder.move_joints`); the hands'
    return to the reset posture takes the robot config's ``reset_steps`` such steps.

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
            if isinstance(step, Reposition):
                self.write_reposition(step, cid, builder)
                continue
            builder.begin(step.action, cid, step.mode.value, **step.info())
            if isinstance(step, Regrasp):  # release, reposition, grasp in the new mode
                self._open_hands(builder)
                builder.move(step.path)
                self._close_hands(step.mode, cid, builder)
            elif isinstance(step, ArmPush):
                builder.move_joints(step.joints, self.motion.grasps.step_s, step.chair_path)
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

    def write_reposition(self, step: Reposition, cid: str, builder: PlanBuilder) -> None:
        """A pull or side push: ``approach``, ``grasp`` (the hand of the stance closes on the
        backrest), the move (``pull`` / ``side_push``), ``release``."""
        mode = step.mode.value
        builder.begin("approach", cid, mode, candidate=step.candidate)
        builder.move(step.approach)
        builder.end()
        builder.begin("grasp", cid, mode, **({} if step.qp is None else {"qp": step.qp}))
        if step.joints is not None:
            builder.move_joints([list(q) for q in step.joints], self.motion.grasps.step_s)
        builder.wait(self.dwell_s)
        builder.hold(cid, step.chair_in_base)
        builder.wait(0.0)
        builder.end()
        builder.begin(step.action, cid, mode, **step.info())
        builder.move(step.path)
        builder.end()
        builder.begin("release", cid, mode)
        self._open_hands(builder)
        builder.end()

    def _close_hands(
        self, mode: GraspMode, cid: str, builder: PlanBuilder, variant: int = 0
    ) -> None:
        kin = self.motion.grasps
        grasp = kin.grasp(mode, variant)
        if grasp.joints is not None:
            builder.move_joints([list(map(float, q)) for q in grasp.joints.waypoints], kin.step_s)
        builder.wait(self.dwell_s)
        builder.hold(cid, grasp.chair_in_base)
        builder.wait(0.0)

    def _open_hands(self, builder: PlanBuilder) -> None:
        builder.hold(None)
        builder.wait(self.dwell_s)
        kin = self.motion.grasps
        reset = kin.reset_joints()
        if reset is not None and builder.joints is not None:
            q0, n = builder.joints, kin.robot.config.reset_steps
            path = [
                [a + (b - a) * k / n for a, b in zip(q0, reset, strict=True)] for k in range(n + 1)
            ]
            builder.move_joints(path, kin.step_s)
