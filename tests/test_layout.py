"""The book's layout rules (issue 14), measured on the tree: small modules of one idea, short
functions, no code repeated in the library, and chapters that read as prose."""

from pathlib import Path

import pytest

from ftcbook.book import layout

ROOT = Path(__file__).resolve().parents[1]
CHAPTERS = sorted((ROOT / "chapters").glob("[0-9][0-9]_*.py"))


def test_no_module_over_the_limit():
    big = {m: n for m, n in layout.modules().items() if n > layout.MAX_MODULE_LINES}
    assert not big, f"modules over {layout.MAX_MODULE_LINES} lines (split them by idea): {big}"


def test_no_function_over_the_limit():
    long = layout.long_functions()
    assert not long, f"functions over {layout.MAX_FUNCTION_LINES} lines: {long}"


def test_no_code_repeated_in_the_library():
    runs = layout.repeated_runs()
    assert not runs, f"runs of {layout.MIN_REPEAT} lines found twice: {runs}"


def test_machinery_apart_from_the_methods():
    """Methods may import the book's machinery only to validate input (ftcbook.book.checks)."""
    assert layout.machinery_imports() == []


@pytest.mark.parametrize("path", CHAPTERS, ids=[p.stem for p in CHAPTERS])
def test_chapter_reads_as_prose(path):
    shape = layout.chapter_shape(path)
    assert shape.longest_cell <= layout.MAX_CELL_LINES, (
        f"{path.name}: code cells of {sorted(shape.cell_lines)[-3:]} lines; at most "
        f"{layout.MAX_CELL_LINES}")
    assert shape.code_lines < shape.prose_lines, (
        f"{path.name}: {shape.code_lines} lines of code against {shape.prose_lines} of prose")


def test_the_measures_see_what_they_measure(tmp_path):
    """The rules fail on a tree that breaks them (so the tests above can fail)."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    body = "\n".join(f"    x{i} = {i} * y" for i in range(90))
    (pkg / "a.py").write_text(f"def f(y):\n{body}\n    return x0\n")
    (pkg / "b.py").write_text(f"def g(y):\n{body}\n    return x1\n")
    assert layout.long_functions(pkg) == {"a.py:f": 92, "b.py:g": 92}
    assert ("a.py:2", "b.py:2") in layout.repeated_runs(pkg)
    assert layout.modules(pkg) == {"a.py": 92, "b.py": 92}
    chapter = tmp_path / "01_x.py"
    chapter.write_text("# %% [markdown]\n# # T\n# > s\n\n# %%\n" + "x = 1\n" * 30)
    shape = layout.chapter_shape(chapter)
    assert (shape.prose_lines, shape.code_lines, shape.longest_cell) == (2, 30, 30)
    (pkg / "c.py").write_text("from ftcbook.book.tables import show_table\n"
                              "from ftcbook.book.checks import as_batch\n")
    assert layout.machinery_imports(pkg) == ["c.py: from ftcbook.book.tables import show_table"]
