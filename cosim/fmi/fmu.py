"""Loading and stepping an FMI 3.0 or FMI 2.0 Co-Simulation FMU through fmpy.

Plain functions and one small class over fmpy's FMI 3 and FMI 2 APIs, in the manner of
fmpy itself: every way an FMU can be unusable (missing file, not a zip, not
FMI 3 or 2, no Co-Simulation interface, missing variables, a failing FMI call)
becomes an :class:`~cosim.errors.FMUError` whose one-line message says what
is wrong and what to do.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import stat
import threading
import zipfile

import numpy as np

from cosim.errors import FMICallError, FMUError


def file_identity(path):
    """What identifies a file's contents without reading it: (device, inode, size, mtime in ns).

    A rebuilt or replaced file (``make fmu`` writes a new one and renames it)
    changes its inode or its mtime, so a cache keyed by this never serves a
    stale copy; the device and inode name the file whatever path leads to it
    (one stat: resolving the real path cost more than the rest of a cache hit).
    None if ``path`` is not a regular file.
    """
    try:
        st = os.stat(path)
    except OSError:
        return None
    if not stat.S_ISREG(st.st_mode):
        return None
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


class FileCache:
    """Values computed from files, kept in this process by :func:`file_identity`: one file, one computation.

    A sweep's points read the same FMU, robot file and hashes again and
    again; a rebuilt or replaced file has another identity and is read anew.
    The values are shared: read them, never change them.

    Parameters
    ----------
    load : callable (path) -> object
        Computes the value of a file (raises as it likes: nothing is kept then).
    kept : int
        Files kept at most; the least recently used goes first.
    """

    def __init__(self, load, kept):
        self.load = load
        self.kept = kept
        self._values = {}
        # Threads of one process share the cache (a Dask worker's): its dict changes under the lock, while
        # the loading runs outside it (two threads may load one file at once; the values are the same).
        self._lock = threading.Lock()

    def __call__(self, path):
        """The value of the file at ``path`` (computed unless kept; a path that is no regular file is never kept)."""
        key = file_identity(path)
        if key is None:
            return self.load(path)
        with self._lock:
            value = self._values.pop(key, _MISSING)
        if value is _MISSING:
            value = self.load(path)
        with self._lock:
            self._values[key] = value  # most recently used last
            while len(self._values) > self.kept:
                del self._values[next(iter(self._values))]
        return value


_MISSING = object()


def read_model_description(path):
    """Read and check the modelDescription.xml of the FMU at ``path``, once per process and file.

    Parsing the XML is a few ms, paid again by every sweep point and every
    walk otherwise; the result is kept by :func:`file_identity`, so a
    rebuilt FMU is read again. The object returned is shared: read it, never
    change it.

    Returns
    -------
    fmpy.model_description.ModelDescription

    Raises
    ------
    FMUError
        If the file is missing, is not an FMU, is not FMI 3.0, or has no
        Co-Simulation interface.
    """
    return _DESCRIPTIONS(os.fspath(path))


def _read_model_description(path):
    """:func:`read_model_description` without the cache."""
    import fmpy

    if not os.path.isfile(path):
        raise FMUError(f"FMU not found: {path} (build it with 'make fmu' or pass --fmu PATH)")
    if not zipfile.is_zipfile(path):
        raise FMUError(f"not an FMU (not a zip archive): {path} (rebuild it with 'make fmu')")
    try:
        md = fmpy.read_model_description(path, validate=False)
    except Exception as exc:  # fmpy raises a variety of types on a broken archive
        raise FMUError(f"cannot read the model description of {path}: {first_line(exc)} "
                       "(rebuild it with 'make fmu')") from exc
    check_fmi_version(md, path)
    if md.coSimulation is None:
        raise FMUError(f"{path} has no Co-Simulation interface; export it with Co-Simulation enabled")
    return md


#: The FMI versions this driver runs (fmpy's FMU3Slave and FMU2Slave), by major version.
FMI_VERSIONS = (3, 2)


#: Model descriptions read in this process (:func:`read_model_description`).
_DESCRIPTIONS = FileCache(_read_model_description, kept=32)


def fmi_major(md):
    """The FMI major version of a model description (2 or 3), or None for another."""
    head = str(md.fmiVersion).split(".")[0]
    return int(head) if head.isdigit() and int(head) in FMI_VERSIONS else None


def check_fmi_version(md, path):
    """FMUError unless ``md`` is an FMI version this driver runs (:data:`FMI_VERSIONS`)."""
    if fmi_major(md) is None:
        raise FMUError(f"{path} is an FMI {md.fmiVersion} FMU; this master needs FMI 3.0 or 2.0 Co-Simulation")


#: The fmpy slave class and the FMI functions the driver calls, by FMI major version.
#: fmpy loads an FMU's library with the process's working directory changed to the library's folder and back
#: (``os.chdir``, process-wide). Two threads loading at once can leave the process in the other's folder, which
#: is deleted when that FMU closes: every later load then fails on ``os.getcwd()``. One load at a time.
_LOAD_LOCK = threading.Lock()


def load_fmu_library(fmpy_class, **kwargs):
    """``fmpy_class(**kwargs)`` (an fmpy FMU class: it loads the binary) under the process-wide load lock, the
    working directory restored even if the load fails half-way (fmpy then leaves it in the library's folder).
    """
    with _LOAD_LOCK:
        cwd = os.getcwd()
        try:
            return fmpy_class(**kwargs)
        finally:
            os.chdir(cwd)


_API = {
    3: ("FMU3Slave", "fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep"),
    2: ("FMU2Slave", "fmi2GetReal", "fmi2SetReal", "fmi2DoStep"),
}


def value_references(md, names, what="variables"):
    """Map variable names to value references, naming every missing one at once.

    Parameters
    ----------
    md : ModelDescription
    names : sequence of str

    Returns
    -------
    list of int
        Value references, in the order of ``names``.
    """
    by_name = {v.name: v for v in md.modelVariables}
    missing = [n for n in names if n not in by_name]
    if missing:
        raise FMUError(
            f"the FMU {md.modelName!r} lacks the {what} {', '.join(missing)}; "
            "use an FMU exported from modelica/HexapodLeg (make fmu)"
        )
    not_float = [n for n in names if by_name[n].type not in ("Float64", "Real")]
    if not_float:
        raise FMUError(f"the FMU variables {', '.join(not_float)} are not Float64")
    return [by_name[n].valueReference for n in names]


def variable(md, name):
    """The model variable called ``name`` (fmpy ScalarVariable), or FMUError."""
    for v in md.modelVariables:
        if v.name == name:
            return v
    raise FMUError(f"the FMU {md.modelName!r} has no variable {name!r}")


class CoSimulationFMU:
    """One running instance of an FMI 3.0 Co-Simulation FMU.

    Use as a context manager: the instance is instantiated, given its start
    values and initialised on entry; terminated, freed and its unpacked
    directory removed on exit.

    Parameters
    ----------
    path : str or PathLike
        The ``.fmu`` file.
    start_values : dict of str to float, optional
        Values set by name after instantiation and before initialisation
        (parameters such as ``L2`` and state start values such as
        ``hip.phi``), in the FMU's units (SI).
    start_time : float
        Start time in s.
    instance_name : str
    """

    def __init__(self, path, start_values=None, start_time=0.0, instance_name="leg"):
        self.path = os.fspath(path)
        self.model_description = read_model_description(self.path)
        self._start_values = dict(start_values or {})
        self._start_time = float(start_time)
        self._instance_name = instance_name
        self._unzipdir = None
        self._slave = None
        self._initialised = False
        # Checked before anything is unpacked, so bad names fail fast.
        self._start_refs = value_references(self.model_description, list(self._start_values), "start values")
        self.fmi = fmi_major(self.model_description)  # 3 or 2: which of fmpy's APIs (_API) runs it

    # -- life cycle ---------------------------------------------------------
    def __enter__(self):
        self.open()
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def open(self):
        """Unpack, instantiate, set start values and initialise the FMU."""
        import fmpy
        import fmpy.fmi2
        import fmpy.fmi3

        md = self.model_description
        slave_class = getattr(fmpy.fmi3 if self.fmi == 3 else fmpy.fmi2, _API[self.fmi][0])
        try:
            self._unzipdir = fmpy.extract(self.path)
            self._slave = load_fmu_library(
                slave_class,
                guid=md.guid,
                unzipDirectory=self._unzipdir,
                modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName=self._instance_name,
            )
        except Exception as exc:
            self.close()
            missing = no_binary_error(self.path, md)
            if missing is not None:
                raise missing from None
            raise FMUError(f"cannot load the binary of {self.path}: {first_line(exc)} "
                           "(rebuild it with 'make fmu')") from exc
        with _fmi_errors(self.path, self._instance_name, self._start_time):
            try:
                self._slave.instantiate()
            except Exception as exc:  # fmpy's bare Exception("Failed to instantiate FMU"): a NULL instance
                self.close()
                raise instantiate_error(self.path, self._instance_name, md, exc) from None
            self._initialise(self._start_refs, self._start_values)
        self._initialised = True

    def _initialise(self, refs, values):
        """Set start values and initialise, in the calls of the FMU's FMI version."""
        slave = self._slave
        if self.fmi == 2:
            if refs:
                slave.setReal(refs, [float(v) for v in values.values()])
            slave.setupExperiment(startTime=self._start_time)
            slave.enterInitializationMode()
        else:
            if refs:
                slave.setFloat64(refs, [float(v) for v in values.values()])
            slave.enterInitializationMode(startTime=self._start_time)
        slave.exitInitializationMode()

    def restart(self, start_values=None):
        """Reset the running instance (``fmi3Reset``), set new start values and initialise it again.

        The instance, its loaded binary and its unpacked files are reused: a
        reset repeats a fresh instance's run bit for bit (tested), at a
        fraction of the cost of unpacking and loading the FMU again.

        Parameters
        ----------
        start_values : dict of str to float, optional
            As for the constructor; replaces the previous ones.
        """
        if self._slave is None:
            raise FMUError(f"the FMU {self.path} is not open; open it before restarting it")
        values = dict(start_values or {})
        refs = value_references(self.model_description, list(values), "start values")
        with _fmi_errors(self.path, self._instance_name, self._start_time):
            self._slave.reset()
            self._initialise(refs, values)
        self._start_values, self._start_refs = values, refs
        self._initialised = True

    @property
    def slave(self):
        """The fmpy ``FMU3Slave`` of the running instance (its ``dll`` and ``component``), or None."""
        return self._slave

    @property
    def instance_name(self):
        """The FMI instance name."""
        return self._instance_name

    def close(self):
        """Terminate and free the instance; remove the unpacked files."""
        slave, self._slave = self._slave, None
        if slave is not None:
            release(slave, terminate=self._initialised)
        self._initialised = False
        if self._unzipdir is not None:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None

    # -- data exchange ------------------------------------------------------
    def reader(self, names):
        """A function of no arguments that returns the named Float64 variables.

        The value-reference and value buffers are allocated once, so a call
        costs one FMI call and one copy.

        Returns
        -------
        callable () -> 1D array, shape (len(names),)
        """
        from fmpy.fmi1 import FMICallException

        refs = value_references(self.model_description, names)
        n = len(refs)
        vr = (ctypes.c_uint32 * n)(*refs)
        buf = (ctypes.c_double * n)()
        get = getattr(self._slave, _API[self.fmi][1])
        component = self._slave.component
        view = np.frombuffer(buf, dtype=np.float64)
        extra = (n,) if self.fmi == 3 else ()  # FMI 3 also passes the number of values

        def read():
            try:
                get(component, vr, n, buf, *extra)
            except FMICallException as exc:
                raise call_error(self.path, self._instance_name, exc.function, exc.status) from None
            return view.copy()

        return read

    def writer(self, names):
        """A function that sets the named Float64 inputs from a sequence of floats.

        Returns
        -------
        callable (values) -> None, ``values`` of shape (len(names),)
        """
        from fmpy.fmi1 import FMICallException

        refs = value_references(self.model_description, names)
        n = len(refs)
        vr = (ctypes.c_uint32 * n)(*refs)
        buf = (ctypes.c_double * n)()
        view = np.frombuffer(buf, dtype=np.float64)
        set_ = getattr(self._slave, _API[self.fmi][2])
        component = self._slave.component
        extra = (n,) if self.fmi == 3 else ()

        def write(values):
            view[:] = values
            try:
                set_(component, vr, n, buf, *extra)
            except FMICallException as exc:
                raise call_error(self.path, self._instance_name, exc.function, exc.status) from None

        return write

    def get(self, names):
        """Current values of the named Float64 variables, shape (len(names),)."""
        return self.reader(names)()

    def stepper(self):
        """A function (t, h) -> None that calls fmi3DoStep (fmi2DoStep), with its status checked by fmpy."""
        from fmpy.fmi1 import FMICallException

        component = self._slave.component
        if self.fmi == 2:
            do_step2 = self._slave.fmi2DoStep

            def step2(t, h):
                try:
                    do_step2(component, t, h, True)
                except FMICallException as exc:
                    raise call_error(self.path, self._instance_name, exc.function, exc.status, t) from None

            return step2
        do_step = self._slave.fmi3DoStep
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        refs = [ctypes.byref(f) for f in flags] + [ctypes.byref(last)]
        terminate = flags[1]

        def step(t, h):
            try:
                do_step(component, t, h, True, *refs)
            except FMICallException as exc:
                raise call_error(self.path, self._instance_name, exc.function, exc.status, t) from None
            if terminate.value:
                raise terminate_error(self.path, self._instance_name, last.value)

        return step


def release(instance, terminate=False):
    """Terminate (optionally), free and unload an fmpy FMU instance, ignoring failures.

    Used on the way out of a run, often because of an error: a failing
    teardown must not hide the error that led here.
    """
    for call in (("terminate",) if terminate else ()) + ("freeInstance", "freeLibrary"):
        try:
            getattr(instance, call)()
        except Exception:
            pass


#: Status names by value, the same for ``fmi3Status`` and ``fmi2Status`` (``fmi3`` or ``fmi2`` before them).
FMI_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal")


def status_name(status, function="fmi3"):
    """``fmi3Error`` for 3 (``fmi2Error`` for an fmi2 ``function``): an FMI status by name, else as it is."""
    prefix = "fmi2" if str(function).startswith("fmi2") else "fmi3"
    ok = isinstance(status, int) and 0 <= status < len(FMI_STATUS)
    return prefix + FMI_STATUS[status] if ok else str(status)


def call_error(path, instance, function, status, t=None):
    """The one-line :class:`FMICallError` of an FMI call that returned a failing ``status``.

    Parameters
    ----------
    path : str
        The FMU file.
    instance : str
        The instance name.
    function : str
        The FMI C function, e.g. ``"fmi3DoStep"``.
    status : int
    t : float, optional
        Simulated time of the call, s; None when the caller does not know it
        (:func:`cosim.engine.master.run_loop` adds it).

    Returns
    -------
    FMICallError
        With ``path``, ``instance`` and ``time`` (s or None) as attributes too.
    """
    at = "" if t is None else f" at t = {t:.6g} s"
    err = FMICallError(f"FMI call {function} of instance {instance!r} ({path}) failed with status "
                       f"{status_name(status, function)}{at}; the FMU may be broken or given values it rejects",
                       function=function, status=status)
    err.path, err.instance, err.time = path, instance, t
    return err


def terminate_error(path, instance, t):
    """The :class:`FMICallError` of a doStep that asked to terminate; ``t`` its last successful time, s."""
    err = FMICallError(f"the FMU instance {instance!r} ({path}) asked to terminate in fmi3DoStep at "
                       f"t = {t:.6g} s", function="fmi3DoStep", status="terminate")
    err.path, err.instance, err.time = path, instance, t
    return err


def non_finite_error(fmu, names, values, t):
    """The :class:`FMUError` of outputs read non-finite from ``fmu`` (a CoSimulationFMU) at ``t`` s.

    Names the first non-finite of ``names`` (their ``values``), the read
    function and its status (OK: the model, not the call, failed).
    """
    bad = [i for i, v in enumerate(values) if not np.isfinite(v)]
    which = f"{names[bad[0]]} = {float(values[bad[0]])!r}" if bad else "non-finite outputs"
    version = getattr(fmu, "fmi", 3)
    function = _API.get(version, _API[3])[1]
    return FMUError(f"{function} of instance {fmu.instance_name!r} ({fmu.path}) returned {which} with status "
                    f"{status_name(0, function)} at t = {t:.6g} s; the model failed there: check its parameters "
                    "and start values")


def no_binary_error(path, md):
    """The :class:`FMUError` of an FMU without a binary for this platform, or None if it has one."""
    import fmpy

    here = fmpy.platform_tuple if fmi_major(md) == 3 else fmpy.platform
    identifier = md.coSimulation.modelIdentifier
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    if any(n.startswith(f"binaries/{here}/{identifier}.") for n in names):
        return None
    there = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2 and
                    n.split("/")[1]})
    return FMUError(f"{path} has no binary for this platform ({here}"
                    + (f"; it has {', '.join(there)}" if there else "; it has none")
                    + "): build the FMU on this machine ('make fmu') or get one for this platform")


def instantiate_error(path, instance, md, exc):
    """The :class:`FMUError` of an instantiate call that gave no instance (fmpy: "Failed to instantiate FMU")."""
    function = "fmi2Instantiate" if fmi_major(md) == 2 else "fmi3InstantiateCoSimulation"
    token = "guid" if fmi_major(md) == 2 else "instantiationToken"
    return FMUError(f"the binary of {path} gave no instance {instance!r} ({first_line(exc)}; {function} "
                    f"returned NULL): its {token} {md.guid!r} is probably not the binary's; rebuild the FMU "
                    "('make fmu')")


def fmi_errors(path, instance="leg", t=None):
    """Context manager turning fmpy's FMICallException into a one-line FMICallError (:func:`call_error`)."""
    return _fmi_errors(path, instance, t)


class _fmi_errors:
    def __init__(self, path, instance="leg", t=None):
        self.path = path
        self.instance = instance
        self.t = t

    def __enter__(self):
        return self

    def __exit__(self, typ, exc, tb):
        from fmpy.fmi1 import FMICallException

        if exc is not None and isinstance(exc, FMICallException):
            raise call_error(self.path, self.instance, exc.function, exc.status, self.t) from exc
        return False


def first_line(exc):
    """The first line of an exception's message, or its type's name if it has none."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


class FMUPool:
    """Open FMU instances kept across runs and reused with ``fmi3Reset``.

    A design sweep runs thousands of short co-simulations of the same FMUs;
    unpacking and loading an FMU for each costs more than a short run. The
    master asks the pool for an instance by FMU file and instance name: the
    first request opens it, later ones restart it (:meth:`CoSimulationFMU.restart`).

    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self):
        self._open = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def acquire(self, path, start_values=None, instance_name="leg"):
        """An initialised instance of the FMU at ``path`` with ``start_values`` set.

        Returns
        -------
        CoSimulationFMU
            Owned by the pool: do not close it.
        """
        key = (os.path.abspath(os.fspath(path)), instance_name)
        fmu = self._open.get(key)
        if fmu is None:
            fmu = CoSimulationFMU(path, start_values=start_values, instance_name=instance_name)
            fmu.open()
            self._open[key] = fmu
        else:
            fmu.restart(start_values)
        return fmu

    def close(self):
        """Close every instance the pool holds."""
        fmus, self._open = list(self._open.values()), {}
        for fmu in fmus:
            fmu.close()
