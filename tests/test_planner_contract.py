"""The planner contract, for every registered planner (built-ins, entry points, modules)."""

from __future__ import annotations

import pytest

from tamp_chairs import registry
from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.planning import BasePlanner, Budget, MotionProblem, MotionResult, Status

ROBOT = Body.box("robot", 0.7, 0.45, 1.3)


def _world() -> World:
    world = World((0, 0, 8, 6))
    for name, (lx, ly, x, y) in {
        "south": (8.2, 0.1, 4, -0.05),
        "north": (8.2, 0.1, 4, 6.05),
        "west": (0.1, 6, -0.05, 3),
        "east": (0.1, 6, 8.05, 3),
        "table": (0.7, 1.2, 4.0, 3.0),
    }.items():
        world.add(name, Body.box(name, lx, ly, 2.0), Pose2(x, y, 0))
    return world


@pytest.fixture(params=registry.known("planner"))
def planner(request: pytest.FixtureRequest) -> BasePlanner:
    cls = registry.get("planner", request.param)
    assert issubclass(cls, BasePlanner) and cls.name == request.param
    return cls()


def test_reaches_an_open_goal_exactly_without_collision(planner: BasePlanner) -> None:
    world = _world()
    start, goal = Pose2(1.5, 1.5, 0.0), Pose2(6.0, 1.5, 0.5)
    res = planner.solve(MotionProblem(world, ROBOT, start, goal), Budget(10.0))
    assert isinstance(res, MotionResult) and res.status is Status.EXACT and res
    assert res.path[0] == start and res.path[-1].is_close(goal, 1e-6, 1e-6)
    assert world.collision.first_collision(ROBOT, list(res.path), 0.02) is None
    assert res.stats.time_s >= 0


def test_invalid_start_and_goal_are_statuses_not_exceptions(planner: BasePlanner) -> None:
    world = _world()
    inside = Pose2(4.0, 3.0, 0.0)  # in the table
    res = planner.solve(MotionProblem(world, ROBOT, inside, Pose2(1.5, 1.5, 0)), Budget(2.0))
    assert res.status is Status.INVALID_START and not res and res.path
    res = planner.solve(MotionProblem(world, ROBOT, Pose2(1.5, 1.5, 0), inside), Budget(2.0))
    assert res.status is Status.INVALID_GOAL and not res


def test_a_cancelled_budget_is_respected(planner: BasePlanner) -> None:
    budget = Budget(10.0)
    budget.cancel()
    res = planner.solve(
        MotionProblem(_world(), ROBOT, Pose2(1.5, 1.5, 0), Pose2(6.0, 4.5, 0)), budget
    )
    assert isinstance(res, MotionResult) and res.status is not Status.EXACT
