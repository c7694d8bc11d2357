"""report.json: SolveReport and ChairReport, their keys, the failure beside its one-line reason."""

from __future__ import annotations

import json
from pathlib import Path

from tamp_chairs.report import SolveReport
from tamp_chairs.sequencer import ChairStatus, FailureStatus, Stage
from tamp_chairs.solve import SolveConfig, solve

from .conftest import DOMAINS

TOP = [
    "success",
    "domain",
    "domain_file",
    "planner",
    "scorer",
    "sequencer",
    "seed",
    "chairs_total",
    "chairs_arranged",
    "grasp_modes",
    "plan_duration_s",
    "base_path_length_m",
    "travel_empty_m",
    "travel_carrying_m",
    "order",
    "chairs",
    "timings",
    "verified",
    "complete",
]
CHAIR = [
    "id",
    "slot",
    "status",
    "modes",
    "regrasps",
    "fallbacks",
    "candidates",
    "final_pose",
    "position_error_m",
    "yaw_error_rad",
]


def test_report_json_keeps_its_keys_and_adds_the_failure(tmp_path: Path) -> None:
    res = solve(
        DOMAINS / "order_matters.yaml",
        config=SolveConfig(sequencer="greedy"),
        out_dir=tmp_path,
        topview=False,
    )
    on_disk = json.loads((tmp_path / "report.json").read_text())
    assert on_disk == res.report == res.summary.to_json()
    assert list(on_disk) == TOP and on_disk["complete"] and not on_disk["verified"]
    assert set(on_disk["timings"]) >= {"load", "plan", "posture", "planning", "total"}
    arranged, failed = (
        next(c for c in on_disk["chairs"] if c["status"] == s) for s in ("arranged", "failed")
    )
    assert list(arranged) == CHAIR
    assert list(failed) == [*CHAIR, "reason", "failure"]
    report: SolveReport = res.summary
    assert report.chairs_total == 2 and report.chairs_arranged == 1 and not report.success
    chair = next(c for c in report.chairs if c.status is ChairStatus.FAILED)
    assert chair.failure is not None and chair.failure.stage is Stage.CHAIR
    assert chair.failure.status is FailureStatus.ALL_FAILED
    assert failed["reason"] == chair.failure.line() and "\n" not in failed["reason"]
    assert failed["failure"] == chair.failure.to_json()
    assert "c1" in chair.failure.blocked_by


def test_attaching_a_verification_sets_success_and_each_chairs_verdict() -> None:
    res = solve(DOMAINS / "order_matters.yaml", topview=False)
    report = res.summary
    assert report.success
    verdict = {"success": False, "reason": "tipped"}
    report.attach_verification({"success": False, "chairs": {"c0": verdict}, "sim_time_s": 1.0})
    data = report.to_json()
    assert not data["success"] and data["verified"]
    assert data["verification"] == {"success": False, "sim_time_s": 1.0}
    by_id = {c["id"]: c for c in data["chairs"]}
    assert by_id["c0"]["verification"] == verdict and by_id["c1"]["verification"] is None
    report.interrupted("topview.png")
    data = report.to_json()
    assert (data["complete"], data["interrupted_in"]) == (False, "topview.png")
