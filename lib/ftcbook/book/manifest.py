"""Artifacts of the pipelines and their manifests (inputs, versions, seed, hashes).

A pipeline writes its results under ``data/<chapter>/`` with :func:`write_json` and ends with
:func:`write_manifest`, which records the SHA-256 of every input file and artifact, the versions of
the packages that shaped the numbers, and the seed. ``make verify`` re-runs the pipelines into a
temporary folder and calls :func:`compare` (``python -m ftcbook.book.manifest COMMITTED NEW``).
Timing artifacts (benchmarks) are recorded but not compared: wall-clock times are not reproducible.
"""

from __future__ import annotations

import hashlib
import json
import platform
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

PACKAGES = ("drake", "pin", "numpy", "scipy", "cvxpy", "casadi", "control", "clarabel", "highspy",
            "pyscipopt")
SIGNIFICANT_DIGITS = 10
"""Floats are stored to this many significant digits, so last-bit noise does not change hashes."""


class ManifestMismatch(RuntimeError):
    """A re-run pipeline produced artifacts that differ from the committed manifest."""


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


def read_json(path: str | Path, make_target: str) -> Any:
    """Read an artifact, or raise ``FileNotFoundError`` naming the ``make`` target that makes it."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: run `make {make_target}` to compute it")
    return json.loads(path.read_text())


def sha256(path: str | Path) -> str:
    """SHA-256 hex digest of a file."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def versions() -> dict[str, str]:
    """Versions of Python and of the packages that shape the numbers."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def library_sources() -> list[Path]:
    """Source files of every ``ftcbook`` module loaded in this process, sorted.

    Called by a pipeline after its imports, this is the library code its numbers can depend on,
    reached directly or through other modules, so a manifest's inputs are computed, not listed.
    """
    files = {Path(m.__file__).resolve() for name, m in list(sys.modules.items())
             if (name == "ftcbook" or name.startswith("ftcbook.")) and getattr(m, "__file__", None)}
    return sorted(files)


def write_manifest(out_dir: str | Path, pipeline: str, inputs: list[str | Path],
                   artifacts: list[Path], seed: int | None,
                   timing: list[Path] = ()) -> Path:
    """Write ``<out_dir>/<pipeline>.manifest.json`` describing one pipeline run.

    ``inputs`` are source files (hashed), ``artifacts`` deterministic outputs (hashed and
    compared by ``make verify``), ``timing`` outputs whose hashes are recorded, never compared.
    """
    out_dir = Path(out_dir)
    root = Path(__file__).resolve().parents[3]

    def rel(p: str | Path) -> str:
        p = Path(p).resolve()
        try:
            return str(p.relative_to(root))
        except ValueError:
            return p.name

    manifest = {
        "pipeline": pipeline,
        "seed": seed,
        "versions": versions(),
        "platform": f"{platform.system()} {platform.machine()}",
        "inputs": {rel(p): sha256(p) for p in inputs},
        "artifacts": {Path(p).name: sha256(p) for p in artifacts},
        "timing": {Path(p).name: sha256(p) for p in timing},
    }
    return write_json(out_dir / f"{pipeline}.manifest.json", manifest)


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


def stale_inputs(manifest: str | Path) -> list[str]:
    """Why the pipeline of ``manifest`` must run again (empty when its inputs are unchanged).

    Compares the recorded hashes of its input files and the package versions with the current
    ones, so a fresh clone (whose file times say nothing) re-runs only what really changed.
    """
    path = Path(manifest)
    if not path.exists():
        return [f"{path} does not exist"]
    recorded = json.loads(path.read_text())
    root = Path(__file__).resolve().parents[3]
    reasons = []
    for name, digest in recorded["inputs"].items():
        p = root / name
        if not p.exists() or sha256(p) != digest:
            reasons.append(f"input {name} changed")
    if recorded.get("versions") != versions():
        reasons.append("package versions changed")
    return reasons


USAGE = """usage:
  python -m ftcbook.book.manifest compare COMMITTED.manifest.json RERUN.manifest.json
  python -m ftcbook.book.manifest stale MANIFEST.json   (exit 0 if the pipeline must re-run)"""


def main(argv: list[str] | None = None) -> int:
    """Command line: ``compare`` two manifests (exit 1 on differences) or test ``stale``."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) == 2 and args[0] == "stale":
        reasons = stale_inputs(args[1])
        for r in reasons:
            print(f"{args[1]}: {r}")
        return 0 if reasons else 1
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
