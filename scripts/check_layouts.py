"""Solve the three paper layouts for seeds 0-4 (no verification) and print a table.

Usage: python scripts/check_layouts.py [--planner hybrid] [--seeds 5]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from tamp_chairs.solve import solve

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--planner", default="hybrid")
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    print(
        "| layout | seed | arranged | max pos err [m] | max yaw err [deg] | fallbacks | time [s] |"
    )
    print("|---|---|---|---|---|---|---|")
    for layout in ("school", "face_to_face", "u_shape"):
        for seed in range(args.seeds):
            t0 = time.perf_counter()
            r = solve(ROOT / "domains" / f"{layout}.yaml", seed=seed, planner=args.planner)
            chairs = r.report["chairs"]
            print(
                f"| {layout} | {seed} | {r.report['chairs_arranged']}/{len(chairs)} | "
                f"{max(c['position_error_m'] for c in chairs):.4f} | "
                f"{math.degrees(max(c['yaw_error_rad'] for c in chairs)):.2f} | "
                f"{sum(c['fallbacks'] for c in chairs)} | {time.perf_counter() - t0:.1f} |"
            )


if __name__ == "__main__":
    main()
