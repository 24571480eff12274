"""Pipeline: detection performance of the NCS FDI observer under measurement noise.

The paper (Zheng, Fang, Wang & Li; example of Sec. 5) simulates its residual without measurement
noise. Here the reconstructed example (:func:`ftcbook.ncs.example.example_plant`, tau = 1) runs
with a uniform random disturbance ``d in [-1, 1]``, Gaussian noise of standard deviation ``sigma``
on both outputs and a step fault (sensor or actuator, amplitude ``AMPLITUDE``) from sample
``K_FAULT``. Two observers:

* ``decoupled``: Q = [1, -1] and F by left-eigenvector assignment (free eigenvalue 0.3), so
  ``G_rd = 0`` (:func:`ftcbook.ncs.eigenstructure.decoupled_observer`);
* ``not_decoupled``: the same Q (so ``Q C Gamma_d = 0``, step 1 only) with F from plain pole
  placement at {0.3, 0.35}: the disturbance leaks into the residual through the dynamics.

For each threshold J the alarm is ``|r(k)| > J`` with ``r`` of eq. (9) (known at ``k + tau``).
Reported per threshold: the per-sample false-alarm rate before the fault, the probability of at
least one false alarm in the ``K_FAULT - K_SETTLE`` healthy samples, the detection probability
within the horizon and the mean detection delay (samples after the fault onset, plus the tau
samples the residual waits for ``y(k)``). Each (sigma, fault) case is a campaign of
:class:`ftcbook.book.campaign.CampaignRunner` (local Dask cluster by default,
``FTCBOOK_DASK_SCHEDULER`` for a scheduler address or ``sync``): chunks of ``CHUNK`` runs,
vectorised over the runs, chunk ``c`` seeded from ``(SEED, crc32(case))`` and ``c``, each
returning integer counts summed in run order, so the artifact does not depend on the number of
workers. The batch simulator is checked against :func:`ftcbook.ncs.observer.simulate` on the
first run of every case. Finished chunks are kept under ``--store`` (default
``build/campaigns/ncs_detection``).

    python pipelines/ncs_detection.py --out data/ncs
"""

from __future__ import annotations

import argparse
import functools
import math
import time
import zlib
from pathlib import Path

import numpy as np
from scipy.signal import place_poles

from ftcbook.book.campaign import CampaignRunner, add_store_argument
from ftcbook.book.manifest import library_sources, write_json, write_manifest
from ftcbook.ncs import observer as no
from ftcbook.ncs.eigenstructure import decoupled_observer
from ftcbook.ncs.example import example_plant, stabilising_feedback

ROOT = Path(__file__).resolve().parents[1]
INPUTS = [Path(__file__), *library_sources()]
SEED = 2004
RUNS = 20000
CHUNK = 5000
"""Runs per chunk of the campaign runner."""
K = 60
K_FAULT = 30
K_SETTLE = 5
AMPLITUDE = 1.0
SIGMAS = (0.02, 0.1)
THRESHOLDS = np.round(np.geomspace(0.01, 6.0, 41), 6)
TAU = 1
FREE_EIGENVALUE = 0.3


def observers(plant: no.SampledPlant) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``name -> (Q, F)`` for the two observers compared."""
    Q = np.array([[1.0, -1.0]])
    dec = decoupled_observer(plant.Phi, plant.C, plant.Gamma_d, TAU, [FREE_EIGENVALUE], Q=Q)
    G = plant.C @ np.linalg.inv(plant.Phi)
    F_plain = place_poles(plant.Phi.T, G.T, [0.3, 0.35]).gain_matrix.T
    return {"decoupled": (Q, dec.F), "not_decoupled": (Q, F_plain)}


def batch_residual(plant: no.SampledPlant, Q, F, Kc, d, f, v) -> np.ndarray:
    """Residual (9) for a batch of runs (arrays ``(R, K, .)``), tau = 1, ``u = -K_c xhat``,
    ``x(0) = xhat(0) = 0``."""
    R = d.shape[0]
    n = plant.n
    Pinv = np.linalg.inv(plant.Phi)
    x = np.zeros((R, n))
    xh = np.zeros((R, n))
    y_prev = np.zeros((R, plant.C.shape[0]))  # y(-1) = C Phi^-1 x(0) = 0
    u_prev = np.zeros((R, plant.Gamma.shape[1]))
    r = np.zeros((R, K))
    for k in range(K):
        y = x @ plant.C.T + f[:, k] @ plant.D.T + v[:, k]
        r[:, k] = ((y - xh @ plant.C.T) @ Q.T)[:, 0]
        w = y_prev
        what = xh @ (plant.C @ Pinv).T - u_prev @ (plant.C @ Pinv @ plant.Gamma).T
        u = -xh @ Kc.T
        x_next = (x @ plant.Phi.T + u @ plant.Gamma.T + d[:, k] @ plant.Gamma_d.T
                  + f[:, k] @ plant.Gamma_f.T)
        xh = xh @ plant.Phi.T + u @ plant.Gamma.T + (w - what) @ F.T
        x, y_prev, u_prev = x_next, y, u
    return r


def counts(r: np.ndarray) -> dict[str, np.ndarray]:
    """Integer counts, per threshold J, behind the statistics of ``|r| > J`` (:func:`scores`)."""
    healthy = np.abs(r[:, K_SETTLE:K_FAULT])[:, :, None] > THRESHOLDS  # (R, samples, J)
    hit = np.abs(r[:, K_FAULT:])[:, :, None] > THRESHOLDS
    detected = np.any(hit, axis=1)  # (R, J)
    delay = np.argmax(hit, axis=1) + TAU
    return {"runs": np.array(r.shape[0]), "healthy_alarms": healthy.sum(axis=(0, 1)),
            "runs_with_false_alarm": np.any(healthy, axis=1).sum(axis=0),
            "detected": detected.sum(axis=0), "delay_sum": np.where(detected, delay, 0).sum(axis=0)}


def scores(parts: list[dict[str, np.ndarray]]) -> dict[str, list[float]]:
    """False-alarm and detection statistics of ``|r| > J`` for every threshold J, from the
    :func:`counts` of all chunks."""
    tot = {k: sum(p[k] for p in parts) for k in parts[0]}
    runs = int(tot["runs"])
    det = tot["detected"]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_delay = np.where(det > 0, tot["delay_sum"] / det, np.nan)
    return {"false_alarm_rate": (tot["healthy_alarms"] / (runs * (K_FAULT - K_SETTLE))).tolist(),
            "false_alarm_probability": (tot["runs_with_false_alarm"] / runs).tolist(),
            "detection_probability": (det / runs).tolist(),
            "mean_delay": mean_delay.tolist()}


def case_chunk(rng: np.random.Generator, trials: np.ndarray, plant: no.SampledPlant,
               obs: dict[str, tuple[np.ndarray, np.ndarray]], Kc: np.ndarray, sigma: float,
               fault: str) -> tuple[dict[str, dict[str, np.ndarray]], float | None]:
    """:func:`counts` of every observer on the runs ``trials`` of one case; the chunk holding
    run 0 also checks the batch loop against :func:`ftcbook.ncs.observer.simulate` on it."""
    R = trials.size
    d = rng.uniform(-1.0, 1.0, (R, K, 1))
    v = sigma * rng.standard_normal((R, K, 2))
    f = np.zeros((R, K, 2))
    f[:, K_FAULT:, 0 if fault == "sensor" else 1] = AMPLITUDE
    out, err = {}, None
    for name, (Q, F) in obs.items():
        r = batch_residual(plant, Q, F, Kc, d, f, v)
        if err is None and trials[0] == 0:  # the batch loop must agree with the simulator
            sim = no.simulate(plant, F, Q, TAU, np.zeros((K, 1)), d[0], f[0], noise=v[0],
                              feedback=Kc)
            err = float(np.max(np.abs(sim.r[:, 0] - r[0])))
            if err > 1e-9:
                raise RuntimeError(f"batch residual differs from simulate() by {err:.2e}")
        out[name] = counts(r)
    return out, err


def main(argv: list[str] | None = None) -> int:
    """Run the study and write ``detection.json`` and the manifest."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "ncs")
    add_store_argument(ap, ROOT / "build" / "campaigns")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    plant = example_plant()
    obs = observers(plant)
    Kc = stabilising_feedback(plant)   # eigenvalues 0.5, 0.6 (the plant is open-loop unstable)
    result = {"runs": RUNS, "horizon": K, "fault_at": K_FAULT, "settle": K_SETTLE,
              "amplitude": AMPLITUDE, "tau": TAU, "thresholds": THRESHOLDS,
              "free_eigenvalue": FREE_EIGENVALUE, "disturbance": "uniform [-1, 1]",
              "observers": {k: {"Q": Q, "F": F} for k, (Q, F) in obs.items()}, "cases": []}
    cases = [(s, fault) for s in SIGMAS for fault in ("sensor", "actuator")]
    errors = []
    with CampaignRunner(store=args.store / "ncs_detection") as runner:
        for sigma, fault in cases:
            case = f"{fault}-sigma{sigma:g}"
            fn = functools.partial(case_chunk, plant=plant, obs=obs, Kc=Kc, sigma=sigma,
                                   fault=fault)
            res = runner.run(case, fn, RUNS, seed=(SEED, zlib.crc32(case.encode())),
                             chunk_size=CHUNK, inputs=INPUTS,
                             params={"K": K, "K_FAULT": K_FAULT, "K_SETTLE": K_SETTLE,
                                     "AMPLITUDE": AMPLITUDE, "THRESHOLDS": THRESHOLDS,
                                     "TAU": TAU, "FREE_EIGENVALUE": FREE_EIGENVALUE})
            errors += [e for _, e in res.chunks if e is not None]
            for name in obs:
                result["cases"].append({"sigma": sigma, "fault": fault, "observer": name,
                                        **scores([part[name] for part, _ in res.chunks])})
        print(runner.store_summary())  # chunks loaded, computed, rejected (damaged) and redone
    # The cross-check's error is rounding (1e-12 here), which differs between CPUs' BLAS
    # kernels: the artifact keeps its decade, so that `make verify` compares what is reproducible.
    worst = max(errors)
    result["batch_check_error_decade"] = 10.0 ** math.ceil(math.log10(worst)) if worst else 0.0
    result["chunk_size"] = CHUNK
    path = write_json(args.out / "detection.json", result)
    write_manifest(args.out, "ncs_detection", inputs=INPUTS, artifacts=[path], seed=SEED)
    print(f"wrote {path} ({len(result['cases'])} cases x {RUNS} runs, "
          f"{time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
