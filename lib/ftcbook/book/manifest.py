"""Artifacts of the pipelines and their manifests (inputs, versions, seed, hashes).

A pipeline writes its results under ``data/<chapter>/`` with :func:`write_json` and ends with
:func:`write_manifest`, which records the SHA-256 of every input, every artifact and every timing
artifact, the versions of the packages that shaped the numbers, and the seed. The inputs are
computed, not listed: the files given (the pipeline's script), every ``ftcbook`` module they
import directly or not (the static import graph, :func:`ftcbook.book.imports.imported_sources`),
and every artifact the process read with :func:`read_json`.

:func:`stale_inputs` (``python -m ftcbook.book.manifest stale M``, asked by ``make pipelines``)
says why a pipeline must run again: an input changed, the import graph reaches a file the
manifest does not name, the package versions changed, or an artifact is missing or differs from
its recorded hash. :func:`read_json` refuses an artifact that does not match the manifest that
lists it. ``make verify`` re-runs the pipelines into a temporary folder and calls :func:`compare`
(``python -m ftcbook.book.manifest compare COMMITTED NEW``); timing artifacts are checked
against their manifest but never compared between runs (wall-clock times are not reproducible).
"""

from __future__ import annotations

import functools
import hashlib
import json
import platform
import sys
from collections.abc import Iterable
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from ftcbook.book.imports import imported_sources

ROOT = Path(__file__).resolve().parents[3]
PACKAGES = ("drake", "pin", "numpy", "scipy", "cvxpy", "casadi", "control", "clarabel", "highspy",
            "pyscipopt")
SIGNIFICANT_DIGITS = 10
"""Floats are stored to this many significant digits, so last-bit noise does not change hashes."""
SUFFIX = ".manifest.json"
_READS: dict[Path, str] = {}
"""Artifacts read by :func:`read_json` in this process, with the SHA-256 of the bytes read."""


class ManifestMismatch(RuntimeError):
    """A re-run pipeline produced artifacts that differ from the committed manifest."""


class ArtifactMismatch(RuntimeError):
    """An artifact is not the one its manifest records (edited, stale, or listed by none)."""


def _plain(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        if not np.isfinite(x):
            return str(x)
        return float(f"{x:.{SIGNIFICANT_DIGITS}g}")
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as canonical JSON (sorted keys, rounded floats); return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_plain(obj), indent=1, sort_keys=True) + "\n")
    return path


def sha256(path: str | Path) -> str:
    """SHA-256 hex digest of a file."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def listing_manifests(path: str | Path) -> dict[Path, str]:
    """The manifests in the folder of ``path`` that list it (as an artifact or a timing
    artifact), with the SHA-256 each records."""
    path = Path(path)
    out = {}
    for m in sorted(path.parent.glob("*" + SUFFIX)):
        try:
            man = json.loads(m.read_text())
            recorded = {**man.get("artifacts", {}), **man.get("timing", {})}
        except (ValueError, AttributeError, TypeError):
            continue
        if path.name in recorded:
            out[m] = recorded[path.name]
    return out


def read_json(path: str | Path, make_target: str) -> Any:
    """Read an artifact checked against the manifest that lists it.

    The artifact's SHA-256 must be the one recorded by the manifests of its folder that list it
    (a manifest itself is read unchecked). The path and hash read are remembered, so that a
    pipeline's :func:`write_manifest` records the artifacts it read as inputs.

    Raises
    ------
    FileNotFoundError
        If the file is missing; the message names ``make <make_target>``.
    ArtifactMismatch
        If no manifest of its folder lists it, or its hash differs from a manifest's.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: run `make {make_target}` to compute it")
    data = path.read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    if not path.name.endswith(SUFFIX):
        listed = listing_manifests(path)
        if not listed:
            raise ArtifactMismatch(f"{path} is listed by no manifest in {path.parent}: run "
                                   f"`make {make_target}` to compute it")
        for m, want in listed.items():
            if want != digest:
                raise ArtifactMismatch(
                    f"{path} does not match {m.name} (SHA-256 {digest[:12]}, recorded "
                    f"{want[:12]}): it was edited or is stale; run `make {make_target}` to "
                    "compute it again")
    _READS[path.resolve()] = digest
    return json.loads(data)


def record_input(path: str | Path) -> Path:
    """Remember a data file that is not an artifact (e.g. a transcribed collection) as read now,
    with its SHA-256, so that :func:`write_manifest` records it among the inputs; returns the
    path, for the reader.

    Raises
    ------
    FileNotFoundError
        If the file is missing.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} is not a file")
    _READS[path.resolve()] = sha256(path)
    return path


def recorded_reads() -> dict[Path, str]:
    """The artifacts :func:`read_json` read in this process and their SHA-256 (a copy)."""
    return dict(_READS)


def clear_reads() -> None:
    """Forget the artifacts read so far (for a process that writes several manifests)."""
    _READS.clear()


@functools.cache
def _versions() -> tuple[tuple[str, str], ...]:
    out = [("python", platform.python_version())]
    for name in PACKAGES:
        try:
            out.append((name, metadata.version(name)))
        except metadata.PackageNotFoundError:
            continue
    return tuple(out)


def versions() -> dict[str, str]:
    """Versions of Python and of the packages that shape the numbers (read once a process)."""
    return dict(_versions())


def library_sources() -> list[Path]:
    """Source files of every ``ftcbook`` module loaded in this process, sorted.

    :func:`write_manifest` computes a pipeline's library inputs from the static import graph;
    this is what the process actually loaded, which that graph must cover (tested).
    """
    files = {Path(m.__file__).resolve() for name, m in list(sys.modules.items())
             if (name == "ftcbook" or name.startswith("ftcbook.")) and getattr(m, "__file__", None)}
    return sorted(files)


def _rel(p: str | Path, root: Path) -> str:
    """Name of an input in a manifest: relative to the tree's root, else absolute."""
    p = Path(p).resolve()
    try:
        return str(p.relative_to(root.resolve()))
    except ValueError:
        return str(p)


def computed_inputs(inputs: Iterable[str | Path], root: Path | None = None,
                    exclude: Iterable[str | Path] = ()) -> dict[str, str]:
    """Name -> SHA-256 of a run's inputs: ``inputs``, every ``ftcbook`` module the Python files
    among them import (static graph), and the artifacts read with :func:`read_json` (with the
    hash read), apart from ``exclude`` (the run's own outputs)."""
    root = ROOT if root is None else Path(root)
    inputs = [Path(p) for p in inputs]
    for p in inputs:
        if not p.is_file():
            raise FileNotFoundError(f"inputs: {p} is not a file")
    skip = {Path(p).resolve() for p in exclude}
    files = {p.resolve(): None for p in inputs}
    files.update(dict.fromkeys(imported_sources([p for p in inputs if p.suffix == ".py"],
                                                lib=root / "lib")))
    files.update(_READS)
    return {_rel(p, root): digest or sha256(p)
            for p, digest in sorted(files.items(), key=lambda kv: kv[0]) if p not in skip}


def write_manifest(out_dir: str | Path, pipeline: str, inputs: list[str | Path],
                   artifacts: list[Path], seed: int | None,
                   timing: Iterable[Path] = (), root: Path | None = None) -> Path:
    """Write ``<out_dir>/<pipeline>.manifest.json`` describing one pipeline run.

    ``inputs`` are the files given (the pipeline's script at least), to which
    :func:`computed_inputs` adds the library modules they import and the artifacts the process
    read; all are hashed. ``artifacts`` are deterministic outputs (hashed and compared by
    ``make verify``), ``timing`` outputs whose hashes are recorded and checked, never compared.
    ``root`` is the tree's root (default: this checkout), against which inputs are named.
    """
    out_dir = Path(out_dir)
    artifacts, timing = [Path(p) for p in artifacts], [Path(p) for p in timing]
    manifest = {
        "pipeline": pipeline,
        "seed": seed,
        "versions": versions(),
        "platform": f"{platform.system()} {platform.machine()}",
        "inputs": computed_inputs(inputs, root, exclude=[*artifacts, *timing]),
        "artifacts": {p.name: sha256(p) for p in artifacts},
        "timing": {p.name: sha256(p) for p in timing},
    }
    return write_json(out_dir / f"{pipeline}{SUFFIX}", manifest)


def compare(committed: str | Path, rerun: str | Path) -> list[str]:
    """Differences between two manifests of the same pipeline (empty when they agree)."""
    a = json.loads(Path(committed).read_text())
    b = json.loads(Path(rerun).read_text())
    problems = []
    for key in ("pipeline", "seed"):
        if a.get(key) != b.get(key):
            problems.append(f"{key}: committed {a.get(key)!r}, re-run {b.get(key)!r}")
    for name, digest in a["artifacts"].items():
        other = b["artifacts"].get(name)
        if other is None:
            problems.append(f"artifact {name} was not produced by the re-run")
        elif other != digest:
            problems.append(f"artifact {name} differs "
                            f"(committed {digest[:12]}, re-run {other[:12]})")
    for name in sorted(set(b["artifacts"]) - set(a["artifacts"])):
        problems.append(f"artifact {name} is new in the re-run")
    if a.get("versions") != b.get("versions"):
        problems.append(f"package versions differ: {a.get('versions')} vs {b.get('versions')}")
    return problems


def _input_reasons(recorded: dict[str, str], root: Path) -> list[str]:
    """Inputs changed or missing, and files the import graph now reaches but the manifest lacks."""
    reasons, present = [], []
    for name, digest in recorded.items():
        p = root / name
        if not p.is_file():
            reasons.append(f"input {name} is missing")
            continue
        if sha256(p) != digest:
            reasons.append(f"input {name} changed")
        if p.suffix == ".py":
            present.append(p)
    reached = imported_sources(present, lib=root / "lib") if present else []
    top = root.resolve()
    for p in reached:
        name = str(p.relative_to(top)) if p.is_relative_to(top) else str(p)
        if name not in recorded:
            reasons.append(f"input {name} is new (imported, not in the manifest)")
    return reasons


def _artifact_reasons(recorded: dict, folder: Path) -> list[str]:
    """Artifacts and timing artifacts missing from ``folder`` or different from their hash."""
    reasons = []
    for kind in ("artifacts", "timing"):
        for name, digest in recorded.get(kind, {}).items():
            p = folder / name
            what = "artifact" if kind == "artifacts" else "timing artifact"
            if not p.is_file():
                reasons.append(f"{what} {name} is missing")
            elif sha256(p) != digest:
                reasons.append(f"{what} {name} differs from its manifest (edited or stale)")
    return reasons


def stale_inputs(manifest: str | Path, root: Path | None = None) -> list[str]:
    """Why the pipeline of ``manifest`` must run again (empty when nothing changed).

    Compares the recorded hashes of its inputs and the package versions with the current ones,
    re-computes the import graph of its Python inputs (a file it reaches that the manifest does
    not name makes it stale), and checks that every artifact and timing artifact next to the
    manifest still has its recorded hash. File times play no part, so a fresh clone re-runs only
    what really changed. ``root`` is the tree's root (default: this checkout).
    """
    path = Path(manifest)
    if not path.exists():
        return [f"{path} does not exist"]
    root = ROOT if root is None else Path(root)
    recorded = json.loads(path.read_text())
    reasons = _input_reasons(recorded.get("inputs", {}), root)
    if recorded.get("versions") != versions():
        reasons.append("package versions changed")
    return reasons + _artifact_reasons(recorded, path.parent)


def data_dependencies(manifests: Iterable[str | Path],
                      root: Path | None = None) -> dict[str, list[str]]:
    """For each manifest, the manifests (among ``manifests``) whose artifacts it reads.

    Keys and values are paths relative to ``root``; a pipeline must run after those it depends
    on (``make`` keeps the order with one rule per edge, which ``tests/book`` checks).
    """
    root = ROOT if root is None else Path(root)
    paths = [Path(m) for m in manifests]
    owner = {}
    for m in paths:
        man = json.loads(m.read_text())
        for name in (*man.get("artifacts", {}), *man.get("timing", {})):
            owner[_rel(m.parent / name, root)] = _rel(m, root)
    deps = {}
    for m in paths:
        inputs = json.loads(m.read_text()).get("inputs", {})
        deps[_rel(m, root)] = sorted({owner[n] for n in inputs if n in owner} - {_rel(m, root)})
    return deps


USAGE = """usage:
  python -m ftcbook.book.manifest compare COMMITTED.manifest.json RERUN.manifest.json
  python -m ftcbook.book.manifest stale MANIFEST.json   (exit 0 if the pipeline must re-run)
  python -m ftcbook.book.manifest deps MANIFEST.json...  (make rules: who reads whose artifacts)"""


def main(argv: list[str] | None = None) -> int:
    """Command line: ``compare`` two manifests (exit 1 on differences), test ``stale``, or print
    the ``deps`` between pipelines as ``make`` rules."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) == 2 and args[0] == "stale":
        reasons = stale_inputs(args[1])
        for r in reasons:
            print(f"{args[1]}: {r}")
        return 0 if reasons else 1
    if len(args) >= 2 and args[0] == "deps":
        for m, before in data_dependencies(args[1:]).items():
            if before:
                print(f"{m}: {' '.join(before)}")
        return 0
    if len(args) != 3 or args[0] != "compare":
        print(USAGE)
        return 2
    args = args[1:]
    problems = compare(*args)
    for p in problems:
        print(f"{args[0]}: {p}")
    if not problems:
        print(f"{args[0]}: re-run matches")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
