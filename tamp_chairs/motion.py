"""The motion layer: refines one symbolic step at a time into collision-checked base paths.

It owns the current world (chairs move as they are stowed), the robot body, the base planner
plugin, the posture scorer plugin and, when given, the whole-body solver plugin that computes the
joint motions of grasping and of the final push with arms and waist.  Every path a planner
returns is checked again with coal at ``resolution`` before it is accepted, so a planner bug
cannot slip a collision into a plan.
"""

from __future__ import annotations

import math
import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from tamp_chairs.domain import Domain, build_world
from tamp_chairs.geometry import Body, Box2, Part, Pose2, World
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

if TYPE_CHECKING:
    from tamp_chairs.wholebody import WholeBodyResult, WholeBodySolver

__all__ = ["MotionLayer", "MotionOptions"]


def _grown(body: Body, margin: float) -> Body:
    """``body`` with every box grown by ``margin`` [m] on each side in plan view."""
    if margin == 0:
        return body
    parts = tuple(
        Part(
            Box2(p.box.pose, p.box.length + 2 * margin, p.box.width + 2 * margin), p.z_min, p.z_max
        )
        for p in body.parts
    )
    return Body(body.name, parts, body.outline)


def _with_parts(body: Body, parts: tuple[Part, ...]) -> Body:
    """``body`` with more boxes; the plan-view outline (for the 2D methods) is kept."""
    return Body(body.name, body.parts + parts, body.outline)


def _robot_offsets(wholebody: WholeBodySolver | None) -> CandidateOffsets:
    """Candidate offsets from the robot model's grasp config (the Aero's by default)."""
    if wholebody is not None:
        robot = wholebody.robot
    else:
        from tamp_chairs.robot import default_robot

        robot = default_robot()

    def offset(mode: str) -> tuple[float, float, float]:
        p = robot.base_in_chair(mode)
        return (p.x, p.y, p.yaw)

    extra = tuple(
        (m.value, tuple((p.x, p.y, p.yaw) for p in robot.extra_stances(m.value))) for m in GraspMode
    )
    return CandidateOffsets(
        two_arm=offset("two_arm"), right=offset("right"), left=offset("left"), extra=extra
    )


@dataclass(frozen=True)
class MotionOptions:
    """Options of the motion layer.

    Attributes:
        resolution: largest motion of any body point between two collision checks when a path
            is validated [m] (half the 5 cm of the smallest obstacle that must not be missed).
        motion_time_s: safety cap on the wall time of one planner call [s] (cut shorter by what
            remains of the solve's budget, see :meth:`MotionLayer.within`).  The planners end by
            limits counted in steps and iterations, so a plan does not depend on the machine's
            speed; this cap is well above what they take (the hybrid's local part, then up to
            OMPL's ``time_s``) and ends a call only on a very slow or overloaded machine, and
            the plan is then no longer reproducible.
        offsets: candidate base poses relative to chair and slot (default: the robot model's).
        arm_push: the last part of a stow that the arms and waist push, the base standing
            still [m] (0 without a whole-body solver).
        turn_step: heading increment of the in-place chair turn before a one-arm stow [rad].
        element_spacing: spacing of obstacle elements on contours [m].
        arranged_tolerance: (position [m], heading [rad]) within which a chair counts as in its
            slot already.
        chair_margin: the held chair's boxes are grown by this much on every side in plan view
            for planning and checking [m], so that a chair that lags or swivels a little on its
            casters still clears the obstacles (the base itself is driven exactly).
        one_arm_margin: the held chair's margin while it is held with one hand [m]; larger,
            because the chair swings more about a single hand (in physics up to 7 cm and
            0.22 rad of tracking error, against 2 cm with both hands).
        arm_margin: the same for the arm boxes, which sway a little on their drives [m].
        extra_stances: after p1..p3, try the robot's extra grasp stances (a chair against a
            wall or a table); off gives the paper's three candidates only.
    """

    resolution: float = 0.02
    motion_time_s: float = 40.0
    offsets: CandidateOffsets | None = None
    arm_push: float = 0.10
    turn_step: float = math.radians(5.0)
    element_spacing: float = 0.05
    arranged_tolerance: tuple[float, float] = (0.05, math.radians(5.0))
    chair_margin: float = 0.05
    one_arm_margin: float = 0.08
    arm_margin: float = 0.03
    extra_stances: bool = True

    def __post_init__(self) -> None:
        if not 0 < self.resolution <= 0.025:
            raise ValueError(
                f"resolution must be in (0, 0.025] m so that a 5 cm obstacle cannot be missed, "
                f"got {self.resolution}"
            )
        for name in ("chair_margin", "one_arm_margin", "arm_margin"):
            if not 0 <= getattr(self, name) <= 0.2:
                raise ValueError(f"{name} must be in [0, 0.2] m, got {getattr(self, name)}")
        if not 0 <= self.arm_push <= 0.2:
            raise ValueError(f"arm_push must be in [0, 0.2] m, got {self.arm_push}")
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
        wholebody: the whole-body solver plugin instance (``None``: base motion only).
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
        self.domain = domain
        self.options = options or MotionOptions()
        self.wholebody = wholebody
        self.offsets = self.options.offsets or _robot_offsets(wholebody)
        self.arm_push = self.options.arm_push if wholebody is not None else 0.0
        self._qp_cache: dict[tuple[str, str, int], WholeBodyResult] = {}
        self._arm_cache: dict[Any, tuple[Part, ...]] = {}
        self._plan_cache: dict[Any, MotionResult] = {}
        self._held_cache: dict[tuple[str, GraspMode, int], HeldChair] = {}
        self.robot = robot
        self.planner = planner
        self.scorer = scorer
        self.world: World = build_world(domain, element_spacing=self.options.element_spacing)
        self.chair_body = domain.chair_spec.body()
        if wholebody is not None:  # the arms at the reset posture move with the base
            self.robot = _with_parts(robot, self._arm_parts(None))
        self.chair_poses: dict[str, Pose2] = {c.id: c.pose for c in domain.chairs}
        self.timings: dict[str, float] = defaultdict(float)
        self.planner_calls = 0
        self.threshold_raises = 0
        self.budget = Budget()  # the solve's budget (unlimited outside :meth:`within`)

    # -- the solve's budget --------------------------------------------------------------------
    @contextmanager
    def within(self, budget: Budget) -> Iterator[None]:
        """Every planner call inside the block gets the smaller of ``motion_time_s`` and what
        remains of ``budget`` (the whole solve's); the previous budget is restored after it."""
        outer, self.budget = self.budget, budget
        try:
            yield
        finally:
            self.budget = outer

    @property
    def out_of_time(self) -> bool:
        """Whether the solve's budget has expired (the refinement loops stop then)."""
        return self.budget.expired()

    # -- the state of the room -----------------------------------------------------------------
    def lift(self, chair: str) -> None:
        """Take ``chair`` out of the obstacles (the robot holds it)."""
        self.world.remove(chair)

    def put(self, chair: str, pose: Pose2) -> None:
        """Put ``chair`` back into the obstacles at ``pose``."""
        self.world.add(chair, self.domain.chair_spec.body(chair), pose)
        self.chair_poses[chair] = pose

    def held(self, chair: str, mode: GraspMode, variant: int = 0) -> HeldChair:
        """``chair`` held in ``mode`` from stance ``variant``; with a whole-body solver the held
        body includes the arms at their grasp posture (rigid with the chair while carried)."""
        cached = self._held_cache.get((chair, mode, variant))
        if cached is not None:
            return cached
        in_base = self.offsets.chair_in_base(mode, variant)
        o = self.options
        body = _grown(self.chair_body, o.one_arm_margin if mode.one_arm else o.chair_margin)
        grasp = self.grasp_joints(mode, variant)
        if grasp is not None and grasp:
            to_chair = in_base.inverse()
            arms = tuple(
                Part(p.box.placed(to_chair), p.z_min, p.z_max) for p in self._arm_parts(grasp.q)
            )
            body = _with_parts(body, arms)
        held = HeldChair(chair, body, in_base)
        self._held_cache[(chair, mode, variant)] = held
        return held

    def carried_body(self, mode: GraspMode, variant: int = 0) -> Body:
        """The robot with a chair held in ``mode`` from stance ``variant`` (and its arms), as
        one body."""
        held = self.held("", mode, variant)
        return self.robot.merged(held.body, held.in_base)

    def _arm_parts(self, q: Any) -> tuple[Part, ...]:
        """The arm boxes at configuration ``q`` (default: reset) as parts in the base frame."""
        if self.wholebody is None:
            return ()
        robot = self.wholebody.robot
        if q is not None:
            q = np.asarray(q, dtype=float)
        key = None if q is None else tuple(np.round(q, 9))
        if key not in self._arm_cache:
            # one bounding box per arm (fewer, slightly larger boxes: 6x fewer coal queries)
            parts = []
            for side in ("l_", "r_"):
                names = [n for n in robot.arm_box_names() if n.startswith(side)]
                if names:
                    arm = robot.planning_body(q, boxes=names)
                    lo = min(p.z_min for p in arm.parts)
                    hi = max(p.z_max for p in arm.parts)
                    m = self.options.arm_margin
                    box = Box2(
                        arm.outline.pose, arm.outline.length + 2 * m, arm.outline.width + 2 * m
                    )
                    parts.append(Part(box, lo, hi))
            self._arm_cache[key] = tuple(parts)
        return self._arm_cache[key]

    def in_slot(self, chair: str) -> bool:
        """Whether ``chair`` is already in its slot within ``arranged_tolerance``."""
        slot = self.domain.slot_of(chair).pose
        pose = self.chair_poses[chair]
        tol_m, tol_rad = self.options.arranged_tolerance
        return pose.distance(slot) <= tol_m and pose.yaw_error(slot) <= tol_rad

    # -- posture selection ---------------------------------------------------------------------
    def grasp_selection(self, chair: str, robot_pose: Pose2) -> Selection:
        """Grasp candidates p1..p3 around ``chair``, colliding ones excluded, ranked; then, with
        ``extra_stances``, the robot's extra stances, ranked among themselves."""
        t0 = time.perf_counter()
        bodies = dict.fromkeys(GraspMode, self.robot)
        sel = Selection((), ())
        for extra in (False, True) if self.options.extra_stances else (False,):
            cands = grasp_candidates(self.chair_poses[chair], self.offsets, extra=extra)
            more = select_candidates(
                cands, self.world, bodies, self.scorer, robot_pose.position, [chair]
            )
            sel = Selection(sel.ranked + more.ranked, sel.excluded + more.excluded)
        self.timings["posture"] += time.perf_counter() - t0
        return sel

    def stow_selection(self, chair: str, robot_pose: Pose2) -> Selection:
        """Stow candidates p1..p3 at ``chair``'s slot (the chair must be lifted), ranked."""
        t0 = time.perf_counter()
        slot = self.domain.slot_of(chair).pose
        cands = stow_candidates(slot, self.offsets)
        bodies = {m: self.carried_body(m) for m in GraspMode}
        sel = select_candidates(cands, self.world, bodies, self.scorer, robot_pose.position)
        self.timings["posture"] += time.perf_counter() - t0
        return sel

    # -- motion --------------------------------------------------------------------------------
    def plan(self, start: Pose2, goal: Pose2, held: HeldChair | None = None) -> MotionResult:
        """A validated path from ``start`` to ``goal`` (carrying ``held``) with the planner.

        Answers are remembered for the same start, goal, held chair and room state, so the
        backtracking of a sequencer does not plan the same motion twice."""
        room = tuple(sorted((n, *self.world.outline(n).pose.as_list()) for n in self.world.names()))
        key = (
            tuple(round(v, 9) for v in (*start.as_list(), *goal.as_list())),
            None if held is None else (held.id, *held.in_base.as_list(), id(held.body)),
            room,
        )
        cached = self._plan_cache.get(key)
        if cached is not None:
            return cached
        result = self._plan(start, goal, held)
        if not self.out_of_time:  # an answer cut short by the solve's budget is not kept
            self._plan_cache[key] = result
        return result

    def _plan(self, start: Pose2, goal: Pose2, held: HeldChair | None) -> MotionResult:
        if self.out_of_time:
            return MotionResult(
                Status.TIMEOUT, (start,), MotionStats(), "planning budget exhausted"
            )
        problem = MotionProblem(self.world, self.robot, start, goal, held)
        t0 = time.perf_counter()
        result = self.planner.solve(problem, Budget(self.options.motion_time_s) & self.budget)
        self.timings["planning"] += time.perf_counter() - t0
        self.planner_calls += 1
        self.threshold_raises += result.stats.threshold_raises
        if not result:
            return result
        if self.out_of_time:  # solved as time ran out: not worth validating, never used
            return MotionResult(
                Status.TIMEOUT, result.path, result.stats, "planning budget exhausted"
            )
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

    # -- joints --------------------------------------------------------------------------------
    def reset_joints(self) -> list[float] | None:
        """The robot's reset configuration, or ``None`` without a whole-body solver."""
        if self.wholebody is None:
            return None
        return [float(v) for v in self.wholebody.robot.reset_configuration()]

    def joint_velocity_limits(self) -> list[float] | None:
        """The velocity limit of every joint [rad/s or m/s] in configuration order, or ``None``
        without a whole-body solver."""
        if self.wholebody is None:
            return None
        return [float(v) for v in self.wholebody.robot.velocity]

    def grasp_joints(self, mode: GraspMode, variant: int = 0) -> WholeBodyResult | None:
        """Arms-only QP from the reset posture to the hand targets of ``mode`` on the backrest
        (the base at stance ``variant``); cached per mode and stance; ``None`` without a
        solver."""
        if self.wholebody is None:
            return None
        key = ("grasp", mode.value, variant)
        if key not in self._qp_cache:
            from tamp_chairs.wholebody import ARMS

            t0 = time.perf_counter()
            robot = self.wholebody.robot
            targets = robot.grasp_targets(
                mode.value, self.offsets.base_in_chair(mode, variant), self._chair_geometry()
            )
            self._qp_cache[key] = self.wholebody.solve(robot.reset_configuration(), targets, ARMS)
            self.timings["wholebody"] += time.perf_counter() - t0
        return self._qp_cache[key]

    def stow_joints(self, mode: GraspMode) -> WholeBodyResult | None:
        """QP over arms, waist and lift from the grasp posture to the hands ``arm_push`` [m]
        further forward (the last part of the stow); cached per mode."""
        grasp = self.grasp_joints(mode)
        if grasp is None or not grasp or self.wholebody is None:
            return None
        key = ("stow", mode.value, 0)
        if key not in self._qp_cache:
            from tamp_chairs.wholebody import ARMS_WAIST_LIFT

            t0 = time.perf_counter()
            robot = self.wholebody.robot
            targets = robot.grasp_targets(
                mode.value,
                self.offsets.base_in_chair(mode),
                self._chair_geometry(),
                advance=self.arm_push,
            )
            self._qp_cache[key] = self.wholebody.solve(grasp.q, targets, ARMS_WAIST_LIFT)
            self.timings["wholebody"] += time.perf_counter() - t0
        return self._qp_cache[key]

    def _chair_geometry(self) -> Any:
        from tamp_chairs.robot import ChairGeometry

        c = self.domain.chair_spec
        return ChairGeometry(c.width, c.depth, c.height, c.seat_height, c.backrest_thickness)

    def pre_slot(self, chair: str) -> Pose2:
        """The chair pose ``push_distance`` in front of its slot, facing the table."""
        slot = self.domain.slot_of(chair).pose
        return slot @ Pose2(-self.offsets.push_distance, 0.0, 0.0)
