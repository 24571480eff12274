"""The measurements chapter 2 reports on the governor, as numbers and table rows (governor paper,
Sec. 3-4).

Everything here reads the artifacts of ``pipelines/governor_run.py`` (``runs.json``,
``timing.json``), ``pipelines/governor_baselines.py`` (``baselines.json``,
``baselines_timing.json``) and ``pipelines/governor_fdi_loop.py`` (``fdi_loop.json``), or
recomputes a small check; the chapter shows the rows and asserts on the numbers.
"""

from __future__ import annotations

import numpy as np

from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.separation import separation_margins
from ftcbook.governor.slow_model import SlowModel, held_window_error

RUN_LABELS = {
    "pointwise": "point-wise",
    "dual": "dual",
    "dual_exact": "dual, fast inter-samples kept out exactly (started at the warm plan)",
    "dual_exact_qp": "the same, started at the facet-fixed QP",
    "dual_remark6": "dual, obstacles enlarged by 0.05 (Remark 6)",
    "dual_remark6_max": "dual, enlarged by the measured deviation (Remark 6)",
    "dual_rate_limited": "dual with the rate bound \\|Δū\\| ≤ {rate_bound}",
    "mpcc_scholtes": "MPCC (27), Scholtes relaxation, IPOPT",
    "mpcc_snopt": "MPCC (27), SNOPT native complementarity",
}
"""Rows of the governor runs in :func:`method_rows` (keys of ``runs.json``)."""
BASELINE_LABELS = {"milp": "big-M MILP (HiGHS)", "milp_dual": "MILP-seeded dual"}
"""Rows of the baseline runs in :func:`method_rows` (keys of ``baselines.json``)."""


def slow_model_check(design: FDIDesign, model: SlowModel, seed: int = 4,
                     steps: int = 8) -> dict[str, float]:
    """The slow model (18) against ``N`` fast steps, and (21) at the slow samples, on random
    states and inputs: the largest differences ``slow_gap`` and ``window_error``."""
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-20, 20, 2)
    U = rng.uniform(-10, 10, (steps, 2))
    err = held_window_error(design, model, x0, U)
    X = model.simulate(x0, U)
    fast = x0.copy()
    for u in U:
        for _ in range(model.N):
            fast = model.A @ fast + model.B @ u
    return {"slow_gap": float(np.abs(X[-1] - fast).max()), "window_error": err}


def _times(t: np.ndarray) -> str:
    """Median / 95th percentile / largest solve time in milliseconds."""
    return (f"{1e3 * np.median(t):.1f} / {1e3 * np.percentile(t, 95):.1f} / "
            f"{1e3 * t.max():.0f} ms")


def method_rows(runs: dict, timing: dict, base: dict, base_t: dict) -> list[dict]:
    """One row per governor run and receding-horizon baseline over the turn: steps, certified
    steps, corner cuts, failures (steps not ``'optimal'``), total cost and solve times."""
    rows = []
    for key, label in RUN_LABELS.items():
        s = runs["runs"][key]["summary"]
        rows.append({"method": label.format(**runs["settings"]), "steps": s["steps"],
                     "certified": s["certified_steps"], "corner cuts": s["corner_cuts"],
                     "failures": s["failures"], "total cost": s["total_cost"],
                     "solve time median / p95 / max":
                         _times(np.array(timing[key]["per_step"]))})
    for key, label in BASELINE_LABELS.items():
        steps = base[key]["steps"]
        t = np.array([st["solve_time"] for st in base_t[key]])
        rows.append({"method": label, "steps": len(steps),
                     "certified": sum(st["certified"] for st in steps),
                     "corner cuts": sum(st["corner_cut"] for st in steps),
                     "failures": sum(st["status"] != "optimal" for st in steps),
                     "total cost": sum(st["cost"] for st in steps),
                     "solve time median / p95 / max": _times(t)})
    return rows


def mpcc_comparison(runs: dict, timing: dict) -> dict:
    """The MPCC runs against the dual over the same steps: median solve time over the dual's
    (``speed``), total costs, and how many Scholtes steps the active-set polish finished."""
    sub = runs["settings"]["mpcc_steps"]
    t_dual = np.median(np.array(timing["dual"]["per_step"])[:sub])
    methods = ("mpcc_scholtes", "mpcc_snopt")
    sch = runs["runs"]["mpcc_scholtes"]
    return {"steps": sub,
            "speed": {m: float(np.median(timing[m]["per_step"]) / t_dual) for m in methods},
            "cost_dual": sum(r["cost"] for r in runs["runs"]["dual"]["records"][:sub]),
            "cost": {m: runs["runs"][m]["summary"]["total_cost"] for m in methods},
            "polished": sum(r["polished"] for r in sch["records"]),
            "failures": sch["summary"]["failures"], "statuses": sch["summary"]["statuses"]}


def ambiguous_instants(design: FDIDesign, runs: dict,
                       keys: tuple[str, ...] = ("pointwise", "dual")) -> dict[str, int]:
    """Fast sensor-instants ``k >= tau`` where (17) fails on a governed reference (a lost sensor
    could go unnoticed there)."""
    out = {}
    for key in keys:
        xb, ub = (np.array(runs["runs"][key][n]) for n in ("xbar", "ubar"))
        out[key] = int(np.sum(separation_margins(design, xb, ub)[design.tau:] <= 0))
    return out


def fdi_loop_rows(loop: dict) -> list[dict]:
    """One row per reference of the closed-loop fault campaign (``fdi_loop.json``)."""
    return [{"reference": name, "(17) fails at": f"{c['violating_instants']} instants",
             "trials": c["trials"], "false alarms": c["false_alarms"],
             "missed (where (17) holds / fails)":
                 f"{c['missed_where_separated']} / {c['missed_where_not_separated']}",
             "worst delay where (17) holds": c["max_delay_separated"]}
            for name, c in loop["summary"].items()]


def spot_rows(base: dict, base_t: dict) -> list[dict]:
    """The costliest MILP steps solved by SCIP, the dual NLP, the MILP and the MILP-seeded dual:
    costs relative to SCIP's global optimum, and solve times."""
    return [{"step": sp["step"], **_scip_cells(sp, tm, ".5f"),
             "dual NLP / SCIP": f"{sp['nlp_over_scip']:.4f}",
             "MILP / SCIP": f"{sp['milp_over_scip']:.4f}",
             "MILP-seeded dual / SCIP": f"{sp['milp_dual_over_scip']:.4f}",
             "MILP-seeded dual time": f"{1e3 * tm['milp_dual_time']:.0f} ms"}
            for sp, tm in zip(base["spot"], base_t["spot"], strict=True)]


def _scip_cells(sp: dict, tm: dict, fmt: str) -> dict[str, str]:
    """SCIP's cost, status (gap) and time of one spot step."""
    sc = sp["scip"]
    return {"SCIP cost": format(sc["cost"], fmt),
            "SCIP status (gap)": f"{sc['status']} ({sc['gap']:.1e})",
            "SCIP time": f"{tm['scip']['solve_time']:.1f} s"}


def spot_gaps(base: dict) -> dict[str, list[float]]:
    """Relative excess over SCIP's cost of the dual NLP, the MILP and the MILP-seeded dual on
    the spot steps (``'nlp'``, ``'milp'``, ``'seeded'``)."""
    keys = {"nlp": "nlp_over_scip", "milp": "milp_over_scip", "seeded": "milp_dual_over_scip"}
    return {k: [sp[v] - 1 for sp in base["spot"]] for k, v in keys.items()}


def exact_spot_rows(base: dict, base_t: dict) -> list[dict]:
    """The costliest steps of the exact fast-sample run, each step problem solved by SCIP with
    the inter-samples: the run's cost against SCIP's."""
    return [{"step": sp["step"], "receding run's cost": f"{sp['run_cost']:.4f}",
             **_scip_cells(sp, tm, ".4f"), "run / SCIP": f"{sp['run_over_scip']:.5f}"}
            for sp, tm in zip(base["exact_spot"], base_t["exact_spot"], strict=True)]


def realtime_rows(bench: dict) -> list[dict]:
    """Per run of ``pipelines/bench_governor.py``: per-step solve times against the slow period,
    the steps that met it or fell back, the certified steps and the cost (22a)."""
    rows = []
    for name, s in bench["runs"].items():
        rows.append({"run": name, "median ms": 1e3 * s["median_s"], "p99 ms": 1e3 * s["p99_s"],
                     "worst ms": 1e3 * s["max_s"],
                     f"≤ {bench['period_s']:g} s": f"{s['within_period']}/{s['steps']}",
                     "fallbacks": s["steps"] - s["statuses"].get("optimal", 0),
                     "certified": s["certified_steps"], "total cost": s["total_cost"]})
    return rows


def slowest_rows(bench: dict, run: str = "ipopt") -> list[dict]:
    """Where the slowest steps of one bench run spent their time (ms per phase)."""
    return [{"step": w["step"], "total ms": 1e3 * w["time_s"],
             **{f"{k} ms": 1e3 * v for k, v in w["phases"].items()}}
            for w in bench["runs"][run]["slowest"]]


MPCC_ROUTES = {"scholtes_ipopt": "Scholtes, IPOPT", "scholtes_snopt": "Scholtes, SNOPT",
               "penalty_ipopt": "exact penalty, IPOPT", "penalty_snopt": "exact penalty, SNOPT",
               "snopt_lcc": "exact complementarity, SNOPT", "default": "default (solve_mpcc)"}
"""Rows of :func:`mpcc_testbed_rows` (routes of ``pipelines/mpcc_testbed.py``)."""


def mpcc_testbed_rows(testbed: dict, timing: dict) -> list[dict]:
    """Per route of the MacMPEC test bed: correct / better than published / local /
    non-stationary success / failed over all problems and starts, and median / largest time."""
    rows = []
    for key, label in MPCC_ROUTES.items():
        c, t = testbed["summary"][key], timing["per_route"][key]
        rows.append({"route": label, "solves": c["solves"], "correct": c["correct"],
                     "better than published": c["better than published"], "local": c["local"],
                     "non-stationary success": c["non-stationary success"],
                     "failed": c["failed"],
                     "median / max time": f"{1e3 * t['median']:.1f} / {1e3 * t['max']:.0f} ms"})
    return rows


SAME_LABELS = {"pointwise": "point-wise", "dual": "dual (facet-QP start)",
               "exact": "exact governor", "exact_ipopt": "exact governor, IPOPT",
               "mpcc_scholtes": "MPCC, Scholtes / IPOPT",
               "mpcc_snopt": "MPCC, SNOPT complementarity", "milp": "big-M MILP (HiGHS)"}
"""Rows of :func:`same_step_rows` (methods of ``pipelines/bench_governor.py``)."""


def same_step_rows(bench: dict) -> list[dict]:
    """Every method on the same recorded step problems: steps solved, median / worst wall time
    (set-up included), the program build where it is separate, and the median ratio to the
    exact governor's time on the same steps."""
    rows = []
    for key, label in SAME_LABELS.items():
        r = bench["same_steps"]["methods"][key]
        build = r["build_median_s"]
        rows.append({"method": label, "solved": f"{r['solved']}/{r['steps']}",
                     "median ms": 1e3 * r["median_s"], "worst ms": 1e3 * r["max_s"],
                     "build ms (median)": None if build is None else 1e3 * build,
                     "time / exact governor's (median)": r["median_ratio_to_exact"]})
    return rows


def printed_25b_check(design: FDIDesign, runs: dict, method: str = "pointwise") -> dict:
    """Test (26) on the segments of a run that cross an exact obstacle, with the LP (25) as the
    book solves it and with the printed (25b) ``1 <= lambda`` kept among its constraints.

    The crossing segments are those whose certificate LP (25) (``lp_lambda`` of ``runs.json``,
    exact obstacles) is below one; each is re-solved here both ways. Returns the segments
    checked by the certificate (``segments``), the crossing ones, and how many of them each
    reading rejects: ``lambda* > 1`` on the LP without (25b) (the book), and ``lambda* >= 1``
    (26) on the LP with it (as printed), which no segment can fail because the LP's own
    constraint gives ``lambda* >= 1``.
    """
    from ftcbook.governor.obstacles import require_origin_inside
    from ftcbook.governor.segment_lp import segment_lp
    from ftcbook.governor.slow_model import mapped_points, slow_model

    model = slow_model(design.A, design.B)
    recs = runs["runs"][method]["records"]
    xi = mapped_points(design, model, np.array([r["x"] for r in recs]),
                       np.array([r["u"] for r in recs]))
    exact = [require_origin_inside(t.H, t.h, f"obstacle {i}")
             for i, t in enumerate(design.obstacle_test)]
    lam_cert = np.array([r["lp_lambda"] for r in recs[1:]])
    crossing = [(k + 1, i) for k, i in zip(*np.nonzero(lam_cert < 1), strict=True)]
    book = [segment_lp(exact[i], xi[k - 1, i], xi[k, i]).lambda_ for k, i in crossing]
    printed = [segment_lp(exact[i], xi[k - 1, i], xi[k, i], printed=True).lambda_
               for k, i in crossing]
    return {"segments": int(lam_cert.size), "crossing": len(crossing),
            "book_rejects": sum(not lam > 1 for lam in book),
            "printed_rejects": sum(not lam >= 1 for lam in printed),
            "book_max_lambda": float(max(book, default=np.nan)),
            "printed_min_lambda": float(min(printed, default=np.nan))}
