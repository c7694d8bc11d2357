"""Visualisation: plan resampling and key reduction (laws over seeded random signals), the top
view, plan.html (self-contained, small) and the live viewer (no server process left behind)."""

from __future__ import annotations

import os
import subprocess
import sys
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from tamp_chairs import load_domain, solve
from tamp_chairs.domain import Domain
from tamp_chairs.errors import PlanError
from tamp_chairs.plan import Plan
from tamp_chairs.viz.frames import GRASP_MODES, active_modes, reduce_keys, sample_plan
from tests.conftest import TINY


@pytest.fixture(scope="module")
def tiny_plan(tmp_path_factory: pytest.TempPathFactory) -> tuple[Domain, Plan, Path]:
    """The tiny room solved once for the module: (domain, plan, output folder)."""
    root = tmp_path_factory.mktemp("viz")
    (root / "tiny.yaml").write_text(TINY)
    out = root / "run"
    result = solve(root / "tiny.yaml", out_dir=out)
    assert result.success
    plan = Plan.load(out / "plan.json")
    return load_domain(root / "tiny.yaml", seed=plan.seed), plan, out


def _meshcat_servers() -> list[int]:
    """Pids of meshcat server processes that are children of this test process."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ")
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        if b"meshcat.servers.zmqserver" in cmdline and ppid == os.getpid():
            pids.append(int(entry.name))
    return pids


# -- key reduction and resampling ---------------------------------------------------------------
@pytest.mark.parametrize("seed", range(8))
def test_reduced_keys_reproduce_the_signal(seed: int) -> None:
    """Linear interpolation between the kept keys reproduces every frame within tol."""
    rng = np.random.default_rng(seed)
    f = 400
    # piecewise: constant, linear, and smooth curved stretches, in 3 components
    knots = np.sort(rng.choice(np.arange(1, f - 1), size=6, replace=False))
    signal = np.zeros((f, 3))
    value = rng.normal(size=3)
    for a, b in zip([0, *knots], [*knots, f], strict=True):
        kind = rng.integers(3)
        k = np.arange(b - a)[:, None]
        if kind == 0:
            signal[a:b] = value
        elif kind == 1:
            signal[a:b] = value + 0.01 * k * rng.normal(size=3)
        else:
            signal[a:b] = value + np.sin(0.05 * k + rng.normal(size=3))
        value = signal[b - 1]
    tol = 1e-4
    keep = reduce_keys(signal, tol=tol)
    assert keep[0] == 0 and keep[-1] == f - 1
    assert np.all(np.diff(keep) > 0)
    frames = np.arange(f)
    for j in range(3):
        rebuilt = np.interp(frames, keep, signal[keep, j])
        assert np.abs(rebuilt - signal[:, j]).max() <= tol + 1e-12
    assert len(keep) < f


def test_constant_and_linear_signals_cost_two_keys() -> None:
    assert list(reduce_keys(np.ones((1000, 4)))) == [0, 999]
    line = np.linspace(0, 5, 1000)[:, None] * np.array([[1.0, -2.0, 0.5]])
    assert list(reduce_keys(line)) == [0, 999]


def test_sample_plan_follows_the_trajectory(tiny_plan: tuple[Domain, Plan, Path]) -> None:
    _, plan, _ = tiny_plan
    frames = sample_plan(plan, fps=5.0)
    t = plan.trajectory.t
    assert frames.times[0] == pytest.approx(t[0])
    assert frames.times[-1] == pytest.approx(t[-1])
    assert np.allclose(np.diff(frames.times[:-1]), 0.2)
    # the last frame is the end of the plan: base pose and every chair's final pose
    assert np.allclose(frames.base[-1, :2], plan.trajectory.base[-1][:2])
    for cid, pose in plan.chair_poses().items():
        assert np.allclose(frames.chairs[cid][-1, :2], [pose.x, pose.y], atol=1e-9)
        assert np.cos(frames.chairs[cid][-1, 2] - pose.yaw) == pytest.approx(1.0)
    # the grasp modes shown are the plan's
    shown = {GRASP_MODES[c - 1] for c in set(frames.mode.tolist()) if c}
    assert shown == {m for m in active_modes(plan) if m}
    assert frames.joints is not None and frames.joints.shape[1] == 21
    with pytest.raises(ValueError, match="fps"):
        sample_plan(plan, fps=0.0)


# -- top view -----------------------------------------------------------------------------------
def test_topview_draws_a_picture(tiny_plan: tuple[Domain, Plan, Path], tmp_path: Path) -> None:
    from tamp_chairs.viz import draw_topview

    domain, plan, _ = tiny_plan
    out = tmp_path / "top.png"
    draw_topview(domain, plan, out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import matplotlib.image

    img = matplotlib.image.imread(out)
    assert len(np.unique(img.reshape(-1, img.shape[-1]), axis=0)) > 50


# -- meshcat ------------------------------------------------------------------------------------
def test_import_tamp_chairs_does_not_import_meshcat() -> None:
    code = (
        "import sys, tamp_chairs, tamp_chairs.viz, tamp_chairs.viz.meshcat; "
        "assert 'meshcat' not in sys.modules, 'meshcat imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_write_html_is_self_contained(tiny_plan: tuple[Domain, Plan, Path], tmp_path: Path) -> None:
    from tamp_chairs.viz import write_html

    domain, plan, _ = tiny_plan
    path = write_html(domain, plan, tmp_path / "plan.html")
    page = path.read_text(encoding="utf-8")
    assert path.stat().st_size < 5e6
    assert "<script src" not in page and "<link" not in page  # nothing fetched from outside
    assert "new MeshCat.Viewer" in page and "tamp-overlay" in page
    assert page.count("viewer.handle_command_bytearray(") > 50  # the scene is inlined
    assert _meshcat_servers() == []


def test_live_viewer_serves_on_loopback_and_leaves_no_server(
    tiny_plan: tuple[Domain, Plan, Path],
) -> None:
    from tamp_chairs.viz import LiveViewer

    domain, plan, _ = tiny_plan
    with LiveViewer(domain, plan) as viewer:
        assert viewer.url.startswith("http://127.0.0.1:")
        assert viewer.server is not None and viewer.server.poll() is None
        with urllib.request.urlopen(viewer.url, timeout=10) as reply:
            assert reply.status == 200
        pid = viewer.server.pid
    assert viewer.server.poll() is not None
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert _meshcat_servers() == []


def test_view_file_replays_a_saved_plan(tiny_plan: tuple[Domain, Plan, Path]) -> None:
    from tamp_chairs.viz import view_file

    _, _, out = tiny_plan
    url = view_file(out / "plan.json", block=True, duration=0.2)
    assert url.startswith("http://127.0.0.1:")
    assert _meshcat_servers() == []


def test_view_file_names_a_missing_domain(
    tiny_plan: tuple[Domain, Plan, Path], tmp_path: Path
) -> None:
    from tamp_chairs.viz import view_file

    _, plan, _ = tiny_plan
    plan.domain_file = str(tmp_path / "gone.yaml")
    plan.save(tmp_path / "plan.json")
    with pytest.raises(PlanError, match=r"gone\.yaml"):
        view_file(tmp_path / "plan.json", block=False)
