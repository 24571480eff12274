"""Every pipeline of data/ is stale exactly when something it depends on changes.

A copy of the tree (library, pipelines, chapters) gets, for every committed manifest, stand-in
artifacts of the same names and a manifest written by ``write_manifest`` from the pipeline's
script alone (and the artifacts it reads, read with ``read_json``), as the pipeline writes it.
Then every library module is edited in turn: the pipelines whose static import graph reaches it
become stale, the others do not; and every artifact is deleted or edited: its pipeline becomes
stale and ``read_json`` refuses it. Nothing runs a pipeline.
"""

import contextlib
import json
import shutil
from pathlib import Path

import pytest

from ftcbook.book import manifest as mf
from ftcbook.book.imports import imported_sources

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = sorted(ROOT.glob("data/*/*.manifest.json"))
IDS = [p.name.removesuffix(mf.SUFFIX) for p in COMMITTED]


def scripts_of(man: dict) -> list[str]:
    """The Python inputs a pipeline passes itself (its script, chapters): not the library."""
    return [n for n in man["inputs"] if n.endswith(".py") and not n.startswith("lib/")
            and (ROOT / n).exists()]


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    """The copied tree and, per pipeline, its manifest in the copy."""
    root = tmp_path_factory.mktemp("tree")
    shutil.copytree(ROOT / "lib" / "ftcbook", root / "lib" / "ftcbook",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for folder in ("pipelines", "chapters"):
        (root / folder).mkdir()
        for p in (ROOT / folder).glob("*.py"):
            shutil.copy2(p, root / folder / p.name)
    committed = {p: json.loads(p.read_text()) for p in COMMITTED}
    owners = mf.data_dependencies(COMMITTED)
    done: dict[str, Path] = {}
    while len(done) < len(committed):
        for path, man in committed.items():
            key = str(path.relative_to(ROOT))
            if key in done or any(d not in done for d in owners[key]):
                continue
            folder = root / path.parent.relative_to(ROOT)
            arts = [mf.write_json(folder / n, {"stand-in for": n}) for n in man["artifacts"]]
            timing = [mf.write_json(folder / n, {"timing": n}) for n in man["timing"]]
            mf.clear_reads()
            for name in man["inputs"]:
                if name.endswith(".py") or not (ROOT / name).exists():
                    continue
                if mf.listing_manifests(ROOT / name):
                    mf.read_json(root / name, "pipelines")      # the artifacts it reads
                else:                                           # a data file (record_input)
                    (root / name).parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(ROOT / name, root / name)
                    mf.record_input(root / name)
            done[key] = mf.write_manifest(folder, man["pipeline"],
                                          [root / n for n in scripts_of(man)], arts,
                                          seed=man["seed"], timing=timing, root=root)
            mf.clear_reads()
    return root, {p.name.removesuffix(mf.SUFFIX): done[str(p.relative_to(ROOT))]
                  for p in COMMITTED}


@contextlib.contextmanager
def edited(path: Path, extra: bytes = b"\n# edited\n"):
    """``path`` with ``extra`` appended, restored afterwards."""
    old = path.read_bytes()
    path.write_bytes(old + extra)
    try:
        yield path
    finally:
        path.write_bytes(old)


def closure(root: Path, name: str, manifests: dict) -> set[Path]:
    man = json.loads(manifests[name].read_text())
    scripts = [root / n for n in scripts_of(man)]
    return set(imported_sources(scripts, lib=root / "lib"))


def test_every_pipeline_has_a_manifest_in_the_copy(tree):
    root, manifests = tree
    assert sorted(manifests) == sorted(IDS) and len(IDS) >= 11
    for name, m in manifests.items():
        assert mf.stale_inputs(m, root=root) == [], name


@pytest.mark.parametrize("name", IDS)
def test_an_edit_of_an_imported_module_and_only_that_makes_it_stale(tree, name):
    root, manifests = tree
    m = manifests[name]
    reached = closure(root, name, manifests)
    recorded = json.loads(m.read_text())["inputs"]
    assert {str(p.relative_to(root)) for p in reached} <= set(recorded)
    modules = sorted((root / "lib" / "ftcbook").rglob("*.py"))
    imported = [p for p in modules if p.resolve() in reached]
    assert len(imported) >= 5 and root / "lib/ftcbook/book/manifest.py" in imported
    for p in imported:
        rel = str(p.relative_to(root))
        with edited(p):
            why = mf.stale_inputs(m, root=root)
        assert why == [f"input {rel} changed"], (rel, why)
    others = [p for p in modules if p not in imported]
    assert others
    with contextlib.ExitStack() as stack:   # all the others at once: none makes it stale
        for p in others:
            stack.enter_context(edited(p))
        assert mf.stale_inputs(m, root=root) == []
    for script in scripts_of(json.loads(m.read_text())):
        with edited(root / script):
            assert mf.stale_inputs(m, root=root) == [f"input {script} changed"]
    assert mf.stale_inputs(m, root=root) == []


@pytest.mark.parametrize("name", IDS)
def test_a_deleted_or_edited_artifact_is_stale_and_refused(tree, name):
    root, manifests = tree
    m = manifests[name]
    man = json.loads(m.read_text())
    files = [*man["artifacts"], *man["timing"]]
    assert files
    for art in files:
        p = m.parent / art
        assert mf.read_json(p, "pipelines") is not None
        with edited(p, b" "):
            assert any(art in r and "differs" in r for r in mf.stale_inputs(m, root=root))
            with pytest.raises(mf.ArtifactMismatch, match=r"make pipelines"):
                mf.read_json(p, "pipelines")
        old = p.read_bytes()
        p.unlink()
        try:
            assert any(art in r and "missing" in r for r in mf.stale_inputs(m, root=root))
            with pytest.raises(FileNotFoundError, match=r"make pipelines"):
                mf.read_json(p, "pipelines")
        finally:
            p.write_bytes(old)
        assert mf.stale_inputs(m, root=root) == []


def test_an_artifact_read_is_an_input_and_orders_the_pipelines(tree):
    """governor_fdi_loop reads governor_run's runs.json: a new runs.json makes it stale (by
    hash: file times play no part), and the Makefile runs governor_run first."""
    root, manifests = tree
    deps = mf.data_dependencies(manifests.values(), root=root)
    edges = [(m, d) for m, ds in deps.items() for d in ds]
    assert ("data/governor/governor_fdi_loop.manifest.json",
            "data/governor/governor_run.manifest.json") in edges
    for reader, writer in edges:
        read = [n for n in json.loads((root / reader).read_text())["inputs"]
                if not n.endswith(".py")]
        assert read
        for n in read:
            with edited(root / n, b" "):
                assert f"input {n} changed" in mf.stale_inputs(root / reader, root=root)
                assert mf.stale_inputs(root / writer, root=root)
        assert mf.stale_inputs(root / reader, root=root) == []


def test_a_module_the_manifest_lacks_makes_it_stale(tree, tmp_path):
    """A manifest of the old kind (inputs listed by hand) that misses a module the graph now
    reaches is stale; so is one whose module gains an import."""
    root, manifests = tree
    m = manifests["fdi_campaign"]
    man = json.loads(m.read_text())
    lacking = dict(man, inputs={k: v for k, v in man["inputs"].items()
                                if k != "lib/ftcbook/book/manifest.py"})
    old = m.parent / "old.manifest.json"
    mf.write_json(old, lacking)
    try:
        assert mf.stale_inputs(old, root=root) == [
            "input lib/ftcbook/book/manifest.py is new (imported, not in the manifest)"]
    finally:
        old.unlink()
    module = root / "lib/ftcbook/fdi/simulation.py"
    assert "lib/ftcbook/arm/kinematics.py" not in man["inputs"]
    with edited(module, b"\nimport ftcbook.arm.kinematics  # noqa\n"):
        why = mf.stale_inputs(m, root=root)
    assert "input lib/ftcbook/fdi/simulation.py changed" in why
    assert "input lib/ftcbook/arm/kinematics.py is new (imported, not in the manifest)" in why


def test_an_unlisted_artifact_is_refused(tree):
    root, _ = tree
    stray = mf.write_json(root / "data" / "fdi" / "stray.json", {"x": 1})
    with pytest.raises(mf.ArtifactMismatch, match="no manifest.*make pipelines"):
        mf.read_json(stray, "pipelines")
    stray.unlink()
