"""The SAPIEN scene of a :class:`~tamp_chairs.domain.Domain` (CPU PhysX, no renderer).

Floor, walls and tables are static boxes; every chair is an articulation (a five-star base with
five casters, each a swivel joint with trail and a wheel joint, since PhysX has no spherical
joint; a swivelling seat carrying the backrest); the robot is the URDF generated from its config
on a planar x, y, yaw joint chain, every joint position-driven.

Collision filtering (SAPIEN's four collision groups, see ``PhysxCollisionShape``): the floor
touches chairs only (the robot's wheels are not simulated: its base is driven), furniture
touches robot and chairs, the robot touches furniture and chairs but not itself, a chair's own
parts never touch each other, wheels touch only the floor and furniture.  The robot's grasping
links (hands, wrists, forearms) have their own bit, which a chair's backrest drops while that
chair is being handled (the intended hand-backrest contact).
"""

from __future__ import annotations

import logging
import math
import re
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tamp_chairs.domain import ChairSpec, Domain
from tamp_chairs.errors import BackendMissing
from tamp_chairs.geometry import Body, Pose2
from tamp_chairs.robot import AeroRobot
from tamp_chairs.verify.options import VerifyOptions

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message=".*libvulkan.*")
    try:
        import sapien
        import sapien.physx as physx
    except ImportError:  # pragma: no cover - depends on the installation
        raise BackendMissing("sapien", "physics verification") from None

__all__ = ["BASE_JOINTS", "ChairHandle", "SimScene", "build_chair", "build_scene"]

log = logging.getLogger(__name__)

# contact type bits (collision group 0 and 1)
FLOOR, FURNITURE, ROBOT, CHAIR, WHEEL, GRASP = 1, 2, 4, 8, 16, 32
SELF_IGNORE = 1  # collision group 2 bit: shapes with the same id (group 3) never touch

BASE_JOINTS = ("sim_base_x", "sim_base_y", "sim_base_yaw")
_X_TO_Z = (math.sqrt(0.5), 0.0, -math.sqrt(0.5), 0.0)  # wxyz: rotates x onto z
_X_TO_Y = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))  # wxyz: rotates x onto y


def yaw_quat(yaw: float) -> list[float]:
    """The wxyz quaternion of a rotation by ``yaw`` [rad] about z."""
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def quat_yaw(q: Any) -> float:
    """Yaw [rad] of the wxyz quaternion ``q`` (its x axis projected on the floor)."""
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def quat_tilt(q: Any) -> float:
    """Angle between the z axis of the wxyz quaternion ``q`` and the world z [rad]."""
    _, x, y, _ = (float(v) for v in q)
    return math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y))))


@dataclass
class ChairHandle:
    """A chair articulation and its parts.

    Attributes:
        id: the chair id. articulation: the SAPIEN articulation.
        base, seat, backrest: link components (the seat link's frame is the chair frame:
            origin on the floor at the column, x forward).
        wheels: wheel joints, in caster order. index: the chair's collision id (group 3).
    """

    id: str
    articulation: Any
    base: Any
    seat: Any
    backrest: Any
    wheels: list[Any]
    index: int

    def pose(self) -> Pose2:
        """The chair pose (x, y of the column [m], yaw of the seat [rad])."""
        p = self.seat.entity_pose
        return Pose2(float(p.p[0]), float(p.p[1]), quat_yaw(p.q))

    def tilt(self) -> float:
        """Tilt of the five-star base [rad]."""
        return quat_tilt(self.base.entity_pose.q)

    def speed(self) -> tuple[float, float]:
        """Largest linear [m/s] and angular [rad/s] speed of base and seat."""
        lin = max(float(np.linalg.norm(c.linear_velocity)) for c in (self.base, self.seat))
        ang = max(float(np.linalg.norm(c.angular_velocity)) for c in (self.base, self.seat))
        return lin, ang

    def wheel_angles(self) -> list[float]:
        """Wheel joint positions [rad]."""
        q = self.articulation.qpos
        return [float(q[j]) for j in self._wheel_dofs()]

    def _wheel_dofs(self) -> list[int]:
        active = self.articulation.active_joints
        names = [j.name for j in active]
        return [names.index(w.name) for w in self.wheels]

    def set_backrest_grasp_contact(self, enabled: bool) -> None:
        """Let the robot's grasping links touch the backrest (``True``) or not (while it is
        grasped).  PhysX re-filters only new shape pairs: call this while the robot is away."""
        affinity = FLOOR | FURNITURE | CHAIR | ROBOT | (GRASP if enabled else 0)
        for shape in self.backrest.collision_shapes:
            shape.set_collision_groups([CHAIR, affinity, SELF_IGNORE, self.index])
        self.backrest.wake_up()


@dataclass
class SimScene:
    """The built scene.

    Attributes:
        scene: the SAPIEN scene. robot: the robot articulation.
        base_joints: the planar base joints (x, y, yaw). arm_joints: joint name -> joint.
        robot_links: link name -> link component. chairs: chair id -> :class:`ChairHandle`.
        owners: entity name -> (body name, part name) for contact reports.
    """

    scene: Any
    robot: Any
    base_joints: list[Any]
    arm_joints: dict[str, Any]
    robot_links: dict[str, Any]
    chairs: dict[str, ChairHandle]
    owners: dict[str, tuple[str, str]] = field(default_factory=dict)
    bodies: list[Any] = field(default_factory=list)

    def owners_by_id(self) -> dict[int, tuple[str, str]]:
        """``id()`` of each rigid component's Python wrapper -> (body, part).  The wrappers are
        kept alive in ``bodies``, so the bindings hand out the same objects in contacts and the
        lookup needs no string from SAPIEN."""
        return {id(b): self.owners[b.entity.name] for b in self.bodies}


def _groups(kind: int, affinity: int, ignore: int = 0, ident: int = 0) -> list[int]:
    return [kind, affinity, ignore, ident]


def _add_static_body(scene: Any, name: str, body: Body, pose: Pose2, material: Any) -> Any:
    """A static actor made of ``body``'s boxes at ``pose``."""
    builder = scene.create_actor_builder()
    for part in body.parts:
        box = part.box
        builder.add_box_collision(
            pose=sapien.Pose([box.pose.x, box.pose.y, part.z_center], yaw_quat(box.pose.yaw)),
            half_size=[box.length / 2, box.width / 2, part.height / 2],
            material=material,
        )
    builder.collision_groups = _groups(FURNITURE, ROBOT | CHAIR | WHEEL | GRASP)
    builder.set_initial_pose(sapien.Pose([pose.x, pose.y, 0.0], yaw_quat(pose.yaw)))
    return builder.build_static(name=name)


def build_chair(
    scene: Any, cid: str, index: int, pose: Pose2, spec: ChairSpec, opt: VerifyOptions, mats: Any
) -> tuple[ChairHandle, dict[str, str]]:
    """One chair articulation at ``pose``; returns it and link entity name -> part name."""
    body_mat, wheel_mat = mats
    r, trail = opt.wheel_radius, opt.caster_trail
    z_swivel = r + 0.05  # swivel axis height [m]
    top = spec.base_height
    seat_bottom = spec.seat_height - spec.seat_thickness
    ab = scene.create_articulation_builder()
    body_groups = _groups(CHAIR, FLOOR | FURNITURE | ROBOT | CHAIR | GRASP, SELF_IGNORE, index)
    wheel_groups = _groups(WHEEL, FLOOR | FURNITURE, SELF_IGNORE, index)

    base = ab.create_link_builder()
    base.set_name(f"{cid}/base")
    base.collision_groups = body_groups
    leg_t = 0.03  # leg thickness [m]
    base.add_box_collision(
        pose=sapien.Pose([0, 0, top - 0.025]), half_size=[0.05, 0.05, 0.025], material=body_mat
    )
    base.add_box_collision(
        pose=sapien.Pose([0, 0, (top + seat_bottom) / 2]),
        half_size=[0.025, 0.025, (seat_bottom - top) / 2],
        material=body_mat,
    )
    angles = [2 * math.pi * k / 5 + math.pi for k in range(5)]  # one leg straight back
    for a in angles:
        mid = opt.leg_radius / 2
        base.add_box_collision(
            pose=sapien.Pose([mid * math.cos(a), mid * math.sin(a), top - leg_t / 2], yaw_quat(a)),
            half_size=[opt.leg_radius / 2 + 0.015, 0.02, leg_t / 2],
            material=body_mat,
        )
    base.set_mass_and_inertia(opt.chair_base_mass, sapien.Pose([0, 0, top]), [0.05, 0.05, 0.09])
    wheels = []
    for k, a in enumerate(angles):
        caster = ab.create_link_builder(base)
        caster.set_name(f"{cid}/caster_{k}")
        caster.set_joint_name(f"{cid}/swivel_{k}")
        at = [opt.leg_radius * math.cos(a), opt.leg_radius * math.sin(a), z_swivel]
        caster.set_joint_properties(
            "revolute_unwrapped",
            [[-np.inf, np.inf]],
            sapien.Pose(at, _X_TO_Z),
            sapien.Pose([0, 0, 0], _X_TO_Z),
            damping=opt.caster_damping,
        )
        caster.set_mass_and_inertia(opt.caster_mass, sapien.Pose([-trail / 2, 0, 0]), [1e-4] * 3)
        wheel = ab.create_link_builder(caster)
        wheel.set_name(f"{cid}/wheel_{k}")
        wheel.set_joint_name(f"{cid}/wheel_{k}")
        wheel.set_joint_properties(
            "revolute_unwrapped",
            [[-np.inf, np.inf]],
            sapien.Pose([-trail, 0, r - z_swivel], _X_TO_Y),
            sapien.Pose(),
            damping=opt.wheel_damping,
        )
        wheel.collision_groups = wheel_groups
        wheel.add_capsule_collision(radius=r, half_length=0.01, material=wheel_mat)
        i_axle = 0.5 * opt.wheel_mass * r * r
        wheel.set_mass_and_inertia(opt.wheel_mass, sapien.Pose(), [i_axle, i_axle, i_axle])
        wheels.append(wheel)

    seat = ab.create_link_builder(base)
    seat.set_name(f"{cid}/seat")
    seat.set_joint_name(f"{cid}/seat_swivel")
    seat.set_joint_properties(
        "revolute_unwrapped",
        [[-np.inf, np.inf]],
        sapien.Pose([0, 0, seat_bottom], _X_TO_Z),
        sapien.Pose([0, 0, seat_bottom], _X_TO_Z),
        friction=opt.seat_friction,
        damping=opt.seat_damping,
    )
    seat_len = spec.depth - spec.backrest_thickness
    seat_x = spec.depth / 2 - seat_len / 2
    seat.collision_groups = body_groups
    seat.add_box_collision(
        pose=sapien.Pose([seat_x, 0, seat_bottom + spec.seat_thickness / 2]),
        half_size=[seat_len / 2, spec.width / 2, spec.seat_thickness / 2],
        material=body_mat,
    )
    seat.set_mass_and_inertia(
        opt.seat_mass, sapien.Pose([seat_x, 0, seat_bottom]), [0.07, 0.07, 0.13]
    )
    back = ab.create_link_builder(seat)
    back.set_name(f"{cid}/backrest")
    back.set_joint_name(f"{cid}/backrest_fixed")
    back.set_joint_properties("fixed", [], sapien.Pose(), sapien.Pose())
    back_x = -spec.depth / 2 + spec.backrest_thickness / 2
    back_h = spec.height - seat_bottom
    back.collision_groups = body_groups
    back.add_box_collision(
        pose=sapien.Pose([back_x, 0, seat_bottom + back_h / 2]),
        half_size=[spec.backrest_thickness / 2, spec.width / 2, back_h / 2],
        material=body_mat,
    )
    back.set_mass_and_inertia(
        opt.backrest_mass, sapien.Pose([back_x, 0, seat_bottom + back_h / 2]), [0.05, 0.04, 0.02]
    )
    ab.set_initial_pose(sapien.Pose([pose.x, pose.y, 0.0], yaw_quat(pose.yaw)))
    art = ab.build()
    art.name = cid
    art.set_root_pose(sapien.Pose([pose.x, pose.y, 0.0], yaw_quat(pose.yaw)))
    links = {link.name: link for link in art.links}
    joints = {j.name: j for j in art.active_joints}
    handle = ChairHandle(
        cid,
        art,
        links[f"{cid}/base"],
        links[f"{cid}/seat"],
        links[f"{cid}/backrest"],
        [joints[f"{cid}/wheel_{k}"] for k in range(5)],
        index,
    )
    parts = {name: name.split("/", 1)[1] for name in links}
    return handle, parts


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


def _build_robot(
    scene: Any, robot: AeroRobot, opt: VerifyOptions, material: Any
) -> tuple[Any, list[Any], dict[str, Any], dict[str, Any]]:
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
        groups = (
            _groups(GRASP, FURNITURE)
            if link.name in grasping
            else _groups(ROBOT, FURNITURE | CHAIR)
        )
        for shape in link.collision_shapes:
            shape.set_collision_groups(groups)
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


def build_scene(
    domain: Domain,
    chair_poses: dict[str, Pose2],
    robot: AeroRobot,
    options: VerifyOptions,
) -> SimScene:
    """The scene of ``domain`` with the chairs at ``chair_poses`` and the robot at its start."""
    physx.set_scene_config(physx.PhysxSceneConfig())
    body_cfg = physx.PhysxBodyConfig()
    body_cfg.solver_position_iterations = options.solver_iterations
    body_cfg.solver_velocity_iterations = 1
    physx.set_body_config(body_cfg)
    scene = sapien.Scene([physx.PhysxCpuSystem()])
    scene.set_timestep(options.dt)
    body_mat = physx.PhysxMaterial(options.body_friction, options.body_friction, 0.0)
    wheel_mat = physx.PhysxMaterial(options.wheel_friction, options.wheel_friction, 0.0)
    ground = scene.add_ground(0.0, render=False, material=wheel_mat)
    owners: dict[str, tuple[str, str]] = {"floor": ("floor", "floor")}
    bodies: list[Any] = []
    for comp in ground.components:
        if isinstance(comp, physx.PhysxRigidBaseComponent):
            bodies.append(comp)
            for shape in comp.collision_shapes:
                shape.set_collision_groups(_groups(FLOOR, CHAIR | WHEEL))
    ground.name = "floor"
    for name, body, pose in domain.room.walls():
        actor = _add_static_body(scene, name, body, pose, body_mat)
        bodies.append(actor.find_component_by_type(physx.PhysxRigidStaticComponent))
        owners[name] = (name, name)
    table_body = domain.table_spec.body()
    for table in domain.tables:
        actor = _add_static_body(scene, table.id, table_body, table.pose, body_mat)
        bodies.append(actor.find_component_by_type(physx.PhysxRigidStaticComponent))
        owners[table.id] = (table.id, "table")
    chairs = {}
    for k, chair in enumerate(domain.chairs):
        handle, parts = build_chair(
            scene,
            chair.id,
            k + 1,
            chair_poses.get(chair.id, chair.pose),
            domain.chair_spec,
            options,
            (body_mat, wheel_mat),
        )
        chairs[chair.id] = handle
        for link in handle.articulation.links:
            owners[link.entity.name] = (chair.id, parts[link.name])
            bodies.append(link)
    art, base_joints, arm, links = _build_robot(scene, robot, options, body_mat)
    for name, link in links.items():
        link.entity.name = f"robot/{name}"
        owners[link.entity.name] = ("robot", name)
        bodies.append(link)
    log.debug(
        "scene: %d chairs, %d tables, robot with %d joints",
        len(chairs),
        len(domain.tables),
        len(arm),
    )
    return SimScene(scene, art, base_joints, arm, links, chairs, owners, bodies)
