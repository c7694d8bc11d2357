"""Build the planning :class:`~tamp_chairs.geometry.World` of a domain."""

from __future__ import annotations

from collections.abc import Mapping

from tamp_chairs.domain.model import Domain
from tamp_chairs.geometry import Pose2, World

__all__ = ["build_world"]


def build_world(
    domain: Domain, chair_poses: Mapping[str, Pose2] | None = None, element_spacing: float = 0.05
) -> World:
    """Walls, obstacles, keep-clear regions, tables and chairs of ``domain`` as obstacles;
    chairs at ``chair_poses`` (default: their start poses).  Obstacle names are the wall names
    and the ids of the obstacles, regions, tables and chairs."""
    world = World(domain.room.bounds, element_spacing)
    for name, body, pose in domain.static_bodies() + domain.keep_clear_bodies():
        world.add(name, body, pose)
    for t in domain.tables:
        world.add(t.id, domain.table_spec.body(t.id), t.pose)
    poses = {c.id: c.pose for c in domain.chairs}
    poses.update(chair_poses or {})
    for cid, pose in poses.items():
        world.add(cid, domain.chair_spec.body(cid), pose)
    return world
