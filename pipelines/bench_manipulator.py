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
import ctypes
import shutil
import time
from pathlib import Path

import casadi
import numpy as np
import pinocchio as pin
from pydrake.multibody.tree import MultibodyForces
from tqdm import tqdm

from ftcbook.arm import compiled_dynamics as cd
from ftcbook.arm.multibody import drake_inverse_dynamics, drake_plant, pinocchio_model
from ftcbook.arm.newton_euler import inverse_dynamics, mass_matrix
from ftcbook.arm.parameters import R_FIXED, ArmParameters, irb120_distributed, irb120_point_mass
from ftcbook.book.benchmarking import best_times, machine_info
from ftcbook.book.manifest import library_sources, write_json, write_manifest

PEER_CPP = r"""// Written at run time by pipelines/bench_manipulator.py.
// The thesis's arm in Pinocchio's C++ API, its algorithms looped in C++.
#include <string>
#include <Eigen/Core>
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/aba.hpp>

namespace pin = pinocchio;
typedef Eigen::Matrix<double, 3, 3, Eigen::RowMajor> RowMat3;
struct Arm {
  pin::Model model;
  pin::Data data;
  explicit Arm(const pin::Model& m) : model(m), data(m) {}
};

extern "C" {
void* peer_build(const double* rot, const double* origins, const double* masses,
                 const double* com, const double* inertia, double g) {
  pin::Model m;
  m.gravity.linear(Eigen::Vector3d(0.0, -g, 0.0));
  pin::JointIndex parent = 0;
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix3d R = Eigen::Map<const RowMat3>(rot + 9 * i);
    Eigen::Vector3d p = Eigen::Map<const Eigen::Vector3d>(origins + 3 * i);
    pin::JointIndex j = m.addJoint(parent, pin::JointModelRZ(), pin::SE3(R, p),
                                   "joint_" + std::to_string(i + 1));
    Eigen::Matrix3d J = Eigen::Map<const RowMat3>(inertia + 9 * i);
    Eigen::Vector3d c = Eigen::Map<const Eigen::Vector3d>(com + 3 * i);
    m.appendBodyToJoint(j, pin::Inertia(masses[i], c, J), pin::SE3::Identity());
    parent = j;
  }
  return new Arm(m);
}
void peer_free(void* h) { delete static_cast<Arm*>(h); }
int peer_rnea(void* h, const double* q, const double* qd, const double* qdd, double* tau,
              long long n) {
  Arm* a = static_cast<Arm*>(h);
  for (long long k = 0; k < n; ++k) {
    Eigen::Map<const Eigen::VectorXd> x(q + 3 * k, 3), v(qd + 3 * k, 3), dv(qdd + 3 * k, 3);
    Eigen::Map<Eigen::VectorXd>(tau + 3 * k, 3) = pin::rnea(a->model, a->data, x, v, dv);
  }
  return 0;
}
int peer_crba(void* h, const double* q, double* M, long long n) {
  Arm* a = static_cast<Arm*>(h);
  for (long long k = 0; k < n; ++k) {
    Eigen::Map<const Eigen::VectorXd> x(q + 3 * k, 3);
    pin::crba(a->model, a->data, x);
    a->data.M.triangularView<Eigen::StrictlyLower>() =
        a->data.M.transpose().triangularView<Eigen::StrictlyLower>();
    Eigen::Map<RowMat3>(M + 9 * k) = a->data.M;
  }
  return 0;
}
int peer_aba(void* h, const double* q, const double* qd, const double* tau, double* qdd,
             long long n) {
  Arm* a = static_cast<Arm*>(h);
  for (long long k = 0; k < n; ++k) {
    Eigen::Map<const Eigen::VectorXd> x(q + 3 * k, 3), v(qd + 3 * k, 3), t(tau + 3 * k, 3);
    Eigen::Map<Eigen::VectorXd>(qdd + 3 * k, 3) = pin::aba(a->model, a->data, x, v, t);
  }
  return 0;
}
}
"""
"""The compiled peer: the same arm built in Pinocchio's C++ API, rnea/crba/aba looped in C++."""

THROUGHPUT_C = r"""
/* 16 independent multiply-add chains: the machine's scalar double throughput (2 flops each). */
double ftc_muladd(long long n, double b, double c) {
  double a[16];
  for (int j = 0; j < 16; ++j) a[j] = 1.0 + j * 1e-3;
  for (long long k = 0; k < n; ++k)
    for (int j = 0; j < 16; ++j) a[j] = a[j] * b + c;
  double s = 0.0;
  for (int j = 0; j < 16; ++j) s += a[j];
  return s;
}
"""
BATCHES = (1, 10, 100, 1000, 10_000, 100_000)
"""Batch sizes of the compiled routes."""
_P = ctypes.c_void_p


def pinocchio_peer(arm: ArmParameters):
    """Handle and ctypes functions of :data:`PEER_CPP` for ``arm``, or the reason it failed."""
    import pinocchio

    prefix = Path(pinocchio.__file__).resolve().parents[4]   # .../cmeel.prefix
    eigen = Path(casadi.__file__).parent / "include" / "eigen3"
    gxx = shutil.which("g++")
    if gxx is None or not (prefix / "include" / "pinocchio").is_dir():
        return None, "no g++ or no Pinocchio headers in the pin wheel"
    flags = ("-std=c++17", "-O3", "-march=native", "-DNDEBUG", "-shared", "-fPIC", "-w",
             "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
             "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
             f"-I{prefix / 'include'}", "-isystem", str(eigen), f"-Wl,-rpath,{prefix / 'lib'}")
    try:
        lib = ctypes.CDLL(str(cd.build(PEER_CPP, gxx, flags, suffix=".cpp")))
    except (RuntimeError, OSError) as err:
        return None, f"compiled Pinocchio could not be built: {str(err)[:300]}"
    lib.peer_build.restype = _P
    lib.peer_build.argtypes = [_P] * 5 + [ctypes.c_double]
    for name, n_arr in (("peer_rnea", 5), ("peer_crba", 3), ("peer_aba", 5)):
        getattr(lib, name).argtypes = [_P] * n_arr + [ctypes.c_longlong]
    data = [np.ascontiguousarray(a, dtype=float) for a in
            (R_FIXED, arm.origins, arm.masses, arm.com, arm.inertia)]
    handle = lib.peer_build(*(a.ctypes.data for a in data), arm.gravity)
    return (lib, handle), "Pinocchio 4 rnea/crba/aba, g++ -O3 -march=native, looped in C++"


def scalar_throughput(repeats: int) -> float:
    """Scalar double flops per second of a compiled multiply-add loop (vectorisation off)."""
    flags = (*cd.CFLAGS, "-fno-tree-vectorize", "-fno-tree-slp-vectorize")
    lib = ctypes.CDLL(str(cd.build(THROUGHPUT_C, cd.compiler(), flags)))
    lib.ftc_muladd.restype = ctypes.c_double
    lib.ftc_muladd.argtypes = [ctypes.c_longlong, ctypes.c_double, ctypes.c_double]
    n = 2_000_000
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        lib.ftc_muladd(n, 0.999999, 1e-7)
        best = min(best, time.perf_counter() - t0)
    return 2 * 16 * n / best


def compiled_rows(arm: ArmParameters, q, qd, qdd, repeats: int, progress: tqdm) -> dict:
    """Compiled CasADi route (Python API and raw ctypes) against compiled Pinocchio, per batch."""
    c = cd.CompiledDynamics(arm)
    peer, peer_note = pinocchio_peer(arm)
    tau_ref = inverse_dynamics(arm, q, qd, qdd)
    out = np.empty_like(q)
    fns, calls = {}, {}
    lib, h = peer if peer is not None else (None, None)
    raw = c._loops["tau"]
    for n in BATCHES:
        reps = max(1, 20_000 // n)
        calls[n] = reps
        a, b, d = (x[:n] for x in (q, qd, qdd))
        a1, b1, d1 = q[0].copy(), qd[0].copy(), qdd[0].copy()
        ptrs = [x.ctypes.data for x in (a, b, d)] + [out.ctypes.data]
        if n == 1:
            fns["ours", n] = lambda a1=a1, b1=b1, d1=d1, r=reps: [
                c.inverse_dynamics(a1, b1, d1) for _ in range(r)]
        else:
            fns["ours", n] = lambda a=a, b=b, d=d, r=reps: [
                c.inverse_dynamics(a, b, d) for _ in range(r)]
        fns["ours_raw", n] = lambda p=ptrs, n=n, r=reps: [raw(*p, n) for _ in range(r)]
        if peer is not None:
            fns["peer", n] = lambda p=ptrs, n=n, r=reps: [lib.peer_rnea(h, *p, n)
                                                          for _ in range(r)]
    n = len(q)
    M_out, a_out = np.empty((n, 3, 3)), np.empty_like(q)
    fns["ours_mass", n] = lambda: c.mass_matrix(q)
    fns["ours_fd", n] = lambda: c.forward_dynamics(q, qd, tau_ref)
    calls[n] = calls.get(n, 1)
    agreement = {"compiled_vs_numpy_tau": float(np.abs(c.inverse_dynamics(q, qd, qdd)
                                                       - tau_ref).max())}
    if peer is not None:
        fns["peer_mass", n] = lambda: lib.peer_crba(h, q.ctypes.data, M_out.ctypes.data, n)
        fns["peer_fd", n] = lambda: lib.peer_aba(h, q.ctypes.data, qd.ctypes.data,
                                                 tau_ref.ctypes.data, a_out.ctypes.data, n)
        lib.peer_rnea(h, q.ctypes.data, qd.ctypes.data, qdd.ctypes.data, out.ctypes.data, n)
        fns["peer_mass", n](), fns["peer_fd", n]()
        agreement |= {"compiled_pinocchio_vs_numpy_tau": float(np.abs(out - tau_ref).max()),
                      "compiled_pinocchio_vs_numpy_mass":
                          float(np.abs(M_out - mass_matrix(arm, q)).max()),
                      "compiled_pinocchio_vs_numpy_fd": float(np.abs(a_out - qdd).max())}
    progress.set_postfix_str(f"{arm.name}: compiled routes")
    best = best_times(fns, repeats, progress)
    per_state = {}
    for (method, size), t in best.items():
        reps = 1 if method.endswith(("_mass", "_fd")) else calls[size]
        per_state.setdefault(method, {})[str(size)] = t / reps / size
    return {"peer": peer_note, "agreement_max_abs": agreement, "seconds_per_state": per_state,
            "operation_counts": cd.operation_counts(arm)}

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


def summarise(t: dict, floor: float) -> dict:
    """Fixed cost per call (a batch of one; and the intercept of ``c0 + c1 n``), ratios to the
    peer per batch size and to the flop floor, and which of the issue's targets are met."""
    n = np.array(BATCHES, dtype=float)
    total = np.array([t["ours"][str(b)] * b for b in BATCHES])
    # relative least squares (each batch weighted by 1 / its time), so the large batches do
    # not swamp the intercept
    A = np.column_stack([np.ones_like(n), n]) / total[:, None]
    c0, c1 = np.linalg.lstsq(A, np.ones_like(n), rcond=None)[0]
    res = {"fixed_cost_s": {"ours_batch_of_one": t["ours"]["1"],
                            "ours_raw_batch_of_one": t["ours_raw"]["1"], "ours_fit_c0": c0,
                            "ours_fit_c1": c1},
           "ratios": {"ours_raw/floor": {k: v / floor for k, v in t["ours_raw"].items()}}}
    if "peer" in t:
        res["ratios"] |= {f"{m}/peer": {k: t[m][k] / t["peer"][k] for k in t["peer"]}
                          for m in ("ours", "ours_raw")}
        big = str(BATCHES[-1])
        res["ratios"]["mass/peer"] = t["ours_mass"][big] / t["peer_mass"][big]
        res["ratios"]["fd/peer"] = t["ours_fd"][big] / t["peer_fd"][big]
    res["targets"] = {
        "at_most_peer_at_every_batch": "peer" in t and max(res["ratios"]["ours/peer"].values())
        <= 1.0,
        "fixed_cost_below_2us": t["ours"]["1"] < 2e-6,
        "within_2x_of_floor": min(res["ratios"]["ours_raw/floor"].values()) <= 2.0}
    return res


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
    big = rng.uniform(-1.0, 1.0, (max(BATCHES), 9)) * np.repeat([np.pi, 3.0, 10.0], 3)
    qb, qdb, qddb = (np.ascontiguousarray(big[:, 3 * k:3 * k + 3]) for k in range(3))
    with tqdm(total=2 * args.repeats * len(MODELS), desc="benchmark", unit="round") as progress:
        for key, make in MODELS.items():
            models[key] = bench_model(make(), q, qd, qdd, args.repeats, progress)
            models[key]["compiled"] = compiled_rows(make(), qb, qdb, qddb, args.repeats,
                                                    progress)
    throughput = scalar_throughput(args.repeats)
    for m in models.values():
        comp = m["compiled"]
        comp["scalar_flops_per_s"] = throughput
        comp["floor_seconds_per_state"] = comp["operation_counts"]["tau"]["flops"] / throughput
        comp |= summarise(comp["seconds_per_state"], comp["floor_seconds_per_state"])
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
        comp = res["compiled"]
        print(f"{key}: compiled peer: {comp['peer']}; floor "
              f"{comp['floor_seconds_per_state'] * 1e9:.1f} ns/state; targets {comp['targets']}")
        for method, d in comp["seconds_per_state"].items():
            print(f"  {method}: " + ", ".join(f"{b} {v * 1e9:.1f} ns" for b, v in d.items()))


if __name__ == "__main__":
    main()
