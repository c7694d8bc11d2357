"""The verdict on one chair at the end of a playback: in its slot, under the table top, upright,
at rest, and nothing hit on the way (see :class:`~tamp_chairs.verify.result.ChairVerification`)."""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import TYPE_CHECKING

import numpy as np

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Box2, Pose2
from tamp_chairs.plan import Plan
from tamp_chairs.verify.contacts import ChairTrack
from tamp_chairs.verify.options import VerifyOptions
from tamp_chairs.verify.result import ChairVerification

if TYPE_CHECKING:
    from tamp_chairs.verify.scene import ChairHandle

__all__ = ["judge_chair"]


def judge_chair(
    domain: Domain,
    plan: Plan,
    options: VerifyOptions,
    chair: ChairHandle,
    track: ChairTrack,
    start: Pose2,
    start_contacts: Collection[str],
    held_contacts: int,
) -> ChairVerification:
    """The verdict on ``chair`` as the simulation left it.

    Args:
        domain: the room (the chair's slot and its table).
        plan: the plan played (whether it moves the chair).
        options: the tolerances.
        chair: the simulated chair.
        track: its tilt, tracking errors and collisions over the playback.
        start: its start pose. start_contacts: the bodies it touched at the start.
        held_contacts: checks in which the robot touched it elsewhere than the hands.
    """
    o = options
    cid = chair.id
    slot_id = domain.assignment[cid]
    slot = domain.slots[slot_id]
    final = chair.pose()
    pos_err = final.distance(slot.pose)
    yaw_err = final.yaw_error(slot.pose)
    lin, ang = chair.speed()
    at_rest = lin <= o.rest_speed and ang <= o.rest_angular_speed
    table = next(tb for tb in domain.tables if tb.id == slot.table)
    spec = domain.table_spec
    top = Box2(table.pose, spec.depth, spec.width)
    front = final.transform(np.array([[domain.chair_spec.depth / 2, 0.0]]))
    under = bool(top.contains(front)[0])
    v = ChairVerification(
        chair=cid,
        slot=slot_id,
        moved=any(a.chair == cid for a in plan.actions),
        collisions=sorted(track.collisions, key=lambda c: c.time),
        start_collides=bool(start_contacts),
        start_contacts=sorted(start_contacts),
        tipped=track.max_tilt > o.tilt_threshold_rad,
        max_tilt_rad=track.max_tilt,
        at_rest=at_rest,
        seat_under_top=under,
        final_pose=(final.x, final.y, final.yaw),
        position_error_m=pos_err,
        yaw_error_rad=yaw_err,
        displacement_m=final.distance(start),
        tracking_error_m=track.tracking_m,
        tracking_error_rad=track.tracking_rad,
        held_contacts=held_contacts,
    )
    reasons = _reasons(v, o, (lin, ang))
    v.reason = "; ".join(reasons)
    v.success = not reasons
    return v


def _reasons(v: ChairVerification, o: VerifyOptions, speed: tuple[float, float]) -> list[str]:
    """Why ``v`` fails, one phrase per broken criterion (empty: it succeeds)."""
    reasons = []
    if v.start_collides:
        reasons.append(f"start pose collides with {', '.join(v.start_contacts)}")
    if v.collisions:
        first = v.collisions[0]
        reasons.append(
            f"{len(v.collisions)} collision(s), first at {first.time:.2f} s: "
            f"{first.bodies[0]}/{first.links[0]} - {first.bodies[1]}/{first.links[1]}"
        )
    if v.tipped:
        reasons.append(f"tipped ({math.degrees(v.max_tilt_rad):.1f} deg)")
    pos_err, yaw_err = v.position_error_m, v.yaw_error_rad
    if pos_err > o.position_tolerance_m or yaw_err > o.yaw_tolerance_rad:
        reasons.append(
            f"not in slot {v.slot}: {pos_err * 100:.1f} cm, {math.degrees(yaw_err):.1f} deg"
        )
    if not v.seat_under_top:
        reasons.append("seat not under the table top")
    if not v.at_rest:
        lin, ang = speed
        reasons.append(f"not at rest ({lin:.3f} m/s, {ang:.3f} rad/s)")
    return reasons
