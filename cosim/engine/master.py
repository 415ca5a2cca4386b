"""The fixed-step co-simulation master: many FMU instances, each with its own controller.

One loop (:func:`run_loop`) steps a set of FMU instances in lockstep. At
every communication point t_k = k h (computed as k*h, never accumulated) it

1. reads every instance's outputs at t_k (by convention outputs 0..2 are the
   sensed joint angles q, 3..5 the foot position x, in the instance's leg
   base frame);
2. computes every instance's command ``controller(t_k, q, x, x_d[k], xdot_d[k])``
   from its own desired foot path;
3. writes every instance's inputs: the command, then its scheduled inputs
   (values given per point before the run, such as foot forces);
4. steps every instance from t_k by h.

Inputs are thus held constant over each step (zero-order hold), and no
instance sees another's outputs of the same step. The one-leg
:func:`simulate` is this loop with one instance; the hexapod
(:mod:`cosim.hexapod.walk`) is the same loop with six.

Three layers, each its own function: planning (open the instances, read
their initial outputs, build and check the desired paths: :func:`simulate`
for one leg), the loop (:func:`run_loop`, Python or compiled), and the
results assembly (:func:`leg_results`).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field

import numpy as np

from cosim import tables
from cosim.control import CONTROLLERS, CallableController, Controller
from cosim.engine import limits
from cosim.engine.results import CSV_COLUMNS, JOINT_COLUMNS, Results, file_sha256
from cosim.errors import ConfigError, FMICallError
from cosim.fmi.fmu import CoSimulationFMU, call_error, non_finite_error
from cosim.fmi.leg_fmu import COMMANDS, JOINTS_DRAWN, STANDARD_OUTPUTS, leg_from_fmu
from cosim.fmi.leg_fmu import start_values as leg_start_values
from cosim.leg import kinematics
from cosim.leg.description import checked_leg

#: Loop engines: ``python`` (this module) and ``compiled`` (:mod:`cosim.engine.compiled`).
ENGINES = ("python", "compiled")


def check_step_count(n, step, what="the run"):
    """RunSizeError if a run of ``n`` steps of ``step`` s is beyond the limits in force (:mod:`cosim.engine.limits`)."""
    limits.check_steps(n, step, what)


def check_step(step):
    """ConfigError unless ``step`` is a positive finite number of seconds."""
    if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
        raise ConfigError(f"step must be a positive number of seconds, got {step!r}")


def make_controller(controller, leg, step):
    """The :class:`Controller` for ``controller``: a name of :data:`CONTROLLERS`, None (closed), or one given.

    Parameters
    ----------
    controller : str, Controller, callable or None
        A plain callable ``f(t, q, x, x_d, xdot_d)`` is wrapped in
        :class:`~cosim.control.CallableController`.
    leg : Leg
        A named controller is built for the leg's lengths (and joint limits).
    step : float
        Communication step, s.
    """
    if controller is None:
        controller = next(iter(CONTROLLERS))
    if isinstance(controller, str):
        if controller not in CONTROLLERS:
            raise ConfigError(f"unknown controller {controller!r}; choose one of {', '.join(CONTROLLERS)}")
        return CONTROLLERS[controller].make(leg, step)
    if isinstance(controller, Controller):
        return controller
    if callable(controller):
        return CallableController(controller)
    raise ConfigError(f"a controller must be 'closed', 'open' or a Controller, got {type(controller).__name__}")


@dataclass
class Channel:
    """One FMU instance in the loop: how to read, command and step it, and what it recorded.

    Parameters
    ----------
    fmu : CoSimulationFMU
        The running instance (initialised).
    outputs : tuple of str
        Float64 variables read at every point; the first six are q (rad)
        and the foot x (m).
    controller : Controller
    p_des, v_des : 2D arrays, shape (n+1, 3)
        Desired foot position (m) at each point and velocity (m/s) over the
        step that follows it, in the instance's leg base frame.
    schedule : tuple of str
        Further inputs written before every step (after the command).
    schedule_values : 2D array, shape (n+1, len(schedule)), optional
        Their values per point, SI.

    Attributes
    ----------
    Y : 2D array, shape (n+1, len(outputs))
        The outputs read at each point (filled by the loop).
    U : 2D array, shape (n+1, 3)
        The commands computed at each point, rad/s (the last one is never applied).
    """

    fmu: CoSimulationFMU
    outputs: tuple
    controller: Controller
    p_des: np.ndarray
    v_des: np.ndarray
    schedule: tuple = ()
    schedule_values: np.ndarray = None
    Y: np.ndarray = field(default=None, repr=False)
    U: np.ndarray = field(default=None, repr=False)


def run_loop(time, step, channels, progress=None, engine="python"):
    """Step every channel's FMU instance through ``time`` in lockstep (see the module docstring).

    Parameters
    ----------
    time : 1D array, shape (n+1,)
        Communication points k*h, s.
    step : float
        h, s.
    channels : sequence of Channel
        Filled in place: ``Y`` and ``U`` of each.
    progress : callable (n_steps) -> object with update(k) and close(), optional
    engine : {"python", "compiled"}
        ``compiled`` runs the loop in C (:mod:`cosim.engine.compiled`) when it can.

    Raises
    ------
    FMUError
        If an FMU returns non-finite outputs; an FMI call fails (FMICallError).
    SingularityError
        From the study's open controller.
    """
    n = len(time) - 1
    for ch in channels:
        ch.controller.reset(n_calls=n + 1)
        ch.Y = np.empty((n + 1, len(ch.outputs)))
        ch.U = np.empty((n + 1, 3))
    if engine == "compiled":
        from cosim.engine import compiled

        if compiled.run_channels(time, step, channels, progress):
            return
    elif engine != "python":
        raise ConfigError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")

    # Everything the loop calls, bound once: per step the cost is the FMI calls and the laws.
    reads = [ch.fmu.reader(ch.outputs) for ch in channels]
    writes = [ch.fmu.writer(COMMANDS) for ch in channels]
    scheduled = [(ch.fmu.writer(ch.schedule), ch.schedule_values) for ch in channels if ch.schedule]
    steps = [ch.fmu.stepper() for ch in channels]
    laws = [(ch.controller, ch.p_des, ch.v_des, ch.Y, ch.U) for ch in channels]
    k = 0
    ys = _at_time(lambda: [read() for read in reads], float(time[0]))
    command_rows = [(write, ch.U) for write, ch in zip(writes, channels)]
    times = time.tolist()  # Python floats: cheaper to index and to pass on than numpy scalars, the same values
    isfinite = math.isfinite
    bar = progress(n) if progress else None
    try:
        for k in range(n + 1):
            t = times[k]
            for y, (controller, p_des, v_des, Y, U) in zip(ys, laws):
                Y[k] = y
                U[k] = controller(t, y[0:3], y[3:6], p_des[k], v_des[k])
            if k == n:
                break
            for write, U in command_rows:
                write(U[k])
            for write, values in scheduled:
                write(values[k])
            for do_step in steps:
                do_step(t, step)
            for i, read in enumerate(reads):
                y = ys[i] = read()
                # A sum of finite outputs of this size cannot overflow: it is finite exactly when every
                # output is, at a fraction of the cost of np.all(np.isfinite(y)) (make bench).
                if not isfinite(sum(y.tolist())):
                    ch = channels[i]
                    raise non_finite_error(ch.fmu, ch.outputs, y, times[k + 1])
            if bar is not None and k % 100 == 0:
                bar.update(k)
    except FMICallError as exc:
        # A read or write does not know the simulated time: the loop does (t_k, the step from it).
        if getattr(exc, "time", 0.0) is None:
            raise call_error(exc.path, exc.instance, exc.function, exc.status, times[k]) from None
        raise
    finally:
        if bar is not None:
            bar.close()


def _at_time(call, t):
    """``call()``, an FMI call that does not know the simulated time: its FMICallError gets ``t`` (s)."""
    try:
        return call()
    except FMICallError as exc:
        if getattr(exc, "time", 0.0) is None:
            raise call_error(exc.path, exc.instance, exc.function, exc.status, t) from None
        raise


def time_grid(step, duration, own_duration):
    """Communication points for a run, s: ``arange(n + 1) * step``.

    Parameters
    ----------
    step : float
        h, s.
    duration : float or None
        Asked duration, s: must be a whole number of steps. None: the path's own.
    own_duration : float
        The path's own duration, s; run to the next whole step.

    Returns
    -------
    1D array, shape (n+1,)
    """
    T = own_duration if duration is None else float(duration)
    if not (math.isfinite(T) and T > 0):
        raise ConfigError(f"duration must be a positive number of seconds, got {duration!r}")
    check_step_count(T / step, step)
    if duration is None:
        # The path's own duration (a waypoint file at a given speed) need not be
        # a whole number of steps: run to the next whole step, the foot holding its end.
        n = max(1, int(math.ceil(T / step * (1.0 - 1e-12))))
    else:
        n = int(round(T / step))
        if n < 1 or not math.isclose(n * step, T, rel_tol=1e-9, abs_tol=1e-12):
            raise ConfigError(f"duration {T:g} s is not a whole number of {step:g} s steps")
    return np.arange(n + 1) * step


def sampled_path(traj, time, step):
    """Desired foot positions at ``time`` and velocities over each step, for a path ``traj``.

    The velocity over [t_k, t_k+1] is the chord of the desired path, so a
    held command lands on the next desired point to first order even where
    the path curves or turns a corner.

    Returns
    -------
    p_des : 2D array, shape (n+1, 3), m
    v_des : 2D array, shape (n+1, 3), m/s
    """
    p_des = traj.position(time)
    v_des = np.empty_like(p_des)
    np.subtract(p_des[1:], p_des[:-1], out=v_des[:-1])  # np.diff, written in place
    v_des[:-1] /= step
    v_des[-1] = traj.velocity(time[-1:])[0]
    return p_des, v_des


def extra_outputs(fmu, known=STANDARD_OUTPUTS):
    """Every other scalar Float64 output of the FMU (joint speeds, torques of a dynamic leg, ...).

    Recorded too, so a richer FMU needs no change in the master.
    """
    return tuple(v.name for v in fmu.model_description.modelVariables
                 if v.causality == "output" and v.type == "Float64" and not v.dimensions and v.name not in known)


@contextlib.contextmanager
def opened(fmu_path, start_values, instance_name="leg", pool=None):
    """An initialised FMU instance: from ``pool`` (reused, :class:`cosim.fmi.fmu.FMUPool`) or a fresh one closed after."""
    if pool is not None:
        yield pool.acquire(fmu_path, start_values, instance_name)
        return
    with CoSimulationFMU(fmu_path, start_values=start_values, instance_name=instance_name) as fmu:
        yield fmu


def simulate(fmu_path, make_trajectory, step=tables.STEP, duration=None, q0=None,
             controller=None, progress=None, start_values=None, leg=None, pool=None, engine="python"):
    """Run one co-simulation of the leg FMU following a desired foot path.

    Parameters
    ----------
    fmu_path : str
        FMI 3.0 Co-Simulation FMU with the leg's interface (:mod:`cosim.fmi.leg_fmu`).
    make_trajectory : callable (p0) -> Trajectory
        Builds the desired path from the foot's initial position p0 (m),
        as read from the FMU after initialisation.
    step : float
        Communication step h, in s.
    duration : float, optional
        Simulated time in s, a whole number of steps; default: the
        trajectory's own duration, rounded up to a whole number of steps.
    q0 : sequence of 3 floats, optional
        Initial joint angles in rad; default: the leg's.
    controller : Controller, callable, "open" or "closed", optional
        Default ``"closed"``: :class:`ResolvedRateController` with the
        leg's lengths and joint limits and the run's step; ``"open"``: the
        study's :class:`InverseJacobianController`. The path is checked
        against the leg's reach and the controller's ``joint_limits`` before the run; its
        ``report()`` and ``signals()`` go into the results.
    progress : callable (n_steps) -> object with update(k) and close(), optional
        Progress display; None for silence.
    start_values : dict of str to float, optional
        Further FMU start values by name (SI), e.g. a dynamic leg's servo
        integrator states to start it holding still, or its parameters.
    leg : Leg, optional
        The leg description (lengths, set in the FMU; joint limits; initial
        angles); default: the FMU's lengths and start values
        (:func:`~cosim.fmi.leg_fmu.leg_from_fmu`). ``q0`` overrides its own.
    pool : FMUPool, optional
        Reuse an open instance of the FMU (reset) instead of loading it.
    engine : {"python", "compiled"}

    Returns
    -------
    Results
    """
    check_step(step)
    leg = _run_leg(fmu_path, leg, q0)
    controller = make_controller(controller, leg, step)
    if controller.step is not None and not math.isclose(controller.step, step, rel_tol=1e-12):
        raise ConfigError(f"the controller was set up for a {controller.step:g} s step but the run uses {step:g} s; "
                          "build it with the run's step")

    start = {**leg_start_values(leg), **dict(start_values or {})}
    with opened(fmu_path, start, "leg", pool) as fmu:
        outputs = STANDARD_OUTPUTS + extra_outputs(fmu)
        p0 = fmu.get(outputs[3:6])
        traj = make_trajectory(p0)
        traj.check_reach(leg)
        if controller.joint_limits is not None:
            traj.check_limits(leg.replace(qlim=controller.joint_limits), kernels=_path_kernels(engine))
        time = time_grid(step, duration, traj.duration)
        # results.csv: the standard columns, the joint origins, the FMU's other outputs, the controller's signals
        # (Results.columns; a reset controller names its signals with none logged).
        limits.check_output(len(time), len(CSV_COLUMNS) + len(JOINT_COLUMNS) + len(outputs) - len(STANDARD_OUTPUTS)
                            + len(controller.signals()))
        p_des, v_des = sampled_path(traj, time, step)
        channel = Channel(fmu, outputs, controller, p_des, v_des)
        run_loop(time, step, [channel], progress, engine)
    return leg_results(channel, time, step, leg, fmu_path, scenario=traj.name)


def _path_kernels(engine):
    """The compiled library's path checks for the compiled engine when it can be used, else None (numpy's)."""
    if engine != "compiled":
        return None
    from cosim.engine import compiled

    return compiled.PATH_KERNELS if compiled.available()[0] else None


def _run_leg(fmu_path, leg, q0):
    """The run's Leg: ``leg`` (or the FMU's) with ``q0`` overriding its initial angles."""
    leg = leg_from_fmu(fmu_path) if leg is None else checked_leg(leg)
    if q0 is None:
        return leg
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (3,) or not np.all(np.isfinite(q0)):
        raise ConfigError(f"initial joint angles must be three finite numbers, got {q0.tolist()}")
    return leg.replace(q0=q0)


def leg_results(channel, time, step, leg, fmu_path, scenario):
    """The :class:`~cosim.engine.results.Results` of one leg's channel after the loop.

    Parameters
    ----------
    channel : Channel
        After :func:`run_loop`.
    time : 1D array, shape (n+1,), s
    step : float, s
    leg : Leg
    fmu_path : str
    scenario : str
        The desired path's name.
    """
    Y, U, controller = channel.Y, channel.U, channel.controller
    n = len(time) - 1
    # Every row at once; kinematics.det_linear_jacobian is the per-row reference (tests/test_speed_paths.py).
    det = kinematics.det_linear_jacobian_all(Y[:, 0:3], leg)
    meta = {
        "scenario": scenario,
        "controller": controller.name,
        "step": float(step),
        "duration": float(time[-1]),
        "fmu": str(fmu_path),
        "fmu_sha256": file_sha256(fmu_path),
        "lengths_m": list(leg.lengths),
        "q0_rad": list(leg.q0),
    }
    width = len(STANDARD_OUTPUTS)
    outputs = {name: Y[:, width + i] for i, name in enumerate(channel.outputs[width:])}
    # The command computed at the last point is never applied: count the n steps only.
    report = controller.report(kinematics.row_norms(Y[:, 3:6] - channel.p_des), applied=n)
    if report is not None:
        meta["controller_report"] = report
    outputs.update(controller.signals())
    knee = len(STANDARD_OUTPUTS) - len(JOINTS_DRAWN)
    return Results(
        time=time, q=Y[:, 0:3], qdot_cmd=U, foot_des=channel.p_des, foot=Y[:, 3:6],
        knee=Y[:, knee:knee + 3], ankle=Y[:, knee + 3:knee + 6], det_Jv=det, meta=meta, outputs=outputs,
    )
