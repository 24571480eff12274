"""Pipeline: the receding horizon's compiled window solve against IPOPT on the same windows.

For every problem of ``pipelines/replanning_study.py`` (the main case, the disturbance sizes
and the outer periods) this runs the online loop once with the compiled window solver
(:func:`ftcbook.replanning.receding_horizon.receding_horizon`, ``method='compiled'``), records
each outer step's window (current error, disturbance estimate, warm start, pinned offset), and
replays every window, best of ``--repeats`` interleaved rounds, with

* ours: :meth:`ftcbook.replanning.nlp.CompiledWindow.solve` (BFGS in C on generated J, ∇J);
* IPOPT: :class:`ftcbook.replanning.window_ipopt.WindowIPOPT` (the same tolerance on
  ``max |∂J/∂Δr|``), its solver built once per window length before timing (build times
  recorded apart), in three configurations: limited-memory Hessian with J interpreted by CasADi
  (as the whole-horizon ``nlp_optimum`` runs it), the same with J jit-compiled to C
  (``ipopt_jit``: compiled like ours), and the exact Hessian (``ipopt_exact``); the headline
  ratio is against the fastest of the three on each window;
* a floor: one J + ∇J evaluation, timed in a C loop at our solution (no Python, no ctypes per
  call), times the number of evaluations our solve made: what the solve would cost if
  evaluating J were all it did.

Build times (ours: code generation and compilation, or the disk cache's object; IPOPT's:
``WindowIPOPT``'s set-up) are recorded apart. Every IPOPT solve's status is checked and its J
compared with ours (relative ``J_RTOL`` or absolute ``J_ATOL``); a window's J is not convex, so
where they differ IPOPT's point is checked stationary by our gradient (another local minimum,
counted: higher or lower than ours), else the pipeline stops. The in-loop step times, the
closed-loop cost and fallbacks of the compiled run and of the same loop driven by IPOPT are
recorded too. Wall-clock times are not reproducible: the output is a timing artifact.

    python pipelines/bench_replanning.py --out data/replanning [--repeats 10]
"""

from __future__ import annotations

import os

# Tiny programs: BLAS threads only contend for the shared cores. Set before numpy loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from replanning_study import PERIODS, SEED, SIZES, WINDOW  # noqa: E402
from tqdm import tqdm  # noqa: E402

from ftcbook.book.benchmarking import best_times, machine_info  # noqa: E402
from ftcbook.book.manifest import library_sources, write_json, write_manifest  # noqa: E402
from ftcbook.replanning.nlp import compiled_window  # noqa: E402
from ftcbook.replanning.problem import case_study  # noqa: E402
from ftcbook.replanning.receding_horizon import receding_horizon  # noqa: E402
from ftcbook.replanning.window_ipopt import WindowIPOPT  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
GTOL, MAX_ITER = 1e-6, 200
"""The receding loop's defaults: stopping tolerance on max |∂J/∂Δr|, iteration limit."""
J_RTOL, J_ATOL = 1e-6, 1e-8
"""IPOPT's window J must equal ours to this relative or absolute difference. Both stop at
max |∂J/∂Δr| <= GTOL; in a flat window (J ~ 1e-4) two such points ~1e-3 apart in Δr differ by
~GTOL x 1e-3 in J, hence the absolute floor."""
STATIONARY = 10
"""A window's J is not convex: where the two J differ beyond the tolerance, IPOPT's point must
be stationary (max |∂J/∂Δr| <= STATIONARY x GTOL, by our C gradient) — another local minimum,
counted — or the pipeline stops."""
PEERS = {"ipopt": {"jit": False, "hessian": "limited-memory"},
         "ipopt_jit": {"jit": True, "hessian": "limited-memory"},
         "ipopt_exact": {"jit": False, "hessian": "exact"}}
"""IPOPT configurations timed (``WindowIPOPT`` options); the headline ratio is against the
fastest of them on each window."""


def cases() -> list[tuple[str, float, int]]:
    """``(name, size, period)`` of replanning_study's problems, named as it names them."""
    return [("main", 1.0, 10)] + [(f"size_{s:g}", s, 10) for s in SIZES if s != 1.0] + \
        [(f"period_{p}", 1.0, p) for p in PERIODS if p != 10]


def stats(x: list[float]) -> dict:
    a = np.asarray(x, dtype=float)
    return {"median": float(np.median(a)), "p90": float(np.quantile(a, 0.9)),
            "min": float(a.min()), "max": float(a.max())}


def bench_window(w, kernel, peers: dict, repeats: int, progress: tqdm, where: str) -> dict:
    """Cross-check and time one window: ours, each IPOPT configuration, the floor (one J + ∇J
    evaluation, timed in C at our solution, times the evaluations our solve made)."""
    ours = kernel.solve(w.warm, w.e0, w.d_hat, fix_first=w.pinned, gtol=GTOL,
                        max_iter=MAX_ITER)
    row = {"n": w.n, "pinned": w.pinned is not None, "cost": ours.cost,
           "evaluations": ours.evaluations, "iterations": ours.iterations}
    fns = {"ours": lambda: kernel.solve(w.warm, w.e0, w.d_hat, fix_first=w.pinned, gtol=GTOL,
                                        max_iter=MAX_ITER)}
    for name, solver in peers.items():
        sol = solver.solve(w.warm, w.e0, w.d_hat, w.pinned)   # raises NLPFailed on failure
        gap = sol.cost - ours.cost
        if abs(gap) > max(J_ATOL, J_RTOL * abs(ours.cost)):   # another local minimum?
            grad = kernel.cost_and_gradient(sol.dr, w.e0, w.d_hat)[1][int(row["pinned"]):]
            if np.abs(grad).max() > STATIONARY * GTOL:
                raise RuntimeError(f"{name} and ours disagree on a window of {where} (n={w.n}):"
                                   f" J {sol.cost!r} against {ours.cost!r}, and {name}'s point "
                                   f"is not stationary (|dJ/ddr| {np.abs(grad).max():.1e})")
        row[f"{name}_cost_gap"], row[f"{name}_iterations"] = gap, sol.iterations
        fns[name] = lambda s=solver: s.solve(w.warm, w.e0, w.d_hat, w.pinned)
    times = best_times(fns, repeats, progress)
    row["seconds"] = times
    one = kernel.evaluation_seconds(ours.dr, w.e0, w.d_hat, calls=20, rounds=25)
    row["floor_seconds"], row["evaluation_seconds"] = ours.evaluations * one, one
    return row


def bench_case(name: str, size: float, period: int, solvers: dict, repeats: int,
               progress: tqdm) -> dict:
    """One problem: the compiled and IPOPT-driven loops, then every window replayed."""
    problem = case_study(size=size, period=period, seed=SEED)
    ours_build = {}
    for n in sorted({min(WINDOW * period, problem.n - z * period) for z in range(problem.n_slow)}):
        if ("ours", n, period) not in solvers:   # code generation, compilation or disk cache
            t0 = time.perf_counter()
            solvers["ours", n, period] = compiled_window(problem.tsm, n, period, problem.axes)
            ours_build[f"n={n}"] = time.perf_counter() - t0
    run = receding_horizon(problem, window=WINDOW, gtol=GTOL, max_iter=MAX_ITER, compiled=True)
    by_ipopt = receding_horizon(problem, window=WINDOW, gtol=GTOL, max_iter=MAX_ITER,
                                method="ipopt")
    rows, build = [], {}
    for z, w in enumerate(run.windows):
        kernel = compiled_window(problem.tsm, w.n, period, problem.axes)
        if kernel is None:
            raise SystemExit("bench_replanning needs a C compiler ($CC, gcc or cc)")
        if len(w.warm) == 1 and w.pinned is not None:   # nothing to choose: no solve
            progress.update(repeats)
            continue
        peers = {}
        for peer, options in PEERS.items():
            key = (peer, w.n, period, w.pinned is not None)
            if key not in solvers:
                solvers[key] = WindowIPOPT(problem.tsm, w.n, period, problem.axes,
                                           pinned=w.pinned is not None, tol=GTOL,
                                           max_iter=MAX_ITER, **options)
            peers[peer] = solvers[key]
            build[f"{peer} n={w.n} pinned={w.pinned is not None}"] = solvers[key].build_seconds
        rows.append(bench_window(w, kernel, peers, repeats, progress,
                                 f"{name}, outer step {z}"))
    ours = [r["seconds"]["ours"] for r in rows]
    out = {"outer_steps": len(run.windows), "windows_solved": len(rows),
           "cost": run.cost, "fallbacks": run.fallbacks,
           "cost_ipopt_loop": by_ipopt.cost, "fallbacks_ipopt_loop": by_ipopt.fallbacks,
           "in_loop_step_seconds": stats(run.step_seconds.tolist()),
           "ours_seconds": stats(ours),
           "floor_seconds": stats([r["floor_seconds"] for r in rows]),
           "ours_over_floor": stats([r["seconds"]["ours"] / r["floor_seconds"] for r in rows]),
           "evaluations": stats([r["evaluations"] for r in rows]),
           "ours_build_seconds": ours_build, "ipopt_build_seconds": build, "windows": rows}
    best = [min(r["seconds"][p] for p in PEERS) / r["seconds"]["ours"] for r in rows]
    out["fastest_ipopt_over_ours"] = {**stats(best), "worst": float(min(best))}
    for peer in PEERS:
        ratio = [r["seconds"][peer] / r["seconds"]["ours"] for r in rows]
        out[f"{peer}_seconds"] = stats([r["seconds"][peer] for r in rows])
        out[f"{peer}_over_ours"] = {**stats(ratio), "worst": float(min(ratio))}
        out[f"{peer}_iterations"] = stats([r[f"{peer}_iterations"] for r in rows])
        gaps = [r[f"{peer}_cost_gap"] for r in rows]
        tol = [max(J_ATOL, J_RTOL * abs(r["cost"])) for r in rows]
        out[f"{peer}_cost_gap"] = {
            "largest_agreeing": max((abs(g) for g, t in zip(gaps, tol, strict=True) if abs(g) <= t),
                                    default=0.0),
            "other_minimum_higher": sum(g > t for g, t in zip(gaps, tol, strict=True)),
            "other_minimum_lower": sum(g < -t for g, t in zip(gaps, tol, strict=True)),
            "largest_relative": max(abs(g) / abs(r["cost"]) for g, r in zip(gaps, rows,
                                                                            strict=True))}
    return out


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "replanning")
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--cases", nargs="+", help="only these problems (default: all)")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        raise SystemExit("--repeats must be >= 1")
    todo = [c for c in cases() if args.cases is None or c[0] in args.cases]
    if not todo or (args.cases and len(todo) != len(set(args.cases))):
        raise SystemExit(f"--cases must name problems of {[c[0] for c in cases()]}")
    steps = sum(case_study(size=s, period=p, seed=SEED).n_slow for _, s, p in todo)
    progress = tqdm(total=steps * args.repeats, desc="bench_replanning")
    solvers: dict = {}
    results = {name: bench_case(name, size, period, solvers, args.repeats, progress)
               for name, size, period in todo}
    progress.close()
    result = {
        "description": "receding-horizon window solves: ours (BFGS in C on CasADi-generated J "
                       "and gradient) against IPOPT (limited-memory, solver built per window "
                       "length beforehand; J interpreted, and jit-compiled) on the same windows; "
                       "best-of-repeats wall-clock seconds per outer step",
        "window": WINDOW, "gtol": GTOL, "repeats": args.repeats, "seed": SEED,
        "cost_tolerance": {"rtol": J_RTOL, "atol": J_ATOL}, "machine": machine_info(),
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"), "cases": results}
    out = write_json(args.out / "bench_replanning.json", result)
    write_manifest(args.out, "bench_replanning", inputs=[Path(__file__), *library_sources()],
                   artifacts=[], seed=None, timing=[out])
    for name, c in results.items():
        o, f, b = c["ours_seconds"], c["floor_seconds"], c["fastest_ipopt_over_ours"]
        print(f"{name:10s} ours {1e3 * o['median']:.3f} ms median, {1e3 * o['max']:.3f} max "
              f"(in loop {1e3 * c['in_loop_step_seconds']['median']:.3f}); floor "
              f"{1e3 * f['median']:.3f}; IPOPT " + ", ".join(
                  f"{p} {1e3 * c[f'{p}_seconds']['median']:.2f}" for p in PEERS) +
              f" ms; fastest IPOPT / ours {b['median']:.1f}x (p90 {b['p90']:.1f}, worst "
              f"{b['worst']:.1f})")
    return out


if __name__ == "__main__":
    main()
