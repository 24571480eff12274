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

# %%
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from ftcbook.arm.parameters import irb120_point_mass
from ftcbook.book.claims import ClaimsTable
from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning.cmac import CMAC

claims = ClaimsTable("thesis")
claim = claims.add

# %% [markdown]
# ## 1. The CMAC
#
# `ftcbook.learning.cmac.CMAC` is Albus's design: each input axis is quantised into a number of levels,
# there are $n_a$ tilings whose tiles span $n_a$ levels, and tiling $j$ is shifted by $j$ levels.
# An input switches on one tile per tiling and the output is the sum of those $n_a$ weights, so
# $d x_a/dw$ in eq. (4.7) is the 0/1 indicator of the active tiles. Optional hashing folds the
# tiles of a many-input CMAC into a fixed-size table. The tests check it against a brute-force
# table look-up in one, two and three dimensions. The key property for FBE is that
# generalisation is *local*: a change at one input reaches only inputs fewer than $n_a$ levels
# away, with a triangular weighting.

# %%
demo = CMAC(0.0, 1.0, 60, 6)
demo.update(0.5, 1.0)  # one unit step of eq. (4.7) at u = 0.5
u_grid = np.linspace(0, 1, 601)
response = demo.predict(u_grid)
reach = u_grid[response > 0]
print(f"one update at u = 0.5 changes the output on [{reach.min():.3f}, {reach.max():.3f}] only;"
      f" peak change {response.max():.0f} = n_a")
assert response.max() == 6 and reach.max() - reach.min() < 2 * 6 / 60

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

# %%
H, T_END, PERIOD = 0.01, 10.0, 10.0
LEVELS, N_A, ALPHA, K, BETA = 300, 6, 0.5, 0.5, 0.2
T_STEP, JUMP, MISMATCH = 6.0, 0.5, np.array([0.5, 0.0])
N = int(round(T_END / H))
ref = fel.reference_from_positions(np.sin(2 * np.pi * H * np.arange(N + 2) / PERIOD), H)
ref_step = ref.with_step(T_STEP, JUMP)
t = H * np.arange(N + 1)


def make(reference, beta=0.0, inputs="time", plant=None, kp=K, kv=K, alpha=ALPHA):
    """A fresh FBE loop (untrained CMAC) with the chapter's parameters."""
    if inputs == "time":
        cmac = CMAC(0.0, reference.duration, LEVELS, N_A)
    else:  # fig. 4.5a: a 3-input CMAC over (p_d, v_d, a_d), 60 levels per axis
        x = reference.state_inputs()
        span = x.max(0) - x.min(0)
        cmac = CMAC(x.min(0) - 0.05 * span, x.max(0) + 0.05 * span, 60, N_A)
    return fel.FBEController(plant or fel.unit_mass(), reference, cmac, kp, kv, alpha,
                             limit_rate=beta, inputs=inputs)


N_ITER = 400
SNAPS = (1, 3, 6, 7, 8, 30, 50, 70, N_ITER)
cases = {
    "y(0) = y_d(0)": (make(ref), None),
    "starting mismatch": (make(ref), ref.y[0] + MISMATCH),
    "reference step": (make(ref_step), None),
    "step + mismatch, limiting β = 0.2": (make(ref_step, BETA), ref.y[0] + MISMATCH),
    "step + mismatch, limiting β = 0.02": (make(ref_step, 0.02), ref.y[0] + MISMATCH),
}
curves = {name: ctl.learn(N_ITER, y0=y0, snapshots=SNAPS) for name, (ctl, y0) in cases.items()}
for name, c in curves.items():
    print(f"{name:36s} status {c.status}, RMS error after 1/8/50/{N_ITER} passes "
          f"{c.rms_error[0]:.3f}/{c.rms_error[7]:.3f}/{c.rms_error[49]:.3f}/{c.rms_error[-1]:.3f}"
          f", peak |x_a| {c.peak_xa[-1]:.2f}")
assert all(c.status == "completed" for c in curves.values())


def show(ax_p, ax_v, result, reference, label):
    """Position and velocity of one pass against the reference (dashed)."""
    ax_p.plot(t, reference.y[:, 0], "k--", lw=1)
    ax_v.plot(t, reference.y[:, 1], "k--", lw=1)
    ax_p.plot(t, result.y[:, 0], label=label)
    ax_v.plot(t, result.y[:, 1], label=label)


# %% [markdown]
# ## 3. Convergence from a matched start (figs 4.6 and 4.7)
#
# With $y(0) = y_d(0)$ the loop is nearly converged after 8 passes, with some velocity error
# left, and after 3 passes only the first part of the trajectory is tracked. The table below
# gives, pass by pass, the largest position error in each two-second stretch.

# %%
match = curves["y(0) = y_d(0)"]
fig, axes = plt.subplots(2, 2, figsize=(11, 5.5), sharex=True)
for col, it in enumerate((8, 3)):
    show(axes[0, col], axes[1, col], match.snapshots[it], ref, f"{it} passes")
    axes[0, col].set_title(f"Fig. 4.{6 + col} of the thesis, reproduced ({it} passes)")
axes[0, 0].set_ylabel("position $p$")
axes[1, 0].set_ylabel("velocity $v$")
for ax in axes[1]:
    ax.set_xlabel("t (s)")
fig.tight_layout()
plt.show()


# "Front": the first time the position error exceeds 0.05, for each of the first passes.
def front(result, reference, tol=0.05):
    bad = np.nonzero(np.abs(result.y[:, 0] - reference.y[:, 0]) > tol)[0]
    return reference.duration if bad.size == 0 else bad[0] * reference.h


probe = make(ref)
passes = [probe.run_pass() for _ in range(8)]
fronts = [front(r, ref) for r in passes]
# largest position error in each 2-s window of the trajectory, for passes 1-8
windows = np.array([[np.abs(r.y[(t >= a) & (t < a + 2), 0] - ref.y[(t >= a) & (t < a + 2), 0])
                     .max() for a in range(0, 10, 2)] for r in passes])
head = "| pass | " + " | ".join(f"max error, {a}–{a + 2} s" for a in range(0, 10, 2)) + " |"
body = [f"| {i + 1} | " + " | ".join(f"{e:.3f}" for e in row) + " |"
        for i, row in enumerate(windows)]
display(Markdown("\n".join([head, "|---" * 6 + "|", *body])))
print("time at which |p - p_d| first exceeds 0.05, passes 1-8:", np.round(fronts, 2))
ratio8 = match.rms_error[7] / match.rms_error[0]
print(f"RMS error after 8 passes is {ratio8:.1%} of the first pass's")
assert ratio8 < 0.15
assert np.all(windows[:, 0] < windows[:, 1:].min(axis=1))  # the first 2 s always best
assert np.all(np.diff(fronts[:7]) > 0) and fronts[-1] > 2 * fronts[0]
early, late = windows[2, 0], windows[2, 1:].max()
claim("Converges with y(0) = y_d(0), mostly after 8 passes", "Sec. 4.9, fig. 4.6",
      "almost converged after 8", f"RMS error {ratio8:.0%} of pass 1's after 8 passes", "confirmed")
claim("Earlier times converge before later times", "Sec. 4.7, fig. 4.7",
      "qualitative", f"error front moves {fronts[0]:.2f} → {fronts[-1]:.2f} s over 8 passes; "
      f"first 2 s best in every pass (pass 3: max error {early:.3f} vs {late:.3f} later)",
      "confirmed")

# %% [markdown]
# ## 4. Over-training at mismatch points (figs 4.8–4.10)
#
# A wrong starting state and a step in $p_d$ each create a place where $x_q$ cannot vanish.

# %%
mis, stp = curves["starting mismatch"], curves["reference step"]
fig, axes = plt.subplots(2, 3, figsize=(14, 5.5), sharex=True)
show(axes[0, 0], axes[1, 0], mis.snapshots[30], ref, "30 passes")
show(axes[0, 0], axes[1, 0], mis.snapshots[N_ITER], ref, f"{N_ITER} passes")
axes[0, 0].set_title("Fig. 4.8 of the thesis, reproduced (30 and 400 passes)")
axes[0, 0].legend(fontsize=8)
show(axes[0, 1], axes[1, 1], stp.snapshots[30], ref_step, "30 passes")
axes[0, 1].set_title("Fig. 4.9 of the thesis, reproduced (30 passes)")
show(axes[0, 2], axes[1, 2], stp.snapshots[70], ref_step, "70 passes")
axes[0, 2].set_title("Fig. 4.10 of the thesis, reproduced (70 passes)")
axes[0, 0].set_ylabel("position $p$")
axes[1, 0].set_ylabel("velocity $v$")
for ax in axes[1]:
    ax.set_xlabel("t (s)")
fig.tight_layout()
plt.show()

near = (t >= T_STEP) & (t < T_STEP + 1.0)  # the second after the step
after = t >= T_STEP + 0.5  # after the step's own transient


def vel_rms(result, reference, mask):
    return float(np.sqrt(np.mean((result.y[mask, 1] - reference.y[mask, 1]) ** 2)))


def xa_after(result):
    return float(np.abs(result.x_a[after[:-1]]).max())


k_step = int(round(T_STEP / H))
e_after = np.abs(stp.snapshots[30].y[k_step:, 0] - ref_step.y[k_step:, 0])
reacquire = np.argmax(e_after < 0.1) * H  # seconds until the error first drops below 0.1
assert np.any(e_after < 0.1) and reacquire > 1.0
v_near, v_before = (vel_rms(stp.snapshots[30], ref_step, m) for m in (near, t < T_STEP - 0.5))
osc = {i: vel_rms(stp.snapshots[i], ref_step, after) for i in (6, 7, 30, 70, N_ITER)}
xa_osc = {i: xa_after(stp.snapshots[i]) for i in (30, 70, N_ITER)}
i_min = int(np.argmin(mis.rms_error))
print(f"mismatch: RMS error least at pass {i_min + 1} ({mis.rms_error[i_min]:.3f}), "
      f"{mis.rms_error[-1]:.3f} after {N_ITER}; peak |x_a| {mis.peak_xa[29]:.2f} → "
      f"{mis.peak_xa[-1]:.2f}")
print(f"step, 30 passes: velocity RMS error {v_near:.3f} in the second after the step, "
      f"{v_before:.3f} before it; position back within 0.1 of p_d {reacquire:.2f} s after it")
print("step: velocity RMS error for t > 6.5 s after 6/7/30/70/400 passes "
      + "/".join(f"{v:.3f}" for v in osc.values()) + "; max |x_a| there "
      + "/".join(f"{v:.2f}" for v in xa_osc.values()))
assert mis.rms_error[-1] > 1.5 * mis.rms_error[i_min] and mis.peak_xa[-1] > 3 * mis.peak_xa[29]
assert v_near > 5 * v_before and osc[70] > 1.2 * osc[30] and osc[7] < osc[6]
assert xa_osc[N_ITER] > 2 * xa_osc[70] and xa_osc[70] > xa_osc[30]
claim("With a starting mismatch the position oscillates and the oscillations grow with training",
      "Sec. 4.10, fig. 4.8", "qualitative",
      f"RMS error {mis.rms_error[i_min]:.3f} (pass {i_min + 1}) → {mis.rms_error[-1]:.3f} "
      f"(pass {N_ITER})", "confirmed")
claim("With a step the position mostly converges; the velocity oscillates near the step",
      "fig. 4.9", "qualitative",
      f"velocity RMS error {v_near:.3f} just after the step vs {v_before:.3f} before",
      "confirmed")
claim("Velocity oscillations after the step are larger after more passes", "fig. 4.10",
      "qualitative", f"{osc[30]:.3f} → {osc[70]:.3f} (30 → 70 passes)", "confirmed")
claim("The step case continues to diverge with further training", "Sec. 4.10", "qualitative",
      f"x_a after the step {xa_osc[70]:.2f} → {xa_osc[N_ITER]:.2f} (70 → {N_ITER} passes), but "
      f"the velocity error levels off ({osc[N_ITER]:.3f})",
      "partly: the feed-forward diverges, the tracking error does not grow past pass 70")

# %% [markdown]
# With the weak printed gains the position needs a few seconds to climb onto the raised
# reference: "mostly converged" in fig. 4.9 holds for the trajectory as a whole, not for the
# stretch right after the step, where no feed-forward can help.
#
# The mechanism is the one the thesis describes: at a mismatch point $x_q$ keeps its sign pass
# after pass, so $x_a$ there integrates it. The feed-forward that builds up at the start and at
# the step is plotted below: it grows pass after pass, and in the mismatch case the oscillation
# it starts spreads along the whole trajectory, growing as it goes.

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 3.2), sharey=False)
for it in (30, 70, N_ITER):
    axes[0].plot(t[:-1], mis.snapshots[it].x_a, label=f"{it} passes")
    axes[1].plot(t[:-1], stp.snapshots[it].x_a, label=f"{it} passes")
axes[0].set_title("$x_a$, starting mismatch")
axes[1].set_title("$x_a$, reference step at t = 6 s")
for ax in axes:
    ax.set_xlabel("t (s)")
    ax.legend(fontsize=8)
fig.tight_layout()
plt.show()
tt = t[:-1]
start_xa = {i: float(np.abs(mis.snapshots[i].x_a[tt < 0.5]).max()) for i in (30, 70, N_ITER)}
late_xa = {i: float(np.abs(mis.snapshots[i].x_a[tt >= 8]).max()) for i in (30, 70, N_ITER)}
step_xa = {i: float(np.abs(stp.snapshots[i].x_a[np.abs(tt - T_STEP) < 0.5]).max())
           for i in (30, 70, N_ITER)}
print("mismatch case, max |x_a| on t < 0.5 s after 30/70/400 passes: "
      + "/".join(f"{v:.2f}" for v in start_xa.values()) + "; on t > 8 s: "
      + "/".join(f"{v:.2f}" for v in late_xa.values()))
print("step case, max |x_a| within 0.5 s of the step: "
      + "/".join(f"{v:.2f}" for v in step_xa.values()))
assert start_xa[30] < start_xa[70] < start_xa[N_ITER]
assert step_xa[30] < step_xa[70] < step_xa[N_ITER]
assert late_xa[N_ITER] > 10 * late_xa[30]
claim("x_a grows at the mismatch points every pass (over-training)", "Sec. 4.10",
      "qualitative", f"max |x_a| near t = 0: {start_xa[30]:.2f} → {start_xa[N_ITER]:.2f}; near "
      f"the step: {step_xa[30]:.2f} → {step_xa[N_ITER]:.2f} (30 → {N_ITER} passes)", "confirmed")
claim("The overshoot's effects spread out from the mismatch points as oscillations",
      "Sec. 4.10", "qualitative", f"max |x_a| on t > 8 s: {late_xa[30]:.2f} → "
      f"{late_xa[N_ITER]:.2f} (mismatch case)", "confirmed")

# %% [markdown]
# ## 5. Output limiting (fig. 4.11)
#
# With both a step and a wrong start, and $x_a$ trained towards zero at rate $\beta = 0.2$, the
# loop settles: there is a weight at each mismatch point where the pull of $x_q$ and the pull
# towards zero balance.

# %%
lim, lim2 = (curves[f"step + mismatch, limiting β = {b}"] for b in (0.2, 0.02))
fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
show(axes[0], axes[1], lim.snapshots[50], ref_step, "β = 0.2")
axes[0].set_title("Fig. 4.11 of the thesis, reproduced (50 passes)")
axes[0].set_ylabel("position $p$")
axes[1].set_ylabel("velocity $v$")
axes[1].set_xlabel("t (s)")
fig.tight_layout()
plt.show()

settle = abs(lim.peak_xa[-1] - lim.peak_xa[49]) / lim.peak_xa[-1]
drift = abs(lim.rms_error[-1] - lim.rms_error[49])
print(f"β = 0.2: peak |x_a| {lim.peak_xa[49]:.3f} after 50 passes, {lim.peak_xa[-1]:.3f} after "
      f"{N_ITER}; RMS error {lim.rms_error[49]:.3f} → {lim.rms_error[-1]:.3f}")


def recovery(result, reference, tol=0.1):
    """Seconds after the step until the position error first falls below tol."""
    k0 = int(round(T_STEP / H))
    ok = np.nonzero(np.abs(result.y[k0:, 0] - reference.y[k0:, 0]) < tol)[0]
    return np.inf if ok.size == 0 else ok[0] * H


rec = {b: recovery(c.snapshots[N_ITER], ref_step) for b, c in ((0.2, lim), (0.02, lim2))}
away = t < T_STEP - 1.0
bias = {b: float(np.sqrt(np.mean((c.snapshots[N_ITER].y[away & (t > 2), 0]
                                  - ref_step.y[away & (t > 2), 0]) ** 2)))
        for b, c in ((0.2, lim), (0.02, lim2))}
shown = {b: "never" if np.isinf(r) else f"{r:.2f} s" for b, r in rec.items()}
print(f"re-acquisition after the step (|error| < 0.1): {shown[0.2]} with β = 0.2, "
      f"{shown[0.02]} with β = 0.02")
print(f"RMS error on 2 s < t < 5 s (away from the mismatch points): {bias[0.2]:.3f} with "
      f"β = 0.2, {bias[0.02]:.3f} with β = 0.02")
assert settle < 0.01 and drift < 0.01
assert rec[0.2] > rec[0.02]
claim("Output limiting restores convergence with a step and a wrong start", "Sec. 4.11, fig. 4.11",
      "converged after 5(0) passes",
      f"peak |x_a| changes {settle:.2%} between passes 50 and {N_ITER}", "confirmed")
claim("Re-acquisition after the step depends on the limiting rate", "Sec. 4.11", "qualitative",
      f"{shown[0.2]} (β = 0.2) vs {shown[0.02]} (β = 0.02)",
      "confirmed: the larger rate re-acquires more slowly (here never within 0.1)")

# %% [markdown]
# The price of limiting is plain in the numbers: away from the mismatch points the equilibrium of
# the two rules leaves $x_q = (\beta/\alpha)\,x_a$, a feedback effort the feed-forward never takes
# over. With $\beta = 0.2$ that is 40 % of $x_a$ and the tracking error stays large everywhere;
# with $\beta = 0.02$ the bias is several times smaller, but the weights at the mismatch points
# climb several times higher before they balance (numbers above and in the table of Sec. 6).

# %%
assert bias[0.02] < bias[0.2] and lim2.peak_xa[-1] > lim.peak_xa[-1]
claim("Position tracks the reference reasonably well except near the mismatch points",
      "Sec. 4.11", "qualitative",
      f"RMS error away from them {bias[0.2]:.3f} (β = 0.2), {bias[0.02]:.3f} (β = 0.02)",
      "holds for β = 0.02; with β = 0.2 the bias x_q = (β/α) x_a spoils tracking everywhere")

# %% [markdown]
# ## 6. Learning curves
#
# RMS position error and peak $|x_a|$ for every pass of every case. Matched start and output
# limiting settle; with a mismatch and no limiting the feed-forward peak keeps growing — in the
# mismatch case the error grows with it, in the step case the error stays level.

# %%
fig, axes = plt.subplots(1, 2, figsize=(13, 4))
for name, c in curves.items():
    it = np.arange(1, len(c.rms_error) + 1)
    axes[0].semilogy(it, c.rms_error, label=name)
    axes[1].semilogy(it, c.peak_xa, label=name)
axes[0].set_ylabel("RMS position error per pass")
axes[1].set_ylabel("peak $|x_a|$ per pass")
for ax in axes:
    ax.set_xlabel("iteration (pass)")
axes[0].legend(fontsize=8)
fig.tight_layout()
plt.show()
rows = ["| case | RMS error, pass 1 | pass 8 | pass 50 | pass 400 | peak \\|x_a\\|, pass 50 | "
        "pass 400 |", "|---|---|---|---|---|---|---|"]
for name, c in curves.items():
    rows.append(f"| {name} | {c.rms_error[0]:.3f} | {c.rms_error[7]:.3f} | {c.rms_error[49]:.3f}"
                f" | {c.rms_error[-1]:.3f} | {c.peak_xa[49]:.2f} | {c.peak_xa[-1]:.2f} |")
display(Markdown("\n".join(rows)))

# %% [markdown]
# After training on the matched trajectory the feedback does little: the fully trained
# controller leans on $A$, and $Q$ is left only for disturbances (Sec. 4.8).

# %%
def share(result):
    """RMS of the feedback x_q over RMS of the whole input x_a + x_q, over one pass."""
    return float(np.sqrt(np.mean(result.x_q ** 2) / np.mean((result.x_a + result.x_q) ** 2)))


shares = {i: share(match.snapshots[i]) for i in (1, 8, N_ITER)}
print("matched start: RMS x_q / RMS x after 1/8/400 passes: "
      + "/".join(f"{v:.3f}" for v in shares.values()))
assert shares[N_ITER] < 0.1 * shares[1] and shares[N_ITER] < shares[8]
claim("When trained, feedback has little effect; control moves from Q to A", "Secs. 4.6, 4.8",
      "qualitative", f"x_q carries {shares[1]:.0%} of the input on pass 1, "
      f"{shares[N_ITER]:.1%} on pass {N_ITER}", "confirmed")

# %% [markdown]
# ## 7. The two input forms (fig. 4.5a and 4.5b)
#
# The thesis replaces $A$'s input $(y_d, \dot y_d)$ by $t$, arguing the two are equivalent on a
# repeated trajectory. We run fig. 4.5a's form too: a 3-input CMAC over $(p_d, v_d, \dot v_d)$
# ($\dot p_d = v_d$ is not repeated), 60 levels per axis. Its tiles are not tied to time, so one
# trajectory visits only a thin tube of the table; but what it learns is a function of the
# desired state, usable on any trajectory inside that tube.

# %%
state_ctl = make(ref, inputs="state")
state_curve = state_ctl.learn(N_ITER)
state_strong = make(ref, inputs="state", kp=3.5, kv=3.5).learn(N_ITER)
s_min = int(np.argmin(state_curve.rms_error))
print(f"(y_d, y_d') input, {state_ctl.cmac.n_weights} weights, k = 0.5: RMS error "
      f"{state_curve.rms_error[0]:.3f} → {state_curve.rms_error[7]:.3f} (pass 8), least "
      f"{state_curve.rms_error[s_min]:.3f} (pass {s_min + 1}), {state_curve.rms_error[-1]:.3f} "
      f"(pass {N_ITER}); time input {match.rms_error[7]:.3f} (8), {match.rms_error[-1]:.3f}"
      f" ({N_ITER})")
print(f"(y_d, y_d') input, k = 3.5: {state_strong.rms_error[0]:.3f} → "
      f"{state_strong.rms_error[-1]:.2e} (pass {N_ITER})")
assert state_curve.status == "completed" and state_strong.status == "completed"
assert state_curve.rms_error[7] < 0.15 * state_curve.rms_error[0]
assert state_curve.rms_error[-1] > 3 * state_curve.rms_error[s_min]
assert state_strong.rms_error[-1] < 0.01 * state_strong.rms_error[0]
claim("The (y_d, ẏ_d)-input form behaves like the time-input form on a repeated trajectory",
      "Sec. 4.9, fig. 4.5", "equivalent",
      f"same first 8 passes ({state_curve.rms_error[7] / state_curve.rms_error[0]:.0%} vs "
      f"{match.rms_error[7] / match.rms_error[0]:.0%} of pass 1), but with k = 0.5 it drifts back"
      f" to {state_curve.rms_error[-1]:.3f} by pass {N_ITER}",
      "partly: equivalent early; long runs differ (Sec. 10)")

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
# torque on the first pass).

# %%
joint = fel.arm_joint(irb120_point_mass())
m22, g2 = joint.params["inertia"], joint.params["gravity_torque"]
ref_arm = fel.reference_from_positions(np.pi / 3 * np.sin(2 * np.pi * H * np.arange(N + 2) / 5),
                                       H)
arm_ctl = {form: make(ref_arm, inputs=form, plant=joint, kp=16 * m22, kv=5.6 * m22)
           for form in ("time", "state")}
arm_curve = {form: c.learn(200) for form, c in arm_ctl.items()}
x_star = arm_ctl["time"].target()
features = np.column_stack([ref_arm.state_inputs(), np.ones(N)])
affine = np.linalg.lstsq(features, x_star, rcond=None)[0]
affine_rms = float(np.sqrt(np.mean((features @ affine - x_star) ** 2)))
arm_fit = {form: fel.best_feedforward(c) for form, c in arm_ctl.items()}
arm_online = {form: fel.feedforward_residual(c) for form, c in arm_ctl.items()}
print(f"M22 = {m22:.3f} kg m^2, G2(0) = {g2:.2f} N m")
for form in ("time", "state"):
    cv = arm_curve[form]
    print(f"{form:5s} input: RMS error {cv.rms_error[0]:.3f} → {cv.rms_error[-1]:.4f} rad; "
          f"feed-forward residual {arm_online[form]:.2f} N m online, "
          f"{arm_fit[form].residual_rms:.3f} N m best")
# the same PD loop with the best affine feed-forward held fixed (no learning)
affine_pass = arm_ctl["time"].run_pass(feedforward=features @ affine)
affine_err = affine_pass.rms_error(ref_arm)
print(f"best affine feed-forward in (p_d, v_d, a_d): residual {affine_rms:.2f} N m; with it the "
      f"loop tracks to {affine_err:.4f} rad RMS")

fig, axes = plt.subplots(1, 2, figsize=(13, 3.6))
axes[0].plot(t[:-1], x_star, "k--", label="perfect inverse $x^*$")
axes[0].plot(t[:-1], arm_ctl["time"].feedforward(), label="learned $x_a$ (time input)")
axes[0].plot(t[:-1], arm_ctl["state"].feedforward(), label="learned $x_a$ ((y_d, ẏ_d) input)",
             alpha=0.8)
axes[0].plot(t[:-1], features @ affine, ":", label="best affine fit")
axes[0].set_xlabel("t (s)")
axes[0].set_ylabel("joint torque (N m)")
axes[0].legend(fontsize=8)
for form, cv in arm_curve.items():
    axes[1].semilogy(np.arange(1, 201), cv.rms_error, label=f"{form} input")
axes[1].set_xlabel("iteration (pass)")
axes[1].set_ylabel("RMS joint-angle error (rad)")
axes[1].legend(fontsize=8)
fig.tight_layout()
plt.show()
assert all(cv.status == "completed" and cv.rms_error[-1] < 0.02 * cv.rms_error[0]
           for cv in arm_curve.values())
assert affine_err > 10 * max(cv.rms_error[-1] for cv in arm_curve.values())
claim("FBE learns the inverse of a nonlinear plant (the feed-forward copes with nonlinearity)",
      "Sec. 4.8", "qualitative",
      f"arm joint: error ÷{arm_curve['time'].rms_error[0] / arm_curve['time'].rms_error[-1]:.0f} "
      f"(time input), ÷{arm_curve['state'].rms_error[0] / arm_curve['state'].rms_error[-1]:.0f} "
      f"((y_d, ẏ_d) input) to {arm_curve['time'].rms_error[-1]:.4f} rad; the best affine "
      f"feed-forward leaves {affine_err:.4f} rad", "confirmed")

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

# %%
rows = ["| plant, input, case | residual RMS, online | least-squares floor | ratio |",
        "|---|---|---|---|"]
gaps = {}
for label, (ctl, _) in [("unit mass, t, y(0) = y_d(0)", cases["y(0) = y_d(0)"]),
                        ("unit mass, t, starting mismatch", cases["starting mismatch"]),
                        ("unit mass, t, step + mismatch, β = 0.2",
                         cases["step + mismatch, limiting β = 0.2"]),
                        ("unit mass, (y_d, ẏ_d), y(0) = y_d(0)", (state_ctl, None)),
                        ("arm joint, t", (arm_ctl["time"], None)),
                        ("arm joint, (y_d, ẏ_d)", (arm_ctl["state"], None))]:
    fit = fel.best_feedforward(ctl)
    online = fel.feedforward_residual(ctl)
    gaps[label] = (online, fit.residual_rms)
    rows.append(f"| {label} | {online:.4f} | {fit.residual_rms:.2e} | "
                f"{online / max(fit.residual_rms, 1e-12):.3g} |")
display(Markdown("\n".join(rows)))
assert all(online >= floor - 1e-9 for online, floor in gaps.values())
m_online, m_floor = gaps["unit mass, t, y(0) = y_d(0)"]
bad_online = gaps["unit mass, t, starting mismatch"][0]
assert bad_online > 10 * m_online

# %% [markdown]
# Online learning stays well above the floor even where it tracks almost perfectly (the arm
# joint: well under a milliradian). The gap is not at the frequencies that matter for tracking:
# the FBE error signal is $x_q$, which a double integrator and a PD make nearly blind to fast
# feed-forward errors, so those are neither corrected nor punished. The spectrum of the arm's
# residual shows it:

# %%
resid = arm_ctl["time"].feedforward() - x_star
spec = np.abs(np.fft.rfft(resid)) ** 2
freq = np.fft.rfftfreq(resid.size, H)
fast = spec[freq > 1.0].sum() / spec.sum()
print(f"arm joint, time input: {fast:.1%} of the feed-forward residual's energy lies above 1 Hz "
      f"(the reference is at 0.2 Hz)")
assert fast > 0.5
print(f"mismatch case: online residual {bad_online:.3f} vs {m_online:.3f} from a matched start")

# %% [markdown]
# At a mismatch the weights are far from any inverse: the over-trained spikes are not an
# approximation of $x^*$ but a response to an error no feed-forward can remove.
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


def re_l(kp, kv):
    s = 1j * w_grid
    return ((kv * s + kp) / (s ** 2 + kv * s + kp)).real


w_cross = w_grid[np.argmax(re_l(0.5, 0.5) < 0)]
strong = make(ref, kp=3.5, kv=3.5).learn(N_ITER)
print(f"k = 0.5: Re L < 0 from {w_cross:.2f} rad/s; k = 3.5: min Re L = {re_l(3.5, 3.5).min():.2e}")
print(f"matched start, pass {N_ITER}: RMS error {match.rms_error[-1]:.2e} (k = 0.5) vs "
      f"{strong.rms_error[-1]:.2e} (k = 3.5)")
assert abs(w_cross - 1.0) < 0.05 and re_l(3.5, 3.5).min() > 0
assert strong.rms_error[-1] < 0.01 * match.rms_error[-1]

# %% [markdown]
# ## Claims checked

# %%
display(Markdown(claims.markdown()))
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
