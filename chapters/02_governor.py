# %% [markdown]
# # A reference governor that keeps faults diagnosable, and the corners it must not cut
#
# > The slow-rate governor of the paper as a Drake program: point-wise, MPCC and dual exclusion.
#
# **Source.** F. Stoican, F. Petzke, I. Prodan, S. Streif, *Hierarchical control with guaranteed
# fault diagnosability*, IFAC SAFEPROCESS 2018, Sec. 3–4 (eqs. 18–27, figs 3–4). It builds on
# chapter 1, whose FDI layer supplies the obstacles.
#
# Chapter 1 ended with a condition on the reference: the prediction
# $\Theta^\tau_{C^i,A}\bar x_{k-\tau} + \Phi^\tau_{C^i,A,B}\bar u_{[k-\tau,k-1]}$ must stay out of
# each sensor's obstacle $-V^{i,F,[\tau]}\oplus R^{i,H}$ (17), or a lost sensor can hide. The
# paper lets a **governor** at a slower rate choose the reference: it tracks an ideal path, obeys
# bounds, and steers the prediction around the obstacles. Because the governor only sees its own
# slow samples, a plan can be fine at every slow sample yet pass *through* an obstacle between
# two of them — it **cuts the corner**. The paper asks instead that the whole segment between two
# consecutive slow points miss the obstacle, and writes that as a bilevel program whose inner
# problem is a small linear program.
#
# The heavy work — one turn of the circle for every method, the baselines and the closed loop
# with faults — is done by the pipelines `governor_run`, `governor_baselines` and
# `governor_fdi_loop`; this page reads their artifacts, recomputes the small checks, and draws
# the figures with `ftcbook.governor.figures`.

# %%
import matplotlib.pyplot as plt
import numpy as np

from ftcbook.book.claims import ClaimsTable
from ftcbook.book.manifest import read_json
from ftcbook.book.tables import show_table
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.governor import figures, study
from ftcbook.governor.intersample_window import intersample_window_error
from ftcbook.governor.slow_model import slow_model
from ftcbook.rigor import book_checks

claims = ClaimsTable("paper")  # the "claims checked" table, filled as claims are proved
design, model = paper_design(), slow_model()
runs = read_json("data/governor/runs.json", "pipelines")
timing = read_json("data/governor/timing.json", "pipelines")
base = read_json("data/governor/baselines.json", "pipelines")
base_t = read_json("data/governor/baselines_timing.json", "pipelines")
loop = read_json("data/governor/fdi_loop.json", "pipelines")

# %% [markdown]
# ## 1. The slow model and the mapped point
#
# The governor runs every $N$ fast samples with its input held in between (19). Its model is
# $\breve x_{\ell+1} = A^N\breve x_\ell + \sum_{s<N}A^sB\,\breve u_\ell$ (18), and the quantity
# the FDI condition (17) constrains becomes, at the slow samples,
# $\xi^i_\ell = \breve\Theta^i\breve x_\ell + \breve\Phi^i\breve u_\ell$ with
# $\breve\Theta^i = \Theta^\tau_{C^i,A}$ and $\breve\Phi^i = \Phi^\tau_{C^i,A,B}[I;\dots;I]$
# (20)–(21). The paper assumes $N > \tau$ for this; its example has $N = \tau = 2$. The window of
# $\tau$ held inputs lies inside one hold interval whenever $\tau \le N$, so (21) is still exact
# at the slow samples — and only there: in between, the window straddles two held inputs.
#
# Both statements are checked on random states and inputs: the slow model against $N$ fast
# steps, and the mapped point against the fast-rate prediction at every slow sample.

# %%
chk = study.slow_model_check(design, model)
rng = np.random.default_rng(4)
inter = intersample_window_error(design, model, rng.uniform(-20, 20, 2),
                                 rng.uniform(-10, 10, (8, 2))).max()
print(f"slow model vs {model.N} fast steps: {chk['slow_gap']:.1e}; (21) at the slow samples: "
      f"{chk['window_error']:.1e}, between them: {inter:.2f}")
claims.add("(21) needs N > τ", "Sec. 3.1", "N > τ assumed, example N = τ = 2",
           f"exact at slow samples for τ ≤ N (error {chk['window_error']:.0e}); at the "
           f"inter-samples of N = τ off by up to {inter:.1f} on a random plan (|ŭ| ≤ 10)",
           "holds in a weaker form",
           evidence=chk["slow_gap"] < 1e-9 and chk["window_error"] < 1e-10 < 1e-3 < inter)

# %% [markdown]
# ## 2. The ideal reference is not diagnosable
#
# The paper's ideal reference is a circle of radius 25. Sampled as the governor sees it (200 slow
# steps a turn), it enters the obstacles:

# %%
ideal = runs["ideal_reference"]
print(f"the ideal circle breaks (17) at {ideal['violating_instants']} of "
      f"{ideal['fast_instants']} fast instants (worst margin {ideal['min_margin']:.3f})")
claims.add("the ideal circle needs governing", "Sec. 4, Fig. 3", "implied",
           f"(17) fails at {ideal['violating_instants']} of {ideal['fast_instants']} fast "
           "instants", "holds", evidence=ideal["violating_instants"] > 0)

# %% [markdown]
# ## Why the KKT route is hard, and how the dual avoids it
#
# A segment $[\xi_\ell, \xi_{\ell+1}]$ misses the obstacle $\{\zeta : H\zeta \le h\}$ (with
# $h > 0$: the obstacle contains the origin) exactly when the smallest scaling of the obstacle
# that touches the segment exceeds one — the inner LP (25),
#
# $$\lambda^* = \min_{\alpha,\lambda}\; \lambda \quad\text{s.t.}\quad
#   H\big(\alpha\xi_\ell + (1-\alpha)\xi_{\ell+1}\big) \le \lambda h,\quad 0\le\alpha\le 1,$$
#
# must satisfy $\lambda^* > 1$ (26). The paper replaces the inner LP by its KKT conditions (27):
# stationarity, primal and dual feasibility and complementarity $\mu_j g_j = 0$. The result is a
# mathematical program with complementarity constraints (MPCC). At every feasible point of an
# MPCC the Mangasarian–Fromovitz constraint qualification fails — the complementarity pairs leave
# no strictly feasible direction — so an NLP solver's multipliers are unbounded and its steps
# stall. The Scholtes relaxation $\mu_j g_j \le \sigma$ restores an interior for $\sigma > 0$ and
# follows the solutions as $\sigma \to 0$; Drake's native complementarity constraint is another
# route, open to SNOPT only.
#
# There is a way around complementarity altogether. By LP duality, $\lambda^* \ge 1 + \delta$
# holds if and only if the dual of (25) has a feasible point with value $\ge 1 + \delta$; so it
# suffices to add the dual's variables and its (bilinear, since $\xi$ is a variable) feasibility
# constraints to the governor's program. No complementarity, no relaxation loop: one smooth NLP.
#
# ## 3. Three governors, two baselines, one certificate
#
# Every method solves (22) — quadratic tracking of the circle ($Q = R = I$), $|\bar u| \le 10$,
# $|\bar x| \le 50$, horizon $N_p = 3$, receding — and differs only in how it keeps the
# reference out of the obstacles (32-facet circumscribed polygons of the exact obstacles):
#
# - **point-wise** (20) at the slow samples only: a sequence of convex QPs, each fixing one
#   violated facet per point (Clarabel through Drake's `MathematicalProgram`);
# - **dual** (23) on every segment, through the dual of (25): one NLP with bilinear terms,
#   solved by IPOPT through Drake, warm-started from a facet-fixed segment QP;
# - **big-M MILP** (baseline): a shared facet that both end points violate, with binaries, and
#   a piecewise-linear outer approximation of the cost (HiGHS);
# - **SCIP** (baseline): the exact nonconvex step solved to global optimality, on a few steps.
#
# - **MPCC** (27), the paper's route: each inner LP replaced by its KKT system (306
#   complementarity pairs a step), solved through the `ftcbook.mpcc` layer (tested on 71
#   MacMPEC problems, below) by the Scholtes relaxation under IPOPT and by SNOPT with Drake's native
#   complementarity constraint (IPOPT refuses that constraint). Both run over the whole turn;
#   every plan is re-checked by the LP (25). When the last relaxed NLP leaves a complementarity
#   residual above the tolerance, one more NLP with the smaller member of every pair fixed at
#   zero (the tightened NLP of Scheel and Scholtes) *polishes* it to an exactly complementary
#   point.
# - **MILP-seeded dual** (baseline): the MILP's plan as the start of the dual NLP. The MILP
#   chooses every obstacle's side globally (for its conservative facet choice), the NLP then
#   frees the separating direction and removes the cost approximation.
#
# All of them solve the same step — the same slow model, mapped points, polygons, segments and
# cost (`ftcbook.governor.step`) — so their costs can be compared directly. Whatever produced a
# step, a **certificate** independent of the solvers checks it against the *exact* obstacles
# (about 1400 facets each): the fast-rate reference outputs between the slow samples, 200 points
# of every segment, and the exact LP (25) solved by HiGHS. A step that passes at its slow samples
# but fails here *cut a corner*. One turn of the circle, every method:

# %%
show_table(study.method_rows(runs, timing, base, base_t), fmt={"total cost": ".4g"})
pw, du = runs["runs"]["pointwise"]["summary"], runs["runs"]["dual"]["summary"]
r6 = runs["runs"]["dual_remark6_max"]["summary"]
assert pw["corner_cuts"] > du["corner_cuts"] and r6["corner_cuts"] == 0

# %% [markdown]
# The paper's own route is the slow one. Over the same steps, the median solve time of each
# MPCC method relative to the dual's, and the total costs they reach:

# %%
mc = study.mpcc_comparison(runs, timing)
speed, cost = mc["speed"], mc["cost"]
print(f"first {mc['steps']} steps: median time / dual's — Scholtes {speed['mpcc_scholtes']:.1f}x, "
      f"SNOPT {speed['mpcc_snopt']:.2f}x; total cost dual {mc['cost_dual']:.2f}, Scholtes "
      f"{cost['mpcc_scholtes']:.2f}, SNOPT {cost['mpcc_snopt']:.2f}")
print(f"Scholtes steps finished by the active-set polish: {mc['polished']} of {mc['steps']}; "
      f"fallbacks {mc['failures']} {mc['statuses']}")
fast = {name: speed[m] >= 5 for m, name in (("mpcc_scholtes", "Scholtes"), ("mpcc_snopt", "SNOPT"))}
claims.target("dual reformulation at least 5x faster than the MPCC route", "the book (Sec. 3)",
              f"Scholtes/IPOPT {speed['mpcc_scholtes']:.0f}x slower than the dual; SNOPT-LCC "
              f"{speed['mpcc_snopt']:.2f}x (cost {cost['mpcc_snopt']:.1f} against the dual's "
              f"{mc['cost_dual']:.1f})",
              "; ".join(f"{'met' if ok else 'not met'} against {m}" for m, ok in fast.items()),
              evidence=sorted(fast.values()) == sorted(v >= 5 for v in speed.values()))

# %% [markdown]
# ### The MPCC layer away from the governor
#
# An MPCC solver that says "success" should say *what kind* of point it returns. Every answer of
# `ftcbook.mpcc` now carries its stationarity certificate: at the returned point the index sets
# ($G_i = 0 < H_i$, $H_i = 0 < G_i$, biactive), the multipliers of the tightened program fitted
# by a conic least-squares problem (Clarabel), and the strongest of strong (S), M-, C- or weak
# stationarity that holds, with B-stationarity by one LP per branch when few pairs are biactive
# (`ftcbook.mpcc.stationarity`). Scholtes' relaxation promises C (its limit points are
# C-stationary), the penalty and exact complementarity promise S; a point below its promise is
# polished on the branch its multipliers point to, and raised if it stays below. The test bed
# is 71 problems of Leyffer's MacMPEC collection (63 beyond the eight of the unit tests,
# transcribed with their published optima into `data/mpcc/macmpec.json`), every route from the
# collection's start and three others (`pipelines/mpcc_testbed.py`):

# %%
tb = read_json("data/mpcc/testbed.json", "pipelines")
show_table(study.mpcc_testbed_rows(tb, read_json("data/mpcc/timing.json", "pipelines")))
rate = tb["default_rate_from_collection_start"]
bad = sum(v["non-stationary success"] for v in tb["summary"].values())
claims.target("no MPCC answer reported as success below its stationarity (0)", "issue 16",
              f"{bad} of {sum(v['solves'] for v in tb['summary'].values())} solves",
              "met" if bad == 0 else "not met", evidence=(bad == 0) == all(
                  v["non-stationary success"] == 0 for v in tb["summary"].values()))
solved = rate["rate"] >= 0.9
claims.target("default route reaches the published optimum from the collection's start "
              "(≥ 90 %)", "issue 16", f"{rate['solved']} of {rate['problems']} "
              f"({100 * rate['rate']:.1f} %); not: {', '.join(rate['not_solved'])}",
              "met" if solved else "not met", evidence=rate["problems"] >= 33
              and rate["solved"] == rate["problems"] - len(rate["not_solved"]))

# %% [markdown]
# Where a route beats the published value the collection is wrong, not the route: on ex9.2.5
# four routes return 5 against the published 6, and enumerating every branch of its pairs gives 5
# as the global optimum; on bilevel1m and ex9.2.3 the published −55 is not attained by any
# branch (0 and 5 are), so every route counts as "local" there.
#
# Back to the governor: SNOPT on the exact complementarity is as fast as the dual but stops at
# worse stationary points; Scholtes' continuation reaches the dual's plans at many times its
# cost in time. What the certificate says about the plans themselves:

# %%
claims.add("segment exclusion avoids corner cutting (the book's dual route)", "Sec. 3.2, Fig. 3",
           "yes", f"point-wise: {pw['corner_cuts']} corner cuts in {pw['steps']} steps; dual "
           f"segment exclusion: {du['corner_cuts']}, {du['segments_crossing']} of them by a "
           "crossing segment", "holds up to curvature",
           evidence=pw["corner_cuts"] > du["corner_cuts"] and du["segments_crossing"] == 0)
mp = {name: runs["runs"][key]["summary"] for key, name in (("mpcc_scholtes", "Scholtes/IPOPT"),
                                                           ("mpcc_snopt", "SNOPT"))}
left = {k: v["steps"] - v["certified_steps"] for k, v in mp.items()}
claims.add("(27) keeps the segments out: no corner cutting (the paper's MPCC route)",
           "Sec. 4, Fig. 3", "no segment cuts the obstacles", "; ".join(
               f"{k}: {v['certified_steps']} of {v['steps']} steps certified, "
               f"{v['segments_crossing']} segments crossing, {v['fast_samples_inside']} steps "
               f"with a fast inter-sample inside" for k, v in mp.items()),
           "holds for the segments; " + ("every step certified" if not any(left.values())
                                         else "steps left uncertified by curvature"),
           evidence=all(v["segments_crossing"] == 0 and left[k] == v["corner_cuts"]
                        <= v["fast_samples_inside"] for k, v in mp.items()))
claims.add("inter-samples lie close to the segments for N = 2", "Sec. 4, Fig. 4", "close enough",
           f"deviation up to {du['max_deviation']:.2f}; {du['corner_cuts']} steps fail the exact "
           "check because of it", "does not hold exactly", evidence=du["corner_cuts"] > 0)
claims.add("enlarging by the deviation certifies (Remark 6)", "Remark 6", "suggested",
           f"all {r6['certified_steps']} steps certified, but cost {r6['total_cost']:.3g} vs "
           f"{du['total_cost']:.3g} and {r6['failures']} fallbacks", "holds, at a price",
           evidence=r6["corner_cuts"] == 0 and r6["total_cost"] > du["total_cost"])

# %% [markdown]
# Point-wise exclusion is cheap and cuts corners; segment exclusion through the dual removes
# every *straight* corner cut — the steps it leaves uncertified are the curvature of
# Remark 6: with $N = \tau$ the fast inter-samples do not lie on the slow segments, and near the
# obstacles a deviation of a few hundredths is enough. A small enlargement (0.05) does not help —
# the new plans switch inputs harder and deviate more. Enlarging by the largest measured
# deviation certifies every step, but with a horizon of three slow steps the governor then stalls
# behind the enlarged obstacles and its cost explodes.
#
# The paper's own statement about Fig. 3 is made for its route, the KKT conditions (27), and
# the second row above tests it there: both MPCC solvers keep every *segment* out of the
# obstacles, as claimed, and both leave the same kind of step uncertified as the dual — a fast
# inter-sample inside an obstacle while the segment around it is clear. The claim is true of
# what (27) constrains and silent on what it does not; the uncertified steps are Remark 6's
# curvature, which the paper sets aside for small $N$. So the complementarity route buys
# nothing over the dual here, and costs more time or a worse local point (Sec. 3's table).
#
# Would a bound on the input rate make the enlargement both safe and cheap? The a priori bound
# (the largest deviation over the admissible box, attained at a vertex) answers no: the
# deviation is linear in $(\bar x_\ell, \bar u_\ell, \bar u_{\ell+1}-\bar u_\ell)$, the state
# part contributes nothing for this example, and the held input's own part keeps the bound far
# above the obstacles' size whatever the rate bound. Run with the rate bound, the governor also
# loses what it had: it cannot swerve in time and stalls near the obstacles.
#
# ## 4. Where the points go (cf. figs 3 and 4)
#
# In residual space ($p\tau = 2$) each sensor's obstacle is a polygon and each governed step a
# point $\xi^i_\ell$. The ideal circle's points enter the obstacles; the governed ones go around.

# %%
figures.governed_points(design, model, runs)
plt.show()

# %% [markdown]
# Thick red: segments of the point-wise plan that cross an obstacle between two admissible slow
# points — the corner cuts. Zooming on one of the dual plan's uncertified steps shows Remark 6 at
# work: the fast inter-sample (open circle) leaves the straight segment and grazes the obstacle.

# %%
figures.curvature_zoom(design, model, runs)
plt.show()

# %% [markdown]
# The a priori bound of Remark 6, with and without the state's part, against the deviation the
# dual run actually shows; then the rate-limited run, and how many fast instants of each
# governed reference still break (17):

# %%
cb = {k: np.asarray(v) for k, v in runs["curvature_bound_a_priori"].items()}
rl, bound = runs["runs"]["dual_rate_limited"]["summary"], runs["settings"]["rate_bound"]
print(f"a priori deviation bound per sensor: input box {np.round(cb['box'], 2)}; with "
      f"|Δu| ≤ {bound}: {np.round(cb['rate_bound'], 2)} (state part removed: "
      f"{np.round(cb['rate_bound_no_state'], 2)}); measured in the dual run ≤ "
      f"{du['max_deviation']:.2f}")
print(f"rate-limited dual: certified {rl['certified_steps']}/{rl['steps']}, cost "
      f"{rl['total_cost']:.4g} (dual {du['total_cost']:.4g}), largest deviation "
      f"{rl['max_deviation']:.2f}")
claims.add("a rate bound makes the enlargement useful", "Remark 6 (our question)", "—",
           f"a priori bound ≥ {cb['rate_bound'].min():.2f} with |Δu| ≤ {bound}; rate-limited "
           f"dual costs {rl['total_cost']:.3g} vs {du['total_cost']:.3g}, "
           f"{rl['certified_steps']}/{rl['steps']} certified",
           "does not hold" if rl["total_cost"] > du["total_cost"] else "holds",
           evidence=np.allclose(cb["rate_bound"], cb["rate_bound_no_state"])
           and cb["rate_bound"].min() > 2 * du["max_deviation"]
           and (rl["total_cost"] > du["total_cost"] or rl["certified_steps"] == rl["steps"]))
amb = study.ambiguous_instants(design, runs)
print(f"fast instants where (17) fails, i.e. a lost sensor could go unnoticed: point-wise "
      f"{amb['pointwise']}, dual {amb['dual']} (ideal circle: {ideal['violating_instants']})")
assert amb["dual"] < amb["pointwise"] < ideal["violating_instants"] * 3

# %% [markdown]
# ## 5. Keeping the fast inter-samples out exactly
#
# Remark 6's enlargement is a bound on what happens between the slow samples; the thing itself
# is simpler. With the input held over $N$ fast samples (19), the reference output at the fast
# instant $aN+\tau+j$, $0<j<N$, is
# $f^i_{a,j} = \Theta^i\big(A^j\breve x_a + \textstyle\sum_{s<j}A^sB\,\breve u_a\big)
#   + \Phi^i\,[\breve u_a,\dots,\breve u_a,\breve u_{a+1},\dots]$, whose window holds
# $\min(\tau, N-j)$ copies of $\breve u_a$ and the rest of $\breve u_{a+1}$: it is *linear in the
# plan*. So each inter-sample can be kept out of the obstacles the way the dual keeps a segment
# out — a point with its own separating line $w$ in the polar of the polygon and
# $w^\top f \ge 1+\text{margin}$ (`ftcbook.governor.fast_samples`). Where the NLP starts could
# matter too: the dual above starts at the facet-fixed segment QP, which keeps each segment beyond
# one facet and so pulls the start into a corner; the exact governor
# (`ftcbook.governor.config.EXACT`) starts at the warm plan itself (the shifted previous plan),
# with the multipliers of (25) there, and is solved by SNOPT (why, in the real-time test below).
# What it buys, against the plain dual, the enlargement, and the same exact program started at
# the QP:

# %%
ex_s = runs["runs"]["dual_exact"]["summary"]
qp_s = runs["runs"]["dual_exact_qp"]["summary"]
print(f"exact inter-samples: certified {ex_s['certified_steps']}/{ex_s['steps']}, cost "
      f"{ex_s['total_cost']:.2f} (dual {du['total_cost']:.2f}, enlarged {r6['total_cost']:.4g}); "
      f"started at the facet-fixed QP instead: {qp_s['total_cost']:.3f} "
      f"({100 * (qp_s['total_cost'] / ex_s['total_cost'] - 1):+.3f} %)")
all_cert = ex_s["certified_steps"] == ex_s["steps"] == 200
claims.target("exact fast-sample exclusion certifies every step (200 of 200)", "issue 16",
              f"{ex_s['certified_steps']} of {ex_s['steps']}, {ex_s['failures']} fallbacks",
              "met" if all_cert else "not met",
              evidence=all_cert == (ex_s["corner_cuts"] == 0 and ex_s["steps"] == 200))
excess = ex_s["total_cost"] / du["total_cost"] - 1
claims.target("…at a total cost within 5 % of the segment dual", "issue 16",
              f"{100 * excess:+.1f} % ({ex_s['total_cost']:.1f} vs {du['total_cost']:.1f})",
              "met" if excess <= 0.05 else "not met",
              evidence=np.isclose(1 + excess, ex_s["total_cost"] / du["total_cost"]))

# %% [markdown]
# **Proved, not only checked.** The certificate above is itself floating point. The exact
# governor's exclusion is re-proved in rationals (`ftcbook.rigor.book_checks`): for each sensor the
# segment between two slow points and every fast output of the step are shown outside the exact
# H-representation of the obstacle by a Farkas certificate, first the multipliers of the LP (25)
# as HiGHS returns them, re-checked exactly, and an exactly constructed one if they fail. Three
# obstacles of some 1400 facets in integer arithmetic make this slow enough that the pipeline
# `governor_proofs` proves all 200 steps; the chapter re-proves the ten that come closest to an
# obstacle and checks that it reaches the pipeline's verdicts and bounds.

# %%
proofs = read_json("data/governor/proofs.json", "pipelines")
print(f"all {proofs['steps']} steps of the turn: {proofs['counts']}; smallest proved distance "
      f"{proofs['smallest_lower']:.4f}; the LP's multipliers certify "
      f"{proofs['segments_by_lp_dual']} of {proofs['segments']} segments, "
      f"{proofs['points']} fast outputs proved")
rig_steps = book_checks.closest_steps(runs["runs"]["dual_exact"]["records"], 10)
step_v = book_checks.prove_run_steps(design, model, runs["runs"]["dual_exact"], rig_steps)
piped = {r["step"]: r for r in proofs["per_step"]}
assert all(v.status == piped[k]["status"] and np.isclose(v.bounds[0], piped[k]["lower"],
                                                          rtol=1e-9, atol=0)
           for k, v in zip(rig_steps, step_v, strict=True))   # the artifact's floats are rounded
recs = [runs["runs"]["dual_exact"]["records"][k] for k in rig_steps]
float_m = [np.nanmin(np.asarray([*r["fast_margin"], *r["dense_margin"]], float)) for r in recs]
show_table([book_checks.verdict_row(v.what, v, m) for v, m in zip(step_v, float_m, strict=True)],
           fmt={"float margin": ".4f", "proved margin": ".4f", "seconds": ".2f"})
c = proofs["counts"]
claims.target("rigorous re-check: exact governor's exclusion on every step", "issue 19",
              f"{c['proved']} proved, {c['refuted']} refuted, {c['undecided']} undecided of "
              f"{proofs['steps']}; smallest proved inf-norm distance "
              f"{proofs['smallest_lower']:.4f}",
              "met" if c["proved"] == proofs["steps"] == 200 else "not met",
              evidence=sum(c.values()) == proofs["steps"] == len(piped),
              proved=f"{c['proved']} proved, ≥ {proofs['smallest_lower']:.3g}")

# %% [markdown]
# The two margin columns measure different things: the float one is the certificate's distance
# in the Euclidean norm (unit facet normals), the proved one a lower bound of the distance in the
# infinity norm drawn from the Farkas multipliers, so it is smaller by up to $\sqrt 2$ in the
# plane. What it adds is that it cannot be an artefact of rounding. What it does not cover: the
# facets are the floating-point H-representation of each obstacle, so the proof is about that
# polygon.

# %% [markdown]
# Every step is certified against the exact obstacles, where the enlargement needed a cost three
# orders of magnitude higher; under SNOPT the start hardly matters (the two starts end within the
# fraction of a per cent printed above). Is the small excess over the
# (uncertified) plain dual the price of the exact constraints, or a local optimum? SCIP on the
# same step problems, inter-samples included, answers: on the costliest steps of the turn, the
# receding run's cost against SCIP's global optimum is

# %%
show_table(study.exact_spot_rows(base, base_t))
ratios = [sp["run_over_scip"] for sp in base["exact_spot"]]
assert all(r > 1 - 1e-3 for r in ratios)          # SCIP is the global optimum, up to its gap
claims.target("exact governor within 1 % of SCIP's optimum on the hard steps", "issue 16",
              f"worst {100 * (max(ratios) - 1):.3f} % above SCIP on {len(ratios)} steps, no seed",
              "met" if max(ratios) <= 1.01 else "not met: the NLP stops at another side's local "
              "optimum", evidence=min(ratios) > 1 - 1e-3)

# %% [markdown]
# Is it real time? The slow period is $N\Delta = 0.2$ s (the example's $A$ implies
# $\Delta = 0.1$ s). The benchmark pipeline `bench_governor` runs the turn four times on the same
# machine: the exact governor's NLP solved by SNOPT, as `EXACT` does, and by IPOPT
# (`EXACT_IPOPT`: the same Drake program and warm starts), each without a limit and with a budget
# of one period per step. Under the
# budget the solver gets what is left of the period as its wall-clock limit, and a step that runs
# out applies the next input of the last solved plan; with three planned inputs, three such
# steps in a row end the run.

# %%
bench = read_json("data/governor/bench_governor.json", "bench")
show_table(study.realtime_rows(bench), fmt={"median ms": ".1f", "p99 ms": ".1f",
                                             "worst ms": ".0f", "total cost": ".2f"})
show_table(study.slowest_rows(bench, "ipopt"), fmt=".1f")
show_table(study.slowest_rows(bench, "snopt"), fmt=".1f")
same = bench["snopt_vs_ipopt"]
print(f"SNOPT against IPOPT, unlimited: applied inputs first apart by 1e-6 at step "
      f"{same['first_step_apart']}, by at most {same['max_input_diff']:.1e}; cost per step by at "
      f"most {same['max_cost_diff']:.1e}; total cost ratio {same['total_cost_ratio']:.6f}")

# %% [markdown]
# Where the time goes decides it, and why the book's governor uses SNOPT. IPOPT's interior point
# factors the full KKT system, with every
# polar row of every separating normal, at each of some thirty iterations, and its
# limited-memory Hessian multiplies the back-solves; SNOPT's SQP keeps an active set from one
# iteration to the next and solves the same program several times faster. The two do not stop at
# bit-identical plans (their tolerances differ, and once an applied input differs the receding
# runs see different states), so what is compared is the cost, over the turn and on the same
# step problems.

# %%
rt, ip = bench["runs"]["snopt_budget"], bench["runs"]["ipopt_budget"]
turn = bench["runs"]["ipopt"]["steps"]  # the whole turn, as the unlimited run did it
whole = rt["steps"] == turn and rt["within_period"] == rt["certified_steps"] == rt["steps"]
claims.target("every step within the slow period (0.2 s)", "issue 16",
              f"SNOPT: {rt['within_period']} of {rt['steps']} with the budget (worst "
              f"{1e3 * rt['max_s']:.0f} ms), {rt['certified_steps']} certified, "
              f"{rt['steps'] - rt['statuses'].get('optimal', 0)} fallbacks; IPOPT: "
              f"{ip['within_period']} of {ip['steps']}" + (", run ended early" if ip["stopped"]
                                                           else ""),
              "met with SNOPT on this machine" if whole else "not met on this machine",
              evidence=rt["steps"] <= turn and rt["solver"] == "snopt")
sm = bench["same_steps"]["methods"]
same_cost = sm["exact"]["cost_solved"] / sm["exact_ipopt"]["cost_solved"]
claims.target("…at the cost of the IPOPT governor (within 0.1 %)", "issue 16",
              f"whole turn {same['total_cost_ratio']:.5f}× IPOPT's; on the "
              f"{sm['exact']['steps']} same step problems {same_cost:.5f}×",
              "met" if max(same["total_cost_ratio"], same_cost) <= 1.001 else "not met",
              evidence=sm["exact_ipopt"]["solved"] == sm["exact"]["solved"])

# %% [markdown]
# And the test itself. The scan of (25) lists $1\le\lambda$ among the LP's constraints; read
# that way, $\lambda^* \ge 1$ holds for *every* segment and (26) rejects nothing. Re-solved both
# ways on the point-wise plan's segments that the certificate found crossing an obstacle:

# %%
b25 = study.printed_25b_check(design, runs)
print(f"{b25['crossing']} crossing segments of {b25['segments']}: rejected by λ* > 1 without "
      f"(25b): {b25['book_rejects']} (largest λ* {b25['book_max_lambda']:.3f}); by (26) with "
      f"(25b): {b25['printed_rejects']} (smallest λ* {b25['printed_min_lambda']:.3f})")
claims.add("(25b) 1 ≤ λ among the LP's constraints", "eq. (25)–(26)", "as printed",
           f"makes (26) vacuous: {b25['printed_rejects']} of {b25['crossing']} crossing segments "
           f"rejected; without it {b25['book_rejects']} are",
           "does not hold; the book drops (25b) and tests λ* > 1",
           evidence=b25["printed_rejects"] == 0 < b25["crossing"] == b25["book_rejects"])

# %% [markdown]
# ## 6. The closed loop with faults, driven by the governed references
#
# The pipeline `governor_fdi_loop` feeds each fast-rate reference into chapter 1's closed loop
# (observers, residual tests, switch with its recovery dwell) and loses each sensor in turn —
# at onsets spread over the turn and right before every instant where (17) fails — in thousands
# of trials with extreme and interior noise. Each reference is one campaign of the runner
# `ftcbook.book.campaign` (chunks of trials on Dask workers, seeded per chunk, results combined in
# trial order), so the counts are the same on one core or many. A miss is counted apart where
# (17) holds at that instant and where it fails: only the first kind would contradict the
# guarantee.

# %%
show_table(study.fdi_loop_rows(loop))
summ = loop["summary"]
miss = {k: summ[k]["missed_detections"] for k in ("dual", "pointwise", "ideal")}
tot = {k: sum(c[k] for c in summ.values()) for k in ("false_alarms", "missed_where_separated")}
claims.add("the governed reference makes FDI exact", "Sec. 3", "at every fast sample",
           f"wherever (17) holds: {tot['false_alarms']} false alarms, "
           f"{tot['missed_where_separated']} misses, delay ≤ "
           f"{max(c['max_delay_separated'] for c in summ.values())}; misses only at the "
           f"{summ['dual']['violating_instants']} curvature instants of the dual plan "
           f"({miss['dual']}) vs point-wise {miss['pointwise']}, ideal {miss['ideal']}",
           "holds up to curvature",
           evidence=all(c["false_alarms"] == 0 and c["missed_where_separated"] == 0
                        and c["max_delay_separated"] <= ex.TAU - 1 for c in summ.values())
           and miss["dual"] < miss["pointwise"] < miss["ideal"])
ex_l = summ["dual_exact"]
claims.add("…and with the exact governor, everywhere", "Sec. 3 (issue 16)", "at every fast sample",
           f"(17) fails at {ex_l['violating_instants']} instants; {ex_l['missed_detections']} "
           f"misses, {ex_l['false_alarms']} false alarms in {ex_l['trials']} trials", "holds",
           evidence=ex_l["violating_instants"] == ex_l["missed_detections"] == 0
           and ex_l["false_alarms"] == 0 and ex_l["trials"] > 0,
           proved=f"the exclusion behind it: {proofs['counts']['proved']} of {proofs['steps']} "
           "steps proved exactly")

# %% [markdown]
# Every miss is an *ambiguous* residual: one that lies in both the healthy and the faulty set,
# which is exactly what the obstacles were meant to prevent. The point-wise governor leaves
# ten times more of them than the segment governor; the enlarged obstacles of Remark 6 leave
# none at the price seen above, and so does the exact governor of section 5, at a few per cent
# of extra cost.
#
# ## 7. How good are the plans? The global optimum on a few steps
#
# SCIP solves the exact nonconvex step (quadratic cost, segment exclusion written exactly in its
# polar form) to global optimality; we compare with the MILP (conservative: one shared facet per
# segment), the dual NLP (local, started from the targets) and the MILP-seeded dual on the
# costliest steps of the turn. Each ratio is the method's true cost (22a) over SCIP's, so a
# ratio below one (beyond SCIP's gap) would mean SCIP was not globally optimal.

# %%
show_table(study.spot_rows(base, base_t))
gaps = study.spot_gaps(base)
assert all(g > -1e-3 for g in gaps["nlp"] + gaps["seeded"])   # SCIP is best, up to its gap
assert all(gs <= gm + 1e-9 for gs, gm in zip(gaps["seeded"], gaps["milp"], strict=True))
worst = {k: max(v) for k, v in gaps.items()}
claims.target("dual reformulation within 1 % of the global optimum", "the book (Sec. 7)",
              f"dual alone: worst {100 * worst['nlp']:.1f} % above SCIP on {len(gaps['nlp'])} "
              f"hard steps; seeded by the MILP: worst {100 * worst['seeded']:.2f} %",
              ("met" if worst["nlp"] <= 0.01 else "not met by the dual alone")
              + ("; met when MILP-seeded" if worst["seeded"] <= 0.01 else "; not met when seeded"),
              evidence=len(gaps["nlp"]) == len(gaps["seeded"]) > 0)
claims.target("big-M shared-face MILP is conservative (never below SCIP)", "the book's baseline",
              f"up to {100 * worst['milp']:.1f} % above SCIP", "holds",
              evidence=all(g > -1e-3 for g in gaps["milp"]))

# %% [markdown]
# The local dual NLP can land on the global optimum or well above it, depending on the step and
# its start; the shared-face MILP pays for its conservatism where the best segment passes a
# corner. Neither is uniformly closer to SCIP. Together they are: the MILP picks the side of each
# obstacle, the dual NLP then polishes within that side, and the pair is never worse than the
# MILP. Over the whole turn (table of section 3) it costs the sum of the two solve times.
#
# ## Claims checked
#
# Two tables: first what the paper claims, each row with its verdict; then the targets the book
# set itself (speeds, optimality gaps, real time, the MPCC test bed's coverage), which say how
# good the book's methods are and nothing about the paper. The chapter asserts how many rows of
# each it produces, so that a row lost to a branch not taken fails it.
#
# Where a row rests on the exclusion of the obstacles, its *rigorous* cell says how much of that
# exclusion is proved in rational arithmetic (pipeline `governor_proofs`); the other rows state
# measured quantities (costs, times, counts over a campaign), which a proof does not settle.
# The real-time rows, in particular, hold for the machine that wrote the benchmark data and are
# recomputed, not asserted, when the benchmark is re-run elsewhere.

# %%
claims.expect(10, 11)
claims.show()

# %% [markdown]
# ## What this chapter adds, and what is still open
#
# - The governor (22) as Drake programs with point-wise and dual (complementarity-free) segment
#   exclusion, a MILP baseline and a global SCIP reference, all judged by one solver-independent
#   certificate against the exact obstacles.
# - The governed references driven through chapter 1's closed loop with faults: FDI exact
#   wherever (17) holds, every miss an ambiguous residual at a curvature instant.
# - The curvature of Remark 6 measured: it is what remains after segment exclusion, and the
#   paper's enlargement cures it only at a large cost without an input-rate bound.
#
# - The paper's MPCC route over the whole turn by two methods, and the active-set polish that
#   turns a Scholtes point short of its tolerance into an exactly complementary one; judged by
#   the same certificate, it keeps every segment out, as Fig. 3 claims, and leaves curvature
#   steps uncertified, as the dual does.
# - A MILP-seeded dual that reaches the global optimum on the hard steps at MILP-plus-NLP speed.
#
# - The fast inter-samples kept out exactly (they are linear in the plan): every step of the
#   turn certified at a modest extra cost, instead of Remark 6's enlargement; SCIP on the same
#   exact steps, and the governor timed against its slow period with a budget and a certified
#   fallback.
#
# Left open: the exact governor's NLP is local, and the global optimum is checked by SCIP only on
# a few hard steps, not on every step of the turn; the plain dual started at the facet-fixed QP
# (the paper's comparison runs) keeps its local optima, which the MILP seed cures.
