"""The refined steps of one chair, one type per kind of motion, and their symbolic actions.

A chair's refinement is a sequence of steps: :class:`Approach` (the base to the grasp
candidate; the hands close after it), :class:`Transport`, :class:`Regrasp` (release,
reposition, grasp in another mode), :class:`Rotate` (a one-arm stow turns the chair toward the
table), :class:`BasePush` (the base pushes the chair into its slot) and :class:`ArmPush` (the
arms and waist push its last part, the base standing still); before them, a
:class:`Reposition` (``pull`` or ``side_push``: approach, grasp, move the chair a short way,
release) where no grasp stance was free, and instead of the transport to the slot a
:class:`Park` (the chair carried to a temporary spot, out of another chair's way).  Each step
knows the plan action it becomes (``action``, ``info()``) and the symbolic actions it stands
for (``symbolic()``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from tamp_chairs.geometry import Pose2
from tamp_chairs.posture import Candidate, GraspMode
from tamp_chairs.sequencer.symbolic import SymbolicAction

__all__ = [
    "Approach",
    "ArmPush",
    "BasePush",
    "Park",
    "Refinement",
    "Regrasp",
    "Reposition",
    "Rotate",
    "Step",
    "Transport",
]


def _fallbacks(at: list[float] | None) -> dict[str, Any]:
    return {} if at is None else {"fallbacks_at": [at]}


@dataclass(frozen=True)
class Approach:
    """The base from where it stands to grasp candidate ``candidate`` (mode ``mode``, stance
    ``variant``), the hands free; ``fallback_at``: the base pose where the planner fell back to
    global planning, if it did."""

    action: ClassVar[str] = "approach"
    mode: GraspMode
    variant: int
    path: tuple[Pose2, ...]
    candidate: str
    fallback_at: list[float] | None = None

    def info(self) -> dict[str, Any]:
        """The plan action's ``info``."""
        return {"candidate": self.candidate, **_fallbacks(self.fallback_at)}

    def symbolic(self, chair: str) -> list[SymbolicAction]:
        """Approach, then grasp in ``mode`` from stance ``variant``."""
        return [
            SymbolicAction("approach", chair),
            SymbolicAction("grasp", chair, self.mode, variant=self.variant),
        ]


@dataclass(frozen=True)
class Transport:
    """The base carrying the chair held in ``mode`` (stance ``variant``) to the front of stow
    candidate ``candidate``, or toward the slot up to a re-grasp (``candidate`` ``None``)."""

    action: ClassVar[str] = "transport"
    mode: GraspMode
    variant: int
    path: tuple[Pose2, ...]
    candidate: str | None = None
    fallback_at: list[float] | None = None

    def info(self) -> dict[str, Any]:
        """The plan action's ``info``."""
        head = {} if self.candidate is None else {"candidate": self.candidate}
        return {**head, **_fallbacks(self.fallback_at)}

    def symbolic(self, chair: str) -> list[SymbolicAction]:
        """Transport in ``mode``."""
        return [SymbolicAction("transport", chair, self.mode, variant=self.variant)]


@dataclass(frozen=True)
class Regrasp:
    """Release the chair held in ``from_mode`` (stance ``from_variant``), move the base along
    ``path`` and grasp it in ``mode`` (nominal stance); ``qp``: the whole-body QP's figures of
    the new grasp (empty without a solver)."""

    action: ClassVar[str] = "regrasp"
    mode: GraspMode
    from_mode: GraspMode
    from_variant: int
    path: tuple[Pose2, ...]
    fallback_at: list[float] | None = None
    qp: dict[str, Any] | None = None

    def info(self) -> dict[str, Any]:
        """The plan action's ``info``."""
        return {
            "from": self.from_mode.value,
            "to": self.mode.value,
            **({"from_stance": self.from_variant} if self.from_variant else {}),
            **_fallbacks(self.fallback_at),
            **({} if self.qp is None else {"qp": self.qp}),
        }

    def symbolic(self, chair: str) -> list[SymbolicAction]:
        """Re-grasp from ``from_mode`` to ``mode``."""
        return [SymbolicAction("regrasp", chair, self.mode, self.from_mode)]


@dataclass(frozen=True)
class Rotate:
    """The base turning the chair held in ``mode`` about its centre toward the table."""

    action: ClassVar[str] = "rotate"
    mode: GraspMode
    path: tuple[Pose2, ...]

    def info(self) -> dict[str, Any]:
        """The plan action's ``info`` (none)."""
        return {}

    def symbolic(self, chair: str) -> list[SymbolicAction]:
        """Rotate in ``mode``."""
        return [SymbolicAction("rotate", chair, self.mode)]


@dataclass(frozen=True)
class BasePush:
    """The base pushing the chair held in ``mode`` straight into the slot of stow candidate
    ``candidate`` (a ``stow`` action of the plan)."""

    action: ClassVar[str] = "stow"
    mode: GraspMode
    path: tuple[Pose2, ...]
    candidate: str

    def info(self) -> dict[str, Any]:
        """The plan action's ``info``."""
        return {"candidate": self.candidate}

    def symbolic(self, chair: str) -> list[SymbolicAction]:
        """Stow in ``mode``."""
        return [SymbolicAction("stow", chair, self.mode)]


@dataclass(frozen=True)
class ArmPush:
    """The arms, waist and lift pushing the chair held in ``mode`` through ``joints`` (one row
    per QP waypoint) along ``chair_path`` under the table top, the base standing still (the
    last part of the ``stow`` action; its own action with ``phase: arm_push``); ``qp``: the
    whole-body QP's figures."""

    action: ClassVar[str] = "stow"
    mode: GraspMode
    joints: tuple[tuple[float, ...], ...]
    chair_path: tuple[Pose2, ...]
    qp: dict[str, Any]

    def info(self) -> dict[str, Any]:
        """The plan action's ``info``."""
        return {"phase": "arm_push", "qp": self.qp}

    def symbolic(self, chair: str) -> list[SymbolicAction]:
        """Nothing more: the :class:`BasePush` before it is the stow."""
        return []


@dataclass(frozen=True)
class Reposition:
    """Move the chair a short way before the grasp proper (``kind``: ``pull`` or
    ``side_push``): the base drives along ``approach`` to stance ``candidate``, the hand of
    ``mode`` closes on the backrest in ``joints`` (the whole-body QP's waypoints to the reach),
    the base moves along ``path`` with the chair, the hand lets go.  ``qp``: the QP's figures;
    ``distance``: how far the chair moved [m]."""

    kind: str
    mode: GraspMode
    approach: tuple[Pose2, ...]
    path: tuple[Pose2, ...]
    candidate: str
    chair_in_base: Pose2
    joints: tuple[tuple[float, ...], ...] | None
    distance: float
    qp: dict[str, Any] | None = None
    fallback_at: list[float] | None = None

    @property
    def action(self) -> str:
        """The plan action of the move (``pull`` or ``side_push``)."""
        return self.kind

    def info(self) -> dict[str, Any]:
        """The plan action's ``info``."""
        return {"candidate": self.candidate, "distance_m": round(self.distance, 3)}

    def symbolic(self, chair: str) -> list[SymbolicAction]:
        """Approach, grasp in the stance, the move, release."""
        return [
            SymbolicAction("approach", chair),
            SymbolicAction("grasp", chair, self.mode, stance=self.kind),
            SymbolicAction(self.kind, chair, self.mode),
            SymbolicAction("release", chair),
        ]


@dataclass(frozen=True)
class Park:
    """The base carrying the chair held in ``mode`` (stance ``variant``) along ``path`` to a
    temporary ``spot`` (chair pose), out of another chair's way; the chair is arranged later."""

    action: ClassVar[str] = "park"
    mode: GraspMode
    variant: int
    path: tuple[Pose2, ...]
    spot: Pose2
    fallback_at: list[float] | None = None

    def info(self) -> dict[str, Any]:
        """The plan action's ``info``."""
        return {"spot": [round(v, 6) for v in self.spot.as_list()], **_fallbacks(self.fallback_at)}

    def symbolic(self, chair: str) -> list[SymbolicAction]:
        """Park."""
        return [SymbolicAction("park", chair, self.mode)]


#: One refined step.
Step = Reposition | Approach | Transport | Regrasp | Rotate | BasePush | ArmPush | Park


@dataclass(frozen=True)
class Refinement:
    """The steps of one chair, with the grasp and stow candidates used."""

    chair: str
    steps: tuple[Step, ...]
    grasp: Candidate
    stow: Candidate

    @property
    def fallbacks(self) -> int:
        """Global-planner fallbacks in the steps."""
        return sum(
            1
            for s in self.steps
            if isinstance(s, Approach | Transport | Regrasp | Park | Reposition)
            and s.fallback_at is not None
        )

    @property
    def repositions(self) -> list[str]:
        """The pulls and side pushes before the grasp (their kinds)."""
        return [s.kind for s in self.steps if isinstance(s, Reposition)]

    @property
    def parked(self) -> Pose2 | None:
        """The temporary spot, for a chair parked (not stowed) by this refinement."""
        return next((s.spot for s in self.steps if isinstance(s, Park)), None)

    @property
    def modes(self) -> list[str]:
        """Grasp modes in the order they were used."""
        return [self.grasp.mode.value] + [s.mode.value for s in self._regrasps]

    @property
    def regrasps(self) -> int:
        """Number of re-grasps."""
        return len(self._regrasps)

    @property
    def _regrasps(self) -> Sequence[Regrasp]:
        return [s for s in self.steps if isinstance(s, Regrasp)]

    def symbolic(self) -> list[SymbolicAction]:
        """The symbolic action sequence of the steps, with the release at the end."""
        out = [a for s in self.steps for a in s.symbolic(self.chair)]
        return [*out, SymbolicAction("release", self.chair)]
