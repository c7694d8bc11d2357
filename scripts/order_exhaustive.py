"""How near the routing order is to the best order under the same cost model.

For each paper room (three layouts x the given seeds, 8 chairs each) the routing problem that
the ``routing`` sequencer solves first (each chair into its assigned slot, the dependency
graph's precedence, robot times from the cost-to-go fields) is solved by OR-Tools with the
sequencer's default options and by exhaustive search over every order that respects the
precedence (depth first, cut where the partial cost already exceeds the best).  It prints one
line per room and, last, one JSON object: ``ratio_max`` and ``ratio_median`` (routing cost /
best cost, whole robot time), ``travel_ratio_max`` (the same on the order-dependent part only,
the empty travel), ``within_5pct`` (rooms within 5 %), ``rooms``, and the nearest-first order's
``nearest_ratio_median``.  With ``--slot-candidates N`` (N >= 2) it also chooses the slots
with the order (the sequencer's assign stage) and reports the first routing solve's robot time
with those slots over that with the auto assignment (``joint_ratio_*``, ``joint_moved``: chairs
given another slot).  ``floor_ratio_median`` bounds what any order can give: the robot time
with no empty travel at all (only the carries and the handling) over the nearest-first order's.

    python scripts/order_exhaustive.py --seeds 0 1 2 3 4 --slot-candidates 3
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from routing_rooms import LAYOUTS, motion_of, paper_room, problem_of

from tamp_chairs.sequencer.routing import RoutingOptions, RoutingSequencer, room_problem
from tamp_chairs.sequencer.routing_model import (
    OrderProblem,
    nearest_first,
    solve_order,
)


def best_order(problem: OrderProblem) -> tuple[float, list[int]]:
    """The least total robot time [s] over every feasible order of ``problem``'s jobs (one
    job per chair) and that order."""
    m = len(problem.jobs)
    chairs = [j.chair for j in problem.jobs]
    preds = {
        k: {chairs.index(a) for a, b in problem.precedence if b == chairs[k]} for k in range(m)
    }
    best: list[float | list[int]] = [float("inf"), []]

    def dfs(order: list[int], done: set[int], cost: float) -> None:
        if cost >= float(best[0]):  # type: ignore[arg-type]
            return
        if len(order) == m:
            best[0], best[1] = cost, list(order)
            return
        prev = order[-1] if order else None
        for k in range(m):
            if k in done or not preds[k] <= done:
                continue
            if prev is None and chairs[k] in problem.not_first:
                continue
            order.append(k)
            done.add(k)
            dfs(order, done, cost + problem.arc_s(prev, k))
            order.pop()
            done.remove(k)

    dfs([], set(), 0.0)
    return float(best[0]), list(best[1])  # type: ignore[arg-type]


def main() -> None:
    """Run the comparison and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(5)))
    ap.add_argument("--layouts", nargs="+", default=list(LAYOUTS))
    ap.add_argument("--slot-candidates", type=int, default=1)
    args = ap.parse_args()
    ratios, travel_ratios, nearest, joint, moved = [], [], [], [], 0
    floors: list[float] = []
    fixed_total = 0.0
    for layout in args.layouts:
        for seed in args.seeds:
            domain = paper_room(layout, seed)
            motion = motion_of(domain)
            problem = room_problem(domain, motion)
            fixed = float(problem.job_s.sum())
            solution = solve_order(problem, RoutingOptions().solver)
            best, _ = best_order(problem)
            near = sum(problem.cost(nearest_first(problem)))
            ratio = solution.cost_s / best
            travel = (solution.cost_s - fixed) / max(best - fixed, 1e-9)
            ratios.append(ratio)
            travel_ratios.append(travel)
            nearest.append(near / best)
            floors.append(fixed / near)
            fixed_total += fixed
            if args.slot_candidates > 1:
                seq = RoutingSequencer({"slot_candidates": args.slot_candidates})
                chosen = seq.assign(domain, motion)
                other = solve_order(problem_of(chosen), RoutingOptions().solver)
                joint.append(other.cost_s / solution.cost_s)
                moved += sum(
                    chosen.assignment[c] != domain.assignment[c] for c in chosen.assignment
                )
            print(
                f"{layout} seed {seed}: {len(problem.jobs)} chairs, "
                f"{len(problem.precedence)} precedence pairs; routing {solution.cost_s:.1f} s, "
                f"best {best:.1f} s, nearest-first {near:.1f} s; ratio {ratio:.4f} "
                f"(empty travel {travel:.4f}); solve {solution.solve_s * 1e3:.0f} ms",
                flush=True,
            )
    print(
        json.dumps(
            {
                "rooms": len(ratios),
                "ratio_max": round(max(ratios), 4),
                "ratio_median": round(statistics.median(ratios), 4),
                "travel_ratio_max": round(max(travel_ratios), 4),
                "travel_ratio_median": round(statistics.median(travel_ratios), 4),
                "within_5pct": sum(r <= 1.05 for r in ratios),
                "nearest_ratio_median": round(statistics.median(nearest), 4),
                "floor_ratio_median": round(statistics.median(floors), 4),
                "floor_ratio_min": round(min(floors), 4),
                **(
                    {
                        "joint_ratio_min": round(min(joint), 4),
                        "joint_ratio_median": round(statistics.median(joint), 4),
                        "joint_ratio_max": round(max(joint), 4),
                        "joint_moved": moved,
                    }
                    if joint
                    else {}
                ),
            }
        )
    )


if __name__ == "__main__":
    main()
