"""Experiments that execute their plans in physics, open and closed loop side by side.

An experiment file's ``execute`` key::

    execute:
      disturbances: ../disturbances/realistic.yaml   # relative to the experiment file
      modes: [open_loop, closed_loop]                 # the default: both
      options: {gain: 0.5}                            # ExecuteOptions fields (closed loop)

makes every trial execute its plan once per mode, with the same disturbances (drawn from the
trial's seed), and record per mode the chairs within 5 cm and 5 deg of their slot, the full
physics verdict, the robot's contacts with tables and walls, the replans and the real-time
factor.  :func:`execution_table` puts the modes in adjacent columns.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from tamp_chairs.config import YNode
from tamp_chairs.options import options_from_mapping, options_from_node, plain

__all__ = ["MODES", "execution_fields", "execution_table", "run_execution"]

MODES = ("open_loop", "closed_loop")
_POS_M, _YAW_RAD = 0.05, math.radians(5.0)


def execution_fields(node: YNode, base: Path) -> dict[str, Any]:
    """The ``execute`` mapping of an experiment file as plain data, every key checked
    (``disturbances``: the file's options; ``modes``; ``options``).

    Raises:
        ConfigError: naming the file, the key and the line.
    """
    from tamp_chairs.config import read_yaml
    from tamp_chairs.verify.disturbances import DisturbanceOptions
    from tamp_chairs.verify.tracking import ExecuteOptions

    node.check_keys(("disturbances", "modes", "options"))
    out: dict[str, Any] = {"disturbances": {}, "modes": list(MODES), "options": {}}
    d = node.get("disturbances")
    if d is not None:
        path = Path(d.as_str())
        path = path if path.is_absolute() else base / path
        if not path.is_file():
            raise d.fail(f"disturbances file {str(path)!r} not found")
        dist_node = read_yaml(path)
        options_from_node(DisturbanceOptions, dist_node)
        out["disturbances"] = plain(dist_node)
    m = node.get("modes")
    if m is not None:
        modes = [v.as_str(MODES) for v in m.seq()]
        if not modes:
            raise m.fail(f"expected one or more of: {', '.join(MODES)}")
        out["modes"] = modes
    o = node.get("options")
    if o is not None:
        options_from_node(ExecuteOptions, o)
        out["options"] = plain(o)
    return out


def run_execution(
    domain_file: Path, seed: int, result: Any, config: Any, spec: Mapping[str, Any]
) -> dict[str, Any]:
    """Execute ``result``'s plan (a :class:`~tamp_chairs.solve.SolveResult` of the domain
    file with ``seed``) in every mode of ``spec``; mode -> its figures."""
    from dataclasses import replace

    from tamp_chairs.domain import load_domain
    from tamp_chairs.execute import ExecutionRequest, execute_plan
    from tamp_chairs.verify.disturbances import DisturbanceOptions
    from tamp_chairs.verify.tracking import ExecuteOptions

    domain = load_domain(domain_file, seed=seed, robot=config.robot)
    if result.plan.assignment is not None:
        domain = replace(domain, assignment=result.plan.assignment)
    dist = options_from_mapping(DisturbanceOptions, spec.get("disturbances"), "disturbances")
    opts = options_from_mapping(ExecuteOptions, spec.get("options"), "options")
    out: dict[str, Any] = {}
    for mode in spec.get("modes", MODES):
        request = ExecutionRequest(mode == "closed_loop", dist, seed, opts)
        v = execute_plan(domain, result.plan, request, config)
        chairs = list(v.chairs.values())
        fixed = sum(1 for c in v.robot_collisions if not set(c.bodies) <= {"robot", *v.chairs})
        out[mode] = {
            "chairs_in_slot": sum(
                c.position_error_m <= _POS_M and c.yaw_error_rad <= _YAW_RAD for c in chairs
            ),
            "chairs_verified": sum(c.success for c in chairs),
            "chairs": len(chairs),
            "robot_contacts": fixed,
            "robot_chair_contacts": len(v.robot_collisions) - fixed,
            "tipped": sum(c.tipped for c in chairs),
            "replans": (v.execution or {}).get("replans", 0),
            "failed_replans": (v.execution or {}).get("failed_replans", 0),
            "replan_time_s": (v.execution or {}).get("replan_time_s", 0.0),
            "sim_s": v.sim_time_s,
            "wall_s": v.wall_time_s,
            "rtf": v.real_time_factor,
            "position_error_max_m": max((c.position_error_m for c in chairs), default=0.0),
            "yaw_error_max_rad": max((c.yaw_error_rad for c in chairs), default=0.0),
        }
    return out


def execution_table(records: Sequence[Mapping[str, Any]]) -> str:
    """The modes side by side, one row per (layout, planner): chairs within 5 cm and 5 deg
    [%], fully verified chairs [%], rooms where the robot touched a table or wall, replans
    per room, the lowest and the median real-time factor; ``""`` when no record executed."""
    cells: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        if r.get("status") == "ok" and isinstance(r.get("execution"), Mapping):
            cells.setdefault((str(r["layout"]), str(r["planner_name"])), []).append(r)
    if not cells:
        return ""
    head = "| layout | planner | rooms |"
    rule = "|---|---|---|"
    for m in MODES:
        head += f" {m}: in slot | verified | robot-table/wall | replans | RTF min/median |"
        rule += "---|---|---|---|---|"
    lines = [head, rule]
    for (layout, planner), rs in sorted(cells.items()):
        row = f"| {layout} | {planner} | {len(rs)} |"
        for m in MODES:
            ms = [r["execution"][m] for r in rs if m in r["execution"]]
            if not ms:
                row += " – | – | – | – | – |"
                continue
            n = sum(x["chairs"] for x in ms)
            rtf = sorted(x["rtf"] for x in ms)
            row += (
                f" {100 * sum(x['chairs_in_slot'] for x in ms) / max(n, 1):.1f}% |"
                f" {100 * sum(x['chairs_verified'] for x in ms) / max(n, 1):.1f}% |"
                f" {sum(x['robot_contacts'] > 0 for x in ms)} |"
                f" {sum(x['replans'] for x in ms) / len(ms):.2f} |"
                f" {rtf[0]:.0f} / {rtf[len(rtf) // 2]:.0f} |"
            )
        lines.append(row)
    return "\n".join(lines)
