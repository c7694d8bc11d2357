"""The plan in 3D with meshcat: a live viewer on 127.0.0.1 and a self-contained HTML animation.

The scene: the room (floor, walls), the tables (top slab on four legs) with their slots marked
on the floor, the chairs as office chairs (five-star base on casters, gas column, seat,
backrest), the base path drawn on the floor in the colour of the grasp mode, and the robot from
its URDF (pinocchio's visual geometry model), every joint animated along the plan.  The held
chair moves with the hands; the active hands light up in the colour of the grasp mode (blue both
arms, orange right, green left, as in the top view).  The default camera is framed on the room.

Everything is one keyframe animation played at real speed: the robot base and each chair are
animated in the room frame, the robot's links in the base frame, so the links only cost keys
while the joints move.  Keys that linear interpolation reproduces are dropped
(:func:`tamp_chairs.viz.frames.reduce_keys`) and values are sent as float32 arrays, which keeps
the 460 s school plan at a few MB.

``plan.html`` (:func:`write_html`) also carries a small overlay: the plan's name, a legend and
the current action, and it reads the page's fragment: ``plan.html#t=120`` opens paused at
120 s; ``#t=120&play`` plays from there (changing the fragment later seeks again).  When the
scene is loaded (and seeked) the page sets ``document.body.dataset.tampReady = "1"``, and after
each seek ``document.body.dataset.tampTime`` to the time shown [s].

meshcat is imported here only, never by ``import tamp_chairs``.  Every meshcat server this
module starts listens on 127.0.0.1 only (its web server and its ZMQ socket, at ports the system
picks), and is ended before the function that started it returns (or when a
:class:`LiveViewer` is closed).  It also dies with the process that started it: SIGTERM and
SIGHUP end it before they end :func:`view` and :func:`write_html`, and if that process dies
otherwise (SIGKILL, a crash) the server ends itself (``PR_SET_PDEATHSIG`` on Linux, and a
watchdog on its parent's pid).
"""

from __future__ import annotations

import contextlib
import html
import io
import json
import logging
import math
import os
import signal
import subprocess
import sys
import threading
import time
import warnings
import webbrowser
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.domain import Domain
from tamp_chairs.errors import TampChairsError
from tamp_chairs.plan import Plan, load_plan_and_domain
from tamp_chairs.viz.frames import (
    GRASP_MODES,
    PlanFrames,
    active_modes,
    reduce_keys,
    sample_plan,
    yaw_quaternions,
)

__all__ = [
    "DEFAULT_FPS",
    "MODE_HEX",
    "LiveViewer",
    "build_scene",
    "view",
    "view_file",
    "write_html",
]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

DEFAULT_FPS = 10.0
"""Animation keys per second of plan time [1/s]: the viewer interpolates in between, so 10 is
smooth at the robot's 0.3 m/s and keeps the school plan (460 s) near 2 MB."""

MODE_HEX = {"two_arm": 0x1F77B4, "right": 0xFF7F0E, "left": 0x2CA02C}
"""Grasp mode -> colour (matplotlib's tab:blue, tab:orange, tab:green, as in the top view)."""
_NO_MODE_HEX = 0x8C8C8C
_HANDS = {"two_arm": ("left", "right"), "right": ("right",), "left": ("left",)}

_ROOT = "tamp"
_WALL_CUT = 0.35  # walls are drawn this high [m]
_FLOOR_HEX, _WALL_HEX = 0xE6E2DA, 0x7A7A7A
_TABLE_TOP_HEX, _TABLE_LEG_HEX = 0xDEB887, 0x8B5A2B
_SLOT_HEX = 0x8E44AD
_CHAIR_HEX, _CHAIR_BASE_HEX = 0xC0392B, 0x2B2B2B
_ROBOT_HEX, _ROBOT_BASE_HEX = 0xD8D8D8, 0x4A4A4A


# -- small geometry helpers --------------------------------------------------------------------
def _matrix(x: float, y: float, yaw: float, z: float = 0.0) -> FloatArray:
    """Homogeneous 4x4 transform of a rotation by ``yaw`` [rad] about z and a translation
    ``(x, y, z)`` [m]."""
    c, s = math.cos(yaw), math.sin(yaw)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:3, 3] = [x, y, z]
    return m


def _f32(values: NDArray[Any]) -> Any:
    """A float32 array as msgpack's typed-array extension (meshcat's viewer decodes it into a
    ``Float32Array``)."""
    import umsgpack

    return umsgpack.Ext(0x17, np.ascontiguousarray(values, dtype="<f4").tobytes())


class _Track:
    """One three.js keyframe track: ``name`` (``.position``, ``.quaternion``, ``.visible``),
    value ``kind`` (vector3, quaternion, bool), key ``frames`` and ``values``."""

    def __init__(self, name: str, kind: str, frames: NDArray[Any], values: Any) -> None:
        self.name, self.kind, self.frames, self.values = name, kind, frames, values

    def lower(self) -> dict[str, Any]:
        values = self.values
        if not isinstance(values, list):
            values = _f32(np.asarray(values).reshape(-1))
        return {
            "name": self.name,
            "type": self.kind,
            "times": _f32(np.asarray(self.frames, dtype=float)),
            "values": values,
        }


class _Animation:
    """The set_animation command: one clip per animated node (paths as meshcat ``Path``)."""

    def __init__(self, fps: float) -> None:
        self.fps = fps
        self.clips: dict[str, list[_Track]] = {}

    def add_pose(self, path: str, position: FloatArray, quaternion: FloatArray) -> None:
        """Animate node ``path`` through ``position (F, 3)`` [m] and ``quaternion (F, 4)``
        (x, y, z, w), one per frame; redundant keys are dropped."""
        tracks = self.clips.setdefault(path, [])
        keep = reduce_keys(position, tol=1e-4)
        tracks.append(_Track(".position", "vector3", keep, position[keep]))
        quat = _continuous(quaternion)
        keep = reduce_keys(quat, tol=2e-4)
        tracks.append(_Track(".quaternion", "quaternion", keep, quat[keep]))

    def add_visible(self, path: str, visible: NDArray[np.bool_]) -> None:
        """Show node ``path`` on the frames where ``visible`` is true (discrete keys at every
        change)."""
        v = np.asarray(visible, dtype=bool)
        change = np.flatnonzero(v[1:] != v[:-1]) + 1
        keep = np.unique(np.concatenate([[0], change, [len(v) - 1]]))
        tracks = self.clips.setdefault(path, [])
        tracks.append(_Track(".visible", "bool", keep, [bool(x) for x in v[keep]]))

    def key_count(self) -> int:
        """Total number of keys over every track."""
        return sum(len(t.frames) for tracks in self.clips.values() for t in tracks)

    def lower(self) -> dict[str, Any]:
        return {
            "type": "set_animation",
            "path": "",
            "animations": [
                {
                    "path": path,
                    "clip": {
                        "fps": self.fps,
                        "name": "default",
                        "tracks": [t.lower() for t in tracks],
                    },
                }
                for path, tracks in self.clips.items()
            ],
            "options": {"play": True, "repetitions": 1},
        }


def _continuous(quat: FloatArray) -> FloatArray:
    """``quat (F, 4)`` with signs flipped so that consecutive quaternions agree (q and -q are
    the same rotation; interpolation and key reduction want the near one)."""
    q = np.array(quat, dtype=float)
    for i in range(1, len(q)):
        if float(np.dot(q[i - 1], q[i])) < 0.0:
            q[i] = -q[i]
    return q


# -- the scene ---------------------------------------------------------------------------------
def _node(vis: Any, *parts: str) -> Any:
    return vis["/".join((_ROOT, *parts))]


def _path(vis: Any, *parts: str) -> str:
    """The full meshcat path of a node, as the animation command names it."""
    return str(_node(vis, *parts).path.lower())


def _box(
    vis: Any, parts: tuple[str, ...], size: Any, colour: int, m: FloatArray, **mat: Any
) -> None:
    import meshcat.geometry as g

    node = _node(vis, *parts)
    node.set_object(g.Box([float(s) for s in size]), g.MeshLambertMaterial(color=colour, **mat))
    node.set_transform(m)


def _draw_room(vis: Any, domain: Domain) -> None:
    room = domain.room
    floor = 0.02
    _box(
        vis,
        ("room", "floor"),
        (room.width, room.depth, floor),
        _FLOOR_HEX,
        _matrix(room.width / 2, room.depth / 2, 0.0, -floor / 2),
    )
    # cut-away walls: full-height walls would hide the room from any camera above it
    height = min(room.height, _WALL_CUT)
    for name, body, pose in room.walls():
        for k, part in enumerate(body.parts):
            p = pose @ part.box.pose
            _box(
                vis,
                ("room", "walls", f"{name}_{k}"),
                (part.box.length, part.box.width, height),
                _WALL_HEX,
                _matrix(p.x, p.y, p.yaw, height / 2),
            )


def _draw_tables(vis: Any, domain: Domain) -> None:
    body = domain.table_spec.body()
    top_z = max(p.z_max for p in body.parts)
    for table in domain.tables:
        for k, part in enumerate(body.parts):
            p = table.pose @ part.box.pose
            colour = _TABLE_TOP_HEX if part.z_max >= top_z - 1e-9 else _TABLE_LEG_HEX
            _box(
                vis,
                ("tables", table.id, f"part{k}"),
                (part.box.length, part.box.width, part.height),
                colour,
                _matrix(p.x, p.y, p.yaw, part.z_center),
            )
        for slot in table.slots:
            spec = domain.chair_spec
            pose = slot.pose
            _box(
                vis,
                ("slots", slot.id, "area"),
                (spec.depth, spec.width, 0.004),
                _SLOT_HEX,
                _matrix(pose.x, pose.y, pose.yaw, 0.002),
                opacity=0.35,
                transparent=True,
            )
            # an arrow-like bar from the slot centre along the chair's facing direction
            front = pose.x + 0.15 * math.cos(pose.yaw), pose.y + 0.15 * math.sin(pose.yaw)
            _box(
                vis,
                ("slots", slot.id, "facing"),
                (0.3, 0.04, 0.006),
                _SLOT_HEX,
                _matrix(front[0], front[1], pose.yaw, 0.003),
            )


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
                _matrix(part.box.pose.x, part.box.pose.y, part.box.pose.yaw, part.z_center),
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
            _matrix(
                0.5 * reach * math.cos(a), 0.5 * reach * math.sin(a), a, 2 * caster + leg_h / 2
            ),
        )
        node = _node(vis, "chairs", cid, f"caster{k}")
        node.set_object(g.Sphere(caster), g.MeshLambertMaterial(color=_CHAIR_BASE_HEX))
        node.set_transform(_matrix(reach * math.cos(a), reach * math.sin(a), 0.0, caster))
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
            _matrix(part.box.pose.x, part.box.pose.y, part.box.pose.yaw, part.z_center),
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
            for h in (MODE_HEX.get(m or "", _NO_MODE_HEX) for m in modes[1:])
        ]
    )
    colours = np.repeat(rgb, 2, axis=0)
    geom = g.PointsGeometry(points.T.astype(np.float32), color=colours.T.astype(np.float32))
    _node(vis, "path").set_object(
        g.LineSegments(geom, g.LineBasicMaterial(vertexColors=True, linewidth=2))
    )


class _RobotGeometry:
    """The robot's visual geometry from its URDF (pinocchio's VISUAL geometry model)."""

    def __init__(self) -> None:
        import pinocchio as pin

        from tamp_chairs.robot import default_robot

        self.robot = default_robot()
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
            out[:, robot.robot.q_index(name)] = frames.joints[:, j]
    return out


def build_scene(vis: Any, domain: Domain, plan: Plan, *, fps: float = DEFAULT_FPS) -> int:
    """Draw ``domain`` and the animation of ``plan`` into the meshcat visualiser ``vis``.

    Args:
        vis: a ``meshcat.Visualizer``.
        fps: animation keys per second of plan time [1/s].

    Returns:
        The number of animation keys sent.
    """
    import meshcat.geometry as g

    frames = sample_plan(plan, fps)
    vis[_ROOT].delete()
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    _frame_camera(vis, domain)
    _draw_room(vis, domain)
    _draw_tables(vis, domain)
    _draw_path(vis, plan)

    anim = _Animation(fps)
    for cid, poses in frames.chairs.items():
        _draw_chair(vis, domain, cid)
        node = _node(vis, "chairs", cid)
        node.set_transform(_matrix(poses[0, 0], poses[0, 1], poses[0, 2]))
        position = np.hstack([poses[:, :2], np.zeros((len(poses), 1))])
        anim.add_pose(_path(vis, "chairs", cid), position, yaw_quaternions(poses[:, 2]))

    robot = _RobotGeometry()
    robot.draw(vis)
    b = frames.base
    _node(vis, "robot").set_transform(_matrix(b[0, 0], b[0, 1], b[0, 2]))
    position = np.hstack([b[:, :2], np.zeros((len(b), 1))])
    anim.add_pose(_path(vis, "robot"), position, yaw_quaternions(b[:, 2]))

    q = _joint_matrix(plan, frames, robot)
    changed = np.ones(len(q), dtype=bool)
    changed[1:] = np.any(np.abs(np.diff(q, axis=0)) > 1e-9, axis=1)
    link_pos = np.empty((len(robot.names), len(q), 3))
    link_quat = np.empty((len(robot.names), len(q), 4))
    import pinocchio as pin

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

    # the active hands light up in the grasp mode's colour
    hands = robot.hand_geometries()
    for mode in GRASP_MODES:
        code = 1 + GRASP_MODES.index(mode)
        for side in _HANDS[mode]:
            if side not in hands:
                continue
            marker = _node(vis, "robot", "links", hands[side], f"mode_{mode}")
            marker.set_object(
                g.Sphere(0.09),
                g.MeshBasicMaterial(color=MODE_HEX[mode], opacity=0.9, transparent=True),
            )
            marker.set_property("visible", bool(frames.mode[0] == code))
            anim.add_visible(
                _path(vis, "robot", "links", hands[side], f"mode_{mode}"), frames.mode == code
            )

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


def _frame_camera(vis: Any, domain: Domain) -> None:
    """Frame the room: the scene is shifted so that the room centre is the world origin (the
    point the viewer's orbit controls turn about), and the default camera looks at it from the
    south, high enough to see the whole floor."""
    room = domain.room
    vis[_ROOT].set_transform(_matrix(-room.width / 2, -room.depth / 2, 0.0))
    span = max(room.width * 0.75, room.depth)
    dx, dy, dz = 0.0, -0.55 * span, 0.95 * span  # camera offset from the room centre [m]
    vis["/Cameras/default"].set_transform(np.eye(4))
    # the camera object lives in three.js's y-up frame: (x, y, z)_room -> (x, z, -y)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [dx, dz, -dy])


# -- the meshcat server ------------------------------------------------------------------------
_HOST = "127.0.0.1"
"""The only address the meshcat server listens on (web server and ZMQ socket)."""

_SERVER_START_TIMEOUT = 60.0  # how long the server process may take to report its URLs [s]
_WATCHDOG_PERIOD_MS = 250  # how often the server checks that its parent is alive [ms]

# The program the server process runs (``python -c``; it imports meshcat's server only, not
# tamp_chairs, so it starts in about half the time).  meshcat's own launcher binds the web
# server on every interface (``app.listen(port)``), so this one runs meshcat's bridge with a
# ``listen`` that binds ``host`` only, and the ZMQ socket on ``host`` at a port the system picks.
# It dies with its parent: by ``PR_SET_PDEATHSIG`` on Linux (when asked: only a parent's main
# thread lives as long as the process), and on any POSIX system by a watchdog that stops the
# server once it has been reparented.  It reports ``{"zmq_url": ..., "web_url": ...}`` as one
# JSON line on stdout, then sends its own output to /dev/null (nobody reads the pipes after
# start-up, and a full pipe would block it).
_SERVER_PROGRAM = """\
import ctypes, json, os, signal, sys, warnings
parent, host, pdeathsig = int(sys.argv[1]), sys.argv[2], sys.argv[3] == "1"
if pdeathsig and sys.platform.startswith("linux"):
    PR_SET_PDEATHSIG = 1
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
if os.getppid() != parent:  # the parent died before the line above
    sys.exit(0)
warnings.simplefilter("ignore", DeprecationWarning)
import tornado.httpserver, tornado.ioloop, tornado.netutil, zmq
from meshcat.servers.zmqserver import ZMQWebSocketBridge

class LoopbackBridge(ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        def listen(port, **kwargs):
            sockets = tornado.netutil.bind_sockets(port, address=host)
            tornado.httpserver.HTTPServer(app, **kwargs).add_sockets(sockets)
            self.bound_port = sockets[0].getsockname()[1]
        app.listen = listen
        return app

bridge = LoopbackBridge(zmq_url="tcp://%s:*" % host, host=host, port=0)
bridge.zmq_url = bridge.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
bridge.fileserver_port = bridge.bound_port
bridge.web_url = "http://%s:%d/static/" % (host, bridge.bound_port)

def watchdog():
    if os.getppid() != parent:
        bridge.ioloop.stop()

tornado.ioloop.PeriodicCallback(watchdog, int(sys.argv[4])).start()
print(json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url}), flush=True)
null = os.open(os.devnull, os.O_WRONLY)
os.dup2(null, 1)
os.dup2(null, 2)
bridge.run()
os._exit(0)
"""


class _Terminated(BaseException):
    """SIGTERM (or SIGHUP) turned into an exception, so that the ``finally`` blocks on the way
    out end the meshcat server; :func:`_signals_end_the_server` delivers the signal again."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum: int, frame: object) -> None:
    raise _Terminated(signum)


@contextlib.contextmanager
def _signals_end_the_server() -> Iterator[None]:
    """Within this context, SIGTERM and SIGHUP (where left at their default, which would end
    the process without running ``finally`` blocks) raise :class:`_Terminated`.  On the way
    out the previous handlers are restored and a signal that arrived is raised again, so the
    process still ends by it (and its exit status says so).  Outside the main thread, where
    Python cannot set handlers, it does nothing (the server still dies with the process)."""
    installed: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for name in ("SIGTERM", "SIGHUP"):
            signum = getattr(signal, name, None)
            if signum is not None and signal.getsignal(signum) == signal.SIG_DFL:
                installed[signum] = signal.signal(signum, _raise_terminated)
    received: _Terminated | None = None
    try:
        yield
    except _Terminated as exc:
        received = exc
    finally:
        for signum, previous in installed.items():
            signal.signal(signum, previous)
    if received is not None:
        log.info("meshcat server ended on signal %d", received.signum)
        signal.raise_signal(received.signum)
        raise received  # only if the restored handler did not end the process


def _start_server() -> tuple[subprocess.Popen[bytes], str]:
    """Start a meshcat server process on 127.0.0.1 (see ``_SERVER_PROGRAM``) and wait until
    it reports its URLs; returns the process and its ZMQ URL.

    Raises:
        TampChairsError: the server exited or did not report within
            ``_SERVER_START_TIMEOUT`` (the message carries its stderr).
    """
    import meshcat

    root = os.path.dirname(os.path.dirname(os.path.abspath(meshcat.__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    safe_path = ["-P"] if sys.version_info >= (3, 11) else []  # no cwd on the child's sys.path
    in_main_thread = threading.current_thread() is threading.main_thread()
    args = [str(os.getpid()), _HOST, "1" if in_main_thread else "0", str(_WATCHDOG_PERIOD_MS)]
    proc = subprocess.Popen(
        [sys.executable, "-u", *safe_path, "-c", _SERVER_PROGRAM, *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        start_new_session=True,  # Ctrl-C in the terminal reaches the parent only
    )
    try:
        line = _read_line(proc, _SERVER_START_TIMEOUT)
        urls = json.loads(line) if line else None
        if not isinstance(urls, dict) or not isinstance(urls.get("zmq_url"), str):
            raise TampChairsError(_server_failure(proc, line))
    except BaseException:
        _stop_server(None, proc)
        raise
    log.debug("meshcat server pid %d: zmq %s, web %s", proc.pid, urls["zmq_url"], urls["web_url"])
    return proc, str(urls["zmq_url"])


def _read_line(proc: subprocess.Popen[bytes], timeout: float) -> bytes:
    """The first line ``proc`` writes on stdout (``b""`` if it closes stdout or ``timeout``
    [s] passes first).  Read in a thread: a blocking read on a pipe has no portable timeout."""
    assert proc.stdout is not None
    stdout = proc.stdout
    lines: list[bytes] = []
    reader = threading.Thread(target=lambda: lines.append(stdout.readline()), daemon=True)
    reader.start()
    reader.join(timeout)
    return lines[0] if lines else b""


def _server_failure(proc: subprocess.Popen[bytes], line: bytes) -> str:
    """Why the server did not start, in one message (ends the process to read its stderr)."""
    if proc.poll() is None:
        proc.kill()
        what = f"did not report its URLs within {_SERVER_START_TIMEOUT:g} s"
    else:
        what = f"exited with status {proc.returncode}"
    assert proc.stderr is not None
    proc.wait()
    err = proc.stderr.read().decode("utf-8", "replace").strip().splitlines()
    said = line.decode("utf-8", "replace").strip()
    detail = "; ".join(x for x in (said, *err[-3:]) if x)
    return f"the meshcat server {what}" + (f": {detail}" if detail else "")


@contextlib.contextmanager
def _visualizer(*, handle_signals: bool = True) -> Iterator[Any]:
    """A ``meshcat.Visualizer`` with its own server process on 127.0.0.1 only (web server and
    ZMQ socket); the process is ended (and waited for) when the context exits, whatever
    happened inside.  With ``handle_signals``, SIGTERM and SIGHUP inside the context end the
    server before the process ends (:func:`_signals_end_the_server`; a caller whose context
    is not lexical, as :class:`LiveViewer`, passes ``False``).  If the process dies anyway
    (SIGKILL, a crash), the server ends itself (see ``_SERVER_PROGRAM``)."""
    try:
        with warnings.catch_warnings():  # its server module imports a deprecated pyzmq module
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
    except ImportError as exc:  # pragma: no cover - meshcat is a dependency
        raise ImportError(f"the meshcat viewer needs the meshcat package: {exc}") from exc
    signals = _signals_end_the_server() if handle_signals else contextlib.nullcontext()
    with signals:
        proc, zmq_url = _start_server()
        vis: Any = None
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL
                vis = meshcat.Visualizer(zmq_url=zmq_url)
            vis.window.server_proc = proc
            log.debug("meshcat server pid %d at %s", proc.pid, vis.url())
            yield vis
        finally:
            _stop_server(vis, proc)


def _stop_server(vis: Any, proc: subprocess.Popen[bytes]) -> None:
    """Close the ZMQ socket (if ``vis``) and end the server process group (the server was
    started in a session of its own); wait for it so that no zombie is left."""
    if vis is not None:
        with contextlib.suppress(Exception):
            vis.window.zmq_socket.close(linger=0)
    if proc.poll() is None:
        _signal_group(proc, signal.SIGTERM)
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            _signal_group(proc, getattr(signal, "SIGKILL", signal.SIGTERM))
            proc.wait(timeout=5)
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()
    log.debug("meshcat server pid %d ended (%s)", proc.pid, proc.returncode)


def _signal_group(proc: subprocess.Popen[bytes], signum: int) -> None:
    """Send ``signum`` to the process group ``proc`` leads (to ``proc`` where there are no
    process groups)."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        if hasattr(os, "killpg"):
            os.killpg(proc.pid, signum)
        else:  # pragma: no cover - Windows
            proc.send_signal(signum)


# -- HTML --------------------------------------------------------------------------------------
_OVERLAY = """
<style>
  #tamp-overlay {{position: fixed; left: 10px; top: 10px; z-index: 10; max-width: 420px;
    font: 13px/1.35 sans-serif; color: #222; background: rgba(255,255,255,0.85);
    border-radius: 6px; padding: 8px 10px; pointer-events: none;}}
  #tamp-overlay b {{font-size: 14px;}}
  #tamp-overlay .sw {{display: inline-block; width: 11px; height: 11px; border-radius: 6px;
    margin: 0 4px 0 10px; vertical-align: -1px;}}
  #tamp-now {{margin-top: 4px; font-family: monospace;}}
</style>
<div id="tamp-overlay"><b>{title}</b><br>{legend}<div id="tamp-now"></div></div>
<script>
(function () {{
  const actions = {actions};
  const expected = {commands};  // scene commands in this page; seek only after all are applied
  let handled = 0;
  const handle = viewer.handle_command_bytearray.bind(viewer);
  viewer.handle_command_bytearray = function (bytes) {{
    try {{ handle(bytes); }} finally {{ handled += 1; }}
  }};
  const now = document.getElementById("tamp-now");
  function label(t) {{
    let text = "";
    for (const a of actions) {{ if (a[0] <= t + 1e-6) text = a[2]; else break; }}
    return "t = " + t.toFixed(1) + " s  " + text;
  }}
  function tick() {{
    now.textContent = label(viewer.animator.time || 0);
    requestAnimationFrame(tick);
  }}
  function afterTwoFrames(f) {{ requestAnimationFrame(() => requestAnimationFrame(f)); }}
  // #t=SECONDS: pause there; #t=SECONDS&play: play from there (also when the fragment changes)
  function seekFromHash() {{
    const params = new URLSearchParams(location.hash.slice(1));
    if (!params.has("t")) return;
    const t = parseFloat(params.get("t"));
    if (!isFinite(t)) return;
    const anim = viewer.animator;
    const clamped = Math.max(0, Math.min(anim.duration, t));
    anim.pause();
    anim.seek(clamped);
    anim.display_progress(clamped);
    if (params.has("play")) anim.play();
    now.textContent = label(clamped);
    afterTwoFrames(() => {{ document.body.dataset.tampTime = String(clamped); }});
  }}
  function ready() {{
    const anim = (typeof viewer !== "undefined") ? viewer.animator : null;
    if (!anim || anim.actions.length === 0 || handled < expected) {{
      setTimeout(ready, 20);
      return;
    }}
    seekFromHash();
    window.addEventListener("hashchange", seekFromHash);
    afterTwoFrames(() => {{ document.body.dataset.tampReady = "1"; }});
    tick();
  }}
  ready();
}})();
</script>
"""


def _overlay(domain: Domain, plan: Plan, commands: int) -> str:
    t = plan.trajectory.t
    duration = t[-1] if t else 0.0
    title = html.escape(
        f"{domain.name} (seed {plan.seed}), planner {plan.planner}: "
        f"{len(plan.initial_chairs)} chairs, {duration:.0f} s"
    )
    names = {"two_arm": "both arms", "right": "right hand", "left": "left hand"}
    legend = "".join(
        f'<span class="sw" style="background:#{MODE_HEX[m]:06x}"></span>{names[m]}'
        for m in GRASP_MODES
    )
    actions = []
    for a in plan.actions:
        start = t[a.start] if 0 <= a.start < len(t) else 0.0
        mode = f" ({names.get(a.mode, a.mode)})" if a.mode and a.type != "approach" else ""
        actions.append([round(start, 3), a.type, f"{a.type} {a.chair}{mode}"])
    return _OVERLAY.format(
        title=title,
        legend=legend,
        actions=json.dumps(actions).replace("</", "<\\/"),
        commands=commands,
    )


def write_html(domain: Domain, plan: Plan, path: str | Path, *, fps: float = DEFAULT_FPS) -> Path:
    """Write ``plan.html``: a self-contained meshcat animation of the whole plan.

    The page inlines the viewer's JavaScript and the scene, so it opens offline (file://);
    it plays the plan at real speed with meshcat's controls (play, pause, the time scrubber,
    the time scale).  See the module docstring for the ``#t=SECONDS`` fragment.

    Args:
        path: the file to write.
        fps: animation keys per second of plan time [1/s] (the viewer interpolates between
            keys; a lower rate gives a smaller file).

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    path = Path(path)
    t0 = time.perf_counter()
    with _visualizer() as vis:
        build_scene(vis, domain, plan, fps=fps)
        page = str(vis.static_html())
    page = page.replace(
        "<title>MeshCat</title>", f"<title>{html.escape(domain.name)}: plan</title>"
    )
    marker = '<script id="embedded-json"></script>'
    overlay = _overlay(domain, plan, page.count(".then(buffer => viewer.handle_command_bytearray("))
    page = page.replace(marker, overlay + marker) if marker in page else page + overlay
    path.write_text(page, encoding="utf-8")
    log.info(
        "wrote %s (%.2f MB) in %.1f s",
        path,
        path.stat().st_size / 1e6,
        time.perf_counter() - t0,
    )
    return path


# -- live viewer -------------------------------------------------------------------------------
class LiveViewer:
    """A live meshcat viewer of a plan on 127.0.0.1; the animation plays when a browser opens
    :attr:`url`.  Use it as a context manager (or call :meth:`close`): closing ends the meshcat
    server process.

    Args:
        fps: animation keys per second of plan time [1/s].
    """

    def __init__(self, domain: Domain, plan: Plan, *, fps: float = DEFAULT_FPS) -> None:
        self._stack = contextlib.ExitStack()
        try:
            # no signal handlers here: this object outlives any lexical scope (the server
            # still ends with the process, see _SERVER_PROGRAM)
            self.vis: Any = self._stack.enter_context(_visualizer(handle_signals=False))
            build_scene(self.vis, domain, plan, fps=fps)
        except BaseException:
            self._stack.close()
            raise
        self.url: str = str(self.vis.url())
        self.duration: float = float(plan.trajectory.t[-1]) if plan.trajectory.t else 0.0
        self.server: subprocess.Popen[bytes] = self.vis.window.server_proc
        log.info("meshcat viewer at %s", self.url)

    def close(self) -> None:
        """End the meshcat server (idempotent)."""
        self._stack.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def view(
    domain: Domain,
    plan: Plan,
    *,
    open_browser: bool = False,
    block: bool = True,
    duration: float | None = None,
    fps: float = DEFAULT_FPS,
) -> str:
    """Show ``plan`` in a live meshcat viewer on 127.0.0.1 and play it.

    The URL is logged (INFO) and returned.  The meshcat server is ended before this returns,
    however it returns (Ctrl-C included); on SIGTERM or SIGHUP it is ended first and the
    signal then ends the process as it would have (when the signal is at its default and this
    runs in the main thread), and if the process dies otherwise the server ends itself.

    Args:
        open_browser: also open the URL in the system's web browser.
        block: keep the viewer open until Ctrl-C, or until ``duration`` [s] has passed;
            ``False`` returns as soon as the scene is sent (and closes the viewer).
        duration: how long to keep the viewer open when blocking [s] (``None``: until Ctrl-C).
        fps: animation keys per second of plan time [1/s].

    Returns:
        The viewer's URL (no longer served once this returns).
    """
    with _signals_end_the_server(), LiveViewer(domain, plan, fps=fps) as viewer:
        if open_browser:
            webbrowser.open(viewer.url, new=2)
        if block:
            log.info(
                "meshcat viewer at %s: the plan (%.0f s) plays when the page opens; %s",
                viewer.url,
                viewer.duration,
                "Ctrl-C closes it" if duration is None else f"closing in {duration:g} s",
            )
            deadline = None if duration is None else time.monotonic() + duration
            try:
                while deadline is None or time.monotonic() < deadline:
                    time.sleep(0.1 if deadline is None else min(0.1, deadline - time.monotonic()))
            except KeyboardInterrupt:
                log.info("closing the meshcat viewer")
        return viewer.url


def view_file(
    plan_path: str | Path,
    *,
    open_browser: bool = False,
    block: bool = True,
    duration: float | None = None,
) -> str:
    """Replay a saved ``plan.json`` in the live viewer (``tamp-chairs view DIR/plan.json``);
    the domain is reloaded from the file and seed the plan records.  See :func:`view`.

    Raises:
        PlanError: the plan cannot be read, is not a valid plan, its domain file is missing or
            lacks one of its chairs (:func:`~tamp_chairs.plan.load_plan_and_domain`, before the
            server starts).
    """
    domain, plan = load_plan_and_domain(plan_path)
    return view(
        domain,
        plan,
        open_browser=open_browser,
        block=block,
        duration=duration,
    )
