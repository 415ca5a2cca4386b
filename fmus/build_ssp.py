"""Pack the closed loop (trajectory -> controller -> leg -> controller) into an SSP 1.0 file.

    python fmus/build_ssp.py --out fmus/HexapodLegStroke.ssp

The archive holds SystemStructure.ssd (wiring, parameters, step size and stop
time of the study's stroke) and the three FMUs `make fmu` builds, under
resources/. Any FMI tool that reads SSP 1.0 runs it; the tests run it in Ecos.
The file is written to a temporary name and renamed, so a failed build never
leaves a half-written .ssp.
"""

from __future__ import annotations

import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

from cosim import ssp  # noqa: E402  (needs ROOT on the path)
from cosim.errors import CosimError  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="path of the .ssp to write")
    p.add_argument("--leg", default=os.path.join(HERE, "HexapodLeg.fmu"), help="leg FMU (default fmus/HexapodLeg.fmu)")
    p.add_argument("--controller", default=os.path.join(HERE, "HexapodLegController.fmu"), help="controller FMU")
    p.add_argument("--trajectory", default=os.path.join(HERE, "HexapodLegStrokeTrajectory.fmu"), help="trajectory FMU")
    p.add_argument("--step", type=float, default=1e-3, help="communication step, s (default 0.001)")
    p.add_argument("--speed", type=float, default=20.0, help="foot speed, mm/s (default 20)")
    p.add_argument("--stroke", type=float, default=40.0, help="stroke length, mm (default 40)")
    args = p.parse_args(argv)
    try:
        if not (args.step > 0 and args.speed > 0 and args.stroke > 0):
            raise CosimError("--step, --speed and --stroke must be positive")
        duration = args.stroke / args.speed
        structure = ssp.closed_loop(step=args.step, duration=duration, speed=args.speed * 1e-3, stroke=args.stroke * 1e-3)
        fmus = {"leg": args.leg, "controller": args.controller, "trajectory": args.trajectory}
        ssp.write_ssp(args.out, structure, fmus)
    except CosimError as exc:
        print(f"build_ssp: error: {exc}", file=sys.stderr)
        return 1
    print(f"build_ssp: {args.out} ({os.path.getsize(args.out) / 1024:.0f} KiB): "
          f"{' -> '.join(c.name for c in structure.components)}, step {args.step:g} s, stop {duration:g} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
