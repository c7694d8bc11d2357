"""Plans: symbolic actions over one timed trajectory, with a JSON round trip.

The trajectory is stored column-wise: time ``t`` [s], base pose ``base`` (x [m], y [m], yaw
[rad]), the id of the ``held`` chair (or null) and its pose ``held_pose``, and optionally the
``joints`` of the arms, waist and lift (names in ``joint_names``).  Each action names the slice
``[start, end]`` (inclusive sample indices) of the trajectory it covers.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tamp_chairs.errors import PlanError
from tamp_chairs.geometry import Pose2, interpolate_path

__all__ = ["ACTION_TYPES", "SCHEMA_VERSION", "Action", "Plan", "PlanBuilder", "Trajectory"]

SCHEMA_VERSION = 1
ACTION_TYPES = ("approach", "grasp", "transport", "regrasp", "rotate", "stow", "release")


@dataclass
class Action:
    """One symbolic action: ``type`` (see :data:`ACTION_TYPES`), the ``chair`` id, the grasp
    ``mode`` where it applies, its trajectory slice ``start``..``end`` and free-form ``info``."""

    type: str
    chair: str
    mode: str | None
    start: int
    end: int
    info: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The action as plain JSON data."""
        return {
            "type": self.type,
            "chair": self.chair,
            "mode": self.mode,
            "start": self.start,
            "end": self.end,
            "info": self.info,
        }


@dataclass
class Trajectory:
    """Timed samples of the whole plan (see the module docstring)."""

    t: list[float] = field(default_factory=list)
    base: list[list[float]] = field(default_factory=list)
    held: list[str | None] = field(default_factory=list)
    held_pose: list[list[float] | None] = field(default_factory=list)
    joints: list[list[float]] | None = None
    joint_names: list[str] | None = None

    def __len__(self) -> int:
        return len(self.t)

    def to_json(self) -> dict[str, Any]:
        """The trajectory as plain JSON data (floats rounded to 1e-6)."""

        def r(v: list[float]) -> list[float]:
            return [round(x, 6) for x in v]

        out: dict[str, Any] = {
            "t": r(self.t),
            "base": [r(b) for b in self.base],
            "held": self.held,
            "held_pose": [None if p is None else r(p) for p in self.held_pose],
        }
        if self.joints is not None:
            out["joint_names"] = self.joint_names
            out["joints"] = [r(q) for q in self.joints]
        return out


@dataclass
class Plan:
    """A whole plan for a domain."""

    domain: str
    seed: int
    planner: str
    initial_chairs: dict[str, list[float]]
    actions: list[Action] = field(default_factory=list)
    trajectory: Trajectory = field(default_factory=Trajectory)
    domain_file: str | None = None
    schema_version: int = SCHEMA_VERSION

    def chair_poses(self, index: int | None = None) -> dict[str, Pose2]:
        """Every chair's pose at trajectory sample ``index`` (default: the end of the plan)."""
        poses = {cid: Pose2.from_array(p) for cid, p in self.initial_chairs.items()}
        n = len(self.trajectory) if index is None else index + 1
        for held, pose in zip(self.trajectory.held[:n], self.trajectory.held_pose[:n], strict=True):
            if held is not None and pose is not None:
                poses[held] = Pose2.from_array(pose)
        return poses

    def to_json(self) -> dict[str, Any]:
        """The plan as plain JSON data (the ``plan.json`` format)."""
        return {
            "schema_version": self.schema_version,
            "domain": self.domain,
            "domain_file": self.domain_file,
            "seed": self.seed,
            "planner": self.planner,
            "initial_chairs": {k: [round(x, 6) for x in v] for k, v in self.initial_chairs.items()},
            "actions": [a.to_json() for a in self.actions],
            "trajectory": self.trajectory.to_json(),
        }

    def save(self, path: str | Path) -> None:
        """Write ``plan.json``."""
        Path(path).write_text(json.dumps(self.to_json(), indent=1) + "\n", encoding="utf-8")

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Plan:
        """Read the ``plan.json`` format.

        Raises:
            PlanError: wrong schema version or missing fields.
        """
        try:
            version = data["schema_version"]
            if version != SCHEMA_VERSION:
                raise PlanError(f"plan schema_version {version} is not {SCHEMA_VERSION}")
            tr = data["trajectory"]
            traj = Trajectory(
                t=list(tr["t"]),
                base=list(tr["base"]),
                held=list(tr["held"]),
                held_pose=list(tr["held_pose"]),
                joints=tr.get("joints"),
                joint_names=tr.get("joint_names"),
            )
            actions = [
                Action(a["type"], a["chair"], a["mode"], a["start"], a["end"], a.get("info", {}))
                for a in data["actions"]
            ]
            return cls(
                domain=data["domain"],
                seed=data["seed"],
                planner=data["planner"],
                initial_chairs=dict(data["initial_chairs"]),
                actions=actions,
                trajectory=traj,
                domain_file=data.get("domain_file"),
            )
        except (KeyError, TypeError) as exc:
            raise PlanError(f"not a tamp-chairs plan: missing or bad field {exc}") from None

    @classmethod
    def load(cls, path: str | Path) -> Plan:
        """Read ``plan.json`` from ``path``."""
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise PlanError(f"{path}: cannot read plan: {exc}") from None
        return cls.from_json(data)


class PlanBuilder:
    """Appends timed motions to a :class:`Plan`.

    Args:
        plan: the plan to extend (its trajectory must be empty or end at ``start``).
        start: the base pose at time 0.
        speed: base speed [m/s]; ``speed_held`` while holding a chair; ``turn_rate`` [rad/s].
        sample: largest motion of the base between two samples [m].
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
        speed: float = 0.30,
        speed_held: float = 0.20,
        turn_rate: float = 0.6,
        sample: float = 0.05,
        joint_names: Sequence[str] | None = None,
        joints: Sequence[float] | None = None,
        joint_velocity: Sequence[float] | None = None,
        velocity_fraction: float = 0.95,
    ) -> None:
        if not 0 < velocity_fraction <= 1:
            raise ValueError(f"velocity_fraction must be in (0, 1], got {velocity_fraction}")
        self.joint_velocity: list[float] | None = None
        if joint_velocity is not None:
            self.joint_velocity = [float(v) for v in joint_velocity]
            n = None if joint_names is None else len(joint_names)
            if n != len(self.joint_velocity):
                raise ValueError(
                    f"joint_velocity has {len(self.joint_velocity)} limits for {n} joint_names"
                )
            bad = [
                (name, v)
                for name, v in zip(joint_names or (), self.joint_velocity, strict=True)
                if not 0 < v < float("inf")
            ]
            if bad:
                raise ValueError(f"joint velocity limits must be positive, got {bad}")
        self.velocity_fraction = velocity_fraction
        self.plan = plan
        self.speed, self.speed_held, self.turn_rate, self.sample = (
            speed,
            speed_held,
            turn_rate,
            sample,
        )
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
        speed limits."""
        speed = self.speed if self.held is None else self.speed_held
        dense = interpolate_path(list(path), 0.0, self.sample)
        t = self.time
        for a, b in itertools.pairwise(dense):
            t += max(a.distance(b) / speed, a.yaw_error(b) / self.turn_rate, 1e-3)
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
        """The duration [s] of each step from ``start`` through ``waypoints``: ``dt`` [s], or
        the time the most limited joint needs at ``velocity_fraction`` of its velocity limit
        (``max_i |Δq_i| / (f v̄_i)``), whichever is longer.

        Raises:
            ValueError: ``dt`` is negative.
        """
        if not dt >= 0:
            raise ValueError(f"dt must be >= 0 s, got {dt}")
        limits = self.joint_velocity
        if limits is None:
            return [dt] * len(waypoints)
        f = self.velocity_fraction
        out, prev = [], start
        for q in waypoints:
            need = max(
                (abs(b - a) / (f * v) for a, b, v in zip(prev, q, limits, strict=True)),
                default=0.0,
            )
            out.append(max(dt, need))
            prev = q
        return out
