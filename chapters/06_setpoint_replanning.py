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
# # Set-point re-planning by a Hamiltonian outer loop
#
# > A sliding-mode robot loop, its Hamiltonian set-point re-planner repaired, and the true optimum.
#
# **Source.** X. Yan, *Modelling and Control of Advanced Mechatronic System*, PhD thesis,
# University of Manchester, 2017, chapter 5 (pp. 78–103). Equation and figure numbers are the
# thesis's.
#
# The idea of the chapter is attractive for anyone who cannot touch a controller that is already
# running: leave the inner loop alone and only move the set-point it is given. The inner loop is a
# discrete terminal sliding-mode (TSM) controller; an outer loop, sampled ten times more slowly,
# adds an offset $\Delta r$ to the user's set-point $r^*$ so as to minimise the accumulated squared
# position error in the presence of disturbances. The offset comes from a Hamiltonian: costates
# run backwards, and a stationarity condition gives $\Delta r$. The thesis tests it on a Festo
# Robotino. We replace the robot with a documented simulation, and ask three questions of every
# step: does the printed formula hold, does the scheme converge, and how far is its answer from
# the true minimum of the same cost, computed by IPOPT.

# %%
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display
from scipy.integrate import solve_ivp

from ftcbook.book.claims import ClaimsTable
from ftcbook.book.manifest import read_json
from ftcbook.control.signed_power import signed_power
from ftcbook.replanning import setpoint_replanning as sr
from ftcbook.replanning.discrete_tsm import (
    DiscreteTSM,
    convergence_time_printed,
    reaching_band,
    reaching_limit,
    time_to_reach,
)
from ftcbook.replanning.holonomic_robot import (
    RIM_SPEED_LIMIT,
    HolonomicRobot,
    simulate,
)

claims = ClaimsTable("thesis")
claim = claims.add
robot, tsm = HolonomicRobot(), DiscreteTSM()
n, h = robot.n_samples, robot.h

# %% [markdown]
# ## 1. The plant and the inner loop
#
# **Plant.** Per axis the thesis writes a sampled double integrator, $x_{1,k+1} = x_{1,k} +
# hx_{2,k}$, $x_{2,k+1} = x_{2,k} + h(f_k + g_ku_k)$ (5.1), and adds unknown terms $d_1, d_2$ to
# the two lines for the disturbed case (5.24). The Robotino drives on three omni wheels, so with
# its heading held it translates along $x$ and $y$ independently: two copies of (5.1). What the
# computer sends is a velocity set-point; the robot's own PI loop turns it into motor torques. A
# PI loop whose zero cancels the motor's mechanical pole closes to a first-order lag, and that is
# our embedded loop: $f = -x_2/T_v$, $g = 1/T_v$, with $T_v = 0.1$ s assumed (the thesis gives no
# value; the controller cancels $f$ and $g$, so $T_v$ only scales the command). Sampling is 0.03 s
# over 300 samples (Sec. 5.3). The robot starts at rest at the origin and is sent to
# $r^* = (1, 0.6)$ m, so the errors start at $(-1, -0.6)$ m as in figs 5.4–5.5.
#
# **Disturbance.** The thesis adds an uncertainty "at the controller input" without saying what it
# is. We use $d_1, d_2$ of (5.24) per axis: a bias (slip, a drifting velocity offset) plus a slow
# sinusoid, 1–2 mm and 1.5–3 mm/s per sample at size 1, signs and phases from seed 0.
#
# **Inner loop.** The manifold $s = e_2 + \beta\,\mathrm{sig}(e_1)^{q/p}$ (5.8), with
# $\mathrm{sig}(x)^c = \mathrm{sign}(x)|x|^c$ the real power of a ratio of odd integers, and the
# control (5.17)
#
# $$u = g^{-1}\Big[-f + \tfrac1h\big(\beta\,\mathrm{sig}(e_1)^{\gamma}
# - \beta\,\mathrm{sig}(e_1+he_2)^{\gamma}\big) + \tfrac{1}{h^2}\Delta^2 r^*
# - \tfrac1h\big(\alpha_1\mathrm{sig}(s)^{a} + \alpha_2\mathrm{sig}(s)^{b}\big)\Big],$$
#
# $\gamma = q/p > 1$, $a = n_1/m_1 \in (0,1)$, $b = n_2/m_2 > 1$. On the robot the thesis uses
# $\gamma = 11/9$ and $\beta = 2$ (5.46); it gives neither the reaching gains nor their exponents,
# so we choose small ones that keep the loop inside its region of contraction (Sec. 2).

# %%
display(Markdown(
    "| quantity | value | where from |\n|---|---|---|\n"
    f"| sampling time h, samples | {h} s, {n} | Sec. 5.3 |\n"
    f"| manifold β, γ = q/p | {tsm.beta}, {tsm.q}/{tsm.p} | eq. (5.46) |\n"
    f"| reaching α1, n1/m1 | {tsm.alpha1}, {tsm.n1}/{tsm.m1} | ours (not given) |\n"
    f"| reaching α2, n2/m2 | {tsm.alpha2}, {tsm.n2}/{tsm.m2} | ours (not given) |\n"
    f"| velocity-loop time constant T_v | {robot.velocity_time_constant} s | assumed |\n"
    f"| outer period | 10 inner samples (0.3 s) | Sec. 5.3 (one tenth of the rate) |\n"
    f"| set-point r*, start | {sr.R_STAR} m, at rest at the origin | figs 5.4–5.5 |\n"
    f"| rim speed at rated motor speed | {RIM_SPEED_LIMIT:.3f} m/s | Table 5.1, 16:1 gear and "
    "40 mm wheel assumed |"))

# %% [markdown]
# ## 2. The inner loop, checked
#
# With the exact model the control cancels $f$ and $g$, and the sliding variable should obey
# $s_{k+1} - s_k = -(\alpha_1\mathrm{sig}(s_k)^{a} + \alpha_2\mathrm{sig}(s_k)^{b})$ (5.22). We run
# the controller on the robot without disturbance, with a moving set-point so that the
# feed-forward term $\Delta^2 r^*/h^2$ is exercised, and compare. Then two questions the thesis
# answers too quickly: once on the manifold, does $s$ stay at zero (5.20)? And is the reaching law
# convergent from anywhere, as "globally asymptotically stable" (p. 85) says?

# %%
t_grid = np.arange(n + 2) * h
r_moving = np.column_stack([1 + 0.3 * np.sin(0.8 * t_grid), 0.6 + 0.05 * t_grid])
x0_mov = np.stack([np.zeros(2), (r_moving[1] - r_moving[0]) / h])
free = simulate(robot, tsm, r_moving, r_moving[: n + 1], x0_mov)
gap_522 = np.abs(free.s[1:] - free.s[:-1] + tsm.reaching(free.s[:-1])).max()

e1_on = np.array([-1.0, -0.6])
on = simulate(robot, tsm, np.tile(sr.R_STAR, (n + 2, 1)), np.tile(sr.R_STAR, (n + 1, 1)),
              np.stack([np.array(sr.R_STAR) + e1_on, -tsm.beta * signed_power(e1_on, tsm.gamma)]))
band = reaching_band(tsm)
s_on_max = np.abs(on.s).max()
limit = reaching_limit(tsm)
s_big = np.array([1.05 * limit])
grow = [abs(float(s_big[0]))]
for _ in range(4):
    s_big = s_big - tsm.reaching(s_big)
    grow.append(abs(float(s_big[0])))
print(f"(5.22) on a moving set-point: largest gap {gap_522:.1e}")
print(f"started on the manifold (s0 = {np.abs(on.s[0]).max():.0e}): |s| reaches {s_on_max:.3e}; "
      f"predicted band {band:.3e}")
print(f"reaching law contracts only for |s| < {limit:.1f}; from 1.05 x that: |s| = "
      + ", ".join(f"{g:.0f}" for g in grow))
assert gap_522 < 1e-12
assert band / 2 < s_on_max <= band * 1.001
assert all(b > a for a, b in zip(grow, grow[1:], strict=False))
claim("s_{k+1} − s_k = −(α1 s^a + α2 s^b) with the control (5.17)", "eq. 5.22", "holds",
      f"holds to {gap_522:.0e} (moving set-point, exact model)", "holds")
claim("after reaching, the states stay on the manifold, s = 0", "eq. 5.20", "s = 0",
      f"|s| settles in a band of {band:.1e} (the discrete law with a < 1 overshoots zero); "
      f"simulated {s_on_max:.1e}", "holds only up to a band")
claim("the TSM loop is globally asymptotically stable", "Lemma 2, p. 85", "global",
      f"(5.22) contracts only for |s| < {limit:.0f} with our gains (α2|s|^(b−1) < 2); "
      "beyond, |s| grows without bound", "does not hold globally")

# %% [markdown]
# The band is a property of any discrete reaching law with a fractional power $a<1$: near zero
# the step $\alpha_1|s|^a$ is larger than $|s|$ itself, so $s$ jumps across zero into a band of
# half-width $(1/a-1)(a\alpha_1)^{1/(1-a)}$, about $10^{-4}$ here, and stays there. The upper
# limit comes from the $b>1$ term: a large $|s|$ — a large jump of the set-point, for instance —
# makes the correction overshoot by more than $|s|$. The outer loop will have to respect it.
#
# ## 3. The convergence time (5.14)
#
# On the manifold, in continuous time, $\dot e_1 = -\beta\,\mathrm{sig}(e_1)^\gamma$ (5.12).
# Separating variables, the time from $|e_1(0)|$ to a level $\epsilon$ is
#
# $$ t(\epsilon) = \int_\epsilon^{|e_1(0)|}\frac{de}{\beta e^\gamma}
# = \frac{|e_1(0)|^{1-\gamma} - \epsilon^{1-\gamma}}{\beta(1-\gamma)} .$$
#
# At $\epsilon = 0$ this is finite only if $\gamma < 1$, and then it is
# $|e_1(0)|^{1-\gamma}/(\beta(1-\gamma))$: eq. (5.14) **without** its leading minus sign. The
# printed formula carries an extra minus, which is why it looks positive only for $\gamma>1$ —
# the thesis then concludes (Proposition 1) that finite time needs $q/p>1$. It is the other way
# round: for $\gamma \ge 1$ the integral diverges at zero and $e_1$ only converges asymptotically.
# We check both with `scipy.integrate.solve_ivp`, and on the robot's discrete loop.

# %%
def hit_time(gamma, tol, e0=1.0, beta=2.0):
    """Time for the ODE (5.12) to bring |e1| from e0 to tol (inf if not within 200 s)."""
    def event(t, y):
        return abs(y[0]) - tol
    event.terminal = True
    sol = solve_ivp(lambda t, y: -beta * signed_power(y, gamma), (0, 200), [e0], events=event,
                    rtol=1e-11, atol=1e-15)
    return sol.t_events[0][0] if len(sol.t_events[0]) else np.inf


g_lt, g_gt = 9 / 11, tsm.gamma
t_exact_lt = time_to_reach(1.0, 2.0, g_lt)
t_sim_lt = hit_time(g_lt, 1e-12)
t_print_lt, t_print_gt = convergence_time_printed(1.0, 2.0, g_lt), convergence_time_printed(
    1.0, 2.0, g_gt)
levels = [1e-1, 1e-2, 1e-3, 1e-4]
t_sim_gt = [hit_time(g_gt, lv) for lv in levels]
e_at_printed = (1.0 + 2.0 * (g_gt - 1) * t_print_gt) ** (-1 / (g_gt - 1))
print(f"γ = 9/11: exact {t_exact_lt:.4f} s, ODE to 1e-12: {t_sim_lt:.4f} s, printed (5.14) "
      f"{t_print_lt:.4f} s")
print(f"γ = 11/9: printed (5.14) {t_print_gt:.3f} s; ODE reaches " + ", ".join(
    f"{lv:g} at {t:.1f} s" for lv, t in zip(levels, t_sim_gt, strict=True))
      + f"; at the printed time |e1| is still {e_at_printed:.3f}")
assert np.isclose(t_sim_lt, time_to_reach(1.0, 2.0, g_lt, 1e-12), rtol=1e-5)
assert np.isclose(t_print_lt, -t_exact_lt)
assert all(np.isclose(t, time_to_reach(1.0, 2.0, g_gt, lv), rtol=1e-6)
           for t, lv in zip(t_sim_gt, levels, strict=True))
assert np.isinf(time_to_reach(1.0, 2.0, g_gt)) and t_sim_gt[-1] > 5 * t_print_gt

fig, ax = plt.subplots(figsize=(7, 3.6))
tt = np.linspace(0, 12, 600)
for gamma, style in ((g_gt, "-"), (g_lt, "--")):
    sol = solve_ivp(lambda t, y, g=gamma: -2.0 * signed_power(y, g), (0, 12), [1.0],
                    t_eval=tt, rtol=1e-10, atol=1e-14)
    ax.semilogy(sol.t, np.maximum(np.abs(sol.y[0]), 1e-16), style,
                label=f"ODE (5.12), γ = {gamma:.3f}")
ax.semilogy(np.arange(n + 1) * h, np.abs(on.e1[:, 0]), ":", label="robot x axis on the manifold "
            "(γ = 11/9, discrete)")
ax.axvline(t_print_gt, color="k", lw=0.8)
ax.text(t_print_gt + 0.1, 1e-9, "(5.14) as printed, γ = 11/9", fontsize=8)
ax.axvline(t_exact_lt, color="C1", lw=0.8)
ax.set(xlabel="time (s)", ylabel="|e1|", ylim=(1e-12, 2),
       title="Convergence on the manifold: finite time only for γ < 1")
ax.legend(fontsize=8)
plt.show()
claim("convergence time t = −(1/β) e1(0)^(1−q/p)/(1−q/p)", "eq. 5.14",
      f"{t_print_gt:.2f} s for γ = 11/9, β = 2, e1(0) = 1",
      f"∞ for γ = 11/9 (|e1| = {e_at_printed:.3f} at that time, 1e-4 after {t_sim_gt[-1]:.0f} s)"
      f"; for γ = 9/11 the time is {t_exact_lt:.2f} s = −(5.14)", "sign slip")
claim("finite-time convergence needs q/p > 1", "Proposition 1", "q/p > 1",
      "needs q/p < 1; for q/p ≥ 1 convergence is asymptotic", "does not hold (reversed)")
claim("errors converge to zero in finite time", "Lemma 2", "finite time",
      f"with the robot's γ = 11/9, |e1| = {np.abs(on.e1[-1]).max():.1e} m after 9 s, decaying "
      "like a power of t", "does not hold (asymptotic)")

# %% [markdown]
# The thesis chose $\gamma>1$ for a reason it does not state: the costates of the outer loop
# need $\partial\,\mathrm{sig}(e_1)^\gamma/\partial e_1 = \gamma|e_1|^{\gamma-1}$, singular at zero
# for $\gamma<1$. So the manifold it uses is not a terminal attractor; $\gamma = 11/9$ is a mildly
# nonlinear, slower-than-exponential sliding surface, and we keep it, since it is the robot's.
#
# ## 4. Without re-planning: figs 5.4–5.7
#
# The disturbed robot under the inner loop alone. As in the thesis, the solid curves are every
# sample and the markers the samples the outer loop sees (one in ten).

# %%
problem = sr.case_study()
d1, d2 = problem.d1, problem.d2
r_const = np.tile(sr.R_STAR, (n + 2, 1))
base = simulate(robot, tsm, r_const, r_const[: n + 1], np.zeros((2, 2)), d1, d2)
zero_dr = np.zeros((problem.n_slow, 2))
assert np.allclose(base.e1, problem.rollout(zero_dr).e1, atol=1e-12)   # library paths agree
k = np.arange(n + 1)
fig, axes = plt.subplots(2, 2, figsize=(12, 6.5), sharex=True)
for i, ax_name in enumerate("xy"):
    for row, (y, lab) in enumerate(((base.e1[:, i], f"position error e{ax_name} (m)"),
                                    (base.x2[:, i], f"velocity v{ax_name} (m/s)"))):
        ax = axes[row, i]
        ax.plot(k, y, label="every sample")
        ax.plot(k[::10], y[::10], "o", ms=3, label="outer-loop samples")
        ax.set_ylabel(lab)
        ax.set_title(f"Fig. 5.{4 + i + 2 * row} of the thesis, reproduced (simulated robot)",
                     fontsize=9)
        ax.legend(fontsize=8)
for ax in axes[1]:
    ax.set_xlabel("samples (0.03 s/sample)")
plt.tight_layout()
plt.show()
steady = np.abs(base.e1[-34:]).mean(axis=0)
print(f"mean |e1| over the last second without re-planning: {steady.round(4)} m; peak speed "
      f"{np.abs(base.x2).max(axis=0).round(3)} m/s (rim limit {RIM_SPEED_LIMIT:.3f})")
assert steady.min() > 0.02   # the disturbance leaves a steady error, as in the thesis
assert np.abs(base.x2).max() < RIM_SPEED_LIMIT

# %% [markdown]
# Like the thesis's robot, ours is stable without the outer loop but keeps a steady position
# error of about 5 cm: the bias in $d$ is not something the TSM law, designed for the exact
# model, can remove.
#
# ## 5. The outer loop
#
# **What is being optimised.** The controller now tracks $r_k = r^*_k + \Delta r_\zeta$ (5.25):
# it sees $\varepsilon_1 = x_1 - r$, $\varepsilon_2 = x_2 - (r_{k+1}-r_k)/h$ (5.26). Written in the
# original errors $e = x - r^*$ the closed loop is
#
# $$ e_{1,k+1} = e_{1,k} + he_{2,k} + d_1,\qquad e_{2,k+1} = e_{2,k} + \varphi(\varepsilon_{1,k},
# \varepsilon_{2,k}) + d_2,$$
# $$ \varepsilon_{1,k} = e_{1,k} - \Delta r(k),\qquad \varepsilon_{2,k} = e_{2,k} -
# \frac{\Delta r(k+1) - \Delta r(k)}{h},$$
#
# with $\varphi = \beta\,\mathrm{sig}(\varepsilon_1)^\gamma - \beta\,\mathrm{sig}(\varepsilon_1 +
# h\varepsilon_2)^\gamma - \alpha_1\mathrm{sig}(s)^a - \alpha_2\mathrm{sig}(s)^b$ — the same as
# (5.29), and free of $r^*$. The cost is $J = \sum_{k=0}^{N} e_{1,k}^\mathsf{T}e_{1,k}$ on the
# original error (5.30; the case study writes it per sample, eq. 5.47, which is what fig. 5.12
# accumulates, so that is the $J$ used throughout). The decision is the 30 held offsets per axis.
#
# **Costates.** Write $P = \partial\varphi/\partial\varepsilon_1$ and $-Q =
# \partial\varphi/\partial\varepsilon_2$. The backward recursion (5.35),
#
# $$\lambda_{1,k} = 2e_{1,k} + \lambda_{1,k+1} + P_k\lambda_{2,k+1},\qquad
# \lambda_{2,k} = h\lambda_{1,k+1} + (1-Q_k)\lambda_{2,k+1},\qquad \lambda_N = (2e_{1,N}, 0),$$
#
# is exactly the adjoint of this loop (with $\mu = 1$), so it gives the exact gradient. Each
# transition depends on the offset of its own sample (through $\varepsilon_1$ and
# $\varepsilon_2$) and on the next one (through $\varepsilon_2$):
#
# $$\frac{\partial J}{\partial\Delta r_\zeta} = \sum_{k:\,\zeta(k)=\zeta}\lambda_{2,k+1}\Big(-P_k -
# \frac{Q_k}{h}\Big) + \sum_{k:\,\zeta(k+1)=\zeta}\lambda_{2,k+1}\frac{Q_k}{h}.$$
#
# **The printed stationarity.** The thesis sets
# $\partial H_\zeta/\partial\Delta r_\zeta = 2e_{1,\zeta} - \lambda_{2,\zeta+1}/h = 0$ (5.36)
# and solves for $\Delta r_\zeta = -\varepsilon_{1,\zeta} +
# \lambda_{2,\zeta+1}/(2h)$ (5.37). That differentiates one Hamiltonian only. But $\Delta r_\zeta$
# enters (5.29) through a second difference, so it also appears in $H_{\zeta-1}$ and $H_{\zeta-2}$,
# and under the hold of Remark 4 it acts on every sample of its period: the complete condition is
# the gradient above. We check the recursion against finite differences, compare the printed
# condition with it, and test the rearrangement (5.38)–(5.39) of the proof of Theorem 5.2.1.

# %%
rng = np.random.default_rng(5)
dr_test = 0.05 * rng.standard_normal((problem.n_slow, 2))
grad = problem.gradient(dr_test)
picks = [(0, 0), (1, 1), (7, 0), (15, 1), (29, 0)]
fd = []
for z, i in picks:
    step = np.zeros_like(dr_test)
    step[z, i] = 1e-6
    fd.append((problem.cost(dr_test + step) - problem.cost(dr_test - step)) / 2e-6)
fd_gap = max(abs(grad[p] - f) for p, f in zip(picks, fd, strict=True)) / max(map(abs, fd))

ro0 = problem.rollout(zero_dr)
_, lam2_0, _, _ = problem.costates(ro0, tau=0.05)
printed_g = problem.thesis_stationarity(ro0, lam2_0)
exact_g = problem.gradient(zero_dr)
corr = np.corrcoef(printed_g.ravel(), exact_g.ravel())[0, 1]
first_printed = (-ro0.eps1[0] + lam2_0[1] / (2 * h))

# (5.38): substitute (5.36) into (5.35) and solve for λ1_{ζ+1}; which A is right?
e1v, e2v, l1n, l2n = rng.uniform(-1, 1, (4, 1000))
P, Q = tsm.jacobian(e1v, e2v)
lam1 = 2 * e1v + l1n + P * l2n          # (5.35) with 2ε1 + 2Δr = 2e1
lam1 = lam1 - 2 * e1v + l2n / h          # ... and 2ε1 + 2Δr = λ2_{ζ+1}/h from (5.36)
res_printed = np.abs(l1n - (lam1 - (1 / h - P) * l2n)).max()
res_fixed = np.abs(l1n - (lam1 - (1 / h + P) * l2n)).max()
print(f"costate gradient vs central differences (5 entries): relative gap {fd_gap:.1e}")
print(f"at Δr = 0: correlation of the printed ∂H/∂Δr (5.36) with the exact ∂J/∂Δr: {corr:+.3f}")
print(f"(5.37) at the first outer step asks for Δr_0 = {first_printed.round(1)} m")
print(f"(5.38) with A as printed (1/h − P): residual {res_printed:.2e}; with A = 1/h + P: "
      f"{res_fixed:.1e}")
assert fd_gap < 1e-6 and abs(corr) < 0.3 and res_fixed < 1e-9 and res_printed > 0.1
claim("A = 1/h − βγε1^(γ−1) + βγ(ε1+hε2)^(γ−1) + (…)βγε1^(γ−1)", "eq. 5.39", "as printed",
      "A = 1/h + P: the three terms after 1/h have the wrong sign (residual "
      f"{res_printed:.0e} vs {res_fixed:.0e})", "sign slip")
claim("the proof refers to the system (5.44) for its equilibrium", "eqs. 5.41–5.42",
      "(5.44)", "the costate relations are (5.38); (5.44) is derived afterwards from them",
      "index slip")
claim("stationarity ∂H_ζ/∂Δr_ζ = 2ε1 + 2Δr − λ2/h = 0", "eq. 5.36", "optimality condition",
      f"misses Δr's terms in H_(ζ−1), H_(ζ−2) and in its period; correlation with the exact "
      f"gradient {corr:+.2f}", "incomplete; corrected")

# %% [markdown]
# The costate recursion is right — run at the inner rate it matches finite differences to
# round-off — but the
# printed stationarity condition is not the gradient: at $\Delta r = 0$ it is uncorrelated with
# it, and its solution (5.37) asks for opening offsets of $-60$ to $-70$ m, because
# $\lambda_2/(2h)$ with $h = 0.03$ s dwarfs everything else. The sign slip in (5.39) does not
# change the printed algorithm (it only enters the stability argument), but it invalidates the
# "$A=0$" case analysis built on it.
#
# **Solving forward and backward together.** The thesis does not say how the forward states and
# the backward costates, which depend on each other, are computed. The natural scheme is a
# *sweep*: simulate forward with the current offsets, run the costates backward, update every
# offset, repeat until the offsets stop moving. We try three updates, all in
# `setpoint_replanning`, and each must either converge or raise `SweepDidNotConverge`:
#
# 1. the printed update (5.37), at full step and relaxed to 10 % and 1 % of it;
# 2. a fixed step on the complete gradient, $\Delta r \leftarrow \Delta r - \tfrac{1}{2\cdot
#    10}\,\partial J/\partial\Delta r$ (the thesis's step size, scaled by the ten samples each
#    offset covers), with and without the guard $\mu$ of (5.34) ($\tau = 0.05$);
# 3. a quasi-Newton step (scipy's L-BFGS-B) on the same costate gradient, stopping when
#    $\max|\partial J/\partial\Delta r| < 10^{-6}$.
#
# The reference is the **true optimum**: the same $J$, plant, controller and disturbance as a
# nonlinear program over the 60 offsets, the loop unrolled symbolically in CasADi and solved by
# IPOPT, status checked, and its $J$ re-simulated. The pipeline `replanning_study` runs them all.

# %%
study = read_json("data/replanning/replanning.json", "pipelines")
timing = read_json("data/replanning/timing.json", "pipelines")
main = study["cases"]["main"]
J_none, J_sweep, J_rh, J_nlp = (main[k]["cost"] for k in ("none", "sweep", "receding", "nlp"))
thesis_runs = main["thesis_update"]
fixed = main["fixed_step"]

fig, ax = plt.subplots(figsize=(8, 4))
for rel, run in thesis_runs.items():
    hist = np.array(run["history"], dtype=float)
    ax.semilogy(np.arange(1, len(hist) + 1), hist, "x-",
                label=f"printed (5.37), relaxation {rel}: diverges at iteration "
                      f"{run['iterations']}")
for label, run in fixed.items():
    ax.semilogy(np.arange(1, len(run["history"]) + 1), np.array(run["history"], dtype=float),
                label=f"fixed step on ∂J/∂Δr, {label}: "
                      f"{'converged' if run['converged'] else 'not converged'}")
ax.semilogy(np.arange(1, len(main["sweep"]["history"]) + 1), main["sweep"]["history"],
            label=f"quasi-Newton sweep: {main['sweep']['iterations']} iterations")
ax.axhline(J_nlp, color="k", ls="--", lw=0.8, label=f"IPOPT optimum J = {J_nlp:.4f}")
ax.set(xlabel="iteration (function evaluation for L-BFGS)", ylabel="J (m²)", ylim=(4, 1e4),
       title="Forward–backward sweeps on the robot case")
ax.legend(fontsize=7)
plt.show()
for rel, run in thesis_runs.items():
    print(f"printed update, relaxation {rel}: {run['message']}")
g = fixed["guarded"]
print(f"fixed step, guarded: J = {g['history'][-1]:.4f} after {g['iterations']} iterations, "
      f"still moving by {g['residual']:.1e}; unguarded: stopped at iteration "
      f"{fixed['exact']['iterations']}")
print(f"quasi-Newton sweep J = {J_sweep:.6f}, IPOPT J = {J_nlp:.6f} (from the sweep's answer "
      f"{main['nlp']['cost_from_sweep_start']:.6f}); "
      f"gap {main['sweep']['gap_to_nlp_percent']:.1e} %")
first_step = {lab: 0.5 * np.abs(problem.gradient(zero_dr, tau)).max() / problem.period
              for lab, tau in (("unguarded", None), ("guarded", 0.05))}
print("largest first fixed step: " + ", ".join(f"{k_} {v:.2f} m" for k_, v in first_step.items()))
assert first_step["unguarded"] > 5 * first_step["guarded"]
assert not any(run["converged"] for run in thesis_runs.values())
assert not g["converged"] and g["history"][-1] < 1.05 * J_nlp
assert abs(J_sweep / J_nlp - 1) < 1e-6 and J_nlp <= J_sweep * (1 + 1e-9)
assert abs(main["nlp"]["cost_from_sweep_start"] / J_nlp - 1) < 1e-6
claim("the update Δr = −ε1 + λ2/(2h) optimises J", "eq. 5.37, Thm 5.2.1", "optimises",
      "every sweep with it diverges (full step, 10 %, 1 %)", "does not hold")

# %% [markdown]
# The printed update diverges at every relaxation: each step sends the set-point tens of metres
# away, the sliding variable leaves the reaching law's region of contraction (Sec. 2) and the
# simulation overflows. A fixed step on the complete gradient descends but crawls (the first
# offsets are far more sensitive than the late ones); without the guard $\mu$ its first step,
# inflated by $|s|^{a-1}$ wherever the loop passes close to the manifold, is several times
# larger and the next simulation overflows — the guard is what keeps it finite. The
# quasi-Newton sweep converges, and to the optimum IPOPT finds from a different start, to round-off:
# with the complete stationarity condition, the Hamiltonian loop **is** the optimal solution.
#
# **An online version.** The sweep needs the whole disturbance in advance. The receding-horizon
# loop does not: at each outer sample it estimates $d_1, d_2$ as their mean over the last period
# (the measured state minus the model's one-step prediction), holds that estimate over a window
# of three outer periods, sweeps the window (quasi-Newton, warm-started from the previous plan)
# and applies the first offset. Because the controller's $\varepsilon_2$ at the last sample of a
# period already uses the *next* offset, that one is committed and pinned in the following
# window; so the applied sequence is one the full problem could have chosen, and its $J$ can be
# compared with the optimum on equal terms.
#
# ## 6. With re-planning: figs 5.8–5.12
#
# We re-simulate the robot with the offsets the pipeline found (the sweep's, equal to the
# optimum's, and the receding loop's) and check that the costs agree with the stored ones.

# %%
dr_opt = np.array(main["sweep"]["dr"])
dr_rh = np.array(main["receding"]["dr"])
opt = problem.rollout(dr_opt)
rh = problem.rollout(dr_rh)
capped = problem.rollout(np.array(main["nlp_speed_limited"]["dr"]))
assert np.isclose(problem.cost(dr_opt), J_sweep, rtol=1e-8)
assert np.isclose(problem.cost(dr_rh), J_rh, rtol=1e-8)
assert np.allclose(rh.e1, np.array(main["receding"]["e1"]), atol=1e-8)
s_orig = base.s
s_opt = tsm.manifold(opt.eps1, opt.eps2)
fig, axes = plt.subplots(1, 2, figsize=(12, 3.8))
for i, ax_name in enumerate("xy"):
    ax = axes[i]
    ax.plot(k[:-1], s_orig[:, i], label=f"s{ax_name}, set-point r*")
    ax.plot(k[:-1], s_opt[:, i], "--", label=f"s{ax_name}, re-planned set-point (optimal)")
    ax.set(xlabel="samples (0.03 s/sample)", ylabel=f"s{ax_name}",
           title=f"Fig. 5.{8 + i} of the thesis, reproduced (simulated robot)")
    ax.set_yscale("symlog", linthresh=1e-2)
    ax.legend(fontsize=8)
plt.tight_layout()
plt.show()

fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
for i, ax_name in enumerate("xy"):
    ax = axes[i]
    ax.plot(k, base.e1[:, i], label="original set-point")
    ax.plot(k, opt.e1[:, i], "--", label="re-planned (optimal sweep = IPOPT)")
    ax.plot(k, rh.e1[:, i], ":", label="re-planned online (receding horizon)")
    ax.plot(k, capped.e1[:, i], "-.", label="optimal with the robot's speed limit")
    ax.set(xlabel="samples (0.03 s/sample)", ylabel=f"position error e{ax_name} (m)",
           title=f"Fig. 5.{10 + i} of the thesis, reproduced")
    ax.legend(fontsize=8)
ax = axes[2]
for e, lab, st in ((base.e1, "original", "-"), (opt.e1, "optimal", "--"), (rh.e1, "online", ":"),
                   (capped.e1, "optimal, speed-limited", "-.")):
    ax.plot(k, np.cumsum((e ** 2).sum(axis=1)), st, label=lab)
ax.set(xlabel="samples (0.03 s/sample)", ylabel="J accumulated (m²)",
       title="Fig. 5.12 of the thesis, reproduced")
ax.legend(fontsize=8)
plt.tight_layout()
plt.show()


def settle(e1, level=0.1):
    """First sample after which |e1| stays below level, per axis."""
    out = []
    for col in np.abs(e1).T:
        above = np.nonzero(col > level)[0]
        out.append(int(above[-1] + 1) if len(above) else 0)
    return np.array(out)


set_base, set_opt, set_rh = settle(base.e1), settle(opt.e1), settle(rh.e1)
tail = {name: np.abs(e[-34:]).mean(axis=0) for name, e in
        (("none", base.e1), ("optimal", opt.e1), ("online", rh.e1))}
start_gain = np.abs(s_opt[0]) / np.abs(s_orig[0])
overshoot = opt.e1.max(axis=0)
print(f"largest positive error (overshoot) with the optimal offsets: {overshoot.round(3)} m; "
      f"original {base.e1.max(axis=0).round(3)}, speed-limited {capped.e1.max(axis=0).round(3)}")
assert np.all(overshoot > 0.1) and np.all(base.e1.max(axis=0) <= 0)
print(f"samples until |e1| stays below 0.1 m (x, y): original {set_base}, optimal {set_opt}, "
      f"online {set_rh}")
print("mean |e1| over the last second (m): " + "; ".join(
    f"{k_}: {v.round(4)}" for k_, v in tail.items()))
print(f"|s| at the first sample, re-planned / original: {start_gain.round(2)}")
print(f"J: original {J_none:.3f}, optimal {J_nlp:.3f} ({100 * (1 - J_nlp / J_none):.0f} % "
      f"lower), online {J_rh:.3f}")
assert np.all(set_opt < set_base) and np.all(set_rh < set_base)
assert np.all(tail["optimal"] < 0.5 * tail["none"]) and np.all(tail["online"] < tail["none"])
assert np.all(start_gain > 1) and J_nlp < J_rh < J_none
claim("with re-planning the robot converges faster", "Sec. 5.3, figs 5.10–5.11", "faster",
      f"|e1| < 0.1 m from sample {set_opt.tolist()} (optimal), {set_rh.tolist()} (online) "
      f"instead of {set_base.tolist()}", "holds")
claim("J is lower with re-planning", "fig. 5.12", "lower",
      f"{J_none:.2f} → {J_nlp:.2f} m² (optimal), {J_rh:.2f} m² (online)", "holds")
claim("the re-planned set-point enlarges the feedback error at the start", "fig. 5.8",
      "larger |s| early", f"|s_0| × {start_gain.min():.1f} to {start_gain.max():.1f}", "holds")
claim("x tracks r* under disturbance with re-planning", "Theorem 5.2.1", "x → r*",
      f"mean |e1| over the last second {tail['optimal'].round(4).tolist()} m (optimal), "
      f"{tail['online'].round(4).tolist()} (online) vs {tail['none'].round(4).tolist()}",
      "holds approximately (not exactly zero)")

# %% [markdown]
# Qualitatively everything the thesis reports appears: at the start the re-planned set-point
# pushes the target further away, the sliding variable is larger and the robot accelerates
# harder; it reaches the target sooner, the steady error left by the bias is compensated, and J
# accumulates more slowly. Two things the thesis does not show come with it. The unconstrained
# optimum overshoots the target by tens of centimetres and then rings at the hold period: every
# jump of the held offset is a jump of $r$, which the controller's $\varepsilon_2 = x_2 -
# (r_{k+1}-r_k)/h$ turns into a spike of the sliding variable (the spikes of figs 5.8–5.9 here).
# And it gets there at speeds the robot cannot reach (Sec. 7).
#
# Theorem 5.2.1's "$x \to r^*$" holds in the sense that the remaining error is a fraction of a
# millimetre (optimal) or about a centimetre (online) rather than 5 cm; it is not zero, since
# the sinusoidal part of the disturbance cannot be cancelled by a set-point that only changes
# every 0.3 s.
#
# ## 7. The comparison, and what the optimum asks of the robot
#
# $J$ (5.30) weighs only the position error. Nothing stops the optimum from asking for a very
# large opening offset, and it does: its first offset is about 3 m beyond a 1 m move, and the
# resulting speed is far beyond what the Robotino's motors can deliver. We therefore add one row
# that neither the thesis nor the other methods have: the NLP with the path constraint
# $|v_k| \le$ the rim speed at the motors' rated speed (Table 5.1).

# %%
lim = main["nlp_speed_limited"]
tmain = timing["seconds_per_outer_step"]["main"]
peak_opt = np.abs(opt.e2).max(axis=0)
rows = ["| method | J (m²) | vs IPOPT optimum | peak speed (m/s) | time per outer step |",
        "|---|---|---|---|---|",
        f"| no re-planning | {J_none:.4f} | {100 * (J_none / J_nlp - 1):+.0f} % | "
        f"{np.abs(base.x2).max():.2f} | — |",
        "| printed update (5.37), swept | diverges | — | — | — |",
        f"| Hamiltonian sweep, complete stationarity (quasi-Newton) | {J_sweep:.4f} | "
        f"{main['sweep']['gap_to_nlp_percent']:+.1e} % | {peak_opt.max():.2f} | "
        f"{1e3 * tmain['sweep']:.0f} ms (amortised) |",
        f"| Hamiltonian loop, receding horizon (online), numpy | {J_rh:.4f} | "
        f"{main['receding']['gap_to_nlp_percent']:+.2f} % | {np.abs(rh.e2).max():.2f} | "
        f"{1e3 * tmain['receding']:.1f} ms median, {1e3 * tmain['receding_max']:.0f} ms max |",
        f"| same, window J and gradient compiled by CasADi | "
        f"{main['receding_compiled']['cost']:.4f} | "
        f"{main['receding_compiled']['gap_to_nlp_percent']:+.2f} % | {np.abs(rh.e2).max():.2f} | "
        f"**{1e3 * tmain['receding_compiled']:.2f} ms** median, "
        f"{1e3 * tmain['receding_compiled_max']:.1f} ms max |",
        f"| IPOPT optimum (CasADi NLP) | {J_nlp:.4f} | 0 | {peak_opt.max():.2f} | "
        f"{1e3 * tmain['nlp']:.0f} ms (amortised) |",
        f"| IPOPT optimum with speed ≤ {lim['speed_limit']:.3f} m/s | {lim['cost']:.4f} | "
        f"{100 * (lim['cost'] / J_nlp - 1):+.0f} % | ≤ {lim['speed_limit']:.2f} | "
        f"{1e3 * tmain['nlp_speed_limited']:.0f} ms (amortised) |"]
display(Markdown("\n".join(rows)))
m = timing["machine"]
print(f"times measured in the pipeline's run on {m['cpu_count']} shared cores ({m['machine']}), "
      f"BLAS threads {timing['blas_threads']}; amortised = solve time / 30 outer steps")
assert main["receding_compiled"]["same_as_numpy"]
assert J_nlp <= min(J_sweep, J_rh, J_none) * (1 + 1e-9) and lim["cost"] < J_none
gain_free, gain_lim = 1 - J_nlp / J_none, 1 - lim["cost"] / J_none
print(f"J lowered by {100 * gain_free:.0f} % without a speed limit, by {100 * gain_lim:.0f} % "
      "with the robot's")
assert gain_lim < 0.5 * gain_free
assert peak_opt.max() > 5 * RIM_SPEED_LIMIT
gap_rh = main["receding"]["gap_to_nlp_percent"]
t_online = tmain["receding_compiled"]
claim("outer step ≤ 1 ms (issue's target)", "benchmark", "—",
      f"online loop {1e3 * t_online:.2f} ms median per outer step compiled, "
      f"{1e3 * tmain['receding']:.0f} ms in numpy", "met" if t_online <= 1e-3 else "not met")
claim("J within 5 % of the NLP optimum (issue's target)", "benchmark", "—",
      f"sweep {main['sweep']['gap_to_nlp_percent']:.0e} %, online {gap_rh:.2f} % (nominal "
      f"disturbance; {study['cases']['size_4']['receding']['gap_to_nlp_percent']:.1f} % at 4×)",
      "met at nominal size" if gap_rh <= 5 else "not met (online)")

# %% [markdown]
# **Benchmark.** On $J$ the Hamiltonian loop does well: the full-horizon sweep equals the optimum
# and the online loop, which must estimate the disturbance as it goes, stays within 1 % of it in
# the main case. On time, the numpy loop is far from the 1 ms target: each sweep simulates the
# loop and its costates sample by sample, paying the interpreter's overhead on a dozen tiny array
# operations per sample, and L-BFGS needs tens of sweeps per window. Evaluating the window's $J$
# and gradient with a CasADi function instead (the same loop; the gradient by reverse-mode
# differentiation, which is the adjoint recursion, checked equal to (5.35) in the tests) gives the
# same offsets and brings the outer step to the figure in bold — close to the target but, on this
# shared machine, not under it; what remains is scipy's L-BFGS bookkeeping and the tens of calls
# per window. One set-up detail mattered more than either: with OpenBLAS's default threads, a
# window sweep ran some 40 times slower on the two shared cores, so the pipeline runs
# single-threaded. IPOPT on the full horizon is, amortised, in the same range as the sweep: it is
# not an online method, but it is not slow either.
#
# The speed-limited optimum tells the sobering part: within the robot's physical limit,
# re-planning still lowers $J$, but by far less than the unconstrained three quarters (the
# figure printed above). The thesis's robot, whose motors bound its speed, could not have
# followed the unconstrained optimum either; a practical outer loop needs the bound in its
# problem, which (5.30) does not have.
#
# ## 8. Sensitivity to the disturbance and to the outer rate

# %%
def row(case):
    c = study["cases"][case]
    t = timing["seconds_per_outer_step"][case]
    return (f"| {c['none']['cost']:.3f} | {c['sweep']['cost']:.3f} | {c['receding']['cost']:.3f} "
            f"| {c['nlp']['cost']:.3f} | {c['receding']['gap_to_nlp_percent']:.2f} % | "
            f"{1e3 * t['receding_compiled']:.2f} ms | {1e3 * t['nlp']:.0f} ms |")


head = ("| J none | J sweep | J online | J IPOPT | online vs IPOPT | online step (compiled) "
        "| IPOPT / step |"
        "\n|---|---|---|---|---|---|---|---|")
size_case = {s: "main" if s == 1.0 else f"size_{s:g}" for s in study["sizes"]}
per_case = {p: "main" if p == 10 else f"period_{p}" for p in study["periods"]}
display(Markdown("**Disturbance size** (outer period 10 samples)\n\n| size " + head + "\n"
                 + "\n".join(f"| {s:g} " + row(c) for s, c in size_case.items())))
display(Markdown("**Outer period** (disturbance size 1)\n\n| period (samples) " + head + "\n"
                 + "\n".join(f"| {p} " + row(c) for p, c in per_case.items())))
for c in study["cases"].values():
    assert c["nlp"]["cost"] <= min(c["sweep"]["cost"], c["receding"]["cost"]) * (1 + 1e-9)
    assert abs(c["sweep"]["gap_to_nlp_percent"]) < 1e-4
    assert not any(r["converged"] for r in c["thesis_update"].values())
    assert c["receding"]["fallbacks"] == 0
nlp_by_period = [study["cases"][per_case[p]]["nlp"]["cost"] for p in study["periods"]]
gaps_size = [study["cases"][size_case[s]]["receding"]["gap_to_nlp_percent"]
             for s in study["sizes"]]
assert all(a < b for a, b in zip(nlp_by_period, nlp_by_period[1:], strict=False))
assert gaps_size[-1] > gaps_size[0]
assert nlp_by_period[0] < 0.8 * nlp_by_period[1]
print("online gap to the optimum by size: " + ", ".join(
    f"{s:g}: {g_:.2f} %" for s, g_ in zip(study["sizes"], gaps_size, strict=True)))
claim("outer loop at one tenth of the inner rate (multi-rate, for the hardware)",
      "Sec. 5.3, Remark 4", "one tenth", "the slower the outer loop, the higher the optimum: J "
      + ", ".join(f"{v:.2f}" for v in nlp_by_period) + f" for periods {study['periods']}",
      "cost of the choice quantified")

# %% [markdown]
# The faster the outer loop, the lower the optimum, since the offsets can shape the transient
# more finely: halving the thesis's period lowers the optimal $J$ by another third. The sweep
# matches the optimum in every case. The online loop's gap grows with the
# disturbance: its estimate lags by one period and ignores the sinusoid's future, and at four
# times the nominal size it exceeds the 5 % target. The printed update diverges in every case.
#
# ## Claims checked

# %%
display(Markdown(claims.markdown()))

# %% [markdown]
# ## What this chapter adds
#
# - A documented simulated robot standing in for the Robotino, and the thesis's discrete TSM loop
#   as a tested library controller with validated odd-ratio exponents and input gain.
# - The convergence-time formula (5.14) corrected: its sign slip reverses the condition for
#   finite time, and the robot's $\gamma = 11/9$ converges only asymptotically; the reaching
#   law's chattering band and its region of contraction, which the thesis does not give.
# - The costate recursion (5.35) shown to be the exact adjoint; the printed stationarity
#   condition (5.36) shown incomplete and its update (5.37) divergent; the sign slip in (5.39).
# - Well-founded ways to solve states and costates together — a quasi-Newton forward–backward
#   sweep that reaches the optimum, and an online receding-horizon loop within about 1 % of it —
#   each reporting non-convergence rather than returning a half-converged offset.
# - The true optimum of the same problem by CasADi/IPOPT, a speed-limited optimum showing what
#   the robot could really gain, and the sensitivity to disturbance size and outer-loop rate.
