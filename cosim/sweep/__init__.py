"""Design sweeps: many co-simulations of one command over a grid and/or Latin hypercube, on Dask.

Modules: :mod:`~cosim.sweep.spec` (the sweep file), :mod:`~cosim.sweep.points`
(grid, Latin hypercube), :mod:`~cosim.sweep.kinds` (what a point runs),
:mod:`~cosim.sweep.worker` (one point, on a worker), :mod:`~cosim.sweep.store`
(the table on disk), :mod:`~cosim.sweep.figures`, :mod:`~cosim.sweep.cli`.
"""
