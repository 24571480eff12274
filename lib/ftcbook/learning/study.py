"""The feedback-error learning study of the chapter: the thesis's parameters as read from the
OCR, the five learning cases, and the measures that turn figs 4.6–4.11 into numbers.

Everything here is data: controllers, per-pass measures and table rows. The figures are drawn by
:mod:`ftcbook.learning.figures`; the loop itself is :mod:`ftcbook.learning.feedback_error_learning`.
Times are those of the Euler grid, ``t = k h``; a window ``[lo, hi)`` selects the samples with
``lo <= t < hi``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ftcbook.book.checks import finite, instance
from ftcbook.learning import feedback_error_learning as fel
from ftcbook.learning.cmac import CMAC


@dataclass(frozen=True)
class Setup:
    """The chapter's reading of the parameters of fig. 4.6's caption (Sec. 4.9 of the thesis).

    ``levels`` and ``n_a`` shape the time-input CMAC over one pass, ``state_levels`` the
    3-input CMAC of fig. 4.5a; ``alpha`` is the rate of eq. (4.7), ``k = k_p = k_v`` the gains of
    eq. (4.9), ``beta`` the output-limiting rate; the reference steps by ``jump`` at ``t_step``
    (with ``impulse``, the desired velocity carries the step, see
    :meth:`~ftcbook.learning.feedback_error_learning.Reference.with_step`) and a mismatched start
    is ``y_d(0) + mismatch``.
    """

    h: float = 0.01
    duration: float = 10.0
    period: float = 10.0
    levels: int = 300
    state_levels: int = 60
    n_a: int = 6
    alpha: float = 0.5
    k: float = 0.5
    beta: float = 0.2
    t_step: float = 6.0
    jump: float = 0.5
    mismatch: tuple[float, float] = (0.5, 0.0)
    impulse: bool = False

    ROLES = ("matched", "mismatch", "step", "limited", "limited_low")
    """The five cases of figs 4.6–4.11, in the order of :meth:`cases`."""

    def __post_init__(self) -> None:
        for label in ("h", "duration", "period"):
            val = getattr(self, label)
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"{label} must be positive and finite; got {val!r}")

    @property
    def n_steps(self) -> int:
        """Euler steps in one pass."""
        return int(round(self.duration / self.h))

    def reference(self, amplitude: float = 1.0, period: float | None = None) -> fel.Reference:
        """``p_d = amplitude sin(2 pi t / period)`` over one pass, sampled so that Euler's
        method follows it exactly (:func:`~ftcbook.learning.feedback_error_learning.
        reference_from_positions`)."""
        k = np.arange(self.n_steps + 2)
        return fel.reference_from_positions(
            amplitude * np.sin(2 * np.pi * self.h * k / (period or self.period)), self.h)

    def step_reference(self) -> fel.Reference:
        """The sine reference with ``p_d`` raised by ``jump`` from ``t_step`` on."""
        return self.reference().with_step(self.t_step, self.jump, self.impulse)

    def away(self) -> tuple[float, float]:
        """The stretch ``[lo, hi)`` away from both mismatch points: the longer of
        ``[2, t_step - 1)`` and ``[t_step + 3, duration)`` (the position needs seconds to climb
        onto a stepped reference under the weak printed gains)."""
        before, after = (2.0, self.t_step - 1.0), (self.t_step + 3.0, self.duration)
        best = before if before[1] - before[0] >= after[1] - after[0] else after
        if best[1] <= best[0]:
            raise ValueError(f"no stretch away from the start and the step at t_step = "
                             f"{self.t_step} in a pass of {self.duration} s")
        return best

    def controller(self, reference: fel.Reference, *, beta: float = 0.0, inputs: str = "time",
                   plant: fel.Plant | None = None, kp: float | None = None,
                   kv: float | None = None) -> fel.FBEController:
        """A fresh FBE loop (untrained CMAC): time input (fig. 4.5b) or a 3-input CMAC over
        ``(p_d, v_d, a_d)`` with a 5 % margin on every axis (fig. 4.5a)."""
        if inputs == "time":
            cmac = CMAC(0.0, reference.duration, self.levels, self.n_a)
        else:
            x = reference.state_inputs()
            span = x.max(0) - x.min(0)
            cmac = CMAC(x.min(0) - 0.05 * span, x.max(0) + 0.05 * span, self.state_levels,
                        self.n_a)
        return fel.FBEController(plant or fel.unit_mass(), reference, cmac,
                                 self.k if kp is None else kp, self.k if kv is None else kv,
                                 self.alpha, limit_rate=beta, inputs=inputs)

    def case(self, role: str) -> tuple[fel.FBEController, NDArray[np.float64] | None]:
        """One of the :attr:`ROLES`: a fresh controller and its starting state (None: y_d(0)).

        ``limited`` trains with output limiting at ``beta``, ``limited_low`` at ``beta / 10``;
        both have the step and the wrong start.
        """
        if role not in self.ROLES:
            raise ValueError(f"role must be one of {self.ROLES}; got {role!r}")
        ref = self.reference()
        wrong = ref.y[0] + np.asarray(self.mismatch, dtype=float)
        if role in ("matched", "mismatch"):
            return self.controller(ref), (None if role == "matched" else wrong)
        step = self.step_reference()
        if role == "step":
            return self.controller(step), None
        return self.controller(step, beta=self.beta / (10 if role == "limited_low" else 1)), wrong

    def case_names(self) -> dict[str, str]:
        """Role -> the case's display name (the keys of :meth:`cases`)."""
        return dict(zip(self.ROLES, ("y(0) = y_d(0)", "starting mismatch", "reference step",
                                     f"step + mismatch, limiting β = {self.beta:g}",
                                     f"step + mismatch, limiting β = {self.beta / 10:g}"),
                        strict=True))

    def cases(self) -> dict[str, tuple[fel.FBEController, NDArray[np.float64] | None]]:
        """The five cases of figs 4.6–4.11: name -> (controller, starting state or None)."""
        return {name: self.case(role) for role, name in self.case_names().items()}


def update_reach(cmac: CMAC, u: float, n_grid: int = 601) -> tuple[float, float, float]:
    """Apply one unit step of eq. (4.7) at ``u`` and return where the output changed,
    ``(lowest, highest input, peak change)``, over a grid of ``n_grid`` inputs on the box."""
    cmac.update(u, 1.0)
    grid = np.linspace(cmac.low[0], cmac.high[0], n_grid)
    response = cmac.predict(grid)
    reach = grid[response > 0]
    return float(reach.min()), float(reach.max()), float(response.max())


def state_times(reference: fel.Reference) -> NDArray[np.float64]:
    """Times ``k h`` of the states, ``k = 0..N``."""
    return reference.h * np.arange(reference.y.shape[0])


def _window(times: NDArray[np.float64], lo: float, hi: float) -> NDArray[np.bool_]:
    return (times >= lo) & (times < hi)


def first_passes(controller: fel.FBEController, n: int) -> list[fel.PassResult]:
    """The first ``n`` training passes of ``controller`` from ``y_d(0)``."""
    return [controller.run_pass() for _ in range(n)]


def window_errors(passes: Sequence[fel.PassResult], reference: fel.Reference,
                  width: float = 2.0) -> NDArray[np.float64]:
    """Largest ``|p - p_d|`` in each window ``[a, a + width)`` of each pass, an array
    ``(passes, windows)``."""
    t = state_times(reference)
    starts = width * np.arange(int(round(reference.duration / width)))
    return np.array([[np.abs(r.y[m, 0] - reference.y[m, 0]).max()
                      for m in (_window(t, a, a + width) for a in starts)] for r in passes])


def error_front(result: fel.PassResult, reference: fel.Reference, tol: float = 0.05) -> float:
    """The first time ``|p - p_d|`` exceeds ``tol`` (the pass's duration if it never does)."""
    bad = np.nonzero(np.abs(result.y[:, 0] - reference.y[:, 0]) > tol)[0]
    return reference.duration if bad.size == 0 else float(bad[0] * reference.h)


def front_rows(windows: NDArray[np.float64], fronts: Sequence[float], width: float = 2.0,
               tol: float = 0.05) -> dict[int, dict[str, float]]:
    """Rows ``pass -> {max error in each window, time the error first exceeds tol}``."""
    heads = [f"max error, {a:g}–{a + width:g} s" for a in width * np.arange(windows.shape[1])]
    return {i + 1: {**dict(zip(heads, row, strict=True)), f"first |error| > {tol:g} (s)": f}
            for i, (row, f) in enumerate(zip(windows, fronts, strict=True))}


def velocity_rms(result: fel.PassResult, reference: fel.Reference, lo: float = 0.0,
                 hi: float = math.inf) -> float:
    """RMS of ``v - v_d`` over the states with ``lo <= t < hi``."""
    m = _window(state_times(reference), lo, hi)
    return float(np.sqrt(np.mean((result.y[m, 1] - reference.y[m, 1]) ** 2)))


def position_rms(result: fel.PassResult, reference: fel.Reference, lo: float = 0.0,
                 hi: float = math.inf) -> float:
    """RMS of ``p - p_d`` over the states with ``lo <= t < hi``."""
    m = _window(state_times(reference), lo, hi)
    return float(np.sqrt(np.mean((result.y[m, 0] - reference.y[m, 0]) ** 2)))


def peak_feedforward(result: fel.PassResult, reference: fel.Reference, lo: float = 0.0,
                     hi: float = math.inf) -> float:
    """Largest ``|x_a|`` over the steps with ``lo <= t < hi``."""
    return float(np.abs(result.x_a[_window(reference.t, lo, hi)]).max())


def recovery_time(result: fel.PassResult, reference: fel.Reference, t_step: float,
                  tol: float = 0.1) -> float:
    """Seconds after ``t_step`` until ``|p - p_d|`` first falls below ``tol`` (inf if never)."""
    k0 = int(round(t_step / reference.h))
    ok = np.nonzero(np.abs(result.y[k0:, 0] - reference.y[k0:, 0]) < tol)[0]
    return math.inf if ok.size == 0 else float(ok[0] * reference.h)


def feedback_share(result: fel.PassResult) -> float:
    """RMS of the feedback ``x_q`` over RMS of the whole input ``x_a + x_q`` (Sec. 4.8)."""
    return float(np.sqrt(np.mean(result.x_q ** 2) / np.mean((result.x_a + result.x_q) ** 2)))


def feedback_ratio(result: fel.PassResult, reference: fel.Reference, lo: float,
                   hi: float) -> float:
    """Least-squares slope of ``x_q`` on ``x_a`` over the steps with ``lo <= t < hi``.

    Where eq. (4.7) and output limiting balance, ``alpha x_q = beta x_a`` (Sec. 4.11), so the
    slope is ``beta / alpha``: the feedback effort the feed-forward never takes over.
    """
    instance(result, fel.PassResult, "result")
    instance(reference, fel.Reference, "reference")
    m = _window(reference.t, finite(lo, "lo"), finite(hi, "hi"))
    xa, xq = result.x_a[m], result.x_q[m]
    if xa.size == 0 or not np.any(xa):
        raise ValueError(f"the window [{lo}, {hi}) holds no step with x_a != 0")
    return float(np.dot(xa, xq) / np.dot(xa, xa))


@dataclass(frozen=True)
class Overtraining:
    """Measures of over-training at the mismatch points (Sec. 4.10), each ``pass -> value``.

    Step case: velocity RMS error and peak ``|x_a|`` once the step's own transient is over
    (``t >= t_step + 0.5``), and peak ``|x_a|`` within 0.5 s of the step. Mismatch case: peak
    ``|x_a|`` at the start (``t < 0.5``) and in the last fifth of the pass (``t >= late``).
    """

    t_step: float
    late: float
    step_velocity: dict[int, float]
    step_after: dict[int, float]
    step_peak: dict[int, float]
    start_peak: dict[int, float]
    late_peak: dict[int, float]

    def rows(self) -> dict[str, dict[int, float]]:
        """The measures as table rows whose columns are the passes."""
        after = f"t ≥ {self.t_step + 0.5:g} s"
        return {f"step: velocity RMS error, {after}": self.step_velocity,
                f"step: max |x_a|, {after}": self.step_after,
                "step: max |x_a| within 0.5 s of the step": self.step_peak,
                "mismatch: max |x_a|, t < 0.5 s": self.start_peak,
                f"mismatch: max |x_a|, t ≥ {self.late:g} s": self.late_peak}


def overtraining(mismatch: fel.LearningCurve, step: fel.LearningCurve,
                 reference: fel.Reference, step_reference: fel.Reference, t_step: float,
                 passes: Sequence[int]) -> Overtraining:
    """:class:`Overtraining` of the two unlimited mismatch cases at the snapshot ``passes``."""
    s, m = step.snapshots, mismatch.snapshots
    after, late = t_step + 0.5, 0.8 * reference.duration
    return Overtraining(
        t_step, late,
        {i: velocity_rms(s[i], step_reference, after) for i in passes},
        {i: peak_feedforward(s[i], step_reference, after) for i in passes},
        {i: peak_feedforward(s[i], step_reference, t_step - 0.5, after) for i in passes},
        {i: peak_feedforward(m[i], reference, 0.0, 0.5) for i in passes},
        {i: peak_feedforward(m[i], reference, late) for i in passes})


@dataclass(frozen=True)
class Limiting:
    """Output limiting at one rate (Sec. 4.11): peak ``|x_a|`` and RMS position error at an
    early and the last pass, the re-acquisition time after the step (inf: never within the
    tolerance) and the RMS error away from the mismatch points (by default
    ``2 s <= t < t_step - 1``, see :meth:`Setup.away`)."""

    early: int
    last: int
    peak: tuple[float, float]
    rms: tuple[float, float]
    recovery: float
    bias: float

    @property
    def settle(self) -> float:
        """Relative change of the peak ``|x_a|`` from the early to the last pass."""
        return abs(self.peak[1] - self.peak[0]) / self.peak[1]

    @property
    def drift(self) -> float:
        """Change of the RMS position error from the early to the last pass."""
        return abs(self.rms[1] - self.rms[0])

    def row(self) -> dict[str, float | str]:
        """The measures as one table row."""
        e, n = self.early, self.last
        return {f"peak |x_a|, pass {e}": self.peak[0], f"peak |x_a|, pass {n}": self.peak[1],
                f"RMS error, pass {e}": self.rms[0], f"RMS error, pass {n}": self.rms[1],
                "re-acquires after": "never" if math.isinf(self.recovery)
                else f"{self.recovery:.2f} s",
                "RMS error away from the mismatch points": self.bias}


def limiting(curve: fel.LearningCurve, step_reference: fel.Reference, t_step: float,
             early: int = 50, tol: float = 0.1,
             away: tuple[float, float] | None = None) -> Limiting:
    """:class:`Limiting` of a learning curve that kept snapshots of its last pass; ``away`` is
    the window of the bias (default ``[2, t_step - 1)``)."""
    last = len(curve.rms_error)
    end = curve.snapshots[last]
    lo, hi = (2.0, t_step - 1.0) if away is None else away
    if not hi > lo:
        raise ValueError(f"away must be a non-empty window (lo, hi); got {(lo, hi)}")
    return Limiting(early, last, (curve.peak_xa[early - 1], curve.peak_xa[-1]),
                    (curve.rms_error[early - 1], curve.rms_error[-1]),
                    recovery_time(end, step_reference, t_step, tol),
                    position_rms(end, step_reference, lo, hi))


def curve_rows(curves: Mapping[str, fel.LearningCurve], passes: Sequence[int] = (1, 8, 50, 400),
               peak_passes: Sequence[int] = (50, 400)) -> dict[str, dict[str, float | str]]:
    """Rows ``case -> RMS position error at passes, the least one (and its pass), peak |x_a|``."""
    rows = {}
    for name, c in curves.items():
        best = int(np.argmin(c.rms_error))
        row: dict[str, float | str] = {f"RMS error, pass {p}": float(c.rms_error[p - 1])
                                       for p in passes}
        row["least RMS error (pass)"] = f"{c.rms_error[best]:.3g} ({best + 1})"
        row |= {f"peak |x_a|, pass {p}": float(c.peak_xa[p - 1]) for p in peak_passes}
        rows[name] = row
    return rows
