"""Pipeline: time our batched Newton-Euler recursion against Pinocchio and Drake.

On 10^4 random states (seed 0) of each arm model, after checking that the three libraries agree to
1e-10, times (best of ``--repeats``, per state): our batched ``inverse_dynamics`` on all states in
one call; Pinocchio's ``rnea`` and Drake's ``CalcInverseDynamics`` (gravity included) called from
Python once per state; our ``inverse_dynamics`` called once per state; and our batched
``mass_matrix`` against Pinocchio's ``crba`` loop. Wall-clock times are not reproducible: the
output is a timing artifact, recorded in the manifest but never compared.

    python pipelines/bench_manipulator.py --out data/manipulator [--states 10000] [--repeats 7]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pinocchio as pin
from pydrake.multibody.tree import MultibodyForces
from tqdm import tqdm

from ftcbook.arm.multibody import drake_inverse_dynamics, drake_plant, pinocchio_model
from ftcbook.arm.newton_euler import inverse_dynamics, mass_matrix
from ftcbook.arm.parameters import ArmParameters, irb120_distributed, irb120_point_mass
from ftcbook.book.benchmarking import best_times, machine_info
from ftcbook.book.manifest import library_sources, write_json, write_manifest

SEED = 0
TOL = 1e-10
"""Largest disagreement allowed between the libraries before timing (N m, kg m^2)."""
SINGLE_LOOP_STATES = 1000
"""Our code called one state at a time costs ~10^2 us per call: time it on this many states."""
ROOT = Path(__file__).resolve().parents[1]
MODELS = {"point_mass": irb120_point_mass, "distributed": irb120_distributed}


def bench_model(arm: ArmParameters, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                repeats: int, progress: tqdm) -> dict:
    """Agreement, per-state times and ratios for one arm model."""
    model, data = pinocchio_model(arm)
    plant, context = drake_plant(arm)
    n = len(q)
    forces = MultibodyForces(plant)

    def ours_batched() -> np.ndarray:
        return inverse_dynamics(arm, q, qd, qdd)

    def pinocchio_loop() -> np.ndarray:
        out = np.empty((n, 3))
        for k in range(n):
            out[k] = pin.rnea(model, data, q[k], qd[k], qdd[k])
        return out

    def drake_loop() -> np.ndarray:
        out = np.empty((n, 3))
        for k in range(n):
            plant.SetPositions(context, q[k])
            plant.SetVelocities(context, qd[k])
            plant.CalcForceElementsContribution(context, forces)  # gravity
            out[k] = plant.CalcInverseDynamics(context, qdd[k], forces)
        return out

    m = min(n, SINGLE_LOOP_STATES)

    def ours_single_loop() -> np.ndarray:
        out = np.empty((m, 3))
        for k in range(m):
            out[k] = inverse_dynamics(arm, q[k], qd[k], qdd[k])
        return out

    def ours_mass_batched() -> np.ndarray:
        return mass_matrix(arm, q)

    def pinocchio_crba_loop() -> np.ndarray:
        out = np.empty((n, 3, 3))
        for k in range(n):
            out[k] = pin.crba(model, data, q[k])
        return np.triu(out) + np.triu(out, 1).transpose(0, 2, 1)  # crba fills the upper half

    progress.set_postfix_str(f"{arm.name}: agreement")
    tau = ours_batched()
    agreement = {
        "inverse_dynamics_ours_vs_pinocchio": np.abs(tau - pinocchio_loop()).max(),
        "inverse_dynamics_ours_vs_drake": np.abs(tau - drake_loop()).max(),
        "inverse_dynamics_drake_helper_vs_raw_loop":
            np.abs(drake_inverse_dynamics(plant, context, q, qd, qdd) - drake_loop()).max(),
        "inverse_dynamics_ours_single_vs_batched": np.abs(ours_single_loop() - tau[:m]).max(),
        "mass_matrix_ours_vs_pinocchio": np.abs(ours_mass_batched() - pinocchio_crba_loop()).max(),
    }
    bad = {k: v for k, v in agreement.items() if not v <= TOL}
    if bad:
        raise RuntimeError(f"{arm.name}: libraries disagree beyond {TOL:g} before timing: {bad}")

    timed = {
        ("inverse_dynamics", "ours_batched"): (ours_batched, n),
        ("inverse_dynamics", "pinocchio_loop"): (pinocchio_loop, n),
        ("inverse_dynamics", "drake_loop"): (drake_loop, n),
        ("inverse_dynamics", "ours_single_state_loop"): (ours_single_loop, m),
        ("mass_matrix", "ours_batched"): (ours_mass_batched, n),
        ("mass_matrix", "pinocchio_crba_loop"): (pinocchio_crba_loop, n),
    }
    progress.set_postfix_str(f"{arm.name}: timing")
    best = best_times({key: fn for key, (fn, _) in timed.items()}, repeats, progress)
    per_state: dict[str, dict[str, float]] = {"inverse_dynamics": {}, "mass_matrix": {}}
    for (quantity, method), (_, count) in timed.items():
        per_state[quantity][method] = best[quantity, method] / count
    t, tm = per_state["inverse_dynamics"], per_state["mass_matrix"]
    ratios = {
        "ours_batched/pinocchio": t["ours_batched"] / t["pinocchio_loop"],
        "ours_batched/drake": t["ours_batched"] / t["drake_loop"],
        "pinocchio/drake": t["pinocchio_loop"] / t["drake_loop"],
        "ours_single_state/ours_batched": t["ours_single_state_loop"] / t["ours_batched"],
        "mass_matrix_ours_batched/pinocchio": tm["ours_batched"] / tm["pinocchio_crba_loop"],
    }
    return {"name": arm.name, "agreement_max_abs": agreement,
            "seconds_per_state": per_state, "ratios": ratios,
            "target_met_ours_batched_at_most_half_of_pinocchio":
                ratios["ours_batched/pinocchio"] <= 0.5}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "data" / "manipulator")
    parser.add_argument("--states", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    if args.states < 1 or args.repeats < 1:
        parser.error("--states and --repeats must be positive")
    rng = np.random.default_rng(SEED)
    q = rng.uniform(-np.pi, np.pi, (args.states, 3))
    qd = rng.uniform(-3.0, 3.0, (args.states, 3))
    qdd = rng.uniform(-10.0, 10.0, (args.states, 3))
    models = {}
    with tqdm(total=args.repeats * len(MODELS), desc="benchmark", unit="round") as progress:
        for key, make in MODELS.items():
            models[key] = bench_model(make(), q, qd, qdd, args.repeats, progress)
    result = {
        "states": args.states,
        "single_state_loop_states": min(args.states, SINGLE_LOOP_STATES),
        "repeats": args.repeats,
        "seed": SEED,
        "timing": "best of `repeats` wall-clock runs (time.perf_counter), divided by the states",
        "state_distribution": {"q_rad": [-np.pi, np.pi], "qd_rad_s": [-3.0, 3.0],
                               "qdd_rad_s2": [-10.0, 10.0]},
        "machine": machine_info(),
        "models": models,
    }
    bench = write_json(args.out / "bench.json", result)
    write_manifest(args.out, "bench_manipulator",
                   inputs=[Path(__file__), *library_sources()],
                   artifacts=[], seed=SEED, timing=[bench])
    for key, res in models.items():
        t, r = res["seconds_per_state"], res["ratios"]
        print(f"{key}: per state (us) " + ", ".join(
            f"{q_}/{m_} {v * 1e6:.3f}" for q_, d in t.items() for m_, v in d.items()))
        print(f"{key}: ratios " + ", ".join(f"{k} {v:.3f}" for k, v in r.items()))


if __name__ == "__main__":
    main()
