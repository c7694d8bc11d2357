"""One map per moving body and world, kept up to date with the world.

The maps of a world live as long as the world (a weak reference).  Bodies are keyed by their
boxes, not their name: the robot carrying chair ``c1`` and the robot carrying ``c2`` in the same
grasp are the same body.
"""

from __future__ import annotations

import weakref
from typing import Any

from tamp_chairs.cspace.grid import Lattice
from tamp_chairs.cspace.map import CSpaceMap, stale
from tamp_chairs.geometry import Body, World

__all__ = ["DEFAULT_CELL", "DEFAULT_HEADINGS", "cached_map", "map_for", "maps_of"]

#: The default cell size [m] and number of heading bins (5 cm, 5 deg).
DEFAULT_CELL = 0.05
DEFAULT_HEADINGS = 72

_MAPS: weakref.WeakKeyDictionary[World, dict[Any, CSpaceMap]] = weakref.WeakKeyDictionary()


def map_for(
    world: World, body: Body, cell: float = DEFAULT_CELL, headings: int = DEFAULT_HEADINGS
) -> CSpaceMap:
    """The map of ``body`` in ``world`` on cells of ``cell`` [m] and ``headings`` bins, built
    on first use and brought up to the world's revision on every call."""
    maps = _MAPS.setdefault(world, {})
    key = (body.parts, cell, headings)
    cmap = maps.get(key)
    if cmap is None or stale(cmap):
        cmap = maps[key] = CSpaceMap(world, body, Lattice.over(world.bounds, cell, headings))
    cmap.sync()
    return cmap


def cached_map(
    world: World, body: Body, cell: float = DEFAULT_CELL, headings: int = DEFAULT_HEADINGS
) -> CSpaceMap | None:
    """The map :func:`map_for` would give, if it is built already (brought up to the world's
    revision), else ``None``: nothing is built."""
    cmap = _MAPS.get(world, {}).get((body.parts, cell, headings))
    return None if cmap is None or stale(cmap) else map_for(world, body, cell, headings)


def maps_of(world: World) -> tuple[CSpaceMap, ...]:
    """The maps built so far for ``world`` (for statistics)."""
    return tuple(_MAPS.get(world, {}).values())
