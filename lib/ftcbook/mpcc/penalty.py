"""The exact-penalty method for an MPCC: ``rho * sum_i G_i H_i`` added to the cost.

``G_i H_i >= 0`` on the constraint set ``G, H >= 0``, so the penalty is an l1-type exact penalty
of the complementarity: beyond a finite ``rho`` (above the MPCC multipliers of the pairs) a
strongly stationary point of the MPCC is stationary for the penalised NLP with zero residual.
"""

from __future__ import annotations

import math
import time

from numpy.typing import ArrayLike
from pydrake.solvers import MathematicalProgram, SolverOptions
from pydrake.symbolic import Expression

from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.result import MPCCResult
from ftcbook.mpcc.stages import DEFAULT_TIME_LIMIT, Stages, add_pair_bounds, positive

__all__ = ["penalty_program", "solve_penalty"]


def penalty_program(problem: MPCC, rho: float) -> MathematicalProgram:
    """Clone of ``problem.prog`` with ``G >= 0``, ``H >= 0`` and cost ``+ rho * sum G_i H_i``."""
    rho = positive(rho, "rho")
    prog = problem.prog.Clone()
    add_pair_bounds(prog, problem)
    total = sum((g * h for g, h, _ in problem.pairs), Expression(0.0))
    prog.AddCost(rho * total)
    return prog


def solve_penalty(problem: MPCC, x0: ArrayLike, rho0: float = 1.0, growth: float = 10.0,
                  rho_max: float = 1e8, solver: str = "ipopt", *,
                  complementarity_tol: float = 1e-6, feasibility_tol: float = 1e-6,
                  solver_options: SolverOptions | None = None,
                  time_limit: float | None = DEFAULT_TIME_LIMIT) -> MPCCResult:
    """Exact-penalty method: ``min f + rho * sum_i G_i H_i`` s.t. smooth constraints, ``G, H >= 0``.

    ``rho`` grows by ``growth`` from ``rho0`` until the residual is at most
    ``complementarity_tol``; each NLP is warm-started from the previous solution. If a later
    stage fails, the last successful point goes to the final checks (and, failing them, the
    last stage that met both tolerances, if any). ``time_limit`` is the wall-clock budget of
    the whole run in seconds (None: none). The answer is certified S-stationary
    (:mod:`~ftcbook.mpcc.certify`), polished if needed.

    Raises
    ------
    ValueError
        On bad arguments or a problem without pairs.
    MPCCSolveError
        If the first stage fails, ``rho`` would exceed ``rho_max`` before complementarity
        holds, the final point fails the acceptance tests or its certificate (``"not
        stationary (<kind>)"``), or with ``"time limit"`` when ``time_limit`` is spent.
    """
    t0 = time.perf_counter()
    problem._require_pairs()
    x = problem.check_x(x0, "x0")
    rho0 = positive(rho0, "rho0")
    rho_max = positive(rho_max, "rho_max")
    if rho_max < rho0:
        raise ValueError(f"rho_max ({rho_max:g}) must not be below rho0 ({rho0:g})")
    growth = float(growth)
    if not (math.isfinite(growth) and growth > 1.0):
        raise ValueError(f"growth must be a finite number above 1; got {growth!r}")
    stages = Stages.start(problem, "penalty", solver, solver_options, complementarity_tol,
                          feasibility_tol, t0, time_limit=time_limit)
    rho, good, failure = rho0, math.nan, None
    while True:
        xs, status = stages.solve(penalty_program(problem, rho), x, penalty=rho)
        if xs is None:
            failure = stages.fail(status, rho, "the penalised NLP was not solved")
            if math.isnan(good):
                raise failure
            rho = good
            break
        x, good = xs, rho
        if problem.complementarity_residual(x) <= stages.complementarity_tol or rho >= rho_max:
            break
        rho = min(rho * growth, rho_max)
    return stages.finish(x, sigma=math.nan, penalty=rho, parameter=rho, failure=failure)
