"""The refined steps of one chair and their symbolic actions."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from tamp_chairs.geometry import Pose2
from tamp_chairs.posture import Candidate, GraspMode
from tamp_chairs.sequencer.symbolic import SymbolicAction

__all__ = ["Refinement", "Step"]


@dataclass
class Step:
    """One refined action: ``kind``, the grasp ``mode`` and stance ``variant`` it is done in,
    the base ``path``, plan ``info``, and for joint-only motions the ``joints`` waypoints (with
    the ``chair_path`` the arms push the chair along)."""

    kind: str
    mode: GraspMode
    path: list[Pose2] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)
    joints: list[list[float]] | None = None
    chair_path: list[Pose2] | None = None
    from_mode: GraspMode | None = None
    variant: int = 0


@dataclass
class Refinement:
    """The steps of one chair, with the grasp and stow candidates used."""

    chair: str
    steps: list[Step]
    grasp: Candidate
    stow: Candidate

    @property
    def fallbacks(self) -> int:
        """Global-planner fallbacks in the steps."""
        return sum(len(s.info.get("fallbacks_at", [])) for s in self.steps)

    @property
    def modes(self) -> list[str]:
        """Grasp modes in the order they were used."""
        out = [self.grasp.mode.value]
        out += [s.mode.value for s in self.steps if s.kind == "regrasp"]
        return out

    @property
    def regrasps(self) -> int:
        """Number of re-grasps."""
        return sum(1 for s in self.steps if s.kind == "regrasp")

    def symbolic(self) -> list[SymbolicAction]:
        """The symbolic action sequence of the steps."""
        out: list[SymbolicAction] = []
        for s in self.steps:
            if s.kind == "approach":
                out += [
                    SymbolicAction("approach", self.chair),
                    SymbolicAction("grasp", self.chair, s.mode, variant=s.variant),
                ]
            elif s.kind == "regrasp":
                out.append(
                    SymbolicAction("regrasp", self.chair, s.mode, s.from_mode, variant=s.variant)
                )
            elif s.kind == "stow" and s.info.get("phase") == "arm_push":
                continue
            else:
                out.append(SymbolicAction(s.kind, self.chair, s.mode, variant=s.variant))
        out.append(SymbolicAction("release", self.chair))
        return out
