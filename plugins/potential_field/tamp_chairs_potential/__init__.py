"""An artificial potential field base planner, packaged as a tamp-chairs plugin.

The base descends U(p) = 1/2 k_att |p - g|^2 + sum_k 1/2 k_rep (1/rho_k - 1/rho_0)^2 over the
obstacle elements within rho_0 of the base (rho_k their distances [m]), a fixed step at a time,
facing its motion; near the goal it moves straight to the exact goal pose.  Steps that collide
are turned aside (up to 86 degrees), then rejected; no progress ends with DEADLOCK (local
minima are the classic weakness of potential fields).

The plugin implements only the search (``BasePlanner.search``): ``BasePlanner.solve`` checks
the start and the goal, times the call and counts its collision checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tamp_chairs.geometry import Pose2, wrap_angle
from tamp_chairs.planning import (
    BasePlanner,
    Budget,
    MotionProblem,
    MotionResult,
    PlannerRun,
    Stall,
    Status,
)
from tamp_chairs.ranges import Checked, at_least, nonnegative, positive

__all__ = ["PotentialFieldOptions", "PotentialFieldPlanner"]


@dataclass(frozen=True)
class PotentialFieldOptions(Checked):
    """Gains and limits of the potential field.

    Attributes:
        k_att: attraction gain [1/m^2]. k_rep: repulsion gain. rho_0: repulsion range [m].
        step: base step [m]. max_yaw_step: heading change per step [rad].
        final_approach_radius: straight move to the goal within it [m].
        resolution: collision-check resolution of a step [m].
        stall_window, stall_progress: DEADLOCK when the goal distance has not shrunk by
            ``stall_progress`` [m] in ``stall_window`` steps. max_iterations: step cap.
    """

    k_att: float = positive(1.0)
    k_rep: float = nonnegative(0.01)
    rho_0: float = positive(0.8)
    step: float = positive(0.05)
    max_yaw_step: float = positive(0.15)
    final_approach_radius: float = 0.6
    resolution: float = positive(0.02)
    stall_window: int = at_least(1, 80)
    stall_progress: float = positive(0.10)
    max_iterations: int = at_least(1, 4000)


class PotentialFieldPlanner(BasePlanner[PotentialFieldOptions]):
    """Gradient descent on an attractive + repulsive potential (plugin name ``potential``)."""

    name = "potential"

    def search(self, problem: MotionProblem, budget: Budget, run: PlannerRun) -> MotionResult:
        """Descend the potential from ``problem.start`` toward ``problem.goal`` (the base
        class has checked both)."""
        o = self.options
        stats = run.stats
        coll = problem.world.collision
        body = problem.moving_body()
        held = problem.held
        elements = problem.world.elements().points
        pose, path = problem.start, [problem.start]
        stall = Stall(o.stall_window, o.stall_progress)
        for it in range(o.max_iterations):
            stats.iterations = it
            if budget.expired(it):
                return run.end(Status.TIMEOUT, path, "budget expired")
            ctrl = pose if held is None else held.pose(pose)
            target = problem.goal if held is None else held.pose(problem.goal)
            dist = ctrl.distance(target)
            if (
                dist <= o.final_approach_radius
                and coll.first_collision(body, [pose, problem.goal], o.resolution) is None
            ):
                return run.end(Status.EXACT, [*path, problem.goal])
            if stall.stalled(dist):
                return run.end(Status.DEADLOCK, path, f"local minimum {dist:.2f} m from the goal")
            p = ctrl.position
            force = o.k_att * (target.position - p)
            v = elements - p
            rho = np.linalg.norm(v, axis=1)
            near = (rho < o.rho_0) & (rho > 1e-6)
            if near.any():
                r = rho[near]
                mag = o.k_rep * (1.0 / r - 1.0 / o.rho_0) / r**2
                force -= np.sum((v[near] / r[:, None]) * mag[:, None], axis=0)
            norm = float(np.linalg.norm(force))
            if norm < 1e-9:
                return run.end(Status.DEADLOCK, path, "zero force: a local minimum")
            nxt = None
            base_dir = math.atan2(force[1], force[0])
            # the force direction first, then turned ever further aside (sliding along walls)
            for turn in (0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5):
                direction = np.array([math.cos(base_dir + turn), math.sin(base_dir + turn)])
                step = min(o.step, dist)
                heading = math.atan2(direction[1], direction[0])
                want = target.yaw if dist < 2 * o.final_approach_radius else heading
                yaw = ctrl.yaw + float(
                    np.clip(wrap_angle(want - ctrl.yaw), -o.max_yaw_step, o.max_yaw_step)
                )
                cand_ctrl = Pose2(p[0] + step * direction[0], p[1] + step * direction[1], yaw)
                cand = cand_ctrl if held is None else held.base_for(cand_ctrl)
                if coll.first_collision(body, [pose, cand], o.resolution) is None:
                    nxt = cand
                    break
            if nxt is None:
                return run.end(Status.DEADLOCK, path, f"blocked {dist:.2f} m from the goal")
            pose = nxt
            path.append(pose)
        return run.end(Status.DEADLOCK, path, f"no arrival in {o.max_iterations} steps")
