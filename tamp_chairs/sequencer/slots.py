"""The slots that an automatic assignment may use.

A slot whose every stow candidate (p1..p3) is outside the room or meets the walls, tables or
other fixed obstacles can never take a chair, whatever the order: the chairs, which move, are
not what closes it.  With ``assignment: auto``, the chairs are matched with the other slots
before the sequencer orders them, so that a room with spare slots arranges every chair; a chair
left with such a slot (an explicit assignment, or too few open slots) fails at once, with the
candidates and what closes each (:meth:`ChairRefiner.refine`).
"""

from __future__ import annotations

import logging
from dataclasses import replace

from tamp_chairs.domain import Domain
from tamp_chairs.domain.placement import auto_assignment
from tamp_chairs.motion import MotionLayer

__all__ = ["closed_slots", "open_slots"]

log = logging.getLogger(__name__)


def closed_slots(domain: Domain, motion: MotionLayer) -> list[str]:
    """The ids of the slots of ``domain`` where no stow candidate is free of the fixed
    obstacles (:meth:`~tamp_chairs.motion.posture.PostureService.stow_blocked`), sorted."""
    return sorted(
        sid
        for sid, slot in domain.slots.items()
        if motion.posture.stow_blocked(slot.pose) is not None
    )


def open_slots(domain: Domain, motion: MotionLayer) -> Domain:
    """``domain`` with its automatic assignment made again without the closed slots
    (:func:`closed_slots`) where it gives a chair one of them: the chairs in their slots keep
    them, the others are matched with the open slots left (least total distance), and those
    left over, if the open slots are too few, with the closed ones.  ``domain`` as it is with
    an explicit assignment, or where no chair has a closed slot; ``motion`` is its motion
    layer."""
    if not domain.assignment_auto:
        return domain
    closed = set(closed_slots(domain, motion))
    if not closed & set(domain.assignment.values()):
        return domain
    stay = {c.id: domain.assignment[c.id] for c in domain.chairs if motion.room.in_slot(c.id)}
    movable = [c for c in domain.chairs if c.id not in stay]
    taken = set(stay.values())
    free = {s: slot for s, slot in domain.slots.items() if s not in taken}
    chosen = auto_assignment(movable, {s: v for s, v in free.items() if s not in closed})
    left = [c for c in movable if c.id not in chosen]
    chosen.update(auto_assignment(left, {s: v for s, v in free.items() if s in closed}))
    assignment = {c.id: stay.get(c.id) or chosen[c.id] for c in domain.chairs}
    log.info(
        "slots %s: no stow candidate is free of the walls and tables; the automatic "
        "assignment leaves them out",
        ", ".join(sorted(closed)),
    )
    return replace(domain, assignment=assignment)
