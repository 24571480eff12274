"""Pipeline: set-point re-planning on the simulated robot — Hamiltonian loop against the optimum.

For the case study of thesis Sec. 5.3 (:func:`ftcbook.replanning.problem.case_study`) computes
J (eq. 5.47) without re-planning; with the printed stationarity update (5.37) swept over the
horizon; with the complete stationarity condition by a fixed-step sweep and by a quasi-Newton
sweep (both from the costates of eq. 5.35); online by the receding-horizon loop; and at the
optimum of the nonlinear program solved by IPOPT. Then the sensitivity of each J to the
disturbance's size and to the outer loop's period. Deterministic results go to
``replanning.json``; wall-clock times per outer step to ``timing.json`` (not compared).

    python pipelines/replanning_study.py --out data/replanning
"""

from __future__ import annotations

import os

# The programs are tiny: BLAS threads only contend for the shared cores (measured: a window
# sweep took 40x longer with OpenBLAS's default threads on this machine). Set before numpy loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from ftcbook.book.benchmarking import machine_info  # noqa: E402
from ftcbook.book.manifest import library_sources, write_json, write_manifest  # noqa: E402
from ftcbook.replanning.holonomic_robot import RIM_SPEED_LIMIT  # noqa: E402
from ftcbook.replanning.nlp import nlp_optimum  # noqa: E402
from ftcbook.replanning.problem import ReplanningProblem, case_study  # noqa: E402
from ftcbook.replanning.receding_horizon import receding_horizon  # noqa: E402
from ftcbook.replanning.sweeps import SweepDidNotConverge, sweep, sweep_quasi_newton  # noqa: E402

SEED = 0
ROOT = Path(__file__).resolve().parents[1]
SIZES = (0.0, 0.5, 1.0, 2.0, 4.0)
PERIODS = (5, 10, 20, 30)
WINDOW = 3
"""Outer periods previewed by the receding-horizon loop."""
FIXED_STEP_ITER = 300
GUARD_TAU = 0.05
"""Width τ of the singularity guard (5.34) in the fixed-step sweep."""


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def thesis_update(problem: ReplanningProblem) -> dict:
    """The printed update (5.37), at full step and relaxed; record where it stops."""
    out = {}
    for relaxation in (1.0, 0.1, 0.01):
        try:
            res = sweep(problem, update="thesis", relaxation=relaxation, max_iter=500)
            out[str(relaxation)] = {"converged": True, "iterations": res.iterations,
                                    "cost": res.cost}
        except SweepDidNotConverge as err:
            out[str(relaxation)] = {"converged": False, "iterations": err.iterations,
                                    "message": str(err), "history": err.history[:5]}
    return out


def run_case(problem: ReplanningProblem, full: bool) -> tuple[dict, dict]:
    """All methods on one problem: deterministic results and times per outer step."""
    ns = problem.n_slow
    zero = np.zeros((ns, problem.axes))
    res: dict = {"n_slow": ns, "period": problem.period,
                 "none": {"cost": problem.cost(zero),
                          "cost_per_axis": problem.cost(zero, per_axis=True)}}
    times: dict = {}
    with np.errstate(all="ignore"):
        res["thesis_update"] = thesis_update(problem)
    qn, t = timed(lambda: sweep_quasi_newton(problem))
    res["sweep"] = {"cost": qn.cost, "iterations": qn.iterations,
                    "evaluations": len(qn.history), "residual": qn.residual, "dr": qn.dr,
                    "history": qn.history}
    times["sweep"] = t / ns
    rh, t = timed(lambda: receding_horizon(problem, window=WINDOW))
    res["receding"] = {"cost": rh.cost, "fallbacks": rh.fallbacks, "window": WINDOW,
                       "dr": rh.dr, "e1": rh.rollout.e1}
    times["receding"] = float(np.median(rh.step_seconds))
    times["receding_max"] = float(np.max(rh.step_seconds))
    rc = receding_horizon(problem, window=WINDOW, compiled=True)
    # The compiled windows stop on the same gradient test but with their own BFGS: on flat
    # windows (J ~ 1e-3) it goes lower than scipy's L-BFGS-B, so the offsets differ by ~1e-4 and
    # the closed loop's cost by ~1e-6 relative; the cost is what the two must agree on.
    res["receding_compiled"] = {"cost": rc.cost, "fallbacks": rc.fallbacks,
                                "cost_rel_diff_to_numpy": abs(rc.cost - rh.cost) / rh.cost,
                                "max_offset_diff_to_numpy": float(np.abs(rc.dr - rh.dr).max())}
    times["receding_compiled"] = float(np.median(rc.step_seconds))
    times["receding_compiled_max"] = float(np.max(rc.step_seconds))
    nlp, t = timed(lambda: nlp_optimum(problem))
    res["nlp"] = {"cost": nlp.cost, "iterations": nlp.iterations, "dr": nlp.dr,
                  "cost_per_axis": problem.cost(nlp.dr, per_axis=True)}
    times["nlp"] = t / ns
    warm = nlp_optimum(problem, dr0=qn.dr)   # a second start: is IPOPT's optimum local?
    res["nlp"]["cost_from_sweep_start"] = warm.cost
    for key in ("sweep", "receding", "receding_compiled"):
        res[key]["gap_to_nlp_percent"] = 100 * (res[key]["cost"] / nlp.cost - 1)
    if full:
        lim, t = timed(lambda: nlp_optimum(problem, speed_limit=RIM_SPEED_LIMIT))
        res["nlp_speed_limited"] = {"cost": lim.cost, "iterations": lim.iterations,
                                    "dr": lim.dr, "speed_limit": RIM_SPEED_LIMIT}
        times["nlp_speed_limited"] = t / ns
        res["fixed_step"] = {}
        for label, tau in (("guarded", GUARD_TAU), ("exact", None)):
            try:
                with np.errstate(all="ignore"):
                    fs = sweep(problem, update="gradient", relaxation=0.5, tau=tau,
                                  max_iter=FIXED_STEP_ITER)
                res["fixed_step"][label] = {"converged": True, "iterations": fs.iterations,
                                            "history": fs.history}
            except SweepDidNotConverge as err:
                res["fixed_step"][label] = {"converged": False, "iterations": err.iterations,
                                            "residual": err.residual, "history": err.history}
    else:
        for key in ("sweep", "nlp", "receding"):
            for big in ("dr", "history", "e1"):
                res[key].pop(big, None)
    return res, times


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "replanning")
    args = ap.parse_args(argv)
    out = args.out
    cases = [("main", 1.0, 10)] + [(f"size_{s:g}", s, 10) for s in SIZES if s != 1.0] + \
            [(f"period_{p}", 1.0, p) for p in PERIODS if p != 10]
    results: dict = {"seed": SEED, "window": WINDOW, "sizes": list(SIZES),
                     "periods": list(PERIODS), "cases": {}}
    timing: dict = {"machine": machine_info(), "seconds_per_outer_step": {},
                    "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS")}
    t_start = time.perf_counter()
    for name, size, period in tqdm(cases, desc="replanning cases"):
        problem = case_study(size=size, period=period, seed=SEED)
        res, times = run_case(problem, full=name == "main")
        res.update(size=size)
        results["cases"][name] = res
        timing["seconds_per_outer_step"][name] = times
    timing["pipeline_seconds"] = time.perf_counter() - t_start
    art = write_json(out / "replanning.json", results)
    tim = write_json(out / "timing.json", timing)
    write_manifest(out, "replanning_study", inputs=[Path(__file__), *library_sources()],
                   artifacts=[art], seed=SEED, timing=[tim])


if __name__ == "__main__":
    main()
