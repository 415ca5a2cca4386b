"""Hexapod-leg co-simulation workbench.

Modules, one job each:

* :mod:`cosim.kinematics` -- DH model, transforms, Jacobian (numpy);
* :mod:`cosim.fmu` -- loading and stepping an FMI 3.0 Co-Simulation FMU (fmpy);
* :mod:`cosim.controller` -- the study's inverse-Jacobian velocity controller;
* :mod:`cosim.trajectory` -- desired foot paths: scenarios and waypoint files;
* :mod:`cosim.master` -- the fixed-step co-simulation loop;
* :mod:`cosim.results` -- results arrays, CSV output and the run summary;
* :mod:`cosim.figures` -- every figure (foot path, torques, the leg drawn, gain design, report), on matplotlib Figure;
* :mod:`cosim.cli` -- the ``python -m cosim`` command line.

SI units throughout (m, rad, s); mm and degrees only where a person reads.
"""

__version__ = "0.1.0"
