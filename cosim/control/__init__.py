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
"""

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
from cosim.leg.description import DEFAULT_JOINT_LIMITS

__all__ = [
    "CallableController", "Controller", "InverseJacobianController", "OpenParams", "open_command",
    "DEFAULT_GAIN", "DEFAULT_SPEED_LIMIT", "DEFAULT_JOINT_LIMITS", "DIAGNOSTICS", "LOG_FIELDS",
    "ClosedParams", "ResolvedRateController", "closed_command", "SignalLog",
]
