"""The thesis's descriptions of Figs 4.2–4.5 (pp. 73–76) turned into numbers read from a run.

Sec. 4.5 describes each figure in words: the estimate of ``x1`` swings at first and differs from
``x1`` after the reference step (Fig. 4.2); ``x2`` shows a depression at the step, blamed on the
sine guard (4.9) (Fig. 4.3); the fault estimate is briefly below the new ``Θ = 1.2`` and then
overshoots it (Fig. 4.4); the disturbance estimate overshoots at first and only a little at the
step (Fig. 4.5). Each function here measures what one of those sentences names, on an
:class:`~ftcbook.smc.fault_matrix.ExampleRun`, so that the chapter can compare.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.signal import find_peaks

from ftcbook.book.checks import finite, instance, positive
from ftcbook.smc.fault_matrix import ExampleRun, ThesisExample


def _window(run: ExampleRun, t0: float, t1: float, *, closed_left: bool = True) -> NDArray:
    """Mask of the samples in ``[t0, t1]`` (``(t0, t1]`` if not ``closed_left``), non-empty."""
    instance(run, ExampleRun, "run")
    t0, t1 = finite(t0, "t0"), finite(t1, "t1")
    m = ((run.t >= t0) if closed_left else (run.t > t0)) & (run.t <= t1)
    if not m.any():
        raise ValueError(f"no sample of the run lies in [{t0}, {t1}]")
    return m


def extrema(t: NDArray, y: NDArray, prominence: float) -> tuple[NDArray, NDArray]:
    """Times of the local maxima and of the local minima of ``y(t)`` whose prominence is at least
    ``prominence`` (``scipy.signal.find_peaks``): a swing or a dip is one of these."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise ValueError(f"t and y must be 1-D of the same length; got {t.shape}, {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and y must be finite")
    prominence = positive(prominence, "prominence")
    peaks, _ = find_peaks(y, prominence=prominence)
    troughs, _ = find_peaks(-y, prominence=prominence)
    return t[peaks], t[troughs]


def sign_changes(y: NDArray) -> int:
    """How many times ``y`` changes sign (zeros skipped): an oscillation about zero crosses it."""
    y = np.asarray(y, dtype=float)
    nz = np.sign(y[y != 0])
    return int(np.count_nonzero(nz[1:] != nz[:-1]))


def fig_4_2(run: ExampleRun, t_step: float = 40.0, width: float = 5.0,
            prominence: float = 1e-3) -> dict[str, float]:
    """Fig. 4.2: the error ``x̂1 − x1`` before the step (its sign changes, its local extrema) and
    its largest size on ``[t_step, t_step + width]`` against its value at ``t_step``."""
    first = _window(run, 0.0, t_step) & (run.t < t_step)
    after = _window(run, t_step, t_step + positive(width, "width"))
    err = run.x_hat[:, 0] - run.x[:, 0]
    tmax, tmin = extrema(run.t[first], err[first], prominence)
    return {"sign changes before the step": sign_changes(err[first]),
            "extrema before the step": tmax.size + tmin.size,
            "|x̂1 − x1| at the step": float(abs(np.interp(t_step, run.t, err))),
            "max |x̂1 − x1| after the step": float(np.abs(err[after]).max())}


def fig_4_3(run: ExampleRun, ex: ThesisExample, t_step: float = 40.0, width: float = 10.0,
            prominence: float = 1e-4) -> dict[str, float]:
    """Fig. 4.3: the local minima of ``x2`` in ``(t_step, t_step + width]`` (a depression), the
    peak of ``x2`` there, at how many of those samples the guard (4.9) acts (``μ < 1``, i.e.
    ``|e2| < τ^(1/(γ2−1))``; the reference is constant after the step, so ``e2 = x2``), and how
    long it acts after the step: the threshold over ``|dx2/dt|`` at ``t_step`` (plant (4.29))."""
    instance(ex, ThesisExample, "ex")
    m = _window(run, t_step, t_step + positive(width, "width"), closed_left=False)
    x2 = run.x[m, 1]
    _, tmin = extrema(run.t[m], x2, prominence)
    k = int(np.argmax(x2))
    tsm = ex.tsm
    threshold = tsm.tau ** (1.0 / float(tsm.exponents["gamma2"] - 1))
    i = int(np.argmin(np.abs(run.t - t_step)))
    x, d = run.x[i], run.d[i]
    x2_dot = float(ex.A[1] @ x + ex.g(x[0]) * run.theta[i] * run.u[i] + d)
    return {"local minima of x2": tmin.size, "peak x2": float(x2[k]),
            "peak at (s)": float(run.t[m][k]), "lowest x2": float(x2.min()),
            "samples with μ < 1": int(np.count_nonzero(tsm.guard(x2) < 1.0)),
            "guard threshold on |e2|": threshold,
            "guard acts for (s)": threshold / abs(x2_dot) if x2_dot else float("inf")}


def fig_4_4(run: ExampleRun, t_step: float = 40.0, width: float = 5.0) -> dict[str, float]:
    """Fig. 4.4: ``θ̂ − Θ`` on ``[t_step, t_step + width]`` — its lowest value (an underestimate
    if negative), its highest (an overshoot if positive), the rise of ``θ̂`` above its value at
    ``t_step`` — and the largest ``θ̂ − Θ`` over the rest of the run."""
    m = _window(run, t_step, t_step + positive(width, "width"))
    rest = run.t >= t_step
    err = run.theta_hat - run.theta
    th0 = float(np.interp(t_step, run.t, run.theta_hat))
    return {"θ̂ at the step": th0, "min θ̂ − Θ": float(err[m].min()),
            "max θ̂ − Θ": float(err[m].max()),
            "rise of θ̂": float(run.theta_hat[m].max() - th0),
            "max θ̂ − Θ after the step": float(err[rest].max())}


def fig_4_5(run: ExampleRun, t_step: float = 40.0, width: float = 1.0,
            t_initial: float = 20.0) -> dict[str, float]:
    """Fig. 4.5: the initial overshoot ``max (Δ̂d − Δd)`` on ``[0, t_initial]`` and when, and the
    overshoot at the step: how far ``|Δ̂d − Δd|`` on ``(t_step, t_step + width]`` exceeds its
    value at ``t_step`` (0 if it never does)."""
    first = _window(run, 0.0, t_initial)
    after = _window(run, t_step, t_step + positive(width, "width"), closed_left=False)
    err = run.d_hat - run.d
    k = int(np.argmax(err[first]))
    at_step = float(abs(np.interp(t_step, run.t, err)))
    return {"initial overshoot": float(err[first][k]), "at (s)": float(run.t[first][k]),
            "|Δ̂d − Δd| at the step": at_step,
            "max |Δ̂d − Δd| after the step": float(np.abs(err[after]).max()),
            "overshoot at the step": max(0.0, float(np.abs(err[after]).max()) - at_step)}


def all_figures(run: ExampleRun, ex: ThesisExample, t_step: float = 40.0) -> dict[str, dict]:
    """The measures of Figs 4.2–4.5 of one run, keyed ``"4.2"`` … ``"4.5"``, default windows."""
    return {"4.2": fig_4_2(run, t_step), "4.3": fig_4_3(run, ex, t_step),
            "4.4": fig_4_4(run, t_step), "4.5": fig_4_5(run, t_step)}
