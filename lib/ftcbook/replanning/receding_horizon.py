"""Online re-planning by a receding horizon: sweep a short window, apply its first offset.

The disturbance is not known in advance: each outer step estimates it from the last period's
measurements and minimises the window's J by :func:`~ftcbook.replanning.sweeps.sweep_quasi_newton`
(optionally with the compiled oracle of :func:`~ftcbook.replanning.nlp.compiled_oracle`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ftcbook.book.checks import integer, positive
from ftcbook.replanning.nlp import compiled_oracle
from ftcbook.replanning.problem import ReplanningProblem, Rollout
from ftcbook.replanning.sweeps import SweepDidNotConverge, sweep_quasi_newton


@dataclass
class RecedingResult:
    """The online outer loop's run: applied offsets, the closed loop it produced, its cost."""

    dr: NDArray[np.float64]
    rollout: Rollout
    cost: float
    step_seconds: NDArray[np.float64]
    """Wall-clock time of each outer step's optimisation (s)."""
    fallbacks: int
    """Outer steps whose window sweep did not converge (the shifted previous plan was kept)."""


def receding_horizon(problem: ReplanningProblem, *, window: int = 5, gtol: float = 1e-6,
                     max_iter: int = 200, compiled: bool = False) -> RecedingResult:
    """Online re-planning: at each outer sample, sweep a short window and apply its first offset.

    At outer sample ζ the loop knows the current error and, not the future disturbance, only an
    estimate: the mean of ``d1, d2`` measured over the previous period (``x_{k+1}`` minus the
    model's prediction; zero at the start), held constant over the window. It minimises the
    window's J (``window`` outer periods, cut at the end of the horizon) by
    :func:`sweep_quasi_newton`, warm-started from the previous plan shifted by one, applies the
    first offset for one period. The controller's ε2 at a period's last sample needs r_{k+1}, so
    the plan's second offset is committed there and pinned in the next window: the applied
    sequence is then one the full-horizon problem could have chosen. A window whose sweep does
    not converge keeps the shifted
    previous plan; such fallbacks are counted, not hidden. ``compiled=True`` evaluates each
    window's J and gradient with :func:`compiled_oracle` instead of the numpy loop.
    """
    if isinstance(window, bool) or int(window) != window or window < 1:
        raise ValueError(f"window must be a positive integer; got {window!r}")
    positive(gtol, "gtol")
    integer(max_iter, "max_iter", 1)
    tsm, h, n, per, m = problem.tsm, problem.tsm.h, problem.n, problem.period, problem.axes
    e1 = np.empty((n + 1, m))
    e2 = np.empty_like(e1)
    eps1 = np.empty((n, m))
    eps2 = np.empty_like(eps1)
    drk = np.empty((n + 1, m))
    e1[0], e2[0] = problem.e0
    applied = np.zeros((problem.n_slow, m))
    seconds = np.zeros(problem.n_slow)
    plan = np.zeros((window, m))
    d_hat = np.zeros((2, m))
    fallbacks = 0
    lengths = {min(window * per, n - z * per) for z in range(problem.n_slow)}
    kernels = {ln: compiled_oracle(tsm, ln, per, m) for ln in lengths} if compiled else {}
    for z in range(problem.n_slow):
        k0 = z * per
        local = ReplanningProblem(tsm, np.stack([e1[k0], e2[k0]]),
                                  np.tile(d_hat[0], (min(window * per, n - k0), 1)),
                                  np.tile(d_hat[1], (min(window * per, n - k0), 1)), per)
        warm = np.concatenate([plan[1:], plan[-1:].repeat(window, axis=0)])[: local.n_slow]
        t0 = time.perf_counter()
        try:
            oracle = None
            if compiled:  # built before the loop: code generation is set-up, not an outer step
                fn = kernels[local.n]
                e_now, d_now = local.e0, d_hat.copy()

                def oracle(d, fn=fn, e_now=e_now, d_now=d_now):
                    return fn(d, e_now, d_now)
            plan = sweep_quasi_newton(local, dr0=warm, gtol=gtol, max_iter=max_iter,
                                      fix_first=None if z == 0 else warm[0], oracle=oracle).dr
        except SweepDidNotConverge:
            plan, fallbacks = warm, fallbacks + 1
        seconds[z] = time.perf_counter() - t0
        if len(plan) < window:  # keep the plan's length for the next warm start
            plan = np.concatenate([plan, plan[-1:].repeat(window - len(plan), axis=0)])
        applied[z] = plan[0]
        measured = []
        for k in range(k0, min(k0 + per, n)):
            ahead = plan[0] if k + 1 < k0 + per else plan[1 if window > 1 else 0]
            drk[k] = plan[0]
            eps1[k] = e1[k] - plan[0]
            eps2[k] = e2[k] - (ahead - plan[0]) / h
            phi = tsm.increment(eps1[k], eps2[k])
            e1[k + 1] = e1[k] + h * e2[k] + problem.d1[k]
            e2[k + 1] = e2[k] + phi + problem.d2[k]
            measured.append((e1[k + 1] - e1[k] - h * e2[k], e2[k + 1] - e2[k] - phi))
        d_hat = np.mean(np.array(measured), axis=0)
    drk[n] = applied[-1]
    ro = Rollout(e1, e2, eps1, eps2, drk)
    return RecedingResult(applied, ro, float((e1 ** 2).sum()), seconds, fallbacks)

