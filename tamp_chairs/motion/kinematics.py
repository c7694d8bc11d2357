"""Grasp kinematics: the robot model, the chair's geometry and the whole-body QP calls.

It answers, per grasp mode and stance, where the base stands relative to the chair
(:class:`~tamp_chairs.posture.CandidateOffsets`, read from the robot config), the arms' grasp
posture (an arms-only QP from the reset posture to the hand targets on the backrest) and the
arm push of a stow (a QP over arms, waist and lift from the grasp posture), each solved once
and kept.  The arm boxes at a posture come from forward kinematics only, never from a QP.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from tamp_chairs.geometry import Box2, Part, Pose2
from tamp_chairs.motion.timings import Timings
from tamp_chairs.posture import CandidateOffsets, GraspMode
from tamp_chairs.posture.reposition import RepositionStance

if TYPE_CHECKING:
    from tamp_chairs.robot import AeroRobot, ChairGeometry
    from tamp_chairs.wholebody import WholeBodyResult, WholeBodySolver

__all__ = ["Grasp", "GraspKinematics"]


@dataclass(frozen=True, eq=False)
class Grasp:
    """How the robot holds a chair in ``mode`` from stance ``variant`` (0: the nominal p1..p3,
    k: the robot's k-th extra stance).

    Attributes:
        base_in_chair: the base pose in the chair frame.
        joints: the whole-body QP's answer for the reach (``None``: no whole-body solver).
        arms: the arm boxes at the grasp posture (base frame, not grown); empty without a
            solver or when the QP did not reach the grasp.
    """

    mode: GraspMode
    variant: int
    base_in_chair: Pose2
    joints: WholeBodyResult | None
    arms: tuple[Part, ...]

    @property
    def chair_in_base(self) -> Pose2:
        """The held chair's pose in the base frame."""
        return self.base_in_chair.inverse()

    @property
    def reachable(self) -> bool:
        """Whether the hands reach the grasp (always, without a whole-body solver)."""
        return self.joints is None or bool(self.joints)


class GraspKinematics:
    """The robot model, the chair and the whole-body solver, with the QP answers kept.

    Args:
        chair: the chair's dimensions (the domain's ``chair_spec``).
        wholebody: the whole-body solver plugin (``None``: base motion only, no joints; the
            candidate offsets then come from ``robot``'s config).
        push_distance: how far in front of its slot the chair starts the final push [m].
        arm_push: the last part of a stow that the arms push [m].
        timings: where the QP time goes (phase ``wholebody``).
        robot: the robot without a solver (``None``: the shipped Aero; with a solver, the
            solver's robot is used).

    Attributes:
        robot: the robot model (the solver's, else ``robot``).
        chair: the chair's geometry the hand targets are placed on.
        offsets: the candidate base poses relative to a chair, from the robot config.
        arm_push: the last part of a stow that the arms push [m] (0 without a solver).
        step_s: the time of one step of the solver [s] (``QPOptions.dt``: no joint moves
            further than its velocity limit times it per step), so the time of one waypoint
            of its answers; 0 for a solver that names none (its waypoints are then timed by
            the joint velocity limits alone).
    """

    def __init__(
        self,
        chair: ChairGeometry,
        wholebody: WholeBodySolver | None,
        push_distance: float,
        arm_push: float,
        timings: Timings,
        robot: AeroRobot | None = None,
    ) -> None:
        from tamp_chairs.robot import ChairGeometry, default_robot

        self.wholebody = wholebody
        if wholebody is not None:
            self.robot: AeroRobot = wholebody.robot
        else:
            self.robot = default_robot() if robot is None else robot
        self.chair = ChairGeometry(
            chair.width, chair.depth, chair.height, chair.seat_height, chair.backrest_thickness
        )
        self.offsets = CandidateOffsets.from_robot(self.robot, push_distance)
        self.arm_push = arm_push if wholebody is not None else 0.0
        step_s = getattr(getattr(wholebody, "options", None), "dt", None)
        self.step_s = float(step_s) if isinstance(step_s, int | float) else 0.0
        self._timings = timings
        self._grasps: dict[tuple[GraspMode, int], Grasp] = {}
        self._pushes: dict[GraspMode, WholeBodyResult | None] = {}
        self._repositions: dict[RepositionStance, Grasp] = {}
        self._arms: dict[Any, tuple[Part, ...]] = {}

    # -- the joints of the robot -----------------------------------------------------------------
    @property
    def joint_names(self) -> list[str] | None:
        """The joints of the plan's trajectory, or ``None`` without a whole-body solver."""
        return None if self.wholebody is None else list(self.robot.joint_names)

    def reset_joints(self) -> list[float] | None:
        """The robot's reset configuration, or ``None`` without a whole-body solver."""
        if self.wholebody is None:
            return None
        return [float(v) for v in self.robot.reset_configuration()]

    def joint_velocity_limits(self) -> list[float] | None:
        """The velocity limit of every joint [rad/s or m/s] in configuration order, or ``None``
        without a whole-body solver."""
        if self.wholebody is None:
            return None
        return [float(v) for v in self.robot.velocity]

    def arm_boxes(self, q: Any = None) -> tuple[Part, ...]:
        """One bounding box per arm at configuration ``q`` (default: reset) in the base frame,
        not grown (fewer, slightly larger boxes than the links: 6x fewer coal queries); empty
        without a whole-body solver.  Forward kinematics only."""
        if self.wholebody is None:
            return ()
        if q is not None:
            q = np.asarray(q, dtype=float)
        key = None if q is None else tuple(np.round(q, 9))
        if key not in self._arms:
            parts = []
            for side in ("l_", "r_"):
                names = [n for n in self.robot.arm_box_names() if n.startswith(side)]
                if names:
                    arm = self.robot.planning_body(q, boxes=names)
                    lo = min(p.z_min for p in arm.parts)
                    hi = max(p.z_max for p in arm.parts)
                    box = Box2(arm.outline.pose, arm.outline.length, arm.outline.width)
                    parts.append(Part(box, lo, hi))
            self._arms[key] = tuple(parts)
        return self._arms[key]

    # -- the QP calls ----------------------------------------------------------------------------
    def grasp(self, mode: GraspMode, variant: int = 0) -> Grasp:
        """The grasp of ``mode`` from stance ``variant``: an arms-only QP from the reset posture
        to the hand targets on the backrest, solved on the first call and kept."""
        key = (mode, variant)
        if key not in self._grasps:
            base_in_chair = self.offsets.base_in_chair(mode, variant)
            joints = None
            if self.wholebody is not None:
                from tamp_chairs.wholebody import ARMS

                t0 = time.perf_counter()
                targets = self.robot.grasp_targets(mode.value, base_in_chair, self.chair)
                joints = self.wholebody.solve(self.robot.reset_configuration(), targets, ARMS)
                self._timings.add("wholebody", time.perf_counter() - t0)
            arms = self.arm_boxes(joints.q) if joints is not None and joints else ()
            self._grasps[key] = Grasp(mode, variant, base_in_chair, joints, arms)
        return self._grasps[key]

    def stow_push(self, mode: GraspMode) -> WholeBodyResult | None:
        """The last ``arm_push`` [m] of a stow in ``mode`` (nominal stance): a QP over arms,
        waist and lift from the grasp posture to the hands that much further forward; kept per
        mode.  ``None`` without a solver or when the grasp itself is not reached."""
        grasp = self.grasp(mode)
        if grasp.joints is None or not grasp.joints or self.wholebody is None:
            return None
        if mode not in self._pushes:
            from tamp_chairs.wholebody import ARMS_WAIST_LIFT

            t0 = time.perf_counter()
            targets = self.robot.grasp_targets(
                mode.value, grasp.base_in_chair, self.chair, advance=self.arm_push
            )
            result = self.wholebody.solve(grasp.joints.q, targets, ARMS_WAIST_LIFT)
            self._pushes[mode] = result
            self._timings.add("wholebody", time.perf_counter() - t0)
        return self._pushes[mode]

    def reposition_grasp(self, stance: RepositionStance) -> Grasp:
        """The grasp of a pull or side-push ``stance``: a QP over arms, waist and lift from the
        reset posture to the stance's hand target (the hand reaches over the seat or beside
        the chair), solved on the first call and kept."""
        if stance not in self._repositions:
            joints = None
            if self.wholebody is not None:
                import pinocchio as pin

                from tamp_chairs.robot.grasp import chair_to_base
                from tamp_chairs.wholebody import ARMS_WAIST_LIFT

                t0 = time.perf_counter()
                x, y, z, roll, pitch, yaw = stance.hand
                frame = pin.SE3(pin.rpy.rpyToMatrix(roll, pitch, yaw), np.array([x, y, z]))
                targets = chair_to_base(stance.base_in_chair, {stance.mode.sides[0]: frame})
                q0 = self.robot.reset_configuration()
                joints = self.wholebody.solve(q0, targets, ARMS_WAIST_LIFT)
                self._timings.add("wholebody", time.perf_counter() - t0)
            arms = self.arm_boxes(joints.q) if joints is not None and joints else ()
            self._repositions[stance] = Grasp(stance.mode, 0, stance.base_in_chair, joints, arms)
        return self._repositions[stance]
