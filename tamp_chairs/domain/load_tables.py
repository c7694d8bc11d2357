"""The tables of a domain file: its ``tables:`` list and ``layout:`` generator, their slots,
and the checks that they fit the room, do not overlap, and leave every slot free."""

from __future__ import annotations

import itertools
import math
from typing import Any

from tamp_chairs.config import YNode
from tamp_chairs.domain.layouts import LAYOUTS, PlacedTable
from tamp_chairs.domain.model import ChairSpec, Room, Slot, Table, TableSpec
from tamp_chairs.domain.values import read_pose
from tamp_chairs.geometry import Body, CollisionWorld, Pose2

__all__ = ["MAX_TABLES", "furniture_world", "read_tables", "slot_pose"]

#: Most tables of a domain: a bound on the work any file can ask for.
MAX_TABLES = 1000
_OVERLAP = 1e-3  # penetration [m] that counts as an overlap (touching tables are fine)
_LEG_GAP = 0.01  # least gap [m] between a generated seat's chair and the table's legs

#: A table as the file gives it: its node, id, pose and sides, and its slots (id or ``None``,
#: side, offset [m]).
_Placed = tuple[YNode, str, PlacedTable, list[tuple[str | None, str, float]]]


def slot_pose(
    table: Pose2, spec: TableSpec, chair: ChairSpec, side: str, offset: float, insertion: float
) -> Pose2:
    """The stowed chair pose of a slot: on ``side`` (``front`` = table +x) at ``offset`` [m]
    along the table's y, facing the table, its front ``insertion`` [m] under the top."""
    s = 1.0 if side == "front" else -1.0
    x = s * (spec.depth / 2 + chair.depth / 2 - insertion)
    return table @ Pose2(x, offset, math.pi if s > 0 else 0.0)


def read_tables(
    top: YNode, room: Room, spec: TableSpec, chair: ChairSpec, insertion: float
) -> list[Table]:
    """The tables of the file's ``tables:`` list, then those of its ``layout:`` generator, with
    their slots (chairs ``insertion`` [m] under the top), checked against the room and each
    other."""
    placed: list[_Placed] = []
    tables_node, layout_node = top.get("tables"), top.get("layout")
    if tables_node is None and layout_node is None:
        raise top.fail("needs `tables` (a list) or `layout` (a generator), or both")
    if tables_node is not None:
        placed.extend(_listed(tables_node))
    if layout_node is not None:
        placed.extend(_layout(layout_node, spec, chair, len(placed)))
    walls = {name for name, _, _ in room.walls()}
    tables = _with_slots(placed, walls, spec, chair, insertion)
    node_of_table = {t.id: n for (n, _, _, _), t in zip(placed, tables, strict=True)}
    _check_tables(room, spec, chair, tables, node_of_table)
    return tables


def _listed(node: YNode) -> list[_Placed]:
    """The tables of a ``tables:`` list."""
    if len(node.seq()) > MAX_TABLES:
        raise node.fail(f"more than {MAX_TABLES} tables")
    placed: list[_Placed] = []
    for i, tnode in enumerate(node.seq()):
        tid = tnode.get("id")
        table_id = tid.as_str() if tid is not None else f"T{i}"
        pose = read_pose(tnode.req("pose"))
        slots = []
        snode = tnode.get("slots")
        for s in snode.seq() if snode is not None else []:
            sid = s.get("id")
            side = s.req("side").as_str(("front", "back"))
            off = s.get("offset")
            slots.append(
                (
                    sid.as_str() if sid is not None else None,
                    side,
                    off.as_float() if off is not None else 0.0,
                )
            )
            s.check_keys(("id", "side", "offset"))
        tnode.check_keys(("id", "pose", "slots"))
        sides = tuple(side for _, side, _ in slots)
        placed.append((tnode, table_id, PlacedTable(pose, sides), slots))
    return placed


def _with_slots(
    placed: list[_Placed], walls: set[str], spec: TableSpec, chair: ChairSpec, insertion: float
) -> list[Table]:
    """The tables with their slots; ids checked (no table id twice or a wall's, no slot id
    twice)."""
    tables: list[Table] = []
    seen_ids: set[str] = set()
    slot_of_id: dict[str, str] = {}
    for tnode, table_id, pt, slots in placed:
        if table_id in seen_ids:
            raise tnode.fail(f"duplicate table id {table_id!r}")
        if table_id in walls:
            raise tnode.fail(f"table id {table_id!r} is the name of a wall; choose another id")
        seen_ids.add(table_id)
        slot_objs = []
        for k, (slot_id, side, offset) in enumerate(slots):
            n_side = sum(1 for _, s2, _ in slots if s2 == side)
            default = f"{table_id}.{side}" if n_side == 1 else f"{table_id}.{side}{k}"
            slot_objs.append(
                Slot(
                    slot_id or default,
                    table_id,
                    side,
                    slot_pose(pt.pose, spec, chair, side, offset, insertion),
                )
            )
            made = slot_objs[-1].id
            if made in slot_of_id:
                raise tnode.fail(f"duplicate slot id {made!r} (a slot of {slot_of_id[made]} too)")
            slot_of_id[made] = table_id
        tables.append(Table(table_id, pt.pose, tuple(slot_objs)))
    return tables


def _layout(node: YNode, spec: TableSpec, chair: ChairSpec, first_index: int) -> list[_Placed]:
    """The tables of a ``layout:`` generator, numbered from ``first_index``; at most
    :data:`MAX_TABLES` in all, and no more seats on a side than fit between a table's legs
    (spread evenly along the table, each chair between the legs)."""
    limit = MAX_TABLES - first_index
    kind = node.req("type").as_str(tuple(LAYOUTS))
    origin_xy = node.req("origin").floats(2)
    seats = node.get("seats_per_side")
    n_seats = seats.as_int(minimum=1) if seats is not None else 1
    between_legs = spec.width - 2 * (spec.leg_inset + spec.leg_size)  # [m]
    fit = max(1, math.floor((between_legs - 2 * _LEG_GAP) / chair.width + 1e-9))
    if n_seats > fit and seats is not None:
        raise seats.fail(
            f"at most {fit} chairs of {chair.width:g} m fit side by side at a {spec.width:g} m "
            f"table, got {n_seats}"
        )
    kwargs: dict[str, Any] = {}
    ints = {"rows", "columns", "base", "arms", "islands"}
    floats = {"aisle", "row_spacing", "island_spacing"}
    params = {
        "school": ("rows", "columns", "aisle", "row_spacing"),
        "face_to_face": ("columns", "aisle", "islands", "island_spacing"),
        "u_shape": ("base", "arms", "seats"),
    }[kind]
    required = {
        "school": ("rows", "columns", "aisle", "row_spacing"),
        "face_to_face": ("columns", "aisle"),
        "u_shape": ("base", "arms"),
    }[kind]
    for key in params:
        v = node.get(key)
        if v is None:
            if key in required:
                raise node.fail(f"layout {kind!r} needs key {key!r}")
            continue
        if key in ints:
            kwargs[key] = v.as_int(minimum=1)
        elif key in floats:
            kwargs[key] = v.as_float(minimum=0.0)
        else:
            kwargs[key] = v.as_str(("outside", "inside"))
    node.check_keys(("type", "origin", "seats_per_side", *params))
    generator: Any = LAYOUTS[kind]
    generated = list(
        itertools.islice(generator(spec, origin=(origin_xy[0], origin_xy[1]), **kwargs), limit + 1)
    )
    if len(generated) > limit:
        raise node.fail(f"the layout makes more than {MAX_TABLES} tables")
    out = []
    for k, pt in enumerate(generated):
        # evenly along the table, each chair kept between the legs (a little off them)
        reach = max(0.0, (between_legs - chair.width) / 2 - _LEG_GAP)
        offsets = [
            min(max((i + 0.5) * spec.width / n_seats - spec.width / 2, -reach), reach)
            for i in range(n_seats)
        ]
        slots: list[tuple[str | None, str, float]] = [
            (None, side, off) for side in pt.sides for off in offsets
        ]
        out.append((node, f"T{first_index + k}", pt, slots))
    return out


def furniture_world(
    room: Room,
    spec: TableSpec,
    tables: list[Table],
    extra: list[tuple[str, Body, Pose2]] | None = None,
) -> CollisionWorld:
    """The walls and tables of a room, and the bodies ``extra`` (name, body, pose), as a
    collision world."""
    world = CollisionWorld()
    for name, body, pose in room.walls() + list(extra or []):
        world.add(name, body, pose)
    for t in tables:
        world.add(t.id, spec.body(t.id), t.pose)
    return world


def _check_tables(
    room: Room,
    spec: TableSpec,
    chair: ChairSpec,
    tables: list[Table],
    nodes: dict[str, YNode],
) -> None:
    world = CollisionWorld()
    body = spec.body()
    for t in tables:
        node = nodes[t.id]
        if not room.contains(body.placed_outline(t.pose)):
            raise node.fail(f"table {t.id} is not inside the room")
        solid = Body.box(t.id, spec.depth - 2 * _OVERLAP, spec.width - 2 * _OVERLAP, spec.height)
        hits = world.collisions(solid, t.pose)
        if hits:
            raise node.fail(f"table {t.id} overlaps table {hits[0]}")
        world.add(t.id, body, t.pose)
    for name, wbody, wpose in room.walls():
        world.add(name, wbody, wpose)
    chair_body = chair.body()
    slot_world = CollisionWorld()
    for t in tables:
        for s in t.slots:
            node = nodes[t.id]
            if not room.contains(chair_body.placed_outline(s.pose)):
                raise node.fail(f"slot {s.id} is outside the room")
            hits = world.collisions(chair_body, s.pose)
            if hits:
                raise node.fail(
                    f"a chair in slot {s.id} would collide with {', '.join(hits)}; "
                    "change the slot offset, the insertion or the furniture sizes"
                )
            other = slot_world.collisions(chair_body, s.pose)
            if other:
                raise node.fail(f"slot {s.id} overlaps slot {other[0]}")
            slot_world.add(s.id, chair_body, s.pose)
