"""Results of a co-simulation run: arrays, summary, and atomic file output.

Arrays follow one convention: rows are communication points (time), columns
are signals; every quantity is in SI units (s, rad, rad/s, m).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import sys
import tempfile
from dataclasses import dataclass, field

import numpy as np

from cosim.errors import CosimError
from cosim.fmi.fmu import FileCache
from cosim.leg.kinematics import row_norms

#: Columns of results.csv, in order.
CSV_COLUMNS = (
    "time",
    "q_1", "q_2", "q_3",
    "qdot_cmd_1", "qdot_cmd_2", "qdot_cmd_3",
    "foot_x_des", "foot_y_des", "foot_z_des",
    "foot_x", "foot_y", "foot_z",
)

#: Joint origins for drawing the leg, after the standard columns.
JOINT_COLUMNS = ("knee_x", "knee_y", "knee_z", "ankle_x", "ankle_y", "ankle_z")


@dataclass
class Results:
    """One run, one row per communication point.

    Attributes
    ----------
    time : 1D array, shape (N,), s
    q : 2D array, shape (N, 3), rad -- joint angles read from the FMU
    qdot_cmd : 2D array, shape (N, 3), rad/s -- commands applied from each point on
    foot_des : 2D array, shape (N, 3), m -- desired foot position
    foot : 2D array, shape (N, 3), m -- foot position read from the FMU
    knee, ankle : 2D arrays, shape (N, 3), m -- joint origins read from the FMU
    det_Jv : 1D array, shape (N,), m^3 -- det J_v at the sensed angles
    meta : dict -- scenario, step, FMU path and hash, lengths, controller
        (its name), and ``controller_report`` for a controller that reports
        (where damping and limits were active, what they cost)
    outputs : dict of str to 1D array, shape (N,) -- every other Float64
        output of the FMU, by its FMU name and in its FMU unit, then the
        controller's per-step signals (``ctrl_*``, closed controller only);
        written to results.csv after the standard columns
    """

    time: np.ndarray
    q: np.ndarray
    qdot_cmd: np.ndarray
    foot_des: np.ndarray
    foot: np.ndarray
    knee: np.ndarray
    ankle: np.ndarray
    det_Jv: np.ndarray
    meta: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)

    @property
    def error(self):
        """Foot tracking error |foot - foot_des| per point, shape (N,), in m."""
        return row_norms(self.foot - self.foot_des)

    def summary(self):
        """Headline figures of the run (SI units), as a dict."""
        err = self.error
        return {
            "scenario": self.meta.get("scenario"),
            "controller": self.meta.get("controller"),
            "steps": int(len(self.time) - 1),
            "step_s": self.meta.get("step"),
            "duration_s": float(self.time[-1]),
            "max_error_m": float(err.max()),
            "final_error_m": float(err[-1]),
            "min_abs_det_Jv_m3": float(np.min(np.abs(self.det_Jv))),
            "max_abs_qdot_rad_s": float(np.max(np.abs(self.qdot_cmd))),
            **self._controller_summary(),
            **self._servo_summary(),
        }

    def _servo_summary(self):
        """Torques and saturation of a dynamic leg (FMU outputs tau_i, sat_i, qd_i); {} for the ideal leg."""
        out = self.outputs
        if not all(f"tau_{j}" in out for j in (1, 2, 3)):
            return {}
        s = {"peak_torque_N_m": [float(np.max(np.abs(out[f"tau_{j}"]))) for j in (1, 2, 3)]}
        if all(f"sat_{j}" in out for j in (1, 2, 3)):
            s["time_at_torque_limit"] = [float(np.mean(np.asarray(out[f"sat_{j}"]) > 0.5)) for j in (1, 2, 3)]
        if all(f"qd_{j}" in out for j in (1, 2, 3)) and len(self.time) > 1:
            # Command k is held over [t_k, t_k+1]: compare it with the speed reached at t_k+1.
            qd = np.column_stack([out[f"qd_{j}"] for j in (1, 2, 3)])
            s["max_joint_speed_error_rad_s"] = float(np.max(np.abs(qd[1:] - self.qdot_cmd[:-1])))
        return s

    def _controller_summary(self):
        """What a controller with a report (the closed one) says about damping and limits; {} otherwise."""
        rep = self.meta.get("controller_report")
        if not rep:
            return {}
        step = self.meta.get("step") or 0.0
        return {
            "damped_steps": rep["damped_steps"],
            "damped_time_s": rep["damped_steps"] * step,
            "damped_intervals_s": rep["damped_intervals_s"],
            "max_damping_m_rad": rep["max_damping_m_rad"],
            "velocity_deficit_integral_m": rep["velocity_deficit_integral_m"],
            "max_error_while_damped_m": rep.get("max_error_while_damped_m"),
            "speed_limited_steps": rep["speed_limited_steps"],
            "angle_limited_steps": rep["angle_limited_steps"],
        }

    def summary_text(self):
        """The summary as a person reads it (mm, mm^3, degrees)."""
        s = self.summary()
        lines = [
            f"scenario {s['scenario']}, controller {s['controller']}: "
            f"{s['steps']} steps of {1e3 * s['step_s']:g} ms, {s['duration_s']:.3f} s",
            f"  max tracking error    {1e3 * s['max_error_m']:.6f} mm",
            f"  final tracking error  {1e3 * s['final_error_m']:.6f} mm",
            f"  smallest |det J_v|    {1e9 * s['min_abs_det_Jv_m3']:.1f} mm^3 ({s['min_abs_det_Jv_m3']:.4e} m^3)",
            f"  largest joint speed   {s['max_abs_qdot_rad_s']:.4f} rad/s ({np.rad2deg(s['max_abs_qdot_rad_s']):.2f} deg/s)",
        ]
        if "damped_steps" in s:
            where = ", ".join(f"{a:.3f}-{b:.3f}" for a, b in s["damped_intervals_s"][:4])
            more = len(s["damped_intervals_s"]) - 4
            where += f" (+{more} more)" if more > 0 else ""
            lines.append(f"  damping active        {s['damped_steps']} steps ({s['damped_time_s']:.3f} s)"
                         + (f" at t = {where} s, lambda up to {1e3 * s['max_damping_m_rad']:.3f} mm/rad" if where else ""))
            if s["damped_steps"]:
                lines.append(f"  tracking cost         {1e3 * s['velocity_deficit_integral_m']:.4f} mm of foot motion "
                             f"given up, max error while damped {1e3 * s['max_error_while_damped_m']:.4f} mm")
            lines.append(f"  limits active         speed {s['speed_limited_steps']} steps, "
                         f"joint angle {s['angle_limited_steps']} steps")
        if "peak_torque_N_m" in s:
            joints = ("hip", "knee", "ankle")
            lines.append("  peak torque           " + ", ".join(
                f"{n} {t:.4f}" for n, t in zip(joints, s["peak_torque_N_m"])) + " N.m")
            if "time_at_torque_limit" in s:
                lines.append("  time at the limit     " + ", ".join(
                    f"{n} {100 * f:.1f} %" for n, f in zip(joints, s["time_at_torque_limit"])) + " (stall torque)")
            if "max_joint_speed_error_rad_s" in s:
                lines.append(f"  joint speed shortfall {s['max_joint_speed_error_rad_s']:.4f} rad/s at most "
                             "(command vs sensed speed)")
            if any(f > 0 for f in s.get("time_at_torque_limit", ())):
                lines.append(f"  servos saturated: the leg lags the path; foot tracking error up to "
                             f"{1e3 * s['max_error_m']:.3f} mm")
        return "\n".join(lines)

    @property
    def columns(self):
        """Names of the CSV columns: :data:`CSV_COLUMNS`, the joint origins, then the extra FMU outputs."""
        return CSV_COLUMNS + JOINT_COLUMNS + tuple(self.outputs)

    def table(self):
        """The CSV columns as one 2D array, shape (N, len(columns))."""
        extra = [np.asarray(v)[:, None] for v in self.outputs.values()]
        return np.column_stack([self.time, self.q, self.qdot_cmd, self.foot_des, self.foot,
                                self.knee, self.ankle, *extra])


def read_csv(path):
    """Read a results.csv into a dict of column name -> 1D array."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: np.asarray(data[name]) for name in data.dtype.names}


def csv_text(results):
    """results.csv content: header line, then %.17g rows (round-trips float64 exactly)."""
    import io

    buf = io.StringIO()
    np.savetxt(buf, results.table(), delimiter=",", fmt="%.17g", header=",".join(results.columns), comments="")
    return buf.getvalue()


def file_sha256(path):
    """Hex SHA-256 of a file, for recording which FMU produced a result.

    Kept per process by the file's identity (:class:`cosim.fmi.fmu.FileCache`),
    so a sweep's points do not hash the same FMU again; a rebuilt file is hashed anew.
    """
    return _SHA256(path)


def _hash_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


_SHA256 = FileCache(_hash_file, kept=64)


#: The list of the files a run wrote into its output directory (hidden; see :func:`atomic_outputs`).
MANIFEST = ".cosim-outputs.json"


@contextlib.contextmanager
def atomic_outputs(out_dir, run=None, kept=()):
    """Collect output files under temporary names; rename them all only on success.

    Yields a function ``target(name) -> temporary path``; write each file to
    the path it returns. If the block raises, no file of the run appears in
    ``out_dir`` and the temporaries are removed.

    With ``run`` (the command, e.g. ``"walk"``) the directory is the run's:
    once its files are in place, the files an earlier run listed in the
    directory's :data:`MANIFEST` that this run did not write are removed
    (a walk without --no-plot, then one with it, leaves no figures of the
    first), and the manifest lists this run's. Files no run of ours listed
    are never touched. ``kept``: names the run wrote itself beside the block
    (a sweep's tables), kept and listed too. Without ``run`` (a single file
    written into a shared directory: the URDF, INTERFACES.md) no manifest is read or written.
    """
    check_out_dir(out_dir)
    try:
        os.makedirs(out_dir, exist_ok=True)
        staging = tempfile.mkdtemp(prefix=".partial-", dir=out_dir)
    except OSError as exc:
        raise CosimError(f"cannot write to the output directory {out_dir}: {exc.strerror}; "
                         "pass a writable directory with --out") from exc
    names = []

    def target(name):
        names.append(name)
        return os.path.join(staging, name)

    try:
        try:
            yield target
            for name in names:
                os.replace(os.path.join(staging, name), os.path.join(out_dir, name))
            if run is not None:
                _replace_manifest(out_dir, run, [*kept, *names])
        except OSError as exc:
            # A full disk, or a directory where an output file should go: one line, not a traceback.
            where = exc.filename2 or exc.filename or out_dir
            raise CosimError(f"cannot write {where}: {exc.strerror}; free the space or pass another --out") from exc
    finally:
        for name in os.listdir(staging):
            os.remove(os.path.join(staging, name))
        os.rmdir(staging)


def _replace_manifest(out_dir, run, names):
    """Remove the files of the earlier run listed in ``out_dir``'s manifest that are not in ``names``; list ``names``."""
    path = os.path.join(out_dir, MANIFEST)
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
        earlier, before = data.get("files", []), data.get("command")
    except (OSError, ValueError, AttributeError):
        earlier, before = [], None  # none, or not ours to read: remove nothing
    removed = []
    for name in sorted(set(earlier) - set(names), key=str):
        # Only plain names of files in this directory (a hand-edited manifest cannot reach further).
        if isinstance(name, str) and name == os.path.basename(name) and name not in ("", ".", "..", MANIFEST):
            stale = os.path.join(out_dir, name)
            if os.path.isfile(stale) and not os.path.islink(stale):
                os.remove(stale)
                removed.append(name)
    if removed and before != run:
        # Another command's results gone from under the user: say so (a run again of the same command is expected
        # to replace its own).
        print(f"note: removed {len(removed)} file{'s' if len(removed) > 1 else ''} of the earlier {before} run in "
              f"{out_dir} ({', '.join(removed[:4])}{', ...' if len(removed) > 4 else ''}): a directory holds one "
              "run's results", file=sys.stderr)
    partial = f"{path}.{os.getpid()}.partial"
    with open(partial, "w", encoding="utf-8") as f:
        json.dump({"command": run, "files": sorted(set(names))}, f, indent=2)
        f.write("\n")
    os.replace(partial, path)


def check_out_dir(out_dir):
    """Raise CosimError unless ``out_dir`` is, or can be made as, a writable directory.

    Called before a long run, so a bad ``--out`` fails at once and creates nothing.
    """
    path = os.path.abspath(os.fspath(out_dir))
    if os.path.exists(path) and not os.path.isdir(path):
        raise CosimError(f"the output directory {out_dir} is a file, not a directory; pass another --out")
    parent = path
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise CosimError(f"cannot make the output directory {out_dir}: {parent} is a file; pass another --out")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CosimError(f"cannot write to the output directory {out_dir}: {parent} is not writable; "
                         "pass a writable directory with --out")


def write_results(results, out_dir, writers=(), run=None):
    """Write results.csv, summary.json and whatever ``writers`` add, atomically: all of it or nothing.

    Parameters
    ----------
    results : Results
    out_dir : str or path-like
        The output directory (made if missing).
    writers : iterable of callables
        Each ``writer(results, target) -> list of file names`` writes its
        files through ``target(name) -> path`` (e.g. the figures of
        :func:`cosim.figures.run_writers`); if one raises, nothing is written.
    run : str, optional
        The command: the directory is then the run's (:func:`atomic_outputs`).

    Returns
    -------
    list of str
        The paths written.
    """
    with atomic_outputs(out_dir, run=run) as target:
        with open(target("results.csv"), "w") as f:
            f.write(csv_text(results))
        with open(target("summary.json"), "w") as f:
            f.write(json_text({"summary": results.summary(), "meta": results.meta}))
        names = ["results.csv", "summary.json"]
        for writer in writers:
            names += writer(results, target)
    return [os.path.join(out_dir, n) for n in names]


def has_torques(results):
    """Whether the run comes from an FMU with actuator torque outputs tau_1..tau_3 (a dynamic leg)."""
    return all(f"tau_{j}" in results.outputs for j in (1, 2, 3))


def json_text(obj, indent=2):
    """``obj`` as strict JSON text (numpy arrays and scalars as lists and numbers; NaN and infinities as null).

    Python's json writes NaN and -Infinity, which are not JSON: a margin of -inf mm (no foot down) broke every
    other reader of summary.json. A number that is not finite is null here, and the text ends with a newline.
    """
    return json.dumps(_finite(obj), indent=indent, default=jsonable, allow_nan=False) + "\n"


def _finite(x):
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, np.ndarray):
        return _finite(x.tolist())
    if isinstance(x, (float, np.floating)):
        return float(x) if np.isfinite(x) else None
    return x


def jsonable(x):
    """``json.dump`` default: numpy arrays and scalars as plain lists and numbers."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(type(x).__name__)
