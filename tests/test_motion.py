"""The parts of the motion layer: the room state, the body factory, the grasp kinematics and the
path service."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pinocchio as pin
import pytest

from tamp_chairs.domain import load_domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer, MotionOptions
from tamp_chairs.planning import (
    Budget,
    MotionProblem,
    MotionResult,
    PlannerRun,
    SimilarityPlanner,
    Status,
)
from tamp_chairs.posture import GraspMode, PaperScorer
from tamp_chairs.wholebody import ARMS, CasadiQP, WholeBodyResult

from .conftest import DOMAINS


class _CountingQP(CasadiQP):
    """The QP, counting its solves."""

    solves = 0

    def solve(
        self, q0: Any, targets: Mapping[str, pin.SE3], groups: Sequence[str] = ARMS
    ) -> WholeBodyResult:
        self.solves += 1
        return super().solve(q0, targets, groups)


def _layer(path: Path, wholebody: CasadiQP | None = None) -> MotionLayer:
    d = load_domain(path)
    return MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer(), None, wholebody)


def test_building_a_body_runs_no_qp() -> None:
    from tamp_chairs.robot import default_robot

    qp = _CountingQP(robot=default_robot())
    m = _layer(DOMAINS / "order_matters.yaml", qp)
    assert qp.solves == 0  # the robot with its arms at the reset posture: forward kinematics
    grasp = m.grasps.grasp(GraspMode.RIGHT)
    assert qp.solves == 1 and grasp.reachable and grasp.arms
    m.bodies.held("c0", grasp)
    m.bodies.carried(grasp)
    m.bodies.moving(m.bodies.held("c1", grasp))
    assert qp.solves == 1
    assert m.grasps.grasp(GraspMode.RIGHT) is grasp and qp.solves == 1  # kept
    # the robot that drives is the base plus one box per arm, said so
    assert len(m.bodies.robot.parts) == len(m.bodies.base.parts) + 2


def test_the_same_body_value_is_the_same_object() -> None:
    """So the collision world's store of query shapes (keyed by object) stops growing."""
    m = _layer(DOMAINS / "order_matters.yaml")
    grasp = m.grasps.grasp(GraspMode.TWO_ARM)
    a, b = m.bodies.held("c0", grasp), m.bodies.held("c1", grasp)
    assert a.body is b.body and a.id == "c0" and b.id == "c1"
    assert m.bodies.carried(grasp) is m.bodies.carried(m.grasps.grasp(GraspMode.TWO_ARM))
    assert m.bodies.moving(a) is m.bodies.moving(m.bodies.held("c0", grasp))
    assert m.bodies.moving(None) is m.bodies.robot
    n = m.bodies.count
    for mode in GraspMode:
        m.bodies.carried(m.grasps.grasp(mode))
    for mode in GraspMode:
        m.bodies.carried(m.grasps.grasp(mode))
    # new: the chair held with one hand (the same for right and left without arms) and the
    # robot carrying it from the right and from the left; two_arm was built already
    assert m.bodies.count == n + 3


def test_repeated_plans_with_a_held_chair_build_no_new_query_shapes(tiny_domain: Path) -> None:
    m = _layer(tiny_domain)
    start = m.room.pose("c0")
    with m.room.lifted("c0"):
        held = m.bodies.held("c0", m.grasps.grasp(GraspMode.TWO_ARM))
        base = held.base_for(start)
        m.paths.plan(base, base @ Pose2(0.2, 0.0, 0.0), held)
        queries = m.room.world.collision._queries
        n = len(queries)
        for k in range(3):
            m.paths.plan(base, base @ Pose2(0.3 + 0.1 * k, 0.0, 0.0), held)
            m.paths.turn(held, start, start @ Pose2(0.0, 0.0, 0.3))
        assert len(queries) == n  # the turn checks the planners' body
        assert m.paths.calls == 4


def test_a_lifted_chair_is_back_by_construction(tiny_domain: Path) -> None:
    m = _layer(tiny_domain)
    start = m.room.pose("c0")
    key = m.room.key()
    with pytest.raises(RuntimeError), m.room.lifted("c0"):
        assert "c0" not in m.room.world.names()
        raise RuntimeError("boom")
    assert m.room.pose("c0") == start and m.room.key() == key
    with m.room.lifted("c0") as lift:
        pass
    assert m.room.key() == key  # not set down: back where it stood
    there = start @ Pose2(0.5, 0.0, 0.0)
    with m.room.lifted("c0") as lift:
        with lift.let_go(there):
            assert "c0" in m.room.world.names() and m.room.pose("c0") == there
        assert "c0" not in m.room.world.names()
        lift.set_down(m.room.slot("c0"))
    assert m.room.pose("c0") == m.room.slot("c0") and m.room.in_slot("c0")


def test_the_plan_timing_comes_from_the_motion_options(tiny_domain: Path) -> None:
    from tamp_chairs.plan import Plan
    from tamp_chairs.robot import default_robot
    from tamp_chairs.wholebody import QPOptions

    d = load_domain(tiny_domain)
    opts = MotionOptions(
        base_speed=0.5, base_speed_held=0.25, turn_rate=0.9, turn_rate_held=0.4, sample_step=0.04
    )
    qp = CasadiQP(robot=default_robot(), options=QPOptions(dt=0.05))
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer(), opts, qp)
    b = m.builder(Plan("tiny", 0, "similarity", {}), d.robot.start)
    assert (b.speed, b.speed_held, b.turn_rate, b.sample) == (0.5, 0.25, 0.9, 0.04)
    assert b.turn_rate_held == 0.4
    assert m.grasps.step_s == 0.05  # a QP waypoint lasts the QP's step
    assert _layer(tiny_domain).grasps.step_s == 0.0  # no solver, no joint motions
    with pytest.raises(ValueError, match="one_arm_turns"):
        MotionOptions(one_arm_turns=())
    with pytest.raises(ValueError, match="base_speed"):
        MotionOptions(base_speed=0.0)


class _Hesitant(SimilarityPlanner):
    """Leaves every first try open; plans a straight motion otherwise."""

    def __init__(self) -> None:
        super().__init__()
        self.tries: list[bool] = []

    def search(self, problem: MotionProblem, budget: Budget, run: PlannerRun) -> MotionResult:
        self.tries.append(problem.first_try)
        if problem.goal.distance(problem.start) > 1.0:  # (refused)
            return run.end(Status.INFEASIBLE, [problem.start], "refused")
        if problem.first_try:
            run.stats.extra["left_out"] = "the rest"
            return run.end(Status.TIMEOUT, [problem.start], "the rest left to a later try")
        return run.end(Status.EXACT, [problem.start, problem.goal])


def test_inside_an_effort_block_every_path_is_a_first_try_whose_open_answer_is_kept_apart(
    tiny_domain: Path,
) -> None:
    """Within ``effort(n)`` the planner is asked for first tries; an answer left open cuts the
    block's work short (its failure may be none) and answers only first tries again: the same
    path asked outside the block is planned in full."""
    d = load_domain(tiny_domain)
    planner = _Hesitant()
    m = MotionLayer(d, d.robot.body(), planner, PaperScorer(), None, None)
    start = d.robot.start
    goal = start @ Pose2(0.3, 0.0, 0.0)
    with m.effort(8):
        assert not m.paths.cut_short
        assert m.paths.plan(start, goal).status is Status.TIMEOUT
        assert m.paths.cut_short and not m.paths.effort_spent and not m.out_of_time
        assert m.paths.plan(start, goal).status is Status.TIMEOUT  # kept: no second call
        assert planner.tries == [True] and m.paths.undecided == 2
    with m.effort(8):
        assert not m.paths.cut_short  # (a new block)
    assert not m.paths.cut_short
    assert m.paths.plan(start, goal)  # in full, not the first try's answer
    assert planner.tries == [True, False]
    refused = goal @ Pose2(1.5, 0.0, 0.0)
    assert not m.paths.plan(start, refused) and m.paths.failed == 2
    with m.effort(8):
        assert m.paths.plan(start, goal) and not m.paths.cut_short  # the full answers, kept
        assert not m.paths.plan(start, refused) and not m.paths.cut_short
    assert planner.tries == [True, False, False] and m.paths.failed == 2


def test_inside_an_effort_block_the_loops_stop_after_the_failures_it_allows(
    tiny_domain: Path,
) -> None:
    """After the one refused path that ``effort(1)`` allows, the layer is out of time and the
    next path is refused at once without the planner; outside the block it plans again."""
    m = _layer(tiny_domain)
    start = m.room.pose("c0")  # (a base pose inside the chair: refused)
    goal = start @ Pose2(0.5, 0.0, 0.0)
    with m.effort(1):
        assert not m.out_of_time
        assert not m.paths.plan(start, goal)
        assert m.out_of_time and m.paths.effort_spent and m.paths.failed == 1
        calls = m.paths.calls
        refused = m.paths.plan(start, goal @ Pose2(0.1, 0.0, 0.0))
        assert not refused and refused.message == "planning budget exhausted"
        assert m.paths.calls == calls and m.paths.failed == 1
    assert not m.out_of_time
    assert not m.paths.plan(start, goal @ Pose2(0.2, 0.0, 0.0))
    assert m.paths.failed == 2


def test_stow_stances_that_the_fixed_furniture_closes_are_left_out_before_any_motion() -> None:
    """chair_in_the_way: T0's back slot stands between two boxes, which close its side stances
    (p2, p3) whatever the chairs do; stow selection leaves them out with the box named, before
    any transport is planned (p1 is closed only by the chair in the way).  At the school's seats no stance is closed,
    and at double_desks' two seats a desk neither (the final push has no margin)."""
    from tamp_chairs.solve import SolveConfig

    cfg = SolveConfig()
    cases: tuple[tuple[str, str | None, dict[str, str]], ...] = (
        ("chair_in_the_way", "T0.back", {"p2": "box_w", "p3": "box_e"}),
        ("school", None, {}),
        ("double_desks", None, {}),
    )
    for name, slot, closed in cases:
        d = load_domain(DOMAINS / f"{name}.yaml")
        planner, scorer, qp = cfg.motion_plugins(d.robot.model())
        m = MotionLayer(d, d.robot.body(), planner, scorer, cfg.motion, qp)
        cid = next(c for c, s in d.assignment.items() if slot in (None, s))
        chairs = {c.id for c in d.chairs}
        with m.room.lifted(cid):
            sel = m.posture.stow_selection(cid, d.robot.start)
        shut = {
            ex.candidate.label: ex.blocking[0]
            for ex in sel.excluded
            if ex.blocking and not set(ex.blocking) & chairs
        }
        assert shut == closed, name
        assert m.posture.stow_blocked(d.slot_of(cid).pose) is None
        assert m.timings.as_dict().get("planning", 0.0) == 0.0
