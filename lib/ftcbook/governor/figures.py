"""The figures of chapter 2: where the governed points go in residual space (cf. Fig. 3 of the
governor paper) and a step whose inter-samples leave the segment (cf. Fig. 4, Remark 6).

Each function draws from the artifact ``runs.json`` of ``pipelines/governor_run.py`` and returns
the matplotlib Figure.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ftcbook.fdi.design import FDIDesign
from ftcbook.fdi.separation import reference_outputs, separation_margins
from ftcbook.governor.slow_model import SlowModel, mapped_points


def _polygon(ax, Z, **style) -> None:
    """Draw a planar zonotope as a closed polygon."""
    V = Z.vertices_2d()
    V = np.vstack([V, V[:1]])
    ax.plot(V[:, 0], V[:, 1], **style)


def governed_points(design: FDIDesign, model: SlowModel, runs: dict) -> Figure:
    """Per sensor, the mapped points (20) of the point-wise and dual runs around the exact
    obstacle (17), the point-wise corner cuts thick (cf. Fig. 3)."""
    xi = {}
    for key in ("pointwise", "dual"):
        recs = runs["runs"][key]["records"]
        X = np.array([r["x"] for r in recs])
        U = np.array([r["u"] for r in recs])
        xi[key] = mapped_points(design, model, X, U)      # (steps, sensors, 2)
    cuts = runs["runs"]["pointwise"]["summary"]["corner_cut_steps"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    for i, ax in enumerate(axes):
        _polygon(ax, design.obstacles[i], color="k", label="exact obstacle (17)")
        ax.plot(*xi["pointwise"][:, i].T, ".-", color="C3", lw=0.6, ms=3, label="point-wise")
        ax.plot(*xi["dual"][:, i].T, ".-", color="C0", lw=0.6, ms=3, label="dual (segments)")
        for k in cuts:
            if k > 0:
                ax.plot(*xi["pointwise"][k - 1:k + 1, i].T, color="C3", lw=2.5)
        lo, hi = design.obstacles[i].interval_hull()
        ax.set(xlim=(1.6 * lo[0], 1.6 * hi[0]), ylim=(1.6 * lo[1], 1.6 * hi[1]),
               title=f"cf. Fig. 3: sensor {i + 1}, governed points near the obstacle",
               xlabel="$\\xi_1$", ylabel="$\\xi_2$")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def curvature_zoom(design: FDIDesign, model: SlowModel, runs: dict) -> Figure:
    """The first uncertified step of the dual run, on the sensor that comes closest: slow
    samples and their segments against the fast samples (19) (cf. Fig. 4)."""
    N, tau = model.N, design.tau
    k_bad = runs["runs"]["dual"]["summary"]["corner_cut_steps"][0]
    xbar_f = np.array(runs["runs"]["dual"]["xbar"])
    ubar_f = np.array(runs["runs"]["dual"]["ubar"])
    yf = reference_outputs(design, xbar_f, ubar_f)        # fast-rate predictions (T+1, S, 2)
    margins_f = separation_margins(design, xbar_f, ubar_f)
    i_bad = int(np.nanargmin(margins_f[N * k_bad:N * (k_bad + 2)].min(axis=0)))
    fig, ax = plt.subplots(figsize=(6, 5))
    _polygon(ax, design.obstacles[i_bad], color="k", label="exact obstacle")
    ks = np.arange(max(tau, N * (k_bad - 3)), N * (k_bad + 4))
    slow = ks[(ks - tau) % N == 0]
    ax.plot(*yf[slow, i_bad].T, "s-", color="C0", label="slow samples and segments")
    ax.plot(*yf[ks, i_bad].T, "o", mfc="none", color="C1", label="fast samples (19)")
    pts = yf[ks, i_bad]
    pad = 0.3 * np.ptp(pts, axis=0).max()
    ax.set(xlim=(pts[:, 0].min() - pad, pts[:, 0].max() + pad),
           ylim=(pts[:, 1].min() - pad, pts[:, 1].max() + pad),
           title=f"cf. Fig. 4: step {k_bad}, sensor {i_bad + 1}")
    ax.legend(fontsize=8)
    return fig
