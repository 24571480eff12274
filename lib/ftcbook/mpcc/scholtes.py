"""Scholtes' relaxation (2001) of an MPCC, with sigma-continuation.

The relaxation replaces ``G_i H_i = 0`` by ``G_i H_i <= sigma`` (with ``G, H >= 0``), which gives
the feasible set an interior for ``sigma > 0``, and drives ``sigma -> 0`` warm-starting each NLP
from the last. Under MPCC-LICQ, limits of its KKT points are C-stationary; they are M-stationary
when the relaxed solutions satisfy second-order necessary conditions, and strongly stationary
when no pair is biactive at the limit. A last point that still misses the tolerance goes through
the active-set polish of :mod:`ftcbook.mpcc.polish`.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import MathematicalProgram, SolverOptions

from ftcbook.book.checks import integer
from ftcbook.mpcc.polish import polish_point
from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.result import MPCCResult, MPCCSolveError
from ftcbook.mpcc.stages import DEFAULT_TIME_LIMIT, Stages, add_pair_bounds, positive

__all__ = ["scholtes_program", "solve_scholtes"]


def scholtes_program(problem: MPCC, sigma: float) -> MathematicalProgram:
    """Clone of ``problem.prog`` with ``G >= 0``, ``H >= 0`` and ``G_i H_i <= sigma``."""
    sigma = positive(sigma, "sigma")
    prog = problem.prog.Clone()
    add_pair_bounds(prog, problem)
    for g, h, name in problem.pairs:
        prog.AddConstraint(g * h <= sigma).evaluator().set_description(f"{name}.GH<=sigma")
    return prog


def solve_scholtes(problem: MPCC, x0: ArrayLike, sigma0: float = 1.0, shrink: float = 0.1,
                   sigma_min: float = 1e-9, solver: str = "ipopt", *,
                   complementarity_tol: float = 1e-6, feasibility_tol: float = 1e-6,
                   max_retries: int = 2, polish: bool = True,
                   solver_options: SolverOptions | None = None,
                   time_limit: float | None = DEFAULT_TIME_LIMIT) -> MPCCResult:
    """Scholtes' relaxation with sigma-continuation, and an active-set polish.

    Solves ``min f(x)`` s.t. the smooth constraints, ``G >= 0``, ``H >= 0``, ``G_i H_i <= sigma``
    for ``sigma = sigma0, sigma0*shrink, ...`` down to ``sigma_min``, each NLP warm-started from
    the previous solution (see :func:`_continuation` for the stopping and retry rules). If the
    last stage's point still misses ``complementarity_tol`` (at ``sigma_min`` a pair can keep
    ``min(G, H)`` near ``sigma / max(G, H)``), ``polish`` solves
    :func:`~ftcbook.mpcc.polish.polish_program` from it once and keeps the answer if that NLP
    succeeds with a smaller residual.

    Parameters
    ----------
    problem : MPCC
        The problem; not modified.
    x0 : array_like
        Start, one value per decision variable of ``problem.prog``.
    sigma0, shrink, sigma_min : float
        Schedule: ``sigma0 >= sigma_min > 0`` and ``0 < shrink < 1``.
    solver : {"ipopt", "snopt"}
        NLP solver of the stages.
    complementarity_tol, feasibility_tol : float
        Acceptance tests of the final point: ``max|min(G, H)|`` and the largest violation of
        the smooth constraints.
    max_retries : int
        Consecutive retries of a failed stage with a larger sigma.
    polish : bool
        Try the active-set polish when the last stage misses ``complementarity_tol``.
    solver_options : SolverOptions, optional
        Passed to every solve, over our defaults (IPOPT ``bound_relax_factor = 0``; SNOPT
        ``Major feasibility tolerance = 1e-9``).
    time_limit : float or None
        Wall-clock seconds for the whole run (each NLP gets the remainder as its own limit);
        None for no limit.

    Returns
    -------
    MPCCResult
        Certified at least C-stationary (S-stationary without biactive pairs), see
        :mod:`~ftcbook.mpcc.certify`. If a later stage fails for good, the last successful
        stage's point is polished and returned (or the last stage that met both tolerances).

    Raises
    ------
    ValueError
        On bad arguments or a problem without pairs.
    MPCCSolveError
        If the first stage fails; if a later stage fails ``max_retries + 1`` times in a row and
        neither the last successful point, nor its polish, nor an earlier stage meets the
        tolerances; if the final point fails the acceptance tests or its certificate
        (``"not stationary (<kind>)"``); or ``"time limit"`` when ``time_limit`` is spent.
    """
    t0 = time.perf_counter()
    problem._require_pairs()
    x = problem.check_x(x0, "x0")
    schedule = _schedule(sigma0, shrink, sigma_min, max_retries)
    stages = Stages.start(problem, "scholtes", solver, solver_options, complementarity_tol,
                          feasibility_tol, t0, time_limit=time_limit)
    x, sigma, failure = _continuation(stages, x, *schedule)
    polished = False
    if polish and problem.complementarity_residual(x) > stages.complementarity_tol:
        x, polished = polish_point(stages, x)
    return stages.finish(x, sigma=sigma, penalty=math.nan, parameter=sigma, polished=polished,
                         failure=failure)


def _schedule(sigma0: float, shrink: float, sigma_min: float,
              max_retries: int) -> tuple[float, float, float, int]:
    """The validated schedule ``(sigma0, shrink, sigma_min, max_retries)``."""
    sigma0 = positive(sigma0, "sigma0")
    sigma_min = positive(sigma_min, "sigma_min")
    if sigma_min > sigma0:
        raise ValueError(f"sigma_min ({sigma_min:g}) must not exceed sigma0 ({sigma0:g})")
    shrink = float(shrink)
    if not 0.0 < shrink < 1.0:
        raise ValueError(f"shrink must lie in (0, 1); got {shrink!r}")
    max_retries = integer(max_retries, "max_retries", low=0)
    return sigma0, shrink, sigma_min, max_retries


def _continuation(stages: Stages, x: NDArray[np.float64], sigma0: float, shrink: float,
                  sigma_min: float, max_retries: int
                  ) -> tuple[NDArray[np.float64], float, MPCCSolveError | None]:
    """The relaxed NLPs for a shrinking sigma; returns the last successful point, its sigma
    and, if the schedule ended on a failed stage, that stage's error.

    Stops early at a stage whose solution has complementarity residual at most
    ``complementarity_tol`` while every product constraint is inactive (``G_i H_i <= sigma / 2``):
    that point is stationary for the NLP without the products, a relaxation of the MPCC, and (up
    to the residual) feasible for the MPCC, so shrinking sigma further would not move it.
    Otherwise the schedule runs to ``sigma_min``, whose solution must pass the acceptance tests
    (at an active product the objective error is ``O(sigma)``). If a stage after the first
    fails, sigma is moved back halfway (geometrically) towards the last successful value, at
    most ``max_retries`` times in a row; after that the last successful point is returned with
    the error (the first stage's failure is raised).
    """
    problem = stages.problem
    sigma, last_good, retries = sigma0, math.nan, 0
    while True:
        xs, status = stages.solve(scholtes_program(problem, sigma), x, sigma=sigma)
        if xs is None:
            if math.isnan(last_good):
                raise stages.fail(status, sigma, "the relaxed NLP was not solved")
            if retries >= max_retries:
                return x, last_good, stages.fail(
                    status, sigma, f"the relaxed NLP was not solved after {retries} retries "
                    "with a larger sigma")
            retries += 1
            sigma = math.sqrt(last_good * sigma)
            continue
        x, last_good, retries = xs, sigma, 0
        G, H = problem.evaluate_pairs(x)
        feasible = float(np.max(np.abs(np.minimum(G, H)))) <= stages.complementarity_tol
        if sigma <= sigma_min or (feasible and float(np.max(G * H)) <= 0.5 * sigma):
            return x, sigma, None
        sigma *= shrink
        if sigma <= sigma_min * (1.0 + 1e-6):        # no extra stage for a rounding residue
            sigma = sigma_min
