"""What every page renders with: the colours, the style, tables and inlined images.

The report, its residual section and the fleet page all render through this module, so a
figure or a table looks the same on every page; the figures' backend and PNG export are in
figure.py, so writing a page's text imports no matplotlib.
"""

from __future__ import annotations

import base64
from html import escape

COLOURS = {"lubricant": "#c7843b", "catalyst_ignition": "#b8433a", "catalyst_evvt": "#e39a8f",
           "engine_hardware": "#4f7bb0"}  # one colour per effect of the paper's model, on every page

STYLE = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; max-width: 1080px; margin: 2em auto;
       padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { font-size: 1.25em; margin-top: 1.8em;
     border-bottom: 1px solid #ddd; padding-bottom: 0.2em; }
.sub { color: #666; margin-top: 0; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.93em; }
th, td { padding: 0.3em 0.8em; border-bottom: 1px solid #e4e4e4; text-align: right; }
th { background: #f4f4f4; } td:first-child, th:first-child { text-align: left; }
tr.effect td { background: #fbfbfb; } tr.total td { font-weight: bold; border-top: 2px solid #999; }
.key { display: flex; gap: 2.5em; flex-wrap: wrap; margin: 1em 0; }
.key div { background: #f6f8fb; border-radius: 6px; padding: 0.6em 1em; }
.key b { display: block; font-size: 1.5em; }
img { max-width: 100%; } .note { color: #555; font-size: 0.9em; }
ul.quality li { margin: 0.15em 0; }
@media print { body { max-width: none; margin: 0; } table, img, .key { break-inside: avoid; }
               h2 { break-after: avoid; } }
"""


def img(png: bytes, alt: str) -> str:
    """A PNG inlined as base64, so the page reads offline as one file."""
    return f'<img alt="{escape(alt)}" src="data:image/png;base64,{base64.b64encode(png).decode()}">'


def table(head: list[str], rows: list[list[str]], classes: list[str] | None = None) -> str:
    """Cells are HTML already; the header is text."""
    classes = classes or [""] * len(rows)
    header = "".join(f"<th>{escape(h)}</th>" for h in head)
    body = "".join((f'<tr class="{c}">' if c else "<tr>") + "".join(f"<td>{cell}</td>" for cell in row) + "</tr>"
                   for row, c in zip(rows, classes))
    return f"<table><tr>{header}</tr>{body}</table>"
