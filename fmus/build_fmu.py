"""Compile a model of the HexapodLeg Modelica package into an FMI 3.0 or FMI 2.0 FMU.

    python fmus/build_fmu.py --model HexapodLeg.Leg --out fmus/HexapodLeg.fmu
    python fmus/build_fmu.py --model HexapodLeg.Leg --fmi 2 --out fmus/fmi2/HexapodLeg.fmu

rumoca 0.9.20 generates the C sources and modelDescription.xml (its
``fmi3`` target, Co-Simulation and Model Exchange); its ``build.sh`` compiles
them with ``cc`` and zips the FMU. The sources stay in ``fmus/build/<model>/``
for inspection. The FMU must pass fmpy's validation before it replaces the
previous one, so a broken build never leaves a half-good FMU in place.

FMI 2.0 (``--fmi 2``): rumoca's ``fmi2`` target breaks five rules of FMI
2.0.4 in its modelDescription.xml and steps Co-Simulation with forward Euler;
fmus/fmi2_repair.py repairs both before the C build (the list:
docs/exchange.md). The FMU must then also keep every repaired rule and load
in FMI Library (as libcosim loads it) with no error in its log.
"""

from __future__ import annotations

import argparse
import glob
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DEFAULT_PACKAGE = os.path.join(ROOT, "modelica", "HexapodLeg", "package.mo")


def fail(message):
    print(f"build_fmu: error: {message}", file=sys.stderr)
    sys.exit(2)


def integrator_cflags(integrator):
    """The C compiler flags that select rumoca's Co-Simulation integrator ``integrator``.

    ``"rk45"``: its adaptive Dormand-Prince step (abs tol 1e-7), rumoca's default. ``"rk4:H"``: classic fixed-step
    RK4 with steps of at most H s inside each communication step (``RUMOCA_FMI3_COSIM_FIXED_RK4``), for models
    whose stiff, smooth parts (regularised friction) drive the adaptive step far below what accuracy needs.
    """
    if integrator == "rk45":
        return ""
    kind, _, h = integrator.partition(":")
    try:
        step = float(h)
    except ValueError:
        step = float("nan")
    if kind != "rk4" or not step > 0.0 or not math.isfinite(step):
        fail(f"--integrator {integrator!r} is not 'rk45' or 'rk4:H' with a step H > 0 in s, e.g. rk4:0.00025")
    return f" -DRUMOCA_FMI3_COSIM_FIXED_RK4 -DRUMOCA_FMI3_COSIM_RK4_MAX_STEP={step!r}"


def build(model, out, package=DEFAULT_PACKAGE, build_root=os.path.join(HERE, "build"), fmi=3, integrator="rk45"):
    try:
        import rumoca
    except ImportError:
        fail("rumoca is not installed in this Python; run 'make setup'")
    from fmpy.validation import validate_fmu

    out_dir = os.path.dirname(os.path.abspath(out))
    if os.path.isdir(out):
        fail(f"--out {out} is a directory; pass the .fmu file to write, e.g. {os.path.join(out, 'Model.fmu')}")
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        fail(f"cannot write {out}: {out_dir} is a file, not a directory")
    t0 = time.perf_counter()
    src_dir = os.path.join(build_root, model) if fmi == 3 else os.path.join(build_root, "fmi2", model)
    shutil.rmtree(src_dir, ignore_errors=True)
    os.makedirs(src_dir)
    try:
        session = rumoca.Session()
        compiled = session.load(package, model=model)
        compiled.codegen(f"fmi{fmi}").save_all(src_dir)
        if fmi == 2:
            fmi3_dir = os.path.join(src_dir, "fmi3")  # the source of the integrator the FMI 2 step gets
            compiled.codegen("fmi3").save_all(fmi3_dir)
    except Exception as exc:  # rumoca reports Modelica errors as exceptions with a message
        fail(f"rumoca could not compile {model} from {package} as FMI {fmi}.0: {str(exc).strip()}")
    if fmi == 2:
        repair_fmi2(src_dir, fmi3_dir)
    t1 = time.perf_counter()

    script = os.path.join(src_dir, "build.sh")
    if not os.path.isfile(script):
        fail(f"rumoca wrote no build.sh into {src_dir}")
    env = dict(os.environ, CFLAGS=os.environ.get("CFLAGS", "-O2") + integrator_cflags(integrator))
    proc = subprocess.run(["sh", "build.sh"], cwd=src_dir, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["(no output)"]
        fail(f"compiling the C sources of {model} failed: {tail[0]} (full log: sh {script})")
    fmus = glob.glob(os.path.join(src_dir, "*.fmu"))
    if len(fmus) != 1:
        fail(f"expected one .fmu in {src_dir} after build.sh, found {len(fmus)}")
    t2 = time.perf_counter()

    problems = validate_fmu(fmus[0])
    if problems:
        fail(f"the FMU of {model} fails fmpy validation: {problems[0]} (+{len(problems) - 1} more)")
    checks = f"integrator {integrator}; fmpy validation: 0 problems"
    if fmi == 2:
        check_fmi2(fmus[0], model)
        checks += "; FMI 2.0.4 rules repaired, FMI Library log clean"

    tmp = None
    try:
        os.makedirs(out_dir, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".partial-", suffix=".fmu", dir=out_dir)
        os.close(fd)
        shutil.copyfile(fmus[0], tmp)
        os.replace(tmp, out)
    except OSError as exc:
        fail(f"cannot write {out}: {exc.strerror}; the previous FMU, if any, is unchanged")
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.remove(tmp)  # a failed or interrupted copy leaves no .partial file behind
    print(f"build_fmu: {model} -> {out} ({os.path.getsize(out) / 1024:.0f} KiB; "
          f"rumoca {t1 - t0:.2f} s, C build {t2 - t1:.2f} s; {checks})")


def repair_fmi2(src_dir, fmi3_dir):
    """Repair rumoca's FMI 2 modelDescription.xml and Co-Simulation step in ``src_dir`` (fmus/fmi2_repair.py)."""
    import fmi2_repair

    md_path = os.path.join(src_dir, "modelDescription.xml")
    sources = glob.glob(os.path.join(src_dir, "sources", "*.c"))
    sources3 = glob.glob(os.path.join(fmi3_dir, "sources", "*.c"))
    if len(sources) != 1 or len(sources3) != 1:
        fail(f"expected one C source each in {src_dir}/sources and {fmi3_dir}/sources")
    try:
        with open(md_path, encoding="utf-8") as f:
            repaired = fmi2_repair.repair_model_description(f.read())
        with open(sources[0], encoding="utf-8") as f2, open(sources3[0], encoding="utf-8") as f3:
            stepped = fmi2_repair.settle_algebraics(fmi2_repair.replace_do_step(f2.read(), f3.read()))
    except (fmi2_repair.RepairError, ValueError) as exc:
        fail(f"cannot repair rumoca's FMI 2 output in {src_dir}: {exc}")
    with open(md_path, "w", encoding="utf-8") as f:
        f.write(repaired)
    with open(sources[0], "w", encoding="utf-8") as f:
        f.write(stepped)
    shutil.rmtree(fmi3_dir)


def check_fmi2(fmu, model):
    """Fail unless the built FMI 2 FMU keeps every repaired rule and FMI Library loads it with a clean log."""
    import zipfile

    import fmi2_repair

    with zipfile.ZipFile(fmu) as z:
        problems = fmi2_repair.check_model_description(z.read("modelDescription.xml").decode("utf-8"))
    if problems:
        fail(f"the FMI 2 FMU of {model} breaks a rule after the repairs: {problems[0]} (+{len(problems) - 1} more)")
    sys.path.insert(0, ROOT)
    from cosim.exchange.libcosim import fmil_errors

    errors = fmil_errors(fmu)
    if errors:
        fail(f"FMI Library (libcosim) logs an error loading the FMI 2 FMU of {model}: {errors[0]}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", required=True, help="fully qualified Modelica class, e.g. HexapodLeg.Leg")
    p.add_argument("--out", required=True, help="path of the .fmu to write")
    p.add_argument("--package", default=DEFAULT_PACKAGE, help="package.mo of the Modelica package")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=3, help="FMI version, 3 (default) or 2")
    p.add_argument("--integrator", default="rk45",
                   help="Co-Simulation integrator: rk45 (adaptive, default) or rk4:H (fixed RK4, step H s)")
    p.add_argument("--build-root", default=os.path.join(HERE, "build"),
                   help="directory for the generated sources (default fmus/build)")
    args = p.parse_args()
    integrator_cflags(args.integrator)  # a bad value fails before rumoca runs
    try:
        build(args.model, args.out, args.package, build_root=args.build_root, fmi=args.fmi,
              integrator=args.integrator)
    except KeyboardInterrupt:
        print("build_fmu: error: interrupted; the previous FMU, if any, is unchanged", file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    main()
