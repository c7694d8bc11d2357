"""The slots that an automatic assignment may use.

A slot whose every stow candidate (p1..p3) is outside the room or meets the walls, tables or
other fixed obstacles can never take a chair, whatever the order: the chairs, which move, are
not what closes it.  With ``assignment: auto``, the chairs are matched with the other slots
before the sequencer orders them, so that a room with spare slots arranges every chair; a chair
left with such a slot (an explicit assignment, or too few open slots) fails at once, with the
candidates and what closes each (:meth:`ChairRefiner.refine`).

Two slots may also close each other: every open stow candidate of each meets a chair stowed in
the other (two seats side by side, nearer than the robot behind a chair is wide). Then at most
one of them can take a chair, in either order; the automatic assignment uses one slot of such a
pair where the open slots are enough for every chair without it.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import replace
from itertools import combinations

from tamp_chairs.domain import Domain
from tamp_chairs.domain.model import Chair, Slot
from tamp_chairs.domain.placement import auto_assignment
from tamp_chairs.motion import MotionLayer

__all__ = ["breaks_a_pair", "closed_slots", "exclusive_pairs", "open_slots", "usable_slots"]

log = logging.getLogger(__name__)


def closed_slots(domain: Domain, motion: MotionLayer) -> list[str]:
    """The ids of the slots of ``domain`` where no stow candidate is free of the fixed
    obstacles (:meth:`~tamp_chairs.motion.posture.PostureService.stow_blocked`), sorted."""
    return sorted(
        sid
        for sid, slot in domain.slots.items()
        if motion.posture.stow_blocked(slot.pose) is not None
    )


def exclusive_pairs(slots: Mapping[str, Slot], motion: MotionLayer) -> list[tuple[str, str]]:
    """The pairs of ``slots`` (ids, sorted) that close each other: a chair stowed in either
    closes every open stow candidate of the other
    (:meth:`~tamp_chairs.motion.posture.PostureService.stow_blocked_by`)."""
    posture = motion.posture
    return [
        (a, b)
        for a, b in combinations(sorted(slots), 2)
        if posture.stow_blocked_by(slots[a].pose, slots[b].pose)
        and posture.stow_blocked_by(slots[b].pose, slots[a].pose)
    ]


def _matching(
    chairs: Sequence[Chair], slots: Mapping[str, Slot], pairs: list[tuple[str, str]]
) -> dict[str, str]:
    """The least-distance matching of ``chairs`` with ``slots`` (:func:`auto_assignment`) that
    uses at most one slot of each of the exclusive ``pairs`` where the slots are enough: while
    it uses both slots of a pair, the one whose removal costs less is left out (the first of the
    pair when equal), as long as a slot remains for every chair."""
    poses = {c.id: c.pose for c in chairs}
    allowed = dict(slots)
    chosen = auto_assignment(chairs, allowed)
    while len(allowed) > len(chairs):
        both = _broken(chosen, pairs)
        if both is None:
            break
        options = []
        for k, drop in enumerate(both):
            rest = {s: v for s, v in allowed.items() if s != drop}
            m = auto_assignment(chairs, rest)
            cost = sum(poses[c].distance(slots[s].pose) for c, s in m.items())
            options.append((cost, k, rest, m))
        _, _, allowed, chosen = min(options, key=lambda o: (o[0], o[1]))
    return chosen


def usable_slots(
    domain: Domain, motion: MotionLayer
) -> tuple[dict[str, Slot], list[tuple[str, str]]]:
    """The slots of ``domain`` that a chair not yet in its slot may take: free, not closed
    (:func:`closed_slots`) and not closed by a chair already in its slot; and the exclusive
    pairs among them (:func:`exclusive_pairs`)."""
    posture = motion.posture
    taken = {domain.assignment[c.id] for c in domain.chairs if motion.room.in_slot(c.id)}
    closed = set(closed_slots(domain, motion))
    usable = {
        s: slot
        for s, slot in domain.slots.items()
        if s not in taken
        and s not in closed
        and not any(posture.stow_blocked_by(slot.pose, domain.slots[t].pose) for t in taken)
    }
    return usable, exclusive_pairs(usable, motion)


def open_slots(domain: Domain, motion: MotionLayer) -> Domain:
    """``domain`` with its automatic assignment made again where it gives a chair a slot
    that cannot take it: one that is not usable (:func:`usable_slots`: closed by the walls and
    tables or by a chair in its slot), or both slots of an exclusive pair.  The chairs in their
    slots keep them, the others are matched with the usable slots (least total distance, one
    slot of each exclusive pair where the slots are enough), and those left over, if the usable
    slots are too few, with the other free ones.  ``domain`` as it is with an explicit
    assignment, or where every chair's slot can take it; ``motion`` is its motion layer."""
    if not domain.assignment_auto:
        return domain
    stay = {c.id: domain.assignment[c.id] for c in domain.chairs if motion.room.in_slot(c.id)}
    usable, pairs = usable_slots(domain, motion)
    moving = {c.id: domain.assignment[c.id] for c in domain.chairs if c.id not in stay}
    if set(moving.values()) <= set(usable) and not breaks_a_pair(moving, pairs):
        return domain
    taken = set(stay.values())
    others = {s: v for s, v in domain.slots.items() if s not in taken and s not in usable}
    movable = [c for c in domain.chairs if c.id not in stay]
    chosen = _matching(movable, usable, pairs)
    left = [c for c in movable if c.id not in chosen]
    chosen.update(auto_assignment(left, others))
    assignment = {c.id: stay.get(c.id) or chosen[c.id] for c in domain.chairs}
    if assignment == dict(domain.assignment):
        return domain
    log.info(
        "automatic assignment made again: slots %s cannot take a chair (the walls and tables "
        "or the chairs in their slots close them); %d pairs of slots close each other",
        ", ".join(sorted(others)) or "none",
        len(pairs),
    )
    return replace(domain, assignment=assignment)


def breaks_a_pair(assignment: Mapping[str, str], pairs: list[tuple[str, str]]) -> bool:
    """Whether ``assignment`` (chair -> slot) uses both slots of one of ``pairs``."""
    return _broken(assignment, pairs) is not None


def _broken(assignment: Mapping[str, str], pairs: list[tuple[str, str]]) -> tuple[str, str] | None:
    """The first of ``pairs`` whose two slots ``assignment`` (chair -> slot) uses, if any."""
    used = set(assignment.values())
    return next(((a, b) for a, b in pairs if a in used and b in used), None)
