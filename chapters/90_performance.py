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
# number below is from `data/`, through `ftcbook.book.performance`, which turns each artifact
# into table rows and never times anything itself.

# %%
import matplotlib.pyplot as plt

from ftcbook.book import performance as perf
from ftcbook.book.tables import show_table
from ftcbook.governor import study as gstudy

# %% [markdown]
# ## The machine, the versions and how each time was taken
#
# Each benchmark records the machine it ran on (its architecture, core count and platform
# string), and its pipeline's manifest the package versions; the governor's timing files keep
# no machine record of their own, so only the manifest's platform is shown for them. The
# *timing* column says how a number was obtained:
#
# - **best of N interleaved rounds** (`ftcbook.book.benchmarking.best_times`): every contender
#   runs once to warm its caches, then N rounds follow in which the contenders take turns, with
#   the garbage collector off, and each keeps its shortest time. Other processes can only add
#   time, so the minimum is the best estimate of the undisturbed cost, and because the
#   contenders alternate within a round a busy spell of the machine slows all of them alike
#   rather than whichever happened to run then.
# - **one solve per step** (the governor): each of the 200 steps is solved once and the table
#   gives the median, the 95th percentile and the largest time over the steps. The median is
#   robust to a few disturbed steps; the tail columns are not, and include the machine's noise.
# - **one run per method** (re-planning, the book build): a single wall-clock measurement,
#   as exposed to the load as any one run; the re-planning pipeline pins BLAS to the recorded
#   thread count, because threads only contend for the cores on programs this small.
#
# The *load average* (the 1-minute average number of runnable processes, before and after the
# run) is recorded only by the campaign benchmark. Before the run it counts other jobs alone: a
# value near the core count means the cores were already busy, and afterwards it includes the
# benchmark's own workers. The machine is shared, so absolute times move between runs; the
# ratios, taken within one run, are what the chapters rely on.

# %%
machines = perf.machine_rows()
show_table(machines)
assert all(r["cores"] is None or r["cores"] >= 1 for r in machines)

# %% [markdown]
# ## Manipulator dynamics (chapter 4)
#
# Inverse dynamics τ, mass matrix M and forward dynamics of the thesis's arm, per state, on
# random states. Our numpy recursion is set against Pinocchio and Drake called from Python once
# per state; the same recursion generated to C by CasADi (`ftcbook.arm.compiled_dynamics`) is set
# against Pinocchio compiled from the `pin` wheel's headers and looped in C++, at batch sizes from
# 1 to $10^5$, both through our Python call (validation included) and as the bare C loop. *ours /
# peer* below 1 means ours is faster. Our Python call enters the C through a small CPython
# extension compiled with it (`ftcbook.arm.entry_points`), and the batch loop takes the sines and
# cosines of a chunk of states four at a time through glibc's vector library
# (`ftcbook.arm.vector_trig`). The *floor* is the flop count of the generated torque over the
# scalar multiply-add rate measured in the same run: no code doing these operations one at a time
# can be faster, and since it counts the sines and cosines as free it lies below what any
# implementation reaches. The targets: at most the compiled peer's time at every batch size, a
# fixed cost per call under 2 µs, and within 2× of the floor.

# %%
bm = perf.load("manipulator dynamics")
dynamics = perf.dynamics_rows(bm)
show_table(dynamics, fmt=perf.FORMATS["dynamics"])
for m in bm["models"].values():
    c = m["compiled"]
    print(f"{m['name']}: peer {c['peer']}; fixed cost per call "
          f"{1e6 * c['fixed_cost_s']['ours_batch_of_one']:.2f} µs; targets "
          + ", ".join(f"{k} {'met' if v else 'not met'}" for k, v in c["targets"].items()))
assert all(r["ours / peer"] is None or r["ours / peer"] > 0 for r in dynamics)

# %% [markdown]
# ## Invariant sets (chapter 1)
#
# The outer approximation of the minimal robust positively invariant set of each sensor's
# estimation error: our zonotope implementation (support functions, no vertex enumeration)
# against the same algorithm on vertices, at three accuracies ε, both on the floats as they
# come (the outward-rounded default, which makes our set invariant as computed, is timed
# beside). Ours searches for $s$ and $\alpha$ in one compiled C loop
# (`ftcbook.sets.compiled_search`; the numpy search, the reference, is its own column). Every
# method is timed warm, as the second of two calls back to back, and cold, as the first call
# right after the other methods' turns; the ratio is of the warm times, with the cold one
# beside it. The speed-up is the other way round from the table above: the *baseline's* time
# divided by ours, so larger is better for us.
# A smaller ε takes more terms of the Minkowski sum, hence more generators for us and more
# vertices to sum and prune for the baseline.

# %%
rpi = perf.load("invariant sets (mRPI)")
sets = perf.invariant_set_rows(rpi)
show_table(sets, fmt=perf.FORMATS["invariant sets"])
speedups = [r["baseline / ours"] for r in sets]
assert min(speedups) == rpi["ratio_min"] and max(speedups) == rpi["ratio_max"]
cold = [r["baseline / ours, cold"] for r in sets]
print(f"baseline / ours from {min(speedups):.0f}x to {max(speedups):.0f}x warm (cold: "
      f"{min(cold):.0f}x to {max(cold):.0f}x), search route {rpi['route']}; the target of 100x "
      f"at every ε is {'met' if min(speedups) >= 100 else 'not met'}")
assert all(r["ours (ms)"] <= r["ours, cold (ms)"] for r in sets)   # warm is never slower

# %% [markdown]
# How does it scale with the state dimension? For $n$ from 2 to 32, a random Schur $A$ (seeded,
# spectral radius 0.9), the unit box $W$ and $\varepsilon = 10^{-3}$, ours (the search for $s$
# and $\alpha$, the validation and the merged outer set included) against the
# *support-function floor*: the least work any support-function method must do once $s$ is
# known — the blocks $A^iG$, $i \le s$, by doubling, and their supports on the facet normals of
# $W$ and the unit vectors in one pass, in numpy. The floor's rate (its flop count over its
# time) says how close that pass comes to the machine: small $n$ is all call overhead, large
# $n$ is matrix products. That floor binds numpy code only; the *flop floor* binds any code:
# the same flop count at the machine's peak rate, measured in the same run as the best rate of
# a single-threaded square matrix product (printed below the table). Ours over the
# flop floor is what a faster implementation could still gain. The vertex baseline is out of
# reach beyond the plane ($F_s$ has $O(s^{n-1})$ vertices).

# %%
scaling = perf.invariant_set_scaling_rows(rpi)
show_table(scaling, fmt=perf.FORMATS["invariant sets by dimension"])
assert all(r["n"] <= r["generators"] <= r["s"] * r["n"] for r in scaling)  # merged, full-dim.
assert all(r["ours / flop floor"] >= 1 for r in scaling), "the flop floor is a lower bound"
print(f"peak rate {rpi['scaling']['peak_gflops']:.1f} GFLOP/s ({rpi['scaling']['peak_n']}-square "
      f"product, one thread); ours / flop floor from "
      + ", ".join(f"{r['ours / flop floor']:.0f} (n = {r['n']})" for r in scaling))

# %% [markdown]
# ## The governor's programs (chapter 2)
#
# Per-step solve times over one turn (200 steps) of every method, in one pipeline run, and the
# ratio of each median to the dual reformulation's median (so the dual's own row reads 1, and a
# method twice as slow per typical step reads 2). The MILP runs are in the baselines pipeline
# (same machine, another run, which kept no 95th percentile); SCIP only on the hard steps, where
# each row is that single step's time against the same dual median.

# %%
governor = perf.governor_rows(perf.load("governor programs"),
                              perf.load("governor MILP baselines"))
show_table(governor, fmt=perf.FORMATS["governor"])
by_method = {r["method"]: r for r in governor}
assert by_method["mpcc_scholtes"]["median ms"] > by_method["dual"]["median ms"]

# %% [markdown]
# Is the recommended governor (exact inter-samples, started at the warm plan) real time? That
# depends on the machine and on the NLP solver. The benchmark `bench_governor` runs the turn four
# times in one process: the same Drake program solved by IPOPT and by SNOPT, each without a limit
# and with a budget of one slow period (0.2 s) per step, after which a step applies the next input
# of its last solved plan (three in a row end the run). The counts below say what happened on the
# machine that wrote the data; the second and third tables say where the slowest steps spend
# their time (building the Drake program, the solver).

# %%
rt = perf.load("governor real time")
show_table(gstudy.realtime_rows(rt), fmt={"median ms": ".1f", "p99 ms": ".1f", "worst ms": ".0f",
                                          "total cost": ".2f"})
show_table(gstudy.slowest_rows(rt, "ipopt"), fmt=".1f")
show_table(gstudy.slowest_rows(rt, "snopt"), fmt=".1f")
for name, r in rt["runs"].items():
    print(f"{name}: {r['certified_steps']} of {r['steps']} steps certified, "
          f"{r['within_period']} within the period")
assert all(r["certified_steps"] == r["steps"] for k, r in rt["runs"].items() if "budget" not in k)
snopt_ratio = rt["runs"]["ipopt"]["median_s"] / rt["runs"]["snopt"]["median_s"]
print(f"median step, IPOPT / SNOPT: {snopt_ratio:.1f}x")

# %% [markdown]
# The governor's methods like for like: the same step problems (state, targets and previous point
# of every tenth step of the recorded exact run and of the six closest to the obstacles), every
# method started from the same targets and run
# step by step in turn, set-up included in the wall time and the Drake program build shown apart
# where it is a separate phase. The programs differ in what they exclude, so "solved" counts
# matter as much as times: the MILP's shared facet rejects steps the others solve.

# %%
same = gstudy.same_step_rows(rt)
show_table(same, fmt={"median ms": ".1f", "worst ms": ".0f", "build ms (median)": ".1f",
                      "time / exact governor's (median)": ".2f"})
assert {r["method"]: r for r in same}["exact governor"]["time / exact governor's (median)"] == 1

# %% [markdown]
# ## Set-point re-planning (chapter 6)
#
# Time per outer (re-planning) step of the Hamiltonian loop — the forward–backward sweep over the
# whole horizon, the receding-horizon version in numpy and with its window compiled by CasADi —
# against the IPOPT solution of the same problem, amortised over the outer steps. The sweep's and
# IPOPT's times are their whole solve divided by the number of outer steps; the receding
# horizon's is the median step. The last column divides IPOPT's time by the compiled receding
# horizon's: how many times faster the compiled loop is than solving the program outright.

# %%
replanning = perf.replanning_rows(perf.load("re-planning outer loop"))
show_table(replanning, fmt=perf.FORMATS["replanning"])

# %% [markdown]
# That ratio sets a whole-horizon solve against one window, which is not like for like. The
# benchmark `bench_replanning` is: it records every window the online loop poses (its current
# error, disturbance estimate, warm start and pinned offset) and replays each one with our
# compiled window solver (BFGS in C on CasADi-generated $J$ and $\nabla J$, one call) and with
# IPOPT on the very same window problem, its solver built once per window length before any
# timing (build time shown apart) in three configurations — limited-memory Hessian with $J$
# interpreted (as the whole-horizon solve runs it), the same with $J$ jit-compiled to C, and the
# exact Hessian — against the fastest of the three on each window. Both stop on the same
# gradient tolerance, and their $J$ agree (where IPOPT lands on another stationary point of
# these non-convex windows, the pipeline counts it). The floor is our own $J$ and gradient
# evaluations, timed in a C loop: what the solve would cost if evaluating were all it did.

# %%
like = perf.replanning_like_for_like_rows(perf.load("re-planning like for like"))
show_table(like, fmt=perf.FORMATS["replanning like for like"])
worst_ms = max(r["ours ms (worst)"] for r in like)
least = min(r["IPOPT / ours (median)"] for r in like)
print(f"target <= 1 ms per outer step: {'met' if worst_ms <= 1 else 'not met'} (worst window "
      f"{worst_ms:.2f} ms); target >= 3x IPOPT like for like: "
      f"{'met' if least >= 3 else 'not met'} (median ratio {least:.0f}x at least, worst single "
      f"window {min(r['IPOPT / ours (worst window)'] for r in like):.1f}x)")
assert {r["case"] for r in like} == set(perf.load("re-planning outer loop")
                                       ["seconds_per_outer_step"])  # every problem replayed

# %% [markdown]
# ## Building the book
#
# `make book` from a warm virtual environment with current data executes every chapter and
# renders it. Measured by `pipelines/bench_book.py` (all chapters but this appendix, which cannot
# time its own build); peak memory is that of the largest single process. The per-chapter times
# are whole seconds as the build prints them, so their sum may exceed the wall time by up to a
# second per chapter.

# %%
bb = perf.load("book build")
perf.book_build_figure(bb)
plt.show()
wall = bb["wall_seconds"]
print(f"whole book {wall:.0f} s ({wall / 60:.1f} min; target <= 10 min from a warm venv: "
      f"{'met' if wall <= 600 else 'not met'}), peak memory {bb['peak_rss_mib']:.0f} MiB")
assert sum(bb["chapter_seconds"].values()) <= wall + len(bb["chapter_seconds"])

# %% [markdown]
# ## Campaigns on Dask
#
# The fault campaigns run through `ftcbook.book.campaign`: chunks of trials, each with its own seed
# derived from the campaign's seed and the chunk's index, on a local `dask.distributed` cluster
# (or the scheduler named by `FTCBOOK_DASK_SCHEDULER`). Throughput of the FDI campaign's trial
# function in process (synchronous) and on 1 and 2 worker processes; the results of every mode
# are checked identical. *vs in-process* is a mode's trials per second divided by the in-process
# rate; the cluster's start-up is timed apart and left out of the best time. The workers share
# the machine's cores (first table) with the scheduler and the client process, so what a second
# worker can add is bounded by the cores, not by the runner.

# %%
cb = perf.load("campaign on Dask")
show_table(perf.campaign_rows(cb), fmt=perf.FORMATS["campaign"])
perf.campaign_figure(cb)
plt.show()
assert cb["results_identical"]
