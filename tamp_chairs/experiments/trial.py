"""The trial worker: one full solve from plain data to one plain result record.

:func:`run_trial` is importable at module level (so process pools and Ray can pickle it), takes
the mapping of :meth:`Trial.as_dict <tamp_chairs.experiments.config.Trial.as_dict>` and never
raises: a failure of any kind becomes a record with ``status`` ``"error"`` or ``"timeout"``, the
exception's type and message, and the tail of its traceback.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import importlib.metadata
import logging
import math
import os
import platform
import signal
import socket
import subprocess
import tempfile
import time
import traceback
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import FrameType
from typing import Any

__all__ = [
    "BACKENDS",
    "RECORD_VERSION",
    "environment",
    "failure_record",
    "git_revision",
    "hard_limit",
    "metrics",
    "run_trial",
    "soft_limit",
]

log = logging.getLogger(__name__)

RECORD_VERSION = 1
BACKENDS = ("numpy", "casadi", "pin", "coal", "ompl", "sapien", "tamp-chairs")
_TRACEBACK_LINES = 12
_loaded_plugins: set[str] = set()


class _TrialTimeout(BaseException):
    """Raised by the watchdog inside a worker (a BaseException: solver code that catches
    ``Exception`` must not swallow it)."""


@functools.cache
def git_revision() -> dict[str, Any]:
    """``{"commit": sha or None, "dirty": bool or None}`` of the checkout holding the
    package (``None`` when it is not a git checkout or git is missing)."""
    here = Path(__file__).resolve().parent
    try:
        sha = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=20,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": sha or None, "dirty": bool(status.strip())}


@functools.cache
def environment() -> dict[str, Any]:
    """Backend versions and the machine of this process (cached per process)."""
    versions: dict[str, str | None] = {}
    for dist in BACKENDS:
        try:
            versions[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            versions[dist] = None
    return {
        "git": git_revision(),
        "backends": versions,
        "machine": {
            "hostname": socket.gethostname(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "processor": platform.machine(),
            "cpu_count": os.cpu_count(),
        },
    }


@contextlib.contextmanager
def _watchdog(seconds: float) -> Iterator[None]:
    """Raise :class:`_TrialTimeout` after ``seconds`` [s] of wall time (SIGALRM; a no-op off
    the main thread or where SIGALRM does not exist).  Long calls inside C extensions are only
    interrupted when they return to Python; the executor's hard kill covers those."""
    if not hasattr(signal, "setitimer"):
        yield
        return

    def _fire(signum: int, frame: FrameType | None) -> None:
        raise _TrialTimeout(f"trial exceeded its wall-time limit of {seconds:.0f} s")

    try:
        previous = signal.signal(signal.SIGALRM, _fire)
    except ValueError:  # not the main thread
        yield
        return
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def soft_limit(time_limit_s: float) -> float:
    """The watchdog's limit for a trial with budget ``time_limit_s`` [s]: the planner's budget
    plus room for loading, the report and verification [s]."""
    return 1.25 * time_limit_s + 10.0


def hard_limit(time_limit_s: float) -> float:
    """When an executor kills a worker that still runs the trial [s] after its start."""
    return 1.5 * time_limit_s + 30.0


def _solve_config(data: Mapping[str, Any], time_limit_s: float) -> Any:
    from tamp_chairs.solve import config_from_fields

    return config_from_fields({**data, "time_limit_s": time_limit_s})


def _jsonable(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _jsonable(dataclasses.asdict(value))
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)


def metrics(report: Mapping[str, Any], actions: list[Any]) -> dict[str, Any]:
    """The per-trial figures of a solve report and its plan's actions.

    Returns:
        success, chairs_arranged, chairs_total, collisions (from verification, ``None`` when
        not verified), planning_time_s [s], base_path_length_m [m], plan_duration_s (robot
        time) [s], travel_empty_m and travel_carrying_m [m], the ``order`` (chair, slot,
        predicted_s, planned_s), one_arm_grasps,
        two_arm_grasps, regrasps, fallbacks, qp_calls, qp_iterations (total), qp_iterations_max,
        qp_pos_err_max_m [m], qp_rot_err_max_rad [rad], and the largest final chair errors
        position_error_max_m [m] and yaw_error_max_rad [rad]; the report's ``timings`` per
        phase [s]; ``failed_chairs`` (id -> reason).
    """
    chairs = list(report.get("chairs", []))
    modes = dict(report.get("grasp_modes", {}))
    collisions: int | None = None
    verified = [c["verification"] for c in chairs if isinstance(c.get("verification"), Mapping)]
    if verified:
        collisions = sum(len(v.get("collisions", [])) for v in verified)
    top = report.get("verification")
    if collisions is None and isinstance(top, Mapping) and "collisions" in top:
        col = top["collisions"]
        collisions = len(col) if isinstance(col, list) else int(col)
    qps = [a.info["qp"] for a in actions if isinstance(a.info.get("qp"), Mapping)]
    its = [int(q.get("iterations", 0)) for q in qps]
    return {
        "success": bool(report.get("success")),
        "verified": bool(report.get("verified", False)),
        "chairs_arranged": int(report.get("chairs_arranged", 0)),
        "chairs_total": int(report.get("chairs_total", len(chairs))),
        "collisions": collisions,
        "planning_time_s": float(report.get("timings", {}).get("plan", math.nan)),
        "solve_time_s": float(report.get("timings", {}).get("total", math.nan)),
        "base_path_length_m": float(report.get("base_path_length_m", math.nan)),
        "plan_duration_s": float(report.get("plan_duration_s", math.nan)),
        "travel_empty_m": float(report.get("travel_empty_m", math.nan)),
        "travel_carrying_m": float(report.get("travel_carrying_m", math.nan)),
        "order": list(report.get("order", [])),
        "one_arm_grasps": int(modes.get("left", 0)) + int(modes.get("right", 0)),
        "two_arm_grasps": int(modes.get("two_arm", 0)),
        "regrasps": sum(int(c.get("regrasps", 0)) for c in chairs),
        "fallbacks": sum(int(c.get("fallbacks", 0)) for c in chairs),
        "qp_calls": len(qps),
        "qp_iterations": sum(its),
        "qp_iterations_max": max(its, default=None),
        "qp_pos_err_max_m": max((float(q["pos_err_m"]) for q in qps), default=None),
        "qp_rot_err_max_rad": max((float(q["rot_err_rad"]) for q in qps), default=None),
        "position_error_max_m": max((float(c["position_error_m"]) for c in chairs), default=None),
        "yaw_error_max_rad": max((float(c["yaw_error_rad"]) for c in chairs), default=None),
        "timings": {str(k): float(v) for k, v in dict(report.get("timings", {})).items()},
        "failed_chairs": {
            c["id"]: c.get("reason", "") for c in chairs if c["status"] != "arranged"
        },
    }


def _domain_file(spec: Mapping[str, Any], scratch: Path) -> Path:
    path = spec.get("domain_path")
    if path and Path(path).is_file():
        return Path(path)
    text = spec.get("domain_text")
    if text is None:
        return Path(path or "<no domain>")  # load_domain reports the missing file
    out = scratch / f"{spec['layout']}.yaml"
    out.write_text(text, encoding="utf-8")
    return out


def run_trial(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Run one trial and return its record; never raises (except KeyboardInterrupt).

    Args:
        spec: ``trial_id``, ``layout``, ``domain_path`` (may be ``None``), ``domain_text``,
            ``seed``, ``planner_name``, ``solve_config`` (SolveConfig fields), ``verify``,
            ``time_limit_s`` [s], ``plugins`` (modules to import first) and ``execute``
            (optional: execute the plan per mode,
            :func:`~tamp_chairs.experiments.execution.run_execution`).

    Returns:
        The record: the spec's identity fields, ``status`` (``ok``, ``error`` or
        ``timeout``), the figures of :func:`metrics` (``None`` on error), ``error``,
        ``error_type``, ``traceback``, ``wall_s`` [s], ``cpu_s`` (this process's CPU time [s],
        the figure that contention on a shared machine disturbs least), ``started`` (UNIX time [s]),
        ``worker`` (pid) and the :func:`environment`.
    """
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    started = time.time()
    record: dict[str, Any] = {
        **_trial_fields(spec),
        "status": "error",
        "error": None,
        "error_type": None,
        "traceback": None,
    }
    try:
        limit = float(spec["time_limit_s"])
        with _watchdog(soft_limit(limit)), tempfile.TemporaryDirectory() as scratch:
            from tamp_chairs import registry
            from tamp_chairs.solve import solve

            for module in spec.get("plugins") or ():
                if module not in _loaded_plugins:
                    registry.load_module(module)
                    _loaded_plugins.add(module)
            config = _solve_config(spec.get("solve_config") or {}, limit)
            record["solve_config"] = _jsonable(config)
            domain_file = _domain_file(spec, Path(scratch))
            result = solve(
                domain_file,
                config=config,
                seed=int(spec["seed"]),
                verify=bool(spec.get("verify", False)),
            )
            record.update(metrics(result.report, result.plan.actions))
            if spec.get("execute") is not None:
                from tamp_chairs.experiments.execution import run_execution

                record["execution"] = run_execution(
                    domain_file, int(spec["seed"]), result, config, spec["execute"]
                )
            record["status"] = "ok"
    except _TrialTimeout as exc:
        record.update(status="timeout", error=str(exc), error_type="TimeoutError")
    except Exception as exc:
        tb = traceback.format_exception(exc)
        record.update(
            error=str(exc) or repr(exc),
            error_type=type(exc).__name__,
            traceback="".join(tb[-_TRACEBACK_LINES:]),
        )
        log.debug("trial %s failed", spec.get("trial_id"), exc_info=True)
    record["wall_s"] = time.perf_counter() - t0
    record["cpu_s"] = time.process_time() - cpu0
    record["started"] = started
    record["worker"] = os.getpid()
    record.update(environment())
    return record


def _trial_fields(spec: Mapping[str, Any]) -> dict[str, Any]:
    """The part of a record that says which trial it is (the same in every record)."""
    return {
        "record_version": RECORD_VERSION,
        "trial_id": spec.get("trial_id"),
        "layout": spec.get("layout"),
        "domain_path": spec.get("domain_path"),
        "seed": spec.get("seed"),
        "planner_name": spec.get("planner_name"),
        "verify": bool(spec.get("verify", False)),
        "time_limit_s": spec.get("time_limit_s"),
        "solve_config": _jsonable(spec.get("solve_config")),
        **({} if spec.get("execute") is None else {"execute": _jsonable(spec["execute"])}),
    }


def failure_record(
    spec: Mapping[str, Any], status: str, error: str, wall_s: float
) -> dict[str, Any]:
    """The record of a trial whose worker died or was killed (written by the executor)."""
    return {
        **_trial_fields(spec),
        "status": status,
        "error": error,
        "error_type": "WorkerLost" if status == "error" else "TimeoutError",
        "traceback": None,
        "wall_s": wall_s,
        "started": time.time() - wall_s,
        "worker": None,
        **environment(),
    }
