"""The room: furniture, tables with their slots, chairs, the chair-to-slot assignment."""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

from tamp_chairs.geometry import Body, Box2, Part, Pose2
from tamp_chairs.geometry.solids import Polygon, boxes_overlap, cylinder_body
from tamp_chairs.ranges import check_ranges, nonnegative, one_of, positive
from tamp_chairs.robot.chair import ChairGeometry

if TYPE_CHECKING:
    from tamp_chairs.robot import AeroRobot

__all__ = [
    "Chair",
    "ChairSpec",
    "Domain",
    "KeepClear",
    "Obstacle",
    "RobotSpec",
    "Room",
    "Slot",
    "Table",
    "TableSpec",
]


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

    depth: float = positive(0.70)
    width: float = positive(1.20)
    height: float = positive(0.70)
    top_thickness: float = positive(0.03)
    leg_size: float = positive(0.05)
    leg_inset: float = nonnegative(0.02)

    def __post_init__(self) -> None:
        check_ranges(self, "table.")
        if 2 * (self.leg_inset + self.leg_size) > min(self.depth, self.width):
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
    """The robot and where it starts: ``start`` is the base pose at time 0, ``config`` the
    robot config file (``None``: the shipped Aero, ``configs/robots/aero.yaml``)."""

    start: Pose2 = field(default_factory=Pose2)
    config: str | None = None

    def model(self) -> AeroRobot:
        """The robot model of ``config``, loaded once per process."""
        from tamp_chairs.robot import robot_from

        return robot_from(self.config)

    def body(self) -> Body:
        """The robot's planning body (its model's base outline, full height)."""
        return self.model().envelope_body()


@dataclass(frozen=True)
class Room:
    """The floor: by default the rectangle ``origin + [0, width] x [0, depth]`` [m] with four
    walls of ``wall_thickness`` outside it, ``height`` tall.

    ``outline`` (a simple polygon, counter-clockwise points [m]) gives a room of any shape:
    its walls run outside each edge (``wall_0``, ``wall_1``, ...), and ``origin``, ``width``
    and ``depth`` are then its bounding rectangle.  ``occupied`` are the static boxes of an
    occupancy map (``map_0``, ``map_1``, ..., as tall as the room), inside the rectangle's
    walls; ``source`` is the map file they came from (empty: none).
    """

    width: float = positive()
    depth: float = positive()
    wall_thickness: float = positive(0.10)
    height: float = positive(2.50)
    outline: tuple[tuple[float, float], ...] | None = None
    origin: tuple[float, float] = (0.0, 0.0)
    occupied: tuple[Box2, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        check_ranges(self, "room.")
        if self.outline is not None:
            poly = Polygon(self.outline)  # raises on a bad outline
            object.__setattr__(self, "outline", tuple(map(tuple, poly.points.tolist())))

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` of the floor [m]."""
        x0, y0 = self.origin
        return x0, y0, x0 + self.width, y0 + self.depth

    def polygon(self) -> Polygon | None:
        """The outline as a :class:`~tamp_chairs.geometry.solids.Polygon` (``None``: the
        rectangle)."""
        return None if self.outline is None else _polygon(self.outline)

    def walls(self) -> list[tuple[str, Body, Pose2]]:
        """The room's static shell as ``(name, body, pose)``: the walls just outside the floor
        area (along the outline when there is one) and the occupied boxes of its map."""
        t, h = self.wall_thickness, self.height
        poly = self.polygon()
        out: list[tuple[str, Body, Pose2]] = []
        if poly is not None:
            for k, box in enumerate(poly.walls(t)):
                out.append((f"wall_{k}", Body.box(f"wall_{k}", box.length, box.width, h), box.pose))
        else:
            x0, y0, x1, y1 = self.bounds
            w, d = self.width, self.depth
            spec = [
                ("wall_south", w + 2 * t, t, x0 + w / 2, y0 - t / 2),
                ("wall_north", w + 2 * t, t, x0 + w / 2, y1 + t / 2),
                ("wall_west", t, d, x0 - t / 2, y0 + d / 2),
                ("wall_east", t, d, x1 + t / 2, y0 + d / 2),
            ]
            out += [
                (name, Body.box(name, lx, ly, h), Pose2(x, y, 0.0)) for name, lx, ly, x, y in spec
            ]
        for k, box in enumerate(self.occupied):
            out.append((f"map_{k}", Body.box(f"map_{k}", box.length, box.width, h), box.pose))
        return out

    def contains(self, box: Box2, margin: float = 0.0) -> bool:
        """Whether ``box`` lies on the floor, at least ``margin`` [m] from every wall (of the
        outline too) and off a map's occupied boxes (grown by ``margin``)."""
        c = box.corners()
        x0, y0, x1, y1 = self.bounds
        inside = bool(
            (c[:, 0] >= x0 + margin - 1e-9).all()
            and (c[:, 0] <= x1 - margin + 1e-9).all()
            and (c[:, 1] >= y0 + margin - 1e-9).all()
            and (c[:, 1] <= y1 - margin + 1e-9).all()
        )
        if not inside:
            return False
        grow = 2 * margin - 2e-6  # touching the outline (or a map's box) is inside
        grown = Box2(box.pose, max(box.length + grow, 1e-9), max(box.width + grow, 1e-9))
        if any(boxes_overlap(grown, b) for b in self.occupied):
            return False
        poly = self.polygon()
        return poly is None or poly.contains_box(grown)


@functools.lru_cache(maxsize=64)
def _polygon(outline: tuple[tuple[float, float], ...]) -> Polygon:
    return Polygon(outline)


@dataclass(frozen=True)
class Obstacle:
    """A static obstacle ``id`` standing on the floor at ``pose`` (its centre), ``height`` [m]
    tall: a box of ``size`` = (length along its x, width along its y) [m] when ``shape`` is
    ``box``, an upright cylinder of ``radius`` [m] when it is ``cylinder``."""

    id: str
    pose: Pose2
    height: float = positive()
    shape: str = one_of(("box", "cylinder"), "box")
    size: tuple[float, float] = (0.0, 0.0)
    radius: float = nonnegative(0.0)

    def __post_init__(self) -> None:
        check_ranges(self, "obstacle.")
        if self.shape == "box" and not (self.size[0] > 0 and self.size[1] > 0):
            raise ValueError(f"a box obstacle needs positive sizes, got {self.size}")
        if self.shape == "cylinder" and not self.radius > 0:
            raise ValueError(f"a cylinder obstacle needs a positive radius, got {self.radius}")

    def body(self) -> Body:
        """The planning body (body frame): one box, or a cylinder's slabs
        (:func:`~tamp_chairs.geometry.solids.cylinder_body`)."""
        if self.shape == "cylinder":
            return cylinder_body(self.id, self.radius, self.height)
        return Body.box(self.id, self.size[0], self.size[1], self.height)


@dataclass(frozen=True)
class KeepClear:
    """A region ``id`` of the floor that the robot and the chairs must not enter or stop in
    (a door, a fire exit): the rectangle ``area`` [m].  Not a physical body: planning treats it
    as an obstacle at every height, the physics check reports any entry."""

    id: str
    area: Box2

    def body(self, height: float) -> Body:
        """The region as a planning obstacle ``height`` [m] tall (body frame at its centre)."""
        return Body.box(self.id, self.area.length, self.area.width, height)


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
    obstacles: tuple[Obstacle, ...] = ()
    keep_clear: tuple[KeepClear, ...] = ()
    assignment_auto: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "assignment", MappingProxyType(dict(self.assignment)))

    def static_bodies(self) -> list[tuple[str, Body, Pose2]]:
        """Everything physical that never moves, as ``(name, body, pose)``: the room's walls
        (and map boxes), then the obstacles (tables are apart: see ``table_spec``)."""
        return self.room.walls() + [(o.id, o.body(), o.pose) for o in self.obstacles]

    def keep_clear_bodies(self) -> list[tuple[str, Body, Pose2]]:
        """The keep-clear regions as planning obstacles as tall as the room."""
        return [(k.id, k.body(self.room.height), k.area.pose) for k in self.keep_clear]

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
