"""Typed run specs: one frozen dataclass per command that runs something, every option defined once.

A spec is what a run needs, checked when it is made: :class:`SimulateSpec`
(``python -m cosim simulate``), :class:`WalkSpec`, :class:`PayloadSpec`,
:class:`DesignSpec`, :class:`KinematicsSpec`, :class:`ReportSpec`,
:class:`SspSpec` and :class:`UrdfSpec`. Each field is made by :func:`option`,
which keeps its help text, unit and check in the field's metadata (an
:class:`Option`); the command line (:mod:`cosim.app.cli`) and the sweep files
(:mod:`cosim.sweep.spec`) are built from these fields, so an option's
default, unit, help and check are written here and nowhere else.

Fields are SI (m, m/s, rad, s, kg). Where a person types another unit (mm,
mm/s, deg), the field's :class:`Option` says which (``user_unit``) and the
factor to SI (``scale``: SI = typed * scale); :func:`from_user` converts what
was typed, and error messages quote values in the typed unit. Output-only
options (``--out``, ``--no-plot``, ...) are no part of a spec: they change
what is written, not what is computed.

Errors name the field (``speed must be a positive number of mm/s, got -1``):
a :class:`SpecError` carries the message with the field names as
placeholders, so the command line can say ``--speed`` instead.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import numbers
from dataclasses import dataclass
from typing import Any, ClassVar

from cosim import tables
from cosim.engine import limits
from cosim.errors import ConfigError, did_you_mean
from cosim.tables import CONTACT
from cosim.units import M_PER_MM

#: The steepest ground a dynamic walk takes, deg.
MAX_SLOPE_DEG = 45.0
#: How the body moves in a walk: as planned, or by its own physics (the dynamic robot FMU).
BODIES = ("planned", "dynamic")
#: The walk options that only the dynamic robot uses.
_DYNAMIC_ONLY = ("mu", "slope", "contact_stiffness", "payload_kg", "payload_at", "posture", "slopes")
_CONTACT = CONTACT
#: rad per degree.
DEG = math.pi / 180.0

#: Longest link length a spec takes, m: a larger number is almost surely in mm.
MAX_LENGTH_M = 10.0


class SpecError(ConfigError):
    """A field of a spec has a value it cannot take.

    Parameters
    ----------
    template : str
        The message, each field it names written ``{field_name}``.
    fields : tuple of str
        The fields named in ``template``.
    """

    def __init__(self, template, fields):
        self.template = template
        self.fields = tuple(fields)
        super().__init__(self.named(str))

    def named(self, label):
        """The message with every field written as ``label(field_name)`` (e.g. ``--speed`` on the command line)."""
        text = self.template
        for name in self.fields:
            text = text.replace("{" + name + "}", label(name))
        return text


@dataclass(frozen=True)
class Option:
    """What a spec field is, for the people and files that set it.

    Attributes
    ----------
    help : str or callable () -> str
        One line for ``--help``. ``{default}`` in it becomes the default (in
        the typed unit); a text that does not mention its default gets
        ``(default X)`` appended, unless the default is None. A callable is
        called each time the help is made (for choices read from a registry).
    type : type
        float, int or str (of each value, for a multi-value field).
    unit : str
        The field's (SI) unit, "" for none.
    user_unit : str or None
        The unit a person types, when not ``unit``.
    scale : float
        SI value = typed value * scale.
    names : tuple of str
        For a field of several values: the name of each (``L1 L2 L3``); a
        sweep varies one of them by its name.
    many : bool
        A field of one or more values, as many as given (a tuple; ``choices`` and ``check`` apply to each).
    choices : tuple or callable () -> iterable of str, optional
        The values allowed (a callable reads them from their registry).
    check : callable (typed value, Option) -> str or None, optional
        The problem with a value, in the typed unit, as a message with the
        field written ``{name}``; None if the value is fine.
    file : bool
        The field names an input file (a sweep sends its bytes to the workers).
    positional : bool
        On the command line, an argument without a flag.
    metavar : str, optional
        The value's name in ``--help`` (for a single value).
    aliases : tuple of str
        More command-line flags for the field, beside ``--field-name`` (:func:`flag`).
    switches : tuple of (str, typed value)
        Command-line flags that take no value and set the field to the value given.
    """

    help: Any
    type: type = float
    unit: str = ""
    user_unit: str | None = None
    scale: float = 1.0
    names: tuple = ()
    many: bool = False
    choices: Any = None
    check: Any = None
    file: bool = False
    positional: bool = False
    metavar: str | None = None
    aliases: tuple = ()
    switches: tuple = ()

    @property
    def typed_unit(self):
        """The unit a person types."""
        return self.user_unit or self.unit

    def to_si(self, value):
        """A typed value (a number, or a list of them) in SI; anything else unchanged, for the spec to reject."""
        if self.scale == 1.0:
            return value
        if isinstance(value, (list, tuple)):
            return type(value)(self.to_si(v) for v in value)
        if isinstance(value, numbers.Real) and not isinstance(value, bool):
            return value * self.scale
        return value

    def to_user(self, value):
        """An SI value (or tuple of them) in the typed unit."""
        if self.scale == 1.0 or value is None:
            return value
        if isinstance(value, tuple):
            return tuple(v / self.scale for v in value)
        return value / self.scale

    def allowed(self):
        """The values allowed (a tuple), or None for any."""
        if self.choices is None:
            return None
        return tuple(self.choices() if callable(self.choices) else self.choices)


def option(default=dataclasses.MISSING, help="", **meta):
    """A spec field: ``default`` (SI; omit it for a field one must give) and its :class:`Option` ``help``, ``**meta``."""
    return dataclasses.field(default=default, metadata={"option": Option(help=help, **meta)})


def options(spec_class):
    """The fields of ``spec_class`` (a class or an instance), in order: list of (dataclasses.Field, Option)."""
    return [(f, f.metadata["option"]) for f in dataclasses.fields(spec_class) if "option" in f.metadata]


def help_text(f, o):
    """The help line of field ``f`` (see :attr:`Option.help`)."""
    if callable(o.help):
        return o.help()
    default = f.default
    if default is dataclasses.MISSING or default is None:
        return o.help
    shown = format_value(o.to_user(default))
    if "{default}" in o.help:
        return o.help.replace("{default}", shown)
    if "default" in o.help:
        return o.help
    return f"{o.help} (default {shown})"


def format_value(v):
    """A typed value as a person reads it: ``20``, ``0.001``, ``0 0 0``, ``tripod``."""
    if isinstance(v, tuple):
        return " ".join(format_value(x) for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


# -- checks: (typed value, Option) -> message with {name}, or None ------------------------------------

def positive(v, o):
    """More than 0."""
    return None if v > 0 else f"{{name}} must be a positive number of {o.typed_unit}, got {v:g}"


def at_least_zero(v, o):
    """0 or more."""
    return None if v >= 0 else f"{{name}} must be >= 0 {o.typed_unit}, got {v:g}"


def below_half(v, o):
    """In [0, 0.5): a fraction of something at each of its two ends."""
    return None if 0 <= v < 0.5 else f"{{name}} must be in [0, 0.5), got {v:g}"


def at_least_one(v, o):
    """1 or more."""
    return None if v >= 1 else f"{{name}} must be a whole number >= 1, got {v}"


def link_lengths(v, o):
    """Three positive lengths in m, none over :data:`MAX_LENGTH_M` (a number in mm, most likely)."""
    for x in v:
        if x > MAX_LENGTH_M:
            return (f"{{name}}: link length {x:g} m is over {MAX_LENGTH_M:g} m: lengths are in m "
                    f"(the study's leg is {_study_lengths()})")
    if not all(x > 0 for x in v):
        return f"{{name}}: link lengths must be three positive finite numbers in m, got {list(v)}"
    return None


def angles_within(limit_deg, what, bound, fix):
    """A check that each angle (typed in deg) is within +-``limit_deg``.

    Its message: "{name}: ``what`` of X deg is beyond ``bound``; ``fix``".
    """
    def check(v, o):
        for x in v:
            if not abs(x) <= limit_deg:
                return f"{{name}}: {what} of {x:g} deg is beyond {bound}; {fix}"
        return None
    return check


#: Joint angles within a whole turn: no joint turns further, and a value beyond is a slip.
within_a_turn = angles_within(360.0, "an angle", "a whole turn", "give joint angles in deg within +-360")


def within_a_turn_rad(v, o):
    """Joint angles typed in rad within a whole turn (2 pi): a larger one was meant in degrees."""
    for x in v:
        if not abs(x) <= 2 * math.pi:
            return (f"{{name}}: an angle of {x:g} rad is beyond a whole turn (2 pi = 6.283 rad): the angles are in "
                    "rad; add --deg if they are in degrees")
    return None


#: Each inclination within +-:data:`MAX_SLOPE_DEG`.
within_slope = angles_within(MAX_SLOPE_DEG, "a slope", f"{MAX_SLOPE_DEG:g} deg", "give each inclination within that")


def below_half_turn(v, o):
    """In [0, 180) deg."""
    return None if 0 <= v < 180 else f"{{name}} must be between 0 and 180 deg, got {v:g}"


# -- the base class ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Spec:
    """Base of the specs: checks and normalises every field when made (lists become tuples, ints floats)."""

    #: The ``python -m cosim`` command this spec runs.
    COMMAND: ClassVar[str] = ""

    def __post_init__(self):
        for f, o in options(self):
            object.__setattr__(self, f.name, _checked(f, o, getattr(self, f.name)))
        self.check()

    def check(self):
        """Checks across fields (a subclass's); raise :class:`SpecError`."""

    def replace(self, **changes):
        """A copy with some fields changed (SI), checked again."""
        return dataclasses.replace(self, **changes)

    def files(self):
        """The input files the spec names: dict of field name to path (fields set only)."""
        return {f.name: getattr(self, f.name) for f, o in options(self) if o.file and getattr(self, f.name) is not None}


def _checked(f, o, value):
    name = f.name
    if value is None:
        if f.default is None:
            return None
        raise SpecError(f"{{{name}}} needs a value", (name,))
    if o.names:
        if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != len(o.names):
            raise SpecError(f"{{{name}}} takes {len(o.names)} values ({' '.join(o.names)}), got {value!r}", (name,))
        value = tuple(_scalar(name, o, v) for v in value)
    elif o.many:
        if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) < 1:
            raise SpecError(f"{{{name}}} takes one or more values, got {value!r}", (name,))
        value = tuple(_scalar(name, o, v) for v in value)
    else:
        value = _scalar(name, o, value)
    allowed = o.allowed()
    for v in value if o.many else (value,):
        if allowed is not None and v not in allowed:
            raise SpecError(f"{{{name}}}: invalid choice: {v!r} (choose from {', '.join(map(repr, allowed))})",
                            (name,))
    if o.check is not None:
        problem = o.check(o.to_user(value), o)
        if problem is not None:
            raise SpecError(problem.replace("{name}", "{" + name + "}"), (name,))
    return value


def _scalar(name, o, v):
    if o.type is float:
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise SpecError(f"{{{name}}} must be a number, got {v!r}", (name,))
        if not math.isfinite(v):
            raise SpecError(f"{{{name}}} must be finite, got {v!r}", (name,))
        return float(v)
    if o.type is int:
        if isinstance(v, bool) or not isinstance(v, numbers.Integral):
            raise SpecError(f"{{{name}}} must be a whole number, got {v!r}", (name,))
        return int(v)
    if o.type is str:
        if not isinstance(v, str):
            raise SpecError(f"{{{name}}} must be text, got {v!r}", (name,))
        return v
    raise TypeError(f"spec field {name}: no rule for type {o.type!r}")


# -- specs from what people type, and back ----------------------------------------------------------------

def from_user(spec_class, values):
    """The spec ``spec_class`` of ``values``: field name -> value as typed (user units); others default.

    The one conversion from what the command line parsed, or a sweep file
    holds, to a spec.

    Raises
    ------
    SpecError
        For a value the field cannot take, or a name that is no field.
    """
    by_name = {f.name: o for f, o in options(spec_class)}
    unknown = [k for k in values if k not in by_name]
    if unknown:
        raise SpecError(f"{{{unknown[0]}}} is not an option of {spec_class.COMMAND}", (unknown[0],))
    return spec_class(**{k: by_name[k].to_si(v) for k, v in values.items()})


def to_user(spec):
    """The spec's fields in the units people type: dict of field name to value."""
    return {f.name: o.to_user(getattr(spec, f.name)) for f, o in options(spec)}


def flag(name):
    """The command-line flag of field ``name``: ``--swing-time`` for ``swing_time``."""
    return "--" + name.replace("_", "-")


def command_line(spec_class, values):
    """The ``python -m cosim`` arguments that give ``values`` (field name -> typed value), in field order."""
    argv = [spec_class.COMMAND]
    for f, o in options(spec_class):
        if f.name not in values:
            continue
        v = values[f.name]
        words = [_word(x) for x in (v if isinstance(v, (list, tuple)) else [v])]
        argv += words if o.positional else [flag(f.name), *words]
    return argv


def _word(x):
    # repr of a float round-trips exactly: the command line runs the very number given.
    return repr(float(x)) if isinstance(x, float) else str(x)


def spec_key(spec, file_sha256, start_values=None):
    """A hex digest identifying a run: its command, fields (SI) and start values, input files by SHA-256.

    Parameters
    ----------
    spec : Spec
    file_sha256 : dict of str to str
        SHA-256 per input file path.
    start_values : dict of str to float, optional
    """
    fields = {}
    used = spec.files()
    for f, o in options(spec):
        v = getattr(spec, f.name)
        if o.file and v is not None:
            v = f"sha256:{file_sha256[v]}" if f.name in used else None  # a file this run does not read
        fields[f.name] = list(v) if isinstance(v, tuple) else v
    text = json.dumps({"command": spec.COMMAND, "fields": fields,
                       "start_values": sorted((start_values or {}).items())}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


# -- registries the choices come from -------------------------------------------------------------------------

def _scenarios():
    from cosim.leg.trajectory import SCENARIOS

    return SCENARIOS


def _controllers():
    from cosim.control import CONTROLLERS

    return CONTROLLERS


def _engines():
    from cosim.engine.master import ENGINES

    return ENGINES


def _ssp_engines():
    from cosim.exchange.engines import SSP_ENGINES

    return SSP_ENGINES


def _gaits():
    from cosim.hexapod.gait import GAITS

    return GAITS


def _described(registry, default):
    """``name (default): what; other: what`` of a registry of entries with a ``description``."""
    return "; ".join(f"{name}{' (default)' if name == default else ''}: {entry.description}"
                     for name, entry in registry().items())


def _slope_directions():
    from cosim.hexapod.payload import SLOPE_DIRECTIONS

    return SLOPE_DIRECTIONS


def _gait_help():
    names = [f"{n} (default)" if n == "tripod" else n for n in _gaits()]
    return f"{', '.join(names)}, or a gait of the robot file"


# -- the specs ----------------------------------------------------------------------------------------------

def _step():
    return option(tables.STEP, "communication step in s", unit="s", check=positive)


def _workers(what):
    return option(0, f"processes that run {what} at once, each on a core (0, the default: one per core; the "
                     "answers are those of one after the other)", type=int, check=at_least_zero)


def _max_steps():
    return option(limits.DEFAULT_MAX_STEPS, "most communication steps a run may take: a larger one (a speed typed in "
                                            "m/s, a step in ms) is refused before it starts, naming the likely cause",
                  type=int, check=at_least_one)


def _max_output():
    return option(limits.DEFAULT_MAX_OUTPUT_BYTES, "largest results table a run may write, MB (estimated before it "
                                                   "starts)", unit="B", user_unit="MB", scale=1e6, check=positive)


def _study_lengths():
    """The study's link lengths as typed, m: ``0.05 0.1 0.1`` (cosim.leg.description.STUDY_LEG)."""
    from cosim.leg.description import STUDY_LEG

    return format_value(tuple(STUDY_LEG.lengths))


_LENGTHS_HELP = f"link lengths in m (default: the FMU's, {_study_lengths()})"


def _lengths(help=_LENGTHS_HELP):
    return option(None, help, unit="m", names=("L1", "L2", "L3"), check=link_lengths)


def _engine():
    return option("compiled", "compiled (default): the loop in C, calling the FMU's own functions; python: the "
                              "reference loop (the same laws; a one-line note says when compiled cannot run)",
                  type=str, choices=_engines)


@dataclass(frozen=True)
class SimulateSpec(Spec):
    """One leg along a foot path (``python -m cosim simulate``)."""

    COMMAND: ClassVar[str] = "simulate"

    fmu: str = option(tables.fmu("HexapodLeg").path, "FMI 3.0 (or 2.0: fmus/fmi2/) Co-Simulation FMU", type=str, file=True)
    scenario: str = option("stroke", lambda: _described(_scenarios, None), type=str, choices=_scenarios)
    trajectory: str | None = option(None, "waypoints in a TOML file (overrides --scenario)", type=str, file=True,
                                    metavar="FILE")
    step: float = _step()
    duration: float | None = option(None, "simulated time in s (default: the path's own)", unit="s", check=positive)
    speed: float = option(tables.STROKE.speed, "foot speed on straight strokes, mm/s", unit="m/s", user_unit="mm/s",
                          scale=M_PER_MM, check=positive)
    stroke: float = option(tables.STROKE.length, "stroke length, mm", unit="m", user_unit="mm", scale=M_PER_MM, check=positive)
    lift: float = option(20 * M_PER_MM, "swing lift height for 'step', mm", unit="m", user_unit="mm", scale=M_PER_MM,
                         check=at_least_zero)
    swing_time: float = option(1.0, "swing duration for 'step', s", unit="s", check=positive)
    cycles: int = option(1, "number of step cycles for 'step'", type=int, check=at_least_one)
    q0: tuple | None = option(None, "initial joint angles in degrees (default: the FMU's, 90 50 90)", unit="rad",
                              user_unit="deg", scale=DEG, names=("Q1", "Q2", "Q3"), check=within_a_turn)
    lengths: tuple | None = _lengths()
    controller: str = option("closed", lambda: _described(_controllers, "closed"), type=str, choices=_controllers)
    engine: str = _engine()
    max_steps: int = _max_steps()
    max_output: float = _max_output()


@dataclass(frozen=True)
class _WalkOptions(Spec):
    """The options of a walk, shared by :class:`WalkSpec` and :class:`PayloadSpec` (one definition)."""

    #: Stride when neither ``stride`` nor ``cycle_time`` is given, m.
    DEFAULT_STRIDE: ClassVar[float] = tables.WALK.stride
    #: Gait cycles when neither ``cycles`` nor ``distance`` is given (a subclass's own).
    DEFAULT_CYCLES: ClassVar[float] = tables.WALK.cycles

    robot: str | None = option(None, "robot file (TOML; default: the shipped cosim/hexapod/robots/default.toml)",
                               type=str, file=True, metavar="FILE")
    gait: str = option("tripod", _gait_help, type=str)
    lengths: tuple | None = _lengths("link lengths of all six legs in m (default: the robot file's)")
    speed: float = option(tables.WALK.speed, "body speed, mm/s", unit="m/s", user_unit="mm/s", scale=M_PER_MM,
                          check=at_least_zero)
    heading: float = option(0.0, "direction of travel in the body frame, deg (0 forward, 90 left; default {default})",
                            unit="rad", user_unit="deg", scale=DEG)
    yaw_rate: float = option(0.0, "turning rate, deg/s", unit="rad/s", user_unit="deg/s", scale=DEG)
    step_height: float = option(tables.WALK.step_height, "swing foot lift, mm", unit="m", user_unit="mm", scale=M_PER_MM,
                                check=at_least_zero)
    lift_fraction: float = option(tables.WALK.lift_fraction, "fraction of each swing, at either end, in which the "
                                                             "foot moves only vertically: lifts straight off, sets "
                                                             "straight down (0 to 0.5)", check=below_half)
    stride: float | None = option(None, f"foot travel relative to the body per stance, mm (default "
                                        f"{DEFAULT_STRIDE / M_PER_MM:g}; sets the cycle time)", unit="m", user_unit="mm",
                                  scale=M_PER_MM, check=positive)
    cycle_time: float | None = option(None, "gait cycle, s (instead of --stride)", unit="s", check=positive)
    body_height: float | None = option(None, "body above the ground, mm (default: the robot's standing height)",
                                       unit="m", user_unit="mm", scale=M_PER_MM, check=positive)
    foot_radius: float | None = option(None, "every neutral foot this far from its hip axis along the leg's rest "
                                             "direction, mm (default: the robot file's feet)", unit="m",
                                       user_unit="mm", scale=M_PER_MM, check=positive)
    roll: float = option(0.0, "body roll held during the walk, deg", unit="rad", user_unit="deg", scale=DEG)
    pitch: float = option(0.0, "body pitch held during the walk, deg", unit="rad", user_unit="deg", scale=DEG)
    yaw: float = option(0.0, "body yaw offset held during the walk, deg", unit="rad", user_unit="deg", scale=DEG)
    shift: tuple = option((0.0, 0.0, 0.0), "body shift held during the walk, mm (walking frame: x forward, y left, "
                                           "z up)", unit="m", user_unit="mm", scale=M_PER_MM, names=("X", "Y", "Z"))
    distance: float | None = option(None, "distance to walk, mm (instead of --cycles)", unit="m", user_unit="mm",
                                    scale=M_PER_MM, check=positive)
    step: float = _step()
    controller: str = option("closed", "each leg's controller", type=str, choices=_controllers)
    engine: str = _engine()
    # The dynamic robot (issue 19): the body moved by its own physics instead of the plan.
    body: str = option("planned", "planned (default): the body moves as planned and the stance feet share its weight "
                                  "quasi-statically; dynamic: the whole robot with its own physics (free body, foot "
                                  "contact with friction; --robot-fmu)", type=str, choices=BODIES)
    robot_fmu: str = option(tables.fmu("HexapodRobotDynamic").path, "the dynamic robot FMU, with --body dynamic", type=str,
                            file=True)
    mu: float = option(_CONTACT.mu, "foot-ground friction coefficient, with --body dynamic", check=at_least_zero)
    slope: tuple = option((0.0, 0.0), "ground inclination about the world x and y axes, deg (normal Rot_y(Y) Rot_x(X) "
                                      "e_z; walking forward up a hill of A deg: 0 -A), with --body dynamic",
                          unit="rad", user_unit="deg", scale=DEG, names=("X", "Y"), check=within_slope,
                          aliases=("--slope-deg",))
    contact_stiffness: float = option(_CONTACT.stiffness, "normal contact stiffness per foot, N/m, with --body dynamic",
                                      unit="N/m", check=positive)
    payload_kg: float = option(0.0, "a payload on the body, kg, with --body dynamic", unit="kg", check=at_least_zero)
    payload_at: tuple = option((0.0, 0.0, 0.0), "where the payload sits, mm, body frame (x forward, y left, z up; "
                                                "within the body's box), with --body dynamic", unit="m",
                               user_unit="mm", scale=M_PER_MM, names=("X", "Y", "Z"))
    posture: str = option("on", "the body-posture loop that holds the planned height, roll and pitch (on or off), "
                                "with --body dynamic", type=str, choices=("on", "off"),
                          switches=(("--no-posture", "off"),))
    falling: str = option("refuse", "a gait or pose that cannot hold the robot up (fewer than three feet down, or "
                                    "the planned stability margin below 0): refuse (default), or allow it for study "
                                    "(the summary then says where it falls)", type=str, choices=("refuse", "allow"),
                          switches=(("--allow-falling", "allow"),))
    max_steps: int = _max_steps()

    def check(self):
        """One of stride and cycle time, one of cycles and distance; a gait the robot has; dynamic options with --body dynamic."""
        self._check_dynamic()
        if self.stride is not None and self.cycle_time is not None:
            raise SpecError("give {stride} or {cycle_time}, not both", ("stride", "cycle_time"))
        if self.cycles is not None and self.distance is not None:
            raise SpecError("give {cycles} or {distance}, not both", ("cycles", "distance"))
        if self.gait not in _gaits() and self.robot is None:
            # A robot file may name gaits of its own; that of the shipped robot is read only here.
            from cosim.hexapod.robot import load_robot

            if self.gait not in (load_robot(None).gaits or {}):
                raise SpecError(f"{{gait}}: unknown gait {self.gait!r}; {did_you_mean(self.gait, _gaits())}choose "
                                f"one of {', '.join(_gaits())}, "
                                "or give a robot file ({robot}) that defines it", ("gait", "robot"))

    def files(self):
        """As :meth:`Spec.files`, without the robot FMU unless the body is the dynamic one (its only user)."""
        out = super().files()
        if self.body != "dynamic":
            out.pop("robot_fmu", None)
        return out

    def _check_dynamic(self):
        """The options of the dynamic robot only with ``--body dynamic``; the payload inside the body's box."""
        if self.body != "dynamic":
            given = [f.name for f, _ in options(self) if f.name in _DYNAMIC_ONLY and getattr(self, f.name) != f.default]
            if given:
                raise SpecError(f"{{{given[0]}}} needs --body dynamic (the planned body has no ground contact)",
                                (given[0],))
            return
        if self.payload_kg > 0:
            from cosim.hexapod.robot import load_robot
            from cosim.hexapod.urdf import BODY_THICKNESS

            robot = load_robot(self.robot)
            xs, ys = [rl.mount.x for rl in robot.legs], [rl.mount.y for rl in robot.legs]
            x, y, z = self.payload_at
            if not (min(xs) <= x <= max(xs) and min(ys) <= y <= max(ys) and abs(z) <= 0.5 * BODY_THICKNESS + 0.1):
                mm = [v / M_PER_MM for v in (x, y, z, min(xs), max(xs), min(ys), max(ys))]
                raise SpecError(f"{{payload_at}}: the payload at {mm[0]:g} {mm[1]:g} {mm[2]:g} mm is outside the body "
                                f"(x {mm[3]:g}..{mm[4]:g} mm, y {mm[5]:g}..{mm[6]:g} mm between the hips, z within "
                                "120 mm)", ("payload_at",))

    def walk_command(self):
        """The :class:`~cosim.hexapod.gait.WalkCommand` of this walk (the defaults of stride and cycles filled in)."""
        from cosim.hexapod.gait import WalkCommand

        stride = self.DEFAULT_STRIDE if self.stride is None and self.cycle_time is None else self.stride
        cycles = self.DEFAULT_CYCLES if self.cycles is None and self.distance is None else self.cycles
        return WalkCommand(speed=self.speed, heading=self.heading, yaw_rate=self.yaw_rate,
                           step_height=self.step_height, lift_fraction=self.lift_fraction, stride=stride,
                           cycle_time=self.cycle_time,
                           body_height=self.body_height, roll=self.roll, pitch=self.pitch, yaw=self.yaw,
                           shift=self.shift, cycles=cycles, distance=self.distance)


@dataclass(frozen=True)
class WalkSpec(_WalkOptions):
    """The hexapod walking (``python -m cosim walk``)."""

    COMMAND: ClassVar[str] = "walk"
    DEFAULT_CYCLES: ClassVar[float] = tables.WALK.cycles

    fmu: str = option(tables.fmu("HexapodLeg").path, "the leg FMU, one instance per leg", type=str, file=True)
    body_mass: float | None = option(None, "body mass in kg, without the legs (default: the robot file's)",
                                     unit="kg", check=at_least_zero)
    cycles: float | None = option(None, f"gait cycles to walk (default {DEFAULT_CYCLES:g})", check=positive)
    max_output: float = _max_output()


@dataclass(frozen=True)
class PayloadSpec(_WalkOptions):
    """The largest payload, by bisection over dynamic walks (``python -m cosim payload``)."""

    COMMAND: ClassVar[str] = "payload"
    # One cycle holds every phase of the gait, each leg's stance and swing, and the start and stop ramps.
    DEFAULT_CYCLES: ClassVar[float] = 1.0

    fmu: str = option(tables.fmu("HexapodLegDynamic").path, "the dynamic leg FMU, one instance per leg", type=str,
                      file=True)
    body_mass: float | None = option(None, "first body mass walked, kg, without the legs (default: the robot "
                                           "file's)", unit="kg", check=at_least_zero)
    cycles: float | None = option(None, f"gait cycles per walk (default {DEFAULT_CYCLES:g}: every phase of the gait, "
                                        "with the start and stop ramps)", check=positive)
    tolerance_kg: float = option(0.01, "stop when the bracket is this narrow, kg, or --tolerance-rel of the mass",
                                 unit="kg", check=positive)
    tolerance_rel: float = option(0.01, "relative bracket width to stop at (default {default}: 1 %)",
                                  check=positive)
    # Payload against slope (issue 19): one search per angle and direction, instead of one at --slope.
    slopes: tuple | None = option(None, "slope angles, deg: one search at each angle in each of --slope-directions "
                                        "(instead of --slope), with --body dynamic; writes slopes.json and "
                                        "slopes.png", unit="rad", user_unit="deg", scale=DEG, many=True,
                                  check=within_slope, metavar="DEG")
    slope_directions: tuple = option(("up", "across"), lambda: "with --slopes: " + "; ".join(
        f"{k}: {v}" for k, v in _slope_directions().items()) + " (default: both)", type=str, many=True,
        choices=_slope_directions, metavar="DIR")
    workers: int = _workers("the searches of --slopes")

    #: Gait cycles per walk of the dynamic robot: the first (the start-up) is not judged, two steady ones are.
    DYNAMIC_CYCLES: ClassVar[float] = 3.0

    def check(self):
        """As for every walk; the dynamic robot walks at least :attr:`DYNAMIC_CYCLES` cycles; slopes or a slope."""
        super().check()
        if self.slopes is not None and any(self.slope):
            raise SpecError("give {slopes} or {slope}, not both", ("slopes", "slope"))
        if self.body == "dynamic" and self.cycles is not None and self.cycles < self.DYNAMIC_CYCLES:
            raise SpecError(f"{{cycles}}: the dynamic payload is judged on the steady cycles after the first; "
                            f"give at least {self.DYNAMIC_CYCLES:g}", ("cycles",))

    def walk_command(self):
        """As for every walk, with :attr:`DYNAMIC_CYCLES` cycles by default for the dynamic robot."""
        command = super().walk_command()
        if self.body == "dynamic" and self.cycles is None and self.distance is None:
            command = dataclasses.replace(command, cycles=self.DYNAMIC_CYCLES)
        return command


@dataclass(frozen=True)
class DesignSpec(Spec):
    """The closed loop's gain design (``python -m cosim design``).

    The margins stay in deg and dB, the units the gain design states them in
    (:func:`cosim.design.gain.run_design`).
    """

    COMMAND: ClassVar[str] = "design"

    fmu: str = option(tables.fmu("HexapodLegDynamic").path, "leg FMU with Model Exchange", type=str, file=True)
    step: float = _step()
    crossover: float = option(4.0, "loop crossover in Hz", unit="Hz", check=positive)
    phase_margin: float = option(60.0, "least phase margin in deg", unit="deg", check=below_half_turn)
    gain_margin: float = option(10.0, "least gain margin in dB", unit="dB", check=at_least_zero)
    delay_steps: int = option(0, "extra steps of loop delay: 0 for this master, 1 for a Jacobi engine such as Ecos",
                              type=int, choices=(0, 1))
    target_step: float = option(1 * M_PER_MM, "step of the foot target along x for the check, mm", unit="m",
                                user_unit="mm", scale=M_PER_MM, check=positive)
    max_steps: int = _max_steps()


@dataclass(frozen=True)
class KinematicsSpec(Spec):
    """The leg's kinematics at one configuration (``python -m cosim kinematics``)."""

    COMMAND: ClassVar[str] = "kinematics"

    q: tuple = option(help="joint angles (rad, or degrees with --deg)", unit="rad", names=("Q1", "Q2", "Q3"),
                      check=within_a_turn_rad)
    lengths: tuple | None = _lengths(f"link lengths in m (default {_study_lengths()})")


@dataclass(frozen=True)
class ReportSpec(Spec):
    """The study regenerated (``python -m cosim report``)."""

    COMMAND: ClassVar[str] = "report"

    fmu: str = option(tables.fmu("HexapodLeg").path, "the leg FMU to co-simulate", type=str, file=True)
    dynamic_fmu: str = option(tables.fmu("HexapodLegDynamic").path, "the dynamic leg FMU of sections 9-10", type=str,
                              file=True)
    lengths: tuple | None = _lengths()
    # Section 12, dynamic vs quasi-static (issue 19): what it runs.
    robot_fmu: str = option(tables.fmu("HexapodRobotDynamic").path, "the dynamic robot FMU of section 12", type=str,
                            file=True)
    searches: str = option("on", "section 12's payload searches: on (default), or off (its walks only)", type=str,
                           choices=("on", "off"))
    payload_gaits: tuple | None = option(None, "section 12: the gaits whose payload both models search "
                                               "(default: every standard gait)", type=str, many=True,
                                         choices=_gaits, metavar="GAIT")
    slopes: tuple = option(tuple(a * DEG for a in (0.0, 5.0, 10.0, 15.0, 20.0)),
                           "section 12: slope angles of the dynamic tripod's payload, deg", unit="rad",
                           user_unit="deg", scale=DEG, many=True, check=within_slope, metavar="DEG")
    slope_directions: tuple = option(("up", "across"), "section 12: the directions of --slopes (up, across)",
                                     type=str, many=True, choices=_slope_directions, metavar="DIR")
    workers: int = _workers("section 12's payload searches")


@dataclass(frozen=True)
class SspSpec(Spec):
    """An SSP file run in Ecos or libcosim (``python -m cosim ssp``)."""

    COMMAND: ClassVar[str] = "ssp"

    ssp: str = option(help="the .ssp archive (make ssp builds fmus/HexapodLegStroke.ssp)", type=str, file=True,
                      positional=True, metavar="FILE")
    stop: float | None = option(None, "stop time in s (default: the SSD's stopTime)", unit="s")
    engine: str = option("ecos", lambda: _described(_ssp_engines, "ecos"), type=str, choices=_ssp_engines)
    max_steps: int = _max_steps()
    max_output: float = _max_output()


@dataclass(frozen=True)
class UrdfSpec(Spec):
    """The robot as URDF (``python -m cosim urdf``)."""

    COMMAND: ClassVar[str] = "urdf"

    robot: str | None = option(None, "robot file (TOML; default: the shipped one)", type=str, file=True,
                               metavar="FILE")
    dynamic_fmu: str = option(tables.fmu("HexapodLegDynamic").path, "the dynamic leg FMU whose body parameters give the "
                                                             "links' masses and inertias", type=str, file=True)


# -- how large a run may be ------------------------------------------------------------------------------

#: Typed values that make a run far longer than meant, by field: (test on the typed value, what it suggests).
_SUSPECTS = {
    "speed": (lambda v: 0 < v < 1, lambda v: f"a speed in m/s? ({v:g} m/s is {1e3 * v:g} mm/s)"),
    "step": (lambda v: v < 1e-4, lambda v: f"a step that small? ({v:g} s is {1e6 * v:g} us; the default is "
                                           f"{1e3 * tables.STEP:g} ms)"),
    "swing_time": (lambda v: v > 100, lambda v: "a swing time in ms?"),
    "duration": (lambda v: v > 1e3, lambda v: "a duration in ms?"),
    "cycle_time": (lambda v: v > 100, lambda v: "a cycle time in ms?"),
    "distance": (lambda v: v > 1e5, lambda v: f"a distance in um? ({v:g} mm is {1e-3 * v:g} m)"),
    "cycles": (lambda v: v > 100, lambda v: "that many cycles"),
}


def likely_cause(spec):
    """The options of ``spec`` that most likely make its run very large, in words ("" if none looks wrong)."""
    found = []
    for f, o in options(spec):
        test = _SUSPECTS.get(f.name)
        value = getattr(spec, f.name)
        if test is None or value is None:
            continue
        typed = o.to_user(value)
        if test[0](typed):
            value = f"{format_value(typed)} {o.typed_unit}".strip()
            found.append(f"{flag(f.name)} {value}: {test[1](typed)}")
    if getattr(spec, "trajectory", None) and not found:
        found.append(f"the trajectory file's speed or times ({spec.trajectory}: speed in mm/s, times in s)")
    return "; ".join(found)


def run_limits(spec, table=True):
    """The :class:`cosim.engine.limits.RunLimits` of ``spec``'s run: its ``max_steps``, ``max_output`` if it writes a
    ``table`` (results.csv), and the likely cause of a run too large.
    """
    max_output = getattr(spec, "max_output", None) if table else None
    return limits.RunLimits(max_steps=spec.max_steps, max_output_bytes=max_output, cause=likely_cause(spec))


#: Every spec by its command.
SPECS = {cls.COMMAND: cls for cls in (SimulateSpec, WalkSpec, PayloadSpec, DesignSpec, KinematicsSpec, ReportSpec,
                                      SspSpec, UrdfSpec)}
