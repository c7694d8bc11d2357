"""What never moves in a domain file: the ``room:`` (a rectangle, an ``outline`` polygon or an
occupancy ``map``), the ``obstacles:`` (boxes and cylinders) and the ``keep_clear:`` regions,
each checked against the room, the tables, their slots and each other."""

from __future__ import annotations

from pathlib import Path

from tamp_chairs.config import YNode
from tamp_chairs.domain.model import ChairSpec, KeepClear, Obstacle, Room, Table, TableSpec
from tamp_chairs.domain.occupancy import read_map_room
from tamp_chairs.domain.values import read_pose
from tamp_chairs.geometry import Body, Box2, CollisionWorld, Pose2

__all__ = ["MAX_OBSTACLES", "MAX_ROOM_SIDE", "read_keep_clear", "read_obstacles", "read_room"]

#: Largest room side [m]: a bound on the work any file can ask for.
MAX_ROOM_SIDE = 200.0
#: Most obstacles (and most keep-clear regions) of a domain, and most points of an outline.
MAX_OBSTACLES = 1000
_OVERLAP = 1e-3  # penetration [m] that counts as an overlap (touching is fine)
_MAX_HEIGHT = 100.0  # [m]


def read_room(node: YNode) -> Room:
    """The ``room:`` mapping: ``width`` and ``depth`` (the rectangle), or ``outline`` (a list of
    ``[x, y]`` points [m]), or ``map`` (a ROS ``map.yaml``, relative to the domain file), each
    with optional ``wall_thickness`` and ``height`` [m]."""
    kinds = [k for k in ("outline", "map") if node.has(k)]
    if len(kinds) > 1:
        raise node.req("map").fail("give the room as an `outline` or a `map`, not both")
    thick = _opt(node, "wall_thickness", 0.10)
    height = _opt(node, "height", 2.50)
    if kinds == ["outline"]:
        room = _outline_room(node.req("outline"), thick, height)
    elif kinds == ["map"]:
        mnode = node.req("map")
        path = Path(node.file).parent / mnode.as_str()
        room = read_map_room(path, mnode, thick, height, MAX_ROOM_SIDE)
    else:
        room = Room(
            width=node.req("width").as_float(positive=True, maximum=MAX_ROOM_SIDE),
            depth=node.req("depth").as_float(positive=True, maximum=MAX_ROOM_SIDE),
            wall_thickness=thick,
            height=height,
        )
    node.check_keys()
    return room


def _outline_room(node: YNode, thick: float, height: float) -> Room:
    items = node.seq()
    if not 3 <= len(items) <= MAX_OBSTACLES:
        raise node.fail(f"an outline needs 3 to {MAX_OBSTACLES} points [x, y], got {len(items)}")
    pts = [tuple(p.floats(2)) for p in items]
    for p, item in zip(pts, items, strict=True):
        if max(abs(p[0]), abs(p[1])) > MAX_ROOM_SIDE:
            raise item.fail(f"outline points must lie within {MAX_ROOM_SIDE:g} m of the origin")
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    try:
        return Room(
            width=max(xs) - min(xs),
            depth=max(ys) - min(ys),
            wall_thickness=thick,
            height=height,
            outline=tuple((p[0], p[1]) for p in pts),
            origin=(min(xs), min(ys)),
        )
    except ValueError as exc:
        raise node.fail(str(exc)) from None


def _opt(node: YNode, key: str, default: float) -> float:
    v = node.get(key)
    return default if v is None else v.as_float(positive=True, maximum=_MAX_HEIGHT)


def _ids(node: YNode, i: int, prefix: str, taken: dict[str, str]) -> str:
    """The ``id`` of list item ``node`` (default ``prefix<i>``), not one of ``taken``."""
    id_node = node.get("id")
    oid = id_node.as_str() if id_node is not None else f"{prefix}{i}"
    if oid in taken:
        raise node.fail(f"id {oid!r} is already the id of {taken[oid]}; ids must differ")
    return oid


def _size(node: YNode) -> tuple[float, float]:
    size = node.req("size")
    lx, ly = size.floats(2)
    if not (0 < lx <= MAX_ROOM_SIDE and 0 < ly <= MAX_ROOM_SIDE):
        raise size.fail(f"sizes must be positive and at most {MAX_ROOM_SIDE:g} m")
    return lx, ly


def _shrunk(size: float) -> float:
    """``size`` [m] less the overlap that is let pass on both sides (at least half of it)."""
    return max(size - 2 * _OVERLAP, size / 2)


def _slot_world(tables: list[Table], chair: ChairSpec) -> CollisionWorld:
    world = CollisionWorld()
    body = chair.body()
    for t in tables:
        for s in t.slots:
            world.add(f"slot {s.id}", body, s.pose)
    return world


def _table_world(tables: list[Table], spec: TableSpec) -> CollisionWorld:
    world = CollisionWorld()
    for t in tables:
        world.add(f"table {t.id}", spec.body(t.id), t.pose)
    return world


def read_obstacles(
    node: YNode | None,
    room: Room,
    tables: list[Table],
    spec: TableSpec,
    chair: ChairSpec,
    taken: dict[str, str],
) -> list[Obstacle]:
    """The ``obstacles:`` list: ``{id, shape: box, size: [l, w], pose, height}`` or ``{id,
    shape: cylinder, radius, pose, height}`` [m, deg]; each inside the room, clear of every
    table, slot and earlier obstacle.  ``taken``: the ids in use (id -> what it names)."""
    if node is None:
        return []
    items = node.seq()
    if len(items) > MAX_OBSTACLES:
        raise node.fail(f"more than {MAX_OBSTACLES} obstacles")
    tables_w, slots_w, own = (
        _table_world(tables, spec),
        _slot_world(tables, chair),
        CollisionWorld(),
    )
    out: list[Obstacle] = []
    for i, item in enumerate(items):
        oid = _ids(item, i, "obstacle", taken)
        shape = item.req("shape").as_str(("box", "cylinder"))
        pose = read_pose(item.req("pose"))
        height = item.req("height").as_float(positive=True, maximum=_MAX_HEIGHT)
        if shape == "box":
            obs = Obstacle(oid, pose, height, shape, size=_size(item))
            solid = Body.box(oid, _shrunk(obs.size[0]), _shrunk(obs.size[1]), height)
            item.check_keys(("id", "shape", "size", "pose", "height"))
        else:
            r = item.req("radius").as_float(positive=True, maximum=MAX_ROOM_SIDE / 2)
            obs = Obstacle(oid, pose, height, shape, radius=r)
            solid = Obstacle(oid, pose, height, shape, radius=max(r - _OVERLAP, r / 2)).body()
            item.check_keys(("id", "shape", "radius", "pose", "height"))
        body = obs.body()
        if not room.contains(body.placed_outline(pose)):
            raise item.fail(f"obstacle {oid} is not inside the room")
        for world in (tables_w, own, slots_w):
            hits = world.collisions(solid, pose)
            if hits:
                what = hits[0] if world is not own else f"obstacle {hits[0]}"
                raise item.fail(f"obstacle {oid} overlaps {what}")
        own.add(oid, body, pose)
        taken[oid] = "an obstacle"
        out.append(obs)
    return out


def read_keep_clear(
    node: YNode | None,
    room: Room,
    tables: list[Table],
    spec: TableSpec,
    chair: ChairSpec,
    obstacles: list[Obstacle],
    taken: dict[str, str],
) -> list[KeepClear]:
    """The ``keep_clear:`` list: ``{id, pose: [x, y, yaw], size: [l, w]}`` rectangles [m, deg]
    on the floor that hold no table, slot or obstacle."""
    if node is None:
        return []
    items = node.seq()
    if len(items) > MAX_OBSTACLES:
        raise node.fail(f"more than {MAX_OBSTACLES} keep-clear regions")
    tables_w, slots_w = _table_world(tables, spec), _slot_world(tables, chair)
    obstacles_w = CollisionWorld()
    for o in obstacles:
        obstacles_w.add(f"obstacle {o.id}", o.body(), o.pose)
    out: list[KeepClear] = []
    for i, item in enumerate(items):
        kid = _ids(item, i, "keep_clear", taken)
        pose = read_pose(item.req("pose"))
        lx, ly = _size(item)
        item.check_keys(("id", "pose", "size"))
        area = Box2(pose, lx, ly)
        if not room.contains(area):
            raise item.fail(f"keep-clear region {kid} is not inside the room")
        solid = Body.box(kid, _shrunk(lx), _shrunk(ly), room.height)
        for world in (tables_w, obstacles_w, slots_w):
            hits = world.collisions(solid, pose)
            if hits:
                raise item.fail(f"keep-clear region {kid} holds {hits[0]}")
        taken[kid] = "a keep-clear region"
        out.append(KeepClear(kid, area))
    return out


def placed_solids(
    room: Room, obstacles: list[Obstacle], keep_clear: list[KeepClear]
) -> list[tuple[str, Body, Pose2]]:
    """The obstacles and keep-clear regions as planning bodies at their poses."""
    return [(o.id, o.body(), o.pose) for o in obstacles] + [
        (k.id, k.body(room.height), k.area.pose) for k in keep_clear
    ]
