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
# # Feedback-error learning with a CMAC feed-forward controller
#
# > A CMAC learns the inverse from the PD signal; mismatches over-train it; output limiting helps.
#
# **Source.** R. Smith, PhD thesis (the FOX controller), University of Auckland, 1998, chapter 4
# "Feedback-error control", Secs. 4.1–4.11, figs 4.1–4.11. Equation and figure numbers below are
# the thesis's.
#
# Kawato's feedback-error (FBE) scheme drives a plant $\dot y = F(y, x)$ (eq. 4.1) with the sum of
# two signals: a trainable, stateless feed-forward $x_a = A(y_d, \dot y_d; w)$ (eqs. 4.2, 4.6) and
# a fixed feedback $x_q = Q(y_d, y)$ (eq. 4.3). The feedback's output is also the feed-forward's
# training error, and the weights follow the gradient rule
#
# $$ \dot w = \alpha \left[\frac{d x_a}{d w}\right]^{\mathsf T} x_q . \tag{4.7}$$
#
# If $A$ becomes the plant's inverse the feedback has nothing left to do, so control authority
# moves from $Q$ to $A$ as training proceeds. The thesis argues that on a repeated trajectory
# which starts at the plant's state the early part of the trajectory is learned first and the
# rest follows, and that the scheme breaks down at *mismatch points* — a wrong initial state or a
# step in $y_d$ — where $x_q$ can never vanish, so $x_a$ grows pass after pass (over-training).
# Training $x_a$ towards zero as well (output limiting) restores an equilibrium.
#
# The example (Sec. 4.9) is a unit mass, $y = (p, v)$, $\dot y = (v, x)$ (eq. 4.8), with the PD
# law $x_q = k_p(p_d - p) + k_v(v_d - v)$ (eq. 4.9) and a single-input CMAC whose input is the time
# $t$ (fig. 4.5b). This chapter builds both the CMAC and the loop as tested library code, rebuilds
# the behaviour of figs 4.6–4.11, follows the learning over hundreds of passes, moves to a
# nonlinear plant, and compares online learning with the best feed-forward the CMAC can hold,
# computed as a convex program.

# The code below is short on purpose: the loop, the measures and the figures are library code
# in `ftcbook.learning` (`feedback_error_learning`, `study`, `yardsticks`, `figures`), tested on
# values in `tests/`, and the chapter calls them.

# %%
import matplotlib.pyplot as plt
import numpy as np

from ftcbook.arm.parameters import irb120_point_mass
from ftcbook.book.claims import ClaimsTable
from ftcbook.book.tables import show_table
from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning import figures, study, yardsticks
from ftcbook.learning.cmac import CMAC

claims = ClaimsTable("thesis")

# %% [markdown]
# ## 1. The CMAC
#
# `ftcbook.learning.cmac.CMAC` is Albus's design: each input axis is quantised into a number of
# levels, there are $n_a$ tilings whose tiles span $n_a$ levels, and tiling $j$ is shifted by $j$
# levels.
# An input switches on one tile per tiling and the output is the sum of those $n_a$ weights, so
# $d x_a/dw$ in eq. (4.7) is the 0/1 indicator of the active tiles. Optional hashing folds the
# tiles of a many-input CMAC into a fixed-size table. The tests check it against a brute-force
# table look-up in one, two and three dimensions. The key property for FBE is that
# generalisation is *local*: a change at one input reaches only inputs fewer than $n_a$ levels
# away, with a triangular weighting. One unit step of eq. (4.7) at $u = 0.5$, on a CMAC of 60
# levels over $[0, 1]$ with $n_a = 6$, shows it:

# %%
lo, hi, peak = study.update_reach(CMAC(0.0, 1.0, 60, 6), 0.5)
print(f"one update at u = 0.5 changes the output on [{lo:.3f}, {hi:.3f}] only; peak change "
      f"{peak:.0f} = n_a")
assert peak == 6 and hi - lo < 2 * 6 / 60

# %% [markdown]
# ## 2. The printed parameters, and what the OCR lost
#
# The scanned text has lost every `0`, `3` and `6` (and the letter "p"): equations 4.3 and 4.6
# and figures 4.3, 4.6 and 4.10 all print as "4.", pages 53 and 56 print as "5", "y(0)" as
# "y()". So each number in the caption of fig. 4.6 is the visible digits with an unknown number
# of those three digits put back. We took the shortest reading unless it failed to reproduce the
# described behaviour, and list the alternatives:
#
# | quantity | printed | possible readings | ours |
# |---|---|---|---|
# | Euler step $h$ | ".1" | 0.1, 0.01, … | 0.01 s |
# | CMAC quantisation levels | (lost) | 3, 6, 30, 60, 300, … | 300 over $[0, 10]$ s |
# | $n_a$ | (lost) | 3, 6, 30, … | 6 |
# | learning rate $\alpha$ | ".5" | 0.5, 0.05, 0.35, … | 0.5 |
# | $k_p = k_v$ | ".5" | 0.5, 3.5, 6.5, … | 0.5 |
# | output-limiting rate $\beta$ | ".2" | 0.2, 0.02, … | 0.2, and 0.02 to compare |
# | passes, figs 4.6 / 4.7 | "8" / (lost) | 8, 80, … / 3, 6, 30, … | 8 / 3 |
# | passes, figs 4.8 / 4.9 | (lost) | 3, 6, 30, 60, … | 30 / 30 |
# | passes, figs 4.10 / 4.11 | "7" / "5" | 7, 70, … / 5, 50, … | 70 / 50 |
# | step time | (lost) | 3, 6, … | 6 s |
#
# Why these: $h = 0.01$ s keeps Euler's method close to the continuous plant (0.1 s behaves
# alike). With $\alpha = 0.5$ a CMAC with $n_a = 30$ diverges within a few passes, so $n_a$ is 3 or
# 6; we take 6 with 300 levels (a tile then spans 0.2 s). The gains are the shortest reading; their
# weakness is what makes fig. 4.7's slow "front" visible (with 3.5 the whole trajectory converges
# almost at once — Sec. 10 returns to this). Fig. 4.10 shows the system of fig. 4.9 after more
# passes; "3 or 6, then 7" is as possible as "30, then 70". We take the latter: in our step case
# the velocity error after the step is still *falling* from pass 6 to 7 (learning is not over),
# while from 30 to 70 it grows, which is what the thesis describes (numbers in Sec. 4).
#
# The thesis gives no reference trajectory and no initial mismatch. We use one period of
# $p_d(t) = \sin(2\pi t/10)$ over $10$ s, sampled so that Euler's method can follow it exactly
# (`reference_from_positions`), a step of $+0.5$ in $p_d$ at $t = 6$ s, and a starting state
# $y(0) = y_d(0) + (0.5, 0)$ for the mismatched cases. Training follows eq. (4.7) discretised by
# Euler: after each step every active weight moves by $h\,\alpha\,x_q$ (and by $-h\,\beta\,x_a$
# with output limiting).
#
# `study.Setup` holds these readings; the five cases below (a matched start, a wrong start, a
# step, and the step with a wrong start under two limiting rates) each train for 400 passes,
# keeping the passes the figures show. Their learning curves are in Sec. 6.

# %%
setup = study.Setup()
ref, ref_step = setup.reference(), setup.step_reference()
N_ITER, SNAPS = 400, (1, 3, 6, 7, 8, 30, 50, 70, 400)
cases = setup.cases()
curves = {name: ctl.learn(N_ITER, y0=y0, snapshots=SNAPS) for name, (ctl, y0) in cases.items()}
assert all(c.status == "completed" for c in curves.values())
print(f"{len(curves)} cases, {N_ITER} passes each, none diverged: " + "; ".join(curves))

# %% [markdown]
# ## 3. Convergence from a matched start (figs 4.6 and 4.7)
#
# With $y(0) = y_d(0)$ the loop is nearly converged after 8 passes, with some velocity error
# left, and after 3 passes only the first part of the trajectory is tracked.

# %%
match = curves["y(0) = y_d(0)"]
figures.matched_start(match, ref, passes=(8, 3))
plt.show()

# %% [markdown]
# The table gives, for each of the first 8 passes of a fresh loop, the largest position error
# in each two-second stretch, and the *front*: the first time the position error exceeds 0.05.
# If the early part of the trajectory is learned first, the first stretch is the best in every
# pass and the front moves later pass after pass.

# %%
passes = study.first_passes(setup.controller(ref), 8)
windows = study.window_errors(passes, ref, width=2.0)  # (pass, stretch)
fronts = [study.error_front(r, ref, tol=0.05) for r in passes]
show_table(study.front_rows(windows, fronts, width=2.0, tol=0.05), index="pass", fmt=".3f")
ratio8 = match.rms_error[7] / match.rms_error[0]
claims.add("Converges with y(0) = y_d(0), mostly after 8 passes", "Sec. 4.9, fig. 4.6",
           "almost converged after 8", f"RMS error {ratio8:.0%} of pass 1's after 8 passes",
           "confirmed", evidence=ratio8 < 0.15)
early, late = windows[2, 0], windows[2, 1:].max()
claims.add("Earlier times converge before later times", "Sec. 4.7, fig. 4.7", "qualitative",
           f"error front moves {fronts[0]:.2f} → {fronts[-1]:.2f} s over 8 passes; first 2 s "
           f"best in every pass (pass 3: max error {early:.3f} vs {late:.3f} later)",
           "confirmed", evidence=np.all(windows[:, 0] < windows[:, 1:].min(axis=1))
           and np.all(np.diff(fronts[:7]) > 0) and fronts[-1] > 2 * fronts[0])

# %% [markdown]
# ## 4. Over-training at mismatch points (figs 4.8–4.10)
#
# A wrong starting state and a step in $p_d$ each create a place where $x_q$ cannot vanish.

# %%
mis, stp = curves["starting mismatch"], curves["reference step"]
figures.mismatch_points(mis, stp, ref, ref_step, N_ITER)
plt.show()

# %% [markdown]
# The table measures what the figures show, at five of the stored passes: in the step case the
# velocity error and the feed-forward once the step's own half-second transient is over, and
# the feed-forward around the step; in the mismatch case the feed-forward at the start and late
# in the pass.

# %%
ot = study.overtraining(mis, stp, ref, ref_step, setup.t_step, passes=(6, 7, 30, 70, N_ITER))
show_table(ot.rows(), index="measure, after … passes", fmt=".3f")
assert ot.step_velocity[7] < ot.step_velocity[6]  # Sec. 2: learning is not over at pass 7

# %% [markdown]
# Right after the step, 30 passes in, the velocity error is many times what it is before the
# step, and the position takes more than a second to come back within 0.1 of $p_d$:

# %%
snap = stp.snapshots[30]
v_near = study.velocity_rms(snap, ref_step, setup.t_step, setup.t_step + 1.0)
v_before = study.velocity_rms(snap, ref_step, 0.0, setup.t_step - 0.5)
back = study.recovery_time(snap, ref_step, setup.t_step, tol=0.1)
osc, xa_after, e, i_min = ot.step_velocity, ot.step_after, mis.rms_error, mis.rms_error.argmin()
claims.add("With a starting mismatch the position oscillates and the oscillations grow with "
           "training", "Sec. 4.10, fig. 4.8", "qualitative", f"RMS error {e[i_min]:.3f} (pass "
           f"{i_min + 1}) → {e[-1]:.3f} (pass {N_ITER}); peak |x_a| {mis.peak_xa[29]:.2f} → "
           f"{mis.peak_xa[-1]:.2f} (pass 30 → {N_ITER})", "confirmed",
           evidence=e[-1] > 1.5 * e[i_min] and mis.peak_xa[-1] > 3 * mis.peak_xa[29])
claims.add("With a step the position mostly converges; the velocity oscillates near the step",
           "fig. 4.9", "qualitative", f"velocity RMS error {v_near:.3f} just after the step vs "
           f"{v_before:.3f} before; p back within 0.1 of p_d {back:.2f} s after the step",
           "confirmed", evidence=v_near > 5 * v_before and 1.0 < back < np.inf)
claims.add("Velocity oscillations after the step are larger after more passes", "fig. 4.10",
           "qualitative", f"{osc[30]:.3f} → {osc[70]:.3f} (30 → 70 passes)", "confirmed",
           evidence=osc[70] > 1.2 * osc[30])
claims.add("The step case continues to diverge with further training", "Sec. 4.10",
           "qualitative", f"x_a after the step {xa_after[70]:.2f} → {xa_after[N_ITER]:.2f} (70 → "
           f"{N_ITER} passes), but the velocity error levels off ({osc[N_ITER]:.3f})",
           "partly: the feed-forward diverges, the tracking error does not grow past pass 70",
           evidence=xa_after[N_ITER] > 2 * xa_after[70] and xa_after[70] > xa_after[30])

# %% [markdown]
# With the weak printed gains the position needs a few seconds to climb onto the raised
# reference: "mostly converged" in fig. 4.9 holds for the trajectory as a whole, not for the
# stretch right after the step, where no feed-forward can help.
#
# The mechanism is the one the thesis describes: at a mismatch point $x_q$ keeps its sign pass
# after pass, so $x_a$ there integrates it. The feed-forward that builds up at the start and at
# the step is plotted below: it grows pass after pass, and in the mismatch case the oscillation
# it starts spreads along the whole trajectory, growing as it goes (the last two rows of the
# table above).

# %%
figures.feedforward_growth(mis, stp, ref, setup.t_step, passes=(30, 70, N_ITER))
plt.show()
start, at_step, late = ot.start_peak, ot.step_peak, ot.late_peak
claims.add("x_a grows at the mismatch points every pass (over-training)", "Sec. 4.10",
           "qualitative", f"max |x_a| near t = 0: {start[30]:.2f} → {start[N_ITER]:.2f}; near "
           f"the step: {at_step[30]:.2f} → {at_step[N_ITER]:.2f} (30 → {N_ITER} passes)",
           "confirmed", evidence=start[30] < start[70] < start[N_ITER]
           and at_step[30] < at_step[70] < at_step[N_ITER])
claims.add("The overshoot's effects spread out from the mismatch points as oscillations",
           "Sec. 4.10", "qualitative", f"max |x_a| on t > 8 s: {late[30]:.2f} → "
           f"{late[N_ITER]:.2f} (mismatch case)", "confirmed",
           evidence=late[N_ITER] > 10 * late[30])

# %% [markdown]
# ## 5. Output limiting (fig. 4.11)
#
# With both a step and a wrong start, and $x_a$ trained towards zero at rate $\beta = 0.2$, the
# loop settles: there is a weight at each mismatch point where the pull of $x_q$ and the pull
# towards zero balance. The table compares the two rates: how much the peak feed-forward and
# the error still move between passes 50 and 400, how long the position takes after the step to
# come back within 0.1 of $p_d$, and the RMS error on $2 \le t < 5$ s, away from both mismatch
# points.

# %%
lim_curve = {b: curves[f"step + mismatch, limiting β = {b:g}"] for b in (0.2, 0.02)}
figures.output_limiting(lim_curve[0.2], ref_step, 0.2, passes=50)
plt.show()
lim = {b: study.limiting(c, ref_step, setup.t_step, early=50) for b, c in lim_curve.items()}
show_table({f"β = {b:g}": m.row() for b, m in lim.items()}, index="limiting", fmt=".3f")
back = {b: m.row()["re-acquires after"] for b, m in lim.items()}
claims.add("Output limiting restores convergence with a step and a wrong start",
           "Sec. 4.11, fig. 4.11", "converged after 5(0) passes",
           f"peak |x_a| changes {lim[0.2].settle:.2%} between passes 50 and {N_ITER}",
           "confirmed", evidence=lim[0.2].settle < 0.01 and lim[0.2].drift < 0.01)
claims.add("Re-acquisition after the step depends on the limiting rate", "Sec. 4.11",
           "qualitative", f"{back[0.2]} (β = 0.2) vs {back[0.02]} (β = 0.02)",
           "confirmed: the larger rate re-acquires more slowly (here never within 0.1)",
           evidence=np.isinf(lim[0.2].recovery) and lim[0.02].recovery < np.inf)

# %% [markdown]
# The price of limiting is plain in the numbers: away from the mismatch points the equilibrium of
# the two rules leaves $x_q = (\beta/\alpha)\,x_a$, a feedback effort the feed-forward never takes
# over. With $\beta = 0.2$ that is 40 % of $x_a$ and the tracking error stays large everywhere;
# with $\beta = 0.02$ the bias is several times smaller, but the weights at the mismatch points
# climb several times higher before they balance (numbers above and in the table of Sec. 6).

# %%
bias = {b: m.bias for b, m in lim.items()}
claims.add("Position tracks the reference reasonably well except near the mismatch points",
           "Sec. 4.11", "qualitative",
           f"RMS error away from them {bias[0.2]:.3f} (β = 0.2), {bias[0.02]:.3f} (β = 0.02)",
           "holds for β = 0.02; with β = 0.2 the bias x_q = (β/α) x_a spoils tracking everywhere",
           evidence=bias[0.02] < bias[0.2]
           and lim_curve[0.02].peak_xa[-1] > lim_curve[0.2].peak_xa[-1])

# %% [markdown]
# ## 6. Learning curves
#
# RMS position error and peak $|x_a|$ for every pass of every case. Matched start and output
# limiting settle; with a mismatch and no limiting the feed-forward peak keeps growing — in the
# mismatch case the error grows with it, in the step case the error stays level. The table
# gives the error at passes 1, 8, 50 and 400, the least error with the pass that reached it
# (a case that later grows worse shows its best pass here), and the peak feed-forward.

# %%
figures.learning_curves(curves)
plt.show()
show_table(study.curve_rows(curves, passes=(1, 8, 50, N_ITER), peak_passes=(50, N_ITER)),
           index="case", fmt=".3f")

# %% [markdown]
# After training on the matched trajectory the feedback does little: the fully trained
# controller leans on $A$, and $Q$ is left only for disturbances (Sec. 4.8). The share of the
# feedback is the RMS of $x_q$ over the RMS of the whole input $x_a + x_q$ along one pass.

# %%
shares = {i: study.feedback_share(match.snapshots[i]) for i in (1, 8, N_ITER)}
print("matched start: RMS x_q / RMS x after 1/8/400 passes: "
      + "/".join(f"{v:.3f}" for v in shares.values()))
claims.add("When trained, feedback has little effect; control moves from Q to A",
           "Secs. 4.6, 4.8", "qualitative", f"x_q carries {shares[1]:.0%} of the input on pass "
           f"1, {shares[N_ITER]:.1%} on pass {N_ITER}", "confirmed",
           evidence=shares[N_ITER] < 0.1 * shares[1] and shares[N_ITER] < shares[8])

# %% [markdown]
# ## 7. The two input forms (fig. 4.5a and 4.5b)
#
# The thesis replaces $A$'s input $(y_d, \dot y_d)$ by $t$, arguing the two are equivalent on a
# repeated trajectory. We run fig. 4.5a's form too: a 3-input CMAC over $(p_d, v_d, \dot v_d)$
# ($\dot p_d = v_d$ is not repeated), 60 levels per axis. Its tiles are not tied to time, so one
# trajectory visits only a thin tube of the table; but what it learns is a function of the
# desired state, usable on any trajectory inside that tube.

# %%
state_ctl = setup.controller(ref, inputs="state")
state_curve = state_ctl.learn(N_ITER)
state_strong = setup.controller(ref, inputs="state", kp=3.5, kv=3.5).learn(N_ITER)
assert state_curve.status == state_strong.status == "completed"
forms = {f"(y_d, ẏ_d), {state_ctl.cmac.n_weights} weights, k = 0.5": state_curve,
         "time, k = 0.5": match, "(y_d, ẏ_d), k = 3.5": state_strong}
show_table(study.curve_rows(forms, passes=(1, 8, N_ITER), peak_passes=()), index="input",
           fmt=".3g")
s_min, s8 = int(np.argmin(state_curve.rms_error)), state_curve.rms_error[7]
assert state_strong.rms_error[-1] < 0.01 * state_strong.rms_error[0]  # both converge at k = 3.5
claims.add("The (y_d, ẏ_d)-input form behaves like the time-input form on a repeated trajectory",
           "Sec. 4.9, fig. 4.5", "equivalent",
           f"same first 8 passes ({s8 / state_curve.rms_error[0]:.0%} vs {ratio8:.0%} of pass "
           f"1), but with k = 0.5 it drifts back to {state_curve.rms_error[-1]:.3f} by pass "
           f"{N_ITER}", "partly: equivalent early; long runs differ (Sec. 10)",
           evidence=s8 < 0.15 * state_curve.rms_error[0]
           and state_curve.rms_error[-1] > 3 * state_curve.rms_error[s_min])

# %% [markdown]
# On the same trajectory the two forms agree for the first passes, but with the printed gains
# the 3-input CMAC later drifts away from the trajectory it had learned, while the time-input
# one keeps improving; with $k_p = k_v = 3.5$ both converge. Section 10 gives the reason: with
# these weak gains part of the spectrum is corrected the wrong way, and only the CMAC's smoothing
# holds it back. Why the 3-input CMAC lets the drift through and the time-input one (so far)
# does not, we have not isolated; its tiles generalise across the path differently.

# %% [markdown]
# ## 8. A nonlinear plant: one joint of the chapter-3 arm
#
# The shoulder (joint 2) of the point-mass manipulator of the arm chapter, with the base and
# the elbow held at zero, is a rigid body turning about a horizontal axis:
# $M_{22}\,\ddot p + G_2(0)\cos p = x$, with $M_{22}$ and $G_2$ from the Newton–Euler model (the
# tests check the torque against it). Its inverse has a $\cos p$ term, so no linear feed-forward
# is right. The joint swings between $\pm 60°$, $p_d = (\pi/3)\sin(2\pi t/5)$, under a PD with
# $k_p = M_{22}\,\omega_n^2$, $k_v = 2\zeta\omega_n M_{22}$, $\omega_n = 4$ rad/s, $\zeta = 0.7$
# (gains as weak as the unit mass's could not hold the arm up against its 42 N m of gravity
# torque on the first pass). Both input forms learn for 200 passes. As a yardstick, the best
# feed-forward *affine* in $(p_d, v_d, a_d)$ — a linear plant's exact inverse — is fitted to
# $x^*$ by least squares and held fixed in the same PD loop, without learning.

# %%
joint = fel.arm_joint(irb120_point_mass())
m22, g2 = joint.params["inertia"], joint.params["gravity_torque"]
ref_arm = setup.reference(amplitude=np.pi / 3, period=5.0)
arm_ctl = {form: setup.controller(ref_arm, inputs=form, plant=joint, kp=16 * m22, kv=5.6 * m22)
           for form in ("time", "state")}
arm_curve = {form: c.learn(200) for form, c in arm_ctl.items()}
affine = yardsticks.affine_feedforward(arm_ctl["time"])
affine_err = arm_ctl["time"].run_pass(feedforward=affine.fitted).rms_error(ref_arm)
print(f"M22 = {m22:.3f} kg m^2, G2(0) = {g2:.2f} N m; best affine feed-forward: residual "
      f"{affine.residual_rms:.2f} N m, with it the loop tracks to {affine_err:.4f} rad RMS")
show_table(study.curve_rows({f"{f} input": c for f, c in arm_curve.items()}, passes=(1, 200),
                            peak_passes=(200,)), index="arm joint", fmt=".3g")
figures.arm_inverse(arm_ctl, affine.fitted, arm_curve)
plt.show()
err = {form: cv.rms_error for form, cv in arm_curve.items()}
claims.add("FBE learns the inverse of a nonlinear plant (the feed-forward copes with "
           "nonlinearity)", "Sec. 4.8", "qualitative",
           f"arm joint: error ÷{err['time'][0] / err['time'][-1]:.0f} (time input), "
           f"÷{err['state'][0] / err['state'][-1]:.0f} ((y_d, ẏ_d) input) to "
           f"{err['time'][-1]:.4f} rad; the best affine feed-forward leaves {affine_err:.4f} rad",
           "confirmed", evidence=all(c.status == "completed" and c.rms_error[-1] < 0.02 *
                                     c.rms_error[0] for c in arm_curve.values())
           and affine_err > 10 * max(e[-1] for e in err.values()))

# %% [markdown]
# Both forms track to under a milliradian, yet the 3-input CMAC's torque chatters by several
# newton-metres around $x^*$: the reference path crosses its tiles' boundaries at many places, and
# the inertia filters the chatter out before it shows in the angle. Section 9 measures this.
#
# ## 9. The best feed-forward the CMAC can hold, as a convex program
#
# Along the reference the feed-forward is linear in the weights, $x_a = \Phi w$ with $\Phi$ the
# sparse matrix of active tiles, and a perfect inverse would supply $x^* = F^{-1}(y_d, \dot y_d)$.
# So $\min_w \lVert \Phi w - x^*\rVert^2$ is a convex quadratic program (solved with Clarabel
# through cvxpy, status checked); its residual is the floor that online learning can only
# approach from above. Online learning does not minimise this residual — it minimises the
# feedback effort — so the gap measures how far the learned weights are from the best inverse.
# The table puts the trained controllers of the sections above against their floors.

# %%
trained = {"unit mass, t, y(0) = y_d(0)": cases["y(0) = y_d(0)"][0],
           "unit mass, t, starting mismatch": cases["starting mismatch"][0],
           "unit mass, t, step + mismatch, β = 0.2": cases["step + mismatch, limiting β = 0.2"][0],
           "unit mass, (y_d, ẏ_d), y(0) = y_d(0)": state_ctl,
           "arm joint, t": arm_ctl["time"], "arm joint, (y_d, ẏ_d)": arm_ctl["state"]}
gaps = yardsticks.floor_rows(trained)
show_table(gaps, index="plant, input, case",
           fmt={"residual RMS, online": ".4f", "least-squares floor": ".2e", "ratio": ".3g"})
online = {label: row["residual RMS, online"] for label, row in gaps.items()}
assert all(row["residual RMS, online"] >= row["least-squares floor"] - 1e-9
           for row in gaps.values())
assert online["unit mass, t, starting mismatch"] > 10 * online["unit mass, t, y(0) = y_d(0)"]

# %% [markdown]
# Online learning stays well above the floor even where it tracks almost perfectly (the arm
# joint: well under a milliradian). The gap is not at the frequencies that matter for tracking:
# the FBE error signal is $x_q$, which a double integrator and a PD make nearly blind to fast
# feed-forward errors, so those are neither corrected nor punished. The spectrum of the arm's
# residual shows it:

# %%
resid = arm_ctl["time"].feedforward() - arm_ctl["time"].target()
fast = yardsticks.energy_above(resid, setup.h, 1.0)
print(f"arm joint, time input: {fast:.1%} of the feed-forward residual's energy lies above 1 Hz "
      f"(the reference is at 0.2 Hz)")
assert fast > 0.5

# %% [markdown]
# At a mismatch the weights are far from any inverse — the online residual of the mismatch case
# is more than ten times that of the matched start (table above): the over-trained spikes are
# not an approximation of $x^*$ but a response to an error no feed-forward can remove.
#
# ## 10. Beyond the source: why the weak printed gains learn slowly and can drift
#
# Over one pass the learned correction is, roughly, the feed-forward error filtered by the closed
# loop $L(s) = (k_v s + k_p)/(s^2 + k_v s + k_p)$ (the map from feed-forward error to $x_q$)
# and smoothed by the CMAC's triangular kernel. A frequency is corrected monotonically only where
# $\operatorname{Re} L(j\omega) > 0$, and
# $\operatorname{Re} L(j\omega) \propto k_p^2 + (k_v^2 - k_p)\,\omega^2$. With $k_p = k_v = 0.5$
# this turns negative above $\omega = k_p/\sqrt{k_p - k_v^2} = 1$ rad/s: components of the
# feed-forward error above 1 rad/s are pushed the wrong way, and only the CMAC's smoothing
# keeps them small. Gains with $k_v^2 \ge k_p$ (for instance $k_p = k_v = 3.5$, another reading
# of the printed ".5") make $L$ positive real, and then the matched case converges far further
# in the same number of passes.

# %%
w_grid = np.logspace(-2, 2, 400)
w_cross = yardsticks.sign_change(0.5, 0.5, w_grid)
re_strong = yardsticks.loop_real_part(3.5, 3.5, w_grid).min()
strong = setup.controller(ref, kp=3.5, kv=3.5).learn(N_ITER)
print(f"k = 0.5: Re L < 0 from {w_cross:.2f} rad/s; k = 3.5: min Re L = {re_strong:.2e}")
print(f"matched start, pass {N_ITER}: RMS error {match.rms_error[-1]:.2e} (k = 0.5) vs "
      f"{strong.rms_error[-1]:.2e} (k = 3.5)")
assert abs(w_cross - 1.0) < 0.05 and re_strong > 0
assert strong.rms_error[-1] < 0.01 * match.rms_error[-1]

# %% [markdown]
# ## Claims checked

# %%
claims.show()
assert len(claims) >= 12

# %% [markdown]
# ## What this chapter adds to the source
#
# - An Albus CMAC with optional hashing, any input dimension and sparse gradient features,
#   tested against a brute-force table look-up; the FBE loop on it with divergence reported as a
#   status, not an overflow.
# - The lost digits of the thesis's parameters reconstructed from the OCR's pattern, and every
#   behaviour of figs 4.6–4.11 measured, not just shown, over 400 passes.
# - The cost of output limiting made explicit: the equilibrium leaves $x_q = (\beta/\alpha) x_a$,
#   so $\beta$ trades boundedness against bias.
# - Both input forms of fig. 4.5, and a nonlinear plant (the arm's shoulder joint) whose inverse
#   no affine feed-forward matches.
# - The best feed-forward the CMAC can represent, as a convex program, against which the online
#   weights are measured; and a frequency-domain reason why weak PD gains leave ripple.
