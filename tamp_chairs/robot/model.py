"""The Aero robot: the pinocchio model generated from the robot config, its hand and grasp
frames and forward kinematics, its joint space (:mod:`~tamp_chairs.robot.joints`), its planning
bodies (:mod:`~tamp_chairs.robot.bodies`), and the base stances and hand targets of its grasps
on a chair (from :mod:`~tamp_chairs.robot.grasp`).

All poses are in the robot's base frame (origin on the floor at the centre of the base
footprint, x forward, z up) unless said otherwise.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Collection
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from tamp_chairs.errors import ConfigError
from tamp_chairs.geometry import Body, Pose2
from tamp_chairs.robot.bodies import body_of_boxes, envelope
from tamp_chairs.robot.chair import ChairGeometry
from tamp_chairs.robot.config import SIDES, CollisionBox, RobotConfig, read_robot_config
from tamp_chairs.robot.grasp import chair_to_base, grasp_frames_in_chair, push_frames_in_chair
from tamp_chairs.robot.joints import JointSpace
from tamp_chairs.robot.modes import GraspMode
from tamp_chairs.robot.urdf import urdf_from_config

__all__ = ["AeroRobot", "load_robot", "write_urdf"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]


class AeroRobot:
    """The Aero model: pinocchio ``model``/``data`` with its frames and forward kinematics.

    Attributes:
        config: the robot description it was built from.
        model: the pinocchio model (``nq == nv``: revolute and prismatic joints only).
        data: a pinocchio data for ``model`` (not thread-safe: one robot per thread).
        joints: its :class:`~tamp_chairs.robot.joints.JointSpace` (joint indices, groups and
            limits), whose ``names``, ``groups``, ``lower``, ``upper`` and ``velocity`` are
            also the robot's ``joint_names``, ``groups``, ``lower``, ``upper``, ``velocity``.
    """

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        self._urdf = urdf_from_config(config)
        self.model: pin.Model = pin.buildModelFromXML(self._urdf)
        self.data: pin.Data = self.model.createData()
        if self.model.nq != self.model.nv:
            raise ConfigError("only revolute and prismatic joints are supported", file=config.file)
        names = [str(n) for n in self.model.names[1:]]
        q_index = {n: int(self.model.joints[self.model.getJointId(n)].idx_q) for n in names}
        lower = np.array(self.model.lowerPositionLimit, dtype=float)
        upper = np.array(self.model.upperPositionLimit, dtype=float)
        self.joints = JointSpace(config, q_index, lower, upper)
        self.joint_names: tuple[str, ...] = self.joints.names
        self.groups: dict[str, tuple[int, ...]] = self.joints.groups
        self.lower: FloatArray = self.joints.lower
        self.upper: FloatArray = self.joints.upper
        self.velocity: FloatArray = self.joints.velocity
        self._grasp_frames = {
            side: self._frame_id(config.hands[side].grasp, "grasp frame") for side in SIDES
        }
        log.debug("built %s: nq=%d, groups=%s", config.name, self.model.nq, self.groups)

    def _frame_id(self, name: str, what: str) -> int:
        if not self.model.existFrame(name):
            raise ConfigError(f"{what} {name!r} is not a frame of the model", file=self.config.file)
        return int(self.model.getFrameId(name))

    # -- description -----------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Number of joint positions."""
        return int(self.model.nq)

    def urdf(self) -> str:
        """The generated URDF (XML text)."""
        return self._urdf

    def reset_configuration(self) -> FloatArray:
        """The reset (home) posture, shape ``(nq,)`` [rad or m]
        (:meth:`JointSpace.reset_configuration`)."""
        return self.joints.reset_configuration()

    # -- frames ----------------------------------------------------------------------------------
    def hand_frame(self, side: str) -> int:
        """The pinocchio frame id of the grasp (tool) frame of hand ``side`` (left, right)."""
        if side not in SIDES:
            raise ConfigError(f"unknown hand {side!r}; expected one of: {', '.join(SIDES)}")
        return self._grasp_frames[side]

    def forward(self, q: FloatArray) -> None:
        """Forward kinematics of ``q`` into ``self.data`` (joints and frames)."""
        pin.framesForwardKinematics(self.model, self.data, q)

    def hand_poses(self, q: FloatArray) -> dict[str, pin.SE3]:
        """side -> pose of the grasp frame in the base frame at ``q``."""
        self.forward(q)
        return {s: pin.SE3(self.data.oMf[f]) for s, f in self._grasp_frames.items()}

    def frame_pose(self, q: FloatArray, frame: str) -> pin.SE3:
        """Pose of the frame (or link) named ``frame`` in the base frame at ``q``."""
        fid = self._frame_id(frame, "frame")
        self.forward(q)
        return pin.SE3(self.data.oMf[fid])

    def box_poses(self, q: FloatArray) -> list[tuple[CollisionBox, pin.SE3]]:
        """Every collision box with the pose of its centre in the base frame at ``q`` (for
        viewers and collision checks)."""
        self.forward(q)
        out: list[tuple[CollisionBox, pin.SE3]] = []
        for box in self.config.collision_boxes:
            link = self.data.oMf[self.model.getFrameId(box.link)]
            local = pin.SE3(pin.rpy.rpyToMatrix(*box.rpy), np.array(box.xyz))
            out.append((box, pin.SE3(link * local)))
        return out

    # -- planning bodies -------------------------------------------------------------------------
    @property
    def footprint(self) -> tuple[float, float]:
        """The nominal base footprint (length along x, width along y) [m] (0.70 x 0.45)."""
        return self.config.footprint

    def planning_body(
        self,
        q: FloatArray | None = None,
        name: str = "robot",
        boxes: Collection[str] | None = None,
    ) -> Body:
        """The robot as a planning :class:`~tamp_chairs.geometry.Body` in the base frame: the
        config's ``planning_boxes`` (or ``boxes``) at posture ``q`` (default: the reset
        posture), as :func:`~tamp_chairs.robot.bodies.body_of_boxes` makes them (the outline:
        the 0.72 x 0.45 base box, 0.018 m ahead of the base origin, for the Aero)."""
        q = self.reset_configuration() if q is None else q
        wanted = set(self.config.planning_boxes if boxes is None else boxes)
        return body_of_boxes(self.box_poses(q), wanted, name)

    def arm_box_names(self) -> tuple[str, ...]:
        """Collision boxes that are not part of the planning body: the arms (and hands)."""
        keep = set(self.config.planning_boxes)
        return tuple(b.name for b in self.config.collision_boxes if b.name not in keep)

    def envelope_body(self, name: str = "robot") -> Body:
        """The base outline of :meth:`planning_body` extruded from the floor to the top of the
        robot [m]: the conservative body the base planners move, which cannot slip under a
        table top (the arms stay above the base footprint while driving)."""
        return envelope(self.planning_body(name=name), name)

    # -- grasps ----------------------------------------------------------------------------------
    def base_in_chair(self, mode: str | GraspMode) -> Pose2:
        """The config's base pose in the chair frame for grasp ``mode`` (two_arm = p1,
        right = p2, left = p3).

        Raises:
            ConfigError: an unknown mode (the message lists the modes).
        """
        return Pose2(*self.config.grasp.base_in_chair[GraspMode.named(mode).value])

    def extra_stances(self, mode: str | GraspMode) -> list[Pose2]:
        """The config's further base poses in the chair frame for grasp ``mode`` (same hand
        targets as the nominal one; may be empty).

        Raises:
            ConfigError: an unknown mode (the message lists the modes).
        """
        stances = self.config.grasp.extra_stances.get(GraspMode.named(mode).value, ())
        return [Pose2(*v) for v in stances]

    def grasp_targets(
        self,
        mode: str | GraspMode,
        base_in_chair: Pose2 | None = None,
        chair: ChairGeometry | None = None,
        advance: float = 0.0,
    ) -> dict[str, pin.SE3]:
        """Hand targets (side -> grasp-frame pose in the base frame) for grasp ``mode``.

        Args:
            mode: two_arm, right or left (a name or a :class:`GraspMode`).
            base_in_chair: the base pose in the chair frame; default the config's for ``mode``.
            chair: the chair's dimensions; default the paper's chair.
            advance: the hands moved forward along the chair's x by this much [m] (holding
                and pushing the chair, e.g. the last bit of a stow).
        """
        base = self.base_in_chair(mode) if base_in_chair is None else base_in_chair
        frames = grasp_frames_in_chair(mode, self.config.grasp, chair or ChairGeometry(), advance)
        return chair_to_base(base, frames)

    def push_targets(
        self,
        mode: str | GraspMode,
        distance: float = 0.0,
        base_in_chair: Pose2 | None = None,
        chair: ChairGeometry | None = None,
    ) -> dict[str, pin.SE3]:
        """Hand targets (side -> grasp-frame pose in the base frame) for pushing the backrest
        forward by ``distance`` [m] from its rear face (see
        :func:`~tamp_chairs.robot.grasp.push_frames_in_chair`; the one-arm push is solved with
        groups arm, waist and lift)."""
        base = self.base_in_chair(mode) if base_in_chair is None else base_in_chair
        frames = push_frames_in_chair(mode, self.config.grasp, chair or ChairGeometry(), distance)
        return chair_to_base(base, frames)


def load_robot(path: str | Path | None = None) -> AeroRobot:
    """The robot of config ``path`` (default: the Aero config shipped with the package,
    identical to ``configs/robots/aero.yaml``).

    Raises:
        ConfigError: the config is not valid (the message names the file, key and line).
    """
    return AeroRobot(read_robot_config(path))


def write_urdf(path: str | Path, config: str | Path | None = None) -> Path:
    """Write the URDF of robot config ``config`` (default: the Aero) to ``path`` (folders are
    created) and return the path; this is what ``tamp-chairs robot --urdf OUT`` calls."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(load_robot(config).urdf(), encoding="utf-8")
    return out


@functools.lru_cache(maxsize=1)
def default_robot() -> AeroRobot:
    """The shipped Aero model, loaded once per process (do not mutate it)."""
    return load_robot()


@functools.lru_cache(maxsize=8)
def _robot_at(path: str) -> AeroRobot:
    return load_robot(path)


def robot_from(path: str | Path | None) -> AeroRobot:
    """The robot of config ``path``, loaded once per process per file (do not mutate it);
    ``None``: :func:`default_robot`.

    Raises:
        ConfigError: the config is not valid (the message names the file, key and line).
    """
    return default_robot() if path is None else _robot_at(str(path))
