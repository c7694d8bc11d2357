"""The room from above (matplotlib): tables, slots, chairs at start and end, the base path
coloured by grasp mode, a legend and a scale bar."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Box2, Pose2
from tamp_chairs.plan import Plan

__all__ = ["MODE_COLOURS", "draw_topview"]

MODE_COLOURS = {None: "0.55", "two_arm": "tab:blue", "right": "tab:orange", "left": "tab:green"}


def _poly(ax: Any, box: Box2, **kw: Any) -> None:
    from matplotlib.patches import Polygon

    ax.add_patch(Polygon(box.corners(), closed=True, **kw))


def _chair(ax: Any, domain: Domain, pose: Pose2, colour: str, alpha: float, ls: str = "-") -> None:
    spec = domain.chair_spec
    _poly(
        ax,
        Box2(pose, spec.depth, spec.width),
        fill=True,
        fc=colour,
        ec="k",
        lw=0.6,
        alpha=alpha,
        ls=ls,
    )
    back = Box2(
        pose @ Pose2(-spec.depth / 2 + spec.backrest_thickness / 2, 0, 0),
        spec.backrest_thickness,
        spec.width,
    )
    _poly(ax, back, fill=True, fc="k", ec="k", lw=0.4, alpha=alpha)


def draw_topview(
    domain: Domain, plan: Plan | None, path: str | Path, report: dict[str, Any] | None = None
) -> None:
    """Draw ``domain`` (and ``plan`` if given) to the PNG file ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    room = domain.room
    fig, ax = plt.subplots(figsize=(9, 9 * room.depth / room.width + 0.8), dpi=110)
    t = room.wall_thickness
    for _, body, pose in room.walls():
        _poly(ax, body.placed_outline(pose), fc="0.3", ec="0.3")
    for table in domain.tables:
        spec = domain.table_spec
        _poly(ax, Box2(table.pose, spec.depth, spec.width), fc="burlywood", ec="saddlebrown", lw=1)
        ax.text(table.pose.x, table.pose.y, table.id, ha="center", va="center", fontsize=7)
        for slot in table.slots:
            _poly(
                ax,
                Box2(slot.pose, domain.chair_spec.depth, domain.chair_spec.width),
                fill=False,
                ec="purple",
                lw=0.8,
                ls="--",
            )
    for chair in domain.chairs:
        _chair(ax, domain, chair.pose, "0.8", 0.9, ls=":")
        ax.text(chair.pose.x, chair.pose.y, chair.id, ha="center", va="center", fontsize=6)
    handles = [
        Line2D([], [], color="0.8", marker="s", ls="", mec="k", label="chair at start"),
        Line2D([], [], color="tab:red", marker="s", ls="", mec="k", label="chair at end"),
        Line2D([], [], color="purple", ls="--", label="slot"),
    ]
    if plan is not None and len(plan.trajectory):
        base = np.asarray(plan.trajectory.base)
        mode_at: list[str | None] = [None] * len(base)
        for a in plan.actions:
            if a.type != "approach":
                for i in range(a.start, a.end + 1):
                    mode_at[i] = a.mode
        from matplotlib.collections import LineCollection

        segments = np.stack([base[:-1, :2], base[1:, :2]], axis=1)
        colours = [MODE_COLOURS.get(m, "k") for m in mode_at[1:]]
        ax.add_collection(LineCollection(list(segments), colors=colours, linewidths=1.4))
        for a in plan.actions:
            if a.type == "grasp":
                ax.plot(base[a.end, 0], base[a.end, 1], "k^", ms=4)
            if a.type == "regrasp":
                ax.plot(base[a.end, 0], base[a.end, 1], "m*", ms=9)
            for p in a.info.get("fallbacks_at", []):
                ax.plot(p[0], p[1], "rx", ms=7)
        for pose in plan.chair_poses().values():
            _chair(ax, domain, pose, "tab:red", 0.75)
        start = domain.robot.start
        _poly(ax, domain.robot.body().placed_outline(start), fill=False, ec="k", lw=1)
        handles += [
            Line2D([], [], color=c, lw=2, label=f"base path: {m or 'no chair'}")
            for m, c in MODE_COLOURS.items()
        ]
        handles += [
            Line2D([], [], color="k", marker="^", ls="", label="grasp"),
            Line2D([], [], color="m", marker="*", ls="", label="re-grasp"),
            Line2D([], [], color="r", marker="x", ls="", label="OMPL fallback"),
        ]
    # scale bar: 1 m
    ax.plot([0.2, 1.2], [-0.35 - t, -0.35 - t], "k-", lw=3, clip_on=False)
    ax.text(0.7, -0.55 - t, "1 m", ha="center", va="top", fontsize=8)
    title = f"{domain.name} (seed {domain.seed})"
    if report is not None:
        title += (
            f": {report['chairs_arranged']}/{report['chairs_total']} chairs arranged, "
            f"planner {report['planner']}"
        )
    ax.set_title(title, fontsize=10)
    ax.set_xlim(-t - 0.1, room.width + t + 0.1)
    ax.set_ylim(-t - 0.8, room.depth + t + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
