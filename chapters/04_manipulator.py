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
# # A 3-DOF manipulator: kinematics, Newton–Euler dynamics and observer-based control
#
# > IK on every branch, Newton–Euler checked against Drake and Pinocchio, observers that fail.
#
# **Source.** X. Yan, *Modelling and Control of Advanced Mechatronic System*, PhD thesis,
# University of Manchester, 2017, chapter 3 (pp. 37–59). Equation and figure numbers below are the
# thesis's. The thesis's later chapters (fault-matrix fault-tolerant control, set-point
# re-planning; chapters 5 and 6 here) work on their own smaller examples; chapter 7 uses one joint
# of the arm modelled here as its nonlinear plant.
#
# The thesis models a three-joint arm whose proportions follow the ABB IRB 120: a base joint about
# the vertical axis carries a short horizontal link, and two further links swing in the vertical
# plane that contains it. From the chain of homogeneous transforms it derives the dynamics by
# Newton's and Euler's laws, solves the inverse kinematics geometrically, and closes the loop by
# feedback linearisation: with the nonlinear terms cancelled each joint becomes a double
# integrator, stabilised by a gain from Ackermann's formula and fed by a Luenberger observer that
# only sees the joint angles.
#
# This chapter does the same with a library you can test, and asks of every printed formula
# whether it holds. It uses the thesis's convention that **world $y$ is vertical**.

# %%

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import HTML, Markdown, display

from ftcbook.arm import kinematics as kin
from ftcbook.arm import multibody as mb
from ftcbook.arm import newton_euler as ne
from ftcbook.arm.computed_torque import DOUBLE_INTEGRATOR, simulate
from ftcbook.arm.observers import full_order_observer, reduced_order_observer
from ftcbook.arm.parameters import (
    IRB120_LENGTHS,
    IRB120_MASSES,
    irb120_distributed,
    irb120_point_mass,
)
from ftcbook.book.claims import ClaimsTable
from ftcbook.book.manifest import read_json
from ftcbook.control.linear_design import (
    controllability_matrix,
    observability_matrix,
    observer_gain,
    state_feedback_gain,
)

claims = ClaimsTable("thesis")  # the "claims checked" table, filled as claims are proved
claim = claims.add


point, dist = irb120_point_mass(), irb120_distributed()

# %% [markdown]
# ## 1. The model
#
# Frames follow Craig's convention (Sec. 3.1): joint $i$ turns about the local $z$ axis of frame
# $i$ and link $i$ lies along its local $x$ axis. The pose of frame $i$ in frame $i-1$ is a fixed
# rotation, a translation along the previous link and a rotation $R_z(\theta_i)$ — the product of
# eq. (3.5), translation times rotation:
#
# $$ {}^{i-1}_{\;i}T = \begin{bmatrix} R_{\text{fix},i}\,R_z(\theta_i) & {}^{i-1}P_i \\ 0 & 1
# \end{bmatrix}, \qquad {}^{i}_{i-1}T = \left({}^{i-1}_{\;i}T\right)^{-1}. \tag{3.5–3.6}$$
#
# Frame 1's $z$ is world $y$ (joint 1 vertical), frame 2's $z$ is horizontal and normal to link 1,
# so $\theta_2$ is link 2's **elevation** above the horizontal and $\theta_3$ the elbow angle
# relative to link 2. Closing the chain gives the tool position in closed form:
#
# $$ p = \big(r\cos\theta_1,\; h,\; -r\sin\theta_1\big),\quad
# r = l_1 + l_2\cos\theta_2 + l_3\cos(\theta_2+\theta_3),\quad
# h = l_2\sin\theta_2 + l_3\sin(\theta_2+\theta_3). $$
#
# The thesis says its values are "based on" the IRB 120 (Sec. 3.5) but lists none. We take the
# joint offsets and link masses of the ROS-Industrial description of that robot
# (`abb_irb120_support`, `irb120_3_58_macro.xacro`), lumping the wrist links 4–6 into link 3.
# Two mass models are built: the thesis's (each mass a point at the end of its link, no inertia;
# assumptions 1–4 of Sec. 3.2) and a distributed one (centre of mass at mid-link, the URDF's
# central inertia tensors). The thesis's geometry is not the real robot's — the IRB 120's first
# offset is vertical — so the second model is a realistic-magnitude test case, not the ABB arm.

# %%
display(Markdown(
    "| link | length (m) | mass (kg) | where from |\n|---|---|---|---|\n"
    + "\n".join(f"| {i + 1} | {L:.3f} | {m:.3f} | {src} |" for i, (L, m, src) in enumerate(zip(
        IRB120_LENGTHS, IRB120_MASSES,
        ["joint 2 offset 0.29 m; link_1 mass", "joint 3 offset 0.27 m; link_2 mass",
         "0.302 + 0.072 m to the flange; links 3–6 masses"], strict=True)))))

# The closed form equals the chained transforms of eq. (3.5), and Drake's own kinematics.
rng = np.random.default_rng(1)
Q = rng.uniform(-np.pi, np.pi, (500, 3))
chain = kin.link_transforms(point, Q)[:, 3, :3, 3]
plant, context = mb.drake_plant(point)
fk_gap = max(np.abs(chain - kin.forward_kinematics(point, Q)).max(),
             np.abs(mb.drake_tool_position(plant, context, Q) - kin.forward_kinematics(point, Q))
             .max())
print(f"closed-form FK vs transform chain vs Drake, 500 poses: max gap {fk_gap:.1e} m")
assert fk_gap < 1e-12

# %% [markdown]
# ## 2. Inverse kinematics: every branch, and what the printed formulas get
#
# Given a tool position $p$, joint 1 either faces the target, $\theta_1=\operatorname{atan2}(-p_z,
# p_x)$, or turns away from it ($\theta_1+\pi$, the arm folding back over its base). Either way the
# rest is a planar two-link problem: with $m$ the horizontal distance from joint 2 to the target
# (eq. 3.19, negative when it lies behind joint 2) and $n$ the distance (eq. 3.20), the law of
# cosines fixes $\cos\theta_3 = (m^2+p_y^2-l_2^2-l_3^2)/(2l_2l_3)$, elbow up or down, and then
# $\theta_2 = \operatorname{atan2}(p_y, m) - \operatorname{atan2}(l_3\sin\theta_3,
# l_2+l_3\cos\theta_3)$. So a target has 0, 2 or 4 solutions. `kinematics.inverse_kinematics`
# returns them all, and refuses an unreachable target with a clear error:

# %%
p_demo = np.array([0.1, 0.2, 0.05])
branches = kin.inverse_kinematics(point, p_demo)
print(f"{len(branches)} branches reach {p_demo}:")
print(np.degrees(branches).round(2))
assert np.abs(kin.forward_kinematics(point, branches) - p_demo).max() < 1e-12
try:
    kin.inverse_kinematics(point, [1.2, 0.0, 0.0])
except kin.UnreachableTargetError as err:
    print("refused:", err)

# %% [markdown]
# The thesis prints (eqs. 3.18–3.25)
#
# $$\theta_1 = \pm\arccos\frac{P_x}{\sqrt{P_x^2+P_z^2}},\qquad
# \varphi = \arccos\frac{l_2^2+n^2-l_3^2}{2l_2n},$$
# $$\theta_2 = \arccos\frac{P_y}{n} \mp \varphi,\qquad
# \theta_3 = \arcsin\frac{P_y - l_2\sin\theta_2}{l_3} - \theta_2 \;\;(P_y\ge 0),\qquad
# \theta_3 = \arcsin\frac{P_y - l_2\sin\theta_2}{l_3}\;\;(P_y<0).$$
#
# Two readings are possible. In (3.23) $l_2\sin\theta_2$ is the elbow's height, so $\theta_2$ is
# an elevation; but $\arccos(P_y/n)$ in (3.22) is the angle of the target line **from the
# vertical**. Whichever reading one takes, one of the two equations is inconsistent with it, and
# (3.25) drops the $-\theta_2$ of (3.23). The pipeline `workspace_manipulator` evaluates the
# printed formulas on a $25^3$ grid of targets, under both readings and both signs of (3.18), and
# again with the two smallest repairs (turn (3.22)'s angle into an elevation,
# $\theta_2\mapsto\pi/2-\theta_2$, and give (3.25) its $-\theta_2$).

# %%
ws = read_json("data/manipulator/workspace.json", "pipelines")
grid = ws["cartesian_grid"]
rows = ["| formulas | exact (error < 1 µm) | median error | exact where target in front of joint 2 "
        "and forearm outward |", "|---|---|---|---|"]
for name, r in grid["thesis"].items():
    rows.append(f"| {name} | {100 * r['fraction_exact']:.1f} % | {r['median_error_m']:.3g} m | "
                f"{100 * r['fraction_exact_where_forearm_outward']:.1f} % |")
rows.append(f"| ours, all branches (atan2) | 100 % of {grid['n_reachable']} reachable targets | — "
            f"| max error {grid['max_fk_error_m']:.1e} m |")
display(Markdown("\n".join(rows)))
jg = ws["joint_grid"]
print(f"joint grid: {jg['n_configurations']} configurations, each among the branches of its own "
      f"tool position to {jg['max_angle_gap_rad']:.1e} rad")
assert grid["max_fk_error_m"] < 1e-10 and jg["max_angle_gap_rad"] < 1e-6
printed = grid["thesis"]["as printed, theta_2 from the horizontal"]
printed_v = grid["thesis"]["as printed, theta_2 from the vertical"]
repaired = grid["thesis"]["with the two repairs"]
assert printed["fraction_exact"] == 0.0 and printed_v["fraction_exact"] == 0.0
assert repaired["fraction_exact_where_forearm_outward"] == 1.0
assert repaired["fraction_exact"] < 0.9   # arccos/arcsin ranges miss the rest

# %% [markdown]
# The printed formulas reach **no** target exactly under either reading. With the two repairs
# they are exact wherever the target is in front of joint 2 and some front-facing pose has its
# forearm pointing outward; elsewhere the ranges of $\arccos$ and $\arcsin$ cannot express the
# answer, which is why our solver uses $\operatorname{atan2}$. The $\pm$ of (3.18) is not a pair
# of solutions either: for $p_z\le 0$ only the $+$ sign is right (away from $p_z=0$), and the
# genuine second solution of joint 1 is $\theta_1+\pi$.

# %%
sl = ws["slice_z0"]
x = np.array(sl["x"])
fig, axes = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
for ax, name, err in zip(axes, sl["readings"], np.array(sl["error_m"], dtype=float),
                         strict=True):
    im = ax.pcolormesh(x, x, np.log10(np.maximum(err, 1e-16)), vmin=-16, vmax=0, cmap="viridis")
    ax.set_title(name, fontsize=9)
    ax.set_xlabel("$p_x$ (m)")
    ax.set_aspect("equal")
axes[0].set_ylabel("$p_y$ (m), vertical")
fig.colorbar(im, ax=axes, label="log10 FK error of the formula (m)")
fig.suptitle("Thesis IK (3.18)–(3.25) on the vertical plane $p_z=0$ (white: out of reach)")
plt.show()
plus = repaired["fraction_exact_plus_sign_given_pz_le_0"]
minus = repaired["fraction_exact_minus_sign_given_pz_le_0"]
print(f"repaired formulas, targets with p_z <= 0: '+' exact on {100 * plus:.0f} %, "
      f"'-' on {100 * minus:.0f} % (the grid's p_z = 0 layer)")
assert plus > 5 * minus

claim("IK (3.22)–(3.25) as printed", "Sec. 3.3", "valid in the upper/lower half-planes",
      f"exact on 0 % of {grid['n_reachable']} reachable targets (either reading of θ2)",
      "does not hold")
claim("IK (3.18): θ1 = ± arccos(...)", "eq. 3.18", "a pair of solutions",
      f"the sign is set by sgn(p_z) ('+' {100 * plus:.0f} % vs '-' {100 * minus:.0f} % for "
      "p_z ≤ 0); the second solution is θ1 + π", "does not hold")
claim("IK with the two repairs", "eqs. 3.22, 3.25", "—",
      f"exact on {100 * repaired['fraction_exact']:.0f} %; on 100 % of targets in front with "
      "forearm outward", "corrected")

# %% [markdown]
# **Drake's `InverseKinematics` program.** The same question as a nonlinear program: find $q$
# with the tool point constrained to $p$ (Drake's `AddPositionConstraint`), solved by SNOPT and by
# IPOPT from a random start. A local solver finds one branch — the one the start leads to — and
# may fail where our closed form cannot:

# %%
rows = ["| solver | targets | solved | max FK error | max distance to one of our branches | "
        "failures |", "|---|---|---|---|---|---|"]
for r in ws["drake_ik"]:
    rows.append(f"| {r['solver']} | {r['targets']} | {r['solved']} | {r['max_fk_error_m']:.1e} m "
                f"| {r['max_gap_to_a_branch_rad']:.1e} rad | {'; '.join(r['failures']) or '—'} |")
display(Markdown("\n".join(rows)))
for r in ws["drake_ik"]:
    assert r["max_gap_to_a_branch_rad"] < 1e-4 and r["solved"] >= 0.8 * r["targets"]

# %% [markdown]
# Every solution Drake returns is one of our branches. The failures are reachable targets (they
# were made by forward kinematics) on which the local solver stalls, reporting the constraint
# infeasible: an analytic solution is both complete and faster here.
#
# ## 3. Newton–Euler dynamics, cross-checked
#
# The outward recursion propagates angular velocity and acceleration and the linear acceleration
# of each frame (eqs. 3.7–3.10; gravity enters as an upward acceleration of the base), giving each
# link's inertial force and moment (3.11, 3.15); the inward recursion sums forces and moments
# from the tool back to the base (3.12, 3.16), and the joint torque is the moment's component on
# the joint axis (3.17):
#
# $$\tau_i = {}^in_i^{\mathsf T}\,{}^iZ_i, \qquad
# \tau = M(\theta)\ddot\theta + V(\theta,\dot\theta) + G(\theta). \tag{3.17, 3.26}$$
#
# `newton_euler.inverse_dynamics` runs the recursion on a whole batch of states at once (numpy
# arrays of shape `(B, 3)`), and $M$, $V$, $G$ follow from it. We compare it with Drake's
# `MultibodyPlant` (`CalcInverseDynamics` with the force elements' gravity, `CalcMassMatrix`,
# `CalcBiasTerm`, `CalcGravityGeneralizedForces`) and Pinocchio (`rnea`, `crba`), built from the
# same parameters, at random states:

# %%
import pinocchio as pin

rng = np.random.default_rng(2)
Q, QD, QDD = rng.uniform(-np.pi, np.pi, (3, 400, 3))
rows = ["| model | τ vs Drake | τ vs Pinocchio | M vs Drake | M vs Pinocchio | V vs Drake | "
        "G vs Drake |", "|---|---|---|---|---|---|---|"]
worst = 0.0
for arm in (point, dist):
    plant, context = mb.drake_plant(arm)
    model, data = mb.pinocchio_model(arm)
    tau = ne.inverse_dynamics(arm, Q, QD, QDD)
    tau_pin = np.array([pin.rnea(model, data, q, qd, qdd) for q, qd, qdd in zip(Q, QD, QDD,
                                                                                  strict=True)])
    M_pin = []
    for q in Q:
        Mq = pin.crba(model, data, q)
        M_pin.append(np.triu(Mq) + np.triu(Mq, 1).T)
    gaps = [np.abs(tau - mb.drake_inverse_dynamics(plant, context, Q, QD, QDD)).max(),
            np.abs(tau - tau_pin).max(),
            np.abs(ne.mass_matrix(arm, Q) - mb.drake_mass_matrix(plant, context, Q)).max(),
            np.abs(ne.mass_matrix(arm, Q) - np.array(M_pin)).max(),
            np.abs(ne.bias_terms(arm, Q, QD) - mb.drake_bias(plant, context, Q, QD)).max(),
            np.abs(ne.gravity_torques(arm, Q) - mb.drake_gravity(plant, context, Q)).max()]
    worst = max(worst, max(gaps))
    rows.append(f"| {arm.name} | " + " | ".join(f"{g:.1e}" for g in gaps) + " |")
display(Markdown("\n".join(rows)))
print(f"largest disagreement over 400 states, both models: {worst:.1e} (N m or kg m²)")
assert worst < 1e-10
claim("Newton–Euler recursion", "eqs. 3.7–3.17", "—",
      f"equals Drake and Pinocchio to {worst:.0e} at 400 states, both mass models", "holds")

# %% [markdown]
# **Speed.** The benchmark pipeline (`make bench`) times, in one run on one machine, our batched
# recursion over $10^4$ states against Pinocchio's `rnea` and Drake's `CalcInverseDynamics`
# called once per state from Python — the way a Python user would call them — and our own code
# called one state at a time.

# %%
bench = read_json("data/manipulator/bench.json", "bench")
rows = ["| model | ours, batched | Pinocchio `rnea` loop | Drake loop | ours / Pinocchio | "
        "ours / Drake | ours, one state per call | M: ours / `crba` |",
        "|---|---|---|---|---|---|---|---|"]
for m in bench["models"].values():
    t, r = m["seconds_per_state"]["inverse_dynamics"], m["ratios"]
    rows.append(f"| {m['name']} | {1e6 * t['ours_batched']:.2f} µs | "
                f"{1e6 * t['pinocchio_loop']:.2f} µs | {1e6 * t['drake_loop']:.2f} µs | "
                f"**{r['ours_batched/pinocchio']:.2f}** | "
                f"{r['ours_batched/drake']:.3f} | {1e6 * t['ours_single_state_loop']:.0f} µs | "
                f"{r['mass_matrix_ours_batched/pinocchio']:.2f} |")
display(Markdown("\n".join(rows)))
machine = bench["machine"]
print(f"{bench['states']} states, best of {bench['repeats']} runs, on {machine['cpu_count']} "
      f"cores ({machine['machine']}); per-state times")
for m in bench["models"].values():
    assert max(m["agreement_max_abs"].values()) < 1e-10   # the timed codes computed the same
ratio = max(m["ratios"]["ours_batched/pinocchio"] for m in bench["models"].values())
claim("batched Newton–Euler at most half of Pinocchio's per-state time", "our target", "—",
      f"ratio {ratio:.2f} (worst model, measured)", "met" if ratio <= 0.5 else "not met")

# %% [markdown]
# Batching is where the speed comes from: called one state at a time, the same numpy code pays
# the interpreter's overhead on every small array and is far slower than either peer. The
# simulations below call it that way; campaigns over many states should pass them as a batch.
#
# ## 4. Feedback linearisation and the Ackermann gain
#
# With $x = (\theta, \dot\theta)$ the dynamics (3.26) read $\dot x = f(x) + g(x)\tau$ (3.28) with
# $g = M^{-1}$. Choosing the torque so that $u_i = -f_i(x) + v_i$ (3.31) — in torque terms
# $\tau = M(\theta)v + V(\theta,\dot\theta) + G(\theta)$, one call of the Newton–Euler recursion
# with $\ddot\theta = v$ — leaves three decoupled double integrators $\ddot\theta_i = v_i$ (3.32):
# $A = \left[\begin{smallmatrix}0&1\\0&0\end{smallmatrix}\right]$,
# $B = \left[\begin{smallmatrix}0\\1\end{smallmatrix}\right]$,
# $C = [1\;0]$ (3.43, 3.46). Ackermann's formula (3.37),
# $K = [0\;1]\,Q_c^{-1}\,\varphi(A)$, places the closed-loop poles at $-1\pm j$.

# %%
A, B, C = DOUBLE_INTEGRATOR
Qc = controllability_matrix(A, B)
poles_c = np.array([-1 + 1j, -1 - 1j])
char = np.real(np.poly(poles_c))                    # coefficients of (λ+1-j)(λ+1+j)
phiA = char[0] * A @ A + char[1] * A + char[2] * np.eye(2)
K_hand = np.array([[0.0, 1.0]]) @ np.linalg.solve(Qc, phiA)   # eq. (3.37) written out
K = state_feedback_gain(A, B, poles_c)                        # python-control's acker
print("Q_c =", Qc.tolist(), " rank", np.linalg.matrix_rank(Qc))
print("characteristic polynomial of the poles -1±j:", char, "  K (3.37) =", K_hand, " K =", K)
assert np.allclose(K_hand, K) and np.allclose(K, [[2.0, 2.0]])
assert np.allclose(char, [1.0, 2.0, 2.0])
assert np.allclose(Qc, [[0, 1], [1, 0]]) and np.linalg.matrix_rank(Qc) == 2
claim("Q_c and its rank", "eqs. 3.33–3.34", "[[0,1],[1,0]], rank 2", "[[0,1],[1,0]], rank 2",
      "holds")
claim("characteristic polynomial for −1 ± j", "eq. 3.35", "λ² − 2λ + 2", "λ² + 2λ + 2",
      "sign slip (3.36 uses the right one)")
claim("Ackermann gain", "eq. 3.38", "K = [2, 2]", f"K = {K.ravel().tolist()}", "holds")

# %% [markdown]
# The printed polynomial $\lambda^2 - 2\lambda + 2$ has roots $1\pm j$ — unstable. It is a sign
# slip: eq. (3.36) evaluates $A^2 + 2A + 2I$, the right polynomial, and the printed gain follows.
#
# ## 5. Observers
#
# Only the angles are measured. $(A, C)$ is observable (3.41–3.44); the full-order observer
# (3.45) with both error poles at $-5$ comes from the dual design (3.47–3.50). The thesis also
# mentions a reduced-order observer but gives no design; ours estimates the rate alone from
# $z' = -\ell z - \ell^2 y + v$, $\hat{\dot\theta} = z + \ell y$, with its single pole at $-\ell$.

# %%
V = observability_matrix(A, C)
L = observer_gain(A, C, [-5.0, -5.0])
full = full_order_observer(A, B, C, [-5.0, -5.0])
reduced = reduced_order_observer(A, B, C, [-5.0])
print("rank V =", np.linalg.matrix_rank(V), "  L =", L.ravel(), "  A - LC =", full.F.tolist())
assert np.linalg.matrix_rank(V) == 2
assert np.allclose(L.ravel(), [10, 25]) and np.allclose(full.F, [[-10, 1], [-25, 0]])
claim("observability of (A, C)", "eq. 3.44", "rank V = 2", "rank V = 2", "holds")
claim("observer gain for poles at −5", "eqs. 3.49–3.51", "L = [10, 25], A−LC = [[−10,1],[−25,0]]",
      f"L = {L.ravel().tolist()}, A−LC = {full.F.tolist()}", "holds")

# %% [markdown]
# ## 6. The closed loop of Sec. 3.6 (figs 3.12–3.17)
#
# The arm starts at rest at $(20°, 30°, -20°)$ (3.53) and the observer at zero — it knows
# nothing. The control law (3.39) regulates every joint to zero; the torque uses the estimated
# state. The thesis does not say where its observer starts nor how long the plotted transient
# is; its axes run to 100 s, so we simulate as long.

# %%
q0 = np.radians([20.0, 30.0, -20.0])
run_full = simulate(point, point, K, full, q0, np.zeros((3, 2)), np.zeros(3), t_final=100.0)
# For a fair race both observers start with the same error: angles right, rates off by 1 rad/s
# (a reduced-order observer cannot be wrong about the angle it measures).
x_hat0 = np.column_stack([q0, -np.ones(3)])
fair = {obs.kind: simulate(point, point, K, obs, q0,
                           np.array([obs.initial_state(x_hat0[j], [q0[j]]) for j in range(3)]),
                           np.zeros(3), t_final=10.0, n_samples=1001)
        for obs in (full, reduced)}

fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
for j in range(3):
    for row, (true, est, unit) in enumerate(((run_full.q, run_full.q_hat, "°"),
                                             (run_full.qd, run_full.qd_hat, "°/s"))):
        ax = axes[row, j]
        ax.plot(run_full.t, np.degrees(true[:, j]), label=f"$x_{j + 1 + 3 * row}$")
        ax.plot(run_full.t, np.degrees(est[:, j]), "--", label=f"$x_{j + 1 + 3 * row}$ estimate")
        ax.set_title(f"fig. 3.{12 + j + 3 * row}: joint {j + 1} {'angle' if row == 0 else 'rate'}",
                     fontsize=9)
        ax.set_ylabel(unit)
        ax.set_xlim(0, 15)
        ax.legend(fontsize=8)
for ax in axes[1]:
    ax.set_xlabel("time (s)  [first 15 s of 100 s shown]")
fig.suptitle("Full-order observer in the loop (cf. thesis figs 3.12–3.17)")
plt.tight_layout()
plt.show()


def settle_time(run, tol=1e-3):
    """First time after which every estimation error stays below tol (rad, rad/s)."""
    err = run.estimation_error().max(axis=1)
    above = np.nonzero(err > tol)[0]
    return run.t[above[-1] + 1] if len(above) else 0.0


t_full = settle_time(run_full)
t_full_fair, t_red_fair = settle_time(fair["full-order"]), settle_time(fair["reduced-order"])
peak_rate_err = np.degrees(np.abs(run_full.qd - run_full.qd_hat).max())
overshoot = np.degrees((run_full.q_hat - run_full.q).max(axis=0))
print(f"estimation error below 1e-3 after {t_full:.2f} s (full-order from zero)")
print(f"same initial rate error of 1 rad/s: below 1e-3 after {t_full_fair:.2f} s (full-order), "
      f"{t_red_fair:.2f} s (reduced-order, same pole -5)")
print(f"largest rate-estimate error {peak_rate_err:.0f} °/s; final |q| = "
      f"{np.degrees(np.abs(run_full.q[-1]).max()):.1e} °")
assert t_full < 5.0 and np.abs(run_full.q[-1]).max() < 1e-8
assert t_red_fair < t_full_fair
claim("estimates converge after a few seconds", "Sec. 3.6", "a few seconds",
      f"error < 1e-3 after {t_full:.1f} s", "holds")
claim("static error goes to zero", "Sec. 3.4.2", "zero",
      f"max θ(100 s) = {np.degrees(np.abs(run_full.q[-1]).max()):.0e} ° (exact model)", "holds")
claim("oscillation of the estimates at the start", "Sec. 3.6", "yes",
      f"rate estimate off by up to {peak_rate_err:.0f} °/s, angle estimate overshoots by "
      f"{overshoot.max():.1f} °", "holds")
claim("full-order converges faster than reduced-order", "Sec. 3.6", "yes (poles not given)",
      f"same pole −5, same initial error: reduced-order {t_red_fair:.2f} s vs full-order "
      f"{t_full_fair:.2f} s to 1e-3",
      "not reproduced")

# %% [markdown]
# With equal poles the reduced-order observer is the faster one: it does not have to estimate
# the angle it measures, and its single error mode $e^{-5t}$ decays faster than the full
# observer's double pole $t\,e^{-5t}$. The thesis's contrary statement must rest on reduced-order
# poles it does not give; we cannot reproduce it as stated.

# %% [markdown]
# ## 7. Beyond the source: the observer poles at −5 are not fast enough everywhere
#
# The thesis designs the observer for the double integrator, as if the separation principle held.
# It does not quite: the torque is computed from the *estimate*, so an estimation error $e$ leaves
# part of the gravity uncancelled, $\ddot\theta = v - M^{-1}\tfrac{\partial G}{\partial\theta}\,e$,
# and the observer (3.52), which assumes $\ddot\theta = v$, does not see it. Linearised at rest on
# a set-point, the error obeys
#
# $$ \ddot e + l_1\dot e + \Big(l_2 I + M^{-1}\frac{\partial G}{\partial\theta}\Big)e = 0, $$
#
# stable if and only if $l_2 + s > 0$ for every eigenvalue $s$ of $M^{-1}\partial G/\partial\theta$.
# Near poses where a link stands above its joint, $s$ is negative (an inverted pendulum); with the
# point mass at the end of link 3, $s \approx -g/l_3 = -26.2\,\mathrm{s^{-2}}$ already beats the
# thesis's $l_2 = 25$. We map the margin $l_2 + \min s$ over the joint space (joint 1 plays no
# part) and check the prediction against the eigenvalues of the full closed loop's Jacobian.

# %%
from ftcbook.arm.computed_torque import ClosedLoop, observer_stability_margin

angles = np.radians(np.linspace(-180, 180, 121))
Q2, Q3 = np.meshgrid(angles, angles, indexing="ij")
poses = np.column_stack([np.zeros(Q2.size), Q2.ravel(), Q3.ravel()])
margin = observer_stability_margin(point, poses, L).reshape(Q2.shape)
unstable = float(np.mean(margin < 0))
need = float(np.max(L[1, 0] - margin))          # the l2 that makes every pose stable
p_needed = np.sqrt(need)
print(f"thesis observer (l2 = 25): locally unstable at {100 * unstable:.1f} % of poses; "
      f"every pose needs l2 > {need:.1f}, i.e. a double pole beyond -{p_needed:.2f}")

q_bad = np.radians([37.9, 107.7, -93.4])       # the pick-and-place set-point below
ev_bad = ClosedLoop(point, point, K, full, q_bad).equilibrium_eigenvalues()
fast = full_order_observer(A, B, C, [-12.0, -12.0])
ev_fast = ClosedLoop(point, point, K, fast, q_bad).equilibrium_eigenvalues()
m_bad = observer_stability_margin(point, q_bad, L)
print(f"at {np.degrees(q_bad).round(1)} °: margin {m_bad:.2f}; closed-loop Jacobian's largest "
      f"real part {ev_bad.real.max():+.3f} (poles -5), {ev_fast.real.max():+.3f} (poles -12)")
predicted = (-10 + np.sqrt(100 - 4 * m_bad)) / 2   # root of λ² + 10λ + margin
assert m_bad < 0 and np.isclose(ev_bad.real.max(), predicted, atol=1e-4)
assert ev_fast.real.max() < 0 and 0.05 < unstable < 0.95 and p_needed < 12
assert observer_stability_margin(point, poses, fast.G).min() > 0   # poles -12: every pose

fig, ax = plt.subplots(figsize=(6, 4.5))
cs = ax.contourf(np.degrees(angles), np.degrees(angles), margin.T, levels=20, cmap="RdBu")
ax.contour(np.degrees(angles), np.degrees(angles), margin.T, levels=[0], colors="k")
ax.plot(*np.degrees(q_bad[1:]), "k*", ms=12)
fig.colorbar(cs, label=r"$l_2 + \min s$  (s$^{-2}$)")
ax.set(xlabel=r"$\theta_2$ (°)", ylabel=r"$\theta_3$ (°)",
       title="Local stability margin of the thesis loop (black: 0; ★ set-point below)")
plt.show()
claim("observer with poles at −5 suffices (separation)", "Sec. 3.4.3", "implicit",
      f"locally unstable at {100 * unstable:.0f} % of poses; every pose needs a double pole "
      f"beyond −{p_needed:.2f}", "does not hold; corrected")

# %% [markdown]
# The set-point used below lies in the unstable region: with the thesis's observer the arm never
# settles there. Moving both observer poles to $-12$ ($l_2 = 144$, beyond the worst case above)
# restores local stability at every pose of the grid.
#
# ## 8. A pick-and-place move, in 3-D (fig. 3.11)
#
# Set-points come from inverse kinematics: pick a target for the tool, take the elbow-up,
# front-facing branch, and let the loop (with $v_i = -K(\hat x_i - x_{\text{ref},i})$) drive the
# arm there, observer started at zero as before — once with the thesis's observer and once with
# the corrected one.

# %%
target = np.array([0.45, 0.35, -0.35])
sols = kin.inverse_kinematics(point, target)
front = sols[np.abs(kin.wrap(sols[:, 0] - np.arctan2(-target[2], target[0]))) < 1e-9]
q_ref = front[np.argmin(front[:, 2])]          # elbow up: the smaller (negative) elbow angle
assert np.allclose(np.degrees(q_ref), np.degrees(q_bad), atol=0.1)
run_thesis = simulate(point, point, K, full, q0, np.zeros((3, 2)), q_ref, t_final=12.0,
                      n_samples=241)
run = simulate(point, point, K, fast, q0, np.zeros((3, 2)), q_ref, t_final=12.0, n_samples=241)
tool = kin.forward_kinematics(point, run.q)
miss_thesis = np.linalg.norm(kin.forward_kinematics(point, run_thesis.q[-1]) - target)
miss = np.linalg.norm(tool[-1] - target)
print(f"set-point {np.degrees(q_ref).round(1)} °; tool error at 12 s: {1e3 * miss_thesis:.0f} mm "
      f"(observer poles -5), {1e3 * miss:.3f} mm (poles -12)")
assert miss < 1e-3 and miss_thesis > 0.01

fig, axes = plt.subplots(1, 3, figsize=(13, 3.2), sharex=True)
for j, ax in enumerate(axes):
    ax.plot(run_thesis.t, np.degrees(run_thesis.q[:, j]), label="observer poles −5 (thesis)")
    ax.plot(run.t, np.degrees(run.q[:, j]), label="observer poles −12")
    ax.axhline(np.degrees(q_ref[j]), color="k", lw=0.8, ls=":")
    ax.set(title=f"joint {j + 1}", xlabel="time (s)", ylabel="°")
axes[0].legend(fontsize=8)
plt.tight_layout()
plt.show()


def arm_points(q):
    """Base, joint 2, joint 3 and tool positions (world frame) for one pose."""
    T = kin.link_transforms(point, q)
    return np.vstack([np.zeros(3), T[1, :3, 3], T[2, :3, 3], T[3, :3, 3]])


def draw(ax, q):
    """Draw the arm (thesis's y vertical is plotted upwards)."""
    P = arm_points(q)
    ax.plot(P[:, 0], P[:, 2], P[:, 1], "-o", lw=3, color="tab:orange")


fig = plt.figure(figsize=(6, 5.5))
ax = fig.add_subplot(projection="3d")
for k in (0, 30, 60, 240):
    draw(ax, run.q[k])
ax.plot(tool[:, 0], tool[:, 2], tool[:, 1], "k--", lw=1, label="tool path")
ax.scatter(*target[[0, 2, 1]], color="red", label="target")
ax.set(xlabel="x (m)", ylabel="z (m)", zlabel="y (m), up", xlim=(-0.8, 0.8), ylim=(-0.8, 0.8),
       zlim=(0, 0.9), title="cf. fig. 3.11: the arm at t = 0, 1.5, 3, 12 s")
ax.legend()
plt.show()

# %%
from matplotlib import animation

fig = plt.figure(figsize=(5, 4.5), dpi=60)
ax = fig.add_subplot(projection="3d")


def frame(k):
    ax.cla()
    ax.set(xlim=(-0.8, 0.8), ylim=(-0.8, 0.8), zlim=(0, 0.9), xlabel="x", ylabel="z", zlabel="y")
    draw(ax, run.q[k])
    ax.plot(tool[: k + 1, 0], tool[: k + 1, 2], tool[: k + 1, 1], "k--", lw=1)
    ax.set_title(f"t = {run.t[k]:.1f} s")


anim = animation.FuncAnimation(fig, frame, frames=range(0, 241, 6), interval=120)
display(HTML(anim.to_jshtml()))
plt.close(fig)

# %% [markdown]
# ## 9. Beyond the source: how much the low-gain loop relies on the model
#
# Feedback linearisation cancels the model, and with poles at $-1\pm j$ the loop's stiffness is
# only $2M$ per radian. If the controller's model is wrong, what is left of $G$ acts as a
# disturbance, and the observer — which believes $\ddot\theta = v$ — is biased too: at rest its
# equations (3.52) force $y-\hat\theta = -v/l_2$ and $\hat{\dot\theta} = l_1v/l_2$. We run the
# same move (corrected observer) with the controller's point-mass model driving arms that differ
# from it.

# %%
from ftcbook.arm.parameters import ArmParameters

cases = {"exact model": point,
         "masses +5 %": ArmParameters(point.lengths, 1.05 * point.masses, point.com,
                                      point.inertia, name="+5 %"),
         "masses −5 %": ArmParameters(point.lengths, 0.95 * point.masses, point.com,
                                      point.inertia, name="-5 %")}
rows = ["| plant (controller: point masses) | final angle error | final tool error |",
        "|---|---|---|"]
finals = {}
for name, plant_arm in cases.items():
    r = simulate(plant_arm, point, K, fast, q0, np.zeros((3, 2)), q_ref, t_final=40.0,
                 n_samples=401, rtol=1e-8)
    e_q = np.degrees(np.abs(kin.wrap(r.q[-1] - q_ref)).max())
    e_p = np.linalg.norm(kin.forward_kinematics(point, r.q[-1]) - target)
    finals[name] = e_q
    rows.append(f"| {name} | {e_q:.2g} ° | {1e3 * e_p:.3g} mm |")
display(Markdown("\n".join(rows)))
assert finals["exact model"] < 1e-4 and min(finals["masses +5 %"], finals["masses −5 %"]) > 1.0
dG = ne.gravity_torques(point, q_ref) - ne.gravity_torques(dist, q_ref)
print(f"point-mass vs distributed model at the set-point: gravity torques differ by "
      f"{np.round(dG, 1)} N m, against the {1.05 - 1:.0%} mass error's "
      f"{np.round(0.05 * ne.gravity_torques(point, q_ref), 1)} N m")
assert np.abs(dG).max() > np.abs(0.05 * ne.gravity_torques(point, q_ref)).max()

# %% [markdown]
# A 5 % mass error already leaves an offset of tens of degrees, and the point-mass model is
# wrong about the distributed arm's gravity by more than that error is. The thesis's "static
# error goes to zero" holds for the exact model only; a fault-tolerant design (the next
# chapters) has to add integral action, higher gains or an estimate of the mismatch.
#
# ## Claims checked

# %%
display(Markdown(claims.markdown()))
assert len(claims) >= 12

# %% [markdown]
# ## What this chapter adds to the source
#
# - All inverse-kinematics branches in closed form, tested on a dense grid of targets and of
#   configurations, and the printed formulas' failure located and repaired.
# - Newton–Euler dynamics batched over states, equal to Drake and Pinocchio to round-off for a
#   point-mass and a distributed-inertia arm, and timed against them.
# - Drake's `InverseKinematics` as the nonlinear-program view of the same problem.
# - A reduced-order observer designed and compared on equal terms; the sensitivity of the
#   low-gain loop to model error, and the observer bias it causes, quantified.
