"""The command line: parse, resolve names through the registry, call the API, print.

Exit status: 0 when every chair is arranged, 1 when some chair is not (or a run could not
finish, e.g. a full disk), 2 on bad input (one line naming the file, key and line), 3 on an
internal error (a bug: one line; ``-v`` shows the traceback), 130 when interrupted (Ctrl-C or
SIGTERM).
"""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
import threading
import traceback
import typing
from collections.abc import Sequence
from pathlib import Path
from types import FrameType

from tamp_chairs import registry
from tamp_chairs.errors import InputError, TampChairsError
from tamp_chairs.memory import keep_freed_memory

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2), like every other input error."""

    def error(self, message: str) -> typing.NoReturn:
        print(f"{self.prog}: error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def _seed(text: str) -> int:
    """An argparse type: an integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


def _positive(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text}")
    return value


def _workers(text: str) -> int:
    """An argparse type: an integer >= 1."""
    value = _seed(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def _solve_arguments(s: argparse.ArgumentParser) -> None:
    """The arguments of ``solve`` and ``execute``."""
    s.add_argument("domain", help="domain YAML file")
    s.add_argument("--planner", help="base planner plugin (default: lattice)")
    s.add_argument("--config", help="solve config YAML (plugins and their options)")
    s.add_argument(
        "--seed", type=_seed, help="seed for random chair placement (overrides the file)"
    )
    s.add_argument("--out", help="output folder (default: runs/<domain>-seed<N>/)")
    s.add_argument(
        "--force", action="store_true", help="write into an --out folder that holds other files"
    )
    s.add_argument("--robot", metavar="FILE", help="robot config YAML (default: the Aero)")
    s.add_argument("--no-verify", action="store_true", help="skip physics verification")
    s.add_argument("--no-html", action="store_true", help="do not write plan.html")
    s.add_argument("--view", action="store_true", help="open the live viewer")
    s.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE",
        help="import a module (or .py file) that registers plugins; repeatable",
    )
    s.add_argument(
        "--disturbances", metavar="FILE", help="disturbances YAML (configs/disturbances/)"
    )
    s.add_argument(
        "--disturbance-seed", type=_seed, default=0, help="seed of the disturbances (default 0)"
    )
    s.add_argument(
        "--open-loop", action="store_true", help="execute open loop (no feedback, no replan)"
    )


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="tamp-chairs",
        description="Plan how a dual-arm mobile manipulator arranges office chairs in table slots.",
    )
    p.add_argument("-v", "--verbose", action="store_true", help="log progress")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser(
        "solve", help="plan a room, check the plan, write plan.json, report.json, topview.png"
    )
    _solve_arguments(s)
    s.add_argument(
        "--execute", action="store_true", help="execute the plan closed loop (see execute)"
    )
    ex = sub.add_parser(
        "execute",
        help="plan a room and execute the plan in SAPIEN closed loop (feedback, replans), "
        "under disturbances",
    )
    _solve_arguments(ex)

    v = sub.add_parser("validate", help="check a domain file and print a summary")
    v.add_argument("domain")
    v.add_argument("--seed", type=_seed)

    pl = sub.add_parser("plugins", help="list every plugin with its role, name and origin")
    pl.add_argument("--plugin", action="append", default=[], metavar="MODULE")

    e = sub.add_parser("experiment", help="run a grid of trials and summarise it")
    e.add_argument("config", help="experiment YAML (configs/experiments/*.yaml)")
    e.add_argument("--executor", choices=["local", "ray"], default="local")
    e.add_argument("--workers", type=_workers, help="parallel trials (default: all CPUs)")
    e.add_argument("--address", help="Ray cluster to join (--executor ray)")
    e.add_argument("--out", help="output folder (default: runs/<experiment name>)")
    e.add_argument("--resume", action="store_true", help="skip the trials already recorded")
    e.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    e.add_argument(
        "--summary-only",
        action="store_true",
        help="run nothing: rewrite summary.md, summary.csv and the plots from results.jsonl",
    )
    e.add_argument("--plugin", action="append", default=[], metavar="MODULE")

    b = sub.add_parser(
        "bench",
        help="run a benchmark (wholebody: the 500-iteration QP run; planning: the motion "
        "queries and moves of every room in domains/)",
    )
    b.add_argument("name", nargs="?", default="wholebody", choices=["wholebody", "planning"])
    b.add_argument("--json", action="store_true", help="last line: a JSON object of the figures")
    b.add_argument(
        "--config", help="planning: solve config YAML to plan every room with (default: none)"
    )

    vf = sub.add_parser("verify", help="re-check a saved plan in SAPIEN physics")
    vf.add_argument("plan", help="a plan.json written by solve")
    vf.add_argument("--config", help="verification options YAML (VerifyOptions fields)")

    vw = sub.add_parser("view", help="replay a saved plan in the live meshcat viewer")
    vw.add_argument("plan", help="a plan.json written by solve")
    vw.add_argument("--duration", type=_positive, help="close the viewer after this long [s]")
    vw.add_argument("--open", action="store_true", help="open the viewer in a web browser")

    x = sub.add_parser("export", help="write a saved plan in another format (a ROS 2 bag)")
    x.add_argument("plan", help="a plan.json written by solve")
    x.add_argument("--rosbag", required=True, metavar="OUT", help="the bag folder to create")
    x.add_argument("--storage", choices=["mcap", "sqlite3"], default="mcap", help="(default mcap)")

    r = sub.add_parser("robot", help="the robot model: write its URDF")
    r.add_argument("--urdf", required=True, metavar="OUT", help="where to write the URDF")
    r.add_argument("--robot", metavar="FILE", help="robot config YAML (default: the Aero)")
    return p


def _load_plugins(modules: Sequence[str]) -> None:
    for m in modules:
        registry.load_module(m)


def _cmd_solve(args: argparse.Namespace) -> int:
    from tamp_chairs.domain import load_domain
    from tamp_chairs.outputs import default_out_dir
    from tamp_chairs.solve import SolveConfig, load_config, solve

    _load_plugins(args.plugin)
    config = load_config(args.config) if args.config else SolveConfig()
    if args.planner:
        registry.get("planner", args.planner)  # unknown name -> exit 2 before any work
    robot = args.robot if args.robot is not None else config.robot
    execution = _execution(args)
    domain = load_domain(args.domain, seed=args.seed, robot=robot)
    out = Path(args.out) if args.out else default_out_dir(domain.name, domain.seed)
    result = solve(  # checks the output folder before planning
        domain,
        config=config,
        planner=args.planner,
        out_dir=out,
        verify=not args.no_verify,
        html=not args.no_html,
        force=args.force,
        execution=execution,
    )
    rep = result.report
    modes = ", ".join(f"{k} {v}" for k, v in sorted(rep["grasp_modes"].items())) or "none"
    fallbacks = sum(c["fallbacks"] for c in rep["chairs"])
    print(
        f"{rep['domain']} seed {rep['seed']}: {rep['chairs_arranged']}/{rep['chairs_total']} "
        f"chairs arranged with {rep['planner']} (grasps: {modes}; OMPL fallbacks: {fallbacks}) "
        f"planned in {rep['timings']['plan']:.1f} s ({rep['timings']['total']:.1f} s in all); "
        f"plan {rep['plan_duration_s']:.0f} s long -> {out}"
    )
    if rep.get("verified"):
        v = rep["verification"]
        print(
            f"physics (SAPIEN): {'verified' if v['success'] else 'FAILED'}, "
            f"{v['sim_time_s']:.0f} s simulated in {v['wall_time_s']:.1f} s "
            f"({v['real_time_factor']:.0f}x real time)"
        )
    if execution is not None:
        _print_execution(rep)
    for c in rep["chairs"]:
        if c["status"] != "arranged":
            print(f"  {c['id']} -> {c['slot']}: failed: {c.get('reason', '')}")
        elif c.get("verification") and not c["verification"]["success"]:
            print(f"  {c['id']} -> {c['slot']}: physics: {c['verification'].get('reason', '')}")
    if args.view:
        from tamp_chairs.viz.meshcat import view

        print("live viewer on 127.0.0.1 (Ctrl-C closes it)")
        view(domain, result.plan, open_browser=True)
    return 0 if result.success else 1


def _execution(args: argparse.Namespace) -> typing.Any:
    """The :class:`~tamp_chairs.execute.ExecutionRequest` of ``solve --execute`` or
    ``execute`` (``None``: the plain physics check); a bad disturbances file raises before
    any planning."""
    wanted = args.command == "execute" or args.execute
    if not wanted:
        if args.disturbances or args.open_loop:
            raise InputError("--disturbances and --open-loop need --execute (or execute)")
        return None
    from tamp_chairs.execute import ExecutionRequest
    from tamp_chairs.verify.disturbances import DisturbanceOptions, load_disturbances

    dist = load_disturbances(args.disturbances) if args.disturbances else DisturbanceOptions()
    return ExecutionRequest(not args.open_loop, dist, args.disturbance_seed)


def _print_execution(rep: typing.Mapping[str, typing.Any]) -> None:
    """One line per chair: replans, largest deviation, final errors, success."""
    ex = rep["verification"].get("execution", {})
    print(
        f"execution ({ex.get('mode', '?')}): {ex.get('replans', 0)} replans "
        f"({ex.get('failed_replans', 0)} failed, {ex.get('replan_time_s', 0):.1f} s planning)"
    )
    for c in rep["chairs"]:
        v = c.get("verification") or {}
        e = v.get("execution") or {}
        print(
            f"  {c['id']}: {'ok' if v.get('success') else 'FAILED'}, {e.get('replans', 0)} "
            f"replans, max deviation {e.get('max_deviation_m', 0) * 100:.1f} cm / "
            f"{math.degrees(e.get('max_deviation_rad', 0)):.1f} deg, final "
            f"{v.get('position_error_m', 0) * 100:.1f} cm / "
            f"{math.degrees(v.get('yaw_error_rad', 0)):.1f} deg"
            + (" (pushed)" if e.get("pushed") else "")
        )


def _cmd_verify(args: argparse.Namespace) -> int:
    from tamp_chairs.verify import load_verify_options, verify_file

    options = load_verify_options(args.config) if args.config else None
    _, _, v = verify_file(args.plan, options)
    ok = sum(1 for c in v.chairs.values() if c.success)
    print(
        f"{args.plan}: {'verified' if v.success else 'FAILED'}: {ok}/{len(v.chairs)} chairs ok, "
        f"{len(v.robot_collisions)} robot collisions; {v.sim_time_s:.0f} s simulated in "
        f"{v.wall_time_s:.1f} s ({v.real_time_factor:.0f}x real time)"
    )
    for cid, why in v.failures().items():
        print(f"  {cid}: {why}")
    return 0 if v.success else 1


def _cmd_view(args: argparse.Namespace) -> int:
    from tamp_chairs.plan import load_plan_and_domain
    from tamp_chairs.viz.meshcat import view

    domain, plan = load_plan_and_domain(args.plan)  # a bad plan: exit 2 before the server
    print("live viewer on 127.0.0.1 (Ctrl-C closes it)")
    url = view(domain, plan, open_browser=args.open, duration=args.duration)
    print(f"viewer closed ({url})")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from tamp_chairs.domain import load_domain

    d = load_domain(args.domain, seed=args.seed)
    n_slots = len(d.slots)
    print(
        f"{args.domain}: ok: {d.name}, room {d.room.width:g} x {d.room.depth:g} m, "
        f"{len(d.tables)} tables, {n_slots} slots, {len(d.chairs)} chairs (seed {d.seed})"
    )
    return 0


def _cmd_plugins(args: argparse.Namespace) -> int:
    _load_plugins(args.plugin)
    rows = [(p.role, p.name, p.origin, p.source) for p in registry.list_plugins()]
    widths = [
        max(len(r[i]) for r in [("role", "name", "origin", "source"), *rows]) for i in range(4)
    ]
    for r in [("role", "name", "origin", "source"), *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
    return 0


def _cmd_experiment(args: argparse.Namespace) -> int:
    from tamp_chairs.experiments import (
        load_experiment,
        markdown_table,
        read_results,
        run_experiment,
        write_summary,
    )
    from tamp_chairs.outputs import safe_name

    _load_plugins(args.plugin)
    config = load_experiment(args.config)
    out = Path(args.out) if args.out else Path("runs") / safe_name(config.name, "experiment")
    if args.summary_only:
        if not (out / "results.jsonl").is_file():
            raise InputError("no results.jsonl to summarise (run the experiment first)", file=out)
        ids = {t.trial_id for t in config.trials()}
        records = [r for r in read_results(out / "results.jsonl") if r["trial_id"] in ids]
        rows, files = write_summary(config, records, out)
        print(markdown_table(rows))
        from tamp_chairs.experiments.execution import execution_table

        executed = execution_table(records)
        if executed:
            print(executed)
        print(f"{len(records)} of {len(ids)} trials recorded; wrote {', '.join(map(str, files))}")
        return 0
    try:
        result = run_experiment(
            config,
            out,
            executor=args.executor,
            workers=args.workers,
            address=args.address,
            resume=args.resume,
            progress=not args.no_progress,
        )
    except KeyboardInterrupt:
        print("tamp-chairs: interrupted; results so far are in " + str(out), file=sys.stderr)
        return 130
    print(markdown_table(result.rows))
    from tamp_chairs.experiments.execution import execution_table

    executed = execution_table(result.records)
    if executed:
        print(executed)
    print(
        f"{result.ran} trials run, {result.skipped} skipped, {len(result.errors)} errors "
        f"in {result.wall_s:.0f} s -> {out}"
    )
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.name == "planning":
        from tamp_chairs import planning_bench
        from tamp_chairs.solve import load_config

        config = load_config(args.config) if args.config else None
        planning_bench.run(json_out=args.json, config=config)
        return 0
    from tamp_chairs.wholebody import bench

    bench.run(json_out=args.json)
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from tamp_chairs.export import export_rosbag
    from tamp_chairs.plan import load_plan_and_domain

    domain, plan = load_plan_and_domain(args.plan)  # a bad plan: exit 2, nothing written
    bag = export_rosbag(domain, plan, args.rosbag, domain.robot.model(), storage=args.storage)
    total = sum(bag.counts.values())
    print(f"wrote {bag.path} ({bag.storage}): {total} messages on {len(bag.counts)} topics")
    return 0


def _cmd_robot(args: argparse.Namespace) -> int:
    from tamp_chairs.robot import write_urdf

    path = write_urdf(args.urdf, args.robot)
    print(f"wrote {path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI with ``argv`` (default: ``sys.argv[1:]``); returns the exit status."""
    try:
        args = _parser().parse_args(argv)
    except KeyboardInterrupt:
        return 130
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    commands = {
        "solve": _cmd_solve,
        "execute": _cmd_solve,
        "validate": _cmd_validate,
        "plugins": _cmd_plugins,
        "bench": _cmd_bench,
        "experiment": _cmd_experiment,
        "verify": _cmd_verify,
        "view": _cmd_view,
        "robot": _cmd_robot,
        "export": _cmd_export,
    }
    keep_freed_memory()  # (large arrays come and go all the time: see tamp_chairs.memory)
    previous = _sigterm_as_interrupt()
    try:
        return commands[args.command](args)
    except InputError as exc:
        print(f"tamp-chairs: error: {_flat(str(exc))}", file=sys.stderr)
        return 2
    except TampChairsError as exc:
        print(f"tamp-chairs: error: {_flat(str(exc))}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("tamp-chairs: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # e.g. a full disk while writing the outputs
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"tamp-chairs: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug: one line, the traceback with -v
        if args.verbose:
            traceback.print_exc()
        print(
            f"tamp-chairs: internal error: {type(exc).__name__}: {_flat(str(exc))} "
            "(a bug; -v shows the traceback)",
            file=sys.stderr,
        )
        return 3
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _flat(message: str) -> str:
    """``message`` on one line."""
    return " ".join(message.split())


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def _sigterm_as_interrupt() -> typing.Any:
    """Make SIGTERM stop the command like Ctrl-C (outputs marked, servers stopped); returns
    the previous handler (``None`` off the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _raise_interrupt)


if __name__ == "__main__":
    sys.exit(main())
