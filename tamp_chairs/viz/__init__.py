"""Visualisation: the top view (matplotlib)."""

from tamp_chairs.viz.topview import draw_topview

__all__ = ["draw_topview"]
