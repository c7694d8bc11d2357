"""The bodies that move and the chairs that stand, built once per value.

A collision world keeps the coal shapes of every moving body it was asked about, keyed by the
body object; building a new :class:`~tamp_chairs.geometry.Body` for a body it already knows
would grow that store on every call.  So every body here is interned: the same value gives the
same object, and the store holds one entry per distinct body (the robot, and the robot with a
chair per grasp mode and stance), however long the solve.

Nothing here runs a whole-body QP: a held chair's body takes the arm boxes of a
:class:`~tamp_chairs.motion.kinematics.Grasp` that the caller asked for.
"""

from __future__ import annotations

from typing import TypeVar

from tamp_chairs.geometry import Body, Box2, Part
from tamp_chairs.motion.kinematics import Grasp
from tamp_chairs.planning import HeldChair

__all__ = ["BodyFactory"]

T = TypeVar("T")


def grown(body: Body, margin: float) -> Body:
    """``body`` with every box grown by ``margin`` [m] on each side in plan view."""
    if margin == 0:
        return body
    return Body(body.name, grow_parts(body.parts, margin), body.outline)


def grow_parts(parts: tuple[Part, ...], margin: float) -> tuple[Part, ...]:
    """``parts`` grown by ``margin`` [m] on each side in plan view."""
    grow = 2 * margin
    return tuple(
        Part(Box2(p.box.pose, p.box.length + grow, p.box.width + grow), p.z_min, p.z_max)
        for p in parts
    )


def with_parts(body: Body, parts: tuple[Part, ...]) -> Body:
    """``body`` with more boxes; the plan-view outline (for the 2D methods) is kept."""
    return Body(body.name, body.parts + parts, body.outline)


class BodyFactory:
    """The planning bodies of one solve, interned by value.

    Args:
        base: the robot's base body (the base planners' envelope: the base outline at full
            height).
        chair: the chair's body in its own frame (the domain's ``chair_spec``).
        reset_arms: the arm boxes at the reset posture (base frame, not grown); empty without a
            whole-body solver.
        chair_margin, one_arm_margin, arm_margin: how much the held chair (with two hands, with
            one hand) and the arm boxes are grown [m] (see
            :class:`~tamp_chairs.motion.MotionOptions`).

    Attributes:
        base: as given.
        robot: the robot that drives: ``base`` plus the arm boxes at the reset posture (grown
            by ``arm_margin``), which move with it while no chair is held.
        chair: the chair's body, not grown (what the arms slide under the table top).
    """

    def __init__(
        self,
        base: Body,
        chair: Body,
        reset_arms: tuple[Part, ...],
        chair_margin: float,
        one_arm_margin: float,
        arm_margin: float,
    ) -> None:
        self._bodies: dict[Body, Body] = {}
        self._chairs: dict[str, Body] = {}
        self._margins = (chair_margin, one_arm_margin, arm_margin)
        self.base = self._intern(base)
        self.robot = self._intern(with_parts(base, grow_parts(reset_arms, arm_margin)))
        self.chair = self._intern(chair)
        self._chair_spec = chair

    def _intern(self, body: Body) -> Body:
        return self._bodies.setdefault(body, body)

    @property
    def count(self) -> int:
        """How many distinct bodies were built."""
        return len(self._bodies)

    def obstacle_chair(self, name: str) -> Body:
        """The body of chair ``name`` as an obstacle (named after it)."""
        if name not in self._chairs:
            self._chairs[name] = Body(name, self._chair_spec.parts, self._chair_spec.outline)
        return self._chairs[name]

    def held_body(self, grasp: Grasp, margin: float | None = None) -> Body:
        """A chair held in ``grasp`` (chair frame): its boxes grown by the margin of the grasp
        mode (or, with the arm boxes, by ``margin`` [m]: a chair moved straight, never
        turned, does not swing), with the arm boxes at the grasp posture, which are rigid with
        it while carried."""
        chair_margin, one_arm_margin, arm_margin = self._margins
        if margin is None:
            margin = one_arm_margin if grasp.mode.one_arm else chair_margin
        else:
            arm_margin = min(arm_margin, margin)
        body = grown(self.chair, margin)
        if grasp.arms:
            to_chair = grasp.chair_in_base.inverse()
            arms = tuple(
                Part(p.box.placed(to_chair), p.z_min, p.z_max)
                for p in grow_parts(grasp.arms, arm_margin)
            )
            body = with_parts(body, arms)
        return self._intern(body)

    def held(self, chair: str, grasp: Grasp, margin: float | None = None) -> HeldChair:
        """Chair ``chair`` held in ``grasp`` (its boxes grown by ``margin`` [m], default the
        grasp mode's)."""
        return HeldChair(chair, self.held_body(grasp, margin), grasp.chair_in_base)

    def carried(self, grasp: Grasp, margin: float | None = None) -> Body:
        """The robot with a chair held in ``grasp`` (and its arms), as one body (the chair's
        boxes grown by ``margin`` [m], default the grasp mode's, see :meth:`held_body`)."""
        held = self.held_body(grasp, margin)
        return self._intern(self.robot.merged(held, grasp.chair_in_base))

    def moving(self, held: HeldChair | None) -> Body:
        """The body that moves: the robot, or the robot and ``held`` as one (named
        ``robot+<chair>``, as :meth:`MotionProblem.moving_body` names it)."""
        if held is None:
            return self.robot
        return self._intern(self.robot.merged(held.body, held.in_base, f"robot+{held.id}"))
