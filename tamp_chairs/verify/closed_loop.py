"""A plan executed in SAPIEN under disturbances, open or closed loop, re-planned from what the
simulation shows.

:class:`Execution` is a :class:`~tamp_chairs.verify.playback.Playback` of a room disturbed as
a :class:`~tamp_chairs.verify.disturbances.DisturbanceDraw` says (chairs' masses and damping,
the floor's friction, true start poses off the perceived ones, pushes on held chairs: the hands
slip while a push lasts and grip again where it left the chair).  Open loop, the robot follows
the plan.  Closed loop (:class:`~tamp_chairs.verify.tracking.ExecuteOptions`):

- at every monitor check the held chair is compared with its reference, and the commanded base
  is shifted to bring it back (:class:`~tamp_chairs.verify.tracking.ChairFollower`);
- a lasting deviation past the tolerances, or an unplanned contact, during a transport asks a
  :class:`Replanner` for the rest of that transport from the simulated state: the base's and
  the held chair's actual poses (the grasp as it really is) and every other chair's; the new
  path is spliced into the timeline, and the rest of that chair's hold follows the plan's chair
  poses with the grasp as it really is (the base moved to match), blended back to the plan's
  base after the release.

This module does not plan: the replanner is given (:mod:`tamp_chairs.execute` builds one from
the solve config's planner plugin and motion layer).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from tamp_chairs.domain import Domain
from tamp_chairs.domain.world import build_world
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import Plan
from tamp_chairs.robot import AeroRobot
from tamp_chairs.verify.disturbances import DisturbanceDraw, Push
from tamp_chairs.verify.playback import MONITOR_DT, Base, FloatArray, Playback
from tamp_chairs.verify.result import ChairExecution, Verification
from tamp_chairs.verify.timeline import Inserted, Timeline, chair_spans, grasp_events
from tamp_chairs.verify.tracking import (
    ChairFollower,
    ExecuteOptions,
    cleared_correction,
    corrected_base,
)

__all__ = ["Execution", "ReplanRequest", "Replanner", "retargeted"]

_BLEND_S = 3.0  # after a release, the base returns to the plan's over this long [s]
_MOVES = ("transport", "rotate")


@dataclass(frozen=True)
class ReplanRequest:
    """The rest of one transport, from the simulated state.

    Attributes:
        chair: the held chair. mode: its grasp mode (``None``: both hands).
        start: the base's actual pose. goal: the base pose that puts the chair at the end of
            the transport with the grasp as it is.
        in_base: the chair's actual pose in the base frame.
        chairs: every chair's actual pose.
        joints: the robot's joint positions by name [rad or m].
    """

    chair: str
    mode: str | None
    start: Pose2
    goal: Pose2
    in_base: Pose2
    chairs: Mapping[str, Pose2]
    joints: Mapping[str, float]


class Replanner(Protocol):
    """Plans a :class:`ReplanRequest`: the timed samples from its start (the first at time 0)
    to its goal, or ``None`` where no path was found; and the room again from a simulated
    state."""

    def replan(self, request: ReplanRequest) -> Inserted | None:
        """The motion, timed (see the class docstring)."""
        ...

    def resolve(self, base: Pose2, chairs: Mapping[str, Pose2]) -> Plan | None:
        """A plan that arranges the room from the base at ``base`` and the chairs at
        ``chairs`` (``None``: none found)."""
        ...


def _offset(base: FloatArray, chair: list[float], delta_inv: Pose2) -> FloatArray:
    """The base row that puts the chair at ``chair`` with the grasp off the planned one by
    ``delta`` (``delta_inv`` its inverse), for the planned base row ``base``."""
    b, p = Pose2(*base), Pose2.from_array(chair)
    return np.array((p @ delta_inv @ p.relative_to(b).inverse()).as_list())


def retargeted(tl: Timeline, resume: int, chair: str, delta: Pose2) -> FloatArray:
    """The timeline's base rows from sample ``resume`` on, for a grasp of ``chair`` off the
    planned one by ``delta`` (the actual grasp in the planned grasp's frame): while the chair
    is held, the base that puts it at the plan's chair poses; after the release, back to the
    plan's base over :data:`_BLEND_S`."""
    delta_inv = delta.inverse()
    base_after = tl.base[resume:].copy()
    last = resume
    for j in range(resume, len(tl.t)):
        pose = tl.held_pose[j]
        if tl.held[j] != chair or pose is None:
            break
        base_after[j - resume] = _offset(tl.base[j], pose, delta_inv)
        last = j
    off = Pose2(*tl.base[last]).inverse() @ Pose2(*base_after[last - resume])
    for j in range(last + 1, len(tl.t)):
        w = (tl.t[j] - tl.t[last]) / _BLEND_S
        if w >= 1.0:
            break
        step = off.interpolate(Pose2(0.0, 0.0, 0.0), w)
        base_after[j - resume] = np.array((Pose2(*tl.base[j]) @ step).as_list())
    turn = base_after[:, 2] - tl.base[resume:, 2]  # the headings as continuous as the plan's
    base_after[:, 2] = tl.base[resume:, 2] + np.arctan2(np.sin(turn), np.cos(turn))
    return base_after


def _causes(grip: bool, deviated: bool, contact: bool) -> list[tuple[str, bool]]:
    """The replan causes by name: a grip off the planned one, a lasting deviation, an
    unplanned contact."""
    return [("grip", grip), ("deviation", deviated), ("contact", contact)]


class _Pushes:
    """The pushes of a draw applied to a playback's held chairs: the hands slip (the grasp
    drives go) while one lasts, and grip again where it left the chair."""

    def __init__(self, play: Playback, pushes: Sequence[Push], records: dict[str, ChairExecution]):
        self.play, self.records = play, records
        self.pending = list(pushes)
        self.slipping: dict[str, float] = {}  # chair -> when its push ends [s]

    def step(self, t: float) -> None:
        """Apply the pushes that act at ``t`` [s]."""
        play = self.play
        held = play.contacts.held
        for cid, end in list(self.slipping.items()):
            if t >= end:
                del self.slipping[cid]
                if held == cid:
                    play.grasps.attach(cid, play.modes.get(cid))
        while self.pending and self.pending[0].time + self.pending[0].duration < t:
            self.pending.pop(0)
        for p in self.pending:
            if p.time <= t < p.time + p.duration and held == p.chair:
                self._push(p)

    def _push(self, p: Push) -> None:
        seat = self.play.sim.chairs[p.chair].seat
        if p.chair not in self.slipping:
            self.slipping[p.chair] = p.time + p.duration
            self.play.grasps.detach(p.chair)
            self.records[p.chair].pushed = True
        at = (seat.entity_pose * seat.cmass_local_pose).p
        force = np.array([p.force[0], p.force[1], 0.0], dtype=np.float32)
        seat.add_force_at_point(force, np.asarray(at, dtype=np.float32))

    def shift(self, later: Callable[[float], float]) -> None:
        """Re-time what is still to come (a replan delayed it)."""
        self.pending = [dataclasses.replace(p, time=later(p.time)) for p in self.pending]
        self.slipping = {c: later(e) for c, e in self.slipping.items()}


class Execution(Playback):
    """One execution of ``plan`` in ``domain`` disturbed by ``draw`` (see the module docstring).

    Args:
        closed: the closed loop's options (``None``: open loop).
        replanner: what plans the replans (``None``: feedback only).
    """

    def __init__(
        self,
        domain: Domain,
        plan: Plan,
        robot: AeroRobot,
        draw: DisturbanceDraw,
        closed: ExecuteOptions | None = None,
        replanner: Replanner | None = None,
    ) -> None:
        super().__init__(domain, plan, draw.options, robot, draw.starts, draw.chair_options)
        self.draw, self.closed, self.replanner = draw, closed, replanner
        self.records = {cid: ChairExecution() for cid in self.sim.chairs}
        self.follower = ChairFollower(closed or ExecuteOptions(), MONITOR_DT)
        self.pushes = _Pushes(self, draw.pushes, self.records)
        t = self.tl.t
        self._moves = [
            (float(t[a.start]), float(t[a.end]), a.chair) for a in plan.actions if a.type in _MOVES
        ]
        self._following: str | None = None
        self._chair_now: Pose2 | None = None
        self._last_replan = -math.inf
        self._opened = 0
        self._gripped: set[str] = set()  # chairs whose first grip was checked
        self._regrip: set[str] = set()  # chairs whose grip after a slip is to be checked
        self._grip_due: set[str] = set()  # chairs whose grip is off and not yet replanned
        self.replan_s = 0.0
        self._put_backs = 0
        self._arm_names = list(self.sim.arm_joints)
        # what the base keeps clear of: the room without its chairs
        static = build_world(domain).collision
        for c in domain.chairs:
            static.remove(c.id)
        envelope = robot.envelope_body()
        self._clearance = lambda pose: static.clearance(envelope, pose)
        self._reach = envelope.reach

    def before_step(self, t: float) -> None:
        """Apply the pushes that act at ``t`` [s]."""
        self.pushes.step(t)

    # -- the outer loop --------------------------------------------------------------------------
    def base_target(self, t: float, base: Base) -> Base:
        """The timeline's base, shifted by the feedback's correction about the held chair."""
        cx, cy, cyaw = self.follower.correction
        if self.closed is None or self._chair_now is None or (cx, cy, cyaw) == (0, 0, 0):
            return base
        pose = corrected_base(Pose2(*base), self._chair_now, cx, cy, cyaw)
        return (pose.x, pose.y, base[2] + cyaw)

    def monitor(self, t: float) -> None:
        """Compare the held chair with its reference; correct, and replan where the grip is
        off the planned one, the chair deviates lastingly, or an unplanned contact began."""
        held = self.contacts.held
        k, a = self.tl.segment(t)
        ref = self.tl.chair_pose(k, a) if held is not None and self.tl.held[k] == held else None
        if held is None or ref is None or held in self.pushes.slipping:
            if held is not None and held in self.pushes.slipping:
                self._regrip.add(held)  # its grip after the slip is checked
            self._decay()
            return
        if held != self._following:
            self._following = held
            self.follower.reset()
        chair = self.sim.chairs[held].pose()
        self._chair_now = chair
        rec = self.records[held]
        rec.max_deviation_m = max(rec.max_deviation_m, chair.distance(ref))
        rec.max_deviation_rad = max(rec.max_deviation_rad, chair.yaw_error(ref))
        o = self.closed
        if o is None:
            return
        self.follower.update(ref, chair)
        self.follower.correction = cleared_correction(
            self.follower.correction,
            self._planned_base(k, a),
            chair,
            self._clearance,
            o.clearance_m,
            self._reach,
        )
        contact = o.replan_on_contact and self.contacts.opened > self._opened
        self._opened = self.contacts.opened
        in_move = any(m[2] == held and m[0] <= t < m[1] for m in self._moves)
        if in_move and (held not in self._gripped or held in self._regrip):
            self._gripped.add(held)  # a chair's first grip (and one after a slip) is checked
            self._regrip.discard(held)
            if self._grip_off(k, a, ref, chair):
                self._grip_due.add(held)
        grip_off = held in self._grip_due
        causes = [c for c, on in _causes(grip_off, self.follower.deviated, contact) if on]
        budget_left = rec.replans + rec.failed_replans < o.max_replans
        ready = in_move and t - self._last_replan >= o.cooldown_s and self.replanner is not None
        if causes and budget_left and ready:
            self._replan(t, k, held, chair, "+".join(causes))
            self._grip_due.discard(held)

    def _grip_off(self, k: int, a: float, ref: Pose2, chair: Pose2) -> bool:
        """Whether the chair sits in the hands off the planned grip by more than the
        options' grip tolerances (at sample ``k`` + fraction ``a``)."""
        o = self.closed
        assert o is not None
        planned = ref.relative_to(self._planned_base(k, a))
        actual = chair.relative_to(self.base_pose())
        return bool(
            actual.distance(planned) > o.grip_position_m
            or actual.yaw_error(planned) > o.grip_yaw_rad
        )

    def _planned_base(self, k: int, a: float) -> Pose2:
        """The timeline's base pose at sample ``k`` + fraction ``a``."""
        tl = self.tl
        row = tl.base[k] if k + 1 >= len(tl.t) else tl.base[k] + a * (tl.base[k + 1] - tl.base[k])
        return Pose2(*row)

    def _decay(self) -> None:
        """No chair followed: the correction fades out (over about half a second)."""
        cx, cy, cyaw = self.follower.correction
        self.follower.correction = (0.8 * cx, 0.8 * cy, 0.8 * cyaw)
        if abs(cx) + abs(cy) + abs(cyaw) < 1e-4:
            self.follower.correction = (0.0, 0.0, 0.0)
            self._chair_now = None
        self._following = None

    # -- replanning ------------------------------------------------------------------------------
    def _replan(self, t: float, k: int, cid: str, chair: Pose2, cause: str) -> None:
        """Plan the rest of the transport under way from the simulated state and splice it in
        (nothing where no transport of ``cid`` is under way)."""
        move = next((m for m in self._moves if m[2] == cid and m[0] <= t < m[1]), None)
        if move is None:
            return
        tl = self.tl
        resume = int(np.searchsorted(tl.t, move[1] - 1e-9))
        if resume <= k + 1 or resume >= len(tl.t):
            return
        self._last_replan = t
        base = self.base_pose()
        in_base = chair.relative_to(base)
        planned = tl.chair_pose(k, 0.0)
        if planned is None:
            return
        grasp = planned.relative_to(Pose2(*tl.base[k]))  # the planned grasp (chair in base)
        base_after = retargeted(tl, resume, cid, grasp.inverse() @ in_base)
        goal = Pose2(*base_after[0])
        q = self.sim.robot.get_qpos()
        names = [j.name for j in self.sim.robot.active_joints]
        joints = {n: float(q[names.index(n)]) for n in self._arm_names}
        poses = {c: h.pose() for c, h in self.sim.chairs.items()}
        request = ReplanRequest(cid, self.modes.get(cid), base, goal, in_base, poses, joints)
        t0 = time.perf_counter()
        assert self.replanner is not None
        inserted = self.replanner.replan(request)
        self.replan_s += time.perf_counter() - t0
        rec = self.records[cid]
        if inserted is None:
            rec.failed_replans += 1
            return
        inserted = dataclasses.replace(inserted, t=inserted.t + t)
        delay = tl.splice(k, inserted, resume, base_after)
        self._shift(t, delay)
        self.follower.reset()
        rec.replans += 1
        rec.replan_times.append(t)
        rec.replan_causes.append(cause)

    def _shift(self, t: float, delay: float) -> None:
        """Everything planned after ``t`` [s] comes ``delay`` [s] later."""

        def later(x: float) -> float:
            return x + delay if x > t else x

        for ev in self.pending:
            ev.time = later(ev.time)
        self.contacts.spans = [(later(s), later(e), c) for s, e, c in self.contacts.spans]
        self._moves = [(later(s), later(e), c) for s, e, c in self._moves]
        self.pushes.shift(later)

    # -- putting back ---------------------------------------------------------------------------
    def extend(self, t: float) -> bool:
        """When the plan is over: the chairs out of their slot are planned again from where
        they stand and the robot goes on with that plan (at most ``max_put_backs`` times)."""
        o = self.closed
        if o is None or self.replanner is None or self._put_backs >= o.max_put_backs:
            return False
        self._put_backs += 1
        poses = {cid: h.pose() for cid, h in self.sim.chairs.items()}
        tol_m, tol_rad = self.opt.position_tolerance_m, self.opt.yaw_tolerance_rad
        off = [
            cid
            for cid, p in poses.items()
            if p.distance(self.domain.slot_of(cid).pose) > tol_m
            or p.yaw_error(self.domain.slot_of(cid).pose) > tol_rad
        ]
        if not off:
            return False
        t0 = time.perf_counter()
        plan = self.replanner.resolve(self.base_pose(), poses)
        self.replan_s += time.perf_counter() - t0
        if plan is None or not plan.actions or len(plan.trajectory) < 2:
            return False
        tl = Timeline(plan, self._arm_names, self.reset_arm)
        tl.offset(t)
        self.tl = self.driver.tl = tl
        self.pending = grasp_events(plan, tl)
        spans = chair_spans(plan, tl)
        self.contacts.spans = [*self.contacts.spans, *spans]
        ts = tl.t
        self._moves += [
            (float(ts[a.start]), float(ts[a.end]), a.chair)
            for a in plan.actions
            if a.type in _MOVES
        ]
        for cid in {a.chair for a in plan.actions}:
            self.records[cid].put_back += 1
        return True

    def run(self) -> Verification:
        """Execute, judge every chair, and add what the execution did."""
        v = super().run()
        for cid, cv in v.chairs.items():
            cv.execution = self.records[cid]
        v.execution = {
            "mode": "open_loop" if self.closed is None else "closed_loop",
            "replans": sum(r.replans for r in self.records.values()),
            "failed_replans": sum(r.failed_replans for r in self.records.values()),
            "replan_time_s": round(self.replan_s, 3),
            "put_back": sum(r.put_back for r in self.records.values()),
            "disturbances": self.draw.to_json(),
        }
        return v
