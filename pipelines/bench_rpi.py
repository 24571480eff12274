"""Pipeline: time the zonotope mRPI outer approximation against a vertex-enumeration baseline.

For the three estimation-error systems of the governor example (Stoican et al. 2018, Sec. 4),
``x~+ = (A - L^i C^i) x~ - L^i eta + E w`` with ``|eta| <= 0.1``, ``|w| <= 0.1`` and the printed
observer gains ``L^i`` (matched to the sensors by the poles they give, which must lie near
[0.9, 0.95]), and for ``eps`` in {1e-2, 1e-3, 1e-4}, this times (best of ``--repeats``):

* ours: :func:`ftcbook.sets.invariance.mrpi_outer` (Rakovic et al. 2005, Algorithm 1, on zonotopes:
  the search for ``s`` and ``alpha`` included), on the floats as they come (``outward=False``),
  like the baseline, by its default route (the compiled search of
  :mod:`ftcbook.sets.compiled_search` where a C compiler is found); beside it the numpy route
  (the reference search, the same ``s``) and the default, outward-rounded
  (:mod:`ftcbook.sets.outward`), whose extra cost is the rounding bounds;
* the baseline (the way pytope/MPT-style polytope code does it): ``F_s`` built from vertex sets by
  ``s - 1`` Minkowski sums (all pairwise vertex sums), each followed by
  ``scipy.spatial.ConvexHull`` to prune to the hull vertices, with *our* ``s`` and ``alpha`` given
  (so the baseline does strictly less work), then scaled by ``1/(1-alpha)``.

Each is timed warm (the second of two calls back to back) and cold (the first, right after
the other methods' turns): see :func:`warm_and_cold_times`. Both sets are checked to agree
(support functions in 64 directions, relative difference below 1e-9) before timing.

The scaling in the state dimension: for ``n`` in {2, 4, ..., 32}, a random Schur ``A`` (seeded,
spectral radius 0.9) and the unit box ``W``, ours against the *support-function floor*: the least
work any support-function method must do once ``s`` is known (the blocks ``A^i G``, ``i <= s``, by
doubling, and their supports on the facet normals of ``W`` and the unit vectors, in one pass),
with its flop count, and the *flop floor*: that count at the machine's peak rate, measured in
the same run as the best rate of a single-threaded 384 x 384 matrix product (no method can do
the floor's arithmetic faster). (The vertex baseline is out of reach beyond the plane: ``F_s`` has
``O(s^{n-1})`` vertices.) Wall-clock times are not reproducible: the output is a timing artifact.

    python pipelines/bench_rpi.py --out data/fdi [--repeats 10]
"""

from __future__ import annotations

import os

# Small products: BLAS threads only contend for the two cores (measured: a 32x16 by 16x3072
# product took 15x longer with OpenBLAS's default threads while another job ran). Ours and the
# peers run single-threaded alike. Set before numpy loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import itertools  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402
from tqdm import tqdm  # noqa: E402

from ftcbook.book.benchmarking import best_times, machine_info  # noqa: E402
from ftcbook.book.manifest import library_sources, write_json, write_manifest  # noqa: E402
from ftcbook.fdi import example as ge  # noqa: E402
from ftcbook.sets import compiled_search  # noqa: E402
from ftcbook.sets.invariance import mrpi_outer, spectral_radius, verify_rpi  # noqa: E402
from ftcbook.sets.zonotope import Zonotope  # noqa: E402

EPSILONS = (1e-2, 1e-3, 1e-4)
N_DIRECTIONS = 64
REL_TOL = 1e-9
"""Largest relative difference of the two sets' support functions."""
ROOT = Path(__file__).resolve().parents[1]


def match_gains() -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``(C^i, L^i, poles)`` per sensor: the assignment of the printed gains to the sensors whose
    poles lie closest to the paper's range [0.9, 0.95] (complex poles count by their distance)."""
    lo, hi = ge.OBSERVER_POLE_RANGE

    def cost(L: np.ndarray, C: np.ndarray) -> float:
        p = np.linalg.eigvals(ge.A - L @ C)
        return float(np.sum(np.abs(p - np.clip(p.real, lo, hi))))

    perms = itertools.permutations(range(len(ge.C)))
    best = min(perms, key=lambda q: sum(cost(ge.PRINTED_OBSERVER_GAINS[q[i]], C)
                                        for i, C in enumerate(ge.C)))
    out = []
    for i, C in enumerate(ge.C):
        L = ge.PRINTED_OBSERVER_GAINS[best[i]]
        out.append((C, L, np.sort_complex(np.linalg.eigvals(ge.A - L @ C))))
    return out


DIMENSIONS = (2, 4, 8, 16, 32)
SCALING_EPS = 1e-3
SCALING_RHO = 0.9
SEED = 20261219


def support_floor(A: np.ndarray, G: np.ndarray, D: np.ndarray, s: int) -> np.ndarray:
    """The floor: supports of ``A^i G B_inf`` on the rows of ``D``, ``i <= s``, in one pass."""
    m = G.shape[1]
    F, AK = G, A
    while F.shape[1] < (s + 1) * m:
        F = np.concatenate([F, AK @ F], axis=1)
        AK = AK @ AK
    return np.abs(D @ F[:, :(s + 1) * m]).reshape(D.shape[0], s + 1, m).sum(axis=2).max(axis=0)


def floor_flops(n: int, m: int, s: int, rows: int) -> int:
    """Multiply-adds (2 flops each) of :func:`support_floor`: the doubling products
    ``A^{2^j} [G .. A^{2^j - 1} G]`` and ``A^{2^j} A^{2^j}``, then ``D F`` and the |.|-sums."""
    flops, width = 0, 1
    while width < s + 1:
        flops += 2 * n * n * width * m + 2 * n ** 3
        width *= 2
    return flops + 2 * rows * n * (s + 1) * m + rows * (s + 1) * m


PEAK_N = 384


def peak_rate(repeats: int) -> float:
    """Flops per second of a single-threaded ``PEAK_N``-square matrix product, best of
    ``repeats``: the machine's dense arithmetic at its fastest, for the flop floor."""
    rng = np.random.default_rng(SEED)
    X, Y = rng.standard_normal((2, PEAK_N, PEAK_N))
    X @ Y
    best = np.inf
    for _ in range(3 * repeats):
        t0 = time.perf_counter()
        X @ Y
        best = min(best, time.perf_counter() - t0)
    return 2 * PEAK_N ** 3 / best


def scaling_case(n: int, rng: np.random.Generator, repeats: int, peak: float,
                 progress: tqdm) -> dict:
    """Ours (both routes) against the support-function floor on a random Schur ``A`` and the
    unit box, and against the floor's flops at the ``peak`` rate."""
    A = rng.standard_normal((n, n))
    A *= SCALING_RHO / spectral_radius(A)
    W = Zonotope.from_box(np.ones(n))
    res = mrpi_outer(A, W, SCALING_EPS, outward=False)
    D = np.vstack([np.eye(n), np.eye(n)])  # facet normals of the unit box (h = 1), then e_j
    h = support_floor(A, W.generators, D, res.s)
    if not np.isclose(h[res.s], max(res.alpha, 0.0), rtol=1e-9, atol=1e-15):
        raise RuntimeError(f"the floor's alpha {h[res.s]} differs from ours {res.alpha} (n={n})")
    times = best_times({"ours": lambda: mrpi_outer(A, W, SCALING_EPS, outward=False),
                        "numpy": lambda: mrpi_outer(A, W, SCALING_EPS, outward=False,
                                                    route="numpy"),
                        "floor": lambda: support_floor(A, W.generators, D, res.s)},
                       repeats, progress)
    flops = floor_flops(n, n, res.s, D.shape[0])
    return {"n": n, "s": res.s, "alpha": res.alpha, "generators": res.Omega.n_generators,
            "seconds_ours": times["ours"], "seconds_numpy": times["numpy"],
            "seconds_floor": times["floor"],
            "ratio_ours_over_floor": times["ours"] / times["floor"], "floor_flops": flops,
            "floor_gflops": flops / times["floor"] / 1e9, "seconds_flop_floor": flops / peak,
            "ratio_ours_over_flop_floor": times["ours"] * peak / flops}


def baseline_vertices(A: np.ndarray, Wv: np.ndarray, s: int, alpha: float) -> np.ndarray:
    """Vertices of ``(1-alpha)^{-1} F_s`` by repeated vertex Minkowski sums and hull pruning."""
    F = Wv
    AW = Wv
    for _ in range(1, s):
        AW = AW @ A.T
        S = (F[:, None, :] + AW[None, :, :]).reshape(-1, F.shape[1])
        F = S[ConvexHull(S).vertices]
    return F / (1 - alpha)


def warm_and_cold_times(fns: dict, repeats: int, progress: tqdm) -> tuple[dict, dict]:
    """Best wall-clock time of each function, warm and cold, over ``repeats`` rounds in turn.

    In each round (:func:`best_times`) every function runs twice back to back, after the others'
    turns: the first run's time is the *cold* one (its caches taken over by the function before
    it, for ours the baseline's tens of milliseconds of hull computations) and the second the
    *warm* one, as in a loop of calls (``timeit``). The ratios use the warm times of every
    method alike; the cold ones are kept beside them.
    """
    pairs = {f"{key}{tag}": fn for key, fn in fns.items() for tag in (" cold", "")}
    best = best_times(pairs, repeats, progress)
    return {k: best[k] for k in fns}, {k: best[f"{k} cold"] for k in fns}


def bench_case(A: np.ndarray, W: Zonotope, B: np.ndarray, eps: float, repeats: int,
               D: np.ndarray, progress: tqdm) -> dict:
    """Compute, cross-check and time one (system, eps) pair. Ours is timed as Algorithm 1 on
    the floats (``outward=False``), like the baseline; the outward-rounded default, which makes
    the float set RPI as computed, is timed beside it."""
    res = mrpi_outer(A, W, eps, B=B, outward=False)
    out = mrpi_outer(A, W, eps, B=B)
    if out.s != res.s or not out.outward:
        raise RuntimeError(f"the outward search took s = {out.s}, the plain one {res.s}")
    Wx = W.linear_map(B)
    Wv = Wx.center + np.array(list(itertools.product([-1.0, 1.0], repeat=Wx.n_generators))) \
        @ Wx.generators.T
    Wv = Wv[ConvexHull(Wv).vertices]
    V = baseline_vertices(A, Wv, res.s, res.alpha)
    h_ours = res.Omega.support(D)
    h_base = (V @ D.T).max(axis=0)
    rel = float(np.max(np.abs(h_ours - h_base) / np.abs(h_ours).clip(min=1e-300)))
    if rel > REL_TOL:
        raise RuntimeError(f"zonotope and vertex sets disagree (relative {rel:.2e}) at eps={eps}")
    margin = verify_rpi(A, W, res.Omega, B=B)
    if margin < -1e-9:
        raise RuntimeError(f"Omega is not RPI (margin {margin:.2e}) at eps={eps}")
    times, cold = warm_and_cold_times({"ours": lambda: mrpi_outer(A, W, eps, B=B, outward=False),
                        "numpy": lambda: mrpi_outer(A, W, eps, B=B, outward=False,
                                                    route="numpy"),
                        "outward": lambda: mrpi_outer(A, W, eps, B=B),
                        "baseline": lambda: baseline_vertices(A, Wv, res.s, res.alpha)},
                       repeats, progress)
    cold = {f"seconds_{k}_cold": v for k, v in cold.items()}
    return {"s": res.s, "alpha": res.alpha, "eps_certified": res.eps, "method": res.method,
            "generators_raw": res.s * Wx.n_generators, "generators": res.Omega.n_generators,
            "vertices_ours": res.Omega.vertices_2d().shape[0], "vertices_baseline": V.shape[0],
            "support_rel_diff": rel, "rpi_margin": margin,
            "seconds_ours": times["ours"], "seconds_baseline": times["baseline"],
            "ratio_baseline_over_ours": times["baseline"] / times["ours"],
            "seconds_numpy": times["numpy"],
            "ratio_numpy_over_ours": times["numpy"] / times["ours"],
            "seconds_outward": times["outward"], "alpha_outward": out.alpha,
            "eps_outward": out.eps, "rpi_margin_outward": verify_rpi(A, W, out.Omega, B=B),
            **cold, "ratio_baseline_over_ours_cold": cold["seconds_baseline_cold"]
            / cold["seconds_ours_cold"]}


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "fdi")
    ap.add_argument("--repeats", type=int, default=30)
    args = ap.parse_args(argv)
    if args.repeats < 1:
        raise SystemExit("--repeats must be >= 1")

    W = Zonotope.from_box([ge.ETA_BOUND, ge.W_BOUND])  # (eta, w)
    angles = np.linspace(0.0, 2 * np.pi, N_DIRECTIONS, endpoint=False)
    D = np.column_stack([np.cos(angles), np.sin(angles)])
    systems = match_gains()
    progress = tqdm(total=(len(systems) * len(EPSILONS) + len(DIMENSIONS)) * args.repeats,
                    desc="bench_rpi")
    sensors = {}
    for i, (C, L, poles) in enumerate(systems, start=1):
        A = ge.A - L @ C
        B = np.hstack([-L, ge.E])
        cases = {f"{eps:.0e}": bench_case(A, W, B, eps, args.repeats, D, progress)
                 for eps in EPSILONS}
        sensors[str(i)] = {"C": C, "L": L, "poles_real": poles.real, "poles_imag": poles.imag,
                           "results": cases}
    rng = np.random.default_rng(SEED)
    peak = peak_rate(args.repeats)
    scaling = [scaling_case(n, rng, args.repeats, peak, progress) for n in DIMENSIONS]
    progress.close()
    ratios = [c["ratio_baseline_over_ours"] for s in sensors.values()
              for c in s["results"].values()]
    result = {
        "description": "mRPI outer approximation (RKKM 2005) of the example's estimation-error "
                       "sets: zonotope mrpi_outer vs vertex Minkowski sums + ConvexHull pruning "
                       "(same s, alpha); best-of-repeats wall-clock seconds",
        "disturbance": {"eta_bound": ge.ETA_BOUND, "w_bound": ge.W_BOUND},
        "epsilons": list(EPSILONS), "repeats": args.repeats, "directions": N_DIRECTIONS,
        "support_rel_tol": REL_TOL, "machine": machine_info(),
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"), "sensors": sensors,
        "ratio_min": min(ratios), "ratio_max": max(ratios),
        "route": "compiled" if compiled_search.kernel() is not None else "numpy",
        "scaling": {"eps": SCALING_EPS, "spectral_radius": SCALING_RHO, "seed": SEED,
                    "peak_gflops": peak / 1e9, "peak_n": PEAK_N, "cases": scaling},
    }
    out = write_json(args.out / "bench_rpi.json", result)
    write_manifest(args.out, "bench_rpi",
                   inputs=[Path(__file__), *library_sources()],
                   artifacts=[], seed=None, timing=[out])
    for i, s in sensors.items():
        for eps, c in s["results"].items():
            print(f"sensor {i} eps {eps}: s={c['s']:4d} gens={c['generators']:4d} "
                  f"verts={c['vertices_baseline']:4d} ours {1e3 * c['seconds_ours']:.2f} ms, "
                  f"baseline {1e3 * c['seconds_baseline']:.1f} ms, "
                  f"ratio {c['ratio_baseline_over_ours']:.0f}x")
    for c in scaling:
        print(f"n={c['n']:2d}: s={c['s']:4d} ours {1e3 * c['seconds_ours']:.3f} ms (numpy route "
              f"{1e3 * c['seconds_numpy']:.3f}), floor {1e3 * c['seconds_floor']:.3f} ms "
              f"({c['floor_gflops']:.2f} GFLOP/s), ratio {c['ratio_ours_over_floor']:.1f}; "
              f"flop floor {1e6 * c['seconds_flop_floor']:.2f} us, ratio "
              f"{c['ratio_ours_over_flop_floor']:.0f}")
    return out


if __name__ == "__main__":
    main()
