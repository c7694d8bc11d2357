"""Plane geometry: SE(2) poses, boxes and bodies, obstacle elements, coal collision queries."""

from tamp_chairs.geometry.collision import CollisionWorld, PathCollision, interpolate_path
from tamp_chairs.geometry.elements import ObstacleElements, sample_contour
from tamp_chairs.geometry.pose import Pose2, path_length, wrap_angle
from tamp_chairs.geometry.shapes import Body, Box2, Part
from tamp_chairs.geometry.world import World

__all__ = [
    "Body",
    "Box2",
    "CollisionWorld",
    "ObstacleElements",
    "Part",
    "PathCollision",
    "Pose2",
    "World",
    "interpolate_path",
    "path_length",
    "sample_contour",
    "wrap_angle",
]
