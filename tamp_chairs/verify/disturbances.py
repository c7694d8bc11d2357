"""Disturbances of a physics run, seeded: what the real world does that the plan did not model.

:class:`DisturbanceOptions` (``configs/disturbances/*.yaml``, read by the strict loader) gives
ranges; :func:`draw` turns them and a seed into one :class:`DisturbanceDraw` for a room: each
chair's mass, caster and wheel damping drawn from its range, the floor's friction, each chair's
true start pose off the perceived (planned) one, and the pushes on held chairs in mid-transport.
The same options, seed and plan always give the same draw.  No SAPIEN import.

Perception error is modelled the other way round: the plan is made for the perceived poses (the
domain's), and the chairs really stand a little off them in the simulation, so open and closed
loop run the same plan.  A true start pose that would overlap a wall, a table or another chair
is drawn closer to the perceived one (half the offset, then none).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tamp_chairs.domain import Domain, build_world
from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import Plan
from tamp_chairs.ranges import Checked, nonnegative, positive, within
from tamp_chairs.verify.options import VerifyOptions

__all__ = ["DisturbanceDraw", "DisturbanceOptions", "Push", "draw", "load_disturbances"]


@dataclass(frozen=True)
class DisturbanceOptions(Checked):
    """Ranges of the disturbances; each factor is drawn uniformly in ``[1 - s, 1 + s]``.

    Attributes:
        seed: the seed of the draw (a trial's seed is added to it).
        chair_mass_spread: relative spread of each chair's mass (every link scaled alike).
        caster_damping_spread, wheel_damping_spread: relative spread of each chair's swivel and
            wheel damping (sticky or free casters).
        caster_damping_max_scale: the damping factors are drawn in ``[1 - s, 1 + s]`` and then
            scaled by up to this much more for a sticky chair (1: none).
        floor_friction_spread: relative spread of the floor's (wheels') friction, one per room.
        start_position_noise_m: a chair's true start is off its perceived pose by up to this in
            each of x and y [m] ...
        start_yaw_noise_rad: ... and by up to this in heading [rad].
        push_probability: the chance that a held chair is pushed once in mid-transport.
        push_force_n: the push's horizontal force on the seat [N] ...
        push_duration_s: ... for this long [s]; the hands slip while it lasts (the grasp holds
            again where the push left the chair).
    """

    seed: int = nonnegative(0)
    chair_mass_spread: float = within(0.0, 0.9, 0.0)
    caster_damping_spread: float = within(0.0, 0.9, 0.0)
    caster_damping_max_scale: float = within(1.0, 100.0, 1.0)
    wheel_damping_spread: float = within(0.0, 0.9, 0.0)
    floor_friction_spread: float = within(0.0, 0.9, 0.0)
    start_position_noise_m: float = within(0.0, 0.3, 0.0)
    start_yaw_noise_rad: float = within(0.0, 0.6, 0.0)
    push_probability: float = within(0.0, 1.0, 0.0)
    push_force_n: float = nonnegative(0.0)
    push_duration_s: float = positive(0.3)

    @property
    def none(self) -> bool:
        """Whether these options disturb nothing."""
        return self == DisturbanceOptions(seed=self.seed)


@dataclass(frozen=True)
class Push:
    """A push on ``chair``'s seat from ``time`` [s of plan time] for ``duration`` [s]:
    ``force`` (x, y) [N] in the world frame."""

    chair: str
    time: float
    duration: float
    force: tuple[float, float]


@dataclass(frozen=True)
class DisturbanceDraw:
    """One room's disturbances.

    Attributes:
        chair_options: chair id -> the physics options of that chair (its masses and damping).
        options: the physics options of the room (the floor's friction).
        starts: chair id -> its true start pose (the perceived one plus the perception error).
        pushes: the pushes, in time order.
    """

    options: VerifyOptions
    chair_options: Mapping[str, VerifyOptions] = field(default_factory=dict)
    starts: Mapping[str, Pose2] = field(default_factory=dict)
    pushes: tuple[Push, ...] = ()

    def to_json(self) -> dict[str, object]:
        """Plain JSON data: what was drawn, per chair."""
        return {
            "wheel_friction": round(self.options.wheel_friction, 4),
            "chairs": {
                cid: {
                    "mass_kg": round(_mass(o), 3),
                    "caster_damping": round(o.caster_damping, 5),
                    "wheel_damping": round(o.wheel_damping, 5),
                }
                for cid, o in self.chair_options.items()
            },
            "start_offsets": {
                cid: [round(v, 4) for v in p.as_list()] for cid, p in self.starts.items()
            },
            "pushes": [
                {
                    "chair": p.chair,
                    "time": round(p.time, 3),
                    "force": [round(f, 2) for f in p.force],
                }
                for p in self.pushes
            ],
        }


def _mass(o: VerifyOptions) -> float:
    return o.chair_base_mass + o.seat_mass + o.backrest_mass + 5 * (o.caster_mass + o.wheel_mass)


def _factor(rng: np.random.Generator, spread: float) -> float:
    return float(rng.uniform(1.0 - spread, 1.0 + spread))


def draw(
    options: DisturbanceOptions,
    seed: int,
    domain: Domain,
    plan: Plan,
    physics: VerifyOptions,
) -> DisturbanceDraw:
    """The disturbances of ``plan`` in ``domain`` for trial ``seed`` (added to ``options.seed``).

    Args:
        options: the ranges.
        seed: the trial's seed.
        domain: the room (the chairs' perceived poses are ``plan.initial_chairs``).
        plan: the plan (the held spans, where the pushes fall).
        physics: the undisturbed physics options.
    """
    o = options
    rng = np.random.default_rng([o.seed, seed])
    room = dataclasses.replace(
        physics, wheel_friction=physics.wheel_friction * _factor(rng, o.floor_friction_spread)
    )
    chairs: dict[str, VerifyOptions] = {}
    for c in domain.chairs:
        m = _factor(rng, o.chair_mass_spread)
        sticky = float(rng.uniform(1.0, o.caster_damping_max_scale))
        chairs[c.id] = dataclasses.replace(
            room,
            chair_base_mass=physics.chair_base_mass * m,
            seat_mass=physics.seat_mass * m,
            backrest_mass=physics.backrest_mass * m,
            caster_damping=physics.caster_damping * _factor(rng, o.caster_damping_spread) * sticky,
            wheel_damping=physics.wheel_damping * _factor(rng, o.wheel_damping_spread) * sticky,
        )
    starts = _true_starts(o, rng, domain, plan)
    return DisturbanceDraw(room, chairs, starts, _pushes(o, rng, plan))


def _true_starts(
    o: DisturbanceOptions, rng: np.random.Generator, domain: Domain, plan: Plan
) -> dict[str, Pose2]:
    """Each chair's true start: its perceived pose plus a drawn offset, shrunk where it would
    overlap anything (the chairs placed one by one, in the domain's order)."""
    perceived = {cid: Pose2.from_array(p) for cid, p in plan.initial_chairs.items()}
    perceived = {c.id: perceived.get(c.id, c.pose) for c in domain.chairs}
    if o.start_position_noise_m == 0 and o.start_yaw_noise_rad == 0:
        return perceived
    world = build_world(domain)
    body = domain.chair_spec.body()
    for cid in set(perceived) & set(world.names()):
        world.remove(cid)
    out: dict[str, Pose2] = {}
    for cid, p in perceived.items():
        dx, dy = rng.uniform(-o.start_position_noise_m, o.start_position_noise_m, 2)
        dyaw = rng.uniform(-o.start_yaw_noise_rad, o.start_yaw_noise_rad)
        true = p
        for scale in (1.0, 0.5):
            cand = Pose2(p.x + scale * dx, p.y + scale * dy, p.yaw + scale * dyaw)
            if not world.collision.collisions(body, cand):
                true = cand
                break
        world.add(cid, body, true)
        out[cid] = true
    return out


def _pushes(o: DisturbanceOptions, rng: np.random.Generator, plan: Plan) -> tuple[Push, ...]:
    """A push with probability ``push_probability`` on each chair's transports, at a drawn
    time in the middle half of its longest transport, in a drawn direction."""
    if o.push_probability == 0 or o.push_force_n == 0:
        return ()
    t = plan.trajectory.t
    longest: dict[str, tuple[float, float]] = {}
    for a in plan.actions:
        if a.type != "transport":
            continue
        s, e = float(t[a.start]), float(t[a.end])
        best = longest.get(a.chair)
        if best is None or e - s > best[1] - best[0]:
            longest[a.chair] = (s, e)
    out = []
    for cid, (s, e) in longest.items():
        hit, frac, angle = rng.uniform(), rng.uniform(0.25, 0.75), rng.uniform(-math.pi, math.pi)
        if hit < o.push_probability and e - s > 2 * o.push_duration_s:
            f = o.push_force_n
            force = (f * math.cos(angle), f * math.sin(angle))
            out.append(Push(cid, s + frac * (e - s), o.push_duration_s, force))
    return tuple(sorted(out, key=lambda p: p.time))


def load_disturbances(path: str | Path) -> DisturbanceOptions:
    """:class:`DisturbanceOptions` from a YAML file (``configs/disturbances/*.yaml``), strict
    about keys, types and ranges.

    Raises:
        ConfigError: unknown key, wrong type or out-of-range value (the file and key named).
    """
    from tamp_chairs.config import read_yaml
    from tamp_chairs.options import options_from_node

    return options_from_node(DisturbanceOptions, read_yaml(path))
