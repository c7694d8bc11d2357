"""The motion layer: refines one symbolic step at a time into collision-checked motions.

Its parts, each with one job:

- :class:`RoomState` (:mod:`.room`): the obstacles as they stand and every chair's pose; a held
  chair leaves the obstacles inside ``with room.lifted(chair):`` and is back when it ends;
- :class:`BodyFactory` (:mod:`.bodies`): the bodies that move (the robot with its arms, the
  robot carrying a chair), built once per value;
- :class:`GraspKinematics` (:mod:`.kinematics`): the robot model, the chair's geometry, the
  candidate offsets from the robot config and the whole-body QP calls, each solved once;
- :class:`PathService` (:mod:`.paths`): the base-planner plugin's paths, checked again with
  coal and kept; turns and pushes; the solve's budget;
- :class:`PostureService` (:mod:`.posture`): grasp and stow candidates in the room, ranked by
  the scorer plugin, and the re-grasp rule;
- :class:`MotionLayer` (:mod:`.layer`): builds the parts for one room; what a sequencer gets.
"""

from tamp_chairs.motion.bodies import BodyFactory
from tamp_chairs.motion.kinematics import Grasp, GraspKinematics
from tamp_chairs.motion.layer import MotionLayer
from tamp_chairs.motion.options import MotionOptions
from tamp_chairs.motion.paths import BUDGET_EXHAUSTED, PathResult, PathService
from tamp_chairs.motion.posture import PostureService
from tamp_chairs.motion.room import Lift, RoomState
from tamp_chairs.motion.timings import Timings

__all__ = [
    "BUDGET_EXHAUSTED",
    "BodyFactory",
    "Grasp",
    "GraspKinematics",
    "Lift",
    "MotionLayer",
    "MotionOptions",
    "PathResult",
    "PathService",
    "PostureService",
    "RoomState",
    "Timings",
]
