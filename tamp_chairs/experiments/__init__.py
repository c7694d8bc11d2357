"""Comparative experiments: grids of trials (domains x seeds x planner configurations) run in
parallel on this machine or on a Ray cluster, with resumable results, summary tables with
confidence intervals, and plots.

    from tamp_chairs.experiments import load_experiment, run_experiment
    result = run_experiment(load_experiment("configs/experiments/smoke.yaml"), "runs/smoke",
                            workers=2)
"""

from tamp_chairs.experiments.config import (
    ExperimentConfig,
    LayoutSpec,
    PlannerSpec,
    Trial,
    load_experiment,
)
from tamp_chairs.experiments.executors import (
    EXECUTORS,
    Executor,
    LocalExecutor,
    RayExecutor,
    make_executor,
)
from tamp_chairs.experiments.rooms import generated_room
from tamp_chairs.experiments.runner import (
    ExperimentResult,
    read_results,
    run_experiment,
    write_summary,
)
from tamp_chairs.experiments.summary import SummaryRow, markdown_table, summarise, wilson_interval
from tamp_chairs.experiments.trial import run_trial

__all__ = [
    "EXECUTORS",
    "Executor",
    "ExperimentConfig",
    "ExperimentResult",
    "LayoutSpec",
    "LocalExecutor",
    "PlannerSpec",
    "RayExecutor",
    "SummaryRow",
    "Trial",
    "generated_room",
    "load_experiment",
    "make_executor",
    "markdown_table",
    "read_results",
    "run_experiment",
    "run_trial",
    "summarise",
    "wilson_interval",
    "write_summary",
]
