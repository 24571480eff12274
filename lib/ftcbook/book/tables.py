"""Markdown tables from rows, so chapters show results without assembling strings.

A chapter computes its rows (lists, dicts, or a dict of named rows) and calls :func:`show_table`;
numbers are formatted by one rule per column, ``|`` in a cell is escaped, and the table renders
as a numbered HTML table in the book (:func:`ftcbook.book.build.number_figures_and_tables`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from numbers import Integral, Real
from typing import Any

Row = Sequence[Any] | Mapping[str, Any]


def cell(value: Any, fmt: str = ".3g") -> str:
    """One cell's text: integers as they are, other reals with ``fmt``, the rest by ``str``.

    ``|`` is escaped and newlines become spaces, so a cell cannot break its table.
    """
    if isinstance(value, bool) or value is None:
        text = "—" if value is None else ("yes" if value else "no")
    elif isinstance(value, Integral):
        text = str(int(value))
    elif isinstance(value, Real):
        text = format(float(value), fmt)
    else:
        text = str(value)
    return text.replace("|", "\\|").replace("\n", " ")


def _columns(rows: Sequence[Row], columns: Sequence[str] | None) -> list[str]:
    if columns is not None:
        return list(columns)
    if rows and isinstance(rows[0], Mapping):
        return list(rows[0])
    raise ValueError("columns must be given when the rows are sequences, not dicts")


def markdown_table(rows: Sequence[Row] | Mapping[str, Row], columns: Sequence[str] | None = None,
                   *, index: str | None = None, fmt: str | Mapping[str, str] = ".3g") -> str:
    """A Markdown table of ``rows``.

    Parameters
    ----------
    rows
        Sequences (then ``columns`` names them), dicts (their keys are the columns, in the
        first row's order, unless ``columns`` picks some), or a dict of named rows, whose names
        fill a first column headed ``index``.
    columns
        Column headings (and for dict rows, which keys to show).
    index
        Heading of the first column when ``rows`` is a dict of named rows.
    fmt
        Format spec of the real numbers, one for all columns or one per column heading
        (missing headings use ``.3g``).

    Raises
    ------
    ValueError
        If a row has the wrong length or lacks a column, or there are no columns.
    """
    names: list[str] | None = None
    if isinstance(rows, Mapping):
        names, rows = [str(k) for k in rows], list(rows.values())
    rows = list(rows)
    cols = _columns(rows, columns)
    if not cols:
        raise ValueError("a table needs at least one column")
    spec = (lambda c: fmt) if isinstance(fmt, str) else (lambda c: fmt.get(c, ".3g"))
    lines = []
    for i, row in enumerate(rows):
        if isinstance(row, Mapping):
            missing = [c for c in cols if c not in row]
            if missing:
                raise ValueError(f"row {i} lacks the columns {missing}")
            values = [row[c] for c in cols]
        else:
            values = list(row)
            if len(values) != len(cols):
                raise ValueError(f"row {i} has {len(values)} cells; expected {len(cols)} "
                                 f"({', '.join(cols)})")
        cells = [cell(v, spec(c)) for v, c in zip(values, cols, strict=True)]
        if names is not None:
            cells.insert(0, cell(names[i]))
        lines.append("| " + " | ".join(cells) + " |")
    head = ([index or ""] if names is not None else []) + cols
    return "\n".join(["| " + " | ".join(cell(h) for h in head) + " |",
                      "|" + "---|" * len(head), *lines])


def show_table(rows: Sequence[Row] | Mapping[str, Row], columns: Sequence[str] | None = None,
               *, index: str | None = None, fmt: str | Mapping[str, str] = ".3g") -> None:
    """Display :func:`markdown_table` of the arguments in the running notebook."""
    from IPython.display import Markdown, display

    display(Markdown(markdown_table(rows, columns, index=index, fmt=fmt)))
