"""The figures of chapter 1: the invariant sets (Fig. 2a/2b of the paper), the residual sets and
FDI obstacles in residual space and in the state plane (cf. Fig. 3), and the residual tests and
switch of a closed-loop run with sensor losses.

Each function draws one figure from a design and computed results and returns it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.residuals import faulty_residual_set, reference_output
from ftcbook.fdi.separation import obstacle_in_state_plane, state_plane_point
from ftcbook.fdi.simulation import FDISimulation
from ftcbook.sets.zonotope import Zonotope


def polygon(ax: Axes, Z: Zonotope, **style: object) -> None:
    """Draw a planar zonotope as a closed polygon."""
    V = Z.vertices_2d()
    V = np.vstack([V, V[:1]])
    ax.plot(V[:, 0], V[:, 1], **style)


def invariant_sets(design: FDIDesign) -> Figure:
    """Fig. 2a (the ``S~^i`` of (5) and the box around their union) and Fig. 2b (the projections
    of ``S^tau_z`` on its delayed blocks and their bound ``S^{tau,*}_z`` of (13))."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for i, S in enumerate(design.estimation):
        polygon(a1, S.Omega, color=f"C{i}", label=f"$\\tilde S^{i + 1}$")
    polygon(a1, design.estimation_box, color="red", ls="--", label="box around the union")
    a1.set(title="Fig. 2a: estimation-error sets", xlabel="$\\tilde x_1$",
           ylabel="$\\tilde x_2$")
    a1.legend()
    for j, P in enumerate(design.tracking_projections):
        polygon(a2, P, color=f"C{j}", label=f"projection on $z_{{k-{j}}}$")
    polygon(a2, design.tracking_star, color="red", ls="--", label="$S^{\\tau,*}_z$")
    a2.set(title="Fig. 2b: projections of $S^\\tau_z$ and their bound", xlabel="$z_1$",
           ylabel="$z_2$")
    a2.legend()
    fig.tight_layout()
    return fig


def residual_sets(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike,
                  margins: ArrayLike) -> Figure:
    """Per sensor, in residual space: ``R^{i,H}`` (14), the obstacle of (17), the path of the
    centre of ``R^{i,F}_k`` (15) along the reference and ``R^{i,F}_k`` at its closest approach
    (smallest of ``margins``, :func:`ftcbook.fdi.separation.separation_margins`)."""
    xbar, ubar, margins = (np.asarray(a, dtype=float) for a in (xbar, ubar, margins))
    tau, T = design.tau, ubar.shape[0]
    fig, axes = plt.subplots(1, design.n_sensors, figsize=(5 * design.n_sensors, 4.5))
    for i, ax in enumerate(axes):
        polygon(ax, design.healthy[i], color="C0", label="$R^{i,H}$")
        polygon(ax, design.obstacles[i], color="k", ls="--", label="obstacle (17)")
        k = tau + int(np.nanargmin(margins[tau:, i]))  # closest approach
        centres = -np.array([reference_output(design, i, xbar[j - tau], ubar[j - tau:j])
                             for j in range(tau, T + 1)])
        ax.plot(centres[:, 0], centres[:, 1], color="C3", lw=0.6, alpha=0.5,
                label="centre of $R^{i,F}_k$ over k")
        RF = faulty_residual_set(design, i, xbar[k - tau], ubar[k - tau:k])
        polygon(ax, RF, color="C3", label=f"$R^{{i,F}}_k$ at its closest, k = {k}")
        lo, hi = design.obstacles[i].interval_hull()
        ax.set(xlim=(2 * lo[0], 2 * hi[0]), ylim=(2 * lo[1], 2 * hi[1]),
               title=f"sensor {i + 1}: residual space", xlabel="$r_{k-1}$", ylabel="$r_k$")
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def state_plane_obstacles(design: FDIDesign, xbar: ArrayLike, ubar: ArrayLike) -> Figure:
    """cf. Fig. 3: the obstacles mapped to the state plane by ``(Theta^tau_{C^i,A})^{-1}``, the
    reference as each sensor sees it (:func:`ftcbook.fdi.separation.state_plane_point`) and the
    reference states."""
    xbar, ubar = np.asarray(xbar, dtype=float), np.asarray(ubar, dtype=float)
    tau, T = design.tau, ubar.shape[0]
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    for i in range(design.n_sensors):
        polygon(ax, obstacle_in_state_plane(design, i), color=f"C{i}",
                label=f"obstacle {i + 1}")
        pts = np.array([state_plane_point(design, i, xbar[k - tau], ubar[k - tau:k])
                        for k in range(tau, T + 1)])
        ax.plot(pts[:, 0], pts[:, 1], color=f"C{i}", lw=0.6, ls=":",
                label=f"reference seen by sensor {i + 1}")
    ax.plot(xbar[:, 0], xbar[:, 1], "k-", lw=1, label="reference states")
    ax.set(title="cf. Fig. 3: obstacles mapped by $(\\Theta^\\tau_{C^i,A})^{-1}$",
           xlabel="$x_1$", ylabel="$x_2$")
    ax.set_aspect("equal")
    ax.legend(fontsize=7)
    return fig


def residual_tests(design: FDIDesign, sim: FDISimulation, faults: Sequence[tuple[int, int, int]],
                   switches: Mapping[str, FDISimulation], trial: int = 0) -> Figure:
    """One trial of ``sim``: each sensor's margin to ``R^{i,H}`` (positive: flagged) with its
    loss shaded, and below it the estimator fed back under each run of ``switches``."""
    tau, S = design.tau, design.n_sensors
    T = sim.flagged.shape[1]
    t = np.arange(T)
    fig, axes = plt.subplots(S + 1, 1, figsize=(12, 9), sharex=True)
    for i in range(S):
        margin = design.healthy_test[i].margin(sim.residual[trial, tau:, i])
        axes[i].plot(t[tau:], margin, lw=0.8)
        axes[i].axhline(0, color="k", lw=0.6)
        for j, on, end in faults:
            if j == i:
                axes[i].axvspan(on, end, color="red", alpha=0.15, label="sensor lost")
        axes[i].set_ylabel(f"sensor {i + 1}\nmargin to $R^{{{i + 1},H}}$")
        axes[i].legend(loc="upper right", fontsize=7)
    for k, (label, run) in enumerate(switches.items()):
        axes[S].step(t, run.selected[trial] + 1, where="post", alpha=1.0 - 0.4 * (k > 0),
                     label=label)
    axes[S].set(ylabel="estimator fed back", xlabel="sample k", yticks=list(range(1, S + 1)))
    axes[S].legend(fontsize=7)
    fig.suptitle("Residual tests (positive: outside the healthy set, i.e. fault) and the switch")
    fig.tight_layout()
    return fig
