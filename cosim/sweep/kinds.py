"""What a sweep point can run: a command of ``python -m cosim``, its spec and its run function.

A point is a spec (:mod:`cosim.jobs.specs`) made from the sweep file's
options through the spec's own fields, so a point accepts and rejects
exactly what the command does; its run function does the command's work
without writing files and returns an object with ``summary()`` (a
:class:`cosim.engine.results.Results`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from cosim.jobs import specs

#: Options a point never takes: the sweep writes one table, not a directory per point.
OUTPUT_OPTIONS = ("out", "no_plot", "draw_leg", "quiet")


@dataclass(frozen=True)
class PointKind:
    """How to run one kind of point.

    Attributes
    ----------
    spec_class : type
        The spec (a :class:`cosim.jobs.specs.Spec` subclass) of the command a point runs.
    run : callable (spec, start_values, pool) -> Results
        Runs ``spec`` with the extra FMU start values ``start_values`` (dict
        of str to float, SI), reusing FMU instances from ``pool`` (None: a
        fresh instance), and writes nothing.
    fmu_option : str
        The field naming the FMU that ``start_values`` go to.
    reserved_start_values : tuple of (str, str)
        FMU variables the command sets itself, each with the option to use
        instead (sweeping them as start values would bypass the command).
    """

    spec_class: type
    run: Callable
    fmu_option: str = "fmu"
    reserved_start_values: tuple = ()

    @property
    def command(self):
        """The ``python -m cosim`` command."""
        return self.spec_class.COMMAND


def _run_simulate(spec, start_values, pool):
    from cosim.jobs.runs import simulate_run

    return simulate_run(spec, pool=pool, start_values=start_values, table=False)


def _run_walk(spec, start_values, pool):
    from cosim.jobs.runs import walk_run

    return walk_run(spec, pool=pool, start_values=start_values, table=False)


class PayloadOutcome:
    """A payload search as a sweep point's result: ``summary()`` is payload.json without its walk list."""

    def __init__(self, data):
        self.data = data

    def summary(self):
        """The search's answer (SI units): payload, saturating mass, limiting joint, walks."""
        return {k: v for k, v in self.data.items() if k != "steps"}


def _run_payload(spec, start_values, pool):
    from cosim.hexapod import payload
    from cosim.jobs.runs import payload_run

    found, meta = payload_run(spec, pool=pool, start_values=start_values)
    return PayloadOutcome(payload.payload_json(found, meta, 0.0))


#: What the hexapod commands set in every leg instance themselves: the robot file (and --lengths) does.
_HEXAPOD_RESERVED = (("L1", "--lengths"), ("L2", "--lengths"), ("L3", "--lengths"),
                     ("hip.phi", "--robot"), ("knee.phi", "--robot"), ("ankle.phi", "--robot"))

KINDS = {
    "simulate": PointKind(
        spec_class=specs.SimulateSpec,
        run=_run_simulate,
        reserved_start_values=(("L1", "--lengths"), ("L2", "--lengths"), ("L3", "--lengths"),
                               ("hip.phi", "--q0"), ("knee.phi", "--q0"), ("ankle.phi", "--q0")),
    ),
    "walk": PointKind(spec_class=specs.WalkSpec, run=_run_walk, reserved_start_values=_HEXAPOD_RESERVED),
    "payload": PointKind(spec_class=specs.PayloadSpec, run=_run_payload, reserved_start_values=_HEXAPOD_RESERVED),
}
