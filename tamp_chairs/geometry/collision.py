"""Collision and distance queries through coal.

:class:`CollisionWorld` holds named obstacle bodies in a coal broadphase manager.  Moving bodies
(the robot, the robot with its held chair) are queried at a pose or along a path; every box of a
body is a 3D ``coal.Box`` with its own height range, so heights matter (a chair seat passes under
a table top, a robot does not).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

import coal
import numpy as np

from tamp_chairs.geometry.pose import Pose2
from tamp_chairs.geometry.shapes import Body, Part

__all__ = ["CollisionWorld", "PathCollision", "interpolate_path"]


def _transform(pose: Pose2, part: Part) -> coal.Transform3s:
    p = pose @ part.box.pose
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return coal.Transform3s(rot, np.array([p.x, p.y, part.z_center]))


def _objects(body: Body, pose: Pose2) -> list[coal.CollisionObject]:
    objs = []
    for part in body.parts:
        shape = coal.Box(part.box.length, part.box.width, part.height)
        obj = coal.CollisionObject(shape, _transform(pose, part))
        obj.computeAABB()
        objs.append(obj)
    return objs


#: The clearance [m] below which a sample is decided by the exact collision check alone (the
#: distance query is trusted only above it).
_CLEAR_MARGIN = 1e-4


@dataclass(frozen=True)
class PathCollision:
    """The first colliding sample of a path: the segment ``index`` (from pose ``index`` to
    ``index + 1``), the colliding ``pose`` and the obstacles hit."""

    index: int
    pose: Pose2
    obstacles: tuple[str, ...]


def interpolate_path(poses: Sequence[Pose2], radius: float, resolution: float) -> list[Pose2]:
    """Densify ``poses`` so that no point within ``radius`` [m] of the body origin moves more than
    ``resolution`` [m] between consecutive samples (translation plus ``radius`` times rotation)."""
    if not resolution > 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    out: list[Pose2] = list(poses[:1])
    for a, b in itertools.pairwise(poses):
        travel = a.distance(b) + radius * a.yaw_error(b)
        n = max(1, math.ceil(travel / resolution))
        out.extend(a.interpolate(b, k / n) for k in range(1, n + 1))
    return out


class _Query:
    """Reusable coal objects for one moving body: the shapes are built once, and each query
    only writes the parts' world transforms (computed for all parts at once with numpy)."""

    def __init__(self, body: Body) -> None:
        self.body = body
        self.objects = _objects(body, Pose2())
        parts = body.parts
        self._x = np.array([p.box.pose.x for p in parts])
        self._y = np.array([p.box.pose.y for p in parts])
        self._yaw = np.array([p.box.pose.yaw for p in parts])
        self._rot = np.zeros((len(parts), 3, 3))
        self._rot[:, 2, 2] = 1.0
        self._trans = np.zeros((len(parts), 3))
        self._trans[:, 2] = [p.z_center for p in parts]

    def place(self, pose: Pose2) -> Iterator[coal.CollisionObject]:
        """The parts' objects at ``pose``, each placed as it is taken (a query that stops at
        the first part that collides places no more)."""
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        self._trans[:, 0] = pose.x + c * self._x - s * self._y
        self._trans[:, 1] = pose.y + s * self._x + c * self._y
        yaw = self._yaw + pose.yaw
        cy, sy = np.cos(yaw), np.sin(yaw)
        rot = self._rot
        rot[:, 0, 0] = cy
        rot[:, 0, 1] = -sy
        rot[:, 1, 0] = sy
        rot[:, 1, 1] = cy
        for obj, r, t in zip(self.objects, rot, self._trans, strict=True):
            obj.setRotation(r)
            obj.setTranslation(t)
            obj.computeAABB()
            yield obj


class CollisionWorld:
    """Named obstacle bodies at poses, queried with coal.

    Example:
        >>> world = CollisionWorld()
        >>> world.add("table", Body.box("table", 1.2, 0.7, 0.7), Pose2(2.0, 0.0, 0.0))
        >>> world.in_collision(Body.box("robot", 0.7, 0.45, 1.3), Pose2(1.5, 0.0, 0.0))
        True
    """

    def __init__(self) -> None:
        self._manager = coal.DynamicAABBTreeCollisionManager()
        self._objects: dict[str, list[coal.CollisionObject]] = {}
        # every obstacle box's name, object and bounds (rows of ``lo``, ``hi``), for
        # :meth:`collisions`; made again after a change of the obstacles, from the bounds of
        # each obstacle's boxes (``_bounds``, made when it is added)
        self._boxes: tuple[list[str], list[coal.CollisionObject], np.ndarray, np.ndarray] | None
        self._boxes = None
        self._bounds: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._bodies: dict[str, tuple[Body, Pose2]] = {}
        self._queries: dict[int, _Query] = {}
        self._callback = coal.CollisionCallBackDefault()
        self._distance = coal.DistanceCallBackDefault()  # reused, cleared before each query
        self.checks = 0  # number of pose queries answered, for statistics

    # -- obstacles -----------------------------------------------------------------------------
    def add(self, name: str, body: Body, pose: Pose2) -> None:
        """Add obstacle ``name`` (replacing one of that name) at ``pose``."""
        if name in self._objects:
            self.remove(name)
        objs = _objects(body, pose)
        for obj in objs:
            self._manager.registerObject(obj)
        self._manager.setup()
        self._objects[name] = objs
        self._bounds[name] = (
            np.array([o.getAABB().min_ for o in objs]).reshape(-1, 3),
            np.array([o.getAABB().max_ for o in objs]).reshape(-1, 3),
        )
        self._boxes = None
        self._bodies[name] = (body, pose)

    def remove(self, name: str) -> None:
        """Remove obstacle ``name`` (no error if absent)."""
        for obj in self._objects.pop(name, []):
            self._manager.unregisterObject(obj)
        self._bounds.pop(name, None)
        self._boxes = None
        self._bodies.pop(name, None)
        self._manager.update()

    def names(self) -> tuple[str, ...]:
        """Names of the obstacles present."""
        return tuple(self._objects)

    # -- queries -------------------------------------------------------------------------------
    def _query(self, body: Body) -> _Query:
        q = self._queries.get(id(body))
        if q is None or q.body is not body:
            q = _Query(body)
            self._queries[id(body)] = q
        return q

    def in_collision(self, body: Body, pose: Pose2) -> bool:
        """Whether ``body`` at ``pose`` penetrates or touches any obstacle."""
        self.checks += 1
        cb = self._callback
        for obj in self._query(body).place(pose):
            cb.data.clear()
            self._manager.collide(obj, cb)
            if cb.data.result.isCollision():
                return True
        return False

    def collisions(self, body: Body, pose: Pose2) -> tuple[str, ...]:
        """Names of the obstacles that ``body`` at ``pose`` collides with (sorted)."""
        if not self.in_collision(body, pose):  # the broadphase answers the common case
            return ()
        hit: set[str] = set()
        req = coal.CollisionRequest()
        names, others, lo, hi = self._obstacle_boxes()
        for obj in self._query(body).place(pose):
            box = obj.getAABB()
            # the obstacle boxes whose bounds meet this part's (touching bounds meet)
            near = np.all((lo <= box.max_) & (hi >= box.min_), axis=1)
            for i in np.flatnonzero(near):
                if names[i] in hit:
                    continue
                res = coal.CollisionResult()
                if coal.collide(obj, others[i], req, res):
                    hit.add(names[i])
        return tuple(sorted(hit))

    def _obstacle_boxes(
        self,
    ) -> tuple[list[str], list[coal.CollisionObject], np.ndarray, np.ndarray]:
        """Every obstacle box: its obstacle's name, its object, and its bounds' lower and upper
        corners ``(n, 3)`` [m]."""
        if self._boxes is None:
            names = [n for n, objs in self._objects.items() for _ in objs]
            others = [o for objs in self._objects.values() for o in objs]
            bounds = [self._bounds[n] for n in self._objects]
            lo = np.concatenate([b[0] for b in bounds]) if bounds else np.empty((0, 3))
            hi = np.concatenate([b[1] for b in bounds]) if bounds else np.empty((0, 3))
            self._boxes = (names, others, lo, hi)
        return self._boxes

    def clearance(self, body: Body, pose: Pose2) -> float:
        """Smallest distance [m] from ``body`` at ``pose`` to any obstacle (negative when it
        penetrates; ``inf`` in an empty world)."""
        best = math.inf
        cb = self._distance
        for obj in self._query(body).place(pose):
            cb.data.clear()
            self._manager.distance(obj, cb)
            best = min(best, float(cb.data.result.min_distance))
        return best

    def _clear(self, body: Body, pose: Pose2, keep: float = 0.0) -> float | None:
        """``None`` if ``body`` at ``pose`` collides (or comes closer than ``keep`` [m] to an
        obstacle); otherwise how far [m] any of its points may move from there with no
        collision possible (its clearance less ``keep`` and a safety margin; 0 where only the
        exact collision check could tell)."""
        self.checks += 1
        best = self.clearance(body, pose)
        if best > keep + _CLEAR_MARGIN:
            return best - keep - _CLEAR_MARGIN
        if keep > 0:
            return None
        return None if self.in_collision(body, pose) else 0.0

    def _first_hit(
        self, body: Body, poses: Sequence[Pose2], resolution: float, keep: float = 0.0
    ) -> tuple[int, Pose2] | None:
        """Segment index and pose of the first colliding sample along ``poses`` (or closer
        than ``keep`` [m] to an obstacle).

        The samples are those of :func:`interpolate_path`.  A sample is skipped when the
        clearance at the last sample checked exceeds the distance [m] that any body point can
        have moved since (translation plus radius times rotation): it is provably free, so the
        answer is the one that checking every sample would give, with fewer queries where the
        path keeps away from the obstacles."""
        radius = body.radius
        if not poses:
            return None
        clear = self._clear(body, poses[0], keep)
        if clear is None:
            return 0, poses[0]
        moved = 0.0  # how far a body point can have moved since the last sample checked [m]
        for i, (a, b) in enumerate(itertools.pairwise(poses)):
            travel = a.distance(b) + radius * a.yaw_error(b)
            n = max(1, math.ceil(travel / resolution))
            for k in range(1, n + 1):
                moved += travel / n
                if moved < clear:
                    continue
                p = a.interpolate(b, k / n)
                c = self._clear(body, p, keep)
                if c is None:
                    return i, p
                clear, moved = c, 0.0
        return None

    def first_collision(
        self, body: Body, poses: Sequence[Pose2], resolution: float = 0.02
    ) -> PathCollision | None:
        """The first collision of ``body`` moving along ``poses``, checked at ``resolution`` [m]
        (no point of the body moves further between two checks), with the obstacles it hits,
        or ``None`` if the path is free."""
        hit = self._first_hit(body, poses, resolution)
        if hit is None:
            return None
        return PathCollision(hit[0], hit[1], self.collisions(body, hit[1]))

    def path_free(
        self, body: Body, poses: Sequence[Pose2], resolution: float = 0.02, keep: float = 0.0
    ) -> bool:
        """Whether ``body`` moves along ``poses`` without collision, checked at ``resolution``
        [m], and at least ``keep`` [m] off every obstacle at each sample; the cheap form of
        :meth:`first_collision` (no obstacle names)."""
        if keep < 0:
            raise ValueError(f"keep must be >= 0 m, got {keep}")
        return self._first_hit(body, poses, resolution, keep) is None

    def bodies(self) -> Iterable[tuple[str, Body, Pose2]]:
        """Every obstacle as ``(name, body, pose)``."""
        for name, (body, pose) in self._bodies.items():
            yield name, body, pose
