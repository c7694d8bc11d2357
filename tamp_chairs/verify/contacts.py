"""Contact monitoring of a playback: the bodies that touch, as collision episodes, and the
chairs each collision is blamed on.

A contact between two bodies (the robot, a chair, a table, a wall) is a collision when its
impulse is over ``impulse_threshold`` or it overlaps deeper than ``penetration_tolerance_m``;
contacts with the floor, the grasping links on the backrest of a chair being handled, and the
robot touching the chair it holds (counted apart) are not.  Contacts seen at the first step are
the start poses' contacts.  An episode ends when the pair has not touched for three checks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from tamp_chairs.verify.options import VerifyOptions
from tamp_chairs.verify.result import Collision

if TYPE_CHECKING:
    from tamp_chairs.verify.scene import SimScene

__all__ = ["ChairTrack", "ContactMonitor"]

Owner = tuple[str, str]  # (body, part)
_UNSEEN: Any = object()  # a pair of components not looked up yet


@dataclass
class ChairTrack:
    """What the playback gathers about one chair: the largest tilt [rad], the largest tracking
    error against the plan while held [m, rad], the collisions blamed on it, and whether
    PhysX had it asleep at the last check."""

    max_tilt: float = 0.0
    tracking_m: float = 0.0
    tracking_rad: float = 0.0
    collisions: list[Collision] = field(default_factory=list)
    asleep: bool = False


@dataclass
class _Episode:
    """An open collision episode between two bodies."""

    time: float
    last: float
    bodies: tuple[str, str]
    links: tuple[str, str]
    impulse: float = 0.0
    penetration: float = 0.0

    def close(self) -> Collision:
        return Collision(
            self.time,
            self.bodies,
            self.links,
            self.impulse,
            self.last - self.time,
            self.penetration,
        )


class ContactMonitor:
    """The contacts of a scene, checked step by step (see the module docstring).

    Args:
        sim: the scene.
        options: the thresholds and the grasping links.
        spans: ``(start, end, chair)`` of each chair's handling [s]: a collision of the robot
            is blamed on the chair handled at the time, and on the chair it hit.
        tracks: chair id -> its track, where the collisions blamed on it are appended.

    Attributes:
        ignored: the chairs whose backrest the grasping links may touch (being handled).
        held: the chair held now, or ``None``.
        held_contacts: chair id -> checks in which the robot touched the chair it held
            elsewhere than with the grasping links on its backrest.
        start_contacts: chair id -> the bodies it touches at the start.
        robot_collisions: every closed collision of the robot.
        opened: how many collision episodes have begun.
    """

    def __init__(
        self,
        sim: SimScene,
        options: VerifyOptions,
        spans: Sequence[tuple[float, float, str]],
        tracks: dict[str, ChairTrack],
    ) -> None:
        self.sim, self.opt, self.spans, self.tracks = sim, options, spans, tracks
        self.grasp_links = set(options.grasp_links)
        self.ignored: set[str] = set()
        self.held: str | None = None
        self.held_contacts: dict[str, int] = {}
        self.start_contacts: dict[str, set[str]] = {cid: set() for cid in sim.chairs}
        self.robot_collisions: list[Collision] = []
        self._open: dict[tuple[str, str], _Episode] = {}
        self.opened = 0
        self._owner_ids = sim.owners_by_id()
        # (id, id) of two kept-alive components -> their owners (None: not a collision pair)
        self._pairs: dict[tuple[int, int], tuple[Owner, Owner] | None] = {}

    def check(self, t: float, first: bool) -> None:
        """Read the scene's contacts at time ``t`` [s]; ``first``: the start poses' contacts."""
        o = self.opt
        seen: set[tuple[str, str]] = set()
        pairs = self._pairs
        for c in self.sim.scene.get_contacts():
            b0, b1 = c.bodies
            ids = (id(b0), id(b1))
            pair = pairs.get(ids, _UNSEEN)
            if pair is _UNSEEN:
                pair = self._owners(b0, b1)
                if ids[0] in self._owner_ids and ids[1] in self._owner_ids:
                    pairs[ids] = pair  # ids of kept-alive wrappers are never reused
            if pair is None or self._expected(*pair):
                continue
            w0, w1 = pair
            impulse = 0.0
            sep = math.inf
            for p in c.points:
                impulse += float(np.linalg.norm(p.impulse))
                sep = min(sep, float(p.separation))
            pen = max(0.0, -sep)
            if first:
                if pen > o.penetration_tolerance_m / 2 or impulse > o.impulse_threshold:
                    for a, b in ((w0, w1), (w1, w0)):
                        if a[0] in self.start_contacts:
                            self.start_contacts[a[0]].add(b[0])
                continue
            if impulse <= o.impulse_threshold and pen <= o.penetration_tolerance_m:
                continue
            key = (w0[0], w1[0]) if w0[0] <= w1[0] else (w1[0], w0[0])
            seen.add(key)
            ep = self._open.get(key)
            if ep is None:
                links = (w0[1], w1[1]) if key[0] == w0[0] else (w1[1], w0[1])
                ep = self._open[key] = _Episode(t, t, key, links)
                self.opened += 1
            ep.last = t
            ep.impulse += impulse
            ep.penetration = max(ep.penetration, pen)
        gap = 3 * o.contact_every * o.dt
        for key in [k for k, ep in self._open.items() if k not in seen and t - ep.last > gap]:
            self._close(self._open.pop(key))

    def close_all(self) -> None:
        """Close every open episode (at the end of the playback)."""
        for ep in list(self._open.values()):
            self._close(ep)
        self._open.clear()

    def _owners(self, b0: Any, b1: Any) -> tuple[Owner, Owner] | None:
        """The (body, part) of the two components of a contact; ``None`` where a side is
        unknown, both are one body, or one is the floor."""
        w0, w1 = self._owner_ids.get(id(b0)), self._owner_ids.get(id(b1))
        if w0 is None:
            w0 = self.sim.owners.get(b0.entity.name)
        if w1 is None:
            w1 = self.sim.owners.get(b1.entity.name)
        if w0 is None or w1 is None or w0[0] == w1[0] or "floor" in (w0[0], w1[0]):
            return None
        return w0, w1

    def _expected(self, w0: Owner, w1: Owner) -> bool:
        """Whether a contact is not a collision: the grasping links on a handled chair's
        backrest, or the robot on the chair it holds (counted in :attr:`held_contacts`)."""
        if w0[0] == "robot" and w1[0] in self.ignored and self._intended(w0[1], w1[1]):
            return True
        if w1[0] == "robot" and w0[0] in self.ignored and self._intended(w1[1], w0[1]):
            return True
        if self.held is not None and {w0[0], w1[0]} == {"robot", self.held}:
            self.held_contacts[self.held] = self.held_contacts.get(self.held, 0) + 1
            return True
        return False

    def _intended(self, robot_link: str, chair_part: str) -> bool:
        return chair_part == "backrest" and robot_link in self.grasp_links

    def _close(self, ep: _Episode) -> None:
        col = ep.close()
        a, b = ep.bodies
        if "robot" in ep.bodies:
            self.robot_collisions.append(col)
            other = b if a == "robot" else a
            blamed = {other} if other in self.tracks else set()
            blamed |= {c for s, e, c in self.spans if s <= ep.time <= e}
            for cid in blamed:
                self.tracks[cid].collisions.append(col)
        else:
            for cid in ep.bodies:
                if cid in self.tracks:
                    self.tracks[cid].collisions.append(col)
