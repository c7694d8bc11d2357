"""The room from above (matplotlib): tables, slots, chairs at start and end, the base path
coloured by grasp mode, a legend and a scale bar."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Box2, Pose2
from tamp_chairs.plan import Plan, active_modes
from tamp_chairs.robot.modes import FREE_COLOUR, FREE_LABEL, GraspMode, css_colour

__all__ = ["draw_topview"]

_PATH_STYLES: dict[str | None, tuple[str, str]] = {
    None: (css_colour(FREE_COLOUR), FREE_LABEL),
    **{m.value: (css_colour(m.colour), m.label) for m in GraspMode},
}
"""Grasp mode (``None``: no chair held) -> colour and words of the base path, in the legend's
order."""

#: The chair moves that let the chair go on the way (colour, marker, legend label): drawn where
#: the chair was let go.
_MOVE_STYLES = {
    "pull": ("tab:blue", "v", "pulled out to"),
    "side_push": ("tab:cyan", ">", "pushed sideways to"),
    "park": ("tab:orange", "D", "parked at"),
}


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


def _draw_static(ax: Any, domain: Domain) -> tuple[bool, bool]:
    """The obstacles (cylinders as circles) and the keep-clear regions (hatched); whether
    there were any of each."""
    from matplotlib.patches import Circle

    for o in domain.obstacles:
        kw: dict[str, Any] = {"fc": "slategray", "ec": "k", "lw": 0.8, "zorder": 2}
        if o.shape == "cylinder":
            ax.add_patch(Circle((o.pose.x, o.pose.y), o.radius, **kw))
        else:
            _poly(ax, Box2(o.pose, *o.size), **kw)
        ax.text(o.pose.x, o.pose.y, o.id, ha="center", va="center", fontsize=6, color="w")
    for k in domain.keep_clear:
        _poly(ax, k.area, fc="gold", ec="darkorange", lw=1.0, alpha=0.45, hatch="//", zorder=1)
        ax.text(k.area.pose.x, k.area.pose.y, k.id, ha="center", va="center", fontsize=7)
    return bool(domain.obstacles), bool(domain.keep_clear)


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
    rx0, ry0, rx1, ry1 = room.bounds
    for _, body, pose in room.walls():
        _poly(ax, body.placed_outline(pose), fc="0.3", ec="0.3")
    has_static = _draw_static(ax, domain)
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
    if has_static[0]:
        handles.append(Line2D([], [], color="slategray", marker="s", ls="", label="obstacle"))
    if has_static[1]:
        handles.append(
            Line2D([], [], color="gold", marker="s", ls="", mec="darkorange", label="keep clear")
        )
    if plan is not None and len(plan.trajectory):
        from matplotlib.collections import LineCollection

        base = np.asarray(plan.trajectory.base)
        mode_at = active_modes(plan)
        segments = np.stack([base[:-1, :2], base[1:, :2]], axis=1)
        colours = [_PATH_STYLES.get(m, ("k", ""))[0] for m in mode_at[1:]]
        # free driving underneath, carrying on top
        order = np.argsort([m is not None for m in mode_at[1:]], kind="stable")
        ax.add_collection(
            LineCollection(
                list(segments[order]), colors=[colours[i] for i in order], linewidths=1.4
            )
        )
        grasps: list[Any] = []
        regrasps: list[Any] = []
        fallbacks: list[Any] = []
        moves: dict[str, list[Any]] = {kind: [] for kind in _MOVE_STYLES}
        for a in plan.actions:
            if a.type == "grasp":
                grasps.append(base[a.end, :2])
            if a.type == "regrasp":
                regrasps.append(base[a.end, :2])
            if a.type in moves:  # where the chair was let go: after a pull, push or park
                moves[a.type].append(plan.chair_poses(a.end)[a.chair].as_list()[:2])
            fallbacks.extend(p[:2] for p in a.info.get("fallbacks_at", []))
        for pts, style in ((grasps, "k^"), (regrasps, "m*"), (fallbacks, "rx")):
            if pts:
                xy = np.asarray(pts, dtype=float)
                ms = {"k^": 4, "m*": 10, "rx": 7}[style]
                ax.plot(xy[:, 0], xy[:, 1], style, ms=ms, mew=1.5, zorder=5)
        for kind, pts in moves.items():
            if pts:
                xy = np.asarray(pts, dtype=float)
                colour, marker, _ = _MOVE_STYLES[kind]
                ax.plot(xy[:, 0], xy[:, 1], marker, color=colour, ms=8, mfc="none", mew=1.6)
        end_poses = plan.chair_poses()
        for chair in domain.chairs:
            end = end_poses.get(chair.id)
            if end is None:
                continue
            _chair(ax, domain, end, "tab:red", 0.75)
            if chair.pose.distance(end) > 0.05:  # where each chair went
                ax.annotate(
                    "",
                    xy=(end.x, end.y),
                    xytext=(chair.pose.x, chair.pose.y),
                    arrowprops={"arrowstyle": "->", "color": "0.35", "lw": 0.7, "ls": ":"},
                )
        body = domain.robot.body()
        start = domain.robot.start
        _poly(ax, body.placed_outline(start), fill=False, ec="k", lw=1.2)
        final = Pose2.from_array(base[-1])
        _poly(ax, body.placed_outline(final), fill=False, ec="k", lw=1.2, ls="--")
        used = {m for m in mode_at}
        handles += [
            Line2D([], [], color=c, lw=2, label=f"base path: {label}")
            for m, (c, label) in _PATH_STYLES.items()
            if m in used or m is None
        ]
        handles += [
            Line2D([], [], color="0.35", ls=":", label="chair moved (start to end)"),
            Line2D([], [], color="k", marker="^", ls="", label=f"grasp ({len(grasps)})"),
            Line2D([], [], color="m", marker="*", ls="", ms=9, label=f"re-grasp ({len(regrasps)})"),
            Line2D([], [], color="r", marker="x", ls="", label=f"OMPL fallback ({len(fallbacks)})"),
            *(
                Line2D([], [], color=c, marker=mk, mfc="none", ls="", label=f"{lb} ({len(pts)})")
                for kind, pts in moves.items()
                if pts
                for c, mk, lb in [_MOVE_STYLES[kind]]
            ),
            Line2D([], [], color="k", marker="s", mfc="none", ls="", label="robot start"),
            Line2D(
                [],
                [],
                color="k",
                marker="s",
                mfc="none",
                ls="",
                mec="k",
                label="robot end (dashed)",
            ),
        ]
    # scale bar: 1 m
    ax.plot([rx0 + 0.2, rx0 + 1.2], [ry0 - 0.35 - t, ry0 - 0.35 - t], "k-", lw=3, clip_on=False)
    ax.text(rx0 + 0.7, ry0 - 0.55 - t, "1 m", ha="center", va="top", fontsize=8)
    title = f"{domain.name} (seed {domain.seed})"
    if report is not None:
        title += (
            f": {report['chairs_arranged']}/{report['chairs_total']} chairs arranged, "
            f"planner {report['planner']}"
        )
    ax.set_title(title, fontsize=10)
    ax.set_xlim(rx0 - t - 0.1, rx1 + t + 0.1)
    ax.set_ylim(ry0 - t - 0.8, ry1 + t + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
