"""The layout measures of ftcbook.book.layout on small trees with known answers (the rules
themselves are asserted on the real tree by tests/test_layout.py)."""

import re
from pathlib import Path

from ftcbook.book import layout

ROOT = Path(__file__).resolve().parents[2]


def test_the_limits_are_those_the_readme_states():
    """The README promises the rules; the constants must be the same numbers."""
    text = " ".join((ROOT / "README.md").read_text().split())
    m = re.search(r"no module over (\d+) lines, no function over (\d+), no run of (\w+) lines "
                  r"repeated in the library, no chapter code cell over (\d+) lines", text)
    words = {"five": 5, "six": 6, "seven": 7, "eight": 8}
    assert m, "README no longer states the layout rules"
    assert (layout.MAX_MODULE_LINES, layout.MAX_FUNCTION_LINES, layout.MIN_REPEAT,
            layout.MAX_CELL_LINES) == (int(m[1]), int(m[2]), words[m[3]], int(m[4]))


def test_repeated_runs_pair_exactly_the_shared_windows(tmp_path):
    """Two files sharing 7 non-trivial lines share 2 windows of 6; a file repeating nothing
    pairs with nothing; trivial lines (brackets, imports) do not count."""
    shared = [f"v{i} = f({i})" for i in range(7)]
    (tmp_path / "a.py").write_text("\n".join(["import os", "a0 = 1", *shared]) + "\n")
    (tmp_path / "b.py").write_text("\n".join([*shared, ")", "b9 = 2"]) + "\n")
    (tmp_path / "c.py").write_text("\n".join(f"c{i} = {i}" for i in range(10)) + "\n")
    assert layout.repeated_runs(tmp_path) == [("a.py:3", "b.py:1"), ("a.py:4", "b.py:2")]
    assert layout.repeated_runs(tmp_path, n=8) == []


def test_machinery_imports_spare_the_book_folder_only(tmp_path):
    """A module under book/ may import the machinery; a method module may import only checks,
    whatever its depth."""
    for rel in ("book/x.py", "fdi/book.py", "fdi/deep/y.py"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("from ftcbook.book.tables import show_table\n"
                                    "from ftcbook.book.checks import finite\n")
    assert layout.machinery_imports(tmp_path) == [
        "fdi/book.py: from ftcbook.book.tables import show_table",
        "fdi/deep/y.py: from ftcbook.book.tables import show_table"]
