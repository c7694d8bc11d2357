"""The robot-time cost model of the routing sequencer: how long moving one chair to one slot
takes, and how long the empty robot takes from one job to the next.

A job is "chair ``c`` into slot ``s``".  It starts where the base grasps the chair (the
nearest of its grasp stances p1..p3 that the robot can stand in) and ends where the base
stands when the chair reaches the front of the slot (two-arm).  Travel is measured on the
cost-to-go fields of the room's configuration-space map for the robot
(:func:`tamp_chairs.cspace.search.cost_to_go`: the way round the obstacles [m]; the field's
moves cost the same both ways, so the field *to* a pose is also the travel *from* it): one
field per slot and one per start pose of the robot, read at the stances.  The carry is
measured from the chair's two-arm stance.  Travel turns into time at the motion layer's
speeds: ``base_speed`` empty, ``base_speed_held`` carrying.  The handling of a chair (grasp,
stow, release) costs the options' fixed times.

The model is static: it sees the room as it stands when it is built (the chairs still to move
where they stand, the arranged ones in their slots).  The robot alone stands for the robot
carrying a chair (a lower bound: the robot is part of every body it moves).  Where a pose lies
off the map (no free cell near it, or none that the field reaches) the straight line stands in.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.cspace import CSpaceMap, map_for
from tamp_chairs.cspace.search import cost_to_go, free_cell_near
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import MotionLayer
from tamp_chairs.posture import GraspMode, grasp_candidates
from tamp_chairs.ranges import Checked, nonnegative

__all__ = ["Handling", "Job", "TravelModel"]

_Field = NDArray[np.float64]


@dataclass(frozen=True)
class Job:
    """Chair ``chair`` into slot ``slot`` (ids)."""

    chair: str
    slot: str


@dataclass(frozen=True)
class Handling(Checked):
    """The fixed times of handling one chair [s].

    Attributes:
        grasp_s: reach and close the hands after the approach [s].
        stow_s: the push into the slot, base and arms [s].
        release_s: open the hands and return the arms to the reset posture [s].
    """

    grasp_s: float = nonnegative(2.0)
    stow_s: float = nonnegative(2.4)
    release_s: float = nonnegative(2.8)

    @property
    def total_s(self) -> float:
        """Grasp, stow and release [s]."""
        return self.grasp_s + self.stow_s + self.release_s


class TravelModel:
    """Travel times in the room as ``motion`` has it now (see the module docstring).

    Args:
        motion: the motion layer (room, robot body, grasp offsets, speeds).
        slot_poses: slot id -> slot pose, for every slot a job may use.
    """

    def __init__(self, motion: MotionLayer, slot_poses: dict[str, Pose2]) -> None:
        self.motion = motion
        self.slot_poses = dict(slot_poses)
        self.cmap: CSpaceMap = map_for(motion.room.world, motion.bodies.robot)
        self._fields: dict[tuple[str, str], _Field | None] = {}
        self._from_slot: dict[tuple[str, str], float] = {}
        self._stances: dict[str, list[Pose2]] = {}
        o = motion.options
        self.speed, self.speed_held = o.base_speed, o.base_speed_held
        self._base_in_chair = motion.grasps.offsets.base_in_chair(GraspMode.TWO_ARM)
        self._push = o.push_distance

    # -- poses ---------------------------------------------------------------------------------
    def pickup(self, chair: str) -> Pose2:
        """The base pose where a job on ``chair`` starts: its two-arm grasp stance."""
        return self.motion.room.pose(chair) @ self._base_in_chair

    def dropoff(self, slot: str) -> Pose2:
        """The base pose where a job into ``slot`` ends: the chair in front of the slot."""
        return self.slot_poses[slot] @ Pose2(-self._push, 0.0, 0.0) @ self._base_in_chair

    # -- fields --------------------------------------------------------------------------------
    def _field(self, kind: str, key: str, goal: Pose2) -> _Field | None:
        hit = (kind, key)
        if hit not in self._fields:
            cell = free_cell_near(self.cmap, goal)
            self._fields[hit] = None if cell is None else cost_to_go(self.cmap, cell)
        return self._fields[hit]

    def _way(self, field: _Field | None, goal: Pose2, pose: Pose2) -> float:
        """The travel [m] from ``pose`` to the goal of ``field``: the field at the free cell
        nearest to ``pose`` plus the way to it; the straight line where the field says
        nothing."""
        straight = pose.distance(goal)
        if field is None:
            return straight
        cell = free_cell_near(self.cmap, pose)
        if cell is None:
            return straight
        value = float(field[cell])
        if not math.isfinite(value):
            return straight
        lat = self.cmap.lattice
        cx, cy = lat.x0 + (cell[1] + 0.5) * lat.cell, lat.y0 + (cell[0] + 0.5) * lat.cell
        return max(straight, value + math.hypot(cx - pose.x, cy - pose.y))

    def stances(self, chair: str) -> list[Pose2]:
        """The grasp stances p1..p3 of ``chair`` where the robot stands inside the room and
        clear of the obstacles (all three where none is)."""
        if chair not in self._stances:
            room, robot = self.motion.room, self.motion.bodies.robot
            offsets = self.motion.grasps.offsets
            poses = [c.pose for c in grasp_candidates(room.pose(chair), offsets)]
            free = [
                p
                for p in poses
                if room.world.bounds_contain(robot, p)
                and not room.world.collision.in_collision(robot, p)
            ]
            self._stances[chair] = free or poses
        return self._stances[chair]

    def _from(self, field: _Field | None, source: Pose2, chair: str) -> float:
        """The empty travel [m] from ``source`` (the goal of ``field``) to the nearest stance
        of ``chair``."""
        return min(self._way(field, source, p) for p in self.stances(chair))

    def empty_m(self, pose: Pose2, chair: str) -> float:
        """The empty robot's travel [m] from base pose ``pose`` to the nearest grasp stance of
        ``chair``."""
        key = f"{pose.x:.6f},{pose.y:.6f}"
        return self._from(self._field("pose", key, pose), pose, chair)

    def carry_m(self, job: Job) -> float:
        """The travel [m] carrying the chair of ``job`` from its pickup to the slot."""
        goal = self.dropoff(job.slot)
        return self._way(self._field("slot", job.slot, goal), goal, self.pickup(job.chair))

    def after_m(self, slot: str, chair: str) -> float:
        """The empty travel [m] from the end of a job into ``slot`` to the pickup of
        ``chair`` (kept: many jobs end at one slot)."""
        key = (slot, chair)
        if key not in self._from_slot:
            end = self.dropoff(slot)
            self._from_slot[key] = self._from(self._field("slot", slot, end), end, chair)
        return self._from_slot[key]

    # -- times ---------------------------------------------------------------------------------
    def matrices(
        self, jobs: Sequence[Job], start: Pose2
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Travel times [s] for ``jobs``: from ``start`` to each pickup ``(m,)``, from each
        job's end to each pickup ``(m, m)`` (empty speed) and of each job's carry ``(m,)``
        (held speed)."""
        m = len(jobs)
        first = np.array([self.empty_m(start, j.chair) / self.speed for j in jobs])
        between = np.zeros((m, m))
        for a, ja in enumerate(jobs):
            for b, jb in enumerate(jobs):
                if ja.chair != jb.chair:
                    between[a, b] = self.after_m(ja.slot, jb.chair) / self.speed
        carry = np.array([self.carry_m(j) / self.speed_held for j in jobs])
        return first, between, carry
