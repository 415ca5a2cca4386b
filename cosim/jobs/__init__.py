"""The runs behind the command line and the sweeps: a run spec in, results out, no file written."""
