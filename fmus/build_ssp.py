"""Pack a system of our FMUs into an SSP 1.0 file: the stroke's closed loop, or the walking hexapod.

    python fmus/build_ssp.py --out fmus/HexapodLegStroke.ssp
    python fmus/build_ssp.py --system tripod --out fmus/HexapodTripod.ssp
    python fmus/build_ssp.py --fmi 2 --out fmus/fmi2/HexapodLegStroke.ssp

stroke: trajectory -> controller -> leg -> controller, the study's stroke
(three FMUs). tripod: the gait generator, six closed-loop controllers and
six legs (13 instances of three FMUs), every parameter from the robot file
and the walk plan (cosim.hexapod.gait.plan_walk), stopping when the last swing has
landed. The archive holds SystemStructure.ssd (wiring, parameters, step size
and stop time) and the FMUs `make fmu` builds, under resources/, each once.
Any FMI tool that reads SSP 1.0 runs it; the tests run it in Ecos (and the
FMI 2.0 variant, ``--fmi 2``, of the FMUs in fmus/fmi2/, in libcosim). The file
is written to a temporary name and renamed, so a failed build never leaves a
half-written .ssp.
"""

from __future__ import annotations

import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

from cosim import tables  # noqa: E402
from cosim.app.options import add_options, given, spec_of  # noqa: E402
from cosim.errors import CosimError  # noqa: E402
from cosim.exchange import ssp  # noqa: E402
from cosim.jobs import specs  # noqa: E402
from cosim.jobs.commandline import OneLineParser  # noqa: E402

#: The options of the stroke's run (``python -m cosim simulate``'s) and of the walk (``walk``'s) taken here.
STROKE_OPTIONS = ("stroke",)
WALK_OPTIONS = ("robot", "gait", "stride", "cycles", "yaw_rate", "step_height")


def _spec(spec_class, names, args, parser):
    """The spec of the options ``names`` of ``spec_class`` given, with the shared --step and --speed."""
    values = {k: v for k, v in given(spec_class, args).items() if k in names}
    values["step"] = args.step
    if args.speed is not None:
        values["speed"] = args.speed
    return spec_of(spec_class, values, parser)


def stroke(args, parser):
    spec = _spec(specs.SimulateSpec, STROKE_OPTIONS, args, parser)
    structure = ssp.closed_loop(step=spec.step, duration=spec.stroke / spec.speed, speed=spec.speed,
                                stroke=spec.stroke)
    fmus = {"leg": args.leg, "controller": args.controller, "trajectory": args.trajectory}
    return structure, fmus


def tripod(args, parser):
    from cosim.hexapod import gait
    from cosim.hexapod.robot import load_robot

    spec = _spec(specs.WalkSpec, WALK_OPTIONS, args, parser)
    robot = load_robot(spec.robot)
    g = gait.gait(spec.gait, robot)
    structure, _ = ssp.hexapod_system(robot, g, spec.walk_command(), step=spec.step, controller={"K": args.gain})
    return structure, ssp.hexapod_fmus(args.gait_fmu, args.closed_controller, args.leg)


def fmi2_defaults(args):
    """Point the system's FMU options left at their FMI 3 defaults (fmus/NAME.fmu) at the FMI 2 builds (fmus/fmi2/)."""
    from cosim import tables

    for option in SYSTEM_FMUS[args.system]:
        path = getattr(args, option)
        if os.path.dirname(path) != HERE:
            continue  # given on the command line: used as it is
        name = os.path.splitext(os.path.basename(path))[0]
        if not tables.fmu(name).fmi2:
            raise CosimError(f"{name} has no FMI 2.0 build (rumoca cannot emit it: docs/exchange.md); "
                             f"pass --{option.replace('_', '-')} FILE")
        setattr(args, option, os.path.join(HERE, "fmi2", os.path.basename(path)))


#: The FMU options each system reads.
SYSTEM_FMUS = {"stroke": ("leg", "controller", "trajectory"), "tripod": ("leg", "gait_fmu", "closed_controller")}


def main(argv=None):
    p = OneLineParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="path of the .ssp to write")
    p.add_argument("--system", choices=("stroke", "tripod"), default="stroke",
                   help="stroke: one leg's closed loop (default); tripod: the walking hexapod")
    p.add_argument("--leg", default=os.path.join(ROOT, tables.fmu("HexapodLeg").path),
                   help=f"leg FMU (default {tables.fmu('HexapodLeg').path})")
    p.add_argument("--step", type=float, default=tables.STEP, help=f"communication step, s (default {tables.STEP:g})")
    p.add_argument("--fmi", type=int, choices=(3, 2), default=3,
                   help="FMI version of the default FMUs: 3 (fmus/, default) or 2 (fmus/fmi2/)")
    speeds = [specs.format_value(specs.to_user(cls())["speed"]) for cls in (specs.SimulateSpec, specs.WalkSpec)]
    p.add_argument("--speed", type=float, default=None, help=f"foot speed (stroke, default {speeds[0]}) or body "
                   f"speed (tripod, default {speeds[1]}), mm/s")
    stroke_args = p.add_argument_group("stroke")
    stroke_args.add_argument("--controller", default=os.path.join(ROOT, tables.fmu("HexapodLegController").path),
                             help="controller FMU")
    stroke_args.add_argument("--trajectory", default=os.path.join(ROOT, tables.fmu("HexapodLegStrokeTrajectory").path),
                             help="trajectory FMU")
    add_options(stroke_args, specs.SimulateSpec, only=STROKE_OPTIONS)
    walk_args = p.add_argument_group("tripod")
    walk_args.add_argument("--gait-fmu", default=os.path.join(ROOT, tables.fmu("HexapodLegGait").path), help="gait FMU")
    walk_args.add_argument("--closed-controller", default=os.path.join(ROOT, tables.fmu("HexapodLegClosedController").path),
                           help="closed-loop controller FMU")
    add_options(walk_args, specs.WalkSpec, only=WALK_OPTIONS)
    walk_args.add_argument("--gain", type=float, default=ssp.CLOSED_CONTROLLER_DEFAULTS["K"],
                           help="controller feedback gain K, 1/s (default %(default)g, cosim.tables.CLOSED)")
    args = p.parse_args(argv)
    try:
        if not (math.isfinite(args.step) and args.step > 0):
            raise CosimError("--step must be a positive number of s")
        if args.fmi == 2:
            fmi2_defaults(args)
        structure, fmus = (tripod if args.system == "tripod" else stroke)(args, p)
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
