"""Figures of chapter 4: the thesis's IK on a plane, figs 3.11–3.17 of the thesis, the stability
margin of its loop, and an animation of the arm.

Each function draws from computed results and returns the matplotlib Figure (the animation, its
HTML player); the chapter displays it. The thesis's world ``y`` is vertical: 3-D views plot
``(x, z, y)`` so that ``y`` points up.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import HTML
from matplotlib import animation
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from numpy.typing import ArrayLike, NDArray

from ftcbook.arm import kinematics as kin
from ftcbook.arm.computed_torque import ClosedLoopRun
from ftcbook.arm.parameters import ArmParameters
from ftcbook.arm.thesis_scenario import PrintedAxis

_LIMITS = {"xlim": (-0.8, 0.8), "ylim": (-0.8, 0.8), "zlim": (0, 0.9)}


def ik_slice_figure(slice_z0: Mapping[str, Any]) -> Figure:
    """Log error of the printed IK formulas (3.18)–(3.25) on the plane ``p_z = 0``, one panel per
    reading (white: out of reach), from the workspace pipeline's ``slice_z0``."""
    x = np.array(slice_z0["x"])
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    for ax, name, err in zip(axes, slice_z0["readings"],
                             np.array(slice_z0["error_m"], dtype=float), strict=True):
        im = ax.pcolormesh(x, x, np.log10(np.maximum(err, 1e-16)), vmin=-16, vmax=0,
                           cmap="viridis")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("$p_x$ (m)")
        ax.set_aspect("equal")
    axes[0].set_ylabel("$p_y$ (m), vertical")
    fig.colorbar(im, ax=axes, label="log10 FK error of the formula (m)")
    fig.suptitle("Thesis IK (3.18)–(3.25) on the vertical plane $p_z=0$ (white: out of reach)")
    return fig


def observer_loop_figure(run: ClosedLoopRun, t_max: float = 15.0,
                         printed: Sequence[PrintedAxis] | None = None,
                         reference: ClosedLoopRun | None = None,
                         title: str = "Full-order observer in the loop (cf. thesis figs 3.12–3.17)"
                         ) -> Figure:
    """Angles and rates of the three joints with their estimates: the thesis's figs 3.12–3.17
    (first ``t_max`` seconds of the run). ``printed``: the thesis's axes (in figure order), drawn
    as dotted limits; ``reference``: a second run (e.g. the separated design loop), drawn thin."""
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    for row, (true, est, unit) in enumerate(((run.q, run.q_hat, "°"),
                                             (run.qd, run.qd_hat, "°/s"))):
        for j in range(3):
            ax, x = axes[row, j], j + 1 + 3 * row
            ax.plot(run.t, np.degrees(true[:, j]), label=f"$x_{x}$")
            ax.plot(run.t, np.degrees(est[:, j]), "--", label=f"$x_{x}$ estimate")
            if reference is not None:
                ref = (reference.q, reference.qd)[row]
                ax.plot(reference.t, np.degrees(ref[:, j]), color="k", lw=0.9,
                        label=f"$x_{x}$, reference run")
            if printed is not None:
                for lim in (printed[j + 3 * row].low, printed[j + 3 * row].high):
                    ax.axhline(lim, color="k", lw=0.8, ls=":")
            ax.set_title(f"fig. 3.{12 + j + 3 * row}: joint {j + 1} "
                         f"{'angle' if row == 0 else 'rate'}", fontsize=9)
            ax.set_ylabel(unit)
            ax.set_xlim(0, t_max)
            ax.legend(fontsize=7)
    for ax in axes[1]:
        ax.set_xlabel(f"time (s)  [first {t_max:g} s of {run.t[-1]:g} s shown]")
    fig.suptitle(title + ("  (dotted: the printed axis limits)" if printed is not None else ""))
    fig.tight_layout()
    return fig


def margin_figure(angles: NDArray[np.float64], margin: NDArray[np.float64],
                  mark: ArrayLike, box: ArrayLike | None = None) -> Figure:
    """Contours of the local stability margin over ``(theta_2, theta_3)``, its zero level in
    black, a star at the pose ``mark`` (rad) and, if given, the rectangle ``box``
    ``[[theta_2 low, high], [theta_3 low, high]]`` (°): e.g. the targets read from figs
    3.13–3.14."""
    deg = np.degrees(angles)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    cs = ax.contourf(deg, deg, margin.T, levels=20, cmap="RdBu")
    ax.contour(deg, deg, margin.T, levels=[0], colors="k")
    ax.plot(*np.degrees(np.asarray(mark)[1:]), "k*", ms=12)
    if box is not None:
        (a0, a1), (b0, b1) = np.asarray(box, dtype=float)
        ax.add_patch(Rectangle((a0, b0), a1 - a0, b1 - b0, fill=False, ec="k", lw=1.5))
        ax.annotate("figs 3.13–3.14", (a0, b0), xytext=(0, -4), textcoords="offset points",
                    fontsize=8, ha="center", va="top")
    fig.colorbar(cs, label=r"$l_2 + \min s$  (s$^{-2}$)")
    ax.set(xlabel=r"$\theta_2$ (°)", ylabel=r"$\theta_3$ (°)",
           title="Local stability margin of the thesis loop (black: 0; ★ set-point of Sec. 8)")
    ax.title.set_fontsize(9)
    return fig


def joint_moves_figure(runs: Mapping[str, ClosedLoopRun], q_ref: ArrayLike) -> Figure:
    """Joint angles of each labelled run against time, with the set-point ``q_ref`` dotted."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.2), sharex=True)
    for j, ax in enumerate(axes):
        for label, run in runs.items():
            ax.plot(run.t, np.degrees(run.q[:, j]), label=label)
        ax.axhline(np.degrees(np.asarray(q_ref)[j]), color="k", lw=0.8, ls=":")
        ax.set(title=f"joint {j + 1}", xlabel="time (s)", ylabel="°")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def arm_points(arm: ArmParameters, q: ArrayLike) -> NDArray[np.float64]:
    """Base, joint 2, joint 3 and tool positions (world frame) for one pose."""
    T = kin.link_transforms(arm, q)
    return np.vstack([np.zeros(3), T[1, :3, 3], T[2, :3, 3], T[3, :3, 3]])


def _draw(ax, arm: ArmParameters, q: ArrayLike) -> None:
    P = arm_points(arm, q)
    ax.plot(P[:, 0], P[:, 2], P[:, 1], "-o", lw=3, color="tab:orange")


def arm_poses_figure(arm: ArmParameters, run: ClosedLoopRun, target: ArrayLike,
                     frames: Sequence[int] = (0, 30, 60, 240)) -> Figure:
    """The arm at the samples ``frames`` of ``run``, the tool path and the target, in 3-D (cf.
    the thesis's fig. 3.11)."""
    tool = kin.forward_kinematics(arm, run.q)
    fig = plt.figure(figsize=(6, 5.5))
    ax = fig.add_subplot(projection="3d")
    for k in frames:
        _draw(ax, arm, run.q[k])
    ax.plot(tool[:, 0], tool[:, 2], tool[:, 1], "k--", lw=1, label="tool path")
    ax.scatter(*np.asarray(target)[[0, 2, 1]], color="red", label="target")
    times = ", ".join(f"{run.t[k]:g}" for k in frames)
    ax.set(xlabel="x (m)", ylabel="z (m)", zlabel="y (m), up", **_LIMITS,
           title=f"cf. fig. 3.11: the arm at t = {times} s")
    ax.legend()
    return fig


def arm_animation(arm: ArmParameters, run: ClosedLoopRun, step: int = 6) -> HTML:
    """An HTML player (``to_jshtml``) of the arm moving along ``run``, every ``step`` samples;
    displayed when it is a cell's value."""
    tool = kin.forward_kinematics(arm, run.q)
    fig = plt.figure(figsize=(5, 4.5), dpi=60)
    ax = fig.add_subplot(projection="3d")

    def frame(k: int) -> None:
        ax.cla()
        ax.set(**_LIMITS, xlabel="x", ylabel="z", zlabel="y")
        _draw(ax, arm, run.q[k])
        ax.plot(tool[: k + 1, 0], tool[: k + 1, 2], tool[: k + 1, 1], "k--", lw=1)
        ax.set_title(f"t = {run.t[k]:.1f} s")

    anim = animation.FuncAnimation(fig, frame, frames=range(0, len(run.t), step), interval=120)
    html = anim.to_jshtml()
    plt.close(fig)
    return HTML(html)
