"""The hexapod walking by its own physics: one instance of the dynamic robot FMU, six leg controllers, a posture loop.

:func:`walk_dynamic` plans the walk as :func:`cosim.hexapod.walk.walk` does,
then runs ``fmus/HexapodRobotDynamic.fmu`` (:mod:`cosim.hexapod.dynamic_body`):
the body is free, the ground carries it through the feet. Each leg's
controller (the same closed or open law as the kinematic walk) tracks its
foot target in the leg's base frame, which rides on the body: the plan's
feet relative to the planned body, so a body off its plan carries its feet
with it. The posture loop (:mod:`cosim.hexapod.posture`) shifts the foot
targets to hold the planned height, roll and pitch.

Before the plan's first point the robot stands for ``settle`` seconds on its
first targets (the contact compresses, the servos take the load); that time
is not in the results (``meta["settle_s"]``).

Units: SI inside (m, rad, s, kg, N).
"""

from __future__ import annotations

import numpy as np

from cosim import tables
from cosim.engine import compiled, master, robot_loop
from cosim.hexapod import dynamic_body as db
from cosim.hexapod.dynamic_results import dynamic_results, dynamic_walk_columns
from cosim.hexapod.gait import plan_walk
from cosim.hexapod.ground import Ground, on_ground
from cosim.hexapod.posture import PostureLoop, design_posture_gains
from cosim.hexapod.robot_plant import READ, FMUPlant, non_finite, robot_start_values
from cosim.hexapod.stability import refuse_fall, support_fall
from cosim.hexapod.walk import leg_masses, planned_fall, robot_com
from cosim.leg.kinematics import feet_in_leg_frames

#: The standing time before the plan starts, s: the contact and the servos' integrators settle in it.
SETTLE_S = 0.5


def walk_dynamic(robot, g, command, fmu_path, step=tables.STEP, controller="closed", progress=None, start_values=None,
                 ground=Ground(), payload_kg=0.0, payload_at=(0.0, 0.0, 0.0), posture=True, settle=SETTLE_S,
                 plant=None, engine="compiled", allow_falling=False):
    """Co-simulate the hexapod walking with its own physics (one instance of the dynamic robot FMU).

    Parameters
    ----------
    robot : Robot
    g : Gait
    command : WalkCommand
    fmu_path : str
        ``fmus/HexapodRobotDynamic.fmu``.
    step : float
        Communication step, s.
    controller : {"closed", "open"}
        Each leg's controller.
    progress : callable (n_steps) -> object with update(k) and close(), optional
    start_values : dict of str to float, optional
        Further FMU start values (servo parameters, contact damping, ...).
    ground : Ground
    payload_kg : float
        A point mass on the body, kg.
    payload_at : tuple of 3 floats
        Its position in the body frame, m.
    posture : bool
        Run the posture loop.
    settle : float
        Standing time before the plan starts, s.
    plant : callable (start values) -> plant, optional
        The robot to walk (see :class:`FMUPlant`); default the FMU at ``fmu_path``.
    engine : {"compiled", "python"}
        ``"compiled"``: the controllers' law in C (:class:`cosim.engine.compiled.NativeLaws`, when it has one), and on
        the robot FMU itself the whole stepping loop (:mod:`cosim.engine.robot_loop`: outputs, posture
        loop, feet, laws, commands, step); ``"python"``: this function's loop and the Python laws, the
        reference the compiled loop repeats bit for bit.
    allow_falling : bool
        As for :func:`cosim.hexapod.walk.walk`: a gait or plan without static support is refused unless given
        (the planned margin with the robot file's leg masses).

    Returns
    -------
    DynamicWalkResults
    """
    fall = refuse_fall(support_fall(g, robot), allow_falling)
    signals = len(master.make_controller(controller, robot.legs[0].leg, step).signals())
    plan = on_ground(plan_walk(robot, g, command, step, columns=dynamic_walk_columns(signals)), ground.slope)
    legs = [rl.leg.replace(q0=plan.q0[i]) for i, rl in enumerate(robot.legs)]
    if fall is None:
        fall = refuse_fall(planned_fall(robot, plan, robot_com(robot, plan.body_T, plan.q_path,
                                                               leg_masses(robot, None, legs))), allow_falling)
    controllers = [master.make_controller(controller, leg, step) for leg in legs]
    settlers = [master.make_controller(controller, leg, step) for leg in legs]
    gains = design_posture_gains(tables.CLOSED.gain, step)
    loop = PostureLoop(gains, step)
    start = {**robot_start_values(robot, plan, payload_kg, payload_at), **ground.start_values(),
             **dict(start_values or {})}
    names = READ
    col = {n: k for k, n in enumerate(names)}
    iq = np.array([col[n] for n in db.names("leg{i}_q_{j}")]).reshape(6, 3)
    n1 = len(plan.time)
    Y = np.empty((n1, len(names)))
    U = np.zeros((6, n1, 3))
    targets = np.empty((6, n1, 3))
    corrections = np.zeros((n1, 3))
    # The planned feet in the body frame (for the posture loop's lever arms).
    feet_body = np.stack([rl.leg_to_body(plan.foot_leg[i]) for i, rl in enumerate(robot.legs)])
    foot_plan = np.stack([plan.foot_leg[i] for i in range(6)])  # (6, N, 3), leg frames
    foot_plan_velocity = np.stack([plan.foot_leg_velocity[i] for i in range(6)])
    lengths = np.array([leg.lengths for leg in legs])  # (6, 3)
    iz = [col["body_z"], col["body_roll"], col["body_pitch"]]
    zero_shift = np.zeros(6)
    n_settle = int(round(settle / step))
    for c in controllers:
        c.reset(n1)
    for c in settlers:
        c.reset(n_settle + 1)
    # The settling and the walk each with laws of their own, as the Python controllers and settlers are.
    native = compiled.NativeLaws.of(controllers) if engine == "compiled" else None
    native_settle = compiled.NativeLaws.of(settlers) if native is not None else None
    diagnostics = np.empty((n1, 6, compiled.N_DIAG))
    bar = progress(n_settle + n1 - 1) if progress is not None else None
    plant = FMUPlant(fmu_path, start) if plant is None else plant(start)
    with plant:
        read, write, do_step = plant.read, plant.write, plant.step
        t_fmu = 0.0
        # The whole loop in C (cosim.engine.robot_loop) when the law is and the plant is the FMU itself.
        in_c = native is not None and isinstance(plant, FMUPlant) and robot_loop.unsupported(plant.fmu) is None

        def command_at(k, t, y, ctrl):
            if posture:
                loop.update(plan.body[k, 2:5], y[iz])
            shift = loop.foot_shift(feet_body[:, k]) if posture else zero_shift
            q = y[iq]  # (6, 3)
            feet = feet_in_leg_frames(q, lengths)
            target = foot_plan[:, k].copy()
            target[:, 2] += shift
            targets[:, k] = target
            velocity = foot_plan_velocity[:, k]
            if native is not None:
                laws = native if ctrl is controllers else native_settle
                out = laws(q, feet, target, velocity)
                if laws.stopped.any():
                    i = int(np.flatnonzero(laws.stopped)[0])
                    raise ctrl[i].stopped_error(t, q[i], float(laws.diag[i, 0]))
                if ctrl is controllers:
                    diagnostics[k] = native.diag
                return out
            return np.array([ctrl[i](t, q[i], feet[i], target[i], velocity[i]) for i in range(6)])

        def stopped(leg, k, value):
            # A leg's law stopped the compiled loop at point k (k < 0: while settling, as a settler's call).
            return controllers[leg].stopped_error(None if k < 0 else float(plan.time[k]),
                                                  Y[max(k, 0), iq[leg]], value)

        def checked(y, j):
            # As the compiled loop does (cosim_robot_run): outputs read after a step must be finite.
            if j > 0 and not np.isfinite(y).all():
                raise non_finite(plant, names, y, t_fmu)
            return y

        if in_c:
            robot_loop.run(robot_loop.RobotWalk(
                fmu=plant.fmu, out_names=names, cmd_names=db.names(db.COMMAND), iq=iq, iz=iz, law=native.law,
                params=native.params, posture=robot_loop.posture_params(gains.kp, gains.ki, posture),
                n_settle=n_settle, step=step, body_plan=plan.body[:, 2:5], feet_body=feet_body, foot_plan=foot_plan,
                foot_velocity=foot_plan_velocity, Y=Y, U=U, targets=targets, corrections=corrections,
                D=diagnostics, stopped=stopped), update=bar.update if bar is not None else None)
        else:
            for j in range(n_settle):
                y = checked(read(), j)
                write(command_at(0, None, y, settlers).ravel())
                do_step(t_fmu, step)
                t_fmu += step
                if bar is not None:
                    bar.update(j + 1)
            for k in range(n1):
                y = checked(read(), n_settle + k)
                Y[k] = y
                U[:, k] = command_at(k, float(plan.time[k]), y, controllers)
                corrections[k] = loop.correction
                if k == n1 - 1:
                    break
                write(U[:, k].ravel())
                do_step(t_fmu, step)
                t_fmu += step
                if bar is not None:
                    bar.update(n_settle + k + 1)
        if native is not None:
            for i, c in enumerate(controllers):
                c.record(plan.time, diagnostics[:, i])
        stall = plant.stall_torques()
        mass = plant.total_mass()
    if bar is not None:
        bar.close()
    return dynamic_results(robot, plan, legs, controllers, Y, col, U, targets, corrections, fmu_path, step, gains,
                    dict(ground=ground, payload_kg=payload_kg, payload_at=payload_at, posture=posture,
                         settle=settle, stall=stall, mass=mass, fall=fall,
                         engine="compiled" if native is not None else "python"))
