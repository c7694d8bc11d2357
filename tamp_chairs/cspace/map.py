"""The configuration-space map of one moving body in a room: which states ``(heading, y, x)``
of the lattice are free, built with FFT correlations of obstacle rasters and body kernels, and
updated locally when an obstacle moves.

Two maps in one, with opposite guarantees:

- :attr:`CSpaceMap.free` is *conservative*: a free state is free. Every pose whose position
  lies in the cell's square and whose heading lies in the bin keeps the body off every
  obstacle.  So a path that moves between 8-neighbouring free cells at one heading, or turns
  between neighbouring bins in one cell, is collision-free.  The planners plan on it.
- :meth:`CSpaceMap.surely_covered` counts what the body surely meets: the states where it
  meets nothing are *possibly free* (some pose of the cell and bin might be free), and the
  proofs of :mod:`tamp_chairs.cspace.proofs` are made on them.

Heights are kept as the coal bodies keep them: a body box and an obstacle box can only meet when
their height ranges overlap (a seat passes under a table top, a robot base does not).  The body
boxes are grouped by the obstacle heights they meet (:mod:`tamp_chairs.cspace.kernels`); each
group has its obstacle raster (the boxes of every obstacle of those heights, counted per cell)
and its kernel per heading bin.  A map is the sum over groups of the correlations of raster and
kernel: a count of the obstacle boxes that may touch the body there.  When an obstacle moves,
its boxes leave and enter the rasters, and only the states within a kernel's reach of its old
and new footprints are correlated again.

A map may cover a window of the room (a lattice of :meth:`Lattice.sub`): the rasters' padding
then holds the obstacles that stand there, so its states are the room map's over the window,
but for its outer ring of cells, which is never free.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable, Iterator
from typing import Any, TypeVar, cast

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.cspace.grid import Lattice, covered_cells, touched_cells
from tamp_chairs.cspace.kernels import (
    FloatArray,
    correlate_sum,
    kernels_for,
    obstacle_heights,
)
from tamp_chairs.geometry import Body, Part, Pose2, World

__all__ = ["CSpaceMap", "stale"]

_Window = tuple[int, int, int, int]
#: A change of the rasters: its window (padded rows and columns) and per group the change of
#: the touch and the cover raster there.
_Change = tuple[_Window, list[NDArray[np.float32]], list[NDArray[np.float32]]]
T = TypeVar("T")
_JOURNAL = 256  # the windows of local updates a map remembers (for what is derived from it)


class CSpaceMap:
    """Where ``body`` can be in ``world``, on ``lattice`` (see the module docstring).

    The map follows the world: :meth:`sync` reads the obstacles that changed since the last
    call (``World.revision``) and recomputes only the windows their old and new footprints
    reach.  Get maps through :func:`tamp_chairs.cspace.map_for`, which keeps one map per body
    and world.

    Args:
        world, body, lattice: the room, the moving body, and the cells and heading bins (the
            room's, or a window of them: :meth:`Lattice.sub`).
        room: the map of the same body over the whole room on the same cells, if one is kept:
            a map of a window then reads its counts from it (the same counts, no transform)
            where it is up to the world's revision.

    Attributes:
        body: the moving body.
        lattice: the cells and heading bins.
        revision: the world revision the map reflects.
        free: the conservative map, ``(headings, ny, nx)`` booleans (read only).
        build_s: how long the full build took [s]; ``updates`` how many local updates were
            made, ``update_s`` their time [s] and ``update_states`` how many states they
            recomputed, in all.
    """

    def __init__(
        self, world: World, body: Body, lattice: Lattice, room: CSpaceMap | None = None
    ) -> None:
        t0 = time.perf_counter()
        self.world = world
        self.body = body
        self.lattice = lattice
        self.kernels = kernels_for(body, lattice, obstacle_heights(world))
        r = self.kernels.radius
        shape = (lattice.ny + 2 * r, lattice.nx + 2 * r)
        groups = self.kernels.groups
        # the rasters' cells that lie in the room: the obstacles are rasterised on them (the
        # padding round a window of the room holds what stands there), the rest is occupied
        self._room, self._clip, self._at = _room_cells(world, lattice, r)
        y0, y1, x0, x1 = self._clip
        rows = slice(y0 - self._at[0] + r, y1 - self._at[0] + r)
        cols = slice(x0 - self._at[1] + r, x1 - self._at[1] + r)
        self._touch = [np.ones(shape, np.float32) for _ in groups]
        self._cover = [np.ones(shape, np.float32) for _ in groups]
        for raster in (*self._touch, *self._cover):
            raster[rows, cols] = 0.0  # outside the room: occupied
        self._placed: dict[str, tuple[Body, Pose2]] = {}
        self._footprints: dict[str, tuple[int, int, int, int, NDArray[np.bool_]]] = {}
        for name, obstacle, pose in world.collision.bodies():
            self._raster(name, obstacle, pose, 1.0)
        self.revision = self._forgotten = world.revision
        self._journal: list[tuple[int, _Window]] = []
        oy, ox = self._at
        self._count: FloatArray
        if room is not None and _holds(room, self):  # (the counts are local: the same)
            self._count = room._count[:, oy : oy + lattice.ny, ox : ox + lattice.nx].copy()
        else:
            self._count = correlate_sum(self._touch, self.kernels, "touch")
        self.free = self._count < 0.5
        # a map of a window of the room: its outer ring of cells is never free (the searches
        # step to neighbouring cells without bounds checks; the room's own ring never is)
        self._window = self._clip != (0, self._room.ny, 0, self._room.nx) or self._at != (0, 0)
        self._close_ring()
        self._sure: FloatArray | None = None
        # changes of the cover rasters not yet correlated into ``_sure`` (it is read seldom:
        # by the proofs, so its updates wait until then)
        self._sure_pending: list[tuple[tuple[slice, ...], tuple[slice, ...], list[Any]]] = []
        self._derived: dict[str, tuple[int, object]] = {}
        # per key, what was built for the obstacles as they were before (a chair lifted and
        # set down where it stood brings the room back as it was)
        self._earlier: dict[str, tuple[frozenset[Any], object]] = {}
        self._built_for: dict[str, frozenset[Any]] = {}
        self._arranged: tuple[int, frozenset[Any]] = (-1, frozenset())
        self.updates = 0
        self.update_s = 0.0
        self.update_states = 0
        self.build_s = time.perf_counter() - t0

    # -- rasters -----------------------------------------------------------------------------
    def _raster(self, name: str, body: Body, pose: Pose2, sign: float) -> _Change | None:
        """Add (``sign`` 1) or remove (-1) obstacle ``name``'s boxes to the rasters of the
        groups whose heights they meet; the window they changed (padded rows and columns) and
        the change there of each group's touch and cover rasters."""
        heights, r = self.kernels.heights, self.kernels.radius
        if sign > 0:
            self._placed[name] = (body, pose)
        foot = _clipped(_part_cells(self._room, body, pose), self._clip)
        if not foot:
            return None
        merged = _merged_footprint([(*w, touch) for _, w, touch, _ in foot])
        # from the room's cells to the lattice's and the padded rasters'
        oy, ox = self._at
        iy0, iy1, ix0, ix1, mask = merged
        iy0, iy1, ix0, ix1 = iy0 - oy, iy1 - oy, ix0 - ox, ix1 - ox
        if sign > 0:
            self._footprints[name] = (iy0, iy1, ix0, ix1, mask)
        groups = self.kernels.groups
        d_touch = [np.zeros((iy1 - iy0, ix1 - ix0), np.float32) for _ in groups]
        d_cover = [np.zeros_like(d) for d in d_touch]
        for part, (a0, a1, b0, b1), touch, cover in foot:
            z = heights.index((part.z_min, part.z_max))
            a0, a1, b0, b1 = a0 - oy, a1 - oy, b0 - ox, b1 - ox
            local = (slice(a0 - iy0, a1 - iy0), slice(b0 - ix0, b1 - ix0))
            for g, group in enumerate(groups):
                if z in group.meets:
                    d_touch[g][local] += sign * touch
                if z in group.core_meets:
                    d_cover[g][local] += sign * cover
        rows, cols = slice(iy0 + r, iy1 + r), slice(ix0 + r, ix1 + r)
        for g in range(len(groups)):
            self._touch[g][rows, cols] += d_touch[g]
            self._cover[g][rows, cols] += d_cover[g]
        return (iy0 + r, iy1 + r, ix0 + r, ix1 + r), d_touch, d_cover

    # -- following the world -----------------------------------------------------------------
    def sync(self) -> None:
        """Bring the map up to the world's revision: every obstacle that changed since is taken
        out where it was and put in where it is, and only the states its footprints reach are
        recomputed (:meth:`stale` says when that cannot be done); one set down where it stood
        before is left as it is (no update: the same counts)."""
        if self.revision == self.world.revision:
            return
        t0 = time.perf_counter()
        changed = self.world.changed_since(self.revision)
        now = {n: (b, p) for n, b, p in self.world.collision.bodies() if n in changed}
        changes = []
        for name in sorted(changed):
            old = self._placed.get(name)
            if old is not None and name in now and _same_placement(old, now[name]):
                continue  # (set down where it stood, since the last sync: nothing changed)
            self._placed.pop(name, None)
            self._footprints.pop(name, None)
            if old is not None:
                changes.append(self._raster(name, old[0], old[1], -1.0))
            if name in now:
                changes.append(self._raster(name, *now[name], 1.0))
        windows = [w for c in changes if c is not None and (w := self._update(c)) is not None]
        self.revision = self.world.revision
        self._journal.extend((self.revision, w) for w in windows)
        if len(self._journal) > _JOURNAL:
            self._forgotten = self._journal[-_JOURNAL - 1][0]
            del self._journal[:-_JOURNAL]
        self.update_s += time.perf_counter() - t0

    def _update(self, change: _Change) -> _Window | None:
        """Add the counts' change that a change of the rasters makes: the change correlated
        with the kernels, over the states its window (padded rows and columns) reaches; the
        window of cells ``(iy0, iy1, ix0, ix1)`` of those states.  The counts are whole
        numbers, each change too (rounded), so nothing drifts however many updates."""
        lat, r = self.lattice, self.kernels.radius
        (a0, a1, b0, b1), d_touch, d_cover = change
        # a padded raster row j reaches the states of rows j - 2r .. j (see correlate_sum)
        y0, x0 = a0 - 2 * r, b0 - 2 * r
        c0, c1, d0, d1 = max(0, y0), min(lat.ny, a1), max(0, x0), min(lat.nx, b1)
        if c1 <= c0 or d1 <= d0:
            return None
        part = (slice(None), slice(c0 - y0, c1 - y0), slice(d0 - x0, d1 - x0))
        states = (slice(None), slice(c0, c1), slice(d0, d1))
        self._count[states] += correlate_sum(d_touch, self.kernels, "touch", full=True)[part]
        if self._sure is not None:
            self._sure_pending.append((states, part, d_cover))
        self.free[states] = self._count[states] < 0.5
        self._close_ring()
        self.updates += 1
        self.update_states += lat.headings * (c1 - c0) * (d1 - d0)
        return c0, c1, d0, d1

    def _close_ring(self) -> None:
        """On the map of a window, the states of its outer ring of cells are not free."""
        if self._window:
            f = self.free
            f[:, 0, :] = f[:, -1, :] = False
            f[:, :, 0] = f[:, :, -1] = False

    # -- queries -----------------------------------------------------------------------------
    def derived(
        self,
        key: str,
        build: Callable[[], T],
        update: Callable[[T, list[_Window]], T] | None = None,
    ) -> T:
        """``build()``, kept until the map changes (for what the searches derive from it);
        then, with ``update``, brought up to date by ``update(value, windows)`` from the
        windows of cells ``(iy0, iy1, ix0, ix1)`` whose states changed since (it may change
        ``value`` in place), else built again.  Without ``update`` (the value is never
        changed), the value of the obstacles' previous arrangement is kept as well, and used
        again when the obstacles are back where they were then."""
        self.sync()
        hit = self._derived.get(key)
        if hit is not None and hit[0] == self.revision:
            return cast(T, hit[1])
        windows = None if hit is None or update is None else self.changed_since(hit[0])
        if hit is not None and update is not None and windows is not None:
            value = update(cast(T, hit[1]), windows)
        elif update is None:
            now = self._arrangement()
            before = self._earlier.get(key)
            value = cast(T, before[1]) if before is not None and before[0] == now else build()
            if hit is not None:
                self._earlier[key] = (self._built_for[key], hit[1])
            self._built_for[key] = now
        else:
            value = build()
        self._derived[key] = (self.revision, value)
        return value

    def _arrangement(self) -> frozenset[Any]:
        """The obstacles as the map holds them now: names, boxes and poses."""
        if self._arranged[0] != self.revision:
            now = frozenset((n, b.parts, p) for n, (b, p) in self._placed.items())
            self._arranged = (self.revision, now)
        return self._arranged[1]

    def fresh(self, key: str) -> Any:
        """What :meth:`derived` keeps under ``key`` if it is up to date (or was made for the
        obstacles as they are now), else ``None`` (builds nothing)."""
        self.sync()
        hit = self._derived.get(key)
        if hit is not None and hit[0] == self.revision:
            return hit[1]
        before = self._earlier.get(key)
        if before is None or before[0] != self._arrangement():
            return None
        return self.derived(key, lambda: before[1])  # (it is taken from what was kept)

    def changed_since(self, revision: int) -> list[_Window] | None:
        """The windows of cells ``(iy0, iy1, ix0, ix1)`` whose states changed since world
        revision ``revision``, or ``None`` when the map no longer knows (it keeps the last
        ``_JOURNAL`` of them, none from before it was built)."""
        if revision < self._forgotten:
            return None
        return [w for rev, w in self._journal if rev > revision]

    def is_free(self, k: int, iy: int, ix: int) -> bool:
        """Whether state ``(k, iy, ix)`` is on the lattice and free (conservative)."""
        return self.lattice.inside(iy, ix) and bool(self.free[k % self.lattice.headings, iy, ix])

    def surely_covered(self) -> FloatArray:
        """Per state ``(headings, ny, nx)``, how many obstacle cells the body surely meets
        there (0: possibly free), brought up to date; built on first use, then updated locally
        like the conservative map (the changes wait until it is read again)."""
        self.sync()
        if self._sure is None or len(self._sure_pending) > _PENDING_REBUILD:
            self._sure = correlate_sum(self._cover, self.kernels, "core")
        else:
            for states, part, d_cover in self._sure_pending:
                self._sure[states] += correlate_sum(d_cover, self.kernels, "core", full=True)[part]
        self._sure_pending.clear()
        return self._sure

    def surely_covered_in(self, rows: slice, cols: slice) -> FloatArray:
        """:meth:`surely_covered` over the cells ``rows`` x ``cols`` (every heading): read
        from the whole map's counts when they are kept, else correlated over that window alone
        (the same counts; the whole map's are not built for it)."""
        self.sync()
        (y0, y1, _), (x0, x1, _) = rows.indices(self.lattice.ny), cols.indices(self.lattice.nx)
        if self._sure is not None or (y1 - y0, x1 - x0) == (self.lattice.ny, self.lattice.nx):
            return self.surely_covered()[:, y0:y1, x0:x1]
        r2 = 2 * self.kernels.radius
        window = [c[y0 : y1 + r2, x0 : x1 + r2] for c in self._cover]
        return correlate_sum(window, self.kernels, "core")

    def kept_surely_covered(self) -> FloatArray | None:
        """:meth:`surely_covered` if the map keeps it already (it builds nothing), else
        ``None``."""
        return None if self._sure is None else self.surely_covered()

    def solid_cells(self) -> NDArray[np.bool_]:
        """The cells inside some obstacle (of any height), over the rasters: the lattice
        padded by ``kernels.radius`` cells on every side, where outside the room counts as
        inside an obstacle, ``(ny + 2r, nx + 2r)``."""
        return np.asarray(np.any([c > 0.5 for c in self._cover], axis=0), bool)

    def footprints(self) -> dict[str, tuple[int, int, int, int, NDArray[np.bool_]]]:
        """Per obstacle, the cells it touches: ``(iy0, iy1, ix0, ix1, mask)`` (on a map of a
        window of the room, the rows and columns of its padding lie before ``0`` and past
        ``ny``, ``nx``)."""
        return dict(self._footprints)


#: More changes than this waiting for ``surely_covered``: it is built again instead (the same
#: counts: every change is a whole number).
_PENDING_REBUILD = 24


def _room_cells(world: World, lattice: Lattice, r: int) -> tuple[Lattice, _Window, tuple[int, int]]:
    """The lattice over ``world.bounds`` (the room's cells, which ``lattice`` must be aligned
    to: see :meth:`Lattice.sub`), the room's cells ``(iy0, iy1, ix0, ix1)`` that ``lattice``
    padded by ``r`` on every side holds, and the room's row and column of the lattice's first
    cell.  The obstacles are rasterised on the room's cells (the same cells, from the same
    centres, for every map of the room)."""
    room = Lattice.over(world.bounds, lattice.cell, lattice.headings)
    fy, fx = (lattice.y0 - room.y0) / lattice.cell, (lattice.x0 - room.x0) / lattice.cell
    oy, ox = round(fy), round(fx)
    if abs(fy - oy) > 1e-6 or abs(fx - ox) > 1e-6:
        raise ValueError("a map's lattice must be aligned to the room's (see Lattice.sub)")
    y0, y1 = max(0, oy - r), min(room.ny, oy + lattice.ny + r)
    x0, x1 = max(0, ox - r), min(room.nx, ox + lattice.nx + r)
    return room, (y0, max(y0, y1), x0, max(x0, x1)), (oy, ox)


def _clipped(
    foot: tuple[tuple[Part, _Window, NDArray[np.bool_], NDArray[np.bool_]], ...], clip: _Window
) -> list[tuple[Part, _Window, NDArray[np.bool_], NDArray[np.bool_]]]:
    """The boxes' cells ``foot`` (:func:`_part_cells`) within the cells ``clip``."""
    y0, y1, x0, x1 = clip
    out = []
    for part, (a0, a1, b0, b1), touch, cover in foot:
        c0, c1, d0, d1 = max(a0, y0), min(a1, y1), max(b0, x0), min(b1, x1)
        if c1 <= c0 or d1 <= d0:
            continue
        if (c0, c1, d0, d1) != (a0, a1, b0, b1):
            cut = (slice(c0 - a0, c1 - a0), slice(d0 - b0, d1 - b0))
            touch, cover = touch[cut], cover[cut]
        out.append((part, (c0, c1, d0, d1), touch, cover))
    return out


def _part_cells(
    lat: Lattice, body: Body, pose: Pose2
) -> tuple[tuple[Part, _Window, NDArray[np.bool_], NDArray[np.bool_]], ...]:
    """Per box of ``body`` at ``pose`` that meets the lattice: the box, its window of cells
    ``(iy0, iy1, ix0, ix1)``, the cells it touches and the cells its core surely covers (kept
    for the last few obstacles: the maps of every moving body rasterise the same ones)."""
    key = (lat, body.parts, pose)
    hit = _CELLS.get(key)
    if hit is None:
        hit = _CELLS[key] = tuple(_rasterised(lat, body, pose))
        while len(_CELLS) > _CELLS_KEPT:
            _CELLS.popitem(last=False)
    return hit


_CELLS: OrderedDict[tuple[Lattice, tuple[Part, ...], Pose2], tuple[Any, ...]] = OrderedDict()
_CELLS_KEPT = 512


def _rasterised(
    lat: Lattice, body: Body, pose: Pose2
) -> Iterator[tuple[Part, _Window, NDArray[np.bool_], NDArray[np.bool_]]]:
    h = lat.cell / 2
    for part in body.parts:
        box = part.box.placed(pose)
        iy0, iy1, ix0, ix1 = lat.window(box, lat.cell)
        if iy1 <= iy0 or ix1 <= ix0:
            continue
        x, y = lat.centres(iy0, iy1, ix0, ix1)
        cover = covered_cells(part.core_box.placed(pose), x, y, h)
        touch = touched_cells(box, x, y, h)
        touch.flags.writeable = cover.flags.writeable = False  # shared by the maps
        yield part, (iy0, iy1, ix0, ix1), touch, cover


def _same_placement(a: tuple[Body, Pose2], b: tuple[Body, Pose2]) -> bool:
    """Whether two placements ``(body, pose)`` of an obstacle put the same boxes in the same
    place (a chair lifted and set down where it stood)."""
    return a[0].parts == b[0].parts and a[1] == b[1]


def _holds(room: CSpaceMap, window: CSpaceMap) -> bool:
    """Whether map ``room`` holds the counts of map ``window`` (being built): a map of the
    whole room with the same kernels (body, cells, heights), up to the world's revision."""
    return (
        room.world is window.world
        and room.revision == window.world.revision
        and room.kernels is window.kernels
        and not room._window
    )


def stale(cmap: CSpaceMap) -> bool:
    """Whether the world changed in a way a local update of ``cmap`` cannot follow (an
    obstacle of a height range the map was not built for): the map must be built again."""
    heights = set(cmap.kernels.heights)
    changed = cmap.world.changed_since(cmap.revision)
    return any(
        (p.z_min, p.z_max) not in heights
        for n, b, _ in cmap.world.collision.bodies()
        if n in changed
        for p in b.parts
    )


def _merged_footprint(
    foot: list[tuple[int, int, int, int, NDArray[np.bool_]]],
) -> tuple[int, int, int, int, NDArray[np.bool_]]:
    """The window of cells that holds the boxes' windows ``foot`` and the union of their
    touched cells in it: ``(iy0, iy1, ix0, ix1, mask)``."""
    iy0, iy1 = min(f[0] for f in foot), max(f[1] for f in foot)
    ix0, ix1 = min(f[2] for f in foot), max(f[3] for f in foot)
    mask = np.zeros((iy1 - iy0, ix1 - ix0), bool)
    for a0, a1, b0, b1, t in foot:
        mask[a0 - iy0 : a1 - iy0, b0 - ix0 : b1 - ix0] |= t
    return iy0, iy1, ix0, ix1, mask
