"""A sweep file (TOML): what each point runs, which parameters vary, which metrics to keep.

The file, in full (every table but ``[options]`` and one of ``[grid]`` /
``[samples]`` is optional)::

    command = "simulate"               # the python -m cosim command each point runs
    timeout_s = 3600.0                 # seconds one point may take before it is stopped (an error row)

    [options]                          # its options, as on the command line (no leading --)
    fmu = "fmus/HexapodLeg.fmu"        # file paths: relative to the current directory, as on the command line
    scenario = "step"
    lengths = [0.05, 0.10, 0.10]       # an option with several values takes a list

    [start_values]                     # FMU variables that are no option, set before initialisation (SI)
    tau_stall_1 = 0.6

    [grid]                             # lists: the sweep is their product (the last varies fastest)
    L2 = [0.06, 0.10, 0.14]            # one value of a multi-value option, by its name in --help (L1 L2 L3),
                                       # or as option.NAME where options share names (walk: slope.Y = [0, -10])
    scenario = ["stroke", "step"]      # or a whole option
    "start.Kp_2" = [2.0, 4.0]          # or an FMU variable

    [samples]                          # and/or a Latin hypercube (scipy.stats.qmc) within ranges
    n = 20
    seed = 1
    ranges = { speed = [10.0, 40.0], "start.tau_stall_1" = [0.3, 0.9] }

    [metrics]
    keep = ["max_error_m", "min_abs_det_Jv_m3"]   # default: every number of the run's summary
    objective = "max_error_m"                      # the best designs are ranked by it
    goal = "min"                                   # or "max"
    best = 5                                       # how many best designs to list

With both a grid and samples, every grid combination runs with every sample.
Options are the fields of the command's spec (:mod:`cosim.jobs.specs`), in
the units its command line takes (mm, mm/s, deg where it does). Each
point's spec is made, and so checked, before the sweep starts: a value the
command would reject is reported at once.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from cosim.errors import ConfigError, read_toml
from cosim.jobs import specs
from cosim.sweep.kinds import KINDS, OUTPUT_OPTIONS

#: Prefix of a parameter that is an FMU variable rather than a command-line option.
START = "start."
TOP_KEYS = ("command", "timeout_s", "options", "start_values", "grid", "samples", "metrics", "description")
#: Most points in one sweep: each is a spec in memory and a row on disk before any runs.
MAX_POINTS = 1_000_000
#: A point's time limit unless the sweep file sets ``timeout_s``, s: far above any point's run, so that it
#: stops only a point that hangs.
DEFAULT_TIMEOUT_S = 3600.0


@dataclass(frozen=True)
class Parameter:
    """One swept quantity.

    Attributes
    ----------
    name : str
        As written in the sweep file: an option (``speed``), one value of a
        multi-value option (``L2``) or ``start.NAME`` (an FMU variable).
    dest : str or None
        The spec field it sets; None for an FMU variable.
    index : int or None
        Position within a multi-value option (0-based), else None.
    start : str or None
        The FMU variable's name, for ``start.NAME``.
    integer : bool
        The option takes an integer (Latin hypercube values are rounded).
    """

    name: str
    dest: str | None = None
    index: int | None = None
    start: str | None = None
    integer: bool = False


@dataclass
class Point:
    """One design: its parameter values, spec and FMU start values.

    Attributes
    ----------
    index : int
        Position in the sweep (0-based), the order points are listed in.
    values : dict of str to float, int, str or bool
        The swept parameters' values, by parameter name.
    options : dict
        The point's options as typed (the file's ``[options]`` with the swept
        values in), by spec field.
    spec : cosim.jobs.specs.Spec
        What the point runs (picklable: it travels to the workers).
    start_values : dict of str to float
        FMU start values (the file's ``[start_values]`` and swept ``start.*``).
    files : dict of str to str
        Input file per spec field (paths as given).
    key : str
        Hex digest identifying the point for ``--resume``: its spec's fields
        and start values, with every input file replaced by its SHA-256.
    """

    index: int
    values: dict
    options: dict
    spec: specs.Spec
    start_values: dict
    files: dict
    key: str = ""

    @property
    def argv(self):
        """The ``python -m cosim`` command line that runs this point (without the start values)."""
        return specs.command_line(type(self.spec), self.options)


@dataclass
class Sweep:
    """A parsed and validated sweep file.

    Attributes
    ----------
    path : str
    command : str
    parameters : list of Parameter
    points : list of Point
    file_sha256 : dict of str to str
        SHA-256 of every input file a point uses, by path.
    seed : int or None
        The Latin hypercube's seed (None without samples).
    keep : list of str or None
        Metrics to keep; None keeps every number of the summary.
    objective, goal : str or None, "min" or "max"
    best : int
    description : str
    timeout_s : float
        Seconds one point may run before it becomes the error row "timed out after S s".
    """

    path: str
    command: str
    parameters: list
    points: list
    file_sha256: dict
    seed: int | None = None
    keep: list | None = None
    objective: str | None = None
    goal: str = "min"
    best: int = 5
    description: str = ""
    timeout_s: float = DEFAULT_TIMEOUT_S

    @property
    def kind(self):
        """The :class:`~cosim.sweep.kinds.PointKind` of the sweep's command."""
        return KINDS[self.command]


def load(path):
    """Read, check and expand the sweep file at ``path``.

    Returns
    -------
    Sweep

    Raises
    ------
    ConfigError
        On the first problem found, naming it and the fix.
    """
    return from_dict(read_toml(path, "sweep"), path)


def file_command(data, where, keys, what):
    """The command of a file of runs (a sweep's, an optimisation's) and its spec's fields, the file's top keys
    checked against ``keys``.

    Returns
    -------
    command : str
        A key of :data:`cosim.sweep.kinds.KINDS`.
    fields : dict of str to (dataclasses.Field, Option)
        The command's spec fields by name.

    Raises
    ------
    ConfigError
        On a key not in ``keys`` (``what`` names the file's kind in the line), or no known command.
    """
    unknown = sorted(set(data) - set(keys))
    if unknown:
        raise ConfigError(f"unknown key {unknown[0]!r} {where}; {what} has {', '.join(keys)}")
    command = data.get("command")
    if not isinstance(command, str) or command not in KINDS:
        raise ConfigError(f"{where}: command must be one of {', '.join(map(repr, KINDS))}, got {command!r}")
    return command, {f.name: (f, o) for f, o in specs.options(KINDS[command].spec_class)}


def from_dict(data, path="<sweep>"):
    """The :class:`Sweep` described by ``data`` (a parsed sweep file); see :func:`load`."""
    where = f"in {path}"
    command, fields = file_command(data, where, TOP_KEYS, "a sweep file")

    options = table(data, "options", where)
    base = {}
    for name, value in options.items():
        dest = option_field(fields, name, where, "[options]")
        base[dest] = option_value(fields[dest][1], value, f"{where}, [options] {name}")
    base_start = {}
    for name, value in table(data, "start_values", where).items():
        base_start[name] = _number(value, f"{where}, [start_values] {name}")

    grid = flatten_keys(table(data, "grid", where))
    samples = table(data, "samples", where)
    ranges = flatten_keys(table(samples, "ranges", f"{where}, [samples]")) if samples else {}
    extra = sorted(set(samples) - {"n", "seed", "ranges"})
    if extra:
        raise ConfigError(f"unknown key {extra[0]!r} in [samples] {where}; it has n, seed and ranges")
    if not grid and not samples:
        raise ConfigError(f"{where}: nothing to sweep; add a [grid] of value lists or [samples] with ranges")
    both = sorted(set(grid) & set(ranges))
    if both:
        raise ConfigError(f"{where}: {both[0]!r} is both in [grid] and in [samples] ranges; keep one")

    element_names = elements(fields)
    params = {}
    for name in list(grid) + list(ranges):
        params[name] = parameter(name, fields, element_names, where)

    grid_values = {}
    for name, values in grid.items():
        if not isinstance(values, list):
            raise ConfigError(f"{where}: [grid] {name} must be a list of values, got {values!r}")
        if not values:
            raise ConfigError(f"{where}: [grid] {name} is an empty list; give at least one value")
        grid_values[name] = [_param_value(params[name], fields, v, f"{where}, [grid] {name}") for v in values]

    seed = None
    samples_rows = [{}]
    if samples:
        n = samples.get("n")
        if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
            raise ConfigError(f"{where}: [samples] n must be a whole number >= 1, got {n!r}")
        seed = samples.get("seed", 0)
        if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
            raise ConfigError(f"{where}: [samples] seed must be a whole number >= 0, got {seed!r}")
        if not ranges:
            raise ConfigError(f"{where}: [samples] has no ranges; add ranges = {{ NAME = [LOW, HIGH] }}")
        bounds = {name: _range(params[name], fields, r, f"{where}, [samples] ranges {name}")
                  for name, r in ranges.items()}
        _check_size(math.prod(len(v) for v in grid_values.values()) * n, where)
        from cosim.sweep.points import latin_hypercube

        samples_rows = latin_hypercube(bounds, n, seed, integer={k: params[k].integer for k in bounds})

    from cosim.sweep.points import grid_product

    _check_size(math.prod(len(v) for v in grid_values.values()) * len(samples_rows), where)
    combos = [{**g, **s} for g in grid_product(grid_values) for s in samples_rows]
    points = [make_point(i, values, params, base, base_start, fields, command, where)
              for i, values in enumerate(combos)]

    kind = KINDS[command]
    file_sha = check_files(points, kind, base_start, params)
    for p in points:
        p.key = point_key(p, file_sha)

    metrics = table(data, "metrics", where)
    extra = sorted(set(metrics) - {"keep", "objective", "goal", "best"})
    if extra:
        raise ConfigError(f"unknown key {extra[0]!r} in [metrics] {where}; it has keep, objective, goal and best")
    keep = metrics.get("keep")
    if keep is not None and not (isinstance(keep, list) and keep and all(isinstance(k, str) for k in keep)):
        raise ConfigError(f"{where}: [metrics] keep must be a non-empty list of metric names, got {keep!r}")
    objective = metrics.get("objective")
    if objective is not None and not isinstance(objective, str):
        raise ConfigError(f"{where}: [metrics] objective must be a metric name, got {objective!r}")
    if objective is not None and keep is not None and objective not in keep:
        raise ConfigError(f"{where}: [metrics] objective {objective!r} is not among the metrics kept; add it to keep")
    goal = metrics.get("goal", "min")
    if goal not in ("min", "max"):
        raise ConfigError(f"{where}: [metrics] goal must be 'min' or 'max', got {goal!r}")
    best = metrics.get("best", 5)
    if not (isinstance(best, int) and not isinstance(best, bool) and best >= 1):
        raise ConfigError(f"{where}: [metrics] best must be a whole number >= 1, got {best!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ConfigError(f"{where}: description must be a string")
    timeout_s = data.get("timeout_s", DEFAULT_TIMEOUT_S)
    if isinstance(timeout_s, bool) or not isinstance(timeout_s, (int, float)) or not (
            math.isfinite(timeout_s) and timeout_s > 0):
        raise ConfigError(f"{where}: timeout_s must be a positive number of seconds, got {timeout_s!r}")
    return Sweep(path=str(path), command=command, parameters=list(params.values()), points=points,
                 file_sha256=file_sha, seed=seed, keep=keep, objective=objective, goal=goal, best=best,
                 description=description, timeout_s=float(timeout_s))


def _check_size(n_points, where):
    """ConfigError if a sweep of ``n_points`` exceeds :data:`MAX_POINTS`."""
    if n_points > MAX_POINTS:
        raise ConfigError(f"{where}: {n_points:.3g} points is more than a sweep runs (at most {MAX_POINTS:,}); "
                          "sweep fewer values or split the sweep into several files")


def point_key(point, file_sha):
    """The point's identity for ``--resume``: SHA-256 of its spec's fields and start values, files by content."""
    return specs.spec_key(point.spec, file_sha, point.start_values)


# -- the command's options: the fields of its spec -------------------------------------

def _normal(name):
    return name.lstrip("-").replace("-", "_")


def _names(fields):
    return ", ".join(n for n in fields)


def option_field(fields, name, where, table):
    """The spec field the sweep file's ``name`` sets."""
    dest = _normal(name)
    if dest in OUTPUT_OPTIONS:
        raise ConfigError(f"{where}: {table} {name}: a sweep writes one table, not files per point; "
                          "drop it (use sweep's --out)")
    if dest not in fields:
        raise ConfigError(f"{where}: {table} {name!r} is not an option of this command; it has {_names(fields)}")
    return dest


def elements(fields):
    """Single values of multi-value options: (names, shared).

    ``names`` maps ``field.NAME`` (``slope.Y``), and NAME itself where only one field has it (``L2``), to
    (field name, index); ``shared`` maps a NAME several fields have to their ``field.NAME`` spellings.
    """
    names, owners = {}, {}
    for dest, (_, o) in fields.items():
        for i, m in enumerate(o.names):
            names[f"{dest}.{m}"] = (dest, i)
            owners.setdefault(m, []).append(f"{dest}.{m}")
    shared = {m: full for m, full in owners.items() if len(full) > 1}
    names.update({m: names[full[0]] for m, full in owners.items() if len(full) == 1})
    return names, shared


def _element_names(elements):
    """The names to offer: NAME where one option has it, option.NAME where several do."""
    names, shared = elements
    return [k for k in names if "." not in k or k.split(".", 1)[1] in shared]


def parameter(name, fields, elements, where):
    """The :class:`Parameter` a file's ``name`` varies: an option, one value of one (``L2``) or ``start.NAME``.

    ``fields``: the command spec's fields by name; ``elements``: :func:`elements` of them; ``where``: for errors.
    """
    if name.startswith(START):
        var = name[len(START):]
        if not var:
            raise ConfigError(f"{where}: {name!r} names no FMU variable; write start.NAME")
        return Parameter(name=name, start=var)
    names, shared = elements
    if name in shared:
        raise ConfigError(f"{where}: {name!r} is a value of several options; write one of {', '.join(shared[name])}")
    if name in names:
        dest, i = names[name]
        return Parameter(name=name, dest=dest, index=i, integer=fields[dest][1].type is int)
    try:
        dest = option_field(fields, name, where, "parameter")
    except ConfigError:
        raise ConfigError(f"{where}: unknown parameter {name!r}; sweep an option ({_names(fields)}), one value of a "
                          f"multi-value option ({', '.join(_element_names(elements))}) or an FMU variable as "
                          "start.NAME") from None
    o = fields[dest][1]
    if o.names:
        raise ConfigError(f"{where}: {name!r} takes several values; sweep them one by one ({', '.join(o.names)})")
    return Parameter(name=name, dest=dest, integer=o.type is int)


def option_value(o, value, where):
    """A file's ``value`` of an option (its :class:`~cosim.jobs.specs.Option` ``o``), checked: a list of its values
    for a multi-value option, else one number or string.
    """
    if o.names:
        if not isinstance(value, list) or len(value) != len(o.names):
            raise ConfigError(f"{where}: takes a list of {len(o.names)} values ({', '.join(o.names)}), "
                              f"got {value!r}")
        return [_scalar(v, where) for v in value]
    return _scalar(value, where)


def _scalar(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ConfigError(f"{where}: expected a number or a string, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    return value


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _param_value(param, fields, value, where):
    if param.start is not None:
        return _number(value, where)
    return _scalar(value, where)


def _range(param, fields, r, where):
    if param.start is None:
        o = fields[param.dest][1]
        if o.allowed() is not None or o.type is str:
            raise ConfigError(f"{where}: {param.name} takes one of a set of values; put it in [grid]")
    if not (isinstance(r, list) and len(r) == 2):
        raise ConfigError(f"{where}: a range is [LOW, HIGH], got {r!r}")
    low, high = (_number(v, where) for v in r)
    if not low < high:
        raise ConfigError(f"{where}: the range [{low:g}, {high:g}] is empty; LOW must be below HIGH")
    return low, high


def flatten_keys(table):
    """A TOML table with its dotted keys (``start.Kp_2``, ``slope.Y``) as flat ``"a.b"`` keys."""
    # A dotted key (start.Kp_2 = ..., slope.Y = ...) arrives as a nested table; "start.Kp_2" quoted arrives flat.
    out = {}
    for k, v in table.items():
        if isinstance(v, dict):
            for kk, vv in v.items():
                out[f"{k}.{kk}"] = vv
        else:
            out[k] = v
    return out


def table(data, key, where):
    """``data[key]``, a TOML table (``{}`` if absent), or ConfigError."""
    t = data.get(key, {})
    if not isinstance(t, dict):
        raise ConfigError(f"{where}: {key} must be a table ([{key}]), got {t!r}")
    return t


# -- points ----------------------------------------------------------------------

def make_point(index, values, params, base, base_start, fields, command, where, label=None):
    """The :class:`Point` ``index`` of the parameters' ``values`` on top of the file's ``base`` options and
    ``base_start`` values: its spec made, and so checked, as the command line would. ``label`` names the point
    in an error (default ``"point INDEX"``).
    """
    opts = {k: (list(v) if isinstance(v, list) else v) for k, v in base.items()}
    start = dict(base_start)
    for name, value in values.items():
        p = params[name]
        if p.start is not None:
            start[p.start] = value
        elif p.index is not None:
            f, o = fields[p.dest]
            current = opts.get(p.dest)
            if current is None and f.default is not None:
                current = o.to_user(f.default)
            if current is None:
                raise ConfigError(f"{where}: sweeping {name} needs the other values of {specs.flag(p.dest)}: "
                                  f"give {p.dest} = [{', '.join(o.names)}] in [options]")
            current = list(current)
            current[p.index] = value
            opts[p.dest] = current
        else:
            opts[p.dest] = value
    try:
        spec = specs.from_user(KINDS[command].spec_class, opts)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {label or f'point {index}'} ({_describe(values)}): {exc}") from None
    return Point(index=index, values=dict(values), options=opts, spec=spec, start_values=start, files=spec.files())


def _describe(values):
    return ", ".join(f"{k} = {v!r}" for k, v in values.items())


def check_files(points, kind, base_start, params):
    """SHA-256 of every input file; every FMU variable set as a start value checked in its FMU."""
    from cosim.engine.results import file_sha256
    from cosim.fmi.fmu import read_model_description

    sha = {}
    fmus = set()
    for p in points:
        for dest, path in p.files.items():
            if path in sha:
                continue
            if not os.path.isfile(path):
                where = "" if os.path.isabs(path) else f" (a relative path is from where you run, {os.getcwd()})"
                raise ConfigError(f"[options] {dest}: {'FMU' if dest == kind.fmu_option else 'file'} not found: "
                                  f"{path}{where}; build it with 'make fmu' or give another {dest} = \"PATH\" in "
                                  "the file's [options]")
            if dest == kind.fmu_option:
                read_model_description(path)  # not an FMU, not FMI 3: its own one-line error
                fmus.add(path)
            sha[path] = file_sha256(path)
    names = set(base_start) | {p.start for p in params.values() if p.start is not None}
    reserved = dict(kind.reserved_start_values)
    for name in sorted(names):
        if name in reserved:
            raise ConfigError(f"the FMU variable {name} is set by the command's {reserved[name]}; "
                              f"sweep that option instead of start.{name}")
    for path in sorted(fmus):
        md = read_model_description(path)
        by_name = {v.name: v for v in md.modelVariables}
        for name in sorted(names):
            v = by_name.get(name)
            if v is None:
                near = [n for n in by_name if by_name[n].causality == "parameter"]
                raise ConfigError(f"the FMU {path} has no variable {name!r}; its parameters are {', '.join(near)}")
            if v.type not in ("Float64", "Real") or v.causality not in ("parameter", "local", "input"):
                raise ConfigError(f"the FMU variable {name} of {path} is not a Float64 parameter or start value")
    return sha

