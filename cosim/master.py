"""The fixed-step co-simulation master: FMU + controller + desired foot path.

At every communication point t_k = k h (computed as k*h, never accumulated)
the master reads the leg's sensed joint angles and foot position from the
FMU, asks the controller for joint speeds that move the foot at the desired
velocity over [t_k, t_k+1], writes them to the FMU's inputs and steps the FMU
by h. Inputs are thus held constant over each step (zero-order hold).
"""

from __future__ import annotations

import math

import numpy as np

from cosim import kinematics
from cosim.controller import InverseJacobianController, ResolvedRateController
from cosim.errors import ConfigError, FMUError
from cosim.fmu import CoSimulationFMU, read_model_description, value_references, variable
from cosim.results import Results, file_sha256

#: FMU variables the master needs, by role.
JOINT_ANGLES = ("q_1", "q_2", "q_3")
FOOT = ("foot_x", "foot_y", "foot_z")
JOINTS_DRAWN = ("knee_x", "knee_y", "knee_z", "ankle_x", "ankle_y", "ankle_z")
COMMANDS = ("qdot_cmd_1", "qdot_cmd_2", "qdot_cmd_3")
LENGTHS = ("L1", "L2", "L3")
#: Start values that set the initial joint angles (rad), in joint order.
INITIAL_ANGLES = ("hip.phi", "knee.phi", "ankle.phi")
#: Most communication steps in one run (5000 s at 1 ms): its arrays and CSV stay within a few GB.
MAX_STEPS = 5_000_000


def check_step_count(n, step):
    """ConfigError if a run of ``n`` steps of ``step`` s exceeds :data:`MAX_STEPS`."""
    if n > MAX_STEPS:
        raise ConfigError(f"a run of {n:.3g} steps of {step:g} s is too long (at most {MAX_STEPS:.0e} steps, "
                          "memory); use a larger --step or a shorter run")


def fmu_defaults(fmu_path):
    """Link lengths (m) and initial joint angles (rad) the FMU starts with by default.

    Returns
    -------
    lengths : tuple of 3 floats
    q0 : tuple of 3 floats
    """
    md = read_model_description(fmu_path)
    value_references(md, JOINT_ANGLES + FOOT + COMMANDS + LENGTHS + INITIAL_ANGLES, "variables")
    lengths = tuple(float(variable(md, n).start) for n in LENGTHS)
    q0 = tuple(float(variable(md, n).start) for n in INITIAL_ANGLES)
    return lengths, q0


def simulate(fmu_path, make_trajectory, step=1e-3, duration=None, q0=None, lengths=None,
             controller=None, progress=None, start_values=None):
    """Run one co-simulation of the leg FMU following a desired foot path.

    Parameters
    ----------
    fmu_path : str
        FMI 3.0 Co-Simulation FMU with the leg's interface (see README).
    make_trajectory : callable (p0) -> Trajectory
        Builds the desired path from the foot's initial position p0 (m),
        as read from the FMU after initialisation.
    step : float
        Communication step h, in s.
    duration : float, optional
        Simulated time in s, a whole number of steps; default: the
        trajectory's own duration, rounded up to a whole number of steps.
    q0 : sequence of 3 floats, optional
        Initial joint angles in rad; default: the FMU's start values.
    lengths : sequence of 3 floats, optional
        Link lengths in m, set in the FMU; default: the FMU's.
    controller : callable (t, q, x, x_d, xdot_d) -> qdot, or "open" / "closed", optional
        See :meth:`InverseJacobianController.__call__` for the arguments.
        Default ``"closed"``: :class:`ResolvedRateController` with the run's
        lengths and step; ``"open"``: the study's
        :class:`InverseJacobianController`. A controller with
        ``joint_limits`` has the path checked against them before the run;
        one with ``report()`` / ``signals()`` adds its figures to the
        summary and its per-step signals to the results. One with
        ``reset(n_calls)`` is reset before the run with its number of calls.
    progress : callable (n_steps) -> context with update(k), optional
        Progress display; None for silence.
    start_values : dict of str to float, optional
        Further FMU start values by name (SI), e.g. a dynamic leg's servo
        integrator states to start it holding still.

    Returns
    -------
    Results
    """
    if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
        raise ConfigError(f"step must be a positive number of seconds, got {step!r}")
    default_lengths, default_q0 = fmu_defaults(fmu_path)
    try:
        lengths = kinematics._lengths(default_lengths if lengths is None else lengths)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    q0 = np.asarray(default_q0 if q0 is None else q0, dtype=float)
    if q0.shape != (3,) or not np.all(np.isfinite(q0)):
        raise ConfigError(f"initial joint angles must be three finite numbers, got {q0.tolist()}")
    controller = make_controller(controller, lengths, step)
    own_step = getattr(controller, "step", None)
    if own_step is not None and not math.isclose(own_step, step, rel_tol=1e-12):
        raise ConfigError(f"the controller was set up for a {own_step:g} s step but the run uses {step:g} s; "
                          "build it with the run's step")

    start = {**dict(zip(LENGTHS, lengths)), **dict(zip(INITIAL_ANGLES, q0.tolist())), **dict(start_values or {})}
    with CoSimulationFMU(fmu_path, start_values=start) as fmu:
        # Every other Float64 output the FMU has (joint speeds, torques of a
        # dynamic leg, ...) is recorded too, so a richer FMU needs no change here.
        extra = tuple(v.name for v in fmu.model_description.modelVariables
                      if v.causality == "output" and v.type == "Float64" and not v.dimensions
                      and v.name not in JOINT_ANGLES + FOOT + JOINTS_DRAWN)
        read = fmu.reader(JOINT_ANGLES + FOOT + JOINTS_DRAWN + extra)
        write = fmu.writer(COMMANDS)
        do_step = fmu.stepper()

        y = read()
        p0 = y[3:6].copy()
        traj = make_trajectory(p0)
        traj.check_reach(lengths)
        limits = getattr(controller, "joint_limits", None)
        if limits is not None:
            traj.check_limits(lengths, q0, limits)
        T = traj.duration if duration is None else float(duration)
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

        if hasattr(controller, "reset"):
            # One call per communication point: the controller can size its log once.
            controller.reset(n_calls=n + 1)
        time = np.arange(n + 1) * step
        # Desired velocity over [t_k, t_k+1] is the chord of the desired path,
        # so a held command lands on the next desired point to first order
        # even where the path curves or turns a corner.
        p_des = traj.position(time)
        v_des = np.diff(p_des, axis=0) / step
        v_des = np.vstack([v_des, traj.velocity(time[-1:])])

        Y = np.empty((n + 1, 12 + len(extra)))
        U = np.empty((n + 1, 3))
        bar = progress(n) if progress else None
        try:
            for k in range(n + 1):
                Y[k] = y
                U[k] = controller(time[k], y[0:3], y[3:6], p_des[k], v_des[k])
                if k == n:
                    break
                write(U[k])
                do_step(time[k], step)
                y = read()
                # The same test as np.all(np.isfinite(y)) at a fifth of its per-call cost (make bench).
                if not all(map(math.isfinite, y.tolist())):
                    raise FMUError(f"the FMU returned non-finite outputs at t = {time[k + 1]:.6g} s")
                if bar is not None and k % 100 == 0:
                    bar.update(k)
        finally:
            if bar is not None:
                bar.close()

    det = np.array([kinematics.det_linear_jacobian(q, lengths) for q in Y[:, 0:3]])
    meta = {
        "scenario": traj.name,
        "controller": getattr(controller, "name", type(controller).__name__),
        "step": float(step),
        "duration": float(time[-1]),
        "fmu": str(fmu_path),
        "fmu_sha256": file_sha256(fmu_path),
        "lengths_m": list(lengths),
        "q0_rad": q0.tolist(),
    }
    outputs = {name: Y[:, 12 + i] for i, name in enumerate(extra)}
    if hasattr(controller, "report"):
        # The command computed at the last point is never applied: count the n steps only.
        meta["controller_report"] = controller.report(np.linalg.norm(Y[:, 3:6] - p_des, axis=1), applied=n)
    if hasattr(controller, "signals"):
        outputs.update(controller.signals())
    return Results(
        time=time, q=Y[:, 0:3], qdot_cmd=U, foot_des=p_des, foot=Y[:, 3:6],
        knee=Y[:, 6:9], ankle=Y[:, 9:12], det_Jv=det, meta=meta, outputs=outputs,
    )


#: Controllers by the names the command line uses.
CONTROLLERS = ("closed", "open")


def make_controller(controller, lengths, step):
    """The controller object for ``controller``: a name of :data:`CONTROLLERS`, None (closed) or a callable."""
    if controller is None or controller == "closed":
        return ResolvedRateController(lengths, step=step)
    if controller == "open":
        return InverseJacobianController(lengths)
    if isinstance(controller, str):
        raise ConfigError(f"unknown controller {controller!r}; choose one of {', '.join(CONTROLLERS)}")
    return controller
