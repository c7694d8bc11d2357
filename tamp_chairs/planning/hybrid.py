"""The hybrid planner: the paper's local method, with OMPL when it deadlocks (Sec. V-D's future
work).  The similarity path up to the deadlock is kept; OMPL plans from where it stopped to the
goal and that path is executed directly.  Each switch is counted in ``stats.fallbacks``.

Both parts end by limits counted in steps and iterations; the budget's seconds are a safety cap
only (a part it ends answers ``TIMEOUT``, and OMPL is not tried once it has run out)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from tamp_chairs.planning.base import BasePlanner, Budget, MotionProblem, MotionResult, Status
from tamp_chairs.planning.ompl_planner import OmplOptions, OmplPlanner
from tamp_chairs.planning.similarity import SimilarityOptions, SimilarityPlanner
from tamp_chairs.registry import register

__all__ = ["HybridOptions", "HybridPlanner"]


@dataclass(frozen=True)
class HybridOptions:
    """Options of the hybrid planner: those of its ``similarity`` and ``ompl`` parts."""

    similarity: SimilarityOptions = field(default_factory=SimilarityOptions)
    ompl: OmplOptions = field(default_factory=OmplOptions)


@register("planner")
class HybridPlanner(BasePlanner[HybridOptions]):
    """Similarity first, OMPL from the deadlock pose on failure (registered as ``hybrid``)."""

    name = "hybrid"

    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        """Plan with the local method; fall back to OMPL where it deadlocks or times out."""
        local = SimilarityPlanner(self.options.similarity).solve(problem, budget)
        if local or local.status in (Status.INVALID_START, Status.INVALID_GOAL):
            return local
        if budget.expired():  # a safety cap in seconds was reached: no time left for OMPL
            return local
        resume = local.path[-1]
        glob = OmplPlanner(self.options.ompl).solve(replace(problem, start=resume), budget)
        stats = local.stats
        stats.fallbacks += 1
        stats.collision_checks += glob.stats.collision_checks
        stats.time_s += glob.stats.time_s
        stats.extra["fallback_at"] = resume.as_list()
        if not glob:
            return MotionResult(
                glob.status,
                local.path,
                stats,
                f"{local.status.value} ({local.message}); OMPL {self.options.ompl.planner}: "
                f"{glob.message or glob.status.value}",
            )
        return MotionResult(Status.EXACT, local.path + glob.path[1:], stats)
