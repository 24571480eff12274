"""The book's own layout rules, measured: module and function sizes, repeated code, and how much
of each chapter is prose.

The rules (DEVELOPERS.md, issue 14): a library module holds one idea (at most
:data:`MAX_MODULE_LINES` lines), a function at most :data:`MAX_FUNCTION_LINES`, no run of
:data:`MIN_REPEAT` lines appears twice in the library, and a chapter reads as prose: no code cell
over :data:`MAX_CELL_LINES` lines and fewer lines of code than of prose. ``tests/test_layout.py``
asserts them and the introduction prints the measured tree.
"""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
LIBRARY = ROOT / "lib" / "ftcbook"
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80
MAX_CELL_LINES = 25
MIN_REPEAT = 6
# Lines too generic to make two passages the same code.
_TRIVIAL = re.compile(r"""^(\)|\]|\}|\)\)|\),|\],|\},|"{3}|'{3}|else:|try:|return|pass|"""
                      r"""[A-Za-z_]+\s*:?|from \S+ import .*|import \S+.*|@\w+.*|#.*|-+)$""")


def modules(root: Path = LIBRARY) -> dict[str, int]:
    """Line count of every module under ``root``, keyed by its path relative to ``root``."""
    return {str(p.relative_to(root)): len(p.read_text().splitlines())
            for p in sorted(root.rglob("*.py"))}


def long_functions(root: Path = LIBRARY,
                   limit: int = MAX_FUNCTION_LINES) -> dict[str, int]:
    """Functions and methods longer than ``limit`` lines (decorators and docstring included),
    keyed ``module:qualified name``."""
    out = {}
    for p in sorted(root.rglob("*.py")):
        tree = ast.parse(p.read_text())
        stack = [(tree, "")]
        while stack:
            node, prefix = stack.pop()
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    name = f"{prefix}{child.name}"
                    first = min([child.lineno, *(d.lineno for d in child.decorator_list)])
                    size = child.end_lineno - first + 1
                    if not isinstance(child, ast.ClassDef) and size > limit:
                        out[f"{p.relative_to(root)}:{name}"] = size
                    stack.append((child, name + "."))
    return out


def repeated_runs(root: Path = LIBRARY, n: int = MIN_REPEAT) -> list[tuple[str, str]]:
    """Pairs of places (``module:line``) that share a run of ``n`` non-trivial lines.

    Lines are compared with their indentation stripped; blank lines, imports, lone brackets,
    comments and docstring quotes are skipped (they make no passage the same code)."""
    seen: dict[tuple[str, ...], list[str]] = defaultdict(list)
    for p in sorted(root.rglob("*.py")):
        lines = [(i + 1, s.strip()) for i, s in enumerate(p.read_text().splitlines())]
        kept = [(i, s) for i, s in lines if s and not _TRIVIAL.match(s)]
        for k in range(len(kept) - n + 1):
            window = tuple(s for _, s in kept[k:k + n])
            seen[window].append(f"{p.relative_to(root)}:{kept[k][0]}")
    pairs = []
    for places in seen.values():
        pairs += [(places[0], other) for other in places[1:]]
    return sorted(pairs)


def machinery_imports(root: Path = LIBRARY) -> list[str]:
    """Import lines by which a method module (outside ``book/``) reaches the book's machinery
    other than the input checks (``ftcbook.book.checks``), as ``module path: line``."""
    out = []
    for p in sorted(root.rglob("*.py")):
        if p.relative_to(root).parts[0] == "book":
            continue
        for line in p.read_text().splitlines():
            s = line.strip()
            if s.startswith(("from ftcbook.book", "import ftcbook.book")) and \
                    not s.startswith("from ftcbook.book.checks import"):
                out.append(f"{p.relative_to(root)}: {s}")
    return out


@dataclass(frozen=True)
class ChapterShape:
    """How a chapter reads: non-blank lines of prose and of code, and each code cell's length."""

    name: str
    prose_lines: int
    code_lines: int
    cell_lines: tuple[int, ...]

    @property
    def longest_cell(self) -> int:
        """Non-blank lines of the longest code cell (0 without code)."""
        return max(self.cell_lines, default=0)


def chapter_shape(path: Path) -> ChapterShape:
    """Measure a jupytext percent script (markdown cells are prose, the rest code)."""
    import jupytext

    nb = jupytext.read(path)
    prose, cells = 0, []
    for c in nb.cells:
        n = sum(1 for line in c.source.splitlines() if line.strip())
        if c.cell_type == "markdown":
            prose += n
        else:
            cells.append(n)
    return ChapterShape(Path(path).stem, prose, sum(cells), tuple(cells))
