"""Searches on a configuration-space map: cost-to-go fields and lattice paths (their shortcuts
and rounded corners are in :mod:`tamp_chairs.cspace.smoothing`).

The lattice moves of a state are the 8 neighbouring cells at the same heading and the two
neighbouring heading bins in the same cell; on the conservative map every such move between
free states is collision-free.  A move costs its length [m] times ``1 + clearance_weight *
penalty``, where the penalty grows from 0 to 1 as the cell nears the edge of the free space
(it keeps paths in the middle of aisles, as a cost-aware search does); a turn costs the arc
[m] its farthest body point sweeps times ``turn_weight``.

The heuristic is a cost-to-go field, one Dijkstra over the cells (any heading free) from the
goal with the same move costs, plus the cost of the turns between the state's heading and the
goal's (a path makes at least those).  It is admissible, and exact where no obstacle forces a
detour or a turn, so the search expands little more than the path.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.cspace.fields import (
    MOVES,
    SearchOptions,
    block_of,
    cost_to_go,
    penalty_list,
    penalty_of,
    pooled_cost_to_go,
    search_bytes,
    unpooled,
)
from tamp_chairs.cspace.map import CSpaceMap
from tamp_chairs.cspace.proofs import (
    LATTICE_LABELS,
    lattice_apart,
    lattice_joined,
    separating_pocket,
)
from tamp_chairs.cspace.window import MAX_WINDOW_STATES, region_states, window_path
from tamp_chairs.geometry import Pose2

__all__ = [
    "LatticeSearch",
    "SearchOptions",
    "cost_to_go",
    "free_cell_near",
]

#: A search's heuristic field is computed out to this cost [m] first, ``(a, b)``: ``a`` times
#: the straight line between the start and the goal plus ``b`` (the whole field where the
#: start lies beyond it, or once the search takes a state beyond it).  The states a search
#: takes seldom lie farther: 16 of 208 searches of the 5 cm map went beyond (2, 2) in a
#: 48-chair room (and 2 of its 82 searches at 2.5 cm), where the whole field cost 4 ms a search
#: against 1 ms to the reach.
_FIELD_REACH = (2.0, 2.0)
#: After this many expansions (a multiple of 1024) a search searches the region round its start
#: and goal in compiled code, and then checks once that the goal can be reached on the lattice
#: at all, instead of exhausting the start's component to find out; where it can, every cell
#: the field reaches is searched in compiled code.
_LONG_SEARCH = 20 * 1024
#: After this many expansions (a multiple of 1024, below ``_LONG_SEARCH``) a search asks
#: whether the start and the goal lie in different components of the lattice
#: (:func:`~tamp_chairs.cspace.proofs.lattice_apart`, labels kept for the searches after it
#: until the map changes), and ends there if they do: a search that has gone this far often
#: floods a component that does not hold its goal, and the labels cost less than the
#: expansions to ``_LONG_SEARCH`` (tens of milliseconds against a few microseconds each).
_LABEL_SEARCH = 4 * 1024


@dataclass(frozen=True)
class _Found:
    """A search's answer: the states of the path (start first), or none, how many states it
    expanded, and whether the budget stopped it."""

    states: tuple[int, ...] | None
    expansions: int
    timed_out: bool = False


class LatticeSearch:
    """A* over the states of ``cmap`` (see the module docstring).

    Args:
        cmap: the map.
        turn_radius: the distance [m] from the body origin to its farthest point (turn costs).
        options: costs and limits.
    """

    def __init__(self, cmap: CSpaceMap, turn_radius: float, options: SearchOptions) -> None:
        self.cmap = cmap
        self.options = options
        lat = cmap.lattice
        self._turn = options.turn_weight * turn_radius * lat.dtheta
        self._free = search_bytes(cmap)
        self._penalty = penalty_of(cmap, options)
        self._pen = penalty_list(cmap, options)

    def find(
        self,
        start: tuple[int, int, int],
        goal: tuple[int, int, int],
        stop: Callable[[int], bool] | None = None,
        joined: bool = False,
    ) -> _Found:
        """The cheapest lattice path from state ``start`` to state ``goal`` (both free), or
        none; ``stop(expansions)`` (asked every 1024 expansions) ends it early, as a
        planner's budget does.  ``joined``: the caller knows a path between the two on a map
        like this one (a coarser map's, to be refined), so no labels are made to find out
        whether they lie apart (``_LABEL_SEARCH``)."""
        lat = self.cmap.lattice
        nx, nyx, n_k = lat.nx, lat.ny * lat.nx, lat.headings
        # the field per block of cells, read through each cell's block (a smaller list)
        # the field out to a reach (a query across a corner of a large room floods only that
        # corner), the whole field once the search needs more (see _FIELD_REACH)
        straight = lat.cell * math.hypot(start[1] - goal[1], start[2] - goal[2])
        reach = _FIELD_REACH[0] * straight + _FIELD_REACH[1]
        pooled = pooled_cost_to_go(self.cmap, goal[1:], self.options, reach)
        block = block_of(self.cmap, self.options)
        s0 = (start[0] * lat.ny + start[1]) * nx + start[2]
        goal_s = (goal[0] * lat.ny + goal[1]) * nx + goal[2]
        if not math.isfinite(pooled.flat[block[s0 % nyx]]):  # (beyond the reach, or no way)
            pooled, reach = pooled_cost_to_go(self.cmap, goal[1:], self.options), math.inf
            if not math.isfinite(pooled.flat[block[s0 % nyx]]):
                return _Found(None, 0)
        labels = self.cmap.fresh(LATTICE_LABELS)  # (when a search before made them)
        if labels is not None and labels[start] != labels[goal]:
            return _Found(None, 0)  # what this search would find out after a long flood
        if lattice_apart(self.cmap, start, goal, build=False):
            return _Found(None, 0)  # (by the block labels a search before made)
        if separating_pocket(self.cmap, start, goal) is not None:
            return _Found(None, 0)  # (a closed-off region that an earlier search found)
        eps = self.options.heuristic_weight
        # a block beyond the reach reads the reach (less than its cost): the search is the
        # whole field's until it first takes a state there (all it took before cost less
        # than that state, then as now); there the whole field is computed and the queue
        # is keyed by it (its pushes are the same whatever the field: the same search)
        beyond = eps * reach if reach < math.inf else -1.0
        hb = (np.minimum(pooled.ravel(), reach) * eps).tolist()
        free, pen, turn = self._free, self._pen, self._turn
        # every path turns at least the bins between its heading and the goal's: that adds to
        # the cost-to-go of the cell (translation and turns are separate moves)
        kg = goal[0]
        turns = [eps * turn * min((k - kg) % n_k, (kg - k) % n_k) for k in range(n_k)]
        cell = lat.cell
        moves = [(dy * nx + dx, cell * math.hypot(dx, dy)) for dy, dx in MOVES]
        best: dict[int, float] = {s0: 0.0}
        parent: dict[int, int] = {}
        heap: list[tuple[float, float, int]] = [(hb[block[s0 % nyx]] + turns[start[0]], 0.0, s0)]
        closed: set[int] = set()
        expansions, cap = 0, self.options.max_expansions
        push, pop = heapq.heappush, heapq.heappop
        seen, inf = best.get, math.inf
        # per heading bin, the steps (flat) to the next and the previous bin, wrapping round
        up = [nyx if k < n_k - 1 else -(n_k - 1) * nyx for k in range(n_k)]
        down = [-nyx if k else (n_k - 1) * nyx for k in range(n_k)]
        while heap:
            _f, neg_g, s = pop(heap)
            if s in closed:
                continue
            if hb[block[s % nyx]] == beyond:  # (never, with the whole field: beyond is -1)
                heap.append((_f, neg_g, s))  # (back in the queue, to be keyed anew)
                pooled, hb = self._whole_field(goal, heap, block, turns)
                beyond = -1.0
                continue
            if s == goal_s:
                return _Found(_unwind(parent, s), expansions)
            closed.add(s)
            expansions += 1
            if expansions > cap:
                break
            if not expansions & 1023:
                if stop is not None and stop(expansions):
                    return _Found(None, expansions, timed_out=True)
                if (
                    expansions == _LABEL_SEARCH
                    and not joined
                    and lattice_apart(self.cmap, start, goal)
                ):
                    break  # (what the flood would find out, or the window search at its end)
                if expansions == _LONG_SEARCH:
                    if beyond >= 0:  # (the windows need the whole field)
                        pooled, hb = self._whole_field(goal, heap, block, turns)
                        beyond = -1.0
                    to_goal = unpooled(self.cmap, pooled, self.options).ravel()
                    states, too_large = self._window(start, goal, to_goal)
                    if states is not None:
                        return _Found(states, expansions)
                    if too_large:  # any path here is far longer than the field's: a finer
                        break  # map may have a short one, where this A* would flood for long
                    if not lattice_joined(self.cmap, start, goal):
                        break  # the goal lies in another component of the lattice: no path
                    # one component, so a path, but none near the field's ways (the field's
                    # cells pass at some heading, the path needs turns they do not allow):
                    # every cell the field reaches, in compiled code, not this flood
                    states, _ = self._window(start, goal, to_goal, whole=True)
                    if states is not None:
                        return _Found(states, expansions)
            g = -neg_g
            c = s % nyx
            k = s // nyx
            pc = pen[c]
            tk = turns[k]
            hc = hb[block[c]]
            for dc, length in moves:
                t = s + dc
                if not free[t]:
                    continue
                c2 = c + dc
                ng = g + length * (1.0 + 0.5 * (pc + pen[c2]))
                if ng < seen(t, inf):
                    best[t] = ng
                    parent[t] = s
                    push(heap, (ng + hb[block[c2]] + tk, -ng, t))
            ng = g + turn
            for t in (s + up[k], s + down[k]):
                if free[t] and ng < seen(t, inf):
                    best[t] = ng
                    parent[t] = s
                    push(heap, (ng + hc + turns[t // nyx], -ng, t))
        return _Found(None, expansions)

    def _whole_field(
        self,
        goal: tuple[int, int, int],
        heap: list[tuple[float, float, int]],
        block: list[int],
        turns: list[float],
    ) -> tuple[NDArray[np.float64], list[float]]:
        """The whole pooled field to the goal and its weighted values per block (what the
        search reads), with ``heap`` keyed anew by them in place: an entry ``(f, -g, state)``
        gets the key its push would have had with them (the same sums, in the same order)."""
        pooled = pooled_cost_to_go(self.cmap, goal[1:], self.options)
        hb: list[float] = (pooled.ravel() * self.options.heuristic_weight).tolist()
        lat = self.cmap.lattice
        nyx = lat.ny * lat.nx
        heap[:] = [(-ng + hb[block[t % nyx]] + turns[t // nyx], ng, t) for _f, ng, t in heap]
        heapq.heapify(heap)
        return pooled, hb

    def _window(
        self,
        start: tuple[int, int, int],
        goal: tuple[int, int, int],
        to_goal: NDArray[np.float64],
        whole: bool = False,
    ) -> tuple[tuple[int, ...] | None, bool]:
        """The compiled search of the region whose cells lie on a way from the start to the
        goal at most ``window_margin`` [m] longer than the field's (``to_goal``: the field
        from the goal, flat), then three and nine times that, if the options ask for it (with
        ``whole``: of every cell on a way at all): the path found, and whether the search
        stopped at a region too large to search."""
        margin = self.options.window_margin
        if margin is None:
            return None, False
        lat = self.cmap.lattice
        from_start = cost_to_go(self.cmap, start[1:], self.options)
        way = from_start + to_goal.reshape(lat.ny, lat.nx)
        least = to_goal[start[1] * lat.nx + start[2]]
        grows = (math.inf,) if whole else (margin, 3 * margin, 9 * margin)
        for grown in grows:  # a way may be longer than the field's
            region = np.isfinite(way) if whole else way <= least + grown
            if region_states(self.cmap, region) > MAX_WINDOW_STATES:
                return None, True
            states = window_path(self.cmap, self._penalty, self._turn, start, goal, region)
            if states is not None:
                return states, False
        return None, False

    def poses(self, states: tuple[int, ...]) -> list[Pose2]:
        """The centre poses of ``states``."""
        lat = self.cmap.lattice
        nyx = lat.ny * lat.nx
        return [lat.pose_of(s // nyx, (s % nyx) // lat.nx, s % lat.nx) for s in states]


def _unwind(parent: dict[int, int], s: int) -> tuple[int, ...]:
    out = [s]
    while s in parent:
        s = parent[s]
        out.append(s)
    return tuple(reversed(out))


def free_cell_near(
    cmap: CSpaceMap, pose: Pose2, reach_m: float = 0.3, heading: int | None = None
) -> tuple[int, int] | None:
    """The cell ``(iy, ix)`` nearest to ``pose`` within ``reach_m`` [m] where the map's body is
    free at heading bin ``heading`` (``None``: at some heading), if any."""
    lat = cmap.lattice
    iy, ix = lat.cell_of(pose.x, pose.y)
    r = math.ceil(reach_m / lat.cell)
    y0, x0 = max(0, iy - r), max(0, ix - r)
    states = cmap.free[:, y0 : iy + r + 1, x0 : ix + r + 1]
    window = states.any(axis=0) if heading is None else states[heading]
    ys, xs = np.nonzero(window)
    if not len(ys):
        return None
    k = int(np.argmin((ys + y0 - iy) ** 2 + (xs + x0 - ix) ** 2))
    return int(ys[k] + y0), int(xs[k] + x0)
