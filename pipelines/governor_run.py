"""Pipeline: the hierarchical reference governor (Sec. 3 of the governor paper) along the circle.

One full turn of the ideal reference of Sec. 4 (radius 25) at the slow rate ``N Delta`` with
``N = 2``, ``Np = 3``, ``|u| <= 10``, ``|x| <= 50``, ``Q = R = I``
(:mod:`ftcbook.governor.reference_governor`).

Spacing of the reference points: the paper does not print it. We take 200 slow steps per turn
(400 fast samples, the circle that :mod:`pipelines.fdi_campaign` calls ``violated``): on it the
ideal reference violates (17) at a few per cent of the instants (the ``ideal`` entry of the
output counts them), and the state-plane picture ``x + Theta^{-1} Phi u`` spans about +-35 as
in Fig. 3. Faster circles (<= 100 steps per turn) never touch the obstacles, so the governor
would have nothing to do.

Methods: ``pointwise`` (22c)-(20) at the slow samples (sequential facet QP, Clarabel),
``dual`` the segment exclusion (23) through the dual of the LP (25) (IPOPT), and
``dual_remark6`` the same with the obstacles enlarged (Remark 6) by 0.05 (a few times the
inter-sample deviations measured near the obstacles), ``dual_remark6_max`` by 1.25 times the
largest deviation measured anywhere in the ``dual`` run (the a priori bound of
:func:`ftcbook.governor.curvature.curvature_bound` is recorded too: over the whole input box it is
far larger than the obstacles). Every step is certified independently of the solvers against the
exact obstacles (:func:`ftcbook.governor.certificate.certify_run`).

``mpcc_scholtes`` and ``mpcc_snopt`` are the paper's own route (27): each LP (25) replaced by its
KKT conditions, an MPCC on the same 32-gons, solved by Scholtes' relaxation under IPOPT and by
SNOPT with exact complementarity (:mod:`ftcbook.mpcc`; Scholtes ends with the active-set polish
when its last stage misses the tolerance), over the whole turn like the other methods (about
1.7 s a Scholtes step: the longest part of this pipeline). ``timing_comparison`` gives the ratio
of median solve times MPCC / dual over the same steps.

``dual_exact`` keeps, besides the slow segments, every fast inter-sample of every constrained
segment out of the obstacles, each as a point with its own separating line
(:data:`ftcbook.governor.config.EXACT`, :mod:`ftcbook.governor.fast_samples`): the exact
alternative to Remark 6's enlargement, its NLP started at the warm plan. ``dual_exact_qp`` is
the same program started, like ``dual``, at the facet-fixed segment QP. Per-step phases
(segment QP, NLP build, NLP solve) are recorded in ``timing.json``.

``dual_rate_limited`` adds the input-rate bound ``|u_{l+1} - u_l| <= RATE_BOUND`` to (22b): the
rate bound that the a priori curvature bound of Remark 6 would need. It tests whether limiting
the input jumps shrinks the inter-sample deviation (it does not: the free response's curvature
dominates) and what it costs in tracking.

Outputs: ``runs.json`` (per-step records, summaries, fast-rate references for the FDI loop;
deterministic) and ``timing.json`` (solve times: wall clock, recorded but not compared by
``make verify``).

    python pipelines/governor_run.py --out data/governor
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from ftcbook.book.manifest import library_sources, write_json, write_manifest
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.fdi.separation import separation_margins
from ftcbook.governor.config import EXACT, GovernorConfig
from ftcbook.governor.curvature import curvature_bound
from ftcbook.governor.runs import GovernorRun, run_governor
from ftcbook.governor.slow_model import circle_slow_reference, slow_model

STEPS_PER_TURN = 200
"""Slow steps per turn of the ideal circle (one turn is run)."""
N_STEPS = STEPS_PER_TURN
REMARK6_INFLATION = 0.05
"""Enlargement of ``dual_remark6`` (Remark 6): a few times the inter-sample deviations that the
certificate measures where the ``dual`` run passes close to an obstacle (0.01-0.04)."""
MPCC_STEPS = N_STEPS
"""Steps of the two MPCC runs (the whole turn)."""
RATE_BOUND = 0.5
"""Input-rate bound of ``dual_rate_limited``: almost three times the circle's own largest
input change per slow step (0.18), so the ideal reference satisfies it."""
MPCC_METHODS = ("mpcc_scholtes", "mpcc_snopt")
REMARK6_FACTOR = 1.25
"""Enlargement of ``dual_remark6_max``: this factor times the largest deviation of ``dual``
anywhere on the turn (0.4, where the input jumps); with ``Np = 3`` the governor then stalls
behind the enlarged obstacles -- recorded as a finding."""


def record(r) -> dict:
    c = r.certificate
    out = {"step": r.step, "reference": r.reference, "x": r.x, "u": r.u, "cost": r.cost,
           "status": r.status, "solver": r.solver, "certified": r.certified,
           "polished": r.detail.startswith("polish:")}
    if c is not None:
        out.update({"corner_cut": c.corner_cut, "fast_margin": c.fast_margin,
                    "dense_margin": c.dense_margin, "lp_lambda": c.lp_lambda,
                    "endpoint_margin": c.endpoint_margin, "deviation": c.deviation,
                    "remark6_lambda": c.remark6_lambda})
    return out


def summary(run: GovernorRun) -> dict:
    recs = run.records
    st = np.array([r.solve_time for r in recs])
    statuses = {s: sum(r.status == s for r in recs) for s in sorted({r.status for r in recs})}
    certs = [r.certificate for r in recs if r.certificate is not None]
    return {
        "steps": len(recs), "stopped": run.stopped, "statuses": statuses,
        "failures": sum(r.status != "optimal" for r in recs),
        "certified_steps": sum(r.certified for r in recs),
        "uncertified_steps": [r.step for r in recs if not r.certified],
        "corner_cuts": sum(c.corner_cut for c in certs),
        "corner_cut_steps": [c.step for c in certs if c.corner_cut],
        "fast_samples_inside": sum(min(c.fast_margin) <= 0 for c in certs),
        "segments_crossing": sum(min(c.lp_lambda) <= 1 for c in certs[1:]),
        "total_cost": float(np.nansum([r.cost for r in recs])),
        "max_deviation": float(max(max(c.deviation) for c in certs)),
        "inflation": run.inflation,
    }, {"median": float(np.median(st)), "p95": float(np.percentile(st, 95)),
        "max": float(st.max()), "total": float(st.sum())}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("data/governor"))
    args = parser.parse_args(argv)
    out: Path = args.out
    t0 = time.perf_counter()
    design = paper_design()
    model = slow_model(ex.A, ex.B, ex.N_SLOW)

    # the ideal reference: where does it violate (17)?
    R, Ur = circle_slow_reference(model, ex.REFERENCE_RADIUS, STEPS_PER_TURN, N_STEPS)
    xbar, ubar = model.fast_reference(R[0], Ur)
    m = separation_margins(design, xbar, ubar)[design.tau:]
    ideal = {"fast_instants": int(m.shape[0]),
             "violating_instants": int((m.min(axis=1) <= 0).sum()),
             "min_margin": float(m.min())}

    runs, timing = {}, {}
    configs = {"pointwise": ("pointwise", GovernorConfig()), "dual": ("dual", GovernorConfig()),
               "dual_exact": ("dual", EXACT),
               "dual_exact_qp": ("dual", dataclasses.replace(EXACT, warm_start="segment_qp"))}
    for name, (method, cfg) in configs.items():
        run = run_governor(method, N_STEPS, design, cfg, STEPS_PER_TURN, progress=True)
        s, t = summary(run)
        runs[name] = {"method": method, "summary": s, "records": [record(r) for r in run.records],
                      "xbar": run.xbar, "ubar": run.ubar}
        timing[name] = {"solve_time": t, "per_step": [r.solve_time for r in run.records],
                        "phases": [dict(r.phases) for r in run.records]}
    dev = runs["dual"]["summary"]["max_deviation"]
    delta_max = float(np.ceil(REMARK6_FACTOR * dev * 1000) / 1000)
    for name, delta in (("dual_remark6", REMARK6_INFLATION), ("dual_remark6_max", delta_max)):
        run = run_governor("dual", N_STEPS, design, GovernorConfig(inflate=delta),
                           STEPS_PER_TURN, progress=True)
        s, t = summary(run)
        runs[name] = {"method": "dual", "summary": s,
                      "records": [record(r) for r in run.records],
                      "xbar": run.xbar, "ubar": run.ubar}
        timing[name] = {"solve_time": t, "per_step": [r.solve_time for r in run.records]}

    run = run_governor("dual", N_STEPS, design, GovernorConfig(du_bound=RATE_BOUND),
                       STEPS_PER_TURN, progress=True)
    s, t = summary(run)
    runs["dual_rate_limited"] = {"method": "dual", "summary": s,
                                 "records": [record(r) for r in run.records],
                                 "xbar": run.xbar, "ubar": run.ubar}
    timing["dual_rate_limited"] = {"solve_time": t, "per_step": [r.solve_time for r in run.records]}

    for name in MPCC_METHODS:
        run = run_governor(name, MPCC_STEPS, design, GovernorConfig(), STEPS_PER_TURN,
                           progress=True)
        s, t = summary(run)
        runs[name] = {"method": name, "summary": s, "records": [record(r) for r in run.records],
                      "xbar": run.xbar, "ubar": run.ubar}
        timing[name] = {"solve_time": t, "per_step": [r.solve_time for r in run.records]}
    dual_t = np.array(timing["dual"]["per_step"][:MPCC_STEPS])
    dual_cost = float(np.nansum([r["cost"] for r in runs["dual"]["records"][:MPCC_STEPS]]))
    comparison = {
        name: {"steps": MPCC_STEPS,
               "median_ratio_to_dual": float(np.median(timing[name]["per_step"])
                                             / np.median(dual_t)),
               "dual_median": float(np.median(dual_t)),
               "dual_total_cost_same_steps": dual_cost,
               "total_cost": runs[name]["summary"]["total_cost"]}
        for name in MPCC_METHODS}
    timing["comparison"] = comparison

    cfg = GovernorConfig()
    result = {
        "settings": {"N": ex.N_SLOW, "Np": ex.N_PREDICTION, "u_bound": ex.U_BOUND,
                     "x_bound": ex.X_BOUND, "radius": ex.REFERENCE_RADIUS,
                     "steps_per_turn": STEPS_PER_TURN, "n_steps": N_STEPS,
                     "margin": GovernorConfig().margin,
                     "n_directions": GovernorConfig().n_directions,
                     "remark6_inflation": REMARK6_INFLATION,
                     "remark6_max_inflation": delta_max, "remark6_factor": REMARK6_FACTOR,
                     "mpcc_steps": MPCC_STEPS, "rate_bound": RATE_BOUND,
                     "mpcc_sigma": [cfg.mpcc_sigma0, cfg.mpcc_shrink, cfg.mpcc_sigma_min],
                     "mpcc_tol": cfg.mpcc_tol},
        "ideal_reference": ideal,
        "curvature_bound_a_priori": {
            "box": curvature_bound(design, model),
            "du_bound_1": curvature_bound(design, model, du_bound=1.0),
            "rate_bound": curvature_bound(design, model, du_bound=RATE_BOUND),
            "rate_bound_no_state": curvature_bound(design, model, x_bound=1e-12,
                                                   du_bound=RATE_BOUND)},
        "runs": runs,
        "mpcc_cost_comparison": {k: {"total_cost": v["total_cost"],
                                     "dual_total_cost_same_steps": v["dual_total_cost_same_steps"]}
                                 for k, v in comparison.items()},
    }
    art = write_json(out / "runs.json", result)
    tim = write_json(out / "timing.json", timing)
    inputs = [Path(__file__), *library_sources()]
    write_manifest(out, "governor_run", inputs=inputs, artifacts=[art], seed=None,
                   timing=[tim])
    for name, r in runs.items():
        s = r["summary"]
        print(f"{name}: certified {s['certified_steps']}/{s['steps']}, corner cuts "
              f"{s['corner_cuts']}, failures {s['failures']} {s['statuses']}, cost "
              f"{s['total_cost']:.3f}, solve time median {timing[name]['solve_time']['median']:.4f}"
              f" s p95 {timing[name]['solve_time']['p95']:.4f} s max "
              f"{timing[name]['solve_time']['max']:.4f} s")
    for name, v in comparison.items():
        print(f"{name}: median time / dual median over the same {v['steps']} steps = "
              f"{v['median_ratio_to_dual']:.2f}; cost {v['total_cost']:.4f} vs dual "
              f"{v['dual_total_cost_same_steps']:.4f}")
    print(f"ideal reference: {ideal}; remark 6 inflations {REMARK6_INFLATION}, {delta_max}; "
          f"total {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
