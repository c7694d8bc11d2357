"""The planner contract, for every registered planner (built-ins, entry points, modules), and
the checker plugin authors run (:func:`tamp_chairs.testing.check_planner`) against planners that
break it."""

from __future__ import annotations

import time
from dataclasses import replace

import pytest

from tamp_chairs import registry
from tamp_chairs.geometry import Pose2
from tamp_chairs.planning import (
    BasePlanner,
    Budget,
    MotionProblem,
    MotionResult,
    PlannerRun,
    Status,
)
from tamp_chairs.testing import check_planner


@pytest.mark.parametrize("name", registry.known("planner"))
def test_every_registered_planner_keeps_the_contract(name: str) -> None:
    cls = registry.get("planner", name)
    assert cls.name == name
    check_planner(cls)


class StraightLine(BasePlanner):
    """A planner that keeps the contract: the straight segment, if it is free."""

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


def test_a_planner_that_keeps_the_contract_passes() -> None:
    check_planner(StraightLine)


@pytest.mark.parametrize(
    ("cls", "rule"),
    [
        (ReturnsNone, "returned None, not a MotionResult"),
        (Raises, "solve() raised RuntimeError: no path"),
        (IgnoresTheBudget, "a cancelled budget gave DEADLOCK, not TIMEOUT"),
        (Slow, "a cancelled budget was answered in"),
        (StopsShort, "the solution ends at"),
        (StartsElsewhere, "not at the start"),
        (ThroughTheTable, "the solution collides"),
        (NoEndpointCheck, "a start inside the table gave INFEASIBLE"),
        (NoName, "no class attribute `name`"),
    ],
)
def test_a_broken_planner_fails_with_the_rule_it_breaks(cls: type[BasePlanner], rule: str) -> None:
    with pytest.raises(AssertionError, match="breaks the planner contract") as err:
        check_planner(cls, quick_s=0.2)
    assert rule in str(err.value)


def test_a_class_that_is_not_a_planner_is_refused() -> None:
    with pytest.raises(
        AssertionError, match=r"not a subclass of tamp_chairs\.planning\.BasePlanner"
    ):
        check_planner(int)  # type: ignore[arg-type]


def test_options_that_the_planner_refuses_are_reported() -> None:
    cls = registry.get("planner", "similarity")
    with pytest.raises(AssertionError, match="raised"):
        check_planner(cls, options="not options")
