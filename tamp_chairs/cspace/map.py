"""The configuration-space map of one moving body in a room: which states ``(heading, y, x)``
of the lattice are free, built with FFT correlations of obstacle rasters and body kernels, and
updated locally when an obstacle moves.

Two maps in one, with opposite guarantees:

- :attr:`CSpaceMap.free` is *conservative*: a free state is free. Every pose whose position
  lies in the cell's square and whose heading lies in the bin keeps the body off every
  obstacle.  So a path that moves between 8-neighbouring free cells at one heading, or turns
  between neighbouring bins in one cell, is collision-free.  The planners plan on it.
- :meth:`CSpaceMap.components` labels the *possibly free* states (those where some pose of
  the cell and bin might be free).  Two states in different components cannot be joined by any
  collision-free motion, so a goal outside the start's component is proven unreachable.

Heights are kept as the coal bodies keep them: a body box and an obstacle box can only meet when
their height ranges overlap (a seat passes under a table top, a robot base does not).  The body
boxes are grouped by the obstacle heights they meet (:mod:`tamp_chairs.cspace.kernels`); each
group has its obstacle raster (the boxes of every obstacle of those heights, counted per cell)
and its kernel per heading bin.  A map is the sum over groups of the correlations of raster and
kernel: a count of the obstacle boxes that may touch the body there.  When an obstacle moves,
its boxes leave and enter the rasters, and only the states within a kernel's reach of its old
and new footprints are correlated again.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TypeVar, cast

import numpy as np
import scipy.ndimage as ndi
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tamp_chairs.cspace.grid import Lattice, covered_cells, touched_cells
from tamp_chairs.cspace.kernels import (
    FloatArray,
    correlate_sum,
    kernels_for,
    obstacle_heights,
    overlaps,
)
from tamp_chairs.geometry import Body, Pose2, World

__all__ = ["CSpaceMap"]

_Window = tuple[int, int, int, int]
T = TypeVar("T")
_WINDOW_STEP = 16  # local update windows are rounded up to this many cells


class CSpaceMap:
    """Where ``body`` can be in ``world``, on ``lattice`` (see the module docstring).

    The map follows the world: :meth:`sync` reads the obstacles that changed since the last
    call (``World.revision``) and recomputes only the windows their old and new footprints
    reach.  Get maps through :func:`tamp_chairs.cspace.map_for`, which keeps one map per body
    and world.

    Attributes:
        body: the moving body.
        lattice: the cells and heading bins.
        revision: the world revision the map reflects.
        free: the conservative map, ``(headings, ny, nx)`` booleans (read only).
        build_s: how long the full build took [s]; ``updates`` how many local updates were
            made, ``update_s`` their time [s] and ``update_states`` how many states they
            recomputed, in all.
    """

    def __init__(self, world: World, body: Body, lattice: Lattice) -> None:
        t0 = time.perf_counter()
        self.world = world
        self.body = body
        self.lattice = lattice
        self.kernels = kernels_for(body, lattice, obstacle_heights(world))
        r = self.kernels.radius
        shape = (lattice.ny + 2 * r, lattice.nx + 2 * r)
        groups = self.kernels.groups
        self._touch = [np.ones(shape, np.float32) for _ in groups]
        self._cover = [np.ones(shape, np.float32) for _ in groups]
        for raster in (*self._touch, *self._cover):
            raster[r : r + lattice.ny, r : r + lattice.nx] = 0.0  # outside the room: occupied
        self._placed: dict[str, tuple[Body, Pose2]] = {}
        self._footprints: dict[str, tuple[int, int, int, int, NDArray[np.bool_]]] = {}
        for name, obstacle, pose in world.collision.bodies():
            self._raster(name, obstacle, pose, 1.0)
        self.revision = world.revision
        self._count = correlate_sum(self._touch, self.kernels, "touch")
        self.free = self._count < 0.5
        self._sure: FloatArray | None = None
        self._labels: tuple[int, NDArray[np.int32]] | None = None
        self._derived: dict[str, tuple[int, object]] = {}
        self.updates = 0
        self.update_s = 0.0
        self.update_states = 0
        self.build_s = time.perf_counter() - t0

    # -- rasters -----------------------------------------------------------------------------
    def _raster(self, name: str, body: Body, pose: Pose2, sign: float) -> _Window | None:
        """Add (``sign`` 1) or remove (-1) obstacle ``name``'s boxes to the rasters of the
        groups whose heights they meet; the window they changed (padded rows and columns)."""
        lat, r, h = self.lattice, self.kernels.radius, self.lattice.cell / 2
        heights = self.kernels.heights
        if sign > 0:
            self._placed[name] = (body, pose)
        foot: list[tuple[int, int, int, int, NDArray[np.bool_]]] = []
        for part in body.parts:
            box = part.box.placed(pose)
            iy0, iy1, ix0, ix1 = lat.window(box, lat.cell)
            if iy1 <= iy0 or ix1 <= ix0:
                continue
            x, y = lat.centres(iy0, iy1, ix0, ix1)
            touch = touched_cells(box, x, y, h)
            cover = covered_cells(part.core_box.placed(pose), x, y, h)
            foot.append((iy0, iy1, ix0, ix1, touch))
            z = heights.index((part.z_min, part.z_max))
            rows, cols = slice(iy0 + r, iy1 + r), slice(ix0 + r, ix1 + r)
            for g, group in enumerate(self.kernels.groups):
                if z in group.meets:
                    self._touch[g][rows, cols] += sign * touch
                if z in group.core_meets:
                    self._cover[g][rows, cols] += sign * cover
        if not foot:
            return None
        iy0, iy1 = min(f[0] for f in foot), max(f[1] for f in foot)
        ix0, ix1 = min(f[2] for f in foot), max(f[3] for f in foot)
        if sign > 0:
            mask = np.zeros((iy1 - iy0, ix1 - ix0), bool)
            for a0, a1, b0, b1, t in foot:
                mask[a0 - iy0 : a1 - iy0, b0 - ix0 : b1 - ix0] |= t
            self._footprints[name] = (iy0, iy1, ix0, ix1, mask)
        return iy0 + r, iy1 + r, ix0 + r, ix1 + r

    # -- following the world -----------------------------------------------------------------
    def stale(self) -> bool:
        """Whether the world changed in a way a local update cannot follow (an obstacle of a
        height range the map was not built for): the map must be built again."""
        heights = set(self.kernels.heights)
        changed = self.world.changed_since(self.revision)
        return any(
            (p.z_min, p.z_max) not in heights
            for n, b, _ in self.world.collision.bodies()
            if n in changed
            for p in b.parts
        )

    def sync(self) -> None:
        """Bring the map up to the world's revision: every obstacle that changed since is taken
        out where it was and put in where it is, and only the states its footprints reach are
        recomputed (:meth:`stale` says when that cannot be done)."""
        if self.revision == self.world.revision:
            return
        t0 = time.perf_counter()
        changed = self.world.changed_since(self.revision)
        now = {n: (b, p) for n, b, p in self.world.collision.bodies() if n in changed}
        windows = []
        for name in sorted(changed):
            old = self._placed.pop(name, None)
            self._footprints.pop(name, None)
            if old is not None:
                windows.append(self._raster(name, old[0], old[1], -1.0))
            if name in now:
                windows.append(self._raster(name, *now[name], 1.0))
        for win in windows:
            if win is not None:
                self._update(win)
        self.revision = self.world.revision
        self.update_s += time.perf_counter() - t0

    def _update(self, win: _Window) -> None:
        """Recompute the counts that padded raster window ``win`` reaches, from the rasters
        (so nothing drifts however many updates)."""
        lat, r = self.lattice, self.kernels.radius
        a0, a1, b0, b1 = win
        c0, c1 = _rounded(a0 - 2 * r, a1, lat.ny)
        d0, d1 = _rounded(b0 - 2 * r, b1, lat.nx)
        rows, cols = slice(c0, c1 + 2 * r), slice(d0, d1 + 2 * r)
        self._count[:, c0:c1, d0:d1] = correlate_sum(
            [t[rows, cols] for t in self._touch], self.kernels, "touch"
        )
        if self._sure is not None:
            self._sure[:, c0:c1, d0:d1] = correlate_sum(
                [c[rows, cols] for c in self._cover], self.kernels, "core"
            )
        self.free[:, c0:c1, d0:d1] = self._count[:, c0:c1, d0:d1] < 0.5
        self.updates += 1
        self.update_states += lat.headings * (c1 - c0) * (d1 - d0)
        self._labels = None

    # -- queries -----------------------------------------------------------------------------
    def derived(self, key: str, build: Callable[[], T]) -> T:
        """``build()``, kept until the map changes (for what the searches derive from it)."""
        self.sync()
        hit = self._derived.get(key)
        if hit is None or hit[0] != self.revision:
            hit = self._derived[key] = (self.revision, build())
        return cast(T, hit[1])

    def is_free(self, k: int, iy: int, ix: int) -> bool:
        """Whether state ``(k, iy, ix)`` is on the lattice and free (conservative)."""
        return self.lattice.inside(iy, ix) and bool(self.free[k % self.lattice.headings, iy, ix])

    def pose_free(self, pose: Pose2) -> bool:
        """Whether the map proves the body free at ``pose`` (its state is free: then every
        pose of that cell and heading bin is); ``False`` says nothing."""
        self.sync()
        return self.is_free(*self.lattice.state_of(pose))

    def components(self) -> NDArray[np.int32]:
        """Labels of the possibly free states, ``(headings, ny, nx)``: states with different
        labels (or label 0, surely occupied) cannot be joined by a collision-free motion.

        Neighbours share a face (6 of them, headings wrapping round): the free poses form an
        open set (coal counts touching as collision), so a free motion can always be moved off
        the cells' edges and corners."""
        self.sync()
        if self._labels is not None and self._labels[0] == self.revision:
            return self._labels[1]
        if self._sure is None:
            self._sure = correlate_sum(self._cover, self.kernels, "core")
        out = ring_labels(self._sure < 0.5)
        self._labels = (self.revision, out)
        return out

    def lattice_components(self) -> NDArray[np.int32]:
        """Labels of the free states by the lattice's own moves (the 8 neighbouring cells at
        one heading, the neighbouring heading bins in one cell): a search between states of
        different labels cannot succeed on this map."""
        structure = np.zeros((3, 3, 3), bool)
        structure[1] = True
        structure[0, 1, 1] = structure[2, 1, 1] = True
        return self.derived("lattice-labels", lambda: ring_labels(self.free, structure))

    def separation(self, a: Pose2, b: Pose2) -> tuple[str, NDArray[np.bool_]] | None:
        """Whether the map proves that no collision-free motion joins poses ``a`` and ``b``:
        then which side is closed off (``"a"`` or ``"b"``, the smaller) and its cells
        ``(ny, nx)``; ``None`` when it cannot.

        First the robot's disc: every body that holds a box round its origin covers, at any
        heading, the disc inscribed in that box, so the cells where that disc surely meets an
        obstacle split the floor in two dimensions (milliseconds); then the possibly free
        states in three (:meth:`components`)."""
        lat = self.lattice
        cells = [lat.cell_of(p.x, p.y) for p in (a, b)]
        if not all(lat.inside(*c) for c in cells):
            return None
        for labels in (self.derived("disc-labels", self._disc_labels), None):
            if labels is None:
                states = self.components()
                ka, kb = lat.heading_of(a.yaw), lat.heading_of(b.yaw)
                la, lb = int(states[(ka, *cells[0])]), int(states[(kb, *cells[1])])
                if la and lb and la != lb:
                    sides = [(states == la).any(axis=0), (states == lb).any(axis=0)]
                    break
                return None
            la, lb = int(labels[cells[0]]), int(labels[cells[1]])
            if la and lb and la != lb:
                sides = [labels == la, labels == lb]
                break
        small = 0 if sides[0].sum() < sides[1].sum() else 1
        return "ab"[small], np.asarray(sides[small], bool)

    def _disc_labels(self) -> NDArray[np.int32]:
        """Labels of the cells where some pose may be free, by the disc test of
        :meth:`separation` (all 0 when the body has no box round its origin that meets every
        obstacle height)."""
        lat, r = self.lattice, self.kernels.radius
        every = frozenset(range(len(self.kernels.heights)))
        radius = 0.0
        for p in self.body.parts:
            meets = {
                i for i, z in enumerate(self.kernels.heights) if overlaps(z, (p.z_min, p.z_max))
            }
            if meets != every:
                continue
            q = p.box.pose.inverse().transform([[0.0, 0.0]])[0]
            radius = max(radius, min(p.box.length / 2 - abs(q[0]), p.box.width / 2 - abs(q[1])))
        if radius <= 0:
            return np.zeros((lat.ny, lat.nx), np.int32)
        solid = np.any([c > 0.5 for c in self._cover], axis=0)  # cells inside an obstacle
        dist = ndi.distance_transform_edt(~solid) * lat.cell
        sure = dist[r : r + lat.ny, r : r + lat.nx] <= radius - lat.cell / math.sqrt(2)
        labels, _ = ndi.label(~sure)
        return np.asarray(labels, np.int32)

    def enclosing(self, region: NDArray[np.bool_]) -> tuple[str, ...]:
        """The obstacles that close off the cells ``region`` ``(ny, nx)``: those whose footprint
        lies within reach of the body from the outer edge of the region (sorted names; an
        obstacle inside the region, such as a chair in an enclosure, is not named)."""
        filled = ndi.binary_fill_holes(region)
        reach = ndi.binary_dilation(filled, iterations=self.kernels.radius) & ~ndi.binary_erosion(
            filled, iterations=1
        )
        names = [
            name
            for name, (iy0, iy1, ix0, ix1, mask) in self._footprints.items()
            if np.any(reach[iy0:iy1, ix0:ix1] & mask)
        ]
        return tuple(sorted(names))


def ring_labels(
    states: NDArray[np.bool_], structure: NDArray[np.bool_] | None = None
) -> NDArray[np.int32]:
    """Connected-component labels of ``states`` ``(headings, ny, nx)`` with the neighbours of
    ``structure`` (:func:`scipy.ndimage.label`'s; default: the 6 that share a face), the last
    heading bin joined to the first; 0 where ``states`` is false."""
    labels, n = ndi.label(states, structure=structure)
    # the last heading bin neighbours the first: join the labels that meet there
    both = states[0] & states[-1]
    pairs = np.stack([labels[0][both], labels[-1][both]], axis=1)
    if len(pairs):
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n + 1, n + 1))
        _, roots = connected_components(graph, directed=False)
        labels = np.where(labels > 0, roots[labels] + 1, 0)
    return np.asarray(labels, np.int32)


def _rounded(lo: int, hi: int, n: int) -> tuple[int, int]:
    """``lo:hi`` grown to a multiple of ``_WINDOW_STEP`` cells within ``0:n`` (few window sizes,
    so few kernel transforms to keep)."""
    size = min(n, -(-(hi - lo) // _WINDOW_STEP) * _WINDOW_STEP)
    lo = max(0, min(lo, n - size))
    return lo, lo + size
