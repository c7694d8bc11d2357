"""The Aero robot: config, generated URDF, pinocchio model, joint groups, hand and grasp
frames, the planning footprint, the grasp modes, the chair's geometry, and grasp/push targets
on a chair's backrest.

The grasp modes (:mod:`~tamp_chairs.robot.modes`), the chair (:mod:`~tamp_chairs.robot.chair`)
and the config (:mod:`~tamp_chairs.robot.config`) need no pinocchio; the model's names
(:class:`AeroRobot`, :func:`load_robot`, :func:`default_robot`, :func:`write_urdf`) import it
on first use, so that the layers that only need the vocabulary stay light.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from tamp_chairs.robot.chair import ChairGeometry
from tamp_chairs.robot.config import (
    SIDES,
    CollisionBox,
    GraspSpec,
    HandSpec,
    JointSpec,
    RobotConfig,
    default_config_path,
    read_robot_config,
)
from tamp_chairs.robot.modes import FREE_COLOUR, FREE_LABEL, GraspMode, css_colour

if TYPE_CHECKING:
    from tamp_chairs.robot.model import (
        AeroRobot,
        default_robot,
        load_robot,
        robot_from,
        write_urdf,
    )

__all__ = [
    "FREE_COLOUR",
    "FREE_LABEL",
    "SIDES",
    "AeroRobot",
    "ChairGeometry",
    "CollisionBox",
    "GraspMode",
    "GraspSpec",
    "HandSpec",
    "JointSpec",
    "RobotConfig",
    "css_colour",
    "default_config_path",
    "default_robot",
    "load_robot",
    "read_robot_config",
    "robot_from",
    "write_urdf",
]

_MODEL_NAMES = frozenset({"AeroRobot", "default_robot", "load_robot", "robot_from", "write_urdf"})


def __getattr__(name: str) -> Any:
    """The pinocchio-backed names, imported from :mod:`tamp_chairs.robot.model` on first use."""
    if name in _MODEL_NAMES:
        value = getattr(importlib.import_module("tamp_chairs.robot.model"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
