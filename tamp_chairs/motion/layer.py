"""The motion layer: the parts a sequencer refines its steps with, built for one room."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Body, Pose2
from tamp_chairs.motion.bodies import BodyFactory
from tamp_chairs.motion.kinematics import GraspKinematics
from tamp_chairs.motion.options import MotionOptions
from tamp_chairs.motion.paths import PathService
from tamp_chairs.motion.posture import PostureService
from tamp_chairs.motion.room import RoomState
from tamp_chairs.motion.timings import Timings
from tamp_chairs.plan import Plan, PlanBuilder
from tamp_chairs.planning import BasePlanner, Budget
from tamp_chairs.posture import PostureScorer

if TYPE_CHECKING:
    from tamp_chairs.wholebody import WholeBodySolver

__all__ = ["MotionLayer"]


class MotionLayer:
    """Refines approach, transport, rotate and stow steps for a :class:`Domain`.

    Args:
        domain: the room.
        robot: the robot's base body (the base planners' envelope, base frame).
        planner: the base-planner plugin instance.
        scorer: the posture-scorer plugin instance.
        options: :class:`MotionOptions`.
        wholebody: the whole-body solver plugin instance (``None``: base motion only).

    Attributes:
        options: as given.
        timings: wall time per phase [s].
        grasps: the robot, the chair and the whole-body QP (grasp postures, arm pushes, the
            candidate offsets from the robot config).
        bodies: the bodies that move (``bodies.robot`` is ``robot`` plus the arms at the reset
            posture when there is a whole-body solver).
        room: the obstacles and chair poses now.
        paths: planned and fixed base paths, checked; the solve's budget.
        posture: grasp and stow candidates in the room, and the re-grasp rule.
    """

    def __init__(
        self,
        domain: Domain,
        robot: Body,
        planner: BasePlanner,
        scorer: PostureScorer,
        options: MotionOptions | None = None,
        wholebody: WholeBodySolver | None = None,
    ) -> None:
        o = self.options = options or MotionOptions()
        self.timings = Timings()
        self.grasps = GraspKinematics(
            domain.chair_spec,
            wholebody,
            o.push_distance,
            o.arm_push,
            self.timings,
            domain.robot.model(),
        )
        self.bodies = BodyFactory(
            robot,
            domain.chair_spec.body(),
            self.grasps.arm_boxes(),
            o.chair_margin,
            o.one_arm_margin,
            o.arm_margin,
        )
        self.room = RoomState(domain, self.bodies.obstacle_chair, o)
        self.paths = PathService(
            self.room,
            self.bodies,
            planner,
            o,
            self.timings,
        )
        self.posture = PostureService(
            self.room,
            self.bodies,
            self.grasps,
            scorer,
            o,
            self.timings,
            lambda: self.paths.out_of_time,
        )

    @contextmanager
    def within(self, budget: Budget) -> Iterator[None]:
        """Every planner call inside the block gets what remains of ``budget`` (see
        :meth:`PathService.within`)."""
        with self.paths.within(budget):
            yield

    @contextmanager
    def effort(self, failures: int | None) -> Iterator[None]:
        """Inside the block the refinement loops stop once ``failures`` more paths were not
        found (see :meth:`PathService.effort`)."""
        with self.paths.effort(failures):
            yield

    @property
    def out_of_time(self) -> bool:
        """Whether the refinement loops must stop: the solve's budget has expired, or the
        failures that :meth:`effort` allows are spent."""
        return self.paths.out_of_time

    def builder(self, plan: Plan, start: Pose2) -> PlanBuilder:
        """A :class:`PlanBuilder` for ``plan`` from base pose ``start``: the base timed by the
        options' speeds, turn rate and sample step, the joints of this robot (their reset
        configuration and velocity limits)."""
        o = self.options
        return PlanBuilder(
            plan,
            start,
            speed=o.base_speed,
            speed_held=o.base_speed_held,
            turn_rate=o.turn_rate,
            turn_rate_held=o.turn_rate_held,
            sample=o.sample_step,
            joint_names=self.grasps.joint_names,
            joints=self.grasps.reset_joints(),
            joint_velocity=self.grasps.joint_velocity_limits(),
        )
