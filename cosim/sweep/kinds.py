"""What a sweep point can run: a command of ``python -m cosim`` mapped to its run function.

A point is a command line (``simulate --fmu ... --speed 30 ...``) parsed by
the workbench's own parser, so a point accepts and rejects exactly what the
command does; its run function does the command's work without writing
files and returns an object with ``summary()`` (a :class:`cosim.engine.results.Results`).
The hexapod commands (``walk``, ``payload``) add an entry to :data:`KINDS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

#: Options a point never takes: the sweep writes one table, not a directory per point.
OUTPUT_OPTIONS = ("out", "no_plot", "draw_leg", "quiet")


@dataclass(frozen=True)
class PointKind:
    """How to run one kind of point.

    Attributes
    ----------
    command : str
        The ``python -m cosim`` command whose options a point takes.
    run : callable (args, start_values, pool) -> Results
        Runs the parsed command line ``args`` (argparse.Namespace) with the
        extra FMU start values ``start_values`` (dict of str to float, SI),
        reusing FMU instances from ``pool`` (None: a fresh instance), and
        writes nothing.
    file_options : tuple of str
        Destinations of options that name input files; the files travel to
        the workers as bytes.
    fmu_option : str
        The option naming the FMU that ``start_values`` go to.
    reserved_start_values : tuple of (str, str)
        FMU variables the command sets itself, each with the option to use
        instead (sweeping them as start values would bypass the command).
    """

    command: str
    run: Callable
    file_options: tuple
    fmu_option: str
    reserved_start_values: tuple = ()


def _run_simulate(args, start_values, pool):
    from cosim.jobs.runs import simulate_run

    return simulate_run(args, pool=pool, start_values=start_values)


def _run_walk(args, start_values, pool):
    from cosim.jobs.runs import walk_run

    return walk_run(args, pool=pool, start_values=start_values)


class PayloadOutcome:
    """A payload search as a sweep point's result: ``summary()`` is payload.json without its walk list."""

    def __init__(self, data):
        self.data = data

    def summary(self):
        """The search's answer (SI units): payload, saturating mass, limiting joint, walks."""
        return {k: v for k, v in self.data.items() if k != "steps"}


def _run_payload(args, start_values, pool):
    from cosim.hexapod import payload

    if args.cycles is None and args.distance is None:
        args.cycles = 1.0  # as the payload command does
    found, meta = payload.payload_run(args, pool=pool, start_values=start_values)
    return PayloadOutcome(payload.payload_json(found, meta, 0.0))


#: What the hexapod commands set in every leg instance themselves: the robot file (and --lengths) does.
_HEXAPOD_RESERVED = (("L1", "--lengths"), ("L2", "--lengths"), ("L3", "--lengths"),
                     ("hip.phi", "--robot"), ("knee.phi", "--robot"), ("ankle.phi", "--robot"))

KINDS = {
    "simulate": PointKind(
        command="simulate",
        run=_run_simulate,
        file_options=("fmu", "trajectory"),
        fmu_option="fmu",
        reserved_start_values=(("L1", "--lengths"), ("L2", "--lengths"), ("L3", "--lengths"),
                               ("hip.phi", "--q0"), ("knee.phi", "--q0"), ("ankle.phi", "--q0")),
    ),
    "walk": PointKind(
        command="walk",
        run=_run_walk,
        file_options=("fmu", "robot"),
        fmu_option="fmu",
        reserved_start_values=_HEXAPOD_RESERVED,
    ),
    "payload": PointKind(
        command="payload",
        run=_run_payload,
        file_options=("fmu", "robot"),
        fmu_option="fmu",
        reserved_start_values=_HEXAPOD_RESERVED,
    ),
}
