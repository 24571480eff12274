"""The book's shared notation: each symbol in its chapter's own notation, checked against the
chapters' text.

The sources keep their own symbols, so one letter can mean different things in different
chapters; the introduction shows this table. Each row names a *key*, the symbol as the chapters
write it; :func:`notation_rows` reports a row whose chapter no longer contains its key, so the
table cannot outlive the chapters' notation.
"""

from __future__ import annotations

from collections.abc import Sequence

# (symbol, meaning, chapter stems, the text each of those chapters must contain)
NOTATION: list[tuple[str, str, list[str], str]] = [
    (r"$x_{k+1} = Ax_k + Bu_k + Ew_k$, $y^i_k = C^ix_k + \eta^i_k$",
     r"plant at the fast rate, disturbance $w_k \in W$; output of sensor $i$ with noise "
     r"$\eta^i_k \in V^i$ (1); a lost sensor outputs noise $\eta^{i,F}_k \in V^{i,F}$ only",
     ["01_fdi"], r"\eta^i_k"),
    (r"$\bar x_k, \bar u_k$; $z = x - \bar x$",
     "reference obeying the nominal dynamics (2); tracking error", ["01_fdi", "02_governor"],
     r"\bar x"),
    (r"$\hat x^i, \tilde x^i = x - \hat x^i, L^i$",
     "observer of sensor $i$, its estimation error and gain (4)–(5)", ["01_fdi"], r"\tilde x^i"),
    (r"$\tau$", "delay of the feedback and length of the residual window, in fast samples "
     r"($\tau = 2$)", ["01_fdi", "02_governor"], r"\tau"),
    (r"$\Theta^\tau_{C^i,A}$, $\Phi^\tau_{C^i,A,B}$",
     r"stacked matrix $[C^iA; \dots; C^iA^\tau]$ and block lower-triangular Toeplitz matrix "
     r"of the blocks $C^iA^jB$: they map a state and an input window to $\tau$ outputs",
     ["01_fdi", "02_governor"], r"\Theta^\tau_{C^i,A}"),
    (r"$\oplus$, $P^{[\tau]}$", r"Minkowski sum; $\tau$-fold Cartesian product", ["01_fdi"],
     r"\oplus"),
    (r"$\tilde S^i$", "robust positively invariant (RPI) set bounding the estimation error of "
     "sensor $i$", ["01_fdi"], r"\tilde S^i"),
    (r"$S^\tau_z$, $S^{\tau,*}_z$", "RPI set of the lifted tracking error, and the bound on "
     "each of its delayed blocks (13)", ["01_fdi"], r"S^{\tau,*}_z"),
    ("$r^i_k$", r"residual of sensor $i$: its last $\tau$ outputs minus what the reference "
     "predicts (9)", ["01_fdi"], "r^i_k"),
    ("$R^{i,H}$, $R^{i,F}_k$", "healthy residual set (time invariant) and faulty one (moves "
     "with the reference), (14)–(15)", ["01_fdi", "02_governor"], "R^{i,H}"),
    (r"$-V^{i,F,[\tau]} \oplus R^{i,H}$", "the FDI *obstacle* of sensor $i$: the reference "
     "prediction must stay out of it (17)", ["01_fdi", "02_governor"], r"V^{i,F,[\tau]}"),
    ("$N$", "fast samples per slow sample: the governor runs every $N$ fast samples and "
     "holds its input in between (19)", ["02_governor"], r"N = \tau"),
    (r"$\breve x_\ell, \breve u_\ell$; $\ell$; $N_p$",
     "state and input of the slow model (18); slow index; the governor's horizon",
     ["02_governor"], r"\breve x"),
    (r"$\xi^i_\ell = \breve\Theta^i\breve x_\ell + \breve\Phi^i\breve u_\ell$",
     "the governor's plan mapped into sensor $i$'s residual space (20)–(21)", ["02_governor"],
     r"\xi^i_\ell"),
    (r"$\{\zeta : H\zeta \le h\}$", "an obstacle as a polytope; $h > 0$, so it contains "
     "the origin", ["02_governor"], r"H\zeta \le h"),
    (r"$\lambda^*$", "value of the inner LP (25): the smallest scaling of the obstacle that "
     r"touches a segment; the segment misses the obstacle when $\lambda^* > 1$ (26)",
     ["02_governor"], r"\lambda^*"),
    (r"$\mu_j g_j = 0$; $\sigma$", "complementarity of the KKT system (27); Scholtes' "
     r"relaxation $\mu_j g_j \le \sigma$", ["02_governor"], r"\mu_j g_j \le \sigma"),
    (r"$T$; $\Phi = e^{AT}$; $\Gamma, \Gamma_d, \Gamma_f$", "sampling period; sampled "
     "state matrix and input, disturbance and fault matrices (2)–(3)", ["03_ncs_observer"],
     r"\Gamma_d"),
    (r"$\tau_k$; $w(k) = y(k-\tau_k)$", "network delay in whole sampling periods; the late "
     "output the observer receives", ["03_ncs_observer"], r"w(k) = y(k-\tau_k)"),
    (r"$F_\tau$; $L_\tau = \Phi - F_\tau C\Phi^{-\tau}$", "gain and error dynamics of "
     "the delay-compensated observer (6)–(7)", ["03_ncs_observer"],
     r"L_\tau = \Phi - F_\tau C\Phi^{-\tau}"),
    ("$Q$; $H = QC$", r"residual weight, $r(k) = Q(w(k) - \hat w(k))$ (9); Lemma 2 is "
     "written in $H$", ["03_ncs_observer"], "H = QC"),
    ("$G_{rd}(z)$, $G_{rf}(z)$", "transfer functions from the disturbance and from the "
     r"faults to the residual (10); decoupling asks $G_{rd} \equiv 0$, $G_{rf} \ne 0$",
     ["03_ncs_observer"], "G_{rd}"),
    (r"$P(z)$, $\Lambda(z)$", "isolation filter and its diagonal target; (14) minimises "
     r"$J = \lVert \Lambda - PG_{rf} \rVert_\infty$", ["03_ncs_observer"], r"\Lambda"),
    (r"$\theta$; $\tau = M(\theta)\ddot\theta + V(\theta,\dot\theta) + G(\theta)$",
     "joint angles and torques; mass matrix, velocity and gravity terms (3.17, 3.26)",
     ["04_manipulator"], r"M(\theta)"),
    ("$l_1, l_2, l_3$", "link lengths (proportions of the ABB IRB 120; world $y$ is "
     "vertical)", ["04_manipulator"], "l_1"),
    (r"$\Theta$, $\hat\Theta$", "the *fault matrix* multiplying the input (healthy: "
     r"$\Theta = I$) and its estimate; the fault-tolerant law is $u = \hat\Theta^{-1}u^*$",
     ["05_fault_matrix_ftc"], r"\hat\Theta"),
    (r"$s = e_1 + \alpha_1 e_1^{\gamma_1} + \alpha_2 e_2^{\gamma_2}$",
     r"fixed-time terminal sliding variable (4.5); $\gamma_1 > 2$, $1 < \gamma_2 < 2$ "
     "ratios of odd integers, powers taken sign-keeping", ["05_fault_matrix_ftc"],
     r"\alpha_2 e_2^{\gamma_2}"),
    (r"$\beta_1, \beta_2, \xi_1, \xi_2$", "reaching gains and exponents (4.8), "
     r"$0 < \xi_1 < 1 < \xi_2$", ["05_fault_matrix_ftc"], r"\xi_1"),
    (r"$\mu$, $\tau$", "guard factor that removes the reaching law's singularity, and its "
     "threshold (4.9); chapter 6 uses the same device (5.34)",
     ["05_fault_matrix_ftc", "06_setpoint_replanning"], r"\mu"),
    (r"$\zeta$, $A_o$, $\Delta_d = D\zeta$", "exosystem state and matrix, and the "
     r"disturbance they generate (4.2); $\hat\zeta$, $\hat\Delta_d$ their estimates",
     ["05_fault_matrix_ftc"], "A_o"),
    ("$P$, $L$", r"Lyapunov matrix of Assumption 1 ($PE = C^\top$) and gain of the "
     "fault-matrix observer (4.16); the condition (4.22) on them is an SDP",
     ["05_fault_matrix_ftc"], r"PE = C^\top"),
    (r"$h$; $k$; $\zeta$", "inner (fast) sampling period, 0.03 s, and its index; outer "
     "(slow) index, one outer period being ten inner samples", ["06_setpoint_replanning"],
     "0.03 s"),
    (r"$r^*$; $\Delta r_\zeta$; $r = r^* + \Delta r$", "the user's set-point; the offset "
     r"the outer loop holds over period $\zeta$ (5.25); the set-point the inner loop tracks",
     ["06_setpoint_replanning"], r"\Delta r_\zeta"),
    (r"$e_1, e_2$; $\varepsilon_1, \varepsilon_2$", "errors against $r^*$ (5.2)–(5.5) and "
     "against $r$ (5.26)", ["06_setpoint_replanning"], r"\varepsilon_1"),
    (r"$s = e_2 + \beta\,\mathrm{sig}(e_1)^{q/p}$",
     r"discrete sliding variable (5.8), $\gamma = q/p$; "
     r"$\mathrm{sig}(x)^c = \mathrm{sign}(x)\lvert x\rvert^c$", ["06_setpoint_replanning"],
     r"\mathrm{sig}(e_1)^{q/p}"),
    (r"$\lambda_1, \lambda_2$; $J$", "costates of the backward recursion (5.35); the cost on "
     "the original error (5.30)", ["06_setpoint_replanning"], r"\lambda_{1,k}"),
    (r"$\dot y = F(y, x)$; $y_d$", "plant (4.1) and its desired trajectory",
     ["07_feedback_error_learning"], r"\dot y = F(y, x)"),
    ("$x = x_a + x_q$", r"plant input: the trainable feed-forward $x_a = A(y_d, \dot y_d; w)$ "
     "plus the fixed feedback $x_q = Q(y_d, y)$, which is also the training error",
     ["07_feedback_error_learning"], "x_a = A(y_d"),
    (r"$w$, $\alpha$, $\beta$", "CMAC weights; learning rate of (4.7); output-limiting rate",
     ["07_feedback_error_learning"], r"\beta"),
    ("$n_a$; $k_p, k_v$", "number of CMAC tilings (a tile spans $n_a$ levels); PD gains of "
     "(4.9)", ["07_feedback_error_learning"], "n_a"),
]


def notation_rows(chapters: Sequence) -> tuple[list[dict[str, str]], list[str]]:
    """Rows ``symbol, meaning, chapter`` (links to the chapters' pages) and the problems found:
    a row naming a chapter that does not exist, or whose chapter lacks the row's key."""
    text = {c.stem: c.path.read_text() for c in chapters}
    number = {c.stem: c.number for c in chapters}
    problems = [f"{stem}: no chapter for the row {sym}" for sym, _, stems, _ in NOTATION
                for stem in stems if stem not in text]
    problems += [f"{stem} no longer contains {key!r} (row {sym})"
                 for sym, _, stems, key in NOTATION
                 for stem in stems if stem in text and key not in text[stem]]
    rows = [{"symbol": sym, "meaning": meaning,
             "chapter": ", ".join(f"[{number[s]}]({s}.html)" for s in stems if s in number)}
            for sym, meaning, stems, _ in NOTATION]
    return rows, problems
