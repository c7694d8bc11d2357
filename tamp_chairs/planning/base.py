"""The base-planner contract, OMPL's in miniature: a problem, a budget, a result with a status."""

from __future__ import annotations

import abc
import enum
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.plugin import OptionsT, Plugin

__all__ = [
    "BasePlanner",
    "Budget",
    "HeldChair",
    "MotionProblem",
    "MotionResult",
    "MotionStats",
    "PlannerRun",
    "Stall",
    "Status",
    "endpoint_failure",
]


class Status(enum.Enum):
    """How a planner ended (OMPL's PlannerStatus, plus DEADLOCK for local methods and
    UNREACHABLE for a goal that no collision-free motion reaches, proven on a map)."""

    EXACT = "exact"
    APPROXIMATE = "approximate"
    TIMEOUT = "timeout"
    DEADLOCK = "deadlock"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"
    INFEASIBLE = "infeasible"
    UNREACHABLE = "unreachable"

    @property
    def solved(self) -> bool:
        """Whether the status means the goal was reached."""
        return self is Status.EXACT


@dataclass(frozen=True)
class HeldChair:
    """A chair held rigidly by the robot: its ``id``, its ``body`` (chair frame) and its pose
    ``in_base`` in the robot base frame."""

    id: str
    body: Body
    in_base: Pose2

    def pose(self, base: Pose2) -> Pose2:
        """Chair pose for base pose ``base``."""
        return base @ self.in_base

    def base_for(self, chair: Pose2) -> Pose2:
        """Base pose that puts the chair at ``chair``."""
        return chair @ self.in_base.inverse()


@dataclass(frozen=True)
class MotionProblem:
    """Move the base from ``start`` to ``goal`` through ``world`` (the obstacles, without the
    held chair), carrying ``held`` if given.

    Attributes:
        robot: the robot's body (base frame).
        goal_tolerance: position [m] and heading [rad] tolerances of the goal.
        body: the moving body, pre-built (the robot, or the robot and ``held`` as one), so that
            the same object is queried on every call and the collision world reuses its
            shapes; ``None`` builds it from ``robot`` and ``held``.
        local_m: the motion is local (a replan of the rest of a motion from where it really
            is): a planner may look for it within this far [m] of the box that holds the
            start and the goal first, and over the whole room only where none lies there
            (``None``: over the whole room; planners may ignore it).
        first_try: the caller will ask again later if no path is found (a sequencer's pass
            that defers a chair after a few refused paths): a planner may leave out its
            costliest last resorts and answer ``TIMEOUT`` with ``stats.extra["left_out"]``
            saying what it left out, so that a later, full try decides (planners may ignore
            it).
    """

    world: World
    robot: Body
    start: Pose2
    goal: Pose2
    held: HeldChair | None = None
    goal_tolerance: tuple[float, float] = (0.005, math.radians(0.5))
    body: Body | None = None
    local_m: float | None = None
    first_try: bool = False

    def __post_init__(self) -> None:
        if self.local_m is not None and not self.local_m >= 0:
            raise ValueError(f"local_m must be >= 0 m or None, got {self.local_m}")

    def moving_body(self) -> Body:
        """The body that moves: ``body`` when given, else the robot, or the robot and its held
        chair as one."""
        if self.body is not None:
            return self.body
        if self.held is None:
            return self.robot
        return self.robot.merged(self.held.body, self.held.in_base, f"robot+{self.held.id}")

    def at_goal(self, pose: Pose2) -> bool:
        """Whether ``pose`` is within the goal tolerance."""
        return pose.distance(self.goal) <= self.goal_tolerance[0] and (
            pose.yaw_error(self.goal) <= self.goal_tolerance[1]
        )


class Budget:
    """How much a planner may spend: wall time [s] and iterations, and a cancel flag.

    Budgets compose with ``&`` (the result expires when either does) and are cancellable from
    another thread with :meth:`cancel`.  Iterations are the deterministic limit: a planner that
    stops by them stops the same way on any machine.  Wall time is a safety cap (the solve's
    ``time_limit_s``, the motion layer's ``motion_time_s``): a plan that a cap in seconds cut
    short may differ from run to run.
    """

    def __init__(self, time_s: float = math.inf, max_iterations: int | None = None) -> None:
        if not time_s > 0:
            raise ValueError(f"Budget.time_s must be positive, got {time_s}")
        if max_iterations is not None and max_iterations < 1:
            raise ValueError(f"Budget.max_iterations must be >= 1, got {max_iterations}")
        self.time_s = time_s
        self.max_iterations = max_iterations
        self._cancel = threading.Event()
        self._deadline = time.monotonic() + time_s
        self._parents: tuple[Budget, ...] = ()

    def __and__(self, other: Budget) -> Budget:
        both = Budget()
        both._parents = (self, other)
        return both

    def cancel(self) -> None:
        """Make the budget expire now."""
        self._cancel.set()

    def remaining_s(self) -> float:
        """Seconds left [s] (``inf`` when unlimited)."""
        if self._cancel.is_set():
            return 0.0
        own = self._deadline - time.monotonic()
        return min([own, *(p.remaining_s() for p in self._parents)])

    def expired(self, iterations: int = 0) -> bool:
        """Whether the time is up, the budget was cancelled, or ``iterations`` reached the cap."""
        if self._cancel.is_set() or time.monotonic() > self._deadline:
            return True
        if self.max_iterations is not None and iterations >= self.max_iterations:
            return True
        return any(p.expired(iterations) for p in self._parents)


@dataclass
class MotionStats:
    """What a planner spent: iterations, similarity-threshold raises, collision checks, time."""

    iterations: int = 0
    threshold_raises: int = 0
    collision_checks: int = 0
    time_s: float = 0.0
    fallbacks: int = 0
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class MotionResult:
    """A planner's answer: ``status``, the ``path`` of base poses (start first) and ``stats``.

    Truthy only when the goal was reached.  ``message`` says why not, otherwise.
    """

    status: Status
    path: tuple[Pose2, ...]
    stats: MotionStats
    message: str = ""

    def __bool__(self) -> bool:
        return self.status.solved


class Stall:
    """The progress watch of a step-by-step planner: stalled once the distance to the target
    has not shrunk by ``progress`` [m] in more than ``window`` steps."""

    def __init__(self, window: int, progress: float) -> None:
        self.window, self.progress = window, progress
        self._best, self._since = math.inf, 0

    def stalled(self, dist: float) -> bool:
        """Count one step at ``dist`` [m] from the target; whether the planner has stalled."""
        if dist < self._best - self.progress:
            self._best, self._since = dist, 0
            return False
        self._since += 1
        return self._since > self.window


def endpoint_failure(
    problem: MotionProblem, valid: Callable[[Pose2], bool]
) -> tuple[Status, str] | None:
    """``INVALID_START`` or ``INVALID_GOAL`` with the obstacles hit when the start or the goal of
    ``problem`` is not ``valid``; ``None`` when both are."""
    body = problem.moving_body()
    ends = (
        (problem.start, Status.INVALID_START, "start"),
        (problem.goal, Status.INVALID_GOAL, "goal"),
    )
    for pose, status, what in ends:
        if not valid(pose):
            hits = ", ".join(problem.world.collision.collisions(body, pose)) or "the room bounds"
            return status, f"{what} collides with {hits}"
    return None


class PlannerRun:
    """One planner call's bookkeeping: times it, counts its collision checks, and ends it with a
    :class:`MotionResult` (so every planner reports its statistics the same way)."""

    def __init__(self, problem: MotionProblem) -> None:
        self.problem = problem
        self.stats = MotionStats()
        self._coll = problem.world.collision
        self._checks0 = self._coll.checks
        self._t0 = time.perf_counter()

    def end(self, status: Status, path: list[Pose2], message: str = "") -> MotionResult:
        """The result, with the time [s] and the collision checks spent so far."""
        self.stats.time_s = time.perf_counter() - self._t0
        self.stats.collision_checks = self._coll.checks - self._checks0
        return MotionResult(status, tuple(path), self.stats, message)

    def check_endpoints(self, valid: Callable[[Pose2], bool]) -> MotionResult | None:
        """An ``INVALID_START``/``INVALID_GOAL`` result if the start or goal is not ``valid``."""
        bad = endpoint_failure(self.problem, valid)
        return None if bad is None else self.end(bad[0], [self.problem.start], bad[1])


class BasePlanner(Plugin[OptionsT], abc.ABC):
    """A base-motion planner plugin (role ``planner``).

    Subclasses set ``name`` and optionally ``Options`` (a frozen dataclass), implement
    :meth:`search` and register with ``@tamp_chairs.registry.register("planner")``.

    :meth:`solve` is a template method: it starts a :class:`PlannerRun` (the time and the
    collision checks), answers ``INVALID_START``/``INVALID_GOAL`` when an endpoint fails
    :meth:`validity`, and otherwise hands the problem to :meth:`search`, which does only the
    planner's own search and ends with ``run.end(...)``.  A planner that overrides ``solve``
    itself (the API before the template) keeps working; it then needs no ``search``.
    """

    def __init__(self, options: Any = None) -> None:
        cls = type(self)
        if cls.solve is BasePlanner.solve and cls.search is BasePlanner.search:
            raise TypeError(
                f"planner {cls.__qualname__} implements neither search() nor solve(); "
                "implement search(problem, budget, run)"
            )
        super().__init__(options)

    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        """Plan a path for ``problem`` within ``budget``; never raise on planning failure.

        Checks the start and the goal with :meth:`validity`, then calls :meth:`search`.
        """
        run = PlannerRun(problem)
        bad = run.check_endpoints(self.validity(problem))
        if bad is not None:
            return bad
        return self.search(problem, budget, run)

    def validity(self, problem: MotionProblem) -> Callable[[Pose2], bool]:
        """The test a start or a goal must pass: the moving body is free of collisions.
        Override it to test more (the room bounds, say)."""
        coll, body = problem.world.collision, problem.moving_body()
        return lambda pose: not coll.in_collision(body, pose)

    def search(self, problem: MotionProblem, budget: Budget, run: PlannerRun) -> MotionResult:
        """The planner's search from a valid start to a valid goal, within ``budget``; its
        answer is ``run.end(status, path, message)`` (the stats are ``run.stats``)."""
        raise NotImplementedError(f"planner {type(self).__qualname__} implements no search()")
