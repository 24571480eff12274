"""A tour of the tree, read live for the introduction: the library's subpackages and modules and
who imports them, the pipelines with their manifests, the tests, and the layout rules measured.

Every function reads the files as they are now (imports from the syntax tree, line counts from
:func:`ftcbook.book.layout.modules`), so a table built from them cannot drift from the code.
Modules are named ``subpackage.module``; a subpackage's ``__init__`` is named by the subpackage.
"""

from __future__ import annotations

import ast
import json
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from ftcbook.book import layout
from ftcbook.book.manifest import stale_inputs

ROOT = layout.ROOT
LIBRARY = layout.LIBRARY
MAKE_GROUPS = {"MANIFESTS": "verified", "UNVERIFIED_MANIFESTS": "run, not compared",
               "BENCH_MANIFESTS": "benchmark",
               "MUTATION_MANIFEST": "mutation testing (make mutate)"}


def module_name(relative: str) -> str:
    """``fdi/lifted.py`` -> ``fdi.lifted``; ``fdi/__init__.py`` -> ``fdi``."""
    parts = Path(relative).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts) or "ftcbook"


def library_modules(root: Path = LIBRARY) -> dict[str, int]:
    """Line count of every library module, keyed by :func:`module_name`."""
    return {module_name(rel): n for rel, n in layout.modules(root).items()}


def subpackages(root: Path = LIBRARY) -> list[str]:
    """The library's subpackages (folders with an ``__init__.py``), sorted."""
    return sorted(p.parent.name for p in root.glob("*/__init__.py"))


def imports(path: Path, known: Iterable[str]) -> set[str]:
    """The library modules (names in ``known``) a Python file imports, anywhere in it.

    ``from ftcbook.fdi import lifted`` and ``import ftcbook.fdi.lifted`` both give
    ``fdi.lifted``; ``from ftcbook.fdi.lifted import X`` too; a name that is not a module gives
    the package it was imported from.
    """
    known = set(known)
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and \
                (node.module == "ftcbook" or node.module.startswith("ftcbook.")):
            base = node.module.removeprefix("ftcbook").lstrip(".")
            for alias in node.names:
                name = f"{base}.{alias.name}".lstrip(".")
                found.add(name if name in known else base)
        elif isinstance(node, ast.Import):
            found |= {a.name.removeprefix("ftcbook.") for a in node.names
                      if a.name.startswith("ftcbook.")}
    return {m for m in found if m in known}


def import_graph(root: Path = LIBRARY) -> dict[str, set[str]]:
    """Library module -> the library modules it imports (itself excluded)."""
    names = library_modules(root)
    return {module_name(str(p.relative_to(root))): imports(p, names) - {module_name(
        str(p.relative_to(root)))} for p in sorted(root.rglob("*.py"))}


def closure(direct: Iterable[str], graph: Mapping[str, set[str]]) -> set[str]:
    """Every module reached from ``direct`` through the library's own imports."""
    seen: set[str] = set()
    todo = list(direct)
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo.extend(graph.get(m, ()))
    return seen


def subpackage_of(module: str) -> str:
    """The subpackage a module belongs to (``fdi.lifted`` -> ``fdi``)."""
    return module.split(".")[0]


def users(chapters: Sequence, root: Path = ROOT) -> dict[str, set[str]]:
    """Chapter stem, ``pipelines/`` and ``tests/`` -> the library modules they import."""
    names = library_modules()
    out = {c.stem: imports(c.path, names) for c in chapters}
    for group in ("pipelines", "tests"):
        out[f"{group}/"] = set().union(*(imports(p, names)
                                         for p in sorted((root / group).rglob("*.py"))))
    return out


def summary(path: Path) -> str:
    """The first paragraph of a module's docstring on one line (``—`` without one), with RST
    literals as Markdown."""
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    first = " ".join(line.strip() for line in doc.split("\n\n")[0].splitlines())
    return first.replace("``", "`") if first else "—"


def _chapter_links(chapters: Sequence, stems: Iterable[str]) -> str:
    stems = set(stems)
    return ", ".join(f"[{c.number}]({c.stem}.html)" for c in chapters if c.stem in stems) or "—"


def subpackage_rows(chapters: Sequence, homes: Mapping[str, str]) -> dict[str, dict[str, str]]:
    """Rows ``subpackage/ -> what it holds, home of, used by, modules (lines)``.

    ``homes`` maps a chapter stem to its subject folder. "Used by" counts a chapter that
    imports one of the subpackage's modules directly or through other library modules.
    """
    lines, graph, use = library_modules(), import_graph(), users(chapters)
    rows = {}
    for sub in subpackages():
        reach = {c.stem for c in chapters
                 if any(subpackage_of(m) == sub for m in closure(use[c.stem], graph))}
        mods = [f"{m.split('.', 1)[1]} ({n})" for m, n in lines.items()
                if subpackage_of(m) == sub and "." in m]
        rows[f"{sub}/"] = {"what it holds": summary(LIBRARY / sub / "__init__.py"),
                           "home of": _chapter_links(chapters, [s for s, h in homes.items()
                                                                if h == sub]),
                           "used by": _chapter_links(chapters, reach),
                           "modules (lines)": ", ".join(mods),
                           "lines": sum(n for m, n in lines.items() if subpackage_of(m) == sub)}
    return rows


def module_rows(chapters: Sequence) -> dict[str, dict[str, object]]:
    """Rows ``module -> lines, what it holds, chapters importing it directly`` (no ``__init__``)."""
    use = users(chapters)
    return {f"`{m}`": {"lines": n, "what it holds": summary(LIBRARY / (m.replace(".", "/")
                                                                         + ".py")),
                       "imported by chapters": _chapter_links(
                           chapters, [s for s, mods in use.items() if m in mods])}
            for m, n in library_modules().items() if "." in m}


def usage_matrix(chapters: Sequence) -> tuple[list[str], list[str], np.ndarray]:
    """Rows (chapters, ``pipelines/``, ``tests/``), columns (subpackages) and a matrix that is
    2 where a row imports a module of the subpackage directly, 1 where only through the library.
    """
    graph, use, subs = import_graph(), users(chapters), subpackages()
    rows = list(use)
    m = np.zeros((len(rows), len(subs)))
    for i, r in enumerate(rows):
        direct = {subpackage_of(x) for x in use[r]}
        reached = {subpackage_of(x) for x in closure(use[r], graph)}
        for j, s in enumerate(subs):
            m[i, j] = 2 if s in direct else (1 if s in reached else 0)
    return rows, subs, m


def usage_figure(chapters: Sequence):
    """Heat map of :func:`usage_matrix` (dark: direct import; light: through the library)."""
    import matplotlib.pyplot as plt

    rows, subs, m = usage_matrix(chapters)
    number = {c.stem: c.number for c in chapters}
    fig, ax = plt.subplots(figsize=(9, 4.2))
    ax.imshow(m, cmap="Blues", vmin=0, vmax=2.4, aspect="auto")
    ax.set_xticks(range(len(subs)), [f"{s}/" for s in subs], rotation=45, ha="right")
    ax.set_yticks(range(len(rows)), [r if r.endswith("/") else f"{number[r]:02d} {r[3:]}"
                                     for r in rows], fontsize=8)
    ax.set_xticks(np.arange(len(subs) + 1) - 0.5, minor=True)
    ax.set_yticks(np.arange(len(rows) + 1) - 0.5, minor=True)
    ax.grid(which="minor", color="white", linewidth=1)
    ax.tick_params(which="minor", length=0)
    ax.set_title("Library subpackages used by each chapter, the pipelines and the tests "
                 "(dark: imported directly; light: through another module)", fontsize=10)
    fig.tight_layout()
    return fig


def make_groups(makefile: Path = ROOT / "Makefile") -> dict[str, str]:
    """Manifest file name -> its Makefile group (verified, run but not compared, benchmark)."""
    text = makefile.read_text().replace("\\\n", " ")
    out = {}
    for var, label in MAKE_GROUPS.items():
        m = re.search(rf"^{var} :=(.*)$", text, re.M)
        if not m:
            raise ValueError(f"{makefile} has no {var}")
        out |= {Path(p).name: label for p in m.group(1).split()}
    return out


def _inputs(names: Iterable[str]) -> str:
    """Manifest inputs in short: library modules by subpackage, chapters counted, data by path
    (the pipeline's own script is left out)."""
    lib: dict[str, list[str]] = {}
    chapters, data = 0, []
    for name in names:
        if name.startswith("lib/ftcbook/"):
            sub, _, rest = module_name(name.removeprefix("lib/ftcbook/")).partition(".")
            lib.setdefault(sub if rest else "", []).append(rest or sub)
        elif name.startswith("chapters/"):
            chapters += 1
        elif not name.startswith("pipelines/"):
            data.append(name)
    count = sum(len(v) for v in lib.values())
    groups = [f"{sub}/ {', '.join(mods)}" if sub else ", ".join(mods)
              for sub, mods in sorted(lib.items())]
    parts = [f"{count} library module{'s' * (count != 1)}: " + "; ".join(groups)]
    parts += [f"{chapters} chapter scripts"] * bool(chapters) + data
    return "; ".join(parts)


def pipeline_rows(chapters: Sequence, root: Path = ROOT) -> dict[str, dict[str, object]]:
    """Rows ``pipeline -> folder, Makefile group, seed, inputs hashed, writes, read by, now``
    for every manifest in ``data/``; "now" is :func:`ftcbook.book.manifest.stale_inputs`."""
    groups, text = make_groups(root / "Makefile"), {c.stem: c.path.read_text() for c in chapters}
    rows = {}
    for path in sorted(root.glob("data/*/*.manifest.json")):
        man, folder = json.loads(path.read_text()), path.parent.name
        files = [*man["artifacts"], *man["timing"]]
        why = stale_inputs(path)
        rows[f"`{man['pipeline']}`"] = {
            "folder": f"`data/{folder}/`", "Makefile": groups.get(path.name, "not in Makefile"),
            "seed": man["seed"], "inputs hashed": _inputs(man["inputs"]),
            "writes": ", ".join([*man["artifacts"], *(f"{t} (timing)" for t in man["timing"])]),
            "read by": _chapter_links(chapters, [s for s, t in text.items()
                                                 if any(f"data/{folder}/{a}" in t for a in files)]),
            "now": "up to date" if not why else f"stale: {len(why)} reasons, e.g. {why[0]}"}
    return rows


def pipelines_without_manifest(root: Path = ROOT) -> list[str]:
    """Pipeline scripts that have no manifest in ``data/`` yet."""
    done = {json.loads(p.read_text())["pipeline"] for p in root.glob("data/*/*.manifest.json")}
    return sorted(p.stem for p in (root / "pipelines").glob("*.py") if p.stem not in done)


def suite_rows(root: Path = ROOT) -> dict[str, dict[str, object]]:
    """Rows ``test file -> test functions, subpackages it imports, lines``; files are named by
    their path under ``tests/`` (one folder per subject, as in the library)."""
    names = library_modules()
    rows = {}
    for p in sorted((root / "tests").rglob("test_*.py")):
        tree = ast.parse(p.read_text())
        tests = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)
                 and n.name.startswith("test_")]
        subs = sorted({subpackage_of(m) for m in imports(p, names)})
        rows[f"`{p.relative_to(root / 'tests').as_posix()}`"] = {"tests": len(tests),
                               "imports": ", ".join(f"{s}/" for s in subs) or "—",
                               "lines": len(p.read_text().splitlines())}
    return rows


def shape_rows(chapters: Sequence) -> dict[str, dict[str, object]]:
    """Rows ``chapter -> prose lines, code lines, code cells, longest cell`` (non-blank lines)."""
    rows = {}
    for c in chapters:
        s = layout.chapter_shape(c.path)
        rows[f"[{c.number}]({c.stem}.html)"] = {
            "prose lines": s.prose_lines, "code lines": s.code_lines,
            "code / prose": s.code_lines / max(s.prose_lines, 1),
            "code cells": len(s.cell_lines), "longest cell": s.longest_cell}
    return rows


def rule_rows(chapters: Sequence) -> dict[str, dict[str, object]]:
    """The rules of ``tests/test_layout.py`` with the value measured now, where, and whether
    it holds."""
    mods = library_modules()
    funcs = layout.long_functions(limit=0)  # every function, with its length
    runs = layout.repeated_runs()
    shapes = {c.stem: layout.chapter_shape(c.path) for c in chapters}
    ratio = {s: sh.code_lines / max(sh.prose_lines, 1) for s, sh in shapes.items()}
    big, long = max(mods, key=mods.__getitem__), max(funcs, key=funcs.__getitem__)
    cell = max(shapes, key=lambda s: shapes[s].longest_cell)
    worst = max(ratio, key=ratio.__getitem__)
    bad = layout.machinery_imports()
    rules = [
        (f"library module ≤ {layout.MAX_MODULE_LINES} lines", f"largest: {mods[big]}", big,
         mods[big] <= layout.MAX_MODULE_LINES),
        (f"function ≤ {layout.MAX_FUNCTION_LINES} lines (decorators, docstring included)",
         f"longest: {funcs[long]}", module_name(long.split(":")[0]) + ":" + long.split(":")[1],
         funcs[long] <= layout.MAX_FUNCTION_LINES),
        (f"no run of {layout.MIN_REPEAT} non-trivial lines twice in lib/",
         f"{len(runs)} pairs", ", ".join(runs[0]) if runs else "—", not runs),
        (f"chapter code cell ≤ {layout.MAX_CELL_LINES} non-blank lines",
         f"longest: {shapes[cell].longest_cell}", cell,
         shapes[cell].longest_cell <= layout.MAX_CELL_LINES),
        ("chapter code lines < prose lines", f"highest ratio: {ratio[worst]:.2f}", worst,
         ratio[worst] < 1),
        ("methods import the machinery only as ftcbook.book.checks", f"{len(bad)} imports",
         bad[0] if bad else "—", not bad),
    ]
    return {r: {"measured": m, "where": w, "holds": h} for r, m, w, h in rules}


def linked_items(text: str) -> list[str]:
    """Chapter stems of the list items of a page that open with a bold link to a chapter,
    ``- **[N](NN_name.html)** ...`` (in a jupytext script's markdown), in order."""
    return re.findall(r"^# - \*\*\[\d+\]\((\d\d_\w+)\.html\)\*\*", text, re.M)
