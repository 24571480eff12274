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
# # Fault-matrix fault-tolerant control with a fixed-time terminal sliding mode
#
# > Terminal sliding mode, fault-matrix and disturbance observers: checked, certified by SDP.
#
# **Source.** X. Yan, *Modelling and Control of Advanced Mechatronic System*, PhD thesis,
# University of Manchester, 2017, chapter 4 (pp. 60–77). Equation and figure numbers are the
# thesis's.
#
# An actuator fault is modelled as a *fault matrix* $\Theta$ multiplying the input: the healthy
# actuator has $\Theta = I$, a degraded one some other constant diagonal matrix. The plant (4.1)
# is $\dot x = Ax + F(x) + Eg\Theta u + E\Delta_d$ with $x=(x_1, x_2)$ positions and velocities and
# a disturbance $\Delta_d = D\zeta$ from an exosystem $\dot\zeta = A_o\zeta$ (4.2). The design has
# three layers: a fixed-time terminal sliding mode (TSM) for the healthy plant, a disturbance
# observer, and an adaptive observer that estimates $\Theta$ so that the input can be divided by
# the estimate, $u = \hat\Theta^{-1}u^*$. We build each layer as a tested library piece, reproduce
# the example of Sec. 4.5, and ask of each printed number whether it holds.

# %%
import numpy as np

from ftcbook.book.claims import ClaimsTable
from ftcbook.book.tables import show_table
from ftcbook.smc import figures, study
from ftcbook.smc import lyapunov_sdp as sdp
from ftcbook.smc.fault_matrix import ThesisExample

claims = ClaimsTable("thesis")
ex = ThesisExample()
tsm = ex.tsm

# %% [markdown]
# ## 1. The fixed-time terminal sliding mode (Sec. 4.2)
#
# Per axis, with $e_1 = x_1 - x_d$ and $e_2 = \dot e_1$, the manifold (4.5) is
# $s = e_1 + \alpha_1 e_1^{\gamma_1} + \alpha_2 e_2^{\gamma_2}$ with $\gamma_1 > 2$ and
# $1 < \gamma_2 < 2$ ratios of odd integers. Such powers of negative numbers are the real ones,
# $\operatorname{sign}(e)|e|^\gamma$ (`ftcbook.control.signed_power`); their derivatives
# $\gamma|e|^{\gamma-1}$ have even numerators and are never negative. Setting $\dot s = 0$ gives
# the equivalent control (4.7); the reaching term (4.8) adds $-(\beta_1 s^{\xi_1}+\beta_2
# s^{\xi_2})$, $0<\xi_1<1<\xi_2$, divided by $\alpha_2\gamma_2|e_2|^{\gamma_2-1}$, which
# vanishes at $e_2=0$. The guard (4.9) multiplies that term by
# $\mu = \sin(\tfrac{\pi}{2}|e_2|^{\gamma_2-1}/\tau)$ when $|e_2|^{\gamma_2-1}<\tau$: then
# $\mu/|e_2|^{\gamma_2-1} \le \pi/(2\tau)$, finite, and
# (4.12) becomes $\dot s = -\mu(\beta_1 s^{\xi_1} + \beta_2 s^{\xi_2})$.
#
# The example's manifold (4.33) is $s = e_1 + 0.2e_1^{23/11} + 10e_2^{7/5}$ and $\tau = 0.01$
# (4.35). Eq. (4.34) prints $(\beta_1,\beta_2) = (0.7, 11)$ next to $(\xi_1, \xi_2) = (13/7,
# 11/15)$ — the exponents in the wrong slots for the ranges stated under (4.8). We keep the
# printed pairs ($0.7\,s^{13/7}$ and $11\,s^{11/15}$) and relabel them, so `FixedTimeTSM` (which
# refuses $\xi_1 \ge 1$) gets $\beta_1 = 11,\ \xi_1 = 11/15,\ \beta_2 = 0.7,\ \xi_2 = 13/7$.

# %%
refusal = study.printed_gains_error(tsm)
print("(4.34) as printed is refused:", refusal)
claims.add("γ1 = 23/11 ∈ (2, ∞), γ2 = 7/5 ∈ (1, 2), odd ratios", "eq. 4.33", "in range",
           "in range (validated by odd_ratio)", "holds",
           evidence=tsm.exponents["gamma1"] > 2 and 1 < tsm.exponents["gamma2"] < 2)
claims.add("ξ1 ∈ (0,1), ξ2 > 1 with (ξ1, ξ2) = (13/7, 11/15)", "eqs. 4.8, 4.34", "(13/7, 11/15)",
           "ξ1 = 13/7 > 1 is refused; the labels are swapped", "misprint, relabelled",
           evidence=refusal is not None)

# %% [markdown]
# **Settling-time bounds.** With $V = s^2/2$ and $\mu = 1$, (4.12) is
# $\dot V = -(aV^p + bV^q)$ with $p = (\xi_1+1)/2 < 1 < q = (\xi_2+1)/2$, so Lemma 1 (Polyakov)
# bounds the time to reach $s=0$ from *any* state by $1/(a(1-p)) + 1/(b(q-1))$. On the manifold,
# $\dot e_1 = -((e_1 + \alpha_1 e_1^{\gamma_1})/\alpha_2)^{1/\gamma_2}$, and because
# $\gamma_1/\gamma_2 > 1$ the time to reach $e_1 = 0$ is bounded uniformly too — the fixed-time
# property the thesis claims but does not evaluate.

# %%
T_reach, T_slide = tsm.reaching_time_bound(), tsm.sliding_time()
print(f"Polyakov bound on the reaching phase: {T_reach:.3f} s; exact time from s0 = 1.2: "
      f"{tsm.reaching_time(1.2):.3f} s")
print(f"sliding phase: from |e1| = 1 {tsm.sliding_time(1.0):.2f} s, "
      f"from anywhere <= {T_slide:.2f} s")
assert tsm.reaching_time(1.2) < T_reach < 2.0 and np.isfinite(T_slide)

# %% [markdown]
# ## 2. The observers (Sec. 4.3)
#
# **Disturbance observer (4.13)–(4.15).** With $p(x) = Kx_2$ and $l = \partial p/\partial x =
# [0\ K]$ (4.36), $\hat\zeta = \sigma + p$ and the error obeys $\dot{\tilde\zeta} = (A_o -
# KD)\tilde\zeta + Kg(\Theta-\hat\Theta)u$ — the unknown $\Theta$ in (4.13) has to be replaced by
# its estimate, so a fault error leaks into the disturbance estimate.
#
# **Fault-matrix observer (4.16), update law (4.20).** $\dot{\hat x} = A\hat x + E(g(\hat x)
# \hat\theta u + \hat\Delta_d) + LC(x-\hat x)$ and $\dot{\hat\theta} = g(x)\,u\,C(x - \hat x)$.
# The proof (4.19) uses the error equation in which $\hat\Delta_d$ enters as an input; the printed
# $\hat e = z + Ev$ would instead add an acceleration to a velocity, so we implement the former.
# The update law printed for the example, (4.38), is $\dot{\hat\theta} = g\,u\,(2\tilde x_1 +
# 3\tilde x_2)$ (the OCR loses the tildes; with $x$ itself the law could not converge), so the
# output matrix is $C = [2\ 3] = E^\top P$.

# %%
eig_do = np.sort(np.linalg.eigvals(ex.disturbance_observer().error_matrix).real)
eig_fo = np.linalg.eigvals(ex.A - ex.L @ ex.C)
print("A_o - K D eigenvalues:", eig_do.round(4), f"(slowest time constant {-1 / eig_do[-1]:.1f} s)")
print("A - L C eigenvalues:", np.sort(eig_fo.real).round(4))
claims.add("disturbance observer converges", "eqs. 4.13–4.15, 4.36", "stated",
           f"A_o − KD Hurwitz, eigenvalues {eig_do[0]:.3f}, {eig_do[1]:.4f}", "holds, slowly",
           evidence=eig_do.max() < 0 and eig_fo.real.max() < 0)

# %% [markdown]
# ## 3. Assumption 1 and the inequality (4.22), checked
#
# The thesis prints $P = \begin{bmatrix}1&2\\2&3\end{bmatrix}$, $L = [2\ 0.3]^\top$ (4.37) and says
# that $PLC - PA - \tfrac12PP - 2I - \tfrac12PEE^\top P$ has eigenvalues $-3.3133$ and $-0.2867$.

# %%
P_thesis = np.array([[1.0, 2.0], [2.0, 3.0]])
c_thesis = 2.0   # the printed "2I" = (δf² + δu²δg²)/2
M = sdp.observer_matrix(P_thesis, ex.L, ex.A, ex.E, ex.C, c_thesis)
eig_M, eig_P = np.sort(np.linalg.eigvals(M).real), np.linalg.eigvalsh(P_thesis)
residual = sdp.verify(P_thesis, ex.E, ex.C)["residual_PE_C"]
print("eig M =", eig_M.round(4), " eig P =", eig_P.round(4), f" |PE - C^T| = {residual}")
claims.add("eigenvalues of the (4.22) matrix", "p. 73", "−3.3133, −0.2867",
           f"{eig_M[0]:.4f}, {eig_M[1]:.4f} (with C = [2 3], A as printed)", "holds (arithmetic)",
           evidence=np.allclose(eig_M, [-3.3133, -0.2867], atol=5e-5))
claims.add("P = [[1, 2], [2, 3]] is positive definite", "eqs. 4.17, 4.37", "assumed",
           f"eigenvalues {eig_P[0]:.4f}, {eig_P[1]:.4f}; det = {np.linalg.det(P_thesis):.0f}",
           "does not hold", evidence=eig_P.min() < 0)
claims.add("P E = Cᵀ", "eq. 4.17", "assumed", "holds exactly for C = [2 3] (the C of 4.38)",
           "holds", evidence=residual == 0)

# %% [markdown]
# Two further problems. First, the **sign**: (4.19) bounds $\dot V \le -\tilde e^\top M\tilde e$,
# so convergence needs the symmetric part of $M$ to be *positive* definite; the thesis asks for
# $M \prec 0$, and its matrix is negative definite — by the proof's own bound $\dot V$ may be
# positive. Second, with an indefinite $P$, $V$ of (4.18) is not a Lyapunov function at all.
#
# `lyapunov_sdp` poses both conditions as SDPs (cvxpy, Clarabel; status checked, certificate
# re-verified with numpy). With $C=[2\ 3]$, $PE = C^\top$ fixes $P$'s second column, and $P \succ 0$
# iff $p_{11} > 4/3$; its smallest eigenvalue grows towards 3 as $p_{11}\to\infty$, so the
# "best margin" program stops at its cap $P \preceq 1000I$. For (4.22), $Y = PL$ and a Schur
# complement make it an LMI; we maximise the margin $\min\operatorname{eig}\,\mathrm{sym}(M)$
# and the largest certified $c = (\delta_f^2+\delta_u^2\delta_g^2)/2$.

# %%
a1 = sdp.assumption1(ex.E, ex.C)
print(f"Assumption 1: status {a1.status}, min eig P = {a1.margin:.4f}, p11 = {a1.P[0, 0]:.1f}")
try:
    sdp.assumption1(ex.E, [[1.0, 0.0]])
except sdp.InfeasibleProgramError as err:
    print("position sensor C = [1 0]:", err)
    status_pos = err.status
assert status_pos == "infeasible"
best2 = sdp.observer_design(ex.A, ex.E, ex.C, c_thesis, require_positive=False)
best2_L = sdp.observer_design(ex.A, ex.E, ex.C, c_thesis, L=ex.L, require_positive=False)
cmax = sdp.max_certified_c(ex.A, ex.E, ex.C)
cmax_L = sdp.max_certified_c(ex.A, ex.E, ex.C, L=ex.L)
delta_g = 0.5   # |g(a) - g(b)| <= 0.5 |a - b| for g = 0.5 sin x1 + 1; δf = 0 (F is in A)
du_max = np.sqrt(2 * cmax.c) / delta_g
print(f"best margin at c = 2: {best2.margin:.4f} (designed L), {best2_L.margin:.4f} (printed L)")
print(f"largest certified c: {cmax.c:.4f} with L = {cmax.L.ravel().round(3)}, P = "
      f"{cmax.P.round(3).tolist()}; {cmax_L.c:.4f} with the printed L")
print(f"=> certified for δu δg <= {np.sqrt(2 * cmax.c):.3f}, i.e. |Θu| <= {du_max:.2f}")
for cert in (a1, cmax, cmax_L):   # numpy re-verification
    v = sdp.verify(cert.P, ex.E, ex.C, L=cert.L, A=ex.A, c=cert.c)
    assert v["min_eig_P"] > 0 and v["residual_PE_C"] < 1e-7
    assert cert.L is None or v["min_eig_M"] > 0

# %% [markdown]
# No $P \succ 0$ and no gain reaches a positive margin at the printed $c = 2$, whether $L$ is
# designed or the printed one. The largest level that can be certified is an order of magnitude
# smaller; with $\delta_g = 0.5$ (the Lipschitz constant of $g$) and $\delta_f = 0$ it bounds
# the fault-weighted input $|\Theta u|$ by the value printed above, and every certificate passes
# the numpy re-check.

# %%
claims.add("(4.22) can be met at the printed c = 2", "p. 73", "yes (eigenvalues < 0)",
           f"no: best min eig sym(M) = {best2.margin:.3f} over all P ≻ 0, L", "does not hold",
           evidence=best2.margin < 0 and best2_L.margin < 0)
claims.add("sign of the condition", "eq. 4.22", "M ≺ 0", "the proof needs sym(M) ≻ 0",
           "sign slip")
claims.add("range of δ bounds certified", "eq. 4.22", "c = 2", f"c ≤ {cmax.c:.4f} (|Θu| ≤ "
           f"{du_max:.2f} with δg = 0.5); {cmax_L.c:.4f} with the printed L", "much narrower",
           evidence=cmax.c < c_thesis and cmax_L.c <= cmax.c + 1e-6)

# %% [markdown]
# ## 4. The example of Sec. 4.5 reproduced
#
# Plant (4.29)–(4.30): $A = \begin{bmatrix}0&1\\1&0\end{bmatrix}$, $E = [0\ 1]^\top$,
# $g = 0.5\sin x_1 + 1$; exosystem (4.32); 80 s with the reference $1 \to 2$ and the fault
# $\Theta: 1 \to 1.2$ at 40 s. Not printed, so chosen: $x(0) = 0$, $\hat x(0) = (0.5, 0)$,
# $\hat\theta(0) = 1.5$, $\zeta(0) = (1, 0)$ (so $\Delta_d = 0.5\cos 0.1t + 0.5\sin 0.1t$),
# $\sigma(0) = 0$, and a floor of 0.05 on $|\hat\theta|$ before dividing by it (never reached
# below). The loop is integrated in continuous time by `solve_ivp` (LSODA), separately on
# $[0,40]$ and $[40,80]$ so that the steps of reference and fault are never integrated across;
# the vector field is continuous (the guard and all powers are), only Hölder at $e_2=0$, $s=0$.
#
# Four runs are integrated: the fault-tolerant loop with the printed $L$ and with the SDP's $L$
# of the largest certified $c$, and two ablations, without the disturbance observer
# ($\hat\Delta_d = 0$) and without the compensation ($u = u^*$).

# %%
runs = study.example_runs(ex, sdp_L=cmax.L)
fig = figures.figures_4_2_to_4_5(runs["FTC (printed L)"])

# %% [markdown]
# Figs. 4.2, 4.3 and 4.5 come back in shape: both reference levels are tracked, the state
# estimate settles after an initial swing, the disturbance estimate overshoots and then locks
# on. Fig. 4.4 does not: in the healthy first half the fault estimate creeps down from 1.5 and is
# still about 0.2 above the true value 1 at 40 s; it ends near 1.2 largely because the true value
# moved up to meet it. Section 5 shows why (the disturbance observer competes for the same
# signal). The numbers, with the ablations:
#
# Per run: the largest tracking error $|x_1 - r|$ late in each half, the fault-estimate error at
# the end of each half (true $\Theta$ = 1, then 1.2), the largest disturbance-estimate error in
# the last ten seconds, the largest input, and the total variation $\sum|u_{k+1}-u_k|$ of the
# input over a steady window of each half (the chattering measure of Sec. 5).

# %%
table = {name: study.run_summary(run) for name, run in runs.items()}
show_table(table, index="run")
S = table["FTC (printed L)"]
assert max(v.floored for v in runs.values()) == 0
worst = max(S["track 30–40 s"], S["track 70–80 s"])
claims.add("x1 tracks 1 then 2", "Fig. 4.2", "tracked",
           f"error ≤ {worst:.1e} m late in each half", "holds", evidence=worst < 1e-3)
claims.add("fault estimate converges to Θ in each half", "Fig. 4.4", "converges",
           f"|θ̂ − 1| = {S['|θ̂−Θ| at 40 s']:.3f} at 40 s; |θ̂ − 1.2| = "
           f"{S['|θ̂−Θ| at 80 s']:.3f} at 80 s, the truth having moved to the estimate",
           "not reproduced (first half)", evidence=S["|θ̂−Θ| at 40 s"] > 0.1)
claims.add("disturbance observed accurately", "Fig. 4.5", "accurate",
           f"max error {S['max |Δd−Δd̂| 70–80 s']:.3f} over 70–80 s", "holds",
           evidence=S["max |Δd−Δd̂| 70–80 s"] < 0.1)

# %% [markdown]
# **The SDP's design in simulation.** Replacing the printed $L$ by the SDP's $L$ (the printed
# $P$ only enters the loop through $C = E^\top P$, which the certified $P$ shares) does not make
# the run better: the fault estimate at 80 s is further off. A certificate guarantees convergence
# for bounded $|\Theta u|$, not speed, and its large second gain couples the observer more
# strongly to the disturbance-estimate error. Both runs also exceed the certified bound
# $|\Theta u| \le$ the value above during the initial kick — the guard's gain $\pi/(2\tau) =
# 157$ at $e_2=0$ makes $|u(0)|$ about 150 — so neither is covered by the theory in its
# transient; the printed design only works in practice.

# %%
sdp_run = table["FTC (SDP L)"]
print(f"|θ̂ − 1.2| at 80 s: printed L {S['|θ̂−Θ| at 80 s']:.3f}, "
      f"SDP L {sdp_run['|θ̂−Θ| at 80 s']:.3f}")
assert sdp_run["|θ̂−Θ| at 80 s"] > S["|θ̂−Θ| at 80 s"]
peak = max(float(np.abs(v.theta * v.u).max()) for v in runs.values())
print(f"peak |Θu| over the runs: {peak:.0f} (certified bound {du_max:.2f})")
assert peak > du_max

# %% [markdown]
# ## 5. Ablations and what the observers are for
#
# Without the disturbance observer the fault estimate absorbs the disturbance and goes wrong
# (third row of the table); without the compensation $u = u^*$ the tracking degrades after the
# fault.
# There is a subtler coupling: with a *constant* fault and no disturbance at all, the
# disturbance observer mistakes the fault for a slow disturbance, since both enter through $E$
# and $A_o$'s modes are at $\pm0.1j$. The fault estimate then converges only at the pace of the
# observer's slow mode ($-0.088$), while the update law alone converges quickly:

# %%
quiet = study.constant_fault(ex, theta=1.2, t=40.0)
show_table(quiet, index="constant fault 1.2, no disturbance", fmt=".4f")
err_do, err_nodo = (quiet[k]["|θ̂ − 1.2| at 40 s"] for k in ("with DO", "without DO"))
assert err_nodo < 1e-3 < 0.1 < err_do
assert table["no disturbance observer"]["|θ̂−Θ| at 80 s"] > 5 * S["|θ̂−Θ| at 80 s"]
assert table["no fault compensation"]["track 70–80 s"] > 10 * S["track 70–80 s"]

# %% [markdown]
# **Chattering.** In continuous time the control is continuous, so there is nothing to chatter;
# chattering is what a sampled implementation does. We run the controller with a zero-order hold
# at 100 Hz and 50 Hz (plant and observers by RK4 with the same step) and measure the total
# variation $\sum|u_{k+1}-u_k|$ in the steady windows. Without the disturbance observer the
# reaching term alone has to cancel $\Delta_d$, through the guard's high gain near $e_2 = 0$: at
# 100 Hz the input varies three to four times more, and at 50 Hz the sampled loop loses
# stability altogether, while with the observer it still tracks. Even with the observer, the
# sampled input varies some 40 times more than the continuous one. Sampling also changes the
# fault estimate's transient (last column against 0.20 in continuous time): the first samples
# hold the guard's large initial input, which the adaptive law integrates.

# %%
chat = study.chattering(ex, sample_times=(0.01, 0.02))
show_table(list(chat.values()))
tv_cont = (S["TV(u) 20–40 s"], S["TV(u) 60–80 s"])
print(f"continuous-time TV for comparison: {tv_cont[0]:.3g}, {tv_cont[1]:.3g}")
with_50, without_50 = chat[(0.02, "with DO")], chat[(0.02, "without DO")]
assert without_50["max |x1 − r| 70–80 s"] > 1.0 > 1e-3 > with_50["max |x1 − r| 70–80 s"]
assert chat[(0.01, "with DO")]["TV(u) 60–80 s"] > 10 * tv_cont[1]
tv_with, tv_without = with_50["TV(u) 60–80 s"], without_50["TV(u) 60–80 s"]
claims.add("the disturbance observer reduces chattering", "Sec. 4.4", "qualitative",
           f"at 50 Hz TV(u) over 60–80 s: {tv_with:.3g} with, {tv_without:.3g} without",
           "holds", evidence=tv_without > 10 * tv_with)

# %% [markdown]
# ## 6. Settling times: Polyakov's bound against the simulation
#
# In the nominal loop (no disturbance, no fault, exact estimates) $\dot s = -\mu(\dots)$ exactly;
# we compare the time at which $|s|$ first drops below $10^{-6}$ with the bound, and the time at
# which $|e_1| < 10^{-3}$ with the reaching bound plus the sliding time from $|e_1| = 1$.

# %%
bound_e = T_reach + tsm.sliding_time(1.0)
settling = study.settling_times(study.nominal_run(ex))
show_table({f"step at {a:.0f} s": [t_s, T_reach, t_e, bound_e]
            for a, (t_s, t_e) in settling.items()},
           ["|s| < 1e-6 after (s)", "reaching bound (s)", "|e1| < 1e-3 after (s)",
            "reaching + sliding bound (s)"],
           index="reference step", fmt=".3f")
assert all(t_s <= T_reach and t_e <= bound_e for t_s, t_e in settling.values())
t_s0, t_e0 = settling[0.0]
claims.add("fixed-time convergence (Lemma 1)", "Sec. 4.2", "T bounded, not evaluated",
           f"reaching ≤ {T_reach:.2f} s (sim. {t_s0:.2f} s); to |e1|<1e-3 ≤ {bound_e:.1f} s "
           f"(sim. {t_e0:.1f} s)", "holds (nominal)")

# %% [markdown]
# Both bounds hold after each step. The reaching bound is loose, since it holds from any
# initial $s$, however large, while this loop starts from $|s_0| = 1.2$; most of the time to
# settle is spent sliding, where $e_1$ decays along $s = 0$.

# %% [markdown]
# ## Claims checked

# %%
claims.show()
assert len(claims) >= 12

# %% [markdown]
# ## What this chapter adds to the source
#
# - The TSM law (4.10), the guard (4.9) and both settling-time bounds (reaching by Polyakov's
#   lemma, sliding by the fixed-time integral) as a validated library, with (4.34)'s swapped
#   exponents found by the validation.
# - Assumption 1 and (4.22) as SDPs with checked statuses and numpy-verified certificates: the
#   printed $P$ is indefinite, (4.22)'s sign is reversed, and the printed level $c=2$ cannot be
#   certified by any $P, L$; the certified range is $c \le 0.154$.
# - The example reproduced in continuous time, with ablations, a sampled-data chattering
#   measurement, and the finding that the disturbance observer and the fault observer compete
#   for a constant fault.
