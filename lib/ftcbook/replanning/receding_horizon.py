"""Online re-planning by a receding horizon: sweep a short window, apply its first offset.

The disturbance is not known in advance: each outer step estimates it from the last period's
measurements and minimises the window's J by :func:`~ftcbook.replanning.sweeps.sweep_quasi_newton`
(``method='numpy'``), by the same quasi-Newton generated to C (``'compiled'``,
:class:`~ftcbook.replanning.nlp.CompiledWindow`), or by IPOPT on the same window (``'ipopt'``,
:class:`~ftcbook.replanning.window_ipopt.WindowIPOPT`, the like-for-like peer). Every window
the loop poses is recorded (:class:`Window`), so that a benchmark can replay them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ftcbook.book.checks import choice, integer, positive
from ftcbook.replanning.nlp import NLPFailed, compiled_oracle, compiled_window
from ftcbook.replanning.problem import ReplanningProblem, Rollout
from ftcbook.replanning.sweeps import SweepDidNotConverge, sweep_quasi_newton
from ftcbook.replanning.window_ipopt import WindowIPOPT

METHODS = ("numpy", "compiled", "ipopt")


@dataclass(frozen=True)
class Window:
    """One outer step's window problem as the loop posed it: the current error ``e0``
    ``(2, axes)``, the disturbance estimate ``d_hat = (d1, d2)`` ``(2, axes)`` held over ``n``
    inner samples, the warm start ``(n_slow, axes)`` and the pinned first offset (or None)."""

    e0: NDArray[np.float64]
    d_hat: NDArray[np.float64]
    n: int
    warm: NDArray[np.float64]
    pinned: NDArray[np.float64] | None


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
    windows: list[Window] = field(default_factory=list)
    """The window problem of each outer step."""


def _window_solver(problem: ReplanningProblem, method: str, lengths: set[int], gtol: float,
                   max_iter: int) -> Callable[[Window], NDArray[np.float64]]:
    """``solve(window) -> plan`` for ``method``, its set-up (code generation, compilation,
    IPOPT's build) done here, before the loop; ``solve`` raises on a window it cannot solve."""
    tsm, per, m = problem.tsm, problem.period, problem.axes
    if method == "compiled":
        kernels = {n: compiled_window(tsm, n, per, m) for n in lengths}
        if all(k is not None for k in kernels.values()):
            return lambda w: kernels[w.n].solve(w.warm, w.e0, w.d_hat, fix_first=w.pinned,
                                                gtol=gtol, max_iter=max_iter).dr
        oracles = {n: compiled_oracle(tsm, n, per, m) for n in lengths}   # no C compiler
    if method == "ipopt":
        ipopt = {(n, pin): WindowIPOPT(tsm, n, per, m, pinned=pin, tol=gtol, max_iter=max_iter)
                 for n in lengths for pin in (False, True) if -(-n // per) > 1 or not pin}

        def solve_ipopt(w: Window) -> NDArray[np.float64]:
            if len(w.warm) == 1 and w.pinned is not None:   # nothing left to choose
                return w.warm.copy()
            return ipopt[w.n, w.pinned is not None].solve(w.warm, w.e0, w.d_hat, w.pinned).dr
        return solve_ipopt

    def solve_sweep(w: Window) -> NDArray[np.float64]:
        local = ReplanningProblem(tsm, w.e0, np.tile(w.d_hat[0], (w.n, 1)),
                                  np.tile(w.d_hat[1], (w.n, 1)), per)
        oracle = None
        if method == "compiled":
            fn = oracles[w.n]

            def oracle(d, fn=fn, e_now=w.e0, d_now=w.d_hat):
                return fn(d, e_now, d_now)
        return sweep_quasi_newton(local, dr0=w.warm, gtol=gtol, max_iter=max_iter,
                                  fix_first=w.pinned, oracle=oracle).dr
    return solve_sweep


def receding_horizon(problem: ReplanningProblem, *, window: int = 5, gtol: float = 1e-6,
                     max_iter: int = 200, compiled: bool = False,
                     method: str | None = None) -> RecedingResult:
    """Online re-planning: at each outer sample, sweep a short window and apply its first offset.

    At outer sample ζ the loop knows the current error and, not the future disturbance, only an
    estimate: the mean of ``d1, d2`` measured over the previous period (``x_{k+1}`` minus the
    model's prediction; zero at the start), held constant over the window. It minimises the
    window's J (``window`` outer periods, cut at the end of the horizon), warm-started from the
    previous plan shifted by one, and applies the first offset for one period. The controller's
    ε2 at a period's last sample needs r_{k+1}, so the plan's second offset is committed there
    and pinned in the next window: the applied sequence is then one the full-horizon problem
    could have chosen. A window whose solver does not converge keeps the shifted previous plan;
    such fallbacks are counted, not hidden.

    ``method`` (one of :data:`METHODS`; default ``'compiled'`` if ``compiled`` else
    ``'numpy'``) picks the window solver: :func:`sweep_quasi_newton` on the numpy costates, the
    same quasi-Newton in generated C (:func:`~ftcbook.replanning.nlp.compiled_window`; without a
    C compiler, :func:`~ftcbook.replanning.nlp.compiled_oracle` under scipy), or IPOPT. The
    set-up of each is done before the loop: ``step_seconds`` times the solves alone.
    """
    if isinstance(window, bool) or int(window) != window or window < 1:
        raise ValueError(f"window must be a positive integer; got {window!r}")
    positive(gtol, "gtol")
    integer(max_iter, "max_iter", 1)
    if method is None:
        method = "compiled" if compiled else "numpy"
    choice(method, METHODS, "method")
    if compiled and method != "compiled":
        raise ValueError(f"compiled=True contradicts method={method!r}")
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
    fallbacks, windows = 0, []
    lengths = {min(window * per, n - z * per) for z in range(problem.n_slow)}
    solve = _window_solver(problem, method, lengths, gtol, max_iter)
    for z in range(problem.n_slow):
        k0 = z * per
        ln = min(window * per, n - k0)
        warm = np.concatenate([plan[1:], plan[-1:].repeat(window, axis=0)])[: -(-ln // per)]
        win = Window(np.stack([e1[k0], e2[k0]]), d_hat.copy(), ln, warm,
                     None if z == 0 else warm[0].copy())
        windows.append(win)
        t0 = time.perf_counter()
        try:
            plan = solve(win)
        except (SweepDidNotConverge, NLPFailed):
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
    return RecedingResult(applied, ro, float((e1 ** 2).sum()), seconds, fallbacks, windows)
