"""Where a physics check's wall time goes: the PhysX step against the Python around it.

    python scripts/playback_split.py runs/school-seed0/plan.json             # the plain check
    python scripts/playback_split.py runs/school-seed0/plan.json --closed-loop \\
        --disturbances configs/disturbances/realistic.yaml --disturbance-seed 0

Every ``scene.step`` is timed; the rest of the playback's wall time is the Python around it
(drives, contacts, tracking, the feedback and, closed loop, the replans).  The ratio of the two
holds better than either from one run to the next on a machine whose speed varies; compare two
versions of the code side by side, on one machine.  The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time

from tamp_chairs.execute import ExecutionRequest, execute_plan
from tamp_chairs.plan import load_plan_and_domain
from tamp_chairs.verify import VerifyOptions, verify_plan
from tamp_chairs.verify.backend import sapien
from tamp_chairs.verify.disturbances import DisturbanceOptions, load_disturbances


def main() -> None:
    """Run the check named by the arguments with its steps timed; print the split."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plan", help="a plan.json written by tamp-chairs solve")
    ap.add_argument("--closed-loop", action="store_true", help="execute closed loop")
    ap.add_argument("--disturbances", help="disturbances YAML (closed loop)")
    ap.add_argument("--disturbance-seed", type=int, default=0)
    args = ap.parse_args()
    domain, plan = load_plan_and_domain(args.plan)
    stepped = [0.0]
    original = sapien.Scene.step

    def step(scene: sapien.Scene) -> None:
        t0 = time.perf_counter()
        original(scene)
        stepped[0] += time.perf_counter() - t0

    sapien.Scene.step = step
    try:
        if args.closed_loop:
            dist = (
                load_disturbances(args.disturbances) if args.disturbances else DisturbanceOptions()
            )
            request = ExecutionRequest(disturbances=dist, seed=args.disturbance_seed)
            v = execute_plan(domain, plan, request)
        else:
            v = verify_plan(domain, plan, VerifyOptions())
    finally:
        sapien.Scene.step = original
    physx = stepped[0]
    python = v.wall_time_s - physx
    replan = (v.execution or {}).get("replan_time_s", 0.0) if args.closed_loop else 0.0
    print(
        f"{v.sim_time_s:.1f} s simulated in {v.wall_time_s:.2f} s ({v.real_time_factor:.1f}x): "
        f"PhysX step {physx:.2f} s, Python {python:.2f} s ({python / physx:.2f} of PhysX; "
        f"replans {replan:.2f} s)"
    )
    figures = {
        "sim_s": round(v.sim_time_s, 2),
        "wall_s": round(v.wall_time_s, 3),
        "physx_s": round(physx, 3),
        "python_s": round(python, 3),
        "replan_s": round(float(replan), 3),
        "python_per_physx": round(python / physx, 3),
        "rtf": round(v.real_time_factor, 2),
        "success": v.success,
    }
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
