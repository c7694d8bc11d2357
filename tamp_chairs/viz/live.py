"""The live meshcat viewer: a plan played in the browser from a server on 127.0.0.1.

:class:`LiveViewer` holds a viewer open until it is closed; :func:`view` shows a plan and blocks
(until Ctrl-C or a duration), :func:`view_file` does the same for a saved ``plan.json``.  The
server is ended whichever way these end (:mod:`tamp_chairs.viz.server`).
"""

from __future__ import annotations

import contextlib
import logging
import subprocess
import time
import webbrowser
from pathlib import Path
from typing import Any

from tamp_chairs.closing import Closing
from tamp_chairs.domain import Domain
from tamp_chairs.plan import Plan, load_plan_and_domain
from tamp_chairs.viz.animation import DEFAULT_FPS
from tamp_chairs.viz.scene import build_scene
from tamp_chairs.viz.server import signals_end_the_server, visualizer

__all__ = ["LiveViewer", "view", "view_file"]

log = logging.getLogger(__name__)


class LiveViewer(Closing):
    """A live meshcat viewer of a plan on 127.0.0.1; the animation plays when a browser opens
    :attr:`url`.  Use it as a context manager (or call :meth:`close`): closing ends the meshcat
    server process.

    Args:
        fps: animation keys per second of plan time [1/s].

    Attributes:
        url: the viewer's page.
        duration: the plan's duration [s].
        server: the meshcat server process.
        vis: the ``meshcat.Visualizer``.
    """

    def __init__(self, domain: Domain, plan: Plan, *, fps: float = DEFAULT_FPS) -> None:
        self._stack = contextlib.ExitStack()
        try:
            # no signal handlers here: this object outlives any lexical scope (the server
            # still ends with the process, see tamp_chairs.viz._server_main)
            self.vis: Any = self._stack.enter_context(visualizer(handle_signals=False))
            build_scene(self.vis, domain, plan, fps=fps)
        except BaseException:
            self._stack.close()
            raise
        self.url: str = str(self.vis.url())
        self.duration: float = float(plan.trajectory.t[-1]) if plan.trajectory.t else 0.0
        self.server: subprocess.Popen[bytes] = self.vis.window.server_proc
        log.info("meshcat viewer at %s", self.url)

    def close(self) -> None:
        """End the meshcat server (idempotent)."""
        self._stack.close()


def view(
    domain: Domain,
    plan: Plan,
    *,
    open_browser: bool = False,
    block: bool = True,
    duration: float | None = None,
    fps: float = DEFAULT_FPS,
) -> str:
    """Show ``plan`` in a live meshcat viewer on 127.0.0.1 and play it.

    The URL is logged (INFO) and returned.  The meshcat server is ended before this returns,
    however it returns (Ctrl-C included); on SIGTERM or SIGHUP it is ended first and the
    signal then ends the process as it would have (when the signal is at its default and this
    runs in the main thread), and if the process dies otherwise the server ends itself.

    Args:
        open_browser: also open the URL in the system's web browser.
        block: keep the viewer open until Ctrl-C, or until ``duration`` [s] has passed;
            ``False`` returns as soon as the scene is sent (and closes the viewer).
        duration: how long to keep the viewer open when blocking [s] (``None``: until Ctrl-C).
        fps: animation keys per second of plan time [1/s].

    Returns:
        The viewer's URL (no longer served once this returns).
    """
    with signals_end_the_server(), LiveViewer(domain, plan, fps=fps) as viewer:
        if open_browser:
            webbrowser.open(viewer.url, new=2)
        if block:
            log.info(
                "meshcat viewer at %s: the plan (%.0f s) plays when the page opens; %s",
                viewer.url,
                viewer.duration,
                "Ctrl-C closes it" if duration is None else f"closing in {duration:g} s",
            )
            deadline = None if duration is None else time.monotonic() + duration
            try:
                while deadline is None or time.monotonic() < deadline:
                    time.sleep(0.1 if deadline is None else min(0.1, deadline - time.monotonic()))
            except KeyboardInterrupt:
                log.info("closing the meshcat viewer")
        return viewer.url


def view_file(
    plan_path: str | Path,
    *,
    open_browser: bool = False,
    block: bool = True,
    duration: float | None = None,
) -> str:
    """Replay a saved ``plan.json`` in the live viewer (``tamp-chairs view DIR/plan.json``);
    the domain is reloaded from the file and seed the plan records.  See :func:`view`.

    Args:
        plan_path: the ``plan.json`` to replay.
        open_browser, block, duration: as for :func:`view` (``duration`` [s]).

    Returns:
        The viewer's URL (no longer served once this returns).

    Raises:
        PlanError: the plan cannot be read, is not a valid plan, its domain file is missing or
            lacks one of its chairs (:func:`~tamp_chairs.plan.load_plan_and_domain`, before the
            server starts).
    """
    domain, plan = load_plan_and_domain(plan_path)
    return view(
        domain,
        plan,
        open_browser=open_browser,
        block=block,
        duration=duration,
    )
