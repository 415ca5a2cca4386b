"""The command line, python -m cosim: it parses options into run specs and writes what the runs return."""
