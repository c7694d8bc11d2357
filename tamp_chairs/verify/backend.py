"""SAPIEN, imported once for the whole package (quietly, or a clear
:class:`~tamp_chairs.errors.BackendMissing`), and what every part of the simulated scene shares:
the collision-group bits and the quaternion helpers.

Collision filtering uses SAPIEN's four collision groups (see ``PhysxCollisionShape``): group 0
is a shape's own type bits, group 1 the types it touches, group 2 the :data:`SELF_IGNORE` bit
and group 3 an id (shapes with the bit and the same id never touch).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

from tamp_chairs.errors import BackendMissing

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message=".*libvulkan.*")
    try:
        import sapien
        import sapien.physx as physx
    except ImportError:  # pragma: no cover - depends on the installation
        raise BackendMissing("sapien", "physics verification") from None

__all__ = [
    "CHAIR",
    "FLOOR",
    "FURNITURE",
    "GRASP",
    "ROBOT",
    "SELF_IGNORE",
    "WHEEL",
    "X_TO_Y",
    "X_TO_Z",
    "groups",
    "physx",
    "quat_tilt",
    "quat_yaw",
    "sapien",
    "yaw_quat",
]

# contact type bits (collision group 0 and 1)
FLOOR, FURNITURE, ROBOT, CHAIR, WHEEL, GRASP = 1, 2, 4, 8, 16, 32
SELF_IGNORE = 1  # collision group 2 bit: shapes with the same id (group 3) never touch

X_TO_Z = (math.sqrt(0.5), 0.0, -math.sqrt(0.5), 0.0)  # wxyz: rotates x onto z
X_TO_Y = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))  # wxyz: rotates x onto y


def groups(kind: int, affinity: int, ignore: int = 0, ident: int = 0) -> list[int]:
    """The four collision groups of a shape of type ``kind`` that touches ``affinity``."""
    return [kind, affinity, ignore, ident]


def yaw_quat(yaw: float) -> list[float]:
    """The wxyz quaternion of a rotation by ``yaw`` [rad] about z."""
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def quat_yaw(q: Any) -> float:
    """Yaw [rad] of the wxyz quaternion ``q`` (its x axis projected on the floor)."""
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def quat_tilt(q: Any) -> float:
    """Angle between the z axis of the wxyz quaternion ``q`` and the world z [rad]."""
    _, x, y, _ = (float(v) for v in q)
    return math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y))))
