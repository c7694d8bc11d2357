"""The robot's joint space: the movable joints in configuration order, their groups, position
and velocity limits, and the reset posture (plain numpy, no pinocchio)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.errors import ConfigError
from tamp_chairs.robot.config import RobotConfig

__all__ = ["JointSpace"]

FloatArray = NDArray[np.float64]


class JointSpace:
    """The configuration space ``q`` of a robot model.

    Args:
        config: the robot description (groups, velocity limits, reset posture).
        q_index: joint name -> index into q, in configuration order.
        lower, upper: position limits [rad or m], shape ``(nq,)``.

    Attributes:
        names: the movable joints in configuration order.
        groups: group name (lift, waist, left_arm, right_arm, neck) -> indices into q.
        lower, upper: position limits [rad or m]. velocity: velocity limits [rad/s or m/s].
    """

    def __init__(
        self, config: RobotConfig, q_index: Mapping[str, int], lower: FloatArray, upper: FloatArray
    ) -> None:
        self.config = config
        self._q_index = dict(q_index)
        self.names: tuple[str, ...] = tuple(q_index)
        self.groups: dict[str, tuple[int, ...]] = {
            g: tuple(self._q_index[j] for j in members) for g, members in config.groups.items()
        }
        self.lower, self.upper = lower, upper
        by_name = {j.name: j for j in config.movable_joints}
        self.velocity = np.zeros(len(lower))
        for name, i in self._q_index.items():
            self.velocity[i] = by_name[name].velocity

    def q_index(self, joint: str) -> int:
        """The index of ``joint`` in q.

        Raises:
            ConfigError: an unknown joint (the message lists the joints).
        """
        try:
            return self._q_index[joint]
        except KeyError:
            raise ConfigError(f"unknown joint {joint!r}; joints: {', '.join(self.names)}") from None

    def group_indices(self, groups: Sequence[str]) -> tuple[int, ...]:
        """The q indices of the union of ``groups``, sorted.

        Raises:
            ConfigError: an unknown group (the message lists the groups).
        """
        out: set[int] = set()
        for g in groups:
            if g not in self.groups:
                raise ConfigError(
                    f"unknown joint group {g!r}; groups: {', '.join(sorted(self.groups))}"
                )
            out.update(self.groups[g])
        return tuple(sorted(out))

    def reset_configuration(self) -> FloatArray:
        """The reset (home) posture [rad or m]: joints the config does not name are at 0
        (clipped into their limits)."""
        q = np.clip(np.zeros(len(self.lower)), self.lower, self.upper)
        for name, value in self.config.reset.items():
            q[self._q_index[name]] = value
        return q

    def within_limits(self, q: FloatArray, tol: float = 1e-9) -> bool:
        """Whether ``q`` lies inside the position limits (up to ``tol``)."""
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))
