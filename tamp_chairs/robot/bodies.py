"""The robot as the planners see it: plan-view bodies made of its collision boxes.

Each box at a posture becomes a part: the plan-view bounding rectangle of the box, aligned with
the base, and its height range above the floor [m]; a body's outline is the bounding rectangle
of its parts.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable

import numpy as np
import pinocchio as pin

from tamp_chairs.geometry import Body, Box2, Part, Pose2
from tamp_chairs.robot.config import CollisionBox

__all__ = ["body_of_boxes", "envelope"]

#: the eight corners of a unit box centred at the origin, in units of its half sizes
_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def _part(box: CollisionBox, pose: pin.SE3) -> Part:
    """The plan-view part of ``box`` with its centre at ``pose`` (base frame)."""
    corners = (_CORNERS * (np.array(box.size) / 2)) @ pose.rotation.T + pose.translation
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    centre = (lo + hi) / 2
    rect = Box2(
        Pose2(float(centre[0]), float(centre[1]), 0.0),
        float(hi[0] - lo[0]),
        float(hi[1] - lo[1]),
    )
    return Part(rect, max(0.0, float(lo[2])), float(hi[2]))


def body_of_boxes(
    posed: Iterable[tuple[CollisionBox, pin.SE3]], wanted: Collection[str], name: str
) -> Body:
    """A body named ``name`` of the boxes among ``posed`` (box, pose of its centre in the base
    frame) whose names are in ``wanted``.

    Raises:
        ValueError: no box of ``posed`` is wanted.
    """
    parts = [_part(box, pose) for box, pose in posed if box.name in wanted]
    if not parts:
        raise ValueError(f"no collision box among {sorted(wanted)}")
    pts = np.vstack([p.box.corners() for p in parts])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c = (lo + hi) / 2
    outline = Box2(Pose2(float(c[0]), float(c[1]), 0.0), *(float(v) for v in hi - lo))
    return Body(name, tuple(parts), outline)


def envelope(body: Body, name: str) -> Body:
    """``body``'s outline extruded from the floor to the top of its highest part [m]."""
    top = max(p.z_max for p in body.parts)
    return Body(name, (Part(body.outline, 0.0, top),), body.outline)
