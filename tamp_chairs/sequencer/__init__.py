"""Sequencers: which chair next, which grasp mode, when to re-grasp; built-ins register on
import."""

from tamp_chairs.sequencer.base import ChairOutcome, Sequencer, SequenceResult
from tamp_chairs.sequencer.graph import GraphOptions, GraphSequencer, dependency_graph
from tamp_chairs.sequencer.greedy import ChairByChair, GreedyOptions, GreedySequencer
from tamp_chairs.sequencer.refine import BUDGET_EXHAUSTED, ChairRefiner, Refinement, RefineOptions
from tamp_chairs.sequencer.symbolic import (
    SymbolicAction,
    SymbolicError,
    SymbolicState,
    mode_sequences,
)

__all__ = [
    "BUDGET_EXHAUSTED",
    "ChairByChair",
    "ChairOutcome",
    "ChairRefiner",
    "GraphOptions",
    "GraphSequencer",
    "GreedyOptions",
    "GreedySequencer",
    "RefineOptions",
    "Refinement",
    "SequenceResult",
    "Sequencer",
    "SymbolicAction",
    "SymbolicError",
    "SymbolicState",
    "dependency_graph",
    "mode_sequences",
]
