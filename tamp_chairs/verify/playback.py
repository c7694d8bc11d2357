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
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import Plan
from tamp_chairs.robot import AeroRobot, GraspMode
from tamp_chairs.verify.backend import sapien, yaw_quat
from tamp_chairs.verify.contacts import ChairTrack, ContactMonitor
from tamp_chairs.verify.judge import judge_chair
from tamp_chairs.verify.keep_clear import KeepClearWatch
from tamp_chairs.verify.options import VerifyOptions
from tamp_chairs.verify.result import Verification
from tamp_chairs.verify.scene import BASE_JOINTS, SimScene, build_scene
from tamp_chairs.verify.sim_chair import ChairHandle
from tamp_chairs.verify.timeline import GraspEvent, Timeline, chair_spans, grasp_events

__all__ = ["Playback", "run_verification"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
Base = tuple[float, float, float]  # a base pose commanded to the drives: x [m], y [m], yaw [rad]
_X_TO_Z = sapien.Pose([0, 0, 0], [math.sqrt(0.5), 0.0, -math.sqrt(0.5), 0.0])
MONITOR_DT = 0.05  # tilt and tracking checks [s]


class _Segment:
    """What the driver needs of one timeline segment, as Python floats: the base at its start
    and its change over it (``None``: the timeline is over), the base velocity [m/s, rad/s],
    the arm at its start, the arm joints that move along it and their change."""

    __slots__ = ("arm", "base", "change", "dq", "fixed", "moving", "velocity")

    def __init__(self, tl: Timeline, k: int) -> None:
        last = k + 1 >= len(tl.t)
        b0 = tl.base[-1] if last else tl.base[k]
        self.base: list[float] = b0.tolist()
        self.change: list[float] | None = None
        self.velocity: list[float] = [0.0, 0.0, 0.0]
        self.arm: list[float] = (tl.joints[-1] if last else tl.joints[k]).tolist()
        self.dq: list[float] = []
        self.moving: list[int] = []
        if not last:
            db = tl.base[k + 1] - b0
            span = float(tl.t[k + 1] - tl.t[k])
            self.change = db.tolist()
            if span > 0:
                self.velocity = (db / span).tolist()
            if tl.moving_joints[k]:
                dq = tl.joints[k + 1] - tl.joints[k]
                self.moving = np.flatnonzero(dq).tolist()
                self.dq = dq.tolist()
        moving = set(self.moving)
        self.fixed = [i for i in range(len(self.arm)) if i not in moving]


class _RobotDriver:
    """The robot's drives following the timeline: the planar base joints (position and
    velocity targets) and the arm joints (position targets, set only where they change).

    What holds along a timeline segment (the base velocity target, the arm joints that do not
    move) is sent to PhysX once per segment; the base's position target at every step.
    """

    def __init__(self, sim: SimScene, timeline: Timeline) -> None:
        self.sim, self.tl = sim, timeline
        self.arm_names = list(sim.arm_joints)
        self._arm_joints = [sim.arm_joints[n] for n in self.arm_names]
        self._last_arm: list[float] | None = None
        self._segment: tuple[Timeline, int, int] | None = None  # (timeline, revision, k)
        self._seg: _Segment | None = None

    def place(self) -> None:
        """Put the robot at the timeline's start, at rest, with its drives there."""
        robot = self.sim.robot
        names = [j.name for j in robot.active_joints]
        q = np.zeros(len(names))
        start = dict(zip(BASE_JOINTS, self.tl.base[0], strict=True))
        start.update(zip(self.arm_names, self.tl.joints[0], strict=True))
        for i, n in enumerate(names):
            q[i] = start.get(n, 0.0)
        robot.set_qpos(q.astype(np.float32))
        robot.set_qvel(np.zeros(len(names), dtype=np.float32))
        for j, v in zip(self.sim.base_joints, self.tl.base[0], strict=True):
            j.set_drive_target(float(v))
        self._set_arm_joints(range(len(self._arm_joints)), self.tl.joints[0].tolist())

    def drive(self, t: float, target: Callable[[float, Base], Base] | None = None) -> None:
        """Set the drive targets to the timeline at ``t`` [s] (interpolated); ``target``
        turns the timeline's base pose (x [m], y [m], yaw [rad]) into the commanded one (a
        feedback)."""
        tl = self.tl
        k, a = tl.segment(t)
        key = (tl, tl.revision, k)
        seg = self._seg
        if key != self._segment or seg is None:  # a new segment: what holds all along it
            seg = self._seg = _Segment(tl, k)
            self._segment = key
            for j, v in zip(self.sim.base_joints, seg.velocity, strict=True):
                j.set_drive_velocity_target(v)
            self._set_arm_joints(seg.fixed, [seg.arm[i] for i in seg.fixed])
        if seg.moving:
            q0, dq = seg.arm, seg.dq
            self._set_arm_joints(seg.moving, [q0[i] + a * dq[i] for i in seg.moving])
        b, d = seg.base, seg.change
        if d is None:
            base: Base = (b[0], b[1], b[2])
        else:
            base = (b[0] + a * d[0], b[1] + a * d[1], b[2] + a * d[2])
        if target is not None:
            base = target(t, base)
        # sent at every step, even unchanged: a drive target wakes the robot (PhysX's
        # autowake), and a robot left to sleep would step differently
        for j, p in zip(self.sim.base_joints, base, strict=True):
            j.set_drive_target(p)

    def _set_arm_joints(self, which: Sequence[int], q: Sequence[float]) -> None:
        """The targets of arm joints ``which`` to ``q`` (one value each) where they moved by
        over 1e-7 since the call before (a joint creeping slower than that keeps its target
        until it speeds up)."""
        last = self._last_arm
        if last is None:
            last = self._last_arm = [math.nan] * len(self._arm_joints)
        joints = self._arm_joints
        for i, v in zip(which, q, strict=True):
            if not abs(v - last[i]) <= 1e-7:
                joints[i].set_drive_target(v)
            last[i] = v


class _Grasps:
    """The drives that hold chairs: one from each grasping hand to the chair's backrest."""

    def __init__(self, sim: SimScene, options: VerifyOptions, robot: AeroRobot) -> None:
        self.sim, self.opt = sim, options
        self.hand_links = {s: robot.config.hands[s].hand for s in ("left", "right")}
        self.drives: dict[str, list[Any]] = {}

    def attach(self, cid: str, mode: str | None) -> None:
        """Hold chair ``cid`` with the hands of ``mode`` (both where ``None``)."""
        sides = GraspMode.named(mode or GraspMode.TWO_ARM).sides
        self.drives[cid] = [self._drive(side, cid) for side in sides]

    def detach(self, cid: str) -> None:
        """Let chair ``cid`` go."""
        for d in self.drives.pop(cid, []):
            d.entity.remove_component(d)
        self.sim.chairs[cid].seat.wake_up()

    def _drive(self, side: str, cid: str) -> Any:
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


class Playback:
    """One playback: the scene, the plan's timeline, and the robot's drives, the grasps and
    the contact monitor stepped together.

    Args:
        domain, plan, options, robot: the room, the plan, the physics options, the robot.
        starts: chair id -> where the chair really starts (default: the plan's
            ``initial_chairs``).
        chair_options: chair id -> the options its articulation is built with.

    Subclasses hook into every physics step (:meth:`before_step`, :meth:`base_target`) and
    every monitor check (:meth:`monitor`); the closed loop
    (:mod:`~tamp_chairs.verify.closed_loop`) does.
    """

    def __init__(
        self,
        domain: Domain,
        plan: Plan,
        options: VerifyOptions,
        robot: AeroRobot,
        starts: Mapping[str, Pose2] | None = None,
        chair_options: Mapping[str, VerifyOptions] | None = None,
    ) -> None:
        self.domain, self.plan, self.opt, self.robot = domain, plan, options, robot
        planned = {cid: Pose2.from_array(p) for cid, p in plan.initial_chairs.items()}
        self.starts = {c.id: planned.get(c.id, c.pose) for c in domain.chairs}
        self.starts.update(starts or {})
        self.sim: SimScene = build_scene(domain, self.starts, robot, options, chair_options)
        arm_names = list(self.sim.arm_joints)
        reset = robot.reset_configuration()
        reset_by_name = dict(zip(robot.joint_names, reset, strict=True))
        self.reset_arm = np.array([reset_by_name.get(n, 0.0) for n in arm_names])
        self.tl = Timeline(plan, arm_names, self.reset_arm)
        self.events = grasp_events(plan, self.tl)
        self.tracks = {cid: ChairTrack() for cid in self.sim.chairs}
        spans = chair_spans(plan, self.tl)
        self.contacts = ContactMonitor(self.sim, options, spans, self.tracks)
        self.modes: dict[str, str | None] = {}
        self.grasps = _Grasps(self.sim, options, robot)
        self.driver = _RobotDriver(self.sim, self.tl)
        self.driver.place()
        self.keep_clear = KeepClearWatch(
            domain, robot.envelope_body().outline, options.penetration_tolerance_m
        )
        names = [j.name for j in self.sim.robot.active_joints]
        self._base_index = [names.index(n) for n in BASE_JOINTS]
        self.pending: list[GraspEvent] = []

    def base_pose(self) -> Pose2:
        """The simulated base pose (x [m], y [m], yaw [rad])."""
        q = self.sim.robot.get_qpos()
        return Pose2(*(float(q[i]) for i in self._base_index))

    def before_step(self, t: float) -> None:
        """Called before the physics step that ends at ``t`` [s] (nothing here)."""

    def base_target(self, t: float, base: Base) -> Base:
        """The base pose commanded at ``t`` [s], given the timeline's ``base`` (x, y, yaw):
        the timeline's, here (open loop)."""
        return base

    def monitor(self, t: float) -> None:
        """Called at every monitor check, after the tracking (nothing here)."""

    def extend(self, t: float) -> bool:
        """Called when the timeline and its settling time are over at ``t`` [s]: whether the
        run goes on (a subclass that gave the timeline more to do); here, never."""
        return False

    def _apply(self, ev: GraspEvent) -> None:
        chair = self.sim.chairs.get(ev.chair)
        if chair is None:
            log.warning("plan names chair %s, which the domain does not have", ev.chair)
            return
        contacts = self.contacts
        if ev.kind == "ignore":
            contacts.ignored.add(ev.chair)
            chair.set_backrest_grasp_contact(False)
        elif ev.kind == "restore":
            contacts.ignored.discard(ev.chair)
            chair.set_backrest_grasp_contact(True)
        elif ev.kind == "attach":
            contacts.held = ev.chair
            # the hands of the mode active where the hold starts (both where no action says)
            self.grasps.attach(ev.chair, ev.mode)
            self.modes[ev.chair] = ev.mode
            if ev.sideways:
                self._solver_iterations(chair, self.opt.side_push_solver_iterations)
        elif ev.kind == "detach":
            if contacts.held == ev.chair:
                contacts.held = None
            self.grasps.detach(ev.chair)
            self._solver_iterations(chair, self.opt.solver_iterations)

    def _solver_iterations(self, chair: ChairHandle, n: int) -> None:
        """PhysX position iterations of the robot and ``chair`` (their island takes the most
        of its bodies)."""
        for art in (self.sim.robot, chair.articulation):
            if art.get_solver_position_iterations() != n:
                art.set_solver_position_iterations(n)

    def _track(self, t: float) -> None:
        """Every chair's tilt, the held chair's distance to its planned pose, and entries into
        the keep-clear regions."""
        for cid, chair in self.sim.chairs.items():
            tr = self.tracks[cid]
            asleep = chair.base.sleeping
            # asleep now and at the last check: it has not moved since (PhysX keeps a woken
            # body awake for 0.4 s at least, longer than a check's period)
            if not (asleep and tr.asleep):
                tr.max_tilt = max(tr.max_tilt, chair.tilt())
            tr.asleep = asleep
        if self.keep_clear.regions:
            base = self.base_pose()
            chairs = {cid: c.pose() for cid, c in self.sim.chairs.items()}
            self.keep_clear.check(t, base, chairs)
        held = self.contacts.held
        if held is not None:
            k, a = self.tl.segment(t)
            planned = self.tl.chair_pose(k, a)
            if planned is not None and self.tl.held[k] == held:
                sim = self.sim.chairs[held].pose()
                tr = self.tracks[held]
                tr.tracking_m = max(tr.tracking_m, sim.distance(planned))
                tr.tracking_rad = max(tr.tracking_rad, sim.yaw_error(planned))

    def run(self) -> Verification:
        """Step the scene to the end of the plan and ``settle_s`` beyond; judge every chair."""
        o = self.opt
        dt = o.dt
        self.pending = list(self.events)
        monitor_every = max(1, round(MONITOR_DT / dt))
        scene = self.sim.scene
        t0 = time.perf_counter()
        i = 0
        while True:
            if i >= max(1, math.ceil((self.tl.end + o.settle_s) / dt)) and not self.extend(i * dt):
                break  # a replan moves the end; an extension adds to it
            t = (i + 1) * dt
            while self.pending and self.pending[0].time <= t - dt + 1e-9:
                self._apply(self.pending.pop(0))
            self.before_step(t)
            self.driver.drive(min(t, self.tl.end), self.base_target)
            scene.step()
            if i == 0:
                self.contacts.check(t, first=True)
            elif i % o.contact_every == 0:
                self.contacts.check(t, first=False)
            if i % monitor_every == 0:
                self._track(t)
                self.monitor(t)
            i += 1
        n_steps = i
        self.contacts.close_all()
        wall = time.perf_counter() - t0
        contacts = self.contacts
        for cid, tr in self.tracks.items():
            tr.collisions.extend(self.keep_clear.of(cid))
        chairs = {
            cid: judge_chair(
                self.domain,
                self.plan,
                o,
                chair,
                self.tracks[cid],
                self.starts[cid],
                contacts.start_contacts[cid],
                contacts.held_contacts.get(cid, 0),
            )
            for cid, chair in self.sim.chairs.items()
        }
        robot_collisions = contacts.robot_collisions + self.keep_clear.of("robot")
        ok = all(c.success for c in chairs.values()) and not robot_collisions
        robot_collisions.sort(key=lambda c: c.time)
        log.info(
            "verified %s: %s, %.1f s simulated in %.1f s (%.0fx real time)",
            self.domain.name,
            "success" if ok else "FAILED",
            n_steps * dt,
            wall,
            n_steps * dt / max(wall, 1e-9),
        )
        return Verification(ok, chairs, robot_collisions, n_steps * dt, wall, n_steps)


def run_verification(
    domain: Domain, plan: Plan, options: VerifyOptions, robot: AeroRobot | None = None
) -> Verification:
    """Simulate ``plan`` in ``domain`` and judge every chair (see the module docstring)."""
    return Playback(domain, plan, options, robot or domain.robot.model()).run()
