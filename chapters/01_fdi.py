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
from IPython.display import Markdown, display

from ftcbook.book.claims import ClaimsTable
from ftcbook.book.manifest import read_json
from ftcbook.fdi import example as ex
from ftcbook.fdi import lifted
from ftcbook.fdi import set_membership_fdi as fdi
from ftcbook.fdi.delayed_feedback import (
    InfeasibleDesign,
    lmi_delayed_feedback,
    minimise_delayed_loop_radius,
)
from ftcbook.sets.invariance import homothetic_rpi

claims = ClaimsTable("paper")  # the "claims checked" table, filled as claims are proved
claim = claims.add


def polygon(ax, Z, **style):
    """Draw a planar zonotope as a closed polygon."""
    V = Z.vertices_2d()
    V = np.vstack([V, V[:1]])
    ax.plot(V[:, 0], V[:, 1], **style)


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
matches = sorted(fdi.match_printed_gains(), key=lambda m: m.sensor)
rows = ["| sensor | printed gain $L^i$ | poles of $A - L^iC^i$ | poles that reproduce it | "
        "re-designed gain |", "|---|---|---|---|---|"]
for m in matches:
    rows.append(f"| {m.sensor + 1} | {np.round(m.gain.ravel(), 3).tolist()} | "
                f"{np.round(m.poles.real, 4).tolist()} | {m.reproducing_poles.tolist()} | "
                f"{np.round(m.redesigned_gain.ravel(), 4).tolist()} |")
display(Markdown("\n".join(rows)))
worst_out = max(m.range_violation for m in matches)
assert [m.sensor for m in matches] == [0, 1, 2]
assert all(np.allclose(np.round(m.redesigned_gain, 3), m.gain) for m in matches)
assert 0 < worst_out < 2e-3
claim("observer gains place the poles in [0.9, 0.95]", "Sec. 4", "yes",
      f"the printed (rounded) gains of sensors 1 and 3 give 0.899 and 0.951, outside by "
      f"{worst_out:.1e}; poles {{0.9, 0.95}}, {{0.94, 0.945}}, {{0.9, 0.95}} reproduce them",
      "holds up to rounding")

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
rho_paper = lifted.delayed_loop_spectral_radius(ex.A, ex.B, ex.K, ex.TAU)
print(f"spectral radius of Gamma with the paper's K: {rho_paper:.4f}")
assert ranks[2] == [2, 2, 2] and ranks[1] == [1, 1, 1] and rho_paper < 1
claim("τ = 2 makes Θ^τ_{C^i,A} invertible", "Sec. 4", "yes",
      "rank 2 for every sensor (τ = 1: Θ is 1×2)", "holds")
claim("K of eq. (32) stabilises the delayed loop (7)", "eq. 32", "yes",
      f"spectral radius of Γ = {rho_paper:.3f}", "holds")

# %% [markdown]
# **Re-designing $K$ by an LMI.** With $\zeta = (z_k, z_{k-1})$ the loop is
# $\zeta^+ = (A_e + B_eKC_e)\zeta$ with $C_e = [0\;\,-I]$: a static output feedback. Its standard
# convex sufficient condition (a slack matrix $G = \operatorname{diag}(G_1, G_2)$ with
# $C_eG = MC_e$, $K = NG_2^{-1}$) is an LMI, solved with cvxpy and Clarabel. For this plant it
# has **no solution**, even for a spectral radius of 1: the structure it imposes is too
# conservative for a double integrator fed back through a delay. The non-convex problem itself
# is easy in four variables: minimising the spectral radius over $K$ directly (Nelder–Mead from
# the paper's gain) finds a much faster loop.

# %%
try:
    lmi_delayed_feedback(ex.A, ex.B, ex.TAU, rho=1.0)
    lmi_ok = True
except InfeasibleDesign as err:
    lmi_ok = False
    print("LMI:", err)
K_fast, rho_fast = minimise_delayed_loop_radius(ex.A, ex.B, ex.TAU, [ex.K, np.zeros((2, 2))])
print(f"direct minimisation: K = {np.round(K_fast, 3).tolist()}, spectral radius {rho_fast:.3f} "
      f"(paper: {rho_paper:.3f})")
assert not lmi_ok and rho_fast < rho_paper
claim("K from a static-output-feedback LMI", "Sec. 4 (Bara & Boutayeb)", "K of eq. (32)",
      f"the slack-variable SOF LMI is infeasible; direct minimisation gives ρ = {rho_fast:.3f}",
      "not reproduced; alternative given")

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
design = fdi.paper_design(eps=1e-3, verify_tracking=True)
rows = ["| set | s | α | certified ε | generators | RPI margin |", "|---|---|---|---|---|---|"]
for i, (S, margin) in enumerate(zip(design.estimation, design.estimation_margins, strict=True)):
    rows.append(f"| $\\tilde S^{i + 1}$ | {S.s} | {S.alpha:.2e} | {S.eps:.2e} | "
                f"{S.Omega.n_generators} | {margin:+.1e} |")
T = design.tracking
rows.append(f"| $S^\\tau_z$ (4-D) | {T.s} | {T.alpha:.2e} | {T.eps:.2e} | "
            f"{T.Omega.n_generators} | {design.tracking_margin:+.1e} |")
display(Markdown("\n".join(rows)))
print("S^{tau,*}_z:", design.tracking_star_method)
assert all(m > -1e-9 for m in design.estimation_margins) and design.tracking_margin > -1e-9
assert all(S.eps <= 1e-3 for S in design.estimation) and T.eps <= 1e-3

fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
for i, S in enumerate(design.estimation):
    polygon(a1, S.Omega, color=f"C{i}", label=f"$\\tilde S^{i + 1}$")
polygon(a1, design.estimation_box, color="red", ls="--", label="box around the union")
a1.set(title="Fig. 2a: estimation-error sets", xlabel="$\\tilde x_1$", ylabel="$\\tilde x_2$")
a1.legend()
for j, P in enumerate(design.tracking_projections):
    polygon(a2, P, color=f"C{j}", label=f"projection on $z_{{k-{j}}}$")
polygon(a2, design.tracking_star, color="red", ls="--", label="$S^{\\tau,*}_z$")
a2.set(title="Fig. 2b: projections of $S^\\tau_z$ and their bound", xlabel="$z_1$",
       ylabel="$z_2$")
a2.legend()
plt.tight_layout()
plt.show()

# %% [markdown]
# A set computed this way must contain every error the system can actually produce. We check
# that by brute force: simulate (5) from zero with noise and disturbance at random vertices of
# their boxes — the extreme inputs — for many steps, and test membership exactly.

# %%
rng = np.random.default_rng(0)
worst = []
for i, S in enumerate(design.estimation):
    F = ex.A - design.L[i] @ ex.C[i]
    x = np.zeros((2000, 2))
    inside = True
    for _ in range(300):
        eta = rng.choice([-0.1, 0.1], size=(2000, 1))
        w = rng.choice([-0.1, 0.1], size=(2000, 1))
        x = x @ F.T - eta @ design.L[i].T + w @ ex.E.T
        inside &= bool(S.Omega.contains(x, tol=1e-9).all())
    worst.append(inside)
print("2000 vertex-driven trajectories x 300 steps stay inside each S~^i:", worst)
assert all(worst)
homo = [homothetic_rpi(ex.A - design.L[i] @ ex.C[i],
                       (-design.L[i] @ design.V[i]) + (ex.E @ design.W),
                       design.estimation[i].Omega)[0] for i in range(3)]
print("homothety (Raković–Fiacchini idea): smallest invariant scaling of each S~^i:",
      np.round(homo, 4))
assert all(g <= 1 + 1e-9 for g in homo)
min_margin = min(*design.estimation_margins, design.tracking_margin)
claim("RPI sets S~^i and S^τ_z (Raković–Fiacchini)", "Sec. 2.3, Fig. 2", "invariant",
      f"ε ≤ 1e-3 certified, invariance margins ≥ {min_margin:.0e} (exact support-function "
      "check)", "holds")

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
# $-V^{i,F,[\tau]}\oplus R^{i,H}$. Two choices of ours, both documented in
# `set_membership_fdi`: the estimation-error term of (14) uses the box around all $\tilde S^j$
# (the switch may feed back any healthy estimator, not only the $i$-th as printed), and the
# disturbance window of (10) has $\tau$ samples, $w_{[k-\tau,k-1]}$ (the printed
# $w_{[k-\tau+1,k-1]}$ has one too few for $\Phi^\tau_{C^i,A,E}$; the proof of Lemma 2
# gives $\tau$).
#
# Here $p\tau = 2$, so each residual set is a polygon, and since $\Theta^\tau_{C^i,A}$ is
# invertible each obstacle can also be drawn in the state plane, as the paper's Fig. 3 does.

# %%
xbar, ubar = fdi.circle_reference(ex.A, ex.B, 25.0, 200, 400)
margins = fdi.separation_margins(design, xbar, ubar)
fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
for i, ax in enumerate(axes):
    polygon(ax, design.healthy[i], color="C0", label="$R^{i,H}$")
    polygon(ax, design.obstacles[i], color="k", ls="--", label="obstacle (17)")
    k_close = ex.TAU + int(np.nanargmin(margins[ex.TAU:, i]))   # closest approach
    centres = -np.array([fdi.reference_output(design, i, xbar[k - ex.TAU], ubar[k - ex.TAU:k])
                         for k in range(ex.TAU, 401)])
    ax.plot(centres[:, 0], centres[:, 1], color="C3", lw=0.6, alpha=0.5,
            label="centre of $R^{i,F}_k$ over k")
    RF = fdi.faulty_residual_set(design, i, xbar[k_close - ex.TAU], ubar[k_close - ex.TAU:k_close])
    polygon(ax, RF, color="C3", label=f"$R^{{i,F}}_k$ at its closest, k = {k_close}")
    lo, hi = design.obstacles[i].interval_hull()
    ax.set(xlim=(2 * lo[0], 2 * hi[0]), ylim=(2 * lo[1], 2 * hi[1]),
           title=f"sensor {i + 1}: residual space", xlabel="$r_{k-1}$", ylabel="$r_k$")
    ax.legend(fontsize=7, loc="upper left")
plt.tight_layout()
plt.show()

fig, ax = plt.subplots(figsize=(6.5, 6.5))
for i in range(3):
    polygon(ax, fdi.obstacle_in_state_plane(design, i), color=f"C{i}", label=f"obstacle {i + 1}")
    pts = np.array([fdi.state_plane_point(design, i, xbar[k - 2], ubar[k - 2:k])
                    for k in range(2, 401)])
    ax.plot(pts[:, 0], pts[:, 1], color=f"C{i}", lw=0.6, ls=":",
            label=f"reference seen by sensor {i + 1}")
ax.plot(xbar[:, 0], xbar[:, 1], "k-", lw=1, label="reference states")
ax.set(title="cf. Fig. 3: obstacles mapped by $(\\Theta^\\tau_{C^i,A})^{-1}$",
       xlabel="$x_1$", ylabel="$x_2$")
ax.set_aspect("equal")
ax.legend(fontsize=7)
plt.show()
sep = np.nanmin(margins[ex.TAU:], axis=0)
print("closest approach of the circle reference (r = 25, 200 samples a turn) to each obstacle:",
      np.round(sep, 3))
assert np.all(sep > 0)
xs, us = fdi.setpoint_reference(ex.A, ex.B, [0.0, 0.0], 50)
assert not fdi.separation_holds(design, xs, us)
claim("the circle reference keeps the separation (16)", "Sec. 4 / Fig. 3", "radius 25",
      f"with 200 samples a turn: margins {np.round(sep, 2).tolist()} > 0; a set-point at the "
      "origin violates (17)", "holds for this sampling")

# %% [markdown]
# How fast the reference moves matters: the residual prediction mixes $\bar x$ and $\bar u$, so
# the same circle run more slowly (400 samples a turn) enters the obstacles. Keeping the
# reference out of them is the governor's job (next chapter).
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
xbar, ubar = fdi.circle_reference(ex.A, ex.B, 25.0, 200, T_run)
faults = [(0, 100, 160), (1, 400, 460), (2, 700, 760)]
recovery = [fdi.recovery_steps(design, i, fdi.fault_error_bound(design, i, xbar[on:end]))
            for i, on, end in faults]
dwell = max(recovery) + ex.TAU - 1
print("samples each repaired observer needs to re-enter its set:", recovery, "-> dwell", dwell)
star = fdi.Membership.of(design.tracking_star)
results = {}
for name, dw in (("paper's switch (dwell 0)", 0), (f"dwell {dwell}", dwell)):
    sim = fdi.simulate_fdi(design, xbar, ubar, faults=faults, rng=3, n_trials=200, dwell=dw)
    z = sim.x - xbar[None]
    inside = star.contains(z.reshape(-1, 2)).reshape(z.shape[:2]).mean()
    healthy_flags = sum(int(sim.flagged[:, ex.TAU:on, i].sum()) for i, on, _ in faults)
    delays = [int(max(np.argmax(sim.flagged[b, on:, i]) for b in range(200)))
              for i, on, _ in faults]
    results[name] = (sim, inside, healthy_flags, delays, float(np.abs(z).max()))
rows = ["| switch | z in $S^{\\tau,*}_z$ | flags on sensors before their fault | worst detection "
        "delay | max abs z |", "|---|---|---|---|---|"]
for name, (_, inside, hf, dl, zmax) in results.items():
    rows.append(f"| {name} | {100 * inside:.2f} % of samples | {hf} | {max(dl)} samples | "
                f"{zmax:.2f} |")
display(Markdown("\n".join(rows)))
sim_paper, sim_dwell = (results[k][0] for k in results)
assert results[f"dwell {dwell}"][1] == 1.0 and results[f"dwell {dwell}"][2] == 0
assert max(results[f"dwell {dwell}"][3]) <= ex.TAU - 1
assert results["paper's switch (dwell 0)"][1] < 1.0 and results["paper's switch (dwell 0)"][2] > 0
claim("exact FDI: no false alarm, detection within τ", "Sec. 3, (16)", "guaranteed",
      f"200 runs: detection at the onset sample, 0 false flags, z always in S^τ,* — only with "
      f"a dwell of {dwell} samples after a fault", "holds with a dwell")
_, inside0, flags0, _, _ = results["paper's switch (dwell 0)"]
claim("switch re-admits an estimator once its residual is healthy", "Fig. 1 / Sec. 2",
      "implicit", f"with dwell 0 the tracking error leaves S^τ,* ({100 * (1 - inside0):.1f} % "
      f"of samples) and healthy sensors are flagged {flags0} times", "does not hold; corrected")

# %%
b = 0
fig, axes = plt.subplots(4, 1, figsize=(12, 9), sharex=True)
t = np.arange(T_run)
for i in range(3):
    margin = design.healthy_test[i].margin(sim_dwell.residual[b, ex.TAU:, i])
    axes[i].plot(t[ex.TAU:], margin, lw=0.8)
    axes[i].axhline(0, color="k", lw=0.6)
    for j, on, end in faults:
        if j == i:
            axes[i].axvspan(on, end, color="red", alpha=0.15, label="sensor lost")
    axes[i].set_ylabel(f"sensor {i + 1}\nmargin to $R^{{{i + 1},H}}$")
    axes[i].legend(loc="upper right", fontsize=7)
axes[3].step(t, sim_dwell.selected[b] + 1, where="post", label=f"dwell {dwell}")
axes[3].step(t, sim_paper.selected[b] + 1, where="post", alpha=0.6, label="dwell 0")
axes[3].set(ylabel="estimator fed back", xlabel="sample k", yticks=[1, 2, 3])
axes[3].legend(fontsize=7)
fig.suptitle("Residual tests (positive: outside the healthy set, i.e. fault) and the switch")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 6. How fast are the sets? (benchmark)
#
# `make bench` times, in one run, our zonotope construction of the $\tilde S^i$ against a
# vertex-enumeration baseline of the kind a polytope library offers (pytope-style: repeated
# Minkowski sums of vertex sets, each pruned by a convex hull), given the same $s$ and $\alpha$
# so that both compute the same set — their support functions agree in 64 directions.

# %%
bench = read_json("data/fdi/bench_rpi.json", "bench")
rows = ["| sensor | ε | s | generators | vertices | ours | baseline | baseline / ours |",
        "|---|---|---|---|---|---|---|---|"]
ratios = []
for sensor, entry in bench["sensors"].items():
    for eps, r in entry["results"].items():
        ratios.append(r["ratio_baseline_over_ours"])
        rows.append(f"| {sensor} | {float(eps):.0e} | {r['s']} | {r['generators']} | "
                    f"{r['vertices_baseline']} | {1e3 * r['seconds_ours']:.2f} ms | "
                    f"{1e3 * r['seconds_baseline']:.1f} ms | {r['ratio_baseline_over_ours']:.0f} |")
        assert r["support_rel_diff"] < 1e-9 and r["rpi_margin"] > -1e-9
display(Markdown("\n".join(rows)))
print(f"best of {bench['repeats']} runs on {bench['machine']['cpu_count']} cores")
claim("zonotope mRPI at least 10x faster than vertex enumeration", "our target", "—",
      f"{min(ratios):.0f}x to {max(ratios):.0f}x (measured)",
      "met" if min(ratios) >= 10 else "not met")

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
order = [("separated", "reference keeps (16), dwell"), ("violated", "reference violates (16)"),
         ("no_dwell", "reference keeps (16), no dwell"), ("recovery", "repair, then trust again")]
rows = ["| campaign | trials | healthy tests | false alarms | faulty windows | missed | worst "
        "delay | z outside $S^{\\tau,*}_z$ |", "|---|---|---|---|---|---|---|---|"]
for key, label in order:
    c = camp[key]["counts"]
    rows.append(f"| {label} | {c['trials']} | {c['healthy_tests']} | {c['false_alarms']} | "
                f"{c['faulty_tests']} | {c['missed_detections']} | {c['max_delay']} | "
                f"{c['tracking_outside_Sstar']} |")
display(Markdown("\n".join(rows)))
sep_c, vio_c, nod_c = (camp[k]["counts"] for k in ("separated", "violated", "no_dwell"))
print(f"{camp['trials_total']} trials in all (seed {camp['seed']})")
assert sep_c["false_alarms"] == 0 and sep_c["missed_detections"] == 0
assert sep_c["max_delay"] <= ex.TAU - 1 and sep_c["tracking_outside_Sstar"] == 0
assert vio_c["missed_detections"] > 0 and vio_c["missed_where_separated"] == 0
assert nod_c["false_alarms"] > 0
claim("no false alarm and no missed detection where (16) holds", "Sec. 3", "guaranteed",
      f"{sep_c['trials']} trials: 0 false alarms in {sep_c['healthy_tests']} tests, 0 missed in "
      f"{sep_c['faulty_tests']} faulty windows, delay ≤ {sep_c['max_delay']}", "holds")
claim("violating (16) breaks the guarantee", "Sec. 3", "implied",
      f"{vio_c['missed_detections']} missed detections, all at samples where (17) fails; "
      f"delays up to {vio_c['max_delay']}", "holds")

# %% [markdown]
# Where the separation holds the campaign finds nothing: not one false alarm, not one missed
# fault, every fault flagged within $\tau - 1 = 1$ sample, and the tracking error always inside
# its set. Where the reference enters an obstacle, faults go unnoticed exactly at those samples
# — the guarantee is as sharp as the paper says. And without a dwell after a repair, the
# healthy-looking residual of a repaired sensor lets a still-wrong estimate into the feedback.
#
# ## Claims checked

# %%
display(Markdown(claims.markdown()))
assert len(claims) >= 10

# %% [markdown]
# The paper's figures are drawn at scales our sets do not reach: $\tilde S^2$ is $\pm 0.92$ wide
# in $\tilde x_1$ (beyond Fig. 2a's axes, and any gain placing the poles of sensor 2 in
# $[0.9, 0.95]$ gives at least $0.77$), while the projections of $S^\tau_z$ and the state-plane
# obstacles are much smaller than Figs. 2b and 3 suggest. We cannot reconcile the figures with
# the printed data; the looser homothety-based sets the paper used are a plausible cause.
#
# ## What this chapter adds to the source
#
# - Every set as an exact zonotope with a certified $\varepsilon$ and an independent invariance
#   check, an order of magnitude or more faster than vertex enumeration (table in Sec. 6).
# - The printed gains matched to sensors and the poles that produce them recovered; the
#   static-output-feedback LMI for $K$ shown infeasible, and a faster $K$ found directly.
# - Two corrections to Corollary 5 (the switched estimation-error term, the disturbance window).
# - A recovery rule for the switch — a dwell computed from a zonotope bound of the repaired
#   observer's error — without which the guarantee fails after a repair.
# - A 33 000-trial campaign that tests the guarantee where it applies and shows what breaks
#   where it does not.
