"""The plan.json format: the published schema, a real plan's round trip, and hostile plans that
`verify` and `view` refuse with one line and exit 2 before any physics or server starts."""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from jsonschema import Draft202012Validator
from jsonschema.exceptions import best_match

from tamp_chairs.cli import main
from tamp_chairs.errors import PlanError
from tamp_chairs.plan import (
    ACTION_TYPES,
    MAX_PLAN_DURATION_S,
    MAX_PLAN_SAMPLES,
    SCHEMA_VERSION,
    Plan,
    plan_schema,
    validate_plan_json,
)
from tamp_chairs.posture import GraspMode

Data = dict[str, Any]
Mutation = Callable[[Data], Data | bytes]
Expected = str | Callable[[Data], str] | None


@pytest.fixture
def good(tiny_plan: Path) -> Data:
    """A fresh copy of the tiny_plan plan's JSON data, to mutate."""
    data: Data = json.loads(tiny_plan.read_text())
    assert data["actions"] and "joints" in data["trajectory"]
    assert any(h is not None for h in data["trajectory"]["held"])
    return data


def _full_schema_error(data: Any) -> tuple[str | int, ...] | None:
    """The path of jsonschema's best error over the whole published schema (no fast path)."""
    error = best_match(Draft202012Validator(plan_schema()).iter_errors(data))
    return None if error is None else tuple(error.absolute_path)


def _key(parts: tuple[str | int, ...]) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in parts).lstrip(".")


# -- the schema and a real plan -----------------------------------------------------------------
def test_the_schema_is_a_valid_draft_2020_12_schema() -> None:
    schema = plan_schema()
    Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["$id"] and schema["title"] and schema["description"]
    assert schema["properties"]["schema_version"]["const"] == SCHEMA_VERSION
    action = schema["$defs"]["action"]["properties"]
    assert tuple(action["type"]["enum"]) == ACTION_TYPES
    assert set(action["mode"]["enum"]) == {m.value for m in GraspMode} | {None}
    t = schema["$defs"]["trajectory"]["properties"]["t"]
    assert t["maxItems"] == MAX_PLAN_SAMPLES and t["items"]["maximum"] == MAX_PLAN_DURATION_S


def test_a_saved_plan_validates_and_round_trips(tiny_plan: Path, good: Data) -> None:
    assert _full_schema_error(good) is None
    validate_plan_json(good)
    plan = Plan.load(tiny_plan)
    assert plan.to_json() == good
    assert Plan.from_json(plan.to_json()).to_json() == good


def test_equal_times_are_a_pause(good: Data) -> None:
    t = good["trajectory"]["t"]
    t[3] = t[2]  # what wait(0.0) writes
    validate_plan_json(good)


def test_a_plan_of_too_many_samples_is_refused_before_its_rows_are_read(good: Data) -> None:
    good["trajectory"]["t"] = [0.0] * (MAX_PLAN_SAMPLES + 1)
    with pytest.raises(PlanError) as info:
        validate_plan_json(good)
    assert info.value.key == "trajectory.t"


def test_an_error_without_a_file_names_the_key(good: Data) -> None:
    good["trajectory"]["base"][3] = [1.0, 2.0]
    with pytest.raises(PlanError) as info:
        Plan.from_json(good)
    assert (info.value.file, info.value.key) == (None, "trajectory.base[3]")


@pytest.mark.parametrize(
    ("path", "key"),
    [
        (("trajectory", "t", 4), "trajectory.t[4]"),
        (("trajectory", "base", 4, 2), "trajectory.base[4][2]"),
        (("trajectory", "joints", 4, 7), "trajectory.joints[4][7]"),
        (("initial_chairs", "c0", 1), "initial_chairs.c0[1]"),
    ],
)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_numbers_from_code_must_be_finite(
    good: Data, path: tuple[str | int, ...], key: str, value: float
) -> None:
    """JSON text cannot hold them (the parser refuses them); data built in code can."""
    with pytest.raises(PlanError) as info:
        Plan.from_json(_set(path, value)(good))
    assert info.value.key == key


def test_a_held_pose_that_is_not_finite_is_named_by_its_sample(good: Data) -> None:
    k = _first_held(good)
    good["trajectory"]["held_pose"][k + 1][0] = math.nan
    with pytest.raises(PlanError) as info:
        validate_plan_json(good)
    assert info.value.key == f"trajectory.held_pose[{k + 1}][0]"


@pytest.mark.parametrize("seed", range(4))
def test_row_checks_agree_with_the_schema(good: Data, seed: int) -> None:
    """The quick row checks of the long columns report what jsonschema over the whole
    published schema reports, at the same path."""
    rng = np.random.default_rng(seed)
    tr = good["trajectory"]
    n = 40  # jsonschema over the whole plan takes a while: corrupt its first samples only
    for column in ("t", "base", "held", "held_pose", "joints"):
        del tr[column][n:]
    bad_values: list[Any] = ["1.0", True, None, [], {}, [1.0, 2.0], [1.0, 2.0, 3.0, 4.0]]
    checked = 0
    for _ in range(16):
        data = copy.deepcopy(good)
        column = str(rng.choice(["t", "base", "held", "held_pose", "joints"]))
        row = int(rng.integers(n))
        value = bad_values[int(rng.integers(len(bad_values)))]
        if column in ("base", "joints") and isinstance(value, list) and value:
            value = [*data["trajectory"][column][row][:-1], "x"]  # a string inside the row
        if column == "held" and value is None:
            value = 7
        data["trajectory"][column][row] = value
        expected = _full_schema_error(data)
        if expected is None:  # a row the schema accepts (a null pose, empty joints)
            continue
        with pytest.raises(PlanError) as info:
            validate_plan_json(data)
        assert info.value.key == _key(expected), (column, row, value)
        checked += 1
    assert checked >= 8


# -- hostile plans ------------------------------------------------------------------------------
def _set(path: tuple[str | int, ...], value: Any) -> Callable[[Data], Data]:
    def mutate(data: Data) -> Data:
        node: Any = data
        for p in path[:-1]:
            node = node[p]
        node[path[-1]] = value
        return data

    return mutate


def _first_held(data: Data) -> int:
    return next(i for i, h in enumerate(data["trajectory"]["held"]) if h is not None)


def _ragged(data: Data) -> Data:
    data["trajectory"]["joints"][5].pop()
    return data


def _unknown_held(data: Data) -> Data:
    data["trajectory"]["held"][_first_held(data)] = "zz"
    return data


def _end_past(data: Data) -> Data:
    data["actions"][-1]["end"] = len(data["trajectory"]["t"])
    return data


def _reversed(data: Data) -> Data:
    data["trajectory"]["t"].reverse()
    return data


def _last_time(value: float) -> Callable[[Data], Data]:
    def mutate(data: Data) -> Data:
        data["trajectory"]["t"][-1] = value
        return data

    return mutate


def _drop_held_sample(data: Data) -> Data:
    data["trajectory"]["held"].pop()
    return data


def _overlapping(data: Data) -> Data:
    data["actions"][2]["start"] = data["actions"][1]["start"]
    return data


def _missing_trajectory(data: Data) -> Data:
    del data["trajectory"]
    return data


def _pose_without_chair(data: Data) -> Data:
    tr = data["trajectory"]
    k = _first_held(data)
    tr["held"][k] = None
    return data


def _chair_not_in_domain(data: Data) -> Data:
    """A consistent plan, but for chair ``zz``, which the room does not have."""
    data["initial_chairs"] = {"zz": data["initial_chairs"]["c0"]}
    for a in data["actions"]:
        a["chair"] = "zz"
    data["trajectory"]["held"] = [None if h is None else "zz" for h in data["trajectory"]["held"]]
    return data


def _text(edit: Callable[[str], str]) -> Callable[[Data], bytes]:
    def mutate(data: Data) -> bytes:
        return edit(json.dumps(data, indent=1)).encode()

    return mutate


_T0 = '"t": [\n   0.0'
#: case: (how to spoil the good plan, the key the error names: None where there is none)
HOSTILE: dict[str, tuple[Mutation, Expected]] = {
    "non-UTF-8 bytes": (lambda d: json.dumps(d).encode().replace(b'"tiny"', b'"t\xe9"'), None),
    "malformed JSON": (_text(lambda s: s[: len(s) // 2]), None),
    "top level a list": (lambda d: b"[]", None),
    "NaN time": (_text(lambda s: s.replace(_T0, '"t": [\n   NaN', 1)), None),
    "Infinity time": (_text(lambda s: s.replace(_T0, '"t": [\n   Infinity', 1)), None),
    "overflowing number": (_text(lambda s: s.replace(_T0, '"t": [\n   1e400', 1)), None),
    "an integer of 5000 digits": (
        _text(lambda s: s.replace('"seed": 0', '"seed": ' + "9" * 5000)),
        None,
    ),
    "nested too deeply": (lambda d: b"[" * 100_000 + b"]" * 100_000, None),
    "wrong schema_version": (_set(("schema_version",), 2), "schema_version"),
    "no trajectory": (_missing_trajectory, None),
    "unknown top-level key": (_set(("extra",), 1), None),
    "short base array": (_set(("trajectory", "base", 3), [1.0, 2.0]), "trajectory.base[3]"),
    "string in a base pose": (_set(("trajectory", "base", 3, 1), "y"), "trajectory.base[3][1]"),
    "ragged joint rows": (_ragged, "trajectory.joints[5]"),
    "a column shorter than t": (_drop_held_sample, "trajectory.held"),
    "unknown chair in an action": (_set(("actions", 1, "chair"), "zz"), "actions[1].chair"),
    "unknown held chair": (_unknown_held, lambda d: f"trajectory.held[{_first_held(d)}]"),
    "a pose where no chair is held": (
        _pose_without_chair,
        lambda d: f"trajectory.held_pose[{_first_held(d)}]",
    ),
    "unknown action type": (_set(("actions", 0, "type"), "teleport"), "actions[0].type"),
    "unknown grasp mode": (_set(("actions", 0, "mode"), "feet"), "actions[0].mode"),
    "end past the trajectory": (_end_past, lambda d: f"actions[{len(d['actions']) - 1}].end"),
    "end before start": (_set(("actions", 1, "end"), 0), "actions[1].end"),
    "overlapping actions": (_overlapping, "actions[2].start"),
    "negative seed": (_set(("seed",), -1), "seed"),
    "reversed times": (_reversed, "trajectory.t[1]"),
    "last time 1e7 s": (
        _last_time(1e7),
        lambda d: f"trajectory.t[{len(d['trajectory']['t']) - 1}]",
    ),
    "infinite chair pose": (_set(("initial_chairs", "c0", 1), math.inf), None),
    "a chair the domain does not have": (_chair_not_in_domain, "initial_chairs.zz"),
}


def _write(tmp_path: Path, good: Data, case: str) -> tuple[Path, str | None]:
    mutate, key = HOSTILE[case]
    expected = key(good) if callable(key) else key
    out = mutate(copy.deepcopy(good))
    path = tmp_path / "bad plan.json"
    path.write_bytes(out if isinstance(out, bytes) else json.dumps(out).encode())
    return path, expected


@pytest.mark.parametrize("case", list(HOSTILE))
def test_a_hostile_plan_is_a_plan_error_naming_file_and_key(
    tmp_path: Path, good: Data, case: str
) -> None:
    from tamp_chairs.verify import verify_file

    path, key = _write(tmp_path, good, case)
    with pytest.raises(PlanError) as info:
        if case == "a chair the domain does not have":
            verify_file(path)  # a valid plan, but not for this room
        else:
            Plan.load(path)
    assert info.value.file == str(path)
    if key is not None:
        assert info.value.key == key
    if case in ("malformed JSON", "NaN time", "Infinity time", "overflowing number"):
        assert info.value.line is not None and info.value.line > 1


@pytest.mark.parametrize("command", ["verify", "view"])
@pytest.mark.parametrize("case", list(HOSTILE))
def test_verify_and_view_refuse_a_hostile_plan(
    tmp_path: Path,
    good: Data,
    case: str,
    command: str,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Exit 2, one line on stderr naming the file, no traceback, no physics, no server."""
    import tamp_chairs.verify
    import tamp_chairs.viz.meshcat

    def started(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError(f"{command} started work on a bad plan")

    monkeypatch.setattr(tamp_chairs.verify, "verify_plan", started)
    monkeypatch.setattr(tamp_chairs.viz.meshcat, "view", started)
    path, _ = _write(tmp_path, good, case)
    argv = [command, str(path)] + (["--duration", "0.1"] if command == "view" else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1
    assert err.startswith(f"tamp-chairs: error: {path}")
