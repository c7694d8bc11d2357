"""Write a domain's static room as a ROS occupancy map: ``map.yaml`` and a PGM beside it.

    python scripts/domain_to_map.py DOMAIN.yaml --out DIR/map.yaml [--resolution 0.05]

The walls, a map's boxes and the obstacles become occupied cells, the floor free cells, and the
space outside an outline unknown (which :mod:`tamp_chairs.domain.occupancy` reads as occupied);
tables, chairs and keep-clear regions stay in the domain that uses the map
(``room: {map: map.yaml}``).  A domain and its map give the same collision answers when its
static boxes lie on the map's grid (``tests/test_occupancy.py``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tamp_chairs.domain import load_domain
from tamp_chairs.domain.occupancy import rasterise_room, write_map
from tamp_chairs.errors import InputError


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv``, write the map; the exit status (2: a bad domain file, one line)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("domain", help="the domain file")
    p.add_argument("--out", required=True, help="the map.yaml to write (the PGM goes beside it)")
    p.add_argument("--resolution", type=float, default=0.05, help="cell size [m] (default 0.05)")
    args = p.parse_args(argv)
    if not 0 < args.resolution <= 1.0:
        p.error(f"--resolution must be in (0, 1] m, got {args.resolution}")
    try:
        domain = load_domain(args.domain)
    except InputError as exc:
        print(f"domain_to_map: error: {exc}", file=sys.stderr)
        return 2
    grid, unknown = rasterise_room(domain, args.resolution)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    image = write_map(out, grid, unknown)
    ny, nx = grid.solid.shape
    print(f"wrote {out} and {image}: {nx} x {ny} cells of {args.resolution:g} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
