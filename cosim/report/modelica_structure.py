"""The Modelica package's structure, read from its sources for the report (section 6).

A light reader of this project's own style (one class per file, a
description string on every class and declaration, frames joined by
written-out equations); it is not a Modelica parser.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

_CLASS = re.compile(r'^\s*(?:partial\s+)?(model|connector|record|type|block|package|function)\s+(\w+)\s*(?:=\s*[^"]*)?"([^"]*)"',
                    re.M)
_COMPONENT = re.compile(r'^\s{2}(?!parameter|input|output|equation|annotation|end)([A-Z]\w*)\s+(\w+)(\s*\(.*\))?\s*"([^"]*)"\s*;',
                        re.M)
_JOIN = re.compile(r'^\s*(\w+)\.(frame_[ab])\.r_0\s*=\s*(\w+)\.(frame_[ab])\.r_0\s*;', re.M)


@dataclass
class ModelicaClass:
    """One class of the package: kind (model, connector, ...), name, description string."""

    kind: str
    name: str
    description: str


@dataclass
class Component:
    """A component of the top model: class name, instance name, modifiers, description."""

    cls: str
    name: str
    modifiers: str
    description: str


def read_package(package_dir):
    """Classes in ``package.order`` order with their descriptions.

    Parameters
    ----------
    package_dir : str
        Folder with package.order and one .mo file per class.

    Returns
    -------
    list of ModelicaClass
    """
    with open(os.path.join(package_dir, "package.order")) as f:
        names = [line.strip() for line in f if line.strip()]
    out = []
    for name in names:
        path = os.path.join(package_dir, f"{name}.mo")
        if not os.path.isfile(path):
            continue
        with open(path) as f:
            text = f.read()
        m = next((m for m in _CLASS.finditer(text) if m.group(2) == name), None)
        out.append(ModelicaClass(m.group(1) if m else "?", name, m.group(3) if m else ""))
    return out


def read_model(path):
    """Components of a model and the frame joins ``a.frame_x.r_0 = b.frame_y.r_0`` of its equations.

    Returns
    -------
    components : list of Component
    joins : list of (str, str)
        ("b.frame_y", "a.frame_x"): from the earlier frame to the later one.
    """
    with open(path) as f:
        text = f.read()
    head = text.split("\nequation", 1)[0]
    comps = [Component(m.group(1), m.group(2), (m.group(3) or "").strip()[1:-1], m.group(4))
             for m in _COMPONENT.finditer(head)]
    joins = [(f"{m.group(3)}.{m.group(4)}", f"{m.group(1)}.{m.group(2)}") for m in _JOIN.finditer(text)]
    return comps, joins
