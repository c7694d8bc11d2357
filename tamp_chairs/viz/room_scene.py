"""The static part of the meshcat scene: the meshcat node helpers, the room (floor, cut-away
walls), the obstacles and keep-clear regions, and the tables (top slab on four legs) with their
slots.  meshcat is imported inside the functions that draw."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tamp_chairs.domain import Domain
from tamp_chairs.domain.occupancy import OccupancyGrid, grid_boxes
from tamp_chairs.geometry import Box2, Pose2
from tamp_chairs.viz.animation import FloatArray, pose_matrix

__all__: list[str] = []  # private to tamp_chairs.viz.scene

_ROOT = "tamp"
_WALL_CUT = 0.35  # walls are drawn this high [m]
_FLOOR_HEX, _WALL_HEX = 0xE6E2DA, 0x7A7A7A
_TABLE_TOP_HEX, _TABLE_LEG_HEX = 0xDEB887, 0x8B5A2B
_SLOT_HEX = 0x8E44AD
_OBSTACLE_HEX, _KEEP_CLEAR_HEX = 0x708090, 0xFFD700
_CHAIR_HEX, _CHAIR_BASE_HEX = 0xC0392B, 0x2B2B2B
_ROBOT_HEX, _ROBOT_BASE_HEX = 0xD8D8D8, 0x4A4A4A


# -- nodes -------------------------------------------------------------------------------------
def _node(vis: Any, *parts: str) -> Any:
    """The meshcat node ``tamp/PART/...`` of ``vis``."""
    return vis["/".join((_ROOT, *parts))]


def _path(vis: Any, *parts: str) -> str:
    """The full meshcat path of a node, as the animation command names it."""
    return str(_node(vis, *parts).path.lower())


def _box(
    vis: Any, parts: tuple[str, ...], size: Any, colour: int, m: FloatArray, **mat: Any
) -> None:
    """A box of ``size`` (x, y, z) [m] at pose ``m`` (4x4), Lambert-shaded in ``colour``."""
    import meshcat.geometry as g

    node = _node(vis, *parts)
    node.set_object(g.Box([float(s) for s in size]), g.MeshLambertMaterial(color=colour, **mat))
    node.set_transform(m)


# -- the room ----------------------------------------------------------------------------------
def _floor_tiles(domain: Domain, cell: float = 0.05) -> list[Box2]:
    """The floor as boxes: the room's rectangle, or the cells of ``cell`` [m] whose centres lie
    inside its outline, merged into boxes (a few dozen for an L-shaped room)."""
    room = domain.room
    x0, y0, x1, y1 = room.bounds
    poly = room.polygon()
    if poly is None:
        return [Box2(Pose2((x0 + x1) / 2, (y0 + y1) / 2, 0.0), room.width, room.depth)]
    nx, ny = max(1, math.ceil(room.width / cell)), max(1, math.ceil(room.depth / cell))
    xs, ys = x0 + (np.arange(nx) + 0.5) * cell, y0 + (np.arange(ny) + 0.5) * cell
    X, Y = np.meshgrid(xs, ys)
    inside = poly.contains_points(np.stack([X.ravel(), Y.ravel()], axis=1)).reshape(X.shape)
    return grid_boxes(OccupancyGrid(inside, cell, (x0, y0)))


def _draw_room(vis: Any, domain: Domain) -> None:
    room = domain.room
    floor = 0.02
    for k, tile in enumerate(_floor_tiles(domain)):
        p = tile.pose
        _box(
            vis,
            ("room", "floor", f"tile{k}"),
            (tile.length, tile.width, floor),
            _FLOOR_HEX,
            pose_matrix(p.x, p.y, p.yaw, -floor / 2),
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
                pose_matrix(p.x, p.y, p.yaw, height / 2),
            )


def _draw_static(vis: Any, domain: Domain) -> None:
    """The obstacles (full height: boxes, upright cylinders) and the keep-clear regions (a
    translucent patch on the floor)."""
    import meshcat.geometry as g

    for o in domain.obstacles:
        p = o.pose
        if o.shape == "cylinder":
            node = _node(vis, "obstacles", o.id)
            node.set_object(
                g.Cylinder(o.height, o.radius), g.MeshLambertMaterial(color=_OBSTACLE_HEX)
            )
            m = pose_matrix(p.x, p.y, 0.0, o.height / 2)
            m[:3, :3] = m[:3, :3] @ np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # y to z
            node.set_transform(m)
        else:
            _box(
                vis,
                ("obstacles", o.id),
                (o.size[0], o.size[1], o.height),
                _OBSTACLE_HEX,
                pose_matrix(p.x, p.y, p.yaw, o.height / 2),
            )
    for k in domain.keep_clear:
        a = k.area
        _box(
            vis,
            ("keep_clear", k.id),
            (a.length, a.width, 0.01),
            _KEEP_CLEAR_HEX,
            pose_matrix(a.pose.x, a.pose.y, a.pose.yaw, 0.005),
            opacity=0.5,
            transparent=True,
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
                pose_matrix(p.x, p.y, p.yaw, part.z_center),
            )
        for slot in table.slots:
            spec = domain.chair_spec
            pose = slot.pose
            _box(
                vis,
                ("slots", slot.id, "area"),
                (spec.depth, spec.width, 0.004),
                _SLOT_HEX,
                pose_matrix(pose.x, pose.y, pose.yaw, 0.002),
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
                pose_matrix(front[0], front[1], pose.yaw, 0.003),
            )
