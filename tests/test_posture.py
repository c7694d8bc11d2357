"""Eq. (1), candidate feasibility and the re-grasp rule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tamp_chairs.domain import ChairSpec, load_domain
from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.motion import MotionLayer
from tamp_chairs.planning import SimilarityPlanner
from tamp_chairs.posture import (
    Candidate,
    CandidateOffsets,
    GraspMode,
    PaperScorer,
    grasp_candidates,
    paper_score,
    regrasp_decision,
)

from .conftest import DOMAINS


def test_eq1_by_hand() -> None:
    p = np.array([0.0, 0.0])
    obstacles = np.array([[1.0, 0.0], [0.0, 2.0]])
    robot = np.array([3.0, 4.0])  # 5 m away
    expected = 1 / (1 - 0.5 / 5) + 1 / (2 - 0.5 / 5)
    assert math.isclose(paper_score(p, obstacles, robot, 0.5), expected)
    # nearer obstacles cost more
    assert paper_score(p, obstacles * 0.5, robot, 0.5) > expected


def test_eq1_literal_side_effect_robot_near_a_candidate_wins() -> None:
    """Sec. V-C: a robot standing near a candidate drives the denominator negative."""
    obstacles = np.array([[0.5, 0.0]])
    near = paper_score(np.zeros(2), obstacles, np.array([0.1, 0.0]), 0.15)
    far = paper_score(np.zeros(2), obstacles, np.array([5.0, 0.0]), 0.15)
    assert near < 0 < far


_P1 = (-0.70, 0.0, 0.0)
_P2 = (-0.45, 0.50, 0.0)
_P3 = (-0.45, -0.50, 0.0)


def _offsets(
    extra: tuple[tuple[str, tuple[tuple[float, float, float], ...]], ...] = (),
) -> CandidateOffsets:
    return CandidateOffsets(_P1, _P2, _P3, push_distance=0.40, extra=extra)


def test_candidates_sit_where_the_offsets_say() -> None:
    chair = Pose2(2.0, 1.0, math.pi / 2)
    cands = {c.mode: c for c in grasp_candidates(chair, _offsets())}
    assert cands[GraspMode.TWO_ARM].pose.is_close(Pose2(2.0, 0.3, math.pi / 2), 1e-9, 1e-9)
    assert [c.label for c in grasp_candidates(chair, _offsets())] == ["p1", "p2", "p3"]
    offsets = _offsets(extra=(("right", ((-0.3, 0.6, 0.0), (-0.4, 0.6, 0.5))),))
    extra = grasp_candidates(chair, offsets, extra=True)
    assert [(c.label, c.variant) for c in extra] == [("p2.1", 1), ("p2.2", 2)]
    assert extra[1].pose.is_close(chair @ Pose2(-0.4, 0.6, 0.5), 1e-9, 1e-9)
    with pytest.raises(ValueError, match=r"rigth"):
        _offsets(extra=(("rigth", ((0.0, 0.0, 0.0),)),))


def test_the_candidate_offsets_are_the_robot_configs() -> None:
    """p1..p3 and the extra stances come from the robot config, and nowhere else."""
    from tamp_chairs.robot import default_robot

    robot = default_robot()
    offsets = CandidateOffsets.from_robot(robot, push_distance=0.4)
    for mode in GraspMode:
        assert offsets.base_in_chair(mode).is_close(robot.base_in_chair(mode.value), 0, 0)
        stances = robot.extra_stances(mode.value)
        assert len(offsets.extras(mode)) == len(stances)
        for k, stance in enumerate(stances, start=1):
            assert offsets.base_in_chair(mode, k).is_close(stance, 0, 0)
    d = load_domain(DOMAINS / "order_matters.yaml")
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer())
    assert m.grasps.offsets == offsets


@pytest.mark.parametrize("seed", range(5))
def test_a_colliding_candidate_is_never_selected(seed: int) -> None:
    d = load_domain(DOMAINS / "school.yaml", seed=seed)
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer())
    world, robot = m.room.world.collision, m.bodies.robot
    for c in d.chairs:
        sel = m.posture.grasp_selection(c.id, d.robot.start)
        for cand, _ in sel.ranked:
            assert not world.in_collision(robot, cand.pose)
        for ex in sel.excluded:
            assert ex.outside_room or world.in_collision(robot, ex.candidate.pose)
            assert ex.outside_room != bool(ex.blocking)
        extras = sum(len(m.grasps.offsets.extras(g)) for g in GraspMode)
        assert extras > 0 and len(sel.ranked) + len(sel.excluded) == 3 + extras
        # the paper's p1..p3 are tried before any extra stance
        kinds = [cand.variant > 0 for cand, _ in sel.ranked]
        assert kinds == sorted(kinds)


def test_regrasp_rule_switches_to_two_arms_only_with_clearance() -> None:
    world = World((0, 0, 6, 6))
    robot = Body.box("robot", 0.7, 0.45, 1.3)
    chair_body = ChairSpec().body()
    offsets = _offsets()
    chair = Pose2(3.0, 3.0, 0.0)
    free = regrasp_decision(world, GraspMode.RIGHT, chair, robot, chair_body, offsets, 0.3)
    assert free.regrasp and free.mode is GraspMode.TWO_ARM
    # a wall right behind the chair: no room for the two-arm posture
    world.add("wall", Body.box("wall", 0.1, 3.0, 2.0), Pose2(2.2, 3.0, 0.0))
    tight = regrasp_decision(world, GraspMode.RIGHT, chair, robot, chair_body, offsets, 0.3)
    assert not tight.regrasp and tight.mode is GraspMode.RIGHT
    two = regrasp_decision(world, GraspMode.TWO_ARM, chair, robot, chair_body, offsets, 0.3)
    assert not two.regrasp


def _candidate(mode: GraspMode, x: float, y: float) -> Candidate:
    return Candidate("p", mode, "grasp", Pose2(x, y, 0.0))


def test_paper_scorer_counts_only_elements_within_its_radius_and_weights_one_arm() -> None:
    """PaperScorer.score is Eq. (1) over the elements within ``influence_radius``, with w_m by
    the candidate's mode."""
    from tamp_chairs.posture import PaperScorerOptions, ScoringContext

    o = PaperScorerOptions(w_two_arm=0.05, w_one_arm=0.15, influence_radius=1.0)
    scorer = PaperScorer(o)
    near, far = np.array([0.8, 0.0]), np.array([3.0, 0.0])
    ctx = ScoringContext(np.array([near, far]), np.array([0.0, -2.0]))
    two, one = _candidate(GraspMode.TWO_ARM, 0.0, 0.0), _candidate(GraspMode.RIGHT, 0.0, 0.0)
    got = scorer.score([two, one], ctx)
    d_rob = 2.0
    want_two = 1.0 / (0.8 - 0.05 / d_rob)  # the far element lies outside the radius
    want_one = 1.0 / (0.8 - 0.15 / d_rob)
    assert got == pytest.approx([want_two, want_one])
    assert got[0] < got[1]  # the smaller two-arm weight favours two arms, as the paper intends
    wide = PaperScorer(PaperScorerOptions(influence_radius=5.0)).score([two], ctx)
    assert wide[0] == pytest.approx(1.0 / (0.8 - 0.05 / d_rob) + 1.0 / (3.0 - 0.05 / d_rob))


def test_clearance_scorer_is_crowding_plus_one_arm_penalty_plus_travel() -> None:
    from tamp_chairs.posture import ClearanceScorer, ClearanceScorerOptions, ScoringContext

    o = ClearanceScorerOptions(
        clearance_weight=2.0, clearance_scale=0.25, one_arm_penalty=0.5, travel_weight=0.05
    )
    ctx = ScoringContext(np.array([[1.0, 0.0], [0.0, 3.0]]), np.array([0.0, -4.0]))
    two, one = _candidate(GraspMode.TWO_ARM, 0.0, 0.0), _candidate(GraspMode.LEFT, 0.0, 0.0)
    got = ClearanceScorer(o).score([two, one], ctx)
    base = 2.0 * math.exp(-1.0 / 0.25) + 0.05 * 4.0  # nearest element 1 m away; 4 m of travel
    assert got == pytest.approx([base, base + 0.5])
    empty = ClearanceScorer(o).score([two], ScoringContext(np.zeros((0, 2)), np.array([0.0, -4.0])))
    assert empty[0] == pytest.approx(0.05 * 4.0)  # no obstacle: no crowding cost, bounded
