"""The room: furniture, tables with their slots, chairs, the chair-to-slot assignment."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from tamp_chairs.geometry import Body, Box2, Part, Pose2
from tamp_chairs.robot.chair import ChairGeometry

__all__ = [
    "Chair",
    "ChairSpec",
    "Domain",
    "RobotSpec",
    "Room",
    "Slot",
    "Table",
    "TableSpec",
]


def _positive(owner: str, obj: object, *names: str) -> None:
    """Check that the attributes ``names`` of ``obj`` are positive and finite (``owner`` names
    it in the message)."""
    for name in names:
        v = getattr(obj, name)
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{owner}.{name} must be positive, got {v}")


#: The chair's dimensions, as the domain names them: the robot layer's
#: :class:`~tamp_chairs.robot.chair.ChairGeometry` (one type for the grasps, the collision
#: bodies, the physics check and the viewers).
ChairSpec = ChairGeometry


@dataclass(frozen=True)
class TableSpec:
    """A table: a top slab on four corner legs, in its own frame (origin at the centre of its
    footprint, x along its ``depth``, y along its ``width``).

    Attributes:
        depth: along x [m]. width: along y [m]. height: top surface [m].
        top_thickness: [m]. leg_size: square legs, side [m]. leg_inset: from the edges [m].
    """

    depth: float = 0.70
    width: float = 1.20
    height: float = 0.70
    top_thickness: float = 0.03
    leg_size: float = 0.05
    leg_inset: float = 0.02

    def __post_init__(self) -> None:
        _positive("table", self, "depth", "width", "height", "top_thickness", "leg_size")
        if self.leg_inset < 0 or 2 * (self.leg_inset + self.leg_size) > min(self.depth, self.width):
            raise ValueError("table legs do not fit under the top")
        if not self.top_thickness < self.height:
            raise ValueError("table.top_thickness must be less than table.height")

    def body(self, name: str = "table") -> Body:
        """The table as boxes: top slab and four legs (table frame)."""
        outline = Box2(Pose2(), self.depth, self.width)
        under = self.height - self.top_thickness
        parts = [Part(outline, under, self.height)]
        lx = self.depth / 2 - self.leg_inset - self.leg_size / 2
        ly = self.width / 2 - self.leg_inset - self.leg_size / 2
        for sx in (-1, 1):
            for sy in (-1, 1):
                leg = Box2(Pose2(sx * lx, sy * ly, 0.0), self.leg_size, self.leg_size)
                parts.append(Part(leg, 0.0, under))
        return Body(name, tuple(parts), outline)


@dataclass(frozen=True)
class RobotSpec:
    """Where the robot starts: ``start`` is the base pose at time 0.  Its body comes from the
    robot model (``configs/robots/aero.yaml``)."""

    start: Pose2 = field(default_factory=Pose2)

    def body(self) -> Body:
        """The robot's planning body (the Aero model's base outline, full height)."""
        from tamp_chairs.robot import default_robot

        return default_robot().envelope_body()


@dataclass(frozen=True)
class Room:
    """A rectangular room ``[0, width] x [0, depth]`` [m] with walls of ``wall_thickness``
    outside it, ``height`` tall."""

    width: float
    depth: float
    wall_thickness: float = 0.10
    height: float = 2.50

    def __post_init__(self) -> None:
        _positive("room", self, "width", "depth", "wall_thickness", "height")

    def walls(self) -> list[tuple[str, Body, Pose2]]:
        """The four walls as ``(name, body, pose)``, just outside the floor area."""
        t, w, d = self.wall_thickness, self.width, self.depth
        spec = [
            ("wall_south", w + 2 * t, t, w / 2, -t / 2),
            ("wall_north", w + 2 * t, t, w / 2, d + t / 2),
            ("wall_west", t, d, -t / 2, d / 2),
            ("wall_east", t, d, w + t / 2, d / 2),
        ]
        return [
            (name, Body.box(name, lx, ly, self.height), Pose2(x, y, 0.0))
            for name, lx, ly, x, y in spec
        ]

    def contains(self, box: Box2, margin: float = 0.0) -> bool:
        """Whether ``box`` lies on the floor, at least ``margin`` [m] from every wall."""
        c = box.corners()
        return bool(
            (c[:, 0] >= margin - 1e-9).all()
            and (c[:, 0] <= self.width - margin + 1e-9).all()
            and (c[:, 1] >= margin - 1e-9).all()
            and (c[:, 1] <= self.depth - margin + 1e-9).all()
        )


@dataclass(frozen=True)
class Slot:
    """Where a chair belongs: ``pose`` is the chair pose when stowed (facing the table, seat
    under the top); ``table`` the table id; ``side`` the table side (``front`` is the table's
    +x side, ``back`` its -x side)."""

    id: str
    table: str
    side: str
    pose: Pose2


@dataclass(frozen=True)
class Table:
    """A table ``id`` at ``pose`` (centre of its footprint) with its ``slots``."""

    id: str
    pose: Pose2
    slots: tuple[Slot, ...]


@dataclass(frozen=True)
class Chair:
    """A chair ``id`` and its start ``pose``."""

    id: str
    pose: Pose2


@dataclass(frozen=True)
class Domain:
    """A whole problem: the room, the furniture, chairs and where each chair goes.

    ``assignment`` maps chair id -> slot id; every chair is assigned, no slot twice;
    ``assignment_auto``: the file left it to the planner (``assignment: auto``), so a
    sequencer may choose another one (the ``routing`` sequencer does, with the order).
    ``source`` is the file the domain was read from (for messages), ``seed`` the seed used for
    random chair placement.
    """

    name: str
    room: Room
    chair_spec: ChairSpec
    table_spec: TableSpec
    tables: tuple[Table, ...]
    chairs: tuple[Chair, ...]
    assignment: Mapping[str, str]
    robot: RobotSpec = field(default_factory=RobotSpec)
    slot_insertion: float = 0.25
    seed: int = 0
    source: str = "<code>"
    assignment_auto: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "assignment", MappingProxyType(dict(self.assignment)))

    @property
    def slots(self) -> dict[str, Slot]:
        """Every slot by id."""
        return {s.id: s for t in self.tables for s in t.slots}

    def chair(self, chair_id: str) -> Chair:
        """The chair with id ``chair_id``."""
        for c in self.chairs:
            if c.id == chair_id:
                return c
        raise KeyError(chair_id)

    def slot_of(self, chair_id: str) -> Slot:
        """The slot assigned to chair ``chair_id``."""
        return self.slots[self.assignment[chair_id]]
