"""Sequencers: which chair next, which grasp mode, when to re-grasp; built-ins register on
import."""

from tamp_chairs.sequencer.base import (
    ChairOutcome,
    ChairStatus,
    OrderEntry,
    Sequencer,
    SequenceResult,
)
from tamp_chairs.sequencer.failures import FailureStatus, RefineFailure, Stage
from tamp_chairs.sequencer.graph import GraphOptions, GraphSequencer, dependency_graph
from tamp_chairs.sequencer.greedy import ChairByChair, GreedyOptions, GreedySequencer
from tamp_chairs.sequencer.refine import ChairRefiner, RefineOptions
from tamp_chairs.sequencer.routing import RoutingOptions, RoutingSequencer
from tamp_chairs.sequencer.steps import (
    Approach,
    ArmPush,
    BasePush,
    Refinement,
    Regrasp,
    Rotate,
    Step,
    Transport,
)
from tamp_chairs.sequencer.symbolic import (
    SymbolicAction,
    SymbolicError,
    SymbolicState,
    mode_sequences,
)
from tamp_chairs.sequencer.writer import PlanWriter

__all__ = [
    "Approach",
    "ArmPush",
    "BasePush",
    "ChairByChair",
    "ChairOutcome",
    "ChairRefiner",
    "ChairStatus",
    "FailureStatus",
    "GraphOptions",
    "GraphSequencer",
    "GreedyOptions",
    "GreedySequencer",
    "OrderEntry",
    "PlanWriter",
    "RefineFailure",
    "RefineOptions",
    "Refinement",
    "Regrasp",
    "Rotate",
    "RoutingOptions",
    "RoutingSequencer",
    "SequenceResult",
    "Sequencer",
    "Stage",
    "Step",
    "SymbolicAction",
    "SymbolicError",
    "SymbolicState",
    "Transport",
    "dependency_graph",
    "mode_sequences",
]
