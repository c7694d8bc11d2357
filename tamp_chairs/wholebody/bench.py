"""Benchmark of the whole-body QP: ``tamp-chairs bench wholebody``.

The paper's run (500 QP iterations from the reset posture to the two-arm grasp target) timed
with the default solver, the same 500 iterations with CasADi's ipopt as a reference, and the
final errors of each grasp mode's target and of the one-arm push on the backrest.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from tamp_chairs.robot import AeroRobot, GraspMode, load_robot
from tamp_chairs.wholebody.base import ARMS, ARMS_WAIST_LIFT
from tamp_chairs.wholebody.casadi_qp import CasadiQP, QPOptions

__all__ = ["GOALS", "main", "measure", "run"]

#: the goals of issue 3: µs per iteration, s per 500 iterations, speed-up over ipopt, errors
GOALS: dict[str, float] = {
    "us_per_iter": 60.0,
    "loop500_s": 0.050,
    "speedup": 30.0,
    "pos_err_m": 0.5e-3,
    "rot_err_rad": math.radians(0.1),
}


def _targets(robot: AeroRobot) -> list[tuple[str, Any, tuple[str, ...]]]:
    """(label, hand targets, joint groups): each mode's grasp (arms only) and the one-arm push
    0.10 m forward from the backrest's rear face (arms, waist and lift)."""
    out: list[tuple[str, Any, tuple[str, ...]]] = []
    for mode in GraspMode:
        out.append((f"grasp {mode.value}", robot.grasp_targets(mode), ARMS))
    for mode in (GraspMode.RIGHT, GraspMode.LEFT):
        out.append(
            (f"stow push {mode.value} 0.10 m", robot.push_targets(mode, 0.10), ARMS_WAIST_LIFT)
        )
    return out


def measure(
    solver: str = "daqp", reference: str = "ipopt", iterations: int = 500
) -> dict[str, Any]:
    """Run the benchmark and return its numbers (no printing).

    Keys: ``us_per_iter`` (median µs of one iteration: Jacobian, bounds and QP solve),
    ``ref_us_per_iter`` (the same with ``reference``), ``speedup``, ``loop500_s`` (wall time of
    the whole ``iterations``-iteration solve [s]), ``pos_err_m`` and ``rot_err_rad`` (the largest
    final errors over the 500-iteration run and every grasp and push target), ``ref_agree_m`` (final
    hand distance between the two solvers [m]) and ``targets`` (one summary per target).
    """
    robot = load_robot()
    q0 = robot.reset_configuration()
    targets = robot.grasp_targets("two_arm")
    fixed = QPOptions(solver=solver, max_iterations=iterations, stop_at_tolerance=False)
    qp = CasadiQP(robot=robot, options=fixed)
    qp.solve(q0, targets, ARMS)  # builds the QP once
    t = time.perf_counter()
    run500 = qp.solve(q0, targets, ARMS)
    loop_s = time.perf_counter() - t
    us = float(np.median(qp.last_iteration_times) * 1e6)

    ref = CasadiQP(
        robot=robot,
        options=QPOptions(solver=reference, max_iterations=iterations, stop_at_tolerance=False),
    )
    ref.solve(q0, targets, ARMS)
    t = time.perf_counter()
    ref500 = ref.solve(q0, targets, ARMS)
    ref_loop_s = time.perf_counter() - t
    ref_us = float(np.median(ref.last_iteration_times) * 1e6)
    hands_a, hands_b = robot.hand_poses(run500.q), robot.hand_poses(ref500.q)
    agree = max(
        float(np.linalg.norm(hands_a[s].translation - hands_b[s].translation)) for s in targets
    )

    default = CasadiQP(robot=robot, options=QPOptions(solver=solver))
    summaries: list[dict[str, Any]] = []
    pos, rot = run500.pos_err_m, run500.rot_err_rad
    for label, tgt, groups in _targets(robot):
        res = default.solve(q0, tgt, groups)
        summaries.append({"target": label, "groups": list(groups), **res.to_dict()})
        pos, rot = max(pos, res.pos_err_m), max(rot, res.rot_err_rad)
    return {
        "us_per_iter": us,
        "ref_us_per_iter": ref_us,
        "speedup": ref_us / us,
        "loop500_s": loop_s,
        "ref_loop500_s": ref_loop_s,
        "pos_err_m": pos,
        "rot_err_rad": rot,
        "ref_agree_m": agree,
        "iterations": run500.iterations,
        "solver": solver,
        "reference": reference,
        "targets": summaries,
        "all_reached": all(s["status"] == "success" for s in summaries),
        "machine": f"{platform.machine()} {platform.python_implementation()} "
        f"{platform.python_version()}",
    }


def _goal_lines(r: dict[str, Any]) -> list[str]:
    checks = [
        (
            "QP iteration (Jacobian + solve), median",
            f"{r['us_per_iter']:.1f} µs",
            r["us_per_iter"] < GOALS["us_per_iter"],
            f"< {GOALS['us_per_iter']:.0f} µs",
        ),
        (
            "500 iterations",
            f"{r['loop500_s'] * 1e3:.1f} ms",
            r["loop500_s"] < GOALS["loop500_s"],
            f"< {GOALS['loop500_s'] * 1e3:.0f} ms",
        ),
        (
            f"speed-up over {r['reference']}",
            f"{r['speedup']:.0f}x",
            r["speedup"] >= GOALS["speedup"],
            f">= {GOALS['speedup']:.0f}x",
        ),
        (
            "final position error (worst)",
            f"{r['pos_err_m'] * 1e3:.4f} mm",
            r["pos_err_m"] < GOALS["pos_err_m"],
            "< 0.5 mm",
        ),
        (
            "final rotation error (worst)",
            f"{math.degrees(r['rot_err_rad']):.4f} deg",
            r["rot_err_rad"] < GOALS["rot_err_rad"],
            "< 0.1 deg",
        ),
    ]
    return [
        f"  {'ok  ' if ok else 'MISS'} {name:<42} {value:>12}   (goal {goal})"
        for name, value, ok, goal in checks
    ]


def run(json_out: bool = False, solver: str = "daqp", reference: str = "ipopt") -> dict[str, Any]:
    """Run the benchmark and print its report; with ``json_out`` the last line printed is a
    JSON object with (at least) us_per_iter, ref_us_per_iter, loop500_s, pos_err_m and
    rot_err_rad.  Returns the numbers (see :func:`measure`)."""
    r = measure(solver, reference)
    print(f"whole-body QP benchmark ({r['machine']})")
    print(
        f"  {r['iterations']} iterations, reset posture -> two-arm grasp, arms only, "
        f"solver {r['solver']}"
    )
    print(
        f"  {r['solver']}: {r['us_per_iter']:.1f} µs/iteration (median), "
        f"{r['loop500_s'] * 1e3:.1f} ms for the run"
    )
    print(
        f"  {r['reference']}: {r['ref_us_per_iter']:.1f} µs/iteration (median), "
        f"{r['ref_loop500_s'] * 1e3:.1f} ms for the run; final hands agree within "
        f"{r['ref_agree_m'] * 1e3:.4f} mm"
    )
    print("  planner targets from the reset posture (default options):")
    for s in r["targets"]:
        print(
            f"    {s['target']:<24} {s['status']:<15} {s['iterations']:>4} it  "
            f"{s['pos_err_m'] * 1e3:.4f} mm  {math.degrees(s['rot_err_rad']):.4f} deg  "
            f"{s['time_s'] * 1e3:.1f} ms"
        )
    print("goals:")
    for line in _goal_lines(r):
        print(line)
    if json_out:
        print(json.dumps(r))
    return r


def main(argv: Sequence[str] | None = None) -> int:
    """Command line of ``scripts/bench_wholebody.py``: ``[--json] [--solver NAME]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    parser.add_argument("--solver", default="daqp", help="CasADi QP solver (default daqp)")
    args = parser.parse_args(argv)
    run(json_out=args.json, solver=args.solver)
    return 0
