"""`make pipelines` re-runs what is stale, in order, also where file times mean nothing.

The book's own Makefile drives two stand-in pipelines (``a`` writes ``a.json``; ``b`` reads it
with ``read_json`` and writes ``b.json``) in a temporary tree whose files all carry the same
time, as on a fresh clone; and its dependency rules are checked against the ones computed from
the committed manifests.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ftcbook.book import manifest as mf

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = sorted(ROOT.glob("data/*/*.manifest.json"))
MAKE = shutil.which("make")
A = '''import argparse
from pathlib import Path
from ftcbook.book.manifest import write_json, write_manifest
VALUE = {value}
parser = argparse.ArgumentParser()
parser.add_argument("--out", type=Path)
out = parser.parse_args().out
art = write_json(out / "a.json", {{"value": VALUE}})
write_manifest(out, "a", [Path(__file__)], [art], seed=0)
print("ran a")
'''
B = '''import argparse
from pathlib import Path
from ftcbook.book.manifest import read_json, write_json, write_manifest
parser = argparse.ArgumentParser()
parser.add_argument("--out", type=Path)
out = parser.parse_args().out
value = read_json(out / "a.json", "pipelines")["value"]
art = write_json(out / "b.json", {"double": 2 * value})
write_manifest(out, "b", [Path(__file__)], [art], seed=0)
print("ran b")
'''
RULE = "data/x/b.manifest.json: data/x/a.manifest.json\n"


def rules(makefile: Path) -> dict[str, list[str]]:
    """``target: prerequisites`` lines between manifests in a Makefile."""
    pat = re.compile(r"^(data/\S+\.manifest\.json):((?:\s+data/\S+\.manifest\.json)+)\s*$")
    return {m[1]: sorted(m[2].split()) for m in map(pat.match, makefile.read_text().splitlines())
            if m}


def test_makefile_orders_the_pipelines_as_their_manifests_say():
    computed = {k: v for k, v in mf.data_dependencies(COMMITTED).items() if v}
    assert computed, "some pipeline reads another's artifact (governor_fdi_loop: runs.json)"
    assert rules(ROOT / "Makefile") == computed


@pytest.fixture()
def fake_tree(tmp_path):
    (tmp_path / "pipelines").mkdir()
    (tmp_path / "data" / "x").mkdir(parents=True)
    shutil.copy(ROOT / "Makefile", tmp_path / "Makefile")
    (tmp_path / "deps.mk").write_text(RULE)
    (tmp_path / "pipelines" / "a.py").write_text(A.format(value=1))
    (tmp_path / "pipelines" / "b.py").write_text(B)
    for name in ("environment-requirements.txt", "pyproject.toml", "stamp"):
        (tmp_path / name).write_text("")
    return tmp_path


def fresh_clone(root: Path) -> None:
    """Every file of ``root`` gets the same time."""
    for p in root.rglob("*"):
        os.utime(p, (1_700_000_000, 1_700_000_000))


def make(root: Path) -> list[str]:
    """``make pipelines`` with ``b`` listed before ``a``; the pipelines' lines of output."""
    proc = subprocess.run(
        [MAKE, "-f", "Makefile", "-f", "deps.mk", "pipelines",
         "MANIFESTS=data/x/b.manifest.json data/x/a.manifest.json", "UNVERIFIED_MANIFESTS=",
         "BENCH_MANIFESTS=", f"PY={sys.executable}", "STAMP=stamp"],
        cwd=root, capture_output=True, text=True, timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT / "lib")})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return [line for line in proc.stdout.splitlines() if line.startswith("ran ")]


@pytest.mark.skipif(MAKE is None, reason="needs GNU make")
def test_make_reruns_what_is_stale_in_order(fake_tree):
    root = fake_tree
    assert make(root) == ["ran a", "ran b"]               # b is listed first, runs after a
    fresh_clone(root)
    assert make(root) == []                               # nothing changed
    (root / "data/x/b.json").unlink()
    assert make(root) == ["ran b"]                        # a deleted artifact is rebuilt
    (root / "data/x/a.json").write_text('{"value": 5}\n')
    fresh_clone(root)
    assert make(root) == ["ran a"]                        # an edited one too; b read the same
    (root / "pipelines/a.py").write_text(A.format(value=2))
    fresh_clone(root)
    assert make(root) == ["ran a", "ran b"]               # b read a new a.json
    assert (root / "data/x/b.json").read_text() == '{\n "double": 4\n}\n'
    fresh_clone(root)
    assert make(root) == []
    deps = subprocess.run([sys.executable, "-m", "ftcbook.book.manifest", "deps",
                           "data/x/a.manifest.json", "data/x/b.manifest.json"], cwd=root,
                          capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT / "lib")})
    assert deps.stdout.replace(str(root.resolve()) + "/", "") == RULE
