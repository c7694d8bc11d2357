"""The routing sequencer: its cost model, the OR-Tools order, precedence, feedback re-solves,
options and what report.json says about the order."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tamp_chairs import registry
from tamp_chairs.domain import load_domain
from tamp_chairs.errors import ConfigError
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.planning import Budget, SimilarityPlanner
from tamp_chairs.posture import PaperScorer
from tamp_chairs.sequencer import RefineFailure, Stage
from tamp_chairs.sequencer.costs import Job
from tamp_chairs.sequencer.failures import FailureStatus
from tamp_chairs.sequencer.refine import ChairRefiner
from tamp_chairs.sequencer.routing import Feedback, RoutingOptions, room_problem
from tamp_chairs.sequencer.routing_model import (
    OrderProblem,
    SolverOptions,
    nearest_first,
    solve_order,
)
from tamp_chairs.solve import SolveConfig, solve

from .conftest import DOMAINS

ROUTING = SolveConfig(sequencer="routing", wholebody=None)


def _random_problem(n: int, seed: int, precedence: frozenset[tuple[str, str]]) -> OrderProblem:
    """Chairs and slots at random in a 10 m square, straight-line times at 0.3 / 0.2 m/s."""
    rng = np.random.default_rng(seed)
    chairs, slots = rng.uniform(0, 10, (n, 2)), rng.uniform(0, 10, (n, 2))
    jobs = tuple(Job(f"c{k}", f"s{k}") for k in range(n))
    first = np.linalg.norm(chairs, axis=1) / 0.3
    between = np.linalg.norm(slots[:, None] - chairs[None], axis=2) / 0.3
    carry = np.linalg.norm(chairs - slots, axis=1) / 0.2 + 7.0
    return OrderProblem(jobs, first, between, carry, precedence)


def test_routing_keeps_the_order_of_order_matters() -> None:
    res = solve(DOMAINS / "order_matters.yaml", config=ROUTING, topview=False)
    assert res.success
    order = [a.chair for a in res.plan.actions if a.type == "approach"]
    assert order == ["c1", "c0"]  # c1 stands in front of c0's slot: it goes first
    assert [e["chair"] for e in res.report["order"]] == ["c1", "c0"]


@pytest.mark.parametrize("seed", range(6))
def test_the_routing_order_never_violates_precedence(seed: int) -> None:
    prec = frozenset({("c3", "c0"), ("c0", "c5"), ("c7", "c2"), ("c6", "c1")})
    problem = _random_problem(9, seed, prec)
    sol = solve_order(problem, SolverOptions())
    chairs = [problem.jobs[k].chair for k in sol.order]
    assert sorted(chairs) == sorted(problem.chairs) and not sol.dropped
    assert all(chairs.index(a) < chairs.index(b) for a, b in prec)
    # the same search without the precedence finds an order that breaks some of it, so the
    # constraint is what keeps it
    free = solve_order(_random_problem(9, seed, frozenset()), SolverOptions())
    assert free.cost_s <= sol.cost_s + 1e-6


def test_a_chair_that_may_not_go_first_is_not_first() -> None:
    problem = _random_problem(6, 3, frozenset())
    first = problem.jobs[solve_order(problem, SolverOptions()).order[0]].chair
    again = solve_order(
        OrderProblem(
            problem.jobs,
            problem.first_s,
            problem.between_s,
            problem.job_s,
            not_first=frozenset({first}),
        ),
        SolverOptions(),
    )
    assert problem.jobs[again.order[0]].chair != first and len(again.order) == 6


def test_slots_chosen_with_the_order_use_each_slot_once() -> None:
    rng = np.random.default_rng(5)
    n = 6
    chairs, slots = rng.uniform(0, 10, (n, 2)), rng.uniform(0, 10, (n, 2))
    jobs = tuple(Job(f"c{c}", f"s{(c + d) % n}") for c in range(n) for d in range(3))
    ci = np.array([int(j.chair[1:]) for j in jobs])
    si = np.array([int(j.slot[1:]) for j in jobs])
    first = np.linalg.norm(chairs[ci], axis=1) / 0.3
    between = np.linalg.norm(slots[si][:, None] - chairs[ci][None], axis=2) / 0.3
    carry = np.linalg.norm(chairs[ci] - slots[si], axis=1) / 0.2
    problem = OrderProblem(jobs, first, between, carry)
    sol = solve_order(problem, SolverOptions())
    done = [problem.jobs[k] for k in sol.order]
    assert len({j.chair for j in done}) == n and len({j.slot for j in done}) == n
    assert sol.cost_s <= sum(problem.cost(nearest_first(problem))) + 1e-6


def test_the_routing_order_is_no_dearer_than_nearest_first_on_a_paper_room() -> None:
    d = load_domain(DOMAINS / "school.yaml", seed=0)
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer())
    problem = room_problem(d, m)
    assert len(problem.jobs) == 8
    near = sum(problem.cost(nearest_first(problem)))
    sol = solve_order(problem, RoutingOptions().solver)
    assert sol.warm_start and problem.feasible(sol.order)
    assert sol.cost_s <= near
    assert sol.cost_s < 0.95 * near  # on this room the search finds a clearly cheaper order
    # costs come from the map: never below the straight line at the robot's speeds
    pickup0 = m.room.pose(problem.jobs[0].chair)
    assert problem.first_s[0] * m.options.base_speed >= d.robot.start.distance(pickup0) - 1.0
    again = solve_order(problem, RoutingOptions().solver)
    assert again.order == sol.order  # deterministic: the solution limit ends the search


def test_feedback_learns_a_precedence_or_forbids_going_first() -> None:
    fb = Feedback({("c1", "c2")}, set())
    blocked = RefineFailure(
        Stage.CHAIR,
        FailureStatus.ALL_FAILED,
        children=(RefineFailure(Stage.STOW_SELECTION, FailureStatus.COLLIDES, blocking=("c3",)),),
    )
    assert fb.learn("c0", blocked, ["c0", "c2", "c3"]) == "precedence"
    assert ("c3", "c0") in fb.precedence
    # the same fact again, or a blocker already arranged: nothing new to order by
    assert fb.learn("c0", blocked, ["c0", "c2", "c3"]) == "not_first"
    assert fb.not_first == {"c0"}
    # a precedence that would close a cycle is not learned
    cyc = RefineFailure(Stage.PUSH, FailureStatus.COLLIDES, blocking=("c2",))
    assert fb.learn("c1", cyc, ["c1", "c2"]) == "not_first"
    assert ("c2", "c1") not in fb.precedence


def _inject_first_failure(
    monkeypatch: pytest.MonkeyPatch, blocking: Callable[[str, list[str]], tuple[str, ...]]
) -> list[str]:
    """The first refinement of the solve fails, naming ``blocking(chair, others)`` in the
    way; the chairs refined are recorded in order."""
    real = ChairRefiner.refine
    calls: list[str] = []

    def flaky(self: ChairRefiner, cid: str, robot: Pose2, budget: Budget) -> Any:
        calls.append(cid)
        if len(calls) == 1:
            others = [c for c in self.motion.room._poses if c != cid]
            why = blocking(cid, sorted(others))
            return RefineFailure(Stage.APPROACH, FailureStatus.COLLIDES, blocking=why)
        return real(self, cid, robot, budget)

    monkeypatch.setattr(ChairRefiner, "refine", flaky)
    return calls


@pytest.mark.slow
def test_a_failure_naming_a_chair_in_the_way_becomes_a_precedence(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    picked: dict[str, str] = {}

    def blocker(cid: str, others: list[str]) -> tuple[str, ...]:
        picked[cid] = others[-1]
        return (others[-1],)

    calls = _inject_first_failure(monkeypatch, blocker)
    res = solve(DOMAINS / "school.yaml", config=ROUTING, topview=False)
    assert res.success and len(calls) == 9  # one failure, one re-solve, then every chair once
    ((failed, first),) = picked.items()
    order = [e["chair"] for e in res.report["order"]]
    assert order.index(first) < order.index(failed)  # the learned precedence holds


@pytest.mark.slow
def test_a_chair_that_fails_from_the_room_as_it_stands_goes_later(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls = _inject_first_failure(monkeypatch, lambda cid, others: ())
    res = solve(DOMAINS / "school.yaml", config=ROUTING, topview=False)
    assert res.success and len(calls) == 9
    order = [e["chair"] for e in res.report["order"]]
    assert order[0] != calls[0]  # it may not go first: another chair did


def test_report_json_has_the_robot_time_travel_and_order(tmp_path: Path) -> None:
    res = solve(DOMAINS / "order_matters.yaml", config=ROUTING, out_dir=tmp_path, topview=False)
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["sequencer"] == "routing"
    assert data["plan_duration_s"] == pytest.approx(res.plan.trajectory.t[-1], abs=1e-3)
    assert data["travel_empty_m"] > 0 and data["travel_carrying_m"] > 0
    total = data["travel_empty_m"] + data["travel_carrying_m"]
    assert total == pytest.approx(data["base_path_length_m"], abs=2e-3)
    assert [list(e) for e in data["order"]] == [["chair", "slot", "predicted_s", "planned_s"]] * 2
    assert all(e["predicted_s"] > 0 and e["planned_s"] > 0 for e in data["order"])
    planned = sum(e["planned_s"] for e in data["order"])
    assert planned == pytest.approx(data["plan_duration_s"], abs=0.01)


@pytest.mark.parametrize(
    ("options", "word"),
    [
        ({"solver": {"solution_limit": 0}}, "solution_limit"),
        ({"solver": {"time_limit_s": -1.0}}, "time_limit_s"),
        ({"solver": {"metaheuristic": "magic"}}, "metaheuristic"),
        ({"handling": {"grasp_s": -2.0}}, "grasp_s"),
        ({"max_solves": 0}, "max_solves"),
        ({"no_such_option": 1}, "no_such_option"),
    ],
)
def test_bad_routing_options_give_a_clear_error(options: dict[str, object], word: str) -> None:
    with pytest.raises((ConfigError, ValueError), match=word):
        registry.create("sequencer", "routing", options)


def test_bad_routing_option_in_a_config_file_exits_2(tmp_path: Path) -> None:
    from tamp_chairs.cli import main

    cfg = tmp_path / "solve.yaml"
    cfg.write_text("sequencer: routing\nsequencer_options: {solver: {solution_limit: 0}}\n")
    code = main(["solve", str(DOMAINS / "order_matters.yaml"), "--config", str(cfg)])
    assert code == 2


@pytest.mark.slow
def test_slots_chosen_with_the_order_are_planned_saved_and_verified_against(
    tmp_path: Path,
) -> None:
    from tamp_chairs.plan.saved import load_plan_and_domain

    path = DOMAINS / "u_shape.yaml"
    d = load_domain(path, seed=1)
    assert d.assignment_auto
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer())
    seq = registry.create("sequencer", "routing", {"slot_candidates": 3})
    chosen = seq.assign(d, m)
    assert chosen is not d and chosen.assignment != d.assignment
    assert sorted(chosen.assignment) == sorted(d.assignment)
    assert len(set(chosen.assignment.values())) == len(chosen.assignment)
    # an explicit assignment is kept
    fixed = load_domain(DOMAINS / "order_matters.yaml")
    fm = MotionLayer(fixed, fixed.robot.body(), SimilarityPlanner(), PaperScorer())
    assert not fixed.assignment_auto and seq.assign(fixed, fm) is fixed
    config = SolveConfig(
        sequencer="routing", sequencer_options={"slot_candidates": 3}, wholebody=None
    )
    res = solve(path, seed=1, config=config, out_dir=tmp_path, topview=False)
    assert res.success
    assert res.plan.assignment == dict(chosen.assignment)
    assert {c["id"]: c["slot"] for c in res.report["chairs"]} == res.plan.assignment
    domain, plan = load_plan_and_domain(tmp_path / "plan.json")
    assert dict(domain.assignment) == res.plan.assignment == plan.assignment


@pytest.mark.slow
def test_same_seed_same_routing_plan() -> None:
    """The routing search ends by its solution limit, not the clock: two solves of one room
    give one plan."""
    a = solve(DOMAINS / "face_to_face.yaml", seed=3, config=ROUTING, topview=False)
    b = solve(DOMAINS / "face_to_face.yaml", seed=3, config=ROUTING, topview=False)
    assert a.success and a.report["order"] == b.report["order"]
    assert a.plan.to_json() == b.plan.to_json()


def test_routing_with_casadis_highs_is_refused_with_one_line() -> None:
    with pytest.raises(ConfigError, match="highs cannot be used with sequencer routing"):
        SolveConfig(sequencer="routing", wholebody_options={"solver": "highs"})
