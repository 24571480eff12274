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
import dataclasses

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from ftcbook.book.claims import ClaimsTable
from ftcbook.smc import lyapunov_sdp as sdp
from ftcbook.smc.fault_matrix import ThesisExample, Variant, simulate_example

claims = ClaimsTable("thesis")
claim = claims.add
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
try:
    dataclasses.replace(tsm, beta1=0.7, xi1=(13, 7), beta2=11.0, xi2=(11, 15))
except ValueError as err:
    print("(4.34) as printed is refused:", err)
ranges_ok = tsm.exponents["gamma1"] > 2 and 1 < tsm.exponents["gamma2"] < 2
assert ranges_ok
claim("γ1 = 23/11 ∈ (2, ∞), γ2 = 7/5 ∈ (1, 2), odd ratios", "eq. 4.33", "in range",
      "in range (validated by odd_ratio)", "holds")
claim("ξ1 ∈ (0,1), ξ2 > 1 with (ξ1, ξ2) = (13/7, 11/15)", "eqs. 4.8, 4.34", "(13/7, 11/15)",
      "ξ1 = 13/7 > 1 is refused; the labels are swapped", "misprint, relabelled")

# %% [markdown]
# **Settling-time bounds.** With $V = s^2/2$ and $\mu = 1$, (4.12) is
# $\dot V = -(aV^p + bV^q)$ with $p = (\xi_1+1)/2 < 1 < q = (\xi_2+1)/2$, so Lemma 1 (Polyakov)
# bounds the time to reach $s=0$ from *any* state by $1/(a(1-p)) + 1/(b(q-1))$. On the manifold,
# $\dot e_1 = -((e_1 + \alpha_1 e_1^{\gamma_1})/\alpha_2)^{1/\gamma_2}$, and because
# $\gamma_1/\gamma_2 > 1$ the time to reach $e_1 = 0$ is bounded uniformly too — the fixed-time
# property the thesis claims but does not evaluate.

# %%
T_reach = tsm.reaching_time_bound()
T_slide = tsm.sliding_time()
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
do = ex.disturbance_observer()
eig_do = np.sort(np.linalg.eigvals(do.error_matrix).real)
eig_fo = np.linalg.eigvals(ex.A - ex.L @ ex.C)
print("A_o - K D eigenvalues:", eig_do.round(4), f"(slowest time constant {-1 / eig_do[-1]:.1f} s)")
print("A - L C eigenvalues:", np.sort(eig_fo.real).round(4))
assert eig_do.max() < 0 and eig_fo.real.max() < 0
claim("disturbance observer converges", "eqs. 4.13–4.15, 4.36", "stated",
      f"A_o − KD Hurwitz, eigenvalues {eig_do[0]:.3f}, {eig_do[1]:.4f}", "holds, slowly")

# %% [markdown]
# ## 3. Assumption 1 and the inequality (4.22), checked
#
# The thesis prints $P = \begin{bmatrix}1&2\\2&3\end{bmatrix}$, $L = [2\ 0.3]^\top$ (4.37) and says
# that $PLC - PA - \tfrac12PP - 2I - \tfrac12PEE^\top P$ has eigenvalues $-3.3133$ and $-0.2867$.

# %%
P_thesis = np.array([[1.0, 2.0], [2.0, 3.0]])
c_thesis = 2.0   # the printed "2I" = (δf² + δu²δg²)/2
M = sdp.observer_matrix(P_thesis, ex.L, ex.A, ex.E, ex.C, c_thesis)
chk = sdp.verify(P_thesis, ex.E, ex.C, L=ex.L, A=ex.A, c=c_thesis)
eig_M = np.sort(np.linalg.eigvals(M).real)
eig_P = np.linalg.eigvalsh(P_thesis)
print("eig M =", eig_M.round(4), " eig P =", eig_P.round(4),
      f" |PE - C^T| = {chk['residual_PE_C']}")
assert np.allclose(eig_M, [-3.3133, -0.2867], atol=5e-5)
assert eig_P.min() < 0 and chk["residual_PE_C"] == 0
claim("eigenvalues of the (4.22) matrix", "p. 73", "−3.3133, −0.2867",
      f"{eig_M[0]:.4f}, {eig_M[1]:.4f} (with C = [2 3], A as printed)", "holds (arithmetic)")
claim("P = [[1, 2], [2, 3]] is positive definite", "eqs. 4.17, 4.37", "assumed",
      f"eigenvalues {eig_P[0]:.4f}, {eig_P[1]:.4f}; det = {np.linalg.det(P_thesis):.0f}",
      "does not hold")
claim("P E = Cᵀ", "eq. 4.17", "assumed", "holds exactly for C = [2 3] (the C of 4.38)", "holds")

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
assert status_pos == "infeasible" and best2.margin < 0 and best2_L.margin < 0
assert cmax.c < c_thesis and cmax_L.c <= cmax.c + 1e-6
claim("(4.22) can be met at the printed c = 2", "p. 73", "yes (eigenvalues < 0)",
      f"no: best min eig sym(M) = {best2.margin:.3f} over all P ≻ 0, L", "does not hold")
claim("sign of the condition", "eq. 4.22", "M ≺ 0", "the proof needs sym(M) ≻ 0",
      "sign slip")
claim("range of δ bounds certified", "eq. 4.22", "c = 2", f"c ≤ {cmax.c:.4f} (|Θu| ≤ "
      f"{du_max:.2f} with δg = 0.5); {cmax_L.c:.4f} with the printed L", "much narrower")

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

# %%
runs = simulate_example(ex, [Variant("FTC (printed L)")], sample_time=None, rtol=1e-6, atol=1e-7)
runs |= simulate_example(ex, [Variant("FTC (SDP L)", L=tuple(cmax.L.ravel()))],
                         sample_time=None, rtol=1e-6, atol=1e-7)
runs |= simulate_example(ex, [Variant("no disturbance observer", use_do=False),
                              Variant("no fault compensation", compensate=False)],
                         sample_time=None, rtol=1e-6, atol=1e-7)
r = runs["FTC (printed L)"]

fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
ax = axes[0, 0]
ax.plot(r.t, r.x[:, 0], label="$x_1$")
ax.plot(r.t, r.x_hat[:, 0], "--", label="$x_1$ estimate")
ax.plot(r.t, r.reference, ":", label="$r$")
ax.set(title="Fig. 4.2 of the thesis, reproduced: $x_1$ and estimate", ylabel="m")
ax = axes[0, 1]
ax.plot(r.t, r.x[:, 1], label="$x_2$")
ax.plot(r.t, r.x_hat[:, 1], "--", label="$x_2$ estimate")
ax.set(title="Fig. 4.3 reproduced: $x_2$ and estimate", ylabel="m/s", ylim=(-0.3, 1.2))
ax = axes[1, 0]
ax.plot(r.t, r.theta, label=r"$\Theta$")
ax.plot(r.t, r.theta_hat, "--", label=r"$\hat\Theta$")
ax.set(title="Fig. 4.4 reproduced: fault matrix and estimate", xlabel="time (s)")
ax = axes[1, 1]
ax.plot(r.t, r.d, label=r"$\Delta_d$")
ax.plot(r.t, r.d_hat, "--", label=r"$\hat\Delta_d$")
ax.set(title="Fig. 4.5 reproduced: disturbance and estimate", xlabel="time (s)")
for a in axes.flat:
    a.legend(fontsize=8)
plt.tight_layout()
plt.show()

# %% [markdown]
# Figs. 4.2, 4.3 and 4.5 come back in shape: both reference levels are tracked, the state
# estimate settles after an initial swing, the disturbance estimate overshoots and then locks
# on. Fig. 4.4 does not: in the healthy first half the fault estimate creeps down from 1.5 and is
# still about 0.2 above the true value 1 at 40 s; it ends near 1.2 largely because the true value
# moved up to meet it. Section 5 shows why (the disturbance observer competes for the same
# signal). The numbers, with the ablations:

# %%
def summary(run):
    late = run.t > 70
    return {"track 30–40 s": run.tracking_error(30, 39.99),
            "track 70–80 s": run.tracking_error(70, 80),
            "|θ̂−Θ| at 40 s": abs(np.interp(39.99, run.t, run.theta_hat) - 1.0),
            "|θ̂−Θ| at 80 s": abs(run.theta_hat[-1] - 1.2),
            "max |Δd−Δd̂| 70–80 s": float(np.abs(run.d - run.d_hat)[late].max()),
            "max |u|": float(np.abs(run.u).max()),
            "TV(u) 20–40 s": run.total_variation(20, 39.99),
            "TV(u) 60–80 s": run.total_variation(60, 80)}


table = {k: summary(v) for k, v in runs.items()}
cols = list(next(iter(table.values())))
head = " | ".join(c.replace("|", "\\|") for c in cols)
display(Markdown(f"| run | {head} |\n|---|" + "---|" * len(cols) + "\n"
                 + "\n".join(f"| {k} | " + " | ".join(f"{v[c]:.3g}" for c in cols) + " |"
                             for k, v in table.items())))
S = table["FTC (printed L)"]
assert S["track 30–40 s"] < 1e-3 and S["track 70–80 s"] < 1e-3
assert S["max |Δd−Δd̂| 70–80 s"] < 0.1
assert max(v.floored for v in runs.values()) == 0
worst = max(S["track 30–40 s"], S["track 70–80 s"])
claim("x1 tracks 1 then 2", "Fig. 4.2", "tracked", f"error ≤ {worst:.1e} m late in each half",
      "holds")
assert S["|θ̂−Θ| at 40 s"] > 0.1
claim("fault estimate converges to Θ in each half", "Fig. 4.4", "converges",
      f"|θ̂ − 1| = {S['|θ̂−Θ| at 40 s']:.3f} at 40 s; |θ̂ − 1.2| = {S['|θ̂−Θ| at 80 s']:.3f} at "
      "80 s, the truth having moved to the estimate", "not reproduced (first half)")
claim("disturbance observed accurately", "Fig. 4.5", "accurate",
      f"max error {S['max |Δd−Δd̂| 70–80 s']:.3f} over 70–80 s", "holds")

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
quiet = dataclasses.replace(ex, zeta0=(0.0, 0.0), theta=(1.2, 1.2), reference=(1.0, 1.0),
                            theta_hat0=1.0)
q = simulate_example(quiet, [Variant("with DO"), Variant("without DO", use_do=False)],
                     sample_time=None, rtol=1e-6, atol=1e-7)
for k, v in q.items():
    print(f"constant fault 1.2, no disturbance, {k}: |θ̂ − 1.2| at 40 s = "
          f"{abs(np.interp(40, v.t, v.theta_hat) - 1.2):.4f}, phantom |Δd̂| at 40 s = "
          f"{abs(np.interp(40, v.t, v.d_hat)):.3f}")
err_do = abs(np.interp(40, q["with DO"].t, q["with DO"].theta_hat) - 1.2)
err_nodo = abs(np.interp(40, q["without DO"].t, q["without DO"].theta_hat) - 1.2)
assert err_nodo < 1e-3 < 0.1 < err_do
assert table["no disturbance observer"]["|θ̂−Θ| at 80 s"] > 5 * S["|θ̂−Θ| at 80 s"]
assert (table["no fault compensation"]["track 70–80 s"] > 10 * S["track 70–80 s"])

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
chat = {}
for h in (0.01, 0.02):
    rr = simulate_example(ex, [Variant("with DO"), Variant("without DO", use_do=False)],
                          sample_time=h)
    for k, v in rr.items():
        chat[(h, k)] = (v.total_variation(20, 39.99), v.total_variation(60, 80),
                        float(np.abs(v.x[:, 0] - v.reference)[v.t > 70].max()),
                        abs(float(np.interp(39.99, v.t, v.theta_hat)) - 1.0))
display(Markdown("| sampling | observer | TV(u) 20–40 s | TV(u) 60–80 s | max \\|x1 − r\\| "
                 "70–80 s | \\|θ̂ − 1\\| at 40 s |\n|---|---|---|---|---|---|\n" + "\n".join(
                     f"| {1 / h:.0f} Hz | {k} | {a:.3g} | {b:.3g} | {c:.3g} | {d:.3g} |"
                     for (h, k), (a, b, c, d) in chat.items())))
tv_cont = (S["TV(u) 20–40 s"], S["TV(u) 60–80 s"])
print(f"continuous-time TV for comparison: {tv_cont[0]:.3g}, {tv_cont[1]:.3g}")
assert chat[(0.02, "without DO")][1] > 10 * chat[(0.02, "with DO")][1]
assert chat[(0.02, "without DO")][2] > 1.0 > 1e-3 > chat[(0.02, "with DO")][2]
assert chat[(0.01, "with DO")][1] > 10 * tv_cont[1]
claim("the disturbance observer reduces chattering", "Sec. 4.4", "qualitative",
      f"at 50 Hz TV(u) over 60–80 s: {chat[(0.02, 'with DO')][1]:.3g} with, "
      f"{chat[(0.02, 'without DO')][1]:.3g} without", "holds")

# %% [markdown]
# ## 6. Settling times: Polyakov's bound against the simulation
#
# In the nominal loop (no disturbance, no fault, exact estimates) $\dot s = -\mu(\dots)$ exactly;
# we compare the time at which $|s|$ first drops below $10^{-6}$ with the bound, and the time at
# which $|e_1| < 10^{-3}$ with the reaching bound plus the sliding time from $|e_1| = 1$.

# %%
nominal = dataclasses.replace(ex, zeta0=(0.0, 0.0), theta_hat0=1.0, x_hat0=(0.0, 0.0),
                              theta=(1.0, 1.0))
nr = simulate_example(nominal, [Variant("nominal")], sample_time=None, rtol=1e-6,
                      atol=1e-7)["nominal"]
rows = []
for a, b in ((0.0, 40.0), (40.0, 80.0)):
    m = (nr.t >= a) & (nr.t < b)
    t_s = nr.t[m][np.argmax(np.abs(nr.s[m]) < 1e-6)] - a
    t_e = nr.t[m][np.argmax(np.abs(nr.x[m, 0] - nr.reference[m]) < 1e-3)] - a
    rows.append((a, t_s, t_e))
    print(f"step at {a:.0f} s: |s| < 1e-6 after {t_s:.3f} s (bound {T_reach:.3f} s); |e1| < 1e-3 "
          f"after {t_e:.1f} s (bound {T_reach + tsm.sliding_time(1.0):.1f} s)")
    assert t_s <= T_reach and t_e <= T_reach + tsm.sliding_time(1.0)
claim("fixed-time convergence (Lemma 1)", "Sec. 4.2", "T bounded, not evaluated",
      f"reaching ≤ {T_reach:.2f} s (sim. {rows[0][1]:.2f} s); to |e1|<1e-3 ≤ "
      f"{T_reach + tsm.sliding_time(1.0):.1f} s (sim. {rows[0][2]:.1f} s)", "holds (nominal)")

# %% [markdown]
# ## Claims checked

# %%
display(Markdown(claims.markdown()))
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
