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
from IPython.display import display

from ftcbook.arm import crosscheck, loop_studies, observers, workspace
from ftcbook.arm import figures as arm_figures
from ftcbook.arm import kinematics as kin
from ftcbook.arm import newton_euler as ne
from ftcbook.arm.computed_torque import DOUBLE_INTEGRATOR, ClosedLoop, simulate
from ftcbook.arm.computed_torque import observer_stability_margin as stability_margin
from ftcbook.arm.parameters import irb120_distributed, irb120_point_mass, irb120_rows
from ftcbook.book.claims import ClaimsTable
from ftcbook.book.manifest import read_json
from ftcbook.book.tables import show_table
from ftcbook.control import linear_design as ld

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
#
# The table lists the values taken. Below it, a first check of the model: at 500 random poses
# the closed form above, the chained transforms of eq. (3.5) and Drake's kinematics of the same
# arm (`crosscheck.kinematics_gap`) must put the tool in the same place.

# %%
show_table(irb120_rows(), fmt={"length (m)": ".3f", "mass (kg)": ".3f"})
fk_gap = crosscheck.kinematics_gap(point, np.random.default_rng(1).uniform(-np.pi, np.pi,
                                                                           (500, 3)))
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
# This target has all four: two with joint 1 facing it and two with joint 1 turned by $\pi$,
# each elbow up and elbow down (the elbow angles come in pairs $\pm\theta_3$). The target at
# 1.2 m lies beyond the reach $l_2 + l_3$ of every branch.
#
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
grid, jg = ws["cartesian_grid"], ws["joint_grid"]
show_table(workspace.thesis_ik_rows(grid))
print(f"joint grid: {jg['n_configurations']} configurations, each among the branches of its own "
      f"tool position to {jg['max_angle_gap_rad']:.1e} rad")
assert grid["max_fk_error_m"] < 1e-10 and jg["max_angle_gap_rad"] < 1e-6
printed = grid["thesis"]["as printed, theta_2 from the horizontal"]
printed_v = grid["thesis"]["as printed, theta_2 from the vertical"]
repaired = grid["thesis"]["with the two repairs"]

# %% [markdown]
# The printed formulas reach **no** target exactly under either reading. With the two repairs
# they are exact wherever the target is in front of joint 2 and some front-facing pose has its
# forearm pointing outward; elsewhere the ranges of $\arccos$ and $\arcsin$ cannot express the
# answer, which is why our solver uses $\operatorname{atan2}$. The $\pm$ of (3.18) is not a pair
# of solutions either: for $p_z\le 0$ only the $+$ sign is right (away from $p_z=0$), and the
# genuine second solution of joint 1 is $\theta_1+\pi$.

# %%
fig = arm_figures.ik_slice_figure(ws["slice_z0"])
plt.show()
plus = repaired["fraction_exact_plus_sign_given_pz_le_0"]
minus = repaired["fraction_exact_minus_sign_given_pz_le_0"]
print(f"repaired formulas, targets with p_z <= 0: '+' exact on {100 * plus:.0f} %, "
      f"'-' on {100 * minus:.0f} % (the grid's p_z = 0 layer)")
claim("IK (3.22)–(3.25) as printed", "Sec. 3.3", "valid in the upper/lower half-planes",
      f"exact on 0 % of {grid['n_reachable']} reachable targets (either reading of θ2)",
      "does not hold",
      evidence=printed["fraction_exact"] == 0.0 and printed_v["fraction_exact"] == 0.0)
claim("IK (3.18): θ1 = ± arccos(...)", "eq. 3.18", "a pair of solutions",
      f"the sign is set by sgn(p_z) ('+' {100 * plus:.0f} % vs '-' {100 * minus:.0f} % for "
      "p_z ≤ 0); the second solution is θ1 + π", "does not hold", evidence=plus > 5 * minus)
claim("IK with the two repairs", "eqs. 3.22, 3.25", "—",
      f"exact on {100 * repaired['fraction_exact']:.0f} %; on 100 % of targets in front with "
      "forearm outward", "corrected",
      evidence=repaired["fraction_exact_where_forearm_outward"] == 1.0
      and repaired["fraction_exact"] < 0.9)   # arccos/arcsin ranges miss the rest

# %% [markdown]
# **Drake's `InverseKinematics` program.** The same question as a nonlinear program: find $q$
# with the tool point constrained to $p$ (Drake's `AddPositionConstraint`), solved by SNOPT and by
# IPOPT from a random start. A local solver finds one branch — the one the start leads to — and
# may fail where our closed form cannot:

# %%
show_table(workspace.drake_ik_rows(ws["drake_ik"]),
           fmt={"max FK error (m)": ".1e", "max distance to one of our branches (rad)": ".1e"})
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
Q, QD, QDD = np.random.default_rng(2).uniform(-np.pi, np.pi, (3, 400, 3))
gaps = {arm.name: crosscheck.dynamics_gaps(arm, Q, QD, QDD) for arm in (point, dist)}
show_table(gaps, index="model", fmt=".1e")
worst = max(max(g.values()) for g in gaps.values())
print(f"largest disagreement over 400 states, both models: {worst:.1e} (N m or kg m²)")
claim("Newton–Euler recursion", "eqs. 3.7–3.17", "—",
      f"equals Drake and Pinocchio to {worst:.0e} at 400 states, both mass models", "holds",
      evidence=worst < 1e-10)

# %% [markdown]
# Every gap is at the level of floating-point round-off for torques of tens of newton-metres:
# the recursion, and the mass matrix, bias and gravity terms derived from it, are the same
# functions as the peers' for both mass models — including the distributed one, whose inertia
# tensors exercise the parts of eqs. (3.11) and (3.15) the point masses leave at zero.
#
# **Speed.** The benchmark pipeline (`make bench`) times, in one run on one machine, our batched
# recursion over $10^4$ states against Pinocchio's `rnea` and Drake's `CalcInverseDynamics`
# called once per state from Python — the way a Python user would call them — and our own code
# called one state at a time.

# %%
bench = read_json("data/manipulator/bench.json", "bench")
show_table(crosscheck.bench_rows(bench), fmt=crosscheck.BENCH_FORMAT)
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
hand = loop_studies.ackermann_by_hand(A, B, [-1 + 1j, -1 - 1j])   # eq. (3.37) written out
Qc, char = hand["Q_c"], hand["char"]
K = ld.state_feedback_gain(A, B, [-1 + 1j, -1 - 1j])                 # python-control's acker
print("Q_c =", Qc.tolist(), " rank", np.linalg.matrix_rank(Qc))
print("characteristic polynomial of the poles -1±j:", char, "  K (3.37) =", hand["K"],
      " K =", K)
claim("Q_c and its rank", "eqs. 3.33–3.34", "[[0,1],[1,0]], rank 2", "[[0,1],[1,0]], rank 2",
      "holds", evidence=np.allclose(Qc, [[0, 1], [1, 0]]) and np.linalg.matrix_rank(Qc) == 2)
claim("characteristic polynomial for −1 ± j", "eq. 3.35", "λ² − 2λ + 2", "λ² + 2λ + 2",
      "sign slip (3.36 uses the right one)", evidence=np.allclose(char, [1.0, 2.0, 2.0]))
claim("Ackermann gain", "eq. 3.38", "K = [2, 2]", f"K = {K.ravel().tolist()}", "holds",
      evidence=np.allclose(hand["K"], K) and np.allclose(K, [[2.0, 2.0]]))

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
V = ld.observability_matrix(A, C)
L = ld.observer_gain(A, C, [-5.0, -5.0])
full = observers.full_order_observer(A, B, C, [-5.0, -5.0])
reduced = observers.reduced_order_observer(A, B, C, [-5.0])
print("rank V =", np.linalg.matrix_rank(V), "  L =", L.ravel(), "  A - LC =", full.F.tolist())
claim("observability of (A, C)", "eq. 3.44", "rank V = 2", "rank V = 2", "holds",
      evidence=np.linalg.matrix_rank(V) == 2)
claim("observer gain for poles at −5", "eqs. 3.49–3.51", "L = [10, 25], A−LC = [[−10,1],[−25,0]]",
      f"L = {L.ravel().tolist()}, A−LC = {full.F.tolist()}", "holds",
      evidence=np.allclose(L.ravel(), [10, 25]) and np.allclose(full.F, [[-10, 1], [-25, 0]]))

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
fig = arm_figures.observer_loop_figure(run_full, t_max=15.0)
plt.show()

# %% [markdown]
# The estimates start at zero, so the first seconds show the transient the thesis describes: the
# rate estimates swing far off and the angle estimates overshoot before both lock on. Three
# numbers make its statements testable: when every estimation error falls below $10^{-3}$ for
# good (`ClosedLoopRun.settling_time`), the largest error of a rate estimate, and the angles left
# after 100 s. To compare the two observers on equal terms we also run them from the *same*
# initial error, with the same pole at $-5$ (`loop_studies.observer_race`): angles right and
# every rate estimate off by 1 rad/s, since a reduced-order observer cannot be wrong about the
# angle it measures.

# %%
fair = loop_studies.observer_race(point, K, (full, reduced), q0, rate_error=1.0, t_final=10.0)
t_full = run_full.settling_time(1e-3)
t_full_fair, t_red_fair = (fair[k].settling_time(1e-3) for k in ("full-order", "reduced-order"))
peak_rate_err = np.degrees(np.abs(run_full.qd - run_full.qd_hat).max())
overshoot = np.degrees((run_full.q_hat - run_full.q).max(axis=0)).max()
q_final = np.degrees(np.abs(run_full.q[-1]).max())
print(f"estimation error below 1e-3 after {t_full:.2f} s (full-order from zero); same initial "
      f"rate error of 1 rad/s: below 1e-3 after {t_full_fair:.2f} s (full-order), "
      f"{t_red_fair:.2f} s (reduced-order, same pole -5); largest rate-estimate error "
      f"{peak_rate_err:.0f} °/s; final |q| = {q_final:.1e} °")
claim("estimates converge after a few seconds", "Sec. 3.6", "a few seconds",
      f"error < 1e-3 after {t_full:.1f} s", "holds", evidence=t_full < 5.0)
claim("static error goes to zero", "Sec. 3.4.2", "zero",
      f"max θ(100 s) = {q_final:.0e} ° (exact model)", "holds",
      evidence=np.abs(run_full.q[-1]).max() < 1e-8)
claim("oscillation of the estimates at the start", "Sec. 3.6", "yes",
      f"rate estimate off by up to {peak_rate_err:.0f} °/s, angle estimate overshoots by "
      f"{overshoot:.1f} °", "holds", evidence=peak_rate_err > 0 and overshoot > 0)
claim("full-order converges faster than reduced-order", "Sec. 3.6", "yes (poles not given)",
      f"same pole −5, same initial error: reduced-order {t_red_fair:.2f} s vs full-order "
      f"{t_full_fair:.2f} s to 1e-3", "not reproduced", evidence=t_red_fair < t_full_fair)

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
angles, margin = loop_studies.margin_map(point, L, n=121)
unstable = float(np.mean(margin < 0))
need = float(np.max(L[1, 0] - margin))          # the l2 that makes every pose stable
p_needed = np.sqrt(need)
print(f"thesis observer (l2 = 25): locally unstable at {100 * unstable:.1f} % of poses; "
      f"every pose needs l2 > {need:.1f}, i.e. a double pole beyond -{p_needed:.2f}")
q_bad = np.radians([37.9, 107.7, -93.4])       # the pick-and-place set-point below
fig = arm_figures.margin_figure(angles, margin, mark=q_bad)
plt.show()

# %% [markdown]
# The margin is lowest, far below zero, around $\theta_2 = 90°$, $\theta_3 = 0$ — the arm
# stretched straight up, both links an inverted pendulum over joint 2 — and highest where the
# arm hangs below its joints ($\theta_2 < 0$). The zero contour leaves nearly half the grid on
# the unstable side.
#
# The prediction can be checked at one pose. At the star — the set-point of Sec. 8 — the
# linearised error obeys $\lambda^2 + l_1\lambda + (l_2 + \min s) = 0$ with $l_1 = 10$, so a
# negative margin gives a real eigenvalue $\lambda = \big(-l_1 + \sqrt{l_1^2 - 4(l_2 + \min s)}
# \big)/2 > 0$; the Jacobian of the full closed loop (arm, controller and observers, by central
# differences) must have the same one. Observer poles moved to $-12$ should make that pose, and
# every pose of the grid, stable.

# %%
ev_bad = ClosedLoop(point, point, K, full, q_bad).equilibrium_eigenvalues()
fast = observers.full_order_observer(A, B, C, [-12.0, -12.0])
ev_fast = ClosedLoop(point, point, K, fast, q_bad).equilibrium_eigenvalues()
m_bad = stability_margin(point, q_bad, L)
predicted = (-10 + np.sqrt(100 - 4 * m_bad)) / 2   # root of λ² + 10λ + margin
print(f"at {np.degrees(q_bad).round(1)} °: margin {m_bad:.2f} (predicted largest eigenvalue "
      f"{predicted:+.3f}); closed-loop Jacobian's largest real part {ev_bad.real.max():+.3f} "
      f"(poles -5), {ev_fast.real.max():+.3f} (poles -12)")
assert m_bad < 0 and np.isclose(ev_bad.real.max(), predicted, atol=1e-4)
claim("observer with poles at −5 suffices (separation)", "Sec. 3.4.3", "implicit",
      f"locally unstable at {100 * unstable:.0f} % of poses; every pose needs a double pole "
      f"beyond −{p_needed:.2f}", "does not hold; corrected",
      evidence=ev_fast.real.max() < 0 and 0.05 < unstable < 0.95 and p_needed < 12
      and loop_studies.margin_map(point, fast.G, n=121)[1].min() > 0)   # poles -12: every pose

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
q_ref = kin.front_elbow_up(point, target)
assert np.allclose(np.degrees(q_ref), np.degrees(q_bad), atol=0.1)
moves = {label: simulate(point, point, K, obs, q0, np.zeros((3, 2)), q_ref, t_final=12.0,
                         n_samples=241)
         for label, obs in (("observer poles −5 (thesis)", full), ("observer poles −12", fast))}
run_thesis, run = moves.values()
miss_thesis = np.linalg.norm(kin.forward_kinematics(point, run_thesis.q[-1]) - target)
miss = np.linalg.norm(kin.forward_kinematics(point, run.q[-1]) - target)
print(f"set-point {np.degrees(q_ref).round(1)} °; tool error at 12 s: {1e3 * miss_thesis:.0f} mm "
      f"(observer poles -5), {1e3 * miss:.3f} mm (poles -12)")
assert miss < 1e-3 and miss_thesis > 0.01
fig = arm_figures.joint_moves_figure(moves, q_ref)
plt.show()

# %% [markdown]
# The same move with the corrected observer in 3-D, as in the thesis's fig. 3.11: the arm at
# four instants with the path of its tool, and then the whole move as an animation.

# %%
fig = arm_figures.arm_poses_figure(point, run, target, frames=(0, 30, 60, 240))
plt.show()

# %%
display(arm_figures.arm_animation(point, run, step=6))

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
plants = {"exact model": point,
          "masses +5 %": loop_studies.scaled_masses(point, 1.05, "+5 %"),
          "masses −5 %": loop_studies.scaled_masses(point, 0.95, "-5 %")}
rows = loop_studies.model_error_rows(plants, point, K, fast, q0, q_ref, target, t_final=40.0)
show_table(rows, fmt={"final angle error (°)": ".2g", "final tool error (mm)": ".3g"})
finals = {r["plant (controller: point masses)"]: r["final angle error (°)"] for r in rows}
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
claims.show()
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
