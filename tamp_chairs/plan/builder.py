"""Building a plan: :class:`PlanBuilder` appends timed motions and actions to a
:class:`~tamp_chairs.plan.Plan`; :class:`JointTiming` times each joint step by the joints'
velocity limits."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from tamp_chairs.geometry import Pose2, interpolate_path
from tamp_chairs.plan.model import Action, Plan
from tamp_chairs.plan.schema import ACTION_TYPES

__all__ = ["JointTiming", "PlanBuilder"]


@dataclass(frozen=True)
class JointTiming:
    """How long a joint step takes: ``dt`` [s], or the time the most limited joint needs at
    ``fraction`` of its velocity limit, whichever is longer.

    Attributes:
        names: the joints (``None``: no joints).
        limits: their velocity limits [rad/s or m/s], in ``names`` order (``None``: every step
            takes ``dt``).
        fraction: the share of a velocity limit a joint motion may use, in (0, 1].

    Raises:
        ValueError: ``fraction`` outside (0, 1], ``limits`` of another length than ``names``,
            or a limit that is not positive.
    """

    names: tuple[str, ...] | None = None
    limits: tuple[float, ...] | None = None
    fraction: float = 0.95

    def __post_init__(self) -> None:
        if not 0 < self.fraction <= 1:
            raise ValueError(f"velocity_fraction must be in (0, 1], got {self.fraction}")
        if self.limits is None:
            return
        n = None if self.names is None else len(self.names)
        if n != len(self.limits):
            raise ValueError(f"joint_velocity has {len(self.limits)} limits for {n} joint_names")
        bad = [
            (name, v)
            for name, v in zip(self.names or (), self.limits, strict=True)
            if not 0 < v < float("inf")
        ]
        if bad:
            raise ValueError(f"joint velocity limits must be positive, got {bad}")

    def step_times(
        self, start: Sequence[float], waypoints: Sequence[Sequence[float]], dt: float
    ) -> list[float]:
        """The duration [s] of each step from ``start`` through ``waypoints``: ``dt`` [s], or
        the time the most limited joint needs at ``fraction`` of its velocity limit
        (``max_i |Δq_i| / (f v̄_i)``), whichever is longer.

        Raises:
            ValueError: ``dt`` is negative.
        """
        if not dt >= 0:
            raise ValueError(f"dt must be >= 0 s, got {dt}")
        limits = self.limits
        if limits is None:
            return [dt] * len(waypoints)
        f = self.fraction
        out, prev = [], start
        for q in waypoints:
            need = max(
                (abs(b - a) / (f * v) for a, b, v in zip(prev, q, limits, strict=True)),
                default=0.0,
            )
            out.append(max(dt, need))
            prev = q
        return out


class PlanBuilder:
    """Appends timed motions to a :class:`Plan`.

    Args:
        plan: the plan to extend (its trajectory must be empty or end at ``start``).
        start: the base pose at time 0.
        speed: base speed [m/s]; ``speed_held`` while holding a chair; ``turn_rate`` [rad/s],
            ``turn_rate_held`` while holding a chair (``None``: ``turn_rate``) (the motion
            layer's options give them: ``base_speed``, ``base_speed_held``, ``turn_rate``,
            ``turn_rate_held``).
        sample: largest motion of the base between two samples [m] (``sample_step``).
        joint_names: the joints of the trajectory's ``joints`` (``None``: base only).
        joints: their configuration at the start [rad or m].
        joint_velocity: the joints' velocity limits [rad/s or m/s], in ``joint_names`` order;
            :meth:`move_joints` times every step so that no joint exceeds
            ``velocity_fraction`` of its limit (``None``: steps are timed by ``dt`` alone).
        velocity_fraction: the share of a velocity limit a joint motion may use, in (0, 1].

    Raises:
        ValueError: ``joint_velocity`` of another length than ``joint_names``, a limit that is
            not positive, or ``velocity_fraction`` outside (0, 1].
    """

    def __init__(
        self,
        plan: Plan,
        start: Pose2,
        *,
        speed: float,
        speed_held: float,
        turn_rate: float,
        sample: float,
        turn_rate_held: float | None = None,
        joint_names: Sequence[str] | None = None,
        joints: Sequence[float] | None = None,
        joint_velocity: Sequence[float] | None = None,
        velocity_fraction: float = 0.95,
    ) -> None:
        self.timing = JointTiming(
            None if joint_names is None else tuple(joint_names),
            None if joint_velocity is None else tuple(float(v) for v in joint_velocity),
            velocity_fraction,
        )
        self.plan = plan
        self.speed, self.speed_held = speed, speed_held
        self.turn_rate, self.sample = turn_rate, sample
        self.turn_rate_held = turn_rate if turn_rate_held is None else turn_rate_held
        self.pose = start
        self.held: str | None = None
        self.held_in_base: Pose2 | None = None
        self.joints: list[float] | None = None if joints is None else list(joints)
        self._open: Action | None = None
        if joint_names is not None:
            plan.trajectory.joint_names = list(joint_names)
            plan.trajectory.joints = []
        if not plan.trajectory.t:
            self._append(0.0, start)

    @property
    def index(self) -> int:
        """Index of the last sample."""
        return len(self.plan.trajectory) - 1

    @property
    def time(self) -> float:
        """Time of the last sample [s]."""
        return self.plan.trajectory.t[-1]

    def _append(self, t: float, pose: Pose2, held_pose: Pose2 | None = None) -> None:
        tr = self.plan.trajectory
        tr.t.append(t)
        tr.base.append(pose.as_list())
        tr.held.append(self.held)
        if held_pose is None and self.held is not None and self.held_in_base is not None:
            held_pose = pose @ self.held_in_base
        tr.held_pose.append(None if self.held is None or held_pose is None else held_pose.as_list())
        if tr.joints is not None and self.joints is not None:
            tr.joints.append(list(self.joints))
        self.pose = pose

    # -- actions -------------------------------------------------------------------------------
    def begin(self, kind: str, chair: str, mode: str | None, **info: Any) -> None:
        """Start action ``kind``; the samples appended until :meth:`end` belong to it."""
        if kind not in ACTION_TYPES:
            raise ValueError(f"unknown action type {kind!r}; known: {', '.join(ACTION_TYPES)}")
        self._open = Action(kind, chair, mode, self.index, self.index, dict(info))

    def end(self) -> Action:
        """Close the current action and add it to the plan."""
        action, self._open = self._open, None
        if action is None:
            raise RuntimeError("end() without begin()")
        action.end = self.index
        self.plan.actions.append(action)
        return action

    # -- samples -------------------------------------------------------------------------------
    def hold(self, chair: str | None, in_base: Pose2 | None = None) -> None:
        """From the next sample on, ``chair`` is held at ``in_base`` (``None``: hands free)."""
        self.held, self.held_in_base = chair, in_base

    def move(self, path: Sequence[Pose2]) -> None:
        """Drive the base along ``path`` (its first pose is the current pose), timed by the
        speed limits: the base's speed and turn rate, and while a chair is held, the chair's
        speed too (a base that turns swings a chair held in front of it faster than it drives
        itself, and a chair swung fast on one hand tips) and its turn rate."""
        speed = self.speed if self.held is None else self.speed_held
        turn_rate = self.turn_rate if self.held is None else self.turn_rate_held
        dense = interpolate_path(list(path), 0.0, self.sample)
        grip = self.held_in_base if self.held is not None else None
        t = self.time
        for a, b in itertools.pairwise(dense):
            step = max(a.distance(b) / speed, a.yaw_error(b) / turn_rate, 1e-3)
            if grip is not None:
                step = max(step, (a @ grip).distance(b @ grip) / self.speed_held)
            t += step
            self._append(t, b)

    def wait(self, duration: float) -> None:
        """Stay put for ``duration`` [s]."""
        self._append(self.time + duration, self.pose)

    def move_joints(
        self,
        waypoints: Sequence[Sequence[float]],
        dt: float,
        chair_path: Sequence[Pose2] | None = None,
    ) -> None:
        """Move the joints through ``waypoints`` (the first is the current configuration), the
        base standing still.  Each step takes ``dt`` [s], or longer where a joint would exceed
        ``velocity_fraction`` of its velocity limit (:meth:`step_times`).  With ``chair_path``
        (one pose per waypoint) the held chair follows it (the arms push it) and stays held at
        its last pose."""
        qs = [[float(v) for v in q] for q in waypoints[1:]]
        before = self.joints if self.joints is not None else waypoints[0]
        for k, (q, step) in enumerate(zip(qs, self.step_times(before, qs, dt), strict=True), 1):
            self.joints = q
            self._append(self.time + step, self.pose, None if chair_path is None else chair_path[k])
        if chair_path is not None and self.held is not None:
            self.held_in_base = chair_path[-1].relative_to(self.pose)

    def step_times(
        self, start: Sequence[float], waypoints: Sequence[Sequence[float]], dt: float
    ) -> list[float]:
        """The duration [s] of each step from ``start`` through ``waypoints``
        (:meth:`JointTiming.step_times`).

        Raises:
            ValueError: ``dt`` is negative.
        """
        return self.timing.step_times(start, waypoints, dt)
