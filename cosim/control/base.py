"""The controller contract: the hooks the co-simulation master calls, with no-op defaults.

The master (:mod:`cosim.engine.master`) calls, for every leg instance it steps:

1. ``reset(n_calls)`` once before the run, with the number of calls the run
   will make (one per communication point), so a log is sized once;
2. ``controller(t, q, x, x_d, xdot_d)`` once per communication point (or, in
   the compiled loop, its law in C, and then ``record(t, diagnostics)`` of
   those calls, and ``stopped_error`` where the law stopped the run);
3. ``report(error, applied)`` and ``signals()`` once after the run.

and reads two attributes before it: ``step`` (the communication step the
controller was built for, s, or None if any step will do) and
``joint_limits`` (shape (3, 2), rad, or None: the path is then checked
against them before the run). Nothing is probed with ``hasattr``: a
controller that does not need a hook inherits the default.
"""

from __future__ import annotations


class Controller:
    """Base class of every foot-velocity controller the master runs.

    Subclasses implement :meth:`__call__` and override the other hooks they
    need.

    Attributes
    ----------
    name : str
        Recorded in the run's metadata and summary.
    step : float or None
        Communication step (s) the controller was designed for; the master
        refuses a run with another step. None: any step.
    joint_limits : 2D array, shape (3, 2), or None
        (lower, upper) joint angles in rad the controller keeps to; the
        master checks the desired path against them before the run.
    """

    name = "controller"
    step = None
    joint_limits = None
    #: The compiled law this class is (a name of cosim.tables.LAWS), with ``native_params()`` its vector; None:
    #: Python only. Read from the class itself, not a base: a subclass may change the law.
    law = None

    def __call__(self, t, q, x, x_d, xdot_d):
        """Joint speed commands (rad/s, shape (3,)) for one communication point.

        Parameters
        ----------
        t : float or None
            Time of the communication point, s.
        q : 1D array, shape (3,)
            Sensed joint angles, rad.
        x : 1D array, shape (3,)
            Sensed foot position, m, leg base frame.
        x_d : 1D array, shape (3,)
            Desired foot position at ``t``, m, leg base frame.
        xdot_d : 1D array, shape (3,)
            Desired foot velocity over the coming step, m/s, leg base frame.

        Returns
        -------
        1D array, shape (3,)
        """
        raise NotImplementedError(f"{type(self).__name__} must implement __call__")

    def reset(self, n_calls=None):
        """Forget a previous run; ``n_calls`` is how many calls the next run makes (or None)."""

    def report(self, error=None, applied=None):
        """What the controller did over the run (dict, SI units), or None if it has nothing to say.

        Parameters
        ----------
        error : 1D array, shape (calls,), optional
            Foot tracking error |x - x_d| (m) at the calls.
        applied : int, optional
            How many leading calls gave a command that was held over a step.
        """
        return None

    def signals(self):
        """Per-call signals for results.csv: name -> 1D array, shape (calls,); empty by default."""
        return {}

    def record(self, t, diagnostics):
        """Log calls the compiled loop made for this controller: times ``t`` (s, shape (m,)) and the law's
        ``diagnostics`` (shape (m, 5)); nothing by default.
        """

    def stopped_error(self, t, q, value):
        """The exception of a run the compiled law stopped at time ``t`` (s), angles ``q`` (rad), with its
        ``diag[0]`` ``value``: what the Python law would have raised there.
        """
        from cosim.errors import SingularityError

        return SingularityError(f"the {self.name} law stopped the run at t = {t:.3f} s (diagnostic {value:.3g})")


class CallableController(Controller):
    """A plain function ``f(t, q, x, x_d, xdot_d) -> qdot`` dressed as a :class:`Controller`.

    Parameters
    ----------
    function : callable
        The command law; see :meth:`Controller.__call__` for the arguments.
    name : str, optional
        Default: the function's ``__name__``.
    """

    def __init__(self, function, name=None):
        self.function = function
        self.name = name or getattr(function, "__name__", type(function).__name__)

    def __call__(self, t, q, x, x_d, xdot_d):
        """The function's command (see :meth:`Controller.__call__`)."""
        return self.function(t, q, x, x_d, xdot_d)
