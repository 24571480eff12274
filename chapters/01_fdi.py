# %% [markdown]
# # Set-membership fault detection and isolation for a multi-sensor plant
#
# > Per-sensor observers, invariant zonotopes, residual sets that tell a lost sensor apart.
#
# **Source.** F. Stoican, F. Petzke, I. Prodan, S. Streif, *Hierarchical control with guaranteed
# fault diagnosability*, IFAC SAFEPROCESS 2018 (IFAC-PapersOnLine 51-24, 1105–1110), Sec. 2 and
# the example of Sec. 4. Equation numbers are the paper's. This chapter builds the low level of
# the paper's scheme; the reference governor that keeps the reference diagnosable is the next
# chapter.
#
# A plant is read by three sensors. Each sensor feeds its own Luenberger observer, and the
# controller uses one of the estimates — the one a switch judges healthy. A sensor may be lost
# entirely: it then outputs noise only. The question is how to tell, from a short window of a
# sensor's outputs, whether it is healthy — with no false alarm and no missed fault, guaranteed,
# for every disturbance and noise inside known bounds. The paper's answer is set-membership: bound
# everything that can happen in the healthy case by a set, bound everything that can happen under
# the fault by another, and make sure the two never meet.

# %%
import matplotlib.pyplot as plt
import numpy as np

from ftcbook.book.claims import ClaimsTable
from ftcbook.book.manifest import read_json
from ftcbook.book.tables import show_table
from ftcbook.fdi import delayed_feedback, figure_scale, figures, lifted, study, switched_error
from ftcbook.fdi import example as ex
from ftcbook.fdi.design import paper_design
from ftcbook.fdi.gains import match_printed_gains
from ftcbook.fdi.references import circle_reference, setpoint_reference
from ftcbook.fdi.residual_terms import lemma2_readings
from ftcbook.fdi.separation import obstacle_in_state_plane, separation_margins
from ftcbook.rigor import all_of, book_checks, prove_schur_stable
from ftcbook.rigor.tail import prove_tail_construction

claims = ClaimsTable("paper")  # the "claims checked" table, filled as claims are proved

# %% [markdown]
# ## 1. Plant, sensors and observers
#
# The plant and its sensors, sampled at the fast period, are
#
# $$x_{k+1} = A x_k + B u_k + E w_k,\qquad y^i_k = C^i x_k + \eta^i_k,\quad i = 1, 2, 3,
# \tag{1}$$
#
# with $w_k \in W$ and $\eta^i_k \in V^i$ bounded. The example of Sec. 4 has
# $A = \left[\begin{smallmatrix}1 & 0.1\\ 0 & 1\end{smallmatrix}\right]$,
# $B = \left[\begin{smallmatrix}0 & 0.5\\ 1 & 1\end{smallmatrix}\right]$,
# $E = \left[\begin{smallmatrix}0\\ 0.1\end{smallmatrix}\right]$, $C^1 = [1.5\;\,0]$,
# $C^2 = [1\;\,-1]$, $C^3 = [1.5\;\,1]$ and every bound equal to $0.1$. Each sensor has a
# Luenberger observer $\hat x^i_{k+1} = A\hat x^i_k + Bu_k + L^i(y^i_k - C^i\hat x^i_k)$ (4), whose
# error $\tilde x^i = x - \hat x^i$ obeys
#
# $$\tilde x^i_{k+1} = (A - L^iC^i)\,\tilde x^i_k - L^i\eta^i_k + E w_k. \tag{5}$$
#
# The paper places the observer poles "between 0.9 and 0.95" and prints three gains, but the
# line that says which gain belongs to which sensor is not legible. We match them by the poles
# they give, and find the poles whose pole-placement gain rounds to each printed one:

# %%
for C in ex.C:
    lifted.require_observable(ex.A, C)
matches = match_printed_gains()  # ordered by sensor
show_table(study.gain_rows(matches))
worst_out = max(m.range_violation for m in matches)
claims.add("observer gains place the poles in [0.9, 0.95]", "Sec. 4", "yes",
           f"the printed (rounded) gains give poles "
           f"{[np.round(m.poles.real, 3).tolist() for m in matches]}, outside by at most "
           f"{worst_out:.1e}; poles {[m.reproducing_poles.tolist() for m in matches]} "
           "reproduce them", "holds up to rounding",
           evidence=[m.sensor for m in matches] == [0, 1, 2] and 0 < worst_out < 2e-3
           and all(np.allclose(np.round(m.redesigned_gain, 3), m.gain) for m in matches))

# %% [markdown]
# Sensors 1 and 3 get the poles $0.9$ and $0.95$ — the ends of the stated range — and sensor 2
# gets $0.94, 0.945$. Rounded to three decimals, the printed gains move the outer poles just
# outside the range; we use the printed gains throughout, as the paper does.
#
# ## 2. The delayed feedback and the lifted loop
#
# The reference $\bar x$ obeys the nominal dynamics $\bar x_{k+1} = A\bar x_k + B\bar u_k$ (2),
# and the control (6) corrects the feed-forward with a **delayed** estimate chosen by the switch,
# $u_k = \bar u_k + K(\bar x_{k-\tau+1} - \hat x^{i_k}_{k-\tau+1})$. The tracking error
# $z = x - \bar x$ then obeys the fixed-delay system
#
# $$ z_{k+1} = A z_k + BK\big(\tilde x^{i_k}_{k-\tau+1} - z_{k-\tau+1}\big) + E w_k, \tag{7}$$
#
# lifted to $\zeta_{k+1} = \Gamma\zeta_k + \Psi(\tilde x, w)$ on the stacked state (12). The delay
# is needed because the FDI decision about a window of $\tau$ outputs is only available $\tau-1$
# samples late. The paper takes $\tau = 2$, "enough" for $\Theta^\tau_{C^i,A}$ to be invertible,
# and $K$ from a static-output-feedback design of the extended system (Bara & Boutayeb, 2005).

# %%
ranks = {tau: [int(np.linalg.matrix_rank(lifted.theta(C, ex.A, tau))) for C in ex.C]
         for tau in (1, 2)}
print("rank of Theta^tau_{C^i,A}: tau = 1:", ranks[1], "  tau = 2:", ranks[2])
try:
    lifted.require_invertible_theta(ex.C[0], ex.A, 1)
except lifted.ThetaNotInvertible as err:
    print("tau = 1 refused:", err)
else:
    raise AssertionError("tau = 1 was accepted: Theta^1 is 1 x 2 and cannot be inverted")
rho_paper = lifted.delayed_loop_spectral_radius(ex.A, ex.B, ex.K, ex.TAU)
print(f"spectral radius of Gamma with the paper's K: {rho_paper:.4f}")
shape_1 = "×".join(map(str, lifted.theta(ex.C[0], ex.A, 1).shape))
claims.add("τ = 2 makes Θ^τ_{C^i,A} invertible", "Sec. 4", "yes",
           f"rank {ranks[2]} for the three sensors (τ = 1: Θ is {shape_1})", "holds",
           evidence=ranks[2] == [2, 2, 2] and ranks[1] == [1, 1, 1])
Gamma_paper = lifted.delayed_loop_matrices(ex.A, ex.B, ex.K, ex.E, ex.TAU)[0]
schur_K = prove_schur_stable(Gamma_paper)   # exact Schur-Cohn on Γ's characteristic polynomial
claims.add("K of eq. (32) stabilises the delayed loop (7)", "eq. 32", "yes",
           f"spectral radius of Γ = {rho_paper:.3f}", "holds",
           evidence=rho_paper < 1 and schur_K.proved, proved=schur_K)

# %% [markdown]
# **Re-designing $K$ by an LMI.** With $\zeta = (z_k, z_{k-1})$ the loop is
# $\zeta^+ = (A_e + B_eKC_e)\zeta$ with $C_e = [0\;\,-I]$: a static output feedback. Its standard
# convex sufficient condition (a slack matrix $G = \operatorname{diag}(G_1, G_2)$ with
# $C_eG = MC_e$, $K = NG_2^{-1}$) is an LMI, solved with cvxpy and Clarabel. For this plant it
# has **no solution at ρ = 0.95**, hence none for any smaller ρ (the LMI's first block grows
# with ρ, so feasibility is monotone in ρ): it certifies no gain with a margin, because the
# structure it imposes is too conservative for a double integrator fed back through a delay.
# The open loop's own radius is exactly 1, so ρ = 1 is the
# boundary of the LMI's feasible set, where the answer depends on rounding (on one of the
# book's machines Clarabel returned a non-optimal status there, on another it failed
# numerically, and SCS returns inaccurate "solutions"): the claim is made at ρ = 0.95, away
# from it. The non-convex problem itself is easy in four variables: minimising the spectral
# radius over $K$ directly (Nelder–Mead from the paper's gain) finds a much faster loop.

# %%
rho_lmi = 0.95  # the decay rate asked of the LMI, away from its boundary rho = 1
try:
    delayed_feedback.lmi_delayed_feedback(ex.A, ex.B, ex.TAU, rho=rho_lmi)
    lmi_ok = True
except delayed_feedback.InfeasibleDesign as err:
    lmi_ok = False
    print("LMI:", err)
    assert "infeasible" in str(err), "a solver failure is not a proof of infeasibility"
K_fast, rho_fast = delayed_feedback.minimise_delayed_loop_radius(
    ex.A, ex.B, ex.TAU, [ex.K, np.zeros((2, 2))])
print(f"direct minimisation: K = {np.round(K_fast, 3).tolist()}, spectral radius {rho_fast:.3f} "
      f"(paper: {rho_paper:.3f})")
claims.add("K from a static-output-feedback LMI", "Sec. 4 (Bara & Boutayeb)", "K of eq. (32)",
           f"the slack-variable SOF LMI is {'feasible' if lmi_ok else 'infeasible'} for "
           f"ρ = {rho_lmi}; direct minimisation gives ρ = {rho_fast:.3f}",
           "not reproduced; alternative given",
           evidence=not lmi_ok and rho_fast < rho_paper)

# %% [markdown]
# ## 3. Invariant sets (figs 2a and 2b)
#
# A set $\Omega$ is robust positively invariant (RPI) for $x^+ = \Gamma x + \Psi\delta$,
# $\delta\in\Delta$, when $\Gamma\Omega\oplus\Psi\Delta\subseteq\Omega$ (Definition 1). The
# smallest such set bounds everything the error can do in steady state. We compute an outer
# approximation within a certified $\varepsilon$ of it by the algorithm of Raković et al. (2005):
# $F_s = \bigoplus_{j<s}\Gamma^j\Psi\Delta$ and $\Omega = (1-\alpha)^{-1}F_s$ once
# $\Gamma^s\Psi\Delta\subseteq\alpha\Psi\Delta$. (The paper cites the homothety method of
# Raković & Fiacchini (2008) for the same purpose; `invariance.homothetic_rpi` implements that
# idea for comparison.) Because every disturbance set here is a box, every $F_s$ is a
# **zonotope** — a linear image of a cube — and the Minkowski sums are exact concatenations of
# generators. Invariance is then *checked*, not assumed: `verify_rpi` evaluates
# $h_\Omega(a) - h_{\Gamma\Omega}(a) - h_{\Psi\Delta}(a)$ on every facet normal $a$ of $\Omega$,
# in closed form.
#
# First the estimation errors (5), one set $\tilde S^i$ per sensor, and the smallest box around
# their union, which bounds the estimation error fed back by whichever estimator the switch
# picks; then the lifted tracking error (12) driven by that box and $W$, and the bound
# $S^{\tau,*}_z$ (13) on each of its delayed blocks.

# %%
design = paper_design(eps=1e-3, verify_tracking=True)
show_table(study.invariant_set_rows(design), index="set",
           fmt={"α": ".2e", "certified ε": ".2e", "RPI margin": "+.1e"})
print("S^{tau,*}_z:", design.tracking_star_method)
min_margin = min(*design.estimation_margins, design.tracking_margin)
eps_ok = all(S.eps <= 1e-3 for S in (*design.estimation, design.tracking))
assert min_margin > -1e-9 and eps_ok
figures.invariant_sets(design)
plt.show()

# %% [markdown]
# How to read the table: $s$ is the number of terms of $F_s$ the algorithm needed, $\alpha$ the
# contraction it reached, and the certified $\varepsilon$ bounds, in the infinity norm, how much
# larger $\Omega$ can be than the true minimal set. The last column is the smallest facet
# margin of the inclusion $\Gamma\Omega\oplus\Psi\Delta\subseteq\Omega$: non-negative up to
# rounding means the set is invariant. Of the two projections of the lifted set in Fig. 2b one
# contains the other (the line above the figure says which), so the convex hull
# $S^{\tau,*}_z$ of (13) is that projection itself — exact, no outer bound needed.
#
# A set computed this way must contain every error the system can actually produce. We check
# that by brute force: simulate (5) from zero with noise and disturbance at random vertices of
# their boxes — the extreme inputs — for many steps, and test membership exactly.

# %%
inside = study.vertex_driven_inside(design, rng=0, n_trajectories=2000, steps=300)
print("2000 vertex-driven trajectories x 300 steps stay inside each S~^i:", inside)
homo = study.homothety_scalings(design)
print("homothety (Raković–Fiacchini idea): smallest invariant scaling of each S~^i:",
      np.round(homo, 4))
eps_max = max(S.eps for S in (*design.estimation, design.tracking))

# %% [markdown]
# **The 4-D tracking set, proved by its construction.** $S^\tau_z$ has hundreds of generators in
# $\mathbb R^4$, millions of facet subsets: too many for the exact facet test below. Its
# disturbance $\Psi\Delta$ has rank 3, so `mrpi_outer` builds it as $F_s\oplus\Gamma^s X$ with
# $X$ invariant for the full-dimensional $\Psi\Delta\oplus rB_\infty$. That construction is
# proved instead, in exact rationals for the same $s$ and $s_x$: $\Gamma^{s_x}W'\subseteq aW'$
# with $a<1$ on the exact facets of $W'$ (seven generators) makes $X$ invariant (Raković et al.
# 2005), hence the exact set invariant and a superset of the minimal one; its accuracy is
# recomputed exactly, and every exact generator is matched with the float generator it was merged
# into, which bounds, per coordinate, how far the exact set reaches beyond the float one.
#
# What this proves about the float set is weaker than invariance, and it is what the residual
# bounds need: enlarged by that distance in each coordinate, the computed $S^\tau_z$ contains
# every tracking error the lifted system (12) can produce. Whether the float set is itself
# invariant is not decided here.

# %%
tail_v = prove_tail_construction(design.Gamma, design.estimation_box.cartesian_product(design.W),
                                 design.Psi, design.tracking)
tail_delta, tail_eps = (float(tail_v.witness[k]) for k in ("delta", "eps_exact"))
print(tail_v)
print(f"s_x = {tail_v.witness['s_x']}, a = {float(tail_v.witness['a']):.6f}; exact ε "
      f"{tail_eps:.6e} (float {design.tracking.eps:.6e}); exact set within "
      f"{tail_delta:.1e} of the float S^τ_z per coordinate")
assert tail_v.proved and tail_delta < 1e-9
assert tail_eps <= design.tracking.eps * (1 + 1e-12)

# %% [markdown]
# **Rigorous re-check.** A float margin proves nothing by itself when it is of the size of
# rounding. `ftcbook.rigor` decides each claim again in exact rationals (every float is one):
# the inclusion $\Gamma\Omega\oplus\Psi\Delta\subseteq\Omega$ on exact facet normals, the
# certificate behind $\varepsilon$ with the exact powers of $A - L^iC^i$, and the observers'
# stability by an exact Schur–Cohn test. The sets here are computed with *outward rounding*
# (`ftcbook.sets.outward`): $\alpha$ and $\varepsilon$ are raised by bounds on every rounding
# of Algorithm 1, in the gauge of the disturbance set, so that the float set itself is
# invariant, with a margin of about $10^{-14}$ instead of $\pm10^{-17}$. To show what that
# changes, the same sets are also computed on the floats as they come and decided exactly.
# A set refuted as computed would be scaled about its centre by the first factor
# $1+10^{-12}$, $1+10^{-9}$, … above the exact smallest invariant scaling, and proved again.

# %%
proofs = [book_checks.prove_estimation_set(design, i) for i in range(3)]
rig_rows = book_checks.estimation_rows(proofs, design.estimation_margins)
refuted = [i for i, pr in enumerate(proofs) if pr.rpi.refuted]
eps_bad = [i for i, pr in enumerate(proofs) if pr.eps.refuted]
assert all(pr.inflated.proved for pr in proofs if pr.inflated is not None)
assert all(pr.eps_verdict.proved and pr.schur.proved for pr in proofs)
same = [pr.rpi.proved == (m >= 0) for pr, m in zip(proofs, design.estimation_margins,
                                                   strict=True)]
print(f"float and exact verdicts agree on {sum(same)} of 3 sets")
claims.add("RPI sets S~^i and S^τ_z (Raković–Fiacchini)", "Sec. 2.3, Fig. 2", "invariant",
           f"ε ≤ {eps_max:.1e} certified, invariance margins ≥ {min_margin:.0e} (exact "
           f"support-function check), {sum(inside)} of {len(inside)} sets never left in brute "
           f"force, homothety ≤ {max(homo):.4f}", "holds",
           evidence=min_margin > -1e-9 and eps_ok and all(inside)
           and all(g <= 1 + 1e-9 for g in homo),
           proved=f"{3 - len(refuted)} of 3 S~^i proved as computed (outward rounding)"
           + (f", all after scaling by ≤ {max(pr.gamma for pr in proofs):.12g}" if refuted
              else "") + "; their ε proved (below); the "
           f"4-D S^τ_z by its construction (invariant, ε {tail_eps:.3e}), the float set "
           f"within {tail_delta:.0e} of it")
above = {i: proofs[i].eps_excess(design.estimation[i].eps) for i in eps_bad}
print("refuted as computed:", [f"S~^{i + 1}" for i in refuted], "; printed ε refuted:",
      {f"S~^{i + 1}": f"exact ε above it by {r:.1e} (relative)" for i, r in above.items()})

# %% [markdown]
# What the outward rounding buys: the same three sets built by Algorithm 1 on the floats as they
# come (same $s$, $\alpha$ short by a few $10^{-12}$), their float margins, and the exact verdict
# on each, beside the exact margin of the set the chapter uses. The plain sets are built twice,
# by the two searches of `mrpi_outer`: the numpy reference, which forms the blocks $A^iG$ by
# doubling, and the compiled one, which forms them one product after another. The two differ
# only in the last bits of the blocks.

# %%
plain = {r: book_checks.plain_float_sets(design, 1e-3, route=r) for r in ("numpy", "compiled")}
show_table([[f"S~^{i + 1}", *(x for r in plain for x in (plain[r][i][0], plain[r][i][1].status)),
             proofs[i].rpi.bounds[0], proofs[i].rpi.status] for i in range(3)],
           ["set", "numpy: float margin", "numpy: exact", "compiled: float margin",
            "compiled: exact", "outward, exact margin", "outward, exact"],
           fmt={"numpy: float margin": "+.1e", "compiled: float margin": "+.1e",
                "outward, exact margin": "+.1e"})
plain_refuted = {r: sum(v.refuted for _, v in plain[r]) for r in plain}
print("verdicts of the two plain searches differ on:", [f"S~^{i + 1}" for i in range(3)
      if plain["numpy"][i][1].status != plain["compiled"][i][1].status] or "none")
assert not refuted and all(pr.rpi.bounds[0] > 1e-15 for pr in proofs)

# %% [markdown]
# On the plain floats the margins are $\pm10^{-17}$ and their sign decides nothing: a negative
# float margin can be proved exactly and a refuted set can look invariant (the table: the plain
# sets' float and exact verdicts disagree where the margin is pure rounding). Whether a plain set
# survives is luck of rounding: where the two searches' verdicts differ (printed above the
# table), one construction, its products taken in another order, is both refuted and proved.
# Outward rounding
# removes the question at its source, at a price of a few $10^{-12}$ on $\alpha$: every
# $\tilde S^i$ is proved invariant as computed, with an exact margin above $10^{-15}$, so no
# set needs inflating and the separation proofs of Sec. 4 use the sets as they are ($\gamma=1$).
#
# Where the printed $\varepsilon$ is refuted, the exact bound exceeds it in
# the last digits, and the rounded-up value is the one proved. The chapter's target rows:

# %%
worst = min(proofs, key=lambda pr: pr.rpi.bounds[0]).rpi
claims.target("rigorous re-check: every S~^i RPI (exact rationals)", "issue 19",
              f"{3 - len(refuted)} of 3 proved as computed (outward rounding; on plain floats "
              f"{plain_refuted['numpy']} of 3 refuted by the numpy search, "
              f"{plain_refuted['compiled']} by the compiled one); worst margin "
              f"{worst.bounds[0]:+.2e} "
              f"({worst.status})", "met after inflation" if refuted else "met",
              evidence=all(pr.rpi.proved or pr.inflated.proved for pr in proofs))
claims.target("rigorous re-check: certified ε of each S~^i", "issue 19",
              f"printed ε proved for {3 - len(eps_bad)} of 3; proved instead: "
              f"{[f'{proofs[i].eps_proved:.16g}' for i in eps_bad]}",
              "met with the proved ε" if eps_bad else "met",
              evidence=all(pr.eps_verdict.proved and pr.eps_proved <= 1e-3 for pr in proofs))
claims.target("rigorous re-check: observers Schur stable", "issue 19",
              f"ρ(A − L^i C^i) < 1 proved exactly, smallest 1 − ρ ≥ "
              f"{min(pr.schur.bounds[0] for pr in proofs):.4f}", "met",
              evidence=all(pr.schur.proved for pr in proofs))

# %% [markdown]
# **The scale of Figs. 2a and 2b.** Every bounded invariant set of a stable system contains the
# minimal one, so the finite sum $F_s$ of the algorithm bounds from below how narrow *any*
# invariant set can be (`figure_scale.support_lower_bound`). That makes the figures' axes
# testable. Fig. 2a is drawn on $\pm 0.5$, yet $\tilde S^2$ reaches about $\pm 0.92$ in
# $\tilde x_1$, and no invariant set of sensor 2's error is narrower; nor does another gain help:
# over a grid of pole pairs in $[0.9, 0.95]$ (repeated poles included) the narrowest is a double
# pole at $0.9$, still about $\pm 0.6$. Fig. 2b's axes, on the other hand, are much wider than
# our projections of $S^\tau_z$, which lie within $\varepsilon$ of the smallest possible: only a
# looser outer set fills them, which contradicts nothing.

# %%
ax2a, ax2b = figure_scale.PRINTED_AXES["2a"], figure_scale.PRINTED_AXES["2b"]
sc = figure_scale.fig2_scales(design, sensor=1)
claims.add("Fig. 2a: the S~^i and their box within the axes", "Fig. 2a", f"axes ±{ax2a[0][1]}",
           f"S~² reaches ±{sc['halfwidth']:.2f} in x~₁; every invariant set of sensor 2's error "
           f"at least ±{sc['lower']:.2f}; any gain with poles in [0.9, 0.95] at least "
           f"±{sc['best']:.2f} (poles {np.round(sc['best_poles'], 3).tolist()}, grid)",
           "does not hold: S~² cannot fit the axes",
           evidence=min(sc["lower"], sc["best"]) > ax2a[0][1] >= -ax2a[0][0])
proj, lb_z = sc["projections"], sc["projection_lower"]
claims.add("Fig. 2b: projections of S^τ_z at the scale of the axes", "Fig. 2b",
           f"z₁ in {list(ax2b[0])}, z₂ in {list(ax2b[1])}",
           f"ours ±{proj[0]:.2f} × ±{proj[1]:.2f}; no invariant set narrower than "
           f"±{lb_z[0]:.2f} × ±{lb_z[1]:.2f}", "smaller than drawn: only looser sets fill the axes",
           evidence=proj[0] < ax2b[0][1] and proj[1] < ax2b[1][1]
           and np.all(proj - lb_z <= design.tracking.eps + 1e-9))

# %% [markdown]
# How to read the two rows. For $\tilde x^+ = F\tilde x + G\delta$ with $\delta$ in a box of
# half-widths $\bar\delta$, the bound in the direction $a$ is
#
# $$ h_{F_s}(a) = \sum_{j<s} \big|a^\top F^j G\big|\,\bar\delta \;\le\; h_\Omega(a)
#   \quad\text{for every bounded RPI set } \Omega, $$
#
# and our sets exceed it by less than their certified $\varepsilon$: they are as small as
# invariant sets get. Two ways out remain for Fig. 2a, both outside the printed data. Either
# the gains were others — but no gain placing the poles in the stated range is narrow enough —
# or the bounds were smaller: the width grows linearly with the bounds on $\eta$ and $w$
# together, so with the printed gains $\tilde S^2$ fits $\pm 0.5$ only for bounds of about
# $0.055$ instead of $0.1$.

# %% [markdown]
# ## 4. Residuals, their sets and the FDI obstacles
#
# The residual of sensor $i$ compares the last $\tau$ outputs with what the reference predicts,
#
# $$ r^i_k = y^i_{[k-\tau+1,k]} - \Theta^\tau_{C^i,A}\bar x_{k-\tau}
#   - \Phi^\tau_{C^i,A,B}\bar u_{[k-\tau,k-1]} \in \mathbb R^{p\tau}. \tag{9}$$
#
# Lemma 2 writes it in the healthy case through the tracking and estimation errors, the
# disturbance and the noise (10), and under a total loss of the sensor (8), $y^i = \eta^{i,F}$,
# as the noise minus the reference prediction (11). Bounding every term by its set gives the
# healthy residual set — time invariant — and the faulty one, which moves with the reference:
#
# $$ R^{i,H} = V^{i,[\tau]} \oplus \Theta S^{\tau,*}_z \oplus \Phi_{C^i,A,BK}\tilde S^{i,[\tau]}
#   \oplus \Phi_{C^i,A,BK}(-S^{\tau,*}_z)^{[\tau]} \oplus \Phi_{C^i,A,E}W^{[\tau]}, \tag{14}$$
# $$ R^{i,F}_k = V^{i,F,[\tau]} \oplus \{-\Theta\bar x_{k-\tau} - \Phi\bar u_{[k-\tau,k-1]}\}.
# \tag{15}$$
#
# When the two never meet (16), $r^i_k\notin R^{i,H}$ is an unambiguous fault signal.
# Equivalently (17): the reference prediction must stay out of the **obstacle**
# $-V^{i,F,[\tau]}\oplus R^{i,H}$.
#
# **Two corrections, tested on the loop.** Two choices of ours depart from the printed text
# (both documented in `ftcbook.fdi.design`). The disturbance window of (10) has $\tau$ samples,
# $w_{[k-\tau,k-1]}$, as the proof of Lemma 2 gives; the printed $w_{[k-\tau+1,k-1]}$ has one
# too few for $\Phi^\tau_{C^i,A,E}$. And the estimation error in (10) and (14) is that of the
# estimator the switch feeds back, $\tilde x^{i_t}$, which need not be sensor $i$'s: (14) bounds
# it by the box around all $\tilde S^j$ instead of $\tilde S^i$. Both are checked on closed-loop
# runs whose noise is kept (`residual_terms.lemma2_gap`): each healthy residual is rebuilt from
# the terms of (10), under each reading, and compared with the residual the loop produced.

# %%
xb_c, ub_c = circle_reference(ex.A, ex.B, 25.0, 200, 300)
n_c = 20  # runs; sensor 1 is lost at 100-160, so the switch feeds back another estimator
gap = lemma2_readings(design, xb_c, ub_c, [(0, 100, 160)], n_trials=n_c, seed=11)
n_w = design.phi_E[0].shape[1] // ex.E.shape[1]
print("largest |r - (10)|:", {f"{win} window, {est} estimator": f"{g:.1e}"
                              for (win, est), g in gap.items()})
claims.add("Lemma 2, (10): disturbance window w_[k−τ+1,k−1]", "Lemma 2", "τ − 1 samples",
           f"Φ^τ_{{C,A,E}} takes {n_w}; with w_[k−τ,k−1] (10) rebuilds every healthy residual of "
           f"{n_c} runs to {gap['proof', 'switched']:.0e}; the printed window misses by up to "
           f"{gap['printed', 'switched']:.4f}", "does not hold as printed; the proof's window",
           evidence=gap["proof", "switched"] < 1e-10 and gap["printed", "switched"] > 1e-3
           and n_w == ex.TAU)

# %% [markdown]
# The three numbers printed are the largest differences between the residual the loop produced
# and the right-hand side of (10) rebuilt from the recorded $z$, $\hat x^j$, $w$ and $\eta$,
#
# $$ r^i_k - \Big(\Theta z_{k-\tau} + \Phi_{C^i,A,BK}\big(\tilde x^{i_t}_{t-\tau+1}
#   - z_{t-\tau+1}\big)_{t=k-\tau}^{k-1} + \Phi_{C^i,A,E}\,w_{[k-\tau,k-1]}
#   + \eta^i_{[k-\tau+1,k]}\Big), $$
#
# over every sample where sensor $i$ is healthy: with the proof's window and the switched
# estimator the identity holds to rounding; with the printed window it misses by the dropped
# sample's contribution $[C^iE;\,C^iAE]\,w_{k-\tau}$ — the same for every run, because the
# disturbance sits at a vertex; with sensor $i$'s own estimator it misses by whatever separates
# the two observers' errors.
#
# For Corollary 5 the question is how much the union box changes, and whether the printed set
# would actually fail. The loop is linear once the fed-back estimator $j$ is fixed, so the
# largest residual of sensor $i$ it can produce in any direction is an exact finite sum over its
# impulse responses, reached by a vertex input (`switched_error.containment_margin`); a
# non-negative margin on every facet means every such residual lies in the set.

# %%
own = paper_design(feedback_error_set="own", verify=False)  # (14) as printed: S~^i
c5 = switched_error.corollary5_summary(design, own)
excess, growth = c5["excess"], c5["growth"]
m_own, m_box = c5["margin_printed"], c5["margin_corrected"]
print(f"R^i,H grows by {np.round(growth, 3)}; margins: printed {m_own:.3f}, box {m_box:.3f}")
claims.add("Corollary 5, (14): the fed-back error in S~^{i,[τ]}", "Corollary 5", "S~^i",
           f"the fed-back S~^j leaves S~^i by up to {excess.max():.2f}; (10) read with x~^i "
           f"misses by {gap['proof', 'own']:.2f}; the union box grows R^i,H by up to "
           f"{max(growth):.2f}; the printed sets still hold every residual of one fixed "
           f"estimator (margin ≥ {m_own:.2f})", "not justified as printed; corrected",
           evidence=excess.max() > 0 and gap["proof", "own"] > 1e-3 and min(growth) > -1e-12
           and m_box > 0 and m_own > 0)

# %% [markdown]
# The window matters at the size of the noise itself (the bound on $\eta$ is $0.1$): a
# residual on the edge of the printed healthy set could be flagged although the sensor is
# healthy. The estimator index matters far more in a run with a repair, where the observers'
# errors differ by much more than their sets. Yet for this example the printed (14) happens to
# hold every residual of a fixed estimator, because its separate bounds on $z_{k-\tau}$ and
# $z_{[k-2\tau+1,k-\tau]}$ are loose; the union box makes the proof valid, at the price of
# the growth shown. Switching between estimators at chosen instants could reach further than
# any fixed one; we do not search those sequences, so the row's verdict rests on the proof, not
# on a counter-example.
#
# Here $p\tau = 2$, so each residual set is a polygon, and since $\Theta^\tau_{C^i,A}$ is
# invertible each obstacle can also be drawn in the state plane, as the paper's Fig. 3 does.

# %%
xbar, ubar = circle_reference(ex.A, ex.B, 25.0, 200, 400)
margins = separation_margins(design, xbar, ubar)
figures.residual_sets(design, xbar, ubar, margins)
plt.show()
figures.state_plane_obstacles(design, xbar, ubar)
plt.show()
sep = np.nanmin(margins[ex.TAU:], axis=0)
print("closest approach of the circle reference (r = 25, 200 samples a turn) to each obstacle:",
      np.round(sep, 3))
xs, us = setpoint_reference(ex.A, ex.B, [0.0, 0.0], 50)
origin = float(np.nanmin(separation_margins(design, xs, us)))
claims.add("the circle reference keeps the separation (16)", "Sec. 4 / Fig. 3", "radius 25",
           f"with 200 samples a turn: margins {np.round(sep, 2).tolist()} > 0; a set-point at "
           f"the origin has margin {origin:.2f}, violating (17)", "holds for this sampling",
           evidence=np.all(sep > 0) and origin < 0,
           proved="on the 30 closest samples, with the sets as proved (below)")

# %% [markdown]
# The separation above is a floating-point margin too. We prove it in rationals for the sets as
# proved invariant, scaled by the largest inflation $\gamma$ they needed ($\gamma = 1$ here, the
# argument covers any $\gamma\ge1$): every set in (14) is centred at the origin, so scaling the
# $\tilde S^i$ by $\gamma\ge1$
# scales each term, hence each obstacle, by at most $\gamma$, and a reference point proved outside
# $\gamma$ times the obstacle stays separated. One exact proof costs about 10 ms, so we prove the
# ten samples of the circle closest to each obstacle (the others are farther by the float margins).
#
# The argument for the scaling is short. With $\gamma\ge 1$ and a convex set $X$ that contains
# the origin, $X\subseteq\gamma X$; every term of (14) is a linear image of such a set, or of a
# set driven by them through a linear recursion, so the rebuilt healthy set lies in
# $\gamma R^{i,H}$ and the rebuilt obstacle in $\gamma$ times the obstacle. Each proof picks the
# float facet the point violates most, and computes the exact gap between the point and the
# scaled zonotope in that direction: positive means separated, whatever the rounding was.

# %%
gam = max(pr.gamma for pr in proofs)
sep_v = book_checks.prove_closest_separation(design, gam, xbar, ubar, n=10)
sep_all = all_of(f"circle reference outside the obstacles scaled by {gam}", sep_v)
rig_rows.append(book_checks.verdict_row(f"(17), 30 closest samples, sets × {gam}", sep_all,
                                        float(sep.min())))
claims.target("rigorous re-check: separation (16) with the sets as proved", "issue 19",
              f"{sum(v.proved for v in sep_v)} of {len(sep_v)} closest samples proved, smallest "
              f"gap {sep_all.bounds[0]:.3f}", "met" if sep_all.proved else "not met",
              evidence=sep_all.proved == all(v.proved for v in sep_v))

# %% [markdown]
# The three panels show the condition directly: the faulty set $R^{i,F}_k$ travels with the
# reference (its centre traces the red curve) and must never touch the dashed obstacle. At the
# sampling chosen here it stays clear for every sensor; the printed margins are distances in
# residual space, a lower bound on the gap.
#
# How fast the reference moves matters: the residual prediction mixes $\bar x$ and $\bar u$, so
# the same circle run more slowly (400 samples a turn) enters the obstacles. Keeping the
# reference out of them is the governor's job (next chapter).
#
# Against Fig. 3 only the scale can be compared, since the scan keeps the axes and not the
# obstacles' outlines. The axes ($\pm 35$) are set by the circle of radius 25 and the reference
# as the governor moves it; our obstacles, mapped to the state plane by
# $(\Theta^\tau_{C^i,A})^{-1}$, are small on them. Small obstacles contradict nothing: they
# are built from the sets of Sec. 3, and looser sets would give larger ones. The row records
# the size, so that a reader with a legible copy of the figure can compare:

# %%
ax3 = figure_scale.PRINTED_AXES["3"]
obst = np.max([obstacle_in_state_plane(design, i).interval_hull()[1] for i in range(3)], axis=0)
claims.add("Fig. 3: obstacles drawn at the scale of the circle", "Fig. 3",
           f"axes x₁ in {list(ax3[0])}", f"the obstacles reach |x₁| ≤ {obst[0]:.1f}, "
           f"|x₂| ≤ {obst[1]:.1f}: {100 * obst.max() / ax3[0][1]:.0f} % of the axes",
           "small against the axes (their printed outline is not legible)",
           evidence=obst.max() < 0.25 * ax3[0][1])
#
# ## 5. The closed loop with sensor faults
#
# Each sensor is lost in turn for 60 samples (eq. 8: it outputs noise only) while the plant
# follows the circle. At every sample the three residuals are tested against their healthy sets,
# and the switch feeds back the lowest-index estimator not flagged. One thing the paper leaves
# open: **when may a repaired sensor's estimator be trusted again?** During the fault its
# observer integrated garbage, so its error is far outside $\tilde S^i$, and the sets of
# Corollary 5 no longer bound anything until it returns. We bound that error at the end of the
# fault by propagating zonotopes through the faulty observer (`fault_error_bound`), count the
# healthy samples it needs to re-enter $\tilde S^i$ (`recovery_steps`), and keep a flagged
# estimator out of the feedback for that long plus $\tau - 1$ (the *dwell*).

# %%
T_run = 900
xbar, ubar = circle_reference(ex.A, ex.B, 25.0, 200, T_run)
faults = [(0, 100, 160), (1, 400, 460), (2, 700, 760)]
recovery, dwell = study.recovery_dwell(design, xbar, faults)
print("samples each repaired observer needs to re-enter its set:", recovery, "-> dwell", dwell)
paper = study.switch_run(design, xbar, ubar, faults, dwell=0, rng=3, n_trials=200)
fixed = study.switch_run(design, xbar, ubar, faults, dwell=dwell, rng=3, n_trials=200)
runs = {"paper's switch (dwell 0)": paper, f"dwell {dwell}": fixed}
show_table(study.switch_rows(runs), index="switch", fmt=".2f")
claims.add("exact FDI: no false alarm, detection within τ", "Sec. 3, (16)", "guaranteed",
           f"200 runs: worst detection delay {max(fixed.delays)} samples, "
           f"{fixed.flags_before_fault} false flags, z in S^τ,* at "
           f"{100 * fixed.inside_star:.0f} % of samples — only with a dwell of {dwell} samples "
           "after a fault", "holds with a dwell",
           evidence=fixed.inside_star == 1.0 and fixed.flags_before_fault == 0
           and max(fixed.delays) <= ex.TAU - 1)
claims.add("switch re-admits an estimator once its residual is healthy", "Fig. 1 / Sec. 2",
           "implicit", f"with dwell 0 the tracking error leaves S^τ,* "
           f"({100 * (1 - paper.inside_star):.1f} % of samples) and healthy sensors are flagged "
           f"{paper.flags_before_fault} times", "does not hold; corrected",
           evidence=paper.inside_star < 1.0 and paper.flags_before_fault > 0)

# %% [markdown]
# The two rows differ only in the switch. With the paper's rule a repaired sensor's estimator
# returns to the feedback the moment its residual looks healthy, while its error is still far
# outside $\tilde S^i$: the tracking error then leaves $S^{\tau,*}_z$, the healthy residual sets
# stop bounding anything, and sensors that are still healthy are flagged. With the dwell none of
# this happens, and every loss is flagged at its onset. The dwell is long — several times the
# length of a fault — because it bounds the worst repaired error, not the typical one. The figure
# shows one trial: each panel is a residual's margin to its healthy set (above zero: flagged),
# and the last one which estimator the switch feeds back under each rule.

# %%
figures.residual_tests(design, fixed.sim, faults,
                       {f"dwell {dwell}": fixed.sim, "dwell 0": paper.sim}, trial=0)
plt.show()

# %% [markdown]
# ## 6. How fast are the sets? (benchmark)
#
# `make bench` times, in one run, our zonotope construction of the $\tilde S^i$ against a
# vertex-enumeration baseline of the kind a polytope library offers (pytope-style: repeated
# Minkowski sums of vertex sets, each pruned by a convex hull), given the same $s$ and $\alpha$
# so that both compute the same set — their support functions agree in 64 directions. Like the
# baseline, ours runs on the floats as they come; the outward-rounded sets the chapter uses
# cost the column beside it. Ours searches for $s$ and $\alpha$ in one compiled loop where a C
# compiler is found (the numpy search, the reference, is timed beside it). Each method is timed
# warm (a second call right after the first, as in a loop) and cold (the first call, after the
# baseline's hull computations have taken over the caches); the ratio is of warm times, the
# cold ratio beside it.

# %%
bench = read_json("data/fdi/bench_rpi.json", "bench")
rows = study.bench_rows(bench)
show_table([{k: r[k] for k in ("sensor", "ε", "s", "generators", "ours (ms)", "ours, cold (ms)",
                               "numpy route (ms)", "outward (ms)", "baseline (ms)",
                               "baseline / ours", "baseline / ours, cold")} for r in rows],
           fmt={"ε": ".0e", "ours (ms)": ".3f", "ours, cold (ms)": ".3f",
                "numpy route (ms)": ".3f", "outward (ms)": ".3f", "baseline (ms)": ".1f",
                "baseline / ours": ".0f", "baseline / ours, cold": ".0f"})
ratios = [r["baseline / ours"] for r in rows]
print(f"best of {bench['repeats']} runs on {bench['machine']['cpu_count']} cores, search route: "
      f"{bench['route']}")
met = min(ratios) >= 10
claims.target("zonotope mRPI at least 10x faster than vertex enumeration", "the book (Sec. 6)",
              f"{min(ratios):.0f}x to {max(ratios):.0f}x (measured), the same sets",
              "met" if met else "not met",
              evidence=study.bench_sets_agree(bench) and met == (min(ratios) >= 10))

# %% [markdown]
# ## 7. A fault campaign: does the guarantee hold on every draw?
#
# The pipeline `fdi_campaign` (`make pipelines`) runs tens of thousands of closed-loop trials:
# noise and disturbance at random box vertices (the extreme inputs) or inside the boxes, every
# sensor lost alone at several onsets and for several durations, pairs of sensors, on a circle
# that keeps the separation (16) at every sample — and then on a slower circle that violates it,
# and with the paper's switch without a dwell. The trials run in chunks of 500 on the book's
# campaign runner (`ftcbook.book.campaign`, on Dask: a local cluster, a scheduler named by
# `FTCBOOK_DASK_SCHEDULER`, or in process), each chunk seeded from the campaign seed and its
# index, so the counts below do not depend on how many workers computed them.

# %%
camp = read_json("data/fdi/campaign.json", "pipelines")
show_table(study.campaign_rows(camp), index="campaign")
sep_c, vio_c, nod_c = (camp[k]["counts"] for k in ("separated", "violated", "no_dwell"))
print(f"{camp['trials_total']} trials in all (seed {camp['seed']})")
assert nod_c["false_alarms"] > 0
claims.add("no false alarm and no missed detection where (16) holds", "Sec. 3", "guaranteed",
           f"{sep_c['trials']} trials: {sep_c['false_alarms']} false alarms in "
           f"{sep_c['healthy_tests']} tests, {sep_c['missed_detections']} missed in "
           f"{sep_c['faulty_tests']} faulty windows, delay ≤ {sep_c['max_delay']}", "holds",
           evidence=sep_c["false_alarms"] == 0 and sep_c["missed_detections"] == 0
           and sep_c["max_delay"] <= ex.TAU - 1 and sep_c["tracking_outside_Sstar"] == 0)
claims.add("violating (16) breaks the guarantee", "Sec. 3", "implied",
           f"{vio_c['missed_detections']} missed detections, {vio_c['missed_where_separated']} of "
           f"them where (17) holds; delays up to {vio_c['max_delay']}", "holds",
           evidence=vio_c["missed_detections"] > 0 and vio_c["missed_where_separated"] == 0)

# %% [markdown]
# Where the separation holds the campaign finds nothing: not one false alarm, not one missed
# fault, every fault flagged within $\tau - 1 = 1$ sample, and the tracking error always inside
# its set. Where the reference enters an obstacle, faults go unnoticed exactly at those samples
# — the guarantee is as sharp as the paper says. And without a dwell after a repair, the
# healthy-looking residual of a repaired sensor lets a still-wrong estimate into the feedback.
#
# ## Claims checked
#
# First the rigorous verdicts gathered above: each claim, the floating-point margin where one
# was printed, the verdict in exact arithmetic, the margin it proved and what it cost. Then the
# claims tables. The first holds the paper's claims — its equations, its figures and what its
# example implies — each with the value we computed and a verdict; the second the targets the
# book set itself here: the speed of its invariant sets and the rigorous re-checks of issue 19
# (its "proved" rows). The chapter asserts how many rows of each it
# produces, so that a row lost to a branch not taken fails it.
#
# The column *rigorous* says, for each row that states a guarantee, what the exact re-check
# decided: a status with the lower bound it proved (for a stability row, $1-\rho$ of the loop),
# or where the proof sits in the chapter when it covers several objects at once. A blank cell
# means the row states no guarantee that a proof could settle: a figure's scale, a count from a
# simulation, a reading of the scan. Only the proved rows are guarantees in the strict sense; the
# others are measurements, honest within their sampling.

# %%
show_table(rig_rows, fmt={"float margin": "+.2e", "proved margin": "+.3e", "seconds": ".3f"})
print(f"rigorous checks: {sum(r['seconds'] for r in rig_rows):.2f} s in all")
claims.expect(15, 5)
claims.show()

# %% [markdown]
# The figures' scales, in the rows above, pull two ways. Fig. 2a is too *small* for the printed
# data: no invariant set of sensor 2's estimation error fits its axes, whatever gain places the
# poles in the stated range, so the figure was drawn from other data (other gains or bounds)
# than those printed. Figs. 2b and 3 are large for our sets, which a looser outer approximation
# — the paper's homothety-based sets — would explain.
#
# ## What this chapter adds to the source
#
# - Every set as an exact zonotope with a certified $\varepsilon$ and an independent invariance
#   check, an order of magnitude or more faster than vertex enumeration (table in Sec. 6).
# - The printed gains matched to sensors and the poles that produce them recovered; the
#   static-output-feedback LMI for $K$ shown infeasible, and a faster $K$ found directly.
# - Corrections to Lemma 2 (the disturbance window) and Corollary 5 (the fed-back estimator's
#   error in the box around all $\tilde S^j$), each tested on closed-loop runs and by exact
#   worst cases; lower bounds on every invariant set that decide the figures' scales.
# - A recovery rule for the switch — a dwell computed from a zonotope bound of the repaired
#   observer's error — without which the guarantee fails after a repair.
# - A 33 000-trial campaign that tests the guarantee where it applies and shows what breaks
#   where it does not.
# - Every certificate above re-decided in exact rational arithmetic (issue 19): the invariant
#   sets, outward-rounded, hold exactly as computed (the plain float ones can fail by
#   $10^{-17}$), the $\varepsilon$ actually proved, the observers' stability, and the separation
#   (17) at the reference's closest samples, with the seconds each proof costs (the table
#   before the claims). The separation is proved at 30 samples, not at all 400: a proof
#   costs about 10 ms, and the samples left out are the farther ones.
