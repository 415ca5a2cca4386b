"""The trials of an optimisation on disk: ``trials.csv`` written a row at a time as trials finish, then the rest.

``trials.csv`` is the journal: one line per finished trial, appended and flushed as it arrives, so whatever
stops the optimisation (Ctrl-C, a killed client) leaves every finished trial readable, and ``--resume`` reads
it back (a line cut short by a kill is dropped: that trial runs again). ``trials.parquet`` holds the same rows,
in trial order, once the optimisation ends or is interrupted.

Columns: ``trial`` (its number, 0-based), ``batch``, the variables under their names, ``status`` (``ok``,
``infeasible``, ``error``: as a sweep's points), ``state`` (what the optimiser was told: ``COMPLETE`` or
``FAIL``), ``error`` (one line), ``wall_s`` (the trial's runs together), ``worker``, ``same_as`` (the earlier
trial whose design this one repeats, whose answer it took without running: empty when it ran), the objectives and the
constraints' numbers under their names (with ``--robust`` each objective's band: ``NAME.min``,
``NAME.median``, ``NAME.max``; the objective's own column is the band's worst), and ``sampler_attrs`` (what
the sampler kept of the trial, JSON: how a resumed optimisation asks as the uninterrupted one would).
"""

from __future__ import annotations

import csv
import json
import math
import os

from cosim.errors import ConfigError, CosimError

CSV_NAME = "trials.csv"
PARQUET_NAME = "trials.parquet"
#: Beside the journal: the settings that fixed its trials (the file's, ``--robust``), for ``--resume`` to compare.
SETTINGS_NAME = "optimisation.json"
FIXED = ("status", "state", "error", "wall_s", "worker", "same_as")


def columns(opt, robust):
    """The table's columns, in order (see the module docstring)."""
    bands = [f"{o.name}.{b}" for o in opt.objectives for b in ("min", "median", "max")] if robust else []
    return (["trial", "batch", *(v.name for v in opt.variables), *FIXED, *(o.name for o in opt.objectives), *bands,
             *(c.name for c in opt.constraints if c.name not in {o.name for o in opt.objectives}), "sampler_attrs"])


class TrialStore:
    """Trials of one optimisation, appended to ``out_dir/trials.csv`` as they finish.

    Parameters
    ----------
    out_dir : str
    opt : cosim.optimise.spec.Optimisation
    robust : bool
    resume : bool
        Keep the trials of an earlier run of this optimisation in ``out_dir`` (:attr:`rows`).
    """

    def __init__(self, out_dir, opt, robust, resume):
        self.out_dir, self.opt = out_dir, opt
        self.columns = columns(opt, robust)
        self.path = os.path.join(out_dir, CSV_NAME)
        self.rows = {}
        self._file = None
        self.settings = json.loads(json.dumps({**opt.settings, "robust": bool(robust)}, sort_keys=True,
                                              default=str))
        if resume and os.path.isfile(self.path):
            self._check_settings()
            self._read()

    def _check_settings(self):
        path = os.path.join(self.out_dir, SETTINGS_NAME)
        try:
            with open(path) as f:
                kept = json.load(f)
        except (OSError, ValueError):
            kept = None
        if kept != self.settings:
            keys = _differing(kept or {}, self.settings)
            what = f"differs in {', '.join(keys)}" if kept is not None else f"has no readable {SETTINGS_NAME}"
            raise ConfigError(f"{self.path} holds the trials of another optimisation (the file {what}); run the "
                              "file it was made with, or pass another --out or run without --resume")

    def _read(self):
        with open(self.path, "rb+") as f:  # a line cut short by a kill: dropped, its trial runs again
            data = f.read()
            if data and not data.endswith(b"\n"):
                f.truncate(data.rfind(b"\n") + 1)
        with open(self.path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if header != self.columns:
                raise ConfigError(f"{self.path} holds the trials of another optimisation (other variables, "
                                  "objectives or --robust); pass another --out or run without --resume")
            for line in reader:
                if len(line) == len(header):
                    row = self._parse(dict(zip(header, line)))
                    self.rows[row["trial"]] = row

    def _parse(self, rec):
        row = {"trial": int(rec["trial"]), "batch": int(rec["batch"])}
        for v in self.opt.variables:
            text = rec[v.name]
            if v.kind == "categorical":
                row[v.name] = next((c for c in v.choices if str(c) == text), text)
            else:
                row[v.name] = int(text) if v.kind == "int" else float(text)
        for k in FIXED:
            row[k] = float(rec[k]) if k == "wall_s" else rec[k]
        for k in self.columns[len(self.opt.variables) + 2 + len(FIXED):-1]:
            row[k] = math.nan if rec[k] == "" else float(rec[k])
        row["sampler_attrs"] = json.loads(rec["sampler_attrs"] or "{}")
        return row

    def add(self, row):
        """Append one finished trial's ``row`` (a dict of :attr:`columns`) to the journal, flushed."""
        if self._file is None:
            try:
                os.makedirs(self.out_dir, exist_ok=True)
                keep = bool(self.rows)
                self._file = open(self.path, "a" if keep else "w", newline="")
                self._writer = csv.writer(self._file, lineterminator="\n")
                if not keep:
                    tmp = os.path.join(self.out_dir, f".{SETTINGS_NAME}.partial")
                    with open(tmp, "w") as f:
                        json.dump(self.settings, f, indent=1, sort_keys=True)
                    os.replace(tmp, os.path.join(self.out_dir, SETTINGS_NAME))
                    self._writer.writerow(self.columns)
                    for stale in (PARQUET_NAME,):
                        if os.path.exists(os.path.join(self.out_dir, stale)):
                            os.remove(os.path.join(self.out_dir, stale))
            except OSError as exc:
                raise CosimError(f"cannot write {self.path}: {exc.strerror}; pass another --out") from None
        self._writer.writerow([_text(row.get(c)) if c != "sampler_attrs" else json.dumps(row[c], sort_keys=True)
                               for c in self.columns])
        self._file.flush()
        self.rows[row["trial"]] = row

    def close(self):
        """Close the journal and write trials.parquet (every row, in trial order); returns the paths written."""
        if self._file is not None:
            self._file.close()
            self._file = None
        if not self.rows:
            return []
        import pyarrow as pa
        import pyarrow.parquet as pq

        rows = [self.rows[k] for k in sorted(self.rows)]
        table = pa.Table.from_pylist([{c: (json.dumps(r[c], sort_keys=True) if c == "sampler_attrs" else r.get(c))
                                       for c in self.columns} for r in rows])
        tmp = os.path.join(self.out_dir, f".{PARQUET_NAME}.partial")
        pq.write_table(table, tmp)
        os.replace(tmp, os.path.join(self.out_dir, PARQUET_NAME))
        return [self.path, os.path.join(self.out_dir, PARQUET_NAME)]


def _differing(a, b, prefix=""):
    """The dotted keys at which the nested dicts ``a`` and ``b`` differ, sorted (``options.speed``)."""
    out = []
    for k in sorted(set(a) | set(b)):
        x, y = a.get(k), b.get(k)
        if isinstance(x, dict) and isinstance(y, dict):
            out += _differing(x, y, f"{prefix}{k}.")
        elif x != y:
            out.append(f"{prefix}{k}")
    return out


def _text(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)
