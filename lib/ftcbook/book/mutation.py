"""Mutation testing of the library: which single edits of a module its own tests notice, and how.

cosmic-ray (``cosmic_ray``) finds the places a module can be edited and applies one edit at a
time; this module holds what the book adds around it, for ``pipelines/mutation.py``:

* which modules are measured (:func:`library_modules`: every module with code) and which test
  files run for each (:func:`tests_for`: the files that import it, else the nearest ones that
  import a module importing it; the slow whole-book tests of :data:`EXCLUDED_TESTS` never);
* a seeded sample of edits per module (:func:`sample`): distinct places, one operator each;
* how a kill happened (:func:`kill_kind`): a test's assertion failed (``assertion``), or an
  exception stopped it — a shape error, a library self-check, an import error (``exception``).
  The pytest plugin of this module (``-p ftcbook.book.mutation --mutation-report PATH``) writes
  each failure's kind to ``PATH`` during the mutant's own test run, so nothing is re-run; with
  ``--stop-at-assertion`` the run goes on past exceptions and ends at the first assertion that
  fails, so a mutant counts as killed by an assertion when any of its tests asserted on a wrong
  value, whatever the order the tests ran in;
* the scores, raw and over the mutants not judged equivalent (:func:`score_rows`).

Only the standard library is imported at module level: the plugin loads before the tests.
"""

from __future__ import annotations

import ast
import hashlib
import json
import random
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

EXCLUDED_TESTS = {
    "tests/test_chapters.py": "executes every chapter (minutes per mutant)",
    "tests/test_reproducible.py": "re-runs four pipelines (minutes per mutant)",
}
"""Test files never run against a mutant, with the reason."""
EXCLUDED_MODULES = {
    "lib/ftcbook/book/mutation.py": "the instrument itself: its plugin classifies the kills",
}
"""Library modules not mutated, with the reason."""
BIT_OPERATORS = ("BitAnd", "BitOr", "BitXor", "LShift", "RShift")
SKIPPED_OPERATORS = {
    "core/RemoveDecorator": "removes @dataclass, @property or a cache: a crash at import or an "
                            "equivalent program, not a question to the tests",
}
"""cosmic-ray operators left out, with the reason (also every replacement *by* a bit operator,
:func:`operator_used`: on the library's floats and arrays it can only raise TypeError)."""
KINDS = ("assertion", "exception", "timeout")


def operator_used(name: str) -> bool:
    """Whether cosmic-ray's operator ``name`` (``core/...``) is among those sampled."""
    if name in SKIPPED_OPERATORS:
        return False
    if name.startswith("core/ReplaceBinaryOperator_"):
        return name.rsplit("_", 1)[1] not in BIT_OPERATORS
    return True


def has_code(path: Path) -> bool:
    """Whether a module holds more than a docstring, imports and ``__dunder__`` constants."""
    for node in ast.parse(Path(path).read_text()).body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            continue
        if isinstance(node, ast.Assign) and all(isinstance(t, ast.Name) and t.id.startswith("__")
                                                for t in node.targets):
            continue
        return True
    return False


def library_modules(root: Path) -> list[str]:
    """Paths (relative to ``root``) of the library modules measured: every ``.py`` under
    ``lib/ftcbook`` with code (:func:`has_code`), apart from :data:`EXCLUDED_MODULES`."""
    lib = Path(root) / "lib" / "ftcbook"
    out = [str(p.relative_to(root)) for p in sorted(lib.rglob("*.py")) if has_code(p)]
    return [m for m in out if m not in EXCLUDED_MODULES]


def _dotted(module: str) -> str:
    """``lib/ftcbook/fdi/lifted.py`` -> ``fdi.lifted`` (the names of :mod:`ftcbook.book.tour`)."""
    from ftcbook.book.tour import module_name

    return module_name(module.removeprefix("lib/ftcbook/"))


def tests_for(root: Path, modules: Sequence[str]) -> dict[str, dict]:
    """For each module, the test files under ``root/tests`` to run against its mutants.

    Returns ``module -> {"tests": [...], "via": ...}``: the files that import the module
    (``via`` ``"direct"``); for a module that none imports, the files importing the nearest
    modules that import it (``"through N modules"``: breadth first up the import graph); none
    at all gives ``[]`` and ``"no test"``. :data:`EXCLUDED_TESTS` are never chosen.
    """
    from ftcbook.book import tour

    root = Path(root)
    names = tour.library_modules(root / "lib" / "ftcbook")
    files = [p for p in sorted((root / "tests").rglob("test_*.py"))
             if str(p.relative_to(root)) not in EXCLUDED_TESTS]
    imported = {str(p.relative_to(root)): tour.imports(p, names) for p in files}
    graph = tour.import_graph(root / "lib" / "ftcbook")
    importers: dict[str, set[str]] = {}
    for m, deps in graph.items():
        for d in deps:
            importers.setdefault(d, set()).add(m)
    out = {}
    for module in modules:
        level, seen, hops = {_dotted(module)}, {_dotted(module)}, 0
        while level:
            tests = sorted(t for t, mods in imported.items() if mods & level)
            if tests:
                via = "direct" if hops == 0 else f"through {len(level)} modules"
                out[module] = {"tests": tests, "via": via}
                break
            level = {u for m in level for u in importers.get(m, ())} - seen
            seen |= level
            hops += 1
        else:
            out[module] = {"tests": [], "via": "no test"}
    return out


@dataclass(frozen=True)
class Candidate:
    """One edit cosmic-ray can make: operator, occurrence (its index in the module for that
    operator) and the span it replaces (1-based line, 0-based column)."""

    module: str
    operator: str
    occurrence: int
    start: tuple[int, int]
    end: tuple[int, int]

    @property
    def ident(self) -> str:
        """Stable name of the mutant: ``module:line:column:operator`` (the key of the hand-kept
        ``data/mutation/equivalent.json``)."""
        return f"{self.module}:{self.start[0]}:{self.start[1]}:{self.operator.split('/')[-1]}"


def sample(candidates: Iterable[Candidate], count: int, seed: int, module: str) -> list[Candidate]:
    """``count`` edits of ``module``: distinct places (spans) in an order shuffled by a generator
    seeded with ``seed`` and the module's name (a module's sample does not depend on the
    others), the first ``count`` taken, and at each one operator drawn by a generator seeded
    with the place. So the sample of ``count`` is the start of the sample of ``count + 1``
    (a larger run re-uses a smaller one's results), and fewer places than ``count`` give one
    edit each. Sorted by position; the same candidates, seed and name give the same sample."""
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    sites: dict[tuple, list[Candidate]] = {}
    for c in candidates:
        if c.module == module:
            sites.setdefault((c.start, c.end), []).append(c)
    keys = sorted(sites)
    random.Random(f"{seed}:{module}").shuffle(keys)
    picks = [random.Random(f"{seed}:{module}:{k}").choice(
        sorted(sites[k], key=lambda c: (c.operator, c.occurrence))) for k in keys[:count]]
    return sorted(picks, key=lambda c: (c.start, c.operator))


def kill_kind(exc: BaseException, root: Path) -> str:
    """``"assertion"`` when a test asserted and the assertion failed: an ``AssertionError`` or a
    ``pytest.fail`` (``pytest.raises`` without the error) whose innermost frame inside ``root``
    is under ``root/tests`` or is a test function (``test_*``, e.g. those that
    :mod:`ftcbook.book.probes` makes); numpy's ``assert_allclose`` counts, being called from a
    test. Otherwise ``"exception"``: any other error, or an assertion raised inside the library
    (one of its own self-checks). An exception group is judged by its first leaf."""
    while isinstance(exc, BaseExceptionGroup) and exc.exceptions:
        exc = exc.exceptions[0]
    import pytest

    if not isinstance(exc, (AssertionError, pytest.fail.Exception)):
        return "exception"
    root, where, name = Path(root).resolve(), None, ""
    tb = exc.__traceback__
    while tb is not None:
        path = Path(tb.tb_frame.f_code.co_filename).resolve()
        if path.is_relative_to(root):
            where, name = path, tb.tb_frame.f_code.co_name
        tb = tb.tb_next
    if where is not None and (where.is_relative_to(root / "tests") or name.startswith("test_")):
        return "assertion"
    return "exception"


def annotation_spans(source: str) -> list[tuple[int, int, int, int]]:
    """``(line, column, end line, end column)`` of every annotation in ``source`` (arguments,
    returns, annotated assignments): edits there change no behaviour the tests can see."""
    spans = []
    for node in ast.walk(ast.parse(source)):
        notes = []
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            a = node.args
            notes = [x.annotation for x in (*a.posonlyargs, *a.args, *a.kwonlyargs, a.vararg,
                                            a.kwarg) if x is not None] + [node.returns]
        elif isinstance(node, ast.AnnAssign):
            notes = [node.annotation]
        spans += [(n.lineno, n.col_offset, n.end_lineno, n.end_col_offset)
                  for n in notes if n is not None]
    return spans


def in_annotation(c: Candidate, spans: Iterable[tuple[int, int, int, int]]) -> bool:
    """Whether the edit ``c`` starts inside one of ``spans`` (:func:`annotation_spans`)."""
    return any((l0, c0) <= c.start < (l1, c1) for l0, c0, l1, c1 in spans)


# The pytest plugin: loaded in a mutant's test run by ``-p ftcbook.book.mutation``.
_FAILED: list[tuple[str, str, bool]] = []
"""Failed phases in the order pytest reported them: node id, phase, strict xfail passed."""
_KINDS: dict[tuple[str, str], dict] = {}
"""Node id and phase -> the exception and its kind (:func:`kill_kind`)."""


_SESSION: list = []
"""The pytest session of this run, for :func:`_stop_if_asserted`."""


def pytest_addoption(parser) -> None:
    """``--mutation-report PATH``: where the plugin writes the run's failures;
    ``--stop-at-assertion``: end the run at the first failure that is an assertion (instead of
    ``-x``, which ends it at the first failure of any kind)."""
    parser.addoption("--mutation-report", default=None,
                     help="write the kind of every failure (assertion/exception) to this JSON")
    parser.addoption("--stop-at-assertion", action="store_true", default=False,
                     help="stop at the first failed assertion; run on past exceptions")


def pytest_sessionstart(session) -> None:
    _SESSION[:] = [session]


def _stop_if_asserted(kind: str) -> None:
    """With ``--stop-at-assertion``, ask pytest to stop after the current test."""
    if kind == "assertion" and _SESSION and _SESSION[0].config.getoption("--stop-at-assertion"):
        _SESSION[0].shouldfail = "a test's assertion failed (--stop-at-assertion)"


def pytest_runtest_logreport(report) -> None:
    """Remember a failed test phase (its exception arrives in the next hook)."""
    if report.failed:
        xpassed = str(report.longrepr).startswith("[XPASS(strict)]")
        _FAILED.append((report.nodeid, report.when, xpassed))
        if xpassed:                 # no exception follows: a refuted expectation
            _stop_if_asserted("assertion")


def pytest_exception_interact(node, call, report) -> None:
    """Classify the exception of a failed test phase or collection."""
    when = getattr(report, "when", None) or "collect"
    kind = kill_kind(call.excinfo.value, node.config.rootpath)
    _KINDS[(report.nodeid, when)] = {"exception": call.excinfo.typename, "kind": kind}
    if when == "collect":
        _FAILED.append((report.nodeid, when, False))
    _stop_if_asserted(kind)


def failures() -> list[dict]:
    """The run's failures in order, each with its node id, phase, exception and kind; a strict
    xfail that passed (no exception) is a test's expectation refuted: an assertion."""
    out = []
    for nodeid, when, xpassed in _FAILED:
        found = _KINDS.get((nodeid, when))
        if found is None:
            found = ({"exception": "XPASS(strict)", "kind": "assertion"} if xpassed
                     else {"exception": None, "kind": "exception"})
        out.append({"nodeid": nodeid, "when": when, **found})
    return out


def pytest_sessionfinish(session, exitstatus) -> None:
    """Write ``{"exitstatus", "failures", "cpu s"}`` to the ``--mutation-report`` path, if one
    was given (``cpu s``: this process's and its children's CPU time)."""
    import resource

    path = session.config.getoption("--mutation-report")
    if path:
        cpu = sum(u.ru_utime + u.ru_stime for u in (resource.getrusage(resource.RUSAGE_SELF),
                                                    resource.getrusage(resource.RUSAGE_CHILDREN)))
        Path(path).write_text(json.dumps({"exitstatus": int(exitstatus),
                                          "failures": failures(), "cpu s": cpu}))


def outcome(report: Mapping | None, timed_out: bool) -> tuple[str, str | None]:
    """A mutant's ``(outcome, kill kind)`` from the plugin's report of its test run.

    ``("timeout", "timeout")`` when the run was stopped; ``("survived", None)`` when pytest
    exited 0; ``("killed", "assertion")`` when any failure was an assertion on a value (the run
    goes on past exceptions, ``--stop-at-assertion``), else ``("killed", kind)`` with the kind
    of the first failure; ``("error", None)`` when the run failed without a report or without
    a failure (pytest could not start: not a kill).
    """
    if timed_out:
        return "timeout", "timeout"
    if report is None:
        return "error", None
    if report["exitstatus"] == 0:
        return "survived", None
    if report["failures"]:
        return "killed", deciding_failure(report)["kind"]
    return "error", None


def deciding_failure(report: Mapping) -> dict:
    """The failure that decides a killed mutant's kind: the first assertion, else the first."""
    fails = report["failures"]
    return next((f for f in fails if f["kind"] == "assertion"), fails[0])


def score_rows(records: Sequence[Mapping], equivalent: Mapping[str, str]) -> dict[str, dict]:
    """Per module and in total: mutants, killed (timeouts included), survived, judged
    equivalent (among the survivors), the raw score ``killed / mutants`` and the score over the
    non-equivalent ``killed / (mutants - equivalent)``, and the kills by kind.

    ``records`` are the pipeline's per-mutant rows (``id``, ``module``, ``outcome``, ``kind``);
    a mutant judged equivalent that a test killed is not counted as equivalent.
    """
    rows: dict[str, dict] = {}
    for r in records:
        if r["outcome"] not in ("killed", "timeout", "survived"):
            raise ValueError(f"records: mutant {r['id']} has outcome {r['outcome']!r}")
        for key in (r["module"], "total"):
            row = rows.setdefault(key, {"mutants": 0, "killed": 0, "survived": 0,
                                        "equivalent": 0, **dict.fromkeys(KINDS, 0)})
            row["mutants"] += 1
            if r["outcome"] == "survived":
                row["survived"] += 1
                row["equivalent"] += r["id"] in equivalent
            else:
                row["killed"] += 1
                row[r["kind"]] += 1
    for row in rows.values():
        row["score"] = row["killed"] / row["mutants"]
        live = row["mutants"] - row["equivalent"]
        row["score non-equivalent"] = row["killed"] / live if live else None
    total = rows.pop("total", None)
    return {**dict(sorted(rows.items())), **({"total": total} if total else {})}


def edit_lines(diff: str) -> tuple[str, str]:
    """The removed and added lines of a unified diff (stripped, joined by `` / ``)."""
    lines = [line for line in diff.splitlines()
             if not line.startswith(("---", "+++", "@@"))]
    before = " / ".join(line[1:].strip() for line in lines if line.startswith("-"))
    after = " / ".join(line[1:].strip() for line in lines if line.startswith("+"))
    return before, after


def state_changes(state: Mapping[str, Mapping[str, str]], root: Path) -> dict[str, list[str]]:
    """What differs under ``root`` from the state a run recorded (``library_state.json``: group
    -> file -> SHA-256): per group (``library``, ``tests``) the files changed and removed since,
    and the library modules measured now that the run did not know (``library new``)."""
    root = Path(root)
    out: dict[str, list[str]] = {}
    for group, files in state.items():
        here = {f: (root / f).is_file() for f in files}
        out[f"{group} changed"] = sorted(
            f for f, d in files.items()
            if here[f] and hashlib.sha256((root / f).read_bytes()).hexdigest() != d)
        out[f"{group} removed"] = sorted(f for f, ok in here.items() if not ok)
    out["library new"] = sorted(set(library_modules(root)) - set(state.get("library", {})))
    return out


_COMPARED = ("score non-equivalent", "assertion", "survived")


def compare_runs(then: Mapping[str, Mapping], now: Mapping[str, Mapping]) -> dict[str, dict]:
    """Two runs' score rows side by side (``scores.json``'s ``rows``: module -> counts), for the
    modules of both and the total: per module ``<field> then`` and ``<field> now`` for the score
    over the non-equivalent mutants, the kills by assertion and the survivors; the module names
    without ``lib/ftcbook/``, the total last as ``**total**``."""
    both = sorted((set(then) & set(now)) - {"total"})
    rows = {}
    for m in [*both, "total"]:
        name = "**total**" if m == "total" else m.removeprefix("lib/ftcbook/")
        rows[name] = {f"{f} {w}": run[m][f] for f in _COMPARED
                      for w, run in (("then", then), ("now", now))}
    return rows
