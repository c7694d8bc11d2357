"""plan.html in a real browser: headless Chromium (Debian's chromium, which .ci/run installs)
opens the school room's plan.html from file:// with the network off, waits for the scene,
takes screenshots at two animation times and checks that they show a scene (not blank) and
that the scene moved between them.  Also: the live viewer plays in the browser."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from tamp_chairs import load_domain, solve
from tamp_chairs.domain import Domain
from tamp_chairs.plan import Plan
from tests.conftest import DOMAINS, TINY
from tests.support.browser import HeadlessChromium, Page, find_chromium

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        find_chromium() is None,
        reason="no chromium binary on PATH (CI installs Debian's chromium package in .ci/run)",
    ),
]

READY = "document.body.dataset.tampReady === '1'"
SIZE = (1280, 800)


@pytest.fixture(scope="module")
def school_html(tmp_path_factory: pytest.TempPathFactory) -> tuple[Plan, Path]:
    """The school room solved and written to plan.html once for the module."""
    from tamp_chairs.viz import write_html

    out = tmp_path_factory.mktemp("school")
    result = solve(DOMAINS / "school.yaml", out_dir=out, topview=False)
    assert result.success
    plan = Plan.load(out / "plan.json")
    domain = load_domain(DOMAINS / "school.yaml", seed=plan.seed)
    return plan, write_html(domain, plan, out / "plan.html")


def _pixels(png: bytes) -> np.ndarray:
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def _overlay_mask(page: Page) -> np.ndarray:
    """True outside the HTML overlay and the controls button (the 3D scene only)."""
    mask = np.ones(SIZE[::-1], dtype=bool)
    for selector in ("#tamp-overlay", ".dg.main"):
        r = page.evaluate(
            f"(() => {{ const e = document.querySelector('{selector}'); if (!e) return null;"
            " const r = e.getBoundingClientRect();"
            " return [r.left, r.top, r.right, r.bottom]; })()"
        )
        if r:
            x0, y0, x1, y1 = (int(v) for v in r)
            mask[max(y0, 0) : y1 + 1, max(x0, 0) : x1 + 1] = False
    return mask


def _keep(name: str, png: bytes, tmp: Path) -> None:
    """Screenshots go to tmp, and to $TAMP_SHOTS_DIR when set (to look at them)."""
    (tmp / name).write_bytes(png)
    if os.environ.get("TAMP_SHOTS_DIR"):
        shutil.copy(tmp / name, Path(os.environ["TAMP_SHOTS_DIR"]) / name)


def test_plan_html_plays_offline_in_chromium(
    school_html: tuple[Plan, Path], tmp_path: Path
) -> None:
    plan, html = school_html
    assert html.stat().st_size < 5e6, f"plan.html is {html.stat().st_size / 1e6:.2f} MB"
    t = np.asarray(plan.trajectory.t)
    base = np.asarray(plan.trajectory.base)
    # two times a good way apart, with the robot in clearly different places
    t1, t2 = 0.3 * t[-1], 0.7 * t[-1]
    b1, b2 = (base[np.searchsorted(t, x)] for x in (t1, t2))
    assert np.hypot(*(b1[:2] - b2[:2])) > 1.0

    shots = []
    with HeadlessChromium() as browser:
        page = browser.open(
            f"{html.as_uri()}#t={t1:.2f}", width=SIZE[0], height=SIZE[1], ready=READY
        )
        assert page.evaluate("viewer.animator.actions.length") > 20
        for k, when in enumerate((t1, t2)):
            if k > 0:  # the second time through the fragment too, without reloading
                page.evaluate(f"location.hash = 't={when:.2f}'")
                page.wait_for(f"Math.abs(document.body.dataset.tampTime - {when:.2f}) < 0.01")
            assert page.evaluate("viewer.animator.time") == pytest.approx(when, abs=0.01)
            assert not page.evaluate("viewer.animator.playing")
            png = page.screenshot()
            _keep(f"school_t{k + 1}.png", png, tmp_path)
            shots.append((_pixels(png), _overlay_mask(page)))
        assert page.errors() == []
        # offline: the page asked for nothing but itself and inline data
        outside = [u for u in page.requests if not u.startswith(("file:", "data:"))]
        assert outside == []

    mask = shots[0][1] & shots[1][1]
    for img, _ in shots:
        assert img.shape == (SIZE[1], SIZE[0], 3)
        scene = img[mask]
        colours = np.unique(scene, axis=0)
        assert len(colours) > 500, f"only {len(colours)} colours: blank?"
        assert scene.std(axis=0).mean() > 15
        # the floor, the furniture and the background, not one flat fill
        _, counts = np.unique(scene, axis=0, return_counts=True)
        assert counts.max() < 0.5 * len(scene)
    changed = np.abs(shots[0][0] - shots[1][0]).max(axis=2) > 40
    fraction = changed[mask].mean()
    assert fraction > 0.005, f"only {fraction:.2%} of the scene changed between t1 and t2"


def test_live_viewer_plays_in_chromium(tmp_path: Path) -> None:
    from tamp_chairs.viz import LiveViewer

    (tmp_path / "tiny.yaml").write_text(TINY)
    result = solve(tmp_path / "tiny.yaml")
    domain: Domain = load_domain(tmp_path / "tiny.yaml", seed=result.plan.seed)
    with (
        LiveViewer(domain, result.plan) as viewer,
        HeadlessChromium(allow_loopback=True) as browser,
    ):
        page = browser.open(viewer.url, ready="viewer.animator.actions.length > 0")
        # it plays: the animation clock advances
        page.wait_for("viewer.animator.playing && viewer.animator.time > 0.2", timeout=20)
        png = page.screenshot()
        _keep("live.png", png, tmp_path)
        assert len(np.unique(_pixels(png).reshape(-1, 3), axis=0)) > 100
