"""The planner contract, for every registered planner (built-ins, entry points, modules), and
the checker plugin authors run (:func:`tamp_chairs.testing.check_planner`) against planners that
break it."""

from __future__ import annotations

import pytest

from tamp_chairs import registry
from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.planning import BasePlanner, Budget, MotionProblem, Status
from tamp_chairs.testing import check_planner

from .support.planners import (
    IgnoresTheBudget,
    NoEndpointCheck,
    NoName,
    NoSearch,
    Raises,
    ReturnsNone,
    Slow,
    StartsElsewhere,
    StopsShort,
    StraightLine,
    StraightSearch,
    ThroughTheTable,
)


@pytest.mark.parametrize("name", registry.known("planner"))
def test_every_registered_planner_keeps_the_contract(name: str) -> None:
    cls = registry.get("planner", name)
    assert cls.name == name
    check_planner(cls)


def test_a_planner_that_keeps_the_contract_passes() -> None:
    check_planner(StraightLine)


def test_a_planner_that_implements_only_the_search_keeps_the_contract() -> None:
    check_planner(StraightSearch)


def test_the_template_checks_the_endpoints_before_the_search() -> None:
    world = World((0.0, 0.0, 8.0, 6.0))
    world.add("table", Body.box("table", 1.0, 1.0, 0.75), Pose2(4.0, 3.0, 0.0))
    robot = Body.box("robot", 0.6, 0.5, 1.2)
    StraightSearch.searched.clear()
    planner = StraightSearch()
    bad_start = planner.solve(MotionProblem(world, robot, Pose2(4, 3, 0), Pose2(1, 1, 0)), Budget())
    bad_goal = planner.solve(MotionProblem(world, robot, Pose2(1, 1, 0), Pose2(4, 3, 0)), Budget())
    assert bad_start.status is Status.INVALID_START and "table" in bad_start.message
    assert bad_start.path == (Pose2(4, 3, 0),)
    assert bad_goal.status is Status.INVALID_GOAL
    assert bad_start.stats.collision_checks > 0 and bad_start.stats.time_s >= 0
    assert StraightSearch.searched == []
    assert planner.solve(MotionProblem(world, robot, Pose2(1, 1, 0), Pose2(1, 5, 0)), Budget())
    assert StraightSearch.searched == [Pose2(1, 1, 0)]


def test_a_planner_with_neither_search_nor_solve_is_refused() -> None:
    with pytest.raises(TypeError, match=r"NoSearch implements neither search\(\) nor solve"):
        NoSearch()


def test_a_prebuilt_moving_body_is_the_one_queried() -> None:
    world = World((0.0, 0.0, 8.0, 6.0))
    robot = Body.box("robot", 0.6, 0.5, 1.2)
    body = Body.box("robot+big", 2.0, 2.0, 1.2)
    problem = MotionProblem(world, robot, Pose2(1, 1, 0), Pose2(5, 3, 0), body=body)
    assert problem.moving_body() is body
    assert MotionProblem(world, robot, Pose2(1, 1, 0), Pose2(5, 3, 0)).moving_body() is robot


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
