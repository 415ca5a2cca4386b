"""Command line: ``python -m cosim simulate ...``, ``walk``, ``payload``, ``design``, ``kinematics`` and more.

Each command that runs something takes its options from the fields of its
spec (:mod:`cosim.jobs.specs`): :func:`cosim.app.options.add_options`
makes the options, :func:`cosim.app.options.spec_of` the spec from
what was parsed; what only chooses the outputs (``--out``, ``--no-plot``,
...) is added here. Errors the user can fix print one line, ``error: ...``,
and exit with status 2; nothing half-written is left behind.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from cosim.app.options import add_options, given, spec_of
from cosim.errors import CosimError
from cosim.jobs import specs
from cosim.jobs.commandline import OneLineParser, guarded

__all__ = ["build_parser", "main", "guarded", "DEFAULT_OUT"]

DEFAULT_OUT = "reports/simulate"


def _out(default, what="output directory"):
    def add(p):
        p.add_argument("--out", default=default, help=f"{what} (default {default})")
    return add


def _flag(name, help):
    def add(p):
        p.add_argument(name, action="store_true", help=help)
    return add


_QUIET = _flag("--quiet", "no progress bar")


def _command(sub, spec_class, run, outputs, **texts):
    """The subcommand of ``spec_class``: its spec's options, then the output options ``outputs``."""
    p = sub.add_parser(spec_class.COMMAND, **texts)
    add_options(p, spec_class)
    for add in outputs:
        add(p)
    p.set_defaults(run=run, spec_class=spec_class, parser=p)
    return p


def build_parser():
    """The ``python -m cosim`` parser: one subcommand per job, each option with its unit."""
    p = OneLineParser(prog="python -m cosim", description="Hexapod leg and robot FMU co-simulation workbench.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    _command(sub, specs.SimulateSpec, _simulate, [
        _out(DEFAULT_OUT), _flag("--no-plot", "write the CSV and summary only"),
        _flag("--draw-leg", "also draw the leg itself: leg_stills.png (poses at several instants), leg.gif "
                            "(the whole run animated) and leg.html (the run in an interactive 3D viewer); "
                            "takes a few seconds"), _QUIET],
        help="co-simulate the leg FMU along a foot path",
        description="Drive the leg FMU along a foot path with the closed-loop (default) or the study's open-loop "
                    "controller; write results.csv, summary.json and foot_path.png/.svg to --out.")
    _command(sub, specs.DesignSpec, _design, [_out("reports/design"), _flag("--no-plot", "write design.json only")],
             help="design the closed-loop controller's gain K on the linearised FMU",
             description="Linearise the leg FMU (Model Exchange, finite differences) at its initial "
                         "configuration, sample the loop (ZOH, one-step delay), choose K for the crossover "
                         "and margins asked, and compare the predicted step of the foot target with a "
                         "co-simulated one; write design.json, bode.png/.svg and step.png/.svg to --out.")
    _command(sub, specs.KinematicsSpec, _kinematics, [
        _flag("--deg", "--q is in degrees"), _flag("--json", "print one JSON object (SI units)")],
        help="transforms, Jacobian, determinant and rank at a configuration",
        description="Print the leg's kinematics at joint angles --q (lengths in m).")
    _command(sub, specs.SspSpec, _ssp, [_out("reports/ssp"), _flag("--no-plot", "write the CSV and summary only")],
             help="run an SSP file (the closed loop as FMUs) in the Ecos co-simulation engine",
             description="Run an .ssp in Ecos from the file alone (step size, stop time and parameters "
                         "from its SystemStructure.ssd); write every output connector to --out/ssp_results.csv, "
                         "summary.json (each foot's path and tracking error, a walk's advance) and feet.png.")

    i = sub.add_parser("interfaces", help="markdown interface tables generated from FMUs' modelDescription.xml",
                       description="Write one table per FMU (variable, causality, unit, start, description).")
    i.add_argument("fmus", nargs="+", metavar="FMU", help="the .fmu files, in the order of the tables")
    i.add_argument("--out", help="markdown file to write (default: print)")
    i.add_argument("--check", action="store_true", help="only compare with --out; exit 1 if it differs")
    i.set_defaults(run=_interfaces, spec_class=None)

    _command(sub, specs.WalkSpec, _walk, [_out("reports/walk"), _flag("--no-plot", "write the CSV and summary only"),
                                          _QUIET],
             help="co-simulate the hexapod walking: six instances of the leg FMU, one gait",
             description="Walk the hexapod of a robot file in a standard gait: six instances of the leg "
                         "FMU, each with its own closed-loop controller, stepped in lockstep; write "
                         "results.csv, summary.json and the figures to --out.")
    _command(sub, specs.PayloadSpec, _payload, [
        _out("reports/payload"), _flag("--no-plot", "write payload.json only"),
        _flag("--quiet", "no progress bar, no line per walk")],
        help="the largest body mass the servos carry: bisection over dynamic walks",
        description="Find, by bisection over co-simulated walks with the dynamic leg (each a whole "
                    "six-leg run, one gait cycle by default), the largest body mass at which no "
                    "servo saturates; bracket by doubling from the robot's body mass; write "
                    "payload.json and payload.png to --out.")
    _command(sub, specs.UrdfSpec, _urdf, [_out("reports/hexapod.urdf", "the URDF file to write")],
             help="write the robot as a URDF file (ROS, MuJoCo, Pinocchio, ...)",
             description="Write the hexapod of a robot file as URDF: links body, leg{i}_coxa, femur, "
                         "tibia, foot; revolute joints leg{i}_hip/knee/ankle whose angles are the "
                         "study's theta_1..theta_3, with limits; masses and inertias from the dynamic leg.")
    _command(sub, specs.ReportSpec, _report, [_out("reports"), _flag("--quiet", "no progress bar over the sections")],
             help="regenerate the study: reports/report.html and report.pdf",
             description="Derive, simulate and write the study as one self-contained HTML file "
                         "and its PDF (printed by headless Chromium).")
    from cosim.optimise.cli import add_parser as add_optimise_parser
    from cosim.sweep.cli import add_parser as add_sweep_parser

    add_sweep_parser(sub).set_defaults(spec_class=None)
    add_optimise_parser(sub).set_defaults(spec_class=None)
    return p


def parse(argv=None):
    """``argv`` parsed: (the command's spec or None, the namespace with its output options and ``run``).

    A value the spec refuses ends the process as a parse error does (one line, exit status 2).
    """
    args = build_parser().parse_args(argv)
    if args.spec_class is None:
        return None, args
    values = given(args.spec_class, args)
    if getattr(args, "deg", False):
        # kinematics --deg: the angles were typed in degrees, not in the field's rad (checked as typed).
        problem = specs.within_a_turn(values["q"], None)
        if problem is not None:
            args.parser.error(problem.replace("{name}", "--q"))
        values["q"] = [x * specs.DEG for x in values["q"]]
    return spec_of(args.spec_class, values, args.parser), args


def main(argv=None):
    """Run ``python -m cosim`` with ``argv`` (default: the process's); returns the exit status."""
    spec, args = parse(argv)
    if spec is None:
        return guarded(args.run, args)
    return guarded(args.run, spec, args)


def _report(spec, args):
    import os

    from cosim import report
    from cosim.engine.results import check_out_dir

    check_out_dir(args.out)  # before the sections, which take a while
    if not os.path.isfile(spec.dynamic_fmu):
        # Checked first: sections 9-10 come after the study's eight, which take a while to compute.
        raise CosimError(f"dynamic leg FMU not found: {spec.dynamic_fmu} (build it with 'make fmu' or pass "
                         "--dynamic-fmu PATH)")
    if not os.path.isfile(spec.robot_fmu):
        raise CosimError(f"dynamic robot FMU not found: {spec.robot_fmu} (build it with 'make fmu' or pass "
                         "--robot-fmu PATH)")
    from cosim.fmi.leg_fmu import leg_from_fmu

    leg = None if spec.lengths is None else leg_from_fmu(spec.fmu, lengths=spec.lengths)
    written, seconds = report.build(args.out, fmu=spec.fmu, leg=leg, dynamic_fmu=spec.dynamic_fmu, quiet=args.quiet,
                                    spec=spec)
    for path in written:
        print(f"  wrote {path}")
    print(f"report made in {seconds:.1f} s")
    return 0


def _ssp(spec, args):
    import os

    from cosim.engine import limits, results
    from cosim.engine.results import atomic_outputs, check_out_dir
    from cosim.exchange.engines import SSP_ENGINES
    from cosim.exchange.ssp import read_ssp
    from cosim.exchange.summary import ssp_summary

    check_out_dir(args.out)
    engine = SSP_ENGINES[spec.engine]
    with limits.applied(specs.run_limits(spec)):
        run = engine.run_ssp(spec.ssp, stop=spec.stop)
    names = list(run.values)
    structure = read_ssp(spec.ssp)
    summary = ssp_summary(structure, run, spec.ssp, engine.description.split(" (")[0])
    written = ["ssp_results.csv", "summary.json"] + ([] if args.no_plot else ["feet.png"])
    with atomic_outputs(args.out, run="ssp") as target:
        path = target("ssp_results.csv")
        np.savetxt(path, np.column_stack([run.time] + [run.values[n] for n in names]), delimiter=",",
                   header=",".join(["time"] + names), comments="", fmt="%.17g")
        with open(target("summary.json"), "w") as f:
            f.write(results.json_text(summary))
        if not args.no_plot:
            from cosim.figures.ssp import feet_figure

            feet_figure(structure, run, target("feet.png"), summary)
    print(f"ran {spec.ssp} in {summary['engine']}: {summary['steps']} steps to t = {run.time[-1]:g} s")
    for leg, foot in summary["feet"].items():
        error = (f", tracking error up to {1e3 * foot['max_tracking_error_m']:.4f} mm"
                 if "max_tracking_error_m" in foot else "")
        print(f"  {leg}: foot path {1e3 * foot['path_length_m']:.1f} mm{error}")
    if "walk" in summary:
        w = summary["walk"]
        print(f"  walk: {w['cycles']:g} cycles of {w['cycle_time_s']:.3f} s; advance planned {1e3 * w['planned_distance_m']:.1f}"
              f" mm, from the stance feet {1e3 * w['stance_distance_m']:.1f} mm")
    for name in written:
        print(f"  wrote {os.path.join(args.out, name)}")
    return 0


def _interfaces(args):
    from cosim.engine.results import atomic_outputs
    from cosim.fmi import interfaces

    text = interfaces.document(args.fmus)
    if args.check:
        if not args.out:
            raise CosimError("--check needs --out FILE to compare with")
        try:
            with open(args.out) as f:
                current = f.read()
        except OSError as exc:
            raise CosimError(f"cannot read {args.out}: {exc.strerror}") from None
        if current != text:
            print(f"error: {args.out} differs from the FMUs' interfaces; regenerate it with 'make interfaces'",
                  file=sys.stderr)
            return 1
        return 0
    if not args.out:
        sys.stdout.write(text)
        return 0
    import os

    if os.path.isdir(args.out):
        raise CosimError(f"--out {args.out} is a directory; pass the markdown file to write, "
                         f"e.g. {os.path.join(args.out, 'INTERFACES.md')}")
    out_dir = os.path.dirname(os.path.abspath(args.out))
    with atomic_outputs(out_dir) as target:
        with open(target(os.path.basename(args.out)), "w") as f:
            f.write(text)
    print(f"wrote {args.out} ({len(args.fmus)} FMUs)")
    return 0


def _simulate(spec, args):
    from cosim import figures
    from cosim.engine import results
    from cosim.jobs import runs

    results.check_out_dir(args.out)  # before the run, not after it
    res = runs.simulate_run(spec, progress=None if args.quiet else _progress_bar)
    return _write_run(res, args, figures.run_writers(plot=not args.no_plot, draw_leg=args.draw_leg and not args.no_plot),
                      "simulate")


def _walk(spec, args):
    from cosim.engine import results
    from cosim.jobs import runs

    results.check_out_dir(args.out)  # before the run, not after it
    res = runs.walk_run(spec, progress=None if args.quiet else _progress_bar)
    return _write_run(res, args, _walk_writers(args), "walk")


def _write_run(res, args, writers, command):
    """Write a run's results with ``writers`` to ``args.out``, print its summary and what was written; returns 0."""
    from cosim.engine import results
    from cosim.jobs import progress

    # The figures can take longer than the run itself (a walk's GIF most): a bar over them on a terminal.
    writers, bar = progress.counted(writers, quiet=args.quiet, desc="figures")
    try:
        written = results.write_results(res, args.out, writers=writers, run=command)
    finally:
        bar.close()
    print(res.summary_text())
    for path in written:
        print(f"  wrote {path}")
    return 0


def _payload(spec, args):
    import os
    import time

    from cosim.engine import results
    from cosim.hexapod import payload
    from cosim.jobs import runs

    results.check_out_dir(args.out)  # before the walks, not after them
    from cosim.jobs import progress

    t0 = time.perf_counter()
    # A bar over the walks (how many, the mass being tried) on a terminal; a line per walk on stdout.
    bar = progress.bar(unit="walk", desc=f"payload {spec.gait}", quiet=args.quiet,
                       bar_format="{desc}: {n_fmt} walks done [{elapsed}{postfix}]")

    def trying(mass):
        bar.set_postfix_str(f"walking with body {mass:.4f} kg")

    def report(line):
        bar.update(1)
        if not args.quiet:
            progress.write(bar, line)

    if spec.slopes is not None:
        try:
            rows = runs.slope_payload_run(spec, report=report, trying=trying)
        finally:
            bar.close()
        return _write_slopes(rows, args, time.perf_counter() - t0)
    try:
        found, meta = runs.payload_run(spec, report=report, trying=trying)
    finally:
        bar.close()
    data = payload.payload_json(found, meta, time.perf_counter() - t0)
    names = ["payload.json"] + ([] if args.no_plot else ["payload.png"])
    with results.atomic_outputs(args.out, run="payload") as target:
        with open(target("payload.json"), "w") as f:
            f.write(results.json_text(data))
        if not args.no_plot:
            from cosim.figures.payload import payload_figure

            payload_figure(data, target("payload.png"))
    print(payload.summary_text(found, meta))
    print(f"  {len(found.steps)} walks in {data['seconds']:.1f} s")
    for name in names:
        print(f"  wrote {os.path.join(args.out, name)}")
    return 0


def _write_slopes(rows, args, seconds):
    """``payload --slopes``: slopes.json (every search's payload.json), slopes.png, the table printed."""
    import os

    from cosim.engine import results
    from cosim.hexapod import payload

    names = ["slopes.json"] + ([] if args.no_plot else ["slopes.png"])
    with results.atomic_outputs(args.out, run="payload") as target:
        with open(target("slopes.json"), "w") as f:
            f.write(results.json_text({"seconds": seconds, "searches": rows}))
        if not args.no_plot:
            from cosim.figures.payload import slope_figure

            slope_figure(rows, target("slopes.png"))
    print(payload.slope_table_text(rows))
    print(f"  {sum(r['evaluations'] for r in rows)} walks in {seconds:.1f} s")
    for name in names:
        print(f"  wrote {os.path.join(args.out, name)}")
    return 0


def _walk_writers(args):
    """The figure writers of a walk, walk.html among them (none with --no-plot)."""
    if args.no_plot:
        return ()
    from cosim import figures

    return figures.walk_writers()


def _urdf(spec, args):
    import os

    from cosim.engine.results import atomic_outputs
    from cosim.hexapod import robot, urdf

    r = robot.load_robot(spec.robot)
    text = urdf.urdf_text(r, urdf.link_inertials(spec.dynamic_fmu, r))
    if os.path.isdir(args.out):
        raise CosimError(f"--out {args.out} is a directory; pass the URDF file to write, "
                         f"e.g. {os.path.join(args.out, 'hexapod.urdf')}")
    with atomic_outputs(os.path.dirname(os.path.abspath(args.out))) as target:
        with open(target(os.path.basename(args.out)), "w") as f:
            f.write(text)
    print(f"wrote {args.out} ({len(r.legs)} legs, {3 * len(r.legs)} revolute joints)")
    return 0


def _design(spec, args):
    from cosim.design import gain as design
    from cosim.engine import limits
    from cosim.engine.results import check_out_dir

    check_out_dir(args.out)
    with limits.applied(specs.run_limits(spec, table=False)):
        result = design.run_design(spec.fmu, args.out, step=spec.step,
                                   spec={"crossover_hz": spec.crossover, "phase_margin_deg": spec.phase_margin,
                                         "gain_margin_db": spec.gain_margin},
                                   amplitude=spec.target_step, plot=not args.no_plot,
                                   delay_steps=spec.delay_steps)
    print(design.summary_text(result))
    for path in result["written"]:
        print(f"  wrote {path}")
    return 0


def _progress_bar(n_steps):
    """A bar over the steps, on a terminal only, once the run has lasted a second (:mod:`cosim.jobs.progress`)."""
    from cosim.jobs import progress

    return progress.steps_bar(n_steps)


def _kinematics(spec, args):
    from cosim.leg import kinematics as kin
    from cosim.leg.description import Leg

    q = np.asarray(spec.q, dtype=float)
    leg = kin.STUDY_LEG if spec.lengths is None else Leg(spec.lengths)
    lengths = leg.lengths
    J = kin.geometric_jacobian(q, leg)
    Jv = J[:3]
    out = {
        "q_rad": q.tolist(),
        "lengths_m": list(map(float, lengths)),
        "T_links": [A.tolist() for A in kin.link_transforms(q, leg)],
        "T_frames": [T.tolist() for T in kin.frame_transforms(q, leg)],
        "T": kin.forward_kinematics(q, leg).tolist(),
        "J": J.tolist(),
        "Jv": Jv.tolist(),
        "det_Jv": float(np.linalg.det(Jv)),
        "rank_Jv": kin.matrix_rank(Jv, leg),
        "rank_J": kin.matrix_rank(J, leg),
        "manipulability": kin.manipulability(q, leg),
        "sigma_min_Jv": kin.smallest_singular_value(q, leg),
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    np.set_printoptions(precision=4, suppress=True)
    deg = ", ".join(f"{x:.3f}" for x in np.rad2deg(q))
    print(f"q = ({deg}) deg, L1, L2, L3 = {', '.join(f'{1e3 * x:g}' for x in lengths)} mm")
    from cosim.units import mm_T

    names = ["T_1^0", "T_2^1", "T_3^2"]
    for name, A in zip(names, out["T_links"]):
        print(f"{name} (translation in mm):\n{mm_T(A)}")
    print(f"T_2^0 (mm):\n{mm_T(out['T_frames'][2])}")
    print(f"T_3^0 (mm):\n{mm_T(out['T'])}")
    Jmm = np.array(J)
    Jmm[:3] *= 1e3
    print(f"J (6x3; linear rows in mm/rad, angular rows dimensionless):\n{Jmm}")
    print(f"det J_v = {1e9 * out['det_Jv']:.4f} mm^3 ({out['det_Jv']:.6e} m^3)")
    print(f"rank J_v = {out['rank_Jv']}, rank J = {out['rank_J']}")
    print(f"manipulability = {1e9 * out['manipulability']:.4f} mm^3, smallest singular value of J_v = "
          f"{1e3 * out['sigma_min_Jv']:.4f} mm/rad")
    return 0

