"""Plots of an experiment's records (matplotlib, Agg backend, PNG files).

* ``success.png``: success rate by layout and planner, with 95 % Wilson intervals;
* ``path_vs_threshold.png``: mean base path length against the similarity threshold;
* ``time_vs_chairs.png``: planning time against the number of chairs (median and trials).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from tamp_chairs.experiments.summary import SummaryRow

__all__ = ["plot_all", "plot_path_vs_threshold", "plot_success", "plot_time_vs_chairs"]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt: Any, fig: Any, path: Path) -> Path:
    """Write ``fig`` to ``path`` (PNG, 120 dpi) and close it."""
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _finish_xy(plt: Any, fig: Any, ax: Any, xlabel: str, ylabel: str, path: Path) -> Path:
    """Label an x-y plot's axes, give it a legend and a grid, and :func:`_save` it."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(plt, fig, path)


def plot_success(rows: Sequence[SummaryRow], path: Path) -> Path:
    """Grouped bars: success rate per layout (groups) and planner (bars), Wilson error bars."""
    plt = _pyplot()
    layouts = list(dict.fromkeys(r.layout for r in rows))
    planners = list(dict.fromkeys(r.planner for r in rows))
    cell = {(r.layout, r.planner): r for r in rows}
    width = 0.8 / max(1, len(planners))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.2 * len(layouts) * max(1, len(planners)) / 2), 4))
    for k, planner in enumerate(planners):
        xs, ys, lo, hi = [], [], [], []
        for i, layout in enumerate(layouts):
            r = cell.get((layout, planner))
            if r is None:
                continue
            xs.append(i + (k - (len(planners) - 1) / 2) * width)
            ys.append(r.success_rate)
            lo.append(r.success_rate - r.ci_low)
            hi.append(r.ci_high - r.success_rate)
        ax.bar(xs, ys, width, yerr=[lo, hi], capsize=3, label=planner)
    ax.set_xticks(range(len(layouts)), layouts, rotation=20 if len(layouts) > 4 else 0)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (95% Wilson CI)")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(axis="y", alpha=0.3)
    return _save(plt, fig, path)


def plot_path_vs_threshold(rows: Sequence[SummaryRow], path: Path) -> Path | None:
    """Mean base path length [m] against the similarity threshold, one line per layout and
    planner family (the name without its threshold); ``None`` when no planner has one."""
    plt = _pyplot()
    pts = [r for r in rows if r.threshold is not None and not math.isnan(r.path_mean_m)]
    if not pts:
        return None
    fig, ax = plt.subplots(figsize=(6, 4))
    for layout in dict.fromkeys(r.layout for r in pts):
        sel = sorted((r for r in pts if r.layout == layout), key=lambda r: r.threshold or 0.0)
        ax.plot(
            [r.threshold for r in sel], [r.path_mean_m for r in sel], "o", label=layout, alpha=0.8
        )
        for r in sel:
            ax.annotate(r.planner, (r.threshold, r.path_mean_m), fontsize=6, alpha=0.7)
    return _finish_xy(plt, fig, ax, "similarity threshold", "mean base path length [m]", path)


def plot_time_vs_chairs(records: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """Planning time [s] against chairs per room: every completed trial as a dot, the median per
    chair count as a line, one colour per planner; ``None`` with fewer than two counts."""
    plt = _pyplot()
    ok = [r for r in records if r.get("status") == "ok"]
    if len({int(r["chairs_total"]) for r in ok}) < 2:
        return None
    fig, ax = plt.subplots(figsize=(6, 4))
    for planner in dict.fromkeys(str(r["planner_name"]) for r in ok):
        sel = [r for r in ok if r["planner_name"] == planner]
        by_n: dict[int, list[float]] = {}
        for r in sel:
            by_n.setdefault(int(r["chairs_total"]), []).append(float(r["planning_time_s"]))
        ns = sorted(by_n)
        (line,) = ax.plot(ns, [statistics.median(by_n[n]) for n in ns], "-o", label=planner)
        ax.scatter(
            [int(r["chairs_total"]) for r in sel],
            [float(r["planning_time_s"]) for r in sel],
            s=10,
            alpha=0.4,
            color=line.get_color(),
        )
    ylabel = "planning time [s] (line: median)"
    return _finish_xy(plt, fig, ax, "chairs in the room", ylabel, path)


def plot_all(
    rows: Sequence[SummaryRow], records: Sequence[Mapping[str, Any]], out_dir: Path
) -> list[Path]:
    """Every plot that the data supports, written into ``out_dir``; their paths."""
    out = [plot_success(rows, out_dir / "success.png")]
    for p in (
        plot_path_vs_threshold(rows, out_dir / "path_vs_threshold.png"),
        plot_time_vs_chairs(records, out_dir / "time_vs_chairs.png"),
    ):
        if p is not None:
            out.append(p)
    return out
