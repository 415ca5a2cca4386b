"""Compile a model of the HexapodLeg Modelica package into an FMI 3.0 FMU.

    python fmus/build_fmu.py --model HexapodLeg.Leg --out fmus/HexapodLeg.fmu

rumoca 0.9.20 generates the C sources and modelDescription.xml (its
``fmi3`` target, Co-Simulation and Model Exchange); its ``build.sh`` compiles
them with ``cc`` and zips the FMU. The sources stay in ``fmus/build/<model>/``
for inspection. The FMU must pass fmpy's validation before it replaces the
previous one, so a broken build never leaves a half-good FMU in place.
"""

from __future__ import annotations

import argparse
import glob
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
    sys.exit(1)


def build(model, out, package=DEFAULT_PACKAGE, build_root=os.path.join(HERE, "build")):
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
    src_dir = os.path.join(build_root, model)
    shutil.rmtree(src_dir, ignore_errors=True)
    os.makedirs(src_dir)
    try:
        session = rumoca.Session()
        compiled = session.load(package, model=model)
        compiled.codegen("fmi3").save_all(src_dir)
    except Exception as exc:  # rumoca reports Modelica errors as exceptions with a message
        fail(f"rumoca could not compile {model} from {package}: {str(exc).strip()}")
    t1 = time.perf_counter()

    script = os.path.join(src_dir, "build.sh")
    if not os.path.isfile(script):
        fail(f"rumoca wrote no build.sh into {src_dir}")
    proc = subprocess.run(["sh", "build.sh"], cwd=src_dir, capture_output=True, text=True)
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
          f"rumoca {t1 - t0:.2f} s, C build {t2 - t1:.2f} s; fmpy validation: 0 problems)")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", required=True, help="fully qualified Modelica class, e.g. HexapodLeg.Leg")
    p.add_argument("--out", required=True, help="path of the .fmu to write")
    p.add_argument("--package", default=DEFAULT_PACKAGE, help="package.mo of the Modelica package")
    args = p.parse_args()
    try:
        build(args.model, args.out, args.package)
    except KeyboardInterrupt:
        print("build_fmu: error: interrupted; the previous FMU, if any, is unchanged", file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    main()
