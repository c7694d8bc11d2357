"""A saved ``plan.json`` with the domain it was made for, both checked before any work."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from tamp_chairs.errors import PlanError
from tamp_chairs.plan.model import Plan

if TYPE_CHECKING:
    from tamp_chairs.domain import Domain

__all__ = ["load_plan_and_domain"]


def load_plan_and_domain(plan_path: str | Path) -> tuple[Domain, Plan]:
    """A saved ``plan.json`` and the domain it was made for, both checked before any work.

    The domain is reloaded from the plan's ``domain_file`` and ``seed``, with the robot of its
    ``robot_file`` (none: the shipped Aero); a relative path is tried from the working folder,
    then next to the plan and in the folders above it.

    Raises:
        PlanError: the plan cannot be read or is not valid (:meth:`Plan.load`), names no domain
            file (or robot config) that exists, or names a chair the domain does not have.
        DomainError: the domain file is not valid.
    """
    from tamp_chairs.domain import load_domain

    path = Path(plan_path)
    plan = Plan.load(path)
    if not plan.domain_file or plan.domain_file == "<code>":
        raise PlanError(
            "names no domain file to reload (the plan was made for a room built in code)",
            file=path,
            key="domain_file",
        )
    domain_path = _find(path, plan.domain_file, "domain_file", "domain file")
    robot_path = (
        None
        if plan.robot_file is None
        else _find(path, plan.robot_file, "robot_file", "robot config")
    )
    domain = load_domain(domain_path, seed=plan.seed, robot=robot_path)
    plan.check_chairs((c.id for c in domain.chairs), file=path)
    if plan.assignment is not None:  # the sequencer chose the slots: verify against those
        slots = domain.slots
        for cid, sid in plan.assignment.items():
            if sid not in slots or cid not in domain.assignment:
                raise PlanError(
                    f"assigns chair {cid!r} to slot {sid!r}, which the domain does not have",
                    file=path,
                    key=f"assignment.{cid}",
                )
        domain = replace(domain, assignment={**domain.assignment, **plan.assignment})
    return domain, plan


def _find(plan_path: Path, name: str, key: str, what: str) -> Path:
    """The file ``name`` that the plan at ``plan_path`` names under ``key``: as it is, else
    next to the plan and in the folders above it."""
    found = Path(name)
    if not found.is_absolute() and not found.is_file():
        for base in (plan_path.parent, *plan_path.resolve().parents):
            if (base / found).is_file():
                found = base / found
                break
    if not found.is_file():
        raise PlanError(
            f"{what} {name} not found (looked from the working folder, next to the plan and "
            "in the folders above it)",
            file=plan_path,
            key=key,
        )
    return found
