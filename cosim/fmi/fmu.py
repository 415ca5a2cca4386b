"""Loading and stepping an FMI 3.0 Co-Simulation FMU through fmpy.

Plain functions and one small class over fmpy's FMI 3 API, in the manner of
fmpy itself: every way an FMU can be unusable (missing file, not a zip, not
FMI 3, no Co-Simulation interface, missing variables, a failing FMI call)
becomes an :class:`~cosim.errors.FMUError` whose one-line message says what
is wrong and what to do.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import zipfile

import numpy as np

from cosim.errors import FMICallError, FMUError


#: Model descriptions read in this process, by file identity (see :func:`file_identity`); most recent last.
_DESCRIPTIONS = {}
_DESCRIPTIONS_KEPT = 32


def file_identity(path):
    """What identifies a file's contents without reading it: (real path, device, inode, size, mtime in ns).

    A rebuilt or replaced file (``make fmu`` writes a new one and renames it)
    changes its inode or its mtime, so a cache keyed by this never serves a
    stale copy. None if ``path`` is not a regular file.
    """
    try:
        st = os.stat(path)
    except OSError:
        return None
    if not os.path.isfile(path):
        return None
    return (os.path.realpath(path), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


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
    path = os.fspath(path)
    key = file_identity(path)
    md = _DESCRIPTIONS.pop(key, None) if key is not None else None
    if md is None:
        md = _read_model_description(path)
    if key is not None:
        _DESCRIPTIONS[key] = md
        while len(_DESCRIPTIONS) > _DESCRIPTIONS_KEPT:
            del _DESCRIPTIONS[next(iter(_DESCRIPTIONS))]
    return md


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
    if not str(md.fmiVersion).startswith("3."):
        raise FMUError(f"{path} is an FMI {md.fmiVersion} FMU; this master needs FMI 3.0 Co-Simulation")
    if md.coSimulation is None:
        raise FMUError(f"{path} has no Co-Simulation interface; export it with Co-Simulation enabled")
    return md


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
        from fmpy.fmi3 import FMU3Slave

        md = self.model_description
        try:
            self._unzipdir = fmpy.extract(self.path)
            self._slave = FMU3Slave(
                guid=md.guid,
                unzipDirectory=self._unzipdir,
                modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName=self._instance_name,
            )
        except Exception as exc:
            self.close()
            raise FMUError(f"cannot load the binary of {self.path}: {first_line(exc)} "
                           "(rebuild it with 'make fmu')") from exc
        with _fmi_errors(self.path):
            self._slave.instantiate()
            if self._start_refs:
                self._slave.setFloat64(self._start_refs, [float(v) for v in self._start_values.values()])
            self._slave.enterInitializationMode(startTime=self._start_time)
            self._slave.exitInitializationMode()
        self._initialised = True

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
        with _fmi_errors(self.path):
            self._slave.reset()
            if refs:
                self._slave.setFloat64(refs, [float(v) for v in values.values()])
            self._slave.enterInitializationMode(startTime=self._start_time)
            self._slave.exitInitializationMode()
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
        refs = value_references(self.model_description, names)
        n = len(refs)
        vr = (ctypes.c_uint32 * n)(*refs)
        buf = (ctypes.c_double * n)()
        get = self._slave.fmi3GetFloat64
        component = self._slave.component
        view = np.frombuffer(buf, dtype=np.float64)

        def read():
            get(component, vr, n, buf, n)
            return view.copy()

        return read

    def writer(self, names):
        """A function that sets the named Float64 inputs from a sequence of floats.

        Returns
        -------
        callable (values) -> None, ``values`` of shape (len(names),)
        """
        refs = value_references(self.model_description, names)
        n = len(refs)
        vr = (ctypes.c_uint32 * n)(*refs)
        buf = (ctypes.c_double * n)()
        view = np.frombuffer(buf, dtype=np.float64)
        set_ = self._slave.fmi3SetFloat64
        component = self._slave.component

        def write(values):
            view[:] = values
            set_(component, vr, n, buf, n)

        return write

    def get(self, names):
        """Current values of the named Float64 variables, shape (len(names),)."""
        return self.reader(names)()

    def stepper(self):
        """A function (t, h) -> None that calls fmi3DoStep, with its status checked by fmpy."""
        do_step = self._slave.fmi3DoStep
        component = self._slave.component
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        refs = [ctypes.byref(f) for f in flags] + [ctypes.byref(last)]
        terminate = flags[1]

        def step(t, h):
            do_step(component, t, h, True, *refs)
            if terminate.value:
                raise FMICallError(f"the FMU {self.path} asked to terminate at t = {last.value:.6g} s",
                                   function="fmi3DoStep", status="terminate")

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


def fmi_errors(path):
    """Context manager turning fmpy's FMICallException into a one-line FMICallError."""
    return _fmi_errors(path)


class _fmi_errors:
    def __init__(self, path):
        self.path = path

    def __enter__(self):
        return self

    def __exit__(self, typ, exc, tb):
        from fmpy.fmi1 import FMICallException

        if exc is not None and isinstance(exc, FMICallException):
            raise FMICallError(
                f"FMI call {exc.function} of {self.path} failed with status {exc.status}; "
                "the FMU may be broken or given values it rejects",
                function=exc.function, status=exc.status,
            ) from exc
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
