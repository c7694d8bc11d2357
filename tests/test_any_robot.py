"""Any robot from its config: ``--robot FILE`` and ``robot:`` in a solve config reach the
planning footprint, the stances, the QP, physics and the saved plan; the second shipped robot
differs from the Aero in footprint and reach and plans (and verifies) a room."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tamp_chairs.cli import main
from tamp_chairs.domain import load_domain
from tamp_chairs.errors import DomainError
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import load_plan_and_domain
from tamp_chairs.robot import default_robot, load_robot
from tamp_chairs.solve import load_config, solve

from .conftest import ROOT, TINY

LONG = ROOT / "configs" / "robots" / "aero_long_reach.yaml"


def _reach(path: Path | None) -> float:
    """Distance from the left shoulder to the left grasp frame, arm stretched (q = 0) [m]."""
    robot = load_robot(path)
    q = np.zeros(robot.nq)
    shoulder = robot.frame_pose(q, "l_shoulder_link").translation
    hand = robot.frame_pose(q, robot.config.hands["left"].grasp).translation
    return float(np.linalg.norm(hand - shoulder))


def test_the_second_robot_differs_in_footprint_and_reach() -> None:
    aero, other = default_robot(), load_robot(LONG)
    assert aero.footprint == (0.70, 0.45) and other.footprint == (0.60, 0.52)
    assert other.envelope_body().outline.width == pytest.approx(0.52)
    assert _reach(LONG) - _reach(None) == pytest.approx(0.09, abs=0.005)
    assert other.joint_names == aero.joint_names


def test_the_domain_checks_the_start_against_the_chosen_robot(tmp_path: Path) -> None:
    # 0.24 m from the south wall: room for the Aero's 0.45 m width, not for 0.52 m
    text = TINY.replace("robot: {start: [5.0, 4.2, 180]}", "robot: {start: [5.0, 0.24, 0]}")
    path = tmp_path / "tiny.yaml"
    path.write_text(text)
    assert load_domain(path).robot.body().outline.width == pytest.approx(0.45)
    with pytest.raises(DomainError) as info:
        load_domain(path, robot=LONG)
    assert info.value.key == "robot.start"


@pytest.fixture(scope="module")
def long_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny room planned for the long-reach robot through a solve config's ``robot:``."""
    root = tmp_path_factory.mktemp("any_robot")
    (root / "tiny.yaml").write_text(TINY)
    (root / "robots").mkdir()
    (root / "robots" / "long.yaml").write_text(LONG.read_text())
    (root / "cfg.yaml").write_text("robot: robots/long.yaml\n")
    config = load_config(root / "cfg.yaml")
    assert config.robot == str(root / "robots" / "long.yaml")
    result = solve(root / "tiny.yaml", config=config, out_dir=root / "run", topview=False)
    assert result.success
    return root / "run" / "plan.json"


def test_the_plan_uses_the_robots_stances_and_records_it(long_plan: Path) -> None:
    data = json.loads(long_plan.read_text())
    assert data["robot_file"].endswith("long.yaml")
    domain, plan = load_plan_and_domain(long_plan)
    robot = domain.robot.model()
    assert robot.footprint == (0.60, 0.52)
    grasps = [a for a in plan.actions if a.type == "grasp"]
    assert grasps
    aero = default_robot()
    for a in grasps:
        base = Pose2(*plan.trajectory.base[a.start])
        chair = plan.chair_poses(a.start)[a.chair]
        in_chair = chair.inverse() @ base
        assert a.mode is not None
        ours = [robot.base_in_chair(a.mode), *robot.extra_stances(a.mode)]
        theirs = [aero.base_in_chair(a.mode), *aero.extra_stances(a.mode)]
        assert min(in_chair.distance(s) for s in ours) < 0.05
        assert min(in_chair.distance(s) for s in theirs) > 0.05


def test_robot_errors_are_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "tiny.yaml").write_text(TINY)
    bad = tmp_path / "bad_robot.yaml"
    bad.write_text(LONG.read_text().replace("footprint: [0.60, 0.52]", "footprint: [0.60]"))
    assert main(["solve", str(tmp_path / "tiny.yaml"), "--robot", str(bad), "--no-verify"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad_robot.yaml" in err and "footprint" in err
    (tmp_path / "cfg.yaml").write_text("robot: nowhere.yaml\n")
    assert main(["solve", str(tmp_path / "tiny.yaml"), "--config", str(tmp_path / "cfg.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cfg.yaml:1: robot" in err and "not found" in err


@pytest.mark.slow
@pytest.mark.physics
def test_the_long_reach_robot_verifies_in_physics(long_plan: Path) -> None:
    from tamp_chairs.verify import verify_file

    domain, _, verification = verify_file(long_plan)
    assert domain.robot.model().footprint == (0.60, 0.52)
    assert verification.success, verification.failures()


def test_a_plan_whose_robot_file_is_gone_is_refused(
    long_plan: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = json.loads(long_plan.read_text())
    data["robot_file"] = "gone/robot.yaml"
    bad = long_plan.parent / "gone_robot_plan.json"
    bad.write_text(json.dumps(data))
    out = tmp_path / "bag"
    assert main(["export", str(bad), "--rosbag", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "robot_file" in err and "gone/robot.yaml" in err
    assert not out.exists()
    bad.unlink()
