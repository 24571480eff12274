"""The scenario behind the thesis's figs 3.12–3.17, read from their axes (Sec. 3.6).

The thesis prints the start (3.53) but not the targets of its simulation. Its plots are MATLAB
figures in the default *auto* limit mode, whose limits are the tick values just enclosing the
data: a plotted range ``[lo, hi]`` with tick step ``d`` means the data's minimum lies in
``[lo, lo + d)`` and its maximum in ``(hi - d, hi]``. :data:`PRINTED_AXES` holds the six axes as
the scan prints them. On the loop the thesis designs — each joint the double integrator of
(3.43) under ``v = -K (x_hat - x_ref)`` (3.39) with its observer (3.45)/(3.52), the separation it
assumes — a joint's curves are affine in its target, so the targets that reproduce an angle axis
form an interval found by a sweep (:func:`targets_from_axes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm
from scipy.spatial import ConvexHull, QhullError

from ftcbook.arm.computed_torque import (
    DOUBLE_INTEGRATOR,
    ClosedLoopRun,
    observer_stability_margin,
)
from ftcbook.arm.observers import LinearObserver
from ftcbook.arm.parameters import ArmParameters
from ftcbook.book.checks import finite_array, finite_vector, instance, integer, positive


@dataclass(frozen=True)
class PrintedAxis:
    """One printed axis: the state plotted (with its estimate), its limits and tick step."""

    figure: str
    state: str
    joint: int
    quantity: str          # "angle" (°) or "rate" (°/s)
    low: float
    high: float
    step: float
    label: str             # the y label as the scan prints it


PRINTED_AXES = (
    PrintedAxis("3.12", "x1", 1, "angle", 0, 100, 10, "Angular Position of Joint 1"),
    PrintedAxis("3.13", "x2", 2, "angle", 0, 100, 10, "Angular Position of Joint 2"),
    PrintedAxis("3.14", "x3", 3, "angle", -120, 0, 20, "Angular Position of Joint 3"),
    PrintedAxis("3.15", "x4", 1, "rate", -60, 120, 20, "Angular Velocity of Joint 2"),
    PrintedAxis("3.16", "x5", 2, "rate", -100, 200, 50, "Angular Velocity of Joint 2"),
    PrintedAxis("3.17", "x6", 3, "rate", -120, 40, 20, "Angular Velocity of Joint 3"),
)
"""Figs 3.12–3.17 as the scan prints them (time axes 0–100 s). ``x4`` is joint 1's rate by the
state order of (3.28); its printed label says joint 2."""


def tick_limits(values: ArrayLike, step: float) -> tuple[float, float]:
    """MATLAB's auto limits for ``values`` at tick spacing ``step``: the ticks just enclosing
    the data (a value within ``1e-9`` step of a tick counts as on it)."""
    v = finite_array(values, "values")
    step = positive(step, "step")
    return (float(np.floor(v.min() / step + 1e-9) * step) + 0.0,    # + 0.0: no "-0"
            float(np.ceil(v.max() / step - 1e-9) * step) + 0.0)


def separated_matrix(K: ArrayLike, observer: LinearObserver) -> NDArray[np.float64]:
    """One joint's loop as the thesis designs it, ``s' = A_cl s`` with ``s = (x, z, r)``: the
    double integrator (3.43), ``v = -K (P z + Q y - (r, 0))`` (3.39) and the observer
    ``z' = F z + G y + H v`` (3.45); the target ``r`` is a constant state."""
    instance(observer, LinearObserver, "observer")
    K = finite_array(K, "K").reshape(1, -1)
    if K.shape != (1, 2):
        raise ValueError(f"K must hold the two gains of (3.38); got shape {np.shape(K)}")
    A, B, C = DOUBLE_INTEGRATOR
    k = observer.order
    # v = Vx x + Vz z + Vr r
    Vx, Vz, Vr = -K @ observer.Q @ C, -K @ observer.P, K[:, :1]
    top = np.hstack([A + B @ Vx, B @ Vz, B @ Vr])
    mid = np.hstack([observer.G @ C + observer.H @ Vx, observer.F + observer.H @ Vz,
                     observer.H @ Vr])
    return np.vstack([top, mid, np.zeros((1, 3 + k))])


def separated_run(K: ArrayLike, observer: LinearObserver, q0: ArrayLike, z0: ArrayLike,
                  q_ref: ArrayLike, t_final: float = 100.0,
                  n_samples: int = 20001) -> ClosedLoopRun:
    """The three joints of :func:`separated_matrix` from rest at ``q0`` (rad), observer states
    ``z0`` ``(3, order)``, targets ``q_ref``, sampled exactly (``expm`` of one step) on
    ``n_samples`` points of ``[0, t_final]``. ``tau`` holds ``v``: this loop has no arm."""
    q0, q_ref = finite_vector(q0, "q0", 3), finite_vector(q_ref, "q_ref", 3)
    Acl = separated_matrix(K, observer)
    k = observer.order
    z0 = finite_array(z0, "z0", (3, k))
    t_final = positive(t_final, "t_final")
    n_samples = integer(n_samples, "n_samples", 2)
    t = np.linspace(0.0, t_final, n_samples)
    step = expm(Acl * t[1])
    S = np.empty((n_samples, 3 + k, 3))
    S[0] = np.vstack([q0, np.zeros(3), z0.T, q_ref])
    for i in range(1, n_samples):
        S[i] = step @ S[i - 1]
    z = np.moveaxis(S[:, 2:2 + k], 1, 2)                          # (T, 3 joints, k)
    x_hat = z @ observer.P.T + S[:, 0, :, None] * observer.Q[:, 0]
    K = np.asarray(K, dtype=float).reshape(2)
    v = -(x_hat[..., 0] - q_ref) * K[0] - x_hat[..., 1] * K[1]
    return ClosedLoopRun(t, S[:, 0], S[:, 1], x_hat[..., 0], x_hat[..., 1], v)


def run_axes(run: ClosedLoopRun, axes: tuple[PrintedAxis, ...] = PRINTED_AXES
             ) -> list[dict[str, object]]:
    """Each printed axis beside the auto limits of ``run``'s curves (state and estimate, in °
    or °/s) at the printed tick step."""
    instance(run, ClosedLoopRun, "run")
    rows = []
    for ax in axes:
        j = ax.joint - 1
        true, est = (run.q, run.q_hat) if ax.quantity == "angle" else (run.qd, run.qd_hat)
        data = np.degrees(np.r_[true[:, j], est[:, j]])
        lims = tick_limits(data, ax.step)
        rows.append({"figure": f"fig. {ax.figure}", "state": ax.state,
                     "printed": f"[{ax.low:g}, {ax.high:g}]",
                     "ours": f"[{lims[0]:g}, {lims[1]:g}]",
                     "data range": f"[{data.min():.1f}, {data.max():.1f}]",
                     "agrees": lims == (ax.low, ax.high)})
    return rows


def _limits_over_targets(a: NDArray, b: NDArray, r: NDArray, step: float) -> NDArray[np.float64]:
    """Auto limits of the samples ``a + r b`` for each ``r``.

    The extremes of a linear function of the points ``(a, b)`` lie on their convex hull, so
    only its vertices are evaluated (all points if the hull is degenerate, e.g. collinear).
    """
    pts = np.column_stack([a.ravel(), b.ravel()])
    try:
        pts = pts[ConvexHull(pts).vertices]
    except QhullError:
        pass                                   # degenerate: every point is a candidate
    d = pts[None, :, 0] + r[:, None] * pts[None, :, 1]
    return np.column_stack([np.floor(d.min(axis=1) / step + 1e-9) * step,
                            np.ceil(d.max(axis=1) / step - 1e-9) * step])


def targets_from_axes(K: ArrayLike, observer: LinearObserver, q0: ArrayLike, z0: ArrayLike,
                      grid_deg: ArrayLike, axes: tuple[PrintedAxis, ...] = PRINTED_AXES,
                      t_final: float = 100.0, n_samples: int = 20001) -> list[dict[str, object]]:
    """For each printed axis, the targets of its joint (on ``grid_deg``, °) whose curves in
    :func:`separated_run` have exactly the printed auto limits.

    A joint's curves are ``a + r b`` (``a``: its start with ``r = 0``, ``b``: the response to a
    unit target from zero), so two runs serve the whole grid. Each row holds the matching
    targets' ``low`` and ``high`` (``None`` if none), their ``count``, and ``contiguous``
    (whether they form one unbroken run of the grid).
    """
    grid = np.sort(finite_vector(grid_deg, "grid_deg"))
    base = separated_run(K, observer, q0, z0, np.zeros(3), t_final, n_samples)
    unit = separated_run(K, observer, np.zeros(3), np.zeros((3, observer.order)),
                         np.ones(3), t_final, n_samples)   # linear in r: degrees pass through
    rows = []
    for ax in axes:
        j = ax.joint - 1
        pair = ((base.q, base.q_hat), (unit.q, unit.q_hat)) if ax.quantity == "angle" else \
            ((base.qd, base.qd_hat), (unit.qd, unit.qd_hat))
        a = np.degrees(np.stack([pair[0][0][:, j], pair[0][1][:, j]]))
        b = np.stack([pair[1][0][:, j], pair[1][1][:, j]])
        lims = _limits_over_targets(a, b, grid, ax.step)
        hit = np.nonzero((lims[:, 0] == ax.low) & (lims[:, 1] == ax.high))[0]
        rows.append({"figure": f"fig. {ax.figure}", "state": ax.state, "joint": ax.joint,
                     "low": float(grid[hit[0]]) if len(hit) else None,
                     "high": float(grid[hit[-1]]) if len(hit) else None,
                     "count": int(len(hit)),
                     "contiguous": bool(len(hit) and hit[-1] - hit[0] + 1 == len(hit))})
    return rows


def round_target(low: float, high: float, base: float = 10.0) -> float:
    """The multiple of ``base`` in ``[low, high]`` nearest the interval's centre — the round
    value a designer would have typed. ``ValueError`` if the interval holds none."""
    low, high = float(low), float(high)
    if not (np.isfinite(low) and np.isfinite(high) and low <= high):
        raise ValueError(f"low, high must be a finite interval; got [{low}, {high}]")
    base = positive(base, "base")
    candidates = np.arange(np.ceil(low / base), np.floor(high / base) + 1) * base
    if not len(candidates):
        raise ValueError(f"no multiple of {base:g} in [{low:g}, {high:g}]")
    return float(candidates[np.argmin(np.abs(candidates - (low + high) / 2))])


def box_margins(arm: ArmParameters, L: ArrayLike, box_deg: ArrayLike,
                n: int = 21) -> NDArray[np.float64]:
    """:func:`~ftcbook.arm.computed_torque.observer_stability_margin` on an ``n x n`` grid of the
    box ``[[theta_2 low, high], [theta_3 low, high]]`` (°) of targets, e.g. those read from figs
    3.13–3.14 (joint 1 plays no part). Indexed ``[i2, i3]``."""
    instance(arm, ArmParameters, "arm")
    box = finite_array(box_deg, "box_deg", (2, 2))
    if np.any(box[:, 0] > box[:, 1]):
        raise ValueError(f"box_deg rows must be [low, high]; got {box.tolist()}")
    n = integer(n, "n", 2)
    Q2, Q3 = np.meshgrid(*(np.radians(np.linspace(lo, hi, n)) for lo, hi in box), indexing="ij")
    poses = np.column_stack([np.zeros(Q2.size), Q2.ravel(), Q3.ravel()])
    return observer_stability_margin(arm, poses, L).reshape(n, n)


def printed_axes_rows(axes: tuple[PrintedAxis, ...] = PRINTED_AXES) -> list[dict[str, object]]:
    """The printed axes as table rows: figure, state, the y label as scanned, limits, tick."""
    return [{"figure": f"fig. {a.figure}", "state": a.state, "y label (as scanned)": a.label,
             "limits": f"[{a.low:g}, {a.high:g}]", "tick step": f"{a.step:g}"} for a in axes]


def axes_table(runs: dict[str, ClosedLoopRun], axes: tuple[PrintedAxis, ...] = PRINTED_AXES
               ) -> tuple[list[dict[str, object]], dict[str, list[dict[str, object]]]]:
    """:func:`run_axes` of each labelled run, and one table with the printed limits and every
    run's limits side by side (one row per axis)."""
    if not runs:
        raise ValueError("runs must name at least one run")
    per_run = {label: run_axes(run, axes) for label, run in runs.items()}
    table = [{"figure": f"fig. {a.figure}", "state": a.state,
              "printed": f"[{a.low:g}, {a.high:g}]",
              **{label: rows[i]["ours"] for label, rows in per_run.items()}}
             for i, a in enumerate(axes)]
    return table, per_run
