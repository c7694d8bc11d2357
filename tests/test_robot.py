"""The Aero model: config, URDF, pinocchio model, groups, footprint, grasp and push frames."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from tamp_chairs.errors import ConfigError
from tamp_chairs.geometry import Pose2
from tamp_chairs.robot import (
    FREE_COLOUR,
    FREE_LABEL,
    AeroRobot,
    ChairGeometry,
    GraspMode,
    css_colour,
    default_config_path,
    load_robot,
    read_robot_config,
    write_urdf,
)

ROOT = Path(__file__).resolve().parents[1]
#: the joint tree of the SEED-Noid-Mover typeF (the Aero's successor) from its URDF
REFERENCE = Path(__file__).resolve().parent / "data" / "aero_typef_kinematics.yaml"


@pytest.fixture(scope="module")
def robot() -> AeroRobot:
    return load_robot()


def test_repo_config_is_the_packaged_config() -> None:
    repo = ROOT / "configs" / "robots" / "aero.yaml"
    assert repo.read_bytes() == default_config_path().read_bytes()
    assert load_robot(repo).nq == load_robot().nq


def test_model_has_the_groups_and_sizes(robot: AeroRobot) -> None:
    assert robot.nq == 21
    sizes = {name: len(idx) for name, idx in robot.groups.items()}
    assert sizes == {"lift": 1, "waist": 3, "left_arm": 7, "right_arm": 7, "neck": 3}
    all_idx = sorted(i for idx in robot.groups.values() for i in idx)
    assert all_idx == list(range(robot.nq))
    q = robot.reset_configuration()
    assert robot.joints.within_limits(q)


def test_joints_match_the_reference_tree(robot: AeroRobot) -> None:
    ref = {j["name"]: j for j in yaml.safe_load(REFERENCE.read_text())["joints"]}
    ours = {j.name: j for j in robot.config.movable_joints}
    for name in ours:
        if name == "lifter_joint":
            continue
        r = ref[name]
        assert ours[name].xyz == pytest.approx(r["xyz"])
        assert ours[name].axis == pytest.approx(r["axis"], abs=1e-6)
        i = robot.joints.q_index(name)
        assert robot.lower[i] == pytest.approx(r["limit"]["lower"])
        assert robot.upper[i] == pytest.approx(r["limit"]["upper"])
        assert robot.velocity[i] == pytest.approx(r["limit"]["velocity"])


def test_lifter_and_shoulder_heights(robot: AeroRobot) -> None:
    """The lifter (one prismatic joint) raises the waist from 0.42 to 0.92 m and the shoulders
    from 0.87 to 1.37 m above the floor."""
    q = np.zeros(robot.nq)
    lift = robot.joints.q_index("lifter_joint")
    for travel, waist, shoulder in ((0.0, 0.42, 0.87), (0.5, 0.92, 1.37)):
        q[lift] = travel
        assert robot.frame_pose(q, "waist_link").translation[2] == pytest.approx(waist)
        z = robot.frame_pose(q, "l_shoulder_link").translation[2]
        assert z == pytest.approx(shoulder, abs=0.005)
    assert robot.upper[lift] - robot.lower[lift] == pytest.approx(0.50)


def test_urdf_is_written_and_parses(robot: AeroRobot, tmp_path: Path) -> None:
    out = write_urdf(tmp_path / "sub" / "aero.urdf")
    text = out.read_text()
    assert text == robot.urdf()
    root = ET.fromstring(text)
    assert root.tag == "robot"
    assert len(root.findall("joint")) == len(robot.config.joints)
    assert len(root.findall("link/collision")) == len(robot.config.collision_boxes)
    model = pin.buildModelFromXML(text)
    assert model.nq == robot.nq


def test_hand_frames_are_distinct_and_mirrored(robot: AeroRobot) -> None:
    q = robot.reset_configuration()
    poses = robot.hand_poses(q)
    left, right = poses["left"].translation, poses["right"].translation
    assert left[1] > 0.15 and right[1] < -0.15
    assert left == pytest.approx(right * np.array([1, -1, 1]), abs=1e-5)
    assert robot.hand_frame("left") != robot.hand_frame("right")
    with pytest.raises(ConfigError, match="unknown hand"):
        robot.hand_frame("middle")


def test_unknown_group_lists_the_groups(robot: AeroRobot) -> None:
    with pytest.raises(ConfigError, match="left_arm"):
        robot.joints.group_indices(["tail"])


def test_planning_body_and_footprint(robot: AeroRobot) -> None:
    assert robot.footprint == (0.70, 0.45)
    body = robot.planning_body()
    assert body.outline.length == pytest.approx(0.72)
    assert body.outline.width == pytest.approx(0.45)
    assert body.outline.pose.x == pytest.approx(0.018)
    base = body.parts[0]
    assert (base.box.length, base.box.width) == pytest.approx((0.72, 0.45))
    assert base.z_max == pytest.approx(0.075 + 0.0375 + 0.149 / 2)
    for part in body.parts:
        assert 0.0 <= part.z_min < part.z_max < 1.8
    # the torso stands above the base, over the lifter
    assert max(p.z_max for p in body.parts) > 1.0 + robot.reset_configuration()[0]


@pytest.mark.parametrize("mode", GraspMode)
def test_grasp_points_lie_on_the_backrest(robot: AeroRobot, mode: GraspMode) -> None:
    chair = ChairGeometry()
    base = robot.base_in_chair(mode)
    targets = robot.grasp_targets(mode)
    assert set(targets) == set(mode.sides)
    assert targets.keys() == robot.grasp_targets(mode.value).keys()
    to_chair = pin.SE3(pin.rpy.rpyToMatrix(0, 0, base.yaw), np.array([base.x, base.y, 0.0]))
    for target in targets.values():
        p = (to_chair * target).translation
        rear, front = chair.backrest_x
        assert rear <= p[0] <= front
        assert abs(p[1]) <= chair.width / 2
        assert chair.seat_height < p[2] <= chair.height


def test_default_base_poses() -> None:
    r = load_robot()
    assert r.base_in_chair("two_arm") == Pose2(-0.70, 0.0, 0.0)
    assert r.base_in_chair("right") == Pose2(-0.45, 0.50, 0.0)
    assert r.base_in_chair("left") == Pose2(-0.45, -0.50, 0.0)
    with pytest.raises(ConfigError, match="two_arm"):
        r.base_in_chair("three_arm")


def test_targets_follow_the_base_and_chair(robot: AeroRobot) -> None:
    """Moving the base by d in the chair frame moves the targets by -d in the base frame; a
    taller chair raises them."""
    nominal = robot.grasp_targets("two_arm")
    moved = robot.grasp_targets("two_arm", Pose2(-0.72, 0.01, 0.0))
    for s in nominal:
        delta = moved[s].translation - nominal[s].translation
        assert delta == pytest.approx([0.02, -0.01, 0.0])
    turned = robot.grasp_targets("two_arm", Pose2(-0.70, 0.0, math.radians(5)))
    angle = np.linalg.norm(pin.log3(turned["left"].rotation.T @ nominal["left"].rotation))
    assert angle == pytest.approx(math.radians(5))
    tall = robot.grasp_targets("two_arm", chair=ChairGeometry(height=1.0))
    assert tall["left"].translation[2] - nominal["left"].translation[2] == pytest.approx(0.1)


@pytest.mark.parametrize("mode", ["right", "left"])
def test_push_targets_move_forward(robot: AeroRobot, mode: str) -> None:
    chair = ChairGeometry()
    start = robot.push_targets(mode, 0.0)[mode]
    end = robot.push_targets(mode, 0.10)[mode]
    assert end.translation - start.translation == pytest.approx([0.10, 0.0, 0.0])
    base = robot.base_in_chair(mode)
    x_chair = start.translation[0] + base.x
    assert x_chair == pytest.approx(chair.backrest_x[0])
    advanced = robot.grasp_targets(mode, advance=0.05)[mode]
    held = robot.grasp_targets(mode)[mode]
    assert advanced.translation - held.translation == pytest.approx([0.05, 0.0, 0.0])


def test_chair_geometry_is_checked() -> None:
    with pytest.raises(ValueError, match="seat_height"):
        ChairGeometry(seat_height=1.0)
    with pytest.raises(ValueError, match="width"):
        ChairGeometry(width=-0.5)
    with pytest.raises(ValueError, match="depth"):
        ChairGeometry(depth="wide")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="base_height"):
        ChairGeometry(base_height=0.5)
    with pytest.raises(ValueError, match="backrest_thickness"):
        ChairGeometry(backrest_thickness=0.6)


def test_the_domain_chair_is_the_grasp_chair() -> None:
    """One chair type: the domain's ``ChairSpec`` is the grasps' ``ChairGeometry``; its boxes
    are the base, the seat, the backrest (the slab the grasps lie on) and the column."""
    from tamp_chairs.domain import ChairSpec

    assert ChairSpec is ChairGeometry
    chair = ChairGeometry(width=0.6, depth=0.55, height=1.0, seat_height=0.5)
    base, seat, back, column = chair.body("c").parts
    assert (back.box.pose.x - back.box.length / 2, back.box.pose.x + back.box.length / 2) == (
        pytest.approx(chair.backrest_x)
    )
    assert back.z_max == chair.height and seat.z_max == chair.seat_height
    assert base.z_max == chair.base_height < column.z_max == seat.z_min
    # the five dimensions the grasps read come first, so positional use keeps its meaning
    assert ChairGeometry(0.6, 0.55, 1.0, 0.5, 0.05).backrest_thickness == 0.05


def test_grasp_modes_carry_their_hands_words_and_colours() -> None:
    import matplotlib.colors

    assert [m.value for m in GraspMode] == ["two_arm", "right", "left"]
    assert GraspMode.TWO_ARM.sides == ("left", "right") and not GraspMode.TWO_ARM.one_arm
    assert GraspMode.RIGHT.sides == ("right",) and GraspMode.LEFT.sides == ("left",)
    assert GraspMode.RIGHT.one_arm and GraspMode.LEFT.one_arm
    assert [m.label for m in GraspMode] == ["both arms", "right hand", "left hand"]
    # the colours of the drawings: matplotlib's tab:blue, tab:orange, tab:green, and a grey
    names = ["tab:blue", "tab:orange", "tab:green"]
    assert [css_colour(m.colour) for m in GraspMode] == [matplotlib.colors.to_hex(n) for n in names]
    assert css_colour(FREE_COLOUR) == matplotlib.colors.to_hex("0.55") and FREE_LABEL
    assert len({m.colour for m in GraspMode} | {FREE_COLOUR}) == 4
    assert GraspMode.named("left") is GraspMode.LEFT is GraspMode.named(GraspMode.LEFT)
    with pytest.raises(ConfigError, match="two_arm, right, left"):
        GraspMode.named("three_arm")
    from tamp_chairs import posture

    assert posture.GraspMode is GraspMode  # the name the posture layer and above use


def test_the_vocabulary_loads_without_pinocchio() -> None:
    """The grasp modes, the chair and the config import no pinocchio (the domain, posture and
    plan layers use them); the model's names load it on first use."""
    import subprocess
    import sys

    code = (
        "import sys; import tamp_chairs, tamp_chairs.robot, tamp_chairs.posture; "
        "assert 'pinocchio' not in sys.modules, 'pinocchio imported'; "
        "from tamp_chairs.robot import AeroRobot; assert 'pinocchio' in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def _write(tmp_path: Path, old: str, new: str) -> Path:
    text = default_config_path().read_text().replace(old, new, 1)
    assert new in text
    path = tmp_path / "aero.yaml"
    path.write_text(text)
    return path


def test_unknown_key_names_file_key_and_line(tmp_path: Path) -> None:
    path = _write(tmp_path, "footprint: [0.70, 0.45]", "footprint: [0.70, 0.45]\nfootprnt: 1")
    with pytest.raises(ConfigError) as info:
        read_robot_config(path)
    err = info.value
    assert err.file == str(path) and err.key == "footprnt" and err.line is not None
    assert "unknown key" in str(err)


@pytest.mark.parametrize(
    ("old", "new", "message", "key"),
    [
        (
            "limit: {lower: 0.0, upper: 0.50",
            "limit: {lower: 0.6, upper: 0.50",
            "upper limit",
            "joints[7]",
        ),
        ("lift: [lifter_joint]", "lift: [lifter_jont]", "lifter_jont", "groups.lift"),
        (
            "  extra_stances:\n    right:",
            "  extra_stances:\n    rigth:",
            "unknown grasp mode",
            "extra_stances",
        ),
        ("reset_steps: 10", "reset_steps: 0", "at least 1", "reset_steps"),
    ],
    ids=["joint limit", "group member", "extra stance mode", "reset steps"],
)
def test_a_bad_value_is_refused_naming_its_key_and_line(
    tmp_path: Path, old: str, new: str, message: str, key: str
) -> None:
    path = _write(tmp_path, old, new)
    with pytest.raises(ConfigError, match=message) as info:
        read_robot_config(path)
    assert info.value.key is not None and key in info.value.key and info.value.line is not None


def test_the_hands_reset_steps_come_from_the_config(tmp_path: Path) -> None:
    assert read_robot_config().reset_steps == 10
    path = _write(tmp_path, "reset_steps: 10", "reset_steps: 4")
    assert read_robot_config(path).reset_steps == 4
