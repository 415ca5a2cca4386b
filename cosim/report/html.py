"""The report's HTML: one self-contained page (inline CSS, figures as data: URIs, MathML).

Nothing here refers to a resource by URL, so the page renders offline and
prints to PDF as it is.
"""

from __future__ import annotations

import base64
import html

CSS = """
@page { size: A4; margin: 16mm 14mm 16mm 14mm; }
body { font-family: "DejaVu Serif", "Liberation Serif", serif; font-size: 10.5pt; line-height: 1.4;
       max-width: 180mm; margin: 0 auto; color: #111; }
h1 { font-size: 18pt; margin-bottom: 0.2em; }
h2 { font-size: 13.5pt; border-bottom: 1px solid #999; margin-top: 1.4em; break-after: avoid; }
h3 { font-size: 11pt; margin-bottom: 0.3em; break-after: avoid; }
p.meta { color: #444; font-size: 9pt; margin-top: 0; }
table.data { border-collapse: collapse; margin: 0.6em 0; font-size: 9.5pt; break-inside: avoid; }
table.data th, table.data td { border: 1px solid #888; padding: 2px 6px; text-align: right; }
table.data th { background: #eee; }
table.data td.l, table.data th.l { text-align: left; }
td.bad { color: #a00; font-weight: bold; }
td.ok { color: #060; }
figure { margin: 0.8em 0; break-inside: avoid; text-align: center; }
figure img { max-width: 100%; }
figcaption { font-size: 9pt; color: #222; text-align: left; margin-top: 0.3em; }
div.note { border-left: 3px solid #c60; background: #fff6ea; padding: 0.3em 0.8em; margin: 0.6em 0;
           break-inside: avoid; print-color-adjust: exact; -webkit-print-color-adjust: exact; }
math[display="block"] { margin: 0.5em 0; }
math.small { font-size: 82%; }
math { font-size: 105%; }
mtable.mat { padding: 0 0.45em; border-left: 1.3px solid; border-right: 1.3px solid;
  background:
    linear-gradient(currentColor, currentColor) left top / 0.35em 1.3px no-repeat,
    linear-gradient(currentColor, currentColor) left bottom / 0.35em 1.3px no-repeat,
    linear-gradient(currentColor, currentColor) right top / 0.35em 1.3px no-repeat,
    linear-gradient(currentColor, currentColor) right bottom / 0.35em 1.3px no-repeat;
  print-color-adjust: exact; -webkit-print-color-adjust: exact; }
mtable.mat mtd { padding: 0.15em 0.5em; }
code { font-family: "DejaVu Sans Mono", monospace; font-size: 9pt; }
section { break-before: auto; }
figure.viewer { text-align: left; }
@media print { figure.viewer .cosim-viewer { display: none; } }
"""


def esc(text):
    """HTML-escape plain text."""
    return html.escape(str(text), quote=True)


def page(title, subtitle, sections):
    """The whole document.

    Parameters
    ----------
    title, subtitle : str
        Plain text.
    sections : list of (str, str)
        (heading, HTML body) in order; headings are numbered 1..n.
    """
    body = "".join(
        f'<section id="s{i}"><h2>{i}. {esc(head)}</h2>\n{content}</section>\n'
        for i, (head, content) in enumerate(sections, 1))
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        f"<title>{esc(title)}</title><style>{CSS}</style></head>\n<body>\n"
        f"<h1>{esc(title)}</h1><p class=\"meta\">{subtitle}</p>\n{body}</body></html>\n"
    )


def figure(png, caption, fig_id):
    """An embedded PNG figure with a numbered caption.

    Parameters
    ----------
    png : bytes
        PNG file content.
    caption : str
        HTML of the caption (after "Figure N:").
    fig_id : str
        Element id, e.g. "fig-singularity-map".
    """
    data = base64.b64encode(png).decode("ascii")
    return (f'<figure id="{esc(fig_id)}" class="fig"><img alt="{esc(fig_id)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{caption}</figcaption></figure>\n')


def table(header, rows, cls="data", left_columns=(0,), cell_classes=None):
    """A table of already-formatted cells (HTML strings).

    Parameters
    ----------
    header : list of str
    rows : list of list of str
    left_columns : iterable of int
        Columns aligned left (text); the others are right-aligned (numbers).
    cell_classes : dict of (row, col) -> str, optional
        Extra CSS class of single cells (e.g. "bad").
    """
    left = set(left_columns)
    cell_classes = cell_classes or {}
    head = "".join(f'<th class="{"l" if j in left else ""}">{h}</th>' for j, h in enumerate(header))
    body = []
    for i, row in enumerate(rows):
        cells = []
        for j, c in enumerate(row):
            classes = " ".join(x for x in ("l" if j in left else "", cell_classes.get((i, j), "")) if x)
            cells.append(f'<td class="{classes}">{c}</td>')
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>\n'


def note(html_text):
    """A highlighted remark (where the study is wrong or imprecise)."""
    return f'<div class="note">{html_text}</div>\n'


def p(html_text):
    """A paragraph of ``html_text`` (already escaped where needed)."""
    return f"<p>{html_text}</p>\n"
