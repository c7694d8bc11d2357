"""The planning benchmark (``tamp-chairs bench planning``): every motion query of a solve of
each room, timed, and every move of the plans measured.

Per room (each ``domains/*.yaml``, seed 0, default solve config, no physics):

- every base-planner call is timed (``query_ms``: its wall time, map updates included;
  ``unreachable_ms``: those answered ``UNREACHABLE``, and the probes: the robot at its start
  sent behind each chair of the room as loaded, that chair set down 1 mm aside before each
  query so that the proof is redone on a just-updated map; the solve itself rarely asks,
  since the posture selection leaves unreachable candidates out on the same proof);
- the path of every successful query is compared with the shortest path on a 2.5 cm lattice
  of the same body in the same room (the conservative 2.5 cm map, 8 neighbours, 72 headings,
  turns all but free): ``detour`` = path length / that length (an 8-connected grid path is up
  to 8 % longer than the straight line, so a shortcut path can come out below 1); its maps
  are kept apart from the planners', so that each query is timed as in a solve;
- every move of the plan (approach, transport, re-grasp) is resampled every 5 cm and its
  reversals counted (two successive steps whose directions differ by more than 115 deg);
- the maps: the longest full build (``map_build_ms``, of the largest room) and the mean local
  update after a chair moves (``map_update_ms``);
- the work: the planners' iterations (the lattice's A* expansions, the local method's steps,
  OMPL's iterations) and collision checks over every query (``planner_iterations``,
  ``collision_checks``); unlike the times they are the same from run to run of the same code,
  so two commits can be compared in any hour;
- the machine: the time of a fixed pure-Python loop before and after the rooms
  (``machine_ms_before``, ``machine_ms_after``; see :func:`machine_ms`), so that figures taken
  on a shared machine, whose speed changes from hour to hour, can be read side by side.

The last line of ``--json`` output is one JSON object of the figures.
"""

from __future__ import annotations

import json
import math
import statistics
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tamp_chairs.cspace import CSpaceMap, MapStore, map_for, maps_of
from tamp_chairs.cspace.search import LatticeSearch, SearchOptions, free_cell_near
from tamp_chairs.errors import InputError
from tamp_chairs.geometry import Pose2, World, path_length
from tamp_chairs.planning import BasePlanner, Budget, MotionProblem, MotionResult, Status

if TYPE_CHECKING:
    from tamp_chairs.solve import SolveConfig

__all__ = ["MOVE_ACTIONS", "REVERSAL_DEG", "machine_ms", "reference_length", "reversals", "run"]

#: The actions whose base path a planner made (the moves measured).
MOVE_ACTIONS = ("approach", "transport", "regrasp")
#: Two successive 5 cm steps whose directions differ by more than this are a reversal [deg].
REVERSAL_DEG = 115.0
_REFERENCE_CELL = 0.025
#: The reference maps: kept apart from the planners' (which would otherwise read them, and
#: bring them up to date inside the queries timed).
_REFERENCES = MapStore()
_STEP = 0.05


@dataclass
class _Query:
    ms: float
    status: Status
    length: float
    reference: float | None
    iterations: int
    checks: int


@contextmanager
def _recording(
    queries: list[_Query], worlds: list[World], spent: list[float], reference: bool
) -> Iterator[None]:
    """Every base-planner call inside the block is timed and recorded (its reference length
    is computed after the timing; ``spent[0]`` adds up the time [s] that took)."""
    original = BasePlanner.solve
    depth = [0]  # a planner's own fallback call is part of its query, not one of its own

    def solve(self: BasePlanner, problem: MotionProblem, budget: Budget) -> MotionResult:
        depth[0] += 1
        t0 = time.perf_counter()
        try:
            result = original(self, problem, budget)
        finally:
            depth[0] -= 1
        ms = (time.perf_counter() - t0) * 1e3
        if depth[0]:
            return result
        t1 = time.perf_counter()
        ref = reference_length(problem) if result and reference else None
        stats = result.stats
        length = path_length(result.path)
        queries.append(
            _Query(ms, result.status, length, ref, stats.iterations, stats.collision_checks)
        )
        spent[0] += time.perf_counter() - t1
        if not any(w is problem.world for w in worlds):
            worlds.append(problem.world)
        return result

    setattr(BasePlanner, "solve", solve)  # noqa: B010 (a method, patched for the block only)
    try:
        yield
    finally:
        setattr(BasePlanner, "solve", original)  # noqa: B010


def reference_length(problem: MotionProblem) -> float | None:
    """The shortest path [m] from the start to the goal of ``problem`` on a 2.5 cm lattice of
    the moving body (the conservative map, 8 neighbours and 72 headings, turns all but free),
    from the free states nearest the two ends; ``None`` when the lattice has no path."""
    body = problem.moving_body()
    cmap: CSpaceMap = _REFERENCES.map_for(problem.world, body, _REFERENCE_CELL)
    lat = cmap.lattice
    ends = []
    extra = 0.0
    for pose in (problem.start, problem.goal):
        k = lat.heading_of(pose.yaw)
        cell = free_cell_near(cmap, pose, 0.3, k)
        if cell is None:
            return None
        extra += pose.distance(lat.pose_of(k, *cell))
        ends.append((k, *cell))
    options = SearchOptions(
        clearance_weight=0.0,
        turn_weight=1e-3,
        heuristic_weight=1.0,
        field_pool=1,
        max_expansions=2_000_000,
        window_margin=None,  # the shortest path, wherever it goes
    )
    search = LatticeSearch(cmap, body.radius, options)
    found = search.find(ends[0], ends[1], joined=True)  # (the planner's move joins them)
    if found.states is None:
        return None
    return path_length(search.poses(found.states)) + extra


def reversals(points: np.ndarray, step: float = _STEP, limit_deg: float = REVERSAL_DEG) -> int:
    """How many times the polyline ``points`` ``(N, 2)`` [m], resampled every ``step`` [m],
    turns by more than ``limit_deg`` [deg] between two successive steps."""
    if len(points) < 2:
        return 0
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] < 2 * step:
        return 0
    at = np.arange(0.0, s[-1], step)
    xy = np.stack([np.interp(at, s, points[:, 0]), np.interp(at, s, points[:, 1])], axis=1)
    d = np.diff(xy, axis=0)
    d = d[np.linalg.norm(d, axis=1) > 1e-9]
    a, b = d[:-1], d[1:]
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return int(np.count_nonzero(cos < math.cos(math.radians(limit_deg))))


def _room(
    path: Path, seed: int, planner: str | None, reference: bool, config: SolveConfig | None
) -> dict[str, Any]:
    from tamp_chairs.solve import solve

    queries: list[_Query] = []
    worlds: list[World] = []
    spent = [0.0]
    t0 = time.perf_counter()
    with _recording(queries, worlds, spent, reference):
        result = solve(
            path,
            config=config,
            planner=planner,
            seed=seed,
            verify=False,
            topview=False,
            html=False,
        )
    wall = time.perf_counter() - t0
    plan = result.plan
    base = np.array(plan.trajectory.base, float).reshape(-1, 3)
    moves = [a for a in plan.actions if a.type in MOVE_ACTIONS]
    revs = [reversals(base[a.start : a.end + 1, :2]) for a in moves]
    # (the maps of the planners' coarse cells: a solve builds few finer ones, and only for the
    # refinement; scripts/bench_map_builds.py times those)
    maps = [m for w in worlds for m in maps_of(w) if m.lattice.cell > _REFERENCE_CELL]
    updates = sum(m.updates for m in maps)
    summary = result.summary
    arranged = sum(1 for c in summary.chairs if c.status.value == "arranged")
    return {
        "room": path.stem,
        "chairs": f"{arranged}/{len(summary.chairs)}",
        "plan_s": round(float(summary.timings.get("plan", wall)) - spent[0], 3),
        "base_path_m": round(float(summary.base_path_length_m), 2),
        "queries": queries,
        "reversals": revs,
        "build_ms": [m.build_s * 1e3 for m in maps],
        "update_ms": sum(m.update_s for m in maps) * 1e3 / max(updates, 1),
        "area": maps[0].lattice.nx * maps[0].lattice.ny if maps else 0,
        "probes": _probes(path, seed, config),
    }


def _probes(path: Path, seed: int, config: SolveConfig | None) -> list[float]:
    """The time [ms] of every query that the lattice planner (with the options of ``config``
    where it plans with the lattice) answers ``UNREACHABLE`` when the robot, at its start in
    the room as loaded, is sent behind each chair (where p1 stands); that chair is first set
    down 1 mm aside, so every proof starts from a map just updated (its build is not counted:
    that is ``map_build_ms``)."""
    from tamp_chairs import registry
    from tamp_chairs.domain import build_world, load_domain

    domain = load_domain(path, seed=seed)
    world = build_world(domain)
    robot = domain.robot.body()
    options = config.planner_options if config is not None and config.planner == "lattice" else None
    planner = registry.create("planner", "lattice", options)
    map_for(world, robot)
    out = []
    for chair in domain.chairs:
        goal = chair.pose @ Pose2(-0.65, 0.0, 0.0)
        if world.collision.in_collision(robot, goal) or not world.bounds_contain(robot, goal):
            continue
        _, body, pose = next(b for b in world.collision.bodies() if b[0] == chair.id)
        # the chair set down 1 mm aside: a new revision whose map is updated and the proof
        # redone (set down where it stood, it would leave the map as it was)
        world.add(chair.id, body, Pose2(pose.x + 0.001, pose.y, pose.yaw))
        problem = MotionProblem(world, robot, domain.robot.start, goal)
        t0 = time.perf_counter()
        result = planner.solve(problem, Budget())
        if result.status is Status.UNREACHABLE:
            out.append((time.perf_counter() - t0) * 1e3)
    return out


def _pct(values: Sequence[float], q: float) -> float | None:
    return None if not values else float(np.percentile(np.asarray(values, float), q))


def machine_ms(repeats: int = 3) -> float:
    """The machine's speed: the least time [ms] of ``repeats`` runs of a fixed pure-Python
    loop (a million additions; 26-52 ms on this project's 2-core machine in a fast hour)."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        total = 0
        for i in range(1_000_000):
            total += i
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def run(
    json_out: bool = False,
    rooms: Sequence[str | Path] | None = None,
    seed: int = 0,
    planner: str | None = None,
    reference: bool = True,
    config: SolveConfig | None = None,
) -> dict[str, Any]:
    """Run the benchmark over ``rooms`` (default: every ``domains/*.yaml``) with ``planner``
    (default: the solve's default) and the solve ``config`` (default: the default config),
    print a line per room and, with ``json_out``, the figures as the last line; return the
    figures.  ``reference=False`` skips the 2.5 cm reference paths (no detour figures, a
    faster run)."""
    if rooms is None:
        rooms = sorted(Path("domains").glob("*.yaml"))
        if not rooms:
            where = Path.cwd() / "domains"
            raise InputError(f"no rooms to benchmark: no {where}/*.yaml (run it in the project)")
    before = machine_ms()
    out = [_room(Path(r), seed, planner, reference, config) for r in rooms]
    after = machine_ms()
    queries = [q for r in out for q in r["queries"]]
    ms = [q.ms for q in queries]
    unreachable = [q.ms for q in queries if q.status is Status.UNREACHABLE]
    unreachable += [ms for r in out for ms in r["probes"]]
    detours = [q.length / q.reference for q in queries if q.reference and q.reference > 0.05]
    revs = [n for r in out for n in r["reversals"]]
    largest = max(out, key=lambda r: r["area"])
    for r in out:
        d = [q.length / q.reference for q in r["queries"] if q.reference and q.reference > 0.05]
        print(
            f"{r['room']:>14}: {r['chairs']} chairs, plan {r['plan_s']:.2f} s, base path "
            f"{r['base_path_m']:.1f} m, {len(r['queries'])} queries (median "
            f"{statistics.median([q.ms for q in r['queries']] or [0]):.1f} ms), detour median "
            f"{statistics.median(d or [1.0]):.3f} max {max(d or [1.0]):.3f}, reversals "
            f"{sum(r['reversals'])} in {len(r['reversals'])} moves"
        )
    figures = {
        "rooms": len(out),
        "queries": len(queries),
        "query_ms_median": _round(_pct(ms, 50)),
        "query_ms_p90": _round(_pct(ms, 90)),
        "unreachable_ms_max": _round(max(unreachable, default=None)),
        "unreachable_queries": len(unreachable),
        "detour_median": _round(_pct(detours, 50), 4),
        "detour_p90": _round(_pct(detours, 90), 4),
        "detour_max": _round(max(detours, default=None), 4),
        "moves_within_1_1": _round(
            sum(1 for d in detours if d <= 1.1) / len(detours) if detours else None, 4
        ),
        "reversals_per_move": _round(sum(revs) / len(revs) if revs else None, 4),
        "map_build_ms": _round(max(largest["build_ms"], default=None)),
        "map_update_ms": _round(statistics.mean([r["update_ms"] for r in out])),
        "plan_s_total": _round(sum(r["plan_s"] for r in out), 3),
        "planner_iterations": sum(q.iterations for q in queries),
        "collision_checks": sum(q.checks for q in queries),
        "machine_ms_before": _round(before, 1),
        "machine_ms_after": _round(after, 1),
    }
    if json_out:
        print(json.dumps(figures))
    return figures


def _round(value: float | None, digits: int = 2) -> float | None:
    return None if value is None else round(value, digits)
