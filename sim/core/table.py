"""One table renderer: the same rows as terminal text, Markdown or HTML.

The cells are strings made by their owner (:func:`sim.ci.digest.table_row`,
:func:`sim.report.markdown.row`); this module only lays them out, so a column added there
shows in the terminal, the GitHub step summary, README and the HTML report alike.
"""

from __future__ import annotations

from collections.abc import Sequence
from html import escape

Rows = Sequence[Sequence[str]]


def text(header: Sequence[str], rows: Rows) -> str:
    """Columns padded to their widest cell, two spaces apart, one line per row."""
    widths = [max(len(r[c]) for r in [header, *rows]) for c in range(len(header))]
    return "".join("  ".join(x.ljust(w) for x, w in zip(r, widths, strict=True)).rstrip()
                   + "\n" for r in [header, *rows])


def _md(cell: str) -> str:
    # a pipe would end the cell, a line break the row
    return cell.replace("|", "\\|").replace("\n", " ")


def markdown(header: Sequence[str], rows: Rows) -> str:
    """A GitHub-flavoured Markdown table (a pipe table), cells escaped."""
    lines = ["| " + " | ".join(map(_md, header)) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(map(_md, r)) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def html(header: Sequence[str], rows: Rows, cls: str = "",
         row_classes: Sequence[str] | None = None,
         column_classes: Sequence[str] | None = None, raw: bool = False) -> str:
    """An HTML table; cells are escaped unless ``raw`` (then they are HTML already).

    ``row_classes`` gives each ``tr`` a class, ``column_classes`` each column's ``td``
    (empty string: none).
    """
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    cols = column_classes or [""] * len(header)
    body = []
    for k, row in enumerate(rows):
        rc = f' class="{row_classes[k]}"' if row_classes else ""
        tds = [(f'<td class="{c}">' if c else "<td>") + (x if raw else escape(x)) + "</td>"
               for x, c in zip(row, cols, strict=True)]
        body.append(f"<tr{rc}>" + "".join(tds) + "</tr>")
    attr = f' class="{cls}"' if cls else ""
    return (f"<table{attr}><thead><tr>{head}</tr></thead><tbody>" + "".join(body)
            + "</tbody></table>")
