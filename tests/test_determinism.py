"""Same seed, same plan: the planners' limits are counted in iterations, not seconds, so a plan
does not depend on the machine's load; each OMPL call's samples do not depend on how many
numbers earlier calls drew.  OMPL seeds its RNG once per process, so every check that compares
runs runs them in fresh processes."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.planning import Budget, MotionProblem, OmplOptions, OmplPlanner, Status

from .conftest import DOMAINS, ROOT, walled_world

ROBOT = Body.box("robot", 0.7, 0.45, 1.3)

PENNED_GOAL = Pose2(6.5, 4.5, 0.0)
OPEN_GOAL = Pose2(4.5, 1.5, 1.0)


def room() -> World:
    """An 8.5 x 6 m room: from (1.5, 1.5), ``OPEN_GOAL`` lies behind a wall and
    ``PENNED_GOAL`` is walled in (no path)."""
    return walled_world((8.5, 6), {"mid": (0.1, 4.5, 3.5, 2.25)}, pen=(5.2, 3.5, 7.8, 5.5))


def _problem(goal: Pose2) -> MotionProblem:
    return MotionProblem(room(), ROBOT, Pose2(1.5, 1.5, 0.0), goal)


#: Plans the walled-in goal with ``argv[1]`` iterations (no path: it draws that many samples),
#: then the open goal, and prints the second path.
SECOND_CALL = """\
import sys
from tamp_chairs.planning import Budget, OmplOptions, OmplPlanner
from tests.test_determinism import OPEN_GOAL, PENNED_GOAL, _problem
n = int(sys.argv[1])
a = OmplPlanner(OmplOptions(max_iterations=n)).solve(_problem(PENNED_GOAL), Budget())
b = OmplPlanner(OmplOptions()).solve(_problem(OPEN_GOAL), Budget())
assert a.status.value == "timeout" and a.stats.iterations == n, a
assert b, b
print(repr([p.as_list() for p in b.path]))
"""


def test_an_ompl_call_that_finds_no_path_ends_by_its_iteration_cap() -> None:
    res = OmplPlanner(OmplOptions(max_iterations=200)).solve(_problem(PENNED_GOAL), Budget())
    assert res.status is Status.TIMEOUT
    assert res.stats.iterations == 200 and res.stats.extra["ended_by"] == "iterations"
    assert "200 iterations" in res.message


def test_an_ompl_call_stopped_by_its_time_cap_says_so(caplog: pytest.LogCaptureFixture) -> None:
    options = OmplOptions(max_iterations=10**9, time_s=0.2)
    with caplog.at_level(logging.WARNING, logger="tamp_chairs.planning.ompl_planner"):
        res = OmplPlanner(options).solve(_problem(PENNED_GOAL), Budget())
    assert res.status is Status.TIMEOUT and res.stats.extra["ended_by"] == "time"
    assert any("cap in seconds" in r.getMessage() for r in caplog.records)


def test_an_ompl_path_ends_by_the_planner_not_a_limit() -> None:
    res = OmplPlanner(OmplOptions()).solve(_problem(OPEN_GOAL), Budget())
    assert res and res.stats.extra["ended_by"] == "planner"
    assert 0 < res.stats.iterations < OmplOptions().max_iterations


def test_an_ompl_call_does_not_depend_on_how_much_an_earlier_one_drew() -> None:
    """Each call's sampler has its own generator, seeded from OMPL's sequence when it is made:
    a walled-in goal planned with 50 or 600 iterations first leaves the next path the same."""
    paths = {
        n: subprocess.run(
            [sys.executable, "-c", SECOND_CALL, str(n)],
            check=True,
            capture_output=True,
            text=True,
            cwd=ROOT,
            timeout=60,
        ).stdout
        for n in (50, 600)
    }
    assert paths[50] and paths[50] == paths[600]


#: face_to_face seed 3 (about 7 s of planning on an idle machine) with the hybrid planner (the
#: one that calls OMPL most) and OMPL's cap at 420 iterations: when this was written its third
#: OMPL call found a path after 411 iterations, about 1 s; a limit of 1.2 s instead gave another
#: plan on the loaded machine.
CONFIG = "planner: hybrid\nplanner_options:\n  ompl: {max_iterations: 420}\n"


def _solve(out: Path, config: Path, hash_seed: str) -> subprocess.Popen[str]:
    domain = str(DOMAINS / "face_to_face.yaml")
    cmd = ["solve", domain, "--seed", "3", "--config", str(config), "--out", str(out)]
    return subprocess.Popen(
        [sys.executable, "-m", "tamp_chairs.cli", *cmd, "--no-verify", "--no-html"],
        cwd=ROOT,
        env={**os.environ, "PYTHONHASHSEED": hash_seed},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _finish(proc: subprocess.Popen[str]) -> str:
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 0, err
    assert "cap in seconds" not in err, f"a safety cap was reached: {err}"
    return err


@pytest.mark.slow
def test_the_same_solve_gives_the_same_plan_on_an_idle_and_a_loaded_machine(
    tmp_path: Path,
) -> None:
    """One solve alone, then two of the same at once beside a CPU-burning process (each gets
    about a third of the two cores it had), each in a fresh process with its own hash seed:
    the three plan.json files are byte for byte the same."""
    config = tmp_path / "solve.yaml"
    config.write_text(CONFIG)
    outs = [tmp_path / f"run{k}" for k in range(3)]
    _finish(_solve(outs[0], config, "1"))
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        loaded = [_solve(outs[k], config, str(k + 1)) for k in (1, 2)]
        for proc in loaded:
            _finish(proc)
    finally:
        burner.kill()
        burner.wait()
    plans = [(out / "plan.json").read_bytes() for out in outs]
    assert plans[0] == plans[1] == plans[2]
    report = json.loads((outs[0] / "report.json").read_text())
    assert report["chairs_arranged"] == report["chairs_total"]
    assert sum(c["fallbacks"] for c in report["chairs"]) > 0  # OMPL was used
