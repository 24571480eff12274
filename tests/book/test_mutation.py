"""Mutation testing's own machinery (ftcbook.book.mutation): the seeded sample, the test files
chosen per module, how a kill is classified (in process and through the pytest plugin on a toy
tree), and the score arithmetic, on values worked by hand."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from ftcbook.book import manifest as mf
from ftcbook.book import mutation as mu

ROOT = Path(__file__).resolve().parents[2]


def cands(module, spans, ops=("core/A", "core/B")):
    """Two operators at each of ``spans`` (line numbers) of ``module``."""
    return [mu.Candidate(module, op, i, (line, 4), (line, 5))
            for i, line in enumerate(spans) for op in ops]


def test_sample_is_seeded_prefix_consistent_and_per_module():
    pool = cands("m.py", range(1, 11)) + cands("other.py", range(1, 4))
    a = mu.sample(pool, 3, seed=7, module="m.py")
    assert a == mu.sample(list(reversed(pool)), 3, seed=7, module="m.py")   # order-free
    assert len({c.start for c in a}) == 3 and {c.module for c in a} == {"m.py"}
    bigger = mu.sample(pool, 4, seed=7, module="m.py")
    assert set(a) < set(bigger)                     # a larger run re-uses a smaller one
    alone = mu.sample(cands("m.py", range(1, 11)), 3, seed=7, module="m.py")
    assert alone == a                               # other modules do not shift the draw
    every = mu.sample(pool, 99, seed=7, module="m.py")
    assert sorted(c.start[0] for c in every) == list(range(1, 11))   # one edit per place
    assert mu.sample(pool, 0, seed=7, module="m.py") == []
    seeds = {tuple(c.start for c in mu.sample(pool, 3, seed=s, module="m.py"))
             for s in range(6)}
    assert len(seeds) > 1                           # the seed matters
    with pytest.raises(ValueError, match="count"):
        mu.sample(pool, -1, seed=7, module="m.py")
    assert a[0].ident == f"m.py:{a[0].start[0]}:4:{a[0].operator.split('/')[1]}"


def toy_tree(tmp_path: Path) -> Path:
    files = {
        "lib/ftcbook/__init__.py": '"""pkg"""\n',
        "lib/ftcbook/sub/__init__.py": '"""only a docstring"""\nimport os\n__all__ = []\n',
        "lib/ftcbook/sub/a.py": "def f():\n    return 1\n",
        "lib/ftcbook/sub/b.py": "from ftcbook.sub import a\n\n\ndef g():\n    return a.f()\n",
        "lib/ftcbook/sub/c.py": "X = 2\n",
        "lib/ftcbook/tools/__init__.py": "def helper():\n    return 0\n",
        "tests/sub/test_b.py": "from ftcbook.sub.b import a\n",
        "tests/test_chapters.py": "import ftcbook.sub.a\n",
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    return tmp_path


def test_modules_with_code_and_the_tests_that_reach_them(tmp_path):
    root = toy_tree(tmp_path)
    mods = mu.library_modules(root)
    assert mods == ["lib/ftcbook/sub/a.py", "lib/ftcbook/sub/b.py", "lib/ftcbook/sub/c.py",
                    "lib/ftcbook/tools/__init__.py"]
    got = mu.tests_for(root, mods)
    assert got["lib/ftcbook/sub/b.py"] == {"tests": ["tests/sub/test_b.py"], "via": "direct"}
    # a is imported by the excluded chapter test only: found through b, which imports it
    assert got["lib/ftcbook/sub/a.py"] == {"tests": ["tests/sub/test_b.py"],
                                           "via": "through 1 modules"}
    assert got["lib/ftcbook/sub/c.py"] == {"tests": [], "via": "no test"}
    state = {"library": {m: mu.hashlib.sha256((root / m).read_bytes()).hexdigest()
                         for m in mods[:3]}, "tests": {"tests/gone.py": "0"}}
    (root / "lib/ftcbook/sub/c.py").write_text("X = 3\n")
    assert mu.state_changes(state, root) == {
        "library changed": ["lib/ftcbook/sub/c.py"], "library removed": [],
        "tests changed": [], "tests removed": ["tests/gone.py"],
        "library new": ["lib/ftcbook/tools/__init__.py"]}
    real = mu.library_modules(ROOT)
    assert "lib/ftcbook/book/mutation.py" not in real and "lib/ftcbook/book/manifest.py" in real
    assert "lib/ftcbook/sets/__init__.py" not in real          # a docstring only


def raised(filename: str, name: str, body: str) -> BaseException:
    """The exception of ``body`` run in a function ``name`` compiled as from ``filename``."""
    ns: dict = {}
    exec(compile(f"def {name}():\n    {body}\n", filename, "exec"), ns)
    try:
        ns[name]()
    except BaseException as err:  # noqa: BLE001
        return err
    raise AssertionError("the body raised nothing")


def test_kill_kind_by_exception_and_where_it_was_raised(tmp_path):
    t, lib = str(tmp_path / "tests" / "t.py"), str(tmp_path / "lib" / "m.py")
    assert mu.kill_kind(raised(t, "check", "assert 1 == 2"), tmp_path) == "assertion"
    assert mu.kill_kind(raised(t, "check", "import numpy.testing as nt; "
                               "nt.assert_allclose(1.0, 2.0)"), tmp_path) == "assertion"
    assert mu.kill_kind(raised(t, "check", "import pytest; pytest.fail('x')"),
                        tmp_path) == "assertion"
    assert mu.kill_kind(raised(t, "check", "raise ValueError('shape')"), tmp_path) == "exception"
    assert mu.kill_kind(raised(lib, "self_check", "assert 0"), tmp_path) == "exception"
    assert mu.kill_kind(raised(lib, "test_made_by_lib", "assert 0"), tmp_path) == "assertion"
    group = ExceptionGroup("two", [raised(lib, "g", "1 / 0"), AssertionError()])
    assert mu.kill_kind(group, tmp_path) == "exception"          # the first leaf


TOY_TESTS = '''
import numpy as np
import pytest
from toylib import area, checked

def test_value():
    assert area(2.0) == 4.0

def test_close():
    np.testing.assert_allclose(area(4.0), 16.0)

def test_raises():
    with pytest.raises(ValueError):
        area(-1.0)

def test_shape():
    area("x")

def test_self_check():
    checked()

@pytest.mark.xfail(strict=True, reason="toy: a strict xfail that passes, counted as an assertion")
def test_gap():
    pass

def test_fine():
    assert area(0.0) == 0.0
'''


def toy_run(tmp_path, tests, *flags):
    """The toy tree's ``tests`` run under the plugin (``flags`` added); its report."""
    (tmp_path / "lib").mkdir(exist_ok=True)
    (tmp_path / "lib" / "toylib.py").write_text(
        "def area(s):\n    return s * 3 if s > 0 else 0.0\n\n"
        "def checked():\n    assert False, 'self-check'\n")
    (tmp_path / "tests").mkdir(exist_ok=True)
    (tmp_path / "tests" / "test_toy.py").write_text(TOY_TESTS)
    (tmp_path / "tests" / "test_broken.py").write_text("import toylib.missing\n")
    (tmp_path / "pyproject.toml").write_text("[tool.pytest.ini_options]\n")
    report = tmp_path / "report.json"
    report.unlink(missing_ok=True)
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p",
         "ftcbook.book.mutation", "--mutation-report", str(report),
         "--continue-on-collection-errors", *flags, *tests], cwd=tmp_path, capture_output=True,
        text=True, env={"PYTHONPATH": f"{tmp_path / 'lib'}:{ROOT / 'lib'}", "PATH": ""})
    assert proc.returncode == 1, proc.stdout + proc.stderr
    return json.loads(report.read_text())


def test_plugin_reports_each_failure_with_its_kind(tmp_path):
    got = toy_run(tmp_path, ["tests"])
    assert got["exitstatus"] == 1 and got["cpu s"] > 0
    kinds = {f["nodeid"].split("::")[-1]: (f["kind"], f["exception"]) for f in got["failures"]}
    assert kinds == {
        "tests/test_broken.py": ("exception", "CollectError"),   # the import failed
        "test_value": ("assertion", "AssertionError"),
        "test_close": ("assertion", "AssertionError"),
        "test_raises": ("assertion", "Failed"),             # DID NOT RAISE
        "test_shape": ("exception", "TypeError"),
        "test_self_check": ("exception", "AssertionError"),  # raised in the library
        "test_gap": ("assertion", "XPASS(strict)"),
    }
    # the collection error came first; an assertion failed too, and that decides the kind
    assert got["failures"][0]["kind"] == "exception"
    assert mu.outcome(got, timed_out=False) == ("killed", "assertion")
    assert mu.deciding_failure(got)["nodeid"].endswith("test_value")


def test_stop_at_assertion_runs_past_exceptions_only(tmp_path):
    """``--stop-at-assertion`` ends the run after the first failed assertion (the tests after it
    never run), and runs every test when all failures are exceptions."""
    got = toy_run(tmp_path, ["tests"], "--stop-at-assertion")
    assert [f["nodeid"].split("::")[-1] for f in got["failures"]] == [
        "tests/test_broken.py", "test_value"]
    assert mu.outcome(got, timed_out=False) == ("killed", "assertion")
    only = ["tests/test_toy.py::test_shape", "tests/test_toy.py::test_self_check",
            "tests/test_toy.py::test_fine"]
    got = toy_run(tmp_path, only, "--stop-at-assertion")
    assert [f["kind"] for f in got["failures"]] == ["exception", "exception"]
    assert mu.outcome(got, timed_out=False) == ("killed", "exception")
    xpass = toy_run(tmp_path, ["tests/test_toy.py::test_gap", "tests/test_toy.py::test_shape"],
                    "--stop-at-assertion")
    assert [f["exception"] for f in xpass["failures"]] == ["XPASS(strict)"]   # stopped there


def test_outcome_of_a_run():
    fail = {"exitstatus": 1, "failures": [{"kind": "assertion"}, {"kind": "exception"}]}
    assert mu.outcome(fail, timed_out=False) == ("killed", "assertion")
    late = {"exitstatus": 1, "failures": [{"kind": "exception", "nodeid": "a"},
                                          {"kind": "exception", "nodeid": "b"},
                                          {"kind": "assertion", "nodeid": "c"}]}
    assert mu.outcome(late, timed_out=False) == ("killed", "assertion")
    assert mu.deciding_failure(late)["nodeid"] == "c"
    crash = {"exitstatus": 1, "failures": [{"kind": "exception", "nodeid": "a"},
                                           {"kind": "exception", "nodeid": "b"}]}
    assert mu.outcome(crash, timed_out=False) == ("killed", "exception")
    assert mu.deciding_failure(crash)["nodeid"] == "a"
    assert mu.outcome(None, timed_out=True) == ("timeout", "timeout")
    assert mu.outcome({"exitstatus": 0, "failures": []}, timed_out=False) == ("survived", None)
    assert mu.outcome(None, timed_out=False) == ("error", None)
    assert mu.outcome({"exitstatus": 4, "failures": []}, timed_out=False) == ("error", None)


def test_scores_raw_and_over_the_non_equivalent():
    rec = [("m1", "a1", "killed", "assertion"), ("m1", "a2", "killed", "assertion"),
           ("m1", "a3", "timeout", "timeout"), ("m1", "a4", "survived", None),
           ("m1", "a5", "survived", None), ("m2", "b1", "killed", "exception"),
           ("m2", "b2", "survived", None), ("m3", "c1", "survived", None)]
    records = [dict(module=m, id=i, outcome=o, kind=k) for m, i, o, k in rec]
    rows = mu.score_rows(records, {"a4": "same value", "b1": "judged wrongly", "c1": "dead"})
    assert list(rows) == ["m1", "m2", "m3", "total"]
    m1, m2, m3, total = rows.values()
    assert (m1["mutants"], m1["killed"], m1["survived"], m1["equivalent"]) == (5, 3, 2, 1)
    assert (m1["assertion"], m1["exception"], m1["timeout"]) == (2, 0, 1)
    assert m1["score"] == pytest.approx(3 / 5) and m1["score non-equivalent"] == 0.75
    assert m2["equivalent"] == 0 and m2["score non-equivalent"] == 0.5   # b1 was killed
    assert m3["score"] == 0 and m3["score non-equivalent"] is None      # all equivalent
    assert (total["mutants"], total["killed"], total["equivalent"]) == (8, 4, 2)
    assert total["score non-equivalent"] == pytest.approx(4 / 6)
    with pytest.raises(ValueError, match="records"):
        mu.score_rows([dict(module="m", id="x", outcome="error", kind=None)], {})


def test_operators_annotations_and_edits():
    assert mu.operator_used("core/ReplaceBinaryOperator_Add_Sub")
    assert mu.operator_used("core/ReplaceBinaryOperator_BitOr_Add")
    assert not mu.operator_used("core/ReplaceBinaryOperator_Add_BitOr")
    assert not mu.operator_used("core/RemoveDecorator") and mu.operator_used("core/AddNot")
    src = "def f(x: int | None = 2 | 3) -> float | None:\n    y: int = x | 1\n    return y\n"
    spans = mu.annotation_spans(src)
    at = {col: mu.in_annotation(mu.Candidate("m", "o", 0, (1, col), (1, col + 1)), spans)
          for col in (13, 24, 38)}
    assert at == {13: True, 24: False, 38: True}        # x's and the return annotation's |
    assert not mu.in_annotation(mu.Candidate("m", "o", 0, (2, 15), (2, 16)), spans)
    assert mu.in_annotation(mu.Candidate("m", "o", 0, (2, 7), (2, 8)), spans)
    diff = "--- a/m\n+++ b/m\n@@ -1 +1 @@\n-    x = a + b\n+    x = a - b\n"
    assert mu.edit_lines(diff) == ("x = a + b", "x = a - b")


def test_make_mutate_stands_apart_and_its_committed_data_match():
    """`make mutate` runs the pipeline and no other target depends on it; committed mutation
    data match their manifest (read_json checks each hash), but need not be fresh."""
    text = (ROOT / "Makefile").read_text().replace("\\\n", " ")
    manifest = re.search(r"^MUTATION_MANIFEST := (\S+)$", text, re.M)[1]
    assert manifest == "data/mutation/mutation.manifest.json"
    for target in ("pipelines", "test", "book", "verify"):
        line = re.search(rf"^{target}:(.*)$", text, re.M)[1]
        assert "MUTATION" not in line and "mutate" not in line, target
    recipe = re.search(r"^mutate: \$\(STAMP\) +## .+\n\t(.+)$", text, re.M)[1]
    assert "pipelines/mutation.py --out $(dir $(MUTATION_MANIFEST))" in recipe
    path = ROOT / manifest
    assert path.exists(), "the mutation data are committed; run `make mutate`"
    man = json.loads(path.read_text())
    assert man["pipeline"] == "mutation" and man["seed"] is not None
    data = {n: mf.read_json(path.parent / n, "mutate") for n in [*man["artifacts"], *man["timing"]]}
    total = data["scores.json"]["rows"]["total"]
    assert total["mutants"] + len(data["scores.json"]["errors"]) == len(data["mutants.json"])
    assert set(data["library_state.json"]) == {"library", "tests"}


def test_compare_runs_pairs_the_modules_of_both_runs_and_the_total():
    then = {"lib/ftcbook/a.py": {"score non-equivalent": 0.5, "assertion": 1, "survived": 1},
            "lib/ftcbook/gone.py": {"score non-equivalent": 1.0, "assertion": 2, "survived": 0},
            "total": {"score non-equivalent": 0.75, "assertion": 3, "survived": 1}}
    now = {"lib/ftcbook/a.py": {"score non-equivalent": 1.0, "assertion": 2, "survived": 0},
           "lib/ftcbook/new.py": {"score non-equivalent": 0.0, "assertion": 0, "survived": 3},
           "total": {"score non-equivalent": 0.4, "assertion": 2, "survived": 3}}
    rows = mu.compare_runs(then, now)
    assert list(rows) == ["a.py", "**total**"]
    assert rows["a.py"] == {"score non-equivalent then": 0.5, "score non-equivalent now": 1.0,
                            "assertion then": 1, "assertion now": 2,
                            "survived then": 1, "survived now": 0}
    assert rows["**total**"]["survived now"] == 3 and rows["**total**"]["assertion then"] == 3
