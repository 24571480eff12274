"""`make verify`, proven on the quicker deterministic pipelines: a clean re-run into an empty
folder gives artifacts byte-identical to the committed ones (their manifests' SHA-256).

Two questions, two tests: whether the committed data are up to date with their inputs
(`make pipelines` would re-run nothing), and whether a re-run reproduces the committed
artifacts. The second does not stop at the first: a changed input module whose results are
unchanged passes it, and a changed result fails it however the inputs look, so it judges the
behaviour of the modules that are inputs (the input hashes only say that they were edited).

The long pipelines (the governor's full turn, the workspace grids) are compared by `make verify`
itself; the SCIP baselines are not deterministic (a wall-clock time limit) and are not compared.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ftcbook.book.campaign import ENV_STORE
from ftcbook.book.manifest import compare, stale_inputs

ROOT = Path(__file__).resolve().parents[1]
QUICK = {"ncs_detection": "ncs", "replanning_study": "replanning", "fdi_campaign": "fdi",
         "governor_fdi_loop": "governor"}


def committed(name: str) -> Path:
    return ROOT / "data" / QUICK[name] / f"{name}.manifest.json"


@pytest.mark.parametrize("name", sorted(QUICK))
def test_committed_data_are_up_to_date(name):
    stale = stale_inputs(committed(name))
    assert not stale, f"{name}'s committed data are out of date ({stale}): run `make pipelines`"


@pytest.mark.timeout(900)
@pytest.mark.parametrize("name", sorted(QUICK))
def test_clean_rerun_reproduces_the_committed_artifacts(name, tmp_path):
    out = tmp_path / name
    if name == "governor_fdi_loop":   # reads the governed references of governor_run
        extra = ["--runs", str(ROOT / "data" / "governor" / "runs.json")]
    else:
        extra = []
    script = ROOT / "pipelines" / f"{name}.py"
    env = {**os.environ, ENV_STORE: str(tmp_path / "store")}   # campaigns start from nothing
    proc = subprocess.run([sys.executable, str(script), "--out", str(out), *extra], cwd=ROOT,
                          capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    differences = compare(committed(name), out / f"{name}.manifest.json")
    assert differences == [], (f"{name}: the re-run differs from the committed artifacts; inputs "
                               f"changed since they were written: {stale_inputs(committed(name))}")
