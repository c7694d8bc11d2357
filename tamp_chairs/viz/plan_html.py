"""``plan.html``: the plan as a self-contained meshcat animation, with a small overlay.

The page inlines meshcat's viewer and the scene (:func:`tamp_chairs.viz.scene.build_scene`),
so it opens offline (file://).  The overlay shows the plan's name, a legend and the current
action, and it reads the page's fragment: ``plan.html#t=120`` opens paused at 120 s;
``#t=120&play`` plays from there (changing the fragment later seeks again).  When the scene is
loaded (and seeked) the page sets ``document.body.dataset.tampReady = "1"``, and after each
seek ``document.body.dataset.tampTime`` to the time shown [s].

The overlay's script is the package file ``overlay.js``; its ``TAMP_ACTIONS`` and
``TAMP_COMMANDS`` are replaced by the plan's actions and the page's number of scene commands.
"""

from __future__ import annotations

import html
import json
import logging
import re
import time
from importlib import resources
from pathlib import Path

from tamp_chairs.domain import Domain
from tamp_chairs.plan import Plan
from tamp_chairs.robot.modes import GraspMode, css_colour
from tamp_chairs.viz.animation import DEFAULT_FPS
from tamp_chairs.viz.scene import build_scene
from tamp_chairs.viz.server import visualizer

__all__ = ["write_html"]

log = logging.getLogger(__name__)

_STYLE = """
<style>
  #tamp-overlay {position: fixed; left: 10px; top: 10px; z-index: 10; max-width: 420px;
    font: 13px/1.35 sans-serif; color: #222; background: rgba(255,255,255,0.85);
    border-radius: 6px; padding: 8px 10px; pointer-events: none;}
  #tamp-overlay b {font-size: 14px;}
  #tamp-overlay .sw {display: inline-block; width: 11px; height: 11px; border-radius: 6px;
    margin: 0 4px 0 10px; vertical-align: -1px;}
  #tamp-now {margin-top: 4px; font-family: monospace;}
</style>
"""
_MODE_NAMES = {m.value: m.label for m in GraspMode}
_PLACEHOLDER = re.compile(r"\bTAMP_(ACTIONS|COMMANDS)\b")
_COMMAND = ".then(buffer => viewer.handle_command_bytearray("  # one per scene command
_MARKER = '<script id="embedded-json"></script>'  # the overlay goes before this


def _overlay_script() -> str:
    """``overlay.js`` without its leading comment (which is for readers of the file)."""
    text = resources.files("tamp_chairs.viz").joinpath("overlay.js").read_text(encoding="utf-8")
    if text.startswith("/*"):
        text = text.split("*/\n", 1)[1]
    return text


def _overlay(domain: Domain, plan: Plan, commands: int) -> str:
    """The overlay's HTML (style, box, script) for ``plan``, in a page of ``commands`` scene
    commands (the script seeks only after the viewer has applied them all)."""
    t = plan.trajectory.t
    duration = t[-1] if t else 0.0
    title = html.escape(
        f"{domain.name} (seed {plan.seed}), planner {plan.planner}: "
        f"{len(plan.initial_chairs)} chairs, {duration:.0f} s"
    )
    legend = "".join(
        f'<span class="sw" style="background:{css_colour(m.colour)}"></span>{m.label}'
        for m in GraspMode
    )
    actions = []
    for a in plan.actions:
        start = t[a.start] if 0 <= a.start < len(t) else 0.0
        mode = f" ({_MODE_NAMES.get(a.mode, a.mode)})" if a.mode and a.type != "approach" else ""
        actions.append([round(start, 3), a.type, f"{a.type} {a.chair}{mode}"])
    values = {
        "ACTIONS": json.dumps(actions).replace("</", "<\\/"),
        "COMMANDS": str(commands),
    }
    script = _PLACEHOLDER.sub(lambda m: values[m.group(1)], _overlay_script())
    box = f'<div id="tamp-overlay"><b>{title}</b><br>{legend}<div id="tamp-now"></div></div>\n'
    return f"{_STYLE}{box}<script>\n{script}</script>\n"


def write_html(domain: Domain, plan: Plan, path: str | Path, *, fps: float = DEFAULT_FPS) -> Path:
    """Write ``plan.html``: a self-contained meshcat animation of the whole plan.

    The page inlines the viewer's JavaScript and the scene, so it opens offline (file://);
    it plays the plan at real speed with meshcat's controls (play, pause, the time scrubber,
    the time scale).  See the module docstring for the ``#t=SECONDS`` fragment.  A meshcat
    server runs on 127.0.0.1 while the scene is built and is ended before this returns.

    Args:
        path: the file to write.
        fps: animation keys per second of plan time [1/s] (the viewer interpolates between
            keys; a lower rate gives a smaller file).

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    path = Path(path)
    t0 = time.perf_counter()
    with visualizer() as vis:
        build_scene(vis, domain, plan, fps=fps)
        page = str(vis.static_html())
    page = page.replace(
        "<title>MeshCat</title>", f"<title>{html.escape(domain.name)}: plan</title>"
    )
    overlay = _overlay(domain, plan, page.count(_COMMAND))
    page = page.replace(_MARKER, overlay + _MARKER) if _MARKER in page else page + overlay
    path.write_text(page, encoding="utf-8")
    log.info(
        "wrote %s (%.2f MB) in %.1f s",
        path,
        path.stat().st_size / 1e6,
        time.perf_counter() - t0,
    )
    return path
