"""The feedback of closed-loop execution, and what it records per chair.  No SAPIEN import.

The base's own drive (a stiff position drive to the commanded pose) is the inner loop; the outer
loop here watches the held chair and shifts the commanded base so that the chair follows its
reference: the chair's error, a gain times it, bounded, turns and moves the base about the
chair.  A low-pass of the error (time constant ``filter_s``) tells a lasting deviation (a grasp
off the planned one, a chair pushed aside) from the swing of a chair that the base turns, and
only a lasting one past the tolerances asks for a replan.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from tamp_chairs.geometry import Pose2, wrap_angle
from tamp_chairs.ranges import Checked, at_least, nonnegative, positive, within

__all__ = ["ChairFollower", "ExecuteOptions", "cleared_correction", "corrected_base"]

_SURE_M = 1e-3  # the distance queries' error is far below this [m]


@dataclass(frozen=True)
class ExecuteOptions(Checked):
    """How the plan is executed closed loop.

    Attributes:
        gain: fraction of the held chair's error the base corrects per check (0: no feedback).
            The correction integrates the error, and a chair held in one hand follows the
            base with a lag: at 0.5 the two swung against each other (a cycle of about 1 s,
            the correction often at its bound), and a chair could leave the hand turning.
            At 0.25 the chairs track the plan as closely or more, with about half the
            reversals of the correction (the README's closed-loop section has the figures).
        max_correction_m, max_correction_rad: the largest shift of the commanded base off its
            reference [m, rad] (the reference is the checked path; the feedback stays near it).
        max_rate_m_s, max_rate_rad_s: the fastest the correction may change [m/s, rad/s] (a
            base that jerks tips the chair it holds).
        clearance_m: the correction keeps the base at least this far from the walls, tables,
            obstacles and keep-clear regions, or no nearer than the plan's own base where that
            is nearer [m] (the plan keeps its clearance; a turn about the chair moves the base
            farther than the chair).
        filter_s: time constant of the low-pass of the chair's error [s].
        grip_position_m, grip_yaw_rad: when the hands first grip a chair (and again after a
            push made them slip), a chair off the planned grip by more than either, in the
            base frame, asks for a replan of the rest of its transport [m, rad] (a perception
            error, a slip; a smaller offset is the feedback's).  The plan's own re-grasps are
            not checked: a chair handed from one hand to both sits up to about 8 deg off the
            plan's grip even undisturbed, which the feedback absorbs.
        replan_position_m, replan_yaw_rad: so does a lasting deviation of the held chair from
            its reference past either [m, rad] (looser: a chair held in one hand swings up to
            7 cm and 0.22 rad about it in a turn, which the feedback and the margins absorb).
        replan_on_contact: an unplanned contact of the robot or the held chair asks for one.
        replan_window_m: a replan looks for its path within this far [m] of the box that
            holds its start and goal first, on a map of that window alone, and over the whole
            room only where none lies there (``None``: over the whole room at once).  Its
            held chair sits in the hands as it really is, a body whose map is built for that
            one replan: over a window it is built several times faster.
        max_replans: replans of one chair at most.
        cooldown_s: after a replan, none for this long [s].
        max_put_backs: when the plan is over, the chairs that are not in their slot (nudged
            by accident, or left off by the disturbances) are planned again from where they
            stand, and put back, at most this many times (0: never).
    """

    gain: float = within(0.0, 1.0, 0.25)
    max_correction_m: float = nonnegative(0.04)
    max_correction_rad: float = nonnegative(math.radians(6.0))
    max_rate_m_s: float = positive(0.08)
    max_rate_rad_s: float = positive(0.15)
    clearance_m: float = nonnegative(0.02)
    filter_s: float = positive(0.5)
    grip_position_m: float = positive(0.03)
    grip_yaw_rad: float = positive(math.radians(7.0))
    replan_position_m: float = positive(0.08)
    replan_yaw_rad: float = positive(math.radians(15.0))
    replan_on_contact: bool = True
    replan_window_m: float | None = nonnegative(1.0, optional=True)
    max_replans: int = at_least(0, 3)
    cooldown_s: float = nonnegative(1.0)
    max_put_backs: int = at_least(0, 1)


def corrected_base(base: Pose2, chair: Pose2, dx: float, dy: float, dyaw: float) -> Pose2:
    """``base`` turned by ``dyaw`` [rad] about the chair's position and moved by (``dx``,
    ``dy``) [m] (world frame), so that the held chair turns and moves by as much."""
    c, s = math.cos(dyaw), math.sin(dyaw)
    rx, ry = base.x - chair.x, base.y - chair.y
    return Pose2(chair.x + c * rx - s * ry + dx, chair.y + s * rx + c * ry + dy, base.yaw + dyaw)


def cleared_correction(
    correction: tuple[float, float, float],
    base: Pose2,
    chair: Pose2,
    clearance: Callable[[Pose2], float],
    floor: float,
    reach: float = math.inf,
) -> tuple[float, float, float]:
    """``correction`` (dx [m], dy [m], dyaw [rad], :func:`corrected_base` of ``base`` about
    ``chair``) scaled down by quarters until the corrected base is at least ``floor`` [m]
    from the obstacles, or no nearer than ``base`` itself where ``base`` is nearer
    (``clearance``: a pose's distance to them [m]); no correction where none is.

    ``reach``: the largest distance of a point of the body whose clearance is measured from
    the base's origin [m]; with it, a correction too small to bring any point nearer than
    ``floor`` needs no second distance query."""
    if correction == (0.0, 0.0, 0.0):
        return correction
    here = clearance(base)
    need = min(floor, here)
    dx, dy, dyaw = correction
    # no point moves farther than the shift plus the turn times its distance to the chair
    moved = math.hypot(dx, dy) + abs(dyaw) * (
        math.hypot(base.x - chair.x, base.y - chair.y) + reach
    )
    if here - moved >= need + _SURE_M:
        return correction
    for scale in (1.0, 0.75, 0.5, 0.25):
        scaled = (dx * scale, dy * scale, dyaw * scale)
        if clearance(corrected_base(base, chair, *scaled)) >= need:
            return scaled
    return (0.0, 0.0, 0.0)


class ChairFollower:
    """The outer loop on one held chair: its filtered error and the base correction.

    Args:
        options: the gains, bounds and tolerances.
        dt: the period of :meth:`update` [s].
    """

    def __init__(self, options: ExecuteOptions, dt: float) -> None:
        self.opt = options
        self._alpha = min(1.0, dt / options.filter_s)
        self._step = (options.max_rate_m_s * dt, options.max_rate_rad_s * dt)
        self.correction = (0.0, 0.0, 0.0)
        self.filtered = (0.0, 0.0)  # [m], [rad]
        self.max_m = 0.0
        self.max_rad = 0.0

    def reset(self) -> None:
        """Forget the correction and the filtered error (a new hold or a new reference)."""
        self.correction = (0.0, 0.0, 0.0)
        self.filtered = (0.0, 0.0)

    def update(self, reference: Pose2, actual: Pose2) -> None:
        """One check: the chair at ``actual`` against its ``reference``; updates the largest
        and filtered errors and the correction (bounded by the options)."""
        o = self.opt
        err_m, err_rad = actual.distance(reference), actual.yaw_error(reference)
        self.max_m, self.max_rad = max(self.max_m, err_m), max(self.max_rad, err_rad)
        a = self._alpha
        fm, fr = self.filtered
        self.filtered = (fm + a * (err_m - fm), fr + a * (err_rad - fr))
        cx, cy, cyaw = self.correction
        ux, uy = o.gain * (reference.x - actual.x), o.gain * (reference.y - actual.y)
        step_m, step_rad = self._step
        size = math.hypot(ux, uy)
        if size > step_m:
            ux, uy = ux * step_m / size, uy * step_m / size
        uyaw = o.gain * wrap_angle(reference.yaw - actual.yaw)
        cx, cy = cx + ux, cy + uy
        cyaw += max(-step_rad, min(step_rad, uyaw))
        norm = math.hypot(cx, cy)
        if norm > o.max_correction_m:
            cx, cy = cx * o.max_correction_m / norm, cy * o.max_correction_m / norm
        lim = o.max_correction_rad
        self.correction = (cx, cy, max(-lim, min(lim, cyaw)))

    @property
    def deviated(self) -> bool:
        """Whether the filtered error is past a replan tolerance."""
        return (
            self.filtered[0] > self.opt.replan_position_m
            or self.filtered[1] > self.opt.replan_yaw_rad
        )
