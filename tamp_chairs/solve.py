"""The whole job for one room: load, sequence and refine, check, write the outputs."""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tamp_chairs import registry
from tamp_chairs.config import YNode, read_yaml
from tamp_chairs.domain import Domain, RobotSpec, load_domain
from tamp_chairs.errors import ConfigError, PluginNotFound
from tamp_chairs.motion import MotionLayer, MotionOptions
from tamp_chairs.options import is_null, options_from_mapping, options_from_node, plain
from tamp_chairs.outputs import atomic_path, prepare_out_dir
from tamp_chairs.plan import Plan
from tamp_chairs.planning import Budget
from tamp_chairs.report import SolveReport
from tamp_chairs.sequencer.slots import open_slots

if TYPE_CHECKING:
    from tamp_chairs.execute import ExecutionRequest

__all__ = [
    "PLUGIN_ROLES",
    "SOLVE_KEYS",
    "SolveConfig",
    "SolveResult",
    "config_from_fields",
    "load_config",
    "solve",
    "solve_fields",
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
        time_limit_s: safety cap on the wall time of the whole plan [s]: every planner call
            gets at most what remains (the planners' own limits are counted, not timed).
        robot: the robot config file (``None``: the shipped Aero); in a config file, relative
            to that file's folder.
    """

    planner: str = "lattice"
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
    robot: str | None = None

    def __post_init__(self) -> None:
        if self.robot is not None and not (isinstance(self.robot, str) and self.robot):
            raise ConfigError(f"robot must be a robot config file (a path), got {self.robot!r}")
        for name in ("planner", "scorer", "sequencer", "wholebody"):
            value = getattr(self, name)
            if not (isinstance(value, str) and value) and not (
                name == "wholebody" and value is None
            ):
                raise ConfigError(f"{name} must be a plugin name (a string), got {value!r}")
        for name in (f.name for f in dataclasses.fields(self) if f.name.endswith("_options")):
            if not isinstance(getattr(self, name), Mapping):
                raise ConfigError(f"{name} must be a mapping, got {getattr(self, name)!r}")
        if not isinstance(self.motion, MotionOptions):
            raise ConfigError(f"motion must be a MotionOptions, got {self.motion!r}")
        solver = self.wholebody_options.get("solver")
        if self.sequencer == "routing" and solver == "highs":
            raise ConfigError(
                "wholebody_options.solver: highs cannot be used with sequencer routing "
                "(casadi's highs and ortools each bundle HiGHS and cannot share a process); "
                "use daqp, osqp, qpoases, proxqp or qrqp"
            )
        t = self.time_limit_s
        if isinstance(t, bool) or not isinstance(t, int | float) or not 0 < t < math.inf:
            raise ConfigError(f"time_limit_s must be a positive number [s], got {t!r}")

    def motion_plugins(self, robot: Any) -> tuple[Any, Any, Any | None]:
        """The planner, the posture scorer and the whole-body solver (``None`` when the
        config has none) of this config, made for the robot model ``robot``."""
        planner = registry.create("planner", self.planner, self.planner_options)
        scorer = registry.create("posture_scorer", self.scorer, self.scorer_options)
        wholebody = None
        if self.wholebody is not None:
            wholebody = registry.create(
                "wholebody", self.wholebody, self.wholebody_options, robot=robot
            )
        return planner, scorer, wholebody


_DEFAULTS = SolveConfig()


#: The keys of a solve config (the fields of :class:`SolveConfig`).
SOLVE_KEYS = tuple(f.name for f in dataclasses.fields(SolveConfig))
#: Plugin fields of a solve config and their registry roles.
PLUGIN_ROLES = {
    "planner": "planner",
    "scorer": "posture_scorer",
    "sequencer": "sequencer",
    "wholebody": "wholebody",
}


def solve_fields(node: YNode, allow: Sequence[str] = ()) -> dict[str, Any]:
    """The solve-config keys of a YAML mapping as plain data, every type checked: plugin names,
    ``wholebody`` (a name or null), ``time_limit_s``, ``motion`` and ``verify_options`` against
    their options classes, and the ``*_options`` mappings (checked against their plugin by
    :func:`config_from_fields`).  Keys in ``allow`` are left to the caller.

    Raises:
        ConfigError: naming the file, the key and the line.
    """
    out: dict[str, Any] = {}
    for key, value in node.items():
        if key in ("planner", "scorer", "sequencer"):
            out[key] = value.as_str()
        elif key == "wholebody":
            out[key] = None if is_null(value) else value.as_str()
        elif key == "time_limit_s":
            out[key] = value.as_float(positive=True)
        elif key == "robot":
            out[key] = _robot_file(value)
        elif key in ("motion", "verify_options"):
            if key == "motion":
                options_from_node(MotionOptions, value)
            else:
                from tamp_chairs.verify import VerifyOptions

                options_from_node(VerifyOptions, value)
            out[key] = plain(value)
        elif key in SOLVE_KEYS:  # the plugin options
            if not value.is_mapping():
                raise value.fail("expected a mapping of options")
            out[key] = plain(value)
        elif key not in allow:
            known = ", ".join(sorted((*SOLVE_KEYS, *allow)))
            raise value.fail(f"unknown key; expected one of: {known}")
    return out


def _robot_file(node: YNode) -> str:
    """A solve config's ``robot``: the robot config file, relative to the config's folder,
    which must exist (its content is read with the domain)."""
    name = Path(node.as_str())
    here = Path(node.file)
    path = name if name.is_absolute() or not here.is_file() else here.parent / name
    if not path.is_file():
        raise node.fail(f"robot config {str(path)!r} not found")
    return str(path)


def config_from_fields(fields: Mapping[str, Any], where: str | None = None) -> SolveConfig:
    """A :class:`SolveConfig` from plain solve-config data (as :func:`solve_fields` gives),
    with every plugin's options checked against its ``Options`` class.

    Raises:
        ConfigError: an unknown key, option or plugin (``where``: the file, for the message).
    """
    kwargs = dict(fields)
    for key in kwargs:
        if key not in SOLVE_KEYS:
            raise ConfigError(f"unknown key {key!r}; expected one of: {', '.join(SOLVE_KEYS)}")
    try:
        if isinstance(kwargs.get("motion"), Mapping):
            kwargs["motion"] = options_from_mapping(MotionOptions, kwargs["motion"], "motion")
        if kwargs.get("verify_options"):
            from tamp_chairs.verify import VerifyOptions

            options_from_mapping(VerifyOptions, kwargs["verify_options"], "verify_options")
        config = SolveConfig(**kwargs)
        for short, role in PLUGIN_ROLES.items():
            name = getattr(config, short)
            if name is not None:
                registry.options_for(role, name, getattr(config, f"{short}_options"))
    except ConfigError as exc:
        if where is None or exc.file is not None:
            raise
        raise ConfigError(exc.message, file=where, key=exc.key) from None
    except (ValueError, TypeError) as exc:
        raise ConfigError(str(exc), file=where) from None
    return config


def load_config(path: str | Path) -> SolveConfig:
    """Read a solve config YAML (keys as :class:`SolveConfig`), strict about unknown keys.

    Plugin options are checked against the plugin's ``Options`` dataclass, so an unknown option
    names its file and key.
    """
    top = read_yaml(path, ConfigError)
    fields = solve_fields(top)
    for short, role in PLUGIN_ROLES.items():
        node = top.get(f"{short}_options")
        name = fields.get(short, getattr(_DEFAULTS, short))
        if name is None:
            continue
        try:
            cls = registry.get(role, name)
        except PluginNotFound as exc:
            raise (top.get(short) or top).fail(exc.message) from None
        if node is None:
            continue
        if cls.Options is None:
            raise node.fail(f"{role} {cls.name!r} takes no options")
        options_from_node(cls.Options, node)  # strict check with the line; kept as plain data
    return config_from_fields(fields, str(path))


@dataclass
class SolveResult:
    """The outcome of :func:`solve`: the plan, the report as :class:`SolveReport` (``summary``)
    and as the ``report.json`` content (``report``, its :meth:`~SolveReport.to_json`), and
    where the files went."""

    plan: Plan
    report: dict[str, Any]
    out_dir: Path | None
    summary: SolveReport

    @property
    def success(self) -> bool:
        """Whether every chair was arranged (and verified, when verification ran)."""
        return self.summary.success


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
    force: bool = False,
    robot: str | Path | None = None,
    execution: ExecutionRequest | None = None,
) -> SolveResult:
    """Plan the whole room and write ``plan.json``, ``report.json`` and ``topview.png``.

    Args:
        domain: a :class:`Domain` or the path of a domain file.
        config: plugins and options (defaults: lattice planner, paper scorer, graph sequencer).
        planner: overrides ``config.planner``.
        seed: overrides the domain file's seed (random chair placement).
        out_dir: where to write the outputs; nothing is written when ``None``.
        verify: play the plan back in SAPIEN and judge every chair by the physics; the report's
            ``success`` then needs both the plan and its verification.
        topview: write ``topview.png``.
        html: write ``plan.html``, the self-contained meshcat animation.
        force: write into an ``out_dir`` that holds other files (see
            :func:`~tamp_chairs.outputs.prepare_out_dir`).
        robot: the robot config file; overrides ``config.robot`` (and a given
            :class:`Domain`'s robot; its start pose is then not checked again).
        execution: an :class:`~tamp_chairs.execute.ExecutionRequest`: execute the plan in
            SAPIEN (open or closed loop, under its disturbances) instead of the plain check,
            and judge every chair by it (implies ``verify``).

    The output folder is checked and emptied of earlier outputs before planning starts; every
    file is written atomically, ``report.json`` last with ``complete: true`` (``false`` and
    ``interrupted_in`` when a run is interrupted after ``plan.json``).

    Raises:
        InputError: a bad domain, config or output folder, before any planning.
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
    robot_file = str(robot) if robot is not None else cfg.robot
    if isinstance(domain, Domain):
        dom = domain
        if robot_file is not None and robot_file != dom.robot.config:
            dom = dataclasses.replace(dom, robot=RobotSpec(dom.robot.start, robot_file))
    else:
        dom = load_domain(domain, seed=seed, robot=robot_file)
    t_load = time.perf_counter() - t0
    planner_obj, scorer_obj, wholebody = cfg.motion_plugins(dom.robot.model())
    sequencer_obj = registry.create("sequencer", cfg.sequencer, cfg.sequencer_options)
    v_opts = None
    if verify or execution is not None:
        from tamp_chairs.verify import VerifyOptions

        v_opts = options_from_mapping(VerifyOptions, cfg.verify_options, "verify_options")
    out = None if out_dir is None else prepare_out_dir(out_dir, force=force)
    motion = MotionLayer(dom, dom.robot.body(), planner_obj, scorer_obj, cfg.motion, wholebody)
    t0 = time.perf_counter()
    given = dict(dom.assignment)
    # an automatic assignment without the slots that the walls and tables close, then the
    # sequencer's own choice of slots: plan in the room as they assigned it
    for assign in (open_slots, sequencer_obj.assign):
        chosen = assign(dom, motion)
        if chosen is not dom:
            dom = chosen
            motion = MotionLayer(
                dom, dom.robot.body(), planner_obj, scorer_obj, cfg.motion, wholebody
            )
    budget = Budget(max(cfg.time_limit_s - (time.perf_counter() - t0), 1e-3))
    result = sequencer_obj.plan(dom, motion, budget)
    t_plan = time.perf_counter() - t0
    result.plan.robot_file = dom.robot.config
    if dict(dom.assignment) != given:  # (what verify and execute read back from plan.json)
        result.plan.assignment = dict(dom.assignment)
    timings = {"load": t_load, "plan": t_plan, **motion.timings.as_dict()}
    plugins = {"planner": cfg.planner, "scorer": cfg.scorer, "sequencer": cfg.sequencer}
    report = SolveReport.of(dom, result, plugins, timings)
    report.verified = v_opts is not None
    phase = "plan.json"
    try:
        if out is not None:
            with atomic_path(out / "plan.json") as tmp:
                result.plan.save(tmp)
        if v_opts is not None:
            from tamp_chairs.verify import verify_plan

            phase = "verification"
            t0 = time.perf_counter()
            if execution is None:
                verification = verify_plan(dom, result.plan, v_opts)
            else:
                from tamp_chairs.execute import execute_plan

                verification = execute_plan(dom, result.plan, execution, cfg)
            report.timings["verify"] = round(time.perf_counter() - t0, 4)
            report.attach_verification(verification.to_json())
        if out is not None and topview:
            from tamp_chairs.viz.topview import draw_topview

            phase = "topview.png"
            t0 = time.perf_counter()
            with atomic_path(out / "topview.png") as tmp:
                draw_topview(dom, result.plan, tmp, report=report.to_json())
            report.timings["topview"] = time.perf_counter() - t0
        if out is not None and html:
            from tamp_chairs.viz.meshcat import write_html

            phase = "plan.html"
            t0 = time.perf_counter()
            with atomic_path(out / "plan.html") as tmp:
                write_html(dom, result.plan, tmp)
            report.timings["html"] = time.perf_counter() - t0
    except BaseException:
        if out is not None:  # the outputs so far, marked: this run did not finish
            report.interrupted(phase)
            _write_report(out, report, t_start)
        raise
    report.complete = True
    if out is not None:
        _write_report(out, report, t_start)
    else:
        report.timings["total"] = time.perf_counter() - t_start
    return SolveResult(result.plan, report.to_json(), out, report)


def _write_report(out: Path, report: SolveReport, t_start: float) -> None:
    """Write ``report.json`` (last of the outputs, atomically) with the total time."""
    report.timings["total"] = time.perf_counter() - t_start
    with atomic_path(out / "report.json") as tmp:
        tmp.write_text(json.dumps(report.to_json(), indent=1) + "\n", encoding="utf-8")
