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
# # A disturbance-decoupled FDI observer for a networked control system with output delay
#
# > Delay-compensated observer, eigenstructure decoupling, the example as printed, and a
# > corrected alternative.
#
# **Source.** Zheng Ying, Fang Hua-jing, Wang Hua, Li Li, *FDI observer for networked control
# systems with output transfer delay* (a Chinese control journal, early 2000s; OCR text). Equation
# and figure numbers are the paper's; much of the example's typesetting is illegible in the scan,
# and we say where we had to choose.
#
# A continuous plant is sampled and its measurements travel over a network that delivers them
# $\tau_k$ sampling periods late. The paper builds an observer that predicts, from its current
# estimate, what the late measurement should be, compares the two, and turns the mismatch into a
# residual that ignores an unknown disturbance but reacts to actuator and sensor faults. The
# decoupling comes from choosing the observer gain so that a chosen row vector becomes an
# eigenvector of the error dynamics for the eigenvalue zero.
#
# The chapter has two parts. The first (Sections 1–4) runs the paper's example on the structure
# the scan prints — its fault matrices, its $Q$, $F$, $L$, $G_{rf}$, $\Lambda$, $P$ and $r(z)$ —
# under both readings of its sampling formula, and compares every printed term with ours. The
# second (Sections 5–10) is a corrected alternative: an exactly sampled plant on which the
# paper's design steps work, a repaired observer gain (the published one leaves an unstable
# mode), the transfer functions, the paper's figures, isolation and a detection study.
#
# The code of the chapter lives in `ftcbook.ncs`: the observer and its transfer functions
# (`observer`), the decoupling design (`eigenstructure`), the example as printed (`printed`), the
# corrected alternative (`example`), the isolation filters (`model_matching`, `isolation`), the
# studies the chapter runs (`study`, `lemma2_gaps`, `detection`) and its figures (`figures`). One
# random generator, seeded once, feeds every random disturbance below in the order the sections
# draw them.

# %%
import numpy as np
from scipy.linalg import expm

from ftcbook import rigor
from ftcbook.book.claims import ClaimsTable
from ftcbook.book.manifest import read_json
from ftcbook.book.tables import show_table
from ftcbook.ncs import detection, figures, isolation, lemma2_gaps, study
from ftcbook.ncs import eigenstructure as es
from ftcbook.ncs import example as ex
from ftcbook.ncs import model_matching as mm
from ftcbook.ncs import observer as no
from ftcbook.ncs import printed as pr

claims = ClaimsTable("paper")
claim = claims.add
rng = np.random.default_rng(5)
rigorous = []   # (claim, float 1 − ρ, Verdict) for the table of rigorous verdicts at the end

# %% [markdown]
# # Part I — the example as printed
#
# ## 1. The sampled plant and the delayed output
#
# The plant (1) is $\dot x = Ax + Bu + B_d d + B_f f$, $y = Cx + Df$. A zero-order hold with period
# $T$ gives (2)–(3): $x(k+1) = \Phi x(k) + \Gamma u(k) + \Gamma_d d(k) + \Gamma_f f(k)$,
# $y(k) = Cx(k) + Df(k)$, with $\Phi = e^{AT}$ and $\Gamma_\ast = \int_0^T e^{A(T-s)}B_\ast\,ds$.
# The network hands the observer $w(k) = y(k-\tau_k)$. The paper prints the sampled matrix
# $\Phi = \left[\begin{smallmatrix}4.1945 & 3.1945\\ 3.1945 & 4.1945\end{smallmatrix}\right]$ for
# $T = 1$ s. Its matrix logarithm tells us which $A$ it came from:

# %%
A_round = ex.continuous_matrix(ex.PHI_PRINTED)
phi_gap = np.max(np.abs(expm(A_round) - ex.PHI_PRINTED))
print("log(Phi_printed) =", A_round.tolist(), "  eig(Phi) =", np.linalg.eigvals(expm(A_round)))
claim("Φ = e^{AT}", "Sec. 5", "[[4.1945, 3.1945], [3.1945, 4.1945]]",
      f"e^A for A = {pr.as_text(A_round)}, agrees to {phi_gap:.0e}", "holds",
      evidence=np.allclose(A_round, np.ones((2, 2))) and phi_gap < 5e-5)

# %% [markdown]
# So $A = \left[\begin{smallmatrix}1 & 1\\ 1 & 1\end{smallmatrix}\right]$, with eigenvalues 0 and
# 2: the plant is open-loop unstable, and $[1, 1]^T$ is its unstable direction.
#
# What else the scan shows of the example: the continuous fault matrix
# $B_f = \left[\begin{smallmatrix}1 & 0\\ 1 & 0\end{smallmatrix}\right]$ — fault 1 enters both
# states equally, fault 2 does not enter the state at all — and its sampled version
# $\Gamma_f = \left[\begin{smallmatrix}3.4366 & 0\\ 3.4366 & 0\end{smallmatrix}\right]$; $B$ and
# $B_d$ print as the same glyph, a unit vector (which one is not legible), and the sampled input
# matrix shows the entry 1.7183. $C$ and $D$ are not legible ($C = I$ follows from the printed
# $F$ and $L$, Section 3). The numbers are $1.7183 = e - 1$ and $3.4366 = 2(e-1)$. The exact
# hold cannot give them: $\int_0^1 e^{As}ds = I + \tfrac{e^2-3}{4}A$. They come out exactly if
# the exponential in (3) is taken entry by entry (every entry of $e^{\circ A(T-s)}$ is $e^{1-s}$,
# integrating to $e-1$) — the element-wise `exp` of a matrix, a classic slip in MATLAB code.
# We carry both readings, *entry-wise* and *ZOH*, through the paper's design
# (`printed.printed_plant`; $\Phi$ is the printed, true exponential in both):

# %%
hold = ex.hold_integrals(A_round, T=1.0)
rows, sampled = pr.sampling_table()
show_table(rows, index="sampling (3)")

# %% [markdown]
# The entry-wise row reproduces every legible printed number; the ZOH row reproduces none of
# them, although its $\Gamma_f$ has the printed zero pattern. The two claims:

# %%
Gf = {rd: p[1].Gamma_f for rd, p in sampled.items()}
gap_f = {rd: float(np.max(np.abs(G - pr.GAMMA_F_PRINTED))) for rd, G in Gf.items()}
same_pattern = all(np.allclose(G[:, 1], 0) and np.isclose(G[0, 0], G[1, 0]) for G in Gf.values())
claim("Γ_f = [[3.4366, 0], [3.4366, 0]] from B_f = [[1, 0], [1, 0]]", "Sec. 5, eq. (3)",
      "[[3.4366, 0], [3.4366, 0]]", f"entry-wise {pr.as_text(Gf['entry-wise'])} (agrees to "
      f"{gap_f['entry-wise']:.0e}); ZOH {pr.as_text(Gf['ZOH'])}: the same pattern, off by "
      f"{gap_f['ZOH']:.4f}", "holds only with an entry-wise exponential",
      evidence=gap_f["entry-wise"] < 5e-5 and gap_f["ZOH"] > 0.1 and same_pattern)
zoh_entries = sorted({round(float(v), 4) for v in hold["zoh"].ravel()})
ew = np.concatenate([np.ravel(m) for p in sampled["entry-wise"].values()
                     for m in (p.Gamma, p.Gamma_d)])
claim("entry 1.7183 of the sampled Γ, Γ_d (unit B, B_d)", "Sec. 5, eq. (3)", "1.7183",
      f"entry-wise: {min(ew):.4f} in every entry, for either unit vector; ZOH: "
      f"{', '.join(f'{v:.4f}' for v in zoh_entries)}", "holds only with an entry-wise exponential",
      evidence=np.allclose(ew, np.e - 1, atol=1e-8)
      and abs(min(ew) - pr.ENTRY_PRINTED) < 5e-5
      and not np.any(np.isclose(hold["zoh"], pr.ENTRY_PRINTED, atol=1e-3)))

# %% [markdown]
# Under the entry-wise reading the hold matrix is $(e-1)\,\mathbf 1\mathbf 1^T$, of rank one: every
# input, disturbance and fault — whatever its $B_\ast$ — enters along $[1, 1]^T$. Under the ZOH
# reading the fault matrix keeps the printed pattern (fault 1 along $[1, 1]^T$, an eigenvector
# of $A$, fault 2 not in the state) but with $3.1945 = (e^2-1)/2$, while a unit $B_d$ now enters
# off that direction. Both facts decide what Steps 1 and 3 do below.
#
# The delay is 0.1 s at $T = 1$ s, one whole period: $\tau_k = 1$.

# %%
tau = no.delay_steps(0.1, 1.0)
claim("τ_k = 1 for a 0.1 s delay at T = 1 s", "Sec. 5", "1", f"ceil(0.1/1) = {tau}", "holds",
      evidence=tau == 1)
printed_e = pr.printed_plant("entry-wise")
Phi, C, Gd = printed_e.Phi, printed_e.C, printed_e.Gamma_d
Q = ex.Q_PAPER

# %% [markdown]
# ## 2. The delay-compensated observer (6) and its error (7)
#
# Running the model $\tau$ steps backwards, $x(k-\tau) = \Phi^{-\tau}x(k) - \sum_{i=1}^{\tau}
# \Phi^{i-\tau-1}(\Gamma u + \Gamma_d d + \Gamma_f f)(k-i)$ (4), so the observer predicts
# $\hat w(k) = C\Phi^{-\tau}\hat x(k) - C\sum_i \Phi^{i-\tau-1}\Gamma u(k-i)$ and corrects
# $\hat x(k+1) = \Phi\hat x(k) + \Gamma u(k) + F_\tau(w(k) - \hat w(k))$ (6). The error
# $e = x - \hat x$ then obeys (7),
#
# $$e(k+1) = L_\tau e(k) + \Gamma_d d(k) + \Gamma_f f(k)
#   + F_\tau C\sum_{i=1}^{\tau}\Phi^{i-\tau-1}\big(\Gamma_d d + \Gamma_f f\big)(k-i)
#   - F_\tau D f(k-\tau),\qquad L_\tau = \Phi - F_\tau C\Phi^{-\tau}.$$
#
# $\Phi$ must be invertible (always so for $\Phi = e^{AT}$), and since $\Phi^{-\tau}$ commutes with
# $\Phi$, $(\Phi, C\Phi^{-\tau})$ is observable exactly when $(\Phi, C)$ is — which is Lemma 1.
# The library refuses the cases where this breaks:

# %%
for bad, args in (("singular Phi", (np.diag([1.0, 0.0]), np.eye(2), Gd, 1)),
                  ("unobservable pair", (np.diag([0.5, 0.7]), [[1.0, 0.0]], Gd, 1)),
                  ("negative delay", (Phi, C, Gd, -1))):
    try:
        es.check_system(*args)
    except ValueError as err:
        print(f"{bad}: {err}")
    else:
        raise AssertionError(f"{bad} was accepted")

# %% [markdown]
# The residual (9) is $r(k) = Q(y(k) - C\hat x(k)) = QCe(k) + QDf(k)$; it can be formed once
# $y(k)$ has arrived, at time $k + \tau_k$. Its z-transform (10) splits into
# $G_{rd}(z)d + G_{rf}(z)f$ with
# $G_{rd}(z) = QC(zI-L)^{-1}\big(\Gamma_d + FC\sum_i\Phi^{i-\tau-1}\Gamma_d z^{-i}\big)$ (11) and
# $G_{rf}$ (12). The library realises both from the state-space pieces, stacking the error with
# the last $\tau$ inputs (`observer.error_system`), and we check the realisation against a
# direct evaluation of (11).
#
# ## 3. Steps 1 and 2 on the printed plant (Lemma 2)
#
# With $H = QC$, Lemma 2 asks for $H\Gamma_d = 0$, $HFC\sum_i\Phi^{i-\tau-1}\Gamma_d = 0$ and either
# $HL = 0$ (case 1: the rows of $H$ are left eigenvectors of $L$ for the eigenvalue 0) or
# $L\Gamma_d = 0$ (case 2: $\Gamma_d$ a right eigenvector). Writing $G = C\Phi^{-\tau}$, case 1 is a
# small linear system: $HL = 0$ fixes $HF$ through $(HF)C = H\Phi^{\tau+1}$, and the second
# condition then reads $H\sum_{i=1}^{\tau}\Phi^i\Gamma_d = 0$, a condition on $Q$ alone. So Step 1
# of the paper's algorithm becomes a null-space computation (`eigenstructure.admissible_q`), and
# Step 2 places the remaining eigenvalues of $L$ on a reduced pair with
# `scipy.signal.place_poles`.
#
# One more fact settles Step 1 before any gain is chosen. For $\tau \ge 1$ an impulse of $d$ gives
# $e(1) = \Gamma_d$ and, by (7), $e(2) = L\Gamma_d + FC\Phi^{-\tau}\Gamma_d = \Phi\Gamma_d$: the
# first two Markov parameters of $G_{rd}$ are $QC\Gamma_d$ and $QC\Phi\Gamma_d$ *whatever* $F$ is
# (`printed.fixed_markov`). Both must vanish for $G_{rd} = 0$. The table runs Step 1 for both
# readings and both unit vectors $B_d$: $QC\Gamma_d$ for the paper's $Q = [1, -1]$; the $Q$ that
# Step 1 picks instead; its fixed second Markov parameter, and the same parameter realised from
# the state space of (7) with the published gain and with a gain from plain pole placement; and
# what case 1 of Lemma 2 admits.

# %%
F_placed = study.plain_pole_placement(Phi, C, tau, [0.3, 0.35])
step1 = pr.step1_rows(Q, {"paper F": ex.F_PAPER, "placed F": F_placed}, tau)
show_table(step1, fmt=".4f")
ew1 = [r for r in step1 if r["reading"] == "entry-wise"]
zoh1 = [r for r in step1 if r["reading"] == "ZOH"]
m2 = [[r[k] for k in ("Q C Φ Γ_d (fixed)", "2nd Markov of G_rd, paper F",
                     "2nd Markov of G_rd, placed F")] for r in zoh1]   # equal: F plays no part
claim("Step 1: Q = [1, −1] gives Q C Γ_d = 0", "Sec. 5, Step 1", "0",
      f"entry-wise: {max(abs(r['Q C Γ_d, Q = [1, −1]']) for r in ew1):.0e} for either unit "
      f"B_d; ZOH: {zoh1[0]['Q C Γ_d, Q = [1, −1]']:+.4f} (B_d = e1), "
      f"{zoh1[1]['Q C Γ_d, Q = [1, −1]']:+.4f} (e2)", "holds only with the entry-wise hold",
      evidence=all(abs(r["Q C Γ_d, Q = [1, −1]"]) < 1e-12 for r in ew1)
      and all(abs(r["Q C Γ_d, Q = [1, −1]"]) > 0.5 for r in zoh1))
Q_case1 = es.admissible_q(Phi, C, Gd, tau)   # entry-wise plant, either unit B_d
claim("a decoupled residual exists (the algorithm does not stop at Step 2)", "Sec. 5, Steps 1–2",
      "yes: Q = [1, −1] and the printed F", "entry-wise: yes, case 1 admits exactly the line "
      f"through {pr.as_text(Q_case1 / Q_case1[0, 0])}; ZOH, unit B_d: no Q for any F — the Q "
      f"of Step 1 leaves Q C Φ Γ_d = {abs(zoh1[0]['Q C Φ Γ_d (fixed)']):.4f} (B_d = e1) in "
      "G_rd, paper F and placed F alike",
      "holds only with the entry-wise hold",
      evidence=Q_case1.shape == (1, 2) and np.allclose(Q_case1 / Q_case1[0, 0], Q)
      and all(r["case 1 admits"] != "no Q" and abs(r["Q C Φ Γ_d (fixed)"]) < 1e-12
              for r in ew1) and all(r["case 1 admits"] == "no Q" for r in zoh1)
      and all(np.allclose(m, m[0]) and abs(m[0]) > 1 for m in m2))

# %% [markdown]
# With the entry-wise hold the disturbance enters along $[1, 1]^T$, an eigenvector of $\Phi$, so
# $Q = [1, -1]$ meets both fixed conditions and is the only admissible $Q$ (up to scale). With the
# exact hold and a unit $B_d$, $\Gamma_d$ and $\Phi\Gamma_d$ span the plane, no non-zero $Q$
# annihilates both, and no gain can help: the example as printed has *no* disturbance-decoupled
# residual under a correct zero-order hold. Only a $B_d$ along an eigenvector of $A$ escapes this
# ($[1, 1]^T$ with $Q = [1, -1]$, or $[1, -1]^T$ with $Q = [1, 1]$); the alternative of Part II
# uses the first.
#
# ### Step 2: the published gain
#
# The paper's gain is $F = \left[\begin{smallmatrix}20.41 & 19.41\\ 19.41 & 20.41
# \end{smallmatrix}\right]$ with $L = \left[\begin{smallmatrix}1 & 1\\ 1 & 1\end{smallmatrix}
# \right]$. $L = \Phi - FC\Phi^{-1}$ involves only $\Phi$, so it is the same under both readings;
# the Lemma 2 quantities are those of the entry-wise plant. Whether a discrete observer is
# stable is decided twice: by numpy's eigenvalues and, exactly, by `rigor.prove_schur_stable`,
# which runs the Schur–Cohn test on the characteristic polynomial of the float matrix in
# rationals (an Arb eigenvalue enclosure cross-checks it and bounds $1 - \rho$):

# %%
L_paper = no.observer_matrix(Phi, C, ex.F_PAPER, tau)
eig_paper = np.sort(np.linalg.eigvals(L_paper).real)
res_paper = es.lemma2_residuals(Phi, C, Gd, tau, ex.F_PAPER, Q)
print("L = Phi - F C Phi^-1 =", np.round(L_paper, 5).tolist(), "  eigenvalues:", eig_paper)
print("Lemma 2 quantities:", {k: f"{v:.1e}" for k, v in res_paper.items()})
sc_paper = rigor.prove_schur_stable(L_paper)
rigorous.append(("ρ(L) < 1, published F", 1 - np.abs(eig_paper).max(), sc_paper))
claim("L = Φ − F C Φ^{−1} (with C = I)", "Sec. 5, Step 2", "[[1, 1], [1, 1]]",
      pr.as_text(np.round(L_paper, 4)), "holds", evidence=np.max(np.abs(L_paper - 1.0)) < 1e-4
      and res_paper["H L"] < 1e-10 and res_paper["H Gamma_d"] < 1e-12)
claim("the observer designed in Step 2 is a valid (stable) observer", "Sec. 5", "implied",
      f"eig(L) = {{{eig_paper[0]:.0e}, {eig_paper[1]:.4f}}}: an unstable mode at "
      f"{eig_paper[1]:.4f}", f"fails; refuted exactly (1 − ρ ≤ {sc_paper.bounds[1]:.4f})",
      evidence=eig_paper[1] > 1 and abs(eig_paper[0]) < 1e-10 and sc_paper.refuted)

# %% [markdown]
# The arithmetic is right and so is the decoupling: $[1, -1]$ is a left eigenvector of $L$ for 0.
# But the other eigenvalue is 2. The published $L$ is in fact the continuous-time $A$ again, and
# its unstable eigenvector is $[1, 1]^T$ — precisely the direction in which, under the entry-wise
# reading, the disturbance and every fault enter ($L\Gamma_d = 2\Gamma_d$). The observer's
# estimate diverges; the residual cannot see it only because $H$ annihilates that direction
# (Section 7 simulates it).
#
# ### Two remarks on Lemma 2 as printed
#
# *The second condition must hold term by term.* In (11) the $i$-th delayed term carries its
# own $z^{-i}$, so $G_{rd} = 0$ needs $HFC\Phi^{i-\tau-1}\Gamma_d = 0$ for every $i$, not only
# their sum. For $\tau = 1$ the two readings agree; for $\tau = 2$ they do not. *Case 2 is not
# sufficient.* With $L\Gamma_d = 0$ the disturbance still re-enters through
# $FC\Phi^{i-\tau-1}\Gamma_d$, a vector $L$ need not send into $\ker H$. (In the example case 2
# happens to work, because $\Gamma_d$ is an eigenvector of $\Phi$.) Two random 3-state systems
# ($C = I$, `lemma2_gaps.lemma2_counterexamples`) show both: (a) with $\tau = 2$, a $Q$ that meets
# only the summed condition and a gain with $HL = 0$; (b) with $\tau = 1$, case 2 with
# $Q\Gamma_d = Q\Phi\Gamma_d = 0$ (so that $HFC\Phi^{-1}\Gamma_d = 0$ as well). The table lists
# the norms of Lemma 2's quantities and, last, the largest of the first ten Markov parameters of
# $G_{rd}$ — zero exactly when the residual is decoupled.

# %%
gaps = lemma2_gaps.lemma2_counterexamples(seed=7)
r2, rr = gaps["summed"], gaps["case2"]
mk2, mkr = r2["max |Markov(G_rd)|"], rr["max |Markov(G_rd)|"]
show_table({"(a) τ = 2, summed condition only": r2, "(b) τ = 1, case 2": rr},
           index="counterexample", fmt=".1e")
claim("Lemma 2 gives G_rd = 0", "Lemma 2", "sufficient (cases 1 and 2)",
      f"case 1 holds for τ = 1; τ = 2 needs each term to vanish (G_rd up to {mk2:.2f} "
      f"otherwise); case 2 leaves G_rd up to {mkr:.2f}", "holds only in part",
      evidence=r2[lemma2_gaps.SUM_KEY] < 1e-8 and r2["H L"] < 1e-8 and mk2 > 1e-3
      and max(rr["H Gamma_d"], rr["L Gamma_d"]) < 1e-8 and mkr > 1e-3)

# %% [markdown]
# In (a) the printed sum and $HL$ vanish, yet a single delayed term does not and $G_{rd}$ is far
# from zero; in (b) $H\Gamma_d$, the delayed term and $L\Gamma_d$ all vanish and $G_{rd}$ still
# does not.
#
# ## 4. Steps 3 and 4 as printed: $G_{rf}$, $P$ and the residual
#
# With $HL = 0$, $H(zI-L)^{-1} = z^{-1}H$, and (12) becomes the finite sum of the paper's Remark,
# for $\tau = 1$: $G_{rf} = QD + z^{-1}H\Gamma_f + z^{-2}H(FC\Phi^{-1}\Gamma_f - FD)$. It splits
# into a *state path* (the terms in $\Gamma_f$) and a *D path* (the terms in $D$). For the published
# gain $HF = H$ and $H\Phi^{-1} = H$ (printed below), so the D path is $QD(1 - z^{-2})$: its $z^0$
# and $z^{-2}$ coefficients are opposite whatever $D$ is. $D$ is not legible; $D = I$ is the one
# whose $z^{-2}$ term matches the printed one. The table compares, power by power, the printed
# $G_{rf} = [-z^{-2}, z^{-2}]$ with the state path under each reading and with $G_{rf}$ realised
# from the state space of (7) with $D = I$ (`printed.grf_rows`, which also checks that the Remark's
# sum and the realisation agree).

# %%
s3 = pr.step3(ex.F_PAPER, Q, tau)
show_table(s3.rows)
G_e, G_act, state_max = s3.G, s3.G_actuator, s3.state_max
print(f"H F = {pr.as_text(Q @ ex.F_PAPER)}, H Phi^-1 = {pr.as_text(Q @ np.linalg.inv(Phi))}; "
      f"largest state-path term {state_max:.0e}; largest |z^0 + z^-2| of the D path over a "
      f"basis of D {s3.opposite:.0e}")
print("G_rf with D = D_s (fault 1 an actuator fault only):",
      {f"z^{k}": pr.as_text(v) for k, v in G_act.items()})

# %%
claim("G_rf(z) = [−z^{−2}, z^{−2}]", "Sec. 5, Step 3", "[−z^-2, z^-2]",
      f"(12) gives Q D (1 − z^-2) for every D (state path ≤ {state_max:.0e}, both readings); "
      f"D = I matches the printed z^-2 term {pr.as_text(G_e[-2])} and adds "
      f"{pr.as_text(G_e[0])} at z^0", "fails (the direct term Q D of (9) is dropped)",
      evidence=s3.opposite < 1e-12 and state_max < 1e-12 and set(G_e) == {0, -2}
      and np.allclose(G_e[-2], pr.G_RF_PRINTED[-2]) and np.allclose(G_e[0], -G_e[-2]))
col1 = max(abs(v[0, 0]) for v in G_act.values())
claim("Step 3: G_rf ≠ 0", "Sec. 5, Step 3", "≠ 0", "≠ 0, but the printed Γ_f never reaches r "
      "(its columns lie along [1, 1], in ker H); with fault 1 an actuator fault only (D = "
      f"{pr.as_text(pr.D_SENSOR)}) its column of G_rf is {col1:.0e} at every power",
      "holds only for faults that reach the output directly",
      evidence=state_max < 1e-12 and all(abs(v[0, 0]) < 1e-12 for v in G_act.values())
      and max(abs(v[0, 1]) for v in G_act.values()) > 0.5)

# %% [markdown]
# So the printed $G_{rf}$ is (12) without its direct term, and it needs a $D$ that puts fault 1
# on an output (fault 1's path through the state is invisible: $\Gamma_f$ sends it along
# $[1, 1]^T$, which $H$ annihilates under both readings). Were fault 1 an actuator fault only,
# the residual could not detect it at all.
#
# **Step 4.** The paper states that mutual isolation cannot be achieved with a $1\times 2$
# $G_{rf}$, takes $\Lambda = I$ and reports $P = [-z^2, z^2]^T$ as a minimiser of (14), ending
# with $r(z) = \left[\begin{smallmatrix}1 & -1\\ \cdot & \cdot\end{smallmatrix}\right]f(z)$ (the
# second row is not legible). This $P$ looks two steps ahead, so we evaluate (14) on the unit
# circle with $P$ and $G_{rf}$ as Laurent polynomials (`printed.matching_error`), with the
# printed $G_{rf}$ and with ours; the exact inverse (13) and the SDP for (14) over causal FIR
# filters (Section 9) on our $G_{rf}$ give the comparison.

# %%
s4 = pr.step4(ex.F_PAPER, Q, tau, order=2)
print("(13):", s4.refusal)
assert s4.refusal is not None and "full column rank is impossible" in s4.refusal
PG, J_p, J_o, J_0, fir_p = s4.PG, s4.J_printed, s4.J_ours, s4.J_zero, s4.fir
print(f"P G_rf (printed) = {pr.as_text(PG[0])} z^0;  J of (14): printed P with printed G_rf "
      f"{J_p:.4f}, with ours {J_o:.4f};  P = 0: {J_0:.4f};  best causal FIR of order 2: "
      f"{fir_p['γ from the SDP']:.4f} (sweep {fir_p['sweep max σ']:.4f})")

# %% [markdown]
# The printed product is a constant: the advance $z^2$ in $P$ undoes the two-step delay of the
# printed $G_{rf}$, so $I - PG_{rf} = \left[\begin{smallmatrix}0 & 1\\ 1 & 0\end{smallmatrix}
# \right]$, whose largest singular value is 1. Our $G_{rf} = (1 - z^{-2})[1, -1]$ keeps its
# direct term, and with it $PG_{rf}$ picks up a factor $z^2 - 1$: along the direction
# $[1, -1]^T$ the error becomes $2z^2 - 1$, whose modulus reaches 3 at $z = \pm j$. The SDP over
# causal filters, on the other hand, cannot beat the trivial filter. The rows:

# %%
claim("P = [−z², z²]^T minimises (14) with Λ = I", "Sec. 5, Step 4", "P = [−z², z²]^T",
      f"with the printed G_rf, J = {J_p:.4f}, the least possible (J ≥ 1 for every P, Section 9), "
      f"but P looks {pr.max_advance(pr.P_PRINTED)} steps ahead; with G_rf of (12), J = "
      f"{J_o:.4f}, worse than P = 0 ({J_0:.4f}); best causal FIR of order 2: "
      f"{fir_p['γ from the SDP']:.4f}", "holds only for the printed G_rf, and not causally",
      evidence=abs(J_p - 1) < 1e-9 and pr.max_advance(pr.P_PRINTED) == 2
      and J_o > J_0 + 1 and abs(J_0 - 1) < 1e-9 and abs(fir_p["γ from the SDP"] - 1) < 1e-5
      and abs(fir_p["sweep max σ"] - 1) < 1e-5)
claim("r(z) = P G_rf f, first row [1, −1]", "Sec. 5, Step 4", "[[1, −1], …] f(z)",
      f"P G_rf = {pr.as_text(PG[0])} (a constant) from the printed P and G_rf", "holds",
      evidence=set(PG) == {0} and np.allclose(PG[0][0], pr.R_ROW_PRINTED))
rank_PG = np.linalg.matrix_rank(PG[0])
cols_opposite = all(np.allclose(v[:, 1], -v[:, 0]) for v in G_e.values())
claim("curves 1 and 2 of Fig. 3 signal the sensor and the actuator fault respectively",
      "Sec. 5, Fig. 3", "almost", f"the printed r(z) has rank {rank_PG} and r_2 = −r_1: both "
      "curves carry f_1 − f_2; with G_rf of (12) the two faults' columns are opposite at every "
      "power, so no P can tell f_1 from −f_2", "fails",
      evidence=rank_PG == 1 and np.allclose(PG[0][1], -PG[0][0]) and cols_opposite)

# %% [markdown]
# The printed $P$ does attain the least value of (14), $J = 1$, for the printed $G_{rf}$ — but so
# does $P = 0$, and it needs the residual two samples ahead. With the direct term restored it is
# no minimiser at all. The residual it produces does not isolate anything: its two components
# are the same signal with opposite signs, the difference of the two faults. With the printed
# $\Gamma_f$ even that is the best any filter could do, since the two faults' columns of
# $G_{rf}$ are opposite: a residual sees $f_1 - f_2$ and nothing else.
#
# # Part II — a corrected alternative
#
# ## 5. An exactly sampled plant on which the paper's steps work
#
# Part I leaves four problems: the sampled matrices use an entry-wise exponential; with the exact
# hold a unit $B_d$ cannot be decoupled by any gain; the printed $\Gamma_f$ hides fault 1 from
# the residual's state path; the published gain is unstable. The alternative (the plant
# `pipelines/ncs_detection.py` also builds, `example.example_plant`) keeps the printed $A$, $Q$,
# $C = I$, $\tau = 1$ and the two kinds of fault, samples exactly with `scipy.signal.cont2discrete`,
# and chooses the rest:
#
# * $B_d = [1, 1]^T$: with the exact hold this is the one direction (up to scale) for which the
#   paper's $Q = [1, -1]$ decouples (Section 3);
# * $f = (f_s, f_a)$, sensor fault first as in the legend of Fig. 3: $B = [1, 0]^T$,
#   $B_f = [0\;\; B]$ (the actuator fault enters with the input) and
#   $D = \left[\begin{smallmatrix}0 & 0\\ 1 & 0\end{smallmatrix}\right]$ (the sensor fault
#   corrupts output 2). Its $\Gamma_f$ has the opposite pattern to the printed one — the first
#   column zero — and the actuator fault now reaches $H$.

# %%
plant = ex.example_plant(A_round)
Phi, C, Gd = plant.Phi, plant.C, plant.Gamma_d
Q_basis = es.admissible_q(Phi, C, Gd, tau)
print("Gamma =", pr.as_text(plant.Gamma), " Gamma_d =", pr.as_text(Gd), " Gamma_f =",
      pr.as_text(plant.Gamma_f), " H Gamma_f =", pr.as_text(Q @ C @ plant.Gamma_f))
print("admissible Q (orthonormal H):", pr.as_text(Q_basis))
claims.target("the alternative keeps the paper's Q", "book's reconstruction (B_d = [1, 1]^T, "
              "exact hold)", f"|Q C Γ_d| = {np.linalg.norm(Q @ C @ Gd):.0e}; case 1 admits "
              f"exactly the line through [1, −1]; H Γ_f = {pr.as_text(Q @ C @ plant.Gamma_f)}",
              "met", evidence=Q_basis.shape == (1, 2) and np.linalg.norm(Q @ C @ Gd) < 1e-12
              and abs(abs(Q_basis @ Q.T)[0, 0] / np.sqrt(2) - 1) < 1e-12
              and abs((Q @ C @ plant.Gamma_f)[0, 1]) > 0.5 and not plant.Gamma_f[:, 0].any())

# %% [markdown]
# ### A design with all free eigenvalues inside the unit circle
#
# Keeping $H = QC$ as the left eigenvector for 0 and placing the free eigenvalue at 0.3. For
# comparison, python-control's `place` is asked for the same spectrum $\{0, 0.3\}$ on the dual
# pair, with no say over the eigenvectors:

# %%
design = es.decoupled_observer(Phi, C, Gd, tau, [0.3], Q=Q)
F_new, L_new = design.F, design.L
eig_new = np.sort(np.linalg.eigvals(L_new).real)
h0 = study.left_eigenvector(L_new, 0.0)
print("F =", np.round(F_new, 4).tolist(), "\nL =", np.round(L_new, 4).tolist(),
      "\neig(L) by numpy:", eig_new, "  left eigenvector for 0:", np.round(h0, 6))
L_ct = no.observer_matrix(Phi, C, study.plain_pole_placement(Phi, C, tau, [0.0, 0.3]), tau)
eig_ct = np.sort(np.linalg.eigvals(L_ct).real)
print("ct.place: eig(L) =", np.round(eig_ct, 6), f" |H L| = {np.linalg.norm(Q @ C @ L_ct):.3f}")
assert np.allclose(eig_ct, [0.0, 0.3], atol=1e-8) and np.linalg.norm(Q @ C @ L_ct) > 1e-3
sc_new, sc_ct = (rigor.prove_schur_stable(M) for M in (L_new, L_ct))
rigorous += [("ρ(L) < 1, corrected F", 1 - np.abs(eig_new).max(), sc_new),
             ("ρ(L) < 1, python-control place", 1 - np.abs(eig_ct).max(), sc_ct)]
claims.target("a decoupling F with a stable observer", "book's corrected design (free "
              "eigenvalue 0.3)", f"F = {np.round(F_new, 3).tolist()}, eig(L) = "
              f"{{{eig_new[0]:.0e}, {eig_new[1]:.4f}}}, |HL| = "
              f"{np.linalg.norm(Q @ C @ L_new):.0e}",
              f"met; ρ(L) < 1 proved exactly (1 − ρ ≥ {sc_new.bounds[0]:.4f})",
              evidence=np.allclose(eig_new, [0.0, 0.3], atol=1e-10) and sc_new.proved
              and np.allclose(h0, [1.0, -1.0], atol=1e-10)
              and np.linalg.norm(Q @ C @ L_new) < 1e-10)

# %% [markdown]
# Eigenvalues alone are not enough: python-control's `place` puts the spectrum at $\{0, 0.3\}$ too
# but with the wrong left eigenvector, so $HL \neq 0$ and the disturbance leaks in. The
# eigenvector is what the decoupling needs. Once $HL = 0$ fixes $HF$, the rest of $F$ moves only
# the free eigenvalue (and its eigenvector); the published design put that eigenvalue at 2.
#
# ## 6. Transfer functions: $G_{rd} = 0$, $G_{rf} \neq 0$
#
# For both gains, the published and the corrected one, we measure $G_{rd}$ on the alternative
# twice — from the state-space realisation of (7) and by evaluating (11) directly on the unit
# circle — then $G_{rf}$, and $G_{rd}$ once more for the residual $r_w$ formed from what has
# arrived:

# %%
rows = study.transfer_rows(plant, {"paper": ex.F_PAPER, "corrected": F_new}, Q, tau)
show_table(rows, fmt={"max σ(G_rd), state space": ".1e", "max |(11)|, direct": ".1e",
                      "max σ(G_rf)": ".4f", "max σ(G_rd), r_w": ".1e"})
mk = study.grf_markov(plant, F_new, Q, tau)
print("Markov parameters of G_rf (corrected): ", np.round(mk, 6).tolist())
assert np.allclose(study.grf_markov(plant, ex.F_PAPER, Q, tau), mk, atol=1e-4)
rem = pr.laurent_sum(*pr.remark_grf(plant, F_new, Q, tau))   # the Remark's sum, checked below
claim("G_rd(z) = 0", "eq. (11), Lemma 2 (alternative)", "0",
      f"max over the frequency grid {max(r['max σ(G_rd), state space'] for r in rows):.0e} "
      "(both designs)", "holds",
      evidence=all(max(r["max σ(G_rd), state space"], r["max |(11)|, direct"],
                       r["max σ(G_rd), r_w"]) < 1e-12 for r in rows))
claim("G_rf(z) ≠ 0", "eq. (12), Step 3 (alternative)", "≠ 0",
      f"G_rf = {pr.as_text(mk[0])} + {pr.as_text(mk[1])} z^-1 + {pr.as_text(mk[2])} z^-2 (same "
      f"for both designs), ‖G_rf‖∞ = {rows[1]['max σ(G_rf)']:.3f}", "holds",
      evidence=all(r["max σ(G_rf)"] > 1.0 for r in rows)
      and all(np.allclose(mk[k], rem.get(-k, 0.0), atol=1e-9) for k in range(len(mk))))

# %% [markdown]
# Because $HL = 0$, $H(zI-L)^{-1} = z^{-1}H$ and the residual is a finite impulse response in the
# faults: $G_{rf}(z) = QD + z^{-1}H\Gamma_f + z^{-2}H(FC\Phi^{-1}\Gamma_f - FD)$, and $HF$ is fixed
# by $HL = 0$. So the residual is the *same* for the published and the corrected gain — the free
# eigenvalue only changes what the state estimate does. A step sensor fault shows up for two
# samples only (the $-1$ and $+1$ cancel in steady state); a step actuator fault settles at
# $H\Gamma_f + 1$.
#
# The last column is the residual formed at once from what has arrived,
# $r_w(k) = Q(w(k) - \hat w(k))$. Working (6)–(7) through, its disturbance part vanishes when
# $QC\Phi^{-\tau}$ (rather than $QC$) is the left eigenvector of $L$ for 0 and $QC\Gamma_d = 0$;
# in the example $H\Phi = H$, so both residuals are decoupled by the same design.
#
# ## 7. What the unstable mode does
#
# On the alternative, with a stabilising state feedback $u = -K_c\hat x$ (eigenvalues of
# $\Phi - \Gamma K_c$ at 0.5, 0.6; the plant itself is unstable), a random disturbance
# $d \in [-1, 1]$ and no fault, over 25 samples:

# %%
Kc = ex.stabilising_feedback(plant, [0.5, 0.6])
loop = plant.Phi - plant.Gamma @ Kc   # the state-feedback loop, proved Schur stable
sc_loop = rigor.prove_schur_stable(loop)
rigorous.append(("ρ(Φ − ΓK_c) < 1", 1 - np.abs(np.linalg.eigvals(loop)).max(), sc_loop))
runs = study.unstable_mode(plant, {"paper F": ex.F_PAPER, "corrected F": F_new}, Q, tau, Kc,
                           rng.uniform(-1.0, 1.0, (25, 1)))
fig = figures.estimation_error_figure(runs)
e_paper = np.linalg.norm(runs["paper F"].e, axis=1)
e_new = np.linalg.norm(runs["corrected F"].e, axis=1)
growth = study.growth_per_step(runs["paper F"].e, window=5)
max_r = max(np.abs(sim.r).max() / max(1.0, np.abs(sim.y).max()) for sim in runs.values())
print(f"paper F: |e| grows by {growth:.3f} per step, |e(24)| = {e_paper[-1]:.2e}; corrected: "
      f"max |e| = {e_new.max():.1f} (bounded, driven by d); max |r|/max|y| = {max_r:.1e}")
assert abs(growth - 2.0) < 0.05 and e_new.max() < 100 and e_paper[-1] > 1e6
assert max_r < 1e-9 and sc_loop.proved

# %% [markdown]
# With the published gain the estimation error doubles every sample (the mode at 2), and because
# the controller acts on $\hat x$, the plant state follows it — while the residual stays exactly
# zero (the wiggle of order $10^{-8}$ at the end is round-off: $y$ and $C\hat x$ are both of order
# $10^{8}$ there). A residual that is blind to a divergent estimate is a real hazard: nothing in the
# fault-detection channel warns that the observer has failed. With the corrected gain the error
# stays bounded — it is driven by the disturbance, which no observer here can reject from the
# state estimate — and the residual is the same.
#
# ### Error dynamics (7) against simulation, and a time-varying delay
#
# Beyond the paper: let $\tau_k \in \{0, 1, 2\}$ vary at random, with one gain $F_\tau$ per delay.
# For the residual (9), $H = QC$ does not depend on $\tau$, so designing every $F_\tau$ with the
# same left eigenvector keeps $He(k+1) = 0\cdot e(k) + (\text{terms that vanish})$ at every step,
# whatever the switching. Each $L_\tau$ has rank one with the common range $[1, 1]^T$, so their
# products contract by the free eigenvalue and the switched error is stable.
#
# `study.switched_delay` runs 40 samples with the random delay, a random disturbance, output noise
# of standard deviation 0.01 and an actuator fault from sample 20, and compares the simulated
# error with a direct iteration of (7). It also takes the largest spectral radius over all
# products of six $L_\tau$ (to the power $1/6$), and the residual of the same run without fault
# and noise. Each $L_\tau$ is, in addition, proved Schur stable in exact arithmetic. That is
# necessary for the switched error to contract but not sufficient in general (switching between
# stable matrices can diverge); here the common left eigenvector and the common range make the
# products contract, which the joint bound measures in floating point. A delay beyond the
# designed range must be refused:

# %%
tv = study.switched_delay(plant, Q, Kc, rng, steps=40, delays=(0, 1, 2))
print(f"simulate vs eq. (7): relative mismatch {tv['mismatch']:.1e}; max over products of six "
      f"L_tau of rho^(1/6) = {tv['rho6']:.3f}; fault-free, noise-free residual after k = 0: "
      f"{tv['max |r| fault-free']:.1e}")
try:
    no.simulate(plant, tv["gains"], Q, np.full(40, 3), np.zeros((40, 1)), tv["d"], tv["f"])
except ValueError as err:
    print("tau_k = 3:", err)
    assert "exceeds the bound" in str(err)
else:
    raise AssertionError("a delay beyond the designed gains was accepted")
L_tau = {t: no.observer_matrix(plant.Phi, plant.C, F_t, t) for t, F_t in tv["gains"].items()}
rigorous += [(f"ρ(L_τ) < 1, τ = {t}", 1 - np.abs(np.linalg.eigvals(M)).max(),
              rigor.prove_schur_stable(M)) for t, M in L_tau.items()]
sc_tau = [v for w, _, v in rigorous if w.startswith("ρ(L_τ)")]
claims.target("decoupling under a time-varying bounded delay", "book's extension (the paper "
              "assumes τ constant)", f"τ_k ∈ {{0, 1, 2}} random: r = 0 to "
              f"{tv['max |r| fault-free']:.0e}, switched error contracts (ρ^(1/6) = "
              f"{tv['rho6']:.2f}), (7) matches the simulation to {tv['mismatch']:.0e}",
              f"met; each of the {len(sc_tau)} L_τ proved Schur stable",
              evidence=tv["mismatch"] < 1e-10 and tv["rho6"] < 0.31
              and len(sc_tau) == 3 and all(v.proved for v in sc_tau)
              and tv["max |r| fault-free"] < 1e-9)

# %% [markdown]
# ## 8. Figures 2 and 3 of the paper, on the alternative
#
# Fig. 2 shows a random disturbance and the fault-free residual; Fig. 3 a sensor fault and an
# actuator fault of amplitude 10 from 4 s and 7 s. The paper's axis labels for Fig. 3 are not
# legible; we plot the residual (9) of the corrected design (the published gain gives the same
# residual, Section 6) and, since one residual cannot tell the faults apart (Section 9), the two
# components it is made of — the response to each fault alone, without disturbance. The residual
# is linear in the inputs, so with the disturbance decoupled the two parts must add up to it.

# %%
resp = study.fault_responses(plant, F_new, Q, tau, Kc, rng.uniform(-1.0, 1.0, (11, 1)),
                             onsets=(4.0, 7.0), amplitude=10.0)
fig = figures.paper_figures_2_3(resp)
assert np.allclose(resp.r_faults, resp.parts.sum(axis=0), atol=1e-8)
grd_zoh = pr.markov_laurent(no.g_rd(pr.printed_plant("ZOH"), ex.F_PAPER, Q, tau))
claim("fault-free residual is zero under a random disturbance", "Fig. 2", "≈ 0",
      f"alternative: max |r| = {np.abs(resp.r_fault_free).max():.0e}; printed plant: G_rd = 0 "
      "with the entry-wise hold (Section 3), G_rd = " + " + ".join(
          f"{v[0, 0]:.4f} z^{k}" for k, v in sorted(grd_zoh.items(), reverse=True))
      + " with the ZOH (B_d = e1, any F)", "holds (not under a ZOH of the printed B_d)",
      evidence=np.abs(resp.r_fault_free).max() < 1e-9 and set(grd_zoh) == {-1, -2}
      and all(abs(r["2nd Markov of G_rd, paper F"]) < 1e-12 for r in ew1))
pulse = resp.parts[0][np.abs(resp.parts[0]) > 1e-8]
claim("sensor and actuator faults (amplitude 10, 4 s, 7 s) show in the residual",
      "Fig. 3 (alternative)", "yes", f"sensor: a pulse of {pulse.min():.1f} lasting "
      f"{pulse.size * plant.T:.0f} s; actuator: settles at {resp.parts[1][-1]:.2f}", "holds",
      evidence=np.isclose(resp.parts[0][4], -10) and pulse.size == 2
      and np.isclose(resp.parts[1][-1], 10 * (1 + mk[1, 1])))

# %% [markdown]
# The sensor fault appears as a two-sample pulse and then vanishes from the residual, the
# actuator fault as a persistent offset. Both are seen; which one occurred cannot be read off a
# single residual once the two overlap.
#
# ## 9. Isolation on the alternative: the inverse (13) and model matching (14)
#
# The filter (13), $P = \Lambda(P_0G_{rf})^{-1}P_0$, makes $PG_{rf} = \Lambda$ diagonal; it needs
# $G_{rf}$ to have full *column* rank (the paper says row rank in one place and column rank in
# another — only column rank makes a diagonal $PG_{rf}$ possible). Here $G_{rf}$ is $1\times 2$:

# %%
G_rf = no.g_rf(plant, F_new, Q, tau)
try:
    mm.exact_inverse(G_rf)
except ValueError as err:
    refusal_alt = str(err)
    print("(13):", err)
else:
    raise AssertionError("(13) accepted a 1 x 2 G_rf")

# %% [markdown]
# The paper then minimises (14), $J = \|\Lambda - P(z)G_{rf}(z)\|_\infty$ with $\Lambda = I$.
# We solve (14) for FIR filters
# $P(z) = \sum_{j=0}^{N}P_jz^{-j}$ as an SDP (discrete bounded-real lemma, cvxpy with Clarabel)
# and check each optimum with a dense frequency sweep of the achieved error
# (`isolation.fir_matching_rows`). Two more checks follow: $J$ for a random FIR filter of order
# 2, and the SDP's $\|G_{rf}\|_\infty$ against a sweep.

# %%
mm_rows = isolation.fir_matching_rows(G_rf, orders=(0, 1, 2, 4))
show_table(mm_rows, fmt={"γ from the SDP": ".6f", "sweep max σ": ".6f", "max |P_j|": ".1e"})
J_random = isolation.matching_error_gain(G_rf, mm.fir_filter(rng.normal(size=(3, 2, 1)),
                                                                plant.T))
norm_sdp, norm_sweep = mm.hinf_norm_sdp(G_rf), no.frequency_gain(G_rf, 4000)[1].max()
print(f"a random FIR P gives J = {J_random:.3f};  ||G_rf||_inf: SDP {norm_sdp:.6f}, "
      f"sweep {norm_sweep:.6f}")
assert all(abs(r["γ from the SDP"] - r["sweep max σ"]) < 1e-5 * max(1, r["sweep max σ"])
           for r in mm_rows)
assert abs(norm_sdp - norm_sweep) < 1e-5 * norm_sweep
orders = ", ".join(str(r["FIR order N"]) for r in mm_rows)
claim("mutual isolation cannot be achieved with a 1 × 2 G_rf", "Sec. 5, Step 4",
      "cannot; P chosen to minimise (14)", "(13) refused for the printed structure and the "
      f"alternative; min J over FIR P = {max(r['γ from the SDP'] for r in mm_rows):.4f} for "
      f"N = {orders} (alternative) and {fir_p['γ from the SDP']:.4f} for N = 2 (printed), "
      f"attained by P ≈ 0 (largest tap {max(r['max |P_j|'] for r in mm_rows):.0e}); a random P: "
      f"J = {J_random:.3f}", "holds",
      evidence=all("full column rank is impossible" in m for m in (s4.refusal, refusal_alt))
      and all(abs(r["γ from the SDP"] - 1) < 1e-5 for r in [*mm_rows, fir_p])
      and J_random >= 1 - 1e-9)

# %% [markdown]
# The optimum of (14) is exactly 1 and is attained by $P = 0$. It cannot be lower for *any* $P$:
# at each frequency the $1\times 2$ matrix $G_{rf}$ has a null vector $v$, and
# $(I - PG_{rf})v = v$. With one residual and two faults, the model-matching route returns the
# trivial filter; a two-component residual made by filtering one scalar residual cannot isolate.
# This is what the paper says too; its printed $P$ (Section 4) reaches the same bound with the
# printed $G_{rf}$, and its residual is no more informative than $P = 0$.
# Isolation needs more residuals than the example has outputs spare after decoupling (Step 1
# leaves only one admissible $Q$). `model_matching.exact_inverse` handles the full-column-rank
# case (tested in the library's tests).
#
# ## 10. Detection under measurement noise (pipeline)
#
# The paper's simulations have no measurement noise. `pipelines/ncs_detection.py` adds Gaussian
# noise on both outputs (σ = 0.02 and 0.1) to the random disturbance, injects a step fault of
# amplitude 1 at sample 30, and sweeps the threshold $J$ of the test $|r(k)| > J$ over 20 000
# runs per case. "Not decoupled" uses the same $Q$ (so Step 1 holds) with a gain from plain pole
# placement at $\{0.3, 0.35\}$ — the disturbance then leaks in through the dynamics. The runs
# go through the book's campaign runner (`ftcbook.book.campaign`: chunks of 5 000 runs on Dask
# workers, each chunk seeded from the campaign seed and its index, counts summed in run order).
# The three panels show, against the threshold, the false alarms per healthy sample, the
# probability of detecting the fault within the 30 samples after it, and the mean delay of the
# actuator fault's detection (solid lines: decoupled; dashed: not decoupled).

# %%
det = read_json("data/ncs/detection.json", "pipelines")
fig = figures.detection_figure(det)

# %% [markdown]
# One number summarises each case: the smallest threshold at which no run raised a false alarm
# (`detection.quiet_threshold`), with the detection probability and mean delay the test still
# achieves there.

# %%
show_table(detection.quiet_rows(det), fmt={"smallest J with no false alarm": ".3f",
                                           "detection prob.": ".4f", "mean delay": ".2f"})
cases, J = detection.cases(det), np.array(det["thresholds"])
quiet = {(s, obs): detection.quiet_threshold(cases[(s, "actuator", obs)], J)
         for s in (0.02, 0.1) for obs in ("decoupled", "not_decoupled")}
assert detection.batch_check_error(det) <= 1e-9
claims.target("decoupling improves detection under noise", "book's detection study (margin 3×)",
              "no-false-alarm threshold " + ", ".join(
                  f"σ={s}: {quiet[s, 'decoupled'][0]:.2f} vs "
                  f"{quiet[s, 'not_decoupled'][0]:.2f}" for s in (0.02, 0.1)), "met (pipeline)",
              evidence=all(quiet[s, "not_decoupled"][0] > 3 * quiet[s, "decoupled"][0]
                           and quiet[s, "decoupled"][1] == 1.0 for s in (0.02, 0.1)))

# %% [markdown]
# With decoupling, only noise reaches the fault-free residual, and a threshold a few noise
# standard deviations wide removes false alarms while every actuator fault is found within two
# to three samples on average (one of them the network delay). Without decoupling, the
# disturbance sets the threshold — 3 to 13 times larger here — and the actuator fault of
# amplitude 1 is then found late (about ten samples) or missed. The sensor fault is the weak
# case: it lives in the residual for two samples only, so with σ = 0.1 the decoupled residual
# misses a third of them, and the late "detections" the non-decoupled residual reports after a
# sensor fault are disturbance excursions that happen to come after the onset, not the fault.
#
# ## Claims checked
#
# The paper's claims, then (apart) the book's own targets: the corrected design, the time-varying
# delay and the detection study.

# %%
claims.expect(19, 4)
claims.show()

# %% [markdown]
# The stability statements above rest on exact verdicts. The table lists, for every observer
# and loop the chapter designs or checks, the floating-point distance $1 - \rho$ of its
# spectrum from the unit circle, the exact verdict, the proved lower bound of $1 - \rho$ (the
# margin; negative when the claim is refuted) and the seconds the proof took. The published
# gain is the only one refuted; the gain python-control places is stable too, its fault being
# the eigenvector, not the spectrum. The switched products of Section 7 are not in the table:
# their bound $\rho^{1/6}$ is a floating-point maximum over products, not a proved one.

# %%
rig_rows = [{"claim": what, "float 1 − ρ": float(val), "rigorous verdict": v.row()["verdict"],
             "proved margin": v.row()["lower"], "seconds": v.row()["seconds"]}
            for what, val, v in rigorous]
show_table(rig_rows, fmt={"float 1 − ρ": ".4g", "proved margin": ".4g", "seconds": ".1e"})
assert [w for w, _, v in rigorous if not v.proved] == ["ρ(L) < 1, published F"]
assert all(v.status != "undecided" for _, _, v in rigorous)
print(f"{len(rigorous)} rigorous checks, {sum(v.seconds for *_, v in rigorous):.3f} s in all")

# %% [markdown]
# ## What this chapter adds to the source
#
# - The example run on its printed structure under both readings of the sampling: the printed
#   $\Gamma_f$ and the entry 1.7183 come from an entry-wise exponential; with a correct hold the
#   printed unit $B_d$ admits no decoupled residual for any gain (an $F$-independent Markov
#   parameter of $G_{rd}$).
# - The printed $G_{rf}$, $P$ and $r(z)$ compared term by term: $G_{rf}$ lacks the direct term
#   $QD$, the printed $\Gamma_f$ never reaches the residual (so fault 1 is seen only through
#   $D$), the printed $P$ attains the bound $J = 1$ only for the printed $G_{rf}$ and only two
#   steps ahead, and its residual carries one signal, $f_1 - f_2$, in both components.
# - The published observer shown to have an unstable mode at 2, aligned with the disturbance: the
#   estimate diverges while the residual stays decoupled.
# - A corrected alternative: an exactly sampled plant on which the paper's steps work, and a gain
#   with all free eigenvalues inside the unit circle and the same residual.
# - The stability of every observer and loop decided in exact arithmetic (Schur–Cohn on the
#   exact characteristic polynomial): the published gain refuted, the corrected gain, the
#   per-delay gains and the state-feedback loop proved, with their margins.
# - Step 1 and Step 2 of the algorithm as a null-space computation and a reduced pole placement,
#   for any system, with clear errors when Lemma 2 cannot be met; two gaps in Lemma 2 as printed
#   (the summed condition for $\tau \ge 2$, and case 2) shown with counterexamples.
# - A time-varying bounded delay with one gain per delay, decoupling kept under switching.
# - The isolation step settled: (13) inapplicable, the optimum of (14) is $J = 1$, attained by
#   the trivial $P = 0$, for any filter.
# - A noisy detection study: false alarms and detection delay against the threshold, with and
#   without decoupling.
