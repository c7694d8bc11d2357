"""The symbolic level: which chairs are in their slots, what the robot holds and how.

Every chair's action sequence is checked against these preconditions and effects before it
enters a plan, so a refinement cannot, say, stow a chair it does not hold or re-grasp into the
mode it already has.  The grasp-mode switches form a small graph (networkx) whose paths are the
mode sequences a chair may be carried with.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import networkx as nx

from tamp_chairs.errors import TampChairsError
from tamp_chairs.posture import GraspMode

__all__ = ["SymbolicAction", "SymbolicError", "SymbolicState", "mode_sequences"]


class SymbolicError(TampChairsError):
    """An action whose precondition does not hold in the state it is applied to."""


@dataclass(frozen=True)
class SymbolicAction:
    """A symbolic action: ``kind`` (approach, grasp, transport, regrasp, rotate, stow, release,
    pull, side_push, park), its ``chair``, the grasp ``mode`` and stance ``variant`` it ends in
    (0: the nominal p1..p3), for a grasp the ``stance`` kind (``grasp``, or ``pull`` /
    ``side_push`` for a hand on the backrest that only moves the chair a short way) and, for a
    re-grasp, the ``from_mode``."""

    kind: str
    chair: str
    mode: GraspMode | None = None
    from_mode: GraspMode | None = None
    variant: int = 0
    stance: str = "grasp"


@dataclass(frozen=True)
class SymbolicState:
    """Chairs ``in_slot``, chairs ``parked`` at a temporary spot, and the ``held`` chair with
    its grasp mode, stance variant and stance kind (``None``: hands free)."""

    in_slot: frozenset[str] = frozenset()
    held: tuple[str, GraspMode, int] | None = None
    stance: str = "grasp"
    parked: frozenset[str] = frozenset()

    def apply(self, a: SymbolicAction) -> SymbolicState:
        """The state after ``a``.

        Raises:
            SymbolicError: the precondition of ``a`` does not hold.
        """

        def need(ok: bool, why: str) -> None:
            if not ok:
                raise SymbolicError(f"{a.kind}({a.chair}): {why} in {self}")

        holding = self.held is not None and self.held[0] == a.chair
        if a.kind == "approach":
            need(self.held is None, "the hands are not free")
            need(a.chair not in self.in_slot, "the chair is already in its slot")
            return self
        if a.kind == "grasp":
            need(self.held is None and a.mode is not None, "the hands are not free")
            need(a.chair not in self.in_slot, "the chair is already in its slot")
            assert a.mode is not None
            return replace(self, held=(a.chair, a.mode, a.variant), stance=a.stance)
        need(holding, "the chair is not held")
        assert self.held is not None
        mode, variant = self.held[1], self.held[2]
        if a.kind in ("pull", "side_push"):
            need(self.stance == a.kind, f"a {a.kind} needs the hand in a {a.kind} stance")
            return self
        if a.kind == "release":
            return replace(self, held=None, stance="grasp")
        need(self.stance == "grasp", f"the hand is in a {self.stance} stance (release first)")
        if a.kind == "transport":
            return self
        if a.kind == "park":
            return replace(self, parked=self.parked | {a.chair})
        if a.kind == "regrasp":
            need(
                a.from_mode is mode
                and a.mode is not None
                and (a.mode, a.variant) != (mode, variant),
                "a re-grasp must change the held mode or stance",
            )
            assert a.mode is not None
            return replace(self, held=(a.chair, a.mode, a.variant))
        if a.kind == "rotate":
            need(mode.one_arm, "only a one-arm stow turns the chair first")
            return self
        if a.kind == "stow":
            need(a.mode is mode, "stowing in a mode the chair is not held in")
            need(variant == 0, "stowing from an extra stance (re-grasp to p1..p3 first)")
            return replace(self, in_slot=self.in_slot | {a.chair}, parked=self.parked - {a.chair})
        raise SymbolicError(f"unknown action {a.kind!r}")

    def run(self, actions: Iterable[SymbolicAction]) -> SymbolicState:
        """The state after all ``actions`` in order."""
        state = self
        for a in actions:
            state = state.apply(a)
        return state


def mode_sequences(start: GraspMode, max_regrasps: int = 1) -> list[list[GraspMode]]:
    """Grasp-mode sequences a chair grasped in ``start`` may be carried with, preferred first:
    with a re-grasp to two arms first (the paper's preference), then ``start`` throughout, then
    any other switch.  A path in the mode-switch graph (every mode to every other mode)."""
    graph = nx.complete_graph(list(GraspMode), create_using=nx.DiGraph)
    seqs: list[list[GraspMode]] = [[start]]
    for target in GraspMode:
        if target is start:
            continue
        seqs.extend(list(p) for p in nx.all_simple_paths(graph, start, target, cutoff=max_regrasps))

    def rank(seq: Sequence[GraspMode]) -> tuple[int, int]:
        ends_two = seq[-1] is GraspMode.TWO_ARM
        return (0 if ends_two and len(seq) > 1 else 1 if len(seq) == 1 else 2, len(seq))

    return sorted(seqs, key=rank)
