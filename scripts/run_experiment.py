"""Run an experiment grid (the Python API behind ``tamp-chairs experiment``).

Usage: python scripts/run_experiment.py CONFIG.yaml [--executor local|ray] [--workers N]
                                        [--address ADDR] [--out DIR] [--resume] [--no-progress]
                                        [--summary-only]
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from tamp_chairs.errors import InputError
from tamp_chairs.experiments import (
    load_experiment,
    markdown_table,
    read_results,
    run_experiment,
    write_summary,
)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("config")
    ap.add_argument("--executor", default="local", choices=["local", "ray"])
    ap.add_argument("--workers", type=int)
    ap.add_argument("--address")
    ap.add_argument("--out")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument(
        "--summary-only",
        action="store_true",
        help="run nothing: rewrite summary.md, summary.csv and the plots from results.jsonl",
    )
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        config = load_experiment(args.config)
        out = Path(args.out) if args.out else Path("runs") / f"experiment-{config.name}"
        if args.summary_only:
            ids = {t.trial_id for t in config.trials()}
            records = [r for r in read_results(out / "results.jsonl") if r["trial_id"] in ids]
            rows, files = write_summary(config, records, out)
            print(markdown_table(rows))
            print(
                f"{len(records)} of {len(ids)} trials recorded; wrote {', '.join(map(str, files))}"
            )
            return 0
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
