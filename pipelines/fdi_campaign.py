"""Pipeline: fault campaign for the set-membership FDI of the governor paper (Sec. 2).

Builds the sets of the example (Sec. 4; :func:`ftcbook.fdi.design.paper_design`,
``eps = 1e-3``), then runs closed-loop trials of plant, observers, residuals (9), decisions
``r^i_k not in R^{i,H}``, switch and delayed feedback (6), with sensor losses (8) injected and
removed, noise and disturbances at random box vertices or uniform inside (chosen per trial and
signal), initial errors drawn in the RPI sets. Vectorised over the trials of a chunk (numpy); the
chunks run on :class:`ftcbook.book.campaign.CampaignRunner` (a local Dask cluster, the scheduler
named by ``FTCBOOK_DASK_SCHEDULER``, or ``sync`` in process), each seeded from (campaign seed,
chunk index), so the artifact does not depend on the number of workers. Finished chunks are kept
under ``--store`` (default ``build/campaigns/fdi_campaign``) and an interrupted run resumes.

* ``separated``: circle of radius 25, 80 steps per turn, four phases; (17) holds at every
  instant for every sensor (checked: :func:`separation_margins` > 0). The guarantee: no false
  alarm, no missed detection once the residual window is entirely faulty, delay <= tau - 1.
  A repaired sensor's observer is kept out of the feedback for ``dwell = d + tau - 1`` steps,
  ``d`` from :func:`recovery_steps` (our addition; the paper has no recovery rule).
* ``violated``: the same circle traversed slowly (400 steps per turn, one full turn), which
  violates (17) at some instants: what breaks.
* ``no_dwell``: the paper's switch alone (an estimator is reused as soon as its residual is
  healthy again) after repaired faults.
* ``recovery``: a repaired sensor 1 trusted again after the computed dwell.
* ``own_set`` / ``lifted_coupling``: variants of ``R^{i,H}`` (module docstring of
  :mod:`ftcbook.fdi.design`).

    python pipelines/fdi_campaign.py --out data/fdi
"""

from __future__ import annotations

import argparse
import functools
import time
import zlib
from pathlib import Path

import numpy as np

from ftcbook.book.campaign import CampaignRunner, add_store_argument
from ftcbook.book.manifest import library_sources, write_json, write_manifest
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import FDIDesign, paper_design
from ftcbook.fdi.gains import match_printed_gains
from ftcbook.fdi.lifted import (
    ThetaNotInvertible,
    delayed_loop_spectral_radius,
    require_invertible_theta,
    theta,
)
from ftcbook.fdi.recovery import fault_error_bound, recovery_steps
from ftcbook.fdi.references import circle_reference
from ftcbook.fdi.scoring import score_simulation
from ftcbook.fdi.separation import obstacle_in_state_plane, separation_margins
from ftcbook.fdi.simulation import simulate_fdi

SEED = 2018
EPS = 1e-3
TAU = ex.TAU
RADIUS = 25.0
STEPS_OK = 80
"""Steps per turn of the circle that satisfies (17)."""
STEPS_BAD = 400
"""Steps per turn of the slow circle that violates (17)."""
T_OK = 100
PHASES = (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi)
TRIALS_OK = 4000
"""Trials per phase of the separated reference (4 phases)."""
TRIALS_BAD = 6000
TRIALS_NO_DWELL = 2000
TRIALS_RECOVERY = 1000
TRIALS_VARIANT = 4000
CHUNK = 500
"""Trials per chunk (the unit of work of the campaign runner)."""
ONSETS = (5, 17, 33, 50)
DURATIONS = (TAU, 8, 25, None)
ROOT = Path(__file__).resolve().parents[1]
INPUTS = [Path(__file__), *library_sources()]


def scenarios_separated() -> list[list[tuple[int, int, int | None]]]:
    """Fault scenarios: healthy, every sensor alone at each onset and duration, and pairs."""
    out: list[list[tuple[int, int, int | None]]] = [[]]
    for s in range(3):
        for on in ONSETS:
            for dur in DURATIONS:
                out.append([(s, on, None if dur is None else on + dur)])
    for a, b in ((0, 1), (0, 2), (1, 2)):
        out.append([(a, 10, None), (b, 30, None)])
        out.append([(a, 10, 10 + TAU), (b, 12, 40)])
        out.append([(b, 20, None), (a, 45, 45 + 8)])
    return out


def scenarios_violated(separated: np.ndarray) -> list[list[tuple[int, int, int | None]]]:
    """Single faults of every sensor with onsets every 10 steps over the turn, plus onsets
    whose first entirely faulty window falls where (17) fails for that sensor."""
    T = separated.shape[0] - 1
    out: list[list[tuple[int, int, int | None]]] = [[]]
    for s in range(3):
        onsets = set(range(5, T - 10, 10))
        onsets |= {int(k) - TAU + 1 for k in np.flatnonzero(~separated[:, s])}
        for on in sorted(onsets):
            for dur in (8, 25):
                out.append([(s, on, min(on + dur, T))])
    return out


def masks(scenarios: list[list[tuple[int, int, int | None]]], n: int, T: int,
          offset: int) -> np.ndarray:
    """Fault masks (n, T, 3), trial ``j`` taking scenario ``(offset + j) % len``."""
    m = np.zeros((n, T, 3), dtype=bool)
    for j in range(n):
        for s, on, end in scenarios[(offset + j) % len(scenarios)]:
            m[j, on:T if end is None else end, s] = True
    return m


def merge(total: dict | None, part: dict) -> dict:
    """Add the counts of ``part`` into ``total``."""
    if total is None:
        return {k: (dict(v) if isinstance(v, dict) else v) for k, v in part.items()}
    for k, v in part.items():
        if k in ("steps",):
            continue
        if k == "max_delay":
            total[k] = max(x for x in (total[k], v) if x is not None) if (
                total[k] is not None or v is not None) else None
        elif k == "max_abs_tracking_error":
            total[k] = max(total[k], v)
        elif isinstance(v, dict):
            for kk, vv in v.items():
                total[k][kk] = total[k].get(kk, 0) + vv
        elif isinstance(v, list):
            total[k] = [a + b for a, b in zip(total[k], v, strict=True)]
        else:
            total[k] = total[k] + v
    return total


def trial_chunk(rng: np.random.Generator, trials: np.ndarray, design: FDIDesign,
                xbar: np.ndarray, ubar: np.ndarray, scen: list, dwell: int,
                separated: np.ndarray) -> dict:
    """:func:`score_simulation` of the consecutive trials ``trials`` (trial ``j`` runs scenario
    ``j % len(scen)``), all drawn from ``rng``."""
    T = ubar.shape[0]
    sim = simulate_fdi(design, xbar, ubar, masks(scen, trials.size, T, int(trials[0])), rng=rng,
                       n_trials=trials.size, noise="mixed", initial="random", dwell=dwell)
    return score_simulation(design, sim, xbar, separated)


def run(runner: CampaignRunner, name: str, design: FDIDesign, xbar: np.ndarray,
        ubar: np.ndarray, scen: list, trials: int, dwell: int, separated: np.ndarray,
        variant: str = "paper") -> dict:
    """Run the campaign ``name`` of ``trials`` trials and return the summed counts.

    Seeded by ``(SEED, crc32(name))``; ``variant`` names the design (for the store key).
    """
    fn = functools.partial(trial_chunk, design=design, xbar=xbar, ubar=ubar, scen=scen,
                           dwell=dwell, separated=separated)
    params = {"variant": variant, "eps": EPS, "xbar": xbar, "ubar": ubar, "scen": scen,
              "dwell": dwell}
    res = runner.run(name, fn, trials, seed=(SEED, zlib.crc32(name.encode())), chunk_size=CHUNK,
                     params=params, inputs=INPUTS)
    total = None
    for part in res.chunks:
        total = merge(total, part)
    return total


def reference_summary(design: FDIDesign, xbar: np.ndarray, ubar: np.ndarray) -> dict:
    """Separation margins of (17) along a reference, and its size."""
    m = separation_margins(design, xbar, ubar)[TAU:]
    return {"min_margin_per_sensor": np.min(m, axis=0).tolist(),
            "violated_fraction_per_sensor": np.mean(m <= 0, axis=0).tolist(),
            "violated_any_fraction": float(np.mean(np.any(m <= 0, axis=1))),
            "max_abs_u_bar": float(np.abs(ubar).max()), "max_abs_x_bar": float(np.abs(xbar).max()),
            "steps": int(ubar.shape[0])}


def hull(Z) -> list[float]:
    """Half-widths of the interval hull of a centred zonotope."""
    lo, hi = Z.interval_hull()
    return ((hi - lo) / 2).tolist()


def design_summary(design: FDIDesign) -> dict:
    """Numbers of the sets of Sec. 2.3 and Corollary 5."""
    gains = []
    for g in match_printed_gains():
        gains.append({"sensor": g.sensor + 1, "printed_position": g.printed_index + 1,
                      "gain": g.gain.ravel().tolist(), "poles": g.poles.real.tolist(),
                      "pole_range_violation": g.range_violation,
                      "reproducing_poles": g.reproducing_poles.tolist(),
                      "redesigned_gain": g.redesigned_gain.ravel().tolist()})
    theta_info = {}
    for tau in (1, 2):
        row = []
        for C in ex.C:
            T = theta(C, ex.A, tau)
            try:
                require_invertible_theta(C, ex.A, tau)
                ok = True
            except ThetaNotInvertible:
                ok = False
            row.append({"shape": list(T.shape), "invertible": ok,
                        "condition": float(np.linalg.cond(T)) if ok else None})
        theta_info[f"tau_{tau}"] = row
    est = [{"sensor": i + 1, "s": e.s, "alpha": e.alpha, "eps": e.eps, "method": e.method,
            "n_generators": e.Omega.n_generators, "rpi_margin": m, "half_widths": hull(e.Omega)}
           for i, (e, m) in enumerate(zip(design.estimation, design.estimation_margins,
                                          strict=True))]
    tr = design.tracking
    return {
        "eps_requested": EPS,
        "observer_gains": gains,
        "delayed_loop_spectral_radius": {"tau_1": delayed_loop_spectral_radius(ex.A, ex.B, ex.K, 1),
                                         "tau_2": design.spectral_radius},
        "theta": theta_info,
        "estimation_sets": est,
        "estimation_box_half_widths": hull(design.estimation_box),
        "tracking_set": {"s": tr.s, "alpha": tr.alpha, "eps": tr.eps, "method": tr.method,
                         "n_generators": tr.Omega.n_generators,
                         "rpi_margin": design.tracking_margin, "half_widths": hull(tr.Omega)},
        "tracking_projection_half_widths": [hull(P) for P in design.tracking_projections],
        "tracking_star": {"method": design.tracking_star_method,
                          "half_widths": hull(design.tracking_star)},
        "healthy_residual_sets": [{"sensor": i + 1, "n_generators": R.n_generators,
                                   "n_facets": int(design.healthy_test[i].H.shape[0]),
                                   "half_widths": hull(R)} for i, R in enumerate(design.healthy)],
        "obstacles_half_widths": [hull(Ob) for Ob in design.obstacles],
        "obstacles_state_plane_half_widths": [hull(obstacle_in_state_plane(design, i))
                                              for i in range(3)],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "data" / "fdi")
    add_store_argument(parser, ROOT / "build" / "campaigns")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    design = paper_design(eps=EPS, verify_tracking=True)
    own = paper_design(eps=EPS, feedback_error_set="own")
    lifted = paper_design(eps=EPS, coupling="lifted")
    result: dict = {"seed": SEED, "tau": TAU, "design": design_summary(design),
                    "variants": {name: {"healthy_half_widths": [hull(R) for R in d.healthy],
                                        "obstacle_half_widths": [hull(Ob) for Ob in d.obstacles]}
                                 for name, d in (("own_set", own), ("lifted_coupling", lifted))}}

    refs_ok = [circle_reference(ex.A, ex.B, RADIUS, STEPS_OK, T_OK, phase=ph) for ph in PHASES]
    xbad, ubad = circle_reference(ex.A, ex.B, RADIUS, STEPS_BAD, STEPS_BAD)
    scen_ok = scenarios_separated()
    sep_bad = separation_margins(design, xbad, ubad) > 0
    sep_bad[:TAU] = True
    scen_bad = scenarios_violated(sep_bad)

    # dwell: recovery of every repaired fault of the campaign, on every phase
    rec = []
    for xb, _ in refs_ok:
        for sc in scen_ok:
            for s, on, end in sc:
                if end is not None:
                    rec.append(recovery_steps(design, s, fault_error_bound(design, s, xb[on:end])))
    dwell = int(max(rec)) + TAU - 1
    xrec, urec = circle_reference(ex.A, ex.B, RADIUS, STEPS_OK, 360)
    d_rec = recovery_steps(design, 0, fault_error_bound(design, 0, xrec[20:40]))
    result["recovery"] = {"max_recovery_steps": int(max(rec)), "min_recovery_steps": int(min(rec)),
                          "dwell": dwell}

    total = (len(PHASES) * TRIALS_OK + TRIALS_BAD + TRIALS_NO_DWELL + TRIALS_RECOVERY
             + 2 * TRIALS_VARIANT)
    with CampaignRunner(store=args.store / "fdi_campaign") as runner:
        sep_parts, refs = None, []
        for xb, ub in refs_ok:
            sep = separation_margins(design, xb, ub) > 0
            sep[:TAU] = True
            refs.append(reference_summary(design, xb, ub))
            sep_parts = merge(sep_parts, run(runner, f"separated-{len(refs) - 1}", design, xb,
                                             ub, scen_ok, TRIALS_OK, dwell, sep))
        result["separated"] = {"reference": {"radius": RADIUS, "steps_per_turn": STEPS_OK,
                                             "phases": list(PHASES), "per_phase": refs},
                               "scenarios": len(scen_ok), "dwell": dwell, "counts": sep_parts}

        result["violated"] = {
            "reference": {"radius": RADIUS, "steps_per_turn": STEPS_BAD,
                          **reference_summary(design, xbad, ubad)},
            "scenarios": len(scen_bad), "dwell": dwell,
            "counts": run(runner, "violated", design, xbad, ubad, scen_bad, TRIALS_BAD, dwell,
                          sep_bad)}

        xb, ub = refs_ok[0]
        sep0 = separation_margins(design, xb, ub) > 0
        sep0[:TAU] = True
        repaired = [sc for sc in scen_ok if sc and all(e is not None for _, _, e in sc)]
        result["no_dwell"] = {"scenarios": len(repaired), "dwell": 0,
                              "counts": run(runner, "no_dwell", design, xb, ub, repaired,
                                            TRIALS_NO_DWELL, 0, sep0)}
        sep_rec = separation_margins(design, xrec, urec) > 0
        sep_rec[:TAU] = True
        dwell_rec = d_rec + TAU - 1
        counts = run(runner, "recovery", design, xrec, urec, [[(0, 20, 40)]], TRIALS_RECOVERY,
                     dwell_rec, sep_rec)
        result["recovery"].update({"scenario": "sensor 1 lost on [20, 40), T = 360",
                                   "recovery_steps": int(d_rec), "dwell_used": int(dwell_rec),
                                   "counts": counts})
        for name, d in (("own_set", own), ("lifted_coupling", lifted)):
            sep_v = separation_margins(d, xb, ub) > 0
            sep_v[:TAU] = True
            result["variants"][name]["counts"] = run(runner, name, d, xb, ub, scen_ok,
                                                     TRIALS_VARIANT, dwell, sep_v, variant=name)
        print(runner.store_summary())  # chunks loaded, computed, rejected (damaged) and redone
    result["trials_total"] = total
    result["chunk_size"] = CHUNK
    out = args.out
    path = write_json(out / "campaign.json", result)
    write_manifest(out, "fdi_campaign", inputs=INPUTS, artifacts=[path], seed=SEED)
    print(f"wrote {path} ({total} trials, {time.perf_counter() - t0:.1f} s)")
    for key in ("separated", "violated", "no_dwell"):
        c = result[key]["counts"]
        print(f"{key:10s} false alarms {c['false_alarms']}/{c['healthy_tests']}, missed "
              f"{c['missed_detections']}/{c['faulty_tests']}, delays {c['delay_histogram']}, "
              f"undetected {c['undetected_faults']}/{c['faults']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
