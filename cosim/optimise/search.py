"""The search: batches of trials asked from a seeded sampler over the history, run as points on the cluster.

Reproducible on any cluster: the trials are asked a batch at a time (the file's ``batch``, not the number of
workers), each batch from a sampler seeded by the file's seed and the batch's number over a study rebuilt
from the trials before it, in trial order. So the same file gives the same trials on one worker or many,
and an optimisation killed mid-batch and resumed asks that batch again as it was first asked, runs only the
trials missing from the journal and goes on as the uninterrupted run would (tests/test_optimise.py).

Optuna is told each trial as a complete one with its objectives, or a failed one (a run that failed is not
run again); a design that cannot be built or walked breaks a constraint (the samplers that take constraints
steer away from it). Its objectives are then the worst the history has (0 if none): a design the optimiser
may not rank above a feasible one.
"""

from __future__ import annotations

import math
import statistics

from cosim.errors import ConfigError, did_you_mean

#: Where Optuna keeps a trial's constraint values, in its system attributes: ``constraints:NAME`` (what
#: ``Trial.set_constraint`` writes and its samplers read: optuna.study._constrained_optimization).
CONSTRAINT_PREFIX = "constraints:"
#: The value an infeasible trial's objective is told as (the worst so far), kept in its sampler attributes: the
#: table leaves the objective blank, as a sweep leaves an infeasible point's metrics.
TOLD_PREFIX = "told:"
#: A robust trial's objective at each of its samples, in sample order, kept in its sampler attributes (best.json).
SAMPLES_PREFIX = "samples:"
#: The constraint every design has: it can be built and walked (a sweep's ``infeasible`` breaks it).
BUILDABLE = "buildable"


def sampler(opt, batch):
    """The Optuna sampler of batch number ``batch``: the file's kind, seeded by its seed and the batch."""
    import warnings

    import optuna

    seed = (opt.seed * 1_000_003 + batch) % (2 ** 32)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # the samplers' own deprecations, not ours to act on
        if opt.sampler == "tpe":
            return optuna.samplers.TPESampler(seed=seed, multivariate=True)
        if opt.sampler == "nsga2":
            return optuna.samplers.NSGAIISampler(seed=seed, population_size=max(4, opt.batch))
        if opt.sampler == "cmaes":
            return optuna.samplers.CmaEsSampler(seed=seed)
        return optuna.samplers.RandomSampler(seed=seed)


def violations(row):
    """The constraint values of a trial's row (by name; <= 0: kept), as its sampler attributes hold them."""
    return {k[len(CONSTRAINT_PREFIX):]: v for k, v in row["sampler_attrs"].items() if k.startswith(CONSTRAINT_PREFIX)}


def study_of(opt, rows, batch):
    """An in-memory study holding the trials of ``rows`` (dicts of the trial table, by trial number) in trial
    order, with batch ``batch``'s sampler.
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(directions=["maximize" if o.direction == "max" else "minimize"
                                            for o in opt.objectives], sampler=sampler(opt, batch))
    dists = distributions(opt)
    for k in sorted(rows):
        row = rows[k]
        params = {v.name: row[v.name] for v in opt.variables}
        attrs = dict(row["sampler_attrs"])
        if row["state"] == "COMPLETE":
            study.add_trial(optuna.trial.create_trial(params=params, distributions=dists, system_attrs=attrs,
                                                      values=[told(row, o.name) for o in opt.objectives]))
        else:
            study.add_trial(optuna.trial.create_trial(params=params, distributions=dists, system_attrs=attrs,
                                                      state=optuna.trial.TrialState.FAIL))
    return study


def told(row, name):
    """The value objective ``name`` of a complete trial's ``row`` was told to the sampler as."""
    return row["sampler_attrs"].get(TOLD_PREFIX + name, row[name])


def distributions(opt):
    """The variables' Optuna distributions, by name."""
    return {v.name: v.distribution() for v in opt.variables}


def ask(opt, rows, batch, numbers):
    """The variables (by name) and sampler attributes of trials ``numbers`` of batch ``batch``, asked over the
    trials of ``rows`` before it. The same history and batch give the same answers.
    """
    study = study_of(opt, {k: r for k, r in rows.items() if k < numbers[0]}, batch)
    if len(study.trials) != numbers[0]:
        raise ConfigError(f"trials before {numbers[0]} are missing from the journal; run without --resume")
    dists = distributions(opt)
    out = []
    for _ in numbers:
        trial = study.ask(dists)
        frozen = study.trials[-1]
        out.append(({v.name: trial.params[v.name] for v in opt.variables}, _jsonable(frozen.system_attrs)))
    return out


def _jsonable(attrs):
    """Sampler attributes as JSON keeps them (tuples as lists; what JSON cannot hold dropped)."""
    import json

    out = {}
    for k, v in attrs.items():
        try:
            out[k] = json.loads(json.dumps(v))
        except (TypeError, ValueError):
            continue
    return out


def trial_row(opt, number, batch, values, attrs, runs, worst, robust):
    """The table row of one trial from the rows of its runs (the design's, or each robust sample's).

    Parameters
    ----------
    opt : Optimisation
    number, batch : int
    values : dict
        The trial's variables.
    attrs : dict
        The sampler's attributes of the trial.
    runs : list of dict
        The worker's rows (:func:`cosim.sweep.worker.run_point`) of its runs.
    worst : dict of str to float
        Per objective, the worst value among the complete feasible trials so far (an infeasible design's).
    robust : bool

    Returns
    -------
    dict
        A row of :func:`cosim.optimise.store.columns`.
    """
    statuses = [r["status"] for r in runs]
    status = "error" if "error" in statuses else ("infeasible" if "infeasible" in statuses else "ok")
    first = next((r for r in runs if r["status"] == status), runs[0])
    row = {"trial": number, "batch": batch, **values, "status": status, "error": first["error"] if status != "ok"
           else "", "wall_s": float(sum(r["wall_s"] for r in runs if math.isfinite(r["wall_s"]))),
           "worker": first["worker"], "same_as": ""}
    kept = {}
    if status == "ok":
        metrics = [r["metrics"] for r in runs]
        for o in opt.objectives:
            band = [m[o.name] for m in metrics]
            row[o.name] = min(band) if o.direction == "max" else max(band)  # the band's worst
            if robust:
                row[f"{o.name}.min"], row[f"{o.name}.median"], row[f"{o.name}.max"] = (
                    min(band), statistics.median(band), max(band))
                attrs = {**attrs, SAMPLES_PREFIX + o.name: [float(v) for v in band]}
        for c in opt.constraints:
            values_c = [m[c.name] for m in metrics]
            per = [c.violation(v) for v in values_c]
            k = max(range(len(per)), key=per.__getitem__)
            if c.name not in {o.name for o in opt.objectives}:
                row[c.name] = values_c[k]  # the sample nearest to breaking it
            kept[c.name] = per[k]
        kept[BUILDABLE] = -1.0
        row["state"] = "COMPLETE"
    elif status == "infeasible":
        for o in opt.objectives:
            row[o.name] = math.nan
            attrs = {**attrs, TOLD_PREFIX + o.name: worst.get(o.name, 0.0)}
        kept = {**{c.name: 0.0 for c in opt.constraints}, BUILDABLE: 1.0}
        row["state"] = "COMPLETE"
    else:
        row["state"] = "FAIL"
    row["sampler_attrs"] = {**attrs, **{CONSTRAINT_PREFIX + k: float(v) for k, v in kept.items()}}
    return row


def repeated_row(opt, number, batch, attrs, first):
    """The row of trial ``number``, a design the sampler asked before as trial ``first`` (a row), which is not run
    again: the runs are deterministic, so its answer is the first one's (NSGA-II's crossover asks many designs
    twice). ``same_as`` names the first; ``wall_s`` is 0; what the sampler is told is the first's answer.
    """
    kept = {k: v for k, v in first["sampler_attrs"].items() if k.startswith((CONSTRAINT_PREFIX, TOLD_PREFIX))}
    return {**first, "trial": number, "batch": batch, "wall_s": 0.0, "worker": "", "same_as": str(first["trial"]),
            "sampler_attrs": {**attrs, **kept}}


def check_metrics(opt, runs):
    """ConfigError unless every objective and constraint is a number the command's summary has (one run's row)."""
    metrics = runs[0]["metrics"]
    for kind, names in (("objective", [o.name for o in opt.objectives]), ("constraint", [c.name for c in
                                                                                       opt.constraints])):
        missing = [n for n in names if n not in metrics]
        if missing:
            raise ConfigError(f"the {kind} {missing[0]!r} is not a number the {opt.command} command writes in its "
                              f"summary; {did_you_mean(missing[0], metrics)}it has {', '.join(sorted(metrics))}")


def worst_values(opt, rows):
    """Per objective, the worst value of the complete feasible trials of ``rows`` (absent: none yet)."""
    out = {}
    for o in opt.objectives:
        values = [r[o.name] for r in rows.values() if r["status"] == "ok" and math.isfinite(r[o.name])]
        if values:
            out[o.name] = min(values) if o.direction == "max" else max(values)
    return out


def pareto(opt, rows):
    """The complete feasible trials no other trial dominates (better or equal in every objective, better in one),
    in trial order; a design asked again (``same_as``) appears once, as its first trial.
    """
    ok = [r for r in rows.values() if r["status"] == "ok" and not r.get("same_as")
          and all(v <= 0 for v in violations(r).values())]
    keys = [[o.sign * r[o.name] for o in opt.objectives] for r in ok]
    front = []
    for i, a in enumerate(keys):
        if not any(all(b[j] >= a[j] for j in range(len(a))) and any(b[j] > a[j] for j in range(len(a)))
                   for b in keys):
            front.append(ok[i])
    return sorted(front, key=lambda r: r["trial"])


def best(opt, rows):
    """The best complete trial that keeps every constraint, by the first objective (ties: the earlier), or None."""
    front = pareto(opt, rows)
    if not front:
        return None
    o = opt.objectives[0]
    return max(front, key=lambda r: (o.sign * r[o.name], -r["trial"]))
