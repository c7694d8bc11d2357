"""A plan as a ROS 2 bag (``rosbags``: pure Python, no ROS install), for ROS tools and Foxglove.

Topics (frame ``map`` is the room frame, ``base_link`` the robot base; stamps are plan time
from 0):

- ``/tf`` (``tf2_msgs/msg/TFMessage``): ``map`` -> ``base_link`` at every trajectory sample;
- ``/plan/base_path`` (``nav_msgs/msg/Path``): one message per action, the base poses of its
  slice of the trajectory, stamped at the action's start;
- ``/plan/joint_trajectory`` (``trajectory_msgs/msg/JointTrajectory``): one message per action,
  the joints of the robot's ``lift``, ``waist``, ``left_arm`` and ``right_arm`` groups (the
  robot config's joint names, in the plan's order) over the action's slice, ``time_from_start``
  from the action's start (none when the plan has no joint trajectory);
- ``/plan/room`` (``visualization_msgs/msg/MarkerArray``, once at time 0): walls, tables,
  obstacles and keep-clear regions;
- ``/plan/chairs`` (``visualization_msgs/msg/MarkerArray``): every chair, at time 0 and at
  every sample where a chair moved.

Storage: MCAP (the default; Foxglove opens the ``.mcap`` file inside the bag folder) or SQLite
(``.db3``), both rosbag2 version 8.  The bag is written into a temporary folder beside ``out``
and renamed when whole.
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tamp_chairs.domain import Domain
from tamp_chairs.errors import InputError
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import Action, Plan
from tamp_chairs.robot import AeroRobot

__all__ = ["EXPORT_GROUPS", "STORAGES", "BagSummary", "export_rosbag"]

#: The joint groups written to ``/plan/joint_trajectory``.
EXPORT_GROUPS = ("lift", "waist", "left_arm", "right_arm")
#: Storage plugins by name.
STORAGES = ("mcap", "sqlite3")
_FRAME, _BASE = "map", "base_link"
_CUBE, _CYLINDER, _ADD = 1, 3, 0  # visualization_msgs/Marker's constants
_TOPICS = {
    "/tf": "tf2_msgs/msg/TFMessage",
    "/plan/base_path": "nav_msgs/msg/Path",
    "/plan/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/plan/room": "visualization_msgs/msg/MarkerArray",
    "/plan/chairs": "visualization_msgs/msg/MarkerArray",
}


@dataclass(frozen=True)
class BagSummary:
    """What was written: the bag folder, its storage, and messages per topic."""

    path: Path
    storage: str
    counts: dict[str, int]


def _ns(t: float) -> int:
    return round(t * 1e9)


class _Messages:
    """Builds the messages from the typestore's classes."""

    def __init__(self) -> None:
        from rosbags.typesys import Stores, get_typestore

        self.store = get_typestore(Stores.ROS2_HUMBLE)
        self.T = self.store.types

    def stamp(self, t: float) -> Any:
        ns = _ns(t)
        return self.T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)

    def duration(self, t: float) -> Any:
        ns = _ns(t)
        return self.T["builtin_interfaces/msg/Duration"](sec=ns // 10**9, nanosec=ns % 10**9)

    def header(self, t: float) -> Any:
        return self.T["std_msgs/msg/Header"](stamp=self.stamp(t), frame_id=_FRAME)

    def pose(self, p: Pose2, z: float = 0.0) -> Any:
        T = self.T
        q = T["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(p.yaw / 2), w=math.cos(p.yaw / 2)
        )
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=p.x, y=p.y, z=z), orientation=q
        )

    def tf(self, t: float, p: Pose2) -> Any:
        T = self.T
        q = T["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(p.yaw / 2), w=math.cos(p.yaw / 2)
        )
        tr = T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=p.x, y=p.y, z=0.0), rotation=q
        )
        ts = T["geometry_msgs/msg/TransformStamped"](
            header=self.header(t), child_frame_id=_BASE, transform=tr
        )
        return T["tf2_msgs/msg/TFMessage"](transforms=[ts])

    def path(self, t: float, stamps: Sequence[float], poses: Sequence[Pose2]) -> Any:
        T = self.T
        stamped = [
            T["geometry_msgs/msg/PoseStamped"](header=self.header(s), pose=self.pose(p))
            for s, p in zip(stamps, poses, strict=True)
        ]
        return T["nav_msgs/msg/Path"](header=self.header(t), poses=stamped)

    def joints(
        self, t: float, names: list[str], times: list[float], rows: list[list[float]]
    ) -> Any:
        import numpy as np

        T = self.T
        empty = np.zeros(0)
        points = [
            T["trajectory_msgs/msg/JointTrajectoryPoint"](
                positions=np.asarray(q, dtype=np.float64),
                velocities=empty,
                accelerations=empty,
                effort=empty,
                time_from_start=self.duration(s - t),
            )
            for s, q in zip(times, rows, strict=True)
        ]
        return T["trajectory_msgs/msg/JointTrajectory"](
            header=self.header(t), joint_names=names, points=points
        )

    def marker(
        self,
        t: float,
        ns: str,
        mid: int,
        shape: str,
        pose: Pose2,
        size: tuple[float, float, float],
        rgba: tuple[float, float, float, float],
        text: str,
    ) -> Any:
        import numpy as np

        T = self.T
        Marker = T["visualization_msgs/msg/Marker"]
        return Marker(
            header=self.header(t),
            ns=ns,
            id=mid,
            type=_CYLINDER if shape == "cylinder" else _CUBE,
            action=_ADD,
            pose=self.pose(pose, size[2] / 2),
            scale=T["geometry_msgs/msg/Vector3"](x=size[0], y=size[1], z=size[2]),
            color=T["std_msgs/msg/ColorRGBA"](r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
            lifetime=self.duration(0.0),
            frame_locked=False,
            points=[],
            colors=[],
            texture_resource="",
            texture=T["sensor_msgs/msg/CompressedImage"](
                header=self.header(t), format="", data=np.zeros(0, np.uint8)
            ),
            uv_coordinates=[],
            text=text,
            mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False,
        )

    def markers(self, items: list[Any]) -> Any:
        return self.T["visualization_msgs/msg/MarkerArray"](markers=items)


def _room_markers(m: _Messages, domain: Domain) -> Any:
    items = []
    h = domain.room.height
    for k, (name, body, pose) in enumerate(domain.room.walls()):
        o = body.placed_outline(pose)
        items.append(
            m.marker(
                0.0, "walls", k, "box", o.pose, (o.length, o.width, h), (0.4, 0.4, 0.4, 1.0), name
            )
        )
    spec = domain.table_spec
    for k, t in enumerate(domain.tables):
        size = (spec.depth, spec.width, spec.height)
        items.append(m.marker(0.0, "tables", k, "box", t.pose, size, (0.87, 0.72, 0.53, 1.0), t.id))
    for k, obs in enumerate(domain.obstacles):
        d = (2 * obs.radius, 2 * obs.radius) if obs.shape == "cylinder" else obs.size
        items.append(
            m.marker(
                0.0,
                "obstacles",
                k,
                obs.shape,
                obs.pose,
                (*d, obs.height),
                (0.44, 0.5, 0.56, 1.0),
                obs.id,
            )
        )
    for k, r in enumerate(domain.keep_clear):
        a = r.area
        items.append(
            m.marker(
                0.0,
                "keep_clear",
                k,
                "box",
                a.pose,
                (a.length, a.width, 0.01),
                (1.0, 0.84, 0.0, 0.5),
                r.id,
            )
        )
    return m.markers(items)


def _chair_markers(m: _Messages, domain: Domain, t: float, poses: dict[str, Pose2]) -> Any:
    spec = domain.chair_spec
    size = (spec.depth, spec.width, spec.height)
    return m.markers(
        [
            m.marker(t, "chairs", k, "box", poses[cid], size, (0.75, 0.22, 0.17, 1.0), cid)
            for k, cid in enumerate(sorted(poses))
        ]
    )


def _joint_columns(plan: Plan, robot: AeroRobot) -> tuple[list[str], list[int]]:
    """The exported joint names (in the plan's order) and their columns in the plan."""
    names = plan.trajectory.joint_names or []
    wanted = {robot.joint_names[i] for g in EXPORT_GROUPS for i in robot.groups.get(g, ())}
    cols = [k for k, n in enumerate(names) if n in wanted]
    return [names[k] for k in cols], cols


def _write_all(
    writer: Any, m: _Messages, domain: Domain, plan: Plan, robot: AeroRobot
) -> dict[str, int]:
    conns = {
        topic: writer.add_connection(topic, kind, typestore=m.store)
        for topic, kind in _TOPICS.items()
    }
    counts = dict.fromkeys(_TOPICS, 0)

    def put(topic: str, t: float, msg: Any) -> None:
        writer.write(conns[topic], _ns(t), bytes(m.store.serialize_cdr(msg, _TOPICS[topic])))
        counts[topic] += 1

    tr = plan.trajectory
    base = [Pose2(*b) for b in tr.base]
    put("/plan/room", 0.0, _room_markers(m, domain))
    poses = {cid: Pose2(*p) for cid, p in plan.initial_chairs.items()}
    put("/plan/chairs", 0.0, _chair_markers(m, domain, 0.0, poses))
    names, cols = _joint_columns(plan, robot)
    actions: list[Action] = sorted(plan.actions, key=lambda a: a.start)
    events: list[tuple[float, int, str, Any]] = []
    for a in actions:
        t0 = tr.t[a.start]
        span = range(a.start, a.end + 1)
        events.append(
            (t0, 0, "/plan/base_path", m.path(t0, [tr.t[i] for i in span], [base[i] for i in span]))
        )
        if tr.joints is not None and cols:
            rows = [[tr.joints[i][c] for c in cols] for i in span]
            events.append(
                (
                    t0,
                    1,
                    "/plan/joint_trajectory",
                    m.joints(t0, names, [tr.t[i] for i in span], rows),
                )
            )
    for k, t in enumerate(tr.t):
        events.append((t, 2, "/tf", m.tf(t, base[k])))
        held, hp = tr.held[k], tr.held_pose[k]
        if held is not None and hp is not None and Pose2(*hp) != poses.get(held):
            poses[held] = Pose2(*hp)
            events.append((t, 3, "/plan/chairs", _chair_markers(m, domain, t, dict(poses))))
    for t, _, topic, msg in sorted(events, key=lambda e: (e[0], e[1])):
        put(topic, t, msg)
    return counts


def export_rosbag(
    domain: Domain, plan: Plan, out: str | Path, robot: AeroRobot, *, storage: str = "mcap"
) -> BagSummary:
    """Write ``plan`` (made for ``domain`` by ``robot``) as the ROS 2 bag folder ``out`` (see
    the module docstring).

    Raises:
        InputError: ``out`` exists already, or ``storage`` is not one of :data:`STORAGES`.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    if storage not in STORAGES:
        raise InputError(f"storage must be one of {', '.join(STORAGES)}, got {storage!r}")
    target = Path(out)
    if target.exists() or target.is_symlink():
        raise InputError("exists already; a bag is written only into a new folder", file=target)
    if not target.parent.is_dir():
        raise InputError("the folder it would be written into does not exist", file=target)
    tmp = target.with_name(f".{target.name}.partial")
    shutil.rmtree(tmp, ignore_errors=True)
    m = _Messages()
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    try:
        with Writer(tmp, version=8, storage_plugin=plugin) as writer:
            counts = _write_all(writer, m, domain, plan, robot)
        # the storage file is named after the folder: rename it with the folder
        for f in tmp.iterdir():
            if f.name.startswith(tmp.name):
                f.rename(tmp / f.name.replace(tmp.name, target.name, 1))
        meta = tmp / "metadata.yaml"
        meta.write_text(
            meta.read_text(encoding="utf-8").replace(tmp.name, target.name), encoding="utf-8"
        )
        tmp.rename(target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return BagSummary(target, storage, counts)
