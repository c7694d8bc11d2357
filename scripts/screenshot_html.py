"""Screenshots of a plan.html at given animation times, in headless Chromium (offline).

    python scripts/screenshot_html.py runs/school-seed0/plan.html 100 300 --out shots/

Writes ``<out>/<stem>_t<TIME>.png`` for each time [s] and prints their paths.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository: tests.support

from tests.support.browser import HeadlessChromium


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("html", type=Path)
    parser.add_argument("times", type=float, nargs="+", help="animation times [s]")
    parser.add_argument("--out", type=Path, default=Path("."))
    parser.add_argument("--size", default="1280x800", help="viewport WIDTHxHEIGHT [px]")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO)
    width, height = (int(v) for v in args.size.split("x"))
    args.out.mkdir(parents=True, exist_ok=True)
    with HeadlessChromium() as browser:
        for t in args.times:
            page = browser.open(
                f"{args.html.resolve().as_uri()}#t={t:g}",
                width=width,
                height=height,
                ready="document.body.dataset.tampReady === '1'",
            )
            path = args.out / f"{args.html.stem}_t{t:g}.png"
            page.screenshot(path)
            print(path)


if __name__ == "__main__":
    main()
