"""Pipeline: is the governor real-time? One turn of the exact fast-sample governor within its
slow period (governor paper, Sec. 3-4).

The slow period of the example is ``N Delta = 0.2 s`` (``N = 2`` fast samples of 0.1 s, the
sample time that the example's ``A = [[1, 0.1], [0, 1]]`` implies). Two receding runs of the
dual route with exact fast-sample exclusion (:data:`ftcbook.governor.config.EXACT`) over the
turn of ``pipelines/governor_run.py`` (200 slow steps), one after the other on the same machine,
with the NLP solved by SNOPT (``EXACT``, the book's governor) and by IPOPT
(:data:`ftcbook.governor.config.EXACT_IPOPT`, the same program):

* ``snopt`` / ``ipopt``: no time budget (``snopt`` is the run of ``governor_run``'s
  ``dual_exact``);
* ``ipopt_budget`` / ``snopt_budget``: ``time_budget = 0.2 s`` per step; the solver gets what is
  left as its wall-clock limit (IPOPT ``max_wall_time``, SNOPT ``Time limit``), and a step whose
  budget is spent before an exact plan is found applies the next input of the last solved plan.

Recorded per run: solve time median / p99 / worst, how many steps met the period, the
fallbacks, the certified steps and the total cost (22a), and for the
five slowest steps where the time went (segment QPs, NLP build, IPOPT).

**Like for like.** Every method on the *same* step problems: the states, targets and previous
points of ``SAME_STEPS`` steps of the recorded ``dual_exact`` run (``runs.json`` of
``pipelines/governor_run.py``), each method started from the same targets (no warm plan),
interleaved step by step: point-wise, dual (facet-QP start), the exact governor, the two MPCC
routes and the big-M MILP. Per method: steps solved, median / worst wall time of the call (set-up
included) and, for the dual routes, the program build apart; median ratio to the exact governor
over the same steps. Wall-clock numbers are
not reproducible: the output is a timing artifact (``make bench``; not compared by ``make
verify``).

    python pipelines/bench_governor.py --out data/governor
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ftcbook.book.benchmarking import machine_info
from ftcbook.book.manifest import library_sources, read_json, write_json, write_manifest
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.governor.baseline_runs import solve_step
from ftcbook.governor.config import EXACT, EXACT_IPOPT
from ftcbook.governor.reference_governor import Governor
from ftcbook.governor.runs import run_governor
from ftcbook.governor.slow_model import circle_slow_reference, mapped_points
from ftcbook.governor.step import step_problem

STEPS_PER_TURN = 200
SAME_STEPS = tuple(range(1, STEPS_PER_TURN, 10)) + (49, 50, 51, 67, 68, 69)
"""Steps of the recorded run whose problems every method solves (every tenth, and the six where
the plain dual's inter-samples come closest to the obstacles)."""
SAME_METHODS = ("pointwise", "dual", "exact", "exact_ipopt", "mpcc_scholtes", "mpcc_snopt",
                "milp")
PERIOD = ex.N_SLOW * 0.1
"""Slow period (s): ``N`` fast samples of the 0.1 s implied by the example's ``A``."""
RUNS = {"ipopt": EXACT_IPOPT, "ipopt_budget": dataclasses.replace(EXACT_IPOPT, time_budget=PERIOD),
        "snopt": EXACT, "snopt_budget": dataclasses.replace(EXACT, time_budget=PERIOD)}
"""The receding runs of the turn (module docstring)."""


def run_summary(run) -> dict:
    """Times, budget, fallbacks, certificate and cost of one receding run."""
    recs = run.records
    t = np.array([r.solve_time for r in recs])
    slow = np.argsort(t)[::-1][:5]
    return {
        "steps": len(recs), "stopped": bool(run.stopped), "solver": run.config.nlp_solver,
        "median_s": float(np.median(t)), "p99_s": float(np.percentile(t, 99)),
        "max_s": float(t.max()),
        "within_period": int((t <= PERIOD).sum()),
        "statuses": {s: sum(r.status == s for r in recs) for s in sorted({r.status for r in recs})},
        "certified_steps": sum(r.certified for r in recs),
        "total_cost": float(np.nansum([r.cost for r in recs])),
        "slowest": [{"step": int(k), "time_s": float(t[k]), "phases": dict(recs[k].phases),
                     "detail": recs[k].detail} for k in slow],
    }


def same_plans(a, b) -> dict:
    """How far two unlimited runs' plans are apart: per step, the cost (22a) and
    and the applied input; and the steps until the applied inputs first differ by 1e-6."""
    n = min(len(a.records), len(b.records))
    ca = np.array([r.cost for r in a.records[:n]])
    cb = np.array([r.cost for r in b.records[:n]])
    du = np.array([np.max(np.abs(np.asarray(ra.u) - np.asarray(rb.u)))
                   for ra, rb in zip(a.records[:n], b.records[:n], strict=True)])
    apart = np.flatnonzero(du > 1e-6)
    return {"steps": n, "max_cost_diff": float(np.max(np.abs(ca - cb))),
            "total_cost_ratio": float(ca.sum() / cb.sum()), "max_input_diff": float(du.max()),
            "first_step_apart": int(apart[0]) if apart.size else None}


def same_step_problems(design, runs: dict) -> list[tuple[int, dict]]:
    """``(k, arguments)`` of the governor's solve for each of :data:`SAME_STEPS` (the recorded
    state, targets, previous state, input and mapped point)."""
    recs = runs["runs"]["dual_exact"]["records"]
    model = Governor(design).model
    R, Ur = circle_slow_reference(model, steps_per_turn=STEPS_PER_TURN, T=len(recs) + 3)
    out = []
    for k in SAME_STEPS:
        xp, up = np.asarray(recs[k - 1]["x"]), np.asarray(recs[k - 1]["u"])
        out.append((k, {"x0": np.asarray(recs[k]["x"]), "r_x": R[k + 1:k + 4],
                        "r_u": Ur[k:k + 3], "xi_prev": mapped_points(design, model, xp, up),
                        "u_prev": up, "x_prev": xp}))
    return out


def solve_same(method: str, govs: dict, a: dict) -> tuple[bool, float, float, float]:
    """One method on one step: ``(solved, cost, wall seconds, program build seconds)``."""
    t0 = time.perf_counter()
    if method == "milp":
        sol = solve_step("milp", step_problem(govs["plain"], **a), time_limit=60.0)
        ok, cost, build = sol.status == "optimal", sol.cost, np.nan
    else:
        gov, name = ((govs[method], "dual") if method.startswith("exact")
                     else (govs["plain"], method))
        plan = gov.solve(name, a["x0"], a["r_x"], a["r_u"], xi_prev=a["xi_prev"],
                         u_prev=a["u_prev"], x_prev=a["x_prev"])
        ok, cost = plan.status == "optimal", plan.cost
        build = dict(plan.phases).get("NLP build", np.nan)
    return ok, float(cost), time.perf_counter() - t0, float(build)


def like_for_like(design, runs: dict) -> dict:
    """Every method of :data:`SAME_METHODS` on the same step problems (module docstring)."""
    govs = {"plain": Governor(design), "exact": Governor(design, EXACT),
            "exact_ipopt": Governor(design, EXACT_IPOPT)}
    res = {m: [] for m in SAME_METHODS}
    for _, a in tqdm(same_step_problems(design, runs), desc="same step problems"):
        for m in SAME_METHODS:
            res[m].append(solve_same(m, govs, a))
    ref = np.array([r[2] for r in res["exact"]])
    out = {}
    for m, rows in res.items():
        t = np.array([r[2] for r in rows])
        out[m] = {"steps": len(rows), "solved": sum(r[0] for r in rows),
                  "median_s": float(np.median(t)), "max_s": float(t.max()),
                  "build_median_s": float(np.nanmedian([r[3] for r in rows]))
                  if any(np.isfinite(r[3]) for r in rows) else None,
                  "median_ratio_to_exact": float(np.median(t / ref)),
                  "cost_solved": float(sum(r[1] for r in rows if r[0]))}
    return out


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("data/governor"))
    ap.add_argument("--steps", type=int, default=STEPS_PER_TURN)
    ap.add_argument("--runs", type=Path, default=Path(__file__).resolve().parents[1] / "data"
                    / "governor" / "runs.json")
    args = ap.parse_args(argv)
    if args.steps < 1:
        raise ValueError(f"--steps must be >= 1; got {args.steps}")
    design = paper_design()
    out = {"period_s": PERIOD, "machine": machine_info(), "runs": {}}
    done = {}
    for name, cfg in RUNS.items():
        run = done[name] = run_governor("dual", args.steps, design, cfg, STEPS_PER_TURN,
                                        progress=True)
        out["runs"][name] = run_summary(run)
        s = out["runs"][name]
        print(f"{name}: median {1e3 * s['median_s']:.1f} ms, p99 {1e3 * s['p99_s']:.1f} ms, "
              f"worst {1e3 * s['max_s']:.0f} ms; within {PERIOD} s: {s['within_period']}/"
              f"{s['steps']}; certified {s['certified_steps']}; cost {s['total_cost']:.2f}; "
              f"{s['statuses']}")
    out["snopt_vs_ipopt"] = same_plans(done["snopt"], done["ipopt"])
    print(f"SNOPT vs IPOPT plans: {out['snopt_vs_ipopt']}")
    out["same_steps"] = {"steps": list(SAME_STEPS),
                         "methods": like_for_like(design, read_json(args.runs, "pipelines"))}
    for m, r in out["same_steps"]["methods"].items():
        print(f"same steps, {m}: solved {r['solved']}/{r['steps']}, median "
              f"{1e3 * r['median_s']:.1f} ms, worst {1e3 * r['max_s']:.0f} ms, "
              f"{r['median_ratio_to_exact']:.2f}x the exact governor")
    args.out.mkdir(parents=True, exist_ok=True)
    tim = write_json(args.out / "bench_governor.json", out)
    inputs = [Path(__file__).resolve(), *library_sources()]
    return write_manifest(args.out, "bench_governor", inputs=inputs, artifacts=[], seed=None,
                          timing=[tim])


if __name__ == "__main__":
    print(main())
