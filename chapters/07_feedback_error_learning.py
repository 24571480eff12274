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
# values in `tests/`, and the chapter calls them. The test behind each verdict is written once,
# in `verdicts`, so that Sec. 11 can re-apply it under every other reading of the scan's lost
# digits (`sensitivity`, trained many loops at a time by `batch`).

# %%
import matplotlib.pyplot as plt
import numpy as np

from ftcbook import rigor
from ftcbook.arm.parameters import irb120_point_mass
from ftcbook.book.claims import ClaimsTable
from ftcbook.book.tables import show_table
from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning import figures, study, verdicts, yardsticks
from ftcbook.learning import sensitivity as sn
from ftcbook.learning import sensitivity_report as report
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
claims.target("One update of eq. (4.7) reaches fewer than n_a levels either side, peaking at n_a",
              "Albus's CMAC design (Sec. 1)", f"changes the output on [{lo:.3f}, {hi:.3f}] only "
              f"(width {(hi - lo) * 60:.0f} levels); peak change {peak:.0f}", "met: local",
              evidence=peak == 6 and hi - lo < 2 * 6 / 60)

# %% [markdown]
# ## 2. The printed parameters, and what the OCR lost
#
# The scanned text has lost every `0`, `3` and `6` (and the letter "p"): equations 4.3 and 4.6
# and figures 4.3, 4.6 and 4.10 all print as "4.", pages 53 and 56 print as "5", "y(0)" as
# "y()". So each number in the caption of fig. 4.6 is the visible digits with an unknown number
# of those three digits put back. We took the shortest reading unless it failed to reproduce the
# described behaviour; the digits we put back are in brackets:
#
# | quantity | printed | ours |
# |---|---|---|
# | Euler step $h$ | ".1" | [0].[0]1 s |
# | CMAC quantisation levels | (lost) | [3][0][0] over $[0, 10]$ s |
# | $n_a$ | (lost) | [6] |
# | learning rate $\alpha$ | ".5" | [0].5 |
# | $k_p = k_v$ | ".5" | [0].5 |
# | output-limiting rate $\beta$ | ".2" | [0].2, and a tenth of it to compare |
# | passes, figs 4.6 / 4.7 | "8" / (lost) | 8 / [3] |
# | passes, figs 4.8 / 4.9 | (lost) / (lost) | [3][0] / [3][0] |
# | passes, figs 4.10 / 4.11 | "7" / "5" | 7[0] / 5[0] |
# | step time | (lost) | [6] s |
#
# Why these: $h = 0.01$ s keeps Euler's method close to the continuous plant; the shortest
# reading, 0.1 s, changes several verdicts (Sec. 11). $n_a$ of 36 or more (one lost digit away
# from 6) makes even the matched loop of fig. 4.6 grow, so $n_a$ is 3 or 6; we take 6 with 300
# levels (a tile then spans 0.2 s). The gains are the shortest reading;
# their weakness is what makes fig. 4.7's slow "front" visible (with 3.5 the whole trajectory
# converges almost at once — Sec. 10 returns to this). Fig. 4.10 shows the system of fig. 4.9
# after more passes; "3, then 7" is as possible as "30, then 70". We take the latter: in our step
# case the velocity error after the step is still *falling* from pass 6 to 7 (learning is not
# over), while from 30 to 70 it grows, which is what the thesis describes (numbers in Sec. 4).
# Sec. 11 re-runs every verdict under every reading one lost digit away from these, and under
# the other way of modelling the step.
#
# The thesis gives no reference trajectory and no initial mismatch. We use one period of
# $p_d(t) = \sin(2\pi t/10)$ over $10$ s, sampled so that Euler's method can follow it exactly
# (`reference_from_positions`), a step of $+0.5$ in $p_d$ at $t = 6$ s, and a starting state
# $y(0) = y_d(0) + (0.5, 0)$ for the mismatched cases. Training follows eq. (4.7) discretised by
# Euler: after each step every active weight moves by $h\,\alpha\,x_q$ (and by $-h\,\beta\,x_a$
# with output limiting).
#
# `study.Setup` holds these readings and `verdicts.Passes` the figures' pass counts; the five
# cases (a matched start, a wrong start, a step, and the step with a wrong start under two
# limiting rates) each train for 400 passes, keeping the passes the figures show. Their learning
# curves are in Sec. 6. The same cell trains the loops of every other reading that Sec. 11 needs
# (and fig. 4.5a's input form, Sec. 7), all in step: `batch.learn_many` runs the scalar loop's
# arithmetic on arrays, and its tests check it against the scalar loop value for value. A reading
# under which the matched loop's error grows over its first 20 passes is set aside first: fig. 4.6
# rules it out.

# %%
setup, n = study.Setup(), verdicts.Passes()
ref, ref_step, N_ITER = setup.reference(), setup.step_reference(), n.last
reads = sn.readings(setup, n)
kept, set_aside = sn.screen(reads)
ours = kept[0]
extra = {"mismatch": (6, 7), "step": (6, 7), "limited": (50,), "limited_low": (50,)}
trained = sn.train(kept, (*study.Setup.ROLES, "state"), N_ITER, extra=extra)
curves = {name: trained.curves(ours, [role])[role] for role, name in setup.case_names().items()}
held = verdicts.evaluate(sn.cases_of(ours, [trained]), n)
assert all(c.status == "completed" for c in curves.values())
print(f"{len(reads)} readings, {len(set_aside)} set aside; {len(trained.loops)} loops trained "
      f"together for {N_ITER} passes; ours: " + "; ".join(curves))

# %% [markdown]
# The loops are shared wherever a reading leaves them alone: a reading of $\beta$ trains only the
# two limited loops anew, a reading of a pass count trains nothing new and reads other stored
# passes, and the screen trains only the matched loop, for 20 passes. The loops of our reading
# are the ones the sections below show.
#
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
passes = [match.snapshots[i] for i in range(1, verdicts.FRONT_PASSES + 1)]
windows = study.window_errors(passes, ref, width=2.0)  # (pass, stretch)
fronts = [study.error_front(r, ref, tol=0.05) for r in passes]
show_table(study.front_rows(windows, fronts, width=2.0, tol=0.05), index="pass", fmt=".3f")
ratio8 = match.rms_error[7] / match.rms_error[0]
claims.add("Converges with y(0) = y_d(0), mostly after 8 passes", "Sec. 4.9, fig. 4.6",
           "almost converged after 8", f"RMS error {ratio8:.0%} of pass 1's after 8 passes",
           "confirmed", evidence=held["fig. 4.6"])
early, late = windows[2, 0], windows[2, 1:].max()
claims.add("Earlier times converge before later times", "Sec. 4.7, fig. 4.7", "qualitative",
           f"error front moves {fronts[0]:.2f} → {fronts[-1]:.2f} s over 8 passes; first 2 s "
           f"best in every pass (pass 3: max error {early:.3f} vs {late:.3f} later)",
           "confirmed", evidence=held["fig. 4.7"])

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
osc = ot.step_velocity
claims.target("Read figs 4.9/4.10 as the passes where the step's velocity error grows",
              "the chapter's reading rule (Sec. 2)", f"velocity error after the step "
              f"{osc[6]:.3f} → {osc[7]:.3f} (6 → 7 passes), {osc[30]:.3f} → {osc[70]:.3f} "
              "(30 → 70)", "met by 30 → 70, not by 6 → 7 (learning not over)",
              evidence=osc[7] < osc[6] and osc[70] > osc[30])

# %% [markdown]
# Right after the step, 30 passes in, the velocity error is many times what it is before the
# step, and the position takes more than a second to come back within 0.1 of $p_d$:

# %%
snap = stp.snapshots[30]
v_near = study.velocity_rms(snap, ref_step, setup.t_step, setup.t_step + 1.0)
v_before = study.velocity_rms(snap, ref_step, 0.0, setup.t_step - 0.5)
back = study.recovery_time(snap, ref_step, setup.t_step, tol=0.1)
xa_after, e, i_min = ot.step_after, mis.rms_error, mis.rms_error.argmin()
claims.add("With a starting mismatch the position oscillates and the oscillations grow with "
           "training", "Sec. 4.10, fig. 4.8", "qualitative", f"RMS error {e[i_min]:.3f} (pass "
           f"{i_min + 1}) → {e[-1]:.3f} (pass {N_ITER}); peak |x_a| {mis.peak_xa[29]:.2f} → "
           f"{mis.peak_xa[-1]:.2f} (pass 30 → {N_ITER})", "confirmed",
           evidence=held["fig. 4.8"])
claims.add("With a step the position mostly converges; the velocity oscillates near the step",
           "fig. 4.9", "qualitative", f"velocity RMS error {v_near:.3f} just after the step vs "
           f"{v_before:.3f} before; p back within 0.1 of p_d {back:.2f} s after the step",
           "confirmed", evidence=held["fig. 4.9"])
claims.add("Velocity oscillations after the step are larger after more passes", "fig. 4.10",
           "qualitative", f"{osc[30]:.3f} → {osc[70]:.3f} (30 → 70 passes)", "confirmed",
           evidence=held["fig. 4.10"])
claims.add("The step case continues to diverge with further training", "Sec. 4.10",
           "qualitative", f"x_a after the step {xa_after[70]:.2f} → {xa_after[N_ITER]:.2f} (70 → "
           f"{N_ITER} passes), but the velocity error levels off ({osc[N_ITER]:.3f})",
           "partly: the feed-forward diverges, the tracking error does not grow past pass 70",
           evidence=held["diverges (Sec. 4.10)"])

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
           "confirmed", evidence=held["x_a grows"])
claims.add("The overshoot's effects spread out from the mismatch points as oscillations",
           "Sec. 4.10", "qualitative", f"max |x_a| on t > 8 s: {late[30]:.2f} → "
           f"{late[N_ITER]:.2f} (mismatch case)", "confirmed", evidence=held["spreads"])

# %% [markdown]
# ## 5. Output limiting (fig. 4.11)
#
# With both a step and a wrong start, and $x_a$ trained towards zero at rate $\beta = 0.2$, the
# loop settles: there is a weight at each mismatch point where the pull of $x_q$ and the pull
# towards zero balance. The table compares the two rates: how much the peak feed-forward and
# the error still move between passes 50 and 400, how long the position takes after the step to
# come back within 0.1 of $p_d$, and the RMS error on $2 \le t < 5$ s, away from both mismatch
# points. "Settled" is this chapter's criterion, not the thesis's: the peak of $x_a$ and the RMS
# error move by less than 1 % and 0.01 from pass 50 to pass 400. Sec. 11 shows how narrowly our
# reading meets it, and that it fails when the step is modelled as an impulse in $v_d$.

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
           "confirmed", evidence=held["fig. 4.11"])
never = " (within 0.1 never, in the whole pass)" if np.isinf(lim[0.2].recovery) else ""
claims.add("Re-acquisition after the step depends on the limiting rate", "Sec. 4.11",
           "qualitative", f"{back[0.2]} (β = 0.2) vs {back[0.02]} (β = 0.02)",
           f"confirmed: the larger rate re-acquires more slowly{never}",
           evidence=held["re-acquisition"] and lim[0.2].recovery > lim[0.02].recovery)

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
           evidence=held["tracks except near"])
slope = {b: study.feedback_ratio(c.snapshots[N_ITER], ref_step, *setup.away())
         for b, c in lim_curve.items()}
claims.target("Limiting's equilibrium leaves x_q = (β/α) x_a away from the mismatch points",
              "the chapter's analysis (Sec. 5)", "least-squares x_q / x_a on "
              f"{setup.away()[0]:g}–{setup.away()[1]:g} s, pass {N_ITER}: " + ", ".join(
                  f"{v:.4f} (β/α = {b / setup.alpha:g})" for b, v in slope.items()),
              "met to 1 %", evidence=all(abs(v * setup.alpha / b - 1) < 0.01
                                         for b, v in slope.items()))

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
           f"1, {shares[N_ITER]:.1%} on pass {N_ITER}", "confirmed", evidence=held["Q to A"])

# %% [markdown]
# ## 7. The two input forms (fig. 4.5a and 4.5b)
#
# The thesis replaces $A$'s input $(y_d, \dot y_d)$ by $t$, arguing the two are equivalent on a
# repeated trajectory. We run fig. 4.5a's form too: a 3-input CMAC over $(p_d, v_d, \dot v_d)$
# ($\dot p_d = v_d$ is not repeated), 60 levels per axis. Its tiles are not tied to time, so one
# trajectory visits only a thin tube of the table; but what it learns is a function of the
# desired state, usable on any trajectory inside that tube.

# %%
strong = sn.find(kept, "k_p = k_v = 3.5")  # trained in Sec. 2 with the other readings
state_ctl, state_curve = trained.controller(ours, "state"), trained.curves(ours, ["state"])["state"]
state_strong = trained.curves(strong, ["state"])["state"]
assert state_curve.status == state_strong.status == "completed"
forms = {f"(y_d, ẏ_d), {state_ctl.cmac.n_weights} weights, k = 0.5": state_curve,
         "time, k = 0.5": match, "(y_d, ẏ_d), k = 3.5": state_strong}
show_table(study.curve_rows(forms, passes=(1, 8, N_ITER), peak_passes=()), index="input",
           fmt=".3g")
s_min, s8 = int(np.argmin(state_curve.rms_error)), state_curve.rms_error[7]
s_drop = state_strong.rms_error[-1] / state_strong.rms_error[0]
claims.target("With k_p = k_v = 3.5 the (y_d, ẏ_d) form converges too", "the chapter's "
              "analysis (Secs. 7, 10)", f"RMS error ×{s_drop:.1e} of pass 1's by pass {N_ITER}",
              "met: below 1 %", evidence=s_drop < 0.01)
claims.add("The (y_d, ẏ_d)-input form behaves like the time-input form on a repeated trajectory",
           "Sec. 4.9, fig. 4.5", "equivalent",
           f"same first 8 passes ({s8 / state_curve.rms_error[0]:.0%} vs {ratio8:.0%} of pass "
           f"1), but with k = 0.5 it drifts back to {state_curve.rms_error[-1]:.3f} by pass "
           f"{N_ITER}", "partly: equivalent early; long runs differ (Sec. 10)",
           evidence=held["fig. 4.5a"])

# %% [markdown]
# That both forms converge with the stronger gains is the book's finding, not the thesis's; it
# is a target row, as are the other findings of Secs. 8–10 and the rules by which Sec. 2 read the
# scan.
#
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
# (gains as weak as the unit mass's could not hold the arm up against its gravity torque on the
# first pass, as a target row below records). Both input forms learn for 200 passes, again
# together with the loops of the other readings. As a yardstick, the best feed-forward *affine*
# in $(p_d, v_d, a_d)$ — a linear plant's exact inverse — is fitted to $x^*$ by least squares
# and held fixed in the same PD loop, without learning.

# %%
joint = fel.arm_joint(irb120_point_mass())
m22, g2 = joint.params["inertia"], joint.params["gravity_torque"]
arm = sn.ArmCase(joint, kp=16 * m22, kv=5.6 * m22, amplitude=np.pi / 3, period=5.0)
ref_arm = arm.reference(setup)
weak = setup.controller(ref_arm, plant=joint).run_pass()  # k_p = k_v = 0.5, first pass
fall = np.abs(weak.y[:, 0] - ref_arm.y[:, 0]).max()
claims.target("The unit mass's gains cannot hold the arm joint up", "the chapter's choice of "
              "gains (Sec. 8)", f"k_p = k_v = {setup.k:g}: the first pass strays {fall:.2f} rad "
              f"from p_d (M22 = {m22:.2f} kg m², gravity torque {g2:.1f} N m)",
              "met: stronger gains needed", evidence=fall > 1.0)
trained_arm = sn.train(kept, ("arm_time", "arm_state"), verdicts.ARM_PASSES, arm=arm)
arm_ctl = {f: trained_arm.controller(ours, f"arm_{f}") for f in ("time", "state")}
arm_curve = {f: trained_arm.curves(ours, [f"arm_{f}"])[f"arm_{f}"] for f in ("time", "state")}
affine = yardsticks.affine_feedforward(arm_ctl["time"])
affine_err = sn.affine_error(setup, arm)  # RMS error of the loop under it, held fixed

# %%
show_table(study.curve_rows({f"{f} input": c for f, c in arm_curve.items()}, passes=(1, 200),
                            peak_passes=(200,)), index="arm joint", fmt=".3g")
figures.arm_inverse(arm_ctl, affine.fitted, arm_curve)
plt.show()
err = {form: cv.rms_error for form, cv in arm_curve.items()}
held |= verdicts.evaluate(sn.cases_of(ours, [trained, trained_arm], {setup.h: affine_err}), n)
claims.add("FBE learns the inverse of a nonlinear plant (the feed-forward copes with "
           "nonlinearity)", "Sec. 4.8", "qualitative",
           f"arm joint: error ÷{err['time'][0] / err['time'][-1]:.0f} (time input), "
           f"÷{err['state'][0] / err['state'][-1]:.0f} ((y_d, ẏ_d) input) to "
           f"{err['time'][-1]:.4f} rad; the best affine feed-forward leaves {affine_err:.4f} rad",
           "confirmed", evidence=held["nonlinear plant"])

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
# The table puts the trained controllers of the sections above against their floors; the
# findings drawn from it below are the book's own, so they go to the targets table.

# %%
learned = {"unit mass, t, y(0) = y_d(0)": trained.controller(ours, "matched"),
           "unit mass, t, starting mismatch": trained.controller(ours, "mismatch"),
           "unit mass, t, step + mismatch, β = 0.2": trained.controller(ours, "limited"),
           "unit mass, (y_d, ẏ_d), y(0) = y_d(0)": state_ctl,
           "arm joint, t": arm_ctl["time"], "arm joint, (y_d, ẏ_d)": arm_ctl["state"]}
gaps = yardsticks.floor_rows(learned)
show_table(gaps, index="plant, input, case",
           fmt={"residual RMS, online": ".4f", "least-squares floor": ".2e", "ratio": ".3g"})
online = {label: row["residual RMS, online"] for label, row in gaps.items()}
above = min(row["residual RMS, online"] - row["least-squares floor"] for row in gaps.values())
mis_ratio = online["unit mass, t, starting mismatch"] / online["unit mass, t, y(0) = y_d(0)"]
claims.target("No online weights beat the floor; at a mismatch they are far from any inverse",
              "the convex program (Sec. 9)", f"least margin online − floor {above:.2e}; at the "
              f"mismatch ×{mis_ratio:.0f} the matched start's residual", "met: more than ten "
              "times", evidence=above >= -1e-9 and mis_ratio > 10)
arm_state, arm_time = online["arm joint, (y_d, ẏ_d)"], online["arm joint, t"]
claims.target("The 3-input CMAC's torque chatters around x* by newton-metres", "the chapter's "
              "reading of the arm's figure (Sec. 8)", f"residual RMS {arm_state:.2f} N m, "
              f"{arm_time:.2f} N m with the time input", "met",
              evidence=arm_state > max(1.0, arm_time))

# %% [markdown]
# Online learning stays well above the floor even where it tracks almost perfectly (the arm
# joint: well under a milliradian). The gap is not at the frequencies that matter for tracking:
# the FBE error signal is $x_q$, which a double integrator and a PD make nearly blind to fast
# feed-forward errors, so those are neither corrected nor punished. The spectrum of the arm's
# residual shows it:

# %%
resid = arm_ctl["time"].feedforward() - arm_ctl["time"].target()
fast = yardsticks.energy_above(resid, setup.h, 1.0)
claims.target("The online residual lies at frequencies tracking is blind to", "the chapter's "
              "analysis (Sec. 9)", f"arm joint, time input: {fast:.1%} of its energy above 1 Hz "
              "(the reference is at 0.2 Hz)", "met: most of it", evidence=fast > 0.5)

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
strong_curve = trained.curves(strong, ["matched"])["matched"]  # k = 3.5, from Sec. 2
gain = match.rms_error[-1] / strong_curve.rms_error[-1]
claims.target("Weak gains push fast errors the wrong way; with k_v² ≥ k_p learning goes further",
              "the chapter's analysis (Sec. 10)", f"k = 0.5: Re L < 0 from {w_cross:.2f} rad/s; "
              f"k = 3.5: min Re L = {re_strong:.2e}, error at pass {N_ITER} ÷{gain:.0f}",
              "met: sign change at 1 rad/s, more than 100 times further",
              evidence=abs(w_cross - 1.0) < 0.05 and re_strong > 0 and gain > 100)

# %% [markdown]
# The same reason makes the timing of the thesis's figures a matter of the gains' reading: with
# $k_p = k_v \ge 3.5$ the front of fig. 4.7 is gone within a pass or two, and the slow growth of
# the velocity error between figs 4.9 and 4.10 changes with it (Sec. 11).
#
# ### The feedback loops, proved stable
#
# Learning needs a stable feedback loop under it: the PD law is what holds the plant on the
# reference while the CMAC is still wrong. With the ideal feed-forward (the inverse that the
# learning approaches) the tracking error $e = p - p_d$ of the arm joint obeys, to first order,
# $M_{22}\ddot e = -k_v\dot e - (k_p - G_2\sin p_d)\,e$: gravity softens the PD's stiffness
# above the horizontal and stiffens it below; for the unit mass $G_2 = 0$. Each loop is decided
# twice without rounding: the continuous matrix by the exact Routh test (`rigor.prove_hurwitz`)
# and the Euler step $I + hA$ that the simulation really iterates by the exact Schur–Cohn test
# (`rigor.prove_schur_stable`), both on the exact characteristic polynomial, with Arb's
# eigenvalue balls as the cross-check and the source of the margin. For a fixed damping both
# tests accept an interval of stiffness, so the two ends of the swing, $p_d = \pm 60°$, decide
# every pose in between. The arm joint with the unit mass's gains should be refuted at the top.
# (A stable matrix at every frozen pose is what "holding the joint" asks locally; it is not by
# itself a proof that the time-varying loop is stable.)

# %%
def pd_matrix(kp, kv, m=1.0, g=0.0, p=0.0):
    """The PD loop of a body M p'' + g cos p = x in (e, e'), linearised at the pose p."""
    return np.array([[0.0, 1.0], [(g * np.sin(p) - kp) / m, -kv / m]])


top = arm.amplitude
loops = {"unit mass, k = 0.5": pd_matrix(setup.k, setup.k),
         "unit mass, k = 3.5": pd_matrix(3.5, 3.5),
         "arm joint, top (+60°)": pd_matrix(arm.kp, arm.kv, m22, g2, top),
         "arm joint, bottom (−60°)": pd_matrix(arm.kp, arm.kv, m22, g2, -top),
         "arm joint, k = 0.5, top": pd_matrix(setup.k, setup.k, m22, g2, top)}
rigorous = []   # (claim, float margin, Verdict)
for what, M in loops.items():
    E = np.eye(2) + setup.h * M   # one Euler step of the loop as simulated
    rigorous += [(f"{what}: Hurwitz", -np.linalg.eigvals(M).real.max(), rigor.prove_hurwitz(M)),
                 (f"{what}: Euler step ρ < 1", 1 - np.abs(np.linalg.eigvals(E)).max(),
                  rigor.prove_schur_stable(E))]

# %% [markdown]
# The table gives, for each loop, the floating-point margin (the distance of the spectrum from
# the imaginary axis, or from the unit circle for the Euler step), the rigorous verdict, the
# proved lower bound of the same measure and the seconds each proof took:

# %%
show_table([{"claim": w, "float margin": float(f), "rigorous verdict": v.status,
             "proved margin": v.row()["lower"], "measure": v.measure, "seconds": v.seconds}
            for w, f, v in rigorous], fmt={"float margin": ".6g", "proved margin": ".6g",
                                           "seconds": ".1e"})
bad = [v for w, _, v in rigorous if w.startswith("arm joint, k = 0.5")]
good = [v for w, _, v in rigorous if not w.startswith("arm joint, k = 0.5")]
assert all(v.proved for v in good) and all(v.refuted and v.bounds[1] < 0 for v in bad)
print(f"{len(rigorous)} rigorous checks, {sum(v.seconds for *_, v in rigorous):.3f} s in all")
least, least_what = min((v.bounds[0], w) for w, _, v in rigorous if v.proved)
claims.target("Every PD loop the chapter runs is stable; the unit mass's gains not on the arm",
              "issue 19", f"{len(good)} proved exactly (least margin {least:.2e}, {least_what})"
              f"; k = 0.5 on the arm refuted, max Re λ ≥ {-bad[0].bounds[1]:.2f}", "met (proved)",
              evidence=all(v.proved for v in good) and len(bad) == 2)

# %% [markdown]
# Every loop the chapter trains is stable with a proved margin, the continuous matrix and the
# Euler step alike, and the step's margin $1 - \rho$ is, as it should be, about $h$ times the
# continuous one. The tightest is the arm at the top of its swing: there gravity takes all but
# a few per cent of the PD's stiffness, leaving a slow real pole near $-0.1$, so the chapter's
# $\omega_n = 4$ rad/s is not generous. With the unit mass's gains the joint at the top is an
# inverted pendulum, with a real eigenvalue near $+3.8$ proved to lie in the right half-plane:
# the local reason why the first pass of Sec. 8 strays.
#
# ## 11. How far the verdicts rest on the lost digits and on the step model
#
# Every verdict above was reached under one reading of the scan. Here each is re-applied, with
# the same test (`verdicts.VERDICTS`), under every reading *one lost digit away* from ours: a 0,
# 3 or 6 put back anywhere in the number, or one of the digits we put back dropped or swapped for
# another. A few settings restrict the candidates (a whole number of Euler steps per pass and
# none finer than ours; a CMAC tile at least two steps long; at least 2 s of the pass after the
# step), and the screen of Sec. 2 set aside the readings under which the matched loop grows. One
# reading changes one number. The table lists, per quantity, what was printed, our reading with
# the digits we put back in brackets, and what was swept.

# %%
assessment = sn.assess(kept, [trained, trained_arm], sn.affine_errors(kept, arm))
summary = report.summarise(assessment)
show_table(report.quantity_rows(kept, set_aside), index="quantity")
big_na = [lab for lab in set_aside if lab.startswith("n_a = ")]
claims.target("n_a of 36 or more (one digit from 6) makes the matched loop grow",
              "the chapter's screen (Sec. 2)", f"set aside: {report.compact(list(set_aside))}; "
              f"error ×{min(set_aside.values()):.1f} or more after 20 passes",
              "met: n_a is 3 or 6", evidence=len(big_na) == 4 and "n_a = 3" not in set_aside
              and all(set_aside[lab] > 1 for lab in big_na))

# %% [markdown]
# Two of the swept readings deserve a word. $h = 0.016$ s puts back a 6 and still divides the
# 10 s pass (625 steps), so it stays; finer steps than ours (0.001 s) would follow the continuous
# plant even more closely and cost ten times as much, and are left out. The limiting rates 30.2
# and 60.2 dwarf $\alpha$: with 60.2 the limited loop itself diverges (the "div." entries below),
# since each step then pulls the active weights back by more than they hold.

# %% [markdown]
# A reading *touches* a verdict when it changes a loop or a pass count that the verdict's test
# reads; only those readings count for it. The table gives each verdict's test and, per
# quantity, the readings that break it (✓ n: it holds under all n readings of that quantity that
# touch it; · : none touches it; div.: a loop it reads diverged):

# %%
show_table({k: {"test": verdicts.by_key(k).rule} | row
            for k, row in report.verdict_table(assessment).items()}, index="verdict")
h01 = assessment.outcome["h = 0.1"]
lost_h = [k for k, v in h01.items() if v is not True]
claims.target("Euler step 0.01 s rather than the shortest reading 0.1 s", "the chapter's "
              "reading (Sec. 2)", f"with h = 0.1, {len(lost_h)} of {len(h01)} verdicts no longer "
              f"hold: {', '.join(lost_h)}", "the step matters: with 0.01 s every verdict holds",
              evidence=len(lost_h) >= 3 and all(v is True for v in held.values()))

# %% [markdown]
# Two kinds of verdict come apart. The mechanism the thesis describes survives nearly every
# reading: the feed-forward grows at the mismatch points pass after pass, limiting trades a
# bias for boundedness (the smaller rate tracks better and peaks higher), control moves from
# $Q$ to $A$, and the arm joint's inverse is learned. The verdicts that fix *when* something
# happens rest on our reading: convergence by pass 8 (fig. 4.6), the front of fig. 4.7, the
# growth of the velocity error from fig. 4.9's pass to fig. 4.10's, and settling by pass 50
# (fig. 4.11) each fail under a good share of the readings one digit away. The pass counts
# themselves matter where the test spans them: if fig. 4.9 showed 3 passes the velocity error
# would still be falling between it and fig. 4.10, and if fig. 4.8 showed 300 passes the growth
# we measure up to pass 400 would be a hundred passes' worth. Fig. 4.6's "8" is safe: every
# reading of it (38 to 86 passes) keeps that verdict.

# %%
robust = {k for k, sm in summary.items() if not sm.verdict_text().startswith("rests on")}
assert {"x_a grows", "tracks except near", "Q to A", "nonlinear plant"} <= robust
assert not {"fig. 4.6", "fig. 4.7", "fig. 4.10", "fig. 4.11"} & robust
assert "passes, fig. 4.9 = 3" in summary["fig. 4.10"].failed
assert "passes, fig. 4.8 = 300" in summary["fig. 4.8"].failed
assert {"k_p = k_v = 3.5", "k_p = k_v = 6.5"} <= set(summary["fig. 4.7"].failed)
assert summary["fig. 4.11"].diverged == ("β = 60.2",) and "h = 0.016" in summary["fig. 4.6"].held
assert all(rd.label in summary["fig. 4.6"].held for rd in kept if rd.quantity.endswith("4.6"))

# %% [markdown]
# The step model is a choice, not a digit: the thesis does not say what $\dot y_d$ does at the
# discontinuity. Our step leaves $v_d$ continuous. The other model lets $v_d$ carry the step as
# Euler's method sees it, an impulse of $0.5/h$ on the last step before $t = 6$ s (the reference
# stays Euler-consistent). The PD then kicks at the step and the CMAC learns a spike there. The
# position error settles as before, but with $\beta = 0.2$ the spike keeps climbing long after
# pass 50, so fig. 4.11's verdict does not survive; nor do fig. 4.9's (the kick dominates the
# second after the step) and the step case's "diverges, but the error levels off". Under the
# digit readings, too, fig. 4.11's test passes only narrowly: the peak of $x_a$ creeps by about
# a per cent between passes 50 and 400 at most readings, and the 1 % bound is the book's.

# %%
imp = sn.find(kept, "step model = impulse in v_d")
lim_imp = verdicts.limiting_of(sn.cases_of(imp, [trained]), "limited", n)
settle = report.settles(assessment, [trained])
below = sum(v < 0.01 for v in settle.values())
print(f"impulse step, β = 0.2: peak |x_a| {lim_imp.peak[0]:.2f} (pass {n.fig411}) → "
      f"{lim_imp.peak[1]:.2f} (pass {n.last}), a change of {lim_imp.settle:.0%}; RMS error "
      f"drift {lim_imp.drift:.1e}")
print(f"digit readings: the peak changes {min(settle.values()):.2%}–{max(settle.values()):.1%} "
      f"(ours {lim[0.2].settle:.2%}); below 1 % under {below} of {len(settle)}")
assert lim_imp.settle > 0.25 and lim_imp.drift < 0.01 and below < len(settle) / 2
assert [k for k, sm in summary.items() if sm.step_model is False] == \
    ["fig. 4.9", "diverges (Sec. 4.10)", "fig. 4.11"]

# %% [markdown]
# Each verdict's sensitivity is a row of its own: the scan's text it rests on, how many of the
# readings that touch it keep it (and which break it), and whether it survives the impulse step.

# %%
# the rows above are in the order of VERDICTS; zip(strict=True) refuses a count that differs
for (what, where, *_), v in zip(list(claims.rows), verdicts.VERDICTS, strict=True):
    sm = summary[v.key]
    claims.add(f"Sensitivity: {what.replace(chr(92) + '|', '|')}", where,
               report.scan_text(sm, kept), sm.ours_text(), sm.verdict_text(),
               evidence=sm.base is True and sm.touched > 0)

# %% [markdown]
# No verdict of the rows above changes under our reading: the sweep re-derives each of them from
# the same loops (its reading "ours" holds them all). What changes is the weight they bear. Where
# a row says "rests on our reading", the thesis's figure is reproduced by our reconstruction of
# its caption, and one lost digit placed otherwise would not reproduce it; where it says
# "survives", the behaviour is the scheme's, whatever the scan lost.
#
# ## Claims checked
#
# The first fourteen rows are the thesis's claims under our reading of its digits; the next
# fourteen give, for each, how it fares under the other readings and the other step model
# (Sec. 11). The second table holds the book's own targets: the rules by which it read the scan,
# the choices it made where the thesis is silent, and the findings of its analysis beyond the
# source. None of them is a claim of the thesis, and each is checked like one.

# %%
claims.expect(28, 12)
claims.show()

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
# - Every verdict re-tested under every reading one lost digit away from ours and under the
#   other step model, with the loops of all readings trained together in one vectorised batch.
# - Every PD loop under the learning proved stable in exact arithmetic, continuous and as the
#   Euler step simulated (the arm joint at each frozen pose of its swing), and the unit mass's
#   gains proved unstable at the top of the arm's swing.
