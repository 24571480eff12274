"""Benchmark: how long the whole book takes to execute and render, and its peak memory.

Runs ``python -m ftcbook.book.build`` into a temporary folder for every chapter but the performance
appendix that reports it (the pipelines' data are read, not recomputed: this is ``make book``
from a warm venv with fresh data) and records the wall-clock
time, the time of each chapter (from the builder's log), and the peak resident memory of the
largest process (the builder or one chapter's kernel: ``ru_maxrss`` of the waited-for children).

    python pipelines/bench_book.py --out data/book
"""

from __future__ import annotations

import argparse
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ftcbook.book.benchmarking import machine_info
from ftcbook.book.build import chapters
from ftcbook.book.manifest import library_sources, write_json, write_manifest

ROOT = Path(__file__).resolve().parents[1]
SELF = {"90_performance"}
"""The appendix that prints this benchmark (it cannot time its own build)."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "data" / "book")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        stems = [c.stem for c in chapters() if c.stem not in SELF]
        proc = subprocess.run([sys.executable, "-m", "ftcbook.book.build", "--out", tmp, *stems],
                              cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"the book did not build (exit {proc.returncode}):\n{proc.stderr}")
    peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss   # KiB on Linux
    per_chapter = {m.group(1): float(m.group(2)) for m in
                   re.finditer(r"rendered (\S+)\.html in (\d+) s", proc.stdout)}
    result = {"wall_seconds": wall, "chapter_seconds": per_chapter, "left_out": sorted(SELF),
              "peak_rss_mib": peak_kib / 1024, "machine": machine_info(),
              "what": "python -m ftcbook.book.build into a temporary folder: every chapter "
                      "executed and rendered, data read from data/ (pipelines not re-run)"}
    art = write_json(args.out / "bench_book.json", result)
    inputs = [Path(__file__), *sorted((ROOT / "chapters").glob("[0-9][0-9]_*.py")),
              *library_sources()]
    write_manifest(args.out, "bench_book", inputs=inputs, artifacts=[], seed=None, timing=[art])
    print(f"book built in {wall:.0f} s, peak memory {peak_kib / 1024:.0f} MiB; {per_chapter}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
