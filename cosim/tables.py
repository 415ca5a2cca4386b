"""The data shared across languages, declared once: parameter layouts, defaults, the FMUs.

Python reads these tables directly; ``make generate`` (``tools/generate.py``)
writes them into the other languages and the outputs are committed:

* the C header ``cosim/engine/native/cosim_layout.h`` (the controller laws'
  parameter vectors, as the compiled loop indexes them);
* the Modelica sources ``modelica/HexapodLeg/*.mo`` that carry defaults, from
  the templates in ``modelica/templates/`` (the laws' defaults, the servos',
  the bodies'; the leg's lengths and angles come from
  :data:`cosim.leg.description.STUDY_LEG`, the robot's from its robot file);
* ``fmus/fmus.mk``, the FMU list as make variables.

``tests/test_generate.py`` regenerates them and fails on any difference. The
SSP builder (:mod:`cosim.exchange.ssp`) reads the closed law's defaults from
here. This module is the lowest layer: it imports nothing of cosim.

Units are SI: m, rad, s, kg, N m.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Field:
    """One entry of a parameter vector.

    Attributes
    ----------
    name : str
        The Python name (a field of the law's parameter class); the C name is
        ``<PREFIX>_<NAME>`` in capitals.
    size : int
        How many floats it takes in the vector.
    unit : str
        SI unit of every value.
    description : str
        What it is (one line).
    elements : tuple of str
        C names of the single values, when the C code reads them one by one
        (e.g. ``L1``, ``L2``, ``L3``); empty otherwise.
    """

    name: str
    size: int
    unit: str
    description: str
    elements: tuple = ()


@dataclass(frozen=True)
class Layout:
    """A law's parameter vector: its fields in order, and the C prefix of their names."""

    prefix: str
    fields: tuple

    @property
    def size(self):
        """Length of the vector (floats)."""
        return sum(f.size for f in self.fields)

    def offsets(self):
        """Field name -> index of its first value in the vector."""
        out, k = {}, 0
        for f in self.fields:
            out[f.name] = k
            k += f.size
        return out

    def pack(self, **values):
        """The vector (list of floats) of ``values``: field name -> a number or ``size`` numbers.

        A single number given for a field of size > 1 is repeated. Raises
        ValueError naming the field on a missing field, an unknown one or a
        wrong count.
        """
        unknown = sorted(set(values) - {f.name for f in self.fields})
        if unknown:
            raise ValueError(f"unknown {self.prefix.lower()} parameter(s) {', '.join(unknown)}")
        out = []
        for f in self.fields:
            if f.name not in values:
                raise ValueError(f"the {self.prefix.lower()} parameter {f.name} ({f.unit}) is missing")
            v = values[f.name]
            try:
                items = [float(x) for x in v]
            except TypeError:  # one number (a float, or a 0-d array): repeated
                items = [float(v)] * f.size
            if len(items) != f.size:
                raise ValueError(f"the {self.prefix.lower()} parameter {f.name} needs {f.size} value(s) "
                                 f"in {f.unit}, got {len(items)}")
            out.extend(items)
        return out


# -- the controller laws ------------------------------------------------------------------------

LENGTHS_FIELD = Field("lengths", 3, "m", "link lengths L1, L2, L3 (DH a_1..a_3); must be the FMU's",
                      ("L1", "L2", "L3"))

#: The closed law's parameter vector (cosim.control.resolved_rate.ClosedParams.vector).
CLOSED_LAYOUT = Layout("CLOSED", (
    LENGTHS_FIELD,
    Field("gain", 3, "1/s", "task-space feedback gain K per foot axis x, y, z (base frame)"),
    Field("step", 1, "s", "communication step h of the angle-limit look-ahead"),
    Field("speed_limit", 3, "rad/s", "largest joint speed magnitude per joint"),
    Field("lower", 3, "rad", "lower joint angle limits, never crossed"),
    Field("upper", 3, "rad", "upper joint angle limits, never crossed"),
    Field("sigma_0", 1, "m/rad", "smallest singular value of J_v below which damping starts"),
    Field("lambda_max", 1, "m/rad", "damping at a singular configuration; below sigma_0"),
))

#: The open law's parameter vector (cosim.engine.compiled.open_params).
OPEN_LAYOUT = Layout("OPEN", (
    LENGTHS_FIELD,
    Field("singular_tol", 1, "1", "smallest admitted |det J_v| / (L2 L3 (L1 + L2 + L3))"),
))

#: The dynamic robot's posture loop (cosim.hexapod.posture.PostureLoop), for the compiled walk loop
#: (cosim/engine/native/robot_loop.c); its step is the walk's.
POSTURE_LAYOUT = Layout("POSTURE", (
    Field("kp", 1, "1", "proportional gain of the PI laws on height, roll and pitch"),
    Field("ki", 1, "1/s", "integral gain of the PI laws"),
    Field("on", 1, "1", "run the posture loop (1) or track the planned feet unshifted (0)"),
))

#: The closed law's diagnostics per call, in order (the columns the compiled loop writes).
CLOSED_DIAGNOSTICS = ("sigma_min", "damping", "speed_scale", "limit_blocked", "velocity_deficit")
#: The open law's diagnostics: the normalised det J_v, then (0, 1, 0, 0) in the closed law's places.
OPEN_DIAGNOSTICS = ("normalised_det", "damping", "speed_scale", "limit_blocked", "velocity_deficit")


@dataclass(frozen=True)
class ClosedDefaults:
    """Defaults of the closed law (cosim.control.resolved_rate), beside the leg's lengths and limits.

    Attributes
    ----------
    gain : float
        Task-space feedback gain K, 1/s: designed by
        :func:`cosim.design.gain.design_gain` for the default 1 ms step (a test
        checks that the design reproduces it), loop crossover 4 Hz, phase
        margin >= 60 deg.
    step : float
        Communication step, s.
    speed_limit : float
        Joint speed limit of the servos, rad/s, the same for the three joints:
        5 rad/s = 286 deg/s, a hobby servo's no-load speed (0.2 s per 60 deg)
        with a margin.
    sigma_0 : float
        Damping threshold on the smallest singular value of J_v, m/rad.
    lambda_max : float
        Damping at a singular configuration, m/rad.
    """

    gain: float = 25.0
    step: float = 1e-3
    speed_limit: float = 5.0
    sigma_0: float = 0.01
    lambda_max: float = 0.005


@dataclass(frozen=True)
class OpenDefaults:
    """Defaults of the open law (cosim.control.open_loop): ``singular_tol``, dimensionless."""

    singular_tol: float = 1e-3


CLOSED = ClosedDefaults()
OPEN = OpenDefaults()

#: The closed controller FMU's parameter names of the law's scalar defaults (Python name -> Modelica name).
CLOSED_FMU_PARAMETERS = {"gain": "K", "sigma_0": "sigma_0", "lambda_max": "lambda_max", "speed_limit": "speed_limit"}


# -- the dynamic leg's servos and bodies ---------------------------------------------------------

#: Joint names, in joint order.
JOINTS = ("hip", "knee", "ankle")


@dataclass(frozen=True)
class Default:
    """A default of the dynamic leg, one value per joint or link (index 0..2).

    Attributes
    ----------
    name : str
        The Modelica parameter's stem: the parameters are ``<name>_1..3``.
    quantity : str
        Its type in ``modelica/HexapodLeg/Types.mo`` (which fixes the unit, :data:`UNITS`).
    values : tuple of 3 floats
        SI, per joint or link.
    descriptions : tuple of 3 str
        The Modelica descriptions, per joint or link.
    """

    name: str
    quantity: str
    values: tuple
    descriptions: tuple

    @property
    def unit(self):
        """The SI unit, from :data:`UNITS`."""
        return UNITS[self.quantity]


#: The unit of each quantity of Types.mo that the tables use (a test reads Types.mo against it).
UNITS = {
    "Length": "m", "Position": "m", "Mass": "kg", "Inertia": "kg.m2", "LinearDensity": "kg/m",
    "InertiaPerLength": "kg.m", "Acceleration": "m/s2", "Torque": "N.m", "RotationalDampingConstant": "N.m.s/rad",
    "RotationalSpringConstant": "N.m/rad", "Time": "s", "Ratio": "1", "AngularVelocity": "rad/s",
}


def _per_joint(name, quantity, value, text):
    return Default(name, quantity, (value,) * 3, tuple(text.format(joint=j) for j in JOINTS))


#: The servo defaults of HexapodLeg.LegDynamic: a hobby servo of 11 kgf.cm at 6 V on every joint.
SERVO = (
    _per_joint("tau_stall", "Torque", 1.08, "Stall torque of the {joint} servo (11 kgf.cm at 6 V)"),
    _per_joint("Kp", "RotationalDampingConstant", 0.5, "Proportional gain of the {joint} speed loop"),
    _per_joint("Ki", "RotationalSpringConstant", 40.0, "Integral gain of the {joint} speed loop"),
    _per_joint("Taw", "Time", 0.02, "Anti-windup tracking time constant of the {joint} servo"),
    _per_joint("b", "RotationalDampingConstant", 0.144,
               "Viscous friction of the {joint} joint (stall torque / no-load speed 7.48 rad/s)"),
    _per_joint("J_rotor", "Inertia", 5e-8, "Rotor inertia of the {joint} servo motor, at the motor shaft"),
    _per_joint("N", "Ratio", 170.0, "Gear ratio of the {joint} servo, motor speed over joint speed"),
)

#: Gravitational acceleration, m/s2, along -z of the leg's base frame.
GRAVITY = 9.80665


@dataclass(frozen=True)
class ContactDefaults:
    """Defaults of the foot-ground contact of the dynamic robot (HexapodLeg.RobotDynamic).

    Attributes
    ----------
    stiffness : float
        Normal stiffness per foot, N/m: the robot's 19 N on three feet sink
        about 1.3 mm, a rubber foot on a hard floor.
    damping : float
        Normal damping per foot, N s/m: with six feet about 0.3 of the
        critical damping of the standing robot's bounce.
    mu : float
        Coulomb friction coefficient, rubber on wood or concrete.
    v_eps : float
        Friction: the creep speed of a stuck foot, m/s, per unit of its
        tangential load over mu f_n (the slow limit of the friction is
        mu f_n v_t / v_eps, velocity-regularised Coulomb friction).
    slip_time : float
        Friction: the time in which a sliding foot's tangential contact
        spring (the normal stiffness and damping, anchored where the foot
        last stuck) is drawn back onto the Coulomb cone, s; a lifted foot's
        spring is released in the same time. Coulomb friction regularised
        by displacement: a stuck foot does not creep.
    """

    stiffness: float = 5000.0
    damping: float = 50.0
    mu: float = 0.8
    v_eps: float = 1e-3
    slip_time: float = 0.002


CONTACT = ContactDefaults()


def _per_link(name, quantity, values, text, parts=("", "", "")):
    return Default(name, quantity, tuple(float(v) for v in values),
                   tuple(text.format(i=i, part=p) for i, p in zip((1, 2, 3), parts)))


_INERTIA = "Inertia of link {i}'s end body about its own centre of mass, {part}, joint-frame axes"
_RC_END = ("Centre of mass of link {i}'s end body relative to the far end (DH frame {i} origin), {part}, "
           "link {i}'s joint-frame axes")
_PRODUCT = "product {} (tensor element)"

#: The body defaults of HexapodLeg.LegDynamic, per link: a tube (mass per length, spin inertia per
#: length) and an end body at the far end (the next servo, or the foot); see LegDynamic's Documentation.
BODY = (
    _per_link("rho", "LinearDensity", (0.4, 0.3, 0.3),
              "Mass per length of link {i}'s {part}: a uniform slender rod from the joint axis (x = 0) to the far "
              "end (x = L{i})",
              ("coxa bracket (20 g over L1 = 50 mm)", "femur brackets (30 g over L2 = 100 mm)",
               "tibia (30 g over L3 = 100 mm)")),
    _per_link("j_tube", "InertiaPerLength", (0.0, 0.0, 1e-5),
              "Moment of inertia of link {i}'s tube about its own axis (x), per metre of its length"),
    _per_link("m_end", "Mass", (0.055, 0.055, 0.005), "Mass of the end body of link {i}: {part} (fixed, does not scale)",
              ("the knee servo, which drives the knee at the link's far end",
               "the ankle servo, which drives the ankle at the link's far end", "the rubber foot at the tip")),
    _per_link("rc_end_{i}_x", "Position", (-0.01, -0.01, 0.0), _RC_END, ("x",) * 3),
    _per_link("rc_end_{i}_y", "Position", (0.0, 0.0, 0.0), _RC_END, ("y",) * 3),
    _per_link("rc_end_{i}_z", "Position", (0.0, 0.0, 0.0), _RC_END, ("z",) * 3),
    _per_link("I_end_{i}_xx", "Inertia", (1.0214e-5, 1.0214e-5, 0.0), _INERTIA, ("xx",) * 3),
    _per_link("I_end_{i}_yy", "Inertia", (9.371e-6, 1.6027e-5, 0.0), _INERTIA, ("yy",) * 3),
    _per_link("I_end_{i}_zz", "Inertia", (1.6027e-5, 9.371e-6, 0.0), _INERTIA, ("zz",) * 3),
    _per_link("I_end_{i}_xy", "Inertia", (0.0, 0.0, 0.0), _INERTIA, (_PRODUCT.format("xy"),) * 3),
    _per_link("I_end_{i}_xz", "Inertia", (0.0, 0.0, 0.0), _INERTIA, (_PRODUCT.format("xz"),) * 3),
    _per_link("I_end_{i}_yz", "Inertia", (0.0, 0.0, 0.0), _INERTIA, (_PRODUCT.format("yz"),) * 3),
)


def parameter_name(default, i):
    """The Modelica name of ``default`` for joint or link ``i`` (1..3): ``<name>_i``, or its ``{i}`` filled in."""
    return default.name.format(i=i) if "{i}" in default.name else f"{default.name}_{i}"


# -- the FMUs ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class FMU:
    """One FMU that ``make fmu`` builds: ``fmus/<name>.fmu`` (FMI 3.0) and ``fmus/fmi2/<name>.fmu`` (FMI 2.0).

    ``fmi2`` False: rumoca cannot emit the model as FMI 2.0 (docs/exchange.md says why).
    ``integrator``: its Co-Simulation step's integrator (fmus/build_fmu.py ``--integrator``): ``"rk45"``,
    rumoca's adaptive Dormand-Prince, or ``"rk4:H"``, fixed-step RK4 of at most H s.
    """

    name: str
    model: str
    description: str
    fmi2: bool = True
    integrator: str = "rk45"

    @property
    def path(self):
        """Its path relative to the project root."""
        return f"fmus/{self.name}.fmu"

    @property
    def path2(self):
        """The path of its FMI 2.0 build relative to the project root (None when there is none)."""
        return f"fmus/fmi2/{self.name}.fmu" if self.fmi2 else None


#: Every FMU of the project, in the order of modelica/HexapodLeg/package.order.
FMUS = (
    FMU("HexapodLeg", "HexapodLeg.Leg", "the kinematic leg: joint speed commands in, joint angles and foot out"),
    FMU("HexapodLegController", "HexapodLeg.Controller", "the study's open-loop inverse-Jacobian controller"),
    FMU("HexapodLegStrokeTrajectory", "HexapodLeg.StrokeTrajectory", "the study's forward stroke: the desired foot path"),
    FMU("HexapodLegDynamic", "HexapodLeg.LegDynamic",
        "the dynamic leg: rigid bodies under gravity driven by torque-limited servos, with foot forces in"),
    FMU("HexapodLegGait", "HexapodLeg.Gait", "the hexapod's walk plan: six legs' foot targets as functions of time"),
    FMU("HexapodLegClosedController", "HexapodLeg.ClosedController",
        "the closed-loop resolved-rate controller (damped, speed-limited)"),
    # FMI 3 only: the FMI 2 build would double the longest compile of the list (about a minute) for no importer
    # that needs it. Fixed-step RK4, one step per 1 ms communication step: the contact's friction is a spring
    # (no stiff damper), so 1 ms is stable and within 1.2 % of rk45's torques over a tripod walk, at about
    # half its time (the figures: docs/hexapod.md, the bound: tests/test_robot_dynamic.py).
    FMU("HexapodRobotDynamic", "HexapodLeg.RobotDynamic",
        "the whole hexapod with its own physics: free body, six dynamic legs, foot-ground contact with friction",
        fmi2=False, integrator="rk4:0.001"),
)


def fmu(name):
    """The :class:`FMU` called ``name`` (KeyError naming the known ones otherwise)."""
    for f in FMUS:
        if f.name == name:
            return f
    raise KeyError(f"no FMU {name!r} in cosim.tables.FMUS; known: {', '.join(f.name for f in FMUS)}")
