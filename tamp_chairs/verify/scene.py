"""The SAPIEN scene of a :class:`~tamp_chairs.domain.Domain` (CPU PhysX, no renderer).

Floor, walls, tables and obstacles are static boxes (a cylinder is a true cylinder here, which
its planning slabs hold); keep-clear regions are not in the scene; every chair is an articulation
(:mod:`~tamp_chairs.verify.sim_chair`); the robot is the URDF generated from its config on a
planar x, y, yaw joint chain, every joint position-driven (:mod:`~tamp_chairs.verify.sim_robot`).

Collision filtering (the bits in :mod:`~tamp_chairs.verify.backend`): the floor touches chairs
only (the robot's wheels are not simulated: its base is driven), furniture touches robot and
chairs, the robot touches furniture and chairs but not itself, a chair's own parts never touch
each other, wheels touch only the floor and furniture.  The robot's grasping links (hands,
wrists, forearms) have their own bit, which a chair's backrest drops while that chair is being
handled (the intended hand-backrest contact).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from tamp_chairs.domain import Domain, Obstacle
from tamp_chairs.geometry import Body, Pose2
from tamp_chairs.robot import AeroRobot
from tamp_chairs.verify.backend import (
    CHAIR,
    FLOOR,
    FURNITURE,
    GRASP,
    ROBOT,
    WHEEL,
    groups,
    physx,
    sapien,
    yaw_quat,
)
from tamp_chairs.verify.options import VerifyOptions
from tamp_chairs.verify.sim_chair import ChairHandle, build_chair
from tamp_chairs.verify.sim_robot import BASE_JOINTS, build_robot

__all__ = ["BASE_JOINTS", "ChairHandle", "SimScene", "build_chair", "build_scene", "yaw_quat"]

log = logging.getLogger(__name__)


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
    builder.collision_groups = groups(FURNITURE, ROBOT | CHAIR | WHEEL | GRASP)
    builder.set_initial_pose(sapien.Pose([pose.x, pose.y, 0.0], yaw_quat(pose.yaw)))
    return builder.build_static(name=name)


def _add_obstacle(scene: Any, obstacle: Obstacle, material: Any) -> Any:
    """A static obstacle: its box, or the true cylinder (which the planning slabs hold)."""
    if obstacle.shape == "box":
        return _add_static_body(scene, obstacle.id, obstacle.body(), obstacle.pose, material)
    builder = scene.create_actor_builder()
    h = obstacle.height
    # SAPIEN's cylinder runs along its x axis: turn it upright (x to z)
    upright = sapien.Pose([0.0, 0.0, h / 2], [math.sqrt(0.5), 0.0, -math.sqrt(0.5), 0.0])
    builder.add_cylinder_collision(
        pose=upright, radius=obstacle.radius, half_length=h / 2, material=material
    )
    builder.collision_groups = groups(FURNITURE, ROBOT | CHAIR | WHEEL | GRASP)
    p = obstacle.pose
    builder.set_initial_pose(sapien.Pose([p.x, p.y, 0.0], yaw_quat(p.yaw)))
    return builder.build_static(name=obstacle.id)


def build_scene(
    domain: Domain,
    chair_poses: dict[str, Pose2],
    robot: AeroRobot,
    options: VerifyOptions,
    chair_options: Mapping[str, VerifyOptions] | None = None,
) -> SimScene:
    """The scene of ``domain`` with the chairs at ``chair_poses`` and the robot at its start;
    ``chair_options``: chair id -> the options its articulation is built with (its masses and
    damping; default ``options``)."""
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
                shape.set_collision_groups(groups(FLOOR, CHAIR | WHEEL))
    ground.name = "floor"
    for name, body, pose in domain.room.walls():
        actor = _add_static_body(scene, name, body, pose, body_mat)
        bodies.append(actor.find_component_by_type(physx.PhysxRigidStaticComponent))
        owners[name] = (name, name)
    for obstacle in domain.obstacles:  # keep-clear regions are not bodies (see keep_clear.py)
        actor = _add_obstacle(scene, obstacle, body_mat)
        bodies.append(actor.find_component_by_type(physx.PhysxRigidStaticComponent))
        owners[obstacle.id] = (obstacle.id, obstacle.shape)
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
            (chair_options or {}).get(chair.id, options),
            (body_mat, wheel_mat),
        )
        chairs[chair.id] = handle
        for link in handle.articulation.links:
            owners[link.entity.name] = (chair.id, parts[link.name])
            bodies.append(link)
    art, base_joints, arm, links = build_robot(scene, robot, options, body_mat)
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
