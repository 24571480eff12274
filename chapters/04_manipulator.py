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

from ftcbook import rigor
from ftcbook.arm import crosscheck, loop_studies, observer_sweep, observers, workspace
from ftcbook.arm import figures as arm_figures
from ftcbook.arm import kinematics as kin
from ftcbook.arm import newton_euler as ne
from ftcbook.arm import thesis_scenario as scenario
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
rigorous = []   # (claim, float -max Re λ, Verdict) for the table of rigorous verdicts (Sec. 10)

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
else:
    raise AssertionError("a target beyond the reach l2 + l3 was accepted")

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
turn = np.degrees(np.ptp(np.unique(branches[:, 0].round(12))))   # joint 1's two values above
outward = repaired["fraction_exact_where_forearm_outward"]
claim("IK (3.18): θ1 = ± arccos(...)", "eq. 3.18", "a pair of solutions",
      f"the sign is set by sgn(p_z) ('+' {100 * plus:.0f} % vs '-' {100 * minus:.0f} % for "
      f"p_z ≤ 0); the second solution is θ1 + {turn:.0f}°", "does not hold",
      evidence=plus > 5 * minus and np.isclose(turn, 180.0))
claim("IK with the two repairs", "eqs. 3.22, 3.25", "—",
      f"exact on {100 * repaired['fraction_exact']:.0f} %; on {100 * outward:.0f} % of targets "
      "in front with forearm outward", "corrected",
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
met = ratio <= 0.5
claims.target("batched Newton–Euler at most half of Pinocchio's per-state time",
              "book's benchmark target", f"ratio {ratio:.2f} (worst model, measured)",
              "met" if met else "not met", evidence=(ratio <= 0.5) if met else (ratio > 0.5))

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
claim("Q_c and its rank", "eqs. 3.33–3.34", "[[0,1],[1,0]], rank 2",
      f"{Qc.astype(int).tolist()}, rank {np.linalg.matrix_rank(Qc)}", "holds",
      evidence=np.array_equal(Qc, [[0, 1], [1, 0]]) and np.linalg.matrix_rank(Qc) == 2)
claim("characteristic polynomial for −1 ± j", "eq. 3.35", "λ² − 2λ + 2",
      loop_studies.polynomial_text(char), "sign slip (3.36 uses the right one)",
      evidence=np.allclose(char, [1.0, 2.0, 2.0]))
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
# $z' = -\ell z - \ell^2 y + v$, $\hat{\dot\theta} = z + \ell y$, with its single pole at $-\ell$
# — the book's choice $\ell = 5$ here, swept in Sec. 6.

# %%
V = ld.observability_matrix(A, C)
L = ld.observer_gain(A, C, [-5.0, -5.0])
full = observers.full_order_observer(A, B, C, [-5.0, -5.0])
print("rank V =", np.linalg.matrix_rank(V), "  L =", L.ravel(), "  A - LC =", full.F.tolist())
claim("observability of (A, C)", "eq. 3.44", "rank V = 2",
      f"rank V = {np.linalg.matrix_rank(V)}", "holds", evidence=np.linalg.matrix_rank(V) == 2)
claim("observer gain for poles at −5", "eqs. 3.49–3.51", "L = [10, 25], A−LC = [[−10,1],[−25,0]]",
      f"L = {L.ravel().tolist()}, A−LC = {full.F.tolist()}", "holds",
      evidence=np.allclose(L.ravel(), [10, 25]) and np.allclose(full.F, [[-10, 1], [-25, 0]]))

# %% [markdown]
# ## 6. The closed loop of Sec. 3.6 (figs 3.12–3.17)
#
# The arm starts at rest at $(20°, 30°, -20°)$ (3.53). The thesis says only that its observer
# starts somewhere else, and it prints no target: what is left of its scenario is six MATLAB
# plots over 100 s. Their vertical axes, as the scan prints them:

# %%
show_table(scenario.printed_axes_rows())

# %% [markdown]
# In its default (*auto*) mode MATLAB ends an axis on the first tick beyond the data, so each
# printed range bounds the curves — state and estimate — from both sides: their minimum lies in
# the lowest tick interval, their maximum in the highest. (Fig. 3.15 is labelled joint 2, but by
# the state order of (3.28) $x_4$ is joint 1's rate.) Two readings follow. The angle plots
# reach zero — figs 3.12–3.13 from above, fig. 3.14 from below — which the estimates do when
# the observer starts at zero, as we assume. And they reach 90–100° and −100° to −120°, far from
# the start: the targets are not zero. The time axes, 0 to 100 s in steps of 20, set the length
# of the scenario's runs below.
#
# The reading rests on two assumptions, both stated here because the thesis confirms neither:
# that the limits are MATLAB's automatic ones (a hand-set axis would bound nothing), and that
# the observer starts at zero (another start shifts the estimates and so the intervals below).
# To read the targets we use the loop the thesis designs: each joint the double integrator
# (3.43) with its observer and $v = -K(\hat x - x_{\text{ref}})$ (3.39), the separation it
# assumes (`thesis_scenario.separated_run`, exact on a 5 ms grid). There a joint's curves are
# affine in its target, so one sweep of targets in 0.1° steps finds every target that
# reproduces a printed axis exactly (`thesis_scenario.targets_from_axes`):

# %%
q0, z_zero = np.radians([20.0, 30.0, -20.0]), np.zeros((3, 2))
read = scenario.targets_from_axes(K, full, q0, z_zero, np.linspace(-180.0, 180.0, 3601))
show_table(read, fmt={"low": ".1f", "high": ".1f"})
angle_rows, rate_rows = read[:3], read[3:]
q_read_deg = np.array([scenario.round_target(r["low"], r["high"]) for r in angle_rows])
zero_axes = scenario.run_axes(scenario.separated_run(K, full, q0, z_zero, np.zeros(3)))[:3]
bands = ", ".join(f"r{r['joint']} ∈ [{r['low']:.1f}, {r['high']:.1f}]°" for r in angle_rows)
claim("targets of figs 3.12–3.14", "Sec. 3.6",
      f"not printed; axes {', '.join(a['printed'] for a in zero_axes)} °",
      f"{bands} (design loop, observer from zero); a regulation to zero gives axes "
      f"{', '.join(a['ours'] for a in zero_axes)}",
      f"non-zero; read as ({', '.join(f'{v:g}' for v in q_read_deg)})°",
      evidence=all(r["contiguous"] and (r["low"] > 0 or r["high"] < 0) for r in angle_rows)
      and not any(a["agrees"] for a in zero_axes))

# %% [markdown]
# Each angle axis is reproduced on one interval of targets, roughly 10° to 20° wide; the
# scenario takes the multiple of 10° nearest each interval's centre
# (`thesis_scenario.round_target`), the value a designer would have typed. No target reproduces
# a rate axis (the last three rows are empty). With the scenario fixed, we run the design loop
# and the arm itself (point masses, exact model), first with the thesis's observer and then
# with the poles moved to $-12$ (Sec. 7 explains why), and set each run's axes beside the
# printed ones:

# %%
q_read, fast = np.radians(q_read_deg), observers.full_order_observer(A, B, C, [-12.0, -12.0])
design = scenario.separated_run(K, full, q0, z_zero, q_read)
arm5, arm12 = (simulate(point, point, K, obs, q0, z_zero, q_read, t_final=100.0)
               for obs in (full, fast))
table, axes6 = scenario.axes_table({"design loop, poles −5": design, "arm, poles −5": arm5,
                                    "arm, poles −12": arm12})
show_table(table)
fig = arm_figures.observer_loop_figure(
    arm5, t_max=100.0, printed=scenario.PRINTED_AXES, reference=design,
    title="The scenario read from the axes: the arm, thesis's observer (black: design loop)")
plt.show()

# %% [markdown]
# The design loop reproduces the three angle axes (by construction) and converges within a few
# seconds, as the thesis says; its rates stay well inside the printed rate axes, which remain
# unexplained with an observer started at zero (the faster observer's larger early swings come
# closer, but match none either). The arm with the thesis's observer does not settle: joints 2
# and 3 keep swinging for the whole 100 s (in the figure, the dotted lines are the printed
# limits and the black curves the design loop, which the arm leaves from the first instants).
# Every target read from figs 3.13–3.14 lies where poles at $-5$ leave the arm locally unstable
# (Sec. 7); with poles at $-12$ the arm settles on the scenario. The targets matter: around the
# level arm, where a regulation to zero ends, the same observer is stable (Sec. 7's map), which
# is why a run to zero converges and hides the problem.

# %%
t_design, t5, t12 = (r.settling_time(1e-3) for r in (design, arm5, arm12))
e5, e12 = (np.degrees(np.abs(kin.wrap(r.q[-1] - q_read)).max()) for r in (arm5, arm12))
peak_rate_err = np.degrees(np.abs(design.qd - design.qd_hat).max())
overshoot = np.degrees((design.q_hat - design.q).max(axis=0)).max()
rate_axes = {label: ", ".join(a["ours"] for a in rows[3:]) for label, rows in axes6.items()}
claim("rate axes of figs 3.15–3.17", "Sec. 3.6",
      ", ".join(r["printed"] for r in table[3:]) + " °/s",
      f"design loop on the scenario: {rate_axes['design loop, poles −5']}, and no target on "
      f"the grid reproduces any; arm with poles −12: {rate_axes['arm, poles −12']}",
      "not reproduced", evidence=all(r["count"] == 0 for r in rate_rows)
      and not any(a["agrees"] for rows in axes6.values() for a in rows[3:]))
claim("estimates converge after a few seconds", "Sec. 3.6", "a few seconds",
      f"design loop {t_design:.1f} s; arm, poles −5: not settled in 100 s; poles −12: "
      f"{t12:.1f} s (error < 1e-3)", "holds for the design loop; not for the arm (Sec. 7)",
      evidence=t_design < 5.0 and t5 == np.inf and t12 < 5.0)
claim("static error goes to zero", "Sec. 3.4.2", "zero",
      f"arm at 100 s: {e12:.0e} ° (poles −12), {e5:.0f} ° (poles −5)",
      "holds once the observer stabilises the arm", evidence=e12 < 1e-6 and e5 > 1.0)
claim("oscillation of the estimates at the start", "Sec. 3.6", "yes",
      f"design loop: rate estimate off by up to {peak_rate_err:.0f} °/s, angle estimate "
      f"overshoots by {overshoot:.1f} °", "holds", evidence=peak_rate_err > 0 and overshoot > 0)

# %% [markdown]
# ### Which observer converges first
#
# The thesis adds that the full-order estimates converge faster than a reduced-order observer's,
# but gives neither the reduced-order design nor its figure, so the claim turns on a pole it
# does not state. Under separation each observer's error evolves on its own, $e' = Fe$, and
# the question has an exact answer (`observer_sweep`). We race the two from the same initial
# error — angles right (a reduced-order observer cannot be wrong about the angle it measures)
# and every rate off by 1 rad/s — to $10^{-3}$, sweeping the reduced-order pole $-\ell$; then
# again in the arm's loop, regulating to zero from (3.53) (`loop_studies.observer_race`).
#
# The first table gives the reduced-order observer's time for each pole, alone and in the loop.
# The second takes three full-order designs (a double pole at $-a$): its own time alone, the
# pole $\ell^*$ at which the two observers tie — from the same error, and with both started at
# zero as in the thesis's runs — and the same in the loop (none where the full-order observer
# does not settle there). Below $\ell^*$ the full-order observer is the first, above it the
# reduced-order one. Started at $z = 0$, the reduced-order observer estimates the rate as
# $\ell y$, so its initial error grows with its pole: the second $\ell^*$ accounts for that.

# %%
sweep = observer_sweep.reduced_sweep(point, K, q0, [1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 8.0, 12.0])
show_table(sweep, fmt=".3g")
_, d5, d12 = doubles = observer_sweep.full_order_rows(point, K, q0, [2.0, 5.0, 12.0], sweep)
show_table(doubles, fmt=".3g")
at = {r["reduced-order pole"]: r for r in sweep}
sep5, loop5 = d5["separated (s)"], d5["in the loop (s)"]
by_tol = [observer_sweep.flip_pole([-5.0, -5.0], tol=tol)["ell_star"] for tol in (1e-2, 1e-6)]

# %% [markdown]
# Under separation the order flips at one reduced-order pole for each full-order design, at
# about $0.75a$ for a double pole at $-a$ (the column $\ell^*/a$), and nearer $a$ for a tighter
# tolerance: the full-order error decays like $t\,e^{-at}$, the reduced-order one like
# $e^{-\ell t}$. The book's choice $\ell = 5$ makes the reduced-order observer the first,
# $\ell = 2$ the second. In the loop the answer moves: the gravity that the torque computed
# from the estimate leaves uncancelled feeds the error back (Sec. 7), stretches the full-order
# observer's time several-fold, and the flip moves to a much slower pole; at $\ell = 2$ the
# reduced-order observer is still the first. A full-order double pole at $-2$ does not settle
# in the loop at all. The thesis's sentence may thus hold for the runs it made, if its
# reduced-order pole was slow enough, but it is not a property of the two kinds of observer.

# %%
claim("full-order converges faster than reduced-order (error dynamics)", "Sec. 3.6",
      "yes (no reduced-order design given)",
      f"full-order poles −5: full first iff ℓ < {d5['ℓ*, same error']:.2f} "
      f"({d5['ℓ*, both from zero']:.2f} if both start at zero; {by_tol[0]:.2f} / "
      f"{by_tol[1]:.2f} at tolerance 1e-2 / 1e-6); ℓ = 5: reduced "
      f"{at[-5.0]['separated (s)']:.2f} s vs full {sep5:.2f} s; ℓ = 2: "
      f"{at[-2.0]['separated (s)']:.2f} s", "depends on the unstated reduced-order pole",
      evidence=at[-5.0]["separated (s)"] < sep5 < at[-2.0]["separated (s)"]
      and all(2.0 < ell < 5.0 for ell in (d5["ℓ*, same error"], d5["ℓ*, both from zero"],
                                          *by_tol)))
claim("full-order converges faster than reduced-order (in the loop)", "Sec. 3.6", "yes",
      f"full-order −5: {loop5:.2f} s in the loop vs {sep5:.2f} s alone; flip at "
      f"ℓ* = {d5['ℓ* in the loop']:.2f} (full −12: {d12['ℓ* in the loop']:.2f}); ℓ = 2: reduced "
      f"still first ({at[-2.0]['in the loop (s)']:.2f} s)", "confounded by the gravity coupling",
      evidence=loop5 > 2 * sep5 and d5["ℓ* in the loop"] < 2.0 < d5["ℓ*, same error"]
      and at[-2.0]["in the loop (s)"] < loop5)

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
box = [[r["low"], r["high"]] for r in angle_rows[1:]]   # targets read from figs 3.13-3.14
fig = arm_figures.margin_figure(angles, margin, mark=q_bad, box=box)
plt.show()
box_m = {arm.name: scenario.box_margins(arm, L, box) for arm in (point, dist)}
claim("the scenario of figs 3.12–3.17 is stable with poles −5", "Sec. 3.6", "it converges",
      "; ".join(f"{name}: margin in [{m.min():.1f}, {m.max():.1f}]"
                for name, m in box_m.items()) + " over every target read; needs a double pole "
      f"beyond −{np.sqrt(L[1, 0] - min(m.min() for m in box_m.values())):.2f}",
      "does not hold for our arm (the thesis's is not printed)",
      evidence=all(m.max() < 0 for m in box_m.values()))

# %% [markdown]
# The margin is lowest, far below zero, around $\theta_2 = 90°$, $\theta_3 = 0$ — the arm
# stretched straight up, both links an inverted pendulum over joint 2 — and highest where the
# arm hangs below its joints ($\theta_2 < 0$). The zero contour leaves nearly half the grid on
# the unstable side, and with it the whole rectangle of targets read from figs 3.13–3.14: with
# link 2 nearly upright, the scenario of Sec. 6 is locally unstable for both of our mass models.
# The thesis's arm may differ from ours (it lists no parameters); ours would need the double
# pole given in this section's first row of the claims table. That is less than the whole
# joint space asks (the pole printed above): the scenario lies in the unstable region but away
# from its worst corner, the arm stretched straight up.
#
# The prediction can be checked at one pose. At the star — the set-point of Sec. 8 — the
# linearised error obeys $\lambda^2 + l_1\lambda + (l_2 + \min s) = 0$ with $l_1 = 10$, so a
# negative margin gives a real eigenvalue $\lambda = \big(-l_1 + \sqrt{l_1^2 - 4(l_2 + \min s)}
# \big)/2 > 0$; the Jacobian of the full closed loop (arm, controller and observers, by central
# differences) must have the same one. Observer poles moved to $-12$ should make that pose, and
# every pose of the grid, stable.
#
# Both Jacobians are also decided without rounding by `rigor.prove_hurwitz`: the Routh array of
# the exact characteristic polynomial of the $12\times 12$ float matrix meets a non-positive
# entry for the thesis's observer (stability refuted in rationals, and Arb's eigenvalue balls
# put one eigenvalue strictly in the right half-plane) and none for poles at $-12$. The verdict
# concerns the difference-quotient matrix the chapter computed, whose entries carry the
# quotient's own error (of order $10^{-8}$ or less for a step of $10^{-6}$); a margin near $0.9$
# either way is far beyond it.

# %%
rest = np.column_stack([q_bad, np.zeros(3)])   # at rest on the set-point, estimate exact
J_bad, J_fast = (lp.jacobian(lp.state(q_bad, np.zeros(3), rest)) for lp in
                 (ClosedLoop(point, point, K, obs, q_bad) for obs in (full, fast)))
ev_bad, ev_fast = np.linalg.eigvals(J_bad), np.linalg.eigvals(J_fast)
hz_bad, hz_fast = rigor.prove_hurwitz(J_bad), rigor.prove_hurwitz(J_fast)
rigorous += [("closed loop at the star, poles −5", -ev_bad.real.max(), hz_bad),
             ("closed loop at the star, poles −12", -ev_fast.real.max(), hz_fast)]
m_bad = stability_margin(point, q_bad, L)
predicted = (-10 + np.sqrt(100 - 4 * m_bad)) / 2   # root of λ² + 10λ + margin
print(f"at {np.degrees(q_bad).round(1)} °: margin {m_bad:.2f} (predicted largest eigenvalue "
      f"{predicted:+.3f}); closed-loop Jacobian's largest real part {ev_bad.real.max():+.3f} "
      f"(poles -5), {ev_fast.real.max():+.3f} (poles -12)")
assert m_bad < 0 and np.isclose(ev_bad.real.max(), predicted, atol=1e-4)
claim("observer with poles at −5 suffices (separation)", "Sec. 3.4.3", "implicit",
      f"locally unstable at {100 * unstable:.0f} % of poses; every pose needs a double pole "
      f"beyond −{p_needed:.2f}; at the star refuted exactly (max Re λ ≥ {-hz_bad.bounds[1]:.4f}"
      f"), poles −12 proved", "does not hold; corrected", evidence=ev_fast.real.max() < 0
      and hz_bad.refuted and hz_fast.proved and 0.05 < unstable < 0.95 and p_needed < 12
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
off = [finals["masses +5 %"], finals["masses −5 %"]]
dG = ne.gravity_torques(point, q_ref) - ne.gravity_torques(dist, q_ref)
print(f"point-mass vs distributed model at the set-point: gravity torques differ by "
      f"{np.round(dG, 1)} N m, against the {1.05 - 1:.0%} mass error's "
      f"{np.round(0.05 * ne.gravity_torques(point, q_ref), 1)} N m")
assert np.abs(dG).max() > np.abs(0.05 * ne.gravity_torques(point, q_ref)).max()
claim("static error goes to zero, with model error", "Sec. 3.4.2", "zero",
      f"masses ±5 %: {min(off):.0f}–{max(off):.0f}° left after 40 s (exact model "
      f"{finals['exact model']:.0e}°); point vs distributed masses: gravity off by up to "
      f"{np.abs(dG).max():.1f} N m", "holds for the exact model only",
      evidence=finals["exact model"] < 1e-4 and min(off) > 1.0)

# %% [markdown]
# A 5 % mass error already leaves an offset of tens of degrees, and the point-mass model is
# wrong about the distributed arm's gravity by more than that error is. The thesis's "static
# error goes to zero" holds for the exact model only; a fault-tolerant design (the next
# chapters) has to add integral action, higher gains or an estimate of the mismatch.
#
# ## 10. The stability of every gain, proved
#
# Each stability statement above rests on floating-point eigenvalues. Here every matrix whose
# stability the chapter designs or states is decided again by `rigor.prove_hurwitz`, exactly:
# the float entries are rationals, the characteristic polynomial is formed in FLINT's rationals,
# and its Routh array is positive down the first column precisely when every root lies in the
# open left half-plane. Arb's eigenvalue balls, an independent route, cross-check it and bound
# the margin $-\max\operatorname{Re}\lambda$; they cannot isolate the double poles the observers
# place (a defective eigenvalue), so there the exact test proves a margin of its own, by
# running the same test on the polynomial shifted by a rational $\sigma$. The list: the
# Ackermann gain's $A - BK$; the observers' $A - LC$ at $-5$, at $-12$ and at the sweep's third
# double pole $-2$ (its $-5$ and $-12$ are the same matrices); the design loop of one joint in
# $(x, \hat x)$, the loop the thesis assumes; the reduced-order observer at every pole the sweep
# of Sec. 6 tries; and, from Sec. 7, the two Jacobians at the star and the one-mode error model
# $\lambda^2 + l_1\lambda + (l_2 + \min s)$ there, which must be refuted for the thesis's
# observer.

# %%
designs = {"A − BK (Ackermann, −1 ± j)": A - B @ K, "A − LC, poles −5 (thesis)": full.F,
           "A − LC, poles −12": fast.F,
           "A − LC, poles −2 (Sec. 6)": observers.full_order_observer(A, B, C, [-2.0, -2.0]).F,
           "design loop of one joint, (x, x̂)": np.block([[A, -B @ K], [L @ C, full.F - B @ K]]),
           **{f"reduced-order, pole {r['reduced-order pole']:g}": observers.reduced_order_observer(
               A, B, C, [r["reduced-order pole"]]).F for r in sweep},
           "error model at the star, poles −5": np.array([[0.0, 1.0], [-m_bad, -L[0, 0]]])}
rigorous += [(what, -np.linalg.eigvals(M).real.max(), rigor.prove_hurwitz(M))
             for what, M in designs.items()]
rig_rows = [{"claim": what, "float −max Re λ": float(val), "rigorous verdict": v.status,
             "proved margin": v.row()["lower"], "seconds": v.seconds} for what, val, v in rigorous]
show_table(rig_rows, fmt={"float −max Re λ": ".10g", "proved margin": ".10g", "seconds": ".1e"})
refuted = [w for w, _, v in rigorous if not v.proved]
assert all(v.status != "undecided" for *_, v in rigorous)
assert refuted == ["closed loop at the star, poles −5", "error model at the star, poles −5"]
least, least_what = min((v.bounds[0], w) for w, _, v in rigorous if w not in refuted)
seconds = sum(v.seconds for *_, v in rigorous)
print(f"{len(rigorous)} rigorous checks, {seconds:.2f} s in all")
claims.target("every gain of the chapter Hurwitz; the thesis's observer unstable at the star",
              "issue 19", f"{len(rigorous) - 2} matrices proved Hurwitz exactly (least margin "
              f"{least:.10g}, {least_what}); both at the star refuted exactly", "met (proved)",
              evidence=least > 0 and all(v.bounds[1] < 0 for w, _, v in rigorous if w in refuted))

# %% [markdown]
# Every design is proved, with the margin it was designed for: $1$ for the controller's poles
# $-1 \pm j$ and the pole itself for each reduced-order observer. For the double poles, where
# the margin comes from the exact shifted test, it is the float estimate less one part in
# $2^{30}$, about $10^{-9}$; at $-12$ the estimate is itself $10^{-7}$ short of the pole,
# because the float gain splits the double root by about the square root of the rounding. The
# floating-point column and the proved one agree wherever Arb decided. Both matrices at the
# star are refuted, and their proved upper bounds of $-\max\operatorname{Re}\lambda$ are
# negative: an eigenvalue lies in the right half-plane, which is what the instability of Sec. 7
# says. No check is undecided, and the whole table takes the seconds printed above, most of
# them spent by Arb failing to isolate the double poles before the exact test's own margin
# takes over.
#
# ## Claims checked
#
# Some rows rest on readings rather than on printed numbers, and say so. The scenario of Sec. 6
# rests on MATLAB's automatic limits and on an observer started at zero; the instability of
# that scenario rests on our arm's parameters, which the thesis does not list (a different arm
# shifts the margins, not the mechanism); and the order of convergence of the two observers
# rests on a reduced-order pole the thesis does not give, so those rows state where the order
# flips instead of fixing one pole. The book's own targets (the benchmark, and the proofs of
# Sec. 10) are listed apart, after the source's claims.

# %%
claims.expect(19, 2)
claims.show()

# %% [markdown]
# ## What this chapter adds to the source
#
# - All inverse-kinematics branches in closed form, tested on a dense grid of targets and of
#   configurations, and the printed formulas' failure located and repaired.
# - Newton–Euler dynamics batched over states, equal to Drake and Pinocchio to round-off for a
#   point-mass and a distributed-inertia arm, and timed against them.
# - Drake's `InverseKinematics` as the nonlinear-program view of the same problem.
# - The scenario of figs 3.12–3.17 read from the figures' axes, and run both in the loop the
#   thesis designs and on the arm.
# - A reduced-order observer designed and raced against the full-order one over both
#   observers' poles, with and without the arm's gravity coupling; the sensitivity of the
#   low-gain loop to model error, and the observer bias it causes, quantified.
# - Every designed gain proved stable in exact arithmetic, and the instability of the thesis's
#   observer at the pick-and-place set-point proved too (Sec. 10).
