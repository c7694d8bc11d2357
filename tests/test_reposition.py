"""Pull and side push (issue 15): the stances, their symbolic sequence, and a pulled chair in
physics."""

from __future__ import annotations

import math
from pathlib import Path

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
