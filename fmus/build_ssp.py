"""Pack a system of our FMUs into an SSP 1.0 file: the stroke's closed loop, or the walking hexapod.

    python fmus/build_ssp.py --out fmus/HexapodLegStroke.ssp
    python fmus/build_ssp.py --system tripod --out fmus/HexapodTripod.ssp

stroke: trajectory -> controller -> leg -> controller, the study's stroke
(three FMUs). tripod: the gait generator, six closed-loop controllers and
six legs (13 instances of three FMUs), every parameter from the robot file
and the walk plan (cosim.hexapod.gait.plan_walk), stopping when the last swing has
landed. The archive holds SystemStructure.ssd (wiring, parameters, step size
and stop time) and the FMUs `make fmu` builds, under resources/, each once.
Any FMI tool that reads SSP 1.0 runs it; the tests run it in Ecos. The file
is written to a temporary name and renamed, so a failed build never leaves a
half-written .ssp.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

from cosim.errors import CosimError  # noqa: E402
from cosim.exchange import ssp  # noqa: E402


def stroke(args):
    speed = 20.0 if args.speed is None else args.speed
    if not (speed > 0 and args.stroke > 0):
        raise CosimError("--speed and --stroke must be positive")
    duration = args.stroke / speed
    structure = ssp.closed_loop(step=args.step, duration=duration, speed=speed * 1e-3, stroke=args.stroke * 1e-3)
    fmus = {"leg": args.leg, "controller": args.controller, "trajectory": args.trajectory}
    return structure, fmus


def tripod(args):
    from cosim.hexapod import gait
    from cosim.hexapod.robot import load_robot

    robot = load_robot(args.robot)
    g = gait.gait(args.gait, robot)
    speed = 30.0 if args.speed is None else args.speed
    command = gait.WalkCommand(speed=speed * 1e-3, stride=args.stride * 1e-3, cycles=args.cycles,
                               yaw_rate=math.radians(args.yaw_rate), step_height=args.step_height * 1e-3)
    structure, _ = ssp.hexapod_system(robot, g, command, step=args.step, controller={"K": args.gain})
    return structure, ssp.hexapod_fmus(args.gait_fmu, args.closed_controller, args.leg)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="path of the .ssp to write")
    p.add_argument("--system", choices=("stroke", "tripod"), default="stroke",
                   help="stroke: one leg's closed loop (default); tripod: the walking hexapod")
    p.add_argument("--leg", default=os.path.join(HERE, "HexapodLeg.fmu"), help="leg FMU (default fmus/HexapodLeg.fmu)")
    p.add_argument("--step", type=float, default=1e-3, help="communication step, s (default 0.001)")
    p.add_argument("--speed", type=float, default=None, help="foot speed (stroke, default 20) or body speed "
                   "(tripod, default 30), mm/s")
    stroke_args = p.add_argument_group("stroke")
    stroke_args.add_argument("--controller", default=os.path.join(HERE, "HexapodLegController.fmu"), help="controller FMU")
    stroke_args.add_argument("--trajectory", default=os.path.join(HERE, "HexapodLegStrokeTrajectory.fmu"),
                             help="trajectory FMU")
    stroke_args.add_argument("--stroke", type=float, default=40.0, help="stroke length, mm (default 40)")
    walk_args = p.add_argument_group("tripod")
    walk_args.add_argument("--gait-fmu", default=os.path.join(HERE, "HexapodLegGait.fmu"), help="gait FMU")
    walk_args.add_argument("--closed-controller", default=os.path.join(HERE, "HexapodLegClosedController.fmu"),
                           help="closed-loop controller FMU")
    walk_args.add_argument("--robot", default=None, help="robot file (default cosim/hexapod/robots/default.toml)")
    walk_args.add_argument("--gait", default="tripod", help="gait (default tripod)")
    walk_args.add_argument("--stride", type=float, default=40.0, help="stride, mm (default 40)")
    walk_args.add_argument("--cycles", type=float, default=3.0, help="gait cycles of walking (default 3)")
    walk_args.add_argument("--yaw-rate", type=float, default=0.0, help="turning rate, deg/s (default 0)")
    walk_args.add_argument("--step-height", type=float, default=30.0, help="swing foot lift, mm (default 30)")
    walk_args.add_argument("--gain", type=float, default=25.0, help="controller feedback gain K, 1/s (default 25)")
    args = p.parse_args(argv)
    try:
        if not (math.isfinite(args.step) and args.step > 0):
            raise CosimError("--step must be a positive number of s")
        structure, fmus = (tripod if args.system == "tripod" else stroke)(args)
        ssp.write_ssp(args.out, structure, fmus)
    except CosimError as exc:
        print(f"build_ssp: error: {exc}", file=sys.stderr)
        return 2
    print(f"build_ssp: {args.out} ({os.path.getsize(args.out) / 1024:.0f} KiB): {len(structure.components)} "
          f"instances ({', '.join(c.name for c in structure.components[:3])}, ...), "
          f"{len(structure.connections)} connections, step {args.step:g} s, stop {structure.stop:g} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
