"""Why a chair could not be refined, as a value: the stage that failed, the candidate it was
tried with, its status, the bodies in the way and the failures of the alternatives beneath it.

A refinement backtracks over grasp candidates, mode sequences, stow candidates, turns and
re-grasp points; each alternative that fails leaves a :class:`RefineFailure`, and the one for
the chair holds them all as its ``children``.  :meth:`RefineFailure.line` renders the tree as
one short line for people; ``report.json`` keeps the whole tree (:meth:`RefineFailure.to_json`).
"""

from __future__ import annotations

import enum
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeAlias

from tamp_chairs.motion import PathResult
from tamp_chairs.planning import Status
from tamp_chairs.posture import Selection
from tamp_chairs.posture.selection import Exclusion

if TYPE_CHECKING:
    from tamp_chairs.wholebody import WholeBodyResult, WholeBodyStatus

__all__ = ["FailureStatus", "RefineFailure", "Stage"]


class Stage(enum.Enum):
    """The step of a chair's refinement that failed."""

    CHAIR = "chair"
    """The chair as a whole: every grasp candidate failed (``children``), or the budget ran
    out before it was tried."""
    GRASP_SELECTION = "grasp selection"
    """Posture selection around the chair: no grasp candidate is free (``children``: one per
    excluded candidate)."""
    GRASP = "grasp"
    """One grasp candidate: the whole-body QP does not reach it, or every way to carry the
    chair from it failed (``children``)."""
    APPROACH = "approach"
    """The base's path to the grasp candidate."""
    CARRY = "carry"
    """One sequence of grasp modes (``mode``: ``right -> two_arm``) from a grasp."""
    STOW_SELECTION = "stow selection"
    """Posture selection at the slot: no stow candidate of the mode is free."""
    TRANSPORT = "transport"
    """The base's path carrying the chair to the front of its slot (or toward it)."""
    TURN = "turn"
    """The in-place turn of a chair held with one hand toward the table."""
    PUSH = "push"
    """The base's straight push of the chair into the slot."""
    ARM_PUSH = "arm push"
    """The last part of the stow, pushed by the arms and waist."""
    REGRASP = "regrasp"
    """The switch to another grasp mode on the way."""

    REPOSITION = "reposition"
    """A pull or side push of the chair before the grasp, where no grasp stance worked
    (``children``: each stance and distance tried)."""

    PARK = "park"
    """Carrying a chair that is in another chair's way to a temporary spot."""


class FailureStatus(enum.Enum):
    """How a stage failed when no planner or whole-body solver says it (those give their own
    :class:`~tamp_chairs.planning.Status` or :class:`~tamp_chairs.wholebody.WholeBodyStatus`)."""

    ALL_FAILED = "all_failed"
    """Every alternative beneath failed (see ``children``)."""
    NO_CANDIDATE = "no_candidate"
    """No candidate of the stage is free (``children``: each excluded candidate)."""
    COLLIDES = "collides"
    """A posture or a fixed path hits the ``blocking`` bodies."""
    OUTSIDE_ROOM = "outside_room"
    """A posture reaches outside the room."""
    OTHER_MODES_ONLY = "other_modes_only"
    """Stow candidates are free, but none of the mode the chair is held in."""
    NOT_ALLOWED = "not_allowed"
    """The options rule it out (``detail`` says which)."""
    NO_ROOM = "no_room"
    """The clearance never allows the re-grasp along the way."""
    BUDGET_EXHAUSTED = "budget_exhausted"
    """The solve's time budget ran out."""


if TYPE_CHECKING:
    #: What a failure's ``status`` can be.
    AnyStatus: TypeAlias = FailureStatus | Status | WholeBodyStatus


@dataclass(frozen=True)
class RefineFailure:
    """One failed stage of a chair's refinement.

    Attributes:
        stage: the step that failed.
        status: how (the planner's or the QP's own status where one of them said no).
        candidate: the grasp or stow candidate it was tried with (``p1``, ``p2.1``, ...).
        mode: the grasp mode, or the mode sequence of a :attr:`Stage.CARRY`.
        blocking: the bodies in the way (obstacle ids), where known.
        detail: the planner's or the solver's own message, for people (never parsed).
        children: the failures of the alternatives tried beneath this stage, in order.
    """

    stage: Stage
    status: AnyStatus
    candidate: str | None = None
    mode: str | None = None
    blocking: tuple[str, ...] = ()
    detail: str = ""
    children: tuple[RefineFailure, ...] = ()

    # -- building ------------------------------------------------------------------------------
    @classmethod
    def of_motion(
        cls, stage: Stage, result: PathResult, candidate: str | None = None
    ) -> RefineFailure:
        """The failure of a planned or checked base path ``result`` (a path that a check found
        colliding is :attr:`FailureStatus.COLLIDES`; the planner's status otherwise)."""
        status: AnyStatus = result.status
        if result.status is Status.INFEASIBLE and result.blocking:
            status = FailureStatus.COLLIDES
        return cls(stage, status, candidate, blocking=result.blocking, detail=result.message)

    @classmethod
    def of_qp(
        cls,
        stage: Stage,
        result: WholeBodyResult | None,
        candidate: str | None = None,
        mode: str | None = None,
    ) -> RefineFailure:
        """The failure of a whole-body solve (``None``: no solver to do it)."""
        if result is None:
            why = "no whole-body solver"
            return cls(stage, FailureStatus.NOT_ALLOWED, candidate, mode, detail=why)
        detail = f"hand error {result.pos_err_m * 1e3:.1f} mm, {result.rot_err_rad:.3f} rad"
        return cls(stage, result.status, candidate, mode, detail=detail)

    @classmethod
    def of_selection(
        cls, stage: Stage, selection: Selection, mode: str | None = None
    ) -> RefineFailure:
        """No candidate of ``selection`` (of grasp ``mode``, if given) is free: one child per
        excluded candidate; none excluded: only candidates of other modes are free."""

        def why(ex: Exclusion) -> AnyStatus:
            if ex.unreachable:
                return Status.UNREACHABLE
            return FailureStatus.OUTSIDE_ROOM if ex.outside_room else FailureStatus.COLLIDES

        children = tuple(
            cls(
                stage,
                why(ex),
                ex.candidate.label,
                ex.candidate.mode.value,
                blocking=ex.blocking,
            )
            for ex in selection.excluded
        )
        status = FailureStatus.NO_CANDIDATE if children else FailureStatus.OTHER_MODES_ONLY
        return cls(stage, status, mode=mode, children=children)

    @classmethod
    def of_all(
        cls,
        stage: Stage,
        children: list[RefineFailure],
        candidate: str | None = None,
        mode: str | None = None,
        status: FailureStatus = FailureStatus.ALL_FAILED,
    ) -> RefineFailure:
        """Every alternative beneath ``stage`` failed (``children``), or ``status`` stopped
        the search (the budget ran out)."""
        return cls(stage, status, candidate, mode, children=tuple(children))

    # -- reading -------------------------------------------------------------------------------
    def walk(self) -> Iterator[RefineFailure]:
        """This failure and every failure beneath it, depth first."""
        yield self
        for c in self.children:
            yield from c.walk()

    @property
    def blocked_by(self) -> tuple[str, ...]:
        """Every body named in the way anywhere in the tree, sorted."""
        return tuple(sorted({b for f in self.walk() for b in f.blocking}))

    def line(self) -> str:
        """One short line: the first alternative's chain of stages down to what stopped it,
        what blocked it, and how many alternatives failed in all (``grasp p3 (left) > carry
        left > stow selection p1 (two_arm): collides with c1; 28 more alternatives failed``)."""
        chain, f = [], self
        while True:
            nxt = f.children[0] if f.children else None
            if f.stage is not Stage.CHAIR and (nxt is None or nxt.stage is not f.stage):
                chain.append(f._label())
            if nxt is None:
                break
            f = nxt
        what = str(f.status.value).replace("_", " ")
        if f.status is Status.UNREACHABLE and f.blocking:
            what += ", enclosed by " + ", ".join(f.blocking)
        elif f.blocking:
            what += " with " + ", ".join(f.blocking)
        elif f.detail:
            what += f" ({f.detail})"
        more = sum(1 for g in self.walk() if not g.children) - 1
        head = " > ".join(chain)
        return (
            (f"{head}: " if head else "")
            + what
            + (f"; {more} more alternatives failed" if more > 0 else "")
        )

    def _label(self) -> str:
        out = self.stage.value
        if self.candidate:
            out += f" {self.candidate}"
        if self.mode:
            out += f" {self.mode}" if self.stage is Stage.CARRY else f" ({self.mode})"
        return out

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready tree (``stage``, ``status``, ``candidate``, ``mode``, ``blocking``,
        ``detail``, ``children``)."""
        return {
            "stage": self.stage.value,
            "status": str(self.status.value),
            "candidate": self.candidate,
            "mode": self.mode,
            "blocking": list(self.blocking),
            "detail": self.detail,
            "children": [c.to_json() for c in self.children],
        }
