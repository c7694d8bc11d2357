"""Global SE(2) planning with OMPL for the base alone or the base with its held chair.

Validity is a coal query of the moving body (the robot, or robot and chair as one rigid body)
inside the room bounds.  The SO(2) weight of the SE(2) distance is set to the body's radius, so
the state-space distance bounds how far any point of the body moves; the validity-checking
resolution then follows from ``resolution`` [m] and cannot step over thin obstacles.
"""

from __future__ import annotations

import logging
import math
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from tamp_chairs.errors import BackendMissing
from tamp_chairs.geometry import Pose2
from tamp_chairs.planning.base import (
    BasePlanner,
    Budget,
    MotionProblem,
    MotionResult,
    PlannerRun,
    Status,
)
from tamp_chairs.ranges import Checked, at_least, nonnegative, one_of, positive
from tamp_chairs.registry import register

__all__ = ["OMPL_PLANNERS", "OmplOptions", "OmplPlanner"]

#: Planner names accepted by ``OmplOptions.planner`` (OMPL geometric planners).
OMPL_PLANNERS = (
    "RRTConnect",
    "RRT",
    "RRTstar",
    "InformedRRTstar",
    "SORRTstar",
    "BITstar",
    "AORRTC",
    "PRM",
    "PRMstar",
    "KPIECE1",
    "BKPIECE1",
    "LBKPIECE1",
    "FMT",
    "BFMT",
)
_OPTIMISING = {
    "RRTstar",
    "InformedRRTstar",
    "SORRTstar",
    "BITstar",
    "AORRTC",
    "PRMstar",
    "FMT",
    "BFMT",
    "PRM",
}

log = logging.getLogger(__name__)

_seeded: list[int] = []


def _ompl() -> tuple[Any, Any, Any]:
    try:
        with _signals_deferred("ompl" not in sys.modules):
            from ompl import base as ob
            from ompl import geometric as og
            from ompl import util as ou
    except ImportError as exc:  # pragma: no cover - ompl is a dependency
        raise BackendMissing("ompl", "the OMPL planner") from exc
    return ob, og, ou


@contextmanager
def _signals_deferred(first: bool) -> Iterator[None]:
    """With ``first``, a Ctrl-C or SIGTERM that comes during the block is handled after it:
    the interrupt its handler raises inside the first import of OMPL's compiled modules
    aborted the process instead of stopping the command cleanly."""
    if not first or threading.current_thread() is not threading.main_thread():
        yield
        return
    came: list[int] = []
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    kept = {s: h for s, h in handlers.items() if h is not None}  # (None: not set from Python)
    for s in kept:
        signal.signal(s, lambda signum, frame: came.append(signum))
    try:
        yield
    finally:
        for s, h in kept.items():
            signal.signal(s, h)
        if came:
            signal.raise_signal(came[0])


def seed_ompl(seed: int) -> bool:
    """Seed OMPL's global RNG; only the first call of a process takes effect (OMPL ignores a
    seed set after its first planner exists).  Returns whether this call set it."""
    _, _, ou = _ompl()
    if _seeded:
        return False
    ou.RNG.setSeed(int(seed))
    ou.setLogLevel(ou.LOG_WARN)
    _seeded.append(seed)
    return True


@dataclass(frozen=True)
class OmplOptions(Checked):
    """Options of the OMPL planner.

    Attributes:
        planner: OMPL geometric planner by name (see :data:`OMPL_PLANNERS`).
        max_iterations: the planner's work limit: evaluations of its termination condition,
            once per iteration of its loop (RRTConnect: one sample, one extension of each
            tree).  Deterministic: a call that ends here ends the same way on any machine.
            The default is a little under what a 5 s RRTConnect call that finds no path made
            on one idle core of the development machine (5100-6300 iterations in an open room
            with a walled-in goal, 4900-6800 in ``domains/dense.yaml``; the slowest call seen,
            robot and chair in ``school`` seed 1, took 7.3 s for 5000).
        time_s: safety cap on one call's wall time [s] (the budget may cut it shorter); about
            four times what ``max_iterations`` takes in the slowest call seen, so it ends a
            call only on a very slow or overloaded machine, and a plan is then no longer
            reproducible.
        resolution: largest motion of any point of the body between validity checks [m].
        simplify_passes: passes of vertex reduction and shortcutting over the solution path
            (0: keep the raw path).  Each pass costs about as many validity checks as the
            search itself; the first removes most of the detour.
        seed: OMPL's RNG seed (>= 1), set once per process before the first planner; every
            random number generator OMPL creates (each call's sampler and simplifier) is
            seeded with the next number of the sequence it starts.
        range: planner step range [m], 0 for OMPL's default.
    """

    planner: str = one_of(OMPL_PLANNERS, "RRTConnect")
    max_iterations: int = at_least(1, 5000)
    time_s: float = positive(30.0)
    resolution: float = positive(0.02)
    simplify_passes: int = nonnegative(1)
    seed: int = at_least(1, 1)  # OMPL refuses the seed 0
    range: float = nonnegative(0.0)


@register("planner")
class OmplPlanner(BasePlanner[OmplOptions]):
    """OMPL SE(2) planning (registered as ``ompl``); RRTConnect by default."""

    name = "ompl"

    #: What the caller can prove of a pose ``(x, y, yaw)`` [m, m, rad] of the problem's
    #: moving body, if it can (the lattice planner's map, for its fallback): ``True`` free of
    #: obstacles, ``False`` in collision, ``None`` not known (coal decides).  It must never be
    #: wrong; then the answers, and so the plans, are those of coal alone, only faster.
    known: Callable[[float, float, float], bool | None] | None = None

    def validity(self, problem: MotionProblem) -> Callable[[Pose2], bool]:
        """A pose is valid when the moving body is inside the room bounds and free of
        collisions (the endpoints' test and OMPL's state validity checker)."""
        check = self._checker(problem)
        return lambda p: check(p.x, p.y, p.yaw, p)

    def _checker(
        self, problem: MotionProblem
    ) -> Callable[[float, float, float, Pose2 | None], bool]:
        """:meth:`validity` of a pose ``(x, y, yaw)`` [m, m, rad], or of ``pose`` itself when
        it is given: what ``known`` proves, else the bounds and coal (for OMPL's states a pose
        is made only then)."""
        coll, body = problem.world.collision, problem.moving_body()
        known, inside = self.known, problem.world.bounds_test(body)

        def valid(x: float, y: float, yaw: float, pose: Pose2 | None) -> bool:
            proven = None if known is None else known(x, y, yaw)
            if proven is False:
                return False
            wrapped = (yaw + math.pi) % (2.0 * math.pi) - math.pi if pose is None else pose.yaw
            if not inside(x, y, wrapped):  # (the yaw as a Pose2 keeps it)
                return False
            return proven or not coll.in_collision(body, pose or Pose2(x, y, yaw))

        return valid

    def search(self, problem: MotionProblem, budget: Budget, run: PlannerRun) -> MotionResult:
        """Plan with OMPL within ``max_iterations``, or ``min(time_s, budget)`` as a safety cap;
        never raises on planning failure."""
        ob, og, _ou = _ompl()
        o = self.options
        seed_ompl(o.seed)
        stats = run.stats
        body = problem.moving_body()
        world = problem.world
        valid = self._checker(problem)

        space = ob.SE2StateSpace()
        bounds = ob.RealVectorBounds(2)
        x0, y0, x1, y1 = world.bounds
        bounds.setLow(0, x0)
        bounds.setHigh(0, x1)
        bounds.setLow(1, y0)
        bounds.setHigh(1, y1)
        space.setBounds(bounds)
        space.setSubspaceWeight(1, max(body.radius, 1e-3))
        setup = og.SimpleSetup(space)
        setup.setStateValidityChecker(lambda s: valid(s.getX(), s.getY(), s.getYaw(), None))
        si = setup.getSpaceInformation()
        si.setStateValidityCheckingResolution(
            min(0.5, o.resolution / max(space.getMaximumExtent(), 1e-9))
        )
        start, goal = space.allocState(), space.allocState()
        start.setXY(problem.start.x, problem.start.y)
        start.setYaw(problem.start.yaw)
        goal.setXY(problem.goal.x, problem.goal.y)
        goal.setYaw(problem.goal.yaw)
        setup.setStartAndGoalStates(start, goal, 1e-6)
        planner = getattr(og, o.planner)(si)
        if o.range > 0 and hasattr(planner, "setRange"):
            planner.setRange(o.range)
        setup.setPlanner(planner)
        if o.planner in _OPTIMISING:
            # optimising planners use their whole time otherwise: stop at a path within 30 % of
            # the straight-line cost
            objective = ob.PathLengthOptimizationObjective(si)
            objective.setCostThreshold(ob.Cost(1.3 * space.distance(start, goal)))
            setup.setOptimizationObjective(objective)
        limit = min(o.time_s, budget.remaining_s())
        if not limit > 0:
            return run.end(Status.TIMEOUT, [problem.start], "no time left in the budget")
        # one condition, evaluated once per iteration by the planning thread: it counts the
        # iterations (the deterministic limit) and checks the caps in seconds and the cancel flag
        cap = Budget(limit) & budget
        count = 0
        ended_by = ""  # "": the planner stopped by itself (solved, or nothing left to try)

        def stop() -> bool:
            nonlocal count, ended_by
            count += 1
            if count > o.max_iterations:
                ended_by = "iterations"
            elif cap.expired():
                ended_by = "time"
            return bool(ended_by)

        status = setup.solve(ob.PlannerTerminationCondition(stop))
        stats.iterations = min(count, o.max_iterations)
        stats.extra["ended_by"] = ended_by or "planner"
        if ended_by == "time":
            log.warning(
                "OMPL %s stopped by a cap in seconds (%.1f s or the budget) after %d of %d "
                "iterations: this plan may differ from run to run",
                o.planner,
                limit,
                count,
                o.max_iterations,
            )
        name = status.asString() if hasattr(status, "asString") else str(status)
        if not setup.haveExactSolutionPath():
            kind = (
                Status.TIMEOUT
                if "timeout" in name.lower() or "approx" in name.lower()
                else (Status.INFEASIBLE)
            )
            why = (
                f"{limit:.1f} s (a cap in seconds)"
                if ended_by == "time"
                else f"{stats.iterations} iterations"
            )
            return run.end(kind, [problem.start], f"OMPL {o.planner} found no path in {why}")
        if o.simplify_passes and not budget.expired():
            # a pass runs to its end (OMPL's simplifiers take no termination condition), but
            # none starts once the budget has expired
            simplifier = og.PathSimplifier(si)
            path = setup.getSolutionPath()
            for _ in range(o.simplify_passes):
                if budget.expired():
                    break
                simplifier.reduceVertices(path)
                simplifier.ropeShortcutPath(path)
            simplifier.collapseCloseVertices(path)
        path = setup.getSolutionPath()
        poses = [
            Pose2(s.getX(), s.getY(), s.getYaw())
            for s in (path.getState(i) for i in range(path.getStateCount()))
        ]
        poses[0], poses[-1] = problem.start, problem.goal
        return run.end(Status.EXACT, poses)
