"""The manifest module's command line, as the Makefile calls it (`stale`, `compare`, `deps`), the
verdicts of `compare` on manifests written by hand, and the JSON bytes that `make verify` hashes.

Every manifest here is built in a temporary folder: nothing depends on the committed data.
"""

import hashlib
import json
import subprocess
import sys

import numpy as np
import pytest

from ftcbook.book import manifest as mf

HASH_A, HASH_B = "a" * 64, "b" * 64


@pytest.fixture()
def no_reads():
    mf.clear_reads()
    yield
    mf.clear_reads()


def _cli(*args: str) -> subprocess.CompletedProcess:
    """``python -m ftcbook.book.manifest ARGS`` in a subprocess, as ``make`` runs it."""
    return subprocess.run([sys.executable, "-m", "ftcbook.book.manifest", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def _pipeline(tmp_path, seed=5):
    """A pipeline's script, one artifact and its manifest; returns (script, artifact, manifest)."""
    script = tmp_path / "pipe.py"
    script.write_text("x = 1\n")
    art = mf.write_json(tmp_path / "out" / "r.json", {"y": 2})
    return script, art, mf.write_manifest(tmp_path / "out", "demo", [script], [art], seed=seed)


def _hand_manifest(path, artifacts, seed=1, versions=None, pipeline="p"):
    path.write_text(json.dumps({"pipeline": pipeline, "seed": seed,
                                "versions": versions or {"python": "3.11.0"},
                                "inputs": {}, "artifacts": artifacts, "timing": {}}))
    return path


def test_stale_command_line_on_a_fresh_then_a_stale_manifest(tmp_path, no_reads):
    """Exit 1 and silence while nothing changed (make skips the pipeline); exit 0 and one line
    per reason once an input and an artifact changed (make re-runs it)."""
    script, art, man = _pipeline(tmp_path)
    fresh = _cli("stale", man)
    assert (fresh.returncode, fresh.stdout, fresh.stderr) == (1, "", "")
    script.write_text("x = 2\n")
    art.write_text("{}\n")
    stale = _cli("stale", man)
    assert stale.returncode == 0
    assert stale.stdout.splitlines() == [
        f"{man}: input {script.resolve()} changed",
        f"{man}: artifact r.json differs from its manifest (edited or stale)"]
    art.unlink()
    assert mf.main(["stale", str(man)]) == 0
    assert mf.stale_inputs(man)[-1] == "artifact r.json is missing"


def test_stale_command_line_on_a_missing_manifest(tmp_path, capsys):
    missing = tmp_path / "none.manifest.json"
    assert mf.main(["stale", str(missing)]) == 0
    assert capsys.readouterr().out == f"{missing}: {missing} does not exist\n"


def test_compare_command_line_agrees_and_disagrees(tmp_path):
    """`make verify`'s call: exit 0 with 're-run matches' for equal artifacts, exit 1 with the
    artifact named and both short hashes when one differs."""
    a = _hand_manifest(tmp_path / "a.manifest.json", {"r.json": HASH_A})
    same = _hand_manifest(tmp_path / "same.manifest.json", {"r.json": HASH_A})
    other = _hand_manifest(tmp_path / "b.manifest.json", {"r.json": HASH_B})
    ok = _cli("compare", a, same)
    assert (ok.returncode, ok.stdout) == (0, f"{a}: re-run matches\n")
    bad = _cli("compare", a, other)
    assert (bad.returncode, bad.stdout) == (
        1, f"{a}: artifact r.json differs (committed {'a' * 12}, re-run {'b' * 12})\n")


@pytest.mark.parametrize("change, want", [
    ({"artifacts": {"r.json": HASH_A, "s.json": HASH_B}}, ["artifact s.json is new in the re-run"]),
    ({"artifacts": {}}, ["artifact r.json was not produced by the re-run"]),
    ({"seed": 2}, ["seed: committed 1, re-run 2"]),
    ({"pipeline": "q"}, ["pipeline: committed 'p', re-run 'q'"]),
    ({"versions": {"python": "3.12.1"}},
     ["package versions differ: {'python': '3.11.0'} vs {'python': '3.12.1'}"]),
    ({"seed": None, "artifacts": {"r.json": HASH_B}},
     ["seed: committed 1, re-run None",
      f"artifact r.json differs (committed {'a' * 12}, re-run {'b' * 12})"]),
])
def test_compare_verdicts_on_constructed_manifests(tmp_path, change, want):
    committed = _hand_manifest(tmp_path / "c.manifest.json", {"r.json": HASH_A})
    man = {**json.loads(committed.read_text()), **change}
    rerun = tmp_path / "r.manifest.json"
    rerun.write_text(json.dumps(man))
    assert mf.compare(committed, rerun) == want
    assert mf.compare(committed, committed) == []
    assert mf.main(["compare", str(committed), str(rerun)]) == 1


def test_compare_ignores_inputs_and_timing(tmp_path):
    """Only the deterministic artifacts, seed, pipeline and versions are compared."""
    committed = _hand_manifest(tmp_path / "c.manifest.json", {"r.json": HASH_A})
    man = json.loads(committed.read_text())
    man["inputs"], man["timing"] = {"lib/x.py": HASH_B}, {"t.json": HASH_B}
    rerun = tmp_path / "r.manifest.json"
    rerun.write_text(json.dumps(man))
    assert mf.compare(committed, rerun) == []


def test_deps_command_line_prints_one_make_rule_per_reader(tmp_path, capsys):
    for folder in ("up", "down"):
        (tmp_path / folder).mkdir()
    up = _hand_manifest(tmp_path / "up" / "up.manifest.json", {"a.json": HASH_A}, pipeline="up")
    reader = json.loads(up.read_text())
    reader.update(pipeline="down", artifacts={"b.json": HASH_B},
                  inputs={str((tmp_path / "up" / "a.json").resolve()): HASH_A,
                          "pipelines/down.py": HASH_B})
    down = tmp_path / "down" / "down.manifest.json"
    down.write_text(json.dumps(reader))
    alone = _hand_manifest(tmp_path / "alone.manifest.json", {"c.json": HASH_A})
    assert mf.main(["deps", str(up), str(down), str(alone)]) == 0
    assert capsys.readouterr().out == f"{down.resolve()}: {up.resolve()}\n"
    assert mf.data_dependencies([up, down, alone]) == {
        str(up.resolve()): [], str(down.resolve()): [str(up.resolve())],
        str(alone.resolve()): []}


@pytest.mark.parametrize("argv", [[], ["stale"], ["compare", "a"], ["compare", "a", "b", "c"],
                                  ["deps"], ["verify", "a", "b"], ["stale", "a", "b"]])
def test_bad_command_lines_print_the_usage_and_exit_2(argv, capsys):
    assert mf.main(argv) == 2
    assert capsys.readouterr().out == mf.USAGE + "\n"


def test_write_json_bytes_are_pinned(tmp_path):
    """The canonical form `make verify` hashes: sorted keys, one-space indent, floats to 10
    significant digits, numpy scalars and arrays as plain JSON, non-finite floats as strings,
    keys as strings, a final newline."""
    obj = {"b": (1, np.float64(2.5), np.int64(-3)), "a": {"y": np.True_, "x": 1 / 3},
           3: np.array([[1e-20, 123456789012.345]]), "n": [np.nan, -np.inf], "s": "é"}
    want = (b'{\n "3": [\n  [\n   1e-20,\n   123456789000.0\n  ]\n ],\n'
            b' "a": {\n  "x": 0.3333333333,\n  "y": true\n },\n'
            b' "b": [\n  1,\n  2.5,\n  -3\n ],\n'
            b' "n": [\n  "nan",\n  "-inf"\n ],\n'
            b' "s": "\\u00e9"\n}\n')
    path = mf.write_json(tmp_path / "sub" / "x.json", obj)
    assert path.read_bytes() == want
    assert mf.sha256(path) == hashlib.sha256(want).hexdigest()
