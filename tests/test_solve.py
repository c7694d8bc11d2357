"""End to end: solve rooms, write the outputs, same seed same plan, collisions never pass."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from tamp_chairs import registry
from tamp_chairs.cli import main
from tamp_chairs.domain import load_domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import Plan
from tamp_chairs.solve import SolveConfig, solve

from .conftest import DOMAINS, TINY
from .support.failures import nodes
from .support.planners import Blind


def _check_report(report: dict[str, Any], domain_file: Path, seed: int | None = None) -> None:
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
                "--no-html",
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
                "--no-html",
                "--out",
                str(out),
            ],
            check=True,
            capture_output=True,
        )
        data = json.loads((out / "plan.json").read_text())
        plans.append((data["actions"], data["trajectory"]))
    assert plans[0] == plans[1]


def test_a_colliding_path_fails_the_chair_with_its_reason(tmp_path: Path) -> None:
    text = TINY.replace("[1.5, 3.8, 30]", "[3.0, 2.35, 90]")  # chair just north of the table
    text = text.replace("[5.0, 4.2, 180]", "[3.0, 0.4, 0]")  # robot south of the table
    path = tmp_path / "blocked.yaml"
    path.write_text(text)
    registry.register("planner", override=True)(Blind)
    try:
        res = solve(path, config=SolveConfig(planner="test_straight"))
    finally:
        registry.unregister("planner", "test_straight")
    chair = res.report["chairs"][0]
    assert not res.success and chair["status"] == "failed"
    approaches = [f for f in nodes(chair["failure"]) if f["stage"] == "approach"]
    assert approaches and all(f["status"] == "collides" for f in approaches)
    assert any("T0" in f["blocking"] for f in approaches)
    assert "T0" in chair["reason"]
    assert res.plan.actions == []


#: T1's slot faces the north wall: the robot behind a chair stowed there (p1), or beside it
#: (p2, p3), would stand outside the room, whatever the chairs do; T0's slot is open.
CLOSED_SLOT = """\
name: closed_slot
room: {width: 7.0, depth: 5.0}
tables:
  - {id: T0, pose: [2.0, 1.0, 90], slots: [{side: front}]}
  - {id: T1, pose: [5.0, 3.9, 90], slots: [{side: front}]}
chairs:
  - {id: c0, pose: [5.0, 2.4, 0]}
assignment: auto
robot: {start: [0.8, 4.3, 0]}
"""


def test_an_automatic_assignment_leaves_out_a_slot_the_walls_close(tmp_path: Path) -> None:
    """The chair is nearer T1's slot, which the least-distance matching gives it, but no stow
    stance there fits in the room: it goes to T0's slot instead, is arranged there, and the
    plan records that assignment (what verify and execute read back)."""
    from tamp_chairs.motion import MotionLayer
    from tamp_chairs.planning import SimilarityPlanner
    from tamp_chairs.posture import PaperScorer
    from tamp_chairs.sequencer.slots import closed_slots

    path = tmp_path / "closed.yaml"
    path.write_text(CLOSED_SLOT)
    d = load_domain(path)
    assert d.assignment == {"c0": "T1.front"}
    motion = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer())
    assert closed_slots(d, motion) == ["T1.front"]
    res = solve(path, out_dir=tmp_path / "out")
    assert res.success and res.report["chairs"][0]["slot"] == "T0.front"
    final = Pose2.from_array(res.report["chairs"][0]["final_pose"])
    assert final.distance(d.slots["T0.front"].pose) <= 0.05
    saved = Plan.load(tmp_path / "out" / "plan.json")
    assert saved.assignment == {"c0": "T0.front"}


SEAT_PAIR = """\
name: seat_pair
room: {width: 7.0, depth: 5.0}
tables:
  - id: T0
    pose: [2.5, 1.0, 90]
    slots: [{side: front, offset: -0.27}, {side: front, offset: 0.27}]
  - {id: T1, pose: [5.5, 1.0, 90], slots: [{side: front}]}
chairs:
  - {id: c0, pose: [2.0, 3.0, 0]}
  - {id: c1, pose: [3.0, 3.0, 0]}
assignment: auto
robot: {start: [0.8, 4.3, 0]}
"""


def test_an_automatic_assignment_fills_one_of_two_seats_that_close_each_other(
    tmp_path: Path,
) -> None:
    """Two seats of one 1.2 m table, 0.54 m apart: the robot behind or beside a chair meets
    the chair in the other seat, so whichever is filled second cannot be (before, the
    least-distance matching gave the two chairs both, and one failed after 494 alternatives).
    The pair is found, and the chairs go to one of the seats and to T1's slot: both arranged.
    A slot far from the pair is not closed by it."""
    from tamp_chairs.motion import MotionLayer
    from tamp_chairs.planning import SimilarityPlanner
    from tamp_chairs.posture import PaperScorer
    from tamp_chairs.sequencer.slots import exclusive_pairs, open_slots

    path = tmp_path / "pair.yaml"
    path.write_text(SEAT_PAIR)
    d = load_domain(path)
    assert set(d.assignment.values()) == {"T0.front0", "T0.front1"}
    motion = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer())
    assert exclusive_pairs(d.slots, motion) == [("T0.front0", "T0.front1")]
    posture, slots = motion.posture, d.slots
    assert not posture.stow_blocked_by(slots["T1.front"].pose, slots["T0.front1"].pose)
    assert not posture.stow_blocked_by(slots["T0.front1"].pose, slots["T1.front"].pose)
    chosen = open_slots(d, motion).assignment
    assert sorted(chosen.values()) == ["T0.front1", "T1.front"]
    res = solve(path, out_dir=tmp_path / "out")
    assert res.success
    assert {c["slot"] for c in res.report["chairs"]} == {"T0.front1", "T1.front"}
    assert Plan.load(tmp_path / "out" / "plan.json").assignment == chosen
    # the routing sequencer, free to choose among 3 slots a chair, keeps to one seat too
    routing = SolveConfig(sequencer="routing", sequencer_options={"slot_candidates": 3})
    res = solve(path, config=routing, topview=False)
    assert res.success and "T1.front" in {c["slot"] for c in res.report["chairs"]}


def test_a_chair_given_a_closed_slot_fails_at_once_naming_each_stance(tmp_path: Path) -> None:
    """With the closed slot assigned explicitly, the chair fails before any motion is planned,
    with one failure per stow stance (each outside the room); exit status 1."""
    path = tmp_path / "closed.yaml"
    path.write_text(CLOSED_SLOT.replace("assignment: auto", "assignment: {c0: T1.front}"))
    res = solve(path)
    chair = res.report["chairs"][0]
    assert not res.success and chair["status"] == "failed"
    failure = chair["failure"]
    assert failure["stage"] == "stow selection"
    assert sorted(f["candidate"] for f in failure["children"]) == ["p1", "p2", "p3"]
    assert all(f["status"] == "outside_room" for f in failure["children"])
    assert "stow selection" in chair["reason"] and "outside room" in chair["reason"]
    assert res.report["timings"].get("planning", 0.0) == 0.0  # no motion was planned
    assert main(["solve", str(path), "--no-verify", "--out", str(tmp_path / "o")]) == 1


def test_a_seat_a_centimetre_off_the_legs_is_pushed_in_without_the_carry_margin(
    tmp_path: Path,
) -> None:
    """A seat 0.27 m off the middle of a 1.2 m table (two seats' place) leaves 1 cm between
    the chair and a leg.  The straight final push has no margin, as the pulls have none: the
    chair is stowed and verified in physics.  With the carry margin (5 cm) every push met the
    table, and 1294 alternatives failed in 39 s."""
    path = tmp_path / "legs.yaml"
    path.write_text(
        "name: seat_by_the_legs\n"
        "room: {width: 6.0, depth: 5.0}\n"
        "tables:\n"
        "  - {id: T0, pose: [3.0, 1.0, 90], slots: [{side: front, offset: -0.27}]}\n"
        "chairs:\n"
        "  - {id: c0, pose: [2.4, 3.2, 20]}\n"
        "assignment: auto\n"
        "robot: {start: [0.8, 4.3, 0]}\n"
    )
    res = solve(path, verify=True)
    assert res.success and res.report["verified"]
    _check_report(res.report, path)


def test_plan_carries_joint_trajectories_within_limits(tiny_domain: Path) -> None:
    from tamp_chairs.robot import default_robot

    robot = default_robot()
    res = solve(tiny_domain)
    traj = res.plan.trajectory
    assert traj.joints is not None and traj.joint_names == list(robot.joint_names)
    assert len(traj.joints) == len(traj.t)
    import numpy as np

    q = np.asarray(traj.joints)
    assert (q >= robot.lower - 1e-9).all() and (q <= robot.upper + 1e-9).all()
    grasp = next(a for a in res.plan.actions if a.type == "grasp")
    assert grasp.info["qp"]["status"] == "success"
    assert grasp.info["qp"]["pos_err_m"] < 5e-4 and grasp.info["qp"]["rot_err_rad"] < math.radians(
        0.1
    )
    # the arms move during the reach, and stay fixed while the chair is carried
    assert not np.allclose(q[grasp.start], q[grasp.end])
    transport = next(a for a in res.plan.actions if a.type == "transport")
    assert np.allclose(q[transport.start : transport.end + 1], q[transport.start])
    # the last part of the stow is pushed by the arms: the base stands still, the chair moves
    arm = [a for a in res.plan.actions if a.type == "stow" and a.info.get("phase") == "arm_push"]
    assert len(arm) == 1
    base = np.asarray(traj.base[arm[0].start : arm[0].end + 1])
    assert np.allclose(base, base[0])
    held = [p for p in traj.held_pose[arm[0].start : arm[0].end + 1] if p is not None]
    assert math.dist(held[0][:2], held[-1][:2]) > 0.05


def test_a_grasp_the_qp_cannot_reach_rejects_the_candidate(tiny_domain: Path) -> None:
    cfg = SolveConfig(wholebody_options={"max_iterations": 1})
    res = solve(tiny_domain, config=cfg)
    chair = res.report["chairs"][0]
    assert chair["status"] == "failed"
    # one per grasp candidate, each rejected by the QP; then the pulls and side pushes tried
    # when no grasp works, each rejected by the QP too
    children = chair["failure"]["children"]
    tried = [f for f in children if f["stage"] == "grasp"]
    moved = [f for f in children if f["stage"] == "reposition"]
    assert len(tried) + len(moved) == len(children) and len(moved) == 1
    assert all(not f["children"] for f in tried)
    assert moved[0]["children"] and all(
        f["status"] in ("max_iterations", "unreachable") for f in moved[0]["children"]
    )
    assert all(f["status"] in ("max_iterations", "unreachable") for f in tried)
    labels = {f["candidate"] for f in tried}
    assert {"p1", "p2", "p3"} <= labels and any("." in label for label in labels)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("name", ["school", "face_to_face", "u_shape"])
def test_every_selected_grasp_and_stow_converges(name: str, seed: int) -> None:
    """The QP converges (< 0.5 mm, 0.1 deg) for every grasp and stow the planner selects."""
    d = load_domain(DOMAINS / f"{name}.yaml", seed=seed)
    from tamp_chairs.motion import MotionLayer
    from tamp_chairs.planning import SimilarityPlanner
    from tamp_chairs.posture import GraspMode, PaperScorer
    from tamp_chairs.robot import default_robot
    from tamp_chairs.wholebody import CasadiQP

    m = MotionLayer(
        d, d.robot.body(), SimilarityPlanner(), PaperScorer(), None, CasadiQP(robot=default_robot())
    )
    modes = set()
    for c in d.chairs:
        sel = m.posture.grasp_selection(c.id, d.robot.start)
        modes |= {cand.mode for cand, _ in sel.ranked}
    assert modes
    for mode in modes | {GraspMode.TWO_ARM}:
        for result in (m.grasps.grasp(mode).joints, m.grasps.stow_push(mode)):
            assert result is not None and result
            assert result.pos_err_m < 5e-4 and result.rot_err_rad < math.radians(0.1)


def test_the_readme_examples_are_valid(tmp_path: Path) -> None:
    """The solve config and the annotated domain of the README load."""
    import re

    from tamp_chairs.solve import load_config

    readme = (DOMAINS.parent / "README.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", readme, flags=re.S)
    config = next(b for b in blocks if b.startswith("planner:"))
    (tmp_path / "config.yaml").write_text(config)
    cfg = load_config(tmp_path / "config.yaml")
    assert cfg.planner == "lattice" and cfg.sequencer == "graph"
    from tamp_chairs import registry

    planner = registry.create("planner", cfg.planner, cfg.planner_options)
    assert planner.options.fine_cell == 0.025 and planner.options.ompl.planner == "BITstar"
    domain = next(b for b in blocks if b.startswith("name: school"))
    (tmp_path / "room.yaml").write_text(domain)
    d = load_domain(tmp_path / "room.yaml")
    assert len(d.chairs) == 8 and len(d.tables) == 9


def test_the_solve_summary_gives_the_planning_time_and_the_whole_runs(
    tiny_domain: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    assert main(["solve", str(tiny_domain), "--no-verify", "--no-html", "--out", str(out)]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    timings = json.loads((out / "report.json").read_text())["timings"]
    assert "1/1 chairs arranged" in line
    assert f"planned in {timings['plan']:.1f} s ({timings['total']:.1f} s in all)" in line
