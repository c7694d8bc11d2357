"""Values as a domain file writes them: a pose with its yaw in degrees, the sizes of a piece of
furniture."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from tamp_chairs.config import YNode
from tamp_chairs.geometry import Pose2

__all__ = ["read_pose", "read_spec"]


def read_pose(node: YNode) -> Pose2:
    """A pose ``[x [m], y [m], yaw [deg]]``."""
    x, y, yaw_deg = node.floats(3)
    return Pose2(x, y, math.radians(yaw_deg))


def read_spec(cls: type[Any], node: YNode | None) -> Any:
    """The sizes dataclass ``cls`` (a chair's or a table's) from the mapping ``node`` of its
    fields (``None``: the defaults); every size positive, ``leg_inset`` at least 0."""
    if node is None:
        return cls()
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
