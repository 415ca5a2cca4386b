"""The one-line errors and exit statuses of every command line: a parser class and the guard around a command.

Shared by ``python -m cosim`` (:mod:`cosim.app.cli`) and its ``sweep``
command (:mod:`cosim.sweep.cli`, which may not import the app above it).
"""

from __future__ import annotations

import argparse
import re
import sys

from cosim.errors import CosimError, nearest


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``error: ... (see 'PROG --help')``, exit status 2.

    A mistyped option is named with the closest option of the command it was
    given to (``did you mean --speed?``) and that command's help, not the
    top-level one; a mistyped choice (a command, a controller) with the
    closest choice.
    """

    def parse_args(self, args=None, namespace=None):
        """As argparse's; unknown options are reported by the subcommand they were given to."""
        namespace, extras = self.parse_known_args(args, namespace)
        if extras:
            parser = self._chosen_subparser(namespace)
            unknown = [a for a in extras if a.startswith("-")]
            hint = ""
            if unknown:
                flags = [f for action in parser._actions for f in action.option_strings]
                near = nearest(unknown[0].split("=")[0], flags)
                hint = f"; did you mean {near}?" if near else ""
            parser.error(f"unrecognized arguments: {' '.join(extras)}{hint}")
        return namespace

    def _chosen_subparser(self, namespace):
        """The deepest subcommand's parser that ``namespace`` chose (self if none)."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                chosen = action.choices.get(getattr(namespace, action.dest, None) or "")
                if chosen is not None:
                    return chosen._chosen_subparser(namespace) if isinstance(chosen, OneLineParser) else chosen
        return self

    def error(self, message):
        """Print ``message`` as one line and exit with status 2."""
        # One line, not argparse's usage block: the user asked for --help if they want it.
        match = _INVALID_CHOICE.search(message)
        if match:
            choices = [c.strip().strip("'") for c in match.group(2).split(",")]
            near = nearest(match.group(1), choices)
            if near:
                message += f"; did you mean {near!r}?"
        self.exit(2, f"error: {message} (see '{self.prog} --help')\n")


#: argparse's message for a value not among an argument's choices.
_INVALID_CHOICE = re.compile(r"invalid choice: '([^']*)' \(choose from (.*)\)")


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
        print(f"error: out of memory; {outputs}: make the run shorter (--duration, --cycles, --distance), its step "
              "larger (--step), or --max-steps lower", file=sys.stderr)
        return 2
