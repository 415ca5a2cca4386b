"""``python -m cosim optimise FILE.toml --out DIR [--workers N | --scheduler ADDRESS] [--resume] [--robust]``.

Asks an Optuna sampler for designs a batch at a time (:mod:`cosim.optimise.search`), runs each batch's
trials as points on the sweep's Dask cluster (a local cluster, or ``--scheduler``, over TLS if asked:
:func:`cosim.sweep.cli.run_on_cluster`, with its handling of crashing, hanging and failing points), and
writes the trial table as trials finish; at the end the best design (``best.json``, as a robot file that
``walk --robot`` takes, and walked in ``best_walk.html``), the Pareto front of several objectives
(``pareto.csv``) and the figures.
"""

from __future__ import annotations

import math
import os
import sys
import time

from cosim.errors import CosimError

DEFAULT_OUT = "reports/optimise"


def add_parser(subparsers):
    """Add the ``optimise`` command to the ``python -m cosim`` subparsers; returns its parser."""
    from cosim.sweep.cli import add_cluster_options

    s = subparsers.add_parser(
        "optimise", help="optimise a design (an optimiser asks, a Dask cluster runs the trials)",
        description="Search the variables of an optimisation file for the designs best by its objectives "
                    "within its constraints (Optuna's samplers), the trials run on Dask; write trials.csv, "
                    "trials.parquet, best.json, pareto.csv, figures and the best design as a robot file to "
                    "--out.")
    s.add_argument("optimisation_file", metavar="FILE.toml", help="the optimisation file (see sweeps/optimise/*.toml)")
    s.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    add_cluster_options(s)
    s.add_argument("--resume", action="store_true",
                   help="keep the trials already in --out and go on from them (the same trials as without a stop)")
    s.add_argument("--robust", action="store_true",
                   help="each design over the file's [robust] uncertainty: its objectives the band's worst")
    s.add_argument("--no-plot", action="store_true", help="write the tables and best.json only")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(run=run)
    return s


class _Collected:
    """The rows of one batch's runs, by (trial, sample): the store :func:`cosim.sweep.cli.run_on_cluster` fills."""

    def __init__(self):
        self.rows = {}

    def add(self, point, row):
        """Keep ``row`` (a worker's) of ``point`` (a trial's run)."""
        self.rows[(point.index, point.sample)] = row


def run(args):
    """The ``optimise`` command: its exit status (0; 1 when no trial completed; 130 on Ctrl-C)."""
    from cosim.engine.results import check_out_dir
    from cosim.optimise import spec
    from cosim.optimise.store import CSV_NAME, SETTINGS_NAME, TrialStore
    from cosim.sweep.cli import cluster_of, connect

    scheduler, workers, timeout, security = cluster_of(args)
    opt = spec.load(args.optimisation_file)
    if args.robust and not opt.perturbations:
        raise CosimError(f"--robust needs the model's uncertainty: {opt.path} has no [robust] table (see "
                         "docs/sweeps.md, design optimisation)")
    check_out_dir(args.out)
    store = TrialStore(args.out, opt, args.robust, args.resume)
    if not args.resume and os.path.isfile(os.path.join(args.out, CSV_NAME)):
        print(f"note: replacing the optimisation in {args.out} (--resume would go on with it)", file=sys.stderr)
    kept = sum(1 for n in store.rows if n < opt.budget)
    if args.resume and not args.quiet:
        print(f"resuming: {kept} of {opt.budget} trials kept in {store.path}; running the "
              f"{opt.budget - kept} missing")
    started = time.time()
    client = cluster = None
    interrupted = False
    try:
        client, cluster = connect(scheduler, workers, timeout, security)
        n_workers = len(client.scheduler_info()["workers"])
        run_trials(client, opt, store, robust=args.robust, quiet=args.quiet)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        try:
            written = store.close()
        finally:
            for thing in (client, cluster):
                if thing is not None:
                    try:
                        thing.close()
                    except Exception:
                        pass  # the trials are on disk; a failing shutdown must not hide them
    if interrupted:
        print(f"error: interrupted; {len(store.rows)} of {opt.budget} trials are kept in {args.out}: run the same "
              "command with --resume to go on", file=sys.stderr)
        return 130
    seconds = time.time() - started
    counts = {s: sum(r["status"] == s for r in store.rows.values()) for s in ("ok", "infeasible", "error")}
    repeated = sum(bool(r["same_as"]) for r in store.rows.values())
    print(f"optimise {opt.path}: {len(store.rows)} trials ({counts['ok']} ok, {counts['infeasible']} infeasible, "
          f"{counts['error']} error{f'; {repeated} repeated designs, not run again' if repeated else ''}"
          f"{f'; {kept} kept from before' if args.resume else ''}) in {seconds:.1f} s on {n_workers} "
          f"worker{'s' if n_workers != 1 else ''}; {opt.sampler} sampler, seed {opt.seed}, batches of {opt.batch}")
    written += [os.path.join(args.out, SETTINGS_NAME)] + _outputs(opt, store.rows, args)
    for path in written:
        print(f"  wrote {path}")
    if counts["error"]:
        first = next(r for r in sorted(store.rows.values(), key=lambda r: r["trial"]) if r["status"] == "error")
        print(f"  {counts['error']} trials failed (told to the optimiser as failed, not run again); first, trial "
              f"{first['trial']}: {first['error']}")
    if not counts["ok"]:
        print(f"error: no trial of {opt.path} gave a design that can be built and walked ({counts['infeasible']} "
              f"infeasible, {counts['error']} failed), so there is no best design; see {store.path}",
              file=sys.stderr)
        return 1
    return 0


def run_trials(client, opt, store, robust=False, quiet=True):
    """Every trial of ``opt``'s budget that ``store`` lacks, a batch at a time, on ``client``'s cluster.

    Parameters
    ----------
    client : distributed.Client
    opt : Optimisation
    store : TrialStore
        Holds the trials so far (``rows``, by trial number) and takes each new one as its batch ends.
    robust : bool
        Each design at every sample of the file's uncertainty.
    quiet : bool
        No progress bar.

    Raises
    ------
    CosimError
        If a trial kept in ``store`` is not the one the file asks again, or a number named as an objective or
        constraint is not in the command's summary (found on the first complete trial, before it is written).
    """
    from cosim.engine.results import file_sha256
    from cosim.optimise import search
    from cosim.sweep.cli import run_on_cluster

    samples = opt.robust_n if robust else 1
    files = {}
    checked = any(r["status"] == "ok" for r in store.rows.values())
    seen = {}  # each design's first trial: a design asked again is not run again
    for n in sorted(store.rows):
        seen.setdefault(tuple(store.rows[n][v.name] for v in opt.variables), n)
    for b in range(math.ceil(opt.budget / opt.batch)):
        numbers = list(range(b * opt.batch, min(opt.budget, (b + 1) * opt.batch)))
        if all(n in store.rows for n in numbers):
            continue
        asked = search.ask(opt, store.rows, b, numbers)
        todo = []
        for n, (values, attrs) in zip(numbers, asked):
            if n in store.rows:
                if any(store.rows[n][v.name] != values[v.name] for v in opt.variables):
                    raise CosimError(f"trial {n} in {store.path} is not the one the file asks again (another "
                                     "file or seed?); pass another --out or run without --resume")
                continue
            design = tuple(values[v.name] for v in opt.variables)
            todo.append((n, values, attrs, seen.get(design)))
            seen.setdefault(design, n)  # rows are added in trial order: the first is stored before its repeat
        points = []
        for n, values, _, same in todo:
            if same is not None:
                continue
            for k, p in enumerate(opt.points(n, values, robust=robust)):
                p.sample = k
                points.append(p)
                for path in p.files.values():
                    if path not in files:
                        files[path] = _read(path)
                        opt.file_sha256.setdefault(path, file_sha256(path))
        collected = _Collected()
        run_on_cluster(client, opt, points, files, collected, total=opt.budget * samples, quiet=quiet,
                       desc="optimise")
        for n, values, attrs, same in todo:
            if same is not None:
                store.add(search.repeated_row(opt, n, b, attrs, store.rows[same]))
                continue
            runs = [collected.rows[(n, k)] for k in range(samples)]
            if not checked and all(r["status"] == "ok" for r in runs):
                search.check_metrics(opt, runs)  # before any row is written: nothing on a misnamed objective
                checked = True
            store.add(search.trial_row(opt, n, b, values, attrs, runs, search.worst_values(opt, store.rows),
                                       robust))


def _outputs(opt, rows, args):
    """best.json, pareto.csv (several objectives), the figures, the best design's robot file and walk."""
    import csv

    from cosim.engine.results import atomic_outputs, file_sha256, json_text
    from cosim.optimise import figures, search
    from cosim.optimise.store import CSV_NAME, PARQUET_NAME, SETTINGS_NAME
    from cosim.sweep import cli as sweep_cli

    best = search.best(opt, rows)
    front = search.pareto(opt, rows)
    names = [v.name for v in opt.variables]

    def scored(r):
        """The robust trial ``r``'s samples: the values each run took, and its objectives' values."""
        scores = {o.name: r["sampler_attrs"].get(search.SAMPLES_PREFIX + o.name) for o in opt.objectives}
        return [{**v, **{name: s[k] if s else None for name, s in scores.items()}}
                for k, v in enumerate(opt.sample_values({n: r[n] for n in names}, r["trial"]))]

    def described(r):
        return {"trial": r["trial"], "variables": {n: r[n] for n in names},
                "objectives": {o.name: r[o.name] for o in opt.objectives},
                "constraints": {c.name: r.get(c.name, r.get(c.name)) for c in opt.constraints},
                **({"bands": {o.name: {b: r[f"{o.name}.{b}"] for b in ("min", "median", "max")}
                              for o in opt.objectives},
                    "samples": scored(r)} if args.robust else {}),
                "wall_s": r["wall_s"]}

    if best is not None:
        o = opt.objectives[0]
        values = ", ".join(f"{n} = {best[n]:.6g}" if isinstance(best[n], float) else f"{n} = {best[n]}"
                           for n in names)
        scores = ", ".join(f"{x.name} = {best[x.name]:.6g}" for x in opt.objectives)
        print(f"  best: trial {best['trial']}: {values}: {scores}"
              + (f" (the worst of {opt.robust_n} samples)" if args.robust else "")
              + (f"; of the {len(front)} non-dominated, the best by {o.name}" if len(opt.objectives) > 1 else ""))
    kept = [n for n in (CSV_NAME, PARQUET_NAME, SETTINGS_NAME) if os.path.isfile(os.path.join(args.out, n))]
    written = []
    with atomic_outputs(args.out, run="optimise", kept=kept) as target:
        data = {"file": opt.path, "command": opt.command, "budget": opt.budget, "seed": opt.seed,
                "batch": opt.batch, "sampler": opt.sampler, "robust": bool(args.robust),
                "objectives": {o.name: o.direction for o in opt.objectives},
                "constraints": {c.name: {"min": c.low, "max": c.high} for c in opt.constraints},
                "best": described(best) if best is not None else None,
                "pareto": [described(r) for r in front] if len(opt.objectives) > 1 else None,
                "trials": {s: sum(r["status"] == s for r in rows.values()) for s in ("ok", "infeasible", "error")},
                "repeated": sum(bool(r["same_as"]) for r in rows.values()),
                "robust_settings": ({"n": opt.robust_n, "seed": opt.robust_seed,
                                     **{p.param.name: {p.mode: [p.low, p.high]} for p in opt.perturbations}}
                                    if args.robust else None),
                "file_sha256": file_sha256(opt.path), "files_sha256": dict(opt.file_sha256),
                "versions": sweep_cli.versions()}
        with open(target("best.json"), "w") as f:
            f.write(json_text(data))
        written.append("best.json")
        if len(opt.objectives) > 1:
            cols = ["trial", *names, *(o.name for o in opt.objectives)]
            with open(target("pareto.csv"), "w", newline="") as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow(cols)
                for r in front:
                    w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in cols])
            written.append("pareto.csv")
        if not args.no_plot and rows:
            figures.convergence_figure(opt, rows, target("convergence.png"), robust=args.robust)
            written.append("convergence.png")
            if len(opt.objectives) > 1:
                figures.pareto_figure(opt, rows, front, target("pareto.png"))
                written.append("pareto.png")
        if best is not None and opt.command in ("walk", "payload"):
            written += _best_design(opt, best, target, not args.no_plot, args.out)
    return [os.path.join(args.out, n) for n in written]


def _best_design(opt, best, target, plot, out_dir):
    """The best design as a robot file (``best_robot.toml``: ``walk --robot`` takes it) and walked (best_walk.html).

    The file's comment gives the commands that run it as it was scored (the trial's options with ``--robot``;
    start values, which no option sets, named apart).
    """
    import dataclasses
    import shlex

    from cosim.hexapod.robot import robot_toml
    from cosim.jobs import runs, specs

    point = opt.point(best["trial"], {v.name: best[v.name] for v in opt.variables})
    robot = runs.walk_robot(point.spec)
    if point.spec.body_height is not None:
        robot = robot.with_stance(height=point.spec.body_height)
    robot = dataclasses.replace(robot, name=f"best of {os.path.basename(opt.path)}, trial {best['trial']}")
    walk_fields = {f.name for f, _ in specs.options(specs.WalkSpec)}
    # The robot file holds the lengths and the stance; the body mass is the walk's own (payload: what it carries).
    shaped = ("lengths", "robot", "body_height", "foot_radius")
    options = {k: v for k, v in point.options.items() if k in walk_fields and k not in (*shaped, "body_mass")}
    path = os.path.abspath(os.path.join(out_dir, "best_robot.toml"))
    again = os.path.abspath(os.path.join(out_dir, "best"))
    commands = [[*specs.command_line(specs.WalkSpec, {**options, "robot": path}), "--out", f"{again}_walk"]]
    if opt.command == "payload":
        commands.append([*specs.command_line(type(point.spec), {**{k: v for k, v in point.options.items()
                                                                   if k not in shaped}, "robot": path}),
                         "--out", f"{again}_payload"])
    with open(target("best_robot.toml"), "w") as f:
        f.write(f"# The best design of {opt.path}, trial {best['trial']} (python -m cosim optimise), run as it was\n"
                "# scored with:\n")
        for argv in commands:
            f.write(f"#   python -m cosim {shlex.join(str(w) for w in argv)}\n")
        if point.start_values:
            f.write("# and the FMU start values " + ", ".join(f"{k} = {v!r}" for k, v in point.start_values.items())
                    + " (a sweep file's [start_values])\n")
        f.write(robot_toml(robot))
    names = ["best_robot.toml"]
    if plot:
        from cosim.figures.viewer import walk_viewer_writer

        # The walk of the comment's first command: its options, the robot as written.
        res = runs.walk_run(specs.from_user(specs.WalkSpec, options), robot=robot, table=False,
                            start_values=point.start_values or None)
        if walk_viewer_writer(res, lambda name: target("best_walk.html")):
            names.append("best_walk.html")
    return names


def _read(path):
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as exc:
        raise CosimError(f"cannot read {path}: {exc.strerror}") from None
