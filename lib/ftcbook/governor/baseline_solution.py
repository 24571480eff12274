"""What a baseline solve of one governor step returns (governor paper, Sec. 3; baselines of
:mod:`ftcbook.governor.milp`, :mod:`ftcbook.governor.scip` and
:mod:`ftcbook.governor.milp_dual`).

A :class:`BaselineSolution` carries the solver's status and bounds on its own objective, and the
plan judged on the governor's own terms: states by the slow model (18), the true cost (22a), the
smallest gauge ``lambda*`` (25) of its segments and its violation of the bounds (22b)
(:class:`ftcbook.governor.step.StepProblem`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ftcbook.governor.step import StepProblem

SOLUTION_STATUSES = ("optimal", "time_limit", "no_solution", "infeasible")
"""Statuses of :class:`BaselineSolution`: proven optimal (up to the relative gap); stopped at the
time limit with an incumbent (``gap`` says how far from proven); stopped with no incumbent;
proven infeasible. Any other solver outcome raises :class:`SolverFailure`."""


class SolverFailure(RuntimeError):
    """A solver returned an outcome that is neither a solution, a time limit nor infeasibility."""


@dataclass(frozen=True)
class BaselineSolution:
    """Result of a baseline solve of one step (statuses: :data:`SOLUTION_STATUSES`).

    Attributes
    ----------
    status : str
    U, X : ndarray or None
        Plan (Np, m) and states ``x_0..x_Np`` (recomputed from ``U`` by (18)); None without one.
    cost : float
        True cost (22a) of ``U`` (NaN without a plan).
    objective : float
        The solver's objective at its solution (MILP: the piecewise-linear cost, a lower bound on
        ``cost``; SCIP: the quadratic epigraph variable).
    primal_bound, dual_bound, gap : float
        Solver bounds on its own objective and relative gap (``inf``/NaN when not available).
    solve_time : float
        Wall-clock seconds (model build included).
    solver, detail : str
    min_lambda : float
        Smallest ``lambda*`` (25) over the constrained segments and obstacles at ``U`` (must be
        ``>= 1 + margin`` up to solver tolerances).
    bounds_violation : float
        :meth:`StepProblem.bounds_violation` of ``U``.
    size : dict
        Model size (variables, binaries or bilinear products, rows).
    """

    status: str
    U: NDArray[np.float64] | None
    X: NDArray[np.float64] | None
    cost: float
    objective: float
    primal_bound: float
    dual_bound: float
    gap: float
    solve_time: float
    solver: str
    detail: str
    min_lambda: float = float("nan")
    bounds_violation: float = float("nan")
    size: dict | None = None

    @property
    def success(self) -> bool:
        """Whether a plan was produced (``'optimal'`` or ``'time_limit'``)."""
        return self.U is not None


def finish(problem: StepProblem, status: str, U: NDArray | None, objective: float,
           primal: float, dual: float, gap: float, t0: float, solver: str, detail: str,
           size: dict) -> BaselineSolution:
    """The :class:`BaselineSolution` of a solve started at ``t0`` (``time.perf_counter``), its
    plan ``U`` (None: no plan) judged by :class:`ftcbook.governor.step.StepProblem`."""
    dt = time.perf_counter() - t0
    if U is None:
        return BaselineSolution(status, None, None, float("nan"), float("nan"), primal, dual, gap,
                                dt, solver, detail, size=size)
    U = np.asarray(U, dtype=float).reshape(problem.Np, problem.m)
    return BaselineSolution(status, U, problem.states(U), problem.cost(U), objective, primal,
                            dual, gap, dt, solver, detail,
                            float(problem.segment_gauges(U).min()), problem.bounds_violation(U),
                            size)


def number(v: object) -> float:
    """``float(v)``, NaN for ``None`` (a bound a solver did not report)."""
    return float("nan") if v is None else float(v)
