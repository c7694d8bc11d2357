"""The whole-body solver role: an abstract base class, its result and its status.

A whole-body solver moves the arms (and, when asked, the waist and the lifter) of the robot from
a start configuration until the hands' grasp frames reach their targets.  It always answers with
a :class:`WholeBodyResult`; failing to reach a target is a status, not an exception.
"""

from __future__ import annotations

import abc
import enum
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from tamp_chairs.errors import ConfigError
from tamp_chairs.plugin import OptionsT, Plugin
from tamp_chairs.robot import SIDES, AeroRobot

__all__ = [
    "ARMS",
    "ARMS_WAIST_LIFT",
    "WholeBodyProblem",
    "WholeBodyResult",
    "WholeBodySolver",
    "WholeBodyStatus",
]

FloatArray = NDArray[np.float64]

#: the active groups for grasping (the paper: only the arms move)
ARMS: tuple[str, ...] = ("left_arm", "right_arm")
#: the active groups for stowing (arms, waist and lifter)
ARMS_WAIST_LIFT: tuple[str, ...] = ("left_arm", "right_arm", "waist", "lift")


class WholeBodyStatus(enum.Enum):
    """How a whole-body solve ended."""

    SUCCESS = "success"
    """Every hand is within the position and rotation tolerances of its target."""
    MAX_ITERATIONS = "max_iterations"
    """The iteration cap was reached while the error was still going down."""
    UNREACHABLE = "unreachable"
    """The error stopped going down above the tolerance (limits or reach): the target is out
    of reach from this base pose with these groups."""
    SOLVER_FAILED = "solver_failed"
    """The QP solver reported a failure."""
    INVALID_START = "invalid_start"
    """The start configuration is outside the joint limits or not finite."""


@dataclass(frozen=True)
class WholeBodyProblem:
    """A whole-body problem as :meth:`WholeBodySolver.solve` checked it.

    Attributes:
        q0: the start configuration ``(nq,)`` [rad or m] (the solver's own copy).
        targets: side -> target pose of that hand's grasp frame in the base frame.
        sides: the hands of ``targets``, left first.
        groups: the joint groups that may move (known groups); the others stay at ``q0``.
    """

    q0: FloatArray
    targets: Mapping[str, pin.SE3]
    sides: tuple[str, ...]
    groups: tuple[str, ...]


@dataclass(frozen=True)
class WholeBodyResult:
    """The answer of a whole-body solver.

    Attributes:
        status: how it ended.
        waypoints: joint positions ``(K, nq)`` [rad or m], the start first, one row per
            iteration (``K = iterations + 1``); each step respects the per-step limits.
        pos_err_m: the largest final hand position error over the targets [m].
        rot_err_rad: the largest final hand rotation error over the targets [rad].
        iterations: QP iterations done.
        time_s: wall time of the solve [s].
        errors: side -> (position error [m], rotation error [rad]) at the end.
        message: a line for logs and reports.
    """

    status: WholeBodyStatus
    waypoints: FloatArray
    pos_err_m: float
    rot_err_rad: float
    iterations: int
    time_s: float
    errors: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    message: str = ""

    def __bool__(self) -> bool:
        return self.status is WholeBodyStatus.SUCCESS

    @property
    def q(self) -> FloatArray:
        """The final configuration ``(nq,)``."""
        out: FloatArray = self.waypoints[-1]
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (without the waypoints)."""
        return {
            "status": self.status.value,
            "pos_err_m": self.pos_err_m,
            "rot_err_rad": self.rot_err_rad,
            "iterations": self.iterations,
            "time_s": self.time_s,
            "errors": {k: list(v) for k, v in self.errors.items()},
            "message": self.message,
        }


class WholeBodySolver(Plugin[OptionsT], abc.ABC):
    """A solver that drives the hands' grasp frames to targets (the plugin role ``wholebody``).

    Subclasses set ``name`` (and optionally ``Options``), implement :meth:`reach` and register
    with ``@register("wholebody")``; they are built like every plugin, ``cls(options,
    robot=...)`` (:func:`tamp_chairs.registry.create`).  :meth:`solve` checks the input and
    calls :meth:`reach`.

    Args:
        options: see :class:`~tamp_chairs.plugin.Plugin`.
        robot: the robot model whose hands it drives.
    """

    def __init__(self, options: Any = None, *, robot: AeroRobot) -> None:
        super().__init__(options)
        self.robot = robot

    def solve(
        self,
        q0: FloatArray,
        targets: Mapping[str, pin.SE3],
        groups: Sequence[str] = ARMS,
    ) -> WholeBodyResult:
        """Move from ``q0`` until the grasp frames reach ``targets``.

        Args:
            q0: the start configuration ``(nq,)`` [rad or m].
            targets: side (left, right) -> target pose of that hand's grasp frame in the base
                frame; one or both hands.
            groups: the joint groups that may move (see :data:`ARMS`, :data:`ARMS_WAIST_LIFT`);
                the others stay at ``q0``.

        Raises:
            ConfigError: an unknown side or group, or ``q0`` of the wrong size.
        """
        q = np.array(q0, dtype=float).reshape(-1)
        if q.shape != (self.robot.nq,):
            raise ConfigError(f"q0 must have {self.robot.nq} entries, got {np.shape(q0)}")
        if not targets:
            raise ConfigError("no hand targets given")
        for side in targets:
            if side not in SIDES:
                raise ConfigError(f"unknown hand {side!r}; expected one of: {', '.join(SIDES)}")
        self.robot.joints.group_indices(groups)
        sides = tuple(s for s in SIDES if s in targets)
        return self.reach(WholeBodyProblem(q, targets, sides, tuple(groups)))

    @abc.abstractmethod
    def reach(self, problem: WholeBodyProblem) -> WholeBodyResult:
        """Move from ``problem.q0`` until the grasp frames of its ``sides`` reach its
        ``targets``, moving only the joints of its ``groups``."""
