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
import numpy as np

from ftcbook.book.claims import ClaimsTable
from ftcbook.book.manifest import read_json
from ftcbook.book.tables import show_table
from ftcbook.replanning import figures, study
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.holonomic_robot import RIM_SPEED_LIMIT, HolonomicRobot
from ftcbook.replanning.problem import case_study

claims = ClaimsTable("thesis")
robot, tsm = HolonomicRobot(), DiscreteTSM()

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
show_table(study.parameter_rows(tsm, robot), ["quantity", "value", "where from"])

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
from ftcbook.replanning.discrete_tsm import reaching_band, reaching_limit

gap_522 = study.reaching_law_gap(robot, tsm)
on = study.start_on_manifold(robot, tsm)
band, limit, s_on_max = reaching_band(tsm), reaching_limit(tsm), np.abs(on.s).max()
grow = study.reaching_growth(tsm, 1.05 * limit, steps=4)
print(f"(5.22) on a moving set-point: largest gap {gap_522:.1e}")
print(f"started on the manifold (s0 = {np.abs(on.s[0]).max():.0e}): |s| reaches {s_on_max:.3e}; "
      f"predicted band {band:.3e}")
print(f"reaching law contracts only for |s| < {limit:.1f}; from 1.05 x that: |s| = "
      + ", ".join(f"{g:.0f}" for g in grow))
claims.add("s_{k+1} − s_k = −(α1 s^a + α2 s^b) with the control (5.17)", "eq. 5.22", "holds",
           f"holds to {gap_522:.0e} (moving set-point, exact model)", "holds",
           evidence=gap_522 < 1e-12)
claims.add("after reaching, the states stay on the manifold, s = 0", "eq. 5.20", "s = 0",
           f"|s| settles in a band of {band:.1e} (the discrete law with a < 1 overshoots zero); "
           f"simulated {s_on_max:.1e}", "holds only up to a band",
           evidence=band / 2 < s_on_max <= band * 1.001)
claims.add("the TSM loop is globally asymptotically stable", "Lemma 2, p. 85", "global",
           f"(5.22) contracts only for |s| < {limit:.0f} with our gains (α2|s|^(b−1) < 2); "
           "beyond, |s| grows without bound", "does not hold globally",
           evidence=np.all(np.diff(grow) > 0))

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
from ftcbook.replanning.discrete_tsm import convergence_time_printed, time_to_reach

g_lt, g_gt = 9 / 11, tsm.gamma
t_exact_lt, t_sim_lt = time_to_reach(1.0, 2.0, g_lt), study.ode_hit_time(g_lt, 1e-12)
t_print_lt, t_print_gt = (convergence_time_printed(1.0, 2.0, g) for g in (g_lt, g_gt))
levels = [1e-1, 1e-2, 1e-3, 1e-4]
t_sim_gt = [study.ode_hit_time(g_gt, lv) for lv in levels]
e_at_printed = study.manifold_error(t_print_gt, g_gt)
print(f"γ = 9/11: exact {t_exact_lt:.4f} s, ODE to 1e-12: {t_sim_lt:.4f} s, printed (5.14) "
      f"{t_print_lt:.4f} s")
print(f"γ = 11/9: printed (5.14) {t_print_gt:.3f} s; ODE reaches " + ", ".join(
    f"{lv:g} at {t:.1f} s" for lv, t in zip(levels, t_sim_gt, strict=True))
      + f"; at the printed time |e1| is still {e_at_printed:.3f}")
assert np.isclose(t_sim_lt, time_to_reach(1.0, 2.0, g_lt, 1e-12), rtol=1e-5)
assert np.isclose(t_print_lt, -t_exact_lt)
assert np.allclose(t_sim_gt, [time_to_reach(1.0, 2.0, g_gt, lv) for lv in levels], rtol=1e-6)
assert np.isinf(time_to_reach(1.0, 2.0, g_gt)) and t_sim_gt[-1] > 5 * t_print_gt
fig = figures.convergence_on_manifold(on, robot.h, (g_gt, g_lt), t_print_gt, t_exact_lt)

# %% [markdown]
# For $\gamma = 9/11$ the ODE reaches $10^{-12}$ at the closed-form time, which is minus the
# printed (5.14). For the robot's $\gamma = 11/9$ each further decade of $|e_1|$ takes longer
# than the one before: the curve bends away from every vertical line, and the robot's discrete
# loop, started on the manifold, follows the continuous curve.

# %%
claims.add("convergence time t = −(1/β) e1(0)^(1−q/p)/(1−q/p)", "eq. 5.14",
           f"{t_print_gt:.2f} s for γ = 11/9, β = 2, e1(0) = 1",
           f"∞ for γ = 11/9 (|e1| = {e_at_printed:.3f} at that time, 1e-4 after "
           f"{t_sim_gt[-1]:.0f} s); for γ = 9/11 the time is {t_exact_lt:.2f} s = −(5.14)",
           "sign slip", evidence=np.isclose(t_print_lt, -t_exact_lt))
claims.add("finite-time convergence needs q/p > 1", "Proposition 1", "q/p > 1",
           f"needs q/p < 1: from e1(0) = 1 the time is {t_exact_lt:.2f} s for 9/11, infinite "
           f"for 11/9 (each decade slower: {', '.join(f'{t:.1f}' for t in t_sim_gt)} s)",
           "does not hold (reversed)",
           evidence=np.isfinite(t_exact_lt) and np.isinf(time_to_reach(1.0, 2.0, g_gt)))
e1_end = np.abs(on.e1[-1]).max()
claims.add("errors converge to zero in finite time", "Lemma 2", "finite time",
           f"with the robot's γ = 11/9, |e1| = {e1_end:.1e} m after 9 s, decaying like a power "
           "of t", "does not hold (asymptotic)", evidence=e1_end > 1e-6)

# %% [markdown]
# The thesis chose $\gamma>1$ for a reason it does not state: the costates of the outer loop
# need $\partial\,\mathrm{sig}(e_1)^\gamma/\partial e_1 = \gamma|e_1|^{\gamma-1}$, singular at zero
# for $\gamma<1$. So the manifold it uses is not a terminal attractor; $\gamma = 11/9$ is a mildly
# nonlinear, slower-than-exponential sliding surface, and we keep it, since it is the robot's.
#
# ### The inner loop's gains, proved
#
# The inner loop has no matrix to test: its stability is that of two scalar maps, each a
# per-step ratio. Off the manifold the reaching law (5.22) multiplies $s$ by $r(s) = 1 -
# \alpha_1|s|^{a-1} - \alpha_2|s|^{b-1}$; on it, $e_1$ is multiplied by $1 - h\beta|e_1|^{\gamma-1}$
# (the discrete form of (5.12)). A step shrinks the variable exactly when $|r| < 1$, the Schur
# condition of the $1\times1$ matrix $[r]$. Each ratio is enclosed in Arb balls (every rounding
# of the powers counted) and both ends of the enclosure go to `rigor.prove_schur_stable`; the
# verdict is proved or refuted only when both ends agree, and then it holds for the exact ratio.
# Two hand arguments turn points into ranges. $\alpha_1 s^{a-1} + \alpha_2 s^{b-1}$ is a sum of
# two exponentials of $\log s$, hence convex in $\log s$ and positive, so $0 < 1 - r < 2$ at two
# values of $|s|$ proves it between them: the reaching law contracts on the whole range from
# twice the band of Sec. 2 to $0.99$ times its limit (the runs start at $|s| \le 2$, well
# inside). And $h\beta|e_1|^{\gamma-1}$ grows with $|e_1|$, so the manifold's ratio proved at
# $|e_1| = 1$ m holds below it, while it tends to 1 as $e_1 \to 0$: contraction without a
# uniform rate, the asymptotic convergence of Sec. 3. At $1.05$ times the limit the ratio must
# be refuted: there $|s|$ grows, the failure of "globally asymptotically stable".

# %%
from flint import arb, fmpq

from ftcbook import rigor
from ftcbook.rigor.verdict import arb_bounds


def ratio_ends(x, terms):
    """Floats enclosing 1 - sum c x^(n/m) over terms (c, n, m), x > 0, from Arb balls."""
    return arb_bounds(1 - sum((arb(c) * arb(x) ** arb(fmpq(n, m)) for c, n, m in terms), arb(0)))

# %% [markdown]
# The two ratios as lists of terms $(c, n, m)$ for $c\,x^{n/m}$, and the four points at which
# each is decided (the band and the limit are those computed in Sec. 2):

# %%
reach = [(tsm.alpha1, tsm.n1 - tsm.m1, tsm.m1), (tsm.alpha2, tsm.n2 - tsm.m2, tsm.m2)]
slide = [(tsm.h * tsm.beta, tsm.q - tsm.p, tsm.p)]
points = {"reaching law, |s| = 2 × band": (2 * band, reach),
          "reaching law, |s| = 0.99 × limit": (0.99 * limit, reach),
          "reaching law, |s| = 1.05 × limit": (1.05 * limit, reach),
          "on the manifold, |e1| = 1 m": (1.0, slide)}
rigorous = []   # (claim, float 1 − |ratio|, Verdict)
for what, (x, terms) in points.items():
    ends = [rigor.prove_schur_stable([[r]]) for r in ratio_ends(x, terms)]
    ratio = 1 - sum(c * x ** (n / m) for c, n, m in terms)
    rigorous.append((what, 1 - abs(ratio), rigor.all_of(f"|ratio| < 1, {what}", ends)))
show_table([{"claim": w, "float 1 − |ratio|": f, "rigorous verdict": v.status,
             "proved margin": v.row()["lower"], "seconds": v.seconds} for w, f, v in rigorous],
           fmt={"float 1 − |ratio|": ".6g", "proved margin": ".6g", "seconds": ".1e"})
assert all(len({e.status for e in v.witness["parts"]}) == 1 for *_, v in rigorous)
assert [v.status for *_, v in rigorous] == ["proved", "proved", "refuted", "proved"]
print(f"{len(rigorous)} rigorous checks, {sum(v.seconds for *_, v in rigorous):.3f} s in all")
claims.target("The inner loop contracts on [2 band, 0.99 limit] and on the manifold", "issue 19",
              f"proved (least 1 − |r| ≥ {min(v.bounds[0] for *_, v in rigorous if v.proved):.3g})"
              f"; refuted at 1.05 × limit, |s| × ≥ {1 - rigorous[2][2].bounds[1]:.4f}/step",
              "met (proved)", evidence=rigorous[2][2].bounds[1] < 0)

# %% [markdown]
# The proved margins equal the floating-point ones to every digit shown: the enclosures are a
# few units of the last place wide, and the margins are of order $10^{-2}$ or more. So the
# range the simulation of Sec. 2 suggested is now a theorem about these gains, and the
# limit's other side is proved too. What stays unproved is what no ratio can give: that the
# robot's whole loop, with the disturbance and the outer loop's offsets, keeps $|s|$ inside
# that range; the runs of Secs. 4 and 6 show it does, in floating point.
#
# ## 4. Without re-planning: figs 5.4–5.7
#
# The disturbed robot under the inner loop alone. As in the thesis, the solid curves are every
# sample and the markers the samples the outer loop sees (one in ten).

# %%
problem = case_study()
base = study.without_replanning(robot, tsm, problem)
zero_dr = np.zeros((problem.n_slow, 2))
assert np.allclose(base.e1, problem.rollout(zero_dr).e1, atol=1e-12)   # library paths agree
steady = study.tail_mean(base.e1)
print(f"mean |e1| over the last second without re-planning: {steady.round(4)} m; peak speed "
      f"{np.abs(base.x2).max(axis=0).round(3)} m/s (rim limit {RIM_SPEED_LIMIT:.3f})")
assert steady.min() > 0.02   # the disturbance leaves a steady error, as in the thesis
assert np.abs(base.x2).max() < RIM_SPEED_LIMIT
fig = figures.figures_5_4_to_5_7(base)

# %% [markdown]
# Like the thesis's robot, ours is stable without the outer loop but keeps a steady position
# error of about 5 cm: the bias in $d$ is not something the TSM law, designed for the exact
# model, can remove.
#
# ### The simulated robot against Table 5.1 and the figures
#
# How far is this robot from the thesis's? The scan keeps each figure's axes, limits and ticks,
# but not its curves, so a figure bounds a quantity rather than tracing it: the top of fig.
# 5.6's axis, 0.2 m/s, bounds the x speed; the bottom of fig. 5.4's, −1 m with ticks of 0.2 m,
# says that the x error starts below −0.8 m. We use every reading in its weakest sense. Table
# 5.1 gives the drive motor's operating points. What each source can fix:
#
# - **The motor.** A linear DC motor (armature resistance, one constant for torque and back-EMF,
#   constant friction) has three parameters; Table 5.1 gives five operating numbers, fitted by
#   least squares. Through the maker's gear and wheel, its rated point is a rim speed.
# - **The embedded velocity loop.** Nothing: the control (5.17) cancels $f$ and $g$, so $T_v$
#   drops out of every trajectory (checked below to round-off).
# - **The loop's speed.** The reaching gains $\alpha_1, \alpha_2$, not in the thesis, set how
#   quickly the robot leaves rest and so its peak speed. We fit one common scale of both to the
#   peaks of figs 5.6–5.7 — one, because the thesis runs the same law (5.46) on both axes.
# - **The disturbance.** Nothing: the steady error it leaves is not legible on figs 5.4–5.5.
#
# Whatever the model, the figures' own start and speed also bound $J$. If the speed stays below
# $v_{\max}$ and the position is the sum of the sampled speeds, as in (5.1), then
# $|e_{1,k}| \ge |e_{1,0}| - v_{\max}hk$ until the target is reached, and
#
# $$J \;\ge\; \sum_{k} \max\big(0,\ |e_{1,0}| - v_{\max}hk\big)^2$$
#
# per axis, over every sample for (5.47) or over every tenth for the $\zeta$-sum of (5.30). The
# table sets the thesis's readings beside the default loop and the loop with fitted gains, both
# without re-planning:

# %%
from ftcbook.replanning import calibration

cal = calibration.calibrate(robot, tsm, problem)
show_table(calibration.calibration_rows(cal, robot, tsm),
           ["quantity", "thesis", "default loop (used)", "fitted loop"])
d, f, rd, motor = cal.default, cal.fitted, calibration.FIGURE_READINGS, cal.motor
v_top = (rd["vx_peak"].value, rd["vy_peak"].value)
ratio_y_x, worst, gap_t = cal.peak_ratios(), motor.worst(), cal.time_constant_gap
J_def, J_fit, j_top = d["J_inner"].sum(), f["J_inner"].sum(), rd["J_top"].value
assert np.isclose(J_def, problem.cost(zero_dr), rtol=1e-12) and J_fit > 2 * J_def
assert 0.15 < cal.reaching.scale < 0.2 and 1.5 < cal.reaching.ratio[0] < 2
assert 0.45 < cal.reaching.ratio[1] < 0.6 and 0.15 < cal.bound_outer / j_top < 0.25
assert 0.02 < 1 - calibration.rim_speed(motor.predicted["rated_rpm"]) / RIM_SPEED_LIMIT < 0.05

# %% [markdown]
# The fitted gains, about a sixth of ours, still cannot meet both peaks: the one scale that
# slows x to within a factor of two of fig. 5.6 already holds y to half of fig. 5.7. With one
# law on both axes, the axis that starts nearer the target (y, 0.6 m against 1 m) peaks lower;
# the thesis's y peaks at twice x (it puts its x–y differences down to wear and sensor ageing,
# p. 100). And a loop this slow leaves more error for longer: $J$ per inner sample more than
# doubles, away from fig. 5.12, whose axis stops at 20 m². The floor shows that no model can do
# better: with the figures' own start and speed, $J$ summed over every sample (5.47) cannot come
# under 20 m² (our default loop comes under the floor only by running faster than the figures
# allow); summed over the outer samples $\zeta$, as (5.30) is written, the floor is a fifth of
# the axis and everything fits. So the figures agree with one another only if fig. 5.12
# accumulates $J$ at the outer rate; we keep (5.47), which the case study prints, and give both.
#
# Fig. 5.8 is the second conflict: with $\alpha = 2$, $\gamma = 11/9$ (5.46), an error starting
# below −0.8 m and a speed within fig. 5.6 put $s_x(0)$ below the axis's −1.2. Table 5.1, on
# the other hand, holds together: one linear motor meets its five numbers to a few per cent, the
# largest miss being the rated speed.
#
# **The robot the chapter uses** is the default one ($\alpha_1 = \alpha_2 = 0.05$, $T_v =
# 0.1$ s, the rim speed from the printed rated speed): the fitted gains trade a closer x peak
# for a worse y peak and a $J$ further from fig. 5.12, the floor shows that the figures cannot
# all be met, and the motor fit moves the rim speed by 3 %, the size of the table's own
# residuals. The calibration is reported here, not used.

# %%
dp, fp = d["peak_speed"], f["peak_speed"]
claims.add("peak speeds about 0.2 m/s in x and 0.4 m/s in y", "figs 5.6–5.7 (axis tops)",
           f"≤ {v_top[0]:g}, ≤ {v_top[1]:g}", f"{dp[0]:.2f}, {dp[1]:.2f} (default); {fp[0]:.2f}, "
           f"{fp[1]:.2f} with the reaching gains fitted to them", "not reproduced",
           evidence=dp[0] > v_top[0] and min(abs(np.log(cal.reaching.ratio))) > np.log(1.5))
claims.add("y peaks higher than x although it starts nearer the target", "figs 5.4–5.7",
           f"v_y/v_x ≈ {v_top[1] / v_top[0]:g}", f"{ratio_y_x['default']:.2f} (default), "
           f"{ratio_y_x['fitted']:.2f} (fitted): one law on both axes gives the nearer axis the "
           "lower peak", "not reproducible with the same law on both axes",
           evidence=max(ratio_y_x.values()) < 1)
claims.add("s_x starts above the axis's −1.2 with α = 2, γ = 11/9", "fig. 5.8, eq. 5.46",
           f"≥ {rd['sx_low'].value:g}", f"s_x(0) = {d['s0'][0]:.2f} (ours); figs 5.4 and 5.6 "
           f"allow at most {cal.s0_bound:.2f}", "inconsistent with (5.46) and fig. 5.4",
           evidence=cal.s0_bound < rd["sx_low"].value)
claims.add("J without re-planning stays under fig. 5.12's 20 m²", "fig. 5.12 (axis top)",
           f"≤ {j_top:g} m²", f"per sample (5.47): {J_def:.1f} (default), {J_fit:.1f} (fitted), "
           f"figs 5.4–5.7 force ≥ {cal.bound_inner:.1f} for any model; per outer sample "
           f"(5.30): {d['J_outer'].sum():.1f}, floor {cal.bound_outer:.1f}",
           "inconsistent with figs 5.4–5.7 under (5.47); consistent if J sums outer samples",
           evidence=cal.bound_inner > j_top and max(cal.bound_outer, d["J_outer"].sum()) < j_top)

# %%
claims.add("GR 42x25: 3600 rpm at 3.8 N·cm and 0.9 A; 20 N·cm at 4 A; 4200 rpm at no load",
           "Table 5.1", "as printed", f"one linear DC motor (R = {motor.resistance:.2f} Ω, "
           f"k = {1e3 * motor.constant:.1f} mN·m/A, friction {1e3 * motor.friction:.1f} mN·m) "
           f"meets all five within {abs(worst[1]):.1%}; worst the rated speed, "
           f"{motor.predicted['rated_rpm']:.0f} rpm", "consistent to a few %",
           evidence=abs(worst[1]) < 0.05 and worst[0] == "rated_rpm")
claims.add("Robotino's embedded PI loop turns the velocity set-points into torques",
           "Sec. 5.3, fig. 5.3", "no time constant given", f"(5.17) cancels f and g: T_v from "
           f"0.05 to 0.2 s moves the trajectories by {gap_t:.0e}",
           "T_v not identifiable from the figures", evidence=gap_t < 1e-9)

# %% [markdown]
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
# original error (5.30 sums it over the outer samples $\zeta$; the case study writes it per
# sample, eq. 5.47, and that is the $J$ used throughout — though fig. 5.12's scale fits the
# outer sum, Sec. 4). The decision is the 30 held offsets per axis.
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
picks = [(0, 0), (1, 1), (7, 0), (15, 1), (29, 0)]
dr_test = 0.05 * rng.standard_normal((problem.n_slow, 2))
fd_gap = study.costate_gradient_gap(problem, dr_test, picks)
corr, first_printed = study.printed_stationarity(problem, tau=0.05)
res_printed, res_fixed = study.rearrangement_residuals(tsm, *rng.uniform(-1, 1, (4, 1000)))
print(f"costate gradient vs central differences (5 entries): relative gap {fd_gap:.1e}")
print(f"at Δr = 0: correlation of the printed ∂H/∂Δr (5.36) with the exact ∂J/∂Δr: {corr:+.3f}")
print(f"(5.37) at the first outer step asks for Δr_0 = {first_printed.round(1)} m")
print(f"(5.38) residual, A as printed (1/h − P): {res_printed:.2e}; 1/h + P: {res_fixed:.1e}")
claims.add("A = 1/h − βγε1^(γ−1) + βγ(ε1+hε2)^(γ−1) + (…)βγε1^(γ−1)", "eq. 5.39", "as printed",
           "A = 1/h + P: the three terms after 1/h have the wrong sign (residual "
           f"{res_printed:.0e} vs {res_fixed:.0e})", "sign slip",
           evidence=res_fixed < 1e-9 and res_printed > 0.1)
rk = study.equilibrium_ranks(*study.proof_coefficients(problem))
claims.add("the proof refers to the system (5.44) for its equilibrium", "eqs. 5.41–5.42",
           "(5.44)", f"at λ_ζ = λ_ζ+1, (5.38) gives (5.42): rank {rk['5.38']}, "
           f"{rk['5.38 with 5.42']} stacked with it; (5.44) gives a line: rank {rk['5.44']}, "
           f"{rk['5.44 with 5.42']} stacked", "index slip: (5.38) is meant",
           evidence=rk["5.38"] == rk["5.42"] == rk["5.38 with 5.42"] == 2
           and rk["5.44"] < rk["5.44 with 5.42"])
claims.add("stationarity ∂H_ζ/∂Δr_ζ = 2ε1 + 2Δr − λ2/h = 0", "eq. 5.36", "optimality condition",
           f"misses Δr's terms in H_(ζ−1), H_(ζ−2) and in its period; correlation with the exact "
           f"gradient {corr:+.2f}", "incomplete; corrected",
           evidence=fd_gap < 1e-6 and abs(corr) < 0.3)

# %% [markdown]
# The costate recursion is right — run at the inner rate it matches finite differences to
# round-off — but the printed stationarity condition is not the gradient: at $\Delta r = 0$ it
# is uncorrelated with it, and its solution (5.37) asks for opening offsets of tens of metres
# (printed above), because $\lambda_2/(2h)$ with $h = 0.03$ s dwarfs everything else. The sign
# slip in (5.39) does not change the printed algorithm (it only enters the stability argument),
# but it invalidates the "$A=0$" case analysis built on it. The proof's next step has a
# reference slip: it sets $\lambda_\zeta = \lambda_{\zeta+1}$ (5.41) in "the system (5.44)"
# to get (5.42), but (5.44) is only written afterwards, and it is (5.38) whose fixed points are
# exactly (5.42); the fixed points of (5.44) form a line, $\lambda_2 = h\lambda_1$, that (5.42)
# does not contain. Written as linear conditions on $\lambda$, the ranks above say just that.
#
# **Solving forward and backward together.** The thesis does not say how the forward states and
# the backward costates, which depend on each other, are computed. The natural scheme is a
# *sweep*: simulate forward with the current offsets, run the costates backward, update every
# offset, repeat until the offsets stop moving. We try three updates, all in
# `ftcbook.replanning.sweeps`, and each must either converge or raise `SweepDidNotConverge`:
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
data = read_json("data/replanning/replanning.json", "pipelines")
timing = read_json("data/replanning/timing.json", "pipelines")
main = data["cases"]["main"]
J_none, J_sweep, J_rh, J_nlp = (main[k]["cost"] for k in ("none", "sweep", "receding", "nlp"))
for rel, run in main["thesis_update"].items():
    print(f"printed update, relaxation {rel}: {run['message']}")
claims.add("the update Δr = −ε1 + λ2/(2h) optimises J", "eq. 5.37, Thm 5.2.1", "optimises",
           "every sweep with it diverges: " + ", ".join(
               f"relaxation {rel} at iteration {run['iterations']}"
               for rel, run in main["thesis_update"].items()), "does not hold",
           evidence=not any(run["converged"] for run in main["thesis_update"].values()))
fig = figures.sweep_histories(main)

# %% [markdown]
# The printed update diverges at every relaxation: each step sends the set-point tens of metres
# away, the sliding variable leaves the reaching law's region of contraction (Sec. 2) and the
# simulation overflows.

# %%
g, unguarded = main["fixed_step"]["guarded"], main["fixed_step"]["exact"]
print(f"fixed step, guarded: J = {g['history'][-1]:.4f} after {g['iterations']} iterations, "
      f"still moving by {g['residual']:.1e}; unguarded: stopped at iteration "
      f"{unguarded['iterations']}")
print(f"quasi-Newton sweep J = {J_sweep:.6f}, IPOPT J = {J_nlp:.6f} (from the sweep's answer "
      f"{main['nlp']['cost_from_sweep_start']:.6f}); "
      f"gap {main['sweep']['gap_to_nlp_percent']:.1e} %")
first_step = study.first_fixed_steps(problem, tau=0.05)
print("largest first fixed step: " + ", ".join(f"{k} {v:.2f} m" for k, v in first_step.items()))
assert first_step["unguarded"] > 5 * first_step["guarded"]
assert not g["converged"] and g["history"][-1] < 1.05 * J_nlp
assert abs(J_sweep / J_nlp - 1) < 1e-6 and J_nlp <= J_sweep * (1 + 1e-9)
assert abs(main["nlp"]["cost_from_sweep_start"] / J_nlp - 1) < 1e-6

# %% [markdown]
# A fixed step on the complete gradient descends but crawls (the first offsets are far more
# sensitive than the late ones); without the guard $\mu$ its first step, inflated by
# $|s|^{a-1}$ wherever the loop passes close to the manifold, is several times larger and the
# next simulation overflows — the guard is what keeps it finite. The quasi-Newton sweep
# converges, and to the optimum IPOPT finds from a different start, to round-off: with the
# complete stationarity condition, the Hamiltonian loop **is** the optimal solution.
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
dr_opt, dr_rh = np.array(main["sweep"]["dr"]), np.array(main["receding"]["dr"])
opt, rh = problem.rollout(dr_opt), problem.rollout(dr_rh)
capped = problem.rollout(np.array(main["nlp_speed_limited"]["dr"]))
assert np.isclose(problem.cost(dr_opt), J_sweep, rtol=1e-8)
assert np.isclose(problem.cost(dr_rh), J_rh, rtol=1e-8)
assert np.allclose(rh.e1, np.array(main["receding"]["e1"]), atol=1e-8)
s_opt = tsm.manifold(opt.eps1, opt.eps2)
figures.figures_5_8_5_9(base.s, s_opt)
fig = figures.figures_5_10_to_5_12(base, opt, rh, capped)

# %% [markdown]
# Per run, the largest positive error (an overshoot past the target), the sample from which
# $|e_1|$ stays below 0.1 m, the mean $|e_1|$ over the last second, and $J$:

# %%
lim = main["nlp_speed_limited"]
runs = {"original": base.e1, "optimal": opt.e1, "online": rh.e1, "speed-limited": capped.e1}
costs = {"original": J_none, "optimal": J_sweep, "online": J_rh, "speed-limited": lim["cost"]}
show_table(study.outcome_rows(runs, costs), index="set-point", fmt=".4f")
set_base, set_opt, set_rh = (study.settle(runs[k]) for k in ("original", "optimal", "online"))
tail = {k: study.tail_mean(runs[k]) for k in ("original", "optimal", "online")}
start_gain = np.abs(s_opt[0]) / np.abs(base.s[0])
print(f"|s| at the first sample, re-planned / original: {start_gain.round(2)}")
assert np.all(opt.e1.max(axis=0) > 0.1) and np.all(base.e1.max(axis=0) <= 0)   # overshoot

# %% [markdown]
# Qualitatively everything the thesis reports appears: at the start the re-planned set-point
# pushes the target further away, the sliding variable is larger and the robot accelerates
# harder; it reaches the target sooner, the steady error left by the bias is compensated, and J
# accumulates more slowly. Two things the thesis does not show come with it. The unconstrained
# optimum overshoots the target by tens of centimetres and then rings at the hold period: every
# jump of the held offset is a jump of $r$, which the controller's $\varepsilon_2 = x_2 -
# (r_{k+1}-r_k)/h$ turns into a spike of the sliding variable (the spikes of figs 5.8–5.9 here).
# And it gets there at speeds the robot cannot reach (Sec. 7).

# %%
claims.add("with re-planning the robot converges faster", "Sec. 5.3, figs 5.10–5.11", "faster",
           f"|e1| < 0.1 m from sample {set_opt.tolist()} (optimal), {set_rh.tolist()} (online) "
           f"instead of {set_base.tolist()}", "holds",
           evidence=np.all(set_opt < set_base) and np.all(set_rh < set_base))
claims.add("J is lower with re-planning", "fig. 5.12", "lower",
           f"{J_none:.2f} → {J_nlp:.2f} m² (optimal, {100 * (1 - J_nlp / J_none):.0f} % lower), "
           f"{J_rh:.2f} m² (online)", "holds", evidence=J_nlp < J_rh < J_none)
claims.add("the re-planned set-point enlarges the feedback error at the start", "fig. 5.8",
           "larger |s| early", f"|s_0| × {start_gain.min():.1f} to {start_gain.max():.1f}",
           "holds", evidence=np.all(start_gain > 1))
claims.add("x tracks r* under disturbance with re-planning", "Theorem 5.2.1", "x → r*",
           f"mean |e1| over the last second {tail['optimal'].round(4).tolist()} m (optimal), "
           f"{tail['online'].round(4).tolist()} (online) vs {tail['original'].round(4).tolist()}",
           "holds approximately (not exactly zero)",
           evidence=np.all(tail["optimal"] < 0.5 * tail["original"])
           and np.all(tail["online"] < tail["original"]))

# %% [markdown]
# Theorem 5.2.1's "$x \to r^*$" holds in the sense that the remaining error is a fraction of a
# millimetre (optimal) or about a centimetre (online) rather than 5 cm; it is not zero, since
# the sinusoidal part of the disturbance cannot be cancelled by a set-point that only changes
# every 0.3 s.
#
# Against the figures' axes, two of the runs' features can be checked: the overshoot (fig. 5.10
# stops at zero, fig. 5.11 at 0.2 m) and the steady error in y that fig. 5.11's inset shows
# between samples 230 and 250 (−2 to 6 mm). Of our runs the speed-limited optimum is the fairer
# match, since the thesis's robot was bound by its motors too.

# %%
q = calibration.runs_features({"original": (base.e1, base.x2), "optimal": (opt.e1, opt.e2),
                               "online": (rh.e1, rh.e2),
                               "speed-limited": (capped.e1, capped.e2)}, problem.period)
over = {k: v["overshoot"] for k, v in q.items()}
top_x, top_y = rd["ex_replanned_top"], rd["ey_replanned_top"]
lo, hi = rd["ey_inset_low"].value, rd["ey_inset_high"].value
inset = {k: (v["window_low"][1], v["window_high"][1]) for k, v in q.items()}
inside = {k: lo <= a and b <= hi for k, (a, b) in inset.items()}
claims.add("with re-planning the error reaches zero without overshoot", "figs 5.10–5.11 (axis "
           "tops)", f"e_x ≤ {top_x.value:g}, e_y ≤ {top_y.value:g} m", "largest e_x, e_y: " +
           "; ".join(f"{k} {over[k][0]:.3f}, {over[k][1]:.3f}" for k in
                     ("optimal", "online", "speed-limited")) + " m",
           "not reproduced by the optimum of (5.47); the speed-limited one nearly",
           evidence=over["optimal"][0] > top_x.value + top_x.tick and over["optimal"][1] >
           top_y.value and np.all(over["speed-limited"] < 0.25 * over["optimal"]))
claims.add("with re-planning e_y stays within −2…6 mm at samples 230–250", "fig. 5.11 (inset)",
           f"{1e3 * lo:g} to {1e3 * hi:g} mm", "; ".join(
               f"{k} {1e3 * a:.1f} to {1e3 * b:.1f} ({'inside' if inside[k] else 'outside'})"
               for k, (a, b) in inset.items()) + " mm", "holds for the optimum",
           evidence=inside["optimal"] and not inside["original"])
assert inside["speed-limited"] and base.e1[:, 0].min() < rd["ex_replanned_bottom"].value

# %% [markdown]
# The optimum of (5.47) overshoots where the thesis's figures leave no room for it; the
# speed-limited optimum, the one the robot could follow, overshoots far less, and both optima
# hold the inset's millimetres. Fig. 5.10's axis, whose bottom is
# −0.5 m, cannot show the start at −1 m of fig. 5.4: it is either a zoom, which would hide an
# overshoot as well as the start, or another run.
#
# ## 7. The comparison, and what the optimum asks of the robot
#
# $J$ (5.30) weighs only the position error. Nothing stops the optimum from asking for a very
# large opening offset, and it does: its first offset is about 3 m beyond a 1 m move, and the
# resulting speed is far beyond what the Robotino's motors can deliver. We therefore add one row
# that neither the thesis nor the other methods have: the NLP with the path constraint
# $|v_k| \le$ the rim speed at the motors' rated speed (Table 5.1).

# %%
peak = {"none": np.abs(base.x2).max(), "optimal": np.abs(opt.e2).max(),
        "online": np.abs(rh.e2).max()}
show_table(study.comparison_rows(main, timing, peak))
m, tmain = timing["machine"], timing["seconds_per_outer_step"]["main"]
print(f"times measured in the pipeline's run on {m['cpu_count']} shared cores ({m['machine']}), "
      f"BLAS threads {timing['blas_threads']}; amortised = solve time / 30 outer steps")
assert main["receding_compiled"]["cost_rel_diff_to_numpy"] < 1e-4  # same loop, other BFGS
assert J_nlp <= min(J_sweep, J_rh, J_none) * (1 + 1e-9) and lim["cost"] < J_none
gain_free, gain_lim = 1 - J_nlp / J_none, 1 - lim["cost"] / J_none
print(f"J lowered by {100 * gain_free:.0f} % without a speed limit, by {100 * gain_lim:.0f} % "
      "with the robot's")
assert gain_lim < 0.5 * gain_free and peak["optimal"] > 5 * RIM_SPEED_LIMIT
gap_rh, t_online = main["receding"]["gap_to_nlp_percent"], tmain["receding_compiled"]
met_1ms, met_5 = t_online <= 1e-3, gap_rh <= 5
claims.target("outer step ≤ 1 ms", "issue's benchmark target",
              f"online loop {1e3 * t_online:.2f} ms median per outer step compiled, "
              f"{1e3 * tmain['receding']:.0f} ms in numpy", "met" if met_1ms else "not met",
              evidence=met_1ms == (t_online <= 1e-3))
gap_4 = data["cases"]["size_4"]["receding"]["gap_to_nlp_percent"]
claims.target("J within 5 % of the NLP optimum", "issue's benchmark target",
              f"sweep {main['sweep']['gap_to_nlp_percent']:.0e} %, online {gap_rh:.2f} % "
              f"(nominal disturbance; {gap_4:.1f} % at 4×)",
              "met at nominal size" if met_5 else "not met (online)",
              evidence=met_5 == (gap_rh <= 5))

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
#
# The pipeline repeats every method with the disturbance scaled from zero to four times its
# nominal size, the outer period kept at 10 samples. Each row gives $J$ without re-planning, by
# the sweep, online and at the IPOPT optimum, the online loop's gap to the optimum, and the time
# per outer step of the compiled online loop and of IPOPT (amortised):

# %%
show_table(study.sensitivity_rows(data, timing, "sizes"), index="disturbance size")

# %% [markdown]
# Then the outer period, from 5 to 30 inner samples, at the nominal disturbance:

# %%
show_table(study.sensitivity_rows(data, timing, "periods"), index="outer period (samples)")
for c in data["cases"].values():
    assert c["nlp"]["cost"] <= min(c["sweep"]["cost"], c["receding"]["cost"]) * (1 + 1e-9)
    assert abs(c["sweep"]["gap_to_nlp_percent"]) < 1e-4
    assert not any(r["converged"] for r in c["thesis_update"].values())
    assert c["receding"]["fallbacks"] == 0
size_case, per_case = (study.sensitivity_cases(data, by) for by in ("sizes", "periods"))
nlp_by_period = [data["cases"][c]["nlp"]["cost"] for c in per_case.values()]
gaps_size = [data["cases"][c]["receding"]["gap_to_nlp_percent"] for c in size_case.values()]
assert gaps_size[-1] > gaps_size[0]
print("online gap to the optimum by size: " + ", ".join(
    f"{s:g}: {g_:.2f} %" for s, g_ in zip(data["sizes"], gaps_size, strict=True)))
claims.add("outer loop at one tenth of the inner rate (multi-rate, for the hardware)",
           "Sec. 5.3, Remark 4", "one tenth", "the slower the outer loop, the higher the optimum: "
           "J " + ", ".join(f"{v:.2f}" for v in nlp_by_period) + f" for periods {data['periods']}",
           "cost of the choice quantified", evidence=np.all(np.diff(nlp_by_period) > 0)
           and nlp_by_period[0] < 0.8 * nlp_by_period[1])

# %% [markdown]
# The faster the outer loop, the lower the optimum, since the offsets can shape the transient
# more finely: halving the thesis's period lowers the optimal $J$ by another third. The sweep
# matches the optimum in every case. The online loop's gap grows with the
# disturbance: its estimate lags by one period and ignores the sinusoid's future, and at four
# times the nominal size it exceeds the 5 % target. The printed update diverges in every case.
#
# ## Claims checked
#
# Twenty-three rows check what the thesis states or shows, from its equations to its figures'
# axes; the book's own targets follow apart: the proofs of the inner loop's contraction (Sec. 3)
# and the two benchmark targets of Sec. 7.

# %%
claims.expect(23, 3)
claims.show()

# %% [markdown]
# ## What this chapter adds
#
# - A documented simulated robot standing in for the Robotino, and the thesis's discrete TSM loop
#   as a tested library controller with validated odd-ratio exponents and input gain.
# - The simulated robot held against Table 5.1 and the figures' axes: a linear motor that meets
#   the table to a few per cent, reaching gains fitted to the peak speeds, and a floor on $J$,
#   valid for any model, showing that figs 5.4–5.7 and fig. 5.12 cannot describe one run if $J$
#   sums every sample; the overshoot and steady error of figs 5.10–5.11 compared run by run.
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
