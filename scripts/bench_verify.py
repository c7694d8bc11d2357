"""Benchmark and results of the physics verification.

    python scripts/bench_verify.py                 # school room, seed 0: simulated s per wall s
    python scripts/bench_verify.py --all           # school, face_to_face, u_shape x seeds 0-4
    python scripts/bench_verify.py --all --seeds 0 1 --out runs/verify_table.json
    python scripts/bench_verify.py --all --seeds $(seq 0 19) --workers 2   # the 60 paper rooms
    python scripts/bench_verify.py --all --seeds 0 1 --sequencer routing  # another sequencer

Each trial solves with ``solve(domain, seed=s)`` and the default config (no verification),
then verifies the plan in SAPIEN and prints one row per trial (each trial in a fresh process,
so that OMPL's per-process seed gives the plan of ``tamp-chairs solve``), then a summary line.
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

from tamp_chairs.solve import SolveConfig, solve
from tamp_chairs.verify import VerifyOptions, verify_plan

ROOT = Path(__file__).resolve().parents[1]
LAYOUTS = ("school", "face_to_face", "u_shape")


def trial(
    layout: str, seed: int, options: VerifyOptions, sequencer: str | None = None
) -> dict[str, Any]:
    """Solve (with ``sequencer``, default: the default config's) and verify one (layout,
    seed); the row of the results table."""
    t0 = time.perf_counter()
    config = None if sequencer is None else SolveConfig(sequencer=sequencer)
    result = solve(ROOT / "domains" / f"{layout}.yaml", seed=seed, topview=False, config=config)
    plan_s = time.perf_counter() - t0
    from tamp_chairs.domain import load_domain

    domain = load_domain(ROOT / "domains" / f"{layout}.yaml", seed=seed)
    if result.plan.assignment is not None:  # the sequencer chose the slots
        domain = replace(domain, assignment=result.plan.assignment)
    v = verify_plan(domain, result.plan, options)
    chairs = v.chairs.values()
    return {
        "layout": layout,
        "seed": seed,
        "planned": f"{result.report['chairs_arranged']}/{result.report['chairs_total']}",
        "verified": v.success,
        "chairs_ok": sum(c.success for c in chairs),
        "chairs": len(v.chairs),
        "collisions": len(v.robot_collisions)
        + sum(len([x for x in c.collisions if "robot" not in x.bodies]) for c in chairs),
        "max_pos_err_m": round(max(c.position_error_m for c in chairs), 4),
        "max_yaw_err_deg": round(max(c.yaw_error_rad for c in chairs) * 57.29578, 2),
        "tipped": sum(c.tipped for c in chairs),
        "sim_s": round(v.sim_time_s, 1),
        "wall_s": round(v.wall_time_s, 2),
        "rtf": round(v.real_time_factor, 1),
        "plan_wall_s": round(plan_s, 1),
        "plan_duration_s": result.report["plan_duration_s"],
        "failures": v.failures(),
        "robot_collisions": [c.to_json() for c in v.robot_collisions],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--all", action="store_true", help="every layout x seeds")
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4])
    ap.add_argument("--layouts", nargs="*", default=list(LAYOUTS))
    ap.add_argument("--out", type=Path, help="write the rows as JSON")
    ap.add_argument("--workers", type=int, default=1, help="trials in parallel")
    ap.add_argument("--sequencer", help="sequencer plugin (default: the default config's)")
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    options = VerifyOptions()
    trials = [(lay, s) for lay in args.layouts for s in args.seeds] if args.all else [("school", 0)]
    rows = []
    print(
        f"{'layout':13} {'seed':>4} {'planned':>7} {'verified':>8} {'ok':>5} {'coll':>4} "
        f"{'pos_err':>7} {'yaw_deg':>7} {'sim_s':>6} {'wall_s':>6} {'sim s/wall s':>12}"
    )
    with ProcessPoolExecutor(args.workers, max_tasks_per_child=1) as pool:
        futures = [
            pool.submit(trial, layout, seed, options, args.sequencer) for layout, seed in trials
        ]
        for (layout, seed), future in zip(trials, futures, strict=True):
            row = future.result()
            rows.append(row)
            print(
                f"{layout:13} {seed:>4} {row['planned']:>7} {row['verified']!s:>8} "
                f"{row['chairs_ok']}/{row['chairs']:<3} {row['collisions']:>4} "
                f"{row['max_pos_err_m']:>7} {row['max_yaw_err_deg']:>7} {row['sim_s']:>6} "
                f"{row['wall_s']:>6} {row['rtf']:>12}",
                flush=True,
            )
            for cid, why in row["failures"].items():
                print(f"    {cid}: {why}")
    ok = [r for r in rows if r["verified"]]
    rtf = [r["rtf"] for r in rows]
    print(
        f"{len(ok)}/{len(rows)} rooms verified, "
        f"{sum(r['chairs_ok'] for r in rows)}/{sum(r['chairs'] for r in rows)} chairs, "
        f"{sum(r['collisions'] for r in rows)} collisions, "
        f"max error {max(r['max_pos_err_m'] for r in rows):.3f} m / "
        f"{max(r['max_yaw_err_deg'] for r in rows):.1f} deg, "
        f"physics {min(rtf):.0f}-{max(rtf):.0f}x real time"
    )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
