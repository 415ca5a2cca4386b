"""The runs behind the command line, without file output: a spec in (:mod:`cosim.jobs.specs`), results out.

``python -m cosim simulate|walk|payload`` call these and then write files; a
design sweep (:mod:`cosim.sweep`) calls them on its workers with the specs
of its points, so a sweep point and the command line compute the same
numbers.
"""

from __future__ import annotations

import math

from cosim.engine import limits
from cosim.jobs import specs


def simulate_run(spec, pool=None, start_values=None, progress=None, table=True):
    """One leg along a foot path, within the spec's size limits (:func:`cosim.jobs.specs.run_limits`).

    Parameters
    ----------
    spec : SimulateSpec
    pool : FMUPool, optional
        Reuse an open FMU instance (reset) instead of loading it.
    start_values : dict of str to float, optional
        Further FMU start values or parameters by name (SI).
    progress : callable, optional
        See :func:`cosim.engine.master.simulate`.
    table : bool
        The caller writes the run's results.csv (its size is then limited too); False for a sweep point.

    Returns
    -------
    Results
    """
    with limits.applied(specs.run_limits(spec, table)):
        return _simulate(spec, pool, start_values, progress)


def _simulate(spec, pool, start_values, progress):
    from cosim.engine import master
    from cosim.fmi import leg_fmu
    from cosim.leg import trajectory

    if spec.trajectory:
        def make(p0):
            return trajectory.from_toml(spec.trajectory, p0)
    else:
        scenario = trajectory.SCENARIOS[spec.scenario]

        def make(p0):
            return scenario.build(p0, length=spec.stroke, speed=spec.speed, lift=spec.lift,
                                  swing_time=spec.swing_time, cycles=spec.cycles)

    leg = leg_fmu.leg_from_fmu(spec.fmu, lengths=spec.lengths)
    return master.simulate(spec.fmu, make, step=spec.step, duration=spec.duration, q0=spec.q0,
                           leg=leg, controller=spec.controller, progress=progress,
                           start_values=start_values, pool=pool, engine=spec.engine)


def walk_robot(spec):
    """The robot a walk spec walks: its robot file, with the spec's leg lengths, neutral feet (``foot_radius``) and
    body mass, where it gives them.
    """
    from cosim.hexapod import robot

    r = robot.load_robot(spec.robot)
    if getattr(spec, "body_mass", None) is not None:
        r = r.with_body_mass(spec.body_mass)
    if spec.lengths is not None:
        r = r.with_leg_lengths(spec.lengths)
    if getattr(spec, "foot_radius", None) is not None:
        r = r.with_stance(foot_radius=spec.foot_radius)
    return r


def walk_run(spec, pool=None, start_values=None, progress=None, robot=None, table=True):
    """The hexapod walking, within the spec's size limits (:func:`cosim.jobs.specs.run_limits`).

    Parameters
    ----------
    spec : WalkSpec or PayloadSpec
    pool, start_values, progress
        As for :func:`simulate_run`.
    robot : Robot, optional
        The robot to walk; default :func:`walk_robot` of ``spec``.
    table : bool
        As for :func:`simulate_run`.

    Returns
    -------
    WalkResults
    """
    with limits.applied(specs.run_limits(spec, table)):
        return _walk(spec, pool, start_values, progress, robot)


def _walk(spec, pool, start_values, progress, robot):
    from cosim.hexapod import gait, walk

    r = walk_robot(spec) if robot is None else robot
    if spec.body == "dynamic":
        from cosim.hexapod import dynamic_walk
        from cosim.hexapod.ground import Ground

        ground = Ground(mu=spec.mu, slope=spec.slope, stiffness=spec.contact_stiffness)
        return dynamic_walk.walk_dynamic(r, gait.gait(spec.gait, r), spec.walk_command(), spec.robot_fmu,
                                         step=spec.step, controller=spec.controller, progress=progress,
                                         start_values=start_values, ground=ground, payload_kg=spec.payload_kg,
                                         payload_at=spec.payload_at, posture=spec.posture == "on",
                                         engine=spec.engine, allow_falling=spec.falling == "allow")
    return walk.walk(r, gait.gait(spec.gait, r), spec.walk_command(), spec.fmu, step=spec.step,
                     controller=spec.controller, progress=progress, start_values=start_values, pool=pool,
                     engine=spec.engine, allow_falling=spec.falling == "allow")


def payload_run(spec, report=None, pool=None, start_values=None, trying=None):
    """The largest payload (:func:`cosim.hexapod.payload.find_payload`) for a :class:`PayloadSpec`.

    Parameters
    ----------
    spec : PayloadSpec
    report : callable (str) -> None, optional
        Called with a progress line after every walk.
    pool : FMUPool, optional
        Reuses FMU instances across the walks (and across calls, in a sweep);
        default: one pool for this search.
    start_values : dict of str to float, optional
        Go to every instance of every walk (SI).
    trying : callable (mass kg) -> None, optional
        Called before every walk with the body mass it tries (a progress display).

    Returns
    -------
    payload : Payload
    meta : dict
        For payload.json (see :func:`cosim.hexapod.payload.find_payload`).
    """
    from cosim.fmi.fmu import FMUPool
    from cosim.hexapod import gait, payload

    r = walk_robot(spec.replace(body_mass=None))
    g = gait.gait(spec.gait, r)  # an unknown gait fails here, before any walk

    def search(pool):
        def walk_at(mass):
            if trying is not None:
                trying(mass)
            return walk_run(spec, pool=pool, start_values=start_values, robot=r.with_body_mass(mass), table=False)

        settings, judge = {"step_s": spec.step, "controller": spec.controller, "body": spec.body}, None
        if spec.body == "dynamic":
            from cosim.hexapod.payload_criterion import PayloadCriterion

            judge = PayloadCriterion()
            settings["criterion"] = judge.as_dict()
            settings["ground"] = {"mu": spec.mu, "slope_rad": list(spec.slope),
                                  "contact_stiffness_N_m": spec.contact_stiffness}
        return payload.find_payload(r, g, spec.walk_command(), walk_at, start_kg=spec.body_mass,
                                    tolerance_kg=spec.tolerance_kg, tolerance_rel=spec.tolerance_rel,
                                    report=report, settings=settings, judge=judge)

    if pool is None:
        with FMUPool() as pool:
            return search(pool)
    return search(pool)


def payload_json_run(spec):
    """payload.json's content (:func:`cosim.hexapod.payload.payload_json`) of :func:`payload_run` of ``spec``, with
    its wall time: one search, as a process of :func:`cosim.jobs.parallel.map_runs` runs it.
    """
    import time

    from cosim.hexapod import payload

    t0 = time.perf_counter()
    found, meta = payload_run(spec)
    return payload.payload_json(found, meta, time.perf_counter() - t0)


def slope_payload_run(spec, report=None, trying=None, done=None):
    """The payload against slope: :func:`payload_run` at every angle of ``spec.slopes`` in each of its directions.

    The searches run in ``spec.workers`` processes at once (0: one per core; :mod:`cosim.jobs.parallel`), with
    the answers of one after the other.

    Parameters
    ----------
    spec : PayloadSpec
        With ``slopes`` (rad) and ``slope_directions`` (see :data:`cosim.hexapod.payload.SLOPE_DIRECTIONS`).
    report, trying
        As for :func:`payload_run` when the searches run one after the other; ``report`` also gets a line
        before each search, and, when they run at once, one line as each ends.
    done : dict of (float, float) to payload.json content, optional
        Searches already made for this spec, by ground inclination (rad): not made again. The searches
        made here are added to it, so a slope met twice (0 deg up and across) is searched once.

    Returns
    -------
    list of dict
        One per search, directions outermost: ``direction``, ``angle_rad``, ``slope_rad`` (the ground's
        inclination about x and y) and payload.json's content (:func:`cosim.hexapod.payload.payload_json`).
    """
    import time

    from cosim.errors import ConfigError
    from cosim.hexapod import payload
    from cosim.jobs import parallel

    if spec.slopes is None:
        raise ConfigError("the payload against slope needs slope angles: pass --slopes DEG [DEG ...]")
    done = {} if done is None else done
    cases = [(direction, angle, tuple(x + 0.0 for x in payload.slope_of(direction, angle)))  # + 0.0: -0.0 is 0.0
             for direction in spec.slope_directions for angle in spec.slopes]
    todo = list(dict.fromkeys(slope for _, _, slope in cases if slope not in done))

    def label(slope):
        direction, angle = next((d, a) for d, a, s in cases if s == slope)
        return (f"slope {direction} {math.degrees(angle):g} deg (--slope {math.degrees(slope[0]):g} "
                f"{math.degrees(slope[1]):g})")

    if parallel.workers_for(spec.workers, len(todo)) <= 1:
        for slope in todo:
            if report is not None:
                report(label(slope) + ":")
            t0 = time.perf_counter()
            found, meta = payload_run(spec.replace(slopes=None, slope=slope), report=report, trying=trying)
            done[slope] = payload.payload_json(found, meta, time.perf_counter() - t0)
    else:
        def ended(k, data):
            done[todo[k]] = data
            if report is not None:
                report(f"{label(todo[k])}: payload {data['payload_kg']:.4f} kg, {data['evaluations']} walks in "
                       f"{data['seconds']:.1f} s")

        parallel.map_runs(payload_json_run, [spec.replace(slopes=None, slope=slope) for slope in todo],
                          spec.workers, done=ended)
    return [{"direction": direction, "angle_rad": float(angle), "slope_rad": list(slope), **done[slope]}
            for direction, angle, slope in cases]
