"""Pipeline: MILP and SCIP baselines for the reference governor (22) with segment exclusion (23).

Governor paper (Stoican et al. 2018), Sec. 3-4, example data (:func:`paper_design`, N = 2,
Np = 3, 32-facet polygons, margin 1e-2 of :class:`ftcbook.governor.config.GovernorConfig`):

* the shared-face big-M MILP with PWL cost (:func:`ftcbook.governor.milp.solve_milp`, HiGHS)
  in receding horizon over one turn of the circle (200 slow steps, the default of
  :func:`ftcbook.governor.runs.run_governor`; ``pipelines/governor_run.py`` fixes no other
  length here);
* the MILP-seeded dual (:func:`ftcbook.governor.milp_dual.solve_milp_dual`: the MILP plan as the
  start of the governor's dual NLP) in receding horizon over the same turn;
* SCIP on the exact nonconvex step (:func:`ftcbook.governor.scip.solve_scip`) in receding
  horizon over the first ``--scip-steps`` steps;
* the *same* step problems (state, targets, previous point) at the ``--spot`` MILP steps of
  largest cost (distinct cost values: the obstacles and the circle are centrally symmetric, so
  step k + 100 repeats step k) solved by SCIP (global reference optimum) and by the governor's
  local dual NLP (:meth:`ftcbook.governor.reference_governor.Governor.solve_dual`, started from
  the targets as the receding run would without a previous plan) and by the MILP-seeded dual, for a
  like-for-like comparison;
* the exact fast-sample governor (``dual_exact`` of ``pipelines/governor_run.py``, read from its
  ``runs.json``): at its ``--exact-spot`` costliest steps (distinct costs), the same step problem
  (state, targets, previous state, input and point, inter-samples included) solved by SCIP,
  against the cost the receding run reached.

Outputs in ``--out``: ``baselines.json`` (costs, statuses, certificates, SCIP bounds and gaps --
deterministic, an artifact) and ``baselines_timing.json`` (wall-clock solve times, a timing
output recorded but never compared), plus the manifest ``governor_baselines.manifest.json``.

    python pipelines/governor_baselines.py --out data/governor
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ftcbook.book.manifest import library_sources, read_json, write_json, write_manifest
from ftcbook.fdi.design import paper_design
from ftcbook.governor.baseline_runs import BaselineRun, run_baseline
from ftcbook.governor.baseline_solution import BaselineSolution
from ftcbook.governor.config import EXACT, GovernorConfig
from ftcbook.governor.milp import PWLCost
from ftcbook.governor.milp_dual import solve_milp_dual
from ftcbook.governor.reference_governor import Governor
from ftcbook.governor.scip import solve_scip
from ftcbook.governor.slow_model import circle_slow_reference, mapped_points
from ftcbook.governor.step import step_problem

ROOT = Path(__file__).resolve().parents[1]
STEPS_PER_TURN = 200
"""Slow steps per turn of the circle (default of :func:`ftcbook.governor.runs.run_governor`)."""
SCIP_TIME_LIMIT = 60.0
"""Seconds per SCIP step."""
MILP_TIME_LIMIT = 60.0
"""Seconds per MILP step."""


def solution_record(sol: BaselineSolution) -> tuple[dict, dict]:
    """(deterministic fields, timing fields) of one solve."""
    det = {"status": sol.status, "cost": sol.cost, "objective": sol.objective,
           "primal_bound": sol.primal_bound, "dual_bound": sol.dual_bound, "gap": sol.gap,
           "min_lambda": sol.min_lambda, "bounds_violation": sol.bounds_violation,
           "U": sol.U, "size": sol.size}
    return det, {"solve_time": sol.solve_time, "detail": sol.detail}


def run_record(run: BaselineRun) -> tuple[list[dict], list[dict]]:
    """Per-step (deterministic, timing) records of a receding-horizon run."""
    det, tim = [], []
    for s in run.steps:
        d, t = solution_record(s.solution)
        cert = s.certificate
        det.append({"step": s.step, "status": s.status, "cost": s.cost, "u": s.u,
                    "certified": s.certified,
                    "corner_cut": None if cert is None else cert.corner_cut,
                    "lp_lambda": None if cert is None else cert.lp_lambda,
                    "fast_margin": None if cert is None else cert.fast_margin,
                    "solver": d})
        tim.append({"step": s.step, **t})
    return det, tim


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "governor")
    ap.add_argument("--steps", type=int, default=STEPS_PER_TURN)
    ap.add_argument("--scip-steps", type=int, default=4)
    ap.add_argument("--spot", type=int, default=3)
    ap.add_argument("--exact-spot", type=int, default=4)
    ap.add_argument("--runs", type=Path, default=ROOT / "data" / "governor" / "runs.json")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.scip_steps < 0 or args.spot < 0:
        raise ValueError("--steps must be >= 1, --scip-steps and --spot >= 0")
    design = paper_design()
    config = GovernorConfig()
    pwl = PWLCost()
    milp = run_baseline("milp", args.steps, design, config, steps_per_turn=STEPS_PER_TURN,
                        progress=True, pwl=pwl, time_limit=MILP_TIME_LIMIT)
    milp_det, milp_tim = run_record(milp)
    out: dict = {"config": {"N": config.N, "Np": config.Np, "margin": config.margin,
                            "n_directions": config.n_directions, "u_bound": config.u_bound,
                            "x_bound": config.x_bound, "steps_per_turn": STEPS_PER_TURN,
                            "pwl_e_min": pwl.e_min, "pwl_ratio": pwl.ratio,
                            "pwl_relative_error": pwl.relative_error,
                            "scip_time_limit": SCIP_TIME_LIMIT},
                 "milp": {"steps": milp_det, "stopped": milp.stopped}}
    timing: dict = {"milp": milp_tim}
    seeded = run_baseline("milp_dual", args.steps, design, config,
                          steps_per_turn=STEPS_PER_TURN, progress=True, pwl=pwl,
                          time_limit=MILP_TIME_LIMIT)
    out["milp_dual"], timing["milp_dual"] = run_record(seeded)
    out["milp_dual"] = {"steps": out["milp_dual"], "stopped": seeded.stopped}
    if args.scip_steps:
        scip = run_baseline("scip", args.scip_steps, design, config,
                            steps_per_turn=STEPS_PER_TURN, progress=True,
                            time_limit=SCIP_TIME_LIMIT)
        out["scip"], timing["scip"] = run_record(scip)
        out["scip"] = {"steps": out["scip"], "stopped": scip.stopped}
    # like-for-like: the same step problems at the costliest MILP steps
    gov = Governor(design, config)
    order = sorted((s for s in milp.steps if s.solution.success), key=lambda s: -s.cost)
    chosen: list = []
    for s in order:
        if len(chosen) >= args.spot:
            break
        if all(abs(s.cost - c.cost) > 1e-6 * max(1.0, c.cost) for c in chosen):
            chosen.append(s)
    spots, spot_tim = [], []
    for s in tqdm(chosen, desc="SCIP / dual NLP on MILP steps"):
        p = s.problem
        sc = solve_scip(p, time_limit=SCIP_TIME_LIMIT)
        nlp = gov.solve_dual(p.x0, p.r_x, p.r_u, xi_prev=p.xi_prev, u_prev=p.u_prev)
        md = solve_milp_dual(p, gov, pwl, MILP_TIME_LIMIT)
        sd, st = solution_record(sc)
        spots.append({"step": s.step, "milp_cost": s.solution.cost,
                      "milp_objective": s.solution.objective, "scip": sd,
                      "dual_nlp": {"status": nlp.status, "cost": nlp.cost,
                                   "solver": nlp.solver},
                      "milp_over_scip": s.solution.cost / sc.cost if sc.success else None,
                      "nlp_over_scip": (nlp.cost / sc.cost
                                        if sc.success and nlp.success else None),
                      "milp_dual": {"status": md.status, "cost": md.cost, "solver": md.solver},
                      "milp_dual_over_scip": (md.cost / sc.cost
                                              if sc.success and md.success else None)})
        spot_tim.append({"step": s.step, "milp_time": s.solution.solve_time, "scip": st,
                         "dual_nlp_time": nlp.solve_time, "milp_dual_time": md.solve_time})
    out["spot"] = spots
    timing["spot"] = spot_tim
    out["exact_spot"], timing["exact_spot"] = exact_spots(design, args.runs, args.exact_spot)
    times = np.array([t["solve_time"] for t in milp_tim])
    timing["milp_summary"] = {"mean": times.mean(), "median": float(np.median(times)),
                              "max": times.max(), "total": times.sum()}
    times = np.array([t["solve_time"] for t in timing["milp_dual"]])
    timing["milp_dual_summary"] = {"mean": times.mean(), "median": float(np.median(times)),
                                   "max": times.max(), "total": times.sum()}
    args.out.mkdir(parents=True, exist_ok=True)
    art = write_json(args.out / "baselines.json", out)
    tim = write_json(args.out / "baselines_timing.json", timing)
    script = Path(__file__).resolve()
    inputs = [script, *library_sources()]
    return write_manifest(args.out, "governor_baselines", inputs=inputs, artifacts=[art],
                          seed=None, timing=[tim])


def exact_spots(design, runs_path: Path, count: int) -> tuple[list[dict], list[dict]]:
    """SCIP on the step problems of the ``count`` costliest steps of ``dual_exact`` (module
    docstring), with the run's cost at each."""
    recs = read_json(runs_path, "pipelines")["runs"]["dual_exact"]["records"]
    gov = Governor(design, EXACT)
    R, Ur = circle_slow_reference(gov.model, steps_per_turn=STEPS_PER_TURN,
                                  T=len(recs) + gov.config.Np)
    hard = [r for r in recs if r["step"] > 0 and r["u"] is not None]
    chosen: list = []
    for r in sorted(hard, key=lambda r: -r["cost"]):
        if len(chosen) < count and all(abs(r["cost"] - c["cost"]) > 1e-6 * max(1.0, c["cost"])
                                       for c in chosen):
            chosen.append(r)
    det, tim = [], []
    for r in tqdm(chosen, desc="SCIP on exact fast-sample steps"):
        k, prev = r["step"], recs[r["step"] - 1]
        xp, up = np.asarray(prev["x"]), np.asarray(prev["u"])
        p = step_problem(gov, r["x"], R[k + 1:k + 1 + gov.config.Np], Ur[k:k + gov.config.Np],
                         mapped_points(design, gov.model, xp, up), up, x_prev=xp)
        sc = solve_scip(p, time_limit=SCIP_TIME_LIMIT)
        sd, st = solution_record(sc)
        det.append({"step": k, "run_cost": r["cost"], "scip": sd,
                    "run_over_scip": r["cost"] / sc.cost if sc.success else None})
        tim.append({"step": k, "scip": st})
    return det, tim


if __name__ == "__main__":
    print(main())
