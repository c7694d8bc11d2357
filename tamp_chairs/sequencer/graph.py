"""The dependency-graph sequencer (``graph``, the default).

Chairs are ordered with a dependency graph (networkx): an edge A -> B means "A goes first".
A chair whose body blocks another chair's grasp candidates, the corridor from that chair to its
slot, or its slot's stow postures goes first; a slot whose stowed chair would block access to
another slot is filled later.  Cycles are broken by dropping their weakest edge (corridor <
slot order < slot < grasp).  Among the chairs whose predecessors are all in their slots, the one
nearest to the robot is refined next; a chair that fails is deferred and retried after the
others (another order), within the passes and the budget, and in every pass but the last it is
deferred as soon as ``defer_after`` of its paths were refused.  Re-grasps are on: a chair grasped
with one arm is switched to two arms as soon as the clearance allows (the paper's rule).
"""

from __future__ import annotations

import itertools
import logging
import math
from dataclasses import dataclass

import networkx as nx

from tamp_chairs.geometry import Body, Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.motion.room import RoomState
from tamp_chairs.plan import PlanBuilder
from tamp_chairs.posture import GraspMode, grasp_candidates, stow_candidates
from tamp_chairs.registry import register
from tamp_chairs.sequencer.greedy import ChairByChair, GreedyOptions

__all__ = ["GraphOptions", "GraphSequencer", "dependency_graph"]

log = logging.getLogger(__name__)

_PRIORITY = {"corridor": 1, "slot order": 2, "slot": 3, "grasp": 4}


@dataclass(frozen=True)
class GraphOptions(GreedyOptions):
    """Options of the graph sequencer (those of :class:`GreedyOptions`, with retries,
    re-grasps, parking and deferral on)."""

    max_passes: int = 3
    regrasp: bool = True
    park: bool = True
    defer_after: int | None = 8
    corridor_step: float = 0.25

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.corridor_step > 0:
            raise ValueError(f"corridor_step must be positive, got {self.corridor_step}")


def dependency_graph(
    motion: MotionLayer, chairs: list[str], corridor_step: float = 0.25
) -> nx.DiGraph:
    """The "goes first" graph over ``chairs`` (see the module docstring); each edge has a
    ``kind`` and a ``why``."""
    graph = nx.DiGraph()
    graph.add_nodes_from(chairs)
    room, bodies = motion.room, motion.bodies
    offsets = motion.grasps.offsets
    # only the chairs still to arrange can be blockers: query a world of just those (the walls
    # and tables of the room would only make every query slower)
    world = room.chairs_world(chairs)
    carried = {mode: bodies.carried(motion.grasps.grasp(mode)) for mode in GraspMode}

    def blockers(body: Body, pose: Pose2) -> tuple[str, ...]:
        # the broadphase answers "any?" cheaply; only then are the chairs hit named
        return world.collisions(body, pose) if world.in_collision(body, pose) else ()

    def edge(a: str, b: str, kind: str, why: str) -> None:
        if a == b:
            return
        old = graph.get_edge_data(a, b)
        if old is None or _PRIORITY[kind] > _PRIORITY[old["kind"]]:
            graph.add_edge(a, b, kind=kind, why=why)

    for b in chairs:
        if motion.out_of_time:  # the solve's budget is spent: no chair will be refined
            break
        start = room.pose(b)
        for cand in grasp_candidates(start, offsets):
            for a in blockers(bodies.robot, cand.pose):
                edge(a, b, "grasp", f"{a} blocks grasp candidate {cand.label} of {b}")
        slot = room.slot(b)
        for cand in stow_candidates(slot, offsets):
            end = slot @ offsets.base_in_chair(cand.mode)
            for pose in (cand.pose, end):
                for a in blockers(carried[cand.mode], pose):
                    edge(a, b, "slot", f"{a} blocks stow candidate {cand.label} of {b}")
        pre = room.pre_slot(b)
        heading = math.atan2(pre.y - start.y, pre.x - start.x)
        n = max(1, math.ceil(start.distance(pre) / corridor_step))
        held_in_base = offsets.chair_in_base(GraspMode.TWO_ARM)
        for k in range(n + 1):
            xy = start.position + (pre.position - start.position) * (k / n)
            chair = Pose2(float(xy[0]), float(xy[1]), heading)
            for a in blockers(carried[GraspMode.TWO_ARM], chair @ held_in_base.inverse()):
                edge(a, b, "corridor", f"{a} stands in the corridor of {b} to its slot")
    # a stowed chair that would block another slot's stow postures: fill that slot first;
    # the seats of one table are one resource, filled in one order (see _seat_order)
    blocked: dict[tuple[str, str], list[str]] = {}  # in front of the slot
    pushed: dict[tuple[str, str], list[str]] = {}  # there or with the chair in the slot
    for a in chairs:
        if motion.out_of_time:
            break
        for b in chairs:
            if a != b:
                at, at_or_end = motion.posture.stow_met_by(room.slot(b), room.slot(a))
                blocked[a, b], pushed[a, b] = list(at), list(at_or_end)
    tables: dict[str, list[str]] = {}
    for c in chairs:
        tables.setdefault(room.table_of(c), []).append(c)
    for (a, b), labels in blocked.items():
        if labels and not _same_table_pair(room, a, b, pushed):
            edge(b, a, "slot order", f"{a} in its slot would block {labels[0]} of {b}")
    for seats in tables.values():
        order = _seat_order(motion, seats, pushed, carried)
        for first, later in itertools.pairwise(order):
            edge(
                first,
                later,
                "slot order",
                f"{first}'s seat first: {later}'s seat keeps a stow approach beside it",
            )
    while True:
        try:
            cycle = nx.find_cycle(graph)
        except nx.NetworkXNoCycle:
            break
        weakest = min(cycle, key=lambda e: _PRIORITY[graph.edges[e[0], e[1]]["kind"]])
        log.debug("dropping %s -> %s to break a cycle", weakest[0], weakest[1])
        graph.remove_edge(weakest[0], weakest[1])
    return graph


def _same_table_pair(
    room: RoomState, a: str, b: str, blocked: dict[tuple[str, str], list[str]]
) -> bool:
    """Whether ``a`` and ``b`` are seats of one table that block each other's stow postures
    (in front of the slot or on the push into it, ``blocked``): their order is then
    :func:`_seat_order`'s."""
    if room.table_of(a) != room.table_of(b):
        return False
    return bool(blocked.get((a, b))) and bool(blocked.get((b, a)))


def _seat_order(
    motion: MotionLayer,
    seats: list[str],
    blocked: dict[tuple[str, str], list[str]],
    carried: dict[GraspMode, Body],
) -> list[str]:
    """The order to fill the seats of one table whose seats block each other's stow postures
    (the others keep the pairwise rule): the order in which every later seat keeps the most
    stow postures free of the walls, the tables and the seats filled before it (the inner
    seat first, the one beside an aisle last); ties keep the given order.  Empty when no two
    seats block each other."""
    pairs = [(a, b) for a in seats for b in seats if a != b and blocked.get((a, b))]
    if not any((b, a) in pairs for a, b in pairs):
        return []
    room, offsets = motion.room, motion.grasps.offsets
    chairs = set(room.chair_ids)
    world = room.world

    def open_(body: Body, pose: Pose2) -> bool:  # only chairs (which move) in the way
        return (
            world.bounds_contain(body, pose)
            and set(world.collision.collisions(body, pose)) <= chairs
        )

    free: dict[str, set[str]] = {}
    for s in seats:  # the stow postures, in front of the slot and pushed in
        slot = room.slot(s)
        free[s] = {
            c.label
            for c in stow_candidates(slot, offsets)
            if open_(carried[c.mode], c.pose)
            and open_(carried[c.mode], slot @ offsets.base_in_chair(c.mode))
        }

    def kept(order: tuple[str, ...]) -> tuple[int, int]:
        left = [
            len(free[s] - {x for f in order[:k] for x in blocked.get((f, s), [])})
            for k, s in enumerate(order)
        ]
        return (min(left), sum(left))

    orders = itertools.permutations(seats) if len(seats) <= 4 else iter([tuple(seats)])
    best = max(orders, key=kept)  # max keeps the first of equals: the given order on ties
    return list(best)


@register("sequencer")
class GraphSequencer(ChairByChair):
    """Dependency-graph order, deferral and retries, re-grasps (``graph``)."""

    name = "graph"
    Options = GraphOptions
    options: GraphOptions

    def prepare(self, todo: list[str], motion: MotionLayer) -> None:
        """Build the dependency graph of the chairs to arrange."""
        self.graph = dependency_graph(motion, todo, self.options.corridor_step)
        for a, b, data in self.graph.edges(data=True):
            log.info("order: %s before %s (%s)", a, b, data["why"])

    def choose(self, remaining: list[str], motion: MotionLayer, builder: PlanBuilder) -> str:
        """The nearest chair whose predecessors are all in their slots (else the nearest)."""

        def near(c: str) -> float:
            return motion.room.pose(c).distance(builder.pose)

        room = motion.room
        ready = [c for c in remaining if all(room.in_slot(p) for p in self.graph.predecessors(c))]
        return min(ready or remaining, key=near)
