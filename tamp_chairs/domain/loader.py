"""The strict domain YAML loader.

Every problem in a file is reported as one :class:`~tamp_chairs.errors.DomainError` that names
the file, the key path and the line.  The format is documented in the README ("Domain files").
The tables and their slots are read by :mod:`~tamp_chairs.domain.load_tables`, the chairs and
their assignment by :mod:`~tamp_chairs.domain.load_chairs`.
"""

from __future__ import annotations

from pathlib import Path

from tamp_chairs.config import YNode, read_yaml
from tamp_chairs.domain.load_chairs import ChairSite, read_assignment, read_chairs
from tamp_chairs.domain.load_tables import furniture_world, read_tables, slot_pose
from tamp_chairs.domain.model import ChairSpec, Domain, RobotSpec, Room, TableSpec
from tamp_chairs.domain.values import read_pose, read_spec
from tamp_chairs.errors import DomainError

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
#: Largest room side [m]: a bound on the work any file can ask for.
MAX_ROOM_SIDE = 200.0


def load_domain(path: str | Path, *, seed: int | None = None) -> Domain:
    """Read a domain file; ``seed`` overrides the file's ``seed`` for random chair placement.

    Raises:
        DomainError: anything wrong with the file, naming file, key and line.
    """
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise DomainError(f"seed must be an integer >= 0, got {seed!r}", file=path)
    top = read_yaml(path, DomainError)
    top.check_keys(_TOP_KEYS)
    name = top.get("name")
    dom_name = name.as_str() if name is not None else Path(path).stem
    seed_node = top.get("seed")
    file_seed = seed_node.as_int(minimum=0) if seed_node is not None else 0
    use_seed = file_seed if seed is None else seed

    room = _room(top.req("room"))
    chair_spec, table_spec, insertion = _furniture(top.get("furniture"))
    tables = read_tables(top, room, table_spec, chair_spec, insertion)
    robot, rnode = _robot(top.get("robot"))

    # chairs
    world = furniture_world(room, table_spec, tables)
    where = rnode.req("start") if rnode is not None and rnode.has("start") else top
    if not room.contains(robot.body().placed_outline(robot.start)):
        raise where.fail("the robot's start pose is not inside the room")
    hits = world.collisions(robot.body(), robot.start)
    if hits:
        raise where.fail(f"the robot's start pose collides with {', '.join(hits)}")
    all_slots = {s.id: s for t in tables for s in t.slots}
    cnode = top.req("chairs")
    walls = [name for name, _, _ in room.walls()]
    reserved = {
        **dict.fromkeys(walls, "a wall"),
        **dict.fromkeys((t.id for t in tables), "a table"),
    }
    site = ChairSite(room, chair_spec, world, robot)
    chairs = read_chairs(cnode, site, use_seed, len(all_slots), reserved)
    if len(chairs) > len(all_slots):
        raise cnode.fail(f"{len(chairs)} chairs but only {len(all_slots)} slots")
    anode = top.get("assignment")
    assignment = read_assignment(anode, chairs, all_slots)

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
        source=str(path),
        assignment_auto=anode is None or not anode.is_mapping(),
    )


def _room(node: YNode) -> Room:
    """The ``room:`` mapping."""
    room = Room(
        width=node.req("width").as_float(positive=True, maximum=MAX_ROOM_SIDE),
        depth=node.req("depth").as_float(positive=True, maximum=MAX_ROOM_SIDE),
        wall_thickness=_opt_float(node, "wall_thickness", 0.10),
        height=_opt_float(node, "height", 2.50),
    )
    node.check_keys()
    return room


def _furniture(node: YNode | None) -> tuple[ChairSpec, TableSpec, float]:
    """The ``furniture:`` sizes: the chair's, the table's and the slot insertion [m]."""
    chair_spec, table_spec, insertion = ChairSpec(), TableSpec(), 0.25
    if node is not None:
        chair_spec = read_spec(ChairSpec, node.get("chair"))
        table_spec = read_spec(TableSpec, node.get("table"))
        ins = node.get("slot_insertion")
        if ins is not None:
            insertion = ins.as_float(minimum=0.0, maximum=chair_spec.depth)
        node.check_keys()
    return chair_spec, table_spec, insertion


def _robot(node: YNode | None) -> tuple[RobotSpec, YNode | None]:
    """The ``robot:`` mapping (its start pose), and its node."""
    robot = RobotSpec()
    if node is not None:
        start = node.get("start")
        if start is not None:
            robot = RobotSpec(start=read_pose(start))
        node.check_keys(("start",))
    return robot, node


def _opt_float(node: YNode, key: str, default: float) -> float:
    v = node.get(key)
    return default if v is None else v.as_float(positive=True)
