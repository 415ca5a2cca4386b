"""What an SSP run did, from the system's structure and the recorded outputs: its feet and, for a walk, its advance.

``python -m cosim ssp`` writes this as ``summary.json`` beside ``ssp_results.csv``
(:func:`ssp_summary`), so a run in Ecos or libcosim says in a few numbers what
the CSV holds: every leg's foot path (where it started and ended, its range and
length, how far it was from its target), and for the walking hexapod the
advance of the walk, planned (the gait component's parameters, in closed form:
:func:`cosim.hexapod.gait.walking_frame`) and as its stance feet give it.

Units: SI (m, s, rad).
"""

from __future__ import annotations

import math

import numpy as np

#: A foot is on the ground while its height is within this of the lowest it reached, m (the plan's feet sit on
#: the ground in stance and lift by the step height, tens of mm, in swing).
STANCE_BAND = 0.5e-3


def foot_components(structure):
    """The components with foot outputs ``foot_x``, ``foot_y``, ``foot_z`` (the legs), in the system's order."""
    return [c for c in structure.components
            if all(c.connectors.get(f"foot_{a}") == "output" for a in "xyz")]


def _source_of(structure, component, connector):
    """``(component, connector)`` that feeds input ``connector`` of ``component``, or None."""
    for a, av, b, bv in structure.connections:
        if b == component and bv == connector:
            return a, av
    return None


def foot_targets(structure, leg):
    """The identifiers (``c::v``, x y z) of the foot target the controller of ``leg`` follows, or None."""
    for a, av, b, _ in structure.connections:
        if a == leg and av == "foot_x":  # the leg's foot goes to its controller
            src = [_source_of(structure, b, f"foot_{x}_des") for x in "xyz"]
            if all(src):
                return [f"{c}::{v}" for c, v in src]
    return None


def ssp_summary(structure, run, ssp_path, engine):
    """The summary of one run of an SSP file (SI units), for summary.json.

    Parameters
    ----------
    structure : cosim.exchange.ssp.SystemStructure
        The file's system (:func:`cosim.exchange.ssp.read_ssp`).
    run : EcosRun
        ``time`` (s, shape (n+1,)) and ``values`` by ``component::connector``, each shape (n+1,).
    ssp_path : str
    engine : str
        The engine's name.

    Returns
    -------
    dict
        ``ssp``, ``system``, ``engine``, ``steps``, ``step_s``, ``stop_time_s``, ``feet`` (per leg
        component: ``start_m``, ``end_m``, ``min_m``, ``max_m``, ``path_length_m`` and, where its
        controller follows a target, ``max_tracking_error_m`` and ``final_tracking_error_m``) and, for a
        system with a gait component, ``walk`` (see :func:`walk_advance`).
    """
    t = np.asarray(run.time, dtype=float)
    feet = {}
    for c in foot_components(structure):
        names = [f"{c.name}::foot_{a}" for a in "xyz"]
        if not all(n in run.values for n in names):
            continue
        P = np.column_stack([run.values[n] for n in names])
        entry = {
            "start_m": P[0].tolist(), "end_m": P[-1].tolist(),
            "min_m": P.min(axis=0).tolist(), "max_m": P.max(axis=0).tolist(),
            "path_length_m": float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum()),
        }
        target = foot_targets(structure, c.name)
        if target is not None and all(n in run.values for n in target):
            err = np.linalg.norm(P - np.column_stack([run.values[n] for n in target]), axis=1)
            entry["max_tracking_error_m"] = float(err.max())
            entry["final_tracking_error_m"] = float(err[-1])
        feet[c.name] = entry
    out = {
        "ssp": str(ssp_path),
        "system": structure.name,
        "engine": engine,
        "steps": int(len(t) - 1),
        "step_s": float(structure.step),
        "stop_time_s": float(t[-1]),
        "feet": feet,
    }
    gait = next((c for c in structure.components if {"speed", "heading", "cycle_time", "cycles"} <= set(c.parameters)),
                None)
    if gait is not None:
        out["walk"] = walk_advance(structure, run, gait)
    return out


def walk_advance(structure, run, gait):
    """The walk's advance: planned by the ``gait`` component's parameters, and as the legs' stance feet give it.

    The stance estimate: at every step the body moves opposite to the mean
    displacement of the feet on the ground, resolved in the body frame (each
    leg's base frame turned by its mount's yaw, ``legN_mount_yaw``); summed
    over the run, in the body frame (exact for a walk without turning).

    Returns
    -------
    dict
        ``cycles``, ``cycle_time_s``, ``planned_advance_m`` (x, y: world), ``planned_distance_m``,
        ``stance_advance_m`` (x, y: body frame), ``stance_distance_m``.
    """
    from cosim.hexapod.gait import WalkCommand, walking_frame

    p = gait.parameters
    T = float(p["cycle_time"])
    command = WalkCommand(speed=float(p["speed"]), heading=float(p["heading"]), yaw_rate=float(p.get("yaw_rate", 0.0)))
    t = np.asarray(run.time, dtype=float)
    x, y, _ = walking_frame(t[-1:], command, float(p["cycles"]) * T, T)
    planned = [float(np.asarray(x)[0]), float(np.asarray(y)[0])]
    moves = []
    for c in foot_components(structure):
        target = foot_targets(structure, c.name)
        prefix = target[0].split("::")[1].split("_foot_")[0] if target else None  # "leg3" of gait::leg3_foot_x_des
        yaw = float(p.get(f"{prefix}_mount_yaw", 0.0)) if prefix else 0.0
        names = [f"{c.name}::foot_{a}" for a in "xyz"]
        if not all(n in run.values for n in names):
            continue
        P = np.column_stack([run.values[n] for n in names])
        cy, sy = math.cos(yaw), math.sin(yaw)
        body = np.column_stack([cy * P[:, 0] - sy * P[:, 1], sy * P[:, 0] + cy * P[:, 1]])
        down = P[:, 2] <= P[:, 2].min() + STANCE_BAND
        both = down[1:] & down[:-1]
        moves.append((np.where(both[:, None], np.diff(body, axis=0), 0.0), both))
    if moves:
        total = sum(m for m, _ in moves)
        count = sum(b.astype(float) for _, b in moves)
        step = np.where(count[:, None] > 0, -total / np.maximum(count, 1.0)[:, None], 0.0)
        stance = step.sum(axis=0).tolist()
    else:
        stance = [math.nan, math.nan]
    return {"cycles": float(p["cycles"]), "cycle_time_s": T, "planned_advance_m": planned,
            "planned_distance_m": float(math.hypot(*planned)), "stance_advance_m": stance,
            "stance_distance_m": float(math.hypot(*stance))}
