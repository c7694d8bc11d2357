"""Fuzzing the input boundary with hypothesis: domain files, solve configs and plan.json.

Each generated input is a mutation of a valid one (a value replaced by anything YAML or JSON
can hold, a key dropped or added, the text cut or spliced).  Whatever it is, the CLI must end in
exit 0, 1 or 2, print no traceback, and finish within a time bound.  The seed is fixed
(``derandomize``) and the number of examples bounded, so CI runs the same inputs every time.
"""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tamp_chairs.cli import main
from tamp_chairs.motion import MotionOptions

from .conftest import TINY, arranged_tiny


def fuzz(max_examples: int) -> settings:
    """The settings of every fuzz test: fixed seed, bounded examples, no deadline per example."""
    return settings(
        max_examples=max_examples,
        derandomize=True,
        deadline=None,
        database=None,
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.data_too_large,
            HealthCheck.function_scoped_fixture,
        ],
    )


# anything a YAML or JSON value can be, with the awkward corners weighted in
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from([0, -1, 1, 10**6, 2**63, -(2**63)]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e-300, 1e300, -0.0, 0.05, 2.5]),
    st.text(max_size=12),
    st.sampled_from(["auto", "front", "back", "school", "u_shape", "two_arm", "", "../x"]),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=8,
)


def _paths(data: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path of a nested mapping/list document."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, (*prefix, i))
    return out


@st.composite
def mutated(draw: st.DrawFn, base: Any) -> Any:
    """``base`` with one to three mutations: a value replaced, a key dropped or added."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        path = draw(st.sampled_from(paths))
        action = draw(st.sampled_from(["replace", "replace", "drop", "add"]))
        if not path:
            if action == "replace":
                doc = draw(VALUES)
            continue
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        if action == "replace":
            parent[path[-1]] = draw(VALUES)
        elif action == "drop":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(VALUES)
        else:
            parent.append(draw(VALUES))
    return doc


@st.composite
def spliced_text(draw: st.DrawFn, text: str) -> str:
    """``text`` cut, or with random characters put in at a random place."""
    i = draw(st.integers(0, len(text)))
    j = draw(st.integers(i, len(text)))
    return text[:i] + draw(st.text(max_size=20)) + text[j:]


def _check(argv: list[str], capsys: pytest.CaptureFixture[str], bound_s: float) -> int:
    t0 = time.perf_counter()
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse
        rc = int(exc.code or 0)
    err = capsys.readouterr().err
    assert rc in (0, 1, 2), (rc, err)
    assert "Traceback" not in err and "internal error" not in err, err
    assert time.perf_counter() - t0 < bound_s, argv
    return rc


def _dump_yaml(doc: Any) -> str:
    try:
        return yaml.safe_dump(doc, allow_unicode=True)
    except yaml.YAMLError:  # e.g. a float NaN key
        return json.dumps(doc, default=str)


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def arranged(work: Path) -> Path:
    """The tiny room with its chair in its slot: a valid solve is immediate."""
    return arranged_tiny(work)


DOMAIN = yaml.safe_load(TINY) | {
    "seed": 3,
    "furniture": {"chair": {"width": 0.5}, "table": {"width": 1.2}, "slot_insertion": 0.25},
    "layout": {
        "type": "school",
        "origin": [3.0, 2.5],
        "rows": 1,
        "columns": 2,
        "aisle": 0.9,
        "row_spacing": 2.6,
    },
}


@fuzz(60)
@given(doc=mutated(DOMAIN))
def test_fuzzed_domain_files(doc: Any, work: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = work / "domain.yaml"
    path.write_text(_dump_yaml(doc))
    _check(["validate", str(path)], capsys, bound_s=10.0)


@fuzz(40)
@given(text=spliced_text(TINY))
def test_spliced_domain_text(text: str, work: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = work / "spliced.yaml"
    path.write_text(text)
    _check(["validate", str(path)], capsys, bound_s=10.0)


SOLVE_CONFIG = {
    "planner": "hybrid",
    "planner_options": {"similarity": {"similarity_threshold": 0.9}, "ompl": {"time_s": 1.0}},
    "scorer": "paper",
    "sequencer": "graph",
    "sequencer_options": {"max_passes": 2},
    "wholebody": "casadi_qp",
    "wholebody_options": {"max_iterations": 100},
    "motion": {f: getattr(MotionOptions(), f) for f in ("resolution", "arm_push", "chair_margin")}
    | {"arranged_tolerance": [0.05, 0.087]},
    "time_limit_s": 5.0,
}


@fuzz(30)
@given(doc=mutated(SOLVE_CONFIG))
def test_fuzzed_solve_configs(
    doc: Any, work: Path, arranged: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = work / "config.yaml"
    cfg.write_text(_dump_yaml(doc))
    argv = ["solve", str(arranged), "--config", str(cfg), "--no-verify", "--no-html"]
    _check([*argv, "--out", str(work / "solve-out"), "--force"], capsys, bound_s=30.0)


@pytest.fixture(scope="module")
def plan_doc(work: Path) -> dict[str, Any]:
    """A real plan of the tiny room (one chair, every action type of a two-arm stow)."""
    domain = work / "tiny.yaml"
    domain.write_text(TINY)
    out = work / "plan-out"
    assert main(["solve", str(domain), "--no-verify", "--no-html", "--out", str(out)]) == 0
    doc: dict[str, Any] = json.loads((out / "plan.json").read_text())
    # keep the document small: mutations of long arrays are cheap to check
    return doc


@fuzz(40)
@given(data=st.data())
def test_fuzzed_plans(
    data: st.DataObject, plan_doc: dict[str, Any], work: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = data.draw(mutated(plan_doc))
    path = work / "plan.json"
    path.write_text(json.dumps(doc, allow_nan=True))
    _check(["verify", str(path)], capsys, bound_s=60.0)
