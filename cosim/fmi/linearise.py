"""Linear model of an FMU around an operating point, by finite differences through Model Exchange.

The FMU's own equations are linearised, not a model of them: with the FMU
instantiated for Model Exchange and initialised like the co-simulation
(same start values), each continuous state and each input is perturbed in
turn by +-delta, and the state derivatives and outputs the FMU returns are
differenced centrally::

    A = d(xdot)/dx,  B = d(xdot)/du,  C = dy/dx,  D = dy/du

so that ``dx/dt = A dx + B du``, ``dy = C dx + D du`` near ``(x0, u0)``.
"""

from __future__ import annotations

import ctypes
import shutil
from dataclasses import dataclass

import numpy as np

from cosim.errors import FMUError
from cosim.fmi.fmu import fmi_errors, load_fmu_library, read_model_description, release, value_references


@dataclass
class LinearModel:
    """Continuous-time linearisation of an FMU.

    Attributes
    ----------
    A : 2D array, shape (n, n)
    B : 2D array, shape (n, m)
    C : 2D array, shape (p, n)
    D : 2D array, shape (p, m)
        In the FMU's units (SI): states as the FMU declares them (rad, rad/s,
        ...), inputs ``inputs``, outputs ``outputs``.
    x0 : 1D array, shape (n,) -- the operating point's states
    u0 : 1D array, shape (m,) -- the operating point's inputs
    xdot0 : 1D array, shape (n,) -- state derivatives there (0 at an equilibrium)
    states, inputs, outputs : tuple of str -- FMU variable names
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    xdot0: np.ndarray
    states: tuple
    inputs: tuple
    outputs: tuple

    def state_space(self):
        """The model as a python-control continuous-time StateSpace."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, inputs=list(self.inputs),
                          outputs=list(self.outputs), states=list(self.states))


def linearise(fmu_path, inputs, outputs, start_values=None, u0=None, rel_delta=1e-6, trim=None):
    """Linearise the FMU at ``fmu_path`` around its initial state.

    Parameters
    ----------
    fmu_path : str
        FMI 3.0 FMU with a Model Exchange interface.
    inputs, outputs : sequence of str
        Input and output variable names.
    start_values : dict of str to float, optional
        Set before initialisation, as for :class:`~cosim.fmi.fmu.CoSimulationFMU`
        (lengths, initial joint angles).
    u0 : 1D array_like, shape (len(inputs),), optional
        Inputs at the operating point; default 0.
    rel_delta : float
        Perturbation, relative to ``max(1, |value|)``.
    trim : (sequence of str, sequence of str), optional
        ``(free, held)``: before linearising, the states named in ``free``
        are adjusted (Newton's method on the FMU's own derivatives) until
        the derivatives of the states named in ``held`` vanish, e.g. a
        servo's integrator states until the joint accelerations are 0: the
        leg holding still against gravity.

    Returns
    -------
    LinearModel
    """
    import fmpy
    from fmpy.fmi3 import FMU3Model

    md = read_model_description(fmu_path)
    if md.modelExchange is None:
        raise FMUError(f"{fmu_path} has no Model Exchange interface; it cannot be linearised here")
    start_values = dict(start_values or {})
    in_refs = value_references(md, list(inputs), "inputs")
    out_refs = value_references(md, list(outputs), "outputs")
    start_refs = value_references(md, list(start_values), "start values")
    states = tuple(d.variable.derivative.name for d in md.derivatives)
    n, m, p = len(states), len(in_refs), len(out_refs)
    u0 = np.zeros(m) if u0 is None else np.asarray(u0, dtype=float).reshape(m)

    unzipdir = fmpy.extract(fmu_path)
    fmu = None
    try:
        fmu = load_fmu_library(FMU3Model, guid=md.guid, unzipDirectory=unzipdir,
                               modelIdentifier=md.modelExchange.modelIdentifier, instanceName="linearise")
        with fmi_errors(fmu_path):
            fmu.instantiate()
            if start_refs:
                fmu.setFloat64(start_refs, [float(v) for v in start_values.values()])
            fmu.setFloat64(in_refs, u0.tolist())
            fmu.enterInitializationMode(startTime=0.0)
            fmu.exitInitializationMode()
            fmu.enterContinuousTimeMode()

            xbuf = (ctypes.c_double * n)()
            dbuf = (ctypes.c_double * n)()
            fmu.getContinuousStates(xbuf, n)
            x0 = np.array(xbuf[:])

            def evaluate(x, u):
                xbuf[:] = list(x)
                fmu.setContinuousStates(xbuf, n)
                fmu.setFloat64(in_refs, list(u))
                fmu.getContinuousStateDerivatives(dbuf, n)
                return np.array(dbuf[:]), np.array(fmu.getFloat64(out_refs))

            if trim is not None:
                free = [states.index(name) for name in trim[0]]
                held = [states.index(name) for name in trim[1]]
                for _ in range(20):
                    f0 = evaluate(x0, u0)[0][held]
                    if np.max(np.abs(f0)) < 1e-12:
                        break
                    Jt = np.empty((len(held), len(free)))
                    for c, j in enumerate(free):
                        dx = np.zeros(n)
                        dx[j] = rel_delta * max(1.0, abs(x0[j]))
                        Jt[:, c] = (evaluate(x0 + dx, u0)[0][held] - evaluate(x0 - dx, u0)[0][held]) / (2 * dx[j])
                    x0[free] -= np.linalg.lstsq(Jt, f0, rcond=None)[0]
                else:
                    raise FMUError(f"could not trim {fmu_path}: derivatives of {', '.join(trim[1])} stay at "
                                   f"{np.max(np.abs(f0)):.3g}")
            xdot0, _ = evaluate(x0, u0)
            A, C = np.empty((n, n)), np.empty((p, n))
            for j in range(n):
                dx = np.zeros(n)
                dx[j] = rel_delta * max(1.0, abs(x0[j]))
                fp, yp = evaluate(x0 + dx, u0)
                fm, ym = evaluate(x0 - dx, u0)
                A[:, j] = (fp - fm) / (2 * dx[j])
                C[:, j] = (yp - ym) / (2 * dx[j])
            B, D = np.empty((n, m)), np.empty((p, m))
            for j in range(m):
                du = np.zeros(m)
                du[j] = rel_delta * max(1.0, abs(u0[j]))
                fp, yp = evaluate(x0, u0 + du)
                fm, ym = evaluate(x0, u0 - du)
                B[:, j] = (fp - fm) / (2 * du[j])
                D[:, j] = (yp - ym) / (2 * du[j])
            fmu.terminate()
    finally:
        if fmu is not None:
            release(fmu)
        shutil.rmtree(unzipdir, ignore_errors=True)
    return LinearModel(A, B, C, D, x0, u0, xdot0, states, tuple(inputs), tuple(outputs))
