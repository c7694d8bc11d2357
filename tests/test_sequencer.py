"""The symbolic level, the dependency graph, re-grasps and chair order."""

from __future__ import annotations

import pytest

from tamp_chairs.domain import load_domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer, MotionOptions
from tamp_chairs.planning import Budget, SimilarityPlanner
from tamp_chairs.posture import Candidate, GraspMode, PaperScorer
from tamp_chairs.sequencer import (
    ChairStatus,
    GraphOptions,
    GraphSequencer,
    SequenceResult,
    SymbolicAction,
    SymbolicError,
    SymbolicState,
    dependency_graph,
    mode_sequences,
)
from tamp_chairs.sequencer import steps as st
from tamp_chairs.solve import SolveConfig, solve

from .conftest import DOMAINS
from .support.failures import blocking, leaves, nodes

A = SymbolicAction
R, T = GraspMode.RIGHT, GraspMode.TWO_ARM


def test_symbolic_sequence_with_a_regrasp() -> None:
    seq = [
        A("approach", "c"),
        A("grasp", "c", R),
        A("transport", "c"),
        A("regrasp", "c", T, R),
        A("transport", "c"),
        A("stow", "c", T),
        A("release", "c"),
    ]
    end = SymbolicState().run(seq)
    assert end.in_slot == {"c"} and end.held is None


@pytest.mark.parametrize(
    "seq",
    [
        [A("transport", "c")],  # not held
        [A("grasp", "c", R), A("grasp", "d", R)],  # hands not free
        [A("grasp", "c", R), A("regrasp", "c", R, R)],  # a re-grasp must change the mode
        [A("grasp", "c", T), A("rotate", "c")],  # only a one-arm stow turns
        [A("grasp", "c", T), A("stow", "c", R)],  # stow in another mode
    ],
)
def test_symbolic_preconditions(seq: list[SymbolicAction]) -> None:
    with pytest.raises(SymbolicError):
        SymbolicState().run(seq)


def test_typed_steps_give_the_symbolic_sequence_and_the_figures() -> None:
    p = (Pose2(), Pose2(0.1, 0.0, 0.0))
    steps = (
        st.Approach(R, 1, p, "p2.1", fallback_at=[1.0, 2.0, 0.0]),
        st.Transport(R, 1, p),
        st.Regrasp(T, R, 1, p, qp={"status": "success"}),
        st.Transport(T, 0, p, "p1", fallback_at=[3.0, 2.0, 0.0]),
        st.BasePush(T, p, "p1"),
        st.ArmPush(T, ((0.0,), (0.1,)), p, {"status": "success"}),
    )
    grasp = Candidate("p2.1", R, "grasp", Pose2(), 1)
    ref = st.Refinement("c", steps, grasp, Candidate("p1", T, "stow", Pose2()))
    kinds = [a.kind for a in ref.symbolic()]
    assert kinds == ["approach", "grasp", "transport", "regrasp", "transport", "stow", "release"]
    assert SymbolicState().run(ref.symbolic()).in_slot == {"c"}
    assert (ref.fallbacks, ref.regrasps, ref.modes) == (2, 1, ["right", "two_arm"])
    assert steps[2].info() == {
        "from": "right",
        "to": "two_arm",
        "from_stance": 1,
        "qp": steps[2].qp,
    }
    assert [s.action for s in steps] == [
        "approach",
        "transport",
        "regrasp",
        "transport",
        "stow",
        "stow",
    ]
    two_arm_turn = [
        *steps[0].symbolic("c"),
        A("regrasp", "c", T, R),
        *st.Rotate(T, p).symbolic("c"),
    ]
    with pytest.raises(SymbolicError, match="only a one-arm stow turns"):
        SymbolicState().run(two_arm_turn)


def test_mode_sequences_prefer_switching_to_two_arms() -> None:
    assert mode_sequences(R)[0] == [R, T]
    assert mode_sequences(R)[1] == [R]
    assert mode_sequences(T)[0] == [T]


def test_dependency_graph_moves_the_blocking_chair_first() -> None:
    d = load_domain(DOMAINS / "order_matters.yaml")
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer())
    g = dependency_graph(m, ["c0", "c1"])
    assert g.has_edge("c1", "c0") and not g.has_edge("c0", "c1")
    assert "blocks" in g.edges["c1", "c0"]["why"]


def test_order_matters_naive_order_fails_the_graph_sequencer_succeeds() -> None:
    path = DOMAINS / "order_matters.yaml"
    naive = solve(path, config=SolveConfig(sequencer="greedy"))
    assert not naive.success
    failed = [c for c in naive.report["chairs"] if c["status"] == "failed"]
    assert [c["id"] for c in failed] == ["c0"]
    failure = failed[0]["failure"]
    assert failure["stage"] == "chair" and failure["status"] == "all_failed"
    assert blocking(failure) == {"c1"}  # c1 stands in front of c0's slot
    stows = [f for f in leaves(failure) if f["stage"] == "stow selection"]
    assert stows and all(f["status"] == "collides" and f["blocking"] == ["c1"] for f in stows)
    assert "\n" not in failed[0]["reason"] and "c1" in failed[0]["reason"]
    smart = solve(path)  # the default sequencer is "graph"
    assert smart.success
    order = [a.chair for a in smart.plan.actions if a.type == "approach"]
    assert order == ["c1", "c0"]


def test_narrow_start_regrasps_to_two_arms() -> None:
    res = solve(DOMAINS / "narrow_start.yaml")
    assert res.success
    kinds = [a.type for a in res.plan.actions]
    assert "regrasp" in kinds
    grasp = next(a for a in res.plan.actions if a.type == "grasp")
    regrasp = next(a for a in res.plan.actions if a.type == "regrasp")
    assert grasp.mode in ("left", "right")
    assert regrasp.mode == "two_arm" and regrasp.info["from"] == grasp.mode
    stow = next(a for a in res.plan.actions if a.type == "stow")
    assert stow.mode == "two_arm"
    chair = res.report["chairs"][0]
    assert chair["regrasps"] == 1 and chair["modes"] == [grasp.mode, "two_arm"]
    # the held chair never moves relative to the hands except through the re-grasp
    held = [h for h in res.plan.trajectory.held[regrasp.start : regrasp.end + 1]]
    assert None in held  # released during the re-grasp


def test_chair_against_a_wall_is_taken_from_an_extra_stance() -> None:
    """p1..p3 do not fit behind the chair; an extra stance beside it does, and the chair is
    re-grasped into p1..p3 before the stow."""
    path = DOMAINS / "against_wall.yaml"
    paper = solve(path, config=SolveConfig(motion=MotionOptions(extra_stances=False)))
    assert not paper.success
    failure = paper.report["chairs"][0]["failure"]
    assert (failure["stage"], failure["status"]) == ("grasp selection", "no_candidate")
    assert [f["candidate"] for f in failure["children"]] == ["p1", "p2", "p3"]
    assert all(f["status"] in ("outside_room", "collides") for f in failure["children"])
    res = solve(path)
    assert res.success
    chair = res.report["chairs"][0]
    assert "." in chair["candidates"]["grasp"]  # p2.k or p3.k
    assert "." not in chair["candidates"]["stow"] and chair["regrasps"] == 1
    grasp = next(a for a in res.plan.actions if a.type == "grasp")
    regrasp = next(a for a in res.plan.actions if a.type == "regrasp")
    assert regrasp.info["from_stance"] >= 1 and regrasp.info["from"] == grasp.mode


def test_stow_from_an_extra_stance_needs_a_regrasp() -> None:
    base = [A("approach", "c"), A("grasp", "c", R, variant=2), A("transport", "c")]
    with pytest.raises(SymbolicError, match="extra stance"):
        SymbolicState().run([*base, A("stow", "c", R), A("release", "c")])
    ok = [*base, A("regrasp", "c", R, R), A("stow", "c", R), A("release", "c")]
    assert SymbolicState().run(ok).in_slot == {"c"}
    with pytest.raises(SymbolicError, match="change the held mode or stance"):
        SymbolicState().run([*base, A("regrasp", "c", R, R, variant=2)])


@pytest.mark.slow
def test_dense_room_similarity_deadlocks_where_hybrid_succeeds() -> None:
    path = DOMAINS / "dense.yaml"
    local = solve(path, planner="similarity")
    failed = [c for c in local.report["chairs"] if c["status"] == "failed"]
    assert failed and any(f["status"] == "deadlock" for c in failed for f in nodes(c["failure"]))
    hybrid = solve(path, planner="hybrid")
    assert hybrid.success
    assert sum(c["fallbacks"] for c in hybrid.report["chairs"]) > 0


def test_a_chair_held_with_one_hand_keeps_a_wider_margin() -> None:
    """The held chair's footprint (its lowest box, the five-star base) is grown by
    ``one_arm_margin`` with one hand and by ``chair_margin`` with both, on every side."""
    d = load_domain(DOMAINS / "order_matters.yaml")
    opts = MotionOptions(chair_margin=0.05, one_arm_margin=0.08)
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer(), opts)
    base = d.chair_spec.body().parts[0].box
    for mode, margin in ((T, 0.05), (R, 0.08), (GraspMode.LEFT, 0.08)):
        grown = m.bodies.held("c0", m.grasps.grasp(mode)).body.parts[0].box
        assert grown.length == pytest.approx(base.length + 2 * margin)
        assert grown.width == pytest.approx(base.width + 2 * margin)
    with pytest.raises(ValueError, match="one_arm_margin"):
        MotionOptions(one_arm_margin=-0.01)


def _graph_plan(name: str, defer_after: int | None) -> tuple[SequenceResult, MotionLayer]:
    """The default solve's plan of ``domains/<name>.yaml`` (seed 0) with the graph
    sequencer's ``defer_after``, and its motion layer (what it counted)."""
    cfg = SolveConfig()
    d = load_domain(DOMAINS / f"{name}.yaml")
    planner, scorer, wholebody = cfg.motion_plugins(d.robot.model())
    seq = GraphSequencer(GraphOptions(defer_after=defer_after))
    m = MotionLayer(d, d.robot.body(), planner, scorer, cfg.motion, wholebody)
    chosen = seq.assign(d, m)
    if chosen is not d:
        d, m = chosen, MotionLayer(chosen, d.robot.body(), planner, scorer, cfg.motion, wholebody)
    return seq.plan(d, m, Budget()), m


def test_a_chair_that_cannot_go_yet_is_deferred_after_its_failures_not_tried_to_the_end() -> None:
    """In the dense room a chair's first refinement fails after six refused paths (the chairs
    round it are still there), and it is arranged later.  Deferred after two refused paths, it
    is arranged all the same, after fewer refused paths in all; the limit holds only inside a
    pass's attempt, and never in the last pass."""
    full, m_full = _graph_plan("dense", None)
    short, m_short = _graph_plan("dense", 2)
    for result in (full, short):
        assert all(o.status is ChairStatus.ARRANGED for o in result.outcomes.values())
    assert m_short.paths.failed < m_full.paths.failed
    assert not m_short.paths.effort_spent and not m_short.out_of_time


def test_defer_after_is_checked() -> None:
    with pytest.raises(ValueError, match="defer_after"):
        GraphOptions(defer_after=0)


def test_an_approach_is_planned_only_for_a_stance_whose_work_was_found() -> None:
    """:func:`from_stance`: where the robot's field reaches the stance, a work that fails
    leaves no approach planned and the room as it was; a work that succeeds gets the approach
    the room as it stood gives (the chair at its start), and the chair stays where the work
    set it down.  A stance the field does not reach is approached first: where that fails,
    the work is not tried."""
    from tamp_chairs.sequencer.failures import FailureStatus, RefineFailure, Stage
    from tamp_chairs.sequencer.reach import from_stance

    cfg = SolveConfig()
    d = load_domain(DOMAINS / "order_matters.yaml")
    planner, scorer, wholebody = cfg.motion_plugins(d.robot.model())
    m = MotionLayer(d, d.robot.body(), planner, scorer, cfg.motion, wholebody)
    robot, start = d.robot.start, m.room.pose("c0")
    cand = m.posture.grasp_selection("c0", robot).ranked[0][0]
    assert m.posture.reaches(robot, cand.pose)
    before, calls = m.room.key(), m.paths.calls
    failures: list[RefineFailure] = []
    refused = RefineFailure(Stage.CARRY, FailureStatus.NO_ROOM)

    def fails(lift: object) -> RefineFailure:
        return refused

    assert from_stance(m, "c0", robot, cand, failures, fails) is None
    assert failures == [refused] and m.paths.calls == calls and m.room.key() == before
    moved = start @ Pose2(0.5, 0.0, 0.0)

    def works(lift: object) -> str:
        assert "c0" not in m.room.world.names()  # lifted
        lift.set_down(moved)  # type: ignore[attr-defined]
        return "carried"

    found = from_stance(m, "c0", robot, cand, failures, works)
    assert found is not None and found[0] == "carried" and m.room.pose("c0") == moved
    assert m.paths.calls == calls + 1
    # the same approach as in the room before (the chair at its start, the answer kept)
    with m.room.lifted("c0") as lift, lift.let_go(start):
        assert m.paths.plan(robot, cand.pose) is found[1]
    tried: list[bool] = []
    away = Candidate("p1", GraspMode.TWO_ARM, "grasp", Pose2(-5.0, -5.0, 0.0))
    assert not m.posture.reaches(robot, away.pose)
    assert from_stance(m, "c0", robot, away, failures, lambda lift: tried.append(True)) is None
    assert not tried and failures[-1].stage == Stage.APPROACH
