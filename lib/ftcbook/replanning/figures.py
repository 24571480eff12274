"""Figures of the re-planning chapter: convergence on the manifold, the thesis's figs 5.4–5.12
reproduced on the simulated robot, and the sweeps' convergence.

Each function draws from results computed elsewhere (the library, :mod:`ftcbook.replanning.study`
and the ``replanning_study`` pipeline's JSON) and returns the matplotlib Figure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from ftcbook.replanning.holonomic_robot import Trajectory
from ftcbook.replanning.problem import Rollout
from ftcbook.replanning.study import ode_solution

_SAMPLES = "samples (0.03 s/sample)"


def convergence_on_manifold(on: Trajectory, h: float, gammas: Sequence[float],
                            t_printed: float, t_exact: float) -> Figure:
    """|e1| on the manifold: the ODE (5.12) for each γ, the robot's discrete loop started on the
    manifold (x axis), the printed time (5.14) for ``gammas[0]`` and the exact finite time for
    ``gammas[1]``."""
    ratio = Fraction(gammas[0]).limit_denominator(99)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    tt = np.linspace(0, 12, 600)
    for gamma, style in zip(gammas, ("-", "--"), strict=True):
        ax.semilogy(tt, np.maximum(ode_solution(gamma, tt), 1e-16), style,
                    label=f"ODE (5.12), γ = {gamma:.3f}")
    ax.semilogy(np.arange(len(on.e1)) * h, np.abs(on.e1[:, 0]), ":",
                label=f"robot x axis on the manifold (γ = {ratio}, discrete)")
    ax.axvline(t_printed, color="k", lw=0.8)
    ax.text(t_printed + 0.1, 1e-9, f"(5.14) as printed, γ = {ratio}", fontsize=8)
    ax.axvline(t_exact, color="C1", lw=0.8)
    ax.set(xlabel="time (s)", ylabel="|e1|", ylim=(1e-12, 2),
           title="Convergence on the manifold: finite time only for γ < 1")
    ax.legend(fontsize=8)
    return fig


def figures_5_4_to_5_7(base: Trajectory) -> Figure:
    """Position errors (figs 5.4, 5.5) and velocities (5.6, 5.7) without re-planning: every
    sample, and the samples the outer loop sees (one in ten)."""
    k = np.arange(len(base.e1))
    fig, axes = plt.subplots(2, 2, figsize=(12, 6.5), sharex=True)
    for i, name in enumerate("xy"):
        for row, (y, lab) in enumerate(((base.e1[:, i], f"position error e{name} (m)"),
                                        (base.x2[:, i], f"velocity v{name} (m/s)"))):
            ax = axes[row, i]
            ax.plot(k, y, label="every sample")
            ax.plot(k[::10], y[::10], "o", ms=3, label="outer-loop samples")
            ax.set_ylabel(lab)
            ax.set_title(f"Fig. 5.{4 + i + 2 * row} of the thesis, reproduced (simulated robot)",
                         fontsize=9)
            ax.legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel(_SAMPLES)
    fig.tight_layout()
    return fig


def sweep_histories(main: Mapping[str, Any]) -> Figure:
    """J per iteration of the printed update (5.37), the fixed gradient steps and the
    quasi-Newton sweep on the pipeline's main case, against the IPOPT optimum."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for rel, run in main["thesis_update"].items():
        hist = np.array(run["history"], dtype=float)
        ax.semilogy(np.arange(1, len(hist) + 1), hist, "x-",
                    label=f"printed (5.37), relaxation {rel}: diverges at iteration "
                          f"{run['iterations']}")
    for label, run in main["fixed_step"].items():
        verdict = "converged" if run["converged"] else "not converged"
        ax.semilogy(np.arange(1, len(run["history"]) + 1), np.array(run["history"], dtype=float),
                    label=f"fixed step on ∂J/∂Δr, {label}: {verdict}")
    hist = main["sweep"]["history"]
    ax.semilogy(np.arange(1, len(hist) + 1), hist,
                label=f"quasi-Newton sweep: {main['sweep']['iterations']} iterations")
    j_nlp = main["nlp"]["cost"]
    ax.axhline(j_nlp, color="k", ls="--", lw=0.8, label=f"IPOPT optimum J = {j_nlp:.4f}")
    ax.set(xlabel="iteration (function evaluation for L-BFGS)", ylabel="J (m²)", ylim=(4, 1e4),
           title="Forward–backward sweeps on the robot case")
    ax.legend(fontsize=7)
    return fig


def figures_5_8_5_9(s_orig: NDArray[np.float64], s_opt: NDArray[np.float64]) -> Figure:
    """Sliding variables with the original and the optimally re-planned set-point (figs 5.8,
    5.9), on a symmetric-log scale."""
    k = np.arange(len(s_orig))
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.8))
    for i, name in enumerate("xy"):
        ax = axes[i]
        ax.plot(k, s_orig[:, i], label=f"s{name}, set-point r*")
        ax.plot(k, s_opt[:, i], "--", label=f"s{name}, re-planned set-point (optimal)")
        ax.set(xlabel=_SAMPLES, ylabel=f"s{name}",
               title=f"Fig. 5.{8 + i} of the thesis, reproduced (simulated robot)")
        ax.set_yscale("symlog", linthresh=1e-2)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def figures_5_10_to_5_12(base: Trajectory, opt: Rollout, online: Rollout,
                         capped: Rollout) -> Figure:
    """Position errors (figs 5.10, 5.11) and accumulated J (fig. 5.12) without re-planning, with
    the optimal offsets, online, and optimal within the robot's speed limit."""
    runs = (("original set-point", "original", base.e1, "-"),
            ("re-planned (optimal sweep = IPOPT)", "optimal", opt.e1, "--"),
            ("re-planned online (receding horizon)", "online", online.e1, ":"),
            ("optimal with the robot's speed limit", "optimal, speed-limited", capped.e1, "-."))
    k = np.arange(len(base.e1))
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
    for i, name in enumerate("xy"):
        for label, _, e1, style in runs:
            axes[i].plot(k, e1[:, i], style, label=label)
        axes[i].set(xlabel=_SAMPLES, ylabel=f"position error e{name} (m)",
                    title=f"Fig. 5.{10 + i} of the thesis, reproduced")
        axes[i].legend(fontsize=8)
    for _, short, e1, style in runs:
        axes[2].plot(k, np.cumsum((e1 ** 2).sum(axis=1)), style, label=short)
    axes[2].set(xlabel=_SAMPLES, ylabel="J accumulated (m²)",
                title="Fig. 5.12 of the thesis, reproduced")
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    return fig
