"""Exceptions of the co-simulation workbench.

Every error a user can cause derives from :class:`CosimError`; its message is
one line naming the problem and what to do about it, so the command line can
print it as it is and exit non-zero without a traceback. Each is also the
built-in exception a caller would expect (as python-control's
``ControlDimension`` is a ``ValueError``): a malformed value is a
:class:`ValueError`, a broken FMU a :class:`RuntimeError`, so code that does
not know this package can still catch them.
"""


class CosimError(Exception):
    """Base class: a problem the user can fix (bad input, bad FMU, bad path)."""


class FMUError(CosimError, RuntimeError):
    """The FMU file is missing, unreadable, not FMI 3 or 2 Co-Simulation, or lacks variables."""


class FMICallError(FMUError):
    """An FMI function returned an error status, or asked to terminate, while the FMU was running.

    Parameters
    ----------
    message : str
        The one-line message.
    function : str, optional
        The FMI C function that failed, e.g. ``"fmi3DoStep"``.
    status : int or str, optional
        Its ``fmi3Status`` (2 warning, 3 discard, 4 error, 5 fatal), or a
        word such as ``"terminate"``.

    Attributes
    ----------
    function, status
        As given, so a caller can tell a discarded step from a fatal error
        (fmpy's ``FMICallException`` keeps the same two).
    """

    def __init__(self, message, function=None, status=None):
        super().__init__(message)
        self.function = function
        self.status = status


class ConfigError(CosimError, ValueError):
    """A scenario, robot or trajectory file, or a command-line value, is malformed."""


class UnreachableError(CosimError, ValueError):
    """A waypoint or trajectory point lies outside the leg's workspace or joint limits."""


class SingularityError(CosimError, ArithmeticError):
    """The leg reached a configuration where the Jacobian cannot be solved."""


def nearest(word, choices):
    """The choice closest to a mistyped ``word`` (difflib's ratio at least 0.6), or None."""
    import difflib

    near = difflib.get_close_matches(str(word), list(choices), n=1)
    return near[0] if near else None


def did_you_mean(word, choices):
    """``"did you mean 'X'? "`` for the choice :func:`nearest` ``word``, or ``""``: the start of an error's hint."""
    near = nearest(word, choices)
    return f"did you mean {near!r}? " if near is not None else ""


def read_toml(path, what, hint=""):
    """The parsed TOML file ``path``, a user's ``what`` file (robot, sweep, trajectory), or one ConfigError line.

    Every file a user writes is read here, so a missing file, an unreadable one, one that is not UTF-8 and
    one that is not TOML get the same four messages whatever the file is for.

    Parameters
    ----------
    path : str or os.PathLike
    what : str
        The kind of file, as the message names it: ``"robot"``, ``"sweep"``, ``"trajectory"``.
    hint : str, optional
        What to do when the file is missing, e.g. ``"pass --robot FILE"``.

    Returns
    -------
    dict
    """
    import tomllib

    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise ConfigError(f"{what} file not found: {path}" + (f" ({hint})" if hint else "")) from None
    except IsADirectoryError:
        raise ConfigError(f"the {what} file {path} is a directory; pass the path of a .toml file") from None
    except OSError as exc:
        raise ConfigError(f"cannot read the {what} file {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"the {what} file {path} is not valid TOML: not UTF-8 text; save it as UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"the {what} file {path} is not valid TOML: {exc}") from None
