"""`make verify`, proven on the quicker deterministic pipelines: a clean re-run into an empty
folder gives artifacts byte-identical to the committed ones (their manifests' SHA-256).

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


@pytest.mark.timeout(900)
@pytest.mark.parametrize("name", sorted(QUICK))
def test_clean_rerun_reproduces_the_committed_artifacts(name, tmp_path):
    committed = ROOT / "data" / QUICK[name] / f"{name}.manifest.json"
    stale = stale_inputs(committed)
    assert not stale, f"{name}'s committed data are out of date ({stale}): run `make pipelines`"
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
    assert compare(committed, out / f"{name}.manifest.json") == []
