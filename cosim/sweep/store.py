"""The sweep's table on disk, written as points finish.

``sweep.csv`` is the journal: one line per finished point, appended and
flushed as the point arrives, so whatever stops the sweep (Ctrl-C, a killed
client) leaves every finished row readable; ``--resume`` reads it back.
``sweep.parquet`` is streamed in row groups to a hidden file and renamed
into place when the sweep ends or is interrupted (a Parquet file is only
readable once its footer is written). Both hold the same rows, in the order
points finished; the ``point`` column gives their order in the sweep.

Columns: ``point``, ``key`` (the ``--resume`` identity), the parameters,
``status`` (``ok``; ``infeasible``: a design that cannot stand or walk,
out of reach or past a joint limit; ``error``: the run failed), ``error`` (one line), ``wall_s``,
``worker``, then the metrics (float64, SI units; empty/null where a run
has no such number).
"""

from __future__ import annotations

import csv
import math
import os

from cosim.errors import ConfigError, CosimError

CSV_NAME = "sweep.csv"
PARQUET_NAME = "sweep.parquet"
META_NAME = "sweep.json"
FIXED = ("status", "error", "wall_s", "worker")
#: Rows buffered before a Parquet row group is written.
ROW_GROUP = 256


def param_types(sweep):
    """Column type per parameter: ``"int64"``, ``"float64"``, ``"bool"`` or ``"string"``."""
    out = {}
    for p in sweep.parameters:
        vals = [pt.values[p.name] for pt in sweep.points]
        if all(isinstance(v, bool) for v in vals):
            out[p.name] = "bool"
        elif all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
            out[p.name] = "int64"
        elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            out[p.name] = "float64"
        else:
            out[p.name] = "string"
    return out


class SweepStore:
    """Rows of one sweep, appended to ``out_dir/sweep.csv`` and ``sweep.parquet`` as they come.

    Parameters
    ----------
    out_dir : str
    sweep : cosim.sweep.spec.Sweep
    resume : bool
        Keep the rows of an earlier run of this sweep in ``out_dir``; without
        it, an earlier table there is replaced when the first row arrives.

    Attributes
    ----------
    done : dict of str to dict
        Rows already on disk, by point key (from the earlier run, with ``resume``).
    """

    def __init__(self, out_dir, sweep, resume=False):
        self.out_dir = out_dir
        self.sweep = sweep
        self.types = param_types(sweep)
        self.params = [p.name for p in sweep.parameters]
        self.metrics = list(sweep.keep) if sweep.keep else None
        self.done = {}
        self.new_rows = 0
        #: Rows per status (ok, infeasible, error), the earlier run's kept rows included.
        self.counts = {}
        self._pending = []   # rows waiting for the metric columns (the first ok row names them)
        self._ready = False
        self._csv = None
        self._writer = None
        self._pq = None
        self._pq_rows = []
        self._csv_path = os.path.join(out_dir, CSV_NAME)
        self._pq_tmp = os.path.join(out_dir, f".{PARQUET_NAME}.partial")
        if resume:
            self._read_existing()

    # -- reading back -------------------------------------------------------------
    def _read_existing(self):
        path = self._csv_path
        if not os.path.isfile(path):
            return
        _drop_torn_line(path)
        by_key = {p.key: p for p in self.sweep.points}
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if header is None:
                return
            fixed = ["point", "key", *self.params, *FIXED]
            if header[:len(fixed)] != fixed:
                raise ConfigError(f"{path} has the columns of another sweep; pass another --out or run "
                                  "without --resume to start over")
            metrics = header[len(fixed):]
            if self.metrics is not None and metrics != self.metrics:
                raise ConfigError(f"{path} keeps other metrics than the sweep file; pass another --out or run "
                                  "without --resume to start over")
            self.metrics = metrics
            self._ready = True
            for line in reader:
                if len(line) != len(header):
                    continue
                rec = dict(zip(header, line))
                point = by_key.get(rec["key"])
                if point is None:
                    raise ConfigError(f"{path} holds point {rec['key']} that this sweep file does not have "
                                      "(the file changed since); pass another --out or run without --resume")
                row = self._row(point, {"status": rec["status"], "error": rec["error"],
                                        "wall_s": float(rec["wall_s"]), "worker": rec["worker"],
                                        "metrics": {m: _float(rec[m]) for m in metrics}})
                self.done[point.key] = row
                self._count(row["status"])

    # -- writing ------------------------------------------------------------------
    def add(self, point, result):
        """Write the row of ``point`` (a spec Point) from a worker's ``result`` (see worker.run_point).

        Nothing reaches the disk before the first successful point: it
        names the metric columns (or shows a ``keep`` name the run lacks,
        which is then an error with nothing written).
        """
        self._count(result["status"])
        if not self._ready:
            if result["status"] != "ok":
                self._pending.append((point, result))
                return
            self._settle(result["metrics"])
        self._write(self._row(point, result))

    def _count(self, status):
        self.counts[status] = self.counts.get(status, 0) + 1

    def _settle(self, metrics):
        if self.sweep.keep:
            missing = [m for m in self.sweep.keep if m not in metrics]
            if missing:
                raise ConfigError(f"the metric {missing[0]!r} is not in the run's summary; it has "
                                  f"{', '.join(metrics)}")
        else:
            self.metrics = list(metrics)
        self._ready = True
        self._open()
        for p, r in self._pending:
            self._write(self._row(p, r))
        self._pending = []

    def _row(self, point, result):
        row = {"point": point.index, "key": point.key}
        for name in self.params:
            v = point.values[name]
            row[name] = str(v) if self.types[name] == "string" else v
        row.update({k: result[k] for k in FIXED})
        for m in self.metrics or ():
            row[m] = float(result["metrics"].get(m, math.nan))
        return row

    @property
    def columns(self):
        """Column names, in order: point, key, the parameters, status, error, wall_s, worker, the metrics."""
        return ["point", "key", *self.params, *FIXED, *(self.metrics or ())]

    def _open(self):
        if self._csv is not None:
            return
        try:
            os.makedirs(self.out_dir, exist_ok=True)
            keep = bool(self.done)
            self._csv = open(self._csv_path, "a" if keep else "w", newline="")
            self._writer = csv.writer(self._csv, lineterminator="\n")
            if not keep:
                self._writer.writerow(self.columns)
                self._csv.flush()
            for path in (os.path.join(self.out_dir, PARQUET_NAME), os.path.join(self.out_dir, META_NAME)):
                if not keep and os.path.exists(path):
                    os.remove(path)  # an earlier sweep's table, replaced by this one
        except OSError as exc:
            raise CosimError(f"cannot write {self._csv_path}: {exc.strerror}; pass another --out") from None
        self._pq_rows = list(self.done.values())

    def _write(self, row):
        self._open()
        self._writer.writerow([_text(row[c]) for c in self.columns])
        self._csv.flush()
        self.new_rows += 1
        self._pq_rows.append(row)
        if len(self._pq_rows) >= ROW_GROUP:
            self._flush_parquet()

    def _schema(self):
        import pyarrow as pa

        types = {"int64": pa.int64(), "float64": pa.float64(), "bool": pa.bool_(), "string": pa.string()}
        fields = [pa.field("point", pa.int64()), pa.field("key", pa.string())]
        fields += [pa.field(n, types[self.types[n]]) for n in self.params]
        fields += [pa.field("status", pa.string()), pa.field("error", pa.string()),
                   pa.field("wall_s", pa.float64()), pa.field("worker", pa.string())]
        fields += [pa.field(m, pa.float64()) for m in self.metrics or ()]
        return pa.schema(fields)

    def _flush_parquet(self):
        import pyarrow as pa
        import pyarrow.parquet as pq

        if self._pq is None:
            self._pq = pq.ParquetWriter(self._pq_tmp, self._schema())
        if self._pq_rows:
            self._pq.write_table(pa.Table.from_pylist(self._pq_rows, schema=self._schema()))
        self._pq_rows = []

    def close(self, meta, keep_pending=True):
        """Finish both tables and write ``sweep.json`` (``meta``, JSON-able); return the paths written.

        With ``keep_pending``, a sweep whose every point failed before any row
        was written still gets its rows: the metric columns are then those of
        ``keep`` or none. Without it those rows are dropped.
        """
        import pyarrow.parquet as pq

        if not self._ready and self._pending and keep_pending:
            # Every point so far failed: the rows still go to disk, with the metrics of keep or none.
            self.metrics = list(self.sweep.keep or ())
            self._ready = True
            self._open()
            for p, r in self._pending:
                self._write(self._row(p, r))
            self._pending = []
        if self._csv is None and self.done:
            self._open()
        if self._csv is None:
            return []
        self._csv.close()
        self._flush_parquet()
        from cosim.engine.results import json_text

        meta_json = json_text(meta).rstrip("\n")
        self._pq.close()
        # The metadata rides in the Parquet file too, so the table alone says where it came from.
        table = pq.read_table(self._pq_tmp)
        table = table.replace_schema_metadata({b"cosim.sweep": meta_json.encode()})
        pq.write_table(table, self._pq_tmp)
        os.replace(self._pq_tmp, os.path.join(self.out_dir, PARQUET_NAME))
        meta_path = os.path.join(self.out_dir, META_NAME)
        with open(meta_path + ".partial", "w") as f:
            f.write(meta_json + "\n")
        os.replace(meta_path + ".partial", meta_path)
        return [self._csv_path, os.path.join(self.out_dir, PARQUET_NAME), meta_path]


def read_table(out_dir):
    """The rows of a finished sweep in ``out_dir`` (sweep.parquet), as a pyarrow Table."""
    import pyarrow.parquet as pq

    return pq.read_table(os.path.join(out_dir, PARQUET_NAME))


def _text(v):
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)  # repr round-trips a float64 exactly
    return str(v)


def _float(text):
    return math.nan if text == "" else float(text)


def _drop_torn_line(path):
    """Cut a last line without its newline: the client was killed while writing it."""
    with open(path, "rb+") as f:
        data = f.read()
        if data and not data.endswith(b"\n"):
            f.truncate(data.rfind(b"\n") + 1)
