"""The options of the motion layer (plain data, read from a solve config's ``motion`` key)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from tamp_chairs.ranges import Checked, at_least, positive, within

__all__ = ["MotionOptions"]


@dataclass(frozen=True)
class MotionOptions(Checked):
    """Options of the motion layer.

    Attributes:
        resolution: largest motion of any body point between two collision checks when a path
            is validated [m] (half the 5 cm of the smallest obstacle that must not be missed).
        motion_time_s: safety cap on the wall time of one planner call [s] (cut shorter by what
            remains of the solve's budget, see :meth:`PathService.within
            <tamp_chairs.motion.paths.PathService.within>`).  The planners end by limits counted
            in steps and iterations, so a plan does not depend on the machine's speed; this cap
            is well above what they take (the hybrid's local part, then up to OMPL's ``time_s``)
            and ends a call only on a very slow or overloaded machine, and the plan is then no
            longer reproducible.
        arm_push: the last part of a stow that the arms and waist push, the base standing
            still [m] (0 without a whole-body solver).
        push_distance: how far in front of its slot the chair starts the final push [m] (the
            stow candidates stand there).
        push_step: largest chair motion between two poses of the final push [m].
        turn_step: heading increment of the in-place chair turn before a one-arm stow [rad].
        one_arm_turns: the chair headings [rad] relative to the slot at which a chair held with
            one hand arrives in front of it, in the order tried (it is then turned in place
            toward the table; 0: no turn).  A chair held with both hands arrives at 0.
        element_spacing: spacing of obstacle elements on contours [m].
        arranged_tolerance: (position [m], heading [rad]) within which a chair counts as in its
            slot already.
        chair_margin: the held chair's boxes are grown by this much on every side in plan view
            for planning and checking [m], so that a chair that lags or swivels a little on its
            casters still clears the obstacles (the base itself is driven exactly).
        one_arm_margin: the held chair's margin while it is held with one hand [m]; larger,
            because the chair swings more about a single hand (in physics up to 7 cm and
            0.22 rad of tracking error, against 2 cm with both hands).
        arm_margin: the same for the arm boxes, which sway a little on their drives [m].
        extra_stances: after p1..p3, try the robot's extra grasp stances (a chair against a
            wall or a table); off gives the paper's three candidates only.
        map_ranking: rank grasp and stow candidates by the robot's travel round the obstacles
            (the cost-to-go field of the room's configuration-space map) instead of the
            straight line of Eq. (1), and leave out those the map proves unreachable; off gives
            the paper's straight-line distance.
        reposition: where no grasp stance works, pull the chair out by its backrest or push
            it sideways first (candidate kinds ``pull`` and ``side_push``); only with
            ``extra_stances`` (the paper's p1..p3 alone never move a chair this way).
        reposition_step: the chair is pulled or pushed in steps of this much [m], until its
            grasp stances are free ...
        reposition_max: ... or it has moved this far [m].
        reposition_tries: at most this many refinements of one chair after a pull or side
            push, over all its stances and distances (each is a whole refinement, transports
            and stows: in a crowded room they fail for long, and the next distance seldom
            changes why).
        base_speed: the base's speed in the plan's timing [m/s]; ``base_speed_held`` while it
            holds a chair.
        turn_rate: the base's turn rate in the plan's timing [rad/s]; ``turn_rate_held``
            while it holds a chair (the chair turns with it: on casters, a chair turned fast
            lags the hand and swings on when the base stops; at 0.6 rad/s a chair turned on one
            hand ends a re-grasp 5 deg off in physics, at 0.3 rad/s under 1 deg).
        sample_step: largest base motion between two trajectory samples [m].
    """

    resolution: float = within(0.0, 0.025, 0.02, lo_open=True)  # a 5 cm obstacle is not missed
    motion_time_s: float = positive(40.0)
    arm_push: float = within(0.0, 0.2, 0.10)
    push_distance: float = positive(0.40)
    push_step: float = positive(0.05)
    turn_step: float = positive(math.radians(5.0))
    one_arm_turns: tuple[float, ...] = (math.pi / 2, -math.pi / 2, 0.0)
    element_spacing: float = positive(0.05)
    arranged_tolerance: tuple[float, float] = (0.05, math.radians(5.0))
    chair_margin: float = within(0.0, 0.2, 0.05)
    one_arm_margin: float = within(0.0, 0.2, 0.08)
    arm_margin: float = within(0.0, 0.2, 0.03)
    extra_stances: bool = True
    map_ranking: bool = True
    reposition: bool = True
    reposition_step: float = positive(0.10)
    reposition_max: float = positive(1.50)
    reposition_tries: int = at_least(1, 4)
    base_speed: float = positive(0.30)
    base_speed_held: float = positive(0.20)
    turn_rate: float = positive(0.6)
    turn_rate_held: float = positive(0.3)
    sample_step: float = positive(0.05)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.one_arm_turns or not all(
            math.isfinite(t) and abs(t) <= math.pi for t in self.one_arm_turns
        ):
            raise ValueError(
                f"one_arm_turns must be one or more headings in [-pi, pi] rad, "
                f"got {self.one_arm_turns}"
            )
