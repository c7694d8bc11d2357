"""Entries into the keep-clear regions during a physics playback.

Keep-clear regions are not bodies in the SAPIEN scene (nothing physical stops a robot at a
door's swing); the playback measures where the robot's base and every chair are and reports
each entry as a :class:`~tamp_chairs.verify.result.Collision` with the region (links
``base``/``seat`` and ``keep_clear``, impulse 0), from the first check inside to the last.
"""

from __future__ import annotations

from collections.abc import Mapping

from tamp_chairs.domain import Domain
from tamp_chairs.geometry import Box2, Pose2
from tamp_chairs.geometry.solids import boxes_overlap
from tamp_chairs.verify.result import Collision

__all__ = ["KeepClearWatch"]


class KeepClearWatch:
    """Watches the robot's base outline ``robot_outline`` (base frame) and the chairs of
    ``domain`` against its keep-clear regions, each shrunk by ``tolerance`` [m] (the depth of
    an entry that is not reported)."""

    def __init__(self, domain: Domain, robot_outline: Box2, tolerance: float) -> None:
        self.robot_outline = robot_outline
        self.chair_outline = domain.chair_spec.body().outline
        self.regions = [
            (
                k.id,
                Box2(
                    k.area.pose,
                    max(k.area.length - 2 * tolerance, 1e-6),
                    max(k.area.width - 2 * tolerance, 1e-6),
                ),
            )
            for k in domain.keep_clear
        ]
        self._open: dict[tuple[str, str], Collision] = {}
        self.entries: list[Collision] = []

    def check(self, t: float, robot: Pose2, chairs: Mapping[str, Pose2]) -> None:
        """Check the robot at base pose ``robot`` and the chairs at ``chairs`` at time ``t``
        [s]."""
        if not self.regions:
            return
        placed = [("robot", "base", self.robot_outline.placed(robot))]
        placed += [(cid, "seat", self.chair_outline.placed(p)) for cid, p in chairs.items()]
        for name, link, outline in placed:
            for rid, region in self.regions:
                key = (name, rid)
                inside = boxes_overlap(outline, region)
                if inside and key not in self._open:
                    entry = Collision(t, (name, rid), (link, "keep_clear"), 0.0)
                    self._open[key] = entry
                    self.entries.append(entry)
                elif inside:
                    entry = self._open[key]
                    entry.duration_s = t - entry.time
                elif key in self._open:
                    del self._open[key]

    def of(self, body: str) -> list[Collision]:
        """The entries of ``body`` (``robot`` or a chair id)."""
        return [e for e in self.entries if e.bodies[0] == body]
