"""A chair in the SAPIEN scene: an articulation of a five-star base on five casters (each a
swivel joint with trail and a wheel joint, since PhysX has no spherical joint) and a swivelling
seat carrying the backrest.  A chair's own parts never touch each other; its wheels touch only
the floor and the furniture; its backrest drops the grasping links' bit while the chair is
handled (see :meth:`ChairHandle.set_backrest_grasp_contact`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tamp_chairs.domain import ChairSpec
from tamp_chairs.geometry import Pose2
from tamp_chairs.verify.backend import (
    CHAIR,
    FLOOR,
    FURNITURE,
    GRASP,
    ROBOT,
    SELF_IGNORE,
    WHEEL,
    X_TO_Y,
    X_TO_Z,
    groups,
    quat_tilt,
    quat_yaw,
    sapien,
    yaw_quat,
)
from tamp_chairs.verify.options import VerifyOptions

__all__ = ["ChairHandle", "build_chair"]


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
            shape.set_collision_groups(groups(CHAIR, affinity, SELF_IGNORE, self.index))
        self.backrest.wake_up()


def _free_revolute(
    ab: Any, parent: Any, link: str, joint: str, in_parent: Any, in_child: Any, **drive: float
) -> Any:
    """A link builder on an unlimited revolute joint to ``parent`` (``revolute_unwrapped``, so
    PhysX does not wrap its angle); ``drive``: the joint's ``friction`` and ``damping``."""
    builder = ab.create_link_builder(parent)
    builder.set_name(link)
    builder.set_joint_name(joint)
    builder.set_joint_properties(
        "revolute_unwrapped", [[-np.inf, np.inf]], in_parent, in_child, **drive
    )
    return builder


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
    body_groups = groups(CHAIR, FLOOR | FURNITURE | ROBOT | CHAIR | GRASP, SELF_IGNORE, index)
    wheel_groups = groups(WHEEL, FLOOR | FURNITURE, SELF_IGNORE, index)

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
        at = [opt.leg_radius * math.cos(a), opt.leg_radius * math.sin(a), z_swivel]
        caster = _free_revolute(
            ab,
            base,
            f"{cid}/caster_{k}",
            f"{cid}/swivel_{k}",
            sapien.Pose(at, X_TO_Z),
            sapien.Pose([0, 0, 0], X_TO_Z),
            damping=opt.caster_damping,
        )
        caster.set_mass_and_inertia(opt.caster_mass, sapien.Pose([-trail / 2, 0, 0]), [1e-4] * 3)
        wheel = _free_revolute(
            ab,
            caster,
            f"{cid}/wheel_{k}",
            f"{cid}/wheel_{k}",
            sapien.Pose([-trail, 0, r - z_swivel], X_TO_Y),
            sapien.Pose(),
            damping=opt.wheel_damping,
        )
        wheel.collision_groups = wheel_groups
        wheel.add_capsule_collision(radius=r, half_length=0.01, material=wheel_mat)
        i_axle = 0.5 * opt.wheel_mass * r * r
        wheel.set_mass_and_inertia(opt.wheel_mass, sapien.Pose(), [i_axle, i_axle, i_axle])
        wheels.append(wheel)

    seat = _free_revolute(
        ab,
        base,
        f"{cid}/seat",
        f"{cid}/seat_swivel",
        sapien.Pose([0, 0, seat_bottom], X_TO_Z),
        sapien.Pose([0, 0, seat_bottom], X_TO_Z),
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
