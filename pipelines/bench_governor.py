"""Pipeline: is the governor real-time? One turn of the exact fast-sample governor within its
slow period (governor paper, Sec. 3-4).

The slow period of the example is ``N Delta = 0.2 s`` (``N = 2`` fast samples of 0.1 s, the
sample time that the example's ``A = [[1, 0.1], [0, 1]]`` implies). Two receding runs of the
dual route with exact fast-sample exclusion (:data:`ftcbook.governor.config.EXACT`) over the
turn of ``pipelines/governor_run.py`` (200 slow steps), interleaved on the same machine:

* ``unlimited``: no time budget (the run of ``governor_run``'s ``dual_exact``);
* ``budget``: ``time_budget = 0.2 s`` per step; IPOPT gets what is left as ``max_wall_time``, and
  a step whose budget is spent before an exact plan is found applies the shifted previous plan
  (planned under the same exclusion, so still certified).

Recorded per run: solve time median / p99 / worst, how many steps met the period, the
fallbacks, the certified steps and the total cost (22a), and for the
five slowest steps where the time went (segment QPs, NLP build, IPOPT). Wall-clock numbers are
not reproducible: the output is a timing artifact (``make bench``; not compared by ``make
verify``).

    python pipelines/bench_governor.py --out data/governor
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from ftcbook.book.benchmarking import machine_info
from ftcbook.book.manifest import library_sources, write_json, write_manifest
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.governor.config import EXACT
from ftcbook.governor.runs import run_governor

STEPS_PER_TURN = 200
PERIOD = ex.N_SLOW * 0.1
"""Slow period (s): ``N`` fast samples of the 0.1 s implied by the example's ``A``."""


def run_summary(run) -> dict:
    """Times, budget, fallbacks, certificate and cost of one receding run."""
    recs = run.records
    t = np.array([r.solve_time for r in recs])
    slow = np.argsort(t)[::-1][:5]
    return {
        "steps": len(recs),
        "median_s": float(np.median(t)), "p99_s": float(np.percentile(t, 99)),
        "max_s": float(t.max()),
        "within_period": int((t <= PERIOD).sum()),
        "statuses": {s: sum(r.status == s for r in recs) for s in sorted({r.status for r in recs})},
        "certified_steps": sum(r.certified for r in recs),
        "total_cost": float(np.nansum([r.cost for r in recs])),
        "slowest": [{"step": int(k), "time_s": float(t[k]), "phases": dict(recs[k].phases),
                     "detail": recs[k].detail} for k in slow],
    }


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("data/governor"))
    ap.add_argument("--steps", type=int, default=STEPS_PER_TURN)
    args = ap.parse_args(argv)
    if args.steps < 1:
        raise ValueError(f"--steps must be >= 1; got {args.steps}")
    design = paper_design()
    configs = {"unlimited": EXACT, "budget": dataclasses.replace(EXACT, time_budget=PERIOD)}
    out = {"period_s": PERIOD, "machine": machine_info(), "runs": {}}
    for name, cfg in configs.items():
        run = run_governor("dual", args.steps, design, cfg, STEPS_PER_TURN, progress=True)
        out["runs"][name] = run_summary(run)
        s = out["runs"][name]
        print(f"{name}: median {1e3 * s['median_s']:.1f} ms, p99 {1e3 * s['p99_s']:.1f} ms, "
              f"worst {1e3 * s['max_s']:.0f} ms; within {PERIOD} s: {s['within_period']}/"
              f"{s['steps']}; certified {s['certified_steps']}; cost {s['total_cost']:.2f}; "
              f"{s['statuses']}")
    args.out.mkdir(parents=True, exist_ok=True)
    tim = write_json(args.out / "bench_governor.json", out)
    inputs = [Path(__file__).resolve(), *library_sources()]
    return write_manifest(args.out, "bench_governor", inputs=inputs, artifacts=[], seed=None,
                          timing=[tim])


if __name__ == "__main__":
    print(main())
