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
from tamp_chairs.domain.load_static import (
    MAX_ROOM_SIDE,
    placed_solids,
    read_keep_clear,
    read_obstacles,
    read_room,
)
from tamp_chairs.domain.load_tables import furniture_world, read_tables, slot_pose
from tamp_chairs.domain.model import ChairSpec, Domain, RobotSpec, TableSpec
from tamp_chairs.domain.values import read_pose, read_spec
from tamp_chairs.errors import DomainError

__all__ = ["MAX_ROOM_SIDE", "load_domain", "slot_pose"]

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
    "obstacles",
    "keep_clear",
)


def load_domain(
    path: str | Path, *, seed: int | None = None, robot: str | Path | None = None
) -> Domain:
    """Read a domain file; ``seed`` overrides the file's ``seed`` for random chair placement,
    ``robot`` is the robot config file (``None``: the shipped Aero), whose footprint the start
    pose and the chairs are checked against.

    Raises:
        DomainError: anything wrong with the file, naming file, key and line.
        ConfigError: a bad robot config (naming its file, key and line).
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

    room = read_room(top.req("room"))
    chair_spec, table_spec, insertion = _furniture(top.get("furniture"))
    tables = read_tables(top, room, table_spec, chair_spec, insertion)
    robot_spec, rnode = _robot(top.get("robot"), None if robot is None else str(robot))
    taken = {
        **{name: "a wall" for name, _, _ in room.walls()},
        **{t.id: "a table" for t in tables},
    }
    obstacles = read_obstacles(top.get("obstacles"), room, tables, table_spec, chair_spec, taken)
    keep_clear = read_keep_clear(
        top.get("keep_clear"), room, tables, table_spec, chair_spec, obstacles, taken
    )

    # chairs
    world = furniture_world(room, table_spec, tables, placed_solids(room, obstacles, keep_clear))
    where = rnode.req("start") if rnode is not None and rnode.has("start") else top
    if not room.contains(robot_spec.body().placed_outline(robot_spec.start)):
        raise where.fail("the robot's start pose is not inside the room")
    hits = world.collisions(robot_spec.body(), robot_spec.start)
    if hits:
        raise where.fail(f"the robot's start pose collides with {', '.join(hits)}")
    all_slots = {s.id: s for t in tables for s in t.slots}
    cnode = top.req("chairs")
    site = ChairSite(room, chair_spec, world, robot_spec, frozenset(k.id for k in keep_clear))
    chairs = read_chairs(cnode, site, use_seed, len(all_slots), taken)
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
        robot=robot_spec,
        slot_insertion=insertion,
        seed=use_seed,
        source=str(path),
        obstacles=tuple(obstacles),
        keep_clear=tuple(keep_clear),
        assignment_auto=anode is None or not anode.is_mapping(),
    )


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


def _robot(node: YNode | None, config: str | None) -> tuple[RobotSpec, YNode | None]:
    """The ``robot:`` mapping (its start pose) with the robot config ``config``, and its
    node."""
    robot = RobotSpec(config=config)
    if node is not None:
        start = node.get("start")
        if start is not None:
            robot = RobotSpec(start=read_pose(start), config=config)
        node.check_keys(("start",))
    robot.model()  # a bad robot config fails here, before any other check
    return robot, node
