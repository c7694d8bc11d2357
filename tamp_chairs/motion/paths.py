"""Base paths: the planner plugin's answers, checked again with coal and kept, and the fixed
paths (a turn in place, the final push) checked the same way.

Every path a planner returns is checked again at ``resolution`` before it is accepted, so a
planner bug cannot slip a collision into a plan.  Every planner call gets the smaller of
``motion_time_s`` and what remains of the solve's budget (:meth:`PathService.within`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from tamp_chairs.geometry import Body, Pose2
from tamp_chairs.motion.bodies import BodyFactory
from tamp_chairs.motion.options import MotionOptions
from tamp_chairs.motion.room import RoomState
from tamp_chairs.motion.service import MotionService
from tamp_chairs.motion.timings import Timings
from tamp_chairs.planning import (
    BasePlanner,
    Budget,
    HeldChair,
    MotionProblem,
    MotionResult,
    MotionStats,
    Status,
)

__all__ = ["BUDGET_EXHAUSTED", "PathResult", "PathService"]

#: The message of a motion that was not planned because the solve's budget ran out.
BUDGET_EXHAUSTED = "planning budget exhausted"
_FIRST_TRY = "first try"  # (the cache key of an answer that a first try left open)


@dataclass(frozen=True)
class PathResult(MotionResult):
    """A :class:`~tamp_chairs.planning.MotionResult` with the bodies in the way when it failed:
    those a colliding step hits (``INFEASIBLE``), those the start or the goal is in
    (``INVALID_START``, ``INVALID_GOAL``), or those that enclose the start or the goal
    (``UNREACHABLE``); empty otherwise."""

    blocking: tuple[str, ...] = ()


class PathService(MotionService):
    """Plans, checks and keeps base paths in the current room.

    Args:
        room: the room (its obstacles now).
        bodies: the bodies that move.
        planner: the base-planner plugin.
        options: the motion options; this service reads ``resolution`` (between two
            collision checks [m]), ``motion_time_s`` (the cap on one planner call [s]),
            ``turn_step`` (of a turn in place [rad]) and ``push_step`` (of a push [m]).
        timings: where the time goes (phases ``planning`` and ``validation``).

    Attributes:
        calls: how many times the planner was called.
        failed: how many of the paths asked of :meth:`plan` were not found (answers kept from
            before not counted again).
        undecided: how many answers of :meth:`plan` were a first try's that left the question
            open (``stats.extra["left_out"]``), kept answers counted too.
    """

    def __init__(
        self,
        room: RoomState,
        bodies: BodyFactory,
        planner: BasePlanner,
        options: MotionOptions,
        timings: Timings,
    ) -> None:
        super().__init__(room, bodies, options, timings)
        self._planner = planner
        self._cache: dict[Any, PathResult] = {}
        self._budget = Budget()  # the solve's budget (unlimited outside :meth:`within`)
        self._effort: int | None = None  # the count of failed paths that ends :meth:`effort`
        self._undecided_at: int | None = None  # ``undecided`` where that block began
        self.calls = 0
        self.failed = 0
        self.undecided = 0

    @property
    def planner_name(self) -> str:
        """The name of the base-planner plugin."""
        return self._planner.name

    # -- the solve's budget ----------------------------------------------------------------------
    @contextmanager
    def within(self, budget: Budget) -> Iterator[None]:
        """Every planner call inside the block gets the smaller of ``motion_time_s`` and what
        remains of ``budget`` (the whole solve's); the previous budget is restored after it."""
        outer, self._budget = self._budget, budget
        try:
            yield
        finally:
            self._budget = outer

    @contextmanager
    def effort(self, failures: int | None) -> Iterator[None]:
        """Inside the block, :attr:`out_of_time` holds as well once ``failures`` more paths
        were not found (``None``: no such limit); a count, so the same room gives the same
        plan on any machine.  With a limit, every planner call is a first try
        (``MotionProblem.first_try``): the caller comes back to what the block leaves open."""
        outer = self._effort, self._undecided_at
        self._effort = None if failures is None else self.failed + failures
        self._undecided_at = None if failures is None else self.undecided
        try:
            yield
        finally:
            self._effort, self._undecided_at = outer

    @property
    def effort_spent(self) -> bool:
        """Whether the failures that :meth:`effort` allows are spent."""
        return self._effort is not None and self.failed >= self._effort

    @property
    def cut_short(self) -> bool:
        """Whether the work inside the :meth:`effort` block was cut short: its failures are
        spent, or a first try left a path undecided (a failure there may not be one)."""
        undecided = self._undecided_at is not None and self.undecided > self._undecided_at
        return self.effort_spent or undecided

    @property
    def out_of_time(self) -> bool:
        """Whether the refinement loops must stop: the solve's budget has expired, or the
        failures that :meth:`effort` allows are spent."""
        return self._budget.expired() or self.effort_spent

    # -- planned paths ---------------------------------------------------------------------------
    def plan(
        self,
        start: Pose2,
        goal: Pose2,
        held: HeldChair | None = None,
        local_m: float | None = None,
    ) -> PathResult:
        """A validated path from ``start`` to ``goal`` (carrying ``held``) with the planner;
        ``local_m``: the motion is local (:class:`~tamp_chairs.planning.MotionProblem`).

        Answers are kept for the same start, goal, held chair and room, so the backtracking of
        a sequencer does not plan the same motion twice."""
        key: tuple[Any, ...] = (
            tuple(round(v, 9) for v in (*start.as_list(), *goal.as_list())),
            None if held is None else (held.id, *held.in_base.as_list(), held.body),
            self._room.key(),
            local_m,
        )
        first_try = self._effort is not None
        cached = self._cache.get(key)
        if cached is None and first_try:  # a first try's open answer answers first tries only
            cached = self._cache.get((*key, _FIRST_TRY))
        if cached is not None:
            self.undecided += _undecided(cached)
            return cached
        if self.out_of_time:
            return PathResult(Status.TIMEOUT, (start,), MotionStats(), BUDGET_EXHAUSTED)
        result = self._plan(start, goal, held, local_m, first_try)
        if not result:
            self.failed += 1
        open_ = _undecided(result)
        self.undecided += open_
        if not self._budget.expired():  # an answer cut short by the solve's budget is not kept
            self._cache[(*key, _FIRST_TRY) if open_ else key] = result
        return result

    def _plan(
        self,
        start: Pose2,
        goal: Pose2,
        held: HeldChair | None,
        local_m: float | None,
        first_try: bool = False,
    ) -> PathResult:
        body = self._bodies.moving(held)
        robot = self._bodies.robot
        world = self._room.world
        problem = MotionProblem(
            world, robot, start, goal, held, body=body, local_m=local_m, first_try=first_try
        )
        t0 = time.perf_counter()
        result = self._planner.solve(problem, Budget(self._options.motion_time_s) & self._budget)
        self._timings.add("planning", time.perf_counter() - t0)
        self.calls += 1
        if not result:
            ends = {Status.INVALID_START: start, Status.INVALID_GOAL: goal}
            at = ends.get(result.status)
            hits = () if at is None else self._room.world.collision.collisions(body, at)
            if result.status is Status.UNREACHABLE:
                hits = tuple(result.stats.extra.get("enclosing", ()))
            return PathResult(result.status, result.path, result.stats, result.message, hits)
        if self.out_of_time:  # solved as time ran out: not worth validating, never used
            return PathResult(Status.TIMEOUT, result.path, result.stats, BUDGET_EXHAUSTED)
        return self.validate(body, result)

    # -- checks ----------------------------------------------------------------------------------
    def validate(self, body: Body, result: MotionResult) -> PathResult:
        """``result`` unchanged if its path is collision-free at ``resolution``, else the same
        path as ``INFEASIBLE`` with the obstacles hit (``blocking``, and with the place in its
        message)."""
        t0 = time.perf_counter()
        collision = self._room.world.collision
        hit = collision.first_collision(body, result.path, self._options.resolution)
        self._timings.add("validation", time.perf_counter() - t0)
        if hit is None:
            return PathResult(result.status, result.path, result.stats, result.message)
        msg = (
            f"path collides with {', '.join(hit.obstacles)} at "
            f"({hit.pose.x:.2f}, {hit.pose.y:.2f}) m"
        )
        return PathResult(Status.INFEASIBLE, result.path, result.stats, msg, hit.obstacles)

    def straight(self, body: Body, path: list[Pose2]) -> PathResult:
        """A fixed path of ``body`` checked at ``resolution``."""
        return self.validate(body, MotionResult(Status.EXACT, tuple(path), MotionStats()))

    def turn(self, held: HeldChair, chair_from: Pose2, chair_to: Pose2) -> PathResult:
        """The base turning the held chair about its centre from ``chair_from`` to ``chair_to``
        (same position), ``turn_step`` at a time, checked."""
        n = max(1, math.ceil(chair_from.yaw_error(chair_to) / self._options.turn_step))
        path = [held.base_for(chair_from.interpolate(chair_to, k / n)) for k in range(n + 1)]
        return self.straight(self._bodies.moving(held), path)

    def push(self, held: HeldChair, chair_from: Pose2, chair_to: Pose2) -> PathResult:
        """The base pushing the held chair straight from ``chair_from`` to ``chair_to``,
        ``push_step`` at a time, checked."""
        n = max(1, math.ceil(chair_from.distance(chair_to) / self._options.push_step))
        path = [held.base_for(chair_from.interpolate(chair_to, k / n)) for k in range(n + 1)]
        return self.straight(self._bodies.moving(held), path)


def _undecided(result: MotionResult) -> int:
    """1 if ``result`` is a first try's answer that left the question open, else 0."""
    return int(not result and "left_out" in result.stats.extra)
