"""Plans: symbolic actions over one timed trajectory, with a JSON round trip.

The trajectory is stored column-wise: time ``t`` [s], base pose ``base`` (x [m], y [m], yaw
[rad]), the id of the ``held`` chair (or null) and its pose ``held_pose``, and optionally the
``joints`` of the arms, waist and lift (names in ``joint_names``).  Each action names the slice
``[start, end]`` (inclusive sample indices) of the trajectory it covers.

The format is published as a JSON Schema (draft 2020-12), ``tamp_chairs/schemas/plan.schema.json``
(:func:`plan_schema`); :func:`validate_plan_json` checks a parsed file against it and makes the
checks a schema cannot express (columns as long as ``t``, times non-decreasing, actions in order
inside the trajectory, chairs known).
"""

from __future__ import annotations

import copy
import functools
import itertools
import json
import re
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.config import MAX_PLAN_BYTES, read_input
from tamp_chairs.errors import PlanError
from tamp_chairs.geometry import Pose2, interpolate_path

if TYPE_CHECKING:
    from jsonschema.exceptions import ValidationError
    from jsonschema.protocols import Validator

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

SCHEMA_VERSION = 1
ACTION_TYPES = ("approach", "grasp", "transport", "regrasp", "rotate", "stow", "release")
#: Longest plan accepted [s] (the last time of its trajectory); the 8-chair school room's plan
#: lasts about 500 s.  Longer ones would keep ``verify`` and ``view`` busy without end.
MAX_PLAN_DURATION_S = 1e5
#: Most trajectory samples accepted in a plan (the school room's plan has about 3000).
MAX_PLAN_SAMPLES = 1_000_000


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
        return cls.from_json(_parse_json(text, str(path)), file=path)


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
_NUMBERS = frozenset({int, float})
#: The trajectory's long columns.  jsonschema would take about a second per megabyte of plan to
#: check their rows, so a quick test of types and lengths checks them, and only a row that fails
#: it goes through jsonschema (for the exact error).  A row that passes is valid under the schema
#: but for the range of ``t``, which :func:`_check_trajectory` checks.
_COLUMNS = ("t", "base", "held", "held_pose", "joints")


def _is_pose(p: Any) -> bool:
    return type(p) is list and len(p) == 3 and all(type(x) in _NUMBERS for x in p)


_ROW_OK: dict[str, Callable[[Any], bool]] = {
    "t": lambda x: type(x) in _NUMBERS,
    "base": _is_pose,
    "held": lambda h: h is None or type(h) is str,
    "held_pose": lambda p: p is None or _is_pose(p),
    "joints": lambda q: type(q) is list and all(type(x) in _NUMBERS for x in q),
}


@functools.cache
def _schema_text() -> str:
    return resources.files("tamp_chairs").joinpath("schemas/plan.schema.json").read_text("utf-8")


def plan_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of ``plan.json`` (``tamp_chairs/schemas/plan.schema.json``),
    a fresh copy."""
    schema: dict[str, Any] = json.loads(_schema_text())
    return schema


@dataclass(frozen=True)
class _Validators:
    """The plan schema without the rows of the long columns, and one validator per column for
    one of its rows."""

    shallow: Validator
    rows: Mapping[str, Validator]


@functools.cache
def _validators() -> _Validators:
    from jsonschema import Draft202012Validator

    schema = plan_schema()
    full = Draft202012Validator(schema)
    columns = schema["$defs"]["trajectory"]["properties"]
    rows = {c: full.evolve(schema=columns[c]["items"]) for c in _COLUMNS}
    shallow = copy.deepcopy(schema)
    for c in _COLUMNS:
        shallow["$defs"]["trajectory"]["properties"][c]["items"] = True
    return _Validators(Draft202012Validator(shallow), rows)


def validate_plan_json(data: Any) -> None:
    """Check parsed ``plan.json`` data: first against :func:`plan_schema`, then what the schema
    cannot express.

    Those checks are: ``t`` finite and non-decreasing (equal times are a pause), its last time
    at most :data:`MAX_PLAN_DURATION_S`; every column (``base``, ``held``, ``held_pose``,
    ``joints``) as long as ``t``, every row of ``joints`` as long as ``joint_names``; every
    number finite; every ``held`` id and every action's chair a key of ``initial_chairs``, no
    ``held_pose`` without a held chair; every action inside the trajectory
    (``start <= end < len(t)``) and starting no earlier than the one before it ends.

    Raises:
        PlanError: the first problem found, its ``key`` the path of the offending value
            (``trajectory.base[3]``, ``actions[2].chair``); the file is not named.
    """
    if not isinstance(data, dict):
        raise PlanError(f"a plan is a JSON object, not {_json_type(data)}")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION or type(version) is bool:
        got = "missing" if "schema_version" not in data else _short(version)
        raise PlanError(
            f"plan format {got}; this tamp-chairs reads format {SCHEMA_VERSION}",
            key="schema_version",
        )
    validators = _validators()
    _raise_first(validators.shallow.iter_errors(data), ())
    trajectory = data["trajectory"]
    for column in _COLUMNS:
        rows = trajectory.get(column)
        if rows is None or all(map(_ROW_OK[column], rows)):
            continue
        for i, row in enumerate(rows):
            if not _ROW_OK[column](row):
                _raise_first(validators.rows[column].iter_errors(row), ("trajectory", column, i))
    _check_trajectory(trajectory, data["initial_chairs"])
    _check_actions(data["actions"], len(trajectory["t"]), data["initial_chairs"])


def _check_trajectory(tr: dict[str, Any], chairs: dict[str, Any]) -> None:
    """The checks of :func:`validate_plan_json` on the trajectory and ``initial_chairs``."""
    n = len(tr["t"])
    for column in ("base", "held", "held_pose", "joints"):
        if column in tr and len(tr[column]) != n:
            raise PlanError(
                f"has {len(tr[column])} samples, trajectory.t has {n}", key=f"trajectory.{column}"
            )
    t = _floats(tr["t"], "trajectory.t")
    _require_finite(t, "trajectory.t")  # NaN compares false: before the order checks
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        k = int(back[0]) + 1
        raise PlanError(
            f"time {t[k]:g} s is before the previous sample's {t[k - 1]:g} s; times must not "
            "decrease",
            key=f"trajectory.t[{k}]",
        )
    if t[0] < 0:
        raise PlanError(f"time {t[0]:g} s is before 0", key="trajectory.t[0]")
    if t[-1] > MAX_PLAN_DURATION_S:
        raise PlanError(
            f"the plan lasts {t[-1]:g} s, longer than the limit of {MAX_PLAN_DURATION_S:g} s",
            key=f"trajectory.t[{n - 1}]",
        )
    _require_finite(_floats(tr["base"], "trajectory.base"), "trajectory.base")
    for i, (held, pose) in enumerate(zip(tr["held"], tr["held_pose"], strict=True)):
        if held is not None and held not in chairs:
            raise PlanError(_unknown_chair(held, chairs), key=f"trajectory.held[{i}]")
        if held is None and pose is not None:
            raise PlanError(
                f"a chair pose where no chair is held (trajectory.held[{i}] is null)",
                key=f"trajectory.held_pose[{i}]",
            )
    posed = [i for i, p in enumerate(tr["held_pose"]) if p is not None]
    poses = _floats([tr["held_pose"][i] for i in posed], "trajectory.held_pose")
    _require_finite(poses, "trajectory.held_pose", posed)
    if "joints" in tr:
        m = len(tr["joint_names"])
        lengths = np.fromiter(map(len, tr["joints"]), dtype=np.intp, count=n)
        ragged = np.flatnonzero(lengths != m)
        if ragged.size:
            k = int(ragged[0])
            raise PlanError(
                f"has {lengths[k]} joint values, joint_names has {m}", key=f"trajectory.joints[{k}]"
            )
        _require_finite(_floats(tr["joints"], "trajectory.joints"), "trajectory.joints")
    _require_finite(
        _floats(list(chairs.values()), "initial_chairs"), "initial_chairs", list(chairs)
    )


def _check_actions(actions: list[dict[str, Any]], n: int, chairs: dict[str, Any]) -> None:
    """The checks of :func:`validate_plan_json` on the actions, over a trajectory of ``n``
    samples."""
    previous_end = 0
    for k, a in enumerate(actions):
        if a["chair"] not in chairs:
            raise PlanError(_unknown_chair(a["chair"], chairs), key=f"actions[{k}].chair")
        start, end = a["start"], a["end"]
        if end < start:
            raise PlanError(f"sample {end} is before the start {start}", key=f"actions[{k}].end")
        if end >= n:
            raise PlanError(
                f"sample {end} is past the trajectory's last sample {n - 1}",
                key=f"actions[{k}].end",
            )
        if start < previous_end:
            raise PlanError(
                f"sample {start} is before the end {previous_end} of the action before it",
                key=f"actions[{k}].start",
            )
        previous_end = end


def _floats(values: Any, key: str) -> NDArray[np.float64]:
    """``values`` (numbers, or equal-length rows of numbers) as a float array."""
    try:
        return np.asarray(values, dtype=np.float64)
    except OverflowError:
        raise PlanError("holds a number too large for a float", key=key) from None


def _require_finite(
    values: NDArray[np.float64], key: str, rows: Sequence[int | str] | None = None
) -> None:
    """Raise on the first NaN or infinity in ``values``, named ``key[i][j]`` (``rows[i]``
    in place of ``i`` where given: the rows' indices or keys in the file)."""
    bad = np.argwhere(~np.isfinite(values))
    if not len(bad):
        return
    where, *within = (int(i) for i in bad[0])
    row = where if rows is None else rows[where]
    path = (
        key
        + (f"[{row}]" if isinstance(row, int) else f".{row}")
        + "".join(f"[{j}]" for j in within)
    )
    raise PlanError(f"{_short(float(values[tuple(bad[0])]))} is not a finite number", key=path)


def _unknown_chair(cid: Any, chairs: Iterable[str]) -> str:
    known = sorted(chairs)
    listed = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
    return f"unknown chair {cid!r}; the plan's chairs (initial_chairs): {listed or 'none'}"


# -- reading JSON and reporting schema errors ---------------------------------------------------
class _NotFinite(Exception):
    """A NaN, Infinity or overflowing number met by the JSON parser (``token``: its text)."""

    def __init__(self, token: str) -> None:
        super().__init__(token)
        self.token = token


def _reject_constant(token: str) -> float:
    raise _NotFinite(token)


def _finite_float(token: str) -> float:
    value = float(token)
    if value - value != 0.0:  # inf or nan
        raise _NotFinite(token)
    return value


def _parse_json(text: str, file: str) -> Any:
    """Parse ``text`` as strict JSON: no NaN or Infinity, no number beyond a float's range.

    Raises:
        PlanError: not valid JSON (the line is named where the parser knows it).
    """
    try:
        return json.loads(text, parse_constant=_reject_constant, parse_float=_finite_float)
    except _NotFinite as exc:
        what = "is too large" if exc.token[-1].isdigit() else "is not a JSON number"
        raise PlanError(
            f"not valid JSON: {exc.token} {what} (plan.json holds finite numbers only)",
            file=file,
            line=_line_of(text, exc.token),
        ) from None
    except json.JSONDecodeError as exc:
        raise PlanError(
            f"not valid JSON: {exc.msg} (column {exc.colno})", file=file, line=exc.lineno
        ) from None
    except ValueError as exc:  # an integer of thousands of digits
        raise PlanError(f"not valid JSON: {str(exc).split(':')[0]}", file=file) from None
    except RecursionError:
        raise PlanError("not valid JSON: arrays or objects nested too deeply", file=file) from None


def _line_of(text: str, token: str) -> int | None:
    """The line of the first ``token`` of ``text`` outside a JSON string."""
    pattern = re.compile(r'"(?:[^"\\]|\\.)*"|(?<![\w.+-])(' + re.escape(token) + r")(?![\w.])")
    for match in pattern.finditer(text):
        if match.group(1) is not None:
            return text.count("\n", 0, match.start(1)) + 1
    return None


def _raise_first(errors: Iterator[ValidationError], prefix: tuple[str | int, ...]) -> None:
    """Raise the first of the schema's ``errors`` (if any) as a :class:`PlanError`, its key the
    JSON path below ``prefix``."""
    from jsonschema.exceptions import best_match

    first = next(errors, None)
    if first is None:
        return
    error = best_match([first])  # into anyOf: the branch that matches the value's type
    raise PlanError(_schema_message(error), key=_key_path((*prefix, *error.absolute_path)))


def _key_path(parts: Iterable[str | int]) -> str | None:
    """``("trajectory", "base", 3)`` as ``trajectory.base[3]``."""
    out = ""
    for p in parts:
        out = f"{out}[{p}]" if isinstance(p, int) else (f"{out}.{p}" if out else str(p))
    return out or None


_ARTICLE = {
    "object": "an object",
    "array": "an array",
    "string": "a string",
    "number": "a number",
    "integer": "an integer",
    "boolean": "a boolean",
    "null": "null",
}


def _json_type(value: Any) -> str:
    """The JSON type of ``value`` with its article (``an array``)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    return "an object" if isinstance(value, dict) else f"a {type(value).__name__}"


def _short(value: Any) -> str:
    """``value`` as short JSON text (a long array or object by its type and size)."""
    if isinstance(value, list | dict) and len(value) > 6:
        return f"{_json_type(value)} of {len(value)} items"
    text = json.dumps(value, default=str)
    return text if len(text) <= 60 else text[:57] + "..."


def _schema_message(error: ValidationError) -> str:
    """A short message for one schema error: what was expected and what is there."""
    keyword = str(error.validator)
    expected: Any = error.validator_value
    value: Any = error.instance
    schema: Any = error.schema
    if keyword == "type":
        kinds = [expected] if isinstance(expected, str) else list(expected)
        return f"expected {' or '.join(_ARTICLE[k] for k in kinds)}, got {_json_type(value)}"
    if keyword == "required":
        missing = [k for k in expected if k not in value]
        return f"missing key {missing[0]!r}"
    if keyword == "additionalProperties":
        known = list(schema.get("properties", {}))
        extra = [k for k in value if k not in known]
        return f"unknown key {extra[0]!r}; known: {', '.join(known)}"
    if keyword == "dependentRequired":
        for key, needs in expected.items():
            for need in needs:
                if key in value and need not in value:
                    return f"{key!r} needs {need!r} beside it"
    if keyword in ("const", "enum"):
        allowed = [expected] if keyword == "const" else expected
        return f"{_short(value)} is not one of {', '.join(json.dumps(a) for a in allowed)}"
    if keyword in ("minItems", "maxItems", "maxProperties"):
        bound = "at least" if keyword == "minItems" else "at most"
        return f"has {len(value)} item{'' if len(value) == 1 else 's'}, expected {bound} {expected}"
    if keyword in ("minimum", "maximum"):
        bound = "below the minimum" if keyword == "minimum" else "above the maximum"
        return f"{_short(value)} is {bound} {expected}"
    if keyword == "minLength":
        return f"an empty {'key' if 'propertyNames' in error.schema_path else 'string'}"
    if keyword == "uniqueItems":
        seen: set[str] = set()
        for text in map(json.dumps, value):
            if text in seen:
                return f"{text} appears twice"
            seen.add(text)
    message = str(error.message)
    return message if len(message) <= 100 else message[:97] + "..."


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
