"""The simulated robot held against thesis Table 5.1 and the axes of figs 5.4–5.12.

What is read from where
-----------------------
* Table 5.1 (the GR 42x25 drive motor): 24 V; rated 3600 rpm at 3.8 N·cm and 0.9 A; stall
  20 N·cm at 4 A; no load 4200 rpm. :func:`fit_dc_motor` fits a linear DC motor to these five
  operating numbers; the gear (16:1) and wheel radius (40 mm) that turn rpm into m/s are the
  maker's, not the thesis's (see :mod:`ftcbook.replanning.holonomic_robot`).
* The figures: the scan keeps each plot's axis limits and ticks, not its curves. So a figure
  bounds a quantity (the top of fig. 5.6's axis bounds the x speed) but gives no curve to fit.
  :data:`FIGURE_READINGS` lists each bound with its figure.

What can be fitted
------------------
The controller (5.17) cancels the plant's f and g exactly, so the embedded loop's time constant
T_v leaves every trajectory unchanged (:func:`time_constant_effect`): no figure identifies it.
The free gains of the loop that shape the figures are the reaching gains α1, α2 (not given in
the thesis): :func:`fit_reaching_scale` fits one common scale of both to the peak speeds of
figs 5.6–5.7. :func:`cost_lower_bound` bounds J from the figures' own start and speed, for any
model.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares, minimize_scalar

from ftcbook.book.checks import finite, finite_array, instance, integer, positive
from ftcbook.replanning.discrete_tsm import DiscreteTSM
from ftcbook.replanning.holonomic_robot import GEAR_RATIO, WHEEL_RADIUS, HolonomicRobot
from ftcbook.replanning.problem import ReplanningProblem
from ftcbook.replanning.study import without_replanning


@dataclass(frozen=True)
class MotorTable:
    """Operating data of a DC motor, SI units (rpm for speeds), as in thesis Table 5.1."""

    voltage: float = 24.0
    rated_rpm: float = 3600.0
    rated_torque: float = 0.038
    rated_current: float = 0.9
    stall_torque: float = 0.20
    stall_current: float = 4.0
    no_load_rpm: float = 4200.0

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            positive(getattr(self, name), name)


TABLE_5_1 = MotorTable()
"""Thesis Table 5.1 (GR 42x25); the motor's weight, 390 g, plays no part here."""


@dataclass(frozen=True)
class FigureReading:
    """A bound read from a figure's axis: ``value`` (the axis limit) and the tick spacing."""

    value: float
    tick: float
    where: str


FIGURE_READINGS = {
    "ex_start": FigureReading(-1.0, 0.2, "fig. 5.4, axis bottom (start below −0.8)"),
    "ey_start": FigureReading(-0.7, 0.1, "fig. 5.5, axis bottom (start below −0.6)"),
    "vx_peak": FigureReading(0.2, 0.02, "fig. 5.6, axis top"),
    "vy_peak": FigureReading(0.4, 0.05, "fig. 5.7, axis top"),
    "sx_low": FigureReading(-1.2, 0.2, "fig. 5.8, axis bottom"),
    "ex_replanned_top": FigureReading(0.0, 0.05, "fig. 5.10, axis top"),
    "ex_replanned_bottom": FigureReading(-0.5, 0.05, "fig. 5.10, axis bottom"),
    "ey_replanned_top": FigureReading(0.2, 0.1, "fig. 5.11, axis top"),
    "ey_inset_low": FigureReading(-2e-3, 2e-3, "fig. 5.11, inset (samples 230–250), bottom"),
    "ey_inset_high": FigureReading(6e-3, 2e-3, "fig. 5.11, inset (samples 230–250), top"),
    "J_top": FigureReading(20.0, 2.0, "fig. 5.12, axis top"),
}
"""Axis limits of the thesis's figures (OCR of the scan), by quantity."""


@dataclass(frozen=True)
class MotorFit:
    """A linear DC motor: resistance R (Ω), constant k (N·m/A = V·s/rad), friction (N·m)."""

    resistance: float
    constant: float
    friction: float
    predicted: dict[str, float]
    """The five table entries the model predicts (keys of :meth:`MotorTable` fields)."""
    relative_residuals: dict[str, float]

    def worst(self) -> tuple[str, float]:
        """The table entry the fit misses most, and its relative residual."""
        return max(self.relative_residuals.items(), key=lambda kv: abs(kv[1]))

    def speed_rpm(self, voltage: float, torque: float) -> float:
        """Steady speed at ``voltage`` and load ``torque``: ω = (V − R(T + T_f)/k)/k."""
        current = (torque + self.friction) / self.constant
        return (voltage - self.resistance * current) / self.constant * 30 / np.pi


def _motor_predictions(table: MotorTable, r: float, k: float, tf: float) -> dict[str, float]:
    rpm = 30 / np.pi
    return {"stall_current": table.voltage / r,
            "stall_torque": k * table.voltage / r - tf,
            "no_load_rpm": (table.voltage - r * tf / k) / k * rpm,
            "rated_current": (table.rated_torque + tf) / k,
            "rated_rpm": (table.voltage - r * (table.rated_torque + tf) / k) / k * rpm}


def fit_dc_motor(table: MotorTable = TABLE_5_1) -> MotorFit:
    """Least-squares linear DC motor through the stall, no-load and rated points of a table.

    Model: current ``I = (T + T_f)/k``, speed ``ω = (V − R I)/k`` (torque and back-EMF constants
    equal in SI units, constant friction T_f). Five entries (stall current and torque, no-load
    speed, rated current and speed; rated torque and voltage are inputs) for three parameters,
    fitted on relative residuals.

    Raises
    ------
    RuntimeError
        If the least-squares solver does not report convergence.
    """
    instance(table, MotorTable, "table")
    keys = ("stall_current", "stall_torque", "no_load_rpm", "rated_current", "rated_rpm")
    printed = np.array([getattr(table, k) for k in keys])

    def resid(logp: NDArray[np.float64]) -> NDArray[np.float64]:
        pred = _motor_predictions(table, *np.exp(logp))
        return np.array([pred[k] for k in keys]) / printed - 1

    start = np.log([table.voltage / table.stall_current,
                    table.stall_torque / table.stall_current, 0.1 * table.rated_torque])
    sol = least_squares(resid, start, xtol=1e-14, ftol=1e-14, gtol=1e-14)
    if not sol.success:
        raise RuntimeError(f"DC motor fit did not converge: {sol.message}")
    r, k, tf = np.exp(sol.x)
    pred = _motor_predictions(table, r, k, tf)
    return MotorFit(float(r), float(k), float(tf), pred,
                    {key: float(v) for key, v in zip(keys, resid(sol.x), strict=True)})


def rim_speed(rpm: float, gear: float = GEAR_RATIO, radius: float = WHEEL_RADIUS) -> float:
    """Wheel-rim speed (m/s) at motor speed ``rpm`` through the gear and wheel radius."""
    return positive(rpm, "rpm") / positive(gear, "gear") * 2 * np.pi / 60 * positive(radius,
                                                                                      "radius")


def cost_lower_bound(e0: float, v_max: float, h: float, n: int, stride: int = 1) -> float:
    """Least J one axis can have, starting at error ``|e0|`` with speed at most ``v_max``.

    With ``x1_{k+1} = x1_k + h x2_k`` (eq. 5.1) and ``|x2| ≤ v_max``, ``|e1_k| ≥ |e0| − v_max h
    k``; summing the square of that over samples 0..n (``stride = 1``, eq. 5.47) or over every
    ``stride``-th sample (the outer samples of eq. 5.30) bounds J from below for any controller.
    """
    e0, v_max, h = abs(finite(e0, "e0")), positive(v_max, "v_max"), positive(h, "h")
    k = np.arange(0, integer(n, "n", 0) + 1, integer(stride, "stride", 1))
    return float((np.maximum(0.0, e0 - v_max * h * k) ** 2).sum())


def time_constant_effect(robot: HolonomicRobot, tsm: DiscreteTSM, problem: ReplanningProblem,
                         constants: tuple[float, ...] = (0.05, 0.2)) -> float:
    """Largest change of position and velocity (m, m/s) when the embedded loop's T_v is
    replaced by each of ``constants``, the controller knowing it (figs 5.4–5.7 runs)."""
    instance(robot, HolonomicRobot, "robot")
    ref = without_replanning(robot, tsm, problem)
    gap = 0.0
    for t_v in constants:
        run = without_replanning(replace(robot, velocity_time_constant=t_v), tsm, problem)
        gap = max(gap, float(np.abs(run.x1 - ref.x1).max()), float(np.abs(run.x2 - ref.x2).max()))
    return gap


@dataclass(frozen=True)
class ReachingFit:
    """Common scale ``c`` of both reaching gains fitted to target peak speeds per axis."""

    scale: float
    tsm: DiscreteTSM
    peaks: NDArray[np.float64]
    """Simulated peak |v| per axis with the fitted gains."""
    ratio: NDArray[np.float64]
    """Simulated over target peak, per axis."""


def peak_speeds(robot: HolonomicRobot, tsm: DiscreteTSM,
                problem: ReplanningProblem) -> NDArray[np.float64]:
    """Largest |v| per axis without re-planning (figs 5.6–5.7)."""
    return np.abs(without_replanning(robot, tsm, problem).x2).max(axis=0)


def fit_reaching_scale(robot: HolonomicRobot, tsm: DiscreteTSM, problem: ReplanningProblem,
                       targets: ArrayLike,
                       bounds: tuple[float, float] = (1e-3, 20.0)) -> ReachingFit:
    """Scale c of (α1, α2) → (c α1, c α2) minimising Σ (log v_peak − log target)² per axis.

    One scale for both axes, since the thesis runs the same law (5.46) on each. Bounded search
    over log c.

    Raises
    ------
    ValueError
        On a target that is not positive and finite, or one per axis.
    RuntimeError
        If the bounded search does not converge.
    """
    targets = finite_array(targets, "targets", (problem.axes,))
    if np.any(targets <= 0):
        raise ValueError(f"targets must be positive; got {targets}")
    lo, hi = (positive(b, "bounds") for b in bounds)
    if not lo < hi:
        raise ValueError(f"bounds must be increasing; got {bounds}")

    def scaled(c: float) -> DiscreteTSM:
        return replace(tsm, alpha1=c * tsm.alpha1, alpha2=c * tsm.alpha2)

    def misfit(logc: float) -> float:
        return float((np.log(peak_speeds(robot, scaled(np.exp(logc)), problem) / targets)
                      ** 2).sum())

    sol = minimize_scalar(misfit, bounds=(np.log(lo), np.log(hi)), method="bounded",
                          options={"xatol": 1e-4})
    if not sol.success:
        raise RuntimeError(f"reaching-gain fit did not converge: {sol.message}")
    c = float(np.exp(sol.x))
    fitted = scaled(c)
    peaks = peak_speeds(robot, fitted, problem)
    return ReachingFit(c, fitted, peaks, peaks / targets)


def runs_features(runs: dict[str, tuple[ArrayLike, ArrayLike]], period: int = 10,
                  window: tuple[int, int] = (230, 251)) -> dict[str, dict[str, NDArray]]:
    """:func:`figure_quantities` of each named run ``(e1, v)``."""
    return {name: figure_quantities(e1, v, period, window) for name, (e1, v) in runs.items()}


def figure_quantities(e1: ArrayLike, v: ArrayLike, period: int = 10,
                      window: tuple[int, int] = (230, 251)) -> dict[str, NDArray[np.float64]]:
    """What figs 5.4–5.12 show of a run, per axis: peak |v|, largest e1 (overshoot), e1's
    range over ``window`` (fig. 5.11's inset), J per inner sample (5.47) and per outer sample
    (every ``period``-th, the ζ-sum of eq. 5.30)."""
    e1 = finite_array(e1, "e1", (None, None))
    v = finite_array(v, "v", (None, e1.shape[1]))
    integer(period, "period", 1)
    a, b = window
    if not 0 <= a < b <= len(e1):
        raise ValueError(f"window must lie within the {len(e1)} samples; got {window}")
    return {"peak_speed": np.abs(v).max(axis=0), "overshoot": e1.max(axis=0),
            "window_low": e1[a:b].min(axis=0), "window_high": e1[a:b].max(axis=0),
            "J_inner": (e1 ** 2).sum(axis=0), "J_outer": (e1[::period] ** 2).sum(axis=0)}


def manifold_start_bound(e0: float, v0_max: float, beta: float, gamma: float) -> float:
    """Largest s(0) = v(0) + β sig(e1(0))^γ (eq. 5.46) for ``e1(0) ≤ e0 < 0`` and
    ``v(0) ≤ v0_max``: the start of the sliding variable that figs 5.4, 5.6 allow."""
    e0 = finite(e0, "e0")
    if e0 >= 0:
        raise ValueError(f"e0 must be negative (the robot starts short of the target); got {e0}")
    return finite(v0_max, "v0_max") - positive(beta, "beta") * abs(e0) ** positive(gamma,
                                                                                     "gamma")


@dataclass(frozen=True)
class Calibration:
    """The robot held against Table 5.1 and the figures: the default and the fitted loop."""

    motor: MotorFit
    reaching: ReachingFit
    default: dict[str, NDArray[np.float64]]
    """:func:`figure_quantities` of the default loop without re-planning (and ``s0``)."""
    fitted: dict[str, NDArray[np.float64]]
    """The same with the reaching gains fitted to figs 5.6–5.7."""
    bound_inner: float
    """Least J (5.47, both axes) that figs 5.4–5.7 allow, any model."""
    bound_outer: float
    """The same summed over outer samples (eq. 5.30)."""
    s0_bound: float
    """Largest s_x(0) that figs 5.4 and 5.6 allow with β = 2, γ = 11/9 (eq. 5.46)."""
    time_constant_gap: float
    """Largest trajectory change when T_v goes from the robot's to 0.05 or 0.2 s."""

    def peak_ratios(self) -> dict[str, float]:
        """Peak speed of y over that of x, for the default and the fitted loop."""
        return {k: float(q["peak_speed"][1] / q["peak_speed"][0])
                for k, q in (("default", self.default), ("fitted", self.fitted))}


def calibrate(robot: HolonomicRobot, tsm: DiscreteTSM, problem: ReplanningProblem,
              readings: dict[str, FigureReading] | None = None) -> Calibration:
    """Fit the motor to Table 5.1 and the reaching gains to figs 5.6–5.7; bound J and s(0)
    from the figures' weakest readings (a start one tick inside the axis, the speed at its
    top); compare the default and the fitted loop without re-planning."""
    r = FIGURE_READINGS if readings is None else readings
    vmax = np.array([r["vx_peak"].value, r["vy_peak"].value])
    e0 = np.array([r["ex_start"].value + r["ex_start"].tick,
                   r["ey_start"].value + r["ey_start"].tick])
    reaching = fit_reaching_scale(robot, tsm, problem, vmax)
    runs = {}
    for name, law in (("default", tsm), ("fitted", reaching.tsm)):
        run = without_replanning(robot, law, problem)
        runs[name] = {**figure_quantities(run.e1, run.x2, problem.period), "s0": run.s[0]}
    bounds = [sum(cost_lower_bound(a, v, robot.h, robot.n_samples, stride)
                  for a, v in zip(e0, vmax, strict=True)) for stride in (1, problem.period)]
    return Calibration(fit_dc_motor(), reaching, runs["default"], runs["fitted"], *bounds,
                       manifold_start_bound(e0[0], vmax[0], tsm.beta, tsm.gamma),
                       time_constant_effect(robot, tsm, problem))


def calibration_rows(cal: Calibration, robot: HolonomicRobot,
                     tsm: DiscreteTSM) -> list[list[str]]:
    """Rows ``(quantity, thesis, default loop, fitted loop)`` of :func:`calibrate`'s result for
    the default ``robot`` and ``tsm``."""
    instance(cal, Calibration, "cal")
    instance(robot, HolonomicRobot, "robot")
    d, f, r = cal.default, cal.fitted, FIGURE_READINGS

    def pair(v: ArrayLike, fmt: str = ".2f") -> str:
        return ", ".join(format(x, fmt) for x in np.ravel(v))

    def span(q: dict[str, NDArray[np.float64]]) -> str:
        return "; ".join(f"{ax} {a:.3f} to {b:.3f}" for ax, a, b in
                         zip("xy", q["window_low"], q["window_high"], strict=False))

    motor = cal.motor.predicted["rated_rpm"]
    return [
        ["reaching gains α1 = α2", "not given", f"{tsm.alpha1:g}",
         f"{cal.reaching.tsm.alpha1:.4f} (fitted to the peaks)"],
        ["embedded loop T_v (s)", "not given", f"{robot.velocity_time_constant:g} (assumed)",
         f"no effect: trajectories move by {cal.time_constant_gap:.0e} for 0.05–0.2 s"],
        ["rim speed at rated load (m/s)", f"{TABLE_5_1.rated_rpm:.0f} rpm (Table 5.1)",
         f"{rim_speed(TABLE_5_1.rated_rpm):.3f}",
         f"{rim_speed(motor):.3f} (fitted motor, {motor:.0f} rpm)"],
        ["peak speed x, y (m/s)", f"≤ {r['vx_peak'].value:g}, ≤ {r['vy_peak'].value:g} "
         "(figs 5.6, 5.7)", pair(d["peak_speed"]), pair(f["peak_speed"])],
        ["s_x at the start", f"≥ {r['sx_low'].value:g} (fig. 5.8)", pair(d["s0"][0]),
         pair(f["s0"][0])],
        ["J per inner sample (5.47), m²", f"≤ {r['J_top'].value:g} (fig. 5.12); figs "
         f"5.4–5.7 force ≥ {cal.bound_inner:.1f}", f"{d['J_inner'].sum():.1f}",
         f"{f['J_inner'].sum():.1f}"],
        ["J per outer sample (5.30), m²", f"≤ {r['J_top'].value:g} (fig. 5.12); figs "
         f"5.4–5.7 force ≥ {cal.bound_outer:.1f}", f"{d['J_outer'].sum():.1f}",
         f"{f['J_outer'].sum():.1f}"],
        ["e1 over samples 230–250 (m)", "not legible without re-planning", span(d), span(f)],
    ]
