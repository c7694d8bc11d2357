"""The plan in 3D with meshcat: a live viewer on 127.0.0.1 and a self-contained HTML animation.

This module gathers the public names of the meshcat views; the work is done in

- :mod:`tamp_chairs.viz.animation`: meshcat's keyframe animation, encoded;
- :mod:`tamp_chairs.viz.scene`: the room, tables, chairs, path and robot, and their animation
  (:func:`build_scene`);
- :mod:`tamp_chairs.viz.server`: the meshcat server process, on 127.0.0.1 only and ended with
  whatever started it (its program: ``tamp_chairs/viz/_server_main.py``);
- :mod:`tamp_chairs.viz.plan_html`: ``plan.html`` with its overlay (:func:`write_html`);
- :mod:`tamp_chairs.viz.live`: the live viewer (:class:`LiveViewer`, :func:`view`,
  :func:`view_file`).

meshcat is imported inside those functions only, never by ``import tamp_chairs``.
"""

from __future__ import annotations

from tamp_chairs.viz.animation import DEFAULT_FPS
from tamp_chairs.viz.live import LiveViewer, view, view_file
from tamp_chairs.viz.plan_html import write_html
from tamp_chairs.viz.scene import MODE_HEX, build_scene

__all__ = [
    "DEFAULT_FPS",
    "MODE_HEX",
    "LiveViewer",
    "build_scene",
    "view",
    "view_file",
    "write_html",
]
