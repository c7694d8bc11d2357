"""Options of the physics verification: rates, masses, friction, drives, tolerances.

Plain data (no SAPIEN import): a frozen dataclass validated on construction, loadable from YAML
with :func:`tamp_chairs.config.options_from_node` (``configs/verify.yaml``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

__all__ = ["VerifyOptions"]


@dataclass(frozen=True)
class VerifyOptions:
    """How a plan is played back in SAPIEN (CPU PhysX) and judged.

    Simulation:
        physics_hz: physics rate [Hz]. solver_iterations: PhysX position iterations per step.
        side_push_solver_iterations: the robot's and the chair's while the robot holds a
        chair that it pushes sideways (``side_push``, from the grasp to the release).  A
        one-hand drive loaded across the arm converges only with more: at 4, the shoulder
        lags its target by degrees (no drive of that stiffness would) and a chair pushed
        0.1 m turns 5-6 degrees and runs 4-5 cm forward; from 32 on, the motion no longer
        changes (within 1.5 degrees and 3 mm).
        settle_s: simulated time after the plan's end before the final state is judged [s].
    Chair (an articulation: five-star base, five casters with swivel and wheel joints, a
    swivelling seat with its backrest):
        chair_base_mass, seat_mass, backrest_mass, caster_mass, wheel_mass: [kg].
        leg_radius: from the column to a caster's swivel axis [m]. wheel_radius: [m].
        caster_trail: horizontal offset of the wheel axle behind the swivel axis [m].
        caster_damping, wheel_damping: joint damping [N m s/rad].
        seat_damping: damping of the seat swivel [N m s/rad]; seat_friction: its friction [N m].
        wheel_friction: friction coefficient of wheels on the floor; body_friction: of every
        other contact (chairs, tables, walls, robot).
    Robot (the generated URDF on a planar x, y, yaw joint chain, every joint position-driven):
        base_stiffness [N/m, N m/rad], base_damping [N s/m, N m s/rad], base_mass [kg]: the
        drives that move the base along the planned trajectory and the base's mass.
        joint_stiffness [N m/rad or N/m], joint_damping: the drives of the arm, waist and lift
        joints towards the planned joint trajectory.
    Grasp (a drive between each grasping hand and the backrest, created at the grasp and
    removed at the release; horizontal position and yaw stiff, height and tilt free so the
    chair stays on its casters):
        grasp_stiffness [N/m], grasp_damping [N s/m], grasp_twist_stiffness [N m/rad],
        grasp_twist_damping [N m s/rad].
        grasp_links: robot links that may touch the grasped chair's backrest from the start of
        the grasp to the end of the release (the intended hand-backrest contact).
    Judgement:
        position_tolerance_m, yaw_tolerance_rad: final chair pose against its slot [m, rad].
        tilt_threshold_rad: a chair whose base tilts more than this has tipped [rad].
        impulse_threshold: a contact is a collision when its impulse in one step exceeds
        this [N s] ... penetration_tolerance_m: ... or when the bodies overlap deeper [m].
        rest_speed: at rest means slower than this [m/s] ... rest_angular_speed: [rad/s].
        contact_every: check contacts every this many physics steps.
    """

    physics_hz: float = 120.0
    solver_iterations: int = 4
    side_push_solver_iterations: int = 32
    settle_s: float = 1.0
    chair_base_mass: float = 4.0
    seat_mass: float = 3.0
    backrest_mass: float = 2.0
    caster_mass: float = 0.05
    wheel_mass: float = 0.08
    leg_radius: float = 0.215
    wheel_radius: float = 0.03
    caster_trail: float = 0.025
    caster_damping: float = 0.01
    wheel_damping: float = 0.02
    seat_damping: float = 0.5
    seat_friction: float = 0.2
    wheel_friction: float = 0.8
    body_friction: float = 0.4
    base_stiffness: float = 2.0e6
    base_damping: float = 4.0e4
    base_mass: float = 60.0
    joint_stiffness: float = 1.0e5
    joint_damping: float = 2.0e3
    grasp_stiffness: float = 2.0e4
    grasp_damping: float = 8.0e2
    grasp_twist_stiffness: float = 2.0e3
    grasp_twist_damping: float = 1.0e2
    grasp_links: tuple[str, ...] = tuple(
        f"{s}_{link}"
        for s in ("l", "r")
        for link in ("hand_link", "wrist_center", "forearm_link", "elbow_link", "upperarm_link")
    )
    position_tolerance_m: float = 0.05
    yaw_tolerance_rad: float = math.radians(5.0)
    tilt_threshold_rad: float = math.radians(10.0)
    impulse_threshold: float = 1.0e-3
    penetration_tolerance_m: float = 0.002
    rest_speed: float = 0.01
    rest_angular_speed: float = 0.05
    contact_every: int = 3

    def __post_init__(self) -> None:
        ints = {"solver_iterations", "side_push_solver_iterations", "contact_every"}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "grasp_links":
                if not isinstance(value, tuple) or not all(isinstance(v, str) for v in value):
                    raise ValueError(f"grasp_links must be a list of link names, got {value!r}")
                continue
            if f.name in ints:
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    raise ValueError(f"{f.name} must be an integer >= 1, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{f.name} must be a number, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"{f.name} must be a finite number >= 0, got {value!r}")
        positive = (
            "physics_hz",
            "chair_base_mass",
            "seat_mass",
            "backrest_mass",
            "caster_mass",
            "wheel_mass",
            "leg_radius",
            "wheel_radius",
            "base_mass",
            "position_tolerance_m",
            "yaw_tolerance_rad",
            "tilt_threshold_rad",
        )
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not 30.0 <= self.physics_hz <= 2000.0:
            raise ValueError(f"physics_hz must be in [30, 2000] Hz, got {self.physics_hz}")
        if not self.tilt_threshold_rad < math.pi / 2:
            raise ValueError(
                f"tilt_threshold_rad must be below pi/2, got {self.tilt_threshold_rad}"
            )

    @property
    def dt(self) -> float:
        """Physics step [s]."""
        return 1.0 / self.physics_hz
