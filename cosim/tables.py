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

import math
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


# -- the defaults of a run ----------------------------------------------------------------------

#: The communication step of every run unless one is given, s: the closed law's gain is designed for it
#: (ClosedDefaults.gain), and the Modelica classes' experiment(Interval) is it.
STEP = 1e-3


@dataclass(frozen=True)
class StrokeDefaults:
    """The study's forward stroke (the ``stroke`` scenario, the trajectory FMU, the stroke SSP).

    Attributes
    ----------
    length : float
        Stroke length along the direction of travel, m.
    speed : float
        Foot speed along it, m/s.
    """

    length: float = 0.04
    speed: float = 0.02


@dataclass(frozen=True)
class WalkDefaults:
    """A walk's command unless one is given (``walk``, ``payload``, the gait FMU, the tripod SSP).

    Attributes
    ----------
    speed : float
        Body speed, m/s.
    step_height : float
        Swing foot lift, m.
    lift_fraction : float
        Fraction of each swing, at either end, in which the foot moves only vertically.
    stride : float
        Foot travel relative to the body per stance, m (sets the cycle time).
    cycles : float
        Gait cycles walked.
    """

    speed: float = 0.03
    step_height: float = 0.03
    lift_fraction: float = 0.1
    stride: float = 0.04
    cycles: float = 3.0


STROKE = StrokeDefaults()
WALK = WalkDefaults()

#: The leg's DH twists alpha_1..alpha_3, rad (the study's Table 1): the hip's axis is perpendicular to the knee's
#: and ankle's, which are parallel. cosim.leg.kinematics.dh_table, the Modelica templates and the URDF read them.
DH_ALPHA = (-math.pi / 2, 0.0, 0.0)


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
    step: float = STEP
    speed_limit: float = 5.0
    sigma_0: float = 0.01
    lambda_max: float = 0.005


@dataclass(frozen=True)
class OpenDefaults:
    """Defaults of the open law (cosim.control.open_loop): ``singular_tol``, dimensionless."""

    singular_tol: float = 1e-3


CLOSED = ClosedDefaults()
OPEN = OpenDefaults()


#: Diagnostics per call of every law (the columns of the loops' D arrays).
N_DIAG = 5
#: Floats of state per law and leg in the loops.
LAW_STATE = 1


@dataclass(frozen=True)
class NativeLaw:
    """A controller law with a compiled version: everything the C loops and ``make generate`` need of it.

    The C side of a law is one function of :data:`LAW_SIGNATURE`, ``cosim_law_<name>`` in
    ``cosim/engine/native/controllers.c``; ``make generate`` writes its kind
    (``COSIM_LAW_<NAME>``, its index in :data:`LAWS`), its parameter layout and the dispatch table the
    loops call it through (``cosim_layout.h``, ``cosim_layout.c``). The Python side is the controller of
    ``cosim.control`` whose ``law`` is ``name`` (its ``native_params()`` gives the vector).

    Attributes
    ----------
    name : str
        The ``--controller`` name, and the C names' stem.
    layout : Layout
        Its parameter vector; it starts with the leg's lengths (:data:`LENGTHS_FIELD`), from which the
        robot loop computes the feet.
    diagnostics : tuple of str
        What it writes per call beside the command, in order: at most :data:`N_DIAG` values (the rest 0).
    state : int
        Floats it keeps from one call to the next (the open law's last sign of det J_v), at most
        :data:`LAW_STATE`, 0 before the first call.
    description : str
        One line, for the generated C.
    """

    name: str
    layout: Layout
    diagnostics: tuple
    state: int = 0
    description: str = ""

    def __post_init__(self):
        if not self.layout.fields or self.layout.fields[0] != LENGTHS_FIELD:
            raise ValueError(f"law {self.name!r}: its layout must start with the lengths field")
        if len(self.diagnostics) > N_DIAG or not 0 <= self.state <= LAW_STATE:
            raise ValueError(f"law {self.name!r}: at most {N_DIAG} diagnostics and {LAW_STATE} floats of state")


#: The compiled laws, in kind order (a law's C kind is its index here). One entry here, its layout, its
#: controller in cosim.control and its C function are a new law (docs/architecture.md, "Add a controller law").
LAWS = (
    NativeLaw("open", OPEN_LAYOUT, OPEN_DIAGNOSTICS, state=1,
        description="the study's open loop, qdot = J_v^-1 xdot_d; state: the last sign of det J_v"),
    NativeLaw("closed", CLOSED_LAYOUT, CLOSED_DIAGNOSTICS,
        description="resolved rate with feedback, damping and joint speed and angle limits"),
)

#: The C signature every law's function has (``cosim_law_<name>``); it returns nonzero to stop the run
#: (the open law at a singular configuration, with the normalised det J_v in diag[0]).
LAW_SIGNATURE = ("int {name}(const double q[3], const double x[3], const double x_d[3], const double xdot_d[3], "
                 "const double *params, double *state, double qdot[3], double diag[COSIM_N_DIAG])")


def law(name):
    """The :class:`NativeLaw` called ``name`` (KeyError naming the laws otherwise)."""
    for entry in LAWS:
        if entry.name == name:
            return entry
    raise KeyError(f"no compiled law {name!r}; the laws are {', '.join(entry.name for entry in LAWS)}")


# -- the compiled loops' interface: status codes, FMI functions, structs ---------------------------------

#: How a compiled loop ends (``COSIM_<NAME>``, the code its index): name and meaning.
LOOP_STATUSES = (
    ("ok", "every step done"),
    ("fmi_error", "an FMI call returned a status above fmi3Warning"),
    ("terminate", "fmi3DoStep asked to terminate the simulation"),
    ("non_finite", "an output read after a step is not finite"),
    ("singular", "a law stopped the run (the open law at a singular configuration)"),
    ("bad_plan", "a kind or size the loop does not know"),
)
#: Which FMI function failed (``FN_<NAME>`` codes, their index; 0 for none).
LOOP_FUNCTIONS = (None, "fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep")
#: The robot loop's fixed number of legs.
ROBOT_LEGS = 6


@dataclass(frozen=True)
class Member:
    """One member of a struct the compiled loops share with Python: its name, C type, count and meaning.

    ``ctype`` is one of :data:`MEMBER_TYPES` (the C type; ctypes mirrors it from the same word); a ``count``
    makes it an array of that many (0: a single value).
    """

    name: str
    ctype: str
    description: str = ""
    count: int = 0


#: The member types the structs use: C type by the word a Member names.
MEMBER_TYPES = {
    "instance": "fmi3Instance", "get": "fmi3GetFloat64TYPE *", "set": "fmi3SetFloat64TYPE *",
    "do_step": "fmi3DoStepTYPE *", "refs": "const fmi3ValueReference *", "int": "int64_t", "real": "double",
    "reals_in": "const double *", "reals": "double *", "ints_in": "const int64_t *",
}


@dataclass(frozen=True)
class Struct:
    """A C struct of the compiled loops (``typedef struct {...} <name>;`` in cosim_layout.h), member by member."""

    name: str
    description: str
    members: tuple


_FMU = (Member("instance", "instance", "the FMU instance (fmi3Instance)"),
        Member("get", "get", "its fmi3GetFloat64"), Member("set", "set", "its fmi3SetFloat64"),
        Member("do_step", "do_step", "its fmi3DoStep"))

#: The structs, in the order ``cosim_struct_layout`` numbers them (the library's layout is checked against
#: these at load: cosim.engine.compiled.load).
STRUCTS = (
    Struct("cosim_status", "How a compiled run ended", (
        Member("code", "int", "COSIM_* (LOOP_STATUSES)"),
        Member("instance", "int", "index of the instance concerned, -1 for none"),
        Member("k", "int", "communication point (robot loop: step) concerned"),
        Member("function", "int", "FN_* for COSIM_FMI_ERROR"),
        Member("fmi_status", "int", "the FMI status returned"),
        Member("value", "real", "singular: diag[0] of the law; terminate: last successful time, s; non-finite: the value"),
    )),
    Struct("cosim_instance", "One FMU instance of the leg loop (loop.c) with its law and its arrays; rows k = 0..n, "
                             "*_stride the distance between rows in doubles", _FMU + (
        Member("out_refs", "refs", "n_out outputs: 0..2 are q, 3..5 the foot x"),
        Member("in_refs", "refs", "3 commands, then n_sched scheduled inputs"),
        Member("n_out", "int"), Member("n_sched", "int"),
        Member("kind", "int", "the law, COSIM_LAW_*"),
        Member("params", "reals_in", "the law's parameter vector"),
        Member("p_des", "reals_in", "desired foot position, m"), Member("p_stride", "int"),
        Member("v_des", "reals_in", "desired foot velocity, m/s"), Member("v_stride", "int"),
        Member("S", "reals_in", "scheduled inputs over step k (NULL if n_sched = 0)"), Member("s_stride", "int"),
        Member("Y", "reals", "outputs at t_k"), Member("y_stride", "int"),
        Member("U", "reals", "commands computed at t_k, rad/s"), Member("u_stride", "int"),
        Member("D", "reals", "the law's diagnostics at t_k"), Member("d_stride", "int"),
        Member("state", "real", "the law's state, carried from call to call", count=LAW_STATE),
        Member("in_buffer", "reals", "3 + n_sched doubles of scratch"),
    )),
    Struct("cosim_robot", "One dynamic robot FMU instance with its six legs' law, its posture loop and its arrays "
                          "(robot_loop.c): steps j < n_settle stand on point 0, steps n_settle + k are the plan's "
                          "points k; 6 x n x 3 arrays are leg-major", _FMU + (
        Member("out_refs", "refs", "n_out outputs, read into a row of Y"),
        Member("cmd_refs", "refs", "18 joint speed commands, leg-major"),
        Member("n_out", "int"),
        Member("iq", "ints_in", "18: the columns of Y of leg i's q_1..q_3, leg-major"),
        Member("iz", "ints_in", "3: the columns of Y of the body's z, roll, pitch"),
        Member("kind", "int", "the legs' law, COSIM_LAW_*"),
        Member("params", "reals_in", "6 x the law's parameters (each leg's lengths its own)"),
        Member("posture", "reals_in", "POSTURE_N_PARAMS"),
        Member("n_settle", "int"), Member("n_points", "int"),
        Member("h", "real", "communication step, s"),
        Member("body_plan", "reals_in", "n_points x body_stride: planned z, roll, pitch first in a row"),
        Member("body_stride", "int"),
        Member("feet_body", "reals_in", "6 x n x 3: the planned feet, body frame"),
        Member("foot_plan", "reals_in", "6 x n x 3: the planned feet, leg frames"),
        Member("foot_velocity", "reals_in", "6 x n x 3: their velocities, m/s"),
        Member("Y", "reals", "n x n_out, written: outputs read at point k"),
        Member("U", "reals", "6 x n x 3, written: commands computed at k, rad/s"),
        Member("targets", "reals", "6 x n x 3, written: foot targets at k (shifted)"),
        Member("corrections", "reals", "n x 3, written: the posture corrections at k"),
        Member("D", "reals", "n x 6 x COSIM_N_DIAG, written: the laws' diagnostics"),
        Member("scratch", "reals", "n_out doubles: the outputs read while settling"),
        Member("t", "real", "the FMU's time, s, summed step by step as the Python loop does"),
        Member("integral", "real", "the posture loop's integrals", count=3),
        Member("correction", "real", "its corrections (height m, roll rad, pitch rad)", count=3),
        Member("state", "real", "each leg's law state", count=ROBOT_LEGS * LAW_STATE),
    )),
)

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
        fmi2=False, integrator=f"rk4:{STEP:g}"),
)


def fmu(name):
    """The :class:`FMU` called ``name`` (KeyError naming the known ones otherwise)."""
    for f in FMUS:
        if f.name == name:
            return f
    raise KeyError(f"no FMU {name!r} in cosim.tables.FMUS; known: {', '.join(f.name for f in FMUS)}")
