"""How long the routing solve takes (the OR-Tools search alone, not the cost model and not
motion refinement) on generated rooms of many chairs.

    python scripts/bench_routing.py --chairs 8 16 32 48

One line per room, then one JSON object: per chair count the solve time [s] (``solve_s``),
the cost-model build time [s] (``costs_s``), the predicted robot time of the routing order and
of the nearest-first order [s], and ``solve_s_max``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from routing_rooms import generated, problem_of

from tamp_chairs.domain import Domain
from tamp_chairs.sequencer.routing import RoutingOptions
from tamp_chairs.sequencer.routing_model import nearest_first, solve_order


def assign_time(domain: Domain, slot_candidates: int) -> float:
    """The wall time [s] of the OR-Tools solve of the assign stage (slots chosen with the
    order) with ``slot_candidates`` slots per chair."""
    from tamp_chairs import registry
    from tamp_chairs.motion import MotionLayer

    planner = registry.create("planner", "lattice", {})
    scorer = registry.create("posture_scorer", "paper", {})
    motion = MotionLayer(domain, domain.robot.body(), planner, scorer)
    seq = registry.create("sequencer", "routing", {"slot_candidates": slot_candidates})
    seq.assign(domain, motion)
    solution = seq.assignment_solution
    return math.nan if solution is None else float(solution.solve_s)


def main() -> None:
    """Run the benchmark and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chairs", type=int, nargs="+", default=[8, 16, 32, 48])
    ap.add_argument("--kind", default="school")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--slot-candidates",
        type=int,
        default=1,
        help="also time the slots chosen with the order (the assign stage) with this many "
        "candidate slots per chair",
    )
    args = ap.parse_args()
    out: dict[str, dict[str, float]] = {}
    for n in args.chairs:
        domain = generated(args.kind, n, args.seed)
        t0 = time.perf_counter()
        problem = problem_of(domain)
        costs_s = time.perf_counter() - t0
        solution = solve_order(problem, RoutingOptions().solver)
        near = sum(problem.cost(nearest_first(problem)))
        if args.slot_candidates > 1:
            assign_s = assign_time(domain, args.slot_candidates)
        out[str(n)] = {
            **({"assign_solve_s": round(assign_s, 4)} if args.slot_candidates > 1 else {}),
            "solve_s": round(solution.solve_s, 4),
            "costs_s": round(costs_s, 3),
            "routing_cost_s": round(solution.cost_s, 1),
            "nearest_cost_s": round(near, 1),
        }
        print(
            f"{args.kind} {n} chairs: solve {solution.solve_s:.3f} s (cost model and dependency "
            f"graph {costs_s:.2f} s), predicted {solution.cost_s:.1f} s against nearest-first "
            f"{near:.1f} s, {len(problem.precedence)} precedence pairs",
            flush=True,
        )
    summary = {"rooms": out, "solve_s_max": max(v["solve_s"] for v in out.values())}
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
