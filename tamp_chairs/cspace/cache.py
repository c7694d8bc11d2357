"""One map per moving body and world, kept up to date with the world.

The maps of a world live as long as the world (a weak reference).  Bodies are keyed by their
boxes, not their name: the robot carrying chair ``c1`` and the robot carrying ``c2`` in the same
grasp are the same body.

The planners share one store (:func:`map_for`, :func:`cached_map`, :func:`maps_of`).  A tool that
measures them keeps its own maps in a :class:`MapStore` of its own, so that what it builds is
not there for the planners to read, nor brought up to date in their time.
"""

from __future__ import annotations

import weakref
from typing import Any

from tamp_chairs.cspace.grid import Lattice
from tamp_chairs.cspace.map import CSpaceMap, stale
from tamp_chairs.geometry import Body, World

__all__ = ["DEFAULT_CELL", "DEFAULT_HEADINGS", "MapStore", "cached_map", "map_for", "maps_of"]

#: The default cell size [m] and number of heading bins (5 cm, 5 deg).
DEFAULT_CELL = 0.05
DEFAULT_HEADINGS = 72


class MapStore:
    """Maps kept per world (weakly) and per body, cell size and number of heading bins."""

    def __init__(self) -> None:
        self._maps: weakref.WeakKeyDictionary[World, dict[Any, CSpaceMap]] = (
            weakref.WeakKeyDictionary()
        )

    def map_for(
        self,
        world: World,
        body: Body,
        cell: float = DEFAULT_CELL,
        headings: int = DEFAULT_HEADINGS,
    ) -> CSpaceMap:
        """The map of ``body`` in ``world`` on cells of ``cell`` [m] and ``headings`` bins,
        built on first use and brought up to the world's revision on every call."""
        maps = self._maps.setdefault(world, {})
        key = (body.parts, cell, headings)
        cmap = maps.get(key)
        if cmap is None or stale(cmap):
            cmap = maps[key] = CSpaceMap(world, body, Lattice.over(world.bounds, cell, headings))
        cmap.sync()
        return cmap

    def cached_map(
        self,
        world: World,
        body: Body,
        cell: float = DEFAULT_CELL,
        headings: int = DEFAULT_HEADINGS,
    ) -> CSpaceMap | None:
        """The map :meth:`map_for` would give, if it is built already (brought up to the
        world's revision), else ``None``: nothing is built."""
        cmap = self._maps.get(world, {}).get((body.parts, cell, headings))
        return None if cmap is None or stale(cmap) else self.map_for(world, body, cell, headings)

    def maps_of(self, world: World) -> tuple[CSpaceMap, ...]:
        """The maps built so far for ``world`` (for statistics)."""
        return tuple(self._maps.get(world, {}).values())


_PLANNERS = MapStore()

#: The planners' store: :meth:`MapStore.map_for`, :meth:`MapStore.cached_map` and
#: :meth:`MapStore.maps_of` of the one store every planner, the posture selection and the
#: sequencer share.
map_for = _PLANNERS.map_for
cached_map = _PLANNERS.cached_map
maps_of = _PLANNERS.maps_of
