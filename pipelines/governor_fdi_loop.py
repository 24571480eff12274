"""Pipeline: the FDI loop of Sec. 2 driven by each governed reference, with sensor faults.

The fast-rate references ``(x_bar, u_bar)`` that :mod:`pipelines.governor_run` produced
(``data/governor/runs.json``, every method it holds: at least ``pointwise`` and ``dual``) and
the ideal, ungoverned circle of the same sampling
(:func:`ftcbook.governor.slow_model.circle_slow_reference` and
:meth:`ftcbook.governor.slow_model.SlowModel.fast_reference`, as ``governor_run`` builds its
``ideal_reference``) each drive the closed loop of :func:`ftcbook.fdi.simulation.simulate_fdi`
(plant, one observer per sensor, residuals (9), decisions ``r^i_k not in R^{i,H}``, switch,
delayed feedback (6)) with total sensor losses (8) injected and repaired. As in
:mod:`pipelines.fdi_campaign`: noise and disturbances at random box vertices or uniform inside
(``noise='mixed'``, chosen per trial), initial errors drawn in the RPI sets, vectorised over the
trials of a chunk, and a repaired sensor's observer kept out of the feedback for
``dwell = max recovery steps + tau - 1`` (:func:`~ftcbook.fdi.recovery.recovery_steps` over
every repaired fault of every reference). Each reference is one campaign of
:class:`ftcbook.book.campaign.CampaignRunner` (local Dask cluster by default,
``FTCBOOK_DASK_SCHEDULER`` for a scheduler address or ``sync``), chunk ``c`` seeded from
``(SEED, crc32(name))`` and ``c``: the artifact does not depend on the number of workers;
finished chunks are kept under ``--store`` (default ``build/campaigns/governor_fdi_loop``) so an
interrupted run resumes.

Fault scenarios (per reference): healthy; every sensor alone, lost for 8 or 25 samples, with
onsets every 25 samples over the turn, plus the onsets whose first entirely faulty window falls
on an instant where (17) fails for that sensor, and onsets 4 samples earlier still (so that the
violation falls inside the fault).

Counted per reference (:func:`score_reference`): the fast instants where (17) fails
(:func:`~ftcbook.fdi.separation.separation_margins` ``<= 0``), false alarms, missed
detections split by whether (17) holds at that instant for that sensor, *ambiguous* residuals
(in ``R^{i,H} cap R^{i,F}_k``: the decision cannot tell healthy from faulty), detection delays
(also split by whether (17) holds at the first entirely faulty window), and the fast
sensor-instants at which some trial decided wrongly.

    python pipelines/governor_fdi_loop.py --out data/governor
"""

from __future__ import annotations

import argparse
import functools
import time
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ftcbook.book.campaign import CampaignRunner, add_store_argument
from ftcbook.book.manifest import library_sources, read_json, write_json, write_manifest
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import FDIDesign, paper_design
from ftcbook.fdi.recovery import fault_error_bound, recovery_steps
from ftcbook.fdi.scoring import fault_events, score_simulation
from ftcbook.fdi.separation import separation_margins
from ftcbook.fdi.simulation import FDISimulation, simulate_fdi
from ftcbook.governor.slow_model import circle_slow_reference, slow_model
from ftcbook.sets.zonotope import Zonotope

SEED = 2018
TAU = ex.TAU
TRIALS = 4000
"""Trials per reference."""
BATCH = 500
"""Trials simulated together (the chunk of the campaign runner)."""
DURATIONS = (8, 25)
"""Lengths of the sensor losses (samples); every fault is repaired."""
ONSET_SPACING = 25
"""Onsets spread over the turn every this many fast samples."""
NEAR_OFFSETS = (0, 4)
"""Onsets ``k - tau + 1 - offset`` for every instant ``k`` where (17) fails."""
REQUIRED_METHODS = ("pointwise", "dual")
ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / "data" / "governor" / "runs.json"
INPUTS = [Path(__file__), *library_sources()]
"""Source files the campaign store is keyed on; the manifest adds the runs.json it read."""

Scenario = list[tuple[int, int, int | None]]


# ----------------------------------------------------------------------------- references
def separated_instants(design: FDIDesign, xbar: np.ndarray, ubar: np.ndarray) -> np.ndarray:
    """Where (17) holds, shape (T + 1, S); the first ``tau`` instants (no residual) count as
    separated, as in :mod:`pipelines.fdi_campaign`."""
    sep = separation_margins(design, xbar, ubar) > 0
    sep[:design.tau] = True
    return sep


def separation_summary(design: FDIDesign, xbar: np.ndarray, ubar: np.ndarray) -> dict:
    """Fast instants ``k >= tau`` (up to ``T``) where (17) fails, per sensor and for any sensor.

    Also the instants ``tau <= k < T`` that carry a residual in the simulation, and the minimum
    margins.
    """
    m = separation_margins(design, xbar, ubar)
    T = ubar.shape[0]
    tau = design.tau
    bad = m[tau:] <= 0
    bad_sim = m[tau:T] <= 0
    return {
        "fast_instants": int(bad.shape[0]),
        "violating_instants": int(bad.any(axis=1).sum()),
        "violating_instants_per_sensor": bad.sum(axis=0).tolist(),
        "violating_residual_instants": int(bad_sim.any(axis=1).sum()),
        "violating_residual_instants_per_sensor": bad_sim.sum(axis=0).tolist(),
        "violating_list_per_sensor": [(np.flatnonzero(bad[:, s]) + tau).tolist()
                                      for s in range(design.n_sensors)],
        "min_margin_per_sensor": np.min(m[tau:], axis=0).tolist(),
        "min_margin": float(np.min(m[tau:])),
        "max_abs_u_bar": float(np.abs(ubar).max()),
        "steps": int(T),
    }


def ideal_reference(steps_per_turn: int, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The ungoverned circle at the fast rate, built as ``governor_run`` builds it."""
    model = slow_model(ex.A, ex.B, ex.N_SLOW)
    R, Ur = circle_slow_reference(model, ex.REFERENCE_RADIUS, steps_per_turn, n_steps)
    return model.fast_reference(R[0], Ur)


def load_references(path: Path = RUNS) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], dict]:
    """The fast references of every method in ``runs.json`` (``pointwise`` and ``dual`` first).

    Raises
    ------
    FileNotFoundError
        If ``runs.json`` is missing (naming the ``make`` target).
    ftcbook.book.manifest.ArtifactMismatch
        If it differs from the manifest of ``governor_run`` (edited or stale).
    ValueError
        If a required method is missing or a reference has inconsistent shapes.
    """
    data = read_json(path, "pipelines")
    runs = data.get("runs", {})
    missing = [m for m in REQUIRED_METHODS if m not in runs]
    if missing:
        raise ValueError(f"{path} lacks the governed references {missing}; re-run "
                         "pipelines/governor_run.py")
    order = list(REQUIRED_METHODS) + sorted(k for k in runs if k not in REQUIRED_METHODS)
    out = {}
    for name in order:
        try:
            xb = np.asarray(runs[name]["xbar"], dtype=float)
            ub = np.asarray(runs[name]["ubar"], dtype=float)
        except KeyError as err:
            raise ValueError(f"run {name!r} of {path} has no fast reference ({err})") from None
        if xb.ndim != 2 or ub.ndim != 2 or xb.shape[0] != ub.shape[0] + 1:
            raise ValueError(f"run {name!r}: expected x_bar (T+1, n), u_bar (T, m); got "
                             f"{xb.shape}, {ub.shape}")
        out[name] = (xb, ub)
    return out, data


# ----------------------------------------------------------------------------- scenarios
def fault_scenarios(separated: np.ndarray, tau: int = TAU, durations: Sequence[int] = DURATIONS,
                    spacing: int = ONSET_SPACING,
                    near_offsets: Sequence[int] = NEAR_OFFSETS) -> list[Scenario]:
    """Healthy, then single repaired losses of every sensor at spread and near-violation onsets.

    Parameters
    ----------
    separated : bool array, shape (T + 1, S)
        Where (17) holds (:func:`separated_instants`).
    tau, durations, spacing, near_offsets
        Window, loss lengths, spacing of the spread onsets, and offsets of the onsets
        ``k - tau + 1 - offset`` placed before every instant ``k`` where (17) fails.

    Returns
    -------
    list of list of (sensor, onset, end)
        Onsets keep at least one entirely faulty window inside the run (``onset <= T - tau``).
    """
    T = separated.shape[0] - 1
    if T <= tau:
        raise ValueError(f"the reference needs more than tau = {tau} steps; got T = {T}")
    out: list[Scenario] = [[]]
    for s in range(separated.shape[1]):
        onsets = set(range(min(5, T - tau), T - tau + 1, spacing))
        for k in np.flatnonzero(~separated[:, s]):
            onsets |= {int(k) - tau + 1 - off for off in near_offsets}
        for on in sorted(o for o in onsets if 0 <= o <= T - tau):
            for dur in durations:
                out.append([(s, on, min(on + dur, T))])
    return out


def fault_masks(scenarios: list[Scenario], n: int, T: int, S: int, offset: int) -> np.ndarray:
    """Fault masks (n, T, S), trial ``j`` taking scenario ``(offset + j) % len(scenarios)``."""
    m = np.zeros((n, T, S), dtype=bool)
    for j in range(n):
        for s, on, end in scenarios[(offset + j) % len(scenarios)]:
            m[j, on:T if end is None else end, s] = True
    return m


def batched_recovery_steps(design: FDIDesign, i: int, X0s: Sequence[Zonotope],
                           max_steps: int = 10_000) -> np.ndarray:
    """:func:`~ftcbook.fdi.recovery.recovery_steps` for many sets that differ only by a
    translation (the same generators), in one pass.

    ``fault_error_bound`` of faults of the same sensor and length differ only in their centres
    (the reference enters (4) as a point), and the support of a translate is the support of the
    common set plus ``H c``: the recursion of ``recovery_steps`` (containment in ``S~^i`` tested
    on its facet normals after ``d`` error steps) is run once for all centres.

    Raises
    ------
    ValueError
        If the generators differ, or some set does not recover within ``max_steps``.
    """
    if not X0s:
        return np.zeros(0, dtype=int)
    G = X0s[0].generators
    if any(X.generators.shape != G.shape or not np.array_equal(X.generators, G) for X in X0s):
        raise ValueError("batched_recovery_steps needs sets with identical generators")
    centres = np.stack([X.center for X in X0s])  # (K, n)
    F = design.A - design.L[i] @ design.C[i]
    H, h = design.estimation[i].Omega.halfspaces()
    D = (-design.L[i] @ design.V[i]) + (design.E @ design.W)
    hF = np.zeros(H.shape[0])
    HP = H.copy()
    out = np.full(len(X0s), -1, dtype=int)
    pending = np.arange(len(X0s))
    for d in range(max_steps + 1):
        hX = HP @ centres[pending].T + np.abs(HP @ G).sum(axis=1)[:, None]
        ok = np.all(hX + hF[:, None] <= h[:, None] + 1e-12, axis=0)
        out[pending[ok]] = d
        pending = pending[~ok]
        if pending.size == 0:
            return out
        hF = hF + HP @ D.center + np.abs(HP @ D.generators).sum(axis=1)
        HP = HP @ F
    raise ValueError(f"observer {i} error does not re-enter S~^{i} within {max_steps} steps "
                     f"for {pending.size} faults")


def dwell_for(design: FDIDesign, references: dict[str, tuple[np.ndarray, np.ndarray]],
              scenarios: dict[str, list[Scenario]]) -> tuple[int, dict[str, dict]]:
    """``max recovery steps + tau - 1`` over every repaired fault of every reference.

    Recovery steps as :func:`~ftcbook.fdi.recovery.recovery_steps` of
    :func:`~ftcbook.fdi.recovery.fault_error_bound` (the campaign's rule), computed by
    :func:`batched_recovery_steps`; the worst fault of each reference is recomputed by
    ``recovery_steps`` itself and must agree.

    Returns the dwell and, per reference, its largest number of recovery steps, the fault that
    attains it, and the number of repaired faults.

    Raises
    ------
    RuntimeError
        If the batched and the library computation disagree.
    """
    faults: dict[str, list[tuple[int, int, int]]] = {}
    for name in references:
        faults[name] = sorted({(s, on, end) for sc in scenarios[name] for s, on, end in sc
                               if end is not None})
    per_ref: dict[str, dict] = {}
    with tqdm(total=sum(len(f) for f in faults.values()), desc="recovery bounds",
              unit="fault") as bar:
        for name, (xb, _) in references.items():
            groups: dict[tuple[int, int], list[tuple[int, int, int]]] = {}
            for f in faults[name]:
                groups.setdefault((f[0], f[2] - f[1]), []).append(f)
            steps: dict[tuple[int, int, int], int] = {}
            for (s, _), fs in groups.items():
                X0s = [fault_error_bound(design, s, xb[on:end]) for _, on, end in fs]
                for f, d in zip(fs, batched_recovery_steps(design, s, X0s), strict=True):
                    steps[f] = int(d)
                bar.update(len(fs))
            if not steps:
                per_ref[name] = {"max_recovery_steps": 0, "worst_fault": None, "faults": 0}
                continue
            worst = max(steps, key=lambda f: (steps[f], f))
            s, on, end = worst
            check = recovery_steps(design, s, fault_error_bound(design, s, xb[on:end]))
            if check != steps[worst]:
                raise RuntimeError(f"{name}: batched recovery steps {steps[worst]} != "
                                   f"recovery_steps {check} for fault {worst}")
            per_ref[name] = {"max_recovery_steps": steps[worst], "worst_fault": list(worst),
                             "faults": len(steps)}
    dmax = max(r["max_recovery_steps"] for r in per_ref.values())
    return dmax + design.tau - 1, per_ref


# ----------------------------------------------------------------------------- scoring
def merge(total: dict | None, part: dict) -> dict:
    """Add the counts of ``part`` into ``total`` (maxima for ``max_*`` keys)."""
    if total is None:
        return {k: (dict(v) if isinstance(v, dict) else v) for k, v in part.items()}
    for k, v in part.items():
        if k == "steps":
            continue
        if k.startswith("max_"):
            vals = [x for x in (total[k], v) if x is not None]
            total[k] = max(vals) if vals else None
        elif isinstance(v, dict):
            for kk, vv in v.items():
                total[k][kk] = total[k].get(kk, 0) + vv
        elif isinstance(v, list):
            total[k] = [a + b for a, b in zip(total[k], v, strict=True)]
        else:
            total[k] = total[k] + v
    return total


def event_delays(sim: FDISimulation, separated: np.ndarray, tau: int) -> dict:
    """Detection delays of the fault events, split by whether (17) holds for the faulty sensor
    at the first entirely faulty window ``onset + tau - 1``.

    An event is detected when a flag of its sensor comes before ``last faulty sample + tau - 1``
    (the logic of :func:`~ftcbook.fdi.scoring.score_simulation`).
    """
    T = sim.flagged.shape[1]
    ev = fault_events(sim, tau)
    t0, s, detected, delay = ev.onset, ev.sensor, ev.detected, ev.delay
    k = np.minimum(t0 + tau - 1, T - 1)
    sep = np.asarray(separated, dtype=bool)[k, s]
    out = {}
    for key, sel in (("separated", sep), ("not_separated", ~sep)):
        d = delay[detected & sel]
        out[f"faults_{key}"] = int(sel.sum())
        out[f"undetected_{key}"] = int((~detected & sel).sum())
        out[f"late_{key}"] = int((d > tau - 1).sum())
        out[f"max_delay_{key}"] = int(d.max()) if d.size else None
    return out


def score_batch(design: FDIDesign, sim: FDISimulation, xbar: np.ndarray,
                separated: np.ndarray) -> tuple[dict, dict[str, np.ndarray]]:
    """:func:`~ftcbook.fdi.scoring.score_simulation` plus ambiguity counts, delays split
    by (17), and per-instant counts (arrays (T, S) summed over trials)."""
    tau = design.tau
    Bt, T, S = sim.flagged.shape
    sep_ts = np.asarray(separated, dtype=bool)[:T]
    counts = score_simulation(design, sim, xbar, separated)
    sep = np.broadcast_to(sep_ts, (Bt, T, S))
    healthy_w, faulty_w = sim.window == 0, sim.window == 2
    accepted = ~sim.flagged
    fa = sim.flagged & healthy_w
    md = accepted & faulty_w
    amb_f = md & sim.in_faulty_set
    amb_h = accepted & healthy_w & sim.in_faulty_set
    counts.update({
        "false_alarms_where_separated": int((fa & sep).sum()),
        "false_alarms_where_not_separated": int((fa & ~sep).sum()),
        "healthy_tests_separated": int((healthy_w & sep).sum()),
        "ambiguous_faulty": int(amb_f.sum()),
        "ambiguous_faulty_where_separated": int((amb_f & sep).sum()),
        "ambiguous_healthy": int(amb_h.sum()),
        "ambiguous_healthy_where_separated": int((amb_h & sep).sum()),
    })
    counts.update(event_delays(sim, separated, tau))
    per_instant = {"false_alarms": fa.sum(axis=0), "missed": md.sum(axis=0),
                   "faulty_tests": faulty_w.sum(axis=0),
                   "ambiguous": (amb_f | amb_h).sum(axis=0)}
    return counts, per_instant


def score_chunk(rng: np.random.Generator, trials: np.ndarray, design: FDIDesign,
                xbar: np.ndarray, ubar: np.ndarray, scenarios: list[Scenario], dwell: int,
                separated: np.ndarray) -> tuple[dict, dict[str, np.ndarray]]:
    """:func:`score_batch` of the consecutive trials ``trials`` (trial ``j`` runs scenario
    ``j % len(scenarios)``), all drawn from ``rng``."""
    T, S = ubar.shape[0], design.n_sensors
    sim = simulate_fdi(design, xbar, ubar, fault_masks(scenarios, trials.size, T, S,
                                                       int(trials[0])),
                       rng=rng, n_trials=trials.size, noise="mixed", initial="random",
                       dwell=dwell)
    return score_batch(design, sim, xbar, separated)


def summarise(parts: list[tuple[dict, dict[str, np.ndarray]]], separated: np.ndarray, T: int,
              tau: int, dwell: int, n_scenarios: int) -> dict:
    """Sum the chunks' counts (in trial order) and add the per-instant summary."""
    total, acc = None, None
    for counts, inst in parts:
        total = merge(total, counts)
        acc = inst if acc is None else {k: acc[k] + v for k, v in inst.items()}
    S = separated.shape[1]
    sep = separated[tau:T]
    fa, md = acc["false_alarms"][tau:] > 0, acc["missed"][tau:] > 0
    tested = acc["faulty_tests"][tau:] > 0
    total["per_instant"] = {
        "sensor_instants": int(fa.size),
        "sensor_instants_not_separated": int((~sep).sum()),
        "with_faulty_window": int(tested.sum()),
        "with_faulty_window_not_separated": int((tested & ~sep).sum()),
        "with_false_alarm": int(fa.sum()),
        "with_missed_detection": int(md.sum()),
        "with_missed_detection_separated": int((md & sep).sum()),
        "with_missed_detection_not_separated": int((md & ~sep).sum()),
        "with_ambiguous_residual": int((acc["ambiguous"][tau:] > 0).sum()),
        "exact": int((~fa & ~md).sum()),
        "missed_instants_per_sensor": [(np.flatnonzero(md[:, s]) + tau).tolist()
                                       for s in range(S)],
    }
    total["dwell"] = int(dwell)
    total["scenarios"] = n_scenarios
    return total


def _check(n_trials: int, batch: int, scenarios: list[Scenario]) -> None:
    if n_trials < 1 or batch < 1:
        raise ValueError(f"n_trials and batch must be >= 1; got {n_trials}, {batch}")
    if not scenarios:
        raise ValueError("need at least one scenario")


def score_reference(design: FDIDesign, xbar: np.ndarray, ubar: np.ndarray,
                    scenarios: list[Scenario], n_trials: int, rng: np.random.Generator | int,
                    dwell: int, batch: int = BATCH, bar: tqdm | None = None) -> dict:
    """Run ``n_trials`` closed-loop trials on one reference, in this process, and count what
    happened (:func:`reference_campaign` runs the same count on the campaign runner).

    Parameters
    ----------
    design : FDIDesign
    xbar, ubar : ndarray, shapes (T + 1, n), (T, m)
        The reference (must obey (2); checked by ``simulate_fdi``).
    scenarios : list of list of (sensor, onset, end)
        Trial ``j`` runs scenario ``j % len(scenarios)``.
    n_trials : int
    rng : numpy Generator or seed
        Drawn from batch after batch.
    dwell : int
        Extra exclusion of a flagged estimator (see ``simulate_fdi``).
    batch : int
        Trials simulated together.
    bar : tqdm, optional
        Progress bar advanced by the number of trials.

    Returns
    -------
    dict
        The summed counts of :func:`score_batch` (``false_alarms``, ``missed_detections``,
        ``missed_where_separated`` / ``missed_where_not_separated``, ``max_delay``,
        ``delay_histogram``, ``ambiguous_*``, ...), and ``per_instant``: numbers of fast
        sensor-instants ``tau <= k < T`` tested, with a false alarm, with a missed detection
        (split by (17)), and with an ambiguous residual.
    """
    _check(n_trials, batch, scenarios)
    rng = np.random.default_rng(rng)
    xbar = np.asarray(xbar, dtype=float)
    ubar = np.asarray(ubar, dtype=float)
    separated = separated_instants(design, xbar, ubar)
    parts = []
    for start in range(0, n_trials, batch):
        trials = np.arange(start, min(start + batch, n_trials))
        parts.append(score_chunk(rng, trials, design, xbar, ubar, scenarios, dwell, separated))
        if bar is not None:
            bar.update(trials.size)
    return summarise(parts, separated, ubar.shape[0], design.tau, dwell, len(scenarios))


def reference_campaign(runner: CampaignRunner, name: str, design: FDIDesign, xbar: np.ndarray,
                       ubar: np.ndarray, scenarios: list[Scenario], n_trials: int,
                       dwell: int, batch: int = BATCH) -> dict:
    """:func:`score_reference` as the campaign ``reference-<name>`` of ``runner``: chunks of
    ``batch`` trials, chunk ``c`` seeded by ``SeedSequence((SEED, crc32(name)), spawn_key=(c,))``
    (:func:`reference_seed_words`)."""
    _check(n_trials, batch, scenarios)
    xbar = np.asarray(xbar, dtype=float)
    ubar = np.asarray(ubar, dtype=float)
    separated = separated_instants(design, xbar, ubar)
    fn = functools.partial(score_chunk, design=design, xbar=xbar, ubar=ubar,
                           scenarios=scenarios, dwell=dwell, separated=separated)
    res = runner.run(f"reference-{name}", fn, n_trials, seed=reference_seed_words(name),
                     chunk_size=batch, inputs=INPUTS,
                     params={"xbar": xbar, "ubar": ubar, "scenarios": scenarios,
                             "dwell": dwell})
    return summarise(res.chunks, separated, ubar.shape[0], design.tau, dwell, len(scenarios))


def reference_seed_words(name: str) -> tuple[int, int]:
    """The campaign seed of one reference, independent of which other references exist."""
    return SEED, zlib.crc32(name.encode())


# ----------------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "data" / "governor")
    parser.add_argument("--runs", type=Path, default=RUNS, help="runs.json of governor_run")
    add_store_argument(parser, ROOT / "build" / "campaigns")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    design = paper_design()
    governed, runs = load_references(args.runs)
    settings = runs["settings"]
    refs = {"ideal": ideal_reference(int(settings["steps_per_turn"]), int(settings["n_steps"]))}
    refs.update(governed)
    seps = {name: separated_instants(design, xb, ub) for name, (xb, ub) in refs.items()}
    scen = {name: fault_scenarios(seps[name], design.tau) for name in refs}
    dwell, rec = dwell_for(design, refs, scen)

    result: dict = {
        "seed": SEED, "tau": design.tau, "trials_per_reference": TRIALS, "batch": BATCH,
        "noise": "mixed (per trial: box vertices or uniform inside)", "initial": "random",
        "durations": list(DURATIONS), "onset_spacing": ONSET_SPACING,
        "near_violation_offsets": list(NEAR_OFFSETS),
        "dwell": {"dwell": dwell, "recovery_per_reference": rec,
                  "rule": "max recovery steps over all repaired faults + tau - 1"},
        "governor_settings": settings, "references": {},
    }
    with CampaignRunner(store=args.store / "governor_fdi_loop") as runner:
        for name, (xb, ub) in refs.items():
            source = ("circle_slow_reference + SlowModel.fast_reference" if name == "ideal"
                      else f"runs.json runs[{name!r}]")
            sep = separation_summary(design, xb, ub)
            if name == "ideal":
                sep["matches_runs_json"] = (sep["violating_instants"]
                                            == runs["ideal_reference"]["violating_instants"])
            counts = reference_campaign(runner, name, design, xb, ub, scen[name], TRIALS, dwell)
            result["references"][name] = {"source": source, "separation": sep,
                                          "counts": counts}
        print(runner.store_summary())  # chunks loaded, computed, rejected (damaged) and redone
    result["summary"] = {
        name: {"violating_instants": r["separation"]["violating_instants"],
               "violating_instants_per_sensor": r["separation"]["violating_instants_per_sensor"],
               "trials": r["counts"]["trials"], "false_alarms": r["counts"]["false_alarms"],
               "missed_detections": r["counts"]["missed_detections"],
               "missed_where_separated": r["counts"]["missed_where_separated"],
               "missed_where_not_separated": r["counts"]["missed_where_not_separated"],
               "ambiguous_faulty": r["counts"]["ambiguous_faulty"],
               "max_delay": r["counts"]["max_delay"],
               "max_delay_separated": r["counts"]["max_delay_separated"],
               "undetected_faults": r["counts"]["undetected_faults"],
               "faults": r["counts"]["faults"],
               "exact_sensor_instants": r["counts"]["per_instant"]["exact"],
               "sensor_instants": r["counts"]["per_instant"]["sensor_instants"]}
        for name, r in result["references"].items()}
    out: Path = args.out
    path = write_json(out / "fdi_loop.json", result)
    write_manifest(out, "governor_fdi_loop", inputs=INPUTS, artifacts=[path], seed=SEED)
    print(f"wrote {path} ({TRIALS * len(refs)} trials, dwell {dwell}, "
          f"{time.perf_counter() - t0:.1f} s)")
    for name, s in result["summary"].items():
        print(f"{name:18s} (17) fails at {s['violating_instants']:3d} instants "
              f"{s['violating_instants_per_sensor']}; false alarms {s['false_alarms']}, missed "
              f"{s['missed_detections']} (separated {s['missed_where_separated']}, not "
              f"{s['missed_where_not_separated']}), ambiguous {s['ambiguous_faulty']}, max delay "
              f"{s['max_delay']} (separated {s['max_delay_separated']}), undetected "
              f"{s['undetected_faults']}/{s['faults']}, exact {s['exact_sensor_instants']}/"
              f"{s['sensor_instants']}, trials {s['trials']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
