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
