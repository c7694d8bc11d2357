"""tamp-chairs: task and motion planning for a dual-arm mobile manipulator arranging chairs.

The public API::

    from tamp_chairs import load_domain, solve
    result = solve(load_domain("domains/school.yaml", seed=0), out_dir="runs/school")
"""

from tamp_chairs.domain import Domain, load_domain
from tamp_chairs.errors import DomainError, InputError, PluginNotFound, TampChairsError
from tamp_chairs.execute import ExecutionRequest, execute_plan
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import Action, Plan
from tamp_chairs.registry import register
from tamp_chairs.solve import SolveConfig, SolveResult, load_config, solve

__version__ = "0.1.0"

__all__ = [
    "Action",
    "Domain",
    "DomainError",
    "ExecutionRequest",
    "InputError",
    "Plan",
    "PluginNotFound",
    "Pose2",
    "SolveConfig",
    "SolveResult",
    "TampChairsError",
    "execute_plan",
    "load_config",
    "load_domain",
    "register",
    "solve",
]
