"""Physics verification: a valid plan passes, a corrupted one is caught with the right bodies,
a pushed chair rolls on its wheels, options are validated."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from tamp_chairs.config import read_yaml
from tamp_chairs.domain import load_domain
from tamp_chairs.errors import ConfigError
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import Plan, Trajectory
from tamp_chairs.verify import VerifyOptions, load_verify_options, verify_file, verify_plan

from .conftest import TINY

pytest.importorskip("sapien")

#: TINY with its table 0.5 m further north and the robot west of it, facing east: the straight
#: base path of :func:`_straight_plan` drives through the table
THROUGH_TABLE = TINY.replace("[3.0, 1.0, 90]", "[3.0, 1.5, 90]").replace(
    "[5.0, 4.2, 180]", "[0.9, 1.5, 0]"
)


def test_options_are_validated(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="physics_hz"):
        VerifyOptions(physics_hz=5.0)
    with pytest.raises(ValueError, match="wheel_radius"):
        VerifyOptions(wheel_radius=-0.1)
    cfg = tmp_path / "verify.yaml"
    cfg.write_text("physics_hz: 240\ngrasp_links: [l_hand_link]\n")
    opts = load_verify_options(cfg)
    assert opts.physics_hz == 240.0 and opts.grasp_links == ("l_hand_link",)
    cfg.write_text("physics_hz: 240\nwheel_size: 3\n")
    with pytest.raises(ConfigError, match="wheel_size"):
        load_verify_options(cfg)
    assert read_yaml(cfg).has("physics_hz")


def test_a_number_written_as_a_string_is_refused_from_the_api_not_from_yaml(
    tmp_path: Path,
) -> None:
    from tamp_chairs.options import options_from_mapping

    with pytest.raises(ConfigError, match="expected a number"):
        options_from_mapping(VerifyOptions, {"physics_hz": "4e2"})
    cfg = tmp_path / "verify.yaml"
    cfg.write_text("physics_hz: 4e2\n")  # YAML 1.1 reads 4e2 as a string; it counts as 400
    assert load_verify_options(cfg).physics_hz == 400.0


def test_valid_plan_passes(tiny_domain: Path, tmp_path: Path) -> None:
    from tamp_chairs.solve import solve

    result = solve(tiny_domain, out_dir=tmp_path / "run", topview=False)
    assert result.success
    _, plan, v = verify_file(tmp_path / "run" / "plan.json")
    assert v.success, v.failures()
    chair = v.chairs["c0"]
    assert chair.moved and not chair.collisions and not chair.tipped and chair.at_rest
    assert chair.position_error_m < 0.05 and chair.yaw_error_rad < math.radians(5)
    assert chair.seat_under_top
    assert v.sim_time_s >= plan.trajectory.t[-1]
    data = v.to_json()["chairs"]["c0"]
    assert {"success", "collisions", "tipped", "position_error_m", "yaw_error_rad"} <= set(data)


def _straight_plan(domain_path: Path) -> Plan:
    """The robot drives straight along y = 1.5 through table T0, then stops."""
    from tamp_chairs.robot import default_robot

    domain = load_domain(domain_path)
    robot = default_robot()
    q = [float(v) for v in robot.reset_configuration()]
    xs = [0.9 + 0.05 * k for k in range(90)]  # 0.9 .. 5.35 m at 0.25 m/s
    traj = Trajectory(
        t=[0.2 * k for k in range(len(xs))],
        base=[[x, 1.5, 0.0] for x in xs],
        held=[None] * len(xs),
        held_pose=[None] * len(xs),
        joints=[q] * len(xs),
        joint_names=list(robot.joint_names),
    )
    return Plan(
        domain=domain.name,
        seed=0,
        planner="corrupted",
        initial_chairs={c.id: c.pose.as_list() for c in domain.chairs},
        trajectory=traj,
        domain_file=str(domain_path),
    )


def test_base_path_through_a_table_is_caught(tmp_path: Path) -> None:
    path = tmp_path / "corrupt.yaml"
    path.write_text(THROUGH_TABLE)
    domain = load_domain(path)
    v = verify_plan(domain, _straight_plan(path))
    assert not v.success
    hits = [c for c in v.robot_collisions if set(c.bodies) == {"robot", "T0"}]
    assert hits, [c.to_json() for c in v.robot_collisions]
    first = hits[0]
    # the base front (0.38 m ahead of the base origin) reaches the table's west edge
    # (x = 3.0 - 0.6) when the base origin is near x = 2.0 m, i.e. t = 4.4 s
    assert 3.0 < first.time < 6.0
    assert first.impulse > 0
    assert any(link != "table" for link in first.links)
    # the chair the plan never moves stays where it was and is reported not in its slot
    c0 = v.chairs["c0"]
    assert not c0.moved and c0.displacement_m < 0.01 and not c0.start_collides
    assert "not in slot" in c0.reason


def test_pushed_chair_rolls_on_its_wheels() -> None:
    import sapien
    import sapien.physx as physx

    from tamp_chairs.domain import ChairSpec
    from tamp_chairs.verify.scene import build_chair, yaw_quat

    opt = VerifyOptions()
    scene = sapien.Scene([physx.PhysxCpuSystem()])
    scene.set_timestep(opt.dt)
    mat = physx.PhysxMaterial(opt.wheel_friction, opt.wheel_friction, 0.0)
    scene.add_ground(0.0, render=False, material=mat)
    chair, _ = build_chair(scene, "c0", 1, Pose2(0.0, 0.0, 0.0), ChairSpec(), opt, (mat, mat))
    builder = scene.create_actor_builder()
    builder.set_initial_pose(sapien.Pose([-0.22, 0.0, 0.8]))
    hand = builder.build_kinematic("hand").find_component_by_type(physx.PhysxRigidDynamicComponent)
    s = math.sqrt(0.5)
    frame = sapien.Pose(hand.entity_pose.p, yaw_quat(0.0)) * sapien.Pose([0, 0, 0], [s, 0, -s, 0])
    back = chair.backrest
    drive = scene.create_drive(
        hand, hand.entity_pose.inv() * frame, back, back.entity_pose.inv() * frame
    )
    drive.set_drive_property_y(opt.grasp_stiffness, opt.grasp_damping)
    drive.set_drive_property_z(opt.grasp_stiffness, opt.grasp_damping)
    drive.set_drive_property_twist(opt.grasp_twist_stiffness, opt.grasp_twist_damping)
    for _ in range(60):
        scene.step()
    before = chair.wheel_angles()
    speed, duration = 0.2, 3.0  # [m/s], [s]
    n = round(duration / opt.dt)
    for i in range(n):
        hand.set_kinematic_target(sapien.Pose([-0.22 + speed * (i + 1) * opt.dt, 0.0, 0.8]))
        scene.step()
    moved = chair.pose().x
    assert moved == pytest.approx(speed * duration, abs=0.02)
    turned = [abs(a - b) for a, b in zip(chair.wheel_angles(), before, strict=True)]
    rolled = moved / opt.wheel_radius  # [rad] if the wheels roll without slipping
    # rolling, not sliding: on average the wheels turn by distance / radius, and every wheel
    # turns (a lightly loaded one may skid a little while its caster swivels)
    assert sum(turned) / len(turned) == pytest.approx(rolled, rel=0.15), (turned, rolled)
    assert min(turned) > 0.5 * rolled, (turned, rolled)
    assert chair.tilt() < math.radians(2)


def test_chair_starting_inside_a_table_is_caught(tmp_path: Path) -> None:
    path = tmp_path / "corrupt.yaml"
    path.write_text(THROUGH_TABLE)
    domain = load_domain(path)
    plan = _straight_plan(path)
    n = 5  # the robot barely moves: 0.2 m, far from the table
    tr = plan.trajectory
    tr.t, tr.base, tr.held, tr.held_pose = tr.t[:n], tr.base[:n], tr.held[:n], tr.held_pose[:n]
    tr.joints = None if tr.joints is None else tr.joints[:n]
    plan.initial_chairs["c0"] = [3.0, 2.0, 0.0]  # overlaps a leg and the top of T0
    v = verify_plan(domain, plan)
    c0 = v.chairs["c0"]
    assert c0.start_collides and "T0" in c0.start_contacts
    assert not c0.success and "start pose collides with T0" in c0.reason


def test_shipped_config_matches_the_defaults() -> None:
    root = Path(__file__).resolve().parents[1]
    assert load_verify_options(root / "configs" / "verify.yaml") == VerifyOptions()
