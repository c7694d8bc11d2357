"""The state of the room: the obstacles as they stand now and every chair's pose.

Chairs leave the obstacles while the robot holds them and come back where they are set down.
:meth:`RoomState.lifted` pairs the two by construction: whatever happens inside the block, the
chair is back in the obstacles when it ends, where the block set it down or else where it was.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

from tamp_chairs.domain import Domain, build_world
from tamp_chairs.geometry import Body, CollisionWorld, Pose2, World
from tamp_chairs.motion.options import MotionOptions

__all__ = ["Lift", "RoomState"]


class Lift:
    """A chair the robot holds, inside :meth:`RoomState.lifted`.

    Attributes:
        chair: its id.
        start: its pose when it was lifted.
    """

    def __init__(self, room: RoomState, chair: str, start: Pose2) -> None:
        self._room = room
        self.chair = chair
        self.start = start
        self.end: Pose2 | None = None

    def set_down(self, pose: Pose2) -> None:
        """Put the chair at ``pose`` when the block ends (instead of back at ``start``)."""
        self.end = pose

    @contextmanager
    def let_go(self, pose: Pose2) -> Iterator[None]:
        """The chair stands at ``pose`` among the obstacles for the block (the robot lets go of
        it to grasp it again) and is held again after it."""
        self._room._put(self.chair, pose)
        try:
            yield
        finally:
            self._room.world.remove(self.chair)


class RoomState:
    """The obstacles of ``domain`` (walls, tables, chairs where they stand) and the chairs'
    poses, changed only through :meth:`lifted`.

    Args:
        domain: the room.
        chair_body: the obstacle body of a chair by id.
        options: the motion options; the room reads ``element_spacing`` (of the obstacle
            elements on contours [m]), ``arranged_tolerance`` ((position [m], heading [rad])
            within which a chair counts as in its slot) and ``push_distance`` (how far in
            front of its slot the chair starts the final push [m]).

    Attributes:
        world: the obstacles, for collision queries and the planners (read them, do not change
            them: the room changes through :meth:`lifted`).
    """

    def __init__(
        self,
        domain: Domain,
        chair_body: Callable[[str], Body],
        options: MotionOptions,
    ) -> None:
        self._domain = domain
        self._chair_body = chair_body
        self._options = options
        self.world: World = build_world(domain, element_spacing=options.element_spacing)
        self._poses: dict[str, Pose2] = {c.id: c.pose for c in domain.chairs}
        self._fixed: CollisionWorld | None = None

    # -- what stands where -----------------------------------------------------------------------
    def pose(self, chair: str) -> Pose2:
        """The pose of ``chair`` now."""
        return self._poses[chair]

    def slot(self, chair: str) -> Pose2:
        """The pose of ``chair`` stowed in its slot."""
        return self._domain.slot_of(chair).pose

    @property
    def chair_ids(self) -> tuple[str, ...]:
        """Every chair of the room, in the domain's order."""
        return tuple(self._poses)

    def table_of(self, chair: str) -> str:
        """The id of the table whose slot ``chair`` belongs to."""
        return self._domain.slot_of(chair).table

    def pre_slot(self, chair: str) -> Pose2:
        """The chair pose ``push_distance`` in front of its slot, facing the table."""
        return self.slot(chair) @ Pose2(-self._options.push_distance, 0.0, 0.0)

    def in_slot(self, chair: str) -> bool:
        """Whether ``chair`` is in its slot within ``arranged_tolerance``."""
        slot = self.slot(chair)
        pose = self._poses[chair]
        tol_m, tol_rad = self._options.arranged_tolerance
        return pose.distance(slot) <= tol_m and pose.yaw_error(slot) <= tol_rad

    def key(self) -> tuple[tuple[str, float, float, float], ...]:
        """The obstacles and their poses, as a key for answers that depend on them."""
        poses = ((n, self.world.outline(n).pose) for n in self.world.names())
        return tuple(sorted((n, p.x, p.y, p.yaw) for n, p in poses))

    def chairs_world(self, chairs: list[str]) -> CollisionWorld:
        """A collision world of only ``chairs`` where they stand (fewer obstacles to query when
        only chairs can be in the way)."""
        return self._world_of(lambda name: name in chairs)

    def fixed_world(self) -> CollisionWorld:
        """A collision world of the obstacles that never move: all but the chairs (walls,
        tables, other obstacles, keep-clear areas); built once."""
        if self._fixed is None:
            chairs = set(self._poses)
            self._fixed = self._world_of(lambda name: name not in chairs)
        return self._fixed

    def _world_of(self, keep: Callable[[str], bool]) -> CollisionWorld:
        """A collision world of the obstacles whose name ``keep`` accepts, where they stand."""
        world = CollisionWorld()
        for name, body, pose in self.world.collision.bodies():
            if keep(name):
                world.add(name, body, pose)
        return world

    # -- changes ---------------------------------------------------------------------------------
    @contextmanager
    def lifted(self, chair: str) -> Iterator[Lift]:
        """``chair`` out of the obstacles for the block (the robot holds it); when the block
        ends it is put back where :meth:`Lift.set_down` said, or else (also when the block
        raises) where it stood."""
        lift = Lift(self, chair, self._poses[chair])
        self.world.remove(chair)
        ok = False
        try:
            yield lift
            ok = True
        finally:
            self._put(chair, lift.end if ok and lift.end is not None else lift.start)

    def _put(self, chair: str, pose: Pose2) -> None:
        """``chair`` into the obstacles at ``pose``."""
        self.world.add(chair, self._chair_body(chair), pose)
        self._poses[chair] = pose
