"""The content of ``report.json``: one :class:`SolveReport` with a :class:`ChairReport` per
chair, built from a sequencing result and filled in as the solve goes on (verification, the
times of the outputs); :meth:`SolveReport.to_json` gives the file's content."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.sequencer import ChairOutcome, ChairStatus, RefineFailure, SequenceResult

__all__ = ["ChairReport", "SolveReport"]


@dataclass
class ChairReport:
    """One chair of the report.

    Attributes:
        id, slot: the chair and the slot it is assigned to.
        status: arranged or failed (by the plan).
        modes: the grasp modes used, in order; ``regrasps``, ``fallbacks`` (OMPL) counted.
        candidates: the grasp and stow candidates used (``grasp``, ``stow`` -> label).
        final_pose: where the plan leaves the chair.
        position_error_m, yaw_error_rad: its distance from its slot [m, rad].
        failure: why it failed (``None`` when arranged).
        verification: the physics check's verdict on it (its entry of
            ``Verification.to_json()``); ``verified`` once the check ran.
    """

    id: str
    slot: str
    status: ChairStatus
    modes: list[str]
    regrasps: int
    fallbacks: int
    candidates: dict[str, str]
    final_pose: Pose2
    position_error_m: float
    yaw_error_rad: float
    failure: RefineFailure | None = None
    verification: dict[str, Any] | None = None
    verified: bool = False

    @classmethod
    def of(cls, outcome: ChairOutcome, slot: Pose2) -> ChairReport:
        """The report of ``outcome`` for a chair assigned to the slot at ``slot``."""
        return cls(
            outcome.chair,
            outcome.slot,
            outcome.status,
            list(outcome.modes),
            outcome.regrasps,
            outcome.fallbacks,
            dict(outcome.candidates),
            outcome.final_pose,
            outcome.final_pose.distance(slot),
            outcome.final_pose.yaw_error(slot),
            outcome.failure,
        )

    def to_json(self) -> dict[str, Any]:
        """The chair's entry in ``report.json``: its fields, the pose and errors rounded to
        1e-6, and on failure a one-line ``reason`` beside the ``failure`` tree."""
        out: dict[str, Any] = {
            "id": self.id,
            "slot": self.slot,
            "status": self.status.value,
            "modes": self.modes,
            "regrasps": self.regrasps,
            "fallbacks": self.fallbacks,
            "candidates": self.candidates,
            "final_pose": [round(v, 6) for v in self.final_pose.as_list()],
            "position_error_m": round(self.position_error_m, 6),
            "yaw_error_rad": round(self.yaw_error_rad, 6),
        }
        if self.failure is not None:
            out["reason"] = self.failure.line()
            out["failure"] = self.failure.to_json()
        if self.verified:
            out["verification"] = self.verification
        return out


@dataclass
class SolveReport:
    """The whole report of a solve.

    Attributes:
        success: every chair arranged (and verified, when verification ran), and the run
            complete.
        domain, domain_file, seed: the room.
        planner, scorer, sequencer: the plugins' names.
        grasp_modes: grasp mode -> how many grasps used it.
        plan_duration_s: the plan's duration, the robot time [s]; ``base_path_length_m`` the
            base's path [m], of it ``travel_empty_m`` with the hands free and
            ``travel_carrying_m`` holding a chair [m].
        order: the chairs in the order the plan arranges them, each with its slot, the robot
            time the sequencer predicted for it and the time the plan spends on it [s].
        chairs: one report per chair, in the domain's order.
        timings: wall time per phase [s].
        verified: whether physics verification was asked for; ``verification`` its summary.
        complete: whether every output was written; ``interrupted_in`` the phase that was not.
    """

    success: bool
    domain: str
    domain_file: str | None
    planner: str
    scorer: str
    sequencer: str
    seed: int
    grasp_modes: dict[str, int]
    plan_duration_s: float
    base_path_length_m: float
    chairs: list[ChairReport]
    timings: dict[str, float]
    travel_empty_m: float = 0.0
    travel_carrying_m: float = 0.0
    order: list[dict[str, Any]] = field(default_factory=list)
    verified: bool = False
    verification: dict[str, Any] | None = None
    complete: bool = False
    interrupted_in: str | None = None

    @classmethod
    def of(
        cls,
        domain: Domain,
        result: SequenceResult,
        plugins: Mapping[str, str],
        timings: Mapping[str, float],
    ) -> SolveReport:
        """The report of sequencing ``domain`` into ``result`` with the ``plugins``
        (``planner``, ``scorer``, ``sequencer`` -> name); ``timings`` rounded to 1e-4 s."""
        chairs = [ChairReport.of(o, domain.slots[o.slot].pose) for o in result.outcomes.values()]
        modes: dict[str, int] = {}
        for a in result.plan.actions:
            if a.type == "grasp" and a.mode:
                modes[a.mode] = modes.get(a.mode, 0) + 1
        traj = result.plan.trajectory
        empty = carrying = 0.0
        for k, (p, q) in enumerate(itertools.pairwise(traj.base)):
            step = math.hypot(q[0] - p[0], q[1] - p[1])
            if traj.held[k + 1] is None:
                empty += step
            else:
                carrying += step
        length = empty + carrying
        return cls(
            success=result.success,
            domain=domain.name,
            domain_file=domain.source,
            planner=plugins["planner"],
            scorer=plugins["scorer"],
            sequencer=plugins["sequencer"],
            seed=domain.seed,
            grasp_modes=modes,
            plan_duration_s=round(traj.t[-1], 3) if traj.t else 0.0,
            base_path_length_m=round(length, 3),
            chairs=chairs,
            timings={k: round(v, 4) for k, v in timings.items()},
            travel_empty_m=round(empty, 3),
            travel_carrying_m=round(carrying, 3),
            order=[e.to_json() for e in result.order],
        )

    @property
    def chairs_total(self) -> int:
        """How many chairs the room has."""
        return len(self.chairs)

    @property
    def chairs_arranged(self) -> int:
        """How many chairs the plan arranges."""
        return sum(1 for c in self.chairs if c.status is ChairStatus.ARRANGED)

    def attach_verification(self, verification: Mapping[str, Any]) -> None:
        """Put a verification (``Verification.to_json()``) in: each chair's verdict, the
        summary, and ``success`` = planned and verified."""
        for chair in self.chairs:
            chair.verification = verification["chairs"].get(chair.id)
            chair.verified = True
        self.verification = {k: v for k, v in verification.items() if k != "chairs"}
        self.verified = True
        self.success = bool(self.success and verification["success"])

    def interrupted(self, phase: str) -> None:
        """Mark the run as stopped in ``phase`` (the outputs so far are written)."""
        self.complete, self.interrupted_in, self.success = False, phase, False

    def to_json(self) -> dict[str, Any]:
        """The content of ``report.json``."""
        out: dict[str, Any] = {
            "success": self.success,
            "domain": self.domain,
            "domain_file": self.domain_file,
            "planner": self.planner,
            "scorer": self.scorer,
            "sequencer": self.sequencer,
            "seed": self.seed,
            "chairs_total": self.chairs_total,
            "chairs_arranged": self.chairs_arranged,
            "grasp_modes": self.grasp_modes,
            "plan_duration_s": self.plan_duration_s,
            "base_path_length_m": self.base_path_length_m,
            "travel_empty_m": self.travel_empty_m,
            "travel_carrying_m": self.travel_carrying_m,
            "order": self.order,
            "chairs": [c.to_json() for c in self.chairs],
            "timings": dict(self.timings),
            "verified": self.verified,
        }
        if self.verification is not None:
            out["verification"] = self.verification
        out["complete"] = self.complete
        if self.interrupted_in is not None:
            out["interrupted_in"] = self.interrupted_in
        return out
