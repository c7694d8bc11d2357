"""Random chair placement and the minimum-distance chair-to-slot assignment."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from tamp_chairs.domain.model import Chair, ChairSpec, Slot
from tamp_chairs.geometry import Body, Box2, CollisionWorld, Pose2

__all__ = ["auto_assignment", "place_chairs_randomly"]


def place_chairs_randomly(
    world: CollisionWorld,
    spec: ChairSpec,
    count: int,
    region: tuple[float, float, float, float],
    clearance: float,
    rng: np.random.Generator,
    *,
    max_attempts: int = 20000,
    keep_out: Sequence[tuple[Body, Pose2]] = (),
    inside: Callable[[Box2], bool] | None = None,
) -> list[Chair]:
    """Place ``count`` chairs uniformly at random in ``region`` = (x_min, y_min, x_max, y_max)
    [m] with random headings, each at least ``clearance`` [m] from every obstacle of ``world``,
    from the bodies in ``keep_out`` and from the chairs placed before it; ``inside`` (where
    given) must accept the chair's outline (a room's outline: a non-rectangular floor).

    The chairs are added to ``world`` as they are placed (names ``c0``, ``c1``, ...).

    Raises:
        ValueError: not all chairs could be placed within ``max_attempts`` samples.
    """
    body = spec.body()
    grown = Body.box("clearance", spec.depth + 2 * clearance, spec.width + 2 * clearance, 2.0)
    x0, y0, x1, y1 = region
    for b, p in keep_out:
        world.add(f"__keep_out_{id(b)}_{p}", b, p)
    chairs: list[Chair] = []
    attempts = 0
    while len(chairs) < count:
        attempts += 1
        if attempts > max_attempts:
            raise ValueError(
                f"placed only {len(chairs)} of {count} chairs with clearance {clearance:g} m "
                f"after {max_attempts} attempts; lower the count or the clearance"
            )
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        pose = Pose2(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        if world.in_collision(grown, pose):
            continue
        if inside is not None and not inside(body.placed_outline(pose)):
            continue
        chair = Chair(f"c{len(chairs)}", pose)
        world.add(chair.id, body, pose)
        chairs.append(chair)
    for b, p in keep_out:
        world.remove(f"__keep_out_{id(b)}_{p}")
    return chairs


def auto_assignment(chairs: Sequence[Chair], slots: Mapping[str, Slot]) -> dict[str, str]:
    """The chair -> slot matching of minimum total distance [m] between chair start and slot.

    Solved exactly as a rectangular linear assignment (scipy's ``linear_sum_assignment``).
    Every chair gets a slot when there are at least as many slots; with fewer slots, the
    chairs matched are those of the least total distance.
    """
    if not chairs or not slots:
        return {}
    sids = list(slots)
    cost = np.array([[c.pose.distance(slots[s].pose) for s in sids] for c in chairs])
    rows, cols = linear_sum_assignment(cost)
    return {chairs[i].id: sids[j] for i, j in sorted(zip(rows, cols, strict=True))}
