"""The runs behind the command line, without file output: parsed arguments in, results out.

``python -m cosim simulate|walk`` call these and then write files; a design
sweep (:mod:`cosim.sweep`) calls them on its workers with the same parsed
arguments, so a sweep point and the command line compute the same numbers.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.errors import ConfigError

MM = 1e-3


def simulate_run(args, pool=None, start_values=None, progress=None):
    """One leg along a foot path, from the arguments of ``python -m cosim simulate``.

    Parameters
    ----------
    args : argparse.Namespace
        As :func:`cosim.app.cli.build_parser` parses ``simulate``.
    pool : FMUPool, optional
        Reuse an open FMU instance (reset) instead of loading it.
    start_values : dict of str to float, optional
        Further FMU start values or parameters by name (SI).
    progress : callable, optional
        See :func:`cosim.engine.master.simulate`.

    Returns
    -------
    Results
    """
    from cosim.engine import master
    from cosim.leg import trajectory

    # Checked here in the units the user typed (mm, mm/s), before they become m and m/s.
    for name, value, unit in (("speed", args.speed, "mm/s"), ("stroke", args.stroke, "mm")):
        if not value > 0:
            raise ConfigError(f"--{name} must be a positive number of {unit}, got {value:g}")
    if args.trajectory:
        def make(p0):
            return trajectory.from_toml(args.trajectory, p0)
    elif args.scenario == "stroke":
        def make(p0):
            return trajectory.stroke(p0, args.stroke * MM, args.speed * MM)
    else:
        def make(p0):
            return trajectory.step_cycle(p0, args.stroke * MM, args.speed * MM, args.lift * MM,
                                         args.swing_time, args.cycles)

    q0 = None if args.q0 is None else np.deg2rad(args.q0)
    return master.simulate(args.fmu, make, step=args.step, duration=args.duration, q0=q0,
                           lengths=args.lengths, controller=args.controller, progress=progress,
                           start_values=start_values, pool=pool, engine=getattr(args, "engine", "python"))


def walk_command(args):
    """The :class:`~cosim.hexapod.gait.WalkCommand` of ``python -m cosim walk`` arguments (mm, deg -> m, rad)."""
    from cosim.hexapod.gait import WalkCommand

    if args.stride is not None and args.cycle_time is not None:
        raise ConfigError("give --stride or --cycle-time, not both")
    if args.cycles is not None and args.distance is not None:
        raise ConfigError("give --cycles or --distance, not both")
    stride = 40.0 if args.stride is None and args.cycle_time is None else args.stride
    return WalkCommand(
        speed=args.speed * MM, heading=math.radians(args.heading), yaw_rate=math.radians(args.yaw_rate),
        step_height=args.step_height * MM, stride=None if stride is None else stride * MM,
        cycle_time=args.cycle_time, body_height=None if args.body_height is None else args.body_height * MM,
        roll=math.radians(args.roll), pitch=math.radians(args.pitch), yaw=math.radians(args.yaw),
        shift=tuple(MM * v for v in args.shift),
        cycles=3.0 if args.cycles is None and args.distance is None else args.cycles,
        distance=None if args.distance is None else args.distance * MM,
    )


def walk_run(args, pool=None, start_values=None, progress=None):
    """The hexapod walking, from the arguments of ``python -m cosim walk``.

    Returns
    -------
    WalkResults
    """
    from cosim.hexapod import gait, robot, walk

    r = robot.load_robot(args.robot)
    if getattr(args, "body_mass", None) is not None:
        r = r.with_body_mass(args.body_mass)
    if getattr(args, "lengths", None) is not None:
        r = r.with_leg_lengths(args.lengths)
    return walk.walk(r, gait.gait(args.gait, r), walk_command(args), args.fmu, step=args.step,
                     controller=args.controller, progress=progress, start_values=start_values, pool=pool,
                     engine=getattr(args, "engine", "python"))
