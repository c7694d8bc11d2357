"""Limits kept: the solve's time limit reaches every planner call, and no plan drives a joint
faster than its velocity limit."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from tamp_chairs import registry
from tamp_chairs.domain import load_domain
from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import Plan, PlanBuilder
from tamp_chairs.planning import BasePlanner, Budget, MotionProblem, SimilarityPlanner, Status
from tamp_chairs.posture import PaperScorer
from tamp_chairs.robot import default_robot
from tamp_chairs.solve import SolveConfig, SolveResult, solve

from .conftest import DOMAINS, walled_world

PAPER_ROOMS = ("school", "face_to_face", "u_shape")
ROBOT = Body.box("robot", 0.7, 0.45, 1.3)


def _velocity_ratios(plan: Plan) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per step: its duration [s], every joint's |Δq| [rad or m], and |Δq| / (dt v̄) where
    dt > 0 (``inf`` for a joint that moves in no time)."""
    tr = plan.trajectory
    assert tr.joints is not None and tr.joint_names is not None
    robot = default_robot()
    vmax = np.array([robot.velocity[robot.joints.q_index(n)] for n in tr.joint_names])
    dt = np.diff(np.array(tr.t))
    dq = np.abs(np.diff(np.array(tr.joints), axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(dq > 0, dq / (dt[:, None] * vmax), 0.0)
    return dt, dq, ratio


@pytest.fixture(scope="module", params=PAPER_ROOMS)
def paper_plan(request: pytest.FixtureRequest) -> SolveResult:
    """Each paper room solved once (seed 0, no verification)."""
    return solve(DOMAINS / f"{request.param}.yaml", seed=0)


@pytest.mark.slow
def test_no_sample_of_a_paper_plan_exceeds_a_joint_velocity_limit(
    paper_plan: SolveResult,
) -> None:
    dt, dq, ratio = _velocity_ratios(paper_plan.plan)
    assert paper_plan.success
    assert not np.any(dq[dt <= 0] > 0), "a joint moves between two samples of equal time"
    assert ratio.max() <= 1.0, f"up to {ratio.max():.3f} x a velocity limit"


@pytest.mark.slow
def test_the_times_of_a_paper_plan_never_decrease(paper_plan: SolveResult) -> None:
    t = np.array(paper_plan.plan.trajectory.t)
    assert t[0] == 0.0 and np.all(np.diff(t) >= 0)


@pytest.mark.slow
def test_the_time_limit_reaches_every_planner_call() -> None:
    """The dense room takes far longer than 1 s; planning stops soon after the limit (a map
    build once started, 0.3-0.4 s on an idle machine, is not cut short)."""
    res = solve(DOMAINS / "dense.yaml", config=SolveConfig(time_limit_s=1.0))
    assert res.report["timings"]["plan"] <= 1.6
    failed = [c for c in res.report["chairs"] if c["status"] == "failed"]
    assert all(c["failure"]["status"] == "budget_exhausted" for c in failed)


def _penned_world() -> World:
    """An 8 x 6 m room whose goal at (6.5, 4.5) is walled in: no planner can reach it."""
    return walled_world((8, 6), pen=(5.8, 3.8, 7.2, 5.2))


@pytest.fixture(params=registry.known("planner"))
def planner(request: pytest.FixtureRequest) -> BasePlanner:
    planner: BasePlanner = registry.get("planner", request.param)()
    return planner


@pytest.mark.parametrize("how", ["expires", "cancelled"])
def test_a_planner_stops_soon_after_its_budget_ends_mid_call(
    planner: BasePlanner, how: str
) -> None:
    problem = MotionProblem(_penned_world(), ROBOT, Pose2(1.5, 1.5, 0), Pose2(6.5, 4.5, 0))
    budget = Budget(0.4) if how == "expires" else Budget(60.0)
    timer = threading.Timer(0.4, budget.cancel)
    if how == "cancelled":
        timer.start()
    t0 = time.monotonic()
    try:
        res = planner.solve(problem, budget)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 <= 0.4 + 0.25
    assert res.status is not Status.EXACT


def test_a_motion_layer_uses_the_budget_of_its_block_only(tiny_domain: Path) -> None:
    d = load_domain(tiny_domain)
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer())
    spent = Budget(10.0)
    spent.cancel()
    start = d.robot.start
    goal = start @ Pose2(0.5, 0.0, 0.0)
    with m.within(spent):
        assert m.out_of_time
        res = m.paths.plan(start, goal)
        assert res.status is Status.TIMEOUT and m.paths.calls == 0
    assert not m.out_of_time
    assert m.paths.plan(start, goal)  # the answer cut short by the budget was not remembered


def test_a_solve_with_no_time_fails_every_chair_for_the_budget() -> None:
    res = solve(DOMAINS / "order_matters.yaml", config=SolveConfig(time_limit_s=1e-6))
    assert not res.success and res.plan.actions == []
    for c in res.report["chairs"]:
        assert (c["failure"]["stage"], c["failure"]["status"]) == ("chair", "budget_exhausted")


# -- the timing of joint motions ---------------------------------------------------------------
_TIMING = {"speed": 0.3, "speed_held": 0.2, "turn_rate": 0.6, "sample": 0.05}


def _builder(limits: list[float], fraction: float = 0.95) -> PlanBuilder:
    names = [f"j{i}" for i in range(len(limits))]
    plan = Plan("t", 0, "none", {})
    return PlanBuilder(
        plan,
        Pose2(),
        **_TIMING,
        joint_names=names,
        joints=[0.0] * len(limits),
        joint_velocity=limits,
        velocity_fraction=fraction,
    )


def test_joint_steps_are_stretched_to_the_velocity_limits_over_random_motions() -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        n = int(rng.integers(1, 8))
        limits = rng.uniform(0.05, 3.0, n)
        b = _builder(list(limits))
        waypoints = [[0.0] * n, *rng.normal(0.0, 0.5, (int(rng.integers(1, 20)), n)).tolist()]
        dt = float(rng.choice([0.0, 0.05, 0.1]))
        b.move_joints(waypoints, dt)
        tr = b.plan.trajectory
        assert tr.joints is not None
        steps = np.diff(tr.t)
        dq = np.abs(np.diff(np.array(tr.joints), axis=0))
        assert np.all(steps >= dt - 1e-12)
        assert np.all(dq <= 0.95 * limits * steps[:, None] + 1e-12)
        # the step is no longer than it needs: dt, or the most limited joint at 95 %
        need = np.maximum(dt, (dq / (0.95 * limits)).max(axis=1))
        np.testing.assert_allclose(steps, need, rtol=1e-12, atol=1e-12)


def test_a_joint_step_from_the_current_configuration_is_timed_from_it() -> None:
    b = _builder([1.0])
    b.joints = [0.5]  # the waypoints' first row says 0, the robot is at 0.5
    b.move_joints([[0.0], [0.0]], 0.1)
    assert b.time == pytest.approx(0.5 / 0.95)


@pytest.mark.parametrize(
    ("limits", "fraction"),
    [
        ([1.0, 0.0], 0.95),
        ([1.0, float("nan")], 0.95),
        ([1.0], 0.95),
        ([1.0, 1.0], 0.0),
        ([1.0, 1.0], 1.5),
    ],
)
def test_bad_velocity_limits_are_refused(limits: list[float], fraction: float) -> None:
    plan = Plan("t", 0, "none", {})
    with pytest.raises(ValueError):
        PlanBuilder(
            plan,
            Pose2(),
            **_TIMING,
            joint_names=["a", "b"],
            joints=[0.0, 0.0],
            joint_velocity=limits,
            velocity_fraction=fraction,
        )


def test_a_held_chair_never_moves_faster_than_the_held_speed(paper_plan: SolveResult) -> None:
    """A base that turns swings the chair it holds: the timing follows the chair too."""
    from tamp_chairs.geometry import Pose2
    from tamp_chairs.motion import MotionOptions

    traj = paper_plan.plan.trajectory
    limit = MotionOptions().base_speed_held
    t = np.array(traj.t)
    fastest = 0.0
    for k in range(1, len(t)):
        a, b = traj.held_pose[k - 1], traj.held_pose[k]
        if a is None or b is None or traj.held[k] != traj.held[k - 1] or t[k] <= t[k - 1]:
            continue
        if traj.base[k] == traj.base[k - 1]:
            continue  # the arms push the chair (timed by the joint limits), the base stands
        d = Pose2(*a).distance(Pose2(*b))
        fastest = max(fastest, d / (t[k] - t[k - 1]))
    assert fastest <= limit * 1.001


def test_a_held_chair_never_turns_faster_than_the_held_turn_rate(paper_plan: SolveResult) -> None:
    """A chair on casters turned fast lags the hand and swings on when the base stops: while
    a chair is held, the base turns at ``turn_rate_held`` at most (slower than empty)."""
    from tamp_chairs.geometry import Pose2
    from tamp_chairs.motion import MotionOptions

    traj = paper_plan.plan.trajectory
    o = MotionOptions()
    assert o.turn_rate_held < o.turn_rate
    t = np.array(traj.t)
    fastest = {True: 0.0, False: 0.0}
    for k in range(1, len(t)):
        if t[k] <= t[k - 1]:
            continue
        held = traj.held[k] is not None and traj.held[k] == traj.held[k - 1]
        turn = Pose2(*traj.base[k - 1]).yaw_error(Pose2(*traj.base[k]))
        fastest[held] = max(fastest[held], turn / (t[k] - t[k - 1]))
    assert o.turn_rate_held * 0.9 < fastest[True] <= o.turn_rate_held * 1.001
    assert o.turn_rate_held * 1.001 < fastest[False] <= o.turn_rate * 1.001
