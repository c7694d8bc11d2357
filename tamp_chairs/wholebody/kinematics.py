"""The task side of the whole-body QP: hand pose errors and the dual-arm Jacobian (Eq. 10).

Both work on numpy arrays from pinocchio; they are the pieces the QP iteration
(:class:`~tamp_chairs.wholebody.casadi_qp.CasadiQP`) is made of, and are tested against finite
differences, on their own and as the QP calls them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from tamp_chairs.robot import AeroRobot

__all__ = ["active_columns", "dual_arm_jacobian", "hand_errors", "pose_error", "task_error"]

FloatArray = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def pose_error(current: pin.SE3, target: pin.SE3, out: FloatArray | None = None) -> FloatArray:
    """The error twist ``[e_p; e_r]`` (6,) from ``current`` to ``target`` in the base frame.

    ``e_p = p* - p`` [m] is the position error of the frame origin and
    ``e_r = log(R* R^T)`` [rad] the rotation error as a rotation vector in base axes, so that
    ``current`` moved with the twist reaches ``target`` to first order (the velocity
    ``v'_ag`` of Eq. 8 for a unit step).  Written into ``out`` (6,) when given (the QP's
    buffer), else into a new array; returned.
    """
    if out is None:
        out = np.empty(6)
    out[:3] = target.translation - current.translation
    out[3:] = pin.log3(target.rotation @ current.rotation.T)
    return out


def task_error(robot: AeroRobot, q: FloatArray, targets: Mapping[str, pin.SE3]) -> FloatArray:
    """The stacked error twists (6 per target, sides in the order of ``targets``) at ``q``."""
    poses = robot.hand_poses(q)
    return np.concatenate([pose_error(poses[s], t) for s, t in targets.items()])


def hand_errors(
    robot: AeroRobot, q: FloatArray, targets: Mapping[str, pin.SE3], sides: Sequence[str]
) -> dict[str, tuple[float, float]]:
    """side -> (position error [m], rotation error [rad]) of each hand of ``sides`` at ``q``
    against its target: the distance of the grasp frame's origin from the target's, and the
    angle of the rotation between them."""
    poses = robot.hand_poses(q)
    out: dict[str, tuple[float, float]] = {}
    for s in sides:
        delta = poses[s].actInv(targets[s])
        out[s] = (
            float(np.linalg.norm(targets[s].translation - poses[s].translation)),
            float(np.linalg.norm(pin.log3(delta.rotation))),
        )
    return out


def active_columns(
    robot: AeroRobot, sides: Sequence[str], groups: Sequence[str]
) -> NDArray[np.intp]:
    """The q indices that move in a solve: those of ``groups`` that can move at least one of
    the hands in ``sides`` (a one-arm target leaves the other arm out of the QP)."""
    wanted = set(robot.joints.group_indices(groups))
    model = robot.model
    moving: set[int] = set()
    for side in sides:
        joint = model.frames[robot.hand_frame(side)].parentJoint
        for jid in model.supports[joint]:
            if jid > 0:
                moving.add(int(model.joints[jid].idx_q))
    return np.array(sorted(wanted & moving), dtype=np.intp)


def dual_arm_jacobian(
    robot: AeroRobot,
    q: FloatArray,
    sides: Sequence[str],
    columns: NDArray[np.intp],
    out: FloatArray | None = None,
) -> FloatArray:
    """The dual-arm Jacobian of Eq. (10) at ``q``, shape ``(6 * len(sides), len(columns))``.

    ::

        J = [ J_common  J_left  0       ]
            [ J_common  0       J_right ]

    Each hand contributes its 6 rows (linear velocity of the grasp-frame origin [m/s], then
    angular velocity [rad/s], both in base axes) over the active ``columns``; the waist and
    lifter columns (``J_common``) are shared, and the zero blocks are the other arm's columns.

    Args:
        out: where to write ``J`` (the QP's parameter buffer); a new array when ``None``.

    Returns:
        ``out`` (or the new array).  ``robot.data`` is left at ``q``: its frame placements
        ``oMf`` are the hands' poses there, which the QP reads for the error twist.
    """
    model, data = robot.model, robot.data
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    if out is None:
        out = np.empty((6 * len(sides), len(columns)))
    for i, s in enumerate(sides):
        out[6 * i : 6 * i + 6] = pin.getFrameJacobian(model, data, robot.hand_frame(s), _LWA)[
            :, columns
        ]
    return out
