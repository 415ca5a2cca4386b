"""``python -m cosim``: the command line of :mod:`cosim.app.cli`; one line, not a traceback, in a Python without the
project's packages.
"""

import sys

try:
    from cosim.app.cli import main
except KeyboardInterrupt:  # Ctrl-C while the imports load: the same one line as during a run
    print("error: interrupted; no results were written", file=sys.stderr)
    sys.exit(130)
except ModuleNotFoundError as exc:
    if (exc.name or "").split(".")[0] == "cosim":
        raise  # a module of ours missing is a broken checkout, not a set-up step
    # The usual cause: `python` is the system's, not the project's .venv/bin/python that `make setup` made.
    print(f"error: the package {exc.name!r} is not installed in this Python ({sys.executable}); run 'make setup' "
          "once, then use .venv/bin/python -m cosim (or activate .venv)", file=sys.stderr)
    sys.exit(2)

if __name__ == "__main__":
    sys.exit(main())
