"""Experiment configs: a grid of layouts x seeds x planner configurations.

An experiment file (``configs/experiments/*.yaml``)::

    name: smoke
    seeds: [0, 1]                 # or {start: 0, count: 20}
    time_limit_s: 120             # default wall-time budget of one trial [s]
    plugins: []                   # modules imported in every worker (they register plugins)
    layouts:
      - ../../domains/school.yaml                          # a domain file (name: its stem)
      - {name: u, domain: ../../domains/u_shape.yaml}
      - {generate: school, chairs: [4, 8, 16]}             # generated rooms school-4, ...
    defaults: {wholebody: casadi_qp}                       # SolveConfig keys for every planner
    planners:
      - name: paper-0.95
        planner: similarity
        planner_options: {similarity_threshold: 0.95}
        verify: false
      - name: paper
        planner: similarity
        sweep: {planner_options.similarity_threshold: [0.85, 0.95]}   # paper-0.85, paper-0.95

Relative domain paths are resolved against the experiment file's folder.  A planner entry takes
every key of :class:`~tamp_chairs.solve.SolveConfig` (overriding ``defaults`` key by key),
``verify`` and ``sweep`` (dotted key -> list of values; the grid is their product).  Unknown
keys, bad types and plugin options that the plugin does not know are errors that name the file,
key and line.  A plugin name that is not registered is only warned about: its trials fail fast
and are recorded with the error (the plugin may be registered by a ``plugins`` module).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tamp_chairs import registry
from tamp_chairs.config import YNode, read_input, read_yaml
from tamp_chairs.errors import ConfigError, InputError, PluginNotFound
from tamp_chairs.experiments.rooms import GENERATORS, generated_room
from tamp_chairs.options import options_from_mapping, options_from_node, plain
from tamp_chairs.solve import PLUGIN_ROLES, SOLVE_KEYS, SolveConfig, solve_fields

__all__ = ["ExperimentConfig", "LayoutSpec", "PlannerSpec", "Trial", "load_experiment"]

log = logging.getLogger(__name__)

#: Most seeds of one experiment, and most chairs of a generated room: bounds on the work one
#: file can ask for.
MAX_SEEDS = 10_000
MAX_GENERATED_CHAIRS = 1000


@dataclass(frozen=True)
class LayoutSpec:
    """One room of the grid.

    Attributes:
        name: the layout name used in results and tables.
        path: the domain file (absolute), or ``None`` for a generated room.
        text: the domain file's text (shipped to workers that cannot read ``path``; ``None``:
            workers read ``path``).
        chairs: the number of chairs when known in advance (generated rooms).
    """

    name: str
    path: str | None
    text: str | None = None
    chairs: int | None = None

    def digest(self) -> str:
        """A short hash of the domain text, or of the path without one (part of the trial
        id)."""
        key = self.text if self.text is not None else f"path:{self.path}"
        return hashlib.sha1(key.encode("utf-8")).hexdigest()[:12]


@dataclass(frozen=True)
class PlannerSpec:
    """One planner configuration of the grid.

    Attributes:
        name: its name in results and tables.
        solve: :class:`~tamp_chairs.solve.SolveConfig` fields as plain data.
        verify: run physics verification after planning.
    """

    name: str
    solve: Mapping[str, Any]
    verify: bool = False

    def threshold(self) -> float | None:
        """The similarity threshold of the base planner, where it has one."""
        opts = self.solve.get("planner_options") or {}
        if "similarity_threshold" in opts:
            return float(opts["similarity_threshold"])
        nested = opts.get("similarity")
        if isinstance(nested, Mapping) and "similarity_threshold" in nested:
            return float(nested["similarity_threshold"])
        planner = self.solve.get("planner", SolveConfig.planner)
        if planner in ("similarity", "hybrid"):
            from tamp_chairs.planning.similarity import SimilarityOptions

            return SimilarityOptions().similarity_threshold
        return None


@dataclass(frozen=True)
class Trial:
    """One cell of the grid: plain data, so it travels to any worker.

    Attributes:
        trial_id: stable hash of the layout (name and text), the seed and the planner config.
        layout: the layout spec. seed: the chair-placement seed. planner: the planner config.
        time_limit_s: wall-time budget [s]. plugins: modules to import before solving.
    """

    trial_id: str
    layout: LayoutSpec
    seed: int
    planner: PlannerSpec
    time_limit_s: float
    plugins: tuple[str, ...] = ()
    execute: Mapping[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        """The trial as the plain mapping :func:`~tamp_chairs.experiments.trial.run_trial`
        takes."""
        return {
            "trial_id": self.trial_id,
            "layout": self.layout.name,
            "domain_path": self.layout.path,
            "domain_text": self.layout.text,
            "seed": self.seed,
            "planner_name": self.planner.name,
            "solve_config": copy.deepcopy(dict(self.planner.solve)),
            "verify": self.planner.verify,
            "time_limit_s": self.time_limit_s,
            "plugins": list(self.plugins),
            **({} if self.execute is None else {"execute": copy.deepcopy(dict(self.execute))}),
        }


def trial_id(
    layout: LayoutSpec,
    seed: int,
    planner: PlannerSpec,
    time_limit_s: float,
    execute: Mapping[str, Any] | None = None,
) -> str:
    """A stable 16-hex-digit id of a trial (independent of the grid's order and of the git
    revision, so ``--resume`` works across commits)."""
    key = json.dumps(
        {
            **({} if execute is None else {"execute": execute}),
            "layout": layout.name,
            "domain": layout.digest(),
            "seed": seed,
            "planner": planner.name,
            "solve": planner.solve,
            "verify": planner.verify,
            "time_limit_s": time_limit_s,
        },
        sort_keys=True,
        default=str,
    )
    return hashlib.sha1(key.encode("utf-8")).hexdigest()[:16]


@dataclass(frozen=True)
class ExperimentConfig:
    """A grid of trials.

    Attributes:
        name: the experiment name.
        layouts, seeds, planners: the three axes of the grid.
        time_limit_s: default budget of one trial [s] (a planner's ``time_limit_s`` wins).
        plugins: modules imported in every worker before its first trial.
        source: the file it was read from, if any.
        execute: execute every plan in physics, per mode, under disturbances
            (:func:`~tamp_chairs.experiments.execution.execution_fields`); ``None``: do not.
    """

    name: str
    layouts: tuple[LayoutSpec, ...]
    seeds: tuple[int, ...]
    planners: tuple[PlannerSpec, ...]
    time_limit_s: float = 300.0
    plugins: tuple[str, ...] = ()
    source: str | None = None
    execute: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        if not self.layouts or not self.seeds or not self.planners:
            raise ConfigError("an experiment needs at least one layout, seed and planner")
        if not self.time_limit_s > 0:
            raise ConfigError(f"time_limit_s must be positive, got {self.time_limit_s}")
        for what, names in (
            ("layout", [x.name for x in self.layouts]),
            ("planner", [p.name for p in self.planners]),
        ):
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise ConfigError(f"duplicate {what} names: {', '.join(dup)}", file=self.source)

    def trials(self) -> list[Trial]:
        """Every trial, seed-major (then layout, then planner), so that a partial run (killed,
        or still going) has about as many trials in every layout x planner cell."""
        out = []
        for seed, layout, planner in itertools.product(self.seeds, self.layouts, self.planners):
            limit = float(planner.solve.get("time_limit_s", self.time_limit_s))
            out.append(
                Trial(
                    trial_id(layout, seed, planner, limit, self.execute),
                    layout,
                    seed,
                    planner,
                    limit,
                    self.plugins,
                    self.execute,
                )
            )
        return out


# -- reading ---------------------------------------------------------------------------------


def load_experiment(path: str | Path) -> ExperimentConfig:
    """Read an experiment file (format in the module docstring), strict about its keys.

    Raises:
        ConfigError: naming the file, the key and the line of what is wrong.
    """
    top = read_yaml(path, ConfigError)
    base = Path(path).resolve().parent
    name_node = top.get("name")
    name = name_node.as_str() if name_node is not None else Path(path).stem
    limit_node = top.get("time_limit_s")
    limit = limit_node.as_float(positive=True) if limit_node is not None else 300.0
    plugins_node = top.get("plugins")
    plugin_nodes = plugins_node.seq() if plugins_node is not None else []
    plugins = tuple(p.as_str() for p in plugin_nodes)
    for module, pnode in zip(plugins, plugin_nodes, strict=True):
        try:
            registry.load_module(module)
        except InputError as exc:
            raise pnode.fail(exc.one_line()) from None
    seeds = _seeds(top.req("seeds"))
    layouts = tuple(
        itertools.chain.from_iterable(_layouts(n, base) for n in top.req("layouts").seq())
    )
    defaults_node = top.get("defaults")
    defaults: dict[str, Any] = {}
    if defaults_node is not None:
        defaults = solve_fields(defaults_node, allow=())
    planners: list[PlannerSpec] = []
    for node in top.req("planners").seq():
        planners.extend(_planners(node, defaults))
    execute_node = top.get("execute")
    execute = None
    if execute_node is not None:
        from tamp_chairs.experiments.execution import execution_fields

        execute = execution_fields(execute_node, base)
    top.check_keys(
        ("name", "seeds", "time_limit_s", "plugins", "layouts", "defaults", "planners", "execute")
    )
    try:
        return ExperimentConfig(
            name=name,
            layouts=layouts,
            seeds=seeds,
            planners=tuple(planners),
            time_limit_s=limit,
            plugins=plugins,
            source=str(path),
            execute=execute,
        )
    except ConfigError as exc:
        raise ConfigError(exc.message, file=path) from None


def _seeds(node: YNode) -> tuple[int, ...]:
    if node.is_mapping():
        start_node = node.get("start")
        start = start_node.as_int(minimum=0) if start_node is not None else 0
        count = node.req("count").as_int(minimum=1, maximum=MAX_SEEDS)
        node.check_keys(("start", "count"))
        return tuple(range(start, start + count))
    if len(node.seq()) > MAX_SEEDS:
        raise node.fail(f"more than {MAX_SEEDS} seeds")
    seeds = tuple(s.as_int(minimum=0) for s in node.seq())
    if not seeds:
        raise node.fail("needs at least one seed")
    if len(set(seeds)) != len(seeds):
        raise node.fail("duplicate seeds")
    return seeds


def _read_domain(node: YNode, base: Path) -> tuple[str, str]:
    path = Path(node.as_str())
    if not path.is_absolute():
        path = base / path
    try:
        return str(path.resolve()), read_input(path, ConfigError)
    except ConfigError as exc:
        raise node.fail(f"cannot read domain file {path}: {exc.message}") from None


def _layouts(node: YNode, base: Path) -> list[LayoutSpec]:
    if not node.is_mapping():
        path, text = _read_domain(node, base)
        return [LayoutSpec(Path(path).stem, path, text)]
    name_node = node.get("name")
    if node.has("domain"):
        path, text = _read_domain(node.req("domain"), base)
        node.check_keys(("name", "domain"))
        return [LayoutSpec(name_node.as_str() if name_node else Path(path).stem, path, text)]
    kind = node.req("generate").as_str(GENERATORS)
    counts_node = node.req("chairs")
    counts = (
        [c.as_int(minimum=1, maximum=MAX_GENERATED_CHAIRS) for c in counts_node.seq()]
        if counts_node.is_sequence()
        else [counts_node.as_int(minimum=1, maximum=MAX_GENERATED_CHAIRS)]
    )
    clear_node = node.get("clearance")
    clearance = clear_node.as_float(minimum=0.0) if clear_node is not None else 0.4
    node.check_keys(("name", "generate", "chairs", "clearance"))
    prefix = name_node.as_str() if name_node is not None else kind
    return [
        LayoutSpec(
            f"{prefix}-{n}",
            None,
            generated_room(kind, n, clearance=clearance, name=f"{prefix}-{n}"),
            n,
        )
        for n in counts
    ]


def _check_plugins(node: YNode, fields: Mapping[str, Any], name: str) -> None:
    """Check plugin names and their options against the registry (see the module docstring)."""
    defaults = SolveConfig()
    for short, role in PLUGIN_ROLES.items():
        plugin = fields.get(short, getattr(defaults, short))
        options = fields.get(f"{short}_options")
        if plugin is None:
            continue
        try:
            cls = registry.get(role, plugin)
        except PluginNotFound as exc:
            log.warning("%s: planner config %r: %s; its trials will fail", node.file, name, exc)
            continue
        if not options:
            continue
        own = node.get(f"{short}_options")
        where = own if own is not None else node
        if cls.Options is None:
            raise where.fail(f"{role} {plugin!r} takes no options")
        if own is not None:
            options_from_node(cls.Options, own)
        try:
            options_from_mapping(cls.Options, options, f"{short}_options")
        except ConfigError as exc:
            raise where.fail(exc.one_line()) from None


def _set_dotted(fields: dict[str, Any], dotted: str, value: Any) -> None:
    parts = dotted.split(".")
    cur = fields
    for p in parts[:-1]:
        nxt = cur.get(p)
        if not isinstance(nxt, dict):
            nxt = {}
            cur[p] = nxt
        cur = nxt
    cur[parts[-1]] = value


def _planners(node: YNode, defaults: Mapping[str, Any]) -> list[PlannerSpec]:
    name = node.req("name").as_str()
    verify_node = node.get("verify")
    verify = verify_node.as_bool() if verify_node is not None else False
    own = solve_fields(node, allow=("name", "verify", "sweep"))
    fields = {**copy.deepcopy(dict(defaults)), **own}
    sweep_node = node.get("sweep")
    if sweep_node is None:
        _check_plugins(node, fields, name)
        return [PlannerSpec(name, fields, verify)]
    axes: list[tuple[str, list[Any]]] = []
    for key, values in sweep_node.items():
        if key.split(".")[0] not in SOLVE_KEYS:
            raise values.fail(f"sweep key must start with one of: {', '.join(SOLVE_KEYS)}")
        items = [plain(v) for v in values.seq()]
        if not items:
            raise values.fail("a sweep needs at least one value")
        axes.append((key, items))
    out = []
    for combo in itertools.product(*(vals for _, vals in axes)):
        cell = copy.deepcopy(fields)
        for (key, _), value in zip(axes, combo, strict=True):
            _set_dotted(cell, key, value)
        label = "-".join(str(v) for v in combo)
        _check_plugins(node, cell, f"{name}-{label}")
        out.append(PlannerSpec(f"{name}-{label}", cell, verify))
    return out
