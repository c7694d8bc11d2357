"""Run an experiment grid (the Python API behind ``tamp-chairs experiment``).

Usage: python scripts/run_experiment.py CONFIG.yaml [--executor local|ray] [--workers N]
                                        [--address ADDR] [--out DIR] [--resume] [--no-progress]
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from tamp_chairs.errors import InputError
from tamp_chairs.experiments import load_experiment, markdown_table, run_experiment


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("config")
    ap.add_argument("--executor", default="local", choices=["local", "ray"])
    ap.add_argument("--workers", type=int)
    ap.add_argument("--address")
    ap.add_argument("--out")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        config = load_experiment(args.config)
        out = Path(args.out) if args.out else Path("runs") / f"experiment-{config.name}"
        result = run_experiment(
            config,
            out,
            executor=args.executor,
            workers=args.workers,
            address=args.address,
            resume=args.resume,
            progress=not args.no_progress,
        )
    except InputError as exc:
        print(f"error: {exc.one_line()}", file=sys.stderr)
        return 2
    print(markdown_table(result.rows))
    print(
        f"{result.ran} trials run, {result.skipped} skipped, {len(result.errors)} errors, "
        f"{result.wall_s:.0f} s; wrote {', '.join(str(f) for f in result.files)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
