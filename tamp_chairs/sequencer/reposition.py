"""Pull or side-push a chair that no grasp stance reaches, then refine it from where it stands.

A chair with its back to a wall and neighbours on both sides has no free p1..p3 nor extra
stance.  A person pulls it out by its backrest first, or slides it sideways.  Here the pull and
side-push candidates (:mod:`tamp_chairs.posture.reposition`) are ranked like any other; for
each, the whole-body QP checks the reach, the base plans its approach, and the chair is moved
``reposition_step`` at a time along the stance's direction (the straight move checked with the
robot and the chair as one body) until it clears the obstacles by the held chair's margin and
one of its grasp stances is free; there the hand lets go (at most ``reposition_tries`` such
refinements per chair)
and the chair is refined as usual.  A refinement that fails there moves it on, up to
``reposition_max``; every alternative that fails leaves a
:class:`~tamp_chairs.sequencer.failures.RefineFailure`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import partial

from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import Lift, MotionLayer
from tamp_chairs.motion.kinematics import Grasp
from tamp_chairs.planning import Budget
from tamp_chairs.posture import Candidate, grasp_candidates
from tamp_chairs.posture.reposition import RepositionStance
from tamp_chairs.sequencer.failures import FailureStatus, RefineFailure, Stage
from tamp_chairs.sequencer.reach import from_stance, reachable
from tamp_chairs.sequencer.steps import Refinement, Reposition
from tamp_chairs.sequencer.stow import fallback_at, qp_figures

__all__ = ["RepositionSearch", "reposition_step"]

#: A chair's refinement from a base pose: the refiner's, without repositioning.
Refine = Callable[[str, Pose2, Budget], "Refinement | RefineFailure"]

#: Refinements tried per stance at successive distances before the next stance.
_TRIES_PER_STANCE = 3


def reposition_step(
    stance: RepositionStance,
    grasp: Grasp,
    approach: Sequence[Pose2],
    path: Sequence[Pose2],
    candidate: str,
    distance: float,
) -> Reposition:
    """The :class:`~tamp_chairs.sequencer.steps.Reposition` of ``stance`` held by ``grasp``
    (its reach's waypoints and QP figures, where it has them): the base along ``approach``
    to the stance, then along ``path`` [m, rad] moving the chair ``distance`` [m]."""
    joints, qp = None, None
    if grasp.joints is not None:
        joints = tuple(tuple(float(v) for v in q) for q in grasp.joints.waypoints)
        qp = qp_figures(grasp.joints)
    return Reposition(
        stance.kind,
        stance.mode,
        tuple(approach),
        tuple(path),
        candidate,
        grasp.chair_in_base,
        joints,
        distance,
        qp,
    )


class RepositionSearch:
    """Finds a pull or side push after which ``refine`` arranges the chair.

    Args:
        motion: the motion layer.
        refine: the chair's refinement from a base pose, without repositioning.
    """

    def __init__(self, motion: MotionLayer, refine: Refine) -> None:
        self.motion = motion
        self._refine = refine
        self._left = 0  # the refinements the chair being searched has left

    def refine(self, cid: str, robot: Pose2, budget: Budget) -> Refinement | RefineFailure:
        """A refinement of ``cid`` from base pose ``robot`` that starts with a pull or a side
        push, or why none works (a :attr:`Stage.REPOSITION` failure)."""
        m = self.motion
        sel = m.posture.reposition_selection(cid, robot)
        if not sel.ranked:
            return RefineFailure.of_selection(Stage.REPOSITION, sel)
        stances = m.posture.stances
        failures: list[RefineFailure] = []

        def grasp_of(c: Candidate) -> Grasp:
            return m.grasps.reposition_grasp(stances[c.variant])

        self._left = m.options.reposition_tries  # refinements left for this chair
        for cand, grasp in reachable(m, sel.ranked, budget, failures, grasp_of, Stage.REPOSITION):
            if self._left <= 0:
                break
            stance = stances[cand.variant]
            move = partial(self._move, stance=stance, grasp=grasp, cand=cand, budget=budget)
            found = from_stance(m, cid, robot, cand, failures, move)
            if found is None:
                continue
            out, approach = found
            step, rest = out
            head = Reposition(
                stance.kind,
                stance.mode,
                approach.path,
                step.path,
                cand.label,
                grasp.chair_in_base,
                step.joints,
                step.distance,
                step.qp,
                fallback_at(approach),
            )
            return Refinement(cid, (head, *rest.steps), rest.grasp, rest.stow)
        return RefineFailure.of_all(Stage.REPOSITION, failures)

    def _move(
        self, lift: Lift, stance: RepositionStance, grasp: Grasp, cand: Candidate, budget: Budget
    ) -> tuple[Reposition, Refinement] | RefineFailure:
        """Move the lifted chair along ``stance``'s direction until a refinement from there
        works (at most as many as the chair has left); the chair is set down where that
        refinement leaves it."""
        m, cid = self.motion, lift.chair
        o = m.options
        start = lift.start
        # moved straight by a stiff hand, never turned: the chair does not swing, and it
        # starts close to the wall and its neighbours (no margin)
        held = m.bodies.held(cid, grasp, margin=0.0)
        failures: list[RefineFailure] = []
        n = max(1, math.floor(o.reposition_max / o.reposition_step + 1e-9))
        tried = 0
        for k in range(1, n + 1):
            if tried >= _TRIES_PER_STANCE or not self._left or m.out_of_time or budget.expired():
                break
            distance = k * o.reposition_step
            chair = stance.chair_after(start, distance)
            move = m.paths.push(held, start, chair)
            if not move:  # blocked on the way: moving further is blocked too
                failures.append(RefineFailure.of_motion(Stage.REPOSITION, move, cand.label))
                break
            if not (self._clear(chair) and self._a_stance_is_free(chair)):
                continue
            tried += 1
            self._left -= 1
            with lift.let_go(chair):
                rest = self._refine(cid, move.path[-1], budget)
                final = m.room.pose(cid)
            if isinstance(rest, RefineFailure):
                failures.append(rest)
                continue
            lift.set_down(final)
            return reposition_step(stance, grasp, (), move.path, cand.label, distance), rest
        if not failures:
            why = f"no grasp stance is free within {o.reposition_max:.2f} m"
            return RefineFailure(
                Stage.REPOSITION, FailureStatus.NO_ROOM, cand.label, stance.mode.value, detail=why
            )
        return RefineFailure.of_all(Stage.REPOSITION, failures, cand.label, stance.mode.value)

    def _clear(self, chair: Pose2) -> bool:
        """Whether a chair at ``chair`` clears every obstacle by the held chair's margin (it
        can be carried off from there, with one hand or two)."""
        m = self.motion
        margin = max(m.options.one_arm_margin, m.options.chair_margin)
        return m.room.world.collision.clearance(m.bodies.chair, chair) > margin

    def _a_stance_is_free(self, chair: Pose2) -> bool:
        """Whether a grasp stance (p1..p3 or an extra one) of a chair at ``chair`` is inside
        the room and clear of the obstacles (the chair itself lifted out of them)."""
        m = self.motion
        world, robot = m.room.world, m.bodies.robot
        offsets = m.grasps.offsets
        cands = grasp_candidates(chair, offsets) + grasp_candidates(chair, offsets, extra=True)
        return any(
            world.bounds_contain(robot, c.pose) and not world.collision.in_collision(robot, c.pose)
            for c in cands
        )
