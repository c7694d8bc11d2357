"""Rooms: furniture, tables and slots, chairs, the strict YAML loader, layout generators."""

from tamp_chairs.domain.layouts import LAYOUTS
from tamp_chairs.domain.loader import load_domain, slot_pose
from tamp_chairs.domain.model import (
    Chair,
    ChairSpec,
    Domain,
    RobotSpec,
    Room,
    Slot,
    Table,
    TableSpec,
)
from tamp_chairs.domain.placement import auto_assignment, place_chairs_randomly
from tamp_chairs.domain.world import build_world

__all__ = [
    "LAYOUTS",
    "Chair",
    "ChairSpec",
    "Domain",
    "RobotSpec",
    "Room",
    "Slot",
    "Table",
    "TableSpec",
    "auto_assignment",
    "build_world",
    "load_domain",
    "place_chairs_randomly",
    "slot_pose",
]
