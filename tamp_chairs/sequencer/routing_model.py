"""The order of the whole room as a routing problem, solved with OR-Tools.

The robot carries one chair at a time, so a pickup (grasp the chair where it stands) is always
followed at once by its delivery (stow it in a slot): each pickup-and-delivery pair is one node
of the model, a :class:`~tamp_chairs.sequencer.costs.Job`, and the model is a single open path
from the robot's pose through every chair's job.  The cost of the arc into job ``j`` is the
robot time [ms] of the empty travel to its pickup, the carry to its slot and its handling.

- A chair with several candidate slots has one job per slot, in a *disjunction* (at most one
  of them is done, and leaving the chair out costs ``penalty``, far more than any route); a slot
  is used by at most one job (a side constraint on the jobs' active variables).  So the slot
  assignment is chosen with the order.
- Precedence "chair ``a`` before chair ``b``" holds on a ``rank`` dimension (each arc adds 1)
  between every pair of their jobs that are both done.
- A chair that may not go first (refinement learned that it fails from the room as it stands)
  has its jobs removed from the start's successors.

The search starts from a given order when it is feasible (the warm start), else from the
cheapest-arc path, and improves it by local search (guided local search by default) until
``solution_limit`` solutions or ``time_limit_s``, whichever comes first.  With a solution limit
that ends the search first, the answer does not depend on the machine's speed.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.ranges import Checked, at_least, one_of, positive
from tamp_chairs.sequencer.costs import Job

__all__ = [
    "METAHEURISTICS",
    "OrderProblem",
    "OrderSolution",
    "SolverOptions",
    "nearest_first",
    "search_parameters",
    "solve_order",
]

#: The local-search metaheuristics of the routing search (OR-Tools' names, lower case).
METAHEURISTICS = ("guided_local_search", "greedy_descent", "tabu_search", "simulated_annealing")


@dataclass(frozen=True)
class SolverOptions(Checked):
    """How the routing model is searched.

    Attributes:
        solution_limit: stop after this many solutions (the deterministic limit).
        time_limit_s: stop after this wall time at the latest [s] (a safety cap; a search that
            ends by it may differ from run to run).
        metaheuristic: the local search's metaheuristic (``guided_local_search``,
            ``greedy_descent``, ``tabu_search``, ``simulated_annealing``).
    """

    solution_limit: int = at_least(1, 300)
    time_limit_s: float = positive(1.0)
    metaheuristic: str = one_of(METAHEURISTICS, "guided_local_search")


@dataclass(frozen=True)
class OrderProblem:
    """The jobs and their robot times [s].

    Attributes:
        jobs: every (chair, slot) candidate.
        first_s: empty travel from the robot's pose to each job's pickup [s], ``(m,)``.
        between_s: empty travel from each job's end to each job's pickup [s], ``(m, m)``.
        job_s: each job's carry and handling [s], ``(m,)``.
        precedence: chair pairs ``(a, b)``: ``a`` goes before ``b``.
        not_first: chairs that may not be the first.
    """

    jobs: tuple[Job, ...]
    first_s: NDArray[np.float64]
    between_s: NDArray[np.float64]
    job_s: NDArray[np.float64]
    precedence: frozenset[tuple[str, str]] = frozenset()
    not_first: frozenset[str] = frozenset()

    @property
    def chairs(self) -> list[str]:
        """The chairs, in the order of their first job."""
        return list(dict.fromkeys(j.chair for j in self.jobs))

    def arc_s(self, prev: int | None, job: int) -> float:
        """The robot time [s] of job index ``job`` after job index ``prev`` (``None``: first)."""
        travel = self.first_s[job] if prev is None else self.between_s[prev, job]
        return float(travel + self.job_s[job])

    def cost(self, order: Sequence[int]) -> list[float]:
        """The robot time [s] of each job of ``order`` (job indices), in order."""
        return [self.arc_s(None if k == 0 else order[k - 1], j) for k, j in enumerate(order)]

    def feasible(self, order: Sequence[int]) -> bool:
        """Whether ``order`` (job indices) does each chair once, each slot at most once,
        respects the precedence and starts with a chair that may go first."""
        jobs = [self.jobs[j] for j in order]
        chairs, slots = [j.chair for j in jobs], [j.slot for j in jobs]
        if len(set(chairs)) != len(chairs) or len(set(slots)) != len(slots):
            return False
        if jobs and jobs[0].chair in self.not_first:
            return False
        rank = {c: k for k, c in enumerate(chairs)}
        return all(rank[a] < rank[b] for a, b in self.precedence if a in rank and b in rank)


@dataclass(frozen=True)
class OrderSolution:
    """The solver's order: job indices ``order``, the robot time [s] of each
    (``predicted_s``) and in all (``cost_s``), the solve's wall time [s], whether the warm start
    was used, and the chairs the model left out (no feasible place for them)."""

    order: tuple[int, ...]
    predicted_s: tuple[float, ...]
    cost_s: float
    solve_s: float
    warm_start: bool
    dropped: tuple[str, ...] = field(default=())


def nearest_first(problem: OrderProblem) -> list[int]:
    """The nearest-first order: each time the job of least robot time after the last one
    among the chairs whose predecessors are done (the rule of the ``graph`` sequencer, on the
    model's times), each chair into its first slot (the domain's assignment: the slots are
    then distinct); ``[]`` when it gets stuck."""
    done: set[str] = set()
    order: list[int] = []
    chairs = problem.chairs
    home = {j.chair: k for k, j in reversed(list(enumerate(problem.jobs)))}
    while len(done) < len(chairs):
        prev = order[-1] if order else None
        ready = [
            k
            for k, j in enumerate(problem.jobs)
            if j.chair not in done
            and home[j.chair] == k
            and not (prev is None and j.chair in problem.not_first)
            and all(a in done for a, b in problem.precedence if b == j.chair and a in chairs)
        ]
        if not ready:
            return []
        k = min(ready, key=lambda i: (problem.arc_s(prev, i), i))
        order.append(k)
        done.add(problem.jobs[k].chair)
    return order


def _matrix_ms(problem: OrderProblem) -> list[list[int]]:
    """Arc costs [ms] between the model's nodes: 0 the start, 1..m the jobs, m + 1 the end."""
    m = len(problem.jobs)
    out = [[0] * (m + 2) for _ in range(m + 2)]
    for b in range(m):
        out[0][b + 1] = round(1000 * problem.arc_s(None, b))
        for a in range(m):
            if a != b:
                out[a + 1][b + 1] = round(1000 * problem.arc_s(a, b))
    return out


def search_parameters(options: SolverOptions) -> Any:
    """OR-Tools routing search parameters from ``options``: cheapest-arc first solution, the
    chosen metaheuristic, stopped by ``solution_limit`` (deterministic) or the safety cap
    ``time_limit_s`` [s]."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = getattr(
        routing_enums_pb2.LocalSearchMetaheuristic, options.metaheuristic.upper()
    )
    params.solution_limit = options.solution_limit
    params.time_limit.FromMilliseconds(max(1, round(1000 * options.time_limit_s)))
    return params


def solve_order(
    problem: OrderProblem, options: SolverOptions, initial: Sequence[int] | None = None
) -> OrderSolution:
    """The least robot-time order of ``problem`` the search finds from ``initial`` (job
    indices; by default :func:`nearest_first`)."""
    from ortools.constraint_solver import pywrapcp

    t0 = time.perf_counter()
    m = len(problem.jobs)
    if m == 0:
        return OrderSolution((), (), 0.0, 0.0, False)
    manager = pywrapcp.RoutingIndexManager(m + 2, 1, [0], [m + 1])
    routing = pywrapcp.RoutingModel(manager)
    matrix = _matrix_ms(problem)

    callback = routing.RegisterTransitMatrix(matrix)
    routing.SetArcCostEvaluatorOfAllVehicles(callback)
    routing.AddConstantDimension(1, m + 2, True, "rank")
    rank = routing.GetDimensionOrDie("rank")
    solver = routing.solver()
    index = [manager.NodeToIndex(k + 1) for k in range(m)]
    by_chair: dict[str, list[int]] = {}
    by_slot: dict[str, list[int]] = {}
    for k, j in enumerate(problem.jobs):
        by_chair.setdefault(j.chair, []).append(index[k])
        by_slot.setdefault(j.slot, []).append(index[k])
    penalty = 10 * (1 + sum(max(row) for row in matrix))
    for nodes in by_chair.values():
        routing.AddDisjunction(nodes, penalty, 1)
    for nodes in by_slot.values():
        if len(nodes) > 1:
            solver.Add(solver.Sum([routing.ActiveVar(i) for i in nodes]) <= 1)
    big = m + 2
    for a, b in sorted(problem.precedence):
        for ia in by_chair.get(a, []):
            for ib in by_chair.get(b, []):
                both = routing.ActiveVar(ia) + routing.ActiveVar(ib)
                solver.Add(rank.CumulVar(ib) >= rank.CumulVar(ia) + 1 - big * (2 - both))
    start = routing.Start(0)
    for c in sorted(problem.not_first):
        for i in by_chair.get(c, []):
            routing.NextVar(start).RemoveValue(i)
    params = search_parameters(options)
    warm = list(nearest_first(problem) if initial is None else initial)
    assignment = None
    if warm and problem.feasible(warm):
        assignment = routing.ReadAssignmentFromRoutes([[index[k] for k in warm]], True)
    if assignment is not None:
        found = routing.SolveFromAssignmentWithParameters(assignment, params)
    else:
        found = routing.SolveWithParameters(params)
    order: list[int] = []
    if found is not None:
        i = found.Value(routing.NextVar(start))
        while not routing.IsEnd(i):
            order.append(manager.IndexToNode(i) - 1)
            i = found.Value(routing.NextVar(i))
    if (
        warm
        and problem.feasible(warm)
        and ((len(warm), -sum(problem.cost(warm))) > (len(order), -sum(problem.cost(order))))
    ):
        order = warm  # never worse than the warm start (the ms rounding aside)
    done = {problem.jobs[k].chair for k in order}
    predicted = problem.cost(order)
    return OrderSolution(
        tuple(order),
        tuple(predicted),
        float(sum(predicted)),
        time.perf_counter() - t0,
        assignment is not None,
        tuple(c for c in problem.chairs if c not in done),
    )
