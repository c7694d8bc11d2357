"""Parking a chair that is in another's way, and the seat order of a double desk (issue 15)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tamp_chairs.domain import load_domain
from tamp_chairs.motion import MotionLayer, MotionOptions
from tamp_chairs.planning import SimilarityPlanner
from tamp_chairs.posture import PaperScorer
from tamp_chairs.sequencer import dependency_graph
from tamp_chairs.solve import SolveConfig, solve

from .conftest import DOMAINS

#: One 1.6 m desk with two seats, its west end 0.2 m from the west wall: the west seat's
#: one-arm stow posture on the wall side reaches outside the room.
DOUBLE_DESK = """\
name: double_desk
room: {width: 5.0, depth: 5.0}
furniture:
  table: {depth: 0.7, width: 1.6, height: 0.7}
tables:
  - id: T0
    pose: [1.0, 2.0, 90]
    slots: [{id: west, side: front, offset: 0.4}, {id: east, side: front, offset: -0.4}]
chairs:
  - {id: cw, pose: [3.5, 4.2, 0]}
  - {id: ce, pose: [4.2, 3.2, 0]}
assignment: {cw: west, ce: east}
robot: {start: [2.5, 4.3, 0]}
"""


def test_the_inner_seat_of_a_double_desk_is_filled_first(tmp_path: Path) -> None:
    """The west seat beside the wall first: the east seat then keeps its own free side."""
    path = tmp_path / "double_desk.yaml"
    path.write_text(DOUBLE_DESK)
    d = load_domain(path)
    m = MotionLayer(d, d.robot.body(), SimilarityPlanner(), PaperScorer())
    graph = dependency_graph(m, ["cw", "ce"])
    assert graph.has_edge("cw", "ce") and not graph.has_edge("ce", "cw")
    assert graph.edges["cw", "ce"]["kind"] == "slot order"
    # with the chairs the other way round in the file, the same order
    d2 = load_domain(path)
    m2 = MotionLayer(d2, d2.robot.body(), SimilarityPlanner(), PaperScorer())
    assert dependency_graph(m2, ["ce", "cw"]).has_edge("cw", "ce")


def test_no_park_where_no_chair_is_in_the_way(tiny_domain: Path) -> None:
    res = solve(tiny_domain, topview=False)
    assert res.success
    assert "park" not in [a.type for a in res.plan.actions]


def test_park_is_off_with_the_papers_three_candidates() -> None:
    config = SolveConfig(motion=MotionOptions(extra_stances=False), time_limit_s=60)
    res = solve(DOMAINS / "chair_in_the_way.yaml", config=config, topview=False)
    assert "park" not in [a.type for a in res.plan.actions]
    assert not res.success


@pytest.mark.physics
def test_a_parked_chair_ends_in_its_own_slot(tmp_path: Path) -> None:
    """chair_in_the_way: c0 stands where c1 can only be grasped from, and c0's slot is
    pushed into from where c1 stands.  c0 is parked, c1 arranged, then c0: verified."""
    room = DOMAINS / "chair_in_the_way.yaml"
    res = solve(room, verify=True, topview=False)
    assert res.success, res.report
    acts = res.plan.actions
    parks = [a for a in acts if a.type == "park"]
    assert [a.chair for a in parks] == ["c0"]
    stows = [a.chair for a in acts if a.type == "stow"]
    assert stows[-1] == "c0" and stows.index("c1") < stows.index("c0")  # c0's slot last
    # the spot is clear of c1's grasp stance and c0 ends in its own slot
    spot = res.plan.chair_poses(parks[0].end)["c0"]
    domain = load_domain(room)
    assert spot.distance(domain.chairs[0].pose) > 0.3
    assert res.plan.chair_poses()["c0"].is_close(domain.slot_of("c0").pose, 0.05, 0.09)
    report = {c["id"]: c for c in res.report["chairs"]}
    assert report["c0"]["verification"]["success"]
    assert "parked_at" in report["c0"]["candidates"]


def test_the_chair_parked_for_goes_at_once_from_the_right_spot_even_at_the_least_effort() -> None:
    """With ``defer_after: 1`` a parking spot is given up as soon as the chair it makes way for
    is refused one path from there; chair_in_the_way's spot lets c1 go without one, so c0 is
    still parked and every chair arranged."""
    config = SolveConfig(sequencer_options={"defer_after": 1})
    res = solve(DOMAINS / "chair_in_the_way.yaml", config=config, topview=False)
    assert res.success, res.report
    assert [a.chair for a in res.plan.actions if a.type == "park"] == ["c0"]
