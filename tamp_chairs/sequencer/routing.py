"""The routing sequencer (``routing``): the order of the whole room for the least robot time.

The chairs still to move are ordered by an OR-Tools routing model
(:mod:`~tamp_chairs.sequencer.routing_model`) whose costs are robot times from the cost-to-go
fields of the configuration-space map (:mod:`~tamp_chairs.sequencer.costs`) and whose
precedence is the dependency graph of the ``graph`` sequencer (:func:`dependency_graph`).  The
search is warm-started from the nearest-first order.  Then the chairs are refined in that order
(the refiner's own backtracking over candidates, modes and turns stays).

When a chair's refinement fails, what it teaches goes back into the model, and the model is
solved again for the chairs left, from where the robot stands:

- the failure names chairs still to move in the way (``blocking``): each goes before the
  failed chair (a new precedence, unless it would close a cycle);
- otherwise the chair cannot be arranged from the room as it stands: it may not go first (a
  forbidden candidate for the next place) until another chair is arranged.

The dependency graph is a heuristic: where what was learned leaves no order that keeps it,
it is dropped and the model solved again (the learned pairs stay).

A chair the model cannot place any more (it may not go first, and nothing else is left) fails
with the last failure of its refinement.  This replaces the blind deferral of ``graph``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace

import networkx as nx

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.planning import Budget
from tamp_chairs.ranges import Checked, at_least, nonnegative, positive
from tamp_chairs.registry import register
from tamp_chairs.sequencer.base import Sequencer, SequenceResult
from tamp_chairs.sequencer.costs import Handling, Job, TravelModel
from tamp_chairs.sequencer.failures import RefineFailure
from tamp_chairs.sequencer.graph import dependency_graph
from tamp_chairs.sequencer.refine import RefineOptions
from tamp_chairs.sequencer.routing_assign import AssignmentSolution, solve_assignment
from tamp_chairs.sequencer.routing_model import OrderProblem, SolverOptions, solve_order
from tamp_chairs.sequencer.run import RoomRun
from tamp_chairs.sequencer.slots import breaks_a_pair, usable_slots

__all__ = ["Feedback", "RoutingOptions", "RoutingSequencer", "order_problem", "room_problem"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RoutingOptions(Checked):
    """Options of the routing sequencer.

    Attributes:
        regrasp, regrasp_clearance: as for ``graph`` (re-grasps on; clearance [m]).
        dwell_s: duration of closing or opening the hands [s].
        corridor_step: step of the dependency graph's corridor check [m].
        handling: the model's fixed handling times per chair (``grasp_s``, ``stow_s``,
            ``release_s`` [s]).
        solver: the routing search (``solution_limit``: it stops after this many solutions,
            deterministic; ``time_limit_s``: safety cap on one routing solve [s];
            ``metaheuristic``: its local-search metaheuristic).
        max_solves: at most this many routing solves per room (feedback re-solves included).
        slot_candidates: where the domain leaves the assignment to the planner (``assignment:
            auto``), each chair may go to this many slots: its auto-assigned one and the
            others of least carry time; the model chooses among them with the order (1: keep
            the auto assignment).
    """

    regrasp: bool = True
    regrasp_clearance: float = nonnegative(0.25)
    dwell_s: float = nonnegative(1.0)
    corridor_step: float = positive(0.25)
    handling: Handling = field(default_factory=Handling)
    solver: SolverOptions = field(default_factory=lambda: SolverOptions(solution_limit=100))
    max_solves: int = at_least(1, 200)
    slot_candidates: int = at_least(1, 1)

    def __post_init__(self) -> None:
        super().__post_init__()
        RefineOptions(regrasp_clearance=self.regrasp_clearance)


@dataclass
class Feedback:
    """What the model orders by: the dependency graph's precedence pairs ``(a, b)`` (``a``
    first; ``graph``), those refinement taught it (``learned``), and the chairs that may not go
    first from the room as it stands (``not_first``)."""

    graph: set[tuple[str, str]]
    learned: set[tuple[str, str]] = field(default_factory=set)
    not_first: set[str] = field(default_factory=set)

    @property
    def precedence(self) -> set[tuple[str, str]]:
        """Every precedence pair the model keeps."""
        return self.graph | self.learned

    def learn(self, chair: str, failure: RefineFailure, todo: list[str]) -> str:
        """Take in the ``failure`` of ``chair`` with ``todo`` still to move; says what was
        learned (``"precedence"``: the chairs in the way go first; ``"not_first"``)."""
        graph = nx.DiGraph(sorted(self.precedence))
        graph.add_nodes_from(todo)
        added = False
        for b in failure.blocked_by:
            if b in todo and b != chair and (b, chair) not in self.precedence:
                if nx.has_path(graph, chair, b):
                    continue  # would close a cycle
                graph.add_edge(b, chair)
                self.learned.add((b, chair))
                log.info("learned: %s before %s (in the way)", b, chair)
                added = True
        if added:
            return "precedence"
        self.not_first.add(chair)
        log.info("learned: %s cannot go first from here", chair)
        return "not_first"

    def relax(self) -> bool:
        """Drop the dependency graph's pairs (a heuristic, where what was learned leaves no
        order that keeps them); whether there were any."""
        had = bool(self.graph)
        if had:
            log.info("no order keeps the dependency graph: ordering without it")
        self.graph.clear()
        return had


def order_problem(
    travel: TravelModel,
    jobs: list[Job],
    start: Pose2,
    handling: Handling,
    precedence: set[tuple[str, str]] | frozenset[tuple[str, str]] = frozenset(),
    not_first: set[str] | frozenset[str] = frozenset(),
) -> OrderProblem:
    """The routing problem of ``jobs`` from base pose ``start`` with ``travel``'s times and
    the fixed ``handling`` [s]."""
    first, between, carry = travel.matrices(jobs, start)
    chairs = {j.chair for j in jobs}
    prec = frozenset((a, b) for a, b in precedence if a in chairs and b in chairs)
    return OrderProblem(
        tuple(jobs), first, between, carry + handling.total_s, prec, frozenset(not_first)
    )


def room_problem(
    domain: Domain, motion: MotionLayer, options: RoutingOptions | None = None
) -> OrderProblem:
    """The routing problem the sequencer solves first for ``domain``: every chair not in its
    slot into its assigned slot, from the robot's start, with the dependency graph's
    precedence (for benchmarks and the exhaustive check)."""
    o = options or RoutingOptions()
    todo = [c.id for c in domain.chairs if not motion.room.in_slot(c.id)]
    graph = dependency_graph(motion, todo, o.corridor_step)
    travel = TravelModel(motion, {s.id: s.pose for s in domain.slots.values()})
    jobs = [Job(c, domain.assignment[c]) for c in todo]
    return order_problem(travel, jobs, domain.robot.start, o.handling, set(graph.edges))


@register("sequencer")
class RoutingSequencer(Sequencer):
    """The least robot-time order by OR-Tools, refined with feedback (``routing``)."""

    name = "routing"
    Options = RoutingOptions
    options: RoutingOptions
    #: The last assign stage's answer (``None`` before one ran).
    assignment_solution: AssignmentSolution | None = None

    def assign(self, domain: Domain, motion: MotionLayer) -> Domain:
        """With ``assignment: auto``, the slots chosen with the order: every chair may go to
        its auto-assigned slot or one of ``slot_candidates - 1`` others of least carry time
        (usable slots only, :func:`~tamp_chairs.sequencer.slots.usable_slots`), and the routing
        model picks one per chair, each slot once (an answer that fills both slots of a pair
        that close each other is not taken).  The
        precedence is the dependency graph's pairs that do not depend on the slots (a chair
        in another's grasp stance or corridor); the plan then orders with the whole graph of
        the chosen assignment."""
        o = self.options
        todo = [c.id for c in domain.chairs if not motion.room.in_slot(c.id)]
        if not domain.assignment_auto or o.slot_candidates < 2 or len(todo) < 2:
            return domain
        usable, pairs = usable_slots(domain, motion)
        free = sorted(usable)
        with motion.timings.timed("routing"):
            travel = TravelModel(motion, {s.id: s.pose for s in domain.slots.values()})
            candidates: dict[str, list[str]] = {}
            for c in todo:
                own = domain.assignment[c]
                carry = {s: travel.carry_m(Job(c, s)) for s in free if s != own}
                others = sorted(carry, key=lambda s: (carry[s], s))
                candidates[c] = [own, *others[: o.slot_candidates - 1]]
            graph = dependency_graph(motion, todo, o.corridor_step)
            kinds = ("grasp", "corridor")
            prec = {(a, b) for a, b, kind in graph.edges(data="kind") if kind in kinds}
            solution = solve_assignment(
                travel, candidates, domain.robot.start, o.handling, prec, o.solver
            )
        self.assignment_solution = solution
        chosen = {**domain.assignment, **solution.assignment}
        if chosen == dict(domain.assignment):
            return domain
        if breaks_a_pair(solution.assignment, pairs):
            log.info("slots chosen with the order fill two slots that close each other: kept")
            return domain
        moved = sorted(c for c in chosen if chosen[c] != domain.assignment[c])
        log.info(
            "slots chosen with the order (%.1f s predicted, the auto assignment %.1f s): %s",
            solution.cost_s,
            solution.given_cost_s,
            ", ".join(f"{c}->{chosen[c]}" for c in moved),
        )
        return replace(domain, assignment=chosen)

    def plan(self, domain: Domain, motion: MotionLayer, budget: Budget) -> SequenceResult:
        """Arrange every chair of ``domain`` it can within ``budget``."""
        o = self.options
        chosen = domain.assignment_auto and o.slot_candidates > 1
        run = RoomRun(
            domain,
            motion,
            RefineOptions(regrasp=o.regrasp, regrasp_clearance=o.regrasp_clearance),
            o.dwell_s,
            assignment=dict(domain.assignment) if chosen else None,
        )
        todo, builder = run.todo, run.builder
        slots = {s.id: s.pose for s in domain.slots.values()}
        with motion.within(budget):
            graph = dependency_graph(motion, todo, o.corridor_step)
            feedback = Feedback({(a, b) for a, b in graph.edges})
            solves = 0
            while todo and not motion.out_of_time and solves < o.max_solves:
                jobs = [Job(c, domain.assignment[c]) for c in todo]
                with motion.timings.timed("routing"):
                    travel = TravelModel(motion, slots)
                    problem = order_problem(
                        travel,
                        jobs,
                        builder.pose,
                        o.handling,
                        feedback.precedence,
                        feedback.not_first,
                    )
                    solution = solve_order(problem, o.solver)
                solves += 1
                log.info(
                    "routing solve %d: %d chairs, %.1f s predicted, %.3f s",
                    solves,
                    len(solution.order),
                    solution.cost_s,
                    solution.solve_s,
                )
                if not solution.order:
                    if feedback.relax():
                        continue
                    break
                for k, predicted in zip(solution.order, solution.predicted_s, strict=True):
                    cid = problem.jobs[k].chair
                    ref = run.attempt(cid, budget, predicted)
                    if ref is not None:
                        feedback.learn(cid, ref, todo)
                        break
                    feedback.not_first.clear()  # the room changed
        return run.result()
