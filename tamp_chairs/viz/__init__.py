"""Visualisation: the top view (matplotlib) and the meshcat views (live viewer, plan.html).

The meshcat package itself is imported only when a meshcat view is made, so importing this
package stays light.
"""

from tamp_chairs.viz.meshcat import LiveViewer, view, view_file, write_html
from tamp_chairs.viz.topview import draw_topview

__all__ = ["LiveViewer", "draw_topview", "view", "view_file", "write_html"]
