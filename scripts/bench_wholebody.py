#!/usr/bin/env python
"""Whole-body QP benchmark (issue 3): ``python scripts/bench_wholebody.py [--json]``.

A thin wrapper of :func:`tamp_chairs.wholebody.bench.main` (also ``tamp-chairs bench wholebody``).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tamp_chairs.wholebody.bench import main

if __name__ == "__main__":
    raise SystemExit(main())
