"""Proofs on a configuration-space map: the possibly free components, the separation of two
poses (no collision-free motion joins them) and the bodies that enclose a region.

:func:`components` labels the *possibly free* states of a map (those where some pose of the cell
and bin might be free): two states in different components cannot be joined by any
collision-free motion, so a goal outside the start's component is proven unreachable.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.ndimage as ndi
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tamp_chairs.cspace.kernels import overlaps
from tamp_chairs.cspace.map import CSpaceMap
from tamp_chairs.geometry import Pose2

__all__ = [
    "LATTICE_LABELS",
    "LATTICE_MOVES",
    "POOLED_LABELS",
    "Pocket",
    "closed_off",
    "components",
    "enclosing",
    "lattice_apart",
    "lattice_components",
    "lattice_joined",
    "pockets",
    "ring_labels",
    "separating_pocket",
    "separation",
    "split",
]

_State = tuple[int, int, int]
#: The first window of :func:`split` reaches this far [m] round the two states' cells; each
#: next one reaches ``_GROWTH`` times farther.
_WINDOW_M = 1.0
_GROWTH = 3
#: A window of more than this part of the map's cells: the whole map is labelled instead.
_WHOLE = 0.3


def components(cmap: CSpaceMap) -> NDArray[np.integer[Any]]:
    """Labels of the possibly free states, ``(headings, ny, nx)``: states with different
    labels (or label 0, surely occupied) cannot be joined by a collision-free motion.

    Neighbours share a face (6 of them, headings wrapping round): the free poses form an
    open set (coal counts touching as collision), so a free motion can always be moved off
    the cells' edges and corners."""
    return cmap.derived("components", lambda: ring_labels(cmap.surely_covered() < 0.5))


#: The key of the whole map's labels by the lattice's moves (:meth:`CSpaceMap.derived`).
LATTICE_LABELS = "lattice-labels"
#: The neighbours of a state by the lattice's moves (:func:`ring_labels`' ``structure``).
LATTICE_MOVES = np.zeros((3, 3, 3), bool)
LATTICE_MOVES[1] = True
LATTICE_MOVES[0, 1, 1] = LATTICE_MOVES[2, 1, 1] = True


@dataclass
class Pocket:
    """A pocket: a component of a map's free states (by the lattice's moves) that is closed
    off, so that no lattice path leaves it.

    Attributes:
        rows, cols: the window of cells that holds it.
        states: its states in that window, ``(headings, rows, cols)``.
        fallback_failed: a fallback planner (exact checks) was asked for a motion between
            the pocket and the outside, and found none (set by the planner).
    """

    rows: slice
    cols: slice
    states: NDArray[np.bool_]
    fallback_failed: bool = False

    def holds(self, s: _State) -> bool:
        """Whether state ``s`` ``(heading, iy, ix)`` lies in the pocket."""
        iy, ix = s[1] - self.rows.start, s[2] - self.cols.start
        h, w = self.states.shape[1:]
        return 0 <= iy < h and 0 <= ix < w and bool(self.states[s[0], iy, ix])


def pockets(cmap: CSpaceMap) -> list[Pocket]:
    """The pockets of ``cmap``'s free states that :func:`closed_off` has found
    for the obstacles as they are now (kept with the map's arrangement; a list the searches
    add to)."""
    found: list[Pocket] = cmap.derived("pockets", list)
    return found


def separating_pocket(cmap: CSpaceMap, a: _State, b: _State) -> Pocket | None:
    """A pocket found before that holds one of states ``a`` and ``b`` and not the other
    (then no lattice path of this map joins them), else ``None``."""
    for pocket in pockets(cmap):
        if pocket.holds(a) != pocket.holds(b):
            return pocket
    return None


def lattice_components(cmap: CSpaceMap) -> NDArray[np.integer[Any]]:
    """Labels of the free states by the lattice's own moves (the 8 neighbouring cells at
    one heading, the neighbouring heading bins in one cell): a search between states of
    different labels cannot succeed on this map."""
    return cmap.derived(LATTICE_LABELS, lambda: ring_labels(cmap.free, LATTICE_MOVES))


#: The key of the labels of :func:`lattice_apart` (:meth:`CSpaceMap.derived`), and the side of
#: its blocks [cells].
POOLED_LABELS = "lattice-labels-pooled"
_POOL = 2


def lattice_apart(cmap: CSpaceMap, a: _State, b: _State, build: bool = True) -> bool:
    """Whether the free states ``a`` and ``b`` surely lie in different components of the
    lattice's moves, by the labels of a coarser lattice: its states are (heading bin, block of
    ``_POOL`` x ``_POOL`` cells), free where one of the block's cells is free at that bin.  A
    lattice move joins states of one block or of neighbouring blocks at one bin, or of one
    block at neighbouring bins, so every lattice path has its image there: states in blocks
    of different labels are not joined.  Those labels are of a quarter of the states, so
    they cost about a quarter of :func:`lattice_components`; they miss a split only where
    an obstacle thinner than a block separates free cells.  They are kept until the map
    changes; without ``build``, only labels kept already answer (``False`` without them)."""
    labels = cmap.fresh(POOLED_LABELS)
    if labels is None:
        if not build:
            return False
        labels = cmap.derived(
            POOLED_LABELS, lambda: ring_labels(_block_free(cmap.free), LATTICE_MOVES)
        )
    la, lb = (int(labels[s[0], s[1] // _POOL, s[2] // _POOL]) for s in (a, b))
    return la != lb


def _block_free(free: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``free`` ``(headings, ny, nx)`` over blocks of ``_POOL`` x ``_POOL`` cells: a block is
    free at a heading where one of its cells is (the last blocks may hold fewer cells)."""
    n_k, ny, nx = free.shape
    out = np.zeros((n_k, -(-ny // _POOL), -(-nx // _POOL)), bool)
    for dy in range(_POOL):
        for dx in range(_POOL):
            part = free[:, dy::_POOL, dx::_POOL]  # (one strided OR a cell: far faster than
            out[:, : part.shape[1], : part.shape[2]] |= part  # any() over a reshaped view)
    return out


def lattice_joined(cmap: CSpaceMap, a: _State, b: _State) -> bool:
    """Whether the free states ``a`` and ``b`` lie in one component of the lattice's moves
    (:func:`lattice_components`), decided on the smallest window round them that can."""
    return closed_off(cmap, a, b) is None


def closed_off(cmap: CSpaceMap, a: _State, b: _State) -> Pocket | None:
    """The pocket of the free states (by the lattice's moves) that holds one of the free
    states ``a`` and ``b`` and not the other, if there is one (kept in
    :func:`pockets`, and found there first); ``None`` when they are joined."""
    known = separating_pocket(cmap, a, b)
    if known is not None:
        return known
    found = split(cmap, a, b, lambda w: cmap.free[w], LATTICE_MOVES, LATTICE_LABELS)
    if found is None:
        return None
    pockets(cmap).append(found[2])
    return found[2]


def split(
    cmap: CSpaceMap,
    a: _State,
    b: _State,
    states: Callable[[tuple[slice, ...]], NDArray[np.bool_]],
    structure: NDArray[np.bool_] | None,
    key: str,
) -> tuple[str, NDArray[np.bool_], Pocket] | None:
    """Whether states ``a`` and ``b`` lie in different components of the states that
    ``states(window)`` gives (booleans over a window of the map, every heading) with the
    neighbours ``structure`` (:func:`ring_labels`): then the side that is closed off (``"a"``
    or ``"b"``; the smaller when both are), its cells ``(ny, nx)`` and its states; ``None``
    when they are joined, or when either is not one of those states.

    Labelled on a window of cells round the two first (``_WINDOW_M``, then ``_GROWTH`` times
    farther each time), the whole map last (its labels kept under ``key`` until the map
    changes, and used at once while they are): two states joined in a window are joined,
    and a component that reaches no inner edge of its window is all there is of it, so the
    answer is the whole map's."""
    lat = cmap.lattice
    ny, nx = lat.ny, lat.nx
    (y_lo, y_hi), (x_lo, x_hi) = sorted((a[1], b[1])), sorted((a[2], b[2]))
    reach = math.ceil(_WINDOW_M / lat.cell)
    while True:
        y0, y1 = max(0, y_lo - reach), min(ny, y_hi + reach + 1)
        x0, x1 = max(0, x_lo - reach), min(nx, x_hi + reach + 1)
        # the whole map's labels when they are at hand, or when the window would be a good
        # part of the map anyway (they are kept for the next question)
        whole = cmap.fresh(key) is not None or (y1 - y0) * (x1 - x0) > _WHOLE * ny * nx
        if whole:
            y0, y1, x0, x1 = 0, ny, 0, nx
            labels = cmap.derived(key, lambda: ring_labels(states((slice(None),) * 3), structure))
        else:
            labels = ring_labels(states((slice(None), slice(y0, y1), slice(x0, x1))), structure)
        la, lb = (int(labels[s[0], s[1] - y0, s[2] - x0]) for s in (a, b))
        if not la or not lb or la == lb:
            return None
        # labels that reach an inner edge of the window may go on outside it
        edges = [labels[:, 0] if y0 else None, labels[:, -1] if y1 < ny else None]
        edges += [labels[:, :, 0] if x0 else None, labels[:, :, -1] if x1 < nx else None]
        inner = [e.ravel() for e in edges if e is not None]
        open_ = np.unique(np.concatenate(inner)) if inner else np.zeros(0, np.int32)
        closed = [(side, n) for side, n in (("a", la), ("b", lb)) if whole or n not in open_]
        if closed:
            sides = []
            for side, n in closed:
                cells = np.zeros((ny, nx), bool)
                cells[y0:y1, x0:x1] = (labels == n).any(axis=0)
                sides.append((side, cells, n))
            if len(sides) == 2 and sides[0][1].sum() >= sides[1][1].sum():
                sides = sides[1:]  # the smaller side ("b" when they are as large)
            side, cells, n = sides[0]
            rows, cols = np.nonzero(cells)
            r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
            box = labels[:, r0 - y0 : r1 - y0, c0 - x0 : c1 - x0] == n
            return side, cells, Pocket(slice(int(r0), int(r1)), slice(int(c0), int(c1)), box)
        reach *= _GROWTH


def separation(
    cmap: CSpaceMap, a: Pose2, b: Pose2, states: bool = True
) -> tuple[str, NDArray[np.bool_]] | None:
    """Whether the map proves that no collision-free motion joins poses ``a`` and ``b``:
    then which side is closed off (``"a"`` or ``"b"``, the smaller) and its cells
    ``(ny, nx)``; ``None`` when it cannot.

    First the robot's disc: every body that holds a box round its origin covers, at any
    heading, the disc inscribed in that box, so the cells where that disc surely meets an
    obstacle split the floor in two dimensions (milliseconds); then, with ``states``, the
    possibly free states in three (:func:`components`: a labelling of windows of the map,
    up to the whole of it)."""
    lat = cmap.lattice
    cells = [lat.cell_of(p.x, p.y) for p in (a, b)]
    if not all(lat.inside(*c) for c in cells):
        return None
    labels = cmap.derived("disc-labels", lambda: _disc_labels(cmap))
    la, lb = int(labels[cells[0]]), int(labels[cells[1]])
    if la and lb and la != lb:
        sides = [labels == la, labels == lb]
        small = 0 if sides[0].sum() < sides[1].sum() else 1
        return "ab"[small], np.asarray(sides[small], bool)
    if not states:
        return None
    ka, kb = lat.heading_of(a.yaw), lat.heading_of(b.yaw)

    def possibly_free(w: tuple[slice, ...]) -> NDArray[np.bool_]:
        return np.asarray(cmap.surely_covered_in(w[1], w[2]) < 0.5)

    found = split(cmap, (ka, *cells[0]), (kb, *cells[1]), possibly_free, None, "components")
    return None if found is None else found[:2]


def _disc_labels(cmap: CSpaceMap) -> NDArray[np.int32]:
    """Labels of the cells where some pose may be free, by the disc test of
    :meth:`separation` (all 0 when the body has no box round its origin that meets every
    obstacle height)."""
    lat, heights = cmap.lattice, cmap.kernels.heights
    every = frozenset(range(len(heights)))
    radius = 0.0
    for p in cmap.body.parts:
        meets = {i for i, z in enumerate(heights) if overlaps(z, (p.z_min, p.z_max))}
        if meets != every:
            continue
        q = p.box.pose.inverse().transform([[0.0, 0.0]])[0]
        radius = max(radius, min(p.box.length / 2 - abs(q[0]), p.box.width / 2 - abs(q[1])))
    if radius <= 0:
        return np.zeros((lat.ny, lat.nx), np.int32)
    r = cmap.kernels.radius
    dist = ndi.distance_transform_edt(~cmap.solid_cells()) * lat.cell
    sure = dist[r : r + lat.ny, r : r + lat.nx] <= radius - lat.cell / math.sqrt(2)
    labels, _ = ndi.label(~sure)
    return np.asarray(labels, np.int32)


def enclosing(cmap: CSpaceMap, region: NDArray[np.bool_]) -> tuple[str, ...]:
    """The obstacles that close off the cells ``region`` ``(ny, nx)``: those whose footprint
    lies within reach of the body from the outer edge of the region (sorted names; an
    obstacle inside the region, such as a chair in an enclosure, is not named)."""
    filled = ndi.binary_fill_holes(region)
    reach = ndi.binary_dilation(filled, iterations=cmap.kernels.radius) & ~ndi.binary_erosion(
        filled, iterations=1
    )
    names = [
        name
        for name, (iy0, iy1, ix0, ix1, mask) in cmap.footprints().items()
        if np.any(reach[iy0:iy1, ix0:ix1] & mask)
    ]
    return tuple(sorted(names))


def ring_labels(
    states: NDArray[np.bool_], structure: NDArray[np.bool_] | None = None
) -> NDArray[np.integer[Any]]:
    """Connected-component labels of ``states`` ``(headings, ny, nx)`` with the neighbours of
    ``structure`` (:func:`scipy.ndimage.label`'s; default: the 6 that share a face), the last
    heading bin joined to the first; 0 where ``states`` is false.  The labels are of the
    smallest unsigned type that holds them (a map's labels are kept, and a 2.5 cm map of a
    large room has tens of millions of states)."""
    labels, n = ndi.label(states, structure=structure)
    dtype = np.uint8 if n < 255 else np.uint16 if n < 65535 else np.int32
    # the last heading bin neighbours the first: join the labels that meet there
    both = states[0] & states[-1]
    pairs = np.stack([labels[0][both], labels[-1][both]], axis=1)
    if not len(pairs):
        small: NDArray[np.integer[Any]] = labels.astype(dtype)
        return small
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n + 1, n + 1))
    _, roots = connected_components(graph, directed=False)
    lut = np.asarray(roots + 1, dtype)
    lut[0] = 0  # (label 0, the occupied states, joins nothing)
    out: NDArray[np.integer[Any]] = lut[labels]  # one gather instead of a mask and a select
    return out
