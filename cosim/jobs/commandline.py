"""The one-line errors and exit statuses of every command line: a parser class and the guard around a command.

Shared by ``python -m cosim`` (:mod:`cosim.app.cli`) and its ``sweep``
command (:mod:`cosim.sweep.cli`, which may not import the app above it).
"""

from __future__ import annotations

import argparse
import sys

from cosim.errors import CosimError


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``error: ... (see 'PROG --help')``, exit status 2."""

    def error(self, message):
        """Print ``message`` as one line and exit with status 2."""
        # One line, not argparse's usage block: the user asked for --help if they want it.
        self.exit(2, f"error: {message} (see '{self.prog} --help')\n")


def guarded(run, *args, outputs="no results were written"):
    """``run(*args)`` with every error a user can cause turned into one line on stderr and an exit status.

    Returns the exit status: ``run``'s (0 if it returns None), 2 for a
    :class:`CosimError` or memory exhaustion, 130 for Ctrl-C. ``outputs``
    says, in the message, what was not left behind.
    """
    try:
        return run(*args) or 0
    except CosimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"error: interrupted; {outputs}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of our output went away (e.g. `| head`): nothing left to say to it.
        sys.stdout = None
        return 0
    except MemoryError:
        print(f"error: out of memory; {outputs}: use a larger --step or a shorter --duration", file=sys.stderr)
        return 2
