"""The paper's local obstacle avoidance by vector similarity (Sec. IV-C, Eq. 2-5).

Observation points are unit vectors on a circle around the base centre (and, when a chair is
held, around the chair centre).  Each gets the largest cosine similarity to the directions of the
obstacle elements within an influence radius (Eq. 2, Eq. 4).  Among the directions whose value is
under the similarity threshold, the one most aligned with the way to the target is taken and the
base (or the chair) moves a step of alpha (beta) along it, turning to face it (Eq. 3, Eq. 5).
With no admissible direction the threshold is raised step by step (the paper's deadlock policy);
no progress over a window of steps ends with ``Status.DEADLOCK``.

Deviations, each an option: v_pk is measured from the chair centre (the evident intent of Eq. 4);
``check_steps`` rejects a direction whose swept step collides (coal), which the paper does not;
a straight final approach to the exact goal pose once it is within ``final_approach_radius``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.geometry import Pose2, wrap_angle
from tamp_chairs.planning.base import (
    BasePlanner,
    Budget,
    MotionProblem,
    MotionResult,
    MotionStats,
    PlannerRun,
    Stall,
    Status,
)
from tamp_chairs.ranges import Checked, at_least, nonnegative, positive, within
from tamp_chairs.registry import register

__all__ = [
    "SimilarityOptions",
    "SimilarityPlanner",
    "observation_points",
    "select_direction",
    "similarity_values",
]

FloatArray = NDArray[np.float64]

log = logging.getLogger(__name__)


def observation_points(n: int) -> FloatArray:
    """``n`` unit vectors ``g_i`` equally spaced on the unit circle, ``(n, 2)``."""
    if n < 3:
        raise ValueError(f"need at least 3 observation points, got {n}")
    a = 2.0 * np.pi * np.arange(n) / n
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def similarity_values(points: FloatArray, centre: FloatArray, elements: FloatArray) -> FloatArray:
    """Eq. (2) (and Eq. (4) around a chair): ``G_i = max(0, max_k g_i . v_k / |v_k|)``.

    Args:
        points: observation unit vectors ``g_i``, ``(N, 2)``.
        centre: where the vectors ``v_k`` start (base or chair centre) [m], ``(2,)``.
        elements: obstacle elements ``(M, 2)`` [m] (already limited to the influence radius).

    Returns:
        ``(N,)`` values in [0, 1]; all zero when there are no elements.
    """
    if len(elements) == 0:
        return np.zeros(len(points))
    v = elements - centre
    norm = np.linalg.norm(v, axis=1)
    v = v[norm > 1e-9] / norm[norm > 1e-9, None]
    if len(v) == 0:
        return np.zeros(len(points))
    out: FloatArray = np.maximum(0.0, (points @ v.T).max(axis=1))
    return out


def select_direction(
    points: FloatArray,
    values: FloatArray,
    to_target: FloatArray,
    threshold: float,
    blocked: NDArray[np.bool_] | None = None,
) -> int:
    """Index of the observation point with the largest ``g_i . v_g`` among those with
    ``values < threshold`` (and not ``blocked``), or -1 when there is none.

    ``values`` may be the element-wise maximum of G_i and H_j (both must pass the threshold).
    """
    ok = values < threshold
    if blocked is not None:
        ok &= ~blocked
    if not ok.any():
        return -1
    score = np.where(ok, points @ to_target, -np.inf)
    return int(np.argmax(score))


@dataclass(frozen=True)
class SimilarityOptions(Checked):
    """Options of the similarity planner (defaults from the paper where it gives them).

    Attributes:
        observation_points: number of g_i (and h_j) on the unit circle.
        alpha: base step without a chair, Eq. (3) [m]. beta: chair step, Eq. (5) [m].
        similarity_threshold: G_i, H_j must be below it (paper: 0.95, and 0.85).
        threshold_step: raise per retry on deadlock. threshold_max: highest threshold.
        influence_radius: elements nearer than this to the base centre count [m].
        chair_influence_radius: the same around the held chair [m].
        max_yaw_step: largest heading change per step [rad].
        align_radius: within it, turn toward the goal heading instead of the motion [m].
        final_approach_radius: within it, try a straight move to the exact goal [m].
        check_steps: reject directions whose swept step collides (not in the paper).
        keep_course: no coils (not in the paper, which shows none): a direction more than 90
            deg off the previous step is taken only when no other one is admissible at the
            threshold, and with a chair held the turn of a step is limited so that the base,
            which swings round the chair as it turns, does not move against the chair's step
            (at most half of it).
        resolution: largest motion of any body point between two collision checks [m].
        stall_window, stall_progress: DEADLOCK when the distance to the target has not shrunk by
            ``stall_progress`` [m] in ``stall_window`` steps.
        max_iterations: cap on steps.

    The method ends by its own logic (arrival, DEADLOCK, ``max_iterations``), all counted in
    steps, so its path does not depend on the machine's speed; the budget it is given is a
    safety cap in seconds (``TIMEOUT`` when it is reached, and the plan may then differ from
    run to run).
    """

    observation_points: int = at_least(3, 36)
    alpha: float = positive(0.05)
    beta: float = positive(0.04)
    similarity_threshold: float = within(0.0, 1.0, 0.95, lo_open=True)
    threshold_step: float = positive(0.01)
    threshold_max: float = within(0.0, 1.0, 0.999, lo_open=True)
    influence_radius: float = positive(0.9)
    chair_influence_radius: float = positive(0.7)
    max_yaw_step: float = positive(0.15)
    align_radius: float = nonnegative(1.2)
    final_approach_radius: float = nonnegative(0.6)
    check_steps: bool = True
    keep_course: bool = True
    resolution: float = positive(0.02)
    stall_window: int = at_least(1, 80)
    stall_progress: float = positive(0.10)
    max_iterations: int = at_least(1, 4000)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.similarity_threshold <= self.threshold_max:
            raise ValueError(
                "need similarity_threshold <= threshold_max, got "
                f"{self.similarity_threshold} and {self.threshold_max}"
            )


@register("planner")
class SimilarityPlanner(BasePlanner[SimilarityOptions]):
    """The paper's vector-similarity local planner (Sec. IV-C), registered as ``similarity``."""

    name = "similarity"

    def search(self, problem: MotionProblem, budget: Budget, run: PlannerRun) -> MotionResult:
        """Step toward the goal with Eq. (2)-(5) until it is reached or the method deadlocks."""
        o = self.options
        stats = run.stats
        coll = problem.world.collision
        body = problem.moving_body()
        held = problem.held
        g = observation_points(o.observation_points)
        elements = problem.world.elements().points
        goal = problem.goal
        pose = problem.start
        path = [pose]
        stall = Stall(o.stall_window, o.stall_progress)
        heading: FloatArray | None = None  # the direction of the last step
        for it in range(o.max_iterations):
            stats.iterations = it
            if budget.expired(it):
                log.warning(
                    "similarity planner stopped by a cap in seconds after %d steps: this plan "
                    "may differ from run to run",
                    it,
                )
                return run.end(Status.TIMEOUT, path, "budget expired")
            if problem.at_goal(pose):
                return run.end(Status.EXACT, path)
            ctrl = pose if held is None else held.pose(pose)
            target = goal if held is None else held.pose(goal)
            dist = ctrl.distance(target)
            if dist <= o.final_approach_radius and (
                coll.path_free(body, [pose, goal], o.resolution)
            ):
                path.append(goal)
                return run.end(Status.EXACT, path)
            if stall.stalled(dist):
                return run.end(
                    Status.DEADLOCK,
                    path,
                    f"stalled {dist:.2f} m from the goal (no progress in {o.stall_window} steps)",
                )
            nxt = self._step(problem, pose, ctrl, target, dist, g, elements, stats, heading)
            if nxt is None:
                return run.end(
                    Status.DEADLOCK,
                    path,
                    f"no admissible direction up to threshold {o.threshold_max:g}, "
                    f"{dist:.2f} m from the goal",
                )
            moved = np.array([nxt.x - pose.x, nxt.y - pose.y]) if held is None else None
            if held is not None:
                was, now = held.pose(pose), held.pose(nxt)
                moved = np.array([now.x - was.x, now.y - was.y])
            if moved is not None and float(np.linalg.norm(moved)) > 1e-9:
                heading = moved / float(np.linalg.norm(moved))
            pose = nxt
            path.append(pose)
        return run.end(Status.DEADLOCK, path, f"no arrival in {o.max_iterations} steps")

    def _step(
        self,
        problem: MotionProblem,
        pose: Pose2,
        ctrl: Pose2,
        target: Pose2,
        dist: float,
        g: FloatArray,
        elements: FloatArray,
        stats: MotionStats,
        heading: FloatArray | None = None,
    ) -> Pose2 | None:
        """One step of Eq. (3) (or Eq. (5) with a chair) after a step along ``heading`` (a unit
        vector, ``None`` at the start); ``None`` on deadlock."""
        o = self.options
        held = problem.held
        coll = problem.world.collision
        body = problem.moving_body()
        base_c = pose.position
        near = _within(elements, base_c, o.influence_radius)
        values = similarity_values(g, base_c, near)  # G_i, Eq. (2)
        if held is not None:
            chair_c = ctrl.position
            near_h = _within(elements, chair_c, o.chair_influence_radius)
            values = np.maximum(values, similarity_values(g, chair_c, near_h))  # H_j, Eq. (4)
        to_target = target.position - ctrl.position
        to_target = to_target / max(float(np.linalg.norm(to_target)), 1e-12)
        step_len = o.alpha if held is None else o.beta
        step_len = min(step_len, dist)
        threshold = o.similarity_threshold
        blocked = np.zeros(len(g), dtype=bool)
        back = np.zeros(len(g), dtype=bool)
        if o.keep_course and heading is not None:
            back = g @ heading < 0.0  # more than 90 deg off the last step
        yaw_step = o.max_yaw_step
        if o.keep_course and held is not None:
            arm = float(np.hypot(held.in_base.x, held.in_base.y))
            yaw_step = min(yaw_step, 0.5 * step_len / max(arm, 1e-9))
        while True:
            i = select_direction(g, values, to_target, threshold, blocked | back)
            if i < 0 and back.any():
                i = select_direction(g, values, to_target, threshold, blocked)
            if i < 0:
                if threshold >= o.threshold_max:
                    return None
                threshold = min(threshold + o.threshold_step, o.threshold_max)
                stats.threshold_raises += 1
                blocked[:] = False
                continue
            for turn in (True, False):
                cand_ctrl = _displace(ctrl, target, g[i], step_len, dist, o, turn, yaw_step)
                cand = cand_ctrl if held is None else held.base_for(cand_ctrl)
                if not o.check_steps or coll.path_free(body, [pose, cand], o.resolution):
                    return cand
            blocked[i] = True


def _within(points: FloatArray, centre: FloatArray, radius: float) -> FloatArray:
    d2 = np.sum((points - centre) ** 2, axis=1)
    out: FloatArray = points[d2 <= radius * radius]
    return out


def _displace(
    ctrl: Pose2,
    target: Pose2,
    direction: FloatArray,
    step: float,
    dist: float,
    o: SimilarityOptions,
    turn: bool,
    yaw_step: float,
) -> Pose2:
    """Eq. (3)/(5): move ``step`` [m] along ``direction`` and turn toward its heading
    ``atan2(y, x)`` (toward the goal heading within ``align_radius``), at most ``yaw_step``
    [rad]."""
    x = ctrl.x + step * float(direction[0])
    y = ctrl.y + step * float(direction[1])
    if not turn:
        return Pose2(x, y, ctrl.yaw)
    heading = math.atan2(float(direction[1]), float(direction[0]))
    want = target.yaw if dist <= o.align_radius else heading
    dyaw = float(np.clip(wrap_angle(want - ctrl.yaw), -yaw_step, yaw_step))
    return Pose2(x, y, ctrl.yaw + dyaw)
