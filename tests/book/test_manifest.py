"""Artifacts and manifests: canonical JSON, comparison, staleness."""

import json

import numpy as np
import pytest

from ftcbook.book import manifest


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
