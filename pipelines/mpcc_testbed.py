"""Pipeline: the MacMPEC test bed of the MPCC layer (issue 16).

Every problem of ``data/mpcc/macmpec.json`` (transcribed from Leyffer's MacMPEC collection,
:mod:`ftcbook.mpcc.collection`; the eight problems of ``tests/mpcc/test_mpcc.py`` are marked
``in_unit_tests``) is solved by every route -- Scholtes' relaxation under IPOPT and under SNOPT,
the exact penalty under IPOPT and under SNOPT, exact complementarity under SNOPT, and the default
entry point :func:`ftcbook.mpcc.solve.solve_mpcc` -- from the collection's start and
``N_OTHER_STARTS`` others (:func:`ftcbook.mpcc.collection.starts`, seeded by ``SEED``).

Each solve is recorded: whether it raised (and the status) or returned, the objective in the
model's own sense, the complementarity residual, the constraint violation, the stationarity kind
and B-stationarity of the answer's certificate (:func:`ftcbook.mpcc.stationarity.classify`, at
the tolerance of :mod:`ftcbook.mpcc.certify`) and a verdict:

* ``correct``: objective within ``max(1e-4, 1e-4 |f*|)`` of the published optimum ``f*``
  (a returned point has passed the feasibility checks, so an objective below ``f*`` within that
  tolerance counts too);
* ``better than published``: a returned (feasible) point whose objective is below ``f*`` by more;
* ``local``: feasible and stationary (at least the route's promised kind, or B-stationary) but
  worse than ``f*``;
* ``non-stationary success``: returned, yet neither of the promised kind nor B-stationary
  (the methods refuse such points, so this must stay at zero);
* ``failed``: the route raised.

Outputs: ``testbed.json`` (deterministic: floats to 9 significant digits, residuals to 3, no
times; per-route summary and the default route's rate from the collection's start) and
``timing.json`` (wall time per solve and per-route median / max; recorded, never compared). The
per-solve time limit (``TIME_LIMIT``) is far above any solve on an ordinary machine, so it does
not decide results. Solves run in ``--jobs`` worker processes; results do not depend on how many.

    python pipelines/mpcc_testbed.py --out data/mpcc
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ftcbook.book.manifest import library_sources, record_input, write_json, write_manifest
from ftcbook.mpcc.certify import PROMISES, STATIONARITY_TOL
from ftcbook.mpcc.collection import build, load_collection, starts
from ftcbook.mpcc.penalty import solve_penalty
from ftcbook.mpcc.result import MPCCSolveError
from ftcbook.mpcc.scholtes import solve_scholtes
from ftcbook.mpcc.snopt_lcc import solve_snopt_lcc
from ftcbook.mpcc.solve import solve_mpcc
from ftcbook.mpcc.stationarity import LEVELS

ROOT = Path(__file__).resolve().parents[1]
COLLECTION = ROOT / "data" / "mpcc" / "macmpec.json"
SEED = 16
N_OTHER_STARTS = 3
TIME_LIMIT = 300.0
"""Per-solve wall-clock limit (seconds): generous, so it does not decide results."""
REL_TOL = ABS_TOL = 1e-4
"""An objective is the published optimum when within ``max(ABS_TOL, REL_TOL |f*|)``."""
VERDICTS = ("correct", "better than published", "local", "non-stationary success", "failed")
ROUTES = {
    "scholtes_ipopt": lambda mp, x0: solve_scholtes(mp, x0, solver="ipopt", time_limit=TIME_LIMIT),
    "scholtes_snopt": lambda mp, x0: solve_scholtes(mp, x0, solver="snopt", time_limit=TIME_LIMIT),
    "penalty_ipopt": lambda mp, x0: solve_penalty(mp, x0, solver="ipopt", time_limit=TIME_LIMIT),
    "penalty_snopt": lambda mp, x0: solve_penalty(mp, x0, solver="snopt", time_limit=TIME_LIMIT),
    "snopt_lcc": lambda mp, x0: solve_snopt_lcc(mp, x0, time_limit=TIME_LIMIT),
    "default": lambda mp, x0: solve_mpcc(mp, x0, time_limit=TIME_LIMIT),
}
"""Route name -> solve call. A returned answer is judged against the promise of the method that
produced it (:data:`ftcbook.mpcc.certify.PROMISES`; the default route names it in ``method``)."""


def _sig(x: float, digits: int = 9) -> float:
    """``x`` rounded to ``digits`` significant digits (so last-bit noise does not show)."""
    return float(f"{x:.{digits}g}") if math.isfinite(x) else x


def verdict(raised: bool, f_min: float, f_star_min: float, kind: str, b_stationary: bool | None,
            promise: str) -> str:
    """The verdict of one solve (see the module docstring); objectives in minimisation form."""
    if raised:
        return "failed"
    if LEVELS.index(kind) > LEVELS.index(promise) and b_stationary is not True:
        return "non-stationary success"
    tol = max(ABS_TOL, REL_TOL * abs(f_star_min))
    if abs(f_min - f_star_min) <= tol:
        return "correct"
    return "better than published" if f_min < f_star_min else "local"


def solve_one(task: tuple[str, str, int, list[float]]) -> tuple[dict, float]:
    """One solve of problem ``name`` by ``route`` from start ``k``: its record and wall time."""
    name, route, k, x0 = task
    spec = SPECS[name]
    call = ROUTES[route]
    mp, _ = build(spec)
    sign = 1.0 if spec.sense == "min" else -1.0
    rec: dict = {"problem": name, "route": route, "start": k}
    t0 = time.perf_counter()
    try:
        res = call(mp, np.asarray(x0))
    except MPCCSolveError as err:
        rec.update(raised=True, status=err.status, stage=err.stage, verdict="failed")
        return rec, time.perf_counter() - t0
    except (ValueError, RuntimeError) as err:     # e.g. pow of a negative base in an NLP
        rec.update(raised=True, status=f"{type(err).__name__}: {str(err)[:100]}", stage=None,
                   verdict="failed")
        return rec, time.perf_counter() - t0
    wall = time.perf_counter() - t0
    st = res.stationarity
    promise = PROMISES[res.method]
    rec.update(raised=False, method=res.method, promise=promise, status=res.statuses[-1],
               stages=res.iterations,
               polished=bool(res.polished), objective=_sig(sign * res.objective),
               complementarity_residual=_sig(res.complementarity_residual, 3),
               constraint_violation=_sig(res.constraint_violation, 3),
               stationarity=st.kind, b_stationary=st.b_stationary,
               verdict=verdict(False, res.objective, spec.min_optimum, st.kind, st.b_stationary,
                               promise))
    return rec, wall


SPECS = load_collection(record_input(COLLECTION))


def summary(records: list[dict], walls: list[float]) -> tuple[dict, dict]:
    """Per route: verdict counts (deterministic) and median / max wall time (timing)."""
    counts, times = {}, {}
    for route in ROUTES:
        mine = [(r, w) for r, w in zip(records, walls, strict=True) if r["route"] == route]
        counts[route] = {v: sum(r["verdict"] == v for r, _ in mine) for v in VERDICTS}
        counts[route]["solves"] = len(mine)
        ws = np.array([w for _, w in mine])
        times[route] = {"median": float(np.median(ws)), "max": float(ws.max()),
                        "total": float(ws.sum())}
    return counts, times


def default_rate(records: list[dict]) -> dict:
    """Share of problems the default route solves to the published value from their start."""
    mine = [r for r in records if r["route"] == "default" and r["start"] == 0]
    ok = [r["problem"] for r in mine if r["verdict"] in ("correct", "better than published")]
    return {"problems": len(mine), "solved": len(ok), "rate": len(ok) / len(mine),
            "not_solved": sorted(r["problem"] for r in mine if r["problem"] not in ok)}


def print_table(counts: dict, times: dict, rate: dict) -> None:
    head = f"{'route':16s}" + "".join(f"{v[:14]:>16s}" for v in VERDICTS) + "  median/max s"
    print(head)
    for route, c in counts.items():
        print(f"{route:16s}" + "".join(f"{c[v]:16d}" for v in VERDICTS)
              + f"  {times[route]['median']:.3f}/{times[route]['max']:.2f}")
    print(f"default route from the collection's start: {rate['solved']}/{rate['problems']} "
          f"({100 * rate['rate']:.1f} %); not solved: {', '.join(rate['not_solved'])}")


def main(argv: list[str] | None = None) -> int:
    """Run the test bed and write ``testbed.json``, ``timing.json`` and the manifest."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "mpcc")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    problems, tasks = [], []
    for name, spec in SPECS.items():
        points = starts(spec, N_OTHER_STARTS, SEED)
        problems.append({"name": name, "n": len(spec.variables), "pairs": len(spec.pairs),
                         "sense": spec.sense, "optimum": spec.optimum,
                         "in_unit_tests": spec.in_unit_tests,
                         "starts": [[_sig(v) for v in p] for p in points]})
        tasks += [(name, route, k, [_sig(v) for v in p])
                  for route in ROUTES for k, p in enumerate(points)]
    with multiprocessing.get_context("fork").Pool(max(1, args.jobs)) as pool:
        done = list(tqdm(pool.imap(solve_one, tasks), total=len(tasks), desc="mpcc test bed"))
    records = [r for r, _ in done]
    walls = [w for _, w in done]
    counts, times = summary(records, walls)
    rate = default_rate(records)
    better = sorted({(r["problem"], r["route"]) for r in records
                     if r["verdict"] == "better than published"})
    result = {"seed": SEED, "other_starts": N_OTHER_STARTS, "time_limit": TIME_LIMIT,
              "tolerance": {"absolute": ABS_TOL, "relative": REL_TOL,
                            "stationarity": STATIONARITY_TOL},
              "promises": PROMISES, "problems": problems,
              "summary": counts, "default_rate_from_collection_start": rate,
              "better_than_published": [list(b) for b in better], "solves": records}
    art = write_json(args.out / "testbed.json", result)
    tim = write_json(args.out / "timing.json", {
        "per_route": times, "total_seconds": time.perf_counter() - t0, "jobs": args.jobs,
        "per_solve": [{"problem": r["problem"], "route": r["route"], "start": r["start"],
                       "wall": w} for r, w in zip(records, walls, strict=True)]})
    write_manifest(args.out, "mpcc_testbed", inputs=[Path(__file__), *library_sources()],
                   artifacts=[art], seed=SEED, timing=[tim])
    print_table(counts, times, rate)
    print(f"better than published: {better}")
    print(f"{len(tasks)} solves of {len(SPECS)} problems in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
