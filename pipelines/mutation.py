"""Pipeline: mutation testing of the library as a standing measure (issue 20), `make mutate`.

Every library module with code (:func:`ftcbook.book.mutation.library_modules`) gets a seeded
sample of ``--per-module`` single edits, made by cosmic-ray (its operators: arithmetic and
comparison operators swapped, constants shifted, ``not`` added, booleans flipped, loops run zero
times, ``break``/``continue`` swapped, exceptions replaced; not the replacements by bit
operators nor the removal of decorators, :data:`ftcbook.book.mutation.SKIPPED_OPERATORS`).
Each mutant runs the test files that import its module (:func:`ftcbook.book.mutation.tests_for`;
the chapter executions of ``tests/test_chapters.py`` and the pipeline re-runs of
``tests/test_reproducible.py`` are too slow and never run), until the first assertion that
fails (the plugin's ``--stop-at-assertion``: past exceptions, unlike ``pytest -x``), in a copy
of the tree per worker (the checkout is never edited), and a time limit of
``TIMEOUT_FACTOR`` times the files' unmutated run plus ``TIMEOUT_EXTRA_S``.

First every selected test file runs once unmutated (the baseline): its time sets the limits,
and a file that fails unmutated is left out (listed). A mutant is *killed* (a test failed),
*timeout* (stopped at its limit; counted as killed) or *survived*; a kill is by an *assertion*
(some test's assertion failed) or by an *exception* (every failure was another error, or a
library self-check), as the pytest plugin of :mod:`ftcbook.book.mutation` reads it in the
mutant's own run.
``data/mutation/equivalent.json`` (kept by hand: mutant id -> why it cannot change behaviour)
is read, so that the scores are given raw and over the non-equivalent mutants.

Every run is kept in ``build/mutation/cache.json`` (and cosmic-ray's list of possible edits per
module in ``candidates.json``), reused while the module and its test files are unchanged, so an
interrupted run resumes; the first edit of every module runs before the second of any, and the
sample of ``k`` edits is the start of the sample of ``k + 1``, so an interrupted run has a
smaller sample complete (``--per-module`` lower writes it from the cache, ``--source`` a saved
copy of the tree it measured).

Artifacts in ``--out``: ``mutants.json`` (every mutant: module, line, edit, outcome, kill kind),
``scores.json`` (per module and total, the selection, the settings), ``library_state.json``
(SHA-256 of every module measured and every test file run: what the results are for), the
previous run's three files as ``previous_*.json`` when it measured another state, and the timing
artifact ``timing.json``. Not part of ``make pipelines``: the run takes about an hour
and is reported as measured at the library state it records.

    python pipelines/mutation.py --out data/mutation
"""

from __future__ import annotations

import argparse
import compileall
import concurrent.futures as cf
import difflib
import hashlib
import json
import os
import queue
import shlex
import shutil
import sys
import time
from pathlib import Path

from cosmic_ray.commands.init import init
from cosmic_ray.mutating import mutate_and_test, mutate_code
from cosmic_ray.plugins import get_operator
from cosmic_ray.testing import run_tests
from cosmic_ray.work_db import WorkDB, use_db
from cosmic_ray.work_item import MutationSpec, TestOutcome
from tqdm import tqdm

from ftcbook.book import mutation as mu
from ftcbook.book.benchmarking import machine_info
from ftcbook.book.manifest import record_input, sha256, write_json, write_manifest

ROOT = Path(__file__).resolve().parents[1]
SEED = 20
PER_MODULE = 3
TIMEOUT_FACTOR = 5.0
TIMEOUT_EXTRA_S = 60.0
BASELINE_TIMEOUT_S = 1200.0
COPIED = ("lib", "tests", "chapters", "data", "pipelines", "build/c", "pyproject.toml",
          "Makefile", "README.md", "environment-requirements.txt")
"""What a worker's copy of the tree holds (the tests read chapters, data and the Makefile)."""
STOP = "--stop-at-assertion"
"""How a mutant's run ends (recorded with each run: a cached run made with ``-x``, which ended
at an exception, is run again, since a later test might have asserted on the wrong value)."""
THREADS = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}


def worker_copies(n: int, work: Path, source: Path = ROOT) -> list[Path]:
    """``n`` identical copies of the tree ``source`` under ``work``, byte-compiled (the first
    is copied from ``source``, the others from it: an edit meanwhile cannot tell them apart)."""
    copies = [work / f"worker-{i}" for i in range(n)]
    for dst in copies:
        shutil.rmtree(dst, ignore_errors=True)
    first = copies[0]
    for name in COPIED:
        src = source / name
        if src.is_dir():
            shutil.copytree(src, first / name, ignore=shutil.ignore_patterns(
                "__pycache__", ".hypothesis"))
        elif src.is_file():
            (first / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, first / name)
    (first / "build").mkdir(exist_ok=True)
    compileall.compile_dir(first / "lib", quiet=1)
    compileall.compile_dir(first / "tests", quiet=1)
    for dst in copies[1:]:
        shutil.copytree(first, dst)
    return copies


def command(copy: Path, tests: list[str]) -> str:
    """The pytest run of ``tests`` in ``copy``, its library first on the path, the plugin on."""
    env = [f"{k}={v}" for k, v in {**THREADS, "PYTHONPATH": str(copy / "lib")}.items()]
    args = ["env", "-C", str(copy), *env, sys.executable, "-m", "pytest", STOP, "-q",
            "-p", "no:cacheprovider", "-p", "ftcbook.book.mutation",
            "--mutation-report", str(copy / "build" / "mutation-report.json"), *tests]
    return shlex.join(args)


def candidates(modules: list[str], work: Path, tree: Path) -> list[mu.Candidate]:
    """Every edit cosmic-ray can make in ``modules`` (operators of
    :func:`ftcbook.book.mutation.operator_used`, annotations left alone). cosmic-ray's
    enumeration is slow, so each module's list is kept in ``candidates.json`` of ``work`` and
    re-used while the module's SHA-256 is unchanged."""
    store = work / "candidates.json"
    known = json.loads(store.read_text()) if store.exists() else {}
    digest = {m: sha256(tree / m) for m in modules}
    todo = [m for m in modules if known.get(m, {}).get("sha256") != digest[m]]
    if todo:
        session = work / "session.sqlite"
        session.unlink(missing_ok=True)
        found: dict[str, list] = {m: [] for m in todo}
        with use_db(str(session), WorkDB.Mode.create) as db:
            init([tree / m for m in todo], db, {})
            for item in db.pending_work_items:
                for s in item.mutations:
                    found[str(Path(s.module_path).relative_to(tree))].append(
                        [s.operator_name, s.occurrence, *s.start_pos, *s.end_pos])
        for m in todo:
            notes = mu.annotation_spans((tree / m).read_text())
            items = [mu.Candidate(m, op, k, (a, b), (c, d)) for op, k, a, b, c, d in found[m]]
            known[m] = {"sha256": digest[m], "items": [
                [c.operator, c.occurrence, *c.start, *c.end] for c in items
                if mu.operator_used(c.operator) and not mu.in_annotation(c, notes)]}
        store.write_text(json.dumps(known))
    return [mu.Candidate(m, op, k, (a, b), (c, d)) for m in modules
            for op, k, a, b, c, d in known[m]["items"]]


def spec_of(c: mu.Candidate, tree: Path) -> MutationSpec:
    """cosmic-ray's specification of the edit ``c`` in the module under ``tree``."""
    return MutationSpec(tree / c.module, c.operator, c.occurrence, c.start, c.end)


class Runner:
    """Runs test files, unmutated or against one mutant, in whichever worker copy is free."""

    def __init__(self, copies: list[Path]):
        self.tree = copies[0]
        self.free: queue.Queue[Path] = queue.Queue()
        for c in copies:
            self.free.put(c)

    def run(self, tests: list[str], timeout: float, spec: MutationSpec | None = None) -> dict:
        copy = self.free.get()
        try:
            report_path = copy / "build" / "mutation-report.json"
            report_path.unlink(missing_ok=True)
            cmd, t0 = command(copy, tests), time.perf_counter()
            if spec is None:
                test_outcome, output = run_tests(cmd, timeout)
            else:
                rel = Path(spec.module_path).relative_to(self.tree)
                result = mutate_and_test([MutationSpec(copy / rel, spec.operator_name,
                                                       spec.occurrence, spec.start_pos,
                                                       spec.end_pos)], cmd, timeout)
                test_outcome, output = result.test_outcome, result.output
            seconds = time.perf_counter() - t0
            report = json.loads(report_path.read_text()) if report_path.exists() else None
        finally:
            self.free.put(copy)
        timed_out = test_outcome == TestOutcome.KILLED and output == "timeout"
        return {"report": report, "timed_out": timed_out, "seconds": seconds, "stop": STOP}


class Cache:
    """Runs of earlier invocations (``build/mutation/cache.json``), reused while what they ran
    is unchanged, so that an interrupted run resumes: a baseline is keyed by its test file, a
    mutant by its id, its module and its test files (and ``tests/conftest.py`` for both)."""

    def __init__(self, path: Path, fresh: bool, tree: Path):
        self.path, self.tree = path, tree
        self.data = {} if fresh or not path.exists() else json.loads(path.read_text())

    def key(self, files: list[str]) -> str:
        """Digest of the files' contents, in sorted order: the order the tests ran in (quickest
        first, by baseline times that vary between runs) does not change what was run."""
        digests = [sha256(self.tree / f) for f in (*sorted(files), "tests/conftest.py")]
        return hashlib.sha256(" ".join(digests).encode()).hexdigest()

    def forget_failed_baselines(self) -> None:
        """Drop every cached baseline that failed: a test file can fail because of what it reads
        (a chapter, the Makefile), which its key does not cover, so a failure is never reused."""
        for name in [n for n, e in self.data.items() if n.startswith("baseline ")
                     and (e["run"]["report"] or {}).get("exitstatus") != 0]:
            del self.data[name]

    def get(self, name: str, files: list[str]) -> dict | None:
        """The cached run, unless its files changed or it ended at an exception under another
        stopping rule than :data:`STOP` (then its kind might differ)."""
        hit = self.data.get(name)
        if hit is None or hit["key"] != self.key(files):
            return None
        run = hit["run"]
        if run.get("stop") != STOP and mu.outcome(run["report"], run["timed_out"]) == (
                "killed", "exception"):
            return None
        return run

    def put(self, name: str, files: list[str], run: dict) -> None:
        self.data[name] = {"key": self.key(files), "run": run}
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text(json.dumps(self.data))
        tmp.replace(self.path)


def run_all(runner: Runner, cache: Cache, jobs: dict[str, tuple], desc: str) -> dict[str, dict]:
    """``name -> (files, test files, limit, spec)`` run (or taken from the cache), by name."""
    out = {n: cache.get(n, files) for n, (files, *_) in jobs.items()}
    todo = [n for n, r in out.items() if r is None]
    with cf.ThreadPoolExecutor(runner.free.qsize()) as pool:
        futures = {pool.submit(runner.run, *jobs[n][1:]): n for n in todo}
        for fut in tqdm(cf.as_completed(futures), total=len(futures), desc=desc):
            name = futures[fut]
            out[name] = fut.result()
            cache.put(name, jobs[name][0], out[name])
    return out


def baseline(runner: Runner, cache: Cache, files: list[str]) -> dict[str, dict]:
    """Each test file once, unmutated: passed or not, and its time."""
    runs = run_all(runner, cache, {f"baseline {f}": ([f], [f], BASELINE_TIMEOUT_S, None)
                                   for f in files}, "baseline")
    out = {}
    for f in files:
        r = runs[f"baseline {f}"]
        ok = r["report"] is not None and r["report"]["exitstatus"] == 0
        out[f] = {"passed": ok, "seconds": r["seconds"], "cpu s": (r["report"] or {}).get("cpu s")}
    return dict(sorted(out.items()))


def edit(c: mu.Candidate, tree: Path) -> tuple[str, str]:
    """The lines a mutant removes and adds (cosmic-ray's edit of the module's source)."""
    source = (tree / c.module).read_text()
    mutated = mutate_code(source, get_operator(c.operator)(), c.occurrence)
    if mutated is None:
        raise RuntimeError(f"cosmic-ray could not apply {c.ident}")
    return mu.edit_lines("\n".join(difflib.unified_diff(source.splitlines(),
                                                        mutated.splitlines(), lineterm="")))


def record(c: mu.Candidate, run: dict | None, via: str, tree: Path) -> dict:
    """A mutant's row of ``mutants.json``."""
    if run is None:     # no test reaches the module: nothing can kill it
        res, kind, first = "survived", None, {}
    else:
        res, kind = mu.outcome(run["report"], run["timed_out"])
        first = mu.deciding_failure(run["report"]) if res == "killed" else {}
    before, after = edit(c, tree)
    return {"id": c.ident, "module": c.module, "line": c.start[0], "column": c.start[1],
            "operator": c.operator.split("/")[-1], "before": before, "after": after,
            "tests via": via, "outcome": res, "kind": kind,
            "killed by": first.get("nodeid"), "exception": first.get("exception")}


def mutate(runner: Runner, cache: Cache, chosen: dict[mu.Candidate, int], selection: dict,
           limits: dict[str, float]) -> tuple[list[dict], dict[str, dict]]:
    """Run every chosen mutant (``chosen``: mutant -> its rank in its module's sample), the
    first of every module before the second of any (an interrupted run has the smaller sample
    complete), the slowest modules first within a rank; rows and seconds per mutant."""
    order = sorted(chosen, key=lambda c: (chosen[c], -limits.get(c.module, 0.0), c.ident))
    jobs = {c.ident: ([c.module, *selection[c.module]["tests"]], selection[c.module]["tests"],
                      limits[c.module], spec_of(c, runner.tree))
            for c in order if selection[c.module]["tests"]}
    runs = run_all(runner, cache, jobs, "mutants")
    rows = [record(c, runs.get(c.ident), selection[c.module]["via"], runner.tree)
            for c in chosen]
    seconds = {n: {"wall": r["seconds"], "cpu": (r["report"] or {}).get("cpu s")}
               for n, r in sorted(runs.items())}
    return sorted(rows, key=lambda r: (r["module"], r["line"], r["column"])), seconds


def select(modules: list[str], base: dict[str, dict],
           tree: Path) -> tuple[dict, dict[str, float]]:
    """The test files per module that passed unmutated (quickest first), and each module's
    time limit."""
    selection, limits = {}, {}
    for m, sel in mu.tests_for(tree, modules).items():
        tests = sorted((t for t in sel["tests"] if base.get(t, {}).get("passed")),
                       key=lambda t: base[t]["seconds"])   # the quickest first: stops early
        via = sel["via"] if tests else "no test"
        selection[m] = {"tests": tests, "via": via}
        limits[m] = TIMEOUT_FACTOR * sum(base[t]["seconds"] for t in tests) + TIMEOUT_EXTRA_S
    return selection, limits


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "data" / "mutation")
    parser.add_argument("--per-module", type=int, default=PER_MODULE)
    parser.add_argument("--jobs", type=int, default=2, help="worker copies run at once")
    parser.add_argument("--modules", nargs="*", default=None,
                        help="only these modules (paths under lib/; for a trial run)")
    parser.add_argument("--equivalent", type=Path,
                        default=ROOT / "data" / "mutation" / "equivalent.json")
    parser.add_argument("--fresh", action="store_true", help="ignore the cache of earlier runs")
    parser.add_argument("--source", type=Path, default=ROOT,
                        help="the tree to measure (default: the checkout; a saved copy of it "
                             "re-scores an earlier run from the cache)")
    parser.add_argument("--work", type=Path, default=ROOT / "build" / "mutation",
                        help="folder of the worker copies and the caches")
    args = parser.parse_args()
    start, work = time.perf_counter(), args.work
    work.mkdir(parents=True, exist_ok=True)
    equivalent = json.loads(record_input(args.equivalent).read_text())
    copies = worker_copies(args.jobs, work, args.source)    # all is read from these copies
    tree = copies[0]
    modules = mu.library_modules(tree)
    if args.modules is not None:
        modules = [m for m in modules if m in args.modules]
    every = candidates(modules, work, tree)
    chosen = {}                                 # mutant -> rank in its module's sample
    for k in range(1, args.per_module + 1):
        for m in modules:
            chosen.update(dict.fromkeys(set(mu.sample(every, k, SEED, m)) - set(chosen), k))
    wanted = sorted({t for m, sel in mu.tests_for(tree, sorted({c.module for c in chosen}))
                     .items() for t in sel["tests"]})
    runner, cache = Runner(copies), Cache(work / "cache.json", args.fresh, tree)
    cache.forget_failed_baselines()
    base = baseline(runner, cache, wanted)
    selection, limits = select(modules, base, tree)
    rows, seconds = mutate(runner, cache, chosen, selection, limits)
    write_outputs(args, rows, seconds, base, selection, limits, equivalent, modules, every,
                  time.perf_counter() - start, tree)


def keep_previous(out: Path, state: dict) -> list[Path]:
    """The earlier run's ``scores.json``, ``mutants.json`` and ``library_state.json``, copied to
    ``previous_<name>`` when it measured another library state (so the appendix can set the two
    runs side by side); the paths of the ``previous_`` files there are."""
    names = ("scores.json", "mutants.json", "library_state.json")
    old = out / "library_state.json"
    if old.exists() and json.loads(old.read_text()) != json.loads(json.dumps(state)):
        for n in names:
            if (out / n).exists():
                shutil.copy2(out / n, out / f"previous_{n}")
    return [out / f"previous_{n}" for n in names if (out / f"previous_{n}").exists()]


def write_outputs(args, rows, seconds, base, selection, limits, equivalent, modules, every,
                  wall, tree) -> None:
    """The artifacts and the manifest (module docstring)."""
    out = args.out
    sample_ids = {r["id"] for r in rows}
    scores = {
        "seed": SEED, "per module": args.per_module, "modules": len(modules),
        "candidates": len(every),
        "rows": mu.score_rows([r for r in rows if r["outcome"] != "error"], equivalent),
        "errors": [r["id"] for r in rows if r["outcome"] == "error"],
        "equivalent": {k: v for k, v in sorted(equivalent.items()) if k in sample_ids},
        "equivalent not in this sample": sorted(set(equivalent) - sample_ids),
        "selection": selection,
        "baseline failures": [t for t, b in base.items() if not b["passed"]],
        "excluded tests": mu.EXCLUDED_TESTS, "excluded modules": mu.EXCLUDED_MODULES,
        "skipped operators": mu.SKIPPED_OPERATORS, "bit operators": list(mu.BIT_OPERATORS),
        "timeout factor": TIMEOUT_FACTOR, "timeout extra s": TIMEOUT_EXTRA_S,
    }
    ran = sorted({t for s in selection.values() for t in s["tests"]})
    state = {"library": {m: sha256(tree / m) for m in modules},
             "tests": {t: sha256(tree / t) for t in ran}}
    runs = [*({"wall": b["seconds"], "cpu": b["cpu s"]} for b in base.values()),
            *seconds.values()]
    timing = {"machine": machine_info(), "jobs": args.jobs, "wall s": wall,
              "test runs wall s": sum(r["wall"] for r in runs),
              "test runs cpu s": sum(r["cpu"] or 0.0 for r in runs),
              "baseline s": {t: {"wall": b["seconds"], "cpu": b["cpu s"]}
                             for t, b in base.items()},
              "mutant s": dict(sorted(seconds.items())), "limit s": limits,
              "load average": list(os.getloadavg())}
    arts = keep_previous(out, state)
    arts += [write_json(out / "mutants.json", rows), write_json(out / "scores.json", scores),
             write_json(out / "library_state.json", state)]
    write_manifest(out, "mutation", [Path(__file__)], arts, seed=SEED,
                   timing=[write_json(out / "timing.json", timing)])
    total = scores["rows"].get("total", {})
    print(f"{total.get('killed', 0)} of {total.get('mutants', 0)} killed in {wall:.0f} s; "
          f"written to {out}")


if __name__ == "__main__":
    main()
