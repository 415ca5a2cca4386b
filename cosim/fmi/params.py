"""Parameters a dynamic leg FMU declares that the figures and the report show: centres of mass, stall torques.

Read from the FMU's modelDescription.xml (start values), or from an
initialised instance where the FMU computes them, so a figure draws what
the FMU simulated. Each reader gives None for an FMU without those
parameters (the kinematic leg) or one that cannot be read: a figure must
not fail a run that succeeded.
"""

from __future__ import annotations

import numpy as np


def _starts(fmu_path):
    """Start values of the FMU's variables by name, or None if it cannot be read."""
    from cosim.fmi.fmu import read_model_description

    try:
        md = read_model_description(fmu_path)
    except Exception:  # any unreadable FMU: the caller draws without these parameters
        return None
    return {v.name: v.start for v in md.modelVariables}


def body_coms(fmu_path):
    """Centres of mass of the three links declared by a dynamic leg FMU, or None.

    Parameters
    ----------
    fmu_path : str
        An FMU with the variables ``rc_i_x``, ``rc_i_y``, ``rc_i_z``
        (HexapodLeg.LegDynamic); any other FMU gives None. Where the FMU
        computes them from the link's parts (no start values), they are
        read from an instance after initialisation.

    Returns
    -------
    2D array, shape (3, 3), in m, or None
        Row i: the centre of mass of link i+1 in that link's joint frame
        (x along the link, z along the axis of the joint that turns it).
    """
    names = [f"rc_{i}_{ax}" for i in (1, 2, 3) for ax in "xyz"]
    start = _starts(fmu_path)
    if start is None or not all(n in start for n in names):
        return None
    try:
        if all(start[n] is not None for n in names):
            values = [float(start[n]) for n in names]
        else:
            from cosim.fmi.fmu import CoSimulationFMU

            with CoSimulationFMU(fmu_path) as instance:
                values = [float(x) for x in instance.get(names)]
    except Exception:  # a drawing must not fail a run that succeeded
        return None
    return np.array(values).reshape(3, 3)


def stall_torques(fmu_path):
    """The stall torques ``tau_stall_1..3`` an FMU declares: 1D array, shape (3,), N.m; or None."""
    start = _starts(fmu_path)
    try:
        return np.array([float(start[f"tau_stall_{j}"]) for j in (1, 2, 3)])
    except (KeyError, TypeError, ValueError):
        return None


#: The dynamic leg's computed body variables of link i: mass, centre of mass, inertia about it.
def _body_names(i):
    return ([f"m_{i}"] + [f"rc_{i}_{a}" for a in "xyz"]
            + [f"I_{i}_{c}" for c in ("xx", "yy", "zz", "xy", "xz", "yz")])


def link_bodies(instance):
    """The three link bodies of a running dynamic leg instance, as it computed them from its parameters.

    Read after initialisation (``fmi3GetFloat64``): the model computes each
    link's body from its length and parts, so the values are those of the
    instance's own lengths and start values.

    Parameters
    ----------
    instance : cosim.fmi.fmu.CoSimulationFMU
        Initialised, of ``HexapodLeg.LegDynamic``.

    Returns
    -------
    masses : 1D array, shape (3,), kg
    coms : 2D array, shape (3, 3), m
        Row i: link i+1's centre of mass in its joint frame.
    inertias : 3D array, shape (3, 3, 3), kg m^2
        Link i+1's inertia tensor about its centre of mass, joint-frame axes.
    """
    v = instance.get([n for i in (1, 2, 3) for n in _body_names(i)]).reshape(3, 10)
    masses, coms = v[:, 0].copy(), v[:, 1:4].copy()
    ixx, iyy, izz, ixy, ixz, iyz = v[:, 4:10].T
    inertias = np.stack([np.stack([ixx, ixy, ixz], -1), np.stack([ixy, iyy, iyz], -1),
                         np.stack([ixz, iyz, izz], -1)], axis=1)
    return masses, coms, inertias


def instance_stall_torques(instance):
    """The stall torques ``tau_stall_1..3`` (N m, shape (3,)) of a running instance, or None without them.

    Unlike :func:`stall_torques` (the FMU's declared defaults) these are the
    values the instance runs with, start values set by a sweep included.
    """
    names = [f"tau_stall_{j}" for j in (1, 2, 3)]
    known = {v.name for v in instance.model_description.modelVariables}
    return instance.get(names) if all(n in known for n in names) else None


def com_positions(q, leg, coms_local):
    """Centres of mass in the base frame.

    Link i's joint frame is DH frame i-1 turned by theta_i about its z axis.

    Parameters
    ----------
    q : sequence of 3 floats, rad
    leg : Leg
        Its link lengths, m.
    coms_local : 2D array, shape (3, 3), m
        Row i: link i+1's centre of mass in its joint frame (:func:`body_coms`).

    Returns
    -------
    2D array, shape (3, 3), m
    """
    from cosim.leg.kinematics import link_com_positions

    return link_com_positions(np.asarray(q, dtype=float)[None, :], leg, coms_local)[0]
