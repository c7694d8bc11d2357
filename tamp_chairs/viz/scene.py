"""The 3D scene of a plan, drawn into a meshcat visualiser, and its animation.

The room (floor, cut-away walls), the tables (top slab on four legs) with their slots marked on
the floor, the chairs as office chairs (five-star base on casters, gas column, seat, backrest),
the base path drawn on the floor in the colour of the grasp mode, and the robot from its URDF
(pinocchio's visual geometry model), every joint animated along the plan.  The held chair moves
with the hands; the active hands light up in the colour of the grasp mode (blue both arms,
orange right, green left, as in the top view).  The default camera is framed on the room.

Everything is one keyframe animation played at real speed (:mod:`tamp_chairs.viz.animation`):
the robot base and each chair are animated in the room frame, the robot's links in the base
frame, so the links only cost keys while the joints move.

:func:`build_scene` draws into any ``meshcat.Visualizer``; it starts no server (see
:mod:`tamp_chairs.viz.server`).  meshcat and pinocchio are imported inside the functions that
draw.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from tamp_chairs.domain import Domain
from tamp_chairs.plan import Plan, active_modes
from tamp_chairs.robot import AeroRobot
from tamp_chairs.robot.modes import FREE_COLOUR, GraspMode
from tamp_chairs.viz.animation import DEFAULT_FPS, Animation, FloatArray, pose_matrix
from tamp_chairs.viz.frames import PlanFrames, mode_code, sample_plan, yaw_quaternions
from tamp_chairs.viz.room_scene import (
    _CHAIR_BASE_HEX,
    _CHAIR_HEX,
    _ROBOT_BASE_HEX,
    _ROBOT_HEX,
    _ROOT,
    _box,
    _draw_room,
    _draw_static,
    _draw_tables,
    _node,
    _path,
)

__all__ = ["MODE_HEX", "build_scene"]

log = logging.getLogger(__name__)

MODE_HEX = {m.value: m.colour for m in GraspMode}
"""Grasp mode name -> :attr:`GraspMode.colour <tamp_chairs.robot.modes.GraspMode.colour>`
(kept for :mod:`tamp_chairs.viz.meshcat`, which re-exports it)."""


def _draw_chair(vis: Any, domain: Domain, cid: str) -> None:
    """One chair in its own frame (origin on the floor at the footprint centre, x forward)."""
    import meshcat.geometry as g

    spec = domain.chair_spec
    body = spec.body(cid)
    base, *upper = body.parts
    if len(upper) != 3:  # not the documented base/seat/backrest/column: draw the boxes
        for k, part in enumerate(body.parts):
            _box(
                vis,
                ("chairs", cid, f"part{k}"),
                (part.box.length, part.box.width, part.height),
                _CHAIR_HEX,
                pose_matrix(part.box.pose.x, part.box.pose.y, part.box.pose.yaw, part.z_center),
            )
        return
    seat, back, column = upper
    reach = 0.5 * min(base.box.length, base.box.width) - 0.03
    caster = min(0.035, 0.3 * base.height)
    leg_h = max(base.height - 2 * caster, 0.02)
    for k in range(5):
        a = 2 * math.pi * k / 5
        _box(
            vis,
            ("chairs", cid, f"leg{k}"),
            (reach, 0.04, leg_h),
            _CHAIR_BASE_HEX,
            pose_matrix(
                0.5 * reach * math.cos(a), 0.5 * reach * math.sin(a), a, 2 * caster + leg_h / 2
            ),
        )
        node = _node(vis, "chairs", cid, f"caster{k}")
        node.set_object(g.Sphere(caster), g.MeshLambertMaterial(color=_CHAIR_BASE_HEX))
        node.set_transform(pose_matrix(reach * math.cos(a), reach * math.sin(a), 0.0, caster))
    for name, part, colour in (
        ("column", column, _CHAIR_BASE_HEX),
        ("seat", seat, _CHAIR_HEX),
        ("backrest", back, _CHAIR_HEX),
    ):
        _box(
            vis,
            ("chairs", cid, name),
            (part.box.length, part.box.width, part.height),
            colour,
            pose_matrix(part.box.pose.x, part.box.pose.y, part.box.pose.yaw, part.z_center),
        )


def _draw_path(vis: Any, plan: Plan) -> None:
    """The base path on the floor, each segment in the colour of its grasp mode."""
    import meshcat.geometry as g

    base = np.asarray(plan.trajectory.base, dtype=float)
    if len(base) < 2:
        return
    modes = active_modes(plan)
    a, b = base[:-1, :2], base[1:, :2]
    z = np.full((len(a), 1), 0.006)
    points = np.stack([np.hstack([a, z]), np.hstack([b, z])], axis=1).reshape(-1, 3)
    rgb = np.array(
        [
            [((h >> 16) & 255) / 255, ((h >> 8) & 255) / 255, (h & 255) / 255]
            for h in (MODE_HEX.get(m or "", FREE_COLOUR) for m in modes[1:])
        ]
    )
    colours = np.repeat(rgb, 2, axis=0)
    geom = g.PointsGeometry(points.T.astype(np.float32), color=colours.T.astype(np.float32))
    _node(vis, "path").set_object(
        g.LineSegments(geom, g.LineBasicMaterial(vertexColors=True, linewidth=2))
    )


def _frame_camera(vis: Any, domain: Domain) -> None:
    """Frame the room: the scene is shifted so that the room centre is the world origin (the
    point the viewer's orbit controls turn about), and the default camera looks at it from the
    south, high enough to see the whole floor."""
    room = domain.room
    x0, y0, x1, y1 = room.bounds
    vis[_ROOT].set_transform(pose_matrix(-(x0 + x1) / 2, -(y0 + y1) / 2, 0.0))
    span = max(room.width * 0.75, room.depth)
    dx, dy, dz = 0.0, -0.55 * span, 0.95 * span  # camera offset from the room centre [m]
    vis["/Cameras/default"].set_transform(np.eye(4))
    # the camera object lives in three.js's y-up frame: (x, y, z)_room -> (x, z, -y)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [dx, dz, -dy])


# -- the robot ---------------------------------------------------------------------------------
class _RobotGeometry:
    """The robot's visual geometry from its URDF (pinocchio's VISUAL geometry model)."""

    def __init__(self, robot: AeroRobot) -> None:
        import pinocchio as pin

        self.robot = robot
        self.model = self.robot.model
        self.data = self.model.createData()
        self.geom = pin.buildGeomFromUrdfString(
            self.model, self.robot.urdf(), pin.GeometryType.VISUAL
        )
        self.gdata = self.geom.createData()
        self.names = [str(o.name) for o in self.geom.geometryObjects]

    def poses(self, q: FloatArray) -> list[FloatArray]:
        """The 4x4 pose of every visual geometry in the base frame at ``q``."""
        import pinocchio as pin

        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)
        return [np.array(p.homogeneous) for p in self.gdata.oMg]

    def draw(self, vis: Any) -> None:
        """Every box, sphere and cylinder of the model under ``tamp/robot/links`` (other
        shapes are logged and left out)."""
        import meshcat.geometry as g

        for name, obj in zip(self.names, self.geom.geometryObjects, strict=True):
            shape = obj.geometry
            kind = type(shape).__name__
            colour = _ROBOT_BASE_HEX if "base" in name or "wheel" in name else _ROBOT_HEX
            if kind == "Box":
                geometry = g.Box([float(2 * h) for h in shape.halfSide])
            elif kind == "Sphere":
                geometry = g.Sphere(float(shape.radius))
            elif kind == "Cylinder":
                geometry = g.Cylinder(float(2 * shape.halfLength), float(shape.radius))
            else:
                log.warning(
                    "robot geometry %s: %s not drawn (boxes, spheres, cylinders)", name, kind
                )
                continue
            _node(vis, "robot", "links", name).set_object(
                geometry, g.MeshLambertMaterial(color=colour)
            )

    def hand_geometries(self) -> dict[str, str]:
        """side -> name of the visual geometry of that hand's link."""
        out: dict[str, str] = {}
        for side in ("left", "right"):
            link = self.robot.config.hands[side].hand
            for name, obj in zip(self.names, self.geom.geometryObjects, strict=True):
                if str(self.model.frames[obj.parentFrame].name) == link or name.startswith(link):
                    out[side] = name
                    break
        return out


def _joint_matrix(plan: Plan, frames: PlanFrames, robot: _RobotGeometry) -> FloatArray:
    """Joint configurations per frame ``(F, nq)`` in the model's order (the plan's
    ``joint_names`` mapped onto the model; missing joints at the reset posture)."""
    q0 = np.asarray(robot.robot.reset_configuration(), dtype=float)
    out = np.tile(q0, (len(frames), 1))
    names = plan.trajectory.joint_names
    if frames.joints is None or names is None:
        return out
    for j, name in enumerate(names):
        if name in robot.robot.joint_names:
            out[:, robot.robot.joints.q_index(name)] = frames.joints[:, j]
    return out


def _animate_links(
    vis: Any, plan: Plan, frames: PlanFrames, robot: _RobotGeometry, anim: Animation
) -> None:
    """Place every robot link at its first pose and animate it in the base frame (forward
    kinematics only on the frames where a joint moved)."""
    import pinocchio as pin

    q = _joint_matrix(plan, frames, robot)
    changed = np.ones(len(q), dtype=bool)
    changed[1:] = np.any(np.abs(np.diff(q, axis=0)) > 1e-9, axis=1)
    link_pos = np.empty((len(robot.names), len(q), 3))
    link_quat = np.empty((len(robot.names), len(q), 4))
    for k in range(len(q)):
        if not changed[k]:
            link_pos[:, k], link_quat[:, k] = link_pos[:, k - 1], link_quat[:, k - 1]
            continue
        for i, m in enumerate(robot.poses(q[k])):
            link_pos[i, k] = m[:3, 3]
            link_quat[i, k] = pin.Quaternion(m[:3, :3]).coeffs()  # x, y, z, w
    for i, name in enumerate(robot.names):
        m0 = np.eye(4)
        m0[:3, :3] = pin.Quaternion(*link_quat[i, 0][[3, 0, 1, 2]]).matrix()
        m0[:3, 3] = link_pos[i, 0]
        _node(vis, "robot", "links", name).set_transform(m0)
        anim.add_pose(_path(vis, "robot", "links", name), link_pos[i], link_quat[i])


def _light_hands(vis: Any, frames: PlanFrames, robot: _RobotGeometry, anim: Animation) -> None:
    """A sphere on each hand per grasp mode, visible while that mode is active."""
    import meshcat.geometry as g

    hands = robot.hand_geometries()
    for mode in GraspMode:
        code = mode_code(mode)
        for side in mode.sides:
            if side not in hands:
                continue
            marker = _node(vis, "robot", "links", hands[side], f"mode_{mode.value}")
            marker.set_object(
                g.Sphere(0.09),
                g.MeshBasicMaterial(color=mode.colour, opacity=0.9, transparent=True),
            )
            marker.set_property("visible", bool(frames.mode[0] == code))
            anim.add_visible(
                _path(vis, "robot", "links", hands[side], f"mode_{mode.value}"),
                frames.mode == code,
            )


# -- the whole scene ---------------------------------------------------------------------------
def build_scene(vis: Any, domain: Domain, plan: Plan, *, fps: float = DEFAULT_FPS) -> int:
    """Draw ``domain`` and the animation of ``plan`` into the meshcat visualiser ``vis``.

    Args:
        vis: a ``meshcat.Visualizer``.
        fps: animation keys per second of plan time [1/s].

    Returns:
        The number of animation keys sent.
    """
    frames = sample_plan(plan, fps)
    vis[_ROOT].delete()
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    _frame_camera(vis, domain)
    _draw_room(vis, domain)
    _draw_static(vis, domain)
    _draw_tables(vis, domain)
    _draw_path(vis, plan)

    anim = Animation(fps)
    for cid, poses in frames.chairs.items():
        _draw_chair(vis, domain, cid)
        _node(vis, "chairs", cid).set_transform(pose_matrix(poses[0, 0], poses[0, 1], poses[0, 2]))
        position = np.hstack([poses[:, :2], np.zeros((len(poses), 1))])
        anim.add_pose(_path(vis, "chairs", cid), position, yaw_quaternions(poses[:, 2]))

    robot = _RobotGeometry(domain.robot.model())
    robot.draw(vis)
    b = frames.base
    _node(vis, "robot").set_transform(pose_matrix(b[0, 0], b[0, 1], b[0, 2]))
    position = np.hstack([b[:, :2], np.zeros((len(b), 1))])
    anim.add_pose(_path(vis, "robot"), position, yaw_quaternions(b[:, 2]))
    _animate_links(vis, plan, frames, robot, anim)
    _light_hands(vis, frames, robot, anim)  # the active hands in the grasp mode's colour

    vis.window.send(anim)
    keys = anim.key_count()
    log.info(
        "meshcat scene: %d chairs, %d robot links, %.0f s at %g fps, %d animation keys",
        len(frames.chairs),
        len(robot.names),
        frames.duration,
        fps,
        keys,
    )
    return keys
