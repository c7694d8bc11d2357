"""The Aero robot: config, generated URDF, pinocchio model, joint groups, hand and grasp
frames, the planning footprint, and grasp/push targets on a chair's backrest."""

from tamp_chairs.robot.config import (
    GRASP_MODES,
    SIDES,
    CollisionBox,
    GraspSpec,
    HandSpec,
    JointSpec,
    RobotConfig,
    default_config_path,
    read_robot_config,
)
from tamp_chairs.robot.grasp import ChairGeometry, mode_sides
from tamp_chairs.robot.model import AeroRobot, default_robot, load_robot, write_urdf

__all__ = [
    "GRASP_MODES",
    "SIDES",
    "AeroRobot",
    "ChairGeometry",
    "CollisionBox",
    "GraspSpec",
    "HandSpec",
    "JointSpec",
    "RobotConfig",
    "default_config_path",
    "default_robot",
    "load_robot",
    "mode_sides",
    "read_robot_config",
    "write_urdf",
]
