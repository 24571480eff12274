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

from ftcbook import rigor
from ftcbook.book.claims import ClaimsTable
from ftcbook.book.tables import show_table
from ftcbook.rigor.chapter_checks import impose_output_equality, prove_observer_inequality
from ftcbook.smc import figures, narratives, study
from ftcbook.smc import lyapunov_sdp as sdp
from ftcbook.smc.fault_matrix import ThesisExample

claims = ClaimsTable("thesis")
rigorous = []   # (claim, float value, Verdict) for the table of rigorous verdicts at the end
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
# refuses $\xi_1 \ge 1$ and $\xi_2 \le 1$) gets $\beta_1 = 11,\ \xi_1 = 11/15,\ \beta_2 = 0.7,\
# \xi_2 = 13/7$. Putting either printed pair back into its printed slot, one at a time, is
# refused with a `ValueError` that names the slot; the cell asserts both refusals and their
# messages, so the row below cannot pass on a refusal that did not happen.

# %%
refused = study.printed_gains_errors(tsm)
print("(4.34) as printed:", {slot: str(err) for slot, err in refused.items()})
for slot, message in (("xi1", "xi1 = 13/7 must be below 1"), ("xi2", "xi2 = 11/15 must exceed 1")):
    assert isinstance(refused[slot], ValueError) and message in str(refused[slot]), slot
ex_ = tsm.exponents
claims.add("γ1 = 23/11 ∈ (2, ∞), γ2 = 7/5 ∈ (1, 2), odd ratios", "eq. 4.33", "in range",
           f"γ1 = {ex_['gamma1']} = {float(ex_['gamma1']):.3f}, γ2 = {ex_['gamma2']} = "
           f"{float(ex_['gamma2']):.3f}, accepted by odd_ratio", "holds",
           evidence=ex_["gamma1"] > 2 and 1 < ex_["gamma2"] < 2)
claims.add("ξ1 ∈ (0,1), ξ2 > 1 with (ξ1, ξ2) = (13/7, 11/15)", "eqs. 4.8, 4.34", "(13/7, 11/15)",
           f"both slots refused (“{refused['xi1']}”, “{refused['xi2']}”); swapped, ξ1 = "
           f"{ex_['xi1']}, ξ2 = {ex_['xi2']} are accepted", "misprint, relabelled",
           evidence=all(isinstance(e, ValueError) for e in refused.values())
           and ex_["xi1"] < 1 < ex_["xi2"])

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
#
# Both error matrices are checked twice below: by numpy's eigenvalues, and without any rounding
# by `rigor.prove_hurwitz`, which forms the characteristic polynomial of the float matrix in
# exact rationals and runs the Routh test on it (Arb eigenvalue enclosures cross-check the
# result). The margin it reports is a rational proved to lie below $-\max\operatorname{Re}
# \lambda$, so "converges" becomes a statement about the very matrix the chapter computed.

# %%
eig_do = np.sort(np.linalg.eigvals(ex.disturbance_observer().error_matrix).real)
eig_fo = np.linalg.eigvals(ex.A - ex.L @ ex.C)
print("A_o - K D eigenvalues:", eig_do.round(4), f"(slowest time constant {-1 / eig_do[-1]:.1f} s)")
print("A - L C eigenvalues:", np.sort(eig_fo.real).round(4))
hz_do = rigor.prove_hurwitz(ex.disturbance_observer().error_matrix)
hz_fo = rigor.prove_hurwitz(ex.A - ex.L @ ex.C)
rigorous += [("A_o − KD Hurwitz", -eig_do.max(), hz_do),
             ("A − LC Hurwitz (printed L)", -eig_fo.real.max(), hz_fo)]
claims.add("disturbance observer converges", "eqs. 4.13–4.15, 4.36", "stated",
           f"A_o − KD Hurwitz, eigenvalues {eig_do[0]:.3f}, {eig_do[1]:.4f}", "holds, slowly; "
           f"proved exactly (−max Re λ ≥ {hz_do.bounds[0]:.4f}, A − LC too)",
           evidence=eig_do.max() < 0 and eig_fo.real.max() < 0 and hz_do.proved and hz_fo.proved,
           proved=hz_do)

# %% [markdown]
# ## 3. Assumption 1 and the inequality (4.22), checked
#
# The thesis prints $P = \begin{bmatrix}1&2\\2&3\end{bmatrix}$, $L = [2\ 0.3]^\top$ (4.37) and says
# that $PLC - PA - \tfrac12PP - 2I - \tfrac12PEE^\top P$ has eigenvalues $-3.3133$ and $-0.2867$.
#
# Definiteness is also decided exactly. Symmetric elimination without pivoting on the rational
# entries of $P$ meets only positive pivots precisely when $P \succ 0$; the first pivot that is
# not positive comes with a vector $x$ for which $x^\top Px$ equals that pivot, an exact
# witness against definiteness. The matrix of (4.22) is assembled in rationals
# (`prove_observer_inequality`) before its sign is decided, so the thesis's arithmetic, $M \prec
# 0$, is confirmed without the rounding of its own evaluation.

# %%
P_thesis = np.array([[1.0, 2.0], [2.0, 3.0]])
c_thesis = 2.0   # the printed "2I" = (δf² + δu²δg²)/2
M = sdp.observer_matrix(P_thesis, ex.L, ex.A, ex.E, ex.C, c_thesis)
eig_M, eig_P = np.sort(np.linalg.eigvals(M).real), np.linalg.eigvalsh(P_thesis)
residual = sdp.verify(P_thesis, ex.E, ex.C)["residual_PE_C"]
pd_thesis = rigor.prove_positive_definite(P_thesis)   # exact LDLᵀ: refuted with a witness
nd_M = prove_observer_inequality(P_thesis, ex.L, ex.A, ex.E, ex.C, c_thesis, sign=-1)
x_w, q_w = pd_thesis.witness["vector"], pd_thesis.witness["quadratic"]
rigorous += [("printed P ≻ 0", eig_P.min(), pd_thesis), ("printed M ≺ 0", -eig_M.max(), nd_M)]
print("eig M =", eig_M.round(4), " eig P =", eig_P.round(4), f" |PE - C^T| = {residual}")
claims.add("eigenvalues of the (4.22) matrix", "p. 73", "−3.3133, −0.2867",
           f"{eig_M[0]:.4f}, {eig_M[1]:.4f} (with C = [2 3], A as printed)", "holds (arithmetic); "
           f"M ≺ 0 proved exactly (λ_max ≤ −{nd_M.bounds[0]:.4f})",
           evidence=np.allclose(eig_M, [-3.3133, -0.2867], atol=5e-5) and nd_M.proved,
           proved=nd_M)
claims.add("P = [[1, 2], [2, 3]] is positive definite", "eqs. 4.17, 4.37", "assumed",
           f"eigenvalues {eig_P[0]:.4f}, {eig_P[1]:.4f}; det = {np.linalg.det(P_thesis):.0f}",
           f"does not hold; refuted exactly (xᵀPx = {q_w} at x = ({', '.join(map(str, x_w))}))",
           evidence=eig_P.min() < 0 and pd_thesis.refuted and q_w < 0, proved=pd_thesis)
claims.add("P E = Cᵀ", "eq. 4.17", "assumed",
           f"max |P E − Cᵀ| = {residual:g} with C = {ex.C.ravel().tolist()} (the C of 4.38)",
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
status_pos = None
try:
    sdp.assumption1(ex.E, [[1.0, 0.0]])
except sdp.InfeasibleProgramError as err:
    print("position sensor C = [1 0]:", err)
    status_pos = err.status
assert status_pos == "infeasible", status_pos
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

# %% [markdown]
# No $P \succ 0$ and no gain reaches a positive margin at the printed $c = 2$, whether $L$ is
# designed or the printed one. The largest level that can be certified is an order of magnitude
# smaller; with $\delta_g = 0.5$ (the Lipschitz constant of $g$) and $\delta_f = 0$ it bounds
# the fault-weighted input $|\Theta u|$ by the value printed above. That every certificate passes
# the numpy re-check is the book's own rule, not a claim of the thesis, so it goes to the
# targets table; the sign slip gets a number: with the printed $M \prec 0$, the bound
# $-\tilde e^\top M\tilde e$ that (4.22) puts on $\dot V$ is positive for every $\tilde e \ne 0$.

# %%
checks = [sdp.verify(cert.P, ex.E, ex.C, L=cert.L, A=ex.A, c=cert.c)
          for cert in (a1, cmax, cmax_L)]   # numpy re-verification
worst_P, worst_res = min(v["min_eig_P"] for v in checks), max(v["residual_PE_C"] for v in checks)
worst_M = min(v["min_eig_M"] for v in checks if "min_eig_M" in v)
claims.target("every SDP certificate passes a numpy re-check", "book's design rule (Sec. 3)",
              f"min eig P = {worst_P:.3g}, max |PE − Cᵀ| = {worst_res:.1e}, min eig sym(M) = "
              f"{worst_M:.2e} over {len(checks)} certificates", "met",
              evidence=worst_P > 0 and worst_res < 1e-7 and worst_M > 0)
claims.add("(4.22) can be met at the printed c = 2", "p. 73", "yes (eigenvalues < 0)",
           f"no: best min eig sym(M) = {best2.margin:.3f} over all P ≻ 0, L", "does not hold",
           evidence=best2.margin < 0 and best2_L.margin < 0)
bound = -np.linalg.eigvalsh(0.5 * (M + M.T))   # the range of −ẽᵀMẽ / |ẽ|² in (4.22)
claims.add("sign of the condition", "eq. 4.22", "M ≺ 0",
           f"the printed M ≺ 0 makes the bound −ẽᵀMẽ of (4.22) lie in [{bound.min():.4f}, "
           f"{bound.max():.4f}]·|ẽ|², positive: V may grow; the proof needs sym(M) ≻ 0",
           "sign slip (M ≺ 0 proved exactly)", evidence=bound.min() > 0 and nd_M.proved,
           proved=nd_M)
claims.add("range of δ bounds certified", "eq. 4.22", "c = 2", f"c ≤ {cmax.c:.4f} (|Θu| ≤ "
           f"{du_max:.2f} with δg = 0.5); {cmax_L.c:.4f} with the printed L", "much narrower",
           evidence=cmax.c < c_thesis and cmax_L.c <= cmax.c + 1e-6)

# %% [markdown]
# **The certificates in exact arithmetic.** A numpy eigenvalue is itself rounded, and the LMI
# margin of 10⁻⁴ that `max_certified_c` asks for is not far above the solver's tolerance. So
# each certificate is decided again on exact rationals: the solver meets $PE = C^\top$ only to
# about 10⁻¹³, and the proof of (4.19) uses it as an identity, so its row and column of $P$ are
# first set to $C$ exactly (`impose_output_equality`); then $P \succ 0$ and, for the two
# gains, $\mathrm{sym}(M) \succ 0$ with $M$ of (4.22) assembled without rounding, are decided by
# an exact LDLᵀ, together with the Hurwitz property of the designed $A - LC$.

# %%
exact = {}
for name, cert in (("Assumption 1", a1), ("max c, designed L", cmax), ("max c, printed L", cmax_L)):
    P_bar = impose_output_equality(cert.P, ex.E, ex.C)
    exact[f"P ≻ 0 ({name})"] = (cert.min_eig_P, rigor.prove_positive_definite(P_bar))
    if cert.L is not None:
        exact[f"sym(M) ≻ 0 ({name})"] = (cert.min_eig_M, prove_observer_inequality(
            P_bar, cert.L, ex.A, ex.E, ex.C, cert.c))
hz_sdp = rigor.prove_hurwitz(ex.A - cmax.L @ ex.C)
exact["A − LC Hurwitz (designed L)"] = (-np.linalg.eigvals(ex.A - cmax.L @ ex.C).real.max(),
                                        hz_sdp)
rigorous += [(k, f, v) for k, (f, v) in exact.items()]
lo_P = min(v.bounds[0] for k, (_, v) in exact.items() if k.startswith("P"))
lo_M = min(v.bounds[0] for k, (_, v) in exact.items() if k.startswith("sym"))
print({k: str(v) for k, (_, v) in exact.items()})
claims.target("every SDP certificate is proved in exact arithmetic", "issue 19",
              f"with P E = Cᵀ imposed exactly: λ_min(P) ≥ {lo_P:.4f}, λ_min(sym M) ≥ {lo_M:.2e} "
              f"over {len(exact) - 1} matrices; designed A − LC Hurwitz", "met (proved)",
              evidence=all(v.proved for _, v in exact.values()) and lo_M > 0,
              proved=rigor.all_of("every SDP certificate", [v for _, v in exact.values()]))

# %% [markdown]
# Imposing the equality moves $P$ by no more than the solver's residual, and every certificate
# survives it: the positive definiteness with a wide margin, the inequality (4.22) with the
# margin of 10⁻⁴ that the program demanded, now as a proved rational bound rather than a
# rounded eigenvalue. What stays unproved is the negative side: that *no* $P, L$ reaches a
# positive margin at $c = 2$ rests on the solver's status, and turning it into a proof would
# need an exactly checked dual certificate of the program.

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
# ($\hat\Delta_d = 0$) and without the compensation ($u = u^*$). A fifth, the first one started
# from $\hat\theta(0) = 1$ instead of 1.5, serves the checks of the figures' descriptions below.

# %%
runs = study.example_runs(ex, sdp_L=cmax.L)
fig = figures.figures_4_2_to_4_5(runs["FTC (printed L)"])

# %% [markdown]
# At the scale of the thesis's axes, Figs. 4.2, 4.3 and 4.5 come back in shape: both reference
# levels are tracked, the state estimate settles after an initial swing, the disturbance estimate
# overshoots and then locks on (the finer features the thesis describes are checked below).
# Fig. 4.4 does not: in the healthy first half the fault estimate creeps down from 1.5 and is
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
# **What the thesis says about each figure, checked.** The text under Figs. 4.2–4.5
# (pp. 73–76) names features of the curves: the estimate of $x_1$ swings at first and differs
# from $x_1$ after the step of the reference; $x_2$ shows a depression at that step, which the
# thesis blames on the sine guard (4.9); $\hat\Theta$ is briefly below the new $\Theta = 1.2$
# and then overshoots it; the disturbance estimate overshoots at first and only a little at the
# step. `narratives` reads each feature off a run: a swing or a dip is a local extremum of
# prominence at least 1 mm ($\hat x_1 - x_1$) or 0.1 mm/s ($x_2$); "at the step" means the
# 5 s after 40 s (10 s for the whole transient of $x_2$, 1 s for the kick in $\hat\Delta_d$).
# Since $\hat\theta(0) = 1.5$ is our choice, and it leaves $\hat\theta$ near 1.2 rather than 1
# at 40 s, every feature is also read on a second run started from the healthy value
# $\hat\theta(0) = 1$.
#
# The table lists, per figure, the measures of both runs: for Fig. 4.2 the sign changes and
# extrema of $\hat x_1 - x_1$ before the step and its size at and after it; for Fig. 4.3 the
# minima and the peak of $x_2$ after the step, the samples at which the guard acts and how long
# it can act; for Fig. 4.4 the range of $\hat\theta - \Theta$ in the 5 s after the step and
# the largest value after it; for Fig. 4.5 the first overshoot of $\hat\Delta_d$ over
# $\Delta_d$ and the one at the step. The rows then say which sentence each number supports.

# %%
pair = {"θ̂(0) = 1.5": runs["FTC (printed L)"], "θ̂(0) = 1": study.start_run(ex, 1.0)}
nar = {k: narratives.all_figures(r, ex) for k, r in pair.items()}
A_, B_ = nar.values()   # the run above; the run from θ̂(0) = 1
show_table({f"Fig. {f}: {m}": [A_[f][m], B_[f][m]] for f in A_ for m in A_[f]}, list(nar),
           index="figure: measure", fmt=".4g")
f2a, f2b = A_["4.2"], B_["4.2"]
claims.add("x̂1 swings at first; x1 and x̂1 differ after the step to 2", "Fig. 4.2, pp. 73–74",
           "oscillation; an error after the step",
           f"{f2a['extrema before the step']} extrema, {f2a['sign changes before the step']} "
           f"crossings of x1 before 40 s; after it |x̂1 − x1| ≤ "
           f"{f2a['max |x̂1 − x1| after the step']:.4f}, as at 40 s; from θ̂(0) = 1 it grows "
           f"from {f2b['|x̂1 − x1| at the step']:.4f} to {f2b['max |x̂1 − x1| after the step']:.4f}",
           "a swing, not crossing; the step's error depends on θ̂(0)",
           evidence=f2a["sign changes before the step"] == 0 < f2a["extrema before the step"]
           and f2a["max |x̂1 − x1| after the step"] <= f2a["|x̂1 − x1| at the step"]
           and f2b["max |x̂1 − x1| after the step"] > 5 * f2b["|x̂1 − x1| at the step"])

# %% [markdown]
# The estimate of $x_1$ swings without ever crossing $x_1$; after the step it keeps the offset it
# had (from the fault estimate's error) unless the run started from $\hat\theta(0) = 1$, where
# the step itself opens the gap. The thesis blames that gap on the estimate of $x_2$; the run from
# $\hat\theta(0) = 1$ points to the fault estimate instead: at the kick the observer's model
# (4.16) applies $g\hat\theta u$ with $\hat\theta \approx 0.94$ where the plant receives
# $g\Theta u$ with $\Theta = 1.2$, and the velocity estimate, then the position estimate, fall
# behind. The other three figures:

# %%
f3, f4a, f4b = [n["4.3"] for n in nar.values()], A_["4.4"], B_["4.4"]
claims.add("x2 dips at the step to 2, because of the sine guard (4.9)", "Fig. 4.3, p. 74",
           "a depression", f"no local minimum of x2 in 40–50 s in either run: it rises to "
           f"{f3[0]['peak x2']:.3f} m/s at {f3[0]['peak at (s)']:.2f} s and decays; μ < 1 only "
           f"for |e2| < {f3[0]['guard threshold on |e2|']:.0e} m/s, some "
           f"{f3[0]['guard acts for (s)']:.0e} s after the step, at none of the samples",
           "not reproduced", evidence=all(f["local minima of x2"] == 0 == f["samples with μ < 1"]
                                          for f in f3))
claims.add("at 40 s Θ̂ is briefly below the new Θ = 1.2, then overshoots", "Fig. 4.4, pp. 75–76",
           "under, then over", f"θ̂(40 s) = {f4a['θ̂ at the step']:.4f} > {ex.theta[1]}; on 40–45 s "
           f"θ̂ − Θ ∈ [{f4a['min θ̂ − Θ']:+.4f}, {f4a['max θ̂ − Θ']:+.4f}], a rise of "
           f"{f4a['rise of θ̂']:.4f}; from θ̂(0) = 1: θ̂(40 s) = {f4b['θ̂ at the step']:.3f}, "
           f"below Θ to the end (max θ̂ − Θ = {f4b['max θ̂ − Θ after the step']:+.3f})",
           "not reproduced (either start)",
           evidence=f4a["θ̂ at the step"] > ex.theta[1] and f4a["rise of θ̂"] < 0.01
           and f4b["max θ̂ − Θ after the step"] < 0)

# %% [markdown]
# The guard (4.9) cannot make a dip: it acts only while $|e_2|^{\gamma_2-1} < \tau$, that is
# $|x_2| < 10^{-5}$ m/s, which the step's kick leaves in well under a microsecond, and $x_2$ then
# rises once and decays without a minimum. The overshoot of $\hat\Theta$ needs $\hat\theta$
# to sit near 1 at 40 s; in our runs it is either still near 1.2 (so the step moves it by
# thousandths) or, from $\hat\theta(0) = 1$, knocked down to 0.86 in the first 0.1 s (the
# initial kick $u(0) \approx 100$ times the initial output error of $\hat x$ drives (4.20)) and
# climbing slowly towards 1.2 without reaching it — the coupling of Section 5.
# The disturbance estimate's two overshoots are each seen, but in different runs: the first one
# needs the estimate to start below the disturbance and overtake it, the one at the step needs a
# fault-estimate error at the kick, since the error equation is driven by
# $Kg(\Theta-\hat\Theta)u$.

# %%
f5a, f5b = A_["4.5"], B_["4.5"]
claims.add("Δ̂d overshoots at first, and only slightly at the step to 2", "Fig. 4.5, p. 76",
           "large, then small", f"θ̂(0) = 1.5: first overshoot {f5a['initial overshoot']:.3f} at "
           f"{f5a['at (s)']:.1f} s, none at the step (|Δ̂d − Δd| ≤ "
           f"{f5a['|Δ̂d − Δd| at the step']:.3f}, its value at 40 s); θ̂(0) = 1: none at first "
           f"(Δ̂d − Δd ≤ {f5b['initial overshoot']:+.3f}), {f5b['overshoot at the step']:.3f} at "
           "the step", "each holds, in different runs",
           evidence=f5a["initial overshoot"] > 0.1 and f5a["overshoot at the step"] == 0
           and f5b["initial overshoot"] < 0 < f5b["overshoot at the step"]
           < 0.5 * f5a["initial overshoot"])

# %% [markdown]
# In sum, of the features the thesis reads off its figures, the swing of the position estimate
# and the disturbance estimate's large first overshoot are in our run; the gap after the step and
# the small overshoot at the step appear only when the fault estimate starts at 1; the dip of
# $x_2$ and the overshoot of $\hat\Theta$ appear in neither run. Where a feature needs the fault
# estimate near 1 at the step, the thesis's run presumably had it there; ours, with the printed
# gains, does not get there from either start.
#
# **The SDP's design in simulation.** Replacing the printed $L$ by the SDP's $L$ (the printed
# $P$ only enters the loop through $C = E^\top P$, which the certified $P$ shares) does not make
# the run better: the fault estimate at 80 s is further off. A certificate guarantees convergence
# for bounded $|\Theta u|$, not speed, and its large second gain couples the observer more
# strongly to the disturbance-estimate error. Both runs also exceed the certified bound
# $|\Theta u| \le$ the value above during the initial kick — the guard's gain $\pi/(2\tau) =
# 157$ at $e_2=0$ makes $|u(0)|$ about 150 — so neither is covered by the theory in its
# transient; the printed design only works in practice.
#
# Neither expectation was the thesis's: the certified gain is the book's repair, so what it
# was meant to deliver — a fault estimate at least as good as the printed gain's, and runs
# inside the certificate's bound — is recorded as the book's own targets, apart from the
# claims, and both are missed.

# %%
sdp_run = table["FTC (SDP L)"]
peak = max(float(np.abs(v.theta * v.u).max()) for v in runs.values())
claims.target("the certified L estimates Θ at least as well as the printed L",
              "book's repaired design (Sec. 3)", f"|θ̂ − 1.2| at 80 s: "
              f"{sdp_run['|θ̂−Θ| at 80 s']:.3f} with it, {S['|θ̂−Θ| at 80 s']:.3f} printed",
              "not met", evidence=sdp_run["|θ̂−Θ| at 80 s"] > S["|θ̂−Θ| at 80 s"])
claims.target("the certificate covers the simulated runs", "book's repaired design (Sec. 3)",
              f"peak |Θu| = {peak:.0f} against the certified |Θu| ≤ {du_max:.2f}",
              "not met (initial kick)", evidence=peak > du_max)

# %% [markdown]
# ## 5. Ablations and what the observers are for
#
# Three sentences of the thesis are claims about what each part of the design does, and the
# ablations test them. Feeding the observer the disturbance estimate is meant, by p. 67 and
# (4.21), to keep the uncertainties out of the fault estimate: without the disturbance observer
# the fault estimate absorbs the disturbance and goes wrong (third row of the table), but with it
# an error remains, the observer's own coupling described next. The input is
# divided by the estimate (4.24)–(4.25) to keep the loop's performance under the fault: without
# the compensation $u = u^*$ the tracking degrades after the fault. And the update law (4.20)
# is to estimate the fault asymptotically once (4.22) holds (p. 69).
# There is a subtler coupling: with a *constant* fault and no disturbance at all, the
# disturbance observer mistakes the fault for a slow disturbance, since both enter through $E$
# and $A_o$'s modes are at $\pm0.1j$. The fault estimate then converges only at the pace of the
# observer's slow mode ($-0.088$), while the update law alone converges quickly:

# %%
quiet = study.constant_fault(ex, theta=1.2, t=40.0)
show_table(quiet, index="constant fault 1.2, no disturbance", fmt=".4f")
err_do, err_nodo = (quiet[k]["|θ̂ − 1.2| at 40 s"] for k in ("with DO", "without DO"))
no_do, no_comp = table["no disturbance observer"], table["no fault compensation"]
claims.add("with v = Δ̂d the fault estimate is not affected by the disturbance", "p. 67, eq. 4.21",
           "stated", f"|θ̂ − Θ| at 40 s / 80 s: {S['|θ̂−Θ| at 40 s']:.3f} / "
           f"{S['|θ̂−Θ| at 80 s']:.3f} with the DO, {no_do['|θ̂−Θ| at 40 s']:.3f} / "
           f"{no_do['|θ̂−Θ| at 80 s']:.3f} without", "reduced, not removed",
           evidence=all(no_do[k] > 4 * S[k] for k in ("|θ̂−Θ| at 40 s", "|θ̂−Θ| at 80 s"))
           and S["|θ̂−Θ| at 40 s"] > 0.1)
claims.add("u = Θ̂⁻¹u* keeps the tracking after the fault", "eqs. 4.24–4.25", "stated",
           f"max |x1 − r| over 70–80 s: {S['track 70–80 s']:.1e} m with, "
           f"{no_comp['track 70–80 s']:.1e} m without", "holds",
           evidence=no_comp["track 70–80 s"] > 10 * S["track 70–80 s"])
claims.add("the update law (4.20) estimates a constant Θ asymptotically", "pp. 68–69",
           "asymptotic", f"Θ = 1.2, no disturbance: |θ̂ − 1.2| at 40 s = {err_nodo:.1e} without "
           f"the DO, {err_do:.3f} with it (its slow mode {eig_do[-1]:.3f})",
           "holds; the DO slows it", evidence=err_nodo < 1e-3 < 0.1 < err_do)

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
# hold the guard's large initial input, which the adaptive law integrates. The row below puts
# the three effects of the observer side by side: less variation at 100 Hz, far less at 50 Hz,
# and at 50 Hz the difference between a loop that tracks and one that is lost.

# %%
chat = study.chattering(ex, sample_times=(0.01, 0.02))
show_table(list(chat.values()))
tv_cont = (S["TV(u) 20–40 s"], S["TV(u) 60–80 s"])
print(f"continuous-time TV for comparison: {tv_cont[0]:.3g}, {tv_cont[1]:.3g}")
with_50, without_50 = chat[(0.02, "with DO")], chat[(0.02, "without DO")]
assert chat[(0.01, "with DO")]["TV(u) 60–80 s"] > 10 * tv_cont[1]
tv_with, tv_without = with_50["TV(u) 60–80 s"], without_50["TV(u) 60–80 s"]
ratio_100 = chat[(0.01, "without DO")]["TV(u) 60–80 s"] / chat[(0.01, "with DO")]["TV(u) 60–80 s"]
late_with, late_without = (r["max |x1 − r| 70–80 s"] for r in (with_50, without_50))
claims.add("the disturbance observer reduces chattering", "Sec. 4.4", "qualitative",
           f"TV(u) over 60–80 s ×{ratio_100:.1f} without it at 100 Hz; at 50 Hz {tv_with:.3g} "
           f"with, {tv_without:.3g} without, and late |x1 − r| {late_with:.1e} against "
           f"{late_without:.2g} m (the loop is lost)", "holds",
           evidence=tv_without > 10 * tv_with and ratio_100 > 1
           and late_without > 1.0 > 1e-3 > late_with)

# %% [markdown]
# ## 6. Settling times: Polyakov's bound against the simulation
#
# In the nominal loop (no disturbance, no fault, exact estimates) $\dot s = -\mu(\dots)$ exactly;
# we compare the time at which $|s|$ first drops below $10^{-6}$ with the bound, and the time at
# which $|e_1| < 10^{-3}$ with the reaching bound plus the sliding time from $|e_1| = 1$. The same
# run then serves to examine the thesis's reading of its Lyapunov function (4.11)–(4.12).

# %%
bound_e = T_reach + tsm.sliding_time(1.0)
nominal = study.nominal_run(ex)
settling = study.settling_times(nominal)
show_table({f"step at {a:.0f} s": [t_s, T_reach, t_e, bound_e]
            for a, (t_s, t_e) in settling.items()},
           ["|s| < 1e-6 after (s)", "reaching bound (s)", "|e1| < 1e-3 after (s)",
            "reaching + sliding bound (s)"],
           index="reference step", fmt=".3f")
t_s0, t_e0 = settling[0.0]
claims.add("fixed-time convergence (Lemma 1)", "Sec. 4.2", "T bounded, not evaluated",
           f"reaching ≤ {T_reach:.2f} s (sim. {t_s0:.2f} s); to |e1|<1e-3 ≤ {bound_e:.1f} s "
           f"(sim. {t_e0:.1f} s)", "holds (nominal)",
           evidence=all(t_s <= T_reach and t_e <= bound_e for t_s, t_e in settling.values()))

# %% [markdown]
# Both bounds hold after each step. The reaching bound is loose, since it holds from any
# initial $s$, however large, while this loop starts from $|s_0| = 1.2$; most of the time to
# settle is spent sliding, where $e_1$ decays along $s = 0$.
#
# **"$\dot V = 0$ only when $e = 0$".** Under (4.12) the thesis concludes from the form of the
# manifold that $\dot V$ vanishes only at $e = 0$. Its own (4.12) says otherwise:
# $\dot V = -\mu(\beta_1 s^{\xi_1+1} + \beta_2 s^{\xi_2+1})$ is zero wherever $s = 0$ — the
# whole manifold, a curve through the origin whose other points all have $e_1 \ne 0$ — and,
# through the guard, wherever $\mu = 0$, i.e. on the line $e_2 = 0$ where $\mu = \sin 0$.
# We compute
# $\dot V = s\dot s$ from the loop, not from (4.12): the chain rule through (4.5) with the plant
# and the law (4.10) (`FixedTimeTSM.lyapunov_rate`), at the point of $s = 0$ with $e_1 = 1$, at
# $(e_1, e_2) = (1, 0)$ where $s = 1.2$, at an ordinary point, and along the nominal run's
# first sliding phase. The table gives, per point, the errors, $s$, $\dot V$ and $\dot e_2$; the
# row adds the largest $|\dot V|$ over the samples of the run that slide ($|s| < 10^{-6}$) while
# $|e_1|$ is still above 1 cm.

# %%
e2_on = float(tsm.manifold_velocity(1.0))
vdot = study.lyapunov_at(ex, {"on s = 0": (1.0, e2_on), "on e2 = 0": (1.0, 0.0),
                              "ordinary": (1.0, 0.3)})
show_table(vdot, index="point", fmt=".4g")
v_on, v_e2, v_gen = (v["dV/dt"] for v in vdot.values())
slide = study.sliding_rate(ex, nominal, t1=ex.t_switch)
claims.add("V̇ = 0 only when e = 0", "below eq. 4.12, p. 65", "stated",
           f"V̇ = {v_on:.1e} at (1, {e2_on:.4f}) on s = 0, {v_e2:g} at (1, 0) where s = "
           f"{vdot['on e2 = 0']['s']:.1f}, {v_gen:.1f} at (1, 0.3); in the nominal run |V̇| ≤ "
           f"{slide['max |dV/dt|']:.0e} over {slide['sliding time (s)']:.1f} s of sliding with "
           f"|e1| up to {slide['max |e1|']:.2f}", "does not hold: V̇ = 0 on all of s = 0",
           evidence=abs(v_on) < 1e-12 and v_e2 == 0 and v_gen < -1
           and slide["max |dV/dt|"] < 1e-8 and slide["max |e1|"] > 0.5)

# %% [markdown]
# $V$ therefore shows only that $s$ reaches zero — the reaching bound above — and (4.12)'s final
# "$< 0$" should read "$\le 0$". That $e$ then goes to zero is a second argument, the motion
# on $s = 0$ whose time is the sliding integral of Section 1; the conclusion survives, the proof
# needs that step. (The zero on $e_2 = 0$ is harmless: there $\dot e_2$, the last column of the
# table, is far from zero, so the state crosses the line at once.)

# %% [markdown]
# ## Claims checked
#
# The first table holds the thesis's claims, each with its computed value and the verdict that
# the value supports (the chapter fails if one does not). The second holds what the book set
# itself: that every certificate survives an independent numpy check, and what the certified
# observer gain of Section 3 was expected to deliver in the loop. The chapter states how many
# rows of each it produces, so a row lost to a skipped branch is an error, not a shorter table.
#
# A row that states a matrix property (a Hurwitz observer, a definite $P$, the sign of (4.22))
# carries in its *rigorous* cell the verdict of the exact re-check above: "proved" with the
# margin it proved, or "refuted" where the printed matrix fails, with the witness vector in the
# row itself. The simulation rows (figures 4.2–4.5) are measurements of one run and stay blank.

# %%
claims.expect(22, 4)
claims.show()

# %% [markdown]
# The rigorous verdicts behind the rows that say "proved exactly" or "refuted exactly": the
# floating-point value the chapter computed, the exact verdict, the proved lower bound of the
# measure (the margin; negative for a refuted claim) and the time each proof took. The float
# value and the proved margin measure the same quantity (a smallest eigenvalue, or the distance
# of the spectrum from the imaginary axis), so the two columns should agree to rounding; where
# they do, the floating-point check was right, and the verdict column says that it is now also
# proved. No check here is undecided: every matrix is small and its entries are exact binary
# fractions, so exact elimination settles each one in milliseconds.

# %%
rig_rows = [{"claim": what, "float value": float(val), "rigorous verdict": v.row()["verdict"],
             "proved margin": v.row()["lower"], "measure": v.row()["measure"],
             "seconds": v.row()["seconds"]} for what, val, v in rigorous]
show_table(rig_rows, fmt={"float value": ".4g", "proved margin": ".4g", "seconds": ".1e"})
assert all(v.status != "undecided" for _, _, v in rigorous)
assert [w for w, _, v in rigorous if not v.proved] == ["printed P ≻ 0"]   # refuted, above
print(f"{len(rigorous)} rigorous checks, {sum(v.seconds for *_, v in rigorous):.3f} s in all")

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
# - The thesis's descriptions of Figs. 4.2–4.5 read off the runs (under two initial fault
#   estimates): the swing of the $x_1$ estimate holds, the dip of $x_2$ and the overshoot of
#   $\hat\Theta$ at 40 s are not reproduced (the guard acts for well under a microsecond), and
#   the disturbance estimate's two overshoots each appear, in different runs.
# - "$\dot V = 0$ only when $e = 0$" refuted by computation: $\dot V$ vanishes on the whole
#   sliding manifold (and on $e_2 = 0$, through the guard), so the convergence of $e$ rests on the
#   sliding phase, not on $V$.
# - Every certificate re-decided in exact arithmetic: the printed $P$ refuted by a rational
#   witness, the thesis's $M \prec 0$ confirmed, the SDP's $P \succ 0$ and
#   $\mathrm{sym}(M) \succ 0$ proved with $PE = C^\top$ imposed exactly, and every observer
#   error matrix proved Hurwitz; the table above gives the margins and the seconds.
