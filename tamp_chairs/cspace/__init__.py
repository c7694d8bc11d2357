"""Configuration-space maps: where each moving body can be in the room, over (x, y, heading),
and the searches on them (lattice paths, cost-to-go fields, reachability)."""

from tamp_chairs.cspace.cache import (
    DEFAULT_CELL,
    DEFAULT_HEADINGS,
    MapStore,
    cached_map,
    map_for,
    maps_of,
)
from tamp_chairs.cspace.grid import Lattice
from tamp_chairs.cspace.kernels import BodyKernels
from tamp_chairs.cspace.map import CSpaceMap

__all__ = [
    "DEFAULT_CELL",
    "DEFAULT_HEADINGS",
    "BodyKernels",
    "CSpaceMap",
    "Lattice",
    "MapStore",
    "cached_map",
    "map_for",
    "maps_of",
]
