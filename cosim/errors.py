"""Exceptions of the co-simulation workbench.

Every error a user can cause derives from :class:`CosimError`; its message is
one line naming the problem and what to do about it, so the command line can
print it as it is and exit non-zero without a traceback.
"""


class CosimError(Exception):
    """Base class: a problem the user can fix (bad input, bad FMU, bad path)."""


class FMUError(CosimError):
    """The FMU file is missing, unreadable, not FMI 3 Co-Simulation, or lacks variables."""


class FMICallError(FMUError):
    """An FMI function returned an error status while the FMU was running."""


class ConfigError(CosimError):
    """A scenario, trajectory file or command-line value is malformed."""


class UnreachableError(CosimError):
    """A waypoint or trajectory point lies outside the leg's workspace."""


class SingularityError(CosimError):
    """The leg reached a configuration where the Jacobian cannot be solved."""
