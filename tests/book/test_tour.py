"""The introduction's live tables: imports, folders, manifests, tests and rules read from trees
whose answers are known."""

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ftcbook.book import layout, notation, tour


@dataclass
class FakeChapter:
    path: Path

    @property
    def stem(self):
        return self.path.stem

    @property
    def number(self):
        return int(self.stem[:2])


def test_module_names_and_subpackages(tmp_path):
    assert tour.module_name("fdi/lifted.py") == "fdi.lifted"
    assert tour.module_name("fdi/__init__.py") == "fdi"
    for sub in ("b", "a"):
        (tmp_path / sub).mkdir()
        (tmp_path / sub / "__init__.py").write_text('"""Package a."""\n')
    (tmp_path / "loose").mkdir()  # no __init__: not a subpackage
    assert tour.subpackages(tmp_path) == ["a", "b"]
    assert tour.library_modules(tmp_path) == {"a": 1, "b": 1}


def test_imports_resolve_modules_and_packages(tmp_path):
    known = {"fdi", "fdi.lifted", "fdi.design", "book.tables"}
    f = tmp_path / "x.py"
    f.write_text("from ftcbook.fdi import lifted, SomeClass\n"
                 "import ftcbook.book.tables\n"
                 "from ftcbook.fdi.design import Design\n"
                 "from numpy import array\n"
                 "from ftcbook.gone import thing\n")
    assert tour.imports(f, known) == {"fdi.lifted", "fdi", "book.tables", "fdi.design"}


def test_closure_follows_the_graph():
    graph = {"a": {"b"}, "b": {"c"}, "c": set(), "d": {"a"}}
    assert tour.closure(["a"], graph) == {"a", "b", "c"}
    assert tour.closure([], graph) == set()


def test_users_and_usage_on_the_real_tree():
    chapters = [FakeChapter(layout.ROOT / "chapters" / "07_feedback_error_learning.py")]
    use = tour.users(chapters)
    assert {"learning.study", "learning.figures", "book.claims"} <= use[chapters[0].stem]
    rows, subs, m = tour.usage_matrix(chapters)
    assert rows == [chapters[0].stem, "pipelines/", "tests/"] and subs == tour.subpackages()
    # learning is imported directly (2); sets only through rigor (1); governor not at all (0)
    assert m[0, subs.index("learning")] == 2 and m[0, subs.index("rigor")] == 2
    assert m[0, subs.index("sets")] == 1 and m[0, subs.index("governor")] == 0
    assert set(np.unique(m)) <= {0, 1, 2}
    rows = tour.subpackage_rows(chapters, {chapters[0].stem: "learning"})
    learning = rows["learning/"]
    assert learning["home of"] == "[7](07_feedback_error_learning.html)"
    assert "study (" in learning["modules (lines)"]
    lines = tour.library_modules()
    assert learning["lines"] == sum(n for k, n in lines.items() if k.split(".")[0] == "learning")
    assert rows["sets/"]["home of"] == "—"


def test_manifest_inputs_in_short():
    text = tour._inputs(["lib/ftcbook/fdi/lifted.py", "lib/ftcbook/fdi/design.py",
                         "lib/ftcbook/book/manifest.py", "pipelines/fdi_campaign.py",
                         "data/governor/runs.json", "chapters/01_fdi.py"])
    assert text == ("3 library modules: book/ manifest; fdi/ lifted, design; 1 chapter scripts; "
                    "data/governor/runs.json")
    assert tour._inputs(["lib/ftcbook/zonotope.py"]) == "1 library module: zonotope"


def test_pipeline_rows_from_a_tree(tmp_path):
    (tmp_path / "Makefile").write_text("MANIFESTS := data/x/p.manifest.json \\\n"
                                       "\tdata/x/q.manifest.json\nUNVERIFIED_MANIFESTS :=\n"
                                       "BENCH_MANIFESTS :=\nMUTATION_MANIFEST :=\n")
    assert tour.make_groups(tmp_path / "Makefile") == {"p.manifest.json": "verified",
                                                       "q.manifest.json": "verified"}
    (tmp_path / "data" / "x").mkdir(parents=True)
    (tmp_path / "pipelines").mkdir()
    for name in ("p", "r"):
        (tmp_path / "pipelines" / f"{name}.py").write_text("")
    man = {"pipeline": "p", "seed": 7, "inputs": {}, "artifacts": {"out.json": "0"},
           "timing": {}}
    (tmp_path / "data" / "x" / "p.manifest.json").write_text(json.dumps(man))
    chapter = tmp_path / "01_a.py"
    chapter.write_text('read_json("data/x/out.json", "pipelines")\n')
    rows = tour.pipeline_rows([FakeChapter(chapter)], root=tmp_path)
    row = rows["`p`"]
    assert (row["Makefile"], row["seed"], row["writes"]) == ("verified", 7, "out.json")
    assert row["read by"] == "[1](01_a.html)"
    assert tour.pipelines_without_manifest(tmp_path) == ["r"]


def test_suite_rows_count_tests(tmp_path):
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_a.py").write_text(
        "from ftcbook.learning import study\n\ndef test_one():\n    pass\n\n"
        "def helper():\n    pass\n\ndef test_two():\n    pass\n")
    (tmp_path / "tests" / "fdi").mkdir()
    (tmp_path / "tests" / "fdi" / "test_b.py").write_text(
        "from ftcbook.fdi import lifted\n\ndef test_b():\n    pass\n")
    rows = tour.suite_rows(tmp_path)
    assert rows == {"`fdi/test_b.py`": {"tests": 1, "imports": "fdi/", "lines": 4},
                    "`test_a.py`": {"tests": 2, "imports": "learning/", "lines": 10}}


def test_shape_and_rule_rows(tmp_path):
    good = tmp_path / "01_good.py"
    good.write_text("# %% [markdown]\n# # T\n# > s\n# more\n\n# %%\nx = 1\n")
    bad = tmp_path / "02_bad.py"
    bad.write_text("# %% [markdown]\n# # T\n# > s\n\n# %%\n" + "x = 1\n" * 30)
    chapters = [FakeChapter(good), FakeChapter(bad)]
    shapes = tour.shape_rows(chapters)
    assert shapes["[1](01_good.html)"] == {"prose lines": 3, "code lines": 1,
                                           "code / prose": 1 / 3, "code cells": 1,
                                           "longest cell": 1}
    rules = tour.rule_rows(chapters)
    cell = rules[f"chapter code cell ≤ {layout.MAX_CELL_LINES} non-blank lines"]
    assert cell == {"measured": "longest: 30", "where": "02_bad", "holds": False}
    ratio = rules["chapter code lines < prose lines"]
    assert ratio["measured"] == "highest ratio: 15.00" and not ratio["holds"]
    mods = layout.modules()
    size = rules[f"library module ≤ {layout.MAX_MODULE_LINES} lines"]
    assert size["measured"] == f"largest: {max(mods.values())}"


def test_linked_items():
    text = ("# - **[1](01_fdi.html)** found this\n#   and more\n"
            "# - **[7](07_feedback_error_learning.html)** that\n# - a plain item\n")
    assert tour.linked_items(text) == ["01_fdi", "07_feedback_error_learning"]


def test_notation_rows_find_no_problem_where_every_key_is_present(tmp_path, monkeypatch):
    a, b = tmp_path / "01_a.py", tmp_path / "02_b.py"
    a.write_text(r"# $\Gamma_d$ and $Q$" + "\n")
    b.write_text("# $Q$ again\n")
    monkeypatch.setattr(notation, "NOTATION", [
        (r"$\Gamma_d$", "a matrix", ["01_a"], r"\Gamma_d"),
        ("$Q$", "a gain", ["01_a", "02_b"], "Q"),
        ("$R$", "gone", ["02_b"], "R")])
    rows, problems = notation.notation_rows([FakeChapter(a), FakeChapter(b)])
    assert problems == ["02_b no longer contains 'R' (row $R$)"]
    assert rows[1]["chapter"] == "[1](01_a.html), [2](02_b.html)"


def test_notation_rows_report_missing_keys(tmp_path, monkeypatch):
    chapter = tmp_path / "03_x.py"
    chapter.write_text(r"# we write $\Gamma_d$ here" + "\n")
    monkeypatch.setattr(notation, "NOTATION", [
        (r"$\Gamma_d$", "a matrix", ["03_x"], r"\Gamma_d"),
        (r"$\Phi$", "another", ["03_x"], r"\Phi"),
        ("$Q$", "gone", ["09_none"], "Q")])
    rows, problems = notation.notation_rows([FakeChapter(chapter)])
    assert rows[0] == {"symbol": r"$\Gamma_d$", "meaning": "a matrix", "chapter": "[3](03_x.html)"}
    assert len(problems) == 2 and any("09_none" in p for p in problems)
    assert any(r"\\Phi" in p for p in problems)



def test_summary_is_the_docstring_s_first_paragraph(tmp_path):
    mod = tmp_path / "m.py"
    mod.write_text('"""The first line\nand its ``second``.\n\nDetails."""\n')
    assert tour.summary(mod) == "The first line and its `second`."
    (tmp_path / "n.py").write_text("x = 1\n")
    assert tour.summary(tmp_path / "n.py") == "—"


def test_usage_figure_draws_the_matrix_with_its_labels(monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = np.array([[2.0, 0.0], [1.0, 2.0]])
    monkeypatch.setattr(tour, "usage_matrix", lambda ch: (["03_fdi_x", "tests/"], ["a", "b"], m))
    fig = tour.usage_figure([FakeChapter(Path("03_fdi_x.py"))])
    ax = fig.axes[0]
    assert np.array_equal(ax.images[0].get_array(), m)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["a/", "b/"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["03 fdi_x", "tests/"]
    assert tuple(fig.get_size_inches()) == (9.0, 4.2)
    plt.close(fig)


def test_rule_rows_on_measures_with_known_values(monkeypatch, tmp_path):
    """Every rule's measured value, where and verdict, from stand-in measures of the tree."""
    monkeypatch.setattr(tour, "library_modules", lambda: {"fdi.lifted": 120, "book.tour": 90})
    monkeypatch.setattr(layout, "long_functions",
                        lambda limit: {"fdi/lifted.py:f": 12, "book/tour.py:C.g": 95})
    monkeypatch.setattr(layout, "repeated_runs", lambda: [("a.py:3", "b.py:9")])
    monkeypatch.setattr(layout, "machinery_imports", lambda: [])
    chapter = tmp_path / "01_c.py"
    chapter.write_text("# %% [markdown]\n# # T\n# > s\n\n# %%\nx = 1\n")
    rows = tour.rule_rows([FakeChapter(chapter)])
    got = [(r["measured"], r["where"], r["holds"]) for r in rows.values()]
    assert got == [("largest: 120", "fdi.lifted", True),
                   ("longest: 95", "book.tour:C.g", False),
                   ("1 pairs", "a.py:3, b.py:9", False),
                   ("longest: 1", "01_c", True),
                   ("highest ratio: 0.50", "01_c", True),
                   ("0 imports", "—", True)]
    monkeypatch.setattr(layout, "repeated_runs", lambda: [])
    rows = tour.rule_rows([FakeChapter(chapter)])
    assert rows[f"no run of {layout.MIN_REPEAT} non-trivial lines twice in lib/"] == {
        "measured": "0 pairs", "where": "—", "holds": True}
