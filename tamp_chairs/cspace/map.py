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
boxes are grouped by height range; each group has its obstacle raster (the boxes of every
obstacle in its height range, counted per cell) and its kernel per heading bin (the cells the
box, swept over the cell and the bin, can reach).  A map is the sum over groups of the
correlations of raster and kernel: an integer count of the obstacle boxes that may touch the
body there.  The sum is linear in the rasters, so when one obstacle moves only the difference of
its rasters is correlated, over the window its old and new footprints reach.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar, cast

import numpy as np
import scipy.fft as sfft
import scipy.ndimage as ndi
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tamp_chairs.cspace.grid import Lattice, covered_cells, rect_covers, rect_touches, touched_cells
from tamp_chairs.geometry import Body, Part, Pose2, World

__all__ = ["BodyKernels", "CSpaceMap", "correlate_sum", "kernels_for", "obstacle_heights"]

FloatArray = NDArray[np.float32]
_Window = tuple[int, int, int, int]
T = TypeVar("T")
_CHUNK = 24  # heading bins per FFT batch (bounds the memory of a full build)
_WORKERS = 2  # threads of one FFT
_CACHED_FFT = 160 * 160  # FFT sizes (cells) whose kernel spectra are kept: local updates
_WINDOW_STEP = 16  # local update windows are rounded up to this many cells
_MAX_GROUPS = 3  # height groups of a body (see _merged)


@dataclass(frozen=True)
class _Group:
    """Body boxes that meet the obstacle height ranges ``meets`` (indices into the map's list
    of obstacle height ranges; ``core_meets`` for the possibly-free map), with their kernels
    per heading bin, flipped for correlation: the cells the boxes may touch (``touch``) and
    those they surely cover (``core``)."""

    meets: frozenset[int]
    core_meets: frozenset[int]
    touch: FloatArray
    core: FloatArray


def _merged(
    parts: dict[frozenset[int], list[Part]], most: int
) -> list[tuple[frozenset[int], frozenset[int], list[Part]]]:
    """The groups of boxes by the obstacle heights they meet, merged until at most ``most``
    remain (each FFT group costs a transform per heading bin): the pair whose union adds the
    fewest heights first.  A merged group meets the union of the heights in the conservative
    map (more obstacles: still a free state is free) and their intersection in the possibly-free
    one (fewer: still a surely occupied state is occupied)."""
    groups = [(m, m, list(ps)) for m, ps in sorted(parts.items(), key=lambda kv: sorted(kv[0]))]
    while len(groups) > most:
        best = None
        for i in range(len(groups)):
            for j in range(i + 1, len(groups)):
                added = len(groups[i][0] | groups[j][0]) - max(len(groups[i][0]), len(groups[j][0]))
                if best is None or added < best[0]:
                    best = (added, i, j)
        assert best is not None
        _, i, j = best
        a, b = groups[i], groups[j]
        merged = (a[0] | b[0], a[1] & b[1], a[2] + b[2])
        groups = [g for k, g in enumerate(groups) if k not in (i, j)] + [merged]
    return groups


def _overlaps(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether height ranges ``a`` and ``b`` [m] overlap or touch (coal counts touching)."""
    return a[0] <= b[1] and b[0] <= a[1]


class BodyKernels:
    """The kernels of ``body`` on ``lattice`` against obstacles of the height ranges
    ``heights`` [m]: the body boxes grouped by the ranges they meet, and per group and heading
    bin the cell offsets that the boxes can reach from a state (swept over the cell's square and
    the heading bin) and those they cover at every pose of it.

    Attributes:
        radius: the kernels' half-size in cells (they span ``2 * radius + 1`` cells).
        groups: the groups (boxes that meet no obstacle height are left out).
    """

    def __init__(
        self, body: Body, lattice: Lattice, heights: tuple[tuple[float, float], ...]
    ) -> None:
        self.lattice = lattice
        self.heights = heights
        h, dth = lattice.cell / 2, lattice.dtheta
        parts: dict[frozenset[int], list[Part]] = {}
        for p in body.parts:
            meets = frozenset(i for i, z in enumerate(heights) if _overlaps(z, (p.z_min, p.z_max)))
            if meets:
                parts.setdefault(meets, []).append(p)
        reach = max(float(np.max(np.linalg.norm(p.box.corners(), axis=1))) for p in body.parts)
        sweep = 2 * reach * math.sin(dth / 4)  # how far a point moves in half a bin of turn
        self.radius = math.ceil((reach + sweep + 2 * h) / lattice.cell) + 1
        r = self.radius
        offs = (np.arange(-r, r + 1) * lattice.cell).astype(np.float64)
        ox, oy = np.meshgrid(offs, offs)
        n_k = lattice.headings
        half_turn = n_k // 2 if n_k % 2 == 0 else None
        # a half turn maps every box point p to -p: the kernels of the second half of the bins
        # are those of the first, reflected (exactly, so their spectra follow, see spectra())
        theta = (np.arange(half_turn or n_k) * dth)[:, None, None]
        self._half_turn = half_turn
        groups = []
        for touch_meets, core_meets, ps in _merged(parts, _MAX_GROUPS):
            touch = np.zeros((len(theta), 2 * r + 1, 2 * r + 1), bool)
            core = np.zeros_like(touch)
            for p in ps:
                rho = float(np.max(np.linalg.norm(p.box.corners(), axis=1)))
                rot = 2 * rho * math.sin(dth / 4)  # a point's motion in half a bin of turn
                q = p.box.pose
                cx = np.cos(theta) * q.x - np.sin(theta) * q.y
                cy = np.sin(theta) * q.x + np.cos(theta) * q.y
                a, b = p.box.length / 2, p.box.width / 2
                touch |= rect_touches(cx, cy, theta + q.yaw, a + rot, b + rot, ox, oy, 2 * h)
                shrink = rot + h * math.sqrt(2)
                core |= rect_covers(cx, cy, theta + q.yaw, a - shrink, b - shrink, ox, oy, h)
            if half_turn is not None:
                touch = np.concatenate([touch, touch[:, ::-1, ::-1]])
                core = np.concatenate([core, core[:, ::-1, ::-1]])
            groups.append(
                _Group(
                    touch_meets,
                    core_meets,
                    touch[:, ::-1, ::-1].astype(np.float32),
                    core[:, ::-1, ::-1].astype(np.float32),
                )
            )
        self.groups: tuple[_Group, ...] = tuple(groups)
        self._spectra: dict[tuple[str, tuple[int, int]], list[NDArray[np.complex64]]] = {}

    def spectra(
        self, which: str, shape: tuple[int, int], keep: bool
    ) -> list[NDArray[np.complex64]]:
        """The kernels ``which`` ("touch" or "core") of every group, transformed for FFT size
        ``shape``; kept if ``keep`` (the local updates use a few small sizes again and again).

        Only the first half of the heading bins is transformed: the kernel of bin ``k + n/2``
        is that of ``k`` reflected through the centre, whose transform is the conjugate times
        a phase."""
        key = (which, shape)
        hit = self._spectra.get(key)
        if hit is not None:
            return hit
        out = []
        half = self._half_turn
        for g in self.groups:
            kernels = getattr(g, which)
            if half is None:
                out.append(sfft.rfft2(kernels, s=shape, workers=_WORKERS))
                continue
            first = sfft.rfft2(kernels[:half], s=shape, workers=_WORKERS)
            # a[n] -> a[2r - n] on each axis: conj(A[f]) * exp(-2 pi i f 2r / N)
            span = 2 * self.radius
            fy = np.fft.fftfreq(shape[0])[:, None]
            fx = np.fft.rfftfreq(shape[1])[None, :]
            phase = np.exp(-2j * np.pi * span * (fy + fx)).astype(np.complex64)
            out.append(np.concatenate([first, np.conj(first) * phase[None]]))
        if keep:
            self._spectra[key] = out
        return out


def _fast_shape(rows: int, cols: int) -> tuple[int, int]:
    return sfft.next_fast_len(rows, real=True), sfft.next_fast_len(cols, real=True)


def correlate_sum(
    rasters: list[NDArray[np.float32]], kernels: BodyKernels, which: str
) -> FloatArray:
    """The sum over groups of each padded raster (``(rows + 2r, cols + 2r)``) correlated with
    its group's kernels ``which``: the count per state ``(headings, rows, cols)``, rounded."""
    r = kernels.radius
    rows, cols = rasters[0].shape
    shape = _fast_shape(rows, cols)
    spectra_r = [sfft.rfft2(raster, s=shape, workers=_WORKERS) for raster in rasters]
    small = shape[0] * shape[1] <= _CACHED_FFT
    n = kernels.lattice.headings
    out = np.empty((n, rows - 2 * r, cols - 2 * r), np.float32)
    kspecs = kernels.spectra(which, shape, keep=small)
    for k0 in range(0, n, _CHUNK):
        total: NDArray[np.complex64] | None = None
        for kspec, spec in zip(kspecs, spectra_r, strict=True):
            term = kspec[k0 : k0 + _CHUNK] * spec[None]
            total = term if total is None else total + term
        assert total is not None
        full = sfft.irfft2(total, s=shape, workers=_WORKERS)
        out[k0 : k0 + _CHUNK] = full[:, 2 * r : rows, 2 * r : cols]
    return np.rint(out)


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
        self._clearance: tuple[int, NDArray[np.float64]] | None = None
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
            cover = covered_cells(box, x, y, h)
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
        self._clearance = None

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
        possible = self._sure < 0.5
        labels, n = ndi.label(possible)
        # the last heading bin neighbours the first: join the labels that meet there
        both = possible[0] & possible[-1]
        pairs = np.stack([labels[0][both], labels[-1][both]], axis=1)
        if len(pairs):
            graph = coo_matrix(
                (np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n + 1, n + 1)
            )
            _, roots = connected_components(graph, directed=False)
            labels = np.where(labels > 0, roots[labels] + 1, 0).astype(np.int32)
        out = np.asarray(labels, np.int32)
        self._labels = (self.revision, out)
        return out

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
                i for i, z in enumerate(self.kernels.heights) if _overlaps(z, (p.z_min, p.z_max))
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


def _rounded(lo: int, hi: int, n: int) -> tuple[int, int]:
    """``lo:hi`` grown to a multiple of ``_WINDOW_STEP`` cells within ``0:n`` (few window sizes,
    so few kernel transforms to keep)."""
    size = min(n, -(-(hi - lo) // _WINDOW_STEP) * _WINDOW_STEP)
    lo = max(0, min(lo, n - size))
    return lo, lo + size


def obstacle_heights(world: World) -> tuple[tuple[float, float], ...]:
    """The distinct height ranges [m] of the obstacle boxes of ``world``, sorted."""
    return tuple(
        sorted({(p.z_min, p.z_max) for _, b, _ in world.collision.bodies() for p in b.parts})
    )


_KERNELS: OrderedDict[Any, BodyKernels] = OrderedDict()
_KERNELS_KEPT = 16


def kernels_for(
    body: Body, lattice: Lattice, heights: tuple[tuple[float, float], ...]
) -> BodyKernels:
    """The kernels of ``body`` (kept for the last few bodies: the same robot in room after
    room of an experiment)."""
    key = (body.parts, lattice, heights)
    kernels = _KERNELS.get(key)
    if kernels is None:
        kernels = _KERNELS[key] = BodyKernels(body, lattice, heights)
        while len(_KERNELS) > _KERNELS_KEPT:
            _KERNELS.popitem(last=False)
    _KERNELS.move_to_end(key)
    return kernels
