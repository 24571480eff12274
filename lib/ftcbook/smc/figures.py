"""Figures of the fault-matrix chapter: the thesis's figs 4.2–4.5 reproduced.

Each function draws a run computed by :mod:`ftcbook.smc.study` and returns the matplotlib Figure.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from ftcbook.smc.fault_matrix import ExampleRun


def figures_4_2_to_4_5(r: ExampleRun) -> Figure:
    """States and estimates (figs 4.2, 4.3), the fault matrix and its estimate (4.4), the
    disturbance and its estimate (4.5) of one run of the example of Sec. 4.5."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    ax = axes[0, 0]
    ax.plot(r.t, r.x[:, 0], label="$x_1$")
    ax.plot(r.t, r.x_hat[:, 0], "--", label="$x_1$ estimate")
    ax.plot(r.t, r.reference, ":", label="$r$")
    ax.set(title="Fig. 4.2 of the thesis, reproduced: $x_1$ and estimate", ylabel="m")
    ax = axes[0, 1]
    ax.plot(r.t, r.x[:, 1], label="$x_2$")
    ax.plot(r.t, r.x_hat[:, 1], "--", label="$x_2$ estimate")
    ax.set(title="Fig. 4.3 reproduced: $x_2$ and estimate", ylabel="m/s", ylim=(-0.3, 1.2))
    ax = axes[1, 0]
    ax.plot(r.t, r.theta, label=r"$\Theta$")
    ax.plot(r.t, r.theta_hat, "--", label=r"$\hat\Theta$")
    ax.set(title="Fig. 4.4 reproduced: fault matrix and estimate", xlabel="time (s)")
    ax = axes[1, 1]
    ax.plot(r.t, r.d, label=r"$\Delta_d$")
    ax.plot(r.t, r.d_hat, "--", label=r"$\hat\Delta_d$")
    ax.set(title="Fig. 4.5 reproduced: disturbance and estimate", xlabel="time (s)")
    for a in axes.flat:
        a.legend(fontsize=8)
    fig.tight_layout()
    return fig
