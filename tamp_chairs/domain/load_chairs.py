"""The chairs of a domain file: its ``chairs:`` list or random placement, checked against the
room, the furniture and the robot's start, and the ``assignment:`` of chairs to slots."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tamp_chairs.config import YNode
from tamp_chairs.domain.model import Chair, ChairSpec, RobotSpec, Room, Slot
from tamp_chairs.domain.placement import auto_assignment, place_chairs_randomly
from tamp_chairs.domain.values import read_pose
from tamp_chairs.geometry import Body, CollisionWorld, Pose2

__all__ = ["ChairSite", "read_assignment", "read_chairs"]


@dataclass(frozen=True)
class ChairSite:
    """Where a domain's chairs go: the ``room``, the chair's sizes (``spec``), the furniture as
    a collision ``world`` (the listed chairs are added to it as they are read) and the
    ``robot`` at its start pose; ``keep_clear``: the ids of the keep-clear regions in
    ``world`` (for messages)."""

    room: Room
    spec: ChairSpec
    world: CollisionWorld
    robot: RobotSpec
    keep_clear: frozenset[str] = frozenset()


def read_chairs(
    node: YNode, site: ChairSite, seed: int, n_slots: int, reserved: dict[str, str]
) -> list[Chair]:
    """The chairs of ``chairs:``: a list (each inside the room, clear of the furniture, of the
    chairs before it and of the robot's start), or ``{random: ...}`` placed with ``seed``, at
    most ``n_slots``; ``reserved``: the ids of walls and tables (id -> what it names), which a
    chair id must not repeat."""
    if node.is_mapping():
        return _random_chairs(node, site, seed, n_slots)
    return _listed_chairs(node, site, reserved)


def _listed_chairs(node: YNode, site: ChairSite, reserved: dict[str, str]) -> list[Chair]:
    """The chairs of a ``chairs:`` list."""
    room, spec, world, robot = site.room, site.spec, site.world, site.robot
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
        pose = read_pose(cnode.req("pose"))
        cnode.check_keys(("id", "pose"))
        if not room.contains(body.placed_outline(pose)):
            raise cnode.fail(f"chair {cid} is not inside the room")
        hits = world.collisions(body, pose)
        regions = [h for h in hits if h in site.keep_clear]
        if regions:
            raise cnode.fail(f"chair {cid} stands in keep-clear region {regions[0]}")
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


def _random_chairs(node: YNode, site: ChairSite, seed: int, n_slots: int) -> list[Chair]:
    """The chairs of ``chairs: {random: ...}``."""
    room, spec, world, robot = site.room, site.spec, site.world, site.robot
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
        bx0, by0, bx1, by1 = room.bounds
        if x0 < bx0 or y0 < by0 or x1 > bx1 or y1 > by1:
            raise reg.fail("region must lie inside the room")
    else:
        x0, y0, x1, y1 = room.bounds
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
            inside=None if room.outline is None else lambda box: room.contains(box, clearance),
        )
    except ValueError as exc:
        raise rnd.fail(str(exc)) from None


def read_assignment(
    node: YNode | None, chairs: list[Chair], slots: dict[str, Slot]
) -> dict[str, str]:
    """The ``assignment:`` of chairs to slots: ``auto`` (or none) or a mapping chair id ->
    slot id that gives every chair its own slot."""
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
