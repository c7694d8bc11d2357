"""What the physics verification found: per-chair verdicts and the contacts that were
collisions (plain data, no SAPIEN import)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["ChairExecution", "ChairVerification", "Collision", "Verification"]


def _r(v: float, nd: int = 6) -> float:
    return round(float(v), nd)


@dataclass
class Collision:
    """One collision episode: two bodies in contact over consecutive checks.

    Attributes:
        time: when the contact began [s of plan time].
        bodies: the two bodies by domain id (chair ``c3``, table ``T2``, wall ``wall_north``,
            ``robot``).
        links: the links or parts that touched (``robot`` link names, chair parts such as
            ``backrest`` or ``wheel_2``, ``top`` or ``leg_1`` of a table), same order.
        impulse: total contact impulse over the episode [N s].
        duration_s: how long it lasted [s]. penetration_m: the deepest overlap [m] (0 if none).
    """

    time: float
    bodies: tuple[str, str]
    links: tuple[str, str]
    impulse: float
    duration_s: float = 0.0
    penetration_m: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data."""
        return {
            "time": _r(self.time, 4),
            "bodies": list(self.bodies),
            "links": list(self.links),
            "impulse": _r(self.impulse),
            "duration_s": _r(self.duration_s, 4),
            "penetration_m": _r(self.penetration_m),
        }


@dataclass
class ChairExecution:
    """How closed-loop execution went for one chair (:mod:`~tamp_chairs.verify.closed_loop`).

    Attributes:
        replans: the replans of its motion that were spliced in. failed_replans: those the
            planner found no path for (the motion went on as it was).
        max_deviation_m, max_deviation_rad: the largest error of the held chair against its
            reference [m, rad].
        pushed: whether a push disturbed it.
        replan_times: when each replan was made [s of simulated time]; replan_causes: why
            (``grip``, ``deviation``, ``contact``, joined by ``+``).
        put_back: how many times it was found out of its slot after the plan and put back.
    """

    replans: int = 0
    failed_replans: int = 0
    max_deviation_m: float = 0.0
    max_deviation_rad: float = 0.0
    pushed: bool = False
    replan_times: list[float] = field(default_factory=list)
    replan_causes: list[str] = field(default_factory=list)
    put_back: int = 0

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data (the chair's ``execution`` object in ``report.json``)."""
        return {
            "replans": self.replans,
            "failed_replans": self.failed_replans,
            "max_deviation_m": _r(self.max_deviation_m),
            "max_deviation_rad": _r(self.max_deviation_rad),
            "pushed": self.pushed,
            "replan_times": [_r(t, 3) for t in self.replan_times],
            "replan_causes": list(self.replan_causes),
            "put_back": self.put_back,
        }


@dataclass
class ChairVerification:
    """The verdict on one chair.

    Success needs all of: the start pose collides with nothing (``start_collides`` false); the
    chair ends in its slot (``position_error_m`` and ``yaw_error_rad`` within tolerance and
    ``seat_under_top``); no collision on the way (``collisions`` empty); upright (``tipped``
    false) and ``at_rest`` at the end.

    Attributes:
        chair: the chair id. slot: its slot id. moved: whether the plan moves it.
        final_pose: the simulated final pose (x [m], y [m], yaw [rad]; yaw of the seat).
        position_error_m, yaw_error_rad: final pose against the slot [m, rad].
        displacement_m: final against start position [m] (a chair the plan does not move
            should stay put).
        max_tilt_rad: the largest tilt of the base seen [rad].
        tracking_error_m, tracking_error_rad: the largest difference between the simulated
            chair and the plan's chair pose while held [m, rad].
        held_contacts: steps in which the robot touched this chair elsewhere than the hands
            while holding it (reported, not a collision: the issue's collisions are with
            tables, walls and other chairs).
        reason: why it failed (empty on success).
    """

    chair: str
    slot: str
    success: bool = False
    moved: bool = False
    collisions: list[Collision] = field(default_factory=list)
    start_collides: bool = False
    start_contacts: list[str] = field(default_factory=list)
    tipped: bool = False
    max_tilt_rad: float = 0.0
    at_rest: bool = False
    seat_under_top: bool = False
    final_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    position_error_m: float = 0.0
    yaw_error_rad: float = 0.0
    displacement_m: float = 0.0
    tracking_error_m: float = 0.0
    tracking_error_rad: float = 0.0
    held_contacts: int = 0
    reason: str = ""
    execution: ChairExecution | None = None

    def to_json(self) -> dict[str, Any]:
        """The ``verification`` object of this chair in ``report.json``."""
        return {
            "success": self.success,
            "moved": self.moved,
            "collisions": [c.to_json() for c in self.collisions],
            "start_collides": self.start_collides,
            "start_contacts": list(self.start_contacts),
            "tipped": self.tipped,
            "max_tilt_rad": _r(self.max_tilt_rad),
            "at_rest": self.at_rest,
            "seat_under_top": self.seat_under_top,
            "final_pose": [_r(v) for v in self.final_pose],
            "position_error_m": _r(self.position_error_m),
            "yaw_error_rad": _r(self.yaw_error_rad),
            "displacement_m": _r(self.displacement_m),
            "tracking_error_m": _r(self.tracking_error_m),
            "tracking_error_rad": _r(self.tracking_error_rad),
            "held_contacts": self.held_contacts,
            "reason": self.reason,
            **({} if self.execution is None else {"execution": self.execution.to_json()}),
        }


@dataclass
class Verification:
    """The verdict on a whole plan.

    Attributes:
        success: every chair succeeded and the robot hit nothing.
        chairs: chair id -> :class:`ChairVerification`, in the domain's order.
        robot_collisions: every collision of the robot with tables, walls or chairs (also
            listed under the chair being handled at the time, or the chair hit).
        sim_time_s: simulated time [s]. wall_time_s: wall time of the simulation [s].
        steps: physics steps taken.
        execution: how it was executed (``mode``: open_loop or closed_loop, the disturbances
            drawn, the replans and their planning time); ``None`` for a plain playback.
    """

    success: bool
    chairs: dict[str, ChairVerification]
    robot_collisions: list[Collision] = field(default_factory=list)
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    steps: int = 0
    execution: dict[str, Any] | None = None

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")

    def failures(self) -> dict[str, str]:
        """chair id -> reason, for the chairs that failed."""
        return {cid: c.reason for cid, c in self.chairs.items() if not c.success}

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data: ``chairs`` maps each chair id to the object that goes under that
        chair's ``verification`` key in ``report.json``."""
        return {
            "success": self.success,
            "chairs": {cid: c.to_json() for cid, c in self.chairs.items()},
            "robot_collisions": [c.to_json() for c in self.robot_collisions],
            "sim_time_s": _r(self.sim_time_s, 3),
            "wall_time_s": _r(self.wall_time_s, 3),
            "real_time_factor": _r(self.real_time_factor, 2),
            "steps": self.steps,
            **({} if self.execution is None else {"execution": self.execution}),
        }
