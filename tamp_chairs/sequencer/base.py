"""The sequencer contract: a domain and a motion layer in, a plan and per-chair outcomes out."""

from __future__ import annotations

import abc
import enum
from dataclasses import dataclass, field

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.plan import Plan
from tamp_chairs.planning import Budget
from tamp_chairs.plugin import OptionsT, Plugin
from tamp_chairs.sequencer.failures import RefineFailure

__all__ = ["ChairOutcome", "ChairStatus", "SequenceResult", "Sequencer"]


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


@dataclass
class SequenceResult:
    """A plan and one outcome per chair."""

    plan: Plan
    outcomes: dict[str, ChairOutcome]

    @property
    def success(self) -> bool:
        """Whether every chair is arranged."""
        return all(o.status is ChairStatus.ARRANGED for o in self.outcomes.values())


class Sequencer(Plugin[OptionsT], abc.ABC):
    """A sequencer plugin (role ``sequencer``)."""

    @abc.abstractmethod
    def plan(self, domain: Domain, motion: MotionLayer, budget: Budget) -> SequenceResult:
        """Order the chairs and refine each step with ``motion`` within ``budget``."""
