"""Shared fixtures: paths and a tiny room written on the fly."""

from __future__ import annotations

from pathlib import Path

import pytest

from tamp_chairs.geometry import Body, Pose2, World

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = ROOT / "domains"

TINY = """\
name: tiny
room: {width: 6.0, depth: 5.0}
tables:
  - id: T0
    pose: [3.0, 1.0, 90]
    slots: [{side: front}]
chairs:
  - {id: c0, pose: [1.5, 3.8, 30]}
assignment: auto
robot: {start: [5.0, 4.2, 180]}
"""


@pytest.fixture
def tiny_domain(tmp_path: Path) -> Path:
    """A 6 x 5 m room with one table, one slot and one chair."""
    p = tmp_path / "tiny.yaml"
    p.write_text(TINY)
    return p


@pytest.fixture(scope="session")
def tiny_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny room solved once for the session: its ``plan.json``, the domain beside it
    (read it; tests that change a plan change a copy)."""
    from tamp_chairs.solve import solve

    root = tmp_path_factory.mktemp("tiny_plan")
    (root / "tiny.yaml").write_text(TINY)
    result = solve(root / "tiny.yaml", out_dir=root / "run", topview=False)
    assert result.success
    return root / "run" / "plan.json"


def arranged_tiny(folder: Path) -> Path:
    """TINY with its one chair already in its slot, written into ``folder``: a solve of it is
    immediate (an empty plan)."""
    import math

    from tamp_chairs.domain import load_domain

    probe = folder / "probe.yaml"
    probe.write_text(TINY)
    x, y, yaw = load_domain(probe).slots["T0.front"].pose.as_list()
    path = folder / "arranged.yaml"
    path.write_text(TINY.replace("[1.5, 3.8, 30]", f"[{x:.6f}, {y:.6f}, {math.degrees(yaw):.6f}]"))
    return path


def walled_world(
    size: tuple[float, float],
    walls: dict[str, tuple[float, float, float, float]] | None = None,
    pen: tuple[float, float, float, float] | None = None,
) -> World:
    """A ``size`` = (width, depth) [m] room closed by 0.1 m walls (a domain
    :class:`~tamp_chairs.domain.Room`'s), with 2 m high boxes as obstacles: ``walls``, name ->
    (length, width, x, y) [m], and a ``pen``, four walls around the free rectangle
    (x_min, y_min, x_max, y_max) [m] (rooms for planner tests)."""
    from tamp_chairs.domain import Room

    width, depth = size
    world = World((0, 0, width, depth))
    for name, body, pose in Room(width, depth, wall_thickness=0.1, height=2.0).walls():
        world.add(name, body, pose)
    boxes = dict(walls or {})
    if pen is not None:
        x0, y0, x1, y1, t = (*pen, 0.1)
        boxes["pen_s"] = (x1 - x0, t, (x0 + x1) / 2, y0 - t / 2)
        boxes["pen_n"] = (x1 - x0, t, (x0 + x1) / 2, y1 + t / 2)
        boxes["pen_w"] = (t, y1 - y0 + 2 * t, x0 - t / 2, (y0 + y1) / 2)
        boxes["pen_e"] = (t, y1 - y0 + 2 * t, x1 + t / 2, (y0 + y1) / 2)
    for name, (lx, ly, x, y) in boxes.items():
        world.add(name, Body.box(name, lx, ly, 2.0), Pose2(x, y, 0))
    return world
