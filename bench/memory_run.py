"""Peak memory of one long master run, measured in a fresh process.

    python bench/memory_run.py --fmu fmus/HexapodLeg.fmu --duration 60 --step 0.001

Prints one JSON object: the peak resident set size of the process after the
run (getrusage ru_maxrss, and VmHWM from /proc), the resident size before
the run (after imports), and what the run keeps: every Results field must be
a numpy array (no Python lists of per-step objects), with their total size.
Run by bench/run_bench.py; a fresh process keeps the other measurements'
memory out of the figure.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import loops  # noqa: E402
import numpy as np  # noqa: E402

from cosim.engine import master
from cosim.fmi import leg_fmu


def _proc_status_kib(field):
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fmu", required=True)
    p.add_argument("--duration", type=float, default=60.0, help="simulated time, s")
    p.add_argument("--step", type=float, default=1e-3, help="communication step, s")
    args = p.parse_args()

    # Load everything the run needs once, so the baseline holds the libraries.
    leg_fmu.fmu_defaults(args.fmu)
    import fmpy.fmi3  # noqa: F401

    rss_before = _proc_status_kib("VmRSS")
    peak_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    # The master's default controller, built here so its own per-step state can be inspected.
    controller = master.make_controller(None, leg_fmu.leg_from_fmu(args.fmu), args.step)
    res = master.simulate(args.fmu, loops.make_scenario(args.duration), step=args.step, duration=args.duration,
                          controller=controller)
    peak_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    # Python lists a controller keeps per step (the closed controller's log): entries and bytes.
    log = getattr(controller, "log", None) or {}
    lists = {k: v for k, v in log.items() if isinstance(v, list)}
    log_bytes = sum(sys.getsizeof(v) + sum(sys.getsizeof(x) for x in v) for v in lists.values())
    arrays = {"time": res.time, "q": res.q, "qdot_cmd": res.qdot_cmd, "foot_des": res.foot_des,
              "foot": res.foot, "knee": res.knee, "ankle": res.ankle, "det_Jv": res.det_Jv,
              **{f"outputs.{k}": v for k, v in res.outputs.items()}}
    not_arrays = [k for k, v in arrays.items() if not isinstance(v, np.ndarray)]
    print(json.dumps({
        "duration_s": args.duration,
        "step_s": args.step,
        "rows": int(len(res.time)),
        "controller": res.meta.get("controller"),
        "peak_rss_mib": peak_after / 1024.0,
        "vm_hwm_mib": (_proc_status_kib("VmHWM") or 0) / 1024.0,
        "rss_before_run_mib": (rss_before or 0) / 1024.0,
        "peak_before_run_mib": peak_before / 1024.0,
        "results_arrays_mib": sum(v.nbytes for v in arrays.values() if isinstance(v, np.ndarray)) / 2**20,
        "results_all_numpy_arrays": not not_arrays,
        "results_not_arrays": not_arrays,
        "controller_python_list_entries": sum(len(v) for v in lists.values()),
        "controller_python_lists_mib": log_bytes / 2**20,
        # The same log kept as numpy arrays (the closed controller's SignalLog): their bytes.
        "controller_log_arrays_mib": sum(v.nbytes for v in log.values() if isinstance(v, np.ndarray)) / 2**20,
    }))


if __name__ == "__main__":
    main()
