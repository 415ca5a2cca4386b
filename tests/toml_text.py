"""TOML text from Python data, for tests that write robot, sweep and trajectory files (no TOML writer in the stdlib).

Every table is written inline (``key = { ... }``), which TOML reads back as
the same data; non-finite floats as TOML's ``nan`` and ``inf``.
"""

import json
import math


def value(v):
    """One TOML value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string: the same escapes
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{json.dumps(str(k))} = {value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x) for x in v) + "]"
    raise TypeError(f"no TOML value for {type(v).__name__}")


def dumps(doc):
    """A TOML document of the dict ``doc``."""
    return "".join(f"{json.dumps(str(k))} = {value(v)}\n" for k, v in doc.items())
