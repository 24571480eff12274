"""The active-set polish of a relaxed MPCC solution: fix the smaller member of every pair to zero
and solve the tightened NLP (the TNLP of Scheel and Scholtes, 2000).

Its feasible points are feasible for the MPCC (one branch of each pair), so a solution is an
exactly complementary local point; near a relaxed solution whose pairs are not both nearly zero it
is the branch the relaxation converges to. :func:`~ftcbook.mpcc.scholtes.solve_scholtes` ends
with it when the last relaxed point still misses the complementarity tolerance.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydrake.solvers import MathematicalProgram

from ftcbook.mpcc.program import MPCC
from ftcbook.mpcc.stages import Stages, add_pair_bounds

__all__ = ["polish_point", "polish_program"]


def polish_program(problem: MPCC, x: ArrayLike) -> MathematicalProgram:
    """The tightened NLP at ``x``: clone of ``problem.prog`` with ``G >= 0``, ``H >= 0`` and, in
    every pair, the member that is smaller at ``x`` fixed to zero."""
    x = problem.check_x(x)
    G, H = problem.evaluate_pairs(x)
    prog = problem.prog.Clone()
    add_pair_bounds(prog, problem)
    for (g, h, name), gi, hi in zip(problem.pairs, G, H, strict=True):
        fixed, label = (g, "G") if gi <= hi else (h, "H")
        prog.AddConstraint(fixed == 0).evaluator().set_description(f"{name}.{label}==0")
    return prog


def polish_point(stages: Stages, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], bool]:
    """Solve :func:`polish_program` at ``x`` once, warm-started at ``x``.

    Returns the polished point and True if that NLP succeeds with a smaller complementarity
    residual than ``x``'s, else ``x`` and False. The solve's status is recorded as
    ``"polish: ..."`` in ``stages``.
    """
    problem = stages.problem
    xp, _ = stages.solve(polish_program(problem, x), x, label="polish: ")
    if xp is not None and problem.complementarity_residual(xp) < \
            problem.complementarity_residual(x):
        return xp, True
    return x, False
