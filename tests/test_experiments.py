"""Experiments: config reading, trial records, executors (local pool and Ray), resume, summary."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import random
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tamp_chairs.domain import load_domain
from tamp_chairs.errors import ConfigError
from tamp_chairs.experiments import (
    ExperimentConfig,
    LayoutSpec,
    PlannerSpec,
    generated_room,
    load_experiment,
    read_results,
    run_experiment,
    run_trial,
    summarise,
    wilson_interval,
)
from tamp_chairs.experiments.summary import markdown_table, percentile
from tamp_chairs.experiments.trial import _TrialTimeout, _watchdog, metrics

from .conftest import ROOT, TINY

HAS_RAY = importlib.util.find_spec("ray") is not None


def _grid_yaml(tmp_path: Path, extra_planner: str = "") -> Path:
    (tmp_path / "tiny.yaml").write_text(TINY)
    cfg = tmp_path / "grid.yaml"
    cfg.write_text(
        f"""\
name: tiny-grid
seeds: [0, 1]
time_limit_s: 60
layouts:
  - tiny.yaml
planners:
  - name: sim
    planner: similarity
    planner_options: {{similarity_threshold: 0.95}}
{extra_planner}"""
    )
    return cfg


# -- statistics ------------------------------------------------------------------------------


def test_wilson_known_values() -> None:
    # reference values (Wilson 1927; e.g. statsmodels proportion_confint(method="wilson"))
    for (k, n), (lo, hi) in {
        (5, 10): (0.236593, 0.763407),
        (8, 10): (0.490162, 0.943317),
        (0, 10): (0.0, 0.277533),
        (10, 10): (0.722467, 1.0),
        (1, 20): (0.008881, 0.236130),
    }.items():
        got = wilson_interval(k, n)
        assert got == pytest.approx((lo, hi), abs=1e-5), (k, n)


def test_wilson_laws_over_random_counts() -> None:
    rng = random.Random(7)
    for _ in range(300):
        n = rng.randint(1, 200)
        k = rng.randint(0, n)
        lo, hi = wilson_interval(k, n)
        assert 0.0 <= lo <= k / n <= hi <= 1.0
        # symmetry: failures mirror successes
        lo2, hi2 = wilson_interval(n - k, n)
        assert lo2 == pytest.approx(1 - hi, abs=1e-12) and hi2 == pytest.approx(1 - lo, abs=1e-12)
        # more trials at the same rate give a narrower interval
        lo4, hi4 = wilson_interval(4 * k, 4 * n)
        assert hi4 - lo4 < hi - lo + 1e-12
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_percentile_matches_numpy() -> None:
    rng = np.random.default_rng(3)
    for size in (1, 2, 5, 17):
        xs = list(rng.uniform(0, 10, size))
        for q in (0, 50, 90, 100):
            assert percentile(xs, q) == pytest.approx(float(np.percentile(xs, q)))
    assert math.isnan(percentile([], 50))


# -- configs ---------------------------------------------------------------------------------


def test_load_experiment_grid_and_sweep(tmp_path: Path) -> None:
    cfg = _grid_yaml(
        tmp_path,
        """\
  - name: hyb
    planner: hybrid
    sweep: {planner_options.similarity.similarity_threshold: [0.85, 0.95]}
""",
    )
    exp = load_experiment(cfg)
    assert [p.name for p in exp.planners] == ["sim", "hyb-0.85", "hyb-0.95"]
    assert [p.threshold() for p in exp.planners] == [0.95, 0.85, 0.95]
    trials = exp.trials()
    assert len(trials) == 1 * 3 * 2
    assert len({t.trial_id for t in trials}) == len(trials)
    assert [t.trial_id for t in load_experiment(cfg).trials()] == [t.trial_id for t in trials]
    assert exp.layouts[0].path == str((tmp_path / "tiny.yaml").resolve())


def test_experiment_config_errors_name_file_key_line(tmp_path: Path) -> None:
    cfg = _grid_yaml(tmp_path, "    bogus: 1\n")
    with pytest.raises(ConfigError, match=r"grid\.yaml:10: planners\[0\]\.bogus: unknown key"):
        load_experiment(cfg)
    cfg = _grid_yaml(tmp_path)
    cfg.write_text(cfg.read_text().replace("similarity_threshold", "similarity_thresh"))
    with pytest.raises(ConfigError, match=r"similarity_thresh: unknown option"):
        load_experiment(cfg)
    cfg = _grid_yaml(tmp_path)
    cfg.write_text(cfg.read_text().replace("tiny.yaml", "missing.yaml"))
    with pytest.raises(ConfigError, match="cannot read domain file"):
        load_experiment(cfg)


def test_shipped_configs_load() -> None:
    sizes = {"smoke": 8, "paper": 3 * 20 * 4, "heldout": 3 * 20, "routing": 3 * 20 * 2}
    for name, n in sizes.items():
        assert len(load_experiment(ROOT / "configs/experiments" / f"{name}.yaml").trials()) == n
    scaling = load_experiment(ROOT / "configs/experiments/scaling.yaml")
    assert {lay.chairs for lay in scaling.layouts} >= {4, 48}


@pytest.mark.parametrize("chairs", [1, 4, 13, 48])
def test_generated_rooms_load(tmp_path: Path, chairs: int) -> None:
    for kind in ("school", "face_to_face"):
        p = tmp_path / f"{kind}.yaml"
        p.write_text(generated_room(kind, chairs))
        dom = load_domain(p, seed=1)
        assert len(dom.chairs) == chairs
        assert sum(len(t.slots) for t in dom.tables) >= chairs


# -- trials ----------------------------------------------------------------------------------


def test_run_trial_never_raises() -> None:
    rec = run_trial({"trial_id": "x", "time_limit_s": 5, "seed": 0, "domain_path": "/nope.yaml"})
    assert rec["status"] == "error" and rec["error_type"] == "DomainError"
    assert "file not found" in rec["error"]
    rec = run_trial({})
    assert rec["status"] == "error" and rec["traceback"]


def test_watchdog_interrupts_python_code() -> None:
    t0 = time.perf_counter()
    with pytest.raises(_TrialTimeout), _watchdog(0.2):
        time.sleep(5)
    assert time.perf_counter() - t0 < 2


# -- executors -------------------------------------------------------------------------------


def _check_outputs(out: Path, n: int) -> list[dict[str, Any]]:
    records = read_results(out / "results.jsonl")
    assert len(records) == n
    for name in ("summary.md", "summary.csv", "success.png"):
        assert (out / name).is_file(), name
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert {"layout", "planner", "success_rate", "ci_low", "ci_high"} <= set(rows[0])
    return records


def test_local_grid_with_failing_trials_and_resume(tmp_path: Path) -> None:
    """A raising trial (missing domain file) and an unknown planner are recorded with their
    errors; the others finish; a second run with resume re-runs nothing."""
    (tmp_path / "tiny.yaml").write_text(TINY)
    text = TINY
    good = LayoutSpec("tiny", str(tmp_path / "tiny.yaml"), text)
    gone = LayoutSpec("gone", str(tmp_path / "gone.yaml"))
    exp = ExperimentConfig(
        name="t",
        layouts=(good, gone),
        seeds=(0, 1),
        planners=(
            PlannerSpec("sim", {"planner": "similarity"}),
            PlannerSpec("nope", {"planner": "no_such_planner"}),
        ),
        time_limit_s=60,
    )
    out = tmp_path / "out"
    res = run_experiment(exp, out, workers=2, progress=False)
    assert res.ran == 8
    records = _check_outputs(out, 8)
    by = {(r["layout"], r["planner_name"], r["seed"]): r for r in records}
    for seed in (0, 1):
        ok = by[("tiny", "sim", seed)]
        assert ok["status"] == "ok" and ok["success"] is True, ok.get("error")
        assert ok["chairs_total"] == 1 and ok["planning_time_s"] > 0
        assert ok["git"]["commit"] and ok["backends"]["numpy"] and ok["machine"]["cpu_count"]
        assert ok["solve_config"]["planner"] == "similarity"
        assert by[("gone", "sim", seed)]["error_type"] == "DomainError"
        assert by[("tiny", "nope", seed)]["error_type"] == "PluginNotFound"
    md = (out / "summary.md").read_text()
    assert "| tiny | sim | 2/2 = 100%" in md and "no_such_planner" in md
    # resume: nothing runs again, the file is untouched
    before = (out / "results.jsonl").read_bytes()
    res2 = run_experiment(exp, out, workers=2, resume=True, progress=False)
    assert (res2.ran, res2.skipped) == (0, 8)
    assert (out / "results.jsonl").read_bytes() == before
    with pytest.raises(ConfigError, match="resume"):
        run_experiment(exp, out, workers=2, progress=False)


def test_resume_after_a_killed_run_runs_only_the_rest(tmp_path: Path) -> None:
    cfg = load_experiment(_grid_yaml(tmp_path))
    out = tmp_path / "out"
    out.mkdir()
    first = run_trial(cfg.trials()[0].as_dict())
    # a killed run: one full record and a torn line
    (out / "results.jsonl").write_text(json.dumps(first) + "\n" + '{"trial_id": "tor')
    res = run_experiment(cfg, out, workers=1, resume=True, progress=False)
    assert (res.ran, res.skipped) == (1, 1)
    assert len(read_results(out / "results.jsonl")) == 2
    assert [r["seed"] for r in res.records] == [0, 1]


def test_summary_only_rewrites_the_summary_and_runs_nothing(tmp_path: Path) -> None:
    from tamp_chairs.cli import main

    cfg = load_experiment(_grid_yaml(tmp_path))
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.jsonl").write_text(json.dumps(run_trial(cfg.trials()[0].as_dict())) + "\n")
    argv = ["experiment", str(tmp_path / "grid.yaml"), "--out", str(out), "--summary-only"]
    assert main(argv) == 0
    assert len(read_results(out / "results.jsonl")) == 1  # no trial was run
    assert "| tiny |" in (out / "summary.md").read_text()


@pytest.mark.skipif(not HAS_RAY, reason="ray is not installed (pip install 'tamp-chairs[ray]')")
def test_ray_local_grid(tmp_path: Path) -> None:
    cfg = load_experiment(_grid_yaml(tmp_path))
    out = tmp_path / "ray"
    res = run_experiment(cfg, out, executor="ray", workers=2, progress=False)
    records = _check_outputs(out, 2)
    assert res.ran == 2 and all(r["status"] == "ok" for r in records), records


def _ok(**changes: Any) -> dict[str, Any]:
    """A trial record that arranged its two chairs, with ``changes``."""
    record: dict[str, Any] = {
        "layout": "a",
        "planner_name": "p",
        "status": "ok",
        "success": True,
        "chairs_arranged": 2,
        "chairs_total": 2,
        "collisions": None,
        "planning_time_s": 1.0,
        "base_path_length_m": 10.0,
        "one_arm_grasps": 1,
        "regrasps": 0,
        "fallbacks": 0,
        "qp_calls": 2,
        "qp_iterations": 20,
        "qp_pos_err_max_m": 1e-4,
        "qp_rot_err_max_rad": 1e-3,
    }
    return {**record, **changes}


def test_summary_counts_errors_as_failures() -> None:
    recs = [_ok(planning_time_s=t) for t in (1.0, 2.0, 3.0)]
    recs.append({"layout": "a", "planner_name": "p", "status": "timeout", "success": None})
    (row,) = summarise(recs)
    assert (row.trials, row.successes, row.errors) == (4, 3, 1)
    assert row.success_rate == 0.75 and row.time_median_s == 2.0
    assert row.qp_iterations_mean == 10.0 and row.collisions is None


def test_summary_has_the_robot_time_and_travel_columns() -> None:
    travel = {"travel_empty_m": 6.0, "travel_carrying_m": 4.0}
    recs = [_ok(planner_name="routing", plan_duration_s=d, **travel) for d in (100.0, 300.0, 200.0)]
    (row,) = summarise(recs)
    assert row.duration_median_s == 200.0
    assert (row.empty_mean_m, row.carrying_mean_m) == (6.0, 4.0)
    table = markdown_table([row])
    assert "robot time median [s]" in table and "| 200.0 | 6.0 / 4.0 |" in table
    report = {
        "plan_duration_s": 12.5,
        "travel_empty_m": 1.0,
        "travel_carrying_m": 2.0,
        "order": [{"chair": "c0", "slot": "s", "predicted_s": 3.0, "planned_s": 4.0}],
    }
    m = metrics(report, [])
    assert (m["plan_duration_s"], m["travel_empty_m"], m["travel_carrying_m"]) == (12.5, 1.0, 2.0)
    assert m["order"] == report["order"]


HANGING_PLUGIN = '''
import signal, time
from tamp_chairs.planning.base import BasePlanner
from tamp_chairs.registry import register

@register("planner")
class Hang(BasePlanner):
    """A planner stuck where the watchdog cannot reach it (SIGALRM blocked)."""
    name = "test_hang"
    def solve(self, problem, budget):
        signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGALRM])
        time.sleep(60)
'''


def test_stuck_worker_is_killed_and_the_others_rerun(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A trial past its hard limit is killed and recorded as a timeout; the trial that shared
    the broken pool is run again and recorded normally."""
    import tamp_chairs.experiments.executors as ex

    # the parent's deadline [s]: 3 s for the hanging trial (limit 10 s), generous for the other
    monkeypatch.setattr(ex, "hard_limit", lambda limit: 3.0 if limit == 10 else 120.0)
    plugin = tmp_path / "hang_plugin.py"
    plugin.write_text(HANGING_PLUGIN)
    (tmp_path / "tiny.yaml").write_text(TINY)
    exp = ExperimentConfig(
        name="t",
        layouts=(LayoutSpec("tiny", str(tmp_path / "tiny.yaml")),),
        seeds=(0,),
        planners=(
            PlannerSpec("hang", {"planner": "test_hang", "time_limit_s": 10}),
            PlannerSpec("sim", {"planner": "similarity"}),
        ),
        time_limit_s=30,
        plugins=(str(plugin),),
    )
    t0 = time.perf_counter()
    res = run_experiment(exp, tmp_path / "out", workers=2, progress=False)
    assert time.perf_counter() - t0 < 30
    by = {r["planner_name"]: r for r in res.records}
    assert by["hang"]["status"] == "timeout" and "killed" in by["hang"]["error"]
    assert by["sim"]["status"] == "ok" and by["sim"]["success"] is True
    assert len(read_results(tmp_path / "out" / "results.jsonl")) == 2
