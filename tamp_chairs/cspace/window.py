"""The compiled search of a region of the lattice: for a search that the cost-to-go field
guides badly (a narrow place that only some headings pass, a pocket that the body must turn
into), the free states of a region of cells round the start and the goal, with the lattice
moves and costs of :mod:`tamp_chairs.cspace.search`, become a graph that scipy's Dijkstra
searches in compiled code: the cheapest lattice path within the region, in a fraction of the
time the Python A* takes to flood the same states.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from tamp_chairs.cspace.fields import MOVES
from tamp_chairs.cspace.map import CSpaceMap
from tamp_chairs.cspace.proofs import LATTICE_MOVES, ring_labels

__all__ = ["MAX_WINDOW_STATES", "region_states", "window_path"]

#: The most free states a region may hold (its graph holds 10 moves per state: about 120
#: bytes each while it is built).
MAX_WINDOW_STATES = 1_000_000


def region_states(cmap: CSpaceMap, region: NDArray[np.bool_]) -> int:
    """How many free states the cells ``region`` (``(ny, nx)``) hold."""
    y0, y1, x0, x1 = _box(region)
    return int(np.count_nonzero(cmap.free[:, y0:y1, x0:x1] & region[None, y0:y1, x0:x1]))


def _box(region: NDArray[np.bool_]) -> tuple[int, int, int, int]:
    """The rows and columns ``(y0, y1, x0, x1)`` that hold the cells ``region``."""
    rows, cols = np.nonzero(region)
    return int(rows.min()), int(rows.max()) + 1, int(cols.min()), int(cols.max()) + 1


def window_path(
    cmap: CSpaceMap,
    penalty: NDArray[np.float64],
    turn: float,
    start: tuple[int, int, int],
    goal: tuple[int, int, int],
    region: NDArray[np.bool_],
) -> tuple[int, ...] | None:
    """The cheapest lattice path (flat state indices, start first) from state ``start`` to
    state ``goal`` (both free) over the free states of the cells ``region`` (``(ny, nx)``,
    which holds both ends); ``None`` when none lies within it, or when it holds more than
    ``MAX_WINDOW_STATES`` free states.  Only the component of the start (by the lattice's
    moves) becomes a graph: where it does not hold the goal, the labels answer at once (most
    regions that a long search tries do not join the ends, and Dijkstra would flood them).

    A translation to one of the 8 neighbouring cells costs its length [m] times ``1 + (p_a +
    p_b) / 2`` with ``penalty`` ``p`` of its two cells; a turn to a neighbouring heading bin
    costs ``turn`` [m]; both ends of a move must be free."""
    lat = cmap.lattice
    n_k = lat.headings
    y0, y1, x0, x1 = _box(region)
    free = cmap.free[:, y0:y1, x0:x1] & region[None, y0:y1, x0:x1]
    if np.count_nonzero(free) > MAX_WINDOW_STATES:
        return None
    local = [(s[0], s[1] - y0, s[2] - x0) for s in (start, goal)]
    if not (free[local[0]] and free[local[1]]):
        return None
    # the component of the start by the lattice's moves: where it does not hold the goal,
    # there is no path (labelling is far cheaper than the graph's Dijkstra flooding it)
    labels = ring_labels(free, LATTICE_MOVES)
    if labels[local[0]] != labels[local[1]]:
        return None
    free &= labels == labels[local[0]]
    # the states in id order, and their flat indices into arrays padded by one cell all round
    # (a neighbour off the window then reads the padding: no state, -1)
    ks, ys, xs = np.nonzero(free)
    count = len(ks)
    h, w = y1 - y0, x1 - x0
    row, plane = w + 2, (h + 2) * (w + 2)
    ids = np.full(n_k * plane, -1, np.int32)
    cells = (ys + 1) * row + xs + 1
    flat = ks * plane + cells
    ids[flat] = np.arange(count, dtype=np.int32)
    padded = np.zeros((h + 2, w + 2))
    padded[1:-1, 1:-1] = penalty[y0:y1, x0:x1]
    pen = padded.ravel()
    pen_here = pen[cells]
    moves = len(MOVES) + 2
    # per move, the id of each free state's neighbour (-1: not free or off the window) and the
    # move's cost, in id order: a move to no free state costs inf and goes nowhere
    weights = np.empty((count, moves))
    targets = np.empty((count, moves), np.int32)
    for m, (dy, dx) in enumerate(MOVES):
        step = dy * row + dx
        targets[:, m] = ids[flat + step]
        length = lat.cell * math.hypot(dx, dy)
        weights[:, m] = length * (1.0 + 0.5 * (pen_here + pen[cells + step]))
    for m, dk in ((len(MOVES), 1), (len(MOVES) + 1, -1)):
        targets[:, m] = ids[(ks + dk) % n_k * plane + cells]  # the state at bin (k + dk) % n_k
        weights[:, m] = turn
    missing = targets < 0
    weights[missing] = np.inf
    targets[missing] = np.nonzero(missing)[0]
    graph = csr_matrix(
        (weights.ravel(), targets.ravel(), np.arange(0, count * moves + 1, moves)),
        shape=(count, count),
    )
    source, target = (int(ids[k * plane + (iy + 1) * row + ix + 1]) for k, iy, ix in local)
    dist, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
    if not math.isfinite(float(dist[target])):
        return None
    chain = [target]
    while chain[-1] != source:
        chain.append(int(pred[chain[-1]]))
    out = (ks[chain[::-1]] * lat.ny + ys[chain[::-1]] + y0) * lat.nx + xs[chain[::-1]] + x0
    return tuple(int(v) for v in out)
