"""The plan's data: symbolic actions over one timed trajectory, with the JSON round trip of
``plan.json`` (see :mod:`tamp_chairs.plan`)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tamp_chairs.config import MAX_PLAN_BYTES, read_input
from tamp_chairs.errors import PlanError
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan.schema import SCHEMA_VERSION, parse_plan_json, validate_plan_json

__all__ = ["Action", "Plan", "Trajectory", "active_modes"]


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
        """The action as plain JSON data (its fields, in order)."""
        return dataclasses.asdict(self)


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
    robot_file: str | None = None
    assignment: dict[str, str] | None = None
    """The chair -> slot assignment the plan was made for, where the sequencer chose it
    (``None``: the domain file's)."""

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
            **({} if self.assignment is None else {"assignment": dict(self.assignment)}),
            "actions": [a.to_json() for a in self.actions],
            "trajectory": self.trajectory.to_json(),
            **({} if self.robot_file is None else {"robot_file": self.robot_file}),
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
            robot_file=data.get("robot_file"),
            assignment=None if data.get("assignment") is None else dict(data["assignment"]),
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
