"""Run a grid: resumable results in ``results.jsonl``, then the summary and the plots.

Each finished trial is appended to ``OUT/results.jsonl`` (one JSON object per line, flushed
and synced), so a killed run loses only the trials in flight; ``resume=True`` skips every
trial whose id is already recorded.  The summary (``summary.md``, ``summary.csv``) and the
plots cover the records of the current grid.
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib.util import find_spec
from pathlib import Path
from typing import Any

from tamp_chairs.errors import ConfigError
from tamp_chairs.experiments.config import ExperimentConfig
from tamp_chairs.experiments.execution import execution_table
from tamp_chairs.experiments.executors import make_executor
from tamp_chairs.experiments.plots import plot_all
from tamp_chairs.experiments.progress import Progress, format_duration
from tamp_chairs.experiments.summary import SummaryRow, summarise, write_csv, write_markdown
from tamp_chairs.experiments.trial import environment
from tamp_chairs.outputs import ensure_folder

__all__ = ["ExperimentResult", "read_results", "run_experiment", "write_summary"]

log = logging.getLogger(__name__)

RESULTS = "results.jsonl"


@dataclass
class ExperimentResult:
    """What :func:`run_experiment` did.

    Attributes:
        records: the records of the grid's trials (earlier ones too, when resumed), in grid
            order. rows: the summary rows. out_dir: the output folder. files: what it wrote.
        ran: trials run now. skipped: trials found in ``results.jsonl`` and not run.
        wall_s: wall time of this run [s].
    """

    records: list[dict[str, Any]]
    rows: list[SummaryRow]
    out_dir: Path
    files: list[Path] = field(default_factory=list)
    ran: int = 0
    skipped: int = 0
    wall_s: float = 0.0

    @property
    def errors(self) -> list[dict[str, Any]]:
        """Records of trials that crashed or timed out."""
        return [r for r in self.records if r.get("status") != "ok"]


def read_results(path: str | Path) -> list[dict[str, Any]]:
    """The records of a ``results.jsonl`` (a torn last line from a killed run is skipped)."""
    p = Path(path)
    if not p.is_file():
        return []
    out = []
    lines = p.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            log.warning("%s:%d: unreadable record skipped", p, i)
            continue
        if isinstance(rec, dict) and "trial_id" in rec:
            out.append(rec)
    return out


class _Appender:
    """Appends records to ``results.jsonl``, each flushed and fsynced."""

    def __init__(self, path: Path) -> None:
        self.path = path
        if path.exists() and path.stat().st_size > 0:
            with path.open("rb") as fh:  # a killed run may leave a line without its newline
                fh.seek(-1, os.SEEK_END)
                torn = fh.read(1) != b"\n"
            if torn:
                with path.open("a", encoding="utf-8") as fh:
                    fh.write("\n")
        self._fh = path.open("a", encoding="utf-8")

    def write(self, record: Mapping[str, Any]) -> None:
        self._fh.write(json.dumps(record, sort_keys=True, allow_nan=False, default=str) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        self._fh.close()


def _clean(record: Mapping[str, Any]) -> dict[str, Any]:
    """NaN and infinities as ``null`` (JSON has neither)."""

    def fix(v: Any) -> Any:
        if isinstance(v, float) and (v != v or v in (float("inf"), float("-inf"))):
            return None
        if isinstance(v, Mapping):
            return {k: fix(x) for k, x in v.items()}
        if isinstance(v, list):
            return [fix(x) for x in v]
        return v

    return {k: fix(v) for k, v in record.items()}


def run_experiment(
    config: ExperimentConfig,
    out_dir: str | Path,
    *,
    executor: str = "local",
    workers: int | None = None,
    address: str | None = None,
    resume: bool = False,
    progress: bool = True,
) -> ExperimentResult:
    """Run every trial of ``config`` and write ``results.jsonl``, ``summary.md``,
    ``summary.csv`` and the plots into ``out_dir``.

    Args:
        config: the grid (see :func:`~tamp_chairs.experiments.config.load_experiment`).
        out_dir: the output folder (created).
        executor: ``local`` (a process pool) or ``ray``.
        workers: trials at once (default: the CPUs; for Ray, the cluster's CPUs).
        address: a Ray cluster to join (``ray`` only; default: a local Ray for this run).
        resume: skip the trials already in ``results.jsonl``; without it an existing non-empty
            ``results.jsonl`` is an error (nothing is overwritten).
        progress: draw a progress bar with ETA on stderr.

    Raises:
        InputError: ``out_dir`` is a file or cannot be written.
        ConfigError: results exist and ``resume`` is off; an unknown executor.
        BackendMissing: ``ray`` without ray installed.
    """
    t0 = time.perf_counter()
    out = ensure_folder(out_dir)
    results = out / RESULTS
    previous = read_results(results)
    if previous and not resume:
        raise ConfigError(
            f"already holds {len(previous)} trial records; pass resume (--resume) to continue "
            "the run, or choose another output folder",
            file=results,
        )
    trials = config.trials()
    done_ids = {str(r["trial_id"]) for r in previous}
    todo = [t for t in trials if t.trial_id not in done_ids]
    skipped = len(trials) - len(todo)
    rooms = out / "rooms"
    for layout in config.layouts:  # generated rooms, for the record and for re-runs by hand
        if layout.path is None and layout.text is not None:
            rooms.mkdir(exist_ok=True)
            (rooms / f"{layout.name}.yaml").write_text(layout.text, encoding="utf-8")
    if any(p.verify for p in config.planners) and find_spec("tamp_chairs.verify") is None:
        log.warning(
            "physics verification is not available yet: verify=true trials are checked with "
            "coal only and report no collisions"
        )
    log.info(
        "%s: %d trials (%d layouts x %d planners x %d seeds), %d to run, %d already recorded",
        config.name,
        len(trials),
        len(config.layouts),
        len(config.planners),
        len(config.seeds),
        len(todo),
        skipped,
    )
    fresh: list[dict[str, Any]] = []
    if todo:
        bar = Progress(len(todo), enabled=progress)
        appender = _Appender(results)

        def on_record(record: dict[str, Any]) -> None:
            rec = _clean(record)
            appender.write(rec)
            fresh.append(rec)
            bar.update(success=bool(rec.get("success")), error=rec.get("status") != "ok")

        try:
            with make_executor(executor, workers, address) as ex:
                bar.draw(force=True)
                ex.run([t.as_dict() for t in todo], on_record)
        finally:
            bar.close()
            appender.close()
    by_id = {str(r["trial_id"]): r for r in [*previous, *fresh]}
    records = [by_id[t.trial_id] for t in trials if t.trial_id in by_id]
    wall = time.perf_counter() - t0
    rows, files = write_summary(config, records, out, wall_s=wall, ran=len(fresh))
    return ExperimentResult(records, rows, out, [results, *files], len(fresh), skipped, wall)


_EXEC_NOTE = (
    "In slot: chairs within 5 cm and 5 deg of their slot; verified: chairs that pass the whole "
    "physics check (also no collision, upright, at rest, under the top); robot-table/wall: "
    "rooms where the robot touched a table, a wall or an obstacle; replans per room; RTF: "
    "simulated s per wall s, replanning included."
)


def write_summary(
    config: ExperimentConfig,
    records: Iterable[Mapping[str, Any]],
    out_dir: Path,
    *,
    wall_s: float | None = None,
    ran: int | None = None,
) -> tuple[list[SummaryRow], list[Path]]:
    """Write ``summary.md``, ``summary.csv`` and the plots for ``records``; the rows and the
    files written."""
    recs = list(records)
    rows = summarise(recs, {p.name: p.threshold() for p in config.planners})
    order = {
        (lay.name, pl.name): i
        for i, (lay, pl) in enumerate((lay, pl) for lay in config.layouts for pl in config.planners)
    }
    rows.sort(key=lambda r: order.get((r.layout, r.planner), len(order)))
    env = environment()
    git = env["git"]
    notes = [
        f"config: `{config.source or config.name}`; {len(recs)} trials "
        f"({len(config.layouts)} layouts x {len(config.planners)} planners x "
        f"{len(config.seeds)} seeds)",
        f"git {str(git['commit'])[:12]}{' (dirty)' if git['dirty'] else ''}; "
        f"{env['machine']['platform']}, {env['machine']['cpu_count']} CPUs",
        "backends: " + ", ".join(f"{k} {v}" for k, v in env["backends"].items() if v is not None),
    ]
    if wall_s is not None:
        notes.append(
            f"this run: {ran} trials in {format_duration(wall_s)} wall time"
            if ran is not None
            else f"wall time {format_duration(wall_s)}"
        )
    md, csv_path = out_dir / "summary.md", out_dir / "summary.csv"
    write_markdown(
        rows,
        md,
        title=f"Experiment {config.name}",
        notes=notes,
        errors=[r for r in recs if r.get("status") != "ok"],
    )
    table = execution_table(recs)
    if table:  # the plans executed open and closed loop, side by side
        with md.open("a", encoding="utf-8") as f:
            f.write(f"\n## Execution in physics, open and closed loop\n\n{table}\n\n{_EXEC_NOTE}\n")
    write_csv(rows, csv_path)
    files = [md, csv_path]
    try:
        files.extend(plot_all(rows, recs, out_dir))
    except Exception:  # a plot must not lose the tables
        log.exception("plots failed")
    return rows, files
