"""How the physics of a side push converges with PhysX's position iterations: the chair of
``tests/data/rooms/side_push_open.yaml`` pushed sideways by each side-push stance, verified at
several ``side_push_solver_iterations``.

    python scripts/side_push_convergence.py                      # 0.1 m; 4 16 32 48 64
    python scripts/side_push_convergence.py --distance 0.4 --iterations 4 32

Each row: stance, pushed distance [m], iterations, then the chair's motion in its own start
frame: sideways [m] (the push), forward [m] and turn [deg] (both 0 for an ideal push), and its
largest tilt [deg].  The last line is one JSON object: per iteration count, the largest
forward drift [m] and turn [deg] over the stances.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from tamp_chairs.domain import load_domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import Plan
from tamp_chairs.planning import SimilarityPlanner
from tamp_chairs.posture import PaperScorer
from tamp_chairs.sequencer.reposition import reposition_step
from tamp_chairs.sequencer.writer import PlanWriter
from tamp_chairs.verify import VerifyOptions, verify_plan
from tamp_chairs.wholebody import CasadiQP

ROOM = Path(__file__).resolve().parents[1] / "tests" / "data" / "rooms" / "side_push_open.yaml"


def main() -> None:
    """Plan one side push per stance, verify it at each iteration count, print the rows."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--distance", type=float, default=0.1, help="pushed distance [m]")
    ap.add_argument("--iterations", type=int, nargs="+", default=[4, 16, 32, 48, 64])
    args = ap.parse_args()
    d = load_domain(ROOM)
    m = MotionLayer(
        d, d.robot.body(), SimilarityPlanner(), PaperScorer(), None, CasadiQP(robot=d.robot.model())
    )
    start = d.chairs[0].pose
    worst: dict[int, list[float]] = {n: [0.0, 0.0] for n in args.iterations}
    for stance in [s for s in m.posture.stances if s.kind == "side_push"]:
        grasp = m.grasps.reposition_grasp(stance)
        if not grasp.reachable or grasp.joints is None:
            raise SystemExit(f"{stance.label}: the hand does not reach the backrest")
        approach = m.paths.plan(d.robot.start, start @ stance.base_in_chair)
        end = stance.chair_after(start, args.distance)
        with m.room.lifted("c0"):
            move = m.paths.push(m.bodies.held("c0", grasp, margin=0.0), start, end)
        if not approach or not move:
            raise SystemExit(f"{stance.label}: no approach or no straight push")
        step = reposition_step(stance, grasp, approach.path, move.path, stance.label, args.distance)
        plan = Plan(d.name, 0, "similarity", {"c0": start.as_list()})
        PlanWriter(m, 1.0).write_reposition(step, "c0", m.builder(plan, d.robot.start))
        for n in args.iterations:
            v = verify_plan(d, plan, VerifyOptions(side_push_solver_iterations=n)).chairs["c0"]
            moved = Pose2(*v.final_pose).relative_to(start)
            turn = math.degrees(abs(moved.yaw))
            worst[n] = [max(worst[n][0], abs(moved.x)), max(worst[n][1], turn)]
            print(
                f"{stance.label} {args.distance:.2f} {n:3d} sideways={abs(moved.y):.3f} "
                f"forward={moved.x:+.3f} turn={math.degrees(moved.yaw):+.2f} "
                f"tilt={math.degrees(v.max_tilt_rad):.2f}",
                flush=True,
            )
    print(
        json.dumps(
            {
                str(n): {"forward_m_max": round(f, 4), "turn_deg_max": round(t, 2)}
                for n, (f, t) in worst.items()
            }
        )
    )


if __name__ == "__main__":
    main()
