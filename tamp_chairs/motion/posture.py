"""Posture selection in the current room: which grasp and stow candidates are free, ranked by
the scorer plugin, and whether a re-grasp has room."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from tamp_chairs.cspace import CSpaceMap, map_for
from tamp_chairs.cspace.fields import ReachField
from tamp_chairs.cspace.proofs import enclosing, separation
from tamp_chairs.cspace.search import free_cell_near
from tamp_chairs.geometry import Body, CollisionWorld, Pose2
from tamp_chairs.motion.bodies import BodyFactory
from tamp_chairs.motion.kinematics import GraspKinematics
from tamp_chairs.motion.options import MotionOptions
from tamp_chairs.motion.room import RoomState
from tamp_chairs.motion.service import MotionService
from tamp_chairs.motion.timings import Timings
from tamp_chairs.posture import (
    Candidate,
    GraspMode,
    PostureScorer,
    Selection,
    grasp_candidates,
    regrasp_decision,
    select_candidates,
    stow_candidates,
)
from tamp_chairs.posture.reposition import (
    RepositionStance,
    reposition_candidates,
    reposition_stances,
)
from tamp_chairs.posture.selection import Exclusion, Travel

__all__ = ["PostureService"]


#: A stow candidate's motions (:meth:`PostureService._stow_motions`): the candidate, the
#: carried body, the body of the straight push, the push's base poses and the final base pose.
_StowMotion = tuple[Candidate, Body, Body, list[Pose2], Pose2]
#: The robot's travel field to the candidates near a pose is computed out to ``a`` times the
#: straight line to it plus ``b`` [m] first, ``(a, b)`` (the whole field when a candidate
#: lies beyond that: see :class:`~tamp_chairs.cspace.fields.ReachField`).
_TRAVEL_REACH = (2.0, 3.0)


class PostureService(MotionService):
    """Grasp and stow candidates (p1..p3, then the robot's extra stances) in the room as it
    is now.

    Args:
        room: the room.
        bodies: the bodies that move.
        grasps: the grasp kinematics (candidate offsets and grasp postures).
        scorer: the posture-scorer plugin.
        options: the motion options; this service reads ``extra_stances`` (try the robot's
            extra stances after p1..p3) and ``map_ranking`` (rank the candidates by the
            robot's travel round the obstacles, the cost-to-go field of the room's
            configuration-space map, instead of the straight line, and leave out those the map
            proves unreachable, before any planner runs).
        timings: where the time goes (phase ``posture``).
        out_of_time: whether the solve's budget is spent (then no map is built).
    """

    def __init__(
        self,
        room: RoomState,
        bodies: BodyFactory,
        grasps: GraspKinematics,
        scorer: PostureScorer,
        options: MotionOptions,
        timings: Timings,
        out_of_time: Callable[[], bool] = lambda: False,
    ) -> None:
        super().__init__(room, bodies, options, timings)
        self._grasps = grasps
        self._scorer = scorer
        self._out_of_time = out_of_time
        self._closed: dict[tuple[float, float, float], tuple[Exclusion, ...]] = {}
        self._stow_motion: dict[tuple[float, float, float], list[_StowMotion]] = {}
        self._chair_at: dict[tuple[float, float, float], CollisionWorld] = {}
        self._reach: dict[GraspMode, float] | None = None

    def _field(self, start: Pose2, toward: Pose2) -> tuple[CSpaceMap, ReachField | None]:
        """The robot's map and its cost-to-go field [m] from the free cell nearest base pose
        ``start`` (``None``: no free cell near it), kept with the map's arrangement of the
        obstacles (:meth:`CSpaceMap.derived`: also for a chair lifted for an alternative and
        set back where it stood); first computed out to ``_TRAVEL_REACH`` of the way to
        ``toward`` (where the candidates lie), the whole field where one lies beyond it."""
        cmap = map_for(self._room.world, self._bodies.robot)
        cell = free_cell_near(cmap, start)
        if cell is None:
            return cmap, None
        fields: dict[tuple[int, int], ReachField] = cmap.derived("travel fields", dict)
        field = fields.get(cell)
        if field is None:
            reach = _TRAVEL_REACH[0] * start.distance(toward) + _TRAVEL_REACH[1]
            field = fields[cell] = ReachField(cmap, cell, reach=reach)
        return cmap, field

    def reaches(self, start: Pose2, pose: Pose2) -> bool:
        """Whether the robot's cost-to-go field from base pose ``start`` reaches base pose
        ``pose`` (within 0.3 m of a cell it reaches): a lattice path there almost surely
        exists, so an approach there may be planned last, once the work from there was
        found; ``False`` also without ``map_ranking``."""
        if not self._options.map_ranking or self._out_of_time():
            return False
        with self._timings.timed("posture"):
            cmap, field = self._field(start, pose)
            return field is not None and _field_near(cmap, field, pose) is not None

    def _travel(self, start: Pose2, toward: Pose2) -> Travel | None:
        """The robot's travel from base pose ``start`` to a candidate near ``toward``, by the
        cost-to-go field of the robot's map (``None`` without ``map_ranking``).

        The robot alone, also for a stow candidate that the robot reaches carrying a chair:
        the robot is part of every body it moves, so where it cannot go, no body with it can
        (the proof holds), and its map is kept up to date anyway."""
        if not self._options.map_ranking or self._out_of_time():
            return None
        cmap, field = self._field(start, toward)

        def travel(c: Candidate) -> float | tuple[str, ...]:
            near = None if field is None else _field_near(cmap, field, c.pose)
            if near is not None:
                return near
            proof = separation(cmap, start, c.pose)
            if proof is not None:  # no motion joins them
                return enclosing(cmap, proof[1]) or ("the room",)
            return start.distance(c.pose)  # not decided on the map: the straight line

        return travel

    def grasp_selection(self, chair: str, robot_pose: Pose2) -> Selection:
        """Grasp candidates p1..p3 around ``chair``, colliding ones excluded, ranked; then, with
        ``extra_stances``, the robot's extra stances, ranked among themselves."""
        with self._timings.timed("posture"):
            bodies = dict.fromkeys(GraspMode, self._bodies.robot)
            offsets = self._grasps.offsets
            travel = self._travel(robot_pose, self._room.pose(chair))
            sel = Selection((), ())
            for extra in (False, True) if self._options.extra_stances else (False,):
                cands = grasp_candidates(self._room.pose(chair), offsets, extra=extra)
                more = select_candidates(
                    cands,
                    self._room.world,
                    bodies,
                    self._scorer,
                    robot_pose.position,
                    [chair],
                    travel,
                )
                sel = Selection(sel.ranked + more.ranked, sel.excluded + more.excluded)
            return sel

    def reposition_selection(self, chair: str, robot_pose: Pose2) -> Selection:
        """The pull and side-push candidates around ``chair`` (see
        :mod:`tamp_chairs.posture.reposition`), colliding ones excluded, ranked by the scorer;
        none without ``reposition`` and ``extra_stances``."""
        o = self._options
        if not (o.reposition and o.extra_stances):
            return Selection((), ())
        with self._timings.timed("posture"):
            cands = reposition_candidates(self._room.pose(chair), self.stances)
            bodies = dict.fromkeys(GraspMode, self._bodies.robot)
            travel = self._travel(robot_pose, self._room.pose(chair))
            world = self._room.world
            return select_candidates(
                cands, world, bodies, self._scorer, robot_pose.position, [chair], travel
            )

    @property
    def stances(self) -> tuple[RepositionStance, ...]:
        """The pull and side-push stances for the room's chair."""
        return reposition_stances(self._grasps.chair)

    def stow_selection(self, chair: str, robot_pose: Pose2) -> Selection:
        """Stow candidates p1..p3 at ``chair``'s slot (the chair must be lifted), ranked; each
        checked with the robot carrying a chair in the candidate's mode (those the fixed
        obstacles close, :meth:`_fixed_exclusions`, first)."""
        slot = self._room.slot(chair)
        closed = self._fixed_exclusions(slot)
        with self._timings.timed("posture"):
            shut = {ex.candidate.label for ex in closed}
            cands = [c for c in stow_candidates(slot, self._grasps.offsets) if c.label not in shut]
            grasps = {m: self._grasps.grasp(m) for m in GraspMode}
            bodies = {m: self._bodies.carried(g) for m, g in grasps.items()}
            world = self._room.world
            travel = self._travel(robot_pose, slot)
            selection = select_candidates(
                cands, world, bodies, self._scorer, robot_pose.position, (), travel
            )
            return Selection(selection.ranked, closed + selection.excluded)

    def stow_blocked(self, slot: Pose2) -> tuple[Exclusion, ...] | None:
        """Why no stow candidate p1..p3 at a slot whose stowed chair pose is ``slot`` can ever
        be taken in this room (:meth:`_fixed_exclusions`: each one is closed by the walls,
        tables and obstacles, which never move); ``None`` when one is not."""
        fixed = self._fixed_exclusions(slot)
        return fixed if len(fixed) == len(GraspMode) else None

    def _fixed_exclusions(self, slot: Pose2) -> tuple[Exclusion, ...]:
        """The stow candidates p1..p3 at a slot whose stowed chair pose is ``slot`` that the
        fixed obstacles close, whatever the chairs do (they are left out, as they move): the
        body (the robot carrying a chair in the candidate's mode) is outside the room or meets
        them at the candidate, or on the base's straight push of the chair into the slot
        (the chair without its margin, as :class:`~tamp_chairs.sequencer.stow.StowSearch`
        pushes it).  Kept per slot."""
        key = (slot.x, slot.y, slot.yaw)
        hit = self._closed.get(key)
        if hit is not None:
            return hit
        with self._timings.timed("posture"):
            world, fixed = self._room.world, self._room.fixed_world()
            out = []
            for c, body, straight, push, _ in self._stow_motions(slot):
                if not world.bounds_contain(body, c.pose):
                    out.append(Exclusion(c, outside_room=True))
                    continue
                hit_at = fixed.collisions(body, c.pose) or (
                    () if (h := fixed.first_collision(straight, push)) is None else h.obstacles
                )
                if hit_at:
                    out.append(Exclusion(c, blocking=hit_at))
            self._closed[key] = tuple(out)
        return self._closed[key]

    def _stow_motions(self, slot: Pose2) -> list[_StowMotion]:
        """Per stow candidate p1..p3 at a slot whose stowed chair pose is ``slot``: the
        candidate, the body at it (the robot carrying the chair in its mode), the body of the
        straight push (the chair without its margin), the base poses where that push starts
        and ends, and the base pose with the chair in the slot.  Kept per slot."""
        key = (slot.x, slot.y, slot.yaw)
        hit = self._stow_motion.get(key)
        if hit is not None:
            return hit
        offsets = self._grasps.offsets
        pre = slot @ Pose2(-offsets.push_distance, 0.0, 0.0)  # the chair's, as it starts
        pushed = slot @ Pose2(-self._grasps.arm_push, 0.0, 0.0)  # and as the base push ends
        out = []
        for c in stow_candidates(slot, offsets):
            grasp = self._grasps.grasp(c.mode)
            to_base = grasp.chair_in_base.inverse()
            body = self._bodies.carried(grasp)
            straight = self._bodies.carried(grasp, margin=0.0)  # (as the stow pushes)
            ends = [pre @ to_base, pushed @ to_base]
            out.append((c, body, straight, ends, slot @ grasp.base_in_chair))
        self._stow_motion[key] = out
        return out

    def stow_met_by(self, slot: Pose2, other: Pose2) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """The stow candidates p1..p3 (labels) at the slot whose stowed chair pose is ``slot``
        that a chair stowed at ``other`` (its pose) meets: at the candidate, and at the
        candidate or at the base pose with the chair in the slot (the robot carrying the chair
        in the candidate's mode, both)."""
        world = self._chair_world(other)
        at, at_or_end = [], []
        with self._timings.timed("posture"):
            reach = self._stow_reach()
            for c, body, _, _, end in self._stow_motions(slot):
                # a body and a chair farther apart than their reaches cannot touch
                if min(other.distance(c.pose), other.distance(end)) > reach[c.mode]:
                    continue
                if world.in_collision(body, c.pose):
                    at.append(c.label)
                    at_or_end.append(c.label)
                elif world.in_collision(body, end):
                    at_or_end.append(c.label)
        return tuple(at), tuple(at_or_end)

    def _chair_world(self, pose: Pose2) -> CollisionWorld:
        """A world of one chair at ``pose`` (kept per pose: the stowed chairs of the slot
        relations)."""
        key = (pose.x, pose.y, pose.yaw)
        world = self._chair_at.get(key)
        if world is None:
            world = self._chair_at[key] = CollisionWorld()
            world.add("chair", self._bodies.chair, pose)
        return world

    def _stow_reach(self) -> dict[GraspMode, float]:
        """Per grasp mode, the distance [m] between the base and a chair beyond which the
        robot carrying a chair in that mode cannot meet it."""
        if self._reach is None:
            chair = self._bodies.chair.reach + 1e-6
            self._reach = {
                m: self._bodies.carried(self._grasps.grasp(m)).reach + chair for m in GraspMode
            }
        return self._reach

    def stow_blocked_by(self, slot: Pose2, other: Pose2) -> bool:
        """Whether a chair stowed at ``other`` (its pose) closes the slot whose stowed chair
        pose is ``slot``: every stow candidate p1..p3 there that the fixed obstacles leave
        open meets that chair, at the candidate (:meth:`stow_met_by`) or on the straight push
        into the slot (the slot is then filled before that one or not at all).  ``False`` for
        a slot the fixed obstacles close already (:meth:`stow_blocked`)."""
        fixed = {e.candidate.label for e in self._fixed_exclusions(slot)}
        motions = [m for m in self._stow_motions(slot) if m[0].label not in fixed]
        if not motions:
            return False
        reach = self._stow_reach()
        for c, _, _, push, _ in motions:
            far = reach[c.mode]  # (the pushed body, not grown, reaches no farther)
            if c.pose.distance(other) > far and _segment_distance(other, *push) > far:
                return False  # (a candidate that stays out of that chair's reach)
        at, _ = self.stow_met_by(slot, other)
        world = self._chair_world(other)
        with self._timings.timed("posture"):
            return all(
                c.label in at or not world.path_free(straight, push)
                for c, _, straight, push, _ in motions
            )

    def regrasp_allowed(
        self, first: GraspMode, second: GraspMode, chair: Pose2, clearance: float
    ) -> bool:
        """Whether a chair at ``chair`` held in ``first`` may be re-grasped in ``second``
        (nominal stance): for a switch to two arms the paper's rule (:func:`regrasp_decision`);
        for other switches the new posture must be inside the room with the same
        ``clearance`` [m]."""
        world, robot = self._room.world, self._bodies.robot
        offsets = self._grasps.offsets
        if second is GraspMode.TWO_ARM:
            chair_body = self._bodies.chair
            return regrasp_decision(
                world, first, chair, robot, chair_body, offsets, clearance
            ).regrasp
        base = chair @ offsets.base_in_chair(second)
        if not world.bounds_contain(robot, base):
            return False
        return world.collision.clearance(robot, base) > clearance


def _field_near(
    cmap: CSpaceMap, field: ReachField, pose: Pose2, reach_m: float = 0.3
) -> float | None:
    """The cost-to-go [m] at ``pose``: the least over the cells within ``reach_m`` [m] of the
    field plus the way from the cell to ``pose`` (a stance close to an obstacle lies off the
    conservative map); ``None`` when no cell there is reached."""
    lat = cmap.lattice
    iy, ix = lat.cell_of(pose.x, pose.y)
    r = math.ceil(reach_m / lat.cell)
    y0, y1 = max(0, iy - r), min(lat.ny, iy + r + 1)
    x0, x1 = max(0, ix - r), min(lat.nx, ix + r + 1)
    if y1 <= y0 or x1 <= x0:
        return None
    ys = lat.y0 + (np.arange(y0, y1) + 0.5) * lat.cell
    xs = lat.x0 + (np.arange(x0, x1) + 0.5) * lat.cell
    way = np.hypot(xs[None, :] - pose.x, ys[:, None] - pose.y)
    best = field.least(slice(y0, y1), slice(x0, x1), np.where(way <= reach_m, way, np.inf))
    return best if math.isfinite(best) else None


def _segment_distance(p: Pose2, a: Pose2, b: Pose2) -> float:
    """The distance [m] from the position of ``p`` to the segment between those of ``a`` and
    ``b``."""
    dx, dy = b.x - a.x, b.y - a.y
    span = dx * dx + dy * dy
    t = 0.0 if span == 0 else min(1.0, max(0.0, ((p.x - a.x) * dx + (p.y - a.y) * dy) / span))
    return math.hypot(p.x - (a.x + t * dx), p.y - (a.y + t * dy))
