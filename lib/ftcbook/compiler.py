"""The system C compiler, and shared objects compiled once and cached by a hash of their source.

Used by the compiled routes of the book: the arm's dynamics (:mod:`ftcbook.arm.compiled_dynamics`),
the receding windows of re-planning (:mod:`ftcbook.replanning.nlp`) and the search of
Algorithm 1 for invariant sets (:mod:`ftcbook.sets.compiled_search`). Objects are kept under
``build/c/`` of the repository (or ``$FTCBOOK_C_CACHE``), named by a hash of source, compiler
and flags, so a source is compiled once per machine.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CFLAGS = ("-O3", "-march=native", "-shared", "-fPIC", "-fno-semantic-interposition",
          "-ffp-contract=off")
"""Flags of a compilation (part of the cache key). ``-fno-semantic-interposition`` lets the
compiler inline a library's functions into its loops (``-fPIC`` alone forbids it);
``-ffp-contract=off`` keeps every product and sum rounded as written (no fused multiply-add), so
that results do not depend on what was inlined where, and rounding bounds written for the
expressions as they stand hold for the code."""


def compiler() -> str | None:
    """The C compiler to use: ``$CC`` if set and found, else ``gcc`` or ``cc`` on the path."""
    cc = os.environ.get("CC")
    if cc:
        return shutil.which(cc)
    return shutil.which("gcc") or shutil.which("cc")


def cache_dir() -> Path:
    """Where compiled objects are kept: ``$FTCBOOK_C_CACHE``, else ``build/c`` of the repository
    (ignored by git)."""
    return Path(os.environ.get("FTCBOOK_C_CACHE", ROOT / "build" / "c"))


def build(source: str, cc: str, flags: tuple[str, ...] = CFLAGS, suffix: str = ".c") -> Path:
    """Compile ``source`` into a shared object named by a hash of source, compiler and flags, once.

    Written to a temporary name and renamed, so concurrent builds cannot load a partial file.

    Raises
    ------
    RuntimeError
        If the compiler fails (its message is included).
    """
    key = hashlib.sha256("\0".join([source, Path(cc).name, *flags]).encode()).hexdigest()[:20]
    out_dir = cache_dir()
    target = out_dir / f"lib_{key}.so"
    if target.exists():
        return target
    out_dir.mkdir(parents=True, exist_ok=True)
    src = out_dir / f"src_{key}{suffix}"
    src.write_text(source)
    tmp = out_dir / f"lib_{key}.{os.getpid()}.tmp"
    proc = subprocess.run([cc, *flags, str(src), "-o", str(tmp), "-lm"], capture_output=True,
                          text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling {src} with {cc} failed:\n{proc.stderr[-2000:]}")
    os.replace(tmp, target)
    return target
