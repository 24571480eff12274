"""Pipeline: time the zonotope mRPI outer approximation against a vertex-enumeration baseline.

For the three estimation-error systems of the governor example (Stoican et al. 2018, Sec. 4),
``x~+ = (A - L^i C^i) x~ - L^i eta + E w`` with ``|eta| <= 0.1``, ``|w| <= 0.1`` and the printed
observer gains ``L^i`` (matched to the sensors by the poles they give, which must lie near
[0.9, 0.95]), and for ``eps`` in {1e-2, 1e-3, 1e-4}, this times (best of ``--repeats``):

* ours: :func:`ftcbook.sets.invariance.mrpi_outer` (Rakovic et al. 2005, Algorithm 1, on zonotopes:
  the search for ``s`` and ``alpha`` included);
* the baseline (the way pytope/MPT-style polytope code does it): ``F_s`` built from vertex sets by
  ``s - 1`` Minkowski sums (all pairwise vertex sums), each followed by
  ``scipy.spatial.ConvexHull`` to prune to the hull vertices, with *our* ``s`` and ``alpha`` given
  (so the baseline does strictly less work), then scaled by ``1/(1-alpha)``.

Both sets are checked to agree (support functions in 64 directions, relative difference below
1e-9) before timing. Wall-clock times are not reproducible: the output is a timing artifact.

    python pipelines/bench_rpi.py --out data/fdi [--repeats 10]
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull
from tqdm import tqdm

from ftcbook.book.benchmarking import best_times, machine_info
from ftcbook.book.manifest import library_sources, write_json, write_manifest
from ftcbook.fdi import example as ge
from ftcbook.sets.invariance import mrpi_outer, verify_rpi
from ftcbook.sets.zonotope import Zonotope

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


def baseline_vertices(A: np.ndarray, Wv: np.ndarray, s: int, alpha: float) -> np.ndarray:
    """Vertices of ``(1-alpha)^{-1} F_s`` by repeated vertex Minkowski sums and hull pruning."""
    F = Wv
    AW = Wv
    for _ in range(1, s):
        AW = AW @ A.T
        S = (F[:, None, :] + AW[None, :, :]).reshape(-1, F.shape[1])
        F = S[ConvexHull(S).vertices]
    return F / (1 - alpha)


def bench_case(A: np.ndarray, W: Zonotope, B: np.ndarray, eps: float, repeats: int,
               D: np.ndarray, progress: tqdm) -> dict:
    """Compute, cross-check and time one (system, eps) pair."""
    res = mrpi_outer(A, W, eps, B=B)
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
    times = best_times({"ours": lambda: mrpi_outer(A, W, eps, B=B),
                        "baseline": lambda: baseline_vertices(A, Wv, res.s, res.alpha)},
                       repeats, progress)
    return {"s": res.s, "alpha": res.alpha, "eps_certified": res.eps, "method": res.method,
            "generators_raw": res.s * Wx.n_generators, "generators": res.Omega.n_generators,
            "vertices_ours": res.Omega.vertices_2d().shape[0], "vertices_baseline": V.shape[0],
            "support_rel_diff": rel, "rpi_margin": margin,
            "seconds_ours": times["ours"], "seconds_baseline": times["baseline"],
            "ratio_baseline_over_ours": times["baseline"] / times["ours"]}


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "fdi")
    ap.add_argument("--repeats", type=int, default=10)
    args = ap.parse_args(argv)
    if args.repeats < 1:
        raise SystemExit("--repeats must be >= 1")

    W = Zonotope.from_box([ge.ETA_BOUND, ge.W_BOUND])  # (eta, w)
    angles = np.linspace(0.0, 2 * np.pi, N_DIRECTIONS, endpoint=False)
    D = np.column_stack([np.cos(angles), np.sin(angles)])
    systems = match_gains()
    progress = tqdm(total=len(systems) * len(EPSILONS) * args.repeats, desc="bench_rpi")
    sensors = {}
    for i, (C, L, poles) in enumerate(systems, start=1):
        A = ge.A - L @ C
        B = np.hstack([-L, ge.E])
        cases = {f"{eps:.0e}": bench_case(A, W, B, eps, args.repeats, D, progress)
                 for eps in EPSILONS}
        sensors[str(i)] = {"C": C, "L": L, "poles_real": poles.real, "poles_imag": poles.imag,
                           "results": cases}
    progress.close()
    ratios = [c["ratio_baseline_over_ours"] for s in sensors.values()
              for c in s["results"].values()]
    result = {
        "description": "mRPI outer approximation (RKKM 2005) of the example's estimation-error "
                       "sets: zonotope mrpi_outer vs vertex Minkowski sums + ConvexHull pruning "
                       "(same s, alpha); best-of-repeats wall-clock seconds",
        "disturbance": {"eta_bound": ge.ETA_BOUND, "w_bound": ge.W_BOUND},
        "epsilons": list(EPSILONS), "repeats": args.repeats, "directions": N_DIRECTIONS,
        "support_rel_tol": REL_TOL, "machine": machine_info(), "sensors": sensors,
        "ratio_min": min(ratios), "ratio_max": max(ratios),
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
    return out


if __name__ == "__main__":
    main()
