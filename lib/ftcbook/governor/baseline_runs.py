"""The baselines in receding horizon along the circle (governor paper, Sec. 3-4).

Each step is the governor's own :class:`ftcbook.governor.step.StepProblem` (model, maps,
polygons, bounds, weights, margin, previous point) solved by :func:`solve_step`; the run follows
the conventions of :func:`ftcbook.governor.runs.run_governor` through the same loop
(:func:`ftcbook.governor.runs.receding_horizon`): the circle of
:func:`ftcbook.governor.slow_model.circle_slow_reference` with ``n_steps + Np`` points, start at
the first point, targets ``r_{k+1..k+Np}`` and ``u^r_{k..k+Np-1}``, the previous applied mapped
point as ``xi_{-1}``, the per-step cost is the true cost (22a) of the solved plan, the shifted
previous plan on a failed solve (``'fallback_shifted'``), stop when none is left
(``'infeasible'``), and :func:`ftcbook.governor.certificate.certify_run` against the exact
obstacles at the end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ftcbook.fdi import example as ex
from ftcbook.fdi.design import FDIDesign, paper_design
from ftcbook.governor.baseline_solution import BaselineSolution
from ftcbook.governor.certificate import StepCertificate
from ftcbook.governor.config import GovernorConfig
from ftcbook.governor.milp import solve_milp
from ftcbook.governor.milp_dual import solve_milp_dual
from ftcbook.governor.reference_governor import Governor
from ftcbook.governor.runs import check_run, receding_horizon, with_certificates
from ftcbook.governor.scip import solve_scip
from ftcbook.governor.step import StepProblem, step_problem

BASELINES = ("milp", "scip", "milp_dual")
"""Solvers of :func:`solve_step` / :func:`run_baseline`."""
RUN_STATUSES = ("optimal", "time_limit", "fallback_shifted", "infeasible")
"""Step statuses of :func:`run_baseline` (module docstring)."""


def solve_step(method: str, problem: StepProblem, governor: Governor | None = None,
               **options) -> BaselineSolution:
    """Dispatch to :func:`ftcbook.governor.milp.solve_milp` (``'milp'``),
    :func:`ftcbook.governor.scip.solve_scip` (``'scip'``) or
    :func:`ftcbook.governor.milp_dual.solve_milp_dual` (``'milp_dual'``, which needs
    ``governor``)."""
    if method == "milp":
        return solve_milp(problem, **options)
    if method == "scip":
        return solve_scip(problem, **options)
    if method == "milp_dual":
        if governor is None:
            raise ValueError("method 'milp_dual' needs the governor whose dual NLP it runs")
        return solve_milp_dual(problem, governor, **options)
    raise ValueError(f"method must be one of {BASELINES}; got {method!r}")


@dataclass(frozen=True)
class BaselineStep:
    """One receding-horizon step of :func:`run_baseline` (status in :data:`RUN_STATUSES`)."""

    step: int
    problem: StepProblem
    u: NDArray[np.float64] | None
    cost: float
    solution: BaselineSolution
    status: str
    certificate: StepCertificate | None = None

    @property
    def certified(self) -> bool:
        """Whether :func:`ftcbook.governor.certificate.certify_run` certifies this step."""
        return self.certificate is not None and self.certificate.certified


@dataclass(frozen=True)
class BaselineRun:
    """Result of :func:`run_baseline`: ``X`` (T + 1, n), ``U`` (T, m) the applied sequence."""

    method: str
    steps: list[BaselineStep]
    X: NDArray[np.float64]
    U: NDArray[np.float64]
    reference: NDArray[np.float64]
    stopped: bool
    config: GovernorConfig


def run_baseline(method: str, n_steps: int, design: FDIDesign | None = None,
                 config: GovernorConfig | None = None, steps_per_turn: int = 200,
                 radius: float = ex.REFERENCE_RADIUS, x0: ArrayLike | None = None,
                 progress: bool = False, certify: bool = True,
                 **options) -> BaselineRun:
    """Run a baseline in receding horizon along the circle (module docstring).

    Parameters
    ----------
    method : {'milp', 'scip', 'milp_dual'}
    n_steps : int
        Slow steps.
    design : FDIDesign, optional
        Default :func:`ftcbook.fdi.design.paper_design`.
    config : GovernorConfig, optional
        Model, polygons, bounds, weights, margin (``nlp_solver`` is used by ``'milp_dual'``).
    steps_per_turn, radius, x0
        As in :func:`ftcbook.governor.runs.run_governor`.
    progress : bool
        tqdm bar.
    certify : bool
        Attach :func:`ftcbook.governor.certificate.certify_run` certificates.
    **options
        Passed to :func:`solve_step` (e.g. ``time_limit``).

    Returns
    -------
    BaselineRun
    """
    check_run(method, BASELINES, n_steps)
    design = design or paper_design()
    gov = Governor(design, config)

    def solve(k, x, r_x, r_u, warm, xi_prev, u_prev, x_prev):
        prob = step_problem(gov, x, r_x, r_u, xi_prev, u_prev, x_prev=x_prev)
        sol = solve_step(method, prob, gov, **options)
        return (prob, sol), sol

    run = receding_horizon(gov, n_steps, solve, steps_per_turn, radius, x0,
                           f"governor baseline {method}" if progress else None)
    steps = [BaselineStep(o.step, o.answer[0], o.u, o.cost, o.answer[1], o.status)
             for o in run.outcomes]
    steps = with_certificates(design, gov, run, steps, certify)
    return BaselineRun(method, steps, run.X, run.U, run.R, run.stopped, gov.config)
