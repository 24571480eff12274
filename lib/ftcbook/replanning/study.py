"""The checks and tables of the re-planning chapter, computed from the library and the pipeline.

Inner-loop checks (eqs 5.12–5.22), the costate and stationarity checks (5.35–5.39), the outcome
of a re-planned run, and the rows of the comparison and sensitivity tables, which read the
``replanning_study`` pipeline's results (``replanning.json``, ``timing.json``) passed as dicts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from ftcbook.book.checks import finite, positive
from ftcbook.control.signed_power import signed_power
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.holonomic_robot import (
    RIM_SPEED_LIMIT,
    HolonomicRobot,
    Trajectory,
    simulate,
)
from ftcbook.replanning.problem import R_STAR, ReplanningProblem


def parameter_rows(tsm: DiscreteTSM, robot: HolonomicRobot) -> list[list[str]]:
    """Rows ``(quantity, value, where from)`` of the case study's parameters (Sec. 5.3)."""
    return [
        ["sampling time h, samples", f"{robot.h} s, {robot.n_samples}", "Sec. 5.3"],
        ["manifold β, γ = q/p", f"{tsm.beta}, {tsm.q}/{tsm.p}", "eq. (5.46)"],
        ["reaching α1, n1/m1", f"{tsm.alpha1}, {tsm.n1}/{tsm.m1}", "ours (not given)"],
        ["reaching α2, n2/m2", f"{tsm.alpha2}, {tsm.n2}/{tsm.m2}", "ours (not given)"],
        ["velocity-loop time constant T_v", f"{robot.velocity_time_constant} s", "assumed"],
        ["outer period", "10 inner samples (0.3 s)", "Sec. 5.3 (one tenth of the rate)"],
        ["set-point r*, start", f"{R_STAR} m, at rest at the origin", "figs 5.4–5.5"],
        ["rim speed at rated motor speed", f"{RIM_SPEED_LIMIT:.3f} m/s",
         "Table 5.1, 16:1 gear and 40 mm wheel assumed"],
    ]


def reaching_law_gap(robot: HolonomicRobot, tsm: DiscreteTSM) -> float:
    """Largest ``|s_{k+1} - s_k + α1 sig(s)^a + α2 sig(s)^b|`` (eq. 5.22) on the exact robot.

    The set-point moves (a sinusoid in x, a ramp in y), so the feed-forward Δ²r*/h² of (5.17)
    is exercised; no disturbance.
    """
    n, h = robot.n_samples, robot.h
    t = np.arange(n + 2) * h
    r = np.column_stack([1 + 0.3 * np.sin(0.8 * t), 0.6 + 0.05 * t])
    x0 = np.stack([np.zeros(2), (r[1] - r[0]) / h])
    run = simulate(robot, tsm, r, r[: n + 1], x0)
    return float(np.abs(run.s[1:] - run.s[:-1] + tsm.reaching(run.s[:-1])).max())


def start_on_manifold(robot: HolonomicRobot, tsm: DiscreteTSM) -> Trajectory:
    """The undisturbed robot started on the manifold s = 0 with e1 = -R_STAR, set-point R_STAR."""
    n, e1 = robot.n_samples, -np.asarray(R_STAR)
    x0 = np.stack([np.asarray(R_STAR) + e1, -tsm.beta * signed_power(e1, tsm.gamma)])
    return simulate(robot, tsm, np.tile(R_STAR, (n + 2, 1)), np.tile(R_STAR, (n + 1, 1)), x0)


def reaching_growth(tsm: DiscreteTSM, s0: float, steps: int = 4) -> list[float]:
    """``|s_k|``, k = 0..steps, under the reaching law (5.22) alone from ``s_0 = s0``."""
    s = np.array([float(s0)])
    out = [abs(float(s[0]))]
    for _ in range(steps):
        s = s - tsm.reaching(s)
        out.append(abs(float(s[0])))
    return out


def ode_hit_time(gamma: float, tol: float, e0: float = 1.0, beta: float = 2.0,
                 t_max: float = 200.0) -> float:
    """Time for ė1 = -β sig(e1)^γ (eq. 5.12) to bring |e1| from e0 to tol, by ``solve_ivp``.

    Returns ``inf`` if the level is not reached within ``t_max`` seconds.
    """
    def event(t: float, y: NDArray) -> float:
        return abs(y[0]) - tol
    event.terminal = True
    sol = solve_ivp(lambda t, y: -beta * signed_power(y, gamma), (0, t_max), [e0], events=event,
                    rtol=1e-11, atol=1e-15)
    return float(sol.t_events[0][0]) if len(sol.t_events[0]) else np.inf


def ode_solution(gamma: float, t: ArrayLike, e0: float = 1.0,
                 beta: float = 2.0) -> NDArray[np.float64]:
    """|e1(t)| of eq. (5.12) at the times ``t`` (increasing from 0), by ``solve_ivp``."""
    t = np.asarray(t, dtype=float)
    sol = solve_ivp(lambda _, y: -beta * signed_power(y, gamma), (0, t[-1]), [e0], t_eval=t,
                    rtol=1e-10, atol=1e-14)
    return np.abs(sol.y[0])


def manifold_error(t: float, gamma: float, e0: float = 1.0, beta: float = 2.0) -> float:
    """Closed-form |e1(t)| of eq. (5.12) for γ > 1: ``(e0^(1-γ) + β(γ-1)t)^(-1/(γ-1))``."""
    if not gamma > 1:
        raise ValueError(f"the closed form here needs gamma > 1; got {gamma!r}")
    return float((abs(e0) ** (1 - gamma) + beta * (gamma - 1) * t) ** (-1 / (gamma - 1)))


def without_replanning(robot: HolonomicRobot, tsm: DiscreteTSM,
                       problem: ReplanningProblem) -> Trajectory:
    """The disturbed robot under the inner loop alone, set-point R_STAR held (figs 5.4–5.7)."""
    r = np.tile(R_STAR, (robot.n_samples + 2, 1))
    return simulate(robot, tsm, r, r[: robot.n_samples + 1], np.zeros((2, 2)), problem.d1,
                    problem.d2)


def costate_gradient_gap(problem: ReplanningProblem, dr: ArrayLike,
                         picks: Sequence[tuple[int, int]], eps: float = 1e-6) -> float:
    """Largest gap between the costate gradient and central differences at ``picks``, relative
    to the largest finite-difference entry."""
    dr = np.asarray(dr, dtype=float)
    grad = problem.gradient(dr)
    fd = []
    for z, i in picks:
        step = np.zeros_like(dr)
        step[z, i] = eps
        fd.append((problem.cost(dr + step) - problem.cost(dr - step)) / (2 * eps))
    gap = max(abs(grad[p] - f) for p, f in zip(picks, fd, strict=True))
    return float(gap / max(map(abs, fd)))


def printed_stationarity(problem: ReplanningProblem,
                         tau: float = 0.05) -> tuple[float, NDArray[np.float64]]:
    """At Δr = 0: the correlation of the printed ∂H_ζ/∂Δr_ζ (5.36) with the exact ∂J/∂Δr, and
    the first offset the printed update (5.37) asks for, ``-ε1_0 + λ2_1/(2h)``."""
    zero = np.zeros((problem.n_slow, problem.axes))
    ro = problem.rollout(zero)
    _, lam2, _, _ = problem.costates(ro, tau=tau)
    printed = problem.thesis_stationarity(ro, lam2)
    corr = np.corrcoef(printed.ravel(), problem.gradient(zero).ravel())[0, 1]
    return float(corr), -ro.eps1[0] + lam2[1] / (2 * problem.tsm.h)


def rearrangement_residuals(tsm: DiscreteTSM, e1: ArrayLike, e2: ArrayLike, lam1_next: ArrayLike,
                            lam2_next: ArrayLike) -> tuple[float, float]:
    """Residuals of the rearrangement (5.38) with A as printed in (5.39), ``1/h - P``, and with
    ``A = 1/h + P``, on sample points.

    Substituting (5.36), ``2ε1 + 2Δr = λ2_{ζ+1}/h``, into (5.35) gives
    ``λ1_ζ = λ1_{ζ+1} + (P + 1/h) λ2_{ζ+1}``; solving for λ1_{ζ+1} needs A = 1/h + P.
    """
    e1, l1n, l2n = (np.asarray(v, dtype=float) for v in (e1, lam1_next, lam2_next))
    P, _ = tsm.jacobian(e1, e2)
    h = tsm.h
    lam1 = 2 * e1 + l1n + P * l2n          # (5.35) with 2ε1 + 2Δr = 2e1
    lam1 = lam1 - 2 * e1 + l2n / h          # ... and 2ε1 + 2Δr = λ2_{ζ+1}/h from (5.36)
    printed = np.abs(l1n - (lam1 - (1 / h - P) * l2n)).max()
    fixed = np.abs(l1n - (lam1 - (1 / h + P) * l2n)).max()
    return float(printed), float(fixed)


def first_fixed_steps(problem: ReplanningProblem, tau: float = 0.05) -> dict[str, float]:
    """Largest offset change of the first fixed gradient step from Δr = 0, ``0.5 |∂J/∂Δr| /
    period``, with the exact costates and with the guard μ (5.34) of width ``tau``."""
    zero = np.zeros((problem.n_slow, problem.axes))
    return {lab: float(0.5 * np.abs(problem.gradient(zero, t)).max() / problem.period)
            for lab, t in (("unguarded", None), ("guarded", tau))}


def settle(e1: ArrayLike, level: float = 0.1) -> NDArray[np.int64]:
    """First sample after which |e1| stays below ``level``, per axis (0 if always below)."""
    out = []
    for col in np.abs(np.asarray(e1, dtype=float)).T:
        above = np.nonzero(col > level)[0]
        out.append(int(above[-1] + 1) if len(above) else 0)
    return np.array(out)


def tail_mean(e1: ArrayLike, samples: int = 34) -> NDArray[np.float64]:
    """Mean |e1| per axis over the last ``samples`` samples (34 × 0.03 s ≈ the last second)."""
    return np.abs(np.asarray(e1, dtype=float)[-samples:]).mean(axis=0)


def _pair(v: ArrayLike, fmt: str) -> str:
    return ", ".join(format(x, fmt) for x in np.ravel(v).tolist())


def outcome_rows(e1: Mapping[str, ArrayLike], cost: Mapping[str, float],
                 level: float = 0.1) -> dict[str, dict[str, str | float]]:
    """Per run (named): largest e1 (the overshoot), the settling sample of |e1| < ``level``, the
    mean |e1| over the last second, per axis (x, y), and J."""
    return {name: {"largest e1, x, y (m)": _pair(np.max(e, axis=0), ".3f"),
                   f"samples to |e1| < {level:g} m, x, y": _pair(settle(e, level), "d"),
                   "mean |e1| last second, x, y (m)": _pair(tail_mean(e), ".4f"),
                   "J (m²)": cost[name]}
            for name, e in ((k, np.asarray(v)) for k, v in e1.items())}


def comparison_rows(main: Mapping[str, Any], timing: Mapping[str, Any],
                    peak_speed: Mapping[str, float]) -> list[dict[str, str]]:
    """Rows of the methods' comparison on the main case: J, gap to IPOPT, peak speed and time
    per outer step. ``peak_speed`` holds the largest |velocity| of the runs ``none``,
    ``optimal`` and ``online``; ``main`` and ``timing`` are the pipeline's main case."""
    t = timing["seconds_per_outer_step"]["main"]
    j_nlp, lim, rc = main["nlp"]["cost"], main["nlp_speed_limited"], main["receding_compiled"]

    def row(method: str, j: str, gap: str, peak: str, step: str) -> dict[str, str]:
        return {"method": method, "J (m²)": j, "vs IPOPT optimum": gap,
                "peak speed (m/s)": peak, "time per outer step": step}

    return [
        row("no re-planning", f"{main['none']['cost']:.4f}",
            f"{100 * (main['none']['cost'] / j_nlp - 1):+.0f} %", f"{peak_speed['none']:.2f}",
            "—"),
        row("printed update (5.37), swept", "diverges", "—", "—", "—"),
        row("Hamiltonian sweep, complete stationarity (quasi-Newton)",
            f"{main['sweep']['cost']:.4f}", f"{main['sweep']['gap_to_nlp_percent']:+.1e} %",
            f"{peak_speed['optimal']:.2f}", f"{1e3 * t['sweep']:.0f} ms (amortised)"),
        row("Hamiltonian loop, receding horizon (online), numpy",
            f"{main['receding']['cost']:.4f}", f"{main['receding']['gap_to_nlp_percent']:+.2f} %",
            f"{peak_speed['online']:.2f}", f"{1e3 * t['receding']:.1f} ms median, "
            f"{1e3 * t['receding_max']:.0f} ms max"),
        row("same, window J and gradient compiled by CasADi", f"{rc['cost']:.4f}",
            f"{rc['gap_to_nlp_percent']:+.2f} %", f"{peak_speed['online']:.2f}",
            f"**{1e3 * t['receding_compiled']:.2f} ms** median, "
            f"{1e3 * t['receding_compiled_max']:.1f} ms max"),
        row("IPOPT optimum (CasADi NLP)", f"{j_nlp:.4f}", "0", f"{peak_speed['optimal']:.2f}",
            f"{1e3 * t['nlp']:.0f} ms (amortised)"),
        row(f"IPOPT optimum with speed ≤ {lim['speed_limit']:.3f} m/s", f"{lim['cost']:.4f}",
            f"{100 * (lim['cost'] / j_nlp - 1):+.0f} %", f"≤ {lim['speed_limit']:.2f}",
            f"{1e3 * t['nlp_speed_limited']:.0f} ms (amortised)"),
    ]


def sensitivity_cases(results: Mapping[str, Any], by: str) -> dict[float, str]:
    """The pipeline's case name for each disturbance size (``by="sizes"``) or outer period
    (``by="periods"``); the nominal value (size 1, period 10) is the main case."""
    if by == "sizes":
        return {s: "main" if s == 1.0 else f"size_{s:g}" for s in results["sizes"]}
    if by == "periods":
        return {p: "main" if p == 10 else f"period_{p}" for p in results["periods"]}
    raise ValueError(f"by must be 'sizes' or 'periods'; got {by!r}")


def sensitivity_rows(results: Mapping[str, Any], timing: Mapping[str, Any],
                     by: str) -> dict[str, dict[str, str]]:
    """One row per size or period: J of each method, the online gap and the times per step."""
    rows = {}
    for value, case in sensitivity_cases(results, by).items():
        c, t = results["cases"][case], timing["seconds_per_outer_step"][case]
        rows[f"{value:g}"] = {
            "J none": f"{c['none']['cost']:.3f}", "J sweep": f"{c['sweep']['cost']:.3f}",
            "J online": f"{c['receding']['cost']:.3f}", "J IPOPT": f"{c['nlp']['cost']:.3f}",
            "online vs IPOPT": f"{c['receding']['gap_to_nlp_percent']:.2f} %",
            "online step (compiled)": f"{1e3 * t['receding_compiled']:.2f} ms",
            "IPOPT / step": f"{1e3 * t['nlp']:.0f} ms"}
    return rows


def equilibrium_ranks(a: float, b: float, h: float) -> dict[str, int]:
    """Ranks behind the equilibrium step of Theorem 5.2.1's proof (eqs 5.38, 5.41, 5.42, 5.44).

    Each costate relation is written ``M_next λ_{ζ+1} = M_now λ_ζ``; at an equilibrium
    (λ_ζ = λ_{ζ+1}, eq. 5.41) it becomes ``(M_next − M_now) λ = 0``. For (5.38),
    ``λ1' = λ1 − Aλ2'``, ``λ2' = λ2 − hλ1' + Bλ2'``; for (5.44), ``λ1' = λ1``, ``λ2 = hλ1'``;
    (5.42) is ``Aλ2 = 0``, ``−hλ1 + Bλ2 = 0``. Equal ranks of a system alone and stacked with
    (5.42) mean the two state the same conditions.
    """
    a, b, h = finite(a, "A"), finite(b, "B"), positive(h, "h")
    eq542 = np.array([[0.0, a], [-h, b]])
    eq538 = np.array([[1.0, a], [h, 1 - b]]) - np.eye(2)
    eq544 = np.array([[1.0, 0.0], [h, 0.0]]) - np.eye(2)
    rank = np.linalg.matrix_rank
    return {"5.42": int(rank(eq542)), "5.38": int(rank(eq538)),
            "5.38 with 5.42": int(rank(np.vstack([eq538, eq542]))),
            "5.44": int(rank(eq544)), "5.44 with 5.42": int(rank(np.vstack([eq544, eq542])))}


def proof_coefficients(problem: ReplanningProblem) -> tuple[float, float, float]:
    """``(A, B, h)`` of eqs (5.39)–(5.40) at the first sample of the x axis without re-planning,
    with A's sign corrected (``A = 1/h + P``, ``B = Q``; see :func:`rearrangement_residuals`)."""
    ro = problem.rollout(np.zeros((problem.n_slow, problem.axes)))
    P, Q = problem.tsm.jacobian(ro.eps1[0, 0], ro.eps2[0, 0])
    h = problem.tsm.h
    return float(1 / h + P), float(Q), h
