"""Table layouts commonly used in meeting rooms (the paper's Sec. V): school, face-to-face,
U-shape.  Each generator yields table poses and the sides that get slots, lazily, so that a
caller can stop after as many tables as it accepts."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

from tamp_chairs.domain.model import TableSpec
from tamp_chairs.geometry import Pose2

__all__ = ["LAYOUTS", "PlacedTable", "face_to_face", "school", "u_shape"]

NORTH, SOUTH, EAST, WEST = math.pi / 2, -math.pi / 2, 0.0, math.pi


@dataclass(frozen=True)
class PlacedTable:
    """A generated table: its ``pose`` and the ``sides`` (``front``/``back``) with slots."""

    pose: Pose2
    sides: tuple[str, ...]


def school(
    spec: TableSpec,
    *,
    origin: tuple[float, float],
    rows: int,
    columns: int,
    aisle: float,
    row_spacing: float,
) -> Iterator[PlacedTable]:
    """Rows of tables all facing south (toward y = 0); chairs on their north side.

    Args:
        origin: centre of the block of tables [m].
        rows, columns: table counts along y and x.
        aisle: gap between neighbouring tables of a row [m].
        row_spacing: distance between the centres of two rows [m].
    """
    pitch = spec.width + aisle
    for r in range(rows):
        y = origin[1] + (r - (rows - 1) / 2) * row_spacing
        for c in range(columns):
            x = origin[0] + (c - (columns - 1) / 2) * pitch
            yield PlacedTable(Pose2(x, y, NORTH), ("front",))


def face_to_face(
    spec: TableSpec,
    *,
    origin: tuple[float, float],
    columns: int,
    aisle: float,
    islands: int = 1,
    island_spacing: float = 3.5,
) -> Iterator[PlacedTable]:
    """Islands of two rows of tables pushed together back to back; chairs on both long sides
    facing each other across the island.

    Args:
        origin: centre of the islands [m]. columns: tables per row.
        aisle: gap between neighbouring tables of a row [m].
        islands: how many islands, stacked along y. island_spacing: their centre distance [m].
    """
    pitch = spec.width + aisle
    for i in range(islands):
        y0 = origin[1] + (i - (islands - 1) / 2) * island_spacing
        for c in range(columns):
            x = origin[0] + (c - (columns - 1) / 2) * pitch
            yield PlacedTable(Pose2(x, y0 - spec.depth / 2, SOUTH), ("front",))
            yield PlacedTable(Pose2(x, y0 + spec.depth / 2, NORTH), ("front",))


def u_shape(
    spec: TableSpec,
    *,
    origin: tuple[float, float],
    base: int,
    arms: int,
    seats: str = "outside",
) -> Iterator[PlacedTable]:
    """A U of tables: ``base`` tables along the bottom (centred on ``origin``, the middle of the
    bottom row [m]) and ``arms`` tables up each side; chairs ``outside`` or ``inside`` the U.
    Inside, the two corner tables of the bottom row get no slot where arms stand on their ends
    (a chair there would stand under the arm's table)."""
    if seats not in ("outside", "inside"):
        raise ValueError(f"seats must be 'outside' or 'inside', got {seats!r}")
    out_side = seats == "outside"
    w, d = spec.width, spec.depth
    x0, y0 = origin
    for c in range(base):
        x = x0 + (c - (base - 1) / 2) * w
        covered = not out_side and arms > 0 and c in (0, base - 1)
        yield PlacedTable(Pose2(x, y0, SOUTH if out_side else NORTH), () if covered else ("front",))
    half = base * w / 2
    for k in range(arms):
        y = y0 + d / 2 + w / 2 + k * w
        yield PlacedTable(Pose2(x0 - half + d / 2, y, WEST if out_side else EAST), ("front",))
        yield PlacedTable(Pose2(x0 + half - d / 2, y, EAST if out_side else WEST), ("front",))


LAYOUTS = {"school": school, "face_to_face": face_to_face, "u_shape": u_shape}
