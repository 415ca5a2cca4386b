"""Hexapod-leg co-simulation workbench.

One package per domain, highest layer first; a module imports only from the
layers below its own (the import-linter contract in pyproject.toml, checked by
``make lint``; docs/architecture.md draws it):

* :mod:`cosim.app` -- the ``python -m cosim`` command line;
* :mod:`cosim.sweep` -- design sweeps on Dask;
* :mod:`cosim.report` -- ``make report``: the study as HTML and PDF;
* :mod:`cosim.jobs` -- typed run specs, one per command, and the runs that take them;
* :mod:`cosim.design` -- the closed loop's gain design;
* :mod:`cosim.figures` -- every figure, on matplotlib Figure;
* :mod:`cosim.exchange` -- SSP files and the Ecos and libcosim engines;
* :mod:`cosim.hexapod` -- the robot: robot file, gaits, walk, loads, stability, payload, URDF;
* :mod:`cosim.engine` -- the fixed-step co-simulation loop in Python and in C, results;
* :mod:`cosim.control` -- the controller laws (open: the study's; closed: the default);
* :mod:`cosim.fmi` -- the FMI 3.0 and 2.0 driver (fmpy), variable names, parameters, interfaces, linearisation;
* :mod:`cosim.leg` -- the leg description, DH kinematics, the symbolic derivation, foot paths;
* :mod:`cosim.units`, :mod:`cosim.errors`, :mod:`cosim.tables` -- conversions for people, the
  error classes, and the data shared with C, Modelica and make (``make generate``).

SI units throughout (m, rad, s); mm and degrees only where a person reads.
"""

__version__ = "0.1.0"
