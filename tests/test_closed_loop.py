"""Closed-loop execution: disturbances from strict files, the same result as the plain check
without them, and a replan that recovers a held chair pushed aside."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import load_plan_and_domain
from tamp_chairs.verify import VerifyOptions
from tamp_chairs.verify.disturbances import DisturbanceOptions, draw, load_disturbances
from tamp_chairs.verify.tracking import (
    ChairFollower,
    ExecuteOptions,
    cleared_correction,
    corrected_base,
)

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "tamp_chairs.cli", *args], capture_output=True, text=True
    )


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("push_forse_n: 3\n", "push_forse_n"),
        ("push_force_n: -3\n", "push_force_n"),
        ("chair_mass_spread: lots\n", "chair_mass_spread"),
    ],
)
def test_a_bad_disturbance_file_is_refused_with_its_file_and_key(
    tmp_path: Path, tiny_domain: Path, text: str, key: str
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("seed: 1\n" + text)
    r = _cli("execute", str(tiny_domain), "--disturbances", str(bad), "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    line = r.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line
    assert str(bad) in line and key in line
    assert not (tmp_path / "o").exists()  # refused before any planning


def test_shipped_disturbance_files_load() -> None:
    for f in sorted((ROOT / "configs" / "disturbances").glob("*.yaml")):
        load_disturbances(f)
    assert load_disturbances(ROOT / "configs" / "disturbances" / "none.yaml").none


def test_the_draw_is_seeded(tiny_plan: Path) -> None:
    domain, plan = load_plan_and_domain(tiny_plan)
    opts = load_disturbances(ROOT / "configs" / "disturbances" / "realistic.yaml")
    a = draw(opts, 3, domain, plan, VerifyOptions())
    assert a == draw(opts, 3, domain, plan, VerifyOptions())
    assert a != draw(opts, 4, domain, plan, VerifyOptions())
    start = a.starts["c0"]
    perceived = Pose2.from_array(plan.initial_chairs["c0"])
    assert start.distance(perceived) <= math.hypot(0.05, 0.05) + 1e-9
    assert draw(DisturbanceOptions(), 3, domain, plan, VerifyOptions()).starts["c0"] == perceived


def test_the_replan_window_is_checked_at_the_door() -> None:
    from tamp_chairs.errors import ConfigError
    from tamp_chairs.options import options_from_mapping

    assert (
        options_from_mapping(ExecuteOptions, {"replan_window_m": None}, "x").replan_window_m is None
    )
    for bad in (-0.5, True, "far"):
        with pytest.raises(ConfigError, match="replan_window_m"):
            options_from_mapping(ExecuteOptions, {"replan_window_m": bad}, "execute.options")


def test_the_correction_turns_the_base_about_the_chair() -> None:
    chair, base = Pose2(1.0, 2.0, 0.3), Pose2(0.4, 2.1, 0.3)
    in_base = chair.relative_to(base)
    moved = corrected_base(base, chair, 0.02, -0.01, 0.05)
    now = moved @ in_base
    assert now.distance(Pose2(1.02, 1.99, 0.0)) < 1e-9
    assert math.isclose(now.yaw, 0.35)
    follower = ChairFollower(ExecuteOptions(), 0.05)
    for _ in range(200):  # a lasting offset: the correction grows to its bound, never past
        follower.update(Pose2(0.0, 0.0, 0.0), Pose2(0.5, 0.0, 0.0))
    assert math.isclose(math.hypot(*follower.correction[:2]), ExecuteOptions().max_correction_m)
    assert follower.deviated


def test_the_correction_keeps_the_base_clear_of_a_wall() -> None:
    """A turn about the chair in front moves the base toward a wall at y = 1 m: the correction
    is cut to what leaves the base ``clearance_m`` from it; away from the wall, or where the
    plan's own base is nearer than that, it is kept or cut to keep the plan's clearance."""

    def clearance(pose: Pose2) -> float:  # a base 0.45 m wide, heading along x
        return 1.0 - (pose.y + 0.225)

    base, chair = Pose2(0.0, 0.7, 0.0), Pose2(0.6, 0.7, 0.0)
    toward = (0.0, 0.0, -0.1)  # the base swings about 6 cm toward the wall
    assert clearance(corrected_base(base, chair, *toward)) < 0.02
    cut = cleared_correction(toward, base, chair, clearance, 0.02)
    assert cut == pytest.approx((0.0, 0.0, -0.075))
    assert clearance(corrected_base(base, chair, *cut)) >= 0.02
    away = (0.0, -0.03, 0.1)
    assert cleared_correction(away, base, chair, clearance, 0.02) == away
    tight = Pose2(0.0, 0.765, 0.0)  # the plan itself 1 cm from the wall: no nearer
    assert cleared_correction(toward, tight, chair, clearance, 0.02) == (0.0, 0.0, 0.0)
    assert cleared_correction((0.0, -0.01, 0.0), tight, chair, clearance, 0.02) == (
        0.0,
        -0.01,
        0.0,
    )
    # with the body's reach known, a small correction skips the second query, same answers
    for corr in (toward, away, (0.0, -0.01, 0.0), (0.001, 0.0, 0.001)):
        for b in (base, tight, Pose2(0.0, 0.3, 0.0)):
            alone = cleared_correction(corr, b, chair, clearance, 0.02)
            assert cleared_correction(corr, b, chair, clearance, 0.02, reach=0.42) == alone


@pytest.mark.physics
def test_without_disturbances_closed_loop_is_the_plain_check(tiny_plan: Path) -> None:
    from tamp_chairs.execute import ExecutionRequest, execute_plan
    from tamp_chairs.verify import verify_plan

    domain, plan = load_plan_and_domain(tiny_plan)
    plain = verify_plan(domain, plan)
    closed = execute_plan(domain, plan, ExecutionRequest())
    assert closed.success == plain.success is True
    assert closed.execution is not None and closed.execution["replans"] == 0
    for cid, c in closed.chairs.items():
        assert c.success == plain.chairs[cid].success
        assert c.execution is not None and c.execution.replans == 0
        assert c.position_error_m < 0.05 and c.yaw_error_rad < math.radians(5)
    # the real-time factor is measured in the README (a shared CI machine makes it no test)


@pytest.mark.physics
def test_without_disturbances_a_chair_held_in_one_hand_ends_where_the_plan_puts_it() -> None:
    """``u_shape`` seed 15: c5, held in the left hand, lags the base in the transport's turn.
    With the correction's gain at 0.5 it and the chair swung against each other, the seat left
    the hand turning and ended 5-6 deg off its slot (the put-back did no better)."""
    from tamp_chairs.domain import load_domain
    from tamp_chairs.execute import ExecutionRequest, execute_plan
    from tamp_chairs.solve import solve

    domain = load_domain(ROOT / "domains" / "u_shape.yaml", seed=15)
    result = solve(domain, topview=False)
    assert result.success and result.plan is not None
    transports = [a.mode for a in result.plan.actions if a.type == "transport" and a.chair == "c5"]
    assert transports == ["left"]  # (the case this test is about)
    v = execute_plan(domain, result.plan, ExecutionRequest())
    assert v.execution is not None
    assert v.execution["replans"] == 0 and v.execution["put_back"] == 0
    for cid, c in v.chairs.items():
        assert c.success, (cid, c.reason)
        assert c.yaw_error_rad < math.radians(2.0), cid


@pytest.mark.physics
def test_a_large_push_on_a_held_chair_is_recovered_by_a_replan(tiny_plan: Path) -> None:
    from tamp_chairs.execute import ExecutionRequest, execute_plan

    domain, plan = load_plan_and_domain(tiny_plan)
    push = DisturbanceOptions(push_probability=1.0, push_force_n=40.0, push_duration_s=0.3)
    opened = execute_plan(domain, plan, ExecutionRequest(False, push))
    closed = execute_plan(domain, plan, ExecutionRequest(True, push))
    c_open, c_closed = opened.chairs["c0"], closed.chairs["c0"]
    assert c_open.execution is not None and c_open.execution.pushed
    assert c_open.position_error_m > 0.05 or c_open.yaw_error_rad > math.radians(5)
    ex = c_closed.execution
    assert ex is not None and ex.pushed and ex.replans >= 1
    assert ex.max_deviation_m > 0.08  # the push moved it well off the plan ...
    assert c_closed.position_error_m < 0.05 and c_closed.yaw_error_rad < math.radians(5)
    assert c_closed.success, c_closed.reason  # ... and the replan brought it into its slot
    assert not closed.robot_collisions


def test_experiments_execute_both_modes_with_the_same_disturbances(tmp_path: Path) -> None:
    from tamp_chairs.errors import ConfigError
    from tamp_chairs.experiments import load_experiment
    from tamp_chairs.experiments.execution import execution_table

    exp = load_experiment(ROOT / "configs" / "experiments" / "execute.yaml")
    trials = exp.trials()
    assert len(trials) == 3 * 20
    spec = trials[0].as_dict()["execute"]
    assert spec["modes"] == ["open_loop", "closed_loop"]
    assert spec["disturbances"]["push_force_n"] > 0
    text = (ROOT / "configs" / "experiments" / "execute.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        text.replace("../../domains", str(ROOT / "domains")).replace(
            "../disturbances/realistic.yaml", str(ROOT / "configs/disturbances/realistic.yaml")
        )
        + "  gains: 2\n"
    )
    with pytest.raises(ConfigError, match=r"bad\.yaml:\d+: execute\.gains"):
        load_experiment(bad)
    figures = {
        "chairs_in_slot": 7,
        "chairs_verified": 7,
        "chairs": 8,
        "robot_contacts": 0,
        "replans": 2,
        "rtf": 21.0,
    }
    records = [
        {
            "status": "ok",
            "layout": "school",
            "planner_name": "lattice",
            "execution": {"open_loop": {**figures, "replans": 0}, "closed_loop": figures},
        }
    ]
    table = execution_table(records)
    assert "open_loop: in slot" in table and "closed_loop: in slot" in table
    assert "| school | lattice | 1 | 87.5% | 87.5% | 0 | 0.00 | 21 / 21 | 87.5%" in table


@pytest.mark.physics
def test_a_chair_out_of_its_slot_is_noticed_and_put_back(tmp_path: Path) -> None:
    from tamp_chairs.domain import load_domain
    from tamp_chairs.execute import MotionReplanner
    from tamp_chairs.solve import SolveConfig, solve
    from tamp_chairs.verify.closed_loop import Execution
    from tamp_chairs.verify.disturbances import DisturbanceDraw

    from .conftest import arranged_tiny

    domain = load_domain(arranged_tiny(tmp_path))
    plan = solve(domain, topview=False).plan
    assert not plan.actions  # the chair is seen in its slot: nothing to do ...
    slot = domain.slot_of("c0").pose
    nudged = DisturbanceDraw(VerifyOptions(), starts={"c0": slot @ Pose2(-0.3, 0.1, 0.2)})
    robot = domain.robot.model()
    left = Execution(domain, plan, robot, nudged).run()  # open loop: it stays where it is
    assert not left.chairs["c0"].success
    replanner = MotionReplanner(domain, SolveConfig())
    v = Execution(domain, plan, robot, nudged, ExecuteOptions(), replanner).run()
    c = v.chairs["c0"]  # ... but it really stands 30 cm out: closed loop puts it back
    assert c.execution is not None and c.execution.put_back == 1
    assert c.success, c.reason


def test_the_rest_of_a_hold_is_retargeted_to_the_actual_grasp(tiny_plan: Path) -> None:
    import numpy as np

    from tamp_chairs.verify.closed_loop import retargeted
    from tamp_chairs.verify.timeline import Timeline

    _, plan = load_plan_and_domain(tiny_plan)
    names = list(plan.trajectory.joint_names or [])
    tl = Timeline(plan, names, np.zeros(len(names)))
    held = [j for j, c in enumerate(tl.held) if c == "c0"]
    resume = held[len(held) // 2]
    assert np.allclose(retargeted(tl, resume, "c0", Pose2()), tl.base[resume:])
    delta = Pose2(0.04, -0.03, 0.12)  # the chair sits off the planned grasp by this much
    rows = retargeted(tl, resume, "c0", delta)
    for j in range(resume, held[-1] + 1):  # the chair is still where the plan has it ...
        row = tl.held_pose[j]
        assert row is not None
        planned = Pose2.from_array(row)
        grasp = planned.relative_to(Pose2(*tl.base[j]))
        now = Pose2(*rows[j - resume]) @ grasp @ delta
        assert now.distance(planned) < 1e-9 and now.yaw_error(planned) < 1e-9
    after = rows[held[-1] + 1 - resume :]  # ... and the base returns to the plan's after it
    t_after = tl.t[held[-1] + 1 :]
    late = t_after - tl.t[held[-1]] >= 3.0
    assert np.allclose(after[late], tl.base[held[-1] + 1 :][late])


def test_disturbances_without_execution_are_refused(tmp_path: Path, tiny_domain: Path) -> None:
    none = ROOT / "configs" / "disturbances" / "none.yaml"
    r = _cli("solve", str(tiny_domain), "--disturbances", str(none), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "--execute" in r.stderr


class _Joint:
    """A stand-in for a PhysX joint: the last targets it was sent."""

    def __init__(self) -> None:
        self.target = math.nan
        self.velocity = math.nan

    def set_drive_target(self, v: float) -> None:
        self.target = v

    def set_drive_velocity_target(self, v: float) -> None:
        self.velocity = v


@pytest.mark.physics
def test_the_drives_follow_the_timeline_through_a_splice(tiny_plan: Path) -> None:
    """The driver sends what holds along a segment once, yet every joint's target is the
    timeline's interpolation at every step, also after a replan spliced new samples in."""
    from types import SimpleNamespace

    import numpy as np

    from tamp_chairs.verify.playback import _RobotDriver
    from tamp_chairs.verify.timeline import Inserted, Timeline

    _, plan = load_plan_and_domain(tiny_plan)
    names = list(plan.trajectory.joint_names or [])
    tl = Timeline(plan, names, np.zeros(len(names)))
    assert tl.moving_joints.any() and not tl.moving_joints.all()
    base = [_Joint() for _ in range(3)]
    arm = {n: _Joint() for n in names}
    driver = _RobotDriver(SimpleNamespace(base_joints=base, arm_joints=arm), tl)  # type: ignore[arg-type]

    def expect(t: float) -> None:
        k, a = tl.segment(t)
        last = k + 1 >= len(tl.t)
        b = tl.base[k] if last else tl.base[k] + a * (tl.base[k + 1] - tl.base[k])
        q = tl.joints[k] if last else tl.joints[k] + a * (tl.joints[k + 1] - tl.joints[k])
        assert [j.target for j in base] == pytest.approx(b, abs=1e-12)
        # (a joint creeping by under 1e-7 rad a step keeps its target until it speeds up)
        assert [arm[n].target for n in names] == pytest.approx(q, abs=1e-5)
        if not last:
            slope = (tl.base[k + 1] - tl.base[k]) / (tl.t[k + 1] - tl.t[k])
            assert [j.velocity for j in base] == pytest.approx(slope, abs=1e-9)

    dt = 1 / 120
    steps = int(tl.end / dt) + 60
    held = [j for j, c in enumerate(tl.held) if c is not None]
    k_splice = held[len(held) // 2]
    for i in range(steps):
        t = (i + 1) * dt
        mid = (tl.t[k_splice] + tl.t[k_splice + 1]) / 2
        if mid <= t and tl.revision == 0:  # a replan mid-segment: new samples from here on
            k, _ = tl.segment(t)
            resume = k + 10
            n = 5
            ins_t = t + 0.2 * np.arange(1, n + 1, dtype=np.float64)
            ins_base = tl.base[k] + np.outer(
                np.arange(1, n + 1, dtype=np.float64), [0.01, -0.01, 0.02]
            )
            inserted = Inserted(ins_t, ins_base, [tl.held_pose[k]] * n)
            tl.splice(k, inserted, resume, tl.base[resume:] + np.array([0.01, 0.0, 0.0]))
            steps += int(1.0 / dt)
        driver.drive(min(t, tl.end))
        expect(min(t, tl.end))
    assert tl.revision == 1
