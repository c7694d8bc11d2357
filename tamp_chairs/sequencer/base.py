"""The sequencer contract: a domain and a motion layer in, a plan and per-chair outcomes out."""

from __future__ import annotations

import abc
import enum
from dataclasses import dataclass, field
from typing import Any

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import Plan
from tamp_chairs.planning import Budget
from tamp_chairs.plugin import OptionsT, Plugin
from tamp_chairs.sequencer.failures import RefineFailure

__all__ = ["ChairOutcome", "ChairStatus", "OrderEntry", "SequenceResult", "Sequencer"]


class ChairStatus(enum.Enum):
    """Whether a chair ends in its slot."""

    ARRANGED = "arranged"
    FAILED = "failed"


@dataclass
class ChairOutcome:
    """What happened to one chair: its ``status``, the ``failure`` that stopped it (when
    failed), the grasp ``modes`` used, ``regrasps``, planner ``fallbacks``, the grasp and stow
    ``candidates`` and its ``final_pose``."""

    chair: str
    slot: str
    status: ChairStatus
    final_pose: Pose2
    failure: RefineFailure | None = None
    modes: list[str] = field(default_factory=list)
    regrasps: int = 0
    fallbacks: int = 0
    candidates: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class OrderEntry:
    """One chair of the order the plan arranges them in: its ``slot``, the robot time the
    sequencer predicted for it (``predicted_s`` [s], ``None`` where it predicts none) and the
    time the plan spends on it (``planned_s`` [s]: from the end of the chair before to its
    release, the approach included)."""

    chair: str
    slot: str
    predicted_s: float | None
    planned_s: float

    def to_json(self) -> dict[str, Any]:
        """The entry of ``report.json``'s ``order`` (times rounded to 1e-3 s)."""
        p = self.predicted_s
        return {
            "chair": self.chair,
            "slot": self.slot,
            "predicted_s": None if p is None else round(p, 3),
            "planned_s": round(self.planned_s, 3),
        }


@dataclass
class SequenceResult:
    """A plan, one outcome per chair and the ``order`` the chairs were arranged in."""

    plan: Plan
    outcomes: dict[str, ChairOutcome]
    order: list[OrderEntry] = field(default_factory=list)

    @property
    def success(self) -> bool:
        """Whether every chair is arranged."""
        return all(o.status is ChairStatus.ARRANGED for o in self.outcomes.values())


class Sequencer(Plugin[OptionsT], abc.ABC):
    """A sequencer plugin (role ``sequencer``)."""

    def assign(self, domain: Domain, motion: MotionLayer) -> Domain:
        """The domain to plan: ``domain`` as it is (the default), or with another slot
        assignment the sequencer chose (only where ``domain.assignment_auto``); ``motion`` is
        the motion layer of ``domain``.  The solve plans, reports and verifies the answer."""
        return domain

    @abc.abstractmethod
    def plan(self, domain: Domain, motion: MotionLayer, budget: Budget) -> SequenceResult:
        """Order the chairs and refine each step with ``motion`` within ``budget``."""
