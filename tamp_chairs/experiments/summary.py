"""Summaries of trial records per layout x planner: a Markdown table and a CSV file.

The success rate comes with its 95 % Wilson score interval (:func:`wilson_interval`), which
behaves at 0 and 1 successes out of a few trials, where the normal approximation does not.
"""

from __future__ import annotations

import csv
import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

__all__ = [
    "SummaryRow",
    "markdown_table",
    "percentile",
    "summarise",
    "wilson_interval",
    "write_csv",
    "write_markdown",
]

_Z95 = 1.959963984540054  # the 97.5 % quantile of the standard normal


def wilson_interval(successes: int, trials: int, z: float = _Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion.

    Args:
        successes: k, with 0 <= k <= n. trials: n (0 gives the uninformative (0, 1)).
        z: the normal quantile (default 1.96: a 95 % interval).

    Returns:
        (lower, upper) bounds of the success probability, within [0, 1].

    Raises:
        ValueError: k or n out of range.
    """
    if trials < 0 or not 0 <= successes <= trials:
        raise ValueError(f"need 0 <= successes <= trials, got {successes} of {trials}")
    if trials == 0:
        return 0.0, 1.0
    n, p = float(trials), successes / trials
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo, hi = max(0.0, centre - half), min(1.0, centre + half)
    if successes == 0:
        lo = 0.0
    if successes == trials:
        hi = 1.0
    return lo, hi


def percentile(values: Sequence[float], q: float) -> float:
    """The ``q``-th percentile (0..100) with linear interpolation (numpy's default); NaN for
    no values."""
    if not values:
        return math.nan
    xs = sorted(values)
    pos = (len(xs) - 1) * q / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


@dataclass(frozen=True)
class SummaryRow:
    """The figures of one layout x planner cell (means are over completed trials).

    Attributes:
        trials: trials recorded; errors: of them, crashed or timed out (they count as failures).
        successes, success_rate, ci_low, ci_high: every chair arranged; the 95 % Wilson interval.
        chairs_rate: arranged chairs over all chairs of the completed trials.
        collisions: mean collisions per verified trial (``None`` when none was verified).
        time_median_s, time_p90_s: planning time [s] (wall). cpu_median_s: CPU time of a
        whole trial [s] (less disturbed than wall time on a shared machine).
        path_mean_m: base path length [m]. duration_median_s: robot time of the plan
        (``plan_duration_s``) [s], median; empty_mean_m, carrying_mean_m: the base's travel with
        the hands free and holding a chair [m].
        one_arm_mean, regrasps_mean, fallbacks_mean: per trial.
        qp_iterations_mean: per whole-body QP call. qp_pos_err_max_m [m], qp_rot_err_max_rad
        [rad]: the largest final QP errors. chairs_mean: chairs per room. threshold: the
        planner's similarity threshold where it has one.
    """

    layout: str
    planner: str
    trials: int
    errors: int
    successes: int
    success_rate: float
    ci_low: float
    ci_high: float
    chairs_rate: float
    collisions: float | None
    time_median_s: float
    time_p90_s: float
    cpu_median_s: float
    path_mean_m: float
    one_arm_mean: float
    regrasps_mean: float
    fallbacks_mean: float
    qp_iterations_mean: float
    qp_pos_err_max_m: float
    qp_rot_err_max_rad: float
    chairs_mean: float
    threshold: float | None
    duration_median_s: float = math.nan
    empty_mean_m: float = math.nan
    carrying_mean_m: float = math.nan


def _mean(xs: Iterable[float]) -> float:
    vals = [x for x in xs if x is not None and not math.isnan(x)]
    return statistics.fmean(vals) if vals else math.nan


def _max(xs: Iterable[float | None]) -> float:
    vals = [x for x in xs if x is not None]
    return max(vals) if vals else math.nan


def summarise(
    records: Iterable[Mapping[str, Any]],
    thresholds: Mapping[str, float | None] | None = None,
) -> list[SummaryRow]:
    """One row per (layout, planner) in first-seen order.

    Args:
        records: trial records (see :func:`~tamp_chairs.experiments.trial.run_trial`).
        thresholds: planner name -> similarity threshold, for the table and the plots.
    """
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        groups.setdefault((str(r["layout"]), str(r["planner_name"])), []).append(r)
    rows = []
    for (layout, planner), rs in groups.items():
        ok = [r for r in rs if r.get("status") == "ok"]
        wins = sum(1 for r in ok if r.get("success"))
        lo, hi = wilson_interval(wins, len(rs))
        times = [float(r["planning_time_s"]) for r in ok]
        verified = [r for r in ok if r.get("collisions") is not None]
        chairs = sum(int(r["chairs_total"]) for r in ok)
        qp_calls = sum(int(r["qp_calls"]) for r in ok)
        rows.append(
            SummaryRow(
                layout=layout,
                planner=planner,
                trials=len(rs),
                errors=len(rs) - len(ok),
                successes=wins,
                success_rate=wins / len(rs) if rs else math.nan,
                ci_low=lo,
                ci_high=hi,
                chairs_rate=sum(int(r["chairs_arranged"]) for r in ok) / chairs
                if chairs
                else math.nan,
                collisions=_mean(float(r["collisions"]) for r in verified) if verified else None,
                time_median_s=percentile(times, 50),
                time_p90_s=percentile(times, 90),
                cpu_median_s=percentile([float(r["cpu_s"]) for r in ok if r.get("cpu_s")], 50),
                path_mean_m=_mean(float(r["base_path_length_m"]) for r in ok),
                one_arm_mean=_mean(float(r["one_arm_grasps"]) for r in ok),
                regrasps_mean=_mean(float(r["regrasps"]) for r in ok),
                fallbacks_mean=_mean(float(r["fallbacks"]) for r in ok),
                qp_iterations_mean=sum(int(r["qp_iterations"]) for r in ok) / qp_calls
                if qp_calls
                else math.nan,
                qp_pos_err_max_m=_max(r.get("qp_pos_err_max_m") for r in ok),
                qp_rot_err_max_rad=_max(r.get("qp_rot_err_max_rad") for r in ok),
                chairs_mean=_mean(float(r["chairs_total"]) for r in ok),
                threshold=(thresholds or {}).get(planner),
                duration_median_s=percentile(
                    [float(r["plan_duration_s"]) for r in ok if "plan_duration_s" in r], 50
                ),
                empty_mean_m=_mean(float(r.get("travel_empty_m", math.nan)) for r in ok),
                carrying_mean_m=_mean(float(r.get("travel_carrying_m", math.nan)) for r in ok),
            )
        )
    return rows


def _fmt(value: float | None, spec: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return format(value, spec)


def markdown_table(rows: Sequence[SummaryRow]) -> str:
    """The summary as one Markdown table."""
    head = (
        "| layout | planner | success [95% CI] | chairs | errors | collisions | "
        "plan time median / p90 [s] | CPU [s] | base path [m] | robot time median [s] | "
        "empty / carrying [m] | one-arm | re-grasps | fallbacks | "
        "QP it./call | QP max err [mm, mrad] |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in rows:
        lines.append(
            f"| {r.layout} | {r.planner} | {r.successes}/{r.trials} = {r.success_rate:.0%} "
            f"[{r.ci_low:.0%}, {r.ci_high:.0%}] | {_fmt(r.chairs_rate * 100, '.0f')}% | "
            f"{r.errors} | {_fmt(r.collisions, '.1f')} | "
            f"{_fmt(r.time_median_s, '.1f')} / {_fmt(r.time_p90_s, '.1f')} | "
            f"{_fmt(r.cpu_median_s, '.1f')} | "
            f"{_fmt(r.path_mean_m, '.1f')} | {_fmt(r.duration_median_s, '.1f')} | "
            f"{_fmt(r.empty_mean_m, '.1f')} / {_fmt(r.carrying_mean_m, '.1f')} | "
            f"{_fmt(r.one_arm_mean, '.1f')} | "
            f"{_fmt(r.regrasps_mean, '.1f')} | {_fmt(r.fallbacks_mean, '.1f')} | "
            f"{_fmt(r.qp_iterations_mean, '.1f')} | "
            f"{_fmt(r.qp_pos_err_max_m * 1e3, '.2f')}, {_fmt(r.qp_rot_err_max_rad * 1e3, '.2f')} |"
        )
    return head + "\n".join(lines) + "\n"


def write_markdown(
    rows: Sequence[SummaryRow],
    path: str | Path,
    *,
    title: str,
    notes: Sequence[str] = (),
    errors: Sequence[Mapping[str, Any]] = (),
) -> None:
    """Write ``summary.md``: a title, notes (one bullet each), the table, the failed trials."""
    parts = [f"# {title}\n"]
    if notes:
        parts.append("\n".join(f"- {n}" for n in notes) + "\n")
    parts.append(markdown_table(rows))
    parts.append(
        "\nSuccess: every chair arranged (and verified, where verification is on); crashed or "
        "timed-out trials count as failures. Means over completed trials; collisions per "
        "verified trial (– when not verified); CPU: median CPU time of a trial; QP iterations per "
        "whole-body QP call.\n"
    )
    if errors:
        parts.append("\n## Trials that did not complete\n")
        parts.append("| layout | planner | seed | status | error |\n|---|---|---|---|---|")
        for e in errors:
            msg = str(e.get("error") or "").replace("|", "/").replace("\n", " ")[:160]
            parts.append(
                f"| {e.get('layout')} | {e.get('planner_name')} | {e.get('seed')} | "
                f"{e.get('status')} | {msg} |"
            )
        parts.append("")
    Path(path).write_text("\n".join(parts) + "\n", encoding="utf-8")


def write_csv(rows: Sequence[SummaryRow], path: str | Path) -> None:
    """Write ``summary.csv``: one line per row, columns as :class:`SummaryRow`'s fields."""
    names = [f.name for f in fields(SummaryRow)]
    with Path(path).open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=names)
        writer.writeheader()
        for r in rows:
            writer.writerow(
                {
                    k: ("" if v is None or (isinstance(v, float) and math.isnan(v)) else v)
                    for k, v in asdict(r).items()
                }
            )
