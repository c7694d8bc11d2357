"""Shared by the routing scripts: a paper room (or a generated one) and its routing problem."""

from __future__ import annotations

import tempfile
from pathlib import Path

from tamp_chairs import registry
from tamp_chairs.domain import Domain, load_domain
from tamp_chairs.motion import MotionLayer
from tamp_chairs.sequencer.routing import room_problem
from tamp_chairs.sequencer.routing_model import OrderProblem

ROOT = Path(__file__).resolve().parents[1]
LAYOUTS = ("school", "face_to_face", "u_shape")


def paper_room(layout: str, seed: int) -> Domain:
    """The paper room ``layout`` (a domain file of ``domains/``) with chair seed ``seed``."""
    return load_domain(ROOT / "domains" / f"{layout}.yaml", seed=seed)


def generated(kind: str, chairs: int, seed: int) -> Domain:
    """A generated room of ``chairs`` chairs (as the scaling experiment makes them)."""
    from tamp_chairs.experiments.rooms import generated_room

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{kind}-{chairs}.yaml"
        path.write_text(generated_room(kind, chairs), encoding="utf-8")
        return load_domain(path, seed=seed)


def motion_of(domain: Domain) -> MotionLayer:
    """A motion layer of ``domain`` with the default planner and scorer (base motion only: no
    whole-body solver is needed for the cost model)."""
    planner = registry.create("planner", "lattice", {})
    scorer = registry.create("posture_scorer", "paper", {})
    return MotionLayer(domain, domain.robot.body(), planner, scorer)


def problem_of(domain: Domain) -> OrderProblem:
    """The first routing problem of ``domain`` (see :func:`motion_of`)."""
    return room_problem(domain, motion_of(domain))
