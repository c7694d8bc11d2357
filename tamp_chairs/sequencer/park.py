"""Park a chair that is in another chair's way: carry it to a temporary spot, arrange it later.

NAMO-style (navigation among movable obstacles): when a chair cannot be arranged and the
failure names other chairs still to arrange in its way (at its grasp stances, in its corridor,
at its slot), the sequencer parks one of them.  The spot is part of the search: spots on a
grid over the room, nearest to the blocker first, where the chair clears the obstacles by the
held chair's margin, a grasp stance p1..p3 around it is free (it must be taken away again),
and it blocks nothing still to be done: no grasp stance, stow posture or straight corridor of
any chair still to arrange (the parked chair's own included), and no slot.  The blocker is
then grasped as usual and carried there (action ``park``); the chair stays on the list and is
arranged from the spot later.  The spot is kept only if the chair it was parked for can then
be arranged (its refinement runs with the parked chair at the spot); else the next spot is
tried (with the sequencer's ``defer_after``, also once that refinement has been refused that
many paths, or a first try of it was left undecided: the right spot lets the chair go at once).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from tamp_chairs.geometry import Body, CollisionWorld, Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.motion.bodies import grown
from tamp_chairs.planning import Budget
from tamp_chairs.posture import Candidate, GraspMode, grasp_candidates, stow_candidates
from tamp_chairs.sequencer.failures import FailureStatus, RefineFailure, Stage
from tamp_chairs.sequencer.reach import nominal, reached
from tamp_chairs.sequencer.steps import Approach, Park, Refinement
from tamp_chairs.sequencer.stow import fallback_at

__all__ = ["ParkSearch", "Then"]

#: What is done from the base pose after a park (the blocked chair's refinement).
Then = Callable[[Pose2], "Refinement | RefineFailure"]


class ParkSearch:
    """Finds a temporary spot for a chair and the motion there.

    Args:
        motion: the motion layer.
        spot_step: grid step of the spots [m].
        max_spots: spots tried (transport planned) per grasp candidate.
        corridor_step: spacing of the corridor poses checked [m].
    """

    def __init__(
        self,
        motion: MotionLayer,
        spot_step: float = 0.25,
        max_spots: int = 4,
        corridor_step: float = 0.25,
    ) -> None:
        self.motion = motion
        self.spot_step, self.max_spots, self.corridor_step = spot_step, max_spots, corridor_step

    def park(
        self, cid: str, robot: Pose2, todo: list[str], budget: Budget, then: Then
    ) -> tuple[Refinement, Refinement] | RefineFailure:
        """Approach, grasp and carry ``cid`` from base pose ``robot`` to a spot that blocks
        none of ``todo``, where ``then`` (the refinement of the chair it was in the way of,
        from the base pose after the park) works; both refinements, and ``cid`` stands at the
        spot in the room.  A spot after which ``then`` fails is given up for the next one."""
        m = self.motion
        spots = self.spots(cid, todo)
        if not spots:
            why = "no free spot out of the way of the chairs still to arrange"
            return RefineFailure(Stage.PARK, FailureStatus.NO_ROOM, detail=why)
        grasps = m.posture.grasp_selection(cid, robot)
        if not grasps.ranked:
            return RefineFailure.of_selection(Stage.GRASP_SELECTION, grasps)
        failures: list[RefineFailure] = []
        for cand, grasp, approach in reached(
            m, grasps.ranked, robot, budget, failures, nominal(m), Stage.GRASP
        ):
            with m.room.lifted(cid) as lift:
                held = m.bodies.held(cid, grasp)
                for spot in spots[: self.max_spots]:
                    goal = held.base_for(spot)
                    carry = m.paths.plan(cand.pose, goal, held)
                    if not carry:
                        failures.append(RefineFailure.of_motion(Stage.PARK, carry, cand.label))
                        continue
                    with lift.let_go(spot):
                        after = then(goal)
                    if isinstance(after, RefineFailure):
                        failures.append(RefineFailure.of_all(Stage.PARK, [after], "spot"))
                        continue
                    lift.set_down(spot)
                    first = Approach(
                        cand.mode, cand.variant, approach.path, cand.label, fallback_at(approach)
                    )
                    step = Park(cand.mode, cand.variant, carry.path, spot, fallback_at(carry))
                    where = Candidate("spot", cand.mode, "park", goal)
                    return Refinement(cid, (first, step), cand, where), after
        return RefineFailure.of_all(Stage.PARK, failures)

    def spots(self, cid: str, todo: list[str]) -> list[Pose2]:
        """Free spots for ``cid`` that block none of ``todo`` (see the module docstring),
        nearest to the chair first; each at the chair's heading or its slot's."""
        m = self.motion
        room, world = m.room, m.room.world
        margin = max(m.options.one_arm_margin, m.options.chair_margin)
        chair = grown(m.bodies.chair, margin)
        work = self._work(cid, todo)
        here = room.pose(cid)
        x0, y0, x1, y1 = world.bounds
        step = self.spot_step
        xs = [x0 + step * (i + 0.5) for i in range(int((x1 - x0) / step))]
        ys = [y0 + step * (j + 0.5) for j in range(int((y1 - y0) / step))]
        cells = sorted(
            ((x, y) for x in xs for y in ys),
            key=lambda p: math.hypot(p[0] - here.x, p[1] - here.y),
        )
        out: list[Pose2] = []
        for x, y in cells:
            for yaw in dict.fromkeys((here.yaw, room.slot(cid).yaw)):
                spot = Pose2(x, y, yaw)
                if spot.distance(here) < 0.5 * step or not world.bounds_contain(chair, spot):
                    continue
                if world.collision.in_collision(chair, spot) or work.in_collision(chair, spot):
                    continue
                if not self._graspable(spot):
                    continue
                out.append(spot)
                break
            if len(out) >= 4 * self.max_spots:
                break
        return out

    def _graspable(self, spot: Pose2) -> bool:
        """Whether a robot stance p1..p3 of a chair at ``spot`` is free."""
        m = self.motion
        world, robot = m.room.world, m.bodies.robot
        return any(
            world.bounds_contain(robot, c.pose) and not world.collision.in_collision(robot, c.pose)
            for c in grasp_candidates(spot, m.grasps.offsets)
        )

    def _work(self, cid: str, todo: list[str]) -> CollisionWorld:
        """What a parked chair must not touch: for every chair of ``todo`` (``cid`` too), the
        robot at its free grasp stances (and at ``cid``'s none: it leaves from the spot), the
        robot carrying a chair at its slot's stow postures, the chair in its slot, and its
        straight corridor to the slot."""
        m = self.motion
        room, world = m.room, m.room.world
        robot = m.bodies.robot
        offsets = m.grasps.offsets
        carried: dict[GraspMode, Body] = {
            mode: m.bodies.carried(m.grasps.grasp(mode)) for mode in GraspMode
        }
        work = CollisionWorld()
        for b in todo:
            start = room.pose(b)
            if b != cid:
                stances = grasp_candidates(start, offsets)
                stances += grasp_candidates(start, offsets, extra=True)
                for c in stances:
                    if not world.collision.in_collision(robot, c.pose):
                        work.add(f"{b}:{c.label}", robot, c.pose)
            slot = room.slot(b)
            work.add(f"{b}:slot", m.bodies.chair, slot)
            for c in stow_candidates(slot, offsets):
                work.add(f"{b}:{c.label}", carried[c.mode], c.pose)
                end = slot @ offsets.base_in_chair(c.mode)
                work.add(f"{b}:{c.label}:end", carried[c.mode], end)
            if b == cid:
                continue
            pre = room.pre_slot(b)
            heading = math.atan2(pre.y - start.y, pre.x - start.x)
            n = max(1, math.ceil(start.distance(pre) / self.corridor_step))
            held_in_base = offsets.chair_in_base(GraspMode.TWO_ARM)
            for k in range(n + 1):
                xy = start.position + (pre.position - start.position) * (k / n)
                chair = Pose2(float(xy[0]), float(xy[1]), heading)
                base = chair @ held_in_base.inverse()
                work.add(f"{b}:corridor{k}", carried[GraspMode.TWO_ARM], base)
        return work
