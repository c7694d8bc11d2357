"""Base-motion planners behind one contract; built-ins register on import."""

from tamp_chairs.planning.base import (
    BasePlanner,
    Budget,
    HeldChair,
    MotionProblem,
    MotionResult,
    MotionStats,
    PlannerRun,
    Stall,
    Status,
    endpoint_failure,
)
from tamp_chairs.planning.hybrid import HybridOptions, HybridPlanner
from tamp_chairs.planning.lattice import LatticeOptions, LatticePlanner
from tamp_chairs.planning.ompl_planner import OMPL_PLANNERS, OmplOptions, OmplPlanner
from tamp_chairs.planning.similarity import SimilarityOptions, SimilarityPlanner

__all__ = [
    "OMPL_PLANNERS",
    "BasePlanner",
    "Budget",
    "HeldChair",
    "HybridOptions",
    "HybridPlanner",
    "LatticeOptions",
    "LatticePlanner",
    "MotionProblem",
    "MotionResult",
    "MotionStats",
    "OmplOptions",
    "OmplPlanner",
    "PlannerRun",
    "SimilarityOptions",
    "SimilarityPlanner",
    "Stall",
    "Status",
    "endpoint_failure",
]
