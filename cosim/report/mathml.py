"""Formulas as presentation MathML, which browsers render natively (no script, no network).

sympy prints the entries; matrices are laid out here as ``<mtable>`` with
CSS brackets (class ``mat``), so they look right without a math font that
has stretchy glyphs.
"""

from __future__ import annotations

import html

import sympy as sp

from cosim.leg.symbolic import THETA

_t1, _t2, _t3 = THETA

#: The study's short names: c_i = cos(theta_i), s_i = sin(theta_i), c_23 = cos(theta_2 + theta_3), ...
ABBREVIATIONS = {
    sp.cos(_t2 + _t3): sp.Symbol("c_23"),
    sp.sin(_t2 + _t3): sp.Symbol("s_23"),
    **{sp.cos(t): sp.Symbol(f"c_{i + 1}") for i, t in enumerate(THETA)},
    **{sp.sin(t): sp.Symbol(f"s_{i + 1}") for i, t in enumerate(THETA)},
}


def abbreviate(expr):
    """``expr`` with sin/cos of the joint angles written as s_i, c_i, s_23, c_23."""
    return expr.xreplace(ABBREVIATIONS) if hasattr(expr, "xreplace") else expr


def inner(expr, short=True):
    """Presentation MathML of one sympy expression, without the ``<math>`` element."""
    expr = sp.sympify(expr)
    if short:
        expr = abbreviate(expr)
    return sp.printing.mathml(expr, printer="presentation")


def matrix(M, short=True):
    """A sympy matrix (or nested list of expressions) as a bracketed ``<mtable>``."""
    rows = M.tolist() if hasattr(M, "tolist") else M
    body = "".join("<mtr>" + "".join(f"<mtd>{inner(e, short)}</mtd>" for e in row) + "</mtr>" for row in rows)
    return f'<mtable class="mat">{body}</mtable>'


def number_matrix(A, fmt="{:.3f}"):
    """A numeric 2D array as a bracketed ``<mtable>`` of ``<mn>``, formatted with ``fmt``."""
    body = "".join(
        "<mtr>" + "".join(f"<mtd>{_mn(fmt.format(_clean(x)))}</mtd>" for x in row) + "</mtr>" for row in A)
    return f'<mtable class="mat">{body}</mtable>'


def mi(name):
    """An identifier, e.g. ``mi('T')``."""
    return f"<mi>{html.escape(name)}</mi>"


def sub_sup(base, sub=None, sup=None):
    """``base`` with a subscript and/or superscript (strings of MathML or plain text)."""
    b = base if base.startswith("<") else mi(base)
    s = None if sub is None else (sub if str(sub).startswith("<") else _token(str(sub)))
    p = None if sup is None else (sup if str(sup).startswith("<") else _token(str(sup)))
    if s is not None and p is not None:
        return f"<msubsup>{b}{s}{p}</msubsup>"
    if s is not None:
        return f"<msub>{b}{s}</msub>"
    return f"<msup>{b}{p}</msup>"


def equation(*parts, display=True, small=False):
    """A ``<math>`` element joining MathML ``parts``; plain strings '=', '+', ... become operators."""
    items = [p if p.startswith("<") else f"<mo>{html.escape(p)}</mo>" if p in _OPERATORS else mi(p) for p in parts]
    kind = "block" if display else "inline"
    cls = ' class="small"' if small else ""
    return f'<math display="{kind}"{cls}><mrow>{"".join(items)}</mrow></math>'


_OPERATORS = ("=", "+", "−", "-", "×", "·", ",", "≈", "(", ")")


def _token(text):
    return f"<mn>{text}</mn>" if text.isdigit() else f"<mi>{html.escape(text)}</mi>"


def _mn(text):
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]  # "-0.000" reads as a sign error
    if text.startswith("-"):
        return f"<mrow><mo>−</mo><mn>{text[1:]}</mn></mrow>"
    return f"<mn>{text}</mn>"


def _clean(x):
    x = float(x)
    return 0.0 if abs(x) < 5e-13 else x
