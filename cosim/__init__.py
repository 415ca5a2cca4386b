"""Hexapod-leg co-simulation workbench.

Modules, one job each:

* :mod:`cosim.leg.kinematics` -- DH model, transforms, Jacobian (numpy);
* :mod:`cosim.fmi.fmu` -- loading and stepping an FMI 3.0 Co-Simulation FMU (fmpy);
* :mod:`cosim.control` -- the study's inverse-Jacobian velocity controller;
* :mod:`cosim.leg.trajectory` -- desired foot paths: scenarios and waypoint files;
* :mod:`cosim.engine.master` -- the fixed-step co-simulation loop;
* :mod:`cosim.engine.results` -- results arrays, CSV output and the run summary;
* :mod:`cosim.figures` -- every figure (foot path, torques, the leg drawn, gain design, report), on matplotlib Figure;
* :mod:`cosim.app.cli` -- the ``python -m cosim`` command line.

SI units throughout (m, rad, s); mm and degrees only where a person reads.
"""

__version__ = "0.1.0"
