"""Physics verification: every plan played back in SAPIEN (CPU PhysX, no renderer).

The scene (:mod:`tamp_chairs.verify.scene`) has the room's walls and tables, every chair as an
articulation on five casters, and the robot from its generated URDF; the playback
(:mod:`tamp_chairs.verify.playback`) drives the robot along the plan, grasps the backrest with
a stiff drive and pushes the chair on its casters, monitors contacts and tipping, and judges
every chair against its slot.  SAPIEN is imported only when a plan is verified, so this
package's options and results stay cheap to import.
"""

from __future__ import annotations

from pathlib import Path

from tamp_chairs.domain import Domain
from tamp_chairs.plan import Plan, load_plan_and_domain
from tamp_chairs.verify.options import VerifyOptions
from tamp_chairs.verify.result import ChairVerification, Collision, Verification

__all__ = [
    "ChairVerification",
    "Collision",
    "Verification",
    "VerifyOptions",
    "load_verify_options",
    "verify_file",
    "verify_plan",
]


def verify_plan(domain: Domain, plan: Plan, options: VerifyOptions | None = None) -> Verification:
    """Simulate ``plan`` in ``domain`` and judge every chair, moved or not.

    Args:
        domain: the room the plan was made for (its chairs start at ``plan.initial_chairs``).
        plan: the plan to check.
        options: physics and tolerances (default :class:`VerifyOptions`).

    Raises:
        BackendMissing: sapien is not installed.
    """
    from tamp_chairs.verify.playback import run_verification

    return run_verification(domain, plan, options or VerifyOptions())


def verify_file(
    plan_path: str | Path, options: VerifyOptions | None = None
) -> tuple[Domain, Plan, Verification]:
    """Re-check a saved ``plan.json``: the domain is reloaded from the plan's ``domain_file``
    and ``seed`` (:func:`~tamp_chairs.plan.load_plan_and_domain`).

    The plan and the domain are checked before any physics starts.

    Raises:
        PlanError: the plan cannot be read, is not a valid plan (:meth:`Plan.load`), names no
            domain file that exists, or names a chair the domain does not have.
        DomainError: the domain file is not valid.
    """
    domain, plan = load_plan_and_domain(plan_path)
    return domain, plan, verify_plan(domain, plan, options)


def load_verify_options(path: str | Path) -> VerifyOptions:
    """:class:`VerifyOptions` from a YAML file (``configs/verify.yaml``), strict about keys.

    Raises:
        ConfigError: unknown key, wrong type or out-of-range value (file, key and line named).
    """
    from tamp_chairs.config import read_yaml
    from tamp_chairs.options import options_from_node

    return options_from_node(VerifyOptions, read_yaml(path))
