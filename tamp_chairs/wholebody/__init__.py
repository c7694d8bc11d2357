"""The whole-body solver role and its built-in, the CasADi QP of Eq. (6–11).

Importing this package registers ``casadi_qp`` as a ``wholebody`` plugin.  The package
publishes the ``__all__`` of :mod:`~tamp_chairs.wholebody.base` (the role),
:mod:`~tamp_chairs.wholebody.kinematics` (the task side: pose errors, the dual-arm Jacobian)
and :mod:`~tamp_chairs.wholebody.casadi_qp` (the QP).
"""

from tamp_chairs.wholebody import base, casadi_qp, kinematics
from tamp_chairs.wholebody.base import *  # noqa: F403
from tamp_chairs.wholebody.casadi_qp import *  # noqa: F403
from tamp_chairs.wholebody.kinematics import *  # noqa: F403

__all__: list[str] = []
__all__ += base.__all__
__all__ += kinematics.__all__
__all__ += casadi_qp.__all__
