"""List the one-arm (or two-arm) base stances around a chair from which the robot reaches the
grasp targets on the backrest: a grid of base poses in the chair frame, kept where the robot's
base clears the chair and the arms-only whole-body QP converges from the reset posture.

The ``extra_stances`` of ``configs/robots/aero.yaml`` were picked from this list.

    python scripts/grasp_stances.py right
    python scripts/grasp_stances.py two_arm --yaw-step 20 --yaw-max 40
    python scripts/grasp_stances.py right --robot configs/robots/aero_long_reach.yaml
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from tamp_chairs.domain import ChairSpec
from tamp_chairs.geometry import CollisionWorld, Pose2
from tamp_chairs.robot import ChairGeometry, robot_from
from tamp_chairs.wholebody import ARMS, CasadiQP


def main(argv: list[str] | None = None) -> int:
    """Print the reachable stances ``x [m], y [m], yaw [deg]`` of a grasp mode."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("two_arm", "right", "left"))
    ap.add_argument("--step", type=float, default=0.1, help="grid step of x and y [m]")
    ap.add_argument("--yaw-step", type=float, default=30.0, help="grid step of the yaw [deg]")
    ap.add_argument("--yaw-max", type=float, default=90.0, help="largest |yaw| [deg]")
    ap.add_argument("--robot", help="robot config YAML (default: the shipped Aero)")
    args = ap.parse_args(argv)

    robot = robot_from(args.robot)
    qp = CasadiQP(robot=robot)
    spec = ChairSpec()
    geometry = ChairGeometry(
        spec.width, spec.depth, spec.height, spec.seat_height, spec.backrest_thickness
    )
    world = CollisionWorld()
    world.add("chair", spec.body("chair"), Pose2())
    base = robot.envelope_body()
    # the robot's side of the chair: +y for ``right`` (its right hand on the chair's left edge)
    side = {"right": 1.0, "left": -1.0, "two_arm": 0.0}[args.mode]
    xs = np.arange(-0.8, 0.3 + 1e-9, args.step)
    if side == 0:
        ys = np.arange(-0.3, 0.3 + 1e-9, args.step)
    else:
        ys = side * np.arange(0.3, 0.9, args.step)
    yaws = np.arange(-args.yaw_max, args.yaw_max + 1e-9, args.yaw_step)
    found = 0
    print("x [m]  y [m]  yaw [deg]  QP iterations  hand error [mm]")
    for x in xs:
        for y in ys:
            for yaw in yaws:
                stance = Pose2(float(x), float(y), math.radians(float(yaw)))
                if world.in_collision(base, stance):
                    continue
                targets = robot.grasp_targets(args.mode, stance, geometry)
                res = qp.solve(robot.reset_configuration(), targets, ARMS)
                if res:
                    found += 1
                    print(
                        f"{x:5.2f}  {y:5.2f}  {yaw:9.0f}  {res.iterations:13d}  "
                        f"{res.pos_err_m * 1e3:15.2f}"
                    )
    print(f"{found} reachable stances for {args.mode}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
