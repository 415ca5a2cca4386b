"""Foot-velocity controllers: the contract, the study's open-loop one and the closed-loop default.

* :class:`Controller` (:mod:`cosim.control.base`) -- the hooks the
  master calls, with no-op defaults;
* :class:`InverseJacobianController` (``"open"``, :mod:`cosim.control.open_loop`)
  reproduces the study: ``qdot = J_v^-1 xdot_d``;
* :class:`ResolvedRateController` (``"closed"``, :mod:`cosim.control.resolved_rate`)
  is the default: feedback on the measured foot position, damped least
  squares near singular configurations, joint speed and angle limits.

Each law is also a pure function (:func:`open_command`,
:func:`closed_command`) over its checked parameters (:class:`OpenParams`,
:class:`ClosedParams`), which the compiled loop shares.

:data:`CONTROLLERS` names them for the command line and the master: a new
law added there is a choice of ``--controller`` everywhere.
"""

from dataclasses import dataclass

from cosim.control.base import CallableController, Controller
from cosim.control.open_loop import InverseJacobianController, OpenParams, open_command
from cosim.control.resolved_rate import (
    DEFAULT_GAIN,
    DEFAULT_SPEED_LIMIT,
    DIAGNOSTICS,
    LOG_FIELDS,
    ClosedParams,
    ResolvedRateController,
    closed_command,
)
from cosim.control.signal_log import SignalLog


@dataclass(frozen=True)
class Law:
    """A controller by name in :data:`CONTROLLERS`.

    Attributes
    ----------
    make : callable (leg, step) -> Controller
        The controller for a :class:`~cosim.leg.description.Leg` and the run's communication step (s).
    description : str
        One line for ``--help``.
    """

    make: object
    description: str


#: The named controllers, "closed" first (the default).
CONTROLLERS = {
    "closed": Law(lambda leg, step: ResolvedRateController(leg, step=step),
                  "feedback on the measured foot, damped least squares near singular configurations, joint "
                  "speed and angle limits"),
    "open": Law(lambda leg, step: InverseJacobianController(leg), "the study's J_v^-1 xdot_d"),
}

__all__ = [
    "CONTROLLERS", "Law",
    "CallableController", "Controller", "InverseJacobianController", "OpenParams", "open_command",
    "DEFAULT_GAIN", "DEFAULT_SPEED_LIMIT", "DIAGNOSTICS", "LOG_FIELDS",
    "ClosedParams", "ResolvedRateController", "closed_command", "SignalLog",
]
