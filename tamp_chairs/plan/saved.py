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

    The domain is reloaded from the plan's ``domain_file`` and ``seed``; a relative path is
    tried from the working folder, then next to the plan and in the folders above it.

    Raises:
        PlanError: the plan cannot be read or is not valid (:meth:`Plan.load`), names no domain
            file that exists, or names a chair the domain does not have.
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
    domain_path = Path(plan.domain_file)
    if not domain_path.is_absolute() and not domain_path.is_file():
        for base in (path.parent, *path.resolve().parents):
            if (base / domain_path).is_file():
                domain_path = base / domain_path
                break
    if not domain_path.is_file():
        raise PlanError(
            f"domain file {plan.domain_file} not found (looked from the working folder, next "
            "to the plan and in the folders above it)",
            file=path,
            key="domain_file",
        )
    domain = load_domain(domain_path, seed=plan.seed)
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
