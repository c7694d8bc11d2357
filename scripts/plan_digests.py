"""Print a digest of the plan of every paper room (three layouts x seeds), to check that a
refactor keeps the plans: same seed, same plan.

    python scripts/plan_digests.py --seeds 0 1 2 3 4 > before.txt
    ... change the code ...
    python scripts/plan_digests.py --seeds 0 1 2 3 4 > after.txt && diff before.txt after.txt

Each line: layout, seed, sha256 of plan.json (its first 16 hex digits), the number of OMPL
fallbacks and the planning time [s].  A plan can change without a code change where an OMPL
call ends at its time limit on a loaded machine; the fallbacks column shows where to look.
"""

from __future__ import annotations

import argparse
import hashlib
import tempfile
from pathlib import Path

from tamp_chairs.solve import solve

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Solve each room and print its digest line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--layouts", nargs="+", default=["school", "face_to_face", "u_shape"])
    args = ap.parse_args()
    for layout in args.layouts:
        for seed in args.seeds:
            with tempfile.TemporaryDirectory() as tmp:
                r = solve(
                    ROOT / "domains" / f"{layout}.yaml", seed=seed, out_dir=tmp, topview=False
                )
                digest = hashlib.sha256((Path(tmp) / "plan.json").read_bytes()).hexdigest()[:16]
            fallbacks = sum(c["fallbacks"] for c in r.report["chairs"])
            plan_s = r.report["timings"]["plan"]
            print(f"{layout} {seed} {digest} fallbacks={fallbacks} plan_s={plan_s:.1f}", flush=True)


if __name__ == "__main__":
    main()
