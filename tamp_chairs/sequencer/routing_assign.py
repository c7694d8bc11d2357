"""The slot assignment chosen with the order: pickup and delivery with the slots as free
deliveries, solved with OR-Tools.

Where the domain leaves the assignment to the planner, every chair is a pickup node (grasp it
where it stands) and every free slot a delivery node (stow a chair there).  The robot carries
one chair at a time: a ``load`` dimension (a pickup adds 1, a delivery takes 1, between 0 and
1) makes the route alternate pickup, delivery, pickup, ...  A pickup may be followed only by
one of its chair's candidate slots, so the slot that follows a chair in the route is the slot
it is assigned; a slot is visited at most once (slots are optional nodes), so no slot gets two
chairs.  Arc costs are robot times [ms]: empty travel to a pickup plus the handling of a chair,
and the carry from a pickup to a slot.  Precedence between chairs holds on a ``rank``
dimension.  Local search exchanges two slots of the route in one move: two chairs swap slots.

The search starts from the given assignment in nearest-first order and ends by the solution
limit (deterministic) or the time cap.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from tamp_chairs.geometry import Pose2
from tamp_chairs.sequencer.costs import Handling, Job, TravelModel
from tamp_chairs.sequencer.routing_model import (
    OrderProblem,
    SolverOptions,
    nearest_first,
    search_parameters,
)

__all__ = ["AssignmentSolution", "solve_assignment"]


@dataclass(frozen=True)
class AssignmentSolution:
    """The chosen ``assignment`` (chair -> slot) in route ``order`` (chairs), its predicted
    robot time [s] against the given assignment's in nearest-first order, the solve's wall
    time [s]; ``assignment`` is the given one where the search found nothing feasible."""

    assignment: dict[str, str]
    order: tuple[str, ...]
    cost_s: float
    given_cost_s: float
    solve_s: float


def solve_assignment(
    travel: TravelModel,
    candidates: Mapping[str, Sequence[str]],
    start: Pose2,
    handling: Handling,
    precedence: set[tuple[str, str]],
    options: SolverOptions,
) -> AssignmentSolution:
    """Choose each chair's slot out of ``candidates`` (chair -> slots, its given slot first)
    with the order, from base pose ``start`` (see the module docstring)."""
    from ortools.constraint_solver import pywrapcp

    t0 = time.perf_counter()
    chairs = list(candidates)
    slots = sorted({s for ss in candidates.values() for s in ss})
    n, m = len(chairs), len(slots)
    given = {c: candidates[c][0] for c in chairs}
    # the given assignment in nearest-first order: the warm start, and the answer to beat
    jobs = [Job(c, given[c]) for c in chairs]
    first, between, carry = travel.matrices(jobs, start)
    fixed = OrderProblem(
        tuple(jobs), first, between, carry + handling.total_s, frozenset(precedence)
    )
    warm = nearest_first(fixed)
    given_cost = sum(fixed.cost(warm)) if warm else float("inf")
    # nodes: 0 start, 1..n chairs, n+1..n+m slots, n+m+1 end
    end = n + m + 1
    ms = 1000.0
    matrix = [[0] * (end + 1) for _ in range(end + 1)]
    for i, c in enumerate(chairs):
        matrix[0][1 + i] = round(ms * (travel.empty_m(start, c) / travel.speed + handling.total_s))
        for k, s in enumerate(slots):
            if s in candidates[c]:
                matrix[1 + i][1 + n + k] = round(ms * travel.carry_m(Job(c, s)) / travel.speed_held)
            walk = travel.after_m(s, c) / travel.speed + handling.total_s
            matrix[1 + n + k][1 + i] = round(ms * walk)
    manager = pywrapcp.RoutingIndexManager(end + 1, 1, [0], [end])
    routing = pywrapcp.RoutingModel(manager)
    routing.SetArcCostEvaluatorOfAllVehicles(routing.RegisterTransitMatrix(matrix))
    loads = [0] + [1] * n + [-1] * m + [0]
    load = routing.RegisterUnaryTransitVector(loads)
    routing.AddDimension(load, 0, 1, True, "load")
    routing.AddConstantDimension(1, end + 1, True, "rank")
    rank = routing.GetDimensionOrDie("rank")
    index = {c: manager.NodeToIndex(1 + i) for i, c in enumerate(chairs)}
    slot_index = {s: manager.NodeToIndex(1 + n + k) for k, s in enumerate(slots)}
    for c in chairs:  # a chair is followed by one of its candidate slots
        allowed = [slot_index[s] for s in candidates[c]]
        routing.NextVar(index[c]).SetValues(allowed)
    for s in slots:
        routing.AddDisjunction([slot_index[s]], 0)
    solver = routing.solver()
    for a, b in sorted(precedence):
        if a in index and b in index:
            solver.Add(rank.CumulVar(index[b]) >= rank.CumulVar(index[a]) + 1)
    params = search_parameters(options)
    initial = None
    if warm:
        route = [x for k in warm for x in (index[chairs[k]], slot_index[given[chairs[k]]])]
        initial = routing.ReadAssignmentFromRoutes([route], True)
    found = (
        routing.SolveFromAssignmentWithParameters(initial, params)
        if initial is not None
        else routing.SolveWithParameters(params)
    )
    chosen, order = dict(given), list(chairs if not warm else [chairs[k] for k in warm])
    cost = given_cost
    if found is not None:
        seq, i = [], found.Value(routing.NextVar(routing.Start(0)))
        while not routing.IsEnd(i):
            seq.append(manager.IndexToNode(i))
            i = found.Value(routing.NextVar(i))
        pairs = list(zip(seq[0::2], seq[1::2], strict=False))
        value = found.ObjectiveValue() / ms
        if len(pairs) == n and value < given_cost - 0.1:  # more than the ms rounding
            chosen = {chairs[a - 1]: slots[b - 1 - n] for a, b in pairs}
            order, cost = [chairs[a - 1] for a, _ in pairs], value
    return AssignmentSolution(chosen, tuple(order), cost, given_cost, time.perf_counter() - t0)
