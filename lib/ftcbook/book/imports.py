"""The static import graph of a script: which ``ftcbook`` source files its numbers can depend on.

:func:`imported_sources` reads the script and, transitively, every ``ftcbook`` module it imports
with :mod:`ast` (``import ftcbook.a.b``, ``from ftcbook.a import b`` where ``b`` is a submodule,
relative imports, and imports inside functions or ``try`` blocks alike), plus the parent packages
whose ``__init__`` an import runs and the sibling scripts of the script's own folder it imports
(``import fdi_campaign`` from ``pipelines/``). Nothing is imported or executed, so the answer does
not depend on what a process happened to load: :mod:`ftcbook.book.manifest` records these files
as a pipeline's inputs and re-computes them to decide whether it is stale.
"""

from __future__ import annotations

import ast
import importlib.util
import os
from collections.abc import Iterable
from pathlib import Path

PACKAGE = "ftcbook"
_PARSED: dict[Path, tuple[tuple[int, int], tuple[tuple[str, tuple[str, ...], int], ...]]] = {}
_TARGETS: dict[tuple[Path, Path], tuple[tuple[int, int], tuple[tuple[str, str], ...]]] = {}


def library_root() -> Path:
    """The folder that holds the ``ftcbook`` package (``lib/`` of the tree)."""
    spec = importlib.util.find_spec(PACKAGE)
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError(f"the {PACKAGE} package cannot be found")
    return Path(next(iter(spec.submodule_search_locations))).resolve().parent


def _stamp(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_mtime_ns, st.st_size


def import_statements(path: Path) -> tuple[tuple[str, tuple[str, ...], int], ...]:
    """Every import of a source file as ``(module, names, level)``, anywhere in the file.

    ``import a.b`` gives ``("a.b", (), 0)``; ``from ..a import b, c`` gives
    ``("a", ("b", "c"), 2)``. Parsed once per file version (size and modification time).
    """
    path = Path(path).resolve()
    stamp = _stamp(path)
    cached = _PARSED.get(path)
    if cached is not None and cached[0] == stamp:
        return cached[1]
    out: list[tuple[str, tuple[str, ...], int]] = []
    for node in ast.walk(ast.parse(path.read_bytes(), filename=str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, (), 0) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            out.append((node.module or "", tuple(a.name for a in node.names), node.level))
    _PARSED[path] = (stamp, tuple(out))
    return _PARSED[path][1]


def _find(name: str, lib: str) -> Path | None:
    base = os.path.join(lib, *name.split("."))
    for p in (os.path.join(base, "__init__.py"), base + ".py"):
        if os.path.isfile(p):
            return Path(p)
    return None


def module_file(name: str, lib: Path) -> Path | None:
    """Source file of module ``name`` under ``lib`` (``a.b`` -> ``a/b.py`` or
    ``a/b/__init__.py``), or None if there is none."""
    return _find(name, str(Path(lib).resolve()))


def _module_name(path: Path, lib: Path) -> tuple[str | None, bool]:
    """Dotted name of ``path`` under ``lib`` and whether it is a package (None outside)."""
    try:
        parts = list(path.relative_to(lib).with_suffix("").parts)
    except ValueError:
        return None, False
    is_package = parts[-1] == "__init__"
    return ".".join(parts[:-1] if is_package else parts), is_package


def _names(path: Path, lib: Path) -> set[str]:
    """Dotted names of the modules an import of ``path`` may load, parent packages included."""
    here, is_package = _module_name(path, lib)
    names: set[str] = set()
    for module, imported, level in import_statements(path):
        if level:
            if here is None:
                continue
            parts = here.split(".") if is_package else here.split(".")[:-1]
            if level - 1 > len(parts) - 1:
                continue
            base = ".".join(parts[:len(parts) - (level - 1)] + ([module] if module else []))
        else:
            base = module
        names.add(base)
        names.update(f"{base}.{n}" for n in imported if n != "*")
    with_parents = set()
    for n in names:
        parts = n.split(".")
        with_parents.update(".".join(parts[:k]) for k in range(1, len(parts) + 1))
    return with_parents


def _targets(path: Path, lib: Path) -> tuple[tuple[str, str], ...]:
    """``(module name, folder to look in)`` of the ``ftcbook`` modules (and, for a file outside
    the library, the sibling scripts) that ``path`` may import; cached per file version."""
    stamp = _stamp(path)
    cached = _TARGETS.get((path, lib))
    if cached is not None and cached[0] == stamp:
        return cached[1]
    outside = _module_name(path, lib)[0] is None
    out = tuple(sorted((n, str(lib)) if n == PACKAGE or n.startswith(PACKAGE + ".")
                       else (n, str(path.parent)) for n in _names(path, lib)
                       if n == PACKAGE or n.startswith(PACKAGE + ".") or
                       (outside and "." not in n)))
    _TARGETS[(path, lib)] = (stamp, out)
    return out


def imported_sources(scripts: Path | str | Iterable[Path | str],
                     lib: Path | None = None) -> list[Path]:
    """The scripts and every ``ftcbook`` source file they import, directly or not.

    Parameters
    ----------
    scripts : path or iterable of paths
        Python files (pipelines, chapters, library modules).
    lib : Path, optional
        Folder holding the ``ftcbook`` package; default :func:`library_root`.

    Returns
    -------
    list of Path
        Resolved paths: the scripts in the order given, then the other files sorted. A sibling
        script of a script's folder that it imports by its bare name counts too.
    """
    roots = [Path(scripts)] if isinstance(scripts, (str, Path)) else [Path(s) for s in scripts]
    lib = (library_root() if lib is None else Path(lib)).resolve()
    for s in roots:
        if not s.is_file() or s.suffix != ".py":
            raise ValueError(f"scripts: expected existing .py files; got {s}")
    roots = [s.resolve() for s in roots]
    seen, todo = set(roots), list(roots)
    found: dict[tuple[str, str], Path | None] = {}
    while todo:
        path = todo.pop()
        for target in _targets(path, lib):
            if target not in found:
                found[target] = _find(*target)
            p = found[target]
            if p is not None and p not in seen:
                seen.add(p)
                todo.append(p)
    return list(dict.fromkeys(roots)) + sorted(seen - set(roots))
