"""The kernels of a moving body on a lattice and the FFT correlation that turns obstacle
rasters into state counts (see :mod:`tamp_chairs.cspace.map`).

The body's boxes are grouped by the obstacle height ranges they meet (at most ``_MAX_GROUPS``
groups, merged conservatively); per group and heading bin a kernel holds the cell offsets the
boxes can reach from a state, swept over the cell's square and the heading bin (``touch``), and
those they cover at every pose of it (``core``).  The bins of the second half-turn are the
first half's kernels reflected, and their spectra follow from the first half's.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.fft as sfft
from numpy.typing import NDArray

from tamp_chairs.cspace.grid import Lattice, rect_covers, rect_touches
from tamp_chairs.geometry import Body, Part, World

__all__ = ["BodyKernels", "correlate_sum", "kernels_for", "obstacle_heights", "overlaps"]

FloatArray = NDArray[np.float32]
_CHUNK_CELLS = 24 * 256 * 256  # transform cells per FFT batch (bounds a full build's memory)
_WORKERS = 2  # threads of one FFT
_ONE_WORKER = 512 * 512  # a single 2-D transform of fewer cells runs in one thread (the
# threads' hand-offs cost more than they save there: 2-4x slower for a local update's raster)
_CACHED_FFT = 160 * 160  # FFT sizes (cells) whose kernel spectra are kept: local updates
_MAX_GROUPS = 3  # height groups of a body (see _merged)
_FULL_STEP = 8  # the transform sizes of a change are rounded up to this many cells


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


def overlaps(a: tuple[float, float], b: tuple[float, float]) -> bool:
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
            meets = frozenset(i for i, z in enumerate(heights) if overlaps(z, (p.z_min, p.z_max)))
            if meets:
                parts.setdefault(meets, []).append(p)
        reach = body.reach
        sweep = 2 * reach * math.sin(dth / 4)  # how far a point moves in half a bin of turn
        self.radius = math.ceil((reach + sweep + 2 * h) / lattice.cell) + 1
        r = self.radius
        offs = (np.arange(-r, r + 1) * lattice.cell).astype(np.float64)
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
                # each bin's cells within reach of the box (the squares it touches lie there)
                at, ox, oy = _near(offs, cx, cy, math.hypot(a + rot, b + rot) + 3 * h)
                touch[at] |= rect_touches(cx, cy, theta + q.yaw, a + rot, b + rot, ox, oy, 2 * h)
                shrink = rot + h * math.sqrt(2)
                core[at] |= rect_covers(cx, cy, theta + q.yaw, a - shrink, b - shrink, ox, oy, h)
            groups.append(
                _Group(touch_meets, core_meets, _flipped(touch, n_k), _flipped(core, n_k))
            )
        self.groups: tuple[_Group, ...] = tuple(groups)
        self._spectra: dict[tuple[str, tuple[int, int]], _Spectra] = {}

    def spectra(self, which: str, shape: tuple[int, int], keep: bool) -> _Spectra:
        """The kernels ``which`` ("touch" or "core") of every group, to be transformed for FFT
        size ``shape``; transformed at once and kept if ``keep`` (the local updates use a few
        small sizes again and again), else a batch of bins at a time as they are read (the
        transforms of a whole room's bins would fill memory that is read once).

        Only the first half of the heading bins is transformed: the kernel of bin ``k + n/2``
        is that of ``k`` reflected through the centre, whose transform is the conjugate times
        a phase (applied by :func:`correlate_sum`, once per bin for all groups)."""
        key = (which, shape)
        hit = self._spectra.get(key)
        if hit is not None:
            return hit
        half = self._half_turn
        phase = None
        if half is not None:
            # a[n] -> a[2r - n] on each axis: conj(A[f]) * exp(-2 pi i f 2r / N)
            span = 2 * self.radius
            fy = np.fft.fftfreq(shape[0])[:, None]
            fx = np.fft.rfftfreq(shape[1])[None, :]
            phase = np.exp(-2j * np.pi * span * (fy + fx)).astype(np.complex64)
        kernels = [getattr(g, which)[:half] for g in self.groups]
        out = _Spectra(kernels, shape, half, phase)
        if keep:
            out.keep()
            self._spectra[key] = out
        return out


def _flipped(kernels: NDArray[np.bool_], bins: int) -> FloatArray:
    """The kernels of ``bins`` heading bins, flipped for correlation, from ``kernels``: those
    of every bin, or of the first half-turn (the second's are those reflected)."""
    out = np.empty((bins, *kernels.shape[1:]), np.float32)
    first = len(kernels)
    out[:first] = kernels[:, ::-1, ::-1]
    if first < bins:
        out[first:] = kernels  # (a reflected kernel, flipped: the kernel itself)
    return out


def _near(
    offs: NDArray[np.float64], cx: NDArray[np.float64], cy: NDArray[np.float64], reach: float
) -> tuple[tuple[NDArray[np.intp], ...], NDArray[np.float64], NDArray[np.float64]]:
    """Per heading bin (the first axis of ``cx``, ``cy``: a box centre [m]), the square of
    kernel cells (offsets ``offs`` [m] a side) within ``reach`` [m] of the centre: the index
    of those cells into a ``(bins, len(offs), len(offs))`` kernel, and their offsets ``x``,
    ``y`` [m] (a box's kernel cells are computed there alone, not over the whole kernel)."""
    cell, n = float(offs[1] - offs[0]), len(offs)
    side = min(n, 2 * math.ceil(reach / cell) + 3)
    lo = np.arange(side)

    def first(c: NDArray[np.float64]) -> NDArray[np.intp]:
        mid = np.rint((c.reshape(-1) - offs[0]) / cell).astype(np.intp)
        return np.asarray(np.clip(mid - side // 2, 0, n - side), np.intp)

    ix = first(cx)[:, None, None] + lo[None, None, :]
    iy = first(cy)[:, None, None] + lo[None, :, None]
    bins = np.arange(len(ix))[:, None, None]
    return (bins, iy, ix), offs[ix], offs[iy]


class _Spectra:
    """The kernels of every group for one FFT size, transformed as they are read: of the
    heading bins ``0..half`` (all of them when ``half`` is ``None``); bin ``k + half`` is the
    conjugate of bin ``k`` times ``phase``."""

    def __init__(
        self,
        kernels: list[FloatArray],
        shape: tuple[int, int],
        half: int | None,
        phase: NDArray[np.complex64] | None,
    ) -> None:
        self._kernels = kernels
        self.shape = shape
        self.half = half
        self.phase = phase
        self.first = len(kernels[0])  # the bins transformed (the first half's, or all)
        self._kept: list[NDArray[np.complex64]] | None = None

    def keep(self) -> None:
        """Transform every bin now and keep them."""
        self._kept = [self._transformed(k) for k in self._kernels]

    def bins(self, group: int, a0: int, a1: int) -> NDArray[np.complex64]:
        """The transformed kernels of group ``group``, bins ``a0..a1`` of the first half
        (unless kept, in a work array of the group's that the next call reuses)."""
        if self._kept is not None:
            return self._kept[group][a0:a1]
        return self._transformed(self._kernels[group][a0:a1], f"kernels {group}")

    def _transformed(self, kernels: FloatArray, work: str | None = None) -> NDArray[np.complex64]:
        """The kernels are small: each is transformed along its rows, then along the columns
        of the padded size (the padding rows of the first pass would be zeros), in place in
        the work array ``work`` if given."""
        rows = sfft.rfft(kernels, n=self.shape[1], axis=-1, workers=_WORKERS)
        if work is None:
            return np.asarray(sfft.fft(rows, n=self.shape[0], axis=-2, workers=_WORKERS))
        padded = _work(work, (len(rows), self.shape[0], rows.shape[2]))
        m = rows.shape[1]
        padded[:, :m] = rows
        padded[:, m:] = 0
        return np.asarray(sfft.fft(padded, axis=-2, workers=_WORKERS, overwrite_x=True))


_WORK = threading.local()


def _work(slot: str, shape: tuple[int, ...]) -> NDArray[np.complex64]:
    """A complex work array of ``shape`` (its values undefined), the same memory on every call for
    ``slot`` in this thread: fresh memory for the large transforms of every map build costs
    the system the zeroing and mapping of its pages each time."""
    pool: dict[str, NDArray[np.complex64]] = _WORK.__dict__
    size = math.prod(shape)
    buf = pool.get(slot)
    if buf is None or buf.size < size:
        buf = pool[slot] = np.empty(size, np.complex64)
    return buf[:size].reshape(shape)


def _fast_shape(rows: int, cols: int) -> tuple[int, int]:
    return sfft.next_fast_len(rows, real=True), sfft.next_fast_len(cols, real=True)


def correlate_sum(
    rasters: list[NDArray[np.float32]], kernels: BodyKernels, which: str, full: bool = False
) -> FloatArray:
    """The sum over groups of each raster correlated with its group's kernels ``which``, the
    count per state, rounded: of the states the padded rasters (``(rows + 2r, cols + 2r)``)
    wholly hold, ``(headings, rows, cols)``; or with ``full``, of every state a cell of the
    rasters reaches (``(headings, rows + 2r, cols + 2r)``: the change of the counts when the
    rasters are a change, zero round them, which needs no padding).  A raster of zeros adds
    nothing and costs nothing.

    The bins go in batches (of at most ``_CHUNK_CELLS`` transform cells), each batch of the
    first half with its mirrored batch of the second: the kernels' transforms serve both."""
    r = kernels.radius
    rows, cols = rasters[0].shape
    if full:  # the transform only needs to hold the linear correlation: sizes rounded for reuse
        out_rows, out_cols, offset = rows + 2 * r, cols + 2 * r, 0
        shape = _fast_shape(
            -(-out_rows // _FULL_STEP) * _FULL_STEP, -(-out_cols // _FULL_STEP) * _FULL_STEP
        )
    else:
        out_rows, out_cols, offset = rows - 2 * r, cols - 2 * r, 2 * r
        shape = _fast_shape(rows, cols)
    n = kernels.lattice.headings
    used = [g for g, raster in enumerate(rasters) if raster.any()]
    if not used:
        return np.zeros((n, out_rows, out_cols), np.float32)
    out = np.empty((n, out_rows, out_cols), np.float32)  # (every bin is written below)
    workers = 1 if shape[0] * shape[1] < _ONE_WORKER else _WORKERS
    spectra_r = {g: sfft.rfft2(rasters[g], s=shape, workers=workers) for g in used}
    kspecs = kernels.spectra(which, shape, keep=shape[0] * shape[1] <= _CACHED_FFT)
    # a mirrored bin's term is conj(K) * S = conj(K * conj(S)): one conjugate of the sum
    conj_r = {g: np.conj(spectra_r[g]) for g in used} if kspecs.half is not None else {}
    chunk = max(1, _CHUNK_CELLS // (shape[0] * shape[1]))  # a small change: all bins at once
    rows_out = slice(offset, offset + out_rows)
    cols_out = slice(offset, offset + out_cols)
    for a0 in range(0, kspecs.first, chunk):
        a1 = min(a0 + chunk, kspecs.first)
        ks = {g: kspecs.bins(g, a0, a1) for g in used}
        for spectra, k0 in ((spectra_r, a0), (conj_r, a0 + (kspecs.half or 0))):
            if not spectra:
                continue
            total = np.multiply(
                ks[used[0]], spectra[used[0]], out=_work("total", ks[used[0]].shape)
            )
            buf = _work("term", total.shape) if len(used) > 1 else total
            for g in used[1:]:
                np.multiply(ks[g], spectra[g], out=buf)
                total += buf
            if spectra is conj_r and kspecs.phase is not None:
                np.conj(total, out=total)
                total *= kspecs.phase
            res = sfft.irfft2(total, s=shape, workers=_WORKERS, overwrite_x=True)
            out[k0 : k0 + a1 - a0] = res[:, rows_out, cols_out]
    return np.rint(out, out=out)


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
    room of an experiment; they depend on the lattice's cell and headings alone, so the maps
    of a window of a room share them with the room's)."""
    key = (body.parts, lattice.cell, lattice.headings, heights)
    kernels = _KERNELS.get(key)
    if kernels is None:
        kernels = _KERNELS[key] = BodyKernels(body, lattice, heights)
        while len(_KERNELS) > _KERNELS_KEPT:
            _KERNELS.popitem(last=False)
    _KERNELS.move_to_end(key)
    return kernels
