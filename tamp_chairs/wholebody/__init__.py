"""The whole-body solver role and its built-in, the CasADi QP of Eq. (6–11).

Importing this package registers ``casadi_qp`` as a ``wholebody`` plugin.
"""

from tamp_chairs.wholebody.base import (
    ARMS,
    ARMS_WAIST_LIFT,
    WholeBodyResult,
    WholeBodySolver,
    WholeBodyStatus,
)
from tamp_chairs.wholebody.casadi_qp import QP_SOLVERS, CasadiQP, QPOptions, StepQP
from tamp_chairs.wholebody.kinematics import (
    active_columns,
    dual_arm_jacobian,
    hand_errors,
    pose_error,
    task_error,
)

__all__ = [
    "ARMS",
    "ARMS_WAIST_LIFT",
    "QP_SOLVERS",
    "CasadiQP",
    "QPOptions",
    "StepQP",
    "WholeBodyResult",
    "WholeBodySolver",
    "WholeBodyStatus",
    "active_columns",
    "dual_arm_jacobian",
    "hand_errors",
    "pose_error",
    "task_error",
]
