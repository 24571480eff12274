"""Pipeline: detection performance of the NCS FDI observer under measurement noise.

The paper (Zheng, Fang, Wang & Li; example of Sec. 5) simulates its residual without measurement
noise. Here the reconstructed example (:func:`example_plant`, tau = 1) runs with a uniform random
disturbance ``d in [-1, 1]``, Gaussian noise of standard deviation ``sigma`` on both outputs and a
step fault (sensor or actuator, amplitude ``AMPLITUDE``) from sample ``K_FAULT``. Two observers:

* ``decoupled``: Q = [1, -1] and F by left-eigenvector assignment (free eigenvalue 0.3), so
  ``G_rd = 0`` (:func:`ftcbook.eigenstructure.decoupled_observer`);
* ``not_decoupled``: the same Q (so ``Q C Gamma_d = 0``, step 1 only) with F from plain pole
  placement at {0.3, 0.35}: the disturbance leaks into the residual through the dynamics.

For each threshold J the alarm is ``|r(k)| > J`` with ``r`` of eq. (9) (known at ``k + tau``).
Reported per threshold: the per-sample false-alarm rate before the fault, the probability of at
least one false alarm in the ``K_FAULT - K_SETTLE`` healthy samples, the detection probability
within the horizon and the mean detection delay (samples after the fault onset, plus the tau
samples the residual waits for ``y(k)``). Vectorised over runs; the batch simulator is checked
against :func:`ftcbook.ncs_observer.simulate` on the first run.

    python pipelines/ncs_detection.py --out data/ncs
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.signal import place_poles
from tqdm import tqdm

from ftcbook import ncs_observer as no
from ftcbook.eigenstructure import decoupled_observer
from ftcbook.manifest import write_json, write_manifest

ROOT = Path(__file__).resolve().parents[1]
LIB = ROOT / "lib" / "ftcbook"
INPUTS = [Path(__file__), LIB / "ncs_observer.py", LIB / "eigenstructure.py"]
SEED = 2004
RUNS = 20000
K = 60
K_FAULT = 30
K_SETTLE = 5
AMPLITUDE = 1.0
SIGMAS = (0.02, 0.1)
THRESHOLDS = np.round(np.geomspace(0.01, 6.0, 41), 6)
TAU = 1
FREE_EIGENVALUE = 0.3


def example_plant() -> no.SampledPlant:
    """The reconstructed example of Sec. 5 (chapter 3, Sec. 2): f = (sensor, actuator)."""
    A = np.ones((2, 2))
    return no.sample_plant(A, [[1.0], [0.0]], [[1.0], [1.0]], [[0.0, 1.0], [0.0, 0.0]],
                           np.eye(2), [[0.0, 0.0], [1.0, 0.0]], 1.0)


def observers(plant: no.SampledPlant) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``name -> (Q, F)`` for the two observers compared."""
    Q = np.array([[1.0, -1.0]])
    dec = decoupled_observer(plant.Phi, plant.C, plant.Gamma_d, TAU, [FREE_EIGENVALUE], Q=Q)
    G = plant.C @ np.linalg.inv(plant.Phi)
    F_plain = place_poles(plant.Phi.T, G.T, [0.3, 0.35]).gain_matrix.T
    return {"decoupled": (Q, dec.F), "not_decoupled": (Q, F_plain)}


def controller(plant: no.SampledPlant) -> np.ndarray:
    """State feedback ``u = -K_c xhat`` (eigenvalues 0.5, 0.6): the plant is open-loop unstable."""
    return place_poles(plant.Phi, plant.Gamma, [0.5, 0.6]).gain_matrix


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


def scores(r: np.ndarray) -> dict[str, list[float]]:
    """False-alarm and detection statistics of ``|r| > J`` for every threshold J."""
    healthy = np.abs(r[:, K_SETTLE:K_FAULT])
    faulty = np.abs(r[:, K_FAULT:])
    out = {"false_alarm_rate": [], "false_alarm_probability": [], "detection_probability": [],
           "mean_delay": []}
    for J in THRESHOLDS:
        out["false_alarm_rate"].append(float(np.mean(healthy > J)))
        out["false_alarm_probability"].append(float(np.mean(np.any(healthy > J, axis=1))))
        hit = faulty > J
        detected = np.any(hit, axis=1)
        out["detection_probability"].append(float(np.mean(detected)))
        delay = np.argmax(hit, axis=1)[detected] + TAU
        out["mean_delay"].append(float(np.mean(delay)) if delay.size else float("nan"))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the study and write ``detection.json`` and the manifest."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "ncs")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rng = np.random.default_rng(SEED)
    plant = example_plant()
    obs = observers(plant)
    Kc = controller(plant)
    result = {"runs": RUNS, "horizon": K, "fault_at": K_FAULT, "settle": K_SETTLE,
              "amplitude": AMPLITUDE, "tau": TAU, "thresholds": THRESHOLDS,
              "free_eigenvalue": FREE_EIGENVALUE, "disturbance": "uniform [-1, 1]",
              "observers": {k: {"Q": Q, "F": F} for k, (Q, F) in obs.items()}, "cases": []}
    cases = [(s, fault) for s in SIGMAS for fault in ("sensor", "actuator")]
    checked = False
    for sigma, fault in tqdm(cases, desc="ncs detection", unit="case"):
        d = rng.uniform(-1.0, 1.0, (RUNS, K, 1))
        v = sigma * rng.standard_normal((RUNS, K, 2))
        f = np.zeros((RUNS, K, 2))
        f[:, K_FAULT:, 0 if fault == "sensor" else 1] = AMPLITUDE
        for name, (Q, F) in obs.items():
            r = batch_residual(plant, Q, F, Kc, d, f, v)
            if not checked:  # the batch loop must agree with the library simulator
                sim = no.simulate(plant, F, Q, TAU, np.zeros((K, 1)), d[0], f[0], noise=v[0],
                                  feedback=Kc)
                err = float(np.max(np.abs(sim.r[:, 0] - r[0])))
                if err > 1e-9:
                    raise RuntimeError(f"batch residual differs from simulate() by {err:.2e}")
                result["batch_check_max_error"] = err
                checked = True
            result["cases"].append({"sigma": sigma, "fault": fault, "observer": name,
                                    **scores(r)})
    path = write_json(args.out / "detection.json", result)
    write_manifest(args.out, "ncs_detection", inputs=INPUTS, artifacts=[path], seed=SEED)
    print(f"wrote {path} ({len(result['cases'])} cases x {RUNS} runs, "
          f"{time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
