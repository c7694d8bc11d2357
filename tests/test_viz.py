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
from tamp_chairs.plan import Plan, active_modes
from tamp_chairs.viz.frames import mode_code, reduce_keys, sample_plan
from tamp_chairs.viz.server import SERVER_MAIN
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
        if os.fsencode(SERVER_MAIN) in cmdline and ppid == os.getpid():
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


def test_active_modes_follow_the_actions() -> None:
    """A sample takes the mode of the action covering it; an approach leaves the hands free;
    at a sample two actions share, the later one counts."""
    from tamp_chairs.plan import Action, Trajectory

    plan = Plan("d", 0, "p", {"c0": [0.0, 0.0, 0.0]})
    plan.trajectory = Trajectory(t=[float(i) for i in range(10)])
    plan.actions = [
        Action("approach", "c0", "left", 0, 2),
        Action("grasp", "c0", "left", 2, 4),
        Action("regrasp", "c0", "two_arm", 4, 6),
        Action("release", "c0", None, 6, 7),
    ]
    assert active_modes(plan) == [None, None, *["left"] * 2, *["two_arm"] * 3, None, None, None]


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
    shown = {c for c in set(frames.mode.tolist()) if c}
    assert shown == {mode_code(m) for m in active_modes(plan) if m}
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
def test_quaternions_are_made_sign_continuous() -> None:
    """Each row stays the same rotation (q or -q) and consecutive rows agree in sign."""
    from tamp_chairs.viz.animation import continuous_quaternions

    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=(50, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        c = continuous_quaternions(q)
        assert np.allclose(np.abs(np.sum(c * q, axis=1)), 1.0)
        assert np.all(np.sum(c[1:] * c[:-1], axis=1) >= 0.0)


def test_animation_lowers_to_float32_tracks() -> None:
    """A still node costs two keys per track, times and values as float32 typed arrays."""
    from tamp_chairs.viz.animation import Animation

    anim = Animation(fps=10.0)
    frames = 30
    position = np.tile([1.0, 2.0, 0.0], (frames, 1))
    quaternion = np.tile([0.0, 0.0, 0.0, 1.0], (frames, 1))
    anim.add_pose("/meshcat/tamp/robot", position, quaternion)
    anim.add_visible("/meshcat/tamp/marker", np.arange(frames) >= 10)
    assert anim.key_count() == 2 + 2 + 3
    command = anim.lower()
    assert command["type"] == "set_animation"
    (pose, visible) = command["animations"]
    assert pose["clip"]["fps"] == 10.0
    pos, quat = pose["clip"]["tracks"]
    assert (pos["name"], pos["type"]) == (".position", "vector3")
    assert pos["times"].type == 0x17
    assert np.array_equal(np.frombuffer(pos["times"].data, "<f4"), [0, frames - 1])
    assert np.array_equal(np.frombuffer(pos["values"].data, "<f4"), [1, 2, 0, 1, 2, 0])
    assert quat["type"] == "quaternion"
    (vis,) = visible["clip"]["tracks"]
    assert vis["values"] == [False, True, True]


def test_overlay_fills_its_script(tiny_plan: tuple[Domain, Plan, Path]) -> None:
    """The overlay script comes from the package file, its placeholders filled and its leading
    comment left out."""
    from tamp_chairs.viz.plan_html import _overlay

    domain, plan, _ = tiny_plan
    overlay = _overlay(domain, plan, 7)
    assert "TAMP_" not in overlay and "/*" not in overlay
    assert "const expected = 7;" in overlay
    assert f'"approach {plan.actions[0].chair}"' in overlay
    assert overlay.endswith("})();\n</script>\n")


def test_server_program_imports_no_tamp_chairs() -> None:
    """The server program, run by path, imports meshcat's server and the standard library
    only (so it starts fast and no module of viz/ hides one it needs)."""
    import ast

    tree = ast.parse(SERVER_MAIN.read_text(encoding="utf-8"))
    imported = {
        name
        for node in ast.walk(tree)
        for name in (
            [a.name for a in node.names]
            if isinstance(node, ast.Import)
            else [node.module or ""]
            if isinstance(node, ast.ImportFrom)
            else []
        )
    }
    assert "meshcat.servers.zmqserver" in imported
    assert not {m for m in imported if m.split(".")[0] == "tamp_chairs"}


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
        assert _meshcat_servers() == [pid]
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        assert argv[1:4] == [b"-u", b"-P", os.fsencode(SERVER_MAIN)]  # by path, no cwd or viz/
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
