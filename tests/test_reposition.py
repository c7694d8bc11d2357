"""Pull and side push (issue 15): the stances, their symbolic sequence, and a pulled chair in
physics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tamp_chairs.geometry import Pose2
from tamp_chairs.plan.schema import ACTION_TYPES
from tamp_chairs.posture import GraspMode
from tamp_chairs.posture.reposition import reposition_candidates, reposition_stances
from tamp_chairs.robot import ChairGeometry
from tamp_chairs.sequencer.steps import Approach, Refinement, Reposition
from tamp_chairs.sequencer.symbolic import SymbolicAction, SymbolicError, SymbolicState

ROOMS = Path(__file__).parent / "data" / "rooms"


def test_new_actions_are_plan_action_types() -> None:
    for kind in ("pull", "side_push", "park"):
        assert kind in ACTION_TYPES


def test_stances_are_mirrored_pairs_with_one_hand() -> None:
    stances = reposition_stances(ChairGeometry())
    assert [s.kind for s in stances] == ["pull", "pull", "side_push", "side_push"]
    for a, b in zip(stances[::2], stances[1::2], strict=True):
        assert {a.mode, b.mode} == {GraspMode.RIGHT, GraspMode.LEFT}
        assert a.base_in_chair.x == b.base_in_chair.x
        assert a.base_in_chair.y == -b.base_in_chair.y
        assert a.direction[0] == b.direction[0] and a.direction[1] == -b.direction[1]
    pull = stances[0]
    assert pull.base_in_chair.x > ChairGeometry().depth / 2  # in front of the seat
    assert pull.direction == (1.0, 0.0)  # the chair rolls forward, away from its back
    side = stances[2]
    assert abs(side.base_in_chair.y) > ChairGeometry().width / 2  # beside the chair
    assert side.direction[0] == 0.0  # the chair rolls sideways


def test_candidates_are_placed_on_the_chair() -> None:
    chair = Pose2(2.0, 3.0, math.pi / 2)
    stances = reposition_stances(ChairGeometry())
    cands = reposition_candidates(chair, stances)
    for k, (c, s) in enumerate(zip(cands, stances, strict=True)):
        assert c.kind == s.kind and c.variant == k and c.mode is s.mode
        assert c.pose.is_close(chair @ s.base_in_chair, 1e-9, 1e-9)
    moved = stances[0].chair_after(chair, 0.5)
    assert moved.is_close(Pose2(2.0, 3.5, math.pi / 2), 1e-9, 1e-9)


def _reposition(kind: str) -> Reposition:
    p = (Pose2(), Pose2(0.1, 0.0, 0.0))
    return Reposition(kind, GraspMode.RIGHT, p, p, f"{kind}.r", Pose2(), None, 0.1)


def test_a_reposition_releases_before_the_grasp_proper() -> None:
    ap = Approach(GraspMode.TWO_ARM, 0, (Pose2(),), "p1")
    for kind in ("pull", "side_push"):
        steps = _reposition(kind).symbolic("c0")
        assert [a.kind for a in steps] == ["approach", "grasp", kind, "release"]
        state = SymbolicState().run(steps + ap.symbolic("c0"))
        assert state.held is not None and state.stance == "grasp"
    # a pull needs the hand in a pull stance; a transport does not start from one
    with pytest.raises(SymbolicError):
        SymbolicState().run(
            [SymbolicAction("grasp", "c0", GraspMode.RIGHT), SymbolicAction("pull", "c0")]
        )
    with pytest.raises(SymbolicError):
        SymbolicState().run(
            [
                SymbolicAction("grasp", "c0", GraspMode.RIGHT, stance="pull"),
                SymbolicAction("transport", "c0", GraspMode.RIGHT),
            ]
        )
    ref = Refinement("c0", (_reposition("pull"), ap), None, None)  # type: ignore[arg-type]
    assert ref.repositions == ["pull"]


@pytest.mark.physics
def test_a_pulled_chair_ends_clear_of_the_wall_and_in_its_slot(tmp_path: Path) -> None:
    """A chair with its back to the wall and neighbours 0.1 m beside it: pulled out, then
    stowed, verified in physics."""
    from tamp_chairs.domain import load_domain
    from tamp_chairs.solve import solve

    room = ROOMS / "pull_from_wall.yaml"
    res = solve(room, verify=True, topview=False)
    assert res.success, res.report
    types = [a.type for a in res.plan.actions]
    assert types[:4] == ["approach", "grasp", "pull", "release"]
    pull = res.plan.actions[2]
    domain = load_domain(room)
    start = domain.chairs[0].pose
    after = res.plan.chair_poses(pull.end)["c0"]
    # it moved straight forward, away from the north wall, and clears it by a margin
    assert after.y < start.y - 0.3
    assert abs(after.x - start.x) < 1e-6 and after.yaw_error(start) < 1e-6
    verified = res.report["chairs"][0]["verification"]
    assert verified["success"] and not verified["tipped"]


@pytest.mark.physics
def test_a_side_pushed_chair_rolls_sideways_without_tipping() -> None:
    """The robot beside a chair, its hand on the side of the backrest, drives 0.4 m toward
    it: in physics the chair rolls sideways on its casters, upright, and stays where it was
    let go."""
    from tamp_chairs.domain import load_domain
    from tamp_chairs.motion import MotionLayer
    from tamp_chairs.plan import Plan
    from tamp_chairs.planning import SimilarityPlanner
    from tamp_chairs.posture import PaperScorer
    from tamp_chairs.sequencer.reposition import reposition_step
    from tamp_chairs.sequencer.writer import PlanWriter
    from tamp_chairs.verify import verify_plan
    from tamp_chairs.verify.timeline import Timeline, grasp_events
    from tamp_chairs.wholebody import CasadiQP

    d = load_domain(ROOMS / "side_push_open.yaml")
    qp = CasadiQP(robot=d.robot.model())
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer(), None, qp)
    stance = next(s for s in m.posture.stances if s.kind == "side_push")
    grasp = m.grasps.reposition_grasp(stance)
    assert grasp.reachable and grasp.joints is not None
    start = d.chairs[0].pose
    stand = start @ stance.base_in_chair
    approach = m.paths.plan(d.robot.start, stand)
    assert approach
    distance = 0.4
    end = stance.chair_after(start, distance)
    with m.room.lifted("c0"):
        move = m.paths.push(m.bodies.held("c0", grasp, margin=0.0), start, end)
    assert move
    step = reposition_step(stance, grasp, approach.path, move.path, stance.label, distance)
    plan = Plan(d.name, 0, "similarity", {"c0": start.as_list()})
    builder = m.builder(plan, d.robot.start)
    PlanWriter(m, 1.0).write_reposition(step, "c0", builder)
    assert [a.type for a in plan.actions] == ["approach", "grasp", "side_push", "release"]
    timeline = Timeline(plan, [], np.zeros(0))
    assert [e.sideways for e in grasp_events(plan, timeline) if e.kind == "attach"] == [True]
    v = verify_plan(d, plan).chairs["c0"]
    x, y, yaw = v.final_pose
    sideways = Pose2(x, y, yaw).relative_to(start)
    # it moved along its own y (sideways), by the pushed distance, neither forward nor turned
    # (the hold converged: ``side_push_solver_iterations``)
    assert abs(abs(sideways.y) - distance) < 0.02, v
    assert abs(sideways.x) < 0.02 and abs(sideways.yaw) < math.radians(3.0), v
    assert not v.tipped and v.max_tilt_rad < 0.2 and not v.collisions, v


def test_a_chair_gets_at_most_reposition_tries_refinements_after_pulls_and_pushes() -> None:
    """Every refinement after a pull or side push fails: the search stops after
    ``reposition_tries`` of them over all the stances (each is a whole refinement), and says
    why it failed."""
    from tamp_chairs.domain import load_domain
    from tamp_chairs.motion import MotionLayer, MotionOptions
    from tamp_chairs.planning import Budget, LatticePlanner
    from tamp_chairs.posture import PaperScorer
    from tamp_chairs.sequencer.failures import FailureStatus, RefineFailure, Stage
    from tamp_chairs.sequencer.reposition import RepositionSearch
    from tamp_chairs.wholebody import CasadiQP

    d = load_domain(ROOMS / "pull_from_wall.yaml")
    qp = CasadiQP(robot=d.robot.model())
    for tries in (1, 2):
        options = MotionOptions(reposition_tries=tries)
        m = MotionLayer(d, d.robot.body(), LatticePlanner(), PaperScorer(), options, qp)
        calls: list[Pose2] = []

        def refuse(
            cid: str, base: Pose2, budget: Budget, calls: list[Pose2] = calls
        ) -> RefineFailure:
            calls.append(base)
            return RefineFailure(Stage.TRANSPORT, FailureStatus.NOT_ALLOWED, detail="refused")

        out = RepositionSearch(m, refuse).refine("c0", d.robot.start, Budget())
        assert isinstance(out, RefineFailure) and out.stage == Stage.REPOSITION
        assert len(calls) == tries
