"""The published format of ``plan.json``: its JSON Schema and the checks a schema cannot make.

The schema (draft 2020-12) is ``tamp_chairs/schemas/plan.schema.json`` (:func:`plan_schema`);
:func:`validate_plan_json` checks parsed data against it (long trajectory columns first by a
quick type-and-length test, a failing row then through ``jsonschema`` for the exact error), then
makes the checks a schema cannot express: columns as long as ``t``, times finite and
non-decreasing, actions in order inside the trajectory, chairs known.  :func:`parse_plan_json`
parses the text and refuses ``NaN``, ``Infinity`` and numbers too large for a float, with the
line.
"""

from __future__ import annotations

import copy
import functools
import json
import re
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.errors import PlanError

if TYPE_CHECKING:
    from jsonschema.exceptions import ValidationError
    from jsonschema.protocols import Validator

__all__ = [
    "ACTION_TYPES",
    "MAX_PLAN_DURATION_S",
    "MAX_PLAN_SAMPLES",
    "SCHEMA_VERSION",
    "parse_plan_json",
    "plan_schema",
    "validate_plan_json",
]

SCHEMA_VERSION = 1
ACTION_TYPES = (
    "approach",
    "grasp",
    "transport",
    "regrasp",
    "rotate",
    "stow",
    "release",
    "pull",
    "side_push",
    "park",
)
#: Longest plan accepted [s] (the last time of its trajectory); the 8-chair school room's plan
#: lasts about 500 s.  Longer ones would keep ``verify`` and ``view`` busy without end.
MAX_PLAN_DURATION_S = 1e5
#: Most trajectory samples accepted in a plan (the school room's plan has about 3000).
MAX_PLAN_SAMPLES = 1_000_000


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


def parse_plan_json(text: str, file: str) -> Any:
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
