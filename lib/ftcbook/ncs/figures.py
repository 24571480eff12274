"""Figures of chapter 3: the unstable mode, Figs. 2 and 3 of the paper, the detection study.

Each function draws from results computed elsewhere (:mod:`ftcbook.ncs.study`, the detection
pipeline's JSON) and returns the matplotlib Figure; the chapter displays it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ftcbook.ncs.detection import cases
from ftcbook.ncs.observer import Simulation
from ftcbook.ncs.study import FaultResponses


def estimation_error_figure(runs: Mapping[str, Simulation]) -> Figure:
    """Estimation error (log scale) and fault-free residual (9) of each run, against ``k``."""
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.4))
    for name, sim in runs.items():
        k = np.arange(len(sim.r))
        ax[0].semilogy(k, np.linalg.norm(sim.e, axis=1) + 1e-16, "o-", ms=3, label=name)
        ax[1].plot(k, sim.r[:, 0], "o-", ms=3, label=name)
    ax[0].set(xlabel="k (s)", ylabel="‖x − x̂‖", title="estimation error")
    ax[1].set(xlabel="k (s)", ylabel="r(k)", title="residual (9), fault-free")
    for a in ax:
        a.legend()
    fig.tight_layout()
    return fig


def paper_figures_2_3(resp: FaultResponses) -> Figure:
    """Fig. 2 (disturbance and fault-free residual) and Fig. 3 (residual under both faults, and
    each fault's part) of the paper, side by side."""
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.4))
    ax[0].step(resp.t, resp.d, where="post", label="1: d(k)")
    ax[0].step(resp.t, resp.r_fault_free, where="post", label="2: r(k)")
    ax[0].set(xlabel="t (s)", ylabel="residual", title="Fig. 2 of the paper, reproduced")
    ax[1].step(resp.t, resp.r_faults, where="post", color="k", label="r(k), both faults")
    ax[1].step(resp.t, resp.parts[0], where="post", ls="--", label="1: sensor-fault part")
    ax[1].step(resp.t, resp.parts[1], where="post", ls=":", label="2: actuator-fault part")
    ax[1].set(xlabel="t (s)", title="Fig. 3 of the paper, reproduced (amplitude 10)")
    for a in ax:
        a.legend(fontsize=8)
    fig.tight_layout()
    return fig


def detection_figure(det: Mapping[str, Any]) -> Figure:
    """False-alarm rate, detection probability and mean delay against the threshold ``J``
    (solid: decoupled observer, dashed: not decoupled)."""
    J = np.array(det["thresholds"])
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    for (sigma, fault, obs), c in cases(det).items():
        style = "-" if obs == "decoupled" else "--"
        lab = f"{obs}, σ={sigma}"
        if fault == "actuator":
            ax[0].loglog(J, np.maximum(c["false_alarm_rate"], 1e-6), style, label=lab)
            ax[2].semilogx(J, np.array(c["mean_delay"], dtype=float), style, label=lab)
        ax[1].semilogx(J, c["detection_probability"], style, label=f"{lab}, {fault}")
    ax[0].set(xlabel="threshold J", ylabel="false-alarm rate per sample", ylim=(1e-6, 1.5))
    ax[1].set(xlabel="threshold J", ylabel="detection probability (30 samples)")
    ax[2].set(xlabel="threshold J", ylabel="mean detection delay, actuator (samples)")
    for a in ax:
        a.legend(fontsize=6)
    fig.tight_layout()
    return fig
