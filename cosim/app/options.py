"""Command-line options from spec fields, and specs from what was parsed.

:func:`add_options` turns every field of a spec (:mod:`cosim.jobs.specs`)
into an argparse option (flag, help with its unit and default, choices,
number of values), and :func:`spec_of` turns what was parsed back into the
spec, with the field's own conversion from the typed unit. ``python -m
cosim`` (:mod:`cosim.app.cli`) and the build scripts (``fmus/build_ssp.py``)
use them; nothing else reads a spec through argparse.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

from cosim.jobs import specs


def finite(kind):
    """An argparse ``type``: the text as a finite float, else an error naming ``kind``."""
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{kind} must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{kind} must be finite, got {text!r}")
        return v

    return parse


def whole(kind):
    """An argparse ``type``: the text as an int, written as one or as a float with no fraction (``3e6``)."""
    def parse(text):
        try:
            return int(text)
        except ValueError:
            pass
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{kind} must be a whole number, got {text!r}") from None
        if not (math.isfinite(v) and v.is_integer()):
            raise argparse.ArgumentTypeError(f"{kind} must be a whole number, got {text!r}")
        return int(v)

    return parse


def add_options(parser, spec_class, only=None):
    """Add an option to ``parser`` for every field of ``spec_class`` (those named in ``only``, if given).

    An option left out of the command line is left out of the parsed
    namespace (argparse.SUPPRESS), so the spec's own default applies.
    """
    for f, o in specs.options(spec_class):
        if only is not None and f.name not in only:
            continue
        kwargs = {"help": specs.help_text(f, o).replace("%", "%%")}
        if o.type is float:
            kwargs["type"] = finite(f.name.replace("_", " "))
        elif o.type is int:
            kwargs["type"] = whole(f.name.replace("_", " "))
        if o.allowed() is not None:
            kwargs["choices"] = o.allowed()
        if o.names:
            kwargs.update(nargs=len(o.names), metavar=o.names)
        elif o.many:
            kwargs.update(nargs="+", metavar=o.metavar)
        elif o.metavar:
            kwargs["metavar"] = o.metavar
        if o.positional:
            parser.add_argument(f.name, **kwargs)
            continue
        if f.default is dataclasses.MISSING:
            kwargs["required"] = True
        parser.add_argument(specs.flag(f.name), *o.aliases, dest=f.name, default=argparse.SUPPRESS, **kwargs)
        for switch, value in o.switches:
            parser.add_argument(switch, dest=f.name, action="store_const", const=value, default=argparse.SUPPRESS,
                                help=f"{specs.flag(f.name)} {specs.format_value(value)}")


def given(spec_class, namespace):
    """The fields of ``spec_class`` given on the command line: dict of field name to typed value."""
    return {f.name: getattr(namespace, f.name) for f, _ in specs.options(spec_class) if hasattr(namespace, f.name)}


def spec_of(spec_class, values, parser):
    """The spec of ``values`` (see :func:`given`); a bad value ends ``parser`` with one line naming its option."""
    try:
        return specs.from_user(spec_class, values)
    except specs.SpecError as exc:
        parser.error(exc.named(specs.flag))
