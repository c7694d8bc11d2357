"""Execute a plan in SAPIEN, open or closed loop, under seeded disturbances.

:func:`execute_plan` runs :class:`~tamp_chairs.verify.closed_loop.Execution`; closed loop, its
replans go through :class:`MotionReplanner`: the solve config's base-planner plugin in a
:class:`~tamp_chairs.motion.MotionLayer` of the room as the simulation shows it (every chair
where it actually stands, the held chair at its actual grasp, the arms where they are), so a
replanned path is checked again with coal like every planned one, and timed by the same
:class:`~tamp_chairs.plan.PlanBuilder` as the plan.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Pose2
from tamp_chairs.motion import Grasp, MotionLayer
from tamp_chairs.options import options_from_mapping
from tamp_chairs.plan import Plan
from tamp_chairs.planning import Budget
from tamp_chairs.robot import GraspMode
from tamp_chairs.solve import SolveConfig
from tamp_chairs.verify import Verification, VerifyOptions
from tamp_chairs.verify.disturbances import DisturbanceOptions
from tamp_chairs.verify.timeline import Inserted
from tamp_chairs.verify.tracking import ExecuteOptions

if TYPE_CHECKING:  # the closed loop imports SAPIEN
    from tamp_chairs.verify.closed_loop import ReplanRequest

__all__ = ["ExecutionRequest", "MotionReplanner", "execute_plan"]

log = logging.getLogger(__name__)

_MOVED = 1e-3  # a chair further than this from where the room has it is moved there [m]


@dataclass(frozen=True)
class ExecutionRequest:
    """How :func:`~tamp_chairs.solve.solve` executes its plan.

    Attributes:
        closed_loop: feedback and replanning (``False``: the plan open loop).
        disturbances: what disturbs the run (default: nothing).
        seed: the seed of the disturbances' draw.
        options: the closed loop's gains and tolerances.
    """

    closed_loop: bool = True
    disturbances: DisturbanceOptions = field(default_factory=DisturbanceOptions)
    seed: int = 0
    options: ExecuteOptions = field(default_factory=ExecuteOptions)


class MotionReplanner:
    """Replans through the planner plugin of ``config`` in a motion layer of ``domain``.

    Args:
        domain: the room (its chairs are moved to where the simulation has them).
        config: the solve config (planner, scorer, whole-body solver, motion options).
        time_s: the cap on one replan [s].
        local_m: a replan is a local motion problem: the planner may look for it within this
            far [m] of its start and goal first (``None``: over the whole room).
    """

    def __init__(
        self,
        domain: Domain,
        config: SolveConfig,
        time_s: float = 5.0,
        local_m: float | None = None,
    ) -> None:
        planner, scorer, wholebody = config.motion_plugins(domain.robot.model())
        self.layer = MotionLayer(
            domain, domain.robot.body(), planner, scorer, config.motion, wholebody
        )
        self.time_s, self.local_m = time_s, local_m
        self._robot = domain.robot.model()
        self._domain, self._config = domain, config

    def _sync(self, chairs: Mapping[str, Pose2], held: str) -> None:
        """Move the room's chairs (all but ``held``) to ``chairs``."""
        room = self.layer.room
        for cid, pose in chairs.items():
            if cid == held:
                continue
            now = room.pose(cid)
            if now.distance(pose) > _MOVED or now.yaw_error(pose) > _MOVED:
                with room.lifted(cid) as lift:
                    lift.set_down(pose)

    def replan(self, request: ReplanRequest) -> Inserted | None:
        """The base path from the request's start to its goal carrying its chair at its grasp,
        timed as the plan is; ``None`` where the planner found none (its status logged)."""
        r = request
        self._sync(r.chairs, r.chair)
        names = self._robot.joint_names
        reset = self._robot.reset_configuration()
        q = np.array([r.joints.get(n, float(v)) for n, v in zip(names, reset, strict=True)])
        layer = self.layer
        mode = GraspMode.named(r.mode or GraspMode.TWO_ARM)
        grasp = Grasp(mode, 0, r.in_base.inverse(), None, layer.grasps.arm_boxes(q))
        held = layer.bodies.held(r.chair, grasp)
        with layer.room.lifted(r.chair), layer.within(Budget(self.time_s)):
            result = layer.paths.plan(r.start, r.goal, held, self.local_m)
        if not result:
            log.info("replan of %s: %s %s", r.chair, result.status.value, result.message)
            return None
        scratch = Plan("replan", 0, layer.paths.planner_name, {})
        builder = layer.builder(scratch, r.start)
        builder.hold(r.chair, r.in_base)
        builder.move(result.path)
        tr = scratch.trajectory
        base = np.asarray(tr.base, dtype=float)
        chair = [(Pose2(*b) @ r.in_base).as_list() for b in base]
        return Inserted(np.asarray(tr.t, dtype=float), base, list(chair))

    def resolve(self, base: Pose2, chairs: Mapping[str, Pose2]) -> Plan | None:
        """The room solved again (the config's sequencer and plugins) with the robot at
        ``base`` and the chairs at ``chairs``, the same slots; ``None`` where that fails."""
        from tamp_chairs.domain import Chair, RobotSpec
        from tamp_chairs.errors import TampChairsError
        from tamp_chairs.solve import solve

        d = self._domain
        room = replace(
            d,
            chairs=tuple(Chair(c.id, chairs.get(c.id, c.pose)) for c in d.chairs),
            robot=RobotSpec(base, d.robot.config),
            assignment_auto=False,
        )
        try:
            result = solve(room, config=self._config, topview=False)
        except TampChairsError as exc:
            log.info("putting back: the room cannot be solved again: %s", exc)
            return None
        if not result.success:
            s = result.summary
            log.info("putting back: %d chairs not arranged", s.chairs_total - s.chairs_arranged)
        return result.plan


def execute_plan(
    domain: Domain,
    plan: Plan,
    request: ExecutionRequest | None = None,
    config: SolveConfig | None = None,
) -> Verification:
    """Execute ``plan`` in SAPIEN as ``request`` says, and judge every chair.

    Args:
        domain: the room the plan was made for.
        plan: the plan.
        request: open or closed loop, the disturbances and their seed (default: closed loop,
            nothing disturbed).
        config: the solve config: its ``verify_options`` are the physics, its planner plugin
            replans (default :class:`SolveConfig`).

    Raises:
        BackendMissing: sapien is not installed.
    """
    from tamp_chairs.verify.closed_loop import Execution
    from tamp_chairs.verify.disturbances import draw

    req = request or ExecutionRequest()
    cfg = config or SolveConfig()
    physics = options_from_mapping(VerifyOptions, cfg.verify_options, "verify_options")
    drawn = draw(req.disturbances, req.seed, domain, plan, physics)
    robot = domain.robot.model()
    if not req.closed_loop:
        return Execution(domain, plan, robot, drawn).run()
    replanner = MotionReplanner(domain, cfg, local_m=req.options.replan_window_m)
    return Execution(domain, plan, robot, drawn, req.options, replanner).run()
