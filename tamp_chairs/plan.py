"""Plans: symbolic actions over one timed trajectory, with a JSON round trip.

The trajectory is stored column-wise: time ``t`` [s], base pose ``base`` (x [m], y [m], yaw
[rad]), the id of the ``held`` chair (or null) and its pose ``held_pose``, and optionally the
``joints`` of the arms, waist and lift (names in ``joint_names``).  Each action names the slice
``[start, end]`` (inclusive sample indices) of the trajectory it covers.

The format is published as a JSON Schema (draft 2020-12) and checked on load; see
:mod:`tamp_chairs.plan_format`.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tamp_chairs.config import MAX_PLAN_BYTES, read_input
from tamp_chairs.errors import PlanError
from tamp_chairs.geometry import Pose2, interpolate_path
from tamp_chairs.plan_format import (
    ACTION_TYPES,
    MAX_PLAN_DURATION_S,
    MAX_PLAN_SAMPLES,
    SCHEMA_VERSION,
    parse_plan_json,
    plan_schema,
    validate_plan_json,
)

if TYPE_CHECKING:
    from tamp_chairs.domain import Domain

__all__ = [
    "ACTION_TYPES",
    "MAX_PLAN_DURATION_S",
    "MAX_PLAN_SAMPLES",
    "SCHEMA_VERSION",
    "Action",
    "Plan",
    "PlanBuilder",
    "Trajectory",
    "active_modes",
    "load_plan_and_domain",
    "plan_schema",
    "validate_plan_json",
]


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

    def check_chairs(self, chair_ids: Iterable[str], *, file: str | Path | None = None) -> None:
        """Check that every chair the plan names is one of ``chair_ids`` (the domain's, when a
        saved plan is replayed in the room it was made for).

        Raises:
            PlanError: a chair of ``initial_chairs`` (and so of the actions and ``held``) that
                is not in ``chair_ids``; ``file`` is named.
        """
        known = set(chair_ids)
        for cid in self.initial_chairs:
            if cid not in known:
                listed = ", ".join(sorted(known)[:12]) + (", ..." if len(known) > 12 else "")
                raise PlanError(
                    f"chair {cid!r} is not in the domain {self.domain!r} (its chairs: "
                    f"{listed or 'none'})",
                    file=file,
                    key=f"initial_chairs.{cid}",
                )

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
        """Write ``plan.json`` (a non-finite number is refused, as :meth:`load` would)."""
        text = json.dumps(self.to_json(), indent=1, allow_nan=False)
        Path(path).write_text(text + "\n", encoding="utf-8")

    @classmethod
    def from_json(cls, data: Any, *, file: str | Path | None = None) -> Plan:
        """Read the ``plan.json`` format (parsed JSON data), checked by
        :func:`validate_plan_json`.

        Args:
            data: the parsed file.
            file: the file it was read from, named in errors.

        Raises:
            PlanError: ``data`` is not a valid plan; the error names the key path of the
                offending value (``trajectory.base[3]``).
        """
        try:
            validate_plan_json(data)
        except PlanError as exc:
            if file is None:
                raise
            raise PlanError(exc.message, file=file, key=exc.key, line=exc.line) from None
        tr = data["trajectory"]
        joints = tr.get("joints")
        traj = Trajectory(
            t=list(tr["t"]),
            base=[list(b) for b in tr["base"]],
            held=list(tr["held"]),
            held_pose=[None if p is None else list(p) for p in tr["held_pose"]],
            joints=None if joints is None else [list(q) for q in joints],
            joint_names=None if joints is None else list(tr["joint_names"]),
        )
        actions = [
            Action(a["type"], a["chair"], a["mode"], int(a["start"]), int(a["end"]), a["info"])
            for a in data["actions"]
        ]
        return cls(
            domain=data["domain"],
            seed=int(data["seed"]),
            planner=data["planner"],
            initial_chairs={k: list(v) for k, v in data["initial_chairs"].items()},
            actions=actions,
            trajectory=traj,
            domain_file=data["domain_file"],
        )

    @classmethod
    def load(cls, path: str | Path) -> Plan:
        """Read ``plan.json`` from ``path`` (through :func:`~tamp_chairs.config.read_input`).

        Raises:
            PlanError: the file is missing, too large, not UTF-8, not JSON (the line is named),
                holds a NaN or infinite number, or is not a valid plan (the key is named).
        """
        text = read_input(path, PlanError, limit=MAX_PLAN_BYTES)
        return cls.from_json(parse_plan_json(text, str(path)), file=path)


def active_modes(plan: Plan) -> list[str | None]:
    """The grasp mode active at each trajectory sample (``None``: the hands are free).

    A sample takes the ``mode`` of the action that covers it (its ``start``..``end``,
    inclusive), except an ``approach`` (the hands are free while the robot drives to the
    chair); where two actions share a sample, the later one counts.  The top view and
    ``plan.html`` colour the base path by it, and the physics check grips a chair with the
    hands of the mode active where the plan starts holding it.
    """
    modes: list[str | None] = [None] * len(plan.trajectory)
    for a in plan.actions:
        if a.type == "approach" or a.mode is None:
            continue
        for i in range(max(a.start, 0), min(a.end, len(modes) - 1) + 1):
            modes[i] = a.mode
    return modes


# -- the plan.json format -----------------------------------------------------------------------
class PlanBuilder:
    """Appends timed motions to a :class:`Plan`.

    Args:
        plan: the plan to extend (its trajectory must be empty or end at ``start``).
        start: the base pose at time 0.
        speed: base speed [m/s]; ``speed_held`` while holding a chair; ``turn_rate`` [rad/s]
            (the motion layer's options give them: ``base_speed``, ``base_speed_held``,
            ``turn_rate``).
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


def load_plan_and_domain(plan_path: str | Path) -> tuple[Domain, Plan]:
    """A saved ``plan.json`` and the domain it was made for, both checked before any work.

    The domain is reloaded from the plan's ``domain_file`` and ``seed``; a relative path is
    tried from the working folder, then next to the plan and in the folders above it.

    Raises:
        PlanError: the plan cannot be read or is not valid (:meth:`Plan.load`), names no domain
            file that exists, or names a chair the domain does not have.
        DomainError: the domain file is not valid.
    """
    from tamp_chairs.domain import load_domain

    path = Path(plan_path)
    plan = Plan.load(path)
    if not plan.domain_file or plan.domain_file == "<code>":
        raise PlanError(
            "names no domain file to reload (the plan was made for a room built in code)",
            file=path,
            key="domain_file",
        )
    domain_path = Path(plan.domain_file)
    if not domain_path.is_absolute() and not domain_path.is_file():
        for base in (path.parent, *path.resolve().parents):
            if (base / domain_path).is_file():
                domain_path = base / domain_path
                break
    if not domain_path.is_file():
        raise PlanError(
            f"domain file {plan.domain_file} not found (looked from the working folder, next "
            "to the plan and in the folders above it)",
            file=path,
            key="domain_file",
        )
    domain = load_domain(domain_path, seed=plan.seed)
    plan.check_chairs((c.id for c in domain.chairs), file=path)
    return domain, plan
