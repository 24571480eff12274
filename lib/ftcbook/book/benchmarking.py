"""Timing helpers shared by the benchmark pipelines (``make bench``).

Benchmarks time our code and its peers in the same run and report ratios; the functions here take
the best of several interleaved rounds, with the garbage collector off, and describe the machine.
"""

from __future__ import annotations

import gc
import os
import platform
import time
from collections.abc import Callable

import numpy as np


def best_times(fns: dict[str, Callable[[], object]], repeats: int,
               progress) -> dict[str, float]:
    """Shortest wall-clock time (s) of each function over ``repeats`` rounds, garbage collector off.

    The functions take turns within each round, so that a change in the machine's load (other
    processes) affects all of them alike rather than whichever ran at that moment.
    """
    for fn in fns.values():
        fn()  # warm caches and lazy initialisation
    best = dict.fromkeys(fns, np.inf)
    enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeats):
            for key, fn in fns.items():
                t0 = time.perf_counter()
                fn()
                best[key] = min(best[key], time.perf_counter() - t0)
            progress.update()
    finally:
        if enabled:
            gc.enable()
    return best


def machine_info() -> dict:
    """Processor, core count and, if threadpoolctl is importable, the BLAS in use."""
    info = {"processor": platform.processor(), "machine": platform.machine(),
            "platform": platform.platform(), "cpu_count": os.cpu_count()}
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return info
    info["blas"] = [{k: d.get(k) for k in ("internal_api", "version", "num_threads")}
                    for d in threadpool_info()]
    return info
