"""The tripod walk's real-time factor, kinematic and dynamic body side by side (``make bench``).

The kinematic walk (six leg FMU instances, the body moving as planned, :func:`cosim.hexapod.walk.walk`) and
the dynamic walk (the robot FMU with its own physics, :func:`cosim.hexapod.dynamic_walk.walk_dynamic`), both
with the compiled engine, are timed alternately, repeat by repeat, so that other work on the machine loads
both alike. The real-time factor is simulated seconds per wall second of the whole call (planning, the
loop, the results); for the dynamic walk the simulated time includes its standing start (``settle``).
"""

from __future__ import annotations

import os
import time

from cosim import tables
from cosim.hexapod import dynamic_walk, gait, walk
from cosim.hexapod.robot import load_robot

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

#: The goal of issue 19 for the dynamic walk, simulated s per wall s.
GOAL_REALTIME = 10.0


def measure_realtime(leg_fmu, repeats, cycles, log):
    """Real-time factors of the kinematic and the dynamic tripod walk of ``cycles`` cycles.

    Returns
    -------
    dict
        ``kinematic`` and ``dynamic``: ``simulated_s`` and ``wall_s`` (list per repeat) and ``realtime``
        (list per repeat, simulated s per wall s); ``robot_fmu``, ``integrator``, ``cycles``.
    """
    robot = load_robot()
    g = gait.GAITS["tripod"]
    command = gait.WalkCommand(cycles=cycles)
    robot_fmu = os.path.join(ROOT, tables.fmu("HexapodRobotDynamic").path)
    out = {"robot_fmu": os.path.relpath(robot_fmu, ROOT), "integrator": tables.fmu("HexapodRobotDynamic").integrator,
           "cycles": cycles, "kinematic": {"simulated_s": [], "wall_s": [], "realtime": []},
           "dynamic": {"simulated_s": [], "wall_s": [], "realtime": []}}
    runs = {"kinematic": lambda: walk.walk(robot, g, command, leg_fmu, engine="compiled"),
            "dynamic": lambda: dynamic_walk.walk_dynamic(robot, g, command, robot_fmu, engine="compiled")}
    for k in range(repeats):
        for name, run in runs.items():
            t0 = time.perf_counter()
            res = run()
            wall = time.perf_counter() - t0
            simulated = float(res.time[-1] - res.time[0]) + float(res.meta.get("settle_s", 0.0))
            entry = out[name]
            entry["simulated_s"].append(simulated)
            entry["wall_s"].append(wall)
            entry["realtime"].append(simulated / wall)
            log(f"bench: {name} tripod walk, repeat {k + 1}/{repeats}: {simulated:.2f} s simulated in {wall:.2f} s")
    return out


def lines(data, stats, fmt):
    """The bench table's rows of :func:`measure_realtime`'s ``data``."""
    cycles = f"{data['cycles']:g} cycle{'' if data['cycles'] == 1 else 's'}"
    rows = [f"{'tripod walk, ' + cycles + ', compiled engine':<52}{'median':>9}{'min':>9}"
            f"{'max':>9}   (simulated s per wall s)"]
    for name, label in (("kinematic", "kinematic body (six leg FMUs)"),
                        ("dynamic", f"dynamic body (robot FMU, {data['integrator']})")):
        s = stats(data[name]["realtime"])
        rows.append(f"  {label:<50}{fmt(s['median']):>9}{fmt(s['min']):>9}{fmt(s['max']):>9}")
    med = stats(data["dynamic"]["realtime"])["median"]
    rows.append(f"  dynamic walk's goal >= {GOAL_REALTIME:g}x real time: {'met' if med >= GOAL_REALTIME else 'NOT met'}")
    return rows
