"""The motion layer: refines one symbolic step at a time into collision-checked base paths.

It owns the current world (chairs move as they are stowed), the robot body, the base planner
plugin and the posture scorer plugin.  Every path a planner returns is checked again with coal
at ``resolution`` before it is accepted, so a planner bug cannot slip a collision into a plan.
"""

from __future__ import annotations

import math
import time
from collections import defaultdict
from dataclasses import dataclass, field

from tamp_chairs.domain import Domain, build_world
from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.planning import (
    BasePlanner,
    Budget,
    HeldChair,
    MotionProblem,
    MotionResult,
    MotionStats,
    Status,
)
from tamp_chairs.posture import (
    CandidateOffsets,
    GraspMode,
    PostureScorer,
    Selection,
    grasp_candidates,
    select_candidates,
    stow_candidates,
)

__all__ = ["MotionLayer", "MotionOptions"]


@dataclass(frozen=True)
class MotionOptions:
    """Options of the motion layer.

    Attributes:
        resolution: largest motion of any body point between two collision checks when a path
            is validated [m] (half the 5 cm of the smallest obstacle that must not be missed).
        motion_time_s: wall-time budget of one planner call [s].
        offsets: candidate base poses relative to chair and slot.
        turn_step: heading increment of the in-place chair turn before a one-arm stow [rad].
        element_spacing: spacing of obstacle elements on contours [m].
        arranged_tolerance: (position [m], heading [rad]) within which a chair counts as in its
            slot already.
    """

    resolution: float = 0.02
    motion_time_s: float = 10.0
    offsets: CandidateOffsets = field(default_factory=CandidateOffsets)
    turn_step: float = math.radians(5.0)
    element_spacing: float = 0.05
    arranged_tolerance: tuple[float, float] = (0.05, math.radians(5.0))

    def __post_init__(self) -> None:
        if not 0 < self.resolution <= 0.025:
            raise ValueError(
                f"resolution must be in (0, 0.025] m so that a 5 cm obstacle cannot be missed, "
                f"got {self.resolution}"
            )
        if not self.motion_time_s > 0 or not self.turn_step > 0 or not self.element_spacing > 0:
            raise ValueError("motion_time_s, turn_step and element_spacing must be positive")


class MotionLayer:
    """Refines approach, transport, rotate and stow steps for a :class:`Domain`.

    Args:
        domain: the room.
        robot: the robot body (base frame) used for every collision query.
        planner: the base-planner plugin instance.
        scorer: the posture-scorer plugin instance.
        options: :class:`MotionOptions`.
    """

    def __init__(
        self,
        domain: Domain,
        robot: Body,
        planner: BasePlanner,
        scorer: PostureScorer,
        options: MotionOptions | None = None,
    ) -> None:
        self.domain = domain
        self.options = options or MotionOptions()
        self.robot = robot
        self.planner = planner
        self.scorer = scorer
        self.world: World = build_world(domain, element_spacing=self.options.element_spacing)
        self.chair_body = domain.chair_spec.body()
        self.chair_poses: dict[str, Pose2] = {c.id: c.pose for c in domain.chairs}
        self.timings: dict[str, float] = defaultdict(float)
        self.planner_calls = 0
        self.threshold_raises = 0

    # -- the state of the room -----------------------------------------------------------------
    def lift(self, chair: str) -> None:
        """Take ``chair`` out of the obstacles (the robot holds it)."""
        self.world.remove(chair)

    def put(self, chair: str, pose: Pose2) -> None:
        """Put ``chair`` back into the obstacles at ``pose``."""
        self.world.add(chair, self.domain.chair_spec.body(chair), pose)
        self.chair_poses[chair] = pose

    def held(self, chair: str, mode: GraspMode) -> HeldChair:
        """``chair`` held in ``mode``."""
        return HeldChair(chair, self.chair_body, self.options.offsets.chair_in_base(mode))

    def carried_body(self, mode: GraspMode) -> Body:
        """The robot with a chair held in ``mode``, as one body."""
        return self.robot.merged(self.chair_body, self.options.offsets.chair_in_base(mode))

    def in_slot(self, chair: str) -> bool:
        """Whether ``chair`` is already in its slot within ``arranged_tolerance``."""
        slot = self.domain.slot_of(chair).pose
        pose = self.chair_poses[chair]
        tol_m, tol_rad = self.options.arranged_tolerance
        return pose.distance(slot) <= tol_m and pose.yaw_error(slot) <= tol_rad

    # -- posture selection ---------------------------------------------------------------------
    def grasp_selection(self, chair: str, robot_pose: Pose2) -> Selection:
        """Grasp candidates p1..p3 around ``chair``, colliding ones excluded, ranked."""
        t0 = time.perf_counter()
        cands = grasp_candidates(self.chair_poses[chair], self.options.offsets)
        bodies = dict.fromkeys(GraspMode, self.robot)
        sel = select_candidates(
            cands, self.world, bodies, self.scorer, robot_pose.position, exclude_obstacles=[chair]
        )
        self.timings["posture"] += time.perf_counter() - t0
        return sel

    def stow_selection(self, chair: str, robot_pose: Pose2) -> Selection:
        """Stow candidates p1..p3 at ``chair``'s slot (the chair must be lifted), ranked."""
        t0 = time.perf_counter()
        slot = self.domain.slot_of(chair).pose
        cands = stow_candidates(slot, self.options.offsets)
        bodies = {m: self.carried_body(m) for m in GraspMode}
        sel = select_candidates(cands, self.world, bodies, self.scorer, robot_pose.position)
        self.timings["posture"] += time.perf_counter() - t0
        return sel

    # -- motion --------------------------------------------------------------------------------
    def plan(self, start: Pose2, goal: Pose2, held: HeldChair | None = None) -> MotionResult:
        """A validated path from ``start`` to ``goal`` (carrying ``held``) with the planner."""
        problem = MotionProblem(self.world, self.robot, start, goal, held)
        t0 = time.perf_counter()
        result = self.planner.solve(problem, Budget(self.options.motion_time_s))
        self.timings["planning"] += time.perf_counter() - t0
        self.planner_calls += 1
        self.threshold_raises += result.stats.threshold_raises
        if not result:
            return result
        return self.validate(problem.moving_body(), result)

    def validate(self, body: Body, result: MotionResult) -> MotionResult:
        """``result`` unchanged if its path is collision-free at ``resolution``, else the same
        path as ``INFEASIBLE`` with the place and the obstacles in its message."""
        t0 = time.perf_counter()
        hit = self.world.collision.first_collision(body, result.path, self.options.resolution)
        self.timings["validation"] += time.perf_counter() - t0
        if hit is None:
            return result
        msg = (
            f"path collides with {', '.join(hit.obstacles)} at "
            f"({hit.pose.x:.2f}, {hit.pose.y:.2f}) m"
        )
        return MotionResult(Status.INFEASIBLE, result.path, result.stats, msg)

    def straight(self, body: Body, path: list[Pose2]) -> MotionResult:
        """A fixed path (a turn in place, the final push) checked at ``resolution``."""
        res = MotionResult(Status.EXACT, tuple(path), MotionStats())
        return self.validate(body, res)

    def turn_path(self, held: HeldChair, chair_from: Pose2, chair_to: Pose2) -> list[Pose2]:
        """Base poses that turn the held chair about its centre from ``chair_from`` to
        ``chair_to`` (same position), ``turn_step`` at a time."""
        n = max(1, math.ceil(chair_from.yaw_error(chair_to) / self.options.turn_step))
        return [held.base_for(chair_from.interpolate(chair_to, k / n)) for k in range(n + 1)]

    def push_path(self, held: HeldChair, chair_from: Pose2, chair_to: Pose2) -> list[Pose2]:
        """Base poses that push the held chair straight from ``chair_from`` to ``chair_to``."""
        n = max(1, math.ceil(chair_from.distance(chair_to) / 0.05))
        return [held.base_for(chair_from.interpolate(chair_to, k / n)) for k in range(n + 1)]

    def pre_slot(self, chair: str) -> Pose2:
        """The chair pose ``push_distance`` in front of its slot, facing the table."""
        slot = self.domain.slot_of(chair).pose
        return slot @ Pose2(-self.options.offsets.push_distance, 0.0, 0.0)
