"""Visualisation: the top view (matplotlib) and the meshcat views (live viewer, plan.html).

``topview`` and ``frames`` (the plan sampled per animation frame) on one side; on the other the
meshcat views: ``animation`` (the keyframe command), ``scene`` (what is drawn), ``server`` (the
meshcat server process on 127.0.0.1, its program ``_server_main.py``), ``plan_html``
(``plan.html``, its overlay script ``overlay.js``) and ``live`` (the live viewer);
``tamp_chairs.viz.meshcat`` gathers their public names.

The meshcat package itself is imported only when a meshcat view is made, so importing this
package stays light.
"""

from tamp_chairs.viz.live import LiveViewer, view, view_file
from tamp_chairs.viz.plan_html import write_html
from tamp_chairs.viz.topview import draw_topview

__all__ = ["LiveViewer", "draw_topview", "view", "view_file", "write_html"]
