"""Design optimisation: a well-kept optimiser (Optuna) asks for designs, the sweep's Dask cluster runs them as trials.

* :mod:`cosim.optimise.spec` -- the optimisation file (TOML): the command each trial runs, its options, the
  variables and their bounds or choices, the objectives and constraints, the model's uncertainty;
* :mod:`cosim.optimise.search` -- the search: batches of trials asked from a seeded sampler over the history,
  run on the cluster, told back; reproducible, resumable;
* :mod:`cosim.optimise.store` -- the trial table on disk, written as trials finish (the journal ``--resume``
  reads), and the best designs;
* :mod:`cosim.optimise.figures` -- convergence and Pareto figures;
* :mod:`cosim.optimise.cli` -- ``python -m cosim optimise FILE --out DIR``.
"""
