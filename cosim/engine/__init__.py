"""The co-simulation engine: the master loop (Python and compiled C), its native sources, and the run's results."""
