# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Appendix: performance, measured against the peers
#
# > Every benchmark of the book as ratios to its peers, with the machine and versions recorded.
#
# The chapters claim speed only where a benchmark pipeline measured it: our code and its peers
# (Drake, Pinocchio, a vertex-enumeration baseline, the MPCC solvers, HiGHS, SCIP, IPOPT) timed
# in the same run on the same machine, so that a ratio means something even when the machine is
# loaded. `make bench` re-runs the benchmarks; the governor, re-planning and campaign timings
# come from their pipelines (`make pipelines`). This page only reads what they wrote: every
# number below is from `data/`.

# %%
import json
from pathlib import Path

import matplotlib.pyplot as plt
from IPython.display import Markdown, display

from ftcbook.book.manifest import read_json


def table(head, rows):
    """A Markdown table from a header and rows of cells."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    display(Markdown("\n".join(lines)))


def manifest(path):
    return json.loads(Path(path).read_text())


# %% [markdown]
# ## The machine and the versions
#
# Each benchmark records the machine it ran on, and its manifest the package versions.

# %%
benches = {
    "manipulator dynamics": ("data/manipulator/bench.json",
                             "data/manipulator/bench_manipulator.manifest.json", "bench"),
    "invariant sets (mRPI)": ("data/fdi/bench_rpi.json", "data/fdi/bench_rpi.manifest.json",
                              "bench"),
    "re-planning outer loop": ("data/replanning/timing.json",
                               "data/replanning/replanning_study.manifest.json", "pipelines"),
    "book build": ("data/book/bench_book.json", "data/book/bench_book.manifest.json", "bench"),
}
data = {k: read_json(f, target) for k, (f, _, target) in benches.items()}
mans = {k: manifest(m) for k, (_, m, _) in benches.items()}
rows = []
for k, d in data.items():
    m = d["machine"]
    rows.append([k, f"{m['machine']}, {m['cpu_count']} cores", m["platform"],
                 ", ".join(f"{p} {v}" for p, v in sorted(mans[k]["versions"].items())
                           if p in ("python", "numpy", "drake", "pin", "casadi", "scipy"))])
table(["benchmark", "machine", "platform", "versions"], rows)
assert all(d["machine"]["cpu_count"] >= 1 for d in data.values())

# %% [markdown]
# ## Manipulator dynamics (chapter 4)
#
# Inverse dynamics and mass matrix of the thesis's arm over $10^4$ random states: our batched
# Newton–Euler against Pinocchio's `rnea`/`crba` and Drake's `MultibodyPlant`, called in a loop
# (both are single-state APIs); best of several interleaved rounds.

# %%
rows = []
for mdl in data["manipulator dynamics"]["models"].values():
    s, r = mdl["seconds_per_state"], mdl["ratios"]
    rows.append([mdl["name"], f"{1e6 * s['inverse_dynamics']['ours_batched']:.2f}",
                 f"{1e6 * s['inverse_dynamics']['pinocchio_loop']:.2f}",
                 f"{1e6 * s['inverse_dynamics']['drake_loop']:.2f}",
                 f"{r['ours_batched/pinocchio']:.2f}", f"{r['ours_batched/drake']:.3f}",
                 f"{r['mass_matrix_ours_batched/pinocchio']:.2f}"])
table(["model", "ours µs/state", "Pinocchio µs/state", "Drake µs/state", "ours / Pinocchio",
       "ours / Drake", "mass matrix ours / crba"], rows)
ratios = [m["ratios"]["ours_batched/pinocchio"]
          for m in data["manipulator dynamics"]["models"].values()]
print(f"target ours/Pinocchio <= 0.5: {'met' if max(ratios) <= 0.5 else 'not met'} "
      f"(worst {max(ratios):.2f})")

# %% [markdown]
# ## Invariant sets (chapter 1)
#
# The outer approximation of the minimal robust positively invariant set of each sensor's
# estimation error: our zonotope implementation (support functions, no vertex enumeration)
# against the same algorithm on vertices, at three accuracies.

# %%
rpi = data["invariant sets (mRPI)"]
rows, all_r = [], []
for sensor, s in rpi["sensors"].items():
    for eps, r in s["results"].items():
        all_r.append(r["ratio_baseline_over_ours"])
        rows.append([sensor, eps, r["generators"], f"{1e3 * r['seconds_ours']:.2f}",
                     f"{1e3 * r['seconds_baseline']:.1f}", f"{r['ratio_baseline_over_ours']:.0f}x"])
table(["sensor", "ε", "generators", "ours ms", "vertex baseline ms", "speed-up"], rows)
assert min(all_r) == rpi["ratio_min"] and max(all_r) == rpi["ratio_max"]

# %% [markdown]
# ## The governor's programs (chapter 2)
#
# Per-step solve times over one turn (200 steps) of every method, in one pipeline run, and the
# ratio of each median to the dual reformulation's. The MILP runs are in the baselines pipeline
# (same machine, another run); SCIP only on the hard steps.

# %%
gt = read_json("data/governor/timing.json", "pipelines")
bt = read_json("data/governor/baselines_timing.json", "pipelines")
t_dual = gt["dual"]["solve_time"]["median"]
rows = []
for key in ("pointwise", "dual", "mpcc_scholtes", "mpcc_snopt"):
    st = gt[key]["solve_time"]
    rows.append([key, f"{1e3 * st['median']:.1f}", f"{1e3 * st['p95']:.1f}",
                 f"{1e3 * st['max']:.0f}", f"{st['median'] / t_dual:.2f}"])
for key in ("milp", "milp_dual"):
    st = bt[f"{key}_summary"]
    rows.append([key, f"{1e3 * st['median']:.1f}", "—", f"{1e3 * st['max']:.0f}",
                 f"{st['median'] / t_dual:.2f}"])
for sp in bt["spot"]:
    rows.append([f"SCIP, step {sp['step']}", f"{1e3 * sp['scip']['solve_time']:.0f}", "—", "—",
                 f"{sp['scip']['solve_time'] / t_dual:.0f}"])
table(["method", "median ms", "p95 ms", "max ms", "median / dual's"], rows)
assert gt["mpcc_scholtes"]["solve_time"]["median"] > gt["dual"]["solve_time"]["median"]

# %% [markdown]
# ## Set-point re-planning (chapter 6)
#
# Time per outer (re-planning) step of the Hamiltonian loop — the forward–backward sweep over the
# whole horizon, the receding-horizon version in numpy and with its window compiled by CasADi —
# against the IPOPT solution of the same problem, amortised over the outer steps.

# %%
rp = data["re-planning outer loop"]["seconds_per_outer_step"]
rows = [[case, *(f"{1e3 * t[k]:.2f}" for k in ("sweep", "receding", "receding_compiled",
                                               "nlp")),
         f"{t['nlp'] / t['receding_compiled']:.1f}"] for case, t in rp.items()]
table(["case", "sweep ms", "receding ms", "receding, compiled ms", "IPOPT ms",
       "IPOPT / compiled"], rows)
best = min(t["receding_compiled"] for t in rp.values())
print(f"target <= 1 ms per outer step: {'met' if best <= 1e-3 else 'not met'} "
      f"(best {1e3 * best:.2f} ms)")

# %% [markdown]
# ## Building the book
#
# `make book` from a warm virtual environment with current data executes every chapter and
# renders it. Measured by `pipelines/bench_book.py` (all chapters but this appendix, which cannot
# time its own build); peak memory is that of the largest single process.

# %%
bb = data["book build"]
fig, ax = plt.subplots(figsize=(8, 3))
names = list(bb["chapter_seconds"])
ax.barh(names, [bb["chapter_seconds"][n] for n in names], color="C0")
ax.set(xlabel="seconds to execute and render", title="time per chapter")
ax.invert_yaxis()
plt.tight_layout()
plt.show()
print(f"whole book {bb['wall_seconds']:.0f} s ({bb['wall_seconds'] / 60:.1f} min; target "
      f"<= 10 min from a warm venv: {'met' if bb['wall_seconds'] <= 600 else 'not met'}), "
      f"peak memory {bb['peak_rss_mib']:.0f} MiB")
assert sum(bb["chapter_seconds"].values()) <= bb["wall_seconds"] + len(names)

# %% [markdown]
# ## Campaigns on Dask
#
# The fault campaigns run through `ftcbook.book.campaign`: chunks of trials, each with its own seed
# derived from the campaign's seed and the chunk's index, on a local `dask.distributed` cluster
# (or the scheduler named by `FTCBOOK_DASK_SCHEDULER`). Throughput of the FDI campaign's trial
# function in process (synchronous) and on 1 and 2 worker processes; the results of every mode
# are checked identical.

# %%
cb = read_json("data/campaign/bench_campaign.json", "bench")
rows = [[r["mode"], r["workers"], f"{r['best_s']:.2f}", f"{r['trials_per_s']:.0f}",
         f"{r['speedup_vs_sync']:.2f}", f"{r['startup_s']:.2f}"] for r in cb["rows"]]
table(["mode", "workers", "best s", "trials / s", "vs in-process", "cluster start-up s"], rows)
fig, ax = plt.subplots(figsize=(5, 3))
dist = [r for r in cb["rows"] if r["workers"] > 0]
ax.plot([r["workers"] for r in dist], [r["trials_per_s"] for r in dist], "o-",
        label="local cluster")
sync = next(r for r in cb["rows"] if r["workers"] == 0)
ax.axhline(sync["trials_per_s"], color="k", ls="--", label="in process")
ax.set(xlabel="worker processes", ylabel="trials per second", xticks=[1, 2],
       title=f"{cb['n_trials']} trials, chunks of {cb['chunk_size']}")
ax.legend()
plt.tight_layout()
plt.show()
assert cb["results_identical"]
print(f"machine: {cb['machine']['cpu_count']} cores; load average before/after "
      f"{cb['load_average_before'][0]:.2f}/{cb['load_average_after'][0]:.2f}")
