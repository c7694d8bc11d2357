"""Contract checks for plugin authors: run them on your own plugin class in your tests.

.. code-block:: python

    from tamp_chairs.testing import check_planner
    from my_package import MyPlanner

    def test_my_planner_keeps_the_planner_contract() -> None:
        check_planner(MyPlanner)

The same checks run over every registered planner in tamp-chairs' own test suite.
"""

from __future__ import annotations

import dataclasses
import inspect
import time
from typing import Any

from tamp_chairs.geometry import Body, Pose2, World
from tamp_chairs.planning import (
    BasePlanner,
    Budget,
    MotionProblem,
    MotionResult,
    MotionStats,
    Status,
)

__all__ = ["check_planner"]

#: The robot of the contract problems: a box of 0.7 x 0.45 x 1.3 m.
_ROBOT = Body.box("robot", 0.7, 0.45, 1.3)
_START = Pose2(1.5, 1.5, 0.0)
_OPEN_GOAL = Pose2(6.0, 1.5, 0.5)  # in line of sight of the start
_FAR_GOAL = Pose2(6.0, 4.5, 0.0)  # behind the table, seen from the start
_IN_TABLE = Pose2(4.0, 3.0, 0.0)


def _world() -> World:
    """An 8 x 6 m room with walls and one 0.7 x 1.2 m table in its middle."""
    world = World((0, 0, 8, 6))
    for name, (lx, ly, x, y) in {
        "south": (8.2, 0.1, 4, -0.05),
        "north": (8.2, 0.1, 4, 6.05),
        "west": (0.1, 6, -0.05, 3),
        "east": (0.1, 6, 8.05, 3),
        "table": (0.7, 1.2, 4.0, 3.0),
    }.items():
        world.add(name, Body.box(name, lx, ly, 2.0), Pose2(x, y, 0))
    return world


def _require(ok: bool, who: str, rule: str) -> None:
    if not ok:
        raise AssertionError(f"planner {who} breaks the planner contract: {rule}")


def _solve(
    planner: BasePlanner, who: str, start: Pose2, goal: Pose2, budget: Budget, what: str
) -> tuple[MotionResult, float]:
    """Solve one contract problem; check the shape of the answer; return it and the time [s]."""
    problem = MotionProblem(_world(), _ROBOT, start, goal)
    t0 = time.perf_counter()
    try:
        res = planner.solve(problem, budget)
    except Exception as exc:
        raise AssertionError(
            f"planner {who} breaks the planner contract: solve() raised "
            f"{type(exc).__name__}: {exc} ({what}); report failure with a Status instead"
        ) from exc
    elapsed = time.perf_counter() - t0
    _require(
        isinstance(res, MotionResult),
        who,
        f"solve() returned {res!r}, not a MotionResult ({what})",
    )
    _require(isinstance(res.status, Status), who, f"status {res.status!r} is not a Status ({what})")
    _require(
        isinstance(res.path, tuple) and all(isinstance(p, Pose2) for p in res.path),
        who,
        f"path is not a tuple of Pose2 ({what})",
    )
    _require(
        isinstance(res.stats, MotionStats) and res.stats.time_s >= 0,
        who,
        f"stats is not a MotionStats with time_s >= 0 ({what})",
    )
    _require(
        not res.path or res.path[0] == start,
        who,
        f"path starts at {res.path[0] if res.path else None}, not at the start {start} ({what})",
    )
    return res, elapsed


def _check_class(cls: type[BasePlanner]) -> str:
    """Check the class itself; return how to call it in messages."""
    _require(
        isinstance(cls, type) and issubclass(cls, BasePlanner),
        repr(cls),
        "not a subclass of tamp_chairs.planning.BasePlanner",
    )
    who = f"{cls.__qualname__}"
    name = getattr(cls, "name", None)
    _require(isinstance(name, str) and bool(name), who, "no class attribute `name` (a string)")
    who = f"{name!r} ({cls.__qualname__})"
    _require(not inspect.isabstract(cls), who, "abstract: solve() is not implemented")
    _require(
        cls.Options is None
        or (isinstance(cls.Options, type) and dataclasses.is_dataclass(cls.Options)),
        who,
        f"Options is {cls.Options!r}, not None or a dataclass",
    )
    return who


def check_planner(
    cls: type[BasePlanner],
    *,
    options: Any = None,
    time_s: float = 10.0,
    quick_s: float = 1.0,
) -> None:
    """Check that planner class ``cls`` keeps the base-planner contract, on an 8 x 6 m room
    with one table.  One instance answers every problem, as in a run.

    The contract:

    - ``cls`` is a concrete :class:`~tamp_chairs.planning.BasePlanner` with a ``name`` and an
      ``Options`` that is ``None`` or a dataclass; ``cls(options)`` builds it.
    - ``solve`` never raises on planning failure and never returns ``None``: it returns a
      :class:`~tamp_chairs.planning.MotionResult` with a
      :class:`~tamp_chairs.planning.Status`, a tuple of poses that starts at the start (when
      not empty) and stats with a time >= 0.
    - A cancelled or expired budget is answered within ``quick_s`` with ``TIMEOUT`` (or
      ``APPROXIMATE``), not solved.
    - An open goal is solved: ``EXACT``, truthy, the path ends at the goal (within 1e-6 m and
      rad) and is free of collisions.
    - A start or goal inside the table gives ``INVALID_START`` (with the start as path) or
      ``INVALID_GOAL``, falsy.

    Args:
        cls: the planner class (registered or not).
        options: passed to ``cls``; ``None`` takes the defaults of ``cls.Options``.
        time_s: budget of the open problem [s].
        quick_s: how soon a cancelled or expired budget must be answered [s].

    Raises:
        AssertionError: the planner and the rule it breaks.
    """
    who = _check_class(cls)
    try:
        planner = cls(options)
    except Exception as exc:
        raise AssertionError(
            f"planner {who} breaks the planner contract: {cls.__qualname__}({options!r}) "
            f"raised {type(exc).__name__}: {exc}"
        ) from exc

    cancelled = Budget(time_s)
    cancelled.cancel()
    expired = Budget(1e-6)
    while not expired.expired():
        time.sleep(1e-4)
    for label, budget in (("a cancelled budget", cancelled), ("an expired budget", expired)):
        res, elapsed = _solve(planner, who, _START, _FAR_GOAL, budget, label)
        _require(
            not res and res.status in (Status.TIMEOUT, Status.APPROXIMATE),
            who,
            f"{label} gave {res.status.name}, not TIMEOUT or APPROXIMATE",
        )
        _require(
            elapsed <= quick_s,
            who,
            f"{label} was answered in {elapsed:.2f} s, more than {quick_s:g} s",
        )

    what = "an open goal"
    res, _ = _solve(planner, who, _START, _OPEN_GOAL, Budget(time_s), what)
    _require(
        res.status is Status.EXACT and bool(res),
        who,
        f"{what} gave {res.status.name} ({res.message}), not EXACT",
    )
    _require(
        bool(res.path) and res.path[-1].is_close(_OPEN_GOAL, 1e-6, 1e-6),
        who,
        f"the solution ends at {res.path[-1] if res.path else None}, not at the goal {_OPEN_GOAL}",
    )
    hit = _world().collision.first_collision(_ROBOT, list(res.path), 0.02)
    _require(hit is None, who, f"the solution collides ({hit})")

    what = "a start inside the table"
    res, _ = _solve(planner, who, _IN_TABLE, _START, Budget(time_s), what)
    _require(
        res.status is Status.INVALID_START and not res and bool(res.path),
        who,
        f"{what} gave {res.status.name} with {len(res.path)} poses, not INVALID_START "
        "with the start as path",
    )
    what = "a goal inside the table"
    res, _ = _solve(planner, who, _START, _IN_TABLE, Budget(time_s), what)
    _require(
        res.status is Status.INVALID_GOAL and not res,
        who,
        f"{what} gave {res.status.name}, not INVALID_GOAL",
    )
