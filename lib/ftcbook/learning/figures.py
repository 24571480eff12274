"""The chapter's figures: figs 4.6–4.11 of the thesis reproduced, the feed-forward at the
mismatch points, the learning curves, and the arm joint's learned inverse.

Each function draws one figure from computed results and returns it; the chapter shows it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ftcbook.learning import feedback_error_learning as fel


def _track(ax_p: Axes, ax_v: Axes, result: fel.PassResult, reference: fel.Reference,
           label: str) -> None:
    """Position and velocity of one pass against the reference (dashed)."""
    t = reference.h * np.arange(reference.y.shape[0])
    ax_p.plot(t, reference.y[:, 0], "k--", lw=1)
    ax_v.plot(t, reference.y[:, 1], "k--", lw=1)
    ax_p.plot(t, result.y[:, 0], label=label)
    ax_v.plot(t, result.y[:, 1], label=label)


def _label_tracks(fig: Figure, axes: np.ndarray) -> Figure:
    """Label a grid of track axes: position on the top row, velocity below."""
    axes[0, 0].set_ylabel("position $p$")
    axes[1, 0].set_ylabel("velocity $v$")
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.tight_layout()
    return fig


def matched_start(curve: fel.LearningCurve, reference: fel.Reference,
                  passes: Sequence[int] = (8, 3)) -> Figure:
    """Figs 4.6 and 4.7: tracking from ``y(0) = y_d(0)`` after ``passes[0]`` and ``passes[1]``
    passes."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 5.5), sharex=True)
    for col, it in enumerate(passes):
        _track(axes[0, col], axes[1, col], curve.snapshots[it], reference, f"{it} passes")
        axes[0, col].set_title(f"Fig. 4.{6 + col} of the thesis, reproduced ({it} passes)")
    return _label_tracks(fig, axes)


def mismatch_points(mismatch: fel.LearningCurve, step: fel.LearningCurve,
                    reference: fel.Reference, step_reference: fel.Reference,
                    n_iter: int) -> Figure:
    """Figs 4.8–4.10: a starting mismatch after 30 and ``n_iter`` passes, a reference step
    after 30 and after 70 passes."""
    fig, axes = plt.subplots(2, 3, figsize=(14, 5.5), sharex=True)
    for it in (30, n_iter):
        _track(axes[0, 0], axes[1, 0], mismatch.snapshots[it], reference, f"{it} passes")
    axes[0, 0].set_title(f"Fig. 4.8 of the thesis, reproduced (30 and {n_iter} passes)")
    axes[0, 0].legend(fontsize=8)
    for col, (fig_no, it) in enumerate(((9, 30), (10, 70)), start=1):
        _track(axes[0, col], axes[1, col], step.snapshots[it], step_reference, f"{it} passes")
        axes[0, col].set_title(f"Fig. 4.{fig_no} of the thesis, reproduced ({it} passes)")
    return _label_tracks(fig, axes)


def feedforward_growth(mismatch: fel.LearningCurve, step: fel.LearningCurve,
                       reference: fel.Reference, t_step: float,
                       passes: Sequence[int]) -> Figure:
    """The feed-forward ``x_a`` of the two unlimited mismatch cases after several passes."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.2))
    for it in passes:
        axes[0].plot(reference.t, mismatch.snapshots[it].x_a, label=f"{it} passes")
        axes[1].plot(reference.t, step.snapshots[it].x_a, label=f"{it} passes")
    axes[0].set_title("$x_a$, starting mismatch")
    axes[1].set_title(f"$x_a$, reference step at t = {t_step:g} s")
    for ax in axes:
        ax.set_xlabel("t (s)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def output_limiting(curve: fel.LearningCurve, step_reference: fel.Reference, beta: float,
                    passes: int = 50) -> Figure:
    """Fig. 4.11: a step and a wrong start with output limiting at rate ``beta``."""
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    _track(axes[0], axes[1], curve.snapshots[passes], step_reference, f"β = {beta:g}")
    axes[0].set_title(f"Fig. 4.11 of the thesis, reproduced ({passes} passes)")
    return _label_tracks(fig, axes[:, None])


def learning_curves(curves: Mapping[str, fel.LearningCurve]) -> Figure:
    """RMS position error and peak ``|x_a|`` of every pass of every case (log scale)."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 4))
    for name, c in curves.items():
        it = np.arange(1, len(c.rms_error) + 1)
        axes[0].semilogy(it, c.rms_error, label=name)
        axes[1].semilogy(it, c.peak_xa, label=name)
    axes[0].set_ylabel("RMS position error per pass")
    axes[1].set_ylabel("peak $|x_a|$ per pass")
    for ax in axes:
        ax.set_xlabel("iteration (pass)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def arm_inverse(controllers: Mapping[str, fel.FBEController], affine: np.ndarray,
                curves: Mapping[str, fel.LearningCurve]) -> Figure:
    """The arm joint: the perfect inverse, the learned feed-forwards of both input forms and the
    best affine fit (left); the learning curves of both forms (right)."""
    time_ctl = controllers["time"]
    t = time_ctl.reference.t
    fig, axes = plt.subplots(1, 2, figsize=(13, 3.6))
    axes[0].plot(t, time_ctl.target(), "k--", label="perfect inverse $x^*$")
    axes[0].plot(t, time_ctl.feedforward(), label="learned $x_a$ (time input)")
    axes[0].plot(t, controllers["state"].feedforward(), alpha=0.8,
                 label="learned $x_a$ ((y_d, ẏ_d) input)")
    axes[0].plot(t, affine, ":", label="best affine fit")
    axes[0].set_xlabel("t (s)")
    axes[0].set_ylabel("joint torque (N m)")
    for form, cv in curves.items():
        axes[1].semilogy(np.arange(1, len(cv.rms_error) + 1), cv.rms_error, label=f"{form} input")
    axes[1].set_xlabel("iteration (pass)")
    axes[1].set_ylabel("RMS joint-angle error (rad)")
    for ax in axes:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
