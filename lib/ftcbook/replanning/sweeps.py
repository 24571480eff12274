"""Forward–backward sweeps: states forward, costates (5.35) backward, offsets updated.

:func:`sweep` updates with the printed stationarity solution (5.37) or a fixed step on the
complete gradient; :func:`sweep_quasi_newton` drives the same sweeps by L-BFGS. Both raise
:class:`SweepDidNotConverge` rather than return an unconverged answer.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.book.checks import in_interval, instance, integer, positive
from ftcbook.replanning.problem import ReplanningProblem


class SweepDidNotConverge(RuntimeError):
    """The forward–backward sweep hit its iteration limit (or diverged) before converging."""

    def __init__(self, message: str, iterations: int, residual: float, history: list[float]):
        super().__init__(message)
        self.iterations = iterations
        self.residual = residual
        self.history = history



@dataclass
class SweepResult:
    """Converged offsets, J per iteration, iterations used and the final step size."""

    dr: NDArray[np.float64]
    cost: float
    iterations: int
    residual: float
    history: list[float] = field(default_factory=list)
    seconds: float = 0.0


def sweep(problem: ReplanningProblem, *, update: str = "thesis", relaxation: float = 0.5,
          tau: float | None = 0.05, tol: float = 1e-6, max_iter: int = 500,
          dr0: ArrayLike | None = None) -> SweepResult:
    """Forward–backward sweep over the whole horizon until the offsets stop changing.

    Each iteration simulates forward under the current offsets, runs the costates backward and
    updates every offset. ``update="thesis"`` moves each Δr_ζ a fraction ``relaxation`` of the
    way to the stationarity solution (5.37), ``-ε1 + λ2/(2h)`` — at ``relaxation = 1`` exactly
    (5.37); it is the step ``Δr ← Δr - (relaxation/2) ∂H_ζ/∂Δr_ζ``. ``update="gradient"`` takes
    the same step with the exact ∂J/∂Δr_ζ in place of the partial (5.36), divided by ``period``
    (its e1-terms are summed over the period's samples).

    Raises
    ------
    SweepDidNotConverge
        If the largest change of an offset is still above ``tol`` after ``max_iter``
        iterations, or the iterates become non-finite: no half-converged Δr is returned.
    """
    instance(problem, ReplanningProblem, "problem")
    if update not in ("thesis", "gradient"):
        raise ValueError(f"update must be 'thesis' or 'gradient'; got {update!r}")
    in_interval(relaxation, "relaxation", 0.0, 1.0, closed=(False, True))
    positive(tol, "tol")
    max_iter = integer(max_iter, "max_iter", 1)
    t0 = time.perf_counter()
    dr = (np.zeros((problem.n_slow, problem.axes)) if dr0 is None
          else problem._check_dr(dr0).copy())
    history: list[float] = []
    residual = np.inf
    for it in range(1, max_iter + 1):
        ro = problem.rollout(dr)
        history.append(float((ro.e1 ** 2).sum()))
        if update == "thesis":
            _, lam2, _, _ = problem.costates(ro, tau)
            step = -0.5 * relaxation * problem._stationarity(ro, lam2)  # checked below
        else:
            step = -0.5 * relaxation * problem.gradient(dr, tau) / problem.period
        residual = float(np.max(np.abs(step)))
        if not (np.isfinite(residual) and np.isfinite(history[-1])) or residual > 1e3:
            raise SweepDidNotConverge(
                f"sweep ({update}) diverged at iteration {it}: offset step {residual:.3g}",
                it, residual, history)
        dr = dr + step
        if residual < tol:
            ro = problem.rollout(dr)
            return SweepResult(dr, float((ro.e1 ** 2).sum()), it, residual, history,
                               time.perf_counter() - t0)
    raise SweepDidNotConverge(
        f"sweep ({update}, relaxation {relaxation}) did not converge in {max_iter} iterations: "
        f"last offset step {residual:.3g} > tol {tol:g}", max_iter, residual, history)


def sweep_quasi_newton(problem: ReplanningProblem, *, dr0: ArrayLike | None = None,
                       gtol: float = 1e-6, max_iter: int = 500,
                       fix_first: ArrayLike | None = None,
                       oracle: Callable | None = None) -> SweepResult:
    """Forward–backward sweeps driven by a quasi-Newton step (scipy's L-BFGS-B).

    Every function evaluation is one forward rollout and one backward costate pass, whose
    gradient (exact costates, no guard) gives the complete stationarity condition
    ∂J/∂Δr_ζ = 0; L-BFGS chooses the step that the fixed-point update (5.37) leaves unspecified.
    ``fix_first`` pins Δr_0 (an offset already committed to the controller). ``oracle``, if
    given, replaces :meth:`ReplanningProblem.cost_and_gradient` (see
    :func:`ftcbook.replanning.nlp.compiled_oracle`).

    Raises
    ------
    SweepDidNotConverge
        If L-BFGS-B stops without meeting ``gtol`` (iteration limit, failed line search).
    """
    from scipy.optimize import minimize

    instance(problem, ReplanningProblem, "problem")
    positive(gtol, "gtol")
    max_iter = integer(max_iter, "max_iter", 1)
    t0 = time.perf_counter()
    x0 = (np.zeros((problem.n_slow, problem.axes)) if dr0 is None
          else problem._check_dr(dr0)).ravel().copy()
    history: list[float] = []
    shape = (problem.n_slow, problem.axes)
    bounds = None
    if fix_first is not None:
        first = np.asarray(fix_first, dtype=float).reshape(problem.axes)
        x0[: problem.axes] = first
        bounds = [(v, v) for v in first] + [(None, None)] * (x0.size - problem.axes)

    evaluate = problem.cost_and_gradient if oracle is None else oracle

    def fun(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        j, g = evaluate(x.reshape(shape))
        history.append(j)
        return j, g.ravel()

    if bounds is not None and x0.size == problem.axes:  # nothing left to choose
        j = evaluate(x0.reshape(shape))[0]
        return SweepResult(x0.reshape(shape), j, 0, 0.0, [j], time.perf_counter() - t0)
    with np.errstate(over="ignore", invalid="ignore"):
        res = minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=bounds,
                       options={"maxiter": max_iter, "gtol": gtol, "ftol": 1e-15})
    free = np.ones(x0.size, dtype=bool) if bounds is None else np.array(
        [lo is None for lo, _ in bounds])
    jac = getattr(res, "jac", None) if free.any() else np.zeros(x0.size)
    grad = float(np.max(np.abs(jac[free]), initial=0.0)) if jac is not None else np.inf
    if not res.success or not np.isfinite(res.fun):
        raise SweepDidNotConverge(
            f"quasi-Newton sweep stopped without converging ({res.message}); "
            f"largest |∂J/∂Δr| {grad:.3g}", int(res.nit), grad, history)
    return SweepResult(res.x.reshape(shape), float(res.fun), int(res.nit), grad, history,
                       time.perf_counter() - t0)

