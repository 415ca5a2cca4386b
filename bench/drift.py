"""Benchmark (prints, never fails): foot drift over N step cycles, open vs closed controller.

    .venv/bin/python bench/drift.py [--cycles 100] [--step 0.001] [--fmu fmus/HexapodLeg.fmu]

Drift is |foot at the end of the last cycle - foot at the start| (each
cycle is closed, so an ideal leg returns exactly); the wall time per run is
printed too.
"""

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from cosim import tables
from cosim.engine import master
from cosim.errors import CosimError  # noqa: E402
from cosim.leg import trajectory


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cycles", type=int, default=100, help="step cycles of 3 s each (default 100)")
    p.add_argument("--step", type=float, default=1e-3, help="communication step, s (default 0.001)")
    p.add_argument("--fmu", default=tables.fmu("HexapodLeg").path, help=f"the leg FMU (default {tables.fmu('HexapodLeg').path})")
    args = p.parse_args()
    rows = []
    for name in ("open", "closed"):
        t0 = time.perf_counter()
        try:
            r = master.simulate(args.fmu, lambda p0: trajectory.step_cycle(p0, cycles=args.cycles), step=args.step,
                                controller=name)
        except CosimError as exc:  # bad arguments or a broken FMU: one line, no traceback
            print(f"error: {exc}", file=sys.stderr)
            return 2
        wall = time.perf_counter() - t0
        rows.append((name, np.linalg.norm(r.foot[-1] - r.foot[0]), r.error.max(), wall, len(r.time) - 1))
    print(f"{args.cycles} step cycles on {args.fmu}, h = {1e3 * args.step:g} ms")
    print(f"{'controller':>10} {'drift [mm]':>12} {'max error [mm]':>15} {'wall [s]':>9} {'steps':>8}")
    for name, drift, err, wall, n in rows:
        print(f"{name:>10} {1e3 * drift:12.6f} {1e3 * err:15.6f} {wall:9.1f} {n:8d}")


if __name__ == "__main__":
    sys.exit(main())
