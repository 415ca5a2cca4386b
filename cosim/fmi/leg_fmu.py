"""The leg FMU's interface, by role: the variable names the master reads and writes.

Both leg FMUs (``fmus/HexapodLeg.fmu``, ``fmus/HexapodLegDynamic.fmu``) have
these variables (``fmus/INTERFACES.md`` lists them with units); the dynamic
leg has more outputs, which the master records as they are.
"""

from __future__ import annotations

from cosim.fmi.fmu import read_model_description, value_references, variable
from cosim.leg.description import STUDY_LEG, Leg

#: Sensed joint angles theta_1..theta_3, rad.
JOINT_ANGLES = ("q_1", "q_2", "q_3")
#: Foot (frame 3 origin), m, leg base frame.
FOOT = ("foot_x", "foot_y", "foot_z")
#: Knee and ankle joint origins (frames 1 and 2), m, leg base frame: for drawing the leg.
JOINTS_DRAWN = ("knee_x", "knee_y", "knee_z", "ankle_x", "ankle_y", "ankle_z")
#: What the master reads first, in this order: by convention outputs 0..2 are q, 3..5 the foot.
STANDARD_OUTPUTS = JOINT_ANGLES + FOOT + JOINTS_DRAWN
#: Joint speed command inputs, rad/s.
COMMANDS = ("qdot_cmd_1", "qdot_cmd_2", "qdot_cmd_3")
#: Link length parameters L1..L3, m.
LENGTHS = ("L1", "L2", "L3")
#: Start values that set the initial joint angles (rad), in joint order (states, ``initial="exact"``).
INITIAL_ANGLES = ("hip.phi", "knee.phi", "ankle.phi")


def fmu_defaults(fmu_path):
    """Link lengths (m) and initial joint angles (rad) the FMU starts with by default.

    Parameters
    ----------
    fmu_path : str or PathLike

    Returns
    -------
    lengths : tuple of 3 floats
    q0 : tuple of 3 floats

    Raises
    ------
    FMUError
        If the FMU lacks any variable of the leg interface (all are named).
    """
    md = read_model_description(fmu_path)
    value_references(md, JOINT_ANGLES + FOOT + COMMANDS + LENGTHS + INITIAL_ANGLES, "variables")
    lengths = tuple(float(variable(md, n).start) for n in LENGTHS)
    q0 = tuple(float(variable(md, n).start) for n in INITIAL_ANGLES)
    return lengths, q0


def leg_from_fmu(fmu_path, lengths=None, q0=None, qlim=STUDY_LEG.qlim, name="leg"):
    """The :class:`~cosim.leg.description.Leg` of the FMU at ``fmu_path``, with any field overridden.

    Parameters
    ----------
    fmu_path : str or PathLike
    lengths : sequence of 3 floats, optional
        Link lengths in m; default the FMU's.
    q0 : sequence of 3 floats, optional
        Initial joint angles in rad; default the FMU's start values.
    qlim : 2D array_like, shape (3, 2)
        Joint limits in rad; default the study's.
    name : str

    Returns
    -------
    Leg
    """
    lengths_fmu, default_q0 = fmu_defaults(fmu_path)
    return Leg(lengths_fmu if lengths is None else lengths, qlim,
               default_q0 if q0 is None else q0, name)


def start_values(leg):
    """The FMU start values that give an instance the geometry and initial angles of ``leg``.

    Returns
    -------
    dict of str to float
        ``L1..L3`` (m) and ``hip.phi``, ``knee.phi``, ``ankle.phi`` (rad).
    """
    return {**dict(zip(LENGTHS, leg.lengths)), **dict(zip(INITIAL_ANGLES, leg.q0))}
