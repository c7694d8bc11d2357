"""The whole job for one room: load, sequence and refine, check, write the outputs."""

from __future__ import annotations

import itertools
import json
import logging
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tamp_chairs import registry
from tamp_chairs.config import YNode, options_from_mapping, options_from_node, read_yaml
from tamp_chairs.domain import Domain, load_domain
from tamp_chairs.errors import ConfigError
from tamp_chairs.motion import MotionLayer, MotionOptions
from tamp_chairs.plan import Plan
from tamp_chairs.planning import Budget
from tamp_chairs.sequencer import SequenceResult

__all__ = [
    "SolveConfig",
    "SolveResult",
    "attach_verification",
    "build_report",
    "load_config",
    "solve",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SolveConfig:
    """Which plugins to use and their options (plain data, so a run can be rebuilt).

    Attributes:
        planner, scorer, sequencer: plugin names.
        wholebody: whole-body solver plugin name (``None``: plan base motion only).
        planner_options, scorer_options, sequencer_options: their options as mappings.
        motion: options of the motion layer.
        verify_options: options of the physics verification (:class:`VerifyOptions` fields).
        time_limit_s: wall-time budget of the whole plan [s].
    """

    planner: str = "hybrid"
    planner_options: Mapping[str, Any] = field(default_factory=dict)
    scorer: str = "paper"
    scorer_options: Mapping[str, Any] = field(default_factory=dict)
    sequencer: str = "graph"
    sequencer_options: Mapping[str, Any] = field(default_factory=dict)
    wholebody: str | None = "casadi_qp"
    wholebody_options: Mapping[str, Any] = field(default_factory=dict)
    motion: MotionOptions = field(default_factory=MotionOptions)
    verify_options: Mapping[str, Any] = field(default_factory=dict)
    time_limit_s: float = 900.0

    def __post_init__(self) -> None:
        if not self.time_limit_s > 0:
            raise ValueError(f"time_limit_s must be positive, got {self.time_limit_s}")


def load_config(path: str | Path) -> SolveConfig:
    """Read a solve config YAML (keys as :class:`SolveConfig`), strict about unknown keys.

    Plugin options are checked against the plugin's ``Options`` dataclass, so an unknown option
    names its file and key.
    """
    top = read_yaml(path, ConfigError)
    kwargs: dict[str, Any] = {}
    for key, value in top.items():
        if key in ("planner", "scorer", "sequencer", "wholebody"):
            kwargs[key] = value.as_str()
        elif key == "time_limit_s":
            kwargs[key] = value.as_float(positive=True)
        elif key == "motion":
            kwargs[key] = options_from_node(MotionOptions, value)
        elif key == "verify_options":
            from tamp_chairs.verify import VerifyOptions

            options_from_node(VerifyOptions, value)
            kwargs[key] = _plain(value)
        elif key not in (
            "planner_options",
            "scorer_options",
            "sequencer_options",
            "wholebody_options",
        ):
            raise value.fail(
                "unknown key; expected one of: motion, planner, planner_options, scorer, "
                "scorer_options, sequencer, sequencer_options, time_limit_s, verify_options, "
                "wholebody, wholebody_options"
            )
    roles = {
        "planner": "planner",
        "scorer": "posture_scorer",
        "sequencer": "sequencer",
        "wholebody": "wholebody",
    }
    defaults = SolveConfig()
    for short, role in roles.items():
        node = top.get(f"{short}_options")
        if node is None:
            continue
        cls = registry.get(role, kwargs.get(short, getattr(defaults, short)))
        if cls.Options is None:
            raise node.fail(f"{role} {cls.name!r} takes no options")
        options_from_node(cls.Options, node)  # strict check; kept as plain data
        kwargs[f"{short}_options"] = _plain(node)
    return SolveConfig(**kwargs)


def _plain(node: YNode) -> Any:
    if node.is_mapping():
        return {k: _plain(v) for k, v in node.items()}
    if node.is_sequence():
        return [_plain(v) for v in node.seq()]
    return node.value()


def _instance(role: str, name: str, options: Mapping[str, Any]) -> Any:
    cls = registry.get(role, name)
    opts = None
    if cls.Options is not None:
        opts = options_from_mapping(cls.Options, options, f"{role}_options")
    elif options:
        raise ConfigError(f"{role} {name!r} takes no options")
    return cls(opts)


@dataclass
class SolveResult:
    """The outcome of :func:`solve`: the plan, the report (``report.json`` content) and where
    the files went."""

    plan: Plan
    report: dict[str, Any]
    out_dir: Path | None

    @property
    def success(self) -> bool:
        """Whether every chair was arranged."""
        return bool(self.report["success"])


def solve(
    domain: Domain | str | Path,
    *,
    config: SolveConfig | None = None,
    planner: str | None = None,
    seed: int | None = None,
    out_dir: str | Path | None = None,
    verify: bool = False,
    topview: bool = True,
    html: bool = False,
) -> SolveResult:
    """Plan the whole room and write ``plan.json``, ``report.json`` and ``topview.png``.

    Args:
        domain: a :class:`Domain` or the path of a domain file.
        config: plugins and options (defaults: hybrid planner, paper scorer, greedy sequencer).
        planner: overrides ``config.planner``.
        seed: overrides the domain file's seed (random chair placement).
        out_dir: where to write the outputs; nothing is written when ``None``.
        verify: play the plan back in SAPIEN and judge every chair by the physics; the report's
            ``success`` then needs both the plan and its verification.
        topview: write ``topview.png``.
        html: write ``plan.html``, the self-contained meshcat animation.
    """
    t_start = time.perf_counter()
    cfg = config or SolveConfig()
    if planner is not None:
        from dataclasses import replace

        cfg = replace(
            cfg,
            planner=planner,
            planner_options={} if planner != cfg.planner else cfg.planner_options,
        )
    t0 = time.perf_counter()
    dom = domain if isinstance(domain, Domain) else load_domain(domain, seed=seed)
    t_load = time.perf_counter() - t0
    planner_obj = _instance("planner", cfg.planner, cfg.planner_options)
    scorer_obj = _instance("posture_scorer", cfg.scorer, cfg.scorer_options)
    sequencer_obj = _instance("sequencer", cfg.sequencer, cfg.sequencer_options)
    wholebody = None
    if cfg.wholebody is not None:
        from tamp_chairs.robot import default_robot

        wb_cls = registry.get("wholebody", cfg.wholebody)
        wb_options = getattr(wb_cls, "Options", None)
        wb_opts: Any = None
        if wb_options is not None:
            wb_opts = options_from_mapping(wb_options, cfg.wholebody_options, "wholebody_options")
        elif cfg.wholebody_options:
            raise ConfigError(f"wholebody {cfg.wholebody!r} takes no options")
        wholebody = wb_cls(default_robot(), wb_opts)
    motion = MotionLayer(dom, dom.robot.body(), planner_obj, scorer_obj, cfg.motion, wholebody)
    t0 = time.perf_counter()
    result = sequencer_obj.plan(dom, motion, Budget(cfg.time_limit_s))
    t_plan = time.perf_counter() - t0
    timings = {"load": t_load, "plan": t_plan, **dict(motion.timings)}
    report = build_report(dom, result, cfg, timings)
    report["verified"] = verify
    if verify:
        from tamp_chairs.verify import VerifyOptions, verify_plan

        t0 = time.perf_counter()
        v_opts = options_from_mapping(VerifyOptions, cfg.verify_options, "verify_options")
        verification = verify_plan(dom, result.plan, v_opts)
        report["timings"]["verify"] = round(time.perf_counter() - t0, 4)
        attach_verification(report, verification.to_json())
    out = None
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        result.plan.save(out / "plan.json")
        if topview:
            from tamp_chairs.viz.topview import draw_topview

            t0 = time.perf_counter()
            draw_topview(dom, result.plan, out / "topview.png", report=report)
            report["timings"]["topview"] = time.perf_counter() - t0
        if html:
            from tamp_chairs.viz.meshcat import write_html

            t0 = time.perf_counter()
            write_html(dom, result.plan, out / "plan.html")
            report["timings"]["html"] = time.perf_counter() - t0
    report["timings"]["total"] = time.perf_counter() - t_start
    if out is not None:
        (out / "report.json").write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    return SolveResult(result.plan, report, out)


def attach_verification(report: dict[str, Any], verification: dict[str, Any]) -> None:
    """Put a verification (``Verification.to_json()``) into ``report``: each chair's
    ``verification`` object, the summary, and ``success`` = planned and verified."""
    for chair in report["chairs"]:
        chair["verification"] = verification["chairs"].get(chair["id"])
    summary = {k: v for k, v in verification.items() if k != "chairs"}
    report["verification"] = summary
    report["verified"] = True
    report["success"] = bool(report["success"] and verification["success"])


def build_report(
    domain: Domain, result: SequenceResult, config: SolveConfig, timings: Mapping[str, float]
) -> dict[str, Any]:
    """The ``report.json`` content for a sequencing result."""
    chairs = []
    for o in result.outcomes.values():
        slot = domain.slots[o.slot].pose
        entry: dict[str, Any] = {
            "id": o.chair,
            "slot": o.slot,
            "status": o.status,
            "modes": o.modes,
            "regrasps": o.regrasps,
            "fallbacks": o.fallbacks,
            "candidates": o.candidates,
            "final_pose": [round(v, 6) for v in o.final_pose.as_list()],
            "position_error_m": round(o.final_pose.distance(slot), 6),
            "yaw_error_rad": round(o.final_pose.yaw_error(slot), 6),
        }
        if o.reason:
            entry["reason"] = o.reason
        chairs.append(entry)
    modes: dict[str, int] = {}
    for a in result.plan.actions:
        if a.type == "grasp" and a.mode:
            modes[a.mode] = modes.get(a.mode, 0) + 1
    traj = result.plan.trajectory
    return {
        "success": result.success,
        "domain": domain.name,
        "domain_file": domain.source,
        "planner": config.planner,
        "scorer": config.scorer,
        "sequencer": config.sequencer,
        "seed": domain.seed,
        "chairs_total": len(chairs),
        "chairs_arranged": sum(1 for c in chairs if c["status"] == "arranged"),
        "grasp_modes": modes,
        "plan_duration_s": round(traj.t[-1], 3) if traj.t else 0.0,
        "base_path_length_m": round(_path_length(traj.base), 3),
        "chairs": chairs,
        "timings": {k: round(v, 4) for k, v in timings.items()},
    }


def _path_length(base: list[list[float]]) -> float:
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(base))
