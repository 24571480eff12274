"""Pipeline (benchmark): trials per second of the campaign runner vs the number of Dask workers.

The trial function of :mod:`pipelines.fdi_campaign` (closed loop of the set-membership FDI on the
first separated circle, every fault scenario of that campaign, ``noise='mixed'``, random initial
errors, chunks of ``CHUNK`` trials) runs ``N_TRIALS`` trials through
:class:`ftcbook.book.campaign.CampaignRunner` three ways: in process (``sync``), on a local cluster
of one process worker and on one of two. Each way runs ``REPEATS`` times on the same runner (best
time kept); the cluster's start-up is timed apart. The three must give identical results (same
seed, same chunks), which is checked. Wall-clock times on a shared machine: a timing artifact,
never compared by ``make verify``.

    python pipelines/bench_campaign.py --out data/campaign
"""

from __future__ import annotations

import os

# The workers run BLAS single-threaded (ftcbook.book.campaign); the synchronous run must too, or
# its floating-point sums are split differently and its results differ in the last bits (seen
# on an AMD EPYC). Set before numpy loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import functools  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import cloudpickle  # noqa: E402

from ftcbook.book.benchmarking import machine_info  # noqa: E402
from ftcbook.book.campaign import CampaignRunner  # noqa: E402
from ftcbook.book.manifest import library_sources, write_json, write_manifest  # noqa: E402
from ftcbook.fdi import example as ex  # noqa: E402
from ftcbook.fdi.design import paper_design  # noqa: E402
from ftcbook.fdi.recovery import fault_error_bound, recovery_steps  # noqa: E402
from ftcbook.fdi.references import circle_reference  # noqa: E402
from ftcbook.fdi.separation import separation_margins  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
import fdi_campaign as fc  # noqa: E402  (the pipeline whose trial function is timed)

cloudpickle.register_pickle_by_value(fc)  # workers cannot import the pipelines folder

SEED = 2026
N_TRIALS = 30000
CHUNK = fc.CHUNK
REPEATS = 3
WORKERS = (1, 2)
INPUTS = [Path(__file__), Path(fc.__file__), *library_sources()]


def trial_function() -> tuple[functools.partial, dict]:
    """The fdi campaign's chunk function on phase 0 of the separated circle, and its setting."""
    design = paper_design(eps=fc.EPS)
    xb, ub = circle_reference(ex.A, ex.B, fc.RADIUS, fc.STEPS_OK, fc.T_OK, phase=fc.PHASES[0])
    scen = fc.scenarios_separated()
    sep = separation_margins(design, xb, ub) > 0
    sep[:fc.TAU] = True
    rec = [recovery_steps(design, s, fault_error_bound(design, s, xb[on:end]))
           for sc in scen for s, on, end in sc if end is not None]
    dwell = int(max(rec)) + fc.TAU - 1
    fn = functools.partial(fc.trial_chunk, design=design, xbar=xb, ubar=ub, scen=scen,
                           dwell=dwell, separated=sep)
    return fn, {"reference": "separated circle, phase 0", "steps": int(ub.shape[0]),
                "scenarios": len(scen), "dwell": dwell}


def time_runner(runner: CampaignRunner, fn, label: str) -> tuple[list[float], list]:
    """Wall-clock times of ``REPEATS`` runs of the campaign, and the chunks of the last."""
    times, chunks = [], None
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        res = runner.run(f"bench-{label}", fn, N_TRIALS, seed=SEED, chunk_size=CHUNK)
        times.append(time.perf_counter() - t0)
        chunks = res.chunks
    return times, chunks


def canonical(obj) -> str:
    """Exact JSON text of the chunks' results (numpy values as lists), to compare runs."""
    return json.dumps(obj, sort_keys=True,
                      default=lambda o: o.tolist() if hasattr(o, "tolist") else repr(o))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "data" / "campaign")
    args = parser.parse_args(argv)
    t_all = time.perf_counter()
    fn, setting = trial_function()
    load_before = os.getloadavg()
    rows = []
    reference = None
    for label, workers in (("sync", None), *((f"{w}_workers", w) for w in WORKERS)):
        t0 = time.perf_counter()
        with CampaignRunner("sync" if workers is None else "local", n_workers=workers) as runner:
            startup = time.perf_counter() - t0
            if workers is not None:
                runner.client.wait_for_workers(workers, timeout=120)
                startup = time.perf_counter() - t0
            times, chunks = time_runner(runner, fn, label)
        blob = canonical(chunks)
        if reference is None:
            reference = blob
        elif blob != reference:
            raise RuntimeError(f"{label}: results differ from the synchronous run")
        best = min(times)
        rows.append({"mode": label, "workers": workers or 0, "startup_s": startup,
                     "times_s": times, "best_s": best, "trials_per_s": N_TRIALS / best})
    base = rows[0]["trials_per_s"]
    for r in rows:
        r["speedup_vs_sync"] = r["trials_per_s"] / base
    result = {"n_trials": N_TRIALS, "chunk_size": CHUNK, "repeats": REPEATS, "seed": SEED,
              "trial_function": "pipelines/fdi_campaign.py trial_chunk", **setting,
              "results_identical": True, "rows": rows, "machine": machine_info(),
              "load_average_before": list(load_before), "load_average_after":
              list(os.getloadavg()), "total_s": time.perf_counter() - t_all}
    path = write_json(args.out / "bench_campaign.json", result)
    write_manifest(args.out, "bench_campaign", inputs=INPUTS, artifacts=[], seed=SEED,
                   timing=[path])
    print(f"wrote {path} ({result['total_s']:.0f} s)")
    for r in rows:
        print(f"{r['mode']:10s} {r['trials_per_s']:7.1f} trials/s (best of {r['times_s']}), "
              f"x{r['speedup_vs_sync']:.2f} vs sync, start-up {r['startup_s']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
