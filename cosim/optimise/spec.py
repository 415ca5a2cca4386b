"""An optimisation file (TOML): the command each trial runs, the variables, the objectives and constraints.

The file, in full (``[variables]`` and ``[objectives]`` are required)::

    command = "payload"                # the python -m cosim command each trial runs: payload, walk or simulate
    budget = 100                       # trials (designs) in all
    seed = 1                           # the same seed and budget: the same trials, on any number of workers
    batch = 8                          # trials asked at once (run in parallel); part of what the seed fixes
    sampler = "tpe"                    # tpe (one objective's default), nsga2 (several objectives'), cmaes, random
    timeout_s = 3600.0                 # seconds one trial's run may take before it is stopped (a failed trial)

    [options]                          # the command's options, as in a sweep file (as on its command line)
    fmu = "fmus/HexapodLegDynamic.fmu"
    gait = "tripod"
    lengths = [0.05, 0.10, 0.10]       # a variable that is one value of a multi-value option needs the others

    [start_values]                     # FMU variables that are no option, for every trial (SI)

    [variables]                        # names as a sweep file's parameters: options, L2, slope.Y, start.NAME
    L2 = [0.06, 0.14]                  # continuous: [low, high] in the option's typed unit
    body_height = { low = 80.0, high = 120.0 }          # the same, as a table (log = true: log-uniform)
    cycles = { low = 1, high = 3, int = true }          # whole numbers
    gait = ["tripod", "wave"]          # categorical: the choices (a list of text, or { choices = [...] })

    [objectives]                       # numbers of the command's summary (as a sweep's metrics), each a direction
    payload_kg = "max"

    [constraints]                      # numbers of the summary with the bounds a design must keep
    total_mass_kg = { max = 2.5 }      # { min = ..., max = ... }, or [low, high]

    [robust]                           # with --robust: every design over the model's uncertainty
    n = 8                              # samples (a Latin hypercube, the same for every design)
    seed = 0
    contact_stiffness = { scale = [0.5, 2.0] }   # times the design's value
    mu = [0.5, 1.0]                               # a value in the range
    "payload_at.X" = { offset = [-20.0, 20.0] }  # plus the design's value (typed unit: mm)
    "start.tau_stall_1" = { scale = [0.9, 1.1] }

A design that cannot be built or walked (a foot out of reach, past a joint limit: the sweep's
``infeasible``) is a trial that breaks its constraints; a run that fails is a failed trial, told as failed
and not run again. With ``--robust`` each objective is the band's worst (its minimum for "max"), each
constraint must hold on every sample, and the table has the band's minimum, median and maximum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cosim.errors import ConfigError, read_toml
from cosim.sweep import spec as sweep_spec
from cosim.sweep.kinds import KINDS

TOP_KEYS = ("command", "description", "budget", "seed", "batch", "sampler", "timeout_s", "options", "start_values",
            "variables", "objectives", "constraints", "robust")
#: The samplers by name: one objective, several objectives.
SAMPLERS = ("tpe", "nsga2", "cmaes", "random")
#: Trials asked at once unless the file says: a multiple of the cores of a small cluster.
DEFAULT_BATCH = 8
#: Most trials of one optimisation.
MAX_BUDGET = 100_000


@dataclass(frozen=True)
class Variable:
    """One design variable: the quantity it sets (a sweep :class:`~cosim.sweep.spec.Parameter`) and its range.

    Attributes
    ----------
    param : cosim.sweep.spec.Parameter
    kind : str
        ``"float"``, ``"int"`` or ``"categorical"``.
    low, high : float or None
        Bounds in the option's typed unit (continuous and whole-number variables).
    log : bool
        Log-uniform (continuous).
    choices : tuple
        The choices of a categorical variable.
    """

    param: object
    kind: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple = ()

    @property
    def name(self):
        """As the file names it."""
        return self.param.name

    def distribution(self):
        """The Optuna distribution of the variable."""
        from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

        if self.kind == "categorical":
            return CategoricalDistribution(list(self.choices))
        if self.kind == "int":
            return IntDistribution(int(self.low), int(self.high), log=self.log)
        return FloatDistribution(self.low, self.high, log=self.log)


@dataclass(frozen=True)
class Perturbation:
    """One uncertain quantity of ``[robust]``: the value it takes per sample, by ``mode``.

    ``mode``: ``"value"`` (a value in [low, high]), ``"scale"`` (the design's value times one) or ``"offset"``
    (the design's value plus one), all in the option's typed unit.
    """

    param: object
    mode: str
    low: float
    high: float


@dataclass
class Objective:
    """A number of the command's summary and its direction (``"max"`` or ``"min"``)."""

    name: str
    direction: str

    @property
    def sign(self):
        """+1 to maximise, -1 to minimise: ``sign * value`` is better when larger."""
        return 1.0 if self.direction == "max" else -1.0


@dataclass
class Constraint:
    """A number of the command's summary and its bounds (None: open)."""

    name: str
    low: float | None = None
    high: float | None = None

    def violation(self, value):
        """How far ``value`` is beyond the bounds (<= 0: within them; a NaN counts as beyond, by 1)."""
        if value is None or not math.isfinite(value):
            return 1.0
        out = -math.inf
        if self.low is not None:
            out = max(out, self.low - value)
        if self.high is not None:
            out = max(out, value - self.high)
        return out


@dataclass
class Optimisation:
    """A parsed and checked optimisation file (see the module docstring)."""

    path: str
    command: str
    budget: int
    seed: int
    batch: int
    sampler: str
    timeout_s: float
    variables: list
    objectives: list
    constraints: list
    base: dict
    base_start: dict
    fields: dict
    file_sha256: dict
    robust_n: int = 0
    robust_seed: int = 0
    perturbations: list = field(default_factory=list)
    description: str = ""
    #: What fixes the trials (the file's tables and keys but its budget, description and timeout): a resumed
    #: optimisation must have the same (:class:`cosim.optimise.store.TrialStore`).
    settings: dict = field(default_factory=dict)

    @property
    def kind(self):
        """The :class:`~cosim.sweep.kinds.PointKind` of the command."""
        return KINDS[self.command]

    @property
    def params(self):
        """The variables' and perturbations' parameters by name (what :func:`cosim.sweep.spec.make_point` takes)."""
        return {v.name: v.param for v in self.variables} | {p.param.name: p.param for p in self.perturbations}

    def point(self, number, values, label=None):
        """The :class:`~cosim.sweep.spec.Point` of trial ``number``'s variable ``values`` (by name, typed units);
        ``label`` names it in an error (default ``"trial NUMBER"``).
        """
        return sweep_spec.make_point(number, values, self.params, self.base, self.base_start, self.fields,
                                     self.command, f"in {self.path}", label or f"trial {number}")

    def points(self, number, values, robust=False):
        """The runs of one trial: its design, or (``robust``) the design at every sample of the uncertainty."""
        if not robust:
            return [self.point(number, values)]
        return [self.point(number, v) for v in self.sample_values(values, number)]

    def sample_values(self, values, number=0):
        """The variables and perturbed quantities (by name, typed units) of the design ``values`` (trial
        ``number``'s) at each robust sample: the values its runs under ``--robust`` take (best.json's ``samples``).
        """
        design = self.point(number, values)
        out = []
        for sample in self.samples():
            perturbed = dict(values)
            for p, u in zip(self.perturbations, sample):
                x = p.low + u * (p.high - p.low)
                if p.mode == "value":
                    perturbed[p.param.name] = x
                else:
                    current = current_value(design, p.param, self.fields)
                    perturbed[p.param.name] = current * x if p.mode == "scale" else current + x
            out.append(perturbed)
        return out

    def samples(self):
        """The robust samples in the unit cube, shape (n, perturbations): one Latin hypercube for every design."""
        from scipy.stats import qmc

        return qmc.LatinHypercube(d=len(self.perturbations), seed=self.robust_seed).random(self.robust_n)


def current_value(point, param, fields):
    """The value (typed unit) ``param`` has in ``point``: given, or the spec's own, or the FMU's start value."""
    if param.start is not None:
        if param.start in point.start_values:
            return float(point.start_values[param.start])
        from cosim.fmi.fmu import read_model_description, variable

        md = read_model_description(point.files[KINDS[point.spec.COMMAND].fmu_option])
        return float(variable(md, param.start).start)
    o = fields[param.dest][1]
    value = o.to_user(getattr(point.spec, param.dest))
    if param.index is not None:
        value = value[param.index]
    if value is None:
        raise ConfigError(f"[robust] {param.name}: the design gives it no value to scale or offset; give it in "
                          "[options]")
    return float(value)


def load(path):
    """Read and check the optimisation file at ``path``; ConfigError (one line) naming the first problem."""
    return from_dict(read_toml(path, "optimisation"), path)


def from_dict(data, path="<optimisation>"):
    """The :class:`Optimisation` described by ``data`` (a parsed file); see :func:`load`."""
    where = f"in {path}"
    command, fields = sweep_spec.file_command(data, where, TOP_KEYS, "an optimisation file")
    budget = _whole(data.get("budget"), "budget", where, low=1)
    if budget > MAX_BUDGET:
        raise ConfigError(f"{where}: budget {budget:,} is more trials than an optimisation runs (at most "
                          f"{MAX_BUDGET:,})")
    seed = _whole(data.get("seed", 0), "seed", where, low=0)
    batch = _whole(data.get("batch", DEFAULT_BATCH), "batch", where, low=1)
    timeout_s = data.get("timeout_s", sweep_spec.DEFAULT_TIMEOUT_S)
    if isinstance(timeout_s, bool) or not isinstance(timeout_s, (int, float)) or not (
            math.isfinite(timeout_s) and timeout_s > 0):
        raise ConfigError(f"{where}: timeout_s must be a positive number of seconds, got {timeout_s!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ConfigError(f"{where}: description must be a string")

    base = {}
    for name, value in sweep_spec.table(data, "options", where).items():
        dest = sweep_spec.option_field(fields, name, where, "[options]")
        base[dest] = sweep_spec.option_value(fields[dest][1], value, f"{where}, [options] {name}")
    base_start = {}
    for name, value in sweep_spec.table(data, "start_values", where).items():
        base_start[name] = _number(value, f"{where}, [start_values] {name}")

    element_names = sweep_spec.elements(fields)
    raw = _entries(sweep_spec.table(data, "variables", where), {"low", "high", "log", "int", "choices"})
    if not raw:
        raise ConfigError(f"{where}: no [variables]; give at least one, e.g. L2 = [0.06, 0.14]")
    variables = [_variable(name, spec, sweep_spec.parameter(name, fields, element_names, where), fields, where)
                 for name, spec in raw.items()]

    objectives = []
    for name, direction in sweep_spec.table(data, "objectives", where).items():
        if direction not in ("max", "min"):
            raise ConfigError(f"{where}: [objectives] {name} must be \"max\" or \"min\", got {direction!r}")
        objectives.append(Objective(name, direction))
    if not objectives:
        raise ConfigError(f"{where}: no [objectives]; name a number of the run's summary, e.g. payload_kg = \"max\"")
    constraints = [_constraint(name, c, where) for name, c in
                   _entries(sweep_spec.table(data, "constraints", where), {"min", "max"}).items()]

    sampler = data.get("sampler", "tpe" if len(objectives) == 1 else "nsga2")
    if sampler not in SAMPLERS:
        raise ConfigError(f"{where}: sampler must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    if sampler == "cmaes" and (len(objectives) > 1 or any(v.kind == "categorical" for v in variables)):
        raise ConfigError(f"{where}: the cmaes sampler takes one objective and no categorical variable; use tpe or "
                          "nsga2")

    robust = sweep_spec.table(data, "robust", where)
    perturbations, robust_n, robust_seed = [], 0, 0
    if robust:
        robust_n = _whole(robust.get("n"), "[robust] n", where, low=1)
        robust_seed = _whole(robust.get("seed", 0), "[robust] seed", where, low=0)
        for name, r in _entries({k: v for k, v in robust.items() if k not in ("n", "seed")},
                                {"value", "scale", "offset"}).items():
            perturbations.append(_perturbation(name, r, sweep_spec.parameter(name, fields, element_names, where),
                                               fields, where))
        if not perturbations:
            raise ConfigError(f"{where}: [robust] names no uncertain quantity; add e.g. mu = [0.5, 1.0]")
        clash = sorted({p.param.name for p in perturbations} & {v.name for v in variables})
        if clash:
            raise ConfigError(f"{where}: {clash[0]!r} is both a variable and uncertain in [robust]; keep one")

    opt = Optimisation(path=str(path), command=command, budget=budget, seed=seed, batch=batch, sampler=sampler,
                       timeout_s=float(timeout_s), variables=variables, objectives=objectives,
                       constraints=constraints, base=base, base_start=base_start, fields=fields, file_sha256={},
                       robust_n=robust_n, robust_seed=robust_seed, perturbations=perturbations,
                       description=description,
                       settings={k: v for k, v in data.items() if k not in ("budget", "description", "timeout_s")})
    # Every variable at its bounds and choices makes a spec the command accepts (a bound out of an option's
    # range is named now, not at the trial that reaches it); their files and start values are checked.
    corners = [opt.point(-1, _corner(variables, end), f"the variables at their {side} bounds")
               for end, side in ((0, "lower"), (1, "upper"))]
    opt.file_sha256 = sweep_spec.check_files(corners, KINDS[command], base_start, opt.params)
    return opt


def _entries(table, keys):
    """A table's entries by name, dotted names flat (``slope.Y = [...]`` reads as ``{"slope": {"Y": [...]}}``); an
    entry whose value is a table of ``keys`` only is that entry's own settings, not a dotted name.
    """
    out = {}
    for name, value in table.items():
        if isinstance(value, dict) and value and not set(value) <= keys:
            out.update({f"{name}.{k}": v for k, v in _entries(value, keys).items()})
        else:
            out[name] = value
    return out


def _corner(variables, end):
    """The variables all at one end: their lows (``end`` 0, first choices) or highs (1, last choices)."""
    out = {}
    for v in variables:
        if v.kind == "categorical":
            out[v.name] = v.choices[-end]
        else:
            out[v.name] = (v.low, v.high)[end] if v.kind == "float" else int((v.low, v.high)[end])
    return out


def _variable(name, spec, param, fields, where):
    """A :class:`Variable` from its entry: [low, high], a list of choices, or a table."""
    here = f"{where}, [variables] {name}"
    if isinstance(spec, list):
        if len(spec) == 2 and all(_is_number(x) for x in spec):
            spec = {"low": spec[0], "high": spec[1]}
        else:
            spec = {"choices": spec}
    if not isinstance(spec, dict):
        raise ConfigError(f"{here}: give bounds [low, high], choices [a, b, ...] or a table; got {spec!r}")
    extra = sorted(set(spec) - {"low", "high", "log", "int", "choices"})
    if extra:
        raise ConfigError(f"{here}: unknown key {extra[0]!r}; a variable has low, high, log, int or choices")
    if "choices" in spec:
        choices = spec["choices"]
        if not (isinstance(choices, list) and choices and all(isinstance(c, (str, int, float)) and
                                                              not isinstance(c, bool) for c in choices)):
            raise ConfigError(f"{here}: choices must be a non-empty list of numbers or text, got {choices!r}")
        if len(set(choices)) != len(choices):
            raise ConfigError(f"{here}: a choice is given twice in {choices!r}")
        if param.start is None:
            allowed = fields[param.dest][1].allowed()
            bad = [c for c in choices if allowed is not None and c not in allowed]
            if bad:
                raise ConfigError(f"{here}: {bad[0]!r} is not a choice of --{param.dest.replace('_', '-')}; it has "
                                  f"{', '.join(map(str, allowed))}")
        return Variable(param, "categorical", choices=tuple(choices))
    if "low" not in spec or "high" not in spec:
        raise ConfigError(f"{here}: a variable without bounds; give [low, high] (in the option's unit) or choices")
    low, high = (_number(spec[k], f"{here} {k}") for k in ("low", "high"))
    if not low < high:
        raise ConfigError(f"{here}: the bounds [{low:g}, {high:g}] are reversed or empty; low must be below high")
    log = spec.get("log", False)
    integer = spec.get("int", param.integer)
    if not isinstance(log, bool) or not isinstance(integer, bool):
        raise ConfigError(f"{here}: log and int are true or false")
    if log and low <= 0:
        raise ConfigError(f"{here}: a log-uniform variable needs low > 0, got {low:g}")
    if integer and not (float(low).is_integer() and float(high).is_integer()):
        raise ConfigError(f"{here}: a whole-number variable needs whole bounds, got [{low:g}, {high:g}]")
    if param.start is None and fields[param.dest][1].type is str:
        raise ConfigError(f"{here}: --{param.dest.replace('_', '-')} takes text: give its choices, not bounds")
    return Variable(param, "int" if integer else "float", low=low, high=high, log=log)


def _perturbation(name, r, param, fields, where):
    here = f"{where}, [robust] {name}"
    if isinstance(r, list):
        r = {"value": r}
    if not (isinstance(r, dict) and len(r) == 1 and next(iter(r)) in ("value", "scale", "offset")):
        raise ConfigError(f"{here}: give [low, high], {{ scale = [a, b] }} or {{ offset = [a, b] }}; got {r!r}")
    (mode, bounds), = r.items()
    if not (isinstance(bounds, list) and len(bounds) == 2):
        raise ConfigError(f"{here}: {mode} takes [low, high], got {bounds!r}")
    low, high = (_number(x, here) for x in bounds)
    if not low <= high:
        raise ConfigError(f"{here}: the range [{low:g}, {high:g}] is reversed")
    if param.start is None and fields[param.dest][1].type is str:
        raise ConfigError(f"{here}: --{param.dest.replace('_', '-')} takes text; only numbers can be uncertain")
    return Perturbation(param, mode, low, high)


def _constraint(name, c, where):
    here = f"{where}, [constraints] {name}"
    if isinstance(c, list):
        if len(c) != 2:
            raise ConfigError(f"{here}: give [low, high] or {{ min = ..., max = ... }}, got {c!r}")
        c = {"min": c[0], "max": c[1]}
    if not isinstance(c, dict) or not c or set(c) - {"min", "max"}:
        raise ConfigError(f"{here}: give {{ min = ... }}, {{ max = ... }} or both, got {c!r}")
    low = _number(c["min"], here) if "min" in c else None
    high = _number(c["max"], here) if "max" in c else None
    if low is not None and high is not None and not low <= high:
        raise ConfigError(f"{here}: min {low:g} is above max {high:g}")
    return Constraint(name, low, high)


def _is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _number(value, where):
    if not _is_number(value) or not math.isfinite(value):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _whole(value, name, where, low):
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"{where}: {name} must be a whole number >= {low}, got {value!r}")
    return value
