"""The vector-similarity planner: Eq. (2) on hand-made cases, selection, deadlock handling."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.planning import (
    Budget,
    MotionProblem,
    SimilarityOptions,
    SimilarityPlanner,
    Status,
)
from tamp_chairs.planning.similarity import observation_points, select_direction, similarity_values

ROBOT = Body.box("robot", 0.7, 0.45, 1.3)


def test_eq2_hand_made() -> None:
    g = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    elements = np.array([[2.0, 0.0], [1.0, 1.0]])  # ahead, and at 45 degrees
    G = similarity_values(g, np.zeros(2), elements)
    s = math.sqrt(0.5)
    assert np.allclose(G, [1.0, s, 0.0, 0.0])  # negative similarities are clipped to 0
    assert np.allclose(similarity_values(g, np.zeros(2), np.zeros((0, 2))), 0.0)
    # the vectors start at the centre given (Eq. 4 uses the chair centre)
    from_chair = similarity_values(g, np.array([3.0, 0.0]), elements)
    assert np.allclose(from_chair, [0.0, 1 / math.sqrt(5), 1.0, 0.0])


def test_selection_takes_the_most_goalward_admissible_direction() -> None:
    g = observation_points(8)
    values = np.zeros(8)
    values[0] = 1.0  # straight ahead is blocked
    i = select_direction(g, values, np.array([1.0, 0.0]), 0.95)
    assert i in (1, 7)  # 45 degrees either side
    assert select_direction(g, np.ones(8), np.array([1.0, 0.0]), 0.95) == -1


def test_open_room_reaches_the_exact_goal() -> None:
    world = World((0, 0, 8, 6))
    goal = Pose2(6.0, 4.0, 1.0)
    res = SimilarityPlanner().solve(MotionProblem(world, ROBOT, Pose2(1, 1, 0), goal), Budget(5))
    assert res.status is Status.EXACT and res
    assert res.path[-1].is_close(goal, 1e-9, 1e-9)
    steps = [a.distance(b) for a, b in itertools.pairwise(res.path)]
    assert max(steps[:-1]) <= SimilarityOptions().alpha + 1e-9


def _trap() -> World:
    """A narrow pocket (0.6 m wide, 3 m deep) open toward -x; the goal lies behind its bottom."""
    world = World((0, 0, 10, 10))
    world.add("bottom", Body.box("bottom", 0.1, 1.2, 1.0), Pose2(6.0, 5.0, 0.0))
    world.add("top", Body.box("top", 3.0, 0.1, 1.0), Pose2(4.5, 5.35, 0.0))
    world.add("low", Body.box("low", 3.0, 0.1, 1.0), Pose2(4.5, 4.65, 0.0))
    return world


def test_deadlock_raises_the_threshold_then_reports_deadlock() -> None:
    problem = MotionProblem(_trap(), ROBOT, Pose2(5.4, 5.0, 0.0), Pose2(8.0, 5.0, 0.0))
    res = SimilarityPlanner(SimilarityOptions(similarity_threshold=0.85)).solve(problem, Budget(10))
    assert res.status is Status.DEADLOCK and not res
    assert res.stats.threshold_raises > 0
    assert res.message


def test_invalid_start_and_goal() -> None:
    world = _trap()
    bad = Pose2(6.0, 5.0, 0.0)
    p = SimilarityPlanner()
    assert p.solve(MotionProblem(world, ROBOT, bad, Pose2(1, 1, 0)), Budget(1)).status is (
        Status.INVALID_START
    )
    assert p.solve(MotionProblem(world, ROBOT, Pose2(1, 1, 0), bad), Budget(1)).status is (
        Status.INVALID_GOAL
    )


def test_options_are_validated() -> None:
    with pytest.raises(ValueError, match="similarity_threshold"):
        SimilarityOptions(similarity_threshold=1.5)
    with pytest.raises(ValueError, match="alpha"):
        SimilarityOptions(alpha=0.0)


def test_budget_composes_and_cancels() -> None:
    a, b = Budget(100.0), Budget(100.0, max_iterations=5)
    both = a & b
    assert not both.expired(3) and both.expired(5)
    a.cancel()
    assert both.expired(0)


def test_eq5_steps_the_held_chair_by_beta_and_keeps_it_rigid() -> None:
    """With a chair, Eq. (4) looks around the chair and Eq. (5) moves the chair's control point
    by beta per step (alpha is the base's step without a chair, Eq. 3); the base follows the
    chair rigidly through ``in_base``."""
    from tamp_chairs.planning import HeldChair

    world = World((0, 0, 10, 8))
    world.add("table", Body.box("table", 0.7, 1.2, 0.7), Pose2(5.0, 4.0, 0.0))
    held = HeldChair("c", Body.box("c", 0.5, 0.5, 0.9), Pose2(0.6, 0.0, 0.0))
    start, goal = Pose2(1.5, 4.0, 0.0), Pose2(8.0, 4.6, 0.0)
    problem = MotionProblem(world, ROBOT, start, goal, held)
    res = SimilarityPlanner().solve(problem, Budget(30))
    assert res.status is Status.EXACT, res.message
    chair = [held.pose(p) for p in res.path]
    beta = SimilarityOptions().beta
    steps = [a.distance(b) for a, b in itertools.pairwise(chair)]
    assert max(steps[:-1]) <= beta + 1e-9  # the last step is the straight final approach
    assert min(steps[:-1]) > 0.5 * beta  # it moves by beta, it does not creep
    for p, c in zip(res.path, chair, strict=True):  # rigid: the base is where the chair says
        assert held.base_for(c).is_close(p, 1e-9, 1e-9)
    body = problem.moving_body()
    assert all(not world.collision.in_collision(body, p) for p in res.path)


def test_eq3_turns_toward_the_step_direction_by_at_most_max_yaw_step() -> None:
    world = World((0, 0, 10, 8))
    start, goal = Pose2(1.0, 1.0, 0.0), Pose2(8.0, 6.0, math.pi / 2)
    res = SimilarityPlanner().solve(MotionProblem(world, ROBOT, start, goal), Budget(10))
    assert res.status is Status.EXACT
    o = SimilarityOptions()
    turns = [
        abs(math.remainder(b.yaw - a.yaw, 2 * math.pi))
        for a, b in zip(res.path, res.path[1:], strict=False)
    ]
    assert max(turns[:-1]) <= o.max_yaw_step + 1e-9
    # far from the goal the base heads where it steps (atan2 of the step direction)
    a, b = res.path[5], res.path[6]
    heading = math.atan2(b.y - a.y, b.x - a.x)
    assert (
        abs(math.remainder(b.yaw - heading, 2 * math.pi))
        <= abs(math.remainder(a.yaw - heading, 2 * math.pi)) + 1e-9
    )
