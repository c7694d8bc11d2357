"""Play a :class:`~tamp_chairs.plan.Plan` back in SAPIEN and judge every chair.

The robot's base follows the planned base trajectory and its joints the planned joint
trajectory (position drives, targets interpolated linearly between plan samples at every
physics step).  When the plan starts holding a chair, a drive is created between each
grasping hand and the chair's backrest at their relative pose of that moment (horizontal
position and yaw stiff, height and tilt free); it is removed when the plan lets go.  The chair
is therefore pushed and rolls on its casters; nothing is ever teleported.

Contacts are monitored at every ``contact_every``-th step: every pair of the robot, a chair, a
table or a wall that touches with an impulse over ``impulse_threshold`` or overlaps deeper than
``penetration_tolerance_m`` is a collision (wheel-floor contacts, and the grasping links on the
grasped chair's backrest from the grasp to the end of the release, are not).
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Box2, Pose2
from tamp_chairs.plan import Plan, active_modes
from tamp_chairs.robot import AeroRobot, GraspMode, default_robot
from tamp_chairs.verify.options import VerifyOptions
from tamp_chairs.verify.result import ChairVerification, Collision, Verification
from tamp_chairs.verify.scene import BASE_JOINTS, SimScene, build_scene, yaw_quat

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message=".*libvulkan.*")
    import sapien

__all__ = ["run_verification"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
_X_TO_Z = sapien.Pose([0, 0, 0], [math.sqrt(0.5), 0.0, -math.sqrt(0.5), 0.0])
_MONITOR_DT = 0.05  # tilt and tracking checks [s]


@dataclass
class _Episode:
    """An open collision episode between two bodies."""

    time: float
    last: float
    bodies: tuple[str, str]
    links: tuple[str, str]
    impulse: float = 0.0
    penetration: float = 0.0

    def close(self) -> Collision:
        return Collision(
            self.time,
            self.bodies,
            self.links,
            self.impulse,
            self.last - self.time,
            self.penetration,
        )


@dataclass
class _Event:
    """A change of the grasp: ``kind`` in (ignore, attach, detach, restore)."""

    time: float
    kind: str
    chair: str
    mode: str | None


@dataclass
class _Track:
    """Per-chair quantities gathered during the run."""

    max_tilt: float = 0.0
    tracking_m: float = 0.0
    tracking_rad: float = 0.0
    collisions: list[Collision] = field(default_factory=list)


class _Timeline:
    """The plan's trajectory as arrays, interpolated at any time."""

    def __init__(self, plan: Plan, joint_names: Sequence[str], reset: FloatArray) -> None:
        tr = plan.trajectory
        if len(tr) == 0:
            raise ValueError("the plan has an empty trajectory")
        self.t = np.asarray(tr.t, dtype=float)
        base = np.asarray(tr.base, dtype=float)
        base[:, 2] = np.unwrap(base[:, 2])
        self.base = base
        if tr.joints is not None and tr.joint_names is not None:
            src = list(tr.joint_names)
            cols = [src.index(n) if n in src else -1 for n in joint_names]
            raw = np.asarray(tr.joints, dtype=float)
            q = np.tile(reset, (len(self.t), 1))
            for j, c in enumerate(cols):
                if c >= 0:
                    q[:, j] = raw[:, c]
            self.joints = q
        else:
            self.joints = np.tile(reset, (len(self.t), 1))
        self.moving_joints = np.any(np.abs(np.diff(self.joints, axis=0)) > 1e-9, axis=1)
        self.held = list(tr.held)
        self.held_pose = list(tr.held_pose)
        self.end = float(self.t[-1])
        self._k = 0

    def segment(self, t: float) -> tuple[int, float]:
        """The sample ``k`` with ``t[k] <= t < t[k+1]`` and the fraction along it (monotone
        calls only)."""
        k, n = self._k, len(self.t)
        while k + 1 < n and self.t[k + 1] <= t:
            k += 1
        self._k = k
        if k + 1 >= n:
            return n - 1, 0.0
        span = self.t[k + 1] - self.t[k]
        return k, 0.0 if span <= 0 else (t - self.t[k]) / span

    def chair_pose(self, k: int, a: float) -> Pose2 | None:
        """The plan's held-chair pose at sample ``k`` + fraction ``a`` (``None``: not held)."""
        p0 = self.held_pose[k]
        if p0 is None:
            return None
        pose0 = Pose2.from_array(p0)
        if k + 1 < len(self.t) and self.held[k + 1] == self.held[k]:
            p1 = self.held_pose[k + 1]
            if p1 is not None:
                return pose0.interpolate(Pose2.from_array(p1), a)
        return pose0


def _events(plan: Plan, timeline: _Timeline) -> list[_Event]:
    """Grasp changes: the grasping links stop touching a chair's backrest from its first action
    (the approach, while the robot is still away) to the end of its last release; a drive holds
    it wherever the plan holds it."""
    t = timeline.t
    out: list[_Event] = []
    for s, e, cid in _active_chair(plan, timeline):
        out.append(_Event(s, "ignore", cid, None))
        out.append(_Event(e, "restore", cid, None))
    held = timeline.held
    modes = active_modes(plan)
    for k in range(len(held)):
        prev = held[k - 1] if k > 0 else None
        if held[k] != prev:
            if prev is not None:
                out.append(_Event(float(t[k]), "detach", prev, None))
            if held[k] is not None:
                out.append(_Event(float(t[k]), "attach", str(held[k]), modes[k]))
    order = {"ignore": 0, "detach": 1, "attach": 2, "restore": 3}
    out.sort(key=lambda e: (e.time, order[e.kind]))
    return out


def _active_chair(plan: Plan, timeline: _Timeline) -> list[tuple[float, float, str]]:
    """(start, end, chair) of each chair's handling: its first to its last action."""
    spans: dict[str, list[float]] = {}
    for a in plan.actions:
        s, e = float(timeline.t[a.start]), float(timeline.t[a.end])
        span = spans.setdefault(a.chair, [s, e])
        span[0], span[1] = min(span[0], s), max(span[1], e)
    return [(s, e, c) for c, (s, e) in spans.items()]


class _Player:
    """One playback: the scene, the plan's timeline, the grasps and the monitors."""

    def __init__(
        self, domain: Domain, plan: Plan, options: VerifyOptions, robot: AeroRobot
    ) -> None:
        self.domain, self.plan, self.opt, self.robot_model = domain, plan, options, robot
        starts = {cid: Pose2.from_array(p) for cid, p in plan.initial_chairs.items()}
        self.starts = {c.id: starts.get(c.id, c.pose) for c in domain.chairs}
        self.sim: SimScene = build_scene(domain, self.starts, robot, options)
        self.arm_names = list(self.sim.arm_joints)
        reset = robot.reset_configuration()
        reset_by_name = dict(zip(robot.joint_names, reset, strict=True))
        self.tl = _Timeline(
            plan, self.arm_names, np.array([reset_by_name.get(n, 0.0) for n in self.arm_names])
        )
        self.events = _events(plan, self.tl)
        self.spans = _active_chair(plan, self.tl)
        self.drives: dict[str, list[Any]] = {}
        self.ignored: set[str] = set()
        self.held: str | None = None
        self.held_contacts: dict[str, int] = {}
        self.tracks = {cid: _Track() for cid in self.sim.chairs}
        self.robot_collisions: list[Collision] = []
        self.open: dict[tuple[str, str], _Episode] = {}
        self.start_contacts: dict[str, set[str]] = {cid: set() for cid in self.sim.chairs}
        self._last_arm: FloatArray | None = None
        self._arm_joints = [self.sim.arm_joints[n] for n in self.arm_names]
        self.grasp_links = set(options.grasp_links)
        self.hand_links = {s: robot.config.hands[s].hand for s in ("left", "right")}
        self._owner_ids = self.sim.owners_by_id()
        self._place_robot()

    # -- robot ---------------------------------------------------------------------------------
    def _place_robot(self) -> None:
        names = [j.name for j in self.sim.robot.active_joints]
        q = np.zeros(len(names))
        start = dict(zip(BASE_JOINTS, self.tl.base[0], strict=True))
        start.update(zip(self.arm_names, self.tl.joints[0], strict=True))
        for i, n in enumerate(names):
            q[i] = start.get(n, 0.0)
        self.sim.robot.set_qpos(q.astype(np.float32))
        self.sim.robot.set_qvel(np.zeros(len(names), dtype=np.float32))
        for j, v in zip(self.sim.base_joints, self.tl.base[0], strict=True):
            j.set_drive_target(float(v))
        self._set_arm(self.tl.joints[0])

    def _set_arm(self, q: FloatArray) -> None:
        last = self._last_arm
        for i, j in enumerate(self._arm_joints):
            if last is None or abs(q[i] - last[i]) > 1e-7:
                j.set_drive_target(float(q[i]))
        self._last_arm = q.copy()

    def _drive_robot(self, t: float, dt: float) -> None:
        k, a = self.tl.segment(t)
        if k + 1 < len(self.tl.t):
            b0, b1 = self.tl.base[k], self.tl.base[k + 1]
            base = b0 + a * (b1 - b0)
            span = self.tl.t[k + 1] - self.tl.t[k]
            vel = (b1 - b0) / span if span > 0 else np.zeros(3)
            if self.tl.moving_joints[k]:
                q0, q1 = self.tl.joints[k], self.tl.joints[k + 1]
                self._set_arm(q0 + a * (q1 - q0))
            elif self._last_arm is not None and not np.array_equal(
                self._last_arm, self.tl.joints[k]
            ):
                self._set_arm(self.tl.joints[k])
        else:
            base, vel = self.tl.base[-1], np.zeros(3)
            self._set_arm(self.tl.joints[-1])
        for j, p, v in zip(self.sim.base_joints, base, vel, strict=True):
            j.set_drive_target(float(p))
            j.set_drive_velocity_target(float(v))

    # -- grasps --------------------------------------------------------------------------------
    def _apply(self, ev: _Event) -> None:
        chair = self.sim.chairs.get(ev.chair)
        if chair is None:
            log.warning("plan names chair %s, which the domain does not have", ev.chair)
            return
        if ev.kind == "ignore":
            self.ignored.add(ev.chair)
            chair.set_backrest_grasp_contact(False)
        elif ev.kind == "restore":
            self.ignored.discard(ev.chair)
            chair.set_backrest_grasp_contact(True)
        elif ev.kind == "attach":
            self.held = ev.chair
            # the hands of the mode active where the hold starts (both where no action says)
            mode = GraspMode.named(ev.mode or GraspMode.TWO_ARM)
            self.drives[ev.chair] = [self._grasp_drive(side, ev.chair) for side in mode.sides]
        elif ev.kind == "detach":
            if self.held == ev.chair:
                self.held = None
            for d in self.drives.pop(ev.chair, []):
                d.entity.remove_component(d)
            chair.seat.wake_up()

    def _grasp_drive(self, side: str, cid: str) -> Any:
        """A drive from hand ``side`` to chair ``cid``'s backrest at their current relative
        pose: stiff in horizontal position and yaw, free in height, roll and pitch."""
        hand = self.sim.robot_links[self.hand_links[side]]
        back = self.sim.chairs[cid].backrest
        chair_yaw = self.sim.chairs[cid].pose().yaw
        frame = sapien.Pose(hand.entity_pose.p, yaw_quat(chair_yaw)) * _X_TO_Z
        drive = self.sim.scene.create_drive(
            hand, hand.entity_pose.inv() * frame, back, back.entity_pose.inv() * frame
        )
        o = self.opt
        drive.set_drive_property_y(o.grasp_stiffness, o.grasp_damping)
        drive.set_drive_property_z(o.grasp_stiffness, o.grasp_damping)
        drive.set_drive_property_twist(o.grasp_twist_stiffness, o.grasp_twist_damping)
        drive.set_drive_target(sapien.Pose())
        back.wake_up()
        return drive

    # -- monitors ------------------------------------------------------------------------------
    def _contacts(self, t: float, first: bool) -> None:
        owners = self._owner_ids
        o = self.opt
        seen: set[tuple[str, str]] = set()
        for c in self.sim.scene.get_contacts():
            b0, b1 = c.bodies
            w0, w1 = owners.get(id(b0)), owners.get(id(b1))
            if w0 is None:
                w0 = self.sim.owners.get(b0.entity.name)
            if w1 is None:
                w1 = self.sim.owners.get(b1.entity.name)
            if w0 is None or w1 is None or w0[0] == w1[0] or "floor" in (w0[0], w1[0]):
                continue
            if w0[0] == "robot" and w1[0] in self.ignored and self._intended(w0[1], w1[1]):
                continue
            if w1[0] == "robot" and w0[0] in self.ignored and self._intended(w1[1], w0[1]):
                continue
            if self.held is not None and {w0[0], w1[0]} == {"robot", self.held}:
                # the robot touching the chair it holds (not with the grasping hand): counted
                # and reported, not a collision with the room
                self.held_contacts[self.held] = self.held_contacts.get(self.held, 0) + 1
                continue
            impulse = 0.0
            sep = math.inf
            for p in c.points:
                impulse += float(np.linalg.norm(p.impulse))
                sep = min(sep, float(p.separation))
            pen = max(0.0, -sep)
            if first:
                if pen > o.penetration_tolerance_m / 2 or impulse > o.impulse_threshold:
                    for a, b in ((w0, w1), (w1, w0)):
                        if a[0] in self.start_contacts:
                            self.start_contacts[a[0]].add(b[0])
                continue
            if impulse <= o.impulse_threshold and pen <= o.penetration_tolerance_m:
                continue
            key = (w0[0], w1[0]) if w0[0] <= w1[0] else (w1[0], w0[0])
            seen.add(key)
            ep = self.open.get(key)
            if ep is None:
                links = (w0[1], w1[1]) if key[0] == w0[0] else (w1[1], w0[1])
                ep = self.open[key] = _Episode(t, t, key, links)
            ep.last = t
            ep.impulse += impulse
            ep.penetration = max(ep.penetration, pen)
        gap = 3 * self.opt.contact_every * self.opt.dt
        for key in [k for k, ep in self.open.items() if k not in seen and t - ep.last > gap]:
            self._close(self.open.pop(key))

    def _intended(self, robot_link: str, chair_part: str) -> bool:
        return chair_part == "backrest" and robot_link in self.grasp_links

    def _close(self, ep: _Episode) -> None:
        col = ep.close()
        a, b = ep.bodies
        if "robot" in ep.bodies:
            self.robot_collisions.append(col)
            other = b if a == "robot" else a
            blamed = {other} if other in self.tracks else set()
            blamed |= {c for s, e, c in self.spans if s <= ep.time <= e}
            for cid in blamed:
                self.tracks[cid].collisions.append(col)
        else:
            for cid in ep.bodies:
                if cid in self.tracks:
                    self.tracks[cid].collisions.append(col)

    def _monitor(self, t: float) -> None:
        for cid, chair in self.sim.chairs.items():
            tr = self.tracks[cid]
            tr.max_tilt = max(tr.max_tilt, chair.tilt())
        if self.held is not None:
            k, a = self.tl.segment(t)
            planned = self.tl.chair_pose(k, a)
            if planned is not None and self.tl.held[k] == self.held:
                sim = self.sim.chairs[self.held].pose()
                tr = self.tracks[self.held]
                tr.tracking_m = max(tr.tracking_m, sim.distance(planned))
                tr.tracking_rad = max(tr.tracking_rad, sim.yaw_error(planned))

    # -- the run -------------------------------------------------------------------------------
    def run(self) -> Verification:
        o = self.opt
        dt = o.dt
        total = self.tl.end + o.settle_s
        n_steps = max(1, math.ceil(total / dt))
        events = list(self.events)
        monitor_every = max(1, round(_MONITOR_DT / dt))
        scene = self.sim.scene
        t0 = time.perf_counter()
        for i in range(n_steps):
            t = (i + 1) * dt
            while events and events[0].time <= t - dt + 1e-9:
                self._apply(events.pop(0))
            self._drive_robot(min(t, self.tl.end), dt)
            scene.step()
            if i == 0:
                self._contacts(t, first=True)
            elif i % o.contact_every == 0:
                self._contacts(t, first=False)
            if i % monitor_every == 0:
                self._monitor(t)
        for ep in list(self.open.values()):
            self._close(ep)
        self.open.clear()
        wall = time.perf_counter() - t0
        chairs = {cid: self._judge(cid) for cid in self.sim.chairs}
        ok = all(c.success for c in chairs.values()) and not self.robot_collisions
        self.robot_collisions.sort(key=lambda c: c.time)
        log.info(
            "verified %s: %s, %.1f s simulated in %.1f s (%.0fx real time)",
            self.domain.name,
            "success" if ok else "FAILED",
            n_steps * dt,
            wall,
            n_steps * dt / max(wall, 1e-9),
        )
        return Verification(ok, chairs, self.robot_collisions, n_steps * dt, wall, n_steps)

    def _judge(self, cid: str) -> ChairVerification:
        o = self.opt
        chair = self.sim.chairs[cid]
        slot_id = self.domain.assignment[cid]
        slot = self.domain.slots[slot_id]
        final = chair.pose()
        tr = self.tracks[cid]
        pos_err = final.distance(slot.pose)
        yaw_err = final.yaw_error(slot.pose)
        lin, ang = chair.speed()
        at_rest = lin <= o.rest_speed and ang <= o.rest_angular_speed
        table = next(tb for tb in self.domain.tables if tb.id == slot.table)
        spec = self.domain.table_spec
        top = Box2(table.pose, spec.depth, spec.width)
        front = final.transform(np.array([[self.domain.chair_spec.depth / 2, 0.0]]))
        under = bool(top.contains(front)[0])
        v = ChairVerification(
            chair=cid,
            slot=slot_id,
            moved=any(a.chair == cid for a in self.plan.actions),
            collisions=sorted(tr.collisions, key=lambda c: c.time),
            start_collides=bool(self.start_contacts[cid]),
            start_contacts=sorted(self.start_contacts[cid]),
            tipped=tr.max_tilt > o.tilt_threshold_rad,
            max_tilt_rad=tr.max_tilt,
            at_rest=at_rest,
            seat_under_top=under,
            final_pose=(final.x, final.y, final.yaw),
            position_error_m=pos_err,
            yaw_error_rad=yaw_err,
            displacement_m=final.distance(self.starts[cid]),
            tracking_error_m=tr.tracking_m,
            tracking_error_rad=tr.tracking_rad,
            held_contacts=self.held_contacts.get(cid, 0),
        )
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
        if pos_err > o.position_tolerance_m or yaw_err > o.yaw_tolerance_rad:
            reasons.append(
                f"not in slot {slot_id}: {pos_err * 100:.1f} cm, {math.degrees(yaw_err):.1f} deg"
            )
        if not under:
            reasons.append("seat not under the table top")
        if not at_rest:
            reasons.append(f"not at rest ({lin:.3f} m/s, {ang:.3f} rad/s)")
        v.reason = "; ".join(reasons)
        v.success = not reasons
        return v


def run_verification(
    domain: Domain, plan: Plan, options: VerifyOptions, robot: AeroRobot | None = None
) -> Verification:
    """Simulate ``plan`` in ``domain`` and judge every chair (see the module docstring)."""
    return _Player(domain, plan, options, robot or default_robot()).run()
