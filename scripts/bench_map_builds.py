"""Time the configuration-space map builds of a solve: the first ``--maps`` maps that solving a
room builds (full maps and refinement windows, as they come), each built again alone.

    python scripts/bench_map_builds.py ROOM.yaml --seed 2 --maps 24
    python scripts/bench_map_builds.py ROOM.yaml --root CHECKOUT   # the code of another checkout

The solve is stopped once it has built ``--maps`` maps; each of them is then built again from
the same world, body and lattice ``--repeats`` times, and the least time of each is summed.
Run it alternately with ``--root`` on a worktree of another commit to compare two commits on
a machine whose speed changes from hour to hour.  The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


class _Enough(Exception):
    """Raised inside the solve once the maps wanted are built."""


def main() -> None:
    """Parse the arguments, solve until the maps are built, time them; print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("room", type=Path, help="domain YAML file")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--maps", type=int, default=24, help="how many maps to time")
    ap.add_argument("--repeats", type=int, default=1, help="builds of each map (least kept)")
    ap.add_argument("--root", type=Path, default=ROOT, help="the checkout whose code is timed")
    args = ap.parse_args()
    root = str(args.root.resolve())
    sys.path.insert(0, root)
    import tamp_chairs
    from tamp_chairs.cspace import map as cspace_map
    from tamp_chairs.solve import solve

    if not str(tamp_chairs.__file__).startswith(root):
        sys.exit(f"bench_map_builds: tamp_chairs comes from {tamp_chairs.__file__}, not {root}")
    caught: list[tuple[Any, Any, Any]] = []
    build = cspace_map.CSpaceMap.__init__

    def recording(self: Any, world: Any, body: Any, lattice: Any, **room: Any) -> None:
        build(self, world, body, lattice, **room)  # (timed below without a room map to read)
        caught.append((world, body, lattice))
        if len(caught) >= args.maps:
            raise _Enough

    cspace_map.CSpaceMap.__init__ = recording  # type: ignore[method-assign,assignment]
    try:
        solve(args.room, seed=args.seed, topview=False)
    except _Enough:
        pass
    finally:
        cspace_map.CSpaceMap.__init__ = build  # type: ignore[method-assign]
    total = 0.0
    for world, body, lattice in caught:
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            cspace_map.CSpaceMap(world, body, lattice)
            times.append(time.perf_counter() - t0)
        total += min(times)
    print(json.dumps({"root": root, "maps": len(caught), "build_s": round(total, 3)}))


if __name__ == "__main__":
    main()
