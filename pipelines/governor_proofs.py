"""Pipeline: every step of the exact governor's turn proved outside the exact obstacles in
rational arithmetic (governor paper, Sec. 3.2, eqs. (25)-(26); issue 19, item 3).

For each of the 200 slow steps of the recorded ``dual_exact`` run (``runs.json`` of
``pipelines/governor_run.py``) and each sensor, the segment between two slow mapped points and
every fast output of the step's window are shown outside the exact H-representation of the
obstacle by a Farkas certificate (:func:`ftcbook.rigor.book_checks.prove_run_steps`): first the
multipliers of the LP (25) that HiGHS returns, re-checked exactly, and an exactly constructed
certificate where they fail. Recorded per step: the verdict, its proved lower bound of the
inf-norm distance to the obstacle, and how many segments the LP's own multipliers certified.
The verdicts and bounds are exact rationals rounded outwards, so the artifact is deterministic
(``make verify`` compares it); the seconds go to a timing file.

    python pipelines/governor_proofs.py --out data/governor
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from ftcbook.book.manifest import library_sources, read_json, write_json, write_manifest
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.governor.slow_model import slow_model
from ftcbook.rigor import book_checks

RUN = "dual_exact"
"""The run of ``runs.json`` whose steps are proved (the exact governor)."""


def step_row(k: int, v) -> dict:
    """One proved step: verdict, proved distance bound, segments certified by the LP's own
    multipliers, fast and segment parts."""
    parts = v.witness["parts"] if v.witness else []
    segs = [p for p in parts if p.what.startswith("segment")]
    return {"step": k, "status": v.status,
            "lower": None if v.bounds is None else float(v.bounds[0]),
            "segments": len(segs), "points": len(parts) - len(segs),
            "segments_by_lp_dual": sum("supplied_failed" not in p.witness for p in segs)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("data/governor"))
    ap.add_argument("--runs", type=Path, default=Path(__file__).resolve().parents[1] / "data"
                    / "governor" / "runs.json")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    design = paper_design()
    model = slow_model(ex.A, ex.B, ex.N_SLOW)
    run = read_json(args.runs, "pipelines")["runs"][RUN]
    n = len(run["records"])
    # one call: the mapped points, fast outputs and exact obstacles are built once for all steps
    verdicts = book_checks.prove_run_steps(design, model, run, list(range(n)))
    rows = [step_row(k, v) for k, v in enumerate(verdicts)]
    seconds = [v.seconds for v in verdicts]
    counts = {s: sum(r["status"] == s for r in rows) for s in ("proved", "refuted", "undecided")}
    lowers = [r["lower"] for r in rows if r["status"] == "proved"]
    result = {"run": RUN, "steps": n, "counts": counts,
              "smallest_lower": float(min(lowers)) if lowers else None,
              "segments": sum(r["segments"] for r in rows),
              "segments_by_lp_dual": sum(r["segments_by_lp_dual"] for r in rows),
              "points": sum(r["points"] for r in rows), "per_step": rows}
    args.out.mkdir(parents=True, exist_ok=True)
    art = write_json(args.out / "proofs.json", result)
    tim = write_json(args.out / "proofs_timing.json",
                     {"seconds_per_step": seconds, "total_s": float(np.sum(seconds)),
                      "wall_s": time.perf_counter() - t0})
    write_manifest(args.out, "governor_proofs", inputs=[Path(__file__), *library_sources()],
                   artifacts=[art], seed=None, timing=[tim])
    print(f"{RUN}: {counts} of {n} steps; smallest proved distance {result['smallest_lower']}; "
          f"LP multipliers certify {result['segments_by_lp_dual']} of {result['segments']} "
          f"segments; {np.sum(seconds):.1f} s of proofs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
