"""Running our FMI 2.0 FMUs and SSP files in libcosim, the Open Simulation Platform's engine (PyPI ``libcosimpy``).

libcosim is a third importer and master beside fmpy (our master) and Ecos:
it loads FMUs with FMI Library and steps them with its own fixed-step
algorithm. It runs FMI 1.0 and 2.0 only, so it runs the FMI 2 variants
``make fmu`` builds (``fmus/fmi2/``). Its connections are a Jacobi scheme as
in Ecos (every FMU steps from t_k with the inputs it had at t_k, then the
outputs are copied), so a run of the stroke's closed loop equals Ecos's and
our master's with :class:`cosim.exchange.ecos.OneStepDelay`.

libcosimpy does not check a failed load: a slave whose FMU FMI Library
refused is a NULL pointer, and the next call on it segfaults. Every load here
goes through :func:`load_slave`, which checks the FMI version before and the
pointer and index after, so a bad FMU is one :class:`LibcosimError` line.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
import xml.etree.ElementTree as ET
import zipfile

import numpy as np

from cosim.errors import CosimError, FMUError
from cosim.exchange.ecos import EcosRun, quiet_stdio

#: libcosim's time unit: it counts time in integer nanoseconds.
NANOSECONDS = 1e9

#: The FMI versions libcosim 0.11 loads (its src/cosim/fmi/importer.cpp), by major version.
FMI_VERSIONS = ("1", "2")


class LibcosimError(CosimError):
    """libcosim is not usable here, or refused an FMU, a variable or a step."""


def libcosimpy():
    """The libcosimpy modules used here (a namespace), or LibcosimError with the fix."""
    try:
        from libcosimpy import CosimExecution, CosimLogging, CosimObserver, CosimSlave, _internal
    except (ImportError, OSError) as exc:
        raise LibcosimError(f"libcosimpy cannot be imported ({exc}); run 'make setup'") from None

    import ctypes

    from libcosimpy.CosimEnums import CosimVariableType

    class modules:
        Execution = CosimExecution.CosimExecution
        Observer = CosimObserver.CosimObserver
        LocalSlave = CosimSlave.CosimLocalSlave
        logging = CosimLogging
        real = CosimVariableType.REAL
        last_error = staticmethod(_internal.get_last_error_message)
        get_real_samples = staticmethod(_internal.wrap_function(
            lib=_internal.libcosimc(), funcname="cosim_observer_slave_get_real_samples", restype=ctypes.c_int64,
            argtypes=[ctypes.c_void_p, ctypes.c_int, ctypes.c_uint32, ctypes.c_int64, ctypes.c_size_t,
                      ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int64),
                      ctypes.POINTER(ctypes.c_int64)]))

    modules.logging.log_output_level(modules.logging.CosimLogLevel.ERROR)
    return modules


def fmi_version(fmu_path):
    """The fmiVersion attribute of the FMU's modelDescription.xml, or FMUError naming the file."""
    fmu_path = os.fspath(fmu_path)
    if not os.path.isfile(fmu_path):
        raise FMUError(f"FMU not found: {fmu_path} (build it with 'make fmu')")
    try:
        with zipfile.ZipFile(fmu_path) as z:
            return ET.fromstring(z.read("modelDescription.xml")).get("fmiVersion", "?")
    except (zipfile.BadZipFile, KeyError, ET.ParseError, OSError) as exc:
        raise FMUError(f"cannot read the model description of {fmu_path}: {exc} (rebuild it with 'make fmu')") from None


def check_fmi_version(fmu_path):
    """LibcosimError unless libcosim can load the FMU's FMI version (:data:`FMI_VERSIONS`)."""
    version = fmi_version(fmu_path)
    if version.split(".")[0] not in FMI_VERSIONS:
        raise LibcosimError(f"{fmu_path} is an FMI {version} FMU; libcosim runs FMI 1.0 and 2.0 only: "
                            "use its FMI 2.0 build (fmus/fmi2/, make fmu)")


def load_slave(execution, fmu_path, instance, lib=None):
    """Add the FMU at ``fmu_path`` to ``execution`` as ``instance``; its slave index, or LibcosimError.

    The version check comes first, then the slave's pointer and the index
    returned are checked: libcosimpy itself checks neither, and a NULL slave
    segfaults the next call.
    """
    lib = lib or libcosimpy()
    check_fmi_version(fmu_path)
    with quiet_stdio() as printed:
        slave = lib.LocalSlave(fmu_path=os.path.abspath(fmu_path), instance_name=instance)
        if not slave.ptr():
            raise LibcosimError(f"libcosim cannot load {fmu_path}: {_reason(lib, printed())}")
        index = execution.add_local_slave(local_slave=slave)
    if index is None or index < 0:
        raise LibcosimError(f"libcosim cannot add {fmu_path} as {instance!r}: {_reason(lib, printed())}")
    return index


def _reason(lib, printed):
    """The last error message of libcosim, or the first error line FMI Library printed."""
    message = (lib.last_error() or "").strip()
    errors = _error_lines(printed)
    return message or (errors[0] if errors else "no reason given")


def _error_lines(log):
    return [re.sub(r"^.*?\[(error|fatal)\]\s*", "", line).strip() for line in log.splitlines()
            if re.search(r"\[(error|fatal)\]", line)]


def fmil_errors(fmu_path):
    """The error lines FMI Library logs while libcosim loads the FMU (empty when it loads cleanly).

    The FMI 2 build's check (fmus/build_fmu.py): FMI Library parses the model
    description strictly and logs every rule it finds broken, even where it
    goes on loading.
    """
    lib = libcosimpy()
    check_fmi_version(fmu_path)
    lib.logging.log_output_level(lib.logging.CosimLogLevel.WARNING)
    try:
        with quiet_stdio() as printed:
            execution = lib.Execution.from_step_size(step_size=int(1e6))
            slave = lib.LocalSlave(fmu_path=os.path.abspath(fmu_path), instance_name="check")
            loaded = bool(slave.ptr())
            log = printed()
    finally:
        lib.logging.log_output_level(lib.logging.CosimLogLevel.ERROR)
    del execution, slave
    errors = _error_lines(log)
    if not loaded and not errors:
        errors = ["the load failed with no error logged"]
    return errors


def run_system(structure, fmus, identifiers=None, stop=None, what="the system"):
    """Run a SystemStructure in libcosim: its FMUs, parameters, connections, step and stop time.

    Parameters
    ----------
    structure : cosim.exchange.ssp.SystemStructure
    fmus : dict of str to str
        Component name -> FMI 2.0 .fmu file.
    identifiers : sequence of str, optional
        ``instance::variable`` names to record at every communication point;
        default every output connector of the structure.
    stop : float, optional
        Stop time in s; default the structure's.
    what : str
        What to call the system in error messages (the SSP file).

    Returns
    -------
    EcosRun
        The same result type as Ecos's runs, keyed by the identifiers.
    """
    from cosim.exchange.ssp import SSPError
    from cosim.fmi.fmu import read_model_description

    lib = libcosimpy()
    if identifiers is None:
        identifiers = structure.outputs()
    T, n = structure.steps(stop, what)
    step_ns = int(round(structure.step * NANOSECONDS))
    if not math.isclose(step_ns / NANOSECONDS, structure.step, rel_tol=1e-12):
        raise SSPError(f"{what}: the step {structure.step:g} s is not a whole number of libcosim's integer nanoseconds")
    for c in structure.components:
        check_fmi_version(fmus[c.name])
    refs = {c.name: {v.name: v.valueReference for v in read_model_description(fmus[c.name]).modelVariables}
            for c in structure.components}
    execution = lib.Execution.from_step_size(step_size=step_ns)
    index = {c.name: load_slave(execution, fmus[c.name], c.name, lib) for c in structure.components}
    for c in structure.components:
        for name, value in c.parameters.items():
            if not execution.real_initial_value(index[c.name], refs[c.name][name], float(value)):
                raise LibcosimError(f"libcosim cannot set {c.name}.{name}: {lib.last_error()}")
    for a, ac, b, bc in structure.connections:
        if execution.connect_real_variables(index[a], refs[a][ac], index[b], refs[b][bc]) != 0:
            raise LibcosimError(f"libcosim cannot connect {a}.{ac} -> {b}.{bc}: {lib.last_error()}")
    wanted = []
    for ident in identifiers:
        name, _, var = ident.partition("::")
        if name not in index or var not in refs[name]:
            raise LibcosimError(f"libcosim has no variable {ident!r}; identifiers are 'instance::variable'")
        wanted.append((index[name], refs[name][var]))
    observer = lib.Observer.create_time_series()
    execution.add_observer(observer=observer)
    for s, r in wanted:
        observer.start_time_series(s, r, lib.real)
    with quiet_stdio() as printed:
        # One call: libcosim initialises on its first step and records the initialised values as step 0.
        if not execution.step(n):
            raise LibcosimError(f"libcosim failed to run {what}: {_reason(lib, printed())}")
    Y = np.column_stack([_samples(lib, observer, s, r, n + 1) for s, r in wanted])
    if not np.all(np.isfinite(Y)):
        raise LibcosimError(f"{what}: non-finite values in libcosim's run (a singular configuration?)")
    time = structure.start + np.arange(n + 1) * structure.step
    return EcosRun(time, {ident: Y[:, i] for i, ident in enumerate(identifiers)})


def _samples(lib, observer, slave, ref, count):
    """The ``count`` samples of one real variable from step 0, shape (count,), or LibcosimError.

    Called through libcosimc directly: libcosimpy's wrapper trims its result
    by counting step numbers equal to 0, which drops the last sample.
    """
    import ctypes

    values = (ctypes.c_double * count)()
    steps = (ctypes.c_int64 * count)()
    times = (ctypes.c_int64 * count)()
    got = lib.get_real_samples(observer.ptr(), slave, ref, 0, count, values, steps, times)
    if got != count:
        raise LibcosimError(f"libcosim recorded {got} samples of slave {slave} variable {ref}, expected {count}")
    return np.frombuffer(values, dtype=np.float64).copy()


def run_ssp(ssp_path, identifiers=None, stop=None):
    """Run an SSP file of FMI 2.0 FMUs in libcosim, from the file alone (step, stop, parameters from its SSD).

    The archive is read and checked by :func:`cosim.exchange.ssp.read_ssp`; its
    FMUs are unpacked to a temporary directory and run by :func:`run_system`.

    Returns
    -------
    EcosRun
    """
    from cosim.exchange import ssp

    structure = ssp.read_ssp(ssp_path)  # one-line SSPError for anything unusable
    with tempfile.TemporaryDirectory(prefix="libcosim-ssp-") as tmp, zipfile.ZipFile(ssp_path) as z:
        fmus = {}
        for c in structure.components:
            local = os.path.join(tmp, os.path.basename(c.source))
            if not os.path.exists(local):
                with open(local, "wb") as f:
                    f.write(z.read(c.source))
            fmus[c.name] = local
        try:
            return run_system(structure, fmus, identifiers, stop, what=os.fspath(ssp_path))
        except (LibcosimError, FMUError) as exc:
            raise LibcosimError(f"{ssp_path}: {exc}".replace(tmp + os.sep, "resources/")) from None
