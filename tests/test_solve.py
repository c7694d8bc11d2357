"""End to end: solve rooms, write the outputs, same seed same plan, collisions never pass."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from tamp_chairs import registry
from tamp_chairs.cli import main
from tamp_chairs.domain import load_domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import Plan
from tamp_chairs.planning import (
    BasePlanner,
    Budget,
    MotionProblem,
    MotionResult,
    MotionStats,
    Status,
)
from tamp_chairs.solve import SolveConfig, solve

from .conftest import DOMAINS, TINY


def _check_report(report: dict, domain_file: Path, seed: int | None = None) -> None:
    d = load_domain(domain_file, seed=seed)
    assert report["success"]
    for c in report["chairs"]:
        slot = d.slots[c["slot"]].pose
        final = Pose2.from_array(c["final_pose"])
        assert c["status"] == "arranged"
        assert final.distance(slot) <= 0.05 and final.yaw_error(slot) <= math.radians(5)


def test_tiny_room_chair_reaches_its_slot(tiny_domain: Path, tmp_path: Path) -> None:
    res = solve(tiny_domain, out_dir=tmp_path / "out")
    _check_report(res.report, tiny_domain)
    for name in ("plan.json", "report.json", "topview.png"):
        assert (tmp_path / "out" / name).stat().st_size > 0
    types = [a.type for a in res.plan.actions]
    assert types[0] == "approach" and types[1] == "grasp" and types[-1] == "release"
    assert "transport" in types and "stow" in types
    # the plan's final chair pose is the slot
    end = res.plan.chair_poses()["c0"]
    assert end.is_close(load_domain(tiny_domain).slot_of("c0").pose, 1e-6, 1e-6)
    # JSON round trip
    again = Plan.load(tmp_path / "out" / "plan.json")
    assert again.to_json() == json.loads((tmp_path / "out" / "plan.json").read_text())


def test_already_arranged_room_gives_an_empty_plan(tmp_path: Path) -> None:
    d = load_domain(DOMAINS / "school.yaml")
    chairs = "\n".join(
        f"  - {{id: {c.id}, pose: [{d.slot_of(c.id).pose.x}, {d.slot_of(c.id).pose.y}, "
        f"{math.degrees(d.slot_of(c.id).pose.yaw)}]}}"
        for c in d.chairs
    )
    assignment = ", ".join(f"{c.id}: {d.assignment[c.id]}" for c in d.chairs)
    text = (DOMAINS / "school.yaml").read_text()
    text = text.replace("chairs:\n  random: {count: 8, clearance: 0.4}", f"chairs:\n{chairs}")
    text = text.replace("assignment: auto", f"assignment: {{{assignment}}}")
    path = tmp_path / "arranged.yaml"
    path.write_text(text)
    res = solve(path)
    assert res.success
    assert res.plan.actions == []
    assert len(res.plan.trajectory) == 1


@pytest.mark.slow
@pytest.mark.parametrize("name", ["school", "face_to_face", "u_shape"])
def test_layouts_are_arranged(name: str, tmp_path: Path) -> None:
    assert (
        main(
            [
                "solve",
                str(DOMAINS / f"{name}.yaml"),
                "--seed",
                "0",
                "--no-verify",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    _check_report(json.loads((tmp_path / "report.json").read_text()), DOMAINS / f"{name}.yaml", 0)


@pytest.mark.slow
def test_same_seed_same_plan(tmp_path: Path) -> None:
    plans = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "tamp_chairs.cli",
                "solve",
                str(DOMAINS / "school.yaml"),
                "--seed",
                "1",
                "--no-verify",
                "--out",
                str(out),
            ],
            check=True,
            capture_output=True,
        )
        data = json.loads((out / "plan.json").read_text())
        plans.append((data["actions"], data["trajectory"]))
    assert plans[0] == plans[1]


class _Straight(BasePlanner):
    """A broken planner: claims the straight line is a solution."""

    name = "test_straight"

    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        return MotionResult(Status.EXACT, (problem.start, problem.goal), MotionStats())


def test_a_colliding_path_fails_the_chair_with_its_reason(tmp_path: Path) -> None:
    text = TINY.replace("[1.5, 3.8, 30]", "[3.0, 2.35, 90]")  # chair just north of the table
    text = text.replace("[5.0, 4.2, 180]", "[3.0, 0.3, 0]")  # robot south of the table
    path = tmp_path / "blocked.yaml"
    path.write_text(text)
    registry.register("planner", override=True)(_Straight)
    try:
        res = solve(path, config=SolveConfig(planner="test_straight"))
    finally:
        registry.unregister("planner", "test_straight")
    chair = res.report["chairs"][0]
    assert not res.success and chair["status"] == "failed"
    assert "path collides with" in chair["reason"] and "T0" in chair["reason"]
    assert res.plan.actions == []
