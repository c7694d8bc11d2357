"""Run an experiment grid: the same as ``tamp-chairs experiment`` (every option of it), for a
checkout without the console script on the PATH.

Usage: python scripts/run_experiment.py CONFIG.yaml [--executor local|ray] [--workers N]
                                        [--address ADDR] [--out DIR] [--resume] [--no-progress]
                                        [--summary-only]
"""

from __future__ import annotations

import sys

from tamp_chairs.cli import main

if __name__ == "__main__":
    sys.exit(main(["experiment", *sys.argv[1:]]))
