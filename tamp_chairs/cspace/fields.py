"""The costs of lattice moves on a configuration-space map and the cost-to-go fields they
give, with what the searches derive from a map (penalties, the field's graph, byte copies),
each kept by the map and updated locally as the map is (see :meth:`CSpaceMap.derived`).

A move costs its length [m] times ``1 + clearance_weight * penalty``, where the penalty grows
from 0 to 1 as the cell nears the edge of the free space (it keeps paths in the middle of
aisles); a turn costs the arc [m] its farthest body point sweeps times ``turn_weight``.  A
cost-to-go field is one Dijkstra over the cells (any heading free) from the goal with the same
move costs (turns left out).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.ndimage as ndi
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from tamp_chairs.cspace.map import CSpaceMap
from tamp_chairs.ranges import Checked, at_least, nonnegative, positive, within

__all__ = [
    "MOVES",
    "ReachField",
    "SearchOptions",
    "block_of",
    "cost_to_go",
    "penalty_list",
    "penalty_of",
    "pooled_cost_to_go",
    "pose_oracle",
    "search_bytes",
    "unpooled",
]

_ALL = slice(None)
_Win = tuple[int, int, int, int]
#: The 8 translations of the lattice, ``(dy, dx)``.
MOVES = ((0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1))


@dataclass(frozen=True)
class SearchOptions(Checked):
    """Costs and limits of the lattice search.

    Attributes:
        clearance_weight: how much a move near the edge of the free space costs more (0: the
            shortest path, hugging obstacles).
        clearance_band: the distance [m] from the edge of the free space within which moves
            cost more.
        turn_weight: the cost of a turn per metre of arc swept by the body's farthest point
            (0.2: a turn costs a fifth of that arc; the base turns while it drives, so most
            turns of a path add no robot time; at 1, the default until 2026-12-18, the search
            kept turns off short ways, and even with every path refined 1.8 % of the moves of
            ``domains/`` stayed over 1.1x the shortest 2.5 cm path, up to 1.21x).
        heuristic_weight: the heuristic is multiplied by this (1: the cheapest lattice path;
            more: faster, a path at most this factor dearer).
        field_pool: the cost-to-go field of the heuristic is computed over blocks of this
            many cells a side (1: exact, a lower bound; 2: four times fewer cells).
        max_expansions: the search gives up after expanding this many states.
        window_margin: a search that is still running after 20k expansions (the field
            guides it badly: a narrow place only some headings pass) searches the cells on
            a way at most this much [m] longer than the field's, in compiled code instead
            (:mod:`tamp_chairs.cspace.window`: the cheapest lattice path among them); if
            none is found there, the A* goes on; ``None``: the A* alone.
    """

    clearance_weight: float = nonnegative(0.5)
    clearance_band: float = positive(0.25)
    turn_weight: float = nonnegative(0.2)
    heuristic_weight: float = within(1.0, 10.0, 1.5)
    field_pool: int = within(1, 8, 2)
    max_expansions: int = at_least(1, 300_000)
    window_margin: float | None = 1.5

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.window_margin is not None and not self.window_margin > 0:
            raise ValueError(f"window_margin must be positive or null, got {self.window_margin}")


def _free2d(cmap: CSpaceMap, rows: slice = _ALL, cols: slice = _ALL) -> NDArray[np.bool_]:
    """Cells where some heading is free, the lattice's border excluded (of the window
    ``rows`` x ``cols``)."""
    free = np.asarray(cmap.free[:, rows, cols].any(axis=0), bool)
    lat = cmap.lattice
    (r0, r1, _), (c0, c1, _) = rows.indices(lat.ny), cols.indices(lat.nx)
    if r0 == 0:
        free[0, :] = False
    if r1 == lat.ny:
        free[-1, :] = False
    if c0 == 0:
        free[:, 0] = False
    if c1 == lat.nx:
        free[:, -1] = False
    return free


def _penalty(cmap: CSpaceMap, options: SearchOptions) -> NDArray[np.float64]:
    """Per cell, ``clearance_weight`` times how deep in the band along the edge of the free
    space (any heading) it is, 0..``clearance_weight``."""
    return _band_penalty(_free2d(cmap), cmap.lattice.cell, options)


def _band_penalty(
    free: NDArray[np.bool_], cell: float, options: SearchOptions
) -> NDArray[np.float64]:
    """The penalty of :func:`_penalty` over cells ``free`` of ``cell`` [m]."""
    if free.all():  # no edge in reach: the distance transform has nothing to measure to
        return np.zeros(free.shape)
    depth = ndi.distance_transform_edt(free) * cell
    band = options.clearance_band
    return np.asarray(options.clearance_weight * np.clip(1.0 - depth / band, 0.0, 1.0))


def _penalty_reach(cmap: CSpaceMap, options: SearchOptions, win: _Win, extra: int = 0) -> _Win:
    """The window of cells whose penalty a change of the states in ``win`` may change (a
    cell's penalty only depends on the edges of the free space within the band), grown by
    ``extra`` more band widths."""
    lat = cmap.lattice
    g = (1 + extra) * (math.ceil(options.clearance_band / lat.cell) + 1)
    iy0, iy1, ix0, ix1 = win
    return max(0, iy0 - g), min(lat.ny, iy1 + g), max(0, ix0 - g), min(lat.nx, ix1 + g)


def _penalty_update(
    cmap: CSpaceMap, options: SearchOptions, pen: NDArray[np.float64], windows: list[_Win]
) -> NDArray[np.float64]:
    """``pen`` brought up to date in place after the states of ``windows`` changed: each
    reach window recomputed from the cells within a band of it (the same values as a full
    build: a penalty within the band sees its edge there, and one beyond it is 0)."""
    for win in windows:
        y0, y1, x0, x1 = _penalty_reach(cmap, options, win)
        s0, s1, t0, t1 = _penalty_reach(cmap, options, win, extra=1)
        band = _band_penalty(
            _free2d(cmap, slice(s0, s1), slice(t0, t1)), cmap.lattice.cell, options
        )
        pen[y0:y1, x0:x1] = band[y0 - s0 : y1 - s0, x0 - t0 : x1 - t0]
    return pen


def _pooled(
    cmap: CSpaceMap, options: SearchOptions, rows: slice = _ALL, cols: slice = _ALL
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """The cells where some heading is free and their penalties, pooled over blocks of
    ``field_pool`` x ``field_pool`` cells (free where any cell is, the least penalty); of the
    blocks ``rows`` x ``cols``."""
    f = options.field_pool
    lat = cmap.lattice
    (b0, b1, _), (e0, e1, _) = rows.indices(-(-lat.ny // f)), cols.indices(-(-lat.nx // f))
    cells = slice(b0 * f, min(lat.ny, b1 * f)), slice(e0 * f, min(lat.nx, e1 * f))
    free = _free2d(cmap, *cells)
    pen = penalty_of(cmap, options)[cells]
    if f == 1:
        return free, pen
    ny, nx = free.shape
    cy, cx = b1 - b0, e1 - e0
    pad = ((0, cy * f - ny), (0, cx * f - nx))
    free_p = np.pad(free, pad).reshape(cy, f, cx, f)
    pen_p = np.pad(np.where(free, pen, np.inf), pad, constant_values=np.inf)
    pooled_pen = pen_p.reshape(cy, f, cx, f).min(axis=(1, 3))
    pooled = np.asarray(free_p.any(axis=(1, 3)), bool)
    return pooled, np.asarray(np.where(pooled, pooled_pen, 0.0), np.float64)


def penalty_of(cmap: CSpaceMap, options: SearchOptions) -> NDArray[np.float64]:
    """The map's penalties (kept, and updated locally as the map is)."""
    return cmap.derived(
        f"penalty{options}",
        lambda: _penalty(cmap, options),
        lambda pen, windows: _penalty_update(cmap, options, pen, windows),
    )


def _edges(
    cmap: CSpaceMap, options: SearchOptions, rows: slice, cols: slice
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """The move costs and targets of the pooled cells ``rows`` x ``cols`` to their 8
    neighbours (``MOVES`` order), ``(h, w, 8)`` each: an infinite cost, to the cell itself,
    where the move is not allowed."""
    f = options.field_pool
    lat = cmap.lattice
    ny, nx = -(-lat.ny // f), -(-lat.nx // f)
    (b0, b1, _), (e0, e1, _) = rows.indices(ny), cols.indices(nx)
    # the blocks with a ring of neighbours round them (none beyond the lattice)
    r0, r1, q0, q1 = max(0, b0 - 1), min(ny, b1 + 1), max(0, e0 - 1), min(nx, e1 + 1)
    free, pen = _pooled(cmap, options, slice(r0, r1), slice(q0, q1))
    lo_y, lo_x = 1 - (b0 - r0), 1 - (e0 - q0)
    hi_y, hi_x = 1 - (r1 - b1), 1 - (q1 - e1)
    free = np.pad(free, ((lo_y, hi_y), (lo_x, hi_x)))
    pen = np.pad(pen, ((lo_y, hi_y), (lo_x, hi_x)))
    idx = np.pad(
        np.arange(r0 * nx, r1 * nx).reshape(r1 - r0, nx)[:, q0:q1], ((lo_y, hi_y), (lo_x, hi_x))
    )
    h, w = b1 - b0, e1 - e0
    me = (slice(1, 1 + h), slice(1, 1 + w))
    cell = lat.cell * f
    weights = np.empty((h, w, len(MOVES)))
    targets = np.empty((h, w, len(MOVES)), np.intp)
    for d, (dy, dx) in enumerate(MOVES):
        nb = (slice(1 + dy, 1 + dy + h), slice(1 + dx, 1 + dx + w))
        both = free[me] & free[nb]
        cost = math.hypot(dx, dy) * cell * (1.0 + 0.5 * (pen[me] + pen[nb]))
        weights[:, :, d] = np.where(both, cost, np.inf)
        targets[:, :, d] = np.where(both, idx[nb], idx[me])
    return weights, targets


def _list_update(
    cmap: CSpaceMap,
    options: SearchOptions,
    pen: NDArray[np.float64],
    values: list[float],
    windows: list[_Win],
) -> list[float]:
    """The flat list of the penalties ``values`` brought up to date in place from ``pen``
    after the states of ``windows`` changed."""
    nx = cmap.lattice.nx
    for win in windows:
        y0, y1, x0, x1 = _penalty_reach(cmap, options, win)
        for row in range(y0, y1):
            values[row * nx + x0 : row * nx + x1] = pen[row, x0:x1].tolist()
    return values


def _mirrored(cmap: CSpaceMap, mirror: bytearray, windows: list[_Win]) -> bytearray:
    """The byte copy of the map's free states (what the search reads: a byte is read faster
    than an array element) brought up to date in place over ``windows``."""
    view = np.frombuffer(mirror, np.uint8).reshape(cmap.free.shape)
    for y0, y1, x0, x1 in windows:
        view[:, y0:y1, x0:x1] = cmap.free[:, y0:y1, x0:x1]
    return mirror


def _graph(cmap: CSpaceMap, options: SearchOptions) -> csr_matrix:
    """The 8-connected graph of the (pooled) cells where some heading is free, weighted by
    the move costs (turns left out): every cell lists its 8 neighbours (a fixed layout, so
    that a local change of the map is a local change of the graph, see :func:`_graph_update`)."""
    weights, targets = _edges(cmap, options, _ALL, _ALL)
    n = weights.shape[0] * weights.shape[1]
    k = len(MOVES)
    return csr_matrix((weights.ravel(), targets.ravel(), np.arange(0, n * k + 1, k)), shape=(n, n))


def _graph_update(
    cmap: CSpaceMap, options: SearchOptions, graph: csr_matrix, windows: list[_Win]
) -> csr_matrix:
    """``graph`` brought up to date in place after the states of ``windows`` changed: the
    moves of the blocks whose cells or penalties changed, and of their neighbours."""
    f, lat = options.field_pool, cmap.lattice
    ny, nx = -(-lat.ny // f), -(-lat.nx // f)
    k = len(MOVES)
    for win in windows:
        y0, y1, x0, x1 = _penalty_reach(cmap, options, win)
        b0, b1 = max(0, y0 // f - 1), min(ny, -(-y1 // f) + 1)
        e0, e1 = max(0, x0 // f - 1), min(nx, -(-x1 // f) + 1)
        weights, targets = _edges(cmap, options, slice(b0, b1), slice(e0, e1))
        for row in range(b0, b1):
            at = slice((row * nx + e0) * k, (row * nx + e1) * k)
            graph.data[at] = weights[row - b0].ravel()
            graph.indices[at] = targets[row - b0].ravel()
    return graph


def cost_to_go(
    cmap: CSpaceMap,
    goal: tuple[int, int],
    options: SearchOptions | None = None,
    reach: float = math.inf,
) -> NDArray[np.float64]:
    """The cost [m] from every cell to cell ``goal`` = ``(iy, ix)`` over the cells where some
    heading is free, ``(ny, nx)`` (``inf`` where none leads there).  Turns cost nothing in it;
    with ``field_pool`` 1 it is a lower bound of the lattice cost, pooled it is within a block's
    diagonal of one (and much cheaper: the searches weigh their heuristic anyway).  ``reach``
    [m]: see :func:`pooled_cost_to_go`."""
    o = options or SearchOptions()
    return unpooled(cmap, pooled_cost_to_go(cmap, goal, o, reach), o)


def pooled_cost_to_go(
    cmap: CSpaceMap, goal: tuple[int, int], options: SearchOptions, reach: float = math.inf
) -> NDArray[np.float64]:
    """:func:`cost_to_go` per block of ``field_pool`` x ``field_pool`` cells (the value of
    each of its cells), ``(ceil(ny / f), ceil(nx / f))``.  ``reach`` [m]: only the blocks
    whose cost is at most this are given it, the others read ``inf`` (the Dijkstra stops
    there: a query across a corner of a large room floods only that corner)."""
    o = options
    graph = cmap.derived(
        f"graph{o}", lambda: _graph(cmap, o), lambda g, windows: _graph_update(cmap, o, g, windows)
    )
    lat, f = cmap.lattice, o.field_pool
    nx = -(-lat.nx // f)
    dist = dijkstra(graph, directed=True, indices=(goal[0] // f) * nx + goal[1] // f, limit=reach)
    return np.asarray(dist, np.float64).reshape(-1, nx)


class ReachField:
    """The cost-to-go field [m] to cell ``goal`` (:func:`cost_to_go`, ``(ny, nx)``), computed
    out to the cost ``reach`` [m] first and over the whole map the first time a value beyond
    that is asked: every answer is the whole field's.  For fields read near their goal (a
    candidate's travel from the robot), in a room many times their reach.

    Ask while the map's obstacles stand as they stood when it was made (the whole field is
    computed on the map as it is then; a widening after they moved is a caller's error)."""

    def __init__(
        self,
        cmap: CSpaceMap,
        goal: tuple[int, int],
        options: SearchOptions | None = None,
        reach: float = math.inf,
    ) -> None:
        self._cmap, self._goal, self._options = cmap, goal, options
        self.reach = reach
        self.values = cost_to_go(cmap, goal, options, reach)
        self._arranged = cmap._arrangement()  # (the obstacles the values are of)

    def _widen(self) -> None:
        """The whole field, from now on."""
        if self.reach < math.inf:
            self.values = cost_to_go(self._cmap, self._goal, self._options)
            self.reach = math.inf
            assert self._cmap._arrangement() == self._arranged, "widened after the map changed"

    def least(self, rows: slice, cols: slice, extra: NDArray[np.float64]) -> float:
        """The least over the cells ``rows`` x ``cols`` of the cost [m] plus ``extra`` (>= 0,
        that block's shape; ``inf`` leaves a cell out)."""
        best = float((self.values[rows, cols] + extra).min())
        if best > self.reach:  # (a cell beyond the reach may cost less)
            self._widen()
            best = float((self.values[rows, cols] + extra).min())
        return best


def unpooled(
    cmap: CSpaceMap, field: NDArray[np.float64], options: SearchOptions
) -> NDArray[np.float64]:
    """A pooled field (:func:`pooled_cost_to_go`) per cell, ``(ny, nx)``."""
    lat, f = cmap.lattice, options.field_pool
    if f > 1:
        field = np.repeat(np.repeat(field, f, axis=0), f, axis=1)
    return np.ascontiguousarray(field[: lat.ny, : lat.nx])


def block_of(cmap: CSpaceMap, options: SearchOptions) -> list[int]:
    """Per cell (flat, ``iy * nx + ix``), the flat index of its block in a pooled field (what
    the A* reads: a list is read faster than an array)."""
    lat, f = cmap.lattice, options.field_pool

    def build() -> list[int]:
        rows = np.arange(lat.ny)[:, None] // f * -(-lat.nx // f)
        blocks: list[int] = (rows + np.arange(lat.nx)[None, :] // f).ravel().tolist()
        return blocks

    return cmap.derived(f"blocks{f}", build, lambda blocks, _windows: blocks)


def penalty_list(cmap: CSpaceMap, options: SearchOptions) -> list[float]:
    """The map's penalties as a flat list (what the A* reads: faster than an array element),
    kept and updated locally."""
    pen = penalty_of(cmap, options)
    return cmap.derived(
        f"penalty-list{options}",
        lambda: pen.ravel().tolist(),
        lambda values, windows: _list_update(cmap, options, pen, values, windows),
    )


def search_bytes(cmap: CSpaceMap) -> bytearray:
    """A byte copy of the map's free states (what the A* reads), kept and updated locally."""
    return cmap.derived(
        "free-bytes",
        lambda: bytearray(cmap.free.tobytes()),
        lambda mirror, windows: _mirrored(cmap, mirror, windows),
    )


def pose_oracle(cmap: CSpaceMap) -> Callable[[float, float, float], bool | None]:
    """What the map proves of a pose ``(x, y, yaw)`` [m, m, rad], for as long as the world
    stays as it is now: ``True`` when its state is free (the body meets no obstacle there),
    ``False`` when the body surely meets an obstacle there (:meth:`CSpaceMap.surely_covered`,
    if the map keeps it), ``None`` when the map cannot say (then only an exact check can).
    Poses off the lattice give ``None``."""
    free = search_bytes(cmap)
    sure = cmap.kept_surely_covered()  # (kept when a proof needed the whole map's)
    blocked = b"" if sure is None else (sure > 0.5).tobytes()
    lat = cmap.lattice
    x0, y0, cell, n_k, dtheta = lat.x0, lat.y0, lat.cell, lat.headings, lat.dtheta
    nx, ny = lat.nx, lat.ny
    floor = math.floor

    def known(x: float, y: float, yaw: float) -> bool | None:
        iy, ix = floor((y - y0) / cell), floor((x - x0) / cell)
        if not (0 <= iy < ny and 0 <= ix < nx):
            return None
        s = ((round(yaw / dtheta) % n_k) * ny + iy) * nx + ix
        return True if free[s] else False if blocked and blocked[s] else None

    return known
