"""Posture selection in the current room: which grasp and stow candidates are free, ranked by
the scorer plugin, and whether a re-grasp has room."""

from __future__ import annotations

from tamp_chairs.geometry import Pose2
from tamp_chairs.motion.bodies import BodyFactory
from tamp_chairs.motion.kinematics import GraspKinematics
from tamp_chairs.motion.room import RoomState
from tamp_chairs.motion.timings import Timings
from tamp_chairs.posture import (
    GraspMode,
    PostureScorer,
    Selection,
    grasp_candidates,
    regrasp_decision,
    select_candidates,
    stow_candidates,
)

__all__ = ["PostureService"]


class PostureService:
    """Grasp and stow candidates (p1..p3, then the robot's extra stances) in the room as it
    is now.

    Args:
        room: the room.
        bodies: the bodies that move.
        grasps: the grasp kinematics (candidate offsets and grasp postures).
        scorer: the posture-scorer plugin.
        extra_stances: try the robot's extra stances after p1..p3.
        timings: where the time goes (phase ``posture``).
    """

    def __init__(
        self,
        room: RoomState,
        bodies: BodyFactory,
        grasps: GraspKinematics,
        scorer: PostureScorer,
        extra_stances: bool,
        timings: Timings,
    ) -> None:
        self._room = room
        self._bodies = bodies
        self._grasps = grasps
        self._scorer = scorer
        self._extra_stances = extra_stances
        self._timings = timings

    def grasp_selection(self, chair: str, robot_pose: Pose2) -> Selection:
        """Grasp candidates p1..p3 around ``chair``, colliding ones excluded, ranked; then, with
        ``extra_stances``, the robot's extra stances, ranked among themselves."""
        with self._timings.timed("posture"):
            bodies = dict.fromkeys(GraspMode, self._bodies.robot)
            offsets = self._grasps.offsets
            sel = Selection((), ())
            for extra in (False, True) if self._extra_stances else (False,):
                cands = grasp_candidates(self._room.pose(chair), offsets, extra=extra)
                more = select_candidates(
                    cands, self._room.world, bodies, self._scorer, robot_pose.position, [chair]
                )
                sel = Selection(sel.ranked + more.ranked, sel.excluded + more.excluded)
            return sel

    def stow_selection(self, chair: str, robot_pose: Pose2) -> Selection:
        """Stow candidates p1..p3 at ``chair``'s slot (the chair must be lifted), ranked; each
        checked with the robot carrying a chair in the candidate's mode."""
        with self._timings.timed("posture"):
            cands = stow_candidates(self._room.slot(chair), self._grasps.offsets)
            grasps = {m: self._grasps.grasp(m) for m in GraspMode}
            bodies = {m: self._bodies.carried(g) for m, g in grasps.items()}
            world = self._room.world
            return select_candidates(cands, world, bodies, self._scorer, robot_pose.position)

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
