"""Exact complementarity under SNOPT, through Drake's ``LinearComplementarityConstraint``.

:func:`build_lcc_program` applies the constraint to slack variables ``s = G(x)``, ``t = H(x)``.
Drake's IPOPT interface refuses that constraint type ("IpoptSolver is unable to solve a
MathematicalProgram with ... LinearComplementarityConstraint"), so only SNOPT can take the exact
form. Drake passes it to SNOPT as ``s, t >= 0`` plus the single equality row ``2 s t = 0`` per
binding (one binding per pair here, so the rows are not aggregated).
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import MathematicalProgram, SolverOptions

from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.result import MPCCResult
from ftcbook.mpcc.stages import DEFAULT_TIME_LIMIT, Stages

__all__ = ["build_lcc_program", "solve_snopt_lcc"]

_LCC_M = np.array([[0.0, 1.0], [1.0, 0.0]])   # 0 <= (s, t) _|_ (t, s) >= 0  <=>  s, t >= 0, st = 0


def build_lcc_program(problem: MPCC) -> tuple[MathematicalProgram, NDArray[np.object_]]:
    """Clone of ``problem.prog`` with slacks ``s = G(x)``, ``t = H(x)`` and ``0 <= s _|_ t >= 0``.

    Each pair gets its own ``LinearComplementarityConstraint`` on ``(s_i, t_i)`` with
    ``M = [[0, 1], [1, 0]]``, ``q = 0``; linear ``G_i``/``H_i`` give linear equalities.

    Returns
    -------
    prog : MathematicalProgram
        The new program; its first decision variables are those of ``problem.prog``.
    slacks : ndarray of Variable, shape (num_pairs, 2)
        ``(s_i, t_i)`` per pair.
    """
    problem._require_pairs()
    prog = problem.prog.Clone()
    slacks = prog.NewContinuousVariables(problem.num_pairs, 2, "st")
    for i, (g, h, name) in enumerate(problem.pairs):
        prog.AddConstraint(slacks[i, 0] == g).evaluator().set_description(f"{name}.s=G")
        prog.AddConstraint(slacks[i, 1] == h).evaluator().set_description(f"{name}.t=H")
        prog.AddLinearComplementarityConstraint(_LCC_M, np.zeros(2), slacks[i]) \
            .evaluator().set_description(f"{name}.s_|_t")
    return prog, slacks


def solve_snopt_lcc(problem: MPCC, x0: ArrayLike, *, complementarity_tol: float = 1e-6,
                    feasibility_tol: float = 1e-6,
                    solver_options: SolverOptions | None = None,
                    time_limit: float | None = DEFAULT_TIME_LIMIT) -> MPCCResult:
    """One SNOPT solve of the exact MPCC, via Drake's ``LinearComplementarityConstraint``.

    The complementarity is not relaxed (see :func:`build_lcc_program`), so SNOPT faces the
    MFCQ-free problem directly: its SQP with elastic mode often copes, but it may stop with
    "nonlinear infeasibilities minimized" (SNOPT info 13) at a feasible point or wander to a
    non-optimal corner. The slacks start at ``G(x0)``, ``H(x0)``. The default tolerance is
    SNOPT's own feasibility tolerance (1e-6). ``time_limit`` (seconds, None: none) goes to
    SNOPT as its ``Time limit``. The answer is certified S-stationary
    (:mod:`~ftcbook.mpcc.certify`): a point that is not is polished by the branch NLP under
    SNOPT, and refused (``"not stationary (<kind>)"``) if that does not reach S.

    Raises
    ------
    ValueError
        On bad arguments or a problem without pairs.
    MPCCSolveError
        If SNOPT does not report success, or the point fails the acceptance tests.
    """
    t0 = time.perf_counter()
    x = problem.check_x(x0, "x0")
    stages = Stages.start(problem, "snopt_lcc", "snopt", solver_options, complementarity_tol,
                          feasibility_tol, t0, relaxed=False, time_limit=time_limit)
    prog, slacks = build_lcc_program(problem)
    G, H = problem.evaluate_pairs(x)
    guess = np.empty(prog.num_vars())
    guess[prog.FindDecisionVariableIndices(problem.prog.decision_variables())] = x
    guess[prog.FindDecisionVariableIndices(slacks[:, 0])] = G
    guess[prog.FindDecisionVariableIndices(slacks[:, 1])] = H
    xs, status = stages.solve(prog, guess)
    if xs is None:
        raise stages.fail(status, math.nan,
                          "SNOPT did not solve the exact complementarity program")
    return stages.finish(xs, sigma=0.0, penalty=math.nan, parameter=math.nan)
