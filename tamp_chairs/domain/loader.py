"""The strict domain YAML loader.

Every problem in a file is reported as one :class:`~tamp_chairs.errors.DomainError` that names
the file, the key path and the line.  The format is documented in the README ("Domain files").
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np

from tamp_chairs.config import YNode, read_yaml
from tamp_chairs.domain.layouts import LAYOUTS, PlacedTable
from tamp_chairs.domain.model import (
    Chair,
    ChairSpec,
    Domain,
    RobotSpec,
    Room,
    Slot,
    Table,
    TableSpec,
)
from tamp_chairs.domain.placement import auto_assignment, place_chairs_randomly
from tamp_chairs.errors import DomainError
from tamp_chairs.geometry import Body, CollisionWorld, Pose2

__all__ = ["load_domain", "slot_pose"]

_TOP_KEYS = (
    "name",
    "seed",
    "room",
    "furniture",
    "tables",
    "layout",
    "chairs",
    "assignment",
    "robot",
)
_OVERLAP = 1e-3  # penetration [m] that counts as an overlap (touching tables are fine)
#: Largest room side [m] and most tables of a domain: a bound on the work any file can ask for.
MAX_ROOM_SIDE = 200.0
MAX_TABLES = 1000


def slot_pose(
    table: Pose2, spec: TableSpec, chair: ChairSpec, side: str, offset: float, insertion: float
) -> Pose2:
    """The stowed chair pose of a slot: on ``side`` (``front`` = table +x) at ``offset`` [m]
    along the table's y, facing the table, its front ``insertion`` [m] under the top."""
    s = 1.0 if side == "front" else -1.0
    x = s * (spec.depth / 2 + chair.depth / 2 - insertion)
    return table @ Pose2(x, offset, math.pi if s > 0 else 0.0)


def _pose(node: YNode) -> Pose2:
    x, y, yaw_deg = node.floats(3)
    return Pose2(x, y, math.radians(yaw_deg))


def _spec(cls: type[Any], node: YNode | None) -> Any:
    if node is None:
        return cls()
    import dataclasses

    names = [f.name for f in dataclasses.fields(cls)]
    kwargs = {}
    for key, value in node.items():
        if key not in names:
            raise value.fail(f"unknown key; expected one of: {', '.join(names)}")
        kwargs[key] = value.as_float(positive=key != "leg_inset", minimum=0.0)
    try:
        return cls(**kwargs)
    except ValueError as exc:
        raise node.fail(str(exc)) from None


def load_domain(path: str | Path, *, seed: int | None = None) -> Domain:
    """Read a domain file; ``seed`` overrides the file's ``seed`` for random chair placement.

    Raises:
        DomainError: anything wrong with the file, naming file, key and line.
    """
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise DomainError(f"seed must be an integer >= 0, got {seed!r}", file=path)
    top = read_yaml(path, DomainError)
    top.check_keys(_TOP_KEYS)
    file = str(path)
    name = top.get("name")
    dom_name = name.as_str() if name is not None else Path(path).stem
    seed_node = top.get("seed")
    file_seed = seed_node.as_int(minimum=0) if seed_node is not None else 0
    use_seed = file_seed if seed is None else seed

    room_node = top.req("room")
    room = Room(
        width=room_node.req("width").as_float(positive=True, maximum=MAX_ROOM_SIDE),
        depth=room_node.req("depth").as_float(positive=True, maximum=MAX_ROOM_SIDE),
        wall_thickness=_opt_float(room_node, "wall_thickness", 0.10),
        height=_opt_float(room_node, "height", 2.50),
    )
    room_node.check_keys()

    furn = top.get("furniture")
    chair_spec, table_spec, insertion = ChairSpec(), TableSpec(), 0.25
    if furn is not None:
        chair_spec = _spec(ChairSpec, furn.get("chair"))
        table_spec = _spec(TableSpec, furn.get("table"))
        ins = furn.get("slot_insertion")
        if ins is not None:
            insertion = ins.as_float(minimum=0.0, maximum=chair_spec.depth)
        furn.check_keys()

    placed: list[tuple[YNode, str, PlacedTable, list[tuple[str | None, str, float]]]] = []
    tables_node, layout_node = top.get("tables"), top.get("layout")
    if tables_node is None and layout_node is None:
        raise top.fail("needs `tables` (a list) or `layout` (a generator), or both")
    if tables_node is not None:
        if len(tables_node.seq()) > MAX_TABLES:
            raise tables_node.fail(f"more than {MAX_TABLES} tables")
        for i, tnode in enumerate(tables_node.seq()):
            tid = tnode.get("id")
            table_id = tid.as_str() if tid is not None else f"T{i}"
            pose = _pose(tnode.req("pose"))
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
    if layout_node is not None:
        placed.extend(_layout(layout_node, table_spec, chair_spec, len(placed)))

    # tables and slots
    tables: list[Table] = []
    seen_ids: set[str] = set()
    walls = {name for name, _, _ in room.walls()}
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
                    slot_pose(pt.pose, table_spec, chair_spec, side, offset, insertion),
                )
            )
            made = slot_objs[-1].id
            if made in slot_of_id:
                raise tnode.fail(f"duplicate slot id {made!r} (a slot of {slot_of_id[made]} too)")
            slot_of_id[made] = table_id
        tables.append(Table(table_id, pt.pose, tuple(slot_objs)))
    node_of_table = {t.id: n for (n, _, _, _), t in zip(placed, tables, strict=True)}
    _check_tables(room, table_spec, chair_spec, tables, node_of_table)

    # the robot
    robot = RobotSpec()
    rnode = top.get("robot")
    if rnode is not None:
        start = rnode.get("start")
        if start is not None:
            robot = RobotSpec(start=_pose(start))
        rnode.check_keys(("start",))

    # chairs
    world = _furniture_world(room, table_spec, tables)
    where = rnode.req("start") if rnode is not None and rnode.has("start") else top
    if not room.contains(robot.body().placed_outline(robot.start)):
        raise where.fail("the robot's start pose is not inside the room")
    hits = world.collisions(robot.body(), robot.start)
    if hits:
        raise where.fail(f"the robot's start pose collides with {', '.join(hits)}")
    all_slots = {s.id: s for t in tables for s in t.slots}
    cnode = top.req("chairs")
    reserved = {**dict.fromkeys(walls, "a wall"), **dict.fromkeys(seen_ids, "a table")}
    if cnode.is_mapping():
        chairs = _random_chairs(cnode, room, chair_spec, world, robot, use_seed, len(all_slots))
    else:
        chairs = _listed_chairs(cnode, room, chair_spec, world, robot, reserved)

    if len(chairs) > len(all_slots):
        raise cnode.fail(f"{len(chairs)} chairs but only {len(all_slots)} slots")
    anode = top.get("assignment")
    assignment = _assignment(anode, chairs, all_slots)

    return Domain(
        name=dom_name,
        room=room,
        chair_spec=chair_spec,
        table_spec=table_spec,
        tables=tuple(tables),
        chairs=tuple(chairs),
        assignment=assignment,
        robot=robot,
        slot_insertion=insertion,
        seed=use_seed,
        source=file,
    )


def _opt_float(node: YNode, key: str, default: float) -> float:
    v = node.get(key)
    return default if v is None else v.as_float(positive=True)


def _layout(
    node: YNode, spec: TableSpec, chair: ChairSpec, first_index: int
) -> list[tuple[YNode, str, PlacedTable, list[tuple[str | None, str, float]]]]:
    """The tables of a ``layout:`` generator, numbered from ``first_index``; at most
    :data:`MAX_TABLES` in all, and no more seats on a side than fit along a table."""
    limit = MAX_TABLES - first_index
    kind = node.req("type").as_str(tuple(LAYOUTS))
    origin_xy = node.req("origin").floats(2)
    seats = node.get("seats_per_side")
    n_seats = seats.as_int(minimum=1) if seats is not None else 1
    fit = max(1, math.floor(spec.width / chair.width + 1e-9))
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
        offsets = [(i + 0.5) * spec.width / n_seats - spec.width / 2 for i in range(n_seats)]
        slots: list[tuple[str | None, str, float]] = [
            (None, side, off) for side in pt.sides for off in offsets
        ]
        out.append((node, f"T{first_index + k}", pt, slots))
    return out


def _furniture_world(room: Room, spec: TableSpec, tables: list[Table]) -> CollisionWorld:
    world = CollisionWorld()
    for name, body, pose in room.walls():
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


def _listed_chairs(
    node: YNode,
    room: Room,
    spec: ChairSpec,
    world: CollisionWorld,
    robot: RobotSpec,
    reserved: dict[str, str],
) -> list[Chair]:
    """The chairs of a ``chairs:`` list; ``reserved``: the ids of walls and tables (id ->
    what it names), which a chair id must not repeat."""
    body = spec.body()
    chairs = []
    ids: set[str] = set()
    for i, cnode in enumerate(node.seq()):
        cid_node = cnode.get("id")
        cid = cid_node.as_str() if cid_node is not None else f"c{i}"
        if cid in ids:
            raise cnode.fail(f"duplicate chair id {cid!r}")
        if cid in reserved:
            raise cnode.fail(
                f"chair id {cid!r} is already the id of {reserved[cid]}; ids of chairs, tables "
                "and walls must differ"
            )
        ids.add(cid)
        pose = _pose(cnode.req("pose"))
        cnode.check_keys(("id", "pose"))
        if not room.contains(body.placed_outline(pose)):
            raise cnode.fail(f"chair {cid} is not inside the room")
        hits = world.collisions(body, pose)
        if hits:
            raise cnode.fail(f"chair {cid} overlaps {', '.join(hits)}")
        if _hits_robot(body, pose, robot):
            raise cnode.fail(f"chair {cid} overlaps the robot's start pose")
        world.add(cid, body, pose)
        chairs.append(Chair(cid, pose))
    if not chairs:
        raise node.fail("no chairs")
    return chairs


def _hits_robot(body: Body, pose: Pose2, robot: RobotSpec) -> bool:
    w = CollisionWorld()
    w.add("robot", robot.body(), robot.start)
    return w.in_collision(body, pose)


def _random_chairs(
    node: YNode,
    room: Room,
    spec: ChairSpec,
    world: CollisionWorld,
    robot: RobotSpec,
    seed: int,
    n_slots: int,
) -> list[Chair]:
    rnd = node.req("random")
    node.check_keys(("random",))
    count_node = rnd.req("count")
    count = count_node.as_int(minimum=1)
    if count > n_slots:
        raise count_node.fail(f"{count} chairs but only {n_slots} slots")
    clear_node = rnd.get("clearance")
    clearance = clear_node.as_float(minimum=0.0) if clear_node is not None else 0.3
    reg = rnd.get("region")
    if reg is not None:
        x0, y0, x1, y1 = reg.floats(4)
        if not (x1 > x0 and y1 > y0):
            raise reg.fail("region must be [x_min, y_min, x_max, y_max] with min < max")
        if x0 < 0 or y0 < 0 or x1 > room.width or y1 > room.depth:
            raise reg.fail("region must lie inside the room")
    else:
        x0, y0, x1, y1 = 0.0, 0.0, room.width, room.depth
    rnd.check_keys(("count", "clearance", "region"))
    rng = np.random.default_rng(seed)
    try:
        return place_chairs_randomly(
            world,
            spec,
            count,
            (x0, y0, x1, y1),
            clearance,
            rng,
            keep_out=[(robot.body(), robot.start)],
        )
    except ValueError as exc:
        raise rnd.fail(str(exc)) from None


def _assignment(node: YNode | None, chairs: list[Chair], slots: dict[str, Slot]) -> dict[str, str]:
    if node is None or (not node.is_mapping() and node.value() == "auto"):
        return auto_assignment(chairs, slots)
    if not node.is_mapping():
        raise node.fail("expected `auto` or a mapping chair id -> slot id")
    ids = {c.id for c in chairs}
    out: dict[str, str] = {}
    used: dict[str, str] = {}
    for cid, snode in node.items():
        sid = snode.as_str()
        if cid not in ids:
            raise snode.fail(f"unknown chair {cid!r}; chairs: {', '.join(sorted(ids))}")
        if sid not in slots:
            raise snode.fail(f"unknown slot {sid!r}; slots: {', '.join(sorted(slots))}")
        if sid in used:
            raise snode.fail(f"slot {sid!r} is already assigned to chair {used[sid]!r}")
        used[sid] = cid
        out[cid] = sid
    missing = sorted(ids - set(out))
    if missing:
        raise node.fail(f"chairs without a slot: {', '.join(missing)}")
    return out
