"""Artifacts and manifests: canonical JSON, comparison, staleness."""

import json
from pathlib import Path

import numpy as np
import pytest

from ftcbook.book import manifest
from ftcbook.book.imports import imported_sources


def test_roundtrip_and_compare(tmp_path):
    src = tmp_path / "input.txt"
    src.write_text("x")
    art = manifest.write_json(tmp_path / "a" / "result.json", {"v": np.arange(3) / 3.0,
                                                              "ok": np.True_})
    assert json.loads(art.read_text())["v"][1] == pytest.approx(1 / 3, rel=1e-9)
    m1 = manifest.write_manifest(tmp_path / "a", "demo", [src], [art], seed=1)
    m2 = manifest.write_manifest(tmp_path / "a", "demo", [src], [art], seed=1)
    assert manifest.compare(m1, m2) == []
    manifest.write_json(art, {"v": [0.0, 0.5, 1.0]})
    m3 = manifest.write_manifest(tmp_path / "b", "demo", [src], [art], seed=1)
    assert any("differs" in p for p in manifest.compare(m1, m3))


def test_last_bit_noise_does_not_change_the_hash(tmp_path):
    a = manifest.write_json(tmp_path / "a.json", {"x": 0.1 + 0.2})
    b = manifest.write_json(tmp_path / "b.json", {"x": 0.3})
    assert manifest.sha256(a) == manifest.sha256(b)


def test_missing_artifact_names_its_make_target(tmp_path):
    with pytest.raises(FileNotFoundError, match="make pipelines"):
        manifest.read_json(tmp_path / "nothing.json", "pipelines")


def test_stale_when_missing():
    assert manifest.stale_inputs("/nonexistent/x.manifest.json")


ROOT = Path(__file__).resolve().parents[2]
COMMITTED = sorted(ROOT.glob("data/*/*.manifest.json"))


@pytest.fixture()
def no_reads():
    manifest.clear_reads()
    yield
    manifest.clear_reads()


def test_inputs_are_computed_from_the_script_and_the_artifacts_read(tmp_path, no_reads):
    """The script given, the library modules it imports (not those merely loaded here), and the
    artifacts read with read_json; the run's own artifacts are not inputs."""
    script = tmp_path / "pipe.py"
    script.write_text("def f():\n    from ftcbook.sets import zonotope\n")
    up = manifest.write_json(tmp_path / "up" / "up.json", {"x": 1})
    manifest.write_manifest(tmp_path / "up", "up", [script], [up], seed=None)
    assert manifest.read_json(up, "pipelines") == {"x": 1}
    out = tmp_path / "out"
    art = manifest.write_json(out / "r.json", {"y": 2})
    manifest.read_json(manifest.write_manifest(out, "pre", [script], [art], seed=None), "x")
    manifest.read_json(art, "pipelines")                    # reads its own earlier artifact
    inputs = json.loads(manifest.write_manifest(out, "demo", [script], [art], seed=3)
                        .read_text())["inputs"]
    lib = {k for k in inputs if k.startswith("lib/")}
    assert {"lib/ftcbook/__init__.py", "lib/ftcbook/sets/__init__.py",
            "lib/ftcbook/sets/zonotope.py"} <= lib
    assert lib == {str(p.relative_to(ROOT)) for p in imported_sources(script)[1:]}
    assert "lib/ftcbook/book/manifest.py" not in lib         # loaded here, not imported
    assert inputs[str(up.resolve())] == manifest.sha256(up)
    assert str(script.resolve()) in inputs and str(art.resolve()) not in inputs
    assert manifest.stale_inputs(out / "demo.manifest.json") == []
    manifest.write_json(up, {"x": 2})
    assert manifest.stale_inputs(out / "demo.manifest.json") == [f"input {up.resolve()} changed"]


def test_recorded_data_file_is_an_input_and_makes_the_manifest_stale(tmp_path, no_reads):
    script = tmp_path / "pipe.py"
    script.write_text("x = 1\n")
    data = tmp_path / "collection.json"
    data.write_text('{"problems": []}')
    assert manifest.record_input(data) == data
    out = tmp_path / "out"
    art = manifest.write_json(out / "r.json", {"y": 2})
    m = manifest.write_manifest(out, "demo", [script], [art], seed=None)
    assert json.loads(m.read_text())["inputs"][str(data.resolve())] == manifest.sha256(data)
    assert manifest.stale_inputs(m) == []
    data.write_text('{"problems": [1]}')
    assert manifest.stale_inputs(m) == [f"input {data.resolve()} changed"]
    with pytest.raises(FileNotFoundError):
        manifest.record_input(tmp_path / "missing.json")


def test_read_json_checks_the_listing_manifest(tmp_path, no_reads):
    src = tmp_path / "s.py"
    src.write_text("")
    art = manifest.write_json(tmp_path / "r.json", [1])
    m = manifest.write_manifest(tmp_path, "p", [src], [], seed=None, timing=[art])
    assert manifest.read_json(art, "bench") == [1]
    assert manifest.read_json(m, "bench")["timing"] == {"r.json": manifest.sha256(art)}
    manifest.write_json(art, [2])
    with pytest.raises(manifest.ArtifactMismatch, match=r"p\.manifest\.json.*`make bench`"):
        manifest.read_json(art, "bench")
    assert manifest.stale_inputs(m) == ["timing artifact r.json differs from its manifest "
                                        "(edited or stale)"]


def test_inputs_must_exist(tmp_path):
    with pytest.raises(FileNotFoundError, match="inputs"):
        manifest.write_manifest(tmp_path, "p", [tmp_path / "none.py"], [], seed=None)


@pytest.mark.parametrize("path", COMMITTED, ids=[p.name for p in COMMITTED])
def test_the_committed_manifests_can_be_checked(path, capsys):
    """Manifests written before inputs were computed still load: stale_inputs answers with
    reasons (strings) and the command line with 0 (stale) or 1 (up to date)."""
    reasons = manifest.stale_inputs(path)
    assert all(isinstance(r, str) for r in reasons)
    assert manifest.main(["stale", str(path)]) == (0 if reasons else 1)
    assert len(capsys.readouterr().out.splitlines()) == len(reasons)
