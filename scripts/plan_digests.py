"""Print a digest of the plan of every paper room (three layouts x seeds), to check that a
refactor keeps the plans: same seed, same plan.

    python scripts/plan_digests.py --seeds 0 1 2 3 4 > before.txt
    ... change the code ...
    python scripts/plan_digests.py --seeds 0 1 2 3 4 > after.txt && diff before.txt after.txt

or, with ``--root``, the code of another checkout (a worktree of the commit before).  The
domain is named by its path relative to the checkout, as plan.json records it, so that two
checkouts of one plan give the same digest.
Each room is solved in a fresh process (OMPL seeds its RNG once per process, so solves in one
process would depend on their order). Each line: layout, seed, sha256 of plan.json (its first 16
hex digits), the number of OMPL fallbacks, the chairs arranged of all, how many planner calls a
safety cap in seconds stopped (``caps``, from the planners' warnings), the planning time [s] and
how many ``pull``, ``side_push`` and ``park`` actions the plan has, then the plan's robot time [s]
and base path [m]. The planners' limits are
counted in iterations, so a plan changes without a code change only where ``caps`` is not 0 (a
very slow or overloaded machine).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Solve each room and print its digest line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--layouts", nargs="+", default=["school", "face_to_face", "u_shape"])
    ap.add_argument(
        "--root", type=Path, default=ROOT, help="the checkout whose code and domains are solved"
    )
    args = ap.parse_args()
    root = args.root.resolve()
    for layout in args.layouts:
        for seed in args.seeds:
            with tempfile.TemporaryDirectory() as tmp:
                # a path relative to the checkout: plan.json names its domain file, and two
                # checkouts must give the same bytes for the same plan
                domain = f"domains/{layout}.yaml"
                cmd = ["solve", domain, "--seed", str(seed), "--out", tmp, "--no-verify"]
                proc = subprocess.run(
                    [sys.executable, "-m", "tamp_chairs.cli", *cmd, "--no-html"],
                    cwd=root,
                    env={**os.environ, "PYTHONPATH": str(root)},
                    check=False,
                    capture_output=True,
                    text=True,
                )
                if not (Path(tmp) / "report.json").exists():
                    why = (proc.stderr.strip().splitlines() or ["no output"])[-1]
                    print(f"{layout} {seed} no plan (exit {proc.returncode}): {why}", flush=True)
                    continue
                digest = hashlib.sha256((Path(tmp) / "plan.json").read_bytes()).hexdigest()[:16]
                report = json.loads((Path(tmp) / "report.json").read_text())
                actions = json.loads((Path(tmp) / "plan.json").read_text())["actions"]
            moves = " ".join(
                f"{kind}={sum(a['type'] == kind for a in actions)}"
                for kind in ("pull", "side_push", "park")
            )
            fallbacks = sum(c["fallbacks"] for c in report["chairs"])
            arranged = f"{report['chairs_arranged']}/{report['chairs_total']}"
            caps = proc.stderr.count("stopped by a cap in seconds")
            plan_s = report["timings"]["plan"]
            robot_s, path_m = report["plan_duration_s"], report["base_path_length_m"]
            robot = f"robot_s={robot_s:.1f} path_m={path_m:.1f}"
            print(
                f"{layout} {seed} {digest} fallbacks={fallbacks} arranged={arranged} caps={caps} "
                f"plan_s={plan_s:.1f} {moves} {robot}",
                flush=True,
            )


if __name__ == "__main__":
    main()
