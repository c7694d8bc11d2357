"""The configuration-space map and the searches on it: a free state is free, a surely occupied
state is occupied, heights are kept, local updates equal a rebuild, and the lattice planner
finds short paths and proves unreachable goals."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tamp_chairs.cspace import CSpaceMap, Lattice, map_for, proofs
from tamp_chairs.cspace.fields import ReachField
from tamp_chairs.cspace.grid import rect_touches
from tamp_chairs.cspace.kernels import BodyKernels, overlaps
from tamp_chairs.cspace.proofs import LATTICE_MOVES, components, lattice_components, split
from tamp_chairs.cspace.search import LatticeSearch, SearchOptions, cost_to_go
from tamp_chairs.cspace.smoothing import segment_free
from tamp_chairs.domain import build_world, load_domain
from tamp_chairs.geometry import Body, Box2, Part, Pose2, World
from tamp_chairs.planning import Budget, LatticePlanner, MotionProblem, Status
from tamp_chairs.planning_bench import reversals
from tests.conftest import DOMAINS, walled_world

ROBOT = Body.box("robot", 0.72, 0.45, 1.5)


def _carrying() -> Body:
    """A robot with a chair-like low box in front (passes under a table top) and a tall back."""
    seat = Part(Box2(Pose2(0.65, 0.0, 0.0), 0.5, 0.5), 0.0, 0.47)
    back = Part(Box2(Pose2(0.42, 0.0, 0.0), 0.06, 0.5), 0.39, 0.9)
    return Body("carrying", (*ROBOT.parts, seat, back), Box2(Pose2(0.26, 0, 0), 1.3, 0.5))


def _random_poses(cmap: CSpaceMap, states: np.ndarray, rng: np.random.Generator) -> list[Pose2]:
    """A random pose inside the cell and heading bin of each state ``(k, iy, ix)``."""
    lat = cmap.lattice
    out = []
    for k, iy, ix in states:
        c = lat.pose_of(int(k), int(iy), int(ix))
        h = lat.cell / 2
        out.append(
            Pose2(
                c.x + rng.uniform(-h, h),
                c.y + rng.uniform(-h, h),
                c.yaw + rng.uniform(-lat.dtheta / 2, lat.dtheta / 2),
            )
        )
    return out


@pytest.fixture(scope="module")
def school_world() -> World:
    return build_world(load_domain(DOMAINS / "school.yaml", seed=0))


@pytest.mark.parametrize("body", [ROBOT, _carrying()], ids=["robot", "carrying"])
def test_a_free_state_is_free_and_a_surely_occupied_one_collides(
    school_world: World, body: Body
) -> None:
    cmap = map_for(school_world, body)
    rng = np.random.default_rng(0)
    free = np.argwhere(cmap.free)
    picked = free[rng.choice(len(free), 400, replace=False)]
    for pose in _random_poses(cmap, picked, rng):
        assert not school_world.collision.in_collision(body, pose), pose
        assert school_world.bounds_contain(body, pose), pose
    sure = np.argwhere(components(cmap) == 0)
    picked = sure[rng.choice(len(sure), 400, replace=False)]
    for pose in _random_poses(cmap, picked, rng):
        inside = school_world.bounds_contain(body, pose)
        assert not inside or school_world.collision.in_collision(body, pose), pose
    # and it is not trivially conservative: most states whose centre pose is free are free
    lat = cmap.lattice
    states = np.stack([rng.integers(0, n, 3000) for n in (lat.headings, lat.ny, lat.nx)], axis=1)
    truly = [
        tuple(s)
        for s in states
        if school_world.bounds_contain(body, lat.pose_of(*map(int, s)))
        and not school_world.collision.in_collision(body, lat.pose_of(*map(int, s)))
    ]
    marked = sum(bool(cmap.free[s]) for s in truly)
    assert marked / len(truly) > 0.6


@pytest.mark.parametrize("cell", [0.05, 0.025])
def test_each_part_is_rasterised_near_itself_exactly_as_over_the_whole_kernel(cell: float) -> None:
    # a body with a part far off its origin, turned: each bin's kernel cells must be those of
    # the separating-axis tests over every offset of the kernel
    arm = Part(Box2(Pose2(0.3, -0.5, 0.4), 0.3, 0.08), 0.6, 0.9)
    body = Body("armed", (*_carrying().parts, arm), Box2(Pose2(0.26, 0, 0), 1.3, 1.2))
    heights = ((0.0, 0.02), (0.67, 0.7), (0.0, 1.2))
    lattice = Lattice.over((0.0, 0.0, 4.0, 4.0), cell, 72)
    kernels = BodyKernels(body, lattice, heights)
    r, h = kernels.radius, cell / 2
    offs = np.arange(-r, r + 1) * cell
    ox, oy = np.meshgrid(offs, offs)
    theta = (np.arange(72) * lattice.dtheta)[:, None, None]
    touched = np.zeros((72, 2 * r + 1, 2 * r + 1), bool)
    for part in body.parts:
        if not any(overlaps(z, (part.z_min, part.z_max)) for z in heights):
            continue
        rho = float(np.max(np.linalg.norm(part.box.corners(), axis=1)))
        rot = 2 * rho * math.sin(lattice.dtheta / 4)
        q, a, b = part.box.pose, part.box.length / 2 + rot, part.box.width / 2 + rot
        cx = np.cos(theta) * q.x - np.sin(theta) * q.y
        cy = np.sin(theta) * q.x + np.cos(theta) * q.y
        touched |= rect_touches(cx, cy, theta + q.yaw, a, b, ox, oy, 2 * h)
    union = np.zeros_like(touched)
    for group in kernels.groups:
        union |= group.touch[:, ::-1, ::-1] > 0.5
    assert touched.any() and np.array_equal(union, touched)


def test_heights_a_low_box_passes_under_a_table_top_a_tall_one_does_not() -> None:
    world = World((0, 0, 4, 4))
    top = Part(Box2(Pose2(), 1.2, 0.7), 0.67, 0.70)
    legs = tuple(
        Part(Box2(Pose2(sx * 0.55, sy * 0.3, 0), 0.05, 0.05), 0.0, 0.67)
        for sx in (-1, 1)
        for sy in (-1, 1)
    )
    world.add("T", Body("T", (top, *legs), Box2(Pose2(), 1.2, 0.7)), Pose2(2, 2, 0))
    low = Body.box("low", 0.2, 0.2, 0.5)
    tall = Body.box("tall", 0.2, 0.2, 1.0)
    k, iy, ix = map_for(world, low).lattice.state_of(Pose2(2, 2, 0))
    assert map_for(world, low).is_free(k, iy, ix)
    assert not map_for(world, tall).is_free(k, iy, ix)


def test_a_local_update_equals_a_rebuild_and_touches_only_a_window(school_world: World) -> None:
    body = _carrying()
    cmap = map_for(school_world, body)
    cmap.surely_covered()  # kept up to date by the local updates from now on
    chair = "c0"
    _, chair_body, pose = next(b for b in school_world.collision.bodies() if b[0] == chair)
    total = cmap.free.size
    try:
        school_world.remove(chair)
        t0 = time.perf_counter()
        cmap = map_for(school_world, body)
        assert cmap.updates >= 1
        assert cmap.update_states < total / 4
        fresh = CSpaceMap(school_world, body, cmap.lattice)
        assert np.array_equal(cmap.free, fresh.free)
        assert np.array_equal(cmap.surely_covered(), fresh.surely_covered())
        assert time.perf_counter() - t0 < 30  # (not a speed test: a rebuild loop would hang)
    finally:
        school_world.add(chair, chair_body, pose.__class__(pose.x + 0.3, pose.y, pose.yaw))
    moved = map_for(school_world, body)
    again = CSpaceMap(school_world, body, moved.lattice)
    assert np.array_equal(moved.free, again.free)
    assert np.array_equal(moved.surely_covered(), again.surely_covered())
    school_world.add(chair, chair_body, pose)


def _same_inside_the_ring(window: np.ndarray, whole: np.ndarray) -> bool:
    """The free states of a window's map are the whole map's there, but for its outer ring
    of cells, where none is free; whether the whole map has free states there."""
    assert np.array_equal(window[:, 1:-1, 1:-1], whole[:, 1:-1, 1:-1])
    ring = np.ones(window.shape[1:], bool)
    ring[1:-1, 1:-1] = False
    assert not window[:, ring].any()
    return bool(whole[:, ring].any())


def test_the_map_of_a_window_is_the_whole_maps_there(school_world: World) -> None:
    """A map built over a window of the room holds, in its padding, the obstacles that stand
    there: its free and surely covered states are the whole map's over the window, at the
    room's walls and in its middle, and stay so through a local update; but for its outer
    ring of cells, which is never free (a search never steps off the window)."""
    body = _carrying()
    whole = map_for(school_world, body)
    room = whole.lattice
    windows = [(30, 95, 12, 140), (0, 40, 0, 50), (room.ny - 25, room.ny, room.nx - 60, room.nx)]
    for i, (iy0, iy1, ix0, ix1) in enumerate(windows):
        part = CSpaceMap(school_world, body, room.sub(iy0, iy1, ix0, ix1))
        assert part.lattice.shape == (room.headings, iy1 - iy0, ix1 - ix0)
        assert part.free.any() and not part.free.all()
        ring_free = _same_inside_the_ring(part.free, whole.free[:, iy0:iy1, ix0:ix1])
        assert ring_free or i > 0  # (the first lies in the middle of the room)
        assert np.array_equal(part.surely_covered(), whole.surely_covered()[:, iy0:iy1, ix0:ix1])
    part = CSpaceMap(school_world, body, room.sub(*windows[0]))
    chair = "c0"
    _, chair_body, pose = next(b for b in school_world.collision.bodies() if b[0] == chair)
    try:
        school_world.remove(chair)
        part.sync()
        assert part.updates >= 1
        fresh = map_for(school_world, body)
        iy0, iy1, ix0, ix1 = windows[0]
        _same_inside_the_ring(part.free, fresh.free[:, iy0:iy1, ix0:ix1])
    finally:
        school_world.add(chair, chair_body, pose)
    with pytest.raises(ValueError, match="aligned"):
        CSpaceMap(school_world, body, Lattice(room.x0 + 0.01, room.y0, 0.05, 10, 10, 72))


def test_a_window_read_from_the_kept_room_map_is_the_one_built_and_follows_the_world(
    school_world: World,
) -> None:
    body = _carrying()
    whole = map_for(school_world, body)
    chair = "c0"
    _, chair_body, pose = next(b for b in school_world.collision.bodies() if b[0] == chair)
    iy, ix = whole.lattice.cell_of(pose.x, pose.y)
    sub = whole.lattice.sub(iy - 40, iy + 40, ix - 50, ix + 50)  # (round the chair)
    read = CSpaceMap(school_world, body, sub, room=whole)
    built = CSpaceMap(school_world, body, sub)
    assert read.free.any() and np.array_equal(read.free, built.free)
    assert np.array_equal(read.surely_covered(), built.surely_covered())
    try:
        school_world.remove(chair)
        # the room map is a revision behind (not synced): a window must not read its counts
        stale = CSpaceMap(school_world, body, sub, room=whole)
        now = CSpaceMap(school_world, body, sub)
        assert not np.array_equal(now.free, built.free)
        assert np.array_equal(stale.free, now.free)
        read.sync()
        assert read.updates >= 1 and np.array_equal(read.free, now.free)
        # nor the map of another body
        robot_map = CSpaceMap(school_world, ROBOT, sub, room=map_for(school_world, body))
        assert np.array_equal(robot_map.free, CSpaceMap(school_world, ROBOT, sub).free)
    finally:
        school_world.add(chair, chair_body, pose)


def test_a_store_of_its_own_keeps_its_maps_from_the_planners() -> None:
    """The benchmark's reference maps (a :class:`MapStore` of its own) are not the planners'
    to read (``cached_map``), and each store keeps its map up to the world; the reference
    path of a query leaves nothing in the planners' store."""
    from tamp_chairs.cspace import MapStore, cached_map, maps_of

    world = build_world(load_domain(DOMAINS / "school.yaml", seed=0))
    own = MapStore()
    mine = own.map_for(world, ROBOT, 0.025)
    assert own.cached_map(world, ROBOT, 0.025) is mine and own.maps_of(world) == (mine,)
    assert cached_map(world, ROBOT, 0.025) is None and maps_of(world) == ()
    theirs = map_for(world, ROBOT, 0.025)
    assert theirs is not mine and maps_of(world) == (theirs,)
    world.remove("c0")
    assert own.map_for(world, ROBOT, 0.025).revision == world.revision
    assert mine.updates >= 1 and theirs.revision < world.revision
    # the benchmark's reference path builds its map in its own store
    from tamp_chairs.planning_bench import reference_length

    other = build_world(load_domain(DOMAINS / "school.yaml", seed=0))
    problem = MotionProblem(other, ROBOT, Pose2(1.0, 1.0, 0.0), Pose2(1.8, 1.2, 0.0))
    assert reference_length(problem) is not None and maps_of(other) == ()


def test_surely_covered_counts_of_a_window_are_the_whole_maps() -> None:
    """Counted over a window alone (the whole map's counts not built), or read from the
    whole map's: the same counts."""
    world = build_world(load_domain(DOMAINS / "school.yaml", seed=0))
    cmap = CSpaceMap(world, _carrying(), Lattice.over(world.bounds, 0.05, 72))
    rows, cols = slice(30, 95), slice(12, 140)
    window = cmap.surely_covered_in(rows, cols).copy()
    assert cmap.kept_surely_covered() is None  # counted for the window only
    assert window.any() and not window.all()
    assert np.array_equal(window, cmap.surely_covered()[:, rows, cols])
    assert np.array_equal(cmap.surely_covered_in(rows, cols), window)


def test_a_chair_set_down_where_it_stood_since_the_last_sync_costs_no_update() -> None:
    """Lifted and set down at the same pose between two syncs (a sequencer's alternative that
    failed): the map is left as it is, and still equals a map built afresh; a chair set down
    elsewhere is updated as before."""
    world = build_world(load_domain(DOMAINS / "school.yaml", seed=0))
    cmap = CSpaceMap(world, ROBOT, Lattice.over(world.bounds, 0.05, 72))
    _, body, pose = next(b for b in world.collision.bodies() if b[0] == "c0")
    before = cmap.free.copy()
    world.remove("c0")
    world.add("c0", body, pose)
    cmap.sync()
    assert cmap.revision == world.revision and cmap.updates == 0
    assert np.array_equal(cmap.free, before)
    world.remove("c0")
    world.add("c0", body, pose @ Pose2(0.4, 0.0, 0.5))
    cmap.sync()
    assert cmap.updates == 2
    fresh = CSpaceMap(world, ROBOT, Lattice.over(world.bounds, 0.05, 72))
    assert not np.array_equal(cmap.free, before) and np.array_equal(cmap.free, fresh.free)


def test_labels_are_built_again_only_for_an_arrangement_not_seen_just_before() -> None:
    """A chair lifted and set down where it stood brings back the labels built for the room
    as it was (the refinement of a chair lifts it once per alternative); a chair set down
    elsewhere gets labels of its own, equal to a map's built afresh."""
    world = build_world(load_domain(DOMAINS / "school.yaml", seed=0))
    cmap = map_for(world, ROBOT)
    built: list[int] = []

    def build() -> np.ndarray:
        built.append(1)
        return components(cmap).copy()

    def labels() -> np.ndarray:
        return cmap.derived("test-labels", build)

    _, chair_body, pose = next(b for b in world.collision.bodies() if b[0] == "c0")
    first = labels()
    world.remove("c0")
    lifted = labels()
    world.add("c0", chair_body, pose)
    assert labels() is first and cmap.fresh("test-labels") is first
    world.remove("c0")
    assert labels() is lifted and len(built) == 2
    world.add("c0", chair_body, Pose2(pose.x + 0.4, pose.y, pose.yaw))
    moved = labels()
    assert len(built) == 3
    assert np.array_equal(moved, components(CSpaceMap(world, ROBOT, cmap.lattice)))


def test_what_the_search_derives_is_updated_locally_to_what_a_rebuild_gives(
    school_world: World,
) -> None:
    """The penalties, the field's graph and the penalty list follow the map's local updates
    (not rebuilt) and equal those of a map built afresh; so do the cost-to-go fields."""
    from tamp_chairs.cspace import fields as search

    body, o = _carrying(), SearchOptions()
    cmap = map_for(school_world, body)
    LatticeSearch(cmap, body.radius, o)  # the penalties and their list
    cost_to_go(cmap, (40, 40), o)  # the graph
    moved = [b for b in school_world.collision.bodies() if b[0] in ("c0", "c3")]
    try:
        for name, _, _ in moved:
            school_world.remove(name)
        name, chair, pose = moved[0]
        school_world.add(name, chair, Pose2(pose.x + 0.4, pose.y - 0.2, pose.yaw + 0.5))
        cmap = map_for(school_world, body)
        fresh = CSpaceMap(school_world, body, cmap.lattice)

        def rebuilt() -> Any:
            raise AssertionError("rebuilt, not updated")

        key = f"{o}"
        pen = cmap.derived(
            f"penalty{key}", rebuilt, lambda v, w: search._penalty_update(cmap, o, v, w)
        )
        assert np.array_equal(pen, search._penalty(fresh, o))
        graph = cmap.derived(
            f"graph{key}", rebuilt, lambda g, w: search._graph_update(cmap, o, g, w)
        )
        again = search._graph(fresh, o)
        assert np.array_equal(graph.data, again.data)
        assert np.array_equal(graph.indices, again.indices)
        values = cmap.derived(
            f"penalty-list{key}", rebuilt, lambda v, w: search._list_update(cmap, o, pen, v, w)
        )
        assert values == pen.ravel().tolist()
        for goal in ((40, 40), (20, 120), (90, 60)):
            assert np.array_equal(cost_to_go(cmap, goal, o), cost_to_go(fresh, goal, o))
    finally:
        for name, chair, pose in moved:
            if name in school_world.names():
                school_world.remove(name)
            school_world.add(name, chair, pose)


def test_the_window_search_finds_the_cheapest_lattice_path_as_a_star_does(
    school_world: World, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The compiled search of a region returns a chain of lattice moves between free states,
    as cheap as the exact A* (heuristic weight 1) finds when the region is the room."""
    from tamp_chairs.cspace import window
    from tamp_chairs.cspace.window import window_path

    monkeypatch.setattr(window, "MAX_WINDOW_STATES", 10**8)

    body = _carrying()
    cmap = map_for(school_world, body)
    lat = cmap.lattice
    o = SearchOptions(heuristic_weight=1.0, field_pool=1, window_margin=None)  # exact A*
    search = LatticeSearch(cmap, body.radius, o)
    pen = search._penalty
    turn = o.turn_weight * body.radius * lat.dtheta
    rng = np.random.default_rng(3)
    free = np.argwhere(cmap.free)
    nyx = lat.ny * lat.nx

    def cost(states: tuple[int, ...]) -> float:
        total = 0.0
        for a, b in itertools.pairwise(states):
            (ka, ra), (kb, rb) = divmod(a, nyx), divmod(b, nyx)
            (ya, xa), (yb, xb) = divmod(ra, lat.nx), divmod(rb, lat.nx)
            assert cmap.free[ka, ya, xa] and cmap.free[kb, yb, xb]
            if ka != kb:
                assert (ya, xa) == (yb, xb) and (ka - kb) % lat.headings in (1, lat.headings - 1)
                total += turn
            else:
                assert max(abs(ya - yb), abs(xa - xb)) == 1
                step = lat.cell * math.hypot(ya - yb, xa - xb)
                total += step * (1.0 + 0.5 * (pen[ya, xa] + pen[yb, xb]))
        return total

    compared = 0
    for _ in range(6):
        a, b = (tuple(int(v) for v in free[i]) for i in rng.integers(0, len(free), 2))
        start, goal = (a[0], a[1], a[2]), (b[0], b[1], b[2])
        found = search.find(start, goal)
        states = window_path(cmap, pen, turn, start, goal, np.ones((lat.ny, lat.nx), bool))
        if found.states is None:
            continue
        assert states is not None
        assert states[0] == (start[0] * lat.ny + start[1]) * lat.nx + start[2]
        assert states[-1] == (goal[0] * lat.ny + goal[1]) * lat.nx + goal[2]
        assert cost(states) == pytest.approx(cost(found.states), rel=1e-9)
        compared += 1
    assert compared >= 3


def test_the_window_search_finds_a_path_exactly_where_the_region_joins_the_ends() -> None:
    """A region whose free states do not join the two ends gives no path (its labels say so
    before any graph is built), and one that does gives a path inside it: a wall with a door
    at its north end, the region the whole room or only the cells south of the door."""
    from tamp_chairs.cspace.window import window_path

    world = walled_world((8, 5), {"wall": (0.2, 3.6, 4.0, 1.8)})  # a 1.4 m door at y 3.6-5
    body = Body.box("r", 0.4, 0.3, 1.0)
    cmap = map_for(world, body)
    lat = cmap.lattice
    search = LatticeSearch(cmap, body.radius, SearchOptions())
    pen, turn = search._penalty, body.radius * lat.dtheta
    start, goal = (0, *lat.cell_of(2.0, 1.5)), (0, *lat.cell_of(6.0, 1.5))
    assert cmap.is_free(*start) and cmap.is_free(*goal)
    whole = np.ones((lat.ny, lat.nx), bool)
    south = whole.copy()
    south[lat.cell_of(0.0, 3.0)[0] :, :] = False  # the door's cells left out
    path = window_path(cmap, pen, turn, start, goal, whole)
    assert path is not None
    rows = [(s % (lat.ny * lat.nx)) // lat.nx for s in path]
    assert max(rows) >= lat.cell_of(0.0, 3.6)[0]  # through the door
    assert window_path(cmap, pen, turn, start, goal, south) is None


@pytest.mark.parametrize("lattice_moves", [False, True], ids=["possibly-free", "lattice"])
def test_a_split_decided_on_a_window_is_the_whole_maps(
    lattice_moves: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Two states are joined, or apart with the closed side's cells, exactly as the labels of
    the whole map say, though the answers come from windows round them: in a room cut in two
    by a wall, with a pen in one half (windows of any size, and the whole map's labels not
    kept, so that every answer is a window's)."""
    monkeypatch.setattr(proofs, "_WHOLE", 1.0)
    world = walled_world((9, 5), {"D": (0.2, 5.0, 3.0, 2.5)}, pen=(5.5, 1.5, 7.2, 3.4))
    cmap = map_for(world, ROBOT)
    labels = lattice_components(cmap) if lattice_moves else components(cmap)
    sure = cmap.surely_covered()

    def states(w: tuple[slice, ...]) -> np.ndarray:
        return cmap.free[w] if lattice_moves else sure[w] < 0.5

    rng = np.random.default_rng(3)
    parts = [np.argwhere(labels == n) for n in np.unique(labels[labels > 0])]
    assert len(parts) == 3
    seen: set[frozenset[int]] = set()
    for _ in range(40):
        i, j = (parts[int(n)][rng.integers(len(parts[int(n)]))] for n in rng.choice(3, 2))
        a, b = (int(i[0]), int(i[1]), int(i[2])), (int(j[0]), int(j[1]), int(j[2]))
        structure = LATTICE_MOVES if lattice_moves else None
        got = split(cmap, a, b, states, structure, f"test-{len(seen)}-{a}-{b}")
        seen.add(frozenset((int(labels[a]), int(labels[b]))))
        if labels[a] == labels[b]:
            assert got is None
            continue
        assert got is not None
        side, cells, pocket = got
        closed = labels == labels[a if side == "a" else b]
        assert np.array_equal(cells, closed.any(axis=0))
        # the pocket's states are the closed side's, every one of them
        held = np.zeros_like(closed)
        held[:, pocket.rows, pocket.cols] = pocket.states
        assert np.array_equal(held, closed)
        assert pocket.holds(a) != pocket.holds(b)
    assert len({p for p in seen if len(p) == 2}) == 3  # each pair of the three parts


def test_the_cost_to_go_is_the_travel_distance_and_inf_where_walled_off() -> None:
    world = walled_world((6, 4), {"wall": (0.1, 4.0, 3.0, 2.0)})  # splits the room in two
    cmap = map_for(world, Body.box("r", 0.3, 0.3, 1.0))
    lat = cmap.lattice
    goal = lat.cell_of(1.0, 2.0)
    field = cost_to_go(cmap, goal, SearchOptions(clearance_weight=0.0, field_pool=1))
    near = field[lat.cell_of(1.0, 3.0)]
    assert near == pytest.approx(1.0, rel=0.09)  # 8-connected: at most 8 % over the line
    assert math.isinf(field[lat.cell_of(5.0, 2.0)])


def test_a_field_cut_at_a_reach_answers_as_the_whole_field() -> None:
    """A field computed out to 0.5 m answers near its goal at once, and farther off (or where
    no way leads) as the whole field does: it is computed whole the first time it is asked
    beyond its reach."""
    world = walled_world((6, 4), {"wall": (0.1, 4.0, 3.0, 2.0)})  # splits the room in two
    cmap = map_for(world, Body.box("r", 0.3, 0.3, 1.0))
    lat = cmap.lattice
    goal = lat.cell_of(1.0, 2.0)
    whole = cost_to_go(cmap, goal)
    near, far, walled = lat.cell_of(1.2, 2.1), lat.cell_of(2.5, 0.8), lat.cell_of(5.0, 2.0)
    extra = np.full((3, 3), np.inf)
    extra[1, 1] = 0.25  # (the middle cell alone, 0.25 m more)

    def block(cell: tuple[int, int]) -> tuple[slice, slice]:
        return slice(cell[0] - 1, cell[0] + 2), slice(cell[1] - 1, cell[1] + 2)

    field = ReachField(cmap, goal, reach=0.5)
    assert math.isinf(field.values[far])
    assert field.least(*block(near), np.zeros((3, 3))) == whole[block(near)].min()
    assert field.reach == 0.5  # (nothing beyond the reach asked yet)
    assert field.least(*block(far), extra) == whole[far] + 0.25
    assert math.isinf(field.reach) and np.array_equal(field.values, whole)
    assert math.isinf(ReachField(cmap, goal, reach=0.5).least(*block(walled), extra))


@pytest.mark.parametrize("weight, long_search", [(1.0, 10**9), (1.5, 10**9), (1.5, 2048)])
def test_a_search_whose_field_is_cut_at_a_reach_is_the_whole_fields_search(
    school_world: World, monkeypatch: pytest.MonkeyPatch, weight: float, long_search: int
) -> None:
    """A search reads its heuristic field out to a reach first (``_FIELD_REACH``) and the
    whole field once it takes a state beyond it: the same path after the same expansions as
    with the whole field from the start, also where it runs long (its windows).  The reach
    here: just over the start's cost (any state the search takes farther off widens it)."""
    from tamp_chairs.cspace import search as search_module
    from tamp_chairs.cspace.fields import block_of, pooled_cost_to_go

    monkeypatch.setattr(search_module, "_LONG_SEARCH", long_search)  # (10**9: no windows)
    body = _carrying()
    cmap = map_for(school_world, body)
    lat = cmap.lattice
    options = SearchOptions(heuristic_weight=weight)
    free = np.argwhere(cmap.free)
    rng = np.random.default_rng(5)
    widened = 0
    whole_field = search_module.LatticeSearch._whole_field

    def counted(self: LatticeSearch, *args: Any) -> Any:
        nonlocal widened
        widened += 1
        return whole_field(self, *args)

    monkeypatch.setattr(search_module.LatticeSearch, "_whole_field", counted)
    for _ in range(8):
        a, b = (tuple(int(v) for v in free[i]) for i in rng.integers(0, len(free), 2))
        start, goal = (a[0], a[1], a[2]), (b[0], b[1], b[2])
        monkeypatch.setattr(search_module, "_FIELD_REACH", (0.0, math.inf))  # the whole field
        expected = LatticeSearch(cmap, body.radius, options).find(start, goal)
        field = pooled_cost_to_go(cmap, goal[1:], options).ravel()
        at_start = field[block_of(cmap, options)[start[1] * lat.nx + start[2]]]
        monkeypatch.setattr(search_module, "_FIELD_REACH", (0.0, at_start + 0.05))
        found = LatticeSearch(cmap, body.radius, options).find(start, goal)
        assert (found.states, found.expansions) == (expected.states, expected.expansions)
    assert widened >= (4 if weight == 1.0 else 1)  # (searches that went beyond the reach)


def _ring_world() -> World:
    """An 8 x 8 m room with a closed square of four 2 m high boxes round the middle."""
    return walled_world(
        (8, 8),
        {
            "S": (3.0, 0.2, 4.0, 2.6),
            "N": (3.0, 0.2, 4.0, 5.4),
            "W": (0.2, 3.0, 2.6, 4.0),
            "E": (0.2, 3.0, 5.4, 4.0),
        },
    )


def test_an_enclosed_goal_is_unreachable_at_once_with_the_enclosing_bodies() -> None:
    world = _ring_world()
    problem = MotionProblem(world, ROBOT, Pose2(1.0, 1.0, 0.0), Pose2(4.0, 4.0, 1.0))
    planner = LatticePlanner()
    planner.solve(problem, Budget())  # builds the map; the proof below is what is timed
    t0 = time.perf_counter()
    result = planner.solve(problem, Budget())
    elapsed = time.perf_counter() - t0
    assert result.status is Status.UNREACHABLE
    assert result.stats.extra["enclosing"] == ["E", "N", "S", "W"]
    assert "enclosed by E, N, S, W" in result.message
    assert result.stats.fallbacks == 0  # no OMPL call
    assert elapsed < 5.0  # (generous: proven on the map, not by timing out a sampler)


def test_a_local_problem_is_planned_in_its_window_or_else_over_the_room() -> None:
    """A local motion (a replan) is searched on a map of the window round its start and goal
    first; where the way leaves the window, over the whole room, and the window's edge is no
    proof that the goal is unreachable."""
    world = walled_world((8, 5), {"wall": (0.2, 3.8, 4.0, 1.9)})
    planner = LatticePlanner()
    near = MotionProblem(world, ROBOT, Pose2(1.0, 1.0, 0.0), Pose2(2.5, 1.5, 0.3), local_m=0.8)
    result = planner.solve(near, Budget())
    assert result.status is Status.EXACT and result.stats.extra["local_m"] == 0.8
    assert world.collision.path_free(ROBOT, result.path, 0.02)
    whole = planner.solve(dataclasses.replace(near, local_m=None), Budget())
    assert whole.status is Status.EXACT and "local_m" not in whole.stats.extra
    # round the wall's end at y = 3.8: 2.8 m beyond the window of the straight line
    far = MotionProblem(world, ROBOT, Pose2(1.0, 1.0, 0.0), Pose2(7.0, 1.0, 0.0), local_m=0.8)
    result = planner.solve(far, Budget())
    assert result.status is Status.EXACT and "local_m" not in result.stats.extra
    assert max(p.y for p in result.path) > 3.8
    assert world.collision.path_free(ROBOT, result.path, 0.02)
    with pytest.raises(ValueError, match="local_m"):
        dataclasses.replace(far, local_m=-1.0)


def test_the_lattice_path_goes_round_a_wall_short_smooth_and_collision_free() -> None:
    # a wall with one gap at the top: the path must go through it
    world = walled_world((8, 5), {"wall": (0.2, 3.8, 4.0, 1.9)})
    start, goal = Pose2(1.0, 1.0, 0.0), Pose2(7.0, 1.0, math.pi / 2)
    result = LatticePlanner().solve(MotionProblem(world, ROBOT, start, goal), Budget())
    assert result.status is Status.EXACT
    assert result.path[0] == start and result.path[-1] == goal
    assert world.collision.path_free(ROBOT, result.path, 0.02)
    length = sum(a.distance(b) for a, b in zip(result.path, result.path[1:], strict=False))
    # the shortest way round the wall's end (4.0, 3.8) keeps the robot's half-width off it
    corner = math.hypot(3.0, 2.8 + 0.25) * 2
    assert corner * 0.95 < length < corner * 1.1
    xy = np.array([[p.x, p.y] for p in result.path])
    assert reversals(xy) == 0
    # the corner in the open (past the wall's end, toward the goal) is rounded
    d = np.diff(xy, axis=0)
    d = d[np.linalg.norm(d, axis=1) > 1e-9]
    cos = (
        np.sum(d[:-1] * d[1:], axis=1)
        / np.linalg.norm(d[:-1], axis=1)
        / np.linalg.norm(d[1:], axis=1)
    )
    assert np.count_nonzero(np.degrees(np.arccos(np.clip(cos, -1, 1))) < 10.0) >= 4


@pytest.mark.parametrize("gap", [0.56, 0.58])
def test_a_long_way_round_is_refined_through_a_door_only_the_finer_map_opens(gap: float) -> None:
    """A wall across the room with a door ``gap`` [m] wide on the straight line (the 5 cm
    map's margins close it, the 2.5 cm map's do not) and the wide way round its far end: the
    path found on the 5 cm map goes round (three times the straight line); it is searched
    again on the finer map and goes through the door, collision-free."""
    from tamp_chairs.geometry import path_length
    from tamp_chairs.planning import LatticeOptions

    lo, hi = 2.0 - gap / 2, 2.0 + gap / 2
    world = walled_world(
        (8, 8), {"a": (0.2, lo, 4.0, lo / 2), "b": (0.2, 7 - hi, 4.0, (hi + 7) / 2)}
    )
    problem = MotionProblem(world, ROBOT, Pose2(2.0, 2.0, 0.0), Pose2(6.0, 2.0, 0.0))
    coarse = LatticePlanner(LatticeOptions(refine_ratio=None)).solve(problem, Budget())
    assert coarse.status is Status.EXACT and path_length(coarse.path) > 11.0  # round the end
    refined = LatticePlanner().solve(problem, Budget())
    assert refined.status is Status.EXACT
    assert refined.stats.extra["refined_cell_m"] == 0.025
    assert path_length(refined.path) < 4.1  # through the door
    assert world.collision.path_free(ROBOT, refined.path, 0.02)


def _crossing() -> World:
    """A 10 x 6 m room: an east-west corridor (0.55 m wide, y = 2 m, closed at its west end,
    open at its east end to the room's east side) crossed at x = 5 m by a north-south corridor
    (closed at its south end, open to the room's north side)."""
    return walled_world(
        (10, 6),
        {
            "sw": (4.725, 1.725, 4.725 / 2, 1.725 / 2),
            "se": (8 - 5.275, 1.725, (8 + 5.275) / 2, 1.725 / 2),
            "bottom": (0.55, 0.5, 5.0, 0.25),
            "end": (1.0, 0.55, 0.5, 2.0),
            "nw": (4.725, 4 - 2.275, 4.725 / 2, (4 + 2.275) / 2),
            "ne": (8 - 5.275, 4 - 2.275, (8 + 5.275) / 2, (4 + 2.275) / 2),
        },
    )


def test_a_long_search_that_no_window_holds_searches_the_whole_component_at_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A 1.8 m rod cannot turn where two 0.55 m corridors cross, though it lies free there along
    either: the field leads straight through the crossing, and the way the rod must take (out
    to the north, round to the east side, into the corridor from its open end) is far longer
    than any window round the field's way.  Once the search runs long, the start and the goal
    lie in one component of the lattice, so the compiled search of every cell the field
    reaches finds the way at once, where the A* would flood on to its cap."""
    from tamp_chairs.cspace import search as search_module

    monkeypatch.setattr(search_module, "_LONG_SEARCH", 1024)
    rod = Body.box("rod", 1.8, 0.2, 1.0)
    cmap = map_for(_crossing(), rod, 0.05)
    lat = cmap.lattice
    start, goal = lat.state_of(Pose2(5.0, 3.2, math.pi / 2)), lat.state_of(Pose2(2.5, 2.0, math.pi))
    crossing = cmap.free[:, *lat.cell_of(5.0, 2.0)]
    assert crossing[0] and crossing[lat.headings // 4] and not crossing[lat.headings // 8]
    options = SearchOptions(window_margin=0.1, max_expansions=1500)
    found = LatticeSearch(cmap, rod.radius, options).find(start, goal)
    assert found.states is not None and found.expansions == 1024
    poses = LatticeSearch(cmap, rod.radius, options).poses(found.states)
    assert max(p.y for p in poses) > 4.0 and max(p.x for p in poses) > 8.0  # the way round
    # without the whole component: no window round the field's way holds a way, and the A*
    # runs out at its cap
    narrow = search_module.LatticeSearch._window
    windows: list[bool] = []

    def windows_only(self: LatticeSearch, a: Any, b: Any, to_goal: Any, whole: bool = False) -> Any:
        out = (None, False) if whole else narrow(self, a, b, to_goal)
        windows.append(out[0] is not None)
        return out

    monkeypatch.setattr(search_module.LatticeSearch, "_window", windows_only)
    assert LatticeSearch(cmap, rod.radius, options).find(start, goal).states is None
    assert windows == [False, False]


def _closed_crossing() -> World:
    """:func:`_crossing` with the east end of the east-west corridor closed: its west arm is
    reached only through the crossing, where a long rod cannot turn into it."""
    world = _crossing()
    world.add("plug", Body.box("plug", 0.5, 0.55, 2.0), Pose2(7.75, 2.0, 0))
    return world


def test_pooled_labels_part_only_states_that_no_lattice_path_joins() -> None:
    """The labels of blocks of 2 x 2 cells (:func:`~tamp_chairs.cspace.proofs.lattice_apart`)
    never part two states that the lattice's own labels join, and they do part the rod in the
    closed corridor's west arm from the rod in the rest of the room (a split that the 2D field
    of the cells does not see: the crossing's cells are free at some heading)."""
    rod = Body.box("rod", 1.8, 0.2, 1.0)
    cmap = map_for(_closed_crossing(), rod, 0.05)
    lat = cmap.lattice
    labels = lattice_components(cmap)
    arm = lat.state_of(Pose2(2.5, 2.0, math.pi))
    north = lat.state_of(Pose2(5.0, 3.2, math.pi / 2))
    assert cmap.is_free(*arm) and cmap.is_free(*north) and labels[arm] != labels[north]
    assert proofs.lattice_apart(cmap, arm, north)
    rng = np.random.default_rng(5)
    free = np.argwhere(cmap.free)
    parted = joined = 0
    for _ in range(400):
        i, j = (free[rng.integers(len(free))] for _ in range(2))
        a, b = (int(i[0]), int(i[1]), int(i[2])), (int(j[0]), int(j[1]), int(j[2]))
        apart = proofs.lattice_apart(cmap, a, b)
        if labels[a] == labels[b]:
            assert not apart, (a, b)
            joined += 1
        parted += apart
    assert joined > 50 and parted > 0


def test_a_block_is_free_at_a_heading_where_one_of_its_cells_is() -> None:
    """The blocks of :func:`~tamp_chairs.cspace.proofs.lattice_apart` on a lattice whose sides
    are not multiples of the block (the last blocks hold fewer cells): each block is free at a
    heading exactly where one of its cells is."""
    rng = np.random.default_rng(2)
    free = rng.random((4, 5, 7)) < 0.2
    blocks = proofs._block_free(free)
    side = proofs._POOL
    assert blocks.shape == (4, -(-5 // side), -(-7 // side))
    for k, by, bx in itertools.product(*(range(n) for n in blocks.shape)):
        cells = free[k, by * side : (by + 1) * side, bx * side : (bx + 1) * side]
        assert blocks[k, by, bx] == cells.any()


def test_a_search_into_another_component_ends_at_the_labels_not_after_a_flood() -> None:
    """The rod from the north corridor to the closed corridor's west arm: no lattice path, but
    the field leads through the crossing, so the A* floods the north of the room; once it
    runs long, the labels end it (not ``_LONG_SEARCH`` expansions later), and a second
    search between the same components ends before its first expansion."""
    from tamp_chairs.cspace import search as search_module

    rod = Body.box("rod", 1.8, 0.2, 1.0)
    cmap = map_for(_closed_crossing(), rod, 0.05)
    lat = cmap.lattice
    arm = lat.state_of(Pose2(2.5, 2.0, math.pi))
    options = SearchOptions(window_margin=0.1)
    found = LatticeSearch(cmap, rod.radius, options).find(
        lat.state_of(Pose2(5.0, 3.2, math.pi / 2)), arm
    )
    assert found.states is None and found.expansions == search_module._LABEL_SEARCH
    again = LatticeSearch(cmap, rod.radius, options).find(lat.state_of(Pose2(3.0, 5.0, 0)), arm)
    assert again.states is None and again.expansions == 0


def test_a_refinement_makes_no_labels_to_ask_whether_its_ends_lie_apart(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A search told that its ends are joined (``joined``: a refinement of a coarser map's
    path) makes no labels when it runs long: in the closed crossing it floods on to
    ``_LONG_SEARCH``; and the lattice planner says so of its refinement's search alone (the
    door only the finer map opens)."""
    from tamp_chairs.cspace import search as search_module

    rod = Body.box("rod", 1.8, 0.2, 1.0)
    cmap = map_for(_closed_crossing(), rod, 0.05)
    lat = cmap.lattice
    ends = lat.state_of(Pose2(5.0, 3.2, math.pi / 2)), lat.state_of(Pose2(2.5, 2.0, math.pi))
    found = LatticeSearch(cmap, rod.radius, SearchOptions(window_margin=0.1)).find(
        *ends, joined=True
    )
    assert found.states is None and found.expansions == search_module._LONG_SEARCH
    assert cmap.fresh(proofs.POOLED_LABELS) is None
    asked: list[tuple[float, bool]] = []
    find = LatticeSearch.find

    def recorded(self: LatticeSearch, start: Any, goal: Any, stop: Any, joined: bool) -> Any:
        asked.append((self.cmap.lattice.cell, joined))
        return find(self, start, goal, stop, joined)

    monkeypatch.setattr(LatticeSearch, "find", recorded)
    world = walled_world((8, 8), {"a": (0.2, 1.72, 4.0, 0.86), "b": (0.2, 4.72, 4.0, 4.64)})
    problem = MotionProblem(world, ROBOT, Pose2(2.0, 2.0, 0.0), Pose2(6.0, 2.0, 0.0))
    result = LatticePlanner().solve(problem, Budget())
    assert result.stats.extra["refined_cell_m"] == 0.025
    assert asked == [(0.05, False), (0.025, True)]


def test_a_first_try_leaves_the_finer_map_and_ompl_to_the_full_try(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A wall across the room whose one door (0.56 m) only the 2.5 cm map opens: a first try
    (``first_try``) with a held box stops after the 5 cm map, neither building the finer map
    nor asking OMPL nor trying to prove on the possibly free states, and says what it left
    out; the full try goes through the door, and so does the robot alone at its first try."""
    from tamp_chairs.cspace import cached_map
    from tamp_chairs.planning import HeldChair
    from tamp_chairs.planning.ompl_planner import OmplPlanner

    asked: list[bool] = []
    original = OmplPlanner.solve

    def counted(self: OmplPlanner, problem: MotionProblem, budget: Budget) -> Any:
        asked.append(True)
        return original(self, problem, budget)

    monkeypatch.setattr(OmplPlanner, "solve", counted)
    proofs: list[bool] = []
    window = CSpaceMap.surely_covered_in

    def read(self: CSpaceMap, rows: slice, cols: slice) -> Any:
        proofs.append(True)
        return window(self, rows, cols)

    monkeypatch.setattr(CSpaceMap, "surely_covered_in", read)
    lo, hi = 2.0 - 0.28, 2.0 + 0.28
    world = walled_world(
        (8, 8), {"a": (0.2, lo, 4.0, lo / 2), "b": (0.2, 8 - hi, 4.0, (hi + 8) / 2)}
    )
    held = HeldChair("box", Body.box("box", 0.3, 0.3, 0.5), Pose2(0.55, 0.0, 0.0))
    full = MotionProblem(world, ROBOT, Pose2(2.0, 2.0, 0.0), Pose2(6.0, 2.0, 0.0), held)
    body = full.moving_body()
    first = LatticePlanner().solve(dataclasses.replace(full, first_try=True), Budget())
    assert first.status is Status.TIMEOUT
    assert first.stats.extra["left_out"] == "the 2.5 cm map and OMPL"
    assert "left to a later try" in first.message
    assert cached_map(world, body, 0.025) is None and not asked and first.stats.fallbacks == 0
    assert not proofs  # (the possibly free states are left to the full try's proof)
    result = LatticePlanner().solve(full, Budget())
    assert result.status is Status.EXACT and result.stats.extra["cell_m"] == 0.025
    assert proofs  # (on the 5 cm map, before the finer one)
    assert "left_out" not in result.stats.extra
    assert world.collision.path_free(body, result.path, 0.02)
    alone = dataclasses.replace(full, held=None, first_try=True)
    result = LatticePlanner().solve(alone, Budget())
    assert result.status is Status.EXACT and result.stats.extra["cell_m"] == 0.025


def test_shortcuts_past_an_obstacle_are_taken_where_coal_finds_them_free() -> None:
    """Round a wall's end, the map's margins keep the shortcut path off the corner by more
    than the body needs; with ``coal_shortcuts`` a straight motion the map rejects is taken
    where coal finds it free, so the path comes closer to the shortest way round (the
    benchmark's 2.5 cm reference), and stays collision-free."""
    from tamp_chairs.geometry import path_length
    from tamp_chairs.planning import LatticeOptions
    from tamp_chairs.planning_bench import reference_length

    world = walled_world((8, 5), {"wall": (0.2, 3.8, 4.0, 1.9)})
    problem = MotionProblem(world, ROBOT, Pose2(1.0, 1.0, 0.0), Pose2(7.0, 1.0, 0.0))
    lengths = {}
    for coal in (False, True):
        options = LatticeOptions(coal_shortcuts=coal, refine_ratio=None, corner_radius=0.0)
        result = LatticePlanner(options).solve(problem, Budget())
        assert result.status is Status.EXACT
        assert world.collision.path_free(ROBOT, result.path, 0.02)
        lengths[coal] = path_length(result.path)
    shortest = reference_length(problem)
    assert shortest is not None
    assert lengths[True] < lengths[False] - 0.03
    assert lengths[True] < shortest * 1.015 < lengths[False]


def test_a_robot_backing_off_an_obstacle_it_stood_at_turns_round_a_curve() -> None:
    """A stance 1 cm beside an obstacle (a chair just let go) lies off the conservative map
    and inside coal's 2 cm margin; the path backs off along the obstacle, then turns away by
    150 deg.  Within ``near`` of the start the corner's curve may pass the exact check: the
    corner is rounded, the path stays collision-free and has no reversal; without it, the
    corner stays sharp (a reversal)."""
    from tamp_chairs.cspace.smoothing import round_corners

    world = walled_world((5, 5), {"block": (0.5, 0.5, 3.0, 2.5)})
    cmap = map_for(world, ROBOT)
    coll = world.collision

    def exact(a: Pose2, b: Pose2) -> bool:
        return coll.path_free(ROBOT, [a, b], 0.02)

    def coal(a: Pose2, b: Pose2) -> bool:
        return coll.path_free(ROBOT, [a, b], 0.02, keep=0.02)

    up = math.pi / 2
    path = [Pose2(2.515, 2.5, up), Pose2(2.515, 2.3, up), Pose2(2.0, 3.2, up)]
    assert exact(path[0], path[1]) and exact(path[1], path[2])
    assert not coal(path[0], path[1])
    sharp = round_corners(cmap, path, exact=exact, coal=coal, near=0.0)
    assert sharp == path
    assert reversals(np.array([[p.x, p.y] for p in sharp])) == 1
    rounded = round_corners(cmap, path, exact=exact, coal=coal, near=0.3)
    assert len(rounded) > 5 and rounded[0] == path[0] and rounded[-1] == path[-1]
    assert coll.path_free(ROBOT, rounded, 0.02)
    assert reversals(np.array([[p.x, p.y] for p in rounded])) == 0


def test_a_motion_free_by_parts_passes_the_exact_check(school_world: World) -> None:
    """The check of the coal shortcuts (the map where its states are free, coal for each
    stretch off them) accepts only motions that coal accepts whole, and accepts some that the
    map alone rejects."""
    from tamp_chairs.cspace.smoothing import _free_by_parts

    cmap = map_for(school_world, ROBOT)
    coll = school_world.collision

    def exact(a: Pose2, b: Pose2) -> bool:
        return coll.path_free(ROBOT, [a, b], 0.02)

    def coal(a: Pose2, b: Pose2) -> bool:  # (as the planner's: 2 cm off every obstacle)
        return coll.path_free(ROBOT, [a, b], 0.02, keep=0.02)

    rng = np.random.default_rng(3)
    x0, y0, x1, y1 = school_world.bounds
    taken = rejected_by_map = 0
    for _ in range(400):
        a = Pose2(rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
        step = rng.normal(size=3) * (0.6, 0.6, 0.5)
        b = Pose2(a.x + step[0], a.y + step[1], a.yaw + step[2])
        if not (exact(a, a) and exact(b, b)):
            continue
        if _free_by_parts(cmap, a, b, coal):
            taken += 1
            assert exact(a, b)
            rejected_by_map += not segment_free(cmap, a, b)
    assert taken > 50 and rejected_by_map > 5


def test_a_path_near_the_straight_line_is_not_searched_again() -> None:
    """A path within ``refine_ratio`` of the straight line is within it of any path: no finer
    map is built for it."""
    from tamp_chairs.cspace import maps_of

    world = walled_world((8, 5))
    problem = MotionProblem(world, ROBOT, Pose2(1.0, 1.0, 0.0), Pose2(6.0, 3.0, 0.5))
    result = LatticePlanner().solve(problem, Budget())
    assert result.status is Status.EXACT and "refined_cell_m" not in result.stats.extra
    assert [m.lattice.cell for m in maps_of(world)] == [0.05]


def test_reversals_counts_a_zigzag_and_not_a_straight_line() -> None:
    straight = np.array([[0.0, 0.0], [2.0, 0.0]])
    assert reversals(straight) == 0
    zigzag = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.0], [1.5, 0.0]])
    assert reversals(zigzag) == 2


def test_the_lattice_rejects_bad_options() -> None:
    from tamp_chairs.planning import LatticeOptions

    with pytest.raises(ValueError, match="cell"):
        LatticeOptions(cell=0.1)
    with pytest.raises(ValueError, match="headings"):
        LatticeOptions(headings=36)
    with pytest.raises(ValueError, match="fallback"):
        LatticeOptions(fallback="rrt")
    with pytest.raises(ValueError, match="refine_ratio"):
        LatticeOptions(refine_ratio=0.9)
    assert LatticeOptions(refine_ratio=None).refine_ratio is None
    with pytest.raises(ValueError, match="cell"):
        Lattice.over((0, 0, 1, 1), 0.2, 72)


def test_a_chair_enclosed_by_tables_fails_at_once_naming_them_and_the_others_are_arranged(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tamp_chairs.cli import main

    code = main(
        [
            "solve",
            str(DOMAINS / "enclosed.yaml"),
            "--no-verify",
            "--no-html",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 1
    report = json.loads((tmp_path / "report.json").read_text())
    status = {c["id"]: c["status"] for c in report["chairs"]}
    assert status == {"c_in": "failed", "c0": "arranged", "c1": "arranged"}
    reason = next(c["reason"] for c in report["chairs"] if c["id"] == "c_in")
    assert "\n" not in reason and "unreachable, enclosed by" in reason
    ring = ["E0", "E1", "N0", "N1", "N2", "S0", "S1", "S2", "W0", "W1"]
    assert all(t in reason for t in ring)
    # the proof comes from the map, before any planner is asked about c_in
    failure = next(c["failure"] for c in report["chairs"] if c["id"] == "c_in")
    assert failure["children"][0]["stage"] == "grasp selection"
    assert "c_in" in capsys.readouterr().out


@pytest.mark.slow
def test_the_default_planner_gives_the_same_plan_in_two_fresh_processes(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    from tests.conftest import ROOT

    plans = []
    for k in (1, 2):
        out = tmp_path / f"run{k}"
        cmd = ["solve", str(DOMAINS / "order_matters.yaml"), "--out", str(out), "--no-verify"]
        subprocess.run(
            [sys.executable, "-m", "tamp_chairs.cli", *cmd, "--no-html"],
            cwd=ROOT,
            env={**os.environ, "PYTHONHASHSEED": str(k)},
            check=True,
            capture_output=True,
        )
        plans.append((out / "plan.json").read_bytes())
    assert plans[0] == plans[1]
    assert json.loads(plans[0])["planner"] == "lattice"


_OMPL_RUN = """
import json, sys
from tamp_chairs.cspace import map_for
from tamp_chairs.cspace.fields import pose_oracle
from tamp_chairs.domain import build_world, load_domain
from tamp_chairs.geometry import Body, Pose2
from tamp_chairs.planning import Budget, MotionProblem, OmplOptions, OmplPlanner
world = build_world(load_domain(sys.argv[1], seed=0))
robot = Body.box("robot", 0.72, 0.45, 1.5)
planner = OmplPlanner(OmplOptions(max_iterations=3000, seed=3))
if sys.argv[2] == "map":
    planner.known = pose_oracle(map_for(world, robot, 0.05, 72))
checks = world.collision.checks
res = planner.solve(MotionProblem(world, robot, Pose2(0.8, 0.8, 0), Pose2(9.2, 7.2, 1.5)), Budget())
print(json.dumps({"status": res.status.name, "path": [p.as_list() for p in res.path],
                  "coal": world.collision.checks - checks}))
"""


def _pocket_world(gap: float) -> World:
    """The closed square of :func:`_ring_world` with a door of ``gap`` [m] in its south wall."""
    side = (3.0 - gap) / 2
    return walled_world(
        (8, 8),
        {
            "S1": (side, 0.2, 2.5 + side / 2, 2.6),
            "S2": (side, 0.2, 5.5 - side / 2, 2.6),
            "N": (3.0, 0.2, 4.0, 5.4),
            "W": (0.2, 3.0, 2.6, 4.0),
            "E": (0.2, 3.0, 5.4, 4.0),
        },
    )


@pytest.mark.parametrize("once", [True, False], ids=["once", "each-time"])
def test_ompl_is_asked_once_per_closed_off_pocket_that_the_maps_cannot_prove(
    once: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A door a centimetre narrower than the robot: no map proves the pocket closed (its
    possibly free states leak through the door), OMPL finds no way in, and a second goal in
    the same pocket is answered without asking OMPL again (``fallback_once``); asked each time
    without it."""
    from tamp_chairs.cspace.proofs import pockets
    from tamp_chairs.planning.lattice import LatticeOptions
    from tamp_chairs.planning.ompl_planner import OmplPlanner

    calls: list[Pose2] = []
    original = OmplPlanner.solve

    def counted(self: OmplPlanner, problem: MotionProblem, budget: Budget) -> Any:
        calls.append(problem.goal)
        return original(self, problem, budget)

    monkeypatch.setattr(OmplPlanner, "solve", counted)
    world = _pocket_world(gap=ROBOT.outline.width - 0.01)
    planner = LatticePlanner(LatticeOptions(fallback_once=once))
    start = Pose2(1.5, 1.5, 0.0)
    first, second = (
        planner.solve(MotionProblem(world, ROBOT, start, goal), Budget())
        for goal in (Pose2(4.0, 4.0, 1.0), Pose2(3.6, 4.6, -0.5))
    )
    assert first.status is not Status.EXACT and first.status is not Status.UNREACHABLE
    assert "OMPL" in first.message and first.stats.fallbacks == 1
    assert second.status is not Status.EXACT and second.status is not Status.UNREACHABLE
    if once:
        assert len(calls) == 1
        assert second.stats.fallbacks == 0 and second.status is Status.INFEASIBLE
        assert "closed-off region before" in second.message
        cmap = map_for(world, ROBOT, 0.025)
        (pocket,) = pockets(cmap)
        lat = cmap.lattice
        assert pocket.holds(lat.state_of(Pose2(4.0, 4.0, 1.0)))
        assert not pocket.holds(lat.state_of(start))
    else:
        assert len(calls) == 2 and second.stats.fallbacks == 1


def test_the_map_spares_the_ompl_fallback_coal_queries_and_changes_no_answer() -> None:
    """A pose the map proves free, or in collision, is decided without coal: OMPL gets the
    same answers, so the same path (each run in a fresh process: OMPL seeds once per process)."""
    import subprocess
    import sys

    from tests.conftest import ROOT

    runs = []
    for mode in ("coal", "map"):
        out = subprocess.run(
            [sys.executable, "-c", _OMPL_RUN, str(DOMAINS / "school.yaml"), mode],
            cwd=ROOT,
            check=True,
            capture_output=True,
            text=True,
        )
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    assert runs[0]["status"] == "EXACT"
    assert runs[1]["path"] == runs[0]["path"]
    assert runs[1]["coal"] < runs[0]["coal"] / 2, (runs[0]["coal"], runs[1]["coal"])


@pytest.mark.parametrize("turn_weight", [0.2, 1.0], ids=["default", "turns-at-their-arc"])
def test_every_move_of_the_lecture_room_is_within_1_1x_of_the_shortest_lattice_path(
    turn_weight: float, capsys: pytest.CaptureFixture[str]
) -> None:
    """With the default turn cost, every move the lattice planner makes in the lecture room is
    at most 1.1x the shortest 2.5 cm lattice path (the benchmark's detour); a turn costing its
    whole arc (the default until 2026-12-18) keeps the held chair's turns off the short ways
    there, up to 1.2x."""
    from tamp_chairs import planning_bench
    from tamp_chairs.solve import SolveConfig

    config = SolveConfig(planner_options={"search": {"turn_weight": turn_weight}})
    figures = planning_bench.run(True, [DOMAINS / "lecture_room.yaml"], config=config)
    capsys.readouterr()
    if turn_weight < 1.0:
        assert figures["moves_within_1_1"] == 1.0 and figures["detour_max"] <= 1.1
    else:
        assert figures["detour_max"] > 1.1


def test_the_planning_benchmark_outside_the_project_names_the_missing_rooms(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """``bench planning`` where there is no ``domains/`` folder: exit 2 with a one-line error
    that names where it looked (before: an internal error from an empty list)."""
    from tamp_chairs.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["bench", "planning", "--json"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no rooms to benchmark" in err
    assert str(tmp_path / "domains") in err


def test_the_planning_benchmark_plans_with_a_given_solve_config(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``bench planning --config``: the rooms are planned with that config's options (here
    the lattice without its coal shortcuts and refinement: no 2.5 cm refinement is made)."""
    from tamp_chairs import planning_bench
    from tamp_chairs.planning import LatticePlanner
    from tamp_chairs.solve import SolveConfig

    refined: list[bool] = []
    original = LatticePlanner._refined

    def spy(self: LatticePlanner, *args: Any, **kwargs: Any) -> Any:
        out = original(self, *args, **kwargs)
        refined.append(self.options.refine_ratio is not None)
        return out

    room = [DOMAINS / "order_matters.yaml"]
    off = SolveConfig(planner_options={"coal_shortcuts": False, "refine_ratio": None})
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(LatticePlanner, "_refined", spy)
        figures = planning_bench.run(True, room, reference=False, config=off)
        assert refined and not any(refined)
        refined.clear()
        planning_bench.run(True, room, reference=False)
        assert refined and all(refined)
    assert figures["rooms"] == 1
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["queries"] > 0


def test_the_planning_benchmark_reports_the_speed_of_the_machine_it_ran_on() -> None:
    """The benchmark's figures carry the machine's speed before and after its rooms (a fixed
    loop), so that two runs on a shared machine can be read side by side."""
    from tamp_chairs import planning_bench

    one = planning_bench.machine_ms(repeats=1)
    assert 0.0 < one < 60_000.0
    figures = planning_bench.run(False, [DOMAINS / "order_matters.yaml"], reference=False)
    assert figures["machine_ms_before"] > 0 and figures["machine_ms_after"] > 0


def test_the_planning_benchmarks_work_is_the_same_in_two_runs_of_a_room() -> None:
    """The benchmark's work figures (the planners' iterations and collision checks over every
    query) do not depend on the machine's speed: two runs of one room give the same."""
    from tamp_chairs import planning_bench

    room = [DOMAINS / "order_matters.yaml"]
    one, two = (planning_bench.run(False, room, reference=False) for _ in range(2))
    assert one["planner_iterations"] > 0 and one["collision_checks"] > 0
    work = ("planner_iterations", "collision_checks")
    assert [one[k] for k in work] == [two[k] for k in work]


def test_each_unreachable_probe_of_the_benchmark_is_proven_on_a_map_just_updated(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The benchmark's probes (the robot sent behind each chair) move that chair first, so the
    robot's map is updated before each proof, not read as the proof before left it."""
    from tamp_chairs import planning_bench

    updates: list[int] = []
    original = CSpaceMap._update

    def counted(self: CSpaceMap, change: Any) -> Any:
        updates.append(1)
        return original(self, change)

    monkeypatch.setattr(CSpaceMap, "_update", counted)
    room = DOMAINS / "enclosed.yaml"
    probes = planning_bench._probes(room, 0, None)
    chairs = len(load_domain(room, seed=0).chairs)
    assert probes and len(updates) >= 2 * (chairs - 1)  # (out and in, for each chair probed)
