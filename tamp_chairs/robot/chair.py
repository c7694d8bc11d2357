"""The office chair's dimensions: the one chair-geometry type of the package.

The grasps (:mod:`tamp_chairs.robot.grasp`) read the backrest from it; the domain
(``ChairSpec``, the same class), the collision world, the physics check and the viewers read
its boxes.  No pinocchio here.

Chair frame: origin at the centre of the chair's footprint on the floor, x forward (the way the
sitter faces, away from the backrest), y left, z up.  The backrest is a slab at the rear:
x in [-depth/2, -depth/2 + backrest_thickness], y in [-width/2, width/2], z from the seat's
bottom to ``height``.
"""

from __future__ import annotations

from dataclasses import dataclass

from tamp_chairs.geometry import Body, Box2, Part, Pose2
from tamp_chairs.ranges import check_ranges, positive

__all__ = ["ChairGeometry"]


@dataclass(frozen=True)
class ChairGeometry:
    """An office chair on casters, in its own frame (see the module docstring); the defaults
    are the paper's 0.50 x 0.50 x 0.90 m chair.

    Attributes:
        width: along y [m]. depth: along x [m]. height: top of the backrest [m].
        seat_height: top of the seat [m]. backrest_thickness: depth of the backrest slab [m].
        seat_thickness: [m]. base_height: the five-star base with its casters, from the
        floor [m].

    Raises:
        ValueError: a size that is not a positive number, or parts that do not stack (the
            base under the seat, the seat under the backrest's top, the backrest thinner than
            the chair is deep).
    """

    width: float = positive(0.50)
    depth: float = positive(0.50)
    height: float = positive(0.90)
    seat_height: float = positive(0.47)
    backrest_thickness: float = positive(0.06)
    seat_thickness: float = positive(0.08)
    base_height: float = positive(0.12)

    def __post_init__(self) -> None:
        check_ranges(self, "chair.")
        if not self.base_height < self.seat_height - self.seat_thickness:
            raise ValueError("chair.base_height must be below the seat")
        if not self.seat_height < self.height:
            raise ValueError("chair.seat_height must be below chair.height")
        if not self.backrest_thickness < self.depth:
            raise ValueError("chair.backrest_thickness must be less than chair.depth")

    @property
    def backrest_x(self) -> tuple[float, float]:
        """Rear and front face of the backrest along the chair's x [m]."""
        rear = -self.depth / 2
        return rear, rear + self.backrest_thickness

    def body(self, name: str = "chair") -> Body:
        """The chair as boxes (chair frame): the five-star base, the seat, the backrest and the
        gas column between base and seat, in that order."""
        seat_bottom = self.seat_height - self.seat_thickness
        outline = Box2(Pose2(), self.depth, self.width)
        back_x = -self.depth / 2 + self.backrest_thickness / 2
        seat_len = self.depth - self.backrest_thickness
        parts = (
            Part(outline, 0.0, self.base_height),
            Part(
                Box2(Pose2(self.depth / 2 - seat_len / 2, 0.0, 0.0), seat_len, self.width),
                seat_bottom,
                self.seat_height,
            ),
            Part(
                Box2(Pose2(back_x, 0.0, 0.0), self.backrest_thickness, self.width),
                seat_bottom,
                self.height,
            ),
        )
        column = Part(Box2(Pose2(), 0.08, 0.08), self.base_height, seat_bottom)
        return Body(name, (*parts, column), outline)
