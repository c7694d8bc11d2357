"""The robot in the SAPIEN scene: the URDF generated from its config, on a planar x, y, yaw
joint chain in front of its base link (its wheels are not simulated: the base is driven).
The robot touches furniture and chairs but not itself; its grasping links (hands, wrists,
forearms) have their own bit, which the backrest of a chair being handled drops."""

from __future__ import annotations

import re
import tempfile
from pathlib import Path
from typing import Any

from tamp_chairs.robot import AeroRobot
from tamp_chairs.verify.backend import CHAIR, FURNITURE, GRASP, ROBOT, groups
from tamp_chairs.verify.options import VerifyOptions

__all__ = ["BASE_JOINTS", "build_robot"]

BASE_JOINTS = ("sim_base_x", "sim_base_y", "sim_base_yaw")

_INERTIAL = (
    '<inertial><mass value="1.0"/>'
    '<inertia ixx="1e-2" ixy="0" ixz="0" iyy="1e-2" iyz="0" izz="1e-2"/></inertial>'
)


def _sim_root(base: str) -> str:
    """URDF links and joints of the planar base chain ``sim_world -x-> -y-> -yaw-> base``
    (the yaw joint is a revolute joint with wide limits, so PhysX does not wrap it)."""
    links = "".join(
        f'  <link name="{n}">{_INERTIAL}</link>\n'
        for n in ("sim_world", "sim_base_x", "sim_base_y")
    )
    chain = [
        ("sim_base_x", "prismatic", "sim_world", "sim_base_x", "1 0 0", 1000),
        ("sim_base_y", "prismatic", "sim_base_x", "sim_base_y", "0 1 0", 1000),
        ("sim_base_yaw", "revolute", "sim_base_y", base, "0 0 1", 10000),
    ]
    joints = "".join(
        f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/>'
        f'<child link="{child}"/><axis xyz="{axis}"/>'
        f'<limit lower="{-lim}" upper="{lim}" effort="1e9" velocity="100"/></joint>\n'
        for name, kind, parent, child, axis, lim in chain
    )
    return links + joints


def _robot_urdf(robot: AeroRobot) -> str:
    """The robot's URDF with the planar base joints in front of its base link."""
    text = re.sub(r"<visual\b.*?</visual>", "", robot.urdf(), flags=re.S)  # no renderer
    head, tail = text.rsplit("</robot>", 1)
    return head + _sim_root(robot.config.base_link) + "</robot>" + tail


def build_robot(
    scene: Any, robot: AeroRobot, opt: VerifyOptions, material: Any
) -> tuple[Any, list[Any], dict[str, Any], dict[str, Any]]:
    """The robot articulation in ``scene``, its root fixed, gravity off, every joint
    position-driven.

    Returns:
        The articulation, its planar base joints (:data:`BASE_JOINTS`), its other joints by
        name and its links by name (the planar chain's links left out).
    """
    loader = scene.create_urdf_loader()
    loader.fix_root_link = True
    loader.set_material(material.static_friction, material.dynamic_friction, 0.0)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "robot.urdf"
        path.write_text(_robot_urdf(robot), encoding="utf-8")
        art = loader.load(str(path))
    art.name = "robot"
    links = {link.name: link for link in art.links}
    grasping = set(opt.grasp_links)
    for link in art.links:
        link.disable_gravity = True
        link_groups = (
            groups(GRASP, FURNITURE) if link.name in grasping else groups(ROBOT, FURNITURE | CHAIR)
        )
        for shape in link.collision_shapes:
            shape.set_collision_groups(link_groups)
    wheel_base = links.get("wheel_base_link", links[robot.config.base_link])
    wheel_base.set_mass(opt.base_mass)
    joints = {j.name: j for j in art.active_joints}
    base_joints = [joints[n] for n in BASE_JOINTS]
    for j in base_joints:
        j.set_drive_properties(opt.base_stiffness, opt.base_damping)
    arm = {n: j for n, j in joints.items() if n not in BASE_JOINTS}
    for j in arm.values():
        j.set_drive_properties(opt.joint_stiffness, opt.joint_damping)
    return art, base_joints, arm, {n: c for n, c in links.items() if not n.startswith("sim_")}
