"""The static import graph (ftcbook.book.imports): what a script's numbers can depend on."""

import json
from pathlib import Path

import pytest

from ftcbook.book.imports import import_statements, imported_sources, library_root, module_file

ROOT = Path(__file__).resolve().parents[2]
MANIFESTS = sorted(ROOT.glob("data/*/*.manifest.json"))


def make_tree(tmp_path: Path) -> Path:
    """A small ``ftcbook`` package under ``tmp_path/lib`` with every kind of import."""
    files = {
        "__init__.py": '"""pkg"""\n',
        "a.py": "import numpy as np\n\ndef f():\n    from . import d   # inside a function\n",
        "b/__init__.py": "",
        "b/c.py": "from ..e import thing\n",
        "d.py": "try:\n    import ftcbook.g.h\nexcept ImportError:\n    pass\n",
        "e.py": "thing = 1\n",
        "g/__init__.py": "from .h import *\n",
        "g/h.py": "",
        "unused.py": "import ftcbook.a\n",
        "other/__init__.py": "",
        "other/mod.py": "",
    }
    for name, text in files.items():
        p = tmp_path / "lib" / "ftcbook" / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return tmp_path / "lib"


def names(paths, lib):
    return [str(p.relative_to(lib)) if p.is_relative_to(lib) else p.name for p in paths]


def test_transitive_graph_with_submodules_relative_and_function_imports(tmp_path):
    lib = make_tree(tmp_path).resolve()
    script = tmp_path / "pipelines" / "run.py"
    script.parent.mkdir()
    script.write_text("import os\nimport ftcbook.a\nfrom ftcbook.b import c\nimport helper\n")
    (tmp_path / "pipelines" / "helper.py").write_text("from ftcbook.other import mod\n")
    got = names(imported_sources(script, lib=lib), lib)
    assert got[0] == "run.py"
    assert sorted(got[1:]) == sorted([
        "ftcbook/__init__.py", "ftcbook/a.py", "ftcbook/b/__init__.py", "ftcbook/b/c.py",
        "ftcbook/d.py", "ftcbook/e.py", "ftcbook/g/__init__.py", "ftcbook/g/h.py",
        "helper.py", "ftcbook/other/__init__.py", "ftcbook/other/mod.py"])
    assert "ftcbook/unused.py" not in got


def test_a_name_imported_from_a_module_is_not_a_module(tmp_path):
    lib = make_tree(tmp_path).resolve()
    script = tmp_path / "s.py"
    script.write_text("from ftcbook.e import thing\n")
    assert names(imported_sources(script, lib=lib), lib) == [
        "s.py", "ftcbook/__init__.py", "ftcbook/e.py"]


def test_statements_and_files(tmp_path):
    lib = make_tree(tmp_path)
    assert import_statements(lib / "ftcbook" / "b" / "c.py") == (("e", ("thing",), 2),)
    assert module_file("ftcbook.b", lib) == (lib / "ftcbook" / "b" / "__init__.py").resolve()
    assert module_file("ftcbook.nothing", lib) is None
    assert library_root() == (ROOT / "lib").resolve()
    with pytest.raises(ValueError, match="scripts"):
        imported_sources(tmp_path / "missing.py", lib=lib)


def test_the_cache_sees_an_edit(tmp_path):
    lib = make_tree(tmp_path).resolve()
    script = tmp_path / "s.py"
    script.write_text("import ftcbook.e\n")
    assert "ftcbook/a.py" not in names(imported_sources(script, lib=lib), lib)
    script.write_text("import ftcbook.e\nimport ftcbook.a\n")
    assert "ftcbook/a.py" in names(imported_sources(script, lib=lib), lib)


@pytest.mark.parametrize("path", MANIFESTS, ids=[p.stem.split(".")[0] for p in MANIFESTS])
def test_static_graph_covers_what_the_pipeline_loaded(path):
    """The committed manifests recorded the library modules loaded in the pipeline's process
    (or fewer); the static graph of its scripts reaches each of them that still exists."""
    inputs = json.loads(path.read_text())["inputs"]
    scripts = [ROOT / n for n in inputs if n.endswith(".py") and not n.startswith("lib/")
               and (ROOT / n).exists()]
    static = {str(p.relative_to(ROOT)) for p in imported_sources(scripts)}
    loaded = {n for n in inputs if n.startswith("lib/") and (ROOT / n).exists()}
    assert loaded <= static, sorted(loaded - static)
    assert "lib/ftcbook/book/manifest.py" in static


def test_relative_imports_of_a_package_resolve_inside_it(tmp_path):
    """``from .q import x`` in ``p/__init__.py`` means ``p.q`` (a package is its own base), and
    in a module ``p/m.py`` it means its sibling; nothing else reaches ``p/q.py`` or ``p/r.py``."""
    lib = tmp_path / "lib"
    files = {"__init__.py": "", "p/__init__.py": "from .q import x\nfrom . import m\n",
             "p/q.py": "x = 1\n", "p/m.py": "from .r import y\n", "p/r.py": "y = 2\n",
             "q.py": "", "r.py": ""}
    for name, text in files.items():
        (lib / "ftcbook" / name).parent.mkdir(parents=True, exist_ok=True)
        (lib / "ftcbook" / name).write_text(text)
    script = tmp_path / "s.py"
    script.write_text("import ftcbook.p\n")
    lib = lib.resolve()
    assert names(imported_sources(script, lib=lib), lib) == [
        "s.py", "ftcbook/__init__.py", "ftcbook/p/__init__.py", "ftcbook/p/m.py",
        "ftcbook/p/q.py", "ftcbook/p/r.py"]
