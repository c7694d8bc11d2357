"""The ROS 2 bag export: the bag read back (rosbags) against plan.json, both storages; bad
input is one line, exit 2, and nothing written."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tamp_chairs.cli import main
from tamp_chairs.robot import default_robot


def _read(bag: Path) -> dict[str, list[tuple[int, Any]]]:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    out: dict[str, list[tuple[int, Any]]] = {}
    with Reader(bag) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, store.deserialize_cdr(raw, conn.msgtype)))
    return out


def _yaw(q: Any) -> float:
    return 2 * math.atan2(q.z, q.w)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_bag_holds_the_plan(
    tiny_plan: Path, tmp_path: Path, storage: str, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "bag"
    assert main(["export", str(tiny_plan), "--rosbag", str(out), "--storage", storage]) == 0
    suffix = ".mcap" if storage == "mcap" else ".db3"
    assert (out / f"bag{suffix}").is_file() and (out / "metadata.yaml").is_file()
    plan = json.loads(tiny_plan.read_text())
    tr, actions = plan["trajectory"], plan["actions"]
    msgs = _read(out)

    # tf: map -> base_link at every sample, stamped with the plan's time
    tf = msgs["/tf"]
    assert len(tf) == len(tr["t"])
    for (stamp, m), t, b in zip(tf, tr["t"], tr["base"], strict=True):
        x = m.transforms[0]
        assert (x.header.frame_id, x.child_frame_id) == ("map", "base_link")
        assert stamp == round(t * 1e9)
        p = x.transform.translation
        assert math.isclose(p.x, b[0], abs_tol=1e-9) and math.isclose(p.y, b[1], abs_tol=1e-9)
        d = (_yaw(x.transform.rotation) - b[2] + math.pi) % (2 * math.pi) - math.pi
        assert abs(d) < 1e-9

    # one base path and one joint trajectory per action, over the action's slice
    paths = [m for _, m in msgs["/plan/base_path"]]
    joints = [m for _, m in msgs["/plan/joint_trajectory"]]
    assert len(paths) == len(joints) == len(actions)
    robot = default_robot()
    arm_names = {
        robot.joint_names[i]
        for g in ("lift", "waist", "left_arm", "right_arm")
        for i in robot.groups[g]
    }
    names = [n for n in tr["joint_names"] if n in arm_names]
    cols = [tr["joint_names"].index(n) for n in names]
    assert len(names) == 18 and not any(n.startswith("neck") for n in names)
    for a, path, jt in zip(sorted(actions, key=lambda a: a["start"]), paths, joints, strict=True):
        span = range(a["start"], a["end"] + 1)
        assert len(path.poses) == len(span)
        xy = np.array([[p.pose.position.x, p.pose.position.y] for p in path.poses])
        assert np.allclose(xy, np.array(tr["base"])[list(span), :2])
        assert list(jt.joint_names) == names
        q = np.array([pt.positions for pt in jt.points])
        assert np.allclose(q, np.array(tr["joints"])[list(span)][:, cols])
        t0 = tr["t"][a["start"]]
        last = jt.points[-1].time_from_start
        assert math.isclose(last.sec + last.nanosec * 1e-9, tr["t"][a["end"]] - t0, abs_tol=1e-8)

    # markers: the room once (walls, the table), the chairs at the start and where they move
    ((_, room),) = msgs["/plan/room"]
    assert {m.text for m in room.markers} >= {"T0", "wall_south", "wall_north"}
    chairs = msgs["/plan/chairs"]
    first = {m.text: m for m in chairs[0][1].markers}
    start = plan["initial_chairs"]["c0"]
    assert math.isclose(first["c0"].pose.position.x, start[0], abs_tol=1e-9)
    final = {m.text: m for m in chairs[-1][1].markers}["c0"]
    end = [p for p in tr["held_pose"] if p is not None][-1]
    assert math.isclose(final.pose.position.x, end[0], abs_tol=1e-9)
    assert math.isclose(final.pose.position.y, end[1], abs_tol=1e-9)
    assert len(chairs) > 2
    assert "messages" in capsys.readouterr().out


def test_bad_plan_is_one_line_and_writes_nothing(
    tiny_plan: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = json.loads(tiny_plan.read_text())
    data["trajectory"]["t"][3] = -5.0
    bad = tiny_plan.parent / "bad_plan.json"
    bad.write_text(json.dumps(data))
    out = tmp_path / "bag"
    assert main(["export", str(bad), "--rosbag", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "trajectory.t[" in err
    assert not out.exists() and list(tmp_path.iterdir()) == []
    bad.unlink()


def test_existing_out_is_refused(
    tiny_plan: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "bag"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["export", str(tiny_plan), "--rosbag", str(out)]) == 2
    assert "exists already" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_room_markers_hold_obstacles_and_keep_clear() -> None:
    from tamp_chairs.domain import load_domain
    from tamp_chairs.export.rosbag import _Messages, _room_markers

    from .conftest import DOMAINS

    d = load_domain(DOMAINS / "lecture_room.yaml")
    by_text = {m.text: m for m in _room_markers(_Messages(), d).markers}
    assert by_text["pillar_w"].type == 3 and by_text["cabinet"].type == 1  # CYLINDER, CUBE
    assert math.isclose(by_text["pillar_w"].scale.x, 0.5) and by_text["door"].ns == "keep_clear"
    assert sum(1 for m in by_text.values() if m.ns == "walls") == 6  # the L's six walls
