"""Planners for the tests: one that keeps the contract in each style (its own ``solve``, or
the template's ``search``), and broken ones, each breaking one rule of the contract."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import ClassVar

from tamp_chairs.geometry import Pose2
from tamp_chairs.planning import (
    BasePlanner,
    Budget,
    MotionProblem,
    MotionResult,
    MotionStats,
    PlannerRun,
    Status,
)


class StraightLine(BasePlanner):
    """A planner that keeps the contract: the straight segment, if it is free.  It overrides
    ``solve`` itself, as planners written before the template method did."""

    name = "straight_line_test"

    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        run = PlannerRun(problem)
        coll, body = problem.world.collision, problem.moving_body()
        bad = run.check_endpoints(lambda p: not coll.in_collision(body, p))
        if bad is not None:
            return bad
        if budget.expired():
            return run.end(Status.TIMEOUT, [problem.start], "budget expired")
        if coll.first_collision(body, [problem.start, problem.goal], 0.02) is None:
            return run.end(Status.EXACT, [problem.start, problem.goal])
        return run.end(Status.INFEASIBLE, [problem.start], "the straight line is blocked")


class ReturnsNone(StraightLine):
    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        return None  # type: ignore[return-value]


class Raises(StraightLine):
    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        raise RuntimeError("no path")


class IgnoresTheBudget(StraightLine):
    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        res = super().solve(problem, Budget())
        return res if res.status is not Status.INFEASIBLE else replace(res, status=Status.DEADLOCK)


class Slow(StraightLine):
    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        time.sleep(0.3)
        return super().solve(problem, budget)


class StopsShort(StraightLine):
    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        res = super().solve(problem, budget)
        return replace(res, path=(*res.path[:1], res.path[-1] @ Pose2(-0.1, 0, 0)))


class StartsElsewhere(StraightLine):
    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        res = super().solve(problem, budget)
        return replace(res, path=(Pose2(1.0, 1.0, 0.0), *res.path))


class ThroughTheTable(StraightLine):
    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        res = super().solve(problem, budget)
        if res.status is Status.EXACT:
            path = (res.path[0], Pose2(4.0, 3.0, 0.0), res.path[-1])
            return replace(res, path=path)
        return res


class NoEndpointCheck(StraightLine):
    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        res = super().solve(problem, budget)
        if res.status in (Status.INVALID_START, Status.INVALID_GOAL):
            return replace(res, status=Status.INFEASIBLE)
        return res


class NoName(StraightLine):
    name = ""


class StraightSearch(BasePlanner):
    """The same planner on the template method: only the search; ``solve`` checks the ends."""

    name = "straight_search_test"
    searched: ClassVar[list[Pose2]] = []

    def search(self, problem: MotionProblem, budget: Budget, run: PlannerRun) -> MotionResult:
        self.searched.append(problem.start)
        if budget.expired():
            return run.end(Status.TIMEOUT, [problem.start], "budget expired")
        coll, body = problem.world.collision, problem.moving_body()
        if coll.first_collision(body, [problem.start, problem.goal], 0.02) is None:
            return run.end(Status.EXACT, [problem.start, problem.goal])
        return run.end(Status.INFEASIBLE, [problem.start], "the straight line is blocked")


class NoSearch(BasePlanner):
    name = "no_search_test"


class Blind(BasePlanner):
    """Claims the straight line without any collision check (so the motion layer's check of
    every accepted path is what finds its collisions)."""

    name = "test_straight"

    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        return MotionResult(Status.EXACT, (problem.start, problem.goal), MotionStats())
