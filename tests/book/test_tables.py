"""Markdown tables from rows (ftcbook.book.tables): the exact text of small tables."""

import pytest

from ftcbook.book.tables import cell, markdown_table


def test_cells_format_numbers_by_kind_and_escape_pipes():
    assert [cell(3), cell(2.0 / 3.0), cell(True), cell(None), cell("a|b\nc")] == \
        ["3", "0.667", "yes", "—", "a\\|b c"]
    assert cell(1234.5678, ".1f") == "1234.6"


def table_or_error(*args, **kw):
    """The table's text, or the message of the ValueError it was refused with."""
    try:
        return markdown_table(*args, **kw)
    except ValueError as err:
        return f"refused: {err}"


def test_sequence_rows_give_header_rule_and_one_line_per_row():
    text = table_or_error([[1, 0.5], [2, 1 / 3]], ["n", "x"], fmt={"x": ".2f"})
    assert text == "| n | x |\n|---|---|\n| 1 | 0.50 |\n| 2 | 0.33 |"


def test_named_rows_fill_an_index_column_and_dicts_pick_columns():
    text = table_or_error({"a": {"p": 1, "q": 2.5}, "b": {"p": 3, "q": 4.0}}, index="name")
    assert text == "| name | p | q |\n|---|---|---|\n| a | 1 | 2.5 |\n| b | 3 | 4 |"
    assert markdown_table([{"p": 1, "q": 2}], ["q"]) == "| q |\n|---|\n| 2 |"


def test_bad_tables_are_refused_with_the_row_named():
    with pytest.raises(ValueError, match="at least one column"):
        markdown_table([[1]], [])
    with pytest.raises(ValueError, match=r"row 1 has 1 cells; expected 2 \(n, x\)"):
        markdown_table([[1, 2], [3]], ["n", "x"])
    with pytest.raises(ValueError, match=r"row 0 lacks the columns \['q'\]"):
        markdown_table([{"p": 1}], ["p", "q"])
    with pytest.raises(ValueError, match="columns must be given"):
        markdown_table([[1, 2]])
