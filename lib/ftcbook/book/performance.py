"""The performance appendix's tables and figures, read from the benchmark artifacts in ``data/``.

Nothing here times anything: the benchmark pipelines (``make bench``) and the governor and
re-planning pipelines wrote their timings, and each function turns one artifact into table rows
(dicts, for :func:`ftcbook.book.tables.show_table`) or a matplotlib Figure. Ratios are of times
measured in the same run on the same machine; each row says what it compares.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from ftcbook.book.manifest import read_json

ROOT = Path(__file__).resolve().parents[3]
VERSIONS_SHOWN = ("python", "numpy", "scipy", "drake", "pin", "casadi")
"""Packages whose versions the machine table lists (the manifests hold all of them)."""


@dataclass(frozen=True)
class Benchmark:
    """Where one benchmark's timings live and how they were taken.

    Attributes
    ----------
    artifact, manifest : str
        Paths under the repository root of the timing JSON and of its pipeline's manifest.
    target : str
        ``make`` target that writes them.
    timing : str
        How a time was taken; ``{repeats}`` is filled from the artifact.
    """

    artifact: str
    manifest: str
    target: str
    timing: str


BENCHMARKS = {
    "manipulator dynamics": Benchmark(
        "data/manipulator/bench.json", "data/manipulator/bench_manipulator.manifest.json",
        "bench", "best of {repeats} interleaved rounds"),
    "invariant sets (mRPI)": Benchmark(
        "data/fdi/bench_rpi.json", "data/fdi/bench_rpi.manifest.json", "bench",
        "best of {repeats} interleaved rounds"),
    "governor programs": Benchmark(
        "data/governor/timing.json", "data/governor/governor_run.manifest.json", "pipelines",
        "one solve per step, statistics over the steps"),
    "governor MILP baselines": Benchmark(
        "data/governor/baselines_timing.json", "data/governor/governor_baselines.manifest.json",
        "pipelines", "one solve per step, statistics over the steps"),
    "governor real time": Benchmark(
        "data/governor/bench_governor.json", "data/governor/bench_governor.manifest.json",
        "bench", "one solve per step with and without the 0.2 s budget, statistics over the "
        "steps"),
    "re-planning outer loop": Benchmark(
        "data/replanning/timing.json", "data/replanning/replanning_study.manifest.json",
        "pipelines", "one run per method (receding horizon: median step), "
        "BLAS threads: {blas_threads}"),
    "re-planning like for like": Benchmark(
        "data/replanning/bench_replanning.json",
        "data/replanning/bench_replanning.manifest.json", "bench",
        "every recorded window replayed, best of {repeats} interleaved rounds"),
    "campaign on Dask": Benchmark(
        "data/campaign/bench_campaign.json", "data/campaign/bench_campaign.manifest.json",
        "bench", "best of {repeats} runs per mode"),
    "book build": Benchmark(
        "data/book/bench_book.json", "data/book/bench_book.manifest.json", "bench", "one build"),
}
"""Every benchmark the appendix reads, by the name its tables use."""

FORMATS: dict[str, dict[str, str]] = {
    "dynamics": {"ours (ns/state)": ".1f", "peer (ns/state)": ".1f", "ours / peer": ".2f",
                 "floor (ns/state)": ".1f", "ours / floor": ".1f"},
    "invariant sets": {"ε": ".0e", "ours (ms)": ".3f", "ours, cold (ms)": ".3f",
                       "numpy route (ms)": ".3f", "outward (ms)": ".3f",
                       "baseline (ms)": ".1f", "baseline / ours": ".0f",
                       "baseline / ours, cold": ".0f"},
    "invariant sets by dimension": {"ours (ms)": ".3f", "numpy route (ms)": ".3f",
                                    "floor (ms)": ".3f", "ours / floor": ".1f",
                                    "floor GFLOP/s": ".2f", "flop floor (µs)": ".2f",
                                    "ours / flop floor": ".0f"},
    "governor": {"median ms": ".1f", "p95 ms": ".1f", "max ms": ".0f", "median / dual's": ".2f"},
    "replanning": {"sweep ms": ".2f", "receding ms": ".2f", "receding, compiled ms": ".2f",
                   "IPOPT ms": ".2f", "IPOPT / compiled": ".1f"},
    "replanning like for like": {"ours ms (median)": ".3f", "ours ms (worst)": ".3f",
                                 "fastest IPOPT ms (median)": ".2f",
                                 "IPOPT / ours (median)": ".1f",
                                 "IPOPT / ours (worst window)": ".1f",
                                 "ours / floor (median)": ".1f", "IPOPT build s (max)": ".2f"},
    "campaign": {"best s": ".2f", "trials / s": ".0f", "vs in-process": ".2f",
                 "cluster start-up s": ".2f"},
}
"""Number formats of each table's columns (``fmt`` of :func:`ftcbook.book.tables.show_table`)."""


def load(name: str, root: Path = ROOT) -> dict[str, Any]:
    """The timing artifact of benchmark ``name`` (a key of :data:`BENCHMARKS`).

    Raises
    ------
    ValueError
        On an unknown name.
    FileNotFoundError
        If the artifact is missing (the message names the ``make`` target).
    """
    if name not in BENCHMARKS:
        raise ValueError(f"unknown benchmark {name!r}; one of {sorted(BENCHMARKS)}")
    b = BENCHMARKS[name]
    return read_json(root / b.artifact, b.target)


def machine_rows(root: Path = ROOT) -> list[dict[str, Any]]:
    """One row per benchmark: artifact, machine, cores, platform, versions, timing rule, load.

    The machine and core count come from the artifact's ``machine`` record (None where the
    pipeline keeps none; the platform then comes from the manifest). The load average is the
    1-minute one before and after the run, where the pipeline recorded it (else None).
    """
    rows = []
    for name, b in BENCHMARKS.items():
        data = load(name, root)
        manifest = read_json(root / b.manifest, b.target)
        m = data.get("machine", {})
        load_avg = None
        if "load_average_before" in data:
            load_avg = (f"{data['load_average_before'][0]:.2f} → "
                        f"{data['load_average_after'][0]:.2f}")
        rows.append({
            "benchmark": name, "artifact": b.artifact,
            "machine": m.get("machine"), "cores": m.get("cpu_count"),
            "platform": m.get("platform", manifest.get("platform")),
            "versions": ", ".join(f"{p} {v}" for p, v in sorted(manifest["versions"].items())
                                  if p in VERSIONS_SHOWN),
            "timing": b.timing.format(**data), "load average": load_avg})
    return rows


def dynamics_rows(bench: dict[str, Any]) -> list[dict[str, Any]]:
    """Per arm model, quantity, route and batch size: ns per state of ours and of its peer, the
    ratio ours / peer (below 1: ours is faster) and, for the compiled torque, the flop floor
    (CasADi's operation count over the scalar flop rate measured in the same run) and ours / floor.

    Peers: Pinocchio and Drake called from Python once per state for the numpy route; Pinocchio's
    ``rnea``/``crba``/``aba`` compiled from the ``pin`` wheel's headers and looped in C++ for the
    compiled route (``None`` where it could not be built; the artifact's ``peer`` says why).
    """
    rows = []

    def row(model, quantity, ours, peer, batch, t, t_peer, floor=None):
        rows.append({"model": model, "quantity": quantity, "ours": ours, "peer": peer,
                     "batch": batch, "ours (ns/state)": 1e9 * t,
                     "peer (ns/state)": None if t_peer is None else 1e9 * t_peer,
                     "ours / peer": None if t_peer is None else t / t_peer,
                     "floor (ns/state)": None if floor is None else 1e9 * floor,
                     "ours / floor": None if floor is None else t / floor})

    for m in bench["models"].values():
        t, tm, n = (m["seconds_per_state"]["inverse_dynamics"], m["seconds_per_state"]
                    ["mass_matrix"], bench["states"])
        for peer, key in (("Pinocchio rnea, Python loop", "pinocchio_loop"),
                          ("Drake, Python loop", "drake_loop")):
            row(m["name"], "τ", "numpy, batched", peer, n, t["ours_batched"], t[key])
        row(m["name"], "M", "numpy, batched", "Pinocchio crba, Python loop", n,
            tm["ours_batched"], tm["pinocchio_crba_loop"])
        c = m.get("compiled")
        if c is None:
            continue
        cs, floor = c["seconds_per_state"], c["floor_seconds_per_state"]
        peer = "compiled Pinocchio" if "peer" in cs else f"none ({c['peer']})"
        for route, key in (("compiled, Python call", "ours"), ("compiled, raw C loop", "ours_raw")):
            for b, v in cs[key].items():
                row(m["name"], "τ", route, peer, int(b), v, cs.get("peer", {}).get(b), floor)
        for q, key in (("M", "mass"), ("forward dynamics", "fd")):
            for b, v in cs[f"ours_{key}"].items():
                row(m["name"], q, "compiled, Python call", peer, int(b), v,
                    cs.get(f"peer_{key}", {}).get(b))
    return rows


def invariant_set_rows(rpi: dict[str, Any]) -> list[dict[str, Any]]:
    """Per sensor and accuracy ε: the rows chapter 1 shows (:func:`ftcbook.fdi.study.bench_rows`),
    the set's size, ms of ours and of the vertex baseline, and the ratio baseline / ours."""
    from ftcbook.fdi.study import bench_rows

    return bench_rows(rpi)


def invariant_set_scaling_rows(rpi: dict[str, Any]) -> list[dict[str, Any]]:
    """Per state dimension ``n`` (random Schur ``A``, unit box ``W``): ``s``, the set's
    generators, ms of ours (default and numpy routes) and of the support-function floor, their
    ratio and the floor's rate, and the floor's flops at the machine's peak rate (µs) with
    ours over it."""
    return [{"n": c["n"], "s": c["s"], "generators": c["generators"],
             "ours (ms)": 1e3 * c["seconds_ours"], "numpy route (ms)": 1e3 * c["seconds_numpy"],
             "floor (ms)": 1e3 * c["seconds_floor"],
             "ours / floor": c["ratio_ours_over_floor"], "floor GFLOP/s": c["floor_gflops"],
             "flop floor (µs)": 1e6 * c["seconds_flop_floor"],
             "ours / flop floor": c["ratio_ours_over_flop_floor"]}
            for c in rpi["scaling"]["cases"]]


def governor_rows(timing: dict[str, Any], baselines: dict[str, Any]) -> list[dict[str, Any]]:
    """Per method: median, 95th percentile and largest per-step solve time (ms) and the median's
    ratio to the dual reformulation's median; MILP rows from the baselines run (no p95 kept),
    and SCIP's time on each hard step of the spot check against the same dual median."""
    dual = timing["dual"]["solve_time"]["median"]

    def row(method: str, median: float, p95: float | None, worst: float | None) -> dict:
        return {"method": method, "median ms": 1e3 * median,
                "p95 ms": None if p95 is None else 1e3 * p95,
                "max ms": None if worst is None else 1e3 * worst,
                "median / dual's": median / dual}

    rows = [row(k, st["median"], st["p95"], st["max"])
            for k in ("pointwise", "dual", "dual_exact", "dual_exact_qp", "mpcc_scholtes",
                      "mpcc_snopt")
            for st in [timing[k]["solve_time"]]]
    rows += [row(k, st["median"], None, st["max"])
             for k in ("milp", "milp_dual") for st in [baselines[f"{k}_summary"]]]
    rows += [row(f"SCIP, step {sp['step']}", sp["scip"]["solve_time"], None, None)
             for sp in baselines["spot"]]
    return rows


def replanning_rows(timing: dict[str, Any]) -> list[dict[str, Any]]:
    """Per case: ms per outer step of the sweep, the receding horizon in numpy and compiled by
    CasADi, and IPOPT (amortised), and the ratio IPOPT / compiled receding horizon."""
    keys = {"sweep ms": "sweep", "receding ms": "receding",
            "receding, compiled ms": "receding_compiled", "IPOPT ms": "nlp"}
    return [{"case": case, **{col: 1e3 * t[k] for col, k in keys.items()},
             "IPOPT / compiled": t["nlp"] / t["receding_compiled"]}
            for case, t in timing["seconds_per_outer_step"].items()]


def replanning_like_for_like_rows(bench: dict[str, Any]) -> list[dict[str, Any]]:
    """Per problem of ``bench_replanning``: our compiled window solve against the fastest IPOPT
    configuration on the same recorded windows (solvers built beforehand, their build apart),
    and against the floor (our J + gradient evaluations timed in a C loop)."""
    rows = []
    for case, c in bench["cases"].items():
        fastest = min(c[k]["median"] for k in ("ipopt_seconds", "ipopt_jit_seconds",
                                                "ipopt_exact_seconds"))
        rows.append({"case": case, "windows": c["windows_solved"],
                     "ours ms (median)": 1e3 * c["ours_seconds"]["median"],
                     "ours ms (worst)": 1e3 * c["ours_seconds"]["max"],
                     "fastest IPOPT ms (median)": 1e3 * fastest,
                     "IPOPT / ours (median)": c["fastest_ipopt_over_ours"]["median"],
                     "IPOPT / ours (worst window)": c["fastest_ipopt_over_ours"]["worst"],
                     "ours / floor (median)": c["ours_over_floor"]["median"],
                     "IPOPT build s (max)": max(c["ipopt_build_seconds"].values())})
    return rows


def campaign_rows(bench: dict[str, Any]) -> list[dict[str, Any]]:
    """Per execution mode: workers, best seconds, trials per second, speed-up against the
    in-process run and the cluster's start-up seconds."""
    return [{"mode": r["mode"], "workers": r["workers"], "best s": r["best_s"],
             "trials / s": r["trials_per_s"], "vs in-process": r["speedup_vs_sync"],
             "cluster start-up s": r["startup_s"]} for r in bench["rows"]]


def book_build_figure(bench: dict[str, Any]) -> Figure:
    """Horizontal bars: seconds to execute and render each chapter."""
    fig, ax = plt.subplots(figsize=(8, 3))
    names = list(bench["chapter_seconds"])
    ax.barh(names, [bench["chapter_seconds"][n] for n in names], color="C0")
    ax.set(xlabel="seconds to execute and render", title="time per chapter")
    ax.invert_yaxis()
    fig.tight_layout()
    return fig


def campaign_figure(bench: dict[str, Any]) -> Figure:
    """Trials per second against worker processes, with the in-process rate as a line."""
    fig, ax = plt.subplots(figsize=(5, 3))
    dist = [r for r in bench["rows"] if r["workers"] > 0]
    ax.plot([r["workers"] for r in dist], [r["trials_per_s"] for r in dist], "o-",
            label="local cluster")
    sync = next(r for r in bench["rows"] if r["workers"] == 0)
    ax.axhline(sync["trials_per_s"], color="k", ls="--", label="in process")
    ax.set(xlabel="worker processes", ylabel="trials per second",
           xticks=[r["workers"] for r in dist],
           title=f"{bench['n_trials']} trials, chunks of {bench['chunk_size']}")
    ax.legend()
    fig.tight_layout()
    return fig
