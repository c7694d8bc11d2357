"""The lattice planner: cost-aware A* on the configuration-space map of the moving body, then
shortcuts; an unreachable goal is proven on the map and answered at once.

0. A local problem (``MotionProblem.local_m``: a replan from the simulated state) is first
   planned by steps 1-3 on a map of the window of the room within ``local_m`` of its start and
   goal, built for that query; where no path lies in the window, the room's maps follow (a
   window's edge proves nothing).
1. The start and the goal join the lattice: the state that holds them if it is free, else the
   nearest free state within ``connect_radius`` that a straight motion checked with coal
   reaches.
2. A* over the map's free states (:class:`~tamp_chairs.cspace.search.LatticeSearch`), guided by
   a cost-to-go field from the goal.
3. Shortcuts: each stretch of the path that a straight motion through free states can replace
   is replaced (the path a time parametrisation then follows is short and has no zigzag), and
   its corners are rounded (the direction of travel turns by at most 10 deg per step).  A
   straight motion or a rounded corner that leaves the free states only briefly (the map's
   margins) is taken where coal finds it free (``coal_shortcuts``).
   A path more than ``refine_ratio`` times as long as the straight line is planned again by
   steps 1-3 on a map of ``fine_cell`` over the ellipse that holds every shorter path (the
   coarse map's margins may close a shorter way), and the shorter of the two is kept.
4. No path: if the start and the goal lie in different components of the map's possibly free
   states, no collision-free motion joins them at all, and the answer is ``UNREACHABLE``, with
   the obstacles that close off the smaller component (``stats.extra["enclosing"]``).  Else
   the conservative map was too coarse for a narrow passage: steps 1-4 again on a map of
   ``fine_cell``, and if that cannot decide either, OMPL (``fallback``) plans with exact coal
   checks (a pose the finer map proves free, or surely in collision, needs none: the same
   answers, with fewer queries).  A pocket of the finer map's free states that a search found
   closed off (:class:`~tamp_chairs.cspace.proofs.Pocket`) is kept with the room's
   arrangement, and a later search between it and the outside ends at once; with
   ``fallback_once``, OMPL is also asked only once per pocket (the sequencer's alternatives
   for one chair often start or end in the same pocket).
5. A first try with a held chair (``MotionProblem.first_try``: the sequencer will come back to
   the chair) stops after the map of ``cell``, and proves on the disc test of step 4 alone
   (the possibly free states, a labelling of much of the map for a body this large, are
   left to the full try too): where that map has no path and no proof, the answer is
   ``TIMEOUT`` with ``stats.extra["left_out"]``, without the finer map or OMPL.  In
   a crowded room these are the costly queries (a finer map of the whole room per held body,
   searched and labelled, and OMPL runs that seldom succeed), and most of them ask for a chair
   that other chairs still hem in.  The robot alone plans as in a full try: its finer map is
   one map, kept for the whole solve, and its approaches often need it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from tamp_chairs.cspace import (
    DEFAULT_CELL,
    DEFAULT_HEADINGS,
    CSpaceMap,
    Lattice,
    cached_map,
    map_for,
)
from tamp_chairs.cspace.fields import pose_oracle
from tamp_chairs.cspace.proofs import closed_off, enclosing, separation
from tamp_chairs.cspace.search import LatticeSearch, SearchOptions
from tamp_chairs.cspace.smoothing import round_corners, shortcut
from tamp_chairs.geometry import Body, Pose2, path_length
from tamp_chairs.planning.base import (
    BasePlanner,
    Budget,
    MotionProblem,
    MotionResult,
    PlannerRun,
    Status,
)
from tamp_chairs.planning.ompl_planner import OmplOptions, OmplPlanner
from tamp_chairs.ranges import Checked, at_least, one_of, within
from tamp_chairs.registry import register

__all__ = ["LatticeOptions", "LatticePlanner"]

_FALLBACKS = ("ompl", "none")
_State = tuple[int, int, int]
#: The most states of a room's finer map that a refinement builds (a 10 x 8 m room at 2.5 cm
#: and 5 deg has 9.2 million; a larger room's is built only where a search needs it).
_REFINE_STATES = 12_000_000


class _TimedOut:
    """A search's answer when the budget ran out."""


_TIMED_OUT = _TimedOut()


class _Checks(NamedTuple):
    """The coal checks of a straight motion from ``a`` to ``b`` that the smoothing uses:
    ``exact`` (collision-free), and ``coal`` (collision-free a sample step off every obstacle,
    for the stretches off the map's free states; ``None`` without ``coal_shortcuts``)."""

    exact: Callable[[Pose2, Pose2], bool]
    coal: Callable[[Pose2, Pose2], bool] | None


@dataclass(frozen=True)
class LatticeOptions(Checked):
    """Options of the lattice planner.

    Attributes:
        cell: the map's cell size [m] (at most 0.05).
        fine_cell: where the map of ``cell`` has no path and cannot prove that none exists,
            the search is run again on a map of this cell size [m] (its margins are smaller:
            a free state must be free over a smaller cell); ``None``: no second map.
        headings: the maps' heading bins over a full turn (at least 72: 5 deg).
        search: the search's costs and limits.
        connect_radius: how far from the start or the goal [m] a free lattice state may be
            joined to it by a straight motion (checked with coal) when its own state is not
            free on the conservative map.
        corner_radius: the shortcut path's corners are rounded from this far [m] before to
            this far after them, so that the base turns its direction of travel by at most 10
            deg per step (a chair pushed round a sharp corner is jerked and may tip); 0: sharp
            corners.
        coal_shortcuts: a shortcut or a rounded corner that leaves the map's free states is
            taken where coal finds those stretches free, at least the fallback's
            ``ompl.resolution`` off every obstacle (the map's margins close some straight ways
            past obstacles, so the lattice path keeps further off them than the body needs);
            ``False``: only near the path's ends.
        fallback: ``ompl`` plans with OMPL where the map has no path but cannot prove that
            none exists (a passage narrower than the map's margins); ``none`` answers
            ``INFEASIBLE`` there.
        ompl: the options of that OMPL fallback (fewer iterations than OMPL alone: it only
            gets the queries that two maps could not answer, which are seldom solvable).
        fallback_once: where the finer map shows that one end lies in a closed-off pocket of
            its free states (no lattice path leaves it), and OMPL already found no motion
            between that pocket and the outside for an earlier query (the obstacles as they
            are now), answer ``INFEASIBLE`` without asking OMPL again.  Off by default: OMPL
            from another start in the pocket may succeed, so plans can change (faster in
            some large rooms, a longer plan in others; see the README's Scaling section).
        refine_ratio: a path found on the map of ``cell`` that is more than this many times
            as long as the straight line from the start to the goal is searched for again on
            a map of ``fine_cell`` over the region that holds every shorter path, and the
            shorter of the two kept (the coarser map's margins close some ways between
            obstacles); ``None``: never.  1.1 refines every path that may be more than 1.1x
            the best; 1.2 (the default) refines fewer, and with the search's cheap turns
            (``search.turn_weight``) every move of the rooms of ``domains/`` is still within
            1.1x of the shortest 2.5 cm path, at a p90 query of 130 ms against 152 ms (the
            README's Lattice planner section).
    """

    cell: float = within(0.0, 0.05, DEFAULT_CELL, lo_open=True)
    fine_cell: float | None = 0.025
    headings: int = within(72, 720, DEFAULT_HEADINGS)
    search: SearchOptions = field(default_factory=SearchOptions)
    connect_radius: float = within(0.0, 1.0, 0.30)
    corner_radius: float = within(0.0, 1.0, 0.30)
    coal_shortcuts: bool = True
    fallback: str = one_of(_FALLBACKS, "ompl")
    ompl: OmplOptions = field(default_factory=lambda: OmplOptions(max_iterations=1500))
    fallback_once: bool = False
    refine_ratio: float | None = at_least(1.0, 1.2, optional=True)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.fine_cell is not None and not 0 < self.fine_cell < self.cell:
            raise ValueError(f"fine_cell must be in (0, cell), got {self.fine_cell}")


@register("planner")
class LatticePlanner(BasePlanner[LatticeOptions]):
    """A* on the configuration-space map (registered as ``lattice``)."""

    name = "lattice"

    def search(self, problem: MotionProblem, budget: Budget, run: PlannerRun) -> MotionResult:
        """Plan on the map, then on the finer map; prove unreachability; fall back to OMPL
        (see the module docstring)."""
        o = self.options
        body = problem.moving_body()
        coll = problem.world.collision

        res = o.ompl.resolution

        def exact(a: Pose2, b: Pose2) -> bool:
            return coll.path_free(body, [a, b], res)

        def roomy(a: Pose2, b: Pose2) -> bool:  # (a sample step off the obstacles: the path's
            return coll.path_free(body, [a, b], res, keep=res)  # own check samples elsewhere)

        checks = _Checks(exact, roomy if o.coal_shortcuts else None)
        why = ""
        start = goal = None
        for cmap, whole in self._maps(problem, body):
            if budget.expired():
                return run.end(Status.TIMEOUT, [problem.start], "the budget ran out")
            cell = cmap.lattice.cell
            start = self._join(cmap, problem, body, problem.start)
            goal = self._join(cmap, problem, body, problem.goal)
            if start is not None and goal is not None:
                path = self._path_on(cmap, problem, body, (start, goal), checks, budget, run)
                if isinstance(path, _TimedOut):
                    return run.end(Status.TIMEOUT, [problem.start], "the budget ran out")
                if path is not None:
                    run.stats.extra["cell_m"] = cell
                    if not whole:
                        run.stats.extra["local_m"] = problem.local_m
                    elif cell == o.cell:
                        path = self._refined(problem, body, path, checks, budget, run)
                    return run.end(Status.EXACT, _deduplicated(path))
            if not whole:  # (its edges are the window's, not obstacles: no proof)
                continue
            proof = self._unreachable(cmap, problem)
            if proof is not None:
                run.stats.extra["enclosing"] = list(proof[1])
                return run.end(Status.UNREACHABLE, [problem.start], proof[0])
            where = "the start" if start is None else "the goal" if goal is None else "a path"
            why = f"no free lattice state joins {where} at {cell * 100:.1f} cm"
        left = self._left_out() if _coarse_only(problem) else ""
        if left:  # (a later, full try decides)
            run.stats.extra["left_out"] = left
            return run.end(Status.TIMEOUT, [problem.start], f"{why}; {left} left to a later try")
        if o.fallback == "none" or budget.expired():
            return run.end(Status.INFEASIBLE, [problem.start], why)
        pocket = None
        if o.fallback_once and start is not None and goal is not None:
            pocket = closed_off(cmap, start, goal)  # the pocket round one end, if any
        if pocket is not None and pocket.fallback_failed:
            why += "; OMPL found no motion out of this closed-off region before"
            return run.end(Status.INFEASIBLE, [problem.start], why)
        fallback = OmplPlanner(o.ompl)
        fallback.known = pose_oracle(cmap)  # the finest map's proofs: coal's answers
        glob = fallback.solve(problem, budget)
        run.stats.fallbacks += 1
        run.stats.collision_checks += glob.stats.collision_checks
        run.stats.extra["fallback_at"] = problem.start.as_list()
        if not glob:
            if pocket is not None and not budget.expired():  # (it ran its iterations out)
                pocket.fallback_failed = True
            return run.end(glob.status, [problem.start], f"{why}; OMPL: {glob.message}")
        return run.end(Status.EXACT, list(glob.path))

    def _path_on(
        self,
        cmap: CSpaceMap,
        problem: MotionProblem,
        body: Body,
        states: tuple[_State, _State],
        checks: _Checks,
        budget: Budget,
        run: PlannerRun,
        refining: bool = False,
    ) -> list[Pose2] | _TimedOut | None:
        """The path from the problem's start to its goal through the cheapest lattice path of
        ``cmap`` between the lattice ``states`` they join, shortcut and rounded; ``None`` if
        the map has none (``_TIMED_OUT`` if the budget ran out).  ``refining``: a coarser
        map has a path between them (the search does not ask whether they lie apart)."""
        o = self.options
        search = LatticeSearch(cmap, body.radius, o.search)
        found = search.find(*states, budget.expired, joined=refining)
        run.stats.iterations += found.expansions
        if found.timed_out:
            return _TIMED_OUT
        if found.states is None:
            return None
        ends = [problem.start, *search.poses(found.states), problem.goal]
        path = shortcut(cmap, ends, checks.exact, o.connect_radius, checks.coal)
        if o.corner_radius > 0:
            path = round_corners(
                cmap,
                path,
                o.corner_radius,
                exact=checks.exact,
                coal=checks.coal,
                near=o.connect_radius,
            )
        return path

    def _maps(self, problem: MotionProblem, body: Body) -> Iterator[tuple[CSpaceMap, bool]]:
        """The maps searched, in turn, and whether each covers the whole room: for a local
        problem, first a map of ``cell`` over the window of the room within ``local_m`` of its
        start and goal (built for this query alone: a replan's held chair sits in the hands as
        it really is, a body no map was built for); then the room's, coarse first."""
        o = self.options
        if problem.local_m is not None:
            a, b = problem.start, problem.goal
            grow = problem.local_m
            lo = (min(a.x, b.x) - grow, min(a.y, b.y) - grow)
            hi = (max(a.x, b.x) + grow, max(a.y, b.y) + grow)
            room, window = self._window(problem, o.cell, lo, hi)
            if window != room:
                yield self._window_map(problem, body, window), False
        cells = self.cells()[:1] if _coarse_only(problem) else self.cells()
        for cell in cells:
            yield map_for(problem.world, body, cell, o.headings), True

    def _left_out(self) -> str:
        """What a first try (``MotionProblem.first_try``) leaves out where the map of ``cell``
        has no path and cannot prove that none exists: the finer map and the fallback."""
        o = self.options
        left = [] if o.fine_cell is None else [f"the {o.fine_cell * 100:.1f} cm map"]
        if o.fallback == "ompl":
            left.append("OMPL")
        return " and ".join(left)

    def _window_map(self, problem: MotionProblem, body: Body, window: Lattice) -> CSpaceMap:
        """The map of ``body`` over ``window`` (a window of the room's lattice), built for one
        query: its counts read from the room's map on the same cells where that is kept."""
        kept = cached_map(problem.world, body, window.cell, window.headings)
        return CSpaceMap(problem.world, body, window, room=kept)

    def _window(
        self,
        problem: MotionProblem,
        cell: float,
        lo: tuple[float, float],
        hi: tuple[float, float],
    ) -> tuple[Lattice, Lattice]:
        """The room's lattice of ``cell`` [m] and its window of the cells that the box from
        corner ``lo`` to corner ``hi`` ([m], [m]) meets."""
        room = Lattice.over(problem.world.bounds, cell, self.options.headings)
        iy0, ix0 = room.cell_of(*lo)
        iy1, ix1 = room.cell_of(*hi)
        return room, room.sub(iy0, iy1 + 1, ix0, ix1 + 1)

    def _refined(
        self,
        problem: MotionProblem,
        body: Body,
        path: list[Pose2],
        checks: _Checks,
        budget: Budget,
        run: PlannerRun,
    ) -> list[Pose2]:
        """``path`` (found on the map of ``cell``), or a shorter one on a map of ``fine_cell``
        where ``path`` is more than ``refine_ratio`` times as long as the straight line (the
        coarse map's margins may have closed a shorter way): a map of ``fine_cell`` over the
        ellipse that holds every shorter path (foci the start and the goal), built for this
        query (read from the room's map of ``fine_cell`` where that is kept); where that
        ellipse holds more than half the room, the room's map of ``fine_cell`` (kept for the
        next queries), if it has at most ``_REFINE_STATES`` states or is built already."""
        o = self.options
        if o.refine_ratio is None or o.fine_cell is None:
            return path
        a, b = problem.start, problem.goal
        length, gap = path_length(path), a.distance(b)
        if length <= o.refine_ratio * gap:
            return path  # (within the ratio of any path)
        # the ellipse |p - a| + |p - b| <= length: its axis-aligned bounds
        major, minor = length / 2, math.sqrt(max(length**2 - gap**2, 0.0)) / 2
        ux, uy = ((b.x - a.x) / gap, (b.y - a.y) / gap) if gap > 1e-9 else (1.0, 0.0)
        ex, ey = math.hypot(major * ux, minor * uy), math.hypot(major * uy, minor * ux)
        mx, my = (a.x + b.x) / 2, (a.y + b.y) / 2
        room, window = self._window(problem, o.fine_cell, (mx - ex, my - ey), (mx + ex, my + ey))
        if window.nx * window.ny * 2 <= room.nx * room.ny:
            cmap: CSpaceMap | None = self._window_map(problem, body, window)
        elif room.nx * room.ny * room.headings <= _REFINE_STATES:
            cmap = map_for(problem.world, body, o.fine_cell, o.headings)
        else:  # (a large room's finer map: only where it is built already)
            cmap = cached_map(problem.world, body, o.fine_cell, o.headings)
        if cmap is None:
            return path
        start = self._join(cmap, problem, body, a)
        goal = self._join(cmap, problem, body, b)
        if start is None or goal is None or budget.expired():
            return path
        better = self._path_on(
            cmap, problem, body, (start, goal), checks, budget, run, refining=True
        )
        if not isinstance(better, list) or path_length(better) >= length:
            return path
        run.stats.extra["refined_cell_m"] = o.fine_cell
        return better

    def cells(self) -> tuple[float, ...]:
        """The cell sizes [m] of the maps tried, coarse first."""
        o = self.options
        return (o.cell,) if o.fine_cell is None else (o.cell, o.fine_cell)

    def _join(
        self, cmap: CSpaceMap, problem: MotionProblem, body: Body, pose: Pose2
    ) -> _State | None:
        """The lattice state ``pose`` joins: its own if free, else the nearest free one within
        ``connect_radius`` that a straight motion (checked with coal) reaches."""
        lat = cmap.lattice
        k, iy, ix = lat.state_of(pose)
        if cmap.is_free(k, iy, ix):
            return k, iy, ix
        reach = math.ceil(self.options.connect_radius / lat.cell)
        span = np.arange(-reach, reach + 1)
        dk, dy, dx = (a.ravel() for a in np.meshgrid(np.arange(-3, 4), span, span, indexing="ij"))
        kk, rows, cols = (k + dk) % lat.headings, iy + dy, ix + dx
        on = (rows >= 0) & (rows < lat.ny) & (cols >= 0) & (cols < lat.nx)
        kk, rows, cols = kk[on], rows[on], cols[on]
        free = cmap.free[kk, rows, cols]
        kk, rows, cols = kk[free], rows[free], cols[free]
        if not len(kk):
            return None
        # the cost of the joining motion: its length plus the body radius times its turn
        radius, c = body.radius, lat.cell
        gap = np.hypot(lat.x0 + (cols + 0.5) * c - pose.x, lat.y0 + (rows + 0.5) * c - pose.y)
        yaw = np.remainder(kk * lat.dtheta + math.pi, 2 * math.pi) - math.pi
        turn = np.abs(np.remainder(pose.yaw - yaw + math.pi, 2 * math.pi) - math.pi)
        cost = gap + radius * turn
        limit = self.options.connect_radius + radius * 3 * lat.dtheta
        coll = problem.world.collision
        for i in np.argsort(cost, kind="stable")[:24]:
            if cost[i] > limit:
                break
            state = int(kk[i]), int(rows[i]), int(cols[i])
            if coll.path_free(body, [pose, lat.pose_of(*state)]):
                return state
        return None

    def _unreachable(
        self, cmap: CSpaceMap, problem: MotionProblem
    ) -> tuple[str, tuple[str, ...]] | None:
        """Why no motion joins the start and the goal, and the obstacles that close off the
        smaller side, if the map proves it (a first try with a held chair: by the disc test
        alone); ``None`` when it cannot."""
        proof = separation(cmap, problem.start, problem.goal, not _coarse_only(problem))
        if proof is None:
            return None
        which, region = proof
        names = enclosing(cmap, region)
        closed = ", ".join(names) if names else "the room"
        side = "start" if which == "a" else "goal"
        return f"unreachable: the {side} is enclosed by {closed}", names


def _coarse_only(problem: MotionProblem) -> bool:
    """Whether ``problem`` stops after the map of ``cell``: a first try with a held chair (the
    robot's own finer map is one map, kept for the whole solve; a held chair's are several,
    of a larger body, and OMPL with a chair in hand seldom succeeds)."""
    return problem.first_try and problem.held is not None


def _deduplicated(path: list[Pose2]) -> list[Pose2]:
    """``path`` without poses equal to the one before."""
    out = path[:1]
    for p in path[1:]:
        if not p.is_close(out[-1], 1e-9, 1e-9):
            out.append(p)
    return out
